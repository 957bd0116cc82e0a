/* Differential growth's per-iteration work (recipes/growth_forces.py, growth_surface.py,
 * growth_curve.py): each kernel mirrors one numpy function, named at the kernel, and gives
 * its arrays bit for bit.
 *
 *   - bp_growth_pairs: scipy's cKDTree.query_pairs(r, output_type="ndarray") on a tree built
 *     by scipy (its node buffer, indices and bounds from cKDTree.__getstate__), the same
 *     dual-tree walk (scipy/spatial/ckdtree/src/query_pairs.cxx, rectangle.h, distance.h of
 *     scipy 1.18: the rectangle tracker's pushes and pops, the point distances), so the pairs
 *     come out in query_pairs' order, which is the order the forces are summed in; then the
 *     caller's filter (pairs that are mesh edges, or curve neighbours) on the way out, and
 *     optionally the repulsion of those pairs summed as they come out. The walk skips only
 *     what cannot emit a pair (node and point boxes beyond r, an exact test: see far()).
 *   - bp_growth_pairs_built: the same on the tree cKDTree(X) builds, built here (scipy's
 *     build.cxx with libstdc++'s nth_element and partition; bp_growth_kdtree gives it alone).
 *     The caller checks the walk and the build against scipy once per process
 *     (growth_forces._pairs_native_ok) and takes scipy's tree or query_pairs where they
 *     part (another scipy, another C++ library).
 *   - bp_growth_repulsion, bp_growth_springs, bp_growth_smoothing: _repulsion_forces,
 *     _spring_forces, _smoothing_forces; np.bincount's sums run in array order from 0.0, the
 *     two bincounts of a component are kept apart and subtracted (or added) at the end.
 *   - bp_growth_limit (_limit_short), bp_growth_clamp (_clamp), bp_growth_step (_step: the
 *     velocity update and its clamp), bp_growth_rest (_grow_rest).
 *   - bp_growth_split_mark / bp_growth_split_apply: growth_surface._split_surface with its
 *     _update_edges; bp_growth_flip_test / bp_growth_flip_apply: _flip_surface. The flip
 *     test's arccos stays numpy's (its SIMD arccos differs from libm's acos on some CPUs): the
 *     first kernel gives the clipped cosines of the edges that pass every other test, the
 *     caller takes np.arccos, the second kernel goes on. growth_topology.c runs all of one
 *     iteration's rounds in one call where np.arccos is libm's acos (checked once).
 *
 * Floating point: each number is the numpy expression's, operation by operation, in its
 * order (built with -ffp-contract=off and no fast-math): np.linalg.norm of rows adds x + y
 * then z, np.einsum("ij,ij->i") x + z then y (growth_forces' docstrings), np.maximum /
 * np.minimum / np.clip keep a NaN. Integers (edge tables, faces) are the same by
 * construction. Sizes the caller cannot know beforehand come back as counts; kernels that
 * allocate return BP_NO_MEMORY (-2) when malloc fails and the caller raises.
 */
#define _DEFAULT_SOURCE /* sysconf, madvise */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#if !defined(_WIN32)
#include <sys/mman.h>
#endif

#include "buffers.h"
#include "np_math.h"
#include "threads.h"
#include "vec3.h"

#define BP_NO_MEMORY (-2)

/* ============================================================ query_pairs ============= */

/* scipy's ckdtreenode (ckdtree_decl.h): 9 words; the pointers are stale in a copied buffer,
 * the walk follows _less / _greater (node indices). */
typedef struct {
    int64_t split_dim;
    int64_t children;
    double split;
    int64_t start_idx;
    int64_t end_idx;
    int64_t less_ptr;
    int64_t greater_ptr;
    int64_t less;
    int64_t greater;
} KDNode;

typedef struct {
    int64_t which, split_dim;
    double min_along_dim, max_along_dim, min_distance, max_distance;
} RRItem;

#define MAXM 8

typedef struct {
    const KDNode *nodes;
    const double *data;
    const double *sorted; /* m == 3: the points in tree order (data[indices[i]] at row i) */
    const double *box;    /* m == 3: per node (leaves only), the points' min x, y, z, max */
    int64_t *js;          /* m == 3: two rows of the largest leaf's points + 2 (js, hits) */
    int64_t largest;
    const int64_t *indices;
    int64_t m;
    /* rectangles: [0] is rect1, [1] rect2 */
    double mins[2][MAXM], maxes[2][MAXM];
    double upper_bound, epsfac, min_distance, max_distance, inaccurate_distance_limit;
    RRItem *stack;
    int64_t stack_size, stack_max;
    int failed;
    /* output filter: 0 none, 1 mesh edges (rowptr / nbr: edges from each vertex to larger
     * ones, sorted), 2 curve neighbours (gap 1 or n - 1) */
    int64_t mode, n;
    const int32_t *rowptr, *nbr;
    int64_t *out;
    int64_t count, cap;
    /* repulsion summed on the way out (growth_forces._repulsion_forces on the same pairs, in
     * their order), or rep == NULL */
    double *rep, *neg, R, k;
    /* the parallel walk (walk_parallel): collect != 0 records node pairs as tasks instead of
     * walking them; recording (a task running) records each pair in recs instead */
    int collect, recording;
    int64_t task_points;
    struct Task *tasks;
    int64_t ntasks, tasks_cap;
    struct Rec *recs;
    int64_t nrecs, recs_cap;
} Walk;

/* A pair as a task found it: tree positions (lo's, hi's), whether within R, its force. */
typedef struct Rec {
    int32_t plo, phi;
    int32_t near, pad_;
    double f[3];
} Rec;

/* A node pair the walk reached, with the rectangle tracker's state there: walked alone, it
 * emits what the whole walk emits at that point (the stack only undoes pushes). Its pairs
 * land in thread `thread`'s records [start, end). */
typedef struct Task {
    int64_t a, b;
    double mins[2][MAXM], maxes[2][MAXM], min_distance, max_distance;
    int64_t thread, start, end;
} Task;

/* fmax (C99: the other operand when one is NaN), inline */
static inline double fmax_(double a, double b) {
    return (a > b || b != b) ? a : b;
}

/* PlainDist1D::interval_interval, squared (BaseMinkowskiDistP2::interval_interval_p) */
static inline void interval_p2(const Walk *w, int64_t k, double *mn, double *mx) {
    double a = fmax_(0., fmax_(w->mins[0][k] - w->maxes[1][k], w->mins[1][k] - w->maxes[0][k]));
    double b = fmax_(w->maxes[0][k] - w->mins[1][k], w->maxes[1][k] - w->mins[0][k]);
    *mn = a * a;
    *mx = b * b;
}

/* BaseMinkowskiDistP2::rect_rect_p */
static void rect_rect_p2(const Walk *w, double *mn, double *mx) {
    *mn = 0.;
    *mx = 0.;
    for (int64_t i = 0; i < w->m; ++i) {
        double a, b;
        interval_p2(w, i, &a, &b);
        *mn += a;
        *mx += b;
    }
}

/* RectRectDistanceTracker::push (LESS = 1, GREATER = 2) */
static void push(Walk *w, int64_t which, int64_t direction, int64_t split_dim, double split_val) {
    int64_t r = which == 1 ? 0 : 1;
    if (w->stack_size == w->stack_max) {
        int64_t cap = w->stack_max * 2;
        RRItem *s = (RRItem *)realloc(w->stack, (size_t)cap * sizeof(RRItem));
        if (s == NULL) {
            w->failed = 1;
            return;
        }
        w->stack = s;
        w->stack_max = cap;
    }
    RRItem *item = &w->stack[w->stack_size++];
    item->which = which;
    item->split_dim = split_dim;
    item->min_distance = w->min_distance;
    item->max_distance = w->max_distance;
    item->min_along_dim = w->mins[r][split_dim];
    item->max_along_dim = w->maxes[r][split_dim];
    /* scipy computes min1..max2 first and then ORs the tests; the first test alone (true
     * in practice: the limit is the root's max distance) decides without them */
    double min1 = 0, max1 = 0, min2 = 0, max2 = 0;
    double lim = w->inaccurate_distance_limit;
    int sub = w->min_distance < lim || w->max_distance < lim;
    if (!sub) interval_p2(w, split_dim, &min1, &max1);
    if (direction == 1)
        w->maxes[r][split_dim] = split_val;
    else
        w->mins[r][split_dim] = split_val;
    if (!sub) {
        interval_p2(w, split_dim, &min2, &max2);
        sub = sub || ((min1 != 0 && min1 < lim) || max1 < lim);
        sub = sub || ((min2 != 0 && min2 < lim) || max2 < lim);
    }
    if (sub) {
        rect_rect_p2(w, &w->min_distance, &w->max_distance);
    } else {
        w->min_distance += (min2 - min1);
        w->max_distance += (max2 - max1);
    }
}

static void pop(Walk *w) {
    if (w->failed) return; /* a push that failed left nothing to pop; the walk is abandoned */
    RRItem *item = &w->stack[--w->stack_size];
    w->min_distance = item->min_distance;
    w->max_distance = item->max_distance;
    int64_t r = item->which == 1 ? 0 : 1;
    w->mins[r][item->split_dim] = item->min_along_dim;
    w->maxes[r][item->split_dim] = item->max_along_dim;
}

/* add_ordered_pair(indices[pi], indices[pj]), then the caller's filter; pi, pj are tree
 * positions (mode 1 looks the edge up among pi's neighbours, in tree positions too) */
/* a pair's force f, on hi (tree position phi) into rep and on lo (plo) into neg */
static inline void add_force(Walk *w, int64_t plo, int64_t phi, const double *f) {
    double *rh = w->rep + 3 * phi, *nl = w->neg + 3 * plo;
    for (int c = 0; c < 3; ++c) {
        rh[c] += f[c];
        nl[c] += f[c];
    }
}

/* a pair that stays: written out (where out has room), and with rep its repulsion as
 * _repulsion_forces takes it: d = X[hi] - X[lo], the force on hi summed in rep, on lo in neg,
 * in pair order. plo, phi: the tree positions of lo and hi. The positions are read from the
 * tree-ordered copy and the sums kept in tree order (walk scatters them back): each vertex
 * takes the same additions in the same order as in X's order, with neighbours close by. In
 * a task (recording) the pair and its force are recorded; walk_parallel does the rest, in
 * order. */
