/* test_frame.c -- local frames of odd vertices (frame.h). */
#include "stencil/frame.h"
#include "testutil.h"
#include "util.h"

#include <stdint.h>

static uint64_t rs = 12345;
static double urand(void) { return (double)(tu_rand(&rs) >> 11) / 4503599627370496.0 - 1; } /* [-1, 1) */

static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static void rnd3(double *v, double s) { for (int i = 0; i < 3; i++) v[i] = s * urand(); }
static double dist(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* orthonormal and right-handed to the 1e-15 level */
static int orthonormal(const srs_frame *f, double *worst)
{
    double c[3], w = 0;
    w = fmax(w, fabs(dot(f->t1, f->t2)));
    w = fmax(w, fabs(dot(f->t1, f->n)));
    w = fmax(w, fabs(dot(f->t2, f->n)));
    w = fmax(w, fabs(dot(f->t1, f->t1) - 1));
    w = fmax(w, fabs(dot(f->t2, f->t2) - 1));
    w = fmax(w, fabs(dot(f->n, f->n) - 1));
    cross(f->t1, f->t2, c);
    w = fmax(w, dist(c, f->n));
    *worst = w;
    return w < 1e-15 && isfinite(w);
}

enum { C_REGULAR, C_BOUNDARY, C_ONE_FLAT, C_BOTH_FLAT, C_FOLDED, C_COINCIDENT, C_ZERO_EDGE,
       C_ALL_SAME, C_BOUNDARY_FLAT, C_KINDS };
static const char *cname[C_KINDS] = {"regular", "boundary", "one-flat", "both-flat", "folded",
                                     "coincident", "zero-edge", "all-same", "boundary-flat"};
static const int expect[C_KINDS] = {0, 0, 0, 1, 1, 1, 3, 3, 1};

/* a configuration of the given kind; returns b1 or NULL */
static const double *make(int kind, double *a0, double *a1, double *b0, double *b1)
{
    rnd3(a0, 10);
    rnd3(a1, 10);
    rnd3(b0, 10);
    rnd3(b1, 10);
    double s = urand(), t = urand();
    switch (kind) {
    case C_BOUNDARY: return NULL;
    case C_ONE_FLAT:  /* b0 on the edge's line: zero area, the other face decides */
        for (int i = 0; i < 3; i++) b0[i] = a0[i] + 2 * s * (a1[i] - a0[i]);
        break;
    case C_BOTH_FLAT:
        for (int i = 0; i < 3; i++) {
            b0[i] = a0[i] + 3 * s * (a1[i] - a0[i]);
            b1[i] = a0[i] + 3 * t * (a1[i] - a0[i]);
        }
        break;
    case C_FOLDED:  /* b1 = b0: the two normals cancel */
        for (int i = 0; i < 3; i++) b1[i] = b0[i];
        break;
    case C_COINCIDENT:  /* b0 = a0 and b1 = a1: both faces degenerate */
        for (int i = 0; i < 3; i++) b0[i] = a0[i], b1[i] = a1[i];
        break;
    case C_ZERO_EDGE:
        for (int i = 0; i < 3; i++) a1[i] = a0[i];
        break;
    case C_ALL_SAME:
        for (int i = 0; i < 3; i++) a1[i] = b0[i] = b1[i] = a0[i];
        break;
    case C_BOUNDARY_FLAT:
        for (int i = 0; i < 3; i++) b0[i] = a1[i] + s * (a1[i] - a0[i]);
        return NULL;
    default: break;
    }
    return b1;
}

static void test_orthonormal_and_codes(void)
{
    int seen[C_KINDS] = {0};
    for (int it = 0; it < 20000; it++) {
        int kind = it % C_KINDS;
        double a0[3], a1[3], b0[3], b1s[3];
        const double *b1 = make(kind, a0, a1, b0, b1s);
        srs_frame f;
        int code = srs_frame_compute(a0, a1, b0, b1, &f);
        double w;
        CHECK_MSG(orthonormal(&f, &w), "%s: off by %g", cname[kind], w);
        CHECK_MSG(code == expect[kind], "%s: code %d, expected %d", cname[kind], code,
                  expect[kind]);
        seen[kind] += code == expect[kind];
        if (kind == C_FOLDED) {  /* the normal of one face (equal areas: either) */
            double e[3], x[3], n0[3];
            for (int i = 0; i < 3; i++) e[i] = a1[i] - a0[i], x[i] = b0[i] - a0[i];
            cross(e, x, n0);
            double c = dot(n0, f.n) / sqrt(dot(n0, n0));
            CHECK_NEAR(fabs(c), 1, 1e-12);
        }
        if (kind == C_BOTH_FLAT || kind == C_COINCIDENT) {  /* orthogonal to the edge */
            double e[3];
            for (int i = 0; i < 3; i++) e[i] = a1[i] - a0[i];
            CHECK(fabs(dot(e, f.n)) <= 1e-14 * sqrt(dot(e, e)));
        }
        if (kind == C_ALL_SAME) {
            CHECK(f.n[0] == 0 && f.n[1] == 0 && f.n[2] == 1);
            CHECK(f.t1[0] == 0 && f.t1[1] == 1 && f.t1[2] == 0);
        }
    }
    for (int k = 0; k < C_KINDS; k++) CHECK(seen[k] > 0);
}

/* Whenever the normal comes from the faces it is orthogonal to the edge,
 * so t1 is the edge direction a0 -> a1 itself. */
static void test_t1_is_edge(void)
{
    const int kinds[] = {C_REGULAR, C_BOUNDARY, C_ONE_FLAT, C_BOTH_FLAT, C_FOLDED, C_COINCIDENT,
                         C_BOUNDARY_FLAT};
    for (int it = 0; it < 7000; it++) {
        int kind = kinds[it % 7];
        double a0[3], a1[3], b0[3], b1s[3], e[3];
        const double *b1 = make(kind, a0, a1, b0, b1s);
        srs_frame f;
        srs_frame_compute(a0, a1, b0, b1, &f);
        double l = sqrt((a1[0] - a0[0]) * (a1[0] - a0[0]) + (a1[1] - a0[1]) * (a1[1] - a0[1]) +
                        (a1[2] - a0[2]) * (a1[2] - a0[2]));
        for (int i = 0; i < 3; i++) e[i] = (a1[i] - a0[i]) / l;
        CHECK_MSG(dist(e, f.t1) < 1e-14, "%s: |t1 - e| = %g", cname[kind], dist(e, f.t1));
    }
}

/* Counter-clockwise faces in the xy plane, seen from +z: n = +z, t1 = +x,
 * t2 = +y; a bent second face keeps n on the ccw side of both faces. */
static void test_ccw_side(void)
{
    const double a0[3] = {0, 0, 0}, a1[3] = {2, 0, 0}, b0[3] = {0.7, 1.5, 0},
                 b1[3] = {1.1, -0.8, 0};
    srs_frame f;
    CHECK(srs_frame_compute(a0, a1, b0, b1, &f) == 0);
    CHECK(fabs(f.n[0]) < 1e-16 && fabs(f.n[1]) < 1e-16 && fabs(f.n[2] - 1) < 1e-16);
    CHECK(fabs(f.t1[0] - 1) < 1e-16 && fabs(f.t2[1] - 1) < 1e-16);
    /* the same two faces from the other end: n stays, t1 and t2 flip */
    CHECK(srs_frame_compute(a1, a0, b1, b0, &f) == 0);
    CHECK(fabs(f.n[2] - 1) < 1e-16 && fabs(f.t1[0] + 1) < 1e-16 && fabs(f.t2[1] + 1) < 1e-16);
    /* the wings swapped: both faces clockwise, n flips */
    CHECK(srs_frame_compute(a0, a1, b1, b0, &f) == 0);
    CHECK(fabs(f.n[2] + 1) < 1e-16);
    /* boundary edge: the one face */
    CHECK(srs_frame_compute(a0, a1, b0, NULL, &f) == 0);
    CHECK(fabs(f.n[2] - 1) < 1e-16);
    /* each face tilted by up to 45 degrees (normals at most 90 degrees apart):
     * n stays on the ccw side of both faces */
    for (int it = 0; it < 1000; it++) {
        double z0 = urand(), z1 = urand();
        double c0[3] = {0.7, 1.0, z0}, c1[3] = {1.1, -1.0, z1}, e[3] = {2, 0, 0}, x[3], m[3];
        CHECK(srs_frame_compute(a0, a1, c0, c1, &f) == 0);
        cross(e, c0, m);
        CHECK(dot(m, f.n) > 0);
        for (int i = 0; i < 3; i++) x[i] = c1[i] - a1[i];
        double me[3] = {-2, 0, 0};
        cross(me, x, m);
        CHECK(dot(m, f.n) > 0);
    }
}

/* random rotation from a unit quaternion */
static void rotation(double R[9])
{
    double q[4], l = 0;
    for (int i = 0; i < 4; i++) q[i] = urand(), l += q[i] * q[i];
    l = sqrt(l);
    double w = q[0] / l, x = q[1] / l, y = q[2] / l, z = q[3] / l;
    double M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                   2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                   2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    memcpy(R, M, sizeof M);
}
static void apply(const double R[9], const double *T, const double *p, double *o)
{
    for (int i = 0; i < 3; i++)
        o[i] = R[3 * i] * p[0] + R[3 * i + 1] * p[1] + R[3 * i + 2] * p[2] + (T ? T[i] : 0);
}

static void test_rigid_motion(void)
{
    for (int it = 0; it < 3000; it++) {
        int kind = it % 3 == 0 ? C_BOUNDARY : it % 3 == 1 ? C_ONE_FLAT : C_REGULAR;
        double a0[3], a1[3], b0[3], b1s[3], R[9], T[3];
        const double *b1 = make(kind, a0, a1, b0, b1s);
        rotation(R);
        rnd3(T, 100);
        double ra0[3], ra1[3], rb0[3], rb1[3];
        apply(R, T, a0, ra0);
        apply(R, T, a1, ra1);
        apply(R, T, b0, rb0);
        apply(R, T, b1s, rb1);
        srs_frame f, g;
        srs_frame_compute(a0, a1, b0, b1, &f);
        CHECK(srs_frame_compute(ra0, ra1, rb0, b1 ? rb1 : NULL, &g) == 0);
        double v[3];
        apply(R, NULL, f.t1, v);
        CHECK_MSG(dist(v, g.t1) < 1e-11, "%s t1 %g", cname[kind], dist(v, g.t1));
        apply(R, NULL, f.t2, v);
        CHECK(dist(v, g.t2) < 1e-11);
        apply(R, NULL, f.n, v);
        CHECK(dist(v, g.n) < 1e-11);
    }
}

/* The frame is scale-free: power-of-two scalings give the identical frame,
 * and extreme magnitudes neither overflow nor underflow. */
static void test_scale(void)
{
    srs_frame g;
    for (int it = 0; it < 1000; it++) {
        double a0[3], a1[3], b0[3], b1[3];
        make(C_REGULAR, a0, a1, b0, b1);
        srs_frame f;
        srs_frame_compute(a0, a1, b0, b1, &f);
        const double sc[4] = {0x1p-1000, 0x1p-60, 0x1p+60, 0x1p+1000};
        for (int s = 0; s < 4; s++) {
            double p[4][3];
            for (int i = 0; i < 3; i++)
                p[0][i] = a0[i] * sc[s], p[1][i] = a1[i] * sc[s], p[2][i] = b0[i] * sc[s],
                p[3][i] = b1[i] * sc[s];
            CHECK(srs_frame_compute(p[0], p[1], p[2], p[3], &g) == 0);
            CHECK(memcmp(&f, &g, sizeof f) == 0);
        }
    }
    /* non-finite input still gives a valid frame */
    const double bad[3] = {NAN, 0, 0}, z0[3] = {0, 0, 0}, z1[3] = {1, 0, 0};
    CHECK(srs_frame_compute(bad, z1, z1, NULL, &g) == 3);
    double w;
    CHECK(orthonormal(&g, &w));
    CHECK(srs_frame_compute(z0, z1, (const double[3]){0, INFINITY, 0}, z1, &g) == 3);
    CHECK(g.n[2] == 1);
    /* a tiny edge next to a huge wing is still an edge */
    const double a0[3] = {0, 0, 0}, a1[3] = {1e-9, 0, 0}, b0[3] = {0, 1e9, 0};
    srs_frame f;
    CHECK(srs_frame_compute(a0, a1, b0, NULL, &f) == 0);
    CHECK(f.t1[0] == 1 && f.n[2] == 1);
}

static void test_local_roundtrip(void)
{
    for (int it = 0; it < 1000; it++) {
        double a0[3], a1[3], b0[3], b1[3], v[3], c[3], w[3];
        make(it % C_KINDS, a0, a1, b0, b1);
        srs_frame f;
        srs_frame_compute(a0, a1, b0, b1, &f);
        rnd3(v, 3);
        srs_frame_to_local(&f, v, c);
        CHECK_NEAR(c[2], dot(f.n, v), 1e-15);
        srs_frame_from_local(&f, c, w);
        CHECK(dist(v, w) < 1e-14);
        srs_frame_to_local(&f, f.t2, c);
        CHECK(fabs(c[0]) < 1e-15 && fabs(c[1] - 1) < 1e-15 && fabs(c[2]) < 1e-15);
    }
}

int main(void)
{
    RUN(test_orthonormal_and_codes);
    RUN(test_t1_is_edge);
    RUN(test_ccw_side);
    RUN(test_rigid_motion);
    RUN(test_scale);
    RUN(test_local_roundtrip);
    return test_summary();
}
