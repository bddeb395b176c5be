/* codec.c -- the .srz stream: coefficient sets, header, base mesh, coded
 * coefficients (see codec.h and docs/spec/CODER.md). */
#include "coder/codec.h"
#include "core/checksum.h"
#include "core/bytes.h"
#include "coder/zerotree.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SRZ_MAGIC "\x89SRZ\r\n\x1a\n"
#define SRZ_VERSION_MAJOR 3
#define SRZ_VERSION_MINOR 0
#define SRZ_FIXED 88            /* header fields, followed by their checksum */
#define SRZ_HEADER (SRZ_FIXED + 8)
#define SRZ_FLAG_CUT 1u         /* an encode budget cut the coefficient stream */
#define SRZ_MAX_HEADER 4096   /* later minor versions may append fields */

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

int srs_coefset_read(srs_ctx *ctx, srs_file *srw, srs_coefset *out)
{
    memset(out, 0, sizeof *out);
    int rc = srs_file_require_kind(srw, SRS_KIND_WAVELET);
    if (rc) return rc;
    const srs_basemesh *m = srs_file_mesh(srw);
    unsigned levels = srs_file_desc(srw)->levels;
    if ((rc = srs_coefset_init(ctx, m->nv, m->nf, m->fv, m->pos, levels, out))) return rc;
    for (unsigned l = 0; l <= levels && !rc; l++) {
        rc = srs_file_level_params(srw, l, out->params[l], &out->nparams[l]);
        if (!rc && l > 0) rc = srs_file_read(srw, l, 0, srs_level_new_count(m, l), out->coef[l]);
    }
    if (rc) srs_coefset_free(ctx, out);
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
    for (unsigned l = 1; l <= levels && !rc; l++) {
        if (!(rc = srs_writer_level_begin(w, l)) &&
            !(rc = srs_writer_put(w, cs->coef[l], srs_level_new_count(&cs->base, l))))
            rc = srs_writer_level_end(w);
    }
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    return rc;
}

/* ---- header ----------------------------------------------------------------- */

typedef struct {
    uint32_t header_bytes, levels, nv, nf, ne, planes, flags;
    uint64_t nodes, base_bytes, base_sum, payload_bytes, payload_sum;
    double q;
} srz_header;

static void header_write(uint8_t *b, const srz_header *h)
{
    memcpy(b, SRZ_MAGIC, 8);
    srs_put16(b + 8, SRZ_VERSION_MAJOR);
    srs_put16(b + 10, SRZ_VERSION_MINOR);
    srs_put32(b + 12, h->header_bytes);
    srs_put32(b + 16, h->levels);
    srs_put32(b + 20, h->nv);
    srs_put32(b + 24, h->nf);
    srs_put32(b + 28, h->ne);
    srs_put64(b + 32, h->nodes);
    srs_putf64(b + 40, h->q);
    srs_put32(b + 48, h->planes);
    srs_put32(b + 52, h->flags);
    srs_put64(b + 56, h->base_bytes);
    srs_put64(b + 64, h->base_sum);
    srs_put64(b + 72, h->payload_bytes);
    srs_put64(b + 80, h->payload_sum);
    srs_put64(b + SRZ_FIXED, srs_checksum(b, SRZ_FIXED));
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
static int header_check(srs_ctx *ctx, const srz_header *h)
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
    if (h->nodes != v - h->nv)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: %llu coefficients announced, the mesh has %llu",
                        (unsigned long long)h->nodes, (unsigned long long)(v - h->nv));
    if (h->nodes > SRS_ZT_MAX_NODES)
        return srs_fail(ctx, SRS_E_LIMIT, "%llu coefficients exceed the coder's limit of %u",
                        (unsigned long long)h->nodes, SRS_ZT_MAX_NODES);
    /* a decoded magnitude is below 2^planes units of q: it must stay finite */
    if (!(h->q > 0) || !isfinite(h->q) || h->planes > SRS_ZT_MAX_PLANES ||
        !isfinite(ldexp(h->q, (int)h->planes + 1)))
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header: invalid q %g or %u bit planes", h->q, h->planes);
    return SRS_OK;
}

