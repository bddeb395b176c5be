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

#include "checksum.h"

#include <stdint.h>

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
