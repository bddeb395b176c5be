/* cmd_export.c -- `srstream export IN.srm --level j --format obj|ply|off -o OUT`. */
#include "cli.h"
#include "convert/export.h"

#include <string.h>

static const char export_help[] =
    "usage: srstream export IN.srm|- -o OUT|- [options]\n"
    "Writes one level of a .srm as a flat triangle mesh, streaming.\n"
    "  --level J            level to export (default: the finest)\n"
    "  --format obj|ply|off output format (default: from the output name)\n"
    "  --binary             binary little-endian PLY\n"
    "  --order canonical|original\n"
    "                       vertex order: file order (default, bounded memory) or\n"
    "                       the order of the mesh given to import (O(V) memory)\n"
    "  --json               a JSON summary on stdout (needs -o FILE)\n";

int cmd_export(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *val;
    srs_export_opts opts = {UINT32_MAX, SRS_FMT_AUTO, 0, 0};
    int json = 0;
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(export_help, stdout); return CLI_OK; }
        else if ((m = cli_opt(argc, argv, &i, "-o", &val))) { if (m < 0) return cli_usage("export", "-o needs a value"); out = val; }
        else if ((m = cli_opt(argc, argv, &i, "--level", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u > 30) return cli_usage("export", "--level needs a number 0..30");
            opts.level = (unsigned)u;
        } else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m < 0 || (opts.format = srs_mesh_format_from_name(val)) == SRS_FMT_AUTO) return cli_usage("export", "--format takes obj, ply or off");
        } else if ((m = cli_opt(argc, argv, &i, "--order", &val))) {
            if (m < 0 || (strcmp(val, "original") && strcmp(val, "canonical"))) return cli_usage("export", "--order takes canonical or original");
            opts.original_order = !strcmp(val, "original");
        } else if (!strcmp(argv[i], "--binary")) opts.binary = 1;
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("export", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else return cli_usage("export", "more than one input");
    }
    if (!in) return cli_usage("export", "no input file");
    if (!out) return cli_usage("export", "no output given (-o FILE, or -o - for stdout)");
    if (cli_json_check("export", json, out)) return CLI_USAGE;
    if (opts.format == SRS_FMT_AUTO && out && strcmp(out, "-")) opts.format = srs_mesh_format_from_name(out);
    if (opts.format == SRS_FMT_AUTO) return cli_usage("export", "say --format obj|ply|off");
    if (opts.binary && opts.format != SRS_FMT_PLY) return cli_usage("export", "--binary is for PLY only");

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("export", "out of memory");
    srs_file *f = NULL;
    cli_out o = CLI_OUT_CLOSED;
    int rc = cli_file_open("export", ctx, in, &f);
    if (rc) goto done;
    if (opts.level == UINT32_MAX) opts.level = srs_file_desc(f)->levels;
    if ((rc = cli_out_open("export", out, opts.binary, &o))) goto done;
    srs_fd_sink fs = {ctx, o.fd, 0};
    if (srs_export_mesh(ctx, f, &opts, srs_sink_fd(&fs))) { rc = cli_error("export", ctx); goto done; }
    rc = cli_out_commit("export", &o);
    if (!rc) cli_note(1, "export", "level %u, %llu bytes", opts.level, (unsigned long long)fs.written);
    if (!rc && json)
        rc = cli_json_summary("export", in, out, fs.written, "\"level\": %u, \"format\": \"%s\", \"binary\": %s",
                              opts.level, opts.format == SRS_FMT_PLY ? "ply" : opts.format == SRS_FMT_OFF ? "off" : "obj",
                              opts.binary ? "true" : "false");
done:
    cli_out_abort(&o);
    srs_file_close(f);
    srs_ctx_free(ctx);
    return rc;
}
