/*
 * basemesh.h -- the half-edge structure of a triangle mesh (used for the base
 * mesh M^0, and by the importer for the flat input mesh), with validation.
 *
 * Conventions (every module relies on them):
 *  - Half-edge h = 3f + k of face f = (fv[3f], fv[3f+1], fv[3f+2]) goes from
 *    fv[3f+k] to fv[3f+(k+1)%3]. next(h) = 3f+(k+1)%3, prev(h) = 3f+(k+2)%3.
 *  - he_opp[h] is the opposite half-edge, SRS_NONE on a boundary edge.
 *  - Around a vertex, opp(prev(h)) is the next outgoing half-edge in
 *    counter-clockwise order (faces are counter-clockwise).
 *  - v_he[v] is an outgoing half-edge of v; for a boundary vertex it is the
 *    outgoing boundary half-edge (he_opp == SRS_NONE), so that a ccw sweep
 *    from it visits every face around v.
 *  - Edges are numbered in order of first appearance when scanning half-edges
 *    0, 1, 2, ...; edge_he[e] is that first (lowest) half-edge, its
 *    "canonical" half-edge, and its direction is the edge's canonical
 *    direction. The face of the canonical half-edge "owns" the edge.
 */
#ifndef SRS_BASEMESH_H
#define SRS_BASEMESH_H

#include "core/core.h"

typedef struct {
    uint32_t nv, nf, ne;
    double *pos;            /* nv*3 positions, may be NULL when not needed */
    uint32_t *fv;           /* nf*3 corner vertices */
    uint32_t *he_opp;       /* nf*3 */
    uint32_t *he_edge;      /* nf*3 edge id of each half-edge */
    uint32_t *edge_he;      /* ne canonical half-edge */
    uint32_t *v_he;         /* nv outgoing half-edge (boundary one if any) */
    uint32_t *valence;      /* nv raw neighbour count (as OpenMesh counts it) */
    uint8_t *v_boundary;    /* nv 1 if on the boundary */
    uint32_t *owned_prefix; /* nf+1 number of owned edges in faces [0, f) */
    uint32_t max_valence;
    uint32_t boundary_loops;
    uint32_t boundary_edges;
    int genus;              /* from Euler characteristic, per closed-up surface */
    uint32_t components;
} srs_basemesh;

static inline uint32_t srs_he_next(uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
static inline uint32_t srs_he_prev(uint32_t h) { return h % 3 == 0 ? h + 2 : h - 1; }
static inline uint32_t srs_he_face(uint32_t h) { return h / 3; }
static inline uint32_t srs_he_from(const srs_basemesh *m, uint32_t h) { return m->fv[h]; }
static inline uint32_t srs_he_to(const srs_basemesh *m, uint32_t h) { return m->fv[srs_he_next(h)]; }
static inline int srs_he_is_canonical(const srs_basemesh *m, uint32_t h)
{
    return m->edge_he[m->he_edge[h]] == h;
}

/*
 * Builds and validates the half-edge structure of an indexed triangle mesh.
 *  - fv: nf*3 vertex indices, copied. pos: nv*3 positions or NULL, copied.
 *  - Rejects, with SRS_E_TOPOLOGY and a message naming the element: an index
 *    >= nv, a face repeating a vertex, an edge used by more than two faces or
 *    twice in the same direction (flipped orientation), a non-manifold vertex
 *    (more than one fan), an unreferenced vertex, an interior vertex of
 *    valence < 3, nf == 0.
 *  - Zero-area faces are accepted.
 *  - On failure *out is left zeroed (nothing to free).
 */
int srs_basemesh_build(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv,
                       const double *pos, srs_basemesh *out);
/* The same; messages number vertices and faces from `first` (1 for a mesh
 * read from OBJ, so that they are the file's numbers). */
int srs_basemesh_build_numbered(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv,
                                const double *pos, uint32_t first, srs_basemesh *out);
void srs_basemesh_free(srs_ctx *ctx, srs_basemesh *m);

#endif
