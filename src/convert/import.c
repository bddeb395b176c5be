/* import.c -- flat mesh -> .srm: recover the hierarchy, write level sections. */
#include "convert/import.h"
#include "mesh/hierarchy.h"
#include "mesh/patchorder.h"
#include "core/residency.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Flat id of M^N -> input vertex, checked to be a bijection. */
static int invert_grid_points(srs_ctx *ctx, const srs_basemesh *base, unsigned levels,
                              const srs_hierarchy *h, uint64_t nv, uint32_t first,
                              const uint32_t *vin, uint32_t **out)
{
    uint64_t total = srs_level_vertex_count(base, levels);
    if (total != nv)
        return srs_fail(ctx, SRS_E_NOT_SEMIREGULAR,
                        "hierarchy has %llu vertices but the mesh %llu",
                        (unsigned long long)total, (unsigned long long)nv);
    uint32_t *inv = srs_malloc(ctx, nv * sizeof *inv);
    if (!inv) return SRS_E_NOMEM;
    memset(inv, 0xff, nv * sizeof *inv);
    for (uint64_t i = 0; i < nv; i++) {
        if (!(i % SRS_RSS_STRIDE)) srs_rss_touch(ctx, SRS_RSS_STRIDE * 32);
        uint64_t id = srs_gp_id(base, levels, h->vertex_gp[i]);
        if (id >= nv || inv[id] != SRS_NONE) {
            srs_free(ctx, inv);
            return srs_fail(ctx, SRS_E_NOT_SEMIREGULAR,
                            "vertex %llu maps to grid vertex %llu twice or out of range",
                            (unsigned long long)((vin ? vin[i] : i) + first),
                            (unsigned long long)id);
        }
        inv[id] = (uint32_t)i;
    }
    *out = inv;
    return SRS_OK;
}

/* Writes levels 1..N in file order; fills orig (file position -> input index). */
static int write_levels(srs_ctx *ctx, srs_writer *w, const srs_basemesh *base, unsigned levels,
                        const srs_flatmesh *in, const uint32_t *vin, const uint32_t *inv,
                        uint64_t *orig, srs_gp *pts, double *buf)
{
    uint64_t at = base->nv;
    srs_meter pm;
    srs_meter_begin(&pm, ctx, "import vertices", in->nv - base->nv);
    for (unsigned l = 1; l <= levels; l++) {
        int rc = srs_writer_level_begin(w, l);
        if (rc) return rc;
        unsigned sh = levels - l;
        for (uint32_t f = 0; f < base->nf; f++) {
            uint64_t n = srs_patch_level_points(base, l, f, pts);
            for (uint64_t r = 0; r < n; r++) {
                srs_gp p = {f, pts[r].u << sh, pts[r].v << sh, pts[r].w << sh};
                uint32_t src = inv[srs_gp_id(base, levels, p)];
                memcpy(buf + 3 * r, in->pos + 3 * (size_t)src, 3 * sizeof(double));
                orig[at++] = vin ? vin[src] : src;
            }
            if ((rc = srs_writer_put(w, buf, n))) return rc;
            srs_rss_touch(ctx, n * 64); /* inv, positions, orig: spilled out of core */
            srs_meter_add(&pm, n);
        }
        if ((rc = srs_writer_level_end(w))) return rc;
    }
    srs_meter_end(&pm);
    return SRS_OK;
}

static int cmp_pos(const void *a, const void *b)
{
    const double *p = *(const double *const *)a, *q = *(const double *const *)b;
    for (int k = 0; k < 3; k++)
        if (p[k] != q[k]) return p[k] < q[k] ? -1 : 1;
    return 0;
}

/*
 * An unwelded mesh (a triangle soup: every face with its own three
 * vertices, or many vertices at the position of another) has no
 * connectivity to recover, whatever check failed first; then the message
 * says so ("weld duplicate vertices first"). 0 if the mesh is not one, or
 * the check could not get its memory.
 */
static int unwelded(srs_ctx *ctx, const srs_flatmesh *in, char *what, size_t cap)
{
    if (in->nv == 3 * in->nf) {
        uint8_t *used = srs_calloc(ctx, in->nv, 1);
        int soup = used != NULL;
        for (uint64_t i = 0; soup && i < 3 * in->nf; i++) soup = !used[in->tri[i]]++;
        srs_free(ctx, used);
        srs_clear_error(ctx);
        if (soup) {
            snprintf(what, cap, "the mesh is an unwelded triangle soup (each of its %llu faces has its own "
                                "3 vertices)",
                     (unsigned long long)in->nf);
            return 1;
        }
    }
    if (!in->pos || in->nv < 2) return 0;
    const double **p = srs_malloc(ctx, in->nv * sizeof *p);
    if (!p) {
        srs_clear_error(ctx);
        return 0;
    }
    for (uint64_t i = 0; i < in->nv; i++) p[i] = in->pos + 3 * i;
    qsort(p, in->nv, sizeof *p, cmp_pos);
    uint64_t dup = 0;
    for (uint64_t i = 1; i < in->nv; i++) dup += cmp_pos(&p[i - 1], &p[i]) == 0;
    srs_free(ctx, p);
    /* a semi-regular mesh has no coincident vertices; a few can be a fold */
    if (dup < 3 || dup * 100 < in->nv) return 0;
    snprintf(what, cap, "%llu of the mesh's %llu vertices lie at the position of another vertex (an "
                        "unwelded mesh)",
             (unsigned long long)dup, (unsigned long long)in->nv);
    return 1;
}

/* The message of a failed recovery, with what to do next: weld an
 * unwelded mesh; remesh, or take as a base, a mesh without subdivision
 * connectivity. `reason` is the check that failed. */
