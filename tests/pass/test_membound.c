/* test_membound.c -- the resident-set bound of docs/notes/PERF.md ("Memory model")
 * rests on the passes' own checks: with the guard's sampling thread stopped
 * (srs_testing_set_rss_checks_only, core/testing.h), forward, inverse and analyze of a
 * mesh whose working arrays are several times the budget stay within the
 * documented bound. A loop that touches spilled or mapped memory without
 * reporting it maps whole arrays between two checks and fails here; on a
 * quiet machine the sampling thread would have hidden it. */
#include "testutil.h"
#include "util.h"

#include "fit/analyze.h"
#include "convert/gen.h"
#include "core/residency.h"
#include "pass/transform.h"
#include "core/testing.h"

#include <fcntl.h>
#include <stdint.h>
#include <unistd.h>

#define MIB ((uint64_t)1 << 20)
#define BUDGET (64 * MIB)
#define THREADS 2
#define LEVELS 10 /* octahedron: M^N 4.2 M vertices, 100 MiB per float64 level array */

/* The bound of docs/notes/PERF.md for this budget: 3/4 B, plus for each thread a
 * quantum of reports between two checks and the page-cache folios (up to
 * 2 MiB, mapped whole) at both ends of the streams a pass reads and writes at
 * once (at most 4), plus 8 MiB of heap outside the pool. */
static uint64_t bound(void)
{
    uint64_t q = BUDGET / 32 < MIB ? MIB : BUDGET / 32;
    return BUDGET / 4 * 3 + THREADS * (q + 4 * 2 * 2 * MIB) + 8 * MIB;
}

/* A "Key:   N kB" line of /proc/self/status, 0 if absent. */
static uint64_t status_kib(const char *key)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    uint64_t v = 0;
    size_t n = strlen(key);
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, key, n)) v = strtoull(line + n, NULL, 10);
    if (f) fclose(f);
    return v;
}

/* Restarts the kernel's high-water mark at the current resident set. */
static int reset_peak(void)
{
    int fd = open("/proc/self/clear_refs", O_WRONLY);
    if (fd < 0) return 0;
    int ok = write(fd, "5", 1) == 1;
    close(fd);
    return ok;
}

static srs_file *reopen(srs_ctx *ctx, int fd)
{
    srs_file *f = NULL;
    if (lseek(fd, 0, SEEK_SET) != 0 || srs_file_open_fd(ctx, fd, &f)) return NULL;
    return f;
}

typedef enum { RUN_FORWARD, RUN_INVERSE, RUN_ANALYZE } run_kind;

/* Runs one command on `in` into `out_fd` (unused by analyze) and checks the
 * peak resident set it added over the one before it. */
static void check_run(srs_ctx *ctx, const char *name, run_kind kind, int in_fd, int out_fd)
{
    srs_file *in = reopen(ctx, in_fd);
    CHECK_MSG(in != NULL, "%s: cannot open the input: %s", name, srs_ctx_message(ctx));
    if (!in) return;
    srs_transform_opts o = srs_transform_defaults();
    srs_testing_set_rss_checks_only(ctx, 1);
    srs_fd_sink fs = {ctx, out_fd, 0};
    srs_transform_report rep;
    memset(&rep, 0, sizeof rep);
    srs_analyze_report *an = kind == RUN_ANALYZE ? calloc(1, sizeof *an) : NULL;
    uint64_t before = srs_resident_bytes();
    CHECK(reset_peak());
    int rc;
    if (kind == RUN_FORWARD) {
        rc = srs_transform_forward(ctx, in, srs_sink_fd(&fs), &o, &rep);
    } else if (kind == RUN_INVERSE) {
        rc = srs_transform_inverse(ctx, in, srs_sink_fd(&fs), &o, &rep);
    } else {
        srs_analyze_opts ao;
        srs_analyze_defaults(&ao);
        rc = an ? srs_analyze(ctx, in, &ao, an) : SRS_E_NOMEM;
        if (an) rep = an->xf[1]; /* the optimized run: the fits' passes too */
    }
    uint64_t peak = status_kib("VmHWM:") << 10;
    CHECK_MSG(rc == SRS_OK, "%s: %s", name, srs_ctx_message(ctx));
    /* the run must have needed the guard, or it proves nothing */
    CHECK_MSG(rep.spills > 0 && rep.rss_trims > 0, "%s: %u spills, %llu trims", name,
              rep.spills, (unsigned long long)rep.rss_trims);
    CHECK_MSG(peak - before <= bound(),
              "%s: peak %llu MiB above the %llu MiB before it, bound %llu MiB (budget %llu "
              "MiB; highest sample of a check %llu MiB, %llu checks)",
              name, (unsigned long long)((peak - before) >> 20),
              (unsigned long long)(before >> 20), (unsigned long long)(bound() >> 20),
              (unsigned long long)(BUDGET >> 20), (unsigned long long)(rep.rss_seen >> 20),
              (unsigned long long)rep.rss_checks);
    printf("  %s: peak +%llu MiB (bound %llu MiB), %llu checks, %llu trims\n", name,
           (unsigned long long)((peak - before) >> 20), (unsigned long long)(bound() >> 20),
           (unsigned long long)rep.rss_checks, (unsigned long long)rep.rss_trims);
    free(an);
    srs_file_close(in);
}

static void test_checks_alone_bound_the_resident_set(void)
{
#if defined(__SANITIZE_ADDRESS__)
    SKIP("under AddressSanitizer the resident set is mostly shadow memory");
#endif
    if (!srs_resident_bytes() || !status_kib("VmHWM:") || !reset_peak())
        SKIP("/proc/self/statm, /proc/self/status or clear_refs unusable");
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_limits lim = srs_ctx_limits(ctx);
    lim.mem_budget = BUDGET;
    srs_ctx_set_limits(ctx, &lim);
    srs_ctx_set_threads(ctx, THREADS);
    int mesh = srs_temp_fd(ctx), wav = srs_temp_fd(ctx), back = srs_temp_fd(ctx);
    CHECK(mesh >= 0 && wav >= 0 && back >= 0);
    srs_gen_params p;
    tu_gen_params(&p, "octahedron", LEVELS);
    p.scalar = 4;
    srs_fd_sink ms = {ctx, mesh, 0};
    CHECK(mesh >= 0 && srs_gen_write(ctx, &p, srs_sink_fd(&ms)) == SRS_OK);
    if (!tu_cur_failed) check_run(ctx, "forward", RUN_FORWARD, mesh, wav);
    if (!tu_cur_failed) check_run(ctx, "inverse", RUN_INVERSE, wav, back);
    if (!tu_cur_failed) check_run(ctx, "analyze", RUN_ANALYZE, mesh, -1);
    close(mesh), close(wav), close(back);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_checks_alone_bound_the_resident_set);
    return test_summary();
}
