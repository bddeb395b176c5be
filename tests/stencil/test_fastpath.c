/*
 * test_fastpath.c -- the fast paths of the transform give bitwise the results of
 * the straightforward code they replace: srs_frame_compute against
 * srs_frame_compute_reference (frame.c's general path), on random,
 * degenerate, near-threshold and extreme-magnitude inputs; the file-order
 * iterator of butterfly.h (srs_odd_iter) against srs_porder + srs_gp_id,
 * and its row-arithmetic stencils against the general lattice derivation
 * (srs_butterfly_patch_points) and the ring-based srs_butterfly_stencil on
 * every odd vertex, the lattice derivation against the rings wherever it
 * decides.
 */
#include "stencil/frame.h"
#include "pass/lift.h"
#include "fit/optimize.h"
#include "testutil.h"
#include "util.h"
#include "topo_meshes.h"

#include <float.h>
#include <stdint.h>

/* ---- inputs -------------------------------------------------------------- */

static uint64_t rs = 987654321;
static uint64_t rnd64(void) { return tu_rand(&rs); }
static double urand(void) { return (double)(rnd64() >> 11) / 4503599627370496.0 - 1; }

/* Points of many kinds: random, degenerate (coincident, collinear, folded),
 * tiny perturbations of degenerate ones (near the 1e-12 thresholds), huge
 * and tiny magnitudes, and non-finite values. */
static void make_case(int kind, double p[4][3], int *has_b1)
{
    double sc = ldexp(1.0, (int)(rnd64() % 40) - 20);
    for (int k = 0; k < 4; k++)
        for (int i = 0; i < 3; i++) p[k][i] = sc * urand();
    *has_b1 = kind % 5 != 0;
    double s = urand(), eps = ldexp(urand(), -(int)(rnd64() % 60));
    switch (kind % 11) {
    case 1: for (int i = 0; i < 3; i++) p[2][i] = p[0][i] + s * (p[1][i] - p[0][i]) + eps * sc; break;
    case 2: for (int i = 0; i < 3; i++) p[3][i] = p[2][i] + eps * sc * (i == 1); break;
    case 3: for (int i = 0; i < 3; i++) p[1][i] = p[0][i] + eps * sc * (i == 2); break;
    case 4: for (int i = 0; i < 3; i++) p[1][i] = p[2][i] = p[3][i] = p[0][i]; break;
    case 5: for (int i = 0; i < 3; i++) p[2][i] = p[0][i], p[3][i] = p[1][i] + eps * sc; break;
    case 6: { /* extreme magnitudes */
        static const int ex[] = {-1074, -1060, -1022, -1000, -990, 990, 1000, 1020, 1023};
        int x = ex[rnd64() % 9];
        for (int k = 0; k < 4; k++)
            for (int i = 0; i < 3; i++) p[k][i] = ldexp(urand(), x);
        break;
    }
    case 7: p[rnd64() % 4][rnd64() % 3] = (rnd64() & 1) ? NAN : -INFINITY; break;
    case 8: for (int i = 0; i < 3; i++) p[1][i] = p[0][i] + ldexp(urand(), -45) * sc; break;
    case 9: for (int i = 0; i < 3; i++) p[0][i] = 1e300 * (i + 1), p[1][i] = -1e300; break;
    default: break;
    }
}

static void test_frame_bitwise(void)
{
    long diff = 0, fallbacks = 0, n = 400000;
    for (long it = 0; it < n; it++) {
        double p[4][3];
        int hb;
        make_case((int)(it % 55), p, &hb);
        srs_frame f, g;
        memset(&f, 0x5a, sizeof f);
        memset(&g, 0x5a, sizeof g);
        int cf = srs_frame_compute(p[0], p[1], p[2], hb ? p[3] : NULL, &f);
        int cg = srs_frame_compute_reference(p[0], p[1], p[2], hb ? p[3] : NULL, &g);
        fallbacks += cg != 0;
        if (cf != cg || memcmp(&f, &g, sizeof f)) {
            if (!diff) printf("  first difference at case %ld (kind %ld)\n", it, it % 55);
            diff++;
        }
    }
    printf("  %ld frames, %ld with fallbacks, %ld differences\n", n, fallbacks, diff);
    CHECK(diff == 0);
    CHECK(fallbacks > n / 20); /* the degenerate kinds were exercised */
}

