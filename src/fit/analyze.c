/*
 * analyze.c -- classical and optimized forward side by side, entropy tables
 * and totals (see analyze.h, docs/spec/ANALYZE.md).
 */
#include "fit/analyze.h"

#include "pass/ranks.h"
#include "fit/entropy.h"

#include <math.h>
#include <string.h>

void srs_analyze_defaults(srs_analyze_opts *o)
{
    memset(o, 0, sizeof *o);
    o->bits = 12;
}

/* ---- statistics of one level's coefficients -------------------------------- */

/* Per face range (slot f0): histograms of the three components; per face:
 * L1 partial sums, reduced in face order afterwards. */
typedef struct {
    const srs_basemesh *m;
    unsigned j;
    const double *coef;
    double q;
    srs_histo *h;   /* 3 per face slot */
    double *l1;     /* 3 per face */
} stats_arg;

/* Symbols in [-STATS_HALF, STATS_HALF] (nearly all of them) are counted in
 * a direct table and added to the histogram once per distinct value at the
 * end of the range; counts, and so the entropy, are the same as adding each
 * symbol, without a hash probe per coefficient. */
#define STATS_HALF 2048
#define STATS_BINS (2 * STATS_HALF + 1)

static int stats_flush(srs_ctx *ctx, srs_histo *h, const uint64_t *bins)
{
    for (int c = 0; c < 3; c++)
        for (int64_t s = 0; s < STATS_BINS; s++) {
            uint64_t n = bins[(size_t)c * STATS_BINS + (size_t)s];
            if (n && srs_histo_add(ctx, &h[c], s - STATS_HALF, n))
                return srs_fail(ctx, SRS_E_NOMEM, "analyze: out of memory for histograms");
        }
    return SRS_OK;
}

static int stats_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const stats_arg *a = arg;
    srs_histo *h = a->h + 3 * (size_t)f0;
    uint64_t *bins = srs_calloc(ctx, 3 * (size_t)STATS_BINS, sizeof *bins);
    if (!bins) return srs_fail(ctx, SRS_E_NOMEM, "analyze: out of memory for histograms");
    for (uint32_t f = f0; f < f1; f++) {
        uint64_t k = srs_patch_level_start(a->m, a->j, f), e = srs_patch_level_start(a->m, a->j, f + 1);
        double s[3] = {0, 0, 0};
        for (; k < e; k++) {
            if (k % SRS_RSS_STRIDE == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
            for (int c = 0; c < 3; c++) {
                double v = a->coef[3 * k + c];
                s[c] += fabs(v);
                int64_t sym = srs_quantize(v, a->q);
                if (sym >= -STATS_HALF && sym <= STATS_HALF) {
                    bins[(size_t)c * STATS_BINS + (size_t)(sym + STATS_HALF)]++;
                } else if (srs_histo_add(ctx, &h[c], sym, 1)) {
                    srs_free(ctx, bins);
                    return srs_fail(ctx, SRS_E_NOMEM, "analyze: out of memory for histograms");
                }
            }
        }
        memcpy(a->l1 + 3 * (size_t)f, s, sizeof s);
    }
    int rc = stats_flush(ctx, h, bins);
    srs_free(ctx, bins);
    return rc;
}

/* The histogram of every process: the (symbol, count) pairs of each
 * process's h concatenated on every process and added up (exact counts,
 * so the order does not matter; the entropy sums in symbol order). */
static int histo_all(srs_ctx *ctx, srs_histo *h, int rc)
{
    int64_t *pairs = NULL, *all = NULL;
    size_t n = 0, bytes = 0;
    if (!rc && h->used) {
        pairs = srs_malloc(ctx, h->used * 2 * sizeof *pairs);
        if (!pairs) rc = SRS_E_NOMEM;
        for (size_t i = 0; pairs && i < h->cap; i++)
            if (h->counts[i]) pairs[2 * n] = h->keys[i], pairs[2 * n + 1] = (int64_t)h->counts[i], n++;
    }
    rc = srs_ranks_allgather_bytes(ctx, pairs, n * 2 * sizeof *pairs, (void **)&all, &bytes, rc);
    srs_free(ctx, pairs);
    if (rc) return rc;
    srs_histo_free(ctx, h);
    memset(h, 0, sizeof *h);
    for (size_t i = 0; i < bytes / (2 * sizeof *all) && !rc; i++)
        rc = srs_histo_add(ctx, h, all[2 * i], (uint64_t)all[2 * i + 1]);
    srs_free(ctx, all);
    return rc ? srs_fail(ctx, SRS_E_NOMEM, "analyze: out of memory for histograms") : SRS_OK;
}

static int level_stats(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *coef,
                       double q, srs_analyze_coefs *out)
{
    memset(out, 0, sizeof *out);
    srs_histo *h = srs_calloc(ctx, 3 * (size_t)m->nf, sizeof *h);
    double *l1 = srs_calloc(ctx, 3 * (size_t)m->nf, sizeof *l1);
    stats_arg a = {m, j, coef, q, h, l1};
    int rc = h && l1 ? srs_parallel_faces(ctx, m->nf, stats_task, &a) : SRS_E_NOMEM;
    srs_histo tot[3];
    memset(tot, 0, sizeof tot);
    for (size_t i = 0; h && i < 3 * (size_t)m->nf; i++) {
        if (!rc && h[i].total) rc = srs_histo_merge(ctx, &tot[i % 3], &h[i]);
        srs_histo_free(ctx, &h[i]);
    }
    for (int c = 0; c < 3; c++) rc = histo_all(ctx, &tot[c], rc);
    rc = srs_ranks_faces_allgather(ctx, m->nf, 3 * sizeof *l1, l1, rc);
    for (int c = 0; c < 3; c++) {
        if (!rc) {
            out->entropy[c] = srs_histo_entropy(ctx, &tot[c]);
            out->symbols[c] = tot[c].used;
            for (uint32_t f = 0; f < m->nf; f++) out->l1[c] += l1[3 * (size_t)f + c];
        }
        srs_histo_free(ctx, &tot[c]);
    }
    srs_free(ctx, h);
    srs_free(ctx, l1);
    return rc;
}

