/* api.c -- the public operations of srstream.h: each one checks its
 * arguments, maps the public options onto a module's, and runs the module
 * between an input (api_io.h) and an output. */
#include "api/api_io.h"
#include "convert/import.h"
#include "convert/import_ooc.h"
#include "core/budget.h"
#include "convert/export.h"
#include "convert/gen.h"

#include <stdio.h>
#include <string.h>

_Static_assert((int)SRS_FILE_GEOMETRY == (int)SRS_KIND_GEOMETRY &&
               (int)SRS_FILE_WAVELET == (int)SRS_KIND_WAVELET,
               "public file kinds are the container's");
_Static_assert((int)SRS_FORMAT_OBJ == (int)SRS_FMT_OBJ && (int)SRS_FORMAT_PLY == (int)SRS_FMT_PLY &&
               (int)SRS_FORMAT_OFF == (int)SRS_FMT_OFF && (int)SRS_FORMAT_AUTO == (int)SRS_FMT_AUTO,
               "public mesh formats are meshio's");

static int start(srs_ctx *ctx)
{
    if (!ctx) return SRS_E_ARG;
    srs_clear_error(ctx);
    return SRS_OK;
}

int srs_api_begin(srs_ctx *ctx, const srs_input *in, const srs_output *out)
{
    int rc = start(ctx);
    if (!rc) rc = srs_input_check(ctx, in);
    if (!rc) rc = srs_output_check(ctx, out);
    return rc;
}

int srs_api_begin_in(srs_ctx *ctx, const srs_input *in)
{
    int rc = start(ctx);
    return rc ? rc : srs_input_check(ctx, in);
}

int srs_api_begin_out(srs_ctx *ctx, const srs_output *out)
{
    int rc = start(ctx);
    return rc ? rc : srs_output_check(ctx, out);
}

int srs_api_null(srs_ctx *ctx, const char *what)
{
    if (!ctx) return SRS_E_ARG;
    return srs_fail(ctx, SRS_E_ARG, "%s is NULL", what);
}

/* A public mesh format as meshio's; AUTO takes the extension of `name`
 * (when given), else stays AUTO (sniffed from the bytes). */
int srs_api_mesh_format(srs_ctx *ctx, srs_format format, const char *name, srs_mesh_format *fmt)
{
    if (format == SRS_FORMAT_AUTO) {
        *fmt = name ? srs_mesh_format_from_name(name) : SRS_FMT_AUTO;
        return SRS_OK;
    }
    if (format == SRS_FORMAT_OBJ || format == SRS_FORMAT_PLY || format == SRS_FORMAT_OFF) {
        *fmt = (srs_mesh_format)format;
        return SRS_OK;
    }
    return srs_fail(ctx, SRS_E_ARG, "format %d is not a mesh format (OBJ, PLY, OFF or AUTO)", (int)format);
}

const char *srs_api_input_path(const srs_input *in)
{
    return in->type == SRS_INPUT_PATH ? in->path : NULL;
}

static int name_parse_failure(srs_ctx *ctx, const srs_input *in, int rc)
{
    if (rc && in->type == SRS_INPUT_PATH) {
        char why[sizeof ctx->msg];
        memcpy(why, ctx->msg, sizeof why);
        srs_fail(ctx, rc, "%s: %s", in->path, why);
    }
    return rc;
}

/* Parses a text mesh input; the message gets the input's name. */
int srs_api_parse_mesh(srs_ctx *ctx, const srs_input *in, const srs_in_bytes *b, srs_mesh_format fmt,
                       srs_flatmesh *mesh)
{
    return name_parse_failure(ctx, in, srs_mesh_parse(ctx, b->data, b->len, fmt, mesh));
}

