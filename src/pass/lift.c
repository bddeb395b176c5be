/*
 * lift.c -- one level of the lifted Butterfly transform (see lift.h).
 *
 * Every step is a pass over the base faces; a face handles the vertices it
 * owns (butterfly.h): its interior grid points, the points of the base edges
 * whose canonical half-edge it holds, and the base vertices b with v_he[b] in
 * it. Hot loops work on patch interiors with row arithmetic on the flat
 * layout; only points on base edges and corners go through patch.c.
 */
#include "pass/lift.h"

#include "pass/level_io.h"
#include "pass/ranks.h"
#include "stencil/frame.h"
#include "mesh/patchorder.h"
#include "core/residency.h"

#include <math.h>
#include <string.h>

/* ---- parameters --------------------------------------------------------- */

srs_lift_params srs_lift_classical(void)
{
    srs_lift_params p;
    p.scheme = SRS_SCHEME_CLASSICAL;
    p.alpha_n = SRS_BFLY_CLASSICAL;
    p.alpha_t = SRS_BFLY_CLASSICAL;
    p.gamma = 0.75;
    return p;
}

void srs_lift_params_pack(const srs_lift_params *p, double out[SRS_LIFT_NPARAMS])
{
    out[0] = p->scheme;
    out[1] = p->alpha_n.a;
    out[2] = p->alpha_n.b;
    out[3] = p->alpha_n.c;
    out[4] = p->alpha_t.a;
    out[5] = p->alpha_t.b;
    out[6] = p->alpha_t.c;
    out[7] = p->gamma;
}

static int same_weights(const srs_bfly_weights *x, const srs_bfly_weights *y)
{
    return x->a == y->a && x->b == y->b && x->c == y->c;
}

int srs_lift_params_unpack(srs_ctx *ctx, unsigned level, const double *in, unsigned n,
                           srs_lift_params *p)
{
    if (n < SRS_LIFT_NPARAMS)
        return srs_fail(ctx, SRS_E_FORMAT, "level %u: %u scheme parameters, %d expected", level, n,
                        SRS_LIFT_NPARAMS);
    for (unsigned i = 0; i < SRS_LIFT_NPARAMS; i++)
        if (!isfinite(in[i]))
            return srs_fail(ctx, SRS_E_FORMAT, "level %u: scheme parameter %u is not finite",
                            level, i);
    if (in[0] != SRS_SCHEME_CLASSICAL && in[0] != SRS_SCHEME_OPTIMIZED)
        return srs_fail(ctx, SRS_E_FORMAT, "level %u: unknown scheme id %g", level, in[0]);
    p->scheme = (int)in[0];
    p->alpha_n = (srs_bfly_weights){in[1], in[2], in[3]};
    p->alpha_t = (srs_bfly_weights){in[4], in[5], in[6]};
    p->gamma = in[7];
    srs_lift_params c = srs_lift_classical();
    if (p->scheme == SRS_SCHEME_CLASSICAL &&
        (!same_weights(&p->alpha_n, &c.alpha_n) || !same_weights(&p->alpha_t, &c.alpha_t) ||
         p->gamma != c.gamma))
        return srs_fail(ctx, SRS_E_FORMAT,
                        "level %u: classical scheme with non-classical weights", level);
    return SRS_OK;
}

int srs_lift_plain(const srs_lift_params *p)
{
    return same_weights(&p->alpha_n, &p->alpha_t);
}

/* ---- flat-layout arithmetic of one level -------------------------------- */

typedef struct {
    const srs_basemesh *m;
    unsigned l;
    uint32_t n;    /* segments per base edge */
    uint64_t int0; /* first interior id */
    uint64_t icnt; /* interior points per patch */
} lvl;

static lvl lvl_make(const srs_basemesh *m, unsigned l)
{
    lvl L;
    L.m = m;
    L.l = l;
    L.n = (uint32_t)1 << l;
    L.int0 = m->nv + (uint64_t)m->ne * (L.n - 1);
    L.icnt = srs_interior_count(L.n);
    return L;
}

static inline uint64_t lvl_edge_id(const lvl *L, uint32_t e, uint32_t s)
{
    return L->m->nv + (uint64_t)e * (L->n - 1) + (s - 1);
}

