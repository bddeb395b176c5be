/* api_io.c -- public input/output descriptors: bytes, containers and sinks. */
#include "api/api_io.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

enum { IO_CHUNK = 1 << 16 };

/* ---- constructors --------------------------------------------------------- */

/* Designated initializers: every field not named is zero (flags, data). */
srs_input srs_input_path(const char *path)
{
    return (srs_input){.type = SRS_INPUT_PATH, .path = path, .fd = -1};
}

srs_input srs_input_fd(int fd)
{
    return (srs_input){.type = SRS_INPUT_FD, .fd = fd};
}

srs_input srs_input_memory(const void *data, size_t size)
{
    return (srs_input){.type = SRS_INPUT_MEMORY, .fd = -1, .data = data, .size = size};
}

srs_input srs_input_callbacks(int64_t (*read_fn)(void *opaque, void *buf, size_t len),
                              int (*seek_fn)(void *opaque, uint64_t offset), void *opaque)
{
    return (srs_input){.type = SRS_INPUT_CALLBACK, .fd = -1, .read = read_fn, .seek = seek_fn, .opaque = opaque};
}

srs_output srs_output_path(const char *path)
{
    return (srs_output){.type = SRS_OUTPUT_PATH, .path = path, .fd = -1};
}

srs_output srs_output_fd(int fd)
{
    return (srs_output){.type = SRS_OUTPUT_FD, .fd = fd};
}

srs_output srs_output_buffer(void *buffer, size_t capacity)
{
    return (srs_output){.type = SRS_OUTPUT_BUFFER, .fd = -1, .buffer = buffer, .capacity = capacity};
}

srs_output srs_output_dynamic(void)
{
    return (srs_output){.type = SRS_OUTPUT_DYNAMIC, .fd = -1};
}

srs_output srs_output_callback(int (*write_fn)(void *opaque, const void *buf, size_t len),
                               void *opaque)
{
    return (srs_output){.type = SRS_OUTPUT_CALLBACK, .fd = -1, .write = write_fn, .opaque = opaque};
}

void srs_output_free(srs_ctx *ctx, srs_output *out)
{
    if (!ctx || !out || out->type != SRS_OUTPUT_DYNAMIC) return;
    srs_free(ctx, out->data);
    out->data = NULL;
    out->size = 0;
    out->data_capacity = 0;
}

/* ---- validation ----------------------------------------------------------- */

const char *srs_input_name(const srs_input *in, char buf[32])
{
    switch ((int)in->type) {
    case SRS_INPUT_PATH: return in->path;
    case SRS_INPUT_FD: snprintf(buf, 32, "<fd %d>", in->fd); return buf;
    case SRS_INPUT_MEMORY: return "<memory>";
    case SRS_INPUT_READER: return srs_input_name(&((const srs_reader *)in->opaque)->in, buf);
    default: return "<callback>";
    }
}

int srs_input_check(srs_ctx *ctx, const srs_input *in)
{
    if (!in) return srs_fail(ctx, SRS_E_ARG, "input descriptor is NULL");
    switch ((int)in->type) {
    case SRS_INPUT_PATH:
        if (!in->path || !in->path[0]) return srs_fail(ctx, SRS_E_ARG, "input path is NULL or empty");
        return SRS_OK;
    case SRS_INPUT_FD:
        if (in->fd < 0) return srs_fail(ctx, SRS_E_ARG, "input fd %d is negative", in->fd);
        return SRS_OK;
    case SRS_INPUT_MEMORY:
        if (!in->data && in->size) return srs_fail(ctx, SRS_E_ARG, "input memory is NULL with size %zu", in->size);
        return SRS_OK;
    case SRS_INPUT_CALLBACK:
        if (!in->read) return srs_fail(ctx, SRS_E_ARG, "input callback descriptor has no read function");
        return SRS_OK;
    case SRS_INPUT_READER:
        if (!in->opaque) return srs_fail(ctx, SRS_E_ARG, "input reader is NULL");
        return SRS_OK;
    default:
        return srs_fail(ctx, SRS_E_ARG, "input descriptor has unknown type %d (use srs_input_*())", (int)in->type);
    }
}

