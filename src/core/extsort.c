/* extsort.c -- stable external sort of fixed-size records by a 64-bit key
 * (extsort.h): radix-sorted runs in an unlinked temporary file, merged
 * through a loser tree as they are read. */
#include "core/extsort.h"

#include <errno.h>
#include <string.h>
#include <unistd.h>

#define MIN_RAM ((size_t)128 << 10)
#define MERGE_BUF ((size_t)64 << 10) /* per run at least: keeps reads long */

typedef struct {
    uint64_t at, end; /* the run's unread bytes in the file */
    char *buf;
    size_t bytes;     /* buffer size, a multiple of rec */
    size_t have, pos; /* bytes in buf, next record's offset */
} cursor;

struct srs_extsort {
    srs_ctx *ctx;
    size_t rec, ram;
    srs_store mem;    /* ram bytes: records, then scratch (runs); cursor buffers (merge) */
    size_t cap, n;    /* records per run, records in the run buffer */
    char *sorted;     /* the run buffer's records in order, once sorted */
    uint64_t count;
    int fd;
    uint64_t file_end, disk;
    uint64_t *run_at; /* run i is [run_at[i], run_at[i + 1]) */
    size_t nruns, runs_cap;
    int err, finished, in_memory;
    size_t mem_next;  /* in_memory: next record */
    cursor *cur;
    size_t ncur;
    uint32_t *tree;   /* the merge's loser tree, ncur entries */
    uint64_t *head;   /* each cursor's next key */
    size_t nlive;     /* cursors with records left */
    uint32_t win;     /* the cursor whose record is next */
};

static uint64_t key_at(const char *r)
{
    uint64_t k;
    memcpy(&k, r, sizeof k);
    return k;
}

static int sticky(srs_extsort *s, int rc)
{
    if (rc && !s->err) s->err = rc;
    return rc;
}

/* rec bytes, a multiple of 8, copied inline: a libc call per record was
 * most of the sort's time. */
static inline void copy_rec(char *d, const char *r, size_t rec)
{
    for (size_t i = 0; i < rec; i += 8) memcpy(d + i, r + i, 8);
}

/* LSD radix sort on the key's bytes, skipping bytes every key shares;
 * stable, as every counting pass is. The eight histograms come from one
 * read of the keys. Returns where the records ended up. */
static char *radix_sort(char *a, char *tmp, size_t n, size_t rec)
{
    size_t cnt[8][256];
    memset(cnt, 0, sizeof cnt);
    for (size_t i = 0; i < n; i++) {
        uint64_t k = key_at(a + i * rec);
        for (unsigned d = 0; d < 8; d++) cnt[d][(k >> 8 * d) & 255]++;
    }
    uint64_t k0 = n ? key_at(a) : 0;
    for (unsigned d = 0; d < 8; d++) {
        size_t *c = cnt[d];
        if (c[(k0 >> 8 * d) & 255] == n) continue;
        size_t sum = 0;
        for (int v = 0; v < 256; v++) {
            size_t x = c[v];
            c[v] = sum;
            sum += x;
        }
        for (size_t i = 0; i < n; i++) {
            const char *r = a + i * rec;
            copy_rec(tmp + c[(key_at(r) >> 8 * d) & 255]++ * rec, r, rec);
        }
        char *t = a;
        a = tmp;
        tmp = t;
    }
    return a;
}

static int io_fail(srs_extsort *s, const char *what, int e)
{
    return sticky(s, srs_fail(s->ctx, SRS_E_IO, "cannot %s a temporary file of the sort: %s", what,
                              e ? strerror(e) : "short transfer"));
}

static int write_at(srs_extsort *s, const char *p, size_t len, uint64_t at)
{
    int e = srs_io_write_full(s->fd, p, len, at);
    if (e) return io_fail(s, "write", e > 0 ? e : 0);
    s->disk += len;
    return SRS_OK;
}

static int read_at(srs_extsort *s, char *p, size_t len, uint64_t at)
{
    int e = srs_io_read_full(s->fd, p, len, at);
    return e ? io_fail(s, "read", e > 0 ? e : 0) : SRS_OK;
}

static int add_run_end(srs_extsort *s, uint64_t end)
{
    if (s->nruns + 2 > s->runs_cap) {
        size_t nc = s->runs_cap ? 2 * s->runs_cap : 64;
        uint64_t *r = srs_realloc(s->ctx, s->run_at, s->runs_cap * sizeof *r, nc * sizeof *r);
        if (!r) return sticky(s, SRS_E_NOMEM);
        s->run_at = r;
        s->runs_cap = nc;
    }
    if (s->nruns == 0) s->run_at[0] = 0;
    s->run_at[++s->nruns] = end;
    return SRS_OK;
}

