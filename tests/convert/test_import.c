/* test_import.c -- import -> export -> parse is the identity, in any order. */
#include "convert/import.h"
#include "convert/export.h"
#include "convert/gen.h"
#include "testutil.h"
#include "util.h"

#include <unistd.h>

static srs_ctx *ctx;

/* Shuffles vertex order, face order and the corner rotation of each face. */
static void shuffle_mesh(srs_flatmesh *m, uint64_t seed)
{
    uint64_t st = seed;
    uint32_t *perm = malloc(m->nv * sizeof *perm);
    double *pos = malloc(m->nv * 3 * sizeof *pos);
    for (uint64_t i = 0; i < m->nv; i++) perm[i] = (uint32_t)i;
    for (uint64_t i = m->nv; i > 1; i--) {
        uint64_t j = tu_rand(&st) % i;
        uint32_t t = perm[i - 1]; perm[i - 1] = perm[j]; perm[j] = t;
    }
    for (uint64_t i = 0; i < m->nv; i++) memcpy(pos + 3 * perm[i], m->pos + 3 * i, 3 * sizeof(double));
    memcpy(m->pos, pos, m->nv * 3 * sizeof *pos);
    for (uint64_t f = 0; f < m->nf; f++)
        for (int k = 0; k < 3; k++) m->tri[3 * f + k] = perm[m->tri[3 * f + k]];
    for (uint64_t f = m->nf; f > 1; f--) {
        uint64_t g = tu_rand(&st) % f;
        for (int k = 0; k < 3; k++) {
            uint32_t t = m->tri[3 * (f - 1) + k]; m->tri[3 * (f - 1) + k] = m->tri[3 * g + k]; m->tri[3 * g + k] = t;
        }
    }
    for (uint64_t f = 0; f < m->nf; f++) {
        unsigned r = (unsigned)(tu_rand(&st) % 3);
        uint32_t t[3] = {m->tri[3 * f], m->tri[3 * f + 1], m->tri[3 * f + 2]};
        for (int k = 0; k < 3; k++) m->tri[3 * f + k] = t[(k + r) % 3];
    }
    free(perm);
    free(pos);
}

/* Faces rotated so the smallest index comes first, then sorted. */
static int cmp_tri(const void *a, const void *b)
{
    const uint32_t *x = a, *y = b;
    for (int k = 0; k < 3; k++)
        if (x[k] != y[k]) return x[k] < y[k] ? -1 : 1;
    return 0;
}
static void normalise_faces(uint32_t *tri, uint64_t nf)
{
    for (uint64_t f = 0; f < nf; f++) {
        uint32_t *t = tri + 3 * f;
        while (t[0] > t[1] || t[0] > t[2]) { uint32_t a = t[0]; t[0] = t[1]; t[1] = t[2]; t[2] = a; }
    }
    qsort(tri, nf, 3 * sizeof *tri, cmp_tri);
}

static int import_to_file(const srs_flatmesh *m, const srs_import_opts *o, char **path, srs_import_report *rep)
{
    tu_membuf b = {0};
    int rc = srs_import_flatmesh(ctx, m, o, tu_membuf_sink(&b), rep);
    if (!rc) *path = tu_write_temp(b.data, b.len, ".srm");
    tu_membuf_free(&b);
    return rc;
}

static int export_parse(srs_file *f, unsigned level, int original, srs_mesh_format fmt, int binary, srs_flatmesh *out)
{
    tu_membuf b = {0};
    srs_export_opts eo = {.level = level, .format = fmt, .binary = binary, .original_order = original,
                          .ply_float64 = 1}; /* every bit */
    int rc = srs_export_mesh(ctx, f, &eo, tu_membuf_sink(&b));
    if (!rc) rc = srs_mesh_parse(ctx, b.data, b.len, fmt, out);
    tu_membuf_free(&b);
    return rc;
}

