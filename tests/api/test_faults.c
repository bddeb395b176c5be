/*
 * test_faults.c -- fault injection (docs/guide/ROBUSTNESS.md). For each operation
 * (import, export, gen, container open/read/verify, spooled open, forward
 * and inverse transform, analyze, and the public API: import, export,
 * generate, forward, inverse, encode, decode, verify, distance) the loops
 * make the Nth allocation fail, for N = 1, 2, ... (alone, and with every
 * later allocation failing too), then the Nth sink write. Every failing run
 * must return the injected error (SRS_E_NOMEM / SRS_E_IO) with the context
 * naming it -- or, where the library documents an allocation as best
 * effort, succeed with the same output --, leave no live allocation once
 * its handles are freed, and leave no complete output (what reached the
 * sink is a strict prefix of the fault-free output and a container prefix
 * does not open; a PATH output does not appear, a DYNAMIC one holds no
 * data). The first N past the last call must succeed with output equal to
 * the fault-free run. The OS-level tests make the library's own files fail:
 * $TMPDIR removed, RLIMIT_FSIZE, /dev/full, a closed pipe, unreadable
 * descriptors.
 */
#include "testutil.h"
#include "faults.h"
#include "convert/import.h"
#include "convert/export.h"
#include "fit/analyze.h"
#include "convert/gen.h"
#include "pass/transform.h"
#include "core/testing.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

enum { OUT_NONE, OUT_CONTAINER, OUT_BYTES };
enum { MAX_CALLS = 200000 };

/* An operation under test: does all its work (open, run, free) on ctx. */
typedef struct {
    const char *name;
    int (*run)(srs_ctx *ctx, srs_sink sink, const void *arg);
    const void *arg;
    int out; /* OUT_*: what the sink receives */
} fault_op;

/* ---- fixture: fault-free inputs, made once ------------------------------ */

typedef struct {
    unsigned char *data;
    size_t len;
} blob;

static struct {
    blob obj;   /* OBJ export of a generated mesh */
    blob srm;   /* its import, with the original-index section */
    blob srmz;  /* a zstd-compressed generated .srm */
    blob srw;   /* forward transform of srm */
} fx;

static int fd_of(const blob *b)
{
    int fd = memfd_create("srs-faults", MFD_CLOEXEC);
    if (fd < 0) return -1;
    for (size_t at = 0; at < b->len;) {
        ssize_t k = write(fd, b->data + at, b->len - at);
        if (k <= 0) { close(fd); return -1; }
        at += (size_t)k;
    }
    return fd;
}

static int open_blob(srs_ctx *ctx, const blob *b, srs_file **f)
{
    int fd = fd_of(b);
    if (fd < 0) return srs_fail(ctx, SRS_E_IO, "memfd: %s", strerror(errno));
    int rc = srs_file_open_fd(ctx, fd, f);
    close(fd);
    return rc;
}

/* Runs op once without faults into *out (malloc'd). */
static int reference(const fault_op *op, blob *out)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf m = {NULL, 0, 0};
    int rc = op->run(ctx, tu_membuf_sink(&m), op->arg);
    if (rc) printf("  reference run of %s failed: %s\n", op->name, srs_ctx_message(ctx));
    srs_ctx_free(ctx);
    out->data = m.data;
    out->len = m.len;
    return rc;
}

/* ---- operations ---------------------------------------------------------- */

static int op_gen(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    const srs_gen_params *p = arg;
    return srs_gen_write(ctx, p, sink);
}

static int op_import(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    const srs_import_opts *o = arg;
    srs_flatmesh m;
    int rc = srs_mesh_parse(ctx, fx.obj.data, fx.obj.len, SRS_FMT_OBJ, &m);
    if (!rc) rc = srs_import_flatmesh(ctx, &m, o, sink, NULL);
    srs_flatmesh_free(ctx, &m);
    return rc;
}

/* The out-of-core import: the mesh renumbered by external sorts whose
 * stores are all temporary files, then imported keyed by input numbers. */
static int op_import_local(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    const srs_import_opts *o = arg;
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    pool.force_file = 1;
    srs_flatmesh m;
    srs_local_mesh lm;
    memset(&lm, 0, sizeof lm);
    int rc = srs_mesh_parse(ctx, fx.obj.data, fx.obj.len, SRS_FMT_OBJ, &m);
    if (!rc) rc = srs_mesh_localize(ctx, &pool, 0, &m, &lm);
    if (!rc) rc = srs_import_local(ctx, &lm, SRS_FMT_OBJ, o, sink, NULL);
    srs_local_mesh_free(ctx, &lm);
    srs_flatmesh_free(ctx, &m);
    return rc;
}

typedef struct {
    const blob *in;
    srs_export_opts eo;
    int spill; /* every store in a temporary file, buckets of a few vertices */
} export_arg;

