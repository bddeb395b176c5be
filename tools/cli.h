/*
 * cli.h -- what the srstream commands share: option parsing helpers, opening
 * inputs and outputs ("-" is stdin/stdout), and uniform error reporting.
 *
 * Exit codes (documented in --help, README.md, docs/guide/CLI.md, docs/guide/srstream.1):
 *   0 success, 1 the data or an I/O operation failed, 2 usage error,
 *   128+N killed by signal N (e.g. 130 for Ctrl-C; outputs are removed).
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

/* Global options, parsed by main before the command name and also accepted
 * among the command's arguments (main takes them out before the command
 * sees its argv). */
typedef struct {
    int quiet;    /* -q, --quiet: errors only on stderr */
    int verbose;  /* -v, --verbose: the commands' reports on stderr */
    int force;    /* -f, --force: overwrite existing outputs */
    int progress; /* --progress 1, --no-progress 0, default -1: when stderr is a terminal and not -q */
    const char *cmd; /* the command being run, for messages */
    int max_input_set;   /* --max-input SIZE given: */
    uint64_t max_input;  /* the context's max_input_bytes (0 = no limit) */
} cli_globals;
extern cli_globals cli_g;

/* "srstream CMD: message" on stderr, after clearing a progress line:
 * level 0 is shown unless -q, level 1 only with -v (and not -q). */
void cli_note(int level, const char *cmd, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* ---- progress on stderr (tools/cli_progress.c) ------------------------- */
/* Is a progress line wanted (the rule of cli_globals.progress)? */
int cli_progress_enabled(void);
/* The library callback (srs_progress_fn): one line "CMD: STAGE d/t [===  ] p%",
 * rewritten in place at most ~10 times a second. opaque: unused. */
void cli_progress_cb(void *opaque, const char *stage, uint64_t done, uint64_t total);
/* Erases the progress line if one is shown (before any other stderr output). */
void cli_progress_end(void);

/* ---- JSON on stdout ----------------------------------------------------- */
/* Writes s as a JSON string literal (quotes, escapes; NULL -> null). */
void cli_json_str(FILE *o, const char *s);
/* --json with an output file: the summary goes to stdout, so the output must
 * not be stdout. Returns CLI_OK or CLI_USAGE (message printed). */
int cli_json_check(const char *cmd, int json, const char *out);
/* Prints {"command": CMD, "input": IN, "output": OUT, "bytes": N, <extra>}
 * and a newline on stdout; extra (printf format, may be NULL) holds further
 * members without the leading comma. Returns CLI_OK or CLI_FAIL when stdout
 * cannot be written. */
int cli_json_summary(const char *cmd, const char *in, const char *out, uint64_t bytes, const char *extra, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 5, 6)))
#endif
    ;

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

/* Creates a context with the CLI's settings (progress callback when wanted). */
srs_ctx *cli_ctx(void);

/* ---- outputs: "-" is stdout; files are written to a temporary file in the
 * target directory and renamed into place by cli_out_commit, so a failure or
 * Ctrl-C never leaves a partial file; an existing file needs -f. ---------- */
typedef struct {
    int fd;
    int is_stdout;
    char *path; /* final path (NULL for stdout) */
    char *tmp;  /* temporary path while writing (a copy for the signal handler) */
    srs_commit *commit; /* the library's committed file */
    srs_ctx *ctx;       /* the commit's context */
} cli_out;
/* A cli_out that is not open (what cli_out_abort accepts before any open). */
#define CLI_OUT_CLOSED {-1, 0, NULL, NULL, NULL, NULL}

/* Opens an output. binary outputs refuse a terminal on stdout. Prints the
 * error itself; returns CLI_OK, CLI_FAIL or CLI_USAGE. */
int cli_out_open(const char *cmd, const char *path, int binary, cli_out *o);
/* Flushes and renames into place (stdout: nothing). Returns CLI_OK/CLI_FAIL. */
int cli_out_commit(const char *cmd, cli_out *o);
/* Removes the temporary file; safe after commit and on a zeroed cli_out. */
void cli_out_abort(cli_out *o);

/* An srs_output onto a cli_out, for the library's operations. lazy: the
 * output is opened at the first write (so that the input's errors come
 * first), else now. Write errors are printed as they happen; after a
 * failed operation cli_sink_error prints the context's message unless the
 * sink already printed its own, and returns the exit code. */
typedef struct {
    const char *cmd, *path;
    int binary;
    cli_out o;
    int opened;
    int failed;     /* the exit code of a failure already printed */
    uint64_t bytes; /* written so far */
} cli_sink;
int cli_sink_open(cli_sink *s, const char *cmd, const char *path, int binary, int lazy);
srs_output cli_sink_output(cli_sink *s);
int cli_sink_error(cli_sink *s, srs_ctx *ctx);
/* Opens the output if nothing was written yet, then commits it. */
int cli_sink_commit(cli_sink *s);
void cli_sink_abort(cli_sink *s);

