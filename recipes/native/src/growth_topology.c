/* One iteration's remeshing of growth_surface.grow_surface in one call: the flip rounds after
 * the vertices moved, the split rounds, the flip rounds on the split faces, with the same
 * answer as those rounds run one by one (growth.c's bp_growth_flip_* / bp_growth_split_*,
 * each the numpy round's result to the bit).
 *
 * The rounds one by one keep the edge table sorted by key (min * n + max) after every round:
 * the table is rebuilt, and every face's edge indices renumbered, even for a round that
 * splits one edge. Here an edge is a slot that keeps its number through the rounds (the
 * input's edges keep theirs, new edges are appended, a removed edge's slot dies), each with
 * the corners (3 f + j) that use it, so a round costs what it changes; the sorted table is
 * made once at the end. What the rounds take from the sorted order they take from the keys:
 * the order of edges (tested edges, split edges, and the new vertices' numbers, which follow
 * it), and the ties (a face's longest edge, a flip's rank) that an edge index broke.
 *
 * The flip test's arccos is libm's acos here: the caller uses this kernel only where numpy's
 * np.arccos gave acos's bits on its check values (growth_surface._topology_ok); elsewhere the
 * rounds one by one take numpy's arccos between their two kernels. */
#define _DEFAULT_SOURCE /* madvise (buffers.h) */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "buffers.h"
#include "np_math.h"
#include "threads.h"

#define BP_NO_MEMORY (-2)
#define BP_DECLINED (-4) /* an edge of three faces: not a manifold; the caller takes the rounds */

void bp_growth_topology_free(void *handle);

static const int NX1[3] = {1, 2, 0};
static const int NX2[3] = {2, 0, 1};

typedef struct {
    /* vertices and the extra per-vertex arrays (velocity, weights, ...) */
    double *X;
    double **xs;
    const int64_t *width;
    int64_t nx, n, n_cap;
    /* faces, and per corner 3 f + j the slot of its edge F[3f+j]-F[3f+j+1] */
    int64_t *F, *FS;
    int64_t nf, nf_cap;
    /* edge slots: the input's edges 0..ne0-1 (sorted by key), then new ones */
    int64_t *ea, *eb, *c0, *c1, *mark;
    double *rest, *ln;
    uint8_t *alive;
    int64_t ns, ns_cap, ne0;
    /* new edges by key (open addressing; a dead slot's entry stays, skipped) */
    int64_t *hk, *hs;
    int64_t hcap, hused;
    double s, lo;
    int failed;
} Topo;

/* room for `more` vertices, faces, slots (all the arrays of each) */
static int room_vertices(Topo *t, int64_t more) {
    if (t->n + more <= t->n_cap) return 1;
    int64_t c = t->n_cap > 64 ? t->n_cap : 64;
    while (c < t->n + more) c *= 2;
    double *X = (double *)realloc(t->X, (size_t)c * 3 * sizeof(double));
    if (X == NULL) return 0;
    t->X = X;
    for (int64_t i = 0; i < t->nx; ++i) {
        double *x = (double *)realloc(t->xs[i], (size_t)(c * t->width[i]) * sizeof(double));
        if (x == NULL) return 0;
        t->xs[i] = x;
    }
    t->n_cap = c;
    return 1;
}

static int room_faces(Topo *t, int64_t more) {
    if (t->nf + more <= t->nf_cap) return 1;
    int64_t c = t->nf_cap > 64 ? t->nf_cap : 64, c2;
    while (c < t->nf + more) c *= 2;
    c2 = t->nf_cap;
    if (!grow((void **)&t->F, &c2, c, 3 * sizeof(int64_t))) return 0;
    c2 = t->nf_cap;
    if (!grow((void **)&t->FS, &c2, c, 3 * sizeof(int64_t))) return 0;
    t->nf_cap = c;
    return 1;
}

static int room_slots(Topo *t, int64_t more) {
    if (t->ns + more <= t->ns_cap) return 1;
    int64_t c = t->ns_cap > 64 ? t->ns_cap : 64;
    while (c < t->ns + more) c *= 2;
    void **bufs[7] = {(void **)&t->ea, (void **)&t->eb, (void **)&t->c0, (void **)&t->c1,
                      (void **)&t->mark, (void **)&t->rest, (void **)&t->ln};
    for (int i = 0; i < 7; ++i) {
        int64_t c2 = t->ns_cap;
        if (!grow(bufs[i], &c2, c, 8)) return 0;
    }
    int64_t c2 = t->ns_cap;
    if (!grow((void **)&t->alive, &c2, c, 1)) return 0;
    t->ns_cap = c;
    return 1;
}

/* (a, b) before (c, d): the sorted table's order (key a * n + b for any n > b) */
static inline int key_less(int64_t a, int64_t b, int64_t c, int64_t d) {
    return a < c || (a == c && b < d);
}

static inline int slot_less(const Topo *t, int64_t x, int64_t y) {
    return key_less(t->ea[x], t->eb[x], t->ea[y], t->eb[y]);
}

static inline uint64_t hash2(int64_t a, int64_t b) {
    uint64_t h = (uint64_t)a * 0x9E3779B97F4A7C15ULL ^ ((uint64_t)b + 0x632BE59BD9B4E019ULL);
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ULL;
    return h ^ (h >> 32);
}

