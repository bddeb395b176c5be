/* hierarchy.c -- subdivision connectivity of a flat mesh: repeated 1-to-4
 * coarsening by even/odd parity propagation, then grid coordinates top-down.
 * The algorithm, its checks and its guarantees: docs/spec/HIERARCHY.md. */
#include "mesh/hierarchy.h"

#include "core/residency.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Faces shrink 4x per level and nf < 2^32, so no chain is longer than 16. */
#define MAX_STEPS 20
#define STEP_FAIL (-1) /* the step is invalid: not an error, s->why says why */
#define WHY_LEN 400 /* a step's reason, one nested reason included */

enum { P_UNKNOWN = 0, P_EVEN = 1, P_ODD = 2 };

/* One coarsening step M^j -> M^(j-1), as the top-down pass needs it. */
typedef struct {
    uint32_t nv;       /* vertices of M^(j-1) */
    uint32_t *fine_of; /* nv: vertex of M^j of each vertex of M^(j-1) */
    uint32_t *bstart;  /* nv+1: odd vertices bucketed by lower coarse endpoint */
    uint64_t *bkey;    /* upper endpoint << 32 | odd vertex of M^j; sorted per bucket */
} step_map;

/* Which seed a step took where no irregular vertex fixed the parity. */
typedef struct {
    uint32_t regions;    /* regions seeded by a choice in this step */
    uint32_t seed_input; /* input vertex of the first such seed */
    int cand;            /* its candidate number, 0..3 */
} step_choice;

typedef struct {
    srs_ctx *ctx;
    const srs_basemesh *m;    /* M^j */
    const uint32_t *input_of; /* input vertex of each vertex of M^j */
    const uint32_t *fkey;     /* input face of each face of M^j that orders it
                                 (NULL: the face's own number) */
    uint32_t vbase;           /* number of the first input vertex in messages */
    uint8_t *par;             /* nv parity */
    uint32_t *queue, qhead, qtail; /* even vertices whose ring is pending */
    uint32_t *touched, nt;    /* vertices given a parity, for rollback */
    uint32_t *nb;             /* max_valence + 1 ring buffer */
    uint32_t *cid;            /* nv coarse id of evens */
    uint32_t *parent;         /* 2*nv parent edge of odds (M^j, then coarse ids) */
    uint8_t *claimed;         /* nf: fine face is a child of a coarse face */
    const uint32_t *fine_of;  /* the step map's, once numbered */
    uint32_t *cfv;            /* coarse faces */
    uint32_t *cfkey;          /* their order keys */
    step_choice choice;
    char why[WHY_LEN];
} step_state;

/* The number of vertex v of M^j in messages: its input number, counted
 * from vbase. */
static uint32_t vnum(const step_state *s, uint32_t v) { return s->vbase + s->input_of[v]; }

/* Where face f of M^j comes in the order of the input's faces. */
static uint32_t fkey_of(const step_state *s, uint32_t f) { return s->fkey ? s->fkey[f] : f; }

static int stop(step_state *s, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static int stop(step_state *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->why, sizeof s->why, fmt, ap);
    va_end(ap);
    return STEP_FAIL;
}

/* Neighbours of v, counter-clockwise (a boundary fan from end to end); the
 * count, of which at most cap are stored. */
static uint32_t ring(const srs_basemesh *m, uint32_t v, uint32_t *out, uint32_t cap)
{
    uint32_t h0 = m->v_he[v], h = h0, k = 0;
    for (;;) {
        if (k < cap) out[k] = srs_he_to(m, h);
        k++;
        uint32_t p = srs_he_prev(h), o = m->he_opp[p];
        if (o == SRS_NONE) {
            if (k < cap) out[k] = m->fv[p];
            return k + 1;
        }
        if (o == h0) return k;
        h = o;
    }
}

/* An odd vertex is regular: interior valence 6 or boundary valence 4. */
static int can_be_odd(const srs_basemesh *m, uint32_t v)
{
    return m->valence[v] == (m->v_boundary[v] ? 4u : 6u);
}

/* The vertex opposite v in the ring of the regular vertex o (ring position
 * +3, or the other end of a boundary fan); SRS_NONE if v is not placed so. */
static uint32_t across(const srs_basemesh *m, uint32_t o, uint32_t v)
{
    uint32_t r[6];
    uint32_t n = ring(m, o, r, 6);
    if (m->v_boundary[o]) {
        if (n != 4) return SRS_NONE;
        return r[0] == v ? r[3] : r[3] == v ? r[0] : SRS_NONE;
    }
    if (n != 6) return SRS_NONE;
    for (int i = 0; i < 6; i++)
        if (r[i] == v) return r[(i + 3) % 6];
    return SRS_NONE;
}

static void assign(step_state *s, uint32_t v, uint8_t p)
{
    s->par[v] = p;
    s->touched[s->nt++] = v;
    if (p == P_EVEN) s->queue[s->qtail++] = v;
}

