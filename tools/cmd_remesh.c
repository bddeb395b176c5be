/* cmd_remesh.c -- `srstream remesh IN -o OUT.srm --levels N`: any triangle
 * mesh to a semi-regular one, with its distance to the input. */
#include "cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CMD "remesh"

static const char remesh_help[] =
    "usage: srstream remesh IN.{obj,ply,off}|- -o OUT.srm|- --levels N\n"
    "                       [--base-faces F | --base-error E] [--weld EPS]\n"
    "                       [--predict midpoint|butterfly] [--relax K | --no-relax]\n"
    "                       [--f32] [--zstd[=L]] [--no-measure] [--mem SIZE] [--json]\n"
    "Remeshes a triangle mesh (polygons are triangulated) into a semi-regular\n"
    "mesh: a base mesh by quadric simplification with the input's genus,\n"
    "boundary loops and components, refined N times by 1-to-4 subdivision with\n"
    "every new vertex on the input surface. Reports the base, the placement and\n"
    "the surface distance to the input (RMS, Hausdorff, PSNR on the input's\n"
    "bounding-box diagonal). Method: docs/spec/REMESH.md.\n"
    "  --levels N       subdivision levels, 1..10 (required)\n"
    "  --base-faces F   target base faces [1 % of the input's, at least 8]\n"
    "  --base-error E   simplify while within E (fraction of the diagonal) instead\n"
    "  --weld EPS       merge vertices in the same cell of size EPS first\n"
    "                   [exact duplicates only]\n"
    "  --predict P      where a new vertex starts before it is moved onto the input:\n"
    "                   midpoint (of its parent edge) or butterfly (the Butterfly\n"
    "                   rule on the previous level) [midpoint]; where it leaves\n"
    "                   folds: the other, then both at half the --relax sweeps,\n"
    "                   then both unrelaxed (so too, measured, while over 0.45 %\n"
    "                   of the diagonal from the input: the nearest is kept)\n"
    "  --relax K        tangential relaxation sweeps per level [4]; --no-relax: none\n"
    "  --f32            float32 coordinates; --zstd[=L] compressed blocks [L = 3]\n"
    "  --no-measure     skip the surface distance\n"
    "  --mem SIZE       working memory, e.g. 512M [256M]; the remesh holds the input\n"
    "                   in memory, and a budget under its need is refused at the\n"
    "                   start with the size needed\n"
    "  --format srm     the output is a .srm whatever its name\n"
    "  --json           the report as one JSON object on stdout (needs -o FILE)\n";

static int parse_double(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (!*s || *end || !isfinite(v) || v < 0) return -1;
    *out = v;
    return 0;
}

static void print_json(const char *in, const char *out, const srs_remesh_report *r)
{
    printf("{\"command\": \"remesh\", \"input\": ");
    cli_json_str(stdout, in);
    printf(", \"output\": ");
    cli_json_str(stdout, out);
    printf(", \"input_vertices\": %llu, \"input_faces\": %llu, \"welded_vertices\": %llu, \"dropped_faces\": %llu",
           (unsigned long long)r->input_vertices, (unsigned long long)r->input_faces,
           (unsigned long long)r->welded_vertices, (unsigned long long)r->dropped_faces);
    printf(", \"genus\": %d, \"boundary_loops\": %u, \"components\": %u", r->genus, r->boundary_loops,
           r->components);
    printf(", \"base_vertices\": %u, \"base_faces\": %u, \"base_flips\": %u, \"base_min_angle\": %.6g",
           r->base_vertices, r->base_faces, r->base_flips, r->base_min_angle);
    printf(", \"base_off_surface\": %u, \"tries\": %u, \"gap_per_diagonal\": %.17g", r->base_off_surface, r->tries, r->gap);
    printf(", \"levels\": %u, \"predict\": \"%s\", \"relax\": %u, \"vertices\": %llu, \"faces\": %llu",
           r->levels, r->butterfly ? "butterfly" : "midpoint", r->relax, (unsigned long long)r->vertices,
           (unsigned long long)r->faces);
    printf(", \"ray_hits\": %llu, \"closest_point_fallbacks\": %llu, \"flipped_faces\": %llu",
           (unsigned long long)r->ray_hits, (unsigned long long)r->closest_point_fallbacks,
           (unsigned long long)r->flipped_faces);
    if (r->measured) {
        printf(", \"rms\": %.17g, \"hausdorff\": %.17g, \"diagonal\": %.17g", r->rms, r->hausdorff, r->diagonal);
        if (isinf(r->psnr)) printf(", \"psnr\": null");
        else printf(", \"psnr\": %.17g", r->psnr);
        printf(", \"hausdorff_per_diagonal\": %.17g", r->hausdorff / r->diagonal);
    }
    printf("}\n");
}

static void print_text(const srs_remesh_report *r)
{
    FILE *o = stderr;
    fprintf(o, "input   %llu vertices, %llu faces (%llu vertices welded, %llu degenerate faces dropped); "
               "genus %d, %u boundary %s, %u %s\n",
            (unsigned long long)r->input_vertices, (unsigned long long)r->input_faces,
            (unsigned long long)r->welded_vertices, (unsigned long long)r->dropped_faces, r->genus,
            r->boundary_loops, cli_plural(r->boundary_loops, "loop", "loops"), r->components,
            cli_plural(r->components, "component", "components"));
    fprintf(o, "base    %u vertices, %u faces, %u edge flips, smallest angle %.2f deg, %u faces off the input normal; try %u\n",
            r->base_vertices, r->base_faces, r->base_flips, r->base_min_angle, r->base_off_surface, r->tries);
    fprintf(o, "levels  %u (%s prediction, relax %u): %llu vertices, %llu faces; %llu placed along the normal, "
               "%llu by closest point; %llu faces flipped\n",
            r->levels, r->butterfly ? "butterfly" : "midpoint", r->relax, (unsigned long long)r->vertices,
            (unsigned long long)r->faces,
            (unsigned long long)r->ray_hits, (unsigned long long)r->closest_point_fallbacks,
            (unsigned long long)r->flipped_faces);
    if (r->measured)
        fprintf(o, "distance RMS %.6g, Hausdorff %.6g (%.4f %% of the diagonal %.6g), PSNR %.2f dB\n", r->rms,
                r->hausdorff, 100 * r->hausdorff / r->diagonal, r->diagonal, r->psnr);
}

