/* test_rangecoder.c -- the adaptive binary range coder: round trips, exact
 * prefix behaviour, efficiency, hostile input. */
#include "coder/rangecoder.h"
#include "testutil.h"
#include "util.h"

enum { NCTX = 8 };

/* A deterministic decision sequence: context k has P(1) = probs[k]. */
static void make_bits(uint64_t seed, size_t n, const double *probs, uint8_t *bits, uint8_t *ctxs)
{
    uint64_t s = seed;
    for (size_t i = 0; i < n; i++) {
        ctxs[i] = (uint8_t)(tu_rand(&s) % NCTX);
        double u = (double)(tu_rand(&s) >> 11) / 9007199254740992.0;
        bits[i] = u < probs[ctxs[i]];
    }
}

static size_t encode_bits(srs_ctx *ctx, const uint8_t *bits, const uint8_t *ctxs, size_t n,
                          uint8_t **out)
{
    srs_rc_model m[NCTX];
    srs_rc_models_init(m, NCTX);
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, SIZE_MAX);
    for (size_t i = 0; i < n; i++) srs_rc_encode(&e, &m[ctxs[i]], bits[i]);
    if (srs_rc_enc_finish(&e)) { srs_rc_enc_free(&e); *out = NULL; return 0; }
    *out = e.buf;
    return e.len;
}

/* Decodes until the stream stops determining decisions; returns how many
 * matched `bits` before the first mismatch or stop (mismatch: *bad = 1). */
static size_t decode_bits(const uint8_t *buf, size_t len, const uint8_t *bits, const uint8_t *ctxs,
                          size_t n, int *bad)
{
    srs_rc_model m[NCTX];
    srs_rc_models_init(m, NCTX);
    srs_rc_dec d;
    srs_rc_dec_init(&d, buf, len);
    *bad = 0;
    size_t i = 0;
    for (; i < n; i++) {
        int b = srs_rc_decode(&d, &m[ctxs[i]]);
        if (b < 0) break;
        if (b != bits[i]) { *bad = 1; break; }
    }
    return i;
}

static void test_round_trip(void)
{
    static const double probs[][NCTX] = {
        {0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5},
        {0.01, 0.99, 0.1, 0.9, 0.3, 0.7, 0.001, 0.999},
        {0, 1, 0, 1, 0, 1, 0, 1}, /* deterministic contexts: long carry / 0xFF runs */
    };
    srs_ctx *ctx = srs_ctx_create(NULL);
    enum { N = 200000 };
    uint8_t *bits = malloc(N), *ctxs = malloc(N);
    for (size_t p = 0; p < sizeof probs / sizeof probs[0]; p++) {
        make_bits(17 + p, N, probs[p], bits, ctxs);
        uint8_t *buf;
        size_t len = encode_bits(ctx, bits, ctxs, N, &buf);
        CHECK(buf != NULL);
        int bad;
        size_t got = decode_bits(buf, len, bits, ctxs, N, &bad);
        CHECK_MSG(got == N && !bad, "set %zu: %zu of %d decoded, bad %d", p, got, N, bad);
        srs_free(ctx, buf);
    }
    free(bits);
    free(ctxs);
    srs_ctx_free(ctx);
}

/* Every prefix decodes a prefix of the decisions (never a wrong one), the
 * count never decreases with the length, and the whole stream gives all. */
