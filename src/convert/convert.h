/*
 * convert.h -- between flat meshes (OBJ/PLY/OFF, any vertex order) and .srm
 * containers: the importer (parse -> recover hierarchy -> write levels in
 * file order) and the exporter (any level, canonical or original vertex
 * order). Internal; the CLI's import and export commands are thin wrappers.
 */
#ifndef SRS_CONVERT_H
#define SRS_CONVERT_H

#include "container/container.h"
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

typedef struct {
    unsigned level;            /* level of M^j to export (<= levels of the file) */
    srs_mesh_format format;    /* OBJ, PLY or OFF */
    int binary;                /* PLY only */
    int original_order;        /* vertices in the importer's input order */
} srs_export_opts;

/*
 * Writes M^level of a geometry container as a flat mesh.
 *  - Canonical order (the default): vertices in file order (base vertices,
 *    then the records of levels 1..level), streamed patch by patch in bounded
 *    memory; faces patch by patch, each small triangle counter-clockwise.
 *  - original_order: vertices sorted by their input index (the file's
 *    orig-index section; SRS_E_ARG without it); needs O(V) memory for the
 *    inverse permutation. Faces keep the canonical order.
 */
int srs_export_mesh(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, srs_sink sink);
/* The same; PLY coordinates are float64 (every bit kept) when ply_float64,
 * else float32 (srs_export_mesh: what PLY readers expect; meshio.h). */
int srs_export_mesh_with(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, int ply_float64,
                         srs_sink sink);

/*
 * The faces of M^j with vertex indices in canonical order (base vertices,
 * then the records of levels 1..j in file order), patch by patch, each small
 * triangle counter-clockwise. An iterator: zero it, then call until it
 * returns 0; each call writes at most cap triangles (3*cap indices).
 */
typedef struct {
    uint32_t f, v, w;
    int down; /* next triangle of the current (v, w) cell: 0 up, 1 down */
} srs_face_iter;
uint64_t srs_level_faces_next(const srs_basemesh *m, unsigned j, srs_face_iter *it,
                              uint32_t *tri, uint64_t cap);

/* Index of grid point p of level j in the canonical vertex order of M^j. */
uint64_t srs_canonical_index(const srs_basemesh *m, unsigned j, srs_gp p);

#endif