/* import (shuffled) -> export in original order -> parse == the shuffled input. */
static void check_roundtrip(const srs_flatmesh *orig, uint64_t seed, unsigned min_levels, int zstd)
{
    srs_flatmesh m = {orig->nv, orig->nf, malloc(orig->nv * 24), malloc(orig->nf * 12), 0};
    memcpy(m.pos, orig->pos, orig->nv * 24);
    memcpy(m.tri, orig->tri, orig->nf * 12);
    shuffle_mesh(&m, seed);
    srs_import_opts o = {0, 8, zstd, 0, 1};
    char *path = NULL;
    srs_import_report rep;
    int rc = import_to_file(&m, &o, &path, &rep);
    CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
    if (rc) goto out;
    CHECK_MSG(rep.levels >= min_levels, "levels %u < %u", rep.levels, min_levels);
    srs_file *f = NULL;
    CHECK((rc = srs_file_open_path(ctx, path, &f)) == SRS_OK);
    if (!rc) {
        static const srs_mesh_format fmts[] = {SRS_FMT_OFF, SRS_FMT_OBJ, SRS_FMT_PLY, SRS_FMT_PLY};
        for (int k = 0; k < 4; k++) {
            srs_flatmesh back;
            rc = export_parse(f, rep.levels, 1, fmts[k], k == 3, &back);
            CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
            if (rc) continue;
            CHECK(back.nv == m.nv && back.nf == m.nf);
            if (back.nv == m.nv) CHECK(memcmp(back.pos, m.pos, m.nv * 24) == 0);
            if (back.nf == m.nf) {
                uint32_t *t = malloc(m.nf * 12);
                memcpy(t, m.tri, m.nf * 12);
                normalise_faces(t, m.nf);
                normalise_faces(back.tri, back.nf);
                CHECK(memcmp(t, back.tri, m.nf * 12) == 0);
                free(t);
            }
            srs_flatmesh_free(ctx, &back);
        }
        srs_file_close(f);
    }
    unlink(path);
out:
    free(path);
    free(m.pos);
    free(m.tri);
}

static int load_data(const char *name, srs_flatmesh *m)
{
    char p[512];
    return test_data_path(p, sizeof p, name) ? tu_parse_file(ctx, p, m) : -1;
}

static void test_data_octa6_shuffled(void)
{
    srs_flatmesh m;
    if (load_data("bunny-octa6.off", &m)) SKIP("../shared/data/bunny-octa6.off not available");
    check_roundtrip(&m, 11, 6, 0);
    check_roundtrip(&m, 12, 6, 3);
    srs_flatmesh_free(ctx, &m);
}

static void test_data_disk3_shuffled(void)
{
    srs_flatmesh m;
    if (load_data("bunny-disk3.obj", &m)) SKIP("../shared/data/bunny-disk3.obj not available");
    check_roundtrip(&m, 21, 3, 0);
    srs_flatmesh_free(ctx, &m);
}

/* The finest level of a generated mesh, as a flat mesh (canonical export). */
static int generated_flat(const char *base, unsigned levels, srs_flatmesh *out)
{
    srs_gen_params p;
    tu_gen_params(&p, base, levels);
    srs_file *f = tu_gen_file(ctx, &p, NULL);
    int rc = f ? export_parse(f, levels, 0, SRS_FMT_PLY, 1, out) : SRS_E_IO;
    srs_file_close(f);
    return rc;
}

static void test_generated_bases_shuffled(void)
{
    static const struct { const char *base; unsigned levels; } cases[] = {
        {"tetrahedron", 3}, {"octahedron", 3}, {"icosahedron", 2}, {"torus", 3},
        {"disk", 3}, {"bipyramid:12", 2}, {"bipyramid:3", 2},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        srs_flatmesh m;
        int rc = generated_flat(cases[i].base, cases[i].levels, &m);
        CHECK_MSG(rc == SRS_OK, "%s: %s", cases[i].base, srs_ctx_message(ctx));
        if (rc) continue;
        check_roundtrip(&m, 100 + i, cases[i].levels, (int)(i % 2) * 3);
        srs_flatmesh_free(ctx, &m);
    }
}

