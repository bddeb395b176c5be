/*
 * container.c -- the reader of .srm/.srw containers (docs/spec/FORMAT.md): open
 * and validate, spool non-regular inputs, map, random access through cursors,
 * full verification and statistics. The writer is container_write.c.
 *
 * Validation order matters: the header and footer are read with pread into
 * stack buffers and checked against the file length and the limits before
 * anything is allocated or mapped; the base mesh is built before the level
 * sections are checked, because their block sizes derive from it.
 */
#define ZSTD_STATIC_LINKING_ONLY /* ZSTD_createDCtx_advanced: our allocator */
#include <zstd.h>

#include "container/container_fmt.h"
#include "core/checksum.h"

#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

enum { SPOOL_CHUNK = 256 << 10 };

typedef struct {
    uint64_t offset, length, index_offset, index_checksum, checksum;
    uint64_t records;
    srsf_blocking blk;
    uint32_t nblocks;
    uint64_t raw_total, stored_total;
    uint32_t compressed_blocks;
    atomic_uchar *ok; /* per block: checksum verified */
} r_level;

typedef struct {
    uint64_t offset, length, checksum;
} r_section;

/* the header's fields, as validated by parse_header */
typedef struct {
    unsigned vmajor, vminor;
    srs_container_desc desc;
    uint32_t nv, nf, ne;
    uint64_t vertices, base_len;
} r_header;

struct srs_file {
    srs_ctx *ctx;
    const uint8_t *map;
    size_t size;
    int spooled;
    r_header h;
    srs_basemesh mesh;
    r_level lv[SRS_CONTAINER_MAX_LEVELS + 1];
    uint64_t raw_max; /* largest compressed block, decoded */
    uint64_t trailer_offset, trailer_length;
    unsigned nsections, unknown;
    r_section base, params, orig, meta;
    int orig_width;
    atomic_int orig_ok;
    char *meta_buf;
    size_t meta_len;
    unsigned meta_pairs;
    srs_cursor *cur;
};

struct srs_cursor {
    srs_ctx *ctx;
    const srs_file *f;
    ZSTD_DCtx *dctx;
    uint8_t *buf;
    size_t cap;
    unsigned lvl;
    uint32_t blk;
    int valid;
};

/* ---- header --------------------------------------------------------------- */

static int check_magic(srs_ctx *ctx, const uint8_t *p, size_t n)
{
    static const uint8_t m[8] = SRSF_MAGIC;
    if (n == 0) return srs_fail(ctx, SRS_E_TRUNCATED, "empty file (no srstream header)");
    size_t k = n < 8 ? n : 8;
    if (memcmp(p, m, k) == 0) {
        if (n < 8) return srs_fail(ctx, SRS_E_TRUNCATED, "file truncated inside the magic");
        return SRS_OK;
    }
    if (n >= 8 && memcmp(p + 1, "SRS", 3) == 0) {
        if (p[0] == 0x09)
            return srs_fail(ctx, SRS_E_FORMAT,
                            "srstream magic damaged: high bit stripped (7-bit transfer)");
        if (!memcmp(p + 4, "\r\r\n", 3) || !memcmp(p + 4, "\n\x1a", 2))
            return srs_fail(ctx, SRS_E_FORMAT,
                            "srstream magic damaged: line endings were converted (text-mode "
                            "transfer); transfer the file in binary mode");
        return srs_fail(ctx, SRS_E_FORMAT, "srstream magic damaged");
    }
    return srs_fail(ctx, SRS_E_FORMAT, "not an srstream container (bad magic)");
}

/* Level records * 3 * scalar, overflow-checked. */
static int level_raw_bytes(const r_header *h, unsigned l, uint64_t *out)
{
    uint64_t r;
    if (srsf_level_records(h->ne, h->nf, l, &r)) return -1;
    return srsf_muladd(r, 3 * (uint64_t)h->desc.scalar, 0, out);
}

/* Validates the 128 header bytes against the limits and the file size
 * (size == UINT64_MAX: not known yet). */
