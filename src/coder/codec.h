/*
 * codec.h -- the .srz progressive stream: header, base mesh M^0, then the
 * wavelet coefficients coded by the zerotree coder (zerotree.h). Any prefix
 * that holds the header and the base mesh decodes to a coarser
 * approximation. Byte layout and choices: docs/spec/CODER.md.
 *
 * The coefficients are coded in blocks (groups of whole coding trees),
 * each an independent embedded bit-plane stream; rate allocation picks a
 * truncation point per block from their recorded (bytes, distortion)
 * tables, and the stream holds the blocks' chunks in quality layers.
 *
 * Memory: srs_codec_encode and srs_codec_decode hold the coefficient set
 * (24 bytes per vertex of M^N) and the trees (13) through ctx's allocator,
 * plus per thread a block's coder state (SRS_CODEC_BLOCK_SCRATCH) and the
 * blocks' hulls. The encoder keeps the block streams in RAM up to a
 * sixteenth of ctx's budget, beyond it in an unlinked temporary file, and
 * writes the payload in pieces. The file-level functions (encode_file,
 * decode_geometry, decode_mesh) run them in a spill context on the
 * operation's budget (codec_mesh.c), so that the set and trees are
 * spilled stores beyond it: peak RSS about the budget.
 */
#ifndef SRS_CODEC_H
#define SRS_CODEC_H

#include "container/container.h"
#include "convert/export.h"
#include "io/meshio.h"

#include <limits.h>

/* The content of a .srw in memory: what the coder codes. */
typedef struct {
    srs_basemesh base;   /* M^0, with positions */
    unsigned levels;     /* N */
    unsigned nparams[SRS_CONTAINER_MAX_LEVELS + 1];
    double params[SRS_CONTAINER_MAX_LEVELS + 1][SRS_LEVEL_PARAMS_MAX]; /* level params 0..N */
    double *coef[SRS_CONTAINER_MAX_LEVELS + 1]; /* [1..N]: 3 per record, file order */
} srs_coefset;

/* A set on a new base mesh (validated by srs_basemesh_build; fv, pos
 * copied) with all coefficients zero and no params. levels beyond the
 * context's limits, or M^N above limits.max_vertices, is SRS_E_LIMIT. */
int srs_coefset_init(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv,
                     const double *pos, unsigned levels, srs_coefset *out);
/* Frees the arrays; the set is left empty. NULL or empty: no-op. */
void srs_coefset_free(srs_ctx *ctx, srs_coefset *cs);
/* Reads a wavelet file (SRS_E_KIND for anything else) into a set. */
int srs_coefset_read(srs_ctx *ctx, srs_file *srw, srs_coefset *out);
/* Writes levels 0..levels (<= cs->levels) of the set as a .srw (float64,
 * uncompressed, sequential). */
int srs_coefset_write(srs_ctx *ctx, const srs_coefset *cs, unsigned levels, srs_sink sink);

/* ---- encoding --------------------------------------------------------- */

#define SRS_CODEC_QUANT_BITS 16
#define SRS_CODEC_BASE_BITS_MAX 31
#define SRS_CODEC_BASE_AUTO 255u   /* base_bits from q (srs_srz_base_encode) */
#define SRS_CODEC_BLOCK_COEFS 65536 /* coefficients a block aims at */
/* Working memory of one thread coding or decoding a block, per coefficient
 * of the block, at most (measured: about 140 B at the full rate: the
 * coder's lists and magnitudes, the block's coefficients, its subtree and
 * truncation trace). Within a budget this is heap outside the pool. */
#define SRS_CODEC_BLOCK_SCRATCH 160

typedef struct {
    double q;            /* quantisation step; 0 = diag * 2^-quant_bits */
    double diag;         /* bounding-box diagonal of M^N, used when q == 0 */
    unsigned quant_bits; /* 1..52 */
    uint64_t max_bytes;  /* budget for the whole stream; 0 = none */
    unsigned base_bits;  /* base positions: grid of (largest extent of M^0) /
                            2^base_bits, 1..31; 0 = exact float64;
                            SRS_CODEC_BASE_AUTO: from q (docs/spec/CODER.md) */
    unsigned tangent_lag; /* planes the tangential components lag, 0..2 */
    uint32_t block_coefs; /* coefficients a block aims at; 0 = SRS_CODEC_BLOCK_COEFS */
    const srs_allocator *scratch; /* a block's working memory (NULL: the
                                     context's allocator); see SRS_CODEC_BLOCK_SCRATCH */
} srs_encode_opts;

/* q = 0, diag = 0, quant_bits = 16, no budget, base_bits = auto,
 * tangent_lag = 2, block_coefs = 0. */
void srs_encode_defaults(srs_encode_opts *o);

