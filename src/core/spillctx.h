/*
 * spillctx.h -- a copy of a context whose big allocations are stores of a
 * pool (store.h): RAM while the pool's budget allows, unlinked temporary
 * files beyond it, registered with the pool's resident-set guard. It lets
 * code written for memory (the mesh adjacency, the hierarchy recovery) run
 * on an input larger than the budget without a second implementation: its
 * passes must then read their arrays nearly sequentially, which an input
 * renumbered for locality (convert/locality.h) gives them. Internal.
 */
#ifndef SRS_SPILLCTX_H
#define SRS_SPILLCTX_H

#include "core/store.h"

#include <pthread.h>

#define SRS_SPILL_BLOCKS 256 /* big blocks alive at once; more go to the heap */
/* The threshold every bounded operation uses: blocks of 1 MiB and more (a
 * level's arrays, a coefficient set, an adjacency) become spilled stores;
 * smaller ones (rings, a base mesh, buffers) stay on the heap, where a
 * store's page-granular bookkeeping would cost more than it saves. */
#define SRS_SPILL_THRESHOLD ((size_t)1 << 20)

typedef struct {
    srs_ctx ctx;            /* the context to pass down */
    srs_ctx *outer;
    srs_store_pool *pool;
    size_t threshold;       /* blocks of at least this many bytes are stores */
    pthread_mutex_t lock;   /* worker threads' copies of ctx allocate too */
    int io_failed;          /* a store could not get its temporary file */
    char io_msg[256];
    uint64_t spilled_peak;  /* bytes in file stores at most (for reports) */
    struct {
        void *p;
        srs_store s;
    } blk[SRS_SPILL_BLOCKS];
} srs_spill_ctx;

/* s->ctx becomes a copy of ctx (limits, progress, guard) with the
 * spilling allocator. Never fails. */
void srs_spill_ctx_begin(srs_ctx *ctx, srs_store_pool *pool, size_t threshold, srs_spill_ctx *s);
/* Ends it: rc as the code below returned it, made SRS_E_IO when an
 * allocation failed for want of a temporary file (the message says why);
 * the copy's error and message go back to the outer context. Every block
 * must have been freed. Returns rc. */
int srs_spill_ctx_end(srs_spill_ctx *s, int rc);

#endif