static int parse_header(srs_ctx *ctx, const uint8_t *b, uint64_t size, r_header *h)
{
    int rc = check_magic(ctx, b, SRSF_HEADER_BYTES);
    if (rc) return rc;
    if (srsf_get64(b + SRSF_H_CHECKSUM) != srs_checksum(b, SRSF_H_CHECKSUM))
        return srs_fail(ctx, SRS_E_CHECKSUM, "header checksum mismatch (bytes 0..119)");
    memset(h, 0, sizeof *h);
    h->vmajor = srsf_get16(b + SRSF_H_VMAJOR);
    h->vminor = srsf_get16(b + SRSF_H_VMINOR);
    if (h->vmajor != SRSF_VERSION_MAJOR)
        return srs_fail(ctx, SRS_E_UNSUPPORTED, "format version %u.%u (this reader: %d.x)",
                        h->vmajor, h->vminor, SRSF_VERSION_MAJOR);
    if (srsf_get32(b + SRSF_H_SIZE) != SRSF_HEADER_BYTES)
        return srs_fail(ctx, SRS_E_FORMAT, "header size %u, expected %d",
                        srsf_get32(b + SRSF_H_SIZE), SRSF_HEADER_BYTES);
    if (srsf_get32(b + SRSF_H_REQUIRED))
        return srs_fail(ctx, SRS_E_UNSUPPORTED, "required feature flags 0x%x unknown to this reader",
                        srsf_get32(b + SRSF_H_REQUIRED));
    uint32_t kind = srsf_get32(b + SRSF_H_KIND), scalar = srsf_get32(b + SRSF_H_SCALAR);
    uint32_t levels = srsf_get32(b + SRSF_H_LEVELS), comp = srsf_get32(b + SRSF_H_COMP);
    h->nv = srsf_get32(b + SRSF_H_NV);
    h->nf = srsf_get32(b + SRSF_H_NF);
    h->ne = srsf_get32(b + SRSF_H_NE);
    if (kind != SRS_KIND_GEOMETRY && kind != SRS_KIND_WAVELET)
        return srs_fail(ctx, SRS_E_FORMAT, "header: unknown kind %u", kind);
    if (scalar != 4 && scalar != 8)
        return srs_fail(ctx, SRS_E_FORMAT, "header: scalar size %u (4 or 8)", scalar);
    if (comp > SRSF_COMP_ZSTD)
        return srs_fail(ctx, SRS_E_UNSUPPORTED, "header: unknown compression %u", comp);
    if (levels > SRS_CONTAINER_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_FORMAT, "header: %u levels (format maximum %d)", levels,
                        SRS_CONTAINER_MAX_LEVELS);
    if (h->nf == 0 || h->nv < 3 || h->ne < 3 || h->ne > 3 * (uint64_t)h->nf)
        return srs_fail(ctx, SRS_E_FORMAT, "header: impossible base counts (%u vertices, %u faces, %u edges)",
                        h->nv, h->nf, h->ne);
    const srs_limits *lim = &ctx->limits;
    if (levels > lim->max_levels)
        return srs_fail(ctx, SRS_E_LIMIT, "header: %u levels exceed the limit %u", levels,
                        lim->max_levels);
    if (h->nf > lim->max_base_faces)
        return srs_fail(ctx, SRS_E_LIMIT, "header: %u base faces exceed the limit %u", h->nf,
                        lim->max_base_faces);
    if (h->nv > lim->max_vertices)
        return srs_fail(ctx, SRS_E_LIMIT, "header: %u base vertices exceed the limit %llu", h->nv,
                        (unsigned long long)lim->max_vertices);
    if (srsf_vertex_count(h->nv, h->ne, h->nf, levels, &h->vertices) ||
        h->vertices > lim->max_vertices)
        return srs_fail(ctx, SRS_E_LIMIT, "header: %u levels over %u base faces exceed max_vertices %llu",
                        levels, h->nf, (unsigned long long)lim->max_vertices);
    if (srsf_get64(b + SRSF_H_VERTICES) != h->vertices)
        return srs_fail(ctx, SRS_E_FORMAT, "header: vertex count %llu, the counts give %llu",
                        (unsigned long long)srsf_get64(b + SRSF_H_VERTICES),
                        (unsigned long long)h->vertices);
    h->desc.kind = (int)kind;
    h->desc.scalar = (int)scalar;
    h->desc.levels = levels;
    h->desc.zstd_level = comp ? (int)srsf_get32(b + SRSF_H_CLEVEL) : 0;
    if (comp && h->desc.zstd_level == 0) h->desc.zstd_level = SRS_ZSTD_LEVEL_DEFAULT;
    h->desc.faces_per_block = srsf_get32(b + SRSF_H_FPB);
    h->base_len = srsf_base_section_bytes(h->nv, h->nf);
    /* the least the file can be: uncompressed records must all be present */
    uint64_t least = SRSF_HEADER_BYTES + h->base_len + SRSF_TRAILER_HDR + SRSF_FOOTER_BYTES;
    for (unsigned l = 1; l <= levels && !comp; l++) {
        uint64_t raw;
        if (level_raw_bytes(h, l, &raw) || __builtin_add_overflow(least, raw, &least))
            least = UINT64_MAX;
    }
    if (size != UINT64_MAX && least > size)
        return srs_fail(ctx, SRS_E_TRUNCATED,
                        "file has %llu bytes, its header announces at least %llu",
                        (unsigned long long)size, (unsigned long long)least);
    return SRS_OK;
}

/* ---- input: regular file or spool ----------------------------------------- */

static int pread_all(srs_ctx *ctx, int fd, void *buf, size_t n, uint64_t off)
{
    int e = srs_io_read_full(fd, buf, n, off);
    if (e > 0) return srs_fail(ctx, SRS_E_IO, "read failed: %s", strerror(e));
    if (e) return srs_fail(ctx, SRS_E_TRUNCATED, "file shrank while being read");
    return SRS_OK;
}

static uint64_t sat_add(uint64_t a, uint64_t b) { return a > UINT64_MAX - b ? UINT64_MAX : a + b; }
static uint64_t sat_mul(uint64_t a, uint64_t b) { uint64_t p; return __builtin_mul_overflow(a, b, &p) ? UINT64_MAX : p; }

/* The largest file a valid header allows (blocks never store more than their
 * raw size), plus slack for sections of later minor versions. */
static uint64_t size_bound(const r_header *h)
{
    uint64_t s = SRSF_HEADER_BYTES + h->base_len;
    for (unsigned l = 1; l <= h->desc.levels; l++) {
        uint64_t raw;
        if (level_raw_bytes(h, l, &raw)) return UINT64_MAX;
        s = sat_add(s, SRSF_SECTION_HDR + raw);
        /* at most groups * P <= 2 * nf * face_max blocks (P <= F * face_max) */
        uint64_t blocks = sat_mul(2 * (uint64_t)h->nf, srsf_face_max(l));
        s = sat_add(s, sat_mul(blocks, SRSF_BLOCK_HDR + SRSF_INDEX_ENTRY + 8));
    }
    s = sat_add(s, SRSF_SECTION_HDR + (uint64_t)(h->desc.levels + 1) * SRSF_PARAM_ENTRY);
    s = sat_add(s, SRSF_SECTION_HDR + sat_mul(h->vertices, 8));
    s = sat_add(s, SRSF_SECTION_HDR + SRS_META_MAX_BYTES + 8);
    s = sat_add(s, SRSF_TRAILER_HDR + (uint64_t)SRSF_MAX_SECTIONS * SRSF_TABLE_ENTRY);
    return sat_add(s, SRSF_FOOTER_BYTES + (16u << 20));
}

