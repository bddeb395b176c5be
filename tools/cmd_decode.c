/* cmd_decode.c -- `srstream decode IN.srz -o OUT.{srm,obj,ply,off} [--bytes N] [--level j] [--box B]`. */
#include "cli.h"
#include "cli_input.h"

#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static const char decode_help[] =
    "usage: srstream decode IN.srz|- -o OUT|- [options]\n"
    "Decodes a progressive stream (a whole one or any prefix of one, e.g. from\n"
    "head -c N) through the inverse transform to a mesh.\n"
    "  --bytes N            decode only the first N bytes (K/M/G suffixes)\n"
    "  --level J            output level J (default: the finest)\n"
    "  --box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX\n"
    "                       only the patches of the base faces whose base\n"
    "                       triangle's bounding box meets the box, read from\n"
    "                       the blocks they need (OBJ/PLY/OFF output); the bytes\n"
    "                       read are reported on stderr\n"
    "  --format srm|obj|ply|off  output format (default: from the output name;\n"
    "                       srm on stdout)\n"
    "  --binary             binary little-endian PLY\n"
    "  --f32 | --f64        coordinate precision: .srm records (default f64) or\n"
    "                       PLY properties (default f32, what PLY readers expect;\n"
    "                       --f64 keeps every bit); OBJ/OFF text is always the\n"
    "                       shortest that reads back to the decoded value\n"
    "  --json               a JSON summary on stdout (needs -o FILE)\n"
    CLI_THREADS_HELP
    "  --mem SIZE           working memory, e.g. 64M (default 256M); beyond it the\n"
    "                       decoded coefficients go to unlinked temporary files in\n"
    "                       $TMPDIR, and so does a stream read from a pipe\n"
    "A prefix is reported on stderr (unless -q); a whole stream only with -v.\n";

typedef struct {
    const char *in, *out;
    srs_decode_options dopts;
    int srm, binary, scalar, json, threads;
    uint64_t mem;
    srs_format fmt;
} decode_args;

/* A bare name or the extension of a file name, as the library's text mesh
 * formats are recognised: case-insensitive. */
static int ext_is(const char *name, const char *ext)
{
    const char *dot = strrchr(name, '.'), *slash = strrchr(name, '/');
    const char *e = dot && (!slash || dot > slash) ? dot + 1 : name;
    return !strcasecmp(e, ext);
}

static int parse_format(const char *name, decode_args *a)
{
    const char *dot = strrchr(name, '.');
    if (!strcmp(name, "srm") || (dot && !strcmp(dot, ".srm"))) { a->srm = 1; return 0; }
    a->fmt = ext_is(name, "obj") ? SRS_FORMAT_OBJ : ext_is(name, "ply") ? SRS_FORMAT_PLY
           : ext_is(name, "off") ? SRS_FORMAT_OFF : SRS_FORMAT_AUTO;
    return a->fmt == SRS_FORMAT_AUTO ? -1 : 0;
}

/* Six finite numbers, comma-separated, each minimum at most its maximum. */
static int parse_box(const char *s, double box[6])
{
    for (int k = 0; k < 6; k++) {
        char *end;
        box[k] = strtod(s, &end);
        if (end == s || !isfinite(box[k]) || *end != (k < 5 ? ',' : 0)) return -1;
        s = end + 1;
    }
    for (int k = 0; k < 3; k++)
        if (box[k] > box[k + 3]) return -1;
    return 0;
}

static int parse(int argc, char **argv, decode_args *a)
{
    const char *val;
    int have_fmt = 0;
    for (int i = 1; i < argc; i++) {
        int m;
        uint64_t u;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(decode_help, stdout); return -1; }
        else if ((m = cli_opt(argc, argv, &i, "-o", &val))) { if (m < 0) return cli_usage("decode", "-o needs a value"); a->out = val; }
        else if ((m = cli_opt(argc, argv, &i, "--bytes", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &u) || u == 0) return cli_usage("decode", "--bytes needs a positive size");
            a->dopts.max_bytes = u;
        } else if ((m = cli_opt(argc, argv, &i, "--level", &val))) {
            if (m < 0 || cli_parse_u64(val, 0, &u) || u > cli_max_levels())
                return cli_usage("decode", "--level needs a number 0..%u", cli_max_levels());
            a->dopts.use_level = 1;
            a->dopts.level = (unsigned)u;
        } else if ((m = cli_opt(argc, argv, &i, "--box", &val))) {
            if (m < 0 || parse_box(val, a->dopts.box))
                return cli_usage("decode", "--box needs XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (finite, each min <= max)");
            a->dopts.use_box = 1;
        } else if ((m = cli_opt(argc, argv, &i, "--format", &val))) {
            if (m < 0 || parse_format(val, a)) return cli_usage("decode", "--format takes srm, obj, ply or off");
            have_fmt = 1;
        } else if (!strcmp(argv[i], "--binary")) a->binary = 1;
        else if (!strcmp(argv[i], "--json")) a->json = 1;
        else if (!strcmp(argv[i], "--f32")) a->scalar = 4;
        else if (!strcmp(argv[i], "--f64")) a->scalar = 8;
        else if ((m = cli_threads_opt("decode", argc, argv, &i, &a->threads))) { if (m < 0) return -m; }
        else if ((m = cli_opt(argc, argv, &i, "--mem", &val))) {
            if (m < 0 || cli_parse_u64(val, 1, &a->mem) || a->mem == 0)
                return cli_usage("decode", "--mem needs a size such as 512M or 2G");
        }
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("decode", "unknown option '%s'", argv[i]);
        else if (!a->in) a->in = argv[i];
        else if (!a->out) return cli_guard_second_input("decode", argv[i]);
        else return cli_usage("decode", "more than one input");
    }
    if (!a->in) return cli_usage("decode", "no input file");
    if (!have_fmt) {
        if (!a->out || !strcmp(a->out, "-")) a->srm = 1;
        else if (parse_format(a->out, a))
            return cli_usage("decode", "cannot tell the format from '%s': say --format srm|obj|ply|off", a->out);
    }
    if (a->binary && (a->srm || a->fmt != SRS_FORMAT_PLY)) return cli_usage("decode", "--binary is for PLY only");
    if (a->dopts.use_box && a->srm)
        return cli_usage("decode", "--box writes a flat mesh: an output .obj/.ply/.off or --format obj|ply|off");
    if (a->scalar && !a->srm && a->fmt != SRS_FORMAT_PLY)
        return cli_usage("decode", "--f32/--f64 are for .srm and PLY output");
    if (!a->out) return cli_usage("decode", "no output given (-o FILE, or -o - for stdout)");
    if (cli_guard_input("decode", a->in, CLI_WANT(SRS_SNIFF_SRZ))) return CLI_FAIL;
    return cli_json_check("decode", a->json, a->out);
}

