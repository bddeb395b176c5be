/*
 * container_write.c -- the sequential writer of .srm/.srw containers
 * (docs/FORMAT.md). Never seeks: everything whose size or checksum is only
 * known at the end (block index, section table) is written after the data it
 * describes.
 */
#define ZSTD_STATIC_LINKING_ONLY /* ZSTD_createCCtx_advanced: our allocator */
#include <zstd.h>
#include <zstd_errors.h>

#include "container_fmt.h"
#include "checksum.h"

#include <stdlib.h>
#include <string.h>

enum { W_OUT_BYTES = 1 << 20 };
enum { W_IDLE, W_LEVEL, W_ORIG, W_DONE };

typedef struct {
    uint32_t tag, level;
    uint64_t offset, length, checksum, index_offset, index_checksum;
} w_entry;

struct srs_writer {
    srs_ctx *ctx;
    srs_sink sink;
    srs_container_desc desc;
    const srs_basemesh *mesh;
    uint64_t vertices; /* of M^N */
    int err;           /* sticky: the first failure */
    int state;
    unsigned next_level;

    uint8_t *out;      /* output buffer, W_OUT_BYTES */
    size_t out_len;
    uint64_t pos;      /* bytes emitted so far = file offset */
    srs_hasher *hash;  /* of the current section */
    uint64_t sec_start;

    w_entry *table;
    unsigned ntable, table_cap;

    /* current level */
    unsigned lvl;
    uint64_t block_bytes; /* cap on a block's raw bytes */
    srsf_blocking blk;
    uint32_t nblocks, block;
    uint64_t level_records, level_done;
    uint64_t block_first, block_records, block_filled; /* records */
    uint8_t *raw, *zbuf;
    size_t raw_cap, zcap;
    uint8_t *index;
    ZSTD_CCtx *cctx;

    /* side information, meta, original indices */
    double params[SRS_CONTAINER_MAX_LEVELS + 1][SRS_LEVEL_PARAMS_MAX];
    unsigned nparams[SRS_CONTAINER_MAX_LEVELS + 1];
    int has_params;
    char *meta;
    size_t meta_len;
    unsigned meta_pairs;
    uint64_t orig_done;
    int orig_width;
};

/* ---- output ------------------------------------------------------------ */

static int w_flush(srs_writer *w)
{
    if (w->out_len == 0) return SRS_OK;
    int rc = w->sink.write(w->sink.opaque, w->out, w->out_len);
    w->out_len = 0;
    if (rc) return srs_fail_keep(w->ctx, rc, "container write failed at offset %llu",
                                 (unsigned long long)w->pos);
    return SRS_OK;
}

/* Appends bytes to the output, hashing them into the current section. */
static int w_emit(srs_writer *w, const void *p, size_t n)
{
    if (w->err) return w->err;
    srs_hasher_update(w->hash, p, n);
    w->pos += n;
    if (n >= W_OUT_BYTES) {
        int rc = w_flush(w);
        if (!rc) rc = w->sink.write(w->sink.opaque, p, n);
        if (rc) return w->err = srs_fail_keep(w->ctx, rc, "container write failed");
        return SRS_OK;
    }
    if (w->out_len + n > W_OUT_BYTES) {
        int rc = w_flush(w);
        if (rc) return w->err = rc;
    }
    memcpy(w->out + w->out_len, p, n);
    w->out_len += n;
    return SRS_OK;
}

static int w_pad(srs_writer *w)
{
    static const uint8_t zero[8];
    size_t k = (size_t)(srsf_pad8(w->pos) - w->pos);
    return k ? w_emit(w, zero, k) : SRS_OK;
}

/* Section header: tag, level, total length (0 = not known yet), a, b, c. */
static int w_section_begin(srs_writer *w, uint32_t tag, uint32_t level, uint64_t length,
                           uint64_t a, uint64_t b, uint64_t c)
{
    uint8_t h[SRSF_SECTION_HDR] = {0};
    srsf_put32(h, tag);
    srsf_put32(h + 4, level);
    srsf_put64(h + 8, length);
    srsf_put64(h + 16, a);
    srsf_put64(h + 24, b);
    srsf_put64(h + 32, c);
    srs_hasher_reset(w->hash);
    w->sec_start = w->pos;
    return w_emit(w, h, sizeof h);
}

