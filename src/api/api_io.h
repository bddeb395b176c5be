/*
 * api_io.h -- the public srs_input / srs_output descriptors (srstream.h)
 * turned into what the internal modules take: bytes in memory for the text
 * mesh parsers, an srs_file for containers, an srs_sink for every writer.
 * Internal; used by the api*.c files only.
 */
#ifndef SRS_API_IO_H
#define SRS_API_IO_H

#include "container/container.h"
#include "core/budget.h"
#include "io/meshio.h"

/* SRS_OK, or SRS_E_ARG naming what is wrong with the descriptor. */
int srs_input_check(srs_ctx *ctx, const srs_input *in);
int srs_output_check(srs_ctx *ctx, const srs_output *out);

/* A name for messages: the path, "<fd N>", "<memory>" or "<callback>". */
const char *srs_input_name(const srs_input *in, char buf[32]);

/* The whole input as bytes: mapped (regular files), borrowed (memory) or
 * read into a buffer of ctx's allocator (pipes, callbacks). */
typedef struct {
    const void *data;
    size_t len;
    void *map;      /* munmap(map, len) on release */
    void *heap;     /* srs_free on release */
    int spooled;    /* map is a temporary copy of a pipe (srs_in_bytes_load_spooled) */
} srs_in_bytes;
int srs_in_bytes_load(srs_ctx *ctx, const srs_input *in, srs_in_bytes *b);
/* The same, but a descriptor that cannot be mapped (a pipe) is copied to an
 * unlinked temporary file and mapped (srs_mesh_spool_fd) rather than read
 * into RAM: what a bounded operation takes its text input through. */
int srs_in_bytes_load_spooled(srs_ctx *ctx, const srs_input *in, srs_in_bytes *b);
void srs_in_bytes_release(srs_ctx *ctx, srs_in_bytes *b);

/* Opens a container from any input (see srstream.h for what each kind
 * costs). have, when not NULL, holds bytes of `in` already loaded, which are
 * then used instead of reading the input again. */
int srs_in_open_file(srs_ctx *ctx, const srs_input *in, const srs_in_bytes *have,
                     srs_file **out);
/* Whether srs_in_open_file reads `in` through a temporary copy of its own
 * (memory, callback, SRS_INPUT_NO_MAP) rather than the caller's file; pipes
 * are spooled by the container reader, which says so itself. */
int srs_in_copied(const srs_input *in);

/* One operation's output. begin validates and prepares (PATH: creates the
 * temporary file) and gives the sink to write to; end commits when rc is
 * SRS_OK (PATH: rename into place) and otherwise undoes (PATH: unlink,
 * DYNAMIC: free), returning rc or the commit's error. */
typedef struct {
    srs_ctx *ctx;
    srs_output *out;
    int fd;         /* PATH: the temporary file; FD: out->fd */
    srs_commit *commit; /* PATH: the temporary file until commit */
} srs_out_state;
int srs_out_begin(srs_ctx *ctx, srs_output *out, srs_out_state *st, srs_sink *sink);
int srs_out_end(srs_out_state *st, int rc);

/* An opened container (srstream.h: srs_reader_open). An srs_input_reader
 * descriptor is opened again from `in` when that is the caller's file
 * (reopen), else copied from f's mapping. */
struct srs_reader_s {
    srs_ctx *ctx;
    srs_file *f;
    srs_input in;
    int reopen;
    int copied;     /* srs_in_copied(in) */
};

/* The summary of an open file (srs_info, srs_reader_summary). */
void srs_api_summarize(const srs_file *f, int verified, srs_file_summary *s);

/* ---- shared by the operations (api.c, api_transform.c, api_distance.c) -- */

/* Start of every operation: ctx non-NULL (else SRS_E_ARG, nothing recorded),
 * its error cleared, then the descriptors checked (NULL is SRS_E_ARG). */
int srs_api_begin(srs_ctx *ctx, const srs_input *in, const srs_output *out);
int srs_api_begin_in(srs_ctx *ctx, const srs_input *in);
int srs_api_begin_out(srs_ctx *ctx, const srs_output *out);
/* SRS_E_ARG "<what> is NULL". */
int srs_api_null(srs_ctx *ctx, const char *what);
/* A public mesh format as meshio's; AUTO takes the extension of name (when
 * not NULL), else stays AUTO (sniffed). SRS_FORMAT_SRM and unknown values
 * are SRS_E_ARG. */
int srs_api_mesh_format(srs_ctx *ctx, srs_format format, const char *name, srs_mesh_format *fmt);
/* in->path for PATH inputs, else NULL. */
const char *srs_api_input_path(const srs_input *in);
/* srs_mesh_parse of loaded bytes; a PATH input's name prefixes the message. */
int srs_api_parse_mesh(srs_ctx *ctx, const srs_input *in, const srs_in_bytes *b, srs_mesh_format fmt,
                       srs_flatmesh *mesh);
/* The same within a bounded operation: the arrays in stores of bud's pool
 * (srs_mesh_parse_pool: *mesh points into *pos and *tri, which the caller
 * frees), the mapped text registered with bud's guard while it is read. */
int srs_api_parse_mesh_pool(srs_ctx *ctx, const srs_input *in, const srs_in_bytes *b, srs_mesh_format fmt,
                            srs_budget *bud, srs_store *pos, srs_store *tri, srs_flatmesh *mesh);

#endif
