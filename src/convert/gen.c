/* gen.c -- the generator: analytic positions, butterfly mode, streaming write. */
#include "convert/gen.h"

#include "stencil/butterfly.h"
#include "container/container.h"
#include "convert/genbase.h"
#include "mesh/patchorder.h"
#include "core/store.h"
#include "core/pool.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define GEN_MAX_OCTAVES 16
#define GEN_WAVES 2          /* plane waves per octave */
#define GEN_DEFAULT_OCTAVES 8
#define GEN_BATCH 65536      /* grid points evaluated per batch (bounded memory) */
#define GEN_GRAIN 1024      /* grid points per thread at least */

/* A sum of seeded plane waves; |value| <= 1. */
typedef struct {
    unsigned count;
    double dir[GEN_MAX_OCTAVES * GEN_WAVES][3];
    double freq[GEN_MAX_OCTAVES * GEN_WAVES];
    double phase[GEN_MAX_OCTAVES * GEN_WAVES];
    double amp[GEN_MAX_OCTAVES * GEN_WAVES];
} gen_noise;

struct srs_gen {
    srs_ctx *ctx;
    srs_gen_params p;
    srs_genbase gb;     /* table positions and the surface kind */
    srs_basemesh m;     /* pos = level-0 positions */
    double *vnormal;    /* flat surfaces: unit vertex normals, nv*3 */
    double disp;        /* amplitude * bounding-box diagonal */
    gen_noise shape;    /* the displacement of the surface */
    gen_noise detail;   /* butterfly --detail: the odd-vertex offsets */
    char base_name[64]; /* for the file's "producer" note */
};

/* ---- seeded noise ------------------------------------------------------ */

static double unit_rand(uint64_t *s) { return (double)(srs_splitmix64(s) >> 11) * 0x1p-53; }

/* Octave k has frequency 2^k times the base (two periods over the bounding-box
 * diagonal) and amplitude 2^-k, normalised so the sum stays within [-1, 1]. */
static void noise_init(gen_noise *nz, uint64_t seed, unsigned octaves, double diag)
{
    uint64_t s = seed;
    double total = 0, base = 2 * 2 * M_PI / diag;
    for (unsigned k = 0; k < octaves; k++) total += ldexp(1.0, -(int)k);
    nz->count = octaves * GEN_WAVES;
    for (unsigned i = 0; i < nz->count; i++) {
        unsigned k = i / GEN_WAVES;
        double z = 2 * unit_rand(&s) - 1, a = 2 * M_PI * unit_rand(&s), r = sqrt(1 - z * z);
        nz->dir[i][0] = r * cos(a);
        nz->dir[i][1] = r * sin(a);
        nz->dir[i][2] = z;
        nz->phase[i] = 2 * M_PI * unit_rand(&s);
        nz->freq[i] = ldexp(base, (int)k);
        nz->amp[i] = ldexp(1.0, -(int)k) / (total * GEN_WAVES);
    }
}

static double noise_eval(const gen_noise *nz, const double x[3])
{
    double sum = 0;
    for (unsigned i = 0; i < nz->count; i++) {
        const double *d = nz->dir[i];
        sum += nz->amp[i] * sin(nz->freq[i] * (d[0] * x[0] + d[1] * x[1] + d[2] * x[2]) + nz->phase[i]);
    }
    return sum;
}

/* ---- the smooth surface of a base face --------------------------------- */

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

static void interp3(const double *p0, const double *p1, const double *p2, const double b[3],
                    double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = b[0] * p0[i] + b[1] * p1[i] + b[2] * p2[i];
}