/* id of interior point (v, w) of face f is row(f, v) + w */
static inline uint64_t lvl_row(const lvl *L, uint32_t f, uint32_t v)
{
    return L->int0 + (uint64_t)f * L->icnt + (uint64_t)(v - 1) * (2 * (uint64_t)L->n - 2 - v) / 2 -
           1;
}

static inline void add3(double *s, const double *x)
{
    s[0] += x[0];
    s[1] += x[1];
    s[2] += x[2];
}

static inline double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void copy3(double *d, const double *s)
{
    d[0] = s[0];
    d[1] = s[1];
    d[2] = s[2];
}

static inline int owns_vertex(const srs_basemesh *m, uint32_t h)
{
    return m->v_he[m->fv[h]] == h;
}

unsigned srs_face_owned(const srs_basemesh *m, unsigned l, uint32_t f, uint64_t lo[7],
                        uint64_t hi[7])
{
    lvl L = lvl_make(m, l);
    unsigned n = 0;
    for (uint32_t k = 0; k < 3; k++)
        if (owns_vertex(m, 3 * f + k)) lo[n] = m->fv[3 * f + k], hi[n] = lo[n] + 1, n++;
    for (uint32_t k = 0; k < 3 && L.n > 1; k++)
        if (srs_he_is_canonical(m, 3 * f + k)) {
            lo[n] = lvl_edge_id(&L, m->he_edge[3 * f + k], 1);
            hi[n] = lo[n] + L.n - 1;
            n++;
        }
    if (L.icnt) lo[n] = L.int0 + (uint64_t)f * L.icnt, hi[n] = lo[n] + L.icnt, n++;
    return n;
}

typedef struct {
    const srs_basemesh *m;
    unsigned j;
    const srs_lift_params *p;
    const srs_bfly_weights *an;
    const double *src;
    double *dst;
    const srs_lift_bufs *b;
    double gamma;
    int inverse;
    int op;       /* odd_pass's op after a subdivision */
    srs_lift_stats *st;
} step_arg;

static int check_level(srs_ctx *ctx, unsigned j)
{
    if (j < 1 || j > SRS_MAX_LEVELS || j > ctx->limits.max_levels)
        return srs_fail(ctx, SRS_E_ARG, "lift: level %u out of range", j);
    return SRS_OK;
}

/* ---- file order of the odd vertices ----------------------------------- */

#define PORDER_CHUNK 128 /* records per batch: about 30 KiB of stack per task */

/* Over the odd vertices of faces [f0, f1) in file order: x[3 id] and the
 * coefficient record y (both xyz) get y = x (op 0), x = y - x (op 1), or
 * x += y (op 2). */
static void odd_pass(const srs_ctx *ctx, const srs_basemesh *m, unsigned j, uint32_t f0,
                     uint32_t f1, double *x, double *y, int op)
{
    srs_odd_rec r[PORDER_CHUNK];
    for (uint32_t f = f0; f < f1; f++) {
        double *rec = y + 3 * srs_patch_level_start(m, j, f);
        srs_odd_iter it;
        size_t got;
        srs_odd_iter_init(&it, m, j, f, 0);
        while ((got = srs_odd_iter_next(&it, r, PORDER_CHUNK)) > 0 &&
               (srs_rss_touch(ctx, got * 48), 1))
            for (size_t i = 0; i < got; i++, rec += 3) {
                double *q = x + 3 * r[i].id;
                if (op == 0) copy3(rec, q);
                else if (op == 1) q[0] = rec[0] - q[0], q[1] = rec[1] - q[1], q[2] = rec[2] - q[2];
                else q[0] += rec[0], q[1] += rec[1], q[2] += rec[2];
            }
    }
}

uint64_t srs_odd_batch_bytes(const srs_odd_rec *r, size_t got)
{
    uint64_t b = 0;
    for (size_t q = 0; q < got; q++) b += r[q].fast ? 8 * 24 : 0;
    return b;
}

void srs_probe_ids(const srs_rss_region *rg, const double *X, const uint64_t *ids, unsigned n)
{
    for (unsigned k = 0; rg && k < n; k++) srs_rss_probe(rg, X + 3 * ids[k]);
}

/* ---- split: E = the even vertices of M^j, O in file order ---------------- */

