/*
 * export.h -- M^j of a .srm container as a flat mesh: streamed to an
 * OBJ/PLY/OFF file (canonical or original vertex order), or in memory.
 * Internal; the CLI's export command is a thin wrapper.
 */
#ifndef SRS_EXPORT_H
#define SRS_EXPORT_H

#include "container/container.h"
#include "core/store.h"
#include "io/meshio.h"

typedef struct {
    unsigned level;            /* level of M^j to export (<= levels of the file) */
    srs_mesh_format format;    /* OBJ, PLY or OFF */
    int binary;                /* PLY only */
    int original_order;        /* vertices in the importer's input order */
    int shuffled;              /* vertices and faces in a pseudo-random order
                                  fixed by seed (inputs for testing importers) */
    uint64_t seed;
    int ply_float64;           /* PLY coordinates as float64 (every bit kept);
                                  0: float32, what PLY readers expect (meshio.h) */
} srs_export_opts;

/*
 * Writes M^level of a geometry container as a flat mesh.
 *  - Canonical order (the default, mesh/canonical.h): vertices in file order
 *    (base vertices, then the records of levels 1..level), streamed patch by
 *    patch in bounded memory; faces patch by patch, each small triangle
 *    counter-clockwise.
 *  - original_order: vertices sorted by their input index (the file's
 *    orig-index section; SRS_E_ARG without it, SRS_E_FORMAT if it is not a
 *    permutation, found before anything is written). Faces keep the
 *    canonical order.
 *  - shuffled: vertices and faces each in a pseudo-random order that only
 *    seed determines (a keyed permutation); excludes original_order.
 *  - Memory within ctx's budget for every order: the two reorderings go
 *    through rank-range buckets (reorder.h) and a 4-byte rank per vertex,
 *    in temporary files beyond the budget; the input's mapped pages are
 *    dropped as for a transform.
 */
int srs_export_mesh(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, srs_sink sink);

/*
 * M^level of a geometry container as a flat mesh in memory, in canonical
 * order (as srs_export_mesh writes it). *out owns its arrays
 * (srs_flatmesh_free). Memory: the flat mesh only (positions are read level
 * by level). SRS_E_KIND, SRS_E_ARG (no such level), SRS_E_LIMIT (more than
 * 32-bit indices), SRS_E_NOMEM, or the file's read errors.
 */
int srs_file_flatmesh(srs_ctx *ctx, srs_file *f, unsigned level, srs_flatmesh *out);
/* The same with the arrays in stores of pool (temporary files beyond its
 * budget): *out points into *pos and *tri, which the caller frees
 * (srs_store_free), not *out. On failure both stores are empty. */
int srs_file_flatmesh_pool(srs_ctx *ctx, srs_file *f, unsigned level, srs_store_pool *pool, srs_store *pos,
                           srs_store *tri, srs_flatmesh *out);

#endif