/* Stored float32 positions are the float conversion of the input. */
static void test_f32_positions(void)
{
    srs_flatmesh m;
    CHECK(generated_flat("icosahedron", 3, &m) == SRS_OK);
    srs_import_opts o = {0, 4, 0, 0, 1};
    char *path = NULL;
    CHECK(import_to_file(&m, &o, &path, NULL) == SRS_OK);
    srs_file *f = NULL;
    if (path && srs_file_open_path(ctx, path, &f) == SRS_OK) {
        srs_flatmesh back;
        CHECK(export_parse(f, 3, 1, SRS_FMT_OFF, 0, &back) == SRS_OK);
        int bad = 0;
        for (uint64_t i = 0; i < 3 * m.nv; i++) bad += back.pos[i] != (double)(float)m.pos[i];
        /* level-0 positions are kept in float64 (the base mesh section) */
        CHECK(bad == 0 || bad <= 3 * 12);
        srs_flatmesh_free(ctx, &back);
        srs_file_close(f);
    }
    if (path) unlink(path);
    free(path);
    srs_flatmesh_free(ctx, &m);
}

/* --levels keeps only the N finest levels: the base becomes a finer mesh. */
static void test_max_levels(void)
{
    srs_flatmesh m;
    CHECK(generated_flat("octahedron", 4, &m) == SRS_OK);
    srs_import_opts o = {2, 8, 0, 0, 1};
    char *path = NULL;
    srs_import_report rep;
    CHECK(import_to_file(&m, &o, &path, &rep) == SRS_OK);
    CHECK(rep.levels == 2);
    CHECK(rep.nv0 == 6 + 12 * 3 + 8 * 3); /* octahedron M^2: 66 vertices */
    CHECK(rep.nf0 == 8 * 16);
    if (path) unlink(path);
    free(path);
    srs_flatmesh_free(ctx, &m);
}

static void test_rejects_flat_and_nonmanifold(void)
{
    /* the octahedron itself has no level */
    double pos[6 * 3] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    uint32_t tri[8 * 3] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    srs_flatmesh m = {6, 8, pos, tri, 0};
    srs_import_opts o = {0, 8, 0, 0, 1};
    tu_membuf b = {0};
    CHECK(srs_import_flatmesh(ctx, &m, &o, tu_membuf_sink(&b), NULL) == SRS_E_NOT_SEMIREGULAR);
    CHECK(strstr(srs_ctx_message(ctx), "subdivision") != NULL);
    CHECK(b.len == 0);
    /* three faces on one edge */
    uint32_t nm[3 * 3] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    srs_flatmesh m2 = {5, 3, pos, nm, 0};
    CHECK(srs_import_flatmesh(ctx, &m2, &o, tu_membuf_sink(&b), NULL) == SRS_E_TOPOLOGY);
    CHECK(b.len == 0);
    tu_membuf_free(&b);
}

