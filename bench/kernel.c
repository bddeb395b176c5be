/*
 * kernel.c -- forward, inverse and analyze through the public API, without
 * the CLI's file handling: the input is read into memory first and the
 * output goes to a callback that discards it (the container is still built,
 * checksums included). Several repetitions in one process; prints the best
 * wall time of each. Build (bench_speed.sh does it):
 *   cc -O2 -Iinclude -o kernel bench/kernel.c build/libsrstream.a -lzstd -lxxhash -lm -pthread
 * Run: kernel MESH.srm THREADS MEM_BYTES REPS
 */
#define _POSIX_C_SOURCE 200809L
#include "srstream.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static int discard(void *opaque, const void *buf, size_t len)
{
    (void)buf;
    *(size_t *)opaque += len;
    return 0;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    void *p = len > 0 ? malloc((size_t)len) : NULL;
    if (p && fread(p, 1, (size_t)len, f) != (size_t)len) free(p), p = NULL;
    fclose(f);
    *n = (size_t)len;
    return p;
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: kernel MESH.srm THREADS MEM_BYTES REPS\n");
        return 2;
    }
    size_t n;
    void *srm = slurp(argv[1], &n);
    if (!srm) return perror(argv[1]), 1;
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_ctx_set_threads(ctx, atoi(argv[2]));
    srs_limits lim = srs_ctx_limits(ctx);
    lim.mem_budget = strtoull(argv[3], NULL, 10);
    srs_ctx_set_limits(ctx, &lim);
    int reps = atoi(argv[4]);
    srs_input in = srs_input_memory(srm, n);
    /* the forward's output, kept for the inverse */
    srs_output srw = srs_output_dynamic();
    int rc = srs_forward(ctx, &in, NULL, &srw);
    if (rc) return fprintf(stderr, "forward: %s\n", srs_ctx_message(ctx)), 1;
    srs_input win = srs_input_memory(srw.data, srw.size);
    double best[3] = {1e30, 1e30, 1e30};
    for (int r = 0; r < reps; r++) {
        size_t bytes = 0;
        srs_output o = srs_output_callback(discard, &bytes);
        double t0 = now();
        rc = srs_forward(ctx, &in, NULL, &o);
        double t1 = now();
        if (!rc) rc = srs_inverse(ctx, &win, NULL, &o);
        double t2 = now();
        srs_analysis an;
        if (!rc) rc = srs_analyze_mesh(ctx, &in, NULL, &an);
        double t3 = now();
        if (rc) return fprintf(stderr, "%s\n", srs_ctx_message(ctx)), 1;
        if (t1 - t0 < best[0]) best[0] = t1 - t0;
        if (t2 - t1 < best[1]) best[1] = t2 - t1;
        if (t3 - t2 < best[2]) best[2] = t3 - t2;
    }
    printf("%.4f %.4f %.4f\n", best[0], best[1], best[2]);
    srs_output_free(ctx, &srw);
    srs_ctx_free(ctx);
    free(srm);
    return 0;
}
