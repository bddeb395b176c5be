/* test_rd.c -- the SVG plot writer (svg.h) and the rate-distortion sweep
 * (rd.h): ticks, well-formed and escaped SVG with its labels, legend and
 * one marker per finite point; the sweep's prefix sizes, rates,
 * monotone PSNR, agreement with an independent decode + distance, and its
 * argument errors. */
#include "testutil.h"
#include "util.h"

#include "convert/import.h"
#include "convert/export.h"
#include "convert/gen.h"
#include "pass/lift.h"
#include "measure/rd.h"
#include "measure/svg.h"
#include "pass/transform.h"

#include <unistd.h>

/* ---- SVG ------------------------------------------------------------------ */

static void test_ticks(void)
{
    static const double ranges[][2] = {{0, 8}, {43.7, 111.7}, {0.25, 21.3}, {-3, 7}, {1e-7, 3e-7},
                                       {59.9, 60.1}, {-1e6, 1e6}, {100, 101}};
    for (size_t r = 0; r < sizeof ranges / sizeof ranges[0]; r++)
        for (unsigned target = 2; target <= 12; target++) {
            double lo = ranges[r][0], hi = ranges[r][1], first, step;
            unsigned count;
            CHECK(srs_svg_ticks(lo, hi, target, &first, &step, &count) == 0);
            double m = step / pow(10, floor(log10(step) + 1e-12));
            CHECK_MSG(fabs(m - 1) < 1e-9 || fabs(m - 2) < 1e-9 || fabs(m - 2.5) < 1e-9 || fabs(m - 5) < 1e-9,
                      "step %g", step);
            CHECK_MSG(first <= lo + 1e-9 * step && first + (count - 1) * step >= hi - 1e-9 * step,
                      "[%g, %g] step %g x %u does not cover [%g, %g]", first, first + (count - 1) * step, step,
                      count, lo, hi);
            CHECK_NEAR(first / step, round(first / step), 1e-6);
            CHECK_MSG(first > lo - step * (1 + 1e-9), "first %g more than a step below %g", first, lo);
            CHECK_MSG(count >= 2 && count <= 2 * target + 2, "%u ticks for target %u", count, target);
        }
    double f, s;
    unsigned c;
    CHECK(srs_svg_ticks(0, 8, 9, &f, &s, &c) == 0 && f == 0 && s == 1 && c == 9);
    CHECK(srs_svg_ticks(1, 1, 5, &f, &s, &c) == -1);
    CHECK(srs_svg_ticks(2, 1, 5, &f, &s, &c) == -1);
    CHECK(srs_svg_ticks(NAN, 1, 5, &f, &s, &c) == -1);
    CHECK(srs_svg_ticks(0, INFINITY, 5, &f, &s, &c) == -1);
    CHECK(srs_svg_ticks(0, 1, 1, &f, &s, &c) == -1);
}

static size_t count_of(const char *hay, const char *needle)
{
    size_t n = 0;
    for (const char *p = hay; (p = strstr(p, needle)); p += strlen(needle)) n++;
    return n;
}

/* A small XML well-formedness check for what the writer emits: every tag
 * closes in order, attribute values are quoted, and '&' in text or values
 * starts an entity. Returns NULL or what is wrong. */
static const char *xml_check(const char *s)
{
    char stack[64][32];
    int depth = 0, root_seen = 0;
    if (strncmp(s, "<?xml", 5)) return "no XML declaration";
    s = strstr(s, "?>") + 2;
    while (*s) {
        if (*s == '&') {
            const char *e = strchr(s, ';');
            if (!e || e - s > 6 || e == s + 1) return "bare '&'";
            s = e + 1;
            continue;
        }
        if (*s == '>') return "bare '>'";
        if (*s != '<') { s++; continue; }
        if (s[1] == '/') {
            size_t n = strcspn(s + 2, ">");
            if (!depth || n != strlen(stack[depth - 1]) || strncmp(s + 2, stack[depth - 1], n)) return "mismatched end tag";
            depth--;
            s += 3 + n;
            continue;
        }
        size_t n = strcspn(s + 1, " />");
        if (n == 0 || n >= 32) return "bad tag name";
        if (depth == 0 && root_seen) return "content after the root element";
        char name[32];
        memcpy(name, s + 1, n);
        name[n] = 0;
        const char *p = s + 1 + n;
        int quote = 0;
        for (; *p && (quote || (*p != '>' && !(*p == '/' && p[1] == '>'))); p++) {
            if (*p == '"') quote = !quote;
            else if (quote && *p == '<') return "'<' in an attribute value";
        }
        if (!*p) return "unterminated tag";
        if (*p == '/') p += 2;
        else {
            if (depth == 64) return "too deep";
            strcpy(stack[depth++], name);
            p++;
        }
        root_seen = 1;
        s = p;
    }
    return depth ? "unclosed element" : NULL;
}

