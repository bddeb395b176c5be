/*
 * import_ooc.h -- import within the memory budget: a parsed mesh (arrays in
 * stores of the operation's pool, io/meshio.h srs_mesh_parse_pool) is
 * imported in memory when its import fits the budget, else renumbered for
 * locality (locality.h) and imported with its big arrays spilled
 * (core/spillctx.h) and the decisions keyed by input numbers, which gives
 * the same .srm byte for byte. docs/spec/MESHIO.md, "Out of core".
 * Internal.
 */
#ifndef SRS_IMPORT_OOC_H
#define SRS_IMPORT_OOC_H

#include "convert/import.h"

/* What an import in memory needs per input vertex at most (parsed arrays,
 * adjacency, recovery, grid points, orig index), measured on shuffled
 * meshes: the budget decides by it. */
#define SRS_IMPORT_BYTES_PER_VERTEX 256

typedef struct {
    const srs_flatmesh *in; /* the parsed mesh (borrowed) */
    int local;              /* renumbered: lm holds the mesh */
    srs_local_mesh lm;
    srs_store_pool *pool;
    uint64_t temp_peak;     /* bytes in temporary files at most, for reports */
} srs_import_stage;

/*
 * Decides the path for `in` (parsed into *pos and *tri of pool) under
 * ctx->limits.mem_budget (ctx->testing.force_spill: always out of core) and,
 * out of core, renumbers it, freeing *pos and *tri. Errors of
 * srs_mesh_localize (SRS_E_NOMEM, SRS_E_IO).
 */
int srs_import_stage_begin(srs_ctx *ctx, srs_store_pool *pool, const srs_flatmesh *in, srs_store *pos,
                           srs_store *tri, srs_import_stage *st);
/* srs_import_flatmesh_as of the staged mesh, whichever path it took. */
int srs_import_stage_write(srs_ctx *ctx, srs_import_stage *st, srs_mesh_format fmt,
                           const srs_import_opts *opts, srs_sink sink, srs_import_report *rep);
void srs_import_stage_end(srs_ctx *ctx, srs_import_stage *st);

#endif
