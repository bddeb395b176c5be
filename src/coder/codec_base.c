/*
 * codec_base.c -- the .srz base section (docs/spec/CODER.md §8): the level params,
 * the connectivity and the positions of M^0, coded with the adaptive binary
 * range coder of rangecoder.h. Encoder and decoder share every function
 * (a `bio` codes in either direction), so they cannot disagree.
 */
#include "coder/codec.h"
#include "pass/lift.h"
#include "fit/optimize.h"
#include "coder/rangecoder.h"

#include <math.h>
#include <string.h>

/* ---- bits in either direction ------------------------------------------------ */

typedef struct {
    int enc;
    srs_rc_enc *e;
    srs_rc_dec *d;
    int bad; /* decoder: the section ended (or held an impossible value) */
} bio;

static int bio_bit(bio *b, srs_rc_model *m, int bit)
{
    if (b->enc) {
        srs_rc_encode(b->e, m, bit);
        return bit;
    }
    int r = srs_rc_decode(b->d, m);
    if (r < 0) b->bad = 1;
    return r > 0;
}

/* n equiprobable bits of v, most significant first (1 bit each). */
static uint64_t bio_raw(bio *b, uint64_t v, unsigned n)
{
    uint64_t r = 0;
    for (unsigned i = n; i-- > 0;) {
        srs_rc_model m;
        srs_rc_model_init(&m);
        r |= (uint64_t)bio_bit(b, &m, (int)((v >> i) & 1)) << i;
    }
    return r;
}

static double bio_f64(bio *b, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    u = bio_raw(b, u, 64);
    memcpy(&x, &u, 8);
    return x;
}

/* Exp-Golomb with an adaptive unary prefix: n = bit length of v + 1, minus
 * one, in unary (models u[min(i, EG - 1)]), then the n bits below the
 * leading one, equiprobable. v < 2^63. */
enum { EG = 24 };
static uint64_t bio_uint(bio *b, srs_rc_model u[EG], uint64_t v)
{
    unsigned n = 0;
    if (b->enc) {
        n = 63u - (unsigned)__builtin_clzll(v + 1);
        for (unsigned i = 0; i <= n; i++) bio_bit(b, &u[i < EG ? i : EG - 1], i < n);
    } else {
        while (bio_bit(b, &u[n < EG ? n : EG - 1], 1) && !b->bad)
            if (++n > 62) { b->bad = 1; return 0; }
    }
    return ((1ull << n) | bio_raw(b, v + 1, n)) - 1;
}

static uint64_t zz64(int64_t k) { return k < 0 ? 2 * (uint64_t)(-(k + 1)) + 1 : 2 * (uint64_t)k; }
static int64_t unzz64(uint64_t z) { return z & 1 ? -(int64_t)(z >> 1) - 1 : (int64_t)(z >> 1); }

static int64_t bio_int(bio *b, srs_rc_model u[EG], int64_t k) { return unzz64(bio_uint(b, u, zz64(k))); }

static unsigned bits_for(uint64_t n) /* bits to write any value < n */
{
    return n > 1 ? 64u - (unsigned)__builtin_clzll(n - 1) : 0u;
}

/* ---- level params -------------------------------------------------------------- */

/*
 * A lift.h params array of the optimized scheme is "compact" when its
 * weights b, c of alpha_n and alpha_t are classical + k 2^-GRID exactly, and
 * each a is (1 - 2b - 4c) / 2 as the fit makes it: then four small integers
 * k (and gamma: a flag for 3/4, else a float64) replace eight float64. The
 * classical scheme is a single flag. Anything else goes raw.
 */
#define K_MAX ((int64_t)1 << 40)

static int weight_k(double w, double cl, int64_t *k)
{
    double x = ldexp(w - cl, SRS_OPTIMIZE_GRID);
    if (!(fabs(x) < (double)K_MAX) || x != nearbyint(x)) return 0;
    *k = (int64_t)x;
    return cl + ldexp((double)*k, -SRS_OPTIMIZE_GRID) == w;
}

