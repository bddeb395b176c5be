/* test_basemesh.c -- half-edge construction and validation (src/mesh/basemesh.c). */
#include "mesh/basemesh.h"
#include "testutil.h"
#include "topo_meshes.h"

static uint32_t g_fv[3 * TM_MAX_F];

/* Brute-force checks of every field against its definition. */
static void check_invariants(const srs_basemesh *m)
{
    uint32_t nh = 3 * m->nf;
    uint32_t e = 0, bedges = 0;
    for (uint32_t h = 0; h < nh; h++) {
        uint32_t o = m->he_opp[h];
        if (o == SRS_NONE) {
            bedges++;
        } else {
            CHECK(o < nh && m->he_opp[o] == h);
            CHECK(srs_he_from(m, o) == srs_he_to(m, h) && srs_he_to(m, o) == srs_he_from(m, h));
            CHECK(m->he_edge[o] == m->he_edge[h]);
        }
        /* first appearance numbering */
        if (o == SRS_NONE || o > h) {
            CHECK_MSG(m->he_edge[h] == e, "h %u edge %u expected %u", h, m->he_edge[h], e);
            CHECK(m->edge_he[e] == h);
            CHECK(srs_he_is_canonical(m, h));
            e++;
        } else {
            CHECK(!srs_he_is_canonical(m, h));
        }
        if (h % 3 == 2) CHECK(m->owned_prefix[h / 3 + 1] == e);
    }
    CHECK(m->owned_prefix[0] == 0);
    CHECK(m->ne == e);
    CHECK(m->boundary_edges == bedges);
    uint32_t maxval = 0;
    for (uint32_t v = 0; v < m->nv; v++) {
        uint32_t h = m->v_he[v];
        CHECK(h < nh && srs_he_from(m, h) == v);
        int bnd = 0;
        uint32_t nb[512], k = 0;
        for (uint32_t x = 0; x < nh; x++) {
            uint32_t a = srs_he_from(m, x), b = srs_he_to(m, x);
            if (a != v && b != v) continue;
            if (m->he_opp[x] == SRS_NONE) bnd = 1;
            uint32_t other = a == v ? b : a, i;
            for (i = 0; i < k && nb[i] != other; i++) {}
            if (i == k && k < 512) nb[k++] = other;
        }
        CHECK(m->v_boundary[v] == bnd);
        if (bnd) CHECK_MSG(m->he_opp[h] == SRS_NONE, "v_he of boundary vertex %u", v);
        CHECK_MSG(m->valence[v] == k, "vertex %u valence %u, expected %u", v, m->valence[v], k);
        if (k > maxval) maxval = k;
    }
    CHECK(m->max_valence == maxval);
}

typedef struct {
    uint32_t ne, loops, comps;
    int genus;
} expect;

static void build_ok(uint32_t nv, uint32_t nf, expect x, srs_basemesh *m, srs_ctx *ctx)
{
    int rc = srs_basemesh_build(ctx, nv, nf, g_fv, NULL, m);
    CHECK_MSG(rc == SRS_OK, "rc %d: %s", rc, srs_ctx_message(ctx));
    if (rc) return;
    CHECK(m->nv == nv && m->nf == nf);
    check_invariants(m);
    CHECK_MSG(m->ne == x.ne, "ne %u expected %u", m->ne, x.ne);
    CHECK_MSG(m->boundary_loops == x.loops, "loops %u expected %u", m->boundary_loops, x.loops);
    CHECK_MSG(m->components == x.comps, "components %u expected %u", m->components, x.comps);
    CHECK_MSG(m->genus == x.genus, "genus %d expected %d", m->genus, x.genus);
}

static void test_closed_polyhedra(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf;
    nf = tm_tetra(g_fv, &nv);
    build_ok(nv, nf, (expect){6, 0, 1, 0}, &m, ctx);
    CHECK(m.max_valence == 3 && m.valence[0] == 3);
    srs_basemesh_free(ctx, &m);
    nf = tm_octa(g_fv, &nv);
    build_ok(nv, nf, (expect){12, 0, 1, 0}, &m, ctx);
    CHECK(m.max_valence == 4 && m.valence[5] == 4);
    srs_basemesh_free(ctx, &m);
    nf = tm_icosa(g_fv, &nv);
    build_ok(nv, nf, (expect){30, 0, 1, 0}, &m, ctx);
    for (uint32_t v = 0; v < nv; v++) CHECK(m.valence[v] == 5);
    srs_basemesh_free(ctx, &m);
    nf = tm_cube(g_fv, &nv);
    build_ok(nv, nf, (expect){18, 0, 1, 0}, &m, ctx);
    srs_basemesh_free(ctx, &m);
    CHECK(m.fv == NULL && m.nf == 0); /* free zeroes */
    srs_ctx_free(ctx);
}

