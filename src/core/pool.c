/* pool.c -- fork/join over an index range (pool.h). */
#include "core/pool.h"

#include <pthread.h>

typedef struct {
    srs_ctx ctx; /* private copy: errors of concurrent workers do not race */
    srs_pool_fn fn;
    void *arg;
    uint64_t begin, end;
    int rc;
} pool_job;

static void *pool_main(void *p)
{
    pool_job *jb = p;
    jb->rc = jb->fn(&jb->ctx, jb->arg, jb->begin, jb->end);
    return NULL;
}

int srs_pool_run(srs_ctx *ctx, int threads, uint64_t n, uint64_t grain, srs_pool_fn fn, void *arg)
{
    uint64_t t = threads > 0 ? (uint64_t)threads : ctx->threads > 0 ? (uint64_t)ctx->threads : 1;
    uint64_t most = n / (grain ? grain : 1);
    if (t > SRS_POOL_MAX_THREADS) t = SRS_POOL_MAX_THREADS;
    if (t > most) t = most;
    if (t <= 1) return fn(ctx, arg, 0, n);
    pool_job *jobs = srs_calloc(ctx, (size_t)t, sizeof *jobs);
    pthread_t *tid = srs_calloc(ctx, (size_t)t, sizeof *tid);
    if (!jobs || !tid) {
        srs_free(ctx, jobs);
        srs_free(ctx, tid);
        return SRS_E_NOMEM;
    }
    for (uint64_t i = 0; i < t; i++) {
        jobs[i].ctx = *ctx;
        jobs[i].ctx.span.m = NULL; /* steps inside a span are the calling thread's to report */
        jobs[i].fn = fn;
        jobs[i].arg = arg;
        /* floor(n i / t) without the product's overflow */
        jobs[i].begin = n / t * i + n % t * i / t;
        jobs[i].end = n / t * (i + 1) + n % t * (i + 1) / t;
    }
    uint64_t started = 1;
    for (; started < t; started++)
        if (pthread_create(&tid[started], NULL, pool_main, &jobs[started])) break;
    for (uint64_t i = started; i < t; i++) pool_main(&jobs[i]);
    pool_main(&jobs[0]);
    for (uint64_t i = 1; i < started; i++) pthread_join(tid[i], NULL);
    int rc = SRS_OK;
    for (uint64_t i = 0; i < t && !rc; i++)
        if (jobs[i].rc) {
            rc = jobs[i].rc;
            srs_fail(ctx, rc, "%s", jobs[i].ctx.msg);
        }
    srs_free(ctx, jobs);
    srs_free(ctx, tid);
    return rc;
}
