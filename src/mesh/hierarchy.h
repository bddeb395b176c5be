/*
 * hierarchy.h -- recovering subdivision connectivity from a flat triangle
 * mesh: the deepest 1-to-4 hierarchy M^0 -> ... -> M^N whose finest level is
 * the input, given in any vertex and face order. See docs/spec/HIERARCHY.md.
 * Internal; not installed.
 */
#ifndef SRS_HIERARCHY_H
#define SRS_HIERARCHY_H

#include "mesh/layout.h"

#define SRS_HIERARCHY_WHY 512

typedef struct {
    unsigned levels;       /* N: the input is M^N */
    uint32_t nv0, nf0;     /* size of the base M^0 */
    uint32_t *base_fv;     /* nf0*3 base faces in base vertex numbers 0..nv0-1,
                              counter-clockwise like the input */
    uint32_t *base_vertex; /* nv0: input vertex index of each base vertex */
    srs_gp *vertex_gp;     /* nv (input order): one grid point of level N of
                              each input vertex, relative to base_fv[3f..3f+2]
                              (layout.h); any face for shared points */
    char choice[160];      /* "" unless several decompositions were valid:
                              which one was taken (docs/spec/HIERARCHY.md) */
    char why[SRS_HIERARCHY_WHY]; /* why the coarsening stopped at M^0: the
                              failing check of the next step, naming input
                              vertices or faces, or the max_levels cut; whole
                              sentences (never cut) */
} srs_hierarchy;

/*
 * Recovers the hierarchy of the flat mesh (nv vertices, nf faces tri[3*nf],
 * counter-clockwise, any order).
 *  - The input must be an oriented 2-manifold (srs_basemesh_build's rules);
 *    otherwise its error (SRS_E_TOPOLOGY, SRS_E_LIMIT) is returned.
 *  - max_levels > 0 keeps at most that many finest levels (the base is then
 *    M^(N - max_levels) of the deepest hierarchy); 0 keeps them all.
 *  - A mesh without subdivision connectivity is not an error here: SRS_OK
 *    with levels == 0, base == the input, and `why` saying which check of the
 *    first step failed. Callers that need levels >= 1 report `why`.
 *  - Every returned hierarchy is verified: subdividing the base `levels`
 *    times with the returned grid points reproduces the input faces exactly,
 *    orientation included.
 *  - On failure *out is zeroed (nothing to free); SRS_E_NOMEM when out of
 *    memory. Time O(V log V), memory a small multiple of the input.
 */
int srs_hierarchy_recover(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                          unsigned max_levels, srs_hierarchy *out);
/* The same; messages and `why` number input vertices and faces from
 * `first` (1 for a mesh read from OBJ: the file's numbers). */
int srs_hierarchy_recover_numbered(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                                   unsigned max_levels, uint32_t first, srs_hierarchy *out);
/*
 * The same on a renumbered copy of the input (convert/locality.h): vertex v
 * of this mesh is input vertex vkey[v], face f is input face fkey[f] with
 * its corners in the input's rotation (vkey a permutation of 0..nv-1, fkey
 * of 0..nf-1). Every decision is taken by input numbers -- base vertices by
 * increasing input number, base faces in the order of the input's faces,
 * each starting at its corner of lowest input number, seeds at the first
 * face in input order -- so the hierarchy is the one the input gives:
 * base_fv and choice equal, base_vertex[b] the vertex of this mesh that is
 * input vertex base_vertex[b] there, vertex_gp indexed by this mesh's
 * vertices (srs_gp_id equal). `why` names the same vertices when the same
 * check fails first (the traversal order may find another failure first).
 * Memory: 8 bytes per vertex more than srs_hierarchy_recover.
 */
int srs_hierarchy_recover_keyed(srs_ctx *ctx, uint64_t nv, uint64_t nf, const uint32_t *tri,
                                const uint32_t *vkey, const uint32_t *fkey, unsigned max_levels,
                                uint32_t first, srs_hierarchy *out);
void srs_hierarchy_free(srs_ctx *ctx, srs_hierarchy *h);

#endif