/* An input file that cannot be opened is reported before the output is
 * looked at (an existing output, a terminal); the message is the
 * decoder's, which fails at the same step before writing anything. */
static int check_input(srs_ctx *ctx, const srs_input *in)
{
    if (in->type != SRS_INPUT_PATH) return CLI_OK;
    int fd = open(in->path, O_RDONLY | O_CLOEXEC);
    if (fd >= 0) { close(fd); return CLI_OK; }
    srs_output mem = srs_output_dynamic();
    int err = srs_decode(ctx, in, NULL, &mem);
    srs_output_free(ctx, &mem);
    return err ? cli_input_error("decode", ctx) : CLI_OK;
}

int cmd_decode(int argc, char **argv)
{
    decode_args a;
    memset(&a, 0, sizeof a);
    int rc = parse(argc, argv, &a);
    if (rc) return rc < 0 ? CLI_OK : rc;
    a.dopts.format = a.srm ? SRS_FORMAT_SRM : a.fmt;
    a.dopts.binary = a.binary;
    a.dopts.float32 = a.srm && a.scalar == 4;
    a.dopts.ply_float64 = !a.srm && a.scalar == 8;

    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("decode", "out of memory");
    srs_ctx_set_threads(ctx, cli_threads(a.threads));
    if (a.mem) {
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = a.mem;
        srs_ctx_set_limits(ctx, &l);
    }
    cli_out o = CLI_OUT_CLOSED;
    srs_input in = cli_input(a.in);
    if ((rc = check_input(ctx, &in))) goto done;
    if ((rc = cli_out_open("decode", a.out, a.srm || a.binary, &o))) goto done;
    srs_output out = srs_output_fd(o.fd);
    srs_decode_summary rep;
    if (srs_decode_ex(ctx, &in, &a.dopts, &out, &rep)) { rc = cli_input_error("decode", ctx); goto done; }
    if ((rc = cli_out_commit("decode", &o))) goto done;
    cli_note(rep.prefix ? 0 : 1, "decode", "%s: %llu of %llu coefficient bytes, %u of %u bit %s complete, "
                                           "%llu %s",
                rep.complete ? "complete" : "prefix", (unsigned long long)rep.payload_used,
                (unsigned long long)rep.payload_bytes, rep.planes_done, rep.planes,
                cli_plural(rep.planes, "plane", "planes"), (unsigned long long)rep.decisions,
                cli_plural(rep.decisions, "decision", "decisions"));
    if (a.dopts.use_box)
        cli_note(0, "decode", "region: %u base %s, %u of %u blocks, %llu of %llu bytes read",
                 rep.region_faces, cli_plural(rep.region_faces, "face", "faces"), rep.blocks_read, rep.blocks, (unsigned long long)rep.bytes_read,
                 (unsigned long long)(rep.header_bytes + rep.base_bytes + rep.payload_used));
    if (a.json && a.dopts.use_box)
        rc = cli_json_summary("decode", a.in, a.out, out.size,
                              "\"complete\": %s, \"payload_used\": %llu, \"payload_bytes\": %llu, "
                              "\"planes\": %u, \"planes_done\": %u, \"decisions\": %llu, "
                              "\"region_faces\": %u, \"blocks_read\": %u, \"blocks\": %u, \"bytes_read\": %llu",
                              rep.complete ? "true" : "false", (unsigned long long)rep.payload_used,
                              (unsigned long long)rep.payload_bytes, rep.planes, rep.planes_done,
                              (unsigned long long)rep.decisions, rep.region_faces, rep.blocks_read, rep.blocks,
                              (unsigned long long)rep.bytes_read);
    else if (a.json)
        rc = cli_json_summary("decode", a.in, a.out, out.size,
                              "\"complete\": %s, \"payload_used\": %llu, \"payload_bytes\": %llu, "
                              "\"planes\": %u, \"planes_done\": %u, \"decisions\": %llu",
                              rep.complete ? "true" : "false", (unsigned long long)rep.payload_used,
                              (unsigned long long)rep.payload_bytes, rep.planes, rep.planes_done,
                              (unsigned long long)rep.decisions);
done:
    cli_out_abort(&o);
    srs_ctx_free(ctx);
    return rc;
}
