/*
 * remesh.h -- any triangle mesh in, a semi-regular mesh out: a base mesh by
 * quadric simplification of the input, then N levels of 1-to-4 subdivision
 * whose new vertices are placed on the input surface and relaxed
 * tangentially. Internal; srs_remesh (srstream.h) and `srstream remesh`
 * are thin wrappers. Method, limits and figures: docs/spec/REMESH.md.
 */
#ifndef SRS_REMESH_H
#define SRS_REMESH_H

#include "container/container.h"
#include "io/meshio.h"
#include "mesh/basemesh.h"
#include "mesh/bvh.h"

#define SRS_REMESH_MAX_LEVELS 10

/* Without an explicit base size, a remesh is accepted when its Hausdorff
 * distance to the input (surfdist.h, the figure reported) is at most this
 * fraction of the input's bounding-box diagonal; else it is redone from a
 * base with 1.5 x the faces, at most SRS_REMESH_MAX_TRIES times. A part of
 * the input that the simplification folded away is far from every base
 * face, and no level brings it back. */
#define SRS_REMESH_MAX_GAP 0.0045
#define SRS_REMESH_MAX_TRIES 6
/* tries in all when the last ones were within the gap but folded (remesh.c) */
#define SRS_REMESH_MAX_FOLD_TRIES 9
/* No collapse (simplify.c) or flip (base.c) makes a base face with a
 * smallest angle under this, degrees, unless the faces it replaces had a
 * smaller one: needles in the base give needles at every level. */
#define SRS_REMESH_MIN_ANGLE 12.0

/* Working memory of a remesh, held at once (the input and its indexes
 * through the simplification, the placement and the distance; nothing is
 * streamed in this version), measured as peak RSS over the shared meshes
 * refined to 0.06-1 M faces (docs/spec/REMESH.md, "Scale"): per input
 * face (the parsed and the cleaned copy, normals, both BVHs, the
 * simplifier's quadrics, face lists and queue), per output face (positions,
 * triangles, the placement's and the distance's arrays) and a fixed part.
 * A budget (srs_limits.mem_budget, `--mem`) under the estimate is refused
 * before anything is allocated, with the size needed. */
#define SRS_REMESH_BYTES_PER_IN_FACE 640
#define SRS_REMESH_BYTES_PER_OUT_FACE 320
#define SRS_REMESH_BYTES_FIXED ((uint64_t)8 << 20)

/* The estimate for in_faces input faces remeshed to out_faces. */
uint64_t srs_remesh_need_bytes(uint64_t in_faces, uint64_t out_faces);

typedef struct {
    unsigned levels;      /* N >= 1 */
    uint64_t base_faces;  /* target base faces; 0 = 1 % of the input (at least 8) */
    double base_error;    /* > 0: simplify until this error (fraction of the
                             bounding-box diagonal) instead of a face count */
    double weld_eps;      /* vertices closer than this (absolute) are merged;
                             exact duplicates are always merged */
    unsigned relax_iters; /* tangential relaxation sweeps per level; 0 = default (4) */
    int no_relax;         /* skip the relaxation */
    int scalar;           /* 4 or 8 bytes per coordinate in the .srm */
    int zstd_level;
    int measure;          /* compute the surface distance to the input */
    int butterfly;        /* predict by the Butterfly rule, not at the parent edge's midpoint */
    int no_untangle;      /* tests only: place without untangling, so that the
                             refusal of a remesh with folds is reached cheaply */
} srs_remesh_opts;

typedef struct {
    uint64_t in_vertices, in_faces;    /* after welding and cleaning */
    uint64_t welded, dropped_faces;    /* merged vertices, degenerate faces removed */
    int genus;
    uint32_t boundary_loops, components;
    uint32_t base_vertices, base_faces;
    uint32_t base_flips;               /* edge flips made on the base */
    unsigned tries;                    /* remeshes made (see SRS_REMESH_MAX_GAP) */
    double gap;                        /* Hausdorff / diagonal of the accepted remesh (adaptive base only) */
    double base_min_angle;             /* smallest base triangle angle, degrees */
    uint32_t base_off_surface;         /* base faces 90 degrees or more off the input normal */
    unsigned levels;
    uint64_t out_vertices, out_faces;
    uint64_t ray_hits, ray_fallbacks;  /* placements along the normal / by closest point */
    uint64_t flipped_faces;            /* output faces > 90 degrees off the input normal */
    int butterfly;                     /* the prediction used: the requested one, or the
                                          other when the requested one left folds */
    unsigned relax;                    /* relaxation sweeps per level used (the requested
                                          number, or half of it, or 0, when that left folds) */
    int measured;
    double rms, hausdorff, diag, psnr; /* symmetric surface distance to the input */
} srs_remesh_info;

/* Writes the .srm remesh of `in` (not modified) to sink. rep may be NULL.
 * Errors: SRS_E_TOPOLOGY (non-manifold input, with the element), SRS_E_ARG
 * (bad options, empty or zero-area input), SRS_E_LIMIT, SRS_E_NOMEM, the
 * writer's. */
int srs_remesh_flatmesh(srs_ctx *ctx, const srs_flatmesh *in, const srs_remesh_opts *opts,
                        srs_sink sink, srs_remesh_info *rep);

/* ---- simplify.c: the base's simplification ----------------------------- */