static int split_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const step_arg *a = arg;
    const srs_basemesh *m = a->m;
    lvl F = lvl_make(m, a->j), C = lvl_make(m, a->j - 1);
    const double *fine = a->src;
    double *coarse = a->dst;
    if (a->b->coef) odd_pass(ctx, m, a->j, f0, f1, (double *)fine, a->b->coef, 0);
    if (!coarse) return SRS_OK;
    for (uint32_t f = f0; f < f1; f++) {
        for (uint32_t k = 0; k < 3; k++) {
            uint32_t h = 3 * f + k;
            if (owns_vertex(m, h)) copy3(coarse + 3 * (size_t)m->fv[h], fine + 3 * (size_t)m->fv[h]);
            if (!srs_he_is_canonical(m, h)) continue;
            uint32_t e = m->he_edge[h];
            for (uint32_t s = 1; s < C.n; s++)
                copy3(coarse + 3 * lvl_edge_id(&C, e, s), fine + 3 * lvl_edge_id(&F, e, 2 * s));
        }
        for (uint32_t v = 1; v + 2 <= C.n; v++) {
            uint64_t rc = lvl_row(&C, f, v), rf = lvl_row(&F, f, 2 * v);
            srs_rss_touch(ctx, (uint64_t)(C.n - v) * 72); /* a coarse row, two fine ones */
            for (uint32_t w = 1; v + w < C.n; w++) copy3(coarse + 3 * (rc + w), fine + 3 * (rf + 2 * w));
        }
    }
    return SRS_OK;
}

int srs_lift_split(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *fine,
                   double *coarse, double *coef)
{
    int rc = check_level(ctx, j);
    if (rc) return rc;
    srs_lift_bufs b = {.coef = coef};
    step_arg a = {.m = m, .j = j, .src = fine, .dst = coarse, .b = &b};
    rc = srs_parallel_faces(ctx, m->nf, split_task, &a);
    return coarse ? srs_ranks_halo(ctx, m, j - 1, coarse, rc) : srs_ranks_agree(ctx, rc);
}

/* ---- predict: d = O - P(E); merge: O = d + P(E) --------------------------- */

/* fine = P(coarse), then odd_pass op with coef: 1 (predict) or 2 (merge). */
static int subdivide_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const step_arg *a = arg;
    if (!a->b->coef) /* merge with d in fine's odd ids already */
        return srs_butterfly_merge(ctx, a->m, a->j, a->an, a->b->coarse, a->b->fine, f0, f1);
    int rc = srs_butterfly_subdivide(ctx, a->m, a->j, a->an, a->b->coarse, a->b->fine, f0, f1);
    if (!rc) odd_pass(ctx, a->m, a->j, f0, f1, a->b->fine, a->b->coef, a->op);
    return rc;
}

static int subdivide_step(srs_ctx *ctx, const srs_basemesh *m, unsigned j,
                          const srs_bfly_weights *an, const double *coarse, const double *coef,
                          double *fine, int op)
{
    int rc = check_level(ctx, j);
    if (rc) return rc;
    srs_lift_bufs b = {.fine = fine, .coarse = (double *)coarse, .coef = (double *)coef};
    step_arg a = {.m = m, .j = j, .an = an, .b = &b, .op = op};
    rc = srs_parallel_faces(ctx, m->nf, subdivide_task, &a);
    return srs_ranks_halo(ctx, m, j, fine, rc);
}

int srs_lift_predict(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *an,
                     const double *coarse, const double *coef, double *fine)
{
    return subdivide_step(ctx, m, j, an, coarse, coef, fine, 1);
}

int srs_lift_merge(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *an,
                   const double *coarse, const double *coef, double *fine)
{
    return subdivide_step(ctx, m, j, an, coarse, coef, fine, 2);
}

/* ---- update: gather of d at the even vertices ----------------------------- */

static inline void apply_update(double *x, const double *sum, unsigned K, double gamma, int inverse)
{
    double g = gamma / K;
    if (inverse)
        for (int c = 0; c < 3; c++) x[c] = 0.5 * x[c] - g * sum[c];
    else
        for (int c = 0; c < 3; c++) x[c] = 2.0 * (x[c] + g * sum[c]);
}

/* Gather around an even vertex near a patch border, given as a level-j point
 * of its owner face (a fixed representation: a fixed summation order). */
