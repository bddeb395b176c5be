/*
 * test_butterfly.c -- the Butterfly stencils (DESIGN §3.1): K-rule tables,
 * affine invariance, linear reproduction, structure of the canonical parent
 * edge, fast path == generic path, ownership of subdivide, and agreement
 * with OpenMesh's ModifiedButterflyT through tests/oracle_openmesh.
 */
#include "stencil/butterfly.h"
#include "stencil/frame.h"
#include "core/pool.h"
#include "testutil.h"

#include <stdint.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static const char *g_argv0;

/* ---- meshes with positions -------------------------------------------- */

#define MAXV 512
#define MAXF 1024

typedef struct {
    const char *name;
    uint32_t nv, nf;
    double pos[3 * MAXV];
    uint32_t fv[3 * MAXF];
} tmesh;

static uint32_t tm_v(tmesh *t, double x, double y, double z)
{
    t->pos[3 * t->nv] = x;
    t->pos[3 * t->nv + 1] = y;
    t->pos[3 * t->nv + 2] = z;
    return t->nv++;
}

static void tm_f(tmesh *t, uint32_t a, uint32_t b, uint32_t c)
{
    t->fv[3 * t->nf] = a;
    t->fv[3 * t->nf + 1] = b;
    t->fv[3 * t->nf + 2] = c;
    t->nf++;
}

static void mk_tetra(tmesh *t)
{
    t->name = "tetrahedron";
    tm_v(t, 1, 1, 1), tm_v(t, 1, -1, -1), tm_v(t, -1, 1, -1), tm_v(t, -1, -1, 1);
    tm_f(t, 0, 1, 2), tm_f(t, 0, 3, 1), tm_f(t, 0, 2, 3), tm_f(t, 1, 3, 2);
}

