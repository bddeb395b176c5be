/*
 * container.h -- the .srm / .srw container: a base mesh plus per-level vertex
 * records in file order (layout.h), with checksums, optional zstd blocks and
 * O(1) random access. The byte layout is specified in docs/spec/FORMAT.md.
 *
 * Two kinds share the container:
 *  - SRS_KIND_GEOMETRY (.srm): level l >= 1 records are the positions of the
 *    odd vertices of M^l; level 0 is the base positions.
 *  - SRS_KIND_WAVELET (.srw): the base mesh is M^0 after the forward
 *    transform, level l records are the coefficients of level l, and each
 *    level may carry "level params" (up to 32 doubles, opaque here).
 *
 * Writing is strictly sequential (never seeks: works on pipes); several
 * processes can write one file in parts instead (container_pwrite.h). Reading maps
 * the file; non-regular inputs (pipes) are first spooled to an unlinked
 * temporary file in $TMPDIR (default /tmp).
 *
 * Threads: an srs_file is immutable after srs_file_open_* except for its
 * built-in cursor (used by srs_file_read / srs_file_read_patch) and the lazily
 * verified original-index checksum. So:
 *  - srs_file_read, srs_file_read_patch, srs_file_orig_index, srs_file_verify
 *    use the file's own context and cursor: one thread at a time;
 *  - any number of threads may read one srs_file at once through their own
 *    srs_cursor (each with its own srs_ctx), as long as nobody calls the
 *    one-thread functions above or srs_file_close meanwhile. The allocator of
 *    every context involved must then be thread-safe (malloc is).
 *  Blocks verified by one cursor are not re-hashed by others (atomic flags).
 */
#ifndef SRS_CONTAINER_H
#define SRS_CONTAINER_H

#include "mesh/basemesh.h"
#include "mesh/layout.h"

enum { SRS_KIND_GEOMETRY = 1, SRS_KIND_WAVELET = 2 };

#define SRS_CONTAINER_MAX_LEVELS SRS_MAX_LEVELS /* the format's cap (core.h) */
#define SRS_LEVEL_PARAMS_MAX 32       /* doubles of side information per level */
#define SRS_ZSTD_LEVEL_DEFAULT 3      /* what "compression on" should use */
#define SRS_FACES_PER_BLOCK_DEFAULT 64 /* automatic blocking: at most this many faces */
#define SRS_BLOCK_BYTES_DEFAULT (1u << 20) /* automatic blocking: raw bytes per block, at most */
#define SRS_META_MAX_BYTES 65536      /* all key/value pairs together */

typedef struct {
    int kind;                 /* SRS_KIND_GEOMETRY or SRS_KIND_WAVELET */
    int scalar;               /* bytes per stored coordinate: 4 (float32) or 8 (float64) */
    unsigned levels;          /* N: level sections 1..N (0 = base mesh only) */
    int zstd_level;           /* 0 = uncompressed; else a zstd level (1..22 or negative) */
    uint32_t faces_per_block; /* faces per block group; 0 = automatic (see srs_writer_open) */
} srs_container_desc;

/* ---- writing ---------------------------------------------------------- */

typedef struct srs_writer srs_writer;

/*
 * Starts a container on sink and writes its header and base section.
 *  - base must stay valid and unchanged until srs_writer_free; base->pos is
 *    required (written as float64 whatever desc->scalar is).
 *  - desc is validated: kind, scalar 4/8 and the zstd level (zstd's range)
 *    are SRS_E_ARG; levels above ctx->limits.max_levels or SRS_MAX_LEVELS, or a vertex
 *    count of M^N above ctx->limits.max_vertices, are SRS_E_LIMIT.
 *  - A sink error is sticky: every later call returns it.
 *  - Blocks (docs/spec/FORMAT.md sections 6 and 12): per level, the faces form
 *    groups of F consecutive faces and each group is cut into P equal
 *    blocks so that no block exceeds the block byte cap (1 MiB unless
 *    srs_writer_block_bytes says otherwise): a face too big for the cap
 *    spans several blocks. faces_per_block 0 = automatic: F = as many faces
 *    as fit in the cap, at most 64, at least 1. A nonzero value is F for
 *    every level (capped at the face count); the byte cap still applies.
 *  - Memory, independent of the patch size: one raw block (<= the cap), its
 *    compressed form, zstd's context, a 1 MiB output buffer, and the block
 *    index of one level (32 bytes per block).
 *  - On failure *out is NULL and nothing is left allocated.
 */
