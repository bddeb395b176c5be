/* test_distance.c -- point-triangle distance, the BVH, and srs_mesh_distance
 * against brute force and against cases with a known answer. */
#include "mesh/bvh.h"
#include "convert/export.h"
#include "measure/surfdist.h"
#include "convert/gen.h"
#include "testutil.h"
#include "util.h"

#include <float.h>
#include <math.h>
#include <unistd.h>

/* ---- helpers --------------------------------------------------------------- */

static double urand(uint64_t *s) { return (double)(tu_rand(s) >> 11) * 0x1p-53; }
static double srand1(uint64_t *s) { return 2 * urand(s) - 1; }

static double d2(const double a[3], const double b[3])
{
    double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return x * x + y * y + z * z;
}

/* Independent reference: projection onto the plane when its barycentric
 * coordinates are all >= 0, else the best of the three segments. */
static double ref_triangle_d2(const double p[3], const double a[3], const double b[3], const double c[3])
{
    double u[3], v[3], w[3], n[3], q[3];
    for (int k = 0; k < 3; k++) u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = p[k] - a[k];
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
    double nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    double best = INFINITY;
    if (nn > 0) {
        double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2], vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        double uv = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        double wu = w[0] * u[0] + w[1] * u[1] + w[2] * u[2], wv = w[0] * v[0] + w[1] * v[1] + w[2] * v[2];
        double den = uu * vv - uv * uv;
        double s = (vv * wu - uv * wv) / den, t = (uu * wv - uv * wu) / den;
        if (s >= 0 && t >= 0 && s + t <= 1) {
            double h = (n[0] * w[0] + n[1] * w[1] + n[2] * w[2]);
            return h * h / nn;
        }
    }
    double e;
    if ((e = srs_closest_on_segment(p, a, b, q)) < best) best = e;
    if ((e = srs_closest_on_segment(p, b, c, q)) < best) best = e;
    if ((e = srs_closest_on_segment(p, c, a, q)) < best) best = e;
    return best;
}

/* Upper bound by brute minimisation over a barycentric grid of step 1/n. */
static double grid_triangle_d2(const double p[3], const double a[3], const double b[3], const double c[3], int n)
{
    double best = INFINITY;
    for (int i = 0; i <= n; i++)
        for (int j = 0; i + j <= n; j++) {
            double s = (double)i / n, t = (double)j / n, x[3];
            for (int k = 0; k < 3; k++) x[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
            double e = d2(p, x);
            if (e < best) best = e;
        }
    return best;
}

static double diam(const double a[3], const double b[3], const double c[3])
{
    return sqrt(fmax(d2(a, b), fmax(d2(b, c), d2(c, a))));
}

/* A (nx x ny)-cell grid in the plane z = z0 over [0,1]^2, 2 triangles per cell, ccw seen from +z. */
static int make_grid(srs_ctx *ctx, int nx, int ny, double z0, srs_flatmesh *m)
{
    m->nv = (uint64_t)(nx + 1) * (ny + 1);
    m->nf = 2ull * nx * ny;
    m->pos = srs_malloc(ctx, m->nv * 3 * sizeof *m->pos);
    m->tri = srs_malloc(ctx, m->nf * 3 * sizeof *m->tri);
    if (!m->pos || !m->tri) return -1;
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++) {
            double *p = m->pos + 3 * (size_t)(j * (nx + 1) + i);
            p[0] = (double)i / nx, p[1] = (double)j / ny, p[2] = z0;
        }
    uint32_t *t = m->tri;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            uint32_t v0 = (uint32_t)(j * (nx + 1) + i), v1 = v0 + 1, v2 = v0 + (uint32_t)nx + 1, v3 = v2 + 1;
            *t++ = v0, *t++ = v1, *t++ = v3;
            *t++ = v0, *t++ = v3, *t++ = v2;
        }
    return 0;
}

/* A closed, bumpy sphere-like mesh (a lat-long grid with poles), radius ~r. */
static int make_blob(srs_ctx *ctx, int nlat, int nlon, double r, double bump, uint64_t seed, srs_flatmesh *m)
{
    m->nv = (uint64_t)(nlat - 1) * nlon + 2;
    m->nf = 2ull * nlon * (nlat - 1);
    m->pos = srs_malloc(ctx, m->nv * 3 * sizeof *m->pos);
    m->tri = srs_malloc(ctx, m->nf * 3 * sizeof *m->tri);
    if (!m->pos || !m->tri) return -1;
    double *p = m->pos;
    uint64_t s = seed;
    p[0] = 0, p[1] = 0, p[2] = r;
    for (int i = 1; i < nlat; i++)
        for (int j = 0; j < nlon; j++) {
            double th = M_PI * i / nlat, ph = 2 * M_PI * j / nlon, rr = r * (1 + bump * srand1(&s));
            double *q = p + 3 * (size_t)(1 + (i - 1) * nlon + j);
            q[0] = rr * sin(th) * cos(ph), q[1] = rr * sin(th) * sin(ph), q[2] = rr * cos(th);
        }
    double *sp = p + 3 * (m->nv - 1);
    sp[0] = 0, sp[1] = 0, sp[2] = -r;
    uint32_t *t = m->tri, south = (uint32_t)m->nv - 1;
    for (int j = 0; j < nlon; j++) {
        uint32_t a = 1 + (uint32_t)j, b = 1 + (uint32_t)((j + 1) % nlon);
        *t++ = 0, *t++ = a, *t++ = b;
    }
    for (int i = 1; i < nlat - 1; i++)
        for (int j = 0; j < nlon; j++) {
            uint32_t a = 1 + (uint32_t)((i - 1) * nlon + j), b = 1 + (uint32_t)((i - 1) * nlon + (j + 1) % nlon);
            uint32_t c = a + (uint32_t)nlon, d = b + (uint32_t)nlon;
            *t++ = a, *t++ = c, *t++ = d;
            *t++ = a, *t++ = d, *t++ = b;
        }
    for (int j = 0; j < nlon; j++) {
        uint32_t a = 1 + (uint32_t)((nlat - 2) * nlon + j), b = 1 + (uint32_t)((nlat - 2) * nlon + (j + 1) % nlon);
        *t++ = a, *t++ = south, *t++ = b;
    }
    return 0;
}

