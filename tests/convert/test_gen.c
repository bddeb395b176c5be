/* test_gen.c -- the generator (gen.h) and the patch file order (patchorder.h). */
#include "testutil.h"

#include "stencil/butterfly.h"
#include "container/container.h"
#include "convert/gen.h"
#include "convert/genbase.h"
#include "mesh/patchorder.h"
#include "util.h"

#include <fcntl.h>
#include <stdint.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *all_bases[] = {"tetrahedron", "octahedron", "icosahedron", "torus",
                                  "disk", "bipyramid:10", "bipyramid:3", NULL};

static srs_gen *make_gen(srs_ctx *ctx, const char *base, unsigned levels, int refine, uint64_t seed,
                         double amplitude)
{
    srs_gen_params p;
    srs_gen *g = NULL;
    tu_gen_params(&p, base, levels);
    p.refine = refine;
    p.seed = seed;
    p.amplitude = amplitude;
    int rc = srs_gen_create(ctx, &p, &g);
    if (rc) printf("  srs_gen_create(%s): %s\n", base, srs_ctx_message(ctx));
    return g;
}

/* ---- sinks ------------------------------------------------------------- */

typedef struct {
    tu_membuf b;   /* b.len counts every byte, also when not kept */
    uint64_t hash; /* FNV-1a over everything written, also when not kept */
    int keep;
} mem_sink;

static int mem_write(void *opaque, const void *data, size_t len)
{
    mem_sink *s = opaque;
    const unsigned char *d = data;
    for (size_t i = 0; i < len; i++) s->hash = (s->hash ^ d[i]) * 0x100000001B3ull;
    if (!s->keep) {
        s->b.len += len;
        return SRS_OK;
    }
    srs_sink k = tu_membuf_sink(&s->b);
    return k.write(k.opaque, data, len);
}

static mem_sink gen_to_memory(srs_ctx *ctx, const srs_gen_params *p, int keep, int *rc)
{
    mem_sink s = {{NULL, 0, 0}, 0xCBF29CE484222325ull, keep};
    srs_sink k = {mem_write, &s};
    *rc = srs_gen_write(ctx, p, k);
    return s;
}

/* Writes a generated file to a temporary path (caller unlinks). */
static int gen_to_file(srs_ctx *ctx, srs_gen *g, char path[64])
{
    strcpy(path, "/tmp/test_gen_XXXXXX");
    int fd = mkstemp(path);
    if (fd < 0) return -1;
    srs_fd_sink fs = {ctx, fd, 0};
    int rc = srs_gen_write_to(g, srs_sink_fd(&fs));
    close(fd);
    if (rc) printf("  srs_gen_write_to: %s\n", srs_ctx_message(ctx));
    return rc;
}

/* ---- file order -------------------------------------------------------- */

/* The enumeration visits every odd vertex of M^l once, at consecutive file
 * indices as layout.h's srs_gp_file_index computes them. */
static void test_patch_order_matches_layout(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int b = 0; all_bases[b]; b++) {
        srs_gen *g = make_gen(ctx, all_bases[b], 0, SRS_REFINE_LINEAR, 1, 0);
        CHECK(g != NULL);
        if (!g) continue;
        const srs_basemesh *m = srs_gen_mesh(g);
        for (unsigned l = 1; l <= 5; l++) {
            uint64_t total = srs_level_vertex_count(m, l), index = 0, bad = 0;
            unsigned char *seen = calloc(total, 1);
            srs_gp *pts = malloc(sizeof *pts * (size_t)srs_patch_level_count(m, l, 0));
            for (uint32_t f = 0; f < m->nf; f++) {
                uint64_t cnt = srs_patch_level_count(m, l, f);
                pts = realloc(pts, sizeof *pts * (size_t)cnt);
                CHECK(srs_patch_level_points(m, l, f, pts) == cnt);
                CHECK(srs_patch_level_start(m, l, f) == index);
                for (uint64_t i = 0; i < cnt; i++, index++) {
                    srs_gp p = pts[i];
                    uint64_t id = srs_gp_id(m, l, p);
                    if (p.f != f || p.u + p.v + p.w != (1u << l) || srs_gp_level(&p, l) != l ||
                        srs_gp_file_index(m, l, p) != index || id >= total || seen[id]++)
                        bad++;
                }
            }
            CHECK_MSG(bad == 0, "%s level %u: %llu bad points", all_bases[b], l,
                      (unsigned long long)bad);
            CHECK(index == srs_level_new_count(m, l));
            free(seen);
            free(pts);
        }
        srs_gen_free(g);
    }
    srs_ctx_free(ctx);
}

