/* codec.c -- the .srz stream: coefficient sets, header, base mesh, coded
 * coefficients (see codec.h and docs/spec/CODER.md). */
#include "coder/codec.h"
#include "core/checksum.h"
#include "core/bytes.h"
#include "coder/pcrd.h"
#include "coder/region.h"
#include "coder/zerotree.h"
#include "core/pool.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define SRZ_MAGIC "\x89SRZ\r\n\x1a\n"
#define SRZ_VERSION_MAJOR 4
#define SRZ_VERSION_MINOR 2
#define SRZ_PREFIX 12           /* magic and version, the same in every version */
#define SRZ_SUM 4               /* a checksum: the low 32 bits of srs_checksum */
/* the least header: the prefix, one-byte varints and bytes, q, three checksums */
#define SRZ_HEADER_MIN (SRZ_PREFIX + 11 + 8 + 3 * SRZ_SUM)
#define SRZ_FLAG_CUT 1u         /* an encode budget cut the coefficient stream */
/* the block table: trees per block, then a byte of bit planes per block;
 * then the priors: a count, then per prior a varint gap and a byte */
#define SRZ_TABLE_MAX(blocks) (10 + (uint64_t)(blocks) + 2 + 3 * (uint64_t)SRS_ZT_MODELS)
#define SRZ_PRIOR_SAMPLE 32     /* blocks the encoder learns the priors from */
#define SRZ_PRIOR_ENTRY_BITS 16 /* what a prior costs in the table, about */
#define SRZ_MAX_LAYERS 64
/* Layers: cumulative payload targets a factor SRZ_LAYER_RATIO apart, the
 * smallest at least SRZ_LAYER_MIN bytes per block (a layer's table costs
 * one or two bytes per block it touches). */
#define SRZ_LAYER_RATIO 1.1892071150027210667 /* 2^(1/4) */
#define SRZ_LAYER_MIN 24
/* ... and at most one layer per SRZ_LAYER_SPAN bytes per block, the ratio
 * squared until they fit (the tables stay about 1 % of the stream) */
#define SRZ_LAYER_SPAN 160

/* ---- coefficient sets ------------------------------------------------------ */

/* Vertices of M^N from the base counts, or -1 if that overflows 64 bits. */
static int vertices_checked(uint64_t nv, uint64_t ne, uint64_t nf, unsigned levels, uint64_t *out)
{
    uint64_t n = (uint64_t)1 << levels, a, b, inner = n < 2 ? 0 : ((n - 1) * (n - 2)) / 2;
    if (__builtin_mul_overflow(ne, n - 1, &a) || __builtin_mul_overflow(nf, inner, &b) ||
        __builtin_add_overflow(a, b, &a) || __builtin_add_overflow(a, nv, out))
        return -1;
    return 0;
}

static int check_size(srs_ctx *ctx, uint64_t nv, uint64_t ne, uint64_t nf, unsigned levels)
{
    srs_limits lim = srs_ctx_limits(ctx);
    uint64_t v;
    if (levels > SRS_CONTAINER_MAX_LEVELS || levels > lim.max_levels)
        return srs_fail(ctx, SRS_E_LIMIT, "%u levels exceed the limit of %u", levels,
                        lim.max_levels < SRS_CONTAINER_MAX_LEVELS ? lim.max_levels : SRS_CONTAINER_MAX_LEVELS);
    if (vertices_checked(nv, ne, nf, levels, &v) || v > lim.max_vertices)
        return srs_fail(ctx, SRS_E_LIMIT, "M^%u would have more than the limit of %llu vertices", levels,
                        (unsigned long long)lim.max_vertices);
    return SRS_OK;
}

void srs_coefset_free(srs_ctx *ctx, srs_coefset *cs)
{
    if (!cs) return;
    for (unsigned l = 0; l <= SRS_CONTAINER_MAX_LEVELS; l++) srs_free(ctx, cs->coef[l]);
    srs_basemesh_free(ctx, &cs->base);
    memset(cs, 0, sizeof *cs);
}

int srs_coefset_init(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv,
                     const double *pos, unsigned levels, srs_coefset *out)
{
    memset(out, 0, sizeof *out);
    if (!pos) return srs_fail(ctx, SRS_E_ARG, "coefficient set: the base mesh needs positions");
    int rc = srs_basemesh_build(ctx, nv, nf, fv, pos, &out->base);
    if (rc) return rc;
    if ((rc = check_size(ctx, nv, out->base.ne, nf, levels))) {
        srs_coefset_free(ctx, out);
        return rc;
    }
    out->levels = levels;
    for (unsigned l = 1; l <= levels; l++) {
        uint64_t n = srs_level_new_count(&out->base, l);
        if (!(out->coef[l] = srs_calloc(ctx, (size_t)n * 3, sizeof(double)))) {
            srs_coefset_free(ctx, out);
            return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the %llu coefficients of level %u",
                            (unsigned long long)n, l);
        }
    }
    return SRS_OK;
}

/* Records per progress step of a set read or written whole. */
enum { RECORDS_PER_STEP = 1 << 16 };

int srs_coefset_read(srs_ctx *ctx, srs_file *srw, srs_coefset *out)
{
    memset(out, 0, sizeof *out);
    int rc = srs_file_require_kind(srw, SRS_KIND_WAVELET);
    if (rc) return rc;
    const srs_basemesh *m = srs_file_mesh(srw);
    unsigned levels = srs_file_desc(srw)->levels;
    if ((rc = srs_coefset_init(ctx, m->nv, m->nf, m->fv, m->pos, levels, out))) return rc;
    srs_meter pm; /* a whole mesh's records take seconds to read */
    srs_meter_begin(&pm, ctx, "read records", srs_level_vertex_count(m, levels) - m->nv);
    for (unsigned l = 0; l <= levels && !rc; l++) {
        rc = srs_file_level_params(srw, l, out->params[l], &out->nparams[l]);
        uint64_t n = l > 0 ? srs_level_new_count(m, l) : 0;
        for (uint64_t at = 0; !rc && at < n; at += RECORDS_PER_STEP) {
            uint64_t k = n - at < RECORDS_PER_STEP ? n - at : RECORDS_PER_STEP;
            rc = srs_file_read(srw, l, at, k, out->coef[l] + 3 * at);
            srs_rss_touch(ctx, 2 * 3 * sizeof(double) * k); /* the input's records and the set's */
            srs_meter_add(&pm, k);
        }
    }
    if (rc) srs_coefset_free(ctx, out);
    else srs_meter_end(&pm);
    return rc;
}

int srs_coefset_write(srs_ctx *ctx, const srs_coefset *cs, unsigned levels, srs_sink sink)
{
    if (levels > cs->levels)
        return srs_fail(ctx, SRS_E_ARG, "coefficient set has %u levels, %u asked", cs->levels, levels);
    srs_container_desc d = {SRS_KIND_WAVELET, 8, levels, 0, 0};
    srs_writer *w;
    int rc = srs_writer_open(ctx, sink, &d, &cs->base, &w);
    if (rc) return rc;
    for (unsigned l = 0; l <= levels && !rc; l++)
        if (cs->nparams[l]) rc = srs_writer_level_params(w, l, cs->params[l], cs->nparams[l]);
    srs_meter pm;
    srs_meter_begin(&pm, ctx, "write records", srs_level_vertex_count(&cs->base, levels) - cs->base.nv);
    for (unsigned l = 1; l <= levels && !rc; l++) {
        uint64_t n = srs_level_new_count(&cs->base, l);
        rc = srs_writer_level_begin(w, l);
        for (uint64_t at = 0; !rc && at < n; at += RECORDS_PER_STEP) {
            uint64_t k = n - at < RECORDS_PER_STEP ? n - at : RECORDS_PER_STEP;
            rc = srs_writer_put(w, cs->coef[l] + 3 * at, k);
            srs_rss_touch(ctx, 3 * sizeof(double) * k);
            srs_meter_add(&pm, k);
        }
        if (!rc) rc = srs_writer_level_end(w);
    }
    if (!rc) rc = srs_writer_finish(w);
    if (!rc) srs_meter_end(&pm);
    srs_writer_free(w);
    return rc;
}

/* ---- varints (LEB128: 7 bits a byte, low first) ----------------------------- */

static size_t varint_len(uint64_t v)
{
    size_t n = 1;
    while (v >= 0x80) { v >>= 7; n++; }
    return n;
}

static uint8_t *varint_put(uint8_t *p, uint64_t v)
{
    while (v >= 0x80) { *p++ = (uint8_t)(v | 0x80); v >>= 7; }
    *p++ = (uint8_t)v;
    return p;
}

/* 1: read into *v; 0: the input ends first; -1: malformed (more than 64
 * bits, or a redundant last byte). */
static int varint_get(const uint8_t *p, size_t n, size_t *at, uint64_t *v)
{
    uint64_t x = 0;
    for (unsigned k = 0; k < 10; k++) {
        if (*at >= n) return 0;
        uint8_t b = p[(*at)++];
        if (k == 9 && b > 1) return -1;
        x |= (uint64_t)(b & 0x7F) << (7 * k);
        if (!(b & 0x80)) {
            if (k && !b) return -1;
            *v = x;
            return 1;
        }
    }
    return -1;
}

/* ---- header ----------------------------------------------------------------- */

typedef struct {
    uint32_t header_bytes, levels, nv, nf, ne, planes, flags, lag, split, blocks, layers;
    uint64_t nodes; /* not stored: from the counts */
    uint64_t base_bytes, index_bytes, payload_bytes;
    uint32_t base_sum, payload_sum;
    uint32_t index_at; /* not stored: where the block table starts */
    double q;
} srz_header;

static uint32_t sum32(const void *p, size_t n) { return (uint32_t)srs_checksum(p, n); }