/* Even v makes its neighbour o odd and the vertex across o even. An odd o
 * reached again from another even is not re-walked: a third even neighbour
 * of o would be adjacent to one of o's two, and that pair is caught when the
 * later of them is processed. */
static int visit_odd(step_state *s, uint32_t v, uint32_t o)
{
    const srs_basemesh *m = s->m;
    if (s->par[o] == P_ODD) return 0;
    if (s->par[o] == P_EVEN) {
        if (can_be_odd(m, o))
            return stop(s, "vertices %u and %u are adjacent and both even", vnum(s, v), vnum(s, o));
        return stop(s, "vertex %u has valence %u, so it must be even, but it is adjacent to "
                       "even vertex %u", vnum(s, o), m->valence[o], vnum(s, v));
    }
    if (!can_be_odd(m, o))
        return stop(s, "%svertex %u has valence %u but its even neighbour %u forces it to be odd",
                    m->v_boundary[o] ? "boundary " : "", vnum(s, o), m->valence[o], vnum(s, v));
    uint32_t w = across(m, o, v);
    if (w == SRS_NONE)
        return stop(s, "boundary vertex %u is odd but its even neighbour %u is not next to it "
                       "along the boundary", vnum(s, o), vnum(s, v));
    if (s->par[w] == P_ODD)
        return stop(s, "vertex %u lies across odd vertex %u from even vertex %u, so it must be "
                       "even, but it is also forced to be odd", vnum(s, w), vnum(s, o), vnum(s, v));
    assign(s, o, P_ODD);
    s->parent[2 * (size_t)o] = v;
    s->parent[2 * (size_t)o + 1] = w;
    if (s->par[w] == P_UNKNOWN) assign(s, w, P_EVEN);
    return 0;
}

/* Breadth-first parity propagation from the queued even vertices. */
static int propagate(step_state *s)
{
    while (s->qhead < s->qtail) {
        /* the arrays may be spilled (an import out of core): each ring
         * touches a few of their cache lines */
        if (!(s->qhead % SRS_RSS_STRIDE)) srs_rss_touch(s->ctx, SRS_RSS_STRIDE * 256);
        uint32_t v = s->queue[s->qhead++];
        uint32_t k = ring(s->m, v, s->nb, s->m->max_valence + 1);
        for (uint32_t i = 0; i < k; i++) {
            int rc = visit_odd(s, v, s->nb[i]);
            if (rc) return rc;
        }
    }
    return 0;
}

/*
 * Face f has a vertex that no irregular vertex reached: its region is all
 * regular (a torus or an annulus). Its candidate seeds are f's corners, then
 * the apex across f's first interior edge; these cover the four cosets of the
 * even sublattice. The first consistent one is taken (docs/spec/HIERARCHY.md
 * explains why every consistent one gives the same depth).
 */
static int seed_region(step_state *s, uint32_t f)
{
    const srs_basemesh *m = s->m;
    uint32_t cand[4];
    int nc = 0;
    for (int k = 0; k < 3; k++) cand[nc++] = m->fv[3 * f + k];
    for (int k = 0; k < 3; k++) {
        uint32_t o = m->he_opp[3 * f + k];
        if (o != SRS_NONE) {
            cand[nc++] = m->fv[srs_he_prev(o)];
            break;
        }
    }
    char last[WHY_LEN] = "";
    for (int i = 0; i < nc; i++) {
        uint32_t c = cand[i];
        if (s->par[c] != P_UNKNOWN) continue;
        uint32_t nt0 = s->nt;
        s->qhead = s->qtail = 0;
        assign(s, c, P_EVEN);
        int rc = propagate(s);
        if (rc == 0) {
            if (s->choice.regions++ == 0) {
                s->choice.seed_input = s->input_of[c];
                s->choice.cand = i;
            }
            return 0;
        }
        memcpy(last, s->why, sizeof last);
        while (s->nt > nt0) s->par[s->touched[--s->nt]] = P_UNKNOWN;
    }
    return stop(s, "no irregular vertex fixes the parity near vertex %u and none of its %d "
                   "candidate seeds is consistent (last: %s)",
                vnum(s, m->fv[3 * f]), nc, last);
}

static int face_unknown(const step_state *s, uint32_t f)
{
    const uint32_t *c = s->m->fv + 3 * (size_t)f;
    return !s->par[c[0]] || !s->par[c[1]] || !s->par[c[2]];
}

static void sort_u64(uint64_t *a, size_t n);

/* The faces in the order of their keys (key << 32 | face), when the keys
 * are not already increasing; NULL with *sorted set when they are. */
static int key_order(step_state *s, uint64_t **out, int *sorted)
{
    const srs_basemesh *m = s->m;
    *out = NULL;
    *sorted = 1;
    for (uint32_t f = 1; f < m->nf && *sorted; f++) *sorted = fkey_of(s, f - 1) < fkey_of(s, f);
    if (*sorted) return SRS_OK;
    uint64_t *o = srs_malloc(s->ctx, (size_t)m->nf * sizeof *o);
    if (!o) return srs_fail(s->ctx, SRS_E_NOMEM, "out of memory ordering %u faces", m->nf);
    for (uint32_t f = 0; f < m->nf; f++) o[f] = (uint64_t)fkey_of(s, f) << 32 | f;
    sort_u64(o, m->nf);
    *out = o;
    return SRS_OK;
}

