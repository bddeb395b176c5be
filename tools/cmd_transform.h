/*
 * cmd_transform.h -- what the forward, inverse and dump commands share:
 * the -T / --mem options and the verbose report.
 */
#ifndef SRS_CMD_TRANSFORM_H
#define SRS_CMD_TRANSFORM_H

#include "cli.h"

typedef struct {
    int threads;     /* -T N, 0 = not given */
    uint64_t mem;    /* --mem SIZE, 0 = not given */
} xf_common;

/* Matches -T N / --threads N / --mem SIZE at argv[*i]: 1 consumed, 0 not
 * this option, CLI_USAGE (negated) on a bad value (message printed). */
int xf_common_opt(const char *cmd, int argc, char **argv, int *i, xf_common *c);
/* Matches --zstd (level 3) or --zstd=L at arg: 1, 0 or -CLI_USAGE. */
int xf_zstd_opt(const char *cmd, const char *arg, int *level);
/* A context with the options applied; NULL if out of memory. */
srs_ctx *xf_ctx(const xf_common *c);
/* Prints the run's figures to stderr (for -v). */
void xf_report(const char *cmd, const srs_transform_result *rep, double seconds);
/* After a successful run: the -v report, and the --json summary of an
 * output file when json is set. Returns CLI_OK or CLI_FAIL. */
int xf_finish(const char *cmd, const char *in, const char *out, uint64_t bytes, int json,
              const srs_transform_result *rep, double seconds);
/* Monotonic seconds. */
double xf_now(void);

/* A whole-file transform: srs_forward or srs_inverse. */
typedef int (*xf_fn)(srs_ctx *ctx, const srs_input *in, const srs_transform_options *o, srs_output *out);
/* A command's own options: matches argv[*i] (advancing *i past a value)
 * and sets *opts; 1 matched, 0 not its option, -CLI_USAGE on a bad value
 * (message printed). */
typedef int (*xf_opt_fn)(const char *cmd, int argc, char **argv, int *i, srs_transform_options *opts);
/* A whole transform command (forward, inverse): parses --help (prints help),
 * --json, -T/--mem, --zstd[=L], -o and the input, offering every other
 * argument to `own` first; then runs fn from the input (of container kind
 * `kind`, checked before the output is created) to the output, and
 * xf_finish. Prints its errors; returns a CLI exit code. */
int xf_main(const char *cmd, int argc, char **argv, const char *help, int kind, xf_fn fn, xf_opt_fn own);

#define XF_COMMON_HELP \
    CLI_THREADS_HELP \
    "  --mem SIZE           working-memory budget, e.g. 512M (default 256M); larger\n" \
    "                       arrays go to unlinked temporary files in $TMPDIR\n"

#endif