typedef struct {
    double q;
    unsigned planes;         /* bit planes of the magnitudes (0: all zero) */
    unsigned planes_done;    /* complete planes within the budget */
    int truncated;           /* the budget cut the coefficient stream */
    uint64_t decisions;
    uint64_t header_bytes, base_bytes, payload_bytes, total_bytes;
    uint64_t vertices;       /* of M^N, for bits per vertex */
    unsigned base_bits;      /* the grid of the base positions used (0: exact) */
    uint64_t min_bytes;      /* header + base: the least budget (the header of
                                an empty payload: a stream's own header_bytes
                                may be a few bytes more); also set, with
                                vertices, header_bytes and base_bytes, when
                                the budget is below it */
    uint64_t index_bytes;    /* the block table (counted in header_bytes) */
    uint32_t blocks;
    unsigned layers, split; /* split: the level of the blocks' roots (CODER.md) */
} srs_encode_report;

/*
 * Encodes a coefficient set to sink (one sequential write of the stream,
 * built in memory first). The blocks are coded on the context's threads;
 * the stream does not depend on their number. With a budget, one slope
 * threshold over all blocks' truncation tables (bisection) gives the
 * largest stream within it. Progress: stage "encode block", blocks coded.
 * Errors: SRS_E_ARG (q not positive and finite, or q = 0 with no positive
 * diag; a non-finite coefficient, naming level and record; a coefficient
 * of 2^62 q or more; a budget smaller than the header (with the block
 * table) and base mesh; tangent_lag > 2), SRS_E_LIMIT (more than 2^31 - 1 coefficients),
 * SRS_E_NOMEM. rep may be NULL.
 */
int srs_codec_encode(srs_ctx *ctx, const srs_coefset *cs, const srs_encode_opts *o, srs_sink sink,
                     srs_encode_report *rep);

/*
 * Encodes a container: a wavelet file as is (scheme ignored: the file has
 * its own), a geometry file after the forward transform with `scheme`
 * (SRS_SCHEME_CLASSICAL or SRS_SCHEME_OPTIMIZED, lift.h; else SRS_E_ARG).
 * With o->q == 0 the diagonal of M^N is measured (geometry: from its
 * records; wavelet: by an inverse walk).
 * Temporary files go to $TMPDIR.
 */
int srs_codec_encode_file(srs_ctx *ctx, srs_file *in, int scheme, const srs_encode_opts *o,
                          srs_sink sink, srs_encode_report *rep);

/* The coefficient set srs_codec_encode_file codes `in` from (a geometry
 * file relabelled and transformed with `scheme`, a wavelet file as is),
 * into *cs (srs_coefset_free); with eo->q == 0, eo->diag is measured as
 * there. Errors as srs_codec_encode_file's; on failure *cs is empty. */
int srs_codec_prepare(srs_ctx *ctx, srs_file *in, int scheme, srs_encode_opts *eo, srs_coefset *cs);

/* As srs_codec_prepare for a geometry file, with a kind per level: level j
 * (1..31) lifted with fitted weights (the optimized scheme's
 * srs_optimize_forward_level) when bit j of `fitted` is set, classical
 * otherwise; SRS_E_ARG for a mask of 0 or with bit 0. The level params
 * record each level's kind, so the stream decodes as any other. */
int srs_codec_prepare_levels(srs_ctx *ctx, srs_file *in, uint32_t fitted, srs_encode_opts *eo, srs_coefset *cs);

/* Bounding-box diagonal of all vertices of a geometry file (SRS_E_KIND
 * otherwise); reads in bounded memory. */
int srs_geometry_diag(srs_ctx *ctx, srs_file *srm, double *diag);

/* ---- the base section (codec_base.c) --------------------------------- */

/* Codes the level params 0..levels and M^0 of cs into a new buffer *out
 * (srs_free) of *len bytes, positions on the grid of *bits (srs_encode_opts;
 * SRS_CODEC_BASE_AUTO: the smallest B whose step / 2^levels is at most
 * q / 16), *bits set to the grid used. SRS_E_ARG for *bits beyond
 * SRS_CODEC_BASE_BITS_MAX (other than auto). */
int srs_srz_base_encode(srs_ctx *ctx, const srs_coefset *cs, unsigned *bits, double q, uint8_t **out,
                        size_t *len);
/* Decodes a complete base section of a mesh with the given (validated)
 * counts: params into cs->nparams / cs->params for levels 0..cs->levels,
 * M^0 into *out (srs_basemesh_build's validation). A section that is
 * malformed or ends early is SRS_E_FORMAT; on failure *out is empty. */
int srs_srz_base_decode(srs_ctx *ctx, const uint8_t *p, size_t len, uint32_t nv, uint32_t nf,
                        srs_coefset *cs, srs_basemesh *out);

/* ---- decoding --------------------------------------------------------- */