static int write_all(srs_ctx *ctx, int fd, const uint8_t *p, size_t n)
{
    int e = srs_io_write_full(fd, p, n, SRS_IO_SEQUENTIAL);
    return e ? srs_fail(ctx, SRS_E_IO, "spool file write failed: %s", e > 0 ? strerror(e) : "no progress")
             : SRS_OK;
}

/* Copies fd to EOF into an unlinked temporary file; stops early when the
 * header is invalid (open then reports why) or the data exceeds what it
 * allows or the context's max_input_bytes. */
static int spool(srs_ctx *ctx, int fd, int *out_fd, uint64_t *out_size)
{
    int t = srs_temp_fd(ctx);
    if (t < 0) return SRS_E_IO;
    uint8_t *buf = srs_malloc(ctx, SPOOL_CHUNK);
    if (!buf) {
        close(t);
        return SRS_E_NOMEM;
    }
    uint8_t head[SRSF_HEADER_BYTES];
    uint64_t total = 0, bound = UINT64_MAX;
    int rc = SRS_OK;
    for (;;) {
        ssize_t k = read(fd, buf, SPOOL_CHUNK);
        if (k < 0 && errno == EINTR) continue;
        if (k < 0) { rc = srs_fail(ctx, SRS_E_IO, "reading the input failed: %s", strerror(errno)); break; }
        if (k == 0) break;
        if (total < SRSF_HEADER_BYTES) {
            size_t n = (size_t)k < SRSF_HEADER_BYTES - total ? (size_t)k : SRSF_HEADER_BYTES - (size_t)total;
            memcpy(head + total, buf, n);
        }
        if ((rc = write_all(ctx, t, buf, (size_t)k))) break;
        uint64_t before = total;
        total += (uint64_t)k;
        if (before < SRSF_HEADER_BYTES && total >= SRSF_HEADER_BYTES) {
            r_header h;
            srs_ctx probe = *ctx; /* a failing probe must not leave a message */
            bound = parse_header(&probe, head, UINT64_MAX, &h) ? 0 : size_bound(&h);
        }
        if (ctx->limits.max_input_bytes && total > ctx->limits.max_input_bytes) {
            rc = srs_fail(ctx, SRS_E_LIMIT, "input exceeds the limit of %llu bytes (max_input_bytes)",
                          (unsigned long long)ctx->limits.max_input_bytes);
            break;
        }
        if (total > bound) {
            if (bound == 0) break; /* invalid header: what we have shows it */
            rc = srs_fail(ctx, SRS_E_LIMIT, "input exceeds the %llu bytes its header allows",
                          (unsigned long long)bound);
            break;
        }
    }
    srs_free(ctx, buf);
    if (rc) {
        close(t);
        return rc;
    }
    *out_fd = t;
    *out_size = total;
    return SRS_OK;
}

/* ---- footer, trailer, sections --------------------------------------------- */

static int parse_footer(srs_ctx *ctx, const uint8_t *ft, uint64_t size, srs_file *f)
{
    if (memcmp(ft + 32, SRSF_END_MAGIC, 8) != 0)
        return srs_fail(ctx, SRS_E_TRUNCATED, "no footer at the end of the file: truncated or unfinished");
    if (srsf_get64(ft + 24) != srs_checksum(ft, 24))
        return srs_fail(ctx, SRS_E_CHECKSUM, "footer checksum mismatch");
    uint64_t off = srsf_get64(ft), len = srsf_get64(ft + 8);
    uint64_t end = size - SRSF_FOOTER_BYTES;
    if (off < SRSF_HEADER_BYTES || off % 8 || off > end || len != end - off ||
        len < SRSF_TRAILER_HDR || (len - SRSF_TRAILER_HDR) % SRSF_TABLE_ENTRY ||
        (len - SRSF_TRAILER_HDR) / SRSF_TABLE_ENTRY > SRSF_MAX_SECTIONS)
        return srs_fail(ctx, SRS_E_FORMAT, "footer: trailer at %llu (%llu bytes) does not fit the file",
                        (unsigned long long)off, (unsigned long long)len);
    f->trailer_offset = off;
    f->trailer_length = len;
    return SRS_OK;
}

/* Common checks of one table entry against the section header it points at. */
static int check_entry(srs_file *f, const uint8_t *e, uint64_t prev_end, uint64_t min_len)
{
    uint32_t tag = srsf_get32(e), level = srsf_get32(e + 4);
    uint64_t off = srsf_get64(e + 8), len = srsf_get64(e + 16);
    if (off != prev_end || len % 8 || len < min_len || off > f->trailer_offset ||
        len > f->trailer_offset - off)
        return srs_fail(f->ctx, SRS_E_FORMAT,
                        "section table: section '%.4s' at %llu (%llu bytes) does not follow the "
                        "previous one or leaves the file",
                        (const char *)e, (unsigned long long)off, (unsigned long long)len);
    const uint8_t *s = f->map + off;
    /* level sections of compressed files are written before their length is known */
    uint64_t want = tag == SRSF_TAG_LEVL && f->h.desc.zstd_level ? 0 : len;
    if (srsf_get32(s) != tag || srsf_get32(s + 4) != level || srsf_get64(s + 8) != want)
        return srs_fail(f->ctx, SRS_E_FORMAT, "section '%.4s' at %llu: header disagrees with the section table",
                        (const char *)e, (unsigned long long)off);
    return SRS_OK;
}

static int verify_sum(srs_file *f, const r_section *s, const char *what)
{
    if (srs_checksum(f->map + s->offset, (size_t)s->length) != s->checksum)
        return srs_fail(f->ctx, SRS_E_CHECKSUM, "%s section (offset %llu, %llu bytes): checksum mismatch",
                        what, (unsigned long long)s->offset, (unsigned long long)s->length);
    return SRS_OK;
}

