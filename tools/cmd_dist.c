/* cmd_dist.c -- `srstream dist A B`: surface distance and PSNR between two meshes. */
#include "cli.h"
#include "cli_input.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define CMD "dist"

static const char dist_help[] =
    "usage: srstream dist A B [--samples N] [--json] [-T N] [--mem SIZE]\n"
    "Symmetric surface distance between two triangle meshes (.obj .ply .off, or\n"
    ".srm: its finest level), by area-weighted sampling of each surface against\n"
    "the other (as the MESH tool does). Reports RMS, mean and Hausdorff distance,\n"
    "one-sided (A->B: samples of A against B; B->A) and symmetric (the larger),\n"
    "and PSNR = 20 log10(d / RMS) with d the bounding-box diagonal of A.\n"
    "One of A, B may be '-' (stdin). Method: docs/spec/DISTANCE.md.\n"
    "  --samples N   target samples on each surface (K/M/G suffixes allowed)\n"
    "                [10 x its vertex count, at least 10000]\n"
    "  --json        one JSON object on stdout (psnr is null when RMS is 0)\n"
    "  -T N, --threads N  worker threads, 1..1024 [all online CPUs]; results do\n"
    "                   not depend on it\n"
    "  --mem SIZE    working memory, e.g. 64M [256M]: beyond it the inputs'\n"
    "                arrays and the spatial index go to temporary files (the\n"
    "                results do not change; a text mesh of more than SIZE/256\n"
    "                vertices is renumbered for locality, its sums taken in\n"
    "                that order: the same to about 1e-15 relative)\n";

/* A container by its extension; the library sniffs every other input
 * (a container's magic, else a text mesh by extension or content). */
static srs_format input_format(const char *path)
{
    const char *dot = strrchr(path, '.');
    return dot && (!strcmp(dot, ".srm") || !strcmp(dot, ".srw")) ? SRS_FORMAT_SRM : SRS_FORMAT_AUTO;
}

static void print_json(const char *a, const char *b, const srs_distance_result *r)
{
    printf("{\"a\": ");
    cli_json_str(stdout, a);
    printf(", \"b\": ");
    cli_json_str(stdout, b);
    printf(", \"rms\": %.17g, \"mean\": %.17g, \"hausdorff\": %.17g", r->rms, r->mean, r->hausdorff);
    printf(", \"rms_ab\": %.17g, \"rms_ba\": %.17g, \"mean_ab\": %.17g, \"mean_ba\": %.17g",
           r->rms_ab, r->rms_ba, r->mean_ab, r->mean_ba);
    printf(", \"hausdorff_ab\": %.17g, \"hausdorff_ba\": %.17g", r->hausdorff_ab, r->hausdorff_ba);
    if (isinf(r->psnr)) printf(", \"psnr\": null");
    else printf(", \"psnr\": %.17g", r->psnr);
    printf(", \"diagonal\": %.17g, \"diagonal_of\": \"A\"", r->diagonal);
    printf(", \"samples_ab\": %llu, \"samples_ba\": %llu", (unsigned long long)r->samples_a,
           (unsigned long long)r->samples_b);
    printf(", \"area_a\": %.17g, \"area_b\": %.17g", r->area_a, r->area_b);
    printf(", \"vertices_a\": %llu, \"faces_a\": %llu, \"vertices_b\": %llu, \"faces_b\": %llu}\n",
           (unsigned long long)r->vertices_a, (unsigned long long)r->faces_a,
           (unsigned long long)r->vertices_b, (unsigned long long)r->faces_b);
}

static void print_mesh_line(const char *label, const char *path, uint64_t nv, uint64_t nf, double area,
                            int srm, unsigned level)
{
    printf("%s %s: %llu %s, %llu %s, area %.9g", label, path, (unsigned long long)nv,
           cli_plural(nv, "vertex", "vertices"), (unsigned long long)nf, cli_plural(nf, "face", "faces"), area);
    if (srm) printf(" (level %u of the .srm)", level);
    putchar('\n');
}

