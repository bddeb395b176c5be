/*
 * testutil.h -- the minimal test harness of srstream's unit tests.
 *
 *   static void test_something(void) { CHECK(x == 1); CHECK_NEAR(a, b, 1e-12); }
 *   int main(void) { RUN(test_something); return test_summary(); }
 *
 * Each test binary prints "ok NAME" / "FAIL NAME: file:line: expr" per test,
 * "skip NAME: why" for skipped tests, and ends with "N passed, N failed,
 * N skipped"; tools/run-tests.sh adds the lines of every binary up.
 */
#ifndef SRS_TESTUTIL_H
#define SRS_TESTUTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int tu_passed, tu_failed, tu_skipped;
static int tu_cur_failed, tu_cur_skipped;
static const char *tu_cur_name;

#define CHECK(cond)                                                                   \
    do {                                                                              \
        if (!(cond)) {                                                                \
            if (!tu_cur_failed)                                                       \
                printf("FAIL %s: %s:%d: %s\n", tu_cur_name, __FILE__, __LINE__, #cond); \
            tu_cur_failed++;                                                          \
        }                                                                             \
    } while (0)

#define CHECK_MSG(cond, ...)                                                          \
    do {                                                                              \
        if (!(cond)) {                                                                \
            if (!tu_cur_failed) {                                                     \
                printf("FAIL %s: %s:%d: %s: ", tu_cur_name, __FILE__, __LINE__, #cond); \
                printf(__VA_ARGS__);                                                  \
                printf("\n");                                                         \
            }                                                                         \
            tu_cur_failed++;                                                          \
        }                                                                             \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                          \
    do {                                                                               \
        double tu_a = (a), tu_b = (b);                                                 \
        CHECK_MSG(fabs(tu_a - tu_b) <= (tol), "%.17g vs %.17g (tol %g)", tu_a, tu_b,    \
                  (double)(tol));                                                      \
    } while (0)

/* Marks the running test as skipped (with a reason) and leaves it. */
#define SKIP(...)                                                                      \
    do {                                                                               \
        printf("skip %s: ", tu_cur_name);                                              \
        printf(__VA_ARGS__);                                                           \
        printf("\n");                                                                  \
        tu_cur_skipped = 1;                                                            \
        return;                                                                        \
    } while (0)

#define RUN(fn)                                                                        \
    do {                                                                               \
        tu_cur_name = #fn;                                                             \
        tu_cur_failed = 0;                                                             \
        tu_cur_skipped = 0;                                                            \
        fn();                                                                          \
        if (tu_cur_failed) tu_failed++;                                                \
        else if (tu_cur_skipped) tu_skipped++;                                         \
        else { tu_passed++; printf("ok %s\n", #fn); }                                  \
        fflush(stdout);                                                                \
    } while (0)

static inline int test_summary(void)
{
    printf("%d passed, %d failed, %d skipped\n", tu_passed, tu_failed, tu_skipped);
    return tu_failed ? 1 : 0;
}

/* Path of ../shared/data (or $SRS_DATA); NULL when absent. */
static inline const char *test_data_dir(void)
{
    const char *env = getenv("SRS_DATA");
    static const char *cands[] = {"../shared/data", "../../shared/data", NULL};
    if (env && *env) return env;
    for (int i = 0; cands[i]; i++) {
        FILE *f;
        char p[256];
        snprintf(p, sizeof p, "%s/README.md", cands[i]);
        if ((f = fopen(p, "r"))) { fclose(f); return cands[i]; }
    }
    return NULL;
}

/* test_data_dir()/name in buf; NULL when the folder is absent. */
static inline const char *test_data_path(char *buf, size_t cap, const char *name)
{
    const char *dir = test_data_dir();
    if (!dir) return NULL;
    snprintf(buf, cap, "%s/%s", dir, name);
    return buf;
}

#endif