int srs_output_check(srs_ctx *ctx, const srs_output *out)
{
    if (!out) return srs_fail(ctx, SRS_E_ARG, "output descriptor is NULL");
    switch (out->type) {
    case SRS_OUTPUT_PATH:
        if (!out->path || !out->path[0]) return srs_fail(ctx, SRS_E_ARG, "output path is NULL or empty");
        return SRS_OK;
    case SRS_OUTPUT_FD:
        if (out->fd < 0) return srs_fail(ctx, SRS_E_ARG, "output fd %d is negative", out->fd);
        return SRS_OK;
    case SRS_OUTPUT_BUFFER:
        if (!out->buffer && out->capacity)
            return srs_fail(ctx, SRS_E_ARG, "output buffer is NULL with capacity %zu", out->capacity);
        return SRS_OK;
    case SRS_OUTPUT_DYNAMIC:
        if (out->data)
            return srs_fail(ctx, SRS_E_ARG, "dynamic output still holds %zu bytes: srs_output_free() it first", out->size);
        return SRS_OK;
    case SRS_OUTPUT_CALLBACK:
        if (!out->write) return srs_fail(ctx, SRS_E_ARG, "output callback descriptor has no write function");
        return SRS_OK;
    default:
        return srs_fail(ctx, SRS_E_ARG, "output descriptor has unknown type %d (use srs_output_*())", (int)out->type);
    }
}

/* ---- reading -------------------------------------------------------------- */

/* Every kind of sequential source behind one signature: bytes read, 0 at
 * the end, negative on error (errno set for fds). */
typedef int64_t (*reader_fn)(void *opaque, void *buf, size_t len);

/* A descriptor read from its current position (pipes, sockets), or with
 * pread from `at` (regular files under SRS_INPUT_NO_MAP: offset 0, like a
 * mapping, and independent of the descriptor's position). */
typedef struct {
    int fd;
    int positional;
    uint64_t at;
} fd_source;

static int64_t fd_reader(void *opaque, void *buf, size_t len)
{
    fd_source *s = opaque;
    for (;;) {
        ssize_t k = s->positional ? pread(s->fd, buf, len, (off_t)s->at) : read(s->fd, buf, len);
        if (k >= 0 || errno != EINTR) {
            if (k > 0) s->at += (uint64_t)k;
            return (int64_t)k;
        }
    }
}

/* A sequential source: the caller's callbacks or a descriptor. */
typedef struct {
    reader_fn read;
    void *opaque;
    fd_source fd;
} source;

static void source_fd(source *src, int fd, int positional)
{
    src->fd.fd = fd;
    src->fd.positional = positional;
    src->fd.at = 0;
    src->read = fd_reader;
    src->opaque = &src->fd;
}

static void source_callback(source *src, const srs_input *in)
{
    src->read = in->read;
    src->opaque = in->opaque;
}

static int read_failed(srs_ctx *ctx, const srs_input *in, int64_t k, uint64_t at)
{
    char nb[32];
    if (in->type == SRS_INPUT_CALLBACK)
        return srs_fail(ctx, SRS_E_IO, "input read callback failed (returned %lld) at byte %llu",
                        (long long)k, (unsigned long long)at);
    return srs_fail(ctx, SRS_E_IO, "%s: read failed at byte %llu: %s", srs_input_name(in, nb),
                    (unsigned long long)at, strerror(errno));
}

/* SRS_E_LIMIT when a copy of n bytes would exceed max_input_bytes. */
static int check_input_size(srs_ctx *ctx, const srs_input *in, uint64_t n)
{
    uint64_t lim = ctx->limits.max_input_bytes;
    if (!lim || n <= lim) return SRS_OK;
    char nb[32];
    return srs_fail(ctx, SRS_E_LIMIT, "%s: input exceeds the limit of %llu bytes (max_input_bytes)",
                    srs_input_name(in, nb), (unsigned long long)lim);
}

/* One chunk from src into buf[0..cap): its length in *k (0 = the end), or an
 * error when the source fails or the input passes max_input_bytes after
 * `at` bytes. Never asks for more than one byte past the limit. */
static int read_chunk(srs_ctx *ctx, const srs_input *in, source *src, void *buf, size_t cap, uint64_t at,
                      size_t *k)
{
    uint64_t lim = ctx->limits.max_input_bytes;
    if (lim && lim - at < cap) cap = (size_t)(lim - at) + 1; /* at <= lim here */
    int64_t r = src->read(src->opaque, buf, cap);
    if (r < 0 || (uint64_t)r > cap) return read_failed(ctx, in, r, at);
    *k = (size_t)r;
    return check_input_size(ctx, in, at + (uint64_t)r);
}

