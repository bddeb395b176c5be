/* test_basecode.c -- the base mesh section's connectivity and order coders
 * (docs/spec/BASECODE.md): round trips on closed, open, genus >= 1,
 * multi-component and single-face meshes and on the bases of the shared
 * meshes, with the bits per face they cost. */
#include "coder/basecode.h"
#include "coder/codec.h"
#include "convert/gen.h"
#include "mesh/canonical.h"
#include "pass/lift.h"
#include "testutil.h"
#include "topo_meshes.h"
#include "util.h"

/* bytes of the coded connectivity, or 0 after a failed check */
static size_t conn_round_trip(srs_ctx *ctx, const char *name, uint32_t nv, uint32_t nf, const uint32_t *fv)
{
    srs_basemesh m;
    int rc = srs_basemesh_build(ctx, nv, nf, fv, NULL, &m);
    CHECK_MSG(rc == 0, "%s: %s", name, srs_ctx_message(ctx));
    if (rc) return 0;
    uint32_t *fvn = malloc(12 * (size_t)nf), *fvd = malloc(12 * (size_t)nf);
    uint32_t *vmap = malloc(4 * (size_t)nv), *fmap = malloc(4 * (size_t)nf), *vinv = calloc(nv, 4);
    uint8_t *frot = malloc(nf), *fseen = calloc(nf, 1);
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, SIZE_MAX);
    srs_bio be = {1, &e, NULL, 0};
    rc = srs_basecode_conn(ctx, &be, &m, nv, nf, fvn, vmap, fmap, frot);
    CHECK_MSG(rc == 0, "%s: %s", name, srs_ctx_message(ctx));
    CHECK(srs_rc_enc_finish(&e) == 0);
    size_t len = e.len;
    /* the traversal's numbering is a relabelling of the mesh */
    int perm_ok = 1, faces_ok = 1;
    for (uint32_t i = 0; i < nv; i++) {
        if (vmap[i] >= nv || vinv[vmap[i]]) perm_ok = 0;
        else vinv[vmap[i]] = 1;
    }
    for (uint32_t i = 0; i < nf && perm_ok; i++) {
        if (fmap[i] >= nf || fseen[fmap[i]] || frot[i] > 2) { perm_ok = 0; break; }
        fseen[fmap[i]] = 1;
        for (uint32_t k = 0; k < 3; k++)
            if (vmap[fvn[3 * i + k]] != fv[3 * fmap[i] + (frot[i] + k) % 3]) faces_ok = 0;
    }
    CHECK_MSG(perm_ok && faces_ok, "%s: traversal order is not a relabelling", name);
    /* the decoder rebuilds the same faces */
    srs_rc_dec d;
    srs_rc_dec_init(&d, e.buf, len);
    srs_bio bd = {0, NULL, &d, 0};
    CHECK(srs_basecode_conn(ctx, &bd, NULL, nv, nf, fvd, NULL, NULL, NULL) == 0);
    CHECK_MSG(!bd.bad && !memcmp(fvd, fvn, 12 * (size_t)nf), "%s: decoded faces differ", name);
    /* a shorter prefix never decodes: the last decision needs every byte */
    for (size_t cut = len > 40 ? len - 40 : 0; cut < len; cut++) {
        srs_rc_dec_init(&d, e.buf, cut);
        srs_bio bp = {0, NULL, &d, 0};
        CHECK(srs_basecode_conn(ctx, &bp, NULL, nv, nf, fvd, NULL, NULL, NULL) == 0);
        CHECK_MSG(bp.bad, "%s: prefix of %zu bytes decoded", name, cut);
    }
    /* damage: a wrong count or flipped bytes are caught or give other faces,
     * never a crash (ASan build) */
    uint64_t seed = 7;
    for (int trial = 0; trial < 50 && len; trial++) {
        uint8_t *x = malloc(len);
        memcpy(x, e.buf, len);
        x[tu_rand(&seed) % len] ^= (uint8_t)(1 + tu_rand(&seed) % 255);
        srs_rc_dec_init(&d, x, len);
        srs_bio bx = {0, NULL, &d, 0};
        CHECK(srs_basecode_conn(ctx, &bx, NULL, nv, nf, fvd, NULL, NULL, NULL) == 0);
        for (uint32_t i = 0; !bx.bad && i < 3 * nf; i++) CHECK(fvd[i] < nv);
        free(x);
    }
    srs_rc_dec_init(&d, e.buf, len);
    srs_bio bw = {0, NULL, &d, 0};
    CHECK(srs_basecode_conn(ctx, &bw, NULL, nv + 1, nf, fvd, NULL, NULL, NULL) == 0);
    CHECK_MSG(bw.bad, "%s: a vertex count one too high decoded", name);
    srs_rc_enc_free(&e);
    srs_basemesh_free(ctx, &m);
    free(fvn), free(fvd), free(vmap), free(fmap), free(vinv), free(frot), free(fseen);
    return len;
}

