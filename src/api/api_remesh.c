/* api_remesh.c -- srs_remesh (srstream.h): parse, remesh.h, report. */
#include "api/api_io.h"
#include "remesh/remesh.h"

#include <string.h>

int srs_remesh(srs_ctx *ctx, const srs_input *in, srs_format format, const srs_remesh_options *opts,
               srs_output *out, srs_remesh_report *report)
{
    int rc = srs_api_begin(ctx, in, out);
    if (rc) return rc;
    if (report) memset(report, 0, sizeof *report);
    if (!opts) return srs_api_null(ctx, "options");
    srs_mesh_format fmt = SRS_FMT_AUTO;
    if ((rc = srs_api_mesh_format(ctx, format, srs_api_input_path(in), &fmt))) return rc;
    srs_remesh_opts ro = {.levels = opts->levels,
                          .base_faces = opts->base_faces,
                          .base_error = opts->base_error,
                          .weld_eps = opts->weld,
                          .relax_iters = opts->relax_iters,
                          .no_relax = opts->no_relax,
                          .scalar = opts->float32 ? 4 : 8,
                          .zstd_level = opts->zstd_level,
                          .measure = !opts->no_measure,
                          .butterfly = opts->butterfly};
    srs_in_bytes b;
    srs_flatmesh mesh;
    memset(&mesh, 0, sizeof mesh);
    if ((rc = srs_in_bytes_load(ctx, in, &b))) return rc;
    rc = srs_api_parse_mesh(ctx, in, &b, fmt, &mesh);
    srs_in_bytes_release(ctx, &b);
    srs_remesh_info ri;
    memset(&ri, 0, sizeof ri);
    srs_out_state st;
    srs_sink sink;
    if (!rc && !(rc = srs_out_begin(ctx, out, &st, &sink)))
        rc = srs_out_end(&st, srs_remesh_flatmesh(ctx, &mesh, &ro, sink, &ri));
    srs_flatmesh_free(ctx, &mesh);
    if (!rc && report) {
        report->input_vertices = ri.in_vertices;
        report->input_faces = ri.in_faces;
        report->welded_vertices = ri.welded;
        report->dropped_faces = ri.dropped_faces;
        report->genus = ri.genus;
        report->boundary_loops = ri.boundary_loops;
        report->components = ri.components;
        report->base_vertices = ri.base_vertices;
        report->base_faces = ri.base_faces;
        report->base_flips = ri.base_flips;
        report->base_min_angle = ri.base_min_angle;
        report->base_off_surface = ri.base_off_surface;
        report->tries = ri.tries;
        report->gap = ri.gap;
        report->levels = ri.levels;
        report->vertices = ri.out_vertices;
        report->faces = ri.out_faces;
        report->ray_hits = ri.ray_hits;
        report->closest_point_fallbacks = ri.ray_fallbacks;
        report->flipped_faces = ri.flipped_faces;
        report->measured = ri.measured;
        report->rms = ri.rms;
        report->hausdorff = ri.hausdorff;
        report->diagonal = ri.diag;
        report->psnr = ri.psnr;
        report->butterfly = ri.butterfly;
        report->relax = ri.relax;
    }
    return rc;
}
