/* cmd_encode.c -- `srstream encode IN.srm|IN.srw -o OUT.srz [--rate BPV | --bytes N]`. */
#include "cli.h"
#include "cli_input.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char encode_help[] =
    "usage: srstream encode IN.srm|IN.srw|- -o OUT.srz|- [options]\n"
    "Progressive zerotree coding of the wavelet coefficients (docs/spec/CODER.md). A\n"
    ".srm is transformed first; a .srw is coded as it is. Any prefix of the\n"
    "output decodes to a coarser mesh.\n"
    "  --scheme auto|classical|optimized  transform of a .srm (default auto:\n"
    "                       the scheme whose stream is better, judged by the\n"
    "                       decoded surface within --rate/--bytes, else by size;\n"
    "                       within a budget then kinds per level, one level's\n"
    "                       filters flipped at a time if nearer (--json: scheme\n"
    "                       per-level, fitted_levels); classical above 262,144\n"
    "                       vertices;\n"
    "                       optimized: per-level L1-optimal prediction, see\n"
    "                       srstream forward --help); a .srw keeps its own\n"
    "  --rate BPV           stop at BPV bits per vertex of M^N (whole stream)\n"
    "  --bytes N            stop at N bytes (whole stream; K/M/G suffixes)\n"
    CLI_STEP_HELP(16)
    "  --base-bits B        base positions on a grid of their largest extent / 2^B,\n"
    "                       1..31; 0 = exact float64 (default: with --rate/--bytes\n"
    "                       on a .srm, the grid whose decoded surface is nearest\n"
    "                       of a search, docs/spec/BASECODE.md; else from q)\n"
    "  --tangent-lag L      planes the tangential components lag the normal one,\n"
    "                       0..2 (default 2; 0 for vertex accuracy)\n"
    "  --block-coefs N      coefficients per code-block, 16..2^30 (default 65536):\n"
    "                       smaller blocks let decode --box read less\n"
    "  --format srz         the output is a .srz whatever its name\n"
    "  --json               a JSON summary on stdout (needs -o FILE)\n"
    CLI_THREADS_HELP
    "  --mem SIZE           working memory, e.g. 64M (default 256M); beyond it the\n"
    "                       coefficients, trees and block streams go to unlinked\n"
    "                       temporary files in $TMPDIR (the stream is the same)\n"
    "Blocks of whole coding trees are coded independently (on -T threads, the\n"
    "stream the same for any count); a budget is met by rate allocation.\n";

typedef struct {
    const char *in, *out;
    int json, threads;
    uint64_t mem;
    srs_encode_options eo;
    int out_fmt; /* --format srz */
} encode_args;

