/*
 * simplify.c -- the base mesh's simplification: half-edge collapses by
 * quadric error, each also bounded by the distance of the input vertices
 * it has absorbed to its new faces. A plain quadric does not see a thin
 * part go: folding a claw flat onto its own axis costs only its radius
 * squared in every plane, so at 1 % of the faces the claws and ears were
 * gone; the absorbed vertices are the claw, and their distance to what
 * replaces it is the claw's length. Method: docs/spec/REMESH.md, step 2.
 */
#include "remesh/remesh.h"

#include <math.h>
#include <string.h>

/* A new face with a smallest angle under this (and under its old one) is
 * not made: needles in the base give needles at every level. */
#define MIN_ANGLE_DEG 12.0
/* A new face turned more than this off the face it replaces is not made. */
#define MAX_TURN_COS 0.25

typedef struct {
    double cost;           /* the full cost, or (full == 0) the quadric part, a lower bound */
    uint32_t u, v, su, sv; /* collapse u into v, valid while both stamps hold */
    uint32_t full;
} cand;

typedef struct {
    uint32_t *a;
    uint32_t n, cap;
} list32;

typedef struct {
    srs_ctx *ctx;
    const double *pos;
    const srs_bvh *bvh;
    uint32_t nv, nf;
    uint32_t *fv;      /* 3 per face; fv[3f] == SRS_NONE for a removed face */
    list32 *vf;        /* faces of each vertex */
    list32 *pts;       /* input vertices each face stands for (nearest to it) */
    list32 moved;
    double *q;         /* 11 per vertex: quadric (10) and its weight */
    uint32_t *stamp, *comp, *comp_nv;
    uint8_t *dead;
    cand *heap;
    size_t nheap, capheap;
    uint32_t *ring, *ring2; /* scratch, nv each */
    uint32_t *mark;
    uint32_t mark_gen;
} simp;

static int push32(srs_ctx *ctx, list32 *l, uint32_t x)
{
    if (l->n == l->cap) {
        uint32_t nc = l->cap ? 2 * l->cap : 8;
        uint32_t *na = srs_realloc(ctx, l->a, (size_t)l->cap * sizeof *na, (size_t)nc * sizeof *na);
        if (!na) return SRS_E_NOMEM;
        l->a = na, l->cap = nc;
    }
    l->a[l->n++] = x;
    return SRS_OK;
}

static void heap_up(cand *h, size_t i)
{
    cand c = h[i];
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (h[p].cost <= c.cost) break;
        h[i] = h[p];
        i = p;
    }
    h[i] = c;
}

static void heap_down(cand *h, size_t n, size_t i)
{
    cand c = h[i];
    for (;;) {
        size_t l = 2 * i + 1;
        if (l >= n) break;
        if (l + 1 < n && h[l + 1].cost < h[l].cost) l++;
        if (h[l].cost >= c.cost) break;
        h[i] = h[l];
        i = l;
    }
    h[i] = c;
}

static int heap_push(simp *s, cand c)
{
    if (s->nheap == s->capheap) {
        size_t nc = s->capheap ? 2 * s->capheap : 1024;
        cand *nh = srs_realloc(s->ctx, s->heap, s->capheap * sizeof *nh, nc * sizeof *nh);
        if (!nh) return SRS_E_NOMEM;
        s->heap = nh, s->capheap = nc;
    }
    s->heap[s->nheap] = c;
    heap_up(s->heap, s->nheap++);
    return SRS_OK;
}

static void add_plane(double *q, const double n[3], double d, double w)
{
    double a = n[0], b = n[1], c = n[2];
    q[0] += w * a * a, q[1] += w * a * b, q[2] += w * a * c, q[3] += w * a * d;
    q[4] += w * b * b, q[5] += w * b * c, q[6] += w * b * d;
    q[7] += w * c * c, q[8] += w * c * d, q[9] += w * d * d;
    q[10] += w;
}

static double quad_err(const double *qa, const double *qb, const double *p)
{
    double q[11];
    for (int k = 0; k < 11; k++) q[k] = qa[k] + qb[k];
    double x = p[0], y = p[1], z = p[2];
    double e = q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y +
               2 * q[5] * y * z + 2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9];
    return q[10] > 0 && e > 0 ? e / q[10] : 0;
}

