/* test_region.c -- decoding a region of a .srz (decode --box): the patches
 * of the selected base faces equal those of the whole decode, from only
 * the blocks the region needs; on generated meshes, a large synthetic
 * torus base split into many blocks, prefixes, and bad boxes. */
#include "coder/codec.h"
#include "coder/region.h"
#include "coder/zerotree.h"
#include "faults.h"
#include "pass/lift.h"
#include "testutil.h"
#include "topo_meshes.h"
#include "util.h"

#include <math.h>

/* The whole decode as a flat mesh (srs_codec_decode_mesh's order). */
static int whole_mesh(srs_ctx *ctx, const tu_membuf *srz, uint64_t bytes, srs_flatmesh *m)
{
    tu_membuf g = {0};
    srs_decode_opts o = {.max_bytes = bytes};
    int rc = srs_codec_decode_geometry(ctx, srz->data, srz->len, &o, SRS_CODEC_FINEST, 8, tu_membuf_sink(&g), NULL);
    srs_file *f = rc ? NULL : tu_open_membuf(ctx, &g);
    if (!rc) rc = f ? srs_file_flatmesh(ctx, f, srs_file_desc(f)->levels, m) : SRS_E_IO;
    srs_file_close(f);
    tu_membuf_free(&g);
    return rc;
}

typedef struct {
    uint32_t faces, blocks_read, blocks;
    uint64_t bytes_read, total;
} region_seen;

/* Decodes box of the first `bytes` bytes (0: all) and checks it against
 * the whole decode w of the same bytes: every vertex within 1e-12 of the
 * diagonal (and in fact bitwise), the triangles those of the selected
 * patches, 4^N per face. */
static region_seen check_box(srs_ctx *ctx, const tu_membuf *srz, uint64_t bytes, const srs_flatmesh *w,
                             const double box[6], double diag, const char *what)
{
    region_seen seen = {0, 0, 0, 0, 0};
    srs_decode_opts o = {.max_bytes = bytes, .box = box};
    srs_flatmesh r;
    uint64_t *vid = NULL;
    srs_decode_report rep;
    int rc = srs_codec_decode_region(ctx, srz->data, srz->len, &o, SRS_CODEC_FINEST, &r, &vid, &rep);
    CHECK_MSG(rc == 0, "%s: %s", what, srs_ctx_message(ctx));
    if (rc) return seen;
    /* the faces: a region face count times 4^N triangles */
    unsigned n = rep.levels;
    uint64_t nf0 = w->nf >> (2 * n);
    CHECK_MSG(r.nf == ((uint64_t)rep.region_faces << (2 * n)), "%s: %llu triangles for %u faces", what,
              (unsigned long long)r.nf, rep.region_faces);
    double worst = 0;
    int bitwise = 1, ids_ok = 1;
    for (uint64_t v = 0; v < r.nv; v++) {
        if (vid[v] >= w->nv || (v && vid[v] <= vid[v - 1])) { ids_ok = 0; break; }
        for (int k = 0; k < 3; k++) {
            double d = fabs(r.pos[3 * v + k] - w->pos[3 * vid[v] + k]);
            if (d > worst) worst = d;
            if (r.pos[3 * v + k] != w->pos[3 * vid[v] + k]) bitwise = 0;
        }
    }
    CHECK_MSG(ids_ok, "%s: vertex ids not increasing within the whole mesh", what);
    CHECK_MSG(worst <= 1e-12 * diag, "%s: a vertex %g (%.3g of the diagonal) from the whole decode", what, worst,
              worst / diag);
    CHECK_MSG(bitwise, "%s: not bitwise the whole decode (worst %g)", what, worst);
    /* the triangles are those of the selected patches, in order */
    uint64_t t = 0;
    int tri_ok = ids_ok;
    for (uint64_t f = 0; f < nf0 && tri_ok; f++) {
        uint64_t per_f = (uint64_t)1 << (2 * n);
        const uint32_t *wt = w->tri + 3 * f * per_f;
        if (t < r.nf && vid[r.tri[3 * t]] == wt[0] && vid[r.tri[3 * t + 1]] == wt[1] &&
            vid[r.tri[3 * t + 2]] == wt[2]) {
            for (uint64_t i = 0; i < 3 * per_f && tri_ok; i++)
                if (t * 3 + i >= 3 * r.nf || vid[r.tri[3 * t + i]] != wt[i]) tri_ok = 0;
            t += per_f;
        }
    }
    CHECK_MSG(tri_ok && t == r.nf, "%s: the triangles are not the selected patches' (%llu of %llu)", what,
              (unsigned long long)t, (unsigned long long)r.nf);
    CHECK(rep.blocks_read <= rep.blocks);
    CHECK(rep.bytes_read <= rep.header_bytes + rep.base_bytes + rep.payload_used);
    CHECK(rep.bytes_read >= rep.header_bytes + rep.base_bytes);
    if (rep.region_faces == 0) {
        CHECK_MSG(rep.blocks_read == 0 && r.nv == 0, "%s: an empty region read %u blocks", what, rep.blocks_read);
    }
    seen.faces = rep.region_faces;
    seen.blocks_read = rep.blocks_read;
    seen.blocks = rep.blocks;
    seen.bytes_read = rep.bytes_read;
    seen.total = rep.header_bytes + rep.base_bytes + rep.payload_used;
    srs_free(ctx, vid);
    srs_flatmesh_free(ctx, &r);
    return seen;
}

