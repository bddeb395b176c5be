/* test_api_front.c -- the front-end building blocks of srstream.h: committed
 * output files, format sniffing, text meshes in memory, readers (summary,
 * walk, level cursor, srs_input_reader), the transform scheme and result,
 * srs_analyze_mesh against the internal analyze, and srs_mpi without MPI. */
#include "testutil.h"
#include "faults.h"

#include "srstream.h"
#include "container/container.h"
#include "fit/analyze.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

static char *tmp_path(const char *name)
{
    const char *dir = getenv("TMPDIR");
    char *p = malloc(4096);
    snprintf(p, 4096, "%s/srs-front-%d-%s", dir && *dir ? dir : "/tmp", (int)getpid(), name);
    return p;
}

static const char *tmp_dir(void)
{
    const char *dir = getenv("TMPDIR");
    return dir && *dir ? dir : "/tmp";
}

/* Files in the temporary directory whose name starts with prefix. */
static int count_files(const char *prefix)
{
    DIR *d = opendir(tmp_dir());
    int n = 0;
    if (!d) return -1;
    for (struct dirent *e; (e = readdir(d));)
        if (!strncmp(e->d_name, prefix, strlen(prefix))) n++;
    closedir(d);
    return n;
}

static int gen_mem(srs_ctx *ctx, const char *base, unsigned levels, srs_output *out)
{
    srs_generate_options g = {0};
    g.base = base;
    g.levels = levels;
    *out = srs_output_dynamic();
    return srs_generate(ctx, &g, out);
}

static void test_commit(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    char *path = tmp_path("commit.bin");
    char prefix[64];
    snprintf(prefix, sizeof prefix, "srs-front-%d-commit.bin.tmp-", (int)getpid());
    unlink(path);
    mode_t old = umask(027);
    srs_commit *c = NULL;
    CHECK(srs_commit_open(ctx, path, &c) == SRS_OK && c);
    CHECK(srs_commit_fd(c) >= 0);
    const char *tmp = srs_commit_temp_path(c);
    CHECK(tmp && !strncmp(tmp, path, strlen(path)) && strstr(tmp, ".tmp-"));
    struct stat st;
    CHECK(stat(tmp, &st) == 0 && (st.st_mode & 0777) == (0666 & ~027));
    CHECK(access(path, F_OK) != 0); /* nothing at path before the commit */
    CHECK(write(srs_commit_fd(c), "abc", 3) == 3);
    CHECK(srs_commit_finish(c) == SRS_OK);
    CHECK(stat(path, &st) == 0 && st.st_size == 3 && (st.st_mode & 0777) == 0640);
    CHECK(count_files(prefix) == 0);
    umask(old);

    /* abort: the temporary file goes, an existing path stays */
    CHECK(srs_commit_open(ctx, path, &c) == SRS_OK);
    CHECK(write(srs_commit_fd(c), "xxxxxx", 6) == 6);
    CHECK(count_files(prefix) == 1);
    srs_commit_abort(c);
    CHECK(count_files(prefix) == 0);
    CHECK(stat(path, &st) == 0 && st.st_size == 3);
    srs_commit_abort(NULL);

    /* a failed rename (the target became a non-empty directory) leaves nothing */
    unlink(path);
    CHECK(mkdir(path, 0700) == 0);
    char inner[4200];
    snprintf(inner, sizeof inner, "%s/x", path);
    int fd = open(inner, O_WRONLY | O_CREAT, 0600);
    CHECK(fd >= 0);
    close(fd);
    CHECK(srs_commit_open(ctx, path, &c) == SRS_OK);
    CHECK(srs_commit_finish(c) == SRS_E_IO);
    CHECK(strstr(srs_ctx_message(ctx), "cannot rename") != NULL);
    CHECK(count_files(prefix) == 0);
    unlink(inner);
    rmdir(path);

    /* an operation's PATH output uses the same mechanism: no temporary file
     * after a failure, nothing at path */
    srs_output o = srs_output_path(path);
    srs_input bad = srs_input_memory("not a container", 15);
    CHECK(srs_forward(ctx, &bad, NULL, &o) != SRS_OK);
    CHECK(access(path, F_OK) != 0 && count_files(prefix) == 0);

    /* arguments */
    CHECK(srs_commit_open(NULL, path, &c) == SRS_E_ARG);
    CHECK(srs_commit_open(ctx, NULL, &c) == SRS_E_ARG && c == NULL);
    CHECK(srs_commit_open(ctx, path, NULL) == SRS_E_ARG);
    CHECK(srs_commit_finish(NULL) == SRS_E_ARG);
    CHECK(srs_commit_fd(NULL) == -1 && srs_commit_temp_path(NULL) == NULL);
    char nodir[4200];
    snprintf(nodir, sizeof nodir, "%s/no-such-dir/x", tmp_dir());
    errno = 0;
    CHECK(srs_commit_open(ctx, nodir, &c) == SRS_E_IO && c == NULL && errno == ENOENT);
    free(path);
    srs_ctx_free(ctx);
}