/* The faces, vertices and corner rotations shuffled: the coder must not
 * depend on the input order. */
static void shuffle_mesh(uint32_t nv, uint32_t nf, uint32_t *fv, uint64_t seed)
{
    uint32_t *p = malloc(4 * (size_t)nv);
    for (uint32_t i = 0; i < nv; i++) p[i] = i;
    for (uint32_t i = nv; i > 1; i--) {
        uint32_t j = (uint32_t)(tu_rand(&seed) % i), t = p[i - 1];
        p[i - 1] = p[j], p[j] = t;
    }
    for (uint32_t i = 0; i < 3 * nf; i++) fv[i] = p[fv[i]];
    for (uint32_t i = nf; i > 1; i--) {
        uint32_t j = (uint32_t)(tu_rand(&seed) % i), t[3];
        memcpy(t, fv + 3 * (i - 1), 12);
        memcpy(fv + 3 * (i - 1), fv + 3 * j, 12);
        memcpy(fv + 3 * j, t, 12);
    }
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t r = (uint32_t)(tu_rand(&seed) % 3), t[3];
        for (int k = 0; k < 3; k++) t[k] = fv[3 * f + (r + k) % 3];
        memcpy(fv + 3 * f, t, 12);
    }
    free(p);
}

/* 1-to-4 split of every face (edge midpoints numbered after the vertices) */
static uint32_t split4(uint32_t nv, uint32_t nf, const uint32_t *fv, uint32_t *out, uint32_t *nv_out)
{
    uint32_t *key = malloc(8 * 3 * (size_t)nf), n = nv, q = 0;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t mid[3];
        for (int k = 0; k < 3; k++) {
            uint32_t a = fv[3 * f + k], b = fv[3 * f + (k + 1) % 3], lo = a < b ? a : b, hi = a ^ b ^ lo, j;
            for (j = 0; j < q && !(key[2 * j] == lo && key[2 * j + 1] == hi); j++) {}
            if (j == q) key[2 * q] = lo, key[2 * q + 1] = hi, q++;
            mid[k] = nv + j;
        }
        uint32_t a = fv[3 * f], b = fv[3 * f + 1], c = fv[3 * f + 2];
        uint32_t t[12] = {a, mid[0], mid[2], mid[0], b, mid[1], mid[2], mid[1], c, mid[0], mid[1], mid[2]};
        memcpy(out + 12 * (size_t)f, t, sizeof t);
    }
    n = nv + q;
    free(key);
    *nv_out = n;
    return 4 * nf;
}

/* an R x C grid of quads (two triangles each) without the quads at
 * (2 + 3i, 2 + 3j): one outer boundary loop and a hole per missing quad */
static uint32_t holed_grid(uint32_t R, uint32_t C, uint32_t *fv, uint32_t *nv, uint32_t *holes)
{
    uint32_t nf = 0;
    *holes = 0;
    for (uint32_t i = 0; i < R; i++)
        for (uint32_t j = 0; j < C; j++) {
            if (i % 3 == 2 && j % 3 == 2 && i + 1 < R && j + 1 < C) { ++*holes; continue; }
            uint32_t a = i * (C + 1) + j, b = a + 1, c = a + C + 2, d = a + C + 1;
            uint32_t t[6] = {a, b, c, a, c, d};
            memcpy(fv + 3 * nf, t, sizeof t);
            nf += 2;
        }
    *nv = (R + 1) * (C + 1);
    return nf;
}

static void report(const char *name, uint32_t nf, size_t bytes)
{
    printf("  %-28s %5u faces: %4zu bytes = %.2f bits per face\n", name, nf, bytes, 8.0 * (double)bytes / nf);
}

