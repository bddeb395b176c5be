/* test_progress.c -- the progress contract of every long operation
 * (srs_ctx_set_progress): a spy callback records each call, and for every
 * stage the runs are checked: done never decreases, total stays, a run ends
 * at done == total before the same stage starts again, no run is left open,
 * the calls are few (never one per vertex) and a mesh large enough to
 * matter gets several distinct steps. Set SRS_PROGRESS_TRACE=1 to print the
 * calls. */
#include "testutil.h"

#include "srstream.h"

#include <stdint.h>
#include <time.h>

typedef struct {
    const char *stage;
    uint64_t done, total;
} call;

static struct {
    call *c;
    size_t n, cap;
    int trace;
    int quiet;  /* the checks count failures without reporting them */
    int errors; /* failed checks of check_calls */
} spy;

/* A check of the recorded calls: counted in spy.errors, reported unless quiet. */
#define SPY_CHECK(cond, ...)                                       \
    do {                                                           \
        if (!(cond)) {                                             \
            spy.errors++;                                          \
            if (!spy.quiet) CHECK_MSG(cond, __VA_ARGS__);          \
        }                                                          \
    } while (0)

static void spy_cb(void *opaque, const char *stage, uint64_t done, uint64_t total)
{
    (void)opaque;
    if (spy.trace) {
        struct timespec t;
        clock_gettime(CLOCK_MONOTONIC, &t);
        printf("  progress %.3f %s %llu/%llu\n", (double)t.tv_sec + 1e-9 * (double)t.tv_nsec, stage,
               (unsigned long long)done, (unsigned long long)total);
    }
    if (spy.n == spy.cap) {
        size_t cap = spy.cap ? 2 * spy.cap : 256;
        call *c = realloc(spy.c, cap * sizeof *c);
        if (!c) return;
        spy.c = c;
        spy.cap = cap;
    }
    spy.c[spy.n++] = (call){stage, done, total};
}

static void spy_reset(void) { spy.n = 0; }

/* Most calls of one operation: far below one per vertex of the meshes here. */
enum { MAX_CALLS = 10000 };

/* What one stage did over the recorded calls. */
typedef struct {
    unsigned runs;
    uint64_t most_steps; /* distinct done values of its busiest run */
    uint64_t last_done, last_total; /* its final call */
    uint64_t before_last_done; /* the call before that, in the same run (or the final one) */
} stage_view;

/* Checks every stage's runs; fills *v for `want` (which must have run). */
static void check_calls(const char *op, const char *want, stage_view *v)
{
    SPY_CHECK(spy.n > 0, "%s: no progress at all", op);
    SPY_CHECK(spy.n < MAX_CALLS, "%s: %zu progress calls", op, spy.n);
    int found = 0;
    for (size_t i = 0; i < spy.n; i++) {
        const char *st = spy.c[i].stage;
        SPY_CHECK(st && *st, "%s: call %zu has no stage name", op, i);
        if (!st) continue;
        int seen = 0;
        for (size_t k = 0; k < i && !seen; k++) seen = !strcmp(spy.c[k].stage, st);
        if (seen) continue; /* checked with its first call */
        stage_view s = {0};
        int open = 0;
        uint64_t done = 0, total = 0, steps = 0;
        for (size_t k = i; k < spy.n; k++) {
            const call *c = &spy.c[k];
            if (strcmp(c->stage, st)) continue;
            SPY_CHECK(c->done <= c->total, "%s: %s %llu/%llu", op, st, (unsigned long long)c->done,
                      (unsigned long long)c->total);
            if (!open) {
                s.runs++;
                total = c->total;
                steps = 0;
                s.before_last_done = c->done;
            } else {
                SPY_CHECK(c->total == total, "%s: %s total changed from %llu to %llu within a run", op, st,
                          (unsigned long long)total, (unsigned long long)c->total);
                SPY_CHECK(c->done >= done, "%s: %s went back from %llu to %llu", op, st,
                          (unsigned long long)done, (unsigned long long)c->done);
                s.before_last_done = done;
            }
            if (!open || c->done != done) steps++;
            if (steps > s.most_steps) s.most_steps = steps;
            done = c->done;
            open = c->done < c->total;
            s.last_done = c->done;
            s.last_total = c->total;
        }
        SPY_CHECK(!open, "%s: %s ended at %llu/%llu", op, st, (unsigned long long)s.last_done,
                  (unsigned long long)s.last_total);
        if (want && !strcmp(st, want)) {
            found = 1;
            if (v) *v = s;
        }
    }
    if (want) SPY_CHECK(found, "%s: no \"%s\" stage", op, want);
}

