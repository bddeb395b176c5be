/* api_rd.c -- srs_rd and srs_plot_svg (srstream.h) over rd.h and svg.h:
 * the sweep's internal results are copied into the public structs, so that
 * rd.h can change without changing the ABI. */
#include "api/api_io.h"
#include "api/api_measure.h"
#include "measure/rd.h"
#include "measure/svg.h"
#include "pass/lift.h"

#include <string.h>

_Static_assert(SRS_RD_RATES_MAX == SRS_RD_MAX_RATES, "public and internal rate bounds agree");
_Static_assert(SRS_PLOT_MAX_SERIES == SRS_SVG_MAX_SERIES, "public and internal series bounds agree");
_Static_assert(SRS_PLOT_MAX_POINTS == SRS_SVG_MAX_POINTS, "public and internal point bounds agree");

void srs_rd_summary_free(srs_ctx *ctx, srs_rd_summary *summary)
{
    if (!ctx || !summary) return;
    for (unsigned s = 0; s < summary->ncurves && s < 3; s++) srs_free(ctx, summary->curves[s].samples);
    memset(summary, 0, sizeof *summary);
}

static int rd_opts(srs_ctx *ctx, const srs_rd_options *opts, srs_rd_opts *ro)
{
    srs_rd_defaults(ro);
    if (!opts) return SRS_OK;
    if (opts->rates) {
        ro->rates = opts->rates;
        ro->nrates = opts->nrates;
    } else if (opts->nrates) return srs_fail(ctx, SRS_E_ARG, "nrates %zu without rates", opts->nrates);
    if (opts->schemes & ~(unsigned)(SRS_RD_CLASSICAL | SRS_RD_OPTIMIZED | SRS_RD_AUTO))
        return srs_fail(ctx, SRS_E_ARG, "unknown scheme bits 0x%x", opts->schemes);
    ro->nschemes = 0;
    if (opts->schemes & SRS_RD_CLASSICAL) ro->schemes[ro->nschemes++] = SRS_SCHEME_CLASSICAL;
    if (opts->schemes & SRS_RD_OPTIMIZED) ro->schemes[ro->nschemes++] = SRS_SCHEME_OPTIMIZED;
    if (opts->schemes & SRS_RD_AUTO) ro->schemes[ro->nschemes++] = SRS_RD_SCHEME_AUTO;
    srs_encode_options eo;
    memset(&eo, 0, sizeof eo);
    eo.q = opts->q;
    eo.quant_bits = opts->quant_bits;
    eo.use_base_bits = opts->use_base_bits;
    eo.base_bits = opts->base_bits;
    int rc = srs_api_encode_opts(ctx, &eo, &ro->enc);
    ro->dist.samples = opts->samples;
    return rc;
}

static void copy_curve(const srs_rd_result *r, const srs_rd_series *se, srs_rd_curve *c)
{
    c->optimized = se->scheme == SRS_RD_SCHEME_AUTO ? -1 : se->scheme == SRS_SCHEME_OPTIMIZED;
    c->scheme = srs_rd_scheme_name(se->scheme);
    srs_api_encode_summary(&se->enc, &c->stream);
    for (size_t i = 0; i < r->nrates; i++) {
        const srs_rd_point *p = &se->points[i];
        srs_rd_sample *o = &c->samples[i];
        o->target_bpv = p->target_bpv;
        o->bytes = p->bytes;
        o->bpv = p->bpv;
        o->full = p->full;
        o->decoded = p->decoded;
        o->planes_done = p->planes_done;
        o->optimized = p->scheme == SRS_SCHEME_OPTIMIZED;
        uint32_t all = (uint32_t)((1ull << (r->levels < 31 ? r->levels + 1 : 32)) - 2);
        o->fitted_levels = p->fitted && p->fitted != all ? p->fitted : 0;
        srs_api_distance_result(&p->dist, &o->dist);
        o->dist.vertices_a = o->dist.vertices_b = r->vertices;
        o->dist.faces_a = o->dist.faces_b = r->faces;
        o->dist.srm_a = 1;
        o->dist.level_a = r->levels;
    }
}

int srs_rd(srs_ctx *ctx, const srs_input *in, const srs_rd_options *opts, srs_rd_summary *summary)
{
    int rc = srs_api_begin_in(ctx, in);
    if (rc) return rc;
    if (!summary) return srs_api_null(ctx, "summary");
    memset(summary, 0, sizeof *summary);
    srs_rd_opts ro;
    if ((rc = rd_opts(ctx, opts, &ro))) return rc;
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return srs_api_name_failure(ctx, in, rc);
    srs_rd_result r;
    rc = srs_rd_sweep(ctx, f, &ro, &r);
    srs_file_close(f);
    if (rc) return rc;
    summary->vertices = r.vertices;
    summary->faces = r.faces;
    summary->levels = r.levels;
    summary->diagonal = r.diag;
    summary->nrates = r.nrates;
    for (unsigned s = 0; s < r.nseries && !rc; s++) {
        srs_rd_curve *c = &summary->curves[s];
        if (!(c->samples = srs_calloc(ctx, r.nrates, sizeof *c->samples))) {
            rc = srs_fail(ctx, SRS_E_NOMEM, "rd: out of memory");
            break;
        }
        summary->ncurves = s + 1;
        copy_curve(&r, &r.series[s], c);
    }
    srs_rd_result_free(ctx, &r);
    if (rc) srs_rd_summary_free(ctx, summary);
    return rc;
}

int srs_plot_svg(srs_ctx *ctx, const srs_plot_options *opts, const srs_plot_series *series, size_t ns,
                 srs_output *out)
{
    int rc = srs_api_begin_out(ctx, out);
    if (rc) return rc;
    if (!opts) return srs_api_null(ctx, "plot options");
    if (!series && ns) return srs_api_null(ctx, "series");
    if (ns > SRS_PLOT_MAX_SERIES)
        return srs_fail(ctx, SRS_E_ARG, "%zu series: at most %d", ns, SRS_PLOT_MAX_SERIES);
    srs_svg_series s[SRS_PLOT_MAX_SERIES];
    for (size_t k = 0; k < ns; k++)
        s[k] = (srs_svg_series){series[k].label, series[k].n, series[k].x, series[k].y, series[k].dashed};
    srs_svg_plot p = {opts->title, opts->xlabel, opts->ylabel, opts->width, opts->height, opts->x_from_zero,
                      opts->y_from_zero};
    srs_out_state st;
    srs_sink sink;
    if ((rc = srs_out_begin(ctx, out, &st, &sink))) return rc;
    return srs_out_end(&st, srs_svg_write(ctx, &p, s, ns, sink));
}
