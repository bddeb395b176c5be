/*
 * transform.c -- the level loop over a whole mesh: .srm -> .srw (forward) and
 * back (inverse), see transform.h. The flat level arrays and the per-level
 * coefficients live in stores (store.h) drawn from one pool per run, so the
 * memory budget covers all of them.
 */
#include "pass/transform.h"

#include "core/budget.h"
#include "pass/level_io.h"
#include "pass/transform_write.h"

#include <string.h>

srs_transform_opts srs_transform_defaults(void)
{
    srs_transform_opts o;
    memset(&o, 0, sizeof o);
    o.scalar = 8;
    return o;
}

/* ---- working arrays ------------------------------------------------------ */

/* The level arrays of a run: A and C alternate as fine / coarse (A holds
 * M^N, C M^{N-1}; each later level fits in the one just released). */
typedef struct {
    srs_budget bud; /* the pool and the guard; the input's mapping registered */
    srs_store A, C, PT;
    srs_store coef[SRS_MAX_LEVELS + 1];
} work;

/* One budget for the run (core/budget.h); the input file is one of the
 * mappings its guard may drop. */
static void work_init(srs_ctx *ctx, work *wk, const srs_file *in)
{
    memset(wk, 0, sizeof *wk);
    srs_budget_begin(ctx, &wk->bud);
    const void *map;
    size_t len;
    srs_file_mapping(in, &map, &len);
    srs_budget_add_map(&wk->bud, map, len);
    srs_store *all[] = {&wk->A, &wk->C, &wk->PT};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) srs_store_alloc(ctx, &wk->bud.pool, 0, all[i]);
    for (unsigned l = 0; l <= SRS_MAX_LEVELS; l++)
        srs_store_alloc(ctx, &wk->bud.pool, 0, &wk->coef[l]);
}

static void work_free(srs_ctx *ctx, work *wk)
{
    srs_store_free(ctx, &wk->A);
    srs_store_free(ctx, &wk->C);
    srs_store_free(ctx, &wk->PT);
    for (unsigned l = 0; l <= SRS_MAX_LEVELS; l++) srs_store_free(ctx, &wk->coef[l]);
    srs_budget_end(ctx, &wk->bud);
}

/* Allocates the level arrays for N levels; with a correction (optimized or
 * hooked levels) also the optimizer's scratch PT, one coarse level (its
 * gamma sums); lift.c evaluates the correction per vertex and needs none. */
static int work_levels(srs_ctx *ctx, work *wk, const srs_basemesh *m, unsigned N, int correction)
{
    uint64_t vn = srs_level_vertex_count(m, N);
    uint64_t vc = N > 0 ? srs_level_vertex_count(m, N - 1) : 0;
    int rc = srs_store_alloc_xyz(ctx, &wk->bud.pool, vn, &wk->A);
    if (!rc && N > 0) rc = srs_store_alloc_xyz(ctx, &wk->bud.pool, vc, &wk->C);
    if (!rc && N > 0 && correction) rc = srs_store_alloc_xyz(ctx, &wk->bud.pool, vc, &wk->PT);
    return rc;
}

/* fine and coarse arrays of level j (1..N) in the A/C alternation */
static void work_bufs(work *wk, unsigned N, unsigned j, srs_lift_bufs *b)
{
    int fine_is_a = (N - j) % 2 == 0;
    b->fine = (fine_is_a ? wk->A : wk->C).data;
    b->coarse = (fine_is_a ? wk->C : wk->A).data;
    b->pt = wk->PT.data;
    b->pn = NULL;
    b->coef_in = NULL;
}

/* The coefficient arrays of a forward. Below the top level they live in
 * A's tail: after level N, A is only ever M^{N-2} or coarser (work_bufs), and
 * its remaining records (15/16 of it) were touched at level N already, so the
 * lower levels fault in no fresh pages and add nothing to the budget. A
 * spilled A keeps its own pages only (out of core, the lower levels stay
 * separate stores, in RAM where they fit). */
