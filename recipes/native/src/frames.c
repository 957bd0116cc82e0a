/* Rotation-minimizing frames along a polyline: recipes/frames.py in C.
 *
 * Mirrors, operation for operation where practical:
 *   bp_frames_stencil_tangents  <- stencil_tangents (with its _chord_tangents fallback)
 *   bp_frames_chord_tangents    <- _chord_tangents
 *   bp_frames_transport         <- the rest of rotation_minimizing_frames once the unit
 *       tangents and the first normal r0 are known: _double_reflection_steps (with
 *       _minimal_rotation for degenerate steps), _reference_normals, quat_rotate, the
 *       cumulative angle psi, the closed curve's holonomy spread by arc length, _rotate_about,
 *       the final re-orthogonalization and the binormals T x N.
 *   bp_frames_repeated_point    <- validate_spine's test
 *   bp_tube_layout              <- the frames applied: recipes.sweep's vertices and topology,
 *       written straight into a Blender mesh by blender_bridge.meshes.tube_mesh (at the end).
 * Sums, products and dot products are taken in numpy's order (norms left to right, einsum's
 * dot products as its two-lane loop adds them, the stencil's reductions sequentially) and
 * divisions are divisions, so on this numpy build the result is the numpy path's to the bit
 * (tests/core/test_native_frames.py; a numpy whose einsum or trigonometry rounds otherwise
 * differs in the last bits). Arrays are (n, 3) float64, C order.
 */
#if defined(__linux__)
#define _DEFAULT_SOURCE /* madvise, pthreads */
#include <sys/mman.h>
#include <unistd.h>
#endif
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "threads.h"
#include "vec3.h"

#define EPS 1e-12

/* -- Threads: [0, count) in chunks, claimed by whichever thread is free --------------------
 *
 * The per-point stages below are independent from point to point, so large inputs are shared
 * among up to `threads` threads (this one included; threads.h), each writing only the chunks it
 * claims: the result is the same, bit for bit, for any number of threads. Chunks are claimed
 * from a counter, and the calling thread claims too, so a helper the scheduler does not run
 * in time (a loaded machine) only leaves its chunks to the caller, who waits for chunks in
 * progress only, never for a thread to start; a late helper finds nothing left and ends (the
 * job it shares is freed by whoever leaves it last). Below `min_each` items per thread, or
 * where no thread starts, the calling thread does everything. */
#define MAX_THREADS 8
typedef void (*range_fn)(void *ctx, int64_t a, int64_t b);

typedef struct {
    range_fn fn;
    void *ctx;
    int64_t count, chunk, chunks;
    int64_t next, done, refs; /* atomics */
} Job;

static void job_work(Job *job) {
    for (;;) {
        int64_t c = __atomic_fetch_add(&job->next, 1, __ATOMIC_SEQ_CST);
        if (c >= job->chunks) break;
        int64_t a = c * job->chunk, b = a + job->chunk < job->count ? a + job->chunk : job->count;
        job->fn(job->ctx, a, b);
        __atomic_add_fetch(&job->done, 1, __ATOMIC_SEQ_CST);
    }
}

static void job_leave(Job *job) {
    if (__atomic_sub_fetch(&job->refs, 1, __ATOMIC_SEQ_CST) == 0) free(job);
}

BP_THREAD_FN(job_thread, arg) {
    job_work((Job *)arg);
    job_leave((Job *)arg);
    BP_THREAD_END;
}

