/*
 * lad.c -- exact two-feature L1 regression by vertex descent (docs/spec/LAD.md).
 *
 * The optimum of F(beta) = sum |y_k - x_k.beta| is attained at a vertex of
 * the arrangement of the lines {x_k.beta = y_k}. From a vertex we check the
 * edge rays (both directions along every zero-residual row's line); if one
 * descends we minimise F exactly along that whole line (a weighted median of
 * the breakpoints) and land on a new vertex with a strictly smaller F. When
 * no ray descends the subgradient certificate holds and the vertex is the
 * optimum. Each step costs one residual pass and (usually) one selection
 * pass over the rows.
 */
#include "fit/lad.h"

#include "core/pool.h"
#include "core/residency.h"
#include "core/store.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Tolerances, relative to the magnitudes involved (docs/spec/LAD.md, "Tolerances"). */
#define LAD_ZTOL 1e-11        /* |r_k| <= ZTOL (|y_k|+|x1_k b1|+|x2_k b2|): zero row */
#define LAD_ATOL 1e-14        /* |x_k.d| <= ATOL |x_k|_1 (|d| = 1): row parallel to d */
#define LAD_PTOL 1e-12        /* certificate: edge derivatives >= -PTOL sum|x_k|_1 */
#define LAD_FLAT_REL 1e-12
#define LAD_FLAT_EPS (32 * DBL_EPSILON)
#define LAD_MAXVAL 1e150      /* keeps every product and breakpoint finite */
#define LAD_MAX_ITER 10000    /* vertex moves; F strictly decreases, so never hit */
#define LAD_MAX_SELECT 200    /* selection passes in one line search */
#define LAD_BLOCK 1024        /* summation block */
#define LAD_SAMPLE 2048       /* rows sampled to place the median bracket */
#define LAD_COLLECT_ALL 4096  /* up to this many rows a line search collects all */
#define LAD_STACK_RAYS 16
#define LAD_Z_KEEP 65536      /* zero rows listed by the residual pass */
#define LAD_WARM_MIN 65536    /* from this many rows a subsample gives the start */
#define LAD_WARM_RATIO 16
#define LAD_WARM_MAX ((size_t)1 << 20)
#define LAD_FOLDS 2           /* reduced problems tried before the plain descent */
#define LAD_DROP 65536        /* rows between drops of the pages a pass left behind */
#define LAD_WAVE (LAD_DROP / LAD_BLOCK) /* most blocks of one parallel step of a pass */

#define LAD_PI 3.14159265358979323846

typedef struct {
    double t, w;
    size_t k;
} lad_item;

/* What one LAD_BLOCK block of rows contributes to a pass (lad_pass). */
typedef struct {
    double v[5];     /* the pass's sums over the block */
    double best;     /* first pass: largest |x_k|_1 of the block, at row kbest */
    size_t kbest;
    size_t nz;       /* scan: the block's zero rows, in its part of the zero buffer */
} lad_part;

/* A zero row of a scan and its terms of the zonotope matrix. */
typedef struct {
    size_t k;
    double m[3];
} lad_zrow;

typedef struct {
    srs_ctx *ctx;
    srs_store_pool *pool;     /* where the O(n) scratch comes from (docs/spec/LAD.md) */
    srs_store buf_st, smp_st, z_st;
    const double *x1, *x2, *y;
    size_t n;
    uint64_t rng;
    lad_item *buf;            /* collected breakpoints of one selection pass */
    size_t buf_cap, buf_max;
    lad_item *smp;            /* LAD_SAMPLE: sample that places the pivots */
    size_t smp_n;
    lad_item *rsv[3];         /* reservoirs of the open classes (large n only) */
    size_t rsv_n[3];
    uint64_t rsv_seen[3];
    size_t *z;                /* zero-residual rows at the current vertex: */
    size_t z_n, z_len, z_cap; /* how many, how many listed in z (<= LAD_Z_KEEP */
    double zm[3];             /* unless the sweep needs them all), sum x x^T/|x| */
    double sum_absx;
    /* Rows folded out of a reduced problem add the linear term -G.beta to F
     * (G = sum of sign(r_k) x_k over them); zero for a plain fit. */
    double G[2];
    int passes;
    size_t wave;              /* blocks per parallel step (1: one thread) */
    lad_part *part;           /* wave entries */
    lad_zrow *zr;             /* wave * LAD_BLOCK entries */
} lad;

/* ---- small helpers ---------------------------------------------------- */

static uint64_t lad_rand(lad *L) { return srs_splitmix64(&L->rng); }

/* A pass over the rows has finished rows [k0, k1): where the rows are mapped
 * (a spilled store) their pages leave the resident set behind the pass, and
 * the resident-set guard hears how much the pass read (residency.h). */
static void lad_behind(const lad *L, size_t k0, size_t k1)
{
    size_t len = (k1 - k0) * sizeof(double);
    srs_rss_done(L->ctx, L->x1 + k0, len);
    srs_rss_done(L->ctx, L->x2 + k0, len);
    srs_rss_done(L->ctx, L->y + k0, len);
    srs_rss_touch(L->ctx, 3 * (uint64_t)len);
}

/* In a per-row loop: drops behind every LAD_DROP rows. */
static inline void lad_row_done(const lad *L, size_t k)
{
    if ((k + 1) % LAD_DROP == 0) lad_behind(L, k + 1 - LAD_DROP, k + 1);
}

/* In a loop over LAD_BLOCK blocks ending at k1. */
static inline void lad_block_done(const lad *L, size_t k1)
{
    if (k1 % LAD_DROP == 0) lad_behind(L, k1 - LAD_DROP, k1);
}

/* The rows' regions of the resident-set guard (NULL where they are not
 * mapped), looked up once per sweep over scattered rows. */
typedef struct {
    const srs_rss_region *x1, *x2, *y;
} lad_regions;

static lad_regions lad_regions_of(const lad *L)
{
    return (lad_regions){srs_rss_region_of(L->ctx, L->x1), srs_rss_region_of(L->ctx, L->x2),
                         srs_rss_region_of(L->ctx, L->y)};
}

/* One read of x1[k] and x2[k] at a scattered row k (residency.h). */
static inline void lad_probe(const lad *L, const lad_regions *r, size_t k)
{
    srs_rss_probe(r->x1, L->x1 + k);
    srs_rss_probe(r->x2, L->x2 + k);
}

/* Grows store s, holding *p of *cap items of `size` bytes, to cap items. */
static int lad_grow(lad *L, srs_store *s, void **p, size_t *cap_now, size_t cap, size_t size)
{
    size_t bytes;
    if (srs_mul_size(cap, size, &bytes))
        return srs_fail(L->ctx, SRS_E_NOMEM, "LAD: %zu scratch items overflow size_t", cap);
    int rc = srs_store_resize(L->ctx, s, bytes);
    if (rc) return rc;
    *p = s->data;
    *cap_now = cap;
    return SRS_OK;
}

static inline double lad_res(const lad *L, size_t k, const double b[2])
{
    return L->y[k] - (L->x1[k] * b[0] + L->x2[k] * b[1]);
}

/* Breakpoint of row k on the line b + t d: t with zero residual, weight
 * |x_k.d|. 0 when the row is parallel to the line (it never crosses). */
