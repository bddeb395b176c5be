/* test_api_codec.c -- the coding and measuring part of the public API
 * (srs_encode_ex, srs_decode_ex, the distance result, srs_rd,
 * srs_plot_svg): each against the internal path it wraps, argument checks,
 * damaged inputs, and frees that accept NULL. */
#include "testutil.h"
#include "util.h"
#include "faults.h"

#include "srstream.h"
#include "coder/codec.h"
#include "container/container.h"
#include "convert/export.h"
#include "measure/rd.h"
#include "measure/svg.h"
#include "pass/lift.h"

#include <unistd.h>

/* A generated .srm in memory (default displacement: a surface with detail). */
static srs_output gen_srm(srs_ctx *ctx, const char *base, unsigned levels)
{
    srs_generate_options g = {0};
    g.base = base;
    g.levels = levels;
    srs_output out = srs_output_dynamic();
    CHECK_MSG(srs_generate(ctx, &g, &out) == SRS_OK, "%s", srs_ctx_message(ctx));
    return out;
}

static srs_file *open_bytes(srs_ctx *ctx, const srs_output *o)
{
    tu_membuf b = {o->data, o->size, o->size};
    return tu_open_membuf(ctx, &b);
}

static int same(const void *a, size_t na, const void *b, size_t nb)
{
    return na == nb && (na == 0 || memcmp(a, b, na) == 0);
}

/* The internal encoder's stream and report for a container in memory. */
static int internal_encode(srs_ctx *ctx, const srs_output *in, int scheme, const srs_encode_opts *eo,
                           tu_membuf *z, srs_encode_report *rep)
{
    srs_file *f = open_bytes(ctx, in);
    if (!f) return -1;
    int rc = srs_codec_encode_file(ctx, f, scheme, eo, tu_membuf_sink(z), rep);
    srs_file_close(f);
    return rc;
}

static int same_report(const srs_encode_summary *s, const srs_encode_report *r)
{
    return s->vertices == r->vertices && s->q == r->q && s->planes == r->planes &&
           s->planes_done == r->planes_done && s->truncated == r->truncated && s->decisions == r->decisions &&
           s->header_bytes == r->header_bytes && s->base_bytes == r->base_bytes &&
           s->payload_bytes == r->payload_bytes && s->total_bytes == r->total_bytes &&
           s->base_bits == r->base_bits;
}

