/* cmd_info.c -- `srstream info FILE [--verify] [--json]`. */
#include "cli.h"
#include "container/container.h"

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

typedef struct {
    double lo[3], hi[3];
} bbox;

/* Bounding box of every vertex of the file (geometry: all levels). */
static int file_bbox(srs_ctx *ctx, srs_file *f, bbox *b)
{
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned top = srs_file_desc(f)->kind == SRS_KIND_GEOMETRY ? srs_file_desc(f)->levels : 0;
    enum { CH = 8192 };
    double *buf = malloc(CH * 3 * sizeof *buf);
    if (!buf) return srs_fail(ctx, SRS_E_NOMEM, "out of memory");
    for (int k = 0; k < 3; k++) { b->lo[k] = INFINITY; b->hi[k] = -INFINITY; }
    for (unsigned l = 0; l <= top; l++) {
        uint64_t count = srs_level_new_count(m, l);
        for (uint64_t at = 0; at < count; at += CH) {
            uint64_t n = count - at < CH ? count - at : CH;
            int rc = srs_file_read(f, l, at, n, buf);
            if (rc) { free(buf); return rc; }
            for (uint64_t r = 0; r < 3 * n; r++) {
                int k = (int)(r % 3);
                if (buf[r] < b->lo[k]) b->lo[k] = buf[r];
                if (buf[r] > b->hi[k]) b->hi[k] = buf[r];
            }
        }
    }
    free(buf);
    return SRS_OK;
}

static void print_text(srs_file *f, const srs_file_stats *st, const unsigned *hist, const bbox *b, int verified)
{
    const srs_basemesh *m = srs_file_mesh(f);
    const srs_container_desc *d = srs_file_desc(f);
    printf("kind        %s, %s, format %u.%u%s\n", d->kind == SRS_KIND_GEOMETRY ? "geometry (.srm)" : "wavelet (.srw)",
           d->scalar == 4 ? "float32" : "float64", st->version_major, st->version_minor,
           st->spooled ? ", read from a pipe" : "");
    printf("base        %u vertices, %u edges, %u faces; genus %d, %u boundary loop%s, %u component%s\n",
           m->nv, m->ne, m->nf, m->genus, m->boundary_loops, m->boundary_loops == 1 ? "" : "s",
           m->components, m->components == 1 ? "" : "s");
    printf("valences   ");
    for (int k = 0; k < VAL_HIST; k++)
        if (hist[k]) printf(" %s%d:%u", k == VAL_HIST - 1 ? ">=" : "", k, hist[k]);
    printf("  (max %u)\n", m->max_valence);
    printf("bbox        [%.6g %.6g %.6g] - [%.6g %.6g %.6g], diagonal %.6g%s\n", b->lo[0], b->lo[1], b->lo[2],
           b->hi[0], b->hi[1], b->hi[2],
           sqrt((b->hi[0] - b->lo[0]) * (b->hi[0] - b->lo[0]) + (b->hi[1] - b->lo[1]) * (b->hi[1] - b->lo[1]) +
                (b->hi[2] - b->lo[2]) * (b->hi[2] - b->lo[2])),
           d->kind == SRS_KIND_GEOMETRY ? "" : " (base mesh M^0 only)");
    printf("level    vertices        faces  new records  blocks  faces/block      raw bytes   stored bytes  ratio\n");
    for (unsigned l = 0; l <= d->levels; l++) {
        uint64_t nv = srs_level_vertex_count(m, l), nf = (uint64_t)m->nf << (2 * l);
        if (l == 0) {
            printf("%5u %11llu %12llu %12llu       -            -              -              -      -\n", l,
                   (unsigned long long)nv, (unsigned long long)nf, (unsigned long long)m->nv);
            continue;
        }
        const srs_level_stats *ls = &st->level[l];
        printf("%5u %11llu %12llu %12llu %7u %12u %14llu %14llu %6.3f\n", l, (unsigned long long)nv,
               (unsigned long long)nf, (unsigned long long)ls->records, ls->blocks, ls->faces_per_block,
               (unsigned long long)ls->raw_bytes, (unsigned long long)ls->stored_bytes,
               ls->stored_bytes ? (double)ls->raw_bytes / (double)ls->stored_bytes : 0.0);
    }
    printf("file        %llu bytes; levels raw %llu, stored %llu (ratio %.3f), zstd %s\n",
           (unsigned long long)st->file_bytes, (unsigned long long)st->raw_bytes,
           (unsigned long long)st->stored_bytes,
           st->stored_bytes ? (double)st->raw_bytes / (double)st->stored_bytes : 0.0,
           d->zstd_level ? "on" : "off");
    printf("orig index  %s\n", st->orig_width ? (st->orig_width == 4 ? "yes (u32)" : "yes (u64)") : "no");
    if (verified) printf("verify      all checksums and blocks OK\n");
}

