/* test_optimize.c -- the optimized scheme (optimize.h): stencils, exact
 * inversion, L1 optimality, gamma and its fallback rules, determinism. */
#include "testutil.h"

#include "convert/import.h"
#include "convert/gen.h"
#include "fit/optimize.h"
#include "core/testing.h"
#include "mesh/patchorder.h"
#include "util.h"

#include <float.h>
#include <unistd.h>

/* ---- helpers --------------------------------------------------------------- */

static int gen_bytes(srs_ctx *ctx, const char *base, unsigned levels, int refine, tu_membuf *out)
{
    srs_gen_params p;
    tu_gen_displaced(&p, base, levels, refine, 11);
    return srs_gen_write(ctx, &p, tu_membuf_sink(out));
}

/* One level's arrays of lift.h, from flat M^j of a generator. */
typedef struct {
    srs_gen *g;
    const srs_basemesh *m;
    unsigned j;
    double *fine, *coarse, *coef, *pt, *pn;
    uint64_t nf, nc, no;
} lvl;

static int lvl_make(srs_ctx *ctx, const char *base, unsigned j, int refine, lvl *L)
{
    memset(L, 0, sizeof *L);
    srs_gen_params p;
    tu_gen_displaced(&p, base, j, refine, 11);
    int rc = srs_gen_create(ctx, &p, &L->g);
    if (rc) return rc;
    L->m = srs_gen_mesh(L->g);
    L->j = j;
    L->nf = srs_level_vertex_count(L->m, j);
    L->nc = srs_level_vertex_count(L->m, j - 1);
    L->no = srs_level_new_count(L->m, j);
    L->fine = calloc(3 * L->nf, 8);
    L->coarse = calloc(3 * L->nc, 8);
    L->coef = calloc(3 * L->no, 8);
    L->pt = calloc(3 * L->nf, 8);
    L->pn = calloc(3 * L->nf, 8);
    rc = srs_gen_level(L->g, j, L->fine);
    if (!rc) rc = srs_lift_split(ctx, L->m, j, L->fine, L->coarse, L->coef);
    return rc;
}

static void lvl_free(lvl *L)
{
    free(L->fine), free(L->coarse), free(L->coef), free(L->pt), free(L->pn);
    srs_gen_free(L->g);
    memset(L, 0, sizeof *L);
}

static srs_lift_bufs lvl_bufs(lvl *L)
{
    srs_lift_bufs b = {.fine = L->fine, .coarse = L->coarse, .coef = L->coef, .pt = L->pt, .pn = L->pn};
    return b;
}

/* srs_optimize_level of level L->j with the default options (the free fit). */
static int lvl_optimize(srs_ctx *ctx, lvl *L, srs_lift_params *p, srs_optimize_level_report *rep)
{
    srs_lift_bufs b = lvl_bufs(L);
    return srs_optimize_level(ctx, NULL, L->m, L->j, &b, NULL, p, rep, NULL);
}

static void mean_of(const double *x, uint64_t n, double scale, double out[3])
{
    long double s[3] = {0, 0, 0};
    for (uint64_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) s[c] += (long double)x[3 * i + c];
    for (int c = 0; c < 3; c++) out[c] = (double)(s[c] * scale / (long double)n);
}

/* mean of M^j (evens and odds) */
static void mean_fine(const lvl *L, double out[3])
{
    long double s[3] = {0, 0, 0};
    for (uint64_t i = 0; i < L->nc; i++)
        for (int c = 0; c < 3; c++) s[c] += L->coarse[3 * i + c];
    for (uint64_t i = 0; i < L->no; i++)
        for (int c = 0; c < 3; c++) s[c] += L->coef[3 * i + c];
    for (int c = 0; c < 3; c++) out[c] = (double)(s[c] / (long double)(L->nc + L->no));
}

/* A one-sided bump: the odd vertices with x > x0 move by delta along +z, so
 * their details share a sign and D is significant. */
static void bump(lvl *L, double x0, double delta)
{
    for (uint64_t i = 0; i < L->no; i++)
        if (L->coef[3 * i] > x0) L->coef[3 * i + 2] += delta;
}

