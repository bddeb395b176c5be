/*
 * test_container.c -- the .srm/.srw container (src/container*.c): round trips,
 * random access, pipes, spooling, damage of every kind, limits, and the byte
 * layout pinned by docs/spec/FORMAT.md (offsets written literally here on
 * purpose, so that a change of the format breaks this test).
 */
#include "container/container.h"
#include "core/checksum.h"
#include "testutil.h"
#include "util.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- helpers ------------------------------------------------------------ */

static uint64_t splitmix(uint64_t x) { return tu_rand(&x); }

enum { M_TETRA, M_OCTA, M_SQUARE, M__COUNT };

static int make_mesh(srs_ctx *ctx, int which, srs_basemesh *m)
{
    static const uint32_t oct[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                   2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    static const double octp[] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    if (which == M_TETRA) return tu_small_mesh(ctx, TU_TETRA, m);
    if (which == M_OCTA) return srs_basemesh_build(ctx, 6, 8, oct, octp, m);
    return tu_small_mesh(ctx, TU_SQUARE, m);
}

typedef struct {
    int params, orig, meta, smooth;
    uint64_t chunk;       /* records per srs_writer_put call */
    uint64_t block_bytes; /* srs_writer_block_bytes before every level; 0 = default */
} extras;

/* Writes a whole container through sink; records from tu_record_val(). */
static int write_to(srs_ctx *ctx, srs_sink sink, const srs_basemesh *m, const srs_container_desc *d,
                    const extras *x)
{
    srs_writer *w;
    int rc = srs_writer_open(ctx, sink, d, m, &w);
    if (rc) return rc;
    uint64_t chunk = x && x->chunk ? x->chunk : 1000;
    double *buf = malloc(chunk * 24);
    for (unsigned l = 1; !rc && l <= d->levels; l++) {
        uint64_t n = srs_level_new_count(m, l);
        if (x && x->block_bytes) rc = srs_writer_block_bytes(w, x->block_bytes);
        if (!rc) rc = srs_writer_level_begin(w, l);
        for (uint64_t i = 0; !rc && i < n; i += chunk) {
            uint64_t k = n - i < chunk ? n - i : chunk;
            tu_record_fill(buf, l, i, k, x && x->smooth);
            rc = srs_writer_put(w, buf, k);
        }
        if (!rc) rc = srs_writer_level_end(w);
    }
    if (!rc && x && x->params)
        for (unsigned l = 0; !rc && l <= d->levels; l++) {
            double p[SRS_LEVEL_PARAMS_MAX];
            for (unsigned i = 0; i < l + 1; i++) p[i] = l * 10.0 + i + 0.125;
            rc = srs_writer_level_params(w, l, p, l + 1 < SRS_LEVEL_PARAMS_MAX ? l + 1 : SRS_LEVEL_PARAMS_MAX);
        }
    if (!rc && x && x->orig) {
        uint64_t v = srs_level_vertex_count(m, d->levels);
        for (uint64_t i = 0; !rc && i < v; i++) {
            uint64_t o = (i * 7 + 3) % v; /* v is never a multiple of 7 here */
            rc = srs_writer_orig_index(w, &o, 1);
        }
    }
    if (!rc && x && x->meta) rc = srs_writer_meta(w, "producer", "test_container");
    if (!rc && x && x->meta) rc = srs_writer_meta(w, "empty", "");
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    free(buf);
    return rc;
}

static int write_mem(srs_ctx *ctx, const srs_basemesh *m, const srs_container_desc *d,
                     const extras *x, tu_membuf *out)
{
    memset(out, 0, sizeof *out);
    return write_to(ctx, tu_membuf_sink(out), m, d, x);
}

static int open_bytes(srs_ctx *ctx, const uint8_t *p, size_t n, srs_file **f)
{
    return tu_open_temp(ctx, p, n, NULL, f);
}

/* What most tests start from: a context, one of the meshes above and a
 * container of it in memory. */
typedef struct {
    srs_ctx *ctx;
    srs_basemesh m;
    tu_membuf b;
} fixture;

/* A fresh context and mesh `which`; no container yet. */
static int fx_mesh(fixture *fx, int which)
{
    memset(fx, 0, sizeof *fx);
    fx->ctx = srs_ctx_create(NULL);
    return make_mesh(fx->ctx, which, &fx->m);
}

/* Replaces fx->b by the container of d and x (x may be NULL). */
static int fx_write(fixture *fx, const srs_container_desc *d, const extras *x)
{
    tu_membuf_free(&fx->b);
    return write_mem(fx->ctx, &fx->m, d, x, &fx->b);
}

/* Opens fx->b (see open_bytes). */
static int fx_open(const fixture *fx, srs_file **f)
{
    return open_bytes(fx->ctx, fx->b.data, fx->b.len, f);
}

static void fx_free(fixture *fx)
{
    tu_membuf_free(&fx->b);
    srs_basemesh_free(fx->ctx, &fx->m);
    srs_ctx_free(fx->ctx);
}

static uint64_t le64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = v << 8 | p[i];
    return v;
}

static uint32_t le32(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24; }

static void put64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

/* Checks that every record of every level equals tu_record_val() (bit exact for
 * float64, the float conversion for float32). */
static int check_all(srs_file *f, const srs_basemesh *m, int smooth)
{
    const srs_container_desc *d = srs_file_desc(f);
    int bad = 0;
    for (unsigned l = 0; l <= d->levels && !bad; l++) {
        uint64_t n = srs_level_new_count(m, l);
        double *got = malloc(n * 24 + 8);
        if (srs_file_read(f, l, 0, n, got)) { free(got); return 0; }
        for (uint64_t i = 0; i < n && !bad; i++)
            for (int c = 0; c < 3; c++) {
                double e = l == 0 ? m->pos[3 * i + c] : tu_record_val(l, i, c, smooth);
                if (d->scalar == 4 && l > 0) e = (double)(float)e;
                if (memcmp(&e, &got[3 * i + c], 8)) bad = 1;
            }
        free(got);
    }
    return !bad;
}

/* ---- round trips ----------------------------------------------------------- */

