/* test_patch.c -- navigation on M^l (src/mesh/patch.c), checked against a
 * brute-force enumeration of the grid points and small triangles of M^l. */
#include "mesh/patch.h"
#include "testutil.h"
#include "topo_meshes.h"

static uint32_t g_fv[3 * TM_MAX_F];

/* Every representation (face, grid point) of every vertex of M^l, and the
 * small triangles of every patch, from srs_gp_id alone. */
typedef struct {
    uint64_t nvl, nfl;
    uint32_t *rep_start; /* nvl+1 */
    srs_gp *reps;
    uint64_t *tri;       /* nfl*3, normalized (smallest id first, ccw kept) */
} brute;

static void norm3(uint64_t t[3])
{
    while (t[0] > t[1] || t[0] > t[2]) {
        uint64_t x = t[0];
        t[0] = t[1];
        t[1] = t[2];
        t[2] = x;
    }
}

static int cmp3(const void *a, const void *b)
{
    const uint64_t *x = a, *y = b;
    for (int i = 0; i < 3; i++)
        if (x[i] != y[i]) return x[i] < y[i] ? -1 : 1;
    return 0;
}

static void brute_build(const srs_basemesh *m, unsigned l, brute *b)
{
    uint32_t n = 1u << l;
    b->nvl = srs_level_vertex_count(m, l);
    b->nfl = (uint64_t)m->nf * n * n;
    b->rep_start = calloc(b->nvl + 1, sizeof *b->rep_start);
    size_t per = (size_t)(n + 1) * (n + 2) / 2;
    b->reps = malloc(per * m->nf * sizeof *b->reps);
    b->tri = malloc(b->nfl * 3 * sizeof *b->tri);
    for (int pass = 0; pass < 2; pass++) {
        for (uint32_t f = 0; f < m->nf; f++)
            for (uint32_t v = 0; v <= n; v++)
                for (uint32_t w = 0; v + w <= n; w++) {
                    srs_gp p = {f, n - v - w, v, w};
                    uint64_t id = srs_gp_id(m, l, p);
                    if (id >= b->nvl) continue; /* CHECKed by the caller */
                    if (pass == 0) b->rep_start[id + 1]++;
                    else b->reps[b->rep_start[id]++] = p;
                }
        if (pass == 0)
            for (uint64_t i = 0; i < b->nvl; i++) b->rep_start[i + 1] += b->rep_start[i];
        else {
            for (uint64_t i = b->nvl; i > 0; i--) b->rep_start[i] = b->rep_start[i - 1];
            b->rep_start[0] = 0;
        }
    }
    uint64_t k = 0;
    for (uint32_t f = 0; f < m->nf; f++)
        for (uint32_t v = 0; v <= n; v++)
            for (uint32_t w = 0; v + w <= n; w++) {
                uint32_t u = n - v - w;
                if (u < 1) continue;
                srs_gp p = {f, u, v, w}, q = {f, u - 1, v + 1, w}, r = {f, u - 1, v, w + 1};
                uint64_t *t = b->tri + 3 * k++;
                t[0] = srs_gp_id(m, l, p), t[1] = srs_gp_id(m, l, q), t[2] = srs_gp_id(m, l, r);
                norm3(t);
                if (v < 1) continue;
                srs_gp s = {f, u, v - 1, w + 1};
                t = b->tri + 3 * k++;
                t[0] = srs_gp_id(m, l, p), t[1] = srs_gp_id(m, l, r), t[2] = srs_gp_id(m, l, s);
                norm3(t);
            }
    qsort(b->tri, k, 3 * sizeof *b->tri, cmp3);
}

static void brute_free(brute *b)
{
    free(b->rep_start);
    free(b->reps);
    free(b->tri);
}

static int64_t find_tri(const brute *b, uint64_t a, uint64_t c, uint64_t d)
{
    uint64_t t[3] = {a, c, d};
    norm3(t);
    uint64_t *hit = bsearch(t, b->tri, b->nfl, 3 * sizeof *b->tri, cmp3);
    return hit ? (hit - b->tri) / 3 : -1;
}

static int gp_kind(srs_gp p)
{
    int zeros = (p.u == 0) + (p.v == 0) + (p.w == 0);
    return zeros; /* 0 interior, 1 edge, 2 corner */
}