static double bbox_diag_of(srs_ctx *ctx, const lvl *L)
{
    double lo[3], hi[3];
    if (srs_optimize_bbox(ctx, L->m, L->j, L->coarse, L->coef, lo, hi)) return NAN;
    return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* forward (optimized) + inverse of a .srm in memory; max error / diagonal */
static double roundtrip(srs_ctx *ctx, const tu_membuf *srm, srs_optimize_run *run, int *optimized)
{
    srs_file *fa = tu_open_membuf(ctx, srm);
    if (!fa) return INFINITY;
    tu_membuf w = {0}, back = {0};
    srs_transform_opts o = srs_transform_defaults();
    srs_scheme_select(ctx, SRS_SCHEME_OPTIMIZED, &o);
    if (run) o.level_fn = srs_optimize_forward_level, o.level_opaque = run;
    double err = INFINITY;
    int rc = srs_transform_forward(ctx, fa, tu_membuf_sink(&w), &o, NULL);
    srs_file *fw = rc ? NULL : tu_open_membuf(ctx, &w);
    *optimized = 0;
    if (fw) {
        for (unsigned j = 1; j <= srs_file_desc(fw)->levels; j++) {
            double p[SRS_LEVEL_PARAMS_MAX];
            unsigned n;
            srs_lift_params lp;
            if (!srs_file_level_params(fw, j, p, &n) && !srs_lift_params_unpack(ctx, j, p, n, &lp) &&
                lp.scheme == SRS_SCHEME_OPTIMIZED &&
                (lp.alpha_n.b != 0.125 || lp.alpha_t.b != 0.125 || lp.gamma != 0.75))
                (*optimized)++;
        }
        rc = srs_transform_inverse(ctx, fw, tu_membuf_sink(&back), NULL, NULL);
    }
    srs_file *fb = fw && !rc ? tu_open_membuf(ctx, &back) : NULL;
    if (fb) {
        uint64_t na, nb;
        double *xa = tu_read_all_records(fa, &na), *xb = tu_read_all_records(fb, &nb);
        if (xa && xb && na == nb) {
            double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
            err = 0;
            for (uint64_t i = 0; i < na; i++)
                for (int c = 0; c < 3; c++) {
                    double e = fabs(xa[3 * i + c] - xb[3 * i + c]);
                    if (e > err || e != e) err = e;
                    lo[c] = fmin(lo[c], xa[3 * i + c]);
                    hi[c] = fmax(hi[c], xa[3 * i + c]);
                }
            err /= sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                        (hi[2] - lo[2]) * (hi[2] - lo[2]));
        }
        free(xa), free(xb);
    }
    srs_file_close(fa), srs_file_close(fw), srs_file_close(fb);
    tu_membuf_free(&w), tu_membuf_free(&back);
    return err;
}

/* ---- tests ----------------------------------------------------------------- */

/* the fits' stencils are butterfly.h's, inside patches and across them */
static void test_stencil_matches_butterfly(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"octahedron", "disk", "torus", "bipyramid:5", "tetrahedron", NULL};
    for (int i = 0; bases[i]; i++) {
        lvl L;
        CHECK(lvl_make(ctx, bases[i], 1, SRS_REFINE_LINEAR, &L) == SRS_OK);
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, L.m);
        uint64_t bad = 0, opt = 0, total = 0;
        for (unsigned j = 1; j <= 5; j++) {
            uint32_t n = 1u << j;
            for (uint32_t f = 0; f < L.m->nf; f++)
                for (uint32_t v = 0; v <= n; v++)
                    for (uint32_t w = 0; v + w <= n; w++) {
                        srs_gp gp = {f, n - v - w, v, w};
                        if ((gp.u | gp.v | gp.w) % 2 == 0) continue; /* even */
                        if (gp.u % 2 + gp.v % 2 + gp.w % 2 != 2) continue;
                        uint64_t pt[8];
                        srs_stencil st;
                        int o = srs_butterfly_optimizable(L.m, j, gp, ws, pt);
                        int rc = srs_butterfly_stencil(L.m, j, gp, ws, &st);
                        total++;
                        if (rc || o < 0 || o != st.optimizable) { bad++; continue; }
                        if (o) {
                            opt++;
                            bad += memcmp(pt, st.pt, sizeof pt) != 0;
                        }
                    }
        }
        CHECK_MSG(bad == 0, "%s: %llu of %llu stencils differ", bases[i], (unsigned long long)bad,
                  (unsigned long long)total);
        CHECK(opt > total / 2); /* the arithmetic path and its checks really ran */
        srs_bfly_ws_free(ctx, ws);
        lvl_free(&L);
    }
    srs_ctx_free(ctx);
}

