/* bvh.c -- exact point-triangle distance and nearest-triangle queries. */
#include "mesh/bvh.h"

#include "core/store.h"

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

enum { LEAF_MAX = 4, STACK_MAX = 64 };

_Static_assert(SRS_BVH_PACKET <= 64, "packet size");

/* Bounds are floats relative to the centre of the whole mesh, so their
 * precision follows the mesh's extent, not its distance from the origin. */
typedef struct {
    float lo[3], hi[3];
    uint32_t a; /* leaf: first slot in perm; inner: index of the right child */
    uint32_t n; /* leaf: triangle count (>= 1); inner: 0 */
} bvh_node;

/* A bounding sphere per triangle, in leaf order: a cheap test that skips
 * most triangles of a visited leaf without touching their vertices. */
typedef struct {
    float c[3], r; /* relative to origin; r rounded up so the sphere holds the triangle */
} bvh_sphere;

struct srs_bvh {
    const double *pos;
    const uint32_t *tri;
    uint32_t nf, nnodes;
    unsigned depth;
    double origin[3];
    bvh_node *node;
    uint32_t *perm;
    bvh_sphere *sph; /* nf, indexed like perm */
    srs_store st[3]; /* srs_bvh_build_pool: node, perm, sph; else empty */
};

/* ---- point-triangle distance ------------------------------------------- */

static inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void sub3(double r[3], const double a[3], const double b[3])
{
    r[0] = a[0] - b[0];
    r[1] = a[1] - b[1];
    r[2] = a[2] - b[2];
}

/* r = a + t*d */
static inline void axpy3(double r[3], const double a[3], double t, const double d[3])
{
    r[0] = a[0] + t * d[0];
    r[1] = a[1] + t * d[1];
    r[2] = a[2] + t * d[2];
}

static inline double dist2(const double p[3], const double q[3])
{
    double d[3];
    sub3(d, p, q);
    return dot3(d, d);
}

double srs_closest_on_segment(const double p[3], const double a[3], const double b[3],
                              double q[3])
{
    double ab[3], ap[3];
    sub3(ab, b, a);
    sub3(ap, p, a);
    double len2 = dot3(ab, ab), t = 0;
    if (len2 > 0) {
        t = dot3(ap, ab) / len2;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
    }
    if (t == 1) memcpy(q, b, 3 * sizeof *q); /* exact endpoint, not a + 1*(b - a) */
    else axpy3(q, a, t, ab);
    return dist2(p, q);
}

/* The fallback for triangles whose Voronoi-region tests are meaningless
 * (zero area, or sign tests spoiled by rounding on near-degenerate ones). */
static double closest_on_edges(const double p[3], const double a[3], const double b[3],
                               const double c[3], double q[3])
{
    double t[3];
    double best = srs_closest_on_segment(p, a, b, q);
    double d = srs_closest_on_segment(p, b, c, t);
    if (d < best) { best = d; memcpy(q, t, sizeof t); }
    d = srs_closest_on_segment(p, c, a, t);
    if (d < best) { best = d; memcpy(q, t, sizeof t); }
    return best;
}

static inline double at_point(const double p[3], const double v[3], double q[3])
{
    memcpy(q, v, 3 * sizeof *q);
    return dist2(p, v);
}

