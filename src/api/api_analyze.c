/* api_analyze.c -- srs_analyze_mesh (srstream.h) over analyze.h: the
 * internal report copied into the public one, so that the internal types
 * can change. A file of its own: a static program that does not analyze
 * does not link the fits. */
#include "api/api_io.h"
#include "fit/analyze.h"

#include <math.h>
#include <string.h>

_Static_assert((int)SRS_TRANSFORM_CLASSICAL == SRS_AN_CLASSICAL &&
               (int)SRS_TRANSFORM_OPTIMIZED == SRS_AN_OPTIMIZED, "report indices are the schemes");

static void copy_fit(srs_analysis_fit *d, const srs_bfly_weights *w, const srs_lad2_result *f)
{
    d->a = w->a;
    d->b = w->b;
    d->c = w->c;
    d->objective = f->objective;
    d->objective_classical = f->objective_at_default;
    d->objective_optimum = f->objective_opt;
    d->certified = f->certified;
    d->flat = f->flat;
    d->unique = f->unique;
}

static void copy_report(const srs_analyze_report *r, srs_analysis *p)
{
    memset(p, 0, sizeof *p);
    p->levels = r->levels;
    p->vertices = r->vertices;
    p->base_vertices = r->base_vertices;
    p->base_faces = r->base_faces;
    p->diagonal = r->diag;
    p->step = r->step;
    p->bits = r->bits;
    for (unsigned j = 1; j <= r->levels && j <= SRS_CONTAINER_MAX_LEVELS; j++) {
        const srs_analyze_level *L = &r->level[j];
        srs_analysis_level *P = &p->level[j];
        P->count = L->count;
        P->optimizable = L->optimizable;
        for (int k = 0; k < 2; k++)
            for (int c = 0; c < 3; c++) {
                P->entropy[k][c] = L->s[k].entropy[c];
                P->l1[k][c] = L->s[k].l1[c];
                P->symbols[k][c] = L->s[k].symbols[c];
            }
        copy_fit(&P->alpha_n, &L->opt.alpha_n, &L->opt.fit_n);
        copy_fit(&P->alpha_t, &L->opt.alpha_t, &L->opt.fit_t);
        P->gamma_raw = L->opt.gamma.raw;
        P->gamma_significance = L->opt.gamma.significance;
        P->gamma_used = L->opt.gamma.gamma;
        P->gamma_reason = L->opt.gamma.reason;
        P->gamma_reason_name = srs_gamma_reason_name(L->opt.gamma.reason);
    }
    for (int k = 0; k < 2; k++) {
        p->total_bits[k] = r->total_bits[k];
        p->bits_per_vertex[k] = r->bpv[k];
    }
    p->reduction = r->reduction;
    p->base_bits = r->base_bits;
    p->side_bits = r->side_bits;
    p->peak_ram = r->xf[SRS_AN_OPTIMIZED].peak_ram;
    p->peak_file = r->xf[SRS_AN_OPTIMIZED].peak_file;
}

int srs_analyze_mesh(srs_ctx *ctx, const srs_input *in, const srs_analyze_options *opts,
                     srs_analysis *report)
{
    if (!report) return srs_api_null(ctx, "report");
    int rc = srs_api_begin_in(ctx, in);
    if (rc) return rc;
    srs_analyze_opts o;
    srs_analyze_defaults(&o);
    if (opts) {
        if (opts->step < 0 || !isfinite(opts->step) || (opts->step == 0 && opts->bits > 52))
            return srs_fail(ctx, SRS_E_ARG, "analyze: bad quantization (step %g, bits %u)", opts->step,
                            opts->bits);
        o.step = opts->step;
        if (opts->bits) o.bits = opts->bits;
    }
    srs_analyze_report *r = srs_malloc(ctx, sizeof *r);
    if (!r) return SRS_E_NOMEM;
    srs_file *f;
    if (!(rc = srs_in_open_file(ctx, in, NULL, &f))) {
        rc = srs_analyze(ctx, f, &o, r);
        srs_file_close(f);
    }
    if (!rc) copy_report(r, report);
    srs_free(ctx, r);
    return rc;
}
