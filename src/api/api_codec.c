/* api_codec.c -- srs_encode and srs_decode (srstream.h) over codec.h. A
 * file of its own so that static programs that do not code do not link the
 * coder and the transform. */
#include "api/api_io.h"
#include "coder/codec.h"
#include "pass/lift.h"

#include <string.h>

int srs_encode(srs_ctx *ctx, const srs_input *in, const srs_encode_options *opts, srs_output *out)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    if (opts) {
        eo.q = opts->q;
        if (opts->quant_bits) eo.quant_bits = opts->quant_bits;
        eo.max_bytes = opts->max_bytes;
    }
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return rc;
    srs_out_state st;
    srs_sink sink;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, srs_codec_encode_file(ctx, f, SRS_SCHEME_CLASSICAL, &eo, sink, NULL));
    srs_file_close(f);
    return rc;
}

int srs_decode(srs_ctx *ctx, const srs_input *in, const srs_decode_options *opts, srs_output *out)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    srs_decode_options o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    srs_decode_opts dopts = {o.max_bytes};
    srs_in_bytes b;
    if ((rc = srs_in_bytes_load(ctx, in, &b))) return rc;
    srs_out_state st;
    srs_sink sink;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, srs_codec_decode_geometry(ctx, b.data, b.len, &dopts,
                                                        o.use_level ? o.level : SRS_CONTAINER_MAX_LEVELS,
                                                        o.float32 ? 4 : 8, sink, NULL));
    srs_in_bytes_release(ctx, &b);
    return rc;
}