static inline void out_pair(Walk *w, int64_t lo, int64_t hi, int64_t plo, int64_t phi) {
    double f0 = 0, f1 = 0, f2 = 0;
    int near = 0;
    if (w->rep != NULL) {
        const double *S = w->sorted;
        const double *a = S + 3 * plo, *b = S + 3 * phi;
        double d0 = b[0] - a[0], d1 = b[1] - a[1], d2 = b[2] - a[2];
        double ln = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        if (ln < w->R && ln > 1e-300) {
            double g = w->k * (w->R - ln) / ln;
            f0 = d0 * g;
            f1 = d1 * g;
            f2 = d2 * g;
            near = 1;
        }
    }
    if (w->recording) {
        if (w->nrecs == w->recs_cap &&
            !grow((void **)&w->recs, &w->recs_cap, w->nrecs + 1, sizeof(Rec))) {
            w->failed = 1;
            return;
        }
        Rec *r = &w->recs[w->nrecs++];
        r->plo = (int32_t)plo;
        r->phi = (int32_t)phi;
        r->near = near;
        r->f[0] = f0;
        r->f[1] = f1;
        r->f[2] = f2;
        return;
    }
    if (w->count < w->cap) {
        w->out[2 * w->count] = lo;
        w->out[2 * w->count + 1] = hi;
    }
    w->count++;
    if (near) {
        const double f[3] = {f0, f1, f2};
        add_force(w, plo, phi, f);
    }
}

static inline void emit(Walk *w, int64_t pi, int64_t pj) {
    int64_t i = w->indices[pi], j = w->indices[pj];
    int64_t lo = i < j ? i : j, hi = i < j ? j : i;
    int64_t plo = i < j ? pi : pj, phi = i < j ? pj : pi;
    if (w->mode == 1) {
        const int32_t *nb = w->nbr;
        for (int32_t t = w->rowptr[pi], end = w->rowptr[pi + 1]; t < end; ++t)
            if (nb[t] == pj) return;
    } else if (w->mode == 2) {
        int64_t gap = hi - lo;
        if (gap == 1 || gap == w->n - 1) return;
    }
    out_pair(w, lo, hi, plo, phi);
}

/* pi's hits hit[0..nh) among the tree positions [lo, hi) of one leaf, emitted in order;
 * mode 1 with a leaf of at most 64 points marks pi's neighbours in that range as bits first
 * (the same pairs dropped as emit's lookup would drop) */
static inline void emit_hits(Walk *w, int64_t pi, const int64_t *hit, int64_t nh, int64_t lo,
                             int64_t hi) {
    if (nh == 0) return;
    if (w->mode != 1 || hi - lo > 64) {
        for (int64_t t = 0; t < nh; ++t) emit(w, pi, hit[t]);
        return;
    }
    uint64_t mask = 0;
    const int32_t *nb = w->nbr;
    for (int32_t t = w->rowptr[pi], end = w->rowptr[pi + 1]; t < end; ++t) {
        uint64_t off = (uint64_t)((int64_t)nb[t] - lo);
        mask |= off < (uint64_t)(hi - lo) ? (uint64_t)1 << off : 0;
    }
    int64_t i = w->indices[pi];
    for (int64_t t = 0; t < nh; ++t) {
        int64_t pj = hit[t];
        if ((mask >> (pj - lo)) & 1) continue;
        int64_t j = w->indices[pj];
        if (i < j)
            out_pair(w, i, j, pi, pj);
        else
            out_pair(w, j, i, pj, pi);
    }
}

/* sqeuclidean_distance_double */
static inline double sqeuclidean(const double *u, const double *v, int64_t n) {
    double s;
    int64_t i = 0;
    double acc[4] = {0., 0., 0., 0.};
    for (; i + 4 <= n; i += 4) {
        double d0 = u[i] - v[i], d1 = u[i + 1] - v[i + 1];
        double d2 = u[i + 2] - v[i + 2], d3 = u[i + 3] - v[i + 3];
        acc[0] += d0 * d0;
        acc[1] += d1 * d1;
        acc[2] += d2 * d2;
        acc[3] += d3 * d3;
    }
    s = acc[0] + acc[1] + acc[2] + acc[3];
    for (; i < n; ++i) {
        double d = u[i] - v[i];
        s += d * d;
    }
    return s;
}

static inline double max_(double a, double b) {
    return a > b ? a : b;
}

/* the squared gap from point p to box bx (min x, y, z, max x, y, z), summed as d is; each
 * axis' gap is max(0, lo - x, x - hi), a difference that rounds to at most |x - x_j| for any
 * x_j in [lo, hi] */
static inline double gap2(const double *p, const double *bx) {
    double g0 = max_(max_(bx[0] - p[0], p[0] - bx[3]), 0.0);
    double g1 = max_(max_(bx[1] - p[1], p[1] - bx[4]), 0.0);
    double g2 = max_(max_(bx[2] - p[2], p[2] - bx[5]), 0.0);
    return (g0 * g0 + g1 * g1) + g2 * g2;
}

/* Whether no pair of points under nodes a and b can be emitted: the gap between their
 * points' boxes (tight, not the tree's rectangles), summed as a pair's d is. Each gap rounds
 * to at most |x_i - x_j| for any i under a and j under b (rounding is monotonic), so the sum
 * is at most every such pair's d: above r^2, the brute force would emit none of them, and no
 * rectangle pair below could pass scipy's max_distance < r^2 test (its d of any pair is at
 * most the rectangles' max, by the same argument), so no unchecked emission either. Skipping
 * such a pair (with its push and pop, which undo each other) leaves the walk's output as it
 * was. Without boxes (m != 3): never. */
static inline int far(const Walk *w, int64_t a, int64_t b) {
    if (w->box == NULL || a == b) return 0;
    const double *x = w->box + 6 * a, *y = w->box + 6 * b;
    double g0 = max_(max_(x[0] - y[3], y[0] - x[3]), 0.0);
    double g1 = max_(max_(x[1] - y[4], y[1] - x[4]), 0.0);
    double g2 = max_(max_(x[2] - y[5], y[2] - x[5]), 0.0);
    return (g0 * g0 + g1 * g1) + g2 * g2 > w->upper_bound / w->epsfac;
}

static void traverse_no_checking(Walk *w, int64_t a, int64_t b) {
    const KDNode *n1 = &w->nodes[a], *n2 = &w->nodes[b];
    if (n1->split_dim == -1) {
        if (n2->split_dim == -1) {
            for (int64_t i = n1->start_idx; i < n1->end_idx; ++i) {
                int64_t min_j = a == b ? i + 1 : n2->start_idx;
                for (int64_t j = min_j; j < n2->end_idx; ++j)
                    emit(w, i, j);
            }
        } else {
            traverse_no_checking(w, a, n2->less);
            traverse_no_checking(w, a, n2->greater);
        }
    } else if (a == b) {
        traverse_no_checking(w, n1->less, n2->less);
        traverse_no_checking(w, n1->less, n2->greater);
        traverse_no_checking(w, n1->greater, n2->greater);
    } else {
        traverse_no_checking(w, n1->less, b);
        traverse_no_checking(w, n1->greater, b);
    }
}

static void traverse_checking(Walk *w, int64_t a, int64_t b);

/* push the split of node `split` on rectangle `which` (1, 2), direction (LESS 1, GREATER 2),
 * walk (a, b) there, pop: query_pairs.cxx's step into one child pair */
static void descend(Walk *w, int64_t which, int64_t direction, const KDNode *split, int64_t a,
                    int64_t b) {
    push(w, which, direction, split->split_dim, split->split);
    traverse_checking(w, a, b);
    pop(w);
}

static void add_task(Walk *w, int64_t a, int64_t b) {
    if (!grow((void **)&w->tasks, &w->tasks_cap, w->ntasks + 1, sizeof(Task))) {
        w->failed = 1;
        return;
    }
    Task *t = &w->tasks[w->ntasks++];
    t->a = a;
    t->b = b;
    memcpy(t->mins, w->mins, sizeof(w->mins));
    memcpy(t->maxes, w->maxes, sizeof(w->maxes));
    t->min_distance = w->min_distance;
    t->max_distance = w->max_distance;
}

