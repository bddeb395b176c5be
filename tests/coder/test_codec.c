/* test_codec.c -- the .srz stream: round trips on synthetic coefficient
 * sets (closed and open meshes), every prefix, budgets, damage, limits,
 * allocation failures; then real meshes through the transform (PSNR). */
#include "core/checksum.h"
#include "core/testing.h"
#include "coder/basecode.h"
#include "coder/codec.h"
#include "coder/zerotree.h"
#include "pass/lift.h"
#include "fit/optimize.h"
#include "faults.h"
#include "testutil.h"
#include "topo_meshes.h"
#include "util.h"

#include <unistd.h>

/* ---- synthetic coefficient sets ------------------------------------------- */

/* A set on mesh fv with Laplacian coefficients whose scale halves per level
 * (normal component larger), one in 6 exactly zero, and some params. */
static int synth_set(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv, unsigned levels,
                     uint64_t seed, double scale, srs_coefset *cs)
{
    double *pos = malloc(3 * sizeof(double) * nv);
    for (uint32_t i = 0; i < 3 * nv; i++) pos[i] = (double)(tu_rand(&seed) % 100000) / 1000.0;
    int rc = srs_coefset_init(ctx, nv, nf, fv, pos, levels, cs);
    free(pos);
    if (rc) return rc;
    for (unsigned l = 0; l <= levels; l++) {
        cs->nparams[l] = l == 0 ? 0 : 8;
        for (unsigned k = 0; k < cs->nparams[l]; k++) cs->params[l][k] = l + k / 8.0;
    }
    for (unsigned l = 1; l <= levels; l++) {
        uint64_t n = srs_level_new_count(&cs->base, l);
        for (uint64_t i = 0; i < 3 * n; i++) {
            double u = ((double)(tu_rand(&seed) >> 11) + 0.5) / 9007199254740992.0;
            double x = -scale * ldexp(1.0, -(int)l) * log(u) * (i % 3 == 2 ? 1.0 : 0.25);
            if (tu_rand(&seed) % 6 == 0) x = 0;
            cs->coef[l][i] = tu_rand(&seed) & 1 ? -x : x;
        }
    }
    return SRS_OK;
}

static int octa_set(srs_ctx *ctx, unsigned levels, uint64_t seed, srs_coefset *cs)
{
    uint32_t fv[3 * TM_MAX_F], nv, nf = tm_octa(fv, &nv);
    return synth_set(ctx, nv, nf, fv, levels, seed, 1.0, cs);
}

static int disk_set(srs_ctx *ctx, unsigned levels, uint64_t seed, srs_coefset *cs)
{
    uint32_t fv[3 * TM_MAX_F], nv, nf = tm_disk2(fv, &nv, 5);
    return synth_set(ctx, nv, nf, fv, levels, seed, 1.0, cs);
}

/* Encodes into out with the defaults but for q, the budget, the base grid,
 * the block size and the lag. */
static int encode_full(srs_ctx *ctx, const srs_coefset *cs, double q, uint64_t max_bytes, unsigned base_bits,
                       uint32_t block, unsigned lag, tu_membuf *out, srs_encode_report *rep)
{
    srs_encode_opts o;
    srs_encode_defaults(&o);
    o.q = q;
    o.max_bytes = max_bytes;
    o.base_bits = base_bits;
    o.block_coefs = block;
    o.tangent_lag = lag;
    memset(out, 0, sizeof *out);
    return srs_codec_encode(ctx, cs, &o, tu_membuf_sink(out), rep);
}

static int encode_mem_bits(srs_ctx *ctx, const srs_coefset *cs, double q, uint64_t max_bytes,
                           unsigned base_bits, tu_membuf *out, srs_encode_report *rep)
{
    return encode_full(ctx, cs, q, max_bytes, base_bits, 0, SRS_ZT_TANGENT_LAG, out, rep);
}

static int encode_mem(srs_ctx *ctx, const srs_coefset *cs, double q, uint64_t max_bytes, tu_membuf *out,
                      srs_encode_report *rep)
{
    return encode_mem_bits(ctx, cs, q, max_bytes, SRS_CODEC_BASE_AUTO, out, rep);
}

static double coef_sq_err(const srs_coefset *a, const srs_coefset *b, double *maxerr)
{
    double s = 0, mx = 0;
    for (unsigned l = 1; l <= a->levels; l++)
        for (uint64_t i = 0; i < 3 * srs_level_new_count(&a->base, l); i++) {
            double d = a->coef[l][i] - b->coef[l][i];
            s += d * d;
            mx = fmax(mx, fabs(d));
        }
    if (maxerr) *maxerr = mx;
    return s;
}

/* Same connectivity and params; positions within tol (0: bitwise). */
static int same_base(const srs_coefset *a, const srs_coefset *b, double tol)
{
    if (!(a->levels == b->levels && a->base.nv == b->base.nv && a->base.nf == b->base.nf &&
          !memcmp(a->base.fv, b->base.fv, 12 * (size_t)a->base.nf) &&
          !memcmp(a->nparams, b->nparams, sizeof a->nparams) && !memcmp(a->params, b->params, sizeof a->params)))
        return 0;
    if (tol == 0) return !memcmp(a->base.pos, b->base.pos, 24 * (size_t)a->base.nv);
    for (size_t i = 0; i < 3 * (size_t)a->base.nv; i++)
        if (!(fabs(a->base.pos[i] - b->base.pos[i]) <= tol)) return 0;
    return 1;
}

/* Half the grid step of base positions at base_bits (0: exact). */
static double base_tol(const srs_basemesh *m, unsigned base_bits)
{
    if (!base_bits) return 0;
    double ext = 0;
    for (int k = 0; k < 3; k++) {
        double lo = INFINITY, hi = -INFINITY;
        for (uint32_t v = 0; v < m->nv; v++) lo = fmin(lo, m->pos[3 * v + k]), hi = fmax(hi, m->pos[3 * v + k]);
        ext = fmax(ext, hi - lo);
    }
    return ldexp(ext, -(int)base_bits) * (0.5 + 1e-9);
}

/* Full stream: connectivity and params exact, base positions exact
 * (base_bits 0) or within half a grid step, every coefficient within q/2. */
