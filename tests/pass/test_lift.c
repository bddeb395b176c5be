/* test_lift.c -- one level of the lifted Butterfly transform (src/pass/lift.c). */
#include "testutil.h"
#include "util.h"
#include "topo_meshes.h"

#include "stencil/frame.h"
#include "pass/lift.h"
#include "mesh/patchorder.h"
#include "core/store.h"

#include <stdint.h>
#include <unistd.h>

/* ---- meshes and positions ----------------------------------------------- */

typedef struct {
    const char *name;
    srs_basemesh m;
} mesh;

static int mk(srs_ctx *ctx, const char *name, mesh *out)
{
    static uint32_t fv[3 * TM_MAX_F];
    uint32_t nv, nf = tm_named(name, fv, &nv);
    out->name = name;
    return srs_basemesh_build(ctx, nv, nf, fv, NULL, &out->m);
}

static uint64_t rng_state = 1;
static double urand(void) { return (double)(tu_rand(&rng_state) >> 11) / 9007199254740992.0 * 2.0 - 1.0; }

static double *rand_level(const srs_basemesh *m, unsigned l)
{
    uint64_t n = srs_level_vertex_count(m, l);
    double *x = malloc(n * 24);
    for (uint64_t i = 0; i < 3 * n; i++) x[i] = urand();
    return x;
}

static double max_abs_diff(const double *a, const double *b, uint64_t n3)
{
    double mx = 0;
    for (uint64_t i = 0; i < n3; i++)
        if (fabs(a[i] - b[i]) > mx || a[i] != a[i] || b[i] != b[i]) mx = fabs(a[i] - b[i]);
    return mx;
}

/* flat level-j id of every record of level j, in file order */
static uint64_t *file_ids(const srs_basemesh *m, unsigned j)
{
    uint64_t cnt = srs_level_new_count(m, j), k = 0;
    uint64_t *ids = malloc(cnt * sizeof *ids);
    srs_gp *gp = malloc(cnt * sizeof *gp);
    for (uint32_t f = 0; f < m->nf; f++) {
        uint64_t c = srs_patch_level_points(m, j, f, gp + k);
        for (uint64_t i = 0; i < c; i++) ids[k + i] = srs_gp_id(m, j, gp[k + i]);
        k += c;
    }
    free(gp);
    return ids;
}

typedef struct {
    double *fine, *coarse, *coef, *pt, *pn;
} bufs;

static void bufs_alloc(const srs_basemesh *m, unsigned j, bufs *b)
{
    uint64_t vf = srs_level_vertex_count(m, j), vc = srs_level_vertex_count(m, j - 1);
    b->fine = calloc(vf, 24);
    b->coarse = calloc(vc, 24);
    b->coef = calloc(srs_level_new_count(m, j), 24);
    b->pt = calloc(vf, 24);
    b->pn = calloc(vf, 24);
}

static void bufs_free(bufs *b)
{
    free(b->fine), free(b->coarse), free(b->coef), free(b->pt), free(b->pn);
}

static srs_lift_bufs lb(const bufs *b)
{
    srs_lift_bufs r = {.fine = b->fine, .coarse = b->coarse, .coef = b->coef, .pt = b->pt, .pn = b->pn};
    return r;
}

/* forward of level j from flat M^j in b->fine (split first, as the transform does) */
static int fwd(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p, bufs *b,
               srs_lift_stats *st)
{
    int rc = srs_lift_split(ctx, m, j, b->fine, b->coarse, b->coef);
    srs_lift_bufs fb = lb(b);
    return rc ? rc : srs_lift_forward(ctx, m, j, p, &fb, st);
}

/* The next mesh of names, from *mi on, that builds, in *me (*mi is its
 * index); one that does not build is a failed check. 0 after the last. */
static int next_mesh(srs_ctx *ctx, const char *const *names, int *mi, mesh *me)
{
    for (; names[*mi]; ++*mi) {
        if (!mk(ctx, names[*mi], me)) return 1;
        CHECK_MSG(0, "%s: %s", names[*mi], srs_ctx_message(ctx));
    }
    return 0;
}