static void put_sum(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < SRZ_SUM; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t get_sum(const uint8_t *p)
{
    uint32_t v = 0;
    for (int i = 0; i < SRZ_SUM; i++) v |= (uint32_t)p[i] << (8 * i);
    return v;
}

/* The fields after header_bytes, up to the block table (CODER.md §8). */
static uint8_t *fields_put(uint8_t *p, const srz_header *h)
{
    p = varint_put(p, h->levels);
    p = varint_put(p, h->nv);
    p = varint_put(p, h->nf);
    p = varint_put(p, h->ne);
    srs_putf64(p, h->q);
    p += 8;
    *p++ = (uint8_t)h->planes;
    *p++ = (uint8_t)(h->flags | h->lag << 1);
    p = varint_put(p, h->split);
    p = varint_put(p, h->blocks);
    p = varint_put(p, h->layers);
    p = varint_put(p, h->base_bytes);
    p = varint_put(p, h->payload_bytes);
    put_sum(p, h->base_sum);
    put_sum(p + SRZ_SUM, h->payload_sum);
    return p + 2 * SRZ_SUM;
}

/* Sets h->header_bytes and h->index_at for its fields and an index of
 * h->index_bytes (header_bytes is a varint inside the header it counts). */
static void header_size(srz_header *h)
{
    uint8_t tmp[128];
    uint64_t f = (uint64_t)(fields_put(tmp, h) - tmp), hb = SRZ_PREFIX + 1 + f + h->index_bytes + SRZ_SUM;
    while (SRZ_PREFIX + varint_len(hb) + f + h->index_bytes + SRZ_SUM != hb)
        hb = SRZ_PREFIX + varint_len(hb) + f + h->index_bytes + SRZ_SUM;
    h->header_bytes = (uint32_t)hb;
    h->index_at = (uint32_t)(SRZ_PREFIX + varint_len(hb) + f);
}

/* The header (h->header_bytes bytes, header_size) with the block table
 * `index`, then the checksum of both. */
static void header_write(uint8_t *b, const srz_header *h, const uint8_t *index)
{
    memcpy(b, SRZ_MAGIC, 8);
    srs_put16(b + 8, SRZ_VERSION_MAJOR);
    srs_put16(b + 10, SRZ_VERSION_MINOR);
    uint8_t *p = fields_put(varint_put(b + SRZ_PREFIX, h->header_bytes), h);
    if (h->index_bytes) memcpy(p, index, (size_t)h->index_bytes);
    put_sum(b + h->header_bytes - SRZ_SUM, sum32(b, h->header_bytes - SRZ_SUM));
}

static int magic_check(srs_ctx *ctx, const uint8_t *d, size_t len)
{
    if (len == 0) return srs_fail(ctx, SRS_E_TRUNCATED, "empty input: not a .srz stream");
    size_t n = len < 8 ? len : 8;
    if (!memcmp(d, SRZ_MAGIC, n)) {
        return n == 8 ? SRS_OK
                      : srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside its header (%zu bytes)", len);
    }
    if (len >= 4 && !memcmp(d, SRZ_MAGIC, 4))
        return srs_fail(ctx, SRS_E_FORMAT, "damaged .srz magic: the file went through a text-mode "
                                           "(CR/LF) conversion");
    if (len >= 4 && !memcmp(d, "\x89SRS", 4))
        return srs_fail(ctx, SRS_E_KIND, "this is a .srm/.srw container, not a .srz stream");
    return srs_fail(ctx, SRS_E_FORMAT, "not a .srz stream (bad magic)");
}

/* Header fields against each other and the context's limits. */
static int header_check(srs_ctx *ctx, srz_header *h)
{
    srs_limits lim = srs_ctx_limits(ctx);
    if (h->nf == 0 || h->nv < 3 || h->nv > 3 * (uint64_t)h->nf || 2 * (uint64_t)h->ne < 3 * (uint64_t)h->nf ||
        h->ne > 3 * (uint64_t)h->nf)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: inconsistent base counts (%u vertices, %u faces, %u edges)",
                        h->nv, h->nf, h->ne);
    if (h->nf > lim.max_base_faces)
        return srs_fail(ctx, SRS_E_LIMIT, "base mesh of %u faces exceeds the limit of %u", h->nf, lim.max_base_faces);
    int rc = check_size(ctx, h->nv, h->ne, h->nf, h->levels);
    if (rc) return rc;
    uint64_t v = 0;
    vertices_checked(h->nv, h->ne, h->nf, h->levels, &v); /* cannot overflow: check_size passed */
    h->nodes = v - h->nv;
    if (h->nodes > SRS_ZT_MAX_NODES)
        return srs_fail(ctx, SRS_E_LIMIT, "%llu coefficients exceed the coder's limit of %u",
                        (unsigned long long)h->nodes, SRS_ZT_MAX_NODES);
    /* a decoded magnitude is below 2^planes units of q: it must stay finite */
    if (!(h->q > 0) || !isfinite(h->q) || h->planes > SRS_ZT_MAX_PLANES ||
        !isfinite(ldexp(h->q, (int)h->planes + 1)))
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: invalid q %g or %u bit planes", h->q, h->planes);
    if (h->lag > SRS_ZT_MAX_LAG)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: tangential lag %u (0..%d)", h->lag, SRS_ZT_MAX_LAG);
    if (h->nodes == 0 ? h->blocks || h->split || h->layers
                      : h->split < 1 || h->split > h->levels || h->blocks < 1 || h->blocks > h->nodes)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: %u blocks split at level %u for %llu coefficients",
                        h->blocks, h->split, (unsigned long long)h->nodes);
    if (h->layers > SRZ_MAX_LAYERS)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: %u quality layers (at most %d)", h->layers, SRZ_MAX_LAYERS);
    if (h->index_bytes > SRZ_TABLE_MAX(h->blocks))
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: %u bytes for a table of %u blocks", h->header_bytes,
                        h->blocks);
    return SRS_OK;
}

/* A varint field of the header within [at, end) that must fit 32 bits. */
static int field32(const uint8_t *d, size_t end, size_t *at, uint32_t *v)
{
    uint64_t x;
    if (varint_get(d, end, at, &x) != 1 || x > UINT32_MAX) return -1;
    *v = (uint32_t)x;
    return 0;
}

/* Parses and validates the header; the block table is parsed later
 * (index_read), from [index_at, header_bytes - SRZ_SUM), under the
 * header's checksum. */
static int header_read(srs_ctx *ctx, const uint8_t *d, size_t len, srz_header *h)
{
    int rc = magic_check(ctx, d, len);
    if (rc) return rc;
    if (len < SRZ_PREFIX)
        return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside its header (%zu bytes)", len);
    unsigned major = srs_get16(d + 8), minor = srs_get16(d + 10);
    if (major != SRZ_VERSION_MAJOR || minor != SRZ_VERSION_MINOR)
        return srs_fail(ctx, SRS_E_UNSUPPORTED, ".srz version %u.%u stream: this reader reads version %u.%u "
                                                "(encode the mesh again)", major, minor, SRZ_VERSION_MAJOR,
                        SRZ_VERSION_MINOR);
    size_t at = SRZ_PREFIX;
    uint64_t hb;
    int r = varint_get(d, len, &at, &hb);
    if (r == 0) return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside its header (%zu bytes)", len);
    /* the table is at most SRZ_TABLE_MAX bytes: checked against the block
     * count below, once the checksum holds */
    if (r < 0 || hb < SRZ_HEADER_MIN || hb > UINT32_MAX)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header size is invalid");
    h->header_bytes = (uint32_t)hb;
    if (h->header_bytes > len)
        return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside its header (%zu of %u bytes)", len,
                        h->header_bytes);
    size_t end = h->header_bytes - SRZ_SUM;
    if (sum32(d, end) != get_sum(d + end))
        return srs_fail(ctx, SRS_E_CHECKSUM, ".srz header checksum mismatch (damaged header)");
    if (field32(d, end, &at, &h->levels) || field32(d, end, &at, &h->nv) || field32(d, end, &at, &h->nf) ||
        field32(d, end, &at, &h->ne) || end - at < 10)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: malformed fields");
    h->q = srs_getf64(d + at);
    h->planes = d[at + 8];
    h->flags = d[at + 9] & SRZ_FLAG_CUT;
    h->lag = d[at + 9] >> 1;
    at += 10;
    if (field32(d, end, &at, &h->split) || field32(d, end, &at, &h->blocks) || field32(d, end, &at, &h->layers) ||
        varint_get(d, end, &at, &h->base_bytes) != 1 || varint_get(d, end, &at, &h->payload_bytes) != 1 ||
        end - at < 2 * SRZ_SUM)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: malformed fields");
    h->base_sum = get_sum(d + at);
    h->payload_sum = get_sum(d + at + SRZ_SUM);
    at += 2 * SRZ_SUM;
    h->index_at = (uint32_t)at;
    h->index_bytes = end - at;
    return header_check(ctx, h);
}

/* ---- blocks ----------------------------------------------------------------- */

/*
 * Blocks are groups of whole coding trees: consecutive level-`split`
 * nodes with all their descendants. With split > 1 one more block, the
 * first, holds levels 1..split-1 (the trees cut above the split). The
 * encoder picks the lowest split whose subtrees average at most the target
 * size, then as many consecutive subtrees per block as fit the target.
 */
typedef struct {
    unsigned split;
    uint32_t count;
    uint32_t per;    /* trees per block (the last of the split level may hold fewer) */
    uint32_t *roots; /* per block */
} blk_part;

/* bp->roots from split, per and count against the tree: 0, or -1 when the
 * count does not match. */
static int part_fill(blk_part *bp, const srs_zt_tree *t)
{
    unsigned k = bp->split;
    uint32_t n = t->level_start[k + 1] - t->level_start[k], b = 0;
    if (bp->per < 1 || bp->per > n || bp->count != (n - 1) / bp->per + 1 + (k > 1)) return -1;
    if (k > 1) bp->roots[b++] = t->level_start[2];
    for (uint32_t r = 0; r < n; r += bp->per) bp->roots[b++] = n - r < bp->per ? n - r : bp->per;
    return 0;
}

static int part_choose(srs_ctx *ctx, const srs_zt_tree *t, uint32_t target, blk_part *bp)
{
    memset(bp, 0, sizeof *bp);
    if (!t->count) return SRS_OK;
    unsigned k = 1;
    for (;;) {
        uint32_t n = t->level_start[k + 1] - t->level_start[k], below = t->count - t->level_start[k];
        if (k == t->levels || below / n <= target) break;
        k++;
    }
    uint32_t n = t->level_start[k + 1] - t->level_start[k];
    uint32_t avg = (t->count - t->level_start[k]) / n, per = avg >= target ? 1 : target / (avg ? avg : 1);
    uint32_t nb = (n + per - 1) / per + (k > 1);
    if (!(bp->roots = srs_malloc(ctx, nb * sizeof *bp->roots)))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u blocks", nb);
    bp->split = k;
    bp->count = nb;
    bp->per = per < n ? per : n;
    return part_fill(bp, t) ? srs_fail(ctx, SRS_E_GENERIC, "internal: %u blocks of %u trees", nb, per) : SRS_OK;
}