static void print_text(const char *a, const char *b, const srs_distance_result *r)
{
    print_mesh_line("A", a, r->vertices_a, r->faces_a, r->area_a, r->srm_a, r->level_a);
    print_mesh_line("B", b, r->vertices_b, r->faces_b, r->area_b, r->srm_b, r->level_b);
    printf("%-10s %17s %17s %17s %12s\n", "", "A->B", "B->A", "symmetric", "/ diag");
    printf("%-10s %17.9g %17.9g %17.9g %12.4e\n", "RMS", r->rms_ab, r->rms_ba, r->rms, r->rms / r->diagonal);
    printf("%-10s %17.9g %17.9g %17.9g %12.4e\n", "mean", r->mean_ab, r->mean_ba, r->mean, r->mean / r->diagonal);
    printf("%-10s %17.9g %17.9g %17.9g %12.4e\n", "Hausdorff", r->hausdorff_ab, r->hausdorff_ba, r->hausdorff,
           r->hausdorff / r->diagonal);
    if (isinf(r->psnr)) printf("PSNR       inf dB");
    else printf("PSNR       %.4f dB", r->psnr);
    printf(" (20 log10(diag / RMS), diag = %.9g: bounding-box diagonal of A)\n", r->diagonal);
    printf("samples    A->B %llu, B->A %llu (area-weighted; Hausdorff also at the vertices)\n",
           (unsigned long long)r->samples_a, (unsigned long long)r->samples_b);
}

int cmd_dist(int argc, char **argv)
{
    const char *val, *path[2] = {NULL, NULL};
    int nin = 0, json = 0, threads = 0;
    uint64_t mem = 0;
    srs_distance_options opts;
    memset(&opts, 0, sizeof opts);
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(dist_help, stdout); return CLI_OK; }
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if ((m = cli_opt(argc, argv, &i, "--samples", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u == 0 || u > SRS_DISTANCE_SAMPLES_MAX)
                return cli_usage(CMD, "--samples needs a number 1..%llu", (unsigned long long)SRS_DISTANCE_SAMPLES_MAX);
            opts.samples = u;
        } else if ((m = cli_opt(argc, argv, &i, "--mem", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &mem) || mem == 0)
                return cli_usage(CMD, "--mem needs a size such as 512M or 2G");
        } else if ((m = cli_threads_opt(CMD, argc, argv, &i, &threads))) {
            if (m < 0) return -m;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage(CMD, "unknown option '%s'", argv[i]);
        else if (nin < 2) path[nin++] = argv[i];
        else return cli_usage(CMD, "more than two inputs");
    }
    if (nin < 2) return cli_usage(CMD, "needs two meshes A and B");
    if (!strcmp(path[0], "-") && !strcmp(path[1], "-")) return cli_usage(CMD, "only one input can be stdin");
    for (int k = 0; k < 2; k++)
        if (cli_guard_input(CMD, path[k], CLI_WANT_MESH | CLI_WANT(SRS_SNIFF_SRM))) return CLI_FAIL;
    threads = cli_threads(threads);

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf(CMD, "out of memory");
    srs_ctx_set_threads(ctx, threads);
    if (mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = mem;
        srs_ctx_set_limits(ctx, &l);
    }
    opts.format_a = input_format(path[0]);
    opts.format_b = input_format(path[1]);
    srs_input a = cli_input(path[0]), b = cli_input(path[1]);
    srs_distance_result r;
    int rc = CLI_OK;
    if (srs_distance(ctx, &a, &b, &opts, &r)) rc = cli_input_error(CMD, ctx);
    if (!rc) {
        if (json) print_json(path[0], path[1], &r);
        else print_text(path[0], path[1], &r);
        if (fflush(stdout) != 0) rc = cli_errorf(CMD, "cannot write the output");
    }
    srs_ctx_free(ctx);
    return rc;
}