static void mk_octa(tmesh *t)
{
    t->name = "octahedron";
    tm_v(t, 1, 0, 0), tm_v(t, -1, 0, 0), tm_v(t, 0, 1, 0);
    tm_v(t, 0, -1, 0), tm_v(t, 0, 0, 1), tm_v(t, 0, 0, -1);
    static const uint32_t f[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    for (int i = 0; i < 8; i++) tm_f(t, f[3 * i], f[3 * i + 1], f[3 * i + 2]);
}

static void mk_icosa(tmesh *t)
{
    t->name = "icosahedron";
    double p = (1 + sqrt(5.0)) / 2;
    double v[12][3] = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                       {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
    for (int i = 0; i < 12; i++) tm_v(t, v[i][0], v[i][1], v[i][2]);
    static const uint32_t f[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,
                                 11, 10, 2, 10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8,
                                 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
    for (int i = 0; i < 20; i++) tm_f(t, f[3 * i], f[3 * i + 1], f[3 * i + 2]);
}

/* K-gonal bipyramid: poles of valence K, equator of valence 4 */
static void mk_bipyramid(tmesh *t, unsigned K)
{
    t->name = "bipyramid";
    for (unsigned i = 0; i < K; i++)
        tm_v(t, cos(2 * M_PI * i / K), sin(2 * M_PI * i / K), 0.1 * (i % 3));
    uint32_t top = tm_v(t, 0.1, 0, 1.3), bot = tm_v(t, 0, -0.1, -0.9);
    for (unsigned i = 0; i < K; i++) {
        tm_f(t, i, (i + 1) % K, top);
        tm_f(t, (i + 1) % K, i, bot);
    }
}

/* replaces face f by three faces around a new vertex (valence 3) */
static void stellate(tmesh *t, uint32_t f, double lift)
{
    uint32_t a = t->fv[3 * f], b = t->fv[3 * f + 1], c = t->fv[3 * f + 2];
    double q[3];
    for (int k = 0; k < 3; k++)
        q[k] = (t->pos[3 * a + k] + t->pos[3 * b + k] + t->pos[3 * c + k]) / 3 * lift;
    uint32_t x = tm_v(t, q[0], q[1], q[2]);
    t->fv[3 * f + 2] = x;
    tm_f(t, b, c, x);
    tm_f(t, c, a, x);
}

/* closed mesh with valences 3, 8, 10 and more: a 10-bipyramid with stellated faces */
static void mk_mixed(tmesh *t)
{
    mk_bipyramid(t, 10);
    t->name = "mixed";
    stellate(t, 0, 1.2);
    stellate(t, 5, 1.1);
    stellate(t, 6, 1.3);
}

/* a disk: centre of valence K (interior), boundary ring of valence 3;
 * flat and a regular polygon when bump == 0 */
static void mk_fan(tmesh *t, unsigned K, double bump)
{
    t->name = "fan";
    uint32_t c = tm_v(t, 0, 0, bump);
    for (unsigned i = 0; i < K; i++)
        tm_v(t, cos(2 * M_PI * i / K), sin(2 * M_PI * i / K), bump * 0.3 * (i % 2));
    for (unsigned i = 0; i < K; i++) tm_f(t, c, 1 + i, 1 + (i + 1) % K);
}

/* an open fan of k triangles: the centre is a boundary vertex of valence k+1 */
static void mk_open_fan(tmesh *t, unsigned k)
{
    t->name = "open fan";
    uint32_t c = tm_v(t, 0, 0, 0.2);
    for (unsigned i = 0; i <= k; i++) {
        double a = 1.5 * M_PI * i / k;
        tm_v(t, cos(a), sin(a), 0.1 * (i % 2));
    }
    for (unsigned i = 0; i < k; i++) tm_f(t, c, 1 + i, 2 + i);
}

/* a strip of 2L triangles: boundary valences 2, 3 at the ends, 4 inside */
static void mk_strip(tmesh *t, unsigned L)
{
    t->name = "strip";
    for (unsigned i = 0; i <= L; i++) {
        tm_v(t, i, 0, 0.05 * (i % 2));
        tm_v(t, i + 0.3, 1, 0.1 * (i % 3));
    }
    for (unsigned i = 0; i < L; i++) {
        uint32_t b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * i + 2, t1 = 2 * i + 3;
        tm_f(t, b0, b1, t0);
        tm_f(t, b1, t1, t0);
    }
}

/* an R x C vertex grid in a plane through an affine map: interior valence 6,
 * boundary 4, corners 2 and 3 */
static void mk_grid(tmesh *t, unsigned R, unsigned C, double z)
{
    t->name = "grid";
    for (unsigned r = 0; r < R; r++)
        for (unsigned c = 0; c < C; c++)
            tm_v(t, 1.0 * c + 0.4 * r, 0.3 * c + 0.9 * r, z * (c + 2.0 * r));
    for (unsigned r = 0; r + 1 < R; r++)
        for (unsigned c = 0; c + 1 < C; c++) {
            uint32_t a = r * C + c, b = a + 1, d = a + C, e = d + 1;
            tm_f(t, a, b, e);
            tm_f(t, a, e, d);
        }
}

/* an R x C torus: every vertex valence 6 */
static void mk_torus(tmesh *t, unsigned R, unsigned C)
{
    t->name = "torus";
    for (unsigned r = 0; r < R; r++)
        for (unsigned c = 0; c < C; c++) {
            double th = 2 * M_PI * c / C, ph = 2 * M_PI * r / R;
            tm_v(t, (1 + 0.4 * cos(ph)) * cos(th), (1 + 0.4 * cos(ph)) * sin(th), 0.4 * sin(ph));
        }
    for (unsigned r = 0; r < R; r++)
        for (unsigned c = 0; c < C; c++) {
            uint32_t a = r * C + c, b = r * C + (c + 1) % C;
            uint32_t d = ((r + 1) % R) * C + c, e = ((r + 1) % R) * C + (c + 1) % C;
            tm_f(t, a, b, e);
            tm_f(t, a, e, d);
        }
}

static int build(srs_ctx *ctx, const tmesh *t, srs_basemesh *m)
{
    int rc = srs_basemesh_build(ctx, t->nv, t->nf, t->fv, t->pos, m);
    if (rc) printf("  basemesh %s: %s\n", t->name, srs_ctx_message(ctx));
    return rc;
}

/* all the test meshes, rebuilt into *t by index; 0 when past the end */
static int mesh_by_index(int i, tmesh *t)
{
    memset(t, 0, sizeof *t);
    switch (i) {
    case 0: mk_tetra(t); return 1;
    case 1: mk_octa(t); return 1;
    case 2: mk_icosa(t); return 1;
    case 3: mk_mixed(t); return 1;
    case 4: mk_fan(t, 5, 0.3); return 1;
    case 5: mk_fan(t, 11, 0.2); return 1;
    case 6: mk_open_fan(t, 4); return 1;
    case 7: mk_strip(t, 4); return 1;
    case 8: mk_grid(t, 4, 5, 0.1); return 1;
    case 9: mk_torus(t, 4, 5); return 1;
    case 10: mk_bipyramid(t, 3); return 1;
    case 11: mk_bipyramid(t, 12); return 1;
    case 12: mk_fan(t, 3, 0.5); return 1;
    case 13: mk_open_fan(t, 1); return 1;
    default: break;
    }
    /* valences 4..10 at the poles of bipyramids (closed), 4..12 at fan centres (open) */
    if (i >= 14 && i < 21) {
        mk_bipyramid(t, (unsigned)(i - 10));
        return 1;
    }
    if (i >= 21 && i < 30) {
        mk_fan(t, (unsigned)(i - 17), 0.25);
        return 1;
    }
    return 0;
}

/* ---- level positions -------------------------------------------------- */

/* barycentric interpolation of the base positions (a piecewise-linear M^l) */
static double *linear_level(srs_ctx *ctx, const srs_basemesh *m, unsigned l)
{
    uint64_t nvl = srs_level_vertex_count(m, l);
    double *x = srs_malloc(ctx, (size_t)nvl * 3 * sizeof *x);
    double n = (double)(1u << l);
    for (uint64_t id = 0; id < nvl; id++) {
        srs_gp p = srs_gp_of_id(m, l, id);
        const uint32_t *fv = m->fv + 3 * p.f;
        for (int k = 0; k < 3; k++)
            x[3 * id + k] = (p.u * m->pos[3 * fv[0] + k] + p.v * m->pos[3 * fv[1] + k] +
                             p.w * m->pos[3 * fv[2] + k]) / n;
    }
    return x;
}

static uint64_t g_rng = 88172645463325252ull;
static double rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return (double)(g_rng >> 11) / 9007199254740992.0 - 0.5;
}

static double *random_level(srs_ctx *ctx, const srs_basemesh *m, unsigned l)
{
    double *x = linear_level(ctx, m, l);
    uint64_t nvl = srs_level_vertex_count(m, l);
    for (uint64_t i = 0; i < 3 * nvl; i++) x[i] += 0.05 * rnd();
    return x;
}

static double *nan_array(srs_ctx *ctx, uint64_t nvl)
{
    double *x = srs_malloc(ctx, (size_t)nvl * 3 * sizeof *x);
    for (uint64_t i = 0; i < 3 * nvl; i++) x[i] = NAN;
    return x;
}

/* is flat id `id` of level j an odd vertex of level j? */
static int is_odd(const srs_basemesh *m, unsigned j, uint64_t id, srs_gp *p)
{
    *p = srs_gp_of_id(m, j, id);
    return srs_gp_level(p, j) == j;
}

/* ---- tests ------------------------------------------------------------- */

static void test_krule_formulas(void)
{
    const unsigned Ks[] = {3, 4, 5, 6, 7, 12, 100};
    double s[100];
    CHECK(srs_butterfly_krule(2, s) == -1);
    CHECK(srs_butterfly_krule(3, s) == 0);
    CHECK_NEAR(s[0], 5.0 / 12, 0);
    CHECK_NEAR(s[1], -1.0 / 12, 0);
    CHECK_NEAR(s[2], -1.0 / 12, 0);
    CHECK(srs_butterfly_krule(4, s) == 0);
    CHECK(s[0] == 3.0 / 8 && s[1] == 0 && s[2] == -1.0 / 8 && s[3] == 0);
    for (size_t i = 0; i < sizeof Ks / sizeof *Ks; i++) {
        unsigned K = Ks[i];
        CHECK(srs_butterfly_krule(K, s) == 0);
        double sum = 0;
        for (unsigned j = 0; j < K; j++) {
            sum += s[j];
            if (K >= 5) {
                double ref = (0.25 + cos(2 * M_PI * j / K) + 0.5 * cos(4 * M_PI * j / K)) / K;
                CHECK_NEAR(s[j], ref, 1e-15);
            }
            if (j > 0) CHECK_NEAR(s[j], s[K - j], 1e-15);
        }
        /* with the centre weight 3/4 the rule is affine invariant */
        CHECK_NEAR(sum + 0.75, 1.0, 1e-14);
    }
    /* spot values of the formula */
    CHECK(srs_butterfly_krule(5, s) == 0);
    CHECK_NEAR(s[0], 1.75 / 5, 1e-15);
    CHECK(srs_butterfly_krule(12, s) == 0);
    CHECK_NEAR(s[3], (0.25 + 0 - 0.5) / 12, 1e-15);
    CHECK_NEAR(s[6], (0.25 - 1 + 0.5) / 12, 1e-15);
}

/* number of entries the K-rules of the irregular interior endpoints need */
static unsigned krule_entries(const srs_basemesh *m, unsigned l, uint64_t a, srs_vref *ring,
                              unsigned cap, char *seen)
{
    int bd;
    srs_gp p = srs_gp_of_id(m, l, a);
    int K = srs_ring(m, l, p, UINT64_MAX, ring, cap, &bd);
    if (bd || K == 6) return 0;
    if (K < 64) seen[K] = 1;
    return (unsigned)K + 1;
}

/* Every stencil of every mesh, levels 1..3: weights sum to 1; canonical
 * orientation; b0, b1 agree with srs_apex; optimizable exactly when both
 * endpoints are interior of valence 6; K-rules only at valence != 6. */
static void test_stencil_structure(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    srs_vref ring[64];
    long nst = 0, nopt = 0, nbd = 0, nk = 0, nwing = 0;
    char seen_open[64] = {0}, seen_closed[64] = {0};
    for (int mi = 0; mesh_by_index(mi, t); mi++) {
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &m);
        CHECK(ws != NULL);
        for (unsigned j = 1; j <= 3 && ws; j++) {
            uint64_t nvl = srs_level_vertex_count(&m, j);
            for (uint64_t id = 0; id < nvl; id++) {
                srs_gp p;
                if (!is_odd(&m, j, id, &p)) continue;
                srs_stencil st;
                int rc = srs_butterfly_stencil(&m, j, p, ws, &st);
                CHECK_MSG(rc == SRS_OK, "%s level %u id %llu", t->name, j, (unsigned long long)id);
                if (rc) continue;
                nst++;
                unsigned l = j - 1;
                srs_gp ga = srs_gp_of_id(&m, l, st.a0), gb = srs_gp_of_id(&m, l, st.a1);
                srs_vref z;
                CHECK(srs_apex(&m, l, ga, gb, &z) == 1 && z.id == st.b0);
                int bd0, bd1;
                int K0 = srs_ring(&m, l, ga, UINT64_MAX, ring, 64, &bd0);
                int K1 = srs_ring(&m, l, gb, UINT64_MAX, ring, 64, &bd1);
                if (st.b1 == UINT64_MAX) {
                    nbd++;
                    CHECK(srs_apex(&m, l, gb, ga, &z) == 0);
                    CHECK(bd0 && bd1);
                    CHECK(st.n == 4 && !st.optimizable);
                } else {
                    CHECK_MSG(st.a0 < st.a1, "%s: interior edge not oriented by id", t->name);
                    CHECK(srs_apex(&m, l, gb, ga, &z) == 1 && z.id == st.b1);
                    int opt = !bd0 && !bd1 && K0 == 6 && K1 == 6;
                    CHECK_MSG(st.optimizable == opt, "%s level %u K %d %d bd %d %d", t->name, j,
                              K0, K1, bd0, bd1);
                    int reg = (K0 == 6 && K1 == 6) || (bd0 && K1 == 6) || (bd1 && K0 == 6) ||
                              (bd0 && bd1);
                    if (opt) {
                        nopt++;
                        CHECK(st.pt[0] == st.a0 && st.pt[1] == st.a1 && st.pt[2] == st.b0 &&
                              st.pt[3] == st.b1);
                        /* wings agree with srs_apex across each edge */
                        srs_gp g0 = srs_gp_of_id(&m, l, st.b0), g1 = srs_gp_of_id(&m, l, st.b1);
                        CHECK(srs_apex(&m, l, g0, gb, &z) == 1 && z.id == st.pt[4]);
                        CHECK(srs_apex(&m, l, ga, g0, &z) == 1 && z.id == st.pt[5]);
                        CHECK(srs_apex(&m, l, g1, ga, &z) == 1 && z.id == st.pt[6]);
                        CHECK(srs_apex(&m, l, gb, g1, &z) == 1 && z.id == st.pt[7]);
                    } else if (reg) {
                        nwing += st.n > 8;
                        CHECK(st.n >= 8 && st.n <= 16 && (st.n - 8) % 2 == 0);
                    } else {
                        nk++;
                        char *seen = m.boundary_edges ? seen_open : seen_closed;
                        unsigned e = krule_entries(&m, l, st.a0, ring, 64, seen) +
                                     krule_entries(&m, l, st.a1, ring, 64, seen);
                        CHECK_MSG(st.n == e, "%s: K-rule stencil has %u entries, expected %u",
                                  t->name, st.n, e);
                    }
                }
                double sum = 0;
                if (st.optimizable) sum = 2 * 0.5 + 2 * 0.125 + 4 * -0.0625;
                for (unsigned i = 0; i < st.n; i++) sum += st.w[i];
                CHECK_NEAR(sum, 1.0, 1e-14);
            }
        }
        srs_bfly_ws_free(ctx, ws);
        srs_basemesh_free(ctx, &m);
    }
    printf("  %ld stencils: %ld optimizable, %ld boundary, %ld K-rule, %ld with replaced wings\n",
           nst, nopt, nbd, nk, nwing);
    CHECK(nopt > 0 && nbd > 0 && nk > 0 && nwing > 0);
    for (int K = 3; K <= 12; K++)
        if (K != 6) CHECK_MSG(seen_open[K] && seen_closed[K], "K-rule of valence %d not exercised", K);
    CHECK(!seen_open[6] && !seen_closed[6]);
    free(t);
    srs_ctx_free(ctx);
}

/* The parent edge of an odd vertex is the edge it lies on: with linear
 * positions, the odd vertex is the midpoint of a0 and a1. */
static void test_parent_edge_midpoint(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    for (int mi = 0; mesh_by_index(mi, t); mi++) {
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &m);
        for (unsigned j = 1; j <= 3; j++) {
            double *C = linear_level(ctx, &m, j - 1), *F = linear_level(ctx, &m, j);
            uint64_t nvl = srs_level_vertex_count(&m, j);
            for (uint64_t id = 0; id < nvl; id++) {
                srs_gp p;
                srs_stencil st;
                if (!is_odd(&m, j, id, &p)) continue;
                /* any representation of the point gives the same stencil */
                srs_gp pc = srs_gp_canonical(&m, j, p);
                CHECK(srs_butterfly_stencil(&m, j, p, ws, &st) == SRS_OK);
                uint64_t e[4] = {st.a0, st.a1, st.b0, st.b1};
                CHECK(srs_butterfly_stencil(&m, j, pc, ws, &st) == SRS_OK);
                CHECK(e[0] == st.a0 && e[1] == st.a1 && e[2] == st.b0 && e[3] == st.b1);
                for (int k = 0; k < 3; k++)
                    CHECK_NEAR(F[3 * id + k], 0.5 * (C[3 * st.a0 + k] + C[3 * st.a1 + k]), 1e-14);
            }
            srs_free(ctx, C);
            srs_free(ctx, F);
        }
        srs_bfly_ws_free(ctx, ws);
        srs_basemesh_free(ctx, &m);
    }
    free(t);
    srs_ctx_free(ctx);
}

