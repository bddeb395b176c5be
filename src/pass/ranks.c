/*
 * ranks.c -- the transport-independent part of a distributed run (ranks.h):
 * error agreement, the partition, the halo lists and exchange, and the
 * gathers built on the transport's byte collectives. With no handle on the
 * context every function is the single-process case.
 */
#include "pass/ranks.h"

#include "mesh/layout.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void srs_ctx_set_ranks(srs_ctx *ctx, srs_ranks *d) { ctx->ranks = d; }

int srs_ranks_multi(const srs_ctx *ctx) { return ctx->ranks && ctx->ranks->size > 1; }
int srs_ranks_rank(const srs_ctx *ctx) { return ctx->ranks ? ctx->ranks->rank : 0; }
int srs_ranks_size(const srs_ctx *ctx) { return ctx->ranks ? ctx->ranks->size : 1; }

static int transport_failed(srs_ctx *ctx, const char *what)
{
    if (ctx->ranks) ctx->ranks->agreed_failure = 0;
    return srs_fail(ctx, SRS_E_IO, "MPI %s failed", what);
}

int srs_ranks_agree(srs_ctx *ctx, int rc)
{
    srs_ranks *d = ctx->ranks;
    if (!d || d->size < 2) return rc;
    int lowest;
    if (d->ops->min_int(d->comm, rc ? d->rank : d->size, &lowest))
        return transport_failed(ctx, "error agreement");
    if (lowest == d->size) return SRS_OK;
    /* the failing rank's code and message, for every rank's report */
    struct {
        int code;
        char msg[sizeof ctx->msg];
    } e;
    memset(&e, 0, sizeof e);
    if (d->rank == lowest) {
        e.code = rc;
        memcpy(e.msg, ctx->msg, sizeof e.msg);
    }
    if (d->ops->bcast(d->comm, &e, sizeof e, lowest)) return transport_failed(ctx, "broadcast");
    e.msg[sizeof e.msg - 1] = '\0';
    if (d->rank != lowest) {
        if (e.msg[0]) srs_fail(ctx, e.code, "%s (process %d)", e.msg, lowest);
        else srs_fail(ctx, e.code, "process %d failed", lowest);
    }
    d->agreed_failure = 1;
    return e.code ? e.code : SRS_E_GENERIC;
}

/* n byte counts as MPI's ints (srs_free the result); NULL with SRS_E_LIMIT
 * if one exceeds INT_MAX (a message of 2 GiB or more). */
static int *int_counts(srs_ctx *ctx, const size_t *a, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (a[i] > INT_MAX) {
            srs_fail(ctx, SRS_E_LIMIT, "distributed run: a message of %zu bytes (2 GiB at most)", a[i]);
            return NULL;
        }
    int *v = srs_calloc(ctx, n ? n : 1, sizeof *v);
    for (size_t i = 0; v && i < n; i++) v[i] = (int)a[i];
    return v;
}

/* ---- partition ------------------------------------------------------------ */

/* Vertices of M^N whose owner is face f (butterfly.h's rule). */
static uint64_t face_weight(const srs_basemesh *m, unsigned N, uint32_t f)
{
    uint64_t n = (uint64_t)1 << N, w = srs_interior_count(n);
    for (uint32_t k = 0; k < 3; k++) {
        uint32_t h = 3 * f + k;
        if (m->v_he[m->fv[h]] == h) w++;
        if (srs_he_is_canonical(m, h)) w += n - 1;
    }
    return w;
}

int srs_ranks_plan(srs_ctx *ctx, const srs_basemesh *m, unsigned N)
{
    srs_ranks *d = ctx->ranks;
    if (!d || d->size < 2) return SRS_OK;
    srs_ranks_unplan(ctx);
    uint32_t *first = srs_calloc(ctx, (size_t)d->size + 1, sizeof *first);
    if (!first) return SRS_E_NOMEM;
    uint64_t total = 0;
    for (uint32_t f = 0; f < m->nf; f++) total += face_weight(m, N, f);
    /* F_r = the first face whose preceding weight reaches r/P of the total */
    uint64_t cum = 0;
    int r = 1;
    for (uint32_t f = 0; f < m->nf && r < d->size; f++) {
        while (r < d->size && (long double)cum * d->size >= (long double)total * r) first[r++] = f;
        cum += face_weight(m, N, f);
    }
    while (r <= d->size) first[r++] = m->nf;
    d->first = first;
    d->plan_nf = m->nf;
    return SRS_OK;
}

