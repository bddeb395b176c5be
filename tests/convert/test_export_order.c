/* test_export_order.c -- the original and shuffled export orders within the
 * memory budget: the bucketed reordering (reorder.h) emits any permutation
 * in rank order whatever the bucket size and wherever its stores live; the
 * shuffled order is a bijection fixed by its seed; the original order gives
 * the same bytes at a budget of 1 KiB with every store in a file as at the
 * default budget, at the finest level and below it. */
#include "convert/export.h"
#include "convert/import.h"
#include "convert/reorder.h"
#include "convert/gen.h"
#include "core/testing.h"
#include "testutil.h"
#include "util.h"

static srs_ctx *ctx;

typedef struct {
    uint32_t *got;
    uint64_t n;
    uint64_t calls;
} collect;

static int collect_emit(void *opaque, const void *records, uint64_t n)
{
    collect *c = opaque;
    memcpy(c->got + 3 * c->n, records, n * 3 * sizeof *c->got);
    c->n += n;
    c->calls++;
    return SRS_OK;
}

/* Records (3 words: rank, ~rank, rank*7) put in a shuffled order come out
 * sorted by rank, for one bucket, many, one record per bucket, and spilled. */
static void test_reorder(void)
{
    enum { N = 1000 };
    uint64_t rank[N], st = 5;
    uint32_t rec[3 * N], got[3 * N];
    for (uint64_t i = 0; i < N; i++) rank[i] = i;
    for (uint64_t i = N; i > 1; i--) {
        uint64_t j = tu_rand(&st) % i, t = rank[i - 1];
        rank[i - 1] = rank[j];
        rank[j] = t;
    }
    for (uint64_t i = 0; i < N; i++) {
        rec[3 * i] = (uint32_t)rank[i];
        rec[3 * i + 1] = ~(uint32_t)rank[i];
        rec[3 * i + 2] = (uint32_t)rank[i] * 7;
    }
    const uint64_t gathers[] = {1, 12, 12 * 7, 12 * 999, 12 * N, 1 << 20};
    for (int spill = 0; spill < 2; spill++)
        for (size_t g = 0; g < sizeof gathers / sizeof gathers[0]; g++) {
            srs_store_pool pool;
            srs_store_pool_init(&pool, 1 << 20);
            pool.force_file = spill;
            srs_reorder r;
            int rc = srs_reorder_begin(ctx, &pool, N, 12, gathers[g], "test", &r);
            /* put in uneven pieces */
            for (uint64_t at = 0, k = 1; !rc && at < N; at += k, k = k * 3 % 97 + 1) {
                if (k > N - at) k = N - at;
                rc = srs_reorder_put(&r, rank + at, rec + 3 * at, k);
            }
            collect c = {got, 0, 0};
            if (!rc) rc = srs_reorder_finish(&r, collect_emit, &c);
            CHECK_MSG(rc == SRS_OK, "gather %llu spill %d: %s", (unsigned long long)gathers[g], spill,
                      srs_ctx_message(ctx));
            int sorted = c.n == N;
            for (uint64_t i = 0; sorted && i < N; i++)
                sorted = got[3 * i] == i && got[3 * i + 1] == ~(uint32_t)i && got[3 * i + 2] == (uint32_t)i * 7;
            CHECK_MSG(sorted, "gather %llu spill %d: records not in rank order", (unsigned long long)gathers[g], spill);
            uint64_t want = (N + (gathers[g] / 12 ? gathers[g] / 12 : 1) - 1) / (gathers[g] / 12 ? gathers[g] / 12 : 1);
            if (want == 0 || gathers[g] >= 12 * N) want = 1;
            CHECK_MSG(c.calls == want, "gather %llu: %llu buckets, want %llu", (unsigned long long)gathers[g],
                      (unsigned long long)c.calls, (unsigned long long)want);
            CHECK(spill == 0 || c.calls == 1 || pool.spills > 0);
            srs_reorder_free(&r);
            CHECK(pool.ram_bytes == 0 && pool.file_bytes == 0);
        }
    /* a repeated rank overflows its bucket; a rank past n is refused */
    srs_store_pool pool;
    srs_store_pool_init(&pool, 1 << 20);
    srs_reorder r;
    uint64_t dup[3] = {1, 1, 0}, far = N;
    CHECK(srs_reorder_begin(ctx, &pool, 3, 12, 24, "test", &r) == SRS_OK);
    CHECK(srs_reorder_put(&r, dup, rec, 3) == SRS_E_GENERIC);
    srs_reorder_free(&r);
    CHECK(srs_reorder_begin(ctx, &pool, 3, 12, 24, "test", &r) == SRS_OK);
    CHECK(srs_reorder_put(&r, &far, rec, 1) == SRS_E_GENERIC);
    CHECK(srs_reorder_finish(&r, collect_emit, &(collect){got, 0, 0}) == SRS_E_GENERIC); /* 0 of 3 put */
    srs_reorder_free(&r);
}