static int copy_mesh(srs_ctx *ctx, const srs_flatmesh *a, srs_flatmesh *b)
{
    b->nv = a->nv, b->nf = a->nf;
    b->pos = srs_malloc(ctx, a->nv * 3 * sizeof *b->pos);
    b->tri = srs_malloc(ctx, a->nf * 3 * sizeof *b->tri);
    if (!b->pos || !b->tri) return -1;
    memcpy(b->pos, a->pos, a->nv * 3 * sizeof *b->pos);
    memcpy(b->tri, a->tri, a->nf * 3 * sizeof *b->tri);
    return 0;
}

static const double *corner(const srs_flatmesh *m, uint64_t t, int j)
{
    return m->pos + 3 * (size_t)m->tri[3 * t + j];
}

/* ---- point-triangle -------------------------------------------------------- */

static void test_point_triangle_regions(void)
{
    const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0};
    double q[3];
    /* face region: straight above an interior point */
    const double p1[3] = {0.2, 0.3, 0.7};
    CHECK_NEAR(srs_closest_on_triangle(p1, a, b, c, q), 0.49, 1e-15);
    CHECK_NEAR(q[0], 0.2, 1e-15); CHECK_NEAR(q[1], 0.3, 1e-15); CHECK_NEAR(q[2], 0, 1e-15);
    /* vertex regions */
    const double p2[3] = {-1, -2, 0.5}, p3[3] = {3, -0.5, 0}, p4[3] = {-0.1, 2, -1};
    CHECK_NEAR(srs_closest_on_triangle(p2, a, b, c, q), 1 + 4 + 0.25, 1e-15);
    CHECK(q[0] == 0 && q[1] == 0 && q[2] == 0);
    CHECK_NEAR(srs_closest_on_triangle(p3, a, b, c, q), 4 + 0.25, 1e-15);
    CHECK(q[0] == 1 && q[1] == 0 && q[2] == 0);
    CHECK_NEAR(srs_closest_on_triangle(p4, a, b, c, q), 0.01 + 1 + 1, 1e-15);
    CHECK(q[0] == 0 && q[1] == 1 && q[2] == 0);
    /* edge regions: ab, ca, and the hypotenuse bc */
    const double p5[3] = {0.5, -1, 1}, p6[3] = {-2, 0.25, 0}, p7[3] = {1, 1, 0.5};
    CHECK_NEAR(srs_closest_on_triangle(p5, a, b, c, q), 2, 1e-15);
    CHECK_NEAR(q[0], 0.5, 1e-15); CHECK_NEAR(q[1], 0, 1e-15);
    CHECK_NEAR(srs_closest_on_triangle(p6, a, b, c, q), 4, 1e-15);
    CHECK_NEAR(q[1], 0.25, 1e-15);
    CHECK_NEAR(srs_closest_on_triangle(p7, a, b, c, q), 0.5 + 0.25, 1e-15);
    CHECK_NEAR(q[0], 0.5, 1e-15); CHECK_NEAR(q[1], 0.5, 1e-15);
    /* on the triangle: exactly 0 at a vertex and inside up to rounding */
    CHECK(srs_closest_on_triangle(a, a, b, c, NULL) == 0);
    const double p8[3] = {0.25, 0.25, 0};
    CHECK(srs_closest_on_triangle(p8, a, b, c, NULL) <= 1e-32);
}

static void test_point_triangle_bruteforce(void)
{
    uint64_t s = 42;
    double worst_ref = 0;
    int grid_bad = 0;
    for (int it = 0; it < 3000; it++) {
        double a[3], b[3], c[3], p[3];
        for (int k = 0; k < 3; k++) a[k] = srand1(&s), b[k] = srand1(&s), c[k] = srand1(&s);
        for (int k = 0; k < 3; k++) p[k] = 2 * srand1(&s);
        if (it % 5 == 0) /* near the face: the face region */
            for (int k = 0; k < 3; k++) p[k] = (a[k] + b[k] + c[k]) / 3 + 0.1 * srand1(&s);
        double got = srs_closest_on_triangle(p, a, b, c, NULL);
        double ref = ref_triangle_d2(p, a, b, c);
        double rel = fabs(got - ref) / fmax(ref, 1e-300);
        if (rel > worst_ref) worst_ref = rel;
        if (it < 300) { /* the slow grid: an upper bound close to the exact value */
            int n = 300;
            double g = grid_triangle_d2(p, a, b, c, n);
            double h = diam(a, b, c) / n; /* grid spacing bound */
            if (!(got <= g * (1 + 1e-12) + 1e-300) || sqrt(g) - sqrt(got) > h) grid_bad++;
        }
    }
    CHECK_MSG(worst_ref <= 1e-9, "worst relative difference %g", worst_ref);
    CHECK(grid_bad == 0);
}

