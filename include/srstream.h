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
    uint64_t max_input_bytes; /* bytes the library copies from one input:
                                 read from a pipe, socket or callback, spooled
                                 from memory, or copied under SRS_INPUT_NO_MAP;
                                 default 2^34 (16 GiB); 0 = no limit. Mapped
                                 files and in-place memory are not copies. */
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

/* Progress of a long operation. stage names what is counted (a string
 * literal, valid during the call), done of total units of it: done == 0
 * starts the stage, done never decreases and total stays the same within
 * it, and done == total ends it (also when a byte budget or a failed level
 * search stops the work early); a stage may then run again (once per rate
 * point, per decode). Stages, in units of work so that done follows the
 * time spent:
 *   "parse bytes"          bytes of a text mesh parsed (import, distance, remesh)
 *   "import recover"       faces examined by the level recovery (the input's,
 *                          then each coarser mesh's; ends when it stops)
 *   "import vertices"      vertices written, levels 1..N
 *   "export elements"      vertices, then faces, written
 *   "export vertices", "export faces"   buckets of the reordering written
 *                          (original or shuffled order; faces in the original
 *                          order: faces written)
 *   "gen vertices"         vertices written, levels 1..N
 *   "forward vertices", "inverse vertices"   coefficients lifted, level by
 *                          level with steps inside each (forward, inverse,
 *                          encode, decode, rd)
 *   "analyze classical vertices", "analyze optimized vertices"   the same
 *                          for analyze's two runs, with steps inside the fits
 *   "write records"        records of a transform's output container written
 *                          (also the decoder's wavelet file before its inverse)
 *   "read records"         coefficient records read whole (encode of a .srw or
 *                          after a forward transform)
 *   "encode block", "decode block"   coefficient blocks coded (of the
 *                          summary's blocks; ends at blocks with a budget
 *                          or a prefix too)
 *   "dist faces"           faces sampled, both directions (distance, rd, remesh)
 *   "rd points"            rate points measured, over the schemes
 *   "remesh tries", "remesh level"   base meshes tried (of at most 6; ends
 *                          when one is accepted), levels placed per try
 * Stages of an inner operation run inside an outer one (rd: each point
 * decodes and measures). Called on the thread that called the library,
 * between steps, at most a few hundred times per stage (never per vertex),
 * so it may print directly; it must not call back into the library with the
 * same ctx. */
typedef void (*srs_progress_fn)(void *opaque, const char *stage, uint64_t done, uint64_t total);
/* Installs (fn non-NULL) or removes (fn NULL) the progress callback. */
SRS_API void srs_ctx_set_progress(srs_ctx *ctx, srs_progress_fn fn, void *opaque);

/* ======================================================================
 * The embedding API: inputs and outputs, then one function per operation.
 *
 * Rules for every operation below (srs_import ... srs_distance):
 *  - ctx must be non-NULL; NULL ctx, in, out or result pointers are
 *    SRS_E_ARG (with NULL ctx nothing can be recorded: only the code is
 *    returned). An options pointer may be NULL (= defaults); options structs
 *    are zero-initialised to get the defaults (`srs_X_options o = {0};`) and
 *    later versions only append fields.
 *  - Each operation clears the context's error first; on failure it returns
 *    the code and srs_ctx_message(ctx) names the offending element.
 *  - On failure the operation frees everything it allocated, a PATH output
 *    is not created (the library writes a temporary file next to it and
 *    renames it into place on success), a DYNAMIC output holds no buffer;
 *    FD, BUFFER and CALLBACK outputs may have received a partial stream.
 *  - Threads: one context per thread (the context is the unit of thread
 *    safety); any number of contexts may run operations at the same time.
 *    With srs_ctx_set_threads(ctx, n > 1) an operation starts worker threads
 *    itself and the context's allocator must then be thread-safe.
 *  - Limits: every size read from an input is checked against the context's
 *    srs_limits before anything is allocated (SRS_E_LIMIT names the limit).
 *  - "Untrusted input" below means bytes from an input descriptor. Options
 *    and descriptors come from the program and are validated but are not
 *    meant to be attacker-controlled (e.g. a PATH output writes that path).
 * ==================================================================== */

/* ---- inputs ----------------------------------------------------------- */
typedef enum {
    SRS_INPUT_NONE = 0,     /* zeroed descriptor: rejected with SRS_E_ARG */
    SRS_INPUT_PATH = 1,     /* a file name */
    SRS_INPUT_FD = 2,       /* an open descriptor (never closed by the library) */
    SRS_INPUT_MEMORY = 3,   /* a caller buffer, borrowed for the call */
    SRS_INPUT_CALLBACK = 4  /* read (+ optional seek) callbacks */
} srs_input_type;

/*
 * Where an operation reads from. Fill it with one of the srs_input_*
 * constructors below. Cost of each kind (containers need random access, text
 * meshes are parsed whole):
 *  - PATH, FD on a regular file: mapped from offset 0, no copy.
 *  - FD on a pipe or socket: read from its current position to EOF; text
 *    meshes into memory, containers into an unlinked temporary file in
 *    $TMPDIR (default /tmp), whose size the container header bounds.
 *  - MEMORY: text meshes are parsed in place; a container is first copied to
 *    an unlinked temporary file (one write of its size, then mapped).
 *  - CALLBACK: read to EOF; text meshes into memory (grown by doubling),
 *    containers into an unlinked temporary file.
 * Every copy (pipe, callback, memory spool, SRS_INPUT_NO_MAP) is bounded by
 * the context's max_input_bytes: more is SRS_E_LIMIT, with nothing left
 * behind (the temporary file is unlinked from the start).
 */
typedef struct {
    srs_input_type type;
    const char *path;   /* PATH */
    int fd;             /* FD */
    const void *data;   /* MEMORY: size bytes (may be NULL when size is 0) */
    size_t size;
    /* CALLBACK: read copies up to len bytes to buf and returns how many
     * (0 = end of input) or a negative value on error (SRS_E_IO). seek, if
     * not NULL, moves to absolute byte offset and returns 0 on success; the
     * library then calls seek(opaque, 0) before reading, so one descriptor
     * can serve several operations. Without seek the input is read once from
     * wherever it stands. Callbacks run on the calling thread. */
    int64_t (*read)(void *opaque, void *buf, size_t len);
    int (*seek)(void *opaque, uint64_t offset);
    void *opaque;
    unsigned flags;     /* SRS_INPUT_* flags below; 0 from the constructors */
} srs_input;

/*
 * flags: never map the caller's file (PATH, FD on a regular file). The file
 * is read with pread from offset 0 to its end instead: containers into an
 * unlinked temporary file in $TMPDIR, which is then mapped; text meshes and
 * .srz streams into memory. Costs one copy (bounded by max_input_bytes),
 * and makes the operation immune to the file being truncated by someone
 * else while it runs, which on a mapping raises SIGBUS and kills the
 * process (docs/guide/ROBUSTNESS.md section 4). A file that shrinks during the
 * copy itself is a clean error (SRS_E_TRUNCATED, or the container's
 * SRS_E_FORMAT / SRS_E_CHECKSUM). Use it for files that other processes
 * may modify. No effect on MEMORY, CALLBACK and non-regular FD inputs,
 * which are never mapped.
 */