/* Export of f at a budget (0: the default), every store in a file if spill. */
static int export_bytes(srs_file *f, const srs_export_opts *eo, uint64_t budget, int spill, tu_membuf *out)
{
    srs_limits keep = srs_ctx_limits(ctx), l = keep;
    if (budget) l.mem_budget = budget;
    srs_ctx_set_limits(ctx, &l);
    srs_testing_set_force_spill(ctx, spill);
    memset(out, 0, sizeof *out);
    int rc = srs_export_mesh(ctx, f, eo, tu_membuf_sink(out));
    srs_ctx_set_limits(ctx, &keep);
    srs_testing_set_force_spill(ctx, 0);
    return rc;
}

static int parse(const tu_membuf *b, srs_mesh_format fmt, srs_flatmesh *m)
{
    return srs_mesh_parse(ctx, b->data, b->len, fmt, m);
}

/* The canonical vertex of each vertex of m, found by position (the
 * generated meshes have distinct positions); NULL if one is missing. */
static uint32_t *match_vertices(const srs_flatmesh *canon, const srs_flatmesh *m)
{
    uint32_t *map = malloc((m->nv ? m->nv : 1) * sizeof *map);
    uint8_t *used = calloc(canon->nv + 1, 1);
    int ok = map && used && m->nv == canon->nv;
    for (uint64_t i = 0; ok && i < m->nv; i++) {
        uint64_t c = 0;
        while (c < canon->nv && memcmp(canon->pos + 3 * c, m->pos + 3 * i, 24)) c++;
        ok = c < canon->nv && !used[c];
        if (ok) {
            used[c] = 1;
            map[i] = (uint32_t)c;
        }
    }
    free(used);
    if (!ok) free(map);
    return ok ? map : NULL;
}

/* Every face of m, renumbered by map, is a face of canon with its rotation
 * (faces as unordered sets of rotations: canon's faces are matched one to
 * one). */
static int same_faces(const srs_flatmesh *canon, const srs_flatmesh *m, const uint32_t *map)
{
    if (m->nf != canon->nf) return 0;
    uint8_t *used = calloc(canon->nf + 1, 1);
    int ok = used != NULL;
    for (uint64_t f = 0; ok && f < m->nf; f++) {
        uint32_t t[3] = {map[m->tri[3 * f]], map[m->tri[3 * f + 1]], map[m->tri[3 * f + 2]]};
        uint64_t g = 0;
        for (; g < canon->nf; g++) {
            const uint32_t *c = canon->tri + 3 * g;
            if (used[g]) continue;
            if ((c[0] == t[0] && c[1] == t[1] && c[2] == t[2]) || (c[0] == t[1] && c[1] == t[2] && c[2] == t[0]) ||
                (c[0] == t[2] && c[1] == t[0] && c[2] == t[1]))
                break;
        }
        ok = g < canon->nf;
        if (ok) used[g] = 1;
    }
    free(used);
    return ok;
}

/* The shuffled order: the canonical mesh renumbered, faces and vertices
 * both moved; fixed by the seed; the same bytes at any budget. */
