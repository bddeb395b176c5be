/*
 * locality.h -- a flat mesh listed in any order, renumbered so that nearby
 * vertices have nearby numbers and faces come in the order of their
 * vertices, by external sorts (core/extsort.h) within a memory budget:
 * the step that lets an out-of-core pass read a shuffled mesh nearly
 * sequentially. Every decision keeps the input's numbers beside the new
 * ones, so that a later stage can take its decisions by input numbers
 * (docs/spec/MESHIO.md, "Out of core"). Internal.
 */
#ifndef SRS_LOCALITY_H
#define SRS_LOCALITY_H

#include "io/meshio.h"

typedef struct {
    srs_flatmesh m;       /* points into pos and tri */
    srs_store pos, tri;   /* nv*3 doubles, nf*3 uint32 in the new numbers */
    srs_store vin;        /* nv uint32: input vertex of each new vertex */
    srs_store fin;        /* nf uint32: input face of each new face */
} srs_local_mesh;

/*
 * The new order: vertices by the Morton code of their position quantised
 * to 21 bits per axis in the mesh's bounding box, equal codes by input
 * number; faces by their lowest new vertex number, equal ones by input
 * number, each keeping the input's corner rotation (so orientation and the
 * first corner are the input's). The output arrays are stores of pool; the
 * sorts use two buffers of sort_ram bytes each (also from pool) and
 * temporary files beyond them (disk: about 250 bytes per vertex at most,
 * all freed on return). When the map input vertex -> new vertex (4 bytes a
 * vertex) fits in at most 4 slices of 2 * sort_ram bytes, the faces are
 * renumbered through it, slice by slice, instead of by a sort-join: the
 * same arrays, a fraction of the work. in is read sequentially, once per
 * array (the corners once per slice).
 * in->tri entries must be < in->nv (what the parsers check). On failure
 * (SRS_E_NOMEM, SRS_E_IO) *out is empty.
 */
int srs_mesh_localize(srs_ctx *ctx, srs_store_pool *pool, size_t sort_ram, const srs_flatmesh *in,
                      srs_local_mesh *out);
/* Frees the stores of lm (NULL-safe; an empty one is a no-op). */
void srs_local_mesh_free(srs_ctx *ctx, srs_local_mesh *lm);

/* Interleaves the 21 low bits of x, y and z (x lowest). */
uint64_t srs_morton3(uint32_t x, uint32_t y, uint32_t z);

#endif