static void print_json(srs_file *f, const srs_file_stats *st, const unsigned *hist, const bbox *b, int verified)
{
    const srs_basemesh *m = srs_file_mesh(f);
    const srs_container_desc *d = srs_file_desc(f);
    printf("{\"kind\":\"%s\",\"scalar\":%d,\"levels\":%u,\"version\":\"%u.%u\",", d->kind == SRS_KIND_GEOMETRY ? "geometry" : "wavelet",
           d->scalar, d->levels, st->version_major, st->version_minor);
    printf("\"base\":{\"vertices\":%u,\"edges\":%u,\"faces\":%u,\"genus\":%d,\"boundary_loops\":%u,\"components\":%u,\"max_valence\":%u,\"valence_histogram\":{",
           m->nv, m->ne, m->nf, m->genus, m->boundary_loops, m->components, m->max_valence);
    int first = 1;
    for (int k = 0; k < VAL_HIST; k++)
        if (hist[k]) { printf("%s\"%s%d\":%u", first ? "" : ",", k == VAL_HIST - 1 ? ">=" : "", k, hist[k]); first = 0; }
    printf("}},\"bbox\":{\"min\":[%.17g,%.17g,%.17g],\"max\":[%.17g,%.17g,%.17g]},", b->lo[0], b->lo[1], b->lo[2],
           b->hi[0], b->hi[1], b->hi[2]);
    printf("\"level\":[");
    for (unsigned l = 0; l <= d->levels; l++) {
        const srs_level_stats *ls = &st->level[l];
        printf("%s{\"level\":%u,\"vertices\":%llu,\"faces\":%llu", l ? "," : "", l,
               (unsigned long long)srs_level_vertex_count(m, l), (unsigned long long)((uint64_t)m->nf << (2 * l)));
        if (l)
            printf(",\"records\":%llu,\"blocks\":%u,\"faces_per_block\":%u,\"raw_bytes\":%llu,\"stored_bytes\":%llu",
                   (unsigned long long)ls->records, ls->blocks, ls->faces_per_block,
                   (unsigned long long)ls->raw_bytes, (unsigned long long)ls->stored_bytes);
        printf("}");
    }
    printf("],\"file_bytes\":%llu,\"raw_bytes\":%llu,\"stored_bytes\":%llu,\"zstd\":%s,\"orig_index\":%s,\"verified\":%s}\n",
           (unsigned long long)st->file_bytes, (unsigned long long)st->raw_bytes,
           (unsigned long long)st->stored_bytes, d->zstd_level ? "true" : "false",
           st->orig_width ? "true" : "false", verified ? "true" : "false");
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
    srs_ctx *ctx = cli_ctx();
    if (!ctx) return cli_errorf("info", "out of memory");
    srs_file *f = NULL;
    int rc = cli_file_open("info", ctx, in, &f);
    if (rc) { srs_ctx_free(ctx); return rc; }
    if (verify && srs_file_verify(f)) { rc = cli_error("info", ctx); goto done; }
    bbox b;
    if (file_bbox(ctx, f, &b)) { rc = cli_error("info", ctx); goto done; }
    srs_file_stats st;
    srs_file_stats_get(f, &st);
    unsigned hist[VAL_HIST] = {0};
    const srs_basemesh *m = srs_file_mesh(f);
    for (uint32_t v = 0; v < m->nv; v++) hist[m->valence[v] < VAL_HIST - 1 ? m->valence[v] : VAL_HIST - 1]++;
    if (json) print_json(f, &st, hist, &b, verify);
    else print_text(f, &st, hist, &b, verify);
done:
    srs_file_close(f);
    srs_ctx_free(ctx);
    return rc;
}
