/*
 * container_block.c -- the encoding both container writers share
 * (container_block.h): one implementation, so that a file written in parts
 * by several processes is byte-identical to the sequential writer's.
 */
#define ZSTD_STATIC_LINKING_ONLY /* ZSTD_createCCtx_advanced: our allocator */
#include <zstd.h>
#include <zstd_errors.h>

#include "container/container_block.h"
#include "core/checksum.h"

int srs_container_check_desc(srs_ctx *ctx, const srs_container_desc *d, const srs_basemesh *m,
                             uint64_t *vertices)
{
    if (!d) return srs_fail(ctx, SRS_E_ARG, "container writer: no description");
    if (d->kind != SRS_KIND_GEOMETRY && d->kind != SRS_KIND_WAVELET)
        return srs_fail(ctx, SRS_E_ARG, "container writer: unknown kind %d", d->kind);
    if (d->scalar != 4 && d->scalar != 8)
        return srs_fail(ctx, SRS_E_ARG, "container writer: scalar must be 4 or 8, not %d",
                        d->scalar);
    if (d->levels > SRS_CONTAINER_MAX_LEVELS || d->levels > ctx->limits.max_levels)
        return srs_fail(ctx, SRS_E_LIMIT, "container writer: %u levels exceed the limit (%u)",
                        d->levels, ctx->limits.max_levels < SRS_CONTAINER_MAX_LEVELS
                                       ? ctx->limits.max_levels : SRS_CONTAINER_MAX_LEVELS);
    if (d->zstd_level && (d->zstd_level < ZSTD_minCLevel() || d->zstd_level > ZSTD_maxCLevel()))
        return srs_fail(ctx, SRS_E_ARG, "container writer: zstd level %d outside [%d, %d]",
                        d->zstd_level, ZSTD_minCLevel(), ZSTD_maxCLevel());
    if (!m || !m->pos || !m->fv || m->nf == 0)
        return srs_fail(ctx, SRS_E_ARG, "container writer: base mesh without positions or faces");
    if (srsf_vertex_count(m->nv, m->ne, m->nf, d->levels, vertices) ||
        *vertices > ctx->limits.max_vertices || *vertices > UINT64_MAX / 24)
        return srs_fail(ctx, SRS_E_LIMIT,
                        "container writer: %u levels of a %u-face base exceed max_vertices %llu",
                        d->levels, m->nf, (unsigned long long)ctx->limits.max_vertices);
    return SRS_OK;
}

int srs_level_blocking(srs_ctx *ctx, const srs_basemesh *m, const srs_container_desc *d,
                       unsigned l, uint64_t block_bytes, srsf_blocking *b)
{
    if (!block_bytes) block_bytes = SRS_BLOCK_BYTES_DEFAULT;
    if (srsf_blocking_choose(m->nf, l, d->scalar, d->faces_per_block, block_bytes, b))
        return srs_fail(ctx, SRS_E_LIMIT, "level %u: more than 2^32 blocks of at most %llu bytes",
                        l, (unsigned long long)block_bytes);
    return SRS_OK;
}

void srs_level_header(const srs_basemesh *m, const srs_container_desc *d, unsigned l,
                      const srsf_blocking *b, uint8_t h[SRSF_SECTION_HDR])
{
    uint64_t known = 0; /* uncompressed sections have a length known upfront */
    if (!d->zstd_level) {
        known = SRSF_SECTION_HDR + b->blocks * (SRSF_BLOCK_HDR + SRSF_INDEX_ENTRY);
        for (uint64_t j = 0; j < b->blocks; j++) {
            uint64_t first, r = srsf_block_range(m, l, b, j, &first);
            known += srsf_pad8(r * 3 * (uint64_t)d->scalar);
        }
    }
    srsf_section_header(h, SRSF_TAG_LEVL, l, known, srs_level_new_count(m, l),
                        b->F | (uint64_t)b->P << 32, b->blocks);
}

/* ---- the block encoder --------------------------------------------------- */

int srs_blocker_init(srs_blocker *b, srs_ctx *ctx, const srs_basemesh *m, int scalar,
                     int zstd_level)
{
    memset(b, 0, sizeof *b);
    b->ctx = ctx;
    b->mesh = m;
    b->scalar = scalar;
    b->zstd_level = zstd_level;
    if (zstd_level) {
        ZSTD_customMem mem = {ctx->alloc.alloc, ctx->alloc.free, ctx->alloc.opaque};
        b->cctx = ZSTD_createCCtx_advanced(mem);
        if (!b->cctx)
            return srs_fail(ctx, SRS_E_NOMEM, "container writer: cannot create a zstd context");
    }
    return SRS_OK;
}

/* The old contents are dead (one level's blocks never outlive it): freeing
 * first keeps the peak at one buffer. */