/* Regions that no irregular vertex reached are seeded at their first face
 * in the input's face order, whatever the numbering of the mesh. Faces
 * numbered out of that order are searched for the least key (a scan per
 * region: meshes have few all-regular regions, and this needs no memory),
 * and sorted by key once there are more than a few. */
static int find_parity(step_state *s)
{
    const srs_basemesh *m = s->m;
    for (uint32_t v = 0; v < m->nv; v++)
        if (!can_be_odd(m, v)) assign(s, v, P_EVEN);
    int rc = propagate(s);
    uint32_t f = 0;
    while (!rc && f < m->nf && !face_unknown(s, f)) f++;
    if (rc || f == m->nf) return rc;
    int sorted = 1;
    for (uint32_t g = 1; g < m->nf && sorted; g++) sorted = fkey_of(s, g - 1) < fkey_of(s, g);
    for (unsigned scans = 0; !sorted && scans < 16; scans++) {
        uint32_t best = SRS_NONE;
        for (uint32_t g = 0; g < m->nf; g++)
            if (face_unknown(s, g) && (best == SRS_NONE || fkey_of(s, g) < fkey_of(s, best))) best = g;
        if (best == SRS_NONE) return SRS_OK;
        if ((rc = seed_region(s, best))) return rc;
    }
    uint64_t *order;
    if ((rc = key_order(s, &order, &sorted))) return rc;
    for (uint32_t i = 0; i < m->nf && !rc; i++) {
        f = sorted ? i : (uint32_t)order[i];
        if (face_unknown(s, f)) rc = seed_region(s, f);
    }
    srs_free(s->ctx, order);
    return rc;
}