int cmd_remesh(int argc, char **argv)
{
    const char *val, *inpath = NULL, *outpath = NULL;
    int json = 0, have_levels = 0, out_fmt = 0;
    uint64_t mem = 0;
    srs_remesh_options opts;
    memset(&opts, 0, sizeof opts);
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        double d;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(remesh_help, stdout); return CLI_OK; }
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (!strcmp(argv[i], "--f32")) opts.float32 = 1;
        else if (!strcmp(argv[i], "--no-relax")) opts.no_relax = 1;
        else if (!strcmp(argv[i], "--no-measure")) opts.no_measure = 1;
        else if (!strcmp(argv[i], "--zstd")) opts.zstd_level = 3;
        else if (!strncmp(argv[i], "--zstd=", 7)) {
            if (cli_parse_u64(argv[i] + 7, 0, &u) || u < 1 || u > 22) return cli_usage(CMD, "--zstd needs a level 1..22");
            opts.zstd_level = (int)u;
        } else if ((m = cli_opt(argc, argv, &i, "-o", &val)) || (m = cli_opt(argc, argv, &i, "--output", &val))) {
            if (m < 0) return cli_usage(CMD, "-o needs a file name");
            outpath = val;
        } else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m < 0 || strcmp(val, "srm")) return cli_usage(CMD, "--format takes srm (the one format remesh writes)");
            out_fmt = 1;
        } else if ((m = cli_opt(argc, argv, &i, "--levels", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u < 1 || u > 10) return cli_usage(CMD, "--levels needs a number 1..10");
            opts.levels = (unsigned)u;
            have_levels = 1;
        } else if ((m = cli_opt(argc, argv, &i, "--base-faces", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u < 4 || u > UINT32_MAX)
                return cli_usage(CMD, "--base-faces needs a number >= 4");
            opts.base_faces = u;
        } else if ((m = cli_opt(argc, argv, &i, "--base-error", &val))) {
            if (m < 0 || parse_double(val, &d) || d <= 0 || d >= 1) return cli_usage(CMD, "--base-error needs a number in (0, 1)");
            opts.base_error = d;
        } else if ((m = cli_opt(argc, argv, &i, "--weld", &val))) {
            if (m < 0 || parse_double(val, &d)) return cli_usage(CMD, "--weld needs a distance >= 0");
            opts.weld = d;
        } else if ((m = cli_opt(argc, argv, &i, "--predict", &val))) {
            if (m < 0 || (strcmp(val, "butterfly") && strcmp(val, "midpoint")))
                return cli_usage(CMD, "--predict takes midpoint or butterfly");
            opts.butterfly = !strcmp(val, "butterfly");
        } else if ((m = cli_opt(argc, argv, &i, "--mem", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &mem) || mem == 0) return cli_usage(CMD, "--mem needs a size such as 512M or 2G");
        } else if ((m = cli_opt(argc, argv, &i, "--relax", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u < 1 || u > 100) return cli_usage(CMD, "--relax needs a number 1..100");
            opts.relax_iters = (unsigned)u;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage(CMD, "unknown option '%s'", argv[i]);
        else if (!inpath) inpath = argv[i];
        else if (!outpath) return cli_guard_second_input(CMD, argv[i]);
        else return cli_usage(CMD, "more than one input");
    }
    if (!inpath) return cli_usage(CMD, "needs an input mesh");
    if (!outpath) return cli_usage(CMD, "needs an output: -o OUT.srm");
    if (!have_levels) return cli_usage(CMD, "needs --levels N");
    if (opts.base_faces && opts.base_error > 0) return cli_usage(CMD, "--base-faces and --base-error exclude each other");
    int rc = cli_json_check(CMD, json, outpath);
    if (rc || (rc = cli_guard_output(CMD, outpath, "srm", out_fmt))) return rc;
    if ((rc = cli_guard_input(CMD, inpath, CLI_WANT_MESH))) return rc;
    cli_out o = CLI_OUT_CLOSED;
    if ((rc = cli_out_open(CMD, outpath, 1, &o))) return rc;
    srs_ctx *ctx = cli_ctx();
    if (!ctx) {
        cli_out_abort(&o);
        return cli_errorf(CMD, "out of memory");
    }
    if (mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = mem;
        srs_ctx_set_limits(ctx, &l);
    }
    srs_input in = strcmp(inpath, "-") ? srs_input_path(inpath) : srs_input_fd(0);
    srs_output out = srs_output_fd(o.fd);
    srs_remesh_report r;
    if (srs_remesh(ctx, &in, SRS_FORMAT_AUTO, &opts, &out, &r)) {
        rc = cli_error(CMD, ctx);
        cli_out_abort(&o);
    } else if ((rc = cli_out_commit(CMD, &o)) == CLI_OK) {
        cli_progress_end();
        if (json) print_json(inpath, outpath, &r);
        else if (!cli_g.quiet) print_text(&r);
        if (fflush(stdout) != 0) rc = cli_errorf(CMD, "cannot write the output");
    }
    srs_ctx_free(ctx);
    return rc;
}