static void bbox(const srs_flatmesh *m, double lo[3], double hi[3])
{
    for (int k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
    for (uint64_t v = 0; v < m->nv; v++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], m->pos[3 * v + k]);
            hi[k] = fmax(hi[k], m->pos[3 * v + k]);
        }
}

/* Boxes on stream srz (base faces nf0, base positions of M^N size in pos0
 * with the face list fv0): everything, nothing, small boxes around each of
 * a few base vertices, an edge midpoint (two faces or more), a corner
 * region, and each again on a prefix. Returns the smallest fraction of
 * bytes a one-face-neighbourhood box read. */
static double check_stream(srs_ctx *ctx, const tu_membuf *srz, const srs_basemesh *base, unsigned levels,
                           const char *name)
{
    srs_flatmesh w;
    int rc = whole_mesh(ctx, srz, 0, &w);
    CHECK_MSG(rc == 0, "%s: %s", name, srs_ctx_message(ctx));
    if (rc) return 1;
    double lo[3], hi[3];
    bbox(&w, lo, hi);
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));
    char what[128];
    double all[6] = {-INFINITY, -INFINITY, -INFINITY, INFINITY, INFINITY, INFINITY};
    snprintf(what, sizeof what, "%s, everything", name);
    region_seen s = check_box(ctx, srz, 0, &w, all, diag, what);
    CHECK_MSG(s.faces == base->nf && s.blocks_read == s.blocks && s.bytes_read == s.total && s.total == srz->len,
              "%s: %u faces, %u of %u blocks, %llu of %llu bytes", what, s.faces, s.blocks_read, s.blocks,
              (unsigned long long)s.bytes_read, (unsigned long long)s.total);
    double none[6] = {hi[0] + diag, hi[1] + diag, hi[2] + diag, hi[0] + 2 * diag, hi[1] + 2 * diag, hi[2] + 2 * diag};
    snprintf(what, sizeof what, "%s, empty", name);
    s = check_box(ctx, srz, 0, &w, none, diag, what);
    CHECK_MSG(s.faces == 0 && s.blocks_read == 0, "%s: %u faces, %u blocks", what, s.faces, s.blocks_read);
    double best = 1;
    const double scale = ldexp(1.0, -(int)levels), eps = 1e-3 * diag;
    /* at a base vertex, at an edge's midpoint (the box crosses the edge) */
    for (uint32_t i = 0; i < 6 && i < base->ne; i++) {
        uint32_t h = base->edge_he[(uint32_t)((uint64_t)i * base->ne / 6)];
        const double *a = base->pos + 3 * (size_t)srs_he_from(base, h), *b = base->pos + 3 * (size_t)srs_he_to(base, h);
        double box[6];
        for (int k = 0; k < 3; k++) {
            double c = i & 1 ? 0.5 * (a[k] + b[k]) * scale : a[k] * scale;
            box[k] = c - eps;
            box[k + 3] = c + eps;
        }
        snprintf(what, sizeof what, "%s, box %u (%s)", name, i, i & 1 ? "across an edge" : "at a vertex");
        s = check_box(ctx, srz, 0, &w, box, diag, what);
        CHECK_MSG(s.faces >= (i & 1 ? 2u - (base->he_opp[h] == SRS_NONE) : 1u), "%s: %u faces", what, s.faces);
        if (s.total) best = fmin(best, (double)s.bytes_read / (double)s.total);
        /* the same box on a prefix: the whole decode of that prefix */
        uint64_t half = srz->len / 2 + 7;
        srs_flatmesh wp;
        if (whole_mesh(ctx, srz, half, &wp) == 0) {
            snprintf(what, sizeof what, "%s, box %u, %llu-byte prefix", name, i, (unsigned long long)half);
            check_box(ctx, srz, half, &wp, box, diag, what);
            srs_flatmesh_free(ctx, &wp);
        } else {
            CHECK_MSG(0, "%s: prefix: %s", name, srs_ctx_message(ctx));
        }
    }
    /* a box of a quarter of the bounding box */
    double q[6] = {lo[0], lo[1], lo[2], 0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), hi[2]};
    snprintf(what, sizeof what, "%s, a quarter", name);
    check_box(ctx, srz, 0, &w, q, diag, what);
    srs_flatmesh_free(ctx, &w);
    return best;
}

