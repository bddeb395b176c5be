/*
 * container_block.h -- what the sequential writer (container_write.c) and the
 * writer of parts (container_pwrite.c) share, so that both produce the same
 * bytes: the description check, the LEVL section header, and the encoder
 * that turns a level's records into blocks (docs/spec/FORMAT.md section 6).
 * Internal to the container.
 */
#ifndef SRS_CONTAINER_BLOCK_H
#define SRS_CONTAINER_BLOCK_H

#include "container/container_fmt.h"

/* Validates a writer's description against the base mesh (the rules of
 * srs_writer_open) and sets *vertices to V_N. */
int srs_container_check_desc(srs_ctx *ctx, const srs_container_desc *d, const srs_basemesh *m,
                             uint64_t *vertices);

/* The writer's blocking of level l for a block byte cap (0 = default);
 * SRS_E_LIMIT when the level would need more than 2^32 - 1 blocks. */
int srs_level_blocking(srs_ctx *ctx, const srs_basemesh *m, const srs_container_desc *d,
                       unsigned l, uint64_t block_bytes, srsf_blocking *b);

/* The first record of block j of level l; R_l for j = the block count. */
static inline uint64_t srsf_block_start(const srs_basemesh *m, unsigned l, const srsf_blocking *b,
                                        uint64_t j)
{
    uint64_t first;
    if (j >= b->blocks) return srs_level_new_count(m, l);
    srsf_block_range(m, l, b, j, &first);
    return first;
}

/* A section header (docs/spec/FORMAT.md section 4). */
static inline void srsf_section_header(uint8_t h[SRSF_SECTION_HDR], uint32_t tag, uint32_t level,
                                       uint64_t length, uint64_t a, uint64_t b, uint64_t c)
{
    srsf_put32(h, tag);
    srsf_put32(h + 4, level);
    srsf_put64(h + 8, length);
    srsf_put64(h + 16, a);
    srsf_put64(h + 24, b);
    srsf_put64(h + 32, c);
}

/* The header of LEVL section l; its length field is the section's length
 * when uncompressed (every block size is known), 0 when compressed. */
void srs_level_header(const srs_basemesh *m, const srs_container_desc *d, unsigned l,
                      const srsf_blocking *b, uint8_t h[SRSF_SECTION_HDR]);

/* Bytes a block whose payload is `stored` bytes takes in its section. */
static inline uint64_t srsf_block_bytes(uint64_t stored) { return SRSF_BLOCK_HDR + srsf_pad8(stored); }

/* A block index entry (docs/spec/FORMAT.md section 6.2). */
static inline void srsf_index_put(uint8_t e[SRSF_INDEX_ENTRY], uint64_t offset, uint64_t raw,
                                  uint64_t stored, uint64_t sum)
{
    srsf_put64(e, offset);
    srsf_put64(e + 8, raw);
    srsf_put64(e + 16, stored);
    srsf_put64(e + 24, sum);
}

/* One encoded block, handed to the blocker's emit callback: the bytes are
 * hdr, then payload (stored bytes), then zero padding to a multiple of 8. */
typedef struct {
    uint8_t hdr[SRSF_BLOCK_HDR];
    const uint8_t *payload;
    size_t stored;
    uint64_t raw, sum;
    uint64_t block; /* its number in the level */
} srs_block_out;

typedef int (*srs_block_emit)(void *opaque, const srs_block_out *b);

/* Encodes consecutive blocks [j0, j1) of one level from records given in
 * file order in any chunking; each block is emitted as soon as it is
 * complete, blocks of zero records included. */
typedef struct {
    srs_ctx *ctx;
    const srs_basemesh *mesh;
    int scalar, zstd_level;
    struct ZSTD_CCtx_s *cctx; /* NULL when uncompressed */
    uint8_t *raw, *zbuf;
    size_t raw_cap, zcap;
    unsigned lvl;
    srsf_blocking blk;
    uint64_t block, end;              /* next block to fill; one past the last */
    uint64_t first, records, filled;  /* the block being filled */
    uint64_t remaining;               /* records still expected */
    srs_block_emit emit;
    void *opaque;
} srs_blocker;

/* Zeroes *b and creates zstd's context when zstd_level != 0. */
int srs_blocker_init(srs_blocker *b, srs_ctx *ctx, const srs_basemesh *m, int scalar,
                     int zstd_level);
/* Starts blocks [j0, j1) of level l (j0 <= j1 <= blk->blocks) and emits the
 * leading empty ones. Buffers hold one block of at most C records. */
int srs_blocker_begin(srs_blocker *b, unsigned l, const srsf_blocking *blk, uint64_t j0,
                      uint64_t j1, srs_block_emit emit, void *opaque);
/* Appends nrec records (3 doubles each); nrec <= b->remaining (SRS_E_ARG). */
int srs_blocker_put(srs_blocker *b, const double *xyz, uint64_t nrec);
/* Whether every block of [j0, j1) has been emitted. */
static inline int srs_blocker_done(const srs_blocker *b) { return b->block == b->end; }
void srs_blocker_free(srs_blocker *b);

#endif
