/* test_pcrd.c -- convex hulls of truncation tables (pcrd.h) and the
 * truncation points the zerotree encoder records (zerotree.h). */
#include "coder/pcrd.h"
#include "testutil.h"
#include "topo_meshes.h"
#include "util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Random tables: the hull keeps the first and last points, its bytes rise,
 * its slopes fall, no table point lies below it, and pick() finds the last
 * hull point of slope >= lambda. */
static void test_hull(void)
{
    uint64_t s = 5;
    for (int trial = 0; trial < 200; trial++) {
        size_t n = 1 + tu_rand(&s) % 60;
        srs_zt_point p[64], h[64];
        double slope[64];
        uint64_t bytes = 0;
        double d = 1e6;
        for (size_t i = 0; i < n; i++) {
            if (i) bytes += tu_rand(&s) % 20; /* repeats allowed */
            if (i) d -= (double)(tu_rand(&s) % 1000) - (tu_rand(&s) % 8 == 0 ? 300 : 0);
            p[i] = (srs_zt_point){.decisions = i, .bytes = bytes, .dist = d, .planes_done = 0};
        }
        memcpy(h, p, sizeof p);
        size_t m = srs_pcrd_hull(h, n, slope);
        CHECK(m >= 1 && m <= n);
        CHECK(h[0].decisions == 0 || h[0].bytes == 0);
        CHECK(h[m - 1].decisions == p[n - 1].decisions || h[m - 1].bytes == 0);
        CHECK(isinf(slope[0]));
        for (size_t i = 1; i < m; i++) {
            CHECK(h[i].bytes > h[i - 1].bytes);
            if (i > 1) CHECK(slope[i] < slope[i - 1]);
        }
        /* every point a decoder can stop at (the last of its byte count)
         * lies on or above the hull's segments */
        for (size_t i = 0; i < n; i++) {
            if (i + 1 < n && p[i + 1].bytes == p[i].bytes) continue;
            for (size_t k = 1; k < m; k++)
                if (p[i].bytes >= h[k - 1].bytes && p[i].bytes <= h[k].bytes) {
                    double t = (double)(p[i].bytes - h[k - 1].bytes) / (double)(h[k].bytes - h[k - 1].bytes);
                    double line = h[k - 1].dist + t * (h[k].dist - h[k - 1].dist);
                    CHECK_MSG(p[i].dist >= line - 1e-6 * fabs(line) - 1e-9 || p[i].bytes == h[k - 1].bytes,
                              "trial %d: point %zu below the hull", trial, i);
                }
        }
        for (int q = 0; q < 10; q++) {
            double lam = (double)(tu_rand(&s) % 200) - 50;
            size_t k = srs_pcrd_pick(slope, m, lam);
            CHECK(slope[k] >= lam && (k + 1 == m || slope[k + 1] < lam));
        }
    }
}

/* The recorded bytes of a truncation point suffice: the prefix of that
 * length of the final stream decodes at least that many decisions, and
 * the distortion recorded falls with the decisions (up to the forced
 * showing at plane 0). */
static void test_trace_bound(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    uint32_t fv[3 * TM_MAX_F], nv, nf = tm_octa(fv, &nv);
    double pos[18] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    CHECK(srs_basemesh_build(ctx, nv, nf, fv, pos, &m) == 0);
    srs_zt_tree t;
    CHECK(srs_zt_tree_build(ctx, &m, 4, &t) == 0);
    double *cq = malloc(3 * (size_t)t.count * sizeof *cq), *out = malloc(3 * (size_t)t.count * sizeof *out);
    uint64_t s = 9;
    for (size_t i = 0; i < 3 * (size_t)t.count; i++)
        cq[i] = ((double)(tu_rand(&s) % 20001) - 10000) / (double)(1u << (2 * t.level[i / 3]));
    for (unsigned lag = 0; lag <= 2; lag++) {
        srs_rc_enc e;
        srs_rc_enc_init(&e, ctx, SIZE_MAX);
        srs_zt_trace tr = {NULL, 0, 0};
        CHECK(srs_zt_encode(ctx, &t, cq, 14, lag, &e, &tr, NULL) == 0);
        CHECK(srs_rc_enc_finish(&e) == 0);
        CHECK(tr.len > 10 && tr.a[0].bytes == 0 && tr.a[tr.len - 1].decisions == e.decisions);
        int bad = 0;
        for (size_t i = 1; i < tr.len && !bad; i += 7) {
            size_t n = tr.a[i].bytes < e.len ? (size_t)tr.a[i].bytes : e.len;
            srs_rc_dec d;
            srs_rc_dec_init(&d, e.buf, n);
            srs_zt_stats st;
            CHECK(srs_zt_decode(ctx, &t, 14, lag, &d, out, &st) == 0);
            CHECK_MSG(st.decisions >= tr.a[i].decisions, "lag %u point %zu: %llu bytes decode %llu of %llu decisions",
                      lag, i, (unsigned long long)n, (unsigned long long)st.decisions,
                      (unsigned long long)tr.a[i].decisions);
            if (st.decisions < tr.a[i].decisions) bad = 1;
        }
        CHECK(tr.a[tr.len - 1].dist < tr.a[0].dist * 1e-3);
        free(tr.a);
        srs_rc_enc_free(&e);
    }
    free(cq);
    free(out);
    srs_zt_tree_free(ctx, &t);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_hull);
    RUN(test_trace_bound);
    return test_summary();
}