static double weight_of(int64_t k, double cl) { return cl + ldexp((double)k, -SRS_OPTIMIZE_GRID); }
static double weight_a(double b, double c) { return (1.0 - 2.0 * b - 4.0 * c) / 2.0; }

/* kind 1: classical, 2: optimized with k[4] (and *g_default), 0: raw */
static int params_kind(srs_ctx *ctx, unsigned l, const double *p, unsigned n, int64_t k[4], int *g_default)
{
    srs_lift_params lp;
    if (n != SRS_LIFT_NPARAMS) return 0;
    if (srs_lift_params_unpack(ctx, l, p, n, &lp)) { /* not lift params: coded raw, no error */
        srs_clear_error(ctx);
        return 0;
    }
    if (lp.scheme == SRS_SCHEME_CLASSICAL) return 1;
    const srs_bfly_weights cl = SRS_BFLY_CLASSICAL;
    const srs_bfly_weights *w[2] = {&lp.alpha_n, &lp.alpha_t};
    for (int i = 0; i < 2; i++)
        if (!weight_k(w[i]->b, cl.b, &k[2 * i]) || !weight_k(w[i]->c, cl.c, &k[2 * i + 1]) ||
            w[i]->a != weight_a(w[i]->b, w[i]->c))
            return 0;
    *g_default = lp.gamma == 0.75;
    return 2;
}

typedef struct {
    srs_rc_model count[EG], kind[2], gflag, k[EG];
} param_models;

static void code_params(bio *b, srs_ctx *ctx, param_models *pm, unsigned l, unsigned *n, double *p)
{
    *n = (unsigned)bio_uint(b, pm->count, *n);
    if (*n > SRS_LEVEL_PARAMS_MAX) { b->bad = 1; return; }
    int64_t k[4] = {0, 0, 0, 0};
    int gdef = 0, kind = b->enc ? params_kind(ctx, l, p, *n, k, &gdef) : 0;
    if (*n == SRS_LIFT_NPARAMS) {
        if (bio_bit(b, &pm->kind[0], kind != 0)) kind = 1 + bio_bit(b, &pm->kind[1], kind == 2);
        else kind = 0;
    }
    if (kind == 0) {
        for (unsigned i = 0; i < *n; i++) p[i] = bio_f64(b, p[i]);
        return;
    }
    srs_lift_params lp = srs_lift_classical();
    if (kind == 2) {
        const srs_bfly_weights cl = SRS_BFLY_CLASSICAL;
        for (int i = 0; i < 4; i++) k[i] = bio_int(b, pm->k, k[i]);
        for (int i = 0; i < 4; i++)
            if (k[i] <= -K_MAX || k[i] >= K_MAX) { b->bad = 1; return; }
        srs_bfly_weights *w[2] = {&lp.alpha_n, &lp.alpha_t};
        for (int i = 0; i < 2; i++) {
            w[i]->b = weight_of(k[2 * i], cl.b);
            w[i]->c = weight_of(k[2 * i + 1], cl.c);
            w[i]->a = weight_a(w[i]->b, w[i]->c);
        }
        lp.scheme = SRS_SCHEME_OPTIMIZED;
        if (!bio_bit(b, &pm->gflag, gdef)) lp.gamma = bio_f64(b, b->enc ? p[7] : 0);
    }
    if (!b->enc) srs_lift_params_pack(&lp, p);
}

/* ---- connectivity -------------------------------------------------------------- */

/*
 * Faces in file order, corners in order. Each corner is either one of a
 * short candidate list built from the edges of the faces already coded, or
 * a raw index: x (first corner) raw; y among x's neighbours; z among the
 * common neighbours of x and y, then the other neighbours of x, then of y.
 * Lists: most recently linked neighbour first, at most NCAND entries, so a
 * corner costs O(NCAND) whatever the valences.
 */
enum { NCAND = 16, NCAND_BITS = 4 };

