/*
 * optimize.c -- the per-level fits of the optimized scheme (see optimize.h,
 * docs/spec/ANALYZE.md): LAD rows from the optimizable stencils, the normal and
 * tangential fits, and the mean-preserving gamma with its fallbacks.
 */
#include "fit/optimize.h"

#include "pass/ranks.h"
#include "stencil/frame.h"
#include "mesh/patchorder.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* ---- gamma ---------------------------------------------------------------- */

const char *srs_gamma_reason_name(int reason)
{
    static const char *names[] = {"fitted", "zero", "rounding", "noise", "range", "fixed"};
    return reason >= 0 && reason <= SRS_GAMMA_FIXED ? names[reason] : "?";
}

static inline double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void srs_optimize_gamma(srs_gamma_info *g)
{
    double dd = dot3(g->D, g->D), nd = dot3(g->N, g->D);
    double norm = sqrt(dd), noise = sqrt(g->sum_u2);
    g->raw = dd > 0 ? nd / dd : NAN;
    g->significance = noise > 0 ? norm / noise : 0.0;
    if (!(dd > 0) || !isfinite(g->raw)) g->reason = SRS_GAMMA_ZERO;
    else if (norm <= 1e-11 * g->v_coarse * g->h) g->reason = SRS_GAMMA_ROUNDING;
    else if (norm <= 3.0 * noise) g->reason = SRS_GAMMA_NOISE;
    else if (!(g->raw >= 0.0 && g->raw <= 1.5)) g->reason = SRS_GAMMA_RANGE;
    else g->reason = SRS_GAMMA_FITTED;
    g->gamma = g->reason == SRS_GAMMA_FITTED ? g->raw : 0.75;
}

/* ---- accurate sums: a running sum with its exact rounding errors ---------- */

typedef struct {
    double hi, lo;
} dsum;

static inline void dsum_add(dsum *s, double x)
{
    double t = s->hi + x, bp = t - s->hi;
    s->lo += (s->hi - (t - bp)) + (x - bp);
    s->hi = t;
}

/* (a * sa - b * sb) for integers a, b < 2^53, with the products' rounding
 * errors kept (fma): N cancels most of two sums of V coordinates. */
static double dsum_combine(double a, const dsum *sa, double b, const dsum *sb)
{
    double pa = a * sa->hi, ea = fma(a, sa->hi, -pa);
    double pb = b * sb->hi, eb = fma(b, sb->hi, -pb);
    dsum r = {0, 0};
    dsum_add(&r, pa);
    dsum_add(&r, -pb);
    dsum_add(&r, ea);
    dsum_add(&r, -eb);
    dsum_add(&r, a * sa->lo);
    dsum_add(&r, -(b * sb->lo));
    return r.hi + r.lo;
}

/* ---- M^j as evens + odds: bounding box and sums ---------------------------- */

/*
 * Global quantities of a level are combined from per-face partials in face
 * order: each face covers the evens it owns (srs_face_owned at level j-1)
 * and its odd records (file order); the partials of all faces reach every
 * process (srs_ranks_faces_allgather), so the result is the same for any
 * thread or process count.
 */
enum { SUM_BBOX, SUM_NUMERATOR, SUM_DETAIL };

#define SUM_REC 12 /* doubles per face: the largest partial (numerator) */

typedef struct {
    const srs_basemesh *m;
    unsigned j;
    int kind;
    const double *E; /* flat level j-1 (Z for SUM_DETAIL) */
    const double *O; /* odd records, file order */
    double *rec;     /* SUM_REC per face */
} sums_arg;

static void box_add(double *lo, double *hi, const double *x)
{
    for (int c = 0; c < 3; c++) {
        if (x[c] < lo[c]) lo[c] = x[c];
        if (x[c] > hi[c]) hi[c] = x[c];
    }
}

/* One face's partial: bbox lo[3] hi[3]; numerator: the dsums (hi, lo) of
 * E per component, then of O; detail: of u per component, then |u|^2. */