static inline int lad_brk(const lad *L, size_t k, const double b[2], const double d[2],
                          double *t, double *w)
{
    double xa = L->x1[k], xb = L->x2[k];
    double a = xa * d[0] + xb * d[1];
    if (!(fabs(a) > LAD_ATOL * (fabs(xa) + fabs(xb)))) return 0;
    /* clamped so that an overflowing breakpoint still sorts last */
    *t = fmax(-DBL_MAX, fmin(DBL_MAX, (L->y[k] - (xa * b[0] + xb * b[1])) / a));
    *w = fabs(a);
    return 1;
}

double srs_lad2_objective(const srs_ctx *ctx, const double *x1, const double *x2, const double *y,
                          size_t n, const double beta[2])
{
    double total = 0;
    for (size_t k0 = 0; k0 < n; k0 += LAD_BLOCK) {
        size_t k1 = n - k0 > LAD_BLOCK ? k0 + LAD_BLOCK : n;
        double part = 0;
        for (size_t k = k0; k < k1; k++) part += fabs(y[k] - (x1[k] * beta[0] + x2[k] * beta[1]));
        total += part;
        if (ctx && (k1 % LAD_DROP == 0 || k1 == n)) { /* behind the pass, as lad_behind */
            size_t d0 = (k1 - 1) / LAD_DROP * LAD_DROP, len = (k1 - d0) * sizeof(double);
            srs_rss_done(ctx, x1 + d0, len);
            srs_rss_done(ctx, x2 + d0, len);
            srs_rss_done(ctx, y + d0, len);
            srs_rss_touch(ctx, 3 * (uint64_t)len);
        }
    }
    return total;
}

/* Vertex where rows i and j are both zero; one refinement step. */
static int lad_solve2(const lad *L, size_t i, size_t j, double b[2])
{
    double a11 = L->x1[i], a12 = L->x2[i], a21 = L->x1[j], a22 = L->x2[j];
    double det = a11 * a22 - a12 * a21;
    if (det == 0 || !isfinite(det)) return -1;
    double r1 = L->y[i], r2 = L->y[j];
    b[0] = (r1 * a22 - a12 * r2) / det;
    b[1] = (a11 * r2 - r1 * a21) / det;
    r1 = lad_res(L, i, b);
    r2 = lad_res(L, j, b);
    b[0] += (r1 * a22 - a12 * r2) / det;
    b[1] += (a11 * r2 - r1 * a21) / det;
    return 0;
}

static int lad_z_push(lad *L, size_t k)
{
    if (L->z_len == L->z_cap) {
        size_t cap = L->z_cap ? 2 * L->z_cap : 64;
        void *p = L->z;
        int rc = lad_grow(L, &L->z_st, &p, &L->z_cap, cap, sizeof *L->z);
        if (rc) return rc;
        L->z = p;
    }
    L->z[L->z_len++] = k;
    return SRS_OK;
}

/* Row k has zero residual at vertex b (to tolerance), or defines it. */
static inline int lad_is_zero(const lad *L, size_t k, const double b[2], const size_t basis[2],
                              double r)
{
    double xa = L->x1[k], xb = L->x2[k];
    return fabs(r) <= LAD_ZTOL * (fabs(L->y[k]) + fabs(xa * b[0]) + fabs(xb * b[1])) ||
           k == basis[0] || k == basis[1];
}

/* ---- passes over the rows --------------------------------------------- */

typedef struct {
    double F;        /* objective */
    double S[2];     /* sum of sign(r_k) x_k over the non-zero rows */
} lad_point;

/*
 * The residual passes run on the thread pool, a wave of up to L->wave blocks
 * at a time: each block's sums (and the scan's zero rows with their
 * zonotope terms) are computed in parallel, then the calling thread adds
 * them up in block and row order, exactly the additions one thread makes
 * (sums within a block, blocks added in order; the zonotope matrix summed
 * row by row), so the fit has the same bits for every thread count.
 */
typedef struct lad_wave lad_wave;
struct lad_wave {
    const lad *L;
    const double *b;        /* the vertex of the pass */
    const size_t *basis;    /* scan: the basis rows */
    size_t blk0;            /* the wave's first block */
    int (*block)(srs_ctx *ctx, const lad_wave *w, size_t i, size_t k0, size_t k1);
};

static int lad_wave_main(srs_ctx *ctx, void *arg, uint64_t begin, uint64_t end)
{
    const lad_wave *w = arg;
    for (uint64_t i = begin; i < end; i++) {
        size_t k0 = (w->blk0 + (size_t)i) * LAD_BLOCK;
        size_t k1 = w->L->n - k0 > LAD_BLOCK ? k0 + LAD_BLOCK : w->L->n;
        int rc = w->block(ctx, w, (size_t)i, k0, k1);
        if (rc) return rc;
    }
    return SRS_OK;
}

/* Runs w's block function over every block, wave by wave; merge adds block i
 * of the wave (rows k0..k1) to the pass's result. */
static int lad_pass(lad *L, lad_wave *w, int (*merge)(lad *L, const lad_wave *w, size_t i, void *acc),
                    void *acc)
{
    if (!L->part) {
        size_t wave = 1;
        if (L->ctx->threads > 1) {
            /* a wave's zero buffer is 32 KiB per block: at most 1/128 of the budget */
            uint64_t fit = L->ctx->limits.mem_budget / ((uint64_t)128 * LAD_BLOCK * sizeof(lad_zrow));
            wave = fit < LAD_WAVE ? (size_t)fit : LAD_WAVE;
            if (wave < 1) wave = 1;
        }
        L->part = srs_malloc(L->ctx, wave * sizeof *L->part);
        L->zr = srs_malloc(L->ctx, wave * LAD_BLOCK * sizeof *L->zr);
        if (!L->part || !L->zr) return SRS_E_NOMEM;
        L->wave = wave;
    }
    size_t nblk = (L->n + LAD_BLOCK - 1) / LAD_BLOCK;
    for (size_t b0 = 0; b0 < nblk; b0 += L->wave) {
        size_t nb = nblk - b0 < L->wave ? nblk - b0 : L->wave;
        w->blk0 = b0;
        int rc = srs_pool_run(L->ctx, 0, nb, 1, lad_wave_main, w);
        for (size_t i = 0; i < nb && !rc; i++) {
            rc = merge(L, w, i, acc);
            size_t k1 = (b0 + i + 1) * LAD_BLOCK;
            lad_block_done(L, k1 < L->n ? k1 : L->n);
        }
        if (rc) return rc;
    }
    L->passes++;
    return SRS_OK;
}

/* First pass, one block: validation, F, S, the flat rule's scale, sum |x|_1
 * and the row of the largest |x_k|_1. */
static int lad_first_block(srs_ctx *ctx, const lad_wave *w, size_t i, size_t k0, size_t k1)
{
    const lad *L = w->L;
    const double *b = w->b;
    lad_part *pa = &L->part[i];
    double f = 0, s0 = 0, s1 = 0, c = 0, a = 0, best = -1;
    size_t kb = SIZE_MAX;
    for (size_t k = k0; k < k1; k++) {
        double xa = L->x1[k], xb = L->x2[k], yk = L->y[k];
        if (!(fabs(xa) <= LAD_MAXVAL && fabs(xb) <= LAD_MAXVAL && fabs(yk) <= LAD_MAXVAL))
            return srs_fail(ctx, SRS_E_ARG,
                            "LAD row %zu: value not finite or beyond 1e150 (%g, %g, %g)", k, xa,
                            xb, yk);
        double r = yk - (xa * b[0] + xb * b[1]);
        double s = fabs(yk) + fabs(xa * b[0]) + fabs(xb * b[1]);
        double nx = fabs(xa) + fabs(xb);
        f += fabs(r);
        c += s;
        a += nx;
        if (nx > best) { best = nx; kb = k; }
        if (fabs(r) <= LAD_ZTOL * s) continue;
        double sg = copysign(1.0, r);
        s0 += sg * xa;
        s1 += sg * xb;
    }
    pa->v[0] = f, pa->v[1] = s0, pa->v[2] = s1, pa->v[3] = c, pa->v[4] = a;
    pa->best = best;
    pa->kbest = kb;
    return SRS_OK;
}

