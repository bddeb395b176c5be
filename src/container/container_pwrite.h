/*
 * container_pwrite.h -- one container written by several writers ("parts"),
 * each putting its share of every level section at a precomputed offset,
 * byte-identical to what srs_writer writes. No communication happens here:
 * every function is local, and the caller (an MPI layer) moves the few
 * things that must travel between processes. docs/spec/FORMAT.md section 14
 * ("Writing from several processes") describes the protocol.
 *
 * P parts (ranks 0..P-1) own contiguous ranges of base faces, hence of the
 * records of every level (file order is face-major). Per level l:
 *  1. srs_pwplan_range tells rank r which records it owns, how many leading
 *     ones ("head") belong to a block that starts on an earlier rank and
 *     must be sent there (to range.head_to), and which records it encodes:
 *     its own after the head, then the heads of the following ranks
 *     [tail_from, tail_from + tail_ranks) that have one, in rank order.
 *  2. srs_pwpart_level_begin / put / level_end encode those records into
 *     the blocks the sequential writer would make; srs_pwpart_bytes is the
 *     size of the rank's part of the section.
 *  3. The caller computes part offsets: an exclusive prefix sum of the
 *     parts' sizes in rank order (prefix) and their total per level (total);
 *     srs_pwplan_level_offset(plan, l, total) is where section l starts, and
 *     the part starts at that + SRSF_SECTION_HDR(40) + prefix.
 *     srs_pwpart_place fixes it; srs_pwpart_write writes the part there.
 *  4. Section checksum: XXH3 over the whole section, a chain in rank order:
 *     srs_pwplan_hash_start (the section header), then each rank's
 *     srs_pwpart_hash on the state it received, passed to the next rank;
 *     the last state goes to rank 0. States are SRS_HASHER_STATE_BYTES
 *     bytes; one message per rank carries the states of all levels.
 *  5. Rank 0 gathers every part's index entries (srs_pwpart_index, 32 bytes
 *     per block) in rank order and writes everything else with an srs_writer
 *     opened by srs_writer_open_parts: header and base, then for each level
 *     srs_writer_level_parts (section header, the gathered index, the chain's
 *     final state), then as usual level params, original indices, meta and
 *     srs_writer_finish.
 *
 * All ranks must call with identical plans (same desc, base, block bytes and
 * face bounds); the hash states move only between processes running the
 * same build of libsrstream.
 */
#ifndef SRS_CONTAINER_PWRITE_H
#define SRS_CONTAINER_PWRITE_H

#include "core/checksum.h"
#include "container/container.h"

/* Output at explicit offsets (pwrite on a shared file system). write_at
 * returns SRS_OK or an srs_error (with a message on its own context). */
typedef struct {
    int (*write_at)(void *opaque, const void *buf, size_t len, uint64_t offset);
    void *opaque;
} srs_psink;

/* A positioned sink on a file descriptor (pwrite, retried on EINTR and
 * short writes); opaque must point to an srs_fd_psink. */
typedef struct {
    srs_ctx *ctx;
    int fd;
} srs_fd_psink;
int srs_fd_psink_write(void *opaque, const void *buf, size_t len, uint64_t offset);
static inline srs_psink srs_psink_fd(srs_fd_psink *s)
{
    srs_psink k = {srs_fd_psink_write, s};
    return k;
}

/* ---- the plan: identical on every rank ------------------------------------ */

typedef struct srs_pwplan srs_pwplan;

/*
 * desc and base as for srs_writer_open (same checks, same errors); base must
 * outlive the plan. block_bytes: the raw byte cap of a block (0 = default),
 * as srs_writer_block_bytes before every level. face_bounds: nparts + 1
 * nondecreasing face indices, 0 first and base->nf last; rank r owns faces
 * [face_bounds[r], face_bounds[r+1]) (empty ranges allowed). Anything else
 * is SRS_E_ARG. The plan is read-only afterwards; its queries report errors
 * on ctx. Cost: O(total blocks) time, O(P + N) memory.
 */
int srs_pwplan_create(srs_ctx *ctx, const srs_container_desc *desc, const srs_basemesh *base,
                      uint64_t block_bytes, const uint32_t *face_bounds, unsigned nparts,
                      srs_pwplan **out);
void srs_pwplan_free(srs_pwplan *p);

const srs_container_desc *srs_pwplan_desc(const srs_pwplan *p);
const srs_basemesh *srs_pwplan_mesh(const srs_pwplan *p);
uint64_t srs_pwplan_block_bytes(const srs_pwplan *p);
unsigned srs_pwplan_parts(const srs_pwplan *p);
/* B_l, the blocks of level l (1..N); 0 for another l. */
uint64_t srs_pwplan_blocks(const srs_pwplan *p, unsigned l);