/* ---- inputs by name ("-" is stdin) ------------------------------------- */
typedef struct {
    srs_input in;     /* a descriptor input */
    int fd, owned;
    const char *path; /* as given */
    const char *name; /* for messages: the path or "<stdin>" */
} cli_in;
/* Opens path (prints "cannot open 'PATH': reason"); returns a CLI code. */
int cli_in_open(const char *cmd, const char *path, cli_in *ci);
void cli_in_close(cli_in *ci);
/* Prints the context's error with the library's "<fd N>" replaced by the
 * input's name; returns CLI_FAIL. */
int cli_in_error(const char *cmd, srs_ctx *ctx, const cli_in *ci);
/* Prints a failure to open container `path`: the message, prefixed with
 * the name unless it holds it already; returns CLI_FAIL. */
int cli_open_error(const char *cmd, srs_ctx *ctx, const char *path);
/* Opens a container ("-" = stdin, spooled); prints errors. */
int cli_reader_open(const char *cmd, srs_ctx *ctx, const char *path, srs_reader **r);

/* ---- several processes under mpirun (tools/cli_ranks.c, docs/guide/MPI.md) ---- */
/* MPI_Init in the `make mpi` build (then stdout and stderr of ranks other
 * than 0 go to /dev/null); -1 on failure. Trivial in the normal build. */
int cli_ranks_init(int *argc, char ***argv);
int cli_ranks_size(void);
int cli_ranks_rank(void);
/* Attaches the process group to a new context (several processes only). */
void cli_ranks_attach(srs_ctx *ctx);
/* Rank 0's path[cap] to every process (a collective); -1 on failure. */
int cli_ranks_share_path(char *path, size_t cap);
void cli_ranks_barrier(void);
/* 1 if cmd runs with this many processes (several: analyze, forward, inverse). */
int cli_ranks_command_ok(const char *cmd);
/* Per-process peak RSS under -v, MPI_Finalize (MPI_Abort when this process
 * failed alone, so that no other process waits for it); returns rc. */
int cli_ranks_finish(int rc);


/* ---- guidance (tools/cli_guard.c) --------------------------------------- */
/* Bits of srs_sniffed kinds a command reads. */
#define CLI_WANT(k) (1u << (k))
#define CLI_WANT_MESH (CLI_WANT(SRS_SNIFF_OBJ) | CLI_WANT(SRS_SNIFF_PLY) | CLI_WANT(SRS_SNIFF_OFF))
/* A file input whose first bytes are a kind outside want: prints "PATH is
 * a .srz stream: run `srstream decode` first" (or what else fits) and
 * returns CLI_FAIL; CLI_OK otherwise, and for stdin (read once, by the
 * library) or a file that cannot be opened (the command says why). */
int cli_guard_input(const char *cmd, const char *path, unsigned want);
/* An output name ending in an extension srstream reads (srm srw srz obj
 * ply off) outside writes (space-separated, the first is the one named in
 * the message) is a usage error unless the format was given explicitly. */
int cli_guard_output(const char *cmd, const char *path, const char *writes, int explicit_format);
/* The usage error for a second input argument: "did you mean -o ARG?". */
int cli_guard_second_input(const char *cmd, const char *arg);
/* "CMD: dropped vertex normals and ... (srstream keeps positions only)"
 * for srs_import_result.dropped bits; nothing when 0. */
void cli_note_dropped(const char *cmd, unsigned dropped);
/* ---- options every command spells the same way (tools/cli_opts.c) ------ */
/* Upper bound of -T; the default is the online CPU count, capped by it. */
#define CLI_THREADS_MAX 1024
#define CLI_THREADS_HELP \
    "  -T N, --threads N    worker threads, 1..1024 (default: all online CPUs);\n" \
    "                       results do not depend on it\n"
/* -T N / --threads N at argv[*i]: 1 taken (*threads set), 0 not this
 * option, -CLI_USAGE on a bad or missing value (message printed). */
int cli_threads_opt(const char *cmd, int argc, char **argv, int *i, int *threads);
/* threads, or when 0 (not given) the online CPU count capped by CLI_THREADS_MAX. */
int cli_threads(int threads);
/* --step Q (alias --q) and --bits B (alias --quant-bits), the quantisation
 * step as an absolute value or as the bounding-box diagonal / 2^B: 1 taken
 * (--step sets *step; --bits sets *bits and clears *step, so the last one
 * given wins), 0 not these options, -CLI_USAGE on a bad value (printed). */
int cli_step_opt(const char *cmd, int argc, char **argv, int *i, double *step, unsigned *bits);
/* The help lines of --step / --bits, with the command's default B. */
#define CLI_STEP_HELP(B) \
    "  --step Q             quantisation step (absolute; alias --q)\n" \
    "  --bits B             step = bounding-box diagonal of M^N / 2^B, 1..52\n" \
    "                       (default " #B "; alias --quant-bits)\n"
/* The context's message without a leading "CMD: " (some library messages
 * name the operation, which is the command's name here). */
const char *cli_message(const char *cmd, srs_ctx *ctx);
/* one if n == 1, else many: "1 level", "2 levels". */
const char *cli_plural(uint64_t n, const char *one, const char *many);
/* The largest level count the commands accept: the context's max_levels. */
unsigned cli_max_levels(void);

#endif