/* Coarse ids of the evens, in vertex order; parent edges in coarse ids. */
static uint32_t number_vertices(step_state *s)
{
    const srs_basemesh *m = s->m;
    uint32_t n = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        s->cid[v] = s->par[v] == P_EVEN ? n++ : SRS_NONE;
    for (uint32_t o = 0; o < m->nv; o++)
        if (s->par[o] == P_ODD) {
            s->parent[2 * (size_t)o] = s->cid[s->parent[2 * (size_t)o]];
            s->parent[2 * (size_t)o + 1] = s->cid[s->parent[2 * (size_t)o + 1]];
        }
    return n;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static void sort_u64(uint64_t *a, size_t n)
{
    if (n > 16) {
        qsort(a, n, sizeof *a, cmp_u64);
        return;
    }
    for (size_t i = 1; i < n; i++) {
        uint64_t x = a[i];
        size_t j = i;
        for (; j > 0 && a[j - 1] > x; j--) a[j] = a[j - 1];
        a[j] = x;
    }
}

/* The odd vertex of M^j on coarse edge (a, b), SRS_NONE if none. */
static uint32_t odd_on(const step_map *st, uint32_t a, uint32_t b)
{
    uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    size_t i = st->bstart[lo], j = st->bstart[lo + 1];
    while (i < j) {
        size_t mid = i + (j - i) / 2;
        uint32_t k = (uint32_t)(st->bkey[mid] >> 32);
        if (k == hi) return (uint32_t)st->bkey[mid];
        if (k < hi) i = mid + 1;
        else j = mid;
    }
    return SRS_NONE;
}

/* Buckets the odd vertices by parent edge; two odds on one edge fail. */
static int build_edge_map(step_state *s, step_map *st)
{
    const srs_basemesh *m = s->m;
    uint32_t *start = st->bstart;
    for (uint32_t o = 0; o < m->nv; o++)
        if (s->par[o] == P_ODD) {
            uint32_t a = s->parent[2 * o], b = s->parent[2 * o + 1];
            start[(a < b ? a : b) + 1]++;
        }
    for (uint32_t v = 0; v < st->nv; v++) start[v + 1] += start[v];
    for (uint32_t o = 0; o < m->nv; o++)
        if (s->par[o] == P_ODD) {
            uint32_t a = s->parent[2 * o], b = s->parent[2 * o + 1];
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            st->bkey[start[lo]++] = (uint64_t)hi << 32 | o;
        }
    for (uint32_t v = st->nv; v > 0; v--) start[v] = start[v - 1];
    start[0] = 0;
    for (uint32_t v = 0; v < st->nv; v++) {
        uint64_t *b = st->bkey + start[v];
        size_t cnt = start[v + 1] - start[v];
        sort_u64(b, cnt);
        for (size_t i = 1; i < cnt; i++)
            if (b[i] >> 32 == b[i - 1] >> 32)
                return stop(s, "vertices %u and %u are both odd on the edge between even "
                               "vertices %u and %u",
                            vnum(s, (uint32_t)b[i - 1]), vnum(s, (uint32_t)b[i]),
                            vnum(s, st->fine_of[v]),
                            vnum(s, st->fine_of[(uint32_t)(b[i] >> 32)]));
    }
    return 0;
}

/* Claims fine face f as a child of one coarse face. */
static int claim(step_state *s, uint32_t f)
{
    const uint32_t *c = s->m->fv + 3 * (size_t)f;
    if (s->claimed[f])
        return stop(s, "face (%u, %u, %u) is the child of two coarse faces", vnum(s, c[0]), vnum(s, c[1]),
                    vnum(s, c[2]));
    s->claimed[f] = 1;
    return 0;
}

/* The apex of the face across half-edge h, which must be z. */
static int apex_is(const step_state *s, uint32_t h, uint32_t z)
{
    uint32_t o = s->m->he_opp[h];
    return o != SRS_NONE && s->m->fv[srs_he_prev(o)] == z;
}

/* The other end of odd o's parent edge, seen from coarse vertex a. */
static uint32_t other_parent(const step_state *s, uint32_t o, uint32_t a)
{
    const uint32_t *p = s->parent + 2 * (size_t)o;
    return p[0] == a ? p[1] : p[1] == a ? p[0] : SRS_NONE;
}

/*
 * Every corner face (e, o1, o2) names the coarse face (e, e1, e2), e1 and e2
 * the other parents of o1 and o2; it is emitted from its lowest-numbered
 * corner only. Its other three children are found across the edges of the
 * centre face (o2, o1, m) and must be (m, o1, e1) and (o2, m, e2), with m
 * the odd vertex of (e1, e2); each fine face is claimed once.
 */
static int build_coarse_faces(step_state *s, uint32_t *nf_c)
{
    const srs_basemesh *m = s->m;
    uint32_t cap = m->nf / 4, n = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        if (!(f % SRS_RSS_STRIDE)) srs_rss_touch(s->ctx, SRS_RSS_STRIDE * 256);
        const uint32_t *c = m->fv + 3 * (size_t)f;
        int k = s->par[c[0]] == P_EVEN ? 0 : s->par[c[1]] == P_EVEN ? 1
                : s->par[c[2]] == P_EVEN ? 2 : -1;
        if (k < 0) continue; /* a centre face, claimed by its coarse face */
        uint32_t e = c[k], o1 = c[(k + 1) % 3], o2 = c[(k + 2) % 3];
        uint32_t a = s->cid[e], b = other_parent(s, o1, a), cc = other_parent(s, o2, a);
        if (b == SRS_NONE || cc == SRS_NONE)
            return stop(s, "even vertex %u is adjacent to odd vertex %u but is not an end of "
                           "its parent edge", vnum(s, e), vnum(s, b == SRS_NONE ? o1 : o2));
        if (b == cc)
            return stop(s, "face (%u, %u, %u) would coarsen to a face repeating vertex %u",
                        vnum(s, c[0]), vnum(s, c[1]), vnum(s, c[2]), vnum(s, s->fine_of[b]));
        /* the corner of the lowest input number: one of the four, and the
         * coarse face's first corner */
        uint32_t ia = s->input_of[e], ib = s->input_of[s->fine_of[b]],
                 ic = s->input_of[s->fine_of[cc]];
        if (ia > ib || ia > ic) continue;
        if (n == cap)
            return stop(s, "more than %u coarse faces (a quarter of %u)", cap, m->nf);
        uint32_t B = s->fine_of[b], C = s->fine_of[cc];
        uint32_t hc = m->he_opp[3 * f + (uint32_t)(k + 1) % 3]; /* o2 -> o1, centre face */
        uint32_t mid = hc == SRS_NONE ? SRS_NONE : m->fv[srs_he_prev(hc)];
        if (mid == SRS_NONE || s->par[mid] != P_ODD || other_parent(s, mid, b) != cc)
            return stop(s, "odd vertices %u and %u of face (%u, %u, %u) do not face the odd "
                           "vertex between even vertices %u and %u",
                        vnum(s, o1), vnum(s, o2), vnum(s, c[0]), vnum(s, c[1]), vnum(s, c[2]),
                        vnum(s, B), vnum(s, C));
        if (!apex_is(s, srs_he_next(hc), B) || !apex_is(s, srs_he_prev(hc), C))
            return stop(s, "the faces around odd vertex %u are not the children of a face "
                           "(%u, %u, %u)", vnum(s, mid), vnum(s, e), vnum(s, B), vnum(s, C));
        int rc;
        if ((rc = claim(s, f)) || (rc = claim(s, hc / 3)) ||
            (rc = claim(s, m->he_opp[srs_he_next(hc)] / 3)) ||
            (rc = claim(s, m->he_opp[srs_he_prev(hc)] / 3)))
            return rc;
        s->cfv[3 * n] = a;
        s->cfv[3 * n + 1] = b;
        s->cfv[3 * n + 2] = cc;
        s->cfkey[n] = fkey_of(s, f); /* coarse faces come in the order of this child */
        n++;
    }
    if (4 * (uint64_t)n != m->nf) {
        uint32_t f = 0, best = SRS_NONE;
        for (uint32_t g = 0; g < m->nf; g++)
            if (!s->claimed[g] && (best == SRS_NONE || fkey_of(s, g) < fkey_of(s, best))) best = g;
        f = best;
        return stop(s, "face (%u, %u, %u) is not the child of any coarse face",
                    vnum(s, m->fv[3 * f]), vnum(s, m->fv[3 * f + 1]), vnum(s, m->fv[3 * f + 2]));
    }
    *nf_c = n;
    return 0;
}

