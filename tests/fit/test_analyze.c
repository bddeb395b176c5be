/* test_analyze.c -- srs_analyze (analyze.h): totals, consistency with the
 * optimizer, butterfly meshes, determinism over threads and spilling. */
#include "testutil.h"

#include "fit/analyze.h"
#include "convert/gen.h"
#include "util.h"


static srs_file *gen_file(srs_ctx *ctx, const char *base, unsigned levels, int refine)
{
    srs_gen_params p;
    tu_gen_displaced(&p, base, levels, refine, 5);
    return tu_gen_file(ctx, &p, NULL);
}

/* totals are the sums of count x entropy; counts and q as documented */
static void test_totals(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "octahedron", 5, SRS_REFINE_LINEAR);
    srs_analyze_report *r = calloc(1, sizeof *r);
    CHECK(f && srs_analyze(ctx, f, NULL, r) == SRS_OK);
    const srs_basemesh *m = srs_file_mesh(f);
    CHECK(r->levels == 5 && r->vertices == srs_level_vertex_count(m, 5));
    CHECK(r->bits == 12 && r->step == ldexp(r->diag, -12) && r->diag > 3);
    for (int k = 0; k < 2; k++) {
        double t = 0;
        for (unsigned j = 1; j <= 5; j++) {
            CHECK(r->level[j].count == srs_level_new_count(m, j));
            for (int c = 0; c < 3; c++) {
                CHECK(r->level[j].s[k].entropy[c] >= 0 && r->level[j].s[k].entropy[c] < 64);
                CHECK(r->level[j].s[k].l1[c] > 0);
                t += (double)r->level[j].count * r->level[j].s[k].entropy[c];
            }
        }
        CHECK_NEAR(r->total_bits[k], t, 1e-9 * t);
        CHECK_NEAR(r->bpv[k], t / (double)r->vertices, 1e-12);
    }
    CHECK(r->total_bits[1] < r->total_bits[0]); /* this mesh gains */
    CHECK_NEAR(r->reduction, (r->total_bits[0] - r->total_bits[1]) / r->total_bits[0], 1e-15);
    CHECK(r->side_bits == 5 * 64 * 5 && r->base_bits == 6 * 3 * 64);
    for (unsigned j = 2; j <= 5; j++) {
        const srs_optimize_level_report *o = &r->level[j].opt;
        CHECK(r->level[j].optimizable == o->optimizable && o->optimizable > 0);
        CHECK(o->fit_n.certified && o->fit_t.certified);
        CHECK(o->fit_n.objective <= o->fit_n.objective_at_default);
        CHECK(o->fit_t.objective <= o->fit_t.objective_at_default);
    }
    /* a coarser step: fewer bits */
    srs_analyze_opts o;
    srs_analyze_defaults(&o);
    o.step = 4 * r->step;
    srs_analyze_report *r2 = calloc(1, sizeof *r2);
    CHECK(srs_analyze(ctx, f, &o, r2) == SRS_OK);
    CHECK(r2->step == o.step && r2->bits == 0 && r2->total_bits[0] < r->total_bits[0]);
    o.step = -1;
    CHECK(srs_analyze(ctx, f, &o, r2) == SRS_E_ARG);
    free(r), free(r2);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

/* a butterfly-subdivided mesh: flat fits, gamma 3/4, so both schemes code
 * the same coefficients */
static void test_butterfly_mesh(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "icosahedron", 4, SRS_REFINE_BUTTERFLY);
    srs_analyze_report *r = calloc(1, sizeof *r);
    CHECK(f && srs_analyze(ctx, f, NULL, r) == SRS_OK);
    for (unsigned j = 1; j <= 4; j++) {
        CHECK(r->level[j].opt.fit_n.flat && r->level[j].opt.fit_t.flat);
        CHECK(r->level[j].opt.gamma.gamma == 0.75);
        CHECK(memcmp(&r->level[j].s[0], &r->level[j].s[1], sizeof r->level[j].s[0]) == 0);
    }
    CHECK(r->reduction == 0);
    free(r);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

/* -T 1, 2, 3 and a tiny memory budget: the same report, bit for bit */
static void test_deterministic(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "disk", 5, SRS_REFINE_LINEAR);
    srs_analyze_report *a = calloc(1, sizeof *a), *b = calloc(1, sizeof *b);
    CHECK(f && srs_analyze(ctx, f, NULL, a) == SRS_OK);
    for (int t = 2; t <= 3; t++) {
        srs_ctx_set_threads(ctx, t);
        if (t == 3) {
            srs_limits l = srs_ctx_limits(ctx);
            l.mem_budget = 1024;
            srs_ctx_set_limits(ctx, &l);
        }
        CHECK(srs_analyze(ctx, f, NULL, b) == SRS_OK);
        CHECK(memcmp(a->level, b->level, sizeof a->level) == 0);
        CHECK(memcmp(a->total_bits, b->total_bits, sizeof a->total_bits) == 0);
    }
    CHECK(b->xf[1].spills > 0);
    free(a), free(b);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_totals);
    RUN(test_butterfly_mesh);
    RUN(test_deterministic);
    return test_summary();
}
