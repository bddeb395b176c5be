/* test_api.c -- the public embedding API (srstream.h): every operation on
 * path, fd, memory and callback I/O, errors and their names, argument
 * checks, limits, and that failures free everything (the counting allocator
 * of faults.h). */
#include "testutil.h"
#include "faults.h"
#include "util.h"

#include "srstream.h"
#include "convert/gen.h"
#include "io/meshio.h"

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* ---- fixtures --------------------------------------------------------- */

/* A tetrahedron subdivided once. */
static const char tetra_obj[] =
    "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 0 0\nv 0 0 -1\nv 0 1 0\nv 0 0 1\nv 0 -1 0\nv -1 0 0\n"
    "f 1 5 7\nf 5 2 6\nf 7 6 3\nf 5 6 7\nf 1 8 5\nf 8 4 9\nf 5 9 2\nf 8 9 5\n"
    "f 1 7 8\nf 7 3 10\nf 8 10 4\nf 7 10 8\nf 2 9 6\nf 9 4 10\nf 6 10 3\nf 9 10 6\n";

static int gen_mem(srs_ctx *ctx, const char *base, unsigned levels, srs_output *out)
{
    srs_generate_options g = {0};
    g.base = base;
    g.levels = levels;
    *out = srs_output_dynamic();
    return srs_generate(ctx, &g, out);
}

static int same_bytes(const void *a, size_t na, const void *b, size_t nb)
{
    return na == nb && (na == 0 || memcmp(a, b, na) == 0);
}

static char *tmp_path(const char *name)
{
    const char *dir = getenv("TMPDIR");
    char *p = malloc(4096);
    snprintf(p, 4096, "%s/srs-api-%d-%s", dir && *dir ? dir : "/tmp", (int)getpid(), name);
    return p;
}

/* Files in dir whose name starts with prefix. */
static int count_files(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    int n = 0;
    if (!d) return -1;
    for (struct dirent *e; (e = readdir(d));)
        if (!strncmp(e->d_name, prefix, strlen(prefix))) n++;
    closedir(d);
    return n;
}

/* ---- callback I/O ------------------------------------------------------ */

typedef struct {
    const unsigned char *data;
    size_t len, at;
    size_t chunk;       /* bytes per read at most (exercises short reads) */
    long long fail_at;  /* fail the read that would pass this offset; < 0 never */
    int seeks;
} cb_reader;

static int64_t cb_read(void *opaque, void *buf, size_t len)
{
    cb_reader *r = opaque;
    if (r->fail_at >= 0 && r->at >= (size_t)r->fail_at) return -1;
    size_t n = r->len - r->at;
    if (n > len) n = len;
    if (r->chunk && n > r->chunk) n = r->chunk;
    memcpy(buf, r->data + r->at, n);
    r->at += n;
    return (int64_t)n;
}

static int cb_seek(void *opaque, uint64_t off)
{
    cb_reader *r = opaque;
    if (off > r->len) return -1;
    r->at = (size_t)off;
    r->seeks++;
    return 0;
}

static cb_reader reader_of(const void *data, size_t len)
{
    cb_reader r = {data, len, 0, 777, -1, 0};
    return r;
}

typedef struct {
    tu_membuf buf;
    long long fail_after; /* fail once this many bytes were accepted; < 0 never */
    int calls;
} cb_writer;

static int cb_write(void *opaque, const void *data, size_t len)
{
    cb_writer *w = opaque;
    w->calls++;
    if (w->fail_after >= 0 && (long long)(w->buf.len + len) > w->fail_after) return 5;
    srs_sink s = tu_membuf_sink(&w->buf);
    return s.write(s.opaque, data, len);
}

/* A pipe fed by a thread, for fd inputs that cannot be mapped. */
typedef struct {
    int fd;
    const unsigned char *data;
    size_t len;
} feeder;

static void *feed(void *arg)
{
    feeder *f = arg;
    for (size_t at = 0; at < f->len;) {
        ssize_t k = write(f->fd, f->data + at, f->len - at);
        if (k <= 0) break;
        at += (size_t)k;
    }
    close(f->fd);
    return NULL;
}

static int pipe_input(const void *data, size_t len, pthread_t *t, feeder *f)
{
    int p[2];
    if (pipe(p)) return -1;
    f->fd = p[1];
    f->data = data;
    f->len = len;
    if (pthread_create(t, NULL, feed, f)) return -1;
    return p[0];
}

/* Runs op on the same bytes through every kind of input; each result must
 * equal the memory run. op writes to a DYNAMIC output. */
typedef int (*op_fn)(srs_ctx *ctx, const srs_input *in, srs_output *out);

static void check_all_inputs(srs_ctx *ctx, const void *data, size_t len, const char *suffix, op_fn op)
{
    srs_output ref = srs_output_dynamic(), o = srs_output_dynamic();
    srs_input in = srs_input_memory(data, len);
    int rc = op(ctx, &in, &ref);
    CHECK_MSG(rc == SRS_OK, "memory: %s", srs_ctx_message(ctx));
    CHECK(ref.size > 0 && ref.data);

    char *path = tu_write_temp(data, len, suffix);
    in = srs_input_path(path);
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "path: %s", srs_ctx_message(ctx));
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);

    in.flags = SRS_INPUT_NO_MAP;
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "path, copied: %s", srs_ctx_message(ctx));
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);

    int fd = open(path, O_RDONLY);
    in = srs_input_fd(fd);
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "fd: %s", srs_ctx_message(ctx));
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);
    /* copied with pread from offset 0, wherever the descriptor stands */
    CHECK(lseek(fd, 5, SEEK_SET) == 5);
    in.flags = SRS_INPUT_NO_MAP;
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "fd, copied: %s", srs_ctx_message(ctx));
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);
    close(fd);

    pthread_t t;
    feeder f;
    fd = pipe_input(data, len, &t, &f);
    in = srs_input_fd(fd);
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "pipe: %s", srs_ctx_message(ctx));
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);
    pthread_join(t, NULL);
    close(fd);

    cb_reader r = reader_of(data, len);
    in = srs_input_callbacks(cb_read, NULL, &r);
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "callback: %s", srs_ctx_message(ctx));
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);

    /* with seek: the same descriptor serves twice */
    r = reader_of(data, len);
    in = srs_input_callbacks(cb_read, cb_seek, &r);
    CHECK(op(ctx, &in, &o) == SRS_OK);
    srs_output_free(ctx, &o);
    CHECK_MSG(op(ctx, &in, &o) == SRS_OK, "callback+seek, 2nd run: %s", srs_ctx_message(ctx));
    CHECK(r.seeks >= 2);
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);

    unlink(path);
    free(path);
    srs_output_free(ctx, &ref);
}

