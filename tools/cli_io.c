/* cli_io.c -- outputs renamed into place, whole inputs, container opening. */
#include "cli.h"
#include "api/api_io.h"
#include "container/container.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

/* The temporary output being written, for the signal handler. One command
 * writes at most a few outputs, one at a time. */
static char *volatile pending_tmp;

static void on_signal(int sig)
{
    char *t = pending_tmp;
    if (t) unlink(t);
    signal(sig, SIG_DFL);
    raise(sig);
}

static void install_handlers(void)
{
    static int done;
    if (done) return;
    done = 1;
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGHUP, on_signal);
    signal(SIGPIPE, SIG_IGN); /* EPIPE is reported as an I/O error instead */
}

int cli_out_open(const char *cmd, const char *path, int binary, cli_out *o)
{
    memset(o, 0, sizeof *o);
    o->fd = -1;
    install_handlers();
    if (!path) return cli_usage(cmd, "no output given (-o FILE, or -o - for stdout)");
    if (!strcmp(path, "-")) {
        if (binary && isatty(STDOUT_FILENO))
            return cli_usage(cmd, "refusing to write binary data to a terminal");
        o->fd = STDOUT_FILENO;
        o->is_stdout = 1;
        return CLI_OK;
    }
    struct stat st;
    if (!cli_g.force && stat(path, &st) == 0)
        return cli_errorf(cmd, "%s exists (use -f to overwrite)", path);
    size_t n = strlen(path);
    o->path = malloc(n + 1);
    o->tmp = malloc(n + 32);
    if (!o->path || !o->tmp) { cli_out_abort(o); return cli_errorf(cmd, "out of memory"); }
    memcpy(o->path, path, n + 1);
    snprintf(o->tmp, n + 32, "%s.tmp-XXXXXX", path);
    o->fd = mkstemp(o->tmp);
    if (o->fd < 0) {
        int e = errno;
        free(o->tmp);
        o->tmp = NULL;
        cli_out_abort(o);
        return cli_errorf(cmd, "cannot create %s: %s", path, strerror(e));
    }
    fchmod(o->fd, 0644);
    pending_tmp = o->tmp;
    return CLI_OK;
}

int cli_out_commit(const char *cmd, cli_out *o)
{
    if (o->is_stdout) return CLI_OK;
    if (o->fd < 0 || !o->tmp) return CLI_FAIL;
    int fd = o->fd;
    o->fd = -1;
    if (close(fd) != 0 || rename(o->tmp, o->path) != 0) {
        int e = errno;
        cli_out_abort(o);
        return cli_errorf(cmd, "cannot write %s: %s", o->path ? o->path : "?", strerror(e));
    }
    pending_tmp = NULL;
    free(o->tmp);
    o->tmp = NULL;
    free(o->path);
    o->path = NULL;
    return CLI_OK;
}

void cli_out_abort(cli_out *o)
{
    if (!o->is_stdout && o->fd >= 0) close(o->fd);
    o->fd = -1;
    if (o->tmp) {
        unlink(o->tmp);
        if (pending_tmp == o->tmp) pending_tmp = NULL;
        free(o->tmp);
    }
    free(o->path);
    o->tmp = o->path = NULL;
}

int cli_buf_load(const char *cmd, const char *path, cli_buf *b)
{
    memset(b, 0, sizeof *b);
    if (!(b->ctx = cli_ctx())) return cli_errorf(cmd, "out of memory reading %s", path);
    srs_input in = strcmp(path, "-") ? srs_input_path(path) : srs_input_fd(STDIN_FILENO);
    srs_in_bytes ib;
    if (srs_in_bytes_load(b->ctx, &in, &ib)) {
        const char *msg = srs_ctx_message(b->ctx);
        int rc;
        if (strcmp(path, "-")) {
            rc = cli_errorf(cmd, "%s", msg);
        } else {
            if (!strncmp(msg, "<fd 0>: ", 8)) msg += 8; /* the library's name for stdin */
            rc = cli_errorf(cmd, "<stdin>: %s", msg);
        }
        cli_buf_release(b);
        return rc;
    }
    b->data = ib.data;
    b->len = ib.len;
    b->mapped = ib.map;
    b->heap = ib.heap;
    return CLI_OK;
}

void cli_buf_release(cli_buf *b)
{
    if (b->ctx) {
        srs_in_bytes ib = {b->data, b->len, b->mapped, b->heap};
        srs_in_bytes_release(b->ctx, &ib);
        srs_ctx_free(b->ctx);
    }
    memset(b, 0, sizeof *b);
}

int cli_file_open(const char *cmd, srs_ctx *ctx, const char *path, srs_file **f)
{
    if (cli_ranks_size() > 1 && !strcmp(path, "-"))
        return cli_usage(cmd, "on several processes the input must be a file every process "
                              "can open (not stdin)");
    int rc = strcmp(path, "-") ? srs_file_open_path(ctx, path, f)
                               : srs_file_open_fd(ctx, STDIN_FILENO, f);
    if (rc) {
        const char *msg = srs_ctx_message(ctx);
        const char *name = strcmp(path, "-") ? path : "<stdin>";
        if (msg[0] && strstr(msg, name)) fprintf(stderr, "srstream %s: %s\n", cmd, msg);
        else fprintf(stderr, "srstream %s: %s: %s\n", cmd, name, msg[0] ? msg : srs_error_string(rc));
        return CLI_FAIL;
    }
    return CLI_OK;
}
