/* cmd_gen.c -- `srstream gen`: a deterministic semi-regular mesh to a .srm file. */
#include "cli.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define CMD "gen"
#define BASE_FILE_MAX ((size_t)1 << 30) /* a base mesh, not a fine mesh */

static void gen_help(void)
{
    printf("usage: srstream gen [OPTIONS] -o OUT.srm|-\n\n"
           "Writes a semi-regular mesh: a base mesh refined N times by 1-to-4\n"
           "subdivision, with a seeded smooth multi-scale displacement. The same\n"
           "options give the same bytes.\n\n"
           "  --base NAME|FILE   built-in base: %s\n"
           "                     (bipyramid:K has two apexes of valence K), or a mesh\n"
           "                     file (.off .obj .ply, or any path with a '/')\n"
           "                     [octahedron]\n"
           "  --levels N         subdivision levels [6]\n"
           "  --refine linear|butterfly\n"
           "                     linear: every point is an analytic function of its grid\n"
           "                     point (sphere, torus, height field; file bases stay\n"
           "                     piecewise flat), streamed patch by patch in memory\n"
           "                     independent of the mesh size [default];\n"
           "                     butterfly: classical modified Butterfly subdivision of\n"
           "                     the displaced base; holds two levels (O(mesh)), in RAM\n"
           "                     within the memory budget, else in temporary files\n"
           "  --detail           butterfly: add seeded detail to the odd vertices of\n"
           "                     level j, scaled 2^-j (else the detail is exactly zero)\n"
           "  --seed S           seed of the displacement [1]\n"
           "  --amplitude A      displacement bound as a fraction of the base's\n"
           "                     bounding-box diagonal, 0..1 [0.01]\n"
           "  --octaves K        displacement octaves, 1..16 [8]\n"
           "  --f32 | --f64      record precision [--f64]\n"
           "  --zstd[=L]         zstd-compress blocks (level L) [off; L = 3]\n"
           "  --faces-per-block N  faces per block [automatic]\n"
           "  -T N, --threads N  threads evaluating positions, 1..1024 [all online\n"
           "                     CPUs]; the output does not depend on it\n"
           "  -o OUT             output file; '-' writes to stdout (not a terminal).\n"
           "                     An existing file is kept unless the global -f is given.\n"
           "  --json             a JSON summary on stdout (needs -o FILE)\n",
           srs_generate_base_names());
}

typedef struct {
    srs_generate_options p;
    const char *base_arg;
    const char *out;
    int threads;
    int json;
} gen_opts;

static int parse_uint(const char *opt, const char *val, uint64_t max, uint64_t *out)
{
    if (cli_parse_u64(val, 0, out) || *out > max)
        return cli_usage(CMD, "%s expects an integer from 0 to %llu, not '%s'", opt,
                         (unsigned long long)max, val);
    return CLI_OK;
}

static int parse_value(gen_opts *o, int argc, char **argv, int *i)
{
    const char *a = argv[*i], *val = NULL;
    static const char *const with_value[] = {"--base", "--levels", "--refine", "--seed",
                                             "--amplitude", "--octaves", "--faces-per-block",
                                             "-o", NULL};
    uint64_t u;
    int rc = CLI_OK;
    for (int k = 0; with_value[k]; k++) {
        int m = cli_opt(argc, argv, i, with_value[k], &val);
        if (m == 0) continue;
        if (m < 0) return cli_usage(CMD, "%s needs a value", with_value[k]);
        const char *name = with_value[k];
        if (!strcmp(name, "--base")) o->base_arg = val;
        else if (!strcmp(name, "-o")) o->out = val;
        else if (!strcmp(name, "--refine")) {
            if (!strcmp(val, "linear")) o->p.butterfly = 0;
            else if (!strcmp(val, "butterfly")) o->p.butterfly = 1;
            else return cli_usage(CMD, "--refine expects linear or butterfly, not '%s'", val);
        } else if (!strcmp(name, "--amplitude")) {
            char *end;
            errno = 0;
            double d = strtod(val, &end);
            if (errno || end == val || *end || !(d >= 0 && d <= 1))
                return cli_usage(CMD, "--amplitude expects a number from 0 to 1, not '%s'", val);
            o->p.amplitude = d;
        } else if (!strcmp(name, "--seed")) {
            if ((rc = parse_uint(name, val, UINT64_MAX, &u))) return rc;
            o->p.seed = u;
        } else if (!strcmp(name, "--levels")) {
            if ((rc = parse_uint(name, val, cli_max_levels(), &u))) return rc;
            o->p.levels = (unsigned)u;
        } else if (!strcmp(name, "--octaves")) {
            if ((rc = parse_uint(name, val, 16, &u))) return rc;
            if (u == 0) return cli_usage(CMD, "--octaves must be at least 1");
            o->p.octaves = (unsigned)u;
        } else if (!strcmp(name, "--faces-per-block")) {
            if ((rc = parse_uint(name, val, UINT32_MAX, &u))) return rc;
            o->p.faces_per_block = (uint32_t)u;
        }
        return CLI_OK;
    }
    return cli_usage(CMD, "unknown option '%s'", a);
}

