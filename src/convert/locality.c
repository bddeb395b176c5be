/* locality.c -- Morton order of the vertices and a sort-join renumbering of
 * the faces, all through external sorts (locality.h). */
#include "convert/locality.h"

#include "core/extsort.h"
#include "core/residency.h"

#include <math.h>
#include <string.h>

#define CHUNK 4096 /* records per put or read */

static uint64_t spread3(uint32_t v)
{
    uint64_t x = v & 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffull;
    x = (x | x << 16) & 0x1f0000ff0000ffull;
    x = (x | x << 8) & 0x100f00f00f00f00full;
    x = (x | x << 4) & 0x10c30c30c30c30c3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

uint64_t srs_morton3(uint32_t x, uint32_t y, uint32_t z)
{
    return spread3(x) | spread3(y) << 1 | spread3(z) << 2;
}

typedef struct {
    uint64_t key, i;
    double xyz[3];
} vrec; /* sort A: Morton code, input vertex, position */

typedef struct {
    uint64_t key, val;
} krec; /* BC: (input vertex << 1 | corner?), new vertex or face << 2 | corner;
           D: face << 2 | corner, new vertex */

typedef struct {
    uint64_t key; /* lowest new corner */
    uint32_t f, t[3];
} frec; /* E */

void srs_local_mesh_free(srs_ctx *ctx, srs_local_mesh *lm)
{
    if (!lm) return;
    srs_store_free(ctx, &lm->pos);
    srs_store_free(ctx, &lm->tri);
    srs_store_free(ctx, &lm->vin);
    srs_store_free(ctx, &lm->fin);
    memset(&lm->m, 0, sizeof lm->m);
}

static uint32_t quant(double v, double lo, double scale)
{
    double q = (v - lo) * scale;
    if (!(q > 0)) return 0;
    return q >= 2097151.0 ? 2097151u : (uint32_t)q;
}

/* Sort A: every vertex with its Morton code, in input order. */
static int put_vertices(srs_ctx *ctx, const srs_flatmesh *in, srs_extsort *a, vrec *buf)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint64_t i = 0; i < in->nv; i++) {
        for (int k = 0; k < 3; k++) {
            double v = in->pos[3 * i + k];
            if (v < lo[k]) lo[k] = v;
            if (v > hi[k]) hi[k] = v;
        }
        if (!(i % SRS_RSS_STRIDE)) srs_rss_touch(ctx, SRS_RSS_STRIDE * 24);
    }
    double ext = 0;
    for (int k = 0; k < 3; k++)
        if (hi[k] - lo[k] > ext) ext = hi[k] - lo[k];
    double scale = ext > 0 ? 2097152.0 / ext : 0; /* one cube: cells stay cubes */
    for (uint64_t i = 0; i < in->nv;) {
        size_t k = 0;
        for (; k < CHUNK && i < in->nv; k++, i++) {
            const double *p = in->pos + 3 * i;
            buf[k].key = srs_morton3(quant(p[0], lo[0], scale), quant(p[1], lo[1], scale),
                                     quant(p[2], lo[2], scale));
            buf[k].i = i;
            memcpy(buf[k].xyz, p, sizeof buf[k].xyz);
        }
        srs_rss_touch(ctx, k * 24);
        int rc = srs_extsort_put(a, buf, k);
        if (rc) return rc;
    }
    return srs_extsort_finish(a);
}

/* Reads sort A into the new positions and vin; with a sort-join, puts
 * each vertex's new number into bc under key input << 1, before its
 * corners (input << 1 | 1). */
static int take_vertices(srs_ctx *ctx, const srs_flatmesh *in, srs_extsort *a, srs_extsort *bc,
                         srs_local_mesh *out, vrec *buf, krec *kb)
{
    double *pos = out->pos.data;
    uint32_t *vin = out->vin.data;
    uint64_t n = 0;
    for (size_t k = 1; k;) {
        int rc = srs_extsort_read(a, buf, CHUNK, &k);
        if (rc) return rc;
        for (size_t j = 0; j < k; j++, n++) {
            memcpy(pos + 3 * n, buf[j].xyz, sizeof buf[j].xyz);
            vin[n] = (uint32_t)buf[j].i;
            kb[j] = (krec){buf[j].i << 1, n};
        }
        srs_rss_touch(ctx, k * 28);
        if (bc && (rc = srs_extsort_put(bc, kb, k))) return rc;
    }
    if (!bc) return SRS_OK;
    const uint32_t *tri = in->tri;
    for (uint64_t c = 0; c < 3 * in->nf;) {
        size_t k = 0;
        for (; k < CHUNK && c < 3 * in->nf; k++, c++)
            kb[k] = (krec){(uint64_t)tri[c] << 1 | 1, (c / 3) << 2 | (c % 3)};
        srs_rss_touch(ctx, k * 4);
        int rc = srs_extsort_put(bc, kb, k);
        if (rc) return rc;
    }
    return srs_extsort_finish(bc);
}

