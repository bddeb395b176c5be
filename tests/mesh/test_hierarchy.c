/* test_hierarchy.c -- recovering subdivision connectivity from shuffled
 * flat meshes made by 1-to-4 midpoint subdivision of known bases. */
#include "mesh/hierarchy.h"
#include "io/meshio.h"
#include "testutil.h"
#include "util.h"
/* a shared header of static generators, of which this test uses some */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "topo_meshes.h"
#pragma GCC diagnostic pop

#include <stdint.h>

typedef struct {
    uint32_t nv, nf;
    double *pos;
    uint32_t *tri;
} tmesh;

static void tmesh_free(tmesh *m)
{
    free(m->pos);
    free(m->tri);
    memset(m, 0, sizeof *m);
}

/* SRS_TEST_VERBOSE=1 prints the notes of each recovery. */
static void show(const char *what, const srs_hierarchy *h)
{
    if (getenv("SRS_TEST_VERBOSE"))
        printf("  %s: levels %u, base %u/%u\n    why: %s\n    choice: %s\n", what, h->levels,
               h->nv0, h->nf0, h->why, h->choice);
}

/* srs_hierarchy_recover of a whole mesh (no level limit), shown on success. */
static int recover_shown(srs_ctx *ctx, const tmesh *fine, srs_hierarchy *h)
{
    int rc = srs_hierarchy_recover(ctx, fine->nv, fine->nf, fine->tri, 0, h);
    if (rc == SRS_OK) show(tu_cur_name, h);
    return rc;
}

static uint64_t rng_state = 20240601;
static uint64_t rnd(void) { return tu_rand(&rng_state); }
static double rnd_unit(void) { return (double)(rnd() >> 11) / 9007199254740992.0 * 2 - 1; }