/* Block b as a forest of t: levels, first root (a node number of t). */
static void part_block(const blk_part *bp, const srs_zt_tree *t, uint32_t b, const uint32_t *first, unsigned *j0,
                       unsigned *jl, uint32_t *a)
{
    if (bp->split > 1 && b == 0) {
        *j0 = 1;
        *jl = bp->split - 1;
        *a = 0;
    } else {
        *j0 = bp->split;
        *jl = t->levels;
        *a = t->level_start[bp->split] + first[b];
    }
}

/* first[b]: block b's first root among its level's nodes. */
static void part_firsts(const blk_part *bp, uint32_t *first)
{
    uint32_t at = 0;
    for (uint32_t b = 0; b < bp->count; b++) {
        if (bp->split > 1 && b == 0) { first[0] = 0; continue; }
        first[b] = at;
        at += bp->roots[b];
    }
}

/* ---- encoding -------------------------------------------------------------- */

void srs_encode_defaults(srs_encode_opts *o)
{
    memset(o, 0, sizeof *o);
    o->quant_bits = SRS_CODEC_QUANT_BITS;
    o->base_bits = SRS_CODEC_BASE_AUTO;
    o->tangent_lag = SRS_ZT_TANGENT_LAG;
}

/* A coded block: its stream and the hull of its truncation points. */
typedef struct {
    uint8_t *buf;        /* NULL once spilled: the stream is at `at` in the file */
    size_t len;
    uint64_t at;
    unsigned planes;
    srs_zt_point *pt;    /* the hull of the truncation points */
    double *slope;
    size_t npt;
    srs_zt_point *raw;   /* with a budget, every recorded point (filling it);
                            NULL once spilled, at raw_at */
    size_t nraw;
    uint64_t raw_at;
} blk_coded;

/*
 * The blocks' streams (and, with a budget, their raw truncation tables)
 * add up to the stream and more: past ram_max bytes they go, a batch at a
 * time and in block order, to one unlinked temporary file, read back with
 * pread when the layers are written. So the encoder's memory is the
 * coefficient set's (a spilled store beyond the budget), the hulls and
 * the blocks in flight, not O(stream).
 */
typedef struct {
    int fd;              /* -1 until the first spill */
    uint64_t end;        /* bytes in the file */
    uint64_t ram, ram_max;
} blk_spill;

typedef struct {
    const srs_coefset *cs;
    const srs_zt_tree *t;
    const blk_part *bp;
    const uint32_t *first;
    double q;
    unsigned lag;
    int keep_raw;        /* a budget: fill_budget needs every point */
    blk_coded *out;
    blk_spill *spill;
    const srs_zt_prior *prior; /* NULL: none */
    const uint32_t *sample;    /* learning the priors: the blocks sampled, */
    uint32_t ns;
    srs_zt_record *rec;        /* and their first decisions (NULL: not learning) */
} enc_arg;

static int spill_write(srs_ctx *ctx, blk_spill *sp, const void *p, size_t n, uint64_t *at)
{
    if (sp->fd < 0 && (sp->fd = srs_temp_fd(ctx)) < 0) return SRS_E_IO;
    *at = sp->end;
    int e = srs_io_write_full(sp->fd, p, n, sp->end);
    if (e)
        return srs_fail(ctx, SRS_E_IO, "cannot write a temporary file of block streams: %s",
                        e > 0 ? strerror(e) : "no progress");
    sp->end += n;
    return SRS_OK;
}

static int spill_read(srs_ctx *ctx, const blk_spill *sp, uint64_t at, void *p, size_t n)
{
    int e = srs_io_read_full(sp->fd, p, n, at);
    if (e)
        return srs_fail(ctx, SRS_E_IO, "cannot read back a temporary file of block streams: %s",
                        e > 0 ? strerror(e) : "it is shorter than written");
    return SRS_OK;
}

/* After a batch: its blocks' streams and raw tables beyond the RAM share
 * go to the file, in block order (so the file does not depend on -T). */
static int spill_batch(srs_ctx *ctx, const void *arg, uint32_t from, uint32_t n)
{
    const enc_arg *a = arg;
    blk_spill *sp = a->spill;
    for (uint32_t b = from; b < from + n; b++) {
        blk_coded *k = &a->out[b];
        uint64_t bytes = k->len + k->nraw * sizeof *k->raw;
        if (sp->ram + bytes <= sp->ram_max) {
            sp->ram += bytes;
            continue;
        }
        int rc = k->len ? spill_write(ctx, sp, k->buf, k->len, &k->at) : SRS_OK;
        if (!rc && k->nraw) rc = spill_write(ctx, sp, k->raw, k->nraw * sizeof *k->raw, &k->raw_at);
        if (rc) return rc;
        srs_free(ctx, k->buf);
        srs_free(ctx, k->raw);
        k->buf = NULL;
        k->raw = NULL;
    }
    return SRS_OK;
}

/* Bytes [from, from + n) of block k's stream. */
static int blk_bytes(srs_ctx *ctx, const blk_spill *sp, const blk_coded *k, uint64_t from, void *p, size_t n)
{
    if (k->buf) {
        memcpy(p, k->buf + from, n);
        return SRS_OK;
    }
    return spill_read(ctx, sp, k->at + from, p, n);
}

/* A block's coefficients in its tree order and units of q; *planes from
 * the largest. */
static int gather_cq(srs_ctx *ctx, const srs_coefset *cs, const srs_zt_tree *t, double q, double *cq,
                     unsigned *planes)
{
    const double limit = ldexp(1.0, SRS_ZT_MAX_PLANES) - 1;
    uint64_t top = 0;
    for (uint32_t i = 0; i < t->count; i++) {
        const double *c = cs->coef[t->level[i]] + 3 * (size_t)t->record[i];
        for (int k = 0; k < 3; k++) {
            double x = c[k] / q;
            if (!isfinite(c[k]) || fabs(x) >= limit)
                return srs_fail(ctx, SRS_E_ARG, "coefficient %u of level %u record %u is %s", k + 1,
                                t->level[i], t->record[i],
                                isfinite(c[k]) ? "2^62 q or more (q too small)" : "not finite");
            cq[3 * (size_t)i + k] = x;
            uint64_t s = srs_zt_symbol(x);
            if (s > top) top = s;
        }
        /* a block's records are a few runs per level of a spilled set */
        if ((i & (SRS_RSS_STRIDE - 1)) == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 3 * sizeof(double));
    }
    srs_rss_touch(ctx, (uint64_t)t->levels * SRS_RSS_PROBE);
    *planes = srs_zt_planes_for(top);
    return SRS_OK;
}

/* Block b's forest and its coefficients (*cq, srs_free on ctx). */
static int block_gather(srs_ctx *ctx, const enc_arg *a, uint32_t b, srs_zt_tree *t, double **cq, unsigned *planes)
{
    unsigned j0, jl;
    uint32_t r0;
    *cq = NULL;
    part_block(a->bp, a->t, b, a->first, &j0, &jl, &r0);
    int rc = srs_zt_subtree(ctx, a->t, j0, r0, r0 + a->bp->roots[b], jl, t);
    if (rc) return rc;
    if (!(*cq = srs_malloc(ctx, 3 * (size_t)t->count * sizeof **cq)))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u coefficients", t->count);
    return gather_cq(ctx, a->cs, t, a->q, *cq, planes);
}

static int encode_block(srs_ctx *ctx, const void *arg, uint32_t b)
{
    const enc_arg *a = arg;
    blk_coded *o = &a->out[b];
    srs_zt_tree t;
    double *cq;
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, SIZE_MAX);
    srs_zt_trace tr = {NULL, 0, 0};
    int rc = block_gather(ctx, a, b, &t, &cq, &o->planes);
    srs_zt_record *rec = NULL;
    for (uint32_t i = 0; a->rec && i < a->ns; i++)
        if (a->sample[i] == b) rec = &a->rec[i];
    if (rec) memset(rec->n, 0, sizeof rec->n);
    if (!rc && o->planes) rc = srs_zt_encode_with(ctx, &t, cq, o->planes, a->lag, a->prior, rec, &e, &tr, NULL);
    if (!rc && o->planes) rc = srs_rc_enc_finish(&e);
    double *slope = NULL;
    if (!rc && o->planes) {
        for (size_t i = 0; i < tr.len; i++)
            if (tr.a[i].bytes > e.len) tr.a[i].bytes = e.len;
        tr.a[tr.len - 1].bytes = e.len;
        if (!(slope = srs_malloc(ctx, tr.len * sizeof *slope)) ||
            (a->keep_raw && !(o->raw = srs_malloc(ctx, tr.len * sizeof *o->raw))))
            rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for a truncation table");
    }
    if (!rc && o->planes) {
        if (o->raw) {
            memcpy(o->raw, tr.a, tr.len * sizeof *o->raw);
            o->nraw = tr.len;
        }
        o->npt = srs_pcrd_hull(tr.a, tr.len, slope);
        /* the hull is kept for the whole encode, the trace only until here:
         * one point every SRS_ZT_TRACE_EVERY decisions is bytes per vertex */
        if (!(o->pt = srs_malloc(ctx, o->npt * sizeof *o->pt)) ||
            !(o->slope = srs_malloc(ctx, o->npt * sizeof *o->slope)))
            rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for a truncation table");
    }
    if (!rc && o->planes) {
        memcpy(o->pt, tr.a, o->npt * sizeof *o->pt);
        memcpy(o->slope, slope, o->npt * sizeof *o->slope);
        o->buf = e.buf;
        o->len = e.len;
        e.buf = NULL;
    }
    srs_free(ctx, slope);
    srs_free(ctx, tr.a);
    srs_rc_enc_free(&e);
    srs_free(ctx, cq);
    srs_zt_tree_free(ctx, &t);
    return rc;
}

/* The work on one block; blocks are independent. */
typedef int (*blk_fn)(srs_ctx *ctx, const void *arg, uint32_t b);

/* Called on the calling thread after each batch [from, from + n). */
typedef int (*blk_after_fn)(srs_ctx *ctx, const void *arg, uint32_t from, uint32_t n);

