/* cmd_forward.c -- `srstream forward IN.srm -o OUT.srw`: the classical lifted
 * Butterfly transform; also the options shared with inverse and dump. */
#include "cmd_transform.h"

#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

int xf_common_opt(const char *cmd, int argc, char **argv, int *i, xf_common *c)
{
    const char *val;
    int m;
    uint64_t u;
    if ((m = cli_threads_opt(cmd, argc, argv, i, &c->threads))) return m;
    if ((m = cli_opt(argc, argv, i, "--mem", &val))) {
        if (m < 0 || cli_parse_u64(val, 1, &u) || u == 0)
            return -cli_usage(cmd, "--mem needs a size such as 512M or 2G");
        c->mem = u;
        return 1;
    }
    return 0;
}

srs_ctx *xf_ctx(const xf_common *c)
{
    srs_ctx *ctx = cli_ctx();
    if (!ctx) return NULL;
    srs_ctx_set_threads(ctx, cli_threads(c->threads));
    if (c->mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = c->mem;
        srs_ctx_set_limits(ctx, &l);
    }
    return ctx;
}

double xf_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void xf_report(const char *cmd, const srs_transform_result *rep, double seconds)
{
    cli_progress_end();
    fprintf(stderr, "srstream %s: %u %s, %llu vertices, %.3f s (%.2f M vertices/s)\n", cmd,
            rep->levels, cli_plural(rep->levels, "level", "levels"), (unsigned long long)rep->vertices, seconds,
            seconds > 0 ? (double)rep->vertices / seconds * 1e-6 : 0.0);
    for (unsigned j = 1; j <= rep->levels; j++) {
        const srs_transform_level *s = &rep->level[j];
        fprintf(stderr, "  level %2u: %llu coefficients; frame fallbacks: normal %llu, tangent %llu, both %llu\n", j,
                (unsigned long long)s->coefficients, (unsigned long long)s->frame_fallbacks[1],
                (unsigned long long)s->frame_fallbacks[2], (unsigned long long)s->frame_fallbacks[3]);
    }
    fprintf(stderr, "  working arrays: %.1f MiB in RAM, %.1f MiB in temporary files (peaks)\n",
            (double)rep->peak_ram / 1048576.0, (double)rep->peak_file / 1048576.0);
}

int xf_finish(const char *cmd, const char *in, const char *out, uint64_t bytes, int json,
              const srs_transform_result *rep, double seconds)
{
    if (cli_g.verbose && !cli_g.quiet) xf_report(cmd, rep, seconds);
    if (!json) return CLI_OK;
    return cli_json_summary(cmd, in, out, bytes, "\"levels\": %u, \"vertices\": %llu, \"run\": {\"seconds\": %.3f}",
                            rep->levels, (unsigned long long)rep->vertices, seconds);
}

/* The output of a process that is not rank 0 when rank 0 writes alone. */
static int unused_output(void *opaque, const void *buf, size_t len)
{
    (void)opaque, (void)buf, (void)len;
    return -1;
}

static int xf_run(const char *cmd, const xf_common *com, const char *in, const char *out, int json,
                  int kind, xf_fn fn, const srs_transform_options *opts)
{
    srs_ctx *ctx = xf_ctx(com);
    if (!ctx) return cli_errorf(cmd, "out of memory");
    srs_reader *r = NULL;
    cli_sink sk;
    cli_sink_open(&sk, cmd, out, 1, 1); /* not opened yet */
    int part_fd = -1;
    srs_transform_result res;
    double t0 = xf_now();
    int rc = cli_reader_open(cmd, ctx, in, &r);
    if (rc) goto done;
    /* the kind is checked before the output is created */
    if (srs_reader_expect(r, kind)) { rc = cli_error(cmd, ctx); goto done; }
    /* on several processes every one writes its part of the output file
     * that rank 0 created (docs/guide/MPI.md); mpirun forwards stdout through a
     * terminal, unfit for binary data */
    int root = cli_ranks_rank() == 0, multi = cli_ranks_size() > 1;
    if (multi && !strcmp(out, "-")) {
        rc = cli_usage(cmd, "on several processes the output must be a file (-o FILE)");
        goto done;
    }
    if (root) rc = cli_sink_open(&sk, cmd, out, 1, 0);
    srs_output o = cli_sink_output(&sk);
    if (multi) {
        char path[4096] = "";
        if (root && !rc) snprintf(path, sizeof path, "%s", sk.o.tmp);
        if (cli_ranks_share_path(path, sizeof path) || !path[0]) { rc = CLI_FAIL; goto done; }
        part_fd = root ? sk.o.fd : open(path, O_WRONLY);
        /* SRS_RANKS_FUNNEL=1 (tests): rank 0 writes alone, the others stream to it */
        const char *fun = getenv("SRS_RANKS_FUNNEL");
        if (!fun || strcmp(fun, "1")) o = srs_output_fd(part_fd);
        else if (!root) o = srs_output_callback(unused_output, NULL);
    }
    if (rc) goto done;
    srs_transform_options po = *opts;
    po.result = &res;
    srs_input rin = srs_input_reader(r);
    int frc = fn(ctx, &rin, &po, &o);
    if (!root && part_fd >= 0) close(part_fd);
    if (frc) { rc = cli_sink_error(&sk, ctx); goto done; }
    if (multi) cli_ranks_barrier(); /* every part is written and closed */
    uint64_t bytes = multi && root ? (uint64_t)lseek(sk.o.fd, 0, SEEK_END) : sk.bytes;
    rc = root ? cli_sink_commit(&sk) : CLI_OK;
    if (!rc) rc = xf_finish(cmd, in, out, bytes, json, &res, xf_now() - t0);
done:
    cli_sink_abort(&sk);
    srs_reader_free(r);
    srs_ctx_free(ctx);
    return rc;
}