static void parallel_for(range_fn fn, void *ctx, int64_t count, int64_t threads,
                         int64_t min_each) {
    int64_t parts = threads < 1 ? 1 : threads > MAX_THREADS ? MAX_THREADS : threads;
    if (min_each > 0 && count / min_each < parts) parts = count / min_each;
    Job *job = parts > 1 ? malloc(sizeof(Job)) : NULL;
    if (job) {
        job->fn = fn, job->ctx = ctx, job->count = count;
        job->chunk = (min_each + 3) / 4; /* several chunks per thread: the free ones take more */
        job->chunks = (count + job->chunk - 1) / job->chunk;
        job->next = 0, job->done = 0, job->refs = 1;
        for (int64_t t = 1; t < parts; t++) {
            bp_thread tid;
            __atomic_add_fetch(&job->refs, 1, __ATOMIC_SEQ_CST);
            if (bp_thread_start(&tid, job_thread, job) != 0) {
                __atomic_sub_fetch(&job->refs, 1, __ATOMIC_SEQ_CST);
                break;
            }
            bp_thread_detach(tid);
        }
        job_work(job);
        while (__atomic_load_n(&job->done, __ATOMIC_SEQ_CST) < job->chunks) bp_thread_yield();
        job_leave(job);
        return;
    }
    fn(ctx, 0, count);
}

/* Points per thread below which a thread costs more than it saves. */
#define MIN_POINTS_EACH 4096

static double norm3(const double *v) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* The dot products of frames.py are np.einsum("ij,ij->i") (dot3, vec3.h); the norms are
 * np.linalg.norm, summed in order. */

/* _normalize: v / max(|v|, EPS), in place. */
static void normalize3(double *v) {
    double n = norm3(v);
    double d = n > EPS ? n : EPS;
    v[0] /= d;
    v[1] /= d;
    v[2] /= d;
}

static void normalize4(double *q) {
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double d = n > EPS ? n : EPS;
    q[0] /= d;
    q[1] /= d;
    q[2] /= d;
    q[3] /= d;
}

/* chord_parameter: s[0] = 0, s[i + 1] = s[i] + |p[i + 1] - p[i]| (closed: n + 1 values, the
 * last chord back to p[0]). */
static void chord_parameter(const double *p, int64_t n, int closed, double *s) {
    int64_t m = closed ? n : n - 1;
    s[0] = 0.0;
    for (int64_t i = 0; i < m; i++) {
        const double *a = p + 3 * i, *b = p + 3 * ((i + 1) % n);
        double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        s[i + 1] = s[i] + norm3(d);
    }
}

/* The unit chord from p[i] to p[j]. */
static void unit_chord(const double *p, int64_t i, int64_t j, double *out) {
    out[0] = p[3 * j] - p[3 * i];
    out[1] = p[3 * j + 1] - p[3 * i + 1];
    out[2] = p[3 * j + 2] - p[3 * i + 2];
    normalize3(out);
}

/* _chord_tangents at point i: the bisector of the adjacent unit chords. */
static void chord_tangent(const double *p, int64_t n, int closed, int64_t i, double *out) {
    double fwd[3], back[3], t[3];
    if (closed) {
        unit_chord(p, i, (i + 1) % n, fwd);
        int64_t h = (i - 1 + n) % n;
        unit_chord(p, h, (h + 1) % n, back);
    } else {
        int64_t f = i < n - 1 ? i : n - 2;
        int64_t b = i > 0 ? i - 1 : 0;
        unit_chord(p, f, f + 1, fwd);
        unit_chord(p, b, b + 1, back);
    }
    t[0] = fwd[0] + back[0];
    t[1] = fwd[1] + back[1];
    t[2] = fwd[2] + back[2];
    if (norm3(t) < 1e-9) {
        t[0] = fwd[0];
        t[1] = fwd[1];
        t[2] = fwd[2];
    }
    normalize3(t);
    out[0] = t[0];
    out[1] = t[1];
    out[2] = t[2];
}

void bp_frames_chord_tangents(const double *p, int64_t n, int64_t closed, double *out) {
    for (int64_t i = 0; i < n; i++) chord_tangent(p, n, (int)closed, i, out + 3 * i);
}

typedef struct {
    const double *p, *s;
    double total;
    int64_t n, w;
    int closed;
    double *out;
    int failed;
} Stencil;