/* gen -> encode (small blocks, so that a region has blocks to skip) -> boxes. */
static void check_gen(const char *base, unsigned levels, uint32_t block)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params gp;
    tu_gen_displaced(&gp, base, levels, SRS_REFINE_LINEAR, 3);
    tu_membuf srm = {0}, srz = {0};
    CHECK_MSG(srs_gen_write(ctx, &gp, tu_membuf_sink(&srm)) == 0, "%s", srs_ctx_message(ctx));
    srs_file *in = tu_open_membuf(ctx, &srm);
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    eo.block_coefs = block;
    srs_encode_report er;
    int rc = in ? srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, &eo, tu_membuf_sink(&srz), &er) : SRS_E_IO;
    CHECK_MSG(rc == 0, "%s: %s", base, srs_ctx_message(ctx));
    srs_coefset cs;
    if (!rc && srs_codec_decode(ctx, srz.data, srz.len, NULL, &cs, NULL) == 0) {
        char name[64];
        snprintf(name, sizeof name, "%s, %u levels, %u blocks", base, levels, er.blocks);
        double best = check_stream(ctx, &srz, &cs.base, cs.levels, name);
        printf("  %s: a small box read %.1f %% of the stream at least\n", name, 100 * best);
        srs_coefset_free(ctx, &cs);
    }
    srs_file_close(in);
    tu_membuf_free(&srm);
    tu_membuf_free(&srz);
    srs_ctx_free(ctx);
}

static void test_gen_octahedron(void) { check_gen("octahedron", 6, 2048); }
static void test_gen_disk(void) { check_gen("disk", 5, 1024); }
static void test_gen_torus(void) { check_gen("torus", 5, 1024); }
static void test_gen_one_block(void) { check_gen("icosahedron", 4, 0); }
/* blocks deep in the trees: the coarse levels in the top block, the
 * blocks' fine levels one ring around the region */
static void test_gen_deep_blocks(void)
{
    check_gen("icosahedron", 5, 8);
    check_gen("octahedron", 6, 8);
    check_gen("disk", 5, 8);
}

/* A 40 x 20 torus base (1600 faces; open: a cylinder, 40 x 20 quads, with
 * boundary vertices of valence 3 and 4) with random coefficients, in
 * blocks of about `block` coefficients: a region far from most of it
 * reads a small part of the stream. */