/* Small chunks give the same sequence as one call. */
static void test_patch_order_chunked(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen *g = make_gen(ctx, "disk", 0, SRS_REFINE_LINEAR, 1, 0);
    const srs_basemesh *m = srs_gen_mesh(g);
    unsigned l = 4;
    for (uint32_t f = 0; f < m->nf; f++) {
        uint64_t cnt = srs_patch_level_count(m, l, f);
        srs_gp all[512], part[7];
        CHECK(cnt <= 512);
        srs_patch_level_points(m, l, f, all);
        srs_porder it;
        srs_porder_init(&it, m, l, f);
        uint64_t k = 0;
        size_t got;
        while ((got = srs_porder_next(&it, part, 1 + f % 7)) > 0)
            for (size_t i = 0; i < got; i++, k++)
                CHECK(k < cnt && !memcmp(&part[i], &all[k], sizeof part[i]));
        CHECK(k == cnt);
    }
    srs_gen_free(g);
    srs_ctx_free(ctx);
}

/* ---- bases ------------------------------------------------------------- */

static void test_builtin_bases(void)
{
    static const struct {
        const char *name;
        uint32_t nv, nf, ne, maxval, loops;
        int genus;
    } want[] = {
        {"tetrahedron", 4, 4, 6, 3, 0, 0},   {"octahedron", 6, 8, 12, 4, 0, 0},
        {"icosahedron", 12, 20, 30, 5, 0, 0}, {"torus", 16, 32, 48, 6, 0, 1},
        {"disk", 16, 20, 35, 6, 1, 0},        {"bipyramid10", 12, 20, 30, 10, 0, 0},
        {"bipyramid:40", 42, 80, 120, 40, 0, 0},
    };
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        srs_gen *g = make_gen(ctx, want[i].name, 2, SRS_REFINE_LINEAR, 1, 0);
        CHECK_MSG(g != NULL, "%s", want[i].name);
        if (!g) continue;
        const srs_basemesh *m = srs_gen_mesh(g);
        CHECK_MSG(m->nv == want[i].nv && m->nf == want[i].nf && m->ne == want[i].ne, "%s: %u %u %u",
                  want[i].name, m->nv, m->nf, m->ne);
        CHECK_MSG(m->max_valence == want[i].maxval, "%s: max valence %u", want[i].name, m->max_valence);
        CHECK(m->boundary_loops == want[i].loops);
        CHECK_MSG(m->genus == want[i].genus, "%s: genus %d", want[i].name, m->genus);
        CHECK(m->components == 1);
        srs_gen_free(g);
    }
    /* the torus is all valence 6; the disk has a valence-5 centre and
     * boundary vertices of valence 3 and 4 */
    srs_gen *g = make_gen(ctx, "torus", 0, SRS_REFINE_LINEAR, 1, 0);
    for (uint32_t v = 0; v < 16; v++) CHECK(srs_gen_mesh(g)->valence[v] == 6);
    srs_gen_free(g);
    g = make_gen(ctx, "disk", 0, SRS_REFINE_LINEAR, 1, 0);
    const srs_basemesh *m = srs_gen_mesh(g);
    unsigned bval[8] = {0};
    CHECK(!m->v_boundary[0] && m->valence[0] == 5);
    for (uint32_t v = 0; v < m->nv; v++)
        if (m->v_boundary[v] && m->valence[v] < 8) bval[m->valence[v]]++;
    CHECK(bval[3] == 5 && bval[4] == 5);
    srs_gen_free(g);
    srs_ctx_free(ctx);
}