static int op_export(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    const export_arg *a = arg;
    srs_file *f = NULL;
    if (a->spill) {
        srs_testing_set_force_spill(ctx, 1);
        srs_limits l = srs_ctx_limits(ctx);
        l.mem_budget = 1024; /* gathers of 128 bytes: 5 vertices, 10 faces */
        srs_ctx_set_limits(ctx, &l);
    }
    int rc = open_blob(ctx, a->in, &f);
    if (!rc) rc = srs_export_mesh(ctx, f, &a->eo, sink);
    srs_file_close(f);
    return rc;
}

static int read_all_levels(srs_file *f)
{
    const srs_basemesh *m = srs_file_mesh(f);
    double buf[3 * 256];
    for (unsigned l = 0; l <= srs_file_desc(f)->levels; l++) {
        uint64_t n = srs_level_new_count(m, l);
        for (uint64_t at = 0; at < n; at += 256) {
            int rc = srs_file_read(f, l, at, n - at < 256 ? n - at : 256, buf);
            if (rc) return rc;
        }
    }
    return SRS_OK;
}

static int op_read(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    (void)sink;
    srs_file *f = NULL;
    int rc = open_blob(ctx, arg, &f);
    if (!rc) rc = read_all_levels(f);
    if (!rc) rc = srs_file_verify(f);
    srs_file_close(f);
    return rc;
}

static int op_spool(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    (void)sink;
    const blob *b = arg;
    int fd = tf_pipe_with(b->data, b->len);
    if (fd < 0) return srs_fail(ctx, SRS_E_IO, "pipe: %s", strerror(errno));
    srs_file *f = NULL;
    int rc = srs_file_open_fd(ctx, fd, &f);
    close(fd);
    if (!rc) rc = read_all_levels(f);
    if (!rc) rc = srs_file_verify(f);
    srs_file_close(f);
    return rc;
}

typedef struct {
    const blob *in;
    int inverse;
    int force_spill;
    int limit_files;   /* run under RLIMIT_FSIZE = fsize (after the input is open) */
    uint64_t fsize;
} transform_arg;

static int op_transform(srs_ctx *ctx, srs_sink sink, const void *arg)
{
    const transform_arg *a = arg;
    srs_transform_opts o = srs_transform_defaults();
    srs_testing_set_force_spill(ctx, a->force_spill);
    srs_file *f = NULL;
    int rc = open_blob(ctx, a->in, &f);
    if (!rc && a->limit_files) tf_fsize_limit(a->fsize);
    if (!rc) rc = a->inverse ? srs_transform_inverse(ctx, f, sink, &o, NULL)
                             : srs_transform_forward(ctx, f, sink, &o, NULL);
    if (a->limit_files) tf_fsize_unlimit();
    srs_file_close(f);
    return rc;
}

/* ---- the loops ------------------------------------------------------------ */

/* What a failed run left on the sink is not a complete output. */
static int incomplete(const fault_op *op, const tu_membuf *got, const blob *ref)
{
    if (op->out == OUT_NONE) return got->len == 0;
    if (got->len >= ref->len || (got->len && memcmp(got->data, ref->data, got->len))) return 0;
    if (op->out == OUT_CONTAINER && got->len) {
        srs_ctx *c = srs_ctx_create(NULL);
        blob b = {got->data, got->len};
        srs_file *f = NULL;
        int rc = open_blob(c, &b, &f);
        srs_file_close(f);
        srs_ctx_free(c);
        if (rc == SRS_OK) return 0;
    }
    return 1;
}

static int equal_output(const tu_membuf *got, const blob *ref)
{
    return got->len == ref->len && (!got->len || !memcmp(got->data, ref->data, got->len));
}

/* mode 0: allocation fail_at = n alone; 1: n and every later one;
 * 2: sink write n. Returns the number of runs (call sites + 1). */
