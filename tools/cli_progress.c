/* cli_progress.c -- the progress line on stderr and the JSON helpers. */
#include "cli.h"

#include <stdarg.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

enum { BAR_WIDTH = 24 };

/* The CLI is one process running one command: the line's state is global. */
static struct {
    int shown;      /* a line is on screen */
    size_t len;     /* its length, to blank it */
    double last;    /* when it was last drawn */
} line;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int cli_progress_enabled(void)
{
    if (cli_g.progress >= 0) return cli_g.progress;
    return !cli_g.quiet && isatty(STDERR_FILENO);
}

void cli_progress_cb(void *opaque, const char *stage, uint64_t done, uint64_t total)
{
    (void)opaque;
    double t = now();
    /* throttled, but the end of a stage is always drawn */
    if (line.shown && done < total && t - line.last < 0.1) return;
    line.last = t;
    if (done > total) done = total;
    unsigned fill = total ? (unsigned)(done * BAR_WIDTH / total) : 0;
    unsigned pct = total ? (unsigned)(done * 100 / total) : 0;
    char bar[BAR_WIDTH + 1];
    memset(bar, ' ', BAR_WIDTH);
    memset(bar, '=', fill);
    bar[BAR_WIDTH] = '\0';
    /* "gen: gen vertices 3/8" reads better as "gen: vertices 3/8" */
    size_t cl = cli_g.cmd ? strlen(cli_g.cmd) : 0;
    if (stage && cl && !strncmp(stage, cli_g.cmd, cl) && stage[cl] == ' ') stage += cl + 1;
    char buf[256];
    int n = snprintf(buf, sizeof buf, "%s: %s %llu/%llu [%s] %3u%%", cli_g.cmd ? cli_g.cmd : "srstream",
                     stage ? stage : "", (unsigned long long)done, (unsigned long long)total, bar, pct);
    if (n < 0) return;
    size_t len = (size_t)n < sizeof buf ? (size_t)n : sizeof buf - 1;
    /* pad over a longer previous line rather than use terminal escapes, so a
     * forced --progress into a file stays plain text */
    fprintf(stderr, "\r%s%*s", buf, line.len > len ? (int)(line.len - len) : 0, "");
    fflush(stderr);
    line.shown = 1;
    line.len = len;
}

void cli_progress_end(void)
{
    if (!line.shown) return;
    fprintf(stderr, "\r%*s\r", (int)line.len, "");
    fflush(stderr);
    line.shown = 0;
    line.len = 0;
}

void cli_note(int level, const char *cmd, const char *fmt, ...)
{
    if (cli_g.quiet || (level > 0 && !cli_g.verbose)) return;
    cli_progress_end();
    va_list ap;
    fprintf(stderr, "srstream %s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

void cli_json_str(FILE *o, const char *s)
{
    if (!s) { fputs("null", o); return; }
    fputc('"', o);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(o, "\\%c", c);
        else if (c < 0x20) fprintf(o, "\\u%04x", c);
        else fputc(c, o);
    }
    fputc('"', o);
}

int cli_json_check(const char *cmd, int json, const char *out)
{
    if (json && out && !strcmp(out, "-"))
        return cli_usage(cmd, "--json prints a summary on stdout: it needs -o FILE, not -o -");
    return CLI_OK;
}

int cli_json_summary(const char *cmd, const char *in, const char *out, uint64_t bytes, const char *extra, ...)
{
    printf("{\"command\": ");
    cli_json_str(stdout, cmd);
    printf(", \"input\": ");
    cli_json_str(stdout, in && !strcmp(in, "-") ? "(stdin)" : in);
    printf(", \"output\": ");
    cli_json_str(stdout, out);
    printf(", \"bytes\": %llu", (unsigned long long)bytes);
    if (extra) {
        va_list ap;
        printf(", ");
        va_start(ap, extra);
        vprintf(extra, ap);
        va_end(ap);
    }
    printf("}\n");
    return fflush(stdout) ? cli_errorf(cmd, "cannot write the JSON summary") : CLI_OK;
}
