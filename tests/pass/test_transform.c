/* test_transform.c -- whole-mesh forward / inverse through .srm and .srw files. */
#include "testutil.h"
#include "util.h"

#include "convert/import.h"
#include "convert/gen.h"
#include "io/meshio.h"
#include "pass/transform.h"
#include "mesh/patchorder.h"
#include "core/testing.h"

#include <unistd.h>

static int gen_mem(srs_ctx *ctx, const char *base, unsigned levels, int refine, int zstd,
                   tu_membuf *out)
{
    srs_gen_params p;
    tu_gen_displaced(&p, base, levels, refine, 7);
    p.zstd_level = zstd;
    return srs_gen_write(ctx, &p, tu_membuf_sink(out));
}

typedef int (*transform_fn)(srs_ctx *, srs_file *, srs_sink, const srs_transform_opts *,
                            srs_transform_report *);

/* fn (forward or inverse) of `in`, a container in memory, into out; SRS code */
static int transform_mem(srs_ctx *ctx, transform_fn fn, const tu_membuf *in, const srs_transform_opts *o,
                         tu_membuf *out)
{
    srs_file *f = tu_open_membuf(ctx, in);
    if (!f) return srs_ctx_error(ctx) ? srs_ctx_error(ctx) : SRS_E_IO;
    int rc = fn(ctx, f, tu_membuf_sink(out), o, NULL);
    srs_file_close(f);
    return rc;
}

static int forward_mem(srs_ctx *ctx, const tu_membuf *in, const srs_transform_opts *o, tu_membuf *out)
{
    return transform_mem(ctx, srs_transform_forward, in, o, out);
}

static int inverse_mem(srs_ctx *ctx, const tu_membuf *in, const srs_transform_opts *o, tu_membuf *out)
{
    return transform_mem(ctx, srs_transform_inverse, in, o, out);
}

/* The largest |coefficient| of levels lo..hi of a wavelet file, level j's
 * relative to diag / 2^(hi - j) (coefficients halve per finer level). */
static double worst_coef(srs_file *fw, unsigned lo, unsigned hi, double diag)
{
    const srs_basemesh *m = srs_file_mesh(fw);
    double worst = 0;
    for (unsigned j = lo; j <= hi; j++) {
        uint64_t c = srs_level_new_count(m, j);
        double *cf = malloc(c * 24), mx = 0;
        CHECK(srs_file_read(fw, j, 0, c, cf) == SRS_OK);
        for (uint64_t k = 0; k < 3 * c; k++) mx = fabs(cf[k]) > mx ? fabs(cf[k]) : mx;
        mx /= diag * (double)(1u << (hi - j));
        if (mx > worst) worst = mx;
        free(cf);
    }
    return worst;
}

/* max |a - b| over all records of two geometry files, relative to a's diagonal */
static double rel_error(srs_ctx *ctx, const tu_membuf *a, const tu_membuf *b)
{
    srs_file *fa = tu_open_membuf(ctx, a), *fb = tu_open_membuf(ctx, b);
    double err = INFINITY;
    if (fa && fb && srs_file_desc(fa)->levels == srs_file_desc(fb)->levels) {
        uint64_t na, nb;
        double *xa = tu_read_all_records(fa, &na), *xb = tu_read_all_records(fb, &nb);
        if (xa && xb && na == nb) {
            err = 0;
            for (uint64_t i = 0; i < 3 * na; i++) {
                double e = fabs(xa[i] - xb[i]);
                if (e > err || e != e) err = e;
            }
            err /= tu_bbox_diag(xa, na);
        }
        free(xa);
        free(xb);
    }
    srs_file_close(fa);
    srs_file_close(fb);
    return err;
}

static const char *bases[] = {"tetrahedron", "octahedron", "icosahedron", "torus", "disk",
                              "bipyramid:3", "bipyramid:5", "bipyramid:7", "bipyramid:8",
                              "bipyramid:9", "bipyramid:10", "bipyramid:11", "bipyramid:12", NULL};

/* ---- tests ------------------------------------------------------------------- */

