/* test_remesh_api.c -- srs_remesh through the public header: memory input,
 * dynamic output read back with srs_info, the report, argument errors. */
#include "testutil.h"
#include "srstream.h"

static const char octa[] = "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
                           "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";

static void test_memory_roundtrip(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_input in = srs_input_memory(octa, sizeof octa - 1);
    srs_output out = srs_output_dynamic();
    srs_remesh_options o;
    memset(&o, 0, sizeof o);
    o.levels = 3;
    srs_remesh_report r;
    CHECK_MSG(srs_remesh(ctx, &in, SRS_FORMAT_OFF, &o, &out, &r) == SRS_OK, "%s", srs_ctx_message(ctx));
    CHECK(r.input_vertices == 6 && r.input_faces == 8 && r.genus == 0 && r.components == 1);
    CHECK(r.base_faces == 8 && r.levels == 3 && r.faces == 8 * 64 && r.vertices == 6 + 12 * 7 + 8 * 21);
    CHECK(r.flipped_faces == 0 && r.measured && r.psnr > 40 && r.hausdorff < 0.05 * r.diagonal);
    CHECK(r.tries >= 1);
    srs_input back = srs_input_memory(out.data, out.size);
    srs_file_summary s;
    CHECK(srs_info(ctx, &back, &s) == SRS_OK);
    CHECK(s.levels == 3 && s.base_faces == 8 && s.genus == 0 && s.faces == r.faces);
    CHECK(strstr(s.producer, "remesh") != NULL);
    srs_output_free(ctx, &out);

    /* sniffed format, no measurement, float32 */
    o.no_measure = 1;
    o.float32 = 1;
    out = srs_output_dynamic();
    CHECK(srs_remesh(ctx, &in, SRS_FORMAT_AUTO, &o, &out, &r) == SRS_OK);
    CHECK(!r.measured);
    srs_output_free(ctx, &out);
    srs_ctx_free(ctx);
}

static void test_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_input in = srs_input_memory(octa, sizeof octa - 1);
    srs_output out = srs_output_dynamic();
    srs_remesh_options o;
    memset(&o, 0, sizeof o);
    o.levels = 2;
    CHECK(srs_remesh(NULL, &in, SRS_FORMAT_OFF, &o, &out, NULL) == SRS_E_ARG);
    CHECK(srs_remesh(ctx, &in, SRS_FORMAT_OFF, NULL, &out, NULL) == SRS_E_ARG);
    CHECK(srs_remesh(ctx, &in, SRS_FORMAT_SRM, &o, &out, NULL) == SRS_E_ARG);
    o.levels = 0;
    CHECK(srs_remesh(ctx, &in, SRS_FORMAT_OFF, &o, &out, NULL) == SRS_E_ARG);
    o.levels = 2;
    o.base_error = 2;
    CHECK(srs_remesh(ctx, &in, SRS_FORMAT_OFF, &o, &out, NULL) == SRS_E_ARG);
    o.base_error = 0;
    static const char nm[] = "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n";
    srs_input bad = srs_input_memory(nm, sizeof nm - 1);
    CHECK(srs_remesh(ctx, &bad, SRS_FORMAT_OFF, &o, &out, NULL) == SRS_E_TOPOLOGY);
    CHECK(strstr(srs_ctx_message(ctx), "manifold") != NULL);
    static const char junk[] = "OFF\n3 1 0\n0 0 0\n1 0\n";
    srs_input j = srs_input_memory(junk, sizeof junk - 1);
    CHECK(srs_remesh(ctx, &j, SRS_FORMAT_OFF, &o, &out, NULL) == SRS_E_PARSE);
    CHECK(out.data == NULL);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_memory_roundtrip);
    RUN(test_errors);
    return test_summary();
}
