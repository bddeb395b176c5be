/* remesh.c -- the remesh driver: clean the input, index it, simplify to a
 * base, place the levels, write the .srm, measure. */
#include "remesh/remesh.h"
#include "measure/surfdist.h"
#include "mesh/layout.h"
#include "mesh/patchorder.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Levels 1..N in file order from the flat level-N positions. */
static int write_levels(srs_ctx *ctx, srs_writer *w, const srs_basemesh *base, unsigned levels,
                        const double *xyz)
{
    uint64_t per_patch = 0;
    for (uint32_t f = 0; f < base->nf; f++) {
        uint64_t c = srs_patch_level_count(base, levels, f);
        if (c > per_patch) per_patch = c;
    }
    srs_gp *pts = srs_malloc(ctx, per_patch * sizeof *pts);
    double *buf = srs_malloc(ctx, per_patch * 3 * sizeof *buf);
    int rc = SRS_OK;
    if (!pts || !buf) { rc = SRS_E_NOMEM; goto done; }
    for (unsigned l = 1; l <= levels && !rc; l++) {
        if ((rc = srs_writer_level_begin(w, l))) break;
        unsigned sh = levels - l;
        for (uint32_t f = 0; f < base->nf && !rc; f++) {
            uint64_t n = srs_patch_level_points(base, l, f, pts);
            for (uint64_t r = 0; r < n; r++) {
                srs_gp p = {f, pts[r].u << sh, pts[r].v << sh, pts[r].w << sh};
                memcpy(buf + 3 * r, xyz + 3 * srs_gp_id(base, levels, p), 3 * sizeof(double));
            }
            rc = srs_writer_put(w, buf, n);
        }
        if (!rc) rc = srs_writer_level_end(w);
    }
done:
    srs_free(ctx, pts);
    srs_free(ctx, buf);
    return rc;
}