static void test_sniff_and_names(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = srs_output_dynamic(), srw = srs_output_dynamic();
    CHECK(gen_mem(ctx, "octahedron", 2, &srm) == SRS_OK);
    srs_input in = srs_input_memory(srm.data, srm.size);
    CHECK(srs_forward(ctx, &in, NULL, &srw) == SRS_OK);
    CHECK(srs_sniff(srm.data, srm.size) == SRS_SNIFF_SRM);
    CHECK(srs_sniff(srw.data, 32) == SRS_SNIFF_SRW);
    CHECK(srs_sniff(srm.data, 10) == SRS_SNIFF_UNKNOWN); /* too short to tell the kind */
    CHECK(srs_sniff("\x89SRZ\r\n\x1a\n....", 12) == SRS_SNIFF_SRZ);
    CHECK(srs_sniff("v 1 2 3\nf 1 2 3\n", 16) == SRS_SNIFF_OBJ);
    CHECK(srs_sniff("ply\nformat ascii 1.0\n", 21) == SRS_SNIFF_PLY);
    CHECK(srs_sniff("OFF\n3 1 0\n", 10) == SRS_SNIFF_OFF);
    CHECK(srs_sniff("\x89SRS\n\x1a\n", 7) == SRS_SNIFF_UNKNOWN); /* damaged magic */
    CHECK(srs_sniff("hello", 5) == SRS_SNIFF_UNKNOWN);
    CHECK(srs_sniff(NULL, 0) == SRS_SNIFF_UNKNOWN);
    CHECK(srs_format_from_name("a/b.PLY") == SRS_FORMAT_PLY);
    CHECK(srs_format_from_name("off") == SRS_FORMAT_OFF);
    CHECK(srs_format_from_name("x.obj") == SRS_FORMAT_OBJ);
    CHECK(srs_format_from_name("x.srm") == SRS_FORMAT_AUTO);
    CHECK(srs_format_from_name(NULL) == SRS_FORMAT_AUTO);
    CHECK(strstr(srs_generate_base_names(), "octahedron") != NULL);
    srs_output_free(ctx, &srm);
    srs_output_free(ctx, &srw);
    srs_ctx_free(ctx);
}

static void test_mesh_load(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    static const char off[] = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    srs_input in = srs_input_memory(off, sizeof off - 1);
    srs_flat_mesh m;
    CHECK(srs_mesh_load(ctx, &in, SRS_FORMAT_AUTO, &m) == SRS_OK);
    CHECK(m.vertices == 4 && m.faces == 4 && m.positions[3] == 1.0 && m.triangles[1] == 2);
    srs_mesh_free(ctx, &m);
    CHECK(m.positions == NULL && m.vertices == 0);
    srs_mesh_free(ctx, NULL);
    srs_mesh_free(NULL, &m);
    srs_input bad = srs_input_memory("OFF\n4 4 0\n0 0 0\n", 16);
    CHECK(srs_mesh_load(ctx, &bad, SRS_FORMAT_OFF, &m) == SRS_E_PARSE && m.positions == NULL);
    CHECK(srs_mesh_load(ctx, &in, SRS_FORMAT_SRM, &m) == SRS_E_ARG);
    CHECK(srs_mesh_load(ctx, NULL, SRS_FORMAT_AUTO, &m) == SRS_E_ARG);
    CHECK(srs_mesh_load(ctx, &in, SRS_FORMAT_AUTO, NULL) == SRS_E_ARG);
    CHECK(srs_mesh_load(NULL, &in, SRS_FORMAT_AUTO, &m) == SRS_E_ARG);
    srs_ctx_free(ctx);
}

