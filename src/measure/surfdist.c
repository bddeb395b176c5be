/* surfdist.c -- symmetric surface distance (RMS, mean, Hausdorff) and PSNR. */
#include "measure/surfdist.h"

#include "mesh/bvh.h"
#include "core/pool.h"
#include "core/store.h"

#include <math.h>
#include <string.h>

/* Work is split into fixed chunks whose partial sums are reduced in chunk
 * order, so the result does not depend on the number of threads. */
enum { FACES_PER_CHUNK = 512 };
#define LATTICE_MAX 100000u /* k^2 = SRS_SURFDIST_SAMPLES_MAX */

/* ---- sampling ------------------------------------------------------------ */

double srs_surfdist_tri_area(const srs_flatmesh *m, uint64_t t)
{
    const uint32_t *v = m->tri + 3 * t;
    const double *a = m->pos + 3 * (size_t)v[0], *b = m->pos + 3 * (size_t)v[1],
                 *c = m->pos + 3 * (size_t)v[2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

double srs_surfdist_density(double area, uint64_t samples, uint64_t nv)
{
    double s = (double)samples;
    if (!samples) {
        s = (double)nv * SRS_SURFDIST_SAMPLES_PER_VERTEX;
        if (s < SRS_SURFDIST_SAMPLES_MIN) s = SRS_SURFDIST_SAMPLES_MIN;
    }
    return s / area;
}

uint32_t srs_surfdist_lattice(double area, double density)
{
    if (!(area > 0)) return 0;
    double k = floor(sqrt(area * density) + 0.5);
    if (!(k >= 1)) return 1;
    return k > LATTICE_MAX ? LATTICE_MAX : (uint32_t)k;
}

/* Centroid of sub-triangle (i, j) of the k-subdivision, in the frame
 * a + s (b - a) + t (c - a): upward ones at ((3i+1), (3j+1)) / 3k, downward
 * ones at ((3i+2), (3j+2)) / 3k. */
static inline void lattice_point(const double a[3], const double ab[3], const double ac[3],
                                 double k3, uint32_t i, uint32_t j, int down, double p[3])
{
    double s = (3.0 * i + 1 + down) / k3, t = (3.0 * j + 1 + down) / k3;
    for (int d = 0; d < 3; d++) p[d] = a[d] + s * ab[d] + t * ac[d];
}

static void edge_vectors(const double a[3], const double b[3], const double c[3], double ab[3],
                         double ac[3])
{
    for (int d = 0; d < 3; d++) {
        ab[d] = b[d] - a[d];
        ac[d] = c[d] - a[d];
    }
}

void srs_surfdist_sample_point(const double a[3], const double b[3], const double c[3], uint32_t k,
                           uint64_t i, double p[3])
{
    double ab[3], ac[3];
    edge_vectors(a, b, c, ab, ac);
    uint64_t up = (uint64_t)k * (k + 1) / 2;
    int down = i >= up;
    uint32_t row_len = down ? k - 1 : k;
    if (down) i -= up;
    uint32_t j = 0;
    while (i >= row_len - j) {
        i -= row_len - j;
        j++;
    }
    lattice_point(a, ab, ac, 3.0 * k, (uint32_t)i, j, down, p);
}

/* ---- one direction: samples of src against the BVH of dst --------------- */

typedef struct {
    double sw, swd, swd2; /* sums of w, w d, w d^2 */
    double maxd, at[3];
    uint64_t n;
} partial;

typedef struct {
    const srs_flatmesh *src;
    const srs_bvh *bvh;
    const uint32_t *owner; /* per vertex of src: the first face using it */
    double density, floor;
    uint64_t chunks;
    uint64_t first; /* chunk 0 of the running batch */
    partial *part;
} side_job;

static inline void note_max(partial *pt, double d, const double p[3])
{
    if (d > pt->maxd) {
        pt->maxd = d;
        memcpy(pt->at, p, sizeof pt->at);
    }
}

/* The points of one triangle (the corners it owns, then its samples),
 * queried a packet at a time; sums in sample order. */
typedef struct {
    double p[SRS_BVH_PACKET][3], d2[SRS_BVH_PACKET];
    uint32_t face[SRS_BVH_PACKET];
    unsigned char vertex[SRS_BVH_PACKET]; /* a corner: counts for the maximum only */
    unsigned n;
    double sd, sd2;
    uint32_t hint;
} tri_batch;

static void batch_flush(const side_job *jb, tri_batch *tb, partial *pt)
{
    if (!tb->n) return;
    srs_bvh_nearest_packet(jb->bvh, (const double(*)[3])tb->p, tb->n, tb->hint, tb->d2, tb->face);
    for (unsigned i = 0; i < tb->n; i++) {
        double d = sqrt(tb->d2[i]);
        if (d <= jb->floor) d = 0;
        if (!tb->vertex[i]) {
            tb->sd += d;
            tb->sd2 += d * d;
        }
        note_max(pt, d, tb->p[i]);
    }
    tb->hint = tb->face[tb->n - 1];
    tb->n = 0;
}

static void run_face_chunk(const side_job *jb, uint64_t c, partial *pt)
{
    const srs_flatmesh *m = jb->src;
    uint64_t end = (c + 1) * FACES_PER_CHUNK;
    if (end > m->nf) end = m->nf;
    tri_batch tb;
    tb.n = 0;
    tb.hint = SRS_NONE;
    for (uint64_t t = c * FACES_PER_CHUNK; t < end; t++) {
        const uint32_t *v = m->tri + 3 * t;
        tb.sd = tb.sd2 = 0;
        for (int j = 0; j < 3; j++)
            if (jb->owner[v[j]] == t) {
                tb.vertex[tb.n] = 1;
                memcpy(tb.p[tb.n++], m->pos + 3 * (size_t)v[j], sizeof tb.p[0]);
            }
        double area = srs_surfdist_tri_area(m, t);
        uint32_t k = srs_surfdist_lattice(area, jb->density);
        if (!k) { /* zero area: nothing to integrate, but the corners count */
            batch_flush(jb, &tb, pt);
            continue;
        }
        const double *a = m->pos + 3 * (size_t)v[0];
        double ab[3], ac[3], k3 = 3.0 * k;
        edge_vectors(a, m->pos + 3 * (size_t)v[1], m->pos + 3 * (size_t)v[2], ab, ac);
        for (int down = 0; down <= 1; down++)
            for (uint32_t j = 0; j + (uint32_t)down < k; j++)
                for (uint32_t i = 0; i + j + (uint32_t)down < k; i++) {
                    tb.vertex[tb.n] = 0;
                    lattice_point(a, ab, ac, k3, i, j, down, tb.p[tb.n]);
                    if (++tb.n == SRS_BVH_PACKET) batch_flush(jb, &tb, pt);
                }
        batch_flush(jb, &tb, pt);
        double w = area / ((double)k * k);
        pt->sw += area;
        pt->swd += w * tb.sd;
        pt->swd2 += w * tb.sd2;
        pt->n += (uint64_t)k * k;
    }
}

/* Chunks [c0, c1): each has its own partial, so the reduction in chunk
 * order does not depend on how the chunks are shared among threads. */
static int side_range(srs_ctx *ctx, void *arg, uint64_t c0, uint64_t c1)
{
    const side_job *jb = arg;
    for (uint64_t c = jb->first + c0; c < jb->first + c1; c++) {
        partial *pt = &jb->part[c];
        pt->maxd = -1;
        run_face_chunk(jb, c, pt);
        /* the meshes and the BVH may be spilled: about what a chunk reads
         * (its faces, their corners, the leaves its samples visit) */
        srs_rss_touch(ctx, FACES_PER_CHUNK * 256 + pt->n * 64);
    }
    return SRS_OK;
}

typedef struct {
    double rms, mean, haus, at[3], area;
    uint64_t samples;
} side_result;

/* The Hausdorff distance also looks at the vertices: each is measured with
 * the first face that uses it, next to that face's samples (a good hint),
 * and unreferenced vertices, not on the surface, are left out. */
static int vertex_owners(srs_ctx *ctx, const srs_flatmesh *m, srs_store *st)
{
    int rc = srs_store_alloc(ctx, st->pool, ((size_t)m->nv ? (size_t)m->nv : 1) * sizeof(uint32_t), st);
    if (rc) return rc == SRS_E_IO ? rc : srs_fail(ctx, SRS_E_NOMEM, "distance: out of memory");
    uint32_t *owner = st->data;
    srs_rss_memset(ctx, owner, 0xff, (size_t)m->nv * sizeof *owner);
    for (uint64_t t = m->nf; t-- > 0;) {
        for (int j = 0; j < 3; j++) owner[m->tri[3 * t + j]] = (uint32_t)t;
        if (t % 65536 == 0) srs_rss_touch(ctx, 65536 * 24);
    }
    return SRS_OK;
}

/* Samples of src measured against dst. */
static int one_side(srs_ctx *ctx, srs_store_pool *pool, const srs_flatmesh *src, const srs_flatmesh *dst,
                    const srs_surfdist_opts *opts, double src_area, double floor, side_result *out,
                    srs_meter *pm)
{
    srs_bvh *bvh = NULL;
    srs_store_pool heap;
    srs_store_pool_init(&heap, UINT64_MAX); /* no pool: every store on the heap */
    srs_store owner;
    srs_store_alloc(ctx, pool ? pool : &heap, 0, &owner);
    side_job jb;
    memset(&jb, 0, sizeof jb);
    jb.chunks = (src->nf + FACES_PER_CHUNK - 1) / FACES_PER_CHUNK;
    jb.density = srs_surfdist_density(src_area, opts->samples, src->nv);
    jb.floor = floor;
    int rc = srs_bvh_build_pool(ctx, pool, dst->pos, dst->nv, dst->tri, dst->nf, &bvh);
    if (!rc) rc = vertex_owners(ctx, src, &owner);
    if (!rc && !(jb.part = srs_calloc(ctx, (size_t)jb.chunks, sizeof *jb.part)))
        rc = srs_fail(ctx, SRS_E_NOMEM, "distance: out of memory");
    if (!rc) {
        jb.src = src;
        jb.bvh = bvh;
        jb.owner = owner.data;
        /* in batches, for progress between them; each chunk keeps its own
         * partial, so the batches change nothing in the result */
        uint64_t batch = jb.chunks / 16 + 1;
        for (jb.first = 0; !rc && jb.first < jb.chunks; jb.first += batch) {
            uint64_t n = jb.chunks - jb.first < batch ? jb.chunks - jb.first : batch;
            rc = srs_pool_run(ctx, opts->threads, n, 1, side_range, &jb);
            uint64_t end = (jb.first + n) * FACES_PER_CHUNK; /* the last chunk may be short */
            srs_meter_add(pm, (end < src->nf ? end : src->nf) - jb.first * FACES_PER_CHUNK);
        }
    }
    if (!rc) {
        partial s = {0, 0, 0, -1, {0, 0, 0}, 0};
        for (uint64_t c = 0; c < jb.chunks; c++) {
            const partial *pt = &jb.part[c];
            s.sw += pt->sw;
            s.swd += pt->swd;
            s.swd2 += pt->swd2;
            s.n += pt->n;
            if (pt->maxd > s.maxd) {
                s.maxd = pt->maxd;
                memcpy(s.at, pt->at, sizeof s.at);
            }
        }
        out->rms = sqrt(s.swd2 / s.sw);
        out->mean = s.swd / s.sw;
        out->haus = s.maxd;
        memcpy(out->at, s.at, sizeof s.at);
        out->area = s.sw;
        out->samples = s.n;
    }
    srs_free(ctx, jb.part);
    srs_store_free(ctx, &owner);
    srs_bvh_free(ctx, bvh);
    return rc;
}

/* ---- both directions ----------------------------------------------------- */

static int check_surface(srs_ctx *ctx, const srs_flatmesh *m, const char *name, double *area)
{
    if (!m || !m->nf || !m->pos || !m->tri)
        return srs_fail(ctx, SRS_E_ARG, "distance: mesh %s has no faces", name);
    if (m->nf >= UINT32_MAX || m->nv > UINT32_MAX)
        return srs_fail(ctx, SRS_E_ARG, "distance: mesh %s is too large for 32-bit indices", name);
    srs_rss_touch(ctx, m->nv * 24 + m->nf * 12); /* the passes below, at most twice each */
    for (uint64_t i = 0; i < 3 * m->nv; i++)
        if (!isfinite(m->pos[i]))
            return srs_fail(ctx, SRS_E_ARG, "distance: mesh %s vertex %llu has a non-finite coordinate",
                            name, (unsigned long long)(i / 3));
    for (uint64_t i = 0; i < 3 * m->nf; i++)
        if (m->tri[i] >= m->nv)
            return srs_fail(ctx, SRS_E_ARG, "distance: mesh %s face %llu uses vertex %u of %llu", name,
                            (unsigned long long)(i / 3), m->tri[i], (unsigned long long)m->nv);
    double s = 0;
    for (uint64_t t = 0; t < m->nf; t++) s += srs_surfdist_tri_area(m, t);
    if (!(s > 0) || !isfinite(s))
        return srs_fail(ctx, SRS_E_ARG, "distance: mesh %s has %s total area", name,
                        s > 0 ? "infinite" : "zero");
    *area = s;
    return SRS_OK;
}

static double max_abs_coordinate(const srs_flatmesh *m)
{
    double M = 0;
    for (uint64_t i = 0; i < 3 * m->nv; i++) M = fabs(m->pos[i]) > M ? fabs(m->pos[i]) : M;
    return M;
}

double srs_surfdist_zero_floor(const srs_flatmesh *a, const srs_flatmesh *b)
{
    double ma = max_abs_coordinate(a), mb = max_abs_coordinate(b);
    return ldexp(ma > mb ? ma : mb, -40);
}

static double bbox_diagonal(const srs_flatmesh *m)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint64_t v = 0; v < m->nv; v++)
        for (int k = 0; k < 3; k++) {
            double x = m->pos[3 * v + k];
            if (x < lo[k]) lo[k] = x;
            if (x > hi[k]) hi[k] = x;
        }
    double d[3] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

int srs_mesh_distance(srs_ctx *ctx, const srs_flatmesh *a, const srs_flatmesh *b,
                      const srs_surfdist_opts *opts, srs_surfdist_result *res)
{
    return srs_mesh_distance_pool(ctx, NULL, a, b, opts, res);
}

int srs_mesh_distance_pool(srs_ctx *ctx, srs_store_pool *pool, const srs_flatmesh *a, const srs_flatmesh *b,
                           const srs_surfdist_opts *opts, srs_surfdist_result *res)
{
    srs_surfdist_opts o = {0, 0};
    if (opts) o = *opts;
    memset(res, 0, sizeof *res);
    if (o.samples > SRS_SURFDIST_SAMPLES_MAX)
        return srs_fail(ctx, SRS_E_ARG, "distance: %llu samples requested (at most %llu)",
                        (unsigned long long)o.samples, (unsigned long long)SRS_SURFDIST_SAMPLES_MAX);
    double area_a, area_b;
    int rc = check_surface(ctx, a, "A", &area_a);
    if (!rc) rc = check_surface(ctx, b, "B", &area_b);
    side_result ab, ba;
    double floor = rc ? 0 : srs_surfdist_zero_floor(a, b);
    srs_meter pm; /* the faces sampled, of both sides */
    if (!rc) srs_meter_begin(&pm, ctx, "dist faces", a->nf + b->nf);
    if (!rc) rc = one_side(ctx, pool, a, b, &o, area_a, floor, &ab, &pm);
    if (!rc) srs_meter_at(&pm, a->nf);
    if (!rc) rc = one_side(ctx, pool, b, a, &o, area_b, floor, &ba, &pm);
    if (rc) return rc;
    srs_meter_end(&pm);
    res->rms_ab = ab.rms;
    res->rms_ba = ba.rms;
    res->mean_ab = ab.mean;
    res->mean_ba = ba.mean;
    res->haus_ab = ab.haus;
    res->haus_ba = ba.haus;
    memcpy(res->haus_ab_at, ab.at, sizeof ab.at);
    memcpy(res->haus_ba_at, ba.at, sizeof ba.at);
    res->rms = ab.rms > ba.rms ? ab.rms : ba.rms;
    res->mean = ab.mean > ba.mean ? ab.mean : ba.mean;
    res->hausdorff = ab.haus > ba.haus ? ab.haus : ba.haus;
    res->samples_ab = ab.samples;
    res->samples_ba = ba.samples;
    res->area_a = ab.area;
    res->area_b = ba.area;
    res->diag = bbox_diagonal(a);
    res->zero_floor = floor;
    res->psnr = res->rms > 0 ? 20 * log10(res->diag / res->rms) : INFINITY;
    return SRS_OK;
}
