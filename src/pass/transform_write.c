/*
 * transform_write.c -- the transform's output container (transform_write.h):
 * one sequential writer on rank 0 fed by every process, or every process
 * writing its part at offsets (ranks_write.h).
 */
#include "pass/transform_write.h"

#include "pass/ranks_write.h"

typedef struct {
    srs_writer *w;
    srs_meter *pm; /* records written */
} put_target;

static int put_records(void *opaque, const void *buf, size_t k)
{
    put_target *t = opaque;
    int rc = srs_writer_put(t->w, buf, k);
    if (!rc) srs_meter_add(t->pm, k);
    return rc;
}

static int feed_src(void *opaque, void *buf, size_t k)
{
    return srs_level_feed_next(opaque, buf, k);
}
/* Records per put when the writer reads them in place (as the funnel's 1 MiB). */
#define PUT_RECORDS ((((size_t)1 << 20)) / 24)

/* Levels 1..N of every process, in file order, through rank 0's sequential
 * writer w (NULL elsewhere); before level l, params[l] if given. */
static int write_levels(srs_ctx *ctx, srs_writer *w, srs_level_feed *lf, unsigned N,
                        const srs_lift_params *params, int rc)
{
    const srs_basemesh *m = lf->m;
    uint64_t total = 0;
    for (unsigned l = 1; l <= N; l++) total += srs_level_new_count(m, l); /* what rank 0 writes */
    srs_meter pm;
    srs_meter_begin(&pm, ctx, "write records", total);
    put_target pt = {w, &pm};
    for (unsigned l = 1; l <= N; l++) {
        if (!rc && w && params) {
            double pk[SRS_LIFT_NPARAMS];
            srs_lift_params_pack(&params[l], pk);
            rc = srs_writer_level_params(w, l, pk, SRS_LIFT_NPARAMS);
        }
        if (!rc && w) rc = srs_writer_level_begin(w, l);
        if (!rc) rc = srs_level_feed_begin(lf, l);
        uint64_t cnt = srs_patch_level_start(m, l, lf->f1) - srs_patch_level_start(m, l, lf->f0);
        if (srs_ranks_multi(ctx)) {
            rc = srs_ranks_funnel(ctx, cnt, 24, feed_src, lf, put_records, &pt, rc);
        } else { /* one process: the writer copies from the feed's records, no funnel buffer */
            for (uint64_t done = 0, n; done < cnt && !rc; done += n) {
                rc = srs_level_feed_avail(lf, &n);
                if (!rc && n == 0) rc = srs_fail(ctx, SRS_E_GENERIC, "level %u: the feed ran out of records", l);
                if (rc) break;
                n = n < cnt - done ? n : cnt - done;
                n = n < PUT_RECORDS ? n : PUT_RECORDS;
                rc = put_records(&pt, lf->rec, (size_t)n);
                srs_level_feed_skip(lf, (size_t)n);
            }
        }
        if (!rc && w) rc = srs_writer_level_end(w);
    }
    if (!rc) srs_meter_end(&pm);
    return rc;
}

/* ---- what passes through: original indices, meta ------------------------ */

static int copy_extras(srs_ctx *ctx, srs_file *in, srs_writer *w, uint64_t nvert)
{
    const char *k, *v;
    int rc = SRS_OK;
    for (unsigned i = 0; !rc && srs_file_meta_at(in, i, &k, &v); i++) rc = srs_writer_meta(w, k, v);
    if (rc || !srs_file_has_orig_index(in)) return rc;
    uint64_t *buf = srs_malloc(ctx, SRS_LEVEL_CHUNK * sizeof *buf);
    if (!buf) return SRS_E_NOMEM;
    for (uint64_t first = 0; first < nvert && !rc; first += SRS_LEVEL_CHUNK) {
        uint64_t cnt = nvert - first < SRS_LEVEL_CHUNK ? nvert - first : SRS_LEVEL_CHUNK;
        rc = srs_file_orig_index(in, first, cnt, buf);
        if (!rc) rc = srs_writer_orig_index(w, buf, cnt);
    }
    srs_free(ctx, buf);
    return rc;
}

/* ---- the output, from one or several processes -------------------------- */

/* Rank 0's part after the level sections of a distributed write. */
static int write_tail(void *opaque, srs_writer *w)
{
    const srs_transform_tail *t = opaque;
    int rc = SRS_OK;
    for (unsigned l = 1; l <= t->N && t->par && !rc; l++) {
        double pk[SRS_LIFT_NPARAMS];
        srs_lift_params_pack(&t->par[l], pk);
        rc = srs_writer_level_params(w, l, pk, SRS_LIFT_NPARAMS);
    }
    return rc ? rc : copy_extras(t->ctx, t->in, w, t->nvert);
}

int srs_transform_write_output(srs_ctx *ctx, srs_sink out, const srs_transform_opts *o,
                               const srs_container_desc *d, const srs_basemesh *base,
                               srs_level_feed *lf, const srs_transform_tail *t, int rc)
{
    if (srs_ranks_multi(ctx) && o->psink) {
        srs_ranks_records src = {srs_level_feed_begin, srs_level_feed_next, lf};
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