/* stencil_tangents for points [a, b). */
static void stencil_range(void *ctx, int64_t a, int64_t b) {
    Stencil *st = (Stencil *)ctx;
    const double *p = st->p, *s = st->s;
    const int64_t n = st->n, w = st->w;
    const int closed = st->closed;
    double *x = malloc(sizeof(double) * (size_t)(5 * w));
    int64_t *idx = malloc(sizeof(int64_t) * (size_t)w);
    if (!x || !idx) {
        free(x);
        free(idx);
        st->failed = 1;
        return;
    }
    double *safe = x + w, *inv = x + 2 * w, *wt = x + 3 * w, *own = x + 4 * w;
    for (int64_t i = a; i < b; i++) {
        double xj = s[i];
        for (int64_t m = 0; m < w; m++) {
            if (closed) {
                int64_t base = i + m - w / 2;
                /* Python's floor division and modulo (base may be negative) */
                int64_t fd = base >= 0 ? base / n : -((-base + n - 1) / n);
                int64_t id = base - fd * n;
                idx[m] = id;
                x[m] = s[id] + st->total * (double)fd;
            } else {
                int64_t start = i - w / 2;
                if (start < 0) start = 0;
                if (start > n - w) start = n - w;
                idx[m] = start + m;
                x[m] = s[start + m];
            }
        }
        /* diff, own, safe, prod over the stencil, own weight (numpy's axis-0 reductions are
         * sequential in the stencil index) */
        double prod_all = 0.0, own_weight = 0.0;
        for (int64_t m = 0; m < w; m++) {
            double diff = xj - x[m];
            own[m] = diff == 0.0;
            safe[m] = own[m] != 0.0 ? 1.0 : diff;
            inv[m] = own[m] != 0.0 ? 0.0 : 1.0 / safe[m];
            if (m == 0) {
                prod_all = safe[0];
                own_weight = inv[0];
            } else {
                prod_all *= safe[m];
                own_weight += inv[m];
            }
        }
        for (int64_t k = 0; k < w; k++) {
            double denom = 1.0;
            for (int64_t m = 0; m < w; m++)
                if (m != k) denom *= x[k] - x[m];
            wt[k] = own[k] != 0.0 ? own_weight : prod_all / safe[k] / denom;
        }
        double d[3];
        for (int c = 0; c < 3; c++) {
            double acc = p[3 * idx[0] + c] * wt[0];
            for (int64_t m = 1; m < w; m++) acc += p[3 * idx[m] + c] * wt[m];
            d[c] = acc;
        }
        if (norm3(d) < 1e-6) chord_tangent(p, n, closed, i, d);
        normalize3(d);
        double *o = st->out + 3 * i;
        o[0] = d[0];
        o[1] = d[1];
        o[2] = d[2];
    }
    free(x);
    free(idx);
}

/* stencil_tangents (up to `threads` threads). Returns 0, or -1 when out of memory (the
 * caller takes the numpy path). */
int64_t bp_frames_stencil_tangents(const double *p, int64_t n, int64_t closed, int64_t width,
                                   int64_t threads, double *out) {
    int64_t w;
    if (closed) {
        int64_t cap = n % 2 ? n : n - 1;
        w = width < cap ? width : cap;
    } else {
        w = width < n ? width : n;
    }
    double *s = malloc(sizeof(double) * (size_t)(n + 1));
    if (!s) return -1;
    chord_parameter(p, n, (int)closed, s);
    Stencil st = {p, s, s[closed ? n : n - 1], n, w, (int)closed, out, 0};
    parallel_for(stencil_range, &st, n, threads, MIN_POINTS_EACH);
    free(s);
    return st.failed ? -1 : 0;
}

/* _minimal_rotation for one pair of unit vectors. */
static void minimal_rotation(const double *a, const double *b, double *q) {
    double c = dot3(a, b), axis[3];
    cross3(a, b, axis);
    q[0] = 1.0 + c;
    q[1] = axis[0];
    q[2] = axis[1];
    q[3] = axis[2];
    if (1.0 + c < 1e-12) {
        double helper[3] = {0.0, 0.0, 0.0}, perp[3];
        if (fabs(a[0]) < 0.9)
            helper[0] = 1.0;
        else
            helper[1] = 1.0;
        cross3(a, helper, perp);
        normalize3(perp);
        q[0] = 0.0;
        q[1] = perp[0];
        q[2] = perp[1];
        q[3] = perp[2];
    }
    normalize4(q);
}

