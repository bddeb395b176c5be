/*
 * butterfly.c -- the Butterfly prediction stencils (DESIGN §3.1) and one level
 * of Butterfly subdivision. The generic stencil works from two vertex rings
 * of M^{j-1} (patch.h); the subdivision evaluates the stencils that lie
 * strictly inside one patch by row arithmetic on the flat layout instead.
 */
#include "stencil/butterfly.h"
#include "stencil/frame.h"

#include "core/residency.h"

#include <math.h>
#include <string.h>

/* The deepest fine level j: its coarse level j - 1 still has 32-bit grid
 * coordinates. */
#define BFLY_MAX_J (SRS_MAX_LEVELS + 1u)

struct srs_bfly_ws {
    unsigned cap;   /* ring capacity: max valence of M^{j-1} at any level */
    unsigned wcap;  /* stencil list capacity */
    srs_vref *r0, *r1;
    double *s;      /* K-rule weights */
    uint64_t *id;
    double *w;
    const srs_rss_region *probe; /* srs_bfly_ws_watch */
};

srs_bfly_ws *srs_bfly_ws_create(srs_ctx *ctx, const srs_basemesh *m)
{
    /* grid points have valence 6 (4 on the boundary); only base vertices more */
    unsigned cap = m->max_valence > 6 ? m->max_valence : 6;
    /* two averaged K-rules: 2 (K + 1); a regular stencil with 4 replaced
     * wings: 4 + 4 * 3 = 16 */
    unsigned wcap = 2 * (cap + 1) > 16 ? 2 * (cap + 1) : 16;
    size_t bytes = sizeof(srs_bfly_ws) + 2 * (size_t)cap * sizeof(srs_vref) +
                   (size_t)cap * sizeof(double) + (size_t)wcap * (sizeof(uint64_t) + sizeof(double));
    /* one block; every part is 8-byte aligned since all sizes are multiples of 8 */
    unsigned char *p = srs_calloc(ctx, 1, bytes);
    if (!p) return NULL;
    srs_bfly_ws *ws = (srs_bfly_ws *)p;
    p += sizeof *ws;
    ws->cap = cap;
    ws->wcap = wcap;
    ws->r0 = (srs_vref *)p;
    p += (size_t)cap * sizeof(srs_vref);
    ws->r1 = (srs_vref *)p;
    p += (size_t)cap * sizeof(srs_vref);
    ws->s = (double *)p;
    p += (size_t)cap * sizeof(double);
    ws->id = (uint64_t *)p;
    p += (size_t)wcap * sizeof(uint64_t);
    ws->w = (double *)p;
    return ws;
}

void srs_bfly_ws_watch(srs_bfly_ws *ws, const srs_rss_region *coarse)
{
    ws->probe = coarse;
}

void srs_bfly_ws_free(srs_ctx *ctx, srs_bfly_ws *ws)
{
    srs_free(ctx, ws);
}

int srs_butterfly_krule(unsigned K, double *s)
{
    if (K < 3) return -1;
    if (K == 3) {
        s[0] = 5.0 / 12;
        s[1] = s[2] = -1.0 / 12;
        return 0;
    }
    if (K == 4) {
        s[0] = 3.0 / 8;
        s[1] = s[3] = 0;
        s[2] = -1.0 / 8;
        return 0;
    }
    for (unsigned j = 0; j < K; j++) {
        double t = 2.0 * M_PI * (double)j / (double)K;
        s[j] = (0.25 + cos(t) + 0.5 * cos(2.0 * t)) / (double)K;
    }
    return 0;
}

/* ---- generic stencil from two rings ----------------------------------- */

/* One endpoint of the parent edge, seen through its ring in M^{j-1}. */
typedef struct {
    const srs_vref *r;
    int K, bd;
    int i;          /* r[i] is the other endpoint */
    uint64_t id;
} bfly_end;

/* r[i + d] around the endpoint, or NULL where an open fan has no such
 * neighbour. */
static const srs_vref *ring_at(const bfly_end *e, int d)
{
    int k = e->i + d;
    if (e->bd) return k >= 0 && k < e->K ? &e->r[k] : NULL;
    k %= e->K;
    return &e->r[k < 0 ? k + e->K : k];
}

/* Does face (center, r[i+d], r[i+d+1]) exist? */
static int ring_face(const bfly_end *e, int d)
{
    int k = e->i + d;
    return !e->bd || (k >= 0 && k + 1 < e->K);
}

static int ring_find(const srs_vref *r, int K, uint64_t id)
{
    for (int i = 0; i < K; i++)
        if (r[i].id == id) return i;
    return -1;
}

/*
 * The lattice of a patch at level j-1, in coordinates (V, W) (U = m - V - W):
 * the parent edge of an odd point runs from A to A + (dV, dW) in one of three
 * directions ("types"); off[t] lists the offsets from A of a0 (= A), a1, b0,
 * b1, c0, c1, c2, c3 of the regular stencil. With the six lattice directions
 * N0..N5 = (1,0) (0,1) (-1,1) (-1,0) (0,-1) (1,-1) counter-clockwise, an edge
 * along N_k has b0 = A + N_{k+1}, b1 = A + N_{k-1}, c0 = A + N_k + N_{k+1},
 * c1 = A + N_{k+1} - N_k, c2 = A + N_{k-1} - N_k, c3 = A + N_k + N_{k-1}.
 */
typedef struct {
    int dv[8], dw[8];
} bfly_offsets;

static const bfly_offsets bfly_off[3] = {
    {{0, 1, 0, 1, 1, -1, 0, 2}, {0, 0, 1, -1, 1, 1, -1, -1}},  /* along N0 */
    {{0, 0, -1, 1, -1, -1, 1, 1}, {0, 1, 1, 0, 2, 0, -1, 1}},  /* along N1 */
    {{0, -1, -1, 0, -2, 0, 1, -1}, {0, 1, 0, 1, 1, -1, 0, 2}}, /* along N2 */
};

