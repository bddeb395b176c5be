/*
 * entropy.h -- zeroth-order entropy of quantized coefficients (DESIGN §4).
 *
 * symbol = round(c / q), halves away from zero, so flipping the sign of a
 * component (t1/t2 are defined up to sign) does not change the entropy.
 * Histograms are exact counts in an open-addressing table; they merge, so a
 * per-thread or per-patch histogram reduces to the same totals in any order.
 */
#ifndef SRS_ENTROPY_H
#define SRS_ENTROPY_H

#include "core/core.h"

typedef struct {
    int64_t *keys;
    uint64_t *counts; /* 0 = empty slot */
    size_t cap;       /* power of two, or 0 */
    size_t used;      /* distinct symbols */
    uint64_t total;   /* symbols added */
} srs_histo;

/* Quantizes c with step q > 0 (values beyond +-2^62 steps are clamped). */
int64_t srs_quantize(double c, double q);

/* An empty histogram needs no allocation: zero it. */
void srs_histo_free(srs_ctx *ctx, srs_histo *h);
/* Adds `count` occurrences of symbol s. SRS_E_NOMEM on failure (h unchanged). */
int srs_histo_add(srs_ctx *ctx, srs_histo *h, int64_t s, uint64_t count);
/* dst += src. */
int srs_histo_merge(srs_ctx *ctx, srs_histo *dst, const srs_histo *src);
/* Count of symbol s. */
uint64_t srs_histo_count(const srs_histo *h, int64_t s);
/* Shannon entropy in bits per symbol, -sum p log2 p; 0 for an empty histogram.
 * The terms are summed exactly (fixed point, 2^-62), so the value does not
 * depend on insertion order; it allocates nothing (ctx is unused). */
double srs_histo_entropy(srs_ctx *ctx, const srs_histo *h);

#endif
