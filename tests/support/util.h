/* util.h -- helpers shared by the unit tests (tests/util_*.c). */
#ifndef SRS_TEST_UTIL_H
#define SRS_TEST_UTIL_H

#include "core/core.h"
#include "mesh/basemesh.h"
#include "convert/gen.h"
#include "io/meshio.h"
#include <stdint.h>
#include <stddef.h>

/* A growable in-memory byte sink. */
typedef struct {
    unsigned char *data;
    size_t len, cap;
} tu_membuf;
srs_sink tu_membuf_sink(tu_membuf *b);
void tu_membuf_free(tu_membuf *b);

/* Writes bytes to a fresh file in $TMPDIR; returns its malloc'd path. */
char *tu_write_temp(const void *data, size_t len, const char *suffix);
/* Reads a whole file; NULL if it cannot. */
unsigned char *tu_read_file(const char *path, size_t *len);

/* Every record of levels 0..N of a container in file order, 3 doubles each
 * (malloc'd; *nrec gets the count), or NULL if a read fails. */
typedef struct srs_file srs_file;
double *tu_read_all_records(srs_file *f, uint64_t *nrec);

/* Deterministic PRNG (splitmix64). */
uint64_t tu_rand(uint64_t *state);

/* ---- util_gen.c: generated containers, bytes opened as containers ---- */

/* srs_gen_defaults, then base (NULL keeps the default) and levels. */
void tu_gen_params(srs_gen_params *p, const char *base, unsigned levels);
/* The same with refinement `refine` and a clearly visible seeded
 * displacement (amplitude 0.05): a surface with real detail. */
void tu_gen_displaced(srs_gen_params *p, const char *base, unsigned levels, int refine, uint64_t seed);
/* Opens len bytes as a container through a fresh temporary file. With path
 * NULL the file is unlinked at once (the open file keeps the data); else
 * *path gets its malloc'd name, for tu_close_temp. Returns the code of
 * srs_file_open_path (*f NULL unless SRS_OK), SRS_E_IO if the file cannot
 * be written. */
int tu_open_temp(srs_ctx *ctx, const void *data, size_t len, char **path, srs_file **f);
/* srs_file_close(f), then unlink and free path (either may be NULL). */
void tu_close_temp(srs_file *f, char *path);
/* The bytes of b opened by tu_open_temp (unlinked at once); NULL if that fails. */
srs_file *tu_open_membuf(srs_ctx *ctx, const tu_membuf *b);
/* The container srs_gen_write makes of p, opened as by tu_open_temp; NULL
 * if generating or opening fails (the context holds the message). */
srs_file *tu_gen_file(srs_ctx *ctx, const srs_gen_params *p, char **path);

/* ---- util_geom.c ---- */

/* Diagonal of the bounding box of n points (x: 3n doubles). */
double tu_bbox_diag(const double *x, uint64_t n);

/* ---- util_mesh.c ---- */

/* The mesh file at path, parsed (format from its name) into m (which the
 * caller frees with srs_flatmesh_free): SRS_OK, srs_mesh_parse's code, or
 * -1 when the file cannot be read. */
int tu_parse_file(srs_ctx *ctx, const char *path, srs_flatmesh *m);
/* The same mesh imported as a float64 .srm with default options, appended
 * to srm: SRS_OK, the parser's or importer's code, or -1 as above. */
int tu_import_file(srs_ctx *ctx, const char *path, tu_membuf *srm);

/* ---- util_alloc.c ---- */

/* Bytes an allocator from tu_counting_allocator holds now, and their peak. */
typedef struct {
    size_t cur, peak;
} tu_counter;
/* An srs_allocator over malloc that keeps *c up to date. */
srs_allocator tu_counting_allocator(tu_counter *c);

/* ---- util_records.c: what the container tests write ---- */

/* Component k of record i of level l: a full-mantissa double in about
 * [-1.85, 1.85), or with smooth a compressible one; deterministic. */
double tu_record_val(unsigned l, uint64_t i, int k, int smooth);
/* out[3 j + k] = tu_record_val(l, first + j, k, smooth) for j < n. */
void tu_record_fill(double *out, unsigned l, uint64_t first, uint64_t n, int smooth);
/* A tetrahedron (closed) or a square of two triangles (open, one corner
 * lifted), with positions. */
enum { TU_TETRA, TU_SQUARE };
int tu_small_mesh(srs_ctx *ctx, int which, srs_basemesh *m);
/* The base mesh of a built-in generator base ("octahedron", "disk", ...;
 * gen.h), with its positions. */
int tu_builtin_mesh(srs_ctx *ctx, const char *name, srs_basemesh *m);

#endif