static int gather_ring(srs_ctx *ctx, const step_arg *a, const srs_rss_region **rg,
                       srs_gp p, uint64_t id, srs_vref *ring, unsigned cap)
{
    int bnd;
    int K = srs_ring(a->m, a->j, p, UINT64_MAX, ring, cap, &bnd);
    if (K <= 0)
        return srs_fail(ctx, SRS_E_ARG, "lift: no ring at vertex %llu of level %u",
                        (unsigned long long)id, a->j - 1);
    /* a ring across a base edge reads rows of patches far apart */
    srs_rss_probe(rg[1], a->dst + 3 * id);
    for (int i = 0; i < K; i++) srs_rss_probe(rg[0], a->src + 3 * ring[i].id);
    double s[3] = {0, 0, 0};
    for (int i = 0; i < K; i++) add3(s, a->src + 3 * ring[i].id);
    apply_update(a->dst + 3 * id, s, (unsigned)K, a->gamma, a->inverse);
    return SRS_OK;
}

static int update_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const step_arg *a = arg;
    const srs_basemesh *m = a->m;
    const double *d = a->src;
    lvl F = lvl_make(m, a->j), C = lvl_make(m, a->j - 1);
    unsigned cap = m->max_valence > 6 ? m->max_valence : 6;
    srs_vref *ring = srs_malloc(ctx, cap * sizeof *ring);
    if (!ring) return SRS_E_NOMEM;
    const srs_rss_region *rg[2] = {srs_rss_region_of(ctx, a->src), srs_rss_region_of(ctx, a->dst)};
    int rc = SRS_OK;
    for (uint32_t f = f0; f < f1 && !rc; f++) {
        for (uint32_t k = 0; k < 3 && !rc; k++) {
            uint32_t h = 3 * f + k;
            if (owns_vertex(m, h)) {
                uint32_t c[3] = {0, 0, 0};
                c[k] = F.n;
                srs_gp p = {f, c[0], c[1], c[2]};
                rc = gather_ring(ctx, a, rg, p, m->fv[h], ring, cap);
            }
            if (!srs_he_is_canonical(m, h)) continue;
            uint32_t e = m->he_edge[h];
            for (uint32_t s = 1; s < C.n && !rc; s++)
                rc = gather_ring(ctx, a, rg, srs_gp_on_edge(f, F.n, k, 2 * s),
                                 lvl_edge_id(&C, e, s), ring, cap);
        }
        /* interior evens: the six odd neighbours are interior points of the
         * level-j patch, summed in patch.c's counter-clockwise step order */
        for (uint32_t V = 1; V + 2 <= C.n; V++) {
            uint32_t v = 2 * V;
            uint64_t r0 = lvl_row(&F, f, v), rm = lvl_row(&F, f, v - 1), rp = lvl_row(&F, f, v + 1);
            uint64_t rc0 = lvl_row(&C, f, V);
            srs_rss_touch(ctx, (uint64_t)(C.n - V) * 96); /* three fine rows, a coarse one */
            for (uint32_t W = 1; V + W < C.n; W++) {
                uint32_t w = 2 * W;
                double s[3];
                const double *q0 = d + 3 * (rp + w), *q1 = d + 3 * (r0 + w + 1),
                             *q2 = d + 3 * (rm + w + 1), *q3 = d + 3 * (rm + w),
                             *q4 = d + 3 * (r0 + w - 1), *q5 = d + 3 * (rp + w - 1);
                for (int c = 0; c < 3; c++) s[c] = q0[c] + q1[c] + q2[c] + q3[c] + q4[c] + q5[c];
                apply_update(a->dst + 3 * (rc0 + W), s, 6, a->gamma, a->inverse);
            }
        }
    }
    srs_free(ctx, ring);
    return rc;
}

int srs_lift_update(srs_ctx *ctx, const srs_basemesh *m, unsigned j, double gamma, int inverse,
                    const double *fine, double *coarse)
{
    int rc = check_level(ctx, j);
    if (rc) return rc;
    step_arg a = {.m = m, .j = j, .src = fine, .dst = coarse, .gamma = gamma, .inverse = inverse};
    rc = srs_parallel_faces(ctx, m->nf, update_task, &a);
    return srs_ranks_halo(ctx, m, j - 1, coarse, rc);
}

/* ---- frames: coefficients <-> details ----------------------------------- */