static int flush_run(srs_extsort *s)
{
    if (!s->n) return SRS_OK;
    if (s->fd < 0 && (s->fd = srs_temp_fd(s->ctx)) < 0) return sticky(s, SRS_E_IO);
    char *a = s->mem.data, *sorted = radix_sort(a, a + s->cap * s->rec, s->n, s->rec);
    int rc = write_at(s, sorted, s->n * s->rec, s->file_end);
    if (rc) return rc;
    s->file_end += (uint64_t)s->n * s->rec;
    s->n = 0;
    return add_run_end(s, s->file_end);
}

int srs_extsort_begin(srs_ctx *ctx, srs_store_pool *pool, size_t rec, size_t ram,
                      srs_extsort **out)
{
    *out = NULL;
    if (rec < 8 || rec > 256 || rec % 8)
        return srs_fail(ctx, SRS_E_ARG, "sort records of %zu bytes (8..256, a multiple of 8)", rec);
    if (ram < MIN_RAM) ram = MIN_RAM;
    srs_extsort *s = srs_calloc(ctx, 1, sizeof *s);
    if (!s) return SRS_E_NOMEM;
    s->ctx = ctx;
    s->rec = rec;
    s->fd = -1;
    s->cap = ram / 2 / rec;
    s->ram = ram;
    int rc = srs_store_alloc(ctx, pool, 2 * s->cap * rec, &s->mem);
    if (rc) {
        srs_free(ctx, s);
        return rc;
    }
    *out = s;
    return SRS_OK;
}

int srs_extsort_put(srs_extsort *s, const void *recs, size_t n)
{
    if (s->err) return s->err;
    if (s->finished) return sticky(s, srs_fail(s->ctx, SRS_E_ARG, "sort: put after finish"));
    const char *p = recs;
    while (n) {
        if (s->n == s->cap) {
            int rc = flush_run(s);
            if (rc) return rc;
        }
        size_t k = s->cap - s->n < n ? s->cap - s->n : n;
        memcpy((char *)s->mem.data + s->n * s->rec, p, k * s->rec);
        s->n += k;
        s->count += k;
        p += k * s->rec;
        n -= k;
    }
    return SRS_OK;
}

/* ---- merge ---------------------------------------------------------------- */

static int cursor_fill(srs_extsort *s, cursor *c)
{
    uint64_t left = c->end - c->at;
    size_t k = left < c->bytes ? (size_t)left : c->bytes;
    c->have = k;
    c->pos = 0;
    if (!k) return SRS_OK;
    int rc = read_at(s, c->buf, k, c->at);
    c->at += k;
    return rc;
}

/* A loser tree over the cursors: head[i] is cursor i's next key, tree[j]
 * (1 <= j < ncur) the loser of the match at node j, leaves at ncur + i.
 * A pull replays one leaf-to-root path, log2(ncur) comparisons of keys
 * held inline, where a heap made twice as many through the cursors. */
static int beats(const srs_extsort *s, uint32_t a, uint32_t b)
{
    uint64_t ka = s->head[a], kb = s->head[b];
    if (ka != kb) return ka < kb;
    int da = !s->cur[a].have, db = !s->cur[b].have; /* an ended run has key UINT64_MAX */
    if (da != db) return db;
    return a < b; /* earlier runs first: stable */
}

static uint32_t build(srs_extsort *s, size_t node)
{
    if (node >= s->ncur) return (uint32_t)(node - s->ncur);
    uint32_t l = build(s, 2 * node), r = build(s, 2 * node + 1);
    if (beats(s, l, r)) {
        s->tree[node] = r;
        return l;
    }
    s->tree[node] = l;
    return r;
}

static void set_head(srs_extsort *s, uint32_t i)
{
    const cursor *c = &s->cur[i];
    s->head[i] = c->have ? key_at(c->buf + c->pos) : UINT64_MAX;
}

/* Cursors over runs [r0, r1), their buffers sharing the run buffer. */
static int merge_setup(srs_extsort *s, size_t r0, size_t r1)
{
    s->ncur = r1 - r0;
    size_t per = s->mem.bytes / s->ncur / s->rec * s->rec;
    s->nlive = 0;
    for (size_t i = 0; i < s->ncur; i++) {
        cursor *c = &s->cur[i];
        *c = (cursor){.at = s->run_at[r0 + i], .end = s->run_at[r0 + i + 1],
                      .buf = (char *)s->mem.data + i * per, .bytes = per, .have = 0, .pos = 0};
        int rc = cursor_fill(s, c);
        if (rc) return rc;
        s->nlive += c->have != 0;
        set_head(s, (uint32_t)i);
    }
    s->win = build(s, 1);
    return SRS_OK;
}