#define SRS_INPUT_NO_MAP 1u

/* Constructors; they only fill the struct (no I/O, never fail). */
SRS_API srs_input srs_input_path(const char *path);
SRS_API srs_input srs_input_fd(int fd);
SRS_API srs_input srs_input_memory(const void *data, size_t size);
SRS_API srs_input srs_input_callbacks(int64_t (*read)(void *opaque, void *buf, size_t len),
                                      int (*seek)(void *opaque, uint64_t offset), void *opaque);

/* ---- outputs ---------------------------------------------------------- */
typedef enum {
    SRS_OUTPUT_NONE = 0,     /* zeroed descriptor: rejected with SRS_E_ARG */
    SRS_OUTPUT_PATH = 1,     /* a file, replaced atomically on success */
    SRS_OUTPUT_FD = 2,       /* an open descriptor, written sequentially, never closed */
    SRS_OUTPUT_BUFFER = 3,   /* a caller buffer of fixed capacity */
    SRS_OUTPUT_DYNAMIC = 4,  /* a buffer the library allocates and hands over */
    SRS_OUTPUT_CALLBACK = 5  /* a write callback */
} srs_output_type;

/*
 * Where an operation writes to. Output is always written strictly
 * sequentially (no seek): pipes and sockets work.
 *  - PATH: written to "<path>.tmp-*" in the same directory (mode 0666 minus
 *    the umask), fsync'ed and renamed over path on success (srs_commit
 *    below); an existing file is replaced.
 *  - BUFFER: more than capacity bytes is SRS_E_LIMIT (size then tells how
 *    far it got; the operation stops there).
 *  - DYNAMIC: data must be NULL on entry (SRS_E_ARG otherwise: free a
 *    previous result first). On success data holds size bytes, allocated
 *    with the context's allocator; release them with srs_output_free() while
 *    that allocator is still valid. Grown by doubling (copies through the
 *    allocator, which has no realloc).
 *  - CALLBACK: write must consume all len bytes and return 0; any other
 *    value stops the operation with SRS_E_IO. Runs on the calling thread.
 */
typedef struct {
    srs_output_type type;
    const char *path;   /* PATH */
    int fd;             /* FD */
    void *buffer;       /* BUFFER: capacity bytes */
    size_t capacity;
    int (*write)(void *opaque, const void *buf, size_t len); /* CALLBACK */
    void *opaque;
    /* Set by the library: */
    void *data;         /* DYNAMIC: the result (else NULL) */
    size_t size;        /* bytes written by the last operation */
    size_t data_capacity; /* DYNAMIC: allocated bytes of data */
} srs_output;

SRS_API srs_output srs_output_path(const char *path);
SRS_API srs_output srs_output_fd(int fd);
SRS_API srs_output srs_output_buffer(void *buffer, size_t capacity);
SRS_API srs_output srs_output_dynamic(void);
SRS_API srs_output srs_output_callback(int (*write)(void *opaque, const void *buf, size_t len),
                                       void *opaque);
/* Frees a DYNAMIC output's data with ctx's allocator (which must be the one
 * that allocated it) and resets data, size and data_capacity. Other kinds,
 * NULL ctx or NULL out: no-op. */
SRS_API void srs_output_free(srs_ctx *ctx, srs_output *out);

/* ---- file kinds and mesh formats -------------------------------------- */
enum {
    SRS_FILE_GEOMETRY = 1, /* .srm: vertex positions per level */
    SRS_FILE_WAVELET = 2   /* .srw: base mesh M^0 + wavelet coefficients */
};

typedef enum {
    SRS_FORMAT_AUTO = 0, /* PATH inputs: from the extension, else sniffed from the bytes */
    SRS_FORMAT_OBJ = 1,
    SRS_FORMAT_PLY = 2,  /* ASCII or binary little/big endian */
    SRS_FORMAT_OFF = 3,
    SRS_FORMAT_SRM = 4   /* a geometry container (srs_distance only) */
} srs_format;

/* ---- import: flat OBJ/PLY/OFF mesh -> .srm ---------------------------- */
typedef struct {
    unsigned max_levels;      /* keep at most this many finest levels; 0 = all */
    int float32;              /* store coordinates as float32; 0 = float64 */
    int zstd_level;           /* 0 = uncompressed; 1..22 = zstd level */
    uint32_t faces_per_block; /* 0 = automatic */
    int drop_orig_index;      /* do not store the input vertex order (which
                                 srs_export's original_order needs) */
    struct srs_import_result_s *result; /* filled on success when not NULL */
} srs_import_options;

/*
 * Recovers the subdivision connectivity of a flat triangle mesh (vertices
 * and faces in any order) and writes it as a .srm.
 *  - format: SRS_FORMAT_OBJ, _PLY, _OFF or _AUTO (SRS_FORMAT_SRM: SRS_E_ARG).
 *  - Errors: SRS_E_PARSE (malformed text, with line/element),
 *    SRS_E_TOPOLOGY (non-manifold, flipped, ...), SRS_E_NOT_SEMIREGULAR (no
 *    level found: the message says what was found), SRS_E_LIMIT (vertices,
 *    levels over the context's limits), SRS_E_IO, SRS_E_NOMEM, SRS_E_ARG.
 *  - Memory: the whole input plus O(V) (the importer holds the flat mesh;
 *    max_vertices bounds it), independent of the memory budget.
 *  - Safe for untrusted input.
 */
SRS_API int srs_import(srs_ctx *ctx, const srs_input *in, srs_format format,
                       const srs_import_options *opts, srs_output *out);

/* ---- export: one level of a .srm -> OBJ/PLY/OFF ----------------------- */
typedef struct {
    int use_level;      /* 0: export the finest level M^N; else M^level */
    unsigned level;     /* with use_level: 0..N (more is SRS_E_ARG) */
    srs_format format;  /* AUTO: from a PATH output's extension, else OBJ */
    int binary;         /* binary little-endian PLY (PLY only, else SRS_E_ARG) */
    int original_order; /* vertices in the order given to srs_import (needs
                           the file's original-index section) */
    int ply_float64;    /* PLY coordinates as float64, every bit kept; 0 =
                           float32, what PLY readers (Draco, ...) expect; a
                           coordinate beyond the float32 range is then
                           SRS_E_ARG. OBJ and OFF always print the shortest
                           text that reads back to the stored value. */
    int shuffled_order; /* vertices and faces each in a pseudo-random order
                           that only shuffle_seed determines (inputs for
                           testing importers); excludes original_order */
    uint64_t shuffle_seed;
} srs_export_options;

/*
 * Writes M^level of a geometry container as a flat mesh. Every order stays
 * within the context's memory budget: canonical order streams patch by
 * patch; the original and the shuffled orders reorder through temporary
 * files beyond the budget (about 32 bytes per vertex, unlinked at
 * creation). Errors: the container's
 * (SRS_E_FORMAT, _CHECKSUM, _TRUNCATED, _LIMIT, _KIND for a .srw), SRS_E_ARG
 * for bad options, SRS_E_IO. Safe for untrusted input.
 */