/* Component r of A x + T (A row-major 3x3). */
static double affine_row(const double A[9], const double T[3], int r, const double x[3])
{
    return A[3 * r] * x[0] + A[3 * r + 1] * x[1] + A[3 * r + 2] * x[2] + T[r];
}

/* Prediction commutes with x -> A x + t (the weights of every stencil sum
 * to 1), through the real subdivide path, classical and other weights. */
static void test_affine_invariance(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    const double A[9] = {1.3, -0.2, 0.5, 0.1, 0.9, -0.7, 0.4, 0.3, 1.1}, T[3] = {5, -3, 2};
    const srs_bfly_weights wts[2] = {SRS_BFLY_CLASSICAL, {0.55, 0.1, -0.075}};
    for (int mi = 0; mesh_by_index(mi, t); mi++) {
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        for (unsigned j = 1; j <= 4; j++)
            for (int wi = 0; wi < 2; wi++) {
                uint64_t nc = srs_level_vertex_count(&m, j - 1), nf = srs_level_vertex_count(&m, j);
                double *C = random_level(ctx, &m, j - 1), *C2 = nan_array(ctx, nc);
                double *F = nan_array(ctx, nf), *F2 = nan_array(ctx, nf);
                for (uint64_t i = 0; i < nc; i++)
                    for (int r = 0; r < 3; r++)
                        C2[3 * i + r] = affine_row(A, T, r, C + 3 * i);
                CHECK(srs_butterfly_subdivide(ctx, &m, j, &wts[wi], C, F, 0, m.nf) == SRS_OK);
                CHECK(srs_butterfly_subdivide(ctx, &m, j, &wts[wi], C2, F2, 0, m.nf) == SRS_OK);
                double worst = 0;
                for (uint64_t i = 0; i < nf; i++)
                    for (int r = 0; r < 3; r++) {
                        double y = affine_row(A, T, r, F + 3 * i);
                        double d = fabs(y - F2[3 * i + r]);
                        if (!(d <= worst)) worst = d; /* NaN propagates */
                    }
                CHECK_MSG(worst <= 1e-13, "%s level %u: affine error %g", t->name, j, worst);
                srs_free(ctx, C), srs_free(ctx, C2), srs_free(ctx, F), srs_free(ctx, F2);
            }
        srs_basemesh_free(ctx, &m);
    }
    free(t);
    srs_ctx_free(ctx);
}