/* What rank r does at level l (record indices are within the level). */
typedef struct {
    uint64_t first, count;         /* the records of its faces */
    uint64_t head;                 /* its first `head` records go to head_to */
    unsigned head_to;              /* (0 when head == 0) */
    uint64_t enc_first, enc_count; /* the records it encodes: [first + head, first + count),
                                      then the heads of tail_from.. */
    uint64_t block_first, block_count; /* the blocks it encodes */
    unsigned tail_from, tail_ranks;    /* ranks whose heads it receives (each with head > 0;
                                          ranks with head 0 in between send nothing) */
} srs_pw_range;

/* SRS_E_ARG for l outside 1..N or rank >= nparts. O(log P + log F0).
 * A head, and what a rank receives, is less than one block (< C_l records,
 * at most the block byte cap once encoded). */
int srs_pwplan_range(const srs_pwplan *p, unsigned l, unsigned rank, srs_pw_range *out);

/* The offset of level section l, given total[k] = the sum of all parts'
 * srs_pwpart_bytes at level k for 1 <= k < l (total[0] unused); l = N + 1
 * gives where the sections after the levels begin. SRS_E_ARG for l outside
 * 1..N+1 or totals that overflow. */
int srs_pwplan_level_offset(const srs_pwplan *p, unsigned l, const uint64_t *total,
                            uint64_t *offset);

/* The start of level l's hash chain: the state after its section header. */
int srs_pwplan_hash_start(const srs_pwplan *p, unsigned l, uint8_t state[SRS_HASHER_STATE_BYTES]);

/* ---- one rank's part ---------------------------------------------------- */

typedef struct srs_pwpart srs_pwpart;

/* ctx is this part's (allocations, errors); the plan must outlive it.
 * Memory: one raw block, its compressed form and zstd's context; each
 * encoded level until srs_pwpart_release (while a level is being encoded,
 * room for its blocks stored raw, shrunk to the encoded size at level_end);
 * 32 bytes per block of index. */
int srs_pwpart_create(srs_ctx *ctx, const srs_pwplan *plan, unsigned rank, srs_pwpart **out);
void srs_pwpart_free(srs_pwpart *p);

/* Encodes level l (any order of levels, each once, one at a time): put
 * receives exactly range.enc_count records (3 doubles each) in order, in any
 * chunking; more is SRS_E_ARG, and so is level_end before all of them. */
int srs_pwpart_level_begin(srs_pwpart *p, unsigned l);
int srs_pwpart_put(srs_pwpart *p, const double *xyz, uint64_t nrec);
int srs_pwpart_level_end(srs_pwpart *p);

/* Bytes of this part of level l's section (a multiple of 8); 0 before
 * level_end or for an empty part. */
uint64_t srs_pwpart_bytes(const srs_pwpart *p, unsigned l);

/* Fixes the absolute file offset of this part of level l (8-aligned);
 * needed by write and index. SRS_E_ARG before level_end. */
int srs_pwpart_place(srs_pwpart *p, unsigned l, uint64_t offset);
/* Writes this part of level l at its offset (nothing for an empty part). */
int srs_pwpart_write(srs_pwpart *p, unsigned l, srs_psink sink);
/* Continues level l's hash chain with this part's bytes; SRS_E_ARG if the
 * state is not one (srs_pwplan_hash_start, srs_pwpart_hash). */
int srs_pwpart_hash(srs_pwpart *p, unsigned l, uint8_t state[SRS_HASHER_STATE_BYTES]);
/* This part's block index entries of level l (range.block_count entries,
 * 32 bytes each, absolute offsets): valid until srs_pwpart_free. */
int srs_pwpart_index(const srs_pwpart *p, unsigned l, const uint8_t **entries, uint64_t *n);
/* Frees the encoded bytes of level l (write and hash are then refused);
 * the index stays. */
void srs_pwpart_release(srs_pwpart *p, unsigned l);

/* ---- rank 0: everything but the blocks ------------------------------------ */

/*
 * An srs_writer that writes the header and base section now and, instead of
 * level_begin / put / level_end, takes srs_writer_level_parts for levels
 * 1..N in order; params, orig_index, meta and finish work as usual.
 * srs_writer_block_bytes is refused (the plan fixed the blocking).
 */
int srs_writer_open_parts(srs_ctx *ctx, srs_psink sink, const srs_pwplan *plan, srs_writer **out);

/* Level l's section: its header, then (stepping over the parts' blocks) the
 * block index, nblocks = B_l entries gathered in rank order, and the section
 * checksum from the chain's final state. Refused (SRS_E_ARG) unless the
 * entries describe contiguous blocks from the section header on, with the
 * raw sizes of the plan's blocking, and the state has hashed exactly the
 * header and those blocks. */
int srs_writer_level_parts(srs_writer *w, unsigned l, const uint8_t *index, uint64_t nblocks,
                           const uint8_t state[SRS_HASHER_STATE_BYTES]);

#endif
