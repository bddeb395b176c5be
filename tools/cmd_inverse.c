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
    "  --json               a JSON summary on stdout (needs -o FILE)\n";

int cmd_inverse(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *val;
    xf_common com = {0, 0};
    srs_transform_opts opts = srs_transform_defaults();
    int json = 0;
    for (int i = 1; i < argc; i++) {
        int m;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(inverse_help, stdout); return CLI_OK; }
        if (!strcmp(argv[i], "--json")) { json = 1; continue; }
        if ((m = xf_common_opt("inverse", argc, argv, &i, &com))) { if (m < 0) return -m; continue; }
        if ((m = xf_zstd_opt("inverse", argv[i], &opts.zstd_level))) { if (m < 0) return -m; continue; }
        if (!strcmp(argv[i], "--f32")) opts.scalar = 4;
        else if (!strcmp(argv[i], "--f64")) opts.scalar = 8;
        else if ((m = cli_opt(argc, argv, &i, "-o", &val))) {
            if (m < 0) return cli_usage("inverse", "-o needs a value");
            out = val;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("inverse", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else return cli_usage("inverse", "more than one input");
    }
    if (!in) return cli_usage("inverse", "no input file");
    if (!out) return cli_usage("inverse", "no output given (-o FILE, or -o - for stdout)");
    if (cli_json_check("inverse", json, out)) return CLI_USAGE;
    return xf_run("inverse", &com, in, out, json, SRS_KIND_WAVELET, srs_transform_inverse, &opts);
}