/* On a planar lattice (linear positions of a flat grid) every interior-edge
 * prediction is the midpoint of the parent edge, and so is every boundary
 * prediction with collinear, evenly spaced p0, a0, a1, p1. On a flat fan
 * whose ring is a regular K-gon, the K-rule of the centre gives the midpoint. */
static void test_linear_reproduction(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    long checked = 0;
    for (int mi = 0; mi < 5; mi++) {
        memset(t, 0, sizeof *t);
        int fan = mi > 0;
        static const unsigned fanK[] = {0, 3, 4, 7, 12};
        if (fan) mk_fan(t, fanK[mi], 0);
        else mk_grid(t, 4, 5, 0.1);
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &m);
        for (unsigned j = 1; j <= 4; j++) {
            double *C = linear_level(ctx, &m, j - 1);
            double *F = nan_array(ctx, srs_level_vertex_count(&m, j));
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &SRS_BFLY_CLASSICAL, C, F, 0, m.nf) == 0);
            uint64_t nvl = srs_level_vertex_count(&m, j);
            for (uint64_t id = 0; id < nvl; id++) {
                srs_gp p;
                srs_stencil st;
                if (!is_odd(&m, j, id, &p)) continue;
                CHECK(srs_butterfly_stencil(&m, j, p, ws, &st) == SRS_OK);
                int want;
                if (fan) {
                    want = st.a0 == 0; /* spoke: K-rule of the centre (valence K) */
                } else if (st.b1 != UINT64_MAX) {
                    want = 1;
                } else {
                    /* ids 2, 3 are p0, p1 of the boundary rule */
                    want = 1;
                    for (int k = 0; k < 3; k++) {
                        double a0 = C[3 * st.a0 + k], a1 = C[3 * st.a1 + k];
                        if (fabs(C[3 * st.id[2] + k] - (2 * a0 - a1)) > 1e-12 ||
                            fabs(C[3 * st.id[3] + k] - (2 * a1 - a0)) > 1e-12)
                            want = 0;
                    }
                }
                if (!want) continue;
                checked++;
                for (int k = 0; k < 3; k++)
                    CHECK_NEAR(F[3 * id + k], 0.5 * (C[3 * st.a0 + k] + C[3 * st.a1 + k]), 1e-14);
            }
            srs_free(ctx, C);
            srs_free(ctx, F);
        }
        srs_bfly_ws_free(ctx, ws);
        srs_basemesh_free(ctx, &m);
    }
    printf("  %ld predictions checked against midpoints\n", checked);
    CHECK(checked > 1000);
    free(t);
    srs_ctx_free(ctx);
}