static void check_large_base(int open, uint32_t block)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    static uint32_t fv[3 * TM_MAX_F];
    uint32_t nv, nf = open ? tm_cylinder(fv, &nv, 40, 20) : tm_torus(fv, &nv, 40, 20);
    const unsigned levels = 3;
    double *pos = malloc(3 * sizeof(double) * nv);
    for (uint32_t i = 0; i < (open ? 41u : 40u); i++)
        for (uint32_t j = 0; j < 20; j++) {
            double a = 2 * M_PI * i / 40, b = 2 * M_PI * j / 20, r = 3 + cos(b);
            double *p = pos + 3 * (i * 20 + j);
            p[0] = ldexp(open ? cos(b) : r * cos(a), (int)levels);
            p[1] = ldexp(open ? sin(b) : r * sin(a), (int)levels);
            p[2] = ldexp(open ? 0.3 * i : sin(b), (int)levels);
        }
    srs_coefset cs;
    int rc = srs_coefset_init(ctx, nv, nf, fv, pos, levels, &cs);
    free(pos);
    CHECK_MSG(rc == 0, "%s", srs_ctx_message(ctx));
    if (rc) { srs_ctx_free(ctx); return; }
    srs_lift_params lp = srs_lift_classical();
    for (unsigned l = 1; l <= levels; l++) {
        cs.nparams[l] = SRS_LIFT_NPARAMS;
        srs_lift_params_pack(&lp, cs.params[l]);
        uint64_t n = srs_level_new_count(&cs.base, l), seed = 77 + l;
        for (uint64_t i = 0; i < 3 * n; i++)
            cs.coef[l][i] = ldexp(0.02, (int)levels - 2 * (int)l) * ((double)(tu_rand(&seed) % 2001) / 1000.0 - 1);
    }
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    eo.q = 1e-4;
    eo.block_coefs = block;
    tu_membuf srz = {0};
    srs_encode_report er;
    rc = srs_codec_encode(ctx, &cs, &eo, tu_membuf_sink(&srz), &er);
    CHECK_MSG(rc == 0, "%s", srs_ctx_message(ctx));
    if (!rc) {
        char name[64];
        snprintf(name, sizeof name, "%s 40x20, %u blocks split at level %u", open ? "cylinder" : "torus", er.blocks,
                 er.split);
        double best = check_stream(ctx, &srz, &cs.base, levels, name);
        printf("  %s: a small box read %.1f %% of the stream at least\n", name, 100 * best);
        CHECK_MSG(best < 0.5, "%s: a small box read %.1f %% of the stream", name, 100 * best);
    }
    tu_membuf_free(&srz);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

static void test_large_base(void) { check_large_base(0, 256); }
static void test_large_base_split(void) { check_large_base(0, 8); }
static void test_large_open(void) { check_large_base(1, 64); }

/* The meshes of ../shared/data in blocks of several sizes: the bytes a
 * cube of side s x the diagonal reads, centred on base vertices (M^0 at
 * the size of the input), against the stream; every region checked. */
static void test_shared_blocks(void)
{
    if (!test_data_dir()) SKIP("no ../shared/data");
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *files[] = {"bunny-disk3.obj", "bunny-octa6.off", "torusknot4.off"};
    const uint32_t sizes[] = {0, 4096, 1024, 256};
    const double sides[] = {0.05, 0.1, 0.2};
    printf("  mesh             block  blocks   bytes | side 0.05: faces read | 0.1: faces read | 0.2: faces read\n");
    for (int fi = 0; fi < 3; fi++) {
        char path[512];
        test_data_path(path, sizeof path, files[fi]);
        tu_membuf srm = {0};
        if (tu_import_file(ctx, path, &srm) != SRS_OK) { CHECK_MSG(0, "%s: %s", files[fi], srs_ctx_message(ctx)); continue; }
        srs_file *in = tu_open_membuf(ctx, &srm);
        for (int si = 0; in && si < 4; si++) {
            srs_encode_opts eo;
            srs_encode_defaults(&eo);
            eo.block_coefs = sizes[si];
            tu_membuf srz = {0};
            srs_encode_report er;
            int rc = srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, &eo, tu_membuf_sink(&srz), &er);
            CHECK_MSG(rc == 0, "%s: %s", files[fi], srs_ctx_message(ctx));
            srs_coefset cs;
            srs_flatmesh w;
            if (rc || srs_codec_decode(ctx, srz.data, srz.len, NULL, &cs, NULL)) { tu_membuf_free(&srz); continue; }
            if (whole_mesh(ctx, &srz, 0, &w)) { CHECK(0); srs_coefset_free(ctx, &cs); tu_membuf_free(&srz); continue; }
            double lo[3], hi[3];
            bbox(&w, lo, hi);
            double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                               (hi[2] - lo[2]) * (hi[2] - lo[2]));
            printf("  %-16s %5u %7u %7zu", files[fi], sizes[si] ? sizes[si] : SRS_CODEC_BLOCK_COEFS, er.blocks,
                   (size_t)srz.len);
            for (int di = 0; di < 3; di++) {
                double faces = 0, read = 0;
                const int centres = 4;
                for (int c = 0; c < centres; c++) {
                    const double *v = cs.base.pos + 3 * (size_t)((uint64_t)c * cs.base.nv / centres);
                    double box[6];
                    for (int k = 0; k < 3; k++) {
                        double x = ldexp(v[k], -(int)cs.levels);
                        box[k] = x - 0.5 * sides[di] * diag;
                        box[k + 3] = x + 0.5 * sides[di] * diag;
                    }
                    char what[96];
                    snprintf(what, sizeof what, "%s, blocks of %u, box %d/%d", files[fi], sizes[si], di, c);
                    region_seen r = check_box(ctx, &srz, 0, &w, box, diag, what);
                    faces += r.faces;
                    read += r.total ? (double)r.bytes_read / (double)r.total : 0;
                }
                printf(" | %5.1f %5.1f %%", faces / centres, 100 * read / centres);
            }
            printf("\n");
            srs_flatmesh_free(ctx, &w);
            srs_coefset_free(ctx, &cs);
            tu_membuf_free(&srz);
        }
        srs_file_close(in);
        tu_membuf_free(&srm);
    }
    srs_ctx_free(ctx);
}