static const char *all_meshes[] = {"tetra", "octa", "icosa", "torus", "genus2", "disk2", "fan7",
                                   "strip", "cylinder", "bipyr3", "bipyr5", "bipyr7", "bipyr8",
                                   "bipyr9", "bipyr10", "bipyr11", "bipyr12", NULL};

/* ---- tests --------------------------------------------------------------- */

static void test_params_pack(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_lift_params p = srs_lift_classical(), q;
    double a[SRS_LIFT_NPARAMS];
    CHECK(p.gamma == 0.75 && p.alpha_n.a == 0.5 && p.alpha_t.c == -0.0625);
    CHECK(srs_lift_plain(&p));
    srs_lift_params_pack(&p, a);
    CHECK(srs_lift_params_unpack(ctx, 1, a, SRS_LIFT_NPARAMS, &q) == SRS_OK);
    CHECK(p.scheme == q.scheme && p.gamma == q.gamma && p.alpha_n.a == q.alpha_n.a &&
          p.alpha_n.b == q.alpha_n.b && p.alpha_n.c == q.alpha_n.c && p.alpha_t.a == q.alpha_t.a &&
          p.alpha_t.b == q.alpha_t.b && p.alpha_t.c == q.alpha_t.c);
    p.scheme = SRS_SCHEME_OPTIMIZED;
    p.alpha_t.b = 0.2;
    CHECK(!srs_lift_plain(&p));
    srs_lift_params_pack(&p, a);
    CHECK(srs_lift_params_unpack(ctx, 2, a, SRS_LIFT_NPARAMS, &q) == SRS_OK && q.alpha_t.b == 0.2);
    CHECK(srs_lift_params_unpack(ctx, 3, a, 5, &q) == SRS_E_FORMAT);
    a[0] = 7;
    CHECK(srs_lift_params_unpack(ctx, 4, a, SRS_LIFT_NPARAMS, &q) == SRS_E_FORMAT);
    CHECK(strstr(srs_ctx_message(ctx), "level 4") != NULL);
    a[0] = SRS_SCHEME_CLASSICAL; /* classical id with other weights: inconsistent */
    CHECK(srs_lift_params_unpack(ctx, 5, a, SRS_LIFT_NPARAMS, &q) == SRS_E_FORMAT);
    a[0] = SRS_SCHEME_OPTIMIZED;
    a[7] = NAN;
    CHECK(srs_lift_params_unpack(ctx, 6, a, SRS_LIFT_NPARAMS, &q) == SRS_E_FORMAT);
    srs_ctx_free(ctx);
}

/* The arithmetic parent edge inside patches equals butterfly.h's stencil. */
static void test_parent_edge(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mesh me;
    for (int mi = 0; next_mesh(ctx, all_meshes, &mi, &me); mi++) {
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &me.m);
        for (unsigned j = 1; j <= 4; j++) {
            uint64_t cnt = srs_level_new_count(&me.m, j);
            srs_gp *gp = malloc(cnt * sizeof *gp);
            uint64_t k = 0, bad = 0;
            for (uint32_t f = 0; f < me.m.nf; f++) k += srs_patch_level_points(&me.m, j, f, gp + k);
            CHECK(k == cnt);
            for (uint64_t i = 0; i < k; i++) {
                uint64_t pe[4];
                srs_stencil st;
                int r1 = srs_butterfly_parent_edge(&me.m, j, gp[i], ws, pe);
                int r2 = srs_butterfly_stencil(&me.m, j, gp[i], ws, &st);
                if (r1 || r2 || pe[0] != st.a0 || pe[1] != st.a1 || pe[2] != st.b0 || pe[3] != st.b1)
                    bad++;
            }
            CHECK_MSG(bad == 0, "%s level %u: %llu of %llu parent edges differ", me.name, j,
                      (unsigned long long)bad, (unsigned long long)k);
            free(gp);
        }
        srs_bfly_ws_free(ctx, ws);
        srs_basemesh_free(ctx, &me.m);
    }
    srs_ctx_free(ctx);
}

