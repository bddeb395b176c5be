/*
 * transform.c -- the level loop over a whole mesh: .srm -> .srw (forward) and
 * back (inverse), see transform.h. The flat level arrays and the per-level
 * coefficients live in stores (store.h) drawn from one pool per run, so the
 * memory budget covers all of them.
 */
#include "pass/transform.h"

#include "pass/ranks_write.h"
#include "mesh/patchorder.h"

#include <math.h>
#include <string.h>

#define CHUNK 4096 /* records per read/write call */
#define BIG_CHUNK ((uint64_t)1 << 14) /* records per call in bulk copies: 384 KiB */

static int check_finite(srs_ctx *ctx, const double *r, size_t n, unsigned l, uint64_t first)
{
    for (size_t i = 0; i < 3 * n; i++)
        if (!isfinite(r[i]))
            return srs_fail(ctx, SRS_E_FORMAT,
                            "level %u record %llu has a non-finite coordinate", l,
                            (unsigned long long)(first + i / 3));
    return SRS_OK;
}

/* Reads records [lo, hi) of level l into out + 3 lo in bulk calls and checks
 * that they are finite, each step reported to the resident-set guard (the
 * source may be mapped, the destination spilled; a read of the mapped input
 * maps the page-cache folios it touches whole, up to 2 MiB at each end).
 * The check runs on each step while it is in cache: a second pass over the
 * span would map a spilled destination again without a report. */
static int read_span(srs_ctx *ctx, srs_cursor *cur, unsigned l, uint64_t lo, uint64_t hi,
                     double *out)
{
    int rc = SRS_OK;
    for (uint64_t k = lo; k < hi && !rc; k += BIG_CHUNK) {
        uint64_t cnt = hi - k < BIG_CHUNK ? hi - k : BIG_CHUNK;
        rc = srs_cursor_read(cur, l, k, cnt, out + 3 * k);
        if (!rc) rc = check_finite(ctx, out + 3 * k, (size_t)cnt, l, k);
        srs_rss_touch(ctx, cnt * 36 + SRS_RSS_PROBE);
    }
    return rc;
}

srs_transform_opts srs_transform_defaults(void)
{
    srs_transform_opts o;
    memset(&o, 0, sizeof o);
    o.scalar = 8;
    return o;
}

/* ---- file order <-> flat level-N ids ------------------------------------ */

/* What a chunk of scattered accesses at flat ids ids[0..k) may bring into
 * the resident set: the span they cover, at most a fault-around per access. */
static uint64_t span_bytes(const uint64_t *ids, size_t k)
{
    uint64_t lo = UINT64_MAX, hi = 0;
    for (size_t i = 0; i < k; i++) {
        lo = ids[i] < lo ? ids[i] : lo;
        hi = ids[i] > hi ? ids[i] : hi;
    }
    uint64_t span = k ? (hi - lo + 1) * 24 : 0, most = (uint64_t)k * SRS_RSS_PROBE;
    return span < most ? span : most;
}

#define SPARSE_STEP 64 /* records between reports when copying at scattered ids */

/* rec[i] = X[ids[i]] (gather, to_x 0) or X[ids[i]] = rec[i] (scatter, to_x
 * 1) for i < k, reported step by step: on coarse levels consecutive records
 * are pages apart, so a chunk of them may touch far more than its size. */
static void copy_ids(const srs_ctx *ctx, double *X, double *rec, const uint64_t *ids, size_t k,
                     int to_x)
{
    for (size_t i0 = 0; i0 < k; i0 += SPARSE_STEP) {
        size_t i1 = k - i0 < SPARSE_STEP ? k : i0 + SPARSE_STEP;
        srs_rss_touch(ctx, span_bytes(ids + i0, i1 - i0) + (i1 - i0) * 24);
        for (size_t i = i0; i < i1; i++)
            if (to_x) memcpy(X + 3 * ids[i], rec + 3 * i, 24);
            else memcpy(rec + 3 * i, X + 3 * ids[i], 24);
    }
}

