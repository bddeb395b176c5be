/*
 * layout.h -- addressing of the vertices of a semi-regular mesh, in memory
 * ("flat level layout") and in a .srm file ("file order"). Pure arithmetic on
 * the base mesh: no per-vertex tables. See docs/spec/FORMAT.md.
 *
 * Level l has n = 2^l segments per base edge. Grid point (f, u, v, w), with
 * u + v + w = n, of base face f = (a, b, c) sits at barycentric (u, v, w)/n:
 * u weighs corner a = fv[3f], v corner b, w corner c.
 *  - two coordinates zero: a corner, i.e. a base vertex;
 *  - w == 0: on half-edge 3f+0 (a->b), at t = v from a;
 *    u == 0: on half-edge 3f+1 (b->c), at t = w from b;
 *    v == 0: on half-edge 3f+2 (c->a), at t = u from c;
 *    along the edge's canonical direction s = t if the half-edge is
 *    canonical, else s = n - t;
 *  - all coordinates >= 1: interior of the patch.
 *
 * Flat level-l id (one per vertex of M^l):
 *    base vertex b                       -> b
 *    edge e, canonical parameter s       -> nv + e*(n-1) + (s-1)
 *    interior (f, v, w)                  -> nv + ne*(n-1) + f*I(n) + tri(n,v,w)
 *  where I(n) = (n-1)(n-2)/2 and tri is the row-major rank over rows v.
 *
 * File order of level section l >= 1 (m = 2^(l-1) new points per edge):
 *  for each face f in order: for k = 0..2 where half-edge 3f+k is canonical,
 *  the m odd points of that edge (s = 1, 3, ..., n-1); then the interior odd
 *  points of level l (not all of u, v, w even) in row-major (v, w) order.
 */
#ifndef SRS_LAYOUT_H
#define SRS_LAYOUT_H

#include "mesh/basemesh.h"

typedef struct {
    uint32_t f, u, v, w;
} srs_gp;

/* interior points of a patch at n segments */
static inline uint64_t srs_interior_count(uint64_t n)
{
    return n < 2 ? 0 : (n - 1) * (n - 2) / 2;
}

/* row-major rank of interior point (v, w) among the interior points */
static inline uint64_t srs_tri_rank(uint64_t n, uint64_t v, uint64_t w)
{
    return (v - 1) * (2 * n - 2 - v) / 2 + (w - 1);
}

/* vertices of M^l */
static inline uint64_t srs_level_vertex_count(const srs_basemesh *m, unsigned l)
{
    uint64_t n = (uint64_t)1 << l;
    return m->nv + (uint64_t)m->ne * (n - 1) + (uint64_t)m->nf * srs_interior_count(n);
}

/* vertices that level l adds (odd vertices of M^l); level 0: the base vertices */
static inline uint64_t srs_level_new_count(const srs_basemesh *m, unsigned l)
{
    return l == 0 ? m->nv : srs_level_vertex_count(m, l) - srs_level_vertex_count(m, l - 1);
}

/* odd interior points of one patch at level l >= 1 */
static inline uint64_t srs_patch_interior_odd(unsigned l)
{
    uint64_t n = (uint64_t)1 << l;
    return srs_interior_count(n) - srs_interior_count(n / 2);
}

/* file-order index, within level section l >= 1, of the first record of face f */
static inline uint64_t srs_patch_level_start(const srs_basemesh *m, unsigned l, uint32_t f)
{
    uint64_t half = (uint64_t)1 << (l - 1);
    return (uint64_t)m->owned_prefix[f] * half + (uint64_t)f * srs_patch_interior_odd(l);
}

/* records of face f in level section l >= 1 */
static inline uint64_t srs_patch_level_count(const srs_basemesh *m, unsigned l, uint32_t f)
{
    return srs_patch_level_start(m, l, f + 1) - srs_patch_level_start(m, l, f);
}

/* number of trailing zero bits; 64 for x == 0 */
static inline unsigned srs_ctz64(uint64_t x)
{
    return x ? (unsigned)__builtin_ctzll(x) : 64u;
}

/* the level at which grid point p of level L first appears (0 = corner) */
static inline unsigned srs_gp_level(const srs_gp *p, unsigned L)
{
    unsigned z = srs_ctz64(p->u);
    unsigned zv = srs_ctz64(p->v), zw = srs_ctz64(p->w);
    if (zv < z) z = zv;
    if (zw < z) z = zw;
    return z >= L ? 0 : L - z;
}

/* flat id of grid point p at level l */
static inline uint64_t srs_gp_id(const srs_basemesh *m, unsigned l, srs_gp p)
{
    uint64_t n = (uint64_t)1 << l;
    const uint32_t *fv = m->fv + 3 * (size_t)p.f;
    uint32_t k, t;
    if (p.u == n) return fv[0];
    if (p.v == n) return fv[1];
    if (p.w == n) return fv[2];
    if (p.w == 0) { k = 0; t = p.v; }
    else if (p.u == 0) { k = 1; t = p.w; }
    else if (p.v == 0) { k = 2; t = p.u; }
    else
        return m->nv + (uint64_t)m->ne * (n - 1) + (uint64_t)p.f * srs_interior_count(n) +
               srs_tri_rank(n, p.v, p.w);
    uint32_t h = 3 * p.f + k;
    uint64_t s = srs_he_is_canonical(m, h) ? t : n - t;
    return m->nv + (uint64_t)m->he_edge[h] * (n - 1) + (s - 1);
}

/* flat id, at level l-1, of an even grid point p of level l (all coords even) */
static inline srs_gp srs_gp_coarsen(srs_gp p)
{
    srs_gp q = {p.f, p.u >> 1, p.v >> 1, p.w >> 1};
    return q;
}

/* file-order index within level section l (l = level of p, >= 1) of grid point p
 * given at level L >= l. Pure arithmetic; O(1). */
static inline uint64_t srs_gp_file_index(const srs_basemesh *m, unsigned L, srs_gp p)
{
    unsigned l = srs_gp_level(&p, L);
    unsigned sh = L - l;
    uint64_t u = p.u >> sh, v = p.v >> sh, w = p.w >> sh;
    uint64_t n = (uint64_t)1 << l, half = n / 2;
    uint32_t k;
    uint64_t t;
    if (w == 0) { k = 0; t = v; }
    else if (u == 0) { k = 1; t = w; }
    else if (v == 0) { k = 2; t = u; }
    else {
        /* interior odd point: rank among interior points minus the all-even
         * interior points that precede it in row-major order */
        uint64_t rank = srs_tri_rank(n, v, w);
        uint64_t q = (v - 1) / 2; /* even rows 2, 4, .. below v */
        uint64_t evens = q * (half - 1) - q * (q + 1) / 2;
        if (v % 2 == 0) evens += (w - 1) / 2;
        uint32_t owned = m->owned_prefix[p.f + 1] - m->owned_prefix[p.f];
        return srs_patch_level_start(m, l, p.f) + (uint64_t)owned * half + rank - evens;
    }
    uint32_t h = 3 * p.f + k;
    uint64_t s = srs_he_is_canonical(m, h) ? t : n - t;
    /* the record lives in the owner face of the edge */
    uint32_t hc = m->edge_he[m->he_edge[h]];
    uint32_t fo = hc / 3, ko = hc % 3;
    uint32_t before = 0;
    for (uint32_t kk = 0; kk < ko; kk++)
        before += srs_he_is_canonical(m, 3 * fo + kk);
    return srs_patch_level_start(m, l, fo) + (uint64_t)before * half + (s - 1) / 2;
}

#endif