typedef struct {
    blk_fn fn;
    const void *arg;
    const srs_allocator *scratch;
    uint32_t from;
} blk_batch;

static int batch_range(srs_ctx *ctx, void *arg, uint64_t begin, uint64_t end)
{
    const blk_batch *r = arg;
    /* a block's memory from the scratch allocator: within a budget the
     * heap, never a spilled store that the guard could drop while in use */
    srs_ctx hc, *bc = ctx;
    if (r->scratch) {
        hc = *ctx;
        hc.alloc = *r->scratch;
        bc = &hc;
    }
    int rc = SRS_OK;
    for (uint64_t b = begin; b < end && !rc; b++) rc = r->fn(bc, r->arg, r->from + (uint32_t)b);
    if (bc != ctx) {
        ctx->err = hc.err;
        memcpy(ctx->msg, hc.msg, sizeof ctx->msg);
    }
    return rc;
}

/* Runs fn on blocks [0, nb) on the context's threads, a batch at a time so
 * that progress is reported (and after, or NULL, run) from the calling
 * thread. */
static int run_blocks(srs_ctx *ctx, const char *stage, uint32_t nb, blk_fn fn, blk_after_fn after,
                      const void *arg, const srs_allocator *scratch)
{
    uint32_t batch = 16 * (uint32_t)(ctx->threads > 1 ? ctx->threads : 1);
    blk_batch r = {fn, arg, scratch, 0};
    srs_progress(ctx, stage, 0, nb);
    for (uint32_t b = 0; b < nb; b += batch) {
        r.from = b;
        uint32_t n = nb - b < batch ? nb - b : batch;
        int rc = srs_pool_run(ctx, 0, n, 1, batch_range, &r);
        if (!rc && after) rc = after(ctx, arg, b, n);
        if (rc) return rc;
        srs_progress(ctx, stage, b + n, nb);
    }
    return SRS_OK;
}

/* ---- rate allocation --------------------------------------------------------- */

typedef struct {
    const blk_coded *blk;
    uint32_t nb;
    double *slopes; /* every finite hull slope, decreasing, distinct */
    size_t nslopes;
    unsigned nlayers;
    size_t *cut;    /* [layer * nb + block]: hull point ending the block's data in that layer */
    srs_zt_point *fin; /* with a budget: the last layer's end of each block
                          when it goes past the hull (bytes 0: the cut) */
    const blk_spill *spill; /* where spilled raw tables are */
} blk_alloc;

/* Where block b's data ends after layer l (NULL: the block has no stream). */
static const srs_zt_point *layer_point(const blk_alloc *al, unsigned l, uint32_t b)
{
    const blk_coded *k = &al->blk[b];
    if (!k->npt) return NULL;
    if (al->fin && l + 1 == al->nlayers && al->fin[b].bytes) return &al->fin[b];
    return &k->pt[al->cut[(size_t)l * al->nb + b]];
}

static uint64_t layer_to(const blk_alloc *al, unsigned l, uint32_t b)
{
    const srs_zt_point *p = layer_point(al, l, b);
    return p ? p->bytes : 0;
}

static uint64_t layer_from(const blk_alloc *al, unsigned l, uint32_t b) { return l ? layer_to(al, l - 1, b) : 0; }

/* Bytes of layer l's table. */
static uint64_t layer_table(const blk_alloc *al, unsigned l)
{
    uint64_t m = 0, t = 0;
    long prev = -1;
    for (uint32_t b = 0; b < al->nb; b++) {
        uint64_t from = layer_from(al, l, b), to = layer_to(al, l, b);
        if (to > from) {
            m++;
            t += varint_len((uint64_t)((long)b - prev - 1)) + varint_len(to - from);
            prev = b;
        }
    }
    return varint_len(m) + (m == al->nb ? t - m : t); /* every block present: no gaps */
}

static uint64_t bytes_at(const blk_alloc *al, double lambda, size_t *cut)
{
    uint64_t sum = 0;
    for (uint32_t b = 0; b < al->nb; b++) {
        const blk_coded *k = &al->blk[b];
        size_t i = k->npt ? srs_pcrd_pick(k->slope, k->npt, lambda) : 0;
        if (cut) cut[b] = i;
        if (k->npt) sum += k->pt[i].bytes;
    }
    return sum;
}

static int cmp_desc(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? 1 : a > b ? -1 : 0;
}

static int slopes_collect(srs_ctx *ctx, blk_alloc *al)
{
    size_t n = 0;
    for (uint32_t b = 0; b < al->nb; b++) n += al->blk[b].npt ? al->blk[b].npt - 1 : 0;
    if (!(al->slopes = srs_malloc(ctx, (n ? n : 1) * sizeof *al->slopes)))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %zu truncation slopes", n);
    n = 0;
    for (uint32_t b = 0; b < al->nb; b++)
        for (size_t i = 1; i < al->blk[b].npt; i++) al->slopes[n++] = al->blk[b].slope[i];
    qsort(al->slopes, n, sizeof *al->slopes, cmp_desc);
    size_t w = 0;
    for (size_t i = 0; i < n; i++)
        if (!w || al->slopes[i] != al->slopes[w - 1]) al->slopes[w++] = al->slopes[i];
    al->nslopes = w;
    return SRS_OK;
}

/* The index k (-1: none) of the smallest slope threshold, among the first
 * `upto` + 1, whose data fits `target` bytes: bisection over the tables. */
static long fit_slope(const blk_alloc *al, long upto, uint64_t target)
{
    long lo = -1, hi = upto + 1; /* slope lo fits (-1: the empty allocation), hi does not */
    while (hi - lo > 1) {
        long mid = lo + (hi - lo) / 2;
        if (bytes_at(al, al->slopes[mid], NULL) <= target) lo = mid;
        else hi = mid;
    }
    return lo;
}

static double slope_of(const blk_alloc *al, long k) { return k < 0 ? INFINITY : al->slopes[k]; }

/* The layers for a final threshold index kf (or everything: kf = nslopes,
 * lambda -inf): cumulative targets a ratio apart below the final data,
 * each met by its own threshold; layers adding nothing are dropped. Fills
 * al->cut and al->nlayers; returns the bytes of the layer tables. */
static uint64_t layers_plan(blk_alloc *al, long kf)
{
    double lam_f = kf >= (long)al->nslopes ? -INFINITY : slope_of(al, kf);
    uint64_t total = bytes_at(al, lam_f, NULL);
    double lam[SRZ_MAX_LAYERS];
    unsigned n = 0;
    if (total > 0) {
        double floor_bytes = (double)SRZ_LAYER_MIN * al->nb, r, ratio = SRZ_LAYER_RATIO;
        uint64_t cap = 1 + total / ((uint64_t)SRZ_LAYER_SPAN * al->nb);
        unsigned want;
        for (;;) {
            r = (double)total;
            want = 1;
            /* one block: its chunks follow each other whatever the layers */
            while (al->nb > 1 && want < SRZ_MAX_LAYERS && r / ratio >= floor_bytes) {
                r /= ratio;
                want++;
            }
            if (want <= cap) break;
            ratio *= ratio;
        }
        long upto = kf >= (long)al->nslopes ? (long)al->nslopes - 1 : kf;
        for (unsigned l = 0; l + 1 < want; l++, r *= ratio) {
            long k = fit_slope(al, upto, (uint64_t)r);
            if (k >= 0 && (!n || slope_of(al, k) < lam[n - 1])) lam[n++] = slope_of(al, k);
        }
        if (!n || lam_f < lam[n - 1]) lam[n++] = lam_f;
    }
    al->nlayers = n;
    if (al->fin) memset(al->fin, 0, al->nb * sizeof *al->fin);
    for (unsigned l = 0; l < n; l++) bytes_at(al, lam[l], al->cut + (size_t)l * al->nb);
    uint64_t tables = 0;
    for (unsigned l = 0; l < n; l++) tables += layer_table(al, l);
    return tables;
}

/* Data of the last layer's end in every block. */
static uint64_t final_data(const blk_alloc *al)
{
    uint64_t d = 0;
    for (uint32_t b = 0; al->nlayers && b < al->nb; b++) d += layer_to(al, al->nlayers - 1, b);
    return d;
}

/* What extending block b's last-layer chunk from `cur` to `to` bytes adds
 * to its layer table, counted at its largest. */
static uint64_t entry_growth(const blk_alloc *al, uint64_t from, uint64_t cur, uint64_t to)
{
    return cur > from ? varint_len(to - from) - varint_len(cur - from) : 1 + varint_len(al->nb) + varint_len(to - from);
}

/* The next hull slope of a block in the fill (-inf: at its hull's end). */
static double fill_key(const blk_alloc *al, const size_t *idx, uint32_t b)
{
    const blk_coded *k = &al->blk[b];
    return idx[b] + 1 < k->npt ? k->slope[idx[b] + 1] : -INFINITY;
}

/* A max-heap of blocks by fill_key (ties: the lower block first). */
static int fill_above(const blk_alloc *al, const size_t *idx, uint32_t a, uint32_t b)
{
    double x = fill_key(al, idx, a), y = fill_key(al, idx, b);
    return x > y || (x == y && a < b);
}

static void fill_sift(const blk_alloc *al, const size_t *idx, uint32_t *h, uint32_t n, uint32_t i)
{
    for (;;) {
        uint32_t l = 2 * i + 1, r = l + 1, m = i;
        if (l < n && fill_above(al, idx, h[l], h[m])) m = l;
        if (r < n && fill_above(al, idx, h[r], h[m])) m = r;
        if (m == i) return;
        uint32_t t = h[i];
        h[i] = h[m];
        h[m] = t;
        i = m;
    }
}

/*
 * A budget met by a slope threshold leaves up to a hull step unused (a
 * step of one block: hundreds of bytes on a block of a few thousand
 * coefficients, much of a low-rate stream of few blocks). The rest goes,
 * as a greedy knapsack: first the blocks' next hull steps by decreasing
 * slope, each that fits (a block whose step does not fit stops there);
 * then, in the order the blocks stopped (the highest next slope first),
 * each block's last layer extends to the furthest of its recorded points
 * that fits what is left. Table entries' growth is counted at its
 * largest. Returns the tables' bytes.
 */
