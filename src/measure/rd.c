/* rd.c -- the rate-distortion sweep of rd.h: one embedded stream per
 * scheme, prefixes decoded through a temporary geometry file, each measured
 * against the original. */
#include "measure/rd.h"
#include "measure/choose.h"
#include "pass/lift.h"
#include "convert/export.h"

#include <math.h>
#include <string.h>
#include <unistd.h>

static const double default_rates[] = {0.25, 0.5, 1, 1.5, 2, 3, 4, 6, 8};

size_t srs_rd_default_rates(const double **rates)
{
    *rates = default_rates;
    return sizeof default_rates / sizeof default_rates[0];
}

void srs_rd_defaults(srs_rd_opts *o)
{
    memset(o, 0, sizeof *o);
    o->nrates = srs_rd_default_rates(&o->rates);
    o->schemes[0] = SRS_SCHEME_CLASSICAL;
    o->schemes[1] = SRS_SCHEME_OPTIMIZED;
    o->nschemes = 2;
    srs_encode_defaults(&o->enc);
}

const char *srs_rd_scheme_name(int scheme)
{
    return scheme == SRS_SCHEME_CLASSICAL   ? "classical"
           : scheme == SRS_SCHEME_OPTIMIZED ? "optimized"
           : scheme == SRS_RD_SCHEME_AUTO   ? "auto"
                                            : "?";
}

void srs_rd_result_free(srs_ctx *ctx, srs_rd_result *res)
{
    if (!res) return;
    for (unsigned s = 0; s < res->nseries; s++) srs_free(ctx, res->series[s].points);
    memset(res, 0, sizeof *res);
}

static int check_opts(srs_ctx *ctx, const srs_rd_opts *o)
{
    if (o->nrates == 0 || !o->rates) return srs_fail(ctx, SRS_E_ARG, "rd: no rate given");
    if (o->nrates > SRS_RD_MAX_RATES)
        return srs_fail(ctx, SRS_E_ARG, "rd: %zu rates (at most %d)", o->nrates, SRS_RD_MAX_RATES);
    for (size_t i = 0; i < o->nrates; i++)
        if (!(o->rates[i] > 0) || !isfinite(o->rates[i]))
            return srs_fail(ctx, SRS_E_ARG, "rd: rate %zu (%g bits per vertex) is not positive and finite", i + 1,
                            o->rates[i]);
    if (o->nschemes > SRS_RD_MAX_SCHEMES)
        return srs_fail(ctx, SRS_E_ARG, "rd: %u schemes (at most %d)", o->nschemes, SRS_RD_MAX_SCHEMES);
    for (unsigned s = 0; s < o->nschemes; s++) {
        if (o->schemes[s] != SRS_SCHEME_CLASSICAL && o->schemes[s] != SRS_SCHEME_OPTIMIZED &&
            o->schemes[s] != SRS_RD_SCHEME_AUTO)
            return srs_fail(ctx, SRS_E_ARG, "rd: unknown scheme %d", o->schemes[s]);
        for (unsigned t = 0; t < s; t++)
            if (o->schemes[t] == o->schemes[s])
                return srs_fail(ctx, SRS_E_ARG, "rd: scheme %s given twice", srs_rd_scheme_name(o->schemes[s]));
    }
    return SRS_OK;
}

/* ---- one point ---------------------------------------------------------- */

static void point_undecoded(srs_rd_point *pt)
{
    memset(&pt->dist, 0, sizeof pt->dist);
    pt->dist.rms = pt->dist.mean = pt->dist.hausdorff = pt->dist.psnr = NAN;
    pt->dist.rms_ab = pt->dist.rms_ba = pt->dist.mean_ab = pt->dist.mean_ba = NAN;
    pt->dist.haus_ab = pt->dist.haus_ba = NAN;
}

/* The first `bytes` bytes of the stream in st (at most its length). */
static int measure_prefix(srs_ctx *ctx, const srs_rd_opts *o, const srs_flatmesh *orig, unsigned levels,
                          const srs_mem_sink *st, const srs_encode_report *er, uint64_t nv, uint64_t bytes,
                          srs_rd_point *pt)
{
    memset(pt, 0, sizeof *pt);
    pt->bytes = bytes;
    pt->full = pt->bytes == st->len;
    pt->bpv = 8.0 * (double)pt->bytes / (double)nv;
    if (pt->bytes < er->header_bytes + er->base_bytes) {
        point_undecoded(pt);
        return SRS_OK;
    }
    srs_flatmesh dec = {0, 0, NULL, NULL, 0};
    srs_decode_report drep;
    int rc = srs_decode_flatmesh(ctx, st->p, pt->bytes, levels, &dec, &drep);
    if (!rc) rc = srs_mesh_distance(ctx, orig, &dec, &o->dist, &pt->dist);
    srs_flatmesh_free(ctx, &dec);
    pt->decoded = !rc;
    pt->planes_done = drep.planes_done;
    return rc;
}

static int measure_point(srs_ctx *ctx, const srs_rd_opts *o, const srs_flatmesh *orig, unsigned levels,
                         const srs_mem_sink *st, const srs_encode_report *er, uint64_t nv, double target,
                         srs_rd_point *pt)
{
    double want = floor(target * (double)nv / 8);
    int rc = measure_prefix(ctx, o, orig, levels, st, er, nv, want >= (double)st->len ? st->len : (uint64_t)want, pt);
    pt->target_bpv = target;
    return rc;
}

/* One rate of the auto series: encode's choice within the budget, decoded
 * whole and measured. A budget below header and base mesh leaves the point
 * undecoded, with bytes the floor. */
