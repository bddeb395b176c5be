/* entropy.c -- exact symbol histograms and their zeroth-order entropy. */
#include "entropy.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int64_t srs_quantize(double c, double q)
{
    double x = c / q;
    const double lim = 4611686018427387904.0; /* 2^62 */
    if (!(x < lim)) return x != x ? 0 : (int64_t)lim; /* NaN -> 0 */
    if (!(x > -lim)) return -(int64_t)lim;
    return (int64_t)llround(x);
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

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

double srs_histo_entropy(srs_ctx *ctx, const srs_histo *h)
{
    if (h->total == 0) return 0.0;
    int64_t *syms = srs_malloc(ctx, h->used * sizeof *syms);
    double n = (double)h->total, sum = 0.0;
    if (!syms) { /* fall back to table order: same value up to rounding */
        for (size_t i = 0; i < h->cap; i++)
            if (h->counts[i]) sum -= (double)h->counts[i] / n * log2((double)h->counts[i] / n);
        return sum;
    }
    size_t k = 0;
    for (size_t i = 0; i < h->cap; i++)
        if (h->counts[i]) syms[k++] = h->keys[i];
    qsort(syms, k, sizeof *syms, cmp_i64);
    for (size_t i = 0; i < k; i++) {
        double p = (double)srs_histo_count(h, syms[i]) / n;
        sum -= p * log2(p);
    }
    srs_free(ctx, syms);
    return sum;
}

void srs_histo_free(srs_ctx *ctx, srs_histo *h)
{
    srs_free(ctx, h->keys);
    srs_free(ctx, h->counts);
    memset(h, 0, sizeof *h);
}