void srs_ranks_unplan(srs_ctx *ctx)
{
    srs_ranks *d = ctx->ranks;
    if (!d) return;
    srs_free(ctx, d->first);
    d->first = NULL;
    d->plan_nf = 0;
}

static int planned(const srs_ctx *ctx, uint32_t nf)
{
    const srs_ranks *d = ctx->ranks;
    return d && d->size > 1 && d->first && d->plan_nf == nf;
}

uint32_t srs_ranks_first(const srs_ctx *ctx, uint32_t nf, int r)
{
    if (!planned(ctx, nf)) return r <= 0 ? 0 : nf;
    return ctx->ranks->first[r];
}

void srs_ranks_faces(const srs_ctx *ctx, uint32_t nf, uint32_t *f0, uint32_t *f1)
{
    int r = srs_ranks_rank(ctx);
    if (!planned(ctx, nf)) r = 0;
    *f0 = srs_ranks_first(ctx, nf, r);
    *f1 = planned(ctx, nf) ? srs_ranks_first(ctx, nf, r + 1) : nf;
}

static int face_rank(const srs_ranks *d, uint32_t f)
{
    int lo = 0, hi = d->size - 1; /* the last r with first[r] <= f */
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (d->first[mid] <= f) lo = mid;
        else hi = mid - 1;
    }
    return lo;
}

/* Owner face of flat level-l id (butterfly.h's rule). */
static uint32_t owner_face(const srs_basemesh *m, unsigned l, uint64_t id)
{
    uint64_t n = (uint64_t)1 << l;
    if (id < m->nv) return m->v_he[id] / 3;
    uint64_t e0 = m->nv, i0 = m->nv + (uint64_t)m->ne * (n - 1);
    if (id < i0) return m->edge_he[(id - e0) / (n - 1)] / 3;
    return (uint32_t)((id - i0) / srs_interior_count(n));
}

int srs_ranks_owner(const srs_ctx *ctx, const srs_basemesh *m, unsigned l, uint64_t id)
{
    if (!planned(ctx, m->nf)) return 0;
    return face_rank(ctx->ranks, owner_face(m, l, id));
}

/* ---- halo lists ------------------------------------------------------------ */

typedef struct {
    uint64_t *v;
    size_t n, cap;
} idvec;

static int idvec_push(srs_ctx *ctx, idvec *a, uint64_t x)
{
    if (a->n == a->cap) {
        size_t cap = a->cap ? 2 * a->cap : 1024;
        uint64_t *v = srs_realloc(ctx, a->v, a->n * sizeof *v, cap * sizeof *v);
        if (!v) return SRS_E_NOMEM;
        a->v = v;
        a->cap = cap;
    }
    a->v[a->n++] = x;
    return SRS_OK;
}