/* srs_butterfly_merge (the inverse's merge in place) == subdividing into a
 * separate array and adding d at the odd ids, bitwise, on every mesh and
 * level, also over split face ranges; it fails (and this test with it) if
 * the merge rounds P and d in another order or skips a vertex. */
static void test_merge_in_place(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    const srs_bfly_weights wt = {0.55, 0.1, -0.075};
    long odd = 0;
    const int meshes[] = {1, 2, 3, 7, 8, 9, 5};
    for (size_t mi = 0; mi < sizeof meshes / sizeof *meshes; mi++) {
        mesh_by_index(meshes[mi], t);
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        for (unsigned j = 1; j <= 5; j++) {
            uint64_t nf = srs_level_vertex_count(&m, j);
            double *C = random_level(ctx, &m, j - 1), *D = random_level(ctx, &m, j);
            double *F = nan_array(ctx, nf), *G = malloc(nf * 24);
            memcpy(G, D, nf * 24);
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &wt, C, F, 0, m.nf) == SRS_OK);
            uint32_t half = m.nf / 3;
            CHECK(srs_butterfly_merge(ctx, &m, j, &wt, C, G, 0, half) == SRS_OK);
            CHECK(srs_butterfly_merge(ctx, &m, j, &wt, C, G, half, m.nf) == SRS_OK);
            long bad = 0;
            for (uint64_t id = 0; id < nf; id++) {
                srs_gp p;
                int o = is_odd(&m, j, id, &p);
                odd += o;
                for (int k = 0; k < 3; k++) {
                    double ref = o ? F[3 * id + k] + D[3 * id + k] : F[3 * id + k];
                    if (memcmp(&ref, &G[3 * id + k], sizeof ref)) bad++;
                }
            }
            CHECK_MSG(bad == 0, "%s level %u: %ld coordinates differ", t->name, j, bad);
            srs_free(ctx, C), srs_free(ctx, D), srs_free(ctx, F), free(G);
        }
        srs_basemesh_free(ctx, &m);
    }
    CHECK(odd > 10000);
    free(t);
    srs_ctx_free(ctx);
}