static void face_normal(const double *a, const double *b, const double *c, double n[3])
{
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

/* Normalises n, or sets it to fallback (then to +z) when it has no length. */
static void unit_or(double n[3], const double *fallback)
{
    double len = norm3(n);
    if (len > 0 && isfinite(len)) {
        for (int i = 0; i < 3; i++) n[i] /= len;
        return;
    }
    if (fallback) {
        memcpy(n, fallback, 3 * sizeof *n);
        unit_or(n, NULL);
        return;
    }
    n[0] = n[1] = 0;
    n[2] = 1;
}

#define HEIGHT_A 0.3 /* the disk's height field: A exp(-(x^2 + y^2)) */

/* Surface point S and unit normal N at barycentric b of face f. */
static void surface_eval(const srs_gen *g, uint32_t f, const double b[3], double S[3], double N[3])
{
    const uint32_t *fv = g->gb.tri + 3 * (size_t)f;
    const double *P = g->gb.pos;
    const double *p0 = P + 3 * (size_t)fv[0], *p1 = P + 3 * (size_t)fv[1], *p2 = P + 3 * (size_t)fv[2];
    switch (g->gb.surface) {
    case SRS_SURF_SPHERE: {
        interp3(p0, p1, p2, b, S);
        unit_or(S, NULL);
        memcpy(N, S, 3 * sizeof *S);
        return;
    }
    case SRS_SURF_TORUS: {
        const double *t = g->gb.param + 6 * (size_t)f;
        double th = b[0] * t[0] + b[1] * t[2] + b[2] * t[4];
        double ph = b[0] * t[1] + b[1] * t[3] + b[2] * t[5];
        double rho = SRS_TORUS_R + SRS_TORUS_r * cos(ph);
        S[0] = rho * cos(th), S[1] = rho * sin(th), S[2] = SRS_TORUS_r * sin(ph);
        N[0] = cos(ph) * cos(th), N[1] = cos(ph) * sin(th), N[2] = sin(ph);
        return;
    }
    case SRS_SURF_HEIGHT: {
        interp3(p0, p1, p2, b, S);
        double h = HEIGHT_A * exp(-(S[0] * S[0] + S[1] * S[1]));
        S[2] = h;
        N[0] = 2 * S[0] * h, N[1] = 2 * S[1] * h, N[2] = 1;
        unit_or(N, NULL);
        return;
    }
    default: {
        const double *vn = g->vnormal;
        double fn[3];
        interp3(p0, p1, p2, b, S);
        interp3(vn + 3 * (size_t)fv[0], vn + 3 * (size_t)fv[1], vn + 3 * (size_t)fv[2], b, N);
        face_normal(p0, p1, p2, fn);
        unit_or(N, fn);
        return;
    }
    }
}

/* The displaced position at barycentric b of face f (raw: not canonical). */
static void position_raw(const srs_gen *g, uint32_t f, const double b[3], double out[3])
{
    double S[3], N[3];
    surface_eval(g, f, b, S, N);
    double d = g->disp == 0 ? 0 : g->disp * noise_eval(&g->shape, S);
    for (int i = 0; i < 3; i++) out[i] = S[i] + d * N[i];
}

/* The face and barycentrics a grid point is computed from: edge points are
 * rewritten into the face owning the edge, corners into the face of the
 * vertex's v_he, so a shared point always gets the same arithmetic.
 * Barycentrics u/n are exact (n is a power of two): a point has the same
 * ones at every level. Returns the base vertex for corners, else SRS_NONE. */
static uint32_t canonical_bary(const srs_basemesh *m, unsigned l, srs_gp p, uint32_t *face,
                               double b[3])
{
    uint32_t n = (uint32_t)1 << l, k, t, vtx = SRS_NONE;
    const uint32_t *fv = m->fv + 3 * (size_t)p.f;
    if (p.u == n) vtx = fv[0];
    else if (p.v == n) vtx = fv[1];
    else if (p.w == n) vtx = fv[2];
    if (vtx != SRS_NONE) {
        uint32_t h = m->v_he[vtx];
        *face = h / 3;
        b[0] = b[1] = b[2] = 0;
        b[h % 3] = 1;
        return vtx;
    }
    if (p.w == 0) k = 0, t = p.v;
    else if (p.u == 0) k = 1, t = p.w;
    else if (p.v == 0) k = 2, t = p.u;
    else k = 3, t = 0;
    if (k < 3 && !srs_he_is_canonical(m, 3 * p.f + k)) {
        uint32_t hc = m->edge_he[m->he_edge[3 * p.f + k]];
        p = srs_gp_on_edge(hc / 3, n, hc % 3, n - t);
    }
    double inv = 1.0 / n;
    *face = p.f;
    b[0] = p.u * inv, b[1] = p.v * inv, b[2] = p.w * inv;
    return SRS_NONE;
}

void srs_gen_point(const srs_gen *g, unsigned l, srs_gp p, double out[3])
{
    uint32_t f;
    double b[3];
    uint32_t vtx = canonical_bary(&g->m, l, p, &f, b);
    if (vtx != SRS_NONE) /* computed once, by the same call below */
        memcpy(out, g->m.pos + 3 * (size_t)vtx, 3 * sizeof *out);
    else
        position_raw(g, f, b, out);
}

/* Undisplaced surface point and normal at a grid point (canonical). */
static void gp_surface(const srs_gen *g, unsigned l, srs_gp p, double x[3], double N[3])
{
    uint32_t f;
    double b[3];
    canonical_bary(&g->m, l, p, &f, b);
    surface_eval(g, f, b, x, N);
}

/* ---- creation ---------------------------------------------------------- */

void srs_gen_defaults(srs_gen_params *p)
{
    memset(p, 0, sizeof *p);
    p->base = "octahedron";
    p->levels = 6;
    p->refine = SRS_REFINE_LINEAR;
    p->seed = 1;
    p->amplitude = 0.01;
    p->scalar = 8;
}

const char *srs_gen_base_names(void) { return SRS_GENBASE_NAMES; }

static int copy_given_base(srs_ctx *ctx, const srs_gen_params *p, srs_genbase *gb)
{
    memset(gb, 0, sizeof *gb);
    if (!p->base_pos || !p->base_tri || p->base_nv == 0 || p->base_nf == 0)
        return srs_fail(ctx, SRS_E_ARG, "gen: no base mesh given (name or vertices and faces)");
    for (size_t i = 0; i < (size_t)p->base_nv * 3; i++)
        if (!isfinite(p->base_pos[i]))
            return srs_fail(ctx, SRS_E_ARG, "gen: base vertex %zu has a non-finite coordinate", i / 3);
    gb->surface = SRS_SURF_FLAT;
    gb->nv = p->base_nv;
    gb->nf = p->base_nf;
    gb->pos = srs_malloc(ctx, (size_t)p->base_nv * 3 * sizeof *gb->pos);
    gb->tri = srs_malloc(ctx, (size_t)p->base_nf * 3 * sizeof *gb->tri);
    if (!gb->pos || !gb->tri) {
        srs_genbase_free(ctx, gb);
        return SRS_E_NOMEM;
    }
    memcpy(gb->pos, p->base_pos, (size_t)p->base_nv * 3 * sizeof *gb->pos);
    memcpy(gb->tri, p->base_tri, (size_t)p->base_nf * 3 * sizeof *gb->tri);
    return SRS_OK;
}

static int check_params(srs_ctx *ctx, const srs_gen_params *p)
{
    srs_limits lim = srs_ctx_limits(ctx);
    if (p->levels > lim.max_levels || p->levels > SRS_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_LIMIT, "gen: %u levels exceed the limit of %u", p->levels,
                        lim.max_levels < SRS_MAX_LEVELS ? lim.max_levels : SRS_MAX_LEVELS);
    if (p->refine != SRS_REFINE_LINEAR && p->refine != SRS_REFINE_BUTTERFLY)
        return srs_fail(ctx, SRS_E_ARG, "gen: unknown refinement %d", p->refine);
    if (p->scalar != 4 && p->scalar != 8)
        return srs_fail(ctx, SRS_E_ARG, "gen: scalar size %d is not 4 or 8", p->scalar);
    if (!isfinite(p->amplitude) || p->amplitude < 0 || p->amplitude > 1)
        return srs_fail(ctx, SRS_E_ARG, "gen: amplitude %g is outside [0, 1]", p->amplitude);
    if (p->octaves > GEN_MAX_OCTAVES)
        return srs_fail(ctx, SRS_E_ARG, "gen: %u octaves exceed %d", p->octaves, GEN_MAX_OCTAVES);
    if (p->detail && p->refine != SRS_REFINE_BUTTERFLY)
        return srs_fail(ctx, SRS_E_ARG, "gen: detail needs butterfly refinement");
    if (!p->base && p->base_nf > lim.max_base_faces)
        return srs_fail(ctx, SRS_E_LIMIT, "gen: base of %u faces exceeds the limit of %u",
                        p->base_nf, lim.max_base_faces);
    return SRS_OK;
}

/* Unit area-weighted vertex normals of a piecewise flat base. */
static int vertex_normals(srs_gen *g)
{
    const srs_genbase *b = &g->gb;
    g->vnormal = srs_calloc(g->ctx, (size_t)b->nv * 3, sizeof *g->vnormal);
    if (!g->vnormal) return SRS_E_NOMEM;
    for (uint32_t f = 0; f < b->nf; f++) {
        const uint32_t *t = b->tri + 3 * (size_t)f;
        double n[3];
        face_normal(b->pos + 3 * (size_t)t[0], b->pos + 3 * (size_t)t[1], b->pos + 3 * (size_t)t[2], n);
        for (int c = 0; c < 3; c++)
            for (int i = 0; i < 3; i++) g->vnormal[3 * (size_t)t[c] + i] += n[i];
    }
    for (uint32_t v = 0; v < b->nv; v++) {
        double *n = g->vnormal + 3 * (size_t)v;
        double len = norm3(n);
        if (len > 0) n[0] /= len, n[1] /= len, n[2] /= len;
    }
    return SRS_OK;
}

/* Base vertex v at its canonical corner (the face of v_he[v]). */
static void corner_position(const srs_gen *g, uint32_t v, int displaced, double out[3])
{
    uint32_t h = g->m.v_he[v];
    double b[3] = {0, 0, 0}, N[3];
    b[h % 3] = 1;
    if (displaced) position_raw(g, h / 3, b, out);
    else surface_eval(g, h / 3, b, out, N);
}

/* Bounding-box diagonal of the undisplaced surface points of the base. */
static double base_diagonal(const srs_gen *g)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v = 0; v < g->m.nv; v++) {
        double x[3];
        corner_position(g, v, 0, x);
        for (int i = 0; i < 3; i++) {
            if (x[i] < lo[i]) lo[i] = x[i];
            if (x[i] > hi[i]) hi[i] = x[i];
        }
    }
    double d[3] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
    double diag = norm3(d);
    return diag > 0 && isfinite(diag) ? diag : 1.0;
}