/* forward then inverse reproduces the input: closed, open, genus 1, valences 3..12 */
static void test_roundtrip(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int i = 0; bases[i]; i++) {
        tu_membuf a = {0}, w = {0}, b = {0};
        unsigned levels = strncmp(bases[i], "bipyramid", 9) ? 5 : 3;
        int rc = gen_mem(ctx, bases[i], levels, SRS_REFINE_LINEAR, 0, &a);
        if (!rc) rc = forward_mem(ctx, &a, NULL, &w);
        if (!rc) rc = inverse_mem(ctx, &w, NULL, &b);
        CHECK_MSG(rc == SRS_OK, "%s: %s", bases[i], srs_ctx_message(ctx));
        double e = rc ? INFINITY : rel_error(ctx, &a, &b);
        CHECK_MSG(e <= 1e-12, "%s: error %g of the diagonal", bases[i], e);
        tu_membuf_free(&a), tu_membuf_free(&w), tu_membuf_free(&b);
    }
    /* 0 and 1 levels: the base alone, one lifting step */
    for (unsigned levels = 0; levels <= 1; levels++) {
        tu_membuf a = {0}, w = {0}, b = {0};
        int rc = gen_mem(ctx, "icosahedron", levels, SRS_REFINE_LINEAR, 0, &a);
        if (!rc) rc = forward_mem(ctx, &a, NULL, &w);
        if (!rc) rc = inverse_mem(ctx, &w, NULL, &b);
        CHECK_MSG(rc == SRS_OK, "%u levels: %s", levels, srs_ctx_message(ctx));
        CHECK(rel_error(ctx, &a, &b) <= 1e-12);
        tu_membuf_free(&a), tu_membuf_free(&w), tu_membuf_free(&b);
    }
    srs_ctx_free(ctx);
}

/* the .srw holds what transform.h says: wavelet kind, float64, classical params */
static void test_srw_layout(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, w = {0};
    CHECK(gen_mem(ctx, "icosahedron", 4, SRS_REFINE_LINEAR, 0, &a) == SRS_OK);
    CHECK(forward_mem(ctx, &a, NULL, &w) == SRS_OK);
    srs_file *f = tu_open_membuf(ctx, &w);
    CHECK(f != NULL);
    if (f) {
        const srs_container_desc *d = srs_file_desc(f);
        CHECK(d->kind == SRS_KIND_WAVELET && d->scalar == 8 && d->levels == 4);
        for (unsigned j = 1; j <= 4; j++) {
            double p[SRS_LEVEL_PARAMS_MAX];
            unsigned n;
            srs_lift_params lp;
            CHECK(srs_file_level_params(f, j, p, &n) == SRS_OK);
            CHECK(srs_lift_params_unpack(ctx, j, p, n, &lp) == SRS_OK);
            CHECK(lp.scheme == SRS_SCHEME_CLASSICAL && lp.gamma == 0.75);
        }
        CHECK(srs_file_verify(f) == SRS_OK);
        srs_file_close(f);
    }
    tu_membuf_free(&a), tu_membuf_free(&w);
    srs_ctx_free(ctx);
}

/* Butterfly-subdivided meshes have classical coefficients at rounding level
 * at every level (positions at level j carry the gain 2^(N-j)). */
static void test_butterfly_zero(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *b2[] = {"octahedron", "icosahedron", "torus", "disk", "bipyramid:3", "bipyramid:9",
                        NULL};
    for (int i = 0; b2[i]; i++) {
        tu_membuf a = {0}, w = {0};
        unsigned N = 5;
        int rc = gen_mem(ctx, b2[i], N, SRS_REFINE_BUTTERFLY, 0, &a);
        if (!rc) rc = forward_mem(ctx, &a, NULL, &w);
        CHECK_MSG(rc == SRS_OK, "%s: %s", b2[i], srs_ctx_message(ctx));
        srs_file *fa = tu_open_membuf(ctx, &a), *fw = tu_open_membuf(ctx, &w);
        if (!fa || !fw) { CHECK(0); continue; }
        uint64_t n;
        double *x = tu_read_all_records(fa, &n);
        double worst = worst_coef(fw, 1, N, tu_bbox_diag(x, n));
        CHECK_MSG(worst <= 1e-12, "%s: coefficient %g of the diagonal", b2[i], worst);
        printf("  %s: largest coefficient %.3g of the (scaled) diagonal\n", b2[i], worst);
        /* and linear refinement has real detail: the check can fail */
        tu_membuf l = {0}, lw = {0};
        CHECK(gen_mem(ctx, b2[i], 3, SRS_REFINE_LINEAR, 0, &l) == SRS_OK);
        CHECK(forward_mem(ctx, &l, NULL, &lw) == SRS_OK);
        srs_file *fl = tu_open_membuf(ctx, &lw);
        if (fl) {
            uint64_t c = srs_level_new_count(srs_file_mesh(fl), 3);
            double *cf = malloc(c * 24), mx = 0;
            CHECK(srs_file_read(fl, 3, 0, c, cf) == SRS_OK);
            for (uint64_t k = 0; k < 3 * c; k++) mx = fabs(cf[k]) > mx ? fabs(cf[k]) : mx;
            CHECK(mx > 1e-6);
            free(cf);
            srs_file_close(fl);
        }
        tu_membuf_free(&l), tu_membuf_free(&lw);
        free(x);
        srs_file_close(fa);
        srs_file_close(fw);
        tu_membuf_free(&a), tu_membuf_free(&w);
    }
    srs_ctx_free(ctx);
}

