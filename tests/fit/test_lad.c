/* test_lad.c -- exact LAD fits against an exact LP optimum (GLPK). */
#include "fit/lad.h"
#include "testutil.h"
#include "util.h"

#include <float.h>
#include <glpk.h>
#include <stdint.h>
#include <time.h>

/* ---- data ------------------------------------------------------------- */

static uint64_t rs;
static double urand(void) { return ((double)(tu_rand(&rs) >> 11) + 0.5) / 9007199254740992.0; } /* (0, 1) */
static double gauss(void) { return sqrt(-2 * log(urand())) * cos(6.283185307179586 * urand()); }
static double laplace(void)
{
    double u = urand() - 0.5;
    return u < 0 ? log(1 + 2 * u) : -log(1 - 2 * u);
}

enum { N_GAUSS, N_LAPLACE, N_OUTLIER, N_EXACT, N_INTEGER, N_KINDS };
static const char *kind_name[N_KINDS] = {"gauss", "laplace", "outliers", "exact-fits", "integer"};

typedef struct {
    double *x1, *x2, *y;
    size_t n;
} rows;

static rows rows_alloc(size_t n)
{
    rows r = {malloc(n * sizeof(double) + 1), malloc(n * sizeof(double) + 1),
              malloc(n * sizeof(double) + 1), n};
    return r;
}
static void rows_free(rows *r) { free(r->x1); free(r->x2); free(r->y); }

/* y = x.(BETA1, BETA2) + noise of the given kind, x correlated Gaussians. */
#define BETA1 0.3125
#define BETA2 (-0.6875)
static rows make_rows(size_t n, int kind, uint64_t seed)
{
    rows r = rows_alloc(n);
    rs = seed * 7919 + (uint64_t)kind;
    for (size_t k = 0; k < n; k++) {
        double g1 = gauss(), g2 = gauss();
        double a = g1, b = 0.6 * g1 + 0.8 * g2, e;
        switch (kind) {
        case N_GAUSS: e = gauss(); break;
        case N_LAPLACE: e = laplace(); break;
        case N_OUTLIER: e = urand() < 0.15 ? 100 * gauss() : 0.1 * gauss(); break;
        case N_EXACT: e = urand() < 0.6 ? 0 : gauss(); break;
        default: /* small integers: many coincident lines and tied breakpoints */
            a = floor(urand() * 7) - 3;
            b = floor(urand() * 7) - 3;
            e = floor(urand() * 5) - 2;
            r.x1[k] = a; r.x2[k] = b; r.y[k] = a - 2 * b + e;
            continue;
        }
        /* on a 2^-20 grid: exact rationals with small denominators keep
         * glp_exact fast; exact fits stay exact (y below is exact too) */
        r.x1[k] = ldexp(round(ldexp(a, 20)), -20);
        r.x2[k] = ldexp(round(ldexp(b, 20)), -20);
        r.y[k] = BETA1 * r.x1[k] + BETA2 * r.x2[k] + ldexp(round(ldexp(e, 20)), -20);
    }
    return r;
}

/* ---- the oracle: the dual LP, solved in exact rational arithmetic ------
 *   min_beta sum |y_k - x_k.beta|  =  max { y.w : X^T w = 0, -1 <= w_k <= 1 }
 * Two equality rows, n bounded columns: glp_exact is fast on it, and beta is
 * the (sign-flipped) dual value of the two rows. */

/* hint: NULL, or our residual signs at our optimum, given to GLPK as its
 * starting basis (at a bound where r_k != 0, basic on the two basis rows);
 * GLPK then pivots from there as far as its own optimality test requires. */
