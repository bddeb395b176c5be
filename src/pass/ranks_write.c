/*
 * ranks_write.c -- every process writes its part of one container (see
 * ranks_write.h; the protocol is container_pwrite.h's). Per level: the
 * leading records of a block that starts on an earlier process go there;
 * each process encodes its blocks; one reduction of the part sizes gives
 * every offset; each part is written; the section checksum travels through
 * the processes in rank order; rank 0 gathers the block indices and writes
 * the section header and index. A local failure is carried to the next
 * agreement without skipping a message another process waits for.
 */
#include "pass/ranks_write.h"

#include "container/container_fmt.h"

#include <string.h>

#define DW_CHUNK 4096 /* records per message and per put */

typedef struct {
    srs_ctx *ctx;
    const srs_pwplan *plan;
    srs_pwpart *part;
    srs_psink sink;
    const srs_ranks_records *src;
    double *buf; /* DW_CHUNK records */
    int rank, size;
    uint64_t total[SRS_MAX_LEVELS + 2];
} dwrite;

/* k records from the source into the part */
static void put_own(dwrite *s, uint64_t k, int *loc)
{
    while (k) {
        size_t n = k < DW_CHUNK ? (size_t)k : DW_CHUNK;
        if (!*loc) *loc = s->src->next(s->src->opaque, s->buf, n);
        if (!*loc) *loc = srs_pwpart_put(s->part, s->buf, n);
        k -= n;
    }
}

/* The head (records of a block that starts on an earlier process) goes to
 * its encoder in DW_CHUNK messages; zeros if the source failed. */
static int send_head(dwrite *s, const srs_pw_range *rg, int *loc)
{
    for (uint64_t k = rg->head; k;) {
        size_t n = k < DW_CHUNK ? (size_t)k : DW_CHUNK;
        if (!*loc) *loc = s->src->next(s->src->opaque, s->buf, n);
        if (*loc) memset(s->buf, 0, n * 24);
        int io = srs_ranks_send(s->ctx, s->buf, n * 24, (int)rg->head_to);
        if (io) return io;
        k -= n;
    }
    return SRS_OK;
}

static int recv_tails(dwrite *s, unsigned l, const srs_pw_range *rg, int *loc)
{
    for (unsigned t = rg->tail_from; t < rg->tail_from + rg->tail_ranks; t++) {
        srs_pw_range rt;
        int rc = srs_pwplan_range(s->plan, l, t, &rt);
        if (rc) return rc;
        for (uint64_t k = rt.head; k;) {
            size_t n = k < DW_CHUNK ? (size_t)k : DW_CHUNK;
            int io = srs_ranks_recv(s->ctx, s->buf, n * 24, (int)t);
            if (io) return io;
            if (!*loc) *loc = srs_pwpart_put(s->part, s->buf, n);
            k -= n;
        }
    }
    return SRS_OK;
}

/* Encodes level l; the part's offset and the level's total. */
static int encode_level(dwrite *s, unsigned l, int *loc, uint64_t *offset)
{
    srs_pw_range rg;
    int rc = srs_pwplan_range(s->plan, l, (unsigned)s->rank, &rg);
    if (rc) return rc; /* the same on every process */
    if (!*loc) *loc = s->src->begin(s->src->opaque, l);
    if ((rc = send_head(s, &rg, loc))) return rc;
    if (!*loc) *loc = srs_pwpart_level_begin(s->part, l);
    put_own(s, rg.count - rg.head, loc);
    if ((rc = recv_tails(s, l, &rg, loc))) return rc;
    if (!*loc) *loc = srs_pwpart_level_end(s->part);
    uint64_t *sz = srs_calloc(s->ctx, (size_t)s->size, sizeof *sz);
    if (!sz && !*loc) *loc = SRS_E_NOMEM;
    if (sz && !*loc) sz[s->rank] = srs_pwpart_bytes(s->part, l);
    rc = srs_ranks_sum_u64(s->ctx, sz, sz ? (size_t)s->size : 0, *loc);
    uint64_t prefix = 0;
    for (int r = 0; !rc && r < s->size; r++) {
        if (r < s->rank) prefix += sz[r];
        s->total[l] += sz[r];
    }
    srs_free(s->ctx, sz);
    uint64_t sec = 0;
    if (!rc) rc = srs_pwplan_level_offset(s->plan, l, s->total, &sec);
    *offset = sec + SRSF_SECTION_HDR + prefix;
    return rc;
}

/* The section checksum, continued by each process in rank order; rank 0
 * ends with the final state. */