static tmesh make_base(const uint32_t *fv, uint32_t nv, uint32_t nf)
{
    tmesh m = {nv, nf, malloc(3 * sizeof(double) * nv), malloc(3 * sizeof(uint32_t) * nf)};
    memcpy(m.tri, fv, 3 * sizeof(uint32_t) * nf);
    for (uint32_t i = 0; i < 3 * nv; i++) m.pos[i] = rnd_unit();
    return m;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* 1-to-4 midpoint subdivision; new vertices follow the old ones. */
static tmesh subdivide(const tmesh *c)
{
    uint32_t nh = 3 * c->nf;
    uint64_t *key = malloc(sizeof *key * nh);
    for (uint32_t h = 0; h < nh; h++) {
        uint32_t a = c->tri[h], b = c->tri[h % 3 == 2 ? h - 2 : h + 1];
        uint64_t lo = a < b ? a : b, hi = a < b ? b : a;
        key[h] = lo << 32 | hi;
    }
    uint64_t *ek = malloc(sizeof *ek * nh);
    memcpy(ek, key, sizeof *ek * nh);
    qsort(ek, nh, sizeof *ek, cmp_u64);
    uint32_t ne = 0;
    for (uint32_t i = 0; i < nh; i++)
        if (!ne || ek[ne - 1] != ek[i]) ek[ne++] = ek[i];
    tmesh f = {c->nv + ne, 4 * c->nf, malloc(3 * sizeof(double) * (c->nv + ne)),
               malloc(12 * sizeof(uint32_t) * c->nf)};
    memcpy(f.pos, c->pos, 3 * sizeof(double) * c->nv);
    for (uint32_t e = 0; e < ne; e++) {
        uint32_t a = (uint32_t)(ek[e] >> 32), b = (uint32_t)ek[e];
        for (int k = 0; k < 3; k++)
            f.pos[3 * (c->nv + e) + k] = 0.5 * (c->pos[3 * a + k] + c->pos[3 * b + k]);
    }
    for (uint32_t t = 0; t < c->nf; t++) {
        uint32_t m[3];
        for (int k = 0; k < 3; k++) {
            uint64_t *p = bsearch(&key[3 * t + k], ek, ne, sizeof *ek, cmp_u64);
            m[k] = c->nv + (uint32_t)(p - ek);
        }
        const uint32_t *v = c->tri + 3 * t;
        uint32_t ch[12] = {v[0], m[0], m[2], m[0], v[1], m[1], m[2], m[1], v[2], m[0], m[1], m[2]};
        memcpy(f.tri + 12 * t, ch, sizeof ch);
    }
    free(key);
    free(ek);
    return f;
}

static tmesh subdivide_n(const tmesh *base, unsigned n)
{
    tmesh cur = {base->nv, base->nf, malloc(3 * sizeof(double) * base->nv),
                 malloc(3 * sizeof(uint32_t) * base->nf)};
    memcpy(cur.pos, base->pos, 3 * sizeof(double) * base->nv);
    memcpy(cur.tri, base->tri, 3 * sizeof(uint32_t) * base->nf);
    for (unsigned i = 0; i < n; i++) {
        tmesh next = subdivide(&cur);
        tmesh_free(&cur);
        cur = next;
    }
    return cur;
}

/* Shuffles vertices and faces and rotates each face's corners; perm[old] = new. */
static uint32_t *shuffle(tmesh *m)
{
    uint32_t *perm = malloc(sizeof *perm * m->nv);
    for (uint32_t i = 0; i < m->nv; i++) perm[i] = i;
    for (uint32_t i = m->nv; i > 1; i--) {
        uint32_t j = (uint32_t)(rnd() % i), t = perm[i - 1];
        perm[i - 1] = perm[j];
        perm[j] = t;
    }
    double *pos = malloc(3 * sizeof(double) * m->nv);
    for (uint32_t i = 0; i < m->nv; i++) memcpy(pos + 3 * perm[i], m->pos + 3 * i, 24);
    free(m->pos);
    m->pos = pos;
    for (uint32_t i = 0; i < 3 * m->nf; i++) m->tri[i] = perm[m->tri[i]];
    for (uint32_t i = m->nf; i > 1; i--) {
        uint32_t j = (uint32_t)(rnd() % i), t[3];
        memcpy(t, m->tri + 3 * (i - 1), sizeof t);
        memcpy(m->tri + 3 * (i - 1), m->tri + 3 * j, sizeof t);
        memcpy(m->tri + 3 * j, t, sizeof t);
    }
    for (uint32_t f = 0; f < m->nf; f++) {
        unsigned r = (unsigned)(rnd() % 3);
        uint32_t t[3];
        for (int k = 0; k < 3; k++) t[k] = m->tri[3 * f + (k + r) % 3];
        memcpy(m->tri + 3 * f, t, sizeof t);
    }
    return perm;
}

/* A face as a key independent of its starting corner. */
static void face_key(const uint32_t *t, uint32_t out[3])
{
    int k = t[0] < t[1] ? (t[0] < t[2] ? 0 : 2) : (t[1] < t[2] ? 1 : 2);
    for (int i = 0; i < 3; i++) out[i] = t[(k + i) % 3];
}

static int cmp_key3(const void *a, const void *b)
{
    const uint32_t *x = a, *y = b;
    for (int i = 0; i < 3; i++)
        if (x[i] != y[i]) return x[i] < y[i] ? -1 : 1;
    return 0;
}

/*
 * Subdivides the recovered base `levels` times through the recovered grid
 * points and checks that this gives exactly the input faces, orientation
 * included: every vertex has a distinct flat id and every grid triangle is
 * an input face. Returns 1 if so.
 */
static int regenerates_input(srs_ctx *ctx, const tmesh *in, const srs_hierarchy *h)
{
    srs_basemesh b;
    if (srs_basemesh_build(ctx, h->nv0, h->nf0, h->base_fv, NULL, &b)) return 0;
    unsigned L = h->levels;
    uint32_t n = 1u << L;
    int ok = srs_level_vertex_count(&b, L) == in->nv;
    uint32_t *vert = malloc(sizeof *vert * in->nv);
    for (uint32_t i = 0; i < in->nv; i++) vert[i] = UINT32_MAX;
    for (uint32_t v = 0; v < in->nv && ok; v++) {
        srs_gp p = h->vertex_gp[v];
        if (p.f >= h->nf0 || p.u + p.v + p.w != n) { ok = 0; break; }
        uint64_t id = srs_gp_id(&b, L, p);
        if (id >= in->nv || vert[id] != UINT32_MAX) { ok = 0; break; }
        vert[id] = v;
    }
    uint32_t *got = malloc(12 * (size_t)in->nf), *want = malloc(12 * (size_t)in->nf);
    uint32_t ng = 0;
    for (uint32_t f = 0; f < h->nf0 && ok; f++)
        for (uint32_t v = 0; v < n; v++)
            for (uint32_t w = 0; v + w < n; w++) {
                uint32_t u = n - 1 - v - w;
                srs_gp tri[2][3] = {{{f, u + 1, v, w}, {f, u, v + 1, w}, {f, u, v, w + 1}},
                                    {{f, u - 1, v + 1, w + 1}, {f, u, v, w + 1}, {f, u, v + 1, w}}};
                for (int d = 0; d < (u >= 1 ? 2 : 1) && ng < in->nf; d++) {
                    uint32_t t[3];
                    for (int k = 0; k < 3; k++) t[k] = vert[srs_gp_id(&b, L, tri[d][k])];
                    face_key(t, got + 3 * ng++);
                }
            }
    ok = ok && ng == in->nf;
    for (uint32_t f = 0; f < in->nf && ok; f++) face_key(in->tri + 3 * f, want + 3 * f);
    if (ok) {
        qsort(got, ng, 12, cmp_key3);
        qsort(want, in->nf, 12, cmp_key3);
        ok = memcmp(got, want, 12 * (size_t)in->nf) == 0;
    }
    free(got);
    free(want);
    free(vert);
    srs_basemesh_free(ctx, &b);
    return ok;
}

/* Largest |pos(v) - barycentric interpolation of the recovered base|. */
static double interp_error(const tmesh *in, const srs_hierarchy *h)
{
    double n = (double)(1u << h->levels), worst = 0;
    for (uint32_t v = 0; v < in->nv; v++) {
        srs_gp p = h->vertex_gp[v];
        const uint32_t *c = h->base_fv + 3 * p.f;
        double bw[3] = {p.u / n, p.v / n, p.w / n};
        for (int k = 0; k < 3; k++) {
            double x = 0;
            for (int i = 0; i < 3; i++) x += bw[i] * in->pos[3 * h->base_vertex[c[i]] + k];
            double e = fabs(x - in->pos[3 * v + k]);
            if (e > worst) worst = e;
        }
    }
    return worst;
}

/* Every recovered base face, in input numbers, is a rotation of an original
 * base face mapped through perm. */
static int base_faces_match(const tmesh *base, const uint32_t *perm, const srs_hierarchy *h)
{
    if (h->nf0 != base->nf) return 0;
    uint32_t *want = malloc(12 * (size_t)base->nf);
    for (uint32_t f = 0; f < base->nf; f++) {
        uint32_t t[3] = {perm[base->tri[3 * f]], perm[base->tri[3 * f + 1]],
                         perm[base->tri[3 * f + 2]]};
        face_key(t, want + 3 * f);
    }
    qsort(want, base->nf, 12, cmp_key3);
    int ok = 1;
    for (uint32_t f = 0; f < h->nf0 && ok; f++) {
        uint32_t t[3], k[3];
        for (int i = 0; i < 3; i++) t[i] = h->base_vertex[h->base_fv[3 * f + i]];
        face_key(t, k);
        ok = bsearch(k, want, base->nf, 12, cmp_key3) != NULL;
    }
    free(want);
    return ok;
}

/* Subdivides base N times, shuffles, recovers, checks everything. The
 * recovered base is the given one unless want_levels says it is deeper. */
static void check_deeper(const uint32_t *fv, uint32_t nv, uint32_t nf, unsigned N,
                         unsigned want_levels, uint32_t want_nv0, uint32_t want_nf0)
{
    int same_base = want_levels == N;
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh base = make_base(fv, nv, nf);
    tmesh fine = subdivide_n(&base, N);
    uint32_t *perm = shuffle(&fine);
    srs_hierarchy h;
    int rc = recover_shown(ctx, &fine, &h);
    CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
    if (rc == SRS_OK) {
        CHECK_MSG(h.levels == want_levels, "levels %u, want %u (why: %s)", h.levels,
                  want_levels, h.why);
        CHECK_MSG(h.nv0 == want_nv0 && h.nf0 == want_nf0, "base %u/%u", h.nv0, h.nf0);
        CHECK(h.why[0] != '\0');
        CHECK(regenerates_input(ctx, &fine, &h));
        CHECK_MSG(h.choice[0] == '\0', "%s", h.choice);
        if (same_base) {
            CHECK(base_faces_match(&base, perm, &h));
            CHECK_NEAR(interp_error(&fine, &h), 0, 1e-12);
        }
    }
    srs_hierarchy_free(ctx, &h);
    free(perm);
    tmesh_free(&fine);
    tmesh_free(&base);
    srs_ctx_free(ctx);
}

static void check_recovery(const uint32_t *fv, uint32_t nv, uint32_t nf, unsigned N)
{
    check_deeper(fv, nv, nf, N, N, nv, nf);
}

static uint32_t fvbuf[3 * TM_MAX_F];

static void test_tetrahedron(void)
{
    uint32_t nv, nf = tm_tetra(fvbuf, &nv);
    check_recovery(fvbuf, nv, nf, 5);
}

static void test_octahedron(void)
{
    uint32_t nv, nf = tm_octa(fvbuf, &nv);
    check_recovery(fvbuf, nv, nf, 5);
}

static void test_icosahedron(void)
{
    uint32_t nv, nf = tm_icosa(fvbuf, &nv);
    check_recovery(fvbuf, nv, nf, 4);
}

static void test_bipyramid_high_valence(void)
{
    uint32_t nv, nf;
    for (uint32_t K = 8; K <= 12; K += 4) {
        nf = tm_bipyramid(fvbuf, &nv, K);
        check_recovery(fvbuf, nv, nf, 4);
    }
}

static void test_open_disk(void)
{
    uint32_t nv, nf = tm_fan(fvbuf, &nv, 5);
    check_recovery(fvbuf, nv, nf, 5);
}

/* The K-fan plus a ring is itself the quadrisection of a K-fan: the deepest
 * hierarchy goes one level below the given base. */
static void test_base_that_is_a_quadrisection(void)
{
    uint32_t nv, nf = tm_disk2(fvbuf, &nv, 7);
    check_deeper(fvbuf, nv, nf, 3, 4, 8, 7);
}

static void test_two_components(void)
{
    uint32_t nv, nf = tm_two(fvbuf, &nv);
    check_recovery(fvbuf, nv, nf, 3);
}

/* All-regular meshes: every level needs a seed choice, which is reported. */
static void check_ambiguous(const uint32_t *fv, uint32_t nv, uint32_t nf, unsigned N)
{
    for (int trial = 0; trial < 4; trial++) {
        srs_ctx *ctx = srs_ctx_create(NULL);
        tmesh base = make_base(fv, nv, nf);
        tmesh fine = subdivide_n(&base, N);
        free(shuffle(&fine));
        srs_hierarchy h;
        int rc = recover_shown(ctx, &fine, &h);
        CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
        if (rc == SRS_OK) {
            CHECK_MSG(h.levels == N, "trial %d: levels %u, want %u (why: %s)", trial, h.levels,
                      N, h.why);
            CHECK(h.nv0 == nv && h.nf0 == nf);
            CHECK(regenerates_input(ctx, &fine, &h));
            CHECK_MSG(strstr(h.choice, "no irregular vertex") != NULL, "choice '%s'", h.choice);
        }
        srs_hierarchy_free(ctx, &h);
        tmesh_free(&fine);
        tmesh_free(&base);
        srs_ctx_free(ctx);
    }
}

static void test_torus_ambiguity(void)
{
    uint32_t nv, nf = tm_torus(fvbuf, &nv, 3, 3);
    check_ambiguous(fvbuf, nv, nf, 4);
}

static void test_cylinder_ambiguity(void)
{
    uint32_t nv, nf = tm_cylinder(fvbuf, &nv, 1, 3);
    check_ambiguous(fvbuf, nv, nf, 4);
}

/* A torus and an octahedron in one mesh: one region seeded, one chosen. */
static void test_torus_plus_octahedron(void)
{
    uint32_t nv, nvo, nf = tm_torus(fvbuf, &nv, 3, 3);
    uint32_t nfo = tm_octa(fvbuf + 3 * nf, &nvo);
    for (uint32_t i = 0; i < 3 * nfo; i++) fvbuf[3 * nf + i] += nv;
    check_ambiguous(fvbuf, nv + nvo, nf + nfo, 3);
}

/* max_levels keeps the finest levels: the base is then M^(N - max). */
static void test_max_levels(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint32_t nv, nf = tm_octa(fvbuf, &nv);
    tmesh base = make_base(fvbuf, nv, nf);
    tmesh mid = subdivide_n(&base, 2);
    tmesh fine = subdivide_n(&base, 4);
    free(shuffle(&fine));
    srs_hierarchy h;
    int rc = srs_hierarchy_recover(ctx, fine.nv, fine.nf, fine.tri, 2, &h);
    CHECK(rc == SRS_OK);
    if (rc == SRS_OK) {
        CHECK(h.levels == 2);
        CHECK(h.nv0 == mid.nv && h.nf0 == mid.nf);
        CHECK(regenerates_input(ctx, &fine, &h));
        CHECK_NEAR(interp_error(&fine, &h), 0, 1e-12);
        CHECK(strstr(h.why, "max_levels") != NULL);
    }
    srs_hierarchy_free(ctx, &h);
    rc = srs_hierarchy_recover(ctx, fine.nv, fine.nf, fine.tri, 9, &h);
    CHECK(rc == SRS_OK && h.levels == 4 && h.nv0 == 6);
    srs_hierarchy_free(ctx, &h);
    tmesh_free(&fine);
    tmesh_free(&mid);
    tmesh_free(&base);
    srs_ctx_free(ctx);
}

/* Flips interior edge (a, b) of faces (a, b, c), (b, a, d) to (c, d): one
 * pair of vertices loses valence, one gains. Returns 1 if flipped. */
static int flip_one_edge(tmesh *m)
{
    for (uint32_t f = 0; f < m->nf; f++)
        for (uint32_t g = f + 1; g < m->nf; g++)
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    uint32_t a = m->tri[3 * f + i], b = m->tri[3 * f + (i + 1) % 3];
                    uint32_t c = m->tri[3 * f + (i + 2) % 3];
                    if (m->tri[3 * g + j] != b || m->tri[3 * g + (j + 1) % 3] != a) continue;
                    uint32_t d = m->tri[3 * g + (j + 2) % 3];
                    uint32_t t1[3] = {c, a, d}, t2[3] = {d, b, c};
                    memcpy(m->tri + 3 * f, t1, sizeof t1);
                    memcpy(m->tri + 3 * g, t2, sizeof t2);
                    return 1;
                }
    return 0;
}

