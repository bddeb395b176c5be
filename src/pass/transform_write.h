/*
 * transform_write.h -- the output container of a transform from every
 * process's records (level_io.h's feed): in a distributed run with a psink
 * each process writes its part at offsets (ranks_write.h), else rank 0
 * writes the sink sequentially, the others streaming their records to it.
 * Internal to transform.c; not installed.
 */
#ifndef SRS_TRANSFORM_WRITE_H
#define SRS_TRANSFORM_WRITE_H

#include "pass/level_io.h"
#include "pass/transform.h"

/* What follows the level sections: the levels' params (forward) and what
 * passes through from the input (original indices, meta). */
typedef struct {
    srs_ctx *ctx;
    srs_file *in;
    unsigned N;
    uint64_t nvert;
    const srs_lift_params *par; /* forward: the levels' params; NULL: none */
} srs_transform_tail;

/* Container d with base `base` from every process's records (lf), then t's
 * tail. Takes the caller's status rc (a collective: every process calls it)
 * and returns the agreed code. */
int srs_transform_write_output(srs_ctx *ctx, srs_sink out, const srs_transform_opts *o,
                               const srs_container_desc *d, const srs_basemesh *base,
                               srs_level_feed *lf, const srs_transform_tail *t, int rc);

#endif
