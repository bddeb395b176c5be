/*
 * ranks.h -- a distributed run ("dist"): the transform and analyze split over
 * several processes of an MPI job (docs/guide/MPI.md). Internal; not installed.
 *
 * A context with no dist handle (ctx->ranks == NULL, the normal build and
 * every library user) is a single process: every function below is then
 * trivial (the collectives return at once, the rank owns every face). The
 * MPI implementation lives in ranks_mpi.c, compiled only by `make mpi`; it
 * fills an srs_ranks_ops table, so nothing outside ranks_mpi.c sees MPI.
 *
 * Partition: rank r owns the contiguous base faces [F_r, F_{r+1}), balanced
 * by the vertices of M^N whose owner face (butterfly.h) is in the range.
 * Every pass over faces runs on the rank's range only (srs_parallel_faces
 * splits that range among the rank's threads), so a rank writes only the
 * vertices it owns; after each step whose output other ranks' stencils read,
 * srs_ranks_halo copies the halo (the owned ids other ranks read) to them.
 *
 * Collectives: every rank calls them in the same order. Each takes the
 * caller's status rc and first agrees on it (srs_ranks_agree): if any rank
 * failed, every rank returns the error of the lowest failing rank, with its
 * message, and the data step is skipped, so no rank waits for a failed one.
 */
#ifndef SRS_RANKS_H
#define SRS_RANKS_H

#include "mesh/basemesh.h"

/* The transport: byte collectives on one communicator (ranks_mpi.c). Counts
 * and displacements are in bytes (MPI's ints: ranks.c checks the range);
 * every call returns 0, or -1 if the transport failed. */
typedef struct {
    int (*barrier)(void *comm);
    /* out = min over ranks of in */
    int (*min_int)(void *comm, int in, int *out);
    /* in place: sum over ranks of n uint64 */
    int (*sum_u64)(void *comm, uint64_t *v, size_t n);
    int (*bcast)(void *comm, void *buf, size_t bytes, int root);
    /* rank r's cnt[r] bytes land at recv + displ[r] on every rank (send may
     * be that place itself) */
    int (*allgatherv)(void *comm, const void *send, int bytes, void *recv, const int *cnt,
                      const int *displ);
    /* send to / receive from each rank r: scnt[r] bytes at send + sdispl[r],
     * rcnt[r] bytes at recv + rdispl[r] */
    int (*alltoallv)(void *comm, const void *send, const int *scnt, const int *sdispl, void *recv,
                     const int *rcnt, const int *rdispl);
    int (*send)(void *comm, const void *buf, size_t bytes, int to);
    int (*recv)(void *comm, void *buf, size_t bytes, int from);
} srs_ranks_ops;

/* The handle a context carries. The plan fields describe the run's
 * partition (srs_ranks_plan). */
struct srs_ranks {
    const srs_ranks_ops *ops;
    void *comm;
    int rank, size;
    int poison;          /* debug: NaN in every entry a rank neither owns nor
                            receives, after each halo exchange (tests) */
    int agreed_failure;  /* an error was agreed by all ranks (else a lone
                            rank's failure: the job must be aborted) */
    uint32_t plan_nf;    /* base faces of the planned mesh; 0: no plan */
    uint32_t *first;     /* size+1 face boundaries F_0 = 0 .. F_size = nf */
};
typedef struct srs_ranks srs_ranks;

/* Attaches (or with NULL detaches) a dist handle; the caller keeps it alive
 * while the context uses it. */
void srs_ctx_set_ranks(srs_ctx *ctx, srs_ranks *d);

/* 1 if ctx is one process of several (a dist handle with size > 1). */
int srs_ranks_multi(const srs_ctx *ctx);
int srs_ranks_rank(const srs_ctx *ctx);
int srs_ranks_size(const srs_ctx *ctx);

/* Agrees on rc (see top); returns the agreed code (SRS_OK if all succeeded). */
int srs_ranks_agree(srs_ctx *ctx, int rc);

