/* test_residency.c -- the guard drops file-backed pages and keeps their data;
 * the checks paced by the passes' reports bound the resident set. */
#include "core/residency.h"
#include "core/store.h"
#include "testutil.h"

#include <time.h>
#include <unistd.h>

static void sleep_ms(long ms)
{
    struct timespec t = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&t, NULL);
}

#define QUANTUM ((uint64_t)1 << 20)

/* A context and a pool whose every store goes to a file, guarded with a
 * limit 16 MiB above the current resident set (the guard's floor) and checks
 * every QUANTUM reported bytes; NULL where /proc/self/statm cannot be read. */
static srs_ctx *spill_fixture(srs_store_pool *pool, uint64_t *limit)
{
    uint64_t before = srs_resident_bytes();
    if (!before) return NULL;
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_store_pool_init(pool, 0);
    *limit = before + ((uint64_t)16 << 20);
    CHECK(srs_rss_guard_start_q(ctx, *limit, QUANTUM, &pool->guard) == SRS_OK);
    /* what is resident now (large under AddressSanitizer) is not the
     * guard's to drop: without it as the floor, a 64 MiB region would look
     * unable to pass a limit 16 MiB above 100 MiB of shadow memory */
    srs_rss_guard_floor(pool->guard, before);
    return ctx;
}

/* A 96 MiB spilled store written through its mapping, with no report: the
 * sampling thread sees the resident set pass the limit and drops the pages,
 * and every value reads back. The thread may run late on a loaded machine
 * (that is why the passes check themselves), so the drop is awaited for up
 * to 5 s rather than a fixed time. */
static void test_guard_bounds_rss_and_keeps_data(void)
{
    srs_store_pool pool;
    uint64_t limit;
    srs_ctx *ctx = spill_fixture(&pool, &limit);
    if (!ctx) SKIP("/proc/self/statm not readable");
    srs_store s;
    size_t n = (size_t)96 << 20;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK && srs_store_is_file(&s));
    if (s.data) {
        uint64_t *v = s.data;
        for (size_t i = 0; i < n / 8; i++) v[i] = i * 0x9e3779b97f4a7c15ull;
        uint64_t after = srs_resident_bytes();
        for (int w = 0; w < 500 && after >= limit + ((uint64_t)8 << 20); w++) {
            sleep_ms(10);
            after = srs_resident_bytes();
        }
        CHECK_MSG(after < limit + ((uint64_t)8 << 20), "resident %llu MiB, limit %llu MiB",
                  (unsigned long long)(after >> 20), (unsigned long long)(limit >> 20));
        CHECK(srs_rss_guard_trims(pool.guard) > 0);
        size_t bad = 0;
        for (size_t i = 0; i < n / 8; i++) bad += v[i] != i * 0x9e3779b97f4a7c15ull;
        CHECK(bad == 0);
    }
    srs_store_free(ctx, &s);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

/* Without a registered region the guard never trims, whatever the RSS. */
static void test_guard_ignores_anonymous_memory(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_rss_guard *g = NULL;
    CHECK(srs_rss_guard_start(ctx, 1, &g) == SRS_OK);
    size_t n = (size_t)8 << 20;
    unsigned char *p = malloc(n);
    memset(p, 7, n);
    sleep_ms(20);
    CHECK(srs_rss_guard_trims(g) == 0);
    size_t bad = 0;
    for (size_t i = 0; i < n; i++) bad += p[i] != 7;
    CHECK(bad == 0);
    free(p);
    srs_rss_guard_stop(g);
    srs_rss_guard_stop(NULL);
    srs_ctx_free(ctx);
}

/* The checks run in the writer itself: with a report per MiB written, the
 * resident set never passes the limit by more than a couple of quanta, read
 * right after each step (no sleep, whatever the sampling thread does). */