static char *svg_string(srs_ctx *ctx, const srs_svg_plot *p, const srs_svg_series *s, size_t ns, int *rc)
{
    tu_membuf b = {0};
    *rc = srs_svg_write(ctx, p, s, ns, tu_membuf_sink(&b));
    if (*rc) { tu_membuf_free(&b); return NULL; }
    char *out = malloc(b.len + 1);
    memcpy(out, b.data, b.len);
    out[b.len] = 0;
    tu_membuf_free(&b);
    return out;
}

static void test_svg_document(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    double x0[] = {0.25, 0.5, 1, 2, 4, 8}, y0[] = {43.7, 52.1, 59.7, 67.6, 73.2, 82.7};
    double x1[] = {0.5, 1, 2, NAN, 6, 8}, y1[] = {50, 59.3, 67.5, 70, INFINITY, 82};
    srs_svg_series s[3] = {{"srstream classical", 6, x0, y0, 0},
                           {"optimized <&> \"q\"", 6, x1, y1, 0},
                           {"Draco", 0, NULL, NULL, 1}};
    srs_svg_plot p = {"R&D: bunny <octa6>", "rate (bpv)", "PSNR (dB)", 0, 0, 1, 0};
    int rc;
    char *svg = svg_string(ctx, &p, s, 3, &rc);
    CHECK_MSG(rc == 0 && svg, "%s", srs_ctx_message(ctx));
    if (!svg) { srs_ctx_free(ctx); return; }
    const char *bad = xml_check(svg);
    CHECK_MSG(!bad, "%s", bad);
    CHECK(strstr(svg, "<svg xmlns=\"http://www.w3.org/2000/svg\"") != NULL);
    CHECK(strstr(svg, ">R&amp;D: bunny &lt;octa6&gt;</text>") != NULL);
    CHECK(strstr(svg, ">rate (bpv)</text>") != NULL);
    CHECK(strstr(svg, ">PSNR (dB)</text>") != NULL);
    CHECK(strstr(svg, ">srstream classical</text>") != NULL);
    CHECK(strstr(svg, ">optimized &lt;&amp;&gt; &quot;q&quot;</text>") != NULL);
    CHECK(strstr(svg, ">Draco</text>") != NULL);
    /* series 0 uses circles: 6 points + its legend entry; series 1 squares:
     * 4 finite points + legend (the NaN and the inf are not drawn), plus
     * the plot frame and the legend box */
    CHECK_MSG(count_of(svg, "<circle") == 7, "%zu circles", count_of(svg, "<circle"));
    CHECK_MSG(count_of(svg, "<rect x=") == 5 + 2, "%zu rects", count_of(svg, "<rect x="));
    /* the non-finite points break series 1's line: two sub-paths */
    const char *g1 = strstr(svg, "data-label=\"optimized");
    CHECK(g1 != NULL);
    if (g1) {
        const char *d = strstr(g1, " d=\""), *e = d ? strchr(d + 4, '"') : NULL;
        size_t moves = 0;
        for (const char *q = d; q && q < e; q++) moves += *q == 'M';
        CHECK_MSG(moves == 2, "%zu sub-paths", moves);
    }
    /* x axis from 0 (x_from_zero) and tick labels present */
    CHECK(strstr(svg, ">0</text>") != NULL);
    CHECK(strstr(svg, ">8</text>") != NULL);
    CHECK(strstr(svg, "stroke-dasharray") != NULL); /* the dashed series' legend line */
    free(svg);

    /* no series, no title: still a valid, empty plot */
    srs_svg_plot q = {NULL, NULL, NULL, 400, 300, 0, 0};
    svg = svg_string(ctx, &q, NULL, 0, &rc);
    CHECK(rc == 0 && svg && !xml_check(svg) && !strstr(svg, "<title>"));
    free(svg);
    srs_ctx_free(ctx);
}