static int op_import(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_import(ctx, in, SRS_FORMAT_OBJ, NULL, out);
}

static int op_export_ply(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    srs_export_options e = {0};
    e.format = SRS_FORMAT_PLY;
    e.binary = 1;
    return srs_export(ctx, in, &e, out);
}

/* info, rendered as bytes so that check_all_inputs can compare it */
static int op_info(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    srs_file_summary s;
    int rc = srs_verify(ctx, in, &s);
    if (rc) return rc;
    s.spooled = 0; /* the one field that depends on the kind of input */
    if (!(out->data = srs_malloc(ctx, sizeof s))) return SRS_E_NOMEM;
    memcpy(out->data, &s, sizeof s);
    out->size = out->data_capacity = sizeof s;
    return SRS_OK;
}

/* ---- tests ------------------------------------------------------------ */

static void test_error_names(void)
{
    for (int c = 0; c < SRS_E__COUNT; c++) {
        const char *n = srs_error_name(c), *s = srs_error_string(c);
        CHECK(n && !strncmp(n, "SRS_", 4));
        CHECK(s && s[0]);
        for (int d = 0; d < c; d++) CHECK(strcmp(n, srs_error_name(d)) != 0);
    }
    CHECK(!strcmp(srs_error_name(SRS_OK), "SRS_OK"));
    CHECK(!strcmp(srs_error_name(SRS_E_LIMIT), "SRS_E_LIMIT"));
    CHECK(!strcmp(srs_error_name(SRS_E_KIND), "SRS_E_KIND"));
    CHECK(!strcmp(srs_error_name(-1), "SRS_E_UNKNOWN"));
    CHECK(!strcmp(srs_error_name(SRS_E__COUNT), "SRS_E_UNKNOWN"));
    CHECK(srs_error_string(12345)[0]);
    /* the values are pinned */
    CHECK(SRS_E_NOMEM == 2 && SRS_E_IO == 3 && SRS_E_ARG == 11 && SRS_E_KIND == 14);
}

static void test_import_every_input(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    check_all_inputs(ctx, tetra_obj, sizeof tetra_obj - 1, ".obj", op_import);
    srs_ctx_free(ctx);
}

static void test_export_info_every_input(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm;
    CHECK(gen_mem(ctx, "icosahedron", 3, &srm) == SRS_OK);
    check_all_inputs(ctx, srm.data, srm.size, ".srm", op_export_ply);
    check_all_inputs(ctx, srm.data, srm.size, ".srm", op_info);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

/* Every output kind gets the same bytes. */
static void test_every_output(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_input in = srs_input_memory(tetra_obj, sizeof tetra_obj - 1);
    srs_output ref = srs_output_dynamic();
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &ref) == SRS_OK);

    unsigned char big[1 << 14];
    srs_output o = srs_output_buffer(big, sizeof big);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_OK);
    CHECK(same_bytes(ref.data, ref.size, big, o.size));
    CHECK(o.data == NULL);

    o = srs_output_buffer(big, ref.size - 1); /* one byte short */
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_E_LIMIT);
    CHECK(strstr(srs_ctx_message(ctx), "buffer") != NULL);
    CHECK(o.size <= ref.size - 1);

    cb_writer w = {{0}, -1, 0};
    o = srs_output_callback(cb_write, &w);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_OK);
    CHECK(same_bytes(ref.data, ref.size, w.buf.data, w.buf.len));
    CHECK(o.size == ref.size);
    tu_membuf_free(&w.buf);

    char *path = tmp_path("out.srm");
    o = srs_output_path(path);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_OK);
    size_t n = 0;
    unsigned char *got = tu_read_file(path, &n);
    CHECK(got && same_bytes(ref.data, ref.size, got, n));
    free(got);
    unlink(path);

    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    CHECK(write(fd, "x", 1) == 1); /* the fd output appends where the descriptor stands */
    o = srs_output_fd(fd);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_OK);
    close(fd);
    got = tu_read_file(path, &n);
    CHECK(got && n == ref.size + 1 && got[0] == 'x' && !memcmp(got + 1, ref.data, ref.size));
    free(got);
    unlink(path);
    free(path);
    srs_output_free(ctx, &ref);
    srs_ctx_free(ctx);
}

/* A PATH output appears only on success and replaces what was there. */
static void test_path_output_atomic(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    char *path = tmp_path("atomic.srm");
    const char *dir = getenv("TMPDIR") && *getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    char prefix[64];
    snprintf(prefix, sizeof prefix, "srs-api-%d-atomic.srm", (int)getpid());
    FILE *f = fopen(path, "w");
    fputs("old", f);
    fclose(f);
    srs_input bad = srs_input_memory("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 32);
    srs_output o = srs_output_path(path);
    CHECK(srs_import(ctx, &bad, SRS_FORMAT_OBJ, NULL, &o) == SRS_E_NOT_SEMIREGULAR);
    size_t n = 0;
    unsigned char *got = tu_read_file(path, &n);
    CHECK(got && n == 3 && !memcmp(got, "old", 3)); /* untouched */
    free(got);
    CHECK(count_files(dir, prefix) == 1);            /* no temporary left */
    srs_input in = srs_input_memory(tetra_obj, sizeof tetra_obj - 1);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_OK);
    got = tu_read_file(path, &n);
    CHECK(got && n == o.size && n > 8 && got[1] == 'S');
    free(got);
    CHECK(count_files(dir, prefix) == 1);
    unlink(path);
    /* a directory that does not exist: SRS_E_IO naming the path */
    o = srs_output_path("/nonexistent-srs-dir/x.srm");
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_E_IO);
    CHECK(strstr(srs_ctx_message(ctx), "/nonexistent-srs-dir/x.srm") != NULL);
    free(path);
    srs_ctx_free(ctx);
}