static void test_generated(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    static uint32_t fv[16 * TM_MAX_F], fv2[16 * TM_MAX_F];
    uint32_t nv, nf, nv2, nf2, holes;
    const char *names[] = {"tetra", "octa", "icosa", "torus", "genus2", "disk2", "fan7", "strip", "cylinder",
                           "bipyr9", NULL};
    for (int i = 0; names[i]; i++) {
        nf = tm_named(names[i], fv, &nv);
        report(names[i], nf, conn_round_trip(ctx, names[i], nv, nf, fv));
    }
    /* a single triangle */
    uint32_t tri[3] = {0, 1, 2};
    CHECK(conn_round_trip(ctx, "triangle", 3, 1, tri) > 0);
    /* several components: a tetrahedron and an octahedron; plus a torus */
    nf = tm_two(fv, &nv);
    nf += tm_torus_off(fv + 3 * nf, &nv, 3, 4, nv);
    report("tetra + octa + torus", nf, conn_round_trip(ctx, "components", nv, nf, fv));
    /* bigger ones, where the rate per face must reach the target */
    struct { const char *name; uint32_t nf; size_t bytes; } big[4];
    nf = tm_icosa(fv, &nv);
    nf2 = split4(nv, nf, fv, fv2, &nv2);
    nf = split4(nv2, nf2, fv2, fv, &nv); /* 320 faces, genus 0 */
    big[0].name = "icosa split twice", big[0].nf = nf, big[0].bytes = conn_round_trip(ctx, "sphere", nv, nf, fv);
    nf = tm_torus(fv, &nv, 12, 10); /* 240 faces, genus 1 */
    big[1].name = "torus 12x10", big[1].nf = nf, big[1].bytes = conn_round_trip(ctx, "torus", nv, nf, fv);
    nf = holed_grid(12, 12, fv, &nv, &holes);
    CHECK(holes == 9);
    big[2].name = "grid with 9 holes", big[2].nf = nf, big[2].bytes = conn_round_trip(ctx, "holed", nv, nf, fv);
    nf = tm_cylinder(fv, &nv, 8, 10); /* 160 faces, two boundary loops */
    big[3].name = "cylinder 8x10", big[3].nf = nf, big[3].bytes = conn_round_trip(ctx, "cylinder", nv, nf, fv);
    for (int i = 0; i < 4; i++) {
        report(big[i].name, big[i].nf, big[i].bytes);
        CHECK_MSG(8.0 * (double)big[i].bytes <= 3.0 * big[i].nf, "%s: %.2f bits per face", big[i].name,
                  8.0 * (double)big[i].bytes / big[i].nf);
    }
    /* input order does not matter to the coder */
    for (uint64_t s = 1; s <= 3; s++) {
        nf = tm_genus2(fv, &nv);
        shuffle_mesh(nv, nf, fv, s);
        CHECK(conn_round_trip(ctx, "genus2 shuffled", nv, nf, fv) > 0);
        nf = holed_grid(12, 12, fv, &nv, &holes);
        shuffle_mesh(nv, nf, fv, s);
        size_t bytes = conn_round_trip(ctx, "holed shuffled", nv, nf, fv);
        CHECK(bytes > 0 && 8.0 * (double)bytes <= 3.0 * nf);
    }
    srs_ctx_free(ctx);
}

/* permutations and rotations round trip; the identity costs one decision */
static void test_order(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    enum { N = 1000 };
    static uint32_t p[N], q[N];
    static uint8_t r[N], r2[N];
    uint64_t seed = 3;
    for (int trial = 0; trial < 3; trial++) {
        for (uint32_t i = 0; i < N; i++) p[i] = i, r[i] = (uint8_t)(trial == 1 ? 0 : tu_rand(&seed) % 3);
        if (trial)
            for (uint32_t i = N; i > 1; i--) {
                uint32_t j = (uint32_t)(tu_rand(&seed) % i), t = p[i - 1];
                p[i - 1] = p[j], p[j] = t;
            }
        srs_rc_enc e;
        srs_rc_enc_init(&e, ctx, SIZE_MAX);
        srs_bio be = {1, &e, NULL, 0};
        srs_rc_model m[2];
        srs_rc_models_init(m, 2);
        memcpy(q, p, sizeof p);
        CHECK(srs_basecode_perm(ctx, &be, &m[0], N, q) == 0);
        srs_basecode_rot(&be, &m[1], N, r);
        CHECK(srs_rc_enc_finish(&e) == 0);
        srs_rc_dec d;
        srs_rc_dec_init(&d, e.buf, e.len);
        srs_bio bd = {0, NULL, &d, 0};
        srs_rc_models_init(m, 2);
        CHECK(srs_basecode_perm(ctx, &bd, &m[0], N, q) == 0);
        srs_basecode_rot(&bd, &m[1], N, r2);
        CHECK(!bd.bad && !memcmp(p, q, sizeof p) && !memcmp(r, r2, sizeof r));
        /* log2(1000!) = 8530 bits; rotations log2(3) = 1.585 bits each */
        double bits = 8.0 * (double)e.len, want = (trial ? 8530.0 : 0) + (trial == 1 ? 0 : 1585.0);
        CHECK_MSG(bits <= want * 1.01 + 16 && bits >= want * 0.98, "trial %d: %.0f bits for %.0f", trial, bits, want);
        srs_rc_enc_free(&e);
    }
    srs_ctx_free(ctx);
}