static int bk_grow(srs_ctx *ctx, uint8_t **buf, size_t *cap, size_t need)
{
    if (*cap >= need) return SRS_OK;
    srs_free(ctx, *buf);
    *cap = 0;
    *buf = srs_malloc(ctx, need);
    if (!*buf) return SRS_E_NOMEM;
    *cap = need;
    return SRS_OK;
}

static void bk_setup(srs_blocker *b)
{
    b->records = srsf_block_range(b->mesh, b->lvl, &b->blk, b->block, &b->first);
    b->filled = 0;
}

/* Compresses the current block (when enabled and useful) and emits it. */
static int bk_flush(srs_blocker *b)
{
    srs_block_out o;
    size_t raw = (size_t)(b->records * 3 * (uint64_t)b->scalar);
    o.payload = b->raw;
    o.stored = raw;
    if (b->cctx && raw > 0) {
        size_t z = ZSTD_compressCCtx(b->cctx, b->zbuf, b->zcap, b->raw, raw, b->zstd_level);
        if (ZSTD_isError(z)) /* zstd allocates its workspace lazily, through our allocator */
            return srs_fail(b->ctx, ZSTD_getErrorCode(z) == ZSTD_error_memory_allocation
                                        ? SRS_E_NOMEM : SRS_E_COMPRESSION,
                            "level %u block %llu: zstd: %s", b->lvl, (unsigned long long)b->block,
                            ZSTD_getErrorName(z));
        if (z < raw) {
            o.payload = b->zbuf;
            o.stored = z;
        }
    }
    o.raw = raw;
    o.sum = srs_checksum(o.payload, o.stored);
    o.block = b->block;
    srsf_put32(o.hdr, SRSF_TAG_BLCK);
    srsf_put32(o.hdr + 4, b->lvl);
    srsf_put64(o.hdr + 8, b->first);
    srsf_put64(o.hdr + 16, raw);
    srsf_put64(o.hdr + 24, o.stored);
    srsf_put64(o.hdr + 32, o.sum);
    int rc = b->emit(b->opaque, &o);
    if (rc) return rc;
    b->block++;
    if (b->block < b->end) bk_setup(b);
    return SRS_OK;
}

/* Emits every block that is complete (including blocks of zero records). */
static int bk_ready(srs_blocker *b)
{
    while (b->block < b->end && b->filled == b->records) {
        int rc = bk_flush(b);
        if (rc) return rc;
    }
    return SRS_OK;
}

int srs_blocker_begin(srs_blocker *b, unsigned l, const srsf_blocking *blk, uint64_t j0,
                      uint64_t j1, srs_block_emit emit, void *opaque)
{
    uint64_t level = srs_level_new_count(b->mesh, l);
    b->lvl = l;
    b->blk = *blk;
    b->block = j0;
    b->end = j1;
    b->emit = emit;
    b->opaque = opaque;
    b->remaining = srsf_block_start(b->mesh, l, blk, j1) - srsf_block_start(b->mesh, l, blk, j0);
    /* a block never holds more than C records, nor more than the level */
    uint64_t blk_max = blk->C < level ? blk->C : level;
    uint64_t raw_bytes = blk_max * 3 * (uint64_t)b->scalar;
    int rc = bk_grow(b->ctx, &b->raw, &b->raw_cap, (size_t)raw_bytes);
    if (!rc && b->cctx) rc = bk_grow(b->ctx, &b->zbuf, &b->zcap, ZSTD_compressBound((size_t)raw_bytes));
    if (rc) return rc;
    if (b->block < b->end) bk_setup(b);
    return bk_ready(b);
}

int srs_blocker_put(srs_blocker *b, const double *xyz, uint64_t nrec)
{
    if (nrec > b->remaining)
        return srs_fail(b->ctx, SRS_E_ARG, "level %u: %llu records given, %llu expected", b->lvl,
                        (unsigned long long)nrec, (unsigned long long)b->remaining);
    size_t sc = (size_t)b->scalar;
    b->remaining -= nrec;
    while (nrec > 0) {
        uint64_t room = b->records - b->filled;
        uint64_t k = nrec < room ? nrec : room;
        srsf_encode(b->raw + (size_t)b->filled * 3 * sc, xyz, (size_t)k * 3, b->scalar);
        b->filled += k;
        xyz += 3 * k;
        nrec -= k;
        int rc = bk_ready(b);
        if (rc) return rc;
    }
    return SRS_OK;
}

void srs_blocker_free(srs_blocker *b)
{
    ZSTD_freeCCtx(b->cctx);
    srs_free(b->ctx, b->raw);
    srs_free(b->ctx, b->zbuf);
    memset(b, 0, sizeof *b);
}