SRS_API int srs_export(srs_ctx *ctx, const srs_input *in, const srs_export_options *opts,
                       srs_output *out);

/* ---- generate: a deterministic semi-regular mesh -> .srm -------------- */
typedef struct {
    /* Built-in base mesh: "tetrahedron", "octahedron", "icosahedron",
     * "torus", "disk", "bipyramid:K"; NULL = "octahedron" unless
     * base_positions is given, in which case that mesh is used (copied;
     * validated like any input: SRS_E_TOPOLOGY naming the element). */
    const char *base;
    uint32_t base_vertices, base_faces;
    const double *base_positions;  /* base_vertices * 3 */
    const uint32_t *base_triangles; /* base_faces * 3, counter-clockwise */
    unsigned levels;    /* subdivision levels; 0 = default (6) */
    int butterfly;      /* refine by classical Butterfly subdivision; 0 = linear */
    int detail;         /* butterfly only: seeded detail on the odd vertices */
    uint64_t seed;      /* 0 = default (1) */
    double amplitude;   /* displacement / bbox diagonal; 0 = default (0.01),
                           negative = no displacement */
    unsigned octaves;   /* 0 = default (8) */
    int float32;        /* store float32; 0 = float64 */
    int zstd_level;     /* 0 = uncompressed */
    uint32_t faces_per_block; /* 0 = automatic */
    int exact;          /* levels, seed, amplitude and octaves are taken as
                           given: 0 levels is the base mesh alone, amplitude 0
                           no displacement (octaves 0 stays 8) */
    struct srs_generate_result_s *result; /* filled on success when not NULL */
} srs_generate_options;

/*
 * Writes a generated mesh; the same options always give the same bytes
 * (zero-initialised options give what `srstream gen` writes by default).
 * Errors: SRS_E_ARG (unknown base name, bad option), SRS_E_TOPOLOGY (given
 * base), SRS_E_LIMIT (levels, vertices or base faces over the limits),
 * SRS_E_IO, SRS_E_NOMEM. Butterfly refinement keeps two levels within the
 * memory budget, spilling to temporary files beyond it.
 */
SRS_API int srs_generate(srs_ctx *ctx, const srs_generate_options *opts, srs_output *out);

/* ---- info and verify: what a container holds -------------------------- */
typedef struct {
    int kind;                 /* SRS_FILE_GEOMETRY or SRS_FILE_WAVELET */
    int scalar;               /* bytes per stored coordinate: 4 or 8 */
    unsigned levels;          /* N */
    unsigned version_major, version_minor; /* of the file format */
    uint32_t base_vertices, base_edges, base_faces;
    int genus;
    uint32_t boundary_loops, components, max_valence;
    uint64_t vertices;        /* of M^N */
    uint64_t faces;           /* of M^N */
    uint64_t file_bytes;
    uint64_t raw_bytes, stored_bytes; /* level records, uncompressed / as stored */
    int zstd_level;           /* 0 = uncompressed */
    int has_orig_index;       /* the importer's vertex order is stored */
    int spooled;              /* the input was copied to a temporary file (pipe,
                                 memory, callback, SRS_INPUT_NO_MAP) */
    int verified;             /* srs_verify checked every checksum and block */
    char producer[128];       /* "producer" metadata, truncated ("" if none) */
    char hierarchy[160];      /* the importer's note when several level
                                 decompositions were valid ("" if none) */
    uint32_t valence_histogram[17]; /* base vertices of valence 0..15; [16]: 16 or more */
    int orig_index_bytes;     /* 0 (no original index), 4 or 8 per entry */
    struct srs_level_summary_s {
        uint64_t records;     /* records of the level (level 0: base vertices) */
        uint32_t blocks, faces_per_block; /* level >= 1 */
        uint64_t raw_bytes, stored_bytes; /* level >= 1 */
    } level[31];              /* [0..levels] */
    int has_bbox;             /* srs_reader_summary with bbox: */
    double bbox_min[3], bbox_max[3]; /* every vertex of a .srm, M^0 of a .srw */
} srs_file_summary;

/* Opens a container (validating header, tables, base mesh, block indices)
 * and fills *summary. Errors as srs_export. Safe for untrusted input. */
SRS_API int srs_info(srs_ctx *ctx, const srs_input *in, srs_file_summary *summary);
/* As srs_info, then checks every section checksum and decodes every block
 * (SRS_E_CHECKSUM, SRS_E_COMPRESSION, ...; the first error wins). summary
 * may be NULL. Safe for untrusted input. */
SRS_API int srs_verify(srs_ctx *ctx, const srs_input *in, srs_file_summary *summary);

/* ---- the wavelet transform: .srm <-> .srw ----------------------------- */
typedef struct {
    int float32;        /* srs_inverse: write float32 records; 0 = float64.
                           srs_forward always writes float64 coefficients */
    int zstd_level;     /* 0 = uncompressed */
    uint32_t faces_per_block; /* 0 = automatic */
    int scheme;         /* srs_forward: SRS_TRANSFORM_CLASSICAL (0) or
                           SRS_TRANSFORM_OPTIMIZED; other values SRS_E_ARG.
                           srs_inverse reads the scheme from the file */
    struct srs_transform_result_s *result; /* filled on success when not NULL */
} srs_transform_options;

/*
 * srs_forward: the lifted Butterfly transform (opts->scheme: classical by
 * default, or optimized) of a geometry file (.srm) into a wavelet file (.srw): base mesh M^0 + coefficients per level
 * in local frames (docs/spec/TRANSFORM.md). srs_inverse rebuilds the .srm; the
 * round trip reproduces the positions to rounding. Working arrays use the
 * memory budget and spill to temporary files beyond it. Errors: the
 * container's, SRS_E_KIND (wrong kind of input), SRS_E_FORMAT (non-finite
 * coordinate, bad level parameters), SRS_E_IO, SRS_E_NOMEM. Results do not
 * depend on the thread count. Safe for untrusted input.
 */
SRS_API int srs_forward(srs_ctx *ctx, const srs_input *in, const srs_transform_options *opts,
                        srs_output *out);
SRS_API int srs_inverse(srs_ctx *ctx, const srs_input *in, const srs_transform_options *opts,
                        srs_output *out);

/* ======================================================================
 * Front-end building blocks: what a program needs besides the operations
 * to be a complete tool (srstream itself is built on nothing else).
 * ==================================================================== */

/* ---- committed output files ------------------------------------------- */
/*
 * An output file that appears complete or not at all: written to
 * "<path>.tmp-XXXXXXXXXXXX" next to it, fsync'ed and renamed over path.
 * SRS_OUTPUT_PATH uses exactly this.
 *  - srs_commit_open creates the temporary file exclusively with mode 0666
 *    minus the umask; an existing path is not looked at (it is replaced by
 *    the rename). On failure *out is NULL, the message names the path and
 *    errno is that of the failed system call.
 *  - srs_commit_fd: the temporary file's descriptor, open for writing (owned
 *    by the handle: do not close it).
 *  - srs_commit_temp_path: the temporary file's name, valid until finish or
 *    abort (e.g. for a signal handler that unlinks it).
 *  - srs_commit_finish: fsync, close, rename; frees c whatever the result.
 *    On failure the temporary file is removed, path is untouched, errno is
 *    that of the failed call, and the message is on c's context.
 *  - srs_commit_abort: close and unlink the temporary file, free c. NULL: no-op.
 *  - ctx must outlive the handle; NULL ctx, path or out is SRS_E_ARG.
 */