/* The join: every corner gets the new number of its vertex, keyed by its
 * place in the input (face << 2 | corner). */
static int join_corners(srs_extsort *bc, srs_extsort *d, krec *kb, krec *ob)
{
    uint64_t cur = UINT64_MAX, cur_n = 0;
    for (size_t k = 1; k;) {
        int rc = srs_extsort_read(bc, kb, CHUNK, &k);
        if (rc) return rc;
        size_t m = 0;
        for (size_t j = 0; j < k; j++) {
            if (!(kb[j].key & 1)) {
                cur = kb[j].key >> 1;
                cur_n = kb[j].val;
                continue;
            }
            /* every corner's vertex exists, and its key sorts first */
            if (kb[j].key >> 1 != cur) return SRS_E_GENERIC;
            ob[m++] = (krec){kb[j].val, cur_n};
        }
        if ((rc = srs_extsort_put(d, ob, m))) return rc;
    }
    return srs_extsort_finish(d);
}

/*
 * The join without sorts, when the map input vertex -> new vertex fits in
 * a few slices of map_ram bytes: each slice of input numbers is filled
 * from vin, then every corner in the slice renumbered in place in out->tri,
 * in input face order. The sort-join moves about 13 records of 16 bytes
 * per vertex through two external sorts; this reads vin and the corners
 * once per slice.
 */
static int slice_join(srs_ctx *ctx, srs_store_pool *pool, const srs_flatmesh *in, srs_local_mesh *out,
                      uint64_t slice)
{
    srs_store ms;
    int rc = srs_store_alloc(ctx, pool, (size_t)slice * sizeof(uint32_t), &ms);
    if (rc) return rc;
    uint32_t *map = ms.data, *tri = out->tri.data;
    const uint32_t *vin = out->vin.data, *itri = in->tri;
    for (uint64_t lo = 0; lo < in->nv; lo += slice) {
        uint64_t span = in->nv - lo < slice ? in->nv - lo : slice;
        for (uint64_t n = 0; n < in->nv; n++) {
            uint64_t v = vin[n] - lo;
            if (v < span) map[v] = (uint32_t)n;
            if (!(n % SRS_RSS_STRIDE)) srs_rss_touch(ctx, SRS_RSS_STRIDE * 8);
        }
        for (uint64_t c = 0; c < 3 * in->nf; c++) {
            uint64_t v = itri[c] - lo;
            if (v < span) tri[c] = map[v];
            if (!(c % SRS_RSS_STRIDE)) srs_rss_touch(ctx, SRS_RSS_STRIDE * 12);
        }
    }
    srs_store_free(ctx, &ms);
    return SRS_OK;
}

/* One face into sort E, keyed by its lowest new vertex. */
static int put_face(srs_extsort *e, frec *fb, size_t *m, uint32_t f, const uint32_t t[3])
{
    uint32_t lo = t[0] < t[1] ? t[0] : t[1];
    if (t[2] < lo) lo = t[2];
    fb[(*m)++] = (frec){lo, f, {t[0], t[1], t[2]}};
    if (*m < CHUNK) return SRS_OK;
    *m = 0;
    return srs_extsort_put(e, fb, CHUNK);
}

/* Triangles back together in input face order (from sort D after a
 * sort-join, else from out->tri), keyed by their lowest new vertex; then
 * the sorted faces into the output. */
