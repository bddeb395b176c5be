/* base.c -- input cleaning (weld, degenerate faces, unreferenced vertices,
 * manifold check) and the base mesh: simplification (simplify.c),
 * topology check against the input, needle removal by edge flips. */
#include "remesh/remesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int64_t key[3];
    double x[3];
    uint32_t idx;
} weld_item;

static int cmp_weld(const void *pa, const void *pb)
{
    const weld_item *a = pa, *b = pb;
    for (int k = 0; k < 3; k++) {
        if (a->key[k] != b->key[k]) return a->key[k] < b->key[k] ? -1 : 1;
        if (a->x[k] != b->x[k]) return a->x[k] < b->x[k] ? -1 : 1;
    }
    return a->idx < b->idx ? -1 : a->idx > b->idx;
}

/* Equal keys (the same eps-cell, or with eps == 0 the same bits) merge
 * into the lowest input index, so the result does not depend on qsort's
 * order among equals. */
static int weld_map(srs_ctx *ctx, const srs_flatmesh *in, double eps, uint32_t *map,
                    uint64_t *welded)
{
    weld_item *it = srs_malloc(ctx, in->nv * sizeof *it);
    if (!it) return SRS_E_NOMEM;
    for (uint64_t i = 0; i < in->nv; i++) {
        for (int k = 0; k < 3; k++) {
            double x = in->pos[3 * i + k];
            if (!isfinite(x)) {
                srs_free(ctx, it);
                return srs_fail(ctx, SRS_E_ARG, "input: vertex %llu has a non-finite coordinate",
                                (unsigned long long)i);
            }
            it[i].x[k] = eps > 0 ? 0 : x;
            double c = eps > 0 ? floor(x / eps) : 0;
            it[i].key[k] = c > 9e18 ? INT64_MAX : c < -9e18 ? INT64_MIN : (int64_t)c;
        }
        it[i].idx = (uint32_t)i;
    }
    qsort(it, in->nv, sizeof *it, cmp_weld);
    uint64_t merged = 0;
    for (uint64_t i = 0; i < in->nv;) {
        uint64_t j = i + 1;
        while (j < in->nv && !memcmp(it[j].key, it[i].key, sizeof it[i].key) &&
               !memcmp(it[j].x, it[i].x, sizeof it[i].x))
            j++;
        for (uint64_t k = i; k < j; k++) map[it[k].idx] = it[i].idx;
        merged += j - i - 1;
        i = j;
    }
    srs_free(ctx, it);
    *welded = merged;
    return SRS_OK;
}

int srs_remesh_clean(srs_ctx *ctx, const srs_flatmesh *in, double eps, srs_flatmesh *out,
                     srs_basemesh *topo, uint64_t *welded, uint64_t *dropped)
{
    memset(out, 0, sizeof *out);
    memset(topo, 0, sizeof *topo);
    if (in->nf == 0 || in->nv == 0) return srs_fail(ctx, SRS_E_ARG, "input: no faces");
    if (in->nv >= UINT32_MAX || in->nf > UINT32_MAX / 4)
        return srs_fail(ctx, SRS_E_LIMIT, "input: too many vertices or faces for 32-bit indices");
    if (!(eps >= 0) || !isfinite(eps)) return srs_fail(ctx, SRS_E_ARG, "weld distance must be >= 0");
    uint32_t *map = srs_malloc(ctx, in->nv * sizeof *map);
    uint32_t *newid = srs_malloc(ctx, in->nv * sizeof *newid);
    uint32_t *tri = srs_malloc(ctx, in->nf * 3 * sizeof *tri);
    int rc = SRS_OK;
    if (!map || !newid || !tri) { rc = SRS_E_NOMEM; goto fail; }
    for (uint64_t i = 0; i < in->nf * 3; i++)
        if (in->tri[i] >= in->nv) {
            rc = srs_fail(ctx, SRS_E_ARG, "input: face %llu has a vertex index out of range",
                          (unsigned long long)(i / 3));
            goto fail;
        }
    if ((rc = weld_map(ctx, in, eps, map, welded))) goto fail;
    uint64_t nf = 0;
    for (uint64_t f = 0; f < in->nf; f++) {
        uint32_t a = map[in->tri[3 * f]], b = map[in->tri[3 * f + 1]], c = map[in->tri[3 * f + 2]];
        if (a == b || b == c || c == a) continue;
        tri[3 * nf] = a, tri[3 * nf + 1] = b, tri[3 * nf + 2] = c;
        nf++;
    }
    *dropped = in->nf - nf;
    if (nf == 0) { rc = srs_fail(ctx, SRS_E_ARG, "input: every face is degenerate"); goto fail; }
    memset(newid, 0xff, in->nv * sizeof *newid);
    uint32_t nv = 0;
    for (uint64_t i = 0; i < nf * 3; i++)
        if (newid[tri[i]] == SRS_NONE) newid[tri[i]] = nv++;
    out->pos = srs_malloc(ctx, (size_t)nv * 3 * sizeof *out->pos);
    if (!out->pos) { rc = SRS_E_NOMEM; goto fail; }
    for (uint64_t v = 0; v < in->nv; v++)
        if (newid[v] != SRS_NONE) memcpy(out->pos + 3 * (size_t)newid[v], in->pos + 3 * v, 3 * sizeof(double));
    for (uint64_t i = 0; i < nf * 3; i++) tri[i] = newid[tri[i]];
    out->nv = nv;
    out->nf = nf;
    out->tri = tri;
    tri = NULL;
    rc = srs_basemesh_build(ctx, nv, (uint32_t)nf, out->tri, NULL, topo);
    if (rc) {
        char msg[sizeof ctx->msg];
        memcpy(msg, ctx->msg, sizeof msg);
        srs_fail(ctx, rc, "input is not an oriented 2-manifold after welding: %s", msg);
        goto fail;
    }
    srs_free(ctx, map);
    srs_free(ctx, newid);
    return SRS_OK;
fail:
    srs_free(ctx, map);
    srs_free(ctx, newid);
    srs_free(ctx, tri);
    srs_flatmesh_free(ctx, out);
    memset(out, 0, sizeof *out);
    return rc;
}

