/* test_zerotree.c -- coefficient trees (children, parents, tree order) and
 * the SPIHT coder on synthetic coefficients: exact round trip, every prefix,
 * monotone error. */
#include "mesh/patchorder.h"
#include "testutil.h"
#include "topo_meshes.h"
#include "util.h"
#include "coder/zerotree.h"

typedef struct {
    const char *name;
    uint32_t nv, nf;
    uint32_t fv[3 * TM_MAX_F];
} tmesh;

static tmesh *meshes(int *count)
{
    static tmesh M[11];
    int k = 0;
    M[k].name = "tetra"; M[k].nf = tm_tetra(M[k].fv, &M[k].nv); k++;
    M[k].name = "octa"; M[k].nf = tm_octa(M[k].fv, &M[k].nv); k++;
    M[k].name = "icosa"; M[k].nf = tm_icosa(M[k].fv, &M[k].nv); k++;
    M[k].name = "cube"; M[k].nf = tm_cube(M[k].fv, &M[k].nv); k++;
    M[k].name = "torus"; M[k].nf = tm_torus(M[k].fv, &M[k].nv, 3, 4); k++;
    M[k].name = "genus2"; M[k].nf = tm_genus2(M[k].fv, &M[k].nv); k++;
    M[k].name = "fan5"; M[k].nf = tm_fan(M[k].fv, &M[k].nv, 5); k++;
    M[k].name = "disk2"; M[k].nf = tm_disk2(M[k].fv, &M[k].nv, 7); k++;
    M[k].name = "strip"; M[k].nf = tm_strip(M[k].fv, &M[k].nv, 3); k++;
    M[k].name = "cylinder"; M[k].nf = tm_cylinder(M[k].fv, &M[k].nv, 2, 5); k++;
    M[k].name = "two"; M[k].nf = tm_two(M[k].fv, &M[k].nv); k++;
    *count = k;
    return M;
}

static int build(srs_ctx *ctx, const tmesh *t, uint64_t seed, srs_basemesh *m)
{
    double *pos = malloc(3 * sizeof(double) * t->nv);
    for (uint32_t i = 0; i < 3 * t->nv; i++) pos[i] = (double)(tu_rand(&seed) >> 11) / 9007199254740992.0;
    int rc = srs_basemesh_build(ctx, t->nv, t->nf, t->fv, pos, m);
    free(pos);
    return rc;
}

/* World position of grid point p of level l (barycentric in its face). */
static void world(const srs_basemesh *m, unsigned l, srs_gp p, double out[3])
{
    double n = (double)(1u << l);
    const uint32_t *c = m->fv + 3 * (size_t)p.f;
    for (int k = 0; k < 3; k++)
        out[k] = (p.u * m->pos[3 * c[0] + k] + p.v * m->pos[3 * c[1] + k] + p.w * m->pos[3 * c[2] + k]) / n;
}