/* Parses and validates the header. A longer header (a later minor version)
 * is accepted: its checksum covers it, its extra fields are ignored. */
static int header_read(srs_ctx *ctx, const uint8_t *d, size_t len, srz_header *h)
{
    int rc = magic_check(ctx, d, len);
    if (rc) return rc;
    if (len < SRZ_HEADER)
        return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside its header (%zu bytes)", len);
    if (srs_get16(d + 8) != SRZ_VERSION_MAJOR)
        return srs_fail(ctx, SRS_E_UNSUPPORTED, ".srz version %u.%u (this reader: %u.x)", srs_get16(d + 8),
                        srs_get16(d + 10), SRZ_VERSION_MAJOR);
    h->header_bytes = srs_get32(d + 12);
    if (h->header_bytes < SRZ_HEADER || h->header_bytes > SRZ_MAX_HEADER)
        return srs_fail(ctx, SRS_E_FORMAT, ".srz header size %u is invalid", h->header_bytes);
    if (h->header_bytes > len)
        return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside its header (%zu of %u bytes)", len,
                        h->header_bytes);
    if (srs_checksum(d, SRZ_FIXED) != srs_get64(d + SRZ_FIXED) ||
        (h->header_bytes > SRZ_HEADER &&
         srs_checksum(d, h->header_bytes - 8) != srs_get64(d + h->header_bytes - 8)))
        return srs_fail(ctx, SRS_E_CHECKSUM, ".srz header checksum mismatch (damaged header)");
    h->levels = srs_get32(d + 16);
    h->nv = srs_get32(d + 20);
    h->nf = srs_get32(d + 24);
    h->ne = srs_get32(d + 28);
    h->nodes = srs_get64(d + 32);
    h->q = srs_getf64(d + 40);
    h->planes = srs_get32(d + 48);
    h->flags = srs_get32(d + 52);
    h->base_bytes = srs_get64(d + 56);
    h->base_sum = srs_get64(d + 64);
    h->payload_bytes = srs_get64(d + 72);
    h->payload_sum = srs_get64(d + 80);
    return header_check(ctx, h);
}

/* ---- encoding -------------------------------------------------------------- */

void srs_encode_defaults(srs_encode_opts *o)
{
    memset(o, 0, sizeof *o);
    o->quant_bits = SRS_CODEC_QUANT_BITS;
    o->base_bits = SRS_CODEC_BASE_AUTO;
}

/* The coefficients in tree order and units of q; *planes from the largest. */
static int gather_cq(srs_ctx *ctx, const srs_coefset *cs, const srs_zt_tree *t, double q, double **out,
                     unsigned *planes)
{
    double *cq = srs_malloc(ctx, 3 * (size_t)t->count * sizeof *cq + 1);
    if (!cq) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u coefficients", t->count);
    const double limit = ldexp(1.0, SRS_ZT_MAX_PLANES) - 1;
    uint64_t top = 0;
    for (uint32_t i = 0; i < t->count; i++) {
        const double *c = cs->coef[t->level[i]] + 3 * (size_t)t->record[i];
        for (int k = 0; k < 3; k++) {
            double x = c[k] / q;
            if (!isfinite(c[k]) || fabs(x) >= limit) {
                srs_free(ctx, cq);
                return srs_fail(ctx, SRS_E_ARG, "coefficient %u of level %u record %u is %s", k + 1,
                                t->level[i], t->record[i],
                                isfinite(c[k]) ? "2^62 q or more (q too small)" : "not finite");
            }
            cq[3 * (size_t)i + k] = x;
            uint64_t s = srs_zt_symbol(x);
            if (s > top) top = s;
        }
    }
    *out = cq;
    *planes = srs_zt_planes_for(top);
    return SRS_OK;
}