/* forward (optimized) then inverse reproduces the input, closed and open,
 * valences 3..12, with weights that really differ from the classical ones */
static void test_roundtrip_generated(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"octahedron", "icosahedron", "torus", "disk", "tetrahedron",
                           "bipyramid:3", "bipyramid:5", "bipyramid:12", NULL};
    for (int i = 0; bases[i]; i++) {
        tu_membuf a = {0};
        unsigned N = strncmp(bases[i], "bipyramid", 9) ? 5 : 4;
        CHECK(gen_bytes(ctx, bases[i], N, SRS_REFINE_LINEAR, &a) == SRS_OK);
        int nopt = 0;
        double e = roundtrip(ctx, &a, NULL, &nopt);
        CHECK_MSG(e <= 1e-12, "%s: error %g of the diagonal (%s)", bases[i], e, srs_ctx_message(ctx));
        CHECK_MSG(nopt >= 2, "%s: only %d optimized levels", bases[i], nopt);
        tu_membuf_free(&a);
    }
    srs_ctx_free(ctx);
}

/* the real meshes of ../shared/data, through the importer */
static void test_roundtrip_shared_data(void)
{
    if (!test_data_dir()) SKIP("no ../shared/data");
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *files[] = {"bunny-octa6.off", "bunny-disk3.obj", NULL};
    int done = 0;
    for (int i = 0; files[i]; i++) {
        char path[512];
        test_data_path(path, sizeof path, files[i]);
        tu_membuf srm = {0};
        int rc = tu_import_file(ctx, path, &srm);
        if (rc == -1) continue;
        CHECK_MSG(rc == SRS_OK, "%s: %s", files[i], srs_ctx_message(ctx));
        if (!rc) {
            srs_optimize_run run;
            memset(&run, 0, sizeof run);
            int nopt = 0;
            double e = roundtrip(ctx, &srm, &run, &nopt);
            CHECK_MSG(e <= 1e-12, "%s: error %g of the diagonal", files[i], e);
            CHECK(nopt >= 1);
            printf("  %s: optimized round trip error %.3g of the diagonal, %d levels optimized\n",
                   files[i], e, nopt);
            done++;
        }
        tu_membuf_free(&srm);
    }
    if (!done) { srs_ctx_free(ctx); SKIP("no mesh of ../shared/data could be read"); }
    srs_ctx_free(ctx);
}

/* per level and filter, the fitted objective never exceeds the classical
 * one on the same rows, and every optimum is certified */
static void test_l1_not_worse(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"octahedron", "torus", "disk", "bipyramid:7", NULL};
    for (int i = 0; bases[i]; i++) {
        tu_membuf a = {0};
        CHECK(gen_bytes(ctx, bases[i], 5, SRS_REFINE_LINEAR, &a) == SRS_OK);
        srs_optimize_run run;
        memset(&run, 0, sizeof run);
        int nopt;
        CHECK(roundtrip(ctx, &a, &run, &nopt) <= 1e-12);
        int strict = 0;
        for (unsigned j = 1; j <= 5; j++) {
            const srs_optimize_level_report *r = &run.level[j];
            const srs_lad2_result *f[2] = {&r->fit_n, &r->fit_t};
            for (int k = 0; k < 2; k++) {
                CHECK_MSG(f[k]->objective <= f[k]->objective_at_default, "%s level %u filter %d: %.17g > %.17g",
                          bases[i], j, k, f[k]->objective, f[k]->objective_at_default);
                CHECK_MSG(f[k]->certified, "%s level %u filter %d not certified", bases[i], j, k);
                strict += f[k]->objective < f[k]->objective_at_default;
            }
            /* the weights used keep 2a + 2b + 4c = 1 */
            CHECK(fabs(r->alpha_n.a * 2 + r->alpha_n.b * 2 + r->alpha_n.c * 4 - 1) < 1e-15);
            CHECK(fabs(r->alpha_t.a * 2 + r->alpha_t.b * 2 + r->alpha_t.c * 4 - 1) < 1e-15);
        }
        CHECK_MSG(strict >= 4, "%s: only %d fits improve on the classical filter", bases[i], strict);
        tu_membuf_free(&a);
    }
    srs_ctx_free(ctx);
}