static void traverse_checking(Walk *w, int64_t a, int64_t b) {
    if (w->failed) return;
    const KDNode *n1 = &w->nodes[a], *n2 = &w->nodes[b];
    if (w->min_distance > w->upper_bound * w->epsfac) return;
    /* collecting: the walk goes on only where it would split two inner nodes and check
     * (nothing emitted), down to nodes of task_points; anything else is a task */
    if (w->collect && (w->max_distance < w->upper_bound / w->epsfac || n1->split_dim == -1 ||
                       n2->split_dim == -1 ||
                       (n1->end_idx - n1->start_idx <= w->task_points &&
                        n2->end_idx - n2->start_idx <= w->task_points))) {
        add_task(w, a, b);
        return;
    }
    if (w->max_distance < w->upper_bound / w->epsfac) {
        traverse_no_checking(w, a, b);
    } else if (n1->split_dim == -1) {
        if (n2->split_dim == -1) {
            const double thr = w->upper_bound / w->epsfac;
            const int64_t m = w->m, *ind = w->indices;
            const int64_t s1 = n1->start_idx, e1 = n1->end_idx, s2 = n2->start_idx;
            const int64_t e2 = n2->end_idx;
            if (w->sorted != NULL) {
                /* sqeuclidean for m = 3: acc sums to 0.0, then ((0 + d0^2) + d1^2) + d2^2,
                 * and 0.0 + d0^2 is d0^2 */
                const double *S = w->sorted;
                int64_t *hit = w->js + w->largest + 2;
                if (a == b) {
                    for (int64_t i = s1; i < e1; ++i) {
                        const double x = S[3 * i], y = S[3 * i + 1], z = S[3 * i + 2];
                        int64_t nh = 0;
                        for (int64_t j = i + 1; j < e2; ++j) {
                            double d0 = x - S[3 * j], d1 = y - S[3 * j + 1];
                            double d2 = z - S[3 * j + 2];
                            double d = (d0 * d0 + d1 * d1) + d2 * d2;
                            hit[nh] = j;
                            nh += d <= thr;
                        }
                        emit_hits(w, i, hit, nh, s1, e2);
                    }
                    return;
                }
                /* Skip the points of one leaf beyond r of the other leaf's box: a gap to the
                 * box rounds to at most |x_i - x_j| for any point j inside (rounding is
                 * monotonic), so the gaps' sum, summed as d is, is at most any pair's d: a
                 * skipped pair has d > r^2 as computed below. Leaf 2's points that remain,
                 * in order, then every remaining point of leaf 1 against them (the pairs
                 * within r collected first, then emitted in order). */
                const double *ba = w->box + 6 * a, *bb = w->box + 6 * b;
                int64_t *js = w->js, nj = 0;
                for (int64_t j = s2; j < e2; ++j) {
                    double g = gap2(S + 3 * j, ba);
                    js[nj] = j;
                    nj += !(g > thr);
                }
                if (nj == 0) return;
                for (int64_t i = s1; i < e1; ++i) {
                    if (gap2(S + 3 * i, bb) > thr) continue;
                    const double x = S[3 * i], y = S[3 * i + 1], z = S[3 * i + 2];
                    int64_t nh = 0;
                    for (int64_t t = 0; t < nj; ++t) {
                        const int64_t j = js[t];
                        double d0 = x - S[3 * j], d1 = y - S[3 * j + 1], d2 = z - S[3 * j + 2];
                        double d = (d0 * d0 + d1 * d1) + d2 * d2;
                        hit[nh] = j;
                        nh += d <= thr;
                    }
                    emit_hits(w, i, hit, nh, s2, e2);
                }
            } else {
                for (int64_t i = s1; i < e1; ++i) {
                    const double *u = w->data + ind[i] * m;
                    for (int64_t j = a == b ? i + 1 : s2; j < e2; ++j) {
                        double d = sqeuclidean(u, w->data + ind[j] * m, m);
                        if (d <= thr) emit(w, i, j);
                    }
                }
            }
        } else {
            int64_t l2 = n2->less, g2 = n2->greater;
            if (!far(w, a, l2)) {
                descend(w, 2, 1, n2, a, l2);
            }
            if (!far(w, a, g2)) {
                descend(w, 2, 2, n2, a, g2);
            }
        }
    } else if (n2->split_dim == -1) {
        int64_t l1 = n1->less, g1 = n1->greater;
        if (!far(w, l1, b)) {
            descend(w, 1, 1, n1, l1, b);
        }
        if (!far(w, g1, b)) {
            descend(w, 1, 2, n1, g1, b);
        }
    } else {
        int64_t l1 = n1->less, g1 = n1->greater, l2 = n2->less, g2 = n2->greater;
        int ll = !far(w, l1, l2), lg = !far(w, l1, g2);
        int gl = a != b && !far(w, g1, l2), gg = !far(w, g1, g2);
        if (ll || lg) {
            push(w, 1, 1, n1->split_dim, n1->split);
            if (ll) {
                descend(w, 2, 1, n2, l1, l2);
            }
            if (lg) {
                descend(w, 2, 2, n2, l1, g2);
            }
            pop(w);
        }
        if (gl || gg) {
            push(w, 1, 2, n1->split_dim, n1->split);
            if (gl) {
                descend(w, 2, 1, n2, g1, l2);
            }
            if (gg) {
                descend(w, 2, 2, n2, g1, g2);
            }
            pop(w);
        }
    }
}

/* ------------------------------------------------------------ the walk on threads --- */

/* Threads for the walk and the flip tests (threads.h): cfg_threads (0: the online CPUs, at
 * most 4), used from cfg_min_points items on (below, a thread costs more than it saves). */
#define WALK_MIN_POINTS 20000
static int64_t cfg_threads = 0, cfg_min_points = WALK_MIN_POINTS;

/* Sets them (the tests walk small sets on threads); -1 restores a default. */
int64_t bp_growth_walk_config(int64_t threads, int64_t min_points) {
    cfg_threads = threads < 0 ? 0 : threads;
    cfg_min_points = min_points < 0 ? WALK_MIN_POINTS : min_points;
    return 0;
}

int64_t bp_growth_threads(int64_t n) {
    if (n < cfg_min_points) return 1;
    if (cfg_threads > 0) return cfg_threads;
    long c = bp_online_cpus();
    return c < 1 ? 1 : (c > 4 ? 4 : c);
}

typedef struct {
    Walk w;              /* this thread's walk: its own stack, js and records */
    int64_t id;
    int64_t *next;       /* the next task to take (shared) */
} Worker;

BP_THREAD_FN(run_tasks, arg) {
    Worker *k = (Worker *)arg;
    Walk *w = &k->w;
    for (;;) {
        int64_t t = __atomic_fetch_add(k->next, 1, __ATOMIC_RELAXED);
        if (t >= w->ntasks || w->failed) break;
        Task *tk = &w->tasks[t];
        memcpy(w->mins, tk->mins, sizeof(w->mins));
        memcpy(w->maxes, tk->maxes, sizeof(w->maxes));
        w->min_distance = tk->min_distance;
        w->max_distance = tk->max_distance;
        w->stack_size = 0;
        tk->thread = k->id;
        tk->start = w->nrecs;
        traverse_checking(w, tk->a, tk->b);
        tk->end = w->nrecs;
    }
    BP_THREAD_END;
}

/* traverse_checking(w, 0, 0) on `threads` threads, the same output: the walk first collects
 * its node pairs down to nodes of ~n / 64 points (tasks, in the order it would reach them,
 * each with the tracker's state), the threads take tasks as they come free and record the
 * pairs and forces, and the records are then emitted task by task, in order: the pairs come
 * out as they would and each force is added where and when it would be. */
static void walk_parallel(Walk *w, int64_t threads) {
    w->collect = 1;
    w->task_points = w->n / 64 > 64 ? w->n / 64 : 64;
    traverse_checking(w, 0, 0);
    w->collect = 0;
    if (w->failed || w->ntasks == 0) {
        free(w->tasks);
        w->tasks = NULL;
        return;
    }
    Worker *ks = (Worker *)calloc((size_t)threads, sizeof(Worker));
    bp_thread *tid = (bp_thread *)calloc((size_t)threads, sizeof(bp_thread));
    int64_t next = 0, started = 0;
    int failed = ks == NULL || tid == NULL;
    for (int64_t t = 0; t < threads && !failed; ++t) {
        Worker *k = &ks[t];
        k->w = *w;
        k->w.recording = 1;
        k->w.recs = NULL;
        k->w.nrecs = k->w.recs_cap = 0;
        k->w.stack_max = 64;
        k->w.stack = (RRItem *)malloc(64 * sizeof(RRItem));
        k->w.js = (int64_t *)malloc((size_t)(w->largest * 2 + 4) * sizeof(int64_t));
        k->id = t;
        k->next = &next;
        if (k->w.stack == NULL || k->w.js == NULL) failed = 1;
    }
    /* thread 0 is this one */
    for (int64_t t = 1; t < threads && !failed; ++t) {
        if (bp_thread_start(&tid[t], run_tasks, &ks[t]) != 0) break;
        started = t;
    }
    if (!failed) run_tasks(&ks[0]);
    for (int64_t t = 1; t <= started; ++t) bp_thread_join(tid[t]);
    for (int64_t t = 0; t < threads && ks != NULL; ++t) failed |= ks[t].w.failed;
    if (!failed) {
        for (int64_t t = 0; t < w->ntasks; ++t) {
            const Task *tk = &w->tasks[t];
            const Rec *r = ks[tk->thread].w.recs;
            for (int64_t i = tk->start; i < tk->end; ++i) {
                int64_t plo = r[i].plo, phi = r[i].phi;
                if (w->count < w->cap) {
                    w->out[2 * w->count] = w->indices[plo];
                    w->out[2 * w->count + 1] = w->indices[phi];
                }
                w->count++;
                if (r[i].near) add_force(w, plo, phi, r[i].f);
            }
        }
    }
    for (int64_t t = 0; t < threads && ks != NULL; ++t) {
        free(ks[t].w.stack);
        free(ks[t].w.js);
        free(ks[t].w.recs);
    }
    free(ks);
    free(tid);
    free(w->tasks);
    w->tasks = NULL;
    if (failed) w->failed = 1;
}

/* ============================================================ tree build =========== */

/* scipy's build (scipy/spatial/ckdtree/src/build.cxx, scipy 1.18) with cKDTree's defaults
 * (leafsize 16, compact_nodes, balanced_tree): every node's bounds from its points, the
 * split on the widest axis at the median, std::nth_element and std::partition as
 * libstdc++ (GCC's C++ library, which scipy's Linux wheels are built with) implements them,
 * here in C: introselect with median-of-three pivots, unguarded partitions, insertion sort
 * below four elements and the heap fallback past 2 log2(n) rounds. Same indices, same node
 * buffer; the caller compares both with scipy's on its check sets before using them
 * (another C++ library orders the indices otherwise) and builds with scipy where they
 * differ. */

/* The points travel with their indices (32-byte elements): the comparisons and bounds read
 * them in order instead of through the index array. The same comparisons on the same values
 * give the same permutation. m == 3 only (growth's points). */
typedef struct {
    double c[3];
    int64_t i;
} Pt;

typedef struct {
    Pt *pts;
    int64_t d; /* comparisons on axis d */
    KDNode *nodes;
    int64_t nnodes, cap, leafsize;
    int failed;
} Build;

#define KEY(b, p) ((p)->c[(b)->d])
#define LESS(b, x, y) (KEY(b, x) < KEY(b, y))

static inline void swap_pt(Pt *a, Pt *b) {
    Pt t = *a;
    *a = *b;
    *b = t;
}

static void move_median_to_first(const Build *b, Pt *result, Pt *x, Pt *y, Pt *z) {
    if (LESS(b, x, y)) {
        if (LESS(b, y, z))
            swap_pt(result, y);
        else if (LESS(b, x, z))
            swap_pt(result, z);
        else
            swap_pt(result, x);
    } else if (LESS(b, x, z))
        swap_pt(result, x);
    else if (LESS(b, y, z))
        swap_pt(result, z);
    else
        swap_pt(result, y);
}

static Pt *unguarded_partition(const Build *b, Pt *first, Pt *last, const Pt *pivot) {
    for (;;) {
        while (LESS(b, first, pivot)) ++first;
        --last;
        while (LESS(b, pivot, last)) --last;
        if (!(first < last)) return first;
        swap_pt(first, last);
        ++first;
    }
}

