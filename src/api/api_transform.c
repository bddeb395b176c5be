/* api_transform.c -- srs_forward and srs_inverse (srstream.h) over
 * transform.h. A file of its own so that static programs that do not
 * transform do not link the transform. */
#include "api/api_io.h"
#include "pass/transform.h"

#include <string.h>

/* ---- transform -------------------------------------------------------------- */

typedef int (*transform_fn)(srs_ctx *, srs_file *, srs_sink, const srs_transform_opts *,
                            srs_transform_report *);

static int run_transform(srs_ctx *ctx, const srs_input *in, const srs_transform_options *opts,
                         srs_output *out, transform_fn fn)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    srs_transform_opts to = srs_transform_defaults();
    if (opts) {
        to.scalar = opts->float32 ? 4 : 8;
        to.zstd_level = opts->zstd_level;
        to.faces_per_block = opts->faces_per_block;
    }
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return rc;
    srs_out_state st;
    srs_sink sink;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink))) rc = srs_out_end(&st, fn(ctx, f, sink, &to, NULL));
    srs_file_close(f);
    return rc;
}

int srs_forward(srs_ctx *ctx, const srs_input *in, const srs_transform_options *opts, srs_output *out)
{
    return run_transform(ctx, in, opts, out, srs_transform_forward);
}

int srs_inverse(srs_ctx *ctx, const srs_input *in, const srs_transform_options *opts, srs_output *out)
{
    return run_transform(ctx, in, opts, out, srs_transform_inverse);
}