typedef struct {
    double v[5], best;
    size_t kmax;
} lad_first_acc;

static int lad_first_merge(lad *L, const lad_wave *w, size_t i, void *acc)
{
    (void)w;
    lad_first_acc *A = acc;
    const lad_part *pa = &L->part[i];
    for (int q = 0; q < 5; q++) A->v[q] += pa->v[q];
    if (pa->best > A->best) { A->best = pa->best; A->kmax = pa->kbest; }
    return SRS_OK;
}

/* Validates the rows and measures what the fit needs at beta_default. */
static int lad_first_pass(lad *L, const double b[2], lad_point *pt, double *scale,
                          size_t *kmax)
{
    lad_first_acc A = {{0, 0, 0, 0, 0}, -1, SIZE_MAX};
    lad_wave w = {L, b, NULL, 0, lad_first_block};
    *kmax = SIZE_MAX;
    int rc = lad_pass(L, &w, lad_first_merge, &A);
    if (rc) return rc;
    *kmax = A.kmax;
    pt->F = A.v[0];
    pt->S[0] = A.v[1];
    pt->S[1] = A.v[2];
    *scale = A.v[3];
    L->sum_absx = A.v[4];
    return SRS_OK;
}

/* Residual pass, one block: F, S over the non-zero rows, and the zero rows
 * with their zonotope terms. */
static int lad_scan_block(srs_ctx *ctx, const lad_wave *w, size_t i, size_t k0, size_t k1)
{
    (void)ctx;
    const lad *L = w->L;
    const double *b = w->b;
    lad_part *pa = &L->part[i];
    lad_zrow *zr = L->zr + i * LAD_BLOCK;
    double f = 0, s0 = 0, s1 = 0;
    size_t nz = 0;
    for (size_t k = k0; k < k1; k++) {
        double xa = L->x1[k], xb = L->x2[k];
        double r = L->y[k] - (xa * b[0] + xb * b[1]);
        f += fabs(r);
        if (lad_is_zero(L, k, b, w->basis, r)) {
            /* a zero row with x = 0 changes nothing anywhere */
            if (xa == 0 && xb == 0) continue;
            double nx = hypot(xa, xb);
            zr[nz++] = (lad_zrow){k, {xa * xa / nx, xa * xb / nx, xb * xb / nx}};
            continue;
        }
        double sg = copysign(1.0, r);
        s0 += sg * xa;
        s1 += sg * xb;
    }
    pa->v[0] = f, pa->v[1] = s0, pa->v[2] = s1;
    pa->nz = nz;
    return SRS_OK;
}

static int lad_scan_merge(lad *L, const lad_wave *w, size_t i, void *acc)
{
    (void)w;
    double *A = acc;
    const lad_part *pa = &L->part[i];
    const lad_zrow *zr = L->zr + i * LAD_BLOCK;
    /* the first LAD_Z_KEEP zero rows are listed */
    size_t keep = L->z_n < LAD_Z_KEEP ? LAD_Z_KEEP - L->z_n : 0;
    if (keep > pa->nz) keep = pa->nz;
    if (L->z_len + keep > L->z_cap) {
        size_t cap = L->z_cap ? L->z_cap : 64;
        while (cap < L->z_len + keep) cap *= 2;
        void *p = L->z;
        int rc = lad_grow(L, &L->z_st, &p, &L->z_cap, cap, sizeof *L->z);
        if (rc) return rc;
        L->z = p;
    }
    for (size_t q = 0; q < keep; q++) L->z[L->z_len++] = zr[q].k;
    for (size_t q = 0; q < pa->nz; q++) {
        L->zm[0] += zr[q].m[0];
        L->zm[1] += zr[q].m[1];
        L->zm[2] += zr[q].m[2];
    }
    L->z_n += pa->nz;
    for (int q = 0; q < 3; q++) A[q] += pa->v[q];
    return SRS_OK;
}

/* Residual pass at vertex b: objective, sign sum S over the non-zero rows and
 * the zero rows (basis rows always count as zero). */
static int lad_scan(lad *L, const double b[2], const size_t basis[2], lad_point *pt)
{
    double A[3] = {0, 0, 0};
    L->z_n = L->z_len = 0;
    L->zm[0] = L->zm[1] = L->zm[2] = 0;
    lad_wave w = {L, b, basis, 0, lad_scan_block};
    int rc = lad_pass(L, &w, lad_scan_merge, A);
    if (rc) return rc;
    pt->F = A[0] - (L->G[0] * b[0] + L->G[1] * b[1]);
    pt->S[0] = A[1] + L->G[0];
    pt->S[1] = A[2] + L->G[1];
    return SRS_OK;
}

/* ---- line search: weighted median of the breakpoints ------------------ */

static int lad_item_cmp(const void *pa, const void *pb)
{
    const lad_item *a = pa, *b = pb;
    if (a->t < b->t) return -1;
    if (a->t > b->t) return 1;
    return (a->k > b->k) - (a->k < b->k);
}

static inline void lad_swap(lad_item *a, lad_item *b)
{
    lad_item t = *a;
    *a = *b;
    *b = t;
}

/* Smallest item t_m with sum_{t <= t_m} w >= T (the weighted median when T is
 * half the weight): expected O(m) quickselect with random pivots. */
static size_t lad_wselect(lad *L, lad_item *a, size_t m, double T)
{
    size_t lo = 0, hi = m;
    while (hi - lo > 16) {
        size_t span = hi - lo;
        srs_rss_touch(L->ctx, span * sizeof *a); /* the scratch may be a spilled store */
        double p0 = a[lo + lad_rand(L) % span].t, p1 = a[lo + lad_rand(L) % span].t,
               p2 = a[lo + lad_rand(L) % span].t;
        double pv = p0 < p1 ? (p1 < p2 ? p1 : (p0 < p2 ? p2 : p0))
                            : (p0 < p2 ? p0 : (p1 < p2 ? p2 : p1));
        size_t lt = lo, i = lo, gt = hi;
        double wl = 0, we = 0;
        while (i < gt) {
            if (a[i].t < pv) { wl += a[i].w; lad_swap(&a[lt++], &a[i++]); }
            else if (a[i].t > pv) lad_swap(&a[i], &a[--gt]);
            else { we += a[i].w; i++; }
        }
        if (wl >= T && lt > lo) hi = lt;
        else if (wl + we >= T || gt == hi) return lt;
        else { T -= wl + we; lo = gt; }
    }
    qsort(a + lo, hi - lo, sizeof *a, lad_item_cmp);
    double c = 0;
    for (size_t i = lo; i < hi; i++) {
        c += a[i].w;
        if (c >= T) return i;
    }
    return hi - 1;
}