static void insertion_sort(const Build *b, Pt *first, Pt *last) {
    if (first == last) return;
    for (Pt *i = first + 1; i != last; ++i) {
        Pt val = *i;
        if (LESS(b, &val, first)) {
            memmove(first + 1, first, (size_t)(i - first) * sizeof(Pt));
            *first = val;
        } else {
            Pt *hole = i, *next = i - 1;
            while (LESS(b, &val, next)) {
                *hole = *next;
                hole = next;
                --next;
            }
            *hole = val;
        }
    }
}

static void push_heap_(const Build *b, Pt *first, int64_t hole, int64_t top, Pt val) {
    int64_t parent = (hole - 1) / 2;
    while (hole > top && LESS(b, &first[parent], &val)) {
        first[hole] = first[parent];
        hole = parent;
        parent = (hole - 1) / 2;
    }
    first[hole] = val;
}

static void adjust_heap(const Build *b, Pt *first, int64_t hole, int64_t len, Pt val) {
    const int64_t top = hole;
    int64_t second = hole;
    while (second < (len - 1) / 2) {
        second = 2 * (second + 1);
        if (LESS(b, &first[second], &first[second - 1])) second--;
        first[hole] = first[second];
        hole = second;
    }
    if ((len & 1) == 0 && second == (len - 2) / 2) {
        second = 2 * (second + 1);
        first[hole] = first[second - 1];
        hole = second - 1;
    }
    push_heap_(b, first, hole, top, val);
}

static void heap_select(const Build *b, Pt *first, Pt *middle, Pt *last) {
    int64_t len = middle - first;
    if (len >= 2)
        for (int64_t parent = (len - 2) / 2;; --parent) {
            adjust_heap(b, first, parent, len, first[parent]);
            if (parent == 0) break;
        }
    for (Pt *i = middle; i < last; ++i)
        if (LESS(b, i, first)) {
            Pt val = *i;
            *i = *first;
            adjust_heap(b, first, 0, len, val);
        }
}

static int64_t lg(int64_t n) {
    int64_t k = 0;
    while (n > 1) {
        n >>= 1;
        k++;
    }
    return k;
}

static void nth_element(const Build *b, Pt *first, Pt *nth, Pt *last) {
    if (first == last || nth == last) return;
    int64_t depth = lg(last - first) * 2;
    while (last - first > 3) {
        if (depth == 0) {
            heap_select(b, first, nth + 1, last);
            swap_pt(first, nth);
            return;
        }
        --depth;
        Pt *mid = first + (last - first) / 2;
        move_median_to_first(b, first, first + 1, mid, last - 1);
        Pt *cut = unguarded_partition(b, first + 1, last, first);
        if (cut <= nth)
            first = cut;
        else
            last = cut;
    }
    insertion_sort(b, first, last);
}

/* std::partition(first, last, [](a) { return !(data[a * m + d] >= pivot); }) */
static Pt *partition_(const Build *b, Pt *first, Pt *last, double pivot) {
    for (;;) {
        for (;;) {
            if (first == last) return first;
            if (!(KEY(b, first) >= pivot))
                ++first;
            else
                break;
        }
        --last;
        for (;;) {
            if (first == last) return first;
            if (KEY(b, last) >= pivot)
                --last;
            else
                break;
        }
        swap_pt(first, last);
        ++first;
    }
}

static int64_t build_node(Build *b, int64_t start, int64_t end) {
    if (b->failed) return 0;
    if (b->nnodes == b->cap) {
        int64_t cap = b->cap * 2;
        KDNode *nd = (KDNode *)realloc(b->nodes, (size_t)cap * sizeof(KDNode));
        if (nd == NULL) {
            b->failed = 1;
            return 0;
        }
        b->nodes = nd;
        b->cap = cap;
    }
    int64_t me = b->nnodes++;
    KDNode *n = &b->nodes[me];
    memset(n, 0, sizeof(*n));
    n->start_idx = start;
    n->end_idx = end;
    n->children = end - start;
    if (end - start <= b->leafsize) {
        n->split_dim = -1;
        return me;
    }
    Pt *pts = b->pts;
    double maxes[3], mins[3];
    for (int i = 0; i < 3; ++i) maxes[i] = mins[i] = pts[start].c[i];
    for (int64_t j = start + 1; j < end; ++j)
        for (int i = 0; i < 3; ++i) {
            double t = pts[j].c[i];
            maxes[i] = maxes[i] > t ? maxes[i] : t;
            mins[i] = mins[i] < t ? mins[i] : t;
        }
    int64_t d = 0;
    double size = 0;
    for (int i = 0; i < 3; ++i)
        if (maxes[i] - mins[i] > size) {
            d = i;
            size = maxes[i] - mins[i];
        }
    if (maxes[d] == mins[d]) {
        n->split_dim = -1;
        return me;
    }
    b->d = d;
    Pt *first = pts + start, *last = pts + end;
    Pt *mid = first + (end - start) / 2;
    nth_element(b, first, mid, last);
    double split = KEY(b, mid);
    int64_t p = partition_(b, first, mid, split) - pts;
    if (p == start) {
        Pt *mn = first;
        for (Pt *it = first + 1; it < last; ++it)
            if (LESS(b, it, mn)) mn = it;
        split = nextafter(KEY(b, mn), HUGE_VAL);
        p = partition_(b, first, last, split) - pts;
    } else if (p == end) {
        Pt *mx = first;
        for (Pt *it = first + 1; it < last; ++it)
            if (LESS(b, mx, it)) mx = it;
        split = KEY(b, mx);
        p = partition_(b, first, last, split) - pts;
    }
    if (p == start || p == end) { /* scipy asserts this cannot happen with compact nodes */
        b->failed = 1;
        return 0;
    }
    int64_t less = build_node(b, start, p);
    int64_t greater = build_node(b, p, end);
    n = &b->nodes[me];
    n->less = less;
    n->greater = greater;
    n->split_dim = d;
    n->split = split;
    return me;
}

/* cKDTree(data) (n, 3) with leafsize, compact, balanced: indices (n), the points in tree
 * order (sorted, n x 3), nodes (malloc'd into *out_nodes, *out_count of them), mins / maxes
 * (np.amin / np.amax). Returns 0, -1 for data that is not finite (scipy raises),
 * BP_NO_MEMORY. */
static int64_t kd_build(const double *data, int64_t n, int64_t leafsize, int64_t *indices,
                        double *sorted, KDNode **out_nodes, int64_t *out_count, double *mins,
                        double *maxes) {
    for (int64_t i = 0; i < n * 3; ++i)
        if (!isfinite(data[i])) return -1;
    for (int k = 0; k < 3; ++k) {
        mins[k] = maxes[k] = data[k];
        for (int64_t i = 1; i < n; ++i) {
            double v = data[i * 3 + k];
            if (v < mins[k]) mins[k] = v;
            if (v > maxes[k]) maxes[k] = v;
        }
    }
    Build b;
    memset(&b, 0, sizeof(b));
    b.pts = (Pt *)malloc((size_t)n * sizeof(Pt));
    b.leafsize = leafsize;
    b.cap = 64 + 2 * (n / (leafsize > 0 ? leafsize : 1));
    b.nodes = (KDNode *)malloc((size_t)b.cap * sizeof(KDNode));
    if (b.nodes == NULL || b.pts == NULL) {
        free(b.nodes);
        free(b.pts);
        return BP_NO_MEMORY;
    }
    for (int64_t i = 0; i < n; ++i) {
        b.pts[i].c[0] = data[3 * i];
        b.pts[i].c[1] = data[3 * i + 1];
        b.pts[i].c[2] = data[3 * i + 2];
        b.pts[i].i = i;
    }
    build_node(&b, 0, n);
    if (b.failed) {
        free(b.nodes);
        free(b.pts);
        return BP_NO_MEMORY;
    }
    for (int64_t i = 0; i < n; ++i) {
        indices[i] = b.pts[i].i;
        if (sorted != NULL)
            for (int c = 0; c < 3; ++c) sorted[3 * i + c] = b.pts[i].c[c];
    }
    free(b.pts);
    *out_nodes = b.nodes;
    *out_count = b.nnodes;
    return 0;
}

/* The tree build alone, for the caller's check against scipy's: writes indices (n), up to
 * cap nodes (9 words each), mins, maxes (m); returns the node count, -1 (not finite),
 * BP_NO_MEMORY. */
int64_t bp_growth_kdtree(const double *data, int64_t n, int64_t m, int64_t leafsize,
                         int64_t *indices, KDNode *nodes, int64_t cap, double *mins,
                         double *maxes) {
    if (m != 3 || n < 1) return -3;
    KDNode *built = NULL;
    int64_t count = 0;
    int64_t st = kd_build(data, n, leafsize, indices, NULL, &built, &count, mins, maxes);
    if (st < 0) return st;
    memcpy(nodes, built, (size_t)(count < cap ? count : cap) * sizeof(KDNode));
    free(built);
    return count;
}

/* cKDTree.query_pairs(r) (p = 2, eps = 0) from the tree's state, filtered: mode 0 none, 1
 * drop mesh edges (E (ne, 2) sorted by min * n + max, E[:, 0] < E[:, 1]), 2 drop curve
 * neighbours (gap 1 or n - 1). Writes up to cap pairs (lo, hi) to out; returns the number
 * of pairs (more than cap: call again with room), or BP_NO_MEMORY. */
static int64_t walk(const KDNode *nodes, int64_t nnodes, const double *data,
                    const double *given_sorted, int64_t n, int64_t m, const int64_t *indices,
                    const double *mins, const double *maxes, double r, int64_t mode,
                    const int64_t *E, int64_t ne, int64_t *out, int64_t cap, double R,
                    double k, double *rep);

/* bp_growth_pairs on the tree cKDTree(data) would build (kd_build, checked by the caller):
 * the same answer without scipy. -1 where the data is not finite (cKDTree raises). */
