/* util_faults.c -- failing allocator, failing sink, OS-level I/O failures. */
#include "faults.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

/* Block header: keeps the size for the live-byte count, and the user
 * pointer aligned like malloc's. */
typedef union {
    size_t size;
    max_align_t align;
} tf_hdr;

static void *tf_do_alloc(void *opaque, size_t size)
{
    tf_alloc *a = opaque;
    pthread_mutex_lock(&a->lock);
    uint64_t n = ++a->calls;
    int fail = a->fail_at && (n == a->fail_at || (a->sticky && n > a->fail_at));
    if (fail) a->failures++;
    pthread_mutex_unlock(&a->lock);
    if (fail || size > SIZE_MAX - sizeof(tf_hdr)) return NULL;
    tf_hdr *h = malloc(sizeof *h + size);
    if (!h) return NULL;
    h->size = size;
    pthread_mutex_lock(&a->lock);
    a->live_blocks++;
    a->live_bytes += size;
    if (a->live_bytes > a->peak_bytes) a->peak_bytes = a->live_bytes;
    pthread_mutex_unlock(&a->lock);
    return h + 1;
}

static void tf_do_free(void *opaque, void *ptr)
{
    tf_alloc *a = opaque;
    if (!ptr) return;
    tf_hdr *h = (tf_hdr *)ptr - 1;
    pthread_mutex_lock(&a->lock);
    a->live_blocks--;
    a->live_bytes -= h->size;
    pthread_mutex_unlock(&a->lock);
    free(h);
}

void tf_alloc_init(tf_alloc *a)
{
    memset(a, 0, sizeof *a);
    pthread_mutex_init(&a->lock, NULL);
}

void tf_alloc_done(tf_alloc *a) { pthread_mutex_destroy(&a->lock); }

void tf_alloc_arm(tf_alloc *a, uint64_t fail_at, int sticky)
{
    pthread_mutex_lock(&a->lock);
    a->calls = 0;
    a->failures = 0;
    a->fail_at = fail_at;
    a->sticky = sticky;
    pthread_mutex_unlock(&a->lock);
}

srs_allocator tf_allocator(tf_alloc *a)
{
    srs_allocator al = {tf_do_alloc, tf_do_free, a};
    return al;
}

srs_ctx *tf_ctx(tf_alloc *a)
{
    tf_alloc_arm(a, 0, 0);
    srs_allocator al = tf_allocator(a);
    return srs_ctx_create(&al);
}

static int tf_sink_write(void *opaque, const void *buf, size_t len)
{
    tf_sink *s = opaque;
    s->calls++;
    if (s->failed || (s->fail_at && s->calls >= s->fail_at)) {
        s->failed = 1;
        return srs_fail(s->ctx, SRS_E_IO, "injected write failure (write %llu)",
                        (unsigned long long)s->calls);
    }
    srs_sink mem = tu_membuf_sink(&s->buf);
    return mem.write(mem.opaque, buf, len);
}

void tf_sink_arm(tf_sink *s, srs_ctx *ctx, uint64_t fail_at)
{
    s->ctx = ctx;
    s->buf.len = 0;
    s->calls = 0;
    s->fail_at = fail_at;
    s->failed = 0;
}

srs_sink tf_sink_get(tf_sink *s)
{
    srs_sink k = {tf_sink_write, s};
    return k;
}

void tf_sink_done(tf_sink *s) { tu_membuf_free(&s->buf); }

void tf_fsize_limit(uint64_t bytes)
{
    struct rlimit r;
    signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &r);
    r.rlim_cur = (rlim_t)bytes;
    setrlimit(RLIMIT_FSIZE, &r);
}

void tf_fsize_unlimit(void)
{
    struct rlimit r;
    getrlimit(RLIMIT_FSIZE, &r);
    r.rlim_cur = r.rlim_max;
    setrlimit(RLIMIT_FSIZE, &r);
}

static char *tf_saved_tmpdir;
static int tf_had_tmpdir;

void tf_tmpdir_gone(void)
{
    const char *old = getenv("TMPDIR");
    tf_had_tmpdir = old != NULL;
    free(tf_saved_tmpdir);
    tf_saved_tmpdir = old ? strdup(old) : NULL;
    char dir[] = "/tmp/srs-gone-XXXXXX";
    if (mkdtemp(dir)) rmdir(dir);
    setenv("TMPDIR", dir, 1);
}

void tf_tmpdir_restore(void)
{
    if (tf_had_tmpdir && tf_saved_tmpdir) setenv("TMPDIR", tf_saved_tmpdir, 1);
    else unsetenv("TMPDIR");
    free(tf_saved_tmpdir);
    tf_saved_tmpdir = NULL;
}

int tf_pipe_with(const void *data, size_t len)
{
    int p[2];
    if (pipe(p) != 0) return -1;
    if (len > 65536 && fcntl(p[1], F_SETPIPE_SZ, (int)len) < (int)len) {
        close(p[0]);
        close(p[1]);
        return -1;
    }
    const char *c = data;
    for (size_t at = 0; at < len;) {
        ssize_t k = write(p[1], c + at, len - at);
        if (k <= 0) {
            close(p[0]);
            close(p[1]);
            return -1;
        }
        at += (size_t)k;
    }
    close(p[1]);
    return p[0];
}