static void to_coef(const srs_frame *fr, const double *d, const double *D, double *c)
{
    double t[3] = {d[0] - D[0], d[1] - D[1], d[2] - D[2]};
    c[0] = dot3(fr->t1, t);
    c[1] = dot3(fr->t2, t);
    c[2] = dot3(fr->n, d);
}

static void from_coef(const srs_frame *fr, const double *c, const double *D, double *d)
{
    double k1 = c[0] + dot3(fr->t1, D), k2 = c[1] + dot3(fr->t2, D);
    for (int i = 0; i < 3; i++) d[i] = k1 * fr->t1[i] + k2 * fr->t2[i] + c[2] * fr->n[i];
}

/*
 * The correction D = (P_at(M) - P_an(M)) / 2 of one odd vertex, each
 * prediction evaluated exactly as srs_butterfly_subdivide would (the same
 * stencil, the same formula), so D is bitwise what a difference of two
 * subdivided arrays gives, without computing and storing them. Non-
 * optimizable stencils take classical weights in both: D = 0.
 */
static int correction(const srs_basemesh *m, unsigned j, const double *M, const srs_lift_params *p,
                      const srs_odd_rec *r, srs_bfly_ws *ws, double D[3])
{
    double xt[3], xn[3];
    if (r->fast) {
        srs_bfly_eval8(M, r->pt, &p->alpha_t, xt);
        srs_bfly_eval8(M, r->pt, &p->alpha_n, xn);
    } else {
        int rc = srs_butterfly_predict2(m, j, r->gp, ws, M, &p->alpha_t, &p->alpha_n, xt, xn);
        if (rc) return rc;
    }
    for (int k = 0; k < 3; k++) D[k] = 0.5 * (xt[k] - xn[k]);
    return SRS_OK;
}

static int frames_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const step_arg *a = arg;
    const srs_basemesh *m = a->m;
    const srs_lift_bufs *b = a->b;
    const double *M = b->coarse;
    int plain = srs_lift_plain(a->p), rc = SRS_OK;
    srs_cursor *cur = NULL; /* c from b->coef_in (inverse without coef) */
    double cin[PORDER_CHUNK][3];
    if (!b->coef && (rc = srs_cursor_open(ctx, b->coef_in, &cur))) return rc;
    srs_bfly_ws *ws = srs_bfly_ws_create(ctx, m);
    if (!ws) {
        srs_cursor_free(cur);
        return SRS_E_NOMEM;
    }
    /* border records read stencils across base edges: probed (residency.h) */
    const srs_rss_region *rm = srs_rss_region_of(ctx, M), *rf = srs_rss_region_of(ctx, b->fine);
    srs_bfly_ws_watch(ws, rm);
    srs_odd_rec r[PORDER_CHUNK];
    uint64_t pe[PORDER_CHUNK][4];
    double D[PORDER_CHUNK][3];
    srs_frame fr[PORDER_CHUNK];
    int code[PORDER_CHUNK];
    uint64_t fallback[4] = {0, 0, 0, 0}, odd = 0;
    for (uint32_t f = f0; f < f1 && !rc; f++) {
        uint64_t pos = srs_patch_level_start(m, a->j, f);
        double *coef = cur ? NULL : b->coef + 3 * pos;
        srs_odd_iter it;
        size_t got;
        srs_odd_iter_init(&it, m, a->j, f, 1);
        while (!rc && (got = srs_odd_iter_next(&it, r, PORDER_CHUNK)) > 0) {
            /* parent edges and corrections first, then the frames as a batch */
            for (size_t q = 0; q < got && !rc; q++) {
                if (r[q].fast) {
                    memcpy(pe[q], r[q].pt, sizeof pe[q]);
                } else {
                    rc = srs_butterfly_parent_edge(m, a->j, r[q].gp, ws, pe[q]);
                    if (!rc) srs_probe_ids(rm, M, pe[q], 4);
                    srs_probe_ids(rf, b->fine, &r[q].id, 1);
                }
                D[q][0] = D[q][1] = D[q][2] = 0;
                if (!rc && !plain) rc = correction(m, a->j, M, a->p, &r[q], ws, D[q]);
                if (rc)
                    srs_fail(ctx, rc, "lift: no stencil for odd vertex %llu of level %u",
                             (unsigned long long)r[q].id, a->j);
            }
            if (!rc && cur) {
                /* the records of srs_level_read_coef, read here: a chunk of
                 * the mapped input instead of a whole level's array */
                rc = srs_cursor_read(cur, a->j, pos, got, cin[0]);
                if (!rc) rc = srs_level_check_finite(ctx, cin[0], got, a->j, pos);
                srs_rss_touch(ctx, got * 12 + SRS_RSS_PROBE);
                coef = cin[0];
                pos += got;
            }
            if (rc) break;
            srs_rss_touch(ctx, srs_odd_batch_bytes(r, got)); /* stencil points, details, coefficients */
            srs_frame_batch(M, (const uint64_t(*)[4])pe, got, fr, code);
            for (size_t q = 0; q < got; q++, coef += 3) {
                fallback[code[q] & (SRS_FRAME_CODES - 1)]++;
                double *d = b->fine + 3 * r[q].id;
                if (a->inverse) {
                    from_coef(&fr[q], coef, D[q], d);
                    if (!cur) copy3(coef, d);
                } else {
                    to_coef(&fr[q], d, D[q], coef);
                }
            }
            odd += got;
        }
    }
    srs_bfly_ws_free(ctx, ws);
    srs_cursor_free(cur);
    if (a->st) {
        __atomic_fetch_add(&a->st->odd, odd, __ATOMIC_RELAXED);
        for (int k = 0; k < 4; k++)
            __atomic_fetch_add(&a->st->frame_fallback[k], fallback[k], __ATOMIC_RELAXED);
    }
    return rc;
}