static void test_flipped_edge_is_not_semiregular(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint32_t nv, nf = tm_icosa(fvbuf, &nv);
    tmesh base = make_base(fvbuf, nv, nf);
    tmesh fine = subdivide_n(&base, 3);
    CHECK(flip_one_edge(&fine));
    free(shuffle(&fine));
    srs_hierarchy h;
    int rc = recover_shown(ctx, &fine, &h);
    CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
    if (rc == SRS_OK) {
        CHECK_MSG(h.levels < 3, "levels %u", h.levels);
        CHECK_MSG(strstr(h.why, "level 1 from the finest") && strstr(h.why, "vertex"), "why '%s'",
                  h.why);
        CHECK(regenerates_input(ctx, &fine, &h));
    }
    srs_hierarchy_free(ctx, &h);
    tmesh_free(&fine);
    tmesh_free(&base);
    srs_ctx_free(ctx);
}

static int numbers_in(const char *t, unsigned long *out, int cap)
{
    int n = 0;
    for (const char *p = t; *p && n < cap;) {
        if (*p >= '0' && *p <= '9') {
            char *end;
            out[n++] = strtoul(p, &end, 10);
            p = end;
        } else {
            p++;
        }
    }
    return n;
}

/* Vertex numbers in the reasons follow the input's numbering (from 1 for
 * OBJ), and a reason is never cut: every vertex number of the 0-based
 * reason appears one higher in the 1-based one, and both end whole. */
