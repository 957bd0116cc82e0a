/* A polyline's self-intersections (recipes/intersect.py, polyline_self_intersections): the
 * segment pairs whose closed boxes overlap, found by a sweep over the boxes' lower x, each
 * decided here where the orientation filter is certain and handed back otherwise.
 *
 * Segment s runs from P[s] to P[s + 1] (and the last, for a closed polyline, from P[m - 1]
 * to P[0]); P is (m, 2) float64, C order. Two closed segments that meet have overlapping
 * closed boxes (exact comparisons), so the sweep misses no pair; the answer for a pair does
 * not depend on how it was found. The orientation of a -> b -> c is the sign of
 * (ax - cx)(by - cy) - (ay - cy)(bx - cx) in float64 with Shewchuk's static bound
 * ((3 + 16 eps) eps times the two products' magnitudes, eps = 2^-53; Shewchuk 1997, as
 * intersect.orient2d): beyond it the float sign is the exact sign. A pair is decided here
 * only when every orientation it needs is beyond the bound (then no orientation is zero, so
 * no touching case arises):
 * - two segments that share no end in the numbering (not s and s + 1, nor the closed
 *   polyline's last and first): they cross iff each one's ends lie strictly on both sides
 *   of the other (Cormen et al., sec. 33.1);
 * - neighbours: they fold back over each other only when their three points are collinear,
 *   so a certain nonzero turn settles that they do not.
 * Every other pair (a zero or uncertain orientation) goes to the caller, which decides it
 * exactly (intersect.segments_intersect_2d, or the fold test). Built with
 * -ffp-contract=off: each product is rounded as numpy rounds it.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define BP_NO_MEMORY (-2)

/* Shewchuk's ccwerrboundA, (3 + 16 eps) eps with eps = 2^-53 */
static const double ERRBOUND_A = (3.0 + 16.0 * 0x1p-53) * 0x1p-53;

/* The orientation of a -> b -> c: +1, -1, or 0 where the float filter cannot tell (the
 * caller then decides exactly). */
static int orient(const double *a, const double *b, const double *c) {
    double detleft = (a[0] - c[0]) * (b[1] - c[1]);
    double detright = (a[1] - c[1]) * (b[0] - c[0]);
    double det = detleft - detright;
    double bound = ERRBOUND_A * ((detleft < 0 ? -detleft : detleft) +
                                 (detright < 0 ? -detright : detright));
    if (det > bound) return 1;
    if (-det > bound) return -1;
    return 0;
}

/* A segment's box, kept in the sweep's order so that the scan reads memory in order. */
typedef struct {
    double xlo, xhi, ylo, yhi;
    int64_t s;
} Box;

/* A finite double's bits as an unsigned key in the same order (negatives flipped; -0.0 just
 * before 0.0, which compare equal: any order of equal values serves the sweep). */
static uint64_t order_key(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return (u >> 63) ? ~u : u | 0x8000000000000000ull;
}

/* The segments' indices by their boxes' lower x (key, index pairs; LSD radix sort, a byte a
 * pass, passes where every key has the same byte skipped). Returns 0 or BP_NO_MEMORY. */
static int sort_by_key(uint64_t *key, int64_t *idx, int64_t n) {
    uint64_t *k2 = malloc((size_t)n * sizeof(uint64_t));
    int64_t *i2 = malloc((size_t)n * sizeof(int64_t));
    if (!k2 || !i2) {
        free(k2), free(i2);
        return BP_NO_MEMORY;
    }
    for (int shift = 0; shift < 64; shift += 8) {
        int64_t count[257] = {0};
        for (int64_t j = 0; j < n; j++) count[((key[j] >> shift) & 255) + 1]++;
        int one = 0;
        for (int d = 1; d <= 256; d++) one |= count[d] == n;
        if (one) continue; /* every key has this byte */
        for (int d = 0; d < 256; d++) count[d + 1] += count[d];
        for (int64_t j = 0; j < n; j++) {
            int64_t at = count[(key[j] >> shift) & 255]++;
            k2[at] = key[j], i2[at] = idx[j];
        }
        memcpy(key, k2, (size_t)n * sizeof(uint64_t));
        memcpy(idx, i2, (size_t)n * sizeof(int64_t));
    }
    free(k2), free(i2);
    return 0;
}