typedef struct {
    uint32_t nv;
    int32_t *head;    /* nv: first neighbour entry, -1 none */
    uint32_t *nb;     /* entry: the neighbour */
    int32_t *next;    /* entry: the next entry of the same vertex */
    uint32_t used, cap;
    uint64_t *set;    /* undirected edges (lo << 32 | hi) + 1, open addressing; 0 empty */
    uint64_t mask;
    srs_rc_model in[3][2], idx[3][1u << NCAND_BITS];
} conn;

static uint64_t edge_key(uint32_t a, uint32_t b)
{
    return a < b ? ((uint64_t)a << 32 | b) + 1 : ((uint64_t)b << 32 | a) + 1;
}

static uint64_t *edge_slot(const conn *c, uint64_t key)
{
    uint64_t h = key * 0x9E3779B97F4A7C15ull;
    for (uint64_t i = h >> 20;; i++) {
        uint64_t *s = &c->set[i & c->mask];
        if (*s == 0 || *s == key) return s;
    }
}

static int has_edge(const conn *c, uint32_t a, uint32_t b) { return *edge_slot(c, edge_key(a, b)) != 0; }

static void link(conn *c, uint32_t a, uint32_t b)
{
    uint64_t *s = edge_slot(c, edge_key(a, b));
    if (*s || a == b || c->used + 2 > c->cap) return;
    *s = edge_key(a, b);
    c->nb[c->used] = b, c->next[c->used] = c->head[a], c->head[a] = (int32_t)c->used++;
    c->nb[c->used] = a, c->next[c->used] = c->head[b], c->head[b] = (int32_t)c->used++;
}

static int conn_init(srs_ctx *ctx, conn *c, uint32_t nv, uint32_t nf)
{
    memset(c, 0, sizeof *c);
    c->nv = nv;
    c->cap = 6 * nf;
    uint64_t slots = 1;
    while (slots < 2 * (uint64_t)3 * nf + 2) slots <<= 1;
    c->mask = slots - 1;
    c->head = srs_malloc(ctx, (size_t)nv * sizeof *c->head);
    c->nb = srs_malloc(ctx, (size_t)c->cap * sizeof *c->nb);
    c->next = srs_malloc(ctx, (size_t)c->cap * sizeof *c->next);
    c->set = srs_calloc(ctx, (size_t)slots, sizeof *c->set);
    if (!c->head || !c->nb || !c->next || !c->set) return srs_fail(ctx, SRS_E_NOMEM, "out of memory coding the base connectivity");
    memset(c->head, 0xff, (size_t)nv * sizeof *c->head);
    srs_rc_models_init(&c->in[0][0], sizeof c->in / sizeof(srs_rc_model));
    srs_rc_models_init(&c->idx[0][0], sizeof c->idx / sizeof(srs_rc_model));
    return SRS_OK;
}

static void conn_free(srs_ctx *ctx, conn *c)
{
    srs_free(ctx, c->head);
    srs_free(ctx, c->nb);
    srs_free(ctx, c->next);
    srs_free(ctx, c->set);
}

static unsigned add_cand(uint32_t *cand, unsigned n, uint32_t v)
{
    for (unsigned i = 0; i < n; i++)
        if (cand[i] == v) return n;
    cand[n] = v;
    return n + 1;
}

/* Candidates for a corner: the first NCAND neighbours of a (and of b if
 * b != a), common ones first; never a or b themselves. */
static unsigned candidates(const conn *c, uint32_t a, uint32_t b, uint32_t *cand)
{
    unsigned n = 0, k = 0;
    if (a != b)
        for (int32_t e = c->head[a]; e >= 0 && k < NCAND; e = c->next[e], k++)
            if (c->nb[e] != b && has_edge(c, c->nb[e], b)) n = add_cand(cand, n, c->nb[e]);
    for (int pass = 0; pass < (a != b ? 2 : 1); pass++) {
        k = 0;
        for (int32_t e = c->head[pass ? b : a]; e >= 0 && k < NCAND && n < NCAND; e = c->next[e], k++)
            if (c->nb[e] != a && c->nb[e] != b) n = add_cand(cand, n, c->nb[e]);
    }
    return n;
}