static int w_section_end(srs_writer *w, uint32_t tag, uint32_t level, uint64_t index_offset,
                         uint64_t index_checksum)
{
    int rc = w_pad(w);
    if (rc) return rc;
    if (w->ntable == w->table_cap)
        return w->err = srs_fail(w->ctx, SRS_E_GENERIC, "container: section table overflow");
    w_entry *e = &w->table[w->ntable++];
    e->tag = tag;
    e->level = level;
    e->offset = w->sec_start;
    e->length = w->pos - w->sec_start;
    e->checksum = srs_hasher_digest(w->hash);
    e->index_offset = index_offset;
    e->index_checksum = index_checksum;
    return SRS_OK;
}

/* Emits a small in-memory payload as a whole section. */
static int w_section_small(srs_writer *w, uint32_t tag, uint64_t a, uint64_t b, uint64_t c,
                           const void *payload, size_t n)
{
    uint64_t len = SRSF_SECTION_HDR + srsf_pad8(n);
    int rc = w_section_begin(w, tag, 0, len, a, b, c);
    if (!rc) rc = w_emit(w, payload, n);
    if (!rc) rc = w_section_end(w, tag, 0, 0, 0);
    return rc;
}

/* ---- header and base ------------------------------------------------------- */

static int w_header(srs_writer *w)
{
    const srs_basemesh *m = w->mesh;
    uint8_t h[SRSF_HEADER_BYTES] = {0};
    memcpy(h, SRSF_MAGIC, 8);
    srsf_put16(h + SRSF_H_VMAJOR, SRSF_VERSION_MAJOR);
    srsf_put16(h + SRSF_H_VMINOR, SRSF_VERSION_MINOR);
    srsf_put32(h + SRSF_H_SIZE, SRSF_HEADER_BYTES);
    srsf_put32(h + SRSF_H_KIND, (uint32_t)w->desc.kind);
    srsf_put32(h + SRSF_H_SCALAR, (uint32_t)w->desc.scalar);
    srsf_put32(h + SRSF_H_LEVELS, w->desc.levels);
    srsf_put32(h + SRSF_H_NV, m->nv);
    srsf_put32(h + SRSF_H_NF, m->nf);
    srsf_put32(h + SRSF_H_NE, m->ne);
    srsf_put32(h + SRSF_H_COMP, w->desc.zstd_level ? SRSF_COMP_ZSTD : SRSF_COMP_NONE);
    srsf_put32(h + SRSF_H_CLEVEL, (uint32_t)w->desc.zstd_level);
    srsf_put32(h + SRSF_H_FPB, w->desc.faces_per_block);
    srsf_put64(h + SRSF_H_VERTICES, w->vertices);
    srsf_put64(h + SRSF_H_CHECKSUM, srs_checksum(h, SRSF_H_CHECKSUM));
    return w_emit(w, h, sizeof h);
}

static int w_base(srs_writer *w)
{
    const srs_basemesh *m = w->mesh;
    uint64_t payload = (uint64_t)m->nv * 24 + (uint64_t)m->nf * 12;
    int rc = w_section_begin(w, SRSF_TAG_BASE, 0, SRSF_SECTION_HDR + srsf_pad8(payload), m->nv,
                             m->nf, 0);
    uint8_t buf[4096];
    /* positions and indices go through a small buffer: converts on any host */
    for (uint32_t v = 0; !rc && v < m->nv;) {
        uint32_t k = m->nv - v < 170 ? m->nv - v : 170; /* 170 * 24 <= 4096 */
        srsf_encode(buf, m->pos + 3 * (size_t)v, 3 * (size_t)k, 8);
        rc = w_emit(w, buf, 24 * (size_t)k);
        v += k;
    }
    for (size_t i = 0; !rc && i < 3 * (size_t)m->nf;) {
        size_t k = 3 * (size_t)m->nf - i < 1024 ? 3 * (size_t)m->nf - i : 1024;
        for (size_t j = 0; j < k; j++) srsf_put32(buf + 4 * j, m->fv[i + j]);
        rc = w_emit(w, buf, 4 * k);
        i += k;
    }
    if (!rc) rc = w_section_end(w, SRSF_TAG_BASE, 0, 0, 0);
    return rc;
}

/* ---- open -------------------------------------------------------------- */

