/* basemesh.c -- half-edge structure of an indexed triangle mesh, with the
 * validation that makes it an oriented 2-manifold (see basemesh.h). */
#include "mesh/basemesh.h"

#include "core/residency.h"

#include <stdlib.h>
#include <string.h>

/* Half-edge indices are uint32 and SRS_NONE is reserved. */
#define MAX_FACES ((UINT32_MAX - 1u) / 3u)

/* The arrays may be spilled stores (an out-of-core import builds the
 * adjacency of the whole mesh): every loop reports what it touched to the
 * guard of ctx (residency.h), `per` bytes an element, so that the resident
 * set is checked in the pass rather than by the sampling thread alone.
 * Scattered accesses count a cache line each. */
static inline void touch(const srs_ctx *ctx, uint64_t i, uint64_t per)
{
    if (!(i % SRS_RSS_STRIDE)) srs_rss_touch(ctx, SRS_RSS_STRIDE * per);
}

/* memcpy in steps of 1 MiB, each reported. */
static void copy_touch(const srs_ctx *ctx, void *dst, const void *src, size_t bytes)
{
    const size_t step = (size_t)1 << 20;
    for (size_t at = 0; at < bytes; at += step) {
        size_t k = bytes - at < step ? bytes - at : step;
        srs_rss_touch(ctx, 2 * k);
        memcpy((char *)dst + at, (const char *)src + at, k);
    }
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static void sort_u64(uint64_t *a, size_t n)
{
    /* buckets are vertex fans, nearly always tiny */
    if (n <= 24) {
        for (size_t i = 1; i < n; i++) {
            uint64_t x = a[i];
            size_t j = i;
            for (; j > 0 && a[j - 1] > x; j--) a[j] = a[j - 1];
            a[j] = x;
        }
        return;
    }
    qsort(a, n, sizeof *a, cmp_u64);
}

/* Vertex and face numbers in messages are 0-based plus `nb` (1 for an OBJ
 * input, whose file counts from 1). */
static int check_faces(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv, uint32_t nb)
{
    for (uint32_t f = 0; f < nf; f++) {
        const uint32_t *c = fv + 3 * (size_t)f;
        touch(ctx, f, 12);
        for (int k = 0; k < 3; k++)
            if (c[k] >= nv)
                return srs_fail(ctx, SRS_E_TOPOLOGY,
                                "vertex index %u in face %u is out of range (nv = %u)", c[k] + nb,
                                f + nb, nv);
        if (c[0] == c[1] || c[0] == c[2])
            return srs_fail(ctx, SRS_E_TOPOLOGY, "face %u repeats vertex %u", f + nb, c[0] + nb);
        if (c[1] == c[2])
            return srs_fail(ctx, SRS_E_TOPOLOGY, "face %u repeats vertex %u", f + nb, c[1] + nb);
    }
    return SRS_OK;
}

/* Checks one group of half-edges sharing the undirected edge and pairs them. */
static int pair_group(srs_ctx *ctx, srs_basemesh *m, const uint64_t *g, size_t cnt, uint32_t nb)
{
    uint32_t h0 = (uint32_t)g[0];
    uint32_t a = srs_he_from(m, h0), b = srs_he_to(m, h0);
    uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    if (cnt > 2)
        return srs_fail(ctx, SRS_E_TOPOLOGY, "edge (%u, %u) is used by %zu faces", lo + nb, hi + nb,
                        cnt);
    if (cnt == 1) return SRS_OK;
    uint32_t h1 = (uint32_t)g[1];
    if (srs_he_from(m, h1) == a)
        return srs_fail(ctx, SRS_E_TOPOLOGY,
                        "edge (%u, %u) has the same direction in faces %u and %u "
                        "(inconsistent orientation)",
                        a + nb, b + nb, h0 / 3 + nb, h1 / 3 + nb);
    m->he_opp[h0] = h1;
    m->he_opp[h1] = h0;
    return SRS_OK;
}

/*
 * Pairs opposite half-edges in O(F): half-edges are bucketed by their lower
 * endpoint (counting sort), then each small bucket is sorted by the upper
 * endpoint, so a group of equal keys is one undirected edge.
 */
static int pair_half_edges(srs_ctx *ctx, srs_basemesh *m, uint32_t nb)
{
    uint32_t nh = 3 * m->nf;
    int rc = SRS_OK;
    uint32_t *start = srs_calloc(ctx, (size_t)m->nv + 1, sizeof *start);
    uint64_t *key = srs_malloc(ctx, (size_t)nh * sizeof *key);
    if (!start || !key) {
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory pairing %u half-edges", nh);
        goto done;
    }
    for (uint32_t h = 0; h < nh; h++) {
        uint32_t a = srs_he_from(m, h), b = srs_he_to(m, h);
        start[(a < b ? a : b) + 1]++;
        touch(ctx, h, 72);
    }
    for (uint32_t v = 0; v < m->nv; v++) {
        start[v + 1] += start[v];
        touch(ctx, v, 8);
    }
    for (uint32_t h = 0; h < nh; h++) {
        uint32_t a = srs_he_from(m, h), b = srs_he_to(m, h);
        touch(ctx, h, 136);
        uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
        /* start[lo] is used as the fill cursor, restored below */
        key[start[lo]++] = (uint64_t)hi << 32 | h;
    }
    for (uint32_t v = m->nv; v > 0; v--) {
        start[v] = start[v - 1];
        touch(ctx, v, 8);
    }
    start[0] = 0;
    for (uint32_t h = 0; h < nh; h++) {
        m->he_opp[h] = SRS_NONE;
        touch(ctx, h, 4);
    }
    for (uint32_t v = 0; v < m->nv && rc == SRS_OK; v++) {
        touch(ctx, v, 8 + 6 * 72); /* a fan's keys, and its pairs' he_opp and fv */
        uint64_t *b = key + start[v];
        size_t cnt = start[v + 1] - start[v];
        sort_u64(b, cnt);
        for (size_t i = 0; i < cnt && rc == SRS_OK;) {
            size_t j = i + 1;
            while (j < cnt && b[j] >> 32 == b[i] >> 32) j++;
            rc = pair_group(ctx, m, b + i, j - i, nb);
            i = j;
        }
    }
done:
    srs_free(ctx, start);
    srs_free(ctx, key);
    return rc;
}

/* Edges in order of first appearance; the owner face's prefix counts. */
static void number_edges(const srs_ctx *ctx, srs_basemesh *m)
{
    uint32_t e = 0;
    m->owned_prefix[0] = 0;
    for (uint32_t h = 0; h < 3 * m->nf; h++) {
        uint32_t o = m->he_opp[h];
        touch(ctx, h, 76);
        if (o == SRS_NONE || o > h) {
            m->he_edge[h] = e;
            if (o != SRS_NONE) m->he_edge[o] = e;
            m->edge_he[e++] = h;
        }
        if (h % 3 == 2) m->owned_prefix[h / 3 + 1] = e;
    }
    m->ne = e;
}

/* Number of separate fans of faces around v (error path only: O(F)). */
static uint32_t count_fans(srs_ctx *ctx, const srs_basemesh *m, uint32_t v)
{
    uint32_t nh = 3 * m->nf, fans = 0;
    uint8_t *seen = srs_calloc(ctx, nh, 1);
    if (!seen) return 0;
    for (uint32_t h0 = 0; h0 < nh; h0++) {
        if (m->fv[h0] != v || seen[h0]) continue;
        fans++;
        /* ccw from h0, then cw from h0, marking every outgoing half-edge */
        for (uint32_t h = h0; h != SRS_NONE && !seen[h];) {
            seen[h] = 1;
            h = m->he_opp[srs_he_prev(h)];
        }
        for (uint32_t o = m->he_opp[h0]; o != SRS_NONE;) {
            uint32_t h = srs_he_next(o);
            if (seen[h]) break;
            seen[h] = 1;
            o = m->he_opp[h];
        }
    }
    srs_free(ctx, seen);
    return fans;
}

static int build_vertices(srs_ctx *ctx, srs_basemesh *m, uint32_t nb)
{
    uint32_t nh = 3 * m->nf;
    uint32_t *deg = m->valence; /* out-degree first, valence after */
    for (uint32_t v = 0; v < m->nv; v++) {
        m->v_he[v] = SRS_NONE;
        touch(ctx, v, 4);
    }
    for (uint32_t h = 0; h < nh; h++) {
        uint32_t v = m->fv[h];
        touch(ctx, h, 136);
        deg[v]++;
        if (m->v_he[v] == SRS_NONE || m->he_opp[h] == SRS_NONE) m->v_he[v] = h;
    }
    m->max_valence = 0;
    for (uint32_t v = 0; v < m->nv; v++) {
        uint32_t h0 = m->v_he[v];
        touch(ctx, v, 16 + 6 * 64); /* the fan's he_opp */
        if (h0 == SRS_NONE)
            return srs_fail(ctx, SRS_E_TOPOLOGY, "vertex %u is not used by any face", v + nb);
        uint32_t faces = 0, h = h0;
        do {
            faces++;
            h = m->he_opp[srs_he_prev(h)];
        } while (h != SRS_NONE && h != h0 && faces <= deg[v]);
        if (faces != deg[v]) {
            uint32_t fans = count_fans(ctx, m, v);
            if (!fans) return srs_fail(ctx, SRS_E_NOMEM, "out of memory checking vertex %u", v + nb);
            return srs_fail(ctx, SRS_E_TOPOLOGY,
                            "vertex %u is non-manifold (%u separate fans of faces)", v + nb,
                            fans);
        }
        m->v_boundary[v] = m->he_opp[h0] == SRS_NONE;
        m->valence[v] = faces + m->v_boundary[v];
        if (!m->v_boundary[v] && m->valence[v] < 3)
            return srs_fail(ctx, SRS_E_TOPOLOGY, "interior vertex %u has valence %u (< 3)", v + nb,
                            m->valence[v]);
        if (m->valence[v] > m->max_valence) m->max_valence = m->valence[v];
    }
    return SRS_OK;
}

/* Boundary loops: from a boundary half-edge a->b the loop continues with b's
 * unique outgoing boundary half-edge v_he[b]. */
static int count_boundary(srs_ctx *ctx, srs_basemesh *m)
{
    uint32_t nh = 3 * m->nf;
    m->boundary_edges = 0;
    m->boundary_loops = 0;
    for (uint32_t h = 0; h < nh; h++) {
        m->boundary_edges += m->he_opp[h] == SRS_NONE;
        touch(ctx, h, 4);
    }
    if (!m->boundary_edges) return SRS_OK;
    uint8_t *seen = srs_calloc(ctx, nh, 1);
    if (!seen) return srs_fail(ctx, SRS_E_NOMEM, "out of memory walking the boundary");
    for (uint32_t h0 = 0; h0 < nh; h0++) {
        if (m->he_opp[h0] != SRS_NONE || seen[h0]) continue;
        m->boundary_loops++;
        for (uint32_t h = h0; !seen[h]; h = m->v_he[srs_he_to(m, h)]) seen[h] = 1;
    }
    srs_free(ctx, seen);
    return SRS_OK;
}

static uint32_t uf_find(uint32_t *p, uint32_t x)
{
    while (p[x] != x) {
        p[x] = p[p[x]];
        x = p[x];
    }
    return x;
}

static int count_components(srs_ctx *ctx, srs_basemesh *m)
{
    uint32_t *p = srs_malloc(ctx, (size_t)m->nf * sizeof *p);
    if (!p) return srs_fail(ctx, SRS_E_NOMEM, "out of memory counting components");
    for (uint32_t f = 0; f < m->nf; f++) {
        p[f] = f;
        touch(ctx, f, 4);
    }
    for (uint32_t h = 0; h < 3 * m->nf; h++) {
        uint32_t o = m->he_opp[h];
        touch(ctx, h, 132);
        if (o == SRS_NONE || o < h) continue;
        uint32_t a = uf_find(p, h / 3), b = uf_find(p, o / 3);
        if (a != b) p[a < b ? b : a] = a < b ? a : b;
    }
    m->components = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        m->components += p[f] == f;
        touch(ctx, f, 4);
    }
    srs_free(ctx, p);
    return SRS_OK;
}