typedef struct {
    uint64_t rows[32];
    uint64_t id_sum;
    double xyz_sum, coef_sum;
    int stop_after;
    int calls;
} walk_count;

static int count_rows(void *opaque, const srs_rows *r)
{
    walk_count *w = opaque;
    w->rows[r->level] += r->count;
    for (uint64_t i = 0; i < r->count; i++) {
        w->id_sum += r->id[i];
        for (int k = 0; k < 3; k++) {
            w->xyz_sum += fabs(r->xyz[3 * i + k]);
            if (r->coef) w->coef_sum += fabs(r->coef[3 * i + k]);
        }
    }
    return ++w->calls == w->stop_after ? 77 : 0;
}

static void test_reader(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = srs_output_dynamic(), srw = srs_output_dynamic();
    CHECK(gen_mem(ctx, "torus", 3, &srm) == SRS_OK);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_reader *r = NULL;
    CHECK(srs_reader_open(ctx, &in, &r) == SRS_OK && r);
    CHECK(srs_reader_kind(r) == SRS_FILE_GEOMETRY && srs_reader_levels(r) == 3);
    CHECK(srs_reader_expect(r, SRS_FILE_GEOMETRY) == SRS_OK);
    CHECK(srs_reader_expect(r, SRS_FILE_WAVELET) == SRS_E_KIND);
    CHECK(strstr(srs_ctx_message(ctx), "where a wavelet (.srw) file is expected") != NULL);

    /* the summary agrees with srs_info, plus its own fields */
    srs_file_summary a, b;
    CHECK(srs_info(ctx, &in, &a) == SRS_OK);
    srs_summary_options so = {1, 1};
    CHECK(srs_reader_summary(r, &so, &b) == SRS_OK);
    CHECK(b.verified && b.has_bbox && a.vertices == b.vertices && a.base_faces == b.base_faces);
    uint64_t hist = 0, records = 0;
    for (int k = 0; k < 17; k++) hist += b.valence_histogram[k];
    for (unsigned l = 0; l <= b.levels; l++) records += b.level[l].records;
    CHECK(hist == b.base_vertices && records == b.vertices);
    CHECK(b.level[1].blocks > 0 && b.level[1].raw_bytes == b.level[1].records * 3 * 8);
    CHECK(b.bbox_min[0] < b.bbox_max[0] && b.bbox_min[2] < b.bbox_max[2]);
    CHECK(srs_reader_summary(r, NULL, &b) == SRS_OK && !b.has_bbox && !b.verified);

    /* walk of a .srm: every vertex once, positions only */
    walk_count w;
    memset(&w, 0, sizeof w);
    CHECK(srs_reader_walk(r, count_rows, &w) == SRS_OK);
    CHECK(w.rows[0] == b.base_vertices && w.coef_sum == 0);
    uint64_t all = 0;
    for (unsigned l = 0; l <= 3; l++) all += w.rows[l];
    CHECK(all == b.vertices && w.id_sum == all * (all - 1) / 2); /* the ids are 0..V-1 */
    walk_count stop;
    memset(&stop, 0, sizeof stop);
    stop.stop_after = 2;
    CHECK(srs_reader_walk(r, count_rows, &stop) == 77 && stop.calls == 2);

    /* srs_input_reader: operations read the reader's own copy */
    srs_input rin = srs_input_reader(r);
    srs_transform_result res;
    srs_transform_options to = {0};
    to.result = &res;
    CHECK(srs_forward(ctx, &rin, &to, &srw) == SRS_OK);
    CHECK(res.levels == 3 && res.vertices == b.vertices && res.level[3].coefficients == b.level[3].records);
    srs_output srw2 = srs_output_dynamic();
    CHECK(srs_forward(ctx, &in, NULL, &srw2) == SRS_OK);
    CHECK(srw.size == srw2.size && !memcmp(srw.data, srw2.data, srw.size));
    srs_output_free(ctx, &srw2);

    /* walk of a .srw: coefficients and details, ids as in the .srm */
    srs_input win = srs_input_memory(srw.data, srw.size);
    srs_reader *rw = NULL;
    CHECK(srs_reader_open(ctx, &win, &rw) == SRS_OK);
    walk_count ww;
    memset(&ww, 0, sizeof ww);
    CHECK(srs_reader_walk(rw, count_rows, &ww) == SRS_OK);
    CHECK(ww.id_sum == w.id_sum && ww.rows[0] == w.rows[0]);
    CHECK(ww.coef_sum > 0 && ww.rows[3] == b.level[3].records);
    uint32_t nf = 0;
    const uint32_t *fv = srs_reader_base_faces(rw, &nf);
    CHECK(fv && nf == b.base_faces && fv[0] < b.base_vertices);
    CHECK(srs_reader_base_faces(NULL, &nf) == NULL && nf == 0);
    srs_level_cursor *lc = NULL;
    CHECK(srs_level_cursor_open(rw, 1, &lc) == SRS_E_KIND && lc == NULL);
    srs_reader_free(rw);

    /* level cursor: the arrays srs_export writes */
    CHECK(srs_level_cursor_open(r, 4, &lc) == SRS_E_ARG);
    CHECK(srs_level_cursor_open(r, 2, &lc) == SRS_OK && lc);
    uint64_t nv2, nf2;
    srs_level_cursor_counts(lc, &nv2, &nf2);
    CHECK(nv2 == b.level[0].records + b.level[1].records + b.level[2].records && nf2 == (uint64_t)b.base_faces << 4);
    double xyz[3 * 100];
    uint32_t tri[3 * 100];
    size_t got;
    uint64_t vseen = 0, fseen = 0, maxidx = 0;
    while (srs_level_cursor_vertices(lc, xyz, 100, &got) == SRS_OK && got) vseen += got;
    while (srs_level_cursor_faces(lc, tri, 100, &got) == SRS_OK && got) {
        for (size_t q = 0; q < 3 * got; q++) maxidx = tri[q] > maxidx ? tri[q] : maxidx;
        fseen += got;
    }
    CHECK(vseen == nv2 && fseen == nf2 && maxidx == nv2 - 1);
    CHECK(srs_level_cursor_vertices(lc, NULL, 1, &got) == SRS_E_ARG);
    srs_level_cursor_free(lc);
    srs_level_cursor_free(NULL);
    srs_level_cursor_counts(NULL, &nv2, &nf2);
    CHECK(nv2 == 0 && nf2 == 0);

    /* arguments, corrupt input, NULL frees */
    CHECK(srs_reader_open(NULL, &in, &r) == SRS_E_ARG);
    CHECK(srs_reader_open(ctx, NULL, &rw) == SRS_E_ARG && rw == NULL);
    CHECK(srs_reader_open(ctx, &in, NULL) == SRS_E_ARG);
    unsigned char *bad = malloc(srm.size);
    memcpy(bad, srm.data, srm.size);
    bad[0] = 'X';
    srs_input bin = srs_input_memory(bad, srm.size);
    CHECK(srs_reader_open(ctx, &bin, &rw) == SRS_E_FORMAT && rw == NULL);
    bin = srs_input_memory(bad, 40);
    memcpy(bad, srm.data, 40);
    CHECK(srs_reader_open(ctx, &bin, &rw) != SRS_OK && rw == NULL);
    free(bad);
    CHECK(srs_reader_summary(NULL, NULL, &b) == SRS_E_ARG);
    CHECK(srs_reader_summary(r, NULL, NULL) == SRS_E_ARG);
    CHECK(srs_reader_walk(NULL, count_rows, &w) == SRS_E_ARG);
    CHECK(srs_reader_walk(r, NULL, &w) == SRS_E_ARG);
    CHECK(srs_reader_expect(NULL, SRS_FILE_GEOMETRY) == SRS_E_ARG);
    CHECK(srs_reader_kind(NULL) == 0 && srs_reader_levels(NULL) == 0);
    srs_input none = srs_input_reader(NULL);
    srs_file_summary s3;
    CHECK(srs_info(ctx, &none, &s3) == SRS_E_ARG);
    srs_reader_free(NULL);
    srs_reader_free(r);
    srs_output_free(ctx, &srm);
    srs_output_free(ctx, &srw);
    srs_ctx_free(ctx);
}

