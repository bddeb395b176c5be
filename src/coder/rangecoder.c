/* rangecoder.c -- adaptive binary range coder (see rangecoder.h). */
#include "coder/rangecoder.h"

#include <math.h>
#include <string.h>

#define RC_TOP (1u << 24)
#define RC_PMIN 32
#define RC_PMAX (65536 - 32)

/* Fast adaptation while a context is young (an estimate close to the
 * counts), then a fixed window, so rare contexts learn quickly and busy ones
 * track slow drifts between bit planes. */
static inline void model_update(srs_rc_model *m, int bit)
{
    int32_t target = bit ? 0 : 65536, p = m->p;
    if (m->n < SRS_RC_SLOW) {
        p += 2 * (target - p) / (2 * (int32_t)m->n + 3);
        m->n++;
    } else {
        p += (target - p) / SRS_RC_SLOW;
    }
    if (p < RC_PMIN) p = RC_PMIN;
    if (p > RC_PMAX) p = RC_PMAX;
    m->p = (uint16_t)p;
}

double srs_rc_model_cost(srs_rc_model *m, int bit)
{
    double p0 = m->p / 65536.0, c = -log2(bit ? 1 - p0 : p0);
    model_update(m, bit);
    return c;
}

void srs_rc_enc_init(srs_rc_enc *e, srs_ctx *ctx, size_t stop_at)
{
    memset(e, 0, sizeof *e);
    e->ctx = ctx;
    e->range = 0xFFFFFFFFu;
    e->pending = 1;
    e->stop_at = stop_at;
}

static void put_byte(srs_rc_enc *e, uint8_t b)
{
    if (!e->started) { /* LZMA's first byte is always 0: not stored */
        e->started = 1;
        return;
    }
    if (e->err) return;
    if (e->len == e->cap) {
        size_t cap = e->cap ? e->cap * 2 : 4096;
        uint8_t *nb = srs_realloc(e->ctx, e->buf, e->cap, cap);
        if (!nb) {
            e->err = srs_fail(e->ctx, SRS_E_NOMEM, "out of memory growing the coded stream to %zu bytes", cap);
            return;
        }
        e->buf = nb;
        e->cap = cap;
    }
    e->buf[e->len++] = b;
}

/* Emits the top byte of low unless a carry may still change it (then it
 * joins the run of held-back bytes). */
static void shift_low(srs_rc_enc *e)
{
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32), b = e->cache;
        do {
            put_byte(e, (uint8_t)(b + carry));
            b = 0xFF;
        } while (--e->pending != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->pending++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

void srs_rc_encode(srs_rc_enc *e, srs_rc_model *m, int bit)
{
    uint32_t bound = (e->range >> 16) * m->p;
    if (!bit) {
        e->range = bound;
    } else {
        e->low += bound;
        e->range -= bound;
    }
    while (e->range < RC_TOP) {
        e->range <<= 8;
        shift_low(e);
    }
    model_update(m, bit);
    e->decisions++;
}

/* Ends the stream with the fewest bytes k (1 or 2, as range >= 2^24) such
 * that every continuation of them stays inside [low, low + range): then the
 * whole stream determines every decision and no shorter one does. */
int srs_rc_enc_finish(srs_rc_enc *e)
{
    for (int k = 1; k <= 2; k++) {
        uint64_t unit = (uint64_t)1 << (32 - 8 * k);
        uint64_t x = (e->low + unit - 1) & ~(unit - 1);
        if (x + unit <= e->low + e->range) {
            e->low = x;
            for (int i = 0; i <= k; i++) shift_low(e);
            return e->err;
        }
    }
    return srs_fail(e->ctx, SRS_E_GENERIC, "internal: range coder cannot terminate");
}

void srs_rc_enc_free(srs_rc_enc *e)
{
    srs_free(e->ctx, e->buf);
    e->buf = NULL;
    e->len = e->cap = 0;
}

static inline uint8_t byte_at(const srs_rc_dec *d, uint8_t pad)
{
    return d->pos < d->len ? d->buf[d->pos] : pad;
}

/* A register above the current range stays above it whatever follows (every
 * later decision is 1): clamping keeps it in 64 bits without changing what
 * it decodes, so decoding stays monotone in the stream's value. */
static inline void clamp(srs_rc_dec *d)
{
    if (d->lo > d->range) d->lo = d->range;
    if (d->hi > d->range) d->hi = d->range;
}

static inline void shift_in(srs_rc_dec *d)
{
    d->lo = (d->lo << 8) | byte_at(d, 0x00);
    d->hi = (d->hi << 8) | byte_at(d, 0xFF);
    d->pos++;
}

void srs_rc_dec_init(srs_rc_dec *d, const uint8_t *buf, size_t len)
{
    memset(d, 0, sizeof *d);
    d->buf = buf;
    d->len = len;
    d->range = 0xFFFFFFFFu;
    for (int i = 0; i < 4; i++) shift_in(d);
    clamp(d);
}

int srs_rc_decode(srs_rc_dec *d, srs_rc_model *m)
{
    if (d->ended) return -1;
    uint32_t bound = (d->range >> 16) * m->p;
    int blo = d->lo >= bound, bhi = d->hi >= bound;
    if (blo != bhi) {
        d->ended = 1;
        return -1;
    }
    if (blo) {
        d->lo -= bound;
        d->hi -= bound;
        d->range -= bound;
    } else {
        d->range = bound;
    }
    while (d->range < RC_TOP) {
        d->range <<= 8;
        shift_in(d);
    }
    clamp(d);
    model_update(m, blo);
    d->decisions++;
    return blo;
}