static int check_size(srs_gen *g)
{
    srs_limits lim = srs_ctx_limits(g->ctx);
    double n = ldexp(1.0, (int)g->p.levels);
    double approx = g->m.nv + (double)g->m.ne * (n - 1) + (double)g->m.nf * (n - 1) * (n - 2) / 2;
    uint64_t nv = approx < 0x1p62 ? srs_level_vertex_count(&g->m, g->p.levels) : UINT64_MAX;
    if (nv > lim.max_vertices)
        return srs_fail(g->ctx, SRS_E_LIMIT, "gen: %u levels give %llu vertices (limit %llu)",
                        g->p.levels, (unsigned long long)nv, (unsigned long long)lim.max_vertices);
    return SRS_OK;
}

static int gen_setup(srs_gen *g)
{
    const srs_gen_params *p = &g->p;
    int rc = p->base ? srs_genbase_builtin(g->ctx, p->base, &g->gb) : copy_given_base(g->ctx, p, &g->gb);
    if (rc) return rc;
    rc = srs_basemesh_build(g->ctx, g->gb.nv, g->gb.nf, g->gb.tri, g->gb.pos, &g->m);
    if (rc) return rc;
    if ((rc = check_size(g))) return rc;
    if (g->gb.surface == SRS_SURF_FLAT && (rc = vertex_normals(g))) return rc;
    double diag = base_diagonal(g);
    unsigned oct = p->octaves ? p->octaves : GEN_DEFAULT_OCTAVES;
    g->disp = p->amplitude * diag;
    noise_init(&g->shape, p->seed, oct, diag);
    noise_init(&g->detail, p->seed ^ 0xD1B54A32D192ED03ull, oct, diag);
    for (uint32_t v = 0; v < g->m.nv; v++) corner_position(g, v, 1, g->m.pos + 3 * (size_t)v);
    return SRS_OK;
}