static uint64_t fault_loop(const fault_op *op, const blob *ref, int mode)
{
    static const char *modes[] = {"alloc", "alloc-sticky", "write"};
    tf_alloc a;
    tf_sink s = {0};
    tf_alloc_init(&a);
    uint64_t n, absorbed = 0;
    int failed_before = tu_cur_failed;
    for (n = 1; n <= MAX_CALLS; n++) {
        srs_ctx *ctx = tf_ctx(&a);
        if (!ctx) { CHECK(ctx); break; }
        tf_sink_arm(&s, ctx, mode == 2 ? n : 0);
        tf_alloc_arm(&a, mode == 2 ? 0 : n, mode == 1);
        int rc = op->run(ctx, tf_sink_get(&s), op->arg);
        int injected = mode == 2 ? s.failed : a.failures > 0;
        int err = srs_ctx_error(ctx);
        const char *msg = srs_ctx_message(ctx);
        char m0[80];
        snprintf(m0, sizeof m0, "%s", msg);
        tf_alloc_arm(&a, 0, 0);
        srs_ctx_free(ctx);
        CHECK_MSG(a.live_blocks == 0 && a.live_bytes == 0, "%s %s N=%llu: %llu blocks (%llu bytes) leaked",
                  op->name, modes[mode], (unsigned long long)n, (unsigned long long)a.live_blocks,
                  (unsigned long long)a.live_bytes);
        if (!injected) {
            CHECK_MSG(rc == SRS_OK, "%s %s N=%llu: no fault injected but %s (%s)", op->name,
                      modes[mode], (unsigned long long)n, srs_error_name(rc), m0);
            CHECK_MSG(equal_output(&s.buf, ref), "%s %s N=%llu: output differs from the fault-free run",
                      op->name, modes[mode], (unsigned long long)n);
            break;
        }
        if (rc == SRS_OK && mode != 2) { /* a best-effort allocation, documented as optional */
            CHECK_MSG(equal_output(&s.buf, ref), "%s %s N=%llu: a refused allocation was ignored "
                      "and the output differs", op->name, modes[mode], (unsigned long long)n);
            absorbed++;
            continue;
        }
        int want = mode == 2 ? SRS_E_IO : SRS_E_NOMEM;
        CHECK_MSG(rc == want && err == rc && m0[0], "%s %s N=%llu: returned %s, ctx %s '%s'", op->name,
                  modes[mode], (unsigned long long)n, srs_error_name(rc), srs_error_name(err), m0);
        CHECK_MSG(incomplete(op, &s.buf, ref), "%s %s N=%llu: a failed run left %zu bytes of %zu as output",
                  op->name, modes[mode], (unsigned long long)n, s.buf.len, ref->len);
        if (tu_cur_failed > failed_before) break; /* the first failing N is the one to look at */
    }
    CHECK_MSG(n <= MAX_CALLS, "%s: more than %d calls", op->name, MAX_CALLS);
    if (absorbed)
        printf("  %s %s: %llu refused allocations were absorbed (run succeeded, same output)\n",
               op->name, modes[mode], (unsigned long long)absorbed);
    tf_sink_done(&s);
    tf_alloc_done(&a);
    return n;
}

/* The loops of `modes` (bit m: mode m) over op; prints how many call sites
 * each exercised. */
static void fault_modes(const fault_op *op, unsigned modes)
{
    blob ref = {NULL, 0};
    int rc = reference(op, &ref);
    CHECK_MSG(rc == SRS_OK, "%s: fault-free run failed (%s)", op->name, srs_error_name(rc));
    if (rc) { free(ref.data); return; }
    uint64_t n0 = modes & 1 ? fault_loop(op, &ref, 0) : 1;
    uint64_t n1 = modes & 2 ? fault_loop(op, &ref, 1) : 1;
    uint64_t n2 = op->out != OUT_NONE && modes & 4 ? fault_loop(op, &ref, 2) : 1;
    printf("  %s: %llu allocations (%llu sticky runs), %llu sink writes, %zu output bytes\n",
           op->name, (unsigned long long)(n0 - 1), (unsigned long long)(n1 - 1),
           (unsigned long long)(n2 - 1), ref.len);
    free(ref.data);
}

static void fault_all(const fault_op *op) { fault_modes(op, 7); }

/* ---- fixture construction ------------------------------------------------ */

static int make_fixture(void)
{
    srs_gen_params gp;
    tu_gen_params(&gp, "bipyramid:5", 2); /* irregular vertices: every butterfly rule */
    fault_op gen = {"gen", op_gen, &gp, OUT_CONTAINER};
    blob g = {NULL, 0};
    if (reference(&gen, &g)) return -1;
    export_arg ea = {&g, {.level = 2, .format = SRS_FMT_OBJ}, 0};
    fault_op ex = {"export", op_export, &ea, OUT_BYTES};
    int rc = reference(&ex, &fx.obj);
    free(g.data);
    if (rc) return -1;
    srs_import_opts io = {0, 8, 0, 0, 1};
    fault_op im = {"import", op_import, &io, OUT_CONTAINER};
    if (reference(&im, &fx.srm)) return -1;
    gp.base = "torus";
    gp.zstd_level = 1;
    gp.faces_per_block = 3;
    return reference(&gen, &fx.srmz) ? -1 : 0;
}

/* The .srw input of the inverse, made on first use. */
static int need_srw(void)
{
    if (fx.srw.data) return 0;
    transform_arg ta = {&fx.srm, 0, 0, 0, 0};
    fault_op fw = {"forward", op_transform, &ta, OUT_CONTAINER};
    return reference(&fw, &fx.srw);
}

/* ---- tests: allocation and sink faults ----------------------------------- */

static void test_import_faults(void)
{
    srs_import_opts plain = {0, 8, 0, 0, 1}, packed = {1, 4, 3, 2, 0};
    fault_op a = {"import", op_import, &plain, OUT_CONTAINER};
    fault_op b = {"import-zstd-f32-levels1", op_import, &packed, OUT_CONTAINER};
    fault_op c = {"import-local", op_import_local, &plain, OUT_CONTAINER};
    fault_all(&a);
    fault_all(&b);
    fault_all(&c);
}