/* Pivots of a selection pass; a missing pivot is -inf (p1) or +inf (p2), so
 * that class = (t >= p1) + (t > p1) + (t >= p2) + (t > p2) needs no branch. */
typedef struct {
    int has1, has2;
    double p1, p2;
} lad_pivots;

static const lad_pivots lad_no_pivots = {0, 0, -INFINITY, INFINITY};

/* Pivots bracketing the weighted quantile f of the bracket, from a uniform
 * sample: quantiles f -+ delta, delta about four standard errors. */
static lad_pivots lad_pick_pivots(lad_item *s, size_t m, double f)
{
    lad_pivots pv = lad_no_pivots;
    if (m == 0) return pv;
    qsort(s, m, sizeof *s, lad_item_cmp);
    double ws = 0, w2 = 0;
    for (size_t i = 0; i < m; i++) { ws += s[i].w; w2 += s[i].w * s[i].w; }
    double delta = 2.0 / sqrt(ws * ws / w2) + 1.0 / (double)m;
    double q1 = (f - delta) * ws, q2 = (f + delta) * ws, c = 0;
    for (size_t i = 0; i < m; i++) {
        c += s[i].w;
        if (f - delta > 0 && !pv.has1 && c >= q1) { pv.has1 = 1; pv.p1 = s[i].t; }
        if (f + delta < 1 && c >= q2) { pv.has2 = 1; pv.p2 = s[i].t; break; }
    }
    /* equal pivots: the second becomes the next double, an empty middle */
    if (pv.has1 && pv.has2 && pv.p2 == pv.p1) pv.p2 = nextafter(pv.p1, INFINITY);
    return pv;
}

typedef struct {
    double lo, hi;   /* open bracket holding the median (-inf, +inf at first) */
    double wb;       /* weight of the breakpoints at or below lo */
    double T;        /* half the total weight */
    double w_in;     /* weight inside the bracket */
    size_t n_in;     /* breakpoints inside the bracket */
} lad_bracket;

typedef struct {
    double W[5];
    size_t cnt[5];
    size_t first[5];   /* first row of each class (classes 1, 3: the pivots) */
    int overflow;      /* class 2 did not fit in buf */
} lad_classes;

static inline void lad_reservoir(lad *L, int r, const lad_item *it)
{
    uint64_t seen = ++L->rsv_seen[r];
    if (L->rsv_n[r] < LAD_SAMPLE) { L->rsv[r][L->rsv_n[r]++] = *it; return; }
    uint64_t j = lad_rand(L) % seen;
    if (j < LAD_SAMPLE) L->rsv[r][j] = *it;
}

/* Stores class-2 breakpoint number `at`; 1 when the buffer is full. */
static int lad_buf_store(lad *L, size_t at, const lad_item *it, int *err)
{
    if (at == L->buf_cap) {
        if (L->buf_cap == L->buf_max) return 1;
        size_t cap = L->buf_cap ? 2 * L->buf_cap : 16384;
        if (cap > L->buf_max) cap = L->buf_max;
        void *p = L->buf;
        if ((*err = lad_grow(L, &L->buf_st, &p, &L->buf_cap, cap, sizeof *L->buf))) return 1;
        L->buf = p;
    }
    L->buf[at] = *it;
    return 0;
}

/* One selection pass: sorts the breakpoints inside the bracket into five
 * classes (< p1, = p1, between, = p2, > p2), collects the middle one, and
 * with `sample` keeps reservoir samples of the three open classes. */
static int lad_classify(lad *L, const double b[2], const double d[2], const lad_bracket *br,
                        const lad_pivots *pv, int sample, lad_classes *out)
{
    int err = SRS_OK;
    double W[5] = {0, 0, 0, 0, 0};
    size_t cnt[5] = {0, 0, 0, 0, 0};
    const double p1 = pv->p1, p2 = pv->p2, lo = br->lo, hi = br->hi;
    memset(out, 0, sizeof *out);
    for (int c = 0; c < 5; c++) out->first[c] = SIZE_MAX;
    if (sample)
        for (int r = 0; r < 3; r++) L->rsv_n[r] = 0, L->rsv_seen[r] = 0;
    for (size_t k = 0; k < L->n; lad_row_done(L, k), k++) {
        lad_item it;
        if (!lad_brk(L, k, b, d, &it.t, &it.w)) continue;
        if (!(it.t > lo && it.t < hi)) continue;
        it.k = k;
        int c = (it.t >= p1) + (it.t > p1) + (it.t >= p2) + (it.t > p2);
        W[c] += it.w;
        if (out->first[c] == SIZE_MAX) out->first[c] = k;
        if (c == 2 && !out->overflow) {
            out->overflow = lad_buf_store(L, cnt[2], &it, &err);
            if (err) return err;
        }
        cnt[c]++;
        if (sample && !(c & 1)) lad_reservoir(L, c / 2, &it);
    }
    memcpy(out->W, W, sizeof W);
    memcpy(out->cnt, cnt, sizeof cnt);
    L->passes++;
    return SRS_OK;
}

/* Draws LAD_SAMPLE random rows and keeps their breakpoints. */
static void lad_sample_line(lad *L, const double b[2], const double d[2])
{
    L->smp_n = 0;
    lad_regions r = lad_regions_of(L);
    for (int s = 0; s < LAD_SAMPLE; s++) {
        lad_item it;
        it.k = (size_t)(lad_rand(L) % L->n);
        lad_probe(L, &r, it.k);
        srs_rss_probe(r.y, L->y + it.k);
        if (lad_brk(L, it.k, b, d, &it.t, &it.w)) L->smp[L->smp_n++] = it;
    }
}

/* Minimises F exactly along the whole line b + t d (|d| = 1): the weighted
 * median of the breakpoints. *k: the row of the chosen breakpoint, *t its
 * parameter; *found = 0 when no row crosses the line. Usually one pass: a
 * sample places a narrow bracket, the pass collects what falls inside. */