/* Every code path of the rows (scalar, SSE2, AVX2 where this CPU has them)
 * gives the scalar path's bits, subdividing and merging, over whole and
 * split face ranges, on coordinates spread over many magnitudes; the paths
 * not available here are reported (they fall back to the next one). */
static void test_row_paths(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    const srs_bfly_weights wt = {0.55, 0.1, -0.075};
    int paths = srs_frame_batch_paths();
    printf("  row paths on this CPU: scalar%s%s\n", paths & (1 << SRS_FRAME_PATH_SSE2) ? ", SSE2" : "",
           paths & (1 << SRS_FRAME_PATH_AVX2) ? ", AVX2" : "");
    long compared = 0;
    const int meshes[] = {1, 2, 3, 7, 8, 9, 5};
    for (size_t mi = 0; mi < sizeof meshes / sizeof *meshes; mi++) {
        mesh_by_index(meshes[mi], t);
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        for (unsigned j = 1; j <= 6; j++) {
            uint64_t nc = srs_level_vertex_count(&m, j - 1), nf = srs_level_vertex_count(&m, j);
            double *C = random_level(ctx, &m, j - 1), *D = random_level(ctx, &m, j);
            for (uint64_t i = 0; i < 3 * nc; i++) C[i] = ldexp(C[i], (int)(i % 61) - 30);
            double *R[2], *X = malloc(nf * 24);
            for (int merge = 0; merge < 2; merge++) {
                R[merge] = malloc(nf * 24);
                memcpy(R[merge], D, nf * 24);
                CHECK(srs_butterfly_subdivide_on(ctx, SRS_FRAME_PATH_SCALAR, merge, &m, j, &wt, C,
                                                 R[merge], 0, m.nf) == SRS_OK);
                for (int path = SRS_FRAME_PATH_SSE2; path <= SRS_FRAME_PATH_AVX2; path++) {
                    memcpy(X, D, nf * 24);
                    uint32_t cut = m.nf / 2;
                    CHECK(srs_butterfly_subdivide_on(ctx, path, merge, &m, j, &wt, C, X, 0, cut) == SRS_OK);
                    CHECK(srs_butterfly_subdivide_on(ctx, path, merge, &m, j, &wt, C, X, cut, m.nf) == SRS_OK);
                    long bad = memcmp(X, R[merge], nf * 24) != 0;
                    CHECK_MSG(bad == 0, "%s level %u, path %d, merge %d: differs from the scalar path",
                              t->name, j, path, merge);
                    compared += (long)nf;
                }
            }
            /* the public entry points take the widest path */
            memcpy(X, D, nf * 24);
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &wt, C, X, 0, m.nf) == SRS_OK);
            CHECK(memcmp(X, R[0], nf * 24) == 0);
            memcpy(X, D, nf * 24);
            CHECK(srs_butterfly_merge(ctx, &m, j, &wt, C, X, 0, m.nf) == SRS_OK);
            CHECK(memcmp(X, R[1], nf * 24) == 0);
            srs_free(ctx, C), srs_free(ctx, D), free(R[0]), free(R[1]), free(X);
        }
        srs_basemesh_free(ctx, &m);
    }
    CHECK(compared > 100000);
    free(t);
    srs_ctx_free(ctx);
}

/* srs_butterfly_subdivide (fast path inside patches) == the generic stencil
 * of every odd vertex, bitwise; evens are copies; every vertex is written by
 * exactly one face, so split face ranges give the same array. */
static void test_fast_equals_generic(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    const srs_bfly_weights wt = {0.55, 0.1, -0.075};
    long fast_checked = 0;
    const int meshes[] = {1, 2, 3, 7, 8, 9, 5};
    for (size_t mi = 0; mi < sizeof meshes / sizeof *meshes; mi++) {
        mesh_by_index(meshes[mi], t);
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &m);
        unsigned maxj = m.nf > 20 ? 5 : 6;
        for (unsigned j = 1; j <= maxj; j++) {
            uint64_t nc = srs_level_vertex_count(&m, j - 1), nf = srs_level_vertex_count(&m, j);
            double *C = random_level(ctx, &m, j - 1);
            double *F = nan_array(ctx, nf), *G = nan_array(ctx, nf), *H = nan_array(ctx, nf);
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &wt, C, F, 0, m.nf) == SRS_OK);
            /* two disjoint ranges into separate arrays: each vertex in exactly one */
            uint32_t half = m.nf / 2;
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &wt, C, G, 0, half) == SRS_OK);
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &wt, C, H, half, m.nf) == SRS_OK);
            long bad = 0, badown = 0;
            for (uint64_t id = 0; id < nf; id++) {
                srs_gp p;
                double ref[3];
                int ing = !isnan(G[3 * id]), inh = !isnan(H[3 * id]);
                if (ing + inh != 1) badown++;
                const double *gh = ing ? G : H;
                if (is_odd(&m, j, id, &p)) {
                    srs_stencil st;
                    CHECK(srs_butterfly_stencil(&m, j, p, ws, &st) == SRS_OK);
                    srs_butterfly_eval(&st, &wt, C, ref);
                    if (st.optimizable) fast_checked++;
                } else {
                    srs_gp c = srs_gp_coarsen(p);
                    memcpy(ref, C + 3 * srs_gp_id(&m, j - 1, c), sizeof ref);
                }
                for (int k = 0; k < 3; k++)
                    if (!(F[3 * id + k] == ref[k]) || !(gh[3 * id + k] == ref[k])) bad++;
            }
            CHECK_MSG(bad == 0, "%s level %u: %ld coordinates differ", t->name, j, bad);
            CHECK_MSG(badown == 0, "%s level %u: %ld vertices not owned exactly once", t->name, j,
                      badown);
            (void)nc;
            srs_free(ctx, C), srs_free(ctx, F), srs_free(ctx, G), srs_free(ctx, H);
        }
        srs_bfly_ws_free(ctx, ws);
        srs_basemesh_free(ctx, &m);
    }
    CHECK(fast_checked > 10000);
    free(t);
    srs_ctx_free(ctx);
}