typedef struct srs_commit_s srs_commit;
SRS_API int srs_commit_open(srs_ctx *ctx, const char *path, srs_commit **out);
SRS_API int srs_commit_fd(const srs_commit *c);
SRS_API const char *srs_commit_temp_path(const srs_commit *c);
SRS_API int srs_commit_finish(srs_commit *c);
SRS_API void srs_commit_abort(srs_commit *c);

/* One level of srs_file_summary.level. */
typedef struct srs_level_summary_s srs_level_summary;

/* ---- file formats ----------------------------------------------------- */
typedef enum {
    SRS_SNIFF_UNKNOWN = 0,
    SRS_SNIFF_OBJ = 1,
    SRS_SNIFF_PLY = 2,
    SRS_SNIFF_OFF = 3,
    SRS_SNIFF_SRM = 4, /* geometry container */
    SRS_SNIFF_SRW = 5, /* wavelet container */
    SRS_SNIFF_SRZ = 6  /* progressive stream */
} srs_sniffed;

/* What the first len bytes of a file are (len may be short: 32 bytes
 * decide a container, a few lines a text mesh). Never reads past len;
 * data may be NULL when len is 0. Containers are told by their magic and
 * kind field, text meshes by their first statement; anything else, or a
 * damaged magic, is SRS_SNIFF_UNKNOWN. */
SRS_API srs_sniffed srs_sniff(const void *data, size_t len);
/* The mesh format of a file name or bare extension ("x.ply", "off"; case
 * insensitive): SRS_FORMAT_OBJ, _PLY or _OFF, else SRS_FORMAT_AUTO. NULL
 * gives SRS_FORMAT_AUTO. */
SRS_API srs_format srs_format_from_name(const char *name);
/* The built-in base names of srs_generate_options.base, space-separated,
 * for help texts; never NULL. */
SRS_API const char *srs_generate_base_names(void);

/* ---- text meshes in memory -------------------------------------------- */
typedef struct {
    uint64_t vertices, faces;
    double *positions;   /* vertices * 3 */
    uint32_t *triangles; /* faces * 3, as given */
} srs_flat_mesh;

/* Parses an OBJ/PLY/OFF input (format as srs_import) into *mesh, allocated
 * with ctx's allocator. Errors: those of srs_import's parsing (SRS_E_PARSE
 * with line or element, SRS_E_LIMIT, SRS_E_IO, SRS_E_NOMEM), SRS_E_ARG. On
 * failure *mesh is zeroed. Safe for untrusted input. */
SRS_API int srs_mesh_load(srs_ctx *ctx, const srs_input *in, srs_format format, srs_flat_mesh *mesh);
/* Frees the arrays with ctx's allocator and zeroes *mesh; NULL ctx or
 * mesh: no-op. */
SRS_API void srs_mesh_free(srs_ctx *ctx, srs_flat_mesh *mesh);

/* ---- opened containers ------------------------------------------------ */
/*
 * A .srm or .srw opened once (validated as srs_info does; a pipe is read
 * once into a spool) and then used by several calls:
 *  - srs_reader_open: errors as srs_info; on failure *out is NULL. The
 *    input's descriptor or memory must stay valid while the reader lives;
 *    ctx must outlive it and is where every reader call reports.
 *  - srs_reader_free(NULL) is a no-op.
 *  - srs_input_reader(r) is an input that any operation taking a container
 *    (srs_export, srs_forward, srs_inverse, srs_analyze_mesh, srs_encode, srs_verify ...)
 *    reads without opening the original input again: a path is reopened,
 *    anything that had to be copied is copied again from the reader's own
 *    copy. r must outlive the operation.
 */
typedef struct srs_reader_s srs_reader;
SRS_API int srs_reader_open(srs_ctx *ctx, const srs_input *in, srs_reader **out);
SRS_API void srs_reader_free(srs_reader *r);
/* srs_input.type of srs_input_reader() descriptors. */
#define SRS_INPUT_READER 5
SRS_API srs_input srs_input_reader(const srs_reader *r);
/* SRS_FILE_GEOMETRY or SRS_FILE_WAVELET; 0 for NULL. */
SRS_API int srs_reader_kind(const srs_reader *r);
/* Levels N; 0 for NULL. */
SRS_API unsigned srs_reader_levels(const srs_reader *r);
/* SRS_OK if the file is of this kind, else SRS_E_KIND ("a wavelet (.srw)
 * file was given where a geometry (.srm) file is expected"); NULL r is
 * SRS_E_ARG. */
SRS_API int srs_reader_expect(srs_reader *r, int kind);

typedef struct {
    int verify;  /* check every checksum and decode every block first */
    int bbox;    /* fill bbox_min / bbox_max: reads every vertex of every
                    level (geometry) or the base mesh (wavelet) */
} srs_summary_options;

/* Fills *summary (opts NULL: neither verify nor bbox). Errors: those of
 * srs_verify when verifying, of reading a block for the bounding box;
 * SRS_E_ARG for NULL r or summary. */
SRS_API int srs_reader_summary(srs_reader *r, const srs_summary_options *opts,
                               srs_file_summary *summary);

/* A batch of rows handed to an srs_rows_fn, at most a few thousand. */
typedef struct {
    unsigned level;      /* 1..N: odd vertices of level j; 0: base mesh M^0 */
    uint64_t count;      /* rows in this batch */
    const uint64_t *id;  /* vertex identifiers: the original input index when
                            the file has one, else the flat id in M^N (the
                            same at every level for a vertex) */
    const double *xyz;   /* count * 3: level >= 1 the world detail d (.srw),
                            or the position (.srm); level 0 the position */
    const double *coef;  /* count * 3: .srw level >= 1 the local coefficients
                            (t1, t2, n); NULL otherwise */
} srs_rows;
/* Non-zero stops the walk; the walk then returns that value. */
typedef int (*srs_rows_fn)(void *opaque, const srs_rows *rows);

/*
 * srs_reader_walk: every vertex of the file, levels 1..N in file order
 * (coarse to fine), then the base vertices (level 0). A .srw is inverted
 * level by level (memory as srs_inverse, within the budget) to give d and
 * c; a .srm gives the stored positions. Errors: the file's, SRS_E_NOMEM;
 * a callback's non-zero value is returned as is.
 * srs_reader_base_faces: the base mesh's faces (*faces of them, 3 vertex
 * numbers 0..base_vertices-1 each, counter-clockwise); valid while r lives.
 */
SRS_API int srs_reader_walk(srs_reader *r, srs_rows_fn fn, void *opaque);
SRS_API const uint32_t *srs_reader_base_faces(const srs_reader *r, uint32_t *faces);