/* Type and first endpoint A (level j-1) of the parent edge of odd point p of
 * level j; -1 if p is not odd. Fine (u, v, w) with w even: type 0, A =
 * ((u+1)/2, (v-1)/2, w/2); u even: type 2, A = (u/2, (v+1)/2, (w-1)/2);
 * v even: type 1, A = ((u+1)/2, v/2, (w-1)/2). */
static inline int odd_parent(srs_gp p, srs_gp *A)
{
    unsigned ou = p.u & 1, ov = p.v & 1, ow = p.w & 1;
    if (ou + ov + ow != 2) return -1;
    srs_gp a = {p.f, p.u, p.v, p.w};
    int type;
    if (!ow) { a.u++; a.v--; type = 0; }
    else if (!ou) { a.v++; a.w--; type = 2; }
    else { a.u++; a.w--; type = 1; }
    *A = srs_gp_coarsen(a);
    return type;
}

/* A + off[type][k] as a grid point of the same face (caller knows it is valid) */
static srs_gp lattice_step(srs_gp A, int type, int k)
{
    int dv = bfly_off[type].dv[k], dw = bfly_off[type].dw[k];
    srs_gp b = {A.f, (uint32_t)((int64_t)A.u - dv - dw), (uint32_t)((int64_t)A.v + dv),
                (uint32_t)((int64_t)A.w + dw)};
    return b;
}

/* Offset such that the interior point (v, w) of a patch with n segments has
 * id interior_start + row_off(n, v) + w. */
static inline uint64_t row_off(uint64_t n, uint64_t v)
{
    return (v - 1) * (2 * n - 2 - v) / 2 - 1;
}

/* The canonical order of a table's points when its second endpoint has the
 * smaller id: a0/a1, b0/b1 and the wings c0/c2, c1/c3 swap. */
static const int bfly_swap[8] = {1, 0, 3, 2, 6, 7, 4, 5};
static const int bfly_keep[8] = {0, 1, 2, 3, 4, 5, 6, 7};

int srs_butterfly_patch_points(const srs_basemesh *m, unsigned j, srs_gp odd, unsigned npt,
                               uint64_t *pt)
{
    srs_gp A;
    int type;
    if (!odd.u || !odd.v || !odd.w || (type = odd_parent(odd, &A)) < 0) return SRS_BFLY_PATCH_NONE;
    const bfly_offsets *o = &bfly_off[type];
    int64_t q[8][3];
    unsigned n = 4;
    /* the two faces of the parent edge lie in the closed patch; the stencil
     * is the patch's own where the endpoints are strictly inside (valence 6)
     * and the wings in the closed patch */
    for (unsigned k = 0; k < 4; k++) {
        q[k][0] = (int64_t)A.u - o->dv[k] - o->dw[k];
        q[k][1] = (int64_t)A.v + o->dv[k];
        q[k][2] = (int64_t)A.w + o->dw[k];
    }
    if (npt == 8 && q[0][0] > 0 && q[0][1] > 0 && q[0][2] > 0 && q[1][0] > 0 && q[1][1] > 0 &&
        q[1][2] > 0) {
        n = 8;
        for (unsigned k = 4; k < 8 && n == 8; k++) {
            q[k][0] = (int64_t)A.u - o->dv[k] - o->dw[k];
            q[k][1] = (int64_t)A.v + o->dv[k];
            q[k][2] = (int64_t)A.w + o->dw[k];
            if (q[k][0] < 0 || q[k][1] < 0 || q[k][2] < 0) n = 4;
        }
    }
    int full = n == 8;
    uint64_t id[8];
    /* interior points by row arithmetic (most of them), the others through
     * layout.h */
    uint64_t hm = (uint64_t)1 << (j - 1);
    uint64_t cin0 = m->nv + (uint64_t)m->ne * (hm - 1) + (uint64_t)odd.f * srs_interior_count(hm);
    for (unsigned k = 0; k < n; k++) {
        if (q[k][0] > 0 && q[k][1] > 0 && q[k][2] > 0) {
            id[k] = cin0 + row_off(hm, (uint64_t)q[k][1]) + (uint64_t)q[k][2];
        } else {
            srs_gp p = {odd.f, (uint32_t)q[k][0], (uint32_t)q[k][1], (uint32_t)q[k][2]};
            id[k] = srs_gp_id(m, j - 1, p);
        }
    }
    const int *ord = id[1] < id[0] ? bfly_swap : bfly_keep;
    for (unsigned k = 0; k < n; k++) pt[k] = id[ord[k]];
    return full ? SRS_BFLY_PATCH_FULL : SRS_BFLY_PATCH_EDGE;
}

typedef struct {
    uint64_t *id;
    double *w;
    unsigned n;
} bfly_list;

static void list_add(bfly_list *l, uint64_t id, double w)
{
    l->id[l->n] = id;
    l->w[l->n] = w;
    l->n++;
}

/* wing across (x, y) of face (x, y, z): the point, or x + y - z by symmetry */
static void list_wing(bfly_list *l, const srs_vref *c, uint64_t x, uint64_t y, uint64_t z, double w)
{
    if (c) {
        list_add(l, c->id, w);
    } else {
        list_add(l, x, w);
        list_add(l, y, w);
        list_add(l, z, -w);
    }
}

static void list_krule(bfly_list *l, const bfly_end *e, double *s, double scale)
{
    srs_butterfly_krule((unsigned)e->K, s);
    list_add(l, e->id, 0.75 * scale);
    for (int t = 0; t < e->K; t++)
        list_add(l, ring_at(e, t)->id, s[t] * scale);
}

