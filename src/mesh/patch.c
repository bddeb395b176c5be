/*
 * patch.c -- navigation on the implicit mesh M^l (see patch.h).
 *
 * Local notation: the coordinates of a grid point of face f are c[0..2] =
 * (u, v, w), c[k] weighing corner k = fv[3f+k]. Half-edge 3f+k runs from
 * corner k to corner k+1 (indices mod 3). D(i, j) is the step c[i]++, c[j]--,
 * i.e. one segment in the direction of corner i seen from corner j. Around a
 * point, counter-clockwise (faces are ccw), the six steps are
 *   D(1,0) D(2,0) D(2,1) D(0,1) D(0,2) D(1,2)
 * and the sequence is invariant under the rotation k -> k+1 of the indices.
 */
#include "mesh/patch.h"

#include <math.h>

static inline uint32_t md3(uint32_t k) { return k >= 3 ? k - 3 : k; }

static inline srs_gp gp_make(uint32_t f, const uint32_t c[3])
{
    srs_gp p = {f, c[0], c[1], c[2]};
    return p;
}

static inline void gp_coords(srs_gp p, uint32_t c[3])
{
    c[0] = p.u;
    c[1] = p.v;
    c[2] = p.w;
}

/* Grid point at parameter t from the start of half-edge h. */
static inline srs_gp gp_on_he(uint32_t h, uint32_t n, uint32_t t)
{
    uint32_t k = h % 3, c[3];
    c[k] = n - t;
    c[md3(k + 1)] = t;
    c[md3(k + 2)] = 0;
    return gp_make(h / 3, c);
}

/* The neighbour of (f, c) one step D(i, j) away, as a point of face f. */
static inline srs_gp gp_step(uint32_t f, const uint32_t c[3], uint32_t i, uint32_t j)
{
    uint32_t d[3] = {c[0], c[1], c[2]};
    d[i]++;
    d[j]--;
    return gp_make(f, d);
}

enum { GP_INTERIOR, GP_EDGE, GP_CORNER };

/* Classifies p; for a corner *k is its corner index, for an edge point *k is
 * the half-edge index within the face and *t the parameter along it. */
static int gp_classify(srs_gp p, uint32_t n, uint32_t *k, uint32_t *t)
{
    uint32_t c[3];
    gp_coords(p, c);
    for (uint32_t i = 0; i < 3; i++)
        if (c[i] == n) {
            *k = i;
            return GP_CORNER;
        }
    for (uint32_t i = 0; i < 3; i++)
        if (c[md3(i + 2)] == 0) {
            *k = i;
            *t = c[md3(i + 1)];
            return GP_EDGE;
        }
    return GP_INTERIOR;
}

static inline int gp_valid(const srs_basemesh *m, uint32_t n, srs_gp p)
{
    return p.f < m->nf && (uint64_t)p.u + p.v + p.w == n;
}

srs_gp srs_gp_of_id(const srs_basemesh *m, unsigned l, uint64_t id)
{
    uint32_t n = (uint32_t)1 << l;
    srs_gp none = {SRS_NONE, 0, 0, 0};
    if (id < m->nv) {
        uint32_t h = m->v_he[id], c[3] = {0, 0, 0};
        c[h % 3] = n;
        return gp_make(h / 3, c);
    }
    id -= m->nv;
    uint64_t edge_pts = (uint64_t)m->ne * (n - 1);
    if (id < edge_pts) {
        uint64_t e = id / (n - 1);
        return gp_on_he(m->edge_he[e], n, (uint32_t)(id % (n - 1)) + 1);
    }
    id -= edge_pts;
    uint64_t per = srs_interior_count(n);
    if (per == 0 || id / per >= m->nf) return none;
    uint32_t f = (uint32_t)(id / per);
    uint64_t r = id % per;
    /* row a = v-1 starts at rank a(2n-3-a)/2: invert the quadratic, then
     * correct the rounding of the square root */
    int64_t b = 2 * (int64_t)n - 3;
    double disc = (double)b * (double)b - 8.0 * (double)r;
    int64_t a = (int64_t)(((double)b - sqrt(disc > 0 ? disc : 0)) / 2);
    int64_t amax = (int64_t)n - 3;
    if (a < 0) a = 0;
    if (a > amax) a = amax;
#define ROW_START(x) ((uint64_t)(x) * (uint64_t)(b - (x)) / 2)
    while (a > 0 && ROW_START(a) > r) a--;
    while (a < amax && ROW_START(a + 1) <= r) a++;
    uint32_t c[3];
    c[1] = (uint32_t)a + 1;
    c[2] = (uint32_t)(r - ROW_START(a)) + 1;
#undef ROW_START
    c[0] = n - c[1] - c[2];
    return gp_make(f, c);
}