static void test_svg_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    double x[] = {1, 2}, y[] = {3, 4};
    srs_svg_series s[SRS_SVG_MAX_SERIES + 1];
    for (int k = 0; k <= SRS_SVG_MAX_SERIES; k++) s[k] = (srs_svg_series){"s", 2, x, y, 0};
    srs_svg_plot p = {"t", "x", "y", 0, 0, 0, 0};
    tu_membuf b = {0};
    CHECK(srs_svg_write(ctx, &p, s, SRS_SVG_MAX_SERIES + 1, tu_membuf_sink(&b)) == SRS_E_ARG);
    CHECK(srs_svg_write(ctx, &p, s, SRS_SVG_MAX_SERIES, tu_membuf_sink(&b)) == 0);
    b.len = 0;
    srs_svg_series nox = {"s", 2, NULL, y, 0};
    CHECK(srs_svg_write(ctx, &p, &nox, 1, tu_membuf_sink(&b)) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "series 0") != NULL);
    p.width = 100;
    CHECK(srs_svg_write(ctx, &p, s, 1, tu_membuf_sink(&b)) == SRS_E_ARG);
    CHECK(b.len == 0); /* nothing written on failure */
    tu_membuf_free(&b);
    srs_ctx_free(ctx);
}

/* ---- the sweep ---------------------------------------------------------- */

static srs_file *gen_file(srs_ctx *ctx, const char *base, unsigned levels)
{
    srs_gen_params gp;
    tu_gen_params(&gp, base, levels);
    gp.amplitude = 0.02;
    return tu_gen_file(ctx, &gp, NULL);
}

/* The default sweep options with the given rates. */
static srs_rd_opts rd_opts(const double *rates, size_t n)
{
    srs_rd_opts o;
    srs_rd_defaults(&o);
    o.rates = rates;
    o.nrates = n;
    return o;
}

/* PSNR of the first `bytes` of a stream, decoded and measured without rd.c. */
static double independent_psnr(srs_ctx *ctx, srs_file *f, int scheme, uint64_t bytes)
{
    tu_membuf srz = {0}, ply = {0};
    srs_flatmesh a = {0}, b = {0};
    srs_surfdist_result r;
    double psnr = NAN;
    unsigned N = srs_file_desc(f)->levels;
    if (srs_codec_encode_file(ctx, f, scheme, NULL, tu_membuf_sink(&srz), NULL) == 0 && bytes <= srz.len &&
        srs_codec_decode_mesh(ctx, srz.data, bytes, NULL, N,
                              &(srs_export_opts){.format = SRS_FMT_PLY, .binary = 1, .ply_float64 = 1},
                              tu_membuf_sink(&ply), NULL) == 0 &&
        srs_mesh_parse(ctx, ply.data, ply.len, SRS_FMT_PLY, &b) == 0 && srs_file_flatmesh(ctx, f, N, &a) == 0 &&
        srs_mesh_distance(ctx, &a, &b, NULL, &r) == 0)
        psnr = r.psnr;
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    tu_membuf_free(&srz);
    tu_membuf_free(&ply);
    return psnr;
}

static void check_series(const srs_rd_result *r, const double *rates, size_t n, int s)
{
    const srs_rd_series *se = &r->series[s];
    double prev = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        const srs_rd_point *p = &se->points[i];
        uint64_t want = (uint64_t)floor(rates[i] * (double)r->vertices / 8);
        if (want > se->enc.total_bytes) want = se->enc.total_bytes;
        CHECK_MSG(p->bytes == want, "%s rate %g: %llu bytes, expected %llu", srs_rd_scheme_name(se->scheme),
                  rates[i], (unsigned long long)p->bytes, (unsigned long long)want);
        CHECK(p->target_bpv == rates[i]);
        CHECK_NEAR(p->bpv, 8.0 * (double)p->bytes / (double)r->vertices, 1e-12);
        CHECK(p->full == (p->bytes == se->enc.total_bytes));
        CHECK(p->decoded == (p->bytes >= se->enc.header_bytes + se->enc.base_bytes));
        if (!p->decoded) { CHECK(isnan(p->dist.psnr)); continue; }
        CHECK_NEAR(p->dist.diag, r->diag, 1e-12 * r->diag);
        /* the coder's vertex error never grows with the prefix; the sampled
         * surface distance follows it to within sampling noise */
        CHECK_MSG(p->dist.psnr >= prev - 0.05, "%s: %.3f dB at %g bpv after %.3f dB",
                  srs_rd_scheme_name(se->scheme), p->dist.psnr, p->bpv, prev);
        CHECK(p->dist.hausdorff >= p->dist.rms);
        prev = p->dist.psnr;
    }
}