/* -T 1, 2, 3: byte-identical .srw and .srm; compressed input and spilled
 * working arrays change nothing either */
static void test_identical_outputs(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, az = {0}, ref = {0}, iref = {0};
    CHECK(gen_mem(ctx, "disk", 5, SRS_REFINE_LINEAR, 0, &a) == SRS_OK);
    CHECK(gen_mem(ctx, "disk", 5, SRS_REFINE_LINEAR, 3, &az) == SRS_OK);
    CHECK(a.len != az.len); /* really compressed */
    CHECK(forward_mem(ctx, &a, NULL, &ref) == SRS_OK);
    CHECK(inverse_mem(ctx, &ref, NULL, &iref) == SRS_OK);
    for (int t = 2; t <= 3; t++) {
        tu_membuf w = {0}, b = {0};
        srs_ctx_set_threads(ctx, t);
        CHECK(forward_mem(ctx, &a, NULL, &w) == SRS_OK);
        CHECK_MSG(w.len == ref.len && memcmp(w.data, ref.data, w.len) == 0, "forward T=%d differs", t);
        CHECK(inverse_mem(ctx, &ref, NULL, &b) == SRS_OK);
        CHECK_MSG(b.len == iref.len && memcmp(b.data, iref.data, b.len) == 0, "inverse T=%d differs", t);
        tu_membuf_free(&w), tu_membuf_free(&b);
    }
    srs_ctx_set_threads(ctx, 1);
    tu_membuf wz = {0}, ws = {0}, bs = {0};
    CHECK(forward_mem(ctx, &az, NULL, &wz) == SRS_OK);
    CHECK(wz.len == ref.len && memcmp(wz.data, ref.data, wz.len) == 0);
    srs_transform_opts o = srs_transform_defaults();
    srs_testing_set_force_spill(ctx, 1);
    CHECK(forward_mem(ctx, &a, &o, &ws) == SRS_OK);
    CHECK(ws.len == ref.len && memcmp(ws.data, ref.data, ws.len) == 0);
    CHECK(inverse_mem(ctx, &ref, &o, &bs) == SRS_OK);
    CHECK(bs.len == iref.len && memcmp(bs.data, iref.data, bs.len) == 0);
    srs_testing_set_force_spill(ctx, 0);
    /* a budget too small for anything spills every array, same bytes */
    srs_limits lim = srs_ctx_limits(ctx);
    lim.mem_budget = 1024;
    srs_ctx_set_limits(ctx, &lim);
    tu_membuf wb = {0};
    srs_file *f = tu_open_membuf(ctx, &a);
    srs_transform_report rep;
    CHECK(f && srs_transform_forward(ctx, f, tu_membuf_sink(&wb), NULL, &rep) == SRS_OK);
    CHECK(rep.spills >= 4 && rep.peak_file > rep.peak_ram);
    CHECK(wb.len == ref.len && memcmp(wb.data, ref.data, wb.len) == 0);
    srs_file_close(f);
    tu_membuf_free(&a), tu_membuf_free(&az), tu_membuf_free(&ref), tu_membuf_free(&iref);
    tu_membuf_free(&wz), tu_membuf_free(&ws), tu_membuf_free(&bs), tu_membuf_free(&wb);
    srs_ctx_free(ctx);
}