static void test_encode_ex(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "octahedron", 4);
    srs_input in = srs_input_memory(srm.data, srm.size);
    struct { int optimized; uint64_t max_bytes; int use_bb; unsigned bb; } cases[] = {
        {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 3000, 0, 0}, {1, 2500, 1, 0}, {0, 0, 1, 12},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        srs_encode_options o = {0};
        o.optimized = cases[k].optimized;
        o.max_bytes = cases[k].max_bytes;
        o.use_base_bits = cases[k].use_bb;
        o.base_bits = cases[k].bb;
        srs_output z = srs_output_dynamic();
        srs_encode_summary s;
        CHECK_MSG(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_OK, "case %zu: %s", k, srs_ctx_message(ctx));
        srs_encode_opts eo;
        srs_encode_defaults(&eo);
        eo.max_bytes = o.max_bytes;
        if (o.use_base_bits) eo.base_bits = o.base_bits;
        tu_membuf ref = {0};
        srs_encode_report r;
        CHECK(internal_encode(ctx, &srm, o.optimized ? SRS_SCHEME_OPTIMIZED : SRS_SCHEME_CLASSICAL, &eo, &ref,
                              &r) == SRS_OK);
        CHECK_MSG(same(z.data, z.size, ref.data, ref.len), "case %zu: %zu vs %zu bytes", k, z.size, ref.len);
        CHECK_MSG(same_report(&s, &r), "case %zu", k);
        CHECK(s.total_bytes == z.size);
        if (o.max_bytes) CHECK(s.truncated && s.total_bytes <= o.max_bytes);
        if (o.use_base_bits) CHECK(s.base_bits == o.base_bits);
        /* srs_encode writes the same bytes */
        srs_output z2 = srs_output_dynamic();
        CHECK(srs_encode(ctx, &in, &o, &z2) == SRS_OK && same(z.data, z.size, z2.data, z2.size));
        srs_output_free(ctx, &z);
        srs_output_free(ctx, &z2);
        tu_membuf_free(&ref);
    }
    /* a rate in bits per vertex is floor(rate V / 8) bytes */
    srs_encode_options o = {0};
    o.max_bpv = 5.5;
    srs_output z = srs_output_dynamic(), z2 = srs_output_dynamic();
    srs_encode_summary s, s2;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_OK);
    o.max_bpv = 0;
    o.max_bytes = (uint64_t)floor(5.5 * (double)s.vertices / 8);
    CHECK(srs_encode_ex(ctx, &in, &o, &z2, &s2) == SRS_OK);
    CHECK(same(z.data, z.size, z2.data, z2.size) && s.truncated);
    srs_output_free(ctx, &z);
    srs_output_free(ctx, &z2);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_encode_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "tetrahedron", 3);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_output z = srs_output_dynamic();
    srs_encode_summary s;
    srs_encode_options o = {0};
    CHECK(srs_encode_ex(NULL, &in, &o, &z, &s) == SRS_E_ARG);
    CHECK(srs_encode_ex(ctx, NULL, &o, &z, &s) == SRS_E_ARG);
    CHECK(srs_encode_ex(ctx, &in, &o, NULL, &s) == SRS_E_ARG);
    o.use_base_bits = 1;
    o.base_bits = SRS_BASE_BITS_MAX + 1;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_E_ARG && z.data == NULL);
    CHECK(strstr(srs_ctx_message(ctx), "base_bits") != NULL);
    memset(&o, 0, sizeof o);
    o.max_bpv = -1;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_E_ARG);
    o.max_bpv = INFINITY;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_E_ARG);
    o.max_bpv = 0;
    o.max_bytes = 10; /* below header + base mesh */
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_E_ARG && z.data == NULL && s.total_bytes == 0);
    /* ... but the summary says the least budget, and that budget encodes */
    CHECK(s.min_bytes > 10 && s.min_bytes == s.header_bytes + s.base_bytes && s.vertices > 0);
    uint64_t least = s.min_bytes, nv = s.vertices;
    o.max_bytes = least - 1;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_E_ARG && s.min_bytes == least);
    o.max_bytes = least;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_OK && s.min_bytes == least && s.total_bytes == least);
    srs_output_free(ctx, &z);
    o.max_bytes = 0;
    o.max_bpv = 8.0 * (double)least / (double)nv / 2;
    CHECK(srs_encode_ex(ctx, &in, &o, &z, &s) == SRS_E_ARG && s.min_bytes == least && s.vertices == nv);
    o.max_bpv = 0;
    z = srs_output_dynamic();
    /* truncated and damaged containers fail with the container's code, naming the input */
    srs_input cut = srs_input_memory(srm.data, srm.size / 2);
    CHECK(srs_encode_ex(ctx, &cut, NULL, &z, &s) != SRS_OK && z.data == NULL);
    unsigned char *bad = malloc(srm.size);
    memcpy(bad, srm.data, srm.size);
    bad[1] ^= 0xff;
    srs_input dam = srs_input_memory(bad, srm.size);
    CHECK(srs_encode_ex(ctx, &dam, NULL, &z, &s) == SRS_E_FORMAT && z.data == NULL);
    CHECK(strstr(srs_ctx_message(ctx), "<memory>") != NULL);
    srs_input missing = srs_input_path("no-such-dir/none.srm");
    CHECK(srs_encode_ex(ctx, &missing, NULL, &z, &s) == SRS_E_IO);
    CHECK(strstr(srs_ctx_message(ctx), "none.srm") != NULL);
    free(bad);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_decode_ex(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "octahedron", 4);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_output z = srs_output_dynamic();
    CHECK(srs_encode(ctx, &in, NULL, &z) == SRS_OK);
    srs_input zi = srs_input_memory(z.data, z.size);
    struct { srs_format fmt; int binary, float32, use_level; unsigned level; uint64_t max_bytes; } cases[] = {
        {SRS_FORMAT_AUTO, 0, 0, 0, 0, 0},   {SRS_FORMAT_SRM, 0, 1, 1, 2, 0}, {SRS_FORMAT_OBJ, 0, 0, 0, 0, 0},
        {SRS_FORMAT_PLY, 1, 0, 1, 3, 2000}, {SRS_FORMAT_PLY, 0, 0, 0, 0, 0}, {SRS_FORMAT_OFF, 0, 0, 1, 4, 1500},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        srs_decode_options o = {0};
        o.format = cases[k].fmt;
        o.binary = cases[k].binary;
        o.float32 = cases[k].float32;
        o.use_level = cases[k].use_level;
        o.level = cases[k].level;
        o.max_bytes = cases[k].max_bytes;
        srs_output d = srs_output_dynamic();
        srs_decode_summary s;
        CHECK_MSG(srs_decode_ex(ctx, &zi, &o, &d, &s) == SRS_OK, "case %zu: %s", k, srs_ctx_message(ctx));
        srs_decode_opts dopts = {.max_bytes = o.max_bytes};
        unsigned level = o.use_level ? o.level : SRS_CODEC_FINEST;
        tu_membuf ref = {0};
        srs_decode_report r;
        static const srs_mesh_format fmts[] = {SRS_FMT_AUTO, SRS_FMT_OBJ, SRS_FMT_PLY, SRS_FMT_OFF};
        srs_export_opts mo = {.format = o.format == SRS_FORMAT_SRM ? SRS_FMT_AUTO : fmts[o.format],
                              .binary = o.binary, .ply_float64 = o.ply_float64};
        int rc = o.format == SRS_FORMAT_AUTO || o.format == SRS_FORMAT_SRM
                     ? srs_codec_decode_geometry(ctx, z.data, z.size, &dopts, level, o.float32 ? 4 : 8,
                                                 tu_membuf_sink(&ref), &r)
                     : srs_codec_decode_mesh(ctx, z.data, z.size, &dopts, level, &mo, tu_membuf_sink(&ref), &r);
        CHECK(rc == SRS_OK);
        CHECK_MSG(same(d.data, d.size, ref.data, ref.len), "case %zu: %zu vs %zu bytes", k, d.size, ref.len);
        CHECK(s.q == r.q && s.levels == r.levels && s.planes == r.planes && s.planes_done == r.planes_done);
        CHECK(s.prefix == r.prefix && s.complete == r.complete && s.decisions == r.decisions);
        CHECK(s.header_bytes == r.header_bytes && s.base_bytes == r.base_bytes);
        CHECK(s.payload_bytes == r.payload_bytes && s.payload_used == r.payload_used);
        CHECK(s.levels == 4 && s.level == (o.use_level && o.level < 4 ? o.level : 4));
        CHECK(s.prefix == (o.max_bytes != 0) && s.complete == !o.max_bytes);
        srs_output_free(ctx, &d);
        tu_membuf_free(&ref);
    }
    /* AUTO takes a PATH output's extension */
    char *path = tu_write_temp("", 0, ".off");
    srs_output po = srs_output_path(path);
    srs_decode_options o = {0};
    CHECK(srs_decode_ex(ctx, &zi, &o, &po, NULL) == SRS_OK);
    size_t n;
    unsigned char *text = tu_read_file(path, &n);
    CHECK(text && n > 3 && !memcmp(text, "OFF", 3));
    free(text);
    unlink(path);
    free(path);
    srs_output_free(ctx, &z);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_decode_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "tetrahedron", 3);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_output z = srs_output_dynamic(), d = srs_output_dynamic();
    CHECK(srs_encode(ctx, &in, NULL, &z) == SRS_OK);
    srs_input zi = srs_input_memory(z.data, z.size);
    srs_decode_summary s;
    srs_decode_options o = {0};
    CHECK(srs_decode_ex(NULL, &zi, &o, &d, &s) == SRS_E_ARG);
    CHECK(srs_decode_ex(ctx, NULL, &o, &d, &s) == SRS_E_ARG);
    CHECK(srs_decode_ex(ctx, &zi, &o, NULL, &s) == SRS_E_ARG);
    o.format = SRS_FORMAT_OBJ;
    o.binary = 1;
    CHECK(srs_decode_ex(ctx, &zi, &o, &d, &s) == SRS_E_ARG && d.data == NULL);
    o.binary = 0;
    o.float32 = 1;
    CHECK(srs_decode_ex(ctx, &zi, &o, &d, &s) == SRS_E_ARG && d.data == NULL);
    memset(&o, 0, sizeof o);
    o.format = (srs_format)77;
    CHECK(srs_decode_ex(ctx, &zi, &o, &d, &s) == SRS_E_ARG);
    /* a stream cut inside its base mesh, a damaged header, a container */
    srs_input cut = srs_input_memory(z.data, 40);
    CHECK(srs_decode_ex(ctx, &cut, NULL, &d, &s) == SRS_E_TRUNCATED && d.data == NULL && s.levels == 0);
    unsigned char *bad = malloc(z.size);
    memcpy(bad, z.data, z.size);
    bad[20] ^= 0x40;
    srs_input dam = srs_input_memory(bad, z.size);
    int rc = srs_decode_ex(ctx, &dam, NULL, &d, &s);
    CHECK(rc == SRS_E_CHECKSUM || rc == SRS_E_FORMAT);
    CHECK(d.data == NULL);
    CHECK(srs_decode_ex(ctx, &in, NULL, &d, &s) == SRS_E_KIND);
    free(bad);
    srs_output_free(ctx, &z);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_distance_fields(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "octahedron", 3);
    srs_export_options eo = {0};
    eo.format = SRS_FORMAT_OBJ;
    eo.use_level = 1;
    eo.level = 2;
    srs_output obj = srs_output_dynamic();
    srs_input a = srs_input_memory(srm.data, srm.size);
    CHECK(srs_export(ctx, &a, &eo, &obj) == SRS_OK);
    srs_input b = srs_input_memory(obj.data, obj.size);
    srs_distance_result r;
    CHECK_MSG(srs_distance(ctx, &a, &b, NULL, &r) == SRS_OK, "%s", srs_ctx_message(ctx));
    CHECK(r.srm_a == 1 && r.level_a == 3 && r.srm_b == 0 && r.level_b == 0);
    CHECK(r.vertices_a == 258 && r.faces_a == 512 && r.vertices_b == 66 && r.faces_b == 128);
    CHECK(r.area_a > 0 && r.area_b > 0 && r.area_b < r.area_a * 1.01);
    /* the same as the internal measure of the two flat meshes */
    srs_file *f = open_bytes(ctx, &srm);
    srs_flatmesh ma, mb;
    CHECK(f && srs_file_flatmesh(ctx, f, 3, &ma) == SRS_OK);
    CHECK(srs_mesh_parse(ctx, obj.data, obj.size, SRS_FMT_OBJ, &mb) == SRS_OK);
    srs_surfdist_result ref;
    CHECK(srs_mesh_distance(ctx, &ma, &mb, NULL, &ref) == SRS_OK);
    CHECK(r.rms == ref.rms && r.hausdorff == ref.hausdorff && r.psnr == ref.psnr && r.area_a == ref.area_a &&
          r.area_b == ref.area_b && r.diagonal == ref.diag && r.samples_a == ref.samples_ab);
    srs_flatmesh_free(ctx, &ma);
    srs_flatmesh_free(ctx, &mb);
    srs_file_close(f);
    /* a truncated container names the input */
    srs_input cut = srs_input_memory(srm.data, srm.size - 100);
    CHECK(srs_distance(ctx, &cut, &b, NULL, &r) != SRS_OK);
    CHECK(strstr(srs_ctx_message(ctx), "<memory>") != NULL);
    srs_output_free(ctx, &obj);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_rd(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "octahedron", 4);
    srs_input in = srs_input_memory(srm.data, srm.size);
    const double rates[] = {0.05, 1, 3, 200};
    srs_rd_options o = {0};
    o.rates = rates;
    o.nrates = 4;
    o.samples = 20000;
    srs_rd_summary s;
    CHECK_MSG(srs_rd(ctx, &in, &o, &s) == SRS_OK, "%s", srs_ctx_message(ctx));
    srs_rd_opts ro;
    srs_rd_defaults(&ro);
    ro.rates = rates;
    ro.nrates = 4;
    ro.dist.samples = 20000;
    srs_file *f = open_bytes(ctx, &srm);
    srs_rd_result r;
    CHECK(f && srs_rd_sweep(ctx, f, &ro, &r) == SRS_OK);
    srs_file_close(f);
    CHECK(s.vertices == r.vertices && s.faces == r.faces && s.levels == r.levels && s.diagonal == r.diag);
    CHECK(s.nrates == 4 && s.ncurves == 2 && r.nseries == 2);
    for (unsigned c = 0; c < 2 && c < s.ncurves; c++) {
        CHECK(s.curves[c].optimized == (r.series[c].scheme == SRS_SCHEME_OPTIMIZED));
        CHECK(!strcmp(s.curves[c].scheme, srs_rd_scheme_name(r.series[c].scheme)));
        CHECK(same_report(&s.curves[c].stream, &r.series[c].enc));
        for (size_t i = 0; i < 4; i++) {
            const srs_rd_sample *p = &s.curves[c].samples[i];
            const srs_rd_point *q = &r.series[c].points[i];
            CHECK(p->target_bpv == q->target_bpv && p->bytes == q->bytes && p->bpv == q->bpv);
            CHECK(p->full == q->full && p->decoded == q->decoded && p->planes_done == q->planes_done);
            if (q->decoded)
                CHECK_MSG(p->dist.psnr == q->dist.psnr && p->dist.rms == q->dist.rms &&
                              p->dist.hausdorff == q->dist.hausdorff && p->dist.diagonal == q->dist.diag,
                          "curve %u rate %zu: %.17g vs %.17g", c, i, p->dist.psnr, q->dist.psnr);
            else CHECK(isnan(p->dist.psnr));
        }
        CHECK(!s.curves[c].samples[0].decoded && s.curves[c].samples[3].full);
    }
    srs_rd_result_free(ctx, &r);
    srs_rd_summary_free(ctx, &s);
    CHECK(s.ncurves == 0 && s.curves[0].samples == NULL);
    /* one scheme */
    o.schemes = SRS_RD_OPTIMIZED;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_OK && s.ncurves == 1 && s.curves[0].optimized);
    srs_rd_summary_free(ctx, &s);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

