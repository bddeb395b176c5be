/* budget.c -- pool and resident-set guard of one bounded operation (budget.h). */
#include "core/budget.h"

#include <string.h>

/* The memory budget covers everything resident (docs/notes/PERF.md, "Memory
 * model"): half of it is the pool for anonymous memory, the working arrays
 * in RAM and the LAD fits' scratch alike; the guard drops mapped pages
 * (spilled arrays, the input file) once the resident set passes 3/4 of the
 * budget, checked every budget/32 bytes that the passes report. The last
 * quarter covers what the threads touch between two checks, and the heap
 * outside the pool (base mesh, per-task buffers). */
void srs_budget_begin(srs_ctx *ctx, srs_budget *b)
{
    uint64_t budget = ctx->limits.mem_budget;
    memset(b, 0, sizeof *b);
    srs_store_pool_init(&b->pool, budget / 2);
    b->pool.force_file = ctx->testing.force_spill;
    /* best effort: without a guard (out of memory) the run is merely unguarded */
    if (srs_rss_guard_start_q(ctx, budget / 4 * 3, budget / 32, &b->pool.guard) == SRS_OK) {
        srs_rss_guard_floor(b->pool.guard, budget / 2); /* the pool's RAM share */
        if (ctx->testing.rss_checks_only) srs_rss_guard_no_net(b->pool.guard);
    }
    srs_clear_error(ctx);
    b->outer = srs_rss_attach(ctx, b->pool.guard);
}

void srs_budget_add_map(srs_budget *b, const void *addr, size_t len)
{
    for (int i = 0; i < 2; i++)
        if (!b->maps[i]) {
            if (addr && b->pool.guard && !srs_rss_guard_add(b->pool.guard, addr, len)) b->maps[i] = addr;
            return;
        }
}

void srs_budget_end(srs_ctx *ctx, srs_budget *b)
{
    for (int i = 0; i < 2; i++) srs_rss_guard_remove(b->pool.guard, b->maps[i]);
    srs_rss_attach(ctx, b->outer);
    srs_rss_guard_stop(b->pool.guard);
    b->pool.guard = NULL;
}
