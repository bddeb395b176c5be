/*
 * surfdist.h -- surface distance between two triangle meshes (DESIGN.md §5):
 * area-weighted sampling of each surface against the other through a BVH
 * (bvh.h), as the MESH tool (Aspert et al. 2002) does; symmetric RMS, mean
 * and Hausdorff distance and PSNR. Internal; not installed. The method and
 * its formulas: docs/spec/DISTANCE.md.
 */
#ifndef SRS_SURFDIST_H
#define SRS_SURFDIST_H

#include "io/meshio.h"

/* Default samples per surface: SRS_SURFDIST_SAMPLES_PER_VERTEX x its vertex
 * count, at least SRS_SURFDIST_SAMPLES_MIN; an explicit count is capped at
 * SRS_SURFDIST_SAMPLES_MAX. */
#define SRS_SURFDIST_SAMPLES_PER_VERTEX 10
#define SRS_SURFDIST_SAMPLES_MIN 10000
#define SRS_SURFDIST_SAMPLES_MAX 10000000000ull

typedef struct {
    uint64_t samples; /* target samples on each surface; 0 = default (above) */
    int threads;      /* worker threads; 0 = srs_ctx_threads(ctx). Results do not depend on it */
} srs_surfdist_opts;

typedef struct {
    /* one-sided: _ab = samples of A measured against B, _ba the reverse */
    double rms_ab, rms_ba, mean_ab, mean_ba, haus_ab, haus_ba;
    /* symmetric: the larger of the two one-sided values */
    double rms, mean, hausdorff;
    double diag;             /* bounding-box diagonal of A (all its vertices) */
    double psnr;             /* 20 log10(diag / rms) dB; +inf when rms == 0 */
    uint64_t samples_ab, samples_ba; /* area samples used on A and on B */
    double area_a, area_b;   /* surface areas */
    double haus_ab_at[3], haus_ba_at[3]; /* where each one-sided maximum was found */
    double zero_floor;       /* distances up to this count as 0 (srs_surfdist_zero_floor) */
} srs_surfdist_result;

/*
 * Distance between surfaces a and b (the reference for PSNR is a: its
 * bounding-box diagonal). opts may be NULL (defaults). Deterministic: the
 * same inputs and sample count give the same bits for any thread count.
 * Fails with SRS_E_ARG (no faces, an index out of range, more than 2^32-1
 * triangles, a surface of zero total area, a sample count above
 * SRS_SURFDIST_SAMPLES_MAX, non-finite coordinates) or SRS_E_NOMEM.
 * Memory: one BVH at a time (about 36 bytes per triangle of the target).
 */
int srs_mesh_distance(srs_ctx *ctx, const srs_flatmesh *a, const srs_flatmesh *b,
                      const srs_surfdist_opts *opts, srs_surfdist_result *res);

typedef struct srs_store_pool srs_store_pool;
/* The same (the same bits) with the BVH, its build's scratch and the vertex
 * table in stores of pool (core/store.h), in temporary files beyond its
 * budget; the passes report what they touch to ctx's resident-set guard.
 * pool NULL: srs_mesh_distance. Also SRS_E_IO (a temporary file). */
int srs_mesh_distance_pool(srs_ctx *ctx, srs_store_pool *pool, const srs_flatmesh *a, const srs_flatmesh *b,
                           const srs_surfdist_opts *opts, srs_surfdist_result *res);

/* ---- the sampling rule, exposed for tests and for other estimators ----- */

/* Lattice size k of a triangle of area `area` on a surface sampled at
 * `density` samples per unit area: k*k samples (0 for zero area). */
uint32_t srs_surfdist_lattice(double area, double density);

/* Sample i (0 <= i < k*k) of triangle (a, b, c) for lattice size k: the
 * centroid of the i-th of the k*k congruent sub-triangles of the regular
 * k-subdivision (upward ones first, row by row, then downward ones); each
 * represents area/k^2. */
void srs_surfdist_sample_point(const double a[3], const double b[3], const double c[3], uint32_t k,
                           uint64_t i, double p[3]);

/* Samples density (per unit area) used for a surface of total area `area`
 * sampled with `samples` target samples (0 = the default for nv vertices). */
double srs_surfdist_density(double area, uint64_t samples, uint64_t nv);

/* Rounding level of the distances between a and b: 2^-40 x the largest
 * coordinate magnitude of either mesh. A sample of one surface lying on the
 * other is computed at a distance of a few ulps, not 0; distances up to this
 * floor are counted as exactly 0, so identical surfaces give RMS 0 and an
 * infinite PSNR. */
double srs_surfdist_zero_floor(const srs_flatmesh *a, const srs_flatmesh *b);

/* Area of triangle t of m. */
double srs_surfdist_tri_area(const srs_flatmesh *m, uint64_t t);

#endif