double srs_closest_on_triangle(const double p[3], const double a[3], const double b[3],
                               const double c[3], double q[3])
{
    double tmp[3], ab[3], ac[3], ap[3], bp[3], cp[3], bc[3];
    if (!q) q = tmp;
    sub3(ab, b, a);
    sub3(ac, c, a);
    sub3(ap, p, a);
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0) return at_point(p, a, q);
    sub3(bp, p, b);
    double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3) return at_point(p, b, q);
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double den = d1 - d3; /* |ab|^2 */
        if (!(den > 0)) return closest_on_edges(p, a, b, c, q);
        axpy3(q, a, d1 / den, ab);
        return dist2(p, q);
    }
    sub3(cp, p, c);
    double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6) return at_point(p, c, q);
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double den = d2 - d6; /* |ac|^2 */
        if (!(den > 0)) return closest_on_edges(p, a, b, c, q);
        axpy3(q, a, d2 / den, ac);
        return dist2(p, q);
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        double den = (d4 - d3) + (d5 - d6); /* |bc|^2 */
        if (!(den > 0)) return closest_on_edges(p, a, b, c, q);
        sub3(bc, c, b);
        axpy3(q, b, (d4 - d3) / den, bc);
        return dist2(p, q);
    }
    /* Face region: the distance to the plane, from the normal itself and not
     * from Ericson's barycentrics (which lose precision as 1/sin^2 of the
     * sharpest angle, the plane distance only as 1/sin). Below sin = 1e-8
     * the triangle is a segment for all purposes: its edges are exact to
     * within half its width. */
    double n[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
                   ab[0] * ac[1] - ab[1] * ac[0]};
    double nn = dot3(n, n);
    if (!(nn > 1e-16 * dot3(ab, ab) * dot3(ac, ac))) return closest_on_edges(p, a, b, c, q);
    double h = dot3(n, ap);
    axpy3(q, p, -h / nn, n);
    return h * h / nn;
}

static inline double tri_d2(const srs_bvh *b, uint32_t f, const double p[3])
{
    const uint32_t *t = b->tri + 3 * (size_t)f;
    double q[3];
    return srs_closest_on_triangle(p, b->pos + 3 * (size_t)t[0], b->pos + 3 * (size_t)t[1],
                                   b->pos + 3 * (size_t)t[2], q);
}

/* ---- build --------------------------------------------------------------- */

static float round_down(double x)
{
    if (x < -FLT_MAX) return -INFINITY;
    if (x > FLT_MAX) return FLT_MAX;
    float f = (float)x;
    return (double)f > x ? nextafterf(f, -INFINITY) : f;
}

static float round_up(double x)
{
    if (x > FLT_MAX) return INFINITY;
    if (x < -FLT_MAX) return -FLT_MAX;
    float f = (float)x;
    return (double)f < x ? nextafterf(f, INFINITY) : f;
}

/* A triangle during the build: its centroid beside its index, moved with
 * it, so that the selections read their keys in sequence instead of
 * through the permutation (the build was bound by those cache misses). */
typedef struct {
    double c[3];
    uint32_t f, pad;
} build_item;

typedef struct {
    srs_bvh *b;
    build_item *it; /* nf, in the order perm will get */
    int axis;
} build_state;

/* Strict total order on triangles along an axis: centroid, then index, so
 * that equal centroids never stall the selection. */
static inline int before(int axis, const build_item *x, const build_item *y)
{
    double a = x->c[axis], c = y->c[axis];
    return a < c || (a == c && x->f < y->f);
}

/* Wirth's selection: v[k] becomes the k-th smallest, smaller ones before it. */
static void select_kth(int axis, build_item *v, ptrdiff_t n, ptrdiff_t k)
{
    ptrdiff_t l = 0, r = n - 1;
    while (l < r) {
        build_item x = v[k];
        ptrdiff_t i = l, j = r;
        do {
            while (before(axis, &v[i], &x)) i++;
            while (before(axis, &x, &v[j])) j--;
            if (i <= j) {
                build_item t = v[i];
                v[i] = v[j];
                v[j] = t;
                i++;
                j--;
            }
        } while (i <= j);
        if (j < k) l = i;
        if (k < i) r = j;
    }
}

static void leaf_bounds(const srs_bvh *b, bvh_node *nd, uint32_t first, uint32_t n)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = first; i < first + n; i++)
        for (int c = 0; c < 3; c++) {
            const double *v = b->pos + 3 * (size_t)b->tri[3 * (size_t)b->perm[i] + c];
            for (int k = 0; k < 3; k++) {
                if (v[k] < lo[k]) lo[k] = v[k];
                if (v[k] > hi[k]) hi[k] = v[k];
            }
        }
    for (int k = 0; k < 3; k++) {
        nd->lo[k] = round_down(lo[k] - b->origin[k]);
        nd->hi[k] = round_up(hi[k] - b->origin[k]);
    }
}

