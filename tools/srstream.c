/*
 * srstream.c -- the command-line tool: global options and the command table.
 * Each command lives in tools/cmd_NAME.c as one function.
 */
#include "cli.h"

#include <errno.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

cli_globals cli_g;

int cmd_info(int argc, char **argv);
int cmd_import(int argc, char **argv);
int cmd_export(int argc, char **argv);
int cmd_gen(int argc, char **argv);
int cmd_dist(int argc, char **argv);
int cmd_remesh(int argc, char **argv);
int cmd_forward(int argc, char **argv);
int cmd_analyze(int argc, char **argv);
int cmd_inverse(int argc, char **argv);
int cmd_dump(int argc, char **argv);
int cmd_encode(int argc, char **argv);
int cmd_decode(int argc, char **argv);
int cmd_rd(int argc, char **argv);

static const cli_command commands[] = {
    {"import", cmd_import, "flat OBJ/PLY/OFF mesh -> .srm (recovers the levels)"},
    {"export", cmd_export, "one level of a .srm -> OBJ/PLY/OFF"},
    {"info", cmd_info, "counts, topology, block layout of a .srm/.srw file"},
    {"gen", cmd_gen, "generate a deterministic semi-regular mesh (.srm)"},
    {"forward", cmd_forward, "lifted Butterfly wavelet transform: .srm -> .srw"},
    {"analyze", cmd_analyze, "entropy of classical vs optimized coefficients, fits, gamma"},
    {"inverse", cmd_inverse, "inverse wavelet transform: .srw -> .srm"},
    {"dump", cmd_dump, "coefficients of a .srw as CSV"},
    {"encode", cmd_encode, "progressive zerotree coding: .srm/.srw -> .srz"},
    {"decode", cmd_decode, "any prefix of a .srz -> mesh (.srm/.obj/.ply/.off)"},
    {"dist", cmd_dist, "surface distance (RMS, mean, Hausdorff) and PSNR of two meshes"},
    {"remesh", cmd_remesh, "any triangle mesh -> semi-regular .srm (simplify, subdivide, project)"},
    {"rd", cmd_rd, "rate-distortion sweep: bpv vs PSNR/Hausdorff per scheme, table/JSON/SVG"},
};
static const size_t n_commands = sizeof commands / sizeof commands[0];

static void print_help(FILE *out)
{
    fprintf(out,
            "srstream %s -- lifted Butterfly wavelets for semi-regular triangle meshes\n\n"
            "usage: srstream [-q|-v] [-f] COMMAND [ARGS...]\n"
            "       srstream COMMAND --help\n\ncommands:\n",
            SRS_VERSION_STRING);
    for (size_t i = 0; i < n_commands; i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\nglobal options (before or after COMMAND):\n"
                 "  -q, --quiet     errors only on stderr (results on stdout stay)\n"
                 "  -v, --verbose   the commands' reports (timings, per-level figures) on stderr\n"
                 "  -f, --force     overwrite existing output files\n"
                 "  --progress      a progress line on stderr, even when it is not a terminal\n"
                 "  --no-progress   no progress line (default: shown when stderr is a\n"
                 "                  terminal, unless -q)\n"
                 "  --max-input SIZE  at most SIZE bytes read from a pipe (stdin) into memory\n"
                 "                  or a spool file, e.g. 2G; 0 = no limit [16G]\n"
                 "  --version       print the version\n"
                 "\nfiles: '-' is stdin or stdout; outputs are written to a temporary file next\n"
                 "to the target and renamed into place, so a failure or Ctrl-C leaves no\n"
                 "partial file; binary data is never written to a terminal. Commands that\n"
                 "print results or write files take --json (one JSON object on stdout).\n"
                 "Temporary files for spooled input and working arrays go to $TMPDIR (/tmp).\n"
                 "\nexit status: 0 success, 1 failure (bad data, I/O error, existing output\n"
                 "without -f), 2 usage error (unknown option, bad value, binary output to a\n"
                 "terminal), 128+N killed by signal N (130 after Ctrl-C)\n");
}

int cli_error(const char *cmd, srs_ctx *ctx)
{
    cli_progress_end();
    int code = ctx ? srs_ctx_error(ctx) : SRS_E_NOMEM;
    const char *msg = ctx ? cli_message(cmd, ctx) : "";
    fprintf(stderr, "srstream %s: %s%s%s\n", cmd, msg[0] ? msg : srs_error_string(code),
            msg[0] ? "" : "", "");
    return CLI_FAIL;
}

/* "srstream CMD: " and the formatted message on stderr, without the newline
 * (the progress line, if any, is ended first). */
static void report_v(const char *cmd, const char *fmt, va_list ap)
{
    cli_progress_end();
    fprintf(stderr, "srstream %s: ", cmd);
    vfprintf(stderr, fmt, ap);
}