/* Returns CLI_OK, CLI_USAGE, or -1 when --help was printed. */
static int parse_args(gen_opts *o, int argc, char **argv)
{
    /* the defaults of srs_generate, given explicitly: 0 is a value here */
    memset(&o->p, 0, sizeof o->p);
    o->p.exact = 1;
    o->p.levels = 6;
    o->p.seed = 1;
    o->p.amplitude = 0.01;
    o->base_arg = "octahedron";
    o->out = NULL;
    o->threads = 0;
    o->json = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int rc = CLI_OK;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            gen_help();
            return -1;
        }
        if (!strcmp(a, "--f32")) o->p.float32 = 1;
        else if (!strcmp(a, "--f64")) o->p.float32 = 0;
        else if (!strcmp(a, "--detail")) o->p.detail = 1;
        else if (!strcmp(a, "--json")) o->json = 1;
        else if (!strcmp(a, "--zstd")) o->p.zstd_level = 3;
        else if (!strncmp(a, "--zstd=", 7)) {
            char *end;
            long lv = strtol(a + 7, &end, 10);
            if (end == a + 7 || *end || lv < 1 || lv > 22)
                return cli_usage(CMD, "--zstd=L expects a level from 1 to 22, not '%s'", a + 7);
            o->p.zstd_level = (int)lv;
        } else if ((rc = cli_threads_opt(CMD, argc, argv, &i, &o->threads))) {
            if (rc < 0) return -rc;
            rc = CLI_OK;
        } else rc = parse_value(o, argc, argv, &i);
        if (rc) return rc;
    }
    if (!o->out) return cli_usage(CMD, "no output given (-o OUT.srm, or -o - for stdout)");
    if (o->p.detail && !o->p.butterfly)
        return cli_usage(CMD, "--detail needs --refine butterfly");
    return cli_json_check(CMD, o->json, o->out);
}

/* A base given as a file: its name has a mesh extension or a '/'. */
static int is_base_file(const char *arg)
{
    return strchr(arg, '/') || srs_format_from_name(arg) != SRS_FORMAT_AUTO;
}

static int read_base_file(srs_ctx *ctx, const char *path, srs_flat_mesh *fm)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return cli_errorf(CMD, "cannot open base mesh '%s': %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(fp), &st) || !S_ISREG(st.st_mode) || (uint64_t)st.st_size > BASE_FILE_MAX) {
        fclose(fp);
        return cli_errorf(CMD, "base mesh '%s' is not a regular file of at most 1 GiB", path);
    }
    size_t len = (size_t)st.st_size;
    char *data = malloc(len ? len : 1);
    size_t got = data ? fread(data, 1, len, fp) : 0;
    fclose(fp);
    if (!data || got != len) {
        free(data);
        return cli_errorf(CMD, "cannot read base mesh '%s'", path);
    }
    srs_input in = srs_input_memory(data, len);
    int rc = srs_mesh_load(ctx, &in, srs_format_from_name(path), fm);
    free(data);
    if (rc) return cli_errorf(CMD, "base mesh '%s': %s", path, srs_ctx_message(ctx));
    if (fm->vertices > UINT32_MAX || fm->faces > UINT32_MAX) {
        srs_mesh_free(ctx, fm);
        return cli_errorf(CMD, "base mesh '%s' is too large for a base", path);
    }
    return CLI_OK;
}

static int run_gen(srs_ctx *ctx, gen_opts *o)
{
    srs_generate_result res;
    o->p.result = &res;
    cli_sink out;
    /* the options are validated before the first byte, hence before the
     * output is created */
    cli_sink_open(&out, CMD, o->out, 1, 1);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    srs_output so = cli_sink_output(&out);
    int rc = srs_generate(ctx, &o->p, &so);
    if (rc == SRS_E_ARG && !out.failed) rc = cli_usage(CMD, "%s", cli_message(CMD, ctx));
    else if (rc) rc = cli_sink_error(&out, ctx);
    else rc = cli_sink_commit(&out);
    cli_sink_abort(&out); /* never leave a partial file behind */
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (!rc) {
        double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
        unsigned long long nv = (unsigned long long)res.vertices;
        unsigned long long nf = (unsigned long long)res.faces;
        cli_note(1, CMD, "%u %s, %llu vertices, %llu faces, %llu bytes in %.2f s", res.levels,
                 cli_plural(res.levels, "level", "levels"), nv, nf, (unsigned long long)out.bytes, secs);
        if (o->json)
            rc = cli_json_summary(CMD, NULL, o->out, out.bytes,
                                  "\"levels\": %u, \"vertices\": %llu, \"faces\": %llu, \"run\": {\"seconds\": %.3f}",
                                  res.levels, nv, nf, secs);
    }
    return rc;
}

int cmd_gen(int argc, char **argv)
{
    gen_opts o;
    int rc = parse_args(&o, argc, argv);
    if (rc < 0) return CLI_OK;
    if (rc) return rc;
    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf(CMD, "out of memory");
    srs_ctx_set_threads(ctx, cli_threads(o.threads));
    srs_flat_mesh fm = {0, 0, NULL, NULL};
    if (is_base_file(o.base_arg)) {
        if ((rc = read_base_file(ctx, o.base_arg, &fm))) {
            srs_ctx_free(ctx);
            return rc;
        }
        o.p.base = NULL;
        o.p.base_vertices = (uint32_t)fm.vertices;
        o.p.base_faces = (uint32_t)fm.faces;
        o.p.base_positions = fm.positions;
        o.p.base_triangles = fm.triangles;
    } else {
        o.p.base = o.base_arg;
    }
    rc = run_gen(ctx, &o);
    srs_mesh_free(ctx, &fm);
    srs_ctx_free(ctx);
    return rc;
}