int srs_api_parse_mesh_pool(srs_ctx *ctx, const srs_input *in, const srs_in_bytes *b, srs_mesh_format fmt,
                            srs_budget *bud, srs_store *pos, srs_store *tri, srs_flatmesh *mesh)
{
    int slot = !bud->maps[0] ? 0 : !bud->maps[1] ? 1 : -1;
    srs_budget_add_map(bud, b->map, b->len);
    int rc = srs_mesh_parse_pool(ctx, b->data, b->len, fmt, &bud->pool, pos, tri, mesh);
    if (slot >= 0 && bud->maps[slot]) { /* the caller releases the text next */
        srs_rss_guard_remove(bud->pool.guard, bud->maps[slot]);
        bud->maps[slot] = NULL;
    }
    return name_parse_failure(ctx, in, rc);
}

/* ---- import ----------------------------------------------------------------- */

int srs_import(srs_ctx *ctx, const srs_input *in, srs_format format, const srs_import_options *opts,
               srs_output *out)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    srs_import_options o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    srs_mesh_format fmt = SRS_FMT_AUTO;
    if ((rc = srs_api_mesh_format(ctx, format, srs_api_input_path(in), &fmt))) return rc;
    srs_import_opts io = {o.max_levels, o.float32 ? 4 : 8, o.zstd_level, o.faces_per_block,
                          !o.drop_orig_index};
    /* within the budget (docs/spec/MESHIO.md, "Out of core"): a pipe is
     * spooled to a temporary file, the mapped text streamed into the
     * operation's pool, and the import goes out of core when it would not fit */
    srs_budget bud;
    srs_budget_begin(ctx, &bud);
    srs_in_bytes b;
    rc = srs_in_bytes_load_spooled(ctx, in, &b);
    srs_flatmesh mesh;
    srs_store pos, tri;
    memset(&mesh, 0, sizeof mesh);
    srs_store_alloc(ctx, &bud.pool, 0, &pos);
    tri = pos;
    if (!rc) {
        rc = srs_api_parse_mesh_pool(ctx, in, &b, fmt, &bud, &pos, &tri, &mesh);
        srs_in_bytes_release(ctx, &b); /* the parsed mesh no longer needs the text */
    }
    srs_import_stage stage;
    memset(&stage, 0, sizeof stage);
    srs_out_state st;
    srs_sink sink;
    srs_import_report rep;
    if (!rc) rc = srs_import_stage_begin(ctx, &bud.pool, &mesh, &pos, &tri, &stage);
    if (!rc && !(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, srs_import_stage_write(ctx, &stage, fmt, &io, sink, &rep));
    unsigned dropped = mesh.dropped;
    srs_import_stage_end(ctx, &stage);
    srs_store_free(ctx, &pos);
    srs_store_free(ctx, &tri);
    srs_budget_end(ctx, &bud);
    if (!rc && o.result) {
        srs_import_result *r = o.result;
        memset(r, 0, sizeof *r);
        r->vertices = rep.vertices;
        r->levels = rep.levels;
        r->base_vertices = rep.nv0;
        r->base_faces = rep.nf0;
        snprintf(r->hierarchy, sizeof r->hierarchy, "%s", rep.choice);
        snprintf(r->why, sizeof r->why, "%s", rep.why);
        r->dropped = dropped;
    }
    return rc;
}

/* ---- export ----------------------------------------------------------------- */

int srs_export(srs_ctx *ctx, const srs_input *in, const srs_export_options *opts, srs_output *out)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    srs_export_options o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    srs_export_opts eo = {.level = o.level, .format = SRS_FMT_OBJ, .binary = o.binary,
                          .original_order = o.original_order, .ply_float64 = o.ply_float64,
                          .shuffled = o.shuffled_order, .seed = o.shuffle_seed};
    if ((rc = srs_api_mesh_format(ctx, o.format, out->type == SRS_OUTPUT_PATH ? out->path : NULL, &eo.format)))
        return rc;
    if (eo.format == SRS_FMT_AUTO) eo.format = SRS_FMT_OBJ;
    if (eo.binary && eo.format != SRS_FMT_PLY)
        return srs_fail(ctx, SRS_E_ARG, "binary output is for PLY only");
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return rc;
    if (!o.use_level) eo.level = srs_file_desc(f)->levels;
    srs_out_state st;
    srs_sink sink;
    if (!(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, srs_export_mesh(ctx, f, &eo, sink));
    srs_file_close(f);
    return rc;
}

