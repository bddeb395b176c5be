/*
 * level_io.c -- level sections in file order <-> the transform's flat level
 * arrays (level_io.h): the input read face by face into flat ids, the output
 * fed back in file order.
 */
#include "pass/level_io.h"

#include "mesh/patchorder.h"

#include <math.h>
#include <string.h>

#define BIG_CHUNK ((uint64_t)1 << 14) /* records per call in bulk copies: 384 KiB */

int srs_level_check_finite(srs_ctx *ctx, const double *r, size_t n, unsigned l, uint64_t first)
{
    for (size_t i = 0; i < 3 * n; i++)
        if (!isfinite(r[i]))
            return srs_fail(ctx, SRS_E_FORMAT,
                            "level %u record %llu has a non-finite coordinate", l,
                            (unsigned long long)(first + i / 3));
    return SRS_OK;
}

/* Reads records [lo, hi) of level l into out + 3 lo in bulk calls and checks
 * that they are finite, each step reported to the resident-set guard (the
 * source may be mapped, the destination spilled; a read of the mapped input
 * maps the page-cache folios it touches whole, up to 2 MiB at each end).
 * The check runs on each step while it is in cache: a second pass over the
 * span would map a spilled destination again without a report. */
static int read_span(srs_ctx *ctx, srs_cursor *cur, unsigned l, uint64_t lo, uint64_t hi,
                     double *out)
{
    int rc = SRS_OK;
    for (uint64_t k = lo; k < hi && !rc; k += BIG_CHUNK) {
        uint64_t cnt = hi - k < BIG_CHUNK ? hi - k : BIG_CHUNK;
        rc = srs_cursor_read(cur, l, k, cnt, out + 3 * k);
        if (!rc) rc = srs_level_check_finite(ctx, out + 3 * k, (size_t)cnt, l, k);
        srs_rss_touch(ctx, cnt * 36 + SRS_RSS_PROBE);
    }
    return rc;
}

/* What a chunk of scattered accesses at flat ids ids[0..k) may bring into
 * the resident set: the span they cover, at most a fault-around per access. */
static uint64_t span_bytes(const uint64_t *ids, size_t k)
{
    uint64_t lo = UINT64_MAX, hi = 0;
    for (size_t i = 0; i < k; i++) {
        lo = ids[i] < lo ? ids[i] : lo;
        hi = ids[i] > hi ? ids[i] : hi;
    }
    uint64_t span = k ? (hi - lo + 1) * 24 : 0, most = (uint64_t)k * SRS_RSS_PROBE;
    return span < most ? span : most;
}

#define SPARSE_STEP 64 /* records between reports when copying at scattered ids */

/* rec[i] = X[ids[i]] (gather, to_x 0) or X[ids[i]] = rec[i] (scatter, to_x
 * 1) for i < k, reported step by step: on coarse levels consecutive records
 * are pages apart, so a chunk of them may touch far more than its size. */
static void copy_ids(const srs_ctx *ctx, double *X, double *rec, const uint64_t *ids, size_t k,
                     int to_x)
{
    for (size_t i0 = 0; i0 < k; i0 += SPARSE_STEP) {
        size_t i1 = k - i0 < SPARSE_STEP ? k : i0 + SPARSE_STEP;
        srs_rss_touch(ctx, span_bytes(ids + i0, i1 - i0) + (i1 - i0) * 24);
        for (size_t i = i0; i < i1; i++)
            if (to_x) memcpy(X + 3 * ids[i], rec + 3 * i, 24);
            else memcpy(rec + 3 * i, X + 3 * ids[i], 24);
    }
}

/* Level-N flat ids of the records [k, k + cnt) of face f's level-l section
 * as enumerated by `it` (which advances). Returns cnt, or less at the end. */
static size_t next_ids(const srs_basemesh *m, unsigned l, unsigned N, srs_porder *it, srs_gp *gp,
                       uint64_t *ids, size_t cnt)
{
    size_t got = srs_porder_next(it, gp, cnt);
    unsigned sh = N - l;
    for (size_t i = 0; i < got; i++) {
        srs_gp p = {gp[i].f, gp[i].u << sh, gp[i].v << sh, gp[i].w << sh};
        ids[i] = srs_gp_id(m, N, p);
    }
    return got;
}

typedef struct {
    srs_file *in;
    const srs_basemesh *m;
    unsigned N;
    double *X;   /* flat M^{N-1}: levels 0..N-1 */
    double *top; /* level N records, file order */
} load_arg;


/* Reads the records of faces [f0, f1): levels 1..N-1 into their slots of
 * flat M^{N-1}, level N as it is (file order is the forward's order). */