static int fill_budget(srs_ctx *ctx, blk_alloc *al, uint64_t fixed, uint64_t budget, uint64_t *tables)
{
    uint64_t used = fixed + *tables + final_data(al);
    if (used >= budget || !al->fin) return SRS_OK;
    uint64_t left = budget - used;
    srs_zt_point *tmp = NULL; /* a spilled block's raw table, read back */
    size_t tmp_n = 0;
    int rc = SRS_OK;
    int added = 0;
    if (!al->nlayers) { /* nothing fitted the hull: one layer from the start */
        al->nlayers = 1;
        memset(al->cut, 0, al->nb * sizeof *al->cut);
        left -= left < 1 ? left : 1; /* the layer's block count */
    }
    unsigned l = al->nlayers - 1;
    size_t *idx = srs_malloc(ctx, (al->nb + 1) * sizeof *idx);
    uint32_t *heap = srs_malloc(ctx, (al->nb + 1) * sizeof *heap), nh = 0, nstop = 0;
    if (!idx || !heap) {
        srs_free(ctx, idx);
        srs_free(ctx, heap);
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the rate allocation of %u blocks", al->nb);
    }
    for (uint32_t b = 0; b < al->nb; b++) {
        idx[b] = al->cut[(size_t)l * al->nb + b];
        if (al->blk[b].npt) heap[nh++] = b;
    }
    for (uint32_t i = nh / 2; i-- > 0;) fill_sift(al, idx, heap, nh, i);
    /* the heap's tail, from the end down, collects the stopped blocks in
     * the order they stopped */
    while (nh > 0) {
        uint32_t b = heap[0];
        const blk_coded *k = &al->blk[b];
        int stop = idx[b] + 1 >= k->npt;
        if (!stop) {
            uint64_t from = layer_from(al, l, b), cur = layer_to(al, l, b), to = k->pt[idx[b] + 1].bytes;
            uint64_t cost = to - cur + entry_growth(al, from, cur, to);
            if (cost <= left) {
                idx[b]++;
                al->fin[b] = k->pt[idx[b]];
                left -= cost;
                added = 1;
            } else {
                stop = 1;
            }
        }
        if (stop) {
            heap[0] = heap[--nh];
            heap[nh] = b;
            nstop++;
        }
        fill_sift(al, idx, heap, nh, 0);
    }
    for (uint32_t s = 0; s < nstop && left > 0; s++) {
        uint32_t b = heap[nstop - 1 - s];
        const blk_coded *k = &al->blk[b];
        if (idx[b] + 1 >= k->npt) continue; /* all its decisions are in */
        uint64_t from = layer_from(al, l, b), cur = layer_to(al, l, b);
        const srs_zt_point *raw = k->raw;
        if (!raw && k->nraw) {
            if (k->nraw > tmp_n) {
                srs_free(ctx, tmp);
                if (!(tmp = srs_malloc(ctx, k->nraw * sizeof *tmp))) {
                    rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for a truncation table");
                    break;
                }
                tmp_n = k->nraw;
            }
            if ((rc = spill_read(ctx, al->spill, k->raw_at, tmp, k->nraw * sizeof *tmp))) break;
            raw = tmp;
        }
        /* the furthest raw point within cur + left, its entry's cost aside */
        size_t lo = 0, hi = k->nraw;
        while (hi - lo > 1) {
            size_t mid = lo + (hi - lo) / 2;
            if (raw[mid].bytes <= cur + left) lo = mid;
            else hi = mid;
        }
        for (size_t j = lo + 1; j-- > 0;) {
            const srs_zt_point *p = &raw[j];
            if (p->bytes <= cur) break;
            uint64_t grow = p->bytes - cur, entry = entry_growth(al, from, cur, p->bytes);
            if (grow + entry > left) continue;
            al->fin[b] = *p;
            left -= grow + entry;
            added = 1;
            break;
        }
    }
    srs_free(ctx, idx);
    srs_free(ctx, heap);
    srs_free(ctx, tmp);
    if (rc) return rc;
    if (!added && al->nlayers == 1 && final_data(al) == 0) al->nlayers = 0;
    uint64_t t = 0;
    for (unsigned i = 0; i < al->nlayers; i++) t += layer_table(al, i);
    if (fixed + t + final_data(al) > budget) { /* cannot happen: the bounds above */
        memset(al->fin, 0, al->nb * sizeof *al->fin);
        t = 0;
        for (unsigned i = 0; i < al->nlayers; i++) t += layer_table(al, i);
    }
    *tables = t;
    return SRS_OK;
}

/* The payload on its way out: through a buffer to the hasher (the
 * checksum the header needs first) or to the sink. */
typedef struct {
    srs_ctx *ctx;
    srs_hasher *hash;    /* NULL: to sink */
    srs_sink sink;
    uint8_t *buf;
    size_t len, cap;
    uint64_t total;
    int rc;
} pay_out;

static void pay_flush(pay_out *w)
{
    if (!w->rc && w->len) {
        if (w->hash) srs_hasher_update(w->hash, w->buf, w->len);
        else w->rc = w->sink.write(w->sink.opaque, w->buf, w->len);
    }
    w->total += w->len;
    w->len = 0;
}

static void pay_put(pay_out *w, const uint8_t *p, size_t n)
{
    while (n && !w->rc) {
        size_t k = w->cap - w->len < n ? w->cap - w->len : n;
        memcpy(w->buf + w->len, p, k);
        w->len += k;
        p += k;
        n -= k;
        if (w->len == w->cap) pay_flush(w);
    }
}

/* The layer tables and chunks (CODER.md §8.2), exactly the size planned
 * (tables plus data), chunks read from the blocks' buffers or their file. */
static void layers_emit(const blk_alloc *al, pay_out *w)
{
    uint8_t v[2 * 10];
    for (unsigned l = 0; l < al->nlayers && !w->rc; l++) {
        uint64_t m = 0;
        for (uint32_t b = 0; b < al->nb; b++) m += layer_to(al, l, b) > layer_from(al, l, b);
        pay_put(w, v, (size_t)(varint_put(v, m) - v));
        long prev = -1;
        for (uint32_t b = 0; b < al->nb; b++) {
            uint64_t from = layer_from(al, l, b), to = layer_to(al, l, b);
            if (to <= from) continue;
            uint8_t *p = v;
            if (m != al->nb) p = varint_put(p, (uint64_t)((long)b - prev - 1));
            p = varint_put(p, to - from);
            pay_put(w, v, (size_t)(p - v));
            prev = b;
        }
        for (uint32_t b = 0; b < al->nb && !w->rc; b++) {
            uint64_t from = layer_from(al, l, b), to = layer_to(al, l, b);
            while (from < to && !w->rc) {
                size_t k = w->cap - w->len < to - from ? w->cap - w->len : (size_t)(to - from);
                if ((w->rc = blk_bytes(w->ctx, al->spill, &al->blk[b], from, w->buf + w->len, k))) break;
                w->len += k;
                from += k;
                if (w->len == w->cap) pay_flush(w);
            }
        }
    }
    pay_flush(w);
}

static int step_of(srs_ctx *ctx, const srs_encode_opts *o, double *q)
{
    if (o->q != 0) {
        if (!(o->q > 0) || !isfinite(o->q)) return srs_fail(ctx, SRS_E_ARG, "quantisation step %g is not positive", o->q);
        *q = o->q;
        return SRS_OK;
    }
    if (o->quant_bits < 1 || o->quant_bits > 52)
        return srs_fail(ctx, SRS_E_ARG, "quantisation bits %u (1..52)", o->quant_bits);
    if (!(o->diag > 0) || !isfinite(o->diag))
        return srs_fail(ctx, SRS_E_ARG, "no quantisation step: the bounding box is empty (give q)");
    *q = ldexp(o->diag, -(int)o->quant_bits);
    return SRS_OK;
}

static void blocks_free(srs_ctx *ctx, blk_coded *blk, uint32_t nb)
{
    for (uint32_t b = 0; blk && b < nb; b++) {
        srs_free(ctx, blk[b].buf);
        srs_free(ctx, blk[b].pt);
        srs_free(ctx, blk[b].slope);
        srs_free(ctx, blk[b].raw);
    }
    srs_free(ctx, blk);
}

/* The block table and the priors (CODER.md §8.2, §8.3); at most
 * SRZ_TABLE_MAX bytes. */
static size_t index_write(const blk_part *bp, const blk_coded *blk, const srs_zt_prior *pr, uint8_t *p)
{
    uint8_t *s = p;
    p = varint_put(p, bp->per);
    for (uint32_t b = 0; b < bp->count; b++) *p++ = (uint8_t)blk[b].planes;
    uint64_t m = 0;
    for (size_t i = 0; i < SRS_ZT_MODELS; i++) m += pr->has[i];
    p = varint_put(p, m);
    size_t prev = 0;
    for (size_t i = 0; i < SRS_ZT_MODELS; i++)
        if (pr->has[i]) {
            p = varint_put(p, i - prev);
            *p++ = pr->v[i];
            prev = i + 1;
        }
    return (size_t)(p - s);
}

/* What a model's first decisions `bits` (n of them) cost from its fresh
 * start, less what they cost from prior v. */
static double prior_gain(uint64_t bits, unsigned n, unsigned v)
{
    srs_rc_model f, g;
    srs_rc_model_init(&f);
    g.p = (uint16_t)(256u * v + 128u);
    g.n = SRS_ZT_PRIOR_WEIGHT;
    double d = 0;
    for (unsigned k = 0; k < n; k++) {
        int bit = (int)((bits >> k) & 1);
        d += srs_rc_model_cost(&f, bit) - srs_rc_model_cost(&g, bit);
    }
    return d;
}

/* The recorded decisions of model i that come before `cut` decisions. */
static unsigned rec_upto(const srs_zt_record *r, size_t i, uint64_t cut)
{
    unsigned k = 0;
    while (k < r->n[i] && r->at[i][k] < cut) k++;
    return k;
}

/*
 * The priors from the first decisions of ns sampled blocks of nb, those
 * before cut[s] decisions (what the stream keeps of the block): each
 * model's probability of a 0 over them, kept where the gain over the nb
 * blocks (the samples' gain scaled) exceeds its table entry. An encoder's
 * choice: the decoder reads whatever priors the table holds.
 */
