/*
 * meshio.h -- flat triangle meshes in the OBJ, PLY and OFF formats: parsing
 * untrusted input into an indexed mesh, and a streaming writer with bounded
 * memory. Internal; not installed. Format details: docs/spec/MESHIO.md.
 */
#ifndef SRS_MESHIO_H
#define SRS_MESHIO_H

#include "core/core.h"
#include "core/store.h"

#include <stdarg.h>

/* An indexed triangle mesh: nv positions (x, y, z), nf triangles of 0-based
 * vertex indices, counter-clockwise as stored in the file. */
typedef struct {
    uint64_t nv, nf;
    double *pos;   /* nv*3 */
    uint32_t *tri; /* nf*3 */
    unsigned dropped; /* SRS_DROPPED_* bits: what the parser skipped */
} srs_flatmesh;

typedef enum { SRS_FMT_AUTO, SRS_FMT_OBJ, SRS_FMT_PLY, SRS_FMT_OFF } srs_mesh_format;

/* Format from a file name or a bare extension ("x.obj", "PLY", ".off"),
 * case-insensitive; SRS_FMT_AUTO when not recognised (or NULL). */
srs_mesh_format srs_mesh_format_from_name(const char *path_or_ext);

/* Format from the first bytes of a file: "ply" line -> PLY, an OFF keyword or
 * a first line of 2-3 integers -> OFF, a first statement that is an OBJ
 * keyword -> OBJ; SRS_FMT_AUTO when none fits. Reads at most len bytes. */
srs_mesh_format srs_mesh_format_sniff(const void *data, size_t len);

/* Parses len bytes (not NUL-terminated; never read past len) in format fmt
 * (SRS_FMT_AUTO: sniffed). On success *out owns its arrays (free with
 * srs_flatmesh_free). On failure returns SRS_E_PARSE (malformed data, with
 * the line or element in the message), SRS_E_LIMIT (more vertices than
 * ctx->limits.max_vertices or than 32-bit indices can address),
 * SRS_E_UNSUPPORTED (binary OFF, 4D OFF) or SRS_E_NOMEM, and *out is empty. */
int srs_mesh_parse(srs_ctx *ctx, const void *data, size_t len, srs_mesh_format fmt,
                   srs_flatmesh *out);
/* A parser is at p of the input that ends at end: progress of the "parse
 * bytes" stage of srs_mesh_parse (call it every thousand rows or so). */
void srs_parse_at(srs_ctx *ctx, const char *p, const char *end);
void srs_flatmesh_free(srs_ctx *ctx, srs_flatmesh *m);

/*
 * srs_mesh_parse with the arrays in stores of pool (RAM within its budget,
 * unlinked temporary files beyond it): *out points into *pos and *tri,
 * which the caller frees (srs_store_free), not *out -- the conventions of
 * srs_file_flatmesh_pool, so that one loader serves text meshes and .srm
 * files alike. Every parser reads data front to back and fills both arrays
 * front to back, and reports what it touched (srs_rss_touch): with data a
 * file mapping registered with the operation's guard (budget.h), the
 * resident set stays within the budget whatever the mesh size. On failure
 * both stores are empty and *out is zeroed. Errors as srs_mesh_parse, plus
 * SRS_E_IO for a temporary file that cannot be made or grown.
 */
int srs_mesh_parse_pool(srs_ctx *ctx, const void *data, size_t len, srs_mesh_format fmt,
                        srs_store_pool *pool, srs_store *pos, srs_store *tri, srs_flatmesh *out);

/*
 * Copies everything readable from fd (a pipe, a terminal, a socket: what
 * cannot be mapped) into an unlinked temporary file in $TMPDIR and maps it
 * read-only: *map, *len (munmap(*map, *len) when done; nothing when *len is
 * 0, *map then ""). More than max_bytes (0: no limit) is SRS_E_LIMIT; name
 * (such as "<fd 0>") begins the messages about the input.
 * Memory: one 1 MiB buffer; the temporary file takes the input's size on
 * disk until the mapping goes. Failures (SRS_E_IO naming the directory or
 * the errno, SRS_E_LIMIT, SRS_E_NOMEM) leave nothing behind.
 */
int srs_mesh_spool_fd(srs_ctx *ctx, int fd, const char *name, uint64_t max_bytes, const void **map,
                      size_t *len);

