/* numpy's float semantics where they differ from C's, and the flip test's geometry, shared by
 * the growth kernels (growth.c, growth_topology.c).
 *
 * np.maximum / np.minimum / np.clip keep a NaN (C's fmax drops it). norm3 is
 * np.linalg.norm of one row (x + y, then z). flip_geometry is growth_surface._flip_surface's
 * per-edge test on its coordinate columns, operation by operation. */
#ifndef BP_NP_MATH_H
#define BP_NP_MATH_H

#include <math.h>
#include <stdint.h>

#include "vec3.h"

static inline double np_maximum(double a, double b) {
    if (a != a) return a;
    if (b != b) return b;
    return a >= b ? a : b;
}

static inline double np_minimum(double a, double b) {
    if (a != a) return a;
    if (b != b) return b;
    return a <= b ? a : b;
}

static inline double np_clip(double x, double lo, double hi) {
    return np_minimum(np_maximum(x, lo), hi);
}

static inline double norm3(const double *x) {
    return sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
}

/* clipped cosine of the angle at `at` between x and y (_flip_surface's angle, before arccos) */
static inline double cos_at(const double *at, const double *x, const double *y) {
    double a[3], b[3];
    sub3(x, at, a);
    sub3(y, at, b);
    double c = dot3(a, b) / np_maximum(norm3(a) * norm3(b), 1e-300);
    return np_clip(c, -1.0, 1.0);
}

/* Interior edge u-v between (u, v, p) and (v, u, q): whether it passes p != q (the caller),
 * min_length <= |p - q| <= s and the two fold tests (neither new triangle turns against the
 * old pair's normal); then *new_len = |p - q| and the clipped cosines at p and q (the angles
 * the flip compares, before arccos). */
static inline int flip_geometry(const double *X, int64_t u, int64_t v, int64_t p, int64_t q,
                                double s, double lo, double *new_len, double *c1, double *c2) {
    const double *cu = X + 3 * u, *cv = X + 3 * v, *cp = X + 3 * p, *cq = X + 3 * q;
    double d[3];
    sub3(cp, cq, d);
    double len = norm3(d);
    if (!(len >= lo && len <= s)) return 0;
    double n1[3], n2[3], m1[3], m2[3], ref[3]; /* the old pair's normals, the new pair's */
    tri_cross(cu, cv, cp, n1);
    tri_cross(cv, cu, cq, n2);
    tri_cross(cu, cq, cp, m1);
    tri_cross(cq, cv, cp, m2);
    ref[0] = n1[0] + n2[0];
    ref[1] = n1[1] + n2[1];
    ref[2] = n1[2] + n2[2];
    if (!(dot3(m1, ref) > 0 && dot3(m2, ref) > 0)) return 0;
    *new_len = len;
    *c1 = cos_at(cp, cu, cv);
    *c2 = cos_at(cq, cu, cv);
    return 1;
}

#endif