static void face_n(const double *a, const double *b, const double *c, double n[3])
{
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

static int face_has(const simp *s, uint32_t f, uint32_t v)
{
    const uint32_t *t = s->fv + 3 * (size_t)f;
    return t[0] == v || t[1] == v || t[2] == v;
}

/* Neighbours of u into s->ring (marked with the current generation). */
static uint32_t ring_of(simp *s, uint32_t u, uint32_t *out)
{
    uint32_t n = 0;
    if (++s->mark_gen == 0) {
        memset(s->mark, 0, (size_t)s->nv * sizeof *s->mark);
        s->mark_gen = 1;
    }
    const list32 *l = &s->vf[u];
    for (uint32_t i = 0; i < l->n; i++) {
        const uint32_t *t = s->fv + 3 * (size_t)l->a[i];
        for (int k = 0; k < 3; k++)
            if (t[k] != u && s->mark[t[k]] != s->mark_gen) s->mark[t[k]] = s->mark_gen, out[n++] = t[k];
    }
    return n;
}

static uint32_t edge_faces(const simp *s, uint32_t u, uint32_t v)
{
    uint32_t c = 0;
    const list32 *l = &s->vf[u];
    for (uint32_t i = 0; i < l->n; i++) c += face_has(s, l->a[i], v);
    return c;
}

/* The boundary neighbours of boundary vertex u (two, as the input is a
 * manifold); returns their count. */
static int boundary_nbrs(simp *s, uint32_t u, uint32_t nb[2])
{
    uint32_t n = ring_of(s, u, s->ring2), c = 0;
    for (uint32_t i = 0; i < n; i++)
        if (edge_faces(s, u, s->ring2[i]) == 1) {
            if (c < 2) nb[c] = s->ring2[i];
            c++;
        }
    return (int)c;
}

/* Squared distance of p to the faces around v after u is collapsed into
 * v; stops early once under `enough`. *face gets the nearest. */
static double nearest_new(const simp *s, uint32_t u, uint32_t v, const double *p, double enough, uint32_t *face)
{
    double best = INFINITY, qq[3];
    const double *pv = s->pos + 3 * (size_t)v;
    for (int which = 0; which < 2; which++) {
        const list32 *l = which ? &s->vf[u] : &s->vf[v];
        for (uint32_t i = 0; i < l->n; i++) {
            uint32_t f = l->a[i];
            if (face_has(s, f, u) && face_has(s, f, v)) continue;
            const uint32_t *t = s->fv + 3 * (size_t)f;
            const double *c[3];
            for (int k = 0; k < 3; k++) c[k] = t[k] == u ? pv : s->pos + 3 * (size_t)t[k];
            double d = srs_closest_on_triangle(p, c[0], c[1], c[2], qq);
            if (d < best) {
                best = d;
                if (face) *face = f;
                if (best <= enough) return best;
            }
        }
    }
    return best;
}

/* Cost of collapsing u into v, or -1 when the collapse is not allowed:
 * it would change the topology (link condition, a boundary edge
 * collapsed across, a boundary loop or component too small), turn or
 * degenerate a face, make a needle. */
static double collapse_cost(simp *s, uint32_t u, uint32_t v, int full)
{
    uint32_t nuv = edge_faces(s, u, v);
    if (nuv == 0 || s->comp_nv[s->comp[u]] <= 4) return -1;
    uint32_t bu[2], bv[2];
    int ub = boundary_nbrs(s, u, bu);
    if (ub) {
        if (nuv != 1) return -1; /* a boundary vertex moves only along its boundary */
        if (boundary_nbrs(s, v, bv) < 2) return -1;
        uint32_t ou = bu[0] == v ? bu[1] : bu[0], ov = bv[0] == u ? bv[1] : bv[0];
        if (ou == ov) return -1; /* a loop of three edges */
    }
    else if (nuv != 2)
        return -1;
    /* link condition: the common neighbours are the faces' opposite corners */
    uint32_t nvr = ring_of(s, v, s->ring2), common = 0;
    (void)nvr;
    const list32 *lk = &s->vf[u];
    for (uint32_t i = 0; i < lk->n; i++) {
        const uint32_t *t = s->fv + 3 * (size_t)lk->a[i];
        for (int k = 0; k < 3; k++)
            if (t[k] != u && t[k] != v && s->mark[t[k]] == s->mark_gen) {
                s->mark[t[k]] = 0; /* count each once */
                common++;
            }
    }
    if (common != nuv) return -1;
    const double *pv = s->pos + 3 * (size_t)v;
    const list32 *lu = &s->vf[u];
    for (uint32_t i = 0; i < lu->n; i++) {
        uint32_t f = lu->a[i];
        if (face_has(s, f, v)) continue;
        const uint32_t *t = s->fv + 3 * (size_t)f;
        const double *p[3], *o[3];
        for (int k = 0; k < 3; k++) {
            o[k] = s->pos + 3 * (size_t)t[k];
            p[k] = t[k] == u ? pv : o[k];
        }
        double n0[3], n1[3];
        face_n(o[0], o[1], o[2], n0);
        face_n(p[0], p[1], p[2], n1);
        double l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
        double l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
        if (l1 <= 0 || l0 <= 0) return -1;
        if ((n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2]) < MAX_TURN_COS * l0 * l1) return -1;
        double a1 = srs_remesh_min_angle(p[0], p[1], p[2]);
        if (a1 < MIN_ANGLE_DEG && a1 < srs_remesh_min_angle(o[0], o[1], o[2])) return -1;
    }
    double qe = quad_err(s->q + 11 * (size_t)u, s->q + 11 * (size_t)v, pv);
    if (!full) return qe;
    /* the input vertices the faces of u stand for, against the new faces */
    double worst = 0;
    for (uint32_t i = 0; i < lu->n; i++) {
        const list32 *pl = &s->pts[lu->a[i]];
        for (uint32_t k = 0; k < pl->n; k++) {
            double d = nearest_new(s, u, v, s->pos + 3 * (size_t)pl->a[k], worst, NULL);
            if (d > worst) worst = d;
        }
    }
    /* and the other way: the new faces' centroids and edge midpoints to the
     * input (a face bridging a concave gap stands for no input vertex) */
    for (uint32_t i = 0; i < lu->n; i++) {
        uint32_t f = lu->a[i];
        if (face_has(s, f, v)) continue;
        const uint32_t *t = s->fv + 3 * (size_t)f;
        const double *c[3];
        for (int k = 0; k < 3; k++) c[k] = t[k] == u ? pv : s->pos + 3 * (size_t)t[k];
        double smp[4][3];
        for (int k = 0; k < 3; k++) {
            smp[0][k] = (c[0][k] + c[1][k] + c[2][k]) / 3;
            smp[1][k] = (c[0][k] + c[1][k]) / 2;
            smp[2][k] = (c[1][k] + c[2][k]) / 2;
            smp[3][k] = (c[2][k] + c[0][k]) / 2;
        }
        for (int j = 0; j < 4; j++) {
            double d = srs_bvh_nearest(s->bvh, smp[j], f, NULL);
            if (d > worst) worst = d;
        }
    }
    return worst + qe;
}