static int rewind_callback(srs_ctx *ctx, const srs_input *in)
{
    if (in->type != SRS_INPUT_CALLBACK || !in->seek) return SRS_OK;
    if (in->seek(in->opaque, 0) != 0)
        return srs_fail(ctx, SRS_E_IO, "input seek callback failed (to offset 0)");
    return SRS_OK;
}

/* Reads to the end into a buffer grown by doubling from `hint` bytes (the
 * size when it is known), never beyond max_input_bytes + 1 (the byte that
 * shows an input too long). */
static int read_all(srs_ctx *ctx, const srs_input *in, source *src, size_t hint, srs_in_bytes *b)
{
    uint64_t lim = ctx->limits.max_input_bytes;
    size_t cap = hint >= IO_CHUNK && hint < SIZE_MAX ? hint + 1 : IO_CHUNK, len = 0;
    if (lim && lim < SIZE_MAX && cap > lim + 1) cap = (size_t)lim + 1;
    unsigned char *buf = srs_malloc(ctx, cap);
    if (!buf) return SRS_E_NOMEM;
    for (;;) {
        if (len == cap) {
            if (cap > SIZE_MAX / 2) { srs_free(ctx, buf); return srs_fail(ctx, SRS_E_LIMIT, "input larger than memory can hold"); }
            size_t grow = cap * 2;
            if (lim && lim < SIZE_MAX && grow > lim + 1) grow = (size_t)lim + 1; /* > len: len <= lim */
            unsigned char *nb = srs_realloc(ctx, buf, len, grow);
            if (!nb) { srs_free(ctx, buf); return SRS_E_NOMEM; }
            buf = nb;
            cap = grow;
        }
        size_t k;
        int rc = read_chunk(ctx, in, src, buf + len, cap - len, len, &k);
        if (rc) { srs_free(ctx, buf); return rc; }
        if (k == 0) break;
        len += k;
    }
    b->data = b->heap = buf;
    b->len = len;
    return SRS_OK;
}

static int no_map(const srs_input *in) { return (in->flags & SRS_INPUT_NO_MAP) != 0; }

/* A regular file is mapped whole (as container opening does), or under
 * SRS_INPUT_NO_MAP read whole with pread; anything else is read from its
 * current position. */
static int load_fd(srs_ctx *ctx, const srs_input *in, int fd, srs_in_bytes *b)
{
    char nb[32];
    struct stat st;
    source src;
    if (fstat(fd, &st) != 0)
        return srs_fail(ctx, SRS_E_IO, "%s: cannot stat: %s", srs_input_name(in, nb), strerror(errno));
    int regular = S_ISREG(st.st_mode);
    if (!regular || no_map(in)) {
        source_fd(&src, fd, regular);
        uint64_t size = regular ? (uint64_t)st.st_size : 0;
        int rc = check_input_size(ctx, in, size);
        return rc ? rc : read_all(ctx, in, &src, size < SIZE_MAX ? (size_t)size : 0, b);
    }
    if ((uint64_t)st.st_size > SIZE_MAX)
        return srs_fail(ctx, SRS_E_LIMIT, "%s: too large to map", srs_input_name(in, nb));
    if (st.st_size == 0) {
        b->data = "";
        return SRS_OK;
    }
    void *p = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED)
        return srs_fail(ctx, SRS_E_IO, "%s: cannot map: %s", srs_input_name(in, nb), strerror(errno));
    b->data = b->map = p;
    b->len = (size_t)st.st_size;
    return SRS_OK;
}

int srs_in_bytes_load(srs_ctx *ctx, const srs_input *in, srs_in_bytes *b)
{
    memset(b, 0, sizeof *b);
    switch ((int)in->type) {
    case SRS_INPUT_PATH: {
        int fd = open(in->path, O_RDONLY | O_CLOEXEC);
        if (fd < 0) return srs_fail(ctx, SRS_E_IO, "cannot open '%s': %s", in->path, strerror(errno));
        int rc = load_fd(ctx, in, fd, b);
        close(fd);
        return rc;
    }
    case SRS_INPUT_FD: return load_fd(ctx, in, in->fd, b);
    case SRS_INPUT_MEMORY:
        b->data = in->size ? in->data : "";
        b->len = in->size;
        return SRS_OK;
    case SRS_INPUT_READER: {
        const void *addr;
        srs_file_mapping(((const srs_reader *)in->opaque)->f, &addr, &b->len);
        b->data = b->len ? addr : "";
        return SRS_OK;
    }
    default: {
        source src;
        source_callback(&src, in);
        int rc = rewind_callback(ctx, in);
        return rc ? rc : read_all(ctx, in, &src, 0, b);
    }
    }
}