static int priors_learn(const srs_zt_record *rec, uint32_t ns, uint32_t nb, const uint64_t *cut, srs_zt_prior *pr)
{
    int any = 0;
    memset(pr, 0, sizeof *pr);
    for (size_t i = 0; i < SRS_ZT_MODELS; i++) {
        uint64_t ones = 0, all = 0;
        unsigned use[SRZ_PRIOR_SAMPLE];
        for (uint32_t s = 0; s < ns; s++) {
            use[s] = rec_upto(&rec[s], i, cut[s]);
            all += use[s];
            ones += (uint64_t)__builtin_popcountll(use[s] ? rec[s].bits[i] << (64 - use[s]) : 0);
        }
        if (!all) continue;
        double p0 = ((double)(all - ones) + 0.5) / ((double)all + 1);
        long v = lround(p0 * 256 - 0.5);
        v = v < 0 ? 0 : v > 255 ? 255 : v;
        double gain = 0;
        for (uint32_t s = 0; s < ns; s++) gain += prior_gain(rec[s].bits[i], use[s], (unsigned)v);
        if (gain * nb / ns > SRZ_PRIOR_ENTRY_BITS) {
            pr->has[i] = 1;
            pr->v[i] = (uint8_t)v;
            any = 1;
        }
    }
    return any;
}

typedef struct {
    srz_header h;
    uint64_t min_header; /* the header with no payload: min_bytes */
    uint8_t *base, *index;
    size_t base_len, index_len;
    srs_zt_prior prior;
    blk_part bp;
    blk_coded *blk;
    blk_alloc al;
    blk_spill spill;
    uint32_t sample[SRZ_PRIOR_SAMPLE], ns; /* the blocks the priors are learnt from */
    srs_zt_record *rec;
} enc_state;

static void enc_state_free(srs_ctx *ctx, enc_state *s)
{
    if (s->spill.fd >= 0) close(s->spill.fd);
    srs_free(ctx, s->base);
    srs_free(ctx, s->index);
    blocks_free(ctx, s->blk, s->bp.count);
    srs_free(ctx, s->bp.roots);
    srs_free(ctx, s->al.slopes);
    srs_free(ctx, s->al.cut);
    srs_free(ctx, s->al.fin);
    srs_free(ctx, s->rec);
}

/* Codes every block, its models started from s->prior, and fills the block
 * table; learn: record the first decisions of the sampled blocks. */
static int code_blocks(srs_ctx *ctx, const srs_coefset *cs, const srs_encode_opts *o, enc_state *s, int learn)
{
    if (cs->levels == 0) return SRS_OK;
    srs_zt_tree t;
    int rc = srs_zt_tree_build(ctx, &cs->base, cs->levels, &t);
    if (rc) return rc;
    uint32_t *first = NULL;
    rc = part_choose(ctx, &t, o->block_coefs ? o->block_coefs : SRS_CODEC_BLOCK_COEFS, &s->bp);
    if (!rc && !(first = srs_malloc(ctx, (s->bp.count + 1) * sizeof *first)))
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u blocks", s->bp.count);
    if (!rc && !(s->blk = srs_calloc(ctx, s->bp.count + 1, sizeof *s->blk)))
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u blocks", s->bp.count);
    /* one block learns nothing from priors it must pay for */
    uint32_t nb = s->bp.count;
    s->ns = learn && nb > 1 ? (nb < SRZ_PRIOR_SAMPLE ? nb : SRZ_PRIOR_SAMPLE) : 0;
    if (!rc && s->ns && !(s->rec = srs_malloc(ctx, s->ns * sizeof *s->rec)))
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for the priors of %u blocks", s->ns);
    if (!rc) {
        part_firsts(&s->bp, first);
        for (uint32_t i = 0; i < s->ns; i++) s->sample[i] = (uint32_t)(((uint64_t)2 * i + 1) * nb / (2 * s->ns));
        enc_arg a = {cs,       &t,        &s->bp,   first, s->h.q, s->h.lag, o->max_bytes != 0, s->blk,
                     &s->spill, &s->prior, s->sample, s->ns, s->rec};
        rc = run_blocks(ctx, "encode block", s->bp.count, encode_block, spill_batch, &a, o->scratch);
    }
    srs_free(ctx, first);
    srs_zt_tree_free(ctx, &t);
    if (rc) return rc;
    for (uint32_t b = 0; b < s->bp.count; b++)
        if (s->blk[b].planes > s->h.planes) s->h.planes = s->blk[b].planes;
    if (!(s->index = srs_malloc(ctx, (size_t)SRZ_TABLE_MAX(s->bp.count))))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory");
    s->index_len = index_write(&s->bp, s->blk, &s->prior, s->index);
    s->al.blk = s->blk;
    s->al.nb = s->bp.count;
    s->al.spill = &s->spill;
    if ((rc = slopes_collect(ctx, &s->al))) return rc;
    if (o->max_bytes && !(s->al.fin = srs_calloc(ctx, s->bp.count + 1, sizeof *s->al.fin)))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u blocks", s->bp.count);
    if (!(s->al.cut = srs_malloc(ctx, SRZ_MAX_LAYERS * (size_t)(s->bp.count + 1) * sizeof *s->al.cut)))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the layers of %u blocks", s->bp.count);
    return SRS_OK;
}

/* The final threshold: everything without a budget, else the smallest
 * slope whose stream, layer tables included, fits. *payload gets the
 * payload bytes, the plan is left in s->al. */
static int allocate(srs_ctx *ctx, enc_state *s, uint64_t fixed, uint64_t budget, uint64_t *payload)
{
    blk_alloc *al = &s->al;
    long kf = (long)al->nslopes;
    uint64_t tables = layers_plan(al, kf);
    uint64_t data = bytes_at(al, -INFINITY, NULL);
    if (budget && fixed + tables + data > budget) {
        long lo = -1, hi = (long)al->nslopes; /* lo fits (-1: nothing), hi does not */
        while (hi - lo > 1) {
            long mid = lo + (hi - lo) / 2;
            uint64_t tb = layers_plan(al, mid), d = bytes_at(al, al->slopes[mid], NULL);
            if (fixed + tb + d <= budget) lo = mid;
            else hi = mid;
        }
        kf = lo;
        tables = layers_plan(al, kf);
        int rc = fill_budget(ctx, al, fixed, budget, &tables);
        if (rc) return rc;
        data = final_data(al);
    }
    *payload = tables + data;
    return SRS_OK;
}

/* Payload bytes buffered between writes to the sink. */
#define PAY_BUFFER ((size_t)1 << 20)

static void report_of(const enc_state *s, const srs_coefset *cs, unsigned base_bits, srs_encode_report *rep)
{
    memset(rep, 0, sizeof *rep);
    rep->q = s->h.q;
    rep->planes = s->h.planes;
    rep->header_bytes = s->h.header_bytes;
    rep->base_bytes = s->base_len;
    rep->index_bytes = s->index_len;
    rep->payload_bytes = s->h.payload_bytes;
    rep->total_bytes = s->h.header_bytes + s->base_len + s->h.payload_bytes;
    rep->vertices = srs_level_vertex_count(&cs->base, cs->levels);
    rep->base_bits = base_bits;
    rep->min_bytes = s->min_header + s->base_len;
    rep->blocks = s->bp.count;
    rep->layers = s->al.nlayers;
    rep->split = s->bp.split;
    rep->planes_done = s->h.planes;
    for (uint32_t b = 0; b < s->bp.count; b++) {
        const blk_coded *k = &s->blk[b];
        if (!k->npt) continue;
        const srs_zt_point *p = s->al.nlayers ? layer_point(&s->al, s->al.nlayers - 1, b) : &k->pt[0];
        unsigned done = s->h.planes - k->planes + p->planes_done;
        if (done < rep->planes_done) rep->planes_done = done;
        rep->decisions += p->decisions;
        if (p->decisions != k->pt[k->npt - 1].decisions) rep->truncated = 1;
    }
}

/* A budget below the least stream: what that least stream takes. */
static void floor_report(const enc_state *s, const srs_coefset *cs, unsigned base_bits, srs_encode_report *rep)
{
    memset(rep, 0, sizeof *rep);
    rep->header_bytes = s->h.header_bytes;
    rep->base_bytes = s->base_len;
    rep->index_bytes = s->index_len;
    rep->min_bytes = s->min_header + s->base_len;
    rep->vertices = srs_level_vertex_count(&cs->base, cs->levels);
    rep->base_bits = base_bits;
}

/*
 * Codes the blocks, sizes the header and allocates the budget. *fixed:
 * header and base; *below: the budget is below them (nothing allocated).
 */
static int plan(srs_ctx *ctx, const srs_coefset *cs, const srs_encode_opts *o, enc_state *s, int learn,
                uint64_t *pay_len, uint64_t *fixed, int *below)
{
    int rc = code_blocks(ctx, cs, o, s, learn);
    srz_header *h = &s->h;
    h->levels = cs->levels;
    h->nv = cs->base.nv;
    h->nf = cs->base.nf;
    h->ne = cs->base.ne;
    h->split = s->bp.split;
    h->blocks = s->bp.count;
    h->base_bytes = s->base_len;
    h->index_bytes = s->index_len;
    /* the least header: no payload; the allocation reserves the header of
     * the largest payload the budget leaves (varints grow with it) */
    header_size(h);
    s->min_header = h->header_bytes;
    *fixed = h->header_bytes + s->base_len;
    *pay_len = 0;
    *below = !rc && o->max_bytes && o->max_bytes < *fixed;
    if (rc || *below) return rc;
    if (o->max_bytes) {
        h->payload_bytes = o->max_bytes - *fixed;
        h->layers = SRZ_MAX_LAYERS;
        header_size(h);
    }
    if (s->bp.count && (rc = allocate(ctx, s, h->header_bytes + s->base_len, o->max_bytes, pay_len))) return rc;
    h->layers = s->al.nlayers;
    h->payload_bytes = *pay_len;
    header_size(h);
    return SRS_OK;
}

/* Where block b's data ends in the planned stream. */
static const srs_zt_point *plan_end(const enc_state *s, uint32_t b)
{
    const blk_coded *k = &s->blk[b];
    if (!k->npt) return NULL;
    return s->al.nlayers ? layer_point(&s->al, s->al.nlayers - 1, b) : &k->pt[0];
}

/* The planned stream's distortion (units of q^2, as the truncation points). */
static double plan_dist(const enc_state *s)
{
    double d = 0;
    for (uint32_t b = 0; b < s->bp.count; b++) {
        const srs_zt_point *p = plan_end(s, b);
        if (p) d += p->dist;
    }
    return d;
}

