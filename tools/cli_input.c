/* cli_input.c -- public-API inputs named as the CLI names them. */
#include "cli_input.h"
#include "cli.h"

#include <string.h>

srs_input cli_input(const char *path)
{
    return strcmp(path, "-") ? srs_input_path(path) : srs_input_fd(0);
}

int cli_input_error(const char *cmd, srs_ctx *ctx)
{
    const char *msg = cli_message(cmd, ctx);
    static const char fd0[] = "<fd 0>: ";
    if (strncmp(msg, fd0, sizeof fd0 - 1)) return cli_error(cmd, ctx);
    return cli_errorf(cmd, "<stdin>: %s", msg + sizeof fd0 - 1);
}
