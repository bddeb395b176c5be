/* cmd_import.c -- `srstream import IN.{obj,ply,off} -o OUT.srm`. */
#include "cli.h"

#include <string.h>

static const char import_help[] =
    "usage: srstream import IN.{obj,ply,off}|- -o OUT.srm|- [options]\n"
    "Recovers the subdivision connectivity of a flat triangle mesh (any vertex\n"
    "and face order) and writes it as a .srm container.\n"
    "  --format obj|ply|off  input format (default: from the name, else sniffed);\n"
    "                        srm: the output is a .srm whatever its name\n"
    "  --levels N            keep only the N finest levels (default: all)\n"
    "  --f32 | --f64         stored precision (default f64)\n"
    "  --zstd[=L]            compress blocks with zstd level L (default 3)\n"
    "  --no-orig-index       do not store the input vertex order\n"
    "  --mem SIZE            working memory, e.g. 64M (default 256M); a mesh whose\n"
    "                        import needs more is imported out of core through\n"
    "                        temporary files, giving the same .srm\n"
    "  --json                a JSON summary on stdout (needs -o FILE)\n";

int cmd_import(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *val;
    srs_import_options opts = {0};
    srs_format fmt = SRS_FORMAT_AUTO;
    int json = 0, out_fmt = 0;
    uint64_t mem = 0;
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(import_help, stdout); return CLI_OK; }
        else if ((m = cli_opt(argc, argv, &i, "-o", &val))) { if (m < 0) return cli_usage("import", "-o needs a value"); out = val; }
        else if ((m = cli_opt(argc, argv, &i, "--levels", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u == 0 || u > cli_max_levels())
                return cli_usage("import", "--levels needs a number 1..%u", cli_max_levels());
            opts.max_levels = (unsigned)u;
        } else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m > 0 && !strcmp(val, "srm")) { out_fmt = 1; continue; }
            if (m < 0 || (fmt = srs_format_from_name(val)) == SRS_FORMAT_AUTO) return cli_usage("import", "--format takes obj, ply or off");
        } else if ((m = cli_opt(argc, argv, &i, "--mem", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &mem) || mem == 0)
                return cli_usage("import", "--mem needs a size such as 512M or 2G");
        } else if (!strcmp(argv[i], "--f32")) opts.float32 = 1;
        else if (!strcmp(argv[i], "--f64")) opts.float32 = 0;
        else if (!strcmp(argv[i], "--zstd")) opts.zstd_level = 3;
        else if (!strncmp(argv[i], "--zstd=", 7)) {
            if (cli_parse_u64(argv[i] + 7, 0, &u) || u < 1 || u > 22) return cli_usage("import", "--zstd=L takes 1..22");
            opts.zstd_level = (int)u;
        } else if (!strcmp(argv[i], "--no-orig-index")) opts.drop_orig_index = 1;
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("import", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else if (!out) return cli_guard_second_input("import", argv[i]);
        else return cli_usage("import", "more than one input");
    }
    if (!in) return cli_usage("import", "no input mesh");
    if (!out) return cli_usage("import", "no output given (-o FILE, or -o - for stdout)");
    int rc = cli_json_check("import", json, out);
    if (rc || (rc = cli_guard_output("import", out, "srm", out_fmt))) return rc;
    if ((rc = cli_guard_input("import", in, CLI_WANT_MESH))) return rc;
    if (fmt == SRS_FORMAT_AUTO && strcmp(in, "-")) fmt = srs_format_from_name(in);

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("import", "out of memory");
    if (mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = mem;
        srs_ctx_set_limits(ctx, &l);
    }
    cli_in ci;
    cli_sink o;
    srs_import_result rep;
    opts.result = &rep;
    /* the output is created once the mesh is read and its levels found */
    cli_sink_open(&o, "import", out, 1, 1);
    if ((rc = cli_in_open("import", in, &ci))) { srs_ctx_free(ctx); return rc; }
    srs_output so = cli_sink_output(&o);
    if (srs_import(ctx, &ci.in, fmt, &opts, &so)) {
        rc = o.failed ? o.failed : cli_in_error("import", ctx, &ci);
        goto done;
    }
    if ((rc = cli_sink_commit(&o))) goto done;
    cli_note_dropped("import", rep.dropped);
    cli_note(0, "import", "%llu vertices, %u %s, base %u vertices / %u %s%s%s",
             (unsigned long long)rep.vertices, rep.levels, cli_plural(rep.levels, "level", "levels"),
             rep.base_vertices, rep.base_faces, cli_plural(rep.base_faces, "face", "faces"),
             rep.hierarchy[0] ? "; " : "", rep.hierarchy);
    if (rep.why[0]) cli_note(1, "import", "level recovery stopped: %s", rep.why);
    if (json)
        rc = cli_json_summary("import", in, out, o.bytes,
                              "\"vertices\": %llu, \"levels\": %u, \"base_vertices\": %u, \"base_faces\": %u",
                              (unsigned long long)rep.vertices, rep.levels, rep.base_vertices, rep.base_faces);
done:
    cli_sink_abort(&o);
    cli_in_close(&ci);
    srs_ctx_free(ctx);
    return rc;
}