static void test_roundtrip_all_variants(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    /* whole faces per block; and caps small enough to split every level-4
     * patch into several blocks (alone, and in groups of 3 faces) */
    static const uint32_t fpbs[] = {0, 1, 3, 0, 3};
    static const uint64_t caps[] = {0, 0, 0, 500, 500};
    for (int mi = 0; mi < M__COUNT; mi++) {
        srs_basemesh m;
        CHECK(make_mesh(ctx, mi, &m) == SRS_OK);
        for (int sc = 4; sc <= 8; sc += 4)
            for (int z = 0; z <= 1; z++)
                for (int fi = 0; fi < 5; fi++) {
                    srs_container_desc d = {SRS_KIND_GEOMETRY, sc, 4, z ? 3 : 0, fpbs[fi]};
                    extras x = {0, 0, 0, 0, (uint64_t)(7 + fi * 50), caps[fi]};
                    tu_membuf b;
                    CHECK(write_mem(ctx, &m, &d, &x, &b) == SRS_OK);
                    srs_file *f = NULL;
                    int rc = open_bytes(ctx, b.data, b.len, &f);
                    CHECK_MSG(rc == SRS_OK, "mesh %d scalar %d zstd %d fpb %u: %s", mi, sc, z,
                              fpbs[fi], srs_ctx_message(ctx));
                    if (f) {
                        CHECK_MSG(check_all(f, &m, 0), "mesh %d scalar %d zstd %d fpb %u", mi, sc, z, fpbs[fi]);
                        CHECK(srs_file_verify(f) == SRS_OK);
                        CHECK(srs_file_mesh(f)->nf == m.nf && srs_file_mesh(f)->ne == m.ne);
                        CHECK(!memcmp(srs_file_mesh(f)->fv, m.fv, 12 * (size_t)m.nf));
                        CHECK(srs_file_desc(f)->scalar == sc && srs_file_desc(f)->levels == 4);
                        CHECK((srs_file_desc(f)->zstd_level != 0) == z);
                        CHECK(!srs_file_has_orig_index(f));
                        srs_file_stats st;
                        srs_file_stats_get(f, &st);
                        if (caps[fi]) CHECK_MSG(st.level[4].blocks_per_group > 1, "mesh %d", mi);
                        for (unsigned l = 1; l <= 4; l++)
                            CHECK(st.level[l].records_per_block * 3 * (uint64_t)sc <=
                                  (caps[fi] ? caps[fi] : SRS_BLOCK_BYTES_DEFAULT));
                    }
                    srs_file_close(f);
                    free(b.data);
                }
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

/* Compressed and uncompressed files give identical records; smooth data is
 * actually compressed. */
static void test_compressed_equals_uncompressed(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_OCTA, &m) == SRS_OK);
    for (int smooth = 0; smooth <= 1; smooth++) {
        srs_container_desc du = {SRS_KIND_GEOMETRY, 8, 5, 0, 0}, dz = du;
        dz.zstd_level = SRS_ZSTD_LEVEL_DEFAULT;
        extras x = {0, 0, 0, smooth, 333, 0};
        tu_membuf bu, bz;
        CHECK(write_mem(ctx, &m, &du, &x, &bu) == SRS_OK);
        CHECK(write_mem(ctx, &m, &dz, &x, &bz) == SRS_OK);
        srs_file *fu = NULL, *fz = NULL;
        CHECK(open_bytes(ctx, bu.data, bu.len, &fu) == SRS_OK);
        CHECK(open_bytes(ctx, bz.data, bz.len, &fz) == SRS_OK);
        if (fu && fz) {
            for (unsigned l = 0; l <= 5; l++) {
                uint64_t n = srs_level_new_count(&m, l);
                double *a = malloc(n * 24), *c = malloc(n * 24);
                CHECK(srs_file_read(fu, l, 0, n, a) == SRS_OK);
                CHECK(srs_file_read(fz, l, 0, n, c) == SRS_OK);
                CHECK(!memcmp(a, c, n * 24));
                free(a);
                free(c);
            }
            srs_file_stats su, sz;
            srs_file_stats_get(fu, &su);
            srs_file_stats_get(fz, &sz);
            CHECK(su.raw_bytes == sz.raw_bytes && su.stored_bytes == su.raw_bytes);
            CHECK(sz.stored_bytes <= sz.raw_bytes);
            if (smooth) {
                CHECK_MSG(sz.stored_bytes * 4 < sz.raw_bytes, "stored %llu raw %llu",
                          (unsigned long long)sz.stored_bytes, (unsigned long long)sz.raw_bytes);
                CHECK(sz.level[5].compressed_blocks == sz.level[5].blocks);
                CHECK(bz.len < bu.len);
            }
            CHECK(check_all(fz, &m, smooth));
        }
        srs_file_close(fu);
        srs_file_close(fz);
        free(bu.data);
        free(bz.data);
    }
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* srs_file_read of random ranges and srs_file_read_patch equal the
 * sequential read; srs_gp_file_index addresses the right record. */
static void test_random_access(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    for (int var = 0; var < 4; var++) {
        int z = var & 1, split = var >> 1;
        /* split: 300-byte blocks (12 records) cut a level-5 patch (408) in 34 */
        srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 5, z ? 1 : 0, 1};
        extras x = {0, 0, 0, 0, 0, split ? 300 : 0};
        CHECK(fx_write(&fx, &d, &x) == SRS_OK);
        srs_file *f;
        CHECK(fx_open(&fx, &f) == SRS_OK);
        if (!f) continue;
        if (split) {
            srs_file_stats st;
            srs_file_stats_get(f, &st);
            CHECK(st.level[5].blocks_per_group == 34 && st.level[5].records_per_block == 12);
            CHECK(st.level[5].blocks == 4 * 34);
        }
        uint64_t state = 12345;
        for (unsigned l = 1; l <= 5; l++) {
            uint64_t n = srs_level_new_count(&fx.m, l);
            double *all = malloc(n * 24), *part = malloc(n * 24 + 24);
            CHECK(srs_file_read(f, l, 0, n, all) == SRS_OK);
            for (int t = 0; t < 200; t++) {
                state = splitmix(state);
                uint64_t a = state % (n + 1);
                state = splitmix(state);
                uint64_t c = state % (n - a + 1);
                CHECK(srs_file_read(f, l, a, c, part) == SRS_OK);
                CHECK(!memcmp(part, all + 3 * a, c * 24));
            }
            for (uint32_t fc = 0; fc < fx.m.nf; fc++) {
                uint64_t s = srs_patch_level_start(&fx.m, l, fc), c = srs_patch_level_count(&fx.m, l, fc);
                CHECK(srs_file_read_patch(f, l, fc, part) == SRS_OK);
                CHECK(!memcmp(part, all + 3 * s, c * 24));
            }
            /* O(1) addressing: every odd grid point of level l, seen at
             * level 5, through the record index of layout.h */
            uint64_t L = 5, nn = 1u << L;
            for (uint32_t fc = 0; fc < fx.m.nf; fc++)
                for (uint64_t v = 0; v <= nn; v++)
                    for (uint64_t w = 0; v + w <= nn; w++) {
                        srs_gp p = {fc, (uint32_t)(nn - v - w), (uint32_t)v, (uint32_t)w};
                        if (srs_gp_level(&p, (unsigned)L) != l) continue;
                        uint64_t i = srs_gp_file_index(&fx.m, (unsigned)L, p);
                        double r[3];
                        CHECK(i < n && srs_file_read(f, l, i, 1, r) == SRS_OK);
                        CHECK(r[0] == tu_record_val(l, i, 0, 0) && r[2] == tu_record_val(l, i, 2, 0));
                    }
            free(all);
            free(part);
        }
        double r[3];
        CHECK(srs_file_read(f, 6, 0, 1, r) == SRS_E_ARG);
        CHECK(srs_file_read(f, 1, srs_level_new_count(&fx.m, 1), 1, r) == SRS_E_ARG);
        CHECK(srs_file_read(f, 1, srs_level_new_count(&fx.m, 1), 0, r) == SRS_OK);
        CHECK(srs_file_read(f, 1, UINT64_MAX, 2, r) == SRS_E_ARG);
        CHECK(srs_file_read_patch(f, 1, fx.m.nf, r) == SRS_E_ARG);
        CHECK(srs_file_read_patch(f, 0, 0, r) == SRS_E_ARG);
        srs_file_close(f);
    }
    fx_free(&fx);
}

typedef struct {
    const srs_file *f;
    const srs_basemesh *m;
    int ok;
} reader_arg;

static void *reader_thread(void *p)
{
    reader_arg *a = p;
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_cursor *c;
    a->ok = 0;
    if (srs_cursor_open(ctx, a->f, &c) == SRS_OK) {
        int good = 1;
        for (int rep = 0; rep < 20 && good; rep++)
            for (unsigned l = 1; l <= 4 && good; l++)
                for (uint32_t fc = 0; fc < a->m->nf && good; fc++) {
                    double buf[3 * 400];
                    uint64_t s = srs_patch_level_start(a->m, l, fc), n = srs_patch_level_count(a->m, l, fc);
                    if (n > 400 || srs_cursor_read_patch(c, l, fc, buf)) good = 0;
                    for (uint64_t i = 0; good && i < n; i++)
                        if (buf[3 * i + 1] != tu_record_val(l, s + i, 1, 0)) good = 0;
                }
        a->ok = good;
        srs_cursor_free(c);
    }
    srs_ctx_free(ctx);
    return NULL;
}

/* Several threads read one srs_file through their own cursors. */
static void test_cursors_threads(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_OCTA) == SRS_OK);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 4, 3, 2};
    extras x = {0, 0, 0, 0, 0, 1000}; /* level 4: groups of 2 faces (<= 216 records) in 6 blocks */
    CHECK(fx_write(&fx, &d, &x) == SRS_OK);
    srs_file *f;
    CHECK(fx_open(&fx, &f) == SRS_OK);
    if (f) {
        pthread_t th[4];
        reader_arg a[4];
        for (int i = 0; i < 4; i++) {
            a[i].f = f;
            a[i].m = &fx.m;
            pthread_create(&th[i], NULL, reader_thread, &a[i]);
        }
        for (int i = 0; i < 4; i++) {
            pthread_join(th[i], NULL);
            CHECK(a[i].ok);
        }
    }
    srs_file_close(f);
    fx_free(&fx);
}

/* ---- pipes ------------------------------------------------------------------- */

typedef struct {
    int fd;
    tu_membuf got;
    const uint8_t *src;
    size_t n;
} pipe_arg;

static void *drain_thread(void *p)
{
    pipe_arg *a = p;
    uint8_t buf[8192];
    for (;;) {
        ssize_t k = read(a->fd, buf, sizeof buf);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        srs_sink s = tu_membuf_sink(&a->got);
        s.write(s.opaque, buf, (size_t)k);
    }
    return NULL;
}