int srs_butterfly_stencil(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                          srs_stencil *st)
{
    if (j == 0 || j > BFLY_MAX_J || odd.f >= m->nf) return SRS_E_ARG;
    if ((uint64_t)odd.u + odd.v + odd.w != (uint64_t)1 << j) return SRS_E_ARG;
    srs_gp A;
    int type = odd_parent(odd, &A);
    if (type < 0) return SRS_E_ARG;
    srs_gp B = lattice_step(A, type, 1);
    unsigned l = j - 1;
    uint64_t ida = srs_gp_id(m, l, A), idb = srs_gp_id(m, l, B);

    bfly_end ea = {ws->r0, 0, 0, 0, ida}, eb = {ws->r1, 0, 0, 0, idb};
    ea.K = srs_ring(m, l, A, idb, ws->r0, ws->cap, &ea.bd);
    eb.K = srs_ring(m, l, B, ida, ws->r1, ws->cap, &eb.bd);
    if (ea.K < 0 || eb.K < 0) return SRS_E_ARG;
    ea.i = ring_find(ea.r, ea.K, idb);
    eb.i = ring_find(eb.r, eb.K, ida);
    if (ea.i < 0 || eb.i < 0) return SRS_E_ARG;

    /* face (A, B, r[i+1]) exists iff ring_face(ea, 0); face (B, A, .) iff
     * ring_face(ea, -1) */
    int left = ring_face(&ea, 0), right = ring_face(&ea, -1);
    int boundary = !(left && right);
    const bfly_end *e0, *e1;
    if (boundary ? left : ida < idb) { e0 = &ea; e1 = &eb; }
    else { e0 = &eb; e1 = &ea; }
    /* both rings must agree on the faces of the edge */
    if (!ring_face(e0, 0) || !ring_face(e1, -1) || boundary != !ring_face(e0, -1))
        return SRS_E_ARG;

    bfly_list L = {ws->id, ws->w, 0};
    st->a0 = e0->id;
    st->a1 = e1->id;
    st->b0 = ring_at(e0, 1)->id;
    st->b1 = boundary ? UINT64_MAX : ring_at(e0, -1)->id;
    st->optimizable = 0;
    st->regular = 0;

    if (boundary) {
        /* the boundary neighbours of a boundary vertex are r[0] and r[K-1] */
        uint64_t p0 = e0->i == 0 ? e0->r[e0->K - 1].id : e0->r[0].id;
        uint64_t p1 = e1->i == 0 ? e1->r[e1->K - 1].id : e1->r[0].id;
        list_add(&L, st->a0, 9.0 / 16);
        list_add(&L, st->a1, 9.0 / 16);
        list_add(&L, p0, -1.0 / 16);
        list_add(&L, p1, -1.0 / 16);
    } else {
        int K0 = e0->K, K1 = e1->K, bd0 = e0->bd, bd1 = e1->bd;
        /* wings from the rings: around a0 (r[i] = a1) b0 = r[i+1], c1 = r[i+2],
         * b1 = r[i-1], c2 = r[i-2]; around a1 (r[i] = a0) c3 = r[i+2],
         * c0 = r[i-2]. A wing exists iff its face does. */
        const srs_vref *c0 = ring_face(e1, -2) ? ring_at(e1, -2) : NULL;
        const srs_vref *c1 = ring_face(e0, 1) ? ring_at(e0, 2) : NULL;
        const srs_vref *c2 = ring_face(e0, -2) ? ring_at(e0, -2) : NULL;
        const srs_vref *c3 = ring_face(e1, 1) ? ring_at(e1, 2) : NULL;
        int reg = (K0 == 6 && K1 == 6) || (bd0 && K1 == 6) || (bd1 && K0 == 6) || (bd0 && bd1);
        if (reg && c0 && c1 && c2 && c3) {
            const uint64_t pt[8] = {st->a0, st->a1, st->b0, st->b1,
                                    c0->id, c1->id, c2->id, c3->id};
            memcpy(st->pt, pt, sizeof pt);
            st->regular = 1;
            st->optimizable = !bd0 && !bd1;
        }
        if (st->optimizable) {
            /* weights come from the caller */
        } else if (reg) {
            uint64_t a0 = st->a0, a1 = st->a1, b0 = st->b0, b1 = st->b1;
            const double c = -1.0 / 16;
            list_add(&L, a0, 0.5);
            list_add(&L, a1, 0.5);
            list_add(&L, b0, 0.125);
            list_add(&L, b1, 0.125);
            list_wing(&L, c0, a1, b0, a0, c);
            list_wing(&L, c1, b0, a0, a1, c);
            list_wing(&L, c2, a0, b1, a1, c);
            list_wing(&L, c3, b1, a1, a0, c);
        } else {
            int c0k = !bd0 && K0 != 6, c1k = !bd1 && K1 != 6;
            double scale = c0k && c1k ? 0.5 : 1.0;
            if (c0k) list_krule(&L, e0, ws->s, scale);
            if (c1k) list_krule(&L, e1, ws->s, scale);
        }
    }
    st->n = L.n;
    st->id = ws->id;
    st->w = ws->w;
    return SRS_OK;
}

static inline void axpy3(double *o, double w, const double *p)
{
    o[0] += w * p[0];
    o[1] += w * p[1];
    o[2] += w * p[2];
}

void srs_butterfly_eval(const srs_stencil *st, const srs_bfly_weights *wt, const double *coarse,
                        double out[3])
{
    if (st->regular) {
        srs_bfly_eval8(coarse, st->pt, st->optimizable ? wt : &SRS_BFLY_CLASSICAL, out);
        return;
    }
    out[0] = out[1] = out[2] = 0;
    for (unsigned i = 0; i < st->n; i++)
        axpy3(out, st->w[i], coarse + 3 * st->id[i]);
}

/* ---- one level of subdivision ----------------------------------------- */

/* Flat layout constants of one face at fine level j (n segments) and coarse
 * level j-1 (m = n/2 segments). */