/* Level-N flat ids of the records [k, k + cnt) of face f's level-l section
 * as enumerated by `it` (which advances). Returns cnt, or less at the end. */
static size_t next_ids(const srs_basemesh *m, unsigned l, unsigned N, srs_porder *it, srs_gp *gp,
                       uint64_t *ids, size_t cnt)
{
    size_t got = srs_porder_next(it, gp, cnt);
    unsigned sh = N - l;
    for (size_t i = 0; i < got; i++) {
        srs_gp p = {gp[i].f, gp[i].u << sh, gp[i].v << sh, gp[i].w << sh};
        ids[i] = srs_gp_id(m, N, p);
    }
    return got;
}

typedef struct {
    srs_file *in;
    const srs_basemesh *m;
    unsigned N;
    double *X;   /* flat M^{N-1}: levels 0..N-1 */
    double *top; /* level N records, file order */
} load_arg;


/* Reads the records of faces [f0, f1): levels 1..N-1 into their slots of
 * flat M^{N-1}, level N as it is (file order is the forward's order). */
static int load_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const load_arg *a = arg;
    const srs_basemesh *m = a->m;
    srs_cursor *cur = NULL;
    double *rec = srs_malloc(ctx, CHUNK * 3 * sizeof *rec);
    uint64_t *ids = srs_malloc(ctx, CHUNK * sizeof *ids);
    srs_gp *gp = srs_malloc(ctx, CHUNK * sizeof *gp);
    int rc = rec && ids && gp ? srs_cursor_open(ctx, a->in, &cur) : SRS_E_NOMEM;
    for (unsigned l = 1; l < a->N && !rc; l++)
        for (uint32_t f = f0; f < f1 && !rc; f++) {
            uint64_t pos = srs_patch_level_start(m, l, f);
            uint64_t left = srs_patch_level_count(m, l, f);
            srs_porder it;
            srs_porder_init(&it, m, l, f);
            while (left && !rc) {
                size_t k = left < CHUNK ? (size_t)left : CHUNK;
                rc = srs_cursor_read(cur, l, pos, k, rec);
                srs_rss_touch(ctx, SRS_RSS_PROBE); /* a read maps the input's folio whole */
                if (!rc) rc = check_finite(ctx, rec, k, l, pos);
                if (rc) break;
                if (next_ids(m, l, a->N - 1, &it, gp, ids, k) != k) {
                    rc = srs_fail(ctx, SRS_E_GENERIC, "file order enumeration mismatch");
                    break;
                }
                copy_ids(ctx, a->X, rec, ids, k, 1);
                pos += k;
                left -= k;
            }
        }
    uint64_t lo = srs_patch_level_start(m, a->N, f0), hi = srs_patch_level_start(m, a->N, f1);
    if (!rc && hi > lo) rc = read_span(ctx, cur, a->N, lo, hi, a->top);
    srs_cursor_free(cur);
    srs_free(ctx, rec);
    srs_free(ctx, ids);
    srs_free(ctx, gp);
    return rc;
}

/* M^N of a geometry file with N >= 1 as the forward's first input: the evens
 * (flat M^{N-1}) in X, the level-N records in top. */
static int load_geometry(srs_ctx *ctx, srs_file *in, const srs_basemesh *m, unsigned N, double *X,
                         double *top)
{
    int rc = srs_file_read(in, 0, 0, m->nv, X);
    if (!rc) rc = check_finite(ctx, X, m->nv, 0, 0);
    if (rc) return rc;
    load_arg a = {in, m, N, X, top};
    rc = srs_parallel_faces(ctx, m->nf, load_task, &a);
    return srs_ranks_halo(ctx, m, N - 1, X, rc);
}