static int take_section(srs_file *f, r_section *dst, const uint8_t *e, const char *what)
{
    if (dst->length)
        return srs_fail(f->ctx, SRS_E_FORMAT, "section table: two %s sections", what);
    dst->offset = srsf_get64(e + 8);
    dst->length = srsf_get64(e + 16);
    dst->checksum = srsf_get64(e + 24);
    return SRS_OK;
}

static int parse_table(srs_file *f)
{
    const uint8_t *t = f->map + f->trailer_offset;
    if (srs_checksum(t, (size_t)f->trailer_length) != srsf_get64(f->map + f->size - SRSF_FOOTER_BYTES + 16))
        return srs_fail(f->ctx, SRS_E_CHECKSUM, "trailer (offset %llu): checksum mismatch",
                        (unsigned long long)f->trailer_offset);
    f->nsections = srsf_get32(t + 4);
    if (srsf_get32(t) != SRSF_TAG_TRLR ||
        f->trailer_length != SRSF_TRAILER_HDR + (uint64_t)f->nsections * SRSF_TABLE_ENTRY)
        return srs_fail(f->ctx, SRS_E_FORMAT, "trailer: bad tag or section count");
    uint64_t prev_end = SRSF_HEADER_BYTES;
    for (unsigned i = 0; i < f->nsections; i++) {
        const uint8_t *e = t + SRSF_TRAILER_HDR + (size_t)i * SRSF_TABLE_ENTRY;
        uint32_t tag = srsf_get32(e), level = srsf_get32(e + 4);
        int rc = check_entry(f, e, prev_end, SRSF_SECTION_HDR);
        if (rc) return rc;
        prev_end = srsf_get64(e + 8) + srsf_get64(e + 16);
        if (tag == SRSF_TAG_BASE) rc = take_section(f, &f->base, e, "BASE");
        else if (tag == SRSF_TAG_PARM) rc = take_section(f, &f->params, e, "PARM");
        else if (tag == SRSF_TAG_ORIG) rc = take_section(f, &f->orig, e, "ORIG");
        else if (tag == SRSF_TAG_META) rc = take_section(f, &f->meta, e, "META");
        else if (tag == SRSF_TAG_LEVL) {
            if (level < 1 || level > f->h.desc.levels || f->lv[level].length)
                return srs_fail(f->ctx, SRS_E_FORMAT, "section table: unexpected level section %u", level);
            r_level *L = &f->lv[level];
            L->offset = srsf_get64(e + 8);
            L->length = srsf_get64(e + 16);
            L->checksum = srsf_get64(e + 24);
            L->index_offset = srsf_get64(e + 32);
            L->index_checksum = srsf_get64(e + 40);
        } else f->unknown++;
        if (rc) return rc;
    }
    if (prev_end != f->trailer_offset)
        return srs_fail(f->ctx, SRS_E_FORMAT, "section table: bytes between the last section and the trailer");
    if (!f->base.length) return srs_fail(f->ctx, SRS_E_FORMAT, "no base section");
    for (unsigned l = 1; l <= f->h.desc.levels; l++)
        if (!f->lv[l].length) return srs_fail(f->ctx, SRS_E_FORMAT, "level section %u is missing", l);
    return SRS_OK;
}

static int load_base(srs_file *f)
{
    const r_header *h = &f->h;
    const uint8_t *s = f->map + f->base.offset;
    if (f->base.length != h->base_len || srsf_get64(s + 16) != h->nv || srsf_get64(s + 24) != h->nf)
        return srs_fail(f->ctx, SRS_E_FORMAT, "base section: size or counts disagree with the header");
    int rc = verify_sum(f, &f->base, "base");
    if (rc) return rc;
    const uint8_t *pp = s + SRSF_SECTION_HDR, *fp = pp + (size_t)h->nv * 24;
    const double *pos = (const double *)(const void *)pp;
    const uint32_t *fv = (const uint32_t *)(const void *)fp;
    double *pos_c = NULL;
    uint32_t *fv_c = NULL;
    if (!SRSF_HOST_LE) { /* the mapping holds little-endian values */
        pos_c = srs_calloc(f->ctx, (size_t)h->nv * 3, sizeof *pos_c);
        fv_c = srs_calloc(f->ctx, (size_t)h->nf * 3, sizeof *fv_c);
        if (!pos_c || !fv_c) {
            srs_free(f->ctx, pos_c);
            srs_free(f->ctx, fv_c);
            return SRS_E_NOMEM;
        }
        srsf_decode(pos_c, pp, (size_t)h->nv * 3, 8);
        for (size_t i = 0; i < (size_t)h->nf * 3; i++) fv_c[i] = srsf_get32(fp + 4 * i);
        pos = pos_c;
        fv = fv_c;
    }
    rc = srs_basemesh_build(f->ctx, h->nv, h->nf, fv, pos, &f->mesh);
    srs_free(f->ctx, pos_c);
    srs_free(f->ctx, fv_c);
    if (rc) return rc;
    if (f->mesh.ne != h->ne)
        return srs_fail(f->ctx, SRS_E_FORMAT, "header says %u base edges, the base mesh has %u",
                        h->ne, f->mesh.ne);
    return SRS_OK;
}

static uint64_t block_records(const srs_file *f, unsigned l, uint32_t b, uint64_t *first)
{
    return srsf_block_range(&f->mesh, l, &f->lv[l].blk, b, first);
}

/* The section header and block index of level l; every entry is checked so
 * that block access later needs no bounds checks. */