/* Closed sphere bases are oriented outwards (ccw seen from outside). */
static void test_builtin_orientation(void)
{
    const char *names[] = {"tetrahedron", "octahedron", "icosahedron", "bipyramid:7", "torus", NULL};
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int i = 0; names[i]; i++) {
        srs_gen *g = make_gen(ctx, names[i], 0, SRS_REFINE_LINEAR, 1, 0);
        const srs_basemesh *m = srs_gen_mesh(g);
        for (uint32_t f = 0; f < m->nf; f++) {
            const double *a = m->pos + 3 * m->fv[3 * f], *b = m->pos + 3 * m->fv[3 * f + 1],
                         *c = m->pos + 3 * m->fv[3 * f + 2];
            double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
            double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                           e1[0] * e2[1] - e1[1] * e2[0]};
            double ctr[3] = {a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2]};
            if (!strcmp(names[i], "torus")) {
                /* outward = away from the tube's centre circle */
                double th = atan2(ctr[1], ctr[0]);
                ctr[0] -= 3 * cos(th), ctr[1] -= 3 * sin(th);
            }
            CHECK_MSG(n[0] * ctr[0] + n[1] * ctr[1] + n[2] * ctr[2] > 0, "%s face %u", names[i], f);
        }
        srs_gen_free(g);
    }
    srs_ctx_free(ctx);
}

static void test_bad_params(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params p;
    srs_gen *g;
    srs_gen_defaults(&p);
    p.base = "dodecahedron";
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_ARG && g == NULL);
    CHECK(strstr(srs_ctx_message(ctx), "dodecahedron") != NULL);
    p.base = "bipyramid:2";
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_ARG);
    p.base = "bipyramid:x";
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_ARG);
    p.base = "octahedron";
    p.levels = 17;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_LIMIT);
    p.levels = 6;
    p.scalar = 2;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_ARG);
    p.scalar = 8;
    p.amplitude = -1;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_ARG);
    p.amplitude = 0.01;
    p.detail = 1;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_ARG);
    p.detail = 0;
    /* too many vertices for the context's limit */
    srs_limits lim = srs_ctx_limits(ctx);
    lim.max_vertices = 1000;
    srs_ctx_set_limits(ctx, &lim);
    p.levels = 5;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_E_LIMIT);
    /* a given base with a flipped face */
    static const double pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
    static const uint32_t tri[] = {0, 1, 2, 1, 2, 3};
    p.base = NULL;
    p.base_nv = 4, p.base_nf = 2, p.base_pos = pos, p.base_tri = tri;
    p.levels = 2;
    int rc = srs_gen_create(ctx, &p, &g);
    CHECK_MSG(rc == SRS_E_TOPOLOGY, "%d %s", rc, srs_ctx_message(ctx));
    srs_ctx_free(ctx);
}

/* ---- positions --------------------------------------------------------- */

/* Without displacement every point lies on the base's surface. */
static void test_surfaces_exact(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int b = 0; all_bases[b]; b++) {
        srs_gen *g = make_gen(ctx, all_bases[b], 4, SRS_REFINE_LINEAR, 1, 0);
        const srs_basemesh *m = srs_gen_mesh(g);
        uint64_t nv = srs_level_vertex_count(m, 4);
        double *x = malloc(nv * 3 * sizeof *x), worst = 0;
        CHECK(srs_gen_level(g, 4, x) == SRS_OK);
        for (uint64_t i = 0; i < nv; i++) {
            const double *p = x + 3 * i;
            double err;
            if (!strcmp(all_bases[b], "torus")) {
                double rho = sqrt(p[0] * p[0] + p[1] * p[1]) - SRS_TORUS_R;
                err = fabs(sqrt(rho * rho + p[2] * p[2]) - SRS_TORUS_r);
            } else if (!strcmp(all_bases[b], "disk")) {
                err = fabs(p[2] - 0.3 * exp(-(p[0] * p[0] + p[1] * p[1])));
            } else {
                err = fabs(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - 1);
            }
            if (!(err <= worst)) worst = err;
        }
        CHECK_MSG(worst < 1e-14, "%s: off the surface by %g", all_bases[b], worst);
        free(x);
        srs_gen_free(g);
    }
    srs_ctx_free(ctx);
}