/* Both directions of edge (a, b), keyed by their quadric part: the
 * distances, most of the cost of a cost, are computed only for the entry
 * at the top of the heap, which then goes back with its full cost. The
 * quadric part is a lower bound of the full cost, so the collapse taken
 * is still the cheapest by full cost. */
static int push_edge(simp *s, uint32_t a, uint32_t b)
{
    for (int dir = 0; dir < 2; dir++) {
        uint32_t u = dir ? b : a, v = dir ? a : b;
        double c = collapse_cost(s, u, v, 0);
        if (c < 0) continue;
        int rc = heap_push(s, (cand){.cost = c, .u = u, .v = v, .su = s->stamp[u], .sv = s->stamp[v]});
        if (rc) return rc;
    }
    return SRS_OK;
}

static int collapse(simp *s, uint32_t u, uint32_t v, uint32_t *live)
{
    list32 *lu = &s->vf[u], *lv = &s->vf[v];
    /* the points of u's faces go to the nearest face after the collapse */
    s->moved.n = 0;
    for (uint32_t i = 0; i < lu->n; i++) {
        list32 *pl = &s->pts[lu->a[i]];
        for (uint32_t k = 0; k < pl->n; k++)
            if (push32(s->ctx, &s->moved, pl->a[k])) return SRS_E_NOMEM;
        pl->n = 0;
    }
    for (uint32_t k = 0; k < s->moved.n; k++) {
        uint32_t f = SRS_NONE;
        nearest_new(s, u, v, s->pos + 3 * (size_t)s->moved.a[k], 0, &f);
        if (f != SRS_NONE && push32(s->ctx, &s->pts[f], s->moved.a[k])) return SRS_E_NOMEM;
    }
    for (uint32_t i = 0; i < lu->n; i++) {
        uint32_t f = lu->a[i];
        uint32_t *t = s->fv + 3 * (size_t)f;
        if (face_has(s, f, v)) {
            for (int k = 0; k < 3; k++) {
                if (t[k] == u) continue;
                list32 *l = &s->vf[t[k]];
                for (uint32_t j = 0; j < l->n; j++)
                    if (l->a[j] == f) { l->a[j] = l->a[--l->n]; break; }
            }
            t[0] = t[1] = t[2] = SRS_NONE;
            (*live)--;
        }
        else {
            for (int k = 0; k < 3; k++)
                if (t[k] == u) t[k] = v;
            if (push32(s->ctx, lv, f)) return SRS_E_NOMEM;
        }
    }
    lu->n = 0;
    for (int k = 0; k < 11; k++) s->q[11 * (size_t)v + k] += s->q[11 * (size_t)u + k];
    s->dead[u] = 1;
    s->comp_nv[s->comp[u]]--;
    return SRS_OK;
}