typedef struct {
    const srs_basemesh *m;
    unsigned j;
    uint32_t f;
    uint64_t n, hm;       /* fine and coarse segments */
    uint64_t fin0, cin0;  /* first interior id of face f, fine and coarse */
    const srs_bfly_weights *wt;
    const double *C;
    double *F;
    srs_bfly_ws *ws;
    const srs_ctx *ctx; /* for the resident-set reports of each row */
    int add;            /* odd points: F += P (srs_butterfly_merge) instead of F = P */
    int path;           /* SRS_FRAME_PATH_*: the rows' code path (available here) */
    const srs_rss_region *probe_fine; /* F's region, for the border points' writes */
} bfly_face;

static inline void copy3(double *d, const double *s)
{
    d[0] = s[0];
    d[1] = s[1];
    d[2] = s[2];
}

/* The regular prediction of odd point fid into F: stored, or added to the d
 * held there (d + P: the same bits as the P + d of a separate merge, as IEEE
 * addition is commutative). */
static inline void put_eval8(const bfly_face *c, const uint64_t pt[8], uint64_t fid)
{
    double *o = c->F + 3 * fid;
    if (!c->add) {
        srs_bfly_eval8(c->C, pt, c->wt, o);
        return;
    }
    double x[3];
    srs_bfly_eval8(c->C, pt, c->wt, x);
    o[0] += x[0], o[1] += x[1], o[2] += x[2];
}

/*
 * Flat id of the level-(j-1) lattice point with coordinates q[] (q[k] weighs
 * corner k of face f; they sum to m, at most one is negative). A point with
 * q[i] < 0 lies beyond the edge opposite corner i, i.e. half-edge 3f+k with
 * k = i+1 (mod 3); unfolding the two faces of that edge into one lattice, it
 * is the point of the opposite face g with weight -q[i] on g's apex and the
 * shared corners' weights reduced by -q[i]. Returns 0 where that does not
 * name a grid point (a boundary edge, or beyond g too).
 */
static int chart_id(const bfly_face *c, const int64_t q[3], uint64_t *id)
{
    const srs_basemesh *m = c->m;
    if (q[0] > 0 && q[1] > 0 && q[2] > 0) {
        /* most points of a border stencil are still inside the patch */
        *id = c->cin0 + row_off(c->hm, (uint64_t)q[1]) + (uint64_t)q[2];
        return 1;
    }
    int i = q[0] < 0 ? 0 : q[1] < 0 ? 1 : q[2] < 0 ? 2 : -1;
    if (i < 0) {
        srs_gp p = {c->f, (uint32_t)q[0], (uint32_t)q[1], (uint32_t)q[2]};
        *id = srs_gp_id(m, c->j - 1, p);
        return 1;
    }
    unsigned k = (unsigned)(i + 1) % 3, k1 = (k + 1) % 3;
    uint32_t o = m->he_opp[3 * c->f + k];
    if (o == SRS_NONE) return 0;
    /* o runs from corner k+1 of f (corner o%3 of g) to corner k (o%3 + 1) */
    int64_t d[3], t0 = q[k1] + q[i], t1 = q[k] + q[i];
    if (t0 < 0 || t1 < 0) return 0;
    unsigned g0 = o % 3;
    d[g0] = t0;
    d[(g0 + 1) % 3] = t1;
    d[(g0 + 2) % 3] = -q[i];
    srs_gp p = {o / 3, (uint32_t)d[0], (uint32_t)d[1], (uint32_t)d[2]};
    *id = srs_gp_id(m, c->j - 1, p);
    return 1;
}

/*
 * The odd point p of face f (fine id fid) whose stencil leaves the patch
 * interior. If neither endpoint of the parent edge is a corner and all eight
 * points are grid points of f or of a face across one of its edges, the
 * stencil is the regular, optimizable one on the unfolded lattice: both
 * endpoints are interior of valence 6 (an endpoint on a boundary base edge
 * always has a wing beyond the boundary, which chart_id refuses), and every
 * stencil face lies in the star of an endpoint, which one unfolding covers.
 * Then pt[] holds the eight points in face f's lattice order (bfly_off: not
 * canonical; the sum of srs_bfly_eval8 does not see the difference) and the
 * result is 1; otherwise 0 (near corners, near the boundary). The corner test
 * is a safeguard: the star of a corner never unfolds.
 */
static int unfolded_stencil(const bfly_face *c, srs_gp p, uint64_t pt[8])
{
    srs_gp A;
    int type = odd_parent(p, &A);
    if (type < 0) return 0;
    srs_gp B = lattice_step(A, type, 1);
    const uint32_t hm = (uint32_t)c->hm;
    if (A.u == hm || A.v == hm || A.w == hm || B.u == hm || B.v == hm || B.w == hm) return 0;
    const bfly_offsets *o = &bfly_off[type];
    for (int k = 0; k < 8; k++) {
        int64_t q[3] = {(int64_t)A.u - o->dv[k] - o->dw[k], (int64_t)A.v + o->dv[k],
                        (int64_t)A.w + o->dw[k]};
        if (!chart_id(c, q, &pt[k])) return 0;
    }
    return 1;
}

/* unfolded_stencil, else the generic ring-based stencil (0) */
static int border_stencil(bfly_face *c, srs_gp p, uint64_t pt[8], srs_stencil *st)
{
    const srs_rss_region *rg = c->ws->probe;
    if (unfolded_stencil(c, p, pt)) {
        for (int k = 0; rg && k < 8; k++) srs_rss_probe(rg, c->C + 3 * pt[k]);
        return 1;
    }
    int rc = srs_butterfly_stencil(c->m, c->j, p, c->ws, st);
    /* a stencil across a base edge reads rows of patches far apart */
    if (!rc && rg)
        for (unsigned k = 0; k < st->n; k++) srs_rss_probe(rg, c->C + 3 * st->id[k]);
    return rc ? -rc : 0;
}

