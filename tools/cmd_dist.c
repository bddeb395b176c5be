/* cmd_dist.c -- `srstream dist A B`: surface distance and PSNR between two meshes. */
#include "cli.h"

#include "core/core.h"
#include "measure/surfdist.h"
#include "convert/export.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define CMD "dist"

static const char dist_help[] =
    "usage: srstream dist A B [--samples N] [--json] [-T N]\n"
    "Symmetric surface distance between two triangle meshes (.obj .ply .off, or\n"
    ".srm: its finest level), by area-weighted sampling of each surface against\n"
    "the other (as the MESH tool does). Reports RMS, mean and Hausdorff distance,\n"
    "one-sided (A->B: samples of A against B; B->A) and symmetric (the larger),\n"
    "and PSNR = 20 log10(d / RMS) with d the bounding-box diagonal of A.\n"
    "One of A, B may be '-' (stdin). Method: docs/spec/DISTANCE.md.\n"
    "  --samples N   target samples on each surface (K/M/G suffixes allowed)\n"
    "                [10 x its vertex count, at least 10000]\n"
    "  --json        one JSON object on stdout (psnr is the string \"inf\" when\n"
    "                RMS is 0)\n"
    "  -T, --threads N  worker threads [all CPUs]; results do not depend on it\n";

typedef struct {
    const char *path;
    srs_flatmesh mesh;
    int from_srm;
    unsigned level; /* of the .srm */
} dist_input;

static int looks_like_container(const char *path, const cli_buf *b)
{
    const char *dot = strrchr(path, '.');
    if (dot && (!strcmp(dot, ".srm") || !strcmp(dot, ".srw"))) return 1;
    /* the first four magic bytes: text-mode damage further on is reported by the reader */
    return b->len >= 4 && !memcmp(b->data, "\x89SRS", 4);
}

/* A container from stdin was already read into memory: hand it to the
 * reader through an unlinked temporary file in $TMPDIR. */
static int open_container(srs_ctx *ctx, const char *path, const cli_buf *b, srs_file **f)
{
    if (strcmp(path, "-")) return cli_file_open(CMD, ctx, path, f);
    int fd = srs_temp_fd(ctx);
    if (fd < 0) return cli_errorf(CMD, "<stdin>: %s", srs_ctx_message(ctx));
    srs_fd_sink fs = {ctx, fd, 0};
    int rc = CLI_OK;
    if (srs_fd_sink_write(&fs, b->data, b->len)) rc = cli_errorf(CMD, "<stdin>: %s", srs_ctx_message(ctx));
    else if (srs_file_open_fd(ctx, fd, f)) rc = cli_errorf(CMD, "<stdin>: %s", srs_ctx_message(ctx));
    close(fd); /* the reader keeps its own mapping */
    return rc;
}

static int load_input(srs_ctx *ctx, dist_input *in)
{
    cli_buf b;
    const char *name = strcmp(in->path, "-") ? in->path : "<stdin>";
    int rc = cli_buf_load(CMD, in->path, &b);
    if (rc) return rc;
    if (looks_like_container(in->path, &b)) {
        srs_file *f = NULL;
        rc = open_container(ctx, in->path, &b, &f);
        if (!rc) {
            in->from_srm = 1;
            in->level = srs_file_desc(f)->levels;
            if (srs_file_flatmesh(ctx, f, in->level, &in->mesh))
                rc = cli_errorf(CMD, "%s: %s", name, srs_ctx_message(ctx));
        }
        srs_file_close(f);
    } else {
        srs_mesh_format fmt = strcmp(in->path, "-") ? srs_mesh_format_from_name(in->path) : SRS_FMT_AUTO;
        if (srs_mesh_parse(ctx, b.data, b.len, fmt, &in->mesh))
            rc = cli_errorf(CMD, "%s: %s", name, srs_ctx_message(ctx));
    }
    cli_buf_release(&b);
    return rc;
}

