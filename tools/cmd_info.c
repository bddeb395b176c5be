/* cmd_info.c -- `srstream info FILE`: placeholder until the container lands. */
#include "cli.h"

int cmd_info(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    return cli_errorf("info", "not available in this build yet");
}