static double glpk_lad_opt(const rows *r, double beta[2], int exact, const srs_lad2_result *hint)
{
    size_t n = r->n;
    glp_prob *lp = glp_create_prob();
    glp_set_obj_dir(lp, GLP_MAX);
    glp_add_rows(lp, 2);
    glp_set_row_bnds(lp, 1, GLP_FX, 0, 0);
    glp_set_row_bnds(lp, 2, GLP_FX, 0, 0);
    glp_add_cols(lp, (int)n);
    int *ia = malloc((2 * n + 1) * sizeof *ia), *ja = malloc((2 * n + 1) * sizeof *ja);
    double *ar = malloc((2 * n + 1) * sizeof *ar);
    int ne = 0;
    for (size_t k = 0; k < n; k++) {
        int col = (int)k + 1;
        glp_set_col_bnds(lp, col, GLP_DB, -1, 1);
        glp_set_obj_coef(lp, col, r->y[k]);
        if (r->x1[k] != 0) { ++ne; ia[ne] = 1; ja[ne] = col; ar[ne] = r->x1[k]; }
        if (r->x2[k] != 0) { ++ne; ia[ne] = 2; ja[ne] = col; ar[ne] = r->x2[k]; }
    }
    glp_load_matrix(lp, ne, ia, ja, ar);
    if (hint) {
        glp_set_row_stat(lp, 1, GLP_NS);
        glp_set_row_stat(lp, 2, GLP_NS);
        for (size_t k = 0; k < n; k++) {
            double rk = r->y[k] - (r->x1[k] * hint->beta_opt[0] + r->x2[k] * hint->beta_opt[1]);
            int st = k == hint->basis[0] || k == hint->basis[1] ? GLP_BS
                     : rk > 0 ? GLP_NU : GLP_NL;
            glp_set_col_stat(lp, (int)k + 1, st);
        }
    }
    glp_smcp parm;
    glp_init_smcp(&parm);
    parm.msg_lev = GLP_MSG_OFF;
    if (!exact) { parm.tol_bnd = 1e-10; parm.tol_dj = 1e-10; }
    int ok = glp_simplex(lp, &parm) == 0 && (!exact || glp_exact(lp, &parm) == 0) &&
             glp_get_status(lp) == GLP_OPT;
    double obj = ok ? glp_get_obj_val(lp) : NAN;
    beta[0] = glp_get_row_dual(lp, 1);
    beta[1] = glp_get_row_dual(lp, 2);
    glp_delete_prob(lp);
    free(ia); free(ja); free(ar);
    return obj;
}

static double glpk_lad(const rows *r, double beta[2]) { return glpk_lad_opt(r, beta, 1, NULL); }

/* ---- an independent check of the certificate -------------------------- */

/* At a non-degenerate vertex: sign(r_k) off the basis, the reported w on it,
 * X^T w = 0 to rounding and |w| <= 1. */
static int check_certificate(const rows *r, const srs_lad2_result *res, double *worst)
{
    double s0 = 0, s1 = 0, ax = 0;
    const double *b = res->beta_opt;
    for (size_t k = 0; k < r->n; k++) {
        ax += fabs(r->x1[k]) + fabs(r->x2[k]);
        if (k == res->basis[0] || k == res->basis[1]) continue;
        double rk = r->y[k] - (r->x1[k] * b[0] + r->x2[k] * b[1]);
        double sg = rk > 0 ? 1 : rk < 0 ? -1 : 0;
        s0 += sg * r->x1[k];
        s1 += sg * r->x2[k];
    }
    size_t i = res->basis[0], j = res->basis[1];
    s0 += res->w[0] * r->x1[i] + res->w[1] * r->x1[j];
    s1 += res->w[0] * r->x2[i] + res->w[1] * r->x2[j];
    *worst = fabs(s0) + fabs(s1);
    return *worst <= 1e-9 * ax && fabs(res->w[0]) <= 1 + 1e-9 && fabs(res->w[1]) <= 1 + 1e-9;
}

/* ---- tests ------------------------------------------------------------ */

static srs_ctx *ctx;

