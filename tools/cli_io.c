/* cli_io.c -- outputs renamed into place, whole inputs, container opening. */
#include "cli.h"
#include "container.h"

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
    int fd = strcmp(path, "-") ? open(path, O_RDONLY) : STDIN_FILENO;
    if (fd < 0) return cli_errorf(cmd, "cannot open %s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
        void *p = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
        if (fd != STDIN_FILENO) close(fd);
        if (p == MAP_FAILED) return cli_errorf(cmd, "cannot map %s: %s", path, strerror(errno));
        b->data = b->mapped = p;
        b->len = (size_t)st.st_size;
        return CLI_OK;
    }
    size_t cap = 1 << 20, len = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (!buf) {
            if (fd != STDIN_FILENO) close(fd);
            return cli_errorf(cmd, "out of memory reading %s", path);
        }
        if (len == cap) {
            char *nb = realloc(buf, cap * 2);
            if (!nb) { free(buf); buf = NULL; continue; }
            buf = nb;
            cap *= 2;
        }
        ssize_t k = read(fd, buf + len, cap - len);
        if (k < 0 && errno == EINTR) continue;
        if (k < 0) {
            int e = errno;
            free(buf);
            if (fd != STDIN_FILENO) close(fd);
            return cli_errorf(cmd, "cannot read %s: %s", path, strerror(e));
        }
        if (k == 0) break;
        len += (size_t)k;
    }
    if (fd != STDIN_FILENO) close(fd);
    b->data = b->heap = buf;
    b->len = len;
    return CLI_OK;
}

void cli_buf_release(cli_buf *b)
{
    if (b->mapped) munmap(b->mapped, b->len);
    free(b->heap);
    memset(b, 0, sizeof *b);
}

int cli_file_open(const char *cmd, srs_ctx *ctx, const char *path, srs_file **f)
{
    if (cli_dist_size() > 1 && !strcmp(path, "-"))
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
