/* import_ooc.c -- import in memory or out of core, one output (import_ooc.h). */
#include "convert/import_ooc.h"

#include "core/spillctx.h"

#include <string.h>

int srs_import_stage_begin(srs_ctx *ctx, srs_store_pool *pool, const srs_flatmesh *in, srs_store *pos,
                           srs_store *tri, srs_import_stage *st)
{
    memset(st, 0, sizeof *st);
    st->in = in;
    st->pool = pool;
    uint64_t budget = ctx->limits.mem_budget;
    if (!ctx->testing.force_spill && in->nv <= budget / SRS_IMPORT_BYTES_PER_VERTEX) return SRS_OK;
    /* two sorts at a time, an eighth of the budget each */
    int rc = srs_mesh_localize(ctx, pool, (size_t)(budget / 8), in, &st->lm);
    if (rc) return rc;
    if (pool->peak_file > st->temp_peak) st->temp_peak = pool->peak_file;
    srs_store_free(ctx, pos);
    srs_store_free(ctx, tri);
    st->local = 1;
    return SRS_OK;
}

int srs_import_stage_write(srs_ctx *ctx, srs_import_stage *st, srs_mesh_format fmt,
                           const srs_import_opts *opts, srs_sink sink, srs_import_report *rep)
{
    if (!st->local) return srs_import_flatmesh_as(ctx, st->in, fmt, opts, sink, rep);
    srs_spill_ctx sp;
    srs_spill_ctx_begin(ctx, st->pool, SRS_SPILL_THRESHOLD, &sp);
    int rc = srs_import_local(&sp.ctx, &st->lm, fmt, opts, sink, rep);
    rc = srs_spill_ctx_end(&sp, rc);
    if (st->pool->peak_file > st->temp_peak) st->temp_peak = st->pool->peak_file;
    return rc;
}

void srs_import_stage_end(srs_ctx *ctx, srs_import_stage *st)
{
    srs_local_mesh_free(ctx, &st->lm);
    st->local = 0;
}