/* ---- geometry ---------------------------------------------------------- */

static void sub3(const double *a, const double *b, double *o)
{
    o[0] = a[0] - b[0], o[1] = a[1] - b[1], o[2] = a[2] - b[2];
}
static void cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

double srs_remesh_min_angle(const double *a, const double *b, const double *c)
{
    const double *p[3] = {a, b, c};
    double m = 180;
    for (int k = 0; k < 3; k++) {
        double u[3], v[3], w[3];
        sub3(p[(k + 1) % 3], p[k], u);
        sub3(p[(k + 2) % 3], p[k], v);
        cross3(u, v, w);
        double s = sqrt(dot3(w, w)), d = dot3(u, v);
        double ang = (s == 0 && d == 0) ? 0 : atan2(s, d) * (180 / M_PI);
        if (ang < m) m = ang;
    }
    return m;
}

static void tri_normal(const double *a, const double *b, const double *c, double *n)
{
    double u[3], v[3];
    sub3(b, a, u);
    sub3(c, a, v);
    cross3(u, v, n);
    double l = sqrt(dot3(n, n));
    if (l > 0) n[0] /= l, n[1] /= l, n[2] /= l;
}

/* ---- base topology check ---------------------------------------------- */

/* Every base boundary half-edge a -> b must follow the input boundary
 * from a to b without meeting another base vertex. */
static int boundary_paths_ok(const srs_basemesh *base, const uint32_t *vmap, const srs_basemesh *topo,
                             const uint8_t *is_base)
{
    for (uint32_t h = 0; h < 3 * base->nf; h++) {
        if (base->he_opp[h] != SRS_NONE) continue;
        uint32_t a = vmap[base->fv[h]], b = vmap[base->fv[srs_he_next(h)]];
        if (!topo->v_boundary[a] || !topo->v_boundary[b]) return 0;
        uint32_t v = a;
        for (uint32_t steps = 0;; steps++) {
            if (steps > topo->boundary_edges) return 0;
            v = topo->fv[srs_he_next(topo->v_he[v])];
            if (v == b) break;
            if (is_base[v]) return 0;
        }
    }
    return 1;
}

/* ---- needle removal ---------------------------------------------------- */

/* One pass of flips on the base faces fv (nv vertices, positions pos): an
 * interior edge is flipped when it raises the smaller of the two
 * triangles' smallest angles, the two faces are nearly coplanar (the flip
 * must not change the shape much) and the new edge does not exist yet; or
 * when it turns fewer faces against the input, if its smallest angle is
 * at least the smaller of SRS_REMESH_MIN_ANGLE and the one it removes.
 * Returns the number of flips, or -1 out of memory. */
