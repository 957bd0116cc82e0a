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

typedef struct {
    double lo; /* the box's lower x */
    int64_t s;
} Start;

static int by_lower_x(const void *x, const void *y) {
    const Start *a = (const Start *)x, *b = (const Start *)y;
    if (a->lo < b->lo) return -1;
    if (a->lo > b->lo) return 1;
    return (a->s > b->s) - (a->s < b->s);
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
    double *box = malloc((size_t)nseg * 4 * sizeof(double)); /* x lo, x hi, y lo, y hi */
    Start *order = malloc((size_t)nseg * sizeof(Start));
    if (!box || !order) {
        free(box), free(order);
        return BP_NO_MEMORY;
    }
    for (int64_t s = 0; s < nseg; s++) {
        const double *a = P + 2 * s, *b = P + 2 * ((s + 1) % m);
        double *q = box + 4 * s;
        q[0] = a[0] < b[0] ? a[0] : b[0];
        q[1] = a[0] < b[0] ? b[0] : a[0];
        q[2] = a[1] < b[1] ? a[1] : b[1];
        q[3] = a[1] < b[1] ? b[1] : a[1];
        order[s].lo = q[0];
        order[s].s = s;
    }
    qsort(order, (size_t)nseg, sizeof(Start), by_lower_x);
    int64_t nh = 0, nu = 0;
    for (int64_t k = 0; k < nseg; k++) {
        int64_t s = order[k].s;
        const double *bs = box + 4 * s;
        for (int64_t k2 = k + 1; k2 < nseg && order[k2].lo <= bs[1]; k2++) {
            int64_t t = order[k2].s;
            const double *bt = box + 4 * t;
            if (bt[2] > bs[3] || bs[2] > bt[3]) continue; /* boxes apart in y */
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
    free(box), free(order);
    counts[0] = nh, counts[1] = nu;
    return 0;
}
