/*
 * container_pwrite.c -- the plan and the parts of a container written by
 * several writers at precomputed offsets (container_pwrite.h). The blocks
 * come from the sequential writer's encoder (container_block.c); what is
 * added here is who encodes which block and where its bytes go.
 *
 * Block ownership: block j belongs to the rank that owns its first record
 * s_j; blocks that start at R_l (empty ones at the end of the level) belong
 * to the last rank with records. Ranges and blocks being in file order, a
 * rank's blocks are consecutive and precede the next rank's.
 */
#include "container/container_pwrite.h"
#include "container/container_block.h"

#include <errno.h>
#include <string.h>
#include <unistd.h>

struct srs_pwplan {
    srs_ctx *ctx;
    srs_container_desc desc;
    const srs_basemesh *mesh;
    uint64_t block_bytes;
    unsigned nparts;
    uint32_t *bounds; /* nparts + 1 face indices */
    uint64_t base_end; /* where level section 1 starts */
    srsf_blocking blk[SRS_CONTAINER_MAX_LEVELS + 1];
    uint8_t start[SRS_CONTAINER_MAX_LEVELS + 1][SRS_HASHER_STATE_BYTES]; /* after each header */
};

int srs_fd_psink_write(void *opaque, const void *buf, size_t len, uint64_t offset)
{
    srs_fd_psink *s = opaque;
    int e = srs_io_write_full(s->fd, buf, len, offset);
    if (e)
        return srs_fail(s->ctx, SRS_E_IO, "write at offset %llu failed: %s", (unsigned long long)offset,
                        e > 0 ? strerror(e) : "no progress");
    return SRS_OK;
}

/* ---- the plan ------------------------------------------------------------ */

static int plan_bounds(srs_ctx *ctx, const srs_basemesh *m, const uint32_t *b, unsigned n)
{
    if (!b || n < 1) return srs_fail(ctx, SRS_E_ARG, "pwrite plan: no face bounds or no parts");
    if (b[0] != 0 || b[n] != m->nf)
        return srs_fail(ctx, SRS_E_ARG, "pwrite plan: face bounds go from %u to %u, not 0 to %u",
                        b[0], b[n], m->nf);
    for (unsigned r = 0; r < n; r++)
        if (b[r + 1] < b[r])
            return srs_fail(ctx, SRS_E_ARG, "pwrite plan: face bound %u (%u) is below bound %u (%u)",
                            r + 1, b[r + 1], r, b[r]);
    return SRS_OK;
}

/* The header of every level and the hash state after it: computed once so
 * that the plan stays read-only. */
static int plan_levels(srs_pwplan *p)
{
    srs_hasher *h = srs_hasher_create(p->ctx);
    if (!h) return SRS_E_NOMEM;
    int rc = SRS_OK;
    for (unsigned l = 1; !rc && l <= p->desc.levels; l++) {
        rc = srs_level_blocking(p->ctx, p->mesh, &p->desc, l, p->block_bytes, &p->blk[l]);
        if (rc) break;
        uint8_t hdr[SRSF_SECTION_HDR];
        srs_level_header(p->mesh, &p->desc, l, &p->blk[l], hdr);
        srs_hasher_reset(h);
        srs_hasher_update(h, hdr, sizeof hdr);
        srs_hasher_save(h, p->start[l]);
    }
    srs_hasher_free(p->ctx, h);
    return rc;
}

