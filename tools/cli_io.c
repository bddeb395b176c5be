/* cli_io.c -- outputs committed into place (srs_commit), inputs by name,
 * containers opened once (srs_reader). */
#include "cli.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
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
    /* a closed reader (| head) ends us as it ends any writer; under mpirun a
     * dead peer's socket must not kill the survivors, so EPIPE is an error */
    signal(SIGPIPE, cli_ranks_size() > 1 ? SIG_IGN : on_signal);
    /* past a file-size limit (ulimit -f) a write fails with EFBIG, which the
     * command reports and cleans up after, instead of the signal killing it
     * with its temporary output left behind */
    signal(SIGXFSZ, SIG_IGN);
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
    o->path = strdup(path);
    o->ctx = srs_ctx_create(NULL);
    if (!o->path || !o->ctx) { cli_out_abort(o); return cli_errorf(cmd, "out of memory"); }
    if (srs_commit_open(o->ctx, path, &o->commit)) {
        int e = errno;
        cli_out_abort(o);
        if (e == ENOMEM) return cli_errorf(cmd, "out of memory");
        return cli_errorf(cmd, "cannot create %s: %s", path, strerror(e));
    }
    /* the handler gets its own copy: the handle's name is freed on commit */
    if (!(o->tmp = strdup(srs_commit_temp_path(o->commit)))) {
        cli_out_abort(o);
        return cli_errorf(cmd, "out of memory");
    }
    o->fd = srs_commit_fd(o->commit);
    pending_tmp = o->tmp;
    return CLI_OK;
}

int cli_out_commit(const char *cmd, cli_out *o)
{
    if (o->is_stdout) return CLI_OK;
    if (o->fd < 0 || !o->commit) return CLI_FAIL;
    srs_commit *c = o->commit;
    o->commit = NULL;
    o->fd = -1;
    int rc = srs_commit_finish(c), e = errno;
    pending_tmp = NULL;
    if (rc) {
        cli_out_abort(o);
        return cli_errorf(cmd, "cannot write %s: %s", o->path ? o->path : "?", strerror(e));
    }
    cli_out_abort(o); /* frees the names and the context */
    return CLI_OK;
}

void cli_out_abort(cli_out *o)
{
    if (o->commit) {
        srs_commit_abort(o->commit); /* closes o->fd */
        o->commit = NULL;
        o->fd = -1;
    }
    if (!o->is_stdout && o->fd >= 0) close(o->fd);
    o->fd = -1;
    if (o->tmp && pending_tmp == o->tmp) pending_tmp = NULL;
    free(o->tmp);
    free(o->path);
    o->tmp = o->path = NULL;
    srs_ctx_free(o->ctx);
    o->ctx = NULL;
}

/* ---- cli_sink: a cli_out behind an srs_output ------------------------------ */

static int sink_write(void *opaque, const void *buf, size_t len)
{
    cli_sink *s = opaque;
    if (s->failed) return -1;
    if (!s->opened) {
        if ((s->failed = cli_out_open(s->cmd, s->path, s->binary, &s->o))) return -1;
        s->opened = 1;
    }
    const char *p = buf;
    while (len > 0) {
        ssize_t k = write(s->o.fd, p, len);
        if (k < 0) {
            if (errno == EINTR) continue;
            s->failed = cli_errorf(s->cmd, "write failed: %s", strerror(errno));
            return -1;
        }
        p += k;
        len -= (size_t)k;
        s->bytes += (uint64_t)k;
    }
    return 0;
}

int cli_sink_open(cli_sink *s, const char *cmd, const char *path, int binary, int lazy)
{
    memset(s, 0, sizeof *s);
    s->cmd = cmd;
    s->path = path;
    s->binary = binary;
    s->o = (cli_out)CLI_OUT_CLOSED;
    if (lazy) return CLI_OK;
    int rc = cli_out_open(cmd, path, binary, &s->o);
    if (!rc) s->opened = 1;
    return rc;
}

srs_output cli_sink_output(cli_sink *s) { return srs_output_callback(sink_write, s); }

int cli_sink_error(cli_sink *s, srs_ctx *ctx)
{
    return s->failed ? s->failed : cli_error(s->cmd, ctx);
}

int cli_sink_commit(cli_sink *s)
{
    if (s->failed) return s->failed;
    if (!s->opened) {
        if ((s->failed = cli_out_open(s->cmd, s->path, s->binary, &s->o))) return s->failed;
        s->opened = 1;
    }
    return cli_out_commit(s->cmd, &s->o);
}

void cli_sink_abort(cli_sink *s) { cli_out_abort(&s->o); }

/* ---- inputs ----------------------------------------------------------------- */

int cli_in_open(const char *cmd, const char *path, cli_in *ci)
{
    memset(ci, 0, sizeof *ci);
    ci->path = path;
    if (!strcmp(path, "-")) {
        ci->fd = STDIN_FILENO;
        ci->name = "<stdin>";
    } else {
        ci->fd = open(path, O_RDONLY | O_CLOEXEC);
        if (ci->fd < 0) return cli_errorf(cmd, "cannot open '%s': %s", path, strerror(errno));
        ci->owned = 1;
        ci->name = path;
    }
    ci->in = srs_input_fd(ci->fd);
    return CLI_OK;
}

void cli_in_close(cli_in *ci)
{
    if (ci->owned && ci->fd >= 0) close(ci->fd);
    ci->fd = -1;
    ci->owned = 0;
}

int cli_in_error(const char *cmd, srs_ctx *ctx, const cli_in *ci)
{
    const char *msg = cli_message(cmd, ctx);
    char tag[32];
    int n = snprintf(tag, sizeof tag, "<fd %d>: ", ci->fd);
    /* the library names a descriptor input by its number; the user gave a name */
    if (n > 0 && !strncmp(msg, tag, (size_t)n)) return cli_errorf(cmd, "%s: %s", ci->name, msg + n);
    return cli_error(cmd, ctx);
}

int cli_open_error(const char *cmd, srs_ctx *ctx, const char *path)
{
    cli_progress_end();
    const char *msg = cli_message(cmd, ctx);
    const char *name = strcmp(path, "-") ? path : "<stdin>";
    if (msg[0] && strstr(msg, name)) fprintf(stderr, "srstream %s: %s\n", cmd, msg);
    else fprintf(stderr, "srstream %s: %s: %s\n", cmd, name, msg[0] ? msg : srs_error_string(srs_ctx_error(ctx)));
    return CLI_FAIL;
}

int cli_reader_open(const char *cmd, srs_ctx *ctx, const char *path, srs_reader **r)
{
    *r = NULL;
    if (cli_ranks_size() > 1 && !strcmp(path, "-"))
        return cli_usage(cmd, "on several processes the input must be a file every process "
                              "can open (not stdin)");
    srs_input in = strcmp(path, "-") ? srs_input_path(path) : srs_input_fd(STDIN_FILENO);
    return srs_reader_open(ctx, &in, r) ? cli_open_error(cmd, ctx, path) : CLI_OK;
}