static int predict_border(bfly_face *c, srs_gp p, uint64_t fid)
{
    uint64_t pt[8];
    srs_stencil st;
    srs_rss_probe(c->probe_fine, c->F + 3 * fid);
    int r = border_stencil(c, p, pt, &st);
    if (r < 0) return -r;
    if (r) {
        put_eval8(c, pt, fid);
    } else if (!c->add) {
        srs_butterfly_eval(&st, c->wt, c->C, c->F + 3 * fid);
    } else {
        double x[3], *o = c->F + 3 * fid;
        srs_butterfly_eval(&st, c->wt, c->C, x);
        o[0] += x[0], o[1] += x[1], o[2] += x[2];
    }
    return SRS_OK;
}

static void face_init(bfly_face *c, uint32_t f)
{
    const srs_basemesh *m = c->m;
    c->f = f;
    c->fin0 = m->nv + (uint64_t)m->ne * (c->n - 1) + (uint64_t)f * srs_interior_count(c->n);
    c->cin0 = m->nv + (uint64_t)m->ne * (c->hm - 1) + (uint64_t)f * srs_interior_count(c->hm);
}

/*
 * The stencil of odd point `odd` across a base edge on the unfolded lattice
 * (unfolded_stencil), in the canonical order of srs_butterfly_stencil: the
 * lattice order of face odd.f has a0 = A, b0 ccw of the edge; the canonical
 * one has a0 = the endpoint with the smaller id, so the points swap as a
 * patch's own do (bfly_swap), which keeps b0 counter-clockwise. 1 and pt[],
 * or 0 where the generic stencil decides. Saves the two rings of
 * srs_butterfly_stencil for most points near a base edge.
 */
static int unfolded_canonical(const srs_basemesh *m, unsigned j, srs_gp odd, uint64_t pt[8])
{
    if (j == 0 || j > BFLY_MAX_J || odd.f >= m->nf) return 0;
    if ((uint64_t)odd.u + odd.v + odd.w != (uint64_t)1 << j) return 0;
    bfly_face c = {m, j, 0, (uint64_t)1 << j, (uint64_t)1 << (j - 1), 0, 0, NULL, NULL, NULL, NULL, NULL, 0, 0, NULL};
    face_init(&c, odd.f);
    uint64_t q[8];
    if (!unfolded_stencil(&c, odd, q)) return 0;
    const int *ord = q[1] < q[0] ? bfly_swap : bfly_keep;
    for (int k = 0; k < 8; k++) pt[k] = q[ord[k]];
    return 1;
}

int srs_butterfly_parent_edge(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                              uint64_t out[4])
{
    if (srs_butterfly_patch_points(m, j, odd, 4, out) != SRS_BFLY_PATCH_NONE) return SRS_OK;
    uint64_t pt[8];
    if (unfolded_canonical(m, j, odd, pt)) {
        memcpy(out, pt, 4 * sizeof *out);
        return SRS_OK;
    }
    srs_stencil st;
    int rc = srs_butterfly_stencil(m, j, odd, ws, &st);
    if (rc) return rc;
    out[0] = st.a0, out[1] = st.a1, out[2] = st.b0, out[3] = st.b1;
    return SRS_OK;
}

int srs_butterfly_optimizable(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                              uint64_t pt[8])
{
    if (srs_butterfly_patch_points(m, j, odd, 8, pt) == SRS_BFLY_PATCH_FULL) return 1;
    if (unfolded_canonical(m, j, odd, pt)) return 1;
    srs_stencil st;
    int rc = srs_butterfly_stencil(m, j, odd, ws, &st);
    if (rc) return -rc;
    if (!st.optimizable) return 0;
    memcpy(pt, st.pt, sizeof st.pt);
    return 1;
}

int srs_butterfly_predict2(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                           const double *coarse, const srs_bfly_weights *w1,
                           const srs_bfly_weights *w2, double o1[3], double o2[3])
{
    if (j == 0 || j > BFLY_MAX_J || odd.f >= m->nf) return SRS_E_ARG;
    bfly_face c = {m, j, 0, (uint64_t)1 << j, (uint64_t)1 << (j - 1), 0, 0, w1, coarse, NULL, ws, NULL, 0, 0, NULL};
    face_init(&c, odd.f);
    uint64_t pt[8];
    srs_stencil st;
    int r = border_stencil(&c, odd, pt, &st);
    if (r < 0) return -r;
    if (r) {
        srs_bfly_eval8(coarse, pt, w1, o1);
        srs_bfly_eval8(coarse, pt, w2, o2);
    } else {
        srs_butterfly_eval(&st, w1, coarse, o1);
        srs_butterfly_eval(&st, w2, coarse, o2);
    }
    return SRS_OK;
}

/*
 * Odd interior points of fine row v of one type, by coarse column W of the
 * parent edge's first endpoint A = (Va, W): fine w = 2 W + wodd. Columns whose
 * eight points are all strictly inside the patch run the row-arithmetic loop;
 * the others go through predict_border.
 */
/* The columns W of first endpoints (Va, W) of one type whose eight stencil
 * points all have V >= 1, W >= 1, V + W <= hm - 1: [*lo, *hi], empty when
 * *lo > *hi. Returns 0 if row Va + dv of some point is below 1 (none can). */
static int fast_columns(const bfly_offsets *o, uint64_t Va, uint64_t hm, int64_t *lo, int64_t *hi)
{
    int ok = 1;
    *lo = 1, *hi = INT64_MAX;
    for (int k = 0; k < 8; k++) {
        int64_t V = (int64_t)Va + o->dv[k];
        if (V < 1) ok = 0;
        if (1 - o->dw[k] > *lo) *lo = 1 - o->dw[k];
        int64_t h = (int64_t)hm - 1 - V - o->dw[k];
        if (h < *hi) *hi = h;
    }
    if (!ok || *hi < *lo) *lo = 1, *hi = 0;
    return ok;
}

/* ---- the rows' regular stretch: srs_bfly_eval8 on consecutive columns ---- */