/* The displacement is bounded by amplitude x diagonal, nonzero, and
 * continuous across base edges: neighbouring points of M^l from the two
 * faces of an edge stay close, and points agree across levels. */
static void test_displacement(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const double amp = 0.02;
    srs_gen *g = make_gen(ctx, "icosahedron", 5, SRS_REFINE_LINEAR, 7, amp);
    const srs_basemesh *m = srs_gen_mesh(g);
    double maxdev = 0, mindev = 1;
    for (uint32_t f = 0; f < m->nf; f++)
        for (uint32_t v = 0; v <= 32; v++)
            for (uint32_t w = 0; v + w <= 32; w++) {
                srs_gp p = {f, 32 - v - w, v, w}, q = {f, (32 - v - w) / 2, v / 2, w / 2};
                double x[3], y[3];
                srs_gen_point(g, 5, p, x);
                double dev = fabs(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) - 1);
                if (dev > maxdev) maxdev = dev;
                if (dev < mindev) mindev = dev;
                if (v % 2 == 0 && w % 2 == 0) {
                    /* the same vertex at level 4: bitwise the same position */
                    srs_gen_point(g, 4, q, y);
                    CHECK(!memcmp(x, y, sizeof x));
                }
            }
    /* the bounding box of the icosahedron's vertices on the unit sphere */
    double h = 1.6180339887498948482 / sqrt(1 + 1.6180339887498948482 * 1.6180339887498948482);
    double bbdiag = 2 * h * sqrt(3.0);
    CHECK_MSG(maxdev <= amp * bbdiag * (1 + 1e-12), "max deviation %g", maxdev);
    CHECK_MSG(maxdev > 0.1 * amp * bbdiag, "displacement too small: %g", maxdev);
    CHECK(mindev < maxdev);
    srs_gen_free(g);
    srs_ctx_free(ctx);
}

/* A shared point given as a grid point of either adjacent face (or any face
 * around a corner) gets bitwise the same position, and the two faces' rows
 * next to the edge meet it continuously. */
static void test_shared_points(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int b = 0; all_bases[b]; b++) {
        srs_gen *g = make_gen(ctx, all_bases[b], 4, SRS_REFINE_LINEAR, 3, 0.02);
        const srs_basemesh *m = srs_gen_mesh(g);
        unsigned l = 4;
        uint32_t n = 1u << l;
        uint64_t nv = srs_level_vertex_count(m, l);
        double *first = malloc(nv * 3 * sizeof *first);
        unsigned char *have = calloc(nv, 1);
        uint64_t mismatch = 0;
        double jump = 0;
        for (uint32_t f = 0; f < m->nf; f++)
            for (uint32_t v = 0; v <= n; v++)
                for (uint32_t w = 0; v + w <= n; w++) {
                    srs_gp p = {f, n - v - w, v, w};
                    double x[3];
                    srs_gen_point(g, l, p, x);
                    uint64_t id = srs_gp_id(m, l, p);
                    if (have[id]) mismatch += memcmp(first + 3 * id, x, sizeof x) != 0;
                    else memcpy(first + 3 * id, x, sizeof x), have[id] = 1;
                }
        /* continuity: every mesh edge of M^l (from the ring) is short */
        for (uint64_t id = 0; id < nv; id++) {
            srs_vref ring[64];
            int bd;
            int k = srs_ring(m, l, srs_gp_of_id(m, l, id), UINT64_MAX, ring, 64, &bd);
            for (int i = 0; i < k; i++) {
                const double *a = first + 3 * id, *c = first + 3 * ring[i].id;
                double d = sqrt((a[0] - c[0]) * (a[0] - c[0]) + (a[1] - c[1]) * (a[1] - c[1]) +
                                (a[2] - c[2]) * (a[2] - c[2]));
                if (d > jump) jump = d;
            }
        }
        CHECK_MSG(mismatch == 0, "%s: %llu shared points differ", all_bases[b],
                  (unsigned long long)mismatch);
        /* arcs of base edges are <= 2.2 long, in 16 segments stretched at most
         * ~3x by the projection (the tetrahedron) */
        CHECK_MSG(jump < 0.5, "%s: an edge of M^4 is %g long", all_bases[b], jump);
        free(first);
        free(have);
        srs_gen_free(g);
    }
    srs_ctx_free(ctx);
}