static void test_bad_arguments(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_input in = srs_input_memory(tetra_obj, sizeof tetra_obj - 1), none;
    srs_output o = srs_output_dynamic(), onone;
    srs_file_summary s;
    srs_distance_result dr;
    memset(&none, 0, sizeof none);
    memset(&onone, 0, sizeof onone);
    /* NULL context: only the code */
    CHECK(srs_import(NULL, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_E_ARG);
    CHECK(srs_export(NULL, &in, NULL, &o) == SRS_E_ARG);
    CHECK(srs_generate(NULL, NULL, &o) == SRS_E_ARG);
    CHECK(srs_info(NULL, &in, &s) == SRS_E_ARG);
    CHECK(srs_verify(NULL, &in, NULL) == SRS_E_ARG);
    CHECK(srs_forward(NULL, &in, NULL, &o) == SRS_E_ARG);
    CHECK(srs_inverse(NULL, &in, NULL, &o) == SRS_E_ARG);
    CHECK(srs_distance(NULL, &in, &in, NULL, &dr) == SRS_E_ARG);
    CHECK(srs_encode(NULL, &in, NULL, &o) == SRS_E_ARG);
    CHECK(srs_decode(NULL, &in, NULL, &o) == SRS_E_ARG);
    /* NULL or zeroed descriptors: SRS_E_ARG with a message */
#define EXPECT_ARG(call, words)                                                               \
    do {                                                                                      \
        int rc_ = (call);                                                                     \
        CHECK_MSG(rc_ == SRS_E_ARG, "%s -> %s", #call, srs_error_name(rc_));                  \
        CHECK(srs_ctx_error(ctx) == SRS_E_ARG);                                               \
        CHECK_MSG(strstr(srs_ctx_message(ctx), words) != NULL, "message '%s'", srs_ctx_message(ctx)); \
    } while (0)
    EXPECT_ARG(srs_import(ctx, NULL, SRS_FORMAT_OBJ, NULL, &o), "input");
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, NULL), "output");
    EXPECT_ARG(srs_import(ctx, &none, SRS_FORMAT_OBJ, NULL, &o), "type");
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &onone), "type");
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_SRM, NULL, &o), "format");
    EXPECT_ARG(srs_import(ctx, &in, (srs_format)99, NULL, &o), "format");
    EXPECT_ARG(srs_export(ctx, NULL, NULL, &o), "input");
    EXPECT_ARG(srs_generate(ctx, NULL, NULL), "output");
    EXPECT_ARG(srs_info(ctx, &in, NULL), "summary");
    EXPECT_ARG(srs_info(ctx, NULL, &s), "input");
    EXPECT_ARG(srs_verify(ctx, &none, NULL), "type");
    EXPECT_ARG(srs_forward(ctx, NULL, NULL, &o), "input");
    EXPECT_ARG(srs_inverse(ctx, &in, NULL, NULL), "output");
    EXPECT_ARG(srs_distance(ctx, &in, NULL, NULL, &dr), "input");
    EXPECT_ARG(srs_distance(ctx, &in, &in, NULL, NULL), "result");
    srs_input p = srs_input_path(NULL), m = srs_input_memory(NULL, 5), c = srs_input_callbacks(NULL, NULL, NULL);
    srs_input fd = srs_input_fd(-1);
    EXPECT_ARG(srs_import(ctx, &p, SRS_FORMAT_OBJ, NULL, &o), "path");
    EXPECT_ARG(srs_import(ctx, &m, SRS_FORMAT_OBJ, NULL, &o), "memory");
    EXPECT_ARG(srs_import(ctx, &c, SRS_FORMAT_OBJ, NULL, &o), "read");
    EXPECT_ARG(srs_import(ctx, &fd, SRS_FORMAT_OBJ, NULL, &o), "fd");
    srs_output ob = srs_output_buffer(NULL, 10), oc = srs_output_callback(NULL, NULL), op = srs_output_path("");
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &ob), "buffer");
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &oc), "write");
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &op), "path");
    /* a dynamic output still holding a result is refused, not leaked */
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_OK);
    void *keep = o.data;
    EXPECT_ARG(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o), "srs_output_free");
    CHECK(o.data == keep);
    /* bad options */
    srs_input srm = srs_input_memory(o.data, o.size);
    srs_output o2 = srs_output_dynamic();
    srs_export_options eo = {0};
    eo.format = SRS_FORMAT_OBJ;
    eo.binary = 1;
    EXPECT_ARG(srs_export(ctx, &srm, &eo, &o2), "PLY");
    eo.binary = 0;
    eo.use_level = 1;
    eo.level = 5;
    EXPECT_ARG(srs_export(ctx, &srm, &eo, &o2), "level");
    CHECK(o2.data == NULL);
    srs_generate_options g = {0};
    g.base = "dodecahedron";
    EXPECT_ARG(srs_generate(ctx, &g, &o2), "dodecahedron");
#undef EXPECT_ARG
    /* a success clears the previous error */
    srs_output_free(ctx, &o);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_OK);
    CHECK(srs_ctx_error(ctx) == SRS_OK && srs_ctx_message(ctx)[0] == '\0');
    srs_output_free(ctx, &o);
    srs_output_free(ctx, &o); /* twice is harmless */
    srs_output_free(NULL, &o);
    srs_output_free(ctx, NULL);
    srs_ctx_free(ctx);
}

