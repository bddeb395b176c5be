/* parallel.c -- passes over base faces on the pool (parallel.h). */
#include "pass/parallel.h"

#include "core/pool.h"
#include "pass/ranks.h"

typedef struct {
    srs_face_task fn;
    void *arg;
    uint32_t f0; /* this process's first face: pool indices are relative to it */
} faces_arg;

static int faces_main(srs_ctx *ctx, void *arg, uint64_t begin, uint64_t end)
{
    const faces_arg *a = arg;
    return a->fn(ctx, a->arg, a->f0 + (uint32_t)begin, a->f0 + (uint32_t)end);
}

int srs_parallel_faces(srs_ctx *ctx, uint32_t nf, srs_face_task fn, void *arg)
{
    uint32_t f0, f1;
    srs_ranks_faces(ctx, nf, &f0, &f1);
    faces_arg a = {fn, arg, f0};
    return srs_pool_run(ctx, 0, f1 - f0, 1, faces_main, &a);
}