static void leaf_spheres(srs_bvh *b)
{
    for (uint32_t i = 0; i < b->nf; i++) {
        const uint32_t *t = b->tri + 3 * (size_t)b->perm[i];
        double c[3] = {0, 0, 0}, r2 = 0;
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 3; k++) c[k] += (b->pos[3 * (size_t)t[j] + k] - b->origin[k]) / 3;
        bvh_sphere *s = &b->sph[i];
        for (int k = 0; k < 3; k++) s->c[k] = (float)c[k]; /* |c| <= the extent: no overflow */
        for (int j = 0; j < 3; j++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++) {
                double d = b->pos[3 * (size_t)t[j] + k] - b->origin[k] - s->c[k];
                d2 += d * d;
            }
            if (d2 > r2) r2 = d2;
        }
        s->r = nextafterf(round_up(sqrt(r2)), INFINITY); /* margin for the double rounding */
    }
}

static int longest_centroid_axis(const build_item *v, uint32_t n)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = 0; i < n; i++) {
        const double *c = v[i].c;
        for (int k = 0; k < 3; k++) {
            if (c[k] < lo[k]) lo[k] = c[k];
            if (c[k] > hi[k]) hi[k] = c[k];
        }
    }
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (hi[k] - lo[k] > hi[ax] - lo[ax]) ax = k;
    return ax;
}

/* Builds the subtree of perm[first, first + n); returns its node index. */
static uint32_t build_node(build_state *s, uint32_t first, uint32_t n, unsigned depth)
{
    srs_bvh *b = s->b;
    uint32_t id = b->nnodes++;
    bvh_node *nd = &b->node[id];
    if (depth > b->depth) b->depth = depth;
    if (n <= LEAF_MAX) {
        nd->a = first;
        nd->n = n;
        for (uint32_t i = first; i < first + n; i++) b->perm[i] = s->it[i].f;
        leaf_bounds(b, nd, first, n);
        return id;
    }
    s->axis = longest_centroid_axis(s->it + first, n);
    uint32_t half = n / 2;
    select_kth(s->axis, s->it + first, n, half);
    build_node(s, first, half, depth + 1);
    uint32_t right = build_node(s, first + half, n - half, depth + 1);
    nd = &b->node[id]; /* (the array does not move, but keep the re-read explicit) */
    const bvh_node *l = &b->node[id + 1], *r = &b->node[right];
    for (int k = 0; k < 3; k++) {
        nd->lo[k] = l->lo[k] < r->lo[k] ? l->lo[k] : r->lo[k];
        nd->hi[k] = l->hi[k] > r->hi[k] ? l->hi[k] : r->hi[k];
    }
    nd->a = right;
    nd->n = 0;
    return id;
}

/* Nodes of a subtree of n triangles: leaves hold 3..4 triangles when n > 4
 * (halves of n >= 5 are >= 2, and so on), hence at most n nodes; exact count. */
static uint64_t node_count(uint64_t n)
{
    if (n <= LEAF_MAX) return 1;
    return 1 + node_count(n / 2) + node_count(n - n / 2);
}

static int check_mesh(srs_ctx *ctx, uint64_t nv, const uint32_t *tri, uint64_t nf)
{
    if (nf == 0) return srs_fail(ctx, SRS_E_ARG, "spatial index: the mesh has no triangles");
    if (nf >= UINT32_MAX || nv > UINT32_MAX)
        return srs_fail(ctx, SRS_E_ARG, "spatial index: %llu triangles / %llu vertices exceed 32-bit indexing",
                        (unsigned long long)nf, (unsigned long long)nv);
    for (uint64_t i = 0; i < 3 * nf; i++)
        if (tri[i] >= nv)
            return srs_fail(ctx, SRS_E_ARG, "spatial index: triangle %llu uses vertex %u of %llu",
                            (unsigned long long)(i / 3), tri[i], (unsigned long long)nv);
    return SRS_OK;
}