/* ---- the level hook of both runs -------------------------------------------- */

typedef struct {
    srs_analyze_report *rep;
    const srs_analyze_opts *o;
    int scheme;   /* SRS_AN_* */
    unsigned N;
} an_state;

static int an_level(void *opaque, srs_ctx *ctx, srs_store_pool *pool, const srs_basemesh *m,
                    unsigned j, const srs_lift_bufs *b, srs_lift_params *p, srs_lift_stats *st)
{
    an_state *s = opaque;
    srs_analyze_report *r = s->rep;
    srs_analyze_level *L = &r->level[j];
    if (j == s->N && s->scheme == SRS_AN_CLASSICAL) {
        double lo[3], hi[3], d2 = 0;
        int rc = srs_optimize_bbox(ctx, m, j, b->coarse, b->coef, lo, hi);
        if (rc) return rc;
        for (int c = 0; c < 3; c++) d2 += (hi[c] - lo[c]) * (hi[c] - lo[c]);
        r->diag = sqrt(d2);
        r->step = s->o->step > 0 ? s->o->step : ldexp(r->diag, -(int)r->bits);
        if (!(r->step > 0) || !isfinite(r->step))
            return srs_fail(ctx, SRS_E_ARG, "analyze: quantization step %g (bounding-box diagonal %g)",
                            r->step, r->diag);
    }
    int rc;
    if (s->scheme == SRS_AN_CLASSICAL) {
        *p = srs_lift_classical();
        rc = srs_lift_forward(ctx, m, j, p, b, st);
    } else {
        rc = srs_optimize_level(ctx, pool, m, j, b, NULL, p, &L->opt, st);
        L->optimizable = L->opt.optimizable;
    }
    L->count = srs_level_new_count(m, j);
    if (!rc) rc = level_stats(ctx, m, j, b->coef, r->step, &L->s[s->scheme]);
    return rc;
}

static int discard(void *opaque, const void *buf, size_t len)
{
    (void)opaque, (void)buf, (void)len;
    return SRS_OK;
}

int srs_analyze(srs_ctx *ctx, srs_file *in, const srs_analyze_opts *o, srs_analyze_report *rep)
{
    srs_analyze_opts def;
    srs_analyze_defaults(&def);
    if (!o) o = &def;
    memset(rep, 0, sizeof *rep);
    int rc = srs_file_require_kind(in, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    if (o->step < 0 || !isfinite(o->step) || (o->step == 0 && o->bits > 60))
        return srs_fail(ctx, SRS_E_ARG, "analyze: bad quantization (step %g, bits %u)", o->step,
                        o->bits);
    const srs_basemesh *m = srs_file_mesh(in);
    rep->levels = srs_file_desc(in)->levels;
    rep->vertices = srs_level_vertex_count(m, rep->levels);
    rep->base_vertices = m->nv;
    rep->base_faces = m->nf;
    rep->bits = o->step > 0 ? 0 : (o->bits ? o->bits : 12);
    srs_sink none = {discard, NULL};
    for (int k = 0; k < 2 && !rc; k++) {
        an_state s = {rep, o, k, rep->levels};
        srs_transform_opts xo = srs_transform_defaults();
        xo.level_fn = an_level;
        xo.no_output = 1;
        xo.level_opaque = &s;
        xo.stage = k == SRS_AN_CLASSICAL ? "analyze classical vertices" : "analyze optimized vertices";
        rc = srs_transform_forward(ctx, in, none, &xo, &rep->xf[k]);
    }
    if (rc) return rc;
    if (rep->levels == 0) {
        /* no level hook ran: the diagonal of M^0 alone */
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, d2 = 0;
        for (uint32_t v = 0; v < m->nv; v++)
            for (int c = 0; c < 3; c++) {
                double x = m->pos[3 * (size_t)v + c];
                lo[c] = x < lo[c] ? x : lo[c];
                hi[c] = x > hi[c] ? x : hi[c];
            }
        for (int c = 0; c < 3 && m->nv; c++) d2 += (hi[c] - lo[c]) * (hi[c] - lo[c]);
        rep->diag = sqrt(d2);
        rep->step = o->step > 0 ? o->step : ldexp(rep->diag, -(int)rep->bits);
    }
    for (int k = 0; k < 2; k++) {
        for (unsigned j = 1; j <= rep->levels; j++)
            for (int c = 0; c < 3; c++)
                rep->total_bits[k] += (double)rep->level[j].count * rep->level[j].s[k].entropy[c];
        rep->bpv[k] = rep->vertices ? rep->total_bits[k] / (double)rep->vertices : 0;
    }
    rep->reduction =
        rep->total_bits[0] > 0 ? (rep->total_bits[0] - rep->total_bits[1]) / rep->total_bits[0] : 0;
    rep->base_bits = 64.0 * 3.0 * m->nv;
    rep->side_bits = 64.0 * 5.0 * rep->levels;
    return SRS_OK;
}
