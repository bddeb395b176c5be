/* test_parse_pool.c -- parsing into stores of a pool (srs_mesh_parse_pool)
 * gives the arrays srs_mesh_parse gives, in RAM and spilled, for every
 * format; its failures leave no store behind; an unmappable input spooled
 * through a temporary file parses the same. */
#include "io/meshio.h"
#include "testutil.h"
#include "util.h"

#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

static srs_ctx *ctx;

/* A mesh of nv random vertices and nf triangles. */
static void random_mesh(uint64_t nv, uint64_t nf, uint64_t seed, srs_flatmesh *m)
{
    *m = (srs_flatmesh){.nv = nv, .nf = nf, .pos = malloc(nv * 24), .tri = malloc(nf * 12), .dropped = 0};
    for (uint64_t i = 0; i < 3 * nv; i++) m->pos[i] = (double)(tu_rand(&seed) % 2000001) / 1024.0 - 900.0;
    for (uint64_t i = 0; i < 3 * nf; i++) m->tri[i] = (uint32_t)(tu_rand(&seed) % nv);
}

static const struct {
    srs_mesh_format fmt;
    int binary, f64;
    const char *name;
} formats[] = {
    {SRS_FMT_OBJ, 0, 0, "OBJ"},
    {SRS_FMT_OFF, 0, 0, "OFF"},
    {SRS_FMT_PLY, 0, 1, "ASCII PLY"},
    {SRS_FMT_PLY, 1, 1, "binary PLY"},
    {SRS_FMT_PLY, 1, 0, "binary PLY float32"},
};
#define NFMT (sizeof formats / sizeof formats[0])

static int write_mesh(const srs_flatmesh *m, size_t i, tu_membuf *b)
{
    srs_mesh_write_opts o;
    srs_mesh_write_defaults(&o, formats[i].fmt, formats[i].binary);
    o.ply_float64 = formats[i].f64;
    memset(b, 0, sizeof *b);
    return srs_mesh_write_with(ctx, tu_membuf_sink(b), &o, m);
}

static int same(const srs_flatmesh *a, const srs_flatmesh *b)
{
    return a->nv == b->nv && a->nf == b->nf && a->dropped == b->dropped &&
           !memcmp(a->pos, b->pos, a->nv * 24) && !memcmp(a->tri, b->tri, a->nf * 12);
}

/* Every format, in RAM and with every store in a file: the same arrays as
 * srs_mesh_parse, and nothing left in the pool once freed. */
static void test_same_arrays(void)
{
    srs_flatmesh m;
    random_mesh(20000, 40000, 3, &m);
    for (size_t i = 0; i < NFMT; i++) {
        tu_membuf b;
        CHECK(write_mesh(&m, i, &b) == SRS_OK);
        srs_flatmesh ref, got;
        CHECK(srs_mesh_parse(ctx, b.data, b.len, SRS_FMT_AUTO, &ref) == SRS_OK);
        for (int spill = 0; spill < 2; spill++) {
            srs_store_pool pool;
            srs_store_pool_init(&pool, spill ? 0 : (uint64_t)1 << 30);
            pool.force_file = spill;
            srs_store pos, tri;
            CHECK(srs_mesh_parse_pool(ctx, b.data, b.len, SRS_FMT_AUTO, &pool, &pos, &tri, &got) == SRS_OK);
            CHECK_MSG(same(&ref, &got), "%s, spill %d", formats[i].name, spill);
            CHECK(srs_store_is_file(&pos) == spill && got.pos == pos.data && got.tri == tri.data);
            srs_store_free(ctx, &pos);
            srs_store_free(ctx, &tri);
            CHECK(pool.ram_bytes == 0 && pool.file_bytes == 0);
        }
        srs_flatmesh_free(ctx, &ref);
        tu_membuf_free(&b);
    }
    srs_flatmesh_free(ctx, &m);
}

/* Truncated mid-record, an index out of range in the last face, and no
 * temporary directory: the parser's error, both stores empty, the pool
 * back to zero. */