/*
 * One level M^j of a .srm as flat arrays, in bounded memory: the vertices in
 * the canonical order of srs_export (levels 0..j of the file, in file
 * order), then the faces patch by patch (counter-clockwise, indices into
 * that vertex order; the same arrays srs_export writes).
 *  - srs_level_cursor_open: level 0..N of a geometry file (SRS_E_KIND for a
 *    .srw, SRS_E_ARG beyond N, SRS_E_LIMIT above 2^32 vertices); r must
 *    outlive the cursor, which reports on r's context. free(NULL): no-op.
 *  - srs_level_cursor_counts: vertices and faces of M^j (0 for NULL).
 *  - srs_level_cursor_vertices: the next up to cap positions (3 doubles
 *    each) into xyz, *got of them; 0 at the end. Errors: the file's
 *    (SRS_E_CHECKSUM, ...), SRS_E_ARG for NULL arguments.
 *  - srs_level_cursor_faces: the next up to cap triangles (3 indices each)
 *    into tri, *got of them; 0 at the end. Vertices and faces are two
 *    independent sequences: either may be read first, or interleaved.
 */
typedef struct srs_level_cursor_s srs_level_cursor;
SRS_API int srs_level_cursor_open(srs_reader *r, unsigned level, srs_level_cursor **out);
SRS_API void srs_level_cursor_free(srs_level_cursor *c);
SRS_API void srs_level_cursor_counts(const srs_level_cursor *c, uint64_t *vertices, uint64_t *faces);
SRS_API int srs_level_cursor_vertices(srs_level_cursor *c, double *xyz, size_t cap, size_t *got);
SRS_API int srs_level_cursor_faces(srs_level_cursor *c, uint32_t *tri, size_t cap, size_t *got);

/* ---- transform report and scheme -------------------------------------- */
typedef enum {
    SRS_TRANSFORM_CLASSICAL = 0, /* Butterfly prediction, update 3/4, gain 2 */
    SRS_TRANSFORM_OPTIMIZED = 1  /* per-level L1-fitted prediction weights and a
                                      mean-preserving update (docs/spec/ANALYZE.md) */
} srs_scheme;

typedef struct {
    uint64_t coefficients;      /* odd vertices of the level */
    uint64_t frame_fallbacks[4];/* [0] regular frames, [1] normal fallback,
                                   [2] tangent fallback, [3] both */
} srs_transform_level;

typedef struct srs_transform_result_s {
    unsigned levels;
    uint64_t vertices;          /* of M^N */
    srs_transform_level level[31]; /* [1..levels] */
    uint64_t peak_ram;          /* working arrays in RAM, high-water mark (bytes) */
    uint64_t peak_file;         /* working arrays in temporary files (bytes) */
    uint32_t spills;            /* working arrays that went to temporary files */
} srs_transform_result;

typedef struct srs_import_result_s {
    uint64_t vertices;          /* of M^N */
    unsigned levels;
    uint32_t base_vertices, base_faces;
    char hierarchy[160];        /* the note when several decompositions were valid */
    char why[512];              /* why the recovery stopped at M^0: the check of
                                   the next coarser level that failed, or the
                                   max_levels cut */
    unsigned dropped;           /* SRS_DROPPED_* bits: what the input held
                                   that a .srm does not keep */
} srs_import_result;

/* srs_import_result.dropped: the reader met these and skipped them, since
 * srstream keeps positions and triangles only (docs/spec/MESHIO.md). */
#define SRS_DROPPED_NORMALS   1u /* OBJ vn, PLY nx ny nz, NOFF */
#define SRS_DROPPED_TEXCOORDS 2u /* OBJ vt, PLY u v / s t / texture_*, STOFF */
#define SRS_DROPPED_COLOURS   4u /* PLY red green blue alpha, COFF, OFF face colours, OBJ v x y z r g b */
#define SRS_DROPPED_OTHER     8u /* further values and elements: OBJ w, materials, lines, points;
                                    other PLY properties and elements; other OFF values */

typedef struct srs_generate_result_s {
    unsigned levels;
    uint64_t vertices, faces;   /* of M^N */
    uint32_t base_vertices, base_faces;
} srs_generate_result;

/* ---- analyze: the entropy tables of both schemes ---------------------- */
typedef struct {
    double step;    /* > 0: the quantisation step q; 0: from bits */
    unsigned bits;  /* step == 0: q = bbox diagonal of M^N / 2^bits; 0 = 12 */
} srs_analyze_options;

typedef struct {
    double a, b, c;             /* the weights used */
    double objective;           /* L1 objective at the fit */
    double objective_classical; /* at the classical weights */
    double objective_optimum;   /* the exact optimum before rounding */
    int certified, flat, unique;
} srs_analysis_fit;

typedef struct {
    uint64_t count;             /* odd vertices (coefficients per component) */
    uint64_t optimizable;       /* rows of the normal fit */
    double entropy[2][3];       /* [scheme][t1, t2, n] bits per coefficient */
    double l1[2][3];            /* sum of |c| */
    uint64_t symbols[2][3];     /* distinct quantised values */
    srs_analysis_fit alpha_n;   /* frames of the pre-update evens E */
    srs_analysis_fit alpha_t;   /* frames of M^{j-1} */
    double gamma_raw, gamma_significance, gamma_used;
    int gamma_reason;           /* 0 fitted, 1 zero, 2 rounding, 3 noise, 4 range, 5 fixed */
    const char *gamma_reason_name; /* "fitted", ...: a string literal */
} srs_analysis_level;

typedef struct {
    unsigned levels;            /* N; level j is "res j" (1 = coarsest) */
    uint64_t vertices;          /* of M^N */
    uint32_t base_vertices, base_faces;
    double diagonal;            /* bounding-box diagonal of M^N */
    double step;                /* q used */
    unsigned bits;              /* B when q came from bits, else 0 */
    srs_analysis_level level[31]; /* [1..levels] */
    double total_bits[2];       /* [scheme] sum of count x entropy */
    double bits_per_vertex[2];
    double reduction;           /* (classical - optimized) / classical */
    double base_bits;           /* base positions at 64 bits each */
    double side_bits;           /* optimized side information, 5 x 64 per level */
    uint64_t peak_ram, peak_file; /* working arrays of the optimized run */
} srs_analysis;

/*
 * Runs the classical and the optimized forward transform of a geometry
 * file side by side without writing (docs/spec/ANALYZE.md) and fills
 * *report (indexed by srs_scheme). Memory as srs_forward plus the fits'
 * rows. Errors: the container's, SRS_E_KIND (a .srw), SRS_E_ARG (NULL
 * report, negative or non-finite step, bits above 52), the fits'
 * SRS_E_LIMIT. Results do not depend on the thread count. Safe for
 * untrusted input.
 */
SRS_API int srs_analyze_mesh(srs_ctx *ctx, const srs_input *in, const srs_analyze_options *opts,
                             srs_analysis *report);