/* The coefficient set of a 30 x 8 torus base with `levels` levels, its
 * positions scaled by 2^levels; its faces in fv[0 .. 3 * *nf). */
static int torus_coefset(srs_ctx *ctx, unsigned levels, srs_coefset *cs, uint32_t fv[3 * TM_MAX_F], uint32_t *nf)
{
    uint32_t nv;
    *nf = tm_torus(fv, &nv, 30, 8);
    double *pos = malloc(3 * sizeof(double) * nv);
    if (!pos) return SRS_E_NOMEM;
    for (uint32_t i = 0; i < 30; i++)
        for (uint32_t j = 0; j < 8; j++) {
            double u = 2 * M_PI * i / 30, v = 2 * M_PI * j / 8, r = 3 + cos(v);
            double *p = pos + 3 * (i * 8 + j);
            p[0] = ldexp(r * cos(u), (int)levels);
            p[1] = ldexp(r * sin(u), (int)levels);
            p[2] = ldexp(sin(v), (int)levels);
        }
    int rc = srs_coefset_init(ctx, nv, *nf, fv, pos, levels, cs);
    free(pos);
    return rc;
}

/* Every allocation of a region decode failing in turn: SRS_E_NOMEM and
 * nothing leaked; the first run that meets no failure gives the region. */
static void test_alloc_failures(void)
{
    tf_alloc a;
    tf_alloc_init(&a);
    srs_ctx *ctx = tf_ctx(&a);
    const unsigned levels = 2;
    static uint32_t fv[3 * TM_MAX_F];
    uint32_t nf;
    srs_coefset cs;
    int rc = torus_coefset(ctx, levels, &cs, fv, &nf);
    CHECK(rc == 0);
    srs_lift_params lp = srs_lift_classical();
    for (unsigned l = 1; !rc && l <= levels; l++) {
        cs.nparams[l] = SRS_LIFT_NPARAMS;
        srs_lift_params_pack(&lp, cs.params[l]);
        uint64_t n = srs_level_new_count(&cs.base, l), seed = 5 + l;
        for (uint64_t i = 0; i < 3 * n; i++) cs.coef[l][i] = 0.01 * ((double)(tu_rand(&seed) % 201) / 100.0 - 1);
    }
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    eo.q = 1e-4;
    eo.block_coefs = 16;
    tu_membuf srz = {0};
    srs_encode_report er;
    CHECK(!rc && srs_codec_encode(ctx, &cs, &eo, tu_membuf_sink(&srz), &er) == 0);
    const double *c = cs.base.pos;
    double box[6] = {ldexp(c[0], -(int)levels), ldexp(c[1], -(int)levels), ldexp(c[2], -(int)levels), 0, 0, 0};
    for (int k = 0; k < 3; k++) { box[k + 3] = box[k] + 0.01; box[k] -= 0.01; }
    srs_decode_opts o = {.box = box};
    srs_flatmesh ref;
    CHECK(srs_codec_decode_region(ctx, srz.data, srz.len, &o, SRS_CODEC_FINEST, &ref, NULL, NULL) == 0);
    int failures = 0, done = 0;
    for (uint64_t k = 1; k < 5000 && !done; k++) {
        srs_flatmesh m;
        uint64_t *vid = NULL;
        srs_decode_report rep;
        tf_alloc_arm(&a, k, 0);
        rc = srs_codec_decode_region(ctx, srz.data, srz.len, &o, SRS_CODEC_FINEST, &m, &vid, &rep);
        int failed = a.failures > 0;
        tf_alloc_arm(&a, 0, 0);
        if (failed && rc) {
            CHECK_MSG(rc == SRS_E_NOMEM || rc == SRS_E_TOPOLOGY, "allocation %llu: %d", (unsigned long long)k, rc);
            CHECK(m.pos == NULL && vid == NULL);
            failures++;
        } else if (failed) { /* a failure some part recovers from (a store going to a file) */
            CHECK(m.nv == ref.nv && m.nf == ref.nf && !memcmp(m.pos, ref.pos, 3 * m.nv * sizeof *m.pos) &&
                  !memcmp(m.tri, ref.tri, 3 * m.nf * sizeof *m.tri));
        } else {
            CHECK_MSG(rc == 0, "%s", srs_ctx_message(ctx));
            CHECK_MSG(rep.region_faces > 0 && rep.blocks_read < rep.blocks && m.nf == (uint64_t)rep.region_faces << 4,
                      "%u faces, %u of %u blocks, %llu triangles", rep.region_faces, rep.blocks_read, rep.blocks,
                      (unsigned long long)m.nf);
            done = 1;
        }
        if (rc == 0) {
            srs_flatmesh_free(ctx, &m);
            srs_free(ctx, vid);
        }
    }
    CHECK_MSG(done && failures > 20, "%d failures, done %d", failures, done);
    srs_flatmesh_free(ctx, &ref);
    tu_membuf_free(&srz);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
    CHECK_MSG(a.live_blocks == 0, "%llu blocks leaked", (unsigned long long)a.live_blocks);
    tf_alloc_done(&a);
}