static void print_json(const dist_input *a, const dist_input *b, const srs_surfdist_result *r)
{
    printf("{\"a\": ");
    cli_json_str(stdout, a->path);
    printf(", \"b\": ");
    cli_json_str(stdout, b->path);
    printf(", \"rms\": %.17g, \"mean\": %.17g, \"hausdorff\": %.17g", r->rms, r->mean, r->hausdorff);
    printf(", \"rms_ab\": %.17g, \"rms_ba\": %.17g, \"mean_ab\": %.17g, \"mean_ba\": %.17g",
           r->rms_ab, r->rms_ba, r->mean_ab, r->mean_ba);
    printf(", \"hausdorff_ab\": %.17g, \"hausdorff_ba\": %.17g", r->haus_ab, r->haus_ba);
    if (isinf(r->psnr)) printf(", \"psnr\": \"inf\"");
    else printf(", \"psnr\": %.17g", r->psnr);
    printf(", \"diag\": %.17g, \"diag_of\": \"A\"", r->diag);
    printf(", \"samples_ab\": %llu, \"samples_ba\": %llu", (unsigned long long)r->samples_ab,
           (unsigned long long)r->samples_ba);
    printf(", \"area_a\": %.17g, \"area_b\": %.17g", r->area_a, r->area_b);
    printf(", \"vertices_a\": %llu, \"faces_a\": %llu, \"vertices_b\": %llu, \"faces_b\": %llu}\n",
           (unsigned long long)a->mesh.nv, (unsigned long long)a->mesh.nf,
           (unsigned long long)b->mesh.nv, (unsigned long long)b->mesh.nf);
}

static void print_mesh_line(const char *label, const dist_input *in, double area)
{
    printf("%s %s: %llu vertices, %llu faces, area %.9g", label, in->path,
           (unsigned long long)in->mesh.nv, (unsigned long long)in->mesh.nf, area);
    if (in->from_srm) printf(" (level %u of the .srm)", in->level);
    putchar('\n');
}

static void print_text(const dist_input *a, const dist_input *b, const srs_surfdist_result *r)
{
    print_mesh_line("A", a, r->area_a);
    print_mesh_line("B", b, r->area_b);
    printf("%-10s %17s %17s %17s %12s\n", "", "A->B", "B->A", "symmetric", "/ diag");
    printf("%-10s %17.9g %17.9g %17.9g %12.4e\n", "RMS", r->rms_ab, r->rms_ba, r->rms, r->rms / r->diag);
    printf("%-10s %17.9g %17.9g %17.9g %12.4e\n", "mean", r->mean_ab, r->mean_ba, r->mean, r->mean / r->diag);
    printf("%-10s %17.9g %17.9g %17.9g %12.4e\n", "Hausdorff", r->haus_ab, r->haus_ba, r->hausdorff,
           r->hausdorff / r->diag);
    if (isinf(r->psnr)) printf("PSNR       inf dB");
    else printf("PSNR       %.4f dB", r->psnr);
    printf(" (20 log10(diag / RMS), diag = %.9g: bounding-box diagonal of A)\n", r->diag);
    printf("samples    A->B %llu, B->A %llu (area-weighted; Hausdorff also at the vertices)\n",
           (unsigned long long)r->samples_ab, (unsigned long long)r->samples_ba);
}

int cmd_dist(int argc, char **argv)
{
    const char *val;
    dist_input in[2];
    int nin = 0, json = 0;
    srs_surfdist_opts opts = {0, 0};
    memset(in, 0, sizeof in);
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(dist_help, stdout); return CLI_OK; }
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if ((m = cli_opt(argc, argv, &i, "--samples", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u == 0 || u > SRS_SURFDIST_SAMPLES_MAX)
                return cli_usage(CMD, "--samples needs a number 1..%llu", (unsigned long long)SRS_SURFDIST_SAMPLES_MAX);
            opts.samples = u;
        } else if ((m = cli_opt(argc, argv, &i, "-T", &val)) || (m = cli_opt(argc, argv, &i, "--threads", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u == 0 || u > 1024)
                return cli_usage(CMD, "-T needs a number of threads 1..1024");
            opts.threads = (int)u;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage(CMD, "unknown option '%s'", argv[i]);
        else if (nin < 2) in[nin++].path = argv[i];
        else return cli_usage(CMD, "more than two inputs");
    }
    if (nin < 2) return cli_usage(CMD, "needs two meshes A and B");
    if (!strcmp(in[0].path, "-") && !strcmp(in[1].path, "-")) return cli_usage(CMD, "only one input can be stdin");
    if (!opts.threads) {
        long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
        opts.threads = ncpu > 0 ? (int)(ncpu < 1024 ? ncpu : 1024) : 1;
    }

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf(CMD, "out of memory");
    srs_surfdist_result r;
    int rc = load_input(ctx, &in[0]);
    if (!rc) rc = load_input(ctx, &in[1]);
    if (!rc && srs_mesh_distance(ctx, &in[0].mesh, &in[1].mesh, &opts, &r)) rc = cli_error(CMD, ctx);
    if (!rc) {
        if (json) print_json(&in[0], &in[1], &r);
        else print_text(&in[0], &in[1], &r);
        if (fflush(stdout) != 0) rc = cli_errorf(CMD, "cannot write the output");
    }
    srs_flatmesh_free(ctx, &in[0].mesh);
    srs_flatmesh_free(ctx, &in[1].mesh);
    srs_ctx_free(ctx);
    return rc;
}