static void *feed_thread(void *p)
{
    pipe_arg *a = p;
    size_t done = 0;
    while (done < a->n) {
        size_t k = a->n - done < 3000 ? a->n - done : 3000; /* odd chunks */
        ssize_t w = write(a->fd, a->src + done, k);
        if (w <= 0) break;
        done += (size_t)w;
    }
    close(a->fd);
    return NULL;
}

/* Writing to a pipe (fd sink, never seeks) gives the same bytes as writing
 * to memory and to a regular file. */
static void test_write_pipe_and_file(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_SQUARE, &m) == SRS_OK);
    srs_container_desc d = {SRS_KIND_WAVELET, 8, 6, 3, 0};
    extras x = {1, 1, 1, 0, 17, 0};
    tu_membuf ref;
    CHECK(write_mem(ctx, &m, &d, &x, &ref) == SRS_OK);

    int pfd[2];
    CHECK(pipe(pfd) == 0);
    pipe_arg a = {pfd[0], {0}, NULL, 0};
    pthread_t th;
    pthread_create(&th, NULL, drain_thread, &a);
    srs_fd_sink fs = {ctx, pfd[1], 0};
    CHECK(write_to(ctx, srs_sink_fd(&fs), &m, &d, &x) == SRS_OK);
    close(pfd[1]);
    pthread_join(th, NULL);
    close(pfd[0]);
    CHECK(a.got.len == ref.len && !memcmp(a.got.data, ref.data, ref.len));
    CHECK(fs.written == ref.len);

    char *path = tu_write_temp("", 0, NULL);
    int fd = path ? open(path, O_WRONLY) : -1;
    CHECK(fd >= 0);
    srs_fd_sink ff = {ctx, fd, 0};
    CHECK(write_to(ctx, srs_sink_fd(&ff), &m, &d, &x) == SRS_OK);
    struct stat st;
    CHECK(fstat(fd, &st) == 0 && (size_t)st.st_size == ref.len);
    close(fd);
    srs_file *f = NULL;
    CHECK(srs_file_open_path(ctx, path, &f) == SRS_OK);
    if (f) CHECK(check_all(f, &m, 0));
    srs_file_close(f);
    unlink(path);
    free(path);
    free(a.got.data);
    free(ref.data);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* Feeds bytes into a pipe and opens its read end (the spool path). */
static int open_pipe(srs_ctx *ctx, const uint8_t *p, size_t n, srs_file **f)
{
    int pfd[2];
    if (pipe(pfd)) return -1;
    pipe_arg a = {pfd[1], {0}, p, n};
    pthread_t th;
    pthread_create(&th, NULL, feed_thread, &a);
    int rc = srs_file_open_fd(ctx, pfd[0], f);
    close(pfd[0]); /* unblocks the feeder if open stopped early */
    pthread_join(th, NULL);
    return rc;
}

static void test_open_pipe_spools(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_OCTA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_GEOMETRY, 4, 7, 3, 0};
    CHECK(fx_write(&fx, &d, NULL) == SRS_OK);
    CHECK(fx.b.len > 600000); /* spans several spool chunks and pipe buffers */
    srs_file *f = NULL;
    CHECK(open_pipe(ctx, fx.b.data, fx.b.len, &f) == SRS_OK);
    if (f) {
        srs_file_stats st;
        srs_file_stats_get(f, &st);
        CHECK(st.spooled == 1 && st.file_bytes == fx.b.len);
        CHECK(check_all(f, &fx.m, 0));
        CHECK(srs_file_verify(f) == SRS_OK);
    }
    srs_file_close(f);
    /* an empty pipe, a truncated pipe */
    f = NULL;
    CHECK(open_pipe(ctx, fx.b.data, 0, &f) == SRS_E_TRUNCATED && !f);
    CHECK(open_pipe(ctx, fx.b.data, fx.b.len / 2, &f) == SRS_E_TRUNCATED && !f);
    fx_free(&fx);
}

/* ---- damage --------------------------------------------------------------- */

/* Offsets of every structure boundary, from the footer and section table. */
static size_t boundaries(const uint8_t *p, size_t n, size_t *out, size_t cap)
{
    size_t k = 0;
    uint64_t toff = le64(p + n - 40);
    uint32_t ns = le32(p + toff + 4);
    out[k++] = 128;
    out[k++] = (size_t)toff;
    out[k++] = n - 40;
    for (uint32_t i = 0; i < ns && k + 2 < cap; i++) {
        const uint8_t *e = p + toff + 8 + 48 * (size_t)i;
        uint64_t off = le64(e + 8), len = le64(e + 16);
        out[k++] = (size_t)off + 40;
        out[k++] = (size_t)(off + len);
        if (le32(e) == le32((const uint8_t *)"LEVL")) {
            uint64_t ix = le64(e + 32);
            out[k++] = (size_t)ix;
            for (uint64_t b = 0; ix + 32 * b < off + len && k + 2 < cap; b++) {
                out[k++] = (size_t)le64(p + ix + 32 * b);
                out[k++] = (size_t)le64(p + ix + 32 * b) + 40;
            }
        }
    }
    return k;
}

static void test_truncation(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    for (int v = 0; v < 4; v++) {
        int z = v & 1, split = v >> 1;
        /* split: 200-byte blocks cut every level-3 patch (30 records) in 4 */
        srs_container_desc d = {SRS_KIND_WAVELET, 8, 3, z ? 3 : 0, 1};
        extras x = {1, 1, 1, 0, 0, split ? 200 : 0};
        CHECK(fx_write(&fx, &d, &x) == SRS_OK);
        size_t cut[1024];
        size_t k = boundaries(fx.b.data, fx.b.len, cut, 1000);
        CHECK(k < 990); /* every boundary listed */
        if (split) {
            srs_file *g = NULL;
            CHECK(open_bytes(ctx, fx.b.data, fx.b.len, &g) == SRS_OK);
            srs_file_stats st;
            if (g) srs_file_stats_get(g, &st);
            CHECK(g && st.level[3].blocks_per_group == 4 && st.level[3].blocks == 16);
            srs_file_close(g);
        }
        size_t extra[] = {0, 1, 7, 8, 9, 127, 129, 160, fx.b.len / 2, fx.b.len - 41, fx.b.len - 39, fx.b.len - 8, fx.b.len - 1};
        for (size_t i = 0; i < sizeof extra / sizeof extra[0]; i++) cut[k++] = extra[i];
        for (size_t i = 0; i < k; i++) {
            for (int delta = -1; delta <= 1; delta++) {
                size_t c = cut[i] + (size_t)delta;
                if (cut[i] == 0 && delta < 0) continue;
                if (c >= fx.b.len) continue;
                srs_file *f = NULL;
                int rc = open_bytes(ctx, fx.b.data, c, &f);
                CHECK_MSG(rc == SRS_E_TRUNCATED || rc == SRS_E_FORMAT, "cut at %zu: rc %d (%s)", c, rc,
                          srs_ctx_message(ctx));
                CHECK(f == NULL);
                srs_file_close(f);
            }
        }
    }
    fx_free(&fx);
}

/* Reads everything a file holds; returns the first error. */
static int read_everything(srs_file *f)
{
    const srs_basemesh *m = srs_file_mesh(f);
    const srs_container_desc *d = srs_file_desc(f);
    for (unsigned l = 0; l <= d->levels; l++) {
        uint64_t n = srs_level_new_count(m, l);
        double *buf = malloc(n * 24 + 8);
        int rc = srs_file_read(f, l, 0, n, buf);
        free(buf);
        if (rc) return rc;
    }
    if (srs_file_has_orig_index(f)) {
        uint64_t v = srs_level_vertex_count(m, d->levels);
        uint64_t *o = malloc(v * 8);
        int rc = srs_file_orig_index(f, 0, v, o);
        free(o);
        if (rc) return rc;
    }
    return SRS_OK;
}

/* Offsets of the block-index entries of every level (malloc'd; *count gets
 * their number), found through the section table. */