static int hash_chain(dwrite *s, unsigned l, uint8_t st[SRS_HASHER_STATE_BYTES], int *loc)
{
    int rc = SRS_OK;
    memset(st, 0, SRS_HASHER_STATE_BYTES);
    if (s->rank == 0 && !*loc) *loc = srs_pwplan_hash_start(s->plan, l, st);
    if (s->rank > 0) rc = srs_ranks_recv(s->ctx, st, SRS_HASHER_STATE_BYTES, s->rank - 1);
    if (!rc && !*loc) *loc = srs_pwpart_hash(s->part, l, st);
    if (!rc && s->rank + 1 < s->size) rc = srs_ranks_send(s->ctx, st, SRS_HASHER_STATE_BYTES, s->rank + 1);
    if (!rc && s->rank > 0 && s->rank + 1 == s->size) rc = srs_ranks_send(s->ctx, st, SRS_HASHER_STATE_BYTES, 0);
    if (!rc && s->rank == 0 && s->size > 1)
        rc = srs_ranks_recv(s->ctx, st, SRS_HASHER_STATE_BYTES, s->size - 1);
    return rc;
}

/* One level section: encode, place, write, checksum, index (to rank 0). */
static int write_section(dwrite *s, srs_writer *w, unsigned l)
{
    int loc = SRS_OK;
    uint64_t off;
    int rc = encode_level(s, l, &loc, &off);
    if (rc) return rc;
    loc = srs_pwpart_place(s->part, l, off);
    if (!loc) loc = srs_pwpart_write(s->part, l, s->sink);
    uint8_t st[SRS_HASHER_STATE_BYTES];
    if ((rc = hash_chain(s, l, st, &loc))) return rc;
    const uint8_t *e = NULL;
    uint64_t n = 0, B = srs_pwplan_blocks(s->plan, l);
    if (!loc) loc = srs_pwpart_index(s->part, l, &e, &n);
    uint8_t *index = NULL;
    if (!loc && s->rank == 0) {
        index = srs_malloc(s->ctx, (size_t)B * SRSF_INDEX_ENTRY + 1);
        if (!index) loc = SRS_E_NOMEM;
        else memcpy(index, e, (size_t)n * SRSF_INDEX_ENTRY);
    }
    size_t got = 0;
    void *gbuf = s->rank == 0 ? (void *)index : (void *)e;
    rc = srs_ranks_gather_root(s->ctx, gbuf, (size_t)n * SRSF_INDEX_ENTRY,
                              (size_t)B * SRSF_INDEX_ENTRY, &got, loc);
    if (!rc && w) rc = srs_writer_level_parts(w, l, index, got / SRSF_INDEX_ENTRY, st);
    srs_free(s->ctx, index);
    srs_pwpart_release(s->part, l);
    return rc;
}

int srs_ranks_write(srs_ctx *ctx, srs_psink sink, const srs_container_desc *d,
                   const srs_basemesh *base, const srs_ranks_records *src, srs_ranks_tail tail,
                   void *tail_opaque, int rc)
{
    dwrite s;
    memset(&s, 0, sizeof s);
    s.ctx = ctx, s.sink = sink, s.src = src;
    s.rank = srs_ranks_rank(ctx), s.size = srs_ranks_size(ctx);
    srs_pwplan *plan = NULL;
    srs_writer *w = NULL;
    uint32_t *bounds = srs_calloc(ctx, (size_t)s.size + 1, sizeof *bounds);
    s.buf = srs_malloc(ctx, DW_CHUNK * 24);
    if (!rc && (!bounds || !s.buf)) rc = SRS_E_NOMEM;
    for (int r = 0; !rc && r <= s.size; r++) bounds[r] = srs_ranks_first(ctx, base->nf, r);
    if (!rc) rc = srs_pwplan_create(ctx, d, base, 0, bounds, (unsigned)s.size, &plan);
    s.plan = plan;
    if (!rc) rc = srs_pwpart_create(ctx, plan, (unsigned)s.rank, &s.part);
    if (!rc && s.rank == 0) rc = srs_writer_open_parts(ctx, sink, plan, &w);
    rc = srs_ranks_agree(ctx, rc);
    for (unsigned l = 1; l <= d->levels && !rc; l++) rc = write_section(&s, w, l);
    if (!rc && w) rc = tail(tail_opaque, w);
    if (!rc && w) rc = srs_writer_finish(w);
    srs_writer_free(w);
    srs_pwpart_free(s.part);
    srs_pwplan_free(plan);
    srs_free(ctx, bounds);
    srs_free(ctx, s.buf);
    return srs_ranks_agree(ctx, rc);
}