static void centroids_and_origin(srs_bvh *b, build_item *it)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t f = 0; f < b->nf; f++) {
        it[f].f = f;
        double *c = it[f].c;
        c[0] = c[1] = c[2] = 0;
        for (int j = 0; j < 3; j++) {
            const double *v = b->pos + 3 * (size_t)b->tri[3 * (size_t)f + j];
            for (int k = 0; k < 3; k++) {
                c[k] += v[k] / 3;
                if (v[k] < lo[k]) lo[k] = v[k];
                if (v[k] > hi[k]) hi[k] = v[k];
            }
        }
    }
    for (int k = 0; k < 3; k++) b->origin[k] = 0.5 * lo[k] + 0.5 * hi[k];
}

/* The arrays of a BVH of nf triangles and nn nodes, and the build's
 * items (build_item): from pool when given (zeroed), else the heap. */
static int bvh_arrays(srs_ctx *ctx, srs_store_pool *pool, srs_bvh *b, uint64_t nf, uint64_t nn,
                      srs_store *cen)
{
    if (!pool) {
        b->node = srs_calloc(ctx, (size_t)nn, sizeof *b->node);
        b->perm = srs_calloc(ctx, (size_t)nf, sizeof *b->perm);
        b->sph = srs_calloc(ctx, (size_t)nf, sizeof *b->sph);
        cen->data = srs_calloc(ctx, (size_t)nf, sizeof(build_item));
        return b->node && b->perm && b->sph && cen->data ? SRS_OK : SRS_E_NOMEM;
    }
    size_t bytes[4] = {(size_t)nn * sizeof *b->node, (size_t)nf * sizeof *b->perm, (size_t)nf * sizeof *b->sph,
                       (size_t)nf * sizeof(build_item)};
    srs_store *st[4] = {&b->st[0], &b->st[1], &b->st[2], cen};
    for (int i = 0; i < 4; i++) {
        int rc = srs_store_alloc(ctx, pool, bytes[i], st[i]);
        if (rc) return rc;
        srs_rss_memset(ctx, st[i]->data, 0, bytes[i]);
    }
    b->node = b->st[0].data;
    b->perm = b->st[1].data;
    b->sph = b->st[2].data;
    return SRS_OK;
}

int srs_bvh_build(srs_ctx *ctx, const double *pos, uint64_t nv, const uint32_t *tri,
                  uint64_t nf, srs_bvh **out)
{
    return srs_bvh_build_pool(ctx, NULL, pos, nv, tri, nf, out);
}

int srs_bvh_build_pool(srs_ctx *ctx, srs_store_pool *pool, const double *pos, uint64_t nv,
                       const uint32_t *tri, uint64_t nf, srs_bvh **out)
{
    *out = NULL;
    int rc = check_mesh(ctx, nv, tri, nf);
    if (rc) return rc;
    srs_bvh *b = srs_calloc(ctx, 1, sizeof *b);
    srs_store cen;
    memset(&cen, 0, sizeof cen);
    cen.fd = -1;
    if (b) {
        for (int i = 0; i < 3; i++) b->st[i].fd = -1;
        rc = bvh_arrays(ctx, pool, b, nf, node_count(nf), &cen);
    }
    if (!b || rc) {
        if (pool) srs_store_free(ctx, &cen);
        else srs_free(ctx, cen.data);
        srs_bvh_free(ctx, b);
        return rc == SRS_E_IO ? rc : srs_fail(ctx, SRS_E_NOMEM, "spatial index: out of memory for %llu triangles",
                                              (unsigned long long)nf);
    }
    b->pos = pos;
    b->tri = tri;
    b->nf = (uint32_t)nf;
    centroids_and_origin(b, cen.data);
    build_state s = {b, cen.data, 0};
    build_node(&s, 0, b->nf, 1);
    if (pool) srs_store_free(ctx, &cen);
    else srs_free(ctx, cen.data);
    leaf_spheres(b);
    if (b->depth >= STACK_MAX) { /* median splits give depth ~log2(nf): unreachable */
        srs_bvh_free(ctx, b);
        return srs_fail(ctx, SRS_E_GENERIC, "spatial index: tree too deep");
    }
    *out = b;
    return SRS_OK;
}