static int parse(int argc, char **argv, encode_args *a)
{
    const char *val;
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        char *end;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(encode_help, stdout); return -1; }
        else if ((m = cli_opt(argc, argv, &i, "-o", &val))) { if (m < 0) return cli_usage("encode", "-o needs a value"); a->out = val; }
        else if (!strcmp(argv[i], "--json")) a->json = 1;
        else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m < 0 || strcmp(val, "srz")) return cli_usage("encode", "--format takes srz (the one format encode writes)");
            a->out_fmt = 1;
        }
        else if ((m = cli_opt(argc, argv, &i, "--scheme", &val))) {
            if (m < 0 || (strcmp(val, "classical") && strcmp(val, "optimized") && strcmp(val, "auto")))
                return cli_usage("encode", "--scheme takes auto, classical or optimized");
            a->eo.optimized = !strcmp(val, "auto") ? SRS_ENCODE_SCHEME_AUTO : strcmp(val, "classical") != 0;
        } else if ((m = cli_opt(argc, argv, &i, "--rate", &val))) {
            if (m < 0 || !(a->eo.max_bpv = strtod(val, &end), *end == 0 && a->eo.max_bpv > 0 && isfinite(a->eo.max_bpv)))
                return cli_usage("encode", "--rate needs a positive number of bits per vertex");
        } else if ((m = cli_opt(argc, argv, &i, "--bytes", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &u) || u == 0) return cli_usage("encode", "--bytes needs a positive size");
            a->eo.max_bytes = u;
        } else if ((m = cli_step_opt("encode", argc, argv, &i, &a->eo.q, &a->eo.quant_bits))) {
            if (m < 0) return -m;
        } else if ((m = cli_opt(argc, argv, &i, "--base-bits", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u > SRS_BASE_BITS_MAX)
                return cli_usage("encode", "--base-bits takes 0..%d", SRS_BASE_BITS_MAX);
            a->eo.use_base_bits = 1;
            a->eo.base_bits = (unsigned)u;
        } else if ((m = cli_opt(argc, argv, &i, "--tangent-lag", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u > 2) return cli_usage("encode", "--tangent-lag takes 0, 1 or 2");
            a->eo.use_tangent_lag = 1;
            a->eo.tangent_lag = (unsigned)u;
        } else if ((m = cli_opt(argc, argv, &i, "--block-coefs", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u < 16 || u > (1u << 30))
                return cli_usage("encode", "--block-coefs takes 16..1073741824");
            a->eo.block_coefs = (uint32_t)u;
        } else if ((m = cli_threads_opt("encode", argc, argv, &i, &a->threads))) {
            if (m < 0) return -m;
        } else if ((m = cli_opt(argc, argv, &i, "--mem", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &a->mem) || a->mem == 0)
                return cli_usage("encode", "--mem needs a size such as 512M or 2G");
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("encode", "unknown option '%s'", argv[i]);
        else if (!a->in) a->in = argv[i];
        else if (!a->out) return cli_guard_second_input("encode", argv[i]);
        else return cli_usage("encode", "more than one input");
    }
    if (!a->in) return cli_usage("encode", "no input file");
    if (a->eo.max_bpv && a->eo.max_bytes) return cli_usage("encode", "give --rate or --bytes, not both");
    if (!a->out) return cli_usage("encode", "no output given (-o FILE, or -o - for stdout)");
    if (cli_guard_output("encode", a->out, "srz", a->out_fmt)) return CLI_USAGE;
    if (cli_guard_input("encode", a->in, CLI_WANT(SRS_SNIFF_SRM) | CLI_WANT(SRS_SNIFF_SRW))) return CLI_FAIL;
    return cli_json_check("encode", a->json, a->out);
}

/* A budget below what the header and base mesh take: the least rate, in
 * the unit the user gave, and in the JSON summary. */
static int budget_error(const encode_args *a, const srs_encode_summary *s)
{
    /* rounded up, so that the rate shown is one that encodes */
    double min_bpv = ceil(8e6 * (double)s->min_bytes / (double)(s->vertices ? s->vertices : 1)) / 1e6;
    if (a->eo.max_bpv > 0)
        cli_errorf("encode", "--rate %g is below the header and base mesh: at least %.6g bits per vertex (%llu bytes: header %llu, "
                             "base mesh %llu, for %llu vertices)", a->eo.max_bpv, min_bpv,
                   (unsigned long long)s->min_bytes, (unsigned long long)s->header_bytes,
                   (unsigned long long)s->base_bytes, (unsigned long long)s->vertices);
    else
        cli_errorf("encode", "--bytes %llu is below the header and base mesh: at least %llu bytes (header %llu, base mesh %llu; "
                             "%.6g bits per vertex)", (unsigned long long)a->eo.max_bytes,
                   (unsigned long long)s->min_bytes, (unsigned long long)s->header_bytes,
                   (unsigned long long)s->base_bytes, min_bpv);
    if (a->json) {
        printf("{\"command\": \"encode\", \"input\": ");
        cli_json_str(stdout, a->in);
        printf(", \"error\": \"budget below the header and base mesh\", \"vertices\": %llu, "
               "\"min_bytes\": %llu, \"min_bpv\": %.6f}\n",
               (unsigned long long)s->vertices, (unsigned long long)s->min_bytes, min_bpv);
        fflush(stdout);
    }
    return CLI_FAIL;
}

static int encode_error(const encode_args *a, srs_ctx *ctx, const srs_encode_summary *s)
{
    if (srs_ctx_error(ctx) == SRS_E_ARG && s->min_bytes) return budget_error(a, s);
    return cli_input_error("encode", ctx);
}

/* An unreadable or malformed input file is reported before the output is
 * looked at (an existing output, a terminal). The message is the one the
 * encoder gives, which fails at the same step without writing. */
static int check_input(srs_ctx *ctx, const srs_input *in, const encode_args *a)
{
    srs_file_summary sum;
    if (in->type != SRS_INPUT_PATH || !srs_info(ctx, in, &sum)) return CLI_OK;
    srs_output mem = srs_output_dynamic();
    srs_encode_summary s;
    int err = srs_encode_ex(ctx, in, &a->eo, &mem, &s);
    srs_output_free(ctx, &mem);
    return err ? encode_error(a, ctx, &s) : CLI_OK;
}

int cmd_encode(int argc, char **argv)
{
    encode_args a;
    memset(&a, 0, sizeof a);
    a.eo.optimized = SRS_ENCODE_SCHEME_AUTO;
    int rc = parse(argc, argv, &a);
    if (rc) return rc < 0 ? CLI_OK : rc;

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("encode", "out of memory");
    srs_ctx_set_threads(ctx, cli_threads(a.threads));
    if (a.mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = a.mem;
        srs_ctx_set_limits(ctx, &l);
    }
    cli_out o = CLI_OUT_CLOSED;
    srs_input in = cli_input(a.in);
    if ((rc = check_input(ctx, &in, &a))) goto done;
    if ((rc = cli_out_open("encode", a.out, 1, &o))) goto done;
    srs_output out = srs_output_fd(o.fd);
    srs_encode_summary rep;
    if (srs_encode_ex(ctx, &in, &a.eo, &out, &rep)) { rc = encode_error(&a, ctx, &rep); goto done; }
    if ((rc = cli_out_commit("encode", &o))) goto done;
    cli_note(0, "encode", "%llu vertices, step %.6g, %u/%u bit %s%s; %llu bytes "
                          "(header %llu, base %llu at %u bits, coefficients %llu) = %.4f bits/vertex",
                (unsigned long long)rep.vertices, rep.q, rep.planes_done, rep.planes,
                cli_plural(rep.planes, "plane", "planes"), rep.truncated ? " (budget reached)" : "", (unsigned long long)rep.total_bytes,
                (unsigned long long)rep.header_bytes, (unsigned long long)rep.base_bytes, rep.base_bits,
                (unsigned long long)rep.payload_bytes, 8.0 * (double)rep.total_bytes / (double)rep.vertices);
    /* the scheme; auto's kinds per level as the list of fitted levels */
    char scheme[200];
    if (rep.optimized < 0) scheme[0] = 0;
    else if (!rep.fitted_levels)
        snprintf(scheme, sizeof scheme, ", \"scheme\": \"%s\"", rep.optimized ? "optimized" : "classical");
    else {
        size_t n = (size_t)snprintf(scheme, sizeof scheme, ", \"scheme\": \"per-level\", \"fitted_levels\": [");
        for (unsigned j = 1; j < 32; j++)
            if (rep.fitted_levels >> j & 1)
                n += (size_t)snprintf(scheme + n, sizeof scheme - n, "%s%u", scheme[n - 1] == '[' ? "" : ", ", j);
        snprintf(scheme + n, sizeof scheme - n, "]");
    }
    if (a.json)
        rc = cli_json_summary("encode", a.in, a.out, out.size,
                              "\"vertices\": %llu, \"step\": %.17g, \"planes\": %u, \"planes_done\": %u, "
                              "\"truncated\": %s, \"header_bytes\": %llu, \"base_bytes\": %llu, "
                              "\"payload_bytes\": %llu, \"base_bits\": %u, \"bits_per_vertex\": %.6f%s",
                              (unsigned long long)rep.vertices, rep.q, rep.planes, rep.planes_done,
                              rep.truncated ? "true" : "false", (unsigned long long)rep.header_bytes,
                              (unsigned long long)rep.base_bytes, (unsigned long long)rep.payload_bytes,
                              rep.base_bits, rep.vertices ? 8.0 * (double)rep.total_bytes / (double)rep.vertices : 0.0,
                              scheme);
done:
    cli_out_abort(&o);
    srs_ctx_free(ctx);
    return rc;
}
