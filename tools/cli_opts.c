/* cli_opts.c -- options that every command spells and bounds the same way. */
#include "cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int cli_threads_opt(const char *cmd, int argc, char **argv, int *i, int *threads)
{
    const char *val;
    uint64_t u;
    int m = cli_opt(argc, argv, i, "-T", &val);
    if (!m) m = cli_opt(argc, argv, i, "--threads", &val);
    if (!m) return 0;
    if (m < 0 || cli_parse_u64(val, 0, &u) || u < 1 || u > CLI_THREADS_MAX)
        return -cli_usage(cmd, "-T needs a number of threads 1..%d", CLI_THREADS_MAX);
    *threads = (int)u;
    return 1;
}

int cli_threads(int threads)
{
    if (threads > 0) return threads;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)(n < CLI_THREADS_MAX ? n : CLI_THREADS_MAX) : 1;
}

int cli_step_opt(const char *cmd, int argc, char **argv, int *i, double *step, unsigned *bits)
{
    const char *val;
    int m;
    if ((m = cli_opt(argc, argv, i, "--step", &val)) || (m = cli_opt(argc, argv, i, "--q", &val))) {
        char *end;
        double q = m > 0 ? strtod(val, &end) : 0;
        if (m < 0 || *end || !(q > 0) || !isfinite(q))
            return -cli_usage(cmd, "--step needs a positive number");
        *step = q;
        return 1;
    }
    if ((m = cli_opt(argc, argv, i, "--bits", &val)) || (m = cli_opt(argc, argv, i, "--quant-bits", &val))) {
        uint64_t b;
        if (m < 0 || cli_parse_u64(val, 0, &b) || b < 1 || b > 52)
            return -cli_usage(cmd, "--bits needs an integer 1..52");
        *bits = (unsigned)b;
        *step = 0;
        return 1;
    }
    return 0;
}

unsigned cli_max_levels(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    unsigned n = ctx ? srs_ctx_limits(ctx).max_levels : 16;
    srs_ctx_free(ctx);
    return n;
}

const char *cli_message(const char *cmd, srs_ctx *ctx)
{
    const char *msg = srs_ctx_message(ctx);
    size_t n = strlen(cmd);
    return !strncmp(msg, cmd, n) && msg[n] == ':' && msg[n + 1] == ' ' ? msg + n + 2 : msg;
}

const char *cli_plural(uint64_t n, const char *one, const char *many) { return n == 1 ? one : many; }