static void test_export_faults(void)
{
    export_arg orig = {&fx.srm, {.level = 2, .format = SRS_FMT_PLY, .original_order = 1}, 0};
    export_arg zbin = {&fx.srmz, {.level = 2, .format = SRS_FMT_PLY, .binary = 1}, 0};
    export_arg off1 = {&fx.srmz, {.level = 1, .format = SRS_FMT_OFF}, 0};
    /* the bucketed reorderings (reorder.h), their stores in temporary files */
    export_arg origs = {&fx.srm, {.level = 2, .format = SRS_FMT_PLY, .original_order = 1}, 1};
    export_arg orig1 = {&fx.srm, {.level = 1, .format = SRS_FMT_OBJ, .original_order = 1}, 1};
    export_arg shuf = {&fx.srmz, {.level = 2, .format = SRS_FMT_OFF, .shuffled = 1, .seed = 3}, 1};
    fault_op ops[] = {{"export-original-order", op_export, &orig, OUT_BYTES},
                      {"export-zstd-binary", op_export, &zbin, OUT_BYTES},
                      {"export-off-level1", op_export, &off1, OUT_BYTES},
                      {"export-original-spill", op_export, &origs, OUT_BYTES},
                      {"export-original-level1-spill", op_export, &orig1, OUT_BYTES},
                      {"export-shuffled-spill", op_export, &shuf, OUT_BYTES}};
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; i++) fault_all(&ops[i]);
}

static void test_gen_faults(void)
{
    srs_gen_params lin, bf;
    srs_gen_defaults(&lin);
    lin.levels = 3;
    lin.zstd_level = 1;
    tu_gen_params(&bf, "disk", 2);
    bf.refine = SRS_REFINE_BUTTERFLY;
    bf.detail = 1;
    fault_op a = {"gen-linear-zstd", op_gen, &lin, OUT_CONTAINER};
    fault_op b = {"gen-butterfly", op_gen, &bf, OUT_CONTAINER};
    fault_all(&a);
    fault_all(&b);
    /* writers buffer 1 MiB: a bigger output reaches more write call sites */
    srs_gen_params big;
    srs_gen_defaults(&big);
    big.levels = 7;
    fault_op c = {"gen-level7", op_gen, &big, OUT_CONTAINER};
    fault_modes(&c, 4);
}

static void test_read_faults(void)
{
    fault_op a = {"open-read-verify", op_read, &fx.srm, OUT_NONE};
    fault_op b = {"open-read-verify-zstd", op_read, &fx.srmz, OUT_NONE};
    fault_op c = {"spool-read-verify", op_spool, &fx.srmz, OUT_NONE};
    fault_all(&a);
    fault_all(&b);
    fault_all(&c);
}

static void test_transform_faults(void)
{
    CHECK(need_srw() == 0);
    if (tu_cur_failed) return;
    transform_arg fw = {&fx.srm, 0, 0, 0, 0}, fws = {&fx.srm, 0, 1, 0, 0};
    transform_arg iv = {&fx.srw, 1, 0, 0, 0}, ivs = {&fx.srw, 1, 1, 0, 0};
    fault_op ops[] = {{"forward", op_transform, &fw, OUT_CONTAINER},
                      {"forward-spill", op_transform, &fws, OUT_CONTAINER},
                      {"inverse", op_transform, &iv, OUT_CONTAINER},
                      {"inverse-spill", op_transform, &ivs, OUT_CONTAINER}};
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; i++) fault_all(&ops[i]);
}

/* ---- the public API: PATH and DYNAMIC outputs ---------------------------- */

/* One public operation on input `in` (may be NULL) to out. */
typedef struct {
    const char *name;
    int (*run)(srs_ctx *ctx, const srs_input *in, srs_output *out);
    const blob *in;
} api_op;

static int api_import(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    srs_import_options o = {0};
    return srs_import(ctx, in, SRS_FORMAT_OBJ, &o, out);
}
static int api_export(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    srs_export_options o = {0};
    o.original_order = 1;
    o.format = SRS_FORMAT_PLY;
    return srs_export(ctx, in, &o, out);
}
static int api_generate(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    (void)in;
    srs_generate_options o = {0};
    o.base = "bipyramid:5";
    o.levels = 2;
    o.zstd_level = 1;
    return srs_generate(ctx, &o, out);
}
static int api_forward(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_forward(ctx, in, NULL, out);
}
static int api_inverse(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_inverse(ctx, in, NULL, out);
}
static int api_encode(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_encode(ctx, in, NULL, out);
}
static int api_decode(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_decode(ctx, in, NULL, out);
}

/* Operations with a result instead of an output: one number that must
 * equal the fault-free run's. */
typedef int (*api_value_fn)(srs_ctx *ctx, double *value);

static int api_verify(srs_ctx *ctx, double *value)
{
    srs_input in = srs_input_memory(fx.srmz.data, fx.srmz.len);
    srs_file_summary sum;
    int rc = srs_verify(ctx, &in, &sum);
    *value = rc ? 0 : (double)sum.vertices + (double)sum.stored_bytes;
    return rc;
}