static int w_check_desc(srs_ctx *ctx, const srs_container_desc *d, const srs_basemesh *m,
                        uint64_t *vertices)
{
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

int srs_writer_open(srs_ctx *ctx, srs_sink sink, const srs_container_desc *desc,
                    const srs_basemesh *base, srs_writer **out)
{
    *out = NULL;
    uint64_t vertices = 0;
    if (!desc) return srs_fail(ctx, SRS_E_ARG, "container writer: no description");
    int rc = w_check_desc(ctx, desc, base, &vertices);
    if (rc) return rc;
    srs_writer *w = srs_calloc(ctx, 1, sizeof *w);
    if (!w) return SRS_E_NOMEM;
    w->ctx = ctx;
    w->sink = sink;
    w->desc = *desc;
    w->mesh = base;
    w->vertices = vertices;
    w->next_level = 1;
    w->block_bytes = SRS_BLOCK_BYTES_DEFAULT;
    w->table_cap = desc->levels + 8;
    w->out = srs_malloc(ctx, W_OUT_BYTES);
    w->hash = srs_hasher_create(ctx);
    w->table = srs_calloc(ctx, w->table_cap, sizeof *w->table);
    if (!w->out || !w->hash || !w->table) {
        srs_writer_free(w);
        return SRS_E_NOMEM;
    }
    if (desc->zstd_level) {
        ZSTD_customMem mem = {ctx->alloc.alloc, ctx->alloc.free, ctx->alloc.opaque};
        w->cctx = ZSTD_createCCtx_advanced(mem);
        if (!w->cctx) {
            srs_writer_free(w);
            return srs_fail(ctx, SRS_E_NOMEM, "container writer: cannot create a zstd context");
        }
    }
    rc = w_header(w);
    if (!rc) rc = w_base(w);
    if (rc) {
        srs_writer_free(w);
        return rc;
    }
    *out = w;
    return SRS_OK;
}

/* ---- levels ------------------------------------------------------------- */

/* The old contents are dead (one level's blocks never outlive it): freeing
 * first keeps the peak at one buffer. */
static int w_grow(srs_writer *w, uint8_t **buf, size_t *cap, size_t need)
{
    if (*cap >= need) return SRS_OK;
    srs_free(w->ctx, *buf);
    *cap = 0;
    *buf = srs_malloc(w->ctx, need);
    if (!*buf) return w->err = SRS_E_NOMEM;
    *cap = need;
    return SRS_OK;
}

static void w_block_setup(srs_writer *w)
{
    w->block_records = srsf_block_range(w->mesh, w->lvl, &w->blk, w->block, &w->block_first);
    w->block_filled = 0;
}

/* Compresses (when enabled and useful) and emits the current block. */
static int w_block_flush(srs_writer *w)
{
    size_t raw = (size_t)(w->block_records * 3 * (uint64_t)w->desc.scalar);
    const uint8_t *payload = w->raw;
    size_t stored = raw;
    if (w->cctx && raw > 0) {
        size_t z = ZSTD_compressCCtx(w->cctx, w->zbuf, w->zcap, w->raw, raw, w->desc.zstd_level);
        if (ZSTD_isError(z)) /* zstd allocates its workspace lazily, through our allocator */
            return w->err = srs_fail(w->ctx, ZSTD_getErrorCode(z) == ZSTD_error_memory_allocation
                                                 ? SRS_E_NOMEM : SRS_E_COMPRESSION,
                                     "level %u block %u: zstd: %s", w->lvl, w->block,
                                     ZSTD_getErrorName(z));
        if (z < raw) {
            payload = w->zbuf;
            stored = z;
        }
    }
    uint64_t sum = srs_checksum(payload, stored);
    uint64_t off = w->pos;
    uint8_t h[SRSF_BLOCK_HDR];
    srsf_put32(h, SRSF_TAG_BLCK);
    srsf_put32(h + 4, w->lvl);
    srsf_put64(h + 8, w->block_first);
    srsf_put64(h + 16, raw);
    srsf_put64(h + 24, stored);
    srsf_put64(h + 32, sum);
    int rc = w_emit(w, h, sizeof h);
    if (!rc) rc = w_emit(w, payload, stored);
    if (!rc) rc = w_pad(w);
    if (rc) return rc;
    uint8_t *e = w->index + (size_t)w->block * SRSF_INDEX_ENTRY;
    srsf_put64(e, off);
    srsf_put64(e + 8, raw);
    srsf_put64(e + 16, stored);
    srsf_put64(e + 24, sum);
    w->block++;
    if (w->block < w->nblocks) w_block_setup(w);
    return SRS_OK;
}

/* Emits every block that is complete (including blocks of zero records). */
static int w_blocks_ready(srs_writer *w)
{
    while (w->block < w->nblocks && w->block_filled == w->block_records) {
        int rc = w_block_flush(w);
        if (rc) return rc;
    }
    return SRS_OK;
}

static int w_usable(srs_writer *w, int state, const char *what)
{
    if (w->err) return w->err;
    if (w->state == W_DONE)
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: %s after finish", what);
    if (state >= 0 && w->state != state)
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: %s out of order", what);
    return SRS_OK;
}

int srs_writer_level_begin(srs_writer *w, unsigned l)
{
    int rc = w_usable(w, W_IDLE, "level_begin");
    if (rc) return rc;
    if (l != w->next_level || l > w->desc.levels)
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: level %u given, level %u expected",
                        l, w->next_level);
    const srs_basemesh *m = w->mesh;
    w->lvl = l;
    w->level_records = srs_level_new_count(m, l);
    w->level_done = 0;
    if (srsf_blocking_choose(m->nf, l, w->desc.scalar, w->desc.faces_per_block, w->block_bytes,
                             &w->blk))
        return w->err = srs_fail(w->ctx, SRS_E_LIMIT,
                                 "level %u: more than 2^32 blocks of at most %llu bytes", l,
                                 (unsigned long long)w->block_bytes);
    w->nblocks = (uint32_t)w->blk.blocks;
    w->block = 0;
    /* a block never holds more than C records, nor more than the level */
    uint64_t blk_max = w->blk.C < w->level_records ? w->blk.C : w->level_records;
    uint64_t raw_bytes = blk_max * 3 * (uint64_t)w->desc.scalar;
    if ((uint64_t)w->nblocks * SRSF_INDEX_ENTRY > SIZE_MAX / 2)
        return w->err = srs_fail(w->ctx, SRS_E_LIMIT, "level %u: block index too large", l);
    srs_free(w->ctx, w->index);
    w->index = srs_malloc(w->ctx, (size_t)w->nblocks * SRSF_INDEX_ENTRY);
    if (!w->index) return w->err = SRS_E_NOMEM;
    rc = w_grow(w, &w->raw, &w->raw_cap, (size_t)raw_bytes);
    if (!rc && w->cctx) rc = w_grow(w, &w->zbuf, &w->zcap, ZSTD_compressBound((size_t)raw_bytes));
    if (rc) return rc;
    uint64_t known = 0; /* uncompressed sections have a length known upfront */
    if (!w->cctx) {
        known = SRSF_SECTION_HDR + (uint64_t)w->nblocks * (SRSF_BLOCK_HDR + SRSF_INDEX_ENTRY);
        for (uint32_t b = 0; b < w->nblocks; b++) {
            uint64_t first, r = srsf_block_range(m, l, &w->blk, b, &first);
            known += srsf_pad8(r * 3 * (uint64_t)w->desc.scalar);
        }
    }
    rc = w_section_begin(w, SRSF_TAG_LEVL, l, known, w->level_records,
                         w->blk.F | (uint64_t)w->blk.P << 32, w->nblocks);
    if (rc) return rc;
    w->state = W_LEVEL;
    w_block_setup(w);
    return w_blocks_ready(w);
}