static int load_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const load_arg *a = arg;
    const srs_basemesh *m = a->m;
    srs_cursor *cur = NULL;
    double *rec = srs_malloc(ctx, SRS_LEVEL_CHUNK * 3 * sizeof *rec);
    uint64_t *ids = srs_malloc(ctx, SRS_LEVEL_CHUNK * sizeof *ids);
    srs_gp *gp = srs_malloc(ctx, SRS_LEVEL_CHUNK * sizeof *gp);
    int rc = rec && ids && gp ? srs_cursor_open(ctx, a->in, &cur) : SRS_E_NOMEM;
    for (unsigned l = 1; l < a->N && !rc; l++)
        for (uint32_t f = f0; f < f1 && !rc; f++) {
            uint64_t pos = srs_patch_level_start(m, l, f);
            uint64_t left = srs_patch_level_count(m, l, f);
            srs_porder it;
            srs_porder_init(&it, m, l, f);
            while (left && !rc) {
                size_t k = left < SRS_LEVEL_CHUNK ? (size_t)left : SRS_LEVEL_CHUNK;
                rc = srs_cursor_read(cur, l, pos, k, rec);
                srs_rss_touch(ctx, SRS_RSS_PROBE); /* a read maps the input's folio whole */
                if (!rc) rc = srs_level_check_finite(ctx, rec, k, l, pos);
                if (rc) break;
                if (next_ids(m, l, a->N - 1, &it, gp, ids, k) != k) {
                    rc = srs_fail(ctx, SRS_E_GENERIC, "file order enumeration mismatch");
                    break;
                }
                copy_ids(ctx, a->X, rec, ids, k, 1);
                pos += k;
                left -= k;
            }
        }
    uint64_t lo = srs_patch_level_start(m, a->N, f0), hi = srs_patch_level_start(m, a->N, f1);
    if (!rc && hi > lo) rc = read_span(ctx, cur, a->N, lo, hi, a->top);
    srs_cursor_free(cur);
    srs_free(ctx, rec);
    srs_free(ctx, ids);
    srs_free(ctx, gp);
    return rc;
}

int srs_level_load_geometry(srs_ctx *ctx, srs_file *in, const srs_basemesh *m, unsigned N,
                            double *X, double *top)
{
    int rc = srs_file_read(in, 0, 0, m->nv, X);
    if (!rc) rc = srs_level_check_finite(ctx, X, m->nv, 0, 0);
    if (rc) return rc;
    load_arg a = {in, m, N, X, top};
    rc = srs_parallel_faces(ctx, m->nf, load_task, &a);
    return srs_ranks_halo(ctx, m, N - 1, X, rc);
}

typedef struct {
    srs_file *in;
    const srs_basemesh *m;
    unsigned j;
    double *coef;
} coef_arg;

static int coef_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const coef_arg *a = arg;
    uint64_t lo = srs_patch_level_start(a->m, a->j, f0), hi = srs_patch_level_start(a->m, a->j, f1);
    if (hi == lo) return SRS_OK;
    srs_cursor *cur;
    int rc = srs_cursor_open(ctx, a->in, &cur);
    if (!rc) rc = read_span(ctx, cur, a->j, lo, hi, a->coef);
    srs_cursor_free(cur);
    return rc;
}

int srs_level_read_coef(srs_ctx *ctx, srs_file *in, const srs_basemesh *m, unsigned j,
                        double *coef)
{
    coef_arg a = {in, m, j, coef};
    return srs_parallel_faces(ctx, m->nf, coef_task, &a);
}

void srs_level_copy_span(srs_ctx *ctx, double *dst, const double *src, uint64_t n)
{
    for (uint64_t k = 0; k < n; k += BIG_CHUNK) {
        uint64_t cnt = n - k < BIG_CHUNK ? n - k : BIG_CHUNK;
        memcpy(dst + 3 * k, src + 3 * k, cnt * 24);
        srs_rss_touch(ctx, cnt * 48);
    }
}

typedef struct {
    const srs_level_feed *s;
    uint64_t base;  /* level-l file index of the batch's first record */
    uint32_t b0, b1; /* the batch's faces */
} order_arg;

/* Records of faces [f0, f1) of level section s->l that lie in the batch, in
 * file order, from flat s->X into s->scratch at their positions in the
 * batch. */
