/* export.c -- M^j of a .srm as an OBJ/PLY/OFF stream, canonical or input order. */
#include "convert/export.h"

#include "mesh/canonical.h"

#include <string.h>

enum { CHUNK = 4096 };

static int write_vertices_canonical(srs_file *f, unsigned j, srs_mesh_writer *mw, double *buf, srs_meter *pm)
{
    for (unsigned l = 0; l <= j; l++) {
        uint64_t count = srs_level_new_count(srs_file_mesh(f), l);
        for (uint64_t at = 0; at < count; at += CHUNK) {
            uint64_t n = count - at < CHUNK ? count - at : CHUNK;
            int rc = srs_file_read(f, l, at, n, buf);
            if (!rc) rc = srs_mesh_writer_vertices(mw, buf, n);
            if (rc) return rc;
            srs_meter_add(pm, n);
        }
    }
    return SRS_OK;
}

/* The faces of M^j, patch by patch; remap (may be NULL) renumbers vertices. */
static int write_faces(const srs_basemesh *m, unsigned j, const uint32_t *remap,
                       srs_mesh_writer *mw, uint32_t *tri, srs_meter *pm)
{
    srs_face_iter it = {0, 0, 0, 0};
    uint64_t k;
    while ((k = srs_level_faces_next(m, j, &it, tri, CHUNK)) > 0) {
        if (remap)
            for (uint64_t q = 0; q < 3 * k; q++) tri[q] = remap[tri[q]];
        int rc = srs_mesh_writer_faces(mw, tri, k);
        if (rc) return rc;
        srs_meter_add(pm, k);
    }
    return SRS_OK;
}

/* Original order: rank of each canonical vertex by its input index. */
static int original_ranks(srs_ctx *ctx, srs_file *f, uint64_t nvj, uint32_t **out)
{
    const srs_basemesh *m = srs_file_mesh(f);
    uint64_t nvN = srs_level_vertex_count(m, srs_file_desc(f)->levels);
    uint64_t *orig = srs_malloc(ctx, nvj * sizeof *orig);
    uint32_t *slot = srs_malloc(ctx, nvN * sizeof *slot);
    uint32_t *rank = srs_malloc(ctx, nvj * sizeof *rank);
    int rc = (!orig || !slot || !rank) ? SRS_E_NOMEM : srs_file_orig_index(f, 0, nvj, orig);
    if (!rc) {
        memset(slot, 0xff, nvN * sizeof *slot);
        for (uint64_t p = 0; p < nvj && !rc; p++) {
            if (orig[p] >= nvN || slot[orig[p]] != SRS_NONE) /* untrusted: must be a permutation */
                rc = srs_fail(ctx, SRS_E_FORMAT, "original-index section: entry %llu (%llu) is out of "
                              "range or repeated", (unsigned long long)p, (unsigned long long)orig[p]);
            else slot[orig[p]] = (uint32_t)p;
        }
    }
    if (!rc) {
        uint32_t r = 0;
        for (uint64_t o = 0; o < nvN; o++)
            if (slot[o] != SRS_NONE) rank[slot[o]] = r++;
    }
    srs_free(ctx, orig);
    srs_free(ctx, slot);
    if (rc) { srs_free(ctx, rank); return rc; }
    *out = rank;
    return SRS_OK;
}

static int write_vertices_ranked(srs_ctx *ctx, srs_file *f, unsigned j, const uint32_t *rank,
                                 uint64_t nvj, srs_mesh_writer *mw)
{
    double *all = srs_malloc(ctx, nvj * 3 * sizeof *all);
    if (!all) return SRS_E_NOMEM;
    int rc = SRS_OK;
    uint64_t at = 0;
    for (unsigned l = 0; l <= j && !rc; l++) {
        uint64_t count = srs_level_new_count(srs_file_mesh(f), l);
        double *tmp = srs_malloc(ctx, (count ? count : 1) * 3 * sizeof *tmp);
        if (!tmp) { rc = SRS_E_NOMEM; break; }
        rc = srs_file_read(f, l, 0, count, tmp);
        for (uint64_t r = 0; !rc && r < count; r++, at++)
            memcpy(all + 3 * (size_t)rank[at], tmp + 3 * r, 3 * sizeof(double));
        srs_free(ctx, tmp);
    }
    if (!rc) rc = srs_mesh_writer_vertices(mw, all, nvj);
    srs_free(ctx, all);
    return rc;
}

