/* Tropism growth loop (recipes/tropism.py): the whole sequential blend of _grow_loop_python,
 * with the per-point influences of _point_influence and the noise fields they read:
 *
 *   - lattice noise, offset or curl (noise.LatticeNoise.point_evaluator and _coefficients:
 *     the trilinear coefficients of a lattice cell are the cell's rows of the node matrices
 *     times the 24 corner-gradient numbers of its noise cell);
 *   - exact offset noise (noise.point_noise_vector: dot products as sums of two of the twelve
 *     numbers +-f, +-(f - 1));
 *   - exact curl noise (noise.noise_vector(mode="curl") at one point, _perlin_core's
 *     analytic gradient);
 *   - gravity (a constant, weighted and normalized by the caller), light / attractor (toward
 *     a point), repulsion (away from a centre, optional smoothstep falloff).
 *
 * Every float operation is the one the Python code does, in the same order (Python's
 * left-to-right evaluation written out with parentheses; the library is compiled with
 * -ffp-contract=off and no fast-math, so nothing is fused or reassociated): for the same
 * inputs the path is the Python loop's bit for bit. The one step that is not plain Python
 * floats is the lattice cell's matrix product (numpy matmul in _coefficients): here each
 * coefficient is summed over the 24 corner-gradient numbers in index order, from 0.0. The
 * products are exact (the numbers are 0 or +-1). With subdivisions 1, 2, 4 and 8 (the
 * default) the node matrices' entries are dyadic fractions with few bits and the sums came
 * out the same in every order tried; with other subdivisions they equal numpy's where its
 * BLAS accumulates each coefficient in index order, as the venv's OpenBLAS does (measured:
 * tests/core/test_native_tropism.py checks subdivisions 3, 12 and 16 bit for bit). A BLAS
 * summing in another order would change the last bits of those coefficients, and the
 * chaotic walk would then part from the Python loop's after some hundreds of steps.
 *
 * The permutation tables, the gradient table and the node matrices are computed in Python
 * (noise.py) and passed as arrays. Caches (a lattice cell's coefficients) only save work:
 * the values are pure functions of the cell.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#define EPS 1e-12

/* influence kinds (ipar[0]); the caller maps the dataclasses onto them */
enum { KIND_CONST = 0, KIND_TOWARD = 1, KIND_AWAY = 2, KIND_NOISE = 3 };
/* noise modes (ipar[2]) */
enum { MODE_OFFSET = 0, MODE_CURL = 1 };

#define CACHE_BITS 12
#define CACHE_SIZE (1 << CACHE_BITS)

typedef struct {
    int64_t ix, iy, iz, valid;
    double c[24]; /* 8 trilinear coefficients per component, component-major */
} Cell;

typedef struct {
    int64_t kind, has_falloff, mode, k;
    double w, vx, vy, vz, radius, falloff, freq, scale;
    const int64_t *perm; /* 3 x 512: the three components' doubled permutation tables */
    const double *mat;   /* offset: (k^3, 8, 24); curl: (3, k^3, 8, 24); NULL for exact */
    Cell *cells;         /* lattice noise: direct-mapped cache of cells entered */
    const Cell *last;    /* the cell of the previous step */
    /* exact offset noise: the noise cell of the previous step and, per component and
     * corner, the two indices into R that sum to its dot product (point_noise_vector's
     * cell()) */
    int64_t codes_valid, codes_ix, codes_iy, codes_iz;
    int codes[3][8][2];
} Influence;

static int64_t floor_div(int64_t a, int64_t b) { /* Python's a // b for b > 0 */
    int64_t q = a / b;
    if ((a % b) != 0 && a < 0) q -= 1;
    return q;
}

/* LatticeNoise._corner_gradients: g[3 corner + axis][component] of noise cell (X, Y, Z). */
static void corner_gradients(const Influence *f, const double *grad, int64_t X, int64_t Y,
                             int64_t Z, double g[24][3]) {
    for (int m = 0; m < 3; m++) {
        const int64_t *P = f->perm + 512 * m;
        int corner = 0;
        for (int i = 0; i < 2; i++) {
            int64_t a = P[X + i];
            for (int j = 0; j < 2; j++) {
                int64_t b = P[a + Y + j];
                for (int k = 0; k < 2; k++) {
                    int64_t h = P[b + Z + k] & 15;
                    g[3 * corner + 0][m] = grad[3 * h + 0];
                    g[3 * corner + 1][m] = grad[3 * h + 1];
                    g[3 * corner + 2][m] = grad[3 * h + 2];
                    corner++;
                }
            }
        }
    }
}