typedef struct {
    uint64_t max_bytes;      /* decode only the first max_bytes bytes; 0 = all */
    const double *box;       /* NULL: every block; else xmin, ymin, zmin, xmax,
                                ymax, zmax: only the blocks the base faces
                                this box selects need (region.h, CODER.md
                                §8.5); the others decode as zero */
    int mapped;              /* data is a read-only file mapping (or NULL):
                                its pages may leave the resident set */
    const srs_allocator *scratch; /* as srs_encode_opts' */
} srs_decode_opts;

typedef struct {
    double q;
    unsigned levels, planes, planes_done;
    int prefix;              /* the input ends before the coefficient stream does */
    int complete;            /* every coded decision was decoded */
    uint64_t decisions;
    uint64_t header_bytes, base_bytes;
    uint64_t index_bytes;    /* the block table (counted in header_bytes) */
    uint64_t payload_bytes;  /* the layers, as announced by the header */
    uint64_t payload_used;   /* of those, present in the input */
    uint32_t blocks;
    unsigned layers, tangent_lag;
    uint64_t bytes_read;     /* of the input: header, base, the layer tables and
                                the chunks of the blocks decoded */
    uint32_t blocks_read;    /* blocks decoded (with a box: the ones it needs) */
    uint32_t region_faces;   /* with a box: the base faces it selects */
} srs_decode_report;

/*
 * Decodes len bytes (a whole stream or a prefix of one) into *out.
 *  - Header and base mesh are checksummed: damage there is SRS_E_CHECKSUM,
 *    malformed fields SRS_E_FORMAT, a .srm/.srw given instead SRS_E_KIND,
 *    sizes beyond the context's limits SRS_E_LIMIT (checked before any
 *    allocation), an input ending before the base mesh does SRS_E_TRUNCATED.
 *  - The block table is part of the header (same checksum).
 *  - The coefficient stream: a prefix decodes, in every block, the
 *    decisions its chunks determine (rep->prefix = 1); when complete, its
 *    checksum is verified (SRS_E_CHECKSUM) and bytes after it are
 *    SRS_E_FORMAT. Layer tables are validated against the announced length
 *    before use (SRS_E_FORMAT).
 *  - A stream of any version but 4.1 (3.0, 4.0, ...) is SRS_E_UNSUPPORTED,
 *    naming the version.
 *  - Blocks are decoded on the context's threads (stage "decode block").
 *  - With o->box, only the blocks holding a coefficient that the selected
 *    faces' patches depend on are read and decoded (every other
 *    coefficient is zero); the layer stream's checksum is then not
 *    verified (that would read it all), as for a prefix.
 *  - On failure *out is empty.
 */
int srs_codec_decode(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                     srs_coefset *out, srs_decode_report *rep);

/* `level` of the decoders below: the finest level of the stream, whatever
 * N. */
#define SRS_CODEC_FINEST UINT_MAX

/*
 * Decodes to geometry: the decoded coefficients of levels 1..level through
 * the inverse transform (transform.h) to a geometry container of M^level
 * on sink, records of `scalar` bytes (4 or 8). M^level is the low-pass
 * mesh of that level (the forward transform's M^level), scaled back to the
 * size of M^N (the forward's gain of 2 per level undone); it is not the
 * subsampled mesh the exporter writes for a level of a .srm. A level above
 * N (other than SRS_CODEC_FINEST) is SRS_E_ARG.
 */
int srs_codec_decode_geometry(srs_ctx *ctx, const void *data, size_t len,
                              const srs_decode_opts *o, unsigned level, int scalar, srs_sink sink,
                              srs_decode_report *rep);

/*
 * Decodes to a flat mesh: M^level (as above) written as export.h's
 * exporter writes a level (mesh->format OBJ, PLY or OFF, binary and
 * ply_float64 as there; mesh->level and original_order are ignored),
 * vertices in file order, through a temporary geometry file in $TMPDIR.
 */
int srs_codec_decode_mesh(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                          unsigned level, const srs_export_opts *mesh, srs_sink sink,
                          srs_decode_report *rep);

/*
 * Decodes the region of o->box (required, else SRS_E_ARG): the patches, at
 * level `level` (as above), of the base faces whose base triangle at the
 * size of M^N has a bounding box meeting the box (srs_region_select), as a
 * flat mesh in memory: their triangles in canonical order (patch by patch,
 * base faces in order), their vertices in file order, numbered from 0.
 * vid (or NULL) gets the vertex's index in the flat mesh of the whole of
 * M^level (srs_codec_decode_mesh's order), srs_free. Every vertex equals
 * the whole decode's (CODER.md §8.5). A box meeting no face gives an empty
 * mesh (0 vertices, 0 faces).
 */
int srs_codec_decode_region(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                            unsigned level, srs_flatmesh *out, uint64_t **vid, srs_decode_report *rep);
/* The same written as mesh->format (OBJ, PLY or OFF) on sink. */
int srs_codec_decode_region_mesh(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                                 unsigned level, const srs_export_opts *mesh, srs_sink sink,
                                 srs_decode_report *rep);

#endif