/* the wrong kind of file is SRS_E_KIND in both directions */
static void test_kind(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, w = {0}, x = {0};
    CHECK(gen_mem(ctx, "tetrahedron", 2, SRS_REFINE_LINEAR, 0, &a) == SRS_OK);
    CHECK(forward_mem(ctx, &a, NULL, &w) == SRS_OK);
    CHECK(inverse_mem(ctx, &a, NULL, &x) == SRS_E_KIND);
    CHECK(strstr(srs_ctx_message(ctx), "wavelet") != NULL);
    CHECK(x.len == 0);
    CHECK(forward_mem(ctx, &w, NULL, &x) == SRS_E_KIND);
    CHECK(x.len == 0);
    srs_transform_opts o = srs_transform_defaults();
    o.scalar = 2;
    CHECK(inverse_mem(ctx, &w, &o, &x) == SRS_E_ARG);
    tu_membuf_free(&a), tu_membuf_free(&w), tu_membuf_free(&x);
    srs_ctx_free(ctx);
}

/* inverse --f32: the float conversion of the f64 result */
static void test_f32_output(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, w = {0}, b8 = {0}, b4 = {0};
    CHECK(gen_mem(ctx, "octahedron", 4, SRS_REFINE_LINEAR, 0, &a) == SRS_OK);
    CHECK(forward_mem(ctx, &a, NULL, &w) == SRS_OK);
    srs_transform_opts o = srs_transform_defaults();
    CHECK(inverse_mem(ctx, &w, &o, &b8) == SRS_OK);
    o.scalar = 4;
    CHECK(inverse_mem(ctx, &w, &o, &b4) == SRS_OK);
    srs_file *f8 = tu_open_membuf(ctx, &b8), *f4 = tu_open_membuf(ctx, &b4);
    CHECK(f8 && f4 && srs_file_desc(f4)->scalar == 4);
    if (f8 && f4) {
        const srs_basemesh *m = srs_file_mesh(f8);
        uint64_t c = srs_level_new_count(m, 4), bad = 0;
        double *x8 = malloc(c * 24), *x4 = malloc(c * 24);
        CHECK(srs_file_read(f8, 4, 0, c, x8) == SRS_OK && srs_file_read(f4, 4, 0, c, x4) == SRS_OK);
        for (uint64_t i = 0; i < 3 * c; i++) bad += (double)(float)x8[i] != x4[i];
        CHECK(bad == 0);
        free(x8), free(x4);
    }
    srs_file_close(f8), srs_file_close(f4);
    tu_membuf_free(&a), tu_membuf_free(&w), tu_membuf_free(&b8), tu_membuf_free(&b4);
    srs_ctx_free(ctx);
}

/* Copies geometry file `in` adding a permuted original-index section. */
static int with_orig_index(srs_ctx *ctx, const tu_membuf *in, tu_membuf *out, uint64_t **idx_out)
{
    srs_file *f = tu_open_membuf(ctx, in);
    if (!f) return SRS_E_IO;
    const srs_basemesh *m = srs_file_mesh(f);
    srs_container_desc d = *srs_file_desc(f);
    unsigned N = d.levels;
    uint64_t n;
    double *x = tu_read_all_records(f, &n);
    uint64_t *idx = malloc(n * sizeof *idx);
    for (uint64_t i = 0; i < n; i++) idx[i] = (i * 7919 + 13) % n; /* n is not a multiple of 7919 */
    srs_writer *w = NULL;
    int rc = srs_writer_open(ctx, tu_membuf_sink(out), &d, m, &w);
    uint64_t k = m->nv;
    for (unsigned l = 1; l <= N && !rc; l++) {
        uint64_t c = srs_level_new_count(m, l);
        rc = srs_writer_level_begin(w, l);
        if (!rc) rc = srs_writer_put(w, x + 3 * k, c);
        if (!rc) rc = srs_writer_level_end(w);
        k += c;
    }
    if (!rc) rc = srs_writer_orig_index(w, idx, n);
    if (!rc) rc = srs_writer_meta(w, "producer", "test_transform");
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    srs_file_close(f);
    free(x);
    *idx_out = idx;
    return rc;
}

