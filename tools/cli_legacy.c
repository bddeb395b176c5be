/* cli_legacy.c -- whole inputs in memory and containers opened through the
 * library's internals, for the commands that do not use the public API yet
 * (encode, decode, dist, rd). The other commands open inputs with
 * cli_in_open and srs_reader_open (cli_io.c). */
#include "cli.h"
#include "api/api_io.h"
#include "container/container.h"

#include <string.h>
#include <unistd.h>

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
    if (rc) return cli_open_error(cmd, ctx, path);
    return CLI_OK;
}