static void test_point_triangle_degenerate(void)
{
    const double a[3] = {0, 0, 0}, b[3] = {1, 1, 1}, c[3] = {2, 2, 2}; /* collinear */
    const double p[3] = {0, 0, 3};
    double q[3];
    double got = srs_closest_on_triangle(p, a, b, c, q);
    double ref = srs_closest_on_segment(p, a, c, q);
    CHECK(isfinite(got));
    CHECK_NEAR(got, ref, 1e-14);
    /* two coincident corners: a segment; three: a point */
    const double p2[3] = {0.5, 2, 0};
    CHECK_NEAR(srs_closest_on_triangle(p2, a, a, b, q), srs_closest_on_segment(p2, a, b, q), 1e-14);
    CHECK_NEAR(srs_closest_on_triangle(p2, b, a, a, q), srs_closest_on_segment(p2, a, b, q), 1e-14);
    CHECK_NEAR(srs_closest_on_triangle(p2, a, a, a, q), d2(p2, a), 1e-15);
    /* random collinear triples against the segment hull */
    uint64_t s = 7;
    int bad = 0;
    for (int it = 0; it < 2000; it++) {
        double o[3], dir[3], x[3][3], pp[3];
        for (int k = 0; k < 3; k++) o[k] = srand1(&s), dir[k] = srand1(&s), pp[k] = 2 * srand1(&s);
        double t[3] = {srand1(&s), srand1(&s), it % 3 ? srand1(&s) : 0};
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 3; k++) x[j][k] = o[k] + t[j] * dir[k];
        double got2 = srs_closest_on_triangle(pp, x[0], x[1], x[2], NULL);
        double ref2 = fmin(srs_closest_on_segment(pp, x[0], x[1], q),
                           fmin(srs_closest_on_segment(pp, x[1], x[2], q), srs_closest_on_segment(pp, x[2], x[0], q)));
        if (!(fabs(got2 - ref2) <= 1e-12 * fmax(1, ref2))) bad++;
    }
    CHECK_MSG(bad == 0, "%d collinear cases differ", bad);
}

/* Slivers (sharpest angle ~1e-5): the answer against the same definition in
 * long double. */
static void test_point_triangle_sliver(void)
{
    uint64_t s = 99;
    double worst = 0;
    for (int it = 0; it < 2000; it++) {
        double a[3], b[3], c[3], p[3], e[3];
        for (int k = 0; k < 3; k++) a[k] = srand1(&s), b[k] = srand1(&s), e[k] = srand1(&s);
        double t = urand(&s);
        for (int k = 0; k < 3; k++) c[k] = a[k] + t * (b[k] - a[k]) + 1e-5 * e[k]; /* near the segment ab */
        double su = 0.5 * urand(&s), sv = 0.5 * urand(&s);
        for (int k = 0; k < 3; k++) /* around it, or on it (within 1e-9) where rounding shows most */
            p[k] = it % 3 == 2 ? a[k] + su * (b[k] - a[k]) + sv * (c[k] - a[k]) + 1e-9 * srand1(&s)
                               : (it % 3 ? 1e-3 : 1) * srand1(&s) + c[k];
        long double A[3], B[3], C[3], P[3], u[3], v[3], w[3], n[3];
        for (int k = 0; k < 3; k++) A[k] = a[k], B[k] = b[k], C[k] = c[k], P[k] = p[k];
        for (int k = 0; k < 3; k++) u[k] = B[k] - A[k], v[k] = C[k] - A[k], w[k] = P[k] - A[k];
        n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
        long double nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2], h = n[0] * w[0] + n[1] * w[1] + n[2] * w[2];
        long double q[3], ref;
        for (int k = 0; k < 3; k++) q[k] = P[k] - h / nn * n[k];
        /* inside when the three sub-triangle normals agree with n */
        long double (*V[3])[3] = {&A, &B, &C};
        int inside = 1;
        for (int j = 0; j < 3; j++) {
            long double *x = *V[j], *y = *V[(j + 1) % 3], f[3], g[3];
            for (int k = 0; k < 3; k++) f[k] = y[k] - x[k], g[k] = q[k] - x[k];
            long double m = n[0] * (f[1] * g[2] - f[2] * g[1]) + n[1] * (f[2] * g[0] - f[0] * g[2]) +
                            n[2] * (f[0] * g[1] - f[1] * g[0]);
            if (m < 0) inside = 0;
        }
        if (inside) ref = h * h / nn;
        else {
            ref = INFINITY;
            for (int j = 0; j < 3; j++) {
                long double *x = *V[j], *y = *V[(j + 1) % 3], f[3], g[3], ff = 0, fg = 0, dd = 0;
                for (int k = 0; k < 3; k++) f[k] = y[k] - x[k], g[k] = P[k] - x[k], ff += f[k] * f[k], fg += f[k] * g[k];
                long double tt = fg / ff;
                tt = tt < 0 ? 0 : tt > 1 ? 1 : tt;
                for (int k = 0; k < 3; k++) dd += (g[k] - tt * f[k]) * (g[k] - tt * f[k]);
                if (dd < ref) ref = dd;
            }
        }
        double got = srs_closest_on_triangle(p, a, b, c, NULL);
        double err = fabs(sqrt(got) - (double)sqrtl(ref)) / diam(a, b, c); /* relative to the size */
        if (err > worst) worst = err;
    }
    CHECK_MSG(worst <= 1e-9, "worst error %g of the triangle's size", worst);
}

/* ---- BVH ------------------------------------------------------------------- */

static double brute_nearest(const srs_flatmesh *m, const double p[3])
{
    double best = INFINITY;
    for (uint64_t t = 0; t < m->nf; t++) {
        double e = srs_closest_on_triangle(p, corner(m, t, 0), corner(m, t, 1), corner(m, t, 2), NULL);
        if (e < best) best = e;
    }
    return best;
}

