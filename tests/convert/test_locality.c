/* test_locality.c -- the locality renumbering (locality.h) is the same mesh
 * in Morton vertex order and lowest-corner face order, with the input
 * numbers kept beside the new ones, and gives the same arrays in memory,
 * through many spilled runs and with every store in a file, by the
 * sort-join and by the sliced vertex map. */
#include "convert/locality.h"
#include "testutil.h"
#include "util.h"

#include <math.h>

static srs_ctx *ctx;

/* nv random points (with repeats, so Morton ties occur) and nf random
 * triangles of distinct corners. */
static void random_mesh(uint64_t nv, uint64_t nf, uint64_t seed, srs_flatmesh *m)
{
    m->nv = nv;
    m->nf = nf;
    m->pos = malloc(nv * 3 * sizeof *m->pos);
    m->tri = malloc(nf * 3 * sizeof *m->tri);
    m->dropped = 0;
    for (uint64_t i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++)
            m->pos[3 * i + k] = i % 7 == 3 ? m->pos[3 * (i - 1) + k]
                                            : (double)(tu_rand(&seed) % 100000) / 997.0 - k;
    for (uint64_t f = 0; f < nf; f++) {
        uint32_t a = (uint32_t)(tu_rand(&seed) % nv), b, c;
        do b = (uint32_t)(tu_rand(&seed) % nv); while (b == a);
        do c = (uint32_t)(tu_rand(&seed) % nv); while (c == a || c == b);
        m->tri[3 * f] = a;
        m->tri[3 * f + 1] = b;
        m->tri[3 * f + 2] = c;
    }
}

static uint64_t key_of(const double *p, const double lo[3], double scale)
{
    uint32_t q[3];
    for (int k = 0; k < 3; k++) {
        double v = (p[k] - lo[k]) * scale;
        q[k] = !(v > 0) ? 0 : v >= 2097151.0 ? 2097151u : (uint32_t)v;
    }
    return srs_morton3(q[0], q[1], q[2]);
}

/* The properties of locality.h, checked against the input. */
static void check_local(const srs_flatmesh *in, const srs_local_mesh *lm)
{
    const uint32_t *vin = lm->vin.data, *fin = lm->fin.data, *tri = lm->m.tri;
    const double *pos = lm->m.pos;
    CHECK(lm->m.nv == in->nv && lm->m.nf == in->nf);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, ext = 0;
    for (uint64_t i = 0; i < in->nv; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], in->pos[3 * i + k]);
            hi[k] = fmax(hi[k], in->pos[3 * i + k]);
        }
    for (int k = 0; k < 3; k++) ext = fmax(ext, hi[k] - lo[k]);
    double scale = ext > 0 ? 2097152.0 / ext : 0;
    uint8_t *seen = calloc(in->nv > in->nf ? in->nv : in->nf, 1);
    uint64_t bad_perm = 0, bad_pos = 0, bad_order = 0, bad_face = 0;
    for (uint64_t n = 0; n < in->nv; n++) {
        if (vin[n] >= in->nv || seen[vin[n]]++) { bad_perm++; continue; }
        if (memcmp(pos + 3 * n, in->pos + 3 * (size_t)vin[n], 24)) bad_pos++;
        if (n) {
            uint64_t a = key_of(pos + 3 * (n - 1), lo, scale), b = key_of(pos + 3 * n, lo, scale);
            if (a > b || (a == b && vin[n - 1] > vin[n])) bad_order++;
        }
    }
    memset(seen, 0, in->nf);
    uint32_t prev_lo = 0;
    for (uint64_t g = 0; g < in->nf; g++) {
        if (fin[g] >= in->nf || seen[fin[g]]++) { bad_perm++; continue; }
        const uint32_t *t = tri + 3 * g, *o = in->tri + 3 * (size_t)fin[g];
        for (int c = 0; c < 3; c++) bad_face += t[c] >= in->nv || vin[t[c]] != o[c];
        uint32_t l = t[0] < t[1] ? t[0] : t[1];
        if (t[2] < l) l = t[2];
        if (g && (l < prev_lo || (l == prev_lo && fin[g - 1] > fin[g]))) bad_order++;
        prev_lo = l;
    }
    CHECK_MSG(!bad_perm && !bad_pos && !bad_order && !bad_face,
              "%llu not permutations, %llu positions, %llu out of order, %llu faces",
              (unsigned long long)bad_perm, (unsigned long long)bad_pos,
              (unsigned long long)bad_order, (unsigned long long)bad_face);
    free(seen);
}

static void test_morton(void)
{
    CHECK(srs_morton3(1, 0, 0) == 1 && srs_morton3(0, 1, 0) == 2 && srs_morton3(0, 0, 1) == 4);
    CHECK(srs_morton3(2, 0, 0) == 8 && srs_morton3(3, 3, 3) == 63);
    CHECK(srs_morton3(0x1fffff, 0x1fffff, 0x1fffff) == (UINT64_MAX >> 1));
    CHECK(srs_morton3(0x3fffff, 0, 0) == srs_morton3(0x1fffff, 0, 0)); /* 21 bits only */
}

/* In memory, through many runs with every store in a file, and on a tiny
 * mesh: the properties hold and the arrays are the same bytes. */