int srs_gen_create(srs_ctx *ctx, const srs_gen_params *p, srs_gen **out)
{
    *out = NULL;
    int rc = check_params(ctx, p);
    if (rc) return rc;
    srs_gen *g = srs_calloc(ctx, 1, sizeof *g);
    if (!g) return SRS_E_NOMEM;
    g->ctx = ctx;
    g->p = *p;
    if (p->base) snprintf(g->base_name, sizeof g->base_name, "%s", p->base);
    else snprintf(g->base_name, sizeof g->base_name, "mesh:%u/%u", p->base_nv, p->base_nf);
    if ((rc = gen_setup(g))) {
        srs_gen_free(g);
        return rc;
    }
    /* the caller's string and arrays need not outlive this call */
    g->p.base = NULL;
    g->p.base_pos = NULL;
    g->p.base_tri = NULL;
    *out = g;
    return SRS_OK;
}

void srs_gen_free(srs_gen *g)
{
    if (!g) return;
    srs_ctx *ctx = g->ctx;
    srs_basemesh_free(ctx, &g->m);
    srs_genbase_free(ctx, &g->gb);
    srs_free(ctx, g->vnormal);
    srs_free(ctx, g);
}

const srs_basemesh *srs_gen_mesh(const srs_gen *g) { return &g->m; }