/* Checks the calls and that each stage of `stages` (NULL-terminated) ran
 * with at least min_steps distinct steps in one run. */
static void expect_stages(const char *op, const char *const *stages, uint64_t min_steps)
{
    check_calls(op, NULL, NULL);
    for (size_t i = 0; stages[i]; i++) {
        stage_view v = {0};
        check_calls(op, stages[i], &v);
        CHECK_MSG(v.most_steps >= min_steps, "%s: %s has %llu distinct steps (at least %llu wanted)", op,
                  stages[i], (unsigned long long)v.most_steps, (unsigned long long)min_steps);
    }
}

static srs_ctx *spy_ctx(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_ctx_set_progress(ctx, spy_cb, NULL);
    srs_ctx_set_threads(ctx, 2);
    return ctx;
}

/* A displaced octahedron of 7 levels (65538 vertices, 4.4 MB as OFF text). */
static srs_output gen_mesh(srs_ctx *ctx, unsigned levels)
{
    srs_generate_options g = {0};
    g.levels = levels;
    srs_output out = srs_output_dynamic();
    CHECK_MSG(srs_generate(ctx, &g, &out) == SRS_OK, "%s", srs_ctx_message(ctx));
    return out;
}

enum { LEVELS = 7 };

static void test_generate(void)
{
    srs_ctx *ctx = spy_ctx();
    spy_reset();
    srs_output m = gen_mesh(ctx, LEVELS);
    static const char *const st[] = {"gen vertices", NULL};
    expect_stages("generate", st, 4);
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_import_export(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output m = gen_mesh(ctx, LEVELS);
    srs_input in = srs_input_memory(m.data, m.size);
    const char *fmts[] = {"off", "obj", "ply"};
    for (int k = 0; k < 3; k++) {
        srs_export_options eo = {0};
        eo.format = srs_format_from_name(fmts[k]);
        srs_output text = srs_output_dynamic();
        spy_reset();
        CHECK_MSG(srs_export(ctx, &in, &eo, &text) == SRS_OK, "%s", srs_ctx_message(ctx));
        static const char *const ex[] = {"export elements", NULL};
        expect_stages("export", ex, 3);

        srs_input tin = srs_input_memory(text.data, text.size);
        srs_output srm = srs_output_dynamic();
        spy_reset();
        CHECK_MSG(srs_import(ctx, &tin, eo.format, NULL, &srm) == SRS_OK, "%s %s", fmts[k], srs_ctx_message(ctx));
        static const char *const im[] = {"parse bytes", "import recover", "import vertices", NULL};
        expect_stages(fmts[k], im, 3);
        /* the parse counts the input's bytes */
        stage_view v = {0};
        check_calls(fmts[k], "parse bytes", &v);
        CHECK(v.last_total == text.size && v.runs == 1);
        srs_output_free(ctx, &srm);
        srs_output_free(ctx, &text);
    }
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_transform(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output m = gen_mesh(ctx, LEVELS);
    srs_input in = srs_input_memory(m.data, m.size);
    for (int scheme = 0; scheme < 2; scheme++) {
        srs_transform_options to = {0};
        to.scheme = scheme;
        srs_output w = srs_output_dynamic();
        spy_reset();
        CHECK_MSG(srs_forward(ctx, &in, &to, &w) == SRS_OK, "%s", srs_ctx_message(ctx));
        static const char *const fw[] = {"forward vertices", NULL};
        expect_stages("forward", fw, 5);
        srs_input win = srs_input_memory(w.data, w.size);
        srs_output back = srs_output_dynamic();
        spy_reset();
        CHECK_MSG(srs_inverse(ctx, &win, NULL, &back) == SRS_OK, "%s", srs_ctx_message(ctx));
        static const char *const iv[] = {"inverse vertices", NULL};
        expect_stages("inverse", iv, 5);
        srs_output_free(ctx, &back);
        srs_output_free(ctx, &w);
    }
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_analyze(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output m = gen_mesh(ctx, LEVELS);
    srs_input in = srs_input_memory(m.data, m.size);
    srs_analysis rep;
    spy_reset();
    CHECK_MSG(srs_analyze_mesh(ctx, &in, NULL, &rep) == SRS_OK, "%s", srs_ctx_message(ctx));
    static const char *const st[] = {"analyze classical vertices", "analyze optimized vertices", NULL};
    expect_stages("analyze", st, 5);
    /* the optimized run, the longer one, moves within each level */
    stage_view v = {0};
    check_calls("analyze", "analyze optimized vertices", &v);
    CHECK_MSG(v.most_steps >= 10, "%llu steps", (unsigned long long)v.most_steps);
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* Encode (geometry and wavelet input, with and without a byte budget), then
 * decode the whole stream and a prefix: the plane stage ends at its total,
 * counts bit planes, and its last step before the end is the report's
 * complete planes. */
static void test_codec(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output m = gen_mesh(ctx, LEVELS);
    srs_input in = srs_input_memory(m.data, m.size);
    uint64_t budgets[] = {0, 40000};
    for (int k = 0; k < 2; k++) {
        srs_encode_options eo = {0};
        eo.max_bytes = budgets[k];
        srs_encode_summary es;
        srs_output z = srs_output_dynamic();
        spy_reset();
        CHECK_MSG(srs_encode_ex(ctx, &in, &eo, &z, &es) == SRS_OK, "%s", srs_ctx_message(ctx));
        /* a mesh this small is one block: the block stage only starts and ends */
        static const char *const en[] = {"forward vertices", NULL};
        expect_stages("encode", en, 3);
        stage_view v = {0};
        check_calls("encode", "encode block", &v);
        CHECK(es.truncated == (k == 1));
        /* every block is coded before the rate allocation cuts them, so the
         * stage ends at the summary's blocks with a budget too */
        CHECK_MSG(es.blocks >= 1 && v.last_total == es.blocks && v.last_done == es.blocks, "total %llu, %u blocks",
                  (unsigned long long)v.last_total, es.blocks);
        CHECK(es.layers >= 1);
        CHECK(es.truncated ? es.planes_done < es.planes : es.planes_done == es.planes);

        /* the whole stream, then a prefix of it (what --bytes decodes) */
        uint64_t prefixes[] = {0, z.size / 3};
        for (int p = 0; p < 2; p++) {
            srs_decode_options d = {0};
            d.max_bytes = prefixes[p];
            srs_decode_summary ds;
            srs_input zin = srs_input_memory(z.data, z.size);
            srs_output back = srs_output_dynamic();
            spy_reset();
            CHECK_MSG(srs_decode_ex(ctx, &zin, &d, &back, &ds) == SRS_OK, "%s", srs_ctx_message(ctx));
            static const char *const de[] = {"inverse vertices", NULL};
            expect_stages("decode", de, 3);
            stage_view dv = {0};
            check_calls("decode", "decode block", &dv);
            CHECK_MSG(dv.last_total == ds.blocks && dv.last_done == ds.blocks && ds.blocks == es.blocks,
                      "total %llu, %u blocks", (unsigned long long)dv.last_total, ds.blocks);
            CHECK(p == 0 || ds.planes_done < ds.planes);
            srs_output_free(ctx, &back);
        }
        srs_output_free(ctx, &z);
    }
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_distance(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output a = gen_mesh(ctx, LEVELS);
    srs_generate_options g = {0};
    g.levels = LEVELS;
    g.seed = 2;
    srs_output b = srs_output_dynamic();
    CHECK(srs_generate(ctx, &g, &b) == SRS_OK);
    srs_input ia = srs_input_memory(a.data, a.size), ib = srs_input_memory(b.data, b.size);
    srs_distance_result r;
    spy_reset();
    CHECK_MSG(srs_distance(ctx, &ia, &ib, NULL, &r) == SRS_OK, "%s", srs_ctx_message(ctx));
    static const char *const st[] = {"dist faces", NULL};
    expect_stages("distance", st, 3);
    srs_output_free(ctx, &a);
    srs_output_free(ctx, &b);
    srs_ctx_free(ctx);
}

static void test_rd(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output m = gen_mesh(ctx, 6);
    srs_input in = srs_input_memory(m.data, m.size);
    double rates[] = {1, 2, 4};
    srs_rd_options o = {0};
    o.rates = rates;
    o.nrates = 3;
    o.samples = 20000;
    srs_rd_summary s;
    spy_reset();
    CHECK_MSG(srs_rd(ctx, &in, &o, &s) == SRS_OK, "%s", srs_ctx_message(ctx));
    static const char *const st[] = {"rd points", "dist faces", NULL};
    expect_stages("rd", st, 3);
    stage_view bv = {0}; /* one block: started and ended, once per point */
    check_calls("rd", "decode block", &bv);
    CHECK_MSG(bv.runs == 2 * 3, "decode block: %u runs", bv.runs);
    stage_view v = {0};
    check_calls("rd", "rd points", &v);
    CHECK_MSG(v.runs == 1 && v.last_total == 2 * 3, "%u runs, total %llu", v.runs,
              (unsigned long long)v.last_total);
    srs_rd_summary_free(ctx, &s);
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_remesh(void)
{
    srs_ctx *ctx = spy_ctx();
    srs_output m = gen_mesh(ctx, 5);
    srs_input in = srs_input_memory(m.data, m.size);
    srs_export_options eo = {0};
    eo.format = SRS_FORMAT_OFF;
    srs_output text = srs_output_dynamic();
    CHECK(srs_export(ctx, &in, &eo, &text) == SRS_OK);
    srs_input tin = srs_input_memory(text.data, text.size);
    srs_remesh_options ro = {0};
    ro.levels = 3;
    srs_output out = srs_output_dynamic();
    spy_reset();
    CHECK_MSG(srs_remesh(ctx, &tin, SRS_FORMAT_OFF, &ro, &out, NULL) == SRS_OK, "%s", srs_ctx_message(ctx));
    static const char *const st[] = {"remesh tries", "remesh level", NULL};
    expect_stages("remesh", st, 2);
    srs_output_free(ctx, &out);
    srs_output_free(ctx, &text);
    srs_output_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* The spy's own checks fail on what they must catch. */
static int spy_errors(const char *op, const char *want, stage_view *v)
{
    spy.quiet = 1;
    spy.errors = 0;
    check_calls(op, want, v);
    spy.quiet = 0;
    return spy.errors;
}

static void test_spy_catches(void)
{
    stage_view v = {0};
    spy_reset();
    spy_cb(NULL, "x", 0, 4);
    spy_cb(NULL, "x", 2, 4);
    CHECK(spy_errors("open", "x", &v) > 0); /* never reached 4/4 */
    spy_reset();
    spy_cb(NULL, "y", 3, 4);
    spy_cb(NULL, "y", 2, 4);
    spy_cb(NULL, "y", 4, 4);
    CHECK(spy_errors("back", "y", &v) > 0); /* went back */
    spy_reset();
    spy_cb(NULL, "z", 1, 4);
    spy_cb(NULL, "z", 5, 5);
    CHECK(spy_errors("total", "z", &v) > 0); /* total changed within a run */
    spy_reset();
    CHECK(spy_errors("none", NULL, &v) > 0); /* no progress at all */
    spy_reset();
    spy_cb(NULL, "w", 1, 2);
    spy_cb(NULL, "w", 2, 2);
    spy_cb(NULL, "w", 1, 3);
    spy_cb(NULL, "w", 3, 3);
    CHECK(spy_errors("two runs", "w", &v) == 0);
    CHECK(v.runs == 2 && v.most_steps == 2 && v.before_last_done == 1 && v.last_done == 3);
}

int main(void)
{
    spy.trace = getenv("SRS_PROGRESS_TRACE") != NULL;
    RUN(test_spy_catches);
    RUN(test_generate);
    RUN(test_import_export);
    RUN(test_transform);
    RUN(test_analyze);
    RUN(test_codec);
    RUN(test_distance);
    RUN(test_rd);
    RUN(test_remesh);
    free(spy.c);
    return test_summary();
}