static void test_reasons_numbered_and_whole(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint32_t nv, nf = tm_icosa(fvbuf, &nv);
    tmesh base = make_base(fvbuf, nv, nf);
    tmesh fine = subdivide_n(&base, 3);
    CHECK(flip_one_edge(&fine));
    free(shuffle(&fine));
    srs_hierarchy h0, h1;
    CHECK(srs_hierarchy_recover(ctx, fine.nv, fine.nf, fine.tri, 0, &h0) == SRS_OK);
    CHECK(srs_hierarchy_recover_numbered(ctx, fine.nv, fine.nf, fine.tri, 0, 1, &h1) == SRS_OK);
    CHECK(h0.levels == h1.levels);
    /* the same reason, its vertex numbers one higher (level and valence
     * numbers unchanged) */
    unsigned long a0[64], a1[64];
    int k0 = numbers_in(h0.why, a0, 64), k1 = numbers_in(h1.why, a1, 64), shifted = 0, same = k0 == k1;
    for (int i = 0; same && i < k0; i++) {
        same = a1[i] == a0[i] || a1[i] == a0[i] + 1;
        shifted += a1[i] == a0[i] + 1;
    }
    CHECK_MSG(same && shifted > 0, "0-based '%s' vs 1-based '%s'", h0.why, h1.why);
    size_t n0 = strlen(h0.why), n1 = strlen(h1.why);
    CHECK(n0 > 0 && n1 > 0 && n0 < sizeof h0.why - 1 && n1 < sizeof h1.why - 1);
    srs_hierarchy_free(ctx, &h0);
    srs_hierarchy_free(ctx, &h1);
    /* a topology error of the input also numbers from 1 */
    uint32_t nm[3 * 3] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    CHECK(srs_hierarchy_recover_numbered(ctx, 5, 3, nm, 0, 1, &h1) == SRS_E_TOPOLOGY);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "edge (1, 2) is used by 3 faces"), "%s", srs_ctx_message(ctx));
    tmesh_free(&fine);
    tmesh_free(&base);
    srs_ctx_free(ctx);
}