static uint32_t find(uint32_t *p, uint32_t x)
{
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
}

void srs_collapse_log_free(srs_ctx *ctx, srs_collapse_log *log)
{
    if (!log) return;
    srs_free(ctx, log->step);
    memset(log, 0, sizeof *log);
}

/* The state after the first collapses of log down to target faces: each
 * vertex goes where its chain of collapses ends, and a face with two
 * corners on one vertex is gone, as it was when it was collapsed. */
static int replay(srs_ctx *ctx, const srs_flatmesh *in, const srs_collapse_log *log, uint64_t target,
                  uint32_t *dst, uint32_t *nf_out)
{
    uint32_t *to = srs_malloc(ctx, (size_t)in->nv * sizeof *to);
    if (!to) return SRS_E_NOMEM;
    for (uint64_t v = 0; v < in->nv; v++) to[v] = (uint32_t)v;
    uint64_t live = in->nf;
    for (uint32_t k = 0; k < log->n && live > target; k++) {
        to[log->step[3 * (size_t)k]] = log->step[3 * (size_t)k + 1];
        live = log->step[3 * (size_t)k + 2];
    }
    uint32_t out = 0;
    for (uint64_t f = 0; f < in->nf; f++) {
        uint32_t t[3];
        for (int c = 0; c < 3; c++) {
            uint32_t x = in->tri[3 * f + c];
            while (to[x] != x) x = to[x];
            t[c] = x;
        }
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
        memcpy(dst + 3 * (size_t)out++, t, sizeof t);
    }
    srs_free(ctx, to);
    *nf_out = out;
    return SRS_OK;
}