/* the objectives the fits report are the L1 norms of the coefficients they
 * produce: tangential over the optimizable vertices, from lift.h's frames */
static void test_objective_is_coefficient_l1(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    lvl L;
    CHECK(lvl_make(ctx, "octahedron", 5, SRS_REFINE_LINEAR, &L) == SRS_OK);
    srs_lift_params p;
    srs_optimize_level_report rep;
    CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
    /* sum |c1| + |c2| over optimizable vertices, in file order */
    srs_bfly_ws *ws = srs_bfly_ws_create(ctx, L.m);
    double s = 0;
    uint64_t k = 0;
    for (uint32_t f = 0; f < L.m->nf; f++) {
        uint64_t cnt = srs_patch_level_count(L.m, 5, f);
        srs_gp *gp = malloc(cnt * sizeof *gp);
        srs_patch_level_points(L.m, 5, f, gp);
        for (uint64_t q = 0; q < cnt; q++, k++) {
            uint64_t pt[8];
            if (srs_butterfly_optimizable(L.m, 5, gp[q], ws, pt) == 1)
                s += fabs(L.coef[3 * k]) + fabs(L.coef[3 * k + 1]);
        }
        free(gp);
    }
    CHECK(rep.fit_t.objective > 0);
    CHECK_MSG(fabs(s - rep.fit_t.objective) <= 1e-9 * s, "%.17g vs %.17g", s, rep.fit_t.objective);
    srs_bfly_ws_free(ctx, ws);
    lvl_free(&L);
    srs_ctx_free(ctx);
}

/* forced classical weights and gamma = 3/4: the optimized code path gives the
 * classical coefficients and M^{j-1} bit for bit */
static void test_classical_reproduction(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"octahedron", "disk", "bipyramid:5", NULL};
    for (int i = 0; bases[i]; i++) {
        lvl A, B;
        CHECK(lvl_make(ctx, bases[i], 4, SRS_REFINE_LINEAR, &A) == SRS_OK);
        CHECK(lvl_make(ctx, bases[i], 4, SRS_REFINE_LINEAR, &B) == SRS_OK);
        srs_lift_bufs ba = lvl_bufs(&A), bb = lvl_bufs(&B);
        srs_lift_params cl = srs_lift_classical(), p;
        CHECK(srs_lift_forward(ctx, A.m, 4, &cl, &ba, NULL) == SRS_OK);
        srs_optimize_opts o = {1, 1, 1, SRS_BFLY_CLASSICAL, SRS_BFLY_CLASSICAL, 0.75};
        srs_optimize_level_report rep;
        CHECK(srs_optimize_level(ctx, NULL, B.m, 4, &bb, &o, &p, &rep, NULL) == SRS_OK);
        CHECK(memcmp(A.coef, B.coef, A.no * 24) == 0);
        CHECK(memcmp(A.coarse, B.coarse, A.nc * 24) == 0);
        CHECK(p.scheme == SRS_SCHEME_OPTIMIZED && srs_lift_plain(&p) && p.gamma == 0.75);
        CHECK(rep.gamma.reason == SRS_GAMMA_FIXED);
        /* and the check can fail: the free fit changes the coefficients */
        lvl C;
        CHECK(lvl_make(ctx, bases[i], 4, SRS_REFINE_LINEAR, &C) == SRS_OK);
        srs_lift_bufs bc = lvl_bufs(&C);
        CHECK(srs_optimize_level(ctx, NULL, C.m, 4, &bc, NULL, &p, &rep, NULL) == SRS_OK);
        CHECK(memcmp(A.coef, C.coef, A.no * 24) != 0);
        lvl_free(&A), lvl_free(&B), lvl_free(&C);
    }
    srs_ctx_free(ctx);
}