static void test_tick_bounds_rss_without_waiting(void)
{
    srs_store_pool pool;
    uint64_t limit, quantum = QUANTUM;
    srs_ctx *ctx = spill_fixture(&pool, &limit);
    if (!ctx) SKIP("/proc/self/statm not readable");
    srs_rss_guard *outer = srs_rss_attach(ctx, pool.guard);
    srs_store s;
    size_t n = (size_t)96 << 20, step = (size_t)1 << 20;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK && srs_store_is_file(&s));
    uint64_t worst = 0;
    if (s.data) {
        unsigned char *p = s.data;
        for (size_t off = 0; off < n; off += step) {
            memset(p + off, (int)(off >> 20) & 0xff, step);
            srs_rss_touch(ctx, step);
            uint64_t r = srs_resident_bytes();
            if (r > worst) worst = r;
        }
        CHECK_MSG(worst <= limit + 3 * quantum, "resident %llu KiB, limit %llu KiB",
                  (unsigned long long)(worst >> 10), (unsigned long long)(limit >> 10));
        CHECK(srs_rss_guard_checks(pool.guard) >= 90);
        size_t bad = 0;
        for (size_t off = 0; off < n; off += 4096) bad += p[off] != ((off >> 20) & 0xff);
        CHECK(bad == 0);
    }
    srs_store_free(ctx, &s);
    CHECK(srs_rss_attach(ctx, outer) == pool.guard);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

/* With the sampling thread stopped (srs_rss_guard_no_net, for tests of the
 * passes' reports), writes nobody reports stay resident; the next report
 * that crosses a quantum samples them (srs_rss_guard_seen) and drops them. */
static void test_no_net_leaves_only_the_reports(void)
{
    srs_store_pool pool;
    uint64_t limit, quantum = QUANTUM;
    srs_ctx *ctx = spill_fixture(&pool, &limit);
    if (!ctx) SKIP("/proc/self/statm not readable");
    srs_rss_guard_no_net(pool.guard);
    srs_rss_guard_no_net(pool.guard); /* twice is harmless */
    srs_store s;
    size_t n = (size_t)64 << 20;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK && srs_store_is_file(&s));
    if (s.data) {
        memset(s.data, 3, n);
        sleep_ms(20); /* time enough for a running thread to drop them */
        uint64_t full = srs_resident_bytes();
        CHECK_MSG(full > limit, "resident %llu KiB, limit %llu KiB", (unsigned long long)(full >> 10),
                  (unsigned long long)(limit >> 10));
        CHECK(srs_rss_guard_trims(pool.guard) == 0 && srs_rss_guard_seen(pool.guard) == 0);
        srs_rss_tick(pool.guard, quantum);
        CHECK(srs_rss_guard_trims(pool.guard) == 1);
        CHECK(srs_rss_guard_seen(pool.guard) > limit);
        CHECK(srs_resident_bytes() < limit);
        CHECK(((unsigned char *)s.data)[n - 1] == 3);
    }
    srs_store_free(ctx, &s);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

/* While the floor plus every registered byte fits within the limit, reports
 * cost no sample; one more registered byte than that, and they do. */