int srs_remesh_simplify(srs_ctx *ctx, const srs_flatmesh *in, const srs_bvh *bvh, uint64_t target_faces,
                        double max_error, srs_collapse_log *log, uint32_t *dst, uint32_t *nf_out)
{
    if (max_error > 0) log = NULL;
    if (log && log->valid && target_faces >= log->target) return replay(ctx, in, log, target_faces, dst, nf_out);
    if (log) {
        log->n = 0;
        log->valid = 0;
        log->target = target_faces;
    }
    simp s = {.ctx = ctx, .pos = in->pos, .bvh = bvh, .nv = (uint32_t)in->nv, .nf = (uint32_t)in->nf};
    int rc = SRS_OK;
    size_t nv = s.nv;
    s.fv = dst;
    memcpy(dst, in->tri, (size_t)s.nf * 3 * sizeof *dst);
    s.vf = srs_calloc(ctx, nv, sizeof *s.vf);
    s.pts = srs_calloc(ctx, s.nf, sizeof *s.pts);
    s.q = srs_calloc(ctx, nv * 11, sizeof *s.q);
    s.stamp = srs_calloc(ctx, nv, sizeof *s.stamp);
    s.comp = srs_malloc(ctx, nv * sizeof *s.comp);
    s.comp_nv = srs_calloc(ctx, nv, sizeof *s.comp_nv);
    s.dead = srs_calloc(ctx, nv, 1);
    s.ring = srs_malloc(ctx, nv * sizeof *s.ring);
    s.ring2 = srs_malloc(ctx, nv * sizeof *s.ring2);
    s.mark = srs_calloc(ctx, nv, sizeof *s.mark);
    uint32_t *todo = srs_malloc(ctx, (2 * nv + 8) * sizeof *todo), *inset = srs_calloc(ctx, nv, sizeof *inset);
    if (!s.vf || !s.pts || !s.q || !s.stamp || !s.comp || !s.comp_nv || !s.dead || !s.ring || !s.ring2 ||
        !s.mark || !todo || !inset) {
        rc = SRS_E_NOMEM;
        goto done;
    }
    for (size_t v = 0; v < nv; v++) s.comp[v] = (uint32_t)v;
    double ext = 0;
    for (int k = 0; k < 3; k++) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t v = 0; v < nv; v++) {
            double x = in->pos[3 * v + k];
            if (x < lo) lo = x;
            if (x > hi) hi = x;
        }
        ext += (hi - lo) * (hi - lo);
    }
    for (uint32_t f = 0; f < s.nf; f++) {
        const uint32_t *t = dst + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            if ((rc = push32(ctx, &s.vf[t[k]], f))) goto done;
        uint32_t a = find(s.comp, t[0]), b = find(s.comp, t[1]), c = find(s.comp, t[2]);
        s.comp[b] = a;
        s.comp[find(s.comp, c)] = a;
        const double *p0 = in->pos + 3 * (size_t)t[0], *p1 = in->pos + 3 * (size_t)t[1], *p2 = in->pos + 3 * (size_t)t[2];
        double n[3];
        face_n(p0, p1, p2, n);
        double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (l <= 0) continue;
        for (int k = 0; k < 3; k++) n[k] /= l;
        double d = -(n[0] * p0[0] + n[1] * p0[1] + n[2] * p0[2]);
        for (int k = 0; k < 3; k++) add_plane(s.q + 11 * (size_t)t[k], n, d, l / 2);
    }
    for (size_t v = 0; v < nv; v++)
        if (s.vf[v].n && (rc = push32(ctx, &s.pts[s.vf[v].a[0]], (uint32_t)v))) goto done;
    for (size_t v = 0; v < nv; v++) s.comp[v] = find(s.comp, (uint32_t)v);
    for (size_t v = 0; v < nv; v++) s.comp_nv[s.comp[v]]++;
    /* boundary edges: a plane through the edge, across the face, keeps the
     * boundary's shape in the quadric */
    for (uint32_t f = 0; f < s.nf; f++) {
        const uint32_t *t = dst + 3 * (size_t)f;
        for (int k = 0; k < 3; k++) {
            uint32_t a = t[k], b = t[(k + 1) % 3];
            if (edge_faces(&s, a, b) != 1) continue;
            const double *pa = in->pos + 3 * (size_t)a, *pb = in->pos + 3 * (size_t)b,
                         *pc = in->pos + 3 * (size_t)t[(k + 2) % 3];
            double fn[3], e[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]}, n[3];
            face_n(pa, pb, pc, fn);
            n[0] = e[1] * fn[2] - e[2] * fn[1];
            n[1] = e[2] * fn[0] - e[0] * fn[2];
            n[2] = e[0] * fn[1] - e[1] * fn[0];
            double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (l <= 0) continue;
            for (int c = 0; c < 3; c++) n[c] /= l;
            double d = -(n[0] * pa[0] + n[1] * pa[1] + n[2] * pa[2]);
            double w = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            add_plane(s.q + 11 * (size_t)a, n, d, w);
            add_plane(s.q + 11 * (size_t)b, n, d, w);
        }
    }
    for (uint32_t f = 0; f < s.nf; f++) {
        const uint32_t *t = dst + 3 * (size_t)f;
        for (int k = 0; k < 3; k++) {
            uint32_t a = t[k], b = t[(k + 1) % 3];
            /* each interior edge once (from the face where a < b), boundary edges always */
            if (a > b && edge_faces(&s, a, b) == 2) continue;
            if ((rc = push_edge(&s, a, b))) goto done;
        }
    }
    double stop = max_error > 0 ? (max_error * max_error) * ext : INFINITY;
    uint32_t live = s.nf, gen = 0;
    uint64_t step = 0, todo_collapses = live > target_faces ? (live - target_faces) / 2 : 0;
    srs_meter m;
    srs_meter_begin(&m, ctx, "remesh simplify", todo_collapses ? todo_collapses : 1);
    while (s.nheap && (max_error > 0 || live > target_faces)) {
        cand c = s.heap[0];
        s.heap[0] = s.heap[--s.nheap];
        if (s.nheap) heap_down(s.heap, s.nheap, 0);
        if (s.dead[c.u] || s.dead[c.v] || c.su != s.stamp[c.u] || c.sv != s.stamp[c.v]) continue;
        if (c.cost > stop) break;
        if (!c.full) {
            c.cost = collapse_cost(&s, c.u, c.v, 1);
            c.full = 1;
            if ((rc = heap_push(&s, c))) goto done;
            continue;
        }
        if ((rc = collapse(&s, c.u, c.v, &live))) goto done;
        if (log) {
            if (log->n == log->cap) {
                uint32_t nc = log->cap ? 2 * log->cap : 1024;
                uint32_t *ns = srs_realloc(ctx, log->step, (size_t)log->cap * 3 * sizeof *ns, (size_t)nc * 3 * sizeof *ns);
                if (!ns) { rc = SRS_E_NOMEM; goto done; }
                log->step = ns, log->cap = nc;
            }
            uint32_t *e = log->step + 3 * (size_t)log->n++;
            e[0] = c.u, e[1] = c.v, e[2] = live;
        }
        if ((++step & 63) == 0) srs_meter_at(&m, step);
        /* every edge of v's ring and their rings has other faces now */
        uint32_t n = ring_of(&s, c.v, s.ring), nt = 0;
        if (++gen == 0) memset(inset, 0, nv * sizeof *inset), gen = 1;
        todo[nt++] = c.v, inset[c.v] = gen;
        for (uint32_t i = 0; i < n; i++) todo[nt++] = s.ring[i], inset[s.ring[i]] = gen;
        for (uint32_t i = 0; i < nt; i++) s.stamp[todo[i]]++;
        for (uint32_t i = 0; i < nt; i++) {
            uint32_t w = todo[i];
            uint32_t nr = ring_of(&s, w, s.ring);
            /* ring_of reuses s.ring: copy out before push_edge clobbers it */
            uint32_t *tmp = todo + nt;
            memcpy(tmp, s.ring, nr * sizeof *tmp);
            for (uint32_t j = 0; j < nr; j++) {
                uint32_t x = tmp[j];
                if (inset[x] == gen && x < w) continue;
                if ((rc = push_edge(&s, w, x))) goto done;
            }
        }
    }
    srs_meter_end(&m);
    uint32_t out = 0;
    for (uint32_t f = 0; f < s.nf; f++)
        if (dst[3 * (size_t)f] != SRS_NONE) {
            memmove(dst + 3 * (size_t)out, dst + 3 * (size_t)f, 3 * sizeof *dst);
            out++;
        }
    *nf_out = out;
    if (log) log->valid = 1;
done:
    if (s.vf)
        for (size_t v = 0; v < nv; v++) srs_free(ctx, s.vf[v].a);
    if (s.pts)
        for (size_t f = 0; f < s.nf; f++) srs_free(ctx, s.pts[f].a);
    srs_free(ctx, s.moved.a);
    srs_free(ctx, s.vf);
    srs_free(ctx, s.pts);
    srs_free(ctx, s.q);
    srs_free(ctx, s.stamp);
    srs_free(ctx, s.comp);
    srs_free(ctx, s.comp_nv);
    srs_free(ctx, s.dead);
    srs_free(ctx, s.ring);
    srs_free(ctx, s.ring2);
    srs_free(ctx, s.mark);
    srs_free(ctx, todo);
    srs_free(ctx, inset);
    srs_free(ctx, s.heap);
    return rc;
}