static uint64_t *block_entries(const uint8_t *p, size_t n, size_t *count)
{
    uint64_t toff = le64(p + n - 40);
    uint32_t ns = le32(p + toff + 4);
    size_t k = 0, cap = 64;
    uint64_t *out = malloc(cap * sizeof *out);
    for (uint32_t s = 0; out && s < ns; s++) {
        const uint8_t *e = p + toff + 8 + 48 * (size_t)s;
        if (le32(e) != le32((const uint8_t *)"LEVL")) continue;
        uint64_t end = le64(e + 8) + le64(e + 16);
        for (uint64_t ix = le64(e + 32); out && ix < end; ix += 32) {
            uint64_t *q = k < cap ? out : realloc(out, (cap *= 2) * sizeof *out);
            if (!q) free(out);
            out = q;
            if (out) out[k++] = ix;
        }
    }
    *count = k;
    return out;
}

/* Is byte i inside the header of a block that holds no records? */
static int in_empty_block(const uint8_t *p, size_t n, size_t i)
{
    size_t k;
    uint64_t *ix = block_entries(p, n, &k);
    int in = 0;
    for (size_t j = 0; ix && j < k && !in; j++)
        in = le64(p + ix[j] + 8) == 0 && i >= le64(p + ix[j]) && i < le64(p + ix[j]) + 40;
    free(ix);
    return in;
}

/* Every single-byte change anywhere in the file is detected: by open, or
 * else by srs_file_verify and by reading (block checksums). */
static void test_flip_every_byte(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    for (int z = 0; z <= 1; z++) {
        srs_container_desc d = {SRS_KIND_WAVELET, z ? 8 : 4, 2, z ? 3 : 0, z ? 0 : 1};
        extras x = {1, 1, 1, z, 0, z ? 0 : 48}; /* 48 bytes: level-2 patches in 3 blocks */
        CHECK(fx_write(&fx, &d, &x) == SRS_OK);
        char *path = tu_write_temp(fx.b.data, fx.b.len, NULL);
        CHECK(path != NULL);
        srs_file *g = NULL;
        CHECK(srs_file_open_path(ctx, path, &g) == SRS_OK);
        srs_file_stats st;
        if (g) srs_file_stats_get(g, &st);
        if (z) /* zstd frames get flipped too */
            CHECK(g && st.level[2].compressed_blocks > 0);
        else
            CHECK(g && st.level[2].blocks_per_group == 3 && st.level[2].records_per_block == 3);
        srs_file_close(g);
        int fd = open(path, O_RDWR);
        unsigned at_open = 0, later = 0;
        for (size_t i = 0; i < fx.b.len; i++) {
            uint8_t c = fx.b.data[i] ^ (uint8_t)(1u << (i % 8));
            CHECK(pwrite(fd, &c, 1, (off_t)i) == 1);
            srs_file *f = NULL;
            int rc = srs_file_open_path(ctx, path, &f);
            if (rc) {
                at_open++;
                CHECK_MSG(rc == SRS_E_CHECKSUM || rc == SRS_E_FORMAT || rc == SRS_E_TRUNCATED,
                          "byte %zu: open rc %d (%s)", i, rc, srs_ctx_message(ctx));
                /* the footer's end magic is the only place where a flip reads as truncation */
                if (rc == SRS_E_TRUNCATED) CHECK_MSG(i >= fx.b.len - 8, "byte %zu", i);
            } else {
                later++;
                int v = srs_file_verify(f);
                CHECK_MSG(v == SRS_E_CHECKSUM || v == SRS_E_FORMAT, "byte %zu: verify rc %d", i, v);
                srs_file_close(f);
                f = NULL;
                CHECK(srs_file_open_path(ctx, path, &f) == SRS_OK);
                /* reads never visit blocks of zero records: verify alone sees those */
                int r = f ? read_everything(f) : -1;
                if (!in_empty_block(fx.b.data, fx.b.len, i))
                    CHECK_MSG(r == SRS_E_CHECKSUM || r == SRS_E_FORMAT, "byte %zu: read rc %d", i, r);
            }
            srs_file_close(f);
            CHECK(pwrite(fd, &fx.b.data[i], 1, (off_t)i) == 1);
        }
        close(fd);
        /* the restored file is fine again */
        srs_file *f = NULL;
        CHECK(srs_file_open_path(ctx, path, &f) == SRS_OK);
        if (f) CHECK(srs_file_verify(f) == SRS_OK && read_everything(f) == SRS_OK);
        srs_file_close(f);
        unlink(path);
        free(path);
        CHECK(at_open > 0 && later > 0);
    }
    fx_free(&fx);
}

/* A header announcing a gigantic mesh in a small file fails with
 * SRS_E_TRUNCATED or SRS_E_LIMIT without any big allocation. */
static void test_huge_header_no_allocation(void)
{
    tu_counter cnt = {0, 0};
    srs_allocator al = tu_counting_allocator(&cnt);
    srs_ctx *ctx = srs_ctx_create(&al);
    size_t base = cnt.cur; /* the context itself */
    cnt.peak = base;
    srs_ctx *helper = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(helper, M_TETRA, &m) == SRS_OK);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 2, 0, 0};
    tu_membuf b;
    CHECK(write_mem(helper, &m, &d, NULL, &b) == SRS_OK);
    struct { uint32_t nv, nf, ne, levels; int raise; int expect1, expect2; } cases[] = {
        {1u << 30, 1u << 27, 3u << 26, 8, 0, SRS_E_LIMIT, SRS_E_LIMIT},
        {1u << 25, 1u << 26, 3u << 25, 10, 0, SRS_E_LIMIT, SRS_E_LIMIT},
        {1u << 25, 1u << 26, 3u << 25, 10, 1, SRS_E_TRUNCATED, SRS_E_TRUNCATED},
        {4000000000u, 4000000000u, 4000000000u, 30, 1, SRS_E_LIMIT, SRS_E_LIMIT},
        {1u << 31, 1u << 31, 3u << 30, 12, 1, SRS_E_TRUNCATED, SRS_E_TRUNCATED},
        {4, 4, 6, 30, 1, SRS_E_TRUNCATED, SRS_E_TRUNCATED},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        uint8_t *p = malloc(b.len);
        memcpy(p, b.data, b.len);
        put32(p + 24, cases[i].levels);
        put32(p + 28, cases[i].nv);
        put32(p + 32, cases[i].nf);
        put32(p + 36, cases[i].ne);
        /* the vertex count of M^N, saturated: a liar's header needs it right */
        uint64_t v = cases[i].nv;
        for (unsigned l = 1; l <= cases[i].levels; l++) {
            uint64_t half = 1ull << (l - 1), nn = 1ull << l;
            uint64_t odd = (nn - 1) * (nn - 2) / 2 - (half > 1 ? (half - 1) * (half - 2) / 2 : 0);
            unsigned __int128 r = (unsigned __int128)cases[i].ne * half + (unsigned __int128)cases[i].nf * odd;
            v = (r > UINT64_MAX - v) ? UINT64_MAX : v + (uint64_t)r;
        }
        put64(p + 56, v);
        put64(p + 120, srs_checksum(p, 120));
        srs_limits lim = srs_ctx_limits(ctx);
        if (cases[i].raise) {
            lim.max_vertices = UINT64_MAX;
            lim.max_levels = 30;
            lim.max_base_faces = UINT32_MAX;
        }
        srs_ctx_set_limits(ctx, &lim);
        size_t before = cnt.peak;
        srs_file *f = NULL;
        int rc = open_bytes(ctx, p, b.len, &f);
        CHECK_MSG(rc == cases[i].expect1, "case %zu: rc %d (%s)", i, rc, srs_ctx_message(ctx));
        CHECK_MSG(f == NULL && cnt.cur == base, "case %zu: %zu bytes still allocated", i, cnt.cur - base);
        CHECK_MSG(cnt.peak == before, "case %zu: file path allocated %zu bytes", i, cnt.peak - base);
        cnt.peak = base;
        rc = open_pipe(ctx, p, b.len, &f);
        CHECK_MSG(rc == cases[i].expect2, "case %zu (pipe): rc %d (%s)", i, rc, srs_ctx_message(ctx));
        CHECK(f == NULL && cnt.cur == base);
        CHECK_MSG(cnt.peak - base <= (512u << 10), "case %zu: pipe path peak %zu bytes", i, cnt.peak - base);
        cnt.peak = base;
        srs_limits def = srs_ctx_limits(helper);
        srs_ctx_set_limits(ctx, &def);
        free(p);
    }
    free(b.data);
    srs_basemesh_free(helper, &m);
    srs_ctx_free(helper);
    srs_ctx_free(ctx);
}

