/*
 * extsort.h -- external sort of fixed-size records by a 64-bit key, within a
 * memory budget: what restores locality to a mesh listed in any order
 * (docs/spec/MESHIO.md, "Out of core").
 *
 * A record is `rec` bytes (a multiple of 8, 8..256), its key the native
 * uint64 in its first 8 bytes. The order is stable: equal keys come out in
 * the order they were put. Records are gathered in a run buffer of `ram`
 * bytes (a store of the pool: RAM within its budget), half of it for the
 * records and half for the radix sort's scratch; a full buffer is sorted and
 * written as a run to one unlinked temporary file, and the runs are merged
 * as they are read (in passes of at most ram / 64 KiB runs when there are
 * more). Input that fits in one run never touches the disk.
 *
 * Use: begin, put any number of times, finish, read until it gives 0
 * records, free. After a failure every call returns the first error.
 * Not thread-safe; one sorter per thread.
 */
#ifndef SRS_EXTSORT_H
#define SRS_EXTSORT_H

#include "core/store.h"

typedef struct srs_extsort srs_extsort;

/* SRS_E_ARG for a bad record size; ram is raised to at least 128 KiB.
 * SRS_E_NOMEM, or SRS_E_IO when the buffer had to spill and could not. */
int srs_extsort_begin(srs_ctx *ctx, srs_store_pool *pool, size_t rec, size_t ram,
                      srs_extsort **out);
int srs_extsort_put(srs_extsort *s, const void *recs, size_t n);
/* No more records: sorts the last run and prepares the merge. */
int srs_extsort_finish(srs_extsort *s);
/* The next at most cap records in key order into buf; *n is how many, 0 at
 * the end. */
int srs_extsort_read(srs_extsort *s, void *buf, size_t cap, size_t *n);
/* Records put so far; bytes written to the temporary file so far. */
uint64_t srs_extsort_count(const srs_extsort *s);
uint64_t srs_extsort_disk(const srs_extsort *s);
/* Frees everything, the temporary file included. NULL-safe. */
void srs_extsort_free(srs_extsort *s);

#endif