/* Forward then inverse reproduces random positions, any mesh and valence. */
static void roundtrip(const srs_lift_params *p, double tol)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mesh me;
    for (int mi = 0; next_mesh(ctx, all_meshes, &mi, &me); mi++) {
        for (unsigned j = 1; j <= 4; j++) {
            bufs b, c;
            bufs_alloc(&me.m, j, &b);
            bufs_alloc(&me.m, j, &c);
            uint64_t vf = srs_level_vertex_count(&me.m, j), vc = srs_level_vertex_count(&me.m, j - 1);
            double *x = rand_level(&me.m, j);
            memcpy(b.fine, x, vf * 24);
            srs_lift_bufs ib = lb(&c);
            int rc = fwd(ctx, &me.m, j, p, &b, NULL);
            CHECK_MSG(rc == SRS_OK, "%s: %s", me.name, srs_ctx_message(ctx));
            memcpy(c.coarse, b.coarse, vc * 24);
            memcpy(c.coef, b.coef, srs_level_new_count(&me.m, j) * 24);
            rc = srs_lift_inverse(ctx, &me.m, j, p, &ib, NULL);
            CHECK_MSG(rc == SRS_OK, "%s: %s", me.name, srs_ctx_message(ctx));
            double err = max_abs_diff(c.fine, x, 3 * vf);
            /* positions in [-1, 1]^3: the bounding-box diagonal is about 3.5 */
            CHECK_MSG(err <= tol * 3.4, "%s level %u: error %g", me.name, j, err);
            uint64_t *ids = file_ids(&me.m, j);
            double derr = 0;
            for (uint64_t i = 0; i < srs_level_new_count(&me.m, j); i++)
                for (int k = 0; k < 3; k++) {
                    double e = fabs(c.coef[3 * i + k] - b.fine[3 * ids[i] + k]);
                    if (e > derr || e != e) derr = e;
                }
            CHECK_MSG(derr <= 1e-13, "%s level %u: detail error %g", me.name, j, derr);
            free(ids);
            free(x);
            bufs_free(&b);
            bufs_free(&c);
        }
        srs_basemesh_free(ctx, &me.m);
    }
    srs_ctx_free(ctx);
}

static void test_roundtrip_classical(void)
{
    srs_lift_params p = srs_lift_classical();
    roundtrip(&p, 1e-13);
}

/* the three-step scheme with alpha_t != alpha_n is exactly invertible too */
static void test_roundtrip_optimized(void)
{
    srs_lift_params p = srs_lift_classical();
    p.scheme = SRS_SCHEME_OPTIMIZED;
    p.alpha_n = (srs_bfly_weights){0.5, 0.1, -0.05};
    p.alpha_t = (srs_bfly_weights){0.49, 0.15, -0.07};
    p.gamma = 0.6;
    roundtrip(&p, 1e-13);
}

/* Coefficients are d in an orthonormal frame: |c| = |d| when D = 0; with a
 * correction, c3 is unchanged (n.d) and c1, c2 are those of d - D. */