int srs_writer_open(srs_ctx *ctx, srs_sink sink, const srs_container_desc *desc,
                    const srs_basemesh *base, srs_writer **out);

/* Sets the cap on the raw bytes (records * 3 * scalar) of one block for the
 * levels begun afterwards; 0 = SRS_BLOCK_BYTES_DEFAULT. A cap below one
 * record means one record per block. Only between levels (else SRS_E_ARG).
 * A smaller cap gives finer random access into compressed files, a larger
 * one better compression and more writer memory. */
int srs_writer_block_bytes(srs_writer *w, uint64_t bytes);

/* Begins level section l; levels must come in order 1, 2, ..., N. A level
 * that would need more than 2^32 - 1 blocks is SRS_E_LIMIT. */
int srs_writer_level_begin(srs_writer *w, unsigned l);

/* Appends nrec records (3 doubles each) of the current level, in file order,
 * in any chunking. More records than the level holds is SRS_E_ARG. float32
 * files store (float) of each value. */
int srs_writer_put(srs_writer *w, const double *xyz, uint64_t nrec);

/* Ends the current level; it must have received exactly
 * srs_level_new_count(base, l) records (else SRS_E_ARG). */
int srs_writer_level_end(srs_writer *w);

/* Sets the side information of level l (0..N): n <= 32 doubles, copied.
 * Allowed any time before srs_writer_finish; a second call replaces. */
int srs_writer_level_params(srs_writer *w, unsigned l, const double *p, unsigned n);

/* Appends original vertex indices (metadata for exporters), in any chunking,
 * after the last level_end: base vertices first, then the records of levels
 * 1..N in file order; srs_level_vertex_count(base, N) values in total, each
 * smaller than that count (else SRS_E_ARG). Stored as u32 when the count
 * fits, else u64. Optional: all or nothing. */
int srs_writer_orig_index(srs_writer *w, const uint64_t *idx, uint64_t n);

/* Adds a key/value pair (NUL-terminated, key non-empty); all pairs together
 * at most SRS_META_MAX_BYTES. Any time before finish. E.g. "producer". */
int srs_writer_meta(srs_writer *w, const char *key, const char *value);

/* Writes the remaining sections, the trailer and the footer, then flushes.
 * All N levels must have been written; a started original index must be
 * complete. After finish (success or not) only srs_writer_free is allowed. */
int srs_writer_finish(srs_writer *w);

/* Frees the writer; without a successful finish the output is incomplete
 * (abandoned). NULL is a no-op. */
void srs_writer_free(srs_writer *w);

/* ---- reading ---------------------------------------------------------- */

typedef struct srs_file srs_file;
typedef struct srs_cursor srs_cursor;

/*
 * Opens a container. Everything is validated before use: magic (text-mode
 * damage is named as such), version, header checksum and fields, sizes
 * against the file length (SRS_E_TRUNCATED) and ctx->limits (SRS_E_LIMIT)
 * before anything is allocated or mapped, footer, trailer and section table,
 * the base section's checksum, every block index's checksum and entries;
 * then the base mesh is built (its topology errors are returned as is; an ne
 * differing from the header is SRS_E_FORMAT).
 *  - open_fd does not take ownership of fd. A regular file is mapped from
 *    offset 0; anything else is read from its current position to EOF into a
 *    temporary file (bounded by what the header allows, else SRS_E_LIMIT).
 *  - ctx must outlive the file. On failure *out is NULL.
 */
int srs_file_open_path(srs_ctx *ctx, const char *path, srs_file **out);
int srs_file_open_fd(srs_ctx *ctx, int fd, srs_file **out);
void srs_file_close(srs_file *f);

/* The read-only private mapping of the file (or of its spool): the pages may
 * be dropped from the resident set at any time (residency.h). */
void srs_file_mapping(const srs_file *f, const void **addr, size_t *len);

/* The base mesh M^0 (positions in float64). Valid until close. */
const srs_basemesh *srs_file_mesh(const srs_file *f);
/* The file's description (faces_per_block is the writer's request, 0 = auto;
 * zstd_level the level the writer used, 0 = uncompressed). */
const srs_container_desc *srs_file_desc(const srs_file *f);
/* SRS_OK if the file is of this kind, else SRS_E_KIND with a message. */
int srs_file_require_kind(srs_file *f, int kind);

