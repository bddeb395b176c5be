/* cmd_export.c -- `srstream export IN.srm --level j --format obj|ply|off -o OUT`. */
#include "cli.h"

#include <string.h>

static const char export_help[] =
    "usage: srstream export IN.srm|- -o OUT|- [options]\n"
    "Writes one level of a .srm as a flat triangle mesh, streaming.\n"
    "  --level J            level to export (default: the finest)\n"
    "  --format obj|ply|off output format (default: from the output name)\n"
    "  --binary             binary little-endian PLY\n"
    "  --f32 | --f64        PLY coordinates as float32 (default, what PLY readers\n"
    "                       expect) or float64 (every bit kept); OBJ/OFF text is\n"
    "                       always the shortest that reads back to the stored value\n"
    "  --order canonical|original|shuffled\n"
    "                       vertex order: file order (default), the order of the\n"
    "                       mesh given to import, or vertices and faces in a\n"
    "                       pseudo-random order fixed by --seed (default 1)\n"
    "  --seed S             the shuffled order's seed\n"
    "  --mem SIZE           working memory, e.g. 64M (default 256M); beyond it the\n"
    "                       original and shuffled orders use temporary files\n"
    "  --json               a JSON summary on stdout (needs -o FILE)\n";

int cmd_export(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *val;
    srs_export_options opts = {0};
    int json = 0, precision = 0, seeded = 0;
    uint64_t seed = 1, mem = 0;
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(export_help, stdout); return CLI_OK; }
        else if ((m = cli_opt(argc, argv, &i, "-o", &val))) { if (m < 0) return cli_usage("export", "-o needs a value"); out = val; }
        else if ((m = cli_opt(argc, argv, &i, "--level", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u > cli_max_levels())
                return cli_usage("export", "--level needs a number 0..%u", cli_max_levels());
            opts.level = (unsigned)u;
            opts.use_level = 1;
        } else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m < 0 || (opts.format = srs_format_from_name(val)) == SRS_FORMAT_AUTO) return cli_usage("export", "--format takes obj, ply or off");
        } else if ((m = cli_opt(argc, argv, &i, "--order", &val))) {
            if (m < 0 || (strcmp(val, "original") && strcmp(val, "canonical") && strcmp(val, "shuffled")))
                return cli_usage("export", "--order takes canonical, original or shuffled");
            opts.original_order = !strcmp(val, "original");
            opts.shuffled_order = !strcmp(val, "shuffled");
        } else if ((m = cli_opt(argc, argv, &i, "--seed", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &seed)) return cli_usage("export", "--seed needs a number");
            seeded = 1;
        } else if ((m = cli_opt(argc, argv, &i, "--mem", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &mem) || mem == 0)
                return cli_usage("export", "--mem needs a size such as 512M or 2G");
        } else if (!strcmp(argv[i], "--binary")) opts.binary = 1;
        else if (!strcmp(argv[i], "--f32")) precision = 4;
        else if (!strcmp(argv[i], "--f64")) precision = 8;
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("export", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else if (!out) return cli_guard_second_input("export", argv[i]);
        else return cli_usage("export", "more than one input");
    }
    if (!in) return cli_usage("export", "no input file");
    if (!out) return cli_usage("export", "no output given (-o FILE, or -o - for stdout)");
    if (cli_json_check("export", json, out)) return CLI_USAGE;
    if (cli_guard_output("export", out, "obj ply off", opts.format != SRS_FORMAT_AUTO)) return CLI_USAGE;
    if (cli_guard_input("export", in, CLI_WANT(SRS_SNIFF_SRM))) return CLI_FAIL;
    if (opts.format == SRS_FORMAT_AUTO && out && strcmp(out, "-")) opts.format = srs_format_from_name(out);
    if (opts.format == SRS_FORMAT_AUTO) return cli_usage("export", "say --format obj|ply|off");
    if (opts.binary && opts.format != SRS_FORMAT_PLY) return cli_usage("export", "--binary is for PLY only");
    if (precision && opts.format != SRS_FORMAT_PLY) return cli_usage("export", "--f32/--f64 are for PLY only");
    opts.ply_float64 = precision == 8;
    if (seeded && !opts.shuffled_order) return cli_usage("export", "--seed is for --order shuffled only");
    opts.shuffle_seed = seed;

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("export", "out of memory");
    if (mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = mem;
        srs_ctx_set_limits(ctx, &l);
    }
    srs_reader *f = NULL;
    cli_sink o;
    cli_sink_open(&o, "export", out, opts.binary, 1);
    int rc = cli_reader_open("export", ctx, in, &f);
    if (rc) goto done;
    if (!opts.use_level) opts.level = srs_reader_levels(f);
    opts.use_level = 1;
    if ((rc = cli_sink_open(&o, "export", out, opts.binary, 0))) goto done;
    srs_input rin = srs_input_reader(f);
    srs_output so = cli_sink_output(&o);
    if (srs_export(ctx, &rin, &opts, &so)) { rc = cli_sink_error(&o, ctx); goto done; }
    rc = cli_sink_commit(&o);
    if (!rc) cli_note(1, "export", "level %u, %llu bytes", opts.level, (unsigned long long)o.bytes);
    if (!rc && json)
        rc = cli_json_summary("export", in, out, o.bytes, "\"level\": %u, \"format\": \"%s\", \"binary\": %s",
                              opts.level, opts.format == SRS_FORMAT_PLY ? "ply" : opts.format == SRS_FORMAT_OFF ? "off" : "obj",
                              opts.binary ? "true" : "false");
done:
    cli_sink_abort(&o);
    srs_reader_free(f);
    srs_ctx_free(ctx);
    return rc;
}