/* Point k of column W is row rb[k] + W of the coarse level, so the eight
 * points of consecutive columns are consecutive records, and their odd
 * points every other record of the fine row (F below points at the first).
 * The vector paths keep x, y and z of one prediction in the lanes of one
 * register and apply srs_bfly_eval8's operations in its order to each lane,
 * (a sa + b sb) + c sc with no contraction (-ffp-contract=off), so every
 * lane is the scalar result bitwise; the merge adds d + P as put_eval8. */
static void row_scalar(const bfly_face *c, const uint64_t rb[8], uint64_t W0, uint64_t W1, double *F)
{
    for (uint64_t W = W0; W <= W1; W++, F += 6) {
        uint64_t pt[8];
        for (int k = 0; k < 8; k++) pt[k] = rb[k] + W;
        if (!c->add) {
            srs_bfly_eval8(c->C, pt, c->wt, F);
        } else {
            double x[3];
            srs_bfly_eval8(c->C, pt, c->wt, x);
            F[0] += x[0], F[1] += x[1], F[2] += x[2];
        }
    }
}

#if defined(__x86_64__) && defined(__GNUC__)
#define BFLY_HAVE_SIMD 1
#include <immintrin.h>

/* x and y in one SSE2 register, z alone */
static void row_sse2(const bfly_face *c, const uint64_t rb[8], uint64_t W0, uint64_t W1, double *F)
{
    const double wa = c->wt->a, wb = c->wt->b, wc = c->wt->c;
    const __m128d a = _mm_set1_pd(wa), b = _mm_set1_pd(wb), cc = _mm_set1_pd(wc);
    const double *p[8];
    for (int k = 0; k < 8; k++) p[k] = c->C + 3 * (rb[k] + W0);
    for (uint64_t W = W0; W <= W1; W++, F += 6) {
        __m128d sa = _mm_add_pd(_mm_loadu_pd(p[0]), _mm_loadu_pd(p[1]));
        __m128d sb = _mm_add_pd(_mm_loadu_pd(p[2]), _mm_loadu_pd(p[3]));
        __m128d sc = _mm_add_pd(_mm_add_pd(_mm_loadu_pd(p[4]), _mm_loadu_pd(p[5])),
                                _mm_add_pd(_mm_loadu_pd(p[6]), _mm_loadu_pd(p[7])));
        __m128d r = _mm_add_pd(_mm_add_pd(_mm_mul_pd(a, sa), _mm_mul_pd(b, sb)), _mm_mul_pd(cc, sc));
        double za = p[0][2] + p[1][2], zb = p[2][2] + p[3][2];
        double zc = (p[4][2] + p[5][2]) + (p[6][2] + p[7][2]);
        double z = wa * za + wb * zb + wc * zc;
        if (c->add) {
            r = _mm_add_pd(_mm_loadu_pd(F), r);
            z = F[2] + z;
        }
        _mm_storeu_pd(F, r);
        F[2] = z;
        for (int k = 0; k < 8; k++) p[k] += 3;
    }
}

/* x, y, z in three lanes of one AVX2 register (masked: the fourth lane reads
 * and writes nothing) */
__attribute__((target("avx2"))) static void row_avx2(const bfly_face *c, const uint64_t rb[8],
                                                     uint64_t W0, uint64_t W1, double *F)
{
    const __m256i m = _mm256_set_epi64x(0, -1, -1, -1);
    const __m256d a = _mm256_set1_pd(c->wt->a), b = _mm256_set1_pd(c->wt->b),
                  cc = _mm256_set1_pd(c->wt->c);
    const double *p[8];
    for (int k = 0; k < 8; k++) p[k] = c->C + 3 * (rb[k] + W0);
    for (uint64_t W = W0; W <= W1; W++, F += 6) {
        __m256d sa = _mm256_add_pd(_mm256_maskload_pd(p[0], m), _mm256_maskload_pd(p[1], m));
        __m256d sb = _mm256_add_pd(_mm256_maskload_pd(p[2], m), _mm256_maskload_pd(p[3], m));
        __m256d sc = _mm256_add_pd(_mm256_add_pd(_mm256_maskload_pd(p[4], m), _mm256_maskload_pd(p[5], m)),
                                   _mm256_add_pd(_mm256_maskload_pd(p[6], m), _mm256_maskload_pd(p[7], m)));
        __m256d r = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a, sa), _mm256_mul_pd(b, sb)),
                                  _mm256_mul_pd(cc, sc));
        if (c->add) r = _mm256_add_pd(_mm256_maskload_pd(F, m), r);
        _mm256_maskstore_pd(F, m, r);
        for (int k = 0; k < 8; k++) p[k] += 3;
    }
}
#endif

static void row_fast(const bfly_face *c, const uint64_t rb[8], uint64_t W0, uint64_t W1, double *F)
{
#ifdef BFLY_HAVE_SIMD
    if (c->path == SRS_FRAME_PATH_AVX2) {
        row_avx2(c, rb, W0, W1, F);
        return;
    }
    if (c->path == SRS_FRAME_PATH_SSE2) {
        row_sse2(c, rb, W0, W1, F);
        return;
    }
#endif
    row_scalar(c, rb, W0, W1, F);
}