static int lad_line_min(lad *L, const double b[2], const double d[2], double *t, size_t *k,
                        int *found)
{
    lad_bracket br = {-INFINITY, INFINITY, 0, 0, 0, 0};
    lad_pivots pv = lad_no_pivots;
    int big = L->n > L->buf_max;
    *found = 0;
    if (L->n > LAD_COLLECT_ALL) {
        lad_sample_line(L, b, d);
        double ws = 0;
        for (size_t i = 0; i < L->smp_n; i++) ws += L->smp[i].w;
        double west = ws * (double)L->n / LAD_SAMPLE, gd = L->G[0] * d[0] + L->G[1] * d[1];
        double f = west > 0 ? (west + gd) / (2 * west) : 0.5;
        pv = lad_pick_pivots(L->smp, L->smp_n, f < 0 ? 0 : f > 1 ? 1 : f);
    }
    for (int pass = 0; pass < LAD_MAX_SELECT; pass++) {
        lad_classes cl;
        int rc = lad_classify(L, b, d, &br, &pv, big, &cl);
        if (rc) return rc;
        if (pass == 0) {
            size_t cnt = 0;
            double W = 0;
            for (int q = 0; q < 5; q++) { cnt += cl.cnt[q]; W += cl.W[q]; }
            /* g'(t) = 2 cum(t) - W - G.d: the minimum is where cum reaches T;
             * with T outside (0, W) the reduced problem is unbounded here */
            br.T = (W + (L->G[0] * d[0] + L->G[1] * d[1])) / 2;
            if (cnt == 0 || !(br.T > 0 && br.T < W)) return SRS_OK;
        }
        double c = br.wb;
        int ch = -1, last = -1;
        for (int q = 0; q < 5; q++) {
            if (!cl.cnt[q]) continue;
            last = q;
            if (c + cl.W[q] >= br.T) { ch = q; break; }
            c += cl.W[q];
        }
        if (ch < 0) { ch = last; c -= cl.W[last]; } /* rounding put T past the end */
        if (ch == 1 || ch == 3) {
            *k = cl.first[ch];
            *t = ch == 1 ? pv.p1 : pv.p2;
            *found = 1;
            return SRS_OK;
        }
        if (ch == 2 && !cl.overflow) {
            size_t i = lad_wselect(L, L->buf, cl.cnt[2], br.T - c);
            *k = L->buf[i].k;
            *t = L->buf[i].t;
            *found = 1;
            return SRS_OK;
        }
        if (ch == 0) br.hi = pv.p1;
        else if (ch == 4) br.lo = pv.p2;
        else { br.lo = fmax(br.lo, pv.p1); br.hi = fmin(br.hi, pv.p2); }
        br.wb = c;
        br.w_in = cl.W[ch];
        br.n_in = cl.cnt[ch];
        if (!big || br.n_in <= L->buf_max) {
            pv = lad_no_pivots; /* the whole bracket fits: collect it */
        } else {
            double f = (br.T - br.wb) / br.w_in;
            pv = lad_pick_pivots(L->rsv[ch / 2], L->rsv_n[ch / 2], f < 0 ? 0 : f > 1 ? 1 : f);
        }
    }
    return srs_fail(L->ctx, SRS_E_LIMIT,
                    "LAD line search: weighted median not isolated after %d passes",
                    LAD_MAX_SELECT);
}

/* ---- certificate: directional derivatives along the edge rays --------- */

typedef struct {
    double ang;
    size_t k;
    int sg;
} lad_ray;

static int lad_ray_cmp(const void *pa, const void *pb)
{
    const lad_ray *a = pa, *b = pb;
    if (a->ang < b->ang) return -1;
    if (a->ang > b->ang) return 1;
    if (a->k != b->k) return a->k < b->k ? -1 : 1;
    return a->sg - b->sg;
}

typedef struct {
    double phi;  /* smallest directional derivative over unit edge rays */
    size_t k;    /* its row (SIZE_MAX: a half-plane midpoint, no row) */
    int sg;      /* its direction along the row's line: sg * perp(x_k) */
} lad_edge;

static void lad_edge_offer(lad_edge *best, double phi, size_t k, int sg)
{
    if (phi < best->phi) { best->phi = phi; best->k = k; best->sg = sg; }
}

/* A cheap sufficient certificate at a vertex with many zero rows (exact
 * fits): sum_Z |x_k.d| >= sum_Z (x_k.d)^2 / |x_k| = d^T M d >= lambda_min(M)
 * for unit d, so |S| < lambda_min(M) means every F'(b; d) > 0. */
static double lad_zonotope_radius(const lad *L)
{
    double m11 = L->zm[0], m12 = L->zm[1], m22 = L->zm[2];
    double h = 0.5 * (m11 - m22);
    double lam = 0.5 * (m11 + m22) - sqrt(h * h + m12 * m12);
    return lam > 0 ? lam * (1 - 1e-12) : 0;
}

/* F'(b; d) = -S.d + sum_{zero rows} |x_k.d| is linear on each sector between
 * consecutive zero-row lines, so its minimum over unit d is attained on an
 * edge ray (or inside a half-plane when all zero rows are parallel). A sweep
 * in angle order updates the sign pattern V = sum sign(x_k.d) x_k. */
/* Lists every zero row (a second pass, when the scan listed only some). */
static int lad_z_collect(lad *L, const double b[2], const size_t basis[2])
{
    L->z_len = 0;
    for (size_t k = 0; k < L->n; lad_row_done(L, k), k++) {
        double xa = L->x1[k], xb = L->x2[k];
        double r = L->y[k] - (xa * b[0] + xb * b[1]);
        if (!lad_is_zero(L, k, b, basis, r) || (xa == 0 && xb == 0)) continue;
        int rc = lad_z_push(L, k);
        if (rc) return rc;
    }
    L->passes++;
    return SRS_OK;
}

static int lad_sweep(lad *L, const double b[2], const size_t basis[2], const double S[2],
                     lad_edge *best)
{
    best->phi = INFINITY;
    best->k = SIZE_MAX;
    best->sg = 1;
    if (L->z_n == 0) {
        best->phi = -hypot(S[0], S[1]);
        return SRS_OK;
    }
    if (L->z_n > 2) {
        double rad = lad_zonotope_radius(L), ns = hypot(S[0], S[1]);
        if (ns < rad) {  /* certified without the sort; phi is a lower bound */
            best->phi = rad - ns;
            return SRS_OK;
        }
    }
    if (L->z_len < L->z_n) {
        int rc = lad_z_collect(L, b, basis);
        if (rc) return rc;
    }
    size_t m = 2 * L->z_len;
    lad_regions rg = lad_regions_of(L);
    lad_ray stack[LAD_STACK_RAYS], *ray = stack;
    if (m > LAD_STACK_RAYS && !(ray = srs_calloc(L->ctx, m, sizeof *ray))) return SRS_E_NOMEM;
    for (size_t i = 0; i < L->z_len; i++) {
        size_t k = L->z[i];
        lad_probe(L, &rg, k);
        double a = atan2(L->x1[k], -L->x2[k]);
        ray[2 * i] = (lad_ray){a, k, 1};
        ray[2 * i + 1] = (lad_ray){a <= 0 ? a + LAD_PI : a - LAD_PI, k, -1};
    }
    qsort(ray, m, sizeof *ray, lad_ray_cmp);
    double gap = ray[0].ang + 2 * LAD_PI - ray[m - 1].ang;
    double mid = ray[m - 1].ang + gap / 2, dm[2] = {cos(mid), sin(mid)};
    double V[2] = {0, 0};
    for (size_t i = 0; i < L->z_len; i++) {
        size_t k = L->z[i];
        lad_probe(L, &rg, k);
        double s = L->x1[k] * dm[0] + L->x2[k] * dm[1];
        if (s > 0) { V[0] += L->x1[k]; V[1] += L->x2[k]; }
        else if (s < 0) { V[0] -= L->x1[k]; V[1] -= L->x2[k]; }
    }
    if (gap >= LAD_PI - 1e-9)
        lad_edge_offer(best, (V[0] - S[0]) * dm[0] + (V[1] - S[1]) * dm[1], SIZE_MAX, 1);
    for (size_t j = 0; j < m; j++) {
        size_t k = ray[j].k;
        lad_probe(L, &rg, k);
        double xa = L->x1[k], xb = L->x2[k], nx = hypot(xa, xb);
        double e[2] = {-ray[j].sg * xb / nx, ray[j].sg * xa / nx};
        lad_edge_offer(best, (V[0] - S[0]) * e[0] + (V[1] - S[1]) * e[1], k, ray[j].sg);
        V[0] -= 2 * ray[j].sg * xa;
        V[1] -= 2 * ray[j].sg * xb;
        double next = j + 1 < m ? ray[j + 1].ang : ray[0].ang + 2 * LAD_PI;
        if (next - ray[j].ang >= LAD_PI - 1e-9) {
            double a = ray[j].ang + (next - ray[j].ang) / 2, u[2] = {cos(a), sin(a)};
            lad_edge_offer(best, (V[0] - S[0]) * u[0] + (V[1] - S[1]) * u[1], SIZE_MAX, 1);
        }
    }
    if (ray != stack) srs_free(L->ctx, ray);
    return SRS_OK;
}

