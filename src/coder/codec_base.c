/*
 * codec_base.c -- the .srz base section (docs/spec/BASECODE.md): the level
 * params, the connectivity, order and positions of M^0, coded with the
 * adaptive binary range coder of rangecoder.h. Encoder and decoder share
 * every function (a srs_bio codes in either direction), so they cannot
 * disagree.
 */
#include "coder/codec.h"
#include "pass/lift.h"
#include "fit/optimize.h"
#include "coder/basecode.h"

#include <float.h>
#include <math.h>
#include <string.h>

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
    srs_rc_model count[SRS_BIO_EG], kind[2], gflag, k[SRS_BIO_EG];
} param_models;

static void code_params(srs_bio *b, srs_ctx *ctx, param_models *pm, unsigned l, unsigned *n, double *p)
{
    *n = (unsigned)srs_bio_uint(b, pm->count, *n);
    if (*n > SRS_LEVEL_PARAMS_MAX) { b->bad = 1; return; }
    int64_t k[4] = {0, 0, 0, 0};
    int gdef = 0, kind = b->enc ? params_kind(ctx, l, p, *n, k, &gdef) : 0;
    if (*n == SRS_LIFT_NPARAMS) {
        if (srs_bio_bit(b, &pm->kind[0], kind != 0)) kind = 1 + srs_bio_bit(b, &pm->kind[1], kind == 2);
        else kind = 0;
    }
    if (kind == 0) {
        for (unsigned i = 0; i < *n; i++) p[i] = srs_bio_f64(b, p[i]);
        return;
    }
    srs_lift_params lp = srs_lift_classical();
    if (kind == 2) {
        const srs_bfly_weights cl = SRS_BFLY_CLASSICAL;
        for (int i = 0; i < 4; i++) k[i] = srs_bio_int(b, pm->k, k[i]);
        for (int i = 0; i < 4; i++)
            if (k[i] <= -K_MAX || k[i] >= K_MAX) { b->bad = 1; return; }
        srs_bfly_weights *w[2] = {&lp.alpha_n, &lp.alpha_t};
        for (int i = 0; i < 2; i++) {
            w[i]->b = weight_of(k[2 * i], cl.b);
            w[i]->c = weight_of(k[2 * i + 1], cl.c);
            w[i]->a = weight_a(w[i]->b, w[i]->c);
        }
        lp.scheme = SRS_SCHEME_OPTIMIZED;
        if (!srs_bio_bit(b, &pm->gflag, gdef)) lp.gamma = srs_bio_f64(b, b->enc ? p[7] : 0);
    }
    if (!b->enc) srs_lift_params_pack(&lp, p);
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
    srs_rc_model bits[SRS_BIO_EG], res[3][SRS_BIO_EG], compact, lo[SRS_BIO_EG];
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

#define LO_MAX ((int64_t)1 << 29) /* |L| below it: L step is exact in binary64 */

/*
 * The compact grid (BASECODE.md §4): step = the largest extent / 2^B
 * rounded up to a float32, lo = L step with L = floor(lower corner / step),
 * k in [0, 2^B + 1] (lo lies up to a step below the corner). Four bytes and
 * three small integers instead of 32 bytes. 0 when the step is not a
 * normal float32 or L too large (a mesh far from the origin for its size):
 * then the float64 grid.
 */
static int grid_compact(const srs_basemesh *m, unsigned B, int64_t L[3], double *step)
{
    double lo[3], st;
    grid_of(m, B, lo, &st);
    float f = (float)st;
    if (!((double)f >= st)) f = nextafterf(f, INFINITY);
    if (!(f >= FLT_MIN) || !isfinite(f)) return 0;
    *step = f;
    for (int k = 0; k < 3; k++) {
        double x = floor(lo[k] / *step);
        if (!(fabs(x) < (double)LO_MAX)) return 0;
        L[k] = (int64_t)x;
    }
    return 1;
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
static int code_positions(srs_ctx *ctx, srs_bio *b, srs_basemesh *m, unsigned *B)
{
    pos_models pm;
    srs_rc_models_init(&pm.bits[0], sizeof pm / sizeof(srs_rc_model));
    *B = (unsigned)srs_bio_uint(b, pm.bits, *B);
    size_t nc = 3 * (size_t)m->nv;
    if (*B == 0) { /* exact */
        for (size_t i = 0; i < nc && !b->bad; i++) m->pos[i] = srs_bio_f64(b, m->pos[i]);
        return SRS_OK;
    }
    if (*B > SRS_CODEC_BASE_BITS_MAX) { b->bad = 1; return SRS_OK; }
    double lo[3] = {0, 0, 0}, step = 0;
    int64_t L[3] = {0, 0, 0}, top = (int64_t)1 << *B;
    int compact = b->enc ? grid_compact(m, *B, L, &step) : 0;
    if (srs_bio_bit(b, &pm.compact, compact)) {
        float f = (float)step;
        uint32_t u;
        memcpy(&u, &f, sizeof u);
        u = (uint32_t)srs_bio_raw(b, u, 32);
        memcpy(&f, &u, sizeof f);
        step = f;
        for (int k = 0; k < 3; k++) {
            L[k] = srs_bio_int(b, pm.lo, L[k]);
            if (L[k] <= -LO_MAX || L[k] >= LO_MAX) b->bad = 1;
            lo[k] = (double)L[k] * step;
        }
        top++;
    } else {
        if (b->enc) grid_of(m, *B, lo, &step);
        for (int k = 0; k < 3; k++) lo[k] = srs_bio_f64(b, lo[k]);
        step = srs_bio_f64(b, step);
    }
    if (b->bad || !isfinite(lo[0]) || !isfinite(lo[1]) || !isfinite(lo[2]) || !(step > 0) || !isfinite(step)) {
        b->bad = 1;
        return SRS_OK;
    }
    int64_t *K = srs_malloc(ctx, nc * sizeof *K);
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
            q = pr[k] + srs_bio_int(b, pm.res[k], q - pr[k]);
            if (q < 0 || q > top) { b->bad = 1; break; }
            K[i] = q;
            if (!b->enc) m->pos[i] = lo[k] + (double)q * step;
        }
    }
    srs_free(ctx, K);
    return SRS_OK;
}