/* srs_import out of core (the testing switch takes that path at any size) */
static int api_import_ooc(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    srs_testing_set_force_spill(ctx, 1);
    return api_import(ctx, in, out);
}

static int api_distance(srs_ctx *ctx, double *value)
{
    srs_input a = srs_input_memory(fx.srm.data, fx.srm.len);
    srs_input b = srs_input_memory(fx.obj.data, fx.obj.len);
    srs_distance_options o = {SRS_FORMAT_SRM, SRS_FORMAT_OBJ, 0};
    srs_distance_result r;
    int rc = srs_distance(ctx, &a, &b, &o, &r);
    *value = rc ? 0 : r.rms + r.hausdorff;
    return rc;
}
/* the .srm's arrays, the spatial index and the vertex table in temporary files */
static int api_distance_spill(srs_ctx *ctx, double *value)
{
    srs_testing_set_force_spill(ctx, 1);
    return api_distance(ctx, value);
}

static int analyze_value(srs_ctx *ctx, double *value, int spill)
{
    srs_analyze_opts o;
    srs_analyze_defaults(&o);
    srs_testing_set_force_spill(ctx, spill);
    srs_analyze_report rep;
    srs_file *f = NULL;
    int rc = open_blob(ctx, &fx.srm, &f);
    if (!rc) rc = srs_analyze(ctx, f, &o, &rep);
    srs_file_close(f);
    *value = rc ? 0 : rep.total_bits[0] + 1e6 * rep.total_bits[1];
    return rc;
}
static int an_ram(srs_ctx *ctx, double *value) { return analyze_value(ctx, value, 0); }
static int an_spill(srs_ctx *ctx, double *value) { return analyze_value(ctx, value, 1); }

/* One run of an allocation-fault loop, on a context whose allocator is
 * armed: the operation's code; *same: its result equals the fault-free
 * one; *left: it left output behind. */
typedef int (*nomem_run_fn)(void *arg, srs_ctx *ctx, int *same, int *left);

/* Allocation N alone fails, N = 1, 2, ... until a run sees no fault. Without
 * an injected fault a run must succeed with the reference result; with one
 * that a best-effort allocation absorbed, give the reference result too;
 * else fail with SRS_E_NOMEM, recorded on ctx with a message, leaving no
 * output. Every run frees every block. Returns the allocations of a
 * fault-free run. */
static uint64_t nomem_loop(const char *name, nomem_run_fn run, void *arg)
{
    tf_alloc a;
    tf_alloc_init(&a);
    int failed_before = tu_cur_failed;
    uint64_t n;
    for (n = 1; n <= MAX_CALLS && tu_cur_failed == failed_before; n++) {
        srs_ctx *ctx = tf_ctx(&a);
        int same = 0, left = 0;
        tf_alloc_arm(&a, n, 0);
        int rc = run(arg, ctx, &same, &left);
        int injected = a.failures > 0;
        tf_alloc_arm(&a, 0, 0);
        if (!injected) {
            CHECK_MSG(rc == SRS_OK && same, "%s N=%llu: no fault injected but %s, result %s", name,
                      (unsigned long long)n, srs_error_name(rc), same ? "equal" : "differs");
        } else if (rc == SRS_OK) { /* absorbed by a best-effort allocation */
            CHECK_MSG(same, "%s N=%llu: a refused allocation was ignored and the result differs", name,
                      (unsigned long long)n);
        } else {
            CHECK_MSG(rc == SRS_E_NOMEM && srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0],
                      "%s N=%llu: %s '%s'", name, (unsigned long long)n, srs_error_name(rc),
                      srs_ctx_message(ctx));
            CHECK_MSG(!left, "%s N=%llu: a failed run left output behind", name, (unsigned long long)n);
        }
        srs_ctx_free(ctx);
        CHECK_MSG(a.live_blocks == 0, "%s N=%llu: %llu blocks leaked", name, (unsigned long long)n,
                  (unsigned long long)a.live_blocks);
        if (!injected) break;
    }
    tf_alloc_done(&a);
    return n - 1;
}

typedef struct {
    api_value_fn fn;
    double ref;
} value_run;

static int run_value(void *arg, srs_ctx *ctx, int *same, int *left)
{
    value_run *v = arg;
    double got = 0;
    int rc = v->fn(ctx, &got);
    *same = got == v->ref;
    *left = 0;
    return rc;
}

static void api_value_loop(const char *name, api_value_fn fn)
{
    srs_ctx *c0 = srs_ctx_create(NULL);
    value_run v = {fn, 0};
    int rc0 = fn(c0, &v.ref);
    CHECK_MSG(rc0 == SRS_OK, "%s: fault-free run failed: %s", name, srs_ctx_message(c0));
    srs_ctx_free(c0);
    if (rc0) return;
    uint64_t calls = nomem_loop(name, run_value, &v);
    printf("  %s: %llu allocations\n", name, (unsigned long long)calls);
}

