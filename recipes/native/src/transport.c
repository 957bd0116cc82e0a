/* Rotation-minimizing transport of a frame along known tangents: recipes/propagate.py's
 * transport_frames in C, one pass over the steps.
 *
 * bp_transport_frames mirrors _transport_frames_numpy once the first normal r0 is known (the
 * caller computes it with the same numpy code: it may raise InvalidInput): _normalize of the
 * tangents, any_perpendicular (the reference normals), minimal_rotation_quat between
 * consecutive tangents (its half turn for opposite ones), quat_rotate, the carried reference's
 * projection and _normalize, _signed_angle, the cumulative sum of the angles, _rotate_about,
 * the final re-orthogonalization with _normalize and the binormals T x N. The numpy code does
 * these as whole-array passes with (n, 3) temporaries (seven np.cross calls among them); here
 * each step keeps the previous tangent and reference in registers.
 *
 * Every float operation is numpy's, in numpy's order, checked on this numpy build
 * (tests/core/test_native_transport.py, bit for bit):
 *   - np.linalg.norm(v, axis=-1) is sqrt(add.reduce(v * v)), summed left to right for these
 *     short rows: ((x0 x0 + x1 x1) + x2 x2) (+ x3 x3 for quaternions);
 *   - np.einsum("ij,ij->i", a, b) sums its two-lane loop as (a0 b0 + a2 b2) + a1 b1, each
 *     lane from +0.0 (a zero sum is +0, never -0: atan2(+-0, x < 0) is +-pi);
 *   - np.cross(a, b) is (a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0);
 *   - np.maximum(n, EPS) keeps a NaN norm (NaN in, NaN out, as numpy);
 *   - np.cumsum is sequential from the first element; psi[i] = psi0 + cumsum[i - 1];
 *   - np.arctan2 / np.cos / np.sin are the C library's atan2 / cos / sin on this build
 *     (a numpy whose float64 trigonometry is its own SIMD code would differ in the last bit).
 * The library is compiled with -ffp-contract=off and no fast-math, so nothing is fused or
 * reassociated. Arrays are (n, 3) float64, C order.
 */
#include <math.h>
#include <stdint.h>

#include "vec3.h"

#define EPS 1e-12

/* dot3, cross3: np.einsum("ij,ij->i") and np.cross for one row (vec3.h). */

/* np.maximum(n, EPS) for a norm n >= 0 or NaN. */
static double floor_eps(double n) { return (n > EPS || n != n) ? n : EPS; }

/* _normalize for one 3-row, from v into out (may alias). */
static void normalize3(const double *v, double *out) {
    double d = floor_eps(sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]));
    out[0] = v[0] / d;
    out[1] = v[1] / d;
    out[2] = v[2] / d;
}

/* _normalize for one quaternion, in place. */
static void normalize4(double *q) {
    double d = floor_eps(sqrt(((q[0] * q[0] + q[1] * q[1]) + q[2] * q[2]) + q[3] * q[3]));
    q[0] /= d;
    q[1] /= d;
    q[2] /= d;
    q[3] /= d;
}

/* any_perpendicular for one unit row t. */
static void any_perpendicular(const double *t, double *out) {
    double sign = t[2] >= 0.0 ? 1.0 : -1.0;
    double a = -1.0 / (sign + t[2]);
    double b = (t[0] * t[1]) * a;
    out[0] = 1.0 + (sign * (t[0] * t[0])) * a;
    out[1] = sign * b;
    out[2] = (-sign) * t[0];
}

/* _signed_angle for one row: arctan2((a x b) . axis, a . b). */
static double signed_angle(const double *a, const double *b, const double *axis) {
    double c[3];
    cross3(a, b, c);
    return atan2(dot3(c, axis), dot3(a, b));
}

/* transport_frames' arrays: tangents (n, 3) as given (n >= 1), r0 (3,) the unit first normal
 * (already normal to the first unit tangent); writes tan, normals and binormals (n, 3). */
void bp_transport_frames(const double *tangents, int64_t n, const double *r0, double *tan,
                         double *normals, double *binormals) {
    double prev_t[3], prev_ref[3], ref[3];
    double psi0 = 0.0, cs = 0.0;
    for (int64_t i = 0; i < n; i++) {
        double *t = tan + 3 * i;
        normalize3(tangents + 3 * i, t);
        any_perpendicular(t, ref);
        double psi;
        if (i == 0) {
            psi0 = signed_angle(ref, r0, t);
            psi = psi0;
        } else {
            /* minimal_rotation_quat(prev_t, t) */
            double q[4], c = dot3(prev_t, t);
            q[0] = 1.0 + c;
            if (q[0] < 1e-12) { /* opposite: a half turn about any_perpendicular(prev_t) */
                q[0] = 0.0;
                q[1] = prev_ref[0];
                q[2] = prev_ref[1];
                q[3] = prev_ref[2];
            } else {
                cross3(prev_t, t, q + 1);
            }
            normalize4(q);
            /* quat_rotate(q, prev_ref): v + 2 (w (u x v) + u x (u x v)) */
            double uv[3], uuv[3], carried[3];
            cross3(q + 1, prev_ref, uv);
            cross3(q + 1, uv, uuv);
            for (int k = 0; k < 3; k++)
                carried[k] = prev_ref[k] + 2.0 * (q[0] * uv[k] + uuv[k]);
            double dd = dot3(carried, t);
            for (int k = 0; k < 3; k++) carried[k] = carried[k] - dd * t[k];
            normalize3(carried, carried);
            double delta = signed_angle(ref, carried, t);
            cs = (i == 1) ? delta : cs + delta;
            psi = psi0 + cs;
        }
        /* _rotate_about(ref, t, psi), then the projection off t and _normalize */
        double cp = cos(psi), sp = sin(psi), cr[3], *nv = normals + 3 * i;
        cross3(t, ref, cr);
        double dd = dot3(t, ref);
        for (int k = 0; k < 3; k++) nv[k] = (ref[k] * cp + cr[k] * sp) + (t[k] * dd) * (1.0 - cp);
        double dn = dot3(nv, t);
        for (int k = 0; k < 3; k++) nv[k] = nv[k] - dn * t[k];
        normalize3(nv, nv);
        cross3(t, nv, binormals + 3 * i);
        for (int k = 0; k < 3; k++) {
            prev_t[k] = t[k];
            prev_ref[k] = ref[k];
        }
    }
}
