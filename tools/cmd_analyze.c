/* cmd_analyze.c -- `srstream analyze IN.srm|-`: entropy tables of the classical
 * and the optimized scheme side by side (DESIGN §4, docs/spec/ANALYZE.md). */
#include "cmd_transform.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

static const char analyze_help[] =
    "usage: srstream analyze IN.srm|- [options]\n"
    "Runs the classical and the optimized lifted Butterfly transform of a\n"
    "semi-regular mesh and reports, per level (res 1 = coarsest) and component\n"
    "(t1, t2, n): coefficient counts (all and optimizable), the zeroth-order\n"
    "entropy of the quantized coefficients, their L1 norms, the L1 fits of the\n"
    "optimized filters (weights, objectives, certificate), gamma (raw,\n"
    "significance, fallback reason, used) and the estimated total bits.\n"
    CLI_STEP_HELP(12)
    "  --json               machine-readable output\n"
    XF_COMMON_HELP;

/* %.17g, or null for a non-finite value (JSON has no NaN) */
static void jnum(FILE *o, double x)
{
    if (isfinite(x)) fprintf(o, "%.17g", x);
    else fputs("null", o);
}

static void jarr3(FILE *o, const double *x)
{
    fputc('[', o);
    for (int c = 0; c < 3; c++) {
        if (c) fputs(", ", o);
        jnum(o, x[c]);
    }
    fputc(']', o);
}

static void jfit(FILE *o, const char *name, const srs_analysis_fit *f, const char *frames)
{
    fprintf(o, "      \"%s\": {\"a\": ", name);
    jnum(o, f->a);
    fputs(", \"b\": ", o);
    jnum(o, f->b);
    fputs(", \"c\": ", o);
    jnum(o, f->c);
    fputs(", \"objective\": ", o);
    jnum(o, f->objective);
    fputs(", \"objective_classical\": ", o);
    jnum(o, f->objective_classical);
    fputs(", \"objective_optimum\": ", o);
    jnum(o, f->objective_optimum);
    fprintf(o, ", \"certified\": %s, \"flat\": %s, \"unique\": %s, \"frames\": \"%s\"},\n",
            f->certified ? "true" : "false", f->flat ? "true" : "false",
            f->unique ? "true" : "false", frames);
}

static void print_json(FILE *o, const char *in, const srs_analysis *r, int threads,
                       double secs, long rss_kib)
{
    fputs("{\n", o);
    fputs("  \"input\": ", o);
    cli_json_str(o, strcmp(in, "-") ? in : "(stdin)");
    fputs(",\n", o);
    fprintf(o, "  \"levels\": %u,\n  \"vertices\": %llu,\n", r->levels,
            (unsigned long long)r->vertices);
    fprintf(o, "  \"base\": {\"vertices\": %u, \"faces\": %u, \"bits\": %.0f},\n", r->base_vertices,
            r->base_faces, r->base_bits);
    fputs("  \"diagonal\": ", o);
    jnum(o, r->diagonal);
    fputs(",\n  \"step\": ", o);
    jnum(o, r->step);
    fprintf(o, ",\n  \"step_bits\": %u,\n", r->bits);
    fputs("  \"per_level\": [\n", o);
    for (unsigned j = 1; j <= r->levels; j++) {
        const srs_analysis_level *L = &r->level[j];
        fprintf(o, "    {\"level\": %u, \"count\": %llu, \"optimizable\": %llu,\n", j,
                (unsigned long long)L->count, (unsigned long long)L->optimizable);
        for (int k = 0; k < 2; k++) {
            fprintf(o, "      \"%s\": {\"entropy\": ", k ? "optimized" : "classical");
            jarr3(o, L->entropy[k]);
            fputs(", \"l1\": ", o);
            jarr3(o, L->l1[k]);
            fputs("},\n", o);
        }
        jfit(o, "alpha_n", &L->alpha_n, "pre-update evens E");
        jfit(o, "alpha_t", &L->alpha_t, "M^{j-1}");
        fputs("      \"gamma\": {\"raw\": ", o);
        jnum(o, L->gamma_raw);
        fputs(", \"significance\": ", o);
        jnum(o, L->gamma_significance);
        fprintf(o, ", \"reason\": \"%s\", \"used\": ", L->gamma_reason_name);
        jnum(o, L->gamma_used);
        fprintf(o, "}}%s\n", j < r->levels ? "," : "");
    }
    fputs("  ],\n", o);
    fputs("  \"total_bits\": {\"classical\": ", o);
    jnum(o, r->total_bits[0]);
    fputs(", \"optimized\": ", o);
    jnum(o, r->total_bits[1]);
    fputs("},\n  \"bits_per_vertex\": {\"classical\": ", o);
    jnum(o, r->bits_per_vertex[0]);
    fputs(", \"optimized\": ", o);
    jnum(o, r->bits_per_vertex[1]);
    fputs("},\n  \"reduction\": ", o);
    jnum(o, r->reduction);
    fprintf(o, ",\n  \"side_bits\": %.0f,\n", r->side_bits);
    fprintf(o, "  \"run\": {\"threads\": %d, \"processes\": %d, \"seconds\": %.3f, \"peak_rss_kib\": %ld}\n}\n",
            threads, cli_ranks_size(), secs, rss_kib);
}

