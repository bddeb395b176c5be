/* raycast.c -- a bounding-volume hierarchy for line-triangle hits (the
 * projection of predicted points along their normal). The closest-point
 * index is bvh.h; this one answers the other question with the same build
 * rule (median split on the longest centroid axis). */
#include "remesh/remesh.h"

#include <math.h>
#include <string.h>

#define LEAF 4

typedef struct {
    double lo[3], hi[3];
    uint32_t first, count; /* leaf: triangles [first, first+count); inner: count 0, first = right child */
} rnode;

struct srs_raybvh {
    const double *pos;
    const uint32_t *tri;
    uint32_t *order;
    rnode *nodes;
    uint32_t nnodes;
};

static double centroid(const srs_raybvh *b, uint32_t t, int axis)
{
    const uint32_t *v = b->tri + 3 * (size_t)t;
    return b->pos[3 * (size_t)v[0] + axis] + b->pos[3 * (size_t)v[1] + axis] + b->pos[3 * (size_t)v[2] + axis];
}

/* Quickselect: order[lo, hi) partitioned around its k-th element by the
 * centroid on axis (ties by triangle index, so the tree is deterministic). */
static void select_k(srs_raybvh *b, uint32_t lo, uint32_t hi, uint32_t k, int axis)
{
    uint32_t *o = b->order;
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        double pv = centroid(b, o[mid], axis);
        uint32_t pi = o[mid];
        uint32_t i = lo, j = hi - 1;
        while (i <= j) {
            while (1) {
                double c = centroid(b, o[i], axis);
                if (c < pv || (c == pv && o[i] < pi)) i++;
                else break;
            }
            while (1) {
                double c = centroid(b, o[j], axis);
                if (c > pv || (c == pv && o[j] > pi)) j--;
                else break;
            }
            if (i <= j) {
                uint32_t t = o[i];
                o[i] = o[j], o[j] = t;
                i++;
                if (j == 0) break;
                j--;
            }
        }
        if (k <= j) hi = j + 1;
        else if (k >= i) lo = i;
        else return;
    }
}

static uint32_t build(srs_raybvh *b, uint32_t lo, uint32_t hi)
{
    uint32_t id = b->nnodes++;
    rnode *n = &b->nodes[id];
    double clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 3; k++) n->lo[k] = INFINITY, n->hi[k] = -INFINITY;
    for (uint32_t i = lo; i < hi; i++) {
        const uint32_t *v = b->tri + 3 * (size_t)b->order[i];
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++) {
                double x = b->pos[3 * (size_t)v[c] + k];
                if (x < n->lo[k]) n->lo[k] = x;
                if (x > n->hi[k]) n->hi[k] = x;
            }
        for (int k = 0; k < 3; k++) {
            double c = centroid(b, b->order[i], k);
            if (c < clo[k]) clo[k] = c;
            if (c > chi[k]) chi[k] = c;
        }
    }
    if (hi - lo <= LEAF) {
        n->first = lo, n->count = hi - lo;
        return id;
    }
    int axis = 0;
    for (int k = 1; k < 3; k++)
        if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    uint32_t mid = lo + (hi - lo) / 2;
    select_k(b, lo, hi, mid, axis);
    n->count = 0;
    build(b, lo, mid);
    uint32_t right = build(b, mid, hi);
    b->nodes[id].first = right;
    return id;
}

int srs_raybvh_build(srs_ctx *ctx, const double *pos, uint64_t nv, const uint32_t *tri,
                     uint64_t nf, srs_raybvh **out)
{
    *out = NULL;
    if (nf == 0 || nf > UINT32_MAX / 2 || nv > UINT32_MAX) return srs_fail(ctx, SRS_E_ARG, "ray index: bad mesh size");
    for (uint64_t i = 0; i < nf * 3; i++)
        if (tri[i] >= nv) return srs_fail(ctx, SRS_E_ARG, "ray index: vertex index out of range");
    srs_raybvh *b = srs_calloc(ctx, 1, sizeof *b);
    if (!b) return SRS_E_NOMEM;
    b->pos = pos;
    b->tri = tri;
    b->order = srs_malloc(ctx, nf * sizeof *b->order);
    b->nodes = srs_malloc(ctx, 2 * nf * sizeof *b->nodes);
    if (!b->order || !b->nodes) {
        srs_raybvh_free(ctx, b);
        return SRS_E_NOMEM;
    }
    for (uint32_t i = 0; i < nf; i++) b->order[i] = i;
    build(b, 0, (uint32_t)nf);
    *out = b;
    return SRS_OK;
}

void srs_raybvh_free(srs_ctx *ctx, srs_raybvh *b)
{
    if (!b) return;
    srs_free(ctx, b->order);
    srs_free(ctx, b->nodes);
    srs_free(ctx, b);
}

/* Parameter interval of the line inside the box, clipped to [-lim, lim]. */
static int box_hit(const rnode *n, const double o[3], const double inv[3], double lim)
{
    double t0 = -lim, t1 = lim;
    for (int k = 0; k < 3; k++) {
        if (isinf(inv[k])) {
            if (o[k] < n->lo[k] || o[k] > n->hi[k]) return 0;
            continue;
        }
        double a = (n->lo[k] - o[k]) * inv[k], c = (n->hi[k] - o[k]) * inv[k];
        if (a > c) { double t = a; a = c; c = t; }
        if (a > t0) t0 = a;
        if (c < t1) t1 = c;
        if (t0 > t1) return 0;
    }
    return 1;
}

int srs_raybvh_hit(const srs_raybvh *b, const double o[3], const double d[3], double tmax,
                   double hit[3], uint32_t *face)
{
    double inv[3];
    for (int k = 0; k < 3; k++) inv[k] = d[k] != 0 ? 1 / d[k] : INFINITY;
    double best = tmax;
    uint32_t bf = SRS_NONE;
    uint32_t stack[128];
    unsigned sp = 0;
    stack[sp++] = 0;
    while (sp) {
        const rnode *n = &b->nodes[stack[--sp]];
        if (!box_hit(n, o, inv, best)) continue;
        if (n->count == 0) {
            if (sp + 2 > 128) continue; /* cannot happen: depth is log2(nf) + 1 */
            stack[sp++] = n->first;
            stack[sp++] = (uint32_t)(n - b->nodes) + 1;
            continue;
        }
        for (uint32_t i = n->first; i < n->first + n->count; i++) {
            uint32_t t = b->order[i];
            const double *p0 = b->pos + 3 * (size_t)b->tri[3 * (size_t)t];
            const double *p1 = b->pos + 3 * (size_t)b->tri[3 * (size_t)t + 1];
            const double *p2 = b->pos + 3 * (size_t)b->tri[3 * (size_t)t + 2];
            double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
            double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
            double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
            if (nrm[0] * d[0] + nrm[1] * d[1] + nrm[2] * d[2] <= 0) continue;
            double pv[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
            double det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
            if (det == 0) continue;
            double s[3] = {o[0] - p0[0], o[1] - p0[1], o[2] - p0[2]};
            double u = (s[0] * pv[0] + s[1] * pv[1] + s[2] * pv[2]) / det;
            if (u < 0 || u > 1) continue;
            double q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
            double v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
            if (v < 0 || u + v > 1) continue;
            double tt = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
            if (fabs(tt) < best || (fabs(tt) == best && bf != SRS_NONE && t < bf)) {
                best = fabs(tt);
                bf = t;
                for (int k = 0; k < 3; k++) hit[k] = o[k] + tt * d[k];
            }
        }
    }
    if (bf == SRS_NONE) return 0;
    *face = bf;
    return 1;
}