int srs_pwplan_create(srs_ctx *ctx, const srs_container_desc *desc, const srs_basemesh *base,
                      uint64_t block_bytes, const uint32_t *face_bounds, unsigned nparts,
                      srs_pwplan **out)
{
    *out = NULL;
    uint64_t vertices;
    int rc = srs_container_check_desc(ctx, desc, base, &vertices);
    if (!rc) rc = plan_bounds(ctx, base, face_bounds, nparts);
    if (rc) return rc;
    srs_pwplan *p = srs_calloc(ctx, 1, sizeof *p);
    if (!p) return SRS_E_NOMEM;
    p->ctx = ctx;
    p->desc = *desc;
    p->mesh = base;
    p->block_bytes = block_bytes ? block_bytes : SRS_BLOCK_BYTES_DEFAULT;
    p->nparts = nparts;
    p->base_end = SRSF_HEADER_BYTES + srsf_base_section_bytes(base->nv, base->nf);
    p->bounds = srs_malloc(ctx, ((size_t)nparts + 1) * sizeof *p->bounds);
    rc = p->bounds ? plan_levels(p) : SRS_E_NOMEM;
    if (rc) {
        srs_pwplan_free(p);
        return rc;
    }
    memcpy(p->bounds, face_bounds, ((size_t)nparts + 1) * sizeof *p->bounds);
    *out = p;
    return SRS_OK;
}

void srs_pwplan_free(srs_pwplan *p)
{
    if (!p) return;
    srs_free(p->ctx, p->bounds);
    srs_free(p->ctx, p);
}

const srs_container_desc *srs_pwplan_desc(const srs_pwplan *p) { return &p->desc; }
const srs_basemesh *srs_pwplan_mesh(const srs_pwplan *p) { return p->mesh; }
uint64_t srs_pwplan_block_bytes(const srs_pwplan *p) { return p->block_bytes; }
unsigned srs_pwplan_parts(const srs_pwplan *p) { return p->nparts; }

uint64_t srs_pwplan_blocks(const srs_pwplan *p, unsigned l)
{
    return l >= 1 && l <= p->desc.levels ? p->blk[l].blocks : 0;
}

/* first record of rank q at level l */
static uint64_t rank_start(const srs_pwplan *p, unsigned l, unsigned q)
{
    return srs_patch_level_start(p->mesh, l, p->bounds[q]);
}

/* The rank that owns record x < R_l: the last one starting at or before x
 * (ranks before it that start there too are empty). */
static unsigned rank_of(const srs_pwplan *p, unsigned l, uint64_t x)
{
    unsigned lo = 0, hi = p->nparts - 1;
    while (lo < hi) {
        unsigned mid = lo + (hi - lo + 1) / 2;
        if (rank_start(p, l, mid) <= x) lo = mid;
        else hi = mid - 1;
    }
    return lo;
}

/* The first block of level l whose first record is >= x (x <= R_l): in the
 * first group that ends at or after x, the first piece reaching x. */
static uint64_t block_from(const srs_pwplan *p, unsigned l, uint64_t x)
{
    const srsf_blocking *b = &p->blk[l];
    const srs_basemesh *m = p->mesh;
    uint64_t lo = 0, hi = b->groups - 1;
    while (lo < hi) {
        uint64_t mid = lo + (hi - lo) / 2;
        uint64_t f1 = (mid + 1) * b->F < m->nf ? (mid + 1) * b->F : m->nf;
        if (srs_patch_level_start(m, l, (uint32_t)f1) >= x) hi = mid;
        else lo = mid + 1;
    }
    uint64_t d = x - srs_patch_level_start(m, l, (uint32_t)(lo * b->F));
    return lo * b->P + d / b->C + (d % b->C != 0);
}