/* _double_reflection_steps for the step from (p0, t0) to (p1, t1). */
static void double_reflection(const double *p0, const double *p1, const double *t0,
                              const double *t1, double *q) {
    double a[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    normalize3(a);
    double f = 2.0 * dot3(a, t0);
    double tl[3] = {t0[0] - f * a[0], t0[1] - f * a[1], t0[2] - f * a[2]};
    double v2[3] = {t1[0] - tl[0], t1[1] - tl[1], t1[2] - tl[2]};
    double n2 = norm3(v2);
    double d = n2 > EPS ? n2 : EPS;
    double b[3] = {v2[0] / d, v2[1] / d, v2[2] / d}, ab[3];
    cross3(a, b, ab);
    q[0] = dot3(a, b);
    q[1] = ab[0];
    q[2] = ab[1];
    q[3] = ab[2];
    normalize4(q);
    if (n2 < 1e-9) minimal_rotation(t0, t1, q);
}

/* _reference_normals for one unit tangent (Duff et al. 2017). */
static void reference_normal(const double *t, double *u) {
    double sign = t[2] >= 0.0 ? 1.0 : -1.0;
    double a = -1.0 / (sign + t[2]);
    double b = t[0] * t[1] * a;
    u[0] = 1.0 + sign * (t[0] * t[0]) * a;
    u[1] = sign * b;
    u[2] = -sign * t[0];
}

/* _signed_angle from a to b about axis. */
static double signed_angle(const double *a, const double *b, const double *axis) {
    double c[3];
    cross3(a, b, c);
    return atan2(dot3(c, axis), dot3(a, b));
}

typedef struct {
    const double *p, *tan, *r0;
    int64_t n, m;
    double *q, *psi, *ref, *normals, *binormals;
} Transport;

/* Steps [a, b) (their quaternions) and points [a, b) (their reference normals). */
static void transport_steps(void *ctx, int64_t a, int64_t b) {
    Transport *T = (Transport *)ctx;
    const int64_t n = T->n;
    for (int64_t i = a; i < b && i < T->m; i++) {
        int64_t j = i + 1 == n ? 0 : i + 1;
        double_reflection(T->p + 3 * i, T->p + 3 * j, T->tan + 3 * i, T->tan + 3 * j,
                          T->q + 4 * i);
    }
    for (int64_t i = a; i < b && i < n; i++) reference_normal(T->tan + 3 * i, T->ref + 3 * i);
}

/* delta_i of steps [a, b) into psi[i + 1]: the angle from u_(i+1) to u_i carried by step i
 * (quat_rotate: v + 2 (w (u x v) + u x (u x v))), projected off t_(i+1). */
static void transport_angles(void *ctx, int64_t a, int64_t b) {
    Transport *T = (Transport *)ctx;
    const int64_t n = T->n;
    for (int64_t i = a; i < b; i++) {
        int64_t j = i + 1 == n ? 0 : i + 1;
        const double *t1 = T->tan + 3 * j, *qi = T->q + 4 * i, *u = T->ref + 3 * i;
        double uv[3], uuv[3], c[3];
        cross3(qi + 1, u, uv);
        cross3(qi + 1, uv, uuv);
        for (int k = 0; k < 3; k++) c[k] = u[k] + 2.0 * (qi[0] * uv[k] + uuv[k]);
        double along = dot3(c, t1);
        for (int k = 0; k < 3; k++) c[k] -= along * t1[k];
        normalize3(c);
        T->psi[i + 1] = signed_angle(T->ref + 3 * j, c, t1);
    }
}

/* Normals and binormals of points [a, b): u_i turned by psi_i about t_i (_rotate_about),
 * re-orthogonalized, then B = T x N. */
static void transport_frames(void *ctx, int64_t a, int64_t b) {
    Transport *T = (Transport *)ctx;
    for (int64_t i = a; i < b; i++) {
        const double *t = T->tan + 3 * i, *u = T->ref + 3 * i;
        double cr[3], v[3];
        double c = cos(T->psi[i]), sn = sin(T->psi[i]);
        double dt = dot3(t, u);
        cross3(t, u, cr);
        for (int k = 0; k < 3; k++) v[k] = u[k] * c + cr[k] * sn + t[k] * dt * (1.0 - c);
        double along = dot3(v, t);
        for (int k = 0; k < 3; k++) v[k] = v[k] - along * t[k];
        normalize3(v);
        double *nn = T->normals + 3 * i;
        nn[0] = v[0];
        nn[1] = v[1];
        nn[2] = v[2];
        cross3(t, v, T->binormals + 3 * i);
    }
}

/* Frames from unit tangents tan (n, 3) and the first normal r0 (unit, normal to tan[0]):
 * normals and binormals (n, 3), by up to `threads` threads. Each stage is its own pass over
 * independent points (as numpy's are; the cumulative sum alone is sequential), which also
 * lets one processor overlap the division and square-root chains of consecutive points.
 * Returns 0, or -1 when out of memory. */
int64_t bp_frames_transport(const double *p, const double *tan, int64_t n, int64_t closed,
                            const double *r0, int64_t threads, double *normals,
                            double *binormals) {
    int64_t m = closed ? n : n - 1; /* steps */
    /* scratch: the steps' quaternions (4 m), psi (m + 1: delta first, in place), the
     * reference normals (3 n) and the closed curve's arc lengths (n + 1) */
    double *q = malloc(sizeof(double) * (size_t)(4 * m + (m + 1) + 3 * n + (n + 1)));
    if (!q) return -1;
    double *psi = q + 4 * m, *ref = psi + (m + 1), *s = ref + 3 * n;
    Transport T = {p, tan, r0, n, m, q, psi, ref, normals, binormals};
    parallel_for(transport_steps, &T, n > m ? n : m, threads, MIN_POINTS_EACH);
    psi[0] = signed_angle(ref, r0, tan);
    parallel_for(transport_angles, &T, m, threads, MIN_POINTS_EACH);
    /* psi = psi0 + cumsum(delta) (numpy's cumsum: the running sum, then psi0 added) */
    double cum = 0.0;
    for (int64_t i = 1; i <= m; i++) {
        cum = i == 1 ? psi[1] : cum + psi[i];
        psi[i] = psi[0] + cum;
    }
    if (closed) {
        /* psi[m] is r0 carried once around: spread the holonomy by arc length */
        double x = psi[m] - psi[0];
        double phi = atan2(sin(x), cos(x));
        chord_parameter(p, n, 1, s);
        for (int64_t i = 0; i < n; i++) psi[i] = psi[i] - phi * s[i] / s[n];
    }
    parallel_for(transport_frames, &T, n, threads, MIN_POINTS_EACH);
    free(q);
    return 0;
}

/* validate_spine's test: the first i >= 1 whose point repeats point i - 1 (chord at most
 * 1e-9 of the largest extent), n when a closed curve's last point repeats its first, or -1. */
int64_t bp_frames_repeated_point(const double *p, int64_t n, int64_t closed) {
    if (n <= 0) return -1;
    double lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
    for (int64_t i = 1; i < n; i++)
        for (int c = 0; c < 3; c++) {
            double v = p[3 * i + c];
            if (v < lo[c]) lo[c] = v;
            if (v > hi[c]) hi[c] = v;
        }
    double extent = hi[0] - lo[0];
    for (int c = 1; c < 3; c++)
        if (hi[c] - lo[c] > extent) extent = hi[c] - lo[c];
    double tol = 1e-9 * (extent > 1e-9 ? extent : 1e-9);
    for (int64_t i = 1; i < n; i++) {
        double d[3] = {p[3 * i] - p[3 * i - 3], p[3 * i + 1] - p[3 * i - 2],
                       p[3 * i + 2] - p[3 * i - 1]};
        if (norm3(d) <= tol) return i;
    }
    if (closed) {
        const double *a = p + 3 * (n - 1);
        double d[3] = {a[0] - p[0], a[1] - p[1], a[2] - p[2]};
        if (norm3(d) <= tol) return n;
    }
    return -1;
}

/* -- Frames applied: a tube's vertices and topology (bp_tube_layout, at the end) --------- */

/* Prepare a large array about to be written for the first time (Linux only; hints that
 * change no contents): its first touch would take one page fault per 4 KiB, which on the
 * project's VM is most of the time of writing a 640k-vertex mesh. Ask for transparent huge
 * pages where the array spans them (numpy advises its own large arrays the same way) and, when
 * one thread will write it, populate the pages in one call (MADV_POPULATE_WRITE, Linux 5.14;
 * older kernels refuse it, and the faults then happen as usual). Whole pages inside the array
 * only. */
static void prepare_pages(void *p, int64_t nbytes, int populate) {
#if defined(__linux__)
    if (p == NULL || nbytes < (int64_t)1 << 16) return;
    uintptr_t page = (uintptr_t)sysconf(_SC_PAGESIZE);
    uintptr_t lo = ((uintptr_t)p + page - 1) / page * page;
    uintptr_t hi = ((uintptr_t)p + (uintptr_t)nbytes) / page * page;
    if (hi <= lo) return;
#if defined(MADV_HUGEPAGE)
    if (hi - lo >= (uintptr_t)4 << 20) madvise((void *)lo, hi - lo, MADV_HUGEPAGE);
#endif
    if (populate) madvise((void *)lo, hi - lo, 23 /* MADV_POPULATE_WRITE */);
#else
    (void)p;
    (void)nbytes;
    (void)populate;
#endif
}

typedef struct {
    const double *P, *N, *B, *rx, *ry, *sec;
    int64_t n, k, bands, nv, nq, use_caps;
    int64_t ring0, ring_i, rail0, rail_i, rail_j; /* edge indices, see bp_tube_layout */
    float *positions;
    int32_t *edges, *corner_verts, *corner_edges, *face_offsets;
    int64_t i0, i1; /* the rings this part writes */
} TubeLayout;

/* Everything that belongs to rings [i0, i1): their vertices and ring edges, the bands (rails
 * and quads) that start on them, and the caps when the range holds the last ring. */
static void tube_layout_part(const TubeLayout *t) {
    const int64_t n = t->n, k = t->k;
    const int64_t i0 = t->i0, i1 = t->i1, b1 = i1 < t->bands ? i1 : t->bands;
    if (t->positions) {
        /* per ring: x_j, y_j (float32 of the double products, as sweep's astype), then the
         * three coordinates in sweep's order: x N, + y B, + P */
        float xs[512], ys[512];
        for (int64_t i = i0; i < i1; i++) {
            const float p0 = (float)t->P[3 * i], p1 = (float)t->P[3 * i + 1],
                        p2 = (float)t->P[3 * i + 2];
            const float n0 = (float)t->N[3 * i], n1 = (float)t->N[3 * i + 1],
                        n2 = (float)t->N[3 * i + 2];
            const float c0 = (float)t->B[3 * i], c1 = (float)t->B[3 * i + 1],
                        c2 = (float)t->B[3 * i + 2];
            const double rxi = t->rx[i], ryi = t->ry[i];
            float *out = t->positions + 3 * i * k;
            for (int64_t j0 = 0; j0 < k; j0 += 512) {
                const int64_t len = k - j0 < 512 ? k - j0 : 512;
                for (int64_t j = 0; j < len; j++) {
                    xs[j] = (float)(rxi * t->sec[2 * (j0 + j)]);
                    ys[j] = (float)(ryi * t->sec[2 * (j0 + j) + 1]);
                }
                float *o = out + 3 * j0;
                for (int64_t j = 0; j < len; j++, o += 3) {
                    const float x = xs[j], y = ys[j];
                    float v0 = x * n0, v1 = x * n1, v2 = x * n2;
                    v0 += y * c0;
                    v1 += y * c1;
                    v2 += y * c2;
                    o[0] = v0 + p0;
                    o[1] = v1 + p1;
                    o[2] = v2 + p2;
                }
            }
        }
    }
    if (t->edges) {
        for (int64_t i = i0; i < i1; i++) {
            int32_t *e = t->edges + 2 * (t->ring0 + t->ring_i * i);
            const int32_t a0 = (int32_t)(i * k);
            for (int32_t j = 0; j < (int32_t)k - 1; j++, e += 2) {
                e[0] = a0 + j;
                e[1] = a0 + j + 1;
            }
            e[0] = a0 + (int32_t)k - 1;
            e[1] = a0;
        }
        /* rails, in the order they are stored so the writes are sequential: order 1 (rail_i
         * 1) all rails of section point j, then j + 1; order 0 ring by ring */
        if (t->rail_i == 1) {
            for (int64_t j = 0; j < k; j++) {
                int32_t *e = t->edges + 2 * (t->rail0 + t->rail_j * j + i0);
                for (int64_t i = i0; i < b1; i++, e += 2) {
                    e[0] = (int32_t)(i * k + j);
                    e[1] = (int32_t)((i + 1 == n ? 0 : i + 1) * k + j);
                }
            }
        } else {
            for (int64_t i = i0; i < b1; i++) {
                int32_t *e = t->edges + 2 * (t->rail0 + t->rail_i * i);
                const int32_t a0 = (int32_t)(i * k), b0 = (int32_t)((i + 1 == n ? 0 : i + 1) * k);
                for (int32_t j = 0; j < (int32_t)k; j++, e += 2) {
                    e[0] = a0 + j;
                    e[1] = b0 + j;
                }
            }
        }
    }
    if (t->corner_verts || t->corner_edges) {
        /* quad (i, j): corners a, a1, b1, b (j1 = j + 1 wraps to 0 on the last quad of a
         * band); each array in its own sequential pass */
        for (int64_t i = i0; i < b1; i++) {
            const int64_t i1n = i + 1 == n ? 0 : i + 1;
            const int32_t a0 = (int32_t)(i * k), b0 = (int32_t)(i1n * k);
            if (t->corner_verts) {
                int32_t *cv = t->corner_verts + 4 * i * k;
                for (int64_t j = 0; j < k; j++, cv += 4) {
                    const int32_t j1 = (int32_t)(j == k - 1 ? 0 : j + 1);
                    cv[0] = a0 + (int32_t)j;
                    cv[1] = a0 + j1;
                    cv[2] = b0 + j1;
                    cv[3] = b0 + (int32_t)j;
                }
            }
            if (t->corner_edges) {
                int32_t *ce = t->corner_edges + 4 * i * k;
                const int32_t ra = (int32_t)(t->ring0 + t->ring_i * i);
                const int32_t rb = (int32_t)(t->ring0 + t->ring_i * i1n);
                const int32_t rail = (int32_t)(t->rail0 + t->rail_i * i);
                const int32_t step = (int32_t)t->rail_j;
                for (int64_t j = 0; j < k; j++, ce += 4) {
                    const int32_t j1 = (int32_t)(j == k - 1 ? 0 : j + 1);
                    ce[0] = ra + (int32_t)j;
                    ce[1] = rail + step * j1;
                    ce[2] = rb + (int32_t)j;
                    ce[3] = rail + step * (int32_t)j;
                }
            }
        }
        if (t->use_caps && i1 == n) {
            int64_t last = (n - 1) * k, at = 4 * t->nq;
            for (int64_t j = 0; j < k; j++) {
                int64_t r = k - 1 - j; /* ring 0 reversed */
                if (t->corner_verts) {
                    t->corner_verts[at + j] = (int32_t)r;
                    t->corner_verts[at + k + j] = (int32_t)(last + j);
                }
                if (t->corner_edges) {
                    t->corner_edges[at + j] = (int32_t)(t->ring0 + (r == 0 ? k - 1 : r - 1));
                    t->corner_edges[at + k + j] = (int32_t)(t->ring0 + t->ring_i * (n - 1) + j);
                }
            }
        }
    }
    if (t->face_offsets) {
        for (int64_t q = i0 * k; q < b1 * k; q++) t->face_offsets[q] = (int32_t)(4 * q);
        if (t->use_caps && i1 == n) {
            t->face_offsets[t->nq] = (int32_t)(4 * t->nq);
            t->face_offsets[t->nq + 1] = (int32_t)(4 * t->nq + k);
        }
    }
}

static void tube_layout_range(void *ctx, int64_t a, int64_t b) {
    TubeLayout part = *(const TubeLayout *)ctx;
    part.i0 = a, part.i1 = b;
    tube_layout_part(&part);
}

/* bp_tube_layout writes the mesh of recipes.sweep.sweep for the frames (P, N, B) of n rings
 * and a section (k, 2): vertex i k + j at P_i + x_ij N_i + y_ij B_i with
 * x_ij = float32(rx_i sec_j,x), y_ij = float32(ry_i sec_j,y), in float32 arithmetic in
 * sweep's order (x N, then + y B, then + P), so the positions are sweep's to the bit. Faces and
 * corners are tube_faces' (quad (i, j): a, a1, b1, b; caps: ring 0 reversed, then the last
 * ring). The edge table has two orders, the same edges either way:
 *   order 0, tube_faces': ring edge i k + j joins (i, j)-(i, j + 1), then rail edge
 *            n k + i k + j joins (i, j)-(i + 1, j);
 *   order 1, Geometry Nodes Curve to Mesh's: rail j bands + i first, then ring edge
 *            bands k + i k + j (the blender_bridge tube builder keeps Blender's own layout).
 * Any output pointer may be NULL (not written). face_offsets receives one start per face (the
 * caller's array holds the final total). A large mesh is written by up to `threads` threads
 * (parallel_for), each taking a range of rings (Blender's Curve to Mesh, the baseline, uses
 * every core too). Returns 0, or -1 for sizes int32 cannot index. */
int64_t bp_tube_layout(const double *P, const double *N, const double *B, const double *rx,
                       const double *ry, int64_t n, const double *sec, int64_t k,
                       int64_t closed, int64_t caps, int64_t order, int64_t threads,
                       float *positions, int32_t *edges, int32_t *corner_verts,
                       int32_t *corner_edges, int32_t *face_offsets) {
    int64_t nv = n * k, bands = closed ? n : n - 1, nq = bands * k;
    int use_caps = caps && !closed;
    if (n < 2 || k < 3 || 4 * nq + 2 * k >= INT32_MAX || nv + nq >= INT32_MAX) return -1;
    /* one thread below ~100k vertices: a thread costs more than it saves */
    int64_t rings_each = k > 0 ? (100000 / 2 + k - 1) / k : n;
    int64_t nc = 4 * nq + (use_caps ? 2 * k : 0), nf = nq + (use_caps ? 2 : 0);
    int populate = threads <= 1 || n / rings_each < 2;
    prepare_pages(positions, 12 * nv, populate);
    prepare_pages(edges, 8 * (nv + nq), populate);
    prepare_pages(corner_verts, 4 * nc, populate);
    prepare_pages(corner_edges, 4 * nc, populate);
    prepare_pages(face_offsets, 4 * nf, populate);
    TubeLayout L;
    L.P = P, L.N = N, L.B = B, L.rx = rx, L.ry = ry, L.sec = sec;
    L.n = n, L.k = k, L.bands = bands, L.nv = nv, L.nq = nq, L.use_caps = use_caps;
    L.ring0 = order ? nq : 0, L.ring_i = k, L.rail0 = order ? 0 : nv;
    L.rail_i = order ? 1 : k, L.rail_j = order ? bands : 1;
    L.positions = positions, L.edges = edges, L.corner_verts = corner_verts;
    L.corner_edges = corner_edges, L.face_offsets = face_offsets;
    L.i0 = 0, L.i1 = n;
    parallel_for(tube_layout_range, &L, n, threads, rings_each);
    return 0;
}