/* Is base triangle (a, b, c) (indices into pos) turned against the input?
 * Its normal must be within 90 degrees of the input normal at the closest
 * input points of its centroid and of three points near its corners, and
 * of the input's vertex normal (vn) at each corner: the children at a
 * corner converge to the projection of the face onto the tangent plane
 * there, so a face turned against the corner's normal gives an upside-down
 * corner face at every level. With vn NULL only the centroid is checked
 * (the rule the output is held to). */
static int off_surface(const srs_surface_ref *s, const double *pos, const double *vn, uint32_t ia, uint32_t ib,
                       uint32_t ic)
{
    const double *a = pos + 3 * (size_t)ia, *b = pos + 3 * (size_t)ib, *c = pos + 3 * (size_t)ic;
    double n[3];
    tri_normal(a, b, c, n);
    if (vn && (dot3(n, vn + 3 * (size_t)ia) <= 0 || dot3(n, vn + 3 * (size_t)ib) <= 0 || dot3(n, vn + 3 * (size_t)ic) <= 0))
        return 1;
    static const double wt[4][3] = {{1. / 3, 1. / 3, 1. / 3}, {0.8, 0.1, 0.1}, {0.1, 0.8, 0.1}, {0.1, 0.1, 0.8}};
    for (int q = 0; q < (vn ? 4 : 1); q++) {
        double g[3];
        for (int k = 0; k < 3; k++) g[k] = wt[q][0] * a[k] + wt[q][1] * b[k] + wt[q][2] * c[k];
        uint32_t face;
        srs_bvh_nearest(s->bvh, g, SRS_NONE, &face);
        if (dot3(n, s->fnormal + 3 * (size_t)face) <= 0) return 1;
    }
    return 0;
}

/* Base faces breaking the output's rule (off_surface at the centroid
 * only, vn NULL), for the report. */
static uint32_t count_off_surface(const srs_surface_ref *s, uint32_t nf, const uint32_t *fv, const double *pos)
{
    uint32_t bad = 0;
    for (uint32_t f = 0; f < nf; f++) bad += (uint32_t)off_surface(s, pos, NULL, fv[3 * f], fv[3 * f + 1], fv[3 * f + 2]);
    return bad;
}