/* The bases of the shared meshes: connectivity within 3 bits per face, the
 * whole section round trip, its parts reported. */
static void test_shared(void)
{
    if (!test_data_dir()) SKIP("no ../shared/data");
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *files[] = {"bunny-disk3.obj", "torusknot4.off", "bunny-octa6.off", NULL};
    int done = 0;
    for (int i = 0; files[i]; i++) {
        char path[512];
        test_data_path(path, sizeof path, files[i]);
        tu_membuf srm = {0};
        int rc = tu_import_file(ctx, path, &srm);
        if (rc == -1) continue;
        CHECK_MSG(rc == SRS_OK, "%s: %s", files[i], srs_ctx_message(ctx));
        srs_file *f = rc ? NULL : tu_open_membuf(ctx, &srm);
        const srs_basemesh *m = f ? srs_file_mesh(f) : NULL;
        if (m) {
            size_t bytes = conn_round_trip(ctx, files[i], m->nv, m->nf, m->fv);
            report(files[i], m->nf, bytes);
            if (m->nf >= 100)
                CHECK_MSG(8.0 * (double)bytes <= 3.0 * m->nf, "%s: %.2f bits per face", files[i],
                          8.0 * (double)bytes / m->nf);
            /* the section: exact faces in the input order, positions on the grid */
            srs_coefset cs;
            CHECK(srs_coefset_init(ctx, m->nv, m->nf, m->fv, m->pos, 1, &cs) == 0);
            uint8_t *sec = NULL;
            size_t len = 0;
            unsigned bits = 20;
            CHECK_MSG(srs_srz_base_encode(ctx, &cs, &bits, 1e-3, &sec, &len) == 0, "%s", srs_ctx_message(ctx));
            srs_basemesh out;
            srs_coefset dcs;
            memset(&dcs, 0, sizeof dcs);
            dcs.levels = 1;
            CHECK_MSG(srs_srz_base_decode(ctx, sec, len, m->nv, m->nf, &dcs, &out) == 0, "%s", srs_ctx_message(ctx));
            CHECK(out.nv == m->nv && out.nf == m->nf && !memcmp(out.fv, m->fv, 12 * (size_t)m->nf));
            double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, ext = 0, err = 0;
            for (uint32_t v = 0; v < m->nv; v++)
                for (int k = 0; k < 3; k++)
                    lo[k] = fmin(lo[k], m->pos[3 * v + k]), hi[k] = fmax(hi[k], m->pos[3 * v + k]);
            for (int k = 0; k < 3; k++) ext = fmax(ext, hi[k] - lo[k]);
            for (size_t j = 0; out.pos && j < 3 * (size_t)m->nv; j++) err = fmax(err, fabs(out.pos[j] - m->pos[j]));
            CHECK_MSG(out.pos && err <= ldexp(ext, -21) * (1 + 1e-9), "%s: position error %g", files[i], err);
            printf("  %-28s section %zu bytes at 20 bits: %.2f bits per vertex for positions and order\n", files[i],
                   len, 8.0 * (double)(len - bytes) / m->nv);
            srs_basemesh_free(ctx, &out);
            srs_free(ctx, sec);
            srs_coefset_free(ctx, &cs);
            done++;
        }
        if (f) srs_file_close(f);
        tu_membuf_free(&srm);
    }
    srs_ctx_free(ctx);
    if (!done) SKIP("no mesh of ../shared/data could be read");
}