int srs_writer_block_bytes(srs_writer *w, uint64_t bytes)
{
    int rc = w_usable(w, W_IDLE, "block_bytes");
    if (rc) return rc;
    w->block_bytes = bytes ? bytes : SRS_BLOCK_BYTES_DEFAULT;
    return SRS_OK;
}

int srs_writer_put(srs_writer *w, const double *xyz, uint64_t nrec)
{
    int rc = w_usable(w, W_LEVEL, "put");
    if (rc) return rc;
    if (nrec > w->level_records - w->level_done)
        return srs_fail(w->ctx, SRS_E_ARG,
                        "container writer: level %u holds %llu records, %llu given",
                        w->lvl, (unsigned long long)w->level_records,
                        (unsigned long long)(w->level_done + nrec));
    size_t sc = (size_t)w->desc.scalar;
    while (nrec > 0) {
        uint64_t room = w->block_records - w->block_filled;
        uint64_t k = nrec < room ? nrec : room;
        srsf_encode(w->raw + (size_t)w->block_filled * 3 * sc, xyz, (size_t)k * 3, w->desc.scalar);
        w->block_filled += k;
        w->level_done += k;
        xyz += 3 * k;
        nrec -= k;
        rc = w_blocks_ready(w);
        if (rc) return rc;
    }
    return SRS_OK;
}