static void check_round_trip_bits(srs_coefset *cs, double q, unsigned base_bits)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf buf;
    srs_encode_report er;
    CHECK_MSG(encode_mem_bits(ctx, cs, q, 0, base_bits, &buf, &er) == 0, "%s", srs_ctx_message(ctx));
    CHECK(er.total_bytes == buf.len && !er.truncated && er.planes > 0 && er.planes_done == er.planes);
    srs_coefset out;
    srs_decode_report dr;
    CHECK_MSG(srs_codec_decode(ctx, buf.data, buf.len, NULL, &out, &dr) == 0, "%s", srs_ctx_message(ctx));
    CHECK(dr.complete && !dr.prefix && dr.q == q && dr.decisions == er.decisions);
    double tol = base_tol(&cs->base, base_bits);
    CHECK_MSG(same_base(cs, &out, tol), "base bits %u", base_bits);
    double mx;
    coef_sq_err(cs, &out, &mx);
    CHECK_MSG(mx <= 0.5 * q * (1 + 1e-12), "max error %g for q %g", mx, q);
    /* deterministic: the same set codes to the same bytes */
    tu_membuf again;
    CHECK(encode_mem_bits(ctx, cs, q, 0, base_bits, &again, NULL) == 0);
    CHECK(again.len == buf.len && !memcmp(again.data, buf.data, buf.len));
    tu_membuf_free(&again);
    srs_coefset_free(ctx, &out);
    tu_membuf_free(&buf);
    srs_ctx_free(ctx);
}

static void check_round_trip(srs_coefset *cs, double q)
{
    check_round_trip_bits(cs, q, 0);
    check_round_trip_bits(cs, q, 24);
    check_round_trip_bits(cs, q, 7);
    check_round_trip_bits(cs, q, SRS_CODEC_BASE_BITS_MAX);
}