/* Sum of the genera of the components: chi = sum over components of
 * (2 - 2 g_c - b_c), so g = (2 C - b - chi) / 2. */
static void compute_genus(srs_basemesh *m)
{
    int64_t chi = (int64_t)m->nv - (int64_t)m->ne + (int64_t)m->nf;
    m->genus = (int)((2 * (int64_t)m->components - (int64_t)m->boundary_loops - chi) / 2);
}

void srs_basemesh_free(srs_ctx *ctx, srs_basemesh *m)
{
    if (!m) return;
    srs_free(ctx, m->pos);
    srs_free(ctx, m->fv);
    srs_free(ctx, m->he_opp);
    srs_free(ctx, m->he_edge);
    srs_free(ctx, m->edge_he);
    srs_free(ctx, m->v_he);
    srs_free(ctx, m->valence);
    srs_free(ctx, m->v_boundary);
    srs_free(ctx, m->owned_prefix);
    memset(m, 0, sizeof *m);
}

static int alloc_arrays(srs_ctx *ctx, srs_basemesh *m, const double *pos)
{
    size_t nh = 3 * (size_t)m->nf, nv = m->nv;
    m->fv = srs_malloc(ctx, nh * sizeof *m->fv);
    m->he_opp = srs_malloc(ctx, nh * sizeof *m->he_opp);
    m->he_edge = srs_malloc(ctx, nh * sizeof *m->he_edge);
    m->v_he = srs_malloc(ctx, nv * sizeof *m->v_he);
    m->valence = srs_calloc(ctx, nv, sizeof *m->valence);
    m->v_boundary = srs_calloc(ctx, nv, 1);
    m->owned_prefix = srs_malloc(ctx, ((size_t)m->nf + 1) * sizeof *m->owned_prefix);
    if (pos) m->pos = srs_malloc(ctx, nv * 3 * sizeof *m->pos);
    if (!m->fv || !m->he_opp || !m->he_edge || !m->v_he || !m->valence ||
        !m->v_boundary || !m->owned_prefix || (pos && !m->pos))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for a mesh of %u faces", m->nf);
    return SRS_OK;
}