static void test_rd_sweep(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "octahedron", 5);
    CHECK_MSG(f != NULL, "%s", srs_ctx_message(ctx));
    if (!f) { srs_ctx_free(ctx); return; }
    /* 0.1 bpv of 4098 vertices = 51 bytes: inside the header */
    static const double rates[] = {0.1, 1, 2, 4, 8, 16, 1000};
    size_t n = sizeof rates / sizeof rates[0];
    srs_rd_opts o = rd_opts(rates, n);
    srs_rd_result r;
    int rc = srs_rd_sweep(ctx, f, &o, &r);
    CHECK_MSG(rc == 0, "%s", srs_ctx_message(ctx));
    if (rc) { srs_file_close(f); srs_ctx_free(ctx); return; }
    CHECK(r.vertices == 4098 && r.faces == 8192 && r.levels == 5 && r.nrates == n && r.nseries == 2);
    CHECK(r.series[0].scheme == SRS_SCHEME_CLASSICAL && r.series[1].scheme == SRS_SCHEME_OPTIMIZED);
    double diag;
    CHECK(srs_geometry_diag(ctx, f, &diag) == 0 && r.diag == diag);
    for (int s = 0; s < 2; s++) {
        check_series(&r, rates, n, s);
        const srs_rd_point *first = &r.series[s].points[0], *last = &r.series[s].points[n - 1];
        CHECK(!first->decoded);
        CHECK(last->full && last->decoded);
        /* the whole stream at the default q = diag / 2^16 */
        CHECK_MSG(last->dist.psnr > 90, "full stream %.2f dB", last->dist.psnr);
        /* the sweep measures what an independent decode of the same prefix gives */
        const srs_rd_point *mid = &r.series[s].points[2];
        CHECK(mid->decoded && !mid->full);
        double ind = independent_psnr(ctx, f, r.series[s].scheme, mid->bytes);
        CHECK_MSG(ind == mid->dist.psnr, "%s at %llu bytes: %.6f vs independent %.6f",
                  srs_rd_scheme_name(r.series[s].scheme), (unsigned long long)mid->bytes, mid->dist.psnr, ind);
    }
    srs_rd_result_free(ctx, &r);
    CHECK(r.nseries == 0);
    srs_rd_result_free(ctx, &r); /* twice: no-op */

    /* one scheme, defaults for the rates */
    srs_rd_opts one;
    srs_rd_defaults(&one);
    one.schemes[0] = SRS_SCHEME_CLASSICAL;
    one.nschemes = 1;
    one.rates = NULL;
    one.nrates = 0;
    CHECK(srs_rd_sweep(ctx, f, &one, &r) == 0);
    const double *def;
    size_t nd = srs_rd_default_rates(&def);
    CHECK(nd == 9 && def[0] == 0.25 && def[8] == 8);
    CHECK(r.nseries == 1 && r.nrates == nd);
    if (r.nseries == 1) check_series(&r, def, nd, 0);
    srs_rd_result_free(ctx, &r);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

static void test_rd_open_mesh(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "disk", 3);
    CHECK_MSG(f != NULL, "%s", srs_ctx_message(ctx));
    if (!f) { srs_ctx_free(ctx); return; }
    static const double rates[] = {2, 4, 8, 12, 100};
    srs_rd_opts o = rd_opts(rates, 5);
    srs_rd_result r;
    CHECK_MSG(srs_rd_sweep(ctx, f, &o, &r) == 0, "%s", srs_ctx_message(ctx));
    for (unsigned s = 0; s < r.nseries; s++) {
        check_series(&r, rates, 5, (int)s);
        CHECK(r.series[s].points[4].full && r.series[s].points[4].dist.psnr > 90);
    }
    srs_rd_result_free(ctx, &r);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