/* A pipe that keeps going beyond what its header allows is cut off. */
static void test_spool_bound(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 1, 0, 0};
    CHECK(fx_write(&fx, &d, NULL) == SRS_OK);
    size_t big = 24u << 20; /* past the 16 MiB slack */
    uint8_t *p = calloc(1, big);
    memcpy(p, fx.b.data, fx.b.len);
    srs_file *f = NULL;
    int rc = open_pipe(ctx, p, big, &f);
    CHECK_MSG(rc == SRS_E_LIMIT, "rc %d (%s)", rc, srs_ctx_message(ctx));
    CHECK(f == NULL);
    free(p);
    fx_free(&fx);
}

static void test_text_mode_damage(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_OCTA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 2, 0, 0};
    CHECK(fx_write(&fx, &d, NULL) == SRS_OK);
    uint8_t *crlf = malloc(2 * fx.b.len), *lf = malloc(fx.b.len);
    size_t nc = 0, nl = 0;
    for (size_t i = 0; i < fx.b.len; i++) {
        if (fx.b.data[i] == '\n') crlf[nc++] = '\r';
        crlf[nc++] = fx.b.data[i];
        if (!(fx.b.data[i] == '\r' && i + 1 < fx.b.len && fx.b.data[i + 1] == '\n')) lf[nl++] = fx.b.data[i];
    }
    srs_file *f = NULL;
    CHECK(open_bytes(ctx, crlf, nc, &f) == SRS_E_FORMAT && !f);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "text-mode") != NULL, "%s", srs_ctx_message(ctx));
    CHECK(open_bytes(ctx, lf, nl, &f) == SRS_E_FORMAT && !f);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "text-mode") != NULL, "%s", srs_ctx_message(ctx));
    fx.b.data[0] &= 0x7f;
    CHECK(fx_open(&fx, &f) == SRS_E_FORMAT && !f);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "high bit") != NULL, "%s", srs_ctx_message(ctx));
    CHECK(open_bytes(ctx, (const uint8_t *)"solid cube\n", 11, &f) == SRS_E_FORMAT && !f);
    free(crlf);
    free(lf);
    fx_free(&fx);
}

static void test_empty_and_missing(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_file *f = NULL;
    CHECK(open_bytes(ctx, (const uint8_t *)"", 0, &f) == SRS_E_TRUNCATED && !f);
    CHECK(strstr(srs_ctx_message(ctx), "empty") != NULL);
    CHECK(open_bytes(ctx, (const uint8_t *)"\x89SR", 3, &f) == SRS_E_TRUNCATED && !f);
    CHECK(srs_file_open_path(ctx, "/nonexistent/dir/x.srm", &f) == SRS_E_IO && !f);
    CHECK(strstr(srs_ctx_message(ctx), "/nonexistent/dir/x.srm") != NULL);
    srs_ctx_free(ctx);
}

static void test_kind_params_orig_meta(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_SQUARE) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_WAVELET, 8, 3, 0, 0};
    extras x = {1, 1, 1, 0, 0, 0};
    CHECK(fx_write(&fx, &d, &x) == SRS_OK);
    srs_file *f;
    CHECK(fx_open(&fx, &f) == SRS_OK);
    if (f) {
        CHECK(srs_file_require_kind(f, SRS_KIND_WAVELET) == SRS_OK);
        CHECK(srs_file_require_kind(f, SRS_KIND_GEOMETRY) == SRS_E_KIND);
        CHECK(strstr(srs_ctx_message(ctx), "wavelet") != NULL);
        for (unsigned l = 0; l <= 3; l++) {
            double p[SRS_LEVEL_PARAMS_MAX];
            unsigned n = 99;
            CHECK(srs_file_level_params(f, l, p, &n) == SRS_OK && n == l + 1);
            for (unsigned i = 0; i < n; i++) CHECK(p[i] == l * 10.0 + i + 0.125);
        }
        unsigned n;
        double p[SRS_LEVEL_PARAMS_MAX];
        CHECK(srs_file_level_params(f, 4, p, &n) == SRS_E_ARG);
        CHECK(srs_file_has_orig_index(f));
        uint64_t v = srs_level_vertex_count(&fx.m, 3);
        uint64_t *o = malloc(v * 8);
        CHECK(srs_file_orig_index(f, 0, v, o) == SRS_OK);
        for (uint64_t i = 0; i < v; i++) CHECK(o[i] == (i * 7 + 3) % v);
        CHECK(srs_file_orig_index(f, 5, 3, o) == SRS_OK && o[0] == (5 * 7 + 3) % v);
        CHECK(srs_file_orig_index(f, v, 1, o) == SRS_E_ARG);
        free(o);
        CHECK(srs_file_meta(f, "producer") && !strcmp(srs_file_meta(f, "producer"), "test_container"));
        CHECK(srs_file_meta(f, "empty") && !strcmp(srs_file_meta(f, "empty"), ""));
        CHECK(srs_file_meta(f, "nope") == NULL);
        const char *k, *val_;
        CHECK(srs_file_meta_at(f, 1, &k, &val_) && !strcmp(k, "empty"));
        CHECK(!srs_file_meta_at(f, 2, &k, &val_));
        srs_file_stats st;
        srs_file_stats_get(f, &st);
        CHECK(st.orig_width == 4 && st.meta_pairs == 2 && st.sections == 7 && st.unknown_sections == 0);
        CHECK(st.vertices == v);
    }
    srs_file_close(f);
    /* a geometry file without extras */
    srs_container_desc g = {SRS_KIND_GEOMETRY, 8, 1, 0, 0};
    CHECK(fx_write(&fx, &g, NULL) == SRS_OK);
    CHECK(fx_open(&fx, &f) == SRS_OK);
    if (f) {
        double p[SRS_LEVEL_PARAMS_MAX];
        unsigned n = 7;
        CHECK(srs_file_require_kind(f, SRS_KIND_WAVELET) == SRS_E_KIND);
        CHECK(srs_file_level_params(f, 1, p, &n) == SRS_OK && n == 0);
        CHECK(!srs_file_has_orig_index(f) && srs_file_meta(f, "producer") == NULL);
        uint64_t o;
        CHECK(srs_file_orig_index(f, 0, 1, &o) == SRS_E_ARG);
    }
    srs_file_close(f);
    fx_free(&fx);
}

typedef struct {
    size_t left;
} failing_sink;

static int fail_write(void *o, const void *buf, size_t len)
{
    failing_sink *s = o;
    (void)buf;
    if (len > s->left) return SRS_E_IO;
    s->left -= len;
    return SRS_OK;
}

static void test_writer_misuse(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_TETRA, &m) == SRS_OK);
    tu_membuf b = {0};
    srs_sink s = tu_membuf_sink(&b);
    srs_writer *w = NULL;
    srs_container_desc bad[] = {{0, 8, 1, 0, 0}, {1, 2, 1, 0, 0}, {1, 8, 1, 99, 0}};
    for (int i = 0; i < 3; i++) CHECK(srs_writer_open(ctx, s, &bad[i], &m, &w) == SRS_E_ARG && !w);
    srs_container_desc toomany = {1, 8, 17, 0, 0};
    CHECK(srs_writer_open(ctx, s, &toomany, &m, &w) == SRS_E_LIMIT && !w);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 2, 0, 0};
    CHECK(srs_writer_open(ctx, s, &d, &m, &w) == SRS_OK);
    double rec[3 * 64] = {0};
    uint64_t idx = 0;
    CHECK(srs_writer_put(w, rec, 1) == SRS_E_ARG);          /* no level begun */
    CHECK(srs_writer_level_begin(w, 2) == SRS_E_ARG);      /* out of order */
    CHECK(srs_writer_level_begin(w, 1) == SRS_OK);
    CHECK(srs_writer_block_bytes(w, 4096) == SRS_E_ARG);   /* inside a level */
    CHECK(srs_writer_orig_index(w, &idx, 1) == SRS_E_ARG); /* before the levels */
    CHECK(srs_writer_put(w, rec, 7) == SRS_E_ARG);          /* level 1 of a tetrahedron: 6 */
    CHECK(srs_writer_put(w, rec, 5) == SRS_OK);
    CHECK(srs_writer_level_end(w) == SRS_E_ARG);            /* one record missing */
    CHECK(srs_writer_put(w, rec, 1) == SRS_OK);
    CHECK(srs_writer_level_end(w) == SRS_OK);
    CHECK(srs_writer_level_params(w, 3, rec, 1) == SRS_E_ARG);
    CHECK(srs_writer_level_params(w, 1, rec, 33) == SRS_E_ARG);
    CHECK(srs_writer_meta(w, "", "x") == SRS_E_ARG);
    CHECK(srs_writer_finish(w) == SRS_E_ARG);               /* level 2 missing */
    CHECK(srs_writer_level_begin(w, 2) == SRS_E_ARG);      /* finished */
    srs_writer_free(w);
    free(b.data);
    /* a sink that fails after 5000 bytes: the error sticks */
    failing_sink fs = {5000};
    srs_sink bad_sink = {fail_write, &fs};
    CHECK(srs_writer_open(ctx, bad_sink, &d, &m, &w) == SRS_OK);
    srs_container_desc big = {SRS_KIND_GEOMETRY, 8, 5, 0, 0};
    srs_writer_free(w);
    CHECK(srs_writer_open(ctx, bad_sink, &big, &m, &w) == SRS_OK);
    int rc = SRS_OK;
    for (unsigned l = 1; l <= 5 && !rc; l++) {
        rc = srs_writer_level_begin(w, l);
        for (uint64_t i = 0; !rc && i < srs_level_new_count(&m, l); i++) rc = srs_writer_put(w, rec, 1);
        if (!rc) rc = srs_writer_level_end(w);
    }
    if (!rc) rc = srs_writer_finish(w);
    CHECK_MSG(rc == SRS_E_IO, "rc %d", rc);
    CHECK(srs_writer_finish(w) == SRS_E_IO);
    srs_writer_free(w);
    /* abandon in the middle: nothing leaks (the sanitizer build checks) */
    memset(&b, 0, sizeof b);
    CHECK(srs_writer_open(ctx, s, &d, &m, &w) == SRS_OK);
    CHECK(srs_writer_level_begin(w, 1) == SRS_OK);
    srs_writer_free(w);
    free(b.data);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* A valid file whose counts exceed the reader's limits is SRS_E_LIMIT. */