static void test_round_trip_closed(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(octa_set(ctx, 5, 1, &cs) == 0);
    check_round_trip(&cs, 1e-4);
    check_round_trip(&cs, 0.37);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

static void test_round_trip_open(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(disk_set(ctx, 4, 2, &cs) == 0);
    check_round_trip(&cs, 3e-5);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* Level params of lift.h: classical and on-grid optimized ones travel as
 * flags and small integers (docs/spec/CODER.md §8), anything else as float64;
 * both decode bitwise. */
static srs_bfly_weights grid_weights(int kb, int kc)
{
    srs_bfly_weights w;
    w.b = 0.125 + ldexp(kb, -SRS_OPTIMIZE_GRID);
    w.c = -0.0625 + ldexp(kc, -SRS_OPTIMIZE_GRID);
    w.a = (1.0 - 2.0 * w.b - 4.0 * w.c) / 2.0;
    return w;
}

static uint64_t params_base_bytes(srs_ctx *ctx, srs_coefset *cs, double nudge)
{
    srs_lift_params lp[4];
    lp[1] = srs_lift_classical();
    lp[2].scheme = lp[3].scheme = SRS_SCHEME_OPTIMIZED;
    lp[2].alpha_n = grid_weights(-14, -3), lp[2].alpha_t = grid_weights(-100, 55), lp[2].gamma = 0.75;
    lp[3].alpha_n = grid_weights(7, 0), lp[3].alpha_t = grid_weights(0, -1), lp[3].gamma = 0.7123456789;
    lp[3].alpha_t.b += nudge; /* off the grid: raw */
    cs->nparams[0] = 0;
    for (unsigned l = 1; l <= 3; l++) {
        srs_lift_params_pack(&lp[l], cs->params[l]);
        cs->nparams[l] = SRS_LIFT_NPARAMS;
    }
    tu_membuf buf;
    srs_encode_report er;
    CHECK(encode_mem_bits(ctx, cs, 1e-3, 0, 0, &buf, &er) == 0);
    srs_coefset out;
    CHECK_MSG(srs_codec_decode(ctx, buf.data, buf.len, NULL, &out, NULL) == 0, "%s", srs_ctx_message(ctx));
    CHECK(same_base(cs, &out, 0));
    srs_coefset_free(ctx, &out);
    tu_membuf_free(&buf);
    return er.base_bytes;
}

static void test_params_compact(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(octa_set(ctx, 3, 3, &cs) == 0);
    uint64_t compact = params_base_bytes(ctx, &cs, 0), raw = params_base_bytes(ctx, &cs, 1e-9);
    printf("  base section: %llu bytes with on-grid params, %llu with one level raw\n",
           (unsigned long long)compact, (unsigned long long)raw);
    CHECK(compact + 50 <= raw); /* a raw level is 8 float64 */
    CHECK(srs_ctx_error(ctx) == SRS_OK); /* probing raw params leaves no error behind */
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* Every prefix: shorter than header + base mesh is a clean error, longer
 * decodes; the coefficient error never increases with the length. */
static void check_every_prefix(srs_coefset *cs, double q)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf buf;
    srs_encode_report er;
    CHECK(encode_mem(ctx, cs, q, 0, &buf, &er) == 0);
    size_t need = er.header_bytes + er.base_bytes; /* header (with the block table) and base mesh */
    /* side information of a few dozen bytes; the least budget's header has
     * no payload to count (varints) */
    CHECK(er.min_bytes <= need && er.min_bytes + 4 >= need && er.header_bytes <= 64 + er.index_bytes);
    double prev = INFINITY;
    int bad = 0;
    for (size_t len = 0; len <= buf.len && !bad; len++) {
        srs_coefset out;
        srs_decode_report dr;
        srs_decode_opts o = {.max_bytes = len};
        /* max_bytes 0 means "all": use the length itself for the empty prefix */
        int rc = srs_codec_decode(ctx, buf.data, len ? buf.len : 0, len ? &o : NULL, &out, &dr);
        if (len < need) {
            CHECK_MSG(rc == SRS_E_TRUNCATED, "prefix %zu: %d %s", len, rc, srs_ctx_message(ctx));
            CHECK(srs_ctx_message(ctx)[0] != 0);
            if (rc != SRS_E_TRUNCATED) bad = 1;
            continue;
        }
        CHECK_MSG(rc == 0, "prefix %zu: %s", len, srs_ctx_message(ctx));
        if (rc) { bad = 1; continue; }
        CHECK(dr.prefix == (len < buf.len));
        CHECK(dr.complete == (len == buf.len));
        double err = coef_sq_err(cs, &out, NULL);
        CHECK_MSG(err <= prev * (1 + 1e-12), "prefix %zu: error %.17g after %.17g", len, err, prev);
        if (err > prev * (1 + 1e-12)) bad = 1;
        prev = err;
        srs_coefset_free(ctx, &out);
    }
    tu_membuf_free(&buf);
    srs_ctx_free(ctx);
}

static void test_every_prefix(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(octa_set(ctx, 3, 3, &cs) == 0);
    check_every_prefix(&cs, 2e-3);
    srs_coefset_free(ctx, &cs);
    CHECK(disk_set(ctx, 3, 4, &cs) == 0);
    check_every_prefix(&cs, 1e-3);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* An encode budget gives a stream of at most that size and within a few
 * bytes of it (the hull's threshold, then the rest to the blocks), whose
 * error falls as the budget grows. */
static void test_budget(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(octa_set(ctx, 4, 5, &cs) == 0);
    tu_membuf full;
    srs_encode_report er;
    CHECK(encode_mem(ctx, &cs, 1e-4, 0, &full, &er) == 0);
    uint64_t need = er.min_bytes;
    double prev = INFINITY;
    for (int k = 1; k <= 5; k++) {
        uint64_t budget = need + (full.len - need) * k / 6;
        tu_membuf cut;
        srs_encode_report cr;
        CHECK(encode_mem(ctx, &cs, 1e-4, budget, &cut, &cr) == 0);
        CHECK_MSG(cut.len <= budget && cut.len + 64 >= budget && cr.truncated,
                  "budget %llu: %zu bytes", (unsigned long long)budget, cut.len);
        CHECK(cr.total_bytes == cut.len && cr.planes_done <= cr.planes);
        srs_coefset a;
        srs_decode_report dr;
        CHECK(srs_codec_decode(ctx, cut.data, cut.len, NULL, &a, &dr) == 0);
        CHECK(!dr.prefix);
        double e = coef_sq_err(&cs, &a, NULL);
        CHECK_MSG(e < prev, "budget %llu: error %g after %g", (unsigned long long)budget, e, prev);
        prev = e;
        srs_coefset_free(ctx, &a);
        tu_membuf_free(&cut);
    }
    tu_membuf cut;
    CHECK(encode_mem(ctx, &cs, 1e-4, need - 1, &cut, NULL) == SRS_E_ARG);
    CHECK(encode_mem(ctx, &cs, 1e-4, full.len + 100, &cut, NULL) == 0 && cut.len == full.len);
    tu_membuf_free(&cut);
    tu_membuf_free(&full);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* Damage: header and base mesh bytes are checksummed, a damaged complete
 * coefficient stream is detected, a damaged prefix still decodes to finite
 * bounded values, and nothing crashes. */
static void test_damage(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(octa_set(ctx, 3, 6, &cs) == 0);
    tu_membuf buf;
    srs_encode_report er;
    CHECK(encode_mem(ctx, &cs, 1e-3, 0, &buf, &er) == 0);
    unsigned char *d = malloc(buf.len + 16);
    int bad = 0;
    for (size_t at = 0; at < buf.len && !bad; at++) {
        memcpy(d, buf.data, buf.len);
        d[at] ^= (unsigned char)(1u << (at % 8));
        srs_coefset out;
        int rc = srs_codec_decode(ctx, d, buf.len, NULL, &out, NULL);
        CHECK_MSG(rc != 0, "flip at %zu accepted", at);
        if (rc == 0) { bad = 1; srs_coefset_free(ctx, &out); }
        if (at >= er.header_bytes) CHECK(rc == SRS_E_CHECKSUM);
        if (at >= er.header_bytes + er.base_bytes) {
            /* the same damage in a prefix is decoded, bounded, or a layer
             * table it hits is refused */
            srs_decode_opts o = {.max_bytes = buf.len - 1};
            rc = srs_codec_decode(ctx, d, buf.len, &o, &out, NULL);
            CHECK_MSG(rc == 0 || rc == SRS_E_FORMAT, "flip at %zu: %d %s", at, rc, srs_ctx_message(ctx));
            if (rc == 0) {
                double mx = 0;
                for (unsigned l = 1; l <= out.levels; l++)
                    for (uint64_t i = 0; i < 3 * srs_level_new_count(&out.base, l); i++)
                        mx = fmax(mx, fabs(out.coef[l][i]));
                CHECK(isfinite(mx) && mx <= ldexp(1e-3, 63));
                srs_coefset_free(ctx, &out);
            }
        }
    }
    /* trailing bytes */
    memcpy(d, buf.data, buf.len);
    d[buf.len] = 0;
    srs_coefset out;
    CHECK(srs_codec_decode(ctx, d, buf.len + 1, NULL, &out, NULL) == SRS_E_FORMAT);
    /* text-mode damage of the magic: \r\n -> \n */
    memcpy(d, buf.data, 4);
    memcpy(d + 4, buf.data + 5, buf.len - 5);
    CHECK(srs_codec_decode(ctx, d, buf.len - 1, NULL, &out, NULL) == SRS_E_FORMAT);
    CHECK(strstr(srs_ctx_message(ctx), "text-mode") != NULL);
    /* a container instead of a stream */
    memcpy(d, "\x89SRS\r\n\x1a\n", 8);
    CHECK(srs_codec_decode(ctx, d, buf.len, NULL, &out, NULL) == SRS_E_KIND);
    /* random bytes, and random bytes behind a valid magic */
    uint64_t s = 77;
    for (int trial = 0; trial < 300; trial++) {
        size_t n = tu_rand(&s) % (buf.len + 1);
        for (size_t i = 0; i < n; i++) d[i] = (unsigned char)tu_rand(&s);
        if (trial & 1) memcpy(d, buf.data, n < 8 ? n : 8);
        CHECK(srs_codec_decode(ctx, d, n, NULL, &out, NULL) != 0);
    }
    free(d);
    tu_membuf_free(&buf);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* The .srz 4.1 header (docs/spec/CODER.md §8) as fields, to rewrite one
 * and re-seal the checksum as a hostile producer could: after the 12-byte
 * magic and version, header_bytes, levels, nv, nf, ne (varints), q
 * (float64), planes, flags | lag << 1 (bytes), split, blocks, layers,
 * base_bytes, payload_bytes (varints), the base and payload checksums (4
 * bytes each), the block table, the header checksum (4 bytes). */
enum { F_HB, F_LEVELS, F_NV, F_NF, F_NE, F_Q, F_PLANES, F_FLAGS, F_SPLIT, F_BLOCKS, F_LAYERS, F_BASE, F_PAYLOAD,
       F_BSUM, F_PSUM, F_COUNT };

static size_t vget(const unsigned char *d, size_t at, uint64_t *v)
{
    *v = 0;
    for (unsigned k = 0;; k++) {
        *v |= (uint64_t)(d[at] & 0x7F) << (7 * k);
        if (!(d[at++] & 0x80)) return at;
    }
}

static size_t vput(unsigned char *d, size_t at, uint64_t v)
{
    while (v >= 0x80) { d[at++] = (unsigned char)(v | 0x80); v >>= 7; }
    d[at++] = (unsigned char)v;
    return at;
}

/* A copy of the n-byte stream d with header field f set to v (q: its bits),
 * re-sealed; *out_n its length. */
/* The fields of header d into x; returns where the block table starts. */
static size_t fields(const unsigned char *d, uint64_t x[F_COUNT])
{
    size_t at = 12;
    for (int k = 0; k < F_COUNT; k++) {
        if (k == F_Q) { x[k] = 0; for (int i = 0; i < 8; i++) x[k] |= (uint64_t)d[at + i] << (8 * i); at += 8; }
        else if (k == F_PLANES || k == F_FLAGS) x[k] = d[at++];
        else if (k == F_BSUM || k == F_PSUM) { x[k] = 0; for (int i = 0; i < 4; i++) x[k] |= (uint64_t)d[at + i] << (8 * i); at += 4; }
        else at = vget(d, at, &x[k]);
    }
    return at;
}

static unsigned char *rewrite(const unsigned char *d, size_t n, int f, uint64_t v, size_t *out_n)
{
    uint64_t x[F_COUNT];
    size_t at = fields(d, x);
    size_t table = (size_t)x[F_HB] - 4 - at, table_at = at;
    x[f] = v;
    unsigned char *o = malloc(n + 128);
    memcpy(o, d, 12);
    for (int pass = 0; pass < 3; pass++) { /* header_bytes counts its own varint */
        at = vput(o, 12, x[F_HB]);
        for (int k = 1; k < F_COUNT; k++) {
            if (k == F_Q) { for (int i = 0; i < 8; i++) o[at++] = (unsigned char)(x[k] >> (8 * i)); }
            else if (k == F_PLANES || k == F_FLAGS) o[at++] = (unsigned char)x[k];
            else if (k == F_BSUM || k == F_PSUM) { for (int i = 0; i < 4; i++) o[at++] = (unsigned char)(x[k] >> (8 * i)); }
            else at = vput(o, at, x[k]);
        }
        if (f != F_HB) x[F_HB] = at + table + 4;
    }
    memcpy(o + at, d + table_at, table);
    at += table;
    uint64_t sum = srs_checksum(o, at);
    for (int i = 0; i < 4; i++) o[at++] = (unsigned char)(sum >> (8 * i));
    size_t old_hb = table_at + table + 4;
    memcpy(o + at, d + old_hb, n - old_hb);
    *out_n = at + n - old_hb;
    return o;
}

/* Announced sizes beyond the limits fail before anything big is allocated. */
static void test_limits(void)
{
    tf_alloc a;
    tf_alloc_init(&a);
    srs_ctx *ctx = tf_ctx(&a);
    srs_coefset cs;
    CHECK(octa_set(ctx, 2, 7, &cs) == 0);
    tu_membuf buf;
    CHECK(encode_mem(ctx, &cs, 1e-3, 0, &buf, NULL) == 0);
    srs_coefset_free(ctx, &cs);
    struct { int f; uint64_t v; int want; } cases[] = {
        {F_LEVELS, 30, SRS_E_LIMIT},         /* levels: 2^30 segments per edge */
        {F_LEVELS, 31, SRS_E_LIMIT},         /* beyond the format */
        {F_LEVELS, 1ull << 32, SRS_E_FORMAT}, /* beyond 32 bits */
        {F_NF, 1u << 30, SRS_E_FORMAT},      /* faces inconsistent with vertices and edges */
        {F_Q, 0, SRS_E_FORMAT},              /* q = 0 */
        {F_PLANES, 99, SRS_E_FORMAT},        /* bit planes */
        {F_FLAGS, 3 << 1, SRS_E_FORMAT},     /* tangential lag */
        {F_SPLIT, 9, SRS_E_FORMAT},          /* split level beyond N */
        {F_BLOCKS, 0xFFFFFFFFu, SRS_E_FORMAT}, /* more blocks than coefficients */
        {F_BLOCKS, 2, SRS_E_FORMAT},         /* a table of one block for two */
        {F_LAYERS, 65, SRS_E_FORMAT},        /* quality layers */
        {F_BASE, UINT64_MAX / 2, SRS_E_TRUNCATED}, /* base section beyond the input */
        {F_HB, 20, SRS_E_FORMAT},            /* a header smaller than its fields */
        {F_HB, 1u << 20, SRS_E_TRUNCATED},   /* a header beyond the input */
        {-3, 0, SRS_E_UNSUPPORTED},          /* version 3.0 (the whole-mesh coder) */
        {-2, 0, SRS_E_UNSUPPORTED},          /* version 2.0 */
        {-4, 0, SRS_E_UNSUPPORTED},          /* version 4.0 (the header of fixed fields) */
        {-41, 0, SRS_E_UNSUPPORTED},         /* version 4.1 (no context priors) */
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        size_t n = buf.len;
        unsigned char *d;
        if (cases[k].f < 0) { /* the version, in front of the checksum */
            d = malloc(n);
            memcpy(d, buf.data, n);
            d[8] = (unsigned char)(cases[k].f > -10 ? -cases[k].f : -cases[k].f / 10);
            d[10] = (unsigned char)(cases[k].f > -10 ? 0 : -cases[k].f % 10);
        } else {
            d = rewrite(buf.data, buf.len, cases[k].f, cases[k].v, &n);
        }
        uint64_t before = a.peak_bytes;
        a.peak_bytes = a.live_bytes;
        srs_coefset out;
        int rc = srs_codec_decode(ctx, d, n, NULL, &out, NULL);
        CHECK_MSG(rc == cases[k].want, "case %zu: %d (%s)", k, rc, srs_ctx_message(ctx));
        if (cases[k].f < 0) {
            char want[32];
            int f = -cases[k].f;
            snprintf(want, sizeof want, "srz version %d.%d", f < 10 ? f : f / 10, f < 10 ? 0 : f % 10);
            CHECK_MSG(strstr(srs_ctx_message(ctx), want) != NULL, "%s", srs_ctx_message(ctx));
        }
        CHECK_MSG(a.peak_bytes - a.live_bytes < 65536, "case %zu allocated %llu bytes", k,
                  (unsigned long long)(a.peak_bytes - a.live_bytes));
        a.peak_bytes = before > a.peak_bytes ? before : a.peak_bytes;
        free(d);
    }
    { /* the rewriting itself: each field set to its own value gives the stream back */
        uint64_t x[F_COUNT];
        fields(buf.data, x);
        for (int f = 0; f < F_COUNT; f++) {
            size_t n;
            unsigned char *d = rewrite(buf.data, buf.len, f, x[f], &n);
            CHECK_MSG(n == buf.len && !memcmp(d, buf.data, n), "field %d rewritten to itself", f);
            free(d);
        }
    }
    /* the context's own limits */
    srs_limits lim = srs_ctx_limits(ctx);
    lim.max_vertices = 50; /* M^2 of the octahedron has 66 */
    srs_ctx_set_limits(ctx, &lim);
    srs_coefset out;
    CHECK(srs_codec_decode(ctx, buf.data, buf.len, NULL, &out, NULL) == SRS_E_LIMIT);
    tu_membuf_free(&buf);
    srs_ctx_free(ctx);
    CHECK(a.live_blocks == 0);
    tf_alloc_done(&a);
}

/* Degenerate sets: all coefficients zero (no coefficient stream at all),
 * no levels, bad arguments. */
static void test_degenerate(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint32_t fv[3 * TM_MAX_F], nv, nf = tm_tetra(fv, &nv);
    double pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (unsigned levels = 0; levels <= 2; levels++) {
        srs_coefset cs, out;
        CHECK(srs_coefset_init(ctx, nv, nf, fv, pos, levels, &cs) == 0);
        tu_membuf buf;
        srs_encode_report er;
        CHECK(encode_mem(ctx, &cs, 0.5, 0, &buf, &er) == 0);
        CHECK(er.planes == 0 && er.payload_bytes == 0 && er.layers == 0);
        CHECK(srs_codec_decode(ctx, buf.data, buf.len, NULL, &out, NULL) == 0);
        CHECK(same_base(&cs, &out, 0) && coef_sq_err(&cs, &out, NULL) == 0);
        srs_coefset_free(ctx, &out);
        tu_membuf_free(&buf);
        if (levels == 2) {
            cs.coef[2][7] = NAN;
            CHECK(encode_mem(ctx, &cs, 0.5, 0, &buf, NULL) == SRS_E_ARG);
            CHECK(strstr(srs_ctx_message(ctx), "level 2") != NULL);
            cs.coef[2][7] = 1e300;
            CHECK(encode_mem(ctx, &cs, 0.5, 0, &buf, NULL) == SRS_E_ARG);
            cs.coef[2][7] = 1;
            CHECK(encode_mem(ctx, &cs, -1, 0, &buf, NULL) == SRS_E_ARG);
            srs_encode_opts o;
            srs_encode_defaults(&o); /* q = 0 and no diagonal */
            CHECK(srs_codec_encode(ctx, &cs, &o, tu_membuf_sink(&buf), NULL) == SRS_E_ARG);
            o.diag = 2.0;
            srs_encode_report r2;
            CHECK(srs_codec_encode(ctx, &cs, &o, tu_membuf_sink(&buf), &r2) == 0);
            CHECK(r2.q == ldexp(2.0, -16));
            tu_membuf_free(&buf);
        }
        srs_coefset_free(ctx, &cs);
    }
    srs_ctx_free(ctx);
}

/* Every allocation failure is reported and leaks nothing. */
/* Encodes with explicit block size and lag. */
static int encode_blocks(srs_ctx *ctx, const srs_coefset *cs, double q, uint64_t max_bytes, uint32_t block,
                         unsigned lag, tu_membuf *out, srs_encode_report *rep)
{
    return encode_full(ctx, cs, q, max_bytes, SRS_CODEC_BASE_AUTO, block, lag, out, rep);
}

/* Every allocation of encode and decode failing in turn: SRS_E_NOMEM and
 * nothing leaked, one block and several (a top block, layers, a budget:
 * the rate allocation's tables), on two threads too. */
static void check_alloc_failures(int octa, uint32_t block, uint64_t budget, int threads, uint64_t upto)
{
    tf_alloc a;
    tf_alloc_init(&a);
    srs_ctx *ctx = tf_ctx(&a);
    srs_ctx_set_threads(ctx, threads);
    srs_coefset cs;
    CHECK((octa ? octa_set(ctx, 4, 8, &cs) : disk_set(ctx, 3, 8, &cs)) == 0);
    tu_membuf good;
    srs_encode_report er;
    CHECK(encode_blocks(ctx, &cs, 1e-3, budget, block, 2, &good, &er) == 0);
    CHECK(octa ? er.split == 3 && er.blocks > 2 : er.split == 1);
    int failures = 0;
    for (uint64_t k = 1; k < upto; k++) {
        tu_membuf buf;
        tf_alloc_arm(&a, k, 0);
        int rc = encode_blocks(ctx, &cs, 1e-3, budget, block, 2, &buf, NULL);
        int failed = a.failures > 0;
        tf_alloc_arm(&a, 0, 0);
        if (failed) {
            CHECK_MSG(rc == SRS_E_NOMEM, "block %u, allocation %llu: %d", block, (unsigned long long)k, rc);
            failures++;
        } else {
            CHECK(rc == 0 && buf.len == good.len && !memcmp(buf.data, good.data, buf.len));
        }
        tu_membuf_free(&buf);
        srs_coefset out;
        tf_alloc_arm(&a, k, 0);
        rc = srs_codec_decode(ctx, good.data, good.len, NULL, &out, NULL);
        failed = a.failures > 0;
        tf_alloc_arm(&a, 0, 0);
        if (failed) CHECK(rc == SRS_E_NOMEM || rc == SRS_E_TOPOLOGY);
        if (rc == 0) srs_coefset_free(ctx, &out);
        else CHECK(failed);
    }
    CHECK(failures > 10);
    tu_membuf_free(&good);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
    CHECK_MSG(a.live_blocks == 0, "%llu blocks leaked", (unsigned long long)a.live_blocks);
    tf_alloc_done(&a);
}

static void test_alloc_failures(void)
{
    check_alloc_failures(0, 0, 0, 1, 400);
    check_alloc_failures(1, 20, 0, 1, 700);
    check_alloc_failures(1, 20, 1500, 2, 700);
}

/* ---- real meshes through the transform ------------------------------------------ */

#include "convert/gen.h"
#include "pass/lift.h"

/* RMS vertex error of the stream's first `bytes` bytes against x. */
static double decoded_rms(srs_ctx *ctx, const tu_membuf *srz, uint64_t bytes, const double *x, uint64_t nv)
{
    tu_membuf out = {0};
    srs_decode_opts o = {.max_bytes = bytes};
    double rms = -1;
    if (srs_codec_decode_geometry(ctx, srz->data, srz->len, &o, SRS_CODEC_FINEST, 8, tu_membuf_sink(&out), NULL) == 0) {
        srs_file *f = tu_open_membuf(ctx, &out);
        uint64_t n2;
        double *y = f ? tu_read_all_records(f, &n2) : NULL;
        if (y && n2 == nv) {
            double s = 0;
            for (uint64_t i = 0; i < 3 * nv; i++) s += (x[i] - y[i]) * (x[i] - y[i]);
            rms = sqrt(s / (double)nv);
        }
        free(y);
        srs_file_close(f);
    }
    tu_membuf_free(&out);
    return rms;
}

/* The encoder codes a geometry file in its base traversal order
 * (srs_geometry_relabel), so a decode equals the relabelled input vertex by
 * vertex: gen into srm, then the relabelled copy into rl, opened. */
static srs_file *open_relabelled(srs_ctx *ctx, const tu_membuf *srm, tu_membuf *rl)
{
    srs_file *f = tu_open_membuf(ctx, srm);
    int rc = f ? srs_geometry_relabel(ctx, f, tu_membuf_sink(rl)) : SRS_E_GENERIC;
    srs_file_close(f);
    return rc ? NULL : tu_open_membuf(ctx, rl);
}

/* gen -> encode (forward transform inside) -> decode (inverse): vertex PSNR
 * above 100 dB at the default q = diag / 2^16, RMS within q / 2, and the
 * error never grows with the prefix. */
static void check_mesh(const char *base, unsigned levels)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params gp;
    tu_gen_params(&gp, base, levels);
    tu_membuf srm = {0}, srz = {0}, rl = {0};
    CHECK_MSG(srs_gen_write(ctx, &gp, tu_membuf_sink(&srm)) == 0, "%s", srs_ctx_message(ctx));
    srs_file *in = open_relabelled(ctx, &srm, &rl);
    CHECK(in != NULL);
    if (!in) { srs_ctx_free(ctx); return; }
    uint64_t nv = 0;
    double *x = tu_read_all_records(in, &nv), diag = tu_bbox_diag(x, nv);
    srs_encode_report er;
    int rc = srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, NULL, tu_membuf_sink(&srz), &er);
    CHECK_MSG(rc == 0, "%s: %s", base, srs_ctx_message(ctx));
    {   /* the input as generated and its relabelled copy give the same stream */
        tu_membuf srz0 = {0};
        srs_file *in0 = tu_open_membuf(ctx, &srm);
        CHECK(in0 && srs_codec_encode_file(ctx, in0, SRS_SCHEME_CLASSICAL, NULL, tu_membuf_sink(&srz0), NULL) == 0);
        CHECK_MSG(srz0.len == srz.len && !memcmp(srz0.data, srz.data, srz.len), "%s: %zu / %zu bytes", base,
                  (size_t)srz0.len, (size_t)srz.len);
        srs_file_close(in0);
        tu_membuf_free(&srz0);
    }
    CHECK(er.q == ldexp(diag, -16));
    double rms = decoded_rms(ctx, &srz, 0, x, nv), psnr = 20 * log10(diag / rms);
    CHECK_MSG(rms >= 0 && psnr > 100, "%s: vertex PSNR %.2f dB (rms %g)", base, psnr, rms);
    CHECK_MSG(rms <= 0.5 * er.q, "%s: rms %g above q/2 = %g", base, rms, 0.5 * er.q);
    double prev = INFINITY;
    uint64_t start = er.header_bytes + er.base_bytes; /* the least prefix that decodes */
    for (int k = 0; k <= 24; k++) {
        uint64_t b = start + (srz.len - start) * k / 24;
        double e = decoded_rms(ctx, &srz, b, x, nv);
        CHECK_MSG(e >= 0 && e <= prev * (1 + 1e-9), "%s: %llu bytes: rms %g after %g", base,
                  (unsigned long long)b, e, prev);
        prev = e;
    }
    CHECK(prev == rms);
    /* the same through a .srw: encode_file takes wavelet files as they are */
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    eo.q = er.q;
    tu_membuf again = {0};
    CHECK(srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, &eo, tu_membuf_sink(&again), NULL) == 0);
    CHECK(again.len == srz.len && !memcmp(again.data, srz.data, srz.len));
    tu_membuf_free(&again);
    /* the optimized scheme: as exact at full rate */
    srs_encode_report orep;
    CHECK_MSG(srs_codec_encode_file(ctx, in, SRS_SCHEME_OPTIMIZED, NULL, tu_membuf_sink(&again), &orep) == 0,
              "%s", srs_ctx_message(ctx));
    double orms = decoded_rms(ctx, &again, 0, x, nv);
    CHECK_MSG(orms >= 0 && orms <= 0.5 * orep.q, "%s optimized: rms %g", base, orms);
    tu_membuf_free(&again);
    CHECK(srs_codec_encode_file(ctx, in, 99, NULL, tu_membuf_sink(&again), NULL) == SRS_E_ARG);
    tu_membuf_free(&again);
    free(x);
    srs_file_close(in);
    tu_membuf_free(&srm);
    tu_membuf_free(&rl);
    tu_membuf_free(&srz);
    srs_ctx_free(ctx);
}

static void test_mesh_closed(void) { check_mesh("octahedron", 5); }
static void test_mesh_open(void) { check_mesh("disk", 4); }
static void test_mesh_genus1(void) { check_mesh("torus", 4); }

/* ---- coarse levels: the low-pass mesh at the size of the input ---------------- */

#include "pass/transform.h"

static void bbox_of(const double *x, uint64_t n, double lo[3], double hi[3])
{
    for (int k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
    for (uint64_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], x[3 * i + k]);
            hi[k] = fmax(hi[k], x[3 * i + k]);
        }
}

/* The records of a geometry container written to b (NULL on failure). */
static double *records_of(srs_ctx *ctx, const tu_membuf *b, uint64_t *n)
{
    srs_file *f = tu_open_membuf(ctx, b);
    double *x = f ? tu_read_all_records(f, n) : NULL;
    srs_file_close(f);
    return x;
}

/* decode --level J of a near-lossless full stream = the forward transform's
 * M^J (the inverse of the .srw cut at J) / 2^(N-J), and its box is that of
 * the subsampled level J of the input (what export writes) within 2 %. */
static void check_coarse_levels(const char *base, unsigned levels)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params gp;
    tu_gen_params(&gp, base, levels);
    tu_membuf srm = {0}, srw = {0}, srz = {0}, rl = {0};
    CHECK_MSG(srs_gen_write(ctx, &gp, tu_membuf_sink(&srm)) == 0, "%s", srs_ctx_message(ctx));
    srs_file *in = open_relabelled(ctx, &srm, &rl);
    CHECK(in != NULL);
    if (!in) { srs_ctx_free(ctx); return; }
    uint64_t nv = 0;
    double *x = tu_read_all_records(in, &nv), diag = tu_bbox_diag(x, nv);
    srs_transform_opts to = srs_transform_defaults();
    CHECK(srs_transform_forward(ctx, in, tu_membuf_sink(&srw), &to, NULL) == 0);
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    eo.quant_bits = 44;
    eo.base_bits = 0;
    CHECK_MSG(srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, &eo, tu_membuf_sink(&srz), NULL) == 0,
              "%s", srs_ctx_message(ctx));
    srs_file *w = tu_open_membuf(ctx, &srw);
    srs_coefset cs;
    CHECK(w && srs_coefset_read(ctx, w, &cs) == 0);
    for (unsigned j = 0; j <= levels; j++) {
        tu_membuf cut = {0}, fwd = {0}, dec = {0};
        uint64_t nf = 0, nd = 0, nj = srs_level_vertex_count(&cs.base, j);
        CHECK(srs_coefset_write(ctx, &cs, j, tu_membuf_sink(&cut)) == 0);
        srs_file *c = tu_open_membuf(ctx, &cut);
        CHECK(c && srs_transform_inverse(ctx, c, tu_membuf_sink(&fwd), &to, NULL) == 0);
        srs_file_close(c);
        int rc = srs_codec_decode_geometry(ctx, srz.data, srz.len, NULL, j, 8, tu_membuf_sink(&dec), NULL);
        CHECK_MSG(rc == 0, "%s level %u: %s", base, j, srs_ctx_message(ctx));
        double *f = records_of(ctx, &fwd, &nf), *d = records_of(ctx, &dec, &nd);
        CHECK_MSG(f && d && nf == nj && nd == nj, "%s level %u: %llu / %llu records", base, j,
                  (unsigned long long)nf, (unsigned long long)nd);
        if (f && d && nf == nj && nd == nj) {
            double worst = 0, flo[3], fhi[3], xlo[3], xhi[3];
            for (uint64_t r = 0; r < 3 * nj; r++)
                worst = fmax(worst, fabs(d[r] - ldexp(f[r], -(int)(levels - j))));
            CHECK_MSG(worst <= 1e-12 * diag, "%s level %u: off by %g (diagonal %g)", base, j, worst, diag);
            bbox_of(d, nj, flo, fhi);
            bbox_of(x, nj, xlo, xhi); /* file order: M^j's vertices come first */
            for (int k = 0; k < 3 && j >= 2; k++)
                CHECK_MSG(fabs(flo[k] - xlo[k]) <= 0.02 * diag && fabs(fhi[k] - xhi[k]) <= 0.02 * diag,
                          "%s level %u axis %d: decoded [%g, %g], exported [%g, %g]", base, j, k, flo[k],
                          fhi[k], xlo[k], xhi[k]);
        }
        free(f);
        free(d);
        tu_membuf_free(&cut);
        tu_membuf_free(&fwd);
        tu_membuf_free(&dec);
    }
    /* the finest level, by name and by the older spelling */
    tu_membuf a = {0}, b = {0};
    CHECK(srs_codec_decode_geometry(ctx, srz.data, srz.len, NULL, SRS_CODEC_FINEST, 8, tu_membuf_sink(&a), NULL) == 0);
    CHECK(srs_codec_decode_geometry(ctx, srz.data, srz.len, NULL, levels, 8, tu_membuf_sink(&b), NULL) == 0);
    CHECK(a.len == b.len && !memcmp(a.data, b.data, a.len));
    tu_membuf_free(&a);
    /* a level the stream does not have fails, in both decoders, and says why */
    CHECK(srs_codec_decode_geometry(ctx, srz.data, srz.len, NULL, levels + 1, 8, tu_membuf_sink(&a), NULL) == SRS_E_ARG);
    char want[96];
    snprintf(want, sizeof want, "level %u requested but the stream has %u levels", levels + 1, levels);
    CHECK_MSG(strstr(srs_ctx_message(ctx), want), "%s", srs_ctx_message(ctx));
    CHECK(srs_codec_decode_mesh(ctx, srz.data, srz.len, NULL, levels + 1, &(srs_export_opts){.format = SRS_FMT_OBJ}, tu_membuf_sink(&a), NULL) == SRS_E_ARG);
    CHECK(a.len == 0);
    tu_membuf_free(&a);
    tu_membuf_free(&b);
    srs_coefset_free(ctx, &cs);
    srs_file_close(w);
    free(x);
    srs_file_close(in);
    tu_membuf_free(&srm);
    tu_membuf_free(&rl);
    tu_membuf_free(&srw);
    tu_membuf_free(&srz);
    srs_ctx_free(ctx);
}

