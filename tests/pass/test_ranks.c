/* test_dist.c -- the transport-free parts of a distributed run (ranks.h):
 * a context without a handle is one process; the partition is contiguous,
 * covers every face and balances the owned vertices; srs_face_owned splits
 * every level into the vertices of each face exactly once, and
 * srs_ranks_owner agrees with it. (The MPI runs themselves are
 * tests/cli/cli_mpi.sh.) */
#include "testutil.h"
#include "util.h"

#include "pass/ranks.h"
#include "pass/lift.h"

static void test_single_process(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint32_t f0 = 7, f1 = 7;
    srs_ranks_faces(ctx, 20, &f0, &f1);
    CHECK(f0 == 0 && f1 == 20);
    CHECK(!srs_ranks_multi(ctx) && srs_ranks_rank(ctx) == 0 && srs_ranks_size(ctx) == 1);
    CHECK(srs_ranks_agree(ctx, SRS_E_IO) == SRS_E_IO);
    uint64_t v[2] = {3, 4};
    CHECK(srs_ranks_sum_u64(ctx, v, 2, SRS_OK) == SRS_OK && v[0] == 3 && v[1] == 4);
    double x[6] = {1, 2, 3, 4, 5, 6};
    size_t tot = 0;
    CHECK(srs_ranks_gather_root(ctx, x, 48, 48, &tot, SRS_OK) == SRS_OK && tot == 48);
    void *all = NULL;
    size_t n = 0;
    CHECK(srs_ranks_allgather_bytes(ctx, x, 48, &all, &n, SRS_OK) == SRS_OK && n == 48 &&
          !memcmp(all, x, 48));
    srs_free(ctx, all);
    srs_ctx_free(ctx);
}

/* vertices of M^N owned by faces [a, b) */
static uint64_t owned_in(const srs_basemesh *m, unsigned N, uint32_t a, uint32_t b)
{
    uint64_t s = 0, lo[7], hi[7];
    for (uint32_t f = a; f < b; f++) {
        unsigned nr = srs_face_owned(m, N, f, lo, hi);
        for (unsigned r = 0; r < nr; r++) s += hi[r] - lo[r];
    }
    return s;
}

static void test_partition(void)
{
    static const char *bases[] = {"tetrahedron", "octahedron", "icosahedron", "disk", "torus"};
    srs_ctx *ctx = srs_ctx_create(NULL);
    for (size_t b = 0; b < sizeof bases / sizeof bases[0]; b++) {
        srs_basemesh m;
        CHECK(tu_builtin_mesh(ctx, bases[b], &m) == SRS_OK);
        for (int P = 2; P <= 7; P++)
            for (unsigned N = 0; N <= 6; N += 3) {
                srs_ranks d;
                memset(&d, 0, sizeof d);
                d.size = P; /* no transport: the plan needs none */
                srs_ctx_set_ranks(ctx, &d);
                CHECK(srs_ranks_plan(ctx, &m, N) == SRS_OK);
                uint64_t total = owned_in(&m, N, 0, m.nf), maxw = owned_in(&m, N, 0, 1);
                for (uint32_t f = 1; f < m.nf; f++) {
                    uint64_t w = owned_in(&m, N, f, f + 1);
                    if (w > maxw) maxw = w;
                }
                CHECK(srs_ranks_first(ctx, m.nf, 0) == 0 && srs_ranks_first(ctx, m.nf, P) == m.nf);
                for (int r = 0; r < P; r++) {
                    d.rank = r;
                    uint32_t f0, f1;
                    srs_ranks_faces(ctx, m.nf, &f0, &f1);
                    CHECK(f0 == srs_ranks_first(ctx, m.nf, r) && f1 == srs_ranks_first(ctx, m.nf, r + 1));
                    CHECK(f0 <= f1);
                    /* each share is within one face's weight of total / P */
                    double share = (double)owned_in(&m, N, f0, f1), ideal = (double)total / P;
                    CHECK_MSG((share <= ideal + (double)maxw && share + (double)maxw >= ideal) || m.nf < (uint32_t)P,
                              "%s P=%d N=%u rank %d: %g vs %g", bases[b], P, N, r, share, ideal);
                }
                srs_ranks_unplan(ctx);
                srs_ctx_set_ranks(ctx, NULL);
            }
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

/* every id of a level is owned by exactly one face, and srs_ranks_owner
 * names the rank of that face */
static void test_ownership(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    static const char *bases[] = {"octahedron", "disk", "torus"};
    for (size_t b = 0; b < 3; b++) {
        srs_basemesh m;
        CHECK(tu_builtin_mesh(ctx, bases[b], &m) == SRS_OK);
        srs_ranks d;
        memset(&d, 0, sizeof d);
        d.size = 3;
        srs_ctx_set_ranks(ctx, &d);
        CHECK(srs_ranks_plan(ctx, &m, 4) == SRS_OK);
        for (unsigned l = 0; l <= 4; l++) {
            uint64_t nv = srs_level_vertex_count(&m, l);
            unsigned char *seen = calloc(nv, 1);
            int bad_owner = 0;
            for (uint32_t f = 0; f < m.nf; f++) {
                uint64_t lo[7], hi[7];
                unsigned nr = srs_face_owned(&m, l, f, lo, hi);
                int r = 0;
                while (srs_ranks_first(ctx, m.nf, r + 1) <= f) r++;
                for (unsigned k = 0; k < nr; k++)
                    for (uint64_t i = lo[k]; i < hi[k]; i++) {
                        if (i < nv) seen[i]++;
                        if (srs_ranks_owner(ctx, &m, l, i) != r) bad_owner++;
                    }
            }
            int once = 1;
            for (uint64_t i = 0; i < nv; i++) once &= seen[i] == 1;
            CHECK_MSG(once, "%s level %u: an id owned by no face or by two", bases[b], l);
            CHECK_MSG(!bad_owner, "%s level %u: %d ids with another owner rank", bases[b], l, bad_owner);
            free(seen);
        }
        srs_ranks_unplan(ctx);
        srs_ctx_set_ranks(ctx, NULL);
        srs_basemesh_free(ctx, &m);
    }
    srs_ctx_free(ctx);
}

int main(void)
{
    RUN(test_single_process);
    RUN(test_partition);
    RUN(test_ownership);
    return test_summary();
}
