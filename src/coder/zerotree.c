/* zerotree.c -- coefficient trees and the SPIHT bit-plane coder (see zerotree.h). */
#include "coder/zerotree.h"
#include "mesh/patchorder.h"

#include <math.h>
#include <string.h>

/* ---- trees ------------------------------------------------------------- */

typedef struct {
    int32_t u, v, w;
} ivec;

static const ivec unit_dirs[6] = {{1, -1, 0}, {-1, 1, 0}, {0, 1, -1},
                                  {0, -1, 1}, {-1, 0, 1}, {1, 0, -1}};

static int is_unit(ivec g)
{
    int pos = (g.u == 1) + (g.v == 1) + (g.w == 1);
    int neg = (g.u == -1) + (g.v == -1) + (g.w == -1);
    return pos == 1 && neg == 1;
}

/* The parent-edge direction d of odd point p (level-j coordinates): p - d
 * and p + d are the even endpoints. The two odd coordinates tell it. */
static ivec odd_direction(srs_gp p)
{
    ivec d = {0, 0, 0};
    if ((p.u & 1) && (p.v & 1)) { d.u = 1; d.v = -1; }
    else if ((p.v & 1) && (p.w & 1)) { d.v = 1; d.w = -1; }
    else { d.w = 1; d.u = -1; }
    return d;
}

/* Appends the apex children of p inside p's own face: for each face (A, B,
 * C) of M^{j-1} on the parent edge that lies in this patch, the level-(j+1)
 * midpoint of the edge parallel to AB, which is p + C in level-(j+1)
 * coordinates. */
static unsigned apex_children(srs_gp p, uint32_t n, srs_gp *out)
{
    ivec d = odd_direction(p);
    int64_t au = (int64_t)p.u - d.u, av = (int64_t)p.v - d.v, aw = (int64_t)p.w - d.w;
    unsigned k = 0;
    for (int i = 0; i < 6; i++) {
        ivec g = unit_dirs[i];
        ivec gd = {g.u - d.u, g.v - d.v, g.w - d.w};
        if (!is_unit(gd)) continue;
        int64_t cu = au + 2 * g.u, cv = av + 2 * g.v, cw = aw + 2 * g.w;
        if (cu < 0 || cv < 0 || cw < 0 || cu > n || cv > n || cw > n) continue;
        srs_gp c = {p.f, (uint32_t)(p.u + cu), (uint32_t)(p.v + cv), (uint32_t)(p.w + cw)};
        out[k++] = c;
    }
    return k;
}

/* p, a point on a base edge of its face, written in the face across that
 * edge; 0 on a boundary edge. */
static int across_edge(const srs_basemesh *m, uint32_t n, srs_gp p, srs_gp *q)
{
    uint32_t k, t;
    if (p.w == 0) { k = 0; t = p.v; }
    else if (p.u == 0) { k = 1; t = p.w; }
    else { k = 2; t = p.u; }
    uint32_t h = m->he_opp[3 * p.f + k];
    if (h == SRS_NONE) return 0;
    /* the opposite half-edge runs the other way: parameter n - t from its start */
    uint32_t s = n - t, kk = h % 3;
    q->f = h / 3;
    if (kk == 0) { q->u = n - s; q->v = s; q->w = 0; }
    else if (kk == 1) { q->u = 0; q->v = n - s; q->w = s; }
    else { q->u = s; q->v = 0; q->w = n - s; }
    return 1;
}

unsigned srs_zt_children(const srs_basemesh *m, unsigned j, srs_gp p, srs_gp out[4])
{
    uint32_t n = 1u << j;
    ivec d = odd_direction(p);
    srs_gp lo = {p.f, 2 * p.u - d.u, 2 * p.v - d.v, 2 * p.w - d.w};
    srs_gp hi = {p.f, 2 * p.u + d.u, 2 * p.v + d.v, 2 * p.w + d.w};
    out[0] = lo;
    out[1] = hi;
    unsigned k = 2 + apex_children(p, n, out + 2);
    if (k == 3) { /* p on a base edge: the other face of the parent edge is across it */
        srs_gp q;
        if (across_edge(m, n, p, &q)) k += apex_children(q, n, out + 3);
    }
    return k;
}

void srs_zt_tree_free(srs_ctx *ctx, srs_zt_tree *t)
{
    srs_free(ctx, t->first_child);
    srs_free(ctx, t->parent);
    srs_free(ctx, t->record);
    srs_free(ctx, t->level);
    memset(t, 0, sizeof *t);
}

