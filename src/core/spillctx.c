/* spillctx.c -- a context whose big allocations are spilled stores (spillctx.h). */
#include "core/spillctx.h"

#include <stdio.h>
#include <string.h>

static void *spill_alloc(void *opaque, size_t size)
{
    srs_spill_ctx *s = opaque;
    srs_ctx *o = s->outer;
    if (size < s->threshold) return o->alloc.alloc(o->alloc.opaque, size);
    void *p = NULL;
    pthread_mutex_lock(&s->lock);
    for (int i = 0; i < SRS_SPILL_BLOCKS; i++) {
        if (s->blk[i].p) continue;
        /* the outer context takes the store's own errors; its message is
         * kept in case the caller only sees an allocation fail */
        srs_ctx probe = *o;
        int rc = srs_store_alloc(&probe, s->pool, size, &s->blk[i].s);
        if (rc == SRS_E_IO && !s->io_failed) {
            s->io_failed = 1;
            snprintf(s->io_msg, sizeof s->io_msg, "%s", srs_ctx_message(&probe));
        }
        if (!rc) p = s->blk[i].p = s->blk[i].s.data;
        if (s->pool->file_bytes > s->spilled_peak) s->spilled_peak = s->pool->file_bytes;
        pthread_mutex_unlock(&s->lock);
        return p;
    }
    pthread_mutex_unlock(&s->lock);
    return o->alloc.alloc(o->alloc.opaque, size); /* the table is full */
}

static void spill_free(void *opaque, void *ptr)
{
    srs_spill_ctx *s = opaque;
    if (!ptr) return;
    pthread_mutex_lock(&s->lock);
    for (int i = 0; i < SRS_SPILL_BLOCKS; i++)
        if (s->blk[i].p == ptr) {
            srs_store_free(s->outer, &s->blk[i].s);
            s->blk[i].p = NULL;
            pthread_mutex_unlock(&s->lock);
            return;
        }
    pthread_mutex_unlock(&s->lock);
    s->outer->alloc.free(s->outer->alloc.opaque, ptr);
}

void srs_spill_ctx_begin(srs_ctx *ctx, srs_store_pool *pool, size_t threshold, srs_spill_ctx *s)
{
    memset(s, 0, sizeof *s);
    s->outer = ctx;
    s->pool = pool;
    s->threshold = threshold;
    pthread_mutex_init(&s->lock, NULL);
    s->ctx = *ctx;
    s->ctx.alloc = (srs_allocator){.alloc = spill_alloc, .free = spill_free, .opaque = s};
}

int srs_spill_ctx_end(srs_spill_ctx *s, int rc)
{
    srs_ctx *o = s->outer;
    if (rc == SRS_E_NOMEM && s->io_failed) rc = srs_fail(&s->ctx, SRS_E_IO, "%s", s->io_msg);
    o->err = s->ctx.err;
    memcpy(o->msg, s->ctx.msg, sizeof o->msg);
    pthread_mutex_destroy(&s->lock);
    return rc;
}
