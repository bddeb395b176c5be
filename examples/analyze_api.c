/*
 * analyze_api.c -- what `srstream analyze` computes, through the public API
 * only: a .srm opened once with a reader (so that a pipe works too), its
 * summary, then both transforms side by side, and a few figures.
 *
 *   analyze_api IN.srm|- [BITS]
 *
 * prints "levels N vertices V", one "res j ..." line per level and
 * "total_bits classical C optimized O reduction R"; C and O are the totals
 * `srstream analyze --json` reports (tests/cli/cli_examples.sh compares them).
 */
#include "srstream.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: analyze_api IN.srm|- [BITS]\n");
        return 2;
    }
    srs_analyze_options opts = {0, argc > 2 ? (unsigned)strtoul(argv[2], NULL, 10) : 0};
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_analysis *a = malloc(sizeof *a); /* about 7 KB: not for the stack */
    if (!ctx || !a) return 1;
    srs_input in = strcmp(argv[1], "-") ? srs_input_path(argv[1]) : srs_input_fd(STDIN_FILENO);
    srs_reader *r = NULL;
    srs_file_summary s;
    int rc = srs_reader_open(ctx, &in, &r);
    if (!rc) rc = srs_reader_expect(r, SRS_FILE_GEOMETRY);
    if (!rc) rc = srs_reader_summary(r, NULL, &s);
    if (!rc) {
        srs_input rin = srs_input_reader(r); /* the reader's copy, not stdin again */
        rc = srs_analyze_mesh(ctx, &rin, &opts, a);
    }
    if (rc) {
        fprintf(stderr, "analyze_api: %s: %s\n", srs_error_name(rc), srs_ctx_message(ctx));
    } else {
        printf("levels %u vertices %llu base %u/%u\n", a->levels, (unsigned long long)a->vertices,
               s.base_vertices, s.base_faces);
        for (unsigned j = 1; j <= a->levels; j++) {
            const srs_analysis_level *L = &a->level[j];
            printf("res %u coefs %llu entropy n %.3f -> %.3f gamma %s\n", j,
                   (unsigned long long)L->count, L->entropy[SRS_TRANSFORM_CLASSICAL][2],
                   L->entropy[SRS_TRANSFORM_OPTIMIZED][2], L->gamma_reason_name);
        }
        printf("total_bits classical %.0f optimized %.0f reduction %.4f\n",
               a->total_bits[SRS_TRANSFORM_CLASSICAL], a->total_bits[SRS_TRANSFORM_OPTIMIZED],
               a->reduction);
    }
    srs_reader_free(r);
    free(a);
    srs_ctx_free(ctx);
    return rc ? 1 : 0;
}