/* the original-index section and meta pass through forward and inverse */
static void test_orig_index_passthrough(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, ao = {0}, w = {0}, b = {0};
    uint64_t *idx = NULL;
    CHECK(gen_mem(ctx, "icosahedron", 3, SRS_REFINE_LINEAR, 0, &a) == SRS_OK);
    CHECK(with_orig_index(ctx, &a, &ao, &idx) == SRS_OK);
    CHECK(forward_mem(ctx, &ao, NULL, &w) == SRS_OK);
    CHECK(inverse_mem(ctx, &w, NULL, &b) == SRS_OK);
    srs_file *fw = tu_open_membuf(ctx, &w), *fb = tu_open_membuf(ctx, &b);
    CHECK(fw && fb);
    if (fw && fb) {
        uint64_t n = srs_level_vertex_count(srs_file_mesh(fb), 3);
        uint64_t *o1 = malloc(n * 8), *o2 = malloc(n * 8);
        CHECK(srs_file_has_orig_index(fw) && srs_file_has_orig_index(fb));
        CHECK(srs_file_orig_index(fw, 0, n, o1) == SRS_OK);
        CHECK(srs_file_orig_index(fb, 0, n, o2) == SRS_OK);
        CHECK(memcmp(o1, idx, n * 8) == 0 && memcmp(o2, idx, n * 8) == 0);
        const char *p = srs_file_meta(fb, "producer");
        CHECK(p && !strcmp(p, "test_transform"));
        free(o1), free(o2);
    }
    CHECK(rel_error(ctx, &a, &b) <= 1e-12);
    srs_file_close(fw), srs_file_close(fb);
    free(idx);
    tu_membuf_free(&a), tu_membuf_free(&ao), tu_membuf_free(&w), tu_membuf_free(&b);
    srs_ctx_free(ctx);
}

/* visitor of srs_transform_walk: d = c in the frame, counts per level */
typedef struct {
    uint64_t count[8];
    double maxd;
} walk_acc;

static int walk_visit(void *opaque, const srs_basemesh *m, unsigned j, const double *coef,
                      const double *detail, const double *fine)
{
    walk_acc *a = opaque;
    (void)detail, (void)fine, (void)coef;
    if (j < 8) a->count[j] = srs_level_new_count(m, j);
    return j == 3 ? 42 : 0;
}

static void test_walk(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf a = {0}, w = {0};
    CHECK(gen_mem(ctx, "octahedron", 4, SRS_REFINE_LINEAR, 0, &a) == SRS_OK);
    CHECK(forward_mem(ctx, &a, NULL, &w) == SRS_OK);
    srs_file *f = tu_open_membuf(ctx, &w);
    walk_acc acc;
    memset(&acc, 0, sizeof acc);
    CHECK(f && srs_transform_walk(ctx, f, NULL, walk_visit, &acc, NULL) == 42); /* stops at 3 */
    CHECK(acc.count[1] == 12 && acc.count[3] > 0 && acc.count[4] == 0);
    srs_file_close(f);
    tu_membuf_free(&a), tu_membuf_free(&w);
    srs_ctx_free(ctx);
}

/* The inverse reads the coefficients chunk by chunk, keeps d in the fine
 * array and writes the top level through the last coarse array in batches
 * of faces (or an array of its own when one face's records do not fit: a
 * one-triangle base). Its output must equal, bitwise, M^N of the walk,
 * which still keeps each level's coefficients and d in an array of their
 * own, put in file order here. */
typedef struct {
    unsigned N;
    double *mn; /* flat M^N, copied at the last level */
    uint64_t n;
} top_acc;

static int top_visit(void *opaque, const srs_basemesh *m, unsigned j, const double *coef,
                     const double *detail, const double *fine)
{
    top_acc *a = opaque;
    (void)coef, (void)detail;
    if (j != a->N) return 0;
    a->n = srs_level_vertex_count(m, j);
    a->mn = malloc(a->n * 24);
    if (a->mn) memcpy(a->mn, fine, a->n * 24);
    return a->mn ? 0 : SRS_E_NOMEM;
}