/* Errors carry the right code and a message naming the element. */
static void test_error_messages(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output o = srs_output_dynamic();
    static const char bogus[] = "v 0 0 0\nbogus 1\n";
    srs_input in = srs_input_memory(bogus, strlen(bogus));
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_E_PARSE);
    CHECK(strstr(srs_ctx_message(ctx), "line 2") != NULL);
    CHECK(o.data == NULL && o.size == 0);
    char *path = tu_write_temp(bogus, strlen(bogus), ".obj");
    in = srs_input_path(path);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_E_PARSE);
    CHECK(strstr(srs_ctx_message(ctx), path) != NULL);
    unlink(path);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &o) == SRS_E_IO); /* gone now */
    CHECK(strstr(srs_ctx_message(ctx), path) != NULL);
    free(path);

    srs_file_summary s;
    in = srs_input_memory(tetra_obj, sizeof tetra_obj - 1); /* not a container */
    CHECK(srs_info(ctx, &in, &s) == SRS_E_FORMAT);
    CHECK(strstr(srs_ctx_message(ctx), "magic") != NULL);

    srs_output srm;
    CHECK(gen_mem(ctx, "octahedron", 3, &srm) == SRS_OK);
    in = srs_input_memory(srm.data, srm.size / 2);
    CHECK(srs_info(ctx, &in, &s) == SRS_E_TRUNCATED);
    unsigned char *dam = malloc(srm.size);
    memcpy(dam, srm.data, srm.size);
    dam[srm.size / 2] ^= 0x40; /* inside level records */
    in = srs_input_memory(dam, srm.size);
    int rc = srs_verify(ctx, &in, NULL);
    CHECK_MSG(rc == SRS_E_CHECKSUM, "%s: %s", srs_error_name(rc), srs_ctx_message(ctx));
    free(dam);

    cb_reader r = reader_of(srm.data, srm.size);
    r.fail_at = 1000;
    in = srs_input_callbacks(cb_read, NULL, &r);
    CHECK(srs_info(ctx, &in, &s) == SRS_E_IO);
    CHECK(strstr(srs_ctx_message(ctx), "callback") != NULL);
    cb_reader r2 = reader_of(tetra_obj, sizeof tetra_obj - 1);
    r2.fail_at = 10;
    in = srs_input_callbacks(cb_read, NULL, &r2);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &o) == SRS_E_IO);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_generate_and_info(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output o = srs_output_dynamic();
    CHECK(srs_generate(ctx, NULL, &o) == SRS_OK);
    /* zero options = the generator's documented defaults, byte for byte */
    srs_gen_params p;
    srs_gen_defaults(&p);
    tu_membuf ref = {0};
    CHECK(srs_gen_write(ctx, &p, tu_membuf_sink(&ref)) == SRS_OK);
    CHECK(same_bytes(ref.data, ref.len, o.data, o.size));
    tu_membuf_free(&ref);

    srs_input in = srs_input_memory(o.data, o.size);
    srs_file_summary s;
    CHECK(srs_info(ctx, &in, &s) == SRS_OK);
    CHECK(s.kind == SRS_FILE_GEOMETRY && s.levels == 6 && s.scalar == 8);
    CHECK(s.base_vertices == 6 && s.base_faces == 8 && s.base_edges == 12 && s.genus == 0);
    CHECK(s.vertices == 4u * 4096 + 2 && s.faces == 8u << 12);
    CHECK(s.file_bytes == o.size && !s.verified && !s.has_orig_index);
    CHECK(strstr(s.producer, "octahedron") != NULL);
    CHECK(srs_verify(ctx, &in, &s) == SRS_OK && s.verified);
    srs_output_free(ctx, &o);

    /* a given base mesh, float32, compressed */
    static const double pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    static const uint32_t tri[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3};
    srs_generate_options g = {0};
    g.base_vertices = 4;
    g.base_faces = 4;
    g.base_positions = pos;
    g.base_triangles = tri;
    g.levels = 2;
    g.float32 = 1;
    g.zstd_level = 3;
    g.amplitude = -1;
    CHECK_MSG(srs_generate(ctx, &g, &o) == SRS_OK, "%s", srs_ctx_message(ctx));
    in = srs_input_memory(o.data, o.size);
    CHECK(srs_info(ctx, &in, &s) == SRS_OK);
    CHECK(s.levels == 2 && s.scalar == 4 && s.zstd_level == 3 && s.base_faces == 4 && s.vertices == 34);
    srs_output_free(ctx, &o);
    /* an invalid given base is named */
    static const uint32_t flipped[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 2, 3};
    g.base_triangles = flipped;
    CHECK(srs_generate(ctx, &g, &o) == SRS_E_TOPOLOGY && o.data == NULL);
    srs_ctx_free(ctx);
}

/* import keeps the input order: export(original_order) gives the input back. */
static void test_import_export_roundtrip(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_input in = srs_input_memory(tetra_obj, sizeof tetra_obj - 1);
    srs_output srm = srs_output_dynamic(), obj = srs_output_dynamic();
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &srm) == SRS_OK);
    srs_input s_in = srs_input_memory(srm.data, srm.size);
    srs_export_options e = {0};
    e.original_order = 1;
    CHECK(srs_export(ctx, &s_in, &e, &obj) == SRS_OK);
    srs_flatmesh a, b;
    CHECK(srs_mesh_parse(ctx, tetra_obj, sizeof tetra_obj - 1, SRS_FMT_OBJ, &a) == SRS_OK);
    CHECK(srs_mesh_parse(ctx, obj.data, obj.size, SRS_FMT_OBJ, &b) == SRS_OK);
    CHECK(a.nv == b.nv && a.nf == b.nf && !memcmp(a.pos, b.pos, a.nv * 3 * sizeof(double)));
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_output_free(ctx, &obj);
    /* level 0 is the base tetrahedron; the format follows a PATH's extension */
    char *path = tmp_path("l0.off");
    srs_output op = srs_output_path(path);
    e.original_order = 0;
    e.use_level = 1;
    e.level = 0;
    CHECK(srs_export(ctx, &s_in, &e, &op) == SRS_OK);
    size_t n = 0;
    unsigned char *got = tu_read_file(path, &n);
    CHECK(got && n > 9 && !memcmp(got, "OFF\n4 4 0", 9));
    free(got);
    unlink(path);
    free(path);
    /* without the original index, original order is refused */
    srs_import_options io = {0};
    io.drop_orig_index = 1;
    srs_output_free(ctx, &srm);
    CHECK(srs_import(ctx, &in, SRS_FORMAT_OBJ, &io, &srm) == SRS_OK);
    s_in = srs_input_memory(srm.data, srm.size);
    e.use_level = 0;
    e.original_order = 1;
    CHECK(srs_export(ctx, &s_in, &e, &obj) == SRS_E_ARG);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

