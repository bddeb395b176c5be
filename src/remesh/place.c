/* place.c -- the levels of the remesh on the input surface: every new
 * vertex of level l is predicted at the midpoint of its parent edge (or by
 * the Butterfly rule), moved to the input along the predicted normal
 * (closest point when the line misses), then relaxed tangentially with the
 * other new vertices of its level and untangled where a face turned
 * against the input (single moves, fall back to the midpoints and walk
 * back, push); base-boundary edges follow the input boundary by arc
 * length. */
#include "remesh/remesh.h"
#include "mesh/layout.h"
#include "stencil/butterfly.h"

#include <math.h>
#include <string.h>

/* K_EVEN: a vertex of a coarser level that stays (base boundary vertices
 * and base boundary edges); K_OLD: one of a coarser level that was free
 * there; it may still move in push (no finer level exists yet that
 * depends on it); K_BASE: an interior base vertex, which push may move
 * too (the base is written after the levels, from their positions). */
enum { K_EVEN = 0, K_FREE = 1, K_BOUNDARY = 2, K_OLD = 3, K_BASE = 4 };

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void normalize3(double *a)
{
    double l = sqrt(dot3(a, a));
    if (l > 0) a[0] /= l, a[1] /= l, a[2] /= l;
}

static srs_gp grid(uint32_t f, uint32_t n, uint32_t v, uint32_t w)
{
    srs_gp p = {f, n - v - w, v, w};
    return p;
}

void srs_remesh_level_tris(const srs_basemesh *base, unsigned l, uint32_t *tri)
{
    uint32_t n = 1u << l;
    size_t at = 0;
    for (uint32_t f = 0; f < base->nf; f++)
        for (uint32_t v = 0; v < n; v++)
            for (uint32_t w = 0; v + w < n; w++) {
                tri[at++] = (uint32_t)srs_gp_id(base, l, grid(f, n, v, w));
                tri[at++] = (uint32_t)srs_gp_id(base, l, grid(f, n, v + 1, w));
                tri[at++] = (uint32_t)srs_gp_id(base, l, grid(f, n, v, w + 1));
                if (v + w + 2 <= n) {
                    tri[at++] = (uint32_t)srs_gp_id(base, l, grid(f, n, v + 1, w));
                    tri[at++] = (uint32_t)srs_gp_id(base, l, grid(f, n, v + 1, w + 1));
                    tri[at++] = (uint32_t)srs_gp_id(base, l, grid(f, n, v, w + 1));
                }
            }
}

/* Area-weighted vertex normals (unit; zero where the area is zero). */
static void vertex_normals(const double *xyz, uint64_t nv, const uint32_t *tri, uint64_t nf, double *nrm)
{
    memset(nrm, 0, nv * 3 * sizeof *nrm);
    for (uint64_t t = 0; t < nf; t++) {
        const double *a = xyz + 3 * (size_t)tri[3 * t], *b = xyz + 3 * (size_t)tri[3 * t + 1],
                     *c = xyz + 3 * (size_t)tri[3 * t + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        for (int k = 0; k < 3; k++)
            for (int j = 0; j < 3; j++) nrm[3 * (size_t)tri[3 * t + k] + j] += n[j];
    }
    for (uint64_t v = 0; v < nv; v++) normalize3(nrm + 3 * v);
}

/* The input point for p: the nearest hit of the line through p along nrm
 * within tmax on a face oriented like nrm, else the closest point. */
static void project(const srs_remesh_surface *s, const double p[3], const double nrm[3], double tmax,
                    double out[3], uint32_t *hint, srs_remesh_info *rep)
{
    uint32_t face;
    if (dot3(nrm, nrm) > 0 && tmax > 0 && srs_raybvh_hit(s->ray, p, nrm, tmax, out, &face)) {
        *hint = face;
        if (rep) rep->ray_hits++;
        return;
    }
    srs_bvh_nearest(s->bvh, p, *hint, &face);
    const uint32_t *t = s->in->tri + 3 * (size_t)face;
    srs_closest_on_triangle(p, s->in->pos + 3 * (size_t)t[0], s->in->pos + 3 * (size_t)t[1],
                            s->in->pos + 3 * (size_t)t[2], out);
    *hint = face;
    if (rep) rep->ray_fallbacks++;
}

/* The input boundary path of every base boundary edge: input vertices and
 * cumulative arc lengths, edge e's path at [start[e], start[e+1]). */
typedef struct {
    uint32_t *start; /* ne + 1 */
    uint32_t *vert;
    double *len;
} boundary_paths;

static void paths_free(srs_ctx *ctx, boundary_paths *bp)
{
    srs_free(ctx, bp->start);
    srs_free(ctx, bp->vert);
    srs_free(ctx, bp->len);
}

static int paths_build(srs_ctx *ctx, const srs_remesh_surface *s, const srs_basemesh *base, const uint32_t *vmap,
                       boundary_paths *bp)
{
    const srs_basemesh *topo = s->topo;
    memset(bp, 0, sizeof *bp);
    bp->start = srs_calloc(ctx, (size_t)base->ne + 1, sizeof *bp->start);
    size_t cap = (size_t)topo->boundary_edges + base->boundary_edges + 1;
    bp->vert = srs_malloc(ctx, cap * sizeof *bp->vert);
    bp->len = srs_malloc(ctx, cap * sizeof *bp->len);
    if (!bp->start || !bp->vert || !bp->len) return SRS_E_NOMEM;
    uint32_t at = 0;
    for (uint32_t e = 0; e < base->ne; e++) {
        bp->start[e] = at;
        uint32_t h = base->edge_he[e];
        if (base->he_opp[h] != SRS_NONE) continue;
        uint32_t v = vmap[base->fv[h]], b = vmap[base->fv[srs_he_next(h)]];
        double acc = 0;
        bp->vert[at] = v, bp->len[at] = 0, at++;
        while (v != b) {
            if (at >= cap) return srs_fail(ctx, SRS_E_TOPOLOGY, "base boundary does not follow the input boundary");
            uint32_t w = topo->fv[srs_he_next(topo->v_he[v])];
            const double *pv = s->in->pos + 3 * (size_t)v, *pw = s->in->pos + 3 * (size_t)w;
            double d[3] = {pw[0] - pv[0], pw[1] - pv[1], pw[2] - pv[2]};
            acc += sqrt(dot3(d, d));
            bp->vert[at] = w, bp->len[at] = acc, at++;
            v = w;
        }
    }
    bp->start[base->ne] = at;
    return SRS_OK;
}

/* Point at fraction x of base boundary edge e's path. */
static void path_point(const srs_remesh_surface *s, const boundary_paths *bp, uint32_t e, double x, double out[3])
{
    uint32_t lo = bp->start[e], hi = bp->start[e + 1] - 1;
    double L = x * bp->len[hi];
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (bp->len[mid] <= L) lo = mid;
        else hi = mid;
    }
    double seg = bp->len[hi] - bp->len[lo];
    double t = seg > 0 ? (L - bp->len[lo]) / seg : 0;
    if (t < 0) t = 0;
    if (t > 1) t = 1;
    const double *a = s->in->pos + 3 * (size_t)bp->vert[lo], *b = s->in->pos + 3 * (size_t)bp->vert[hi];
    for (int k = 0; k < 3; k++) out[k] = a[k] + t * (b[k] - a[k]);
}

