/*
 * fuzz_decode.c -- the progressive decoder (srs_codec_decode, codec.h) on
 * untrusted .srz bytes. Properties checked beyond "no crash, no leak":
 *  - on failure the coefficient set is empty;
 *  - on success every coefficient is finite and the set has the announced
 *    levels; and, since any prefix of a stream must decode, the first half
 *    of a stream that decoded either decodes too (as a prefix, unless it
 *    still holds the whole coefficient stream) or fails only because it
 *    ends inside the header or base mesh (SRS_E_TRUNCATED);
 *  - a decoded set writes as a .srw (srs_coefset_write).
 * The header, base mesh and (complete) coefficient stream are checksummed,
 * so, as in fuzz_srm, each input also runs with its checksums recomputed
 * (repair(); layout: docs/spec/CODER.md, src/coder/codec.c).
 */
#include "fuzz.h"
#include "coder/codec.h"
#include "core/checksum.h"

#include <string.h>

static void check_set(srs_ctx *ctx, const srs_coefset *cs)
{
    FZ_ASSERT(cs->levels <= srs_ctx_limits(ctx).max_levels);
    for (unsigned l = 1; l <= cs->levels; l++) {
        uint64_t n = 3 * srs_level_new_count(&cs->base, l);
        FZ_ASSERT(cs->coef[l] != NULL);
        for (uint64_t i = 0; i < n; i++) FZ_ASSERT(isfinite(cs->coef[l][i]));
    }
}

static int empty_set(const srs_coefset *cs)
{
    for (unsigned l = 0; l <= SRS_CONTAINER_MAX_LEVELS; l++)
        if (cs->coef[l]) return 0;
    return cs->base.nf == 0 && cs->base.fv == NULL;
}

static int inside(uint64_t n, uint64_t off, uint64_t len) { return off <= n && len <= n - off; }

/* A varint at *at within n bytes (0: none). */
static int vget(const uint8_t *d, size_t n, size_t *at, uint64_t *v)
{
    *v = 0;
    for (unsigned k = 0; k < 10 && *at < n; k++) {
        uint8_t b = d[(*at)++];
        *v |= (uint64_t)(b & 0x7F) << (7 * k);
        if (!(b & 0x80)) return 1;
    }
    return 0;
}

static void put_sum(uint8_t *p, uint64_t sum)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(sum >> (8 * i));
}

/* Best effort: base and layer stream checksums (header fields), then the
 * header's own (it covers the block table). The .srz 4.2 header: magic and
 * version (12 bytes), varints header_bytes, levels, nv, nf, ne, q (8),
 * planes and flags (1 each), varints split, blocks, layers, base_bytes,
 * payload_bytes, then the base and payload checksums (4 each), the block
 * table, the header checksum (4). */
static void repair(uint8_t *d, size_t n)
{
    size_t at = 12;
    uint64_t hb, v, bb, pb;
    if (!vget(d, n, &at, &hb) || hb > n || hb < 16) return;
    for (int k = 0; k < 4; k++)
        if (!vget(d, hb, &at, &v)) return;
    at += 10;
    for (int k = 0; k < 3; k++)
        if (!vget(d, hb, &at, &v)) return;
    if (!vget(d, hb, &at, &bb) || !vget(d, hb, &at, &pb) || at + 8 > hb - 4) return;
    if (inside(n, hb, bb)) {
        put_sum(d + at, srs_checksum(d + hb, (size_t)bb));
        if (inside(n, hb + bb, pb)) put_sum(d + at + 4, srs_checksum(d + hb + bb, (size_t)pb));
    }
    put_sum(d + hb - 4, srs_checksum(d, (size_t)hb - 4));
}

static void run(const uint8_t *data, size_t size)
{
    srs_ctx *ctx = fz_ctx(1u << 18);
    srs_decode_opts o = {0};
    srs_decode_report rep;
    srs_coefset cs;
    memset(&cs, 0, sizeof cs);
    int rc = srs_codec_decode(ctx, data, size, &o, &cs, &rep);
    if (rc != SRS_OK) {
        FZ_ASSERT(empty_set(&cs));
        FZ_ASSERT(srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0]);
    } else {
        check_set(ctx, &cs);
        uint64_t bytes = 0;
        FZ_ASSERT(srs_coefset_write(ctx, &cs, cs.levels, fz_null_sink(&bytes)) == SRS_OK);
        srs_coefset half;
        memset(&half, 0, sizeof half);
        int rc2 = srs_codec_decode(ctx, data, size / 2, &o, &half, &rep);
        FZ_ASSERT(rc2 == SRS_OK || rc2 == SRS_E_TRUNCATED);
        if (rc2 == SRS_OK) {
            check_set(ctx, &half);
            FZ_ASSERT(half.levels == cs.levels);
        }
        srs_coefset_free(ctx, &half);
    }
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    run(data, size);
    uint8_t *copy = malloc(size ? size : 1);
    if (!copy) abort();
    memcpy(copy, data, size);
    repair(copy, size);
    if (memcmp(copy, data, size)) run(copy, size);
    free(copy);
    return 0;
}