/* ---- the fit ---------------------------------------------------------- */

/* Unit direction along row k's line, oriented by sg. */
static void lad_line_dir(const lad *L, size_t k, int sg, double d[2])
{
    double xa = L->x1[k], xb = L->x2[k], nx = hypot(xa, xb);
    d[0] = -sg * xb / nx;
    d[1] = sg * xa / nx;
}

/* What one optimisation produces (also on a subsample). */
typedef struct {
    double b[2];
    size_t basis[2];
    lad_point pt;     /* residual pass at b */
    lad_edge edge;    /* steepest edge at b */
    int rank, certified, iterations;
    int sub_iterations;  /* line searches on subsamples and reduced problems */
} lad_state;

static int lad_init(lad *L, srs_ctx *ctx, srs_store_pool *pool, const double *x1,
                    const double *x2, const double *y, size_t n, uint64_t seed)
{
    memset(L, 0, sizeof *L);
    L->ctx = ctx;
    L->pool = pool;
    srs_store *st[] = {&L->buf_st, &L->smp_st, &L->z_st};
    for (int i = 0; i < 3; i++) srs_store_alloc(ctx, pool, 0, st[i]);
    L->x1 = x1;
    L->x2 = x2;
    L->y = y;
    L->n = n;
    L->rng = seed;
    size_t cap = (size_t)(ctx->limits.mem_budget / 4 / sizeof(lad_item));
    if (cap < 16384) cap = 16384;
    L->buf_max = n < cap ? (n ? n : 1) : cap;
    if (n > LAD_COLLECT_ALL) {
        int rc = srs_store_alloc(ctx, pool, 4 * (size_t)LAD_SAMPLE * sizeof *L->smp, &L->smp_st);
        if (rc) return rc;
        L->smp = L->smp_st.data;
        memset(L->smp, 0, L->smp_st.bytes);
        for (int r = 0; r < 3; r++) L->rsv[r] = L->smp + (size_t)(r + 1) * LAD_SAMPLE;
    }
    return SRS_OK;
}

static void lad_release(lad *L)
{
    srs_free(L->ctx, L->part);
    srs_free(L->ctx, L->zr);
    srs_store_free(L->ctx, &L->smp_st);
    srs_store_free(L->ctx, &L->buf_st);
    srs_store_free(L->ctx, &L->z_st);
}

/* From beta_default to a first vertex: minimise along a descent direction
 * (one zero row), then along that row's line (a second, independent one).
 * rank 1 when every row is parallel to the first. */
static int lad_start(lad *L, const double bd[2], const lad_point *p0, size_t kmax,
                     lad_state *st)
{
    double d[2], t = 0;
    size_t k = SIZE_MAX;
    int found = 0, rc;
    double ns = hypot(p0->S[0], p0->S[1]);
    if (ns > 0) {
        d[0] = p0->S[0] / ns;
        d[1] = p0->S[1] / ns;
        if ((rc = lad_line_min(L, bd, d, &t, &k, &found))) return rc;
    }
    if (!found) {
        double nx = hypot(L->x1[kmax], L->x2[kmax]);
        d[0] = L->x1[kmax] / nx;
        d[1] = L->x2[kmax] / nx;
        if ((rc = lad_line_min(L, bd, d, &t, &k, &found))) return rc;
        if (!found)
            return srs_fail(L->ctx, SRS_E_GENERIC, "LAD: row %zu does not cross its own normal",
                            kmax);
    }
    st->b[0] = bd[0] + t * d[0];
    st->b[1] = bd[1] + t * d[1];
    st->basis[0] = k;
    st->basis[1] = SIZE_MAX;
    st->iterations++;
    lad_line_dir(L, k, 1, d);
    size_t k2 = SIZE_MAX;
    if ((rc = lad_line_min(L, st->b, d, &t, &k2, &found))) return rc;
    st->rank = 1;
    if (!found) return SRS_OK;
    double b2[2];
    if (lad_solve2(L, k, k2, b2)) {
        b2[0] = st->b[0] + t * d[0];
        b2[1] = st->b[1] + t * d[1];
    }
    st->b[0] = b2[0];
    st->b[1] = b2[1];
    st->basis[1] = k2;
    st->rank = 2;
    st->iterations++;
    return SRS_OK;
}

static int lad_optimize(lad *L, const double bd[2], const lad_point *p0, size_t kmax,
                        lad_state *st);

/* Residual pass and edge sweep at st's vertex: the certificate. */
static int lad_check(lad *L, lad_state *st)
{
    int rc = lad_scan(L, st->b, st->basis, &st->pt);
    if (!rc) rc = lad_sweep(L, st->b, st->basis, st->pt.S, &st->edge);
    if (!rc) st->certified = st->edge.phi >= -LAD_PTOL * L->sum_absx;
    return rc;
}

/* Vertex descent from st's vertex to the certified optimum (st->certified),
 * or to the last vertex when rounding stalls it or the (reduced) problem is
 * unbounded along an edge (st->certified = 0). `checked`: lad_check already
 * ran at st's vertex. */
static int lad_descend(lad *L, lad_state *st, int checked)
{
    int rc, stall = 0;
    double prevF = INFINITY;
    for (;; checked = 0) {
        if (!checked && (rc = lad_check(L, st))) return rc;
        if (st->certified) return SRS_OK;
        if (st->rank < 2 || st->edge.k == SIZE_MAX) return SRS_OK;
        /* F decreases strictly in exact arithmetic; a run of rounding-level
         * non-decreases means the tolerances are too tight for the data */
        stall = st->pt.F < prevF ? 0 : stall + 1;
        if (stall > 50) return SRS_OK;
        prevF = st->pt.F;
        if (st->iterations >= LAD_MAX_ITER)
            return srs_fail(L->ctx, SRS_E_LIMIT, "LAD fit: no optimum after %d vertex moves",
                            LAD_MAX_ITER);
        double d[2], t, b2[2];
        size_t m;
        int found;
        lad_line_dir(L, st->edge.k, st->edge.sg, d);
        if ((rc = lad_line_min(L, st->b, d, &t, &m, &found))) return rc;
        if (!found || lad_solve2(L, st->edge.k, m, b2)) return SRS_OK;
        st->b[0] = b2[0];
        st->b[1] = b2[1];
        st->basis[0] = st->edge.k;
        st->basis[1] = m;
        st->iterations++;
    }
}

/* Rows of a subsample or reduced problem, copied (x1, x2, y, original row). */
typedef struct {
    srs_store st;             /* x1 | x2 | y | idx */
    double *x1, *x2, *y;
    size_t *idx;
    size_t n, cap;
} lad_rows;