/* The auto curve: at each rate what srs_encode_ex with SRS_ENCODE_SCHEME_AUTO
 * and that budget gives (the same stream's size and choice; its decode
 * measured by srs_distance), one encode per rate. */
static void test_rd_auto(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "octahedron", 4);
    srs_input in = srs_input_memory(srm.data, srm.size);
    const double rates[] = {0.05, 1.5, 4, 200};
    srs_rd_options o = {0};
    o.rates = rates;
    o.nrates = 4;
    o.schemes = SRS_RD_CLASSICAL | SRS_RD_AUTO;
    srs_rd_summary s;
    CHECK_MSG(srs_rd(ctx, &in, &o, &s) == SRS_OK, "%s", srs_ctx_message(ctx));
    CHECK(s.ncurves == 2 && s.curves[0].optimized == 0 && s.curves[1].optimized == -1);
    CHECK(s.ncurves == 2 && !strcmp(s.curves[1].scheme, "auto"));
    for (size_t i = 0; i < 4 && s.ncurves == 2; i++) {
        const srs_rd_sample *p = &s.curves[1].samples[i];
        srs_encode_options eo = {0};
        eo.optimized = SRS_ENCODE_SCHEME_AUTO;
        eo.max_bpv = rates[i];
        srs_output z = srs_output_dynamic();
        srs_encode_summary es;
        int rc = srs_encode_ex(ctx, &in, &eo, &z, &es);
        CHECK_MSG(p->target_bpv == rates[i] && p->decoded == (rc == SRS_OK), "rate %g: rc %d", rates[i], rc);
        if (rc == SRS_OK && p->decoded) {
            CHECK_MSG(p->bytes == z.size && p->optimized == es.optimized && p->fitted_levels == es.fitted_levels,
                      "rate %g: %llu vs %zu bytes", rates[i], (unsigned long long)p->bytes, z.size);
            CHECK(p->full == !es.truncated && p->bytes * 8 <= rates[i] * (double)s.vertices);
            srs_input zi = srs_input_memory(z.data, z.size);
            srs_output d = srs_output_dynamic();
            srs_decode_options dopt = {0};
            dopt.format = SRS_FORMAT_SRM;
            CHECK(srs_decode_ex(ctx, &zi, &dopt, &d, NULL) == SRS_OK);
            srs_input di = srs_input_memory(d.data, d.size);
            srs_distance_result r;
            CHECK(srs_distance(ctx, &in, &di, NULL, &r) == SRS_OK);
            CHECK_MSG(fabs(r.psnr - p->dist.psnr) < 0.05, "rate %g: %.3f vs %.3f dB", rates[i], r.psnr,
                      p->dist.psnr);
            /* one encode per rate at or above the embedded prefix's quality */
            const srs_rd_sample *c = &s.curves[0].samples[i];
            CHECK_MSG(!c->decoded || p->dist.psnr >= c->dist.psnr - 0.05, "rate %g: auto %.3f, prefix %.3f dB",
                      rates[i], p->dist.psnr, c->dist.psnr);
            srs_output_free(ctx, &d);
        } else {
            CHECK(rc == SRS_E_ARG && isnan(p->dist.psnr));
        }
        srs_output_free(ctx, &z);
    }
    CHECK(s.ncurves == 2 && !s.curves[1].samples[0].decoded && s.curves[1].samples[3].full);
    srs_rd_summary_free(ctx, &s);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_rd_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "tetrahedron", 2);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_rd_summary s;
    srs_rd_options o = {0};
    double rates[] = {1, -2};
    CHECK(srs_rd(NULL, &in, &o, &s) == SRS_E_ARG);
    CHECK(srs_rd(ctx, NULL, &o, &s) == SRS_E_ARG);
    CHECK(srs_rd(ctx, &in, &o, NULL) == SRS_E_ARG);
    o.nrates = 2;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG); /* nrates without rates */
    o.rates = rates;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG && s.ncurves == 0);
    o.nrates = 0;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG);
    o.nrates = SRS_RD_RATES_MAX + 1;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG);
    o.nrates = 1;
    o.schemes = 8;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG);
    o.schemes = 0;
    o.use_base_bits = 1;
    o.base_bits = 99;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG);
    o.use_base_bits = 0;
    o.q = -1;
    CHECK(srs_rd(ctx, &in, &o, &s) == SRS_E_ARG);
    o.q = 0;
    /* truncated, damaged, wrong kind */
    srs_input cut = srs_input_memory(srm.data, srm.size / 2);
    CHECK(srs_rd(ctx, &cut, &o, &s) != SRS_OK && s.ncurves == 0);
    srs_output srw = srs_output_dynamic();
    CHECK(srs_forward(ctx, &in, NULL, &srw) == SRS_OK);
    srs_input wi = srs_input_memory(srw.data, srw.size);
    CHECK(srs_rd(ctx, &wi, &o, &s) == SRS_E_KIND);
    srs_input text = srs_input_memory("v 1 2 3\n", 8);
    CHECK(srs_rd(ctx, &text, &o, &s) == SRS_E_FORMAT);
    /* frees accept NULL and empty summaries */
    srs_rd_summary_free(NULL, NULL);
    srs_rd_summary_free(ctx, NULL);
    srs_rd_summary_free(NULL, &s);
    srs_rd_summary_free(ctx, &s);
    srs_output_free(ctx, &srw);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_plot_svg(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const double x[] = {0.5, 1, 2, 4}, y[] = {40, 52, NAN, 70};
    srs_plot_series ps[2] = {{"a <&>", 4, x, y, 0}, {"ref", 3, x, y, 1}};
    srs_svg_series is[2] = {{"a <&>", 4, x, y, 0}, {"ref", 3, x, y, 1}};
    srs_plot_options po = {"Title", "rate", "PSNR", 0, 0, 1, 0};
    srs_svg_plot ip = {"Title", "rate", "PSNR", 0, 0, 1, 0};
    srs_output out = srs_output_dynamic();
    CHECK_MSG(srs_plot_svg(ctx, &po, ps, 2, &out) == SRS_OK, "%s", srs_ctx_message(ctx));
    tu_membuf ref = {0};
    CHECK(srs_svg_write(ctx, &ip, is, 2, tu_membuf_sink(&ref)) == SRS_OK);
    CHECK(same(out.data, out.size, ref.data, ref.len));
    srs_output_free(ctx, &out);
    tu_membuf_free(&ref);
    CHECK(srs_plot_svg(NULL, &po, ps, 2, &out) == SRS_E_ARG);
    CHECK(srs_plot_svg(ctx, NULL, ps, 2, &out) == SRS_E_ARG);
    CHECK(srs_plot_svg(ctx, &po, NULL, 2, &out) == SRS_E_ARG);
    CHECK(srs_plot_svg(ctx, &po, ps, 2, NULL) == SRS_E_ARG);
    CHECK(srs_plot_svg(ctx, &po, ps, SRS_PLOT_MAX_SERIES + 1, &out) == SRS_E_ARG && out.data == NULL);
    srs_plot_series nox = {"x", 3, NULL, y, 0};
    CHECK(srs_plot_svg(ctx, &po, &nox, 1, &out) == SRS_E_ARG && out.data == NULL);
    po.width = 50;
    CHECK(srs_plot_svg(ctx, &po, ps, 2, &out) == SRS_E_ARG && out.data == NULL);
    srs_ctx_free(ctx);
}

