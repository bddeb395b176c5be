/* embree_vs_bvh.c -- the remesher's two surface queries, answered by the
 * project's own hierarchies (src/remesh/raycast.c for the line hits,
 * src/mesh/bvh.h for the closest points) and by Embree 3 (Debian's
 * libembree-dev), on the same queries, one thread, timed in the same run.
 *
 * Queries imitate the placement: a point on a random input face, moved
 * along the face normal by up to +-H (H = 0.002 x diagonal), with the
 * normal turned by noise of 0.2 as its direction; the line is searched
 * both ways up to T = 0.01 x diagonal for the nearest hit on a face whose
 * normal points along the direction (raycast.c's rule), and the closest
 * point of the input to the same point is found.
 *
 * Embree traces in float: the line is two rays (d and -d, an intersection
 * filter keeps faces facing d); its point query only walks the tree, each
 * candidate face being measured by srs_closest_on_triangle in double, so
 * the distances are the same function as the own BVH's. Agreement of the
 * answers is reported beside the times.
 *
 *   make B=build lib; cc -O2 -Isrc -Iinclude bench/embree_vs_bvh.c build/libsrstream.a -lembree3 -lzstd -lxxhash -lm -lpthread
 *   a.out MESH.ply [QUERIES]          (binary PLY as bench/refine_ply.c writes)
 *
 * A benchmark only: the library does not link Embree. */