int cli_errorf(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    report_v(cmd, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return CLI_FAIL;
}

int cli_usage(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    report_v(cmd, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\ntry 'srstream %s --help'\n", cmd);
    return CLI_USAGE;
}

int cli_parse_u64(const char *s, int as_bytes, uint64_t *out)
{
    char *end;
    if (!s || !*s || *s == '-') return -1;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || end == s) return -1;
    uint64_t mul = 1, base = as_bytes ? 1024 : 1000;
    if (*end) {
        switch (*end) {
        case 'k': case 'K': mul = base; break;
        case 'm': case 'M': mul = base * base; break;
        case 'g': case 'G': mul = base * base * base; break;
        default: return -1;
        }
        end++;
        if (as_bytes && (*end == 'i' || *end == 'B')) end++;
        if (*end == 'B') end++;
        if (*end) return -1;
    }
    if (mul > 1 && v > UINT64_MAX / mul) return -1;
    *out = (uint64_t)v * mul;
    return 0;
}

int cli_opt(int argc, char **argv, int *i, const char *name, const char **val)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0) return 0;
    if (a[n] == '=') { *val = a + n + 1; return 1; }
    if (a[n] != '\0') return 0;
    if (*i + 1 >= argc) return -1;
    *val = argv[++*i];
    return 1;
}

srs_ctx *cli_ctx(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    if (ctx && cli_progress_enabled()) srs_ctx_set_progress(ctx, cli_progress_cb, NULL);
    if (ctx && cli_g.max_input_set) {
        srs_limits l = srs_ctx_limits(ctx);
        l.max_input_bytes = cli_g.max_input;
        srs_ctx_set_limits(ctx, &l);
    }
    cli_ranks_attach(ctx);
    return ctx;
}

/* --max-input SIZE (or =SIZE) at argv[*i]: 1 taken (*i moves past a
 * separate value), 0 not this option, -1 bad or missing value (printed). */
static int max_input_opt(int argc, char **argv, int *i)
{
    const char *val;
    int m = cli_opt(argc, argv, i, "--max-input", &val);
    if (m == 0) return 0;
    if (m < 0 || cli_parse_u64(val, 1, &cli_g.max_input)) {
        fprintf(stderr, "srstream: --max-input needs a size such as 512M or 4G (0 = no limit)\n");
        return -1;
    }
    cli_g.max_input_set = 1;
    return 1;
}

/* Sets the global option a names; 0 if it is not one. */
static int global_opt(const char *a)
{
    if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) cli_g.quiet = 1;
    else if (!strcmp(a, "-v") || !strcmp(a, "--verbose")) cli_g.verbose = 1;
    else if (!strcmp(a, "-f") || !strcmp(a, "--force")) cli_g.force = 1;
    else if (!strcmp(a, "--progress")) cli_g.progress = 1;
    else if (!strcmp(a, "--no-progress")) cli_g.progress = 0;
    else return 0;
    return 1;
}

/* Takes the global options out of a command's arguments (not after "--",
 * nor the value of -o), so that `srstream gen -f -o x.srm` works; returns
 * the new argc. */
static int strip_globals(int argc, char **argv)
{
    int n = 1, rest = 0, m;
    for (int k = 1; k < argc; k++) {
        if (!rest && !strcmp(argv[k], "--")) rest = 1;
        else if (!rest && !strcmp(argv[k - 1], "-o")) { /* a value */ }
        else if (!rest && global_opt(argv[k])) continue;
        else if (!rest && (m = max_input_opt(argc, argv, &k))) { if (m < 0) return -1; continue; }
        argv[n++] = argv[k];
    }
    argv[n] = NULL;
    return n;
}

static int run_main(int argc, char **argv);

int main(int argc, char **argv)
{
    /* A closed stdout (`srstream dump x.srw | head`) ends the command quietly
     * with 128+SIGPIPE, even when the parent ignored or blocked the signal
     * (before MPI_Init, which may install its own handling). */
    sigset_t pipe_set;
    sigemptyset(&pipe_set);
    sigaddset(&pipe_set, SIGPIPE);
    sigprocmask(SIG_UNBLOCK, &pipe_set, NULL);
    signal(SIGPIPE, SIG_DFL);
    if (cli_ranks_init(&argc, &argv)) return CLI_FAIL;
    return cli_ranks_finish(run_main(argc, argv));
}

static int run_main(int argc, char **argv)
{
    int i = 1;
    cli_g.progress = -1;
    for (; i < argc && argv[i][0] == '-' && argv[i][1]; i++) {
        const char *a = argv[i];
        int m;
        if (global_opt(a)) continue;
        else if ((m = max_input_opt(argc, argv, &i))) { if (m < 0) return CLI_USAGE; }
        else if (!strcmp(a, "--version")) { printf("srstream %s\n", SRS_VERSION_STRING); return 0; }
        else if (!strcmp(a, "-h") || !strcmp(a, "--help")) { print_help(stdout); return 0; }
        else { fprintf(stderr, "srstream: unknown option '%s'\n", a); print_help(stderr); return CLI_USAGE; }
    }
    if (i >= argc) { print_help(stderr); return CLI_USAGE; }
    for (size_t c = 0; c < n_commands; c++)
        if (!strcmp(argv[i], commands[c].name)) {
            cli_g.cmd = commands[c].name;
            if (!cli_ranks_command_ok(argv[i]))
                return cli_usage(argv[i], "only analyze, forward and inverse run on several "
                                          "processes (%d here)", cli_ranks_size());
            int n = strip_globals(argc - i, argv + i);
            if (n < 0) return CLI_USAGE;
            int rc = commands[c].run(n, argv + i);
            cli_progress_end();
            return rc;
        }
    fprintf(stderr, "srstream: unknown command '%s' (see 'srstream --help')\n", argv[i]);
    return CLI_USAGE;
}