static void test_random_vs_glpk(void)
{
    static const size_t sizes[] = {50, 137, 500, 1200, 3000};
    int cases = 0, unique = 0, degenerate = 0, maxit = 0;
    for (int kind = 0; kind < N_KINDS; kind++)
        for (size_t si = 0; si < sizeof sizes / sizeof *sizes; si++)
            for (uint64_t seed = 1; seed <= 3; seed++) {
                /* glp_exact needs ~20 s on the degenerate 3000-row exact fits */
                if (kind == N_EXACT && sizes[si] > 1500) continue;
                rows r = make_rows(sizes[si], kind, seed + 10 * si);
                srs_lad2_result res;
                const double bd[2] = {-1.5, 2.0};
                int rc = srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res);
                double gb[2], g = glpk_lad(&r, gb);
                CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
                CHECK(isfinite(g));
                CHECK_MSG(res.certified, "%s n=%zu seed=%d", kind_name[kind], r.n, (int)seed);
                CHECK(!res.flat);
                CHECK_MSG(fabs(res.objective_opt - g) <= 1e-9 * g + 1e-12,
                          "%s n=%zu seed=%d: ours %.17g glpk %.17g", kind_name[kind], r.n,
                          (int)seed, res.objective_opt, g);
                CHECK_NEAR(res.objective_opt,
                           srs_lad2_objective(NULL, r.x1, r.x2, r.y, r.n, res.beta_opt), 1e-12 * g);
                CHECK(res.rank == 2);
                if (res.n_zero == 2) {
                    double worst;
                    CHECK_MSG(check_certificate(&r, &res, &worst), "%s n=%zu: |X^T w| = %g",
                              kind_name[kind], r.n, worst);
                } else {
                    degenerate++;
                }
                /* unique optimum: strict multipliers on the basis rows */
                if (res.n_zero == 2 && fabs(res.w[0]) < 1 - 1e-6 && fabs(res.w[1]) < 1 - 1e-6) {
                    CHECK(res.unique);
                    CHECK_MSG(fabs(res.beta_opt[0] - gb[0]) <= 1e-7 * (1 + fabs(gb[0])) &&
                                  fabs(res.beta_opt[1] - gb[1]) <= 1e-7 * (1 + fabs(gb[1])),
                              "%s n=%zu: beta (%.17g, %.17g) glpk (%.17g, %.17g)",
                              kind_name[kind], r.n, res.beta_opt[0], res.beta_opt[1], gb[0],
                              gb[1]);
                    unique++;
                }
                if (res.iterations > maxit) maxit = res.iterations;
                cases++;
                rows_free(&r);
            }
    printf("  %d cases, %d with a unique optimum (beta compared), %d degenerate vertices, "
           "at most %d line searches\n", cases, unique, degenerate, maxit);
    CHECK(unique >= cases / 2);
    CHECK(degenerate > 0);
}

/* Exact fits on 60 %: the optimum is beta_true itself, a vertex through
 * hundreds of rows; the certificate then needs the angular sweep. */
static void test_many_exact_fits(void)
{
    for (uint64_t seed = 1; seed <= 4; seed++) {
        size_t n = seed == 1 ? 1000 : 20000;
        rows r = make_rows(n, N_EXACT, seed + 100);
        srs_lad2_result res;
        int rc = srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, NULL, &res);
        CHECK(rc == SRS_OK);
        CHECK(res.certified);
        CHECK(res.n_zero > n / 2);
        CHECK_NEAR(res.beta_opt[0], BETA1, 1e-12);
        CHECK_NEAR(res.beta_opt[1], BETA2, 1e-12);
        CHECK(res.unique);
        const double bt[2] = {BETA1, BETA2};
        double ft = srs_lad2_objective(NULL, r.x1, r.x2, r.y, r.n, bt);
        CHECK_NEAR(res.objective_opt, ft, 1e-12 * ft);
        if (seed == 1) {  /* glp_exact is slow on such degenerate LPs */
            double gb[2], g = glpk_lad(&r, gb);
            CHECK_NEAR(res.objective_opt, g, 1e-9 * g);
        }
        rows_free(&r);
    }
}

/* x2 = -2 x1 exactly: only u.beta = x1.(b1 - 2 b2) is seen; the optimum is a
 * line, and we return its point closest to beta_default along u. */