static void check_bvh_against_brute(srs_ctx *ctx, const srs_flatmesh *m, uint64_t seed, double spread)
{
    srs_bvh *b = NULL;
    CHECK(srs_bvh_build(ctx, m->pos, m->nv, m->tri, m->nf, &b) == SRS_OK);
    if (!b) return;
    CHECK(srs_bvh_nodes(b) <= m->nf && srs_bvh_depth(b) < 64);
    uint64_t s = seed;
    int bad = 0, bad_packet = 0, bad_bits = 0;
    uint32_t hint = SRS_NONE;
    for (int it = 0; it < 400; it++) {
        double p[SRS_BVH_PACKET][3], pd2[SRS_BVH_PACKET];
        uint32_t pf[SRS_BVH_PACKET];
        unsigned n = 1 + (unsigned)(tu_rand(&s) % SRS_BVH_PACKET);
        double c[3] = {spread * srand1(&s), spread * srand1(&s), spread * srand1(&s)};
        double rad = it % 2 ? 0.01 : 0.5;
        for (unsigned i = 0; i < n; i++)
            for (int k = 0; k < 3; k++) p[i][k] = c[k] + rad * srand1(&s);
        srs_bvh_nearest_packet(b, (const double(*)[3])p, n, it % 3 ? hint : SRS_NONE, pd2, pf);
        for (unsigned i = 0; i < n; i++) {
            uint32_t f;
            double ref = brute_nearest(m, p[i]);
            double got = srs_bvh_nearest(b, p[i], it % 4 ? hint : SRS_NONE, &f);
            if (!(fabs(got - ref) <= 1e-12 * ref) || f >= m->nf) bad++;
            /* the face returned really is at that distance */
            else if (srs_closest_on_triangle(p[i], corner(m, f, 0), corner(m, f, 1), corner(m, f, 2), NULL) != got) bad++;
            if (!(fabs(pd2[i] - ref) <= 1e-12 * ref) || pf[i] >= m->nf) bad_packet++;
            /* pruning by lower bounds only and one distance function: the
             * minimum itself, bit for bit, whatever the order of the visit */
            if (got != ref || pd2[i] != ref) bad_bits++;
            double q[3];
            if (f < m->nf &&
                srs_closest_on_triangle(p[i], corner(m, f, 0), corner(m, f, 1), corner(m, f, 2), q) != got)
                bad_bits++;
            hint = f;
        }
    }
    CHECK_MSG(bad == 0, "%d single queries differ from brute force", bad);
    CHECK_MSG(bad_packet == 0, "%d packet queries differ from brute force", bad_packet);
    CHECK_MSG(bad_bits == 0, "%d queries not bitwise equal to the brute-force minimum", bad_bits);
    srs_bvh_free(ctx, b);
}

static void test_bvh_matches_bruteforce(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh blob = {0}, soup = {0}, grid = {0};
    CHECK(make_blob(ctx, 12, 20, 1.0, 0.05, 3, &blob) == 0);
    check_bvh_against_brute(ctx, &blob, 11, 1.5);
    check_bvh_against_brute(ctx, &blob, 12, 10); /* far from the surface too */
    /* a soup of random triangles, degenerate ones included */
    soup.nv = 900, soup.nf = 300;
    soup.pos = srs_malloc(ctx, soup.nv * 3 * sizeof(double));
    soup.tri = srs_malloc(ctx, soup.nf * 3 * sizeof(uint32_t));
    uint64_t s = 5;
    for (uint64_t i = 0; i < soup.nv * 3; i++) soup.pos[i] = srand1(&s);
    for (uint32_t i = 0; i < soup.nf * 3; i++) soup.tri[i] = i;
    for (int k = 0; k < 3; k++) soup.pos[3 * 3 + k] = soup.pos[3 * 4 + k]; /* face 1: two equal corners */
    check_bvh_against_brute(ctx, &soup, 13, 1.2);
    /* many equal centroid coordinates: a regular grid */
    CHECK(make_grid(ctx, 30, 30, 0, &grid) == 0);
    check_bvh_against_brute(ctx, &grid, 14, 1);
    srs_flatmesh_free(ctx, &blob);
    srs_flatmesh_free(ctx, &soup);
    srs_flatmesh_free(ctx, &grid);
    srs_ctx_free(ctx);
}

static void test_bvh_rejects_bad_input(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    double pos[9] = {0};
    uint32_t tri[3] = {0, 1, 3};
    srs_bvh *b = (srs_bvh *)1;
    CHECK(srs_bvh_build(ctx, pos, 3, tri, 1, &b) == SRS_E_ARG && b == NULL);
    CHECK(strstr(srs_ctx_message(ctx), "vertex 3") != NULL);
    CHECK(srs_bvh_build(ctx, pos, 3, tri, 0, &b) == SRS_E_ARG);
    srs_ctx_free(ctx);
}

/* ---- sampling -------------------------------------------------------------- */