static int hash_put(Topo *t, int64_t slot) {
    if (2 * (t->hused + 1) > t->hcap) {
        int64_t cap = t->hcap > 0 ? 2 * t->hcap : 1024;
        int64_t *hk = (int64_t *)malloc((size_t)cap * 2 * sizeof(int64_t));
        int64_t *hs = (int64_t *)malloc((size_t)cap * sizeof(int64_t));
        if (hk == NULL || hs == NULL) {
            free(hk);
            free(hs);
            return 0;
        }
        for (int64_t i = 0; i < cap; ++i) hs[i] = -1;
        int64_t used = 0;
        for (int64_t i = 0; i < t->hcap; ++i) {
            int64_t sl = t->hs[i];
            if (sl < 0 || !t->alive[sl]) continue; /* dead entries are dropped here */
            uint64_t h = hash2(t->ea[sl], t->eb[sl]) & (uint64_t)(cap - 1);
            while (hs[h] >= 0) h = (h + 1) & (uint64_t)(cap - 1);
            hs[h] = sl;
            hk[2 * h] = t->ea[sl];
            hk[2 * h + 1] = t->eb[sl];
            used++;
        }
        free(t->hk);
        free(t->hs);
        t->hk = hk;
        t->hs = hs;
        t->hcap = cap;
        t->hused = used;
    }
    uint64_t h = hash2(t->ea[slot], t->eb[slot]) & (uint64_t)(t->hcap - 1);
    while (t->hs[h] >= 0) h = (h + 1) & (uint64_t)(t->hcap - 1);
    t->hs[h] = slot;
    t->hk[2 * h] = t->ea[slot];
    t->hk[2 * h + 1] = t->eb[slot];
    t->hused++;
    return 1;
}

/* the live slot of edge a-b (a < b), or -1 */
static int64_t find_slot(const Topo *t, int64_t a, int64_t b) {
    if (t->hcap > 0) {
        uint64_t h = hash2(a, b) & (uint64_t)(t->hcap - 1);
        while (t->hs[h] >= 0) {
            int64_t sl = t->hs[h];
            if (t->hk[2 * h] == a && t->hk[2 * h + 1] == b && t->alive[sl]) return sl;
            h = (h + 1) & (uint64_t)(t->hcap - 1);
        }
    }
    int64_t lo = 0, hi = t->ne0;
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (key_less(t->ea[mid], t->eb[mid], a, b))
            lo = mid + 1;
        else
            hi = mid;
    }
    if (lo < t->ne0 && t->ea[lo] == a && t->eb[lo] == b && t->alive[lo]) return lo;
    return -1;
}

/* a new live slot a-b (a < b) with rest length r; -1 when out of memory */
static int64_t new_slot(Topo *t, int64_t a, int64_t b, double r) {
    if (!room_slots(t, 1)) return -1;
    int64_t sl = t->ns++;
    t->ea[sl] = a;
    t->eb[sl] = b;
    t->c0[sl] = t->c1[sl] = -1;
    t->mark[sl] = -1;
    t->rest[sl] = r;
    t->alive[sl] = 1;
    if (!hash_put(t, sl)) return -1;
    return sl;
}

static inline int64_t faces_of(const Topo *t, int64_t sl) {
    return (t->c0[sl] >= 0) + (t->c1[sl] >= 0);
}

static inline void drop_corner(Topo *t, int64_t sl, int64_t c) {
    if (t->c0[sl] == c) {
        t->c0[sl] = t->c1[sl];
        t->c1[sl] = -1;
    } else if (t->c1[sl] == c) {
        t->c1[sl] = -1;
    }
}

static inline void add_corner(Topo *t, int64_t sl, int64_t c) {
    if (t->c0[sl] < 0) {
        t->c0[sl] = c;
    } else if (t->c1[sl] < 0) {
        if (c < t->c0[sl]) {
            t->c1[sl] = t->c0[sl];
            t->c0[sl] = c;
        } else {
            t->c1[sl] = c;
        }
    } else {
        t->failed = BP_DECLINED;
    }
}

/* the changed faces' corners: first every old corner let go of its edge, then each corner
 * takes the live slot of its edge now (made beforehand where new) */
static void relink(Topo *t, const int64_t *faces, int64_t nfc, int64_t old_below) {
    /* faces below old_below had corners before: they let go of them here */
    for (int64_t i = 0; i < nfc; ++i) {
        int64_t f = faces[i];
        if (f >= old_below) continue; /* appended this round: no old corners */
        for (int j = 0; j < 3; ++j) drop_corner(t, t->FS[3 * f + j], 3 * f + j);
    }
    for (int64_t i = 0; i < nfc && !t->failed; ++i) {
        int64_t f = faces[i];
        for (int j = 0; j < 3; ++j) {
            int64_t a = t->F[3 * f + j], b = t->F[3 * f + NX1[j]];
            int64_t sl = find_slot(t, a < b ? a : b, a < b ? b : a);
            if (sl < 0) {
                t->failed = BP_DECLINED; /* cannot happen: every new edge was made */
                return;
            }
            t->FS[3 * f + j] = sl;
            add_corner(t, sl, 3 * f + j);
        }
    }
}