/* out[i][m] = sum_j rows[i][j] g[j][m], j in order from 0.0 (the matmul of _coefficients).
 * g is 0 or +-1, so each product is exact, +-rows[i][j] or a zero; a zero term leaves the sum
 * unchanged (it starts at +0.0 and round-to-nearest never makes it -0.0), so the terms with
 * g = 0 are skipped and the others added in the same order. */
static void cell_product(const double *rows, double g[24][3], double out[8][3]) {
    for (int m = 0; m < 3; m++) {
        int idx[24], nz = 0;
        double sign[24];
        for (int j = 0; j < 24; j++) {
            if (g[j][m] != 0.0) {
                idx[nz] = j;
                sign[nz++] = g[j][m];
            }
        }
        double acc[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (int t = 0; t < nz; t++) /* eight independent sums, each in order of j */
            for (int i = 0; i < 8; i++) acc[i] += rows[24 * i + idx[t]] * sign[t];
        for (int i = 0; i < 8; i++) out[i][m] = acc[i];
    }
}

/* LatticeNoise._coefficients(ix, iy, iz) into c[24] (component-major). */
static void coefficients(const Influence *f, const double *grad, int64_t ix, int64_t iy,
                         int64_t iz, double *c) {
    int64_t k = f->k;
    int64_t tx = floor_div(ix, k), ty = floor_div(iy, k), tz = floor_div(iz, k);
    double g[24][3];
    corner_gradients(f, grad, tx & 255, ty & 255, tz & 255, g);
    int64_t local = ((ix - tx * k) * k + (iy - ty * k)) * k + (iz - tz * k);
    int64_t cells = k * k * k;
    if (f->mode == MODE_OFFSET) {
        double out[8][3];
        cell_product(f->mat + local * 8 * 24, g, out);
        for (int m = 0; m < 3; m++)
            for (int i = 0; i < 8; i++) c[8 * m + i] = out[i][m];
        return;
    }
    double dx[8][3], dy[8][3], dz[8][3];
    cell_product(f->mat + (0 * cells + local) * 8 * 24, g, dx);
    cell_product(f->mat + (1 * cells + local) * 8 * 24, g, dy);
    cell_product(f->mat + (2 * cells + local) * 8 * 24, g, dz);
    for (int i = 0; i < 8; i++) {
        c[i] = dy[i][2] - dz[i][1];
        c[8 + i] = dz[i][0] - dx[i][2];
        c[16 + i] = dx[i][1] - dy[i][0];
    }
}

/* LatticeNoise.point_evaluator's evaluate. */
static void lattice_noise(Influence *f, const double *grad, double x, double y, double z,
                          double out[3]) {
    double X = x * f->scale, Y = y * f->scale, Z = z * f->scale;
    double fx = floor(X), fy = floor(Y), fz = floor(Z); /* X // 1.0 for finite X */
    double u = X - fx, v = Y - fy, w = Z - fz;
    int64_t ix = (int64_t)fx, iy = (int64_t)fy, iz = (int64_t)fz;
    const Cell *cell = f->last;
    if (cell == NULL || cell->ix != ix || cell->iy != iy || cell->iz != iz) {
        uint64_t hsh = (uint64_t)ix * 73856093u ^ (uint64_t)iy * 19349663u ^
                       (uint64_t)iz * 83492791u;
        Cell *slot = &f->cells[(hsh ^ (hsh >> CACHE_BITS)) & (CACHE_SIZE - 1)];
        if (!slot->valid || slot->ix != ix || slot->iy != iy || slot->iz != iz) {
            coefficients(f, grad, ix, iy, iz, slot->c);
            slot->ix = ix;
            slot->iy = iy;
            slot->iz = iz;
            slot->valid = 1;
        }
        cell = f->last = slot;
    }
    const double *c = cell->c;
    double vw = v * w;
    for (int m = 0; m < 3; m++) {
        const double *q = c + 8 * m; /* a b c d e f g h */
        out[m] = (((q[0] + u * ((q[1] + v * q[4]) + w * (q[5] + v * q[7]))) + v * q[2]) +
                  w * q[3]) +
                 vw * q[6];
    }
}

static double fade(double t) { return ((t * t) * t) * ((t * ((t * 6.0) - 15.0)) + 10.0); }

/* point_noise_vector's cell(ix, iy, iz): codes[m][corner] = the indices a, b with
 * g . (f - corner) = R[a] + R[b] (the gradient's two non-zero axes, in axis order). */
static void offset_codes(Influence *f, const double *grad, int64_t X, int64_t Y, int64_t Z) {
    for (int m = 0; m < 3; m++) {
        const int64_t *P = f->perm + 512 * m;
        int corner = 0;
        for (int i = 0; i < 2; i++) {
            int64_t a = P[X + i];
            for (int j = 0; j < 2; j++) {
                int64_t b = P[a + Y + j];
                for (int k = 0; k < 2; k++) {
                    const double *gr = grad + 3 * (P[b + Z + k] & 15);
                    const int cc[3] = {i, j, k};
                    int n = 0;
                    for (int axis = 0; axis < 3 && n < 2; axis++) {
                        if (gr[axis] != 0.0)
                            f->codes[m][corner][n++] =
                                (gr[axis] > 0.0 ? 0 : 6) + 2 * axis + cc[axis];
                    }
                    corner++;
                }
            }
        }
    }
}

/* noise.point_noise_vector's evaluate (exact offset noise). */
static void exact_offset_noise(Influence *f, const double *grad, double x, double y, double z,
                               double out[3]) {
    x *= f->freq;
    y *= f->freq;
    z *= f->freq;
    double cx = floor(x), cy = floor(y), cz = floor(z);
    double fx = x - cx, fy = y - cy, fz = z - cz;
    int64_t ix = (int64_t)cx, iy = (int64_t)cy, iz = (int64_t)cz;
    if (!f->codes_valid || f->codes_ix != ix || f->codes_iy != iy || f->codes_iz != iz) {
        offset_codes(f, grad, ix & 255, iy & 255, iz & 255);
        f->codes_valid = 1;
        f->codes_ix = ix;
        f->codes_iy = iy;
        f->codes_iz = iz;
    }
    double u = fade(fx), v = fade(fy), w = fade(fz);
    const double R[12] = {fx,  fx - 1.0, fy,  fy - 1.0, fz,  fz - 1.0,
                          -fx, 1.0 - fx, -fy, 1.0 - fy, -fz, 1.0 - fz};
    for (int m = 0; m < 3; m++) {
        /* corners x-major: 000, 001, 010, 011, 100, 101, 110, 111 */
        int(*co)[2] = f->codes[m];
        double dd[8];
        for (int c = 0; c < 8; c++) dd[c] = R[co[c][0]] + R[co[c][1]];
        double x00 = dd[0] + u * (dd[4] - dd[0]);
        double x10 = dd[2] + u * (dd[6] - dd[2]);
        double x01 = dd[1] + u * (dd[5] - dd[1]);
        double x11 = dd[3] + u * (dd[7] - dd[3]);
        double y0 = x00 + v * (x10 - x00);
        double y1 = x01 + v * (x11 - x01);
        out[m] = y0 + w * (y1 - y0);
    }
}

/* _perlin_core(p, perm, want_grad=True)'s gradient at one point (lattice coordinates). */
static void perlin_gradient(const int64_t *P, const double *grad, double px, double py,
                            double pz, double g[3]) {
    double cx = floor(px), cy = floor(py), cz = floor(pz);
    double fx = px - cx, fy = py - cy, fz = pz - cz;
    int64_t X = (int64_t)cx & 255, Y = (int64_t)cy & 255, Z = (int64_t)cz & 255;
    double ux = fade(fx), uy = fade(fy), uz = fade(fz);
    int64_t a[2] = {P[X], P[X + 1]};
    int64_t b[4];
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) b[2 * i + j] = P[a[i] + Y + j];
    const double rx[2] = {fx, fx - 1.0}, ry[2] = {fy, fy - 1.0}, rz[2] = {fz, fz - 1.0};
    double dux = ((30.0 * fx) * fx) * ((fx * (fx - 2.0)) + 1.0);
    double duy = ((30.0 * fy) * fy) * ((fy * (fy - 2.0)) + 1.0);
    double duz = ((30.0 * fz) * fz) * ((fz * (fz - 2.0)) + 1.0);
    const double wx[2] = {1.0 - ux, ux}, wy[2] = {1.0 - uy, uy}, wz[2] = {1.0 - uz, uz};
    const double dwx[2] = {-dux, dux}, dwy[2] = {-duy, duy}, dwz[2] = {-duz, duz};
    double g0 = 0.0, g1 = 0.0, g2 = 0.0;
    for (int i = 0; i < 2; i++) {
        for (int j = 0; j < 2; j++) {
            for (int k = 0; k < 2; k++) {
                const double *gr = grad + 3 * (P[b[2 * i + j] + Z + k] & 15);
                double gx = gr[0], gy = gr[1], gz = gr[2];
                double dot = ((gx * rx[i]) + (gy * ry[j])) + (gz * rz[k]);
                double wyz = wy[j] * wz[k];
                double wxz = wx[i] * wz[k];
                double wxy = wx[i] * wy[j];
                double w = wx[i] * wyz;
                g0 = g0 + (((dwx[i] * wyz) * dot) + (w * gx));
                g1 = g1 + (((dwy[j] * wxz) * dot) + (w * gy));
                g2 = g2 + (((dwz[k] * wxy) * dot) + (w * gz));
            }
        }
    }
    g[0] = g0;
    g[1] = g1;
    g[2] = g2;
}