static double tri_area(const double *a, const double *b, const double *c)
{
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

/* Area of M^l, triangle by triangle (up and down triangles of each patch). */
static double mesh_area(const srs_gen *g, unsigned l)
{
    const srs_basemesh *m = srs_gen_mesh(g);
    uint32_t n = 1u << l;
    double area = 0;
    for (uint32_t f = 0; f < m->nf; f++)
        for (uint32_t v = 0; v < n; v++)
            for (uint32_t w = 0; v + w < n; w++) {
                uint32_t u = n - v - w;
                double a[3], b[3], c[3], d[3];
                srs_gen_point(g, l, (srs_gp){f, u, v, w}, a);
                srs_gen_point(g, l, (srs_gp){f, u - 1, v + 1, w}, b);
                srs_gen_point(g, l, (srs_gp){f, u - 1, v, w + 1}, c);
                area += tri_area(a, b, c);
                if (u >= 2) {
                    srs_gen_point(g, l, (srs_gp){f, u - 2, v + 1, w + 1}, d);
                    area += tri_area(b, d, c);
                }
            }
    return area;
}

/* The refined surfaces cover their smooth surface once: the area of M^5
 * (no displacement) is the sphere's 4 pi or the torus' 4 pi^2 R r within the
 * chordal error; overlapping or folded patches would add area. */
static void test_surface_area(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int b = 0; all_bases[b]; b++) {
        if (!strcmp(all_bases[b], "disk")) continue;
        srs_gen *g = make_gen(ctx, all_bases[b], 5, SRS_REFINE_LINEAR, 1, 0);
        double want = !strcmp(all_bases[b], "torus") ? 4 * M_PI * M_PI * SRS_TORUS_R * SRS_TORUS_r
                                                      : 4 * M_PI;
        double got = mesh_area(g, 5);
        CHECK_MSG(got < want && got > 0.98 * want, "%s: area %.6f, surface %.6f", all_bases[b], got,
                  want);
        srs_gen_free(g);
    }
    srs_ctx_free(ctx);
}

/* A given base keeps its positions; without displacement the refined points
 * are the barycentric interpolation of the face corners. */
static void test_given_base(void)
{
    /* a square pyramid without its bottom: open, boundary of 4 */
    static const double pos[] = {0, 0, 1, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0};
    static const uint32_t tri[] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1};
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params p;
    srs_gen *g;
    srs_gen_defaults(&p);
    p.base = NULL;
    p.base_nv = 5, p.base_nf = 4, p.base_pos = pos, p.base_tri = tri;
    p.levels = 3;
    p.amplitude = 0;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_OK);
    const srs_basemesh *m = srs_gen_mesh(g);
    CHECK(!memcmp(m->pos, pos, sizeof pos));
    double worst = 0;
    for (uint32_t f = 0; f < 4; f++)
        for (uint32_t v = 0; v <= 8; v++)
            for (uint32_t w = 0; v + w <= 8; w++) {
                srs_gp q = {f, 8 - v - w, v, w};
                double x[3];
                srs_gen_point(g, 3, q, x);
                for (int c = 0; c < 3; c++) {
                    double e = (q.u * pos[3 * tri[3 * f] + c] + q.v * pos[3 * tri[3 * f + 1] + c] +
                                q.w * pos[3 * tri[3 * f + 2] + c]) / 8;
                    if (fabs(e - x[c]) > worst) worst = fabs(e - x[c]);
                }
            }
    CHECK(worst < 1e-15);
    srs_gen_free(g);
    /* with displacement the base positions move along the vertex normals */
    p.amplitude = 0.05;
    CHECK(srs_gen_create(ctx, &p, &g) == SRS_OK);
    CHECK(memcmp(srs_gen_mesh(g)->pos, pos, sizeof pos) != 0);
    srs_gen_free(g);
    srs_ctx_free(ctx);
}

/* ---- files ------------------------------------------------------------- */

/* Every record of the file is finite and equals the analytic function at
 * every representation of its vertex (both faces of a shared edge, all faces
 * around a corner, at every finer level). */