static void test_lattice_samples(void)
{
    const double a[3] = {0, 0, 0}, b[3] = {2, 0, 0}, c[3] = {0, 1, 1};
    for (uint32_t k = 1; k <= 7; k++) {
        /* the k*k sub-triangle centroids: inside, distinct, centroid of all = centroid */
        double sum[3] = {0, 0, 0};
        int outside = 0, dup = 0;
        double pts[49][3];
        for (uint64_t i = 0; i < (uint64_t)k * k; i++) {
            srs_surfdist_sample_point(a, b, c, k, i, pts[i]);
            for (int d = 0; d < 3; d++) sum[d] += pts[i][d];
            /* barycentric: x = 2s, y = t, z = t */
            double sv = pts[i][0] / 2, tv = pts[i][1];
            if (sv <= 0 || tv <= 0 || sv + tv >= 1 || fabs(pts[i][2] - tv) > 1e-15) outside++;
            for (uint64_t j = 0; j < i; j++)
                if (d2(pts[i], pts[j]) < 1e-20) dup++;
        }
        CHECK(outside == 0 && dup == 0);
        CHECK_NEAR(sum[0] / (k * k), 2.0 / 3, 1e-14);
        CHECK_NEAR(sum[1] / (k * k), 1.0 / 3, 1e-14);
    }
    /* lattice size follows the density */
    CHECK(srs_surfdist_lattice(0, 100) == 0);
    CHECK(srs_surfdist_lattice(1e-30, 100) == 1);
    CHECK(srs_surfdist_lattice(1, 16) == 4);
    CHECK(srs_surfdist_lattice(1, 1e30) == 100000);
    CHECK_NEAR(srs_surfdist_density(2, 1000, 5), 500, 0);
    CHECK_NEAR(srs_surfdist_density(2, 0, 5), SRS_SURFDIST_SAMPLES_MIN / 2.0, 0);
    CHECK_NEAR(srs_surfdist_density(2, 0, 100000), 100000.0 * SRS_SURFDIST_SAMPLES_PER_VERTEX / 2, 0);
}

/* ---- mesh distance --------------------------------------------------------- */

typedef struct {
    double rms, mean, haus;
    uint64_t n;
} side_ref;

/* The definition, evaluated by brute force over all triangles of dst. */
static side_ref brute_side(const srs_flatmesh *src, const srs_flatmesh *dst, uint64_t samples, double floor)
{
    double area = 0, sw = 0, swd = 0, swd2 = 0, mx = 0;
    uint64_t n = 0;
    for (uint64_t t = 0; t < src->nf; t++) area += srs_surfdist_tri_area(src, t);
    double dens = srs_surfdist_density(area, samples, src->nv);
    for (uint64_t t = 0; t < src->nf; t++) {
        double at = srs_surfdist_tri_area(src, t);
        uint32_t k = srs_surfdist_lattice(at, dens);
        for (uint64_t i = 0; i < (uint64_t)k * k; i++) {
            double p[3];
            srs_surfdist_sample_point(corner(src, t, 0), corner(src, t, 1), corner(src, t, 2), k, i, p);
            double d = sqrt(brute_nearest(dst, p));
            if (d <= floor) d = 0;
            double w = at / ((double)k * k);
            sw += w, swd += w * d, swd2 += w * d * d;
            if (d > mx) mx = d;
            n++;
        }
    }
    for (uint64_t v = 0; v < src->nv; v++) {
        double d = sqrt(brute_nearest(dst, src->pos + 3 * v));
        if (d <= floor) d = 0;
        if (d > mx) mx = d;
    }
    side_ref r = {sqrt(swd2 / sw), swd / sw, mx, n};
    return r;
}

static int rel_close(double a, double b, double tol) { return fabs(a - b) <= tol * fmax(fabs(a), fabs(b)); }