/* all-regular closed mesh: N = (3/4) D identically, so the raw gamma is 3/4 */
static void test_torus_gamma(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int bumped = 0; bumped < 2; bumped++) {
        lvl L;
        CHECK(lvl_make(ctx, "torus", 5, SRS_REFINE_LINEAR, &L) == SRS_OK);
        if (bumped) bump(&L, 0.2, 0.01);
        srs_lift_params p;
        srs_optimize_level_report rep;
        CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
        CHECK(rep.optimizable == rep.odd); /* really all-regular */
        CHECK_MSG(fabs(rep.gamma.raw - 0.75) <= 1e-12, "bump %d: raw gamma %.17g", bumped, rep.gamma.raw);
        printf("  torus%s: raw gamma %.17g, significance %.3g, %s\n", bumped ? " + bump" : "",
               rep.gamma.raw, rep.gamma.significance, srs_gamma_reason_name(rep.gamma.reason));
        lvl_free(&L);
    }
    srs_ctx_free(ctx);
}

/* significant D: the accepted gamma preserves the mean of E' (exactly on the
 * all-regular torus, in the direction of D on an irregular mesh) */
static void test_mean_preserved(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"torus", "octahedron", "icosahedron", NULL};
    for (int i = 0; bases[i]; i++) {
        lvl L;
        CHECK(lvl_make(ctx, bases[i], 5, SRS_REFINE_LINEAR, &L) == SRS_OK);
        bump(&L, 0.2, 0.004);
        double mf[3], me[3], diag = bbox_diag_of(ctx, &L);
        mean_fine(&L, mf);
        srs_lift_params p;
        srs_optimize_level_report rep;
        CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
        const srs_gamma_info *g = &rep.gamma;
        CHECK_MSG(g->reason == SRS_GAMMA_FITTED, "%s: reason %s, raw %g, significance %g", bases[i],
                  srs_gamma_reason_name(g->reason), g->raw, g->significance);
        CHECK(g->significance > 3 && g->gamma == g->raw);
        mean_of(L.coarse, L.nc, 0.5, me); /* E' = M^{j-1} / 2 */
        double dm[3] = {me[0] - mf[0], me[1] - mf[1], me[2] - mf[2]};
        double dn = sqrt(g->D[0] * g->D[0] + g->D[1] * g->D[1] + g->D[2] * g->D[2]);
        double along = (dm[0] * g->D[0] + dm[1] * g->D[1] + dm[2] * g->D[2]) / dn;
        CHECK_MSG(fabs(along) <= 1e-13 * diag, "%s: mean moved %g along D", bases[i], along);
        if (!strcmp(bases[i], "torus")) {
            double n2 = sqrt(dm[0] * dm[0] + dm[1] * dm[1] + dm[2] * dm[2]);
            CHECK_MSG(n2 <= 1e-13 * diag, "torus: mean moved %g", n2);
        } else {
            CHECK(fabs(g->gamma - 0.75) > 1e-6); /* the irregular mesh needs its own gamma */
        }
        printf("  %s + bump: gamma %.12g, significance %.3g, mean shift along D %.3g\n", bases[i],
               g->gamma, g->significance, along);
        lvl_free(&L);
    }
    srs_ctx_free(ctx);
}