/* Allocation N fails (alone, then with every later one), N = 1, 2, ...:
 * srs_rd and srs_decode_ex to OBJ return SRS_E_NOMEM with nothing left
 * allocated and nothing handed out (or, past a best-effort allocation,
 * the fault-free result), until N passes the last allocation and the run
 * equals the fault-free one. */
typedef struct {
    const srs_output *srm, *srz;
    double ref;
} nomem_case;

static int rd_value(srs_ctx *ctx, const nomem_case *c, double *value, int *empty)
{
    srs_input in = srs_input_memory(c->srm->data, c->srm->size);
    const double rates[] = {0.5, 400};
    srs_rd_options o = {0};
    o.rates = rates;
    o.nrates = 2;
    srs_rd_summary s;
    int rc = srs_rd(ctx, &in, &o, &s);
    *empty = s.ncurves == 0 && s.curves[0].samples == NULL;
    *value = rc ? 0 : s.curves[0].samples[1].dist.psnr + s.curves[1].samples[1].dist.rms +
                          (double)s.curves[1].stream.total_bytes + s.diagonal + s.curves[0].samples[0].decoded;
    srs_rd_summary_free(ctx, &s);
    return rc;
}

static int decode_value(srs_ctx *ctx, const nomem_case *c, double *value, int *empty)
{
    srs_input in = srs_input_memory(c->srz->data, c->srz->size);
    srs_decode_options o = {0};
    o.format = SRS_FORMAT_OBJ;
    srs_output out = srs_output_dynamic();
    srs_decode_summary s;
    int rc = srs_decode_ex(ctx, &in, &o, &out, &s);
    *empty = out.data == NULL && s.decisions == 0;
    *value = rc ? 0 : (double)out.size + (double)s.decisions;
    srs_output_free(ctx, &out);
    return rc;
}