/* This process's records of one level section, produced in file order for
 * srs_ranks_funnel and srs_ranks_write: from a flat array through the faces'
 * enumerations (geometry), or straight from file-order arrays
 * (coefficients). */
typedef struct {
    srs_ctx *ctx;
    const srs_basemesh *m;
    unsigned l, N;
    const double *X;       /* flat M^N, or NULL: records in coef[l] */
    const srs_store *coef; /* file-order records per level */
    const double *rec;     /* the next record of coef[l] */
    uint32_t f0, f1;       /* this process's faces */
    uint32_t f;            /* the face being enumerated */
    srs_porder it;
    uint64_t *ids;
    srs_gp *gp;
} level_feed;

static int level_feed_begin(void *opaque, unsigned l)
{
    level_feed *s = opaque;
    s->l = l;
    s->f = s->f0;
    if (s->coef) s->rec = (const double *)s->coef[l].data + 3 * srs_patch_level_start(s->m, l, s->f0);
    if (s->X && s->f < s->f1) srs_porder_init(&s->it, s->m, l, s->f);
    return SRS_OK;
}

static int level_feed_next(void *opaque, double *out, size_t k)
{
    level_feed *s = opaque;
    if (!s->X) {
        memcpy(out, s->rec, k * 24);
        srs_rss_touch(s->ctx, k * 24);
        srs_rss_done(s->ctx, s->rec, k * 24); /* written out: not read again */
        s->rec += 3 * k;
        return SRS_OK;
    }
    while (k > 0 && s->f < s->f1) {
        size_t want = k < CHUNK ? k : CHUNK;
        size_t got = next_ids(s->m, s->l, s->N, &s->it, s->gp, s->ids, want);
        copy_ids(s->ctx, (double *)s->X, out, s->ids, got, 0);
        out += 3 * got;
        k -= got;
        if (got < want && ++s->f < s->f1) srs_porder_init(&s->it, s->m, s->l, s->f);
    }
    if (k == 0) return SRS_OK;
    return srs_fail(s->ctx, SRS_E_GENERIC, "level %u: fewer records than the faces' count", s->l);
}

/* A feed of this process's records: coefficients (coef, per level) or
 * geometry (X, flat M^N). */
static int level_feed_init(srs_ctx *ctx, level_feed *s, const srs_basemesh *m, unsigned N,
                           const double *X, const srs_store *coef)
{
    memset(s, 0, sizeof *s);
    s->ctx = ctx, s->m = m, s->N = N, s->X = X, s->coef = coef;
    srs_ranks_faces(ctx, m->nf, &s->f0, &s->f1);
    if (!X) return SRS_OK;
    s->ids = srs_malloc(ctx, CHUNK * sizeof *s->ids);
    s->gp = srs_malloc(ctx, CHUNK * sizeof *s->gp);
    return s->ids && s->gp ? SRS_OK : SRS_E_NOMEM;
}

static void level_feed_free(level_feed *s)
{
    srs_free(s->ctx, s->ids);
    srs_free(s->ctx, s->gp);
}

static int put_records(void *opaque, const void *buf, size_t k)
{
    return srs_writer_put(opaque, buf, k);
}

static int feed_src(void *opaque, void *buf, size_t k)
{
    return level_feed_next(opaque, buf, k);
}
/* Levels 1..N of every process, in file order, through rank 0's sequential
 * writer w (NULL elsewhere); before level l, params[l] if given. */
static int write_levels(srs_ctx *ctx, srs_writer *w, level_feed *lf, unsigned N,
                        const srs_lift_params *params, int rc)
{
    const srs_basemesh *m = lf->m;
    for (unsigned l = 1; l <= N; l++) {
        if (!rc && w && params) {
            double pk[SRS_LIFT_NPARAMS];
            srs_lift_params_pack(&params[l], pk);
            rc = srs_writer_level_params(w, l, pk, SRS_LIFT_NPARAMS);
        }
        if (!rc && w) rc = srs_writer_level_begin(w, l);
        if (!rc) rc = level_feed_begin(lf, l);
        uint64_t cnt = srs_patch_level_start(m, l, lf->f1) - srs_patch_level_start(m, l, lf->f0);
        rc = srs_ranks_funnel(ctx, cnt, 24, feed_src, lf, put_records, w, rc);
        if (!rc && w) rc = srs_writer_level_end(w);
    }
    return rc;
}

