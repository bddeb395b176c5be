/*
 * checksum.h -- XXH3-64 (seed 0), the checksum of every .srm/.srw section and
 * block (docs/spec/FORMAT.md), one-shot and streaming.
 */
#ifndef SRS_CHECKSUM_H
#define SRS_CHECKSUM_H

#include "core/core.h"

/* XXH3-64 with seed 0 of n bytes at p (p may be NULL when n == 0). */
uint64_t srs_checksum(const void *p, size_t n);

/* Streaming XXH3-64: equal to srs_checksum of the concatenated updates. */
typedef struct srs_hasher srs_hasher;
/* NULL (and SRS_E_NOMEM on ctx) when out of memory. Starts reset. */
srs_hasher *srs_hasher_create(srs_ctx *ctx);
void srs_hasher_reset(srs_hasher *h);
void srs_hasher_update(srs_hasher *h, const void *p, size_t n);
uint64_t srs_hasher_digest(const srs_hasher *h);
void srs_hasher_free(srs_ctx *ctx, srs_hasher *h);

/* The bytes hashed since the last reset. */
uint64_t srs_hasher_length(const srs_hasher *h);

/* A streaming state as bytes, so that a hash over data produced by several
 * processes can be continued by each in turn (container_pwrite.h): little-
 * endian fields plus the xxhash version, valid between builds that use the
 * same xxhash version on any host. */
#define SRS_HASHER_STATE_BYTES 352
void srs_hasher_save(const srs_hasher *h, uint8_t out[SRS_HASHER_STATE_BYTES]);
/* Replaces h's state; -1 (h unchanged) if the bytes are not a saved state of
 * this xxhash version. */
int srs_hasher_load(srs_hasher *h, const uint8_t in[SRS_HASHER_STATE_BYTES]);

#endif
