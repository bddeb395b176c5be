/* export.c -- M^j of a .srm as an OBJ/PLY/OFF stream, canonical or input order. */
#include "convert/convert.h"

#include <string.h>

enum { CHUNK = 4096 };

uint64_t srs_canonical_index(const srs_basemesh *m, unsigned j, srs_gp p)
{
    unsigned l = srs_gp_level(&p, j);
    if (l == 0) return srs_gp_id(m, j, p);
    return srs_level_vertex_count(m, l - 1) + srs_gp_file_index(m, j, p);
}

uint64_t srs_level_faces_next(const srs_basemesh *m, unsigned j, srs_face_iter *it,
                              uint32_t *tri, uint64_t cap)
{
    uint32_t n = 1u << j;
    uint64_t k = 0;
    while (k < cap && it->f < m->nf) {
        uint32_t f = it->f, v = it->v, w = it->w, u = n - v - w;
        srs_gp c[3];
        if (!it->down) {
            c[0] = (srs_gp){f, u, v, w};
            c[1] = (srs_gp){f, u - 1, v + 1, w};
            c[2] = (srs_gp){f, u - 1, v, w + 1};
        } else {
            c[0] = (srs_gp){f, u - 1, v + 1, w};
            c[1] = (srs_gp){f, u - 2, v + 1, w + 1};
            c[2] = (srs_gp){f, u - 1, v, w + 1};
        }
        for (int q = 0; q < 3; q++) tri[3 * k + q] = (uint32_t)srs_canonical_index(m, j, c[q]);
        k++;
        /* next triangle: the down one of this cell if it exists, else the next cell */
        if (!it->down && v + w + 2 <= n) {
            it->down = 1;
            continue;
        }
        it->down = 0;
        if (++it->w + it->v >= n) {
            it->w = 0;
            if (++it->v >= n) {
                it->v = 0;
                it->f++;
            }
        }
    }
    return k;
}

static int write_vertices_canonical(srs_file *f, unsigned j, srs_mesh_writer *mw, double *buf)
{
    for (unsigned l = 0; l <= j; l++) {
        uint64_t count = srs_level_new_count(srs_file_mesh(f), l);
        for (uint64_t at = 0; at < count; at += CHUNK) {
            uint64_t n = count - at < CHUNK ? count - at : CHUNK;
            int rc = srs_file_read(f, l, at, n, buf);
            if (!rc) rc = srs_mesh_writer_vertices(mw, buf, n);
            if (rc) return rc;
        }
    }
    return SRS_OK;
}

/* The faces of M^j, patch by patch; remap (may be NULL) renumbers vertices. */
static int write_faces(const srs_basemesh *m, unsigned j, const uint32_t *remap,
                       srs_mesh_writer *mw, uint32_t *tri)
{
    srs_face_iter it = {0, 0, 0, 0};
    uint64_t k;
    while ((k = srs_level_faces_next(m, j, &it, tri, CHUNK)) > 0) {
        if (remap)
            for (uint64_t q = 0; q < 3 * k; q++) tri[q] = remap[tri[q]];
        int rc = srs_mesh_writer_faces(mw, tri, k);
        if (rc) return rc;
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
    return srs_export_mesh_with(ctx, f, opts, 0, sink);
}

int srs_export_mesh_with(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, int ply_float64,
                         srs_sink sink)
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
    srs_mesh_write_opts wo = {opts->format, opts->binary, ply_float64};
    if (!rc) rc = srs_mesh_writer_open_opts(ctx, sink, &wo, nvj, nfj, &mw);
    if (!rc) rc = rank ? write_vertices_ranked(ctx, f, j, rank, nvj, mw)
                       : write_vertices_canonical(f, j, mw, buf);
    if (!rc) rc = write_faces(m, j, rank, mw, tri);
    if (!rc) rc = srs_mesh_writer_finish(mw);
    srs_mesh_writer_free(mw);
    srs_free(ctx, rank);
    srs_free(ctx, tri);
    srs_free(ctx, buf);
    return rc;
}