/* Children (level-(j+1) record indices) of every level-j record, by record. */
static int level_children(srs_ctx *ctx, const srs_basemesh *m, unsigned j, uint32_t *kids,
                          uint8_t *nkids)
{
    enum { CHUNK = 256 };
    srs_gp pts[CHUNK], ch[4];
    uint64_t r = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        srs_porder it;
        srs_porder_init(&it, m, j, f);
        size_t got;
        while ((got = srs_porder_next(&it, pts, CHUNK)) > 0) {
            for (size_t i = 0; i < got; i++, r++) {
                unsigned k = srs_zt_children(m, j, pts[i], ch);
                nkids[r] = (uint8_t)k;
                for (unsigned c = 0; c < k; c++)
                    kids[4 * r + c] = (uint32_t)srs_gp_file_index(m, j + 1, ch[c]);
            }
        }
    }
    if (r != srs_level_new_count(m, j))
        return srs_fail(ctx, SRS_E_GENERIC, "internal: level %u enumerates %llu records, expected %llu",
                        j, (unsigned long long)r, (unsigned long long)srs_level_new_count(m, j));
    return SRS_OK;
}

static int tree_alloc(srs_ctx *ctx, srs_zt_tree *t)
{
    size_t c = t->count;
    t->first_child = srs_malloc(ctx, (c + 1) * sizeof *t->first_child);
    t->parent = srs_malloc(ctx, (c ? c : 1) * sizeof *t->parent);
    t->record = srs_malloc(ctx, (c ? c : 1) * sizeof *t->record);
    t->level = srs_malloc(ctx, c ? c : 1);
    return t->first_child && t->parent && t->record && t->level ? SRS_OK : SRS_E_NOMEM;
}

