/*
 * cli_input.h -- inputs of the commands that read through the public API:
 * "-" is stdin, and failures name it "<stdin>" as the rest of the CLI does.
 */
#ifndef SRS_CLI_INPUT_H
#define SRS_CLI_INPUT_H

#include "srstream.h"

/* srs_input_fd(0) for "-", else srs_input_path(path). */
srs_input cli_input(const char *path);
/* As cli_error, with the library's name for stdin ("<fd 0>") shown as
 * "<stdin>". Returns CLI_FAIL. */
int cli_input_error(const char *cmd, srs_ctx *ctx);

#endif