static int load_level(srs_file *f, unsigned l)
{
    r_level *L = &f->lv[l];
    const uint8_t *s = f->map + L->offset;
    uint64_t sc = (uint64_t)f->h.desc.scalar;
    L->records = srsf_get64(s + 16);
    uint64_t nb = srsf_get64(s + 32);
    if (L->records != srs_level_new_count(&f->mesh, l) ||
        srsf_blocking_make(f->mesh.nf, l, srsf_get32(s + 24), srsf_get32(s + 28), &L->blk) ||
        nb != L->blk.blocks)
        return srs_fail(f->ctx, SRS_E_FORMAT, "level %u section: records or block counts are wrong", l);
    L->nblocks = (uint32_t)nb;
    uint64_t end = L->offset + L->length;
    if (nb * SRSF_INDEX_ENTRY > L->length - SRSF_SECTION_HDR ||
        L->index_offset != end - nb * SRSF_INDEX_ENTRY)
        return srs_fail(f->ctx, SRS_E_FORMAT, "level %u: block index does not end the section", l);
    const uint8_t *ix = f->map + L->index_offset;
    if (srs_checksum(ix, (size_t)(nb * SRSF_INDEX_ENTRY)) != L->index_checksum)
        return srs_fail(f->ctx, SRS_E_CHECKSUM, "level %u: block index checksum mismatch", l);
    uint64_t at = L->offset + SRSF_SECTION_HDR;
    for (uint32_t b = 0; b < L->nblocks; b++) {
        const uint8_t *e = ix + (size_t)b * SRSF_INDEX_ENTRY;
        uint64_t first, raw = block_records(f, l, b, &first) * 3 * sc;
        uint64_t off = srsf_get64(e), eraw = srsf_get64(e + 8), stored = srsf_get64(e + 16);
        if (off != at || eraw != raw || stored > raw || (!f->h.desc.zstd_level && stored != raw) ||
            L->index_offset - off < SRSF_BLOCK_HDR || stored > L->index_offset - off - SRSF_BLOCK_HDR)
            return srs_fail(f->ctx, SRS_E_FORMAT, "level %u block %u: bad block index entry", l, b);
        at = off + SRSF_BLOCK_HDR + srsf_pad8(stored);
        if (at > L->index_offset)
            return srs_fail(f->ctx, SRS_E_FORMAT, "level %u block %u: overruns the block index", l, b);
        L->raw_total += raw;
        L->stored_total += stored;
        if (stored < raw) {
            L->compressed_blocks++;
            if (raw > f->raw_max) f->raw_max = raw;
        }
    }
    if (at != L->index_offset)
        return srs_fail(f->ctx, SRS_E_FORMAT, "level %u: stray bytes before the block index", l);
    L->ok = srs_calloc(f->ctx, L->nblocks, sizeof *L->ok);
    return L->ok ? SRS_OK : SRS_E_NOMEM;
}

static int load_params(srs_file *f)
{
    if (!f->params.length) return SRS_OK;
    const uint8_t *s = f->map + f->params.offset;
    uint64_t cnt = srsf_get64(s + 16);
    if (cnt != f->h.desc.levels + 1 || srsf_get64(s + 24) != SRS_LEVEL_PARAMS_MAX ||
        f->params.length != SRSF_SECTION_HDR + cnt * SRSF_PARAM_ENTRY)
        return srs_fail(f->ctx, SRS_E_FORMAT, "level params section: wrong size");
    int rc = verify_sum(f, &f->params, "level params");
    for (uint64_t l = 0; !rc && l < cnt; l++)
        if (srsf_get32(s + SRSF_SECTION_HDR + l * SRSF_PARAM_ENTRY) > SRS_LEVEL_PARAMS_MAX)
            rc = srs_fail(f->ctx, SRS_E_FORMAT, "level params of level %u: too many values", (unsigned)l);
    return rc;
}

static int load_orig(srs_file *f)
{
    if (!f->orig.length) return SRS_OK;
    const uint8_t *s = f->map + f->orig.offset;
    uint64_t cnt = srsf_get64(s + 16), width = srsf_get64(s + 24), bytes;
    if (cnt != f->h.vertices || (width != 4 && width != 8) || srsf_muladd(cnt, width, 7, &bytes) ||
        f->orig.length != SRSF_SECTION_HDR + srsf_pad8(cnt * width))
        return srs_fail(f->ctx, SRS_E_FORMAT, "original-index section: wrong count, width or size");
    f->orig_width = (int)width;
    return SRS_OK;
}

static int load_meta(srs_file *f)
{
    if (!f->meta.length) return SRS_OK;
    const uint8_t *s = f->map + f->meta.offset;
    uint64_t n = srsf_get64(s + 16), pairs = srsf_get64(s + 24);
    if (n > SRS_META_MAX_BYTES || f->meta.length != SRSF_SECTION_HDR + srsf_pad8(n))
        return srs_fail(f->ctx, SRS_E_FORMAT, "meta section: wrong size");
    int rc = verify_sum(f, &f->meta, "meta");
    if (rc) return rc;
    const char *p = (const char *)s + SRSF_SECTION_HDR;
    uint64_t at = 0, strings = 0;
    while (at < n) { /* every string NUL-terminated, keys non-empty */
        const char *z = memchr(p + at, 0, (size_t)(n - at));
        if (!z || (strings % 2 == 0 && z == p + at)) break;
        at = (uint64_t)(z - p) + 1;
        strings++;
    }
    if (at != n || strings != 2 * pairs)
        return srs_fail(f->ctx, SRS_E_FORMAT, "meta section: malformed key/value pairs");
    f->meta_buf = srs_malloc(f->ctx, (size_t)n);
    if (!f->meta_buf) return SRS_E_NOMEM;
    memcpy(f->meta_buf, p, (size_t)n);
    f->meta_len = (size_t)n;
    f->meta_pairs = (unsigned)pairs;
    return SRS_OK;
}

/* ---- open and close ------------------------------------------------------- */