/* ---- several processes (MPI) ------------------------------------------ */
/*
 * srs_mpi_create(comm, &m): comm points to an MPI_Comm of an initialised MPI
 * (the caller keeps it alive). Built without MPI (no -DSRS_WITH_MPI):
 * SRS_E_UNSUPPORTED and *m NULL. srs_ctx_set_mpi attaches m (NULL
 * detaches) to a context: analyze, forward and inverse then split the base
 * faces over the processes, which must all make the same calls (docs/guide/MPI.md).
 * With an SRS_OUTPUT_FD output on every process (one regular file they all
 * see, created by one of them) each process writes its part at its offsets
 * and out->size stays 0; with any other output rank 0 writes everything.
 * m must outlive the contexts it is attached to. srs_mpi_free(NULL): no-op.
 * srs_mpi_rank / _size: this process and the count (0 and 1 for NULL).
 * srs_mpi_agree_failed: every process knows the job failed (so a process
 * that fails later need not abort the others).
 */
typedef struct srs_mpi_s srs_mpi;
SRS_API int srs_mpi_create(void *comm, srs_mpi **out);
SRS_API void srs_mpi_free(srs_mpi *m);
SRS_API int srs_ctx_set_mpi(srs_ctx *ctx, srs_mpi *m);
SRS_API int srs_mpi_rank(const srs_mpi *m);
SRS_API int srs_mpi_size(const srs_mpi *m);
SRS_API void srs_mpi_agree_failed(srs_mpi *m);
SRS_API int srs_mpi_failure_agreed(const srs_mpi *m);

/* ---- progressive coding: .srm/.srw -> .srz -> .srm -------------------- */
/* srs_encode_options.optimized: choose the scheme by the coded result */
#define SRS_ENCODE_SCHEME_AUTO (-1)
typedef struct {
    double q;            /* quantisation step; 0 = default: bbox diagonal of
                            M^N * 2^-quant_bits */
    unsigned quant_bits; /* 1..52 with q == 0; 0 = default (16) */
    uint64_t max_bytes;  /* cut the stream at this size (rate control); 0 = none */
    int optimized;       /* geometry input: the optimized scheme (per-level
                            L1-optimal prediction) instead of the classical
                            one; SRS_ENCODE_SCHEME_AUTO: the one whose
                            stream is better (BASECODE.md §4.2), classical
                            above 262,144 vertices; a .srw
                            keeps the scheme it was made with */
    double max_bpv;      /* with max_bytes == 0: cut the stream at
                            floor(max_bpv * V / 8) bytes, V the vertices of
                            M^N; 0 = none; negative or non-finite: SRS_E_ARG */
    int use_base_bits;   /* 0: base positions on the grid chosen from q
                            (docs/spec/CODER.md), or with a budget on a
                            .srm by the decoded result (BASECODE.md
                            §4.1); else base_bits: */
    unsigned base_bits;  /* grid of (largest extent of M^0) / 2^base_bits,
                            1..SRS_BASE_BITS_MAX; 0 = exact float64 */
    int use_tangent_lag; /* 0: the default lag of 2 planes; else tangent_lag: */
    unsigned tangent_lag; /* planes the tangential coefficient components lag
                            the normal one, 0..2 (a header field of the
                            stream; 0 for vertex accuracy); beyond: SRS_E_ARG */
    uint32_t block_coefs; /* coefficients a code-block aims at (random-access
                            granularity, docs/spec/CODER.md §8.5), 16..2^30;
                            0 = the default, SRS_BLOCK_COEFS_DEFAULT */
} srs_encode_options;
#define SRS_BLOCK_COEFS_DEFAULT 65536u

/*
 * Codes a geometry (.srm: classical forward transform first) or wavelet
 * (.srw) file as a progressive .srz 4.2 stream (zerotree bit planes with an
 * adaptive arithmetic coder in independent blocks of whole coding trees,
 * quality layers, docs/spec/CODER.md): the base mesh first, then
 * coefficients; any prefix of the stream decodes. A budget is met by rate
 * allocation over the blocks; blocks are coded on the context's threads,
 * the stream the same for any count. Memory: O(V) (every
 * coefficient plus the coder's state, about 85 bytes per vertex), not
 * bounded by the memory budget; the stream is built in memory, then
 * written in one sequential pass. Errors: the container's, SRS_E_ARG (bad
 * q, a budget below header + base mesh), SRS_E_LIMIT, SRS_E_NOMEM, SRS_E_IO.
 * Safe for untrusted input.
 */
SRS_API int srs_encode(srs_ctx *ctx, const srs_input *in, const srs_encode_options *opts,
                       srs_output *out);

typedef struct {
    uint64_t max_bytes; /* decode only this prefix of the input; 0 = all */
    int use_level;      /* 0: rebuild the finest level; else M^level, the
                           low-pass mesh of that level at the size of the
                           input (docs/spec/CODER.md); above N is SRS_E_ARG */
    unsigned level;
    int float32;        /* write float32 records; 0 = float64 (.srm output only,
                           else SRS_E_ARG) */
    srs_format format;  /* AUTO: OBJ, PLY or OFF when a PATH output ends in
                           .obj, .ply or .off, else SRM (the .srm format);
                           SRS_FORMAT_SRM, _OBJ, _PLY, _OFF: that one */
    int binary;         /* binary little-endian PLY (PLY only, else SRS_E_ARG) */
    int ply_float64;    /* PLY output: as srs_export_options.ply_float64 */
    int use_box;        /* 1: decode only the region of box (below) */
    double box[6];      /* xmin, ymin, zmin, xmax, ymax, zmax, in the
                           coordinates of the input mesh; min <= max */
} srs_decode_options;

/*
 * Decodes a .srz stream, or any prefix of one that holds its header and base
 * mesh, to M^level: a geometry file (.srm), or a flat OBJ/PLY/OFF mesh
 * (opts->format; through a temporary .srm in $TMPDIR). Header and base mesh are
 * checksummed (SRS_E_CHECKSUM), sizes are checked against the limits before
 * allocation (SRS_E_LIMIT), a stream ending inside the base mesh is
 * SRS_E_TRUNCATED, a .srm/.srw given instead SRS_E_KIND; a complete stream's
 * checksum is verified. Memory: the whole input, plus O(V). Safe for
 * untrusted input.
 */
SRS_API int srs_decode(srs_ctx *ctx, const srs_input *in, const srs_decode_options *opts,
                       srs_output *out);
/*
 * With opts->use_box, srs_decode writes a region (docs/spec/CODER.md §8.5):
 * the patches at M^level of the base faces whose base triangle (M^0 at the
 * size of the input) has a bounding box meeting the box, as a flat OBJ, PLY
 * or OFF mesh (SRS_E_ARG for .srm output, or a box with a minimum above its
 * maximum or not a number): their triangles patch by patch, the vertices
 * in the whole decode's order, each equal to the whole decode's vertex.
 * Only the blocks whose coefficients those patches depend on are read
 * (srs_decode_summary.bytes_read); the layer stream's checksum is not
 * verified (it would read every byte). A box meeting no face writes an
 * empty mesh.
 */

/* ---- surface distance ------------------------------------------------- */
typedef struct {
    srs_format format_a, format_b; /* AUTO: .srm by its magic, else a text mesh */
    uint64_t samples;   /* area samples per surface; 0 = 10 per vertex, >= 10000;
                           at most SRS_DISTANCE_SAMPLES_MAX */
} srs_distance_options;

