/* cmd_info.c -- `srstream info FILE [--verify] [--json]`. */
#include "cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char info_help[] =
    "usage: srstream info IN.srm|IN.srw|- [--verify] [--json]\n"
    "Counts per level, base valence histogram, boundary loops, genus, bounding\n"
    "box (geometry files: of the finest level), block layout and compression.\n"
    "  --verify   check every checksum and decode every block\n"
    "  --json     machine-readable output on stdout\n";

enum { VAL_HIST = 17 }; /* valences 0..15, then 16+ */

/* Vertices of M^l from the base counts (layout: every level keeps the
 * previous vertices and adds one per edge of the previous level). */
static uint64_t level_vertices(const srs_file_summary *s, unsigned l)
{
    uint64_t n = 0;
    for (unsigned k = 0; k <= l; k++) n += s->level[k].records;
    return n;
}

static double bbox_diagonal(const srs_file_summary *st)
{
    const double *lo = st->bbox_min, *hi = st->bbox_max;
    return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

static void print_text(const srs_file_summary *st, int verified)
{
    const uint32_t *hist = st->valence_histogram;
    const double *lo = st->bbox_min, *hi = st->bbox_max;
    printf("kind        %s, %s, format %u.%u%s\n", st->kind == SRS_FILE_GEOMETRY ? "geometry (.srm)" : "wavelet (.srw)",
           st->scalar == 4 ? "float32" : "float64", st->version_major, st->version_minor,
           st->spooled ? ", read from a pipe" : "");
    printf("base        %u vertices, %u edges, %u faces; genus %d, %u boundary loop%s, %u component%s\n",
           st->base_vertices, st->base_edges, st->base_faces, st->genus, st->boundary_loops,
           st->boundary_loops == 1 ? "" : "s", st->components, st->components == 1 ? "" : "s");
    printf("valences   ");
    for (int k = 0; k < VAL_HIST; k++)
        if (hist[k]) printf(" %s%d:%u", k == VAL_HIST - 1 ? ">=" : "", k, hist[k]);
    printf("  (max %u)\n", st->max_valence);
    printf("bbox        [%.6g %.6g %.6g] - [%.6g %.6g %.6g], diagonal %.6g%s\n", lo[0], lo[1], lo[2],
           hi[0], hi[1], hi[2], bbox_diagonal(st),
           st->kind == SRS_FILE_GEOMETRY ? " (finest level M^N)" : " (base mesh M^0 only)");
    printf("level    vertices        faces  new records  blocks  faces/block      raw bytes   stored bytes  ratio\n");
    for (unsigned l = 0; l <= st->levels; l++) {
        uint64_t nv = level_vertices(st, l), nf = (uint64_t)st->base_faces << (2 * l);
        if (l == 0) {
            printf("%5u %11llu %12llu %12llu       -            -              -              -      -\n", l,
                   (unsigned long long)nv, (unsigned long long)nf, (unsigned long long)st->base_vertices);
            continue;
        }
        const srs_level_summary *ls = &st->level[l];
        printf("%5u %11llu %12llu %12llu %7u %12u %14llu %14llu %6.3f\n", l, (unsigned long long)nv,
               (unsigned long long)nf, (unsigned long long)ls->records, ls->blocks, ls->faces_per_block,
               (unsigned long long)ls->raw_bytes, (unsigned long long)ls->stored_bytes,
               ls->stored_bytes ? (double)ls->raw_bytes / (double)ls->stored_bytes : 0.0);
    }
    printf("file        %llu bytes; levels raw %llu, stored %llu (ratio %.3f), zstd %s\n",
           (unsigned long long)st->file_bytes, (unsigned long long)st->raw_bytes,
           (unsigned long long)st->stored_bytes,
           st->stored_bytes ? (double)st->raw_bytes / (double)st->stored_bytes : 0.0,
           st->zstd_level ? "on" : "off");
    printf("orig index  %s\n", st->orig_index_bytes ? (st->orig_index_bytes == 4 ? "yes (u32)" : "yes (u64)") : "no");
    if (verified) printf("verify      all checksums and blocks OK\n");
}

static void print_json(const char *in, const srs_file_summary *st, int verified)
{
    const uint32_t *hist = st->valence_histogram;
    const double *lo = st->bbox_min, *hi = st->bbox_max;
    fputs("{\"input\":", stdout);
    cli_json_str(stdout, strcmp(in, "-") ? in : "(stdin)");
    printf(",\"kind\":\"%s\",\"scalar\":%d,\"levels\":%u,\"version\":\"%u.%u\",", st->kind == SRS_FILE_GEOMETRY ? "geometry" : "wavelet",
           st->scalar, st->levels, st->version_major, st->version_minor);
    printf("\"base\":{\"vertices\":%u,\"edges\":%u,\"faces\":%u,\"genus\":%d,\"boundary_loops\":%u,\"components\":%u,\"max_valence\":%u,\"valence_histogram\":{",
           st->base_vertices, st->base_edges, st->base_faces, st->genus, st->boundary_loops, st->components, st->max_valence);
    int first = 1;
    for (int k = 0; k < VAL_HIST; k++)
        if (hist[k]) { printf("%s\"%s%d\":%u", first ? "" : ",", k == VAL_HIST - 1 ? ">=" : "", k, hist[k]); first = 0; }
    printf("}},\"bbox\":{\"min\":[%.17g,%.17g,%.17g],\"max\":[%.17g,%.17g,%.17g]},", lo[0], lo[1], lo[2],
           hi[0], hi[1], hi[2]);
    /* a .srw stores positions of the base only; the finer levels are details */
    printf("\"bbox_of\":\"%s\",\"diagonal\":%.17g,", st->kind == SRS_FILE_GEOMETRY ? "M^N" : "M^0",
           bbox_diagonal(st));
    printf("\"per_level\":[");
    for (unsigned l = 0; l <= st->levels; l++) {
        const srs_level_summary *ls = &st->level[l];
        printf("%s{\"level\":%u,\"vertices\":%llu,\"faces\":%llu", l ? "," : "", l,
               (unsigned long long)level_vertices(st, l), (unsigned long long)((uint64_t)st->base_faces << (2 * l)));
        if (l)
            printf(",\"records\":%llu,\"blocks\":%u,\"faces_per_block\":%u,\"raw_bytes\":%llu,\"stored_bytes\":%llu",
                   (unsigned long long)ls->records, ls->blocks, ls->faces_per_block,
                   (unsigned long long)ls->raw_bytes, (unsigned long long)ls->stored_bytes);
        printf("}");
    }
    printf("],\"file_bytes\":%llu,\"raw_bytes\":%llu,\"stored_bytes\":%llu,\"zstd\":%s,\"orig_index\":%s,\"verified\":%s}\n",
           (unsigned long long)st->file_bytes, (unsigned long long)st->raw_bytes,
           (unsigned long long)st->stored_bytes, st->zstd_level ? "true" : "false",
           st->orig_index_bytes ? "true" : "false", verified ? "true" : "false");
}

int cmd_info(int argc, char **argv)
{
    const char *in = NULL;
    int verify = 0, json = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(info_help, stdout); return CLI_OK; }
        else if (!strcmp(argv[i], "--verify")) verify = 1;
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("info", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else return cli_usage("info", "more than one input");
    }
    if (!in) return cli_usage("info", "no input file");
    if (cli_guard_input("info", in, CLI_WANT(SRS_SNIFF_SRM) | CLI_WANT(SRS_SNIFF_SRW))) return CLI_FAIL;
    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("info", "out of memory");
    srs_reader *f = NULL;
    int rc = cli_reader_open("info", ctx, in, &f);
    if (rc) { srs_ctx_free(ctx); return rc; }
    srs_summary_options so = {verify, 1};
    srs_file_summary st;
    if (srs_reader_summary(f, &so, &st)) { rc = cli_error("info", ctx); goto done; }
    if (json) print_json(in, &st, verify);
    else print_text(&st, verify);
done:
    srs_reader_free(f);
    srs_ctx_free(ctx);
    return rc;
}
