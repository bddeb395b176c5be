/*
 * checksum.c -- XXH3-64 from Debian's xxhash.h.
 *
 * xxhash is compiled inline here (XXH_INLINE_ALL) because its streaming
 * state has a 64-byte alignment requirement and a layout that is only stable
 * within one build: inlining lets us place the state in memory from the
 * context's allocator (aligned by hand) instead of XXH3_createState's malloc.
 *
 * The inline copy is built for SSE2 only (what -O2 allows on x86-64);
 * libxxhash also exports its run-time dispatch (SSE2, AVX2 or AVX-512,
 * chosen by the CPU: one hash, the same bits on every path), which hashes
 * the output's blocks and sections in about half the instructions. The
 * one-shot hash has no state and always takes it; the streaming update works
 * on the state laid out here, so a hasher takes it only when a self-test at
 * creation shows that the library updates that layout as the inline code
 * does (it would not if the library were another version than the header).
 */
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "core/checksum.h"

#include <stdint.h>
#include <string.h>

#if defined(__x86_64__) && !defined(SRS_NO_XXH_DISPATCH)
/* from libxxhash (xxh_x86dispatch.h, which XXH_INLINE_ALL cannot include) */
extern XXH64_hash_t XXH3_64bits_dispatch(const void *input, size_t len);
extern XXH_errorcode XXH3_64bits_update_dispatch(XXH3_state_t *state, const void *input,
                                                 size_t len);
#define HASH_ONESHOT XXH3_64bits_dispatch
#define HASH_DISPATCH 1
#else
#define HASH_ONESHOT XXH3_64bits
#define HASH_DISPATCH 0
#endif

struct srs_hasher {
    void *raw;            /* what srs_malloc returned */
    XXH3_state_t *state;  /* 64-byte aligned inside raw */
    int dispatch;         /* updates through libxxhash's dispatch */
};

uint64_t srs_checksum(const void *p, size_t n)
{
    static const unsigned char empty = 0;
    return HASH_ONESHOT(n ? p : &empty, n);
}

/* 1 when libxxhash's streaming update gives the inline digest on this state:
 * a long input in uneven pieces through the dispatch, against the inline
 * one-shot hash (the accumulators, stripe count and buffer all take part). */
static int dispatch_agrees(XXH3_state_t *s)
{
#if HASH_DISPATCH
    unsigned char buf[5000];
    uint64_t x = 0x9E3779B97F4A7C15ull;
    for (size_t i = 0; i < sizeof buf; i++) x = x * 6364136223846793005ull + 1, buf[i] = (unsigned char)(x >> 56);
    XXH3_INITSTATE(s);
    XXH3_64bits_reset(s);
    const size_t cut[] = {0, 7, 300, 1500, 4099, sizeof buf};
    for (int i = 0; i < 5; i++) XXH3_64bits_update_dispatch(s, buf + cut[i], cut[i + 1] - cut[i]);
    return XXH3_64bits_digest(s) == XXH3_64bits(buf, sizeof buf);
#else
    (void)s;
    return 0;
#endif
}

srs_hasher *srs_hasher_create(srs_ctx *ctx)
{
    srs_hasher *h = srs_malloc(ctx, sizeof *h);
    if (!h) return NULL;
    h->raw = srs_malloc(ctx, sizeof(XXH3_state_t) + 64);
    if (!h->raw) {
        srs_free(ctx, h);
        return NULL;
    }
    uintptr_t a = ((uintptr_t)h->raw + 63) & ~(uintptr_t)63;
    h->state = (XXH3_state_t *)a;
    h->dispatch = dispatch_agrees(h->state);
    srs_hasher_reset(h);
    return h;
}

void srs_hasher_reset(srs_hasher *h)
{
    XXH3_INITSTATE(h->state);
    XXH3_64bits_reset(h->state);
}

void srs_hasher_update(srs_hasher *h, const void *p, size_t n)
{
#if HASH_DISPATCH
    if (n && h->dispatch) {
        XXH3_64bits_update_dispatch(h->state, p, n);
        return;
    }
#endif
    if (n) XXH3_64bits_update(h->state, p, n);
}

uint64_t srs_hasher_digest(const srs_hasher *h)
{
    return XXH3_64bits_digest(h->state);
}

void srs_hasher_free(srs_ctx *ctx, srs_hasher *h)
{
    if (!h) return;
    srs_free(ctx, h->raw);
    srs_free(ctx, h);
}

uint64_t srs_hasher_length(const srs_hasher *h)
{
    return h->state->totalLen;
}

/* Saved layout: "SRH3", xxhash version, 8 accumulators, bufferedSize,
 * nbStripesSoFar, totalLen (u64 each), then the whole 256-byte buffer: the
 * digest of a long input reads bytes of the buffer beyond bufferedSize. The
 * rest of the state (secret, limits) is what reset sets for seed 0. */
enum { HS_ACC = 8, HS_BUFSZ = HS_ACC + 64, HS_STRIPES = HS_BUFSZ + 8, HS_TOTAL = HS_STRIPES + 8,
       HS_BUF = HS_TOTAL + 8, HS_END = HS_BUF + XXH3_INTERNALBUFFER_SIZE };
_Static_assert(HS_END == SRS_HASHER_STATE_BYTES, "saved hasher state size");
#define HS_MAGIC 0x33485253u /* "SRH3" */

static void hs_put(uint8_t *p, uint64_t v, int n)
{
    for (int i = 0; i < n; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static uint64_t hs_get(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v |= (uint64_t)p[i] << (8 * i);
    return v;
}

void srs_hasher_save(const srs_hasher *h, uint8_t out[SRS_HASHER_STATE_BYTES])
{
    const XXH3_state_t *s = h->state;
    hs_put(out, HS_MAGIC, 4);
    hs_put(out + 4, XXH_VERSION_NUMBER, 4);
    for (int i = 0; i < 8; i++) hs_put(out + HS_ACC + 8 * i, s->acc[i], 8);
    hs_put(out + HS_BUFSZ, s->bufferedSize, 8);
    hs_put(out + HS_STRIPES, s->nbStripesSoFar, 8);
    hs_put(out + HS_TOTAL, s->totalLen, 8);
    memcpy(out + HS_BUF, s->buffer, XXH3_INTERNALBUFFER_SIZE);
}

int srs_hasher_load(srs_hasher *h, const uint8_t in[SRS_HASHER_STATE_BYTES])
{
    uint64_t buffered = hs_get(in + HS_BUFSZ, 8), stripes = hs_get(in + HS_STRIPES, 8);
    uint64_t total = hs_get(in + HS_TOTAL, 8);
    if (hs_get(in, 4) != HS_MAGIC || hs_get(in + 4, 4) != XXH_VERSION_NUMBER ||
        buffered > XXH3_INTERNALBUFFER_SIZE || stripes >= h->state->nbStripesPerBlock ||
        total < buffered)
        return -1;
    XXH3_state_t *s = h->state;
    XXH3_64bits_reset(s);
    for (int i = 0; i < 8; i++) s->acc[i] = hs_get(in + HS_ACC + 8 * i, 8);
    s->bufferedSize = (XXH32_hash_t)buffered;
    s->nbStripesSoFar = (size_t)stripes;
    s->totalLen = total;
    memcpy(s->buffer, in + HS_BUF, XXH3_INTERNALBUFFER_SIZE);
    return 0;
}