static int auto_point(srs_ctx *ctx, srs_file *srm, const srs_rd_opts *o, const srs_flatmesh *orig,
                      unsigned levels, uint64_t nv, double target, srs_rd_point *pt, srs_encode_report *er)
{
    static const int both[2] = {SRS_SCHEME_CLASSICAL, SRS_SCHEME_OPTIMIZED};
    srs_encode_opts eo = o->enc;
    double want = floor(target * (double)nv / 8);
    eo.max_bytes = want >= 1 ? (uint64_t)want : 1; /* 0 would mean no budget */
    srs_mem_sink st = {ctx, NULL, 0, 0};
    srs_sink sink = {srs_mem_write, &st};
    srs_encode_report rep;
    memset(&rep, 0, sizeof rep);
    srs_choice ch;
    memset(&ch, 0, sizeof ch);
    ch.scheme = SRS_SCHEME_CLASSICAL;
    int rc = nv <= SRS_CHOOSE_VERTICES_MAX
                 ? srs_choose_encode(ctx, srm, both, 2, &eo, &o->dist, sink, &rep, &ch)
                 : srs_codec_encode_file(ctx, srm, SRS_SCHEME_CLASSICAL, &eo, sink, &rep);
    if (rc == SRS_E_ARG && rep.min_bytes && eo.max_bytes < rep.min_bytes) { /* the base does not fit */
        srs_clear_error(ctx);
        memset(pt, 0, sizeof *pt);
        pt->target_bpv = target;
        pt->bytes = eo.max_bytes;
        pt->bpv = 8.0 * (double)pt->bytes / (double)nv;
        pt->scheme = SRS_RD_SCHEME_AUTO;
        point_undecoded(pt);
        srs_free(ctx, st.p);
        return SRS_OK;
    }
    if (!rc) rc = measure_prefix(ctx, o, orig, levels, &st, &rep, nv, st.len, pt);
    if (!rc) {
        pt->target_bpv = target;
        pt->full = !rep.truncated;
        pt->scheme = ch.scheme;
        pt->fitted = ch.fitted;
        *er = rep;
    }
    srs_free(ctx, st.p);
    return rc;
}

static int sweep_scheme(srs_ctx *ctx, srs_file *srm, const srs_rd_opts *o, const srs_flatmesh *orig,
                        uint64_t nv, srs_rd_series *se, srs_meter *pm)
{
    unsigned levels = srs_file_desc(srm)->levels;
    if (se->scheme == SRS_RD_SCHEME_AUTO) {
        int rc = SRS_OK;
        double top = -1;
        for (size_t i = 0; i < o->nrates && !rc; i++) {
            srs_encode_report er;
            memset(&er, 0, sizeof er);
            if (!(rc = auto_point(ctx, srm, o, orig, levels, nv, o->rates[i], &se->points[i], &er))) {
                if (se->points[i].decoded && o->rates[i] > top) {
                    top = o->rates[i];
                    se->enc = er;
                }
                srs_meter_add(pm, 1);
            }
        }
        return rc;
    }
    srs_encode_opts eo = o->enc;
    eo.max_bytes = 0;
    srs_mem_sink st = {ctx, NULL, 0, 0};
    srs_sink sink = {srs_mem_write, &st};
    int rc = srs_codec_encode_file(ctx, srm, se->scheme, &eo, sink, &se->enc);
    for (size_t i = 0; i < o->nrates && !rc; i++)
        if (!(rc = measure_point(ctx, o, orig, levels, &st, &se->enc, nv, o->rates[i], &se->points[i]))) {
            se->points[i].scheme = se->scheme;
            srs_meter_add(pm, 1);
        }
    srs_free(ctx, st.p);
    return rc;
}

int srs_rd_sweep(srs_ctx *ctx, srs_file *srm, const srs_rd_opts *o, srs_rd_result *res)
{
    srs_rd_opts op;
    memset(res, 0, sizeof *res);
    if (o) op = *o;
    else srs_rd_defaults(&op);
    if (!op.rates) op.nrates = srs_rd_default_rates(&op.rates);
    if (!op.nschemes) {
        op.schemes[0] = SRS_SCHEME_CLASSICAL;
        op.schemes[1] = SRS_SCHEME_OPTIMIZED;
        op.nschemes = 2;
    }
    o = &op;
    int rc = check_opts(ctx, o);
    if (!rc) rc = srs_file_require_kind(srm, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    const srs_basemesh *m = srs_file_mesh(srm);
    res->levels = srs_file_desc(srm)->levels;
    res->vertices = srs_level_vertex_count(m, res->levels);
    res->nrates = o->nrates;
    srs_flatmesh orig = {0, 0, NULL, NULL, 0};
    if ((rc = srs_file_flatmesh(ctx, srm, res->levels, &orig))) return rc;
    res->faces = orig.nf;
    srs_meter pm; /* rate points measured, of every scheme; each shows its own stages too */
    srs_meter_begin(&pm, ctx, "rd points", (uint64_t)o->nschemes * o->nrates);
    for (unsigned s = 0; s < o->nschemes && !rc; s++) {
        srs_rd_series *se = &res->series[s];
        se->scheme = o->schemes[s];
        res->nseries = s + 1;
        if (!(se->points = srs_calloc(ctx, o->nrates, sizeof *se->points)))
            rc = srs_fail(ctx, SRS_E_NOMEM, "rd: out of memory");
        else
            rc = sweep_scheme(ctx, srm, o, &orig, res->vertices, se, &pm);
    }
    if (!rc) srs_meter_end(&pm);
    srs_flatmesh_free(ctx, &orig);
    if (!rc) rc = srs_geometry_diag(ctx, srm, &res->diag);
    if (rc) srs_rd_result_free(ctx, res);
    return rc;
}