static inline double slot_len(const Topo *t, int64_t sl) {
    const double *a = t->X + 3 * t->ea[sl], *b = t->X + 3 * t->eb[sl];
    double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* ---------------------------------------------------------------- sorting ------------- */

typedef struct {
    int64_t a, b, slot;
} KeyedSlot;

static int cmp_keyed(const void *x, const void *y) {
    const KeyedSlot *p = (const KeyedSlot *)x, *q = (const KeyedSlot *)y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    return (p->b > q->b) - (p->b < q->b);
}

/* s (k live slots, distinct keys) in key order. The keys travel with the slots (qsort has no
 * context argument, and a global one would race between two calls on two threads). Returns
 * 0 when out of memory (t->failed set). */
static int sort_slots(Topo *t, int64_t *s, int64_t k) {
    if (k < 2) return 1;
    KeyedSlot *ks = (KeyedSlot *)malloc((size_t)k * sizeof(KeyedSlot));
    if (ks == NULL) {
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    for (int64_t i = 0; i < k; ++i) {
        ks[i].a = t->ea[s[i]];
        ks[i].b = t->eb[s[i]];
        ks[i].slot = s[i];
    }
    qsort(ks, (size_t)k, sizeof(KeyedSlot), cmp_keyed);
    for (int64_t i = 0; i < k; ++i) s[i] = ks[i].slot;
    free(ks);
    return 1;
}

static int cmp_i64(const void *x, const void *y) {
    int64_t a = *(const int64_t *)x, b = *(const int64_t *)y;
    return (a > b) - (a < b);
}

typedef struct {
    double v;
    int64_t key_a, key_b, i;
} Ranked;

/* longer first, then the lower key: np.argsort(-ln, kind="stable") over edges in key order */
static int cmp_longer(const void *x, const void *y) {
    const Ranked *a = (const Ranked *)x, *b = (const Ranked *)y;
    if (a->v != b->v) return a->v > b->v ? -1 : 1;
    if (key_less(a->key_a, a->key_b, b->key_a, b->key_b)) return -1;
    return key_less(b->key_a, b->key_b, a->key_a, a->key_b) ? 1 : 0;
}

/* by new key, then candidate order: the first of each key is kept */
static int cmp_new_key(const void *x, const void *y) {
    const Ranked *a = (const Ranked *)x, *b = (const Ranked *)y;
    if (a->key_a != b->key_a) return a->key_a < b->key_a ? -1 : 1;
    if (a->key_b != b->key_b) return a->key_b < b->key_b ? -1 : 1;
    return (a->i > b->i) - (a->i < b->i);
}

/* ---------------------------------------------------------------- flips --------------- */

typedef struct {
    int64_t e, f1, f2, u, v, p, q;
    double excess, dist;
} Cand;

/* The geometric tests of the tested edges [from, to) (the rounds' bp_growth_flip_test, with
 * libm's acos for the arccos): the edges that pass, in order, written to cd from its start;
 * returns their number. */
static int64_t flip_tests_range(const Topo *t, const int64_t *tested, int64_t from, int64_t to,
                                Cand *cd) {
    int64_t k = 0;
    for (int64_t i = from; i < to; ++i) {
        int64_t e = tested[i];
        int64_t a0 = t->c0[e], a1 = t->c1[e];
        int64_t f1 = a0 / 3, k1 = a0 % 3, f2 = a1 / 3, k2 = a1 % 3;
        int64_t u = t->F[3 * f1 + k1], v = t->F[3 * f1 + NX1[k1]], p = t->F[3 * f1 + NX2[k1]];
        int64_t q = t->F[3 * f2 + NX2[k2]];
        if (p == q) continue;
        double len, c1, c2;
        if (!flip_geometry(t->X, u, v, p, q, t->s, t->lo, &len, &c1, &c2)) continue;
        Cand *c = &cd[k++];
        c->e = e;
        c->f1 = f1;
        c->f2 = f2;
        c->u = u;
        c->v = v;
        c->p = p;
        c->q = q;
        c->excess = acos(c1) + acos(c2) - 3.141592653589793;
        c->dist = len;
    }
    return k;
}

typedef struct {
    const Topo *t;
    const int64_t *tested;
    int64_t from, to, k;
    Cand *cd;
} TestChunk;

BP_THREAD_FN(test_chunk, arg) {
    TestChunk *c = (TestChunk *)arg;
    c->k = flip_tests_range(c->t, c->tested, c->from, c->to, c->cd + c->from);
    BP_THREAD_END;
}

/* flip_tests_range over all nt, on bp_growth_threads(nt) threads (a full round: the tests
 * wait on memory, and threads overlap the waits): each thread tests a run of the edges into
 * its part of cd, and the parts are then closed up in order. */
static int64_t flip_tests(const Topo *t, const int64_t *tested, int64_t nt, Cand *cd) {
    int64_t threads = bp_growth_threads(nt);
    if (threads > 4) threads = 4;
    if (threads > 1 && nt >= threads) {
        TestChunk ch[4];
        bp_thread tid[4];
        int started[4] = {0, 0, 0, 0};
        for (int64_t i = 0; i < threads; ++i) {
            ch[i].t = t;
            ch[i].tested = tested;
            ch[i].from = nt * i / threads;
            ch[i].to = nt * (i + 1) / threads;
            ch[i].cd = cd;
            ch[i].k = 0;
        }
        for (int64_t i = 1; i < threads; ++i)
            started[i] = bp_thread_start(&tid[i], test_chunk, &ch[i]) == 0;
        test_chunk(&ch[0]);
        for (int64_t i = 1; i < threads; ++i) {
            if (started[i])
                bp_thread_join(tid[i]);
            else
                test_chunk(&ch[i]); /* no thread: here */
        }
        int64_t k = ch[0].k;
        for (int64_t i = 1; i < threads; ++i) {
            memmove(cd + k, cd + ch[i].from, (size_t)ch[i].k * sizeof(Cand));
            k += ch[i].k;
        }
        return k;
    }
    return flip_tests_range(t, tested, 0, nt, cd);
}

/* One _flip_surface round over `tested` (slots, in key order). Writes the changed faces (f1
 * of each flip, then f2) to *changed (malloc'd); returns the flips (0: None). */
static int64_t flip_round(Topo *t, const int64_t *tested, int64_t nt, int64_t **changed) {
    *changed = NULL;
    Cand *cd = (Cand *)malloc((size_t)(nt > 0 ? nt : 1) * sizeof(Cand));
    if (cd == NULL) {
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    int64_t k = flip_tests(t, tested, nt, cd);
    /* candidates: excess > 1e-6 and p-q not an edge yet (the table before this round) */
    int64_t nc = 0;
    for (int64_t i = 0; i < k; ++i) {
        Cand *c = &cd[i];
        if (!(c->excess > 1e-6)) continue;
        int64_t lo_ = c->p < c->q ? c->p : c->q, hi = c->p < c->q ? c->q : c->p;
        if (find_slot(t, lo_, hi) >= 0) continue;
        cd[nc++] = *c;
    }
    if (nc == 0) {
        free(cd);
        return 0;
    }
    /* survivors: no other candidate edge of either face ranks above (excess, key) */
    for (int64_t i = 0; i < nc; ++i) t->mark[cd[i].e] = i;
    int64_t ns = 0;
    Cand *sv = (Cand *)malloc((size_t)nc * sizeof(Cand));
    if (sv == NULL) {
        for (int64_t i = 0; i < nc; ++i) t->mark[cd[i].e] = -1;
        free(cd);
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    for (int64_t i = 0; i < nc; ++i) {
        const Cand *c = &cd[i];
        int best = 1;
        const int64_t fs[2] = {c->f1, c->f2};
        for (int side = 0; side < 2 && best; ++side)
            for (int j = 0; j < 3; ++j) {
                int64_t o = t->FS[3 * fs[side] + j];
                int64_t r = t->mark[o];
                if (r < 0 || o == c->e) continue;
                double y = cd[r].excess;
                if (y > c->excess || (y == c->excess && slot_less(t, c->e, o))) {
                    best = 0;
                    break;
                }
            }
        if (best) sv[ns++] = *c;
    }
    for (int64_t i = 0; i < nc; ++i) t->mark[cd[i].e] = -1;
    free(cd);
    if (ns == 0) {
        free(sv);
        return 0;
    }
    /* the first of each new key p-q, in candidate order */
    Ranked *rk = (Ranked *)malloc((size_t)ns * sizeof(Ranked));
    uint8_t *drop = (uint8_t *)calloc((size_t)ns, 1);
    int64_t *ch = (int64_t *)malloc((size_t)ns * 2 * sizeof(int64_t));
    if (rk == NULL || drop == NULL || ch == NULL) {
        free(rk);
        free(drop);
        free(ch);
        free(sv);
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    for (int64_t i = 0; i < ns; ++i) {
        rk[i].key_a = sv[i].p < sv[i].q ? sv[i].p : sv[i].q;
        rk[i].key_b = sv[i].p < sv[i].q ? sv[i].q : sv[i].p;
        rk[i].i = i;
    }
    qsort(rk, (size_t)ns, sizeof(Ranked), cmp_new_key);
    for (int64_t i = 1; i < ns; ++i)
        if (rk[i].key_a == rk[i - 1].key_a && rk[i].key_b == rk[i - 1].key_b) drop[rk[i].i] = 1;
    free(rk);
    int64_t nflip = 0;
    for (int64_t i = 0; i < ns; ++i)
        if (!drop[i]) sv[nflip++] = sv[i];
    free(drop);
    for (int64_t i = 0; i < nflip && !t->failed; ++i) {
        const Cand *c = &sv[i];
        int64_t a = c->p < c->q ? c->p : c->q, b = c->p < c->q ? c->q : c->p;
        if (new_slot(t, a, b, np_clip(c->dist, t->lo, t->s)) < 0) t->failed = BP_NO_MEMORY;
    }
    if (t->failed) {
        free(sv);
        free(ch);
        return 0;
    }
    for (int64_t i = 0; i < nflip; ++i) ch[i] = sv[i].f1;
    for (int64_t i = 0; i < nflip; ++i) ch[nflip + i] = sv[i].f2;
    for (int64_t i = 0; i < nflip; ++i) {
        const Cand *c = &sv[i];
        int64_t *g1 = t->F + 3 * c->f1, *g2 = t->F + 3 * c->f2;
        g1[0] = c->u;
        g1[1] = c->q;
        g1[2] = c->p;
        g2[0] = c->q;
        g2[1] = c->v;
        g2[2] = c->p;
        t->alive[c->e] = 0;
    }
    relink(t, ch, 2 * nflip, t->nf); /* (FS still names the old slots: they let go there) */
    free(sv);
    *changed = ch;
    return nflip;
}

/* The tested edges of a round: the live edges of `faces` used by two faces, once each, in
 * key order (faces NULL: every live edge, in key order; only at the start, before any new
 * slot exists). */
static int64_t tested_of(Topo *t, const int64_t *faces, int64_t nfc, int64_t **out) {
    int64_t cap = faces == NULL ? t->ns : 3 * nfc;
    int64_t *s = (int64_t *)malloc((size_t)(cap > 0 ? cap : 1) * sizeof(int64_t));
    if (s == NULL) {
        t->failed = BP_NO_MEMORY;
        *out = NULL;
        return 0;
    }
    int64_t k = 0;
    if (faces == NULL) {
        for (int64_t e = 0; e < t->ns; ++e)
            if (t->alive[e] && faces_of(t, e) == 2) s[k++] = e;
    } else {
        for (int64_t i = 0; i < nfc; ++i)
            for (int j = 0; j < 3; ++j) {
                int64_t e = t->FS[3 * faces[i] + j];
                if (t->mark[e] == -2 || faces_of(t, e) != 2) continue;
                t->mark[e] = -2;
                s[k++] = e;
            }
        for (int64_t i = 0; i < k; ++i) t->mark[s[i]] = -1;
        sort_slots(t, s, k);
    }
    *out = s;
    return k;
}

/* _flips: up to 3 rounds; the first tests the edges of `faces` (NULL: all), each later one
 * those of the faces the round before changed. */
static void flips(Topo *t, int64_t *faces, int64_t nfc, int64_t *nflips) {
    int64_t *cur = faces;
    int own = 0;
    for (int round = 0; round < 3 && !t->failed; ++round) {
        if (round > 0 && nfc == 0) break;
        if (round == 0 && faces != NULL && nfc == 0) break;
        int64_t *tested;
        int64_t nt = tested_of(t, cur, nfc, &tested);
        if (t->failed) break;
        if (nt == 0) { /* bp_growth_flip_test's -1: None */
            free(tested);
            break;
        }
        int64_t *ch;
        int64_t k = flip_round(t, tested, nt, &ch);
        free(tested);
        if (own) free(cur);
        cur = NULL;
        own = 0;
        if (k == 0) break;
        *nflips += k;
        cur = ch;
        own = 1;
        nfc = 2 * k;
    }
    if (own) free(cur);
}

/* ---------------------------------------------------------------- splits -------------- */

/* One _split_surface round (room > 0). marked (the live slots longer than s, any order) is
 * updated; the changed faces are flagged in face_flag. Returns the splits (0: None). */
static int64_t split_round(Topo *t, int64_t room, int64_t **marked, int64_t *nmarked,
                           int64_t *mcap, uint8_t **face_flag, int64_t *flag_cap,
                           int64_t *nshort) {
    int64_t nm = *nmarked;
    if (nm == 0) return 0;
    int64_t *mk = *marked;
    /* the faces with a marked edge, and their longest edges by (length, key) */
    int64_t *fm = (int64_t *)malloc((size_t)(2 * nm) * sizeof(int64_t));
    int64_t *ok = (int64_t *)malloc((size_t)nm * sizeof(int64_t));
    if (fm == NULL || ok == NULL) {
        free(fm);
        free(ok);
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    int64_t nfm = 0;
    for (int64_t i = 0; i < nm; ++i) t->mark[mk[i]] = 1; /* 1 marked, 3 marked, not a top */
    for (int64_t i = 0; i < nm; ++i) {
        int64_t cs[2] = {t->c0[mk[i]], t->c1[mk[i]]};
        for (int h = 0; h < 2; ++h)
            if (cs[h] >= 0) fm[nfm++] = cs[h] / 3;
    }
    qsort(fm, (size_t)nfm, sizeof(int64_t), cmp_i64);
    int64_t w = 0;
    for (int64_t i = 0; i < nfm; ++i)
        if (w == 0 || fm[i] != fm[w - 1]) fm[w++] = fm[i];
    nfm = w;
    for (int64_t i = 0; i < nfm; ++i) {
        const int64_t *fe = t->FS + 3 * fm[i];
        int local = 0;
        for (int j = 1; j < 3; ++j) {
            double cur_l = t->ln[fe[local]], l = t->ln[fe[j]];
            if (l > cur_l || (l == cur_l && slot_less(t, fe[local], fe[j]))) local = j;
        }
        for (int j = 0; j < 3; ++j)
            if (j != local && t->mark[fe[j]] >= 0) t->mark[fe[j]] |= 2;
    }
    int64_t k = 0;
    for (int64_t i = 0; i < nm; ++i)
        if (t->mark[mk[i]] == 1) ok[k++] = mk[i];
    for (int64_t i = 0; i < nm; ++i) t->mark[mk[i]] = -1;
    for (int64_t i = 0; i < nfm; ++i)
        for (int j = 0; j < 3; ++j) t->mark[t->FS[3 * fm[i] + j]] = -1;
    free(fm);
    if (!sort_slots(t, ok, k)) {
        free(ok);
        return 0;
    }
    if (k > room) {
        Ranked *rk = (Ranked *)malloc((size_t)k * sizeof(Ranked));
        if (rk == NULL) {
            free(ok);
            t->failed = BP_NO_MEMORY;
            return 0;
        }
        for (int64_t i = 0; i < k; ++i) {
            rk[i].v = t->ln[ok[i]];
            rk[i].key_a = t->ea[ok[i]];
            rk[i].key_b = t->eb[ok[i]];
            rk[i].i = ok[i];
        }
        qsort(rk, (size_t)k, sizeof(Ranked), cmp_longer);
        for (int64_t i = 0; i < room; ++i) ok[i] = rk[i].i;
        free(rk);
        k = room;
        if (!sort_slots(t, ok, k)) {
            free(ok);
            return 0;
        }
    }
    if (k == 0) { /* (marked edges, none the longest of all its faces: cannot happen) */
        free(ok);
        return 0;
    }
    /* the new vertices, in key order of their edges */
    int64_t n = t->n, nf = t->nf;
    if (!room_vertices(t, k) || !room_faces(t, 2 * k)) {
        free(ok);
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    for (int64_t i = 0; i < k; ++i) {
        int64_t e = ok[i], a0 = t->ea[e], a1 = t->eb[e];
        for (int c = 0; c < 3; ++c)
            t->X[3 * (n + i) + c] = 0.5 * (t->X[3 * a0 + c] + t->X[3 * a1 + c]);
        for (int64_t x = 0; x < t->nx; ++x) {
            double *v = t->xs[x];
            int64_t wd = t->width[x];
            for (int64_t c = 0; c < wd; ++c)
                v[(n + i) * wd + c] = 0.5 * (v[a0 * wd + c] + v[a1 * wd + c]);
        }
        t->mark[e] = n + i; /* its new vertex */
    }
    t->n = n + k;
    /* the split faces, ascending, each at the corner of its split edge */
    int64_t *sf = (int64_t *)malloc((size_t)(2 * k) * sizeof(int64_t));
    int64_t *ch = (int64_t *)malloc((size_t)(4 * k) * sizeof(int64_t));
    if (sf == NULL || ch == NULL) {
        free(sf);
        free(ch);
        free(ok);
        t->failed = BP_NO_MEMORY;
        return 0;
    }
    int64_t nfs = 0;
    for (int64_t i = 0; i < k; ++i) {
        int64_t cs[2] = {t->c0[ok[i]], t->c1[ok[i]]};
        for (int h = 0; h < 2; ++h)
            if (cs[h] >= 0) sf[nfs++] = cs[h];
    }
    qsort(sf, (size_t)nfs, sizeof(int64_t), cmp_i64); /* corners ascending: faces ascending */
    for (int64_t i = 0; i < nfs; ++i) {
        int64_t f = sf[i] / 3, j = sf[i] % 3;
        int64_t a = t->F[3 * f + j], b = t->F[3 * f + NX1[j]], c = t->F[3 * f + NX2[j]];
        int64_t mv = t->mark[t->FS[3 * f + j]];
        t->F[3 * f] = a;
        t->F[3 * f + 1] = mv;
        t->F[3 * f + 2] = c;
        int64_t g = nf + i;
        t->F[3 * g] = mv;
        t->F[3 * g + 1] = b;
        t->F[3 * g + 2] = c;
        ch[i] = f;
        ch[nfs + i] = g;
        double d0 = t->X[3 * mv] - t->X[3 * c], d1 = t->X[3 * mv + 1] - t->X[3 * c + 1];
        double d2 = t->X[3 * mv + 2] - t->X[3 * c + 2];
        double med = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        *nshort += med < t->lo;
        int64_t sl = new_slot(t, c < mv ? c : mv, c < mv ? mv : c, np_clip(med, t->lo, t->s));
        if (sl < 0) {
            t->failed = BP_NO_MEMORY;
            break;
        }
        t->ln[sl] = med; /* as the mark measures it: X[hi] - X[lo] */
    }
    t->nf = nf + nfs;
    for (int64_t i = 0; i < k && !t->failed; ++i) {
        int64_t e = ok[i], mid = n + i;
        for (int h = 0; h < 2; ++h) {
            int64_t a = h == 0 ? t->ea[e] : t->eb[e];
            int64_t sl = new_slot(t, a, mid, t->rest[e] / 2);
            if (sl < 0) {
                t->failed = BP_NO_MEMORY;
                break;
            }
            t->ln[sl] = slot_len(t, sl);
        }
    }
    for (int64_t i = 0; i < k; ++i) {
        t->alive[ok[i]] = 0;
        t->mark[ok[i]] = -1;
    }
    if (!t->failed) relink(t, ch, 2 * nfs, nf);
    /* the marked list: the kept ones, and the new edges longer than s */
    if (!t->failed) {
        int64_t m2 = 0;
        for (int64_t i = 0; i < nm; ++i)
            if (t->alive[mk[i]]) mk[m2++] = mk[i];
        int64_t first_new = t->ns - (2 * k + nfs);
        int64_t need = m2 + 2 * k + nfs;
        if (!grow((void **)marked, mcap, need, sizeof(int64_t))) {
            t->failed = BP_NO_MEMORY;
        } else {
            mk = *marked;
            for (int64_t sl = first_new; sl < t->ns; ++sl)
                if (t->ln[sl] > t->s) mk[m2++] = sl;
            *nmarked = m2;
        }
    }
    if (!t->failed) {
        int64_t had = *flag_cap;
        if (!grow((void **)face_flag, flag_cap, t->nf, 1)) {
            t->failed = BP_NO_MEMORY;
        } else {
            uint8_t *fl = *face_flag;
            if (*flag_cap > had) memset(fl + had, 0, (size_t)(*flag_cap - had));
            for (int64_t i = 0; i < 2 * nfs; ++i) fl[ch[i]] = 1;
        }
    }
    free(sf);
    free(ch);
    free(ok);
    return t->failed ? 0 : k;
}

/* ---------------------------------------------------------------- the kernel ---------- */

/* The remeshing of one grow_surface iteration: _flips(all edges), up to max_rounds split
 * rounds (each with the room max_vertices - n), then _flips(the split faces) where any split.
 * Inputs (not changed): X (n, 3), the extras (nx arrays (n, width[i])), F (nf, 3), E (ne, 2)
 * sorted, FE (nf, 3), rest (ne). Returns a handle (the result, kept until
 * bp_growth_topology_take) or NULL with *status BP_NO_MEMORY / BP_DECLINED; res (7): n, nf,
 * ne, flips, splits, short splits, whether the vertex cap stopped the splits. */
void *bp_growth_topology(const double *X, int64_t n, int64_t nx, const uint64_t *extra,
                         const int64_t *width, const int64_t *F, int64_t nf, const int64_t *E,
                         int64_t ne, const int64_t *FE, const double *rest, double s,
                         double lo, int64_t max_vertices, int64_t max_rounds, int64_t *res,
                         int64_t *status) {
    Topo *t = (Topo *)calloc(1, sizeof(Topo));
    *status = 0;
    if (t == NULL) {
        *status = BP_NO_MEMORY;
        return NULL;
    }
    t->s = s;
    t->lo = lo;
    t->nx = nx;
    t->width = width;
    t->n = n;
    t->n_cap = n + n / 16 + 64;
    t->X = (double *)malloc((size_t)t->n_cap * 3 * sizeof(double));
    t->xs = (double **)calloc((size_t)(nx > 0 ? nx : 1), sizeof(double *));
    int ok = t->X != NULL && t->xs != NULL;
    for (int64_t i = 0; i < nx && ok; ++i) {
        t->xs[i] = (double *)malloc((size_t)(t->n_cap * width[i]) * sizeof(double));
        ok = t->xs[i] != NULL;
        if (ok) memcpy(t->xs[i], (const double *)(uintptr_t)extra[i],
                       (size_t)(n * width[i]) * sizeof(double));
    }
    if (ok) memcpy(t->X, X, (size_t)n * 3 * sizeof(double));
    t->nf = nf;
    t->nf_cap = nf + nf / 16 + 64;
    t->F = (int64_t *)malloc((size_t)t->nf_cap * 3 * sizeof(int64_t));
    t->FS = (int64_t *)malloc((size_t)t->nf_cap * 3 * sizeof(int64_t));
    ok = ok && t->F != NULL && t->FS != NULL;
    t->ne0 = ne;
    ok = ok && room_slots(t, ne + ne / 16 + 64);
    if (ok) {
        memcpy(t->F, F, (size_t)nf * 3 * sizeof(int64_t));
        memcpy(t->FS, FE, (size_t)nf * 3 * sizeof(int64_t));
        for (int64_t e = 0; e < ne; ++e) {
            t->ea[e] = E[2 * e];
            t->eb[e] = E[2 * e + 1];
            t->c0[e] = t->c1[e] = -1;
            t->mark[e] = -1;
            t->alive[e] = 1;
        }
        memcpy(t->rest, rest, (size_t)ne * sizeof(double));
        t->ns = ne;
        for (int64_t c = 0; c < 3 * nf && !t->failed; ++c) add_corner(t, t->FS[c], c);
    }
    int64_t nflips = 0, splits = 0, nshort = 0, capped = 0;
    int64_t *marked = NULL, mcap = 0, nmarked = 0, flag_cap = 0;
    uint8_t *face_flag = NULL;
    if (!ok) t->failed = BP_NO_MEMORY;
    if (!t->failed) flips(t, NULL, 0, &nflips);
    /* the lengths, and the edges longer than s, once: nothing moves in the rounds */
    if (!t->failed) {
        if (!grow((void **)&marked, &mcap, t->ns + 1, sizeof(int64_t))) {
            t->failed = BP_NO_MEMORY;
        } else {
            for (int64_t e = 0; e < t->ns; ++e) {
                if (!t->alive[e]) continue;
                t->ln[e] = slot_len(t, e);
                if (t->ln[e] > s) marked[nmarked++] = e;
            }
        }
    }
    if (!t->failed && grow((void **)&face_flag, &flag_cap, t->nf + 1, 1))
        memset(face_flag, 0, (size_t)flag_cap);
    else if (!t->failed)
        t->failed = BP_NO_MEMORY;
    for (int64_t round = 0; round < max_rounds && !t->failed; ++round) {
        int64_t room = max_vertices - t->n;
        if (nmarked == 0 || room <= 0) break;
        int64_t k = split_round(t, room, &marked, &nmarked, &mcap, &face_flag, &flag_cap,
                                &nshort);
        if (k == 0) break;
        splits += k;
        if (t->n >= max_vertices) {
            capped = 1;
            break;
        }
    }
    if (!t->failed && splits > 0) {
        int64_t nfc = 0;
        int64_t *fc = (int64_t *)malloc((size_t)(t->nf + 1) * sizeof(int64_t));
        if (fc == NULL) {
            t->failed = BP_NO_MEMORY;
        } else {
            for (int64_t f = 0; f < t->nf; ++f)
                if (face_flag[f]) fc[nfc++] = f;
            flips(t, fc, nfc, &nflips);
            free(fc);
        }
    }
    free(marked);
    free(face_flag);
    if (t->failed) {
        *status = t->failed;
        bp_growth_topology_free(t);
        return NULL;
    }
    int64_t live = 0;
    for (int64_t e = 0; e < t->ns; ++e) live += t->alive[e];
    res[0] = t->n;
    res[1] = t->nf;
    res[2] = live;
    res[3] = nflips;
    res[4] = splits;
    res[5] = nshort;
    res[6] = capped;
    return t;
}

/* The result of bp_growth_topology into the caller's arrays (sizes from its res): X (n, 3),
 * the extras (n, width[i]) at extra_out, F (nf, 3), and the edge table as
 * meshops.edge_topology(F, n) gives it: E (ne, 2) sorted by key, FE (nf, 3), count (ne), the
 * rest lengths (ne) in that order. Frees the handle. Returns 0 or BP_NO_MEMORY (the handle is
 * freed either way). */
int64_t bp_growth_topology_take(void *handle, double *X, const uint64_t *extra_out, int64_t *F,
                                int64_t *E, int64_t *FE, int64_t *count, double *rest) {
    Topo *t = (Topo *)handle;
    int64_t nnew = 0;
    for (int64_t e = t->ne0; e < t->ns; ++e) nnew += t->alive[e];
    int64_t *fresh = (int64_t *)malloc((size_t)(nnew > 0 ? nnew : 1) * sizeof(int64_t));
    int64_t *remap = (int64_t *)malloc((size_t)(t->ns > 0 ? t->ns : 1) * sizeof(int64_t));
    if (fresh == NULL || remap == NULL) {
        free(fresh);
        free(remap);
        bp_growth_topology_free(t);
        return BP_NO_MEMORY;
    }
    int64_t k = 0;
    for (int64_t e = t->ne0; e < t->ns; ++e)
        if (t->alive[e]) fresh[k++] = e;
    if (!sort_slots(t, fresh, k)) {
        free(fresh);
        free(remap);
        bp_growth_topology_free(t);
        return BP_NO_MEMORY;
    }
    /* the input's live edges keep their order (sorted): merge the new ones in */
    int64_t pos = 0, i = 0, j = 0;
    for (;;) {
        while (i < t->ne0 && !t->alive[i]) i++;
        int64_t pick;
        if (i < t->ne0 && (j == k || slot_less(t, i, fresh[j])))
            pick = i++;
        else if (j < k)
            pick = fresh[j++];
        else
            break;
        remap[pick] = pos;
        E[2 * pos] = t->ea[pick];
        E[2 * pos + 1] = t->eb[pick];
        count[pos] = faces_of(t, pick);
        rest[pos] = t->rest[pick];
        pos++;
    }
    for (int64_t c = 0; c < 3 * t->nf; ++c) FE[c] = remap[t->FS[c]];
    memcpy(X, t->X, (size_t)t->n * 3 * sizeof(double));
    for (int64_t x = 0; x < t->nx; ++x)
        memcpy((double *)(uintptr_t)extra_out[x], t->xs[x],
               (size_t)(t->n * t->width[x]) * sizeof(double));
    memcpy(F, t->F, (size_t)t->nf * 3 * sizeof(int64_t));
    free(fresh);
    free(remap);
    bp_growth_topology_free(t);
    return 0;
}

void bp_growth_topology_free(void *handle) {
    Topo *t = (Topo *)handle;
    if (t == NULL) return;
    free(t->X);
    for (int64_t i = 0; t->xs != NULL && i < t->nx; ++i) free(t->xs[i]);
    free(t->xs);
    free(t->F);
    free(t->FS);
    free(t->ea);
    free(t->eb);
    free(t->c0);
    free(t->c1);
    free(t->mark);
    free(t->rest);
    free(t->ln);
    free(t->alive);
    free(t->hk);
    free(t->hs);
    free(t);
}

/* libm's acos of n values: the caller compares it with np.arccos once (the flip test's
 * arccos is acos here) */
int64_t bp_growth_acos(const double *x, int64_t n, double *out) {
    for (int64_t i = 0; i < n; ++i) out[i] = acos(x[i]);
    return 0;
}