static void nomem_loop_of(const char *name, int (*fn)(srs_ctx *, const nomem_case *, double *, int *),
                          nomem_case *c)
{
    srs_ctx *c0 = srs_ctx_create(NULL);
    int e;
    CHECK_MSG(fn(c0, c, &c->ref, &e) == SRS_OK, "%s: %s", name, srs_ctx_message(c0));
    srs_ctx_free(c0);
    CHECK(isfinite(c->ref));
    tf_alloc a;
    tf_alloc_init(&a);
    uint64_t n = 1;
    for (; n < 100000 && !tu_cur_failed; n++) {
        int done = 0;
        for (int sticky = 0; sticky < 2; sticky++) {
            srs_ctx *ctx = tf_ctx(&a);
            double v;
            int empty;
            tf_alloc_arm(&a, n, sticky);
            int rc = fn(ctx, c, &v, &empty);
            uint64_t failures = a.failures;
            tf_alloc_arm(&a, 0, 0);
            if (!failures) {
                CHECK_MSG(rc == SRS_OK && v == c->ref, "%s: N=%llu past the end: %d", name,
                          (unsigned long long)n, rc);
                done = 1;
            } else if (rc == SRS_OK) { /* a best-effort allocation (docs/guide/ROBUSTNESS.md) */
                CHECK_MSG(v == c->ref, "%s: N=%llu: a different result %.17g vs %.17g", name, (unsigned long long)n, v, c->ref);
            } else {
                CHECK_MSG(rc == SRS_E_NOMEM && empty, "%s: N=%llu%s: %d (%s)", name, (unsigned long long)n,
                          sticky ? " sticky" : "", rc, srs_ctx_message(ctx));
            }
            srs_ctx_free(ctx);
            CHECK_MSG(a.live_blocks == 0, "%s: N=%llu: %llu blocks leaked", name, (unsigned long long)n,
                      (unsigned long long)a.live_blocks);
            if (done) break;
        }
        if (done) break;
    }
    tf_alloc_done(&a);
    printf("  %s: %llu allocations\n", name, (unsigned long long)n - 1);
}

static void test_nomem(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = gen_srm(ctx, "tetrahedron", 2);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_output z = srs_output_dynamic();
    CHECK(srs_encode(ctx, &in, NULL, &z) == SRS_OK);
    nomem_case c = {&srm, &z, 0};
    nomem_loop_of("srs_rd", rd_value, &c);
    nomem_loop_of("srs_decode_ex", decode_value, &c);
    srs_output_free(ctx, &z);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_encode_ex);
    RUN(test_encode_errors);
    RUN(test_decode_ex);
    RUN(test_decode_errors);
    RUN(test_distance_fields);
    RUN(test_rd);
    RUN(test_rd_auto);
    RUN(test_rd_errors);
    RUN(test_plot_svg);
    RUN(test_nomem);
    return test_summary();
}