static void check_file_against_gen(srs_gen *g, int scalar, const char *what)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    char path[64];
    if (gen_to_file(ctx, g, path) != 0) {
        CHECK_MSG(0, "%s: writing failed", what);
        srs_ctx_free(ctx);
        return;
    }
    srs_file *file = NULL;
    int rc = srs_file_open_path(ctx, path, &file);
    CHECK_MSG(rc == SRS_OK, "%s: open: %s", what, srs_ctx_message(ctx));
    if (rc) {
        unlink(path);
        srs_ctx_free(ctx);
        return;
    }
    const srs_basemesh *m = srs_file_mesh(file);
    const srs_basemesh *gm = srs_gen_mesh(g);
    unsigned L = srs_file_desc(file)->levels;
    CHECK(m->nv == gm->nv && m->nf == gm->nf && !memcmp(m->fv, gm->fv, 3 * sizeof *m->fv * m->nf));
    CHECK(!memcmp(m->pos, gm->pos, 3 * sizeof *m->pos * m->nv));
    CHECK(srs_file_desc(file)->scalar == scalar);
    double **lev = calloc(L + 1, sizeof *lev);
    uint64_t nonfinite = 0, differ = 0;
    for (unsigned l = 0; l <= L; l++) {
        uint64_t cnt = srs_level_new_count(m, l);
        lev[l] = malloc(cnt * 3 * sizeof **lev);
        CHECK(srs_file_read(file, l, 0, cnt, lev[l]) == SRS_OK);
        for (uint64_t i = 0; i < cnt * 3; i++) nonfinite += !isfinite(lev[l][i]);
    }
    uint32_t n = 1u << L;
    for (uint32_t f = 0; f < m->nf; f++)
        for (uint32_t v = 0; v <= n; v++)
            for (uint32_t w = 0; v + w <= n; w++) {
                srs_gp p = {f, n - v - w, v, w};
                unsigned l = srs_gp_level(&p, L);
                const double *rec = l == 0 ? m->pos + 3 * srs_gp_id(m, L, p)
                                           : lev[l] + 3 * srs_gp_file_index(m, L, p);
                double x[3];
                srs_gen_point(g, L, p, x);
                for (int c = 0; c < 3; c++) {
                    double want = scalar == 4 && l > 0 ? (double)(float)x[c] : x[c];
                    differ += rec[c] != want;
                }
            }
    CHECK_MSG(nonfinite == 0, "%s: %llu non-finite coordinates", what, (unsigned long long)nonfinite);
    CHECK_MSG(differ == 0, "%s: %llu coordinates differ from the analytic function", what,
              (unsigned long long)differ);
    CHECK(srs_file_verify(file) == SRS_OK);
    for (unsigned l = 0; l <= L; l++) free(lev[l]);
    free(lev);
    srs_file_close(file);
    unlink(path);
    srs_ctx_free(ctx);
}

static void test_file_linear(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int b = 0; all_bases[b]; b++) {
        srs_gen_params p;
        srs_gen *g;
        tu_gen_params(&p, all_bases[b], 4);
        p.seed = 11;
        p.scalar = b % 2 ? 4 : 8;
        p.zstd_level = b % 3 == 0 ? 3 : 0;
        p.faces_per_block = b % 3 == 1 ? 3 : 0;
        CHECK(srs_gen_create(ctx, &p, &g) == SRS_OK);
        check_file_against_gen(g, p.scalar, all_bases[b]);
        srs_gen_free(g);
    }
    srs_ctx_free(ctx);
}

/* Same seed: same bytes (whatever the thread count); another seed, amplitude
 * or scalar type: other bytes. */