/* Codes the coefficients into e (planes = 0: nothing to code). */
static int code_coefficients(srs_ctx *ctx, const srs_coefset *cs, double q, srs_rc_enc *e,
                             unsigned *planes, srs_zt_stats *st)
{
    memset(st, 0, sizeof *st);
    *planes = 0;
    st->complete = 1;
    if (cs->levels == 0) return SRS_OK;
    srs_zt_tree t;
    double *cq = NULL;
    int rc = srs_zt_tree_build(ctx, &cs->base, cs->levels, &t);
    if (!rc) rc = gather_cq(ctx, cs, &t, q, &cq, planes);
    if (!rc && *planes) rc = srs_zt_encode(ctx, &t, cq, *planes, e, st);
    if (!rc && *planes) rc = srs_rc_enc_finish(e);
    srs_free(ctx, cq);
    srs_zt_tree_free(ctx, &t);
    return rc;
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

static int write_stream(srs_sink sink, const uint8_t *hdr, size_t hl, const uint8_t *base, size_t bl,
                        const uint8_t *pay, size_t pl)
{
    int rc = sink.write(sink.opaque, hdr, hl);
    if (!rc) rc = sink.write(sink.opaque, base, bl);
    if (!rc && pl) rc = sink.write(sink.opaque, pay, pl);
    return rc;
}

int srs_codec_encode(srs_ctx *ctx, const srs_coefset *cs, const srs_encode_opts *o, srs_sink sink,
                     srs_encode_report *rep)
{
    srs_encode_opts def;
    if (!o) { srs_encode_defaults(&def); o = &def; }
    srz_header h;
    memset(&h, 0, sizeof h);
    int rc = step_of(ctx, o, &h.q);
    if (rc) return rc;
    uint8_t *base = NULL, *hdr = NULL;
    size_t base_len = 0;
    unsigned base_bits = o->base_bits;
    if ((rc = srs_srz_base_encode(ctx, cs, &base_bits, h.q, &base, &base_len))) return rc;
    h.header_bytes = SRZ_HEADER;
    size_t stop_at = SIZE_MAX;
    if (o->max_bytes) {
        if (o->max_bytes < h.header_bytes + base_len) {
            srs_free(ctx, base);
            if (rep) {
                memset(rep, 0, sizeof *rep);
                rep->header_bytes = h.header_bytes;
                rep->base_bytes = base_len;
                rep->min_bytes = h.header_bytes + base_len;
                rep->vertices = srs_level_vertex_count(&cs->base, cs->levels);
                rep->base_bits = base_bits;
            }
            return srs_fail(ctx, SRS_E_ARG, "a budget of %llu bytes is below the header and base mesh (%llu bytes)",
                            (unsigned long long)o->max_bytes, (unsigned long long)(h.header_bytes + base_len));
        }
        stop_at = (size_t)(o->max_bytes - h.header_bytes - base_len);
    }
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, stop_at);
    srs_zt_stats st;
    unsigned planes;
    rc = code_coefficients(ctx, cs, h.q, &e, &planes, &st);
    size_t pay_len = e.len < stop_at ? e.len : stop_at;
    if (!rc && !(hdr = srs_malloc(ctx, h.header_bytes)))
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory");
    if (!rc) {
        h.levels = cs->levels;
        h.nv = cs->base.nv;
        h.nf = cs->base.nf;
        h.ne = cs->base.ne;
        h.nodes = srs_level_vertex_count(&cs->base, cs->levels) - cs->base.nv;
        h.planes = planes;
        h.flags = st.complete && pay_len == e.len ? 0 : SRZ_FLAG_CUT;
        h.base_bytes = base_len;
        h.base_sum = srs_checksum(base, base_len);
        h.payload_bytes = pay_len;
        h.payload_sum = srs_checksum(e.buf, pay_len);
        header_write(hdr, &h);
        rc = write_stream(sink, hdr, h.header_bytes, base, base_len, e.buf, pay_len);
    }
    if (!rc && rep) {
        memset(rep, 0, sizeof *rep);
        rep->q = h.q;
        rep->planes = planes;
        rep->planes_done = st.planes_done;
        rep->truncated = h.flags & SRZ_FLAG_CUT ? 1 : 0;
        rep->decisions = st.decisions;
        rep->header_bytes = h.header_bytes;
        rep->base_bytes = base_len;
        rep->payload_bytes = pay_len;
        rep->total_bytes = h.header_bytes + base_len + pay_len;
        rep->vertices = srs_level_vertex_count(&cs->base, cs->levels);
        rep->base_bits = base_bits;
        rep->min_bytes = h.header_bytes + base_len;
    }
    srs_rc_enc_free(&e);
    srs_free(ctx, hdr);
    srs_free(ctx, base);
    return rc;
}