static void test_rank_one(void)
{
    rows r = make_rows(800, N_LAPLACE, 5);
    for (size_t k = 0; k < r.n; k++) r.x2[k] = -2 * r.x1[k];
    const double bd[2] = {0.25, 4.0};
    srs_lad2_result res;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res) == SRS_OK);
    CHECK(res.rank == 1);
    CHECK(res.certified);
    CHECK(!res.unique);
    double gb[2], g = glpk_lad(&r, gb);
    CHECK_NEAR(res.objective_opt, g, 1e-9 * g);
    /* beta - default is parallel to u = (1, -2) */
    double db0 = res.beta[0] - bd[0], db1 = res.beta[1] - bd[1];
    CHECK(fabs(2 * db0 + db1) <= 1e-12 * (fabs(db0) + fabs(db1)));
    CHECK(fabs(db0) > 1e-6);
    rows_free(&r);
}

static void test_all_zero_x(void)
{
    rows r = make_rows(300, N_GAUSS, 2);
    double sy = 0;
    for (size_t k = 0; k < r.n; k++) { r.x1[k] = r.x2[k] = 0; sy += fabs(r.y[k]); }
    const double bd[2] = {0.5, 0.125};
    srs_lad2_result res;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res) == SRS_OK);
    CHECK(res.rank == 0 && res.flat && res.certified);
    CHECK(res.beta[0] == 0.5 && res.beta[1] == 0.125);
    CHECK_NEAR(res.objective, sy, 1e-12 * sy);
    /* and residuals all zero as well */
    for (size_t k = 0; k < r.n; k++) r.y[k] = 0;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res) == SRS_OK);
    CHECK(res.flat && res.objective == 0 && res.beta[0] == 0.5);
    rows_free(&r);
}

/* The butterfly case: data with no detail. Residuals at the default are
 * zero or at rounding level; the fit must keep the default. */
static void test_flat_rule(void)
{
    rows r = make_rows(5000, N_GAUSS, 3);
    const double bd[2] = {0.125, -0.0625};
    for (size_t k = 0; k < r.n; k++) r.y[k] = r.x1[k] * bd[0] + r.x2[k] * bd[1];
    srs_lad2_result res;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res) == SRS_OK);
    CHECK(res.flat && res.beta[0] == bd[0] && res.beta[1] == bd[1]);
    CHECK(res.certified);
    /* start elsewhere: the optimum found is the default itself (objective at rounding level) */
    const double far[2] = {3, 3};
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, far, &res) == SRS_OK);
    CHECK(!res.flat);
    CHECK_NEAR(res.beta[0], bd[0], 1e-14);
    CHECK_NEAR(res.beta[1], bd[1], 1e-14);
    /* noise at rounding level: the optimum fits the noise, the default stays */
    rs = 99;
    for (size_t k = 0; k < r.n; k++) r.y[k] *= 1 + 4 * DBL_EPSILON * (urand() - 0.5);
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res) == SRS_OK);
    CHECK(res.flat && res.beta[0] == bd[0]);
    CHECK(res.objective_opt <= res.objective_at_default);
    /* real detail: the default is left */
    for (size_t k = 0; k < r.n; k++) r.y[k] += 1e-3 * laplace();
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res) == SRS_OK);
    CHECK(!res.flat && res.objective < res.objective_at_default);
    /* the caller's tolerance decides */
    double gap = res.objective_at_default - res.objective_opt;
    CHECK(srs_lad2_fit_tol(ctx, r.x1, r.x2, r.y, r.n, bd, 2 * gap, &res) == SRS_OK);
    CHECK(res.flat);
    CHECK(srs_lad2_fit_tol(ctx, r.x1, r.x2, r.y, r.n, bd, 0.5 * gap, &res) == SRS_OK);
    CHECK(!res.flat);
    rows_free(&r);
}