static uint32_t code_corner(bio *b, conn *c, int role, const uint32_t *cand, unsigned n, uint32_t v)
{
    unsigned at = 0;
    if (b->enc)
        while (at < n && cand[at] != v) at++;
    if (n && bio_bit(b, &c->in[role][n > 1], at < n)) {
        unsigned bits = bits_for(n), node = 1;
        uint32_t i = 0;
        for (unsigned q = bits; q-- > 0;) {
            int bit = bio_bit(b, &c->idx[role][node], (int)((at >> q) & 1));
            i |= (uint32_t)bit << q;
            node = 2 * node + (unsigned)bit;
            if (node >= (1u << NCAND_BITS)) node = (1u << NCAND_BITS) - 1;
        }
        if (i >= n) { b->bad = 1; return 0; }
        return cand[i];
    }
    uint32_t r = (uint32_t)bio_raw(b, v, bits_for(c->nv));
    if (r >= c->nv) { b->bad = 1; return 0; }
    return r;
}

static int code_faces(srs_ctx *ctx, bio *b, uint32_t nv, uint32_t nf, uint32_t *fv)
{
    conn c;
    int rc = conn_init(ctx, &c, nv, nf);
    uint32_t cand[NCAND];
    for (uint32_t f = 0; !rc && f < nf && !b->bad; f++) {
        uint32_t *t = fv + 3 * (size_t)f;
        t[0] = code_corner(b, &c, 0, cand, 0, t[0]);
        t[1] = code_corner(b, &c, 1, cand, candidates(&c, t[0], t[0], cand), t[1]);
        t[2] = code_corner(b, &c, 2, cand, candidates(&c, t[0], t[1], cand), t[2]);
        link(&c, t[0], t[1]);
        link(&c, t[1], t[2]);
        link(&c, t[2], t[0]);
    }
    conn_free(ctx, &c);
    return rc;
}

/* ---- positions ----------------------------------------------------------------- */

/* floor(s / n + 1/2) for n > 0 */
static int64_t round_div(int64_t s, int64_t n)
{
    int64_t num = 2 * s + n, den = 2 * n, q = num / den;
    return q - (num % den < 0);
}

/*
 * Prediction of vertex v from the grid positions K of vertices 0..v-1: the
 * mean of the parallelograms a + b - c over the faces (v, a, b) with a, b
 * before v whose neighbour across (a, b) has its third vertex c before v;
 * else the mean of the neighbours before v; else vertex v - 1; else the
 * middle of the grid.
 */
static void predict(const srs_basemesh *m, const int64_t *K, uint32_t v, int64_t mid, int64_t out[3])
{
    int64_t sp[3] = {0, 0, 0}, sn[3] = {0, 0, 0}, np = 0, nn = 0;
    uint32_t h0 = m->v_he[v], h = h0, guard = 0;
    do {
        uint32_t a = m->fv[srs_he_next(h)], bq = m->fv[srs_he_prev(h)];
        if (a < v)
            for (int k = 0; k < 3; k++) sn[k] += K[3 * (size_t)a + k];
        nn += a < v;
        if (a < v && bq < v) {
            uint32_t o = m->he_opp[srs_he_next(h)];
            uint32_t cq = o == SRS_NONE ? v : m->fv[srs_he_prev(o)];
            if (cq < v) {
                for (int k = 0; k < 3; k++)
                    sp[k] += K[3 * (size_t)a + k] + K[3 * (size_t)bq + k] - K[3 * (size_t)cq + k];
                np++;
            }
        }
        uint32_t p = srs_he_prev(h);
        if (m->he_opp[p] == SRS_NONE) { /* the last face of a boundary fan: its far edge too */
            if (bq < v)
                for (int k = 0; k < 3; k++) sn[k] += K[3 * (size_t)bq + k];
            nn += bq < v;
            break;
        }
        h = m->he_opp[p];
    } while (h != h0 && ++guard < 3 * m->nf);
    for (int k = 0; k < 3; k++)
        out[k] = np ? round_div(sp[k], np) : nn ? round_div(sn[k], nn) : v ? K[3 * (size_t)(v - 1) + k] : mid;
}

