/*
 * container_write.c -- the sequential writer of .srm/.srw containers
 * (docs/spec/FORMAT.md). Never seeks: everything whose size or checksum is only
 * known at the end (block index, section table) is written after the data it
 * describes. In parts mode (srs_writer_open_parts) it writes the same bytes
 * except the level sections' blocks, which other writers put at their
 * offsets (container_pwrite.h): it steps over them instead.
 */
#include "container/container_block.h"
#include "container/container_pwrite.h"
#include "core/checksum.h"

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
    srs_psink psink;   /* parts mode: output at offsets */
    int parts;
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
    uint32_t nblocks;
    uint64_t level_records, level_done;
    srs_blocker bk;
    uint8_t *index;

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

/* n bytes that belong at file offset `at` (the sink's position when sequential) */
static int w_write(srs_writer *w, const void *p, size_t n, uint64_t at)
{
    return w->parts ? w->psink.write_at(w->psink.opaque, p, n, at)
                    : w->sink.write(w->sink.opaque, p, n);
}

static int w_flush(srs_writer *w)
{
    if (w->out_len == 0) return SRS_OK;
    int rc = w_write(w, w->out, w->out_len, w->pos - w->out_len);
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
    if (n >= W_OUT_BYTES) {
        int rc = w_flush(w);
        if (!rc) rc = w_write(w, p, n, w->pos);
        w->pos += n;
        if (rc) return w->err = srs_fail_keep(w->ctx, rc, "container write failed");
        return SRS_OK;
    }
    if (w->out_len + n > W_OUT_BYTES) {
        int rc = w_flush(w);
        if (rc) return w->err = rc;
    }
    memcpy(w->out + w->out_len, p, n);
    w->out_len += n;
    w->pos += n;
    return SRS_OK;
}

/* Parts mode: n bytes that other writers put there (neither written nor
 * hashed here). */
static int w_skip(srs_writer *w, uint64_t n)
{
    int rc = w_flush(w);
    if (rc) return w->err = rc;
    w->pos += n;
    return SRS_OK;
}

static int w_pad(srs_writer *w)
{
    static const uint8_t zero[8];
    size_t k = (size_t)(srsf_pad8(w->pos) - w->pos);
    return k ? w_emit(w, zero, k) : SRS_OK;
}

static int w_section_raw(srs_writer *w, const uint8_t h[SRSF_SECTION_HDR])
{
    srs_hasher_reset(w->hash);
    w->sec_start = w->pos;
    return w_emit(w, h, SRSF_SECTION_HDR);
}