/* ---- what passes through: original indices, meta ------------------------ */

static int copy_extras(srs_ctx *ctx, srs_file *in, srs_writer *w, uint64_t nvert)
{
    const char *k, *v;
    int rc = SRS_OK;
    for (unsigned i = 0; !rc && srs_file_meta_at(in, i, &k, &v); i++) rc = srs_writer_meta(w, k, v);
    if (rc || !srs_file_has_orig_index(in)) return rc;
    uint64_t *buf = srs_malloc(ctx, CHUNK * sizeof *buf);
    if (!buf) return SRS_E_NOMEM;
    for (uint64_t first = 0; first < nvert && !rc; first += CHUNK) {
        uint64_t cnt = nvert - first < CHUNK ? nvert - first : CHUNK;
        rc = srs_file_orig_index(in, first, cnt, buf);
        if (!rc) rc = srs_writer_orig_index(w, buf, cnt);
    }
    srs_free(ctx, buf);
    return rc;
}

/* ---- the output, from one or several processes -------------------------- */

typedef struct {
    srs_ctx *ctx;
    srs_file *in;
    unsigned N;
    uint64_t nvert;
    const srs_lift_params *par; /* forward: the levels' params; NULL: none */
} tail_arg;

/* Rank 0's part after the level sections of a distributed write. */
static int write_tail(void *opaque, srs_writer *w)
{
    const tail_arg *t = opaque;
    int rc = SRS_OK;
    for (unsigned l = 1; l <= t->N && t->par && !rc; l++) {
        double pk[SRS_LIFT_NPARAMS];
        srs_lift_params_pack(&t->par[l], pk);
        rc = srs_writer_level_params(w, l, pk, SRS_LIFT_NPARAMS);
    }
    return rc ? rc : copy_extras(t->ctx, t->in, w, t->nvert);
}

/* Container d with base `base` from every process's records (lf): in a
 * distributed run with o->psink each process writes its part there
 * (ranks_write.h), else rank 0 writes `out` sequentially, the others
 * streaming their records to it. */
static int write_output(srs_ctx *ctx, srs_sink out, const srs_transform_opts *o,
                        const srs_container_desc *d, const srs_basemesh *base, level_feed *lf,
                        const tail_arg *t, int rc)
{
    if (srs_ranks_multi(ctx) && o->psink) {
        srs_ranks_records src = {level_feed_begin, level_feed_next, lf};
        return srs_ranks_write(ctx, *o->psink, d, base, &src, write_tail, (void *)t, rc);
    }
    int root = srs_ranks_rank(ctx) == 0;
    srs_writer *w = NULL;
    if (!rc && root) rc = srs_writer_open(ctx, out, d, base, &w);
    rc = write_levels(ctx, w, lf, d->levels, t->par, rc);
    if (!rc && root) rc = copy_extras(ctx, t->in, w, t->nvert);
    if (!rc && root) rc = srs_writer_finish(w);
    srs_writer_free(w);
    return srs_ranks_agree(ctx, rc);
}

/* ---- working arrays ------------------------------------------------------ */

/* The level arrays of a run: A and C alternate as fine / coarse (A holds
 * M^N, C M^{N-1}; each later level fits in the one just released). */
typedef struct {
    srs_store_pool pool;
    srs_store A, C, PT;
    srs_store coef[SRS_CONTAINER_MAX_LEVELS + 1];
    const void *in_map; /* the input's mapping, registered with the guard */
    srs_rss_guard *outer; /* ctx's guard before this run */
} work;

