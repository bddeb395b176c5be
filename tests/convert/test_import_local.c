/* test_import_local.c -- an input renumbered for locality (locality.h) and
 * imported with decisions by input numbers (srs_import_local) gives the
 * .srm that the input gives in memory, byte for byte: generated meshes with
 * and without irregular vertices (a torus needs seeds), with a boundary,
 * the shared meshes, each as given and shuffled (vertex order, face order
 * and each face's first corner), at every depth and with every store of the
 * renumbering in a file. */
#include "convert/export.h"
#include "convert/import.h"
#include "testutil.h"
#include "util.h"

static srs_ctx *ctx;

static int import_bytes(const srs_flatmesh *m, const srs_local_mesh *lm, srs_mesh_format fmt,
                        unsigned max_levels, tu_membuf *b, srs_import_report *rep)
{
    srs_import_opts o = {.max_levels = max_levels, .scalar = 8, .zstd_level = 0, .faces_per_block = 0,
                         .keep_orig_index = 1};
    memset(b, 0, sizeof *b);
    return lm ? srs_import_local(ctx, lm, fmt, &o, tu_membuf_sink(b), rep)
              : srs_import_flatmesh_as(ctx, m, fmt, &o, tu_membuf_sink(b), rep);
}

/* The mesh with vertices and faces permuted and every face rotated. */
static void shuffled(const srs_flatmesh *in, uint64_t seed, srs_flatmesh *out)
{
    uint32_t *p = malloc(in->nv * sizeof *p), *q = malloc(in->nf * sizeof *q);
    for (uint32_t i = 0; i < in->nv; i++) p[i] = i;
    for (uint32_t i = 0; i < in->nf; i++) q[i] = i;
    for (uint64_t i = in->nv; i > 1; i--) {
        uint64_t j = tu_rand(&seed) % i;
        uint32_t t = p[i - 1];
        p[i - 1] = p[j];
        p[j] = t;
    }
    for (uint64_t i = in->nf; i > 1; i--) {
        uint64_t j = tu_rand(&seed) % i;
        uint32_t t = q[i - 1];
        q[i - 1] = q[j];
        q[j] = t;
    }
    *out = (srs_flatmesh){.nv = in->nv, .nf = in->nf, .pos = malloc(in->nv * 24),
                          .tri = malloc(in->nf * 12), .dropped = 0};
    for (uint64_t i = 0; i < in->nv; i++) memcpy(out->pos + 3 * p[i], in->pos + 3 * i, 24);
    for (uint64_t f = 0; f < in->nf; f++) {
        unsigned r = (unsigned)(tu_rand(&seed) % 3);
        for (unsigned c = 0; c < 3; c++) out->tri[3 * q[f] + c] = p[in->tri[3 * f + (c + r) % 3]];
    }
    free(p);
    free(q);
}

/* Both imports of m: the same code, and on success the same bytes. */
static void check_same(const char *name, const srs_flatmesh *m, srs_mesh_format fmt, unsigned max_levels,
                       int spill, int *seeded)
{
    tu_membuf a, b;
    srs_import_report ra, rb;
    int rca = import_bytes(m, NULL, fmt, max_levels, &a, &ra);
    srs_store_pool pool;
    srs_store_pool_init(&pool, spill ? 0 : (uint64_t)1 << 30);
    pool.force_file = spill;
    srs_local_mesh lm;
    CHECK(srs_mesh_localize(ctx, &pool, 0, m, &lm) == SRS_OK);
    int rcb = import_bytes(NULL, &lm, fmt, max_levels, &b, &rb);
    CHECK_MSG(rca == rcb, "%s: codes %d and %d (%s)", name, rca, rcb, srs_ctx_message(ctx));
    if (!rca && !rcb) {
        CHECK_MSG(a.len == b.len && !memcmp(a.data, b.data, a.len), "%s levels %u spill %d: .srm differ "
                  "(%zu and %zu bytes; choice '%s' / '%s')", name, max_levels, spill, a.len, b.len,
                  ra.choice, rb.choice);
        CHECK(ra.levels == rb.levels && ra.nv0 == rb.nv0 && !strcmp(ra.choice, rb.choice));
        if (ra.choice[0]) *seeded = 1;
    }
    tu_membuf_free(&a);
    tu_membuf_free(&b);
    srs_local_mesh_free(ctx, &lm);
}

static void check_mesh(const char *name, const srs_flatmesh *m, srs_mesh_format fmt, int *seeded)
{
    check_same(name, m, fmt, 0, 0, seeded);
    for (uint64_t seed = 1; seed <= 2; seed++) {
        srs_flatmesh s;
        shuffled(m, seed * 7919, &s);
        check_same(name, &s, fmt, 0, (int)seed - 1, seeded);
        check_same(name, &s, fmt, 1, 0, seeded);
        srs_flatmesh_free(ctx, &s);
    }
}

static void test_generated(void)
{
    static const struct {
        const char *base;
        unsigned levels;
    } g[] = {{"octahedron", 4}, {"icosahedron", 3}, {"torus", 3}, {"disk", 3}, {"tetrahedron", 5}};
    int seeded = 0;
    for (size_t i = 0; i < sizeof g / sizeof g[0]; i++) {
        srs_gen_params p;
        tu_gen_displaced(&p, g[i].base, g[i].levels, 0, 3 + i);
        srs_file *f = tu_gen_file(ctx, &p, NULL);
        CHECK(f != NULL);
        if (!f) continue;
        srs_flatmesh m;
        CHECK(srs_file_flatmesh(ctx, f, g[i].levels, &m) == SRS_OK);
        check_mesh(g[i].base, &m, SRS_FMT_PLY, &seeded);
        srs_flatmesh_free(ctx, &m);
        srs_file_close(f);
    }
    CHECK_MSG(seeded, "no mesh needed a seed: the torus should");
}

static void test_shared(void)
{
    static const char *names[] = {"bunny-disk3.obj", "bunny-octa6.off", "torusknot4.off"};
    char path[512];
    if (!test_data_path(path, sizeof path, names[0])) SKIP("../shared/data not found");
    int seeded = 0;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        srs_flatmesh m;
        test_data_path(path, sizeof path, names[i]);
        CHECK_MSG(tu_parse_file(ctx, path, &m) == SRS_OK, "%s", path);
        check_mesh(names[i], &m, srs_mesh_format_from_name(names[i]), &seeded);
        srs_flatmesh_free(ctx, &m);
    }
}

int main(void)
{
    ctx = srs_ctx_create(NULL);
    RUN(test_generated);
    RUN(test_shared);
    srs_ctx_free(ctx);
    return test_summary();
}