/* Limits of the context apply to every operation. */
static void test_limits(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm, o = srs_output_dynamic();
    CHECK(gen_mem(ctx, "icosahedron", 3, &srm) == SRS_OK);
    srs_output obj = srs_output_dynamic();
    srs_input in = srs_input_memory(srm.data, srm.size);
    CHECK(srs_export(ctx, &in, NULL, &obj) == SRS_OK); /* 642 vertices */

    srs_limits lim = srs_ctx_limits(ctx);
    lim.max_vertices = 100;
    srs_ctx_set_limits(ctx, &lim);
    srs_input oin = srs_input_memory(obj.data, obj.size);
    CHECK(srs_import(ctx, &oin, SRS_FORMAT_AUTO, NULL, &o) == SRS_E_LIMIT);
    CHECK(strstr(srs_ctx_message(ctx), "max_vertices") || strstr(srs_ctx_message(ctx), "limit"));
    CHECK(o.data == NULL);
    CHECK(srs_generate(ctx, NULL, &o) == SRS_E_LIMIT);
    srs_file_summary s;
    CHECK(srs_info(ctx, &in, &s) == SRS_E_LIMIT);

    lim = srs_ctx_limits(ctx);
    lim.max_vertices = (uint64_t)1 << 34;
    lim.max_levels = 2;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(srs_info(ctx, &in, &s) == SRS_E_LIMIT);
    srs_generate_options g = {0};
    g.levels = 3;
    CHECK(srs_generate(ctx, &g, &o) == SRS_E_LIMIT);
    CHECK(srs_import(ctx, &oin, SRS_FORMAT_AUTO, NULL, &o) == SRS_E_LIMIT);

    lim.max_levels = 16;
    lim.max_base_faces = 10;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(srs_info(ctx, &in, &s) == SRS_E_LIMIT); /* 20 base faces */
    g.base = "icosahedron";
    CHECK(srs_generate(ctx, &g, &o) == SRS_E_LIMIT);
    CHECK(strstr(srs_ctx_message(ctx), "max_base_faces") != NULL);
    g.base = "octahedron";
    CHECK(srs_generate(ctx, &g, &o) == SRS_OK);
    srs_output_free(ctx, &o);
    srs_output_free(ctx, &obj);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

/* A failing writer (after any number of bytes) or allocator: the error
 * code, and every byte allocated is given back. */
static void test_failures_free_everything(void)
{
    tf_alloc c;
    tf_alloc_init(&c);
    srs_ctx *ctx = tf_ctx(&c);
    long long base_bytes = (long long)c.live_bytes; /* the context itself */
    srs_output srm;
    CHECK(gen_mem(ctx, "octahedron", 3, &srm) == SRS_OK);
    srs_input gin = srs_input_memory(srm.data, srm.size);
    srs_input oin = srs_input_memory(tetra_obj, sizeof tetra_obj - 1);
    size_t total = srm.size;
    int fails = 0;
    for (long long at = 0; at < (long long)total; at += 1 + at / 2) {
        cb_writer w = {{0}, at, 0};
        srs_output o = srs_output_callback(cb_write, &w);
        srs_generate_options g = {0};
        g.base = "octahedron";
        g.levels = 3;
        int rc = srs_generate(ctx, &g, &o);
        fails += rc == SRS_E_IO;
        CHECK_MSG(rc == SRS_E_IO, "fail at %lld: %s", at, srs_error_name(rc));
        CHECK(strstr(srs_ctx_message(ctx), "callback") != NULL);
        CHECK((long long)c.live_bytes == base_bytes + (long long)srm.data_capacity);
        tu_membuf_free(&w.buf);
        w = (cb_writer){{0}, at / 4, 0};
        o = srs_output_callback(cb_write, &w);
        rc = srs_export(ctx, &gin, NULL, &o);
        CHECK_MSG(rc == SRS_E_IO, "export fail at %lld: %s", at / 4, srs_error_name(rc));
        CHECK((long long)c.live_bytes == base_bytes + (long long)srm.data_capacity);
        tu_membuf_free(&w.buf);
        w = (cb_writer){{0}, at / 2, 0};
        o = srs_output_callback(cb_write, &w);
        rc = srs_import(ctx, &oin, SRS_FORMAT_OBJ, NULL, &o);
        CHECK(rc == SRS_E_IO || (rc == SRS_OK && w.buf.len <= (size_t)at / 2));
        CHECK((long long)c.live_bytes == base_bytes + (long long)srm.data_capacity);
        tu_membuf_free(&w.buf);
    }
    CHECK(fails > 5);
    srs_output_free(ctx, &srm);
    CHECK((long long)c.live_bytes == base_bytes && c.live_blocks == 1);

    /* the allocator fails at the k-th allocation, for every k until success */
    int ok = 0;
    for (long long k = 0; k < 2000 && !ok; k++) {
        tf_alloc_arm(&c, (uint64_t)k + 1, 1); /* the allocations after the first k fail */
        srs_output o = srs_output_dynamic();
        int rc = srs_import(ctx, &oin, SRS_FORMAT_OBJ, NULL, &o);
        tf_alloc_arm(&c, 0, 0);
        if (rc == SRS_OK) {
            ok = 1;
            srs_output_free(ctx, &o);
        } else {
            CHECK_MSG(rc == SRS_E_NOMEM, "k=%lld: %s %s", k, srs_error_name(rc), srs_ctx_message(ctx));
            CHECK(o.data == NULL && o.size == 0);
        }
        CHECK_MSG((long long)c.live_bytes == base_bytes, "k=%lld: %lld bytes left", k,
                  (long long)c.live_bytes - base_bytes);
    }
    CHECK(ok);
    srs_ctx_free(ctx);
    CHECK(c.live_bytes == 0 && c.live_blocks == 0);
    tf_alloc_done(&c);
}

static void test_distance(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output a, b, obj = srs_output_dynamic();
    CHECK(gen_mem(ctx, "octahedron", 3, &a) == SRS_OK);
    srs_generate_options g = {0};
    g.levels = 3;
    g.amplitude = 0.05;
    b = srs_output_dynamic();
    CHECK(srs_generate(ctx, &g, &b) == SRS_OK);
    srs_input ia = srs_input_memory(a.data, a.size), ib = srs_input_memory(b.data, b.size);
    CHECK(srs_export(ctx, &ia, NULL, &obj) == SRS_OK);
    srs_input iobj = srs_input_memory(obj.data, obj.size);
    srs_distance_result r;
    srs_distance_options o = {0};
    o.samples = 20000;
    /* a .srm against its own finest level as OBJ: the same surface */
    CHECK_MSG(srs_distance(ctx, &ia, &iobj, &o, &r) == SRS_OK, "%s", srs_ctx_message(ctx));
    CHECK(r.rms < 1e-9 * r.diagonal && r.hausdorff < 1e-9 * r.diagonal && r.psnr > 150);
    CHECK(r.samples_a >= 10000 && r.samples_b >= 10000 && r.diagonal > 1);
    /* a different displacement: a positive, symmetric distance */
    srs_distance_result r2;
    CHECK(srs_distance(ctx, &ia, &ib, &o, &r2) == SRS_OK);
    CHECK(r2.rms > 1e-4 * r2.diagonal && r2.hausdorff >= r2.rms && isfinite(r2.psnr));
    CHECK(r2.rms == (r2.rms_ab > r2.rms_ba ? r2.rms_ab : r2.rms_ba));
    /* explicit formats; a mismatch is reported */
    o.format_a = SRS_FORMAT_SRM;
    o.format_b = SRS_FORMAT_OBJ;
    CHECK(srs_distance(ctx, &ia, &iobj, &o, &r) == SRS_OK);
    o.format_b = SRS_FORMAT_SRM;
    CHECK(srs_distance(ctx, &ia, &iobj, &o, &r) == SRS_E_FORMAT);
    srs_output_free(ctx, &a);
    srs_output_free(ctx, &b);
    srs_output_free(ctx, &obj);
    srs_ctx_free(ctx);
}

static int op_forward(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_forward(ctx, in, NULL, out);
}

static void test_transform(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm, srw = srs_output_dynamic(), back = srs_output_dynamic();
    CHECK(gen_mem(ctx, "icosahedron", 3, &srm) == SRS_OK);
    check_all_inputs(ctx, srm.data, srm.size, ".srm", op_forward);
    srs_input in = srs_input_memory(srm.data, srm.size);
    CHECK_MSG(srs_forward(ctx, &in, NULL, &srw) == SRS_OK, "%s", srs_ctx_message(ctx));
    srs_input w = srs_input_memory(srw.data, srw.size);
    srs_file_summary s;
    CHECK(srs_info(ctx, &w, &s) == SRS_OK && s.kind == SRS_FILE_WAVELET && s.levels == 3);
    srs_output o = srs_output_dynamic();
    CHECK(srs_forward(ctx, &w, NULL, &o) == SRS_E_KIND && o.data == NULL);
    CHECK(srs_inverse(ctx, &in, NULL, &o) == SRS_E_KIND);
    CHECK(srs_export(ctx, &w, NULL, &o) == SRS_E_KIND);
    CHECK_MSG(srs_inverse(ctx, &w, NULL, &back) == SRS_OK, "%s", srs_ctx_message(ctx));
    /* the round trip gives the positions back to rounding */
    srs_output e1 = srs_output_dynamic(), e2 = srs_output_dynamic();
    srs_input ib = srs_input_memory(back.data, back.size);
    srs_export_options eo = {0};
    eo.format = SRS_FORMAT_PLY;
    eo.binary = 1;
    CHECK(srs_export(ctx, &in, &eo, &e1) == SRS_OK && srs_export(ctx, &ib, &eo, &e2) == SRS_OK);
    srs_flatmesh m1, m2;
    CHECK(srs_mesh_parse(ctx, e1.data, e1.size, SRS_FMT_PLY, &m1) == SRS_OK);
    CHECK(srs_mesh_parse(ctx, e2.data, e2.size, SRS_FMT_PLY, &m2) == SRS_OK);
    CHECK(m1.nv == m2.nv && m1.nf == m2.nf && !memcmp(m1.tri, m2.tri, m1.nf * 12));
    double worst = 0;
    for (uint64_t i = 0; i < 3 * m1.nv && m1.nv == m2.nv; i++)
        worst = fmax(worst, fabs(m1.pos[i] - m2.pos[i]));
    CHECK_MSG(worst < 1e-12, "max error %g", worst);
    srs_flatmesh_free(ctx, &m1);
    srs_flatmesh_free(ctx, &m2);
    srs_output *all[] = {&srm, &srw, &back, &e1, &e2};
    for (int k = 0; k < 5; k++) srs_output_free(ctx, all[k]);
    srs_ctx_free(ctx);
}

static int op_encode(srs_ctx *ctx, const srs_input *in, srs_output *out)
{
    return srs_encode(ctx, in, NULL, out);
}

static void test_codec(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm, srz = srs_output_dynamic(), dec = srs_output_dynamic(), part = srs_output_dynamic();
    CHECK(gen_mem(ctx, "octahedron", 3, &srm) == SRS_OK);
    check_all_inputs(ctx, srm.data, srm.size, ".srm", op_encode);
    srs_input in = srs_input_memory(srm.data, srm.size);
    CHECK_MSG(srs_encode(ctx, &in, NULL, &srz) == SRS_OK, "%s", srs_ctx_message(ctx));
    srs_input z = srs_input_memory(srz.data, srz.size);
    CHECK_MSG(srs_decode(ctx, &z, NULL, &dec) == SRS_OK, "%s", srs_ctx_message(ctx));
    srs_input d = srs_input_memory(dec.data, dec.size);
    srs_file_summary s;
    CHECK(srs_info(ctx, &d, &s) == SRS_OK && s.kind == SRS_FILE_GEOMETRY && s.levels == 3);
    /* a prefix decodes too; a coarser level on request */
    srs_decode_options o = {0};
    o.max_bytes = srz.size / 2;
    o.use_level = 1;
    o.level = 1;
    CHECK_MSG(srs_decode(ctx, &z, &o, &part) == SRS_OK, "%s", srs_ctx_message(ctx));
    d = srs_input_memory(part.data, part.size);
    CHECK(srs_info(ctx, &d, &s) == SRS_OK && s.levels == 1);
    srs_output bad = srs_output_dynamic();
    CHECK(srs_decode(ctx, &in, NULL, &bad) == SRS_E_KIND && bad.data == NULL);
    srs_encode_options eo = {0};
    eo.max_bytes = 10; /* below header + base mesh */
    CHECK(srs_encode(ctx, &in, &eo, &bad) == SRS_E_ARG && bad.data == NULL);
    srs_output *all[] = {&srm, &srz, &dec, &part};
    for (int k = 0; k < 4; k++) srs_output_free(ctx, all[k]);
    srs_ctx_free(ctx);
}

/* Open descriptors of this process (a leaked spool file would show). */
static int open_fds(void)
{
    DIR *d = opendir("/proc/self/fd");
    int n = 0;
    if (!d) return -1;
    for (struct dirent *e; (e = readdir(d));) n += e->d_name[0] != '.';
    closedir(d);
    return n;
}

/* Runs op on data through a pipe fed by a thread. */
static int via_pipe(srs_ctx *ctx, const void *data, size_t len, op_fn op, srs_output *o)
{
    pthread_t t;
    feeder f;
    int fd = pipe_input(data, len, &t, &f);
    if (fd < 0) return -1;
    srs_input in = srs_input_fd(fd);
    int rc = op(ctx, &in, o);
    close(fd); /* the feeder then sees EPIPE (SIGPIPE is ignored) */
    pthread_join(t, NULL);
    return rc;
}

static void set_max_input(srs_ctx *ctx, uint64_t n)
{
    srs_limits l = srs_ctx_limits(ctx);
    l.max_input_bytes = n;
    srs_ctx_set_limits(ctx, &l);
}

/* max_input_bytes bounds every copy the library makes of an input (pipe,
 * callback, memory spool, SRS_INPUT_NO_MAP), to the byte; mapped files and
 * in-place memory are not copies. A refused input leaves no allocation, no
 * descriptor and no file behind. */
static void test_input_limit(void)
{
    signal(SIGPIPE, SIG_IGN);
    tf_alloc c;
    tf_alloc_init(&c);
    srs_ctx *ctx = tf_ctx(&c);
    CHECK(srs_ctx_limits(ctx).max_input_bytes == (uint64_t)1 << 34);
    srs_output srm;
    CHECK(gen_mem(ctx, "icosahedron", 3, &srm) == SRS_OK);
    size_t tl = sizeof tetra_obj - 1;
    char *path = tu_write_temp(srm.data, srm.size, ".srm");
    char *tpath = tu_write_temp(tetra_obj, tl, ".obj");
    char *dir = tmp_path("spooldir");
    CHECK(mkdir(dir, 0700) == 0);
    const char *old_tmp = getenv("TMPDIR");
    char *saved = old_tmp ? strdup(old_tmp) : NULL;
    setenv("TMPDIR", dir, 1); /* the spool files would appear here, if named */

    struct { const void *data; size_t len; op_fn op; const char *p; } cases[] = {
        {srm.data, srm.size, op_info, path}, {srm.data, srm.size, op_export_ply, path},
        {tetra_obj, tl, op_import, tpath}};
    for (int k = 0; k < 3; k++) {
        const void *data = cases[k].data;
        size_t len = cases[k].len;
        int container = cases[k].op != op_import;
        for (int over = 0; over <= 1; over++) {
            /* over: the limit is one byte short of the input; else exact */
            set_max_input(ctx, len - (size_t)over);
            int want = over ? SRS_E_LIMIT : SRS_OK;
            uint64_t bytes0 = c.live_bytes;
            int fds0 = open_fds();
            srs_output o = srs_output_dynamic();
            cb_reader r = reader_of(data, len);
            srs_input in = srs_input_callbacks(cb_read, NULL, &r);
            int rc = cases[k].op(ctx, &in, &o);
            CHECK_MSG(rc == want, "case %d callback over=%d: %d %s", k, over, rc, srs_ctx_message(ctx));
            if (over) CHECK(strstr(srs_ctx_message(ctx), "max_input_bytes") && o.data == NULL);
            srs_output_free(ctx, &o);
            rc = via_pipe(ctx, data, len, cases[k].op, &o);
            CHECK_MSG(rc == want, "case %d pipe over=%d: %d %s", k, over, rc, srs_ctx_message(ctx));
            if (over) CHECK(strstr(srs_ctx_message(ctx), "max_input_bytes") && o.data == NULL);
            srs_output_free(ctx, &o);
            in = srs_input_path(cases[k].p);
            in.flags = SRS_INPUT_NO_MAP;
            rc = cases[k].op(ctx, &in, &o);
            CHECK_MSG(rc == want, "case %d copied path over=%d: %d %s", k, over, rc, srs_ctx_message(ctx));
            if (over) CHECK(strstr(srs_ctx_message(ctx), "max_input_bytes") != NULL);
            srs_output_free(ctx, &o);
            /* memory: a container is spooled (a copy), a text mesh parsed in place */
            in = srs_input_memory(data, len);
            rc = cases[k].op(ctx, &in, &o);
            CHECK_MSG(rc == (container ? want : SRS_OK), "case %d memory over=%d: %d %s", k, over, rc,
                      srs_ctx_message(ctx));
            srs_output_free(ctx, &o);
            /* a mapped file is not a copy */
            in = srs_input_path(cases[k].p);
            CHECK_MSG(cases[k].op(ctx, &in, &o) == SRS_OK, "case %d mapped: %s", k, srs_ctx_message(ctx));
            srs_output_free(ctx, &o);
            CHECK(c.live_bytes == bytes0);
            CHECK(open_fds() == fds0);
            CHECK(count_files(dir, "") == 2); /* "." and ".." */
        }
    }
    /* 0: no limit */
    set_max_input(ctx, 0);
    cb_reader r = reader_of(srm.data, srm.size);
    srs_input in = srs_input_callbacks(cb_read, NULL, &r);
    srs_file_summary s;
    CHECK(srs_info(ctx, &in, &s) == SRS_OK && s.spooled == 1);
    /* the summary says which inputs were copied */
    in = srs_input_memory(srm.data, srm.size);
    CHECK(srs_info(ctx, &in, &s) == SRS_OK && s.spooled == 1);
    in = srs_input_path(path);
    CHECK(srs_info(ctx, &in, &s) == SRS_OK && s.spooled == 0);
    in.flags = SRS_INPUT_NO_MAP;
    CHECK(srs_info(ctx, &in, &s) == SRS_OK && s.spooled == 1);
    if (saved) setenv("TMPDIR", saved, 1);
    else unsetenv("TMPDIR");
    free(saved);
    rmdir(dir);
    free(dir);
    unlink(path);
    unlink(tpath);
    free(path);
    free(tpath);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
    CHECK(c.live_blocks == 0);
    tf_alloc_done(&c);
}

/* ---- SIGBUS: a mapped file truncated while in use ----------------------- */

typedef struct {
    const char *path;
    int calls;
} truncator;

/* Progress callback: after the first level, someone truncates the file. */
static void truncate_after_first(void *opaque, const char *stage, uint64_t done, uint64_t total)
{
    (void)stage;
    (void)total;
    truncator *t = opaque;
    if (done >= 1 && t->calls++ == 0) CHECK(truncate(t->path, 0) == 0);
}

static void on_sigbus(int sig)
{
    (void)sig;
    _exit(77);
}

/* srs_inverse reads each level's coefficients when it reaches it, so a
 * truncation after level 1 hits the later reads. */
static int inverse_truncated(const char *path, unsigned flags, srs_output *out)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    truncator t = {path, 0};
    srs_ctx_set_progress(ctx, truncate_after_first, &t);
    srs_input in = srs_input_path(path);
    in.flags = flags;
    int rc = srs_inverse(ctx, &in, NULL, out);
    if (rc) printf("  inverse: %s: %s\n", srs_error_name(rc), srs_ctx_message(ctx));
    srs_ctx_free(ctx);
    return t.calls ? rc : -1;
}