int64_t bp_growth_pairs_built(const double *data, int64_t n, int64_t m, double r, int64_t mode,
                              const int64_t *E, int64_t ne, int64_t *out, int64_t cap,
                              double R, double k, double *rep) {
    if (m != 3 || n < 1) return -3;
    int64_t *indices = (int64_t *)malloc((size_t)n * sizeof(int64_t));
    double *sorted = (double *)malloc((size_t)n * 3 * sizeof(double));
    if (indices == NULL || sorted == NULL) {
        free(indices);
        free(sorted);
        return BP_NO_MEMORY;
    }
    KDNode *nodes = NULL;
    int64_t nnodes = 0;
    double mins[3], maxes[3];
    int64_t st = kd_build(data, n, 16, indices, sorted, &nodes, &nnodes, mins, maxes);
    if (st < 0) {
        free(indices);
        free(sorted);
        return st;
    }
    st = walk(nodes, nnodes, data, sorted, n, 3, indices, mins, maxes, r, mode, E, ne, out, cap,
              R, k, rep);
    free(nodes);
    free(indices);
    free(sorted);
    return st;
}

int64_t bp_growth_pairs(const KDNode *nodes, int64_t nnodes, const double *data, int64_t n,
                        int64_t m, const int64_t *indices, const double *mins,
                        const double *maxes, double r, int64_t mode, const int64_t *E,
                        int64_t ne, int64_t *out, int64_t cap, double R, double k,
                        double *rep) {
    return walk(nodes, nnodes, data, NULL, n, m, indices, mins, maxes, r, mode, E, ne, out,
                cap, R, k, rep);
}

static int64_t walk(const KDNode *nodes, int64_t nnodes, const double *data,
                    const double *given_sorted, int64_t n, int64_t m, const int64_t *indices,
                    const double *mins, const double *maxes, double r, int64_t mode,
                    const int64_t *E, int64_t ne, int64_t *out, int64_t cap, double R,
                    double k, double *rep) {
    Walk w;
    memset(&w, 0, sizeof(w));
    if (rep != NULL) memset(rep, 0, (size_t)n * 3 * sizeof(double));
    if (n == 0 || nnodes == 0) return 0;
    if (m > MAXM || m < 1 || (rep != NULL && m != 3)) return -1;
    w.nodes = nodes;
    w.data = data;
    w.indices = indices;
    w.m = m;
    w.mode = mode;
    w.n = n;
    w.out = out;
    w.cap = cap;
    int32_t *rowptr = NULL, *nbr = NULL;
    if (mode == 1) {
        /* each vertex's neighbours, both ways, as tree positions, rows in tree order */
        if (n >= INT32_MAX || 2 * ne >= INT32_MAX) return -1;
        int32_t *pos = (int32_t *)malloc((size_t)n * sizeof(int32_t));
        rowptr = (int32_t *)calloc((size_t)n + 1, sizeof(int32_t));
        nbr = (int32_t *)malloc((size_t)(2 * ne + 1) * sizeof(int32_t));
        if (pos == NULL || rowptr == NULL || nbr == NULL) {
            free(pos);
            free(rowptr);
            free(nbr);
            return BP_NO_MEMORY;
        }
        for (int64_t i = 0; i < n; ++i) pos[indices[i]] = (int32_t)i;
        for (int64_t e = 0; e < ne; ++e) {
            rowptr[pos[E[2 * e]] + 1]++;
            rowptr[pos[E[2 * e + 1]] + 1]++;
        }
        for (int64_t i = 0; i < n; ++i) rowptr[i + 1] += rowptr[i];
        for (int64_t e = 0; e < ne; ++e) {
            int32_t a = pos[E[2 * e]], b = pos[E[2 * e + 1]];
            nbr[rowptr[a]++] = b;
            nbr[rowptr[b]++] = a;
        }
        for (int64_t i = n; i > 0; --i) rowptr[i] = rowptr[i - 1];
        rowptr[0] = 0;
        free(pos);
        w.rowptr = rowptr;
        w.nbr = nbr;
    }
    double *sums = NULL; /* the repulsion's two sums (hi's, lo's), in tree order */
    if (rep != NULL && k != 0) {
        sums = (double *)calloc((size_t)n * 6, sizeof(double));
        if (sums == NULL) {
            free(rowptr);
            free(nbr);
            return BP_NO_MEMORY;
        }
        w.rep = sums;
        w.neg = sums + 3 * n;
        w.R = R;
        w.k = k;
    }
    for (int64_t c = 0; c < m; ++c) {
        w.mins[0][c] = w.mins[1][c] = mins[c];
        w.maxes[0][c] = w.maxes[1][c] = maxes[c];
    }
    w.upper_bound = r * r;
    double tmp = 1. + 0.;
    w.epsfac = 1. / (tmp * tmp);
    rect_rect_p2(&w, &w.min_distance, &w.max_distance);
    w.inaccurate_distance_limit = w.max_distance;
    double *sorted = NULL, *box = NULL;
    int64_t *js = NULL;
    if (m == 3) {
        if (given_sorted == NULL) {
            sorted = (double *)malloc((size_t)n * 3 * sizeof(double));
            if (sorted == NULL) w.failed = 1;
            else
                for (int64_t i = 0; i < n; ++i)
                    for (int c = 0; c < 3; ++c) sorted[3 * i + c] = data[indices[i] * 3 + c];
            w.sorted = sorted;
        } else {
            w.sorted = given_sorted;
        }
        /* every node's box of its points (min x, y, z, max x, y, z): leaves from their
         * points, inner nodes as the union of their children's (scipy's buffer lists a node
         * before its children) */
        box = (double *)malloc((size_t)nnodes * 6 * sizeof(double));
        int64_t largest = 1;
        if (box == NULL) w.failed = 1;
        else
            for (int64_t t = nnodes - 1; t >= 0 && w.sorted != NULL; --t) {
                const KDNode *nd = &nodes[t];
                double *bx = box + 6 * t;
                for (int c = 0; c < 3; ++c) {
                    bx[c] = INFINITY;
                    bx[3 + c] = -INFINITY;
                }
                if (nd->split_dim != -1) {
                    const double *l = box + 6 * nd->less, *g = box + 6 * nd->greater;
                    for (int c = 0; c < 3; ++c) {
                        bx[c] = l[c] < g[c] ? l[c] : g[c];
                        bx[3 + c] = l[3 + c] > g[3 + c] ? l[3 + c] : g[3 + c];
                    }
                    continue;
                }
                if (nd->end_idx - nd->start_idx > largest) largest = nd->end_idx - nd->start_idx;
                for (int64_t i = nd->start_idx; i < nd->end_idx; ++i)
                    for (int c = 0; c < 3; ++c) {
                        double v = w.sorted[3 * i + c];
                        if (v < bx[c]) bx[c] = v;
                        if (v > bx[3 + c]) bx[3 + c] = v;
                    }
            }
        w.box = box;
        js = (int64_t *)malloc((size_t)(largest * 2 + 4) * sizeof(int64_t));
        if (js == NULL) w.failed = 1;
        w.js = js;
        w.largest = largest;
    }
    w.stack_max = 64;
    w.stack = (RRItem *)malloc(64 * sizeof(RRItem));
    if (w.stack == NULL) w.failed = 1;
    if (!w.failed) {
        int64_t threads = bp_growth_threads(n);
        if (threads > 1 && m == 3 && n < INT32_MAX)
            walk_parallel(&w, threads);
        else
            traverse_checking(&w, 0, 0);
    }
    free(w.stack);
    free(sorted);
    free(box);
    free(js);
    if (sums != NULL) {
        if (!w.failed)
            for (int64_t p = 0; p < n; ++p) {
                double *to = rep + 3 * indices[p];
                for (int c = 0; c < 3; ++c) to[c] = sums[3 * p + c] - sums[3 * (n + p) + c];
            }
        free(sums);
    }
    free(rowptr);
    free(nbr);
    return w.failed ? BP_NO_MEMORY : w.count;
}

/* ============================================================ forces ================== */

/* growth_forces._repulsion_forces(X, pairs, R, k) into out (n, 3). */
int64_t bp_growth_repulsion(const double *X, int64_t n, const int64_t *pairs, int64_t np_,
                            double R, double k, double *out) {
    memset(out, 0, (size_t)n * 3 * sizeof(double));
    if (np_ == 0 || k == 0) return 0;
    double *neg = (double *)calloc((size_t)n * 3, sizeof(double));
    if (neg == NULL) return BP_NO_MEMORY;
    int64_t near = 0;
    for (int64_t t = 0; t < np_; ++t) {
        int64_t a = pairs[2 * t], b = pairs[2 * t + 1];
        double d0 = X[3 * b] - X[3 * a], d1 = X[3 * b + 1] - X[3 * a + 1];
        double d2 = X[3 * b + 2] - X[3 * a + 2];
        double ln = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        if (!(ln < R && ln > 1e-300)) continue;
        near++;
        double g = k * (R - ln) / ln;
        double f0 = d0 * g, f1 = d1 * g, f2 = d2 * g;
        out[3 * b] += f0;
        out[3 * b + 1] += f1;
        out[3 * b + 2] += f2;
        neg[3 * a] += f0;
        neg[3 * a + 1] += f1;
        neg[3 * a + 2] += f2;
    }
    if (near)
        for (int64_t i = 0; i < 3 * n; ++i) out[i] = out[i] - neg[i];
    free(neg);
    return near;
}

/* growth_forces._spring_forces(X, E, rest, k) into out (n, 3). */
int64_t bp_growth_springs(const double *X, int64_t n, const int64_t *E, int64_t ne,
                          const double *rest, double k, double *out) {
    double *neg = (double *)calloc((size_t)n * 3, sizeof(double));
    if (neg == NULL) return BP_NO_MEMORY;
    memset(out, 0, (size_t)n * 3 * sizeof(double));
    for (int64_t e = 0; e < ne; ++e) {
        int64_t a = E[2 * e], b = E[2 * e + 1];
        double dx = X[3 * b] - X[3 * a], dy = X[3 * b + 1] - X[3 * a + 1];
        double dz = X[3 * b + 2] - X[3 * a + 2];
        double ln = sqrt((dx * dx + dz * dz) + dy * dy);
        double g = k * (ln - rest[e]) / np_maximum(ln, 1e-300);
        double f0 = dx * g, f1 = dy * g, f2 = dz * g;
        out[3 * a] += f0;
        out[3 * a + 1] += f1;
        out[3 * a + 2] += f2;
        neg[3 * b] += f0;
        neg[3 * b + 1] += f1;
        neg[3 * b + 2] += f2;
    }
    for (int64_t i = 0; i < 3 * n; ++i) out[i] = out[i] - neg[i];
    free(neg);
    return 0;
}