static void test_limits_on_open(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_OCTA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 3, 0, 0};
    CHECK(fx_write(&fx, &d, NULL) == SRS_OK);
    srs_limits lim = srs_ctx_limits(ctx), def = lim;
    srs_file *f = NULL;
    lim.max_levels = 2;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(fx_open(&fx, &f) == SRS_E_LIMIT && !f);
    lim = def;
    lim.max_vertices = srs_level_vertex_count(&fx.m, 3) - 1;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(fx_open(&fx, &f) == SRS_E_LIMIT && !f);
    lim = def;
    lim.max_base_faces = 7;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(fx_open(&fx, &f) == SRS_E_LIMIT && !f);
    lim.max_base_faces = 8;
    srs_ctx_set_limits(ctx, &lim);
    CHECK(fx_open(&fx, &f) == SRS_OK && f);
    srs_file_close(f);
    fx_free(&fx);
}

/* The byte layout of docs/spec/FORMAT.md, field by field, on a small file. */
static void test_format_pinned(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    srs_container_desc d = {SRS_KIND_WAVELET, 4, 2, 0, 3};
    extras x = {1, 0, 0, 0, 0, 0};
    CHECK(fx_write(&fx, &d, &x) == SRS_OK);
    const uint8_t *p = fx.b.data;
    CHECK(!memcmp(p, "\x89SRS\r\n\x1a\n", 8));
    CHECK(p[8] == 2 && p[9] == 0 && p[10] == 0 && p[11] == 0); /* version 2.0 */
    CHECK(le32(p + 12) == 128 && le32(p + 16) == 2 && le32(p + 20) == 4 && le32(p + 24) == 2);
    CHECK(le32(p + 28) == 4 && le32(p + 32) == 4 && le32(p + 36) == 6);
    CHECK(le32(p + 40) == 0 && le32(p + 48) == 3 && le32(p + 52) == 0);
    CHECK(le64(p + 56) == srs_level_vertex_count(&fx.m, 2));
    CHECK(le64(p + 120) == srs_checksum(p, 120));
    /* base section right after the header */
    CHECK(!memcmp(p + 128, "BASE", 4) && le64(p + 136) == 40 + 4 * 24 + 4 * 12);
    CHECK(le64(p + 144) == 4 && le64(p + 152) == 4);
    double x0;
    memcpy(&x0, p + 168, 8);
    CHECK(x0 == fx.m.pos[0]);
    CHECK(le32(p + 168 + 96) == fx.m.fv[0] && le32(p + 168 + 96 + 4) == fx.m.fv[1]);
    /* level 1 section: 6 records, groups of 3 faces, 1 block per group, 2 blocks */
    size_t l1 = 128 + 40 + 96 + 48;
    CHECK(!memcmp(p + l1, "LEVL", 4) && le32(p + l1 + 4) == 1);
    CHECK(le64(p + l1 + 16) == 6 && le32(p + l1 + 24) == 3 && le32(p + l1 + 28) == 1);
    CHECK(le64(p + l1 + 32) == 2);
    const uint8_t *blk = p + l1 + 40;
    CHECK(!memcmp(blk, "BLCK", 4) && le32(blk + 4) == 1 && le64(blk + 8) == 0);
    uint64_t r0 = srs_patch_level_start(&fx.m, 1, 3);
    /* the second block starts at the record of face 3 */
    CHECK(!memcmp(blk + 40 + ((r0 * 12 + 7) & ~(uint64_t)7), "BLCK", 4));
    CHECK(le64(blk + 40 + ((r0 * 12 + 7) & ~(uint64_t)7) + 8) == r0);
    CHECK(le64(blk + 16) == r0 * 12 && le64(blk + 24) == r0 * 12);
    CHECK(le64(blk + 32) == srs_checksum(blk + 40, (size_t)(r0 * 12)));
    float f0;
    memcpy(&f0, blk + 40, 4);
    CHECK(f0 == (float)tu_record_val(1, 0, 0, 0));
    /* uncompressed: the section length is in its header */
    uint64_t len1 = le64(p + l1 + 8);
    CHECK(len1 > 0 && le64(p + l1 + len1 - 64) == (uint64_t)(blk - p)); /* index entry 0 */
    /* footer and trailer */
    const uint8_t *ft = p + fx.b.len - 40;
    CHECK(!memcmp(ft + 32, "SRSEND\r\n", 8));
    CHECK(le64(ft + 24) == srs_checksum(ft, 24));
    uint64_t toff = le64(ft), tlen = le64(ft + 8);
    CHECK(toff + tlen == fx.b.len - 40 && le64(ft + 16) == srs_checksum(p + toff, (size_t)tlen));
    CHECK(!memcmp(p + toff, "TRLR", 4) && le32(p + toff + 4) == 4); /* BASE, LEVL x2, PARM */
    CHECK(tlen == 8 + 4 * 48);
    const uint8_t *e = p + toff + 8;
    CHECK(!memcmp(e, "BASE", 4) && le64(e + 8) == 128 && le64(e + 24) == srs_checksum(p + 128, 40 + 96 + 48));
    e += 48;
    CHECK(!memcmp(e, "LEVL", 4) && le64(e + 8) == l1 && le64(e + 16) == len1);
    CHECK(le64(e + 24) == srs_checksum(p + l1, (size_t)len1));
    CHECK(le64(e + 32) == l1 + len1 - 64 && le64(e + 40) == srs_checksum(p + l1 + len1 - 64, 64));
    e += 96;
    CHECK(!memcmp(e, "PARM", 4) && le64(e + 16) == 40 + 3 * 264);
    const uint8_t *pa = p + le64(e + 8);
    CHECK(le32(pa + 40 + 264) == 2); /* level 1 has 2 params */
    double p1;
    memcpy(&p1, pa + 40 + 264 + 8 + 8, 8);
    CHECK(p1 == 11.125);
    fx_free(&fx);
}

/* The largest raw size of any block of any level (from the block indices). */
static uint64_t max_block_raw(const uint8_t *p, size_t n)
{
    size_t k;
    uint64_t *ix = block_entries(p, n, &k), most = 0;
    for (size_t j = 0; ix && j < k; j++)
        if (le64(p + ix[j] + 8) > most) most = le64(p + ix[j] + 8);
    free(ix);
    return most;
}

/* The most records of one face at level l (all three edges owned). */
static uint64_t face_max(unsigned l)
{
    uint64_t n = 1ull << l, h = n / 2;
    return 3 * h + (n - 1) * (n - 2) / 2 - (h > 1 ? (h - 1) * (h - 2) / 2 : 0);
}