void srs_bvh_free(srs_ctx *ctx, srs_bvh *b)
{
    if (!b) return;
    if (b->st[0].pool || b->st[1].pool || b->st[2].pool) {
        for (int i = 0; i < 3; i++) srs_store_free(ctx, &b->st[i]);
    } else {
        srs_free(ctx, b->node);
        srs_free(ctx, b->perm);
        srs_free(ctx, b->sph);
    }
    srs_free(ctx, b);
}

uint32_t srs_bvh_nodes(const srs_bvh *b) { return b->nnodes; }
unsigned srs_bvh_depth(const srs_bvh *b) { return b->depth; }

/* ---- query --------------------------------------------------------------- */

static inline double dmax(double a, double b) { return a > b ? a : b; }

/* Squared distance between a node's box and the box [lo, hi] of the query
 * points (lo == hi for one point): a lower bound for every one of them.
 * Branch-free: at most one of the two differences is positive. With SSE2
 * (every x86-64) x and y go in one register; the operations and their
 * order are those of the plain loop, so the bits are the same. */
static inline double box_d2(const bvh_node *nd, const double lo[3], const double hi[3])
{
#if defined(__SSE2__)
    __m128d nlo = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64((const __m128i *)nd->lo)));
    __m128d nhi = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64((const __m128i *)nd->hi)));
    __m128d t = _mm_max_pd(_mm_max_pd(_mm_sub_pd(nlo, _mm_loadu_pd(hi)), _mm_sub_pd(_mm_loadu_pd(lo), nhi)),
                           _mm_setzero_pd());
    t = _mm_mul_pd(t, t);
    double tz = dmax(dmax((double)nd->lo[2] - hi[2], lo[2] - (double)nd->hi[2]), 0.0);
    return (_mm_cvtsd_f64(t) + _mm_cvtsd_f64(_mm_unpackhi_pd(t, t))) + tz * tz;
#else
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        double t = dmax(dmax((double)nd->lo[k] - hi[k], lo[k] - (double)nd->hi[k]), 0.0);
        d2 += t * t;
    }
    return d2;
#endif
}

/* Squared distance from q to the centre of s (as box_d2, SSE2 when there). */
static inline double sphere_d2(const bvh_sphere *s, const double q[3])
{
#if defined(__SSE2__)
    __m128d d = _mm_sub_pd(_mm_loadu_pd(q), _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64((const __m128i *)s->c))));
    d = _mm_mul_pd(d, d);
    double dz = q[2] - s->c[2];
    return (_mm_cvtsd_f64(d) + _mm_cvtsd_f64(_mm_unpackhi_pd(d, d))) + dz * dz;
#else
    double dx = q[0] - s->c[0], dy = q[1] - s->c[1], dz = q[2] - s->c[2];
    return dx * dx + dy * dy + dz * dz;
#endif
}

/* One point against the triangles of a leaf: a triangle whose bounding
 * sphere lies farther than the current best is skipped without computing
 * its distance, and so is the hint, whose distance the best already holds
 * (the same value, so skipping it changes no bit). */
static inline void leaf_point(const srs_bvh *b, const bvh_node *nd, const double q[3], const double p[3],
                              uint32_t hint, double *best, double *sbest, uint32_t *face)
{
    for (uint32_t k = nd->a; k < nd->a + nd->n; k++) {
        const bvh_sphere *s = &b->sph[k];
        double reach = s->r + *sbest;
        if (sphere_d2(s, q) > reach * reach) continue;
        uint32_t f = b->perm[k];
        if (f == hint) continue;
        double d = tri_d2(b, f, p);
        if (d < *best) {
            *best = d;
            *face = f;
            *sbest = sqrt(d);
        }
    }
}

/* What a query carries through the descent: the points (p as given, q
 * relative to the origin), their box, and per point the best squared
 * distance, its root and its face so far. */
typedef struct {
    const double (*p)[3];
    double q[SRS_BVH_PACKET][3];
    double lo[3], hi[3];
    double *best, sbest[SRS_BVH_PACKET];
    uint32_t *face;
    uint32_t hint; /* its distance is in every best from the start; SRS_NONE */
    unsigned n;
} query;

/* The per-leaf work; returns the new pruning bound (the largest best). */
typedef double (*leaf_fn)(const srs_bvh *b, const bvh_node *nd, query *qy);

