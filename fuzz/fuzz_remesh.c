/*
 * fuzz_remesh.c -- the remesher on any parsed OBJ/PLY/OFF mesh: it either
 * fails with a code and a message, or writes a container that opens,
 * passes srs_file_verify and has a base with the cleaned input's genus,
 * boundary loops and components. Inputs above 3000 faces are skipped (the
 * remesher is quadratic in nothing, but a fuzzing run needs many
 * executions per second); levels, relaxation and the weld distance follow
 * from the input size, so every input replays identically.
 */
#include "fuzz.h"
#include "remesh/remesh.h"
#include "util.h"

#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    srs_ctx *ctx = fz_ctx(1000000);
    srs_flatmesh m;
    if (fz_parse_checked(ctx, data, size, SRS_FMT_AUTO, &m) == SRS_OK && m.nf <= 3000) {
        srs_remesh_opts o;
        memset(&o, 0, sizeof o);
        o.levels = 1 + (unsigned)(size & 1);
        o.scalar = (size & 2) ? 4 : 8;
        o.no_relax = (size & 4) != 0;
        o.weld_eps = (size & 8) ? 1e-3 : 0;
        o.base_faces = 8 + (size & 0x70);
        o.measure = 0;
        srs_remesh_info r;
        tu_membuf out = {NULL, 0, 0};
        int rc = srs_remesh_flatmesh(ctx, &m, &o, tu_membuf_sink(&out), &r);
        if (rc == SRS_OK) {
            int fd = fz_memfd(out.data, out.len);
            srs_file *f = NULL;
            FZ_ASSERT(srs_file_open_fd(ctx, fd, &f) == SRS_OK);
            close(fd);
            FZ_ASSERT(srs_file_verify(f) == SRS_OK);
            const srs_basemesh *b = srs_file_mesh(f);
            FZ_ASSERT(srs_file_desc(f)->levels == o.levels);
            FZ_ASSERT(b->genus == r.genus && b->boundary_loops == r.boundary_loops &&
                      b->components == r.components);
            srs_file_close(f);
        } else {
            FZ_ASSERT(srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0]);
        }
        tu_membuf_free(&out);
    }
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
    return 0;
}
