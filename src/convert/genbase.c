/* genbase.c -- tables and constructors of the generator's built-in bases. */
#include "convert/genbase.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PHI 1.6180339887498948482

static const double tetra_pos[] = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
static const uint32_t tetra_tri[] = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};

/* vertices +x -x +y -y +z -z */
static const double octa_pos[] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
static const uint32_t octa_tri[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                    2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};

static const double ico_pos[] = {
    -1, PHI, 0, 1, PHI, 0, -1, -PHI, 0, 1, -PHI, 0,
    0, -1, PHI, 0, 1, PHI, 0, -1, -PHI, 0, 1, -PHI,
    PHI, 0, -1, PHI, 0, 1, -PHI, 0, -1, -PHI, 0, 1};
static const uint32_t ico_tri[] = {
    0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11,
    1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
    3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9,
    4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};

static int alloc_base(srs_ctx *ctx, srs_genbase *b, uint32_t nv, uint32_t nf, int with_param)
{
    memset(b, 0, sizeof *b);
    b->nv = nv;
    b->nf = nf;
    b->pos = srs_calloc(ctx, (size_t)nv * 3, sizeof *b->pos);
    b->tri = srs_calloc(ctx, (size_t)nf * 3, sizeof *b->tri);
    if (with_param) b->param = srs_calloc(ctx, (size_t)nf * 6, sizeof *b->param);
    if (!b->pos || !b->tri || (with_param && !b->param)) {
        srs_genbase_free(ctx, b);
        return SRS_E_NOMEM;
    }
    return SRS_OK;
}

static int from_table(srs_ctx *ctx, srs_genbase *b, int surface, const double *pos, uint32_t nv,
                      const uint32_t *tri, uint32_t nf)
{
    int rc = alloc_base(ctx, b, nv, nf, 0);
    if (rc) return rc;
    b->surface = surface;
    memcpy(b->pos, pos, (size_t)nv * 3 * sizeof *pos);
    memcpy(b->tri, tri, (size_t)nf * 3 * sizeof *tri);
    return SRS_OK;
}

/* K equatorial vertices on the unit circle and two apexes of valence K. */
static int bipyramid(srs_ctx *ctx, srs_genbase *b, uint32_t k)
{
    int rc = alloc_base(ctx, b, k + 2, 2 * k, 0);
    if (rc) return rc;
    b->surface = SRS_SURF_SPHERE;
    for (uint32_t i = 0; i < k; i++) {
        double a = 2 * M_PI * i / k;
        b->pos[3 * i] = cos(a);
        b->pos[3 * i + 1] = sin(a);
        uint32_t j = (i + 1) % k, *t = b->tri + 6 * (size_t)i;
        t[0] = i, t[1] = j, t[2] = k;
        t[3] = j, t[4] = i, t[5] = k + 1;
    }
    b->pos[3 * k + 2] = 1;
    b->pos[3 * (k + 1) + 2] = -1;
    return SRS_OK;
}

/* A 4x4 quad grid on the torus, every quad split along the same diagonal, so
 * every vertex has valence 6 (4 grid + 2 diagonal neighbours). */
#define TORUS_G 4
static int torus(srs_ctx *ctx, srs_genbase *b)
{
    const uint32_t g = TORUS_G;
    int rc = alloc_base(ctx, b, g * g, 2 * g * g, 1);
    if (rc) return rc;
    b->surface = SRS_SURF_TORUS;
    const double step = 2 * M_PI / g;
    for (uint32_t j = 0; j < g; j++)
        for (uint32_t i = 0; i < g; i++) {
            double th = step * i, ph = step * j, rho = SRS_TORUS_R + SRS_TORUS_r * cos(ph);
            double *p = b->pos + 3 * (size_t)(j * g + i);
            p[0] = rho * cos(th), p[1] = rho * sin(th), p[2] = SRS_TORUS_r * sin(ph);
        }
    uint32_t f = 0;
    for (uint32_t j = 0; j < g; j++)
        for (uint32_t i = 0; i < g; i++) {
            /* corners as unwrapped grid coordinates: (i, j) (i+1, j) (i+1, j+1) (i, j+1) */
            static const uint32_t quad[2][3][2] = {{{0, 0}, {1, 0}, {1, 1}}, {{0, 0}, {1, 1}, {0, 1}}};
            for (int t = 0; t < 2; t++, f++)
                for (int c = 0; c < 3; c++) {
                    uint32_t ii = i + quad[t][c][0], jj = j + quad[t][c][1];
                    b->tri[3 * f + c] = (jj % g) * g + ii % g;
                    b->param[6 * f + 2 * c] = step * ii;
                    b->param[6 * f + 2 * c + 1] = step * jj;
                }
        }
    return SRS_OK;
}