static void test_rd_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = gen_file(ctx, "tetrahedron", 2);
    CHECK(f != NULL);
    if (!f) { srs_ctx_free(ctx); return; }
    srs_rd_result r;
    srs_rd_opts o;
    double bad[3] = {1, 0, 2};
    srs_rd_defaults(&o);
    o.rates = bad;
    o.nrates = 3;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG && r.nseries == 0 && r.nrates == 0);
    CHECK(strstr(srs_ctx_message(ctx), "rate 2") != NULL);
    bad[1] = NAN;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG);
    bad[1] = INFINITY;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG);
    static double many[SRS_RD_MAX_RATES + 1];
    for (int i = 0; i <= SRS_RD_MAX_RATES; i++) many[i] = 1 + i;
    o.rates = many;
    o.nrates = SRS_RD_MAX_RATES + 1;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG);
    srs_rd_defaults(&o);
    o.schemes[1] = SRS_SCHEME_CLASSICAL;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG && strstr(srs_ctx_message(ctx), "twice"));
    o.schemes[1] = 99;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG);
    o.nschemes = SRS_RD_MAX_SCHEMES + 1;
    CHECK(srs_rd_sweep(ctx, f, &o, &r) == SRS_E_ARG);
    /* a wavelet file is not a mesh to measure */
    tu_membuf srw = {0};
    srs_transform_opts to = srs_transform_defaults();
    CHECK(srs_transform_forward(ctx, f, tu_membuf_sink(&srw), &to, NULL) == 0);
    srs_file *w;
    CHECK(tu_open_temp(ctx, srw.data, srw.len, NULL, &w) == 0);
    if (w) CHECK(srs_rd_sweep(ctx, w, NULL, &r) == SRS_E_KIND && r.nseries == 0);
    srs_file_close(w);
    tu_membuf_free(&srw);
    CHECK(strcmp(srs_rd_scheme_name(SRS_SCHEME_OPTIMIZED), "optimized") == 0);
    CHECK(strcmp(srs_rd_scheme_name(7), "?") == 0);
    srs_file_close(f);
    srs_ctx_free(ctx);
}

/* The real remesh of ../shared/data: the curve is finite and monotone. */
static void test_rd_bunny(void)
{
    char p[512];
    if (!test_data_path(p, sizeof p, "bunny-octa6.off")) SKIP("../shared/data not found (set SRS_DATA)");
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m = {0, 0, NULL, NULL, 0};
    int rc = tu_parse_file(ctx, p, &m);
    if (rc == -1) { srs_ctx_free(ctx); SKIP("%s not readable", p); }
    CHECK(rc == 0);
    tu_membuf srm = {0};
    srs_import_opts io = {0, 8, 0, 0, 0};
    CHECK_MSG(srs_import_flatmesh(ctx, &m, &io, tu_membuf_sink(&srm), NULL) == 0, "%s", srs_ctx_message(ctx));
    srs_file *f;
    CHECK(tu_open_temp(ctx, srm.data, srm.len, NULL, &f) == 0);
    if (f) {
        static const double rates[] = {1, 2, 4, 8};
        srs_rd_opts o = rd_opts(rates, 4);
        srs_rd_result r;
        CHECK_MSG(srs_rd_sweep(ctx, f, &o, &r) == 0, "%s", srs_ctx_message(ctx));
        CHECK(r.vertices == 16386 && r.nseries == 2);
        for (unsigned s = 0; s < r.nseries; s++) {
            check_series(&r, rates, 4, (int)s);
            for (int i = 0; i < 4; i++) CHECK(r.series[s].points[i].decoded && isfinite(r.series[s].points[i].dist.psnr));
        }
        srs_rd_result_free(ctx, &r);
    }
    srs_file_close(f);
    tu_membuf_free(&srm);
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_ticks);
    RUN(test_svg_document);
    RUN(test_svg_errors);
    RUN(test_rd_sweep);
    RUN(test_rd_open_mesh);
    RUN(test_rd_errors);
    RUN(test_rd_bunny);
    return test_summary();
}