/* Tangential relaxation of the free vertices: each moves half-way to the
 * centroid of its neighbours within its tangent plane, then back onto the
 * input. Jacobi sweeps (all moves from the same positions), so the result
 * does not depend on the vertex order. A vertex whose way back lands more
 * than half its step from the tangent point stays: that is the closest
 * point on another sheet (a thin part, a fold of the surface), and on
 * bunny-open-9k from a 1 % base such jumps left faces 1.2 % of the
 * diagonal off the input. */
static int relax(srs_ctx *ctx, const srs_remesh_surface *s, double *xyz, uint64_t nv, const uint32_t *tri,
                 uint64_t nf, const uint8_t *kind, uint32_t *hint, unsigned iters, srs_remesh_info *rep)
{
    double *nrm = srs_malloc(ctx, nv * 3 * sizeof *nrm);
    double *sum = srs_malloc(ctx, nv * 4 * sizeof *sum);
    double *nxt = srs_malloc(ctx, nv * 3 * sizeof *nxt);
    int rc = SRS_OK;
    if (!nrm || !sum || !nxt) { rc = SRS_E_NOMEM; goto done; }
    for (unsigned it = 0; it < iters; it++) {
        vertex_normals(xyz, nv, tri, nf, nrm);
        memset(sum, 0, nv * 4 * sizeof *sum);
        for (uint64_t t = 0; t < nf; t++)
            for (int k = 0; k < 3; k++) {
                uint32_t a = tri[3 * t + k], b = tri[3 * t + (k + 1) % 3], c = tri[3 * t + (k + 2) % 3];
                for (int j = 0; j < 3; j++) sum[4 * (size_t)a + j] += xyz[3 * (size_t)b + j] + xyz[3 * (size_t)c + j];
                sum[4 * (size_t)a + 3] += 2;
            }
        memcpy(nxt, xyz, nv * 3 * sizeof *nxt);
        for (uint64_t v = 0; v < nv; v++) {
            if (kind[v] != K_FREE || sum[4 * v + 3] == 0) continue;
            const double *p = xyz + 3 * v, *n = nrm + 3 * v;
            double m[3];
            for (int j = 0; j < 3; j++) m[j] = sum[4 * v + j] / sum[4 * v + 3] - p[j];
            double mn = dot3(m, n);
            double q[3];
            for (int j = 0; j < 3; j++) q[j] = p[j] + 0.5 * (m[j] - mn * n[j]);
            double step = sqrt(dot3(m, m));
            uint32_t h = hint[v];
            project(s, q, n, step, nxt + 3 * v, &h, NULL);
            double e[3] = {nxt[3 * v] - q[0], nxt[3 * v + 1] - q[1], nxt[3 * v + 2] - q[2]};
            if (dot3(e, e) > 0.25 * step * step) memcpy(nxt + 3 * v, p, 3 * sizeof *p);
            else hint[v] = h;
        }
        memcpy(xyz, nxt, nv * 3 * sizeof *nxt);
    }
    (void)rep;
done:
    srs_free(ctx, nrm);
    srs_free(ctx, sum);
    srs_free(ctx, nxt);
    return rc;
}

