/* test_residency.c -- the guard drops file-backed pages and keeps their data. */
#include "residency.h"
#include "store.h"
#include "testutil.h"

#include <time.h>
#include <unistd.h>

static void sleep_ms(long ms)
{
    struct timespec t = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&t, NULL);
}

/* A 96 MiB spilled store written through its mapping: once the resident set
 * passes the limit the guard drops the pages, and every value reads back. */
static void test_guard_bounds_rss_and_keeps_data(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint64_t before = srs_resident_bytes();
    if (!before) { srs_ctx_free(ctx); SKIP("/proc/self/statm not readable"); }
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0); /* every store goes to a file */
    uint64_t limit = before + ((uint64_t)16 << 20);
    CHECK(srs_rss_guard_start(ctx, limit, &pool.guard) == SRS_OK);
    srs_store s;
    size_t n = (size_t)96 << 20;
    CHECK(srs_store_alloc(ctx, &pool, n, &s) == SRS_OK && srs_store_is_file(&s));
    if (s.data) {
        uint64_t *v = s.data;
        for (size_t i = 0; i < n / 8; i++) v[i] = i * 0x9e3779b97f4a7c15ull;
        sleep_ms(50);
        uint64_t after = srs_resident_bytes();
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

int main(void)
{
    RUN(test_guard_bounds_rss_and_keeps_data);
    RUN(test_guard_ignores_anonymous_memory);
    return test_summary();
}
