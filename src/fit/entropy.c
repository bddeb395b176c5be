/* entropy.c -- exact symbol histograms and their zeroth-order entropy. */
#include "fit/entropy.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int64_t srs_quantize(double c, double q)
{
    double x = c / q;
    const double lim = 4611686018427387904.0; /* 2^62 */
    if (!(x < lim)) return x != x ? 0 : (int64_t)lim; /* NaN -> 0 */
    if (!(x > -lim)) return -(int64_t)lim;
    /* llround without the library call (one per coefficient and component in
     * analyze): below 2^52 the truncation t and the fraction x - t are exact,
     * so rounding half away from zero is one comparison; above, x is an
     * integer. Same result as llround for every finite x. */
    if (fabs(x) >= 4503599627370496.0) return (int64_t)x;
    int64_t t = (int64_t)x;
    double r = x - (double)t;
    return t + (r >= 0.5) - (r <= -0.5);
}

static size_t slot_of(int64_t s, size_t cap)
{
    uint64_t z = (uint64_t)s * 0x9e3779b97f4a7c15ull;
    return (size_t)(z ^ (z >> 29)) & (cap - 1);
}

static int grow(srs_ctx *ctx, srs_histo *h)
{
    size_t cap = h->cap ? h->cap * 2 : 64;
    int64_t *keys = srs_malloc(ctx, cap * sizeof *keys);
    uint64_t *counts = srs_calloc(ctx, cap, sizeof *counts);
    if (!keys || !counts) {
        srs_free(ctx, keys);
        srs_free(ctx, counts);
        return SRS_E_NOMEM;
    }
    for (size_t i = 0; i < h->cap; i++) {
        if (!h->counts[i]) continue;
        size_t j = slot_of(h->keys[i], cap);
        while (counts[j]) j = (j + 1) & (cap - 1);
        keys[j] = h->keys[i];
        counts[j] = h->counts[i];
    }
    srs_free(ctx, h->keys);
    srs_free(ctx, h->counts);
    h->keys = keys;
    h->counts = counts;
    h->cap = cap;
    return SRS_OK;
}

int srs_histo_add(srs_ctx *ctx, srs_histo *h, int64_t s, uint64_t count)
{
    if (count == 0) return SRS_OK;
    if ((h->used + 1) * 2 > h->cap && grow(ctx, h)) return SRS_E_NOMEM;
    size_t j = slot_of(s, h->cap);
    while (h->counts[j] && h->keys[j] != s) j = (j + 1) & (h->cap - 1);
    if (!h->counts[j]) {
        h->keys[j] = s;
        h->used++;
    }
    h->counts[j] += count;
    h->total += count;
    return SRS_OK;
}

int srs_histo_merge(srs_ctx *ctx, srs_histo *dst, const srs_histo *src)
{
    for (size_t i = 0; i < src->cap; i++)
        if (src->counts[i] && srs_histo_add(ctx, dst, src->keys[i], src->counts[i]))
            return SRS_E_NOMEM;
    return SRS_OK;
}

uint64_t srs_histo_count(const srs_histo *h, int64_t s)
{
    if (!h->cap) return 0;
    size_t j = slot_of(s, h->cap);
    while (h->counts[j]) {
        if (h->keys[j] == s) return h->counts[j];
        j = (j + 1) & (h->cap - 1);
    }
    return 0;
}

/* Each term -p log2 p (< 0.531) is summed as an integer multiple of 2^-62:
 * the sum is exact, so the entropy does not depend on the table's order
 * (which depends on insertion history) and needs no scratch memory. */
double srs_histo_entropy(srs_ctx *ctx, const srs_histo *h)
{
    (void)ctx;
    if (h->total == 0) return 0.0;
    double n = (double)h->total;
    unsigned __int128 sum = 0;
    for (size_t i = 0; i < h->cap; i++)
        if (h->counts[i]) {
            double p = (double)h->counts[i] / n;
            sum += (unsigned __int128)llround(ldexp(-p * log2(p), 62));
        }
    return ldexp((double)sum, -62);
}

void srs_histo_free(srs_ctx *ctx, srs_histo *h)
{
    srs_free(ctx, h->keys);
    srs_free(ctx, h->counts);
    memset(h, 0, sizeof *h);
}
