/*
 * srstream.h -- the public API of libsrstream.
 *
 * libsrstream reads, transforms, analyses and codes very large semi-regular
 * triangle meshes (a coarse base mesh refined N times by 1-to-4 subdivision).
 * See README.md and docs/ for the file format and the mathematics.
 *
 * Rules that hold for every function below unless its comment says otherwise:
 *  - Functions that can fail return an srs_error (0 = SRS_OK); the handle they
 *    were given then carries a human-readable message (srs_ctx_message()).
 *  - Every *_free(NULL) is a no-op.
 *  - The library never prints, exits or aborts; it keeps no global mutable
 *    state. Distinct handles may be used from distinct threads at once; one
 *    handle must not be used by two threads at once.
 *  - Sizes read from files are validated against the file length and the
 *    context's limits before anything is allocated or mapped.
 */
#ifndef SRSTREAM_H
#define SRSTREAM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(SRS_BUILDING) && defined(__GNUC__)
#  define SRS_API __attribute__((visibility("default")))
#else
#  define SRS_API
#endif

#define SRS_VERSION_MAJOR 0
#define SRS_VERSION_MINOR 1
#define SRS_VERSION_PATCH 0
#define SRS_VERSION_STRING "0.1.0"

/* ---- errors (values are pinned: never renumber, only append) ---------- */
typedef enum {
    SRS_OK = 0,
    SRS_E_GENERIC = 1,        /* unspecified failure */
    SRS_E_NOMEM = 2,          /* the allocator returned NULL */
    SRS_E_IO = 3,             /* read, write, seek, open or map failed */
    SRS_E_FORMAT = 4,         /* malformed container (bad magic, bad field) */
    SRS_E_CHECKSUM = 5,       /* a section's checksum does not match */
    SRS_E_TRUNCATED = 6,      /* the input ends before the data it announces */
    SRS_E_LIMIT = 7,          /* a size exceeds a configured limit */
    SRS_E_PARSE = 8,          /* malformed OBJ/PLY/OFF text or header */
    SRS_E_TOPOLOGY = 9,       /* non-manifold, flipped, degenerate index use */
    SRS_E_NOT_SEMIREGULAR = 10, /* no subdivision connectivity found */
    SRS_E_ARG = 11,           /* invalid argument from the caller */
    SRS_E_UNSUPPORTED = 12,   /* valid but unsupported (version, feature) */
    SRS_E_COMPRESSION = 13,   /* zstd failed to compress or decompress */
    SRS_E_KIND = 14,          /* geometry given where coefficients expected, or back */
    SRS_E__COUNT
} srs_error;

/* Name of an error code ("SRS_E_NOMEM"); never NULL. */
SRS_API const char *srs_error_name(int code);
/* One-sentence description of an error code; never NULL. */
SRS_API const char *srs_error_string(int code);

/* ---- context: allocator, limits, last error --------------------------- */
typedef struct srs_ctx_s srs_ctx;

typedef struct {
    void *(*alloc)(void *opaque, size_t size); /* NULL on failure */
    void (*free)(void *opaque, void *ptr);     /* ptr may be NULL */
    void *opaque;
} srs_allocator;

typedef struct {
    uint64_t max_vertices;    /* vertices of the finest level; default 2^34 */
    uint32_t max_levels;      /* subdivision levels; default 16 */
    uint32_t max_base_faces;  /* faces of the base mesh; default 2^28 */
    uint64_t mem_budget;      /* bytes of working memory; default 256 MiB */
} srs_limits;

/* Creates a context. alloc may be NULL (malloc/free). NULL if out of memory. */
SRS_API srs_ctx *srs_ctx_create(const srs_allocator *alloc);
SRS_API void srs_ctx_free(srs_ctx *ctx);
/* Current limits; defaults as documented in srs_limits. */
SRS_API srs_limits srs_ctx_limits(const srs_ctx *ctx);
SRS_API void srs_ctx_set_limits(srs_ctx *ctx, const srs_limits *limits);
/* Worker threads for patch passes (>= 1). Results do not depend on it. */
SRS_API void srs_ctx_set_threads(srs_ctx *ctx, int threads);
SRS_API int srs_ctx_threads(const srs_ctx *ctx);
/* Message of the last failure on this context ("" if none). */
SRS_API const char *srs_ctx_message(const srs_ctx *ctx);
/* Code of the last failure on this context (SRS_OK if none). */
SRS_API int srs_ctx_error(const srs_ctx *ctx);

#ifdef __cplusplus
}
#endif
#endif /* SRSTREAM_H */
