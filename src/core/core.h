/*
 * core.h -- what every module of libsrstream shares: the context, the
 * allocator wrappers and error reporting. Internal; not installed.
 */
#ifndef SRS_CORE_H
#define SRS_CORE_H

#include "srstream.h"
#include <stdarg.h>
#include <stdint.h>
#include <stddef.h>

#define SRS_NONE UINT32_MAX

/* Most subdivision levels of any mesh, file or computation: 2^30 segments
 * per base edge keep grid coordinates and their sums in 32 bits. */
#define SRS_MAX_LEVELS 30

/* Switches of the library's tests (testing.h); all 0 in every other run. */
struct srs_testing {
    int force_spill;
    int rss_checks_only;
};

struct srs_ctx_s {
    srs_allocator alloc;
    srs_limits limits;
    int threads;
    int err;
    char msg[1024]; /* room for a reason and what to do next, whole */
    srs_progress_fn progress;
    void *progress_opaque;
    struct srs_ranks *ranks; /* distributed run (ranks.h); NULL: one process */
    struct srs_rss_guard *rss; /* resident-set guard of the running operation (residency.h) */
    struct srs_testing testing;
    struct srs_progress_span {
        struct srs_meter *m;   /* the stage whose current step runs; NULL: none */
        uint64_t from, to;     /* the step's units */
    } span;
};

/* Reports progress to the context's callback, if one is set. */
static inline void srs_progress(srs_ctx *ctx, const char *stage, uint64_t done, uint64_t total)
{
    if (ctx->progress) ctx->progress(ctx->progress_opaque, stage, done, total);
}

/*
 * A stage counted in units of work (bytes, vertices, samples), so that the
 * bar moves with the time spent, not with a count of unequal steps.
 * srs_meter_begin reports 0 of total, srs_meter_at the units done so far
 * (kept non-decreasing, and reported only after about 1/128 of the total
 * since the last report: a caller may call it per chunk), srs_meter_end
 * total of total. Once per stage, not per vertex.
 */
typedef struct srs_meter {
    srs_ctx *ctx;
    const char *stage;
    uint64_t total, done, next;
    uint64_t shown; /* done of the last report */
} srs_meter;
void srs_meter_begin(srs_meter *m, srs_ctx *ctx, const char *stage, uint64_t total);
void srs_meter_at(srs_meter *m, uint64_t done);
void srs_meter_end(srs_meter *m);
/* Adds units to what m has done (srs_meter_at(m, done + units)). */
void srs_meter_add(srs_meter *m, uint64_t units);

/*
 * Steps inside a step: srs_progress_span tells ctx that units [from, to) of
 * m are running, so that code deeper down which cannot know the whole (a
 * fit inside a level of the transform, a parser) reports k of its n parts
 * with srs_progress_within. It returns the span it replaces, which the
 * caller puts back with srs_progress_span_end before it returns, whatever
 * happened (spans nest: an encode inside a sweep).
 */
struct srs_progress_span srs_progress_span(srs_ctx *ctx, srs_meter *m, uint64_t from, uint64_t to);
void srs_progress_span_end(srs_ctx *ctx, struct srs_progress_span outer);
void srs_progress_within(srs_ctx *ctx, uint64_t k, uint64_t n);

/* Allocation through the context's allocator. Sizes that overflow fail. */
void *srs_malloc(srs_ctx *ctx, size_t size);
void *srs_calloc(srs_ctx *ctx, size_t count, size_t size);  /* zeroed */
/* Grows (or shrinks) a block of old_size bytes to new_size; on failure the
 * old block is left untouched and NULL is returned. */
void *srs_realloc(srs_ctx *ctx, void *ptr, size_t old_size, size_t new_size);
void srs_free(srs_ctx *ctx, void *ptr);

/* Records an error on ctx (printf-style message) and returns code, so that a
 * failing path reads `return srs_fail(ctx, SRS_E_FORMAT, "...", ...);`. */
int srs_fail(srs_ctx *ctx, int code, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Same as srs_fail, but keeps an earlier, more precise message if the
 * context already holds an error with the same code. */
int srs_fail_keep(srs_ctx *ctx, int code, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
void srs_clear_error(srs_ctx *ctx);

/* A byte sink for sequential writers (works on pipes). write returns SRS_OK or
 * an srs_error (and should set a message on the ctx it was given). */
typedef struct {
    int (*write)(void *opaque, const void *buf, size_t len);
    void *opaque;
} srs_sink;

/* An already-unlinked read-write temporary file in $TMPDIR (default /tmp):
 * O_TMPFILE where the file system has it, else mkstemp + unlink, so nothing
 * is left behind on any exit path. Returns the fd, or -1 with SRS_E_IO set
 * on ctx. */
int srs_temp_fd(srs_ctx *ctx);

/* Moves all n bytes between buf and fd, retrying on EINTR and short
 * transfers: at offset `at` (pwrite/pread), or at the file position when
 * at == SRS_IO_SEQUENTIAL (write/read: pipes). Returns 0 when every byte
 * moved, the errno of a failed call, or -1 when a write made no progress or
 * a read met the end of the file; the caller words the message. */
#define SRS_IO_SEQUENTIAL UINT64_MAX
int srs_io_write_full(int fd, const void *buf, size_t n, uint64_t at);
int srs_io_read_full(int fd, void *buf, size_t n, uint64_t at);

/* A sink writing to a file descriptor; opaque must point to an srs_fd_sink. */
typedef struct {
    srs_ctx *ctx;
    int fd;
    uint64_t written;
} srs_fd_sink;
int srs_fd_sink_write(void *opaque, const void *buf, size_t len);
static inline srs_sink srs_sink_fd(srs_fd_sink *s) { srs_sink k = {srs_fd_sink_write, s}; return k; }

/* The next value of the splitmix64 generator with state *state: the one
 * pseudo-random sequence of the library (seeds, sampling), a pure function of
 * the state so that results are reproducible. */
static inline uint64_t srs_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* a*b with overflow detection: returns 0 and sets *out, or -1 on overflow. */
static inline int srs_mul_size(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a) return -1;
    *out = a * b;
    return 0;
}

#endif