#define MAXK 512

/* All checks on one mesh at one level. */
static void check_level(const srs_basemesh *m, unsigned l, const char *name)
{
    uint32_t n = 1u << l;
    brute b;
    brute_build(m, l, &b);
    static srs_vref ring[MAXK], ring2[MAXK];
    uint8_t *hits = calloc(b.nfl, 1);
    uint64_t sumK = 0, ring_faces = 0;
    int bad = 0;
    for (uint64_t id = 0; id < b.nvl && bad < 5; id++) {
        uint32_t nrep = b.rep_start[id + 1] - b.rep_start[id];
        CHECK_MSG(nrep >= 1, "%s l%u: id %llu has no grid point", name, l, (unsigned long long)id);
        if (!nrep) { bad++; continue; }
        srs_gp p = srs_gp_of_id(m, l, id);
        CHECK_MSG(p.f < m->nf && p.u + p.v + p.w == n && srs_gp_id(m, l, p) == id,
                  "%s l%u: gp_of_id(%llu) does not round-trip", name, l, (unsigned long long)id);
        int kind = gp_kind(p);
        /* canonical = lowest face among all representations */
        srs_gp c = srs_gp_canonical(m, l, p);
        uint32_t fmin = UINT32_MAX;
        for (uint32_t r = b.rep_start[id]; r < b.rep_start[id + 1]; r++)
            if (b.reps[r].f < fmin) fmin = b.reps[r].f;
        CHECK(c.f == fmin && srs_gp_id(m, l, c) == id);
        int bnd;
        int K = srs_ring(m, l, p, SRS_NONE, ring, MAXK, &bnd);
        CHECK_MSG(K > 0, "%s l%u: ring(%llu) = %d", name, l, (unsigned long long)id, K);
        if (K <= 0) { bad++; continue; }
        sumK += (uint64_t)K;
        /* valence by kind */
        if (kind == 0) CHECK(K == 6 && !bnd);
        if (kind == 1) {
            int on_bnd = nrep == 1;
            CHECK_MSG(K == (on_bnd ? 4 : 6) && bnd == on_bnd, "%s l%u id %llu K %d bnd %d", name,
                      l, (unsigned long long)id, K, bnd);
        }
        if (kind == 2)
            CHECK(K == (int)m->valence[id] && bnd == m->v_boundary[id] &&
                  nrep == m->valence[id] - m->v_boundary[id]);
        if (K < 6 || K > 6) CHECK(kind == 2 || (kind == 1 && bnd));
        for (int i = 0; i < K; i++) {
            CHECK(ring[i].id < b.nvl && ring[i].id != id);
            CHECK(srs_gp_id(m, l, ring[i].gp) == ring[i].id);
            for (int j = 0; j < i; j++) CHECK(ring[i].id != ring[j].id);
        }
        /* faces of the fan are small triangles of M^l, found 3 times in all */
        int nface = bnd ? K - 1 : K;
        for (int i = 0; i < nface; i++) {
            const srs_vref *y = &ring[i], *z = &ring[(i + 1) % K];
            int64_t t = find_tri(&b, id, y->id, z->id);
            CHECK_MSG(t >= 0, "%s l%u: ring face (%llu %llu %llu) is not a face of M^l", name,
                      l, (unsigned long long)id, (unsigned long long)y->id,
                      (unsigned long long)z->id);
            if (t >= 0) hits[t]++;
            ring_faces++;
            /* apex closes the triangle both ways round */
            srs_vref a;
            CHECK(srs_apex(m, l, p, y->gp, &a) == 1 && a.id == z->id);
            CHECK(srs_apex(m, l, y->gp, z->gp, &a) == 1 && a.id == id);
            CHECK(srs_apex(m, l, z->gp, p, &a) == 1 && a.id == y->id);
        }
        if (bnd) {
            srs_vref a;
            CHECK(srs_apex(m, l, p, ring[K - 1].gp, &a) == 0);
            CHECK(srs_apex(m, l, ring[0].gp, p, &a) == 0);
        }
        /* symmetry */
        for (int i = 0; i < K; i++) {
            int bnd2, K2 = srs_ring(m, l, ring[i].gp, SRS_NONE, ring2, MAXK, &bnd2), found = 0;
            for (int j = 0; j < K2; j++) found += ring2[j].id == id;
            CHECK_MSG(found == 1, "%s l%u: %llu in ring of %llu but not back", name, l,
                      (unsigned long long)ring[i].id, (unsigned long long)id);
        }
        /* every other representation gives the same ring (same cyclic order,
         * rotated to the same start for interior vertices) */
        for (uint32_t r = b.rep_start[id]; r < b.rep_start[id + 1]; r++) {
            int bnd2, K2 = srs_ring(m, l, b.reps[r], ring[0].id, ring2, MAXK, &bnd2);
            CHECK(K2 == K && bnd2 == bnd);
            srs_gp c2 = srs_gp_canonical(m, l, b.reps[r]);
            CHECK(c2.f == c.f && c2.u == c.u && c2.v == c.v && c2.w == c.w);
            if (K2 != K) continue;
            for (int i = 0; i < K; i++) CHECK(ring2[i].id == ring[i].id);
            /* apex from this representation toward each neighbour */
            for (int i = 0; i < nface; i++) {
                srs_vref a;
                CHECK(srs_apex(m, l, b.reps[r], ring[i].gp, &a) == 1 &&
                      a.id == ring[(i + 1) % K].id);
            }
        }
        /* cap too small */
        if (K > 1) CHECK(srs_ring(m, l, p, SRS_NONE, ring2, (unsigned)K - 1, &bnd) == -1);
        if (tu_cur_failed) bad++;
    }
    CHECK_MSG(ring_faces == 3 * b.nfl, "%s l%u: %llu ring faces, expected %llu", name, l,
              (unsigned long long)ring_faces, (unsigned long long)(3 * b.nfl));
    for (uint64_t t = 0; t < b.nfl; t++) CHECK(hits[t] == 3);
    /* Euler characteristic of M^l equals the base's */
    CHECK(sumK % 2 == 0);
    int64_t chi = (int64_t)b.nvl - (int64_t)(sumK / 2) + (int64_t)b.nfl;
    int64_t chi0 = (int64_t)m->nv - (int64_t)m->ne + (int64_t)m->nf;
    CHECK_MSG(chi == chi0, "%s l%u: chi %lld vs %lld", name, l, (long long)chi, (long long)chi0);
    free(hits);
    brute_free(&b);
}