static void test_truncated_while_mapped(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm, srw = srs_output_dynamic(), ref = srs_output_dynamic();
    CHECK(gen_mem(ctx, "icosahedron", 5, &srm) == SRS_OK);
    srs_input in = srs_input_memory(srm.data, srm.size);
    CHECK(srs_forward(ctx, &in, NULL, &srw) == SRS_OK);
    srs_input w = srs_input_memory(srw.data, srw.size);
    CHECK(srs_inverse(ctx, &w, NULL, &ref) == SRS_OK);
    char *path = tu_write_temp(srw.data, srw.size, ".srw");

    /* mapped (the default): SIGBUS, shown in a child process */
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_sigbus;
        sigaction(SIGBUS, &sa, NULL);
        srs_output o = srs_output_dynamic();
        int rc = inverse_truncated(path, 0, &o);
        _exit(rc == SRS_OK ? 0 : 1);
    }
    int status = 0;
    CHECK(pid > 0 && waitpid(pid, &status, 0) == pid);
    int bus = (WIFEXITED(status) && WEXITSTATUS(status) == 77) ||
              (WIFSIGNALED(status) && WTERMSIG(status) == SIGBUS);
    CHECK_MSG(bus, "mapped input truncated under the mapping: status %#x, expected SIGBUS", status);

    /* SRS_INPUT_NO_MAP: the copy is private, the run is unaffected */
    FILE *f = fopen(path, "wb");
    CHECK(f && fwrite(srw.data, 1, srw.size, f) == srw.size);
    if (f) fclose(f);
    srs_output o = srs_output_dynamic();
    CHECK(inverse_truncated(path, SRS_INPUT_NO_MAP, &o) == SRS_OK);
    CHECK(same_bytes(ref.data, ref.size, o.data, o.size));
    srs_output_free(ctx, &o);

    /* a file already short when copied: a clean error, not a crash */
    CHECK(truncate(path, (off_t)(srw.size / 2)) == 0);
    in = srs_input_path(path);
    in.flags = SRS_INPUT_NO_MAP;
    int rc = srs_inverse(ctx, &in, NULL, &o);
    CHECK_MSG(rc == SRS_E_TRUNCATED || rc == SRS_E_FORMAT || rc == SRS_E_CHECKSUM, "%s",
              srs_error_name(rc));
    CHECK(o.data == NULL);
    unlink(path);
    free(path);
    srs_output *all[] = {&srm, &srw, &ref};
    for (int k = 0; k < 3; k++) srs_output_free(ctx, all[k]);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_error_names);
    RUN(test_import_every_input);
    RUN(test_export_info_every_input);
    RUN(test_every_output);
    RUN(test_path_output_atomic);
    RUN(test_bad_arguments);
    RUN(test_error_messages);
    RUN(test_generate_and_info);
    RUN(test_import_export_roundtrip);
    RUN(test_limits);
    RUN(test_failures_free_everything);
    RUN(test_distance);
    RUN(test_transform);
    RUN(test_codec);
    RUN(test_input_limit);
    RUN(test_truncated_while_mapped);
    return test_summary();
}