/* The memory budget covers everything resident (docs/notes/PERF.md, "Memory
 * model"): half of it is the pool for anonymous memory, the working arrays
 * in RAM and the LAD fits' scratch alike; the guard drops mapped pages
 * (spilled arrays, the input file) once the resident set passes 3/4 of the
 * budget, checked every budget/32 bytes that the passes report. The last
 * quarter covers what the threads touch between two checks, and the heap
 * outside the pool (base mesh, per-task buffers). */
static void work_init(srs_ctx *ctx, work *wk, const srs_transform_opts *o, const srs_file *in)
{
    uint64_t budget = ctx->limits.mem_budget;
    memset(wk, 0, sizeof *wk);
    srs_store_pool_init(&wk->pool, budget / 2);
    wk->pool.force_file = o->force_spill;
    /* Best effort: without a guard (out of memory) the run is merely unguarded. */
    if (srs_rss_guard_start_q(ctx, budget / 4 * 3, budget / 32, &wk->pool.guard) == SRS_OK) {
        srs_rss_guard_floor(wk->pool.guard, budget / 2); /* the pool's RAM share */
        if (o->rss_checks_only) srs_rss_guard_no_net(wk->pool.guard);
        size_t len;
        srs_file_mapping(in, &wk->in_map, &len);
        if (srs_rss_guard_add(wk->pool.guard, wk->in_map, len)) wk->in_map = NULL;
    }
    srs_clear_error(ctx);
    wk->outer = srs_rss_attach(ctx, wk->pool.guard);
    srs_store *all[] = {&wk->A, &wk->C, &wk->PT};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) srs_store_alloc(ctx, &wk->pool, 0, all[i]);
    for (unsigned l = 0; l <= SRS_CONTAINER_MAX_LEVELS; l++)
        srs_store_alloc(ctx, &wk->pool, 0, &wk->coef[l]);
}

static void work_free(srs_ctx *ctx, work *wk)
{
    srs_rss_guard_remove(wk->pool.guard, wk->in_map);
    srs_store_free(ctx, &wk->A);
    srs_store_free(ctx, &wk->C);
    srs_store_free(ctx, &wk->PT);
    for (unsigned l = 0; l <= SRS_CONTAINER_MAX_LEVELS; l++) srs_store_free(ctx, &wk->coef[l]);
    srs_rss_attach(ctx, wk->outer);
    srs_rss_guard_stop(wk->pool.guard);
    wk->pool.guard = NULL;
}

/* Allocates the level arrays for N levels; with a correction (optimized or
 * hooked levels) also the optimizer's scratch PT, one coarse level (its
 * gamma sums); lift.c evaluates the correction per vertex and needs none. */
static int work_levels(srs_ctx *ctx, work *wk, const srs_basemesh *m, unsigned N, int correction)
{
    uint64_t vn = srs_level_vertex_count(m, N);
    uint64_t vc = N > 0 ? srs_level_vertex_count(m, N - 1) : 0;
    int rc = srs_store_alloc_xyz(ctx, &wk->pool, vn, &wk->A);
    if (!rc && N > 0) rc = srs_store_alloc_xyz(ctx, &wk->pool, vc, &wk->C);
    if (!rc && N > 0 && correction) rc = srs_store_alloc_xyz(ctx, &wk->pool, vc, &wk->PT);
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
}

static void report_fill(srs_transform_report *rep, const work *wk, unsigned N, uint64_t nvert)
{
    if (!rep) return;
    rep->levels = N;
    rep->vertices = nvert;
    rep->peak_ram = wk->pool.peak_ram;
    rep->peak_file = wk->pool.peak_file;
    rep->spills = wk->pool.spills;
    rep->rss_checks = srs_rss_guard_checks(wk->pool.guard);
    rep->rss_trims = srs_rss_guard_trims(wk->pool.guard);
    rep->rss_seen = srs_rss_guard_seen(wk->pool.guard);
}

