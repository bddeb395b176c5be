/* test_entropy.c -- quantization rule and exact entropies. */
#include "fit/entropy.h"
#include "testutil.h"
#include "util.h"

static srs_ctx *ctx;

static void test_quantize_rounding(void)
{
    CHECK(srs_quantize(0.5, 1.0) == 1);
    CHECK(srs_quantize(-0.5, 1.0) == -1);
    CHECK(srs_quantize(1.49, 1.0) == 1);
    CHECK(srs_quantize(-2.5, 1.0) == -3);
    CHECK(srs_quantize(0.49999, 1.0) == 0);
    CHECK(srs_quantize(3.0, 0.25) == 12);
    CHECK(srs_quantize(1e300, 1e-300) == (int64_t)1 << 62);
    CHECK(srs_quantize(-1e300, 1e-300) == -((int64_t)1 << 62));
    CHECK(srs_quantize(0.0 / 0.0, 1.0) == 0);
    uint64_t st = 5;
    for (int i = 0; i < 10000; i++) { /* sign symmetry */
        double c = ((double)(tu_rand(&st) % 2000001) - 1000000.0) / 1000.0;
        CHECK(srs_quantize(-c, 0.37) == -srs_quantize(c, 0.37));
    }
}

/* srs_quantize rounds without llround: the same integer as llround(c / q)
 * for halves, their neighbours, large and random magnitudes */
static void test_quantize_is_llround(void)
{
    uint64_t st = 11, bad = 0, n = 0;
    const double big[] = {4503599627370495.5, 4503599627370496.0, 4503599627370497.0,
                          9007199254740993.0, 1e17, 0.49999999999999994, 2.5, -2.5, 0.0, -0.0};
    for (size_t i = 0; i < sizeof big / sizeof big[0]; i++, n++)
        for (int sgn = -1; sgn <= 1; sgn += 2)
            bad += srs_quantize(sgn * big[i], 1.0) != (int64_t)llround(sgn * big[i]);
    for (int i = 0; i < 200000; i++, n++) {
        /* halves k + 1/2 and their neighbours at many scales */
        double k = (double)(int64_t)(tu_rand(&st) % 4000001) - 2000000.0;
        double e = ldexp(1.0, (int)(tu_rand(&st) % 40));
        double x = (k + 0.5) * e, y = nextafter(x, 0), z = nextafter(x, 2 * x);
        bad += srs_quantize(x, 1.0) != (int64_t)llround(x);
        bad += srs_quantize(y, 1.0) != (int64_t)llround(y);
        bad += srs_quantize(z, 1.0) != (int64_t)llround(z);
        double c = ((double)(int64_t)(tu_rand(&st) >> 11) - 4503599627370496.0) * 1e-9, q = 0.0137;
        bad += srs_quantize(c, q) != (int64_t)llround(c / q);
    }
    CHECK_MSG(bad == 0, "%llu of %llu differ from llround", (unsigned long long)bad,
              (unsigned long long)n);
}

static void test_entropy_values(void)
{
    srs_histo h = {0};
    CHECK_NEAR(srs_histo_entropy(ctx, &h), 0.0, 0);
    for (int s = 0; s < 8; s++) srs_histo_add(ctx, &h, s * 1000003 - 4, 5);
    CHECK_NEAR(srs_histo_entropy(ctx, &h), 3.0, 1e-15);
    CHECK(h.total == 40 && h.used == 8);
    srs_histo_free(ctx, &h);
    /* p = (1/2, 1/4, 1/4) -> 1.5 bits */
    srs_histo_add(ctx, &h, -7, 2);
    srs_histo_add(ctx, &h, 0, 1);
    srs_histo_add(ctx, &h, 9, 1);
    CHECK_NEAR(srs_histo_entropy(ctx, &h), 1.5, 1e-15);
    srs_histo_free(ctx, &h);
}

/* Merging per-part histograms in any order gives the same entropy, bitwise. */
static void test_merge_order(void)
{
    srs_histo parts[4] = {{0}}, a = {0}, b = {0}, whole = {0};
    uint64_t st = 9;
    for (int i = 0; i < 200000; i++) {
        int64_t s = (int64_t)(tu_rand(&st) % 301) - 150;
        s = s * s * s / 1000; /* long tails */
        srs_histo_add(ctx, &parts[i % 4], s, 1);
        srs_histo_add(ctx, &whole, s, 1);
    }
    for (int k = 0; k < 4; k++) srs_histo_merge(ctx, &a, &parts[k]);
    for (int k = 3; k >= 0; k--) srs_histo_merge(ctx, &b, &parts[k]);
    double ea = srs_histo_entropy(ctx, &a), eb = srs_histo_entropy(ctx, &b), ew = srs_histo_entropy(ctx, &whole);
    CHECK(ea == eb && ea == ew);
    CHECK(a.total == 200000 && a.used == whole.used);
    CHECK(srs_histo_count(&a, 0) == srs_histo_count(&whole, 0) && srs_histo_count(&a, 0) > 0);
    for (int k = 0; k < 4; k++) srs_histo_free(ctx, &parts[k]);
    srs_histo_free(ctx, &a);
    srs_histo_free(ctx, &b);
    srs_histo_free(ctx, &whole);
}

int main(void)
{
    ctx = srs_ctx_create(NULL);
    RUN(test_quantize_rounding);
    RUN(test_quantize_is_llround);
    RUN(test_entropy_values);
    RUN(test_merge_order);
    srs_ctx_free(ctx);
    return test_summary();
}