static int merge_pull(srs_extsort *s, char *out, size_t cap, size_t *n)
{
    size_t k = 0, rec = s->rec;
    while (k < cap && s->nlive) {
        uint32_t w = s->win;
        cursor *c = &s->cur[w];
        copy_rec(out + k * rec, c->buf + c->pos, rec);
        k++;
        c->pos += rec;
        if (c->pos == c->have) {
            int rc = cursor_fill(s, c);
            if (rc) return rc;
            s->nlive -= !c->have;
        }
        set_head(s, w);
        for (size_t node = (s->ncur + w) >> 1; node; node >>= 1) {
            uint32_t t = s->tree[node];
            if (beats(s, t, w)) {
                s->tree[node] = w;
                w = t;
            }
        }
        s->win = w;
    }
    *n = k;
    return SRS_OK;
}

/* Merges groups of `fanin` runs into longer runs at the end of the file
 * until one merge of them all fits the buffer. */
static int merge_passes(srs_extsort *s, size_t fanin)
{
    size_t wcap = MERGE_BUF / s->rec;
    char *w = srs_malloc(s->ctx, wcap * s->rec);
    if (!w) return sticky(s, SRS_E_NOMEM);
    int rc = SRS_OK;
    while (!rc && s->nruns > fanin) {
        size_t old = s->nruns;
        uint64_t *ends = srs_malloc(s->ctx, (old + 1) * sizeof *ends);
        if (!ends) {
            rc = sticky(s, SRS_E_NOMEM);
            break;
        }
        memcpy(ends, s->run_at, (old + 1) * sizeof *ends);
        uint64_t *keep = s->run_at;
        s->run_at = ends; /* the cursors read the old runs from this copy */
        size_t nnew = 0;
        uint64_t start = s->file_end;
        for (size_t g = 0; !rc && g < old; g += fanin) {
            size_t g1 = g + fanin < old ? g + fanin : old;
            if ((rc = merge_setup(s, g, g1))) break;
            for (size_t k = 1; !rc && k;) {
                if (!(rc = merge_pull(s, w, wcap, &k)) && k) {
                    rc = write_at(s, w, k * s->rec, s->file_end);
                    s->file_end += (uint64_t)k * s->rec;
                }
            }
            keep[++nnew] = s->file_end;
        }
        keep[0] = start;
        srs_free(s->ctx, s->run_at);
        s->run_at = keep;
        s->nruns = nnew;
    }
    srs_free(s->ctx, w);
    return rc;
}

int srs_extsort_finish(srs_extsort *s)
{
    if (s->err) return s->err;
    if (s->finished) return SRS_OK;
    s->finished = 1;
    if (s->nruns == 0) { /* one run: sorted in place, never written */
        char *a = s->mem.data;
        s->sorted = s->n ? radix_sort(a, a + s->cap * s->rec, s->n, s->rec) : a;
        s->in_memory = 1;
        return SRS_OK;
    }
    int rc = flush_run(s);
    if (rc) return rc;
    size_t fanin = s->mem.bytes / MERGE_BUF;
    if (fanin < 2) fanin = 2;
    s->cur = srs_malloc(s->ctx, (fanin < s->nruns ? fanin : s->nruns) * sizeof *s->cur);
    s->tree = srs_malloc(s->ctx, (fanin < s->nruns ? fanin : s->nruns) * sizeof *s->tree);
    s->head = srs_malloc(s->ctx, (fanin < s->nruns ? fanin : s->nruns) * sizeof *s->head);
    if (!s->cur || !s->tree || !s->head) return sticky(s, SRS_E_NOMEM);
    if ((rc = merge_passes(s, fanin))) return rc;
    return sticky(s, merge_setup(s, 0, s->nruns));
}

int srs_extsort_read(srs_extsort *s, void *buf, size_t cap, size_t *n)
{
    *n = 0;
    if (s->err) return s->err;
    if (!s->finished) return sticky(s, srs_fail(s->ctx, SRS_E_ARG, "sort: read before finish"));
    if (s->in_memory) {
        size_t k = s->n - s->mem_next < cap ? s->n - s->mem_next : cap;
        memcpy(buf, s->sorted + s->mem_next * s->rec, k * s->rec);
        s->mem_next += k;
        *n = k;
        return SRS_OK;
    }
    return sticky(s, merge_pull(s, buf, cap, n));
}

uint64_t srs_extsort_count(const srs_extsort *s) { return s->count; }
uint64_t srs_extsort_disk(const srs_extsort *s) { return s->disk; }

void srs_extsort_free(srs_extsort *s)
{
    if (!s) return;
    srs_ctx *ctx = s->ctx;
    if (s->fd >= 0) close(s->fd);
    srs_store_free(ctx, &s->mem);
    srs_free(ctx, s->run_at);
    srs_free(ctx, s->cur);
    srs_free(ctx, s->tree);
    srs_free(ctx, s->head);
    srs_free(ctx, s);
}