static int flip_pass(srs_ctx *ctx, const srs_surface_ref *s, uint32_t nv, uint32_t nf, uint32_t *fv,
                     const double *pos, const double *vn, double *worst)
{
    srs_basemesh m;
    if (srs_basemesh_build(ctx, nv, nf, fv, NULL, &m)) return -2;
    uint8_t *touched = srs_calloc(ctx, nf, 1);
    uint32_t *val = srs_malloc(ctx, (size_t)nv * sizeof *val);
    uint32_t *made = srs_malloc(ctx, (size_t)nf * 2 * sizeof *made);
    int flips = 0;
    if (!touched || !val || !made) { flips = -1; goto done; }
    memcpy(val, m.valence, (size_t)nv * sizeof *val);
    uint32_t nmade = 0;
    *worst = 180;
    for (uint32_t f = 0; f < nf; f++) {
        double a = srs_remesh_min_angle(pos + 3 * (size_t)fv[3 * f], pos + 3 * (size_t)fv[3 * f + 1], pos + 3 * (size_t)fv[3 * f + 2]);
        if (a < *worst) *worst = a;
    }
    for (uint32_t e = 0; e < m.ne; e++) {
        uint32_t h = m.edge_he[e], o = m.he_opp[h];
        if (o == SRS_NONE) continue;
        uint32_t f1 = h / 3, f2 = o / 3;
        if (touched[f1] || touched[f2]) continue;
        uint32_t a = fv[h], b = fv[srs_he_next(h)], c = fv[srs_he_prev(h)], d = fv[srs_he_prev(o)];
        if (c == d || val[a] <= 3 || val[b] <= 3) continue;
        const double *pa = pos + 3 * (size_t)a, *pb = pos + 3 * (size_t)b;
        const double *pc = pos + 3 * (size_t)c, *pd = pos + 3 * (size_t)d;
        /* a face turned against the input is subdivided into a whole
         * patch turned against it: flips that reduce their number come
         * first, and no flip may add one */
        int bad_old = off_surface(s, pos, vn, a, b, c) + off_surface(s, pos, vn, b, a, d);
        int bad_new = off_surface(s, pos, vn, c, d, b) + off_surface(s, pos, vn, d, c, a);
        if (bad_new > bad_old) continue;
        double old = fmin(srs_remesh_min_angle(pa, pb, pc), srs_remesh_min_angle(pb, pa, pd));
        double nw = fmin(srs_remesh_min_angle(pc, pd, pb), srs_remesh_min_angle(pd, pc, pa));
        /* nor a needle the simplifier would not make: a flip that turns a
         * face back made 3.8 degrees on bunny-7k's 1 % base */
        if (nw < fmin(old, SRS_REMESH_MIN_ANGLE)) continue;
        if (bad_new == bad_old) {
            if (old >= 25) continue;
            if (nw <= old + 1e-6) continue;
            double n1[3], n2[3], n3[3], n4[3];
            tri_normal(pa, pb, pc, n1);
            tri_normal(pb, pa, pd, n2);
            tri_normal(pc, pd, pb, n3);
            tri_normal(pd, pc, pa, n4);
            /* coplanar enough, and the new faces face the old way */
            if (dot3(n1, n2) < cos(40 * M_PI / 180) && old > 2) continue;
            if (dot3(n3, n1) <= 0.2 || dot3(n3, n2) <= 0.2 || dot3(n4, n1) <= 0.2 || dot3(n4, n2) <= 0.2) continue;
        }
        /* the edge c-d must not exist, in the mesh as it was at the start
         * of the pass (m) or among the edges made since */
        int exists = 0;
        uint32_t start = m.v_he[c], g = start;
        do {
            if (m.fv[srs_he_next(g)] == d) { exists = 1; break; }
            uint32_t p = m.he_opp[srs_he_prev(g)];
            if (p == SRS_NONE) break;
            g = p;
        } while (g != start);
        for (uint32_t k = 0; !exists && k < nmade; k++)
            if ((made[2 * k] == c && made[2 * k + 1] == d) || (made[2 * k] == d && made[2 * k + 1] == c)) exists = 1;
        if (!exists && m.v_boundary[c]) {
            /* the incoming boundary edge of c is not an outgoing one */
            for (uint32_t hh = 0; hh < 3 * nf; hh++)
                if (m.fv[hh] == d && m.fv[srs_he_next(hh)] == c) { exists = 1; break; }
        }
        if (exists) continue;
        fv[3 * f1] = c, fv[3 * f1 + 1] = d, fv[3 * f1 + 2] = b;
        fv[3 * f2] = d, fv[3 * f2 + 1] = c, fv[3 * f2 + 2] = a;
        touched[f1] = touched[f2] = 1;
        val[a]--, val[b]--, val[c]++, val[d]++;
        made[2 * nmade] = c, made[2 * nmade + 1] = d;
        nmade++;
        flips++;
    }
done:
    srs_free(ctx, touched);
    srs_free(ctx, val);
    srs_free(ctx, made);
    srs_basemesh_free(ctx, &m);
    return flips;
}

/* ---- the base mesh ----------------------------------------------------- */

/* One simplification to about target faces (or error); fv/nf get the
 * compacted result, vmap its vertices. */
static int simplify_once(srs_ctx *ctx, const srs_flatmesh *in, const srs_bvh *bvh, srs_collapse_log *log, uint64_t target,
                         double error, uint32_t *dst, uint32_t *newid, uint32_t **vmap_out,
                         uint32_t *nv_out, uint32_t *nf_out)
{
    uint32_t nf = 0;
    int rc = srs_remesh_simplify(ctx, in, bvh, target, error, log, dst, &nf);
    if (rc) return rc;
    size_t n = (size_t)nf * 3;
    if (nf == 0) return SRS_E_TOPOLOGY;
    memset(newid, 0xff, in->nv * sizeof *newid);
    uint32_t nv = 0;
    for (size_t i = 0; i < n; i++)
        if (newid[dst[i]] == SRS_NONE) newid[dst[i]] = nv++;
    uint32_t *vmap = srs_malloc(ctx, (size_t)nv * sizeof *vmap);
    if (!vmap) return SRS_E_NOMEM;
    for (uint64_t v = 0; v < in->nv; v++)
        if (newid[v] != SRS_NONE) vmap[newid[v]] = (uint32_t)v;
    for (size_t i = 0; i < n; i++) dst[i] = newid[dst[i]];
    *vmap_out = vmap;
    *nv_out = nv;
    *nf_out = nf;
    return SRS_OK;
}