/*
 * Streaming writer. Memory is one ~256 KiB buffer whatever the mesh size;
 * output reaches the sink strictly sequentially. The caller announces the
 * counts, then gives exactly nv vertices, then exactly nf faces, in any
 * number of calls, then calls finish. Any misuse (wrong totals, a face
 * before the last vertex, an index >= nv, a non-finite coordinate) returns
 * SRS_E_ARG; after a failure every call returns the first error.
 * OBJ and OFF coordinates are the shortest decimals that read back to the
 * same doubles, so parsing gives back every bit. PLY coordinates are
 * float32 properties by default (what PLY readers such as Draco's take;
 * text: the shortest decimal of the float, binary: its bits; a coordinate
 * beyond the float32 range is SRS_E_ARG), or float64 with ply_float64
 * (every bit kept, as in OBJ/OFF).
 * binary is only valid with SRS_FMT_PLY (binary_little_endian 1.0).
 */
typedef struct {
    srs_mesh_format format;
    int binary;      /* PLY only */
    int ply_float64; /* PLY: `property double x` (every bit); 0 = float32 */
} srs_mesh_write_opts;
/* format and binary as given, PLY float32. */
void srs_mesh_write_defaults(srs_mesh_write_opts *o, srs_mesh_format fmt, int binary);

typedef struct srs_mesh_writer srs_mesh_writer;
int srs_mesh_writer_open_opts(srs_ctx *ctx, srs_sink sink, const srs_mesh_write_opts *o,
                              uint64_t nv, uint64_t nf, srs_mesh_writer **out);
/* srs_mesh_writer_open_opts with srs_mesh_write_defaults. */
int srs_mesh_writer_open(srs_ctx *ctx, srs_sink sink, srs_mesh_format fmt, int binary,
                         uint64_t nv, uint64_t nf, srs_mesh_writer **out);
int srs_mesh_writer_vertices(srs_mesh_writer *w, const double *xyz, uint64_t n);
int srs_mesh_writer_faces(srs_mesh_writer *w, const uint32_t *tri, uint64_t n);
/* Checks the totals and flushes; the writer must still be freed. */
int srs_mesh_writer_finish(srs_mesh_writer *w);
void srs_mesh_writer_free(srs_mesh_writer *w);

/* Writes a whole flat mesh (open, vertices, faces, finish, free). */
int srs_mesh_write_with(srs_ctx *ctx, srs_sink sink, const srs_mesh_write_opts *o,
                        const srs_flatmesh *m);
/* The same with srs_mesh_write_defaults. */
int srs_mesh_write(srs_ctx *ctx, srs_sink sink, srs_mesh_format fmt, int binary,
                   const srs_flatmesh *m);

/* ---- shared by io_obj.c, io_ply.c, io_off.c (io_common.c) --------------- */

/* Longest record (one vertex or face, text or binary) a codec writes. */
#define SRS_IO_MAX_RECORD 128

/* State of the srs_scan_* slow path (zero-initialise, srs_numscan_done
 * after); the number printer below checks its output with it. */
typedef struct {
    void *c_locale; /* locale_t, made on first use */
} srs_numscan;
void srs_numscan_done(srs_numscan *ns);

/* How a writer writes: binary (PLY), float32 coordinates (PLY), and the
 * number scanner of its round-trip checks. */
typedef struct {
    int binary, float32;
    srs_numscan *ns;
} srs_io_wfmt;

/* One format: its parser and the pieces of its writer. header() returns the
 * header length (at most cap) for the announced counts; vertex() and face()
 * write one record at p (SRS_IO_MAX_RECORD bytes available) and return the
 * end. Indices given to face() are 0-based and already validated. */
/* Where a parser's arrays go: ctx's allocator (pool NULL), or stores of
 * pool, *pos and *tri (srs_mesh_parse_pool). */
typedef struct {
    srs_flatmesh *m;
    srs_store_pool *pool;
    srs_store *pos, *tri;
} srs_parse_dest;

typedef struct {
    const char *name;
    int (*parse)(srs_ctx *ctx, const char *data, size_t len, const srs_parse_dest *d);
    size_t (*header)(char *buf, size_t cap, const srs_io_wfmt *f, uint64_t nv, uint64_t nf);
    char *(*vertex)(char *p, const srs_io_wfmt *f, const double *xyz);
    char *(*face)(char *p, int binary, const uint32_t *t);
} srs_mesh_codec;

extern const srs_mesh_codec srs_codec_obj, srs_codec_ply, srs_codec_off;

/* Number scanning over [*p, end): results of the srs_scan_* functions. */
enum {
    SRS_NUM_OK = 0,
    SRS_NUM_BAD,       /* not a number */
    SRS_NUM_NONFINITE, /* nan, inf, or a decimal beyond the double range */
    SRS_NUM_RANGE,     /* integer out of the int64 range */
    SRS_NUM_LONG,      /* number text longer than SRS_NUM_MAXLEN */
    SRS_NUM_NOMEM      /* the C locale for the slow path could not be made */
};
#define SRS_NUM_MAXLEN 1024