/* Automatic blocking: 64 faces per group, fewer when that exceeds 1 MiB; a
 * face bigger than 1 MiB is cut into pieces (docs/spec/FORMAT.md section 12). */
static void test_auto_blocks(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_OCTA) == SRS_OK);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 9, 1, 0};
    extras x = {0, 0, 0, 1, 100000, 0};
    CHECK(fx_write(&fx, &d, &x) == SRS_OK);
    srs_file *f;
    CHECK(fx_open(&fx, &f) == SRS_OK);
    if (f) {
        srs_file_stats st;
        srs_file_stats_get(f, &st);
        uint64_t per = (1u << 20) / 24;
        for (unsigned l = 1; l <= 9; l++) {
            uint64_t fm = face_max(l), want = per / fm;
            if (want > 64) want = 64;
            if (want < 1) want = 1;
            if (want > fx.m.nf) want = fx.m.nf;
            uint64_t pieces = (want * fm + per - 1) / per;
            CHECK_MSG(st.level[l].faces_per_block == want, "level %u: %u, want %llu", l,
                      st.level[l].faces_per_block, (unsigned long long)want);
            CHECK_MSG(st.level[l].blocks_per_group == pieces, "level %u: %u pieces, want %llu", l,
                      st.level[l].blocks_per_group, (unsigned long long)pieces);
            CHECK(st.level[l].records_per_block == (want * fm + pieces - 1) / pieces);
            CHECK(st.level[l].blocks == (fx.m.nf + want - 1) / want * pieces);
            CHECK(st.level[l].records == srs_level_new_count(&fx.m, l));
        }
        /* level 9: a patch holds up to 98688 records (2.4 MB): 3 blocks each */
        CHECK(face_max(9) == 98688 && st.level[9].faces_per_block == 1);
        CHECK(st.level[9].blocks_per_group == 3 && st.level[9].blocks == 24);
        CHECK(st.level[8].blocks_per_group == 1 && st.level[3].faces_per_block == 8);
        CHECK(max_block_raw(fx.b.data, fx.b.len) <= (1u << 20));
        CHECK(check_all(f, &fx.m, 1));
    }
    srs_file_close(f);
    fx_free(&fx);
}

/* Walks a file from the front as FORMAT.md section 10 says, using only the
 * headers; checks that each level's blocks tile its records in order and
 * that no block holds more than records_per_block records. */
static int walk_sequential(const uint8_t *p, size_t n, const srs_basemesh *m, int scalar)
{
    size_t at = 128;
    while (at + 40 <= n && memcmp(p + at, "TRLR", 4)) {
        if (memcmp(p + at, "LEVL", 4)) {
            uint64_t len = le64(p + at + 8);
            if (len < 40 || len > n - at) return 0;
            at += (size_t)len;
            continue;
        }
        unsigned l = le32(p + at + 4);
        uint64_t recs = le64(p + at + 16), F = le32(p + at + 24), P = le32(p + at + 28);
        uint64_t nb = le64(p + at + 32), C = (F * face_max(l) + P - 1) / P, next = 0;
        if (recs != srs_level_new_count(m, l) || nb != (m->nf + F - 1) / F * P) return 0;
        at += 40;
        for (uint64_t j = 0; j < nb; j++) {
            if (at + 40 > n || memcmp(p + at, "BLCK", 4) || le32(p + at + 4) != l) return 0;
            uint64_t first = le64(p + at + 8), raw = le64(p + at + 16), stored = le64(p + at + 24);
            uint64_t cnt = raw / (3 * (uint64_t)scalar);
            if (first != next || cnt > C || stored > n - at - 40) return 0;
            /* a block starts with a new group or continues the previous one */
            if (j % P == 0 && first != srs_patch_level_start(m, l, (uint32_t)(j / P * F))) return 0;
            next = first + cnt;
            at += 40 + (size_t)((stored + 7) & ~(uint64_t)7);
        }
        if (next != recs) return 0;
        at += (size_t)(32 * nb);
    }
    return at + 40 <= n && !memcmp(p + at, "TRLR", 4);
}

/* A split level, byte by byte: LEVL header, block headers, block index, and
 * the sequential walk. */
static void test_split_layout(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_SQUARE) == SRS_OK);
    for (int z = 0; z <= 1; z++)
        for (int sc = 4; sc <= 8; sc += 4) {
            /* 100 bytes: floor(100 / (3 sc)) records per block at most */
            srs_container_desc d = {SRS_KIND_GEOMETRY, sc, 4, z ? 3 : 0, 0};
            extras x = {0, 0, 0, z, 37, 100};
            CHECK(fx_write(&fx, &d, &x) == SRS_OK);
            uint64_t per = 100 / (3 * (uint64_t)sc);
            CHECK_MSG(walk_sequential(fx.b.data, fx.b.len, &fx.m, sc), "scalar %d zstd %d", sc, z);
            CHECK(max_block_raw(fx.b.data, fx.b.len) <= per * 3 * (uint64_t)sc);
            /* level 4 of the square: 1 face per group, ceil(108 / per) pieces */
            uint64_t toff = le64(fx.b.data + fx.b.len - 40);
            const uint8_t *e = fx.b.data + toff + 8 + 48 * 4; /* BASE, LEVL 1..3, LEVL 4 */
            CHECK(!memcmp(e, "LEVL", 4) && le32(e + 4) == 4);
            const uint8_t *h = fx.b.data + le64(e + 8);
            uint64_t P = (face_max(4) + per - 1) / per, C = (face_max(4) + P - 1) / P;
            CHECK(face_max(4) == 108);
            CHECK_MSG(le32(h + 24) == 1 && le32(h + 28) == P && le64(h + 32) == 2 * P, "F %u P %u nb %llu want P %llu", le32(h + 24), le32(h + 28), (unsigned long long)le64(h + 32), (unsigned long long)P);
            /* block j = (face j / P, piece j % P): its first record, its size */
            const uint8_t *ix = fx.b.data + le64(e + 32);
            for (uint64_t j = 0; j < 2 * P; j++) {
                uint32_t fc = (uint32_t)(j / P);
                uint64_t fs = srs_patch_level_start(&fx.m, 4, fc), fn = srs_patch_level_count(&fx.m, 4, fc);
                uint64_t a = (j % P) * C < fn ? (j % P) * C : fn;
                uint64_t c = (j % P + 1) * C < fn ? (j % P + 1) * C : fn;
                const uint8_t *bh = fx.b.data + le64(ix + 32 * j);
                CHECK_MSG(le64(bh + 8) == fs + a, "block %llu", (unsigned long long)j);
                CHECK(le64(bh + 16) == (c - a) * 3 * (uint64_t)sc && le64(ix + 32 * j + 8) == le64(bh + 16));
            }
            srs_file *f;
            CHECK(fx_open(&fx, &f) == SRS_OK);
            if (f) {
                srs_file_stats st;
                srs_file_stats_get(f, &st);
                CHECK(st.level[4].blocks_per_group == P && st.level[4].records_per_block == C);
                CHECK(check_all(f, &fx.m, z) && srs_file_verify(f) == SRS_OK);
            }
            srs_file_close(f);
        }
    fx_free(&fx);
}

/* LEVL headers whose blocking fields are impossible or disagree with the
 * block count are SRS_E_FORMAT at open. */
static void test_bad_blocking_fields(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 3, 0, 1};
    extras x = {0, 0, 0, 0, 0, 200}; /* level 3: P = 4, 16 blocks */
    CHECK(fx_write(&fx, &d, &x) == SRS_OK);
    uint64_t toff = le64(fx.b.data + fx.b.len - 40);
    size_t h = (size_t)le64(fx.b.data + toff + 8 + 48 * 3 + 8); /* LEVL 3 */
    CHECK(!memcmp(fx.b.data + h, "LEVL", 4) && le32(fx.b.data + h + 28) == 4 && le64(fx.b.data + h + 32) == 16);
    struct { uint32_t F, P; uint64_t nb; } bad[] = {
        {0, 4, 16}, {5, 4, 4}, {1, 0, 0}, {1, 3, 16}, {1, 5, 16}, {1, 5, 20}, {2, 4, 8},
        {1, 31, 124}, {1, 0xffffffffu, 4ull * 0xffffffffu},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint8_t *q = malloc(fx.b.len);
        memcpy(q, fx.b.data, fx.b.len);
        put32(q + h + 24, bad[i].F);
        put32(q + h + 28, bad[i].P);
        put64(q + h + 32, bad[i].nb);
        srs_file *f = NULL;
        int rc = open_bytes(ctx, q, fx.b.len, &f);
        CHECK_MSG(rc == SRS_E_FORMAT && !f, "case %zu: rc %d", i, rc);
        free(q);
    }
    fx_free(&fx);
}