int srs_writer_level_end(srs_writer *w)
{
    int rc = w_usable(w, W_LEVEL, "level_end");
    if (rc) return rc;
    if (w->level_done != w->level_records || w->block != w->nblocks)
        return srs_fail(w->ctx, SRS_E_ARG,
                        "container writer: level %u ended after %llu of %llu records", w->lvl,
                        (unsigned long long)w->level_done, (unsigned long long)w->level_records);
    uint64_t index_offset = w->pos;
    size_t ib = (size_t)w->nblocks * SRSF_INDEX_ENTRY;
    uint64_t index_sum = srs_checksum(w->index, ib);
    rc = w_emit(w, w->index, ib);
    if (!rc) rc = w_section_end(w, SRSF_TAG_LEVL, w->lvl, index_offset, index_sum);
    if (rc) return rc;
    w->state = W_IDLE;
    w->next_level++;
    return SRS_OK;
}

/* ---- side information, meta, original indices --------------------------- */

int srs_writer_level_params(srs_writer *w, unsigned l, const double *p, unsigned n)
{
    int rc = w_usable(w, -1, "level_params");
    if (rc) return rc;
    if (l > w->desc.levels || n > SRS_LEVEL_PARAMS_MAX || (n && !p))
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: level params (level %u, %u values)",
                        l, n);
    memset(w->params[l], 0, sizeof w->params[l]);
    if (n) memcpy(w->params[l], p, n * sizeof *p);
    w->nparams[l] = n;
    w->has_params = 1;
    return SRS_OK;
}

int srs_writer_meta(srs_writer *w, const char *key, const char *value)
{
    int rc = w_usable(w, -1, "meta");
    if (rc) return rc;
    if (!key || !*key || !value)
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: meta needs a key and a value");
    size_t kl = strlen(key) + 1, vl = strlen(value) + 1;
    if (kl + vl > SRS_META_MAX_BYTES - w->meta_len)
        return srs_fail(w->ctx, SRS_E_LIMIT, "container writer: meta exceeds %d bytes (key '%s')",
                        SRS_META_MAX_BYTES, key);
    char *p = srs_realloc(w->ctx, w->meta, w->meta_len, w->meta_len + kl + vl);
    if (!p) return SRS_E_NOMEM;
    memcpy(p + w->meta_len, key, kl);
    memcpy(p + w->meta_len + kl, value, vl);
    w->meta = p;
    w->meta_len += kl + vl;
    w->meta_pairs++;
    return SRS_OK;
}

int srs_writer_orig_index(srs_writer *w, const uint64_t *idx, uint64_t n)
{
    int rc = w_usable(w, -1, "orig_index");
    if (rc) return rc;
    if (w->state == W_LEVEL || w->next_level <= w->desc.levels)
        return srs_fail(w->ctx, SRS_E_ARG,
                        "container writer: original indices come after the last level");
    if (n > w->vertices - w->orig_done)
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: more than %llu original indices",
                        (unsigned long long)w->vertices);
    if (w->state == W_IDLE) {
        w->orig_width = w->vertices <= ((uint64_t)1 << 32) ? 4 : 8;
        uint64_t len = SRSF_SECTION_HDR + srsf_pad8(w->vertices * (uint64_t)w->orig_width);
        rc = w_section_begin(w, SRSF_TAG_ORIG, 0, len, w->vertices, (uint64_t)w->orig_width, 0);
        if (rc) return rc;
        w->state = W_ORIG;
    }
    uint8_t buf[4096];
    while (n > 0) {
        size_t k = n < 512 ? (size_t)n : 512;
        for (size_t i = 0; i < k; i++) {
            if (idx[i] >= w->vertices)
                return srs_fail(w->ctx, SRS_E_ARG,
                                "container writer: original index %llu of vertex %llu is not below %llu",
                                (unsigned long long)idx[i], (unsigned long long)(w->orig_done + i),
                                (unsigned long long)w->vertices);
            if (w->orig_width == 4) srsf_put32(buf + 4 * i, (uint32_t)idx[i]);
            else srsf_put64(buf + 8 * i, idx[i]);
        }
        rc = w_emit(w, buf, k * (size_t)w->orig_width);
        if (rc) return rc;
        w->orig_done += k;
        idx += k;
        n -= k;
    }
    return SRS_OK;
}