static inline srs_vref vref(const srs_basemesh *m, unsigned l, srs_gp p)
{
    srs_vref r = {srs_gp_id(m, l, p), p};
    return r;
}

/* Rotates out[0..K) left by s in place (no scratch). */
static void rotate(srs_vref *out, unsigned K, unsigned s)
{
    for (unsigned done = 0, start = 0; done < K; start++) {
        srs_vref tmp = out[start];
        unsigned cur = start;
        for (;;) {
            unsigned nxt = cur + s >= K ? cur + s - K : cur + s;
            done++;
            if (nxt == start) break;
            out[cur] = out[nxt];
            cur = nxt;
        }
        out[cur] = tmp;
    }
}

/* Ring of base vertex v seen from outgoing half-edge h0 (v_he for a boundary
 * vertex): each face around v adds the point one step along its outgoing
 * half-edge; an open fan ends with the point on the last incoming edge. */
static int ring_corner(const srs_basemesh *m, unsigned l, uint32_t h0, srs_vref *out,
                       unsigned cap, int *boundary)
{
    uint32_t n = (uint32_t)1 << l, v = m->fv[h0];
    unsigned K = m->valence[v];
    if (cap < K) return -1;
    *boundary = m->v_boundary[v];
    if (*boundary) h0 = m->v_he[v];
    unsigned i = 0;
    uint32_t h = h0;
    for (;;) {
        out[i++] = vref(m, l, gp_on_he(h, n, 1));
        uint32_t p = srs_he_prev(h);
        h = m->he_opp[p];
        if (h == SRS_NONE) {
            out[i++] = vref(m, l, gp_on_he(p, n, n - 1));
            break;
        }
        if (h == h0 || i >= K) break;
    }
    return (int)i;
}

int srs_ring(const srs_basemesh *m, unsigned l, srs_gp p, uint64_t start_id, srs_vref *out,
             unsigned cap, int *boundary)
{
    uint32_t n = (uint32_t)1 << l, k = 0, t = 0, c[3];
    if (!gp_valid(m, n, p)) return -1;
    int kind = gp_classify(p, n, &k, &t);
    int K;
    if (kind == GP_CORNER) {
        K = ring_corner(m, l, 3 * p.f + k, out, cap, boundary);
        if (K < 0 || *boundary) return K;
    } else {
        gp_coords(p, c);
        uint32_t k1 = md3(k + 1), k2 = md3(k + 2);
        if (kind == GP_INTERIOR) {
            if (cap < 6) return -1;
            static const uint8_t seq[6][2] = {{1, 0}, {2, 0}, {2, 1}, {0, 1}, {0, 2}, {1, 2}};
            for (int i = 0; i < 6; i++) out[i] = vref(m, l, gp_step(p.f, c, seq[i][0], seq[i][1]));
            *boundary = 0;
            K = 6;
        } else {
            uint32_t o = m->he_opp[3 * p.f + k];
            K = o == SRS_NONE ? 4 : 6;
            if (cap < (unsigned)K) return -1;
            /* this face's half-plane, from the forward to the backward edge neighbour */
            out[0] = vref(m, l, gp_step(p.f, c, k1, k));
            out[1] = vref(m, l, gp_step(p.f, c, k2, k));
            out[2] = vref(m, l, gp_step(p.f, c, k2, k1));
            out[3] = vref(m, l, gp_step(p.f, c, k, k1));
            *boundary = o == SRS_NONE;
            if (o != SRS_NONE) {
                /* the other face's half-plane, minus the two shared edge neighbours */
                srs_gp q = gp_on_he(o, n, n - t);
                uint32_t kk = o % 3, d[3];
                gp_coords(q, d);
                out[4] = vref(m, l, gp_step(q.f, d, md3(kk + 2), kk));
                out[5] = vref(m, l, gp_step(q.f, d, md3(kk + 2), md3(kk + 1)));
            }
        }
        if (*boundary) return K;
    }
    for (int i = 0; i < K; i++)
        if (out[i].id == start_id) {
            if (i) rotate(out, (unsigned)K, (unsigned)i);
            break;
        }
    return K;
}