static int cmpn(const double *x, const double *y, int n)
{
    for (int i = 0; i < n; i++)
        if (x[i] != y[i]) return x[i] < y[i] ? -1 : 1;
    return 0;
}
static int cmp3(const double *x, const double *y) { return cmpn(x, y, 3); }
static int cmp9(const void *a, const void *b) { return cmpn(a, b, 9); }

/* The triangles of M^N as position triples, each rotated to start at its
 * smallest corner, sorted: equal for two numberings of one mesh. */
static double *triangle_set(srs_file *f, uint64_t *nt)
{
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned L = srs_file_desc(f)->levels;
    uint64_t nrec = 0;
    double *x = tu_read_all_records(f, &nrec);
    *nt = (uint64_t)m->nf << (2 * L);
    double *t = malloc(72 * (size_t)*nt);
    uint32_t tri[3];
    srs_face_iter it;
    memset(&it, 0, sizeof it);
    uint64_t k = 0;
    while (x && k < *nt && srs_level_faces_next(m, L, &it, tri, 1) == 1) {
        int r = 0;
        for (int c = 1; c < 3; c++)
            if (cmp3(x + 3 * (size_t)tri[c], x + 3 * (size_t)tri[r]) < 0) r = c;
        for (int c = 0; c < 3; c++) memcpy(t + 9 * k + 3 * c, x + 3 * (size_t)tri[(r + c) % 3], 24);
        k++;
    }
    free(x);
    if (k != *nt) { free(t); return NULL; }
    qsort(t, *nt, 72, cmp9);
    return t;
}

/* Relabelled to the traversal order, a geometry file is the same mesh
 * (same triangles, positions bit for bit), relabelling it again changes
 * nothing, and its base section spends nothing on the order. */
static void check_relabel(srs_ctx *ctx, const char *name, const tu_membuf *srm)
{
    tu_membuf r1 = {0}, r2 = {0}, z0 = {0}, z1 = {0};
    srs_file *in = tu_open_membuf(ctx, srm);
    CHECK(in != NULL);
    if (!in) return;
    CHECK_MSG(srs_geometry_relabel(ctx, in, tu_membuf_sink(&r1)) == 0, "%s: %s", name, srs_ctx_message(ctx));
    srs_file *f1 = tu_open_membuf(ctx, &r1);
    CHECK(f1 != NULL);
    if (f1) {
        CHECK(srs_geometry_relabel(ctx, f1, tu_membuf_sink(&r2)) == 0);
        CHECK_MSG(r2.len == r1.len && !memcmp(r1.data, r2.data, r1.len), "%s: relabelling is not idempotent", name);
        uint64_t n0 = 0, n1 = 0;
        double *t0 = triangle_set(in, &n0), *t1 = triangle_set(f1, &n1);
        CHECK_MSG(t0 && t1 && n0 == n1 && !memcmp(t0, t1, 72 * (size_t)n0), "%s: relabelled mesh differs", name);
        free(t0), free(t1);
        /* the traversal of the relabelled base is the identity */
        const srs_basemesh *mr = srs_file_mesh(f1);
        uint32_t *fvn = malloc(12 * (size_t)mr->nf), *vmap = malloc(4 * (size_t)mr->nv), *fmap = malloc(4 * (size_t)mr->nf);
        uint8_t *frot = malloc(mr->nf);
        srs_rc_enc e;
        srs_rc_enc_init(&e, ctx, SIZE_MAX);
        srs_bio be = {1, &e, NULL, 0};
        CHECK(srs_basecode_conn(ctx, &be, mr, mr->nv, mr->nf, fvn, vmap, fmap, frot) == 0);
        int ident = !memcmp(fvn, mr->fv, 12 * (size_t)mr->nf);
        for (uint32_t i = 0; i < mr->nv; i++) ident &= vmap[i] == i;
        for (uint32_t i = 0; i < mr->nf; i++) ident &= fmap[i] == i && frot[i] == 0;
        CHECK_MSG(ident, "%s: relabelled base is not in traversal order", name);
        srs_rc_enc_free(&e);
        free(fvn), free(vmap), free(fmap), free(frot);
        srs_encode_report e0, e1;
        CHECK(srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, NULL, tu_membuf_sink(&z0), &e0) == 0);
        CHECK(srs_codec_encode_file(ctx, f1, SRS_SCHEME_CLASSICAL, NULL, tu_membuf_sink(&z1), &e1) == 0);
        /* the decoder's base is the relabelled one, exactly */
        srs_coefset out;
        CHECK(srs_codec_decode(ctx, z1.data, z1.len, NULL, &out, NULL) == 0);
        const srs_basemesh *m1 = srs_file_mesh(f1);
        CHECK(out.base.nv == m1->nv && out.base.nf == m1->nf && !memcmp(out.base.fv, m1->fv, 12 * (size_t)m1->nf));
        srs_coefset_free(ctx, &out);
        printf("  %-28s base section %llu bytes in the input order, %llu relabelled\n", name,
               (unsigned long long)e0.base_bytes, (unsigned long long)e1.base_bytes);
        CHECK(e1.base_bytes <= e0.base_bytes);
        srs_file_close(f1);
    }
    srs_file_close(in);
    tu_membuf_free(&r1), tu_membuf_free(&r2), tu_membuf_free(&z0), tu_membuf_free(&z1);
}