/* growth_forces._smoothing_forces(X, E, k) into out (n, 3). */
int64_t bp_growth_smoothing(const double *X, int64_t n, const int64_t *E, int64_t ne,
                            double k, double *out) {
    double *acc2 = (double *)calloc((size_t)n * 3, sizeof(double));
    int64_t *deg = (int64_t *)calloc((size_t)n, sizeof(int64_t));
    if (acc2 == NULL || deg == NULL) {
        free(acc2);
        free(deg);
        return BP_NO_MEMORY;
    }
    memset(out, 0, (size_t)n * 3 * sizeof(double));
    for (int64_t e = 0; e < ne; ++e) {
        int64_t a = E[2 * e], b = E[2 * e + 1];
        deg[a]++;
        deg[b]++;
        for (int c = 0; c < 3; ++c) {
            out[3 * a + c] += X[3 * b + c];
            acc2[3 * b + c] += X[3 * a + c];
        }
    }
    for (int64_t i = 0; i < n; ++i) {
        double d = (double)deg[i];
        double dm = np_maximum(d, 1.0);
        double mask = d > 0 ? 1.0 : 0.0;
        for (int c = 0; c < 3; ++c) {
            double acc = out[3 * i + c] + acc2[3 * i + c];
            out[3 * i + c] = k * (acc / dm - X[3 * i + c]) * mask;
        }
    }
    free(acc2);
    free(deg);
    return 0;
}

/* ============================================================ motion rules ============ */

static inline double edge_len_einsum(const double *X, int64_t a, int64_t b) {
    double dx = X[3 * b] - X[3 * a], dy = X[3 * b + 1] - X[3 * a + 1];
    double dz = X[3 * b + 2] - X[3 * a + 2];
    return sqrt((dx * dx + dz * dz) + dy * dy);
}

/* growth_forces._limit_short(X, V, E, lo): V changed in place; returns the freezes. */
int64_t bp_growth_limit(const double *X, double *V, int64_t n, const int64_t *E, int64_t ne,
                        double lo, int64_t max_rounds) {
    double *old = (double *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(double));
    uint8_t *mark = (uint8_t *)calloc((size_t)(n > 0 ? n : 1), 1);
    int64_t *ends = (int64_t *)malloc((size_t)(n > 0 ? n : 1) * sizeof(int64_t));
    if (old == NULL || mark == NULL || ends == NULL) {
        free(old);
        free(mark);
        free(ends);
        return BP_NO_MEMORY;
    }
    int64_t frozen = 0;
    int64_t round;
    /* after the first round only edges at a vertex just stopped can change: the others have
     * the lengths they had, and none of them was short (its ends would have stopped) */
    uint8_t *stopped = (uint8_t *)calloc((size_t)(n > 0 ? n : 1), 1);
    if (stopped == NULL) {
        free(old);
        free(mark);
        free(ends);
        return BP_NO_MEMORY;
    }
    for (round = 0; round < max_rounds; ++round) {
        int64_t nends = 0;
        for (int64_t e = 0; e < ne; ++e) {
            int64_t a = E[2 * e], b = E[2 * e + 1];
            if (round > 0 && !(stopped[a] | stopped[b])) continue;
            double ya0 = X[3 * a] + V[3 * a], ya1 = X[3 * a + 1] + V[3 * a + 1];
            double ya2 = X[3 * a + 2] + V[3 * a + 2];
            double yb0 = X[3 * b] + V[3 * b], yb1 = X[3 * b + 1] + V[3 * b + 1];
            double yb2 = X[3 * b + 2] + V[3 * b + 2];
            double dx = yb0 - ya0, dy = yb1 - ya1, dz = yb2 - ya2;
            double ln = sqrt((dx * dx + dz * dz) + dy * dy);
            if (round == 0) old[e] = edge_len_einsum(X, a, b);
            if (ln < lo && ln < old[e]) {
                if (!mark[a]) {
                    mark[a] = 1;
                    ends[nends++] = a;
                }
                if (!mark[b]) {
                    mark[b] = 1;
                    ends[nends++] = b;
                }
            }
        }
        if (nends == 0) break;
        if (round > 0)
            for (int64_t i = 0; i < n; ++i) stopped[i] = 0;
        for (int64_t t = 0; t < nends; ++t) {
            int64_t i = ends[t];
            mark[i] = 0;
            stopped[i] = 1;
            if (V[3 * i] != 0 || V[3 * i + 1] != 0 || V[3 * i + 2] != 0) frozen++;
            V[3 * i] = V[3 * i + 1] = V[3 * i + 2] = 0.0;
        }
    }
    if (round == max_rounds)
        for (int64_t i = 0; i < 3 * n; ++i) V[i] = 0.0;
    free(stopped);
    free(old);
    free(mark);
    free(ends);
    return frozen;
}

/* growth_forces._clamp(V, step), in place. */
int64_t bp_growth_clamp(double *V, int64_t n, double step) {
    for (int64_t i = 0; i < n; ++i) {
        double x = V[3 * i], y = V[3 * i + 1], z = V[3 * i + 2];
        double ln = sqrt((x * x + y * y) + z * z);
        if (ln > step) {
            double f = step / ln;
            V[3 * i] = x * f;
            V[3 * i + 1] = y * f;
            V[3 * i + 2] = z * f;
        }
    }
    return 0;
}

/* growth_forces._step(vel, force, factor, damping, ts, step) into out (n, 3):
 * _clamp(damping * vel + ts * factor[:, None] * force, step). */
int64_t bp_growth_step(const double *vel, const double *force, const double *factor, int64_t n,
                       double damping, double ts, double step, double *out) {
    for (int64_t i = 0; i < n; ++i) {
        double t = ts * factor[i];
        double x = damping * vel[3 * i] + t * force[3 * i];
        double y = damping * vel[3 * i + 1] + t * force[3 * i + 1];
        double z = damping * vel[3 * i + 2] + t * force[3 * i + 2];
        double ln = sqrt((x * x + y * y) + z * z);
        if (ln > step) {
            double f = step / ln;
            x = x * f;
            y = y * f;
            z = z * f;
        }
        out[3 * i] = x;
        out[3 * i + 1] = y;
        out[3 * i + 2] = z;
    }
    return 0;
}

/* growth_forces._grow_rest(rest, g, 0.5 * (w[E[:, 0]] + w[E[:, 1]]), cap) into out (g != 0). */
int64_t bp_growth_rest(const double *rest, const double *w, const int64_t *E, int64_t ne,
                       double g, double cap, double *out) {
    for (int64_t e = 0; e < ne; ++e) {
        double we = 0.5 * (w[E[2 * e]] + w[E[2 * e + 1]]);
        out[e] = np_minimum(rest[e] * (1.0 + g * we), np_maximum(rest[e], cap));
    }
    return 0;
}

/* ============================================================ edge table upkeep ======= */

/* (j + 1) % 3 and (j + 2) % 3 */
static const int NEXT1[3] = {1, 2, 0};
static const int NEXT2[3] = {2, 0, 1};

static int cmp_key_val(const void *x, const void *y) {
    const int64_t a = ((const int64_t *)x)[0], b = ((const int64_t *)y)[0];
    return (a > b) - (a < b);
}


/* growth_surface._update_edges(E, FE, F, n, keep, new_keys, rest, new_rest, changed):
 * E (ne, 2) sorted by key, FE (nfe, 3), F (nf, 3) after the round; removed (nrem, ascending)
 * the edges that go (keep is their complement); new keys and their rest lengths (m,
 * distinct, none kept); count (ne) the faces per edge before (bincount of FE), or NULL;
 * changed faces (nc, distinct). Writes E2 (total, 2), FE2 (nf, 3), count2 (total), rest2
 * (total), total = ne - nrem + m; returns total.
 *
 * The kept edges keep their order, so they are copied in runs, each added key placed after
 * the kept edges below it (np.searchsorted + arange in numpy). count2 is bincount(FE2): with
 * count given, count carried to the kept edges' new places, less the changed faces' old
 * rows, plus their new ones (the same integers). */
static int64_t update_edges(const int64_t *E, int64_t ne, const int64_t *FE, int64_t nfe,
                            const int64_t *F, int64_t nf, int64_t n, const int64_t *removed,
                            int64_t nrem, const int64_t *new_keys, const double *new_rest,
                            int64_t m, const double *rest, const int64_t *count,
                            const int64_t *changed, int64_t nc, int64_t *E2, int64_t *FE2,
                            int64_t *count2, double *rest2) {
    int64_t *added = (int64_t *)malloc((size_t)(m > 0 ? m : 1) * 3 * sizeof(int64_t));
    int64_t *remap = (int64_t *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(int64_t));
    if (added == NULL || remap == NULL) {
        free(added);
        free(remap);
        return BP_NO_MEMORY;
    }
    /* (key, position) sorted by key: np.argsort(new_keys, kind="stable") (distinct keys);
     * then each one's place: the kept edges of smaller key */
    int64_t *ins = added + 2 * m;
    for (int64_t i = 0; i < m; ++i) {
        added[2 * i] = new_keys[i];
        added[2 * i + 1] = i;
    }
    qsort(added, (size_t)m, 2 * sizeof(int64_t), cmp_key_val);
    int64_t rp = 0;
    for (int64_t j = 0; j < m; ++j) {
        int64_t key = added[2 * j], lo = 0, hi = ne;
        while (lo < hi) {
            int64_t mid = lo + (hi - lo) / 2;
            if (E[2 * mid] * n + E[2 * mid + 1] < key)
                lo = mid + 1;
            else
                hi = mid;
        }
        while (rp < nrem && removed[rp] < lo) rp++;
        ins[j] = lo - rp;
    }
    int64_t total = ne - nrem + m, kept_total = ne - nrem;
    /* merged order: before kept edge number k, the added keys with ins == k */
    int64_t pos = 0, k = 0, e = 0, j = 0;
    rp = 0;
    for (;;) {
        while (j < m && ins[j] == k) {
            int64_t key = added[2 * j];
            E2[2 * pos] = key / n;
            E2[2 * pos + 1] = key % n;
            rest2[pos] = new_rest[added[2 * j + 1]];
            if (count != NULL) count2[pos] = 0;
            pos++;
            j++;
        }
        if (k == kept_total) break;
        while (rp < nrem && removed[rp] == e) {
            remap[e++] = -1;
            rp++;
        }
        int64_t len = (rp < nrem ? removed[rp] : ne) - e;
        if (j < m && ins[j] - k < len) len = ins[j] - k;
        memcpy(E2 + 2 * pos, E + 2 * e, (size_t)len * 2 * sizeof(int64_t));
        memcpy(rest2 + pos, rest + e, (size_t)len * sizeof(double));
        if (count != NULL) memcpy(count2 + pos, count + e, (size_t)len * sizeof(int64_t));
        for (int64_t t = 0; t < len; ++t) remap[e + t] = pos + t;
        pos += len;
        k += len;
        e += len;
    }
    while (rp < nrem) remap[removed[rp++]] = -1;
    for (int64_t i = 0; i < 3 * nfe; ++i) FE2[i] = remap[FE[i]];
    for (int64_t t = 0; t < nc; ++t) {
        int64_t f = changed[t];
        for (int sl = 0; sl < 3; ++sl) {
            int64_t a = F[3 * f + sl], b = F[3 * f + NEXT1[sl]];
            int64_t key = (a < b ? a : b) * n + (a < b ? b : a), lo = 0, hi = total;
            while (lo < hi) {
                int64_t mid = lo + (hi - lo) / 2;
                if (E2[2 * mid] * n + E2[2 * mid + 1] < key)
                    lo = mid + 1;
                else
                    hi = mid;
            }
            FE2[3 * f + sl] = lo;
        }
    }
    if (count != NULL) {
        for (int64_t t = 0; t < nc; ++t) {
            int64_t f = changed[t];
            for (int sl = 0; sl < 3; ++sl) {
                if (f < nfe) {
                    int64_t x = remap[FE[3 * f + sl]];
                    if (x >= 0) count2[x]--;
                }
                int64_t y = FE2[3 * f + sl];
                if (y >= 0 && y < total) count2[y]++;
            }
        }
    } else {
        memset(count2, 0, (size_t)total * sizeof(int64_t));
        for (int64_t i = 0; i < 3 * nf; ++i) {
            int64_t x = FE2[i];
            if (x >= 0 && x < total) count2[x]++;
        }
    }
    free(added);
    free(remap);
    return total;
}