/* ---- batches of grid points, evaluated in parallel ---------------------- */

typedef struct {
    const srs_gen *g;
    unsigned l;
    const srs_gp *gp;
    double *xyz;
} gen_job;

static int eval_range(srs_ctx *ctx, void *arg, uint64_t begin, uint64_t end)
{
    const gen_job *j = arg;
    (void)ctx;
    for (uint64_t i = begin; i < end; i++) srs_gen_point(j->g, j->l, j->gp[i], j->xyz + 3 * i);
    return SRS_OK;
}

/* Positions of count grid points of level l, at least GEN_GRAIN points per
 * thread. Threads only change speed: every point is a pure function of its
 * grid point. */
static int eval_batch(const srs_gen *g, unsigned l, const srs_gp *gp, size_t count, double *xyz)
{
    gen_job j = {g, l, gp, xyz};
    return srs_pool_run(g->ctx, 0, count, GEN_GRAIN, eval_range, &j);
}

/* ---- flat levels ------------------------------------------------------- */

/* Every grid point of every face of level l into the flat layout (shared
 * points are written once per face, with identical values). */
static void linear_level(const srs_gen *g, unsigned l, double *xyz)
{
    uint32_t n = (uint32_t)1 << l;
    for (uint32_t f = 0; f < g->m.nf; f++)
        for (uint32_t v = 0; v <= n; v++)
            for (uint32_t w = 0; w + v <= n; w++) {
                srs_gp p = {f, n - v - w, v, w};
                srs_gen_point(g, l, p, xyz + 3 * srs_gp_id(&g->m, l, p));
            }
}

/* Seeded offsets of the odd vertices of M^j (butterfly --detail), along the
 * analytic surface's normal, scaled 2^-j. */
