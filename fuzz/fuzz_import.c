/*
 * fuzz_import.c -- the import pipeline: sniff and parse any of OBJ/PLY/OFF,
 * recover the hierarchy, write the .srm to memory (srs_import_flatmesh). When
 * the import succeeds its output must be a valid container: it opens, passes
 * srs_file_verify, has the input's vertex count, and exporting its finest
 * level in the original vertex order gives back the input positions bit for
 * bit. The out-of-core path must agree: parsing into spilled stores gives
 * the same arrays (or the same error), and the mesh renumbered by external
 * sorts and imported keyed by input numbers gives the same code and, on
 * success, the same bytes. The options (compression, block size) follow
 * from the input size, so every input is replayed identically.
 */
#include "fuzz.h"
#include "convert/import.h"
#include "convert/export.h"
#include "util.h"

#include <string.h>

static void check_roundtrip(srs_ctx *ctx, const srs_flatmesh *in, const tu_membuf *out,
                            const srs_import_report *rep)
{
    int fd = fz_memfd(out->data, out->len);
    srs_file *f = NULL;
    FZ_ASSERT(srs_file_open_fd(ctx, fd, &f) == SRS_OK);
    close(fd);
    FZ_ASSERT(srs_file_verify(f) == SRS_OK);
    const srs_container_desc *d = srs_file_desc(f);
    FZ_ASSERT(d->levels == rep->levels && d->levels >= 1);
    FZ_ASSERT(srs_level_vertex_count(srs_file_mesh(f), d->levels) == in->nv);
    srs_export_opts eo = {.level = d->levels, .format = SRS_FMT_PLY, .binary = 1, .original_order = 1,
                          .ply_float64 = 1}; /* exact */
    tu_membuf ply = {NULL, 0, 0};
    FZ_ASSERT(srs_export_mesh(ctx, f, &eo, tu_membuf_sink(&ply)) == SRS_OK);
    srs_flatmesh back;
    FZ_ASSERT(fz_parse_checked(ctx, ply.data, ply.len, SRS_FMT_PLY, &back) == SRS_OK);
    FZ_ASSERT(back.nv == in->nv && back.nf == in->nf);
    FZ_ASSERT(memcmp(back.pos, in->pos, in->nv * 3 * sizeof(double)) == 0);
    srs_flatmesh_free(ctx, &back);
    tu_membuf_free(&ply);
    srs_file_close(f);
}

/* The out-of-core import of m (its stores all in temporary files) against
 * the in-memory one's code rc and output ref. */
static void check_out_of_core(srs_ctx *ctx, const uint8_t *data, size_t size, const srs_flatmesh *m,
                              const srs_import_opts *o, int rc, const tu_membuf *ref)
{
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    pool.force_file = 1;
    srs_store pos, tri;
    srs_flatmesh pm;
    FZ_ASSERT(srs_mesh_parse_pool(ctx, data, size, SRS_FMT_AUTO, &pool, &pos, &tri, &pm) == SRS_OK);
    FZ_ASSERT(pm.nv == m->nv && pm.nf == m->nf && pm.dropped == m->dropped);
    FZ_ASSERT(!memcmp(pm.pos, m->pos, m->nv * 24) && !memcmp(pm.tri, m->tri, m->nf * 12));
    srs_local_mesh lm;
    FZ_ASSERT(srs_mesh_localize(ctx, &pool, 0, &pm, &lm) == SRS_OK);
    srs_store_free(ctx, &pos);
    srs_store_free(ctx, &tri);
    tu_membuf out = {NULL, 0, 0};
    int rc2 = srs_import_local(ctx, &lm, SRS_FMT_AUTO, o, tu_membuf_sink(&out), NULL);
    FZ_ASSERT(rc2 == rc);
    if (rc == SRS_OK) FZ_ASSERT(out.len == ref->len && !memcmp(out.data, ref->data, out.len));
    tu_membuf_free(&out);
    srs_local_mesh_free(ctx, &lm);
    FZ_ASSERT(pool.file_bytes == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    srs_ctx *ctx = fz_ctx(1000000);
    srs_flatmesh m;
    if (fz_parse_checked(ctx, data, size, SRS_FMT_AUTO, &m) == SRS_OK) {
        srs_import_opts o = {0, 8, (size & 1) ? 1 : 0, (size & 2) ? 1 : 0, 1};
        srs_import_report rep;
        tu_membuf out = {NULL, 0, 0};
        int rc = srs_import_flatmesh(ctx, &m, &o, tu_membuf_sink(&out), &rep);
        if (rc == SRS_OK) check_roundtrip(ctx, &m, &out, &rep);
        else FZ_ASSERT(srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0]);
        if (rc != SRS_E_NOMEM) check_out_of_core(ctx, data, size, &m, &o, rc, &out);
        tu_membuf_free(&out);
    }
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
    return 0;
}