/* The kernel form of update_edges, for the tests: keep (ne) uint8 instead of the removed
 * list, count may be NULL. */
int64_t bp_growth_update_edges(const int64_t *E, int64_t ne, const int64_t *FE, int64_t nfe,
                               const int64_t *F, int64_t nf, int64_t n, const uint8_t *keep,
                               const int64_t *new_keys, const double *new_rest, int64_t m,
                               const double *rest, const int64_t *count,
                               const int64_t *changed, int64_t nc, int64_t *E2, int64_t *FE2,
                               int64_t *count2, double *rest2) {
    int64_t *removed = (int64_t *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(int64_t));
    if (removed == NULL) return BP_NO_MEMORY;
    int64_t nrem = 0;
    for (int64_t e = 0; e < ne; ++e)
        if (!keep[e]) removed[nrem++] = e;
    int64_t total = update_edges(E, ne, FE, nfe, F, nf, n, removed, nrem, new_keys, new_rest, m,
                                 rest, count, changed, nc, E2, FE2, count2, rest2);
    free(removed);
    return total;
}

/* ============================================================ splits ================== */

/* _split_surface's selection: ln (ne) = _edge_norms, marked = ln > s; faces with a marked
 * edge pick their longest edge by (length, index); ok = marked and the longest of every
 * such face around it. Writes ln, ok (uint8) and the ok edges ascending to idx; returns
 * their number, or -1 when nothing is marked. */
int64_t bp_growth_split_mark(const double *X, const int64_t *E, int64_t ne, const int64_t *FE,
                             int64_t nf, double s, double *ln, uint8_t *ok, int64_t *idx) {
    int64_t any = 0;
    for (int64_t e = 0; e < ne; ++e) {
        int64_t a = E[2 * e], b = E[2 * e + 1];
        double dx = X[3 * b] - X[3 * a], dy = X[3 * b + 1] - X[3 * a + 1];
        double dz = X[3 * b + 2] - X[3 * a + 2];
        ln[e] = sqrt(dx * dx + dy * dy + dz * dz);
        ok[e] = ln[e] > s;
        any += ok[e];
    }
    if (!any) return -1;
    /* not_top: 2 marks an edge that is not the longest of a face with a marked edge (ok
     * keeps bit 1 for marked) */
    for (int64_t f = 0; f < nf; ++f) {
        const int64_t *fe = FE + 3 * f;
        if (!((ok[fe[0]] & 1) | (ok[fe[1]] & 1) | (ok[fe[2]] & 1))) continue;
        int64_t local = 0;
        for (int j = 1; j < 3; ++j) {
            double cur_l = ln[fe[local]];
            int64_t cur_i = fe[local];
            double l = ln[fe[j]];
            if (l > cur_l || (l == cur_l && fe[j] > cur_i)) local = j;
        }
        for (int j = 0; j < 3; ++j)
            if (j != local) ok[fe[j]] |= 2;
    }
    int64_t k = 0;
    for (int64_t e = 0; e < ne; ++e) {
        ok[e] = ok[e] == 1;
        if (ok[e]) idx[k++] = e;
    }
    return k;
}

/* _split_surface after the selection (ok (ne) uint8 and idx (k) ascending, the final ones):
 * X2 (n + k, 3), the extras (nx arrays of float64, extra[i] (n, width[i]) -> extra2[i]
 * (n + k, width[i])), F2 (nf + nfs, 3), then _update_edges into E2, FE2 (nf + nfs, 3),
 * count2, rest2; changed (2 nfs): the split faces, then the appended ones. Capacities: 2 k
 * faces, ne + 3 k edges. res (3): nfs, short splits (median < lo), edge total. */
int64_t bp_growth_split_apply(const double *X, int64_t n, const int64_t *F, int64_t nf,
                              const int64_t *E, int64_t ne, const int64_t *FE,
                              const int64_t *count, const double *rest, const uint8_t *ok, const int64_t *idx,
                              int64_t k, int64_t nx, const uint64_t *extra,
                              const uint64_t *extra2, const int64_t *width, double s, double lo,
                              double *X2, int64_t *F2, int64_t *E2, int64_t *FE2,
                              int64_t *count2, double *rest2, int64_t *changed, int64_t *res) {
    int64_t *new_id = (int64_t *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(int64_t));
    int64_t *keys = (int64_t *)malloc((size_t)(4 * k + 1) * sizeof(int64_t));
    double *vals = (double *)malloc((size_t)(4 * k + 1) * sizeof(double));
    int64_t *sf = (int64_t *)malloc((size_t)(2 * k + 1) * 2 * sizeof(int64_t));
    if (new_id == NULL || keys == NULL || vals == NULL || sf == NULL) {
        free(new_id);
        free(keys);
        free(vals);
        free(sf);
        return BP_NO_MEMORY;
    }
    int64_t n2 = n + k;
    memcpy(X2, X, (size_t)n * 3 * sizeof(double));
    for (int64_t t = 0; t < k; ++t) {
        int64_t e = idx[t], a0 = E[2 * e], a1 = E[2 * e + 1];
        new_id[e] = n + t;
        for (int c = 0; c < 3; ++c) X2[3 * (n + t) + c] = 0.5 * (X[3 * a0 + c] + X[3 * a1 + c]);
    }
    for (int64_t x = 0; x < nx; ++x) {
        const double *src = (const double *)(uintptr_t)extra[x];
        double *dst = (double *)(uintptr_t)extra2[x];
        int64_t wd = width[x];
        memcpy(dst, src, (size_t)(n * wd) * sizeof(double));
        for (int64_t t = 0; t < k; ++t) {
            int64_t e = idx[t], a0 = E[2 * e], a1 = E[2 * e + 1];
            for (int64_t c = 0; c < wd; ++c)
                dst[(n + t) * wd + c] = 0.5 * (src[a0 * wd + c] + src[a1 * wd + c]);
        }
    }
    /* the split faces, ascending, with the slot of their split edge */
    int64_t nfs = 0;
    for (int64_t f = 0; f < nf; ++f)
        for (int j = 0; j < 3; ++j)
            if (ok[FE[3 * f + j]]) {
                sf[2 * nfs] = f;
                sf[2 * nfs + 1] = j;
                nfs++;
                break;
            }
    memcpy(F2, F, (size_t)nf * 3 * sizeof(int64_t));
    int64_t nshort = 0;
    for (int64_t t = 0; t < nfs; ++t) {
        int64_t f = sf[2 * t], j = sf[2 * t + 1];
        int64_t a = F[3 * f + j], b = F[3 * f + NEXT1[j]], c = F[3 * f + NEXT2[j]];
        int64_t mv = new_id[FE[3 * f + j]];
        F2[3 * f] = a;
        F2[3 * f + 1] = mv;
        F2[3 * f + 2] = c;
        F2[3 * (nf + t)] = mv;
        F2[3 * (nf + t) + 1] = b;
        F2[3 * (nf + t) + 2] = c;
        changed[t] = f;
        changed[nfs + t] = nf + t;
        double d0 = X2[3 * mv] - X2[3 * c], d1 = X2[3 * mv + 1] - X2[3 * c + 1];
        double d2 = X2[3 * mv + 2] - X2[3 * c + 2];
        double med = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        nshort += med < lo;
        keys[2 * k + t] = (mv < c ? mv : c) * n2 + (mv < c ? c : mv);
        vals[2 * k + t] = np_clip(med, lo, s);
    }
    for (int64_t t = 0; t < k; ++t) {
        int64_t e = idx[t], a0 = E[2 * e], a1 = E[2 * e + 1], mid = n + t;
        keys[t] = (a0 < mid ? a0 : mid) * n2 + (a0 < mid ? mid : a0);
        keys[k + t] = (a1 < mid ? a1 : mid) * n2 + (a1 < mid ? mid : a1);
        vals[t] = rest[e] / 2;
        vals[k + t] = rest[e] / 2;
    }
    int64_t total = update_edges(E, ne, FE, nf, F2, nf + nfs, n2, idx, k, keys, vals,
                                 2 * k + nfs, rest, count, changed, 2 * nfs, E2, FE2, count2,
                                 rest2);
    free(new_id);
    free(keys);
    free(vals);
    free(sf);
    if (total < 0) return total;
    res[0] = nfs;
    res[1] = nshort;
    res[2] = total;
    return 0;
}