/* ---- generate --------------------------------------------------------------- */

static void gen_params(const srs_generate_options *o, srs_gen_params *p)
{
    srs_gen_defaults(p);
    if (o->base) {
        p->base = o->base;
    } else if (o->base_positions) {
        p->base = NULL;
        p->base_nv = o->base_vertices;
        p->base_nf = o->base_faces;
        p->base_pos = o->base_positions;
        p->base_tri = o->base_triangles;
    }
    if (o->levels || o->exact) p->levels = o->levels;
    p->refine = o->butterfly ? SRS_REFINE_BUTTERFLY : SRS_REFINE_LINEAR;
    p->detail = o->detail;
    if (o->seed || o->exact) p->seed = o->seed;
    if (o->amplitude > 0 || (o->exact && o->amplitude == 0)) p->amplitude = o->amplitude;
    else if (o->amplitude < 0) p->amplitude = 0;
    p->octaves = o->octaves;
    p->scalar = o->float32 ? 4 : 8;
    p->zstd_level = o->zstd_level;
    p->faces_per_block = o->faces_per_block;
}

int srs_generate(srs_ctx *ctx, const srs_generate_options *opts, srs_output *out)
{
    int rc = srs_api_begin_out(ctx, out);
    if (rc) return rc;
    srs_generate_options o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    if (!o.base && o.base_positions && (!o.base_triangles || !o.base_faces))
        return srs_fail(ctx, SRS_E_ARG, "a given base mesh needs base_triangles and base_faces");
    srs_gen_params p;
    gen_params(&o, &p);
    srs_gen *g;
    if ((rc = srs_gen_create(ctx, &p, &g))) return rc;
    uint32_t nf = srs_gen_mesh(g)->nf;
    if (nf > ctx->limits.max_base_faces) {
        rc = srs_fail(ctx, SRS_E_LIMIT, "base mesh has %u faces (limit %u, max_base_faces)", nf,
                      ctx->limits.max_base_faces);
    } else {
        srs_out_state st;
        srs_sink sink;
        if (!(rc = srs_out_begin(ctx, out, &st, &sink))) rc = srs_out_end(&st, srs_gen_write_to(g, sink));
    }
    if (!rc && o.result) {
        const srs_basemesh *m = srs_gen_mesh(g);
        srs_generate_result *r = o.result;
        memset(r, 0, sizeof *r);
        r->levels = p.levels;
        r->vertices = srs_level_vertex_count(m, p.levels);
        r->faces = (uint64_t)m->nf << (2 * p.levels);
        r->base_vertices = m->nv;
        r->base_faces = m->nf;
    }
    srs_gen_free(g);
    return rc;
}

/* ---- info and verify -------------------------------------------------------- */

static int info_or_verify(srs_ctx *ctx, const srs_input *in, int verify, srs_file_summary *summary)
{
    int rc = srs_api_begin_in(ctx, in);
    if (rc) return rc;
    srs_file *f;
    if ((rc = srs_in_open_file(ctx, in, NULL, &f))) return rc;
    if (verify) rc = srs_file_verify(f);
    if (!rc && summary) {
        srs_api_summarize(f, verify, summary);
        summary->spooled |= srs_in_copied(in);
    }
    srs_file_close(f);
    return rc;
}

int srs_info(srs_ctx *ctx, const srs_input *in, srs_file_summary *summary)
{
    if (!summary) return srs_api_null(ctx, "summary");
    return info_or_verify(ctx, in, 0, summary);
}

int srs_verify(srs_ctx *ctx, const srs_input *in, srs_file_summary *summary)
{
    return info_or_verify(ctx, in, 1, summary);
}