int srs_export_mesh(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, srs_sink sink)
{
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned j = opts->level;
    int rc = srs_file_require_kind(f, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    if (j > srs_file_desc(f)->levels)
        return srs_fail(ctx, SRS_E_ARG, "level %u requested but the file has %u levels", j,
                        srs_file_desc(f)->levels);
    if (opts->original_order && !srs_file_has_orig_index(f))
        return srs_fail(ctx, SRS_E_ARG,
                        "the file has no original vertex order (it was not made by import)");
    uint64_t nvj = srs_level_vertex_count(m, j);
    uint64_t nfj = (uint64_t)m->nf << (2 * j);
    if (nvj > UINT32_MAX)
        return srs_fail(ctx, SRS_E_LIMIT, "M^%u has %llu vertices; mesh formats take 32-bit indices",
                        j, (unsigned long long)nvj);
    srs_mesh_writer *mw = NULL;
    uint32_t *rank = NULL, *tri = NULL;
    double *buf = NULL;
    if (opts->original_order && (rc = original_ranks(ctx, f, nvj, &rank))) return rc;
    tri = srs_malloc(ctx, 3 * CHUNK * sizeof *tri);
    buf = srs_malloc(ctx, 3 * CHUNK * sizeof *buf);
    if (!tri || !buf) rc = SRS_E_NOMEM;
    srs_mesh_write_opts wo = {opts->format, opts->binary, opts->ply_float64};
    srs_meter pm; /* vertices and faces written */
    srs_meter_begin(&pm, ctx, "export elements", nvj + nfj);
    if (!rc) rc = srs_mesh_writer_open_opts(ctx, sink, &wo, nvj, nfj, &mw);
    if (!rc) rc = rank ? write_vertices_ranked(ctx, f, j, rank, nvj, mw)
                       : write_vertices_canonical(f, j, mw, buf, &pm);
    if (!rc) srs_meter_at(&pm, nvj);
    if (!rc) rc = write_faces(m, j, rank, mw, tri, &pm);
    if (!rc) rc = srs_mesh_writer_finish(mw);
    if (!rc) srs_meter_end(&pm);
    srs_mesh_writer_free(mw);
    srs_free(ctx, rank);
    srs_free(ctx, tri);
    srs_free(ctx, buf);
    return rc;
}

/* ---- in memory ------------------------------------------------------------ */

int srs_file_flatmesh(srs_ctx *ctx, srs_file *f, unsigned level, srs_flatmesh *out)
{
    memset(out, 0, sizeof *out);
    const srs_basemesh *m = srs_file_mesh(f);
    int rc = srs_file_require_kind(f, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    if (level > srs_file_desc(f)->levels)
        return srs_fail(ctx, SRS_E_ARG, "level %u requested but the file has %u levels", level,
                        srs_file_desc(f)->levels);
    uint64_t nv = srs_level_vertex_count(m, level), nf = (uint64_t)m->nf << (2 * level);
    if (nv > UINT32_MAX || nf > UINT32_MAX)
        return srs_fail(ctx, SRS_E_LIMIT, "M^%u has %llu vertices and %llu faces; 32-bit indices needed",
                        level, (unsigned long long)nv, (unsigned long long)nf);
    out->pos = srs_malloc(ctx, (size_t)nv * 3 * sizeof *out->pos);
    out->tri = srs_malloc(ctx, (size_t)nf * 3 * sizeof *out->tri);
    if (!out->pos || !out->tri) rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for M^%u (%llu faces)",
                                              level, (unsigned long long)nf);
    uint64_t at = 0;
    for (unsigned l = 0; !rc && l <= level; l++) { /* canonical order: base, then levels 1..j */
        uint64_t count = srs_level_new_count(m, l);
        rc = srs_file_read(f, l, 0, count, out->pos + 3 * at);
        at += count;
    }
    srs_face_iter it;
    memset(&it, 0, sizeof it);
    for (uint64_t k = 0, got; !rc && k < nf; k += got)
        if (!(got = srs_level_faces_next(m, level, &it, out->tri + 3 * k, nf - k)))
            rc = srs_fail(ctx, SRS_E_GENERIC, "M^%u: face iterator ended at %llu of %llu faces", level,
                          (unsigned long long)k, (unsigned long long)nf);
    if (rc) {
        srs_flatmesh_free(ctx, out);
        return rc;
    }
    out->nv = nv;
    out->nf = nf;
    return SRS_OK;
}