int srs_in_bytes_load_spooled(srs_ctx *ctx, const srs_input *in, srs_in_bytes *b)
{
    struct stat st;
    if (in->type != SRS_INPUT_FD || fstat(in->fd, &st) != 0 || S_ISREG(st.st_mode)) return srs_in_bytes_load(ctx, in, b);
    memset(b, 0, sizeof *b);
    const void *map;
    char nb[32];
    int rc = srs_mesh_spool_fd(ctx, in->fd, srs_input_name(in, nb), ctx->limits.max_input_bytes, &map, &b->len);
    if (rc) return rc;
    b->data = map;
    b->map = b->len ? (void *)map : NULL;
    b->spooled = 1;
    return SRS_OK;
}

void srs_in_bytes_release(srs_ctx *ctx, srs_in_bytes *b)
{
    if (b->map) munmap(b->map, b->len);
    srs_free(ctx, b->heap);
    memset(b, 0, sizeof *b);
}

/* ---- containers that are not the caller's mapped file ---------------------- */

static int write_fd_all(srs_ctx *ctx, int fd, const void *data, size_t len)
{
    srs_fd_sink s = {ctx, fd, 0};
    return srs_fd_sink_write(&s, data, len);
}

/* Copies src to its end into a temporary file (unlinked from the start, so
 * that no exit path leaves it behind), bounded by max_input_bytes. */
static int spool_source(srs_ctx *ctx, const srs_input *in, source *src, int fd)
{
    unsigned char *buf = srs_malloc(ctx, IO_CHUNK);
    if (!buf) return SRS_E_NOMEM;
    int rc = SRS_OK;
    for (uint64_t at = 0;;) {
        size_t k;
        if ((rc = read_chunk(ctx, in, src, buf, IO_CHUNK, at, &k)) || k == 0) break;
        if ((rc = write_fd_all(ctx, fd, buf, k))) break;
        at += k;
    }
    srs_free(ctx, buf);
    return rc;
}

/* Opens a container from bytes (data, len) or, with data NULL, from src,
 * through a temporary file: containers are mapped, so they need a file. */
static int open_spooled(srs_ctx *ctx, const srs_input *in, const void *data, size_t len, source *src,
                        srs_file **out)
{
    int rc = data ? check_input_size(ctx, in, len) : SRS_OK;
    if (rc) return rc;
    int fd = srs_temp_fd(ctx);
    if (fd < 0) return srs_ctx_error(ctx);
    rc = data ? write_fd_all(ctx, fd, data, len) : spool_source(ctx, in, src, fd);
    if (!rc) rc = srs_file_open_fd(ctx, fd, out);
    close(fd); /* the mapping keeps the unlinked file alive */
    return rc;
}

/* A descriptor: mapped when it is a regular file (copied first under
 * SRS_INPUT_NO_MAP), spooled by the container reader otherwise. */
