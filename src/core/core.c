/* core.c -- the context, allocator wrappers and error strings. */
#include "core/core.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <fcntl.h>
#include <unistd.h>

static void *default_alloc(void *opaque, size_t size)
{
    (void)opaque;
    return malloc(size);
}

static void default_free(void *opaque, void *ptr)
{
    (void)opaque;
    free(ptr);
}

static const struct {
    const char *name;
    const char *text;
} error_table[SRS_E__COUNT] = {
    [SRS_OK] = {"SRS_OK", "no error"},
    [SRS_E_GENERIC] = {"SRS_E_GENERIC", "unspecified failure"},
    [SRS_E_NOMEM] = {"SRS_E_NOMEM", "out of memory"},
    [SRS_E_IO] = {"SRS_E_IO", "input/output error"},
    [SRS_E_FORMAT] = {"SRS_E_FORMAT", "malformed container"},
    [SRS_E_CHECKSUM] = {"SRS_E_CHECKSUM", "checksum mismatch"},
    [SRS_E_TRUNCATED] = {"SRS_E_TRUNCATED", "input is truncated"},
    [SRS_E_LIMIT] = {"SRS_E_LIMIT", "a size exceeds a configured limit"},
    [SRS_E_PARSE] = {"SRS_E_PARSE", "malformed mesh file"},
    [SRS_E_TOPOLOGY] = {"SRS_E_TOPOLOGY", "invalid mesh topology"},
    [SRS_E_NOT_SEMIREGULAR] = {"SRS_E_NOT_SEMIREGULAR", "mesh has no subdivision connectivity"},
    [SRS_E_ARG] = {"SRS_E_ARG", "invalid argument"},
    [SRS_E_UNSUPPORTED] = {"SRS_E_UNSUPPORTED", "unsupported feature or version"},
    [SRS_E_COMPRESSION] = {"SRS_E_COMPRESSION", "compression or decompression failed"},
    [SRS_E_KIND] = {"SRS_E_KIND", "wrong kind of file for this operation"},
};

const char *srs_error_name(int code)
{
    if (code < 0 || code >= SRS_E__COUNT) return "SRS_E_UNKNOWN";
    return error_table[code].name;
}

const char *srs_error_string(int code)
{
    if (code < 0 || code >= SRS_E__COUNT) return "unknown error code";
    return error_table[code].text;
}

srs_ctx *srs_ctx_create(const srs_allocator *alloc)
{
    srs_allocator a = {default_alloc, default_free, NULL};
    if (alloc && alloc->alloc && alloc->free) a = *alloc;
    srs_ctx *ctx = a.alloc(a.opaque, sizeof *ctx);
    if (!ctx) return NULL;
    memset(ctx, 0, sizeof *ctx);
    ctx->alloc = a;
    ctx->limits.max_vertices = (uint64_t)1 << 34;
    ctx->limits.max_levels = 16;
    ctx->limits.max_base_faces = (uint32_t)1 << 28;
    ctx->limits.mem_budget = (uint64_t)256 << 20;
    ctx->limits.max_input_bytes = (uint64_t)1 << 34;
    ctx->threads = 1;
    return ctx;
}

void srs_ctx_free(srs_ctx *ctx)
{
    if (!ctx) return;
    srs_allocator a = ctx->alloc;
    a.free(a.opaque, ctx);
}

srs_limits srs_ctx_limits(const srs_ctx *ctx) { return ctx->limits; }
void srs_ctx_set_limits(srs_ctx *ctx, const srs_limits *limits) { ctx->limits = *limits; }
void srs_ctx_set_threads(srs_ctx *ctx, int threads) { ctx->threads = threads < 1 ? 1 : threads; }
int srs_ctx_threads(const srs_ctx *ctx) { return ctx->threads; }
const char *srs_ctx_message(const srs_ctx *ctx) { return ctx->msg; }
int srs_ctx_error(const srs_ctx *ctx) { return ctx->err; }
void srs_ctx_set_progress(srs_ctx *ctx, srs_progress_fn fn, void *opaque)
{
    ctx->progress = fn;
    ctx->progress_opaque = fn ? opaque : NULL;
}

void srs_meter_begin(srs_meter *m, srs_ctx *ctx, const char *stage, uint64_t total)
{
    *m = (srs_meter){.ctx = ctx, .stage = stage, .total = total, .done = 0, .next = total / 128 + 1, .shown = 0};
    srs_progress(ctx, stage, 0, total);
}

void srs_meter_at(srs_meter *m, uint64_t done)
{
    if (done > m->total) done = m->total;
    if (done <= m->done) return;
    m->done = done;
    if (done < m->next && done < m->total) return;
    m->next = done + m->total / 128 + 1;
    m->shown = done;
    srs_progress(m->ctx, m->stage, done, m->total);
}

void srs_meter_add(srs_meter *m, uint64_t units)
{
    srs_meter_at(m, m->done + (units < m->total - m->done ? units : m->total - m->done));
}

void srs_meter_end(srs_meter *m)
{
    m->done = m->total;
    if (m->shown == m->total) return; /* the last step was the end */
    m->shown = m->total;
    srs_progress(m->ctx, m->stage, m->total, m->total);
}