static void test_shuffled(void)
{
    srs_gen_params p;
    tu_gen_params(&p, "bipyramid:5", 3);
    srs_file *f = tu_gen_file(ctx, &p, NULL);
    CHECK(f != NULL);
    if (!f) return;
    srs_export_opts ec = {.level = 3, .format = SRS_FMT_OBJ};
    srs_export_opts es = {.level = 3, .format = SRS_FMT_OBJ, .shuffled = 1, .seed = 11};
    tu_membuf bc, b1, b2, b3;
    CHECK(export_bytes(f, &ec, 0, 0, &bc) == SRS_OK);
    CHECK(export_bytes(f, &es, 0, 0, &b1) == SRS_OK);
    CHECK(export_bytes(f, &es, 1024, 1, &b2) == SRS_OK);
    es.seed = 12;
    CHECK(export_bytes(f, &es, 0, 0, &b3) == SRS_OK);
    CHECK(b1.len == b2.len && !memcmp(b1.data, b2.data, b1.len));
    CHECK(b1.len != b3.len || memcmp(b1.data, b3.data, b1.len));
    srs_flatmesh mc, m1;
    CHECK(parse(&bc, SRS_FMT_OBJ, &mc) == SRS_OK && parse(&b1, SRS_FMT_OBJ, &m1) == SRS_OK);
    uint32_t *map = match_vertices(&mc, &m1);
    CHECK_MSG(map != NULL, "shuffled vertices are not the canonical ones");
    if (map) {
        uint64_t moved = 0, fmoved = 0;
        for (uint64_t i = 0; i < m1.nv; i++) moved += map[i] != i;
        for (uint64_t t = 0; t < m1.nf; t++) fmoved += memcmp(m1.tri + 3 * t, mc.tri + 3 * t, 12) != 0;
        CHECK_MSG(moved * 10 > m1.nv * 9, "only %llu of %llu vertices moved", (unsigned long long)moved,
                  (unsigned long long)m1.nv);
        CHECK_MSG(fmoved * 10 > m1.nf * 9, "only %llu of %llu faces moved", (unsigned long long)fmoved,
                  (unsigned long long)m1.nf);
        CHECK_MSG(same_faces(&mc, &m1, map), "shuffled faces are not the canonical ones");
    }
    free(map);
    srs_flatmesh_free(ctx, &mc);
    srs_flatmesh_free(ctx, &m1);
    /* both orders at once is an argument error */
    srs_export_opts both = {.level = 3, .format = SRS_FMT_OBJ, .shuffled = 1, .original_order = 1};
    tu_membuf bb;
    CHECK(export_bytes(f, &both, 0, 0, &bb) == SRS_E_ARG && bb.len == 0);
    tu_membuf_free(&bb);
    tu_membuf_free(&bc);
    tu_membuf_free(&b1);
    tu_membuf_free(&b2);
    tu_membuf_free(&b3);
    srs_file_close(f);
}

/* The original order of an import of a shuffled export: the shuffled
 * positions back exactly, the same bytes spilled in buckets of a few
 * vertices as in RAM, for M^N and the coarser levels. */
static void test_original(void)
{
    srs_gen_params p;
    tu_gen_params(&p, "torus", 3);
    srs_file *g = tu_gen_file(ctx, &p, NULL);
    CHECK(g != NULL);
    if (!g) return;
    srs_export_opts es = {.level = 3, .format = SRS_FMT_PLY, .binary = 1, .ply_float64 = 1, .shuffled = 1,
                          .seed = 4};
    tu_membuf bs, srm = {0};
    srs_flatmesh ms;
    CHECK(export_bytes(g, &es, 0, 0, &bs) == SRS_OK);
    CHECK(parse(&bs, SRS_FMT_PLY, &ms) == SRS_OK);
    srs_import_opts io = {.scalar = 8, .keep_orig_index = 1};
    CHECK_MSG(srs_import_flatmesh(ctx, &ms, &io, tu_membuf_sink(&srm), NULL) == SRS_OK, "%s", srs_ctx_message(ctx));
    srs_file *f = tu_open_membuf(ctx, &srm);
    CHECK(f != NULL);
    for (unsigned j = 0; f && j <= 3; j++) {
        srs_export_opts eo = {.level = j, .format = SRS_FMT_PLY, .binary = 1, .ply_float64 = 1,
                              .original_order = 1};
        tu_membuf ram, spill;
        CHECK(export_bytes(f, &eo, 0, 0, &ram) == SRS_OK);
        CHECK_MSG(export_bytes(f, &eo, 1024, 1, &spill) == SRS_OK, "%s", srs_ctx_message(ctx));
        CHECK_MSG(ram.len == spill.len && !memcmp(ram.data, spill.data, ram.len), "level %u: spilled bytes differ", j);
        srs_flatmesh back;
        CHECK(parse(&ram, SRS_FMT_PLY, &back) == SRS_OK);
        if (j == 3) {
            CHECK(back.nv == ms.nv && !memcmp(back.pos, ms.pos, 24 * ms.nv));
        } else {
            /* the vertices of M^j keep their relative input order: a subsequence */
            uint64_t at = 0;
            for (uint64_t i = 0; i < ms.nv && at < back.nv; i++) at += !memcmp(ms.pos + 3 * i, back.pos + 3 * at, 24);
            CHECK_MSG(at == back.nv, "level %u: %llu of %llu vertices in input order", j, (unsigned long long)at,
                      (unsigned long long)back.nv);
        }
        srs_flatmesh_free(ctx, &back);
        tu_membuf_free(&ram);
        tu_membuf_free(&spill);
    }
    srs_file_close(f);
    srs_flatmesh_free(ctx, &ms);
    tu_membuf_free(&bs);
    tu_membuf_free(&srm);
    srs_file_close(g);
}

int main(void)
{
    ctx = srs_ctx_create(NULL);
    RUN(test_reorder);
    RUN(test_shuffled);
    RUN(test_original);
    srs_ctx_free(ctx);
    return test_summary();
}
