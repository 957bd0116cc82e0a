/* Three-vectors as numpy computes them row by row, shared by the kernels (recipes/native).
 *
 * dot3 is np.einsum("ij,ij->i", a, b) for one row: two lanes from +0.0, (0 + a0 b0 + a2 b2)
 * and (0 + a1 b1), then added. The +0.0 start only shows in the sign of a zero (all products
 * -0 sum to +0, which atan2 tells apart): written as the plain sum plus 0.0 (not folded away
 * without -fno-signed-zeros). cross3 is np.cross for one row; sub3 a row difference;
 * tri_cross a triangle's normal from two of them. */
#ifndef BP_VEC3_H
#define BP_VEC3_H

static inline double dot3(const double *a, const double *b) {
    return ((a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]) + 0.0;
}

static inline void cross3(const double *a, const double *b, double *out) {
    double c0 = a[1] * b[2] - a[2] * b[1];
    double c1 = a[2] * b[0] - a[0] * b[2];
    double c2 = a[0] * b[1] - a[1] * b[0];
    out[0] = c0;
    out[1] = c1;
    out[2] = c2;
}

static inline void sub3(const double *x, const double *y, double *o) {
    o[0] = x[0] - y[0];
    o[1] = x[1] - y[1];
    o[2] = x[2] - y[2];
}

/* (b - a) x (c - a): the normal of triangle (a, b, c), as np.cross of the two differences */
static inline void tri_cross(const double *a, const double *b, const double *c, double *out) {
    double x[3], y[3];
    sub3(b, a, x);
    sub3(c, a, y);
    cross3(x, y, out);
}

#endif
