/*
 * patchorder.h -- the grid points of one patch's records in a level section,
 * in file order (layout.h): first the odd points of the edges the face owns
 * (k = 0..2 where half-edge 3f+k is canonical, s = 1, 3, .., n-1 along the
 * canonical direction), then the odd interior points in row-major (v, w)
 * order. Producers (gen), exporters and transforms enumerate records with it
 * so that file order is defined in one place.
 *
 * Grid points are returned at level l (u + v + w = 2^l) in face f's own
 * coordinates. Level l >= 1 only: level 0 is the base vertex list, not a
 * per-patch section.
 */
#ifndef SRS_PATCHORDER_H
#define SRS_PATCHORDER_H

#include "mesh/layout.h"

/* An iterator over one patch's level-l records; O(1) state, no allocation. */
typedef struct {
    uint32_t f, n;
    uint8_t edge_k[3];   /* owned half-edges 3f+k, in k order */
    uint8_t n_edges, cur_edge;
    uint32_t s;          /* next canonical parameter on the current edge */
    uint32_t v, w;       /* next interior candidate (row v, column w) */
} srs_porder;

/* Starts the enumeration of face f's records in level section l >= 1. */
void srs_porder_init(srs_porder *it, const srs_basemesh *m, unsigned l, uint32_t f);

/* Writes up to cap next grid points to out; returns how many (0 at the end).
 * The total over all calls is srs_patch_level_count(m, l, f). */
size_t srs_porder_next(srs_porder *it, srs_gp *out, size_t cap);

/* All records of face f in level section l >= 1: out must hold
 * srs_patch_level_count(m, l, f) entries; returns that count. */
uint64_t srs_patch_level_points(const srs_basemesh *m, unsigned l, uint32_t f, srs_gp *out);

/* Grid point of face f at parameter s (0 < s < n) along the canonical
 * direction of its half-edge 3f+k, which must be canonical. */
static inline srs_gp srs_gp_on_edge(uint32_t f, uint32_t n, unsigned k, uint32_t s)
{
    srs_gp p = {f, 0, 0, 0};
    if (k == 0) { p.u = n - s; p.v = s; }
    else if (k == 1) { p.v = n - s; p.w = s; }
    else { p.w = n - s; p.u = s; }
    return p;
}

#endif