/* noise.noise_vector([[x, y, z]], freq, seed, mode="curl")[0]. */
static void exact_curl_noise(const Influence *f, const double *grad, double x, double y,
                             double z, double out[3]) {
    double px = x * f->freq, py = y * f->freq, pz = z * f->freq;
    double g1[3], g2[3], g3[3];
    perlin_gradient(f->perm, grad, px, py, pz, g1);
    perlin_gradient(f->perm + 512, grad, px, py, pz, g2);
    perlin_gradient(f->perm + 1024, grad, px, py, pz, g3);
    out[0] = g3[1] - g2[2];
    out[1] = g1[2] - g3[0];
    out[2] = g2[0] - g1[1];
}

/* _point_influence(inf, seed, raw)(x, y, z). */
static void influence(Influence *f, const double *grad, int64_t raw, double x, double y,
                      double z, double out[3]) {
    if (f->kind == KIND_CONST) {
        out[0] = f->vx;
        out[1] = f->vy;
        out[2] = f->vz;
        return;
    }
    if (f->kind == KIND_TOWARD || f->kind == KIND_AWAY) {
        double dx, dy, dz;
        if (f->kind == KIND_TOWARD) {
            dx = f->vx - x;
            dy = f->vy - y;
            dz = f->vz - z;
        } else {
            dx = x - f->vx;
            dy = y - f->vy;
            dz = z - f->vz;
        }
        double n = sqrt(((dx * dx) + (dy * dy)) + (dz * dz));
        if (n <= EPS) {
            out[0] = out[1] = out[2] = 0.0;
            return;
        }
        double s = f->w / n;
        if (f->kind == KIND_AWAY && f->has_falloff) {
            double t = (n - f->radius) / f->falloff;
            t = (0.0 > t) ? 0.0 : t; /* Python's max(t, 0.0), then min(., 1.0) */
            t = (1.0 < t) ? 1.0 : t;
            s *= 1.0 - (t * t) * (3.0 - 2.0 * t);
        }
        out[0] = dx * s;
        out[1] = dy * s;
        out[2] = dz * s;
        return;
    }
    double a[3];
    if (f->mat != NULL)
        lattice_noise(f, grad, x, y, z, a);
    else if (f->mode == MODE_OFFSET)
        exact_offset_noise(f, grad, x, y, z, a);
    else
        exact_curl_noise(f, grad, x, y, z, a);
    if (raw) {
        out[0] = a[0];
        out[1] = a[1];
        out[2] = a[2];
        return;
    }
    double n = sqrt(((a[0] * a[0]) + (a[1] * a[1])) + (a[2] * a[2]));
    if (n <= EPS) {
        out[0] = out[1] = out[2] = 0.0;
        return;
    }
    double s = f->w / n;
    out[0] = a[0] * s;
    out[1] = a[1] * s;
    out[2] = a[2] * s;
}