typedef struct {
    srs_rc_model bits[EG], res[3][EG];
} pos_models;

/* Lower corner and largest extent of the base positions. */
static double extent_of(const srs_basemesh *m, double lo[3])
{
    double ext = 0;
    for (int k = 0; k < 3; k++) {
        double l = INFINITY, h = -INFINITY;
        for (uint32_t v = 0; v < m->nv; v++) {
            l = fmin(l, m->pos[3 * (size_t)v + k]);
            h = fmax(h, m->pos[3 * (size_t)v + k]);
        }
        lo[k] = l;
        ext = fmax(ext, h - l);
    }
    return ext;
}

/* The grid: lo + k step, k in [0, 2^B] per axis, step = largest extent / 2^B. */
static void grid_of(const srs_basemesh *m, unsigned B, double lo[3], double *step)
{
    double ext = extent_of(m, lo);
    *step = ext > 0 ? ldexp(ext, -(int)B) : 1.0;
}

/*
 * The automatic grid: the inverse transform halves M^{j-1} at each level
 * (lift.h), so a base position error e moves M^N by about e / 2^N; the
 * smallest B whose step, so mapped, is at most q / 16 keeps the base error
 * an order of magnitude below the coefficients' at the full stream.
 */
static unsigned auto_bits(const srs_basemesh *m, unsigned levels, double q)
{
    double lo[3], ext = extent_of(m, lo);
    unsigned B = 1;
    while (B < SRS_CODEC_BASE_BITS_MAX && ldexp(ext, -(int)(B + levels)) > q / 16) B++;
    return B;
}

/* m has its connectivity; the encoder's m->pos is read, the decoder's
 * (allocated by the caller) written. */
static int code_positions(srs_ctx *ctx, bio *b, srs_basemesh *m, unsigned *B)
{
    pos_models pm;
    srs_rc_models_init(&pm.bits[0], sizeof pm / sizeof(srs_rc_model));
    *B = (unsigned)bio_uint(b, pm.bits, *B);
    size_t nc = 3 * (size_t)m->nv;
    if (*B == 0) { /* exact */
        for (size_t i = 0; i < nc && !b->bad; i++) m->pos[i] = bio_f64(b, m->pos[i]);
        return SRS_OK;
    }
    if (*B > SRS_CODEC_BASE_BITS_MAX) { b->bad = 1; return SRS_OK; }
    double lo[3] = {0, 0, 0}, step = 0;
    if (b->enc) grid_of(m, *B, lo, &step);
    for (int k = 0; k < 3; k++) lo[k] = bio_f64(b, lo[k]);
    step = bio_f64(b, step);
    if (!isfinite(lo[0]) || !isfinite(lo[1]) || !isfinite(lo[2]) || !(step > 0) || !isfinite(step)) {
        b->bad = 1;
        return SRS_OK;
    }
    int64_t *K = srs_malloc(ctx, nc * sizeof *K), top = (int64_t)1 << *B;
    if (!K) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the base positions");
    for (uint32_t v = 0; v < m->nv && !b->bad; v++) {
        int64_t pr[3];
        predict(m, K, v, top / 2, pr);
        for (int k = 0; k < 3; k++) {
            size_t i = 3 * (size_t)v + k;
            int64_t q = 0;
            if (b->enc) {
                double x = nearbyint((m->pos[i] - lo[k]) / step);
                q = x < 0 ? 0 : x > (double)top ? top : (int64_t)x;
            }
            q = pr[k] + bio_int(b, pm.res[k], q - pr[k]);
            if (q < 0 || q > top) { b->bad = 1; break; }
            K[i] = q;
            if (!b->enc) m->pos[i] = lo[k] + (double)q * step;
        }
    }
    srs_free(ctx, K);
    return SRS_OK;
}