int srs_remesh_base(srs_ctx *ctx, const srs_flatmesh *in, const srs_basemesh *topo, const srs_surface_ref *sref,
                    srs_collapse_log *log, uint64_t target_faces, double target_error, srs_basemesh *base,
                    uint32_t **vmap_out, srs_remesh_info *rep)
{
    memset(base, 0, sizeof *base);
    *vmap_out = NULL;
    uint32_t *dst = srs_malloc(ctx, (size_t)in->nf * 3 * sizeof *dst);
    uint32_t *newid = srs_malloc(ctx, (size_t)in->nv * sizeof *newid);
    uint8_t *is_base = srs_calloc(ctx, in->nv, 1);
    double *bpos = NULL, *bvn = NULL;
    uint32_t *vmap = NULL;
    int rc = SRS_OK;
    if (!dst || !newid || !is_base) { rc = SRS_E_NOMEM; goto done; }
    if (target_faces < 4) target_faces = 4;
    if (target_faces > in->nf) target_faces = in->nf;
    int found = 0;
    for (int attempt = 0; attempt < 16 && !found; attempt++) {
        uint32_t nv = 0, nf = 0;
        srs_free(ctx, vmap);
        vmap = NULL;
        rc = simplify_once(ctx, in, sref->bvh, log, target_error > 0 ? 0 : target_faces, target_error, dst, newid,
                           &vmap, &nv, &nf);
        if (rc == SRS_E_NOMEM) goto done;
        if (rc == SRS_OK) {
            srs_free(ctx, bpos);
            srs_free(ctx, bvn);
            bpos = srs_malloc(ctx, (size_t)nv * 3 * sizeof *bpos);
            bvn = srs_malloc(ctx, (size_t)nv * 3 * sizeof *bvn);
            if (!bpos || !bvn) { rc = SRS_E_NOMEM; goto done; }
            for (uint32_t v = 0; v < nv; v++) {
                memcpy(bpos + 3 * (size_t)v, in->pos + 3 * (size_t)vmap[v], 3 * sizeof(double));
                memcpy(bvn + 3 * (size_t)v, sref->vnormal + 3 * (size_t)vmap[v], 3 * sizeof(double));
            }
            uint32_t flips = 0;
            double worst = 0;
            for (int pass = 0; pass < 32; pass++) {
                int k = flip_pass(ctx, sref, nv, nf, dst, bpos, bvn, &worst);
                if (k == -1) { rc = SRS_E_NOMEM; goto done; }
                if (k <= 0) break;
                flips += (uint32_t)k;
            }
            srs_basemesh_free(ctx, base);
            rc = srs_basemesh_build(ctx, nv, nf, dst, bpos, base);
            if (rc == SRS_E_NOMEM) goto done;
            if (!rc) {
                for (uint32_t v = 0; v < nv; v++) is_base[vmap[v]] = 1;
                found = base->genus == topo->genus && base->boundary_loops == topo->boundary_loops &&
                        base->components == topo->components && boundary_paths_ok(base, vmap, topo, is_base);
                for (uint32_t v = 0; v < nv; v++) is_base[vmap[v]] = 0;
                if (found && rep) {
                    rep->base_flips = flips;
                    double m = 180;
                    for (uint32_t f = 0; f < nf; f++) {
                        double a = srs_remesh_min_angle(bpos + 3 * (size_t)dst[3 * f], bpos + 3 * (size_t)dst[3 * f + 1], bpos + 3 * (size_t)dst[3 * f + 2]);
                        if (a < m) m = a;
                    }
                    rep->base_min_angle = m;
                    rep->base_off_surface = count_off_surface(sref, nf, dst, bpos);
                }
            }
        }
        if (!found) {
            /* a less aggressive simplification keeps more of the topology */
            if (target_error > 0) target_error *= 0.5;
            else if (target_faces >= in->nf) break;
            else target_faces = target_faces + target_faces / 2 + 4;
            if (target_faces > in->nf) target_faces = in->nf;
        }
    }
    if (!found) {
        srs_basemesh_free(ctx, base);
        rc = srs_fail(ctx, SRS_E_TOPOLOGY,
                      "no base mesh with the input's topology (genus %d, %u boundary loops, %u components) was found",
                      topo->genus, topo->boundary_loops, topo->components);
        goto done;
    }
    rc = SRS_OK;
    *vmap_out = vmap;
    vmap = NULL;
done:
    srs_free(ctx, dst);
    srs_free(ctx, newid);
    srs_free(ctx, is_base);
    srs_free(ctx, bpos);
    srs_free(ctx, bvn);
    srs_free(ctx, vmap);
    return rc;
}
