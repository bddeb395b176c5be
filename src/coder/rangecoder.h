/*
 * rangecoder.h -- an adaptive binary range coder (LZMA-style carry handling,
 * 32-bit range, 16-bit probabilities), with a decoder that knows exactly how
 * many decisions a truncated stream determines. See docs/spec/CODER.md.
 *
 * Stream: the encoder's bytes with LZMA's always-zero first byte dropped.
 * The encoder ends with the 1 or 2 bytes that pin the final interval, so
 * the whole stream determines every decision and no shorter prefix does.
 *
 * Prefixes: the decoder runs two code registers side by side, one reading
 * 0x00 and one reading 0xFF past the end of its input. The set of streams
 * that yield a given sequence of decisions is an interval, and every
 * continuation of the prefix lies between those two paddings, so a decision
 * on which both registers agree is the one the full stream gives; the first
 * decision on which they disagree ends decoding (srs_rc_decode returns -1
 * from then on). Decoding a prefix therefore yields exactly the decisions
 * the prefix determines: a prefix of the full decision sequence.
 */
#ifndef SRS_RANGECODER_H
#define SRS_RANGECODER_H

#include "core/core.h"

/* An adaptive binary model: p = P(bit == 0) in units of 2^-16, adapting
 * with step 1/(n + 1.5) for the first decisions, then 1/SRS_RC_SLOW. */
typedef struct {
    uint16_t p;
    uint16_t n;
} srs_rc_model;

#define SRS_RC_SLOW 64
static inline void srs_rc_model_init(srs_rc_model *m)
{
    m->p = 1u << 15;
    m->n = 0;
}
static inline void srs_rc_models_init(srs_rc_model *m, size_t count)
{
    for (size_t i = 0; i < count; i++) srs_rc_model_init(&m[i]);
}

typedef struct {
    srs_ctx *ctx;
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t pending;   /* bytes held back for a possible carry (cache + 0xFF run) */
    int started;        /* the dropped first byte has gone */
    uint8_t *buf;
    size_t len, cap;
    size_t stop_at;     /* srs_rc_enc_full() once len >= stop_at */
    uint64_t decisions;
    int err;            /* sticky: first allocation failure */
} srs_rc_enc;

/* Starts an encoder writing into a growing buffer (srs_malloc on ctx).
 * stop_at: a byte count after which the caller may stop coding (the first
 * stop_at bytes are then final); SIZE_MAX for no budget. */
void srs_rc_enc_init(srs_rc_enc *e, srs_ctx *ctx, size_t stop_at);
/* What coding `bit` with model m costs, in bits (-log2 of its
 * probability), m updated as srs_rc_encode updates it: the encoder's
 * estimate of a model's start (CODER.md §8.3). */
double srs_rc_model_cost(srs_rc_model *m, int bit);
/* Codes one decision with model m (updated). Failures are sticky in e->err. */
void srs_rc_encode(srs_rc_enc *e, srs_rc_model *m, int bit);
/* 1 when at least stop_at bytes are final: more decisions cannot change
 * them, and a budgeted caller may stop. */
static inline int srs_rc_enc_full(const srs_rc_enc *e) { return e->len >= e->stop_at; }
/* Flushes; returns SRS_OK or the sticky error. The bytes are e->buf[0..len),
 * owned by the caller afterwards (srs_free on ctx), or NULL when len == 0. */
int srs_rc_enc_finish(srs_rc_enc *e);
/* Frees the buffer (after finish if the caller did not take it). */
void srs_rc_enc_free(srs_rc_enc *e);

typedef struct {
    const uint8_t *buf;
    size_t len, pos;
    uint32_t range;
    uint64_t lo, hi;    /* code registers with 0x00 / 0xFF past the end */
    uint64_t decisions; /* decoded so far */
    int ended;          /* met a decision the input does not determine */
} srs_rc_dec;

/* Starts decoding len bytes at buf (buf not copied; any len, even 0). */
void srs_rc_dec_init(srs_rc_dec *d, const uint8_t *buf, size_t len);
/* The next decision with model m (updated): 0 or 1, or -1 once the input no
 * longer determines it (then always -1). */
int srs_rc_decode(srs_rc_dec *d, srs_rc_model *m);

#endif