static void test_distance_matches_bruteforce(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    CHECK(make_blob(ctx, 10, 16, 1.0, 0.03, 1, &a) == 0);
    CHECK(make_blob(ctx, 9, 13, 1.02, 0.05, 2, &b) == 0);
    for (int run = 0; run < 2; run++) {
        srs_surfdist_opts o = {run ? 20000 : 3000, run ? 2 : 1};
        srs_surfdist_result r;
        CHECK(srs_mesh_distance(ctx, &a, &b, &o, &r) == SRS_OK);
        side_ref ab = brute_side(&a, &b, o.samples, r.zero_floor), ba = brute_side(&b, &a, o.samples, r.zero_floor);
        CHECK_MSG(rel_close(r.rms_ab, ab.rms, 1e-12) && rel_close(r.mean_ab, ab.mean, 1e-12) &&
                      rel_close(r.haus_ab, ab.haus, 1e-12),
                  "A->B %.17g %.17g %.17g vs brute %.17g %.17g %.17g", r.rms_ab, r.mean_ab, r.haus_ab, ab.rms,
                  ab.mean, ab.haus);
        CHECK_MSG(rel_close(r.rms_ba, ba.rms, 1e-12) && rel_close(r.mean_ba, ba.mean, 1e-12) &&
                      rel_close(r.haus_ba, ba.haus, 1e-12),
                  "B->A %.17g %.17g %.17g vs brute %.17g %.17g %.17g", r.rms_ba, r.mean_ba, r.haus_ba, ba.rms,
                  ba.mean, ba.haus);
        CHECK(r.samples_ab == ab.n && r.samples_ba == ba.n);
        /* the sample count follows the request (within the rounding of k per triangle) */
        CHECK_MSG(r.samples_ab > o.samples / 2 && r.samples_ab < o.samples * 2, "%llu samples for %llu",
                  (unsigned long long)r.samples_ab, (unsigned long long)o.samples);
        CHECK(r.rms == fmax(r.rms_ab, r.rms_ba) && r.hausdorff == fmax(r.haus_ab, r.haus_ba) &&
              r.mean == fmax(r.mean_ab, r.mean_ba));
        CHECK(r.mean <= r.rms && r.rms <= r.hausdorff);
        CHECK_NEAR(r.psnr, 20 * log10(r.diag / r.rms), 1e-12);
    }
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

static void test_identical_is_zero(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    CHECK(make_blob(ctx, 14, 20, 3.0, 0.1, 9, &a) == 0);
    CHECK(copy_mesh(ctx, &a, &b) == 0);
    for (uint64_t i = 0; i < 3 * a.nv; i++) a.pos[i] += 1000, b.pos[i] += 1000; /* far from the origin */
    srs_surfdist_result r;
    CHECK(srs_mesh_distance(ctx, &a, &b, NULL, &r) == SRS_OK);
    CHECK(r.rms == 0 && r.mean == 0 && r.hausdorff == 0 && r.rms_ab == 0 && r.haus_ba == 0);
    CHECK(isinf(r.psnr) && r.psnr > 0);
    CHECK(r.samples_ab >= SRS_SURFDIST_SAMPLES_MIN / 2);
    CHECK_NEAR(r.area_a, r.area_b, 1e-9 * r.area_a);
    /* the floor is tiny: a shift of 1e-9 (relative ~1e-12 of the coordinates) is seen */
    CHECK(r.zero_floor < 1e-9);
    for (uint64_t i = 0; i < b.nv; i++) b.pos[3 * i + 2] += 1e-9;
    CHECK(srs_mesh_distance(ctx, &a, &b, NULL, &r) == SRS_OK);
    CHECK(r.hausdorff > 0 && r.hausdorff <= 1.0000001e-9 && isfinite(r.psnr));
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

static void test_shifted_grid(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    CHECK(make_grid(ctx, 20, 20, 0, &a) == 0);
    CHECK(make_grid(ctx, 20, 20, 0.01, &b) == 0);
    srs_surfdist_result r;
    srs_surfdist_opts o = {50000, 2};
    CHECK(srs_mesh_distance(ctx, &a, &b, &o, &r) == SRS_OK);
    CHECK_NEAR(r.rms_ab, 0.01, 1e-15);
    CHECK_NEAR(r.rms_ba, 0.01, 1e-15);
    CHECK_NEAR(r.mean, 0.01, 1e-15);
    CHECK_NEAR(r.hausdorff, 0.01, 1e-15);
    CHECK_NEAR(r.haus_ab, 0.01, 1e-15);
    CHECK_NEAR(r.diag, sqrt(2), 1e-15);
    CHECK_NEAR(r.psnr, 20 * log10(sqrt(2) / 0.01), 1e-9);
    CHECK_NEAR(r.area_a, 1, 1e-12);
    CHECK(r.samples_ab >= 40000 && r.samples_ab <= 60000);
    /* a different tessellation of the same shifted plane changes nothing */
    srs_flatmesh_free(ctx, &b);
    CHECK(make_grid(ctx, 7, 3, 0.01, &b) == 0);
    CHECK(srs_mesh_distance(ctx, &a, &b, &o, &r) == SRS_OK);
    CHECK_NEAR(r.rms, 0.01, 1e-15);
    CHECK_NEAR(r.hausdorff, 0.01, 1e-15);
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

/* A unit sphere mesh from gen (octahedron, linear refinement, no displacement). */
static int gen_sphere(srs_ctx *ctx, unsigned levels, srs_flatmesh *m)
{
    srs_gen_params p;
    tu_gen_params(&p, NULL, levels);
    p.amplitude = 0;
    srs_file *f = tu_gen_file(ctx, &p, NULL);
    int rc = f ? srs_file_flatmesh(ctx, f, levels, m) : -1;
    srs_file_close(f);
    return rc;
}

static void test_sphere_scaled(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    if (gen_sphere(ctx, 4, &a)) {
        CHECK_MSG(0, "gen: %s", srs_ctx_message(ctx));
        srs_ctx_free(ctx);
        return;
    }
    double R = 0, hmin = INFINITY;
    for (uint64_t v = 0; v < a.nv; v++) R = fmax(R, sqrt(d2(a.pos + 3 * v, (double[3]){0, 0, 0})));
    for (uint64_t t = 0; t < a.nf; t++) { /* distance of each face plane from the centre */
        const double *x = corner(&a, t, 0), *y = corner(&a, t, 1), *z = corner(&a, t, 2);
        double u[3] = {y[0] - x[0], y[1] - x[1], y[2] - x[2]}, w[3] = {z[0] - x[0], z[1] - x[1], z[2] - x[2]};
        double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        double h = fabs(n[0] * x[0] + n[1] * x[1] + n[2] * x[2]) / sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        hmin = fmin(hmin, h);
    }
    CHECK(copy_mesh(ctx, &a, &b) == 0);
    for (uint64_t i = 0; i < 3 * b.nv; i++) b.pos[i] *= 1.01;
    srs_surfdist_result r;
    CHECK(srs_mesh_distance(ctx, &a, &b, NULL, &r) == SRS_OK);
    /* inside a convex B every point of A is at 0.01 h_face..0.01 R; outside A likewise */
    double lo = 0.01 * hmin * (1 - 1e-12), hi = 0.01 * R * (1 + 1e-12);
    CHECK_MSG(r.rms_ab >= lo && r.rms_ab <= hi && r.rms_ba >= lo && r.rms_ba <= hi, "rms %.17g %.17g in [%g, %g]",
              r.rms_ab, r.rms_ba, lo, hi);
    CHECK(r.mean_ab >= lo && r.haus_ab <= hi && r.mean_ba >= lo && r.haus_ba <= hi);
    CHECK(r.haus_ab >= r.rms_ab && r.rms_ab >= r.mean_ab);
    CHECK_NEAR(r.diag, 2 * sqrt(3) * R, 1e-9); /* the octahedron's corners span [-R, R]^3 */
    CHECK_NEAR(r.psnr, 20 * log10(r.diag / r.rms), 1e-12);
    CHECK(r.psnr > 50 && r.psnr < 51.5); /* 20 log10(2 sqrt 3 / 0.01) = 50.79 */
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

static void test_symmetric_and_deterministic(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    CHECK(make_blob(ctx, 30, 40, 1.0, 0.02, 4, &a) == 0);
    CHECK(make_blob(ctx, 25, 37, 1.0, 0.02, 5, &b) == 0);
    srs_surfdist_result r1, r2, r3;
    srs_surfdist_opts o1 = {0, 1}, o3 = {0, 3};
    CHECK(srs_mesh_distance(ctx, &a, &b, &o1, &r1) == SRS_OK);
    CHECK(srs_mesh_distance(ctx, &b, &a, &o1, &r2) == SRS_OK);
    CHECK(srs_mesh_distance(ctx, &a, &b, &o3, &r3) == SRS_OK);
    /* swapping the inputs swaps the one-sided values, bit for bit */
    CHECK(r1.rms_ab == r2.rms_ba && r1.rms_ba == r2.rms_ab && r1.haus_ab == r2.haus_ba && r1.mean_ba == r2.mean_ab);
    CHECK(r1.rms == r2.rms && r1.hausdorff == r2.hausdorff && r1.mean == r2.mean);
    CHECK(r1.rms_ab != r1.rms_ba); /* (the two directions do differ here) */
    /* the thread count changes nothing */
    CHECK(memcmp(&r1, &r3, sizeof r1) == 0);
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

/* With the BVH and the vertex table in temporary files, the same bits for
 * any thread count; a .srm's arrays loaded into spilled stores are the
 * in-memory ones. */
static void test_spilled_is_identical(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    CHECK(make_blob(ctx, 30, 40, 1.0, 0.02, 4, &a) == 0);
    CHECK(make_blob(ctx, 25, 37, 1.0, 0.02, 5, &b) == 0);
    srs_surfdist_result ram, sp1, sp2;
    srs_surfdist_opts o1 = {0, 1}, o2 = {0, 2};
    CHECK(srs_mesh_distance(ctx, &a, &b, &o1, &ram) == SRS_OK);
    srs_store_pool pool;
    srs_store_pool_init(&pool, 1 << 20);
    pool.force_file = 1;
    CHECK(srs_mesh_distance_pool(ctx, &pool, &a, &b, &o1, &sp1) == SRS_OK);
    CHECK(srs_mesh_distance_pool(ctx, &pool, &a, &b, &o2, &sp2) == SRS_OK);
    CHECK(pool.spills >= 2 && pool.file_bytes == 0 && pool.ram_bytes == 0);
    CHECK(memcmp(&ram, &sp1, sizeof ram) == 0);
    CHECK(memcmp(&ram, &sp2, sizeof ram) == 0);
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_gen_params p;
    tu_gen_params(&p, "bipyramid:5", 3);
    srs_file *f = tu_gen_file(ctx, &p, NULL);
    CHECK(f != NULL);
    for (unsigned l = 0; f && l <= 3; l++) {
        srs_flatmesh heap, sp;
        srs_store ps, ts;
        CHECK(srs_file_flatmesh(ctx, f, l, &heap) == SRS_OK);
        CHECK(srs_file_flatmesh_pool(ctx, f, l, &pool, &ps, &ts, &sp) == SRS_OK);
        CHECK(srs_store_is_file(&ps) && srs_store_is_file(&ts));
        CHECK(heap.nv == sp.nv && heap.nf == sp.nf && !memcmp(heap.pos, sp.pos, 24 * heap.nv) &&
              !memcmp(heap.tri, sp.tri, 12 * heap.nf));
        srs_flatmesh_free(ctx, &heap);
        srs_store_free(ctx, &ps);
        srs_store_free(ctx, &ts);
    }
    srs_file_close(f);
    srs_ctx_free(ctx);
}

static void test_degenerate_faces(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0}, a2 = {0};
    CHECK(make_grid(ctx, 10, 10, 0, &a) == 0);
    CHECK(make_grid(ctx, 10, 10, 0.05, &b) == 0);
    /* a2 = a plus a zero-area face (collinear corners along the diagonal) */
    a2.nv = a.nv + 1, a2.nf = a.nf + 1;
    a2.pos = srs_malloc(ctx, a2.nv * 3 * sizeof(double));
    a2.tri = srs_malloc(ctx, a2.nf * 3 * sizeof(uint32_t));
    memcpy(a2.pos, a.pos, a.nv * 3 * sizeof(double));
    memcpy(a2.tri, a.tri, a.nf * 3 * sizeof(uint32_t));
    double *x = a2.pos + 3 * a.nv;
    x[0] = 0.5, x[1] = 0.5, x[2] = 0;
    uint32_t *t = a2.tri + 3 * a.nf;
    t[0] = 0, t[1] = (uint32_t)a.nv, t[2] = (uint32_t)a.nv - 1;
    srs_surfdist_result r, r2;
    srs_surfdist_opts o = {5000, 1};
    CHECK(srs_mesh_distance(ctx, &a, &b, &o, &r) == SRS_OK);
    CHECK(srs_mesh_distance(ctx, &a2, &b, &o, &r2) == SRS_OK);
    CHECK(r2.samples_ab == r.samples_ab); /* no samples on it */
    CHECK(r2.rms_ab == r.rms_ab && r2.rms_ba == r.rms_ba);
    CHECK_NEAR(r2.hausdorff, 0.05, 1e-15);
    /* as a target it is valid: B measured against a lone degenerate face + the grid */
    CHECK(srs_mesh_distance(ctx, &b, &a2, &o, &r2) == SRS_OK);
    CHECK_NEAR(r2.rms, 0.05, 1e-15);
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_flatmesh_free(ctx, &a2);
    srs_ctx_free(ctx);
}

static void test_errors(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0}, empty = {0};
    CHECK(make_grid(ctx, 2, 2, 0, &a) == 0);
    CHECK(copy_mesh(ctx, &a, &b) == 0);
    srs_surfdist_result r;
    CHECK(srs_mesh_distance(ctx, &empty, &b, NULL, &r) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "mesh A") != NULL);
    b.tri[4] = 99;
    CHECK(srs_mesh_distance(ctx, &a, &b, NULL, &r) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "mesh B face 1") != NULL);
    b.tri[4] = 1;
    b.pos[5] = NAN;
    CHECK(srs_mesh_distance(ctx, &a, &b, NULL, &r) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "vertex 1") != NULL);
    b.pos[5] = 0;
    for (uint64_t i = 0; i < b.nv; i++) b.pos[3 * i + 1] = 0; /* flattened to a line: zero area */
    CHECK(srs_mesh_distance(ctx, &a, &b, NULL, &r) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "zero total area") != NULL);
    srs_surfdist_opts o = {SRS_SURFDIST_SAMPLES_MAX + 1, 1};
    CHECK(srs_mesh_distance(ctx, &a, &a, &o, &r) == SRS_E_ARG);
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