/* Bad boxes and a missing one. */
static void test_bad_box(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params gp;
    tu_gen_params(&gp, "octahedron", 3);
    tu_membuf srm = {0}, srz = {0};
    CHECK(srs_gen_write(ctx, &gp, tu_membuf_sink(&srm)) == 0);
    srs_file *in = tu_open_membuf(ctx, &srm);
    CHECK(in && srs_codec_encode_file(ctx, in, SRS_SCHEME_CLASSICAL, NULL, tu_membuf_sink(&srz), NULL) == 0);
    srs_flatmesh m;
    double inv[6] = {1, 0, 0, 0, 1, 1}, nan6[6] = {0, 0, 0, 1, NAN, 1};
    srs_decode_opts o = {.box = inv};
    CHECK(srs_codec_decode_region(ctx, srz.data, srz.len, &o, SRS_CODEC_FINEST, &m, NULL, NULL) == SRS_E_ARG);
    o.box = nan6;
    CHECK(srs_codec_decode_region(ctx, srz.data, srz.len, &o, SRS_CODEC_FINEST, &m, NULL, NULL) == SRS_E_ARG);
    o.box = NULL;
    CHECK(srs_codec_decode_region(ctx, srz.data, srz.len, &o, SRS_CODEC_FINEST, &m, NULL, NULL) == SRS_E_ARG);
    CHECK(m.nv == 0 && m.pos == NULL);
    /* a region of a damaged stream: header damage is still found */
    double all[6] = {-1e9, -1e9, -1e9, 1e9, 1e9, 1e9};
    o.box = all;
    srz.data[20] ^= 1;
    CHECK(srs_codec_decode_region(ctx, srz.data, srz.len, &o, SRS_CODEC_FINEST, &m, NULL, NULL) == SRS_E_CHECKSUM);
    srs_file_close(in);
    tu_membuf_free(&srm);
    tu_membuf_free(&srz);
    srs_ctx_free(ctx);
}

/* The rings a coefficient reaches, measured: on a 30 x 8 torus base with
 * random coefficients, one interior coefficient of face g raised by 1 per
 * level; the base faces whose patch vertices change are at most
 * srs_region_rings(j) rings from g (the bound of CODER.md §8.5). */