/* A mesh without subdivision connectivity: levels 0, base = input, a reason. */
static void test_flat_icosahedron_has_no_levels(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint32_t nv, nf = tm_icosa(fvbuf, &nv);
    srs_hierarchy h;
    int rc = srs_hierarchy_recover(ctx, nv, nf, fvbuf, 0, &h);
    CHECK(rc == SRS_OK);
    if (rc == SRS_OK) {
        CHECK(h.levels == 0 && h.nv0 == nv && h.nf0 == nf);
        CHECK_MSG(strstr(h.why, "valence 5") != NULL, "why '%s'", h.why);
        for (uint32_t v = 0; v < nv; v++) CHECK(h.base_vertex[v] == v);
        CHECK(memcmp(h.base_fv, fvbuf, 12 * (size_t)nf) == 0);
        for (uint32_t v = 0; v < nv; v++) {
            srs_gp p = h.vertex_gp[v];
            CHECK(p.u + p.v + p.w == 1);
            CHECK(h.base_fv[3 * p.f + (p.v ? 1 : p.w ? 2 : 0)] == v);
        }
    }
    srs_hierarchy_free(ctx, &h);
    srs_ctx_free(ctx);
}

static void test_invalid_input_is_rejected(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    /* three faces on edge (0, 1) */
    uint32_t t[9] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    srs_hierarchy h;
    int rc = srs_hierarchy_recover(ctx, 5, 3, t, 0, &h);
    CHECK(rc == SRS_E_TOPOLOGY);
    CHECK(h.base_fv == NULL && h.vertex_gp == NULL && h.levels == 0);
    CHECK(strstr(srs_ctx_message(ctx), "edge") != NULL);
    rc = srs_hierarchy_recover(ctx, (uint64_t)1 << 33, 3, t, 0, &h);
    CHECK(rc == SRS_E_LIMIT);
    srs_ctx_free(ctx);
}

