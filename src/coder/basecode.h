/*
 * basecode.h -- the pieces of the .srz base section (docs/spec/BASECODE.md):
 * bits coded in either direction with the range coder (a `srs_bio`, so that
 * encoder and decoder run the same function and cannot disagree), the
 * connectivity coder (basecode_conn.c) and the order coder (basecode_order.c).
 */
#ifndef SRS_BASECODE_H
#define SRS_BASECODE_H

#include "coder/rangecoder.h"
#include "container/container.h"
#include "mesh/basemesh.h"

#include <string.h>

typedef struct {
    int enc;
    srs_rc_enc *e;
    srs_rc_dec *d;
    int bad; /* decoder: the section ended (or held an impossible value) */
} srs_bio;

static inline int srs_bio_bit(srs_bio *b, srs_rc_model *m, int bit)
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
static inline uint64_t srs_bio_raw(srs_bio *b, uint64_t v, unsigned n)
{
    uint64_t r = 0;
    for (unsigned i = n; i-- > 0;) {
        srs_rc_model m;
        srs_rc_model_init(&m);
        r |= (uint64_t)srs_bio_bit(b, &m, (int)((v >> i) & 1)) << i;
    }
    return r;
}

static inline double srs_bio_f64(srs_bio *b, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    u = srs_bio_raw(b, u, 64);
    memcpy(&x, &u, 8);
    return x;
}

/* Exp-Golomb with an adaptive unary prefix: n = bit length of v + 1, minus
 * one, in unary (models u[min(i, SRS_BIO_EG - 1)]), then the n bits below
 * the leading one, equiprobable. v < 2^63. */
enum { SRS_BIO_EG = 24 };
static inline uint64_t srs_bio_uint(srs_bio *b, srs_rc_model u[SRS_BIO_EG], uint64_t v)
{
    unsigned n = 0;
    if (b->enc) {
        n = 63u - (unsigned)__builtin_clzll(v + 1);
        for (unsigned i = 0; i <= n; i++) srs_bio_bit(b, &u[i < SRS_BIO_EG ? i : SRS_BIO_EG - 1], i < n);
    } else {
        while (srs_bio_bit(b, &u[n < SRS_BIO_EG ? n : SRS_BIO_EG - 1], 1) && !b->bad)
            if (++n > 62) { b->bad = 1; return 0; }
    }
    return ((1ull << n) | srs_bio_raw(b, v + 1, n)) - 1;
}

static inline uint64_t srs_zz64(int64_t k) { return k < 0 ? 2 * (uint64_t)(-(k + 1)) + 1 : 2 * (uint64_t)k; }
static inline int64_t srs_unzz64(uint64_t z) { return z & 1 ? -(int64_t)(z >> 1) - 1 : (int64_t)(z >> 1); }

static inline int64_t srs_bio_int(srs_bio *b, srs_rc_model u[SRS_BIO_EG], int64_t k)
{
    return srs_unzz64(srs_bio_uint(b, u, srs_zz64(k)));
}

/* x in [0, n), n >= 1, at log2(n) bits: its bits most significant first,
 * each with the exact probability of a uniform value below n given the
 * bits so far (a bit that cannot be 1 is not coded). */
static inline uint64_t srs_bio_uniform(srs_bio *b, uint64_t n, uint64_t x)
{
    if (n <= 1) return 0;
    unsigned bits = 64u - (unsigned)__builtin_clzll(n - 1);
    uint64_t r = 0;
    for (unsigned i = bits; i-- > 0;) {
        uint64_t half = 1ull << i, left = n - r; /* values r .. n-1 remain */
        if (left <= half) continue;              /* the bit must be 0 */
        uint64_t c1 = left - half < half ? left - half : half;
        srs_rc_model m = {.p = (uint16_t)(65536.0 * (double)half / (double)(half + c1)), .n = 0};
        if (m.p < 1) m.p = 1;
        int bit = srs_bio_bit(b, &m, (int)((x >> i) & 1));
        r |= (uint64_t)bit << i;
    }
    return r;
}

/* ---- connectivity (basecode_conn.c) ------------------------------------ */

/*
 * Codes the faces of a base mesh by a face traversal (docs/spec/BASECODE.md
 * §2). Encoder (b->enc): m is the mesh (srs_basemesh_build'); the traversal
 * numbers vertices and faces in the order it meets them: vmap[new] = old
 * vertex, fmap[new] = old face, frot[new] = r such that corner k of the new
 * face is corner (r + k) % 3 of the old one. fv (3 nf) receives the faces in
 * traversal order with new vertex numbers, on both sides (the decoder's
 * output); m, vmap, fmap and frot are only used when encoding (NULL when
 * decoding). A decoder meeting an impossible symbol, or a traversal that
 * does not use exactly nv vertices, sets b->bad. SRS_E_NOMEM.
 */
int srs_basecode_conn(srs_ctx *ctx, srs_bio *b, const srs_basemesh *m, uint32_t nv, uint32_t nf,
                      uint32_t *fv, uint32_t *vmap, uint32_t *fmap, uint8_t *frot);

/* ---- order (basecode_order.c) ------------------------------------------ */

/*
 * Codes a permutation p of 0..n-1 (p[new] = old): a flag for the identity,
 * else its Lehmer code at about log2(n!) bits. The decoder writes p.
 * SRS_E_NOMEM.
 */
int srs_basecode_perm(srs_ctx *ctx, srs_bio *b, srs_rc_model *ident, uint32_t n, uint32_t *p);

/* Codes n rotations (0..2): a flag for all zero, else each with two
 * adaptive models. */
void srs_basecode_rot(srs_bio *b, srs_rc_model *allzero, uint32_t n, uint8_t *r);

/* ---- relabelling (basecode_relabel.c) ---------------------------------- */

/*
 * Writes to sink the geometry container in (SRS_E_KIND for anything else)
 * with its base in the traversal order of srs_basecode_conn: base vertices,
 * faces and corner rotations renumbered, and every level's records moved to
 * the file order of the new base. It is the same mesh up to a permutation of
 * its vertices (positions copied bit for bit, float64, uncompressed; level
 * params, original indices and meta pairs are not kept), and its base section
 * in a .srz codes the order in three decisions. Memory: five patches of
 * records (a face at a time, reading the old file's patches by random
 * access). SRS_E_NOMEM, the reader's and the writer's errors.
 */
int srs_geometry_relabel(srs_ctx *ctx, srs_file *in, srs_sink sink);

#endif