static int open_mapped(srs_ctx *ctx, int fd, uint64_t size, int spooled, srs_file **out)
{
    uint8_t head[SRSF_HEADER_BYTES], foot[SRSF_FOOTER_BYTES];
    size_t k = size < SRSF_HEADER_BYTES ? (size_t)size : SRSF_HEADER_BYTES;
    int rc = pread_all(ctx, fd, head, k, 0);
    if (rc) return rc;
    if ((rc = check_magic(ctx, head, k))) return rc;
    if (size < SRSF_HEADER_BYTES)
        return srs_fail(ctx, SRS_E_TRUNCATED, "file truncated inside the header (%llu bytes)",
                        (unsigned long long)size);
    r_header h;
    if ((rc = parse_header(ctx, head, size, &h))) return rc;
    if ((rc = pread_all(ctx, fd, foot, sizeof foot, size - SRSF_FOOTER_BYTES))) return rc;
    if (size > SIZE_MAX) return srs_fail(ctx, SRS_E_LIMIT, "file too large to map on this system");
    srs_file *f = srs_calloc(ctx, 1, sizeof *f);
    if (!f) return SRS_E_NOMEM;
    f->ctx = ctx;
    f->h = h;
    f->size = (size_t)size;
    f->spooled = spooled;
    if ((rc = parse_footer(ctx, foot, size, f))) {
        srs_free(ctx, f);
        return rc;
    }
    void *m = mmap(NULL, f->size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) {
        srs_free(ctx, f);
        return srs_fail(ctx, SRS_E_IO, "cannot map the file: %s", strerror(errno));
    }
    f->map = m;
    rc = parse_table(f);
    if (!rc) rc = load_base(f);
    for (unsigned l = 1; !rc && l <= h.desc.levels; l++) rc = load_level(f, l);
    if (!rc) rc = load_params(f);
    if (!rc) rc = load_orig(f);
    if (!rc) rc = load_meta(f);
    if (!rc) rc = srs_cursor_open(ctx, f, &f->cur);
    if (rc) {
        srs_file_close(f);
        return rc;
    }
    *out = f;
    return SRS_OK;
}

int srs_file_open_fd(srs_ctx *ctx, int fd, srs_file **out)
{
    *out = NULL;
    struct stat st;
    if (fstat(fd, &st) != 0) return srs_fail(ctx, SRS_E_IO, "cannot stat the input: %s", strerror(errno));
    if (S_ISREG(st.st_mode)) return open_mapped(ctx, fd, (uint64_t)st.st_size, 0, out);
    int t;
    uint64_t size;
    int rc = spool(ctx, fd, &t, &size);
    if (rc) return rc;
    rc = open_mapped(ctx, t, size, 1, out);
    close(t); /* the mapping keeps the unlinked file alive */
    return rc;
}

int srs_file_open_path(srs_ctx *ctx, const char *path, srs_file **out)
{
    *out = NULL;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return srs_fail(ctx, SRS_E_IO, "cannot open '%s': %s", path, strerror(errno));
    int rc = srs_file_open_fd(ctx, fd, out);
    close(fd);
    if (rc) {
        char msg[sizeof ctx->msg];
        memcpy(msg, ctx->msg, sizeof msg);
        srs_fail(ctx, rc, "%s: %s", path, msg);
    }
    return rc;
}

void srs_file_close(srs_file *f)
{
    if (!f) return;
    srs_ctx *ctx = f->ctx;
    srs_cursor_free(f->cur);
    for (unsigned l = 0; l <= SRS_CONTAINER_MAX_LEVELS; l++) srs_free(ctx, (void *)f->lv[l].ok);
    srs_free(ctx, f->meta_buf);
    srs_basemesh_free(ctx, &f->mesh);
    if (f->map) munmap((void *)f->map, f->size);
    srs_free(ctx, f);
}

/* ---- accessors ------------------------------------------------------------ */

const srs_basemesh *srs_file_mesh(const srs_file *f) { return &f->mesh; }

void srs_file_mapping(const srs_file *f, const void **addr, size_t *len)
{
    *addr = f->map;
    *len = f->size;
}
const srs_container_desc *srs_file_desc(const srs_file *f) { return &f->h.desc; }

int srs_file_require_kind(srs_file *f, int kind)
{
    static const char *names[] = {"?", "geometry (.srm)", "wavelet (.srw)"};
    if (f->h.desc.kind == kind) return SRS_OK;
    return srs_fail(f->ctx, SRS_E_KIND, "a %s file was given where a %s file is expected",
                    names[f->h.desc.kind], names[kind == 1 || kind == 2 ? kind : 0]);
}

int srs_file_level_params(const srs_file *f, unsigned l, double *p, unsigned *n)
{
    *n = 0;
    if (l > f->h.desc.levels)
        return srs_fail(f->ctx, SRS_E_ARG, "level params: level %u of %u", l, f->h.desc.levels);
    if (!f->params.length) return SRS_OK;
    const uint8_t *e = f->map + f->params.offset + SRSF_SECTION_HDR + (size_t)l * SRSF_PARAM_ENTRY;
    *n = srsf_get32(e);
    for (unsigned i = 0; i < *n; i++) p[i] = srsf_getf64(e + 8 + 8 * i);
    return SRS_OK;
}

int srs_file_has_orig_index(const srs_file *f) { return f->orig.length != 0; }

int srs_file_orig_index(srs_file *f, uint64_t first, uint64_t count, uint64_t *out)
{
    if (!f->orig.length) return srs_fail(f->ctx, SRS_E_ARG, "the file has no original-index section");
    if (first > f->h.vertices || count > f->h.vertices - first)
        return srs_fail(f->ctx, SRS_E_ARG, "original indices [%llu, +%llu) past %llu",
                        (unsigned long long)first, (unsigned long long)count,
                        (unsigned long long)f->h.vertices);
    if (!atomic_load(&f->orig_ok)) {
        int rc = verify_sum(f, &f->orig, "original-index");
        if (rc) return rc;
        atomic_store(&f->orig_ok, 1);
    }
    const uint8_t *p = f->map + f->orig.offset + SRSF_SECTION_HDR;
    for (uint64_t i = 0; i < count; i++)
        out[i] = f->orig_width == 4 ? srsf_get32(p + 4 * (first + i)) : srsf_get64(p + 8 * (first + i));
    return SRS_OK;
}