static int coef_stores(srs_ctx *ctx, work *wk, const srs_basemesh *m, unsigned N)
{
    int rc = N ? srs_store_alloc_xyz(ctx, &wk->bud.pool, srs_level_new_count(m, N), &wk->coef[N]) : 0;
    size_t at = N >= 2 ? srs_store_view_align(24 * srs_level_vertex_count(m, N - 2)) : 0;
    for (unsigned j = N - 1; j >= 1 && j < N && !rc; j--) {
        size_t bytes = 24 * srs_level_new_count(m, j);
        if (!srs_store_is_file(&wk->A) && at <= wk->A.bytes && bytes <= wk->A.bytes - at) {
            rc = srs_store_view(ctx, &wk->A, at, bytes, &wk->coef[j]);
            at = srs_store_view_align(at + bytes);
        } else {
            rc = srs_store_alloc_xyz(ctx, &wk->bud.pool, srs_level_new_count(m, j), &wk->coef[j]);
        }
    }
    return rc;
}

static void report_fill(srs_transform_report *rep, const work *wk, unsigned N, uint64_t nvert)
{
    if (!rep) return;
    rep->levels = N;
    rep->vertices = nvert;
    rep->peak_ram = wk->bud.pool.peak_ram;
    rep->peak_file = wk->bud.pool.peak_file;
    rep->spills = wk->bud.pool.spills;
    rep->rss_checks = srs_rss_guard_checks(wk->bud.pool.guard);
    rep->rss_trims = srs_rss_guard_trims(wk->bud.pool.guard);
    rep->rss_seen = srs_rss_guard_seen(wk->bud.pool.guard);
}

/* Coefficients of levels 1..N: the units of the transforms' progress. */
static uint64_t coef_count(const srs_basemesh *m, unsigned N)
{
    uint64_t n = 0;
    for (unsigned j = 1; j <= N; j++) n += srs_level_new_count(m, j);
    return n;
}

static int check_levels(srs_ctx *ctx, unsigned N)
{
    if (N > SRS_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_LIMIT, "%u levels exceed the format's %d", N,
                        SRS_MAX_LEVELS);
    return SRS_OK;
}

/* ---- forward ------------------------------------------------------------- */