/* A path reader is reopened by name; a pipe-like callback input is read once. */
typedef struct {
    const unsigned char *d;
    size_t n, at;
    int reads_past_end;
} once_src;

static int64_t once_read(void *opaque, void *buf, size_t len)
{
    once_src *s = opaque;
    if (s->at >= s->n) {
        s->reads_past_end++;
        return 0;
    }
    size_t k = s->n - s->at < len ? s->n - s->at : len;
    memcpy(buf, s->d + s->at, k);
    s->at += k;
    return (int64_t)k;
}

static void test_reader_inputs(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = srs_output_dynamic();
    CHECK(gen_mem(ctx, "disk", 3, &srm) == SRS_OK);
    char *path = tmp_path("reader.srm");
    srs_input min = srs_input_memory(srm.data, srm.size);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    CHECK(fd >= 0 && write(fd, srm.data, srm.size) == (ssize_t)srm.size);
    close(fd);
    srs_input pin = srs_input_path(path);
    once_src src = {srm.data, srm.size, 0, 0};
    srs_input cin = srs_input_callbacks(once_read, NULL, &src);
    srs_input ins[3] = {pin, cin, min};
    srs_output ref = srs_output_dynamic();
    srs_export_options eo = {0};
    CHECK(srs_export(ctx, &min, &eo, &ref) == SRS_OK);
    for (int k = 0; k < 3; k++) {
        srs_reader *r = NULL;
        CHECK_MSG(srs_reader_open(ctx, &ins[k], &r) == SRS_OK, "%d %s", k, srs_ctx_message(ctx));
        srs_input rin = srs_input_reader(r);
        for (int twice = 0; twice < 2; twice++) {
            srs_output o = srs_output_dynamic();
            CHECK(srs_export(ctx, &rin, &eo, &o) == SRS_OK);
            CHECK(o.size == ref.size && !memcmp(o.data, ref.data, o.size));
            srs_output_free(ctx, &o);
        }
        srs_file_summary s;
        CHECK(srs_verify(ctx, &rin, &s) == SRS_OK && s.spooled == (k > 0));
        srs_reader_free(r);
    }
    CHECK(src.reads_past_end == 1); /* the callback was drained once */
    unlink(path);
    free(path);
    srs_output_free(ctx, &ref);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

/* A pipe is spooled once by the reader; operations on srs_input_reader read
 * the reader's copy and say that it is one. */
static void test_reader_pipe(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = srs_output_dynamic();
    CHECK(gen_mem(ctx, "tetrahedron", 2, &srm) == SRS_OK);
    CHECK(srm.size < 60000); /* fits in a pipe's buffer: no writer thread needed */
    int p[2];
    CHECK(pipe(p) == 0);
    CHECK(write(p[1], srm.data, srm.size) == (ssize_t)srm.size);
    close(p[1]);
    srs_input in = srs_input_fd(p[0]);
    srs_reader *r = NULL;
    CHECK(srs_reader_open(ctx, &in, &r) == SRS_OK);
    srs_file_summary s;
    CHECK(srs_reader_summary(r, NULL, &s) == SRS_OK && s.spooled);
    srs_input rin = srs_input_reader(r);
    for (int k = 0; k < 2; k++) {
        CHECK(srs_verify(ctx, &rin, &s) == SRS_OK && s.spooled && s.levels == 2);
        srs_output o = srs_output_dynamic();
        CHECK(srs_forward(ctx, &rin, NULL, &o) == SRS_OK && o.size > 0);
        srs_output_free(ctx, &o);
    }
    srs_reader_free(r);
    close(p[0]);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_import_generate_results(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_generate_result g;
    srs_generate_options go = {0};
    go.base = "icosahedron";
    go.levels = 2;
    go.result = &g;
    srs_output srm = srs_output_dynamic();
    CHECK(srs_generate(ctx, &go, &srm) == SRS_OK);
    CHECK(g.levels == 2 && g.base_vertices == 12 && g.base_faces == 20 && g.faces == 320 && g.vertices == 162);
    /* exact: 0 levels is the base mesh alone */
    srs_output s0 = srs_output_dynamic();
    go.levels = 0;
    go.exact = 1;
    CHECK(srs_generate(ctx, &go, &s0) == SRS_OK && g.levels == 0 && g.vertices == 12);
    srs_output_free(ctx, &s0);
    /* export the fine level, import it back: the result names what was found */
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_output obj = srs_output_dynamic();
    CHECK(srs_export(ctx, &in, NULL, &obj) == SRS_OK);
    srs_import_result ir;
    srs_import_options io = {0};
    io.result = &ir;
    srs_input oin = srs_input_memory(obj.data, obj.size);
    srs_output back = srs_output_dynamic();
    CHECK(srs_import(ctx, &oin, SRS_FORMAT_OBJ, &io, &back) == SRS_OK);
    CHECK(ir.vertices == 162 && ir.levels == 2 && ir.base_vertices == 12 && ir.base_faces == 20);
    CHECK(ir.dropped == 0);
    srs_output_free(ctx, &back);
    /* the same mesh with a normal in front: the result says it was dropped */
    size_t nlen = obj.size + 9;
    char *withn = malloc(nlen);
    CHECK(withn != NULL);
    if (withn) {
        memcpy(withn, "vn 0 0 1\n", 9);
        memcpy(withn + 9, obj.data, obj.size);
        srs_input nin = srs_input_memory(withn, nlen);
        srs_output back2 = srs_output_dynamic();
        CHECK(srs_import(ctx, &nin, SRS_FORMAT_OBJ, &io, &back2) == SRS_OK);
        CHECK(ir.vertices == 162 && ir.dropped == SRS_DROPPED_NORMALS);
        srs_output_free(ctx, &back2);
        free(withn);
    }
    srs_output_free(ctx, &obj);

    /* scheme: optimized differs from classical and inverts back; bad values */
    srs_transform_options to = {0};
    srs_transform_result tr;
    to.scheme = SRS_TRANSFORM_OPTIMIZED;
    to.result = &tr;
    srs_output w1 = srs_output_dynamic(), w2 = srs_output_dynamic(), m1 = srs_output_dynamic();
    CHECK(srs_forward(ctx, &in, &to, &w1) == SRS_OK && tr.levels == 2 && tr.level[2].coefficients == 120);
    CHECK(tr.peak_ram > 0);
    CHECK(srs_forward(ctx, &in, NULL, &w2) == SRS_OK);
    CHECK(w1.size != w2.size || memcmp(w1.data, w2.data, w1.size));
    srs_input win = srs_input_memory(w1.data, w1.size);
    memset(&tr, 0, sizeof tr);
    srs_transform_options ti = {0};
    ti.result = &tr;
    CHECK(srs_inverse(ctx, &win, &ti, &m1) == SRS_OK && tr.levels == 2 && tr.vertices == 162);
    to.scheme = 7;
    srs_output w3 = srs_output_dynamic();
    CHECK(srs_forward(ctx, &in, &to, &w3) == SRS_E_ARG && w3.data == NULL);
    srs_output_free(ctx, &w1);
    srs_output_free(ctx, &w2);
    srs_output_free(ctx, &m1);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static void test_analyze(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_output srm = srs_output_dynamic();
    srs_generate_options go = {0};
    go.base = "octahedron";
    go.levels = 4;
    go.butterfly = 1;
    go.detail = 1;
    CHECK(srs_generate(ctx, &go, &srm) == SRS_OK);
    srs_input in = srs_input_memory(srm.data, srm.size);
    srs_analysis *a = calloc(1, sizeof *a);
    srs_analyze_options ao = {0, 10};
    CHECK_MSG(srs_analyze_mesh(ctx, &in, &ao, a) == SRS_OK, "%s", srs_ctx_message(ctx));

    /* the same figures as the internal analyze */
    srs_file *f = NULL;
    srs_reader *r = NULL;
    CHECK(srs_reader_open(ctx, &in, &r) == SRS_OK);
    srs_input rin = srs_input_reader(r);
    char *path = tmp_path("analyze.srm");
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    CHECK(fd >= 0 && write(fd, srm.data, srm.size) == (ssize_t)srm.size);
    close(fd);
    CHECK(srs_file_open_path(ctx, path, &f) == SRS_OK);
    srs_analyze_opts io;
    srs_analyze_defaults(&io);
    io.bits = 10;
    srs_analyze_report *ir = calloc(1, sizeof *ir);
    CHECK(srs_analyze(ctx, f, &io, ir) == SRS_OK);
    CHECK(a->levels == ir->levels && a->levels == 4 && a->vertices == ir->vertices && a->bits == 10);
    CHECK(a->total_bits[0] == ir->total_bits[0] && a->total_bits[1] == ir->total_bits[1]);
    CHECK(a->reduction == ir->reduction && a->diagonal == ir->diag && a->step == ir->step);
    CHECK(a->base_bits == ir->base_bits && a->side_bits == ir->side_bits);
    CHECK(a->peak_ram == ir->xf[1].peak_ram && a->peak_file == ir->xf[1].peak_file);
    for (unsigned j = 1; j <= a->levels; j++) {
        const srs_analysis_level *P = &a->level[j];
        const srs_analyze_level *L = &ir->level[j];
        CHECK(P->count == L->count && P->optimizable == L->optimizable);
        for (int k = 0; k < 2; k++)
            for (int c = 0; c < 3; c++)
                CHECK(P->entropy[k][c] == L->s[k].entropy[c] && P->l1[k][c] == L->s[k].l1[c] &&
                      P->symbols[k][c] == L->s[k].symbols[c]);
        CHECK(P->alpha_n.b == L->opt.alpha_n.b && P->alpha_t.c == L->opt.alpha_t.c);
        CHECK(P->alpha_n.objective == L->opt.fit_n.objective && P->alpha_t.certified == L->opt.fit_t.certified);
        CHECK(P->gamma_reason == L->opt.gamma.reason && P->gamma_reason_name && P->gamma_reason_name[0]);
        CHECK(P->gamma_used == L->opt.gamma.gamma);
    }
    /* through a reader, and with a step */
    srs_analysis *b = calloc(1, sizeof *b);
    CHECK(srs_analyze_mesh(ctx, &rin, &ao, b) == SRS_OK && b->total_bits[1] == a->total_bits[1]);
    srs_analyze_options as = {a->step, 0};
    CHECK(srs_analyze_mesh(ctx, &in, &as, b) == SRS_OK && b->bits == 0 && b->total_bits[0] == a->total_bits[0]);

    /* errors */
    srs_analyze_options bad = {-1, 0};
    CHECK(srs_analyze_mesh(ctx, &in, &bad, b) == SRS_E_ARG);
    bad.step = NAN;
    CHECK(srs_analyze_mesh(ctx, &in, &bad, b) == SRS_E_ARG);
    bad.step = 0;
    bad.bits = 53;
    CHECK(srs_analyze_mesh(ctx, &in, &bad, b) == SRS_E_ARG);
    CHECK(srs_analyze_mesh(ctx, &in, NULL, NULL) == SRS_E_ARG);
    CHECK(srs_analyze_mesh(NULL, &in, NULL, b) == SRS_E_ARG);
    CHECK(srs_analyze_mesh(ctx, NULL, NULL, b) == SRS_E_ARG);
    srs_output srw = srs_output_dynamic();
    CHECK(srs_forward(ctx, &in, NULL, &srw) == SRS_OK);
    srs_input win = srs_input_memory(srw.data, srw.size);
    CHECK(srs_analyze_mesh(ctx, &win, NULL, b) == SRS_E_KIND);
    unsigned char *junk = malloc(srm.size);
    memcpy(junk, srm.data, srm.size);
    junk[srm.size / 2] ^= 0x55;
    srs_input jin = srs_input_memory(junk, srm.size);
    int rc = srs_analyze_mesh(ctx, &jin, NULL, b);
    CHECK(rc == SRS_E_CHECKSUM || rc == SRS_E_FORMAT);
    free(junk);
    srs_output_free(ctx, &srw);
    srs_file_close(f);
    srs_reader_free(r);
    unlink(path);
    free(path);
    free(a);
    free(b);
    free(ir);
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
}

static int count_only(void *opaque, const srs_rows *r)
{
    *(uint64_t *)opaque += r->count;
    return 0;
}

/* Every new entry point frees what it allocated when the allocator fails at
 * its k-th call, for every k until the call succeeds. */
static void test_failures_free_everything(void)
{
    tf_alloc c;
    tf_alloc_init(&c);
    srs_ctx *ctx = tf_ctx(&c);
    srs_output srm = srs_output_dynamic(), srw = srs_output_dynamic();
    CHECK(gen_mem(ctx, "octahedron", 2, &srm) == SRS_OK);
    srs_input in = srs_input_memory(srm.data, srm.size);
    CHECK(srs_forward(ctx, &in, NULL, &srw) == SRS_OK);
    srs_input win = srs_input_memory(srw.data, srw.size);
    long long base = (long long)c.live_bytes;
    for (int op = 0; op < 4; op++) {
        int ok = 0;
        for (long long k = 0; k < 5000 && !ok; k++) {
            tf_alloc_arm(&c, (uint64_t)k + 1, 1);
            srs_reader *r = NULL;
            int rc = srs_reader_open(ctx, op == 2 ? &win : &in, &r);
            if (!rc && op == 1) {
                srs_file_summary s;
                srs_summary_options so = {1, 1};
                rc = srs_reader_summary(r, &so, &s);
            } else if (!rc && op == 2) {
                uint64_t n = 0;
                rc = srs_reader_walk(r, count_only, &n);
            } else if (!rc && op == 3) {
                srs_analysis *a = malloc(sizeof *a);
                srs_input rin = srs_input_reader(r);
                rc = srs_analyze_mesh(ctx, &rin, NULL, a);
                free(a);
            }
            srs_reader_free(r);
            tf_alloc_arm(&c, 0, 0);
            if (rc == SRS_OK) ok = 1;
            else CHECK_MSG(rc == SRS_E_NOMEM, "op %d k=%lld: %s %s", op, k, srs_error_name(rc), srs_ctx_message(ctx));
            CHECK_MSG((long long)c.live_bytes == base, "op %d k=%lld: %lld bytes left", op, k,
                      (long long)c.live_bytes - base);
        }
        CHECK_MSG(ok, "op %d never succeeded", op);
    }
    srs_output_free(ctx, &srm);
    srs_output_free(ctx, &srw);
    srs_ctx_free(ctx);
    CHECK(c.live_bytes == 0);
    tf_alloc_done(&c);
}

static void test_mpi_unsupported(void)
{
    srs_mpi *m = (srs_mpi *)1;
    int comm = 0;
#ifdef SRS_WITH_MPI
    (void)m, (void)comm;
    SKIP("built with MPI: cli_mpi.sh covers srs_mpi");
#else
    CHECK(srs_mpi_create(&comm, &m) == SRS_E_UNSUPPORTED && m == NULL);
    CHECK(srs_mpi_create(NULL, &m) == SRS_E_ARG);
    CHECK(srs_mpi_create(&comm, NULL) == SRS_E_ARG);
    srs_mpi_free(NULL);
    CHECK(srs_mpi_rank(NULL) == 0 && srs_mpi_size(NULL) == 1 && !srs_mpi_failure_agreed(NULL));
    srs_mpi_agree_failed(NULL);
    srs_ctx *ctx = srs_ctx_create(NULL);
    CHECK(srs_ctx_set_mpi(ctx, NULL) == SRS_OK);
    CHECK(srs_ctx_set_mpi(NULL, NULL) == SRS_E_ARG);
    srs_ctx_free(ctx);
#endif
}

int main(void)
{
    RUN(test_commit);
    RUN(test_sniff_and_names);
    RUN(test_mesh_load);
    RUN(test_reader);
    RUN(test_reader_inputs);
    RUN(test_reader_pipe);
    RUN(test_import_generate_results);
    RUN(test_analyze);
    RUN(test_failures_free_everything);
    RUN(test_mpi_unsupported);
    return test_summary();
}
