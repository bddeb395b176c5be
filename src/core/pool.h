/*
 * pool.h -- fork/join over an index range: the one way the library runs work
 * on several threads. Internal; not installed.
 *
 * [0, n) is cut into w contiguous ranges of equal size (the cut depends only
 * on n and w), so a caller that keeps one partial result per range, or per
 * fixed chunk inside its ranges, and combines them in index order gets the
 * same bits for any thread count. With more than one worker the context's
 * allocator must be thread-safe (malloc is).
 */
#ifndef SRS_POOL_H
#define SRS_POOL_H

#include "core/core.h"

/* Most workers one call runs (more requested ones are not started). */
#define SRS_POOL_MAX_THREADS 256

/* The work on indices [begin, end), with ctx a private copy of the caller's
 * context (one worker) or the caller's own (a single worker). */
typedef int (*srs_pool_fn)(srs_ctx *ctx, void *arg, uint64_t begin, uint64_t end);

/*
 * Runs fn over [0, n) on w = min(threads, n / grain, SRS_POOL_MAX_THREADS)
 * workers, at least one (threads <= 0: ctx->threads; grain 0 counts as 1).
 * The calling thread runs the first range; a range whose thread cannot be
 * started runs on the calling thread too, so the ranges never change. With
 * one worker fn runs once on ctx itself, even for n == 0. Returns the error
 * of the first failing range (lowest indices), its message copied to ctx;
 * SRS_E_NOMEM if the workers' records cannot be allocated.
 */
int srs_pool_run(srs_ctx *ctx, int threads, uint64_t n, uint64_t grain, srs_pool_fn fn, void *arg);

#endif
