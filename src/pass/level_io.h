/*
 * level_io.h -- the transform's level sections in file order (layout.h,
 * patchorder.h) <-> its flat level arrays: reading the input, checked finite,
 * face by face on the threads; feeding the output's records back in file
 * order. Every access is reported to the resident-set guard (residency.h).
 * Internal to transform.c; not installed.
 */
#ifndef SRS_LEVEL_IO_H
#define SRS_LEVEL_IO_H

#include "container/container.h"
#include "core/store.h"
#include "mesh/patchorder.h"
#include "pass/parallel.h"
#include "pass/ranks.h"

#define SRS_LEVEL_CHUNK 4096 /* records per read/write call */

/* SRS_E_FORMAT naming level l and the record (first + index) if one of the
 * n records r (3 doubles each) is not finite. */
int srs_level_check_finite(srs_ctx *ctx, const double *r, size_t n, unsigned l, uint64_t first);

/* M^N of a geometry file with N >= 1 as the forward's first input: the evens
 * (flat M^{N-1}) in X, the level-N records in top (file order is the
 * forward's order); the halo exchanged in a distributed run. */
int srs_level_load_geometry(srs_ctx *ctx, srs_file *in, const srs_basemesh *m, unsigned N,
                            double *X, double *top);

/* This process's records of level j of `in` into coef (file order). */
int srs_level_read_coef(srs_ctx *ctx, srs_file *in, const srs_basemesh *m, unsigned j,
                        double *coef);

/* memcpy of n records in bulk steps, each reported. */
void srs_level_copy_span(srs_ctx *ctx, double *dst, const double *src, uint64_t n);

/* This process's records of one level section, produced in file order for
 * srs_ranks_funnel and srs_ranks_write: straight from file-order arrays
 * (coefficients), or (geometry) from a flat array into a scratch array in
 * file order at srs_level_feed_begin, every thread enumerating its faces
 * there (the faces' enumerations, ids and scattered copies are the costly
 * part of writing a geometry; done face by face on the writing thread they
 * were serial). */
typedef struct {
    srs_ctx *ctx;
    const srs_basemesh *m;
    unsigned l, N;
    const double *X;       /* flat M^N, or NULL: records in coef[l] */
    const srs_store *coef; /* file-order records per level */
    double *scratch;       /* geometry: room for this process's records of a level */
    uint64_t scratch_cap;  /* records it holds */
    const double *rec;     /* the next record to feed */
    uint64_t avail;        /* records from rec on in the current batch */
    uint32_t f0, f1;       /* this process's faces */
    uint32_t next;         /* geometry: the next batch's first face */
} srs_level_feed;
/* A feed of this process's records: coefficients (X NULL, coef per level) or
 * geometry (X = flat M^N, scratch of cap records: e.g. a working array the
 * run is done with, at least srs_level_face_max of the top level; a level
 * larger than the scratch passes through it in batches of whole faces). */
void srs_level_feed_init(srs_ctx *ctx, srs_level_feed *s, const srs_basemesh *m, unsigned N,
                         const double *X, double *scratch, uint64_t cap, const srs_store *coef);
/* Starts level section l (opaque: the feed; srs_ranks_records' begin);
 * SRS_E_ARG if a face's records of a geometry level do not fit the scratch,
 * SRS_E_NOMEM. */
int srs_level_feed_begin(void *opaque, unsigned l);
/* *n = the records readable in place from s->rec on (0 at the section's
 * end), ordering the next batch of a geometry level when the last one is
 * used up; errors as srs_level_feed_begin. */
int srs_level_feed_avail(srs_level_feed *s, uint64_t *n);
/* The most records one face has in level section l >= 1. */
uint64_t srs_level_face_max(const srs_basemesh *m, unsigned l);
/* The next k records of the section into out (srs_ranks_records' next). */
int srs_level_feed_next(void *opaque, double *out, size_t k);
/* The same records in place, for a writer in this process: put the next
 * k <= srs_level_feed_avail records from s->rec, then srs_level_feed_skip(s,
 * k) (reports the read and lets the pages go). */
void srs_level_feed_skip(srs_level_feed *s, size_t k);
#endif