static void test_frame_coefficients(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *names[] = {"icosa", "disk2", "bipyr9", NULL};
    mesh me;
    for (int mi = 0; next_mesh(ctx, names, &mi, &me); mi++) {
        unsigned j = 3;
        bufs b, c;
        bufs_alloc(&me.m, j, &b);
        bufs_alloc(&me.m, j, &c);
        uint64_t vf = srs_level_vertex_count(&me.m, j), cnt = srs_level_new_count(&me.m, j);
        double *x = rand_level(&me.m, j);
        memcpy(b.fine, x, vf * 24);
        memcpy(c.fine, x, vf * 24);
        srs_lift_params p = srs_lift_classical(), q = p;
        q.scheme = SRS_SCHEME_OPTIMIZED;
        q.alpha_t = (srs_bfly_weights){0.45, 0.2, -0.075};
        CHECK(fwd(ctx, &me.m, j, &p, &b, NULL) == SRS_OK);
        CHECK(fwd(ctx, &me.m, j, &q, &c, NULL) == SRS_OK);
        uint64_t *ids = file_ids(&me.m, j);
        double e1 = 0;
        uint64_t same_t = 0;
        for (uint64_t i = 0; i < cnt; i++) {
            const double *d = b.fine + 3 * ids[i], *cp = b.coef + 3 * i, *cq = c.coef + 3 * i;
            double nd = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            double nc = sqrt(cp[0] * cp[0] + cp[1] * cp[1] + cp[2] * cp[2]);
            if (fabs(nd - nc) > e1) e1 = fabs(nd - nc);
            CHECK(cq[2] == cp[2]); /* normal component ignores alpha_t */
            same_t += cq[0] == cp[0] && cq[1] == cp[1];
        }
        CHECK_MSG(e1 < 1e-14, "%s: |c| - |d| = %g", me.name, e1);
        /* the correction changes the tangential part of the optimizable ones */
        CHECK_MSG(same_t < cnt, "%s: alpha_t had no effect", me.name);
        CHECK(memcmp(b.coarse, c.coarse, srs_level_vertex_count(&me.m, j - 1) * 24) == 0);
        /* reference for the corrected run: frames of M^{j-1} on the parent
         * edge, D = P_at(E') - P_an(E') with E' = M^{j-1} / 2 */
        uint64_t vc = srs_level_vertex_count(&me.m, j - 1);
        double *ep = malloc(vc * 24), *pt = malloc(vf * 24), *pn = malloc(vf * 24);
        for (uint64_t i = 0; i < 3 * vc; i++) ep[i] = c.coarse[i] / 2;
        CHECK(srs_butterfly_subdivide(ctx, &me.m, j, &q.alpha_t, ep, pt, 0, me.m.nf) == SRS_OK);
        CHECK(srs_butterfly_subdivide(ctx, &me.m, j, &q.alpha_n, ep, pn, 0, me.m.nf) == SRS_OK);
        srs_gp *gp = malloc(cnt * sizeof *gp);
        uint64_t k = 0;
        for (uint32_t f = 0; f < me.m.nf; f++) k += srs_patch_level_points(&me.m, j, f, gp + k);
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &me.m);
        double e2 = 0;
        for (uint64_t i = 0; i < cnt; i++) {
            uint64_t pe[4];
            CHECK(srs_butterfly_parent_edge(&me.m, j, gp[i], ws, pe) == SRS_OK);
            srs_frame fr;
            srs_frame_compute(c.coarse + 3 * pe[0], c.coarse + 3 * pe[1], c.coarse + 3 * pe[2],
                              pe[3] == UINT64_MAX ? NULL : c.coarse + 3 * pe[3], &fr);
            const double *d = c.fine + 3 * ids[i];
            double t[3];
            for (int a = 0; a < 3; a++) t[a] = d[a] - (pt[3 * ids[i] + a] - pn[3 * ids[i] + a]);
            double want[3] = {fr.t1[0] * t[0] + fr.t1[1] * t[1] + fr.t1[2] * t[2],
                              fr.t2[0] * t[0] + fr.t2[1] * t[1] + fr.t2[2] * t[2],
                              fr.n[0] * d[0] + fr.n[1] * d[1] + fr.n[2] * d[2]};
            for (int a = 0; a < 3; a++)
                if (fabs(want[a] - c.coef[3 * i + a]) > e2) e2 = fabs(want[a] - c.coef[3 * i + a]);
        }
        CHECK_MSG(e2 < 1e-13, "%s: corrected coefficients off by %g", me.name, e2);
        srs_bfly_ws_free(ctx, ws);
        free(gp), free(ep), free(pt), free(pn);
        free(ids);
        free(x);
        bufs_free(&b);
        bufs_free(&c);
        srs_basemesh_free(ctx, &me.m);
    }
    srs_ctx_free(ctx);
}

/* The update is the gather of DESIGN §3.2: every even vertex k gets
 * (gamma/K_k) * sum of d over its K_k neighbours in M^j (reference: srs_ring). */