static int cmp_u64(const void *x, const void *y)
{
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

static void idvec_unique(idvec *a)
{
    if (!a->n) return;
    qsort(a->v, a->n, sizeof *a->v, cmp_u64);
    size_t k = 1;
    for (size_t i = 1; i < a->n; i++)
        if (a->v[i] != a->v[k - 1]) a->v[k++] = a->v[i];
    a->n = k;
}

/* Faces around each base vertex (CSR), to find the patches next to a face. */
typedef struct {
    uint32_t *start, *face;
} incidence;

static int incidence_build(srs_ctx *ctx, const srs_basemesh *m, incidence *in)
{
    in->start = srs_calloc(ctx, (size_t)m->nv + 1, sizeof *in->start);
    in->face = srs_calloc(ctx, 3 * (size_t)m->nf, sizeof *in->face);
    if (!in->start || !in->face) return SRS_E_NOMEM;
    for (size_t h = 0; h < 3 * (size_t)m->nf; h++) in->start[m->fv[h] + 1]++;
    for (uint32_t v = 0; v < m->nv; v++) in->start[v + 1] += in->start[v];
    uint32_t *fill = srs_calloc(ctx, m->nv ? m->nv : 1, sizeof *fill);
    if (!fill) return SRS_E_NOMEM;
    for (size_t h = 0; h < 3 * (size_t)m->nf; h++) {
        uint32_t v = m->fv[h];
        in->face[in->start[v] + fill[v]++] = (uint32_t)(h / 3);
    }
    srs_free(ctx, fill);
    return SRS_OK;
}

static void incidence_free(srs_ctx *ctx, incidence *in)
{
    srs_free(ctx, in->start);
    srs_free(ctx, in->face);
}

/* Pushes the points of face g with coordinate c in [lo, hi]. */
static int push_band(srs_ctx *ctx, const srs_basemesh *m, unsigned l, uint32_t g, unsigned c,
                     uint32_t lo, uint32_t hi, idvec *out)
{
    uint32_t n = (uint32_t)1 << l;
    unsigned c1 = (c + 1) % 3, c2 = (c + 2) % 3;
    for (uint32_t t = lo; t <= hi; t++)
        for (uint32_t a = 0; a <= n - t; a++) {
            uint32_t q[3];
            q[c] = t;
            q[c1] = a;
            q[c2] = n - t - a;
            srs_gp p = {g, q[0], q[1], q[2]};
            if (idvec_push(ctx, out, srs_gp_id(m, l, p))) return SRS_E_NOMEM;
        }
    return SRS_OK;
}

/* The ids reader rank r's stencils read at level l (with duplicates and its
 * own ids): for each patch g sharing a base vertex with one of r's faces,
 * the points of g within D rows of each shared base edge and within D of
 * each shared corner, plus every base vertex. The stencils of a vertex
 * owned by face f read level-l points within one step of f's closed patch
 * (butterfly: every stencil point is a neighbour of a parent-edge endpoint;
 * update: the ring of an even vertex); D = SRS_RANKS_HALO_ROWS >= 1 keeps a
 * margin, and tests check the rule by poisoning everything else. */
static int reads_of(srs_ctx *ctx, const srs_basemesh *m, unsigned l, const incidence *in,
                    uint32_t f0, uint32_t f1, idvec *out)
{
    uint32_t n = (uint32_t)1 << l, D = SRS_RANKS_HALO_ROWS < n ? SRS_RANKS_HALO_ROWS : n;
    for (uint32_t b = 0; b < m->nv; b++)
        if (idvec_push(ctx, out, b)) return SRS_E_NOMEM;
    for (uint32_t f = f0; f < f1; f++) {
        const uint32_t *cf = m->fv + 3 * (size_t)f;
        for (int k = 0; k < 3; k++)
            for (uint32_t i = in->start[cf[k]]; i < in->start[cf[k] + 1]; i++) {
                uint32_t g = in->face[i];
                if (g >= f0 && g < f1) continue; /* r's own patch */
                const uint32_t *cg = m->fv + 3 * (size_t)g;
                int shared[3];
                for (int kk = 0; kk < 3; kk++)
                    shared[kk] = cg[kk] == cf[0] || cg[kk] == cf[1] || cg[kk] == cf[2];
                int rc = SRS_OK;
                for (int kk = 0; kk < 3 && !rc; kk++) {
                    /* corner kk: coordinate kk >= n - D */
                    if (shared[kk]) rc = push_band(ctx, m, l, g, (unsigned)kk, n - D, n, out);
                    /* half-edge 3g+kk joins corners kk, kk+1: coordinate kk+2 <= D */
                    if (!rc && shared[kk] && shared[(kk + 1) % 3])
                        rc = push_band(ctx, m, l, g, (unsigned)(kk + 2) % 3, 0, D, out);
                }
                if (rc) return rc;
            }
    }
    return SRS_OK;
}

/* One exchange's lists: ids sent to / received from each rank, ascending. */
typedef struct {
    idvec *send, *recv; /* size entries each */
} halo_lists;

static void lists_free(srs_ctx *ctx, int size, halo_lists *hl)
{
    for (int r = 0; hl->send && r < size; r++) srs_free(ctx, hl->send[r].v);
    for (int r = 0; hl->recv && r < size; r++) srs_free(ctx, hl->recv[r].v);
    srs_free(ctx, hl->send);
    srs_free(ctx, hl->recv);
}

static int lists_build(srs_ctx *ctx, const srs_basemesh *m, unsigned l, halo_lists *hl)
{
    const srs_ranks *d = ctx->ranks;
    incidence in = {NULL, NULL};
    idvec reads = {NULL, 0, 0};
    hl->send = srs_calloc(ctx, (size_t)d->size, sizeof *hl->send);
    hl->recv = srs_calloc(ctx, (size_t)d->size, sizeof *hl->recv);
    int rc = hl->send && hl->recv ? incidence_build(ctx, m, &in) : SRS_E_NOMEM;
    for (int r = 0; r < d->size && !rc; r++) {
        reads.n = 0;
        rc = reads_of(ctx, m, l, &in, d->first[r], d->first[r + 1], &reads);
        if (rc) break;
        idvec_unique(&reads);
        for (size_t i = 0; i < reads.n && !rc; i++) {
            int o = face_rank(d, owner_face(m, l, reads.v[i]));
            if (r == d->rank && o != r) rc = idvec_push(ctx, &hl->recv[o], reads.v[i]);
            else if (r != d->rank && o == d->rank) rc = idvec_push(ctx, &hl->send[r], reads.v[i]);
        }
    }
    srs_free(ctx, reads.v);
    incidence_free(ctx, &in);
    return rc;
}

/* Debug: NaN in every entry this rank neither owns nor received. */
static void poison(srs_ctx *ctx, const srs_basemesh *m, unsigned l, double *x,
                   const halo_lists *hl)
{
    const srs_ranks *d = ctx->ranks;
    uint64_t nvert = srs_level_vertex_count(m, l);
    size_t *pos = srs_calloc(ctx, (size_t)d->size, sizeof *pos);
    if (!pos) return; /* a debug aid: the exchange itself succeeded */
    for (uint64_t id = 0; id < nvert; id++) {
        int o = face_rank(d, owner_face(m, l, id));
        if (o == d->rank) continue;
        const idvec *rv = &hl->recv[o];
        while (pos[o] < rv->n && rv->v[pos[o]] < id) pos[o]++;
        if (pos[o] < rv->n && rv->v[pos[o]] == id) continue;
        x[3 * id] = x[3 * id + 1] = x[3 * id + 2] = NAN;
    }
    srs_free(ctx, pos);
}

int srs_ranks_halo(srs_ctx *ctx, const srs_basemesh *m, unsigned l, double *x, int rc)
{
    rc = srs_ranks_agree(ctx, rc);
    if (rc || !planned(ctx, m->nf)) return rc;
    srs_ranks *d = ctx->ranks;
    halo_lists hl = {NULL, NULL};
    size_t P = (size_t)d->size;
    size_t *cnt = srs_calloc(ctx, 4 * P, sizeof *cnt);
    double *sbuf = NULL, *rbuf = NULL;
    rc = cnt ? lists_build(ctx, m, l, &hl) : SRS_E_NOMEM;
    size_t ns = 0, nr = 0;
    if (!rc) {
        size_t *scnt = cnt, *sdis = cnt + P, *rcnt = cnt + 2 * P, *rdis = cnt + 3 * P;
        for (size_t r = 0; r < P; r++) {
            sdis[r] = 24 * ns, scnt[r] = 24 * hl.send[r].n, ns += hl.send[r].n;
            rdis[r] = 24 * nr, rcnt[r] = 24 * hl.recv[r].n, nr += hl.recv[r].n;
        }
        sbuf = srs_malloc(ctx, 24 * ns);
        rbuf = srs_malloc(ctx, 24 * nr);
        if (!sbuf || !rbuf) rc = SRS_E_NOMEM;
    }
    if (!rc) {
        double *p = sbuf;
        for (size_t r = 0; r < P; r++)
            for (size_t i = 0; i < hl.send[r].n; i++, p += 3) memcpy(p, x + 3 * hl.send[r].v[i], 24);
    }
    int *ic = rc ? NULL : int_counts(ctx, cnt, 4 * P);
    if (!rc && !ic) rc = ctx->err ? ctx->err : SRS_E_NOMEM;
    rc = srs_ranks_agree(ctx, rc);
    if (!rc && d->ops->alltoallv(d->comm, sbuf, ic, ic + P, rbuf, ic + 2 * P, ic + 3 * P))
        rc = transport_failed(ctx, "halo exchange");
    srs_free(ctx, ic);
    if (!rc) {
        const double *p = rbuf;
        for (size_t r = 0; r < P; r++)
            for (size_t i = 0; i < hl.recv[r].n; i++, p += 3) memcpy(x + 3 * hl.recv[r].v[i], p, 24);
        if (d->poison) poison(ctx, m, l, x, &hl);
    }
    srs_free(ctx, sbuf);
    srs_free(ctx, rbuf);
    lists_free(ctx, d->size, &hl);
    srs_free(ctx, cnt);
    return rc;
}

/* ---- gathers ---------------------------------------------------------------- */

int srs_ranks_faces_allgather(srs_ctx *ctx, uint32_t nf, size_t rec_bytes, void *buf, int rc)
{
    rc = srs_ranks_agree(ctx, rc);
    if (rc || !planned(ctx, nf)) return rc;
    srs_ranks *d = ctx->ranks;
    size_t P = (size_t)d->size;
    size_t *cnt = srs_calloc(ctx, 2 * P, sizeof *cnt);
    if (!cnt) rc = SRS_E_NOMEM;
    for (size_t r = 0; !rc && r < P; r++) {
        cnt[P + r] = (size_t)d->first[r] * rec_bytes;
        cnt[r] = (size_t)(d->first[r + 1] - d->first[r]) * rec_bytes;
    }
    int *ic = rc ? NULL : int_counts(ctx, cnt, 2 * P);
    if (!rc && !ic) rc = ctx->err ? ctx->err : SRS_E_NOMEM;
    rc = srs_ranks_agree(ctx, rc);
    char *mine = (char *)buf + (size_t)d->first[d->rank] * rec_bytes;
    if (!rc && d->ops->allgatherv(d->comm, mine, ic[d->rank], buf, ic, ic + P))
        rc = transport_failed(ctx, "allgather");
    srs_free(ctx, ic);
    srs_free(ctx, cnt);
    return rc;
}

int srs_ranks_allgather_bytes(srs_ctx *ctx, const void *mine, size_t bytes, void **out,
                             size_t *out_bytes, int rc)
{
    *out = NULL;
    *out_bytes = 0;
    rc = srs_ranks_agree(ctx, rc);
    if (rc) return rc;
    size_t P = (size_t)srs_ranks_size(ctx), r0 = (size_t)srs_ranks_rank(ctx);
    uint64_t *sz = srs_calloc(ctx, P, sizeof *sz);
    size_t *cnt = srs_calloc(ctx, 2 * P, sizeof *cnt);
    if (!sz || !cnt) rc = SRS_E_NOMEM;
    else sz[r0] = bytes;
    rc = srs_ranks_sum_u64(ctx, sz, P, rc);
    size_t total = 0;
    for (size_t r = 0; !rc && r < P; r++) cnt[r] = (size_t)sz[r], cnt[P + r] = total, total += cnt[r];
    char *all = rc ? NULL : srs_malloc(ctx, total);
    if (!rc && !all) rc = SRS_E_NOMEM;
    int *ic = rc || P == 1 ? NULL : int_counts(ctx, cnt, 2 * P);
    if (!rc && P > 1 && !ic) rc = ctx->err ? ctx->err : SRS_E_NOMEM;
    rc = srs_ranks_agree(ctx, rc);
    if (!rc && P == 1) memcpy(all, mine, bytes);
    else if (!rc && ctx->ranks->ops->allgatherv(ctx->ranks->comm, mine, ic[r0], all, ic, ic + P))
        rc = transport_failed(ctx, "allgather");
    srs_free(ctx, ic);
    srs_free(ctx, sz);
    srs_free(ctx, cnt);
    if (rc) srs_free(ctx, all);
    else *out = all, *out_bytes = total;
    return rc;
}

#define DIST_CHUNK ((size_t)1 << 26) /* bytes per message: 64 MiB */

int srs_ranks_gather_root(srs_ctx *ctx, void *buf, size_t mine, size_t cap, size_t *total, int rc)
{
    *total = mine;
    rc = srs_ranks_agree(ctx, rc);
    if (rc || !srs_ranks_multi(ctx)) return rc;
    srs_ranks *d = ctx->ranks;
    size_t P = (size_t)d->size;
    uint64_t *sz = srs_calloc(ctx, P, sizeof *sz);
    if (!sz) rc = SRS_E_NOMEM;
    else sz[d->rank] = mine;
    rc = srs_ranks_sum_u64(ctx, sz, P, rc);
    uint64_t all = 0;
    for (size_t r = 0; !rc && r < P; r++) all += sz[r];
    if (!rc && d->rank == 0 && all > cap)
        rc = srs_fail(ctx, SRS_E_GENERIC, "gather: %llu bytes for a buffer of %zu",
                      (unsigned long long)all, cap);
    rc = srs_ranks_agree(ctx, rc);
    size_t at = (size_t)sz[0];
    for (size_t r = 1; !rc && r < P; r++) {
        if (d->rank == 0) rc = srs_ranks_recv(ctx, (char *)buf + at, (size_t)sz[r], (int)r);
        if (d->rank == (int)r) rc = srs_ranks_send(ctx, buf, (size_t)sz[r], 0);
        at += (size_t)sz[r];
    }
    if (!rc) *total = (size_t)all;
    srs_free(ctx, sz);
    return srs_ranks_agree(ctx, rc);
}

int srs_ranks_bcast(srs_ctx *ctx, void *buf, size_t bytes, int rc)
{
    rc = srs_ranks_agree(ctx, rc);
    if (rc || !srs_ranks_multi(ctx)) return rc;
    for (size_t off = 0; off < bytes && !rc; off += DIST_CHUNK) {
        size_t k = bytes - off < DIST_CHUNK ? bytes - off : DIST_CHUNK;
        if (ctx->ranks->ops->bcast(ctx->ranks->comm, (char *)buf + off, k, 0))
            rc = transport_failed(ctx, "broadcast");
    }
    return rc;
}

int srs_ranks_sum_u64(srs_ctx *ctx, uint64_t *v, size_t n, int rc)
{
    rc = srs_ranks_agree(ctx, rc);
    if (rc || !srs_ranks_multi(ctx)) return rc;
    if (ctx->ranks->ops->sum_u64(ctx->ranks->comm, v, n)) rc = transport_failed(ctx, "reduction");
    return rc;
}

#define FUNNEL_BYTES ((size_t)1 << 20) /* bytes per chunk */

int srs_ranks_funnel(srs_ctx *ctx, uint64_t count, size_t rec_bytes, srs_ranks_src src,
                    void *src_opaque, srs_ranks_put put, void *put_opaque, int rc)
{
    rc = srs_ranks_agree(ctx, rc);
    if (rc) return rc;
    size_t P = (size_t)srs_ranks_size(ctx), me = (size_t)srs_ranks_rank(ctx);
    size_t per = FUNNEL_BYTES / rec_bytes ? FUNNEL_BYTES / rec_bytes : 1;
    uint64_t *cnt = srs_calloc(ctx, P, sizeof *cnt);
    void *buf = srs_malloc(ctx, per * rec_bytes);
    if (!cnt || !buf) rc = SRS_E_NOMEM;
    else cnt[me] = count;
    rc = srs_ranks_sum_u64(ctx, cnt, P, rc);
    /* a local failure from here on is carried to the end, never skipping a
     * message another rank waits for */
    int local = SRS_OK, io = SRS_OK;
    for (size_t r = 0; !rc && !io && r < P; r++) {
        if (me != 0 && me != r) continue;
        for (uint64_t done = 0; done < cnt[r] && !io;) {
            size_t k = cnt[r] - done < per ? (size_t)(cnt[r] - done) : per;
            if (me == r && !local) local = src(src_opaque, buf, k);
            if (me == r && local) memset(buf, 0, k * rec_bytes); /* still sent, discarded */
            if (me != 0) io = srs_ranks_send(ctx, buf, k * rec_bytes, 0);
            if (me == 0 && r != 0) io = srs_ranks_recv(ctx, buf, k * rec_bytes, (int)r);
            if (me == 0 && !io && !local) local = put(put_opaque, buf, k);
            done += k;
        }
    }
    srs_free(ctx, cnt);
    srs_free(ctx, buf);
    if (io) return io; /* the transport is broken: agreement would hang */
    return srs_ranks_agree(ctx, rc ? rc : local);
}

int srs_ranks_send(srs_ctx *ctx, const void *buf, size_t bytes, int to)
{
    for (size_t off = 0; off < bytes; off += DIST_CHUNK) {
        size_t k = bytes - off < DIST_CHUNK ? bytes - off : DIST_CHUNK;
        if (ctx->ranks->ops->send(ctx->ranks->comm, (const char *)buf + off, k, to))
            return transport_failed(ctx, "send");
    }
    return SRS_OK;
}

int srs_ranks_recv(srs_ctx *ctx, void *buf, size_t bytes, int from)
{
    for (size_t off = 0; off < bytes; off += DIST_CHUNK) {
        size_t k = bytes - off < DIST_CHUNK ? bytes - off : DIST_CHUNK;
        if (ctx->ranks->ops->recv(ctx->ranks->comm, (char *)buf + off, k, from))
            return transport_failed(ctx, "receive");
    }
    return SRS_OK;
}