/*
 * Several blocks: the plan without priors tells what of each sampled block
 * the stream keeps; the priors learnt from those decisions are tried, and
 * kept when the stream then has less distortion within the budget (or,
 * without one, fewer bytes). Returns the better plan in *s.
 */
static int plan_priors(srs_ctx *ctx, const srs_coefset *cs, const srs_encode_opts *o, enc_state *s,
                       uint64_t *pay_len)
{
    uint64_t cut[SRZ_PRIOR_SAMPLE];
    for (uint32_t i = 0; i < s->ns; i++) {
        const srs_zt_point *p = plan_end(s, s->sample[i]);
        cut[i] = p ? p->decisions : 0;
    }
    enc_state t;
    memset(&t, 0, sizeof t);
    if (!s->ns || !priors_learn(s->rec, s->ns, s->bp.count, cut, &t.prior)) return SRS_OK;
    /* the second coding spills as the first, in what RAM share the first
     * left: the two together hold no more streams than one */
    t.spill.fd = -1;
    t.spill.ram_max = s->spill.ram_max > s->spill.ram ? s->spill.ram_max - s->spill.ram : 0;
    t.h.q = s->h.q;
    t.h.lag = s->h.lag;
    t.base = s->base;
    t.base_len = s->base_len;
    uint64_t pl, fixed;
    int below;
    int rc = plan(ctx, cs, o, &t, 0, &pl, &fixed, &below);
    int better = !rc && !below &&
                 (o->max_bytes ? plan_dist(&t) < plan_dist(s) : t.h.header_bytes + pl < s->h.header_bytes + *pay_len);
    if (better) {
        s->base = NULL;
        enc_state_free(ctx, s);
        *s = t;
        s->al.spill = &s->spill;
        *pay_len = pl;
    } else {
        t.base = NULL;
        enc_state_free(ctx, &t);
    }
    return rc;
}

int srs_codec_encode(srs_ctx *ctx, const srs_coefset *cs, const srs_encode_opts *o, srs_sink sink,
                     srs_encode_report *rep)
{
    srs_encode_opts def;
    if (!o) { srs_encode_defaults(&def); o = &def; }
    enc_state s;
    memset(&s, 0, sizeof s);
    s.spill.fd = -1;
    /* streams in RAM up to a sixteenth of the budget (tests: none) */
    s.spill.ram_max = ctx->testing.force_spill ? 0 : ctx->limits.mem_budget / 16;
    int rc = step_of(ctx, o, &s.h.q);
    if (rc) return rc;
    if (o->tangent_lag > SRS_ZT_MAX_LAG)
        return srs_fail(ctx, SRS_E_ARG, "tangential lag %u (0..%d)", o->tangent_lag, SRS_ZT_MAX_LAG);
    s.h.lag = o->tangent_lag;
    unsigned base_bits = o->base_bits;
    if ((rc = srs_srz_base_encode(ctx, cs, &base_bits, s.h.q, &s.base, &s.base_len))) return rc;
    uint8_t *hdr = NULL;
    pay_out w = {.ctx = ctx, .sink = sink, .cap = PAY_BUFFER};
    uint64_t pay_len, fixed;
    int below;
    rc = plan(ctx, cs, o, &s, 1, &pay_len, &fixed, &below);
    if (below) {
        if (rep) floor_report(&s, cs, base_bits, rep);
        rc = srs_fail(ctx, SRS_E_ARG, "a budget of %llu bytes is below the header and base mesh (%llu bytes)",
                      (unsigned long long)o->max_bytes, (unsigned long long)fixed);
        enc_state_free(ctx, &s);
        return rc;
    }
    if (!rc) rc = plan_priors(ctx, cs, o, &s, &pay_len);
    srz_header *h = &s.h;
    if (!rc && (!(hdr = srs_malloc(ctx, h->header_bytes)) || !(w.buf = srs_malloc(ctx, w.cap)) ||
                !(w.hash = srs_hasher_create(ctx))))
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for a stream of %llu bytes", (unsigned long long)pay_len);
    /* the header holds the payload's checksum: the payload goes out twice,
     * to the hasher, then after the header to the sink */
    if (!rc) {
        layers_emit(&s.al, &w);
        if (!(rc = w.rc) && w.total != pay_len)
            rc = srs_fail(ctx, SRS_E_GENERIC, "internal: %llu layer bytes, %llu planned",
                          (unsigned long long)w.total, (unsigned long long)pay_len);
    }
    if (!rc) {
        h->base_sum = sum32(s.base, s.base_len);
        h->payload_sum = (uint32_t)srs_hasher_digest(w.hash);
        srs_encode_report r;
        report_of(&s, cs, base_bits, &r);
        h->flags = r.truncated ? SRZ_FLAG_CUT : 0;
        header_write(hdr, h, s.index);
        rc = sink.write(sink.opaque, hdr, h->header_bytes);
        if (!rc) rc = sink.write(sink.opaque, s.base, s.base_len);
        if (!rc) {
            srs_hasher_free(ctx, w.hash);
            w.hash = NULL;
            w.total = 0;
            layers_emit(&s.al, &w);
            rc = w.rc;
        }
        if (!rc && rep) *rep = r;
    }
    srs_hasher_free(ctx, w.hash);
    srs_free(ctx, w.buf);
    srs_free(ctx, hdr);
    enc_state_free(ctx, &s);
    return rc;
}

/* ---- decoding -------------------------------------------------------------- */

typedef struct {
    srz_header h;
    blk_part bp;
    uint32_t *first;
    uint8_t *planes;    /* per block */
    uint64_t *at, *got; /* per block: its bytes in `data`, how many */
    uint8_t *data;
    uint8_t *need;      /* per block, with a box: read it (NULL: every block) */
    srs_zt_prior prior;
    uint64_t read;      /* layer stream bytes looked at: tables and chunks read */
} dec_state;

static void dec_state_free(srs_ctx *ctx, dec_state *s)
{
    srs_free(ctx, s->bp.roots);
    srs_free(ctx, s->first);
    srs_free(ctx, s->planes);
    srs_free(ctx, s->at);
    srs_free(ctx, s->got);
    srs_free(ctx, s->data);
    srs_free(ctx, s->need);
}

/* Parses the block table and the priors against the header and the tree. */
static int index_read(srs_ctx *ctx, const uint8_t *p, size_t n, const srs_zt_tree *t, dec_state *s)
{
    uint32_t nb = s->h.blocks;
    s->bp.split = s->h.split;
    s->bp.count = nb;
    s->bp.roots = srs_malloc(ctx, (size_t)nb * sizeof *s->bp.roots + 1);
    s->first = srs_malloc(ctx, (size_t)nb * sizeof *s->first + 1);
    s->planes = srs_malloc(ctx, (size_t)nb + 1);
    s->at = srs_calloc(ctx, (size_t)nb + 1, sizeof *s->at);
    s->got = srs_calloc(ctx, (size_t)nb + 1, sizeof *s->got);
    if (!s->bp.roots || !s->first || !s->planes || !s->at || !s->got)
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u blocks", nb);
    size_t at = 0;
    uint64_t per, m;
    if (varint_get(p, n, &at, &per) != 1 || per > UINT32_MAX)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz block table: malformed trees per block");
    s->bp.per = (uint32_t)per;
    if (part_fill(&s->bp, t))
        return srs_fail(ctx, SRS_E_FORMAT, ".srz block table: %u blocks of %llu trees do not cover level %u",
                        nb, (unsigned long long)per, s->h.split);
    if (n - at < nb) return srs_fail(ctx, SRS_E_FORMAT, ".srz block table: it ends before its bit planes");
    for (uint32_t b = 0; b < nb; b++) {
        s->planes[b] = p[at++];
        if (s->planes[b] > s->h.planes)
            return srs_fail(ctx, SRS_E_FORMAT, ".srz block table: block %u has %u bit planes (at most %u)", b,
                            s->planes[b], s->h.planes);
    }
    if (varint_get(p, n, &at, &m) != 1 || m > SRS_ZT_MODELS)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz priors: malformed count");
    memset(&s->prior, 0, sizeof s->prior);
    uint64_t next = 0;
    for (uint64_t i = 0; i < m; i++) {
        uint64_t gap;
        if (varint_get(p, n, &at, &gap) != 1 || gap >= SRS_ZT_MODELS - next || at >= n)
            return srs_fail(ctx, SRS_E_FORMAT, ".srz priors: entry %llu is malformed or out of order",
                            (unsigned long long)i);
        next += gap;
        s->prior.has[next] = 1;
        s->prior.v[next] = p[at++];
        next++;
    }
    if (at != n) return srs_fail(ctx, SRS_E_FORMAT, ".srz block table: %zu bytes after the priors", n - at);
    part_firsts(&s->bp, s->first);
    return SRS_OK;
}

/*
 * Walks the layers present in p[0..n) (n <= the announced payload): each
 * block's chunks, in layer order, gathered into s->data (the first pass
 * counts, the second copies). A layer table or chunk that goes beyond the
 * announced payload, or names a block twice or out of order, is
 * SRS_E_FORMAT; the input ending early is a prefix, and a complete payload
 * must hold exactly the announced layers.
 */