/* ---- decoding -------------------------------------------------------------- */

/* Decodes the coefficient stream p[0..n) into cs (levels >= 1). */
static int decode_coefficients(srs_ctx *ctx, const uint8_t *p, size_t n, unsigned planes, double q,
                               srs_coefset *cs, srs_zt_stats *st)
{
    srs_zt_tree t;
    int rc = srs_zt_tree_build(ctx, &cs->base, cs->levels, &t);
    if (rc) return rc;
    double *out = srs_malloc(ctx, 3 * (size_t)t.count * sizeof *out + 1);
    if (!out) rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u coefficients", t.count);
    srs_rc_dec d;
    srs_rc_dec_init(&d, p, n);
    if (!rc) rc = srs_zt_decode(ctx, &t, planes, &d, out, st);
    for (uint32_t i = 0; !rc && i < t.count; i++) {
        double *c = cs->coef[t.level[i]] + 3 * (size_t)t.record[i];
        for (int k = 0; k < 3; k++) c[k] = out[3 * (size_t)i + k] * q;
    }
    srs_free(ctx, out);
    srs_zt_tree_free(ctx, &t);
    return rc;
}

static int decode_body(srs_ctx *ctx, const uint8_t *d, size_t len, srz_header *h, srs_coefset *out,
                       srs_decode_report *rep)
{
    int rc = header_read(ctx, d, len, h);
    if (rc) return rc;
    size_t at = h->header_bytes;
    if (h->base_bytes > len - at)
        return srs_fail(ctx, SRS_E_TRUNCATED, "the stream ends inside the base mesh (%zu of %llu bytes)",
                        len - at, (unsigned long long)h->base_bytes);
    if (srs_checksum(d + at, (size_t)h->base_bytes) != h->base_sum)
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
    if (avail == h->payload_bytes && srs_checksum(d + at, avail) != h->payload_sum)
        return srs_fail(ctx, SRS_E_CHECKSUM, "the coefficient stream is damaged (checksum mismatch); "
                                             "a shorter prefix (--bytes) decodes without this check");
    srs_zt_stats st;
    memset(&st, 0, sizeof st);
    st.complete = 1;
    if (h->levels > 0 && h->planes > 0)
        rc = decode_coefficients(ctx, d + at, avail, h->planes, h->q, out, &st);
    if (rep) {
        rep->q = h->q;
        rep->levels = h->levels;
        rep->planes = h->planes;
        rep->planes_done = st.planes_done;
        rep->prefix = avail < h->payload_bytes;
        rep->complete = st.complete;
        rep->decisions = st.decisions;
        rep->header_bytes = h->header_bytes;
        rep->base_bytes = h->base_bytes;
        rep->payload_bytes = h->payload_bytes;
        rep->payload_used = avail;
    }
    return rc;
}

int srs_codec_decode(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                     srs_coefset *out, srs_decode_report *rep)
{
    memset(out, 0, sizeof *out);
    if (rep) memset(rep, 0, sizeof *rep);
    if (o && o->max_bytes && o->max_bytes < len) len = (size_t)o->max_bytes;
    srz_header h;
    int rc = decode_body(ctx, data, len, &h, out, rep);
    if (rc) srs_coefset_free(ctx, out);
    return rc;
}
