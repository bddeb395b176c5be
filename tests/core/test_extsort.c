/* test_extsort.c -- the external sort gives every record once, in key order,
 * stably, whether it runs in memory, in one merge or in several passes; it
 * fails cleanly when its temporary file cannot be made or written. */
#include "core/extsort.h"
#include "testutil.h"

#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

typedef struct {
    uint64_t key, seq;
    double pay[3];
} rec40;

static uint64_t rng(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* Sorts n records with keys in [0, range) through a sorter of `ram` bytes and
 * checks order, stability (seq rises among equal keys) and completeness;
 * returns the bytes it wrote to disk, or UINT64_MAX on a failed call. */
static uint64_t sort_and_check(size_t n, uint64_t range, size_t ram, size_t chunk)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_store_pool pool;
    srs_store_pool_init(&pool, (uint64_t)1 << 30);
    srs_extsort *s;
    uint64_t disk = UINT64_MAX;
    CHECK(srs_extsort_begin(ctx, &pool, sizeof(rec40), ram, &s) == SRS_OK);
    rec40 *buf = malloc(chunk * sizeof *buf);
    uint8_t *seen = calloc(n, 1);
    uint64_t st = 88172645463325252ull;
    int ok = 1;
    for (size_t i = 0; i < n && ok; i += chunk) {
        size_t k = n - i < chunk ? n - i : chunk;
        for (size_t j = 0; j < k; j++) {
            uint64_t key = rng(&st) % range;
            buf[j] = (rec40){key, i + j, {(double)key, (double)(i + j), -1.0}};
        }
        ok = srs_extsort_put(s, buf, k) == SRS_OK;
    }
    CHECK(ok && srs_extsort_finish(s) == SRS_OK);
    size_t got = 0, bad_order = 0, bad_pay = 0, dup = 0, k = 1;
    rec40 prev = {0, 0, {0, 0, 0}};
    while (ok && k) {
        ok = srs_extsort_read(s, buf, chunk, &k) == SRS_OK;
        for (size_t j = 0; j < k; j++) {
            rec40 r = buf[j];
            if (got && (r.key < prev.key || (r.key == prev.key && r.seq <= prev.seq))) bad_order++;
            if (r.pay[0] != (double)r.key || r.pay[1] != (double)r.seq || r.pay[2] != -1.0) bad_pay++;
            if (r.seq >= n || seen[r.seq]++) dup++;
            prev = r;
            got++;
        }
    }
    CHECK(ok);
    CHECK_MSG(got == n && bad_order == 0 && bad_pay == 0 && dup == 0,
              "n %zu: got %zu, %zu out of order, %zu bad payloads, %zu duplicates", n, got, bad_order,
              bad_pay, dup);
    CHECK(srs_extsort_count(s) == n);
    if (ok) disk = srs_extsort_disk(s);
    srs_extsort_free(s);
    CHECK(pool.ram_bytes == 0 && pool.file_bytes == 0);
    free(buf);
    free(seen);
    srs_ctx_free(ctx);
    return disk;
}

static void test_in_memory(void)
{
    CHECK(sort_and_check(1000, 1u << 20, (size_t)1 << 20, 333) == 0);
    CHECK(sort_and_check(0, 1, 0, 16) == 0);
    CHECK(sort_and_check(1, 1, 0, 16) == 0);
}

/* 128 KiB: runs of 1638 records, merged two at a time in several passes;
 * many equal keys test stability across runs and passes */
static void test_multi_pass(void)
{
    uint64_t d = sort_and_check(60000, 50, 0, 1000);
    CHECK(d != UINT64_MAX && d >= 2 * 60000 * sizeof(rec40));
    d = sort_and_check(60000, UINT64_MAX, 0, 4097);
    CHECK(d != UINT64_MAX && d > 0);
}

/* 8 MiB: one merge of a few runs */
static void test_one_merge(void)
{
    uint64_t d = sort_and_check(300000, 1000, (size_t)8 << 20, 7777);
    CHECK(d == 300000 * sizeof(rec40));
}

static void test_bad_record_size(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_store_pool pool;
    srs_store_pool_init(&pool, 1u << 20);
    srs_extsort *s = (srs_extsort *)&pool;
    CHECK(srs_extsort_begin(ctx, &pool, 12, 0, &s) == SRS_E_ARG && s == NULL);
    CHECK(srs_extsort_begin(ctx, &pool, 0, 0, &s) == SRS_E_ARG);
    srs_extsort_free(NULL);
    srs_ctx_free(ctx);
}

static int dir_empty(const char *path)
{
    DIR *d = opendir(path);
    if (!d) return 0;
    struct dirent *e;
    int n = 0;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
    closedir(d);
    return n == 0;
}

/* Puts records until the first run must be written; returns the code. */
static int fill_past_one_run(srs_ctx *ctx, srs_extsort **out)
{
    srs_store_pool pool;
    srs_store_pool_init(&pool, (uint64_t)1 << 30);
    int rc = srs_extsort_begin(ctx, &pool, 16, 0, out);
    uint64_t r[2 * 256];
    for (int i = 0; i < 512; i++) r[i] = (uint64_t)(512 - i);
    for (int i = 0; !rc && i < 200; i++) rc = srs_extsort_put(*out, r, 256);
    if (!rc) rc = srs_extsort_finish(*out);
    return rc;
}

/* A missing $TMPDIR and writes refused past a file-size limit (what a full
 * disk looks like to the sorter) fail with SRS_E_IO and a message, and the
 * error sticks; nothing is left in the directory. */
static void test_temp_failures(void)
{
    char dir[] = "/tmp/srs-extsort-XXXXXX";
    if (!mkdtemp(dir)) SKIP("cannot make a directory in /tmp");
    const char *old = getenv("TMPDIR");
    char *saved = old ? strdup(old) : NULL;
    char gone[64];
    snprintf(gone, sizeof gone, "%s/missing", dir);
    setenv("TMPDIR", gone, 1);
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_extsort *s = NULL;
    CHECK(fill_past_one_run(ctx, &s) == SRS_E_IO);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "missing") != NULL, "%s", srs_ctx_message(ctx));
    size_t n;
    uint64_t r[2];
    CHECK(srs_extsort_put(s, r, 1) == SRS_E_IO && srs_extsort_read(s, r, 1, &n) == SRS_E_IO);
    srs_extsort_free(s);

    setenv("TMPDIR", dir, 1);
    struct rlimit lim, small = {64 << 10, 0};
    getrlimit(RLIMIT_FSIZE, &lim);
    small.rlim_max = lim.rlim_max;
    void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
    CHECK(setrlimit(RLIMIT_FSIZE, &small) == 0);
    s = NULL;
    int rc = fill_past_one_run(ctx, &s);
    setrlimit(RLIMIT_FSIZE, &lim);
    signal(SIGXFSZ, prev);
    CHECK(rc == SRS_E_IO);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "cannot write a temporary file") != NULL, "%s",
              srs_ctx_message(ctx));
    srs_extsort_free(s);
    CHECK(dir_empty(dir));
    srs_ctx_free(ctx);
    if (saved) setenv("TMPDIR", saved, 1);
    else unsetenv("TMPDIR");
    free(saved);
    rmdir(dir);
}

int main(void)
{
    RUN(test_in_memory);
    RUN(test_multi_pass);
    RUN(test_one_merge);
    RUN(test_bad_record_size);
    RUN(test_temp_failures);
    return test_summary();
}