static double dist(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

static int on_boundary_edge(const srs_basemesh *m, srs_gp p)
{
    int k = p.w == 0 ? 0 : p.u == 0 ? 1 : p.v == 0 ? 2 : -1;
    return k >= 0 && m->he_opp[3 * p.f + k] == SRS_NONE;
}

/* Every level-(j+1) odd vertex is the child of exactly one level-j odd
 * vertex; 4 children, 3 on boundary edges; children sit where the
 * definition puts them (the halves at the midpoints of p's half-edges, the
 * apex children half an edge of M^j away). */
static void test_children_partition(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    int nm;
    tmesh *M = meshes(&nm);
    for (int im = 0; im < nm; im++) {
        srs_basemesh m;
        if (build(ctx, &M[im], 7 + im, &m)) { CHECK_MSG(0, "%s: %s", M[im].name, srs_ctx_message(ctx)); continue; }
        double maxlen = 0;
        for (uint32_t h = 0; h < 3 * m.nf; h++)
            maxlen = fmax(maxlen, dist(m.pos + 3 * srs_he_from(&m, h), m.pos + 3 * srs_he_to(&m, h)));
        for (unsigned j = 1; j <= 4; j++) {
            uint64_t nnext = srs_level_new_count(&m, j + 1);
            uint8_t *hit = calloc(nnext, 1);
            srs_gp *pts = malloc(sizeof *pts * (srs_patch_level_count(&m, j, 0) + 1) * 4);
            int bad = 0;
            for (uint32_t f = 0; f < m.nf && !bad; f++) {
                uint64_t np = srs_patch_level_points(&m, j, f, pts);
                for (uint64_t r = 0; r < np && !bad; r++) {
                    srs_gp ch[4];
                    unsigned k = srs_zt_children(&m, j, pts[r], ch);
                    unsigned want = on_boundary_edge(&m, pts[r]) ? 3 : 4;
                    double pw[3], cw[3];
                    world(&m, j, pts[r], pw);
                    CHECK_MSG(k == want, "%s j=%u: %u children, want %u", M[im].name, j, k, want);
                    for (unsigned c = 0; c < k; c++) {
                        CHECK(srs_gp_level(&ch[c], j + 1) == j + 1);
                        CHECK(ch[c].u + ch[c].v + ch[c].w == 2u << j);
                        uint64_t fi = srs_gp_file_index(&m, j + 1, ch[c]);
                        CHECK(fi < nnext);
                        if (fi < nnext) hit[fi]++;
                        world(&m, j + 1, ch[c], cw);
                        double d = dist(pw, cw);
                        CHECK_MSG(d <= maxlen / (1u << j) * (1 + 1e-12) && d > 0, "%s: child at %g", M[im].name, d);
                    }
                    /* the halves: midpoints of p and its parent edge's ends */
                    srs_gp a = {pts[r].f, 2 * pts[r].u, 2 * pts[r].v, 2 * pts[r].w};
                    double aw[3], hw[3];
                    world(&m, j + 1, a, aw);
                    world(&m, j + 1, ch[0], hw);
                    world(&m, j + 1, ch[1], cw);
                    for (int q = 0; q < 3; q++) CHECK_NEAR(hw[q] + cw[q], 2 * aw[q], 1e-12);
                    if (k != want) bad = 1;
                }
            }
            for (uint64_t i = 0; i < nnext && !bad; i++)
                if (hit[i] != 1) {
                    CHECK_MSG(0, "%s j=%u: level-%u record %llu has %d parents", M[im].name, j, j + 1,
                              (unsigned long long)i, hit[i]);
                    bad = 1;
                }
            free(hit);
            free(pts);
        }
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

/* Tree order: level 1 = file order, children contiguous after their
 * parent's rank, records a permutation of each level. */
static void test_tree_order(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    int nm;
    tmesh *M = meshes(&nm);
    for (int im = 0; im < nm; im++) {
        srs_basemesh m;
        if (build(ctx, &M[im], 1, &m)) continue;
        for (unsigned N = 1; N <= 5; N++) {
            srs_zt_tree t;
            int rc = srs_zt_tree_build(ctx, &m, N, &t);
            CHECK_MSG(rc == 0, "%s N=%u: %s", M[im].name, N, srs_ctx_message(ctx));
            if (rc) continue;
            CHECK(t.count == srs_level_vertex_count(&m, N) - m.nv);
            CHECK(t.level_start[2] == m.ne);
            for (unsigned j = 1; j <= N; j++) {
                uint32_t n = t.level_start[j + 1] - t.level_start[j];
                CHECK(n == srs_level_new_count(&m, j));
                uint8_t *seen = calloc(n, 1);
                for (uint32_t i = t.level_start[j]; i < t.level_start[j + 1]; i++) {
                    CHECK(t.level[i] == j);
                    if (t.record[i] < n) seen[t.record[i]]++;
                    if (j == 1) CHECK(t.record[i] == i && t.parent[i] == UINT32_MAX);
                    else {
                        uint32_t p = t.parent[i];
                        CHECK(p < t.level_start[j] && p >= t.level_start[j - 1]);
                        CHECK(t.first_child[p] <= i && i < t.first_child[p + 1]);
                    }
                    uint32_t nc = t.first_child[i + 1] - t.first_child[i];
                    CHECK(j == N ? nc == 0 : (nc == 3 || nc == 4));
                }
                for (uint32_t r = 0; r < n; r++) CHECK(seen[r] == 1);
                free(seen);
            }
            srs_zt_tree_free(ctx, &t);
        }
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

/* Laplacian coefficients (units of q) whose scale decays with the level,
 * a share exactly zero. */
static double *synthetic(const srs_zt_tree *t, uint64_t seed, double top)
{
    double *cq = malloc(3 * sizeof(double) * t->count);
    for (uint32_t i = 0; i < t->count; i++)
        for (int c = 0; c < 3; c++) {
            double u = ((double)(tu_rand(&seed) >> 11) + 0.5) / 9007199254740992.0;
            double scale = top * pow(2.0, -1.3 * (t->level[i] - 1)) * (c == 2 ? 1.0 : 0.3);
            double x = -scale * log(u);
            if (tu_rand(&seed) % 7 == 0) x = 0;
            cq[3 * (size_t)i + c] = tu_rand(&seed) & 1 ? -x : x;
        }
    return cq;
}

static unsigned planes_of(const double *cq, size_t n)
{
    uint64_t top = 0;
    for (size_t i = 0; i < n; i++) {
        uint64_t s = srs_zt_symbol(cq[i]);
        if (s > top) top = s;
    }
    return srs_zt_planes_for(top);
}

static double sq_err(const double *a, const double *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++) s += (a[i] - b[i]) * (a[i] - b[i]);
    return s;
}

/* Full stream: every component comes back as round(c / q) exactly; every
 * prefix decodes, the squared error never increases with the length, and
 * only the whole stream is complete. */
static void check_coder(srs_ctx *ctx, const srs_basemesh *m, unsigned N, uint64_t seed, double top,
                        int every_prefix)
{
    srs_zt_tree t;
    if (srs_zt_tree_build(ctx, m, N, &t)) { CHECK_MSG(0, "%s", srs_ctx_message(ctx)); return; }
    size_t n3 = 3 * (size_t)t.count;
    double *cq = synthetic(&t, seed, top), *out = malloc(n3 * sizeof *out);
    unsigned planes = planes_of(cq, n3);
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, SIZE_MAX);
    srs_zt_stats st;
    CHECK(srs_zt_encode(ctx, &t, cq, planes, SRS_ZT_TANGENT_LAG, &e, NULL, &st) == 0);
    CHECK(st.complete && st.planes_done == planes);
    CHECK(srs_rc_enc_finish(&e) == 0);
    srs_rc_dec d;
    srs_rc_dec_init(&d, e.buf, e.len);
    srs_zt_stats ds;
    CHECK(srs_zt_decode(ctx, &t, planes, SRS_ZT_TANGENT_LAG, &d, out, &ds) == 0);
    CHECK(ds.complete && ds.decisions == st.decisions);
    int exact = 1;
    for (size_t i = 0; i < n3; i++) {
        double want = (double)srs_zt_symbol(cq[i]);
        if (cq[i] < 0) want = -want;
        if (out[i] != want || fabs(out[i] - cq[i]) > 0.5) exact = 0;
    }
    CHECK_MSG(exact, "N=%u: full decode differs from round(c/q)", N);
    double prev = INFINITY;
    size_t step = every_prefix ? 1 : e.len / 97 + 1;
    for (size_t len = 0;; len = len + step < e.len ? len + step : e.len) {
        srs_rc_dec_init(&d, e.buf, len);
        CHECK(srs_zt_decode(ctx, &t, planes, SRS_ZT_TANGENT_LAG, &d, out, &ds) == 0);
        double err = sq_err(out, cq, n3);
        CHECK_MSG(err <= prev * (1 + 1e-12), "N=%u prefix %zu: error %.17g after %.17g", N, len, err, prev);
        CHECK(ds.complete == (len == e.len));
        if (err > prev * (1 + 1e-12) || len == e.len) break;
        prev = err;
    }
    srs_rc_enc_free(&e);
    free(cq);
    free(out);
    srs_zt_tree_free(ctx, &t);
}

static void test_coder_closed(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    int nm;
    tmesh *M = meshes(&nm);
    srs_basemesh m;
    CHECK(build(ctx, &M[1], 3, &m) == 0); /* octahedron */
    check_coder(ctx, &m, 3, 1, 300, 1);
    check_coder(ctx, &m, 5, 2, 4000, 0);
    check_coder(ctx, &m, 1, 3, 20, 1);
    srs_basemesh_free(ctx, &m);
    CHECK(build(ctx, &M[5], 3, &m) == 0); /* genus 2 */
    check_coder(ctx, &m, 3, 4, 1000, 0);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_coder_open(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    int nm;
    tmesh *M = meshes(&nm);
    srs_basemesh m;
    CHECK(build(ctx, &M[7], 5, &m) == 0); /* disk2 */
    check_coder(ctx, &m, 3, 5, 500, 1);
    check_coder(ctx, &m, 4, 6, 1e6, 0);
    srs_basemesh_free(ctx, &m);
    CHECK(build(ctx, &M[8], 5, &m) == 0); /* strip */
    check_coder(ctx, &m, 4, 7, 64, 1);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* Zerotrees pay for themselves: a tree with detail only near its roots
 * codes in far less than a bit per coefficient. */
static void test_zerotrees_compact(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    int nm;
    tmesh *M = meshes(&nm);
    srs_basemesh m;
    CHECK(build(ctx, &M[1], 3, &m) == 0);
    srs_zt_tree t;
    CHECK(srs_zt_tree_build(ctx, &m, 6, &t) == 0);
    size_t n3 = 3 * (size_t)t.count;
    double *cq = calloc(n3, sizeof *cq);
    uint64_t s = 9;
    for (uint32_t i = 0; i < t.level_start[3]; i++) cq[3 * i + 2] = (double)(tu_rand(&s) % 1000) - 500;
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, SIZE_MAX);
    CHECK(srs_zt_encode(ctx, &t, cq, planes_of(cq, n3), SRS_ZT_TANGENT_LAG, &e, NULL, NULL) == 0);
    CHECK(srs_rc_enc_finish(&e) == 0);
    CHECK_MSG(e.len * 8 < n3 / 10, "%zu bytes for %zu components", e.len, n3);
    srs_rc_enc_free(&e);
    free(cq);
    srs_zt_tree_free(ctx, &t);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* A tree of `levels` on the octahedron with room for its coefficients. */
typedef struct {
    srs_ctx *ctx;
    srs_basemesh m;
    srs_zt_tree t;
    size_t n3;
    double *cq, *out;
    srs_rc_enc e;
    unsigned planes;
} zt_fixture;

static int fixture_open(zt_fixture *f, unsigned levels)
{
    int nm;
    tmesh *M = meshes(&nm);
    memset(f, 0, sizeof *f);
    f->ctx = srs_ctx_create(NULL);
    if (build(f->ctx, &M[1], 3, &f->m) || srs_zt_tree_build(f->ctx, &f->m, levels, &f->t)) return -1;
    f->n3 = 3 * (size_t)f->t.count;
    f->cq = malloc(f->n3 * sizeof *f->cq);
    f->out = malloc(f->n3 * sizeof *f->out);
    return 0;
}

/* Encodes f->cq whole into f->e. */
static void fixture_encode(zt_fixture *f)
{
    f->planes = planes_of(f->cq, f->n3);
    srs_rc_enc_init(&f->e, f->ctx, SIZE_MAX);
    CHECK(srs_zt_encode(f->ctx, &f->t, f->cq, f->planes, SRS_ZT_TANGENT_LAG, &f->e, NULL, NULL) == 0);
    CHECK(srs_rc_enc_finish(&f->e) == 0);
}

static void fixture_close(zt_fixture *f)
{
    srs_rc_enc_free(&f->e);
    free(f->cq);
    free(f->out);
    srs_zt_tree_free(f->ctx, &f->t);
    srs_basemesh_free(f->ctx, &f->m);
    srs_ctx_free(f->ctx);
}

/* Squared error of component c after decoding the first len bytes. */
static double prefix_err(zt_fixture *f, size_t len, int c)
{
    srs_rc_dec d;
    srs_rc_dec_init(&d, f->e.buf, len);
    CHECK(srs_zt_decode(f->ctx, &f->t, f->planes, SRS_ZT_TANGENT_LAG, &d, f->out, NULL) == 0);
    double s = 0;
    for (size_t ic = (size_t)c; ic < f->n3; ic += 3) s += (f->out[ic] - f->cq[ic]) * (f->out[ic] - f->cq[ic]);
    return s;
}

/* Refinement bits count as they arrive (in groups of SRS_ZT_APPLY_GROUP),
 * not at the end of their plane: with every coefficient significant from
 * the first plane on, the stream is almost all refinement bits, and the
 * error drops at least every fourth byte. Shown per plane, it would drop
 * about 3 times per plane (some 30 times in the whole stream). */
static void test_refinement_groups(void)
{
    zt_fixture f;
    if (fixture_open(&f, 3)) { CHECK_MSG(0, "%s", srs_ctx_message(f.ctx)); fixture_close(&f); return; }
    uint64_t seed = 11;
    for (size_t i = 0; i < f.n3; i++) {
        double x = 512 + (double)(tu_rand(&seed) % 511);
        f.cq[i] = tu_rand(&seed) & 1 ? -x : x;
    }
    fixture_encode(&f);
    CHECK(f.planes == 10);
    size_t drops = 0;
    double prev = INFINITY;
    for (size_t len = 0; len <= f.e.len; len++) {
        double err = prefix_err(&f, len, 0) + prefix_err(&f, len, 1) + prefix_err(&f, len, 2);
        CHECK_MSG(err <= prev * (1 + 1e-12), "prefix %zu: error %.17g after %.17g", len, err, prev);
        if (err < prev) drops++;
        prev = err;
    }
    CHECK_MSG(drops >= f.e.len / 4, "the error drops at %zu of %zu prefix lengths", drops, f.e.len);
    CHECK(prev == 0); /* integer coefficients: the full stream is exact */
    fixture_close(&f);
}

/* The normal component (2) runs SRS_ZT_TANGENT_LAG planes ahead of the
 * tangential ones: with the three components identically distributed, its
 * error at any cut of the stream is far below theirs (a lag of 2 planes
 * divides it by about 16; equal planes would give equal errors). */
static void test_tangent_lag(void)
{
    zt_fixture f;
    if (fixture_open(&f, 4)) { CHECK_MSG(0, "%s", srs_ctx_message(f.ctx)); fixture_close(&f); return; }
    uint64_t seed = 12;
    for (size_t ic = 0; ic < f.n3; ic++) {
        double u = ((double)(tu_rand(&seed) >> 11) + 0.5) / 9007199254740992.0;
        double x = -3000.0 * pow(2.0, 1.0 - f.t.level[ic / 3]) * log(u);
        f.cq[ic] = tu_rand(&seed) & 1 ? -x : x;
    }
    fixture_encode(&f);
    for (int k = 1; k <= 4; k++) {
        size_t len = f.e.len * (size_t)k / 5;
        double en = prefix_err(&f, len, 2), e0 = prefix_err(&f, len, 0), e1 = prefix_err(&f, len, 1);
        CHECK_MSG(4 * en < e0 && 4 * en < e1, "prefix %zu of %zu: errors %g %g (tangential), %g (normal)",
                  len, f.e.len, e0, e1, en);
    }
    fixture_close(&f);
}

int main(void)
{
    RUN(test_children_partition);
    RUN(test_tree_order);
    RUN(test_coder_closed);
    RUN(test_coder_open);
    RUN(test_zerotrees_compact);
    RUN(test_refinement_groups);
    RUN(test_tangent_lag);
    return test_summary();
}