static void test_inverse_in_place(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const double tri_pos[] = {0, 0, 0, 1, 0, 0.1, 0.2, 1, 0};
    const uint32_t tri[] = {0, 1, 2};
    const char *names[] = {"one triangle", "tetrahedron", "torus", "disk", "bipyramid:11", NULL};
    for (int i = 0; names[i]; i++)
        for (unsigned N = 1; N <= 4; N++)
            for (unsigned T = 1; T <= 3; T += 2) {
                srs_ctx_set_threads(ctx, T);
                tu_membuf a = {0}, w = {0}, b = {0};
                srs_gen_params p;
                tu_gen_displaced(&p, i ? names[i] : NULL, N, SRS_REFINE_BUTTERFLY, 3);
                if (!i) p.base = NULL, p.base_nv = 3, p.base_nf = 1, p.base_pos = tri_pos, p.base_tri = tri;
                int rc = srs_gen_write(ctx, &p, tu_membuf_sink(&a));
                if (!rc) rc = forward_mem(ctx, &a, NULL, &w);
                if (!rc) rc = inverse_mem(ctx, &w, NULL, &b);
                CHECK_MSG(rc == SRS_OK, "%s, %u levels: %s", names[i], N, srs_ctx_message(ctx));
                srs_file *fw = rc ? NULL : tu_open_membuf(ctx, &w), *fb = rc ? NULL : tu_open_membuf(ctx, &b);
                top_acc acc = {N, NULL, 0};
                CHECK(fw && srs_transform_walk(ctx, fw, NULL, top_visit, &acc, NULL) == SRS_OK);
                long bad = acc.mn ? 0 : 1;
                const srs_basemesh *m = fw ? srs_file_mesh(fw) : NULL;
                for (unsigned l = 0; m && fb && acc.mn && l <= N; l++) {
                    uint64_t c = l ? srs_level_new_count(m, l) : m->nv, k = 0;
                    double *r = malloc(c * 24);
                    CHECK(r && srs_file_read(fb, l, 0, c, r) == SRS_OK);
                    for (uint32_t f = 0; l && f < m->nf; f++) {
                        srs_porder it;
                        srs_gp gp;
                        srs_porder_init(&it, m, l, f);
                        while (srs_porder_next(&it, &gp, 1) == 1) {
                            unsigned sh = N - l;
                            srs_gp q = {gp.f, gp.u << sh, gp.v << sh, gp.w << sh};
                            bad += memcmp(r + 3 * k++, acc.mn + 3 * srs_gp_id(m, N, q), 24) != 0;
                        }
                    }
                    for (uint64_t v = 0; !l && v < c; v++) bad += memcmp(r + 3 * v, acc.mn + 3 * v, 24) != 0;
                    CHECK(!l || k == c);
                    free(r);
                }
                CHECK_MSG(bad == 0, "%s, %u levels, %u threads: %ld records differ", names[i], N, T, bad);
                free(acc.mn);
                srs_file_close(fw), srs_file_close(fb);
                tu_membuf_free(&a), tu_membuf_free(&w), tu_membuf_free(&b);
            }
    srs_ctx_free(ctx);
}

/* real semi-regular meshes made outside the project (importer + transform) */
static void test_shared_data(void)
{
    if (!test_data_dir()) SKIP("no ../shared/data");
    const char *files[] = {"bunny-octa6.off", "bunny-disk3.obj", NULL};
    srs_ctx *ctx = srs_ctx_create(NULL);
    int done = 0;
    for (int i = 0; files[i]; i++) {
        char path[512];
        test_data_path(path, sizeof path, files[i]);
        tu_membuf a = {0}, w = {0}, b = {0};
        int rc = tu_import_file(ctx, path, &a);
        if (rc == -1) continue;
        if (!rc) rc = forward_mem(ctx, &a, NULL, &w);
        if (!rc) rc = inverse_mem(ctx, &w, NULL, &b);
        CHECK_MSG(rc == SRS_OK, "%s: %s", files[i], srs_ctx_message(ctx));
        double e = rc ? INFINITY : rel_error(ctx, &a, &b);
        CHECK_MSG(e <= 1e-12, "%s: error %g of the diagonal", files[i], e);
        printf("  %s: round-trip error %.3g of the diagonal\n", files[i], e);
        done++;
        tu_membuf_free(&a), tu_membuf_free(&w), tu_membuf_free(&b);
    }
    CHECK(done == 2);
    srs_ctx_free(ctx);
}