static void test_deterministic(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params p;
    int rc1, rc2, rc3, rc4;
    srs_gen_defaults(&p);
    p.levels = 6;
    p.seed = 42;
    mem_sink a = gen_to_memory(ctx, &p, 1, &rc1);
    srs_ctx_set_threads(ctx, 3);
    mem_sink b = gen_to_memory(ctx, &p, 1, &rc2);
    srs_ctx_set_threads(ctx, 1);
    p.seed = 43;
    mem_sink c = gen_to_memory(ctx, &p, 0, &rc3);
    p.seed = 42;
    p.scalar = 4;
    mem_sink d = gen_to_memory(ctx, &p, 0, &rc4);
    CHECK(rc1 == SRS_OK && rc2 == SRS_OK && rc3 == SRS_OK && rc4 == SRS_OK);
    CHECK(a.b.len > 0 && a.b.len == b.b.len && !memcmp(a.b.data, b.b.data, a.b.len));
    CHECK(a.b.len == c.b.len && a.hash != c.hash);
    CHECK(d.b.len < a.b.len && d.hash != a.hash);
    tu_membuf_free(&a.b);
    tu_membuf_free(&b.b);
    srs_ctx_free(ctx);
}

/* Butterfly mode: level 0 as in linear mode, evens keep their positions,
 * and (without detail) every odd vertex is exactly its Butterfly prediction. */
static void test_butterfly_mode(void)
{
    const char *names[] = {"octahedron", "disk", "bipyramid:9", "torus", NULL};
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (int b = 0; names[b]; b++)
        for (int detail = 0; detail <= 1; detail++) {
            srs_gen_params p;
            srs_gen *g, *lin;
            tu_gen_params(&p, names[b], 3);
            p.refine = SRS_REFINE_BUTTERFLY;
            p.detail = detail;
            CHECK(srs_gen_create(ctx, &p, &g) == SRS_OK);
            lin = make_gen(ctx, names[b], 3, SRS_REFINE_LINEAR, p.seed, p.amplitude);
            const srs_basemesh *m = srs_gen_mesh(g);
            CHECK(!memcmp(m->pos, srs_gen_mesh(lin)->pos, 3 * sizeof *m->pos * m->nv));
            srs_bfly_ws *ws = srs_bfly_ws_create(ctx, m);
            double *prev = NULL;
            double maxres = 0;
            for (unsigned j = 0; j <= 3; j++) {
                uint64_t nv = srs_level_vertex_count(m, j);
                double *x = malloc(nv * 3 * sizeof *x);
                CHECK(srs_gen_level(g, j, x) == SRS_OK);
                if (j > 0) {
                    uint64_t nprev = srs_level_vertex_count(m, j - 1);
                    for (uint64_t id = 0; id < nprev; id++) {
                        srs_gp q = srs_gp_of_id(m, j - 1, id);
                        srs_gp e = {q.f, 2 * q.u, 2 * q.v, 2 * q.w};
                        CHECK(!memcmp(prev + 3 * id, x + 3 * srs_gp_id(m, j, e), 3 * sizeof *x));
                    }
                    for (uint64_t id = nprev; id < nv; id++) {
                        srs_gp q = srs_gp_of_id(m, j, id);
                        if (srs_gp_level(&q, j) != j) continue;
                        srs_stencil st;
                        double pr[3];
                        srs_bfly_weights wt = SRS_BFLY_CLASSICAL;
                        CHECK(srs_butterfly_stencil(m, j, q, ws, &st) == SRS_OK);
                        srs_butterfly_eval(&st, &wt, prev, pr);
                        for (int c = 0; c < 3; c++)
                            if (fabs(pr[c] - x[3 * id + c]) > maxres) maxres = fabs(pr[c] - x[3 * id + c]);
                    }
                }
                free(prev);
                prev = x;
            }
            if (detail) CHECK_MSG(maxres > 1e-6 && maxres < 0.1, "%s detail %g", names[b], maxres);
            else CHECK_MSG(maxres < 1e-14, "%s: residual %g", names[b], maxres);
            free(prev);
            srs_bfly_ws_free(ctx, ws);
            srs_gen_free(lin);
            /* the file holds the same levels */
            char path[64];
            srs_file *file = NULL;
            CHECK(gen_to_file(ctx, g, path) == SRS_OK);
            CHECK(srs_file_open_path(ctx, path, &file) == SRS_OK);
            if (file) {
                uint64_t nv = srs_level_vertex_count(m, 3), differ = 0;
                double *x = malloc(nv * 3 * sizeof *x), rec[3];
                srs_gen_level(g, 3, x);
                for (uint64_t id = m->nv; id < nv; id++) {
                    srs_gp q = srs_gp_of_id(m, 3, id);
                    unsigned l = srs_gp_level(&q, 3);
                    CHECK(srs_file_read(file, l, srs_gp_file_index(m, 3, q), 1, rec) == SRS_OK);
                    differ += memcmp(rec, x + 3 * id, sizeof rec) != 0;
                }
                CHECK_MSG(differ == 0, "%s: %llu file records differ", names[b], (unsigned long long)differ);
                free(x);
                srs_file_close(file);
            }
            unlink(path);
            srs_gen_free(g);
        }
    srs_ctx_free(ctx);
}

