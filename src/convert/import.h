/*
 * import.h -- a flat mesh (OBJ/PLY/OFF, any vertex order) to a .srm
 * container: parse -> recover the hierarchy -> write the levels in file
 * order. Internal; the CLI's import command is a thin wrapper.
 */
#ifndef SRS_IMPORT_H
#define SRS_IMPORT_H

#include "container/container.h"
#include "convert/locality.h"
#include "io/meshio.h"

typedef struct {
    unsigned max_levels;      /* keep at most this many finest levels; 0 = all */
    int scalar;               /* 4 or 8 bytes per coordinate in the .srm */
    int zstd_level;           /* 0 = uncompressed */
    uint32_t faces_per_block; /* 0 = automatic */
    int keep_orig_index;      /* store the input vertex order (for export) */
} srs_import_opts;

typedef struct {
    unsigned levels;
    uint32_t nv0, nf0;
    uint64_t vertices;
    char choice[160]; /* the hierarchy's note when several were valid */
    char why[512];    /* why the recovery stopped at M^0 (the check of the next
                         coarser level that failed, or the --levels cut):
                         for -v */
} srs_import_report;

/*
 * Writes the .srm of flat mesh `in` to sink.
 *  - The input may list vertices and faces in any order; the subdivision
 *    connectivity is recovered (hierarchy.h). A mesh without any level is
 *    SRS_E_NOT_SEMIREGULAR, its message saying what was found.
 *  - Memory: O(V) on top of the input (the importer holds the whole mesh).
 *  - rep may be NULL.
 */
int srs_import_flatmesh(srs_ctx *ctx, const srs_flatmesh *in, const srs_import_opts *opts,
                        srs_sink sink, srs_import_report *rep);
/* The same for a mesh read from format fmt: messages about an OBJ input
 * number its vertices (and faces) from 1, as the file does. A failed
 * recovery says what to do next: weld an unwelded mesh (a triangle soup,
 * or many coincident vertices) first; remesh a mesh without subdivision
 * connectivity, or use it as a base of `gen`. */
int srs_import_flatmesh_as(srs_ctx *ctx, const srs_flatmesh *in, srs_mesh_format fmt,
                           const srs_import_opts *opts, srs_sink sink, srs_import_report *rep);
/* The same for an input renumbered for locality (srs_mesh_localize): the
 * recovery takes its decisions by the input numbers lm keeps
 * (srs_hierarchy_recover_keyed), so the .srm is byte for byte the one
 * srs_import_flatmesh_as writes for the input itself, orig_index included.
 * Memory: that of srs_import_flatmesh_as plus 8 bytes per vertex. */
int srs_import_local(srs_ctx *ctx, const srs_local_mesh *lm, srs_mesh_format fmt,
                     const srs_import_opts *opts, srs_sink sink, srs_import_report *rep);

#endif
