/*
 * region.h -- which part of a .srz stream a region of space needs
 * (`decode --box`, docs/spec/CODER.md §8.5): the base faces a box selects,
 * their rings in the base mesh, and the coefficients the inverse
 * transform's stencils reach from them, level by level. Pure functions of
 * the base mesh and the trees; the decoder maps the coefficients to blocks.
 */
#ifndef SRS_REGION_H
#define SRS_REGION_H

#include "coder/zerotree.h"

/* Rings of base faces around the selection within which the coefficients
 * of level j (>= 1) can change a vertex of the selected patches:
 * ceil(SRS_REGION_REACH / 2^j), i.e. 6, 3, 2, then 1 (CODER.md §8.5
 * derives the bound: 5.5 / 2^(j-1) base edges, and a ring is at least one). */
#define SRS_REGION_REACH 11u
unsigned srs_region_rings(unsigned j);

/* sel[f] = 1 for each face of m whose base triangle, at the size of M^N
 * (m's positions, those of M^0 in a stream, times 2^-levels), has a
 * bounding box meeting the closed box [lo, hi]; else 0. Returns how many. */
uint32_t srs_region_select(const srs_basemesh *m, unsigned levels, const double lo[3], const double hi[3],
                           uint8_t *sel);

/* need[i] = 1 for every node i of t (the whole trees of m) whose
 * coefficient the selection's patches depend on: its point lies in the
 * closed patch of a face at most srs_region_rings(level) vertex rings away
 * from a selected face. SRS_E_NOMEM only. */
int srs_region_nodes(srs_ctx *ctx, const srs_basemesh *m, const srs_zt_tree *t, const uint8_t *sel,
                     uint8_t *need);

#endif