/* Unit face normals, and unit area-weighted vertex normals. */
static int face_normals(srs_ctx *ctx, const srs_flatmesh *m, double **out, double **vout)
{
    double *n = srs_malloc(ctx, (size_t)m->nf * 3 * sizeof *n);
    double *vn = srs_calloc(ctx, (size_t)m->nv * 3, sizeof *vn);
    if (!n || !vn) {
        srs_free(ctx, n);
        srs_free(ctx, vn);
        return SRS_E_NOMEM;
    }
    for (uint64_t t = 0; t < m->nf; t++) {
        const double *a = m->pos + 3 * (size_t)m->tri[3 * t], *b = m->pos + 3 * (size_t)m->tri[3 * t + 1],
                     *c = m->pos + 3 * (size_t)m->tri[3 * t + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double *o = n + 3 * t;
        o[0] = u[1] * v[2] - u[2] * v[1];
        o[1] = u[2] * v[0] - u[0] * v[2];
        o[2] = u[0] * v[1] - u[1] * v[0];
        for (int k = 0; k < 3; k++)
            for (int j = 0; j < 3; j++) vn[3 * (size_t)m->tri[3 * t + k] + j] += o[j];
        double l = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        if (l > 0) o[0] /= l, o[1] /= l, o[2] /= l;
    }
    for (uint64_t v = 0; v < m->nv; v++) {
        double *o = vn + 3 * v, l = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        if (l > 0) o[0] /= l, o[1] /= l, o[2] /= l;
    }
    *out = n;
    *vout = vn;
    return SRS_OK;
}

uint64_t srs_remesh_need_bytes(uint64_t in_faces, uint64_t out_faces)
{
    return SRS_REMESH_BYTES_FIXED + in_faces * SRS_REMESH_BYTES_PER_IN_FACE + out_faces * SRS_REMESH_BYTES_PER_OUT_FACE;
}

/* Refuses a remesh whose estimate exceeds the budget, naming both. */
static int check_budget(srs_ctx *ctx, uint64_t in_faces, uint64_t base_faces, unsigned levels)
{
    uint64_t out = base_faces << (2 * levels), need = srs_remesh_need_bytes(in_faces, out);
    if (need <= ctx->limits.mem_budget) return SRS_OK;
    return srs_fail(ctx, SRS_E_LIMIT,
                    "remesh of %llu faces to %llu (base %llu, %u levels) needs about %llu MiB of working memory, "
                    "over the budget of %llu MiB (--mem %lluM or more)",
                    (unsigned long long)in_faces, (unsigned long long)out, (unsigned long long)base_faces, levels,
                    (unsigned long long)((need + (1 << 20) - 1) >> 20),
                    (unsigned long long)(ctx->limits.mem_budget >> 20),
                    (unsigned long long)((need + (1 << 20) - 1) >> 20));
}

int srs_remesh_flatmesh(srs_ctx *ctx, const srs_flatmesh *in, const srs_remesh_opts *opts,
                        srs_sink sink, srs_remesh_info *rep)
{
    srs_remesh_info r;
    memset(&r, 0, sizeof r);
    if (!opts || opts->levels < 1 || opts->levels > SRS_REMESH_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_ARG, "levels must be 1..%d", SRS_REMESH_MAX_LEVELS);
    if (opts->levels > ctx->limits.max_levels)
        return srs_fail(ctx, SRS_E_LIMIT, "%u levels exceed the limit of %u", opts->levels,
                        (unsigned)ctx->limits.max_levels);
    if (opts->scalar != 4 && opts->scalar != 8) return srs_fail(ctx, SRS_E_ARG, "scalar must be 4 or 8 bytes");
    if (!(opts->base_error >= 0) || opts->base_error >= 1)
        return srs_fail(ctx, SRS_E_ARG, "base error must be in [0, 1)");
    {
        /* the start target as below, on the faces before cleaning (at least as many) */
        uint64_t t0 = opts->base_faces ? opts->base_faces : in->nf / 100;
        if (t0 < 8) t0 = 8;
        if (t0 > ctx->limits.max_base_faces) t0 = ctx->limits.max_base_faces;
        int rc0 = check_budget(ctx, in->nf, t0, opts->levels);
        if (rc0) return rc0;
    }
    srs_flatmesh cm, om;
    srs_basemesh topo, base;
    memset(&base, 0, sizeof base);
    memset(&om, 0, sizeof om);
    srs_bvh *bvh = NULL;
    srs_raybvh *ray = NULL;
    double *fn = NULL, *vn = NULL, *xyz = NULL, *keep_xyz = NULL;
    uint32_t *vmap = NULL, *tri = NULL;
    srs_writer *w = NULL;
    srs_collapse_log clog = {0};
    int rc = srs_remesh_clean(ctx, in, opts->weld_eps, &cm, &topo, &r.welded, &r.dropped_faces);
    if (rc) return rc;
    r.in_vertices = cm.nv;
    r.in_faces = cm.nf;
    r.genus = topo.genus;
    r.boundary_loops = topo.boundary_loops;
    r.components = topo.components;
    if ((rc = face_normals(ctx, &cm, &fn, &vn))) goto done;
    if ((rc = srs_bvh_build(ctx, cm.pos, cm.nv, cm.tri, cm.nf, &bvh))) goto done;
    if ((rc = srs_raybvh_build(ctx, cm.pos, cm.nv, cm.tri, cm.nf, &ray))) goto done;
    uint64_t target = opts->base_faces ? opts->base_faces : cm.nf / 100;
    if (target < 8) target = 8;
    if (target > ctx->limits.max_base_faces) target = ctx->limits.max_base_faces;
    int adaptive = !opts->base_faces && !(opts->base_error > 0);
    srs_surfdist_result dist, kept_dist;
    srs_remesh_info kept_rep;
    memset(&kept_rep, 0, sizeof kept_rep);
    memset(&kept_dist, 0, sizeof kept_dist);
    int have_dist = 0;
    srs_remesh_surface s = {&cm, &topo, bvh, ray, fn, vn};
    srs_surface_ref sref = {bvh, fn, vn};
    unsigned iters = opts->no_relax ? 0 : opts->relax_iters ? opts->relax_iters : 4;
    uint64_t nv = 0, nf = 0;
    for (unsigned attempt = 1;; attempt++) {
        /* tries past SRS_REMESH_MAX_TRIES (folds only) stay at the last step */
        srs_progress(ctx, "remesh tries", attempt <= SRS_REMESH_MAX_TRIES ? attempt - 1 : SRS_REMESH_MAX_TRIES - 1,
                     SRS_REMESH_MAX_TRIES);
        srs_basemesh_free(ctx, &base);
        srs_free(ctx, vmap);
        srs_free(ctx, xyz);
        srs_free(ctx, tri);
        vmap = NULL, tri = NULL, xyz = NULL;
        r.ray_hits = r.ray_fallbacks = 0;
        if ((rc = srs_remesh_base(ctx, &cm, &topo, &sref, &clog, target, opts->base_error, &base, &vmap, &r))) goto done;
        if (base.nf > ctx->limits.max_base_faces) {
            rc = srs_fail(ctx, SRS_E_LIMIT, "base mesh of %u faces exceeds the limit of %u", base.nf,
                          (unsigned)ctx->limits.max_base_faces);
            goto done;
        }
        /* a grown base: its output has to fit too */
        if ((rc = check_budget(ctx, in->nf, base.nf, opts->levels))) goto done;
        nv = srs_level_vertex_count(&base, opts->levels);
        nf = (uint64_t)base.nf << (2 * opts->levels);
        if (nv > ctx->limits.max_vertices || nv >= UINT32_MAX || nf > UINT32_MAX / 3) {
            rc = srs_fail(ctx, SRS_E_LIMIT, "%llu vertices at level %u exceed the limit",
                          (unsigned long long)nv, opts->levels);
            goto done;
        }
        xyz = srs_malloc(ctx, (size_t)nv * 3 * sizeof *xyz);
        tri = srs_malloc(ctx, (size_t)nf * 3 * sizeof *tri);
        if (!xyz || !tri) { rc = SRS_E_NOMEM; goto done; }
        srs_remesh_level_tris(&base, opts->levels, tri);
        /* Folds the untangling leaves depend on where the lines start and
         * how far the relaxation moved them: the requested prediction first,
         * then the other one, then both with half the relaxation sweeps,
         * then both without relaxation, on the same base; the first without
         * folds is taken. A base the Hausdorff rule rejects anyway gets no
         * variants; one that only folds is followed by larger ones, up to
         * SRS_REMESH_MAX_FOLD_TRIES in all. So is the Hausdorff distance
         * (when it is measured, on the base that is kept): a few vertices
         * that one variant leaves on the wrong side of a thin part, another
         * does not (at a 1 % base the variants' Hausdorff distances differ
         * by up to a factor of three, docs/spec/REMESH.md); so the first
         * without folds within SRS_REMESH_MAX_GAP is taken, else the one
         * without folds nearest the input. */
        int last = !adaptive || attempt >= SRS_REMESH_MAX_TRIES || base.nf >= cm.nf / 4, grow = 0;
        int gauge = adaptive || opts->measure, kept = 0;
        double kept_gap = 0;
        have_dist = 0;
        for (int variant = 0; variant < (iters >= 2 ? 6 : iters ? 4 : 2); variant++) {
            r.butterfly = variant & 1 ? !opts->butterfly : !!opts->butterfly;
            r.relax = variant >= 4 ? 0 : variant >= 2 ? (iters >= 2 ? iters / 2 : 0) : iters;
            r.ray_hits = r.ray_fallbacks = 0;
            if ((rc = srs_remesh_place(ctx, &s, &base, vmap, opts->levels, r.relax, r.butterfly, !opts->no_untangle, xyz,
                                        &r))) goto done;
            r.flipped_faces = srs_remesh_count_flipped(&s, xyz, tri, nf);
            if (gauge && ((adaptive && variant == 0) || !r.flipped_faces)) {
                om.nv = nv, om.nf = nf, om.pos = xyz, om.tri = tri;
                if ((rc = srs_mesh_distance(ctx, &cm, &om, NULL, &dist))) goto done;
                have_dist = 1;
                r.gap = dist.hausdorff / dist.diag;
                if (adaptive && variant == 0 && r.gap > SRS_REMESH_MAX_GAP && !last) { grow = 1; break; }
            }
            if (r.flipped_faces) continue;
            if (!gauge || r.gap <= SRS_REMESH_MAX_GAP) { kept = 0; break; }
            if (!kept || r.gap < kept_gap) {
                if (!keep_xyz && !(keep_xyz = srs_malloc(ctx, (size_t)nv * 3 * sizeof *keep_xyz))) {
                    rc = SRS_E_NOMEM;
                    goto done;
                }
                memcpy(keep_xyz, xyz, (size_t)nv * 3 * sizeof *xyz);
                kept = 1, kept_gap = r.gap, kept_rep = r, kept_dist = dist;
            }
        }
        if (kept && (r.flipped_faces || r.gap > kept_gap)) {
            /* none within the gap: the nearest without folds */
            memcpy(xyz, keep_xyz, (size_t)nv * 3 * sizeof *xyz);
            r.butterfly = kept_rep.butterfly, r.relax = kept_rep.relax;
            r.ray_hits = kept_rep.ray_hits, r.ray_fallbacks = kept_rep.ray_fallbacks;
            r.flipped_faces = 0, r.gap = kept_gap, dist = kept_dist;
        }
        srs_free(ctx, keep_xyz);
        keep_xyz = NULL;
        if (!adaptive) r.gap = 0; /* the report's gap is the adaptive rule's */
        if (adaptive && !last && r.gap > SRS_REMESH_MAX_GAP) grow = 1;
        if (adaptive && r.flipped_faces && attempt < SRS_REMESH_MAX_FOLD_TRIES && base.nf < cm.nf / 4) grow = 1;
        /* the untangling may have moved interior base vertices (on the input) */
        memcpy(base.pos, xyz, (size_t)base.nv * 3 * sizeof *xyz);
        r.tries = attempt;
        if (!grow) break;
        target = (uint64_t)base.nf + base.nf / 2;
    }
    srs_progress(ctx, "remesh tries", SRS_REMESH_MAX_TRIES, SRS_REMESH_MAX_TRIES); /* none more needed */
    r.base_vertices = base.nv;
    r.base_faces = base.nf;
    r.levels = opts->levels;
    r.out_vertices = nv;
    r.out_faces = nf;
    if (r.flipped_faces) {
        rc = srs_fail(ctx, SRS_E_TOPOLOGY,
                      "%llu face%s of the remesh fold over the input (normal 90 degrees or more off the input's) "
                      "with every variant: nothing written; try another --base-faces or --levels",
                      (unsigned long long)r.flipped_faces, r.flipped_faces == 1 ? "" : "s");
        goto done;
    }

    srs_container_desc desc = {SRS_KIND_GEOMETRY, opts->scalar, opts->levels, opts->zstd_level, 0};
    if ((rc = srs_writer_open(ctx, sink, &desc, &base, &w))) goto done;
    if ((rc = srs_writer_meta(w, "producer", "srstream remesh " SRS_VERSION_STRING))) goto done;
    char note[160];
    snprintf(note, sizeof note, "base %u faces by quadric simplification, %u levels, %s prediction, relax %u",
             base.nf, opts->levels, r.butterfly ? "butterfly" : "midpoint", r.relax);
    if ((rc = srs_writer_meta(w, "remesh", note))) goto done;
    if ((rc = write_levels(ctx, w, &base, opts->levels, xyz))) goto done;
    if ((rc = srs_writer_finish(w))) goto done;

    if (opts->measure) {
        /* float32 files hold rounded positions: measure what was written */
        if (opts->scalar == 4 || !have_dist) {
            if (opts->scalar == 4)
                for (uint64_t i = 0; i < nv * 3; i++) xyz[i] = (float)xyz[i];
            om.nv = nv, om.nf = nf, om.pos = xyz, om.tri = tri;
            if ((rc = srs_mesh_distance(ctx, &cm, &om, NULL, &dist))) goto done;
        }
        r.measured = 1;
        r.rms = dist.rms;
        r.hausdorff = dist.hausdorff;
        r.diag = dist.diag;
        r.psnr = dist.psnr;
    }
    if (rep) *rep = r;
done:
    srs_writer_free(w);
    srs_free(ctx, keep_xyz);
    srs_free(ctx, xyz);
    srs_free(ctx, tri);
    srs_free(ctx, vmap);
    srs_free(ctx, fn);
    srs_free(ctx, vn);
    srs_bvh_free(ctx, bvh);
    srs_raybvh_free(ctx, ray);
    srs_basemesh_free(ctx, &base);
    srs_basemesh_free(ctx, &topo);
    srs_collapse_log_free(ctx, &clog);
    srs_flatmesh_free(ctx, &cm);
    return rc;
}