static void step_map_free(srs_ctx *ctx, step_map *st)
{
    srs_free(ctx, st->fine_of);
    srs_free(ctx, st->bstart);
    srs_free(ctx, st->bkey);
    memset(st, 0, sizeof *st);
}

/* The per-vertex and per-face work arrays, released before the coarse mesh
 * is built so that the two never peak together. */
static void release_work(step_state *s)
{
    srs_ctx *ctx = s->ctx;
    srs_free(ctx, s->par);
    srs_free(ctx, s->queue);
    srs_free(ctx, s->touched);
    srs_free(ctx, s->nb);
    srs_free(ctx, s->cid);
    srs_free(ctx, s->parent);
    srs_free(ctx, s->claimed);
    s->par = s->claimed = NULL;
    s->queue = s->touched = s->nb = s->cid = s->parent = NULL;
}

static void step_state_free(step_state *s)
{
    release_work(s);
    srs_free(s->ctx, s->cfv);
    srs_free(s->ctx, s->cfkey);
}

static int step_state_alloc(step_state *s)
{
    srs_ctx *ctx = s->ctx;
    size_t nv = s->m->nv, nf = s->m->nf;
    s->par = srs_calloc(ctx, nv, 1);
    s->queue = srs_malloc(ctx, nv * sizeof *s->queue);
    s->touched = srs_malloc(ctx, nv * sizeof *s->touched);
    s->nb = srs_malloc(ctx, ((size_t)s->m->max_valence + 1) * sizeof *s->nb);
    s->cid = srs_malloc(ctx, nv * sizeof *s->cid);
    s->parent = srs_malloc(ctx, 2 * nv * sizeof *s->parent);
    s->claimed = srs_calloc(ctx, nf, 1);
    s->cfv = srs_malloc(ctx, (nf / 4) * 3 * sizeof *s->cfv);
    s->cfkey = srs_malloc(ctx, (nf / 4 ? nf / 4 : 1) * sizeof *s->cfkey);
    if (!s->par || !s->queue || !s->touched || !s->nb || !s->cid || !s->parent ||
        !s->claimed || !s->cfv || !s->cfkey)
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory coarsening a mesh of %zu vertices", nv);
    return SRS_OK;
}

static int alloc_map(srs_ctx *ctx, step_map *st, uint32_t nv_c, uint32_t n_odd)
{
    st->nv = nv_c;
    st->fine_of = srs_malloc(ctx, (size_t)nv_c * sizeof *st->fine_of);
    st->bstart = srs_calloc(ctx, (size_t)nv_c + 1, sizeof *st->bstart);
    st->bkey = srs_malloc(ctx, (size_t)n_odd * sizeof *st->bkey);
    if (!st->fine_of || !st->bstart || !st->bkey)
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the edges of a coarse mesh");
    return SRS_OK;
}

/* The step after parity: maps, coarse faces, the coarse mesh and its counts. */
static int make_coarse(step_state *s, step_map *st, srs_basemesh *coarse)
{
    const srs_basemesh *m = s->m;
    uint32_t nv_c = number_vertices(s), nf_c = 0;
    int rc;
    uint32_t n_odd = m->nv - nv_c;
    if ((rc = alloc_map(s->ctx, st, nv_c, n_odd))) return rc;
    for (uint32_t v = 0; v < m->nv; v++)
        if (s->par[v] == P_EVEN) st->fine_of[s->cid[v]] = v;
    if ((rc = build_edge_map(s, st))) return rc;
    s->fine_of = st->fine_of;
    if ((rc = build_coarse_faces(s, &nf_c))) return rc;
    release_work(s);
    rc = srs_basemesh_build(s->ctx, nv_c, nf_c, s->cfv, NULL, coarse);
    if (rc == SRS_E_TOPOLOGY || rc == SRS_E_LIMIT) {
        rc = stop(s, "the coarse mesh is not valid (coarse numbering): %s",
                  srs_ctx_message(s->ctx));
        srs_clear_error(s->ctx);
        return rc;
    }
    if (rc) return rc;
    if (coarse->ne != n_odd) {
        srs_basemesh_free(s->ctx, coarse);
        return stop(s, "%u vertices are not %u coarse vertices plus one per coarse edge (%u)",
                    m->nv, nv_c, coarse->ne);
    }
    return 0;
}

/*
 * One coarsening step of M^j (m, with input numbers input_of). Returns SRS_OK
 * with *coarse and *st filled, STEP_FAIL with why filled, or an error.
 */