/*
 * Copies records [first, first + count) of level l (0..N) into out (count*3
 * doubles). Level 0 is the base positions. Ranges may span blocks; a range
 * past the level's end is SRS_E_ARG. Finding the first block is a binary
 * search over the level's face groups (O(log F0)), the rest arithmetic. Each block's checksum is verified when
 * it is first used (SRS_E_CHECKSUM), its header against the index
 * (SRS_E_FORMAT). The last decoded block is cached.
 */
int srs_file_read(srs_file *f, unsigned l, uint64_t first, uint64_t count, double *out);
/* The srs_patch_level_count(mesh, l, face) records of face `face` at level
 * l >= 1 (the patch's odd vertices of level l in file order). O(1) lookup;
 * a patch bigger than a block spans consecutive blocks. */
int srs_file_read_patch(srs_file *f, unsigned l, uint32_t face, double *out);
/* Bounding box of the stored positions: every level of a geometry file, M^0
 * (the base section) of a wavelet file; lo = +inf, hi = -inf when there
 * are none. Reads in chunks (bounded memory). */
int srs_file_bbox(srs_ctx *ctx, srs_file *f, double lo[3], double hi[3]);

/* Side information of level l: copies up to SRS_LEVEL_PARAMS_MAX doubles to p
 * and sets *n (0 when the level has none). */
int srs_file_level_params(const srs_file *f, unsigned l, double *p, unsigned *n);

/* Whether the file has the original-index section. */
int srs_file_has_orig_index(const srs_file *f);
/* Copies original indices [first, first + count) (order as written). The
 * section's checksum is verified on first use. No section: SRS_E_ARG. */
int srs_file_orig_index(srs_file *f, uint64_t first, uint64_t count, uint64_t *out);

/* Value of meta key `key`, or NULL. Valid until close. */
const char *srs_file_meta(const srs_file *f, const char *key);
/* The i-th meta pair (0-based); returns 0 past the end. */
int srs_file_meta_at(const srs_file *f, unsigned i, const char **key, const char **value);

/* Verifies everything: every section checksum, every block (checksum, header,
 * padding, and decompression of compressed ones). First error wins. */
int srs_file_verify(srs_file *f);

typedef struct {
    uint32_t faces_per_block;   /* F_l: faces per block group */
    uint32_t blocks_per_group;  /* P_l: 1 = every block holds whole faces */
    uint64_t records_per_block; /* C_l: the most records a block can hold */
    uint32_t blocks;
    uint64_t records;
    uint64_t raw_bytes;       /* records * 3 * scalar */
    uint64_t stored_bytes;    /* payload bytes in the file (compressed or raw) */
    uint64_t section_bytes;   /* whole section: headers, payloads, padding, index */
    uint32_t compressed_blocks; /* blocks stored as zstd frames */
} srs_level_stats;

typedef struct {
    uint64_t file_bytes;
    unsigned version_major, version_minor;
    unsigned sections;         /* entries of the section table */
    unsigned unknown_sections; /* entries with tags this reader ignores */
    int spooled;               /* input was not a regular file */
    uint64_t vertices;         /* vertices of M^N */
    uint64_t blocks, raw_bytes, stored_bytes; /* totals over levels 1..N */
    uint64_t base_bytes, params_bytes, orig_bytes, meta_bytes; /* whole sections */
    uint64_t index_bytes;      /* all block indices */
    unsigned meta_pairs;
    int orig_width;            /* 0 (absent), 4 or 8 */
    srs_level_stats level[SRS_CONTAINER_MAX_LEVELS + 1]; /* [1..N] used */
} srs_file_stats;

/* Fills *st; never fails. */
void srs_file_stats_get(const srs_file *f, srs_file_stats *st);

/* A private cache for reading one file from several threads (see top). ctx
 * is used for this cursor's allocations and errors. */
int srs_cursor_open(srs_ctx *ctx, const srs_file *f, srs_cursor **out);
void srs_cursor_free(srs_cursor *c);
/* As srs_file_read / srs_file_read_patch, through this cursor. */
int srs_cursor_read(srs_cursor *c, unsigned l, uint64_t first, uint64_t count, double *out);
int srs_cursor_read_patch(srs_cursor *c, unsigned l, uint32_t face, double *out);

#endif