static int check_levels(srs_ctx *ctx, unsigned N)
{
    if (N > SRS_CONTAINER_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_LIMIT, "%u levels exceed the format's %d", N,
                        SRS_CONTAINER_MAX_LEVELS);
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
    srs_lift_params par[SRS_CONTAINER_MAX_LEVELS + 1];
    int correction = 0;
    for (unsigned j = 1; j <= N; j++) {
        par[j] = srs_lift_classical();
        correction |= !srs_lift_plain(&par[j]);
    }
    srs_level_forward lf = o->level_fn;
    correction |= lf != NULL; /* a hook may choose any weights */
    work wk;
    work_init(ctx, &wk, o, in);
    rc = srs_ranks_plan(ctx, m, N);
    if (!rc) rc = work_levels(ctx, &wk, m, N, correction);
    for (unsigned j = N; j >= 1 && !rc; j--)
        rc = srs_store_alloc_xyz(ctx, &wk.pool, srs_level_new_count(m, j), &wk.coef[j]);
    const double *m0 = wk.A.data;
    if (!rc && N == 0) rc = srs_file_read(in, 0, 0, m->nv, wk.A.data);
    if (!rc && N > 0) rc = load_geometry(ctx, in, m, N, wk.C.data, wk.coef[N].data);
    for (unsigned j = N; j >= 1 && !rc; j--) {
        srs_lift_bufs b;
        work_bufs(&wk, N, j, &b);
        b.coef = wk.coef[j].data;
        /* below the top level, M^j is the coarse result of level j+1 */
        if (j < N) rc = srs_lift_split(ctx, m, j, b.fine, b.coarse, b.coef);
        srs_lift_stats *st = rep ? &rep->level[j] : NULL;
        if (!rc && lf) rc = lf(o->level_opaque, ctx, &wk.pool, m, j, &b, &par[j], st);
        else if (!rc) rc = srs_lift_forward(ctx, m, j, &par[j], &b, st);
        /* not touched again until written: let a spilled level leave RSS */
        srs_store_drop(&wk.coef[j], 0, wk.coef[j].bytes);
        m0 = b.coarse;
        if (!o->level_fn) srs_progress(ctx, "forward level", N - j + 1, N); /* hooks report their own */
    }
    if (!o->no_output) {
        /* the writer keeps a pointer to the base: M^0 outlives it in wk
         * (every process holds all of M^0: the halo has every base vertex) */
        srs_basemesh base = *m;
        base.pos = (double *)m0;
        srs_container_desc d = {SRS_KIND_WAVELET, 8, N, o->zstd_level, o->faces_per_block};
        tail_arg t = {ctx, in, N, srs_level_vertex_count(m, N), par};
        level_feed feed;
        if (level_feed_init(ctx, &feed, m, N, NULL, wk.coef)) rc = rc ? rc : SRS_E_NOMEM;
        rc = write_output(ctx, out, o, &d, &base, &feed, &t, rc);
        level_feed_free(&feed);
    }
    report_fill(rep, &wk, N, srs_level_vertex_count(m, N));
    work_free(ctx, &wk);
    srs_ranks_unplan(ctx);
    return rc;
}

/* ---- inverse ------------------------------------------------------------- */

typedef struct {
    srs_file *in;
    const srs_basemesh *m;
    unsigned j;
    double *coef;
} coef_arg;

static int coef_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const coef_arg *a = arg;
    uint64_t lo = srs_patch_level_start(a->m, a->j, f0), hi = srs_patch_level_start(a->m, a->j, f1);
    if (hi == lo) return SRS_OK;
    srs_cursor *cur;
    int rc = srs_cursor_open(ctx, a->in, &cur);
    if (!rc) rc = read_span(ctx, cur, a->j, lo, hi, a->coef);
    srs_cursor_free(cur);
    return rc;
}

