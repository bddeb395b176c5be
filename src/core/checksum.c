/*
 * checksum.c -- XXH3-64 from Debian's xxhash.h.
 *
 * xxhash is compiled inline here (XXH_INLINE_ALL) because its streaming
 * state has a 64-byte alignment requirement and a layout that is only stable
 * within one build: inlining lets us place the state in memory from the
 * context's allocator (aligned by hand) instead of XXH3_createState's malloc.
 */
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "core/checksum.h"

#include <stdint.h>
#include <string.h>

struct srs_hasher {
    void *raw;            /* what srs_malloc returned */
    XXH3_state_t *state;  /* 64-byte aligned inside raw */
};

uint64_t srs_checksum(const void *p, size_t n)
{
    static const unsigned char empty = 0;
    return XXH3_64bits(n ? p : &empty, n);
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