int srs_lift_frames(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p,
                    int inverse, const srs_lift_bufs *b, srs_lift_stats *st)
{
    int rc = check_level(ctx, j);
    if (rc) return rc;
    /* counts of this process's faces, summed over the processes */
    srs_lift_stats own;
    memset(&own, 0, sizeof own);
    step_arg a = {.m = m, .j = j, .p = p, .b = b, .inverse = inverse, .st = &own};
    rc = srs_parallel_faces(ctx, m->nf, frames_task, &a);
    uint64_t v[5] = {own.odd, own.frame_fallback[0], own.frame_fallback[1],
                     own.frame_fallback[2], own.frame_fallback[3]};
    rc = srs_ranks_sum_u64(ctx, v, 5, rc);
    if (!rc && st) {
        st->odd += v[0];
        for (int k = 0; k < 4; k++) st->frame_fallback[k] += v[1 + k];
    }
    return inverse ? srs_ranks_halo(ctx, m, j, b->fine, rc) : rc;
}

/* ---- whole levels ------------------------------------------------------- */

static int check_bufs(srs_ctx *ctx, unsigned j, const srs_lift_bufs *b, int inverse)
{
    if (!b->fine || !b->coarse || (!b->coef && !(inverse && b->coef_in)))
        return srs_fail(ctx, SRS_E_ARG, "lift: level %u: missing buffer", j);
    return SRS_OK;
}

int srs_lift_forward(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p,
                     const srs_lift_bufs *b, srs_lift_stats *st)
{
    int rc = check_bufs(ctx, j, b, 0);
    if (st) memset(st, 0, sizeof *st);
    if (!rc) rc = srs_lift_predict(ctx, m, j, &p->alpha_n, b->coarse, b->coef, b->fine);
    if (!rc) srs_progress_within(ctx, 10, 20); /* parts of the level's time (9-level octahedron) */
    if (!rc) rc = srs_lift_update(ctx, m, j, p->gamma, 0, b->fine, b->coarse);
    if (!rc) srs_progress_within(ctx, 11, 20);
    if (!rc) rc = srs_lift_frames(ctx, m, j, p, 0, b, st);
    return rc;
}

int srs_lift_inverse(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p,
                     const srs_lift_bufs *b, srs_lift_stats *st)
{
    int rc = check_bufs(ctx, j, b, 1);
    if (st) memset(st, 0, sizeof *st);
    if (!rc) rc = srs_lift_frames(ctx, m, j, p, 1, b, st);
    if (!rc) srs_progress_within(ctx, 7, 10);
    if (!rc) rc = srs_lift_update(ctx, m, j, p->gamma, 1, b->fine, b->coarse);
    if (!rc) srs_progress_within(ctx, 8, 10);
    if (!rc) rc = srs_lift_merge(ctx, m, j, &p->alpha_n, b->coarse, b->coef, b->fine);
    return rc;
}