static void test_update_gather(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mesh me;
    for (int mi = 0; next_mesh(ctx, all_meshes, &mi, &me); mi++) {
        unsigned j = 3;
        uint64_t vc = srs_level_vertex_count(&me.m, j - 1);
        double *d = rand_level(&me.m, j), *e = rand_level(&me.m, j - 1);
        double *out = malloc(vc * 24);
        memcpy(out, e, vc * 24);
        CHECK(srs_lift_update(ctx, &me.m, j, 0.75, 0, d, out) == SRS_OK);
        srs_vref ring[64];
        double err = 0;
        for (uint64_t k = 0; k < vc; k++) {
            srs_gp g = srs_gp_of_id(&me.m, j - 1, k);
            g.u *= 2, g.v *= 2, g.w *= 2;
            int bnd, K = srs_ring(&me.m, j, g, UINT64_MAX, ring, 64, &bnd);
            CHECK(K >= 2);
            for (int c = 0; c < 3; c++) {
                double s = 0;
                for (int i = 0; i < K; i++) s += d[3 * ring[i].id + c];
                double want = 2 * (e[3 * k + c] + 0.75 / K * s);
                if (fabs(want - out[3 * k + c]) > err) err = fabs(want - out[3 * k + c]);
            }
        }
        CHECK_MSG(err < 1e-14, "%s: gather error %g", me.name, err);
        /* and the inverse form undoes it */
        CHECK(srs_lift_update(ctx, &me.m, j, 0.75, 1, d, out) == SRS_OK);
        CHECK(max_abs_diff(out, e, 3 * vc) < 1e-15);
        free(d), free(e), free(out);
        srs_basemesh_free(ctx, &me.m);
    }
    srs_ctx_free(ctx);
}

/* On an all-regular closed mesh gamma = 3/4 preserves the mean exactly:
 * mean(M^{j-1} / 2) = mean(M^j) for any positions (DESIGN §3.4). */
static void test_mean_torus(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mesh me;
    CHECK(mk(ctx, "torus", &me) == SRS_OK);
    for (unsigned j = 1; j <= 4; j++) {
        bufs b;
        bufs_alloc(&me.m, j, &b);
        uint64_t vf = srs_level_vertex_count(&me.m, j), vc = srs_level_vertex_count(&me.m, j - 1);
        double *x = rand_level(&me.m, j);
        memcpy(b.fine, x, vf * 24);
        srs_lift_params p = srs_lift_classical();
        CHECK(fwd(ctx, &me.m, j, &p, &b, NULL) == SRS_OK);
        for (int c = 0; c < 3; c++) {
            double sf = 0, sc = 0;
            for (uint64_t i = 0; i < vf; i++) sf += x[3 * i + c];
            for (uint64_t i = 0; i < vc; i++) sc += b.coarse[3 * i + c] / 2;
            CHECK_NEAR(sc / vc, sf / vf, 1e-13);
        }
        free(x);
        bufs_free(&b);
    }
    /* an irregular mesh does not preserve it: the test can fail */
    mesh ic;
    CHECK(mk(ctx, "icosa", &ic) == SRS_OK);
    bufs b;
    bufs_alloc(&ic.m, 2, &b);
    double *x = rand_level(&ic.m, 2);
    uint64_t vf = srs_level_vertex_count(&ic.m, 2), vc = srs_level_vertex_count(&ic.m, 1);
    memcpy(b.fine, x, vf * 24);
    srs_lift_params p = srs_lift_classical();
    CHECK(fwd(ctx, &ic.m, 2, &p, &b, NULL) == SRS_OK);
    double sf = 0, sc = 0;
    for (uint64_t i = 0; i < vf; i++) sf += x[3 * i];
    for (uint64_t i = 0; i < vc; i++) sc += b.coarse[3 * i] / 2;
    CHECK(fabs(sc / vc - sf / vf) > 1e-6);
    free(x);
    bufs_free(&b);
    srs_basemesh_free(ctx, &ic.m);
    srs_basemesh_free(ctx, &me.m);
    srs_ctx_free(ctx);
}