static void test_every_prefix(void)
{
    static const double probs[NCTX] = {0.5, 0.02, 0.98, 0.2, 0.8, 0.4, 0.6, 0.0};
    srs_ctx *ctx = srs_ctx_create(NULL);
    enum { N = 6000 };
    uint8_t bits[N], ctxs[N];
    make_bits(99, N, probs, bits, ctxs);
    uint8_t *buf;
    size_t len = encode_bits(ctx, bits, ctxs, N, &buf);
    CHECK(len > 100);
    size_t last = 0;
    int ok = 1;
    for (size_t l = 0; l <= len && ok; l++) {
        int bad;
        size_t got = decode_bits(buf, l, bits, ctxs, N, &bad);
        CHECK_MSG(!bad, "prefix %zu decodes a wrong decision at %zu", l, got);
        CHECK_MSG(got >= last, "prefix %zu: %zu decisions after %zu", l, got, last);
        /* a byte carries at most ~8 bits of information: no big jumps at the end */
        if (l == len) CHECK_MSG(got == N, "full stream: %zu of %d", got, N);
        if (bad || got < last) ok = 0;
        last = got;
    }
    /* the prefix determines nearly all it can: one byte short loses little */
    int bad;
    size_t most = decode_bits(buf, len - 1, bits, ctxs, N, &bad);
    CHECK_MSG(most + 64 >= N, "one byte short of the end: only %zu of %d", most, N);
    /* and the termination is minimal: the last byte is needed */
    CHECK_MSG(most < N, "the stream's last byte is redundant");
    srs_free(ctx, buf);
    srs_ctx_free(ctx);
}

/* Skewed i.i.d. bits code close to their entropy. */
static void test_efficiency(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    enum { N = 400000 };
    static const double probs[NCTX] = {0.05, 0.05, 0.05, 0.05, 0.3, 0.3, 0.3, 0.3};
    uint8_t *bits = malloc(N), *ctxs = malloc(N);
    make_bits(5, N, probs, bits, ctxs);
    double h = 0;
    for (int k = 0; k < NCTX; k++) {
        double p = probs[k];
        h += -(p * log2(p) + (1 - p) * log2(1 - p)) / NCTX;
    }
    uint8_t *buf;
    size_t len = encode_bits(ctx, bits, ctxs, N, &buf);
    double ideal = h * N / 8;
    CHECK_MSG(len < ideal * 1.03 && len > ideal * 0.97, "%zu bytes for an entropy of %.0f", len, ideal);
    srs_free(ctx, buf);
    free(bits);
    free(ctxs);
    srs_ctx_free(ctx);
}

/* Arbitrary bytes decode to some decisions, deterministically, and random
 * bytes are never "short": the decoder never reads out of bounds (ASan). */
static void test_garbage(void)
{
    uint64_t s = 3;
    for (int trial = 0; trial < 200; trial++) {
        size_t len = tu_rand(&s) % 64;
        uint8_t buf[64];
        for (size_t i = 0; i < len; i++) buf[i] = (uint8_t)tu_rand(&s);
        if (trial % 3 == 0) memset(buf, 0xFF, len);
        srs_rc_model m[4];
        srs_rc_models_init(m, 4);
        srs_rc_dec d;
        srs_rc_dec_init(&d, buf, len);
        size_t n = 0;
        while (n < 100000 && srs_rc_decode(&d, &m[n % 4]) >= 0) n++;
        CHECK(n <= 100000);
        CHECK(d.decisions == n);
    }
}

/* A budgeted encoder: once full, its first stop_at bytes are final (equal
 * to those of the unbudgeted stream). */
static void test_budget(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    enum { N = 50000 };
    static const double probs[NCTX] = {0.5, 0.1, 0.9, 0.5, 0.5, 0.3, 0.7, 0.5};
    uint8_t *bits = malloc(N), *ctxs = malloc(N);
    make_bits(11, N, probs, bits, ctxs);
    uint8_t *full;
    size_t len = encode_bits(ctx, bits, ctxs, N, &full);
    size_t stop = len / 3;
    srs_rc_model m[NCTX];
    srs_rc_models_init(m, NCTX);
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, stop);
    size_t i = 0;
    while (i < N && !srs_rc_enc_full(&e)) {
        srs_rc_encode(&e, &m[ctxs[i]], bits[i]);
        i++;
    }
    CHECK(srs_rc_enc_full(&e));
    CHECK(i < N);
    CHECK(e.len >= stop && memcmp(e.buf, full, stop) == 0);
    srs_rc_enc_free(&e);
    srs_free(ctx, full);
    free(bits);
    free(ctxs);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_round_trip);
    RUN(test_every_prefix);
    RUN(test_efficiency);
    RUN(test_garbage);
    RUN(test_budget);
    return test_summary();
}
