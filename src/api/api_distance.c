/* api_distance.c -- srs_distance (srstream.h): two inputs, each a .srm
 * (its finest level) or a text mesh, measured with surfdist.h. */
#include "api/api_io.h"
#include "api/api_measure.h"
#include "container/container_fmt.h"
#include "measure/surfdist.h"
#include "convert/export.h"
#include "convert/import_ooc.h"
#include "convert/locality.h"
#include "core/budget.h"

#include <string.h>

/* ---- distance --------------------------------------------------------------- */

/* Does this look like a container? Damaged magics count, so that the
 * container reader names the damage. */
static int looks_like_container(const srs_in_bytes *b)
{
    const unsigned char *p = b->data;
    return b->len >= 4 && (p[0] & 0x7f) == (SRSF_MAGIC[0] & 0x7f) && !memcmp(p + 1, SRSF_MAGIC + 1, 3);
}

_Static_assert(SRS_DISTANCE_SAMPLES_MAX == SRS_SURFDIST_SAMPLES_MAX, "public and internal sample bounds agree");

void srs_api_distance_result(const srs_surfdist_result *r, srs_distance_result *out)
{
    memset(out, 0, sizeof *out);
    out->rms = r->rms;
    out->mean = r->mean;
    out->hausdorff = r->hausdorff;
    out->rms_ab = r->rms_ab;
    out->rms_ba = r->rms_ba;
    out->mean_ab = r->mean_ab;
    out->mean_ba = r->mean_ba;
    out->hausdorff_ab = r->haus_ab;
    out->hausdorff_ba = r->haus_ba;
    out->diagonal = r->diag;
    out->psnr = r->psnr;
    out->samples_a = r->samples_ab;
    out->samples_b = r->samples_ba;
    out->area_a = r->area_a;
    out->area_b = r->area_b;
}

/* One input's surface, its arrays in stores of the operation's pool
 * (spilled beyond the budget), whether read from a .srm or parsed from a
 * text mesh. */
typedef struct {
    srs_flatmesh m;
    srs_store pos, tri; /* m points into them */
} surface;

static void surface_free(srs_ctx *ctx, surface *s)
{
    srs_store_free(ctx, &s->pos);
    srs_store_free(ctx, &s->tri);
    memset(&s->m, 0, sizeof s->m);
}

/* The surface of one input: the finest level of a .srm (*level set, *srm
 * = 1), or a text mesh. */
static int load_surface(srs_ctx *ctx, const srs_input *in, srs_format format, srs_budget *bud, surface *s,
                        int *srm, unsigned *level)
{
    memset(s, 0, sizeof *s);
    srs_flatmesh *out = &s->m;
    srs_store_pool *pool = &bud->pool;
    srs_in_bytes b;
    int rc = srs_in_bytes_load_spooled(ctx, in, &b); /* a pipe goes to a temporary file, not RAM */
    if (rc) return rc;
    if (format == SRS_FORMAT_SRM || (format == SRS_FORMAT_AUTO && looks_like_container(&b))) {
        srs_file *f;
        rc = srs_in_open_file(ctx, in, &b, &f);
        if (!rc) rc = srs_file_require_kind(f, SRS_KIND_GEOMETRY);
        if (!rc) {
            *srm = 1;
            *level = srs_file_desc(f)->levels;
            rc = srs_file_flatmesh_pool(ctx, f, *level, pool, &s->pos, &s->tri, out);
        }
        srs_file_close(f);
    } else {
        srs_mesh_format fmt = SRS_FMT_AUTO;
        rc = srs_api_mesh_format(ctx, format, srs_api_input_path(in), &fmt);
        if (!rc) rc = srs_api_parse_mesh_pool(ctx, in, &b, fmt, bud, &s->pos, &s->tri, out);
    }
    srs_in_bytes_release(ctx, &b);
    return srs_api_name_failure(ctx, in, rc);
}

/* A text mesh is renumbered for locality (convert/locality.h) when the
 * operation may not fit the budget: about 256 bytes per vertex for both
 * meshes' arrays, BVHs and vertex tables (the bound import uses). The
 * sampling walks the faces in order and queries the other mesh's BVH near
 * the previous query, where a shuffled mesh would fault a page of the
 * spilled arrays and BVH for nearly every read. The same triangles, sampled
 * and measured the same way, give the same samples and distances; only the
 * order of the sums changes, so the results agree to rounding (about 1e-15
 * relative; docs/spec/DISTANCE.md). */
static int localize_large(srs_ctx *ctx, srs_budget *bud, surface *s)
{
    if (!ctx->testing.force_spill && s->m.nv <= ctx->limits.mem_budget / SRS_IMPORT_BYTES_PER_VERTEX)
        return SRS_OK;
    srs_local_mesh lm;
    /* two sorts at a time, an eighth of the budget each (as import does) */
    int rc = srs_mesh_localize(ctx, &bud->pool, (size_t)(ctx->limits.mem_budget / 8), &s->m, &lm);
    if (rc) return rc;
    surface_free(ctx, s);
    srs_store_free(ctx, &lm.vin);
    srs_store_free(ctx, &lm.fin);
    s->pos = lm.pos;
    s->tri = lm.tri;
    s->m = lm.m;
    return SRS_OK;
}

int srs_distance(srs_ctx *ctx, const srs_input *a, const srs_input *b, const srs_distance_options *opts,
                 srs_distance_result *result)
{
    int rc = srs_api_begin_in(ctx, a);
    if (!rc) rc = srs_input_check(ctx, b);
    if (rc) return rc;
    if (!result) return srs_api_null(ctx, "result");
    srs_distance_options o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    memset(result, 0, sizeof *result);
    surface sa, sb;
    memset(&sb, 0, sizeof sb);
    int srm_a = 0, srm_b = 0;
    unsigned level_a = 0, level_b = 0;
    srs_budget wk; /* the results do not depend on where the arrays live */
    srs_budget_begin(ctx, &wk);
    rc = load_surface(ctx, a, o.format_a, &wk, &sa, &srm_a, &level_a);
    if (!rc && !srm_a) rc = localize_large(ctx, &wk, &sa);
    if (!rc) rc = load_surface(ctx, b, o.format_b, &wk, &sb, &srm_b, &level_b);
    if (!rc && !srm_b) rc = localize_large(ctx, &wk, &sb);
    srs_flatmesh ma = sa.m, mb = sb.m;
    srs_surfdist_opts dopts = {o.samples, 0};
    srs_surfdist_result r;
    if (!rc) rc = srs_mesh_distance_pool(ctx, &wk.pool, &ma, &mb, &dopts, &r);
    if (!rc) {
        srs_api_distance_result(&r, result);
        result->vertices_a = ma.nv;
        result->faces_a = ma.nf;
        result->vertices_b = mb.nv;
        result->faces_b = mb.nf;
        result->srm_a = srm_a;
        result->srm_b = srm_b;
        result->level_a = level_a;
        result->level_b = level_b;
    }
    surface_free(ctx, &sa);
    surface_free(ctx, &sb);
    srs_budget_end(ctx, &wk);
    return rc;
}