/* Half-edge collapses of the cleaned input (a manifold) down to
 * target_faces, or, when max_error > 0, while the cost stays under
 * max_error (a fraction of the bounding-box diagonal); the cost of a
 * collapse is the squared distance of the input vertices it stands for to
 * its new faces (and of the new faces' centroids and edge midpoints to
 * the input, by bvh) plus the quadric error. Keeps the topology (link
 * condition, boundaries, components of at least 4 vertices), never turns a
 * face by more than about 75 degrees or makes a new one with an angle
 * under 12 degrees (unless the one it replaces had a smaller one). dst
 * (in->nf * 3) gets the faces, *nf_out their count, in input vertex ids. */
typedef struct srs_collapse_log srs_collapse_log;
int srs_remesh_simplify(srs_ctx *ctx, const srs_flatmesh *in, const srs_bvh *bvh, uint64_t target_faces,
                        double max_error, srs_collapse_log *log, uint32_t *dst, uint32_t *nf_out);

/* The collapses of a run to a face count, in order: the greedy order does
 * not depend on the target, so a base with more faces is the first
 * collapses of this run, replayed without costs (the adaptive base grows
 * by 1.5 x per try). Passed to srs_remesh_simplify (NULL: none); a run to
 * a smaller count, or to an error bound, is made anew and not recorded. */
struct srs_collapse_log {
    uint32_t *step;     /* 3 per collapse: removed vertex, kept vertex, faces left */
    uint32_t n, cap;
    uint64_t target;    /* the face count it was run to */
    int valid;
};
void srs_collapse_log_free(srs_ctx *ctx, srs_collapse_log *log);

/* ---- base.c: input cleaning and the base mesh ------------------------- */

/* The input as the base mesh sees it: closest faces, their unit normals,
 * and the unit area-weighted vertex normals. */
typedef struct {
    const srs_bvh *bvh;
    const double *fnormal;
    const double *vnormal;
} srs_surface_ref;

/* Welds vertices (exact duplicates, or within eps when eps > 0), removes
 * faces repeating a vertex and unreferenced vertices; *out owns new arrays.
 * The half-edge structure of the result is built into *topo (SRS_E_TOPOLOGY
 * when it is not an oriented 2-manifold). */
int srs_remesh_clean(srs_ctx *ctx, const srs_flatmesh *in, double eps, srs_flatmesh *out,
                     srs_basemesh *topo, uint64_t *welded, uint64_t *dropped);

/* Smallest angle of triangle (a, b, c), degrees (0 when degenerate). */
double srs_remesh_min_angle(const double *a, const double *b, const double *c);

/* A base mesh of the cleaned input (its vertices are input vertices: vmap
 * gives the input index of each) with the genus, boundary loops and
 * components of the input; edge flips remove needles. *vmap is allocated. */
int srs_remesh_base(srs_ctx *ctx, const srs_flatmesh *in, const srs_basemesh *topo, const srs_surface_ref *sref,
                    srs_collapse_log *log, uint64_t target_faces, double target_error, srs_basemesh *base,
                    uint32_t **vmap, srs_remesh_info *rep);

/* ---- raycast.c: nearest ray hit on the input --------------------------- */

typedef struct srs_raybvh srs_raybvh;
int srs_raybvh_build(srs_ctx *ctx, const double *pos, uint64_t nv, const uint32_t *tri,
                     uint64_t nf, srs_raybvh **out);
void srs_raybvh_free(srs_ctx *ctx, srs_raybvh *b);
/* Hit of the line o + t d (|t| <= tmax, both directions) with the smallest
 * |t| on a triangle whose normal points the same way as d (dot > 0); returns
 * 1 and the point / face, or 0. */
int srs_raybvh_hit(const srs_raybvh *b, const double o[3], const double d[3], double tmax,
                   double hit[3], uint32_t *face);

/* ---- place.c: levels on the surface ------------------------------------ */

typedef struct {
    const srs_flatmesh *in;
    const srs_basemesh *topo;  /* of in */
    const srs_bvh *bvh;        /* closest points on in */
    const srs_raybvh *ray;
    const double *fnormal;     /* in->nf unit face normals */
    const double *vnormal;     /* in->nv unit area-weighted vertex normals */
} srs_remesh_surface;

/* Positions of M^N in the flat level-N layout (layout.h), xyz of
 * srs_level_vertex_count(base, N) * 3 doubles; base vertex b is input
 * vertex vmap[b]. New vertices start from their parent edge's midpoint,
 * or from the Butterfly prediction on the previous level when butterfly is
 * set. Without fix_folds, folds stay (srs_remesh_opts.no_untangle). */
int srs_remesh_place(srs_ctx *ctx, const srs_remesh_surface *s, const srs_basemesh *base,
                     const uint32_t *vmap, unsigned levels, unsigned relax_iters, int butterfly, int fix_folds,
                     double *xyz, srs_remesh_info *rep);

/* Triangles of M^l in flat level-l ids, patch by patch (nf * 4^l * 3). */
void srs_remesh_level_tris(const srs_basemesh *base, unsigned l, uint32_t *tri);

/* Faces of (xyz, tri) whose normal is 90 degrees or more off the normal of
 * the input face closest to their centroid. */
uint64_t srs_remesh_count_flipped(const srs_remesh_surface *s, const double *xyz, const uint32_t *tri,
                                  uint64_t nf);

#endif