int srs_zt_tree_build(srs_ctx *ctx, const srs_basemesh *m, unsigned levels, srs_zt_tree *t)
{
    memset(t, 0, sizeof *t);
    if (levels < 1 || levels > SRS_MAX_LEVELS)
        return srs_fail(ctx, SRS_E_ARG, "zerotree: %u levels (1..%d)", levels, SRS_MAX_LEVELS);
    uint64_t total = srs_level_vertex_count(m, levels) - m->nv;
    if (total > SRS_ZT_MAX_NODES)
        return srs_fail(ctx, SRS_E_LIMIT, "the coder handles at most %u coefficients, this mesh has %llu",
                        SRS_ZT_MAX_NODES, (unsigned long long)total);
    t->levels = levels;
    t->count = (uint32_t)total;
    t->roots = (uint32_t)srs_level_new_count(m, 1);
    t->level_start[1] = 0;
    for (unsigned j = 1; j <= levels; j++)
        t->level_start[j + 1] = t->level_start[j] + (uint32_t)srs_level_new_count(m, j);
    if (tree_alloc(ctx, t)) { srs_zt_tree_free(ctx, t); return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the coefficient trees"); }

    uint32_t n1 = t->level_start[2];
    for (uint32_t i = 0; i < n1; i++) {
        t->record[i] = i;
        t->parent[i] = UINT32_MAX;
        t->level[i] = 1;
    }
    uint32_t *kids = NULL;
    uint8_t *nkids = NULL;
    int rc = SRS_OK;
    uint32_t next = n1;
    for (unsigned j = 1; j < levels && !rc; j++) {
        uint64_t cj = srs_level_new_count(m, j);
        kids = srs_malloc(ctx, (size_t)cj * 4 * sizeof *kids);
        nkids = srs_malloc(ctx, (size_t)cj);
        if (!kids || !nkids) { rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory building level %u of the trees", j); break; }
        if ((rc = level_children(ctx, m, j, kids, nkids))) break;
        for (uint32_t i = t->level_start[j]; i < t->level_start[j + 1]; i++) {
            uint32_t r = t->record[i];
            t->first_child[i] = next;
            for (unsigned c = 0; c < nkids[r]; c++, next++) {
                if (next >= t->level_start[j + 2]) break;
                t->record[next] = kids[4 * (size_t)r + c];
                t->parent[next] = i;
                t->level[next] = (uint8_t)(j + 1);
            }
        }
        if (next != t->level_start[j + 2])
            rc = srs_fail(ctx, SRS_E_GENERIC, "internal: level %u has %u children for %u nodes", j,
                          next - t->level_start[j + 1], t->level_start[j + 2] - t->level_start[j + 1]);
        srs_free(ctx, kids);
        srs_free(ctx, nkids);
        kids = NULL;
        nkids = NULL;
    }
    srs_free(ctx, kids);
    srs_free(ctx, nkids);
    if (rc) { srs_zt_tree_free(ctx, t); return rc; }
    for (uint32_t i = t->level_start[levels]; i <= t->count; i++) t->first_child[i] = t->count;
    return SRS_OK;
}

/* A block's forest: the nodes of levels j0..jl under the level-j0 nodes
 * [a, b) of t, renumbered in t's order. The nodes of each level form one
 * range of t (the children of a range of parents are a range), so the
 * local arrays are t's shifted by one offset per level. */
int srs_zt_subtree(srs_ctx *ctx, const srs_zt_tree *t, unsigned j0, uint32_t a, uint32_t b, unsigned jl,
                   srs_zt_tree *out)
{
    memset(out, 0, sizeof *out);
    if (j0 < 1 || jl < j0 || jl > t->levels || a >= b || a < t->level_start[j0] || b > t->level_start[j0 + 1])
        return srs_fail(ctx, SRS_E_ARG, "zerotree: no forest at levels %u..%u, nodes %u..%u", j0, jl, a, b);
    uint32_t s[SRS_MAX_LEVELS + 2], e[SRS_MAX_LEVELS + 2];
    s[j0] = a;
    e[j0] = b;
    uint64_t count = 0;
    for (unsigned j = j0; j <= jl; j++) {
        out->level_start[j] = (uint32_t)count;
        count += e[j] - s[j];
        if (j < jl) {
            s[j + 1] = t->first_child[s[j]];
            e[j + 1] = t->first_child[e[j]];
        }
    }
    out->level_start[jl + 1] = (uint32_t)count;
    out->levels = jl;
    out->count = (uint32_t)count;
    out->roots = b - a;
    if (tree_alloc(ctx, out)) {
        srs_zt_tree_free(ctx, out);
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for a block of %llu coefficients", (unsigned long long)count);
    }
    for (unsigned j = j0; j <= jl; j++) {
        uint32_t o = out->level_start[j];
        for (uint32_t i = s[j]; i < e[j]; i++) {
            uint32_t k = o + (i - s[j]);
            out->record[k] = t->record[i];
            out->level[k] = t->level[i];
            out->parent[k] = j == j0 ? UINT32_MAX : t->parent[i] - s[j - 1] + out->level_start[j - 1];
            out->first_child[k] = j == jl ? out->count : t->first_child[i] - s[j + 1] + out->level_start[j + 1];
        }
    }
    out->first_child[out->count] = out->count;
    return SRS_OK;
}

/* ---- the coder ---------------------------------------------------------- */

enum { LV = 12 };       /* level classes of the contexts: 1..11, 12+ */
enum { ZT_OK = 0, ZT_STOP = 1, ZT_ERR = 2 };
#define LIS_TYPE_B 0x80000000u

typedef struct {
    srs_rc_model sig[3][LV][3][3];   /* LIP test: parent state, other components significant */
    srs_rc_model child[3][LV][2][3]; /* child of a split set: parent significant, others */
    srs_rc_model dset[3][LV][2][3];  /* D(i): i significant, i's other components */
    srs_rc_model lset[3][LV][2];     /* L(i): i significant */
    srs_rc_model sign[3][LV];
    srs_rc_model ref[3][LV][2];      /* refinement: first refinement bit or later */
    srs_rc_model apply;
} zt_models;
_Static_assert(sizeof(zt_models) == SRS_ZT_MODELS * sizeof(srs_rc_model), "SRS_ZT_MODELS counts zt_models");

typedef struct {
    uint32_t *a;
    size_t len, cap;
} zt_list;

typedef struct {
    srs_ctx *ctx;
    const srs_zt_tree *t;
    int enc;
    srs_rc_enc *e;
    srs_rc_dec *d;
    const double *cq;      /* encoder: the coefficients / q */
    int8_t *dlog, *llog;   /* encoder: top bit of the descendants / grand-descendants */
    uint64_t *mag;         /* decoder: bits decoded so far */
    uint8_t *flags;        /* bit c: significant, bit 3 + c: negative */
    int8_t *splane;        /* plane where significant */
    int8_t *shown;         /* the plane down to which the bits are shown */
    zt_list lip[3], lis[3], lsp[3]; /* all sorted by node number */
    zt_list sig_lip[3], sig_lis[3];  /* found significant in this plane's LIP / LIS pass */
    zt_list lis_out, queue, lip_new; /* scratch of one LIS pass */
    zt_models *mo;
    int planes, lag;
    srs_zt_trace *trace;   /* encoder: truncation points, or NULL */
    srs_zt_record *rec;    /* encoder: first decisions per model, or NULL */
    double dist;           /* encoder: weighted squared error of the decoder's reconstruction */
    double w[3];           /* its weights per component */
    unsigned steps_done;
    int trace_err;
} zt;

static inline int lv_of(const zt *z, uint32_t i)
{
    int l = z->t->level[i];
    return (l < LV ? l : LV) - 1;
}

static inline uint64_t sym_of(const zt *z, uint32_t i, int c)
{
    return z->enc ? srs_zt_symbol(z->cq[3 * (size_t)i + c]) : z->mag[3 * (size_t)i + c];
}

static inline int others_sig(const zt *z, uint32_t i, int c)
{
    unsigned f = z->flags[i] & 7u & ~(1u << c);
    return (int)((f & 1) + ((f >> 1) & 1) + ((f >> 2) & 1));
}

static inline int is_sig(const zt *z, uint32_t i, int c) { return (z->flags[i] >> c) & 1; }

static inline int ilog2_or_neg(uint64_t x) { return x ? 63 - __builtin_clzll(x) : -1; }

static unsigned planes_done_of(const zt *z)
{
    return z->steps_done > (unsigned)z->lag ? z->steps_done - (unsigned)z->lag : 0;
}

/* Records the state after the decisions coded so far: the bytes a decoder
 * needs to determine them all (the bytes out, those held for a carry, and
 * the four bytes of low: every continuation of the final stream's prefix of
 * that length lies inside the current interval), and the distortion. */
static int trace_point(zt *z)
{
    srs_zt_trace *tr = z->trace;
    if (tr->len == tr->cap) {
        size_t cap = tr->cap ? 2 * tr->cap : 256;
        srs_zt_point *na = srs_realloc(z->ctx, tr->a, tr->cap * sizeof *na, cap * sizeof *na);
        if (!na) {
            z->trace_err = srs_fail(z->ctx, SRS_E_NOMEM, "out of memory for %zu truncation points", cap);
            return -1;
        }
        tr->a = na;
        tr->cap = cap;
    }
    const srs_rc_enc *e = z->e;
    srs_zt_point *p = &tr->a[tr->len++];
    p->decisions = e->decisions;
    p->bytes = e->decisions ? e->len + e->pending + 4 - (e->started ? 0 : 1) : 0;
    p->dist = z->dist;
    p->planes_done = planes_done_of(z);
    return 0;
}

/* One decision: the encoder codes `bit`, the decoder returns what the stream
 * says. -1: stop (the decoder's input ends, the encoder's budget is met or
 * its truncation table cannot grow). */
static inline int code(zt *z, srs_rc_model *m, int bit)
{
    if (z->enc) {
        if (srs_rc_enc_full(z->e)) return -1;
        if (z->trace && (z->e->decisions % SRS_ZT_TRACE_EVERY) == 0 && trace_point(z)) return -1;
        if (z->rec) {
            size_t k = (size_t)(m - &z->mo->sig[0][0][0][0]);
            if (z->rec->n[k] < SRS_ZT_RECORD) {
                z->rec->at[k][z->rec->n[k]] = z->e->decisions < UINT32_MAX ? (uint32_t)z->e->decisions : UINT32_MAX;
                z->rec->bits[k] |= (uint64_t)(bit != 0) << z->rec->n[k]++;
            }
        }
        srs_rc_encode(z->e, m, bit);
        return bit;
    }
    return srs_rc_decode(z->d, m);
}

static int list_reserve(zt *z, zt_list *l, size_t n)
{
    if (n <= l->cap) return ZT_OK;
    size_t cap = l->cap ? l->cap : 1024;
    while (cap < n) cap *= 2;
    uint32_t *na = srs_realloc(z->ctx, l->a, l->cap * sizeof *na, cap * sizeof *na);
    if (!na) {
        srs_fail(z->ctx, SRS_E_NOMEM, "out of memory growing a coder list to %zu entries", cap);
        return ZT_ERR;
    }
    l->a = na;
    l->cap = cap;
    return ZT_OK;
}

static inline int list_push(zt *z, zt_list *l, uint32_t v)
{
    if (l->len == l->cap && list_reserve(z, l, l->len + 1)) return ZT_ERR;
    l->a[l->len++] = v;
    return ZT_OK;
}

/* dst = the sorted union of sorted dst and src (merged from the back, in
 * place); src is emptied. */
static int merge_into(zt *z, zt_list *dst, zt_list *src)
{
    size_t n = dst->len, k = src->len;
    if (!k) return ZT_OK;
    if (list_reserve(z, dst, n + k)) return ZT_ERR;
    uint32_t *d = dst->a, *s = src->a;
    size_t w = n + k;
    while (k) {
        if (n && d[n - 1] > s[k - 1]) d[--w] = d[--n];
        else d[--w] = s[--k];
    }
    dst->len += src->len;
    src->len = 0;
    return ZT_OK;
}

/*
 * Lists are kept sorted by node number and passes visit them in that order
 * (coarse levels first, and memory in order: several times faster than
 * SPIHT's append order on big meshes). New entries are generated in
 * increasing order during a pass (a later parent has later children), so
 * sortedness costs one merge per list and plane.
 */

/* Reconstruction magnitude (units of q) of a significant coefficient with
 * bits known to plane d. */
static inline double recon(uint64_t m, int d)
{
    uint64_t lo = (m >> d) << d;
    return (double)lo + 0.5 * (double)((1ull << d) - 1);
}

/* Node i's component c tested significant at plane t: its sign, then it
 * joins `found` (merged into the LSP at the end of the plane). */
static int become_significant(zt *z, uint32_t i, int c, int t, zt_list *found)
{
    int neg = z->enc && z->cq[3 * (size_t)i + c] < 0;
    int s = code(z, &z->mo->sign[c][lv_of(z, i)], neg);
    if (s < 0) return ZT_STOP;
    z->flags[i] |= (uint8_t)((1u << c) | ((unsigned)s << (3 + c)));
    z->splane[3 * (size_t)i + c] = (int8_t)t;
    z->shown[3 * (size_t)i + c] = (int8_t)t;
    if (!z->enc) z->mag[3 * (size_t)i + c] = 1ull << t;
    else {
        double x = z->cq[3 * (size_t)i + c], r = recon(srs_zt_symbol(x), t);
        x = x < 0 ? -x : x;
        z->dist += z->w[c] * ((x - r) * (x - r) - x * x);
    }
    return list_push(z, found, i);
}

/* A single coefficient's significance test; not significant -> *rest. */
static int test_single(zt *z, uint32_t i, int c, int t, srs_rc_model *m, zt_list *found, zt_list *rest)
{
    int bit = code(z, m, z->enc && (sym_of(z, i, c) >> t) != 0);
    if (bit < 0) return ZT_STOP;
    if (bit) return become_significant(z, i, c, t, found);
    return rest ? list_push(z, rest, i) : ZT_OK;
}

static int lip_pass(zt *z, int c, int t)
{
    zt_list *L = &z->lip[c];
    size_t w = 0;
    for (size_t r = 0; r < L->len; r++) {
        uint32_t i = L->a[r];
        uint32_t p = z->t->parent[i];
        int ps = p == UINT32_MAX ? 0 : 1 + is_sig(z, p, c);
        int rc = test_single(z, i, c, t, &z->mo->sig[c][lv_of(z, i)][ps][others_sig(z, i, c)],
                             &z->sig_lip[c], NULL);
        if (rc) return rc;
        if (!is_sig(z, i, c)) L->a[w++] = i;
    }
    L->len = w;
    return ZT_OK;
}

static inline int has_children(const zt *z, uint32_t i) { return z->t->level[i] < z->t->levels; }

/* D(i) significant: every child is tested now (significant -> found, else
 * the new LIP entries). */
static int split_children(zt *z, uint32_t i, int c, int t)
{
    int ps = is_sig(z, i, c);
    for (uint32_t k = z->t->first_child[i]; k < z->t->first_child[i + 1]; k++) {
        int rc = test_single(z, k, c, t, &z->mo->child[c][lv_of(z, k)][ps][others_sig(z, k, c)],
                             &z->sig_lis[c], &z->lip_new);
        if (rc) return rc;
    }
    return ZT_OK;
}

/* One LIS entry; kept entries go to lis_out, new type-A entries to queue. */
static int lis_entry(zt *z, uint32_t e, int c, int t)
{
    uint32_t i = e & ~LIS_TYPE_B;
    int lv = lv_of(z, i), self = is_sig(z, i, c), bit, rc;
    if (!(e & LIS_TYPE_B)) {
        int dl = z->enc ? z->dlog[3 * (size_t)i + c] : 0;
        bit = code(z, &z->mo->dset[c][lv][self][others_sig(z, i, c)], dl >= t);
        if (bit < 0) return ZT_STOP;
        if (!bit) return list_push(z, &z->lis_out, e);
        if ((rc = split_children(z, i, c, t))) return rc;
        if ((unsigned)z->t->level[i] + 1 >= z->t->levels) return ZT_OK; /* no grandchildren: done */
        e = i | LIS_TYPE_B;                                              /* now L(i), tested at once */
    }
    int ll = z->enc ? z->llog[3 * (size_t)i + c] : 0;
    bit = code(z, &z->mo->lset[c][lv][self], ll >= t);
    if (bit < 0) return ZT_STOP;
    if (!bit) return list_push(z, &z->lis_out, e);
    for (uint32_t k = z->t->first_child[i]; k < z->t->first_child[i + 1]; k++)
        if (has_children(z, k) && (rc = list_push(z, &z->queue, k))) return rc;
    return ZT_OK;
}

/* The LIS in node order, entries created during the pass included (they
 * come from the queue, itself in node order). */
static int lis_pass(zt *z, int c, int t)
{
    zt_list *A = &z->lis[c], *Q = &z->queue;
    size_t r = 0, qh = 0;
    z->lis_out.len = 0;
    Q->len = 0;
    while (r < A->len || qh < Q->len) {
        uint32_t e;
        if (qh < Q->len && (r >= A->len || (A->a[r] & ~LIS_TYPE_B) > Q->a[qh])) e = Q->a[qh++];
        else e = A->a[r++];
        int rc = lis_entry(z, e, c, t);
        if (rc) return rc;
    }
    zt_list tmp = *A;
    *A = z->lis_out;
    z->lis_out = tmp;
    return merge_into(z, &z->lip[c], &z->lip_new);
}

/* Encoder: the change of the squared error of the coefficients if the
 * refinements of LSP entries [from, to) were shown down to plane t. */
static double apply_delta(const zt *z, const zt_list *L, int c, size_t from, size_t to, int t)
{
    double delta = 0;
    for (size_t r = from; r < to; r++) {
        size_t ic = 3 * (size_t)L->a[r] + c;
        double x = z->cq[ic] < 0 ? -z->cq[ic] : z->cq[ic];
        uint64_t m = srs_zt_symbol(x);
        double before = x - recon(m, z->shown[ic]), after = x - recon(m, t);
        delta += after * after - before * before;
    }
    return delta;
}

/*
 * Refinement bits are shown in groups: after every SRS_ZT_APPLY_GROUP bits
 * (and at the end of the pass) one decision says whether showing the
 * pending ones -- those since the last group shown in this pass -- keeps
 * the squared error from growing. Showing them only at the end of the plane
 * left the whole refinement pass without any gain (a plateau in the RD
 * curve); groups make every few bits count while keeping the error
 * monotone. Pending bits left at the end of the pass wait for the
 * coefficient's next refinement.
 */
static int refine_pass(zt *z, int c, int t)
{
    zt_list *L = &z->lsp[c];
    size_t pend = 0;
    for (size_t r = 0; r < L->len; r++) {
        uint32_t i = L->a[r];
        size_t ic = 3 * (size_t)i + c;
        int first = z->splane[ic] == t + 1;
        int bit = code(z, &z->mo->ref[c][lv_of(z, i)][first], z->enc && ((sym_of(z, i, c) >> t) & 1));
        if (bit < 0) return ZT_STOP;
        if (!z->enc && bit) z->mag[ic] |= 1ull << t;
        if ((r + 1) % SRS_ZT_APPLY_GROUP && r + 1 < L->len) continue;
        double delta = z->enc ? apply_delta(z, L, c, pend, r + 1, t) : 0;
        bit = code(z, &z->mo->apply, z->enc && delta <= 0);
        if (bit < 0) return ZT_STOP;
        if (!bit) continue;
        z->dist += z->w[c] * delta;
        for (; pend <= r; pend++) z->shown[3 * (size_t)L->a[pend] + c] = (int8_t)t;
    }
    return ZT_OK;
}

/* After its last plane every bit of component c is shown, whatever the
 * last decisions said (so the full stream is exact). */
static void show_all(zt *z, int c)
{
    zt_list *L = &z->lsp[c];
    if (z->enc) z->dist += z->w[c] * apply_delta(z, L, c, 0, L->len, 0);
    for (size_t r = 0; r < L->len; r++) z->shown[3 * (size_t)L->a[r] + c] = 0;
}

/*
 * The plane component c codes at step s (CODER.md §4). The tangential
 * components lag the normal one: quality is the distance between surfaces,
 * which a tangential error moves only to second order, so a normal bit
 * lowers it far more than a tangential bit of the same plane. Coding every
 * component plane by plane spent half to two thirds of each plane on bits the
 * distance hardly sees, in long bursts (flat stretches of the RD curve).
 */
static inline int plane_of(const zt *z, int s, int c) { return c == 2 ? s : s + z->lag; }

static inline int active(const zt *z, int t) { return t >= 0 && t < z->planes; }

static int run_step(zt *z, int s)
{
    int rc;
    for (int c = 0; c < 3; c++) {
        int t = plane_of(z, s, c);
        if (!active(z, t)) continue;
        if ((rc = lip_pass(z, c, t))) return rc;
        if ((rc = lis_pass(z, c, t))) return rc;
    }
    for (int c = 0; c < 3; c++) {
        int t = plane_of(z, s, c);
        if (!active(z, t)) continue;
        if ((rc = refine_pass(z, c, t))) return rc;
        if (t == 0) show_all(z, c);
    }
    for (int c = 0; c < 3; c++)
        if (merge_into(z, &z->sig_lip[c], &z->sig_lis[c]) || merge_into(z, &z->lsp[c], &z->sig_lip[c]))
            return ZT_ERR;
    return ZT_OK;
}

static void zt_free(zt *z)
{
    for (int c = 0; c < 3; c++) {
        srs_free(z->ctx, z->lip[c].a);
        srs_free(z->ctx, z->lis[c].a);
        srs_free(z->ctx, z->lsp[c].a);
        srs_free(z->ctx, z->sig_lip[c].a);
        srs_free(z->ctx, z->sig_lis[c].a);
    }
    srs_free(z->ctx, z->lis_out.a);
    srs_free(z->ctx, z->queue.a);
    srs_free(z->ctx, z->lip_new.a);
    srs_free(z->ctx, z->dlog);
    srs_free(z->ctx, z->llog);
    srs_free(z->ctx, z->mag);
    srs_free(z->ctx, z->flags);
    srs_free(z->ctx, z->splane);
    srs_free(z->ctx, z->shown);
    srs_free(z->ctx, z->mo);
}

static int zt_init(zt *z, srs_ctx *ctx, const srs_zt_tree *t, unsigned planes, unsigned lag, int enc,
                   const srs_zt_prior *prior)
{
    memset(z, 0, sizeof *z);
    z->ctx = ctx;
    z->t = t;
    z->enc = enc;
    z->planes = (int)planes;
    z->lag = (int)lag;
    if (planes > SRS_ZT_MAX_PLANES)
        return srs_fail(ctx, SRS_E_ARG, "zerotree: %u bit planes (at most %d)", planes, SRS_ZT_MAX_PLANES);
    if (lag > SRS_ZT_MAX_LAG)
        return srs_fail(ctx, SRS_E_ARG, "zerotree: a tangential lag of %u planes (at most %d)", lag, SRS_ZT_MAX_LAG);
    size_t n = t->count ? t->count : 1;
    z->flags = srs_calloc(ctx, n, 1);
    z->splane = srs_malloc(ctx, 3 * n);
    z->shown = srs_malloc(ctx, 3 * n);
    z->mo = srs_malloc(ctx, sizeof *z->mo);
    if (enc) {
        z->dlog = srs_malloc(ctx, 3 * n);
        z->llog = srs_malloc(ctx, 3 * n);
    } else {
        z->mag = srs_calloc(ctx, 3 * n, sizeof *z->mag);
    }
    if (!z->flags || !z->splane || !z->shown || !z->mo || (enc ? !z->dlog || !z->llog : !z->mag))
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the coder state of %u nodes", t->count);
    memset(z->splane, -1, 3 * n);
    srs_rc_model *mo = &z->mo->sig[0][0][0][0];
    srs_rc_models_init(mo, SRS_ZT_MODELS);
    for (size_t i = 0; prior && i < SRS_ZT_MODELS; i++)
        if (prior->has[i]) {
            mo[i].p = (uint16_t)(256u * prior->v[i] + 128u);
            mo[i].n = SRS_ZT_PRIOR_WEIGHT;
        }
    for (int c = 0; c < 3; c++)
        for (uint32_t i = 0; i < t->roots; i++) {
            if (list_push(z, &z->lip[c], i)) return SRS_E_NOMEM;
            if (has_children(z, i) && list_push(z, &z->lis[c], i)) return SRS_E_NOMEM;
        }
    return SRS_OK;
}

/* Top bit of every node's descendants and grand-descendants, children
 * before parents (children have larger numbers). */
static void set_logs(zt *z)
{
    const srs_zt_tree *t = z->t;
    for (uint32_t i = t->count; i-- > 0;)
        for (int c = 0; c < 3; c++) {
            int dl = -1, ll = -1;
            for (uint32_t k = t->first_child[i]; k < t->first_child[i + 1]; k++) {
                int dk = z->dlog[3 * (size_t)k + c], sk = ilog2_or_neg(sym_of(z, k, c));
                if (dk > ll) ll = dk;
                if (dk > dl) dl = dk;
                if (sk > dl) dl = sk;
            }
            z->dlog[3 * (size_t)i + c] = (int8_t)dl;
            z->llog[3 * (size_t)i + c] = (int8_t)ll;
        }
}

static int run(zt *z, unsigned planes, srs_zt_stats *st)
{
    int rc = ZT_OK;
    if (!planes) z->lag = 0;
    for (int s = (int)planes - 1; s >= -z->lag; s--, z->steps_done++)
        if ((rc = run_step(z, s))) break;
    if (z->trace_err) return z->trace_err;
    if (st) {
        st->planes_done = planes_done_of(z); /* planes every component has finished */
        st->complete = rc == ZT_OK;
        for (int c = 0; c < 3; c++)
            st->significant += z->lsp[c].len + z->sig_lip[c].len + z->sig_lis[c].len;
        st->decisions = z->enc ? z->e->decisions : z->d->decisions;
    }
    return rc == ZT_ERR ? srs_ctx_error(z->ctx) : SRS_OK;
}

int srs_zt_encode_with(srs_ctx *ctx, const srs_zt_tree *t, const double *cq, unsigned planes, unsigned lag,
                       const srs_zt_prior *prior, srs_zt_record *rec, srs_rc_enc *rc, srs_zt_trace *trace,
                       srs_zt_stats *st)
{
    zt z;
    if (st) memset(st, 0, sizeof *st);
    if (rec) {
        memset(rec->bits, 0, sizeof rec->bits);
        memset(rec->n, 0, sizeof rec->n);
    }
    int err = zt_init(&z, ctx, t, planes, lag, 1, prior);
    if (!err) {
        z.e = rc;
        z.rec = rec;
        z.cq = cq;
        z.trace = trace;
        if (trace) trace->len = 0;
        z.w[0] = z.w[1] = ldexp(1.0, -2 * (int)lag);
        z.w[2] = 1;
        for (size_t ic = 0; ic < 3 * (size_t)t->count; ic++) z.dist += z.w[ic % 3] * cq[ic] * cq[ic];
        set_logs(&z);
        err = run(&z, planes, st);
        if (!err && trace) { /* the last point: everything coded (after srs_rc_enc_finish) */
            if (trace_point(&z)) err = z.trace_err;
        }
    }
    zt_free(&z);
    return err;
}

int srs_zt_encode(srs_ctx *ctx, const srs_zt_tree *t, const double *cq, unsigned planes, unsigned lag,
                  srs_rc_enc *rc, srs_zt_trace *trace, srs_zt_stats *st)
{
    return srs_zt_encode_with(ctx, t, cq, planes, lag, NULL, NULL, rc, trace, st);
}

int srs_zt_decode(srs_ctx *ctx, const srs_zt_tree *t, unsigned planes, unsigned lag, srs_rc_dec *rc,
                  double *out, srs_zt_stats *st)
{
    return srs_zt_decode_with(ctx, t, planes, lag, NULL, rc, out, st);
}

int srs_zt_decode_with(srs_ctx *ctx, const srs_zt_tree *t, unsigned planes, unsigned lag,
                       const srs_zt_prior *prior, srs_rc_dec *rc, double *out, srs_zt_stats *st)
{
    zt z;
    if (st) memset(st, 0, sizeof *st);
    int err = zt_init(&z, ctx, t, planes, lag, 0, prior);
    if (!err) {
        z.d = rc;
        err = run(&z, planes, st);
    }
    if (!err) {
        for (size_t ic = 0; ic < 3 * (size_t)t->count; ic++) {
            int c = (int)(ic % 3);
            uint8_t f = z.flags[ic / 3];
            if (!((f >> c) & 1)) { out[ic] = 0; continue; }
            double v = recon(z.mag[ic], z.shown[ic]);
            out[ic] = (f >> (3 + c)) & 1 ? -v : v;
        }
    }
    zt_free(&z);
    return err;
}