/* Parses a decimal floating-point number at *p: [+-]digits[.digits][(e|E)[+-]digits]
 * (".5" and "5." included), correctly rounded. On SRS_NUM_OK *p is advanced
 * past it; the caller checks what follows. Never reads at or past end. */
int srs_scan_double(srs_numscan *ns, const char **p, const char *end, double *out);
/* Parses [+-]digits into an int64. Same conventions. */
int srs_scan_int(const char **p, const char *end, int64_t *out);
/* What went wrong, for messages ("invalid number", ...); and the srs_error
 * code a scan status maps to (SRS_E_NOMEM or SRS_E_PARSE). */
const char *srs_num_problem(int status);
static inline int srs_num_code(int status)
{
    return status == SRS_NUM_NOMEM ? SRS_E_NOMEM : SRS_E_PARSE;
}
/* Is p at the end of a token: end, blank, newline or a '#' comment? */
static inline int srs_is_token_end(const char *p, const char *end)
{
    return p >= end || *p == ' ' || *p == '\t' || *p == '\r' || *p == '\n' || *p == '\v' ||
           *p == '\f' || *p == '#';
}
/* Scans the rest of a line [p, eol) up to a '#' comment: three coordinates
 * (scan_xyz), then any further numbers, which are checked and ignored (w,
 * colours). On failure returns the scan status with *bad at the offending
 * token, or SRS_NUM_BAD with *bad NULL when coordinates are missing; *got
 * counts the coordinates read. */
int srs_scan_xyz(srs_numscan *ns, const char *p, const char *eol, double xyz[3], int *got,
                 const char **bad);
/* Tokens on [p, eol) before a '#' comment. */
unsigned srs_count_tokens(const char *p, const char *eol);
int srs_scan_trailing_numbers(srs_numscan *ns, const char *p, const char *eol, const char **bad);
/* Text of a failed number for messages: up to 24 printable characters of the
 * token at p (non-printables as '?'), NUL-terminated in buf[32]. */
const char *srs_token_excerpt(char buf[32], const char *p, const char *end);

/* Whitespace inside a line (space, tab, CR, VT, FF); '\n' ends lines. */
static inline int srs_is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}
static inline const char *srs_skip_blank(const char *p, const char *end)
{
    while (p < end && srs_is_blank(*p)) p++;
    return p;
}
/* Start of the line after the one containing p (end if none). */
const char *srs_next_line(const char *p, const char *end);
/* End of the line at p: the '\n' or end. */
const char *srs_line_end(const char *p, const char *end);
/* Skips a UTF-8 byte order mark. */
const char *srs_skip_bom(const char *p, const char *end);

/* Writers of numbers, C locale whatever the host set: the shortest decimal
 * that reads back (strtod, strtof) to the same double or float (at most 24
 * bytes: "-1.2345678901234567e-308"), and decimal integers. Return the end. */
char *srs_put_double(srs_numscan *ns, char *p, double v);
char *srs_put_float(srs_numscan *ns, char *p, float v);
char *srs_put_u64(char *p, uint64_t v);
/* "x y z" (doubles, or floats when f->float32) and "3 a b c\n" (OFF and
 * ASCII PLY records). */
char *srs_put_xyz(const srs_io_wfmt *f, char *p, const double *xyz);
char *srs_put_counted_tri(char *p, const uint32_t *t);

/* Checked uint64 arithmetic: 0 on success, -1 on overflow. */
static inline int srs_mul_u64(uint64_t a, uint64_t b, uint64_t *out)
{
    if (a != 0 && b > UINT64_MAX / a) return -1;
    *out = a * b;
    return 0;
}
static inline int srs_add_u64(uint64_t a, uint64_t b, uint64_t *out)
{
    if (b > UINT64_MAX - a) return -1;
    *out = a + b;
    return 0;
}

/* Checks the announced counts against the limits and allocates d's arrays
 * (what every parser does once it knows nv and nf). fmt names the format. */
int srs_flatmesh_alloc(srs_ctx *ctx, const char *fmt, uint64_t nv, uint64_t nf,
                       const srs_parse_dest *d);
/* Fails with "<fmt>: no faces ..." when nf == 0 (every parser's last check). */
int srs_flatmesh_check_nonempty(srs_ctx *ctx, const char *fmt, const srs_flatmesh *m);
/* Fails with "<fmt> line <line>: <message>" (the line-based parsers' errors). */
int srs_mesh_fail_linev(srs_ctx *ctx, int code, const char *fmt_name, uint64_t line,
                        const char *fmt, va_list ap);

#endif