static void test_tori(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf;
    nf = tm_torus(g_fv, &nv, 4, 4);
    build_ok(nv, nf, (expect){48, 0, 1, 1}, &m, ctx);
    for (uint32_t v = 0; v < nv; v++) CHECK(m.valence[v] == 6);
    srs_basemesh_free(ctx, &m);
    nf = tm_torus(g_fv, &nv, 3, 5);
    build_ok(nv, nf, (expect){45, 0, 1, 1}, &m, ctx);
    srs_basemesh_free(ctx, &m);
    nf = tm_genus2(g_fv, &nv);
    CHECK(nv == 29 && nf == 62);
    build_ok(nv, nf, (expect){93, 0, 1, 2}, &m, ctx);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_open(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf;
    nf = tm_fan(g_fv, &nv, 6);
    build_ok(nv, nf, (expect){12, 1, 1, 0}, &m, ctx);
    CHECK(m.valence[0] == 6 && !m.v_boundary[0]);
    CHECK(m.valence[1] == 3 && m.v_boundary[1]);
    CHECK(m.boundary_edges == 6);
    srs_basemesh_free(ctx, &m);
    nf = tm_disk2(g_fv, &nv, 5);
    build_ok(nv, nf, (expect){5 + 5 + 5 * 5, 1, 1, 0}, &m, ctx);
    CHECK(m.valence[0] == 5 && m.valence[1] == 6 && !m.v_boundary[1]);
    CHECK(m.valence[6] == 3 && m.valence[7] == 4 && m.v_boundary[7]);
    CHECK(m.boundary_edges == 10);
    srs_basemesh_free(ctx, &m);
    nf = tm_strip(g_fv, &nv, 5);
    build_ok(nv, nf, (expect){5 + 5 + 6 + 5, 1, 1, 0}, &m, ctx);
    CHECK(m.valence[0] == 3 && m.valence[6] == 2 && m.valence[1] == 4);
    srs_basemesh_free(ctx, &m);
    nf = tm_cylinder(g_fv, &nv, 2, 5);
    build_ok(nv, nf, (expect){35, 2, 1, 0}, &m, ctx);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_two_components(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf = tm_two(g_fv, &nv);
    build_ok(nv, nf, (expect){18, 0, 2, 0}, &m, ctx);
    srs_basemesh_free(ctx, &m);
    /* torus + fan: genus is the sum, boundary loops counted once */
    uint32_t nva, na = tm_torus(g_fv, &nva, 4, 4), nvb;
    uint32_t nb = tm_fan(g_fv + 3 * na, &nvb, 5);
    for (uint32_t i = 0; i < 3 * nb; i++) g_fv[3 * na + i] += nva;
    build_ok(nva + nvb, na + nb, (expect){48 + 10, 1, 2, 1}, &m, ctx);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_positions_copied(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf = tm_tetra(g_fv, &nv);
    double pos[12];
    for (int i = 0; i < 12; i++) pos[i] = i * 0.5;
    CHECK(srs_basemesh_build(ctx, nv, nf, g_fv, pos, &m) == SRS_OK);
    pos[3] = 99;
    CHECK(m.pos && m.pos[3] == 1.5 && m.pos[11] == 5.5);
    g_fv[0] = 3; /* copied, not referenced */
    CHECK(m.fv[0] == 0);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* Rejection: code, message fragment, and *out left zeroed. */
static void reject(uint32_t nv, uint32_t nf, const uint32_t *fv, int code, const char *frag)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    memset(&m, 0xab, sizeof m);
    int rc = srs_basemesh_build(ctx, nv, nf, fv, NULL, &m);
    CHECK_MSG(rc == code, "rc %d, expected %d (%s)", rc, code, srs_ctx_message(ctx));
    CHECK_MSG(strstr(srs_ctx_message(ctx), frag) != NULL, "message '%s' lacks '%s'",
              srs_ctx_message(ctx), frag);
    CHECK(m.fv == NULL && m.he_opp == NULL && m.nf == 0);
    srs_ctx_free(ctx);
}

static void test_rejections(void)
{
    uint32_t nv, nf;
    /* index out of range */
    nf = tm_icosa(g_fv, &nv);
    g_fv[3 * 3 + 1] = 40;
    reject(20, nf, g_fv, SRS_E_TOPOLOGY, "vertex index 40 in face 3 is out of range (nv = 20)");
    /* repeated vertex */
    nf = tm_icosa(g_fv, &nv);
    g_fv[3 * 12 + 2] = g_fv[3 * 12];
    reject(nv, nf, g_fv, SRS_E_TOPOLOGY, "face 12 repeats vertex 3");
    /* an edge in three faces */
    static const uint32_t three[] = {3, 9, 0, 9, 3, 1, 3, 9, 2};
    reject(10, 3, three, SRS_E_TOPOLOGY, "edge (3, 9) is used by 3 faces");
    /* flipped face */
    nf = tm_octa(g_fv, &nv);
    {
        uint32_t t = g_fv[3 * 4 + 1];
        g_fv[3 * 4 + 1] = g_fv[3 * 4 + 2];
        g_fv[3 * 4 + 2] = t;
    }
    reject(nv, nf, g_fv, SRS_E_TOPOLOGY, "(inconsistent orientation)");
    static const uint32_t same[] = {3, 9, 0, 1, 2, 4, 3, 9, 8};
    reject(10, 3, same, SRS_E_TOPOLOGY, "edge (3, 9) has the same direction in faces 0 and 2");
    /* bow tie: two fans at vertex 5 */
    static const uint32_t bow[] = {5, 0, 1, 5, 2, 3, 2, 4, 3};
    reject(6, 3, bow, SRS_E_TOPOLOGY, "vertex 5 is non-manifold (2 separate fans of faces)");
    /* two closed cones sharing an apex: two tetrahedra glued at vertex 0 */
    {
        uint32_t nva;
        uint32_t na = tm_tetra(g_fv, &nva);
        tm_tetra(g_fv + 3 * na, &nva);
        for (uint32_t i = 3 * na; i < 6 * na; i++)
            if (g_fv[i]) g_fv[i] += 3;
        reject(7, 2 * na, g_fv, SRS_E_TOPOLOGY, "vertex 0 is non-manifold (2 separate fans");
    }
    /* unreferenced vertex */
    nf = tm_icosa(g_fv, &nv);
    for (uint32_t i = 0; i < 3 * nf; i++)
        if (g_fv[i] >= 11) g_fv[i]++;
    reject(13, nf, g_fv, SRS_E_TOPOLOGY, "vertex 11 is not used by any face");
    /* interior valence 2: a two-triangle pillow */
    static const uint32_t pillow[] = {0, 1, 2, 0, 2, 1};
    reject(3, 2, pillow, SRS_E_TOPOLOGY, "interior vertex 0 has valence 2 (< 3)");
    /* no faces, oversized counts */
    reject(3, 0, pillow, SRS_E_TOPOLOGY, "no faces");
    reject(3, UINT32_MAX, pillow, SRS_E_LIMIT, "faces");
    reject(UINT32_MAX, 2, pillow, SRS_E_LIMIT, "vertices");
}

static void test_vertex_limit(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_limits lim = srs_ctx_limits(ctx);
    lim.max_vertices = 3;
    srs_ctx_set_limits(ctx, &lim);
    srs_basemesh m;
    uint32_t nv, nf = tm_tetra(g_fv, &nv);
    CHECK(srs_basemesh_build(ctx, nv, nf, g_fv, NULL, &m) == SRS_E_LIMIT);
    CHECK(strstr(srs_ctx_message(ctx), "4 vertices (limit 3)") != NULL);
    lim.max_vertices = 4;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(srs_basemesh_build(ctx, nv, nf, g_fv, NULL, &m) == SRS_OK);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* A larger mesh exercises the sort path of big buckets (a 300-fan) and
 * the speed on a flat mesh of 2 M faces. */
static void test_large(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf = tm_fan(g_fv, &nv, 300);
    int rc = srs_basemesh_build(ctx, nv, nf, g_fv, NULL, &m);
    CHECK(rc == SRS_OK);
    if (!rc) {
        CHECK(m.valence[0] == 300 && m.max_valence == 300 && m.boundary_loops == 1);
        check_invariants(&m);
    }
    srs_basemesh_free(ctx, &m);
    uint32_t N = 1000, M = 1000;
    uint32_t *fv = malloc((size_t)N * M * 6 * sizeof *fv);
    CHECK(fv != NULL);
    if (!fv) return;
    nf = 0;
    for (uint32_t i = 0; i < N; i++)
        for (uint32_t j = 0; j < M; j++) {
            uint32_t a = i * M + j, b = ((i + 1) % N) * M + j;
            uint32_t c = ((i + 1) % N) * M + (j + 1) % M, d = i * M + (j + 1) % M;
            uint32_t t[6] = {a, b, c, a, c, d};
            memcpy(fv + 3 * nf, t, sizeof t);
            nf += 2;
        }
    rc = srs_basemesh_build(ctx, N * M, nf, fv, NULL, &m);
    CHECK(rc == SRS_OK);
    if (!rc) CHECK(m.ne == 3 * N * M && m.genus == 1 && m.max_valence == 6 && m.components == 1);
    srs_basemesh_free(ctx, &m);
    free(fv);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_closed_polyhedra);
    RUN(test_tori);
    RUN(test_open);
    RUN(test_two_components);
    RUN(test_positions_copied);
    RUN(test_rejections);
    RUN(test_vertex_limit);
    RUN(test_large);
    return test_summary();
}