typedef struct {
    double rms, mean, hausdorff;  /* symmetric: the larger one-sided value */
    double rms_ab, rms_ba, mean_ab, mean_ba, hausdorff_ab, hausdorff_ba;
    double diagonal;    /* bounding-box diagonal of A, the PSNR reference */
    double psnr;        /* 20 log10(diagonal / rms) dB; +inf when rms == 0 */
    uint64_t samples_a, samples_b;
    double area_a, area_b;         /* surface areas */
    uint64_t vertices_a, faces_a;  /* of the measured meshes */
    uint64_t vertices_b, faces_b;
    int srm_a, srm_b;              /* the input was a .srm ... */
    unsigned level_a, level_b;     /* ... and this is its level measured (N) */
} srs_distance_result;

/*
 * Symmetric surface distance between meshes a and b (a .srm counts as its
 * finest level) by area-weighted sampling against a spatial index
 * (docs/spec/DISTANCE.md); deterministic for any thread count. Errors: those of
 * srs_import's parsing or srs_export's container checks, SRS_E_ARG
 * (zero-area surface, non-finite coordinates), SRS_E_NOMEM, SRS_E_IO (a
 * temporary file). Memory: both meshes as flat arrays plus one index; a
 * .srm input's arrays, the index and its scratch within the context's
 * memory budget (temporary files beyond it, the same results bit for bit);
 * a text mesh's arrays as parsed, in memory. Safe for untrusted input.
 */
SRS_API int srs_distance(srs_ctx *ctx, const srs_input *a, const srs_input *b,
                         const srs_distance_options *opts, srs_distance_result *result);

/* ---- coding reports: what srs_encode and srs_decode did --------------- */
/* Largest srs_encode_options.base_bits. */
#define SRS_BASE_BITS_MAX 31

typedef struct {
    uint64_t vertices;       /* of M^N (the bits-per-vertex denominator) */
    double q;                /* quantisation step used */
    unsigned planes;         /* bit planes of the magnitudes (0: all zero) */
    unsigned planes_done;    /* complete planes within the budget */
    int truncated;           /* the budget cut the coefficient stream */
    uint64_t decisions;      /* coded binary decisions */
    uint64_t header_bytes, base_bytes, payload_bytes;
    uint64_t total_bytes;    /* header + base mesh + coefficients */
    unsigned base_bits;      /* grid of the base positions (0: exact float64) */
    uint64_t min_bytes;      /* header + base mesh: the smallest budget (max_bytes,
                                or max_bpv * vertices / 8) that encodes. Also
                                filled, with vertices, header_bytes and
                                base_bytes, when srs_encode_ex fails with
                                SRS_E_ARG because the budget is below it */
    uint32_t blocks;         /* coefficient blocks coded (the "encode block" total) */
    unsigned layers;         /* quality layers in the stream */
    int optimized;           /* a .srm: 1 if coded after the optimized
                                transform, 0 the classical (with
                                SRS_ENCODE_SCHEME_AUTO: the one chosen; 1
                                also for auto's kinds per level); a
                                .srw (its own scheme): -1 */
    uint32_t fitted_levels;  /* 0 unless SRS_ENCODE_SCHEME_AUTO chose a kind
                                per level (docs/notes/RD.md §5d): then bit j
                                set when level j was lifted with fitted
                                weights, classical otherwise (optimized 1) */
} srs_encode_summary;

/* srs_encode, and on success *summary says what the stream holds; on
 * failure *summary is zeroed, except for a budget below header + base mesh
 * (SRS_E_ARG): then min_bytes, vertices, header_bytes and base_bytes say
 * what the least budget is. summary may be NULL (then it is srs_encode). */
SRS_API int srs_encode_ex(srs_ctx *ctx, const srs_input *in, const srs_encode_options *opts,
                          srs_output *out, srs_encode_summary *summary);

typedef struct {
    double q;                /* quantisation step of the stream */
    unsigned levels;         /* N of the coded mesh */
    unsigned level;          /* the level written */
    unsigned planes, planes_done;
    int prefix;              /* the input ends before the coefficient stream does */
    int complete;            /* every coded decision was decoded */
    uint64_t decisions;      /* binary decisions decoded */
    uint64_t header_bytes, base_bytes;
    uint64_t payload_bytes;  /* coefficient bytes announced by the header */
    uint64_t payload_used;   /* coefficient bytes present in the input */
    uint32_t blocks;         /* coefficient blocks of the stream (the "decode block" total) */
    unsigned layers;         /* quality layers of the stream */
    uint64_t bytes_read;     /* input bytes read: header, base mesh, layer tables
                                and the chunks of the blocks decoded */
    uint32_t blocks_read;    /* blocks decoded (a region: those it needs) */
    uint32_t region_faces;   /* a region: the base faces its box selects */
} srs_decode_summary;

/* srs_decode, and on success *summary says how much of the stream was
 * decoded; on failure *summary is zeroed. summary may be NULL (then it is
 * srs_decode). */
SRS_API int srs_decode_ex(srs_ctx *ctx, const srs_input *in, const srs_decode_options *opts,
                          srs_output *out, srs_decode_summary *summary);

/* ---- rate-distortion sweep -------------------------------------------- */
/* Most rates of one sweep; most samples of srs_distance_options. */
#define SRS_RD_RATES_MAX 256
#define SRS_DISTANCE_SAMPLES_MAX 10000000000ull
/* srs_rd_options.schemes: a set of these (0 = classical and optimized).
 * SRS_RD_AUTO: encode's SRS_ENCODE_SCHEME_AUTO at each rate, one encode
 * per rate within its budget (not prefixes of one stream). */
enum { SRS_RD_CLASSICAL = 1, SRS_RD_OPTIMIZED = 2, SRS_RD_AUTO = 4 };

typedef struct {
    const double *rates;  /* target bits per vertex of M^N, each positive and
                             finite; NULL = 0.25 0.5 1 1.5 2 3 4 6 8 */
    size_t nrates;        /* 1..SRS_RD_RATES_MAX with rates */
    unsigned schemes;     /* SRS_RD_* bits; 0 = both (classical first) */
    double q;             /* stream step; 0 = bbox diagonal * 2^-quant_bits */
    unsigned quant_bits;  /* 1..52 with q == 0; 0 = default (16) */
    int use_base_bits;    /* as srs_encode_options */
    unsigned base_bits;
    uint64_t samples;     /* as srs_distance_options */
} srs_rd_options;

typedef struct {
    double target_bpv;    /* the rate asked for */
    uint64_t bytes;       /* prefix decoded: floor(target_bpv * V / 8), or
                             the whole stream when it is shorter */
    double bpv;           /* 8 * bytes / V: the rate spent */
    int full;             /* the prefix is the whole stream */
    int decoded;          /* 0: the prefix ends inside the header and base
                             mesh (no mesh; dist holds NaN) */
    unsigned planes_done; /* complete bit planes in the prefix */
    srs_distance_result dist; /* original (A) against the decoded M^N (B) */
    int optimized;        /* the stream's scheme as srs_encode_summary's
                             (the auto curve: the one kept at this rate) */
    uint32_t fitted_levels; /* as srs_encode_summary's */
} srs_rd_sample;