const char *srs_file_meta(const srs_file *f, const char *key)
{
    const char *k, *v;
    for (unsigned i = 0; srs_file_meta_at(f, i, &k, &v); i++)
        if (!strcmp(k, key)) return v;
    return NULL;
}

int srs_file_meta_at(const srs_file *f, unsigned i, const char **key, const char **value)
{
    if (i >= f->meta_pairs) return 0;
    const char *p = f->meta_buf;
    for (unsigned j = 0; j < 2 * i; j++) p += strlen(p) + 1;
    *key = p;
    *value = p + strlen(p) + 1;
    return 1;
}

/* ---- cursors and block access --------------------------------------------- */

int srs_cursor_open(srs_ctx *ctx, const srs_file *f, srs_cursor **out)
{
    *out = srs_calloc(ctx, 1, sizeof **out);
    if (!*out) return SRS_E_NOMEM;
    (*out)->ctx = ctx;
    (*out)->f = f;
    return SRS_OK;
}

void srs_cursor_free(srs_cursor *c)
{
    if (!c) return;
    ZSTD_freeDCtx(c->dctx);
    srs_free(c->ctx, c->buf);
    srs_free(c->ctx, c);
}

static int c_decompress(srs_cursor *c, unsigned l, uint32_t b, const uint8_t *p, uint64_t stored,
                        uint64_t raw)
{
    srs_ctx *ctx = c->ctx;
    if (!c->dctx) {
        ZSTD_customMem mem = {ctx->alloc.alloc, ctx->alloc.free, ctx->alloc.opaque};
        c->dctx = ZSTD_createDCtx_advanced(mem);
        if (!c->dctx) return srs_fail(ctx, SRS_E_NOMEM, "cannot create a zstd context");
    }
    if (c->cap < c->f->raw_max) {
        srs_free(ctx, c->buf);
        c->cap = 0;
        c->buf = srs_malloc(ctx, (size_t)c->f->raw_max);
        if (!c->buf) return SRS_E_NOMEM;
        c->cap = (size_t)c->f->raw_max;
    }
    c->valid = 0;
    size_t r = ZSTD_decompressDCtx(c->dctx, c->buf, (size_t)raw, p, (size_t)stored);
    if (ZSTD_isError(r) || r != raw)
        return srs_fail(ctx, SRS_E_COMPRESSION, "level %u block %u: zstd frame does not decode to %llu bytes%s%s",
                        l, b, (unsigned long long)raw, ZSTD_isError(r) ? ": " : "",
                        ZSTD_isError(r) ? ZSTD_getErrorName(r) : "");
    c->valid = 1;
    c->lvl = l;
    c->blk = b;
    return SRS_OK;
}

/* The decoded bytes of block b of level l. Checks the block header against
 * the (already validated) index entry; hashes the payload unless a cursor did
 * already (or always, when force). */
static int c_block(srs_cursor *c, unsigned l, uint32_t b, int force, const uint8_t **data)
{
    const srs_file *f = c->f;
    const r_level *L = &f->lv[l];
    const uint8_t *e = f->map + L->index_offset + (size_t)b * SRSF_INDEX_ENTRY;
    uint64_t off = srsf_get64(e), raw = srsf_get64(e + 8), stored = srsf_get64(e + 16);
    uint64_t sum = srsf_get64(e + 24);
    const uint8_t *h = f->map + off, *p = h + SRSF_BLOCK_HDR;
    uint64_t r0, nr = block_records(f, l, b, &r0);
    if (srsf_get32(h) != SRSF_TAG_BLCK || srsf_get32(h + 4) != l || srsf_get64(h + 8) != r0 ||
        srsf_get64(h + 16) != raw || srsf_get64(h + 24) != stored || srsf_get64(h + 32) != sum)
        return srs_fail(c->ctx, SRS_E_FORMAT, "level %u block %u (offset %llu): header disagrees with the block index",
                        l, b, (unsigned long long)off);
    if (force || !atomic_load_explicit(&L->ok[b], memory_order_acquire)) {
        if (srs_checksum(p, (size_t)stored) != sum)
            return srs_fail(c->ctx, SRS_E_CHECKSUM,
                            "level %u block %u (records %llu..%llu, offset %llu): checksum mismatch",
                            l, b, (unsigned long long)r0, (unsigned long long)(r0 + nr),
                            (unsigned long long)off);
        for (uint64_t i = stored; i < srsf_pad8(stored); i++)
            if (p[i]) return srs_fail(c->ctx, SRS_E_FORMAT, "level %u block %u: nonzero padding", l, b);
        atomic_store_explicit(&L->ok[b], 1, memory_order_release);
    }
    if (stored == raw) {
        *data = p;
        return SRS_OK;
    }
    if (force || !c->valid || c->lvl != l || c->blk != b) {
        int rc = c_decompress(c, l, b, p, stored, raw);
        if (rc) return rc;
    }
    *data = c->buf;
    return SRS_OK;
}

/* The block holding record rec < R_l: the last face group starting at or
 * before rec (groups may be empty), then the piece by division. */
static uint32_t find_block(const srs_file *f, unsigned l, uint64_t rec)
{
    const srsf_blocking *B = &f->lv[l].blk;
    uint64_t lo = 0, hi = B->groups - 1;
    while (lo < hi) {
        uint64_t mid = lo + (hi - lo + 1) / 2;
        if (srs_patch_level_start(&f->mesh, l, (uint32_t)(mid * B->F)) <= rec) lo = mid;
        else hi = mid - 1;
    }
    uint64_t gs = srs_patch_level_start(&f->mesh, l, (uint32_t)(lo * B->F));
    return (uint32_t)(lo * B->P + (rec - gs) / B->C);
}

