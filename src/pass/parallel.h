/*
 * parallel.h -- the passes over base faces: core/pool.h's fork/join on a
 * mesh's faces, restricted to this process's faces in a distributed run
 * (ranks.h). Internal; not installed.
 */
#ifndef SRS_PARALLEL_H
#define SRS_PARALLEL_H

#include "mesh/basemesh.h"

/* A task over base faces [f0, f1) with a private context. */
typedef int (*srs_face_task)(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1);

/* Runs fn over [0, nf) split into min(ctx->threads, nf) contiguous ranges,
 * one thread each (the calling thread runs the first). Each task gets a copy
 * of ctx; the first failing range (lowest faces) reports its error on ctx.
 * In a distributed run planned for nf faces (ranks.h), [0, nf) is replaced
 * by this process's faces: the steps of lift.h then compute the vertices
 * this process owns and exchange the halo after each step (collectives:
 * every process calls them in the same order). */
int srs_parallel_faces(srs_ctx *ctx, uint32_t nf, srs_face_task fn, void *arg);

#endif