static int dir_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    if (!d) return -1;
    for (struct dirent *e; (e = readdir(d));)
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

/* op's input: its bytes in memory, or (copied_path) the file holding them,
 * read with SRS_INPUT_NO_MAP (the pread copy into memory or a spool). */
static srs_input api_input(const api_op *op, const char *copied_path)
{
    if (!op->in) return srs_input_memory(NULL, 0);
    if (!copied_path) return srs_input_memory(op->in->data, op->in->len);
    srs_input in = srs_input_path(copied_path);
    in.flags = SRS_INPUT_NO_MAP;
    return in;
}

/* Runs op once into a DYNAMIC output; *ref gets a malloc'd copy. */
static int api_reference(const api_op *op, blob *ref)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_input in = api_input(op, NULL);
    srs_output out = srs_output_dynamic();
    int rc = op->run(ctx, &in, &out);
    if (rc) printf("  reference run of %s failed: %s\n", op->name, srs_ctx_message(ctx));
    ref->len = rc ? 0 : out.size;
    ref->data = malloc(ref->len ? ref->len : 1);
    if (ref->len) memcpy(ref->data, out.data, ref->len);
    srs_output_free(ctx, &out);
    srs_ctx_free(ctx);
    return rc;
}

typedef struct {
    const api_op *op;
    int dynamic;
    const char *src;   /* the input file under SRS_INPUT_NO_MAP, or NULL: memory */
    const char *dir, *path;
    blob ref;
} api_run;

static int run_api(void *arg, srs_ctx *ctx, int *same, int *left)
{
    api_run *r = arg;
    srs_input in = api_input(r->op, r->src);
    srs_output out = r->dynamic ? srs_output_dynamic() : srs_output_path(r->path);
    int rc = r->op->run(ctx, &in, &out);
    size_t got_len = 0;
    unsigned char *got = NULL;
    if (r->dynamic) {
        got_len = out.size;
        got = out.data;
    } else if (rc == SRS_OK) {
        got = tu_read_file(r->path, &got_len);
    }
    *same = got && got_len == r->ref.len && !memcmp(got, r->ref.data, r->ref.len);
    if (!r->dynamic) free(got);
    *left = r->dynamic ? out.data != NULL : dir_entries(r->dir) != 0;
    srs_output_free(ctx, &out);
    unlink(r->path);
    return rc;
}

/* Allocation N fails, N = 1, 2, ...: a PATH output must not appear (nor any
 * temporary file beside it), a DYNAMIC output must hold no data; past the
 * last call both give the reference bytes. copied: the input is a file
 * read under SRS_INPUT_NO_MAP instead of memory. */
static void api_loop(const api_op *op, int dynamic, int copied)
{
    api_run r = {op, dynamic, NULL, NULL, NULL, {NULL, 0}};
    if (api_reference(op, &r.ref)) {
        CHECK_MSG(0, "%s: fault-free run failed", op->name);
        free(r.ref.data);
        return;
    }
    char dir[] = "/tmp/srs-faults-XXXXXX", path[64];
    CHECK(mkdtemp(dir) != NULL);
    snprintf(path, sizeof path, "%s/out", dir);
    r.dir = dir;
    r.path = path;
    char *src = copied && op->in ? tu_write_temp(op->in->data, op->in->len, NULL) : NULL;
    r.src = src;
    uint64_t calls = nomem_loop(op->name, run_api, &r);
    printf("  %s (%s input, %s output): %llu allocations\n", op->name, src ? "copied file" : "memory",
           dynamic ? "dynamic" : "path", (unsigned long long)calls);
    if (src) unlink(src);
    free(src);
    rmdir(dir);
    free(r.ref.data);
}

static void test_api_faults(void)
{
    static blob srw, srz;
    api_op fw = {"srs_forward", api_forward, &fx.srm};
    api_op en = {"srs_encode", api_encode, &fx.srm};
    if (!srw.data && api_reference(&fw, &srw)) CHECK_MSG(0, "no .srw to start from");
    if (!srz.data && api_reference(&en, &srz)) CHECK_MSG(0, "no .srz to start from");
    if (tu_cur_failed) return;
    const api_op ops[] = {{"srs_import", api_import, &fx.obj}, {"srs_import-ooc", api_import_ooc, &fx.obj},
                          {"srs_export", api_export, &fx.srm},
                          {"srs_generate", api_generate, NULL}, fw,
                          {"srs_inverse", api_inverse, &srw}, en,
                          {"srs_decode", api_decode, &srz}};
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; i++) {
        api_loop(&ops[i], 0, 0);
        api_loop(&ops[i], 1, 0);
        if (ops[i].in) api_loop(&ops[i], 1, 1);
    }
    api_value_loop("srs_verify", api_verify);
    api_value_loop("srs_distance", api_distance);
    api_value_loop("srs_distance-spill", api_distance_spill);
    free(srw.data);
    free(srz.data);
    srw.data = srz.data = NULL;
}

