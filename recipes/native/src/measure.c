/* mesh_stats' hot part (recipes/measure.py, `_native_stats`): the edge table, fans, pieces,
 * coincident positions and the geometric sums, each in a few linear passes.
 *
 * Inputs are MeshArrays' own arrays: vertices (nv, 3) float32, corner_verts, face_starts,
 * face_sizes and edges (nw, 2) int32, faces lying corner after corner (face_starts the
 * running sum of face_sizes). A kernel returns a negative status for anything else (a face
 * of no corner, an index out of range, sizes past int32's range, no memory) and the caller
 * then takes the numpy path, which gives that input's answer or error as it always did.
 * Every allocation is a fixed multiple of the input's size.
 *
 * Floating point mirrors the numpy path's operations in its order (built with
 * -ffp-contract=off, no fast-math): each per-triangle and per-corner number is the one the
 * 1-D column arithmetic gives, per-face sums run in corner order from 0.0 (np.bincount),
 * vertex sums row after row from 0.0 (np.mean(axis=0) on an (n, 3) array), and the two
 * totals (area, volume) reproduce np.sum's pairwise summation (numpy's pairwise_sum: blocks
 * of at most 128 summed with 8 accumulators, halves split at a multiple of 8), so the dict
 * is the numpy path's bit for bit (tests/core/test_native_measure.py).
 */
#if defined(__linux__)
#define _DEFAULT_SOURCE /* madvise, posix_memalign */
#include <sys/mman.h>
#endif
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define BP_BAD_INPUT (-1)
#define BP_NO_MEMORY (-2)
#define BP_TOO_LARGE (-3)

/* ---------------------------------------------------------------- memory -------------- */

/* A large buffer (n bytes, zeroed when zero), on Linux in transparent huge pages where the
 * system allows them (madvise): one page fault per 2 MiB instead of per 4 KiB (a fault
 * costs ~4 us on this project's machines: ~1 ms per MiB of fresh memory otherwise), and the
 * random look-ups (edge table, hash table) miss the TLB less. Freed with free(). */
static void *big(size_t n, int zero) {
    if (n == 0) n = 1;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (n >= ((size_t)1 << 20)) {
        void *p = NULL;
        size_t huge = (size_t)2 << 20;
        if (posix_memalign(&p, huge, (n + huge - 1) / huge * huge) == 0) {
            madvise(p, (n + huge - 1) / huge * huge, MADV_HUGEPAGE);
            if (zero) memset(p, 0, n);
            return p;
        }
        return NULL;
    }
#endif
    return zero ? calloc(n, 1) : malloc(n);
}

/* ---------------------------------------------------------------- union-find ---------- */