static int layers_read(srs_ctx *ctx, const uint8_t *p, size_t n, dec_state *s)
{
    const uint64_t total = s->h.payload_bytes;
    uint32_t nb = s->h.blocks;
    uint32_t *eb = srs_malloc(ctx, (size_t)nb * sizeof *eb);
    uint64_t *el = srs_malloc(ctx, (size_t)nb * sizeof *el);
    int rc = SRS_OK;
    if (!eb || !el || !(s->data = srs_malloc(ctx, n + 1))) {
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %zu bytes of %u blocks", n, nb);
        goto done;
    }
    for (int pass = 0; pass < 2; pass++) {
        uint64_t at = 0;
        unsigned l;
        if (pass) { /* the blocks' bytes one after the other */
            uint64_t o = 0;
            for (uint32_t b = 0; b < nb; b++) { s->at[b] = o; o += s->got[b]; s->got[b] = 0; }
        }
        for (l = 0; l < s->h.layers && at < n; l++) {
            size_t q = (size_t)at;
            uint64_t m, gap = 0, len, data = 0;
            int r = varint_get(p, n, &q, &m), cut = r == 0;
            if (r < 0 || (r > 0 && (m == 0 || m > nb))) goto bad;
            uint64_t next = 0; /* the first block the next entry may name */
            for (uint64_t i = 0; !cut && i < m; i++) {
                if (m != nb && (r = varint_get(p, n, &q, &gap)) <= 0) { if (r < 0) goto bad; cut = 1; break; }
                if ((r = varint_get(p, n, &q, &len)) <= 0) { if (r < 0) goto bad; cut = 1; break; }
                if (gap >= nb - next || len == 0 || len > total) goto bad;
                eb[i] = (uint32_t)(next + gap);
                el[i] = len;
                next += gap + 1;
                if ((data += len) > total) goto bad;
            }
            if (pass) s->read += q - at;
            if (cut) break; /* the input ends inside this table */
            if (q > total || data > total - q) goto bad;
            uint64_t dat = q;
            for (uint64_t i = 0; i < m; i++) {
                uint64_t have = dat < n ? (n - dat < el[i] ? n - dat : el[i]) : 0;
                if (s->need && !s->need[eb[i]]) have = 0; /* skipped, never read */
                if (pass) memcpy(s->data + s->at[eb[i]] + s->got[eb[i]], p + dat, (size_t)have);
                if (pass) s->read += have;
                if (pass) srs_rss_touch(ctx, 2 * have); /* the mapped input and a spilled copy */
                s->got[eb[i]] += have;
                dat += el[i];
            }
            at = dat;
        }
        if (n == total && (at != total || l != s->h.layers)) {
            rc = srs_fail(ctx, SRS_E_FORMAT, ".srz: the coefficient stream holds %u of %u layers in %llu of %llu bytes",
                          l, s->h.layers, (unsigned long long)(at < total ? at : total), (unsigned long long)total);
            goto done;
        }
    }
    goto done;
bad:
    rc = srs_fail(ctx, SRS_E_FORMAT, ".srz: a malformed layer table or one beyond the coefficient stream");
done:
    srs_free(ctx, eb);
    srs_free(ctx, el);
    return rc;
}

typedef struct {
    const srs_zt_tree *t;
    dec_state *s;
    srs_coefset *cs;
    srs_zt_stats *st; /* per block */
} dec_arg;

static int decode_block(srs_ctx *ctx, const void *arg, uint32_t b)
{
    const dec_arg *a = arg;
    dec_state *s = a->s;
    srs_zt_stats *st = &a->st[b];
    memset(st, 0, sizeof *st);
    st->complete = 1;
    if (!s->planes[b] || (s->need && !s->need[b])) return SRS_OK; /* zero: the set was cleared */
    unsigned j0, jl;
    uint32_t r0;
    part_block(&s->bp, a->t, b, s->first, &j0, &jl, &r0);
    srs_zt_tree t;
    int rc = srs_zt_subtree(ctx, a->t, j0, r0, r0 + s->bp.roots[b], jl, &t);
    if (rc) return rc;
    double *out = srs_malloc(ctx, 3 * (size_t)t.count * sizeof *out);
    if (!out) rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u coefficients", t.count);
    srs_rc_dec d;
    srs_rc_dec_init(&d, s->data + s->at[b], (size_t)s->got[b]);
    if (!rc) rc = srs_zt_decode_with(ctx, &t, s->planes[b], s->h.lag, &s->prior, &d, out, st);
    for (uint32_t i = 0; !rc && i < t.count; i++) {
        double *c = a->cs->coef[t.level[i]] + 3 * (size_t)t.record[i];
        for (int k = 0; k < 3; k++) c[k] = out[3 * (size_t)i + k] * s->h.q;
        if ((i & (SRS_RSS_STRIDE - 1)) == 0) srs_rss_touch(ctx, SRS_RSS_STRIDE * 3 * sizeof(double));
    }
    srs_rss_touch(ctx, (uint64_t)t.levels * SRS_RSS_PROBE + (uint64_t)s->got[b]);
    srs_free(ctx, out);
    srs_zt_tree_free(ctx, &t);
    return rc;
}

/*
 * s->need for box (CODER.md §8.5): a block is read when one of its nodes
 * is needed. A block's nodes are one run per level: its roots, then the
 * children of a run, which are a run.
 */
static int blocks_needed(srs_ctx *ctx, const srs_zt_tree *t, const double *box, const srs_basemesh *m,
                         dec_state *s, srs_decode_report *rep)
{
    uint8_t *sel = srs_malloc(ctx, (size_t)m->nf + 1), *node = srs_malloc(ctx, (size_t)t->count + 1);
    int rc = SRS_OK;
    if (!sel || !node || !(s->need = srs_calloc(ctx, (size_t)s->bp.count + 1, 1))) {
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for a region of %u base faces", m->nf);
        goto done;
    }
    rep->region_faces = srs_region_select(m, t->levels, box, box + 3, sel);
    if ((rc = srs_region_nodes(ctx, m, t, sel, node))) goto done;
    for (uint32_t b = 0; b < s->bp.count; b++) {
        unsigned j0, jl;
        uint32_t a;
        part_block(&s->bp, t, b, s->first, &j0, &jl, &a);
        uint32_t e = a + s->bp.roots[b];
        for (unsigned j = j0; j <= jl && !s->need[b]; j++) {
            for (uint32_t i = a; i < e; i++)
                if (node[i]) { s->need[b] = 1; break; }
            if (j < jl) { uint32_t na = t->first_child[a], ne = t->first_child[e]; a = na; e = ne; }
        }
    }
done:
    srs_free(ctx, sel);
    srs_free(ctx, node);
    return rc;
}

static int decode_blocks(srs_ctx *ctx, const uint8_t *table, const uint8_t *p, size_t avail, const double *box,
                         const srs_allocator *scratch, dec_state *s, srs_coefset *out, srs_decode_report *rep)
{
    srs_zt_tree t;
    int rc = srs_zt_tree_build(ctx, &out->base, out->levels, &t);
    if (rc) return rc;
    srs_zt_stats *st = NULL;
    rc = index_read(ctx, table, (size_t)s->h.index_bytes, &t, s);
    if (!rc && box) rc = blocks_needed(ctx, &t, box, &out->base, s, rep);
    if (!rc) rc = layers_read(ctx, p, avail, s);
    if (!rc && !(st = srs_calloc(ctx, s->h.blocks + 1, sizeof *st)))
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u blocks", s->h.blocks);
    if (!rc) {
        dec_arg a = {&t, s, out, st};
        rc = run_blocks(ctx, "decode block", s->h.blocks, decode_block, NULL, &a, scratch);
    }
    if (!rc) {
        rep->planes_done = s->h.planes;
        for (uint32_t b = 0; b < s->h.blocks; b++) {
            if (s->need && !s->need[b]) continue; /* not read: no planes to speak of */
            unsigned done = s->h.planes - s->planes[b] + st[b].planes_done;
            if (done < rep->planes_done) rep->planes_done = done;
            rep->decisions += st[b].decisions;
            if (!st[b].complete) rep->complete = 0;
            rep->blocks_read++;
        }
    }
    srs_free(ctx, st);
    srs_zt_tree_free(ctx, &t);
    return rc;
}

static int decode_body(srs_ctx *ctx, const uint8_t *d, size_t len, const double *box,
                       const srs_allocator *scratch, srz_header *h, srs_coefset *out, srs_decode_report *rep)
{
    int rc = header_read(ctx, d, len, h);
    if (rc) return rc;
    size_t at = h->header_bytes;
    if (h->base_bytes > len - at)
        return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside the base mesh (%zu of %llu bytes)",
                        len - at, (unsigned long long)h->base_bytes);
    if (sum32(d + at, (size_t)h->base_bytes) != h->base_sum)
        return srs_fail(ctx, SRS_E_CHECKSUM, ".srz base mesh checksum mismatch (damaged base mesh)");
    srs_basemesh base;
    srs_coefset params;
    memset(&params, 0, sizeof params);
    params.levels = h->levels;
    if ((rc = srs_srz_base_decode(ctx, d + at, (size_t)h->base_bytes, h->nv, h->nf, &params, &base))) return rc;
    rc = srs_coefset_init(ctx, base.nv, base.nf, base.fv, base.pos, h->levels, out);
    srs_basemesh_free(ctx, &base);
    if (rc) return rc;
    memcpy(out->nparams, params.nparams, sizeof out->nparams);
    memcpy(out->params, params.params, sizeof out->params);
    if (out->base.ne != h->ne)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header says %u base edges, the base mesh has %u", h->ne,
                        out->base.ne);
    at += (size_t)h->base_bytes;
    size_t avail = len - at;
    if (avail > h->payload_bytes)
        return srs_fail(ctx, SRS_E_FORMAT, "%llu unexpected bytes after the coefficient stream",
                        (unsigned long long)(avail - h->payload_bytes));
    if (!box && avail == h->payload_bytes && sum32(d + at, avail) != h->payload_sum)
        return srs_fail(ctx, SRS_E_CHECKSUM, "the coefficient stream is damaged (checksum mismatch); "
                                             "a shorter prefix (--bytes) decodes without this check");
    rep->complete = 1;
    dec_state s;
    memset(&s, 0, sizeof s);
    s.h = *h;
    if (h->blocks) rc = decode_blocks(ctx, d + h->index_at, d + at, avail, box, scratch, &s, out, rep);
    rep->bytes_read = at + (box ? s.read : avail);
    dec_state_free(ctx, &s);
    rep->q = h->q;
    rep->levels = h->levels;
    rep->planes = h->planes;
    rep->prefix = avail < h->payload_bytes;
    rep->header_bytes = h->header_bytes;
    rep->base_bytes = h->base_bytes;
    rep->index_bytes = h->index_bytes;
    rep->payload_bytes = h->payload_bytes;
    rep->payload_used = avail;
    rep->blocks = h->blocks;
    rep->layers = h->layers;
    rep->tangent_lag = h->lag;
    return rc;
}

int srs_codec_decode(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                     srs_coefset *out, srs_decode_report *rep)
{
    memset(out, 0, sizeof *out);
    srs_decode_report r;
    memset(&r, 0, sizeof r);
    if (o && o->max_bytes && o->max_bytes < len) len = (size_t)o->max_bytes;
    srz_header h;
    int rc = decode_body(ctx, data, len, o ? o->box : NULL, o ? o->scratch : NULL, &h, out, &r);
    if (rc) srs_coefset_free(ctx, out);
    if (rep) *rep = r;
    return rc;
}