/* Apex around a base vertex: scan the faces around it, no ring buffer. */
static int apex_corner(const srs_basemesh *m, unsigned l, uint32_t h0, uint64_t yid,
                       srs_vref *z)
{
    uint32_t n = (uint32_t)1 << l, v = m->fv[h0];
    if (m->v_boundary[v]) h0 = m->v_he[v];
    uint32_t h = h0;
    do {
        if (srs_gp_id(m, l, gp_on_he(h, n, 1)) == yid) {
            *z = vref(m, l, gp_on_he(srs_he_prev(h), n, n - 1));
            return 1;
        }
        h = m->he_opp[srs_he_prev(h)];
    } while (h != SRS_NONE && h != h0);
    return 0;
}

int srs_apex(const srs_basemesh *m, unsigned l, srs_gp x, srs_gp y, srs_vref *z)
{
    uint32_t n = (uint32_t)1 << l;
    if (!gp_valid(m, n, x) || !gp_valid(m, n, y)) return 0;
    if (x.f == y.f) {
        /* both in one face: if y - x is a step D(i, j), the ccw triangle uses
         * the next step of the cycle; it is a face of M^l when it stays in f */
        static const int8_t dir[6][3] = {{-1, 1, 0}, {-1, 0, 1}, {0, -1, 1},
                                         {1, -1, 0}, {1, 0, -1}, {0, 1, -1}};
        int du = (int)y.u - (int)x.u, dv = (int)y.v - (int)x.v;
        for (int i = 0; i < 6; i++) {
            if (dir[i][0] != du || dir[i][1] != dv) continue;
            const int8_t *d = dir[i == 5 ? 0 : i + 1];
            int64_t u = (int64_t)x.u + d[0], v = (int64_t)x.v + d[1], w = (int64_t)x.w + d[2];
            if (u >= 0 && v >= 0 && w >= 0) {
                srs_gp q = {x.f, (uint32_t)u, (uint32_t)v, (uint32_t)w};
                *z = vref(m, l, q);
                return 1;
            }
            break;
        }
    }
    uint64_t yid = srs_gp_id(m, l, y);
    uint32_t k = 0, t = 0;
    if (gp_classify(x, n, &k, &t) == GP_CORNER) return apex_corner(m, l, 3 * x.f + k, yid, z);
    srs_vref ring[6];
    int boundary;
    int K = srs_ring(m, l, x, SRS_NONE, ring, 6, &boundary);
    for (int i = 0; i < K; i++) {
        if (ring[i].id != yid) continue;
        if (i + 1 == K && boundary) return 0;
        *z = ring[i + 1 == K ? 0 : i + 1];
        return 1;
    }
    return 0;
}

srs_gp srs_gp_canonical(const srs_basemesh *m, unsigned l, srs_gp p)
{
    uint32_t n = (uint32_t)1 << l, k = 0, t = 0;
    int kind = gp_classify(p, n, &k, &t);
    if (kind == GP_INTERIOR) return p;
    uint32_t h0 = 3 * p.f + k;
    if (kind == GP_EDGE) {
        uint32_t o = m->he_opp[h0];
        return o != SRS_NONE && o / 3 < p.f ? gp_on_he(o, n, n - t) : p;
    }
    uint32_t best = h0, v = m->fv[h0];
    if (m->v_boundary[v]) h0 = m->v_he[v];
    uint32_t h = h0;
    do {
        if (h / 3 < best / 3) best = h;
        h = m->he_opp[srs_he_prev(h)];
    } while (h != SRS_NONE && h != h0);
    return gp_on_he(best, n, 0);
}