static int lad_rows_alloc(const lad *L, lad_rows *r, size_t cap)
{
    memset(r, 0, sizeof *r);
    size_t bytes;
    if (srs_mul_size(3 * sizeof *r->x1 + sizeof *r->idx, cap, &bytes))
        return srs_fail(L->ctx, SRS_E_NOMEM, "LAD: %zu scratch rows overflow size_t", cap);
    int rc = srs_store_alloc(L->ctx, L->pool, bytes, &r->st);
    if (rc) return rc;
    r->x1 = r->st.data;
    r->x2 = r->x1 + cap;
    r->y = r->x2 + cap;
    r->idx = (size_t *)(r->y + cap);
    r->cap = cap;
    return SRS_OK;
}

static void lad_rows_free(srs_ctx *ctx, lad_rows *r)
{
    srs_store_free(ctx, &r->st);
}

static inline void lad_rows_add(lad_rows *r, const lad *L, size_t k)
{
    r->x1[r->n] = L->x1[k];
    r->x2[r->n] = L->x2[k];
    r->y[r->n] = L->y[k];
    r->idx[r->n++] = k;
}

/* Band half-widths: the quantiles frac[i] of the distances |r_k| / |x_k|_1
 * of (up to 2^16 of) the subsample's rows to the subsample's optimum b. */
static int lad_band(lad *L, const lad_rows *sub, const double b[2], const double *frac,
                    double *delta, int nfrac)
{
    size_t m = sub->n < 65536 ? sub->n : 65536;
    lad_item *q = srs_calloc(L->ctx, m, sizeof *q);
    if (!q) return SRS_E_NOMEM;
    for (size_t i = 0; i < m; i++) {
        size_t k = m == sub->n ? i : (size_t)(lad_rand(L) % sub->n);
        double nx = fabs(sub->x1[k]) + fabs(sub->x2[k]);
        double r = fabs(sub->y[k] - (sub->x1[k] * b[0] + sub->x2[k] * b[1]));
        q[i] = (lad_item){nx > 0 ? r / nx : INFINITY, 1, k};
    }
    for (int i = 0; i < nfrac; i++) delta[i] = q[lad_wselect(L, q, m, frac[i] * (double)m)].t;
    srs_free(L->ctx, q);
    return SRS_OK;
}

/* One pass: rows whose line passes within delta of vertex b (|r_k| <=
 * delta |x_k|_1) are copied to `red`; the others are folded into red_G, the
 * sign pattern they have at b. *full = 1 when more than red->cap rows fall
 * inside the band. */
static void lad_fold_pass(lad *L, const double b[2], const size_t basis[2], double delta,
                          lad_rows *red, double red_G[2], int *full)
{
    double g0 = 0, g1 = 0;
    *full = 0;
    red->n = 0;
    for (size_t k = 0; k < L->n; lad_row_done(L, k), k++) {
        double xa = L->x1[k], xb = L->x2[k];
        double r = L->y[k] - (xa * b[0] + xb * b[1]);
        if (fabs(r) <= delta * (fabs(xa) + fabs(xb)) || k == basis[0] || k == basis[1]) {
            if (red->n == red->cap) { *full = 1; break; }
            lad_rows_add(red, L, k);
            continue;
        }
        double sg = copysign(1.0, r);
        g0 += sg * xa;
        g1 += sg * xb;
    }
    red_G[0] = g0 + L->G[0];
    red_G[1] = g1 + L->G[1];
    L->passes++;
}

/* Solves the reduced problem from the vertex (k0, k1) of the full one and
 * maps its final vertex back. It agrees with F wherever the folded rows keep
 * their signs and is <= F everywhere, so its optimum is F's optimum when the
 * full residual pass confirms it; otherwise the full descent goes on from a
 * vertex that is at least close. */
static int lad_reduced(lad *L, const lad_rows *red, const double G[2], size_t k0, size_t k1,
                       lad_state *st, int *ok)
{
    size_t i0 = SIZE_MAX, i1 = SIZE_MAX;
    for (size_t i = 0; i < red->n; i++) {
        if (red->idx[i] == k0) i0 = i;
        if (red->idx[i] == k1) i1 = i;
    }
    *ok = 0;
    if (i0 == SIZE_MAX || i1 == SIZE_MAX) return SRS_OK;
    lad R;
    lad_state rs;
    memset(&rs, 0, sizeof rs);
    int rc = lad_init(&R, L->ctx, L->pool, red->x1, red->x2, red->y, red->n, lad_rand(L));
    if (!rc) {
        R.G[0] = G[0];
        R.G[1] = G[1];
        for (size_t i = 0; i < red->n; i++) R.sum_absx += fabs(red->x1[i]) + fabs(red->x2[i]);
        R.sum_absx += fabs(G[0]) + fabs(G[1]);
        rs.basis[0] = i0;
        rs.basis[1] = i1;
        rs.rank = 2;
        if (!lad_solve2(&R, i0, i1, rs.b)) rc = lad_descend(&R, &rs, 0);
        st->sub_iterations += rs.iterations + rs.sub_iterations;
    }
    if (!rc) {
        st->basis[0] = red->idx[rs.basis[0]];
        st->basis[1] = red->idx[rs.basis[1]];
        *ok = !lad_solve2(L, st->basis[0], st->basis[1], st->b);
    }
    lad_release(&R);
    return rc;
}

/* Start vertex for a large fit (docs/spec/LAD.md, "Presolve"): the exact fit of
 * a stratified random subsample (1/16 of the rows, recursively) is a vertex
 * of the full problem close to its optimum. delta[i]: band half-widths that
 * keep about a fraction lad_fold_frac[i] of the rows. *ok = 0 when there is
 * nothing to start from. */
static const double lad_fold_frac[LAD_FOLDS] = {1.0 / 16, 1.0 / 4};

static int lad_subsample(lad *L, const double bd[2], lad_state *st, double *delta, int *ok)
{
    *ok = 0;
    size_t m = L->n / LAD_WARM_RATIO, lim = (size_t)(L->ctx->limits.mem_budget / 8 / 32);
    if (m > LAD_WARM_MAX) m = LAD_WARM_MAX;
    if (m > lim) m = lim;
    if (m < LAD_COLLECT_ALL) return SRS_OK;
    lad_rows sub;
    int rc = lad_rows_alloc(L, &sub, m);
    if (rc) return rc;
    for (size_t i = 0, done = 0; i < m; i++) {
        size_t lo = (size_t)((uint64_t)i * L->n / m), hi = (size_t)((uint64_t)(i + 1) * L->n / m);
        lad_rows_add(&sub, L, lo + (size_t)(lad_rand(L) % (hi - lo)));
        /* one row in 16 touches every page: a pass like the others */
        if (hi - done >= LAD_DROP) lad_behind(L, done, hi), done = hi;
    }
    lad S;
    lad_state ss;
    lad_point p0;
    double scale;
    size_t kmax;
    memset(&ss, 0, sizeof ss);
    rc = lad_init(&S, L->ctx, L->pool, sub.x1, sub.x2, sub.y, m, lad_rand(L));
    if (!rc) rc = lad_first_pass(&S, bd, &p0, &scale, &kmax);
    if (!rc && S.sum_absx > 0) rc = lad_optimize(&S, bd, &p0, kmax, &ss);
    st->sub_iterations += ss.iterations + ss.sub_iterations;
    if (!rc && ss.rank == 2 && ss.basis[0] != SIZE_MAX && ss.basis[1] != SIZE_MAX) {
        st->basis[0] = sub.idx[ss.basis[0]];
        st->basis[1] = sub.idx[ss.basis[1]];
        st->rank = 2;
        rc = lad_band(L, &sub, ss.b, lad_fold_frac, delta, LAD_FOLDS);
        *ok = !rc && !lad_solve2(L, st->basis[0], st->basis[1], st->b);
    }
    lad_release(&S);
    lad_rows_free(L->ctx, &sub);
    return rc;
}