/* each fallback rule, on constructed sums and on meshes */
static void test_gamma_rules(void)
{
    srs_gamma_info g;
    memset(&g, 0, sizeof g);
    g.v_coarse = 1000, g.h = 1;
    srs_optimize_gamma(&g); /* D = 0 */
    CHECK(g.reason == SRS_GAMMA_ZERO && g.gamma == 0.75 && isnan(g.raw));
    g.D[0] = 1e-160, g.N[0] = 1e300, g.sum_u2 = 0; /* D.D > 0, the ratio overflows */
    srs_optimize_gamma(&g);
    CHECK(g.reason == SRS_GAMMA_ZERO && g.gamma == 0.75);
    g.D[0] = 1e-9, g.N[0] = 0.75e-9, g.sum_u2 = 1e-30; /* |D| <= 1e-11 V h */
    srs_optimize_gamma(&g);
    CHECK(g.reason == SRS_GAMMA_ROUNDING && g.gamma == 0.75);
    g.D[0] = 1, g.N[0] = 0.5, g.sum_u2 = 0.2; /* |D| <= 3 sqrt(0.2) */
    srs_optimize_gamma(&g);
    CHECK(g.reason == SRS_GAMMA_NOISE && g.gamma == 0.75 && fabs(g.significance - 1 / sqrt(0.2)) < 1e-15);
    g.sum_u2 = 0.01, g.N[0] = 2; /* significant but 2 > 1.5 */
    srs_optimize_gamma(&g);
    CHECK(g.reason == SRS_GAMMA_RANGE && g.raw == 2 && g.gamma == 0.75);
    g.N[0] = -0.1;
    srs_optimize_gamma(&g);
    CHECK(g.reason == SRS_GAMMA_RANGE);
    g.N[0] = 0.6, g.N[1] = 5; /* N's part orthogonal to D does not count */
    srs_optimize_gamma(&g);
    CHECK(g.reason == SRS_GAMMA_FITTED && g.gamma == 0.6);

    srs_ctx *ctx = srs_ctx_create(NULL);
    /* (i) on a mesh: every position equal, so every d is exactly 0 */
    {
        lvl L;
        CHECK(lvl_make(ctx, "octahedron", 3, SRS_REFINE_LINEAR, &L) == SRS_OK);
        for (uint64_t i = 0; i < 3 * L.nc; i++) L.coarse[i] = 1.0;
        for (uint64_t i = 0; i < 3 * L.no; i++) L.coef[i] = 1.0;
        srs_lift_params p;
        srs_optimize_level_report rep;
        CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
        CHECK(rep.gamma.reason == SRS_GAMMA_ZERO && p.gamma == 0.75);
        CHECK(rep.fit_n.flat && p.alpha_n.b == 0.125 && p.alpha_t.c == -0.0625);
        lvl_free(&L);
    }
    /* butterfly subdivision: every d is exactly 0 again (i); then with
     * details at rounding level sharing a sign, (ii); the fits stay flat */
    for (int shift = 0; shift < 2; shift++) {
        lvl L;
        CHECK(lvl_make(ctx, "icosahedron", 5, SRS_REFINE_BUTTERFLY, &L) == SRS_OK);
        if (shift) bump(&L, -10, 4 * DBL_EPSILON);
        srs_lift_params p;
        srs_optimize_level_report rep;
        CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
        int want = shift ? SRS_GAMMA_ROUNDING : SRS_GAMMA_ZERO;
        CHECK_MSG(rep.gamma.reason == want, "shift %d: reason %s, significance %g", shift,
                  srs_gamma_reason_name(rep.gamma.reason), rep.gamma.significance);
        CHECK_MSG(rep.fit_n.flat && rep.fit_t.flat, "flat %d %d", rep.fit_n.flat, rep.fit_t.flat);
        srs_lift_params cl = srs_lift_classical();
        CHECK(memcmp(&p.alpha_n, &cl.alpha_n, sizeof cl.alpha_n) == 0);
        CHECK(memcmp(&p.alpha_t, &cl.alpha_t, sizeof cl.alpha_t) == 0);
        printf("  butterfly mesh%s: significance %.3g, reason %s\n", shift ? " + 4 eps" : "",
               rep.gamma.significance, srs_gamma_reason_name(rep.gamma.reason));
        lvl_free(&L);
    }
    /* (iii) a plain generated sphere: D is a sum of cancelling terms */
    {
        lvl L;
        CHECK(lvl_make(ctx, "octahedron", 5, SRS_REFINE_LINEAR, &L) == SRS_OK);
        srs_lift_params p;
        srs_optimize_level_report rep;
        CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
        CHECK_MSG(rep.gamma.reason == SRS_GAMMA_NOISE, "reason %s, significance %g",
                  srs_gamma_reason_name(rep.gamma.reason), rep.gamma.significance);
        lvl_free(&L);
    }
    /* (iv) on an open mesh the regular identity N = (3/4) D breaks at the
     * boundary (K = 4 there): boundary details +delta and slightly more
     * interior detail the other way give a significant D with N.D < 0 */
    {
        lvl L;
        CHECK(lvl_make(ctx, "disk", 6, SRS_REFINE_LINEAR, &L) == SRS_OK);
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, L.m);
        char *kind = calloc(L.no, 1); /* 1 boundary, 2 interior optimizable */
        uint64_t k = 0, nb = 0, ni = 0;
        for (uint32_t f = 0; f < L.m->nf; f++) {
            uint64_t cnt = srs_patch_level_count(L.m, 6, f);
            srs_gp *gp = malloc(cnt * sizeof *gp);
            srs_patch_level_points(L.m, 6, f, gp);
            for (uint64_t q = 0; q < cnt; q++, k++) {
                srs_stencil st;
                uint64_t pt[8];
                if (srs_butterfly_stencil(L.m, 6, gp[q], ws, &st)) continue;
                if (st.b1 == UINT64_MAX) kind[k] = 1, nb++;
                else if (srs_butterfly_optimizable(L.m, 6, gp[q], ws, pt) == 1) kind[k] = 2, ni++;
            }
            free(gp);
        }
        double delta = 0.02, X = delta * (double)nb;
        for (k = 0; k < L.no; k++)
            if (kind[k]) L.coef[3 * k + 2] += kind[k] == 1 ? delta : -1.1 * X / (double)ni;
        srs_lift_params p;
        srs_optimize_level_report rep;
        CHECK(lvl_optimize(ctx, &L, &p, &rep) == SRS_OK);
        CHECK_MSG(rep.gamma.reason == SRS_GAMMA_RANGE, "reason %s, raw %g, significance %g",
                  srs_gamma_reason_name(rep.gamma.reason), rep.gamma.raw, rep.gamma.significance);
        CHECK(p.gamma == 0.75);
        printf("  disk, boundary against interior: raw gamma %.4g, significance %.3g, %s\n",
               rep.gamma.raw, rep.gamma.significance, srs_gamma_reason_name(rep.gamma.reason));
        free(kind);
        srs_bfly_ws_free(ctx, ws);
        lvl_free(&L);
    }
    srs_ctx_free(ctx);
}