static void test_tiny_and_bad_input(void)
{
    srs_lad2_result res;
    const double bd[2] = {1, 2};
    CHECK(srs_lad2_fit(ctx, NULL, NULL, NULL, 0, bd, &res) == SRS_OK);
    CHECK(res.flat && res.objective == 0 && res.beta[1] == 2);
    double x1[3] = {1, 0, 1}, x2[3] = {0, 1, 1}, y[3] = {1, 2, 10};
    CHECK(srs_lad2_fit(ctx, x1, x2, y, 1, NULL, &res) == SRS_OK);
    CHECK(res.certified && res.objective_opt == 0 && res.rank == 1);
    CHECK(srs_lad2_fit(ctx, x1, x2, y, 2, NULL, &res) == SRS_OK);
    CHECK(res.certified && res.objective_opt == 0 && res.beta[0] == 1 && res.beta[1] == 2);
    /* three rows: one must miss; the best misses the third by 7 */
    CHECK(srs_lad2_fit(ctx, x1, x2, y, 3, NULL, &res) == SRS_OK);
    CHECK(res.certified);
    CHECK_NEAR(res.objective_opt, 7, 1e-12);
    y[1] = NAN;
    CHECK(srs_lad2_fit(ctx, x1, x2, y, 3, NULL, &res) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "row 1") != NULL);
    y[1] = 1e200;
    CHECK(srs_lad2_fit(ctx, x1, x2, y, 3, NULL, &res) == SRS_E_ARG);
    CHECK(srs_lad2_fit(ctx, x1, NULL, y, 3, NULL, &res) == SRS_E_ARG);
    CHECK(srs_lad2_fit(ctx, x1, x2, y, 3, NULL, NULL) == SRS_E_ARG);
}

/* The tangential fit stacks the t1 and t2 rows of a vertex: alternating row
 * families with different scales; exercise with GLPK. */
static void test_stacked_rows(void)
{
    rows r = make_rows(2400, N_LAPLACE, 8);
    for (size_t k = 1; k < r.n; k += 2) { r.x1[k] *= 1e-3; r.x2[k] *= 1e-3; r.y[k] *= 1e-3; }
    srs_lad2_result res;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, NULL, &res) == SRS_OK);
    double gb[2], g = glpk_lad(&r, gb);
    CHECK(res.certified);
    CHECK_NEAR(res.objective_opt, g, 1e-9 * g);
    rows_free(&r);
}

/* A memory budget too small for the rows forces the multi-pass selection
 * (brackets from reservoir samples); the optimum must not change. */
static void test_small_budget_same_result(void)
{
    rows r = make_rows(300000, N_OUTLIER, 4);
    srs_lad2_result a, b;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, NULL, &a) == SRS_OK);
    srs_ctx *small = srs_ctx_create(NULL);
    srs_limits lim = srs_ctx_limits(small);
    lim.mem_budget = 1 << 20; /* 16384 breakpoints, below a tenth of n */
    srs_ctx_set_limits(small, &lim);
    CHECK(srs_lad2_fit(small, r.x1, r.x2, r.y, r.n, NULL, &b) == SRS_OK);
    CHECK(a.certified && b.certified);
    CHECK(a.objective_opt == b.objective_opt);
    CHECK(a.beta_opt[0] == b.beta_opt[0] && a.beta_opt[1] == b.beta_opt[1]);
    printf("  n=%zu: %d line searches, %d passes (default budget), %d passes (1 MiB)\n", r.n,
           a.iterations, a.passes, b.passes);
    double worst;
    if (a.n_zero == 2) CHECK(check_certificate(&r, &a, &worst));
    srs_ctx_free(small);
    rows_free(&r);
}

/* Above 65536 rows the fit starts from a subsample and a reduced problem
 * (docs/spec/LAD.md, "Presolve"); check it against the LP as well, including data
 * where the subsample misleads it: a few rows of high leverage and another
 * slope, which a 1/16 subsample mostly misses. */
