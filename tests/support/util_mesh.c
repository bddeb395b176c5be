/* util_mesh.c -- mesh files read, parsed and imported for the tests (util.h). */
#include "util.h"
#include "convert/import.h"
#include "io/meshio.h"

#include <stdlib.h>

int tu_parse_file(srs_ctx *ctx, const char *path, srs_flatmesh *m)
{
    size_t len;
    unsigned char *data = tu_read_file(path, &len);
    if (!data) return -1;
    int rc = srs_mesh_parse(ctx, data, len, srs_mesh_format_from_name(path), m);
    free(data);
    return rc;
}

int tu_import_file(srs_ctx *ctx, const char *path, tu_membuf *srm)
{
    srs_flatmesh fm;
    int rc = tu_parse_file(ctx, path, &fm);
    if (rc) return rc;
    srs_import_opts io = {0, 8, 0, 0, 0};
    rc = srs_import_flatmesh(ctx, &fm, &io, tu_membuf_sink(srm), NULL);
    srs_flatmesh_free(ctx, &fm);
    return rc;
}
