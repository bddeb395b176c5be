/*
 * fuzz.h -- what the libFuzzer targets of fuzz/ share. Each fuzz_<name>.c
 * defines LLVMFuzzerTestOneInput; it is linked either with libFuzzer (clang,
 * `make fuzz`) or with fuzz/replay.c (a plain main(), `make tests`), so the
 * targets use nothing of either.
 *
 * A target must never leak, and must abort only on a real bug: a library
 * function that returns an error is a pass, a crash, a sanitizer report or a
 * broken invariant (FZ_ASSERT) is a failure.
 */
#ifndef SRS_FUZZ_H
#define SRS_FUZZ_H

#include "core/core.h"
#include "io/meshio.h"

#include <math.h>
#include <sys/mman.h>
#include <unistd.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Invariants of the library, checked on fuzzed input: abort so that both
 * libFuzzer and the replay driver report the input. */
#define FZ_ASSERT(cond)                                                                   \
    do {                                                                                  \
        if (!(cond)) {                                                                    \
            fprintf(stderr, "%s:%d: invariant broken: %s\n", __FILE__, __LINE__, #cond); \
            abort();                                                                      \
        }                                                                                 \
    } while (0)

/* A context with limits small enough that no input makes an execution slow:
 * max_vertices caps every allocation that scales with the mesh. */
static inline srs_ctx *fz_ctx(uint64_t max_vertices)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    if (!ctx) abort();
    srs_limits lim = srs_ctx_limits(ctx);
    lim.max_vertices = max_vertices;
    lim.max_levels = 8;
    lim.max_base_faces = 1u << 16;
    lim.mem_budget = 64u << 20;
    srs_ctx_set_limits(ctx, &lim);
    return ctx;
}

/* A sink that counts and drops what it is given. */
static inline int fz_null_write(void *opaque, const void *buf, size_t len)
{
    (void)buf;
    *(uint64_t *)opaque += len;
    return SRS_OK;
}
static inline srs_sink fz_null_sink(uint64_t *count)
{
    srs_sink s = {fz_null_write, count};
    return s;
}

/* A memory file holding the bytes (a regular file for srs_file_open_fd, so
 * the mapped path is taken). */
static inline int fz_memfd(const uint8_t *data, size_t size)
{
    int fd = memfd_create("srs-fuzz", MFD_CLOEXEC);
    if (fd < 0) abort();
    for (size_t at = 0; at < size;) {
        ssize_t k = write(fd, data + at, size - at);
        if (k <= 0) abort();
        at += (size_t)k;
    }
    return fd;
}

/* srs_mesh_parse with its contract checked: on success every index is in
 * range and every coordinate finite; on failure *m is empty and the context
 * names the error. Returns the parser's code. */
static inline int fz_parse_checked(srs_ctx *ctx, const uint8_t *data, size_t size,
                                   srs_mesh_format fmt, srs_flatmesh *m)
{
    m->nv = m->nf = 0;
    m->pos = NULL;
    m->tri = NULL;
    int rc = srs_mesh_parse(ctx, data, size, fmt, m);
    if (rc == SRS_OK) {
        FZ_ASSERT(m->nv > 0 && m->nf > 0 && m->pos && m->tri);
        FZ_ASSERT(m->nv <= srs_ctx_limits(ctx).max_vertices);
        for (uint64_t i = 0; i < 3 * m->nf; i++) FZ_ASSERT(m->tri[i] < m->nv);
        for (uint64_t i = 0; i < 3 * m->nv; i++) FZ_ASSERT(isfinite(m->pos[i]));
    } else {
        FZ_ASSERT(m->nv == 0 && m->nf == 0 && !m->pos && !m->tri);
        FZ_ASSERT(srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0]);
    }
    return rc;
}

#endif