static void test_reach(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const unsigned levels = 4;
    static uint32_t fv[3 * TM_MAX_F];
    uint32_t nf;
    srs_coefset cs;
    int rc = torus_coefset(ctx, levels, &cs, fv, &nf);
    CHECK(rc == 0);
    if (rc) { srs_ctx_free(ctx); return; }
    srs_lift_params lp = srs_lift_classical();
    for (unsigned l = 1; l <= levels; l++) {
        cs.nparams[l] = SRS_LIFT_NPARAMS;
        srs_lift_params_pack(&lp, cs.params[l]);
        uint64_t n = srs_level_new_count(&cs.base, l), seed = 11 + l;
        for (uint64_t i = 0; i < 3 * n; i++)
            cs.coef[l][i] = ldexp(0.02, (int)levels - 2 * (int)l) * ((double)(tu_rand(&seed) % 2001) / 1000.0 - 1);
    }
    /* ring distances from g over shared vertices */
    const uint32_t g = 15 * 16 + 7;
    uint32_t dist[480];
    for (uint32_t f = 0; f < nf; f++) dist[f] = f == g ? 0 : UINT32_MAX;
    for (uint32_t r = 0; r < nf; r++) {
        int changed = 0;
        for (uint32_t f = 0; f < nf; f++)
            for (uint32_t h = 0; h < nf; h++) {
                if (dist[h] != r || dist[f] <= r + 1) continue;
                for (int a = 0; a < 9; a++)
                    if (fv[3 * f + a / 3] == fv[3 * h + a % 3]) { dist[f] = r + 1; changed = 1; break; }
            }
        if (!changed) break;
    }
    srs_encode_opts eo;
    srs_encode_defaults(&eo);
    eo.q = 1e-9;
    eo.base_bits = 0;
    srs_flatmesh w[2];
    memset(w, 0, sizeof w);
    for (unsigned j = 0; j <= levels; j++) {
        uint64_t r = srs_patch_level_start(&cs.base, j ? j : 1, g) + srs_patch_level_count(&cs.base, j ? j : 1, g) - 1;
        for (int k = 0; j && k < 3; k++) cs.coef[j][3 * r + k] += 1.0; /* j = 0: the reference */
        tu_membuf srz = {0};
        rc = srs_codec_encode(ctx, &cs, &eo, tu_membuf_sink(&srz), NULL);
        if (!rc) rc = whole_mesh(ctx, &srz, 0, &w[j ? 1 : 0]);
        tu_membuf_free(&srz);
        for (int k = 0; j && k < 3; k++) cs.coef[j][3 * r + k] -= 1.0;
        CHECK_MSG(rc == 0, "%s", srs_ctx_message(ctx));
        if (rc) break;
        if (!j) continue;
        uint64_t per = (uint64_t)1 << (2 * levels);
        uint32_t reach = 0, moved = 0;
        for (uint64_t t = 0; t < w[0].nf; t++)
            for (int k = 0; k < 9; k++) {
                uint32_t v = w[0].tri[3 * t + k / 3];
                if (w[1].pos[3 * v + k % 3] != w[0].pos[3 * v + k % 3]) {
                    moved = 1;
                    if (dist[t / per] > reach) reach = dist[t / per];
                }
            }
        printf("  level %u: a coefficient moves vertices %u rings away (bound %u)\n", j, reach,
               srs_region_rings(j));
        CHECK_MSG(moved && reach <= srs_region_rings(j), "level %u: %u rings", j, reach);
        srs_flatmesh_free(ctx, &w[1]);
    }
    srs_flatmesh_free(ctx, &w[0]);
    srs_coefset_free(ctx, &cs);
    srs_ctx_free(ctx);
}

/* The reach: every level at least one ring, coarser levels more. */
static void test_rings(void)
{
    CHECK(srs_region_rings(1) == 6 && srs_region_rings(2) == 3 && srs_region_rings(3) == 2);
    for (unsigned j = 1; j < 40; j++) CHECK(srs_region_rings(j) >= 1 && srs_region_rings(j + 1) <= srs_region_rings(j));
    CHECK(srs_region_rings(30) == 1);
}

int main(void)
{
    RUN(test_rings);
    RUN(test_reach);
    RUN(test_bad_box);
    RUN(test_alloc_failures);
    RUN(test_gen_one_block);
    RUN(test_gen_octahedron);
    RUN(test_gen_disk);
    RUN(test_gen_torus);
    RUN(test_gen_deep_blocks);
    RUN(test_large_base);
    RUN(test_large_base_split);
    RUN(test_large_open);
    RUN(test_shared_blocks);
    return test_summary();
}