static int coarsen(srs_ctx *ctx, const srs_basemesh *m, const uint32_t *input_of,
                   const uint32_t *fkey, uint32_t nb, unsigned level, step_map *st,
                   srs_basemesh *coarse, uint32_t **cfkey, step_choice *choice, char *why)
{
    step_state s;
    memset(&s, 0, sizeof s);
    memset(st, 0, sizeof *st);
    memset(coarse, 0, sizeof *coarse);
    s.ctx = ctx;
    s.m = m;
    s.input_of = input_of;
    s.fkey = fkey;
    s.vbase = nb;
    int rc;
    if (m->nf % 4)
        rc = stop(&s, "%u faces are not a multiple of 4", m->nf);
    else if (!(rc = step_state_alloc(&s)) && !(rc = find_parity(&s))) {
        srs_progress_within(ctx, 1, 2); /* parity and the coarse mesh take about as long */
        rc = make_coarse(&s, st, coarse);
    }
    if (rc == STEP_FAIL) snprintf(why, SRS_HIERARCHY_WHY, "level %u from the finest: %s", level, s.why);
    if (rc) step_map_free(ctx, st);
    else {
        *cfkey = s.cfkey; /* the coarse faces' keys go with them */
        s.cfkey = NULL;
    }
    *choice = s.choice;
    step_state_free(&s);
    return rc;
}

/* A face of M^l in the top-down pass: ids in M^l, grid points of level l. */
typedef struct {
    unsigned l;
    uint32_t id[3];
    uint32_t g[3][3];
} tri_job;

/* Gives every input vertex a grid point of level S, face by face of the base,
 * depth first (a stack of at most 3S+1 faces). */