static int build(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv, const double *pos,
                 uint32_t nb, srs_basemesh *m)
{
    int rc;
    m->nv = nv;
    m->nf = nf;
    if ((rc = alloc_arrays(ctx, m, pos))) return rc;
    copy_touch(ctx, m->fv, fv, 3 * (size_t)nf * sizeof *fv);
    if (pos) copy_touch(ctx, m->pos, pos, 3 * (size_t)nv * sizeof *pos);
    if ((rc = pair_half_edges(ctx, m, nb))) return rc;
    uint32_t ne = 0;
    for (uint32_t h = 0; h < 3 * nf; h++) {
        ne += m->he_opp[h] == SRS_NONE || m->he_opp[h] > h;
        touch(ctx, h, 4);
    }
    m->edge_he = srs_malloc(ctx, (size_t)ne * sizeof *m->edge_he);
    if (!m->edge_he) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u edges", ne);
    number_edges(ctx, m);
    if ((rc = build_vertices(ctx, m, nb))) return rc;
    if ((rc = count_boundary(ctx, m))) return rc;
    if ((rc = count_components(ctx, m))) return rc;
    compute_genus(m);
    return SRS_OK;
}

int srs_basemesh_build(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv,
                       const double *pos, srs_basemesh *out)
{
    return srs_basemesh_build_numbered(ctx, nv, nf, fv, pos, 0, out);
}

int srs_basemesh_build_numbered(srs_ctx *ctx, uint32_t nv, uint32_t nf, const uint32_t *fv,
                                const double *pos, uint32_t first, srs_basemesh *out)
{
    memset(out, 0, sizeof *out);
    if (nf == 0) return srs_fail(ctx, SRS_E_TOPOLOGY, "mesh has no faces");
    if (!fv) return srs_fail(ctx, SRS_E_ARG, "mesh of %u faces given without face indices", nf);
    if (nf > MAX_FACES)
        return srs_fail(ctx, SRS_E_LIMIT, "mesh has %u faces (at most %u are addressable)", nf,
                        MAX_FACES);
    if (nv == SRS_NONE || (uint64_t)nv > ctx->limits.max_vertices)
        return srs_fail(ctx, SRS_E_LIMIT, "mesh has %u vertices (limit %llu)", nv,
                        (unsigned long long)ctx->limits.max_vertices);
    int rc = check_faces(ctx, nv, nf, fv, first);
    if (rc) return rc;
    rc = build(ctx, nv, nf, fv, pos, first, out);
    if (rc) srs_basemesh_free(ctx, out);
    return rc;
}