/* Allocation failures at every point return SRS_E_NOMEM and leak nothing. */
typedef struct {
    long budget, live;
} fail_alloc;
static void *fa_alloc(void *o, size_t n)
{
    fail_alloc *a = o;
    if (a->budget-- <= 0) return NULL;
    a->live++;
    return malloc(n);
}
static void fa_free(void *o, void *p)
{
    fail_alloc *a = o;
    if (p) a->live--;
    free(p);
}

static void test_out_of_memory(void)
{
    uint32_t nv, nf = tm_octa(fvbuf, &nv);
    tmesh base = make_base(fvbuf, nv, nf);
    tmesh fine = subdivide_n(&base, 3);
    int saw_ok = 0;
    for (long budget = 0; budget < 400 && !saw_ok; budget++) {
        fail_alloc fa = {1 << 30, 0};
        srs_allocator al = {fa_alloc, fa_free, &fa};
        srs_ctx *ctx = srs_ctx_create(&al);
        fa.budget = budget;
        long live0 = fa.live;
        srs_hierarchy h;
        int rc = srs_hierarchy_recover(ctx, fine.nv, fine.nf, fine.tri, 0, &h);
        if (rc == SRS_OK) {
            saw_ok = 1;
            CHECK(h.levels == 3);
            srs_hierarchy_free(ctx, &h);
        } else {
            CHECK_MSG(rc == SRS_E_NOMEM, "budget %ld: rc %d (%s)", budget, rc,
                      srs_ctx_message(ctx));
        }
        CHECK_MSG(fa.live == live0, "budget %ld: %ld blocks leaked", budget, fa.live - live0);
        fa.budget = 1 << 30;
        srs_ctx_free(ctx);
    }
    CHECK(saw_ok);
    tmesh_free(&fine);
    tmesh_free(&base);
}