/* ---- tests: the library's own files fail ----------------------------------- */

/* op under an OS-level fault: an error (not a crash), no leak, no output. */
static void os_fault(const fault_op *op, const char *what, int want)
{
    tf_alloc a;
    tf_sink s = {0};
    tf_alloc_init(&a);
    srs_ctx *ctx = tf_ctx(&a);
    tf_sink_arm(&s, ctx, 0);
    int rc = op->run(ctx, tf_sink_get(&s), op->arg);
    CHECK_MSG(rc == want && srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0],
              "%s with %s: %s '%s' (want %s)", op->name, what, srs_error_name(rc),
              srs_ctx_message(ctx), srs_error_name(want));
    srs_ctx_free(ctx);
    CHECK_MSG(a.live_blocks == 0, "%s with %s: %llu blocks leaked", op->name, what,
              (unsigned long long)a.live_blocks);
    if (op->out == OUT_CONTAINER && s.buf.len) {
        srs_ctx *c = srs_ctx_create(NULL);
        blob b = {s.buf.data, s.buf.len};
        srs_file *f = NULL;
        CHECK_MSG(open_blob(c, &b, &f) != SRS_OK, "%s with %s: partial output opens", op->name, what);
        srs_file_close(f);
        srs_ctx_free(c);
    }
    tf_sink_done(&s);
    tf_alloc_done(&a);
}

static void test_analyze_faults(void)
{
    api_value_loop("analyze", an_ram);
    api_value_loop("analyze-spill", an_spill);
}

static void test_tmpdir_removed(void)
{
    fault_op spool = {"spool", op_spool, &fx.srm, OUT_NONE};
    transform_arg fws = {&fx.srm, 0, 1, 0, 0}, ivs = {&fx.srw, 1, 1, 0, 0};
    fault_op fw = {"forward-spill", op_transform, &fws, OUT_CONTAINER};
    fault_op iv = {"inverse-spill", op_transform, &ivs, OUT_CONTAINER};
    export_arg eo = {&fx.srm, {.level = 2, .format = SRS_FMT_PLY, .original_order = 1}, 1};
    export_arg es = {&fx.srm, {.level = 2, .format = SRS_FMT_OBJ, .shuffled = 1, .seed = 9}, 1};
    fault_op xo = {"export-original-spill", op_export, &eo, OUT_BYTES};
    fault_op xs = {"export-shuffled-spill", op_export, &es, OUT_BYTES};
    CHECK(need_srw() == 0);
    if (tu_cur_failed) return;
    tf_tmpdir_gone();
    os_fault(&spool, "$TMPDIR removed", SRS_E_IO);
    os_fault(&fw, "$TMPDIR removed", SRS_E_IO);
    os_fault(&iv, "$TMPDIR removed", SRS_E_IO);
    os_fault(&xo, "$TMPDIR removed", SRS_E_IO);
    os_fault(&xs, "$TMPDIR removed", SRS_E_IO);
    srs_ctx *dc = srs_ctx_create(NULL);
    double v;
    int drc = dc ? api_distance_spill(dc, &v) : SRS_E_NOMEM;
    CHECK_MSG(drc == SRS_E_IO && srs_ctx_message(dc)[0], "srs_distance-spill with $TMPDIR removed: %s '%s'",
              srs_error_name(drc), dc ? srs_ctx_message(dc) : "");
    srs_ctx_free(dc);
    tf_tmpdir_restore();
}

/* Temporary files that cannot grow past k bytes, for k over the sizes the
 * operation reaches. */
static void test_file_size_limit(void)
{
    fault_op spool = {"spool", op_spool, &fx.srm, OUT_NONE};
    const uint64_t ks[] = {0, 1, 127, 128, fx.srm.len / 2, fx.srm.len - 1};
    for (size_t i = 0; i < sizeof ks / sizeof ks[0] && ks[i] < fx.srm.len; i++) {
        char what[64];
        snprintf(what, sizeof what, "RLIMIT_FSIZE=%llu", (unsigned long long)ks[i]);
        tf_fsize_limit(ks[i]);
        os_fault(&spool, what, SRS_E_IO);
        tf_fsize_unlimit();
    }
    /* the transform's spill files, for both directions */
    for (int inv = 0; inv < 2; inv++) {
        CHECK(need_srw() == 0);
        transform_arg ta = {inv ? &fx.srw : &fx.srm, inv, 1, 1, 0};
        fault_op op = {inv ? "inverse-spill" : "forward-spill", op_transform, &ta, OUT_CONTAINER};
        for (uint64_t k = 0; k < 4096; k = k ? 4 * k : 64) {
            char what[64];
            snprintf(what, sizeof what, "RLIMIT_FSIZE=%llu", (unsigned long long)k);
            ta.fsize = k;
            os_fault(&op, what, SRS_E_IO);
        }
    }
    /* the export's bucket files: a full disk while they are reserved */
    export_arg ea = {&fx.srm, {.level = 2, .format = SRS_FMT_OBJ, .original_order = 1}, 1};
    fault_op xo = {"export-original-spill", op_export, &ea, OUT_BYTES};
    for (uint64_t k = 0; k < 4096; k = k ? 4 * k : 64) {
        char what[64];
        snprintf(what, sizeof what, "RLIMIT_FSIZE=%llu", (unsigned long long)k);
        tf_fsize_limit(k);
        os_fault(&xo, what, SRS_E_IO);
        tf_fsize_unlimit();
    }
    /* once lifted, the same operations succeed */
    srs_ctx *ctx = srs_ctx_create(NULL);
    tu_membuf none = {NULL, 0, 0};
    CHECK(op_spool(ctx, tu_membuf_sink(&none), &fx.srm) == SRS_OK);
    srs_ctx_free(ctx);
}