/* ---- the section --------------------------------------------------------------- */

int srs_srz_base_encode(srs_ctx *ctx, const srs_coefset *cs, unsigned *bits, double q, uint8_t **out,
                        size_t *len)
{
    unsigned base_bits = *bits == SRS_CODEC_BASE_AUTO ? auto_bits(&cs->base, cs->levels, q) : *bits;
    *bits = base_bits;
    if (base_bits > SRS_CODEC_BASE_BITS_MAX)
        return srs_fail(ctx, SRS_E_ARG, "base position bits %u (0..%d)", base_bits, SRS_CODEC_BASE_BITS_MAX);
    srs_rc_enc e;
    srs_rc_enc_init(&e, ctx, SIZE_MAX);
    bio b = {1, &e, NULL, 0};
    param_models pm;
    srs_rc_models_init(&pm.count[0], sizeof pm / sizeof(srs_rc_model));
    for (unsigned l = 0; l <= cs->levels; l++) {
        unsigned n = cs->nparams[l];
        double p[SRS_LEVEL_PARAMS_MAX];
        memcpy(p, cs->params[l], sizeof p);
        code_params(&b, ctx, &pm, l, &n, p);
    }
    srs_basemesh *m = (srs_basemesh *)&cs->base; /* only read when encoding */
    uint32_t *fv = srs_malloc(ctx, 3 * (size_t)m->nf * sizeof *fv);
    int rc = fv ? SRS_OK : srs_fail(ctx, SRS_E_NOMEM, "out of memory coding the base mesh");
    if (!rc) {
        memcpy(fv, m->fv, 3 * (size_t)m->nf * sizeof *fv);
        rc = code_faces(ctx, &b, m->nv, m->nf, fv);
    }
    srs_free(ctx, fv);
    if (!rc) rc = code_positions(ctx, &b, m, &base_bits);
    if (!rc) rc = srs_rc_enc_finish(&e);
    if (rc) {
        srs_rc_enc_free(&e);
        return rc;
    }
    *out = e.buf;
    *len = e.len;
    return SRS_OK;
}

int srs_srz_base_decode(srs_ctx *ctx, const uint8_t *p, size_t len, uint32_t nv, uint32_t nf,
                        srs_coefset *cs, srs_basemesh *out)
{
    memset(out, 0, sizeof *out);
    srs_rc_dec d;
    srs_rc_dec_init(&d, p, len);
    bio b = {0, NULL, &d, 0};
    param_models pm;
    srs_rc_models_init(&pm.count[0], sizeof pm / sizeof(srs_rc_model));
    for (unsigned l = 0; l <= cs->levels && !b.bad; l++)
        code_params(&b, ctx, &pm, l, &cs->nparams[l], cs->params[l]);
    uint32_t *fv = srs_malloc(ctx, 3 * (size_t)nf * sizeof *fv);
    double *pos = srs_malloc(ctx, 3 * (size_t)nv * sizeof *pos);
    int rc = fv && pos ? SRS_OK : srs_fail(ctx, SRS_E_NOMEM, "out of memory for the base mesh");
    if (!rc && !b.bad) rc = code_faces(ctx, &b, nv, nf, fv);
    if (!rc && b.bad) rc = srs_fail(ctx, SRS_E_FORMAT, ".srz base section: invalid level params or connectivity");
    if (!rc) rc = srs_basemesh_build(ctx, nv, nf, fv, NULL, out);
    srs_free(ctx, fv);
    if (!rc) {
        unsigned B = 0;
        out->pos = pos;
        pos = NULL;
        rc = code_positions(ctx, &b, out, &B);
        for (size_t i = 0; !rc && !b.bad && i < 3 * (size_t)nv; i++)
            if (!isfinite(out->pos[i])) b.bad = 1;
        if (!rc && b.bad) rc = srs_fail(ctx, SRS_E_FORMAT, ".srz base section: invalid base positions");
        if (rc) srs_basemesh_free(ctx, out);
    }
    srs_free(ctx, pos);
    return rc;
}