static void test_no_samples_when_nothing_can_exceed(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    uint64_t limit = (uint64_t)64 << 20, quantum = (uint64_t)1 << 20;
    CHECK(srs_rss_guard_start_q(ctx, limit, quantum, &pool.guard) == SRS_OK);
    srs_rss_guard_floor(pool.guard, limit - ((uint64_t)8 << 20));
    srs_store s;
    CHECK(srs_store_alloc(ctx, &pool, (size_t)8 << 20, &s) == SRS_OK && srs_store_is_file(&s));
    for (int i = 0; i < 100; i++) srs_rss_tick(pool.guard, quantum);
    CHECK(srs_rss_guard_checks(pool.guard) == 0);
    srs_rss_guard_floor(pool.guard, limit - ((uint64_t)8 << 20) + 1);
    for (int i = 0; i < 100; i++) srs_rss_tick(pool.guard, quantum);
    CHECK(srs_rss_guard_checks(pool.guard) >= 90);
    srs_store_free(ctx, &s);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

/* srs_rss_done drops the pages of a registered range at once and keeps the
 * data; on memory the guard does not know (the heap) it does nothing. */
static void test_done_drops_registered_ranges_only(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    if (!srs_resident_bytes()) { srs_ctx_free(ctx); SKIP("/proc/self/statm not readable"); }
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    CHECK(srs_rss_guard_start(ctx, UINT64_MAX, &pool.guard) == SRS_OK);
    srs_rss_guard *outer = srs_rss_attach(ctx, pool.guard);
    srs_store s;
    size_t n = (size_t)32 << 20;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK);
    unsigned char *heap = malloc(n);
    if (s.data && heap) {
        memset(s.data, 5, n);
        memset(heap, 6, n);
        uint64_t full = srs_resident_bytes();
        srs_rss_done(ctx, s.data, n);
        uint64_t dropped = srs_resident_bytes();
        CHECK_MSG(dropped + ((uint64_t)24 << 20) < full, "resident %llu -> %llu KiB",
                  (unsigned long long)(full >> 10), (unsigned long long)(dropped >> 10));
        srs_rss_done(ctx, heap, n);
        size_t bad = 0;
        for (size_t i = 0; i < n; i += 512) bad += ((unsigned char *)s.data)[i] != 5 || heap[i] != 6;
        CHECK(bad == 0);
    }
    free(heap);
    srs_store_free(ctx, &s);
    srs_rss_attach(ctx, outer);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

/* A view aliases its parent's bytes without being accounted, is freed
 * without touching the parent, drops only its own pages of a spilled parent
 * (the data stays), and refuses ranges outside the parent. */
static void test_store_view(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_store_pool pool;
    srs_store_pool_init(&pool, (uint64_t)64 << 20);
    srs_store p, v, bad;
    size_t n = (size_t)4 << 20, at = srs_store_view_align(1000);
    CHECK(at >= 1000 && at % 24 == 0 && at % (size_t)sysconf(_SC_PAGESIZE) == 0);
    CHECK(srs_store_alloc(ctx, &pool, n, &p) == SRS_OK && p.data);
    uint64_t ram = pool.ram_bytes;
    CHECK(srs_store_view(ctx, &p, at, 24 * 1000, &v) == SRS_OK);
    CHECK((char *)v.data == (char *)p.data + at && v.bytes == 24000 && pool.ram_bytes == ram);
    ((double *)v.data)[5] = 2.5;
    CHECK(((double *)p.data)[at / 8 + 5] == 2.5);
    CHECK(srs_store_view(ctx, &p, n - 8, 16, &bad) == SRS_E_ARG && !bad.data);
    srs_store_free(ctx, &v);
    CHECK(!v.data && pool.ram_bytes == ram);
    ((double *)p.data)[0] = 1; /* the parent is still there */
    srs_store_free(ctx, &p);
    CHECK(pool.ram_bytes == 0);
    /* spilled parent: a drop of the view keeps its data and the parent's */
    pool.force_file = 1;
    CHECK(srs_store_alloc(ctx, &pool, n, &p) == SRS_OK && srs_store_is_file(&p));
    if (p.data) {
        double *d = p.data;
        for (size_t i = 0; i < n / 8; i++) d[i] = (double)i;
        CHECK(srs_store_view(ctx, &p, at, n / 2, &v) == SRS_OK && srs_store_is_file(&v));
        srs_store_drop(&v, 0, v.bytes);
        size_t wrong = 0;
        for (size_t i = 0; i < n / 8; i++) wrong += d[i] != (double)i;
        CHECK(wrong == 0);
        srs_store_free(ctx, &v);
        srs_store_free(ctx, &p);
    }
    CHECK(pool.file_bytes == 0);
    srs_ctx_free(ctx);
}

/* A probe reports its folio window the first time only, until a drop of
 * that window (srs_store_drop, srs_rss_done, the guard's own): one check
 * per new window, none for memory the guard does not know. */
static void test_probe_reports_each_window_once(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    if (!srs_resident_bytes()) { srs_ctx_free(ctx); SKIP("/proc/self/statm not readable"); }
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    uint64_t quantum = (uint64_t)1 << 20;
    /* a limit nothing reaches, and a floor above it: every report counts */
    CHECK(srs_rss_guard_start_q(ctx, (uint64_t)1 << 40, quantum, &pool.guard) == SRS_OK);
    srs_rss_guard_floor(pool.guard, (uint64_t)1 << 40);
    srs_rss_guard_no_net(pool.guard);
    srs_rss_guard *outer = srs_rss_attach(ctx, pool.guard);
    srs_store s;
    size_t n = 4 * SRS_RSS_PROBE;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK && srs_store_is_file(&s));
    char *heap = malloc(n);
    if (s.data && heap) {
        char *p = s.data;
        const srs_rss_region *r = srs_rss_region_of(ctx, p + 5);
        CHECK(r != NULL && srs_rss_region_of(ctx, heap) == NULL);
        size_t mid = SRS_RSS_PROBE / 2; /* far from both edges of window 0 */
        for (int i = 0; i < 100; i++) srs_rss_probe(r, p + mid + 8 * i);
        CHECK(srs_rss_guard_checks(pool.guard) == 1);
        srs_rss_probe(r, p + SRS_RSS_PROBE + mid); /* window 1 */
        CHECK(srs_rss_guard_checks(pool.guard) == 2);
        srs_rss_probe(r, p + mid);
        CHECK(srs_rss_guard_checks(pool.guard) == 2);
        srs_store_drop(&s, 0, SRS_RSS_PROBE); /* window 0 again */
        srs_rss_probe(r, p + mid);
        srs_rss_probe(r, p + SRS_RSS_PROBE + mid);
        CHECK(srs_rss_guard_checks(pool.guard) == 3);
        srs_rss_done(ctx, p + SRS_RSS_PROBE, SRS_RSS_PROBE); /* window 1 */
        srs_rss_probe(r, p + SRS_RSS_PROBE + mid);
        CHECK(srs_rss_guard_checks(pool.guard) == 4);
        /* near a window's edge the next window counts too */
        srs_rss_probe(r, p + 3 * SRS_RSS_PROBE - 8);
        CHECK(srs_rss_guard_checks(pool.guard) == 6);
        srs_rss_probe(NULL, heap);
        CHECK(srs_rss_guard_checks(pool.guard) == 6);
    }
    free(heap);
    srs_store_free(ctx, &s);
    srs_rss_attach(ctx, outer);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

/* When what the guard cannot drop already passes the limit, one drop
 * leaves the process above it; the next reports must not drop again (every
 * pass would fault its pages back, over and over) until the mapped pages
 * have grown well beyond what the last drop left. */
static void test_no_drop_storm_above_the_limit(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint64_t before = srs_resident_bytes();
    if (!before) { srs_ctx_free(ctx); SKIP("/proc/self/statm not readable"); }
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    uint64_t quantum = (uint64_t)1 << 20, limit = (uint64_t)64 << 20;
    CHECK(srs_rss_guard_start_q(ctx, limit, quantum, &pool.guard) == SRS_OK);
    srs_rss_guard_floor(pool.guard, before);
    srs_rss_guard_no_net(pool.guard);
    /* anonymous memory the guard cannot drop: above the limit on its own */
    size_t big = (size_t)(limit - (before < limit ? before : limit)) + ((size_t)8 << 20);
    char *heap = malloc(big);
    srs_store s;
    size_t n = (size_t)64 << 20;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK && srs_store_is_file(&s));
    if (heap && s.data) {
        memset(heap, 1, big);
        memset(s.data, 2, (size_t)4 << 20);
        srs_rss_tick(pool.guard, quantum);
        CHECK(srs_rss_guard_trims(pool.guard) == 1);
        for (int i = 0; i < 100; i++) {
            memset(s.data, 3, (size_t)1 << 20); /* the pass's working set, back */
            srs_rss_tick(pool.guard, quantum);
        }
        CHECK_MSG(srs_rss_guard_trims(pool.guard) == 1, "%llu drops",
                  (unsigned long long)srs_rss_guard_trims(pool.guard));
        /* grown by more than the slack (limit / 8): worth a drop again */
        memset(s.data, 4, (size_t)32 << 20);
        srs_rss_tick(pool.guard, quantum);
        CHECK(srs_rss_guard_trims(pool.guard) == 2);
        CHECK(((unsigned char *)s.data)[((size_t)32 << 20) - 1] == 4);
    }
    srs_store_free(ctx, &s);
    free(heap);
    srs_rss_guard_stop(pool.guard);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_store_view);
    RUN(test_guard_bounds_rss_and_keeps_data);
    RUN(test_guard_ignores_anonymous_memory);
    RUN(test_tick_bounds_rss_without_waiting);
    RUN(test_done_drops_registered_ranges_only);
    RUN(test_no_samples_when_nothing_can_exceed);
    RUN(test_no_net_leaves_only_the_reports);
    RUN(test_probe_reports_each_window_once);
    RUN(test_no_drop_storm_above_the_limit);
    return test_summary();
}