int srs_pwplan_range(const srs_pwplan *p, unsigned l, unsigned rank, srs_pw_range *out)
{
    memset(out, 0, sizeof *out);
    if (l < 1 || l > p->desc.levels || rank >= p->nparts)
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite plan: no level %u of rank %u (%u levels, %u ranks)",
                        l, rank, p->desc.levels, p->nparts);
    const srsf_blocking *b = &p->blk[l];
    uint64_t R = srs_level_new_count(p->mesh, l);
    uint64_t first = rank_start(p, l, rank), end = rank_start(p, l, rank + 1);
    out->first = first;
    out->count = end - first;
    out->enc_first = first;
    out->block_first = first < R ? block_from(p, l, first) : b->blocks;
    out->tail_from = rank + 1;
    if (first == end) return SRS_OK;
    uint64_t lo = out->block_first, hi = end < R ? block_from(p, l, end) : b->blocks;
    uint64_t s_lo = srsf_block_start(p->mesh, l, b, lo), s_hi = srsf_block_start(p->mesh, l, b, hi);
    out->head = (s_lo < end ? s_lo : end) - first;
    if (out->head) out->head_to = rank_of(p, l, srsf_block_start(p->mesh, l, b, lo - 1));
    out->block_count = hi - lo;
    out->enc_first = first + out->head;
    if (hi > lo) out->enc_count = s_hi - s_lo;
    /* its last block runs into the following ranks */
    if (hi > lo && s_hi > end) out->tail_ranks = rank_of(p, l, s_hi - 1) - rank;
    return SRS_OK;
}

int srs_pwplan_level_offset(const srs_pwplan *p, unsigned l, const uint64_t *total,
                            uint64_t *offset)
{
    *offset = 0;
    if (l < 1 || l > p->desc.levels + 1 || (l > 1 && !total))
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite plan: no offset of level %u (%u levels)", l,
                        p->desc.levels);
    uint64_t off = p->base_end;
    for (unsigned k = 1; k < l; k++) {
        uint64_t sec = SRSF_SECTION_HDR + p->blk[k].blocks * SRSF_INDEX_ENTRY;
        if (total[k] % 8 || total[k] > UINT64_MAX - sec || off > UINT64_MAX - sec - total[k])
            return srs_fail(p->ctx, SRS_E_ARG, "pwrite plan: level %u total %llu is not a part size",
                            k, (unsigned long long)total[k]);
        off += sec + total[k];
    }
    *offset = off;
    return SRS_OK;
}

int srs_pwplan_hash_start(const srs_pwplan *p, unsigned l, uint8_t state[SRS_HASHER_STATE_BYTES])
{
    if (l < 1 || l > p->desc.levels)
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite plan: no level %u (%u levels)", l,
                        p->desc.levels);
    memcpy(state, p->start[l], SRS_HASHER_STATE_BYTES);
    return SRS_OK;
}

/* ---- a part -------------------------------------------------------------- */

enum { PW_NONE, PW_ENCODING, PW_ENCODED, PW_PLACED };

typedef struct {
    int state, released;
    uint8_t *data; /* the part's bytes: blocks with their headers and padding */
    size_t len, cap;
    uint8_t *index; /* offsets relative to the part until placed */
    uint64_t j0, nblocks;
    uint64_t offset;
} pw_level;

struct srs_pwpart {
    srs_ctx *ctx;
    const srs_pwplan *plan;
    unsigned rank;
    srs_blocker bk;
    srs_hasher *hash;
    unsigned cur; /* level being encoded, 0 = none */
    pw_level lv[SRS_CONTAINER_MAX_LEVELS + 1];
};

int srs_pwpart_create(srs_ctx *ctx, const srs_pwplan *plan, unsigned rank, srs_pwpart **out)
{
    *out = NULL;
    if (!plan || rank >= plan->nparts)
        return srs_fail(ctx, SRS_E_ARG, "pwrite part: rank %u of %u", rank, plan ? plan->nparts : 0);
    srs_pwpart *p = srs_calloc(ctx, 1, sizeof *p);
    if (!p) return SRS_E_NOMEM;
    p->ctx = ctx;
    p->plan = plan;
    p->rank = rank;
    p->hash = srs_hasher_create(ctx);
    int rc = p->hash ? srs_blocker_init(&p->bk, ctx, plan->mesh, plan->desc.scalar,
                                        plan->desc.zstd_level)
                     : SRS_E_NOMEM;
    if (rc) {
        srs_pwpart_free(p);
        return rc;
    }
    *out = p;
    return SRS_OK;
}