/* Computes the partition of mesh m at N levels (balanced by the vertices of
 * M^N each face owns) and keeps it on the handle until srs_ranks_unplan.
 * No-op for a single process. */
int srs_ranks_plan(srs_ctx *ctx, const srs_basemesh *m, unsigned N);
void srs_ranks_unplan(srs_ctx *ctx);

/* This rank's faces [*f0, *f1) of a mesh with nf faces: the planned range,
 * or [0, nf) without a plan for this mesh. */
void srs_ranks_faces(const srs_ctx *ctx, uint32_t nf, uint32_t *f0, uint32_t *f1);
/* First face of rank r (r = size: nf). */
uint32_t srs_ranks_first(const srs_ctx *ctx, uint32_t nf, int r);

/* After rank-local writes of the owned vertices of flat level l array x
 * (3 doubles per vertex): copies to every rank the entries it reads but
 * does not own (the halo, see ranks.c: points of the neighbouring patches
 * within SRS_RANKS_HALO_ROWS rows of the shared base edge or vertex, and all
 * base vertices). Agrees on rc first. */
#define SRS_RANKS_HALO_ROWS 2
int srs_ranks_halo(srs_ctx *ctx, const srs_basemesh *m, unsigned l, double *x, int rc);

/* Per-face records: buf holds nf records of rec_bytes; each rank has filled
 * those of its faces; on return every rank holds all of them (so sums over
 * faces can be combined in face order, the same for every rank count). */
int srs_ranks_faces_allgather(srs_ctx *ctx, uint32_t nf, size_t rec_bytes, void *buf, int rc);

/* Variable-length contributions concatenated in rank order on every rank:
 * *out (srs_malloc'ed, *out_bytes long; the caller frees it). */
int srs_ranks_allgather_bytes(srs_ctx *ctx, const void *mine, size_t bytes, void **out,
                             size_t *out_bytes, int rc);

/* Gathers to rank 0, in rank order: rank 0's buf already holds its own
 * `mine` bytes at buf[0]; the others' are appended after them (in chunks, no
 * staging copy). cap: the capacity of rank 0's buf. *total: the bytes of all
 * ranks (on every rank). */
int srs_ranks_gather_root(srs_ctx *ctx, void *buf, size_t mine, size_t cap, size_t *total, int rc);

/* Sends the bytes buf[0, bytes) of rank 0 to every rank. */
int srs_ranks_bcast(srs_ctx *ctx, void *buf, size_t bytes, int rc);

/* In place: sums n uint64 over the ranks. */
int srs_ranks_sum_u64(srs_ctx *ctx, uint64_t *v, size_t n, int rc);

/* Streams records to rank 0 in rank order: every rank produces its `count`
 * records of rec_bytes through src (which fills the next k records into buf
 * and returns an srs_error); rank 0 passes them, its own first, to put.
 * Bounded memory (one chunk). A failing put on rank 0 still drains the
 * others, so every rank returns the agreed error. */
typedef int (*srs_ranks_src)(void *opaque, void *buf, size_t k);
typedef int (*srs_ranks_put)(void *opaque, const void *buf, size_t k);
int srs_ranks_funnel(srs_ctx *ctx, uint64_t count, size_t rec_bytes, srs_ranks_src src,
                    void *src_opaque, srs_ranks_put put, void *put_opaque, int rc);

/* Point to point, not collectives (no agreement): bytes to / from rank r,
 * in chunks; SRS_E_IO if the transport fails. */
int srs_ranks_send(srs_ctx *ctx, const void *buf, size_t bytes, int to);
int srs_ranks_recv(srs_ctx *ctx, void *buf, size_t bytes, int from);

/* Owner rank of flat level-l id `id` under the plan (0 without one). */
int srs_ranks_owner(const srs_ctx *ctx, const srs_basemesh *m, unsigned l, uint64_t id);

#endif