int srs_transform_forward(srs_ctx *ctx, srs_file *in, srs_sink out, const srs_transform_opts *o,
                          srs_transform_report *rep)
{
    srs_transform_opts def = srs_transform_defaults();
    if (!o) o = &def;
    if (rep) memset(rep, 0, sizeof *rep);
    int rc = srs_file_require_kind(in, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    const srs_basemesh *m = srs_file_mesh(in);
    unsigned N = srs_file_desc(in)->levels;
    if ((rc = check_levels(ctx, N))) return rc;
    srs_lift_params par[SRS_MAX_LEVELS + 1];
    int correction = 0;
    for (unsigned j = 1; j <= N; j++) {
        par[j] = srs_lift_classical();
        correction |= !srs_lift_plain(&par[j]);
    }
    srs_level_forward lf = o->level_fn;
    correction |= lf != NULL; /* a hook may choose any weights */
    work wk;
    work_init(ctx, &wk, in);
    rc = srs_ranks_plan(ctx, m, N);
    if (!rc) rc = work_levels(ctx, &wk, m, N, correction);
    rc = rc ? rc : coef_stores(ctx, &wk, m, N);
    const double *m0 = wk.A.data;
    if (!rc && N == 0) rc = srs_file_read(in, 0, 0, m->nv, wk.A.data);
    if (!rc && N > 0) rc = srs_level_load_geometry(ctx, in, m, N, wk.C.data, wk.coef[N].data);
    srs_meter pm;
    srs_meter_begin(&pm, ctx, o->stage ? o->stage : "forward vertices", coef_count(m, N));
    uint64_t at = 0; /* coefficients of the levels done */
    for (unsigned j = N; j >= 1 && !rc; j--) {
        srs_lift_bufs b;
        work_bufs(&wk, N, j, &b);
        b.coef = wk.coef[j].data;
        /* below the top level, M^j is the coarse result of level j+1 */
        if (j < N) rc = srs_lift_split(ctx, m, j, b.fine, b.coarse, b.coef);
        srs_lift_stats *st = rep ? &rep->level[j] : NULL;
        uint64_t w = srs_level_new_count(m, j);
        struct srs_progress_span outer = srs_progress_span(ctx, &pm, at, at + w); /* the level's steps */
        if (!rc && lf) rc = lf(o->level_opaque, ctx, &wk.bud.pool, m, j, &b, &par[j], st);
        else if (!rc) rc = srs_lift_forward(ctx, m, j, &par[j], &b, st);
        srs_progress_span_end(ctx, outer);
        /* not touched again until written: let a spilled level leave RSS */
        srs_store_drop(&wk.coef[j], 0, wk.coef[j].bytes);
        m0 = b.coarse;
        if (!rc) srs_meter_at(&pm, at += w);
    }
    if (!rc) srs_meter_end(&pm);
    if (!o->no_output) {
        /* the writer keeps a pointer to the base: M^0 outlives it in wk
         * (every process holds all of M^0: the halo has every base vertex) */
        srs_basemesh base = *m;
        base.pos = (double *)m0;
        srs_container_desc d = {SRS_KIND_WAVELET, 8, N, o->zstd_level, o->faces_per_block};
        srs_transform_tail t = {ctx, in, N, srs_level_vertex_count(m, N), par};
        srs_level_feed feed;
        srs_level_feed_init(ctx, &feed, m, N, NULL, NULL, 0, wk.coef);
        rc = srs_transform_write_output(ctx, out, o, &d, &base, &feed, &t, rc);
    }
    report_fill(rep, &wk, N, srs_level_vertex_count(m, N));
    work_free(ctx, &wk);
    srs_ranks_unplan(ctx);
    return rc;
}

/* ---- inverse ------------------------------------------------------------- */

static int read_params(srs_ctx *ctx, srs_file *in, unsigned N, srs_lift_params *par, int *corr)
{
    *corr = 0;
    for (unsigned j = 1; j <= N; j++) {
        double p[SRS_LEVEL_PARAMS_MAX];
        unsigned n = 0;
        int rc = srs_file_level_params(in, j, p, &n);
        if (!rc) rc = srs_lift_params_unpack(ctx, j, p, n, &par[j]);
        if (rc) return rc;
        *corr |= !srs_lift_plain(&par[j]);
    }
    return SRS_OK;
}

/* The inverse into wk (M^N ends in the array returned through *mn). */
static int inverse_core(srs_ctx *ctx, srs_file *in, work *wk, srs_level_visit fn, void *opaque,
                        const char *stage, srs_transform_report *rep, const double **mn)
{
    int rc = srs_file_require_kind(in, SRS_KIND_WAVELET);
    if (rc) return rc;
    const srs_basemesh *m = srs_file_mesh(in);
    unsigned N = srs_file_desc(in)->levels;
    if ((rc = check_levels(ctx, N))) return rc;
    srs_lift_params par[SRS_MAX_LEVELS + 1];
    int correction;
    if ((rc = read_params(ctx, in, N, par, &correction))) return rc;
    rc = srs_ranks_plan(ctx, m, N);
    if (!rc) rc = work_levels(ctx, wk, m, N, correction);
    /* With a visitor, coef[0]: the coefficients of the current level (then
     * its d), coef[1]: a copy of c. Without one the frames read c from the
     * input a chunk at a time and d stays in fine: no level-sized array
     * beyond fine and coarse, so no fresh pages to fault in for it. */
    uint64_t top = N ? srs_level_new_count(m, N) : 0;
    if (!rc && fn) rc = srs_store_alloc_xyz(ctx, &wk->bud.pool, top, &wk->coef[0]);
    if (!rc && fn) rc = srs_store_alloc_xyz(ctx, &wk->bud.pool, top, &wk->coef[1]);
    /* M^0 goes where level 1's coarse array lives */
    double *m0 = N == 0 ? wk->A.data : ((N - 1) % 2 == 0 ? wk->C.data : wk->A.data);
    if (!rc) rc = srs_file_read(in, 0, 0, m->nv, m0);
    if (!rc) rc = srs_level_check_finite(ctx, m0, m->nv, 0, 0);
    *mn = m0;
    srs_meter pm;
    srs_meter_begin(&pm, ctx, stage ? stage : "inverse vertices", coef_count(m, N));
    uint64_t at = 0;
    for (unsigned j = 1; j <= N && !rc; j++) {
        srs_lift_bufs b;
        work_bufs(wk, N, j, &b);
        b.coef = wk->coef[0].data;
        b.coef_in = in;
        if (b.coef) rc = srs_level_read_coef(ctx, in, m, j, b.coef);
        if (!rc && fn) srs_level_copy_span(ctx, wk->coef[1].data, b.coef, srs_level_new_count(m, j));
        uint64_t w = srs_level_new_count(m, j);
        struct srs_progress_span outer = srs_progress_span(ctx, &pm, at, at + w);
        if (!rc) rc = srs_lift_inverse(ctx, m, j, &par[j], &b, rep ? &rep->level[j] : NULL);
        srs_progress_span_end(ctx, outer);
        if (!rc && fn) rc = fn(opaque, m, j, wk->coef[1].data, b.coef, b.fine);
        *mn = b.fine;
        if (!rc) srs_meter_at(&pm, at += w);
    }
    if (!rc) srs_meter_end(&pm);
    report_fill(rep, wk, N, srs_level_vertex_count(m, N));
    return rc;
}

int srs_transform_inverse(srs_ctx *ctx, srs_file *in, srs_sink out, const srs_transform_opts *o,
                          srs_transform_report *rep)
{
    srs_transform_opts def = srs_transform_defaults();
    if (!o) o = &def;
    if (rep) memset(rep, 0, sizeof *rep);
    if (o->scalar != 4 && o->scalar != 8)
        return srs_fail(ctx, SRS_E_ARG, "output scalar size %d (4 or 8 expected)", o->scalar);
    work wk;
    work_init(ctx, &wk, in);
    const double *mn = NULL;
    int rc = inverse_core(ctx, in, &wk, NULL, NULL, o->stage, rep, &mn);
    if (!rc) {
        const srs_basemesh *m = srs_file_mesh(in);
        unsigned N = srs_file_desc(in)->levels;
        srs_basemesh base = *m;
        base.pos = (double *)mn; /* base vertices have the same ids at every level */
        srs_container_desc d = {SRS_KIND_GEOMETRY, o->scalar, N, o->zstd_level, o->faces_per_block};
        srs_transform_tail t = {ctx, in, N, srs_level_vertex_count(m, N), NULL};
        /* The scratch that orders the records: the coarse array of the last
         * level, done with (M^N is in the other one); the top level passes
         * through it in batches of faces. A mesh whose largest face does not
         * fit (tiny bases at one level) takes an array of its own. */
        uint64_t cap = N ? srs_level_vertex_count(m, N - 1) : 0;
        double *scratch = mn == wk.A.data ? wk.C.data : wk.A.data;
        if (N && srs_level_face_max(m, N) > cap) {
            cap = srs_level_new_count(m, N);
            rc = srs_store_alloc_xyz(ctx, &wk.bud.pool, cap, &wk.coef[0]);
            scratch = wk.coef[0].data;
        }
        srs_level_feed feed;
        srs_level_feed_init(ctx, &feed, m, N, mn, scratch, cap, NULL);
        if (!rc) rc = srs_transform_write_output(ctx, out, o, &d, &base, &feed, &t, rc);
    }
    work_free(ctx, &wk);
    srs_ranks_unplan(ctx);
    return rc;
}

int srs_transform_walk(srs_ctx *ctx, srs_file *in, const srs_transform_opts *o,
                       srs_level_visit fn, void *opaque, srs_transform_report *rep)
{
    srs_transform_opts def = srs_transform_defaults();
    if (!o) o = &def;
    if (rep) memset(rep, 0, sizeof *rep);
    work wk;
    work_init(ctx, &wk, in);
    const double *mn;
    int rc = inverse_core(ctx, in, &wk, fn, opaque, o->stage, rep, &mn);
    work_free(ctx, &wk);
    srs_ranks_unplan(ctx);
    return rc;
}