static int order_task(srs_ctx *ctx, void *arg, uint32_t f0, uint32_t f1)
{
    const order_arg *a = arg;
    const srs_level_feed *s = a->s;
    if (f0 < a->b0) f0 = a->b0;
    if (f1 > a->b1) f1 = a->b1;
    if (f0 >= f1) return SRS_OK;
    uint64_t *ids = srs_malloc(ctx, SRS_LEVEL_CHUNK * sizeof *ids);
    srs_gp *gp = srs_malloc(ctx, SRS_LEVEL_CHUNK * sizeof *gp);
    int rc = ids && gp ? SRS_OK : SRS_E_NOMEM;
    for (uint32_t f = f0; f < f1 && !rc; f++) {
        double *out = s->scratch + 3 * (srs_patch_level_start(s->m, s->l, f) - a->base);
        srs_porder it;
        size_t got;
        srs_porder_init(&it, s->m, s->l, f);
        while ((got = next_ids(s->m, s->l, s->N, &it, gp, ids, SRS_LEVEL_CHUNK)) > 0) {
            copy_ids(ctx, (double *)s->X, out, ids, got, 0);
            out += 3 * got;
        }
    }
    srs_free(ctx, ids);
    srs_free(ctx, gp);
    return rc;
}

/* Geometry: the next batch of this process's faces whose records fit the
 * scratch, ordered into it on the threads. The scratch may hold less than a
 * level (a working array the run is done with): the section then passes
 * through it in several batches, the same records in the same order. */
static int feed_batch(srs_level_feed *s)
{
    const srs_basemesh *m = s->m;
    uint32_t b0 = s->next, b1 = b0;
    uint64_t base = srs_patch_level_start(m, s->l, b0);
    while (b1 < s->f1 && srs_patch_level_start(m, s->l, b1 + 1) - base <= s->scratch_cap) b1++;
    if (b1 == b0)
        return srs_fail(s->ctx, SRS_E_ARG, "level %u: the feed's scratch is too small", s->l);
    /* srs_parallel_faces runs over this process's faces, [f0, f1) */
    order_arg a = {s, base, b0, b1};
    s->rec = s->scratch;
    s->avail = srs_patch_level_start(m, s->l, b1) - base;
    s->next = b1;
    return srs_parallel_faces(s->ctx, m->nf, order_task, &a);
}

int srs_level_feed_begin(void *opaque, unsigned l)
{
    srs_level_feed *s = opaque;
    s->l = l;
    uint64_t base = srs_patch_level_start(s->m, l, s->f0);
    s->next = s->f0;
    s->avail = 0;
    if (!s->X) {
        s->rec = (const double *)s->coef[l].data + 3 * base;
        s->avail = srs_patch_level_start(s->m, l, s->f1) - base;
        s->next = s->f1;
        return SRS_OK;
    }
    return s->f0 < s->f1 ? feed_batch(s) : SRS_OK;
}

int srs_level_feed_avail(srs_level_feed *s, uint64_t *n)
{
    int rc = SRS_OK;
    /* a batch may be empty (faces without records at this level) */
    while (s->avail == 0 && s->next < s->f1 && !rc) rc = feed_batch(s);
    *n = rc ? 0 : s->avail;
    return rc;
}

void srs_level_feed_skip(srs_level_feed *s, size_t k)
{
    srs_rss_touch(s->ctx, k * 24);
    srs_rss_done(s->ctx, s->rec, k * 24); /* written out: not read again */
    s->rec += 3 * k;
    s->avail -= k;
}

int srs_level_feed_next(void *opaque, double *out, size_t k)
{
    srs_level_feed *s = opaque;
    while (k) {
        uint64_t n;
        int rc = srs_level_feed_avail(s, &n);
        if (rc) return rc;
        if (n == 0) return srs_fail(s->ctx, SRS_E_GENERIC, "level %u: the feed ran out of records", s->l);
        size_t t = n < k ? (size_t)n : k;
        memcpy(out, s->rec, t * 24);
        srs_level_feed_skip(s, t);
        out += 3 * t;
        k -= t;
    }
    return SRS_OK;
}

void srs_level_feed_init(srs_ctx *ctx, srs_level_feed *s, const srs_basemesh *m, unsigned N,
                         const double *X, double *scratch, uint64_t cap, const srs_store *coef)
{
    memset(s, 0, sizeof *s);
    s->ctx = ctx, s->m = m, s->N = N, s->X = X, s->coef = coef;
    s->scratch = scratch;
    s->scratch_cap = scratch ? cap : 0;
    srs_ranks_faces(ctx, m->nf, &s->f0, &s->f1);
}

uint64_t srs_level_face_max(const srs_basemesh *m, unsigned l)
{
    uint64_t most = 0;
    for (uint32_t f = 0; f < m->nf && l >= 1; f++) {
        uint64_t c = srs_patch_level_count(m, l, f);
        most = c > most ? c : most;
    }
    return most;
}
