/*
 * lad.c -- exact two-feature L1 regression by vertex descent (docs/LAD.md).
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
#include "lad.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Tolerances, relative to the magnitudes involved (docs/LAD.md, "Tolerances"). */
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

#define LAD_PI 3.14159265358979323846

typedef struct {
    double t, w;
    size_t k;
} lad_item;

typedef struct {
    srs_ctx *ctx;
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
    size_t *z;                /* zero-residual rows at the current vertex */
    size_t z_n, z_cap;
    double sum_absx;
    int passes;
} lad;

/* ---- small helpers ---------------------------------------------------- */

static uint64_t lad_rand(lad *L)
{
    uint64_t z = (L->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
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
    *t = (L->y[k] - (xa * b[0] + xb * b[1])) / a;
    *w = fabs(a);
    return 1;
}

double srs_lad2_objective(const double *x1, const double *x2, const double *y, size_t n,
                          const double beta[2])
{
    double total = 0;
    for (size_t k0 = 0; k0 < n; k0 += LAD_BLOCK) {
        size_t k1 = n - k0 > LAD_BLOCK ? k0 + LAD_BLOCK : n;
        double part = 0;
        for (size_t k = k0; k < k1; k++) part += fabs(y[k] - (x1[k] * beta[0] + x2[k] * beta[1]));
        total += part;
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
    if (L->z_n == L->z_cap) {
        size_t cap = L->z_cap ? 2 * L->z_cap : 64;
        size_t *nz = srs_realloc(L->ctx, L->z, L->z_cap * sizeof *nz, cap * sizeof *nz);
        if (!nz) return SRS_E_NOMEM;
        L->z = nz;
        L->z_cap = cap;
    }
    L->z[L->z_n++] = k;
    return SRS_OK;
}

/* ---- passes over the rows --------------------------------------------- */

typedef struct {
    double F;        /* objective */
    double S[2];     /* sum of sign(r_k) x_k over the non-zero rows */
} lad_point;

/* Validates the rows and measures what the fit needs at beta_default. */
static int lad_first_pass(lad *L, const double b[2], lad_point *pt, double *scale,
                          size_t *kmax)
{
    double F = 0, S0 = 0, S1 = 0, sc = 0, ax = 0, best = -1;
    *kmax = SIZE_MAX;
    for (size_t k0 = 0; k0 < L->n; k0 += LAD_BLOCK) {
        size_t k1 = L->n - k0 > LAD_BLOCK ? k0 + LAD_BLOCK : L->n;
        double f = 0, s0 = 0, s1 = 0, c = 0, a = 0;
        for (size_t k = k0; k < k1; k++) {
            double xa = L->x1[k], xb = L->x2[k], yk = L->y[k];
            if (!(fabs(xa) <= LAD_MAXVAL && fabs(xb) <= LAD_MAXVAL && fabs(yk) <= LAD_MAXVAL))
                return srs_fail(L->ctx, SRS_E_ARG,
                                "LAD row %zu: value not finite or beyond 1e150 (%g, %g, %g)", k,
                                xa, xb, yk);
            double r = yk - (xa * b[0] + xb * b[1]);
            double s = fabs(yk) + fabs(xa * b[0]) + fabs(xb * b[1]);
            double nx = fabs(xa) + fabs(xb);
            f += fabs(r);
            c += s;
            a += nx;
            if (nx > best) { best = nx; *kmax = k; }
            if (fabs(r) <= LAD_ZTOL * s) continue;
            if (r > 0) { s0 += xa; s1 += xb; }
            else { s0 -= xa; s1 -= xb; }
        }
        F += f; S0 += s0; S1 += s1; sc += c; ax += a;
    }
    pt->F = F;
    pt->S[0] = S0;
    pt->S[1] = S1;
    *scale = sc;
    L->sum_absx = ax;
    L->passes++;
    return SRS_OK;
}

/* Residual pass at vertex b: objective, sign sum S over the non-zero rows and
 * the zero rows (basis rows always count as zero). */
static int lad_scan(lad *L, const double b[2], const size_t basis[2], lad_point *pt)
{
    double F = 0, S0 = 0, S1 = 0;
    L->z_n = 0;
    for (size_t k0 = 0; k0 < L->n; k0 += LAD_BLOCK) {
        size_t k1 = L->n - k0 > LAD_BLOCK ? k0 + LAD_BLOCK : L->n;
        double f = 0, s0 = 0, s1 = 0;
        for (size_t k = k0; k < k1; k++) {
            double xa = L->x1[k], xb = L->x2[k];
            double r = L->y[k] - (xa * b[0] + xb * b[1]);
            f += fabs(r);
            if (fabs(r) <= LAD_ZTOL * (fabs(L->y[k]) + fabs(xa * b[0]) + fabs(xb * b[1])) ||
                k == basis[0] || k == basis[1]) {
                /* a zero row with x = 0 changes nothing anywhere */
                if (xa == 0 && xb == 0) continue;
                int rc = lad_z_push(L, k);
                if (rc) return rc;
                continue;
            }
            if (r > 0) { s0 += xa; s1 += xb; }
            else { s0 -= xa; s1 -= xb; }
        }
        F += f; S0 += s0; S1 += s1;
    }
    pt->F = F;
    pt->S[0] = S0;
    pt->S[1] = S1;
    L->passes++;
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

typedef struct {
    int has1, has2;
    double p1, p2;
} lad_pivots;

/* Pivots bracketing the weighted quantile f of the bracket, from a uniform
 * sample: quantiles f -+ delta, delta about four standard errors. */
static lad_pivots lad_pick_pivots(lad_item *s, size_t m, double f)
{
    lad_pivots pv = {0, 0, 0, 0};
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
    return pv;
}

typedef struct {
    int has_lo, has_hi;
    double lo, hi;   /* open bracket holding the median */
    double wb;       /* weight of the breakpoints at or below lo */
    double T;        /* half the total weight */
    double w_in;     /* weight inside the bracket */
    size_t n_in;     /* breakpoints inside the bracket */
} lad_bracket;

typedef struct {
    double W[5];
    size_t cnt[5];
    size_t first[5];   /* first row of classes 1 and 3 (the pivots) */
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
        lad_item *nb = srs_realloc(L->ctx, L->buf, L->buf_cap * sizeof *nb, cap * sizeof *nb);
        if (!nb) { *err = SRS_E_NOMEM; return 1; }
        L->buf = nb;
        L->buf_cap = cap;
    }
    L->buf[at] = *it;
    return 0;
}

/* One selection pass: sorts the breakpoints inside the bracket into five
 * classes (< p1, = p1, between, = p2, > p2), collects the middle one. */
static int lad_classify(lad *L, const double b[2], const double d[2], const lad_bracket *br,
                        const lad_pivots *pv, int sample, lad_classes *out)
{
    int err = SRS_OK;
    memset(out, 0, sizeof *out);
    for (int c = 0; c < 5; c++) out->first[c] = SIZE_MAX;
    if (sample)
        for (int r = 0; r < 3; r++) L->rsv_n[r] = 0, L->rsv_seen[r] = 0;
    for (size_t k = 0; k < L->n; k++) {
        lad_item it;
        if (!lad_brk(L, k, b, d, &it.t, &it.w)) continue;
        if (br->has_lo && !(it.t > br->lo)) continue;
        if (br->has_hi && !(it.t < br->hi)) continue;
        it.k = k;
        int c;
        if (pv->has1 && it.t < pv->p1) c = 0;
        else if (pv->has1 && it.t == pv->p1) c = 1;
        else if (!pv->has2 || it.t < pv->p2) c = 2;
        else if (it.t == pv->p2) c = 3;
        else c = 4;
        out->W[c] += it.w;
        if (out->first[c] == SIZE_MAX) out->first[c] = k;
        if (c == 2 && !out->overflow) {
            out->overflow = lad_buf_store(L, out->cnt[2], &it, &err);
            if (err) return err;
        }
        out->cnt[c]++;
        if (sample && !(c & 1)) lad_reservoir(L, c / 2, &it);
    }
    L->passes++;
    return SRS_OK;
}

/* Minimises F exactly along the whole line b + t d (|d| = 1): the weighted
 * median of the breakpoints. *k: the row of the chosen breakpoint, *t its
 * parameter; *found = 0 when no row crosses the line. */
static int lad_line_min(lad *L, const double b[2], const double d[2], double *t, size_t *k,
                        int *found)
{
    lad_bracket br = {0, 0, 0, 0, 0, 0, 0, 0};
    lad_pivots pv = {0, 0, 0, 0};
    int big = L->n > L->buf_max;
    *found = 0;
    if (L->n > LAD_COLLECT_ALL) {
        L->smp_n = 0;
        for (int s = 0; s < LAD_SAMPLE; s++) {
            lad_item it;
            it.k = (size_t)(lad_rand(L) % L->n);
            if (lad_brk(L, it.k, b, d, &it.t, &it.w)) L->smp[L->smp_n++] = it;
        }
        pv = lad_pick_pivots(L->smp, L->smp_n, 0.5);
    }
    for (int pass = 0; pass < LAD_MAX_SELECT; pass++) {
        lad_classes cl;
        int rc = lad_classify(L, b, d, &br, &pv, big, &cl);
        if (rc) return rc;
        if (pass == 0) {
            size_t cnt = 0;
            double W = 0;
            for (int q = 0; q < 5; q++) { cnt += cl.cnt[q]; W += cl.W[q]; }
            if (cnt == 0) return SRS_OK;
            br.T = W / 2;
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
        if (ch == 0) { br.has_hi = 1; br.hi = pv.p1; }
        else if (ch == 4) { br.has_lo = 1; br.lo = pv.p2; }
        else {
            if (pv.has1) { br.has_lo = 1; br.lo = pv.p1; }
            if (pv.has2) { br.has_hi = 1; br.hi = pv.p2; }
        }
        br.wb = c;
        br.w_in = cl.W[ch];
        br.n_in = cl.cnt[ch];
        if (!big || br.n_in <= L->buf_max) {
            pv.has1 = pv.has2 = 0; /* the whole bracket fits: collect it */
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

/* F'(b; d) = -S.d + sum_{zero rows} |x_k.d| is linear on each sector between
 * consecutive zero-row lines, so its minimum over unit d is attained on an
 * edge ray (or inside a half-plane when all zero rows are parallel). A sweep
 * in angle order updates the sign pattern V = sum sign(x_k.d) x_k. */
static int lad_sweep(lad *L, const double S[2], lad_edge *best)
{
    best->phi = INFINITY;
    best->k = SIZE_MAX;
    best->sg = 1;
    if (L->z_n == 0) {
        best->phi = -hypot(S[0], S[1]);
        return SRS_OK;
    }
    size_t m = 2 * L->z_n;
    lad_ray stack[LAD_STACK_RAYS], *ray = stack;
    if (m > LAD_STACK_RAYS && !(ray = srs_calloc(L->ctx, m, sizeof *ray))) return SRS_E_NOMEM;
    for (size_t i = 0; i < L->z_n; i++) {
        size_t k = L->z[i];
        double a = atan2(L->x1[k], -L->x2[k]);
        ray[2 * i] = (lad_ray){a, k, 1};
        ray[2 * i + 1] = (lad_ray){a <= 0 ? a + LAD_PI : a - LAD_PI, k, -1};
    }
    qsort(ray, m, sizeof *ray, lad_ray_cmp);
    double gap = ray[0].ang + 2 * LAD_PI - ray[m - 1].ang;
    double mid = ray[m - 1].ang + gap / 2, dm[2] = {cos(mid), sin(mid)};
    double V[2] = {0, 0};
    for (size_t i = 0; i < L->z_n; i++) {
        size_t k = L->z[i];
        double s = L->x1[k] * dm[0] + L->x2[k] * dm[1];
        if (s > 0) { V[0] += L->x1[k]; V[1] += L->x2[k]; }
        else if (s < 0) { V[0] -= L->x1[k]; V[1] -= L->x2[k]; }
    }
    if (gap >= LAD_PI - 1e-9)
        lad_edge_offer(best, (V[0] - S[0]) * dm[0] + (V[1] - S[1]) * dm[1], SIZE_MAX, 1);
    for (size_t j = 0; j < m; j++) {
        size_t k = ray[j].k;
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

/* From beta_default to a first vertex: minimise along a descent direction
 * (one zero row), then along that row's line (a second, independent one).
 * Returns the rank seen: 1 when every row is parallel to the first. */
static int lad_start(lad *L, const double bd[2], const lad_point *p0, size_t kmax,
                     double b[2], size_t basis[2], int *rank, int *iters)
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
        lad_line_dir(L, kmax, 1, d);  /* perp(x_kmax) turned back onto x_kmax: */
        double tmp = d[0];
        d[0] = d[1];
        d[1] = -tmp;
        if ((rc = lad_line_min(L, bd, d, &t, &k, &found))) return rc;
        if (!found) return srs_fail(L->ctx, SRS_E_GENERIC, "LAD: row %zu does not cross its own normal", kmax);
    }
    b[0] = bd[0] + t * d[0];
    b[1] = bd[1] + t * d[1];
    basis[0] = k;
    basis[1] = SIZE_MAX;
    ++*iters;
    lad_line_dir(L, k, 1, d);
    size_t k2 = SIZE_MAX;
    if ((rc = lad_line_min(L, b, d, &t, &k2, &found))) return rc;
    *rank = 1;
    if (!found) return SRS_OK;
    double b2[2];
    if (lad_solve2(L, k, k2, b2)) {
        b2[0] = b[0] + t * d[0];
        b2[1] = b[1] + t * d[1];
    }
    b[0] = b2[0];
    b[1] = b2[1];
    basis[1] = k2;
    *rank = 2;
    ++*iters;
    return SRS_OK;
}

static void lad_finish(const lad *L, const double b[2], const size_t basis[2], const lad_point *pt,
                       const lad_edge *edge, int certified, srs_lad2_result *res)
{
    res->beta_opt[0] = b[0];
    res->beta_opt[1] = b[1];
    res->objective_opt = pt->F;
    res->basis[0] = basis[0];
    res->basis[1] = basis[1];
    res->n_zero = L->z_n;
    res->certified = certified;
    res->margin = edge->phi / L->sum_absx;
    res->unique = certified && res->rank == 2 && edge->phi > 2 * LAD_PTOL * L->sum_absx;
    res->w[0] = res->w[1] = NAN;
    if (L->z_n == 2 && basis[0] != SIZE_MAX && basis[1] != SIZE_MAX) {
        size_t i = basis[0], j = basis[1];
        double det = L->x1[i] * L->x2[j] - L->x1[j] * L->x2[i];
        if (det != 0) {
            res->w[0] = (-pt->S[0] * L->x2[j] + pt->S[1] * L->x1[j]) / det;
            res->w[1] = (-L->x1[i] * pt->S[1] + L->x2[i] * pt->S[0]) / det;
        }
    }
}

static int lad_run(lad *L, const double bd[2], double flat_tol, srs_lad2_result *res)
{
    lad_point p0 = {0, {0, 0}}, pt = {0, {0, 0}};
    double scale, b[2];
    size_t kmax, basis[2] = {SIZE_MAX, SIZE_MAX};
    int rc = lad_first_pass(L, bd, &p0, &scale, &kmax);
    if (rc) return rc;
    res->objective_at_default = p0.F;
    if (L->sum_absx == 0) {  /* F is constant: every beta is optimal */
        res->beta[0] = res->beta_opt[0] = bd[0];
        res->beta[1] = res->beta_opt[1] = bd[1];
        res->objective = res->objective_opt = p0.F;
        res->certified = res->flat = 1;
        res->n_zero = 0;
        return SRS_OK;
    }
    if ((rc = lad_start(L, bd, &p0, kmax, b, basis, &res->rank, &res->iterations))) return rc;
    lad_edge edge;
    int certified = 0, stall = 0;
    double prevF = INFINITY;
    for (;;) {
        if ((rc = lad_scan(L, b, basis, &pt))) return rc;
        if ((rc = lad_sweep(L, pt.S, &edge))) return rc;
        if (edge.phi >= -LAD_PTOL * L->sum_absx) { certified = 1; break; }
        if (res->rank < 2 || edge.k == SIZE_MAX) break;
        /* F decreases strictly in exact arithmetic; a run of rounding-level
         * non-decreases means the tolerances are too tight for the data */
        stall = pt.F < prevF ? 0 : stall + 1;
        if (stall > 50) break;
        prevF = pt.F;
        if (res->iterations >= LAD_MAX_ITER) {
            lad_finish(L, b, basis, &pt, &edge, 0, res);
            return srs_fail(L->ctx, SRS_E_LIMIT, "LAD fit: no optimum after %d vertex moves",
                            LAD_MAX_ITER);
        }
        double d[2], t, b2[2];
        size_t m;
        int found;
        lad_line_dir(L, edge.k, edge.sg, d);
        if ((rc = lad_line_min(L, b, d, &t, &m, &found))) return rc;
        if (!found || lad_solve2(L, edge.k, m, b2)) break;
        b[0] = b2[0];
        b[1] = b2[1];
        basis[0] = edge.k;
        basis[1] = m;
        res->iterations++;
    }
    lad_finish(L, b, basis, &pt, &edge, certified, res);
    double tol = flat_tol >= 0 ? flat_tol : LAD_FLAT_EPS * scale;
    if (tol < LAD_FLAT_REL * pt.F) tol = LAD_FLAT_REL * pt.F;
    res->flat = p0.F <= pt.F + tol;
    res->beta[0] = res->flat ? bd[0] : b[0];
    res->beta[1] = res->flat ? bd[1] : b[1];
    res->objective = res->flat ? p0.F : pt.F;
    return SRS_OK;
}

int srs_lad2_fit_tol(srs_ctx *ctx, const double *x1, const double *x2, const double *y,
                     size_t n, const double beta_default[2], double flat_abs_tol,
                     srs_lad2_result *res)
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
    lad L;
    memset(&L, 0, sizeof L);
    L.ctx = ctx;
    L.x1 = x1;
    L.x2 = x2;
    L.y = y;
    L.n = n;
    L.rng = 0x5EED1AD5EED1AD00ull;
    size_t cap = (size_t)(ctx->limits.mem_budget / 4 / sizeof(lad_item));
    if (cap < 65536) cap = 65536;
    L.buf_max = n < cap ? (n ? n : 1) : cap;
    if (n > LAD_COLLECT_ALL) {
        if (!(L.smp = srs_calloc(ctx, 4 * (size_t)LAD_SAMPLE, sizeof *L.smp))) return SRS_E_NOMEM;
        for (int r = 0; r < 3; r++) L.rsv[r] = L.smp + (size_t)(r + 1) * LAD_SAMPLE;
    }
    int rc = lad_run(&L, bd, flat_abs_tol, res);
    res->passes = L.passes;
    srs_free(ctx, L.smp);
    srs_free(ctx, L.buf);
    srs_free(ctx, L.z);
    return rc;
}

int srs_lad2_fit(srs_ctx *ctx, const double *x1, const double *x2, const double *y, size_t n,
                 const double beta_default[2], srs_lad2_result *res)
{
    return srs_lad2_fit_tol(ctx, x1, x2, y, n, beta_default, -1.0, res);
}