static void test_localize(void)
{
    srs_flatmesh in;
    random_mesh(50000, 100000, 7, &in);
    srs_local_mesh ref, lm;
    srs_store_pool big, small;
    srs_store_pool_init(&big, (uint64_t)1 << 30);
    CHECK(srs_mesh_localize(ctx, &big, (size_t)64 << 20, &in, &ref) == SRS_OK);
    check_local(&in, &ref);
    CHECK(!srs_store_is_file(&ref.pos));
    srs_store_pool_init(&small, 0);
    small.force_file = 1;
    CHECK(srs_mesh_localize(ctx, &small, 0, &in, &lm) == SRS_OK);
    CHECK(srs_store_is_file(&lm.pos) && srs_store_is_file(&lm.tri));
    CHECK(lm.m.pos && !memcmp(lm.m.pos, ref.m.pos, in.nv * 24) && !memcmp(lm.m.tri, ref.m.tri, in.nf * 12));
    CHECK(lm.vin.data && !memcmp(lm.vin.data, ref.vin.data, in.nv * 4));
    CHECK(lm.fin.data && !memcmp(lm.fin.data, ref.fin.data, in.nf * 4));
    srs_local_mesh_free(ctx, &lm);
    /* the sort-free join in 3 slices of the vertex map, stores in files */
    CHECK(srs_mesh_localize(ctx, &small, 33334, &in, &lm) == SRS_OK);
    CHECK(lm.m.pos && !memcmp(lm.m.pos, ref.m.pos, in.nv * 24) && !memcmp(lm.m.tri, ref.m.tri, in.nf * 12));
    CHECK(lm.vin.data && !memcmp(lm.vin.data, ref.vin.data, in.nv * 4));
    CHECK(lm.fin.data && !memcmp(lm.fin.data, ref.fin.data, in.nf * 4));
    srs_local_mesh_free(ctx, &lm);
    srs_local_mesh_free(ctx, &ref);
    CHECK(big.ram_bytes == 0 && small.file_bytes == 0);
    srs_flatmesh_free(ctx, &in);

    random_mesh(3, 1, 9, &in);
    CHECK(srs_mesh_localize(ctx, &big, 0, &in, &lm) == SRS_OK);
    check_local(&in, &lm);
    srs_local_mesh_free(ctx, &lm);
    srs_local_mesh_free(ctx, &lm); /* a freed one is empty */
    srs_flatmesh_free(ctx, &in);
}

/* A shuffled semi-regular mesh ends up nearly sequential: the mean index
 * distance between a face's corners falls by orders of magnitude. */
static void test_locality_gained(void)
{
    srs_flatmesh in;
    random_mesh(20000, 1, 3, &in);
    free(in.tri);
    /* a 141 x 141 grid of quads, vertices numbered at random */
    enum { W = 141 };
    uint32_t *perm = malloc(W * W * sizeof *perm);
    uint64_t st = 11;
    for (uint32_t i = 0; i < W * W; i++) perm[i] = i;
    for (uint32_t i = W * W; i > 1; i--) {
        uint32_t j = (uint32_t)(tu_rand(&st) % i), t = perm[i - 1];
        perm[i - 1] = perm[j];
        perm[j] = t;
    }
    in.nv = W * W;
    for (uint32_t y = 0; y < W; y++)
        for (uint32_t x = 0; x < W; x++) {
            double *p = in.pos + 3 * (size_t)perm[y * W + x];
            p[0] = x, p[1] = y, p[2] = 0.25 * sin(x * 0.1);
        }
    in.nf = 2 * (W - 1) * (W - 1);
    in.tri = malloc(in.nf * 3 * sizeof *in.tri);
    uint64_t f = 0;
    for (uint32_t y = 0; y + 1 < W; y++)
        for (uint32_t x = 0; x + 1 < W; x++) {
            uint32_t a = perm[y * W + x], b = perm[y * W + x + 1], c = perm[(y + 1) * W + x],
                     d = perm[(y + 1) * W + x + 1];
            uint32_t t[6] = {a, b, d, a, d, c};
            memcpy(in.tri + 3 * f, t, sizeof t);
            f += 2;
        }
    srs_store_pool pool;
    srs_store_pool_init(&pool, (uint64_t)1 << 30);
    srs_local_mesh lm;
    CHECK(srs_mesh_localize(ctx, &pool, 0, &in, &lm) == SRS_OK);
    check_local(&in, &lm);
    double before = 0, after = 0;
    for (uint64_t g = 0; g < in.nf; g++)
        for (int c = 0; c < 3; c++) {
            before += fabs((double)in.tri[3 * g + c] - in.tri[3 * g + (c + 1) % 3]);
            after += fabs((double)lm.m.tri[3 * g + c] - lm.m.tri[3 * g + (c + 1) % 3]);
        }
    CHECK_MSG(after * 50 < before, "mean corner distance %.1f -> %.1f", before / (3.0 * in.nf),
              after / (3.0 * in.nf));
    srs_local_mesh_free(ctx, &lm);
    free(perm);
    srs_flatmesh_free(ctx, &in);
}

int main(void)
{
    ctx = srs_ctx_create(NULL);
    RUN(test_morton);
    RUN(test_localize);
    RUN(test_locality_gained);
    srs_ctx_free(ctx);
    return test_summary();
}