/* ---- connectivity, order, positions ---------------------------------------------- */

/*
 * M^0 after the level params: the connectivity in traversal order
 * (basecode_conn.c), the permutations back to the coded set's order
 * (basecode_order.c), then the positions in traversal order, predicted over
 * the traversal's faces (vertices then come in the order in which a
 * parallelogram is nearly always there to predict them). Encoder: src is
 * the base, out unused. Decoder: src NULL, *out built in the coded set's
 * order (srs_basemesh_build's validation).
 */
static int code_mesh(srs_ctx *ctx, srs_bio *b, const srs_basemesh *src, uint32_t nv, uint32_t nf, unsigned *B,
                     srs_basemesh *out)
{
    uint32_t *fvn = srs_malloc(ctx, 3 * (size_t)nf * sizeof *fvn), *fvo = srs_malloc(ctx, 3 * (size_t)nf * sizeof *fvo);
    uint32_t *vmap = srs_malloc(ctx, (size_t)nv * sizeof *vmap), *fmap = srs_malloc(ctx, (size_t)nf * sizeof *fmap);
    uint8_t *frot = srs_malloc(ctx, nf);
    double *pos = srs_malloc(ctx, 3 * (size_t)nv * sizeof *pos);
    srs_basemesh tm;
    memset(&tm, 0, sizeof tm);
    int rc = fvn && fvo && vmap && fmap && frot && pos ? SRS_OK : srs_fail(ctx, SRS_E_NOMEM, "out of memory for the base mesh");
    if (!rc) rc = srs_basecode_conn(ctx, b, src, nv, nf, fvn, vmap, fmap, frot);
    srs_rc_model om[3];
    srs_rc_models_init(om, 3);
    if (!rc && !b->bad) rc = srs_basecode_perm(ctx, b, &om[0], nv, vmap);
    if (!rc && !b->bad) rc = srs_basecode_perm(ctx, b, &om[1], nf, fmap);
    if (!rc && !b->bad) srs_basecode_rot(b, &om[2], nf, frot);
    if (!rc && b->bad) rc = srs_fail(ctx, SRS_E_FORMAT, ".srz base section: invalid level params or connectivity");
    if (!rc && src)
        for (uint32_t i = 0; i < nv; i++) memcpy(pos + 3 * (size_t)i, src->pos + 3 * (size_t)vmap[i], 3 * sizeof *pos);
    if (!rc) rc = srs_basemesh_build(ctx, nv, nf, fvn, NULL, &tm);
    if (!rc) {
        tm.pos = pos; /* the encoder's, or the decoder's to fill */
        rc = code_positions(ctx, b, &tm, B);
        tm.pos = NULL;
        for (size_t i = 0; !rc && !b->bad && !src && i < 3 * (size_t)nv; i++)
            if (!isfinite(pos[i])) b->bad = 1;
        if (!rc && b->bad) rc = srs_fail(ctx, SRS_E_FORMAT, ".srz base section: invalid base positions");
    }
    if (!rc && !src) {
        double *po = srs_malloc(ctx, 3 * (size_t)nv * sizeof *po);
        rc = po ? SRS_OK : srs_fail(ctx, SRS_E_NOMEM, "out of memory for the base mesh");
        for (uint32_t i = 0; !rc && i < nf; i++)
            for (uint32_t k = 0; k < 3; k++)
                fvo[3 * (size_t)fmap[i] + (frot[i] + k) % 3] = vmap[fvn[3 * (size_t)i + k]];
        for (uint32_t i = 0; !rc && i < nv; i++) memcpy(po + 3 * (size_t)vmap[i], pos + 3 * (size_t)i, 3 * sizeof *po);
        if (!rc) rc = srs_basemesh_build(ctx, nv, nf, fvo, po, out);
        srs_free(ctx, po);
    }
    srs_basemesh_free(ctx, &tm);
    srs_free(ctx, fvn);
    srs_free(ctx, fvo);
    srs_free(ctx, vmap);
    srs_free(ctx, fmap);
    srs_free(ctx, frot);
    srs_free(ctx, pos);
    return rc;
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
    srs_bio b = {1, &e, NULL, 0};
    param_models pm;
    srs_rc_models_init(&pm.count[0], sizeof pm / sizeof(srs_rc_model));
    for (unsigned l = 0; l <= cs->levels; l++) {
        unsigned n = cs->nparams[l];
        double p[SRS_LEVEL_PARAMS_MAX];
        memcpy(p, cs->params[l], sizeof p);
        code_params(&b, ctx, &pm, l, &n, p);
    }
    int rc = code_mesh(ctx, &b, &cs->base, cs->base.nv, cs->base.nf, &base_bits, NULL);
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
    srs_bio b = {0, NULL, &d, 0};
    param_models pm;
    srs_rc_models_init(&pm.count[0], sizeof pm / sizeof(srs_rc_model));
    for (unsigned l = 0; l <= cs->levels && !b.bad; l++)
        code_params(&b, ctx, &pm, l, &cs->nparams[l], cs->params[l]);
    if (b.bad) return srs_fail(ctx, SRS_E_FORMAT, ".srz base section: invalid level params or connectivity");
    unsigned B = 0;
    return code_mesh(ctx, &b, NULL, nv, nf, &B, out);
}