static inline double leaf_one(const srs_bvh *b, const bvh_node *nd, query *qy)
{
    leaf_point(b, nd, qy->q[0], qy->p[0], qy->hint, qy->best, qy->sbest, qy->face);
    return qy->best[0];
}

static inline double leaf_packet(const srs_bvh *b, const bvh_node *nd, query *qy)
{
    double worst = 0;
    for (unsigned i = 0; i < qy->n; i++) {
        if (box_d2(nd, qy->q[i], qy->q[i]) < qy->best[i])
            leaf_point(b, nd, qy->q[i], qy->p[i], qy->hint, &qy->best[i], &qy->sbest[i], &qy->face[i]);
        worst = dmax(worst, qy->best[i]);
    }
    return worst;
}

/* Depth-first descent, nearer child first, the other one stacked with its
 * box distance and dropped when the bound has fallen below it. Always
 * inlined, so that each caller gets its own copy with its leaf work called
 * directly (no indirect call in the inner loop). */
static inline __attribute__((always_inline)) void descend(const srs_bvh *b, query *qy, double bound,
                                                         leaf_fn leaf)
{
    struct {
        uint32_t node;
        double d2;
    } stack[STACK_MAX];
    int sp = 0;
    uint32_t i = 0;
    int have = box_d2(&b->node[0], qy->lo, qy->hi) < bound;
    while (have) {
        const bvh_node *nd = &b->node[i];
        if (nd->n) {
            bound = leaf(b, nd, qy);
        } else {
            uint32_t l = i + 1, r = nd->a;
            double dl = box_d2(&b->node[l], qy->lo, qy->hi), dr = box_d2(&b->node[r], qy->lo, qy->hi);
            if (dr < dl) {
                uint32_t t = l; l = r; r = t;
                double td = dl; dl = dr; dr = td;
            }
            if (dl < bound) {
                if (dr < bound) {
                    stack[sp].node = r;
                    stack[sp].d2 = dr;
                    sp++;
                }
                i = l;
                continue;
            }
        }
        have = 0;
        while (sp > 0) {
            sp--;
            if (stack[sp].d2 < bound) { i = stack[sp].node; have = 1; break; }
        }
    }
}

/* Fills qy for n points with the hint's distances as the first bests;
 * returns the largest of them. */
static double query_init(const srs_bvh *b, const double (*p)[3], unsigned n, uint32_t hint,
                         double *d2, uint32_t *face, query *qy)
{
    double worst = 0;
    qy->p = p;
    qy->n = n;
    qy->best = d2;
    qy->face = face;
    qy->hint = hint < b->nf ? hint : SRS_NONE;
    for (int k = 0; k < 3; k++) qy->lo[k] = INFINITY, qy->hi[k] = -INFINITY;
    for (unsigned i = 0; i < n; i++) {
        sub3(qy->q[i], p[i], b->origin);
        for (int k = 0; k < 3; k++) {
            if (qy->q[i][k] < qy->lo[k]) qy->lo[k] = qy->q[i][k];
            if (qy->q[i][k] > qy->hi[k]) qy->hi[k] = qy->q[i][k];
        }
        d2[i] = hint < b->nf ? tri_d2(b, hint, p[i]) : INFINITY;
        face[i] = hint < b->nf ? hint : 0;
        qy->sbest[i] = sqrt(d2[i]);
        worst = dmax(worst, d2[i]);
    }
    return worst;
}

double srs_bvh_nearest(const srs_bvh *b, const double p[3], uint32_t hint, uint32_t *face)
{
    query qy;
    double best;
    uint32_t f;
    double bound = query_init(b, (const double(*)[3])p, 1, hint, &best, &f, &qy);
    descend(b, &qy, bound, leaf_one);
    if (face) *face = f;
    return best;
}

void srs_bvh_nearest_packet(const srs_bvh *b, const double (*p)[3], unsigned n, uint32_t hint,
                            double *d2, uint32_t *face)
{
    if (!n) return;
    query qy;
    double bound = query_init(b, p, n, hint, d2, face, &qy);
    descend(b, &qy, bound, leaf_packet);
}