static int c_read_from(srs_cursor *c, unsigned l, uint32_t b, uint64_t first, uint64_t count,
                       double *out)
{
    const srs_file *f = c->f;
    int sc = f->h.desc.scalar;
    while (count > 0) {
        uint64_t s0, n = block_records(f, l, b, &s0);
        if (s0 + n > first) {
            const uint8_t *data;
            int rc = c_block(c, l, b, 0, &data);
            if (rc) return rc;
            uint64_t k = s0 + n - first < count ? s0 + n - first : count;
            srsf_decode(out, data + (size_t)(first - s0) * 3 * (size_t)sc, (size_t)k * 3, sc);
            out += 3 * k;
            first += k;
            count -= k;
        }
        b++;
    }
    return SRS_OK;
}

static int c_check_range(srs_cursor *c, unsigned l, uint64_t first, uint64_t count)
{
    const srs_file *f = c->f;
    if (l > f->h.desc.levels)
        return srs_fail(c->ctx, SRS_E_ARG, "level %u requested, the file has %u", l, f->h.desc.levels);
    uint64_t n = l ? f->lv[l].records : f->mesh.nv;
    if (first > n || count > n - first)
        return srs_fail(c->ctx, SRS_E_ARG, "records [%llu, %llu) of level %u: the level has %llu",
                        (unsigned long long)first, (unsigned long long)(first + count), l,
                        (unsigned long long)n);
    return SRS_OK;
}

int srs_cursor_read(srs_cursor *c, unsigned l, uint64_t first, uint64_t count, double *out)
{
    int rc = c_check_range(c, l, first, count);
    if (rc || count == 0) return rc;
    if (l == 0) {
        memcpy(out, c->f->mesh.pos + 3 * first, (size_t)count * 24);
        return SRS_OK;
    }
    return c_read_from(c, l, find_block(c->f, l, first), first, count, out);
}

int srs_cursor_read_patch(srs_cursor *c, unsigned l, uint32_t face, double *out)
{
    const srs_file *f = c->f;
    if (l < 1 || l > f->h.desc.levels || face >= f->mesh.nf)
        return srs_fail(c->ctx, SRS_E_ARG, "patch %u of level %u does not exist", face, l);
    const srsf_blocking *B = &f->lv[l].blk;
    uint64_t first = srs_patch_level_start(&f->mesh, l, face);
    uint64_t count = srs_patch_level_count(&f->mesh, l, face);
    uint32_t g = face / B->F;
    uint64_t gs = srs_patch_level_start(&f->mesh, l, g * B->F);
    if (count == 0) return SRS_OK;
    return c_read_from(c, l, (uint32_t)(g * B->P + (first - gs) / B->C), first, count, out);
}

int srs_file_read(srs_file *f, unsigned l, uint64_t first, uint64_t count, double *out)
{
    return srs_cursor_read(f->cur, l, first, count, out);
}

int srs_file_read_patch(srs_file *f, unsigned l, uint32_t face, double *out)
{
    return srs_cursor_read_patch(f->cur, l, face, out);
}

/* ---- verify and stats ---------------------------------------------------- */

int srs_file_verify(srs_file *f)
{
    uint8_t head[SRSF_HEADER_BYTES];
    memcpy(head, f->map, sizeof head);
    r_header h;
    int rc = parse_header(f->ctx, head, f->size, &h);
    if (!rc) rc = verify_sum(f, &f->base, "base");
    if (!rc && f->params.length) rc = verify_sum(f, &f->params, "level params");
    if (!rc && f->meta.length) rc = verify_sum(f, &f->meta, "meta");
    if (!rc && f->orig.length) rc = verify_sum(f, &f->orig, "original-index");
    if (!rc && f->orig.length) atomic_store(&f->orig_ok, 1);
    for (unsigned l = 1; !rc && l <= f->h.desc.levels; l++) {
        const r_level *L = &f->lv[l];
        r_section s = {L->offset, L->length, L->checksum};
        char what[32];
        snprintf(what, sizeof what, "level %u", l);
        rc = verify_sum(f, &s, what);
        for (uint32_t b = 0; !rc && b < L->nblocks; b++) {
            const uint8_t *data;
            rc = c_block(f->cur, l, b, 1, &data);
        }
    }
    return rc;
}

void srs_file_stats_get(const srs_file *f, srs_file_stats *st)
{
    memset(st, 0, sizeof *st);
    st->file_bytes = f->size;
    st->version_major = f->h.vmajor;
    st->version_minor = f->h.vminor;
    st->sections = f->nsections;
    st->unknown_sections = f->unknown;
    st->spooled = f->spooled;
    st->vertices = f->h.vertices;
    st->base_bytes = f->base.length;
    st->params_bytes = f->params.length;
    st->orig_bytes = f->orig.length;
    st->meta_bytes = f->meta.length;
    st->meta_pairs = f->meta_pairs;
    st->orig_width = f->orig_width;
    for (unsigned l = 1; l <= f->h.desc.levels; l++) {
        const r_level *L = &f->lv[l];
        srs_level_stats *s = &st->level[l];
        s->faces_per_block = L->blk.F;
        s->blocks_per_group = L->blk.P;
        s->records_per_block = L->blk.C;
        s->blocks = L->nblocks;
        s->records = L->records;
        s->raw_bytes = L->raw_total;
        s->stored_bytes = L->stored_total;
        s->section_bytes = L->length;
        s->compressed_blocks = L->compressed_blocks;
        st->blocks += L->nblocks;
        st->raw_bytes += L->raw_total;
        st->stored_bytes += L->stored_total;
        st->index_bytes += (uint64_t)L->nblocks * SRSF_INDEX_ENTRY;
    }
}