static void test_coarse_closed(void) { check_coarse_levels("octahedron", 5); }
static void test_coarse_open(void) { check_coarse_levels("disk", 4); }

/* Many blocks (split below level 1 too): round trip to q/2, every prefix
 * decodes with an error that does not grow, streams identical for 1, 2 and
 * 3 threads (encode and decode), budgets met, each lag a header field. */
static void test_blocks(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_coefset cs;
    CHECK(octa_set(ctx, 5, 9, &cs) == 0);
    for (int v = 0; v < 3; v++) {
        uint32_t block = v == 0 ? 64 : v == 1 ? 300 : 1000000;
        tu_membuf one, many;
        srs_encode_report r1, r3;
        srs_ctx_set_threads(ctx, 1);
        CHECK(encode_blocks(ctx, &cs, 1e-4, 0, block, 2, &one, &r1) == 0);
        srs_ctx_set_threads(ctx, 3);
        CHECK(encode_blocks(ctx, &cs, 1e-4, 0, block, 2, &many, &r3) == 0);
        CHECK_MSG(one.len == many.len && !memcmp(one.data, many.data, one.len), "block %u: threads change the stream", block);
        CHECK(v == 2 ? r1.blocks == 1 && r1.layers == 1 && r1.split == 1
                     : r1.blocks > 4 && r1.layers >= 1 && r1.layers <= 1 + r1.payload_bytes / (160 * r1.blocks));
        CHECK(v != 0 || r1.split == 3); /* a top block of levels 1..2 */
        /* small blocks carry priors: the table holds more than trees per
         * block, a byte per block and an empty prior count */
        CHECK_MSG(v != 0 || r1.index_bytes > 2 + r1.blocks + 1, "block %u: no priors (%llu table bytes)", block,
                  (unsigned long long)r1.index_bytes);
        CHECK(!r1.truncated && r1.planes_done == r1.planes);
        /* every block stream and raw table spilled, in both codings of the
         * priors' search too: the same stream, with a budget and without */
        for (int cut = 0; cut < 2; cut++) {
            uint64_t budget = cut ? r1.min_bytes + (one.len - r1.min_bytes) / 3 : 0;
            tu_membuf ram, file;
            srs_encode_report rr, fr;
            CHECK(encode_blocks(ctx, &cs, 1e-4, budget, block, 2, &ram, &rr) == 0);
            srs_testing_set_force_spill(ctx, 1);
            CHECK(encode_blocks(ctx, &cs, 1e-4, budget, block, 2, &file, &fr) == 0);
            srs_testing_set_force_spill(ctx, 0);
            CHECK_MSG(ram.len == file.len && !memcmp(ram.data, file.data, ram.len) &&
                          rr.index_bytes == fr.index_bytes,
                      "block %u, budget %llu: spilling changes the stream", block, (unsigned long long)budget);
            tu_membuf_free(&ram);
            tu_membuf_free(&file);
        }
        srs_coefset a, b;
        double mx = 0;
        CHECK(srs_codec_decode(ctx, one.data, one.len, NULL, &a, NULL) == 0);
        srs_ctx_set_threads(ctx, 1);
        CHECK(srs_codec_decode(ctx, one.data, one.len, NULL, &b, NULL) == 0);
        CHECK(coef_sq_err(&a, &b, NULL) == 0);
        coef_sq_err(&cs, &a, &mx);
        CHECK_MSG(mx <= 0.5e-4 * (1 + 1e-9), "block %u: max error %g", block, mx);
        srs_coefset_free(ctx, &a);
        srs_coefset_free(ctx, &b);
        /* prefixes: the error does not grow */
        double prev = INFINITY;
        for (int k = 0; k <= 40; k++) {
            uint64_t least = r1.header_bytes + r1.base_bytes;
            srs_decode_opts o = {.max_bytes = least + (one.len - least) * (uint64_t)k / 40};
            srs_decode_report dr;
            CHECK(srs_codec_decode(ctx, one.data, one.len, &o, &a, &dr) == 0);
            double e = coef_sq_err(&cs, &a, NULL);
            CHECK_MSG(e <= prev * (1 + 1e-9), "block %u: prefix %llu: %g after %g", block,
                      (unsigned long long)o.max_bytes, e, prev);
            CHECK(dr.prefix == (k < 40) && dr.blocks == r1.blocks);
            prev = e;
            srs_coefset_free(ctx, &a);
        }
        /* budgets */
        for (int k = 1; k <= 3; k++) {
            uint64_t budget = r1.min_bytes + (one.len - r1.min_bytes) * (uint64_t)k / 4;
            tu_membuf cut;
            srs_encode_report cr;
            CHECK(encode_blocks(ctx, &cs, 1e-4, budget, block, 2, &cut, &cr) == 0);
            /* the hull, then the rest of the budget to the blocks in order */
            CHECK_MSG(cut.len <= budget && cut.len + 64 >= budget, "block %u: %zu bytes for a budget of %llu",
                      block, cut.len, (unsigned long long)budget);
            CHECK(srs_codec_decode(ctx, cut.data, cut.len, NULL, &a, NULL) == 0);
            srs_coefset_free(ctx, &a);
            tu_membuf_free(&cut);
        }
        tu_membuf_free(&one);
        tu_membuf_free(&many);
    }
    /* the lag is the encoder's choice, carried by the header */
    for (unsigned lag = 0; lag <= 2; lag++) {
        tu_membuf buf;
        srs_encode_report er;
        srs_decode_report dr;
        CHECK(encode_blocks(ctx, &cs, 1e-4, 0, 300, lag, &buf, &er) == 0);
        srs_coefset a;
        double mx = 0;
        CHECK(srs_codec_decode(ctx, buf.data, buf.len, NULL, &a, &dr) == 0);
        CHECK(dr.tangent_lag == lag);
        coef_sq_err(&cs, &a, &mx);
        CHECK(mx <= 0.5e-4 * (1 + 1e-9));
        srs_coefset_free(ctx, &a);
        tu_membuf_free(&buf);
    }
    tu_membuf buf;
    CHECK(encode_blocks(ctx, &cs, 1e-4, 0, 300, 3, &buf, NULL) == SRS_E_ARG);
    tu_membuf_free(&buf);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* Progress: the encode and decode stages reach done == total, with a
 * budget too. */
typedef struct {
    uint64_t done, total;
    int calls;
} prog;

static void on_progress(void *opaque, const char *stage, uint64_t done, uint64_t total)
{
    prog *p = opaque;
    if (strcmp(stage, "encode block") && strcmp(stage, "decode block")) return;
    p->done = done;
    p->total = total;
    p->calls++;
}

static void test_progress(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    prog p = {0, 0, 0};
    srs_ctx_set_progress(ctx, on_progress, &p);
    srs_coefset cs;
    CHECK(octa_set(ctx, 5, 10, &cs) == 0);
    tu_membuf buf;
    srs_encode_report er;
    CHECK(encode_blocks(ctx, &cs, 1e-4, 3000, 200, 2, &buf, &er) == 0);
    CHECK(p.calls >= 2 && p.done == p.total && p.total == er.blocks && er.truncated);
    p.calls = 0;
    srs_coefset a;
    srs_decode_opts o = {.max_bytes = buf.len / 2};
    CHECK(srs_codec_decode(ctx, buf.data, buf.len, &o, &a, NULL) == 0);
    CHECK(p.calls >= 2 && p.done == p.total && p.total == er.blocks);
    srs_coefset_free(ctx, &a);
    tu_membuf_free(&buf);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* The base grid (CODER.md §8.4): near the origin the compact grid (a
 * binary32 step, integer offsets) keeps every position within half a step
 * of its input and costs about 22 bytes less than four float64; a mesh far
 * from the origin for its size falls back to the float64 grid and is as
 * accurate. */
static void test_base_grid(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    size_t len[2] = {0, 0};
    for (int far = 0; far < 2; far++) {
        srs_coefset cs;
        CHECK(octa_set(ctx, 2, 3, &cs) == 0);
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (uint32_t v = 0; v < cs.base.nv; v++)
            for (int k = 0; k < 3; k++) {
                if (far) cs.base.pos[3 * v + k] += 1e12;
                lo[k] = fmin(lo[k], cs.base.pos[3 * v + k]);
                hi[k] = fmax(hi[k], cs.base.pos[3 * v + k]);
            }
        double ext = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
        for (unsigned B = 4; B <= 20; B += 8) {
            tu_membuf buf;
            srs_encode_report er;
            CHECK(encode_mem_bits(ctx, &cs, 1e-3, 0, B, &buf, &er) == 0 && er.base_bits == B);
            if (B == 20) len[far] = er.base_bytes;
            srs_coefset out;
            CHECK(srs_codec_decode(ctx, buf.data, buf.len, NULL, &out, NULL) == 0);
            double mx = 0;
            for (uint32_t i = 0; i < 3 * cs.base.nv; i++) mx = fmax(mx, fabs(out.base.pos[i] - cs.base.pos[i]));
            /* half a step, the compact step rounded up to a binary32 */
            CHECK_MSG(mx <= 0.5 * ldexp(ext, -(int)B) * (1 + 1e-6) + (far ? 1e12 * 0x1p-52 : 0),
                      "far %d, B %u: error %g, step %g", far, B, mx, ldexp(ext, -(int)B));
            srs_coefset_free(ctx, &out);
            tu_membuf_free(&buf);
        }
        srs_coefset_free(ctx, &cs);
    }
    /* the float64 grid (lo and step) takes 32 bytes, the compact one about 10 */
    CHECK_MSG(len[0] + 15 <= len[1], "base section %zu bytes near the origin, %zu far", len[0], len[1]);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_blocks);
    RUN(test_progress);
    RUN(test_coarse_closed);
    RUN(test_coarse_open);
    RUN(test_mesh_closed);
    RUN(test_mesh_open);
    RUN(test_mesh_genus1);
    RUN(test_round_trip_closed);
    RUN(test_round_trip_open);
    RUN(test_params_compact);
    RUN(test_base_grid);
    RUN(test_every_prefix);
    RUN(test_budget);
    RUN(test_damage);
    RUN(test_limits);
    RUN(test_degenerate);
    RUN(test_alloc_failures);
    return test_summary();
}