static void test_presolve_vs_glpk(void)
{
    for (int variant = 0; variant < 3; variant++) {
        rows r = make_rows(80000, variant == 1 ? N_OUTLIER : N_LAPLACE, 40 + variant);
        if (variant == 2)
            for (size_t k = 0; k < r.n; k += 499) {
                r.x1[k] *= 1000;
                r.x2[k] *= 1000;
                r.y[k] = 2 * r.x1[k] + 3 * r.x2[k];
            }
        srs_lad2_result res;
        CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, NULL, &res) == SRS_OK);
        CHECK(res.certified);
        /* glp_exact takes ~15 s at this size: its double simplex (own
         * factorization and optimality test, from our basis) instead */
        double gb[2], g = glpk_lad_opt(&r, gb, 0, &res);
        CHECK_MSG(fabs(res.objective_opt - g) <= 1e-9 * g, "variant %d: %.17g vs %.17g",
                  variant, res.objective_opt, g);
        double worst;
        if (res.n_zero == 2) CHECK(check_certificate(&r, &res, &worst));
        if (res.unique && fabs(res.w[0]) < 1 - 1e-6 && fabs(res.w[1]) < 1 - 1e-6) {
            CHECK_NEAR(res.beta_opt[0], gb[0], 1e-7 * (1 + fabs(gb[0])));
            CHECK_NEAR(res.beta_opt[1], gb[1], 1e-7 * (1 + fabs(gb[1])));
        }
        printf("  n=%zu variant %d: %d full-row line searches, %d passes\n", r.n, variant,
               res.iterations, res.passes);
        rows_free(&r);
    }
}

/* 100000 nearly parallel rows through one point: a degenerate vertex whose
 * zero rows span a thin zonotope, so the cheap certificate fails and the
 * angular sweep needs the full list of zero rows (a second pass). */
static void test_many_zero_rows_sweep(void)
{
    size_t na = 100000, n = na + 200;
    rows r = rows_alloc(n);
    rs = 77;
    for (size_t k = 0; k < n; k++) {
        if (k < na) {
            r.x1[k] = 1;
            r.x2[k] = ldexp(floor(urand() * 8192) - 4096, -20);
            r.y[k] = 0.5 * r.x1[k] + 0.25 * r.x2[k];
        } else {
            r.x1[k] = ldexp(round(ldexp(gauss(), 20)), -20);
            r.x2[k] = ldexp(round(ldexp(gauss(), 20)), -20);
            r.y[k] = ldexp(round(ldexp(gauss(), 20)), -20);
        }
    }
    srs_lad2_result res;
    CHECK(srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, NULL, &res) == SRS_OK);
    CHECK(res.certified);
    /* the point itself: |S| ~ 14 from the noise rows fits inside the
     * zonotope (width ~200 across the rows), not in its inscribed disc (~0.5) */
    CHECK(res.n_zero >= na);
    CHECK(res.beta_opt[0] == 0.5 && res.beta_opt[1] == 0.25);
    /* an independent certificate (GLPK pivots for minutes on this LP):
     * w_k = al + ga sign(eps_k) on the zero rows, sign(r_k) elsewhere, with
     * X^T w = 0 solved for (al, ga); optimal when |al| + |ga| <= 1 */
    double S1 = 0, S2 = 0, m11 = 0, m12 = 0, m21 = 0, m22 = 0;
    for (size_t k = 0; k < n; k++) {
        if (k < na) {
            double sg = r.x2[k] > 0 ? 1 : r.x2[k] < 0 ? -1 : 0;
            m11 += 1; m12 += sg; m21 += r.x2[k]; m22 += fabs(r.x2[k]);
            continue;
        }
        double rk = r.y[k] - (0.5 * r.x1[k] + 0.25 * r.x2[k]);
        S1 += (rk > 0 ? 1 : -1) * r.x1[k];
        S2 += (rk > 0 ? 1 : -1) * r.x2[k];
    }
    double det = m11 * m22 - m12 * m21;
    double al = (-S1 * m22 + m12 * S2) / det, ga = (-m11 * S2 + m21 * S1) / det;
    CHECK_MSG(fabs(al) + fabs(ga) <= 1, "al %g ga %g", al, ga);
    printf("  %zu zero rows at the optimum, %d passes, %d + %d line searches\n", res.n_zero,
           res.passes, res.iterations, res.sub_iterations);
    rows_free(&r);
}

/* The residual passes run on the thread pool (lad.c, lad_pass); the fit must
 * have the same bits on any thread count and budget-sized wave: every field
 * of the result, the passes, the error of a bad row. The many-zero-rows case
 * also lists more zero rows than the scan keeps. */
