/*
 * bvh.h -- exact point-to-triangle distance and a bounding-volume hierarchy
 * over the triangles of an indexed mesh for nearest-triangle queries (the
 * spatial index of surfdist.c). Internal; not installed. See docs/spec/DISTANCE.md.
 */
#ifndef SRS_BVH_H
#define SRS_BVH_H

#include "core/core.h"

/*
 * Closest point q on triangle (a, b, c) to p, in double; returns |p - q|^2.
 * q may be NULL. The Voronoi regions of Ericson (Real-Time Collision
 * Detection, 5.1.5) pick a corner, an edge or the face; in the face region
 * the distance is taken to the plane through a with normal (b-a)x(c-a),
 * whose error grows as eps/sin(angle at a) rather than Ericson's
 * eps/sin^2. Triangles with sin(angle at a) <= 1e-8 (slivers, collinear or
 * coincident corners) are treated as their three edges (exact to within
 * half the sliver's width).
 */
double srs_closest_on_triangle(const double p[3], const double a[3], const double b[3],
                               const double c[3], double q[3]);

/* Closest point on segment [a, b] (a == b allowed); returns the squared distance. */
double srs_closest_on_segment(const double p[3], const double a[3], const double b[3],
                              double q[3]);

typedef struct srs_bvh srs_bvh;

/*
 * Builds a BVH over the nf triangles tri[3*nf] (indices < nv into pos[3*nv]).
 * Median split on the longest axis of the centroid bounds, leaves of at most
 * 4 triangles, nodes in one flat array (depth-first, left child next to its
 * parent), bounds stored as float rounded outwards so they always contain
 * their triangles. pos and tri are referenced, not copied: they must outlive
 * the BVH. Memory: 32 bytes per node (about nf/2 nodes) + 20 bytes per
 * triangle (index, bounding sphere); 32 bytes per triangle more during the
 * build (each triangle's centroid beside its index).
 * Fails with SRS_E_ARG when nf == 0, nf or nv exceed 32-bit indexing, or an
 * index is >= nv; SRS_E_NOMEM.
 */
int srs_bvh_build(srs_ctx *ctx, const double *pos, uint64_t nv, const uint32_t *tri,
                  uint64_t nf, srs_bvh **out);
void srs_bvh_free(srs_ctx *ctx, srs_bvh *b);

typedef struct srs_store_pool srs_store_pool;
/* The same BVH (the same queries give the same bits) with its arrays and the
 * build's scratch in stores of pool (core/store.h): in temporary files
 * beyond the pool's budget. pool NULL: srs_bvh_build. SRS_E_IO when a
 * temporary file cannot be made. */
int srs_bvh_build_pool(srs_ctx *ctx, srs_store_pool *pool, const double *pos, uint64_t nv,
                       const uint32_t *tri, uint64_t nf, srs_bvh **out);

/*
 * Squared distance from p to the nearest triangle; *face gets its index
 * (the lowest index among exact ties is not guaranteed, only the distance
 * is exact). hint is a triangle tried first (e.g. the previous query's
 * answer; SRS_NONE for none): it changes the speed, never the distance.
 * Thread-safe: any number of threads may query one BVH at once.
 */
double srs_bvh_nearest(const srs_bvh *b, const double p[3], uint32_t hint, uint32_t *face);

/* Samples per packet query. */
#define SRS_BVH_PACKET 16

/*
 * The nearest-triangle query for n <= SRS_BVH_PACKET points at once
 * (d2[i], face[i] as srs_bvh_nearest for p[i]): one traversal for the whole
 * packet, pruned by the distance between the node's box and the packet's
 * box. Same distances as n single queries; faster when the points are
 * close together (the samples of one triangle).
 */
void srs_bvh_nearest_packet(const srs_bvh *b, const double (*p)[3], unsigned n, uint32_t hint,
                            double *d2, uint32_t *face);

/* Nodes and depth, for statistics and tests. */
uint32_t srs_bvh_nodes(const srs_bvh *b);
unsigned srs_bvh_depth(const srs_bvh *b);

#endif