static void print_table(FILE *o, const char *in, const srs_analysis *r)
{
    fprintf(o, "%s: %u %s, %llu vertices in M^N (base %u vertices, %u %s)\n",
            strcmp(in, "-") ? in : "(stdin)", r->levels, cli_plural(r->levels, "level", "levels"),
            (unsigned long long)r->vertices, r->base_vertices, r->base_faces,
            cli_plural(r->base_faces, "face", "faces"));
    if (r->bits)
        fprintf(o, "quantization step q = %.6g (bounding-box diagonal %.6g / 2^%u)\n", r->step,
                r->diagonal, r->bits);
    else
        fprintf(o, "quantization step q = %.6g (given; bounding-box diagonal %.6g)\n", r->step, r->diagonal);
    fputs("\nentropy, bits per coefficient (res 1 = coarsest)\n", o);
    fputs("res     coefs   optimiz. |  classical  t1     t2      n |  optimized  t1     t2      n\n", o);
    for (unsigned j = 1; j <= r->levels; j++) {
        const srs_analysis_level *L = &r->level[j];
        fprintf(o, "%3u %9llu %9llu |", j, (unsigned long long)L->count,
                (unsigned long long)L->optimizable);
        for (int k = 0; k < 2; k++) {
            fputs("        ", o);
            for (int c = 0; c < 3; c++) fprintf(o, " %6.3f", L->entropy[k][c]);
            fputs(k ? "\n" : " |", o);
        }
    }
    fprintf(o, "total bits (coefficients only): classical %.0f (%.3f bpv), optimized %.0f (%.3f bpv), "
            "reduction %.2f %%\n", r->total_bits[0], r->bits_per_vertex[0], r->total_bits[1], r->bits_per_vertex[1],
            100.0 * r->reduction);
    fprintf(o, "reported apart: base mesh %.0f bits (%u positions x 3 x 64), side information "
            "%.0f bits (5 x 64 per level, as a .srw stores it; a .srz needs a few bytes)\n",
            r->base_bits, r->base_vertices, r->side_bits);

    fputs("\nL1 norms of the coded coefficients\n", o);
    fputs("res |  classical  t1           t2           n |  optimized  t1           t2           n\n", o);
    for (unsigned j = 1; j <= r->levels; j++) {
        fprintf(o, "%3u |", j);
        for (int k = 0; k < 2; k++) {
            fputs("          ", o);
            for (int c = 0; c < 3; c++) fprintf(o, " %12.6g", r->level[j].l1[k][c]);
            fputs(k ? "\n" : " |", o);
        }
    }

    fputs("\nfits of the optimized scheme (L1 objectives over the optimizable rows;\n"
          "alpha_n uses the frames of the pre-update evens E, alpha_t those of M^{j-1})\n", o);
    fputs("res filter     a          b           c          F(fit)       F(classical)  cert flat\n", o);
    for (unsigned j = 1; j <= r->levels; j++) {
        const srs_analysis_fit *f[2] = {&r->level[j].alpha_n, &r->level[j].alpha_t};
        for (int k = 0; k < 2; k++)
            fprintf(o, "%3u %-7s %10.7f %11.8f %11.8f %12.6g %12.6g  %-4s %s\n", j,
                    k ? "tang." : "normal", f[k]->a, f[k]->b, f[k]->c, f[k]->objective,
                    f[k]->objective_classical, f[k]->certified ? "yes" : "NO",
                    f[k]->flat ? "yes" : "no");
    }
    fputs("classical filter: a = 0.5, b = 0.125, c = -0.0625 at every level\n", o);

    fputs("\nupdate weight gamma (mean-preserving, DESIGN 3.4)\n", o);
    fputs("res      raw         significance  reason     used\n", o);
    for (unsigned j = 1; j <= r->levels; j++) {
        const srs_analysis_level *L = &r->level[j];
        fprintf(o, "%3u %14.8g %12.4g   %-9s %.10g\n", j, L->gamma_raw, L->gamma_significance,
                L->gamma_reason_name, L->gamma_used);
    }
}

