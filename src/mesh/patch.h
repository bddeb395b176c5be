/*
 * patch.h -- navigation on the implicit mesh M^l of a semi-regular mesh:
 * neighbours of a grid point across base edges and around base vertices of
 * any valence, on closed and open meshes of any genus. No per-vertex tables:
 * everything is derived from the base mesh's half-edge structure.
 *
 * A vertex of M^l may be written as a grid point of several faces (points on
 * base edges belong to two faces, base vertices to all faces around them);
 * every function accepts any of these representations.
 */
#ifndef SRS_PATCH_H
#define SRS_PATCH_H

#include "mesh/layout.h"

/* A vertex of M^l: its flat id (layout.h) and one grid-point representation. */
typedef struct {
    uint64_t id;
    srs_gp gp;
} srs_vref;

/* One grid-point representation of flat id `id` of M^l: a base vertex as a
 * corner of the face of its v_he, an edge point in the face of the edge's
 * canonical half-edge. f = SRS_NONE if id >= srs_level_vertex_count. O(1). */
srs_gp srs_gp_of_id(const srs_basemesh *m, unsigned l, uint64_t id);

/* Returns the vertex reference (id and the given representation) of p. */
static inline srs_vref srs_vref_of(const srs_basemesh *m, unsigned l, srs_gp p)
{
    srs_vref r = {srs_gp_id(m, l, p), p};
    return r;
}

/*
 * The neighbours of vertex p in M^l, in counter-clockwise order.
 *  - Returns K, the raw valence (number of neighbours), or -1 if cap < K
 *    or p is not a grid point of level l (f >= nf or u + v + w != 2^l).
 *  - Interior vertex (*boundary = 0): (p, out[i], out[(i+1) % K]) are the K
 *    faces around p, each counter-clockwise. If start_id is the id of a
 *    neighbour, the ring is rotated so that out[0].id == start_id.
 *  - Boundary vertex (*boundary = 1): the fan is open; (p, out[i], out[i+1])
 *    for i < K-1 are the faces around p, and out[0], out[K-1] are p's two
 *    boundary neighbours. start_id is ignored.
 *  - Interior grid points have K = 6; points on an interior base edge 6; on a
 *    boundary base edge 4; base vertices their base valence (+ 0).
 */
int srs_ring(const srs_basemesh *m, unsigned l, srs_gp p, uint64_t start_id, srs_vref *out,
             unsigned cap, int *boundary);

/*
 * The apex of the face of M^l that contains the directed edge x -> y with
 * counter-clockwise orientation, i.e. the face (x, y, z). Returns 1 and sets
 * *z, or 0 if no face has that directed edge (x -> y runs along the boundary
 * with the mesh on its other side), or if x, y are not adjacent in M^l.
 */
int srs_apex(const srs_basemesh *m, unsigned l, srs_gp x, srs_gp y, srs_vref *z);

/* The representation of p in the lowest-numbered face that contains it
 * (p itself for an interior point). O(1) on edges, O(valence) at corners. */
srs_gp srs_gp_canonical(const srs_basemesh *m, unsigned l, srs_gp p);

#endif
