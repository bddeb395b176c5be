/*
 * transform.h -- the wavelet transform of a whole semi-regular mesh: a .srm
 * (geometry) to a .srw (wavelet coefficients) and back, level by level with
 * lift.h. See docs/spec/TRANSFORM.md.
 *
 * Forward: M^N is read into a flat level array, then levels N..1 are lifted;
 * each level's coefficients are kept in a store (store.h: RAM within the
 * context's memory budget, else an unlinked temporary file) until M^0 is
 * known, because the .srw is written coarse to fine and strictly
 * sequentially (pipes work). Inverse: the .srw is read coarse to fine, M^N
 * rebuilt in a store, then written as a .srm in file order.
 *
 * Output of the forward (container kind SRS_KIND_WAVELET, float64): the base
 * section holds M^0, level section j the coefficients (c1, c2, c3) of the odd
 * vertices of level j in file order, level params of j the scheme of that
 * level (srs_lift_params_pack). The original-index section and the
 * "producer" meta pass through unchanged in both directions.
 *
 * Threads: ctx->threads (results do not depend on it).
 */
#ifndef SRS_TRANSFORM_H
#define SRS_TRANSFORM_H

#include "container/container.h"
#include "container/container_pwrite.h"
#include "pass/lift.h"
#include "core/store.h"

/* A level's forward in place of srs_lift_forward (optimize.h, analyze.h):
 * called for j = N..1 with the level's buffers (pt and pn allocated), it
 * sets *p (written as the level's side information), lifts the level and
 * fills *st (may be NULL); pool is the run's store pool, for scratch. */
typedef int (*srs_level_forward)(void *opaque, srs_ctx *ctx, srs_store_pool *pool,
                                 const srs_basemesh *m, unsigned j, const srs_lift_bufs *b,
                                 srs_lift_params *p, srs_lift_stats *st);

typedef struct {
    int scalar;               /* output records: 8 (float64) or 4; the forward always writes 8 */
    srs_level_forward level_fn; /* forward: each level's lifting; NULL = classical
                                 (srs_scheme_select sets it for a scheme) */
    void *level_opaque;
    int zstd_level;           /* output compression, 0 = none */
    uint32_t faces_per_block; /* 0 = container default */
    int no_output;            /* forward: lift only, write nothing (analyze) */
    srs_psink *psink;         /* distributed run (ranks.h): every process writes its
                                 part of the output here, at offsets, and `out` is
                                 unused; NULL: rank 0 writes `out` sequentially */
    const char *stage;        /* progress stage, counted in coefficients; NULL =
                                 "forward vertices" / "inverse vertices" */
} srs_transform_opts;

/* Defaults: float64, uncompressed, automatic blocks. */
srs_transform_opts srs_transform_defaults(void);

typedef struct {
    unsigned levels;
    uint64_t vertices;        /* of M^N */
    srs_lift_stats level[SRS_MAX_LEVELS + 1]; /* [1..N] */
    uint64_t peak_ram;        /* store bytes in RAM, high-water mark */
    uint64_t peak_file;       /* store bytes in temporary files */
    uint32_t spills;          /* stores that went to temporary files */
    uint64_t rss_checks;      /* resident-set samples the passes' reports caused */
    uint64_t rss_trims;       /* times the guard dropped the mapped pages */
    uint64_t rss_seen;        /* highest resident set (bytes) such a sample read */
} srs_transform_report;

/*
 * Forward transform of geometry file `in` to `out`, each level lifted by
 * o->level_fn (classical lifting when NULL). SRS_E_KIND if `in` is not a geometry file; a non-finite
 * input coordinate is SRS_E_FORMAT naming level and record. rep may be NULL.
 */
int srs_transform_forward(srs_ctx *ctx, srs_file *in, srs_sink out, const srs_transform_opts *o,
                          srs_transform_report *rep);

/*
 * Inverse transform of wavelet file `in` to geometry `out` (o->scalar 4 or 8).
 * SRS_E_KIND if `in` is not a wavelet file; bad level params SRS_E_FORMAT.
 */
int srs_transform_inverse(srs_ctx *ctx, srs_file *in, srs_sink out, const srs_transform_opts *o,
                          srs_transform_report *rep);

/*
 * Called by srs_transform_walk after level j is reconstructed: coef holds the
 * level's coefficients c and detail the world detail vectors d, both in file
 * order (srs_level_new_count(m, j) records); fine = M^j (flat level j).
 * Non-zero stops the walk and is returned.
 */
typedef int (*srs_level_visit)(void *opaque, const srs_basemesh *m, unsigned j,
                               const double *coef, const double *detail, const double *fine);

/* Runs the inverse on wavelet file `in` without writing, calling fn per level
 * (coarse to fine). */
int srs_transform_walk(srs_ctx *ctx, srs_file *in, const srs_transform_opts *o,
                       srs_level_visit fn, void *opaque, srs_transform_report *rep);

#endif