static int open_fd(srs_ctx *ctx, const srs_input *in, int fd, srs_file **out)
{
    struct stat st;
    if (!no_map(in) || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return srs_file_open_fd(ctx, fd, out);
    source src;
    source_fd(&src, fd, 1);
    return open_spooled(ctx, in, NULL, 0, &src, out);
}

static int open_path_copied(srs_ctx *ctx, const srs_input *in, srs_file **out)
{
    int fd = open(in->path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return srs_fail(ctx, SRS_E_IO, "cannot open '%s': %s", in->path, strerror(errno));
    int rc = open_fd(ctx, in, fd, out);
    close(fd);
    if (rc && !strstr(ctx->msg, in->path)) {
        char msg[sizeof ctx->msg];
        memcpy(msg, ctx->msg, sizeof msg);
        srs_fail(ctx, rc, "%s: %s", in->path, msg);
    }
    return rc;
}

int srs_in_copied(const srs_input *in)
{
    if (in->type == SRS_INPUT_READER) return ((const srs_reader *)in->opaque)->copied;
    return in->type == SRS_INPUT_MEMORY || in->type == SRS_INPUT_CALLBACK || no_map(in);
}

int srs_in_open_file(srs_ctx *ctx, const srs_input *in, const srs_in_bytes *have, srs_file **out)
{
    *out = NULL;
    /* bytes already read (a drained pipe or callback, a copied file) cannot
     * or need not be read again; they passed max_input_bytes then */
    if (have && (have->heap || have->spooled)) return open_spooled(ctx, in, have->data, have->len, NULL, out);
    switch ((int)in->type) {
    case SRS_INPUT_PATH:
        return no_map(in) ? open_path_copied(ctx, in, out) : srs_file_open_path(ctx, in->path, out);
    case SRS_INPUT_FD: return open_fd(ctx, in, in->fd, out);
    case SRS_INPUT_MEMORY: return open_spooled(ctx, in, in->size ? in->data : "", in->size, NULL, out);
    case SRS_INPUT_READER: {
        const srs_reader *r = in->opaque;
        if (r->reopen) return srs_in_open_file(ctx, &r->in, NULL, out);
        /* a pipe or callback cannot be read twice: the reader's own copy is */
        const void *addr;
        size_t len;
        srs_file_mapping(r->f, &addr, &len);
        return open_spooled(ctx, in, addr, len, NULL, out);
    }
    default: {
        source src;
        source_callback(&src, in);
        int rc = rewind_callback(ctx, in);
        return rc ? rc : open_spooled(ctx, in, NULL, 0, &src, out);
    }
    }
}

/* ---- outputs -------------------------------------------------------------- */

static int out_write(void *opaque, const void *buf, size_t len)
{
    srs_out_state *st = opaque;
    srs_output *o = st->out;
    if (len == 0) return SRS_OK;
    if (len > SIZE_MAX - o->size) return srs_fail(st->ctx, SRS_E_LIMIT, "output larger than memory can address");
    switch (o->type) {
    case SRS_OUTPUT_PATH:
    case SRS_OUTPUT_FD: {
        int rc = write_fd_all(st->ctx, st->fd, buf, len);
        if (rc) {
            char why[sizeof st->ctx->msg];
            memcpy(why, st->ctx->msg, sizeof why);
            return srs_fail(st->ctx, rc, "%s: %s (after %zu bytes of output)",
                            o->type == SRS_OUTPUT_PATH ? o->path : "output fd", why, o->size);
        }
        break;
    }
    case SRS_OUTPUT_BUFFER:
        if (len > o->capacity - o->size)
            return srs_fail(st->ctx, SRS_E_LIMIT, "output needs more than the caller's buffer of %zu bytes",
                            o->capacity);
        memcpy((unsigned char *)o->buffer + o->size, buf, len);
        break;
    case SRS_OUTPUT_DYNAMIC:
        if (len > o->data_capacity - o->size) {
            size_t cap = o->data_capacity ? o->data_capacity : IO_CHUNK;
            while (cap - o->size < len) {
                if (cap > SIZE_MAX / 2) return srs_fail(st->ctx, SRS_E_LIMIT, "output larger than memory can hold");
                cap *= 2;
            }
            void *p = srs_realloc(st->ctx, o->data, o->size, cap);
            if (!p) return SRS_E_NOMEM;
            o->data = p;
            o->data_capacity = cap;
        }
        memcpy((unsigned char *)o->data + o->size, buf, len);
        break;
    default: {
        int r = o->write(o->opaque, buf, len);
        if (r != 0)
            return srs_fail(st->ctx, SRS_E_IO, "output write callback failed (returned %d) after %zu bytes",
                            r, o->size);
    }
    }
    o->size += len;
    return SRS_OK;
}

/* ---- committed output files ------------------------------------------------ */

struct srs_commit_s {
    srs_ctx *ctx;
    int fd;
    char *path;
    char *tmp;
};

/* "<path>.tmp-<random>", created exclusively with mode 0666 so that the
 * umask applies (umask() itself cannot be read thread-safely). */
int srs_commit_open(srs_ctx *ctx, const char *path, srs_commit **out)
{
    if (!ctx) return SRS_E_ARG;
    if (!out) return srs_fail(ctx, SRS_E_ARG, "commit handle pointer is NULL");
    *out = NULL;
    if (!path || !path[0]) return srs_fail(ctx, SRS_E_ARG, "output path is NULL or empty");
    size_t n = strlen(path);
    srs_commit *c = srs_malloc(ctx, sizeof *c);
    char *mem = c ? srs_malloc(ctx, 2 * n + 33) : NULL;
    if (!mem) {
        srs_free(ctx, c);
        return SRS_E_NOMEM;
    }
    c->ctx = ctx;
    c->path = mem;
    c->tmp = mem + n + 1;
    memcpy(c->path, path, n + 1);
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t x = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 32) ^ (uint64_t)(uintptr_t)c ^
                 ((uint64_t)getpid() << 16);
    for (int tries = 0; tries < 100; tries++) {
        x += 0x9e3779b97f4a7c15ull;
        uint64_t z = (x ^ (x >> 31)) * 0xbf58476d1ce4e5b9ull;
        snprintf(c->tmp, n + 32, "%s.tmp-%012llx", path, (unsigned long long)(z >> 16));
        c->fd = open(c->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (c->fd >= 0) {
            *out = c;
            return SRS_OK;
        }
        if (errno != EEXIST) break;
    }
    int e = errno;
    srs_free(ctx, mem);
    srs_free(ctx, c);
    srs_fail(ctx, SRS_E_IO, "cannot create '%s': %s", path, strerror(e));
    errno = e;
    return SRS_E_IO;
}

int srs_commit_fd(const srs_commit *c) { return c ? c->fd : -1; }

const char *srs_commit_temp_path(const srs_commit *c) { return c ? c->tmp : NULL; }

static void commit_free(srs_commit *c)
{
    srs_ctx *ctx = c->ctx;
    srs_free(ctx, c->path);
    srs_free(ctx, c);
}

int srs_commit_finish(srs_commit *c)
{
    if (!c) return SRS_E_ARG;
    srs_ctx *ctx = c->ctx;
    int rc = SRS_OK, e = 0;
    /* EINVAL: the file system cannot sync (a pipe-like special file) */
    if (fsync(c->fd) != 0 && errno != EINVAL) {
        e = errno;
        rc = srs_fail(ctx, SRS_E_IO, "cannot write '%s': %s", c->path, strerror(e));
    }
    if (close(c->fd) != 0 && !rc) {
        e = errno;
        rc = srs_fail(ctx, SRS_E_IO, "cannot write '%s': %s", c->path, strerror(e));
    }
    if (!rc && rename(c->tmp, c->path) != 0) {
        e = errno;
        rc = srs_fail(ctx, SRS_E_IO, "cannot rename '%s' to '%s': %s", c->tmp, c->path, strerror(e));
    }
    if (rc) unlink(c->tmp);
    commit_free(c);
    if (rc) errno = e;
    return rc;
}

void srs_commit_abort(srs_commit *c)
{
    if (!c) return;
    int e = errno;
    close(c->fd);
    unlink(c->tmp);
    commit_free(c);
    errno = e;
}

int srs_out_begin(srs_ctx *ctx, srs_output *out, srs_out_state *st, srs_sink *sink)
{
    memset(st, 0, sizeof *st);
    st->ctx = ctx;
    st->out = out;
    st->fd = -1;
    int rc = srs_output_check(ctx, out);
    if (rc) return rc;
    out->size = 0;
    if (out->type == SRS_OUTPUT_FD) st->fd = out->fd;
    if (out->type == SRS_OUTPUT_PATH) {
        if ((rc = srs_commit_open(ctx, out->path, &st->commit))) return rc;
        st->fd = srs_commit_fd(st->commit);
    }
    sink->write = out_write;
    sink->opaque = st;
    return SRS_OK;
}

int srs_out_end(srs_out_state *st, int rc)
{
    srs_output *o = st->out;
    if (!o) return rc;
    if (o->type == SRS_OUTPUT_PATH && st->commit) {
        if (rc) srs_commit_abort(st->commit);
        else rc = srs_commit_finish(st->commit);
        st->commit = NULL;
    }
    if (rc && o->type == SRS_OUTPUT_DYNAMIC) srs_output_free(st->ctx, o);
    st->out = NULL;
    return rc;
}
