/*
 * basecode_order.c -- the input order of the base mesh against the order in
 * which the connectivity traversal meets it (docs/spec/BASECODE.md §3): a
 * permutation as its Lehmer code, ranks kept in a Fenwick tree so that a
 * base of any size costs O(n log n).
 */
#include "coder/basecode.h"

/* Fenwick tree over 0..n-1 holding 1 for each value not yet used. */
static void fw_init(uint32_t *t, uint32_t n)
{
    for (uint32_t i = 1; i <= n; i++) {
        t[i] += 1;
        uint32_t j = i + (i & -i);
        if (j <= n) t[j] += t[i];
    }
}

static void fw_dec(uint32_t *t, uint32_t n, uint32_t v)
{
    for (uint32_t i = v + 1; i <= n; i += i & -i) t[i]--;
}

/* unused values below v */
static uint32_t fw_rank(const uint32_t *t, uint32_t v)
{
    uint32_t s = 0;
    for (uint32_t i = v; i > 0; i -= i & -i) s += t[i];
    return s;
}

/* the unused value of rank k (k < unused count) */
static uint32_t fw_select(const uint32_t *t, uint32_t n, uint32_t k)
{
    uint32_t pos = 0, step = 1;
    while (step * 2 <= n) step *= 2;
    for (; step; step /= 2)
        if (pos + step <= n && t[pos + step] <= k) pos += step, k -= t[pos];
    return pos;
}

int srs_basecode_perm(srs_ctx *ctx, srs_bio *b, srs_rc_model *ident, uint32_t n, uint32_t *p)
{
    int id = 1;
    if (b->enc)
        for (uint32_t i = 0; i < n && id; i++) id = p[i] == i;
    if (srs_bio_bit(b, ident, id)) {
        for (uint32_t i = 0; i < n; i++) p[i] = i;
        return SRS_OK;
    }
    uint32_t *t = srs_calloc(ctx, (size_t)n + 1, sizeof *t);
    if (!t) return srs_fail(ctx, SRS_E_NOMEM, "out of memory coding the base order");
    fw_init(t, n);
    for (uint32_t i = 0; i < n && !b->bad; i++) {
        uint32_t k = b->enc ? fw_rank(t, p[i]) : 0;
        k = (uint32_t)srs_bio_uniform(b, n - i, k);
        if (!b->enc) p[i] = fw_select(t, n, k);
        fw_dec(t, n, p[i]);
    }
    srs_free(ctx, t);
    return SRS_OK;
}

void srs_basecode_rot(srs_bio *b, srs_rc_model *allzero, uint32_t n, uint8_t *r)
{
    int zero = 1;
    if (b->enc)
        for (uint32_t i = 0; i < n && zero; i++) zero = r[i] == 0;
    if (srs_bio_bit(b, allzero, zero)) {
        memset(r, 0, n);
        return;
    }
    srs_rc_model m[2];
    srs_rc_models_init(m, 2);
    for (uint32_t i = 0; i < n && !b->bad; i++) {
        int v = b->enc ? r[i] : 0;
        if (srs_bio_bit(b, &m[0], v != 0)) v = 1 + srs_bio_bit(b, &m[1], v == 2);
        else v = 0;
        r[i] = (uint8_t)v;
    }
}