static void test_failures_leave_nothing(void)
{
    srs_flatmesh m;
    random_mesh(2000, 4000, 5, &m);
    for (size_t i = 0; i < NFMT; i++) {
        tu_membuf b;
        CHECK(write_mesh(&m, i, &b) == SRS_OK);
        srs_store_pool pool;
        srs_store_pool_init(&pool, 0);
        pool.force_file = 1;
        srs_store pos, tri;
        srs_flatmesh got;
        /* cut inside the last face record (text: before its last digit) */
        size_t cut = b.len - (formats[i].binary ? 5 : 3);
        int rc = srs_mesh_parse_pool(ctx, b.data, cut, SRS_FMT_AUTO, &pool, &pos, &tri, &got);
        CHECK_MSG(rc == SRS_E_PARSE || (rc == SRS_OK && !formats[i].binary), "%s: %d %s",
                  formats[i].name, rc, srs_ctx_message(ctx));
        if (rc == SRS_OK) { /* text: a shorter last index still parses */
            srs_store_free(ctx, &pos);
            srs_store_free(ctx, &tri);
        }
        CHECK(!pos.data && !tri.data && pool.file_bytes == 0);
        tu_membuf_free(&b);
    }
    /* the last face of a text mesh names a vertex past the end */
    srs_flatmesh bad = m;
    bad.tri = malloc(m.nf * 12);
    memcpy(bad.tri, m.tri, m.nf * 12);
    tu_membuf b;
    CHECK(write_mesh(&bad, 0, &b) == SRS_OK);
    char *last = (char *)b.data + b.len - 2;
    while (*last != ' ') last--;
    size_t keep = (size_t)(last - (char *)b.data) + 1;
    unsigned char *t = malloc(keep + 16);
    memcpy(t, b.data, keep);
    memcpy(t + keep, "2001\n", 5);
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    pool.force_file = 1;
    srs_store pos, tri;
    srs_flatmesh got;
    CHECK(srs_mesh_parse_pool(ctx, t, keep + 5, SRS_FMT_OBJ, &pool, &pos, &tri, &got) == SRS_E_PARSE);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "out of range") && strstr(srs_ctx_message(ctx), "line 6001"),
              "%s", srs_ctx_message(ctx));
    CHECK(!pos.data && !tri.data && pool.file_bytes == 0 && got.pos == NULL);
    free(t);

    const char *old = getenv("TMPDIR");
    char *saved = old ? strdup(old) : NULL;
    setenv("TMPDIR", "/nonexistent-srs-dir", 1);
    CHECK(srs_mesh_parse_pool(ctx, b.data, b.len, SRS_FMT_OBJ, &pool, &pos, &tri, &got) == SRS_E_IO);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "/nonexistent-srs-dir") != NULL, "%s", srs_ctx_message(ctx));
    CHECK(!pos.data && !tri.data && pool.file_bytes == 0);
    const void *map;
    size_t len;
    int fds[2];
    CHECK(pipe(fds) == 0);
    CHECK(write(fds[1], "v 0 0 0\n", 8) == 8);
    close(fds[1]);
    CHECK(srs_mesh_spool_fd(ctx, fds[0], "<pipe>", 0, &map, &len) == SRS_E_IO && len == 0);
    close(fds[0]);
    if (saved) setenv("TMPDIR", saved, 1);
    else unsetenv("TMPDIR");
    free(saved);
    tu_membuf_free(&b);
    free(bad.tri);
    srs_flatmesh_free(ctx, &m);
}

/* Bytes written into a pipe by a child, in pieces larger and smaller than
 * the spool's chunk. */
static int pipe_of(const tu_membuf *b, pid_t *child)
{
    int fds[2];
    if (pipe(fds)) return -1;
    *child = fork();
    if (*child == 0) {
        close(fds[0]);
        size_t at = 0, k = 1000;
        while (at < b->len) {
            size_t n = b->len - at < k ? b->len - at : k;
            if (write(fds[1], b->data + at, n) != (ssize_t)n) _exit(1);
            at += n;
            k = k * 7 % 3000017 + 1;
        }
        _exit(0);
    }
    close(fds[1]);
    return fds[0];
}

static void test_spool(void)
{
    srs_flatmesh m;
    random_mesh(50000, 100000, 9, &m);
    tu_membuf b;
    CHECK(write_mesh(&m, 3, &b) == SRS_OK && b.len > ((size_t)2 << 20));
    pid_t child;
    int fd = pipe_of(&b, &child);
    CHECK(fd >= 0);
    const void *map = NULL;
    size_t len = 0;
    CHECK(srs_mesh_spool_fd(ctx, fd, "<pipe>", 0, &map, &len) == SRS_OK);
    close(fd);
    int st;
    waitpid(child, &st, 0);
    CHECK(len == b.len && map && !memcmp(map, b.data, len));
    srs_store_pool pool;
    srs_store_pool_init(&pool, 0);
    srs_store pos, tri;
    srs_flatmesh got, ref;
    CHECK(srs_mesh_parse(ctx, b.data, b.len, SRS_FMT_AUTO, &ref) == SRS_OK);
    CHECK(srs_mesh_parse_pool(ctx, map, len, SRS_FMT_AUTO, &pool, &pos, &tri, &got) == SRS_OK);
    CHECK(same(&ref, &got));
    srs_store_free(ctx, &pos);
    srs_store_free(ctx, &tri);
    srs_flatmesh_free(ctx, &ref);
    if (len) munmap((void *)map, len);
    /* a limit below the size, and an empty pipe */
    fd = pipe_of(&b, &child);
    CHECK(srs_mesh_spool_fd(ctx, fd, "<pipe>", b.len - 1, &map, &len) == SRS_E_LIMIT && len == 0);
    close(fd);
    waitpid(child, &st, 0);
    tu_membuf e = {NULL, 0, 0};
    fd = pipe_of(&e, &child);
    CHECK(srs_mesh_spool_fd(ctx, fd, "<pipe>", 0, &map, &len) == SRS_OK && len == 0 && map);
    close(fd);
    waitpid(child, &st, 0);
    tu_membuf_free(&b);
    srs_flatmesh_free(ctx, &m);
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    ctx = srs_ctx_create(NULL);
    RUN(test_same_arrays);
    RUN(test_failures_leave_nothing);
    RUN(test_spool);
    srs_ctx_free(ctx);
    return test_summary();
}