/* Face t's orientation against the input: the dot product of its
 * (unnormalised) normal with the unit normal N of the input face closest
 * to its centroid; broken when <= 0. Where the closest point is on an
 * input edge or vertex, several faces are as close (which one a query
 * returns depends on its start): the worst of them counts, so that the
 * rule holds whichever is taken. */
static double face_side(const srs_remesh_surface *s, const double *xyz, const uint32_t *t, uint32_t *hint,
                        double N[3])
{
    const double *a = xyz + 3 * (size_t)t[0], *b = xyz + 3 * (size_t)t[1], *c = xyz + 3 * (size_t)t[2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double g[3] = {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
    uint32_t face;
    double d2 = srs_bvh_nearest(s->bvh, g, *hint, &face);
    *hint = face;
    uint32_t worst = face;
    double side = dot3(n, s->fnormal + 3 * (size_t)face);
    const double *ip = s->in->pos;
    const uint32_t *ft = s->in->tri + 3 * (size_t)face;
    double q[3], e2 = 0;
    srs_closest_on_triangle(g, ip + 3 * (size_t)ft[0], ip + 3 * (size_t)ft[1], ip + 3 * (size_t)ft[2], q);
    for (int k = 0; k < 3; k++) {
        const double *p0 = ip + 3 * (size_t)ft[k], *p1 = ip + 3 * (size_t)ft[(k + 1) % 3];
        double w[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        if (dot3(w, w) > e2) e2 = dot3(w, w);
    }
    double tol = 1e-12 * e2;
    int near_edge = 0;
    for (int k = 0; k < 3 && !near_edge; k++) {
        double r[3];
        near_edge = srs_closest_on_segment(q, ip + 3 * (size_t)ft[k], ip + 3 * (size_t)ft[(k + 1) % 3], r) <= tol;
    }
    if (near_edge) {
        const srs_basemesh *topo = s->topo;
        for (int k = 0; k < 3; k++) {
            uint32_t h0 = topo->v_he[ft[k]], h = h0, guard = 0;
            do {
                uint32_t f = h / 3;
                if (f != face) {
                    const uint32_t *o = s->in->tri + 3 * (size_t)f;
                    double r[3];
                    double df = srs_closest_on_triangle(g, ip + 3 * (size_t)o[0], ip + 3 * (size_t)o[1],
                                                        ip + 3 * (size_t)o[2], r);
                    double sf = dot3(n, s->fnormal + 3 * (size_t)f);
                    if (df <= d2 + 1e-9 * d2 + tol && sf < side) side = sf, worst = f;
                }
                h = topo->he_opp[srs_he_prev(h)];
            } while (h != h0 && h != SRS_NONE && ++guard < 1u << 20);
        }
    }
    if (N) memcpy(N, s->fnormal + 3 * (size_t)worst, 3 * sizeof *N);
    return side;
}

/* A face of (xyz, tri) breaking the output rule: its normal 90 degrees or
 * more off the normal of the input face closest to its centroid (zero area
 * counts as broken). */
static int face_off(const srs_remesh_surface *s, const double *xyz, const uint32_t *t, uint32_t *hint)
{
    return face_side(s, xyz, t, hint, NULL) <= 0;
}

/* Untangling after the relaxation of a level. A fold appears where a
 * coarse face is steep with respect to the input: the projections of
 * neighbouring predictions cross. Each free vertex of a broken face is
 * moved, one at a time, to the candidate that leaves the fewest broken
 * faces in its one-ring (if fewer than now): its ring's centroid moved onto
 * the input along its predicted normal, then blends of its position, its
 * prediction and the ring's centroid. The prediction (the midpoint of the
 * parent edge) lies in the parent face, so where a whole neighbourhood
 * falls back to it the children are coplanar with an unbroken parent; the
 * candidate on the input comes first to keep the distance small. pred
 * holds each free vertex's prediction and predicted normal (6 doubles). */
/* Broken faces around v and the sum of their (negative) sides. */
static unsigned ring_score(const srs_remesh_surface *s, const double *xyz, const uint32_t *tri, const uint32_t *start,
                           const uint32_t *vf, uint64_t v, const uint32_t *hint, double *neg)
{
    unsigned b = 0;
    *neg = 0;
    for (uint32_t i = start[v]; i < start[v + 1]; i++) {
        uint32_t h = hint[v];
        double d = face_side(s, xyz, tri + 3 * (size_t)vf[i], &h, NULL);
        if (d <= 0) b++, *neg -= d;
    }
    return b;
}

/* Broken faces around v (vf[start[v] .. start[v+1]) are its faces). */
static unsigned ring_bad(const srs_remesh_surface *s, const double *xyz, const uint32_t *tri, const uint32_t *start,
                         const uint32_t *vf, uint64_t v, const uint32_t *hint)
{
    double neg;
    return ring_score(s, xyz, tri, start, vf, v, hint, &neg);
}

static void ring_refresh(const srs_remesh_surface *s, const double *xyz, const uint32_t *tri, const uint32_t *start,
                         const uint32_t *vf, uint64_t v, const uint32_t *hint, uint8_t *off, uint64_t *left)
{
    for (uint32_t i = start[v]; i < start[v + 1]; i++) {
        uint32_t t = vf[i], h = hint[v];
        uint8_t o = (uint8_t)face_off(s, xyz, tri + 3 * (size_t)t, &h);
        *left = *left - off[t] + o;
        off[t] = o;
    }
}

/* What the single-vertex moves of untangle leave: folds spanning several
 * free vertices. Their region (the free vertices of the broken faces, and
 * `rings` rings of free vertices around them) falls back to the
 * predictions, where each child face is coplanar with its parent, which is
 * unbroken; then each vertex walks back towards the surface point it had,
 * as far as its one-ring stays no worse (the whole way, 3/4, 1/2, ... of
 * it), in rounds until nothing moves. No move raises the count, so the
 * region ends at most as broken as its predictions; it is widened while
 * faces stay broken. */
static const double walk[] = {1, 0.75, 0.5, 0.25, 0.125, 0.0625};

static int unfold(srs_ctx *ctx, const srs_remesh_surface *s, double *xyz, uint64_t nv, const uint32_t *tri,
                  const uint8_t *kind, const double *pred, const uint32_t *hint, const uint32_t *start,
                  const uint32_t *vf, uint8_t *off, uint64_t *left)
{
    uint8_t *mark = srs_malloc(ctx, (size_t)nv);
    double *surf = srs_malloc(ctx, (size_t)nv * 3 * sizeof *surf);
    if (!mark || !surf) {
        srs_free(ctx, mark);
        srs_free(ctx, surf);
        return SRS_E_NOMEM;
    }
    memcpy(surf, xyz, (size_t)nv * 3 * sizeof *surf);
    for (unsigned rings = 1; rings <= 8 && *left; rings++) {
        memset(mark, 0, (size_t)nv);
        for (uint64_t v = 0; v < nv; v++) {
            if (kind[v] != K_FREE) continue;
            for (uint32_t i = start[v]; i < start[v + 1]; i++)
                if (off[vf[i]]) { mark[v] = 1; break; }
        }
        for (unsigned r = 1; r <= rings; r++)
            for (uint64_t v = 0; v < nv; v++) {
                if (mark[v] != r) continue;
                for (uint32_t i = start[v]; i < start[v + 1]; i++)
                    for (int k = 0; k < 3; k++) {
                        uint32_t w = tri[3 * (size_t)vf[i] + k];
                        if (kind[w] == K_FREE && !mark[w]) mark[w] = (uint8_t)(r + 1);
                    }
            }
        for (uint64_t v = 0; v < nv; v++)
            if (mark[v]) memcpy(xyz + 3 * v, pred + 6 * v, 3 * sizeof(double));
        for (uint64_t v = 0; v < nv; v++)
            if (mark[v]) ring_refresh(s, xyz, tri, start, vf, v, hint, off, left);
        for (unsigned round = 0; round < 16; round++) {
            int moved = 0;
            for (uint64_t v = 0; v < nv; v++) {
                if (!mark[v]) continue;
                double *p = xyz + 3 * v, keep[3];
                const double *q = pred + 6 * v, *g = surf + 3 * v;
                memcpy(keep, p, sizeof keep);
                unsigned now = ring_bad(s, xyz, tri, start, vf, v, hint);
                for (size_t c = 0; c < sizeof walk / sizeof walk[0]; c++) {
                    double x[3];
                    for (int j = 0; j < 3; j++) x[j] = q[j] + walk[c] * (g[j] - q[j]);
                    if (!memcmp(x, keep, sizeof x)) break; /* already this far */
                    memcpy(p, x, sizeof x);
                    if (ring_bad(s, xyz, tri, start, vf, v, hint) <= now) {
                        moved = 1;
                        break;
                    }
                    memcpy(p, keep, sizeof keep);
                }
                if (memcmp(p, keep, sizeof keep)) ring_refresh(s, xyz, tri, start, vf, v, hint, off, left);
                if (!memcmp(p, g, sizeof keep)) mark[v] = 0;
            }
            if (!moved) break;
        }
    }
    srs_free(ctx, mark);
    srs_free(ctx, surf);
    return SRS_OK;
}

/* The last resort for what unfold leaves: each movable vertex of a broken
 * face (free, of a coarser level, or an interior base vertex) is pushed
 * along the gradient of the broken faces' sides (across the edge it has
 * crossed, in the plane of the input normal), by steps of a fraction of
 * its ring's size, on the input (closest point) or off it; where that
 * finds nothing, along the gradient turned about the input normal by
 * +-45 and +-90 degrees; then to its ring's centroid or half-way there.
 * A move is kept when it leaves fewer broken faces around the vertex, or
 * as many with less negative side, so a fold over several vertices
 * shrinks step by step. An interior base vertex matters most: where two
 * base edges' polylines come together near it, the corner face between
 * them is a sliver turned over, which a small move of the base vertex
 * across it undoes without touching any other face. */
static void push(const srs_remesh_surface *s, double *xyz, uint64_t nv, const uint32_t *tri, const uint8_t *kind,
                 uint32_t *hint, const uint32_t *start, const uint32_t *vf, uint8_t *off, uint64_t *left)
{
    static const double steps[] = {0.5, 0.25, 1, 0.125, 0.0625, 0.03125};
    /* the gradient first, then turned about the input normal by +-45 and +-90 degrees */
    static const double turn[][2] = {{1, 0}, {0.70710678118654752, 0.70710678118654752},
                                     {0.70710678118654752, -0.70710678118654752}, {0, 1}, {0, -1}};
    for (unsigned round = 0; round < 64 && *left; round++) {
        int moved = 0;
        for (uint64_t v = 0; v < nv; v++) {
            if (kind[v] != K_FREE && kind[v] != K_OLD && kind[v] != K_BASE) continue;
            unsigned bad = 0;
            for (uint32_t i = start[v]; i < start[v + 1]; i++) bad += off[vf[i]];
            if (!bad) continue;
            double *p = xyz + 3 * v, keep[3], d[3] = {0, 0, 0}, len = 0, Ns[3] = {0, 0, 0}, ctr[3] = {0, 0, 0};
            unsigned cnt = 0;
            memcpy(keep, p, sizeof keep);
            for (uint32_t i = start[v]; i < start[v + 1]; i++) {
                const uint32_t *t = tri + 3 * (size_t)vf[i];
                int at = t[0] == v ? 0 : t[1] == v ? 1 : 2;
                const double *pj = xyz + 3 * (size_t)t[(at + 1) % 3], *pk = xyz + 3 * (size_t)t[(at + 2) % 3];
                double e[3] = {pj[0] - p[0], pj[1] - p[1], pj[2] - p[2]};
                len += sqrt(dot3(e, e)), cnt++;
                for (int j = 0; j < 3; j++) ctr[j] += pj[j];
                if (!off[vf[i]]) continue;
                double N[3];
                uint32_t h = hint[v];
                face_side(s, xyz, t, &h, N);
                for (int j = 0; j < 3; j++) Ns[j] += N[j];
                double w[3] = {pk[0] - pj[0], pk[1] - pj[1], pk[2] - pj[2]};
                d[0] += N[1] * w[2] - N[2] * w[1];
                d[1] += N[2] * w[0] - N[0] * w[2];
                d[2] += N[0] * w[1] - N[1] * w[0];
            }
            double dl = sqrt(dot3(d, d));
            if (!cnt || dl == 0) continue;
            len /= cnt;
            double neg, best_neg;
            unsigned best_bad = ring_score(s, xyz, tri, start, vf, v, hint, &best_neg);
            double best[3];
            int found = 0;
            normalize3(Ns);
            for (int j = 0; j < 3; j++) d[j] /= dl;
            double dn = dot3(d, Ns), dt[3] = {d[0] - dn * Ns[0], d[1] - dn * Ns[1], d[2] - dn * Ns[2]}, side[3];
            side[0] = Ns[1] * dt[2] - Ns[2] * dt[1];
            side[1] = Ns[2] * dt[0] - Ns[0] * dt[2];
            side[2] = Ns[0] * dt[1] - Ns[1] * dt[0];
            /* the turned directions only where the gradient finds nothing */
            for (size_t r = 0; r < sizeof turn / sizeof turn[0] && !(found && r > 0); r++)
                for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++)
                    for (int onto = 1; onto >= (kind[v] == K_BASE); onto--) {
                        double q[3], dir[3];
                        for (int j = 0; j < 3; j++) {
                            dir[j] = r ? turn[r][0] * dt[j] + turn[r][1] * side[j] : d[j];
                            q[j] = keep[j] + steps[k] * len * dir[j];
                        }
                        if (onto) {
                            uint32_t h = hint[v];
                            project(s, q, dir, 0, p, &h, NULL);
                        } else
                            memcpy(p, q, sizeof q);
                        unsigned b = ring_score(s, xyz, tri, start, vf, v, hint, &neg);
                        if (b < best_bad || (b == best_bad && b > 0 && neg < 0.999 * best_neg)) {
                            best_bad = b, best_neg = neg, found = 1;
                            memcpy(best, p, sizeof best);
                        }
                    }
            /* the ring's centroid (and half-way to it), off the input: inside
             * the kernel of a star-shaped ring, where every face of it turns right
             * (base vertices: their closest input points) */
            for (int c = 0; c < 2 && best_bad; c++) {
                for (int j = 0; j < 3; j++) p[j] = keep[j] + (c ? 0.5 : 1) * (ctr[j] / cnt - keep[j]);
                if (kind[v] == K_BASE) { /* base vertices stay on the input */
                    double q[3];
                    uint32_t h = hint[v];
                    memcpy(q, p, sizeof q);
                    project(s, q, Ns, 0, p, &h, NULL);
                }
                unsigned b = ring_score(s, xyz, tri, start, vf, v, hint, &neg);
                if (b < best_bad || (b == best_bad && b > 0 && neg < 0.999 * best_neg)) {
                    best_bad = b, best_neg = neg, found = 1;
                    memcpy(best, p, sizeof best);
                }
            }
            memcpy(p, found ? best : keep, sizeof keep);
            if (!found) continue;
            moved = 1;
            ring_refresh(s, xyz, tri, start, vf, v, hint, off, left);
        }
        if (!moved) break;
    }
}

/* The untangling's moves leave vertices off the input (blends of their
 * position, prediction and ring centroid; the predictions unfold falls
 * back to): at a 1 % base they were the Hausdorff distance, a few vertices
 * up to 0.9 % of the diagonal off where the rest are on it. Each movable
 * vertex off the input walks towards an input point (the whole way, 3/4,
 * 1/2, ...) as far as no more faces of its one-ring are turned over than
 * now: towards the hit of the line along its ring's normal first (the
 * sheet its ring lies on), else its closest point (which on a thin part
 * can be on the other side). Rounds until nothing moves, since a
 * neighbour's move can free it. The fold count cannot rise. */
static void settle(const srs_remesh_surface *s, double *xyz, uint64_t nv, const uint32_t *tri, const uint8_t *kind,
                   uint32_t *hint, const uint32_t *start, const uint32_t *vf, uint8_t *off, uint64_t *left)
{
    for (unsigned round = 0; round < 16; round++) {
        int moved = 0;
        for (uint64_t v = 0; v < nv; v++) {
            if (kind[v] != K_FREE && kind[v] != K_OLD) continue;
            double *p = xyz + 3 * v, keep[3], g[2][3], len = 0, nrm[3] = {0, 0, 0};
            unsigned cnt = 0;
            for (uint32_t i = start[v]; i < start[v + 1]; i++) {
                const uint32_t *t = tri + 3 * (size_t)vf[i];
                const double *a = xyz + 3 * (size_t)t[0], *b = xyz + 3 * (size_t)t[1], *c = xyz + 3 * (size_t)t[2];
                double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
                nrm[0] += u[1] * w[2] - u[2] * w[1];
                nrm[1] += u[2] * w[0] - u[0] * w[2];
                nrm[2] += u[0] * w[1] - u[1] * w[0];
                const double *pw = xyz + 3 * (size_t)(t[0] == v ? t[1] : t[0]);
                double e[3] = {pw[0] - p[0], pw[1] - p[1], pw[2] - p[2]};
                len += sqrt(dot3(e, e)), cnt++;
            }
            if (!cnt) continue;
            len /= cnt;
            uint32_t face[2];
            double d2 = srs_bvh_nearest(s->bvh, p, hint[v], &face[1]);
            /* on the input to rounding (placed by a ray or a closest point) */
            if (d2 <= 1e-12 * len * len) continue;
            const uint32_t *ft = s->in->tri + 3 * (size_t)face[1];
            srs_closest_on_triangle(p, s->in->pos + 3 * (size_t)ft[0], s->in->pos + 3 * (size_t)ft[1],
                                    s->in->pos + 3 * (size_t)ft[2], g[1]);
            normalize3(nrm);
            int ng = 1;
            if (dot3(nrm, nrm) > 0 && srs_raybvh_hit(s->ray, p, nrm, 2 * sqrt(d2) + len, g[0], &face[0])) ng = 2;
            memcpy(keep, p, sizeof keep);
            unsigned now = ring_bad(s, xyz, tri, start, vf, v, hint);
            int took = -1;
            for (size_t c = 0; c < sizeof walk / sizeof walk[0] && took < 0; c++)
                for (int k = 2 - ng; k < 2 && took < 0; k++) {
                    for (int j = 0; j < 3; j++) p[j] = keep[j] + walk[c] * (g[k][j] - keep[j]);
                    if (ring_bad(s, xyz, tri, start, vf, v, hint) <= now) took = k;
                    else memcpy(p, keep, sizeof keep);
                }
            if (took < 0) continue;
            if (!memcmp(p, g[took], sizeof keep)) hint[v] = face[took];
            moved = 1;
            ring_refresh(s, xyz, tri, start, vf, v, hint, off, left);
        }
        if (!moved) break;
    }
}

enum { NCAND = 8 };
/* blend weights towards the prediction and towards the ring's centroid */
static const double toward[NCAND - 1][2] = {{0.5, 0}, {0, 0.5}, {1, 0}, {0, 1}, {0.5, 0.5}, {0, 0.25}, {0.25, 0}};

static int untangle(srs_ctx *ctx, const srs_remesh_surface *s, double *xyz, uint64_t nv, const uint32_t *tri,
                    uint64_t nf, const uint8_t *kind, const double *pred, uint32_t *hint)
{
    uint32_t *start = srs_calloc(ctx, (size_t)nv + 1, sizeof *start);
    uint32_t *vf = srs_malloc(ctx, (size_t)nf * 3 * sizeof *vf);
    uint8_t *off = srs_malloc(ctx, (size_t)nf);
    int rc = SRS_OK;
    if (!start || !vf || !off) { rc = SRS_E_NOMEM; goto done; }
    for (uint64_t i = 0; i < nf * 3; i++) start[tri[i] + 1]++;
    for (uint64_t v = 0; v < nv; v++) start[v + 1] += start[v];
    for (uint64_t i = 0; i < nf * 3; i++) vf[start[tri[i]]++] = (uint32_t)(i / 3);
    for (uint64_t v = nv; v > 0; v--) start[v] = start[v - 1];
    start[0] = 0;
    uint64_t left = 0;
    for (uint64_t t = 0; t < nf; t++) {
        uint32_t h = hint[tri[3 * t]];
        left += off[t] = (uint8_t)face_off(s, xyz, tri + 3 * t, &h);
    }
    /* each stage can leave what an earlier one then removes: repeat while the count falls */
    for (unsigned cycle = 0; cycle < 4 && left; cycle++) {
        uint64_t before = left;
        for (unsigned round = 0; round < 32 && left; round++) {
            int moved = 0;
            for (uint64_t v = 0; v < nv; v++) {
                if (kind[v] != K_FREE) continue;
                unsigned bad = 0;
                for (uint32_t i = start[v]; i < start[v + 1]; i++) bad += off[vf[i]];
                if (!bad) continue;
                double *p = xyz + 3 * v, keep[3], ring[3] = {0, 0, 0}, cand[NCAND][3];
                memcpy(keep, p, sizeof keep);
                unsigned cnt = 0;
                for (uint32_t i = start[v]; i < start[v + 1]; i++)
                    for (int k = 0; k < 3; k++) {
                        uint32_t w = tri[3 * (size_t)vf[i] + k];
                        if (w == v) continue;
                        for (int j = 0; j < 3; j++) ring[j] += xyz[3 * (size_t)w + j];
                        cnt++;
                    }
                if (!cnt) continue;
                for (int j = 0; j < 3; j++) ring[j] /= cnt;
                uint32_t face = hint[v];
                double d[3] = {ring[0] - keep[0], ring[1] - keep[1], ring[2] - keep[2]};
                project(s, ring, pred + 6 * v + 3, 4 * sqrt(dot3(d, d)), cand[0], &face, NULL);
                for (int c = 1; c < NCAND; c++)
                    for (int j = 0; j < 3; j++)
                        cand[c][j] = keep[j] + toward[c - 1][0] * (pred[6 * v + j] - keep[j]) +
                                     toward[c - 1][1] * (ring[j] - keep[j]);
                int best = -1;
                unsigned best_bad = bad;
                for (int c = 0; c < NCAND; c++) {
                    memcpy(p, cand[c], sizeof keep);
                    unsigned b = ring_bad(s, xyz, tri, start, vf, v, hint);
                    if (b < best_bad) best = c, best_bad = b;
                    if (!b) break;
                }
                memcpy(p, best >= 0 ? cand[best] : keep, sizeof keep);
                if (best < 0) continue;
                if (best == 0) hint[v] = face;
                moved = 1;
                ring_refresh(s, xyz, tri, start, vf, v, hint, off, &left);
            }
            if (!moved) break;
        }
        if (left && (rc = unfold(ctx, s, xyz, nv, tri, kind, pred, hint, start, vf, off, &left))) break;
        if (left) push(s, xyz, nv, tri, kind, hint, start, vf, off, &left);
        if (left >= before) break;
    }
    settle(s, xyz, nv, tri, kind, hint, start, vf, off, &left);
done:
    srs_free(ctx, start);
    srs_free(ctx, vf);
    srs_free(ctx, off);
    return rc;
}

int srs_remesh_place(srs_ctx *ctx, const srs_remesh_surface *s, const srs_basemesh *base,
                     const uint32_t *vmap, unsigned levels, unsigned relax_iters, int butterfly, int fix_folds,
                     double *xyz, srs_remesh_info *rep)
{
    boundary_paths bp;
    double *prev = NULL, *cur = NULL, *pn = NULL;
    uint32_t *ptri = NULL, *ctri = NULL, *hint = NULL;
    uint8_t *kind = NULL, *pkind = NULL;
    double *pred = NULL, *bf = NULL;

    int rc = paths_build(ctx, s, base, vmap, &bp);
    if (rc) goto done;
    prev = srs_malloc(ctx, (size_t)base->nv * 3 * sizeof *prev);
    ptri = srs_malloc(ctx, (size_t)base->nf * 3 * sizeof *ptri);
    if (!prev || !ptri) { rc = SRS_E_NOMEM; goto done; }
    for (uint32_t v = 0; v < base->nv; v++) memcpy(prev + 3 * (size_t)v, s->in->pos + 3 * (size_t)vmap[v], 3 * sizeof(double));
    srs_remesh_level_tris(base, 0, ptri);
    for (unsigned l = 1; l <= levels; l++) {
        uint64_t pnv = srs_level_vertex_count(base, l - 1), nv = srs_level_vertex_count(base, l);
        uint64_t pnf = (uint64_t)base->nf << (2 * (l - 1)), nf = (uint64_t)base->nf << (2 * l);
        uint32_t n = 1u << l;
        pn = srs_malloc(ctx, pnv * 3 * sizeof *pn);
        cur = l == levels ? xyz : srs_malloc(ctx, nv * 3 * sizeof *cur);
        ctri = srs_malloc(ctx, nf * 3 * sizeof *ctri);
        kind = srs_malloc(ctx, nv);
        hint = srs_malloc(ctx, nv * sizeof *hint);
        pred = srs_malloc(ctx, nv * 6 * sizeof *pred);
        if (!pn || !cur || !ctri || !kind || !hint || !pred) { rc = SRS_E_NOMEM; goto done; }
        vertex_normals(prev, pnv, ptri, pnf, pn);
        if (butterfly) {
            bf = srs_malloc(ctx, nv * 3 * sizeof *bf);
            if (!bf) { rc = SRS_E_NOMEM; goto done; }
            if ((rc = srs_butterfly_subdivide(ctx, base, l, &SRS_BFLY_CLASSICAL, prev, bf, 0, base->nf))) goto done;
        }
        memset(kind, 0xff, nv);
        memset(hint, 0xff, nv * sizeof *hint);
        for (uint32_t f = 0; f < base->nf; f++)
            for (uint32_t v = 0; v <= n; v++)
                for (uint32_t w = 0; v + w <= n; w++) {
                    srs_gp p = grid(f, n, v, w);
                    uint64_t id = srs_gp_id(base, l, p);
                    if (kind[id] != 0xff) continue;
                    double *o = cur + 3 * id;
                    if (p.u % 2 == 0 && p.v % 2 == 0 && p.w % 2 == 0) {
                        uint64_t cid = srs_gp_id(base, l - 1, srs_gp_coarsen(p));
                        memcpy(o, prev + 3 * cid, 3 * sizeof(double));
                        kind[id] = pkind && (pkind[cid] == K_FREE || pkind[cid] == K_OLD) ? K_OLD
                                   : id < base->nv && !base->v_boundary[id]            ? K_BASE
                                                                                       : K_EVEN;
                        continue;
                    }
                    /* the two odd coordinates move by one towards each parent */
                    srs_gp a = p, b = p;
                    if (p.u % 2 == 0) a.v++, a.w--, b.v--, b.w++;
                    else if (p.v % 2 == 0) a.u++, a.w--, b.u--, b.w++;
                    else a.u++, a.v--, b.u--, b.v++;
                    int k = p.w == 0 ? 0 : p.u == 0 ? 1 : p.v == 0 ? 2 : -1;
                    if (k >= 0 && base->he_opp[3 * f + (uint32_t)k] == SRS_NONE) {
                        uint32_t t = k == 0 ? p.v : k == 1 ? p.w : p.u;
                        path_point(s, &bp, base->he_edge[3 * f + (uint32_t)k], (double)t / n, o);
                        kind[id] = K_BOUNDARY;
                        continue;
                    }
                    const double *pa = prev + 3 * srs_gp_id(base, l - 1, srs_gp_coarsen(a));
                    const double *pb = prev + 3 * srs_gp_id(base, l - 1, srs_gp_coarsen(b));
                    const double *na = pn + 3 * srs_gp_id(base, l - 1, srs_gp_coarsen(a));
                    const double *nb = pn + 3 * srs_gp_id(base, l - 1, srs_gp_coarsen(b));
                    double mid[3], nrm[3], d[3];
                    for (int j = 0; j < 3; j++) {
                        mid[j] = 0.5 * (pa[j] + pb[j]);
                        nrm[j] = na[j] + nb[j];
                        d[j] = pa[j] - pb[j];
                    }
                    normalize3(nrm);
                    project(s, bf ? bf + 3 * id : mid, nrm, sqrt(dot3(d, d)), o, hint + id, rep);
                    memcpy(pred + 6 * id, mid, sizeof mid);
                    memcpy(pred + 6 * id + 3, nrm, sizeof nrm);
                    kind[id] = K_FREE;
                }
        srs_remesh_level_tris(base, l, ctri);
        if (relax_iters && (rc = relax(ctx, s, cur, nv, ctri, nf, kind, hint, relax_iters, rep))) goto done;
        if (fix_folds && (rc = untangle(ctx, s, cur, nv, ctri, nf, kind, pred, hint))) goto done;
        srs_free(ctx, prev);
        srs_free(ctx, ptri);
        srs_free(ctx, pn);
        srs_free(ctx, pkind);
        srs_free(ctx, bf);
        bf = NULL;
        pkind = kind;
        srs_free(ctx, hint);
        srs_free(ctx, pred);
        pn = NULL, kind = NULL, hint = NULL, pred = NULL;
        prev = cur, ptri = ctri;
        cur = NULL, ctri = NULL;
        srs_progress(ctx, "remesh level", l, levels);
    }
    if (levels == 0) memcpy(xyz, prev, (size_t)base->nv * 3 * sizeof *xyz);
done:
    if (prev != xyz) srs_free(ctx, prev);
    if (cur != xyz) srs_free(ctx, cur);
    srs_free(ctx, ptri);
    srs_free(ctx, ctri);
    srs_free(ctx, pn);
    srs_free(ctx, kind);
    srs_free(ctx, pkind);
    srs_free(ctx, bf);
    srs_free(ctx, hint);
    srs_free(ctx, pred);
    paths_free(ctx, &bp);
    return rc;
}

uint64_t srs_remesh_count_flipped(const srs_remesh_surface *s, const double *xyz, const uint32_t *tri, uint64_t nf)
{
    uint64_t bad = 0;
    uint32_t hint = SRS_NONE;
    for (uint64_t t = 0; t < nf; t++) bad += (uint64_t)face_off(s, xyz, tri + 3 * t, &hint);
    return bad;
}