typedef uint32_t (*gen_fn)(uint32_t *fv, uint32_t *nv);
static uint32_t g_torus44(uint32_t *fv, uint32_t *nv) { return tm_torus(fv, nv, 4, 4); }
static uint32_t g_torus35(uint32_t *fv, uint32_t *nv) { return tm_torus(fv, nv, 3, 5); }
static uint32_t g_fan6(uint32_t *fv, uint32_t *nv) { return tm_fan(fv, nv, 6); }
static uint32_t g_fan3(uint32_t *fv, uint32_t *nv) { return tm_fan(fv, nv, 3); }
static uint32_t g_disk5(uint32_t *fv, uint32_t *nv) { return tm_disk2(fv, nv, 5); }
static uint32_t g_strip(uint32_t *fv, uint32_t *nv) { return tm_strip(fv, nv, 4); }
static uint32_t g_cyl(uint32_t *fv, uint32_t *nv) { return tm_cylinder(fv, nv, 2, 5); }
static uint32_t g_fan40(uint32_t *fv, uint32_t *nv) { return tm_fan(fv, nv, 40); }

static void run_mesh(const char *name, gen_fn gen, unsigned maxl)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf = gen(g_fv, &nv);
    int rc = srs_basemesh_build(ctx, nv, nf, g_fv, NULL, &m);
    CHECK_MSG(rc == SRS_OK, "%s: %s", name, srs_ctx_message(ctx));
    if (!rc) {
        for (unsigned l = 0; l <= maxl && !tu_cur_failed; l++) check_level(&m, l, name);
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

static void test_closed(void)
{
    run_mesh("tetra", tm_tetra, 4);
    run_mesh("octa", tm_octa, 4);
    run_mesh("icosa", tm_icosa, 4);
    run_mesh("cube", tm_cube, 4);
}

static void test_tori(void)
{
    run_mesh("torus4x4", g_torus44, 4);
    run_mesh("torus3x5", g_torus35, 4);
    run_mesh("genus2", tm_genus2, 4);
}

static void test_open(void)
{
    run_mesh("fan6", g_fan6, 4);
    run_mesh("fan3", g_fan3, 4);
    run_mesh("disk5", g_disk5, 4);
    run_mesh("strip", g_strip, 4);
    run_mesh("cylinder", g_cyl, 4);
}

static void test_components_and_high_valence(void)
{
    run_mesh("tetra+octa", tm_two, 3);
    run_mesh("fan40", g_fan40, 3);
}

/* gp_of_id at deep levels (large n: the square-root inversion) and range */
static void test_gp_of_id_deep(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf = tm_icosa(g_fv, &nv);
    CHECK(srs_basemesh_build(ctx, nv, nf, g_fv, NULL, &m) == SRS_OK);
    for (unsigned l = 5; l <= 20; l++) {
        uint64_t V = srs_level_vertex_count(&m, l), x = 0x9e3779b97f4a7c15ull;
        uint64_t n = 1ull << l, I = srs_interior_count(n), base = nv + (uint64_t)m.ne * (n - 1);
        for (int i = 0; i < 20000; i++) {
            x ^= x << 13, x ^= x >> 7, x ^= x << 17;
            uint64_t id = x % V;
            /* also the first and last point of each row of a patch */
            if (i % 4 == 1) {
                uint64_t vrow = 1 + x % (n - 2);
                id = base + (x % nf) * I + srs_tri_rank(n, vrow, 1);
            } else if (i % 4 == 2) {
                uint64_t vrow = 1 + x % (n - 2);
                id = base + (x % nf) * I + srs_tri_rank(n, vrow, n - 1 - vrow);
            }
            srs_gp p = srs_gp_of_id(&m, l, id);
            CHECK_MSG(p.f < nf && p.u + p.v + p.w == n && srs_gp_id(&m, l, p) == id,
                      "l %u id %llu", l, (unsigned long long)id);
            if (tu_cur_failed) break;
        }
        srs_gp none = srs_gp_of_id(&m, l, V);
        CHECK(none.f == SRS_NONE);
    }
    srs_gp none = srs_gp_of_id(&m, 0, nv);
    CHECK(none.f == SRS_NONE);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_ring_order_and_args(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t nv, nf = tm_octa(g_fv, &nv);
    CHECK(srs_basemesh_build(ctx, nv, nf, g_fv, NULL, &m) == SRS_OK);
    srs_vref r[8];
    int bnd;
    /* interior point: the documented first neighbour (u-1, v+1, w), then ccw */
    srs_gp p = {3, 2, 1, 1};
    CHECK(srs_ring(&m, 2, p, SRS_NONE, r, 8, &bnd) == 6 && !bnd);
    CHECK(r[0].gp.f == 3 && r[0].gp.u == 1 && r[0].gp.v == 2 && r[0].gp.w == 1);
    CHECK(r[1].gp.u == 1 && r[1].gp.v == 1 && r[1].gp.w == 2);
    /* start_id rotates */
    uint64_t want = r[4].id;
    CHECK(srs_ring(&m, 2, p, want, r, 8, &bnd) == 6 && r[0].id == want);
    /* invalid grid points */
    srs_gp bad = {3, 2, 2, 1}, badf = {8, 4, 0, 0};
    CHECK(srs_ring(&m, 2, bad, SRS_NONE, r, 8, &bnd) == -1);
    CHECK(srs_ring(&m, 2, badf, SRS_NONE, r, 8, &bnd) == -1);
    /* apex of non-adjacent points and of a point with itself */
    srs_vref z;
    srs_gp far = {3, 0, 0, 4};
    CHECK(srs_apex(&m, 2, p, far, &z) == 0);
    CHECK(srs_apex(&m, 2, p, p, &z) == 0);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_closed);
    RUN(test_tori);
    RUN(test_open);
    RUN(test_components_and_high_valence);
    RUN(test_gp_of_id_deep);
    RUN(test_ring_order_and_args);
    return test_summary();
}