static int fit_on(int threads, uint64_t budget, const rows *r, srs_lad2_result *res, char *msg)
{
    srs_ctx *c = srs_ctx_create(NULL);
    srs_ctx_set_threads(c, threads);
    srs_limits lim = srs_ctx_limits(c);
    lim.mem_budget = budget;
    srs_ctx_set_limits(c, &lim);
    const double bd[2] = {0.5, -0.5};
    int rc = srs_lad2_fit(c, r->x1, r->x2, r->y, r->n, bd, res);
    snprintf(msg, 256, "%s", rc ? srs_ctx_message(c) : "");
    srs_ctx_free(c);
    return rc;
}

static void test_threads_same_bits(void)
{
    for (int kind = 0; kind <= N_KINDS; kind++) {
        rows r;
        if (kind < N_KINDS) {
            r = make_rows(kind == N_EXACT ? 300000 : 150000, kind, 90 + kind);
        } else { /* 100000 zero rows through one point, and noise */
            r = rows_alloc(100200);
            rs = 78;
            for (size_t k = 0; k < r.n; k++) {
                r.x1[k] = k < 100000 ? 1 : gauss();
                r.x2[k] = k < 100000 ? ldexp(floor(urand() * 8192) - 4096, -20) : gauss();
                r.y[k] = k < 100000 ? 0.5 * r.x1[k] + 0.25 * r.x2[k] : gauss();
            }
        }
        srs_lad2_result a, b;
        char ma[256], mb[256];
        int ra = fit_on(1, 256 << 20, &r, &a, ma);
        CHECK(ra == SRS_OK && a.certified);
        const int th[] = {2, 3, 2};
        const uint64_t bu[] = {256 << 20, 256 << 20, 16 << 20};
        for (int v = 0; v < 3; v++) {
            srs_lad2_result base = a;
            if (bu[v] != 256 << 20) CHECK(fit_on(1, bu[v], &r, &base, ma) == SRS_OK);
            CHECK(fit_on(th[v], bu[v], &r, &b, mb) == ra);
            CHECK_MSG(memcmp(&base, &b, sizeof a) == 0, "%s: %d threads, budget %llu: results differ",
                      kind < N_KINDS ? kind_name[kind] : "zero rows", th[v], (unsigned long long)bu[v]);
        }
        /* a bad row deep in the second wave: the same error, the same row */
        r.y[r.n - 1000] = NAN;
        ra = fit_on(1, 256 << 20, &r, &a, ma);
        CHECK(ra == SRS_E_ARG && fit_on(2, 256 << 20, &r, &b, mb) == SRS_E_ARG);
        CHECK_MSG(strcmp(ma, mb) == 0, "'%s' vs '%s'", ma, mb);
        rows_free(&r);
    }
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void test_large(void)
{
    for (int kind = N_GAUSS; kind <= N_EXACT; kind++) {
        rows r = make_rows(1000000, kind, 6);
        srs_lad2_result res;
        const double bd[2] = {0.5, -0.5};
        double t0 = now();
        int rc = srs_lad2_fit(ctx, r.x1, r.x2, r.y, r.n, bd, &res);
        double dt = now() - t0;
        CHECK(rc == SRS_OK && res.certified);
        CHECK_NEAR(res.beta_opt[0], BETA1, 0.01);
        CHECK_NEAR(res.beta_opt[1], BETA2, 0.01);
        double worst;
        if (res.n_zero == 2) CHECK(check_certificate(&r, &res, &worst));
        printf("  n=1e6 %-10s %.3f s, %d line searches, %d passes, %zu zero rows\n",
               kind_name[kind], dt, res.iterations, res.passes, res.n_zero);
        rows_free(&r);
    }
}

int main(void)
{
    ctx = srs_ctx_create(NULL);
    glp_term_out(GLP_OFF);
    RUN(test_tiny_and_bad_input);
    RUN(test_random_vs_glpk);
    RUN(test_many_exact_fits);
    RUN(test_rank_one);
    RUN(test_all_zero_x);
    RUN(test_flat_rule);
    RUN(test_stacked_rows);
    RUN(test_small_budget_same_result);
    RUN(test_presolve_vs_glpk);
    RUN(test_many_zero_rows_sweep);
    RUN(test_threads_same_bits);
    RUN(test_large);
    srs_ctx_free(ctx);
    return test_summary();
}