/* ============================================================ flips =================== */

/* _flip_surface up to the arccos. Tested edges: count == 2 and (faces == NULL or an edge of
 * one of the nfc faces). For each tested edge (ascending) that passes p != q, min_length <=
 * |p - q| <= s and the two fold tests, writes to out (rows of 8 int64: edge, f1, f2, u, v,
 * p, q, 0), cos1 (the clipped cosine at p), cos2 (at q) and dist (|p - q|), each a
 * contiguous array for np.arccos. Returns that number, or -1 when no edge is tested (None). */
int64_t bp_growth_flip_test(const double *X, const int64_t *F, int64_t nf, const int64_t *FE,
                            const int64_t *count, int64_t ne, const int64_t *faces, int64_t nfc,
                            double s, double lo, int64_t *out, double *cos1, double *cos2,
                            double *dist) {
    typedef struct {
        int32_t f1, f2, u, v, p, q; /* (the caller keeps n and faces below 2^31) */
    } Rec;
    if (nf >= INT32_MAX || ne >= INT32_MAX) return -3;
    /* state per edge: 0 not tested, 1 tested, 2 its first slot seen, 3 both */
    uint8_t *state = (uint8_t *)calloc((size_t)(ne > 0 ? ne : 1), 1);
    Rec *rec = (Rec *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(Rec));
    if (state == NULL || rec == NULL) {
        free(state);
        free(rec);
        return BP_NO_MEMORY;
    }
    int64_t ntest = 0;
    if (faces == NULL) {
        for (int64_t e = 0; e < ne; ++e) {
            state[e] = count[e] == 2;
            ntest += state[e];
        }
    } else {
        for (int64_t t = 0; t < nfc; ++t)
            for (int j = 0; j < 3; ++j) {
                int64_t e = FE[3 * faces[t] + j];
                if (count[e] == 2 && !state[e]) {
                    state[e] = 1;
                    ntest++;
                }
            }
    }
    if (ntest == 0) {
        free(state);
        free(rec);
        return -1;
    }
    /* the edge's first corner slot (f1, k1) and its last (f2, k2), in one pass over the
     * faces: u, v, p from the first face, q from the second */
    for (int64_t f = 0; f < nf; ++f)
        for (int j = 0; j < 3; ++j) {
            int64_t e = FE[3 * f + j];
            uint8_t st = state[e];
            if (st == 1) {
                Rec *r = &rec[e];
                r->f1 = (int32_t)f;
                r->u = (int32_t)F[3 * f + j];
                r->v = (int32_t)F[3 * f + NEXT1[j]];
                r->p = (int32_t)F[3 * f + NEXT2[j]];
                state[e] = 2;
            } else if (st == 2) {
                rec[e].f2 = (int32_t)f;
                rec[e].q = (int32_t)F[3 * f + NEXT2[j]];
                state[e] = 3;
            }
        }
    int64_t k = 0;
    for (int64_t e = 0; e < ne; ++e) {
        if (state[e] != 3) continue; /* (count == 2 gives both slots) */
        const Rec *r = &rec[e];
        int64_t u = r->u, v = r->v, p = r->p, q = r->q;
        if (p == q) continue;
        double new_len, c1, c2;
        if (!flip_geometry(X, u, v, p, q, s, lo, &new_len, &c1, &c2)) continue;
        int64_t *o = out + 8 * k;
        o[0] = e;
        o[1] = r->f1;
        o[2] = r->f2;
        o[3] = u;
        o[4] = v;
        o[5] = p;
        o[6] = q;
        o[7] = 0;
        cos1[k] = c1;
        cos2[k] = c2;
        dist[k] = new_len;
        k++;
    }
    free(state);
    free(rec);
    return k;
}

static int cmp_pair(const void *x, const void *y) {
    const int64_t *a = (const int64_t *)x, *b = (const int64_t *)y;
    if (a[0] != b[0]) return (a[0] > b[0]) - (a[0] < b[0]);
    return (a[1] > b[1]) - (a[1] < b[1]);
}

/* _flip_surface after the arccos: excess (k) for the k rows of bp_growth_flip_test. The
 * candidates (excess > 1e-6, p-q not an edge) that rank first by (excess, edge) in both
 * faces, the first of each new key; F2 = F flipped, then _update_edges into E2, FE2, count2,
 * rest2 (ne rows: one edge in, one out per flip); changed: f1 of each flip, then f2. Returns
 * the number of flips (0: None). */
int64_t bp_growth_flip_apply(const int64_t *F, int64_t nf, const int64_t *E, int64_t ne,
                             const int64_t *FE, const int64_t *count, int64_t n,
                             const double *rest, int64_t k,
                             const int64_t *rows, const double *dist, const double *excess,
                             double s, double lo, int64_t *F2, int64_t *E2, int64_t *FE2,
                             int64_t *count2, double *rest2, int64_t *changed) {
    int64_t *pos = (int64_t *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(int64_t));
    int64_t *cand = (int64_t *)malloc((size_t)(k > 0 ? k : 1) * sizeof(int64_t));
    int64_t *kp = (int64_t *)malloc((size_t)(k > 0 ? k : 1) * 2 * sizeof(int64_t));
    if (pos == NULL || cand == NULL || kp == NULL) {
        free(pos);
        free(cand);
        free(kp);
        return BP_NO_MEMORY;
    }
    int64_t nc = 0;
    for (int64_t t = 0; t < k; ++t) {
        if (!(excess[t] > 1e-6)) continue;
        int64_t p = rows[8 * t + 5], q = rows[8 * t + 6];
        int64_t lo_ = p < q ? p : q, hi = p < q ? q : p;
        /* does p-q exist? E sorted by (min, max) */
        int64_t a = 0, b = ne;
        while (a < b) {
            int64_t mid = a + (b - a) / 2;
            if (E[2 * mid] < lo_ || (E[2 * mid] == lo_ && E[2 * mid + 1] < hi))
                a = mid + 1;
            else
                b = mid;
        }
        if (a < ne && E[2 * a] == lo_ && E[2 * a + 1] == hi) continue;
        cand[nc++] = t;
    }
    if (nc == 0) {
        free(pos);
        free(cand);
        free(kp);
        return 0;
    }
    for (int64_t e = 0; e < ne; ++e) pos[e] = -1;
    for (int64_t i = 0; i < nc; ++i) pos[rows[8 * cand[i]]] = cand[i];
    /* survivors: no other candidate edge of either face ranks above (excess, edge) */
    int64_t ns = 0;
    for (int64_t i = 0; i < nc; ++i) {
        int64_t t = cand[i], e = rows[8 * t];
        double x = excess[t];
        int best = 1;
        for (int side = 1; side <= 2 && best; ++side) {
            const int64_t *fe = FE + 3 * rows[8 * t + side];
            for (int j = 0; j < 3; ++j) {
                int64_t o = pos[fe[j]];
                if (o < 0 || fe[j] == e) continue;
                double y = excess[o];
                if (y > x || (y == x && fe[j] > e)) {
                    best = 0;
                    break;
                }
            }
        }
        if (best) cand[ns++] = t;
    }
    if (ns == 0) {
        free(pos);
        free(cand);
        free(kp);
        return 0;
    }
    /* the first of each new key p-q (np.unique(return_index=True), in candidate order) */
    for (int64_t i = 0; i < ns; ++i) {
        int64_t t = cand[i], p = rows[8 * t + 5], q = rows[8 * t + 6];
        kp[2 * i] = (p < q ? p : q) * n + (p < q ? q : p);
        kp[2 * i + 1] = i;
    }
    qsort(kp, (size_t)ns, 2 * sizeof(int64_t), cmp_pair);
    uint8_t *drop = (uint8_t *)calloc((size_t)ns, 1);
    int64_t *gone = (int64_t *)malloc((size_t)ns * sizeof(int64_t));
    int64_t *nk = (int64_t *)malloc((size_t)ns * sizeof(int64_t));
    double *nr = (double *)malloc((size_t)ns * sizeof(double));
    if (drop == NULL || gone == NULL || nk == NULL || nr == NULL) {
        free(pos);
        free(cand);
        free(kp);
        free(drop);
        free(gone);
        free(nk);
        free(nr);
        return BP_NO_MEMORY;
    }
    for (int64_t i = 1; i < ns; ++i)
        if (kp[2 * i] == kp[2 * (i - 1)]) drop[kp[2 * i + 1]] = 1;
    int64_t nflip = 0;
    if (F2 != F) memcpy(F2, F, (size_t)nf * 3 * sizeof(int64_t)); /* F2 == F: in place */
    for (int64_t i = 0; i < ns; ++i) {
        if (drop[i]) continue;
        int64_t t = cand[i];
        const int64_t *r = rows + 8 * t;
        int64_t p = r[5], q = r[6];
        nk[nflip] = (p < q ? p : q) * n + (p < q ? q : p);
        nr[nflip] = np_clip(dist[t], lo, s);
        cand[nflip++] = t;
    }
    for (int64_t i = 0; i < nflip; ++i) {
        const int64_t *r = rows + 8 * cand[i];
        int64_t f1 = r[1], u = r[3], p = r[5], q = r[6];
        F2[3 * f1] = u;
        F2[3 * f1 + 1] = q;
        F2[3 * f1 + 2] = p;
        changed[i] = f1;
    }
    for (int64_t i = 0; i < nflip; ++i) {
        const int64_t *r = rows + 8 * cand[i];
        int64_t f2 = r[2], v = r[4], p = r[5], q = r[6];
        F2[3 * f2] = q;
        F2[3 * f2 + 1] = v;
        F2[3 * f2 + 2] = p;
        changed[nflip + i] = f2;
    }
    for (int64_t i = 0; i < nflip; ++i) gone[i] = rows[8 * cand[i]];
    int64_t total = update_edges(E, ne, FE, nf, F2, nf, n, gone, nflip, nk, nr, nflip, rest,
                                 count, changed, 2 * nflip, E2, FE2, count2, rest2);
    free(pos);
    free(cand);
    free(kp);
    free(drop);
    free(gone);
    free(nk);
    free(nr);
    return total < 0 ? total : nflip;
}