/* memcpy of n records in bulk steps, each reported. */
static void copy_span(srs_ctx *ctx, double *dst, const double *src, uint64_t n)
{
    for (uint64_t k = 0; k < n; k += BIG_CHUNK) {
        uint64_t cnt = n - k < BIG_CHUNK ? n - k : BIG_CHUNK;
        memcpy(dst + 3 * k, src + 3 * k, cnt * 24);
        srs_rss_touch(ctx, cnt * 48);
    }
}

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
                        srs_transform_report *rep, const double **mn)
{
    int rc = srs_file_require_kind(in, SRS_KIND_WAVELET);
    if (rc) return rc;
    const srs_basemesh *m = srs_file_mesh(in);
    unsigned N = srs_file_desc(in)->levels;
    if ((rc = check_levels(ctx, N))) return rc;
    srs_lift_params par[SRS_CONTAINER_MAX_LEVELS + 1];
    int correction;
    if ((rc = read_params(ctx, in, N, par, &correction))) return rc;
    rc = srs_ranks_plan(ctx, m, N);
    if (!rc) rc = work_levels(ctx, wk, m, N, correction);
    /* coef[0]: the coefficients of the current level (then its d);
     * coef[1]: a copy of c for the visitor */
    uint64_t top = N ? srs_level_new_count(m, N) : 0;
    if (!rc) rc = srs_store_alloc_xyz(ctx, &wk->pool, top, &wk->coef[0]);
    if (!rc && fn) rc = srs_store_alloc_xyz(ctx, &wk->pool, top, &wk->coef[1]);
    /* M^0 goes where level 1's coarse array lives */
    double *m0 = N == 0 ? wk->A.data : ((N - 1) % 2 == 0 ? wk->C.data : wk->A.data);
    if (!rc) rc = srs_file_read(in, 0, 0, m->nv, m0);
    if (!rc) rc = check_finite(ctx, m0, m->nv, 0, 0);
    *mn = m0;
    for (unsigned j = 1; j <= N && !rc; j++) {
        srs_lift_bufs b;
        work_bufs(wk, N, j, &b);
        b.coef = wk->coef[0].data;
        coef_arg ca = {in, m, j, b.coef};
        rc = srs_parallel_faces(ctx, m->nf, coef_task, &ca);
        if (!rc && fn) copy_span(ctx, wk->coef[1].data, b.coef, srs_level_new_count(m, j));
        if (!rc) rc = srs_lift_inverse(ctx, m, j, &par[j], &b, rep ? &rep->level[j] : NULL);
        if (!rc && fn) rc = fn(opaque, m, j, wk->coef[1].data, b.coef, b.fine);
        *mn = b.fine;
        srs_progress(ctx, "inverse level", j, N);
    }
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
    work_init(ctx, &wk, o, in);
    const double *mn = NULL;
    int rc = inverse_core(ctx, in, &wk, NULL, NULL, rep, &mn);
    if (!rc) {
        const srs_basemesh *m = srs_file_mesh(in);
        unsigned N = srs_file_desc(in)->levels;
        srs_basemesh base = *m;
        base.pos = (double *)mn; /* base vertices have the same ids at every level */
        srs_container_desc d = {SRS_KIND_GEOMETRY, o->scalar, N, o->zstd_level, o->faces_per_block};
        tail_arg t = {ctx, in, N, srs_level_vertex_count(m, N), NULL};
        level_feed feed;
        rc = level_feed_init(ctx, &feed, m, N, mn, NULL);
        rc = write_output(ctx, out, o, &d, &base, &feed, &t, rc);
        level_feed_free(&feed);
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
    work_init(ctx, &wk, o, in);
    const double *mn;
    int rc = inverse_core(ctx, in, &wk, fn, opaque, rep, &mn);
    work_free(ctx, &wk);
    srs_ranks_unplan(ctx);
    return rc;
}