/* A butterfly-subdivided level has zero detail and M^{j-1} = 2 E exactly. */
static void test_subdivided_zero(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mesh me;
    for (int mi = 0; next_mesh(ctx, all_meshes, &mi, &me); mi++) {
        for (unsigned j = 1; j <= 3; j++) {
            bufs b;
            bufs_alloc(&me.m, j, &b);
            uint64_t vc = srs_level_vertex_count(&me.m, j - 1);
            double *e = rand_level(&me.m, j - 1);
            srs_bfly_weights w = SRS_BFLY_CLASSICAL;
            CHECK(srs_butterfly_subdivide(ctx, &me.m, j, &w, e, b.fine, 0, me.m.nf) == SRS_OK);
            srs_lift_params p = srs_lift_classical();
            CHECK(fwd(ctx, &me.m, j, &p, &b, NULL) == SRS_OK);
            uint64_t cnt = srs_level_new_count(&me.m, j), nz = 0;
            for (uint64_t i = 0; i < 3 * cnt; i++) nz += b.coef[i] != 0;
            CHECK_MSG(nz == 0, "%s level %u: %llu non-zero coefficients", me.name, j,
                      (unsigned long long)nz);
            uint64_t bad = 0;
            for (uint64_t i = 0; i < 3 * vc; i++) bad += b.coarse[i] != 2 * e[i];
            CHECK(bad == 0);
            free(e);
            bufs_free(&b);
        }
        srs_basemesh_free(ctx, &me.m);
    }
    srs_ctx_free(ctx);
}

/* Results do not depend on the thread count, bit for bit. */
static void test_threads_identical(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *names[] = {"icosa", "disk2", "genus2", "bipyr12", NULL};
    mesh me;
    for (int mi = 0; next_mesh(ctx, names, &mi, &me); mi++) {
        unsigned j = 4;
        uint64_t vf = srs_level_vertex_count(&me.m, j), vc = srs_level_vertex_count(&me.m, j - 1);
        uint64_t cnt = srs_level_new_count(&me.m, j);
        double *x = rand_level(&me.m, j);
        bufs ref = {0}; /* set at t == 1 */
        srs_lift_params p = srs_lift_classical();
        p.scheme = SRS_SCHEME_OPTIMIZED;
        p.alpha_t = (srs_bfly_weights){0.45, 0.2, -0.075};
        for (int t = 1; t <= 5; t++) {
            bufs b;
            bufs_alloc(&me.m, j, &b);
            memcpy(b.fine, x, vf * 24);
            srs_ctx_set_threads(ctx, t);
            srs_lift_bufs fb = lb(&b);
            srs_lift_stats st;
            CHECK(fwd(ctx, &me.m, j, &p, &b, &st) == SRS_OK);
            CHECK(st.odd == cnt);
            if (t == 1) { ref = b; continue; }
            CHECK_MSG(memcmp(b.coarse, ref.coarse, vc * 24) == 0, "%s T=%d coarse", me.name, t);
            CHECK_MSG(memcmp(b.coef, ref.coef, cnt * 24) == 0, "%s T=%d coef", me.name, t);
            /* inverse as well */
            memcpy(b.coarse, ref.coarse, vc * 24);
            memset(b.fine, 0, vf * 24);
            CHECK(srs_lift_inverse(ctx, &me.m, j, &p, &fb, NULL) == SRS_OK);
            if (t == 2) {
                bufs r1;
                bufs_alloc(&me.m, j, &r1);
                memcpy(r1.coarse, ref.coarse, vc * 24);
                memcpy(r1.coef, ref.coef, cnt * 24);
                srs_ctx_set_threads(ctx, 1);
                srs_lift_bufs rb = lb(&r1);
                CHECK(srs_lift_inverse(ctx, &me.m, j, &p, &rb, NULL) == SRS_OK);
                CHECK(memcmp(r1.fine, b.fine, vf * 24) == 0);
                bufs_free(&r1);
            }
            bufs_free(&b);
        }
        bufs_free(&ref);
        free(x);
        srs_ctx_set_threads(ctx, 1);
        srs_basemesh_free(ctx, &me.m);
    }
    srs_ctx_free(ctx);
}

/* Degenerate geometry: frames fall back (counted per level) and the
 * transform stays exactly invertible. */
