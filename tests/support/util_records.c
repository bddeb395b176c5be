/* util_records.c -- the records and small meshes the container tests write
 * (test_container.c, test_pwrite.c; util.h). */
#include "util.h"
#include "convert/genbase.h"

double tu_record_val(unsigned l, uint64_t i, int k, int smooth)
{
    uint64_t s = ((uint64_t)l << 48) ^ (i * 3 + (uint64_t)k);
    if (smooth) return (double)((i + (uint64_t)k) % 5) * 0.25 + l;
    return ((double)(tu_rand(&s) >> 11) / 9007199254740992.0 - 0.5) * 3.7;
}

void tu_record_fill(double *out, unsigned l, uint64_t first, uint64_t n, int smooth)
{
    for (uint64_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) out[3 * i + c] = tu_record_val(l, first + i, c, smooth);
}

int tu_small_mesh(srs_ctx *ctx, int which, srs_basemesh *m)
{
    static const uint32_t tet[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    static const double tetp[] = {1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1};
    static const uint32_t sq[] = {0, 1, 2, 0, 2, 3};
    static const double sqp[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0.25};
    if (which == TU_TETRA) return srs_basemesh_build(ctx, 4, 4, tet, tetp, m);
    return srs_basemesh_build(ctx, 4, 2, sq, sqp, m);
}

int tu_builtin_mesh(srs_ctx *ctx, const char *name, srs_basemesh *m)
{
    srs_genbase g;
    int rc = srs_genbase_builtin(ctx, name, &g);
    if (rc) return rc;
    rc = srs_basemesh_build(ctx, g.nv, g.nf, g.tri, g.pos, m);
    srs_genbase_free(ctx, &g);
    return rc;
}
