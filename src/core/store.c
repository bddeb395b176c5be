/* store.c -- working arrays in RAM within a budget, else in unlinked mmapped files. */
#include "core/store.h"

#include "core/residency.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

void srs_store_pool_init(srs_store_pool *pool, uint64_t budget)
{
    memset(pool, 0, sizeof *pool);
    pool->budget = budget;
}

static void empty_store(srs_store *s, srs_store_pool *pool)
{
    s->data = NULL;
    s->bytes = 0;
    s->fd = -1;
    s->view = 0;
    s->pool = pool;
}

static int file_store(srs_ctx *ctx, size_t bytes, srs_store *out)
{
    int fd = srs_temp_fd(ctx);
    if (fd < 0) return SRS_E_IO;
    /* Reserve the blocks now: a full disk must be an error here, not a SIGBUS
     * on some later write through the mapping. */
    int rc = posix_fallocate(fd, 0, (off_t)bytes);
    if (rc == EINVAL || rc == EOPNOTSUPP) rc = ftruncate(fd, (off_t)bytes) ? errno : 0;
    if (rc) {
        close(fd);
        return srs_fail(ctx, SRS_E_IO, "cannot reserve %zu bytes for a temporary file: %s",
                        bytes, strerror(rc));
    }
    void *p = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (p == MAP_FAILED) {
        int e = errno;
        close(fd);
        return srs_fail(ctx, SRS_E_IO, "cannot map a temporary file of %zu bytes: %s", bytes,
                        strerror(e));
    }
    out->data = p;
    out->fd = fd;
    return SRS_OK;
}

/* First touches of fresh memory cost one page fault per 4 KiB page, which on
 * virtual machines dominates a pass over the array: ask for huge pages on
 * the 2 MiB-aligned interior of big blocks (a hint; failure is harmless). */
static void advise_huge(void *p, size_t bytes)
{
#ifdef MADV_HUGEPAGE
    const uintptr_t huge = (uintptr_t)2 << 20;
    uintptr_t lo = ((uintptr_t)p + huge - 1) & ~(huge - 1);
    uintptr_t hi = ((uintptr_t)p + bytes) & ~(huge - 1);
    if (hi > lo) madvise((void *)lo, hi - lo, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

int srs_store_alloc(srs_ctx *ctx, srs_store_pool *pool, size_t bytes, srs_store *out)
{
    empty_store(out, pool);
    if (bytes == 0) return SRS_OK;
    if (!pool->force_file && bytes <= pool->budget && pool->ram_bytes <= pool->budget - bytes) {
        out->data = srs_malloc(ctx, bytes);
        if (!out->data) return SRS_E_NOMEM;
        advise_huge(out->data, bytes);
        out->bytes = bytes;
        pool->ram_bytes += bytes;
        if (pool->ram_bytes > pool->peak_ram) pool->peak_ram = pool->ram_bytes;
        return SRS_OK;
    }
    int rc = file_store(ctx, bytes, out);
    if (!rc && (rc = srs_rss_guard_add(pool->guard, out->data, bytes))) {
        munmap(out->data, bytes);
        close(out->fd);
        empty_store(out, pool);
    }
    if (rc) return rc;
    out->bytes = bytes;
    pool->file_bytes += bytes;
    pool->spills++;
    if (pool->file_bytes > pool->peak_file) pool->peak_file = pool->file_bytes;
    return SRS_OK;
}

int srs_store_alloc_xyz(srs_ctx *ctx, srs_store_pool *pool, uint64_t count, srs_store *out)
{
    size_t bytes;
    if (count > SIZE_MAX / 3 || srs_mul_size((size_t)count * 3, sizeof(double), &bytes)) {
        empty_store(out, pool);
        return srs_fail(ctx, SRS_E_NOMEM, "array of %llu records does not fit in memory",
                        (unsigned long long)count);
    }
    return srs_store_alloc(ctx, pool, bytes, out);
}

int srs_store_resize(srs_ctx *ctx, srs_store *s, size_t bytes)
{
    srs_store t;
    int rc = srs_store_alloc(ctx, s->pool, bytes, &t);
    if (rc) return rc;
    size_t keep = s->bytes < bytes ? s->bytes : bytes, step = (size_t)1 << 20;
    /* either side may be a spilled store: copied in reported steps */
    for (size_t off = 0; s->data && t.data && off < keep; off += step) {
        size_t k = keep - off < step ? keep - off : step;
        memcpy((char *)t.data + off, (char *)s->data + off, k);
        srs_rss_touch(ctx, 2 * k);
    }
    srs_store_free(ctx, s);
    *s = t;
    return SRS_OK;
}

int srs_store_view(srs_ctx *ctx, const srs_store *parent, size_t offset, size_t bytes,
                   srs_store *out)
{
    empty_store(out, parent->pool);
    if (offset > parent->bytes || bytes > parent->bytes - offset)
        return srs_fail(ctx, SRS_E_ARG, "store view [%zu, +%zu) outside a store of %zu bytes",
                        offset, bytes, parent->bytes);
    if (bytes == 0) return SRS_OK;
    out->data = (char *)parent->data + offset;
    out->bytes = bytes;
    out->fd = parent->fd;
    out->view = 1;
    return SRS_OK;
}

size_t srs_store_view_align(size_t offset)
{
    size_t page = (size_t)sysconf(_SC_PAGESIZE), rec = 3 * sizeof(double), a = rec;
    while (a % page) a += rec; /* lcm(record, page): 3 pages of 4 KiB */
    return (offset + a - 1) / a * a;
}

void srs_store_free(srs_ctx *ctx, srs_store *s)
{
    if (!s->data) return;
    if (s->view) {
        empty_store(s, s->pool);
        return;
    }
    if (s->fd >= 0) {
        if (s->pool) srs_rss_guard_remove(s->pool->guard, s->data);
        munmap(s->data, s->bytes);
        close(s->fd);
        if (s->pool) s->pool->file_bytes -= s->bytes;
    } else {
        srs_free(ctx, s->data);
        if (s->pool) s->pool->ram_bytes -= s->bytes;
    }
    empty_store(s, s->pool);
}

void srs_store_drop(srs_store *s, size_t offset, size_t len)
{
    if (s->fd < 0 || !s->data || offset >= s->bytes) return;
    if (len > s->bytes - offset) len = s->bytes - offset;
    size_t page = (size_t)sysconf(_SC_PAGESIZE);
    size_t lo = (offset + page - 1) / page * page;
    size_t hi = (offset + len) / page * page;
    /* the last partial page of a mapping is the store's alone, not a view's */
    if (offset + len == s->bytes && !s->view) hi = (s->bytes + page - 1) / page * page;
    if (hi <= lo) return;
    /* On a shared file mapping MADV_DONTNEED only unmaps: the data stays in
     * the page cache or the file, and the next access faults it back in. */
    if (s->pool) srs_rss_guard_dropped(s->pool->guard, (char *)s->data + lo, hi - lo);
    madvise((char *)s->data + lo, hi - lo, MADV_DONTNEED);
}
