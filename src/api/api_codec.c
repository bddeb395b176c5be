/* api_codec.c -- srs_encode and srs_decode (srstream.h) over codec.h. A
 * file of its own so that static programs that do not code do not link the
 * coder and the transform. */
#include "api/api_io.h"
#include "api/api_measure.h"
#include "coder/codec.h"
#include "measure/choose.h"
#include "pass/lift.h"

#include <math.h>
#include <string.h>

_Static_assert(SRS_BASE_BITS_MAX == SRS_CODEC_BASE_BITS_MAX, "public and codec base-bits bounds agree");

void srs_api_encode_summary(const srs_encode_report *r, srs_encode_summary *s)
{
    memset(s, 0, sizeof *s);
    s->vertices = r->vertices;
    s->q = r->q;
    s->planes = r->planes;
    s->planes_done = r->planes_done;
    s->truncated = r->truncated;
    s->decisions = r->decisions;
    s->header_bytes = r->header_bytes;
    s->base_bytes = r->base_bytes;
    s->payload_bytes = r->payload_bytes;
    s->total_bytes = r->total_bytes;
    s->base_bits = r->base_bits;
    s->min_bytes = r->min_bytes;
    s->blocks = r->blocks;
    s->layers = r->layers;
}

int srs_api_encode_opts(srs_ctx *ctx, const srs_encode_options *opts, srs_encode_opts *eo)
{
    srs_encode_defaults(eo);
    if (!opts) return SRS_OK;
    eo->q = opts->q;
    if (opts->quant_bits) eo->quant_bits = opts->quant_bits;
    eo->max_bytes = opts->max_bytes;
    if (opts->use_base_bits) {
        if (opts->base_bits > SRS_BASE_BITS_MAX)
            return srs_fail(ctx, SRS_E_ARG, "base_bits %u is beyond %d", opts->base_bits, SRS_BASE_BITS_MAX);
        eo->base_bits = opts->base_bits;
    }
    if (opts->use_tangent_lag) {
        if (opts->tangent_lag > 2)
            return srs_fail(ctx, SRS_E_ARG, "tangent_lag %u is beyond 2", opts->tangent_lag);
        eo->tangent_lag = opts->tangent_lag;
    }
    if (opts->block_coefs) {
        if (opts->block_coefs < 16 || opts->block_coefs > (1u << 30))
            return srs_fail(ctx, SRS_E_ARG, "block_coefs %u is outside 16..2^30", opts->block_coefs);
        eo->block_coefs = opts->block_coefs;
    }
    if (!(opts->max_bpv >= 0) || !isfinite(opts->max_bpv))
        return srs_fail(ctx, SRS_E_ARG, "max_bpv %g is not a non-negative finite rate", opts->max_bpv);
    return SRS_OK;
}

/* Container errors name the input, as every other input error does. */
int srs_api_name_failure(srs_ctx *ctx, const srs_input *in, int rc)
{
    char nb[32];
    const char *name = srs_input_name(in, nb);
    if (!rc || (ctx->msg[0] && strstr(ctx->msg, name))) return rc;
    char msg[sizeof ctx->msg];
    memcpy(msg, ctx->msg, sizeof msg);
    return srs_fail(ctx, rc, "%s: %s", name, msg[0] ? msg : srs_error_string(rc));
}

int srs_encode_ex(srs_ctx *ctx, const srs_input *in, const srs_encode_options *opts, srs_output *out,
                  srs_encode_summary *summary)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    if (summary) memset(summary, 0, sizeof *summary);
    srs_encode_opts eo;
    if ((rc = srs_api_encode_opts(ctx, opts, &eo))) return rc;
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return srs_api_name_failure(ctx, in, rc);
    uint64_t nv = srs_level_vertex_count(srs_file_mesh(f), srs_file_desc(f)->levels);
    if (opts && opts->max_bpv > 0 && !opts->max_bytes) {
        eo.max_bytes = (uint64_t)floor(opts->max_bpv * (double)nv / 8);
        if (eo.max_bytes == 0) eo.max_bytes = 1; /* 0 would mean no budget at all */
    }
    int autos = opts && opts->optimized == SRS_ENCODE_SCHEME_AUTO, geometry = srs_file_desc(f)->kind == SRS_KIND_GEOMETRY;
    int scheme = opts && opts->optimized && !autos ? SRS_SCHEME_OPTIMIZED : SRS_SCHEME_CLASSICAL;
    const int both[2] = {SRS_SCHEME_CLASSICAL, SRS_SCHEME_OPTIMIZED};
    srs_out_state st;
    srs_sink sink;
    srs_encode_report rep;
    memset(&rep, 0, sizeof rep);
    /* a geometry file: the base grid within a budget, unless given, and the
     * scheme when asked, are chosen by the coded result
     * (docs/spec/BASECODE.md §4.1, §4.2), on meshes small enough for the
     * trial encodes; a larger one is coded once, classical and from q */
    int choose = geometry && nv <= SRS_CHOOSE_VERTICES_MAX &&
                 ((eo.max_bytes && eo.base_bits == SRS_CODEC_BASE_AUTO) || autos);
    srs_choice ch;
    memset(&ch, 0, sizeof ch);
    ch.scheme = scheme;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, choose ? srs_choose_encode(ctx, f, autos ? both : &scheme, autos ? 2 : 1, &eo, NULL,
                                                         sink, &rep, &ch)
                                     : srs_codec_encode_file(ctx, f, scheme, &eo, sink, &rep));
    unsigned n = srs_file_desc(f)->levels;
    srs_file_close(f);
    /* a budget below the minimum still says what the minimum is */
    if (summary && (!rc || (rc == SRS_E_ARG && rep.min_bytes && eo.max_bytes < rep.min_bytes))) {
        srs_api_encode_summary(&rep, summary);
        summary->optimized = !geometry ? -1 : ch.scheme == SRS_SCHEME_OPTIMIZED;
        if (geometry && choose && ch.fitted && ch.fitted != (uint32_t)((1ull << (n < 31 ? n + 1 : 32)) - 2))
            summary->fitted_levels = ch.fitted;
    }
    return rc;
}

