/*
 * canonical.h -- the canonical vertex and face order of M^j, the order of a
 * flat mesh exported from a container: vertices as the file stores them
 * (base vertices, then the records of levels 1..j in file order, layout.h),
 * faces patch by patch, each small triangle counter-clockwise.
 */
#ifndef SRS_CANONICAL_H
#define SRS_CANONICAL_H

#include "mesh/layout.h"

/* An iterator over the faces of M^j: zero it, then call srs_level_faces_next
 * until it returns 0. */
typedef struct {
    uint32_t f, v, w;
    int down; /* next triangle of the current (v, w) cell: 0 up, 1 down */
} srs_face_iter;

/* Writes at most cap next triangles of M^j (3*cap vertex indices in the
 * canonical order); returns how many. */
uint64_t srs_level_faces_next(const srs_basemesh *m, unsigned j, srs_face_iter *it,
                              uint32_t *tri, uint64_t cap);

/* Index of grid point p of level j in the canonical vertex order of M^j. */
uint64_t srs_canonical_index(const srs_basemesh *m, unsigned j, srs_gp p);

#endif
