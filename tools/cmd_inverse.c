/* cmd_inverse.c -- `srstream inverse IN.srw -o OUT.srm`: undoes forward. */
#include "cmd_transform.h"

#include <string.h>

static const char inverse_help[] =
    "usage: srstream inverse IN.srw|- -o OUT.srm|- [options]\n"
    "Inverse wavelet transform: rebuilds the semi-regular mesh M^N from a .srw\n"
    "made by 'srstream forward' (to within 1e-12 of the bounding-box diagonal).\n"
    "  --f64                float64 records (default)\n"
    "  --f32                float32 records\n"
    XF_COMMON_HELP
    "  --zstd[=L]           compress the output (zstd level L, default 3)\n"
    "  --format srm         the output is a .srm whatever its name\n"
    "  --json               a JSON summary on stdout (needs -o FILE)\n";

/* --f32 | --f64 */
static int inverse_opt(const char *cmd, int argc, char **argv, int *i, srs_transform_options *opts)
{
    (void)cmd;
    (void)argc;
    if (!strcmp(argv[*i], "--f32")) opts->float32 = 1;
    else if (!strcmp(argv[*i], "--f64")) opts->float32 = 0;
    else return 0;
    return 1;
}

int cmd_inverse(int argc, char **argv)
{
    return xf_main("inverse", argc, argv, inverse_help, SRS_FILE_WAVELET, srs_inverse, inverse_opt);
}