static void test_degenerate_frames(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mesh me;
    CHECK(mk(ctx, "icosa", &me) == SRS_OK);
    unsigned j = 3;
    uint64_t vf = srs_level_vertex_count(&me.m, j), vc = srs_level_vertex_count(&me.m, j - 1);
    uint64_t cnt = srs_level_new_count(&me.m, j);
    srs_lift_params p = srs_lift_classical();
    /* every vertex at one point: every normal falls back */
    bufs b;
    bufs_alloc(&me.m, j, &b);
    for (uint64_t i = 0; i < vf; i++) b.fine[3 * i] = 1, b.fine[3 * i + 1] = 2, b.fine[3 * i + 2] = 3;
    srs_lift_stats st;
    CHECK(fwd(ctx, &me.m, j, &p, &b, &st) == SRS_OK);
    CHECK(st.odd == cnt && st.frame_fallback[0] == 0);
    CHECK(st.frame_fallback[1] + st.frame_fallback[2] + st.frame_fallback[3] == cnt);
    bufs_free(&b);
    /* random positions with every fourth vertex collapsed onto the origin */
    bufs_alloc(&me.m, j, &b);
    double *x = rand_level(&me.m, j);
    for (uint64_t i = 0; i < vf; i += 4) x[3 * i] = x[3 * i + 1] = x[3 * i + 2] = 0;
    memcpy(b.fine, x, vf * 24);
    CHECK(fwd(ctx, &me.m, j, &p, &b, &st) == SRS_OK);
    bufs c;
    bufs_alloc(&me.m, j, &c);
    memcpy(c.coarse, b.coarse, vc * 24);
    memcpy(c.coef, b.coef, cnt * 24);
    srs_lift_bufs ib = lb(&c);
    CHECK(srs_lift_inverse(ctx, &me.m, j, &p, &ib, NULL) == SRS_OK);
    CHECK(max_abs_diff(c.fine, x, 3 * vf) <= 1e-13);
    free(x);
    bufs_free(&b);
    bufs_free(&c);
    srs_basemesh_free(ctx, &me.m);
    srs_ctx_free(ctx);
}

static void test_store(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_store_pool pool;
    srs_store_pool_init(&pool, 1 << 20);
    srs_store a, b, c;
    CHECK(srs_store_alloc(ctx, &pool, 600000, &a) == SRS_OK && !srs_store_is_file(&a));
    CHECK(srs_store_alloc(ctx, &pool, 600000, &b) == SRS_OK && srs_store_is_file(&b)); /* over budget */
    CHECK(pool.ram_bytes == 600000 && pool.file_bytes == 600000 && pool.spills == 1);
    memset(a.data, 1, a.bytes);
    unsigned char *p = b.data;
    for (size_t i = 0; i < b.bytes; i++) p[i] = (unsigned char)(i * 7);
    srs_store_drop(&b, 0, b.bytes); /* pages leave RSS, contents stay */
    size_t bad = 0;
    for (size_t i = 0; i < b.bytes; i++) bad += p[i] != (unsigned char)(i * 7);
    CHECK(bad == 0);
    /* the temporary file is unlinked: no name in the directory refers to it */
    char link[64], target[512];
    snprintf(link, sizeof link, "/proc/self/fd/%d", b.fd);
    ssize_t n = readlink(link, target, sizeof target - 1);
    if (n > 0) {
        target[n] = 0;
        CHECK(strstr(target, "(deleted)") != NULL || strstr(target, "#") != NULL);
    }
    srs_store_free(ctx, &a);
    CHECK(srs_store_alloc_xyz(ctx, &pool, 10, &c) == SRS_OK && !srs_store_is_file(&c));
    srs_store_free(ctx, &b);
    srs_store_free(ctx, &c);
    srs_store_free(ctx, &c); /* twice: no-op */
    CHECK(pool.ram_bytes == 0 && pool.file_bytes == 0);
    CHECK(srs_store_alloc_xyz(ctx, &pool, UINT64_MAX / 4, &c) == SRS_E_NOMEM && c.data == NULL);
    /* an unusable temporary directory is a clear error */
    setenv("TMPDIR", "/nonexistent/dir", 1);
    pool.force_file = 1;
    CHECK(srs_store_alloc(ctx, &pool, 100, &c) == SRS_E_IO);
    CHECK(strstr(srs_ctx_message(ctx), "/nonexistent/dir") != NULL);
    unsetenv("TMPDIR");
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_params_pack);
    RUN(test_store);
    RUN(test_parent_edge);
    RUN(test_update_gather);
    RUN(test_roundtrip_classical);
    RUN(test_roundtrip_optimized);
    RUN(test_frame_coefficients);
    RUN(test_mean_torus);
    RUN(test_subdivided_zero);
    RUN(test_threads_identical);
    RUN(test_degenerate_frames);
    return test_summary();
}