/* Butterfly mode over the memory budget spills to temporary files and
 * still gives the same bytes. */
static void test_butterfly_spill(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params p;
    int rc1, rc2;
    srs_gen_defaults(&p);
    p.levels = 5;
    p.refine = SRS_REFINE_BUTTERFLY;
    mem_sink a = gen_to_memory(ctx, &p, 0, &rc1);
    srs_limits lim = srs_ctx_limits(ctx);
    lim.mem_budget = 4096;
    srs_ctx_set_limits(ctx, &lim);
    mem_sink b = gen_to_memory(ctx, &p, 0, &rc2);
    CHECK(rc1 == SRS_OK && rc2 == SRS_OK);
    CHECK(a.b.len == b.b.len && a.hash == b.hash);
    srs_ctx_free(ctx);
}

/* ---- memory ------------------------------------------------------------ */

/* Peak allocation and peak RSS (in a child process, so each size is measured
 * alone) of a linear gen of `base` to a discarding sink. */
static void measure(const char *base, unsigned levels, size_t *alloc_peak, long *rss_kib)
{
    int fds[2];
    *alloc_peak = 0;
    *rss_kib = -1;
    if (pipe(fds)) return;
    pid_t pid = fork();
    if (pid == 0) {
        tu_counter ca = {0, 0};
        srs_allocator al = tu_counting_allocator(&ca);
        srs_ctx *ctx = srs_ctx_create(&al);
        srs_gen_params p;
        int rc;
        tu_gen_params(&p, base, levels);
        gen_to_memory(ctx, &p, 0, &rc);
        size_t out = rc == SRS_OK ? ca.peak : 0;
        if (write(fds[1], &out, sizeof out) != sizeof out) _exit(2);
        _exit(0);
    }
    close(fds[1]);
    if (read(fds[0], alloc_peak, sizeof *alloc_peak) != sizeof *alloc_peak) *alloc_peak = 0;
    close(fds[0]);
    struct rusage ru;
    int st;
    if (pid > 0 && wait4(pid, &st, 0, &ru) == pid && WIFEXITED(st) && WEXITSTATUS(st) == 0)
        *rss_kib = ru.ru_maxrss;
}

/* Memory does not grow with the mesh: 16x more vertices, same peak (the
 * container's blocks are capped at 1 MiB of records at every level). */
static void test_memory_bounded(void)
{
    size_t a5, a7;
    long r5, r7;
    measure("bipyramid:64", 5, &a5, &r5);
    measure("bipyramid:64", 7, &a7, &r7);
    printf("  gen bipyramid:64 levels 5: peak alloc %zu KiB, max RSS %ld KiB; "
           "levels 7: %zu KiB, %ld KiB\n", a5 >> 10, r5, a7 >> 10, r7);
    CHECK(a5 > 0 && a7 > 0 && r5 > 0 && r7 > 0);
    CHECK(a7 <= a5 + a5 / 4 + (64 << 10));
    CHECK((double)r7 < 1.3 * r5 + 8 * 1024);
}

int main(void)
{
    RUN(test_patch_order_matches_layout);
    RUN(test_patch_order_chunked);
    RUN(test_builtin_bases);
    RUN(test_builtin_orientation);
    RUN(test_bad_params);
    RUN(test_surfaces_exact);
    RUN(test_displacement);
    RUN(test_shared_points);
    RUN(test_surface_area);
    RUN(test_given_base);
    RUN(test_file_linear);
    RUN(test_deterministic);
    RUN(test_butterfly_mode);
    RUN(test_butterfly_spill);
    RUN(test_memory_bounded);
    return test_summary();
}