struct srs_progress_span srs_progress_span(srs_ctx *ctx, srs_meter *m, uint64_t from, uint64_t to)
{
    struct srs_progress_span outer = ctx->span;
    ctx->span.m = m;
    ctx->span.from = from;
    ctx->span.to = to < from ? from : to;
    return outer;
}

void srs_progress_span_end(srs_ctx *ctx, struct srs_progress_span outer) { ctx->span = outer; }

void srs_progress_within(srs_ctx *ctx, uint64_t k, uint64_t n)
{
    srs_meter *m = ctx->span.m;
    if (!m || !n) return;
    uint64_t w = ctx->span.to - ctx->span.from;
    srs_meter_at(m, ctx->span.from + (uint64_t)((double)w * (k < n ? k : n) / n));
}

void *srs_malloc(srs_ctx *ctx, size_t size)
{
    void *p = ctx->alloc.alloc(ctx->alloc.opaque, size ? size : 1);
    if (!p) srs_fail(ctx, SRS_E_NOMEM, "out of memory (%zu bytes)", size);
    return p;
}

void *srs_calloc(srs_ctx *ctx, size_t count, size_t size)
{
    size_t bytes;
    if (srs_mul_size(count, size, &bytes)) {
        srs_fail(ctx, SRS_E_NOMEM, "allocation size overflows (%zu x %zu)", count, size);
        return NULL;
    }
    void *p = srs_malloc(ctx, bytes);
    if (p) memset(p, 0, bytes);
    return p;
}

void *srs_realloc(srs_ctx *ctx, void *ptr, size_t old_size, size_t new_size)
{
    void *p = srs_malloc(ctx, new_size);
    if (!p) return NULL;
    if (ptr) memcpy(p, ptr, old_size < new_size ? old_size : new_size);
    srs_free(ctx, ptr);
    return p;
}

void srs_free(srs_ctx *ctx, void *ptr)
{
    if (ptr) ctx->alloc.free(ctx->alloc.opaque, ptr);
}

static int fail_v(srs_ctx *ctx, int code, const char *fmt, va_list ap)
{
    ctx->err = code;
    vsnprintf(ctx->msg, sizeof ctx->msg, fmt, ap);
    return code;
}

int srs_fail(srs_ctx *ctx, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fail_v(ctx, code, fmt, ap);
    va_end(ap);
    return code;
}

int srs_fail_keep(srs_ctx *ctx, int code, const char *fmt, ...)
{
    if (ctx->err == code && ctx->msg[0]) return code;
    va_list ap;
    va_start(ap, fmt);
    fail_v(ctx, code, fmt, ap);
    va_end(ap);
    return code;
}

void srs_clear_error(srs_ctx *ctx)
{
    ctx->err = SRS_OK;
    ctx->msg[0] = '\0';
}

int srs_fd_sink_write(void *opaque, const void *buf, size_t len)
{
    srs_fd_sink *s = opaque;
    int e = srs_io_write_full(s->fd, buf, len, SRS_IO_SEQUENTIAL);
    if (e) return srs_fail(s->ctx, SRS_E_IO, "write failed: %s", e > 0 ? strerror(e) : "no progress");
    s->written += len;
    return SRS_OK;
}

/* The one transfer loop of srs_io_write_full / srs_io_read_full. */
static int io_full(int fd, char *p, size_t n, uint64_t at, int writing)
{
    while (n > 0) {
        int seq = at == SRS_IO_SEQUENTIAL;
        ssize_t k = writing ? (seq ? write(fd, p, n) : pwrite(fd, p, n, (off_t)at))
                            : (seq ? read(fd, p, n) : pread(fd, p, n, (off_t)at));
        if (k < 0 && errno == EINTR) continue;
        if (k < 0) return errno;
        if (k == 0) return -1;
        p += k;
        n -= (size_t)k;
        if (!seq) at += (uint64_t)k;
    }
    return 0;
}

/* the loop does not write through p when writing */
int srs_io_write_full(int fd, const void *buf, size_t n, uint64_t at) { return io_full(fd, (char *)buf, n, at, 1); }

int srs_io_read_full(int fd, void *buf, size_t n, uint64_t at) { return io_full(fd, buf, n, at, 0); }

int srs_temp_fd(srs_ctx *ctx)
{
    const char *dir = getenv("TMPDIR");
    if (!dir || !*dir) dir = "/tmp";
#ifdef O_TMPFILE
    int fd = open(dir, O_TMPFILE | O_RDWR | O_EXCL | O_CLOEXEC, 0600);
    if (fd >= 0) return fd;
    /* file systems without O_TMPFILE fall through to mkstemp */
#endif
    char path[4096];
    if ((size_t)snprintf(path, sizeof path, "%s/srstream-XXXXXX", dir) >= sizeof path) {
        srs_fail(ctx, SRS_E_IO, "TMPDIR path too long");
        return -1;
    }
    int t = mkstemp(path);
    if (t < 0) {
        srs_fail(ctx, SRS_E_IO, "cannot create a temporary file in '%s': %s", dir, strerror(errno));
        return -1;
    }
    unlink(path);
    return t;
}
