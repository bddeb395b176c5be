/* api_transform.c -- srs_forward and srs_inverse (srstream.h) over
 * transform.h. A file of its own so that static programs that do not
 * transform do not link the transform. */
#include "api/api_io.h"
#include "fit/optimize.h"
#include "pass/ranks.h"

#include <string.h>

/* ---- transform -------------------------------------------------------------- */

static void transform_result(const srs_transform_report *rep, srs_transform_result *r)
{
    memset(r, 0, sizeof *r);
    r->levels = rep->levels;
    r->vertices = rep->vertices;
    for (unsigned j = 1; j <= rep->levels && j <= SRS_CONTAINER_MAX_LEVELS; j++) {
        r->level[j].coefficients = rep->level[j].odd;
        for (int k = 0; k < 4; k++) r->level[j].frame_fallbacks[k] = rep->level[j].frame_fallback[k];
    }
    r->peak_ram = rep->peak_ram;
    r->peak_file = rep->peak_file;
    r->spills = rep->spills;
}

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
        if (opts->scheme != SRS_TRANSFORM_CLASSICAL && opts->scheme != SRS_TRANSFORM_OPTIMIZED)
            return srs_fail(ctx, SRS_E_ARG, "unknown transform scheme %d", opts->scheme);
        if (fn == srs_transform_forward &&
            (rc = srs_scheme_select(ctx, opts->scheme == SRS_TRANSFORM_OPTIMIZED ? SRS_SCHEME_OPTIMIZED
                                                                                 : SRS_SCHEME_CLASSICAL,
                                    &to)))
            return rc;
    }
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return rc;
    srs_out_state st;
    srs_sink sink;
    srs_transform_report rep;
    /* several processes with an FD output each (one file all of them see):
     * each writes its part at its offsets; any other output is written by
     * rank 0 alone, the others streaming their parts to it */
    srs_fd_psink ps = {ctx, out->type == SRS_OUTPUT_FD ? out->fd : -1};
    srs_psink pk = srs_psink_fd(&ps);
    if (srs_ranks_multi(ctx) && out->type == SRS_OUTPUT_FD) to.psink = &pk;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink))) rc = srs_out_end(&st, fn(ctx, f, sink, &to, &rep));
    srs_file_close(f);
    if (!rc && opts && opts->result) transform_result(&rep, opts->result);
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

