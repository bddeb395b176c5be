/*
 * faults.h -- fault injection for the tests (tests/support/util_faults.c): an
 * allocator and a byte sink that fail at their Nth call, and helpers that
 * make the operating system fail the library's own file I/O. See
 * docs/guide/ROBUSTNESS.md for what tests/api/test_faults.c builds on them.
 */
#ifndef SRS_TEST_FAULTS_H
#define SRS_TEST_FAULTS_H

#include "util.h"

#include <pthread.h>
#include <stdint.h>

/*
 * An srs_allocator that fails its fail_at-th call (1-based; 0 = never) and,
 * when sticky, every call after it. It counts live blocks and bytes (each
 * block carries a small header with its size), so a leak shows as live != 0
 * once every handle is freed. Thread-safe (the library's worker threads and
 * zstd allocate through it).
 */
typedef struct {
    pthread_mutex_t lock;
    uint64_t calls;       /* allocations attempted since the last arm */
    uint64_t fail_at;     /* 0: never fail */
    int sticky;           /* fail every call from fail_at on */
    uint64_t failures;    /* allocations refused since the last arm */
    uint64_t live_blocks; /* blocks allocated and not freed (all time) */
    uint64_t live_bytes;
    uint64_t peak_bytes;
} tf_alloc;

void tf_alloc_init(tf_alloc *a);
void tf_alloc_done(tf_alloc *a);
/* Resets the call counter: the fail_at-th allocation from now on fails. */
void tf_alloc_arm(tf_alloc *a, uint64_t fail_at, int sticky);
srs_allocator tf_allocator(tf_alloc *a);
/* A context using the allocator, created while it is disarmed. */
srs_ctx *tf_ctx(tf_alloc *a);

/*
 * A memory sink whose fail_at-th write (1-based; 0 = never) returns
 * SRS_E_IO with a message on ctx, as a full disk would; later writes fail
 * too (a broken stream stays broken). The bytes accepted before the failure
 * are kept in buf.
 */
typedef struct {
    srs_ctx *ctx;
    tu_membuf buf;
    uint64_t calls;
    uint64_t fail_at;
    int failed;
} tf_sink;

/* Empties buf and re-arms; ctx receives the failure message. */
void tf_sink_arm(tf_sink *s, srs_ctx *ctx, uint64_t fail_at);
srs_sink tf_sink_get(tf_sink *s);
void tf_sink_done(tf_sink *s);

/*
 * File-level failures of the library's own I/O (temporary files, spools):
 *  - tf_fsize_limit(n): writes past n bytes of any file fail with EFBIG
 *    (RLIMIT_FSIZE, SIGXFSZ ignored); tf_fsize_unlimit() lifts it.
 *  - tf_tmpdir_gone(): $TMPDIR set to a directory that was created and
 *    removed again; tf_tmpdir_restore() puts the old value back.
 */
void tf_fsize_limit(uint64_t bytes);
void tf_fsize_unlimit(void);
void tf_tmpdir_gone(void);
void tf_tmpdir_restore(void);

/* A pipe pre-filled with data (at most the pipe's capacity, grown to fit up
 * to 1 MiB) whose write end is closed: a non-regular input for the spool
 * path. Returns the read end, or -1. */
int tf_pipe_with(const void *data, size_t len);

#endif