/* An open disk: a pentagon fan around the centre (interior valence 5), an
 * inner ring of valence 6 and an outer boundary ring of 10 vertices
 * alternating valence 3 and 4. */
static int disk(srs_ctx *ctx, srs_genbase *b)
{
    int rc = alloc_base(ctx, b, 16, 20, 0);
    if (rc) return rc;
    b->surface = SRS_SURF_HEIGHT;
    for (uint32_t i = 0; i < 5; i++) {
        double a = 2 * M_PI * i / 5;
        b->pos[3 * (1 + i)] = 0.5 * cos(a);
        b->pos[3 * (1 + i) + 1] = 0.5 * sin(a);
    }
    for (uint32_t k = 0; k < 10; k++) {
        double a = 2 * M_PI * k / 10;
        b->pos[3 * (6 + k)] = cos(a);
        b->pos[3 * (6 + k) + 1] = sin(a);
    }
    uint32_t *t = b->tri;
    for (uint32_t i = 0; i < 5; i++) {
        uint32_t in0 = 1 + i, in1 = 1 + (i + 1) % 5;
        uint32_t o0 = 6 + 2 * i, o1 = 6 + 2 * i + 1, o2 = 6 + (2 * i + 2) % 10;
        uint32_t f[12] = {0, in0, in1, in0, o0, o1, in0, o1, in1, in1, o1, o2};
        memcpy(t, f, sizeof f);
        t += 12;
    }
    return SRS_OK;
}

static int parse_bipyramid_k(const char *s, uint32_t *k)
{
    char *end;
    if (*s < '0' || *s > '9') return -1;
    unsigned long v = strtoul(s, &end, 10);
    if (*end || v < 3 || v > 65536) return -1;
    *k = (uint32_t)v;
    return 0;
}

int srs_genbase_builtin(srs_ctx *ctx, const char *name, srs_genbase *out)
{
    memset(out, 0, sizeof *out);
    if (!strcmp(name, "tetrahedron"))
        return from_table(ctx, out, SRS_SURF_SPHERE, tetra_pos, 4, tetra_tri, 4);
    if (!strcmp(name, "octahedron"))
        return from_table(ctx, out, SRS_SURF_SPHERE, octa_pos, 6, octa_tri, 8);
    if (!strcmp(name, "icosahedron"))
        return from_table(ctx, out, SRS_SURF_SPHERE, ico_pos, 12, ico_tri, 20);
    if (!strcmp(name, "torus")) return torus(ctx, out);
    if (!strcmp(name, "disk")) return disk(ctx, out);
    if (!strncmp(name, "bipyramid", 9)) {
        uint32_t k;
        const char *arg = name[9] == ':' ? name + 10 : name + 9;
        if (parse_bipyramid_k(arg, &k))
            return srs_fail(ctx, SRS_E_ARG, "base '%s': expected bipyramid:K with 3 <= K <= 65536",
                            name);
        return bipyramid(ctx, out, k);
    }
    return srs_fail(ctx, SRS_E_ARG, "unknown base '%s' (built-in bases: %s)", name,
                    SRS_GENBASE_NAMES);
}

void srs_genbase_free(srs_ctx *ctx, srs_genbase *b)
{
    srs_free(ctx, b->pos);
    srs_free(ctx, b->tri);
    srs_free(ctx, b->param);
    memset(b, 0, sizeof *b);
}
