/*
 * reorder.h -- records written in the order of a rank given to each, within
 * the memory budget: the records are distributed by rank range into the
 * buckets of one store (a temporary file beyond the budget), then each
 * bucket is gathered in RAM and handed on in rank order. Two sequential
 * passes whatever the permutation: scattering straight into a spilled
 * array would fault a page per record. Used by export for the original and
 * the shuffled vertex orders. Internal.
 */
#ifndef SRS_REORDER_H
#define SRS_REORDER_H

#include "core/store.h"

/* Receives n records in rank order (a bucket, or less). */
typedef int (*srs_reorder_emit)(void *opaque, const void *records, uint64_t n);

typedef struct {
    srs_ctx *ctx;
    uint64_t n;          /* records */
    size_t rec;          /* bytes per record */
    uint64_t per_bucket; /* ranks per bucket */
    uint64_t buckets;
    srs_store gather;    /* per_bucket records, in RAM while the pool allows */
    srs_store spill;     /* buckets > 1: n (rank, record) pairs, bucket by bucket */
    uint64_t *fill;      /* buckets > 1: pairs put in each bucket */
    uint64_t put;        /* records put so far */
    const char *stage;   /* progress: one step per bucket gathered */
} srs_reorder;

/*
 * Prepares n records (n <= 2^32) of rec bytes, gathered at most
 * gather_bytes at a time (at least one record); stage names the progress
 * steps (a string literal). The stores come from pool;
 * with one bucket the records go straight to the gather store. On failure
 * (SRS_E_NOMEM, SRS_E_IO for the temporary file) r needs no free but may
 * be freed.
 */
int srs_reorder_begin(srs_ctx *ctx, srs_store_pool *pool, uint64_t n, size_t rec,
                      uint64_t gather_bytes, const char *stage, srs_reorder *r);
/*
 * Adds m records with their ranks. The ranks of all n records together must
 * be a permutation of 0..n-1 (the caller validates untrusted ones); a rank
 * out of range or a full bucket is SRS_E_GENERIC.
 */
int srs_reorder_put(srs_reorder *r, const uint64_t *rank, const void *records, uint64_t m);
/* After all n records: calls emit with them in rank order, reporting
 * progress (stage) bucket by bucket. */
int srs_reorder_finish(srs_reorder *r, srs_reorder_emit emit, void *opaque);
/* Frees the stores; a zeroed or freed r is a no-op. */
void srs_reorder_free(srs_reorder *r);

#endif
