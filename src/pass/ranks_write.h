/*
 * ranks_write.h -- one container written by every process of a distributed
 * run (ranks.h) at precomputed offsets, with container_pwrite.h: each process
 * encodes the blocks of its faces' records and writes them itself; rank 0
 * writes the header, base, block indices, checksums and what follows the
 * levels. The bytes are those srs_writer writes (docs/guide/MPI.md, FORMAT.md 14).
 */
#ifndef SRS_RANKS_WRITE_H
#define SRS_RANKS_WRITE_H

#include "container/container_pwrite.h"
#include "pass/ranks.h"

/* This process's records of one level, in file order: begin(l) starts level
 * l, then next() fills the following k records (3 doubles each). */
typedef struct {
    int (*begin)(void *opaque, unsigned l);
    int (*next)(void *opaque, double *buf, size_t k);
    void *opaque;
} srs_ranks_records;

/* Rank 0's part after the level sections: level params, original indices,
 * meta (then the container is finished). */
typedef int (*srs_ranks_tail)(void *opaque, srs_writer *w);

/*
 * Writes container d (base: M^0 positions, every process's copy identical)
 * through sink, which every process opened on the same file. The partition
 * is the context's plan. A collective: rc is agreed first; on return the
 * agreed result. Errors: those of the pwrite module, the records, the sink.
 */
int srs_ranks_write(srs_ctx *ctx, srs_psink sink, const srs_container_desc *d,
                   const srs_basemesh *base, const srs_ranks_records *src, srs_ranks_tail tail,
                   void *tail_opaque, int rc);

#endif
