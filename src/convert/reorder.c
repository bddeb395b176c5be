/* reorder.c -- records in rank order through rank-range buckets (reorder.h). */
#include "convert/reorder.h"

#include <string.h>

enum { RANK_BYTES = 4 };

int srs_reorder_begin(srs_ctx *ctx, srs_store_pool *pool, uint64_t n, size_t rec,
                      uint64_t gather_bytes, const char *stage, srs_reorder *r)
{
    memset(r, 0, sizeof *r);
    r->ctx = ctx;
    r->stage = stage;
    r->n = n;
    r->rec = rec;
    srs_store_alloc(ctx, pool, 0, &r->gather);
    srs_store_alloc(ctx, pool, 0, &r->spill);
    if (n == 0) return SRS_OK;
    if (n > (uint64_t)UINT32_MAX + 1 || rec == 0 || rec > SIZE_MAX / 2 / n)
        return srs_fail(ctx, SRS_E_LIMIT, "%llu records of %zu bytes cannot be reordered",
                        (unsigned long long)n, rec);
    r->per_bucket = gather_bytes / rec;
    if (r->per_bucket == 0) r->per_bucket = 1;
    if (r->per_bucket > n) r->per_bucket = n;
    r->buckets = (n + r->per_bucket - 1) / r->per_bucket;
    int rc = srs_store_alloc(ctx, pool, (size_t)r->per_bucket * rec, &r->gather);
    if (rc || r->buckets == 1) return rc;
    r->fill = srs_calloc(ctx, (size_t)r->buckets, sizeof *r->fill);
    if (!r->fill) return SRS_E_NOMEM;
    return srs_store_alloc(ctx, pool, (size_t)n * (RANK_BYTES + rec), &r->spill);
}

int srs_reorder_put(srs_reorder *r, const uint64_t *rank, const void *records, uint64_t m)
{
    const unsigned char *src = records;
    size_t pair = RANK_BYTES + r->rec;
    if (m > r->n - r->put)
        return srs_fail(r->ctx, SRS_E_GENERIC, "internal: more than %llu records to reorder",
                        (unsigned long long)r->n);
    for (uint64_t i = 0; i < m; i++) {
        uint64_t k = rank[i];
        if (k >= r->n)
            return srs_fail(r->ctx, SRS_E_GENERIC, "internal: rank %llu of %llu records",
                            (unsigned long long)k, (unsigned long long)r->n);
        if (r->buckets == 1) {
            memcpy((unsigned char *)r->gather.data + k * r->rec, src + i * r->rec, r->rec);
            continue;
        }
        uint64_t b = k / r->per_bucket, first = b * r->per_bucket;
        if (r->fill[b] == (r->n - first < r->per_bucket ? r->n - first : r->per_bucket))
            return srs_fail(r->ctx, SRS_E_GENERIC, "internal: rank %llu repeated", (unsigned long long)k);
        unsigned char *dst = (unsigned char *)r->spill.data + (first + r->fill[b]++) * pair;
        uint32_t k32 = (uint32_t)(k - first);
        memcpy(dst, &k32, RANK_BYTES);
        memcpy(dst + RANK_BYTES, src + i * r->rec, r->rec);
    }
    r->put += m;
    srs_rss_touch(r->ctx, m * (pair + r->rec));
    return SRS_OK;
}

int srs_reorder_finish(srs_reorder *r, srs_reorder_emit emit, void *opaque)
{
    if (r->put != r->n)
        return srs_fail(r->ctx, SRS_E_GENERIC, "internal: %llu of %llu records to reorder",
                        (unsigned long long)r->put, (unsigned long long)r->n);
    if (r->n == 0) return SRS_OK;
    srs_progress(r->ctx, r->stage, 0, r->buckets);
    if (r->buckets == 1) {
        int rc = emit(opaque, r->gather.data, r->n);
        if (!rc) srs_progress(r->ctx, r->stage, 1, 1);
        return rc;
    }
    size_t pair = RANK_BYTES + r->rec;
    for (uint64_t b = 0; b < r->buckets; b++) {
        uint64_t first = b * r->per_bucket;
        uint64_t cnt = r->n - first < r->per_bucket ? r->n - first : r->per_bucket;
        if (r->fill[b] != cnt)
            return srs_fail(r->ctx, SRS_E_GENERIC, "internal: bucket %llu holds %llu of %llu records",
                            (unsigned long long)b, (unsigned long long)r->fill[b],
                            (unsigned long long)cnt);
        const unsigned char *p = (const unsigned char *)r->spill.data + first * pair;
        for (uint64_t i = 0; i < cnt; i++, p += pair) {
            uint32_t k;
            memcpy(&k, p, RANK_BYTES);
            memcpy((unsigned char *)r->gather.data + (size_t)k * r->rec, p + RANK_BYTES, r->rec);
        }
        srs_rss_touch(r->ctx, cnt * (pair + r->rec));
        /* a bucket is read once: its pages need not stay resident */
        srs_store_drop(&r->spill, (size_t)(first * pair), (size_t)(cnt * pair));
        int rc = emit(opaque, r->gather.data, cnt);
        if (rc) return rc;
        srs_progress(r->ctx, r->stage, b + 1, r->buckets);
    }
    return SRS_OK;
}

void srs_reorder_free(srs_reorder *r)
{
    if (!r->ctx) return;
    srs_store_free(r->ctx, &r->gather);
    srs_store_free(r->ctx, &r->spill);
    srs_free(r->ctx, r->fill);
    r->fill = NULL;
}