/* Section header: tag, level, total length (0 = not known yet), a, b, c. */
static int w_section_begin(srs_writer *w, uint32_t tag, uint32_t level, uint64_t length,
                           uint64_t a, uint64_t b, uint64_t c)
{
    uint8_t h[SRSF_SECTION_HDR];
    srsf_section_header(h, tag, level, length, a, b, c);
    return w_section_raw(w, h);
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
    int rc = w_section_begin(w, SRSF_TAG_BASE, 0, srsf_base_section_bytes(m->nv, m->nf), m->nv,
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

static int w_open(srs_ctx *ctx, const srs_container_desc *desc, const srs_basemesh *base,
                  srs_writer **out)
{
    *out = NULL;
    uint64_t vertices = 0;
    int rc = srs_container_check_desc(ctx, desc, base, &vertices);
    if (rc) return rc;
    srs_writer *w = srs_calloc(ctx, 1, sizeof *w);
    if (!w) return SRS_E_NOMEM;
    w->ctx = ctx;
    w->desc = *desc;
    w->mesh = base;
    w->vertices = vertices;
    w->next_level = 1;
    w->block_bytes = SRS_BLOCK_BYTES_DEFAULT;
    w->table_cap = desc->levels + 8;
    w->out = srs_malloc(ctx, W_OUT_BYTES);
    w->hash = srs_hasher_create(ctx);
    w->table = srs_calloc(ctx, w->table_cap, sizeof *w->table);
    rc = w->out && w->hash && w->table ? SRS_OK : SRS_E_NOMEM;
    if (!rc) rc = srs_blocker_init(&w->bk, ctx, base, desc->scalar, desc->zstd_level);
    if (rc) {
        srs_writer_free(w);
        return rc;
    }
    *out = w;
    return SRS_OK;
}

static int w_start(srs_writer **w)
{
    int rc = w_header(*w);
    if (!rc) rc = w_base(*w);
    if (rc) {
        srs_writer_free(*w);
        *w = NULL;
    }
    return rc;
}

int srs_writer_open(srs_ctx *ctx, srs_sink sink, const srs_container_desc *desc,
                    const srs_basemesh *base, srs_writer **out)
{
    int rc = w_open(ctx, desc, base, out);
    if (rc) return rc;
    (*out)->sink = sink;
    return w_start(out);
}

int srs_writer_open_parts(srs_ctx *ctx, srs_psink sink, const srs_pwplan *plan, srs_writer **out)
{
    *out = NULL;
    if (!plan || !sink.write_at)
        return srs_fail(ctx, SRS_E_ARG, "container writer: parts mode needs a plan and a sink");
    int rc = w_open(ctx, srs_pwplan_desc(plan), srs_pwplan_mesh(plan), out);
    if (rc) return rc;
    (*out)->psink = sink;
    (*out)->parts = 1;
    (*out)->block_bytes = srs_pwplan_block_bytes(plan);
    return w_start(out);
}

/* ---- levels ------------------------------------------------------------- */

/* Emits one encoded block and its index entry. */
static int w_block_out(void *opaque, const srs_block_out *b)
{
    srs_writer *w = opaque;
    uint64_t off = w->pos;
    int rc = w_emit(w, b->hdr, sizeof b->hdr);
    if (!rc) rc = w_emit(w, b->payload, b->stored);
    if (!rc) rc = w_pad(w);
    if (rc) return rc;
    srsf_index_put(w->index + (size_t)b->block * SRSF_INDEX_ENTRY, off, b->raw, b->stored, b->sum);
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

/* What beginning level l takes in both modes: its blocking, the index
 * buffer and the section header. */
static int w_level_setup(srs_writer *w, unsigned l, const char *what)
{
    int rc = w_usable(w, W_IDLE, what);
    if (rc) return rc;
    if (l != w->next_level || l > w->desc.levels)
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: level %u given, level %u expected",
                        l, w->next_level);
    const srs_basemesh *m = w->mesh;
    w->lvl = l;
    w->level_records = srs_level_new_count(m, l);
    w->level_done = 0;
    if ((rc = srs_level_blocking(w->ctx, m, &w->desc, l, w->block_bytes, &w->blk)))
        return w->err = rc;
    w->nblocks = (uint32_t)w->blk.blocks;
    if ((uint64_t)w->nblocks * SRSF_INDEX_ENTRY > SIZE_MAX / 2)
        return w->err = srs_fail(w->ctx, SRS_E_LIMIT, "level %u: block index too large", l);
    srs_free(w->ctx, w->index);
    w->index = srs_malloc(w->ctx, (size_t)w->nblocks * SRSF_INDEX_ENTRY);
    if (!w->index) return w->err = SRS_E_NOMEM;
    uint8_t h[SRSF_SECTION_HDR];
    srs_level_header(m, &w->desc, l, &w->blk, h);
    return w_section_raw(w, h);
}

/* The block index, then the end of the level's section. */
static int w_level_close(srs_writer *w)
{
    uint64_t index_offset = w->pos;
    size_t ib = (size_t)w->nblocks * SRSF_INDEX_ENTRY;
    uint64_t index_sum = srs_checksum(w->index, ib);
    int rc = w_emit(w, w->index, ib);
    if (!rc) rc = w_section_end(w, SRSF_TAG_LEVL, w->lvl, index_offset, index_sum);
    if (rc) return rc;
    w->state = W_IDLE;
    w->next_level++;
    return SRS_OK;
}

int srs_writer_level_begin(srs_writer *w, unsigned l)
{
    int rc = w->parts ? srs_fail(w->ctx, SRS_E_ARG, "container writer: level_begin in parts mode")
                      : w_level_setup(w, l, "level_begin");
    if (rc) return rc;
    w->state = W_LEVEL;
    rc = srs_blocker_begin(&w->bk, l, &w->blk, 0, w->nblocks, w_block_out, w);
    return rc ? (w->err = rc) : SRS_OK;
}

int srs_writer_block_bytes(srs_writer *w, uint64_t bytes)
{
    int rc = w_usable(w, W_IDLE, "block_bytes");
    if (rc) return rc;
    if (w->parts) /* the plan fixed the blocking every part follows */
        return srs_fail(w->ctx, SRS_E_ARG, "container writer: block_bytes in parts mode");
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
    w->level_done += nrec;
    rc = srs_blocker_put(&w->bk, xyz, nrec);
    return rc ? (w->err = rc) : SRS_OK;
}

int srs_writer_level_end(srs_writer *w)
{
    int rc = w_usable(w, W_LEVEL, "level_end");
    if (rc) return rc;
    if (w->level_done != w->level_records || !srs_blocker_done(&w->bk))
        return srs_fail(w->ctx, SRS_E_ARG,
                        "container writer: level %u ended after %llu of %llu records", w->lvl,
                        (unsigned long long)w->level_done, (unsigned long long)w->level_records);
    return w_level_close(w);
}

/* Checks the parts' index against the blocking and the section's start:
 * blocks contiguous from the section header on, raw sizes as the blocking
 * gives, stored <= raw (= raw when uncompressed). Sets *data to the bytes
 * of all blocks. */
static int w_parts_index(srs_writer *w, const uint8_t *index, uint64_t *data)
{
    uint64_t at = w->sec_start + SRSF_SECTION_HDR;
    for (uint32_t j = 0; j < w->nblocks; j++) {
        const uint8_t *e = index + (size_t)j * SRSF_INDEX_ENTRY;
        uint64_t first, raw = srsf_block_range(w->mesh, w->lvl, &w->blk, j, &first) * 3 *
                              (uint64_t)w->desc.scalar;
        uint64_t off = srsf_get64(e), stored = srsf_get64(e + 16);
        if (off != at || srsf_get64(e + 8) != raw || stored > raw ||
            (!w->desc.zstd_level && stored != raw))
            return srs_fail(w->ctx, SRS_E_ARG,
                            "container writer: level %u block %u: index entry (offset %llu, raw "
                            "%llu, stored %llu) does not follow (offset %llu, raw %llu)",
                            w->lvl, j, (unsigned long long)off,
                            (unsigned long long)srsf_get64(e + 8), (unsigned long long)stored,
                            (unsigned long long)at, (unsigned long long)raw);
        at += srsf_block_bytes(stored);
    }
    *data = at - w->sec_start - SRSF_SECTION_HDR;
    return SRS_OK;
}

int srs_writer_level_parts(srs_writer *w, unsigned l, const uint8_t *index, uint64_t nblocks,
                           const uint8_t state[SRS_HASHER_STATE_BYTES])
{
    int rc = w->parts ? SRS_OK
                      : srs_fail(w->ctx, SRS_E_ARG, "container writer: level_parts needs parts mode");
    if (!rc) rc = w_usable(w, W_IDLE, "level_parts");
    if (!rc && (!index || !state))
        rc = srs_fail(w->ctx, SRS_E_ARG, "container writer: level %u: no index or hash state", l);
    if (rc) return rc;
    if ((rc = w_level_setup(w, l, "level_parts"))) return rc;
    uint64_t data = 0;
    if (nblocks != w->nblocks)
        rc = srs_fail(w->ctx, SRS_E_ARG, "container writer: level %u has %u blocks, %llu given", l,
                      w->nblocks, (unsigned long long)nblocks);
    if (!rc) rc = w_parts_index(w, index, &data);
    /* the state must have hashed this header and every block, nothing else */
    if (!rc && (srs_hasher_load(w->hash, state) ||
                srs_hasher_length(w->hash) != SRSF_SECTION_HDR + data))
        rc = srs_fail(w->ctx, SRS_E_ARG,
                      "container writer: level %u: the hash state does not cover the section's "
                      "%llu bytes of header and blocks", l,
                      (unsigned long long)(SRSF_SECTION_HDR + data));
    if (rc) return w->err = rc;
    memcpy(w->index, index, (size_t)nblocks * SRSF_INDEX_ENTRY);
    if ((rc = w_skip(w, data))) return rc;
    return w_level_close(w);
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
    srs_blocker_free(&w->bk);
    srs_hasher_free(ctx, w->hash);
    srs_free(ctx, w->out);
    srs_free(ctx, w->table);
    srs_free(ctx, w->index);
    srs_free(ctx, w->meta);
    srs_free(ctx, w);
}