/* srs_frame_batch: pairs of frames, mixed kinds (boundary, degenerate,
 * non-finite) in either lane, odd batch lengths. */
static void test_frame_batch_bitwise(void)
{
    enum { NB = 1001 };
    static double P[4 * NB * 3];
    static uint64_t q[NB][4];
    static srs_frame f[NB];
    static int code[NB];
    long diff = 0, total = 0;
    for (int round = 0; round < 300; round++) {
        size_t n = (size_t)(round % 7 == 0 ? NB : 1 + rnd64() % NB);
        for (size_t i = 0; i < n; i++) {
            double pp[4][3];
            int hb;
            /* mostly regular, sometimes any kind: pairs mix kinds */
            make_case(rnd64() % 4 ? 10 : (int)(rnd64() % 55), pp, &hb);
            for (int k = 0; k < 4; k++) memcpy(P + 3 * (4 * i + k), pp[k], sizeof pp[k]);
            /* points shared in any order, as neighbouring stencils share them */
            q[i][0] = 4 * i, q[i][1] = 4 * i + 1, q[i][2] = 4 * i + 2;
            q[i][3] = hb ? 4 * i + 3 : UINT64_MAX;
        }
        /* every path this CPU runs (scalar, SSE2, AVX2) and the default one,
         * each against the reference frame by frame */
        for (int path = -1; path <= SRS_FRAME_PATH_AVX2; path++) {
            if (path >= 0 && !(srs_frame_batch_paths() & (1 << path))) continue;
            memset(f, 0x5a, sizeof f);
            if (path < 0) srs_frame_batch(P, (const uint64_t(*)[4])q, n, f, code);
            else srs_frame_batch_on(path, P, (const uint64_t(*)[4])q, n, f, code);
            for (size_t i = 0; i < n; i++, total++) {
                srs_frame g;
                memset(&g, 0x5a, sizeof g);
                const double *b1 = q[i][3] == UINT64_MAX ? NULL : P + 3 * q[i][3];
                int cg = srs_frame_compute_reference(P + 3 * q[i][0], P + 3 * q[i][1],
                                                     P + 3 * q[i][2], b1, &g);
                if (cg != code[i] || memcmp(&g, &f[i], sizeof g)) diff++;
            }
        }
    }
    int paths = srs_frame_batch_paths();
    printf("  %ld frames in batches on paths%s%s%s, %ld differences\n", total,
           paths & 1 << SRS_FRAME_PATH_SCALAR ? " scalar" : "",
           paths & 1 << SRS_FRAME_PATH_SSE2 ? " sse2" : "",
           paths & 1 << SRS_FRAME_PATH_AVX2 ? " avx2" : "", diff);
    CHECK(diff == 0);
}

/* ---- the odd-vertex iterator ----------------------------------------------- */

static int mk(srs_ctx *ctx, int which, srs_basemesh *m, const char **name)
{
    static uint32_t fv[3 * TM_MAX_F];
    static const char *names[] = {"tetra", "octa", "icosa", "torus", "genus2", "disk2", "fan7",
                                  "strip", "cylinder", "bipyr11", NULL};
    if (!names[which]) return 1;
    *name = names[which];
    uint32_t nv, nf = tm_named(names[which], fv, &nv);
    return srs_basemesh_build(ctx, nv, nf, fv, NULL, m) ? -1 : 0;
}