static void test_srm_flatmesh_matches_export(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_gen_params p;
    tu_gen_params(&p, "torus", 3);
    tu_membuf buf = {0}, ply = {0};
    CHECK(srs_gen_write(ctx, &p, tu_membuf_sink(&buf)) == SRS_OK);
    srs_file *f;
    CHECK(tu_open_temp(ctx, buf.data, buf.len, NULL, &f) == SRS_OK);
    if (f) {
        for (unsigned l = 0; l <= 3; l++) {
            srs_flatmesh direct = {0}, parsed = {0};
            srs_export_opts eo = {.level = l, .format = SRS_FMT_PLY, .binary = 1, .ply_float64 = 1};
            ply.len = 0;
            CHECK(srs_file_flatmesh(ctx, f, l, &direct) == SRS_OK);
            CHECK(srs_export_mesh(ctx, f, &eo, tu_membuf_sink(&ply)) == SRS_OK);
            CHECK(srs_mesh_parse(ctx, ply.data, ply.len, SRS_FMT_PLY, &parsed) == SRS_OK);
            CHECK(direct.nv == parsed.nv && direct.nf == parsed.nf);
            if (direct.nv == parsed.nv && direct.nf == parsed.nf) {
                CHECK(memcmp(direct.pos, parsed.pos, direct.nv * 3 * sizeof(double)) == 0);
                CHECK(memcmp(direct.tri, parsed.tri, direct.nf * 3 * sizeof(uint32_t)) == 0);
            }
            srs_flatmesh_free(ctx, &direct);
            srs_flatmesh_free(ctx, &parsed);
        }
        srs_flatmesh m = {0};
        CHECK(srs_file_flatmesh(ctx, f, 4, &m) == SRS_E_ARG && m.pos == NULL);
    }
    srs_file_close(f);
    tu_membuf_free(&buf);
    tu_membuf_free(&ply);
    srs_ctx_free(ctx);
}