/* One fold pass around st's vertex and the reduced fit; st moves to the
 * reduced optimum's vertex (unchanged when the band overflows). */
static int lad_fold(lad *L, double delta, size_t cap, lad_state *st)
{
    lad_rows red;
    int rc = lad_rows_alloc(L, &red, cap), full, ok = 0;
    if (rc) return rc;
    double G[2];
    size_t k0 = st->basis[0], k1 = st->basis[1];
    lad_fold_pass(L, st->b, st->basis, delta, &red, G, &full);
    if (!full) rc = lad_reduced(L, &red, G, k0, k1, st, &ok);
    lad_rows_free(L->ctx, &red);
    if (!ok) {
        st->basis[0] = k0;
        st->basis[1] = k1;
        if (lad_solve2(L, k0, k1, st->b) && !rc)
            rc = srs_fail(L->ctx, SRS_E_GENERIC, "LAD: basis rows %zu, %zu parallel", k0, k1);
    }
    return rc;
}

static int lad_optimize(lad *L, const double bd[2], const lad_point *p0, size_t kmax,
                        lad_state *st)
{
    int rc, ok = 0, checked = 0;
    double delta[LAD_FOLDS];
    st->basis[0] = st->basis[1] = SIZE_MAX;
    if (L->n >= LAD_WARM_MIN && (rc = lad_subsample(L, bd, st, delta, &ok))) return rc;
    if (ok) {
        /* reduced rows: up to 2x the expected count, within a quarter budget */
        size_t lim = (size_t)(L->ctx->limits.mem_budget / 4 / 32);
        /* when the full check fails the band was too narrow: widen, refold
         * around the reduced problem's last vertex */
        for (int fold = 0; fold < LAD_FOLDS && !st->certified; fold++) {
            double want = 2 * lad_fold_frac[fold] * (double)L->n;
            size_t cap = want < (double)lim ? (size_t)want : lim;
            if ((rc = lad_fold(L, delta[fold], cap, st)) || (rc = lad_check(L, st))) return rc;
            checked = 1;
        }
    } else if ((rc = lad_start(L, bd, p0, kmax, st))) {
        return rc;
    }
    return lad_descend(L, st, checked);
}

static void lad_finish(const lad *L, const lad_state *st, srs_lad2_result *res)
{
    const lad_point *pt = &st->pt;
    res->beta_opt[0] = st->b[0];
    res->beta_opt[1] = st->b[1];
    res->objective_opt = pt->F;
    res->basis[0] = st->basis[0];
    res->basis[1] = st->basis[1];
    res->n_zero = L->z_n;
    res->rank = st->rank;
    res->iterations = st->iterations;
    res->sub_iterations = st->sub_iterations;
    res->certified = st->certified;
    res->margin = st->edge.phi / L->sum_absx;
    res->unique = st->certified && st->rank == 2 && st->edge.phi > 2 * LAD_PTOL * L->sum_absx;
    res->w[0] = res->w[1] = NAN;
    if (L->z_n == 2 && st->basis[0] != SIZE_MAX && st->basis[1] != SIZE_MAX) {
        size_t i = st->basis[0], j = st->basis[1];
        double det = L->x1[i] * L->x2[j] - L->x1[j] * L->x2[i];
        if (det != 0) {
            res->w[0] = (-pt->S[0] * L->x2[j] + pt->S[1] * L->x1[j]) / det;
            res->w[1] = (-L->x1[i] * pt->S[1] + L->x2[i] * pt->S[0]) / det;
        }
    }
}

static int lad_run(lad *L, const double bd[2], double flat_tol, srs_lad2_result *res)
{
    lad_point p0 = {0, {0, 0}};
    lad_state st;
    double scale;
    size_t kmax;
    memset(&st, 0, sizeof st);
    int rc = lad_first_pass(L, bd, &p0, &scale, &kmax);
    if (rc) return rc;
    res->objective_at_default = p0.F;
    if (L->sum_absx == 0) {  /* F is constant: every beta is optimal */
        res->beta[0] = res->beta_opt[0] = bd[0];
        res->beta[1] = res->beta_opt[1] = bd[1];
        res->objective = res->objective_opt = p0.F;
        res->certified = res->flat = 1;
        return SRS_OK;
    }
    rc = lad_optimize(L, bd, &p0, kmax, &st);
    if (rc && rc != SRS_E_LIMIT) return rc;
    lad_finish(L, &st, res);
    double tol = flat_tol >= 0 ? flat_tol : LAD_FLAT_EPS * scale;
    if (tol < LAD_FLAT_REL * st.pt.F) tol = LAD_FLAT_REL * st.pt.F;
    res->flat = p0.F <= st.pt.F + tol;
    res->beta[0] = res->flat ? bd[0] : st.b[0];
    res->beta[1] = res->flat ? bd[1] : st.b[1];
    res->objective = res->flat ? p0.F : st.pt.F;
    return rc;
}

int srs_lad2_fit_pool(srs_ctx *ctx, srs_store_pool *pool, const double *x1, const double *x2,
                      const double *y, size_t n, const double beta_default[2],
                      double flat_abs_tol, srs_lad2_result *res)
{
    if (!res) return srs_fail(ctx, SRS_E_ARG, "srs_lad2_fit: result pointer is NULL");
    memset(res, 0, sizeof *res);
    res->basis[0] = res->basis[1] = SIZE_MAX;
    res->w[0] = res->w[1] = NAN;
    if (n > 0 && (!x1 || !x2 || !y))
        return srs_fail(ctx, SRS_E_ARG, "srs_lad2_fit: NULL row array with n = %zu", n);
    double bd[2] = {0, 0};
    if (beta_default) { bd[0] = beta_default[0]; bd[1] = beta_default[1]; }
    if (!isfinite(bd[0]) || !isfinite(bd[1]))
        return srs_fail(ctx, SRS_E_ARG, "srs_lad2_fit: beta_default not finite");
    srs_store_pool heap;
    if (!pool) {
        srs_store_pool_init(&heap, UINT64_MAX); /* no budget given: the heap, as malloc */
        pool = &heap;
    }
    lad L;
    int rc = lad_init(&L, ctx, pool, x1, x2, y, n, 0x5EED1AD5EED1AD00ull);
    if (!rc) rc = lad_run(&L, bd, flat_abs_tol, res);
    res->passes = L.passes;
    lad_release(&L);
    return rc;
}

int srs_lad2_fit_tol(srs_ctx *ctx, const double *x1, const double *x2, const double *y,
                     size_t n, const double beta_default[2], double flat_abs_tol,
                     srs_lad2_result *res)
{
    return srs_lad2_fit_pool(ctx, NULL, x1, x2, y, n, beta_default, flat_abs_tol, res);
}

int srs_lad2_fit(srs_ctx *ctx, const double *x1, const double *x2, const double *y, size_t n,
                 const double beta_default[2], srs_lad2_result *res)
{
    return srs_lad2_fit_tol(ctx, x1, x2, y, n, beta_default, -1.0, res);
}