void srs_pwpart_free(srs_pwpart *p)
{
    if (!p) return;
    for (unsigned l = 0; l <= SRS_CONTAINER_MAX_LEVELS; l++) {
        srs_free(p->ctx, p->lv[l].data);
        srs_free(p->ctx, p->lv[l].index);
    }
    srs_blocker_free(&p->bk);
    srs_hasher_free(p->ctx, p->hash);
    srs_free(p->ctx, p);
}

/* Appends one encoded block to the part (room was reserved at begin). */
static int pw_block_out(void *opaque, const srs_block_out *b)
{
    static const uint8_t zero[8];
    pw_level *L = opaque;
    uint64_t pad = srsf_pad8(b->stored) - b->stored;
    srsf_index_put(L->index + (size_t)(b->block - L->j0) * SRSF_INDEX_ENTRY, L->len, b->raw,
                   b->stored, b->sum);
    memcpy(L->data + L->len, b->hdr, SRSF_BLOCK_HDR);
    memcpy(L->data + L->len + SRSF_BLOCK_HDR, b->payload, b->stored);
    memcpy(L->data + L->len + SRSF_BLOCK_HDR + b->stored, zero, (size_t)pad);
    L->len += SRSF_BLOCK_HDR + b->stored + (size_t)pad;
    return SRS_OK;
}

int srs_pwpart_level_begin(srs_pwpart *p, unsigned l)
{
    const srs_pwplan *pl = p->plan;
    srs_pw_range r;
    int rc = srs_pwplan_range(pl, l, p->rank, &r);
    if (rc) return rc;
    if (p->cur || p->lv[l].state != PW_NONE)
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: level %u begun %s", l,
                        p->cur ? "while another is open" : "twice");
    pw_level *L = &p->lv[l];
    /* room for every block stored raw: compression only shrinks them */
    uint64_t room = r.block_count * SRSF_BLOCK_HDR;
    for (uint64_t j = r.block_first; j < r.block_first + r.block_count; j++) {
        uint64_t first, n = srsf_block_range(pl->mesh, l, &pl->blk[l], j, &first);
        room += srsf_pad8(n * 3 * (uint64_t)pl->desc.scalar);
    }
    size_t ib;
    if (room > SIZE_MAX / 2 || srs_mul_size((size_t)r.block_count, SRSF_INDEX_ENTRY, &ib))
        return srs_fail(p->ctx, SRS_E_LIMIT, "pwrite part: level %u part of %llu bytes", l,
                        (unsigned long long)room);
    L->data = srs_malloc(p->ctx, room ? (size_t)room : 1);
    L->index = srs_malloc(p->ctx, ib ? ib : 1);
    rc = L->data && L->index ? SRS_OK : SRS_E_NOMEM;
    L->cap = (size_t)room;
    L->j0 = r.block_first;
    L->nblocks = r.block_count;
    if (!rc) rc = srs_blocker_begin(&p->bk, l, &pl->blk[l], r.block_first,
                                    r.block_first + r.block_count, pw_block_out, L);
    if (rc) { /* the level can be begun again */
        srs_free(p->ctx, L->data);
        srs_free(p->ctx, L->index);
        memset(L, 0, sizeof *L);
        return rc;
    }
    L->state = PW_ENCODING;
    p->cur = l;
    return SRS_OK;
}

int srs_pwpart_put(srs_pwpart *p, const double *xyz, uint64_t nrec)
{
    if (!p->cur) return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: put outside a level");
    return srs_blocker_put(&p->bk, xyz, nrec);
}

int srs_pwpart_level_end(srs_pwpart *p)
{
    if (!p->cur) return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: level_end outside a level");
    pw_level *L = &p->lv[p->cur];
    if (!srs_blocker_done(&p->bk))
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: rank %u level %u ended %llu records early",
                        p->rank, p->cur, (unsigned long long)p->bk.remaining);
    if (L->len < L->cap) { /* compressed: give back what compression saved */
        uint8_t *d = srs_realloc(p->ctx, L->data, L->cap, L->len ? L->len : 1);
        if (d) {
            L->data = d;
            L->cap = L->len;
        }
    }
    L->state = PW_ENCODED;
    p->cur = 0;
    return SRS_OK;
}