static void add_detail(const srs_gen *g, unsigned j, double *fine)
{
    srs_gp gp[256];
    double scale = g->disp * ldexp(1.0, -(int)j);
    for (uint32_t f = 0; f < g->m.nf; f++) {
        srs_porder it;
        size_t got;
        srs_porder_init(&it, &g->m, j, f);
        while ((got = srs_porder_next(&it, gp, 256)) > 0)
            for (size_t i = 0; i < got; i++) {
                double x[3], N[3];
                gp_surface(g, j, gp[i], x, N);
                double d = scale * noise_eval(&g->detail, x);
                double *o = fine + 3 * srs_gp_id(&g->m, j, gp[i]);
                for (int c = 0; c < 3; c++) o[c] += d * N[c];
            }
    }
}

/* M^j from M^{j-1} by Butterfly subdivision (+ detail). */
static int butterfly_step(const srs_gen *g, unsigned j, const double *coarse, double *fine)
{
    srs_bfly_weights wt = SRS_BFLY_CLASSICAL;
    int rc = srs_butterfly_subdivide(g->ctx, &g->m, j, &wt, coarse, fine, 0, g->m.nf);
    if (rc) return rc;
    if (g->p.detail) add_detail(g, j, fine);
    return SRS_OK;
}

int srs_gen_level(srs_gen *g, unsigned l, double *xyz)
{
    if (l > g->p.levels)
        return srs_fail(g->ctx, SRS_E_ARG, "gen: level %u requested of a %u-level mesh", l, g->p.levels);
    if (l == 0 || g->p.refine == SRS_REFINE_LINEAR) {
        if (l == 0) memcpy(xyz, g->m.pos, (size_t)g->m.nv * 3 * sizeof *xyz);
        else linear_level(g, l, xyz);
        return SRS_OK;
    }
    /* level j lives in xyz when l - j is even, else in the scratch store,
     * so the last step lands in xyz */
    srs_store_pool pool;
    srs_store tmp;
    srs_store_pool_init(&pool, srs_ctx_limits(g->ctx).mem_budget);
    int rc = srs_store_alloc_xyz(g->ctx, &pool, srs_level_vertex_count(&g->m, l - 1), &tmp);
    if (rc) return rc;
    double *cur = l % 2 == 0 ? xyz : tmp.data;
    memcpy(cur, g->m.pos, (size_t)g->m.nv * 3 * sizeof *cur);
    for (unsigned j = 1; j <= l && !rc; j++) {
        double *next = cur == xyz ? tmp.data : xyz;
        rc = butterfly_step(g, j, cur, next);
        cur = next;
    }
    srs_store_free(g->ctx, &tmp);
    return rc;
}

/* ---- writing ----------------------------------------------------------- */

/* Positions of the fill grid points of gp: evaluated, or gathered from
 * flat M^l (butterfly), then handed to the writer. */
static int flush_batch(srs_gen *g, srs_writer *w, unsigned l, const double *flat, const srs_gp *gp,
                       size_t fill, double *xyz)
{
    int rc = SRS_OK;
    if (flat)
        for (size_t i = 0; i < fill; i++)
            memcpy(xyz + 3 * i, flat + 3 * srs_gp_id(&g->m, l, gp[i]), 3 * sizeof *xyz);
    else
        rc = eval_batch(g, l, gp, fill, xyz);
    return rc ? rc : srs_writer_put(w, xyz, fill);
}

/* Streams one level section: grid points in file order, in batches. */
static int write_level(srs_gen *g, srs_writer *w, unsigned l, const double *flat, srs_gp *gp,
                       double *xyz, srs_meter *pm)
{
    int rc = srs_writer_level_begin(w, l);
    size_t fill = 0, got;
    for (uint32_t f = 0; f < g->m.nf && !rc; f++) {
        srs_porder it;
        srs_porder_init(&it, &g->m, l, f);
        while (!rc && (got = srs_porder_next(&it, gp + fill, GEN_BATCH - fill)) > 0) {
            fill += got;
            if (fill == GEN_BATCH) {
                rc = flush_batch(g, w, l, flat, gp, fill, xyz);
                srs_meter_add(pm, fill);
                fill = 0;
            }
        }
    }
    if (!rc && fill) rc = flush_batch(g, w, l, flat, gp, fill, xyz);
    if (!rc) rc = srs_writer_level_end(w);
    if (!rc) srs_meter_add(pm, fill);
    return rc;
}