/* Reads a mesh file of the shared data folder through meshio. */
static int load(srs_ctx *ctx, const char *name, tmesh *out)
{
    char path[512];
    srs_flatmesh fm;
    if (!test_data_path(path, sizeof path, name) || tu_parse_file(ctx, path, &fm)) return 0;
    out->nv = (uint32_t)fm.nv;
    out->nf = (uint32_t)fm.nf;
    out->pos = malloc(3 * sizeof(double) * out->nv);
    out->tri = malloc(3 * sizeof(uint32_t) * out->nf);
    memcpy(out->pos, fm.pos, 3 * sizeof(double) * out->nv);
    memcpy(out->tri, fm.tri, 3 * sizeof(uint32_t) * out->nf);
    srs_flatmesh_free(ctx, &fm);
    return 1;
}

static void check_data_mesh(const char *name, unsigned levels, uint32_t nv0, uint32_t nf0)
{
    if (!test_data_dir()) SKIP("shared data folder not found (set SRS_DATA)");
    srs_ctx *ctx = srs_ctx_create(NULL);
    tmesh m;
    int ok = load(ctx, name, &m);
    CHECK_MSG(ok, "cannot read %s: %s", name, srs_ctx_message(ctx));
    if (ok) {
        free(shuffle(&m));
        srs_hierarchy h;
        int rc = recover_shown(ctx, &m, &h);
        CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
        if (rc == SRS_OK) {
            CHECK_MSG(h.levels == levels, "%s: levels %u (why: %s)", name, h.levels, h.why);
            CHECK_MSG(h.nv0 == nv0 && h.nf0 == nf0, "base %u/%u", h.nv0, h.nf0);
            CHECK(regenerates_input(ctx, &m, &h));
            CHECK(h.choice[0] == '\0');
        }
        srs_hierarchy_free(ctx, &h);
        tmesh_free(&m);
    }
    srs_ctx_free(ctx);
}

static void test_data_bunny_octa6(void) { check_data_mesh("bunny-octa6.off", 6, 6, 8); }
static void test_data_bunny_disk3(void) { check_data_mesh("bunny-disk3.obj", 3, 259, 500); }

int main(void)
{
    RUN(test_tetrahedron);
    RUN(test_octahedron);
    RUN(test_icosahedron);
    RUN(test_bipyramid_high_valence);
    RUN(test_open_disk);
    RUN(test_base_that_is_a_quadrisection);
    RUN(test_two_components);
    RUN(test_torus_ambiguity);
    RUN(test_cylinder_ambiguity);
    RUN(test_torus_plus_octahedron);
    RUN(test_max_levels);
    RUN(test_flipped_edge_is_not_semiregular);
    RUN(test_reasons_numbered_and_whole);
    RUN(test_flat_icosahedron_has_no_levels);
    RUN(test_invalid_input_is_rejected);
    RUN(test_out_of_memory);
    RUN(test_data_bunny_octa6);
    RUN(test_data_bunny_disk3);
    return test_summary();
}