uint64_t srs_pwpart_bytes(const srs_pwpart *p, unsigned l)
{
    return l <= SRS_CONTAINER_MAX_LEVELS && p->lv[l].state >= PW_ENCODED ? p->lv[l].len : 0;
}

/* Level l of the part in at least state `need`, with its bytes if `bytes`. */
static int pw_level_at(const srs_pwpart *p, unsigned l, int need, int bytes, const char *what)
{
    if (l < 1 || l > p->plan->desc.levels || p->lv[l].state < need ||
        (bytes && p->lv[l].released))
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: %s of level %u: %s", what, l,
                        l < 1 || l > p->plan->desc.levels ? "no such level"
                        : p->lv[l].released ? "released"
                        : p->lv[l].state < PW_ENCODED ? "not encoded" : "not placed");
    return SRS_OK;
}

int srs_pwpart_place(srs_pwpart *p, unsigned l, uint64_t offset)
{
    int rc = pw_level_at(p, l, PW_ENCODED, 0, "place");
    if (rc) return rc;
    pw_level *L = &p->lv[l];
    if (L->state == PW_PLACED || offset % 8 || offset > UINT64_MAX - L->len)
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: level %u placed %s at offset %llu", l,
                        L->state == PW_PLACED ? "twice" : "badly", (unsigned long long)offset);
    for (uint64_t j = 0; j < L->nblocks; j++) {
        uint8_t *e = L->index + (size_t)j * SRSF_INDEX_ENTRY;
        srsf_put64(e, srsf_get64(e) + offset);
    }
    L->offset = offset;
    L->state = PW_PLACED;
    return SRS_OK;
}

int srs_pwpart_write(srs_pwpart *p, unsigned l, srs_psink sink)
{
    int rc = pw_level_at(p, l, PW_PLACED, 1, "write");
    if (rc || p->lv[l].len == 0) return rc;
    if (!sink.write_at) return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: no sink");
    rc = sink.write_at(sink.opaque, p->lv[l].data, p->lv[l].len, p->lv[l].offset);
    if (rc) return srs_fail_keep(p->ctx, rc, "pwrite part: rank %u level %u: write failed at %llu",
                                 p->rank, l, (unsigned long long)p->lv[l].offset);
    return SRS_OK;
}

int srs_pwpart_hash(srs_pwpart *p, unsigned l, uint8_t state[SRS_HASHER_STATE_BYTES])
{
    int rc = pw_level_at(p, l, PW_ENCODED, 1, "hash");
    if (rc) return rc;
    if (!state || srs_hasher_load(p->hash, state))
        return srs_fail(p->ctx, SRS_E_ARG, "pwrite part: rank %u level %u: not a hash state",
                        p->rank, l);
    srs_hasher_update(p->hash, p->lv[l].data, p->lv[l].len);
    srs_hasher_save(p->hash, state);
    return SRS_OK;
}

int srs_pwpart_index(const srs_pwpart *p, unsigned l, const uint8_t **entries, uint64_t *n)
{
    *entries = NULL;
    *n = 0;
    int rc = pw_level_at(p, l, PW_PLACED, 0, "index");
    if (rc) return rc;
    *entries = p->lv[l].index;
    *n = p->lv[l].nblocks;
    return SRS_OK;
}

void srs_pwpart_release(srs_pwpart *p, unsigned l)
{
    if (l < 1 || l > p->plan->desc.levels || p->lv[l].state < PW_ENCODED) return;
    srs_free(p->ctx, p->lv[l].data);
    p->lv[l].data = NULL;
    p->lv[l].released = 1;
}