/* The pairs (i < j) that certainly meet into hits (2 per pair, up to hcap pairs) and those
 * left to the caller into unsure (up to ucap pairs); counts[0], counts[1]: how many of each
 * there are (a count above its cap: call again with that room). Returns 0, or BP_NO_MEMORY.
 * m >= 2. Coordinates must be finite (the caller checks). */
int64_t bp_polyline_crossings(const double *P, int64_t m, int64_t closed, int64_t *hits,
                              int64_t hcap, int64_t *unsure, int64_t ucap, int64_t *counts) {
    int64_t nseg = closed ? m : m - 1;
    counts[0] = counts[1] = 0;
    if (nseg < 2) return 0;
    Box *box = malloc((size_t)nseg * sizeof(Box)), *order = malloc((size_t)nseg * sizeof(Box));
    uint64_t *key = malloc((size_t)nseg * sizeof(uint64_t));
    int64_t *idx = malloc((size_t)nseg * sizeof(int64_t));
    int ok = box && order && key && idx;
    for (int64_t s = 0; ok && s < nseg; s++) {
        const double *a = P + 2 * s, *b = P + 2 * ((s + 1) % m);
        Box *q = box + s;
        q->xlo = a[0] < b[0] ? a[0] : b[0];
        q->xhi = a[0] < b[0] ? b[0] : a[0];
        q->ylo = a[1] < b[1] ? a[1] : b[1];
        q->yhi = a[1] < b[1] ? b[1] : a[1];
        q->s = s;
        key[s] = order_key(q->xlo);
        idx[s] = s;
    }
    ok = ok && sort_by_key(key, idx, nseg) == 0;
    for (int64_t k = 0; ok && k < nseg; k++) order[k] = box[idx[k]];
    free(box), free(key), free(idx);
    if (!ok) {
        free(order);
        return BP_NO_MEMORY;
    }
    int64_t nh = 0, nu = 0;
    for (int64_t k = 0; k < nseg; k++) {
        const Box *bs = order + k;
        int64_t s = bs->s;
        for (const Box *bt = bs + 1; bt < order + nseg && bt->xlo <= bs->xhi; bt++) {
            if (bt->ylo > bs->yhi || bs->ylo > bt->yhi) continue; /* boxes apart in y */
            int64_t t = bt->s;
            int64_t i = s < t ? s : t, j = s < t ? t : s;
            const double *p0 = P + 2 * i, *p1 = P + 2 * ((i + 1) % m);
            const double *q0 = P + 2 * j, *q1 = P + 2 * ((j + 1) % m);
            int adjacent = j == i + 1 || (closed && i == 0 && j == nseg - 1);
            int decided, hit = 0;
            if (adjacent) {
                /* the turn at the shared point: first segment's start, shared, second's end */
                const double *A = j == i + 1 ? p0 : q0, *B = j == i + 1 ? p1 : q1;
                const double *C = j == i + 1 ? q1 : p1;
                decided = orient(A, B, C) != 0;
            } else {
                int d1 = orient(q0, q1, p0), d2 = orient(q0, q1, p1);
                int d3 = orient(p0, p1, q0), d4 = orient(p0, p1, q1);
                decided = d1 && d2 && d3 && d4;
                hit = decided && d1 != d2 && d3 != d4;
            }
            int64_t *dst = !decided ? unsure : hit ? hits : NULL;
            int64_t *n = !decided ? &nu : &nh;
            int64_t cap = !decided ? ucap : hcap;
            if (dst == NULL) continue;
            if (*n < cap) dst[2 * *n] = i, dst[2 * *n + 1] = j;
            (*n)++;
        }
    }
    free(order);
    counts[0] = nh, counts[1] = nu;
    return 0;
}