static int order_faces(srs_ctx *ctx, uint64_t nf, srs_extsort *d, srs_extsort *e, srs_local_mesh *out,
                       krec *kb, frec *fb)
{
    uint32_t t[3], *tri = out->tri.data, *fin = out->fin.data;
    int have = 0, rc = SRS_OK;
    size_t m = 0;
    for (size_t k = 1; d && k;) {
        if ((rc = srs_extsort_read(d, kb, CHUNK, &k))) return rc;
        for (size_t j = 0; j < k; j++) {
            t[have++] = (uint32_t)kb[j].val;
            if (have < 3) continue;
            have = 0;
            if ((rc = put_face(e, fb, &m, (uint32_t)(kb[j].key >> 2), t))) return rc;
        }
    }
    for (uint64_t f = 0; !d && f < nf; f++) {
        if ((rc = put_face(e, fb, &m, (uint32_t)f, tri + 3 * f))) return rc;
        if (!(f % SRS_RSS_STRIDE)) srs_rss_touch(ctx, SRS_RSS_STRIDE * 12);
    }
    rc = srs_extsort_put(e, fb, m);
    if (!rc) rc = srs_extsort_finish(e);
    uint64_t g = 0;
    for (size_t k = 1; !rc && k;) {
        if ((rc = srs_extsort_read(e, fb, CHUNK, &k))) break;
        for (size_t j = 0; j < k; j++, g++) {
            memcpy(tri + 3 * g, fb[j].t, sizeof fb[j].t);
            fin[g] = fb[j].f;
        }
        srs_rss_touch(ctx, k * 16);
    }
    return rc;
}

/* At most this many slices of the vertex map make the sort-free join
 * cheaper than the sort-join (each slice rereads vin and the corners). */
#define MAX_SLICES 4

int srs_mesh_localize(srs_ctx *ctx, srs_store_pool *pool, size_t sort_ram, const srs_flatmesh *in,
                      srs_local_mesh *out)
{
    memset(out, 0, sizeof *out);
    srs_store_alloc(ctx, pool, 0, &out->pos);
    out->tri = out->vin = out->fin = out->pos;
    srs_extsort *a = NULL, *bc = NULL, *d = NULL, *e = NULL;
    void *buf = srs_malloc(ctx, CHUNK * (sizeof(vrec) + sizeof(krec)));
    if (!buf) return SRS_E_NOMEM;
    vrec *vb = buf;
    krec *kb = (krec *)(vb + CHUNK), *ob = (krec *)vb; /* the join reuses A's buffer */
    frec *fb = (frec *)vb;
    /* the map slices take the place of the two sort buffers */
    uint64_t slice = 2 * (uint64_t)sort_ram / sizeof(uint32_t);
    int sliced = slice && in->nv <= MAX_SLICES * slice;
    if (sliced && slice > in->nv) slice = in->nv;
    srs_meter pm;
    srs_meter_begin(&pm, ctx, "import locality", 4);
    int rc = srs_store_alloc_xyz(ctx, pool, in->nv, &out->pos);
    if (!rc) rc = srs_store_alloc(ctx, pool, (size_t)in->nf * 3 * sizeof(uint32_t), &out->tri);
    if (!rc) rc = srs_store_alloc(ctx, pool, (size_t)in->nv * sizeof(uint32_t), &out->vin);
    if (!rc) rc = srs_store_alloc(ctx, pool, (size_t)in->nf * sizeof(uint32_t), &out->fin);
    if (!rc) rc = srs_extsort_begin(ctx, pool, sizeof(vrec), sort_ram, &a);
    if (!rc) rc = put_vertices(ctx, in, a, vb);
    srs_meter_at(&pm, 1);
    if (!rc && !sliced) rc = srs_extsort_begin(ctx, pool, sizeof(krec), sort_ram, &bc);
    if (!rc) rc = take_vertices(ctx, in, a, bc, out, vb, kb);
    srs_extsort_free(a);
    a = NULL;
    srs_meter_at(&pm, 2);
    if (!rc && sliced && in->nv) rc = slice_join(ctx, pool, in, out, slice);
    if (!rc && !sliced) rc = srs_extsort_begin(ctx, pool, sizeof(krec), sort_ram, &d);
    if (!rc && !sliced) rc = join_corners(bc, d, kb, ob);
    if (rc == SRS_E_GENERIC) rc = srs_fail(ctx, rc, "internal: a face corner without its vertex");
    srs_extsort_free(bc);
    bc = NULL;
    srs_meter_at(&pm, 3);
    if (!rc) rc = srs_extsort_begin(ctx, pool, sizeof(frec), sort_ram, &e);
    if (!rc) rc = order_faces(ctx, in->nf, d, e, out, kb, fb);
    srs_extsort_free(d);
    srs_extsort_free(e);
    srs_free(ctx, buf);
    if (rc) {
        srs_local_mesh_free(ctx, out);
        return rc;
    }
    srs_meter_end(&pm);
    out->m = (srs_flatmesh){.nv = in->nv, .nf = in->nf, .pos = out->pos.data, .tri = out->tri.data,
                            .dropped = in->dropped};
    return SRS_OK;
}