static void test_data_bunny_translated(void)
{
    char path[512];
    if (!test_data_path(path, sizeof path, "bunny-octa6.off")) SKIP("no ../shared/data (set SRS_DATA)");
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh a = {0}, b = {0};
    int rc = tu_parse_file(ctx, path, &a);
    if (rc == -1) { srs_ctx_free(ctx); SKIP("cannot read %s", path); }
    CHECK(rc == SRS_OK);
    CHECK(copy_mesh(ctx, &a, &b) == 0);
    double t[3] = {3e-4, -2e-4, 1e-4}, tn = sqrt(14e-8);
    for (uint64_t v = 0; v < b.nv; v++)
        for (int k = 0; k < 3; k++) b.pos[3 * v + k] += t[k];
    srs_surfdist_result r;
    srs_surfdist_opts o = {0, 2};
    CHECK(srs_mesh_distance(ctx, &a, &b, &o, &r) == SRS_OK);
    /* every point p + t lies on B: no distance exceeds |t| */
    CHECK(r.hausdorff <= tn * (1 + 1e-9) && r.rms > 0.1 * tn && r.mean <= r.rms);
    CHECK(r.samples_ab >= 100000); /* 10 x 16386 vertices */
    srs_flatmesh_free(ctx, &a);
    srs_flatmesh_free(ctx, &b);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_point_triangle_regions);
    RUN(test_point_triangle_bruteforce);
    RUN(test_point_triangle_degenerate);
    RUN(test_point_triangle_sliver);
    RUN(test_bvh_matches_bruteforce);
    RUN(test_bvh_rejects_bad_input);
    RUN(test_lattice_samples);
    RUN(test_distance_matches_bruteforce);
    RUN(test_identical_is_zero);
    RUN(test_shifted_grid);
    RUN(test_sphere_scaled);
    RUN(test_symmetric_and_deterministic);
    RUN(test_spilled_is_identical);
    RUN(test_degenerate_faces);
    RUN(test_errors);
    RUN(test_srm_flatmesh_matches_export);
    RUN(test_data_bunny_translated);
    return test_summary();
}