int srs_encode(srs_ctx *ctx, const srs_input *in, const srs_encode_options *opts, srs_output *out)
{
    return srs_encode_ex(ctx, in, opts, out, NULL);
}

/* The output format: explicit, or from a PATH output's extension. */
static int decode_format(srs_ctx *ctx, const srs_decode_options *o, const srs_output *out, int *srm,
                         srs_mesh_format *fmt)
{
    *srm = 0;
    *fmt = SRS_FMT_AUTO;
    switch (o->format) {
    case SRS_FORMAT_AUTO:
        if (out->type == SRS_OUTPUT_PATH) *fmt = srs_mesh_format_from_name(out->path);
        *srm = *fmt == SRS_FMT_AUTO;
        break;
    case SRS_FORMAT_SRM: *srm = 1; break;
    case SRS_FORMAT_OBJ: *fmt = SRS_FMT_OBJ; break;
    case SRS_FORMAT_PLY: *fmt = SRS_FMT_PLY; break;
    case SRS_FORMAT_OFF: *fmt = SRS_FMT_OFF; break;
    default: return srs_fail(ctx, SRS_E_ARG, "unknown decode format %d", (int)o->format);
    }
    if (o->binary && *fmt != SRS_FMT_PLY) return srs_fail(ctx, SRS_E_ARG, "binary output is for PLY only");
    if (o->float32 && !*srm) return srs_fail(ctx, SRS_E_ARG, "float32 records are for .srm output only");
    if (o->use_box && *srm) return srs_fail(ctx, SRS_E_ARG, "a region decodes to a flat mesh: OBJ, PLY or OFF");
    return SRS_OK;
}

int srs_decode_ex(srs_ctx *ctx, const srs_input *in, const srs_decode_options *opts, srs_output *out,
                  srs_decode_summary *summary)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    if (summary) memset(summary, 0, sizeof *summary);
    srs_decode_options o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    int srm;
    srs_mesh_format fmt;
    if ((rc = decode_format(ctx, &o, out, &srm, &fmt))) return rc;
    srs_decode_opts dopts = {.max_bytes = o.max_bytes, .box = o.use_box ? o.box : NULL};
    srs_export_opts mo = {.format = fmt, .binary = o.binary, .ply_float64 = o.ply_float64};
    unsigned level = o.use_level ? o.level : SRS_CODEC_FINEST;
    srs_in_bytes b;
    /* a pipe is spooled, as containers are: the decoder stays within the
     * budget whatever the stream's size */
    if ((rc = srs_in_bytes_load_spooled(ctx, in, &b))) return rc;
    dopts.mapped = b.map != NULL;
    srs_out_state st;
    srs_sink sink;
    srs_decode_report rep;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, srm ? srs_codec_decode_geometry(ctx, b.data, b.len, &dopts, level,
                                                              o.float32 ? 4 : 8, sink, &rep)
                              : o.use_box ? srs_codec_decode_region_mesh(ctx, b.data, b.len, &dopts, level, &mo, sink, &rep)
                                  : srs_codec_decode_mesh(ctx, b.data, b.len, &dopts, level, &mo, sink, &rep));
    srs_in_bytes_release(ctx, &b);
    if (!rc && summary) {
        summary->q = rep.q;
        summary->levels = rep.levels;
        summary->level = level < rep.levels ? level : rep.levels;
        summary->planes = rep.planes;
        summary->planes_done = rep.planes_done;
        summary->prefix = rep.prefix;
        summary->complete = rep.complete;
        summary->decisions = rep.decisions;
        summary->header_bytes = rep.header_bytes;
        summary->base_bytes = rep.base_bytes;
        summary->payload_bytes = rep.payload_bytes;
        summary->payload_used = rep.payload_used;
        summary->blocks = rep.blocks;
        summary->layers = rep.layers;
        summary->bytes_read = rep.bytes_read;
        summary->blocks_read = rep.blocks_read;
        summary->region_faces = rep.region_faces;
    }
    return rc;
}

int srs_decode(srs_ctx *ctx, const srs_input *in, const srs_decode_options *opts, srs_output *out)
{
    return srs_decode_ex(ctx, in, opts, out, NULL);
}