/* Root of x with path halving; parents always point to a smaller index (links below). */
static int32_t uf_find(int32_t *parent, int32_t x) {
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

/* Join the sets of a and b, the larger root under the smaller: a component's root is its
 * smallest member. */
static void uf_union(int32_t *parent, int32_t a, int32_t b) {
    a = uf_find(parent, a);
    b = uf_find(parent, b);
    if (a < b) {
        parent[b] = a;
    } else if (b < a) {
        parent[a] = b;
    }
}

/* ---------------------------------------------------------------- sorting -------------- */

static int cmp_u64(const void *x, const void *y) {
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return (a > b) - (a < b);
}

static void sort_u64(uint64_t *a, int64_t n) {
    if (n > 24) {
        qsort(a, (size_t)n, sizeof(uint64_t), cmp_u64);
        return;
    }
    for (int64_t i = 1; i < n; i++) {
        uint64_t x = a[i];
        int64_t j = i - 1;
        while (j >= 0 && a[j] > x) {
            a[j + 1] = a[j];
            j--;
        }
        a[j + 1] = x;
    }
}

/* ---------------------------------------------------------------- topology ------------- */

#if defined(__GNUC__) || defined(__clang__)
#define PREFETCH(p) __builtin_prefetch(p)
#else
#define PREFETCH(p) ((void)0)
#endif

typedef struct {
    int32_t *part, *ehi; /* ehi: each face edge's higher vertex, in edge order (or NULL) */
    uint8_t *used, *bad_v;
    int64_t ne, boundary, nm_edges, inconsistent, nm_vertices, wire;
} Tally;

/* The vertex a's corners, k of them, each as (b << 32) | q: its face's next and previous
 * corners' vertices (the half-edges a -> b and q -> a). Every half-edge with an end at a
 * is one of these corners' outgoing or incoming one.
 * Fast case: a closed, consistently oriented, single-fan vertex (each neighbour once as a
 * b and once as a q, the corners one cycle of fan steps "the corner whose q is my b", no
 * edge to itself): all its edges are used twice, once each way. Returns 1 having tallied
 * the vertex, or 0 (the caller takes the general case). */
static int vertex_fast(Tally *t, int32_t a, const uint64_t *ent, int64_t k) {
    if (k < 2 || k > 16) return 0;
    int32_t b[16], q[16];
    for (int64_t i = 0; i < k; i++) {
        b[i] = (int32_t)(ent[i] >> 32);
        q[i] = (int32_t)(ent[i] & 0xFFFFFFFFu);
        if (b[i] == a || q[i] == a) return 0;
    }
    /* The walk from corner 0 by fan steps (to the first corner whose q is this one's b)
     * must come back to corner 0 at its k-th step and not before: it then visited k
     * distinct corners (a walk that repeated another corner would cycle without corner 0),
     * so the steps are a single cycle through every corner. */
    int64_t c = 0;
    for (int64_t step = 1; step <= k; step++) {
        int64_t j = 0;
        while (j < k && q[j] != b[c]) j++;
        if (j == k) return 0; /* no corner takes the edge back: not closed here */
        c = j;
        if ((c == 0) != (step == k)) return 0; /* back too early (several fans), or never */
    }
    /* a single cycle: a bijection, so the b are distinct and are the q, every edge used once
     * each way */
    t->used[a] = 1;
    for (int64_t i = 0; i < k; i++) {
        if (b[i] > a) {
            if (t->ehi) t->ehi[t->ne] = b[i];
            t->ne++;
            uf_union(t->part, a, b[i]);
        }
    }
    return 1;
}

/* Any vertex: its half-edges sorted by the other end (entries (other << 32) | (corner << 1)
 * | incoming), grouped into neighbours; an edge is tallied at its lower end (a self-loop:
 * its outgoing half-edges only, the incoming ones being the same); the fans are the
 * components of the neighbours joined by each corner (its outgoing and incoming edges'
 * neighbours; union-find on the groups). scratch: 4 k int64. */
static void vertex_general(Tally *t, int32_t a, const uint64_t *ent, int64_t k,
                           uint64_t *scratch) {
    int64_t n = 2 * k;
    uint64_t *e = scratch;
    int32_t *gout = (int32_t *)(scratch + n), *gin = gout + k, *grp = gin + k;
    for (int64_t i = 0; i < k; i++) {
        uint64_t bq = ent[i];
        e[2 * i] = (bq & 0xFFFFFFFF00000000ull) | ((uint64_t)i << 1);
        e[2 * i + 1] = (bq << 32) | ((uint64_t)i << 1) | 1u;
    }
    sort_u64(e, n);
    int64_t groups = 0;
    t->used[a] = 1;
    for (int64_t i = 0; i < n;) {
        int32_t x = (int32_t)(e[i] >> 32);
        int64_t out = 0, in = 0, j = i;
        for (; j < n && (int32_t)(e[j] >> 32) == x; j++) {
            uint32_t tag = (uint32_t)(e[j] & 0xFFFFFFFFu);
            if (tag & 1u) {
                in++;
                gin[tag >> 1] = (int32_t)groups;
            } else {
                out++;
                gout[tag >> 1] = (int32_t)groups;
            }
        }
        grp[groups] = (int32_t)groups;
        groups++;
        if (x >= a) {
            int64_t uses = x > a ? out + in : out, forward = x > a ? out : 0;
            if (t->ehi) t->ehi[t->ne] = x;
            t->ne++;
            t->boundary += uses == 1;
            t->nm_edges += uses > 2;
            t->inconsistent += uses == 2 && forward != 1;
            if (uses != 2 || forward != 1) t->bad_v[a] = 1;
            uf_union(t->part, a, x);
        }
        i = j;
    }
    int64_t joined = 0;
    for (int64_t i = 0; i < k; i++) {
        int32_t r = uf_find(grp, gout[i]), s = uf_find(grp, gin[i]);
        if (r != s) {
            joined++;
            if (r < s) grp[s] = r;
            else grp[r] = s;
        }
    }
    t->nm_vertices += groups - joined > 1;
}

/* Whether the edge lo - hi is a face edge: among lo's edges to higher (or equal) vertices,
 * ehi[s..e). */
static int face_edge(const int32_t *ehi, int64_t s, int64_t e, int32_t hi) {
    for (int64_t i = s; i < e; i++)
        if (ehi[i] == hi) return 1;
    return 0;
}

/* Topology of any polygon and wire mesh, as mesh_stats defines it (recipes/measure.py).
 *
 * Everything is decided about one vertex at a time from its own corners, without an edge
 * table: the corners are bucketed by vertex (a counting sort), each as its face's next and
 * previous vertices, so a vertex sees every half-edge it is an end of (each is one of its
 * corners' outgoing or incoming edge). An edge is tallied at its lower vertex: its face
 * uses give boundary (1), non-manifold (3+) and inconsistent (2, not once each way) edges.
 * A vertex's fans are the components of its neighbours joined at each corner: the numpy
 * path's half-edge nodes (edge, endpoint) at that vertex, joined the same way. Meshes
 * number neighbouring vertices closely, so the buckets are written and read nearly in
 * order. Only where edges are listed, the face edges are also kept by lower vertex (ehi,
 * estart: the edge table, in vertex order) and each listed edge looked up there (prefetched
 * ahead: the bridge may list them in any order); those no face uses are sorted, and the
 * distinct ones are the wire edges. Pieces: union-find over the vertices joined by face and
 * wire edges.
 *
 * general_only: skip the closed-vertex fast case (tests compare the two).
 * part (nv,) out: each vertex's piece, named by its smallest vertex; bad (nv,) out: 1 for a
 * piece with an edge not used exactly twice once each way. out (9,): face edges, boundary,
 * non-manifold and inconsistent edges, non-manifold vertices, wire edges, loose vertices,
 * pieces (with a vertex on an edge), and the pieces holding a face none of whose edges is
 * bad: the closed shells where no face is of zero width and no vertices coincide within a
 * piece (else bp_mesh_shells counts them after both are known). Returns 0, or a negative
 * status (module notes). */
int64_t bp_mesh_topology(int64_t nv, int64_t nf, const int32_t *starts, const int32_t *sizes,
                         int64_t nc, const int32_t *cv, int64_t nw, const int32_t *edges,
                         int64_t general_only, int32_t *part, uint8_t *bad, int64_t *out) {
    if (nv < 0 || nf < 0 || nc < 0 || nw < 0) return BP_BAD_INPUT;
    /* corners are numbered by int32 here (and 2 x a vertex's corners in 32 bits) */
    if (nv >= INT32_MAX || nc >= INT32_MAX / 2) return BP_TOO_LARGE;

    int32_t *bucket = big(((size_t)nv + 1) * sizeof(int32_t), 1);
    uint8_t *flags = big(2 * (size_t)nv + 1, 1);
    uint64_t *ent = big((size_t)nc * sizeof(uint64_t), 0);
    uint64_t *scratch = NULL, *loose_edges = NULL;
    int32_t *estart = NULL, *ehi = NULL;
    int64_t status = 0;
    if (!bucket || !flags || !ent) {
        status = BP_NO_MEMORY;
        goto done;
    }

    /* Layout checked (faces of a corner or more, lying corner after corner, filling the
     * corners; indices in range) while the buckets are counted: bucket[v + 1]. */
    int64_t run = 0;
    for (int64_t f = 0; f < nf; f++) {
        int64_t s = starts[f], e = s + sizes[f];
        if (sizes[f] < 1 || s != run || e > nc) {
            status = BP_BAD_INPUT;
            goto done;
        }
        run = e;
        for (int64_t c = s; c < e; c++) {
            int32_t a = cv[c];
            if (a < 0 || a >= nv) {
                status = BP_BAD_INPUT;
                goto done;
            }
            bucket[a + 1]++;
        }
    }
    if (run != nc) {
        status = BP_BAD_INPUT;
        goto done;
    }
    for (int64_t i = 0; i < 2 * nw; i++) {
        if (edges[i] < 0 || edges[i] >= nv) {
            status = BP_BAD_INPUT;
            goto done;
        }
    }
    int64_t widest = 0;
    for (int64_t v = 0; v < nv; v++) {
        if (bucket[v + 1] > widest) widest = bucket[v + 1];
        bucket[v + 1] += bucket[v];
    }
    /* The scatter leaves bucket[v] at the end of v's entries: v's are bucket[v-1]..bucket[v]. */
    for (int64_t f = 0; f < nf; f++) {
        int64_t s = starts[f], e = s + sizes[f];
        for (int64_t c = s; c < e; c++) {
            uint32_t b = (uint32_t)cv[c + 1 < e ? c + 1 : s];
            uint32_t q = (uint32_t)cv[c > s ? c - 1 : e - 1];
            ent[bucket[cv[c]]++] = ((uint64_t)b << 32) | q;
        }
    }
    scratch = malloc((size_t)(widest > 0 ? 4 * widest : 1) * sizeof(uint64_t));
    loose_edges = big((size_t)nw * sizeof(uint64_t), 0);
    if (nw) { /* the face edges by lower vertex, for the listed edges' look-ups */
        estart = big(((size_t)nv + 1) * sizeof(int32_t), 0);
        ehi = big((size_t)nc * sizeof(int32_t), 0);
    }
    if (!scratch || !loose_edges || (nw && (!estart || !ehi))) {
        status = BP_NO_MEMORY;
        goto done;
    }

    for (int64_t v = 0; v < nv; v++) part[v] = (int32_t)v;
    Tally t = {part, ehi, flags, flags + nv, 0, 0, 0, 0, 0, 0};
    for (int64_t v = 0; v < nv; v++) {
        int64_t s = v ? bucket[v - 1] : 0, k = bucket[v] - s;
        if (estart) estart[v] = (int32_t)t.ne;
        if (!k) continue;
        if (general_only || !vertex_fast(&t, (int32_t)v, ent + s, k))
            vertex_general(&t, (int32_t)v, ent + s, k, scratch);
    }

    /* Listed edges, in any order (the bridge's): each looked up among its lower vertex's
     * face edges (their starts fetched 2 D ahead, the edges D ahead of the scan); those no
     * face uses are kept. */
    enum { D = 16 };
    int64_t ring[D], nloose = 0;
    if (estart) estart[nv] = (int32_t)t.ne;
#define LO(w) (edges[2 * (w)] < edges[2 * (w) + 1] ? edges[2 * (w)] : edges[2 * (w) + 1])
    for (int64_t w = 0; w < nw + D; w++) {
        if (w >= D) { /* edge w - D, its start in ring[w % D] */
            int64_t u = w - D;
            int32_t x = edges[2 * u], y = edges[2 * u + 1];
            int32_t lo = x < y ? x : y, hi = x < y ? y : x;
            if (!face_edge(ehi, ring[w % D], estart[lo + 1], hi))
                loose_edges[nloose++] = ((uint64_t)(uint32_t)lo << 32) | (uint32_t)hi;
        }
        if (w + 2 * D < nw) PREFETCH(estart + LO(w + 2 * D));
        if (w < nw) {
            ring[w % D] = estart[LO(w)];
            PREFETCH(ehi + ring[w % D]);
        }
    }
#undef LO
    sort_u64(loose_edges, nloose);
    for (int64_t i = 0; i < nloose; i++) {
        if (i && loose_edges[i] == loose_edges[i - 1]) continue;
        int32_t lo = (int32_t)(loose_edges[i] >> 32), hi = (int32_t)(loose_edges[i] & 0xFFFFFFFFu);
        t.wire++;
        t.used[lo] = t.used[hi] = 1;
        uf_union(part, lo, hi);
    }

    /* A root r <= v is marked (bit 2 of used) as holding a face after its own turn, when a
     * vertex of its piece has corners: every face's vertices are in one piece. */
    int64_t n_used = 0, n_parts = 0, shells = 0;
    memset(bad, 0, (size_t)nv);
    for (int64_t v = 0; v < nv; v++) {
        int32_t r = uf_find(part, (int32_t)v);
        int used = t.used[v] & 1;
        part[v] = r;
        n_used += used;
        n_parts += used && r == v;
        if (t.bad_v[v]) bad[r] = 1;
        if (bucket[v] > (v ? bucket[v - 1] : 0)) t.used[r] |= 2;
    }
    for (int64_t v = 0; v < nv; v++) shells += part[v] == v && (t.used[v] & 2) && !bad[v];
    out[0] = t.ne;
    out[1] = t.boundary;
    out[2] = t.nm_edges;
    out[3] = t.inconsistent;
    out[4] = t.nm_vertices;
    out[5] = t.wire;
    out[6] = nv - n_used;
    out[7] = n_parts;
    out[8] = shells;
done:
    free(bucket), free(flags), free(ent), free(scratch), free(loose_edges), free(estart), free(ehi);
    return status;
}

/* ---------------------------------------------------------------- positions ------------ */

/* A float32 coordinate's bit pattern with -0.0 as 0.0; *nan set for a NaN. */
static uint32_t coord_bits(float x, int *nan) {
    uint32_t u;
    x = x + 0.0f; /* -0.0 -> +0.0 */
    *nan |= x != x;
    memcpy(&u, &x, sizeof u);
    return u;
}

static uint64_t position_hash(const uint32_t *u) {
    uint64_t h = (((uint64_t)u[0] << 32) | u[1]) ^ ((uint64_t)u[2] * 0x9E3779B97F4A7C15ull);
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    h *= 0xC4CEB9FE1A85EC53ull;
    return h ^ (h >> 33);
}

/* The vertices' positions.
 *
 * Bounds and sums as float64 (v = vertices.astype(float64)): box (9,) out = min x y z,
 * max x y z (np.minimum / np.maximum row after row: NaN propagates, of equal values the
 * later row's), sum x y z (from 0.0, row after row: v.mean(axis=0)'s sum).
 *
 * Vertices at one float32 point (recipes.measure.coincident_vertices without a group):
 * mask (nv,) out, 1 where a vertex's position equals another's (-0.0 as 0.0, NaN equal to
 * nothing); returns how many vertices a merge by position removes, or a negative status.
 * An open-addressing table of vertex indices (+1; 0 empty) keyed by the three float32 bit
 * patterns; a slot matches only when all three are equal, so no false match is counted.
 * The vertices go in blocks whose slots are prefetched first (the table is far larger than
 * the caches: one miss per vertex, overlapped). */
int64_t bp_vertex_positions(int64_t nv, const float *vf, uint8_t *mask, double *box) {
    if (nv < 0) return BP_BAD_INPUT;
    if (nv >= INT32_MAX / 2) return BP_TOO_LARGE;
    double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {0.0, 0.0, 0.0}, sum[3] = {0.0, 0.0, 0.0};
    if (nv > 0)
        for (int k = 0; k < 3; k++) lo[k] = hi[k] = (double)vf[k];
    memset(mask, 0, (size_t)nv);
    int64_t size = 1;
    while (size < 2 * nv) size <<= 1;
    int32_t *slot = big((size_t)size * sizeof(int32_t), 1);
    if (!slot) return BP_NO_MEMORY;
    uint64_t m = (uint64_t)size - 1;
    int64_t repeats = 0;
    enum { BLOCK = 32 };
    uint64_t at[BLOCK];
    uint32_t key[BLOCK][3];
    int nan[BLOCK];
    for (int64_t i0 = 0; i0 < nv; i0 += BLOCK) {
        int64_t n = nv - i0 < BLOCK ? nv - i0 : BLOCK;
        for (int64_t r = 0; r < n; r++) {
            const float *p = vf + 3 * (i0 + r);
            nan[r] = 0;
            for (int k = 0; k < 3; k++) {
                double x = (double)p[k];
                if (lo[k] == lo[k] && !(x > lo[k])) lo[k] = x; /* x <= lo, or x NaN */
                if (hi[k] == hi[k] && !(x < hi[k])) hi[k] = x;
                sum[k] += x;
                key[r][k] = coord_bits(p[k], &nan[r]);
            }
            at[r] = position_hash(key[r]) & m;
            PREFETCH(slot + at[r]);
        }
        for (int64_t r = 0; r < n; r++) {
            if (nan[r]) continue; /* equal to no vertex */
            for (uint64_t h = at[r];; h = (h + 1) & m) {
                int32_t j = slot[h] - 1;
                if (j < 0) {
                    slot[h] = (int32_t)(i0 + r + 1);
                    break;
                }
                int other_nan = 0;
                const float *q = vf + 3 * (int64_t)j;
                if (coord_bits(q[0], &other_nan) == key[r][0] &&
                    coord_bits(q[1], &other_nan) == key[r][1] &&
                    coord_bits(q[2], &other_nan) == key[r][2]) {
                    repeats++;
                    mask[i0 + r] = mask[j] = 1;
                    break;
                }
            }
        }
    }
    free(slot);
    for (int k = 0; k < 3; k++) box[k] = lo[k], box[3 + k] = hi[k], box[6 + k] = sum[k];
    return repeats;
}

/* ---------------------------------------------------------------- geometry ------------- */

/* The fan triangles (face's first corner, c, c + 1) of mesh.fan_triangles' order, made a
 * face at a time into a queue that the pairwise sums take from in order; each face is
 * finished (perimeter, zero-width test) as it is made. */
typedef struct {
    const float *v;
    const int32_t *cv, *starts, *sizes;
    uint8_t *zero_width; /* (nf,) out: 1 for a face of zero width */
    int64_t nv, nf, f;  /* f: the next face to make */
    double *qa, *qv;    /* the queue: areas, 6 x volumes */
    int64_t head, tail; /* queued: head..tail */
    double *fx, *fy, *fz; /* the face's corners' coordinates as float64 */
    double ox, oy, oz, thr;
    int want_volume, bad_index; /* bad_index: a corner's vertex out of range was met */
    int64_t degenerate;
} Fans;

/* Face f: its triangles' areas and 6 x volumes about the apex (meshops.six_volume_terms)
 * queued; its area (their sum in order from 0.0, np.bincount's) and perimeter (the
 * corners' edges in order from 0.0); 2 area <= thr * perimeter is of zero width
 * (measure.ZERO_WIDTH), marked in zero_width. */
static void make_face(Fans *t, int64_t f) {
    int64_t s = t->starts[f], k = t->sizes[f];
    const int32_t *cv = t->cv + s;
    double *X = t->fx, *Y = t->fy, *Z = t->fz, fa = 0.0;
    for (int64_t i = 0; i < k; i++) {
        int64_t a = cv[i];
        if (a < 0 || a >= t->nv) t->bad_index = 1, a = 0; /* read nothing out of range */
        const float *p = t->v + 3 * a;
        X[i] = (double)p[0], Y[i] = (double)p[1], Z[i] = (double)p[2];
    }
    /* The perimeter is at most twice the corners' distances from the first corner (each
     * edge is at most its ends' distances from it), so at most 2 S, S the sum of their
     * |dx| + |dy| + |dz| (the u and w below), also as rounded: the computed perimeter
     * exceeds the true one by at most (k + 2) ulps' share, the computed S falls short of
     * its true value by at most 3 k, and 2^-20 covers both for any face of under 2^29
     * corners (float32 coordinates: no square overflows). A face wider than thr times that
     * bound is not of zero width (the usual answer), decided without the perimeter; any
     * other face (fewer than 3 corners, NaN and infinities included) takes the exact test.
     * Each triangle's u is the previous one's w, and b - apex its c - apex: the same
     * operations on the same numbers, done once. */
    double l1 = 0.0;
    if (k >= 3) {
        double x0 = X[0], y0 = Y[0], z0 = Z[0];
        double ux = X[1] - x0, uy = Y[1] - y0, uz = Z[1] - z0;
        double ax = x0 - t->ox, ay = y0 - t->oy, az = z0 - t->oz;
        double bx = X[1] - t->ox, by = Y[1] - t->oy, bz = Z[1] - t->oz;
        double *qa = t->qa + t->tail, *qv = t->qv + t->tail;
        for (int64_t j = 1; j + 1 < k; j++) {
            double x2 = X[j + 1], y2 = Y[j + 1], z2 = Z[j + 1];
            double wx = x2 - x0, wy = y2 - y0, wz = z2 - z0;
            double cx = uy * wz - uz * wy, cy = uz * wx - ux * wz, cz = ux * wy - uy * wx;
            double area = 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
            fa += area;
            qa[j - 1] = area;
            l1 += (fabs(ux) + fabs(uy)) + fabs(uz);
            if (t->want_volume) {
                double px = x2 - t->ox, py = y2 - t->oy, pz = z2 - t->oz;
                qv[j - 1] = (ax * (by * pz - bz * py) + az * (bx * py - by * px)) +
                            ay * (bz * px - bx * pz);
                bx = px, by = py, bz = pz;
            } else {
                qv[j - 1] = 0.0;
            }
            ux = wx, uy = wy, uz = wz;
        }
        l1 += (fabs(ux) + fabs(uy)) + fabs(uz);
        t->tail += k - 2;
    }
    t->zero_width[f] = 0;
    if (k >= 3 && 2.0 * fa > t->thr * (2.0 * l1 * (1.0 + 0x1p-20))) return;
    double perimeter = 0.0;
    for (int64_t i = 0; i < k; i++) {
        int64_t j = i + 1 < k ? i + 1 : 0;
        double d2 = 0.0, d;
        d = X[j] - X[i];
        d2 += d * d;
        d = Y[j] - Y[i];
        d2 += d * d;
        d = Z[j] - Z[i];
        d2 += d * d;
        perimeter += sqrt(d2);
    }
    if (2.0 * fa <= t->thr * perimeter) {
        t->degenerate++;
        t->zero_width[f] = 1;
    }
}

/* The next n triangles' values (n <= 128), in order; the queue refilled face by face (left
 * over values moved to its front: it holds 128 + the largest face's triangles). */
static void take(Fans *t, int64_t n, double **a, double **v) {
    if (t->tail - t->head < n) {
        int64_t left = t->tail - t->head;
        memmove(t->qa, t->qa + t->head, (size_t)left * sizeof(double));
        memmove(t->qv, t->qv + t->head, (size_t)left * sizeof(double));
        t->head = 0, t->tail = left;
        while (t->tail < n) make_face(t, t->f++);
    }
    *a = t->qa + t->head, *v = t->qv + t->head;
    t->head += n;
}

/* numpy's pairwise_sum (numpy/_core/src/umath/loops_utils.h.src) of the next n triangles'
 * areas and volumes, taken in order as the recursion reaches them. */
static void pairwise(Fans *t, int64_t n, double *sa, double *sv) {
    if (n < 8) {
        double ra = 0.0, rv = 0.0, *a, *v;
        take(t, n, &a, &v);
        for (int64_t i = 0; i < n; i++) ra += a[i], rv += v[i];
        *sa = ra, *sv = rv;
    } else if (n <= 128) {
        double ra[8], rv[8], *a, *v;
        take(t, n, &a, &v);
        for (int k = 0; k < 8; k++) ra[k] = a[k], rv[k] = v[k];
        int64_t i;
        for (i = 8; i < n - (n % 8); i += 8)
            for (int k = 0; k < 8; k++) ra[k] += a[i + k], rv[k] += v[i + k];
        double resa = ((ra[0] + ra[1]) + (ra[2] + ra[3])) + ((ra[4] + ra[5]) + (ra[6] + ra[7]));
        double resv = ((rv[0] + rv[1]) + (rv[2] + rv[3])) + ((rv[4] + rv[5]) + (rv[6] + rv[7]));
        for (; i < n; i++) resa += a[i], resv += v[i];
        *sa = resa, *sv = resv;
    } else {
        int64_t n2 = n / 2;
        n2 -= n2 % 8;
        double a1, v1, a2, v2;
        pairwise(t, n2, &a1, &v1);
        pairwise(t, n - n2, &a2, &v2);
        *sa = a1 + a2, *sv = v1 + v2;
    }
}

/* Geometry of the faces, which may run at the same time as bp_mesh_topology (it reads only
 * the positions and the faces, and checks their layout itself): sums[0] the area (np.sum of the
 * fan triangles' areas), sums[1] 6 x the volume about apex (np.sum of six_volume_terms; 0.0
 * unless want_volume); counts[0] the triangles, counts[1] the faces of zero width (2 area <=
 * thr * perimeter, thr = ZERO_WIDTH * extent), each marked 1 in zero_width (nf,), the others
 * 0. Returns 0, or BP_BAD_INPUT for a layout bp_mesh_topology declines (nothing out of
 * range read), or BP_NO_MEMORY. */
int64_t bp_mesh_geometry(int64_t nv, const float *vf, int64_t nf, const int32_t *starts,
                         const int32_t *sizes, int64_t nc, const int32_t *cv,
                         const double *apex, double thr, int64_t want_volume, double *sums,
                         int64_t *counts, uint8_t *zero_width) {
    if (nv < 0 || nf < 0 || nc < 0 || (nf && !nv)) return BP_BAD_INPUT;
    int64_t ntri = 0, widest = 0, run = 0;
    for (int64_t f = 0; f < nf; f++) {
        if (sizes[f] < 1 || starts[f] != run || run + sizes[f] > nc) return BP_BAD_INPUT;
        run += sizes[f];
        ntri += sizes[f] > 2 ? sizes[f] - 2 : 0;
        if (sizes[f] > widest) widest = sizes[f];
    }
    if (run != nc) return BP_BAD_INPUT;
    double *queue = malloc((size_t)(2 * (128 + widest) + 3 * widest) * sizeof(double));
    if (!queue) return BP_NO_MEMORY;
    double *qa = queue, *qv = qa + 128 + widest, *fx = qv + 128 + widest;
    Fans t = {vf, cv, starts, sizes, zero_width, nv, nf, 0, qa, qv, 0, 0,
              fx, fx + widest, fx + 2 * widest, apex[0], apex[1], apex[2], thr,
              want_volume != 0, 0, 0};
    double area = 0.0, six_volume = 0.0;
    pairwise(&t, ntri, &area, &six_volume);
    while (t.f < nf) make_face(&t, t.f++); /* faces after the last triangle's */
    free(queue);
    sums[0] = 0.0 + area; /* np.add.reduce starts from its identity */
    sums[1] = 0.0 + six_volume;
    counts[0] = ntri;
    counts[1] = t.degenerate;
    return t.bad_index ? BP_BAD_INPUT : 0;
}

/* The closed shells: pieces holding a face, none of it bad. part (nv,) and bad (nv,) from
 * bp_mesh_topology (bad also marked by the caller for coincident vertices within a piece);
 * the pieces of the faces marked in zero_width (bp_mesh_geometry) are marked bad here.
 * Returns the count, or BP_NO_MEMORY. */
int64_t bp_mesh_shells(int64_t nv, int64_t nf, const int32_t *starts, const int32_t *cv,
                       const int32_t *part, const uint8_t *zero_width, uint8_t *bad) {
    uint8_t *has_face = big((size_t)nv + 1, 1);
    if (!has_face) return BP_NO_MEMORY;
    for (int64_t f = 0; f < nf; f++) {
        int32_t p = part[cv[starts[f]]];
        has_face[p] = 1;
        if (zero_width[f]) bad[p] = 1;
    }
    int64_t shells = 0;
    for (int64_t v = 0; v < nv; v++) shells += has_face[v] && !bad[v];
    free(has_face);
    return shells;
}
