/* test_checksum.c -- srs_checksum and the streaming hasher give XXH3-64 of
 * the bytes whatever path hashes them (libxxhash's run-time dispatch or the
 * inline SSE2 code, checksum.c), for every length class of XXH3 and any way
 * of cutting the input into updates, and a saved state continues the same. */
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "core/checksum.h"
#include "testutil.h"
#include "util.h"

#include <stdlib.h>

static uint64_t rs = 12345;

static unsigned char *random_bytes(size_t n)
{
    unsigned char *p = malloc(n ? n : 1);
    for (size_t i = 0; i < n; i++) p[i] = (unsigned char)(tu_rand(&rs) >> 56);
    return p;
}

/* the reference: xxhash's inline scalar/SSE2 code, compiled into this test */
static uint64_t reference(const unsigned char *p, size_t n) { return XXH3_64bits(p, n); }

static void test_one_shot_lengths(void)
{
    size_t big = (size_t)3 << 20;
    unsigned char *p = random_bytes(big);
    int bad = 0;
    /* 0-16, 17-128, 129-240, long inputs, block and stripe edges */
    for (size_t n = 0; n <= 5000; n++) bad += srs_checksum(p, n) != reference(p, n);
    const size_t edge[] = {1023, 1024, 1025, 16383, 16384, 65536 + 63, (size_t)1 << 20, big};
    for (int i = 0; i < 8; i++)
        for (size_t off = 0; off < 3; off++) bad += srs_checksum(p + off, edge[i] - off) != reference(p + off, edge[i] - off);
    CHECK_MSG(bad == 0, "%d one-shot hashes differ from XXH3", bad);
    CHECK(srs_checksum(NULL, 0) == reference(p, 0));
    free(p);
}

static void test_streaming_pieces(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    size_t n = (size_t)2 << 20;
    unsigned char *p = random_bytes(n);
    srs_hasher *h = srs_hasher_create(ctx), *g = srs_hasher_create(ctx);
    CHECK(h && g);
    int bad = 0;
    for (int trial = 0; trial < 40; trial++) {
        size_t len = trial < 20 ? (size_t)(tu_rand(&rs) % 70000) : n - (size_t)(tu_rand(&rs) % 1000);
        srs_hasher_reset(h);
        for (size_t at = 0; at < len;) {
            /* pieces of 0 to 300 bytes, or large ones */
            size_t k = tu_rand(&rs) % 4 ? (size_t)(tu_rand(&rs) % 301) : (size_t)(tu_rand(&rs) % 200000);
            if (k > len - at) k = len - at;
            srs_hasher_update(h, p + at, k);
            at += k;
            if (trial % 5 == 0 && at < len) { /* continued from a saved state */
                uint8_t st[SRS_HASHER_STATE_BYTES];
                srs_hasher_save(h, st);
                CHECK(srs_hasher_load(g, st) == 0);
                srs_hasher *t = h; h = g; g = t;
            }
        }
        bad += srs_hasher_length(h) != len;
        bad += srs_hasher_digest(h) != reference(p, len);
    }
    CHECK_MSG(bad == 0, "%d streaming hashes differ from XXH3", bad);
    srs_hasher_free(ctx, h);
    srs_hasher_free(ctx, g);
    srs_ctx_free(ctx);
    free(p);
}

int main(void)
{
    RUN(test_one_shot_lengths);
    RUN(test_streaming_pieces);
    return test_summary();
}
