/* test_choose.c -- kinds per level (srs_codec_prepare_levels) and auto's
 * choice (srs_choose_encode, choose.h): a mixed mask lifts exactly the
 * levels it names with fitted weights (the finer levels' coefficients are
 * those of the whole scheme, the classical levels record classical
 * params), its stream decodes like any other; with both schemes and a
 * budget, the stream kept is at least as near as either scheme's own
 * search, within the stated number of candidates. */
#include "testutil.h"
#include "util.h"

#include "convert/export.h"
#include "convert/gen.h"
#include "measure/choose.h"
#include "pass/lift.h"

#include <string.h>

static srs_file *gen_file(srs_ctx *ctx, const char *base, unsigned levels)
{
    srs_gen_params gp;
    tu_gen_params(&gp, base, levels);
    gp.amplitude = 0.02;
    return tu_gen_file(ctx, &gp, NULL);
}

static int same_doubles(const double *a, const double *b, size_t n)
{
    return !memcmp(a, b, n * sizeof *a);
}

static void test_prepare_levels(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "octahedron", 5);
    CHECK(f != NULL);
    if (!f) { srs_ctx_free(ctx); return; }
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    srs_coefset opt, cls, mix;
    srs_encode_opts e1 = eo, e2 = eo, e3 = eo;
    CHECK(srs_codec_prepare(ctx, f, SRS_SCHEME_OPTIMIZED, &e1, &opt) == SRS_OK);
    CHECK(srs_codec_prepare(ctx, f, SRS_SCHEME_CLASSICAL, &e2, &cls) == SRS_OK);
    uint32_t mask = 1u << 3 | 1u << 4 | 1u << 5; /* levels 1, 2 classical */
    CHECK_MSG(srs_codec_prepare_levels(ctx, f, mask, &e3, &mix) == SRS_OK, "%s", srs_ctx_message(ctx));
    CHECK(mix.levels == 5 && e3.diag == e1.diag);
    int fitted_any = 0;
    for (unsigned j = 1; j <= 5 && mix.levels == 5; j++) {
        uint64_t n = 3 * srs_level_new_count(&mix.base, j);
        if (j >= 3) {
            CHECK_MSG(same_doubles(mix.coef[j], opt.coef[j], n), "level %u: not the optimized coefficients", j);
            CHECK(mix.params[j][0] == opt.params[j][0]);
            fitted_any |= mix.params[j][0] == SRS_SCHEME_OPTIMIZED;
        } else {
            CHECK_MSG(mix.params[j][0] == SRS_SCHEME_CLASSICAL, "level %u kind %g", j, mix.params[j][0]);
        }
    }
    CHECK(fitted_any); /* the fit took on some level, so the mask mattered */
    /* level 2's input is the optimized level 3's coarse mesh, not the classical one's */
    CHECK(!same_doubles(mix.coef[2], cls.coef[2], 3 * srs_level_new_count(&mix.base, 2)));
    /* the mixed stream decodes to the mesh within the step */
    srs_mem_sink st = {ctx, NULL, 0, 0};
    srs_encode_report rep;
    CHECK(srs_codec_encode(ctx, &mix, &e3, (srs_sink){srs_mem_write, &st}, &rep) == SRS_OK);
    srs_flatmesh a = {0, 0, NULL, NULL, 0}, b = {0, 0, NULL, NULL, 0};
    srs_decode_report drep;
    srs_surfdist_opts dd;
    memset(&dd, 0, sizeof dd);
    srs_surfdist_result d;
    CHECK(srs_file_flatmesh(ctx, f, 5, &a) == SRS_OK);
    CHECK(srs_decode_flatmesh(ctx, st.p, st.len, 5, &b, &drep) == SRS_OK);
    CHECK(srs_mesh_distance(ctx, &a, &b, &dd, &d) == SRS_OK);
    CHECK_MSG(d.psnr > 90, "mixed stream: %.2f dB", d.psnr);
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_free(ctx, st.p);
    /* masks that are no mixture of levels 1..31 */
    srs_coefset bad;
    CHECK(srs_codec_prepare_levels(ctx, f, 0, &e3, &bad) == SRS_E_ARG);
    CHECK(srs_codec_prepare_levels(ctx, f, 1, &e3, &bad) == SRS_E_ARG);
    srs_coefset_free(ctx, &opt);
    srs_coefset_free(ctx, &cls);
    srs_coefset_free(ctx, &mix);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

static void test_auto_not_worse(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "octahedron", 4);
    CHECK(f != NULL);
    if (!f) { srs_ctx_free(ctx); return; }
    static const int both[2] = {SRS_SCHEME_CLASSICAL, SRS_SCHEME_OPTIMIZED};
    const double bpv[] = {1, 3, 8};
    uint64_t nv = srs_level_vertex_count(srs_file_mesh(f), 4);
    for (size_t i = 0; i < sizeof bpv / sizeof bpv[0]; i++) {
        srs_encode_opts eo;
        srs_encode_defaults(&eo);
        eo.max_bytes = (uint64_t)(bpv[i] * (double)nv / 8);
        srs_choice ch[3];
        srs_mem_sink st[3] = {{ctx, NULL, 0, 0}, {ctx, NULL, 0, 0}, {ctx, NULL, 0, 0}};
        for (int k = 0; k < 3; k++) {
            srs_encode_report rep;
            int rc = srs_choose_encode(ctx, f, k < 2 ? &both[k] : both, k < 2 ? 1 : 2, &eo, NULL,
                                       (srs_sink){srs_mem_write, &st[k]}, &rep, &ch[k]);
            CHECK_MSG(rc == SRS_OK, "%g bpv, run %d: %s", bpv[i], k, srs_ctx_message(ctx));
            CHECK(st[k].len <= eo.max_bytes);
        }
        CHECK_MSG(ch[2].rms <= ch[0].rms && ch[2].rms <= ch[1].rms, "%g bpv: auto %.6g, classical %.6g, optimized %.6g",
                  bpv[i], ch[2].rms, ch[0].rms, ch[1].rms);
        /* the whole-scheme searches, then at most one candidate per level */
        CHECK_MSG(ch[2].candidates <= ch[0].candidates + ch[1].candidates + 4, "%u candidates", ch[2].candidates);
        CHECK(ch[0].fitted == 0 && ch[1].fitted == 0x1e);
        CHECK(ch[2].fitted == 0 ? ch[2].scheme == SRS_SCHEME_CLASSICAL : ch[2].scheme == SRS_SCHEME_OPTIMIZED);
        for (int k = 0; k < 3; k++) srs_free(ctx, st[k].p);
    }
    srs_file_close(f);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_prepare_levels);
    RUN(test_auto_not_worse);
    return test_summary();
}