typedef struct {
    const srs_basemesh *m;
    unsigned j;
    const double *C;
    double *F;
} sub_job;

static int sub_range(srs_ctx *ctx, void *arg, uint64_t f0, uint64_t f1)
{
    const sub_job *jb = arg;
    return srs_butterfly_subdivide(ctx, jb->m, jb->j, &SRS_BFLY_CLASSICAL, jb->C, jb->F,
                                   (uint32_t)f0, (uint32_t)f1);
}

/* Two threads on disjoint face ranges of one output array give the
 * single-threaded result bitwise; prints the single-thread throughput. */
static void test_threads_and_speed(void)
{
    tmesh *t = malloc(sizeof *t);
    mesh_by_index(2, t);
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(build(ctx, t, &m) == 0);
    const unsigned j = 8;
    uint64_t nc = srs_level_vertex_count(&m, j - 1), nf = srs_level_vertex_count(&m, j);
    double *C = random_level(ctx, &m, j - 1), *F = nan_array(ctx, nf), *G = nan_array(ctx, nf);
    struct timespec t0, t1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
    CHECK(srs_butterfly_subdivide(ctx, &m, j, &SRS_BFLY_CLASSICAL, C, F, 0, m.nf) == SRS_OK);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
    double dt = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    printf("  icosahedron level %u: %llu odd vertices, %.1f M/s (CPU time, one thread)\n", j,
           (unsigned long long)(nf - nc), (double)(nf - nc) / dt * 1e-6);
    sub_job a = {&m, j, C, G};
    CHECK(srs_pool_run(ctx, 2, m.nf, 1, sub_range, &a) == SRS_OK);
    CHECK(memcmp(F, G, (size_t)nf * 3 * sizeof *F) == 0);
    srs_free(ctx, C), srs_free(ctx, F), srs_free(ctx, G);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
    free(t);
}

static void test_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    mesh_by_index(1, t);
    srs_basemesh m;
    CHECK(build(ctx, t, &m) == 0);
    double C[18], F[3 * 64];
    memcpy(C, t->pos, sizeof C);
    CHECK(srs_butterfly_subdivide(ctx, &m, 0, &SRS_BFLY_CLASSICAL, C, F, 0, m.nf) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "level 0") != NULL);
    CHECK(srs_butterfly_subdivide(ctx, &m, 1, &SRS_BFLY_CLASSICAL, C, F, 0, m.nf + 1) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "face range") != NULL);
    CHECK(srs_butterfly_subdivide(ctx, &m, 1, &SRS_BFLY_CLASSICAL, C, F, 3, 2) == SRS_E_ARG);
    CHECK(srs_butterfly_subdivide(ctx, &m, 1, &SRS_BFLY_CLASSICAL, C, F, 2, 2) == SRS_OK);
    srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &m);
    srs_stencil st;
    srs_gp even = {0, 2, 0, 0}, odd = {0, 1, 1, 0}, bad = {0, 1, 1, 1};
    CHECK(srs_butterfly_stencil(&m, 1, even, ws, &st) == SRS_E_ARG);
    CHECK(srs_butterfly_stencil(&m, 1, bad, ws, &st) == SRS_E_ARG);
    CHECK(srs_butterfly_stencil(&m, 0, odd, ws, &st) == SRS_E_ARG);
    CHECK(srs_butterfly_stencil(&m, 1, odd, ws, &st) == SRS_OK);
    srs_gp far = {m.nf, 1, 1, 0};
    CHECK(srs_butterfly_stencil(&m, 1, far, ws, &st) == SRS_E_ARG);
    srs_bfly_ws_free(ctx, ws);
    srs_basemesh_free(ctx, &m);
    free(t);
    srs_ctx_free(ctx);
}

/* ---- OpenMesh oracle --------------------------------------------------- */

static int write_off(const char *path, const tmesh *t)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fprintf(f, "OFF\n%u %u 0\n", t->nv, t->nf);
    for (uint32_t i = 0; i < t->nv; i++)
        fprintf(f, "%.17g %.17g %.17g\n", t->pos[3 * i], t->pos[3 * i + 1], t->pos[3 * i + 2]);
    for (uint32_t i = 0; i < t->nf; i++)
        fprintf(f, "3 %u %u %u\n", t->fv[3 * i], t->fv[3 * i + 1], t->fv[3 * i + 2]);
    return fclose(f);
}

/* reads the vertex positions of an OFF file; NULL on failure */
static double *read_off_vertices(const char *path, uint64_t *nv)
{
    FILE *f = fopen(path, "r");
    char magic[8];
    unsigned long v, fc, e;
    if (!f) return NULL;
    if (fscanf(f, "%7s %lu %lu %lu", magic, &v, &fc, &e) != 4 || strcmp(magic, "OFF")) {
        fclose(f);
        return NULL;
    }
    double *x = malloc(v * 3 * sizeof *x);
    for (unsigned long i = 0; i < 3 * v; i++)
        if (fscanf(f, "%lf", &x[i]) != 1) { free(x); fclose(f); return NULL; }
    fclose(f);
    *nv = v;
    return x;
}