#define _POSIX_C_SOURCE 200809L
#include "mesh/bvh.h"
#include "remesh/remesh.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void die(const char *m)
{
    fprintf(stderr, "embree_vs_bvh: %s\n", m);
    exit(1);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static double unit(void) /* [0, 1) */
{
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

/* the binary little-endian PLY of refine_ply.c: float x y z, uchar 3 + int32 x 3 */
static void load_ply(const char *path, double **pos, uint64_t *nv, uint32_t **tri, uint64_t *nf)
{
    FILE *f = fopen(path, "rb");
    if (!f) die("cannot open the mesh");
    char line[256];
    unsigned long long v = 0, t = 0;
    while (fgets(line, sizeof line, f) && strncmp(line, "end_header", 10)) {
        sscanf(line, "element vertex %llu", &v);
        sscanf(line, "element face %llu", &t);
    }
    if (!v || !t || v > UINT32_MAX || t > UINT32_MAX / 3) die("not a refine_ply mesh");
    *pos = malloc(v * 3 * sizeof **pos);
    *tri = malloc(t * 3 * sizeof **tri);
    float *fv = malloc(v * 3 * sizeof *fv);
    if (!*pos || !*tri || !fv) die("out of memory");
    if (fread(fv, sizeof *fv, v * 3, f) != v * 3) die("short vertex data");
    for (uint64_t i = 0; i < v * 3; i++) (*pos)[i] = fv[i];
    free(fv);
    for (uint64_t i = 0; i < t; i++) {
        unsigned char rec[13];
        if (fread(rec, 1, 13, f) != 13 || rec[0] != 3) die("bad face record");
        memcpy(*tri + 3 * i, rec + 1, 12);
        for (int k = 0; k < 3; k++)
            if ((*tri)[3 * i + k] >= v) die("bad face index");
    }
    fclose(f);
    *nv = v, *nf = t;
}

/* ---- Embree: the two-way line, faces facing d only ---------------------- */

typedef struct {
    struct RTCIntersectContext base; /* first: Embree passes a pointer to it */
    const double *fn;         /* unit face normals, double */
    float sign;               /* +1 for the ray along d, -1 for the one along -d */
} line_ctx;

static void facing_filter(const struct RTCFilterFunctionNArguments *a)
{
    const line_ctx *c = (const line_ctx *)a->context;
    for (unsigned i = 0; i < a->N; i++) {
        if (a->valid[i] != -1) continue;
        /* the SOA layouts of rtcore_ray.h (its accessors are C++ only):
         * dir_x/y/z at floats 4N, 5N, 6N; primID at word 5N of the hit */
        const float *ray = (const float *)a->ray;
        unsigned prim = ((const unsigned *)a->hit)[5 * a->N + i];
        const double *n = c->fn + 3 * (size_t)prim;
        double d = n[0] * ray[4 * a->N + i] + n[1] * ray[5 * a->N + i] + n[2] * ray[6 * a->N + i];
        if (d * c->sign <= 0) a->valid[i] = 0;
    }
}

static int embree_line(RTCScene sc, line_ctx *c, const double o[3], const double d[3], double tmax, double hit[3])
{
    double best = INFINITY;
    for (int dir = 0; dir < 2; dir++) {
        float s = dir ? -1.0f : 1.0f;
        struct RTCRayHit rh;
        rh.ray.org_x = (float)o[0], rh.ray.org_y = (float)o[1], rh.ray.org_z = (float)o[2];
        rh.ray.dir_x = s * (float)d[0], rh.ray.dir_y = s * (float)d[1], rh.ray.dir_z = s * (float)d[2];
        rh.ray.tnear = 0, rh.ray.tfar = (float)(best < tmax ? best : tmax);
        rh.ray.mask = UINT32_MAX, rh.ray.flags = 0, rh.ray.time = 0, rh.ray.id = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        c->sign = s;
        rtcIntersect1(sc, &c->base, &rh);
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID && rh.ray.tfar < best) {
            best = rh.ray.tfar;
            for (int k = 0; k < 3; k++) hit[k] = o[k] + s * best * d[k];
        }
    }
    return best < INFINITY;
}

/* ---- Embree: closest point, measured in double -------------------------- */

typedef struct {
    const double *pos;
    const uint32_t *tri;
    const double *p; /* the query point in double (Embree's is rounded to float) */
    double best;
    uint32_t face;
} near_state;

static bool near_cb(struct RTCPointQueryFunctionArguments *a)
{
    near_state *s = a->userPtr;
    const uint32_t *t = s->tri + 3 * (size_t)a->primID;
    double d = srs_closest_on_triangle(s->p, s->pos + 3 * (size_t)t[0], s->pos + 3 * (size_t)t[1],
                                       s->pos + 3 * (size_t)t[2], NULL);
    if (d < s->best) {
        s->best = d, s->face = a->primID;
        a->query->radius = (float)sqrt(d) * (1 + 1e-6f) + 1e-30f; /* float rounding: never prune the answer */
        return true;
    }
    return false;
}

int main(int argc, char **argv)
{
    if (argc < 2) die("usage: embree_vs_bvh MESH.ply [QUERIES]");
    unsigned long nq = argc > 2 ? strtoul(argv[2], NULL, 10) : 200000;
    double *pos;
    uint32_t *tri;
    uint64_t nv, nf;
    load_ply(argv[1], &pos, &nv, &tri, &nf);
    double lo[3], hi[3];
    for (int k = 0; k < 3; k++) lo[k] = hi[k] = pos[k];
    for (uint64_t i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++) {
            if (pos[3 * i + k] < lo[k]) lo[k] = pos[3 * i + k];
            if (pos[3 * i + k] > hi[k]) hi[k] = pos[3 * i + k];
        }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));
    double *fn = malloc(nf * 3 * sizeof *fn);
    double *qo = malloc(nq * 3 * sizeof *qo), *qd = malloc(nq * 3 * sizeof *qd);
    if (!fn || !qo || !qd) die("out of memory");
    for (uint64_t t = 0; t < nf; t++) {
        const double *a = pos + 3 * (size_t)tri[3 * t], *b = pos + 3 * (size_t)tri[3 * t + 1],
                     *c = pos + 3 * (size_t)tri[3 * t + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double *n = fn + 3 * t;
        n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
        double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (l > 0) n[0] /= l, n[1] /= l, n[2] /= l;
    }
    for (unsigned long i = 0; i < nq; i++) {
        uint64_t t = (uint64_t)(unit() * (double)nf);
        double r = unit(), s = unit();
        if (r + s > 1) r = 1 - r, s = 1 - s;
        const double *a = pos + 3 * (size_t)tri[3 * t], *b = pos + 3 * (size_t)tri[3 * t + 1],
                     *c = pos + 3 * (size_t)tri[3 * t + 2];
        double h = (2 * unit() - 1) * 0.002 * diag, l = 0;
        for (int k = 0; k < 3; k++) {
            qd[3 * i + k] = fn[3 * t + k] + 0.2 * (2 * unit() - 1);
            l += qd[3 * i + k] * qd[3 * i + k];
        }
        for (int k = 0; k < 3; k++) {
            qd[3 * i + k] /= sqrt(l);
            qo[3 * i + k] = a[k] + r * (b[k] - a[k]) + s * (c[k] - a[k]) + h * fn[3 * t + k];
        }
    }
    double tmax = 0.01 * diag;
    printf("mesh %s: %llu vertices, %llu faces; %lu queries, one thread, CPU seconds\n", argv[1],
           (unsigned long long)nv, (unsigned long long)nf, nq);

    /* own */
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_raybvh *ray;
    srs_bvh *bvh;
    double t0 = now();
    if (srs_raybvh_build(ctx, pos, nv, tri, nf, &ray)) die("raybvh build failed");
    double t_rb = now() - t0;
    t0 = now();
    if (srs_bvh_build(ctx, pos, nv, tri, nf, &bvh)) die("bvh build failed");
    double t_bb = now() - t0;
    double *own_hit = malloc(nq * 3 * sizeof *own_hit), *own_d2 = malloc(nq * sizeof *own_d2);
    char *own_ok = malloc(nq);
    if (!own_hit || !own_d2 || !own_ok) die("out of memory");
    t0 = now();
    for (unsigned long i = 0; i < nq; i++) {
        uint32_t f;
        own_ok[i] = (char)srs_raybvh_hit(ray, qo + 3 * i, qd + 3 * i, tmax, own_hit + 3 * i, &f);
    }
    double t_rq = now() - t0;
    t0 = now();
    for (unsigned long i = 0; i < nq; i++) own_d2[i] = srs_bvh_nearest(bvh, qo + 3 * i, SRS_NONE, NULL);
    double t_nq = now() - t0;

    /* Embree */
    RTCDevice dev = rtcNewDevice("threads=1");
    if (!dev) die("rtcNewDevice failed");
    t0 = now();
    RTCScene sc = rtcNewScene(dev);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *ev = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv);
    unsigned *ei = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nf);
    if (!ev || !ei) die("Embree buffers failed");
    for (uint64_t i = 0; i < nv * 3; i++) ev[i] = (float)pos[i];
    memcpy(ei, tri, nf * 3 * sizeof *tri);
    rtcSetGeometryIntersectFilterFunction(g, facing_filter);
    rtcCommitGeometry(g);
    rtcAttachGeometry(sc, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(sc);
    double t_eb = now() - t0;
    line_ctx lc;
    rtcInitIntersectContext(&lc.base);
    lc.fn = fn;
    unsigned long agree_hit = 0, both_miss = 0, only_own = 0, only_em = 0;
    double worst_hit = 0;
    t0 = now();
    double hit[3];
    char *em_ok = malloc(nq);
    double *em_hit = malloc(nq * 3 * sizeof *em_hit);
    if (!em_ok || !em_hit) die("out of memory");
    for (unsigned long i = 0; i < nq; i++) {
        em_ok[i] = (char)embree_line(sc, &lc, qo + 3 * i, qd + 3 * i, tmax, hit);
        memcpy(em_hit + 3 * i, hit, sizeof hit);
    }
    double t_er = now() - t0;
    for (unsigned long i = 0; i < nq; i++) {
        if (own_ok[i] && em_ok[i]) {
            double e = 0;
            for (int k = 0; k < 3; k++) e += (own_hit[3 * i + k] - em_hit[3 * i + k]) * (own_hit[3 * i + k] - em_hit[3 * i + k]);
            e = sqrt(e) / diag;
            if (e < 1e-5) agree_hit++;
            if (e > worst_hit) worst_hit = e;
        } else if (!own_ok[i] && !em_ok[i]) both_miss++;
        else if (own_ok[i]) only_own++;
        else only_em++;
    }
    double worst_d = 0;
    t0 = now();
    double *em_d2 = malloc(nq * sizeof *em_d2);
    if (!em_d2) die("out of memory");
    for (unsigned long i = 0; i < nq; i++) {
        near_state st = {pos, tri, qo + 3 * i, INFINITY, 0};
        struct RTCPointQuery q = {(float)qo[3 * i], (float)qo[3 * i + 1], (float)qo[3 * i + 2], 0, INFINITY};
        struct RTCPointQueryContext pc;
        rtcInitPointQueryContext(&pc);
        rtcPointQuery(sc, &q, &pc, near_cb, &st);
        em_d2[i] = st.best;
    }
    double t_en = now() - t0;
    unsigned long same_d = 0;
    for (unsigned long i = 0; i < nq; i++) {
        double e = fabs(sqrt(em_d2[i]) - sqrt(own_d2[i])) / diag;
        if (e <= 1e-9) same_d++;
        if (e > worst_d) worst_d = e;
    }
    printf("  build          own ray BVH %.3f s, own closest-point BVH %.3f s; Embree %.3f s (one scene for both)\n",
           t_rb, t_bb, t_eb);
    printf("  line hits      own %.3f s (%.2f M/s), Embree %.3f s (%.2f M/s): Embree / own time %.2f\n", t_rq,
           nq / t_rq / 1e6, t_er, nq / t_er / 1e6, t_er / t_rq);
    printf("                 same hit (within 1e-5 diag) %lu, both miss %lu, only own %lu, only Embree %lu; "
           "largest difference %.2e diag\n",
           agree_hit, both_miss, only_own, only_em, worst_hit);
    printf("  closest point  own %.3f s (%.2f M/s), Embree %.3f s (%.2f M/s): Embree / own time %.2f\n", t_nq,
           nq / t_nq / 1e6, t_en, nq / t_en / 1e6, t_en / t_nq);
    printf("                 same distance (within 1e-9 diag) %lu of %lu; largest difference %.2e diag\n", same_d,
           nq, worst_d);
    rtcReleaseScene(sc);
    rtcReleaseDevice(dev);
    srs_raybvh_free(ctx, ray);
    srs_bvh_free(ctx, bvh);
    srs_ctx_free(ctx);
    free(pos), free(tri), free(fn), free(qo), free(qd), free(own_hit), free(own_d2), free(own_ok);
    free(em_ok), free(em_hit), free(em_d2);
    return 0;
}
