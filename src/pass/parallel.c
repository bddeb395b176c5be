/* parallel.c -- passes over base faces on the pool (parallel.h). */
#include "pass/parallel.h"

#include "core/pool.h"
#include "pass/ranks.h"

#include <stdatomic.h>
#include <stdio.h>

/* Chunks per thread: the work per face varies (extraordinary vertices, base
 * edges, the boundary), so equal shares of the faces leave one thread
 * waiting; claiming small chunks in turn keeps both busy to the end. */
#define FACES_CHUNKS_PER_THREAD 16

typedef struct {
    uint32_t chunk; /* the lowest chunk that failed in this worker, UINT32_MAX: none */
    int rc;
    char msg[sizeof ((srs_ctx *)0)->msg];
} faces_fail;

typedef struct {
    srs_face_task fn;
    void *arg;
    uint32_t f0, n;     /* this process's faces [f0, f0 + n) */
    uint32_t chunks;    /* chunk c: faces [f0 + n c / chunks, f0 + n (c + 1) / chunks) */
    atomic_uint next;   /* the next chunk to claim */
    atomic_int stop;    /* a chunk failed: claim no more */
    faces_fail *fail;   /* per worker */
} faces_arg;

static uint32_t chunk_start(const faces_arg *a, uint32_t c)
{
    return a->f0 + (uint32_t)((uint64_t)a->n * c / a->chunks);
}

/* Worker `begin` claims chunks in increasing order until none is left. */
static int faces_main(srs_ctx *ctx, void *arg, uint64_t begin, uint64_t end)
{
    faces_arg *a = arg;
    (void)end;
    while (!atomic_load_explicit(&a->stop, memory_order_relaxed)) {
        uint32_t c = atomic_fetch_add_explicit(&a->next, 1, memory_order_relaxed);
        if (c >= a->chunks) break;
        int rc = a->fn(ctx, a->arg, chunk_start(a, c), chunk_start(a, c + 1));
        if (rc) {
            faces_fail *f = &a->fail[begin];
            f->chunk = c, f->rc = rc;
            snprintf(f->msg, sizeof f->msg, "%s", ctx->msg);
            atomic_store_explicit(&a->stop, 1, memory_order_relaxed);
        }
    }
    return SRS_OK;
}

int srs_parallel_faces(srs_ctx *ctx, uint32_t nf, srs_face_task fn, void *arg)
{
    uint32_t f0, f1;
    srs_ranks_faces(ctx, nf, &f0, &f1);
    uint32_t n = f1 - f0;
    int t = ctx->threads < (int)(SRS_POOL_MAX_THREADS) ? ctx->threads : SRS_POOL_MAX_THREADS;
    if (t <= 1 || n <= 1) return fn(ctx, arg, f0, f1);
    if ((uint32_t)t > n) t = (int)n;
    faces_arg a = {fn, arg, f0, n, 0, 0, 0, NULL};
    uint64_t chunks = (uint64_t)t * FACES_CHUNKS_PER_THREAD;
    a.chunks = chunks < n ? (uint32_t)chunks : n;
    atomic_init(&a.next, 0);
    atomic_init(&a.stop, 0);
    a.fail = srs_calloc(ctx, (size_t)t, sizeof *a.fail);
    if (!a.fail) return SRS_E_NOMEM;
    for (int i = 0; i < t; i++) a.fail[i].chunk = UINT32_MAX;
    int rc = srs_pool_run(ctx, t, (uint64_t)t, 1, faces_main, &a);
    /* every chunk below the lowest failing one was claimed before it and run
     * to its end: the error reported is that chunk's, whatever the timing */
    const faces_fail *first = NULL;
    for (int i = 0; i < t; i++)
        if (a.fail[i].chunk != UINT32_MAX && (!first || a.fail[i].chunk < first->chunk))
            first = &a.fail[i];
    if (!rc && first) rc = srs_fail(ctx, first->rc, "%s", first->msg);
    srs_free(ctx, a.fail);
    return rc;
}