static int discard_write(void *o, const void *buf, size_t len)
{
    (void)buf;
    *(uint64_t *)o += len;
    return SRS_OK;
}

/* The writer's memory does not grow with the patch size, and neither does
 * the reader's: octahedron patches of 24768 (level 8) and 393600 records
 * (level 10, 9.4 MB) need the same few MiB. */
static void test_bounded_memory(void)
{
    srs_ctx *helper = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(helper, M_OCTA, &m) == SRS_OK);
    size_t peak[2][2] = {{0}};
    for (int z = 0; z <= 1; z++)
        for (int big = 0; big <= 1; big++) {
            tu_counter cnt = {0, 0};
            srs_allocator al = tu_counting_allocator(&cnt);
            srs_ctx *ctx = srs_ctx_create(&al);
            size_t base = cnt.cur;
            unsigned N = big ? 10 : 8;
            srs_container_desc d = {SRS_KIND_GEOMETRY, 8, N, z ? 1 : 0, 0};
            extras x = {0, 0, 0, 1, 4096, 0};
            uint64_t bytes = 0;
            srs_sink sink = {discard_write, &bytes};
            cnt.peak = base;
            CHECK(write_to(ctx, sink, &m, &d, &x) == SRS_OK);
            peak[z][big] = cnt.peak - base;
            CHECK(cnt.cur == base);
            CHECK(bytes > (z ? 0 : big ? 75000000u : 4000000u));
            srs_ctx_free(ctx);
        }
    for (int z = 0; z <= 1; z++) {
        CHECK_MSG(peak[z][1] <= peak[z][0] + (64u << 10), "zstd %d: peak %zu at level 8, %zu at level 10",
                  z, peak[z][0], peak[z][1]);
        /* one 1 MiB block + 1 MiB of output buffer (+ zstd's state) */
        CHECK_MSG(peak[z][1] < (z ? 8u : 3u) << 20, "zstd %d: writer peak %zu", z, peak[z][1]);
    }
    /* reading a compressed level-10 file back: one decoded block at a time */
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 10, 1, 0};
    extras x = {0, 0, 0, 1, 4096, 0};
    tu_membuf b;
    CHECK(write_mem(helper, &m, &d, &x, &b) == SRS_OK);
    tu_counter cnt = {0, 0};
    srs_allocator al = tu_counting_allocator(&cnt);
    srs_ctx *ctx = srs_ctx_create(&al);
    size_t base = cnt.cur;
    cnt.peak = base;
    srs_file *f = NULL;
    CHECK(open_bytes(ctx, b.data, b.len, &f) == SRS_OK);
    if (f) {
        uint64_t s = srs_patch_level_start(&m, 10, 5), c = srs_patch_level_count(&m, 10, 5);
        double *patch = malloc(c * 24);
        CHECK(c > 390000 && srs_file_read_patch(f, 10, 5, patch) == SRS_OK);
        CHECK(patch[0] == tu_record_val(10, s, 0, 1) && patch[3 * c - 1] == tu_record_val(10, s + c - 1, 2, 1));
        free(patch);
        CHECK(srs_file_verify(f) == SRS_OK);
        CHECK_MSG(cnt.peak - base < (4u << 20), "reader peak %zu", cnt.peak - base);
    }
    srs_file_close(f);
    srs_ctx_free(ctx);
    free(b.data);
    srs_basemesh_free(helper, &m);
    srs_ctx_free(helper);
}

/* N = 0: a base mesh alone (with original indices). */
static void test_base_only(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_SQUARE) == SRS_OK);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 4, 0, 3, 0};
    extras x = {0, 1, 0, 0, 0, 0};
    CHECK(fx_write(&fx, &d, &x) == SRS_OK);
    srs_file *f;
    CHECK(fx_open(&fx, &f) == SRS_OK);
    if (f) {
        double pos[12];
        CHECK(srs_file_read(f, 0, 0, 4, pos) == SRS_OK && !memcmp(pos, fx.m.pos, sizeof pos));
        CHECK(srs_file_read(f, 1, 0, 1, pos) == SRS_E_ARG);
        uint64_t o[4];
        CHECK(srs_file_orig_index(f, 0, 4, o) == SRS_OK && o[0] == 3 && o[1] == 2);
        CHECK(srs_file_verify(f) == SRS_OK);
    }
    srs_file_close(f);
    fx_free(&fx);
}

/* A section with a tag this reader does not know (a later minor version)
 * is skipped; the rest of the file reads as before. */
static void test_unknown_section_skipped(void)
{
    fixture fx;
    CHECK(fx_mesh(&fx, M_TETRA) == SRS_OK);
    srs_ctx *ctx = fx.ctx;
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 2, 0, 0};
    CHECK(fx_write(&fx, &d, NULL) == SRS_OK);
    uint64_t toff = le64(fx.b.data + fx.b.len - 40), tlen = le64(fx.b.data + fx.b.len - 32);
    uint32_t ns = le32(fx.b.data + toff + 4);
    size_t n2 = fx.b.len + 48 + 48;
    uint8_t *q = calloc(1, n2);
    memcpy(q, fx.b.data, (size_t)toff);
    uint8_t *sec = q + toff; /* 40-byte header + 8 bytes payload */
    memcpy(sec, "XTRA", 4);
    put64(sec + 8, 48);
    memcpy(sec + 40, "future!", 8);
    uint8_t *t = sec + 48;
    memcpy(t, fx.b.data + toff, (size_t)tlen);
    put32(t + 4, ns + 1);
    uint8_t *e = t + tlen;
    memcpy(e, "XTRA", 4);
    put64(e + 8, toff);
    put64(e + 16, 48);
    put64(e + 24, srs_checksum(sec, 48));
    uint8_t *ft = e + 48;
    put64(ft, toff + 48);
    put64(ft + 8, tlen + 48);
    put64(ft + 16, srs_checksum(t, (size_t)tlen + 48));
    put64(ft + 24, srs_checksum(ft, 24));
    memcpy(ft + 32, "SRSEND\r\n", 8);
    srs_file *f = NULL;
    int rc = open_bytes(ctx, q, n2, &f);
    CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
    if (f) {
        srs_file_stats st;
        srs_file_stats_get(f, &st);
        CHECK(st.sections == ns + 1 && st.unknown_sections == 1);
        CHECK(check_all(f, &fx.m, 0) && srs_file_verify(f) == SRS_OK);
    }
    srs_file_close(f);
    /* the same file declaring a required feature is refused */
    put32(q + 52, 1);
    put64(q + 120, srs_checksum(q, 120));
    f = NULL;
    CHECK(open_bytes(ctx, q, n2, &f) == SRS_E_UNSUPPORTED && !f);
    put32(q + 52, 0);
    q[8] = 3; /* a later major version */
    put64(q + 120, srs_checksum(q, 120));
    CHECK(open_bytes(ctx, q, n2, &f) == SRS_E_UNSUPPORTED && !f);
    q[8] = 1; /* 1.0 (unreleased, faces-only blocks) is not read */
    put64(q + 120, srs_checksum(q, 120));
    CHECK(open_bytes(ctx, q, n2, &f) == SRS_E_UNSUPPORTED && !f);
    free(q);
    fx_free(&fx);
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN); /* feeders of pipes that open stops reading */
    RUN(test_roundtrip_all_variants);
    RUN(test_compressed_equals_uncompressed);
    RUN(test_random_access);
    RUN(test_cursors_threads);
    RUN(test_write_pipe_and_file);
    RUN(test_open_pipe_spools);
    RUN(test_truncation);
    RUN(test_flip_every_byte);
    RUN(test_huge_header_no_allocation);
    RUN(test_spool_bound);
    RUN(test_text_mode_damage);
    RUN(test_empty_and_missing);
    RUN(test_kind_params_orig_meta);
    RUN(test_writer_misuse);
    RUN(test_limits_on_open);
    RUN(test_format_pinned);
    RUN(test_auto_blocks);
    RUN(test_split_layout);
    RUN(test_bad_blocking_fields);
    RUN(test_bounded_memory);
    RUN(test_base_only);
    RUN(test_unknown_section_skipped);
    return test_summary();
}