/* -T 1, 2, 3 and spilled working arrays: identical .srw bytes */
static void test_threads_identical(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, ref = {0};
    CHECK(gen_bytes(ctx, "bipyramid:7", 5, SRS_REFINE_LINEAR, &a) == SRS_OK);
    srs_file *f = tu_open_membuf(ctx, &a);
    srs_transform_opts o = srs_transform_defaults();
    CHECK(srs_scheme_select(ctx, SRS_SCHEME_OPTIMIZED, &o) == SRS_OK);
    CHECK(f && srs_transform_forward(ctx, f, tu_membuf_sink(&ref), &o, NULL) == SRS_OK);
    for (int t = 2; t <= 4; t++) {
        tu_membuf w = {0};
        srs_ctx_set_threads(ctx, t);
        srs_testing_set_force_spill(ctx, t == 4);
        CHECK(srs_transform_forward(ctx, f, tu_membuf_sink(&w), &o, NULL) == SRS_OK);
        CHECK_MSG(w.len == ref.len && memcmp(w.data, ref.data, w.len) == 0, "T=%d differs", t);
        tu_membuf_free(&w);
    }
    srs_file_close(f);
    tu_membuf_free(&a), tu_membuf_free(&ref);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_stencil_matches_butterfly);
    RUN(test_roundtrip_generated);
    RUN(test_roundtrip_shared_data);
    RUN(test_l1_not_worse);
    RUN(test_objective_is_coefficient_l1);
    RUN(test_classical_reproduction);
    RUN(test_torus_gamma);
    RUN(test_mean_preserved);
    RUN(test_gamma_rules);
    RUN(test_threads_identical);
    return test_summary();
}