/* The fd sink on a descriptor that refuses data. */
static void fd_sink_fault(int fd, const char *what)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_fd_sink fs = {ctx, fd, 0};
    srs_import_opts io = {0, 8, 0, 0, 1};
    int rc = op_import(ctx, srs_sink_fd(&fs), &io);
    CHECK_MSG(rc == SRS_E_IO && strstr(srs_ctx_message(ctx), "write"), "import to %s: %s '%s'", what,
              srs_error_name(rc), srs_ctx_message(ctx));
    srs_ctx_free(ctx);
}

static void test_fd_sink_failures(void)
{
    int full = open("/dev/full", O_WRONLY | O_CLOEXEC);
    if (full >= 0) {
        fd_sink_fault(full, "/dev/full");
        close(full);
    }
    int p[2];
    CHECK(pipe(p) == 0);
    close(p[0]);
    void (*old)(int) = signal(SIGPIPE, SIG_IGN);
    fd_sink_fault(p[1], "a pipe without reader");
    signal(SIGPIPE, old);
    close(p[1]);
    fd_sink_fault(-1, "a closed descriptor");
}

static void test_unreadable_inputs(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = (srs_file *)(uintptr_t)1;
    /* regular file opened write-only: fstat works, pread fails */
    char *path = tu_write_temp(fx.srm.data, fx.srm.len, ".srm");
    CHECK(path);
    int wfd = path ? open(path, O_WRONLY | O_CLOEXEC) : -1;
    CHECK(srs_file_open_fd(ctx, wfd, &f) == SRS_E_IO && f == NULL);
    if (wfd >= 0) close(wfd);
    /* a pipe's write end: the spool's read fails */
    int p[2];
    CHECK(pipe(p) == 0);
    f = (srs_file *)(uintptr_t)1;
    CHECK(srs_file_open_fd(ctx, p[1], &f) == SRS_E_IO && f == NULL);
    close(p[0]);
    close(p[1]);
    /* a directory */
    int dfd = open("/tmp", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    f = (srs_file *)(uintptr_t)1;
    CHECK(srs_file_open_fd(ctx, dfd, &f) != SRS_OK && f == NULL);
    close(dfd);
    f = (srs_file *)(uintptr_t)1;
    CHECK(srs_file_open_fd(ctx, -1, &f) == SRS_E_IO && f == NULL);
    /* a path in a removed directory */
    char dir[] = "/tmp/srs-gone-XXXXXX";
    CHECK(mkdtemp(dir) && rmdir(dir) == 0);
    char gone[64];
    snprintf(gone, sizeof gone, "%s/x.srm", dir);
    f = (srs_file *)(uintptr_t)1;
    CHECK(srs_file_open_path(ctx, gone, &f) == SRS_E_IO && f == NULL);
    CHECK(strstr(srs_ctx_message(ctx), gone) != NULL);
    if (path) { unlink(path); free(path); }
    srs_ctx_free(ctx);
}

/* Runs fn unless names were given on the command line and none is part of
 * its name (`test_faults import spool`). */
#define RUN_IF(fn)                                                                  \
    do {                                                                            \
        int want = argc < 2;                                                        \
        for (int i = 1; i < argc; i++) want |= strstr(#fn, argv[i]) != NULL;       \
        if (want) RUN(fn);                                                          \
    } while (0)

int main(int argc, char **argv)
{
    if (make_fixture()) {
        printf("FAIL fixture: could not build the fault-free inputs\n");
        printf("0 passed, 1 failed, 0 skipped\n");
        return 1;
    }
    RUN_IF(test_import_faults);
    RUN_IF(test_export_faults);
    RUN_IF(test_gen_faults);
    RUN_IF(test_read_faults);
    RUN_IF(test_transform_faults);
    RUN_IF(test_analyze_faults);
    RUN_IF(test_api_faults);
    RUN_IF(test_tmpdir_removed);
    RUN_IF(test_file_size_limit);
    RUN_IF(test_fd_sink_failures);
    RUN_IF(test_unreadable_inputs);
    free(fx.obj.data);
    free(fx.srm.data);
    free(fx.srmz.data);
    free(fx.srw.data);
    return test_summary();
}