static int odd_row(bfly_face *c, uint64_t v, int type, uint64_t Va, uint64_t Wlo, uint64_t Whi,
                   unsigned wodd)
{
    const bfly_offsets *o = &bfly_off[type];
    const uint64_t hm = c->hm;
    int64_t flo, fhi;
    fast_columns(o, Va, hm, &flo, &fhi);
    if (flo < (int64_t)Wlo) flo = (int64_t)Wlo;
    if (fhi > (int64_t)Whi) fhi = (int64_t)Whi;

    uint64_t frow = c->fin0 + row_off(c->n, v);
    uint64_t rb[8];
    if (flo <= fhi)
        for (int k = 0; k < 8; k++)
            rb[k] = c->cin0 + row_off(hm, Va + (uint64_t)(int64_t)o->dv[k]) +
                    (uint64_t)(int64_t)o->dw[k];
    for (uint64_t W = Wlo; W <= Whi; W++) {
        uint64_t w = 2 * W + wodd;
        uint64_t fid = frow + w;
        if ((int64_t)W >= flo && (int64_t)W <= fhi) {
            /* the whole regular stretch at once */
            row_fast(c, rb, W, (uint64_t)fhi, c->F + 3 * fid);
            W = (uint64_t)fhi;
        } else {
            srs_gp p = {c->f, (uint32_t)(c->n - v - w), (uint32_t)v, (uint32_t)w};
            int rc = predict_border(c, p, fid);
            if (rc) return rc;
        }
    }
    return SRS_OK;
}

static int face_interior(bfly_face *c)
{
    const uint64_t n = c->n, hm = c->hm;
    for (uint64_t v = 1; v + 2 <= n; v++) {
        uint64_t wmax = n - 1 - v; /* fine w in [1, wmax] */
        int rc;
        srs_rss_touch(c->ctx, wmax * 48); /* a fine row and half a coarse one, both ways */
        if (v & 1) {
            /* w even: type 0, A = ((v-1)/2, w/2); w odd: type 2, A = ((v+1)/2, (w-1)/2) */
            uint64_t Va0 = (v - 1) / 2, Va2 = (v + 1) / 2;
            if (wmax >= 2 && (rc = odd_row(c, v, 0, Va0, 1, wmax / 2, 0))) return rc;
            if ((rc = odd_row(c, v, 2, Va2, 0, (wmax - 1) / 2, 1))) return rc;
        } else {
            /* w odd: type 1, A = (v/2, (w-1)/2); w even: an even point */
            if ((rc = odd_row(c, v, 1, v / 2, 0, (wmax - 1) / 2, 1))) return rc;
            uint64_t frow = c->fin0 + row_off(n, v), crow = c->cin0 + row_off(hm, v / 2);
            for (uint64_t w = 2; w <= wmax; w += 2)
                copy3(c->F + 3 * (frow + w), c->C + 3 * (crow + w / 2));
        }
    }
    return SRS_OK;
}

/* the grid point at parameter t from the start of half-edge 3f+k */
static srs_gp edge_gp(uint32_t f, unsigned k, uint64_t n, uint64_t t)
{
    srs_gp p = {f, 0, 0, 0};
    if (k == 0) { p.u = (uint32_t)(n - t); p.v = (uint32_t)t; }
    else if (k == 1) { p.v = (uint32_t)(n - t); p.w = (uint32_t)t; }
    else { p.w = (uint32_t)(n - t); p.u = (uint32_t)t; }
    return p;
}

static int face_edges(bfly_face *c)
{
    const srs_basemesh *m = c->m;
    const uint32_t f = c->f;
    const uint64_t n = c->n, hm = c->hm;
    for (unsigned k = 0; k < 3; k++) {
        uint32_t h = 3 * f + k;
        if (!srs_he_is_canonical(m, h)) continue;
        uint64_t e = m->he_edge[h];
        uint64_t fb = m->nv + e * (n - 1), cb = m->nv + e * (hm - 1);
        for (uint64_t s = 1; s < n; s++) {
            if (s % 2 == 0) {
                copy3(c->F + 3 * (fb + s - 1), c->C + 3 * (cb + s / 2 - 1));
            } else {
                int rc = predict_border(c, edge_gp(f, k, n, s), fb + s - 1);
                if (rc) return rc;
            }
        }
    }
    for (unsigned k = 0; k < 3; k++) {
        uint32_t b = m->fv[3 * f + k];
        if (m->v_he[b] / 3 == f) copy3(c->F + 3 * (uint64_t)b, c->C + 3 * (uint64_t)b);
    }
    return SRS_OK;
}

static int subdivide(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *wt,
                     const double *coarse, double *fine, uint32_t face_begin, uint32_t face_end,
                     int add, int path)
{
    int paths = srs_frame_batch_paths();
    while (path > SRS_FRAME_PATH_SCALAR && !(paths & (1 << path))) path--;
    if (j == 0 || j > BFLY_MAX_J || j > ctx->limits.max_levels)
        return srs_fail(ctx, SRS_E_ARG, "butterfly: level %u out of range 1..%u", j,
                        ctx->limits.max_levels < BFLY_MAX_J ? ctx->limits.max_levels
                                                                  : BFLY_MAX_J);
    if (face_begin > face_end || face_end > m->nf)
        return srs_fail(ctx, SRS_E_ARG, "butterfly: face range [%u, %u) outside [0, %u)",
                        face_begin, face_end, m->nf);
    srs_bfly_ws *ws = srs_bfly_ws_create(ctx, m);
    if (!ws) return srs_fail_keep(ctx, SRS_E_NOMEM, "butterfly: out of memory for the workspace");
    srs_bfly_ws_watch(ws, srs_rss_region_of(ctx, coarse));
    bfly_face c = {m, j, 0, (uint64_t)1 << j, (uint64_t)1 << (j - 1), 0, 0, wt, coarse, fine, ws, ctx, add, path,
                   srs_rss_region_of(ctx, fine)};
    int rc = SRS_OK;
    for (uint32_t f = face_begin; f < face_end && !rc; f++) {
        face_init(&c, f);
        rc = face_interior(&c);
        if (!rc) rc = face_edges(&c);
        if (rc) rc = srs_fail(ctx, rc, "butterfly: no stencil for an odd vertex of face %u, level %u",
                              f, j);
    }
    srs_bfly_ws_free(ctx, ws);
    return rc;
}