/* A failed recovery says what to do next, in whole sentences. */
static void test_messages_say_what_to_do(void)
{
    double pos[6 * 3] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    uint32_t tri[8 * 3] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    srs_flatmesh m = {6, 8, pos, tri, 0};
    srs_import_opts o = {0, 8, 0, 0, 1};
    tu_membuf b = {0};
    CHECK(srs_import_flatmesh(ctx, &m, &o, tu_membuf_sink(&b), NULL) == SRS_E_NOT_SEMIREGULAR);
    const char *msg = srs_ctx_message(ctx);
    CHECK_MSG(strstr(msg, "the mesh has no subdivision connectivity: remesh it with `srstream remesh`, "
                          "or use it as a base with `srstream gen --base FILE` (level 1 from the finest: ") &&
                  msg[strlen(msg) - 1] == ')',
              "%s", msg);

    /* a triangle soup: every face with its own three vertices */
    srs_flatmesh g;
    CHECK(generated_flat("octahedron", 2, &g) == SRS_OK);
    srs_flatmesh soup = {3 * g.nf, g.nf, malloc(g.nf * 9 * sizeof(double)), malloc(g.nf * 3 * sizeof(uint32_t)), 0};
    for (uint64_t i = 0; i < 3 * g.nf; i++) {
        memcpy(soup.pos + 3 * i, g.pos + 3 * (size_t)g.tri[i], 3 * sizeof(double));
        soup.tri[i] = (uint32_t)i;
    }
    int rc = srs_import_flatmesh(ctx, &soup, &o, tu_membuf_sink(&b), NULL);
    msg = srs_ctx_message(ctx);
    CHECK_MSG(rc != SRS_OK && strstr(msg, "the mesh is an unwelded triangle soup (each of its 128 faces has its own 3 "
                                          "vertices): weld duplicate vertices first ("),
              "%d %s", rc, msg);
    /* partly welded: many vertices where another one is (the soup's
     * vertices, with the faces of the first half welded back) */
    for (uint64_t i = 0; i < 3 * g.nf / 2; i++) soup.tri[i] = g.tri[i];
    soup.nv = 3 * g.nf;
    rc = srs_import_flatmesh(ctx, &soup, &o, tu_membuf_sink(&b), NULL);
    msg = srs_ctx_message(ctx);
    CHECK_MSG(rc != SRS_OK && strstr(msg, "vertices lie at the position of another vertex (an unwelded mesh): weld "
                                          "duplicate vertices first ("),
              "%d %s", rc, msg);
    free(soup.pos);
    free(soup.tri);

    /* OBJ input: vertices numbered from 1, as in the file */
    uint32_t nm[3 * 3] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    srs_flatmesh m2 = {5, 3, pos, nm, 0};
    CHECK(srs_import_flatmesh(ctx, &m2, &o, tu_membuf_sink(&b), NULL) == SRS_E_TOPOLOGY);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "edge (0, 1) is used by 3 faces"), "%s", srs_ctx_message(ctx));
    CHECK(srs_import_flatmesh_as(ctx, &m2, SRS_FMT_OBJ, &o, tu_membuf_sink(&b), NULL) == SRS_E_TOPOLOGY);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "edge (1, 2) is used by 3 faces"), "%s", srs_ctx_message(ctx));
    const char *obj = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n"
                      "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
    srs_flatmesh om;
    CHECK(srs_mesh_parse(ctx, obj, strlen(obj), SRS_FMT_OBJ, &om) == SRS_OK);
    char w0[600], w1[600];
    CHECK(srs_import_flatmesh_as(ctx, &om, SRS_FMT_OFF, &o, tu_membuf_sink(&b), NULL) == SRS_E_NOT_SEMIREGULAR);
    snprintf(w0, sizeof w0, "%s", srs_ctx_message(ctx));
    CHECK(srs_import_flatmesh_as(ctx, &om, SRS_FMT_OBJ, &o, tu_membuf_sink(&b), NULL) == SRS_E_NOT_SEMIREGULAR);
    snprintf(w1, sizeof w1, "%s", srs_ctx_message(ctx));
    CHECK_MSG(strstr(w0, "vertex 0") && !strstr(w1, "vertex 0") && strcmp(w0, w1), "%s | %s", w0, w1);
    srs_flatmesh_free(ctx, &om);
    CHECK(b.len == 0);

    /* the report says why the recovery stopped where it did */
    srs_import_report rep;
    memset(&rep, 0, sizeof rep);
    CHECK(srs_import_flatmesh(ctx, &g, &o, tu_membuf_sink(&b), &rep) == SRS_OK && rep.levels == 2);
    CHECK_MSG(strstr(rep.why, "level 3 from the finest: "), "%s", rep.why);
    o.max_levels = 1;
    CHECK(srs_import_flatmesh(ctx, &g, &o, tu_membuf_sink(&b), &rep) == SRS_OK && rep.levels == 1);
    CHECK_MSG(strstr(rep.why, "kept the 1 finest levels"), "%s", rep.why);
    srs_flatmesh_free(ctx, &g);
    tu_membuf_free(&b);
}

int main(void)
{
    ctx = srs_ctx_create(NULL);
    RUN(test_messages_say_what_to_do);
    RUN(test_data_octa6_shuffled);
    RUN(test_data_disk3_shuffled);
    RUN(test_generated_bases_shuffled);
    RUN(test_f32_positions);
    RUN(test_max_levels);
    RUN(test_rejects_flat_and_nonmanifold);
    srs_ctx_free(ctx);
    return test_summary();
}