typedef struct {
    int optimized;              /* the scheme of this curve; -1 auto */
    const char *scheme;         /* "classical", "optimized" or "auto" (static) */
    srs_encode_summary stream;  /* the whole (untruncated) stream; auto: the
                                   stream of the highest rate that decodes */
    srs_rd_sample *samples;     /* nrates, in the order of the rates */
} srs_rd_curve;

typedef struct {
    uint64_t vertices, faces; /* of M^N */
    unsigned levels;          /* N */
    double diagonal;          /* bounding-box diagonal of the input */
    size_t nrates;
    unsigned ncurves;         /* 1 to 3, in the order classical, optimized, auto */
    srs_rd_curve curves[3];
} srs_rd_summary;

/*
 * The rate-distortion sweep of a geometry file (.srm; SRS_E_KIND
 * otherwise): per scheme ONE stream is encoded as srs_encode does, its
 * prefixes are decoded at each rate (SRS_RD_AUTO: at each rate the stream
 * srs_encode with SRS_ENCODE_SCHEME_AUTO and that budget gives, decoded
 * whole), and each decoded M^N is measured
 * against the input as srs_distance does (docs/notes/RD.md). opts may be
 * NULL (defaults). Deterministic for any thread count. Errors: SRS_E_ARG
 * (NULL summary; no rate, more than SRS_RD_RATES_MAX, a rate not positive
 * and finite, unknown scheme bits, bad q or base_bits), and those of
 * srs_encode and srs_distance. Memory: one stream, the input and one
 * decoded mesh as flat arrays, plus the codec's and the distance's O(V).
 * On success release *summary with srs_rd_summary_free; on failure it is
 * empty. Safe for untrusted input.
 */
SRS_API int srs_rd(srs_ctx *ctx, const srs_input *in, const srs_rd_options *opts, srs_rd_summary *summary);
/* Frees the samples and empties *summary; NULL ctx or summary: no-op. */
SRS_API void srs_rd_summary_free(srs_ctx *ctx, srs_rd_summary *summary);

/* ---- line plots (SVG) -------------------------------------------------- */
#define SRS_PLOT_MAX_SERIES 16
#define SRS_PLOT_MAX_POINTS 100000

typedef struct {
    const char *label;   /* legend text (escaped on output); NULL = "" */
    size_t n;
    const double *x, *y; /* n points; a non-finite coordinate is not drawn
                            and breaks the line */
    int dashed;          /* a dashed line (e.g. a reference curve) */
} srs_plot_series;

typedef struct {
    const char *title, *xlabel, *ylabel; /* NULL = none */
    unsigned width, height;              /* pixels; 0 = 800 x 500 */
    int x_from_zero, y_from_zero;        /* include 0 in the axis range */
} srs_plot_options;

/*
 * Writes a line plot of ns series as one standalone SVG 1.1 document: axes
 * with round ticks covering every finite point, grid, title, axis labels,
 * a legend; each series in its own colour and marker (what `srstream rd
 * --svg` draws). Errors: SRS_E_ARG (NULL opts, series NULL with ns > 0,
 * more than SRS_PLOT_MAX_SERIES series or SRS_PLOT_MAX_POINTS points in
 * one, points without x or y, a size outside 200..10000 pixels), SRS_E_NOMEM,
 * the output's errors.
 */
SRS_API int srs_plot_svg(srs_ctx *ctx, const srs_plot_options *opts, const srs_plot_series *series,
                         size_t ns, srs_output *out);

/* ---- remesh: any triangle mesh -> a semi-regular .srm ------------------ */
typedef struct {
    unsigned levels;        /* subdivision levels N, 1..10 (0: SRS_E_ARG) */
    uint64_t base_faces;    /* target faces of the base mesh; 0 = 1 % of the
                               input's (at least 8) */
    double base_error;      /* > 0: simplify while a collapse stays within
                               this distance to the input (relative to the
                               input's bounding-box diagonal) instead */
    double weld;            /* merge vertices in the same cell of this size
                               first (0: exact duplicates only) */
    unsigned relax_iters;   /* tangential relaxation sweeps per level; 0 = 4 */
    int no_relax;           /* no relaxation */
    int float32;            /* store coordinates as float32 */
    int zstd_level;         /* 0 = uncompressed */
    int no_measure;         /* skip the surface distance to the input */
    int butterfly;          /* predict each new vertex by the Butterfly rule
                               on the previous level; 0 = at its parent
                               edge's midpoint */
} srs_remesh_options;

typedef struct {
    uint64_t input_vertices, input_faces; /* after welding and cleaning */
    uint64_t welded_vertices, dropped_faces;
    int genus;
    uint32_t boundary_loops, components;
    uint32_t base_vertices, base_faces, base_flips;
    double base_min_angle;  /* degrees */
    uint32_t base_off_surface; /* base faces 90 degrees or more off the input normal */
    unsigned tries;         /* remeshes made: without base_faces/base_error the
                               base grows by 1.5x until the Hausdorff distance
                               is at most 0.45 % of the diagonal (at most 6) */
    double gap;             /* that Hausdorff distance / diagonal, as accepted */
    unsigned levels;
    uint64_t vertices, faces;             /* of M^N */
    uint64_t ray_hits, closest_point_fallbacks;
    uint64_t flipped_faces; /* faces of M^N 90 degrees or more off the input's
                               normal: always 0 (a remesh with folds is refused) */
    int measured;           /* the four figures below are set */
    double rms, hausdorff, diagonal, psnr; /* surface distance to the input,
                               diagonal of the input, 20 log10(diagonal / rms) */
    int butterfly;          /* the prediction used: 1 Butterfly, 0 midpoint (the
                               other than requested when that one left folds, or,
                               measured, was over 0.45 % of the diagonal away) */
    unsigned relax;         /* relaxation sweeps per level used: relax_iters, or
                               half of them, or 0, when both predictions left folds
                               (or were that far) */
} srs_remesh_report;

/*
 * Remeshes any triangle mesh (OBJ/PLY/OFF; polygons are fan-triangulated by
 * the parsers) into a semi-regular mesh written as a .srm: a base mesh by
 * quadric simplification with the input's genus, boundary loops and
 * components, then N levels of 1-to-4 subdivision with every new vertex on
 * the input surface (docs/spec/REMESH.md). Deterministic. Errors: the
 * parsers', SRS_E_TOPOLOGY (non-manifold input after welding, naming the
 * element; no base with the input's topology; a remesh whose faces still
 * fold over the input with every variant, nothing written), SRS_E_ARG (options, empty
 * or degenerate input), SRS_E_LIMIT (also a mem_budget under the remesh's
 * estimate of its need, refused at the start with the size in the
 * message), SRS_E_NOMEM, SRS_E_IO. report may be NULL. Memory: the input,
 * two indexes over it and M^N in RAM.
 */
SRS_API int srs_remesh(srs_ctx *ctx, const srs_input *in, srs_format format,
                       const srs_remesh_options *opts, srs_output *out, srs_remesh_report *report);

#ifdef __cplusplus
}
#endif
#endif /* SRSTREAM_H */