int cmd_analyze(int argc, char **argv)
{
    const char *in = NULL;
    xf_common com = {0, 0};
    srs_analyze_options opts = {0, 12};
    int json = 0;
    for (int i = 1; i < argc; i++) {
        int m;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(analyze_help, stdout); return CLI_OK; }
        if ((m = xf_common_opt("analyze", argc, argv, &i, &com))) { if (m < 0) return -m; continue; }
        if (!strcmp(argv[i], "--json")) json = 1;
        else if ((m = cli_step_opt("analyze", argc, argv, &i, &opts.step, &opts.bits))) {
            if (m < 0) return -m;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("analyze", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else return cli_usage("analyze", "more than one input");
    }
    if (!in) return cli_usage("analyze", "no input file");
    if (cli_guard_input("analyze", in, CLI_WANT(SRS_SNIFF_SRM))) return CLI_FAIL;
    srs_ctx *ctx = xf_ctx(&com);
    if (!ctx) return cli_errorf("analyze", "out of memory");
    srs_reader *f = NULL;
    srs_analysis *rep = calloc(1, sizeof *rep);
    double t0 = xf_now();
    int rc = rep ? cli_reader_open("analyze", ctx, in, &f) : cli_errorf("analyze", "out of memory");
    srs_input rin = srs_input_reader(f);
    if (!rc && srs_analyze_mesh(ctx, &rin, &opts, rep)) rc = cli_error("analyze", ctx);
    if (!rc) {
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        int threads = cli_threads(com.threads);
        double secs = xf_now() - t0;
        if (json) print_json(stdout, in, rep, threads, secs, ru.ru_maxrss);
        else print_table(stdout, in, rep);
        if (fflush(stdout)) rc = cli_errorf("analyze", "cannot write the output");
        /* differs from run to run, so not among the results on stdout */
        else cli_note(0, "analyze", "%.3f s, peak RSS %.1f MiB, %d thread%s; working arrays (peak) "
                      "%.1f MiB RAM, %.1f MiB temporary files", secs, ru.ru_maxrss / 1024.0, threads,
                      threads == 1 ? "" : "s", (double)rep->peak_ram / 1048576.0,
                      (double)rep->peak_file / 1048576.0);
    }
    free(rep);
    srs_reader_free(f);
    srs_ctx_free(ctx);
    return rc;
}