static int assign_grid_points(srs_ctx *ctx, uint32_t nf0, const uint32_t *fv0,
                              const step_map *steps, unsigned S, srs_gp *gp)
{
    tri_job stack[3 * MAX_STEPS + 4];
    for (uint32_t f = 0; f < nf0; f++) {
        /* a base face's patch: its vertices' grid points and step-map probes */
        uint64_t patch = (uint64_t)1 << (2 * S);
        srs_rss_touch(ctx, patch * 64);
        unsigned top = 0;
        tri_job t = {0, {fv0[3 * f], fv0[3 * f + 1], fv0[3 * f + 2]},
                     {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
        stack[top++] = t;
        while (top) {
            t = stack[--top];
            if (t.l == S) {
                for (int k = 0; k < 3; k++) {
                    srs_gp p = {f, t.g[k][0], t.g[k][1], t.g[k][2]};
                    gp[t.id[k]] = p;
                }
                continue;
            }
            const step_map *st = &steps[S - 1 - t.l];
            uint32_t mid[3], g2[3][3], gm[3][3], fine[3];
            for (int k = 0; k < 3; k++) {
                int k1 = (k + 1) % 3;
                mid[k] = odd_on(st, t.id[k], t.id[k1]); /* on edge k -> k+1 */
                if (mid[k] == SRS_NONE)
                    return srs_fail(ctx, SRS_E_GENERIC, "internal: lost the odd vertex of an "
                                                        "edge of level %u", t.l);
                fine[k] = st->fine_of[t.id[k]];
                for (int c = 0; c < 3; c++) {
                    g2[k][c] = 2 * t.g[k][c];
                    gm[k][c] = t.g[k][c] + t.g[k1][c];
                }
            }
            /* children, counter-clockwise like the parent: three corners, centre */
            tri_job ch[4] = {
                {t.l + 1, {fine[0], mid[0], mid[2]}, {{0}}},
                {t.l + 1, {mid[0], fine[1], mid[1]}, {{0}}},
                {t.l + 1, {mid[2], mid[1], fine[2]}, {{0}}},
                {t.l + 1, {mid[0], mid[1], mid[2]}, {{0}}},
            };
            const uint32_t(*src[4][3])[3] = {{&g2[0], &gm[0], &gm[2]},
                                              {&gm[0], &g2[1], &gm[1]},
                                              {&gm[2], &gm[1], &g2[2]},
                                              {&gm[0], &gm[1], &gm[2]}};
            for (int i = 0; i < 4; i++) {
                for (int k = 0; k < 3; k++) memcpy(ch[i].g[k], *src[i][k], sizeof ch[i].g[k]);
                stack[top++] = ch[i];
            }
        }
    }
    return SRS_OK;
}

void srs_hierarchy_free(srs_ctx *ctx, srs_hierarchy *h)
{
    if (!h) return;
    srs_free(ctx, h->base_fv);
    srs_free(ctx, h->base_vertex);
    srs_free(ctx, h->vertex_gp);
    memset(h, 0, sizeof *h);
}

/* The `choice` note: the finest level that needed a seed, and how many did. */
static void note_choice(srs_hierarchy *out, const step_choice *ch, unsigned S, uint32_t nb)
{
    unsigned n = 0, first = 0;
    for (unsigned i = 0; i < S; i++)
        if (ch[i].regions && !n++) first = i;
    if (!n) return;
    static const char *what[4] = {"corner 0", "corner 1", "corner 2", "apex"};
    snprintf(out->choice, sizeof out->choice,
             "no irregular vertex at %u of %u levels; level %u from the finest: even seed = "
             "input vertex %u (%s, first consistent); all are equally deep",
             n, S, first + 1, nb + ch[first].seed_input, what[ch[first].cand]);
}

/* What goes down the levels with the vertices and faces of M^j. */
typedef struct {
    uint32_t *input_of;   /* vertex: input number */
    uint32_t *mesh_of;    /* vertex: number in the mesh given (keyed recovery; else NULL) */
    const uint32_t *fkey; /* face: order key; NULL: the face's number */
    uint32_t *own_fkey;   /* fkey when it is ours to free */
} numbering;

static void numbering_free(srs_ctx *ctx, numbering *n)
{
    srs_free(ctx, n->input_of);
    srs_free(ctx, n->mesh_of);
    srs_free(ctx, n->own_fkey);
    memset(n, 0, sizeof *n);
}

/* A vertex array of M^j as one of M^(j-1): a[fine_of[c]] for each c. */
static int map_down(srs_ctx *ctx, const step_map *st, uint32_t **a)
{
    if (!*a) return SRS_OK;
    uint32_t *c = srs_malloc(ctx, (size_t)st->nv * sizeof *c);
    if (!c) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u vertex numbers", st->nv);
    for (uint32_t v = 0; v < st->nv; v++) c[v] = (*a)[st->fine_of[v]];
    srs_free(ctx, *a);
    *a = c;
    return SRS_OK;
}

static int recover(srs_ctx *ctx, srs_basemesh *cur, numbering *num, uint32_t nb,
                   step_map *steps, unsigned max_levels, srs_hierarchy *out, srs_meter *pm, uint64_t *at)
{
    step_choice choice[MAX_STEPS];
    unsigned S = 0;
    int rc = SRS_OK;
    for (;;) {
        if (max_levels && S == max_levels) {
            snprintf(out->why, sizeof out->why,
                     "kept the %u finest levels (max_levels); coarser levels were not examined",
                     S);
            break;
        }
        if (S == MAX_STEPS) {
            snprintf(out->why, sizeof out->why, "stopped after %u levels", S);
            break;
        }
        srs_basemesh coarse;
        uint32_t *cfkey = NULL;
        uint64_t w = cur->nf; /* a step's time goes as its faces */
        struct srs_progress_span outer = srs_progress_span(ctx, pm, *at, *at + w);
        rc = coarsen(ctx, cur, num->input_of, num->fkey, nb, S + 1, &steps[S], &coarse, &cfkey,
                     &choice[S], out->why);
        srs_progress_span_end(ctx, outer);
        if (rc == SRS_OK) srs_meter_at(pm, *at += w);
        if (rc == STEP_FAIL) {
            rc = SRS_OK;
            break;
        }
        if (rc) return rc;
        srs_free(ctx, num->own_fkey);
        num->fkey = num->own_fkey = cfkey;
        step_map *st = &steps[S++];
        if ((rc = map_down(ctx, st, &num->input_of)) || (rc = map_down(ctx, st, &num->mesh_of))) {
            srs_basemesh_free(ctx, &coarse);
            return rc;
        }
        srs_basemesh_free(ctx, cur);
        *cur = coarse;
    }
    note_choice(out, choice, S, nb);
    out->levels = S;
    return rc;
}

static int increasing(const uint32_t *a, uint32_t n)
{
    for (uint32_t i = 1; a && i < n; i++)
        if (a[i - 1] >= a[i]) return 0;
    return 1;
}

/*
 * The base as the input's numbers make it, whatever the numbering of the
 * mesh recovered: vertices by increasing input number, faces in the order
 * of their keys (each already starting at its corner of lowest input
 * number); then the grid points of every vertex relative to those faces.
 * A mesh in the input's own numbering is already so: its faces are taken
 * over as they are.
 */
static int finish_base(srs_ctx *ctx, srs_basemesh *cur, const numbering *num,
                       const step_map *steps, uint64_t nv, srs_hierarchy *out)
{
    uint32_t n0 = cur->nv, f0 = cur->nf;
    int as_is = !num->mesh_of && increasing(num->input_of, n0) && increasing(num->fkey, f0);
    uint64_t *o = as_is ? NULL : srs_malloc(ctx, (size_t)(n0 > f0 ? n0 : f0) * sizeof *o);
    uint32_t *rank = as_is ? NULL : srs_malloc(ctx, (size_t)n0 * sizeof *rank);
    out->vertex_gp = srs_malloc(ctx, (size_t)nv * sizeof *out->vertex_gp);
    out->nv0 = n0;
    out->nf0 = f0;
    int rc = SRS_OK;
    if (as_is) {
        out->base_fv = cur->fv;
        cur->fv = NULL;
        out->base_vertex = num->input_of; /* taken: the caller's copy is cleared */
    } else {
        out->base_fv = srs_malloc(ctx, (size_t)f0 * 3 * sizeof *out->base_fv);
        out->base_vertex = srs_malloc(ctx, (size_t)n0 * sizeof *out->base_vertex);
    }
    if ((!as_is && (!o || !rank)) || !out->base_fv || !out->base_vertex || !out->vertex_gp) {
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %llu grid points", (unsigned long long)nv);
        goto done;
    }
    if (as_is) return assign_grid_points(ctx, f0, out->base_fv, steps, out->levels, out->vertex_gp);
    for (uint32_t c = 0; c < n0; c++) o[c] = (uint64_t)num->input_of[c] << 32 | c;
    sort_u64(o, n0);
    for (uint32_t i = 0; i < n0; i++) {
        uint32_t c = (uint32_t)o[i];
        rank[c] = i;
        out->base_vertex[i] = num->mesh_of ? num->mesh_of[c] : num->input_of[c];
    }
    for (uint32_t f = 0; f < f0; f++) o[f] = (uint64_t)(num->fkey ? num->fkey[f] : f) << 32 | f;
    sort_u64(o, f0);
    for (uint32_t i = 0; i < f0; i++)
        memcpy(out->base_fv + 3 * (size_t)i, cur->fv + 3 * (size_t)(uint32_t)o[i], 3 * sizeof(uint32_t));
    /* the grid points in the numbers of the coarsest step, then the faces in base numbers */
    rc = assign_grid_points(ctx, f0, out->base_fv, steps, out->levels, out->vertex_gp);
    for (size_t k = 0; k < 3 * (size_t)f0; k++) out->base_fv[k] = rank[out->base_fv[k]];
done:
    srs_free(ctx, o);
    srs_free(ctx, rank);
    return rc;
}

static int recover_all(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                       const uint32_t *vkey, const uint32_t *fkey, unsigned max_levels,
                       uint32_t first, srs_hierarchy *out)
{
    memset(out, 0, sizeof *out);
    if (nv >= SRS_NONE || nf >= SRS_NONE)
        return srs_fail(ctx, SRS_E_LIMIT, "mesh of %llu vertices and %llu faces exceeds 32-bit "
                                          "indices", (unsigned long long)nv,
                        (unsigned long long)nf);
    /* units: faces of the input (its adjacency), then of each mesh coarsened
     * (at most nf/4 + nf/16 + ...: where the recovery stops is not known) */
    uint64_t units = nf;
    for (uint64_t n = nf; n && n % 4 == 0; n /= 4) units += n;
    srs_meter pm;
    srs_meter_begin(&pm, ctx, "import recover", units);
    srs_basemesh cur;
    int rc = srs_basemesh_build_numbered(ctx, (uint32_t)nv, (uint32_t)nf, tri, NULL, first, &cur);
    if (rc) return rc;
    uint64_t at = nf; /* units done */
    srs_meter_at(&pm, at);
    step_map steps[MAX_STEPS];
    memset(steps, 0, sizeof steps);
    numbering num = {.input_of = srs_malloc(ctx, (size_t)nv * sizeof(uint32_t)),
                     .mesh_of = vkey ? srs_malloc(ctx, (size_t)nv * sizeof(uint32_t)) : NULL,
                     .fkey = fkey, .own_fkey = NULL};
    if (!num.input_of || (vkey && !num.mesh_of)) {
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %llu vertices",
                      (unsigned long long)nv);
        goto done;
    }
    for (uint32_t v = 0; v < nv; v++) num.input_of[v] = vkey ? vkey[v] : v;
    for (uint32_t v = 0; vkey && v < nv; v++) num.mesh_of[v] = v;
    if ((rc = recover(ctx, &cur, &num, first, steps, max_levels, out, &pm, &at))) goto done;
    rc = finish_base(ctx, &cur, &num, steps, nv, out);
    if (out->base_vertex == num.input_of) num.input_of = NULL; /* taken over */
    if (!rc) srs_meter_end(&pm);
done:
    for (unsigned i = 0; i < MAX_STEPS; i++) step_map_free(ctx, &steps[i]);
    numbering_free(ctx, &num);
    srs_basemesh_free(ctx, &cur);
    if (rc) srs_hierarchy_free(ctx, out);
    return rc;
}

int srs_hierarchy_recover(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                          unsigned max_levels, srs_hierarchy *out)
{
    return recover_all(ctx, nv, nf, tri, NULL, NULL, max_levels, 0, out);
}

int srs_hierarchy_recover_numbered(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                                   unsigned max_levels, uint32_t first, srs_hierarchy *out)
{
    return recover_all(ctx, nv, nf, tri, NULL, NULL, max_levels, first, out);
}

int srs_hierarchy_recover_keyed(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                                const uint32_t *vkey, const uint32_t *fkey, unsigned max_levels,
                                uint32_t first, srs_hierarchy *out)
{
    return recover_all(ctx, nv, nf, tri, vkey, fkey, max_levels, first, out);
}
