/*
 * cli.h -- what the srstream commands share: option parsing helpers, opening
 * inputs and outputs ("-" is stdin/stdout), and uniform error reporting.
 *
 * Exit codes (documented in README.md and docs/srstream.1):
 *   0 success, 1 the data or an I/O operation failed, 2 usage error.
 */
#ifndef SRS_CLI_H
#define SRS_CLI_H

#include "srstream.h"
#include <stdint.h>
#include <stdio.h>

enum { CLI_OK = 0, CLI_FAIL = 1, CLI_USAGE = 2 };

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv); /* argv[0] is the command name */
    const char *summary;
} cli_command;

/* Global options, parsed by main before the command. */
typedef struct {
    int quiet;   /* -q */
    int verbose; /* -v */
    int force;   /* -f: overwrite existing outputs */
} cli_globals;
extern cli_globals cli_g;

/* Prints "srstream CMD: message" for the context's last error; returns CLI_FAIL. */
int cli_error(const char *cmd, srs_ctx *ctx);
/* Prints "srstream CMD: <printf message>"; returns CLI_FAIL. */
int cli_errorf(const char *cmd, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Prints "srstream CMD: <message>" and "try 'srstream CMD --help'"; returns CLI_USAGE. */
int cli_usage(const char *cmd, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Parses an unsigned integer with optional K/M/G suffix (powers of 1024 when
 * as_bytes, else of 1000). Returns 0 on success. */
int cli_parse_u64(const char *s, int as_bytes, uint64_t *out);

/* Is this argument the option `name` (like "--level")? If its value is
 * attached ("--level=3") or the next argument, *val gets it and *i advances.
 * Returns 1 if matched with a value, -1 if matched but the value is missing,
 * 0 if not this option. */
int cli_opt(int argc, char **argv, int *i, const char *name, const char **val);

/* Creates a context with the CLI's settings (threads, memory budget). */
srs_ctx *cli_ctx(void);

/* ---- outputs: "-" is stdout; files are written to a temporary file in the
 * target directory and renamed into place by cli_out_commit, so a failure or
 * Ctrl-C never leaves a partial file; an existing file needs -f. ---------- */
typedef struct {
    int fd;
    int is_stdout;
    char *path; /* final path (NULL for stdout) */
    char *tmp;  /* temporary path while writing */
} cli_out;

/* Opens an output. binary outputs refuse a terminal on stdout. Prints the
 * error itself; returns CLI_OK, CLI_FAIL or CLI_USAGE. */
int cli_out_open(const char *cmd, const char *path, int binary, cli_out *o);
/* Flushes and renames into place (stdout: nothing). Returns CLI_OK/CLI_FAIL. */
int cli_out_commit(const char *cmd, cli_out *o);
/* Removes the temporary file; safe after commit and on a zeroed cli_out. */
void cli_out_abort(cli_out *o);

/* ---- whole inputs in memory (text mesh formats): mapped when regular,
 * read otherwise; "-" is stdin. ------------------------------------------ */
typedef struct {
    const void *data;
    size_t len;
    void *mapped; /* munmap on release */
    void *heap;   /* free on release */
} cli_buf;
int cli_buf_load(const char *cmd, const char *path, cli_buf *b);
void cli_buf_release(cli_buf *b);

/* Opens a container ("-" = stdin, spooled); prints errors. */
struct srs_file;
int cli_file_open(const char *cmd, srs_ctx *ctx, const char *path, struct srs_file **f);

#endif