static void face_sums(const srs_ctx *ctx, const sums_arg *a, uint32_t f, double *out)
{
    const srs_basemesh *m = a->m;
    uint64_t lo[7], hi[7];
    unsigned nr = srs_face_owned(m, a->j - 1, f, lo, hi);
    uint64_t k0 = srs_patch_level_start(m, a->j, f), k1 = srs_patch_level_start(m, a->j, f + 1);
    if (a->kind == SUM_BBOX) {
        for (int c = 0; c < 3; c++) out[c] = INFINITY, out[3 + c] = -INFINITY;
        for (unsigned r = 0; r < nr; r++)
            for (uint64_t i = lo[r]; i < hi[r]; i++) {
                box_add(out, out + 3, a->E + 3 * i);
                if (i % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
            }
        for (uint64_t k = k0; k < k1; k++) {
            box_add(out, out + 3, a->O + 3 * k);
            if (k % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
        }
        return;
    }
    dsum s[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}}, so[3] = {{0, 0}, {0, 0}, {0, 0}};
    for (unsigned r = 0; r < nr; r++)
        for (uint64_t i = lo[r]; i < hi[r]; i++) {
            const double *x = a->E + 3 * i;
            if (a->kind == SUM_NUMERATOR) {
                for (int c = 0; c < 3; c++) dsum_add(&s[c], x[c]);
            } else {
                double u[3] = {0.5 * x[0], 0.5 * x[1], 0.5 * x[2]};
                for (int c = 0; c < 3; c++) dsum_add(&s[c], u[c]);
                dsum_add(&s[3], dot3(u, u));
            }
            if (i % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
        }
    if (a->kind == SUM_NUMERATOR)
        for (uint64_t k = k0; k < k1; k++) {
            for (int c = 0; c < 3; c++) dsum_add(&so[c], a->O[3 * k + c]);
            if (k % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
        }
    for (int c = 0; c < 4; c++) out[2 * c] = s[c].hi, out[2 * c + 1] = s[c].lo;
    if (a->kind == SUM_NUMERATOR)
        for (int c = 0; c < 3; c++) out[6 + 2 * c] = so[c].hi, out[7 + 2 * c] = so[c].lo;
}

static int sums_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const sums_arg *a = arg;
    for (uint32_t f = f0; f < f1; f++) face_sums(ctx, a, f, a->rec + SUM_REC * (size_t)f);
    return SRS_OK;
}

/* The per-face partials of every face, on every process (srs_free them). */
static int face_partials(srs_ctx *ctx, const srs_basemesh *m, unsigned j, int kind,
                         const double *E, const double *O, double **out)
{
    *out = srs_calloc(ctx, (size_t)m->nf, SUM_REC * sizeof(double));
    sums_arg a = {m, j, kind, E, O, *out};
    int rc = *out ? srs_parallel_faces(ctx, m->nf, sums_task, &a) : SRS_E_NOMEM;
    return srs_ranks_faces_allgather(ctx, m->nf, SUM_REC * sizeof(double), *out, rc);
}

static void dsum_add2(dsum *s, const double *p)
{
    dsum_add(s, p[0]);
    dsum_add(s, p[1]);
}

int srs_optimize_bbox(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *coarse,
                      const double *coef, double lo[3], double hi[3])
{
    double *rec;
    int rc = face_partials(ctx, m, j, SUM_BBOX, coarse, coef, &rec);
    for (int c = 0; c < 3; c++) lo[c] = INFINITY, hi[c] = -INFINITY;
    for (uint32_t f = 0; !rc && f < m->nf; f++) {
        const double *r = rec + SUM_REC * (size_t)f; /* lo[3], hi[3]; empty: +-inf */
        for (int c = 0; c < 3; c++) {
            if (r[c] < lo[c]) lo[c] = r[c];
            if (r[3 + c] > hi[c]) hi[c] = r[3 + c];
        }
    }
    srs_free(ctx, rec);
    return rc;
}

static double bbox_diag(const double lo[3], const double hi[3])
{
    double s = 0;
    for (int c = 0; c < 3; c++) s += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return sqrt(s);
}

/* N of §3.4 from E (flat j-1) and O (file order). */
static int gamma_numerator(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *E,
                           const double *O, double N[3])
{
    uint64_t ne = srs_level_vertex_count(m, j - 1), no = srs_level_new_count(m, j);
    double *rec;
    int rc = face_partials(ctx, m, j, SUM_NUMERATOR, E, O, &rec);
    for (int c = 0; c < 3 && !rc; c++) {
        dsum se = {0, 0}, sall;
        for (uint32_t f = 0; f < m->nf; f++) dsum_add2(&se, rec + SUM_REC * (size_t)f + 2 * c);
        sall = se;
        for (uint32_t f = 0; f < m->nf; f++) dsum_add2(&sall, rec + SUM_REC * (size_t)f + 6 + 2 * c);
        /* N = (Vc * sum_all - Vf * sum_even) / Vf */
        N[c] = dsum_combine((double)ne, &sall, (double)(ne + no), &se) / (double)(ne + no);
    }
    srs_free(ctx, rec);
    return rc;
}

/* D and sum |u_k|^2 from Z = 2 u (flat j-1). */
static int gamma_detail(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *Z,
                        double D[3], double *sum_u2)
{
    double *rec;
    int rc = face_partials(ctx, m, j, SUM_DETAIL, Z, NULL, &rec);
    dsum s[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
    for (uint32_t f = 0; !rc && f < m->nf; f++)
        for (int c = 0; c < 4; c++) dsum_add2(&s[c], rec + SUM_REC * (size_t)f + 2 * c);
    for (int c = 0; c < 3; c++) D[c] = s[c].hi + s[c].lo;
    *sum_u2 = s[3].hi + s[3].lo;
    srs_free(ctx, rec);
    return rc;
}

/* Zeroes the entries of flat level l that this process's faces own. */
static void zero_owned(srs_ctx *ctx, const srs_basemesh *m, unsigned l, double *x)
{
    uint32_t f0, f1;
    srs_ranks_faces(ctx, m->nf, &f0, &f1);
    for (uint32_t f = f0; f < f1; f++) {
        uint64_t lo[7], hi[7];
        unsigned nr = srs_face_owned(m, l, f, lo, hi);
        for (unsigned r = 0; r < nr; r++) srs_rss_memset(ctx, x + 3 * lo[r], 0, (hi[r] - lo[r]) * 24);
    }
}

/* ---- rows ------------------------------------------------------------------ */

/* Three planes x1 | x2 | y of cap rows each, in one store. */
typedef struct {
    srs_store st;
    double *x1, *x2, *y;
    size_t cap, n;
} rows;

static int rows_alloc(srs_ctx *ctx, srs_store_pool *pool, size_t cap, rows *r)
{
    memset(r, 0, sizeof *r);
    size_t bytes;
    if (srs_mul_size(cap, 3 * sizeof(double), &bytes))
        return srs_fail(ctx, SRS_E_NOMEM, "optimize: %zu rows overflow", cap);
    int rc = srs_store_alloc(ctx, pool, bytes, &r->st);
    if (rc) return rc;
    r->cap = cap;
    r->x1 = r->st.data;
    r->x2 = r->x1 + cap;
    r->y = r->x2 + cap;
    return SRS_OK;
}

typedef struct {
    const srs_basemesh *m;
    unsigned j;
    int tangential;
    const double *E;    /* normal: flat M^{j-1}-connectivity evens E */
    const double *O;    /* normal: odd positions, file order */
    const double *M;    /* tangential: flat M^{j-1} */
    const double *d;    /* tangential: flat level j, d at the odd ids */
    rows *r;
} rows_arg;

#define ROWS_CHUNK 128 /* records per batch: about 34 KiB of stack per task */

/* X1 = b0+b1-(a0+a1), X2 = (c0+c1)+(c2+c3) - 2(a0+a1), positions P */
static void features(const double *P, const uint64_t pt[8], double X1[3], double X2[3],
                     double A[3])
{
    for (int c = 0; c < 3; c++) {
        double a = P[3 * pt[0] + c] + P[3 * pt[1] + c];
        A[c] = a;
        X1[c] = (P[3 * pt[2] + c] + P[3 * pt[3] + c]) - a;
        X2[c] = ((P[3 * pt[4] + c] + P[3 * pt[5] + c]) + (P[3 * pt[6] + c] + P[3 * pt[7] + c])) -
                2.0 * a;
    }
}

/* One odd vertex's rows at slot k (normal) or 2k, 2k+1 (tangential), fr its
 * frame (of E, resp. M); NaN y marks a vertex that is not optimizable. id:
 * its flat level-j id. */
static void row_of(const rows_arg *a, uint64_t id, uint64_t k, const uint64_t pt[8],
                   const srs_frame *fr)
{
    rows *r = a->r;
    if (!pt) {
        if (a->tangential) r->y[2 * k] = r->y[2 * k + 1] = NAN;
        else r->y[k] = NAN;
        return;
    }
    double X1[3], X2[3], A[3];
    if (!a->tangential) {
        double t[3];
        features(a->E, pt, X1, X2, A);
        const double *O = a->O + 3 * k;
        for (int c = 0; c < 3; c++) t[c] = O[c] - 0.5 * A[c];
        r->y[k] = dot3(fr->n, t);
        r->x1[k] = dot3(fr->n, X1);
        r->x2[k] = dot3(fr->n, X2);
        return;
    }
    features(a->M, pt, X1, X2, A);
    for (int c = 0; c < 3; c++) X1[c] *= 0.5, X2[c] *= 0.5; /* on E' = M / 2 */
    const double *d = a->d + 3 * id;
    const double *t[2] = {fr->t1, fr->t2};
    for (int q = 0; q < 2; q++) {
        r->y[2 * k + q] = dot3(t[q], d);
        r->x1[2 * k + q] = dot3(t[q], X1);
        r->x2[2 * k + q] = dot3(t[q], X2);
    }
}

static int rows_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const rows_arg *a = arg;
    srs_bfly_ws *ws = srs_bfly_ws_create(ctx, a->m);
    if (!ws) return SRS_E_NOMEM;
    srs_odd_rec rec[ROWS_CHUNK];
    uint64_t pt[ROWS_CHUNK][8], quad[ROWS_CHUNK][4];
    int opt[ROWS_CHUNK], code[ROWS_CHUNK];
    srs_frame fr[ROWS_CHUNK];
    const double *P = a->tangential ? a->M : a->E;
    /* border records read stencils across base edges: probed (residency.h) */
    const srs_rss_region *rp = srs_rss_region_of(ctx, P);
    const srs_rss_region *rd = a->tangential ? srs_rss_region_of(ctx, a->d) : NULL;
    int rc = SRS_OK;
    for (uint32_t f = f0; f < f1 && !rc; f++) {
        uint64_t k = srs_patch_level_start(a->m, a->j, f);
        srs_odd_iter it;
        size_t got;
        srs_odd_iter_init(&it, a->m, a->j, f, 1);
        while (!rc && (got = srs_odd_iter_next(&it, rec, ROWS_CHUNK)) > 0) {
            /* stencils, then the frames of the optimizable ones as a batch */
            size_t nq = 0;
            for (size_t q = 0; q < got; q++) {
                opt[q] = 1;
                if (rec[q].fast) memcpy(pt[q], rec[q].pt, sizeof pt[q]);
                else opt[q] = srs_butterfly_optimizable(a->m, a->j, rec[q].gp, ws, pt[q]);
                if (opt[q] < 0) {
                    rc = srs_fail(ctx, -opt[q], "optimize: no stencil at odd vertex %llu of level %u",
                                  (unsigned long long)(k + q), a->j);
                    break;
                }
                if (opt[q]) memcpy(quad[nq++], pt[q], sizeof quad[0]);
                if (opt[q] && !rec[q].fast) {
                    srs_probe_ids(rp, P, pt[q], 8);
                    srs_probe_ids(rd, a->d, &rec[q].id, 1);
                }
            }
            if (rc) break;
            srs_frame_batch(P, (const uint64_t(*)[4])quad, nq, fr, code);
            nq = 0;
            for (size_t q = 0; q < got; q++, k++) {
                const srs_frame *fq = opt[q] ? &fr[nq++] : NULL;
                row_of(a, rec[q].id, k, opt[q] ? pt[q] : NULL, fq);
            }
            srs_rss_touch(ctx, srs_odd_batch_bytes(rec, got) + got * 48); /* stencils, rows */
        }
    }
    srs_bfly_ws_free(ctx, ws);
    return rc;
}

/* Drops the NaN-marked slots, keeping file order; returns the row count. */
static size_t rows_compact(srs_ctx *ctx, rows *r, size_t slots)
{
    size_t n = 0;
    for (size_t k = 0; k < slots; k++) {
        if (k % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 48);
        if (isnan(r->y[k])) continue;
        r->x1[n] = r->x1[k];
        r->x2[n] = r->x2[k];
        r->y[n] = r->y[k];
        n++;
    }
    return r->n = n;
}

/* Builds the rows of this process's faces, compacted to the front of the
 * planes; the fits run on rank 0, which gathers every process's rows after
 * its own, in rank (so file) order. r->n: the rows of all processes. */
static int rows_build(srs_ctx *ctx, rows_arg *a)
{
    int rc = srs_parallel_faces(ctx, a->m->nf, rows_task, a);
    uint32_t f0, f1;
    srs_ranks_faces(ctx, a->m->nf, &f0, &f1);
    size_t per = a->tangential ? 2 : 1, lo = per * srs_patch_level_start(a->m, a->j, f0);
    size_t hi = per * srs_patch_level_start(a->m, a->j, f1), n = 0, tot;
    rows *r = a->r;
    if (!rc) {
        /* the compaction of rows_compact over this process's slots only */
        r->x1 += lo, r->x2 += lo, r->y += lo;
        n = rows_compact(ctx, r, hi - lo);
        r->x1 -= lo, r->x2 -= lo, r->y -= lo;
        if (lo) {
            memmove(r->x1, r->x1 + lo, n * sizeof(double));
            memmove(r->x2, r->x2 + lo, n * sizeof(double));
            memmove(r->y, r->y + lo, n * sizeof(double));
        }
    }
    double *plane[3] = {r->x1, r->x2, r->y};
    for (int p = 0; p < 3; p++)
        rc = srs_ranks_gather_root(ctx, plane[p], n * sizeof(double), r->cap * sizeof(double), &tot, rc);
    if (!rc) r->n = tot / sizeof(double);
    return rc;
}

/*
 * The flat rule's absolute tolerance: lad.h's default term plus the rounding
 * noise the rows inherit from coordinates of magnitude R (the rows are
 * differences of positions; a butterfly-subdivided mesh has residuals of
 * a few eps R at the classical weights, far above 32 eps |y|).
 */
static double flat_tol(srs_ctx *ctx, const rows *r, const double bd[2], double R)
{
    double s = 0;
    for (size_t k = 0; k < r->n; k++) {
        s += fabs(r->y[k]) + fabs(r->x1[k] * bd[0]) + fabs(r->x2[k] * bd[1]) + R;
        if (k % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
    }
    return 32 * DBL_EPSILON * s;
}

static srs_bfly_weights weights_bc(double b, double c)
{
    srs_bfly_weights w = {(1.0 - 2.0 * b - 4.0 * c) / 2.0, b, c};
    return w;
}

/* The fit as it is transmitted (SRS_OPTIMIZE_GRID, optimize.h): the
 * filter offset + beta rounded to the grid, the objective re-evaluated
 * there; when that is not below the default's, the default (flat), as for
 * a flat optimum. beta_opt / objective_opt keep the solver's optimum. */
static void fit_on_grid(const srs_ctx *ctx, const rows *r, const double offset[2],
                        const double deflt[2], srs_lad2_result *res)
{
    if (res->flat) return;
    double g[2];
    for (int k = 0; k < 2; k++)
        g[k] = ldexp(nearbyint(ldexp(offset[k] + res->beta[k], SRS_OPTIMIZE_GRID)), -SRS_OPTIMIZE_GRID) -
               offset[k];
    double f = srs_lad2_objective(ctx, r->x1, r->x2, r->y, r->n, g);
    if (!(f < res->objective_at_default)) {
        res->flat = 1;
        g[0] = deflt[0];
        g[1] = deflt[1];
        f = res->objective_at_default;
    }
    res->beta[0] = g[0];
    res->beta[1] = g[1];
    res->objective = f;
}

/* ---- one level ------------------------------------------------------------- */

/* On rank 0 (which holds all rows), the fit and its rounding to the grid
 * (offset: see fit_on_grid); every process gets the result bitwise. */
static int fit_rows(srs_ctx *ctx, srs_store_pool *pool, const rows *r, const double bd[2],
                    const double offset[2], double R, double *tol, srs_lad2_result *res)
{
    int rc = SRS_OK;
    memset(res, 0, sizeof *res);
    if (srs_ranks_rank(ctx) == 0) {
        *tol = flat_tol(ctx, r, bd, R);
        rc = srs_lad2_fit_pool(ctx, pool, r->x1, r->x2, r->y, r->n, bd, *tol, res);
        if (rc) srs_fail_keep(ctx, rc, "optimize: LAD fit failed");
        else fit_on_grid(ctx, r, offset, bd, res);
    }
    rc = srs_ranks_bcast(ctx, tol, sizeof *tol, rc);
    return srs_ranks_bcast(ctx, res, sizeof *res, rc);
}

static int level_run(srs_ctx *ctx, srs_store_pool *pool, const srs_basemesh *m, unsigned j,
                     const srs_lift_bufs *b, const srs_optimize_opts *o, srs_lift_params *p,
                     srs_optimize_level_report *rep, srs_lift_stats *st)
{
    const srs_bfly_weights cl = SRS_BFLY_CLASSICAL;
    uint64_t odd = srs_level_new_count(m, j);
    memset(rep, 0, sizeof *rep);
    rep->odd = odd;
    int rc = srs_optimize_bbox(ctx, m, j, b->coarse, b->coef, rep->bbox_lo, rep->bbox_hi);
    if (rc) return rc;
    double R = 0;
    for (int c = 0; c < 3; c++) {
        if (fabs(rep->bbox_lo[c]) > R) R = fabs(rep->bbox_lo[c]);
        if (fabs(rep->bbox_hi[c]) > R) R = fabs(rep->bbox_hi[c]);
    }
    rows r;
    if (odd > SIZE_MAX / 2) return srs_fail(ctx, SRS_E_NOMEM, "optimize: level %u too large", j);
    rc = srs_ranks_agree(ctx, rows_alloc(ctx, pool, (size_t)(2 * odd), &r));
    if (rc) {
        srs_store_free(ctx, &r.st);
        return rc;
    }

    /* 1. alpha_n on the pre-update frames of E */
    rows_arg ra = {m, j, 0, b->coarse, b->coef, NULL, NULL, &r};
    rc = rows_build(ctx, &ra);
    if (!rc) srs_progress_within(ctx, 2, 10); /* parts of the level's time (9-level octahedron) */
    double bd[2] = {cl.b, cl.c};
    const double zero[2] = {0, 0};
    if (!rc) rc = fit_rows(ctx, pool, &r, bd, zero, R, &rep->tol_n, &rep->fit_n);
    if (!rc) srs_progress_within(ctx, 3, 10);
    rep->optimizable = r.n;
    srs_bfly_weights an = rep->fit_n.flat ? cl : weights_bc(rep->fit_n.beta[0], rep->fit_n.beta[1]);
    if (o->fix_alpha_n) an = o->alpha_n;

    /* 2. d = O - P_an(E) */
    if (!rc) rc = srs_lift_predict(ctx, m, j, &an, b->coarse, b->coef, b->fine);

    /* 3. gamma: N from M^j, D from Z = 2 U d (update with gamma 1 on zeros,
     * into pt, free until the frames step) */
    srs_gamma_info *g = &rep->gamma;
    uint64_t nc = srs_level_vertex_count(m, j - 1);
    if (!rc) rc = gamma_numerator(ctx, m, j, b->coarse, b->coef, g->N);
    if (!rc) {
        zero_owned(ctx, m, j - 1, b->pt);
        rc = srs_lift_update(ctx, m, j, 1.0, 0, b->fine, b->pt);
    }
    if (!rc) rc = gamma_detail(ctx, m, j, b->pt, g->D, &g->sum_u2);
    if (!rc) {
        g->v_coarse = (double)nc;
        g->h = bbox_diag(rep->bbox_lo, rep->bbox_hi);
        srs_optimize_gamma(g);
        if (o->fix_gamma) g->gamma = o->gamma, g->reason = SRS_GAMMA_FIXED;
        rc = srs_lift_update(ctx, m, j, g->gamma, 0, b->fine, b->coarse);
    }
    if (!rc) srs_progress_within(ctx, 5, 10);

    /* 4. alpha_t on the frames of M^{j-1}: unknowns (b_t - b_n, c_t - c_n) */
    srs_bfly_weights at_ = cl;
    if (!rc) {
        rows_arg rt = {m, j, 1, NULL, NULL, b->coarse, b->fine, &r};
        rc = rows_build(ctx, &rt);
    }
    if (!rc) srs_progress_within(ctx, 7, 10);
    double bt[2] = {cl.b - an.b, cl.c - an.c};
    const double bn[2] = {an.b, an.c};
    if (!rc) rc = fit_rows(ctx, pool, &r, bt, bn, R, &rep->tol_t, &rep->fit_t);
    if (!rc) srs_progress_within(ctx, 9, 10);
    if (!rc && !rep->fit_t.flat)
        at_ = weights_bc(an.b + rep->fit_t.beta[0], an.c + rep->fit_t.beta[1]);
    if (o->fix_alpha_t) at_ = o->alpha_t;
    srs_store_free(ctx, &r.st);

    rep->alpha_n = an;
    rep->alpha_t = at_;
    p->scheme = SRS_SCHEME_OPTIMIZED;
    p->alpha_n = an;
    p->alpha_t = at_;
    p->gamma = g->gamma;
    if (st) memset(st, 0, sizeof *st);
    if (!rc) rc = srs_lift_frames(ctx, m, j, p, 0, b, st);
    return rc;
}

int srs_optimize_level(srs_ctx *ctx, srs_store_pool *pool, const srs_basemesh *m, unsigned j,
                       const srs_lift_bufs *b, const srs_optimize_opts *o, srs_lift_params *p,
                       srs_optimize_level_report *rep, srs_lift_stats *st)
{
    if (j < 1 || j > ctx->limits.max_levels || j > SRS_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_ARG, "optimize: level %u out of range", j);
    if (!b || !b->fine || !b->coarse || !b->coef || !b->pt)
        return srs_fail(ctx, SRS_E_ARG, "optimize: level %u: missing buffer", j);
    srs_optimize_opts none;
    memset(&none, 0, sizeof none);
    srs_optimize_level_report local;
    srs_store_pool own;
    if (!pool) {
        srs_store_pool_init(&own, ctx->limits.mem_budget);
        pool = &own;
    }
    return level_run(ctx, pool, m, j, b, o ? o : &none, p, rep ? rep : &local, st);
}

int srs_optimize_forward_level(void *opaque, srs_ctx *ctx, srs_store_pool *pool,
                               const srs_basemesh *m, unsigned j, const srs_lift_bufs *b,
                               srs_lift_params *p, srs_lift_stats *st)
{
    srs_optimize_run *run = opaque;
    if (run && j > SRS_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_LIMIT, "optimize: level %u beyond the report", j);
    return srs_optimize_level(ctx, pool, m, j, b, run ? &run->opts : NULL, p,
                              run ? &run->level[j] : NULL, st);
}

int srs_scheme_select(srs_ctx *ctx, int scheme, srs_transform_opts *o)
{
    if (scheme != SRS_SCHEME_CLASSICAL && scheme != SRS_SCHEME_OPTIMIZED)
        return srs_fail(ctx, SRS_E_ARG, "unknown transform scheme %d", scheme);
    o->level_fn = scheme == SRS_SCHEME_OPTIMIZED ? srs_optimize_forward_level : NULL;
    o->level_opaque = NULL;
    return SRS_OK;
}