static int write_levels(srs_gen *g, srs_writer *w, srs_gp *gp, double *xyz, srs_meter *pm)
{
    int rc = SRS_OK;
    if (g->p.refine == SRS_REFINE_LINEAR || g->p.levels == 0) {
        for (unsigned l = 1; l <= g->p.levels && !rc; l++) rc = write_level(g, w, l, NULL, gp, xyz, pm);
        return rc;
    }
    /* two flat levels, in RAM within the memory budget, else in temporary
     * files (store.h); level j in `big` when N - j is even */
    unsigned N = g->p.levels;
    srs_store_pool pool;
    srs_store big, small;
    srs_store_pool_init(&pool, srs_ctx_limits(g->ctx).mem_budget);
    rc = srs_store_alloc_xyz(g->ctx, &pool, srs_level_vertex_count(&g->m, N), &big);
    if (!rc) rc = srs_store_alloc_xyz(g->ctx, &pool, srs_level_vertex_count(&g->m, N - 1), &small);
    if (rc) {
        srs_store_free(g->ctx, &big);
        return rc;
    }
    double *cur = N % 2 == 0 ? big.data : small.data;
    memcpy(cur, g->m.pos, (size_t)g->m.nv * 3 * sizeof *cur);
    for (unsigned j = 1; j <= N && !rc; j++) {
        double *next = cur == big.data ? small.data : big.data;
        rc = butterfly_step(g, j, cur, next);
        if (!rc) rc = write_level(g, w, j, next, gp, xyz, pm);
        cur = next;
    }
    srs_store_free(g->ctx, &big);
    srs_store_free(g->ctx, &small);
    return rc;
}

int srs_gen_write_to(srs_gen *g, srs_sink sink)
{
    srs_container_desc desc;
    memset(&desc, 0, sizeof desc);
    desc.kind = SRS_KIND_GEOMETRY;
    desc.scalar = g->p.scalar;
    desc.levels = g->p.levels;
    desc.zstd_level = g->p.zstd_level;
    desc.faces_per_block = g->p.faces_per_block;
    srs_gp *gp = srs_malloc(g->ctx, GEN_BATCH * sizeof *gp);
    double *xyz = srs_malloc(g->ctx, GEN_BATCH * 3 * sizeof *xyz);
    srs_writer *w = NULL;
    int rc = gp && xyz ? SRS_OK : SRS_E_NOMEM;
    if (!rc) rc = srs_writer_open(g->ctx, sink, &desc, &g->m, &w);
    if (!rc) {
        char note[256];
        snprintf(note, sizeof note,
                 "srstream gen base=%s levels=%u refine=%s%s seed=%llu amplitude=%.17g octaves=%u",
                 g->base_name, g->p.levels, g->p.refine ? "butterfly" : "linear",
                 g->p.detail ? " detail" : "", (unsigned long long)g->p.seed, g->p.amplitude,
                 g->p.octaves ? g->p.octaves : GEN_DEFAULT_OCTAVES);
        rc = srs_writer_meta(w, "producer", note);
    }
    srs_meter pm; /* in vertices written: the levels' times go as their sizes */
    srs_meter_begin(&pm, g->ctx, "gen vertices",
                    srs_level_vertex_count(&g->m, g->p.levels) - srs_level_vertex_count(&g->m, 0));
    if (!rc) rc = write_levels(g, w, gp, xyz, &pm);
    if (!rc) rc = srs_writer_finish(w);
    if (!rc) srs_meter_end(&pm);
    srs_writer_free(w);
    srs_free(g->ctx, gp);
    srs_free(g->ctx, xyz);
    return rc;
}

int srs_gen_write(srs_ctx *ctx, const srs_gen_params *p, srs_sink sink)
{
    srs_gen *g;
    int rc = srs_gen_create(ctx, p, &g);
    if (rc) return rc;
    rc = srs_gen_write_to(g, sink);
    srs_gen_free(g);
    return rc;
}