static const char forward_help[] =
    "usage: srstream forward IN.srm|- -o OUT.srw|- [options]\n"
    "Lifted Butterfly wavelet transform (classical scheme: Butterfly prediction,\n"
    "update weight 3/4, gain 2) of a semi-regular mesh. The .srw holds the\n"
    "coarsest mesh M^0 and, per level, the coefficients of the odd vertices in\n"
    "their local frames (t1, t2, n), as float64; 'srstream inverse' undoes it.\n"
    XF_COMMON_HELP
    "  --zstd[=L]           compress the output (zstd level L, default 3)\n"
    "  --scheme S           classical (default) or optimized: per-level L1-optimal\n"
    "                       prediction weights and mean-preserving update (ANALYZE.md)\n"
    "  --format srw         the output is a .srw whatever its name\n"
    "  --json               a JSON summary on stdout (needs -o FILE)\n";

int xf_zstd_opt(const char *cmd, const char *a, int *level)
{
    if (strcmp(a, "--zstd") == 0) { *level = 3; return 1; }
    if (strncmp(a, "--zstd=", 7) != 0) return 0;
    char *end;
    long v = strtol(a + 7, &end, 10);
    if (*end || end == a + 7 || v < -7 || v > 22 || v == 0)
        return -cli_usage(cmd, "--zstd=L needs a level 1..22");
    *level = (int)v;
    return 1;
}

int xf_main(const char *cmd, int argc, char **argv, const char *help, int kind, xf_fn fn, xf_opt_fn own)
{
    const char *in = NULL, *out = NULL, *val;
    xf_common com = {0, 0};
    srs_transform_options opts = {0};
    int json = 0, out_fmt = 0;
    const char *writes = kind == SRS_FILE_GEOMETRY ? "srw" : "srm";
    for (int i = 1; i < argc; i++) {
        int m;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(help, stdout); return CLI_OK; }
        if (!strcmp(argv[i], "--json")) { json = 1; continue; }
        if ((m = xf_common_opt(cmd, argc, argv, &i, &com))) { if (m < 0) return -m; continue; }
        if ((m = xf_zstd_opt(cmd, argv[i], &opts.zstd_level))) { if (m < 0) return -m; continue; }
        if ((m = own(cmd, argc, argv, &i, &opts))) { if (m < 0) return -m; continue; }
        if ((m = cli_opt(argc, argv, &i, "-o", &val))) {
            if (m < 0) return cli_usage(cmd, "-o needs a value");
            out = val;
        } else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m < 0 || strcmp(val, writes)) return cli_usage(cmd, "--format takes %s (the one format %s writes)", writes, cmd);
            out_fmt = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage(cmd, "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else if (!out) return cli_guard_second_input(cmd, argv[i]);
        else return cli_usage(cmd, "more than one input");
    }
    if (!in) return cli_usage(cmd, "no input file");
    if (!out) return cli_usage(cmd, "no output given (-o FILE, or -o - for stdout)");
    if (cli_json_check(cmd, json, out)) return CLI_USAGE;
    if (cli_guard_output(cmd, out, writes, out_fmt)) return CLI_USAGE;
    if (cli_guard_input(cmd, in, CLI_WANT(kind == SRS_FILE_GEOMETRY ? SRS_SNIFF_SRM : SRS_SNIFF_SRW))) return CLI_FAIL;
    return xf_run(cmd, &com, in, out, json, kind, fn, &opts);
}

/* --scheme classical|optimized */
static int forward_opt(const char *cmd, int argc, char **argv, int *i, srs_transform_options *opts)
{
    const char *val;
    int m = cli_opt(argc, argv, i, "--scheme", &val);
    if (!m) return 0;
    if (m < 0 || (strcmp(val, "classical") && strcmp(val, "optimized")))
        return -cli_usage(cmd, "--scheme takes classical or optimized");
    opts->scheme = strcmp(val, "classical") ? SRS_TRANSFORM_OPTIMIZED : SRS_TRANSFORM_CLASSICAL;
    return 1;
}

int cmd_forward(int argc, char **argv)
{
    return xf_main("forward", argc, argv, forward_help, SRS_FILE_GEOMETRY, srs_forward, forward_opt);
}