int srs_butterfly_subdivide(srs_ctx *ctx, const srs_basemesh *m, unsigned j,
                            const srs_bfly_weights *wt, const double *coarse, double *fine,
                            uint32_t face_begin, uint32_t face_end)
{
    return subdivide(ctx, m, j, wt, coarse, fine, face_begin, face_end, 0, SRS_FRAME_PATH_AVX2);
}

int srs_butterfly_subdivide_on(srs_ctx *ctx, int path, int merge, const srs_basemesh *m,
                               unsigned j, const srs_bfly_weights *wt, const double *coarse,
                               double *fine, uint32_t face_begin, uint32_t face_end)
{
    return subdivide(ctx, m, j, wt, coarse, fine, face_begin, face_end, merge != 0, path);
}

int srs_butterfly_merge(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *wt,
                        const double *coarse, double *fine, uint32_t face_begin, uint32_t face_end)
{
    return subdivide(ctx, m, j, wt, coarse, fine, face_begin, face_end, 1, SRS_FRAME_PATH_AVX2);
}

/* ---- the odd vertices of one patch in file order ---------------------------- */

/* Canonical order of the table's points per type, for points strictly
 * inside the patch (srs_butterfly_patch_points compares the ids instead):
 * for types 0 and 1 the table's first endpoint A has the smaller interior id
 * (a larger V or, on one row, a larger W has the larger id); along N2 it is
 * the other one. */
static const int *const bfly_canon[3] = {bfly_keep, bfly_keep, bfly_swap};

void srs_odd_iter_init(srs_odd_iter *it, const srs_basemesh *m, unsigned j, uint32_t f,
                       int stencils)
{
    srs_porder_init(&it->edges, m, j, f);
    it->n = (uint64_t)1 << j;
    it->hm = it->n / 2;
    it->edges_left = (uint64_t)it->edges.n_edges * it->hm;
    it->m = m;
    it->j = j;
    it->stencils = stencils;
    it->f = f;
    it->fin0 = m->nv + (uint64_t)m->ne * (it->n - 1) + (uint64_t)f * srs_interior_count(it->n);
    it->cin0 = m->nv + (uint64_t)m->ne * (it->hm - 1) + (uint64_t)f * srs_interior_count(it->hm);
    it->v = 1;
    it->w = 1;
    it->row_v = 0;
}

/* The columns W of first endpoints (Va, W) of one type whose eight points
 * all have V >= 1, W >= 1, V + W <= hm - 1 (odd_row's fast range), and the
 * coarse row bases of those points. */
static void iter_type(srs_odd_iter *it, int slot, int type, uint64_t Va)
{
    const bfly_offsets *o = &bfly_off[type];
    int64_t lo, hi;
    int ok = fast_columns(o, Va, it->hm, &lo, &hi);
    it->wlo[slot] = lo;
    it->whi[slot] = hi;
    it->type[slot] = type;
    if (ok)
        for (int k = 0; k < 8; k++) {
            int c = bfly_canon[type][k];
            it->rb[slot][k] = it->cin0 + row_off(it->hm, Va + (uint64_t)(int64_t)o->dv[c]) +
                              (uint64_t)(int64_t)o->dw[c];
        }
}

/* Tables of fine row v: odd rows hold type 0 at even w (A = ((v-1)/2, w/2))
 * and type 2 at odd w (A = ((v+1)/2, (w-1)/2)); even rows type 1 at odd w
 * (A = (v/2, (w-1)/2)), as face_interior. */
static void iter_row(srs_odd_iter *it)
{
    uint64_t v = it->v;
    it->row_v = v;
    it->frow = it->fin0 + row_off(it->n, v);
    if (!it->stencils) return;
    if (v & 1) {
        iter_type(it, 0, 0, (v - 1) / 2);
        iter_type(it, 1, 2, (v + 1) / 2);
    } else {
        it->wlo[0] = 1, it->whi[0] = 0, it->type[0] = -1;
        iter_type(it, 1, 1, v / 2);
    }
}

size_t srs_odd_iter_next(srs_odd_iter *it, srs_odd_rec *out, size_t cap)
{
    size_t k = 0;
    if (it->edges_left) {
        size_t want = cap < it->edges_left ? cap : (size_t)it->edges_left;
        srs_gp gp[64];
        while (k < want) {
            size_t got = srs_porder_next(&it->edges, gp, want - k < 64 ? want - k : 64);
            for (size_t i = 0; i < got; i++, k++) {
                out[k].gp = gp[i];
                out[k].id = srs_gp_id(it->m, it->j, gp[i]);
                out[k].fast = 0;
            }
            if (!got) break; /* cannot happen: edges_left counts them */
        }
        it->edges_left -= k;
        if (k == cap) return k;
    }
    const uint64_t n = it->n;
    while (k < cap && it->v + 2 <= n) {
        uint64_t v = it->v, w = it->w, wmax = n - 1 - v;
        if (w > wmax) {
            it->v++;
            it->w = 1;
            continue;
        }
        if (it->row_v != v) iter_row(it);
        /* even rows hold only odd w; odd rows every w */
        uint64_t step = v & 1 ? 1 : 2;
        if (!(v & 1) && !(w & 1)) w++;
        for (; w <= wmax && k < cap; w += step, k++) {
            srs_odd_rec *r = &out[k];
            r->gp.f = it->f;
            r->gp.u = (uint32_t)(n - v - w);
            r->gp.v = (uint32_t)v;
            r->gp.w = (uint32_t)w;
            r->id = it->frow + w;
            r->fast = 0;
            if (!it->stencils) continue;
            int slot = (int)(w & 1);
            int64_t W = (int64_t)(w >> 1); /* w/2 (type 0) or (w-1)/2 (types 1, 2) */
            if (W >= it->wlo[slot] && W <= it->whi[slot]) {
                r->fast = 1;
                for (int q = 0; q < 8; q++) r->pt[q] = it->rb[slot][q] + (uint64_t)W;
            }
        }
        it->w = w;
    }
    return k;
}
