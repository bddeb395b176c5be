/*
 * budget.h -- the working memory of one bounded operation outside the
 * transform (export in the original or shuffled order, dist), split as a
 * transform run splits it (docs/notes/PERF.md, "Memory model"): half of the
 * context's budget for the pool's RAM stores, a resident-set guard dropping
 * mapped pages (spilled stores, registered inputs) past 3/4 of it, attached
 * to the context so that the passes' srs_rss_touch reports reach it.
 * Internal.
 */
#ifndef SRS_BUDGET_H
#define SRS_BUDGET_H

#include "core/store.h"

typedef struct {
    srs_store_pool pool;
    srs_rss_guard *outer;   /* ctx's guard before this operation */
    const void *maps[2];    /* inputs registered with the guard */
} srs_budget;

/* Starts the pool and the guard for ctx->limits.mem_budget (the testing
 * switches of core/testing.h apply). Best effort: without a guard (out of
 * memory) the operation is merely unguarded; never fails. */
void srs_budget_begin(srs_ctx *ctx, srs_budget *b);
/* Registers a read-only mapped input (addr may be NULL: no-op); at most two. */
void srs_budget_add_map(srs_budget *b, const void *addr, size_t len);
/* Forgets the inputs, restores ctx's previous guard and stops this one. The
 * stores of the pool must be freed before. */
void srs_budget_end(srs_ctx *ctx, srs_budget *b);

#endif