/* base meshes as OFF text: closed irregular, open with corners */
static const char *oracle_bases[] = {
    /* octahedron (valence 4) */
    "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
    "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n",
    /* a bumpy bipyramid with apexes of valence 7 */
    "OFF\n9 14 0\n1 0 0.1\n0.62 0.78 -0.1\n-0.22 0.97 0.2\n-0.9 0.43 0\n-0.9 -0.43 0.1\n"
    "-0.22 -0.97 -0.2\n0.62 -0.78 0\n0 0 1.3\n0.1 0 -0.9\n"
    "3 0 1 7\n3 1 0 8\n3 1 2 7\n3 2 1 8\n3 2 3 7\n3 3 2 8\n3 3 4 7\n3 4 3 8\n"
    "3 4 5 7\n3 5 4 8\n3 5 6 7\n3 6 5 8\n3 6 0 7\n3 0 6 8\n",
    /* open: a fan of 5 around an interior centre, boundary valences 3 */
    "OFF\n6 5 0\n0 0 0.3\n1 0 0\n0.31 0.95 0.1\n-0.81 0.59 -0.1\n-0.81 -0.59 0.2\n0.31 -0.95 0\n"
    "3 0 1 2\n3 0 2 3\n3 0 3 4\n3 0 4 5\n3 0 5 1\n",
    /* open strip with boundary vertices of valence 2, 3 and 4 */
    "OFF\n8 6 0\n0 0 0\n1 0 0.2\n2 0 0\n3 0 0.1\n0 1 0.3\n1 1 0\n2 1 0.2\n3 1 0\n"
    "3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n",
    NULL};

static const char *argv0;

/* DESIGN §3.1: OpenMesh's ModifiedButterflyT applied N times must come out of
 * our classical forward with coefficients at rounding level. Independent of
 * our stencils: the mesh is subdivided by OpenMesh, then imported (hierarchy
 * recovery) as any flat mesh. */
static void test_openmesh_zero(void)
{
    char oracle[600], dir[512];
    snprintf(dir, sizeof dir, "%s", argv0);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0; else snprintf(dir, sizeof dir, ".");
    snprintf(oracle, sizeof oracle, "%s/oracle_openmesh", dir);
    if (access(oracle, X_OK) != 0) SKIP("%s not built (make oracles)", oracle);
    srs_ctx *ctx = srs_ctx_create(NULL);
    char tdir[] = "/tmp/test_transform-om-XXXXXX";
    if (!mkdtemp(tdir)) { CHECK(0); srs_ctx_free(ctx); return; }
    for (int i = 0; oracle_bases[i]; i++) {
        char in[600], out[600], cmd[2000];
        snprintf(in, sizeof in, "%s/base%d.off", tdir, i);
        snprintf(out, sizeof out, "%s/sub%d.off", tdir, i);
        FILE *fp = fopen(in, "w");
        fputs(oracle_bases[i], fp);
        fclose(fp);
        unsigned N = 4;
        snprintf(cmd, sizeof cmd, "'%s' '%s' %u '%s' >/dev/null 2>&1", oracle, in, N, out);
        CHECK_MSG(system(cmd) == 0, "oracle failed on base %d", i);
        tu_membuf a = {0}, w = {0};
        int rc = tu_import_file(ctx, out, &a);
        if (rc == -1) { CHECK(0); continue; }
        if (!rc) rc = forward_mem(ctx, &a, NULL, &w);
        CHECK_MSG(rc == SRS_OK, "base %d: %s", i, srs_ctx_message(ctx));
        srs_file *fa = rc ? NULL : tu_open_membuf(ctx, &a), *fw = rc ? NULL : tu_open_membuf(ctx, &w);
        if (fa && fw) {
            unsigned L = srs_file_desc(fw)->levels;
            CHECK_MSG(L >= N, "base %d: %u levels recovered", i, L);
            uint64_t n;
            double *x = tu_read_all_records(fa, &n);
            /* the importer may find a deeper hierarchy than ours; only the
             * N levels OpenMesh made must vanish */
            double worst = worst_coef(fw, L - N + 1, L, tu_bbox_diag(x, n));
            CHECK_MSG(worst <= 1e-12, "base %d: coefficient %g of the diagonal", i, worst);
            printf("  OpenMesh base %d: %u levels, largest coefficient %.3g of the diagonal\n", i,
                   L, worst);
            free(x);
        }
        srs_file_close(fa);
        srs_file_close(fw);
        tu_membuf_free(&a), tu_membuf_free(&w);
        unlink(in);
        unlink(out);
    }
    rmdir(tdir);
    srs_ctx_free(ctx);
}

int main(int argc, char **argv)
{
    (void)argc;
    argv0 = argv[0];
    RUN(test_roundtrip);
    RUN(test_inverse_in_place);
    RUN(test_srw_layout);
    RUN(test_butterfly_zero);
    RUN(test_identical_outputs);
    RUN(test_kind);
    RUN(test_f32_output);
    RUN(test_orig_index_passthrough);
    RUN(test_walk);
    RUN(test_shared_data);
    RUN(test_openmesh_zero);
    return test_summary();
}