/* _grow_loop_python: fill dirs (n, 3) and pos (n, 3) (the tip after steps 1..n).
 * n_inf influences, each ipar[4] = (kind, has_falloff, mode, k), dpar[8] = (w, vx, vy, vz,
 * radius, falloff, freq, scale), perms[3 * 512] (noise only), mats[] the address of its node
 * matrices (lattice noise) or 0; grad (16, 3) the gradient table. raw: one influence, whose
 * noise vector is used unnormalized. Returns 0, or -1 when memory ran out (nothing written
 * that the caller keeps: it then runs the Python loop). */
int64_t bp_tropism_grow(int64_t n_inf, const int64_t *ipar, const double *dpar,
                        const int64_t *perms, const int64_t *mats, const double *grad,
                        int64_t raw, const double *p0, const double *l0, int64_t n, double d,
                        double w, double *dirs, double *pos) {
    Influence *infs = calloc((size_t)(n_inf > 0 ? n_inf : 1), sizeof(Influence));
    if (infs == NULL) return -1;
    int64_t status = 0;
    for (int64_t q = 0; q < n_inf; q++) {
        Influence *f = &infs[q];
        f->kind = ipar[4 * q + 0];
        f->has_falloff = ipar[4 * q + 1];
        f->mode = ipar[4 * q + 2];
        f->k = ipar[4 * q + 3];
        f->w = dpar[8 * q + 0];
        f->vx = dpar[8 * q + 1];
        f->vy = dpar[8 * q + 2];
        f->vz = dpar[8 * q + 3];
        f->radius = dpar[8 * q + 4];
        f->falloff = dpar[8 * q + 5];
        f->freq = dpar[8 * q + 6];
        f->scale = dpar[8 * q + 7];
        f->perm = perms + 3 * 512 * q;
        f->mat = (const double *)(intptr_t)mats[q];
        if (f->kind == KIND_NOISE && f->mat != NULL) {
            f->cells = calloc(CACHE_SIZE, sizeof(Cell));
            if (f->cells == NULL) {
                status = -1;
                goto done;
            }
        }
    }
    {
        double lw = 1.0 - w;
        double x = p0[0], y = p0[1], z = p0[2];
        double lx = l0[0], ly = l0[1], lz = l0[2];
        for (int64_t i = 0; i < n; i++) {
            double gx, gy, gz, a[3];
            if (n_inf == 1) {
                influence(&infs[0], grad, raw, x, y, z, a);
                gx = a[0];
                gy = a[1];
                gz = a[2];
            } else {
                gx = gy = gz = 0.0;
                for (int64_t q = 0; q < n_inf; q++) {
                    influence(&infs[q], grad, 0, x, y, z, a);
                    gx += a[0];
                    gy += a[1];
                    gz += a[2];
                }
            }
            double gn = sqrt(((gx * gx) + (gy * gy)) + (gz * gz));
            double bx, by, bz;
            if (gn > EPS) {
                double s = w / gn;
                bx = lw * lx + gx * s;
                by = lw * ly + gy * s;
                bz = lw * lz + gz * s;
            } else {
                bx = lw * lx;
                by = lw * ly;
                bz = lw * lz;
            }
            double bn = sqrt(((bx * bx) + (by * by)) + (bz * bz));
            if (bn > EPS) {
                lx = bx / bn;
                ly = by / bn;
                lz = bz / bn;
            }
            x += d * lx;
            y += d * ly;
            z += d * lz;
            dirs[3 * i + 0] = lx;
            dirs[3 * i + 1] = ly;
            dirs[3 * i + 2] = lz;
            pos[3 * i + 0] = x;
            pos[3 * i + 1] = y;
            pos[3 * i + 2] = z;
        }
    }
done:
    for (int64_t q = 0; q < n_inf; q++) free(infs[q].cells);
    free(infs);
    return status;
}