static int recovery_failed(srs_ctx *ctx, const srs_flatmesh *in, int code, const char *reason)
{
    char what[160], r[sizeof ((srs_hierarchy *)0)->why];
    snprintf(r, sizeof r, "%s", reason);
    if (unwelded(ctx, in, what, sizeof what))
        return srs_fail(ctx, code, "%s: weld duplicate vertices first (%s)", what, r);
    if (code == SRS_E_NOT_SEMIREGULAR)
        return srs_fail(ctx, code,
                        "the mesh has no subdivision connectivity: remesh it with `srstream remesh`, "
                        "or use it as a base with `srstream gen --base FILE` (%s)",
                        r);
    return srs_fail(ctx, code, "%s", r);
}

int srs_import_flatmesh(srs_ctx *ctx, const srs_flatmesh *in, const srs_import_opts *opts,
                        srs_sink sink, srs_import_report *rep)
{
    return srs_import_flatmesh_as(ctx, in, SRS_FMT_AUTO, opts, sink, rep);
}

/* vin, fin: NULL, or the input numbers of in's vertices and faces (a
 * renumbered input, locality.h). */
static int import_mesh(srs_ctx *ctx, const srs_flatmesh *in, const uint32_t *vin, const uint32_t *fin,
                       srs_mesh_format fmt, const srs_import_opts *opts, srs_sink sink,
                       srs_import_report *rep)
{
    uint32_t first = fmt == SRS_FMT_OBJ;
    srs_hierarchy h;
    srs_basemesh base;
    srs_writer *w = NULL;
    uint32_t *inv = NULL;
    uint64_t *orig = NULL;
    srs_gp *pts = NULL;
    double *buf = NULL, *bpos = NULL;
    memset(&base, 0, sizeof base);
    int rc = vin ? srs_hierarchy_recover_keyed(ctx, in->nv, in->nf, in->tri, vin, fin, opts->max_levels,
                                               first, &h)
                 : srs_hierarchy_recover_numbered(ctx, in->nv, in->nf, in->tri, opts->max_levels, first, &h);
    if (rc == SRS_E_TOPOLOGY) return recovery_failed(ctx, in, rc, srs_ctx_message(ctx));
    if (rc) return rc;
    if (h.levels == 0) {
        rc = recovery_failed(ctx, in, SRS_E_NOT_SEMIREGULAR, h.why);
        goto done;
    }
    bpos = srs_malloc(ctx, (size_t)h.nv0 * 3 * sizeof *bpos);
    if (!bpos) { rc = SRS_E_NOMEM; goto done; }
    for (uint32_t b = 0; b < h.nv0; b++)
        memcpy(bpos + 3 * (size_t)b, in->pos + 3 * (size_t)h.base_vertex[b], 3 * sizeof(double));
    if ((rc = srs_basemesh_build(ctx, h.nv0, h.nf0, h.base_fv, bpos, &base))) goto done;
    if ((rc = invert_grid_points(ctx, &base, h.levels, &h, in->nv, first, vin, &inv))) goto done;

    uint64_t per_patch = srs_patch_level_count(&base, h.levels, 0);
    for (uint32_t f = 1; f < base.nf; f++) {
        uint64_t c = srs_patch_level_count(&base, h.levels, f);
        if (c > per_patch) per_patch = c;
    }
    pts = srs_malloc(ctx, per_patch * sizeof *pts);
    buf = srs_malloc(ctx, per_patch * 3 * sizeof *buf);
    orig = srs_malloc(ctx, in->nv * sizeof *orig);
    if (!pts || !buf || !orig) { rc = SRS_E_NOMEM; goto done; }
    for (uint32_t b = 0; b < base.nv; b++) orig[b] = vin ? vin[h.base_vertex[b]] : h.base_vertex[b];

    srs_container_desc desc = {SRS_KIND_GEOMETRY, opts->scalar, h.levels, opts->zstd_level,
                               opts->faces_per_block};
    if ((rc = srs_writer_open(ctx, sink, &desc, &base, &w))) goto done;
    if ((rc = srs_writer_meta(w, "producer", "srstream import " SRS_VERSION_STRING))) goto done;
    if (h.choice[0] && (rc = srs_writer_meta(w, "hierarchy", h.choice))) goto done;
    if ((rc = write_levels(ctx, w, &base, h.levels, in, vin, inv, orig, pts, buf))) goto done;
    if (opts->keep_orig_index && (rc = srs_writer_orig_index(w, orig, in->nv))) goto done;
    if ((rc = srs_writer_finish(w))) goto done;
    if (rep) {
        rep->levels = h.levels;
        rep->nv0 = h.nv0;
        rep->nf0 = h.nf0;
        rep->vertices = in->nv;
        memcpy(rep->choice, h.choice, sizeof rep->choice);
        memcpy(rep->why, h.why, sizeof rep->why);
    }
done:
    srs_writer_free(w);
    srs_free(ctx, pts);
    srs_free(ctx, buf);
    srs_free(ctx, orig);
    srs_free(ctx, inv);
    srs_free(ctx, bpos);
    srs_basemesh_free(ctx, &base);
    srs_hierarchy_free(ctx, &h);
    return rc;
}

int srs_import_flatmesh_as(srs_ctx *ctx, const srs_flatmesh *in, srs_mesh_format fmt,
                           const srs_import_opts *opts, srs_sink sink, srs_import_report *rep)
{
    return import_mesh(ctx, in, NULL, NULL, fmt, opts, sink, rep);
}

int srs_import_local(srs_ctx *ctx, const srs_local_mesh *lm, srs_mesh_format fmt,
                     const srs_import_opts *opts, srs_sink sink, srs_import_report *rep)
{
    return import_mesh(ctx, &lm->m, lm->vin.data, lm->fin.data, fmt, opts, sink, rep);
}