/* ---- finish ------------------------------------------------------------- */

static int w_params_section(srs_writer *w)
{
    unsigned cnt = w->desc.levels + 1;
    size_t n = (size_t)cnt * SRSF_PARAM_ENTRY;
    uint8_t *buf = srs_calloc(w->ctx, 1, n);
    if (!buf) return w->err = SRS_E_NOMEM;
    for (unsigned l = 0; l < cnt; l++) {
        uint8_t *e = buf + (size_t)l * SRSF_PARAM_ENTRY;
        srsf_put32(e, w->nparams[l]);
        for (unsigned i = 0; i < SRS_LEVEL_PARAMS_MAX; i++) srsf_putf64(e + 8 + 8 * i, w->params[l][i]);
    }
    int rc = w_section_small(w, SRSF_TAG_PARM, cnt, SRS_LEVEL_PARAMS_MAX, 0, buf, n);
    srs_free(w->ctx, buf);
    return rc;
}

static int w_trailer(srs_writer *w)
{
    size_t n = SRSF_TRAILER_HDR + (size_t)w->ntable * SRSF_TABLE_ENTRY;
    uint8_t *t = srs_calloc(w->ctx, 1, n);
    if (!t) return w->err = SRS_E_NOMEM;
    srsf_put32(t, SRSF_TAG_TRLR);
    srsf_put32(t + 4, w->ntable);
    for (unsigned i = 0; i < w->ntable; i++) {
        uint8_t *e = t + SRSF_TRAILER_HDR + (size_t)i * SRSF_TABLE_ENTRY;
        const w_entry *s = &w->table[i];
        srsf_put32(e, s->tag);
        srsf_put32(e + 4, s->level);
        srsf_put64(e + 8, s->offset);
        srsf_put64(e + 16, s->length);
        srsf_put64(e + 24, s->checksum);
        srsf_put64(e + 32, s->index_offset);
        srsf_put64(e + 40, s->index_checksum);
    }
    uint8_t foot[SRSF_FOOTER_BYTES];
    srsf_put64(foot, w->pos);
    srsf_put64(foot + 8, n);
    srsf_put64(foot + 16, srs_checksum(t, n));
    srsf_put64(foot + 24, srs_checksum(foot, 24));
    memcpy(foot + 32, SRSF_END_MAGIC, 8);
    int rc = w_emit(w, t, n);
    srs_free(w->ctx, t);
    if (!rc) rc = w_emit(w, foot, sizeof foot);
    return rc;
}

int srs_writer_finish(srs_writer *w)
{
    int rc = w_usable(w, -1, "finish");
    if (rc) return rc;
    if (w->state == W_LEVEL || w->next_level <= w->desc.levels) {
        unsigned l = w->state == W_LEVEL ? w->lvl : w->next_level;
        w->state = W_DONE;
        return w->err = srs_fail(w->ctx, SRS_E_ARG,
                                 "container writer: finish before level %u was complete", l);
    }
    if (w->state == W_ORIG) {
        if (w->orig_done != w->vertices) {
            w->state = W_DONE;
            return w->err = srs_fail(w->ctx, SRS_E_ARG,
                                     "container writer: %llu of %llu original indices given",
                                     (unsigned long long)w->orig_done,
                                     (unsigned long long)w->vertices);
        }
        rc = w_section_end(w, SRSF_TAG_ORIG, 0, 0, 0);
    }
    if (!rc && w->has_params) rc = w_params_section(w);
    if (!rc && w->meta_pairs)
        rc = w_section_small(w, SRSF_TAG_META, w->meta_len, w->meta_pairs, 0, w->meta, w->meta_len);
    if (!rc) rc = w_trailer(w);
    if (!rc) rc = w_flush(w);
    w->state = W_DONE;
    if (rc) w->err = rc;
    return rc;
}

void srs_writer_free(srs_writer *w)
{
    if (!w) return;
    srs_ctx *ctx = w->ctx;
    ZSTD_freeCCtx(w->cctx);
    srs_hasher_free(ctx, w->hash);
    srs_free(ctx, w->out);
    srs_free(ctx, w->table);
    srs_free(ctx, w->raw);
    srs_free(ctx, w->zbuf);
    srs_free(ctx, w->index);
    srs_free(ctx, w->meta);
    srs_free(ctx, w);
}