static int cmp_x(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Is every vertex of ours within tol of a distinct OpenMesh vertex?
 * Returns the number of unmatched vertices (0 = bijection). */
static long match_positions(const double *ours, const double *om, uint64_t nv, double tol,
                            double *worst)
{
    /* rows (x, y, z, index) sorted by x, window search */
    double *s = malloc(nv * 4 * sizeof *s);
    char *used = calloc(nv, 1);
    for (uint64_t i = 0; i < nv; i++) {
        memcpy(s + 4 * i, om + 3 * i, 3 * sizeof *s);
        s[4 * i + 3] = (double)i;
    }
    qsort(s, nv, 4 * sizeof *s, cmp_x);
    long miss = 0;
    *worst = 0;
    for (uint64_t i = 0; i < nv; i++) {
        const double *p = ours + 3 * i;
        uint64_t lo = 0, hi = nv;
        while (lo < hi) {
            uint64_t mid = (lo + hi) / 2;
            if (s[4 * mid] < p[0] - tol) lo = mid + 1;
            else hi = mid;
        }
        long best = -1;
        double bd = tol;
        for (uint64_t k = lo; k < nv && s[4 * k] <= p[0] + tol; k++) {
            double d = fmax(fabs(s[4 * k] - p[0]), fmax(fabs(s[4 * k + 1] - p[1]),
                                                         fabs(s[4 * k + 2] - p[2])));
            if (d <= bd && !used[(uint64_t)s[4 * k + 3]]) { bd = d; best = (long)k; }
        }
        if (best < 0) { miss++; continue; }
        used[(uint64_t)s[4 * best + 3]] = 1;
        if (bd > *worst) *worst = bd;
    }
    free(s);
    free(used);
    return miss;
}

static void test_openmesh_oracle(void)
{
    char oracle[1024];
    const char *slash = g_argv0 ? strrchr(g_argv0, '/') : NULL;
    if (!slash) SKIP("cannot locate the test binary's directory");
    snprintf(oracle, sizeof oracle, "%.*s/oracle_openmesh", (int)(slash - g_argv0), g_argv0);
    if (access(oracle, X_OK) != 0) SKIP("%s not built (make oracles)", oracle);
    char dir[] = "/tmp/srs_bfly_XXXXXX";
    if (!mkdtemp(dir)) SKIP("no temporary directory");
    char in[1100], out[1100], cmd[3400];
    snprintf(in, sizeof in, "%s/base.off", dir);
    snprintf(out, sizeof out, "%s/om.off", dir);

    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh *t = malloc(sizeof *t);
    int compared = 0;
    const unsigned N = 3;
    for (int mi = 0; mesh_by_index(mi, t); mi++) {
        srs_basemesh m;
        if (build(ctx, t, &m)) { CHECK(0); continue; }
        CHECK(write_off(in, t) == 0);
        snprintf(cmd, sizeof cmd, "'%s' '%s' %u '%s'", oracle, in, N, out);
        CHECK_MSG(system(cmd) == 0, "%s", cmd);
        /* ours: N levels of subdivision */
        double *L = srs_malloc(ctx, (size_t)m.nv * 3 * sizeof *L);
        memcpy(L, t->pos, (size_t)m.nv * 3 * sizeof *L);
        double scale = 0;
        for (uint32_t i = 0; i < 3 * m.nv; i++) scale = fmax(scale, fabs(L[i]));
        for (unsigned j = 1; j <= N; j++) {
            double *F = nan_array(ctx, srs_level_vertex_count(&m, j));
            CHECK(srs_butterfly_subdivide(ctx, &m, j, &SRS_BFLY_CLASSICAL, L, F, 0, m.nf) == 0);
            srs_free(ctx, L);
            L = F;
        }
        uint64_t nom = 0, nours = srs_level_vertex_count(&m, N);
        double *om = read_off_vertices(out, &nom);
        CHECK_MSG(om && nom == nours, "%s: OpenMesh has %llu vertices, we %llu", t->name,
                  (unsigned long long)nom, (unsigned long long)nours);
        if (om && nom == nours) {
            double worst;
            /* base vertices keep their index in OpenMesh */
            for (uint32_t i = 0; i < 3 * m.nv; i++) CHECK(om[i] == L[i]);
            long miss = match_positions(L, om, nours, 1e-12 * scale, &worst);
            CHECK_MSG(miss == 0, "%s: %ld of %llu vertices differ from OpenMesh by > 1e-12",
                      t->name, miss, (unsigned long long)nours);
            printf("  %-12s %6llu vertices, max |ours - OpenMesh| = %.2g\n", t->name,
                   (unsigned long long)nours, worst);
            compared++;
        }
        free(om);
        srs_free(ctx, L);
        srs_basemesh_free(ctx, &m);
    }
    CHECK(compared >= 10);
    remove(in);
    remove(out);
    rmdir(dir);
    free(t);
    srs_ctx_free(ctx);
}

int main(int argc, char **argv)
{
    (void)argc;
    g_argv0 = argv[0];
    RUN(test_krule_formulas);
    RUN(test_stencil_structure);
    RUN(test_parent_edge_midpoint);
    RUN(test_affine_invariance);
    RUN(test_linear_reproduction);
    RUN(test_fast_equals_generic);
    RUN(test_merge_in_place);
    RUN(test_row_paths);
    RUN(test_threads_and_speed);
    RUN(test_errors);
    RUN(test_openmesh_oracle);
    return test_summary();
}
