/*
 * gen.h -- deterministic semi-regular meshes: a base mesh (built-in or given)
 * refined N times, with a seeded, smooth multi-scale displacement, written to
 * a .srm container patch by patch. See docs/spec/GEN.md.
 *
 * Linear refinement (the default) defines the position of every grid point as
 * an analytic function of the point: the barycentric interpolation of its base
 * face's corners, mapped onto a smooth surface (sphere for the polyhedra, torus,
 * height field for the disk; given bases stay piecewise flat), then moved along
 * the surface normal by the displacement. A vertex keeps its position at every
 * level, shared edge points are bitwise identical from either face, and the
 * file is written with O(1) memory in the mesh size.
 *
 * Butterfly refinement subdivides the displaced base level by level with the
 * classical modified Butterfly (optionally adding seeded detail to the odd
 * vertices of each level); it holds two flat levels, O(mesh): in RAM within
 * the context's memory budget, beyond it in temporary files (store.h).
 */
#ifndef SRS_GEN_H
#define SRS_GEN_H

#include "mesh/basemesh.h"
#include "mesh/layout.h"

enum { SRS_REFINE_LINEAR = 0, SRS_REFINE_BUTTERFLY = 1 };

typedef struct {
    /* Built-in base: "tetrahedron", "octahedron", "icosahedron", "torus",
     * "disk", "bipyramid:K" (3 <= K <= 65536; "bipyramid10" = "bipyramid:10").
     * NULL: the mesh given by base_nv/base_nf/base_pos/base_tri (copied). */
    const char *base;
    uint32_t base_nv, base_nf;
    const double *base_pos;   /* base_nv*3 */
    const uint32_t *base_tri; /* base_nf*3, counter-clockwise */
    unsigned levels;          /* N >= 0 */
    int refine;               /* SRS_REFINE_LINEAR or SRS_REFINE_BUTTERFLY */
    int detail;               /* butterfly only: seeded detail on odd vertices of
                                 level j, scaled 2^-j (0 = exact subdivision) */
    uint64_t seed;
    double amplitude;         /* displacement bound, as a fraction of the base's
                                 bounding-box diagonal; 0 = none */
    unsigned octaves;         /* displacement octaves; 0 = default (8) */
    int scalar;               /* file records: 4 (float32) or 8 (float64) */
    int zstd_level;           /* 0 = uncompressed */
    uint32_t faces_per_block; /* 0 = the container's default */
} srs_gen_params;

/* Defaults: octahedron, 6 levels, linear, seed 1, amplitude 0.01, float64,
 * uncompressed. */
void srs_gen_defaults(srs_gen_params *p);

/* Space-separated list of the built-in base names, for help texts. */
const char *srs_gen_base_names(void);

typedef struct srs_gen srs_gen;

/*
 * Prepares a generator: builds and validates the base mesh (SRS_E_TOPOLOGY
 * with the offending element), checks levels and sizes against the context's
 * limits (SRS_E_LIMIT), an unknown base name or bad option is SRS_E_ARG.
 */
int srs_gen_create(srs_ctx *ctx, const srs_gen_params *p, srs_gen **out);
void srs_gen_free(srs_gen *g);

/* The base mesh; its positions are the level-0 positions (mapped, displaced). */
const srs_basemesh *srs_gen_mesh(const srs_gen *g);

/* Linear-refinement position of grid point p of level l (any representation
 * of a shared point gives bitwise the same result). In butterfly mode this is
 * still the analytic surface, which the mesh matches only at level 0. */
void srs_gen_point(const srs_gen *g, unsigned l, srs_gp p, double out[3]);

/* Fills xyz (srs_level_vertex_count(mesh, l) * 3 doubles) with the flat
 * layout (layout.h) of M^l, 0 <= l <= levels, in either refinement mode. */
int srs_gen_level(srs_gen *g, unsigned l, double *xyz);

/* Writes the whole .srm (levels 0..N) to sink, sequentially. */
int srs_gen_write_to(srs_gen *g, srs_sink sink);

/* srs_gen_create + srs_gen_write_to + srs_gen_free. */
int srs_gen_write(srs_ctx *ctx, const srs_gen_params *p, srs_sink sink);

#endif