static void test_odd_iter(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint64_t fast_total = 0, all_total = 0, unfolded = 0;
    srs_basemesh m;
    const char *name;
    for (int mi = 0; mk(ctx, mi, &m, &name) != 1; mi++) {
        srs_bfly_ws *ws = srs_bfly_ws_create(ctx, &m);
        CHECK(ws != NULL);
        for (unsigned j = 1; j <= 6 && ws; j++) {
            uint64_t bad = 0, fast = 0, slow_opt = 0, count = 0;
            for (uint32_t f = 0; f < m.nf; f++) {
                srs_porder po;
                srs_odd_iter it[2];
                srs_porder_init(&po, &m, j, f);
                srs_odd_iter_init(&it[0], &m, j, f, 1);
                srs_odd_iter_init(&it[1], &m, j, f, 0);
                srs_gp gp[37];
                srs_odd_rec r[2][37];
                size_t got;
                /* odd chunk sizes: chunks end anywhere in a row */
                while ((got = srs_porder_next(&po, gp, 37)) > 0) {
                    for (int s = 0; s < 2; s++)
                        if (srs_odd_iter_next(&it[s], r[s], got) != got) bad++;
                    for (size_t i = 0; i < got; i++, count++) {
                        const srs_odd_rec *q = &r[0][i];
                        uint64_t id = srs_gp_id(&m, j, gp[i]);
                        for (int s = 0; s < 2; s++)
                            if (memcmp(&r[s][i].gp, &gp[i], sizeof gp[i]) || r[s][i].id != id)
                                bad++;
                        if (r[1][i].fast) bad++;
                        srs_stencil st;
                        uint64_t pe[4], p8[8];
                        if (srs_butterfly_stencil(&m, j, gp[i], ws, &st)) {
                            bad++;
                            continue;
                        }
                        const uint64_t ring_pe[4] = {st.a0, st.a1, st.b0, st.b1};
                        int k4 = srs_butterfly_patch_points(&m, j, gp[i], 4, pe);
                        int k8 = srs_butterfly_patch_points(&m, j, gp[i], 8, p8);
                        int inside = gp[i].u && gp[i].v && gp[i].w;
                        /* the lattice decides the parent edge of every point
                         * inside a patch, the whole stencil where it is the
                         * patch's own */
                        if (k4 != (inside ? SRS_BFLY_PATCH_EDGE : SRS_BFLY_PATCH_NONE) ||
                            (k8 == SRS_BFLY_PATCH_NONE) != !inside)
                            bad++;
                        if (k4 && memcmp(pe, ring_pe, sizeof pe)) bad++;
                        if (k8 && memcmp(p8, ring_pe, sizeof ring_pe)) bad++;
                        if (k8 == SRS_BFLY_PATCH_FULL &&
                            (!st.optimizable || memcmp(p8, st.pt, sizeof st.pt)))
                            bad++;
                        /* the fits' and the frames' entry points, which try
                         * the unfolded lattice across a base edge before the
                         * rings: the generic stencil's answer, bitwise */
                        uint64_t o8[8], oe[4];
                        int opt = srs_butterfly_optimizable(&m, j, gp[i], ws, o8);
                        if (opt != st.optimizable || (opt && memcmp(o8, st.pt, sizeof o8)))
                            bad++;
                        if (srs_butterfly_parent_edge(&m, j, gp[i], ws, oe) ||
                            memcmp(oe, ring_pe, sizeof oe))
                            bad++;
                        unfolded += opt && k8 != SRS_BFLY_PATCH_FULL;
                        if (!q->fast) {
                            slow_opt += k8 == SRS_BFLY_PATCH_FULL;
                            continue;
                        }
                        fast++;
                        if (!st.optimizable || k8 != SRS_BFLY_PATCH_FULL ||
                            memcmp(q->pt, st.pt, sizeof st.pt) || memcmp(q->pt, p8, sizeof p8))
                            bad++;
                    }
                }
                for (int s = 0; s < 2; s++)
                    if (srs_odd_iter_next(&it[s], r[s], 37) != 0) bad++;
            }
            CHECK_MSG(bad == 0, "%s level %u: %llu differences", name, j, (unsigned long long)bad);
            CHECK(count == srs_level_new_count(&m, j));
            /* the fast path covers all but the patch borders at fine levels */
            if (j == 6) CHECK_MSG(fast > count / 2, "%s: %llu fast of %llu", name,
                                  (unsigned long long)fast, (unsigned long long)count);
            fast_total += fast;
            all_total += count;
            (void)slow_opt;
        }
        srs_bfly_ws_free(ctx, ws);
        srs_basemesh_free(ctx, &m);
    }
    /* the unfolded path must have been taken, or the comparison proves nothing */
    CHECK_MSG(unfolded > all_total / 20, "%llu unfolded optimizable stencils",
              (unsigned long long)unfolded);
    printf("  %llu odd vertices, %llu by row arithmetic, %llu optimizable across a base edge\n",
           (unsigned long long)all_total, (unsigned long long)fast_total,
           (unsigned long long)unfolded);
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_frame_bitwise);
    RUN(test_frame_batch_bitwise);
    RUN(test_odd_iter);
    return test_summary();
}