static void test_relabel(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"disk", "torus", "bipyramid:7", NULL};
    for (int i = 0; bases[i]; i++) {
        srs_gen_params gp;
        tu_gen_displaced(&gp, bases[i], 3, SRS_REFINE_BUTTERFLY, 5);
        if (i == 1) gp.scalar = 4, gp.zstd_level = 3, gp.faces_per_block = 2; /* float32, blocks, zstd */
        tu_membuf srm = {0};
        CHECK(srs_gen_write(ctx, &gp, tu_membuf_sink(&srm)) == 0);
        check_relabel(ctx, bases[i], &srm);
        tu_membuf_free(&srm);
    }
    const char *files[] = {"bunny-disk3.obj", "torusknot4.off", NULL};
    for (int i = 0; test_data_dir() && files[i]; i++) {
        char path[512];
        test_data_path(path, sizeof path, files[i]);
        tu_membuf srm = {0};
        if (tu_import_file(ctx, path, &srm) == SRS_OK) check_relabel(ctx, files[i], &srm);
        tu_membuf_free(&srm);
    }
    srs_ctx_free(ctx);
}

/* The whole section from damaged bytes: an error or a valid mesh, never a
 * crash or a read out of bounds (ASan build); every shorter prefix is an
 * error. */
static void test_section_damage(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *bases[] = {"disk", "torus", "octahedron", NULL};
    for (int i = 0; bases[i]; i++) {
        srs_basemesh m;
        CHECK(tu_builtin_mesh(ctx, bases[i], &m) == 0);
        srs_coefset cs;
        CHECK(srs_coefset_init(ctx, m.nv, m.nf, m.fv, m.pos, 2, &cs) == 0);
        uint8_t *sec = NULL;
        size_t len = 0;
        unsigned bits = SRS_CODEC_BASE_AUTO;
        CHECK(srs_srz_base_encode(ctx, &cs, &bits, 1e-4, &sec, &len) == 0);
        uint64_t seed = 11;
        int errors = 0;
        for (int trial = 0; trial < 200; trial++) {
            uint8_t *x = malloc(len);
            memcpy(x, sec, len);
            for (int k = 0; k < 1 + trial % 3; k++) x[tu_rand(&seed) % len] ^= (uint8_t)(1 + tu_rand(&seed) % 255);
            srs_coefset dcs;
            memset(&dcs, 0, sizeof dcs);
            dcs.levels = 2;
            srs_basemesh out;
            int rc = srs_srz_base_decode(ctx, x, len, m.nv, m.nf, &dcs, &out);
            if (rc) {
                errors++;
                CHECK(rc == SRS_E_FORMAT || rc == SRS_E_TOPOLOGY);
                CHECK(out.nv == 0 && out.fv == NULL);
            } else {
                CHECK(out.nv == m.nv && out.nf == m.nf && out.pos);
            }
            srs_basemesh_free(ctx, &out);
            free(x);
        }
        CHECK(errors > 0);
        for (size_t cut = 0; cut < len; cut++) {
            srs_coefset dcs;
            memset(&dcs, 0, sizeof dcs);
            dcs.levels = 2;
            srs_basemesh out;
            CHECK(srs_srz_base_decode(ctx, sec, cut, m.nv, m.nf, &dcs, &out) == SRS_E_FORMAT);
        }
        srs_free(ctx, sec);
        srs_coefset_free(ctx, &cs);
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_generated);
    RUN(test_order);
    RUN(test_shared);
    RUN(test_section_damage);
    RUN(test_relabel);
    return test_summary();
}
