/*
 * store.h -- big working arrays within a memory budget.
 *
 * A store is one contiguous, writable block of bytes. While the pool's budget
 * allows, it lives in RAM (srs_malloc); beyond the budget it is a shared
 * mapping of an unlinked temporary file in $TMPDIR (default /tmp), so the
 * kernel pages it to disk instead of the process growing without bound. The
 * file is unlinked before its first byte is written: it disappears when the
 * store is freed, and also when the process dies on any path.
 *
 * The pool only accounts; it owns no memory. A transform run has one pool
 * for all its anonymous O(mesh) memory: the level arrays and the LAD fits'
 * scratch (lad.h, srs_lad2_fit_pool). One pool per transform run;
 * stores of one pool must be allocated and freed from one thread (their
 * contents may be read and written by many threads).
 */
#ifndef SRS_STORE_H
#define SRS_STORE_H

#include "core/core.h"
#include "core/residency.h"

typedef struct srs_store_pool {
    uint64_t budget;      /* bytes that RAM stores may use together */
    uint64_t ram_bytes;   /* RAM stores currently allocated */
    uint64_t file_bytes;  /* file stores currently allocated */
    uint64_t peak_ram;    /* high-water marks, for reports */
    uint64_t peak_file;
    uint32_t spills;      /* number of stores that went to a file */
    int force_file;       /* tests: every store goes to a file */
    srs_rss_guard *guard; /* file stores are registered with it; may be NULL */
} srs_store_pool;

typedef struct {
    void *data;           /* NULL for an empty or freed store */
    size_t bytes;
    int fd;               /* temporary file, -1 for a RAM store */
    int view;             /* aliases part of another store (srs_store_view) */
    srs_store_pool *pool;
} srs_store;

/* An empty pool with the given budget (bytes). */
void srs_store_pool_init(srs_store_pool *pool, uint64_t budget);

/*
 * Allocates a store of `bytes` bytes (contents unspecified; file stores read
 * as zero). RAM if pool->ram_bytes + bytes fits the budget, else a temporary
 * file. bytes == 0 gives an empty store (data NULL). On failure (SRS_E_NOMEM,
 * SRS_E_IO naming the directory) *out is an empty store.
 */
int srs_store_alloc(srs_ctx *ctx, srs_store_pool *pool, size_t bytes, srs_store *out);

/* Allocates a store of count*3 doubles (a flat level array, or records);
 * overflow is SRS_E_NOMEM. */
int srs_store_alloc_xyz(srs_ctx *ctx, srs_store_pool *pool, uint64_t count, srs_store *out);

/* Resizes s to `bytes` (contents kept up to the smaller size): a new store
 * from s's pool, RAM or file as the pool decides, then a copy. On failure s
 * is unchanged. */
int srs_store_resize(srs_ctx *ctx, srs_store *s, size_t bytes);

/*
 * A store aliasing bytes [offset, offset + bytes) of `parent`, for arrays
 * that take the place of a part of the parent nothing uses any more: its
 * pages are in memory already (no fresh pages to fault in and zero) and in
 * the budget already (the view is not accounted). Freeing a view only
 * empties it; dropping it drops that range of a spilled parent. The parent
 * must outlive it. SRS_E_ARG if the range is outside the parent.
 */
int srs_store_view(srs_ctx *ctx, const srs_store *parent, size_t offset, size_t bytes,
                   srs_store *out);
/* The smallest multiple of 3 doubles (one record) and of the page size at or
 * above `offset`: view offsets there keep a view's records whole and its
 * drops page-aligned. */
size_t srs_store_view_align(size_t offset);
/* Frees the store (and removes its file); a freed or empty store is a no-op. */
void srs_store_free(srs_ctx *ctx, srs_store *s);

/*
 * Drops the pages of bytes [offset, offset + len) from the resident set while
 * keeping their contents (they are read back from the file on the next
 * access): for processed ranges that will be needed only much later. Only
 * whole pages inside the range are dropped. RAM stores: no-op.
 */
void srs_store_drop(srs_store *s, size_t offset, size_t len);

/* 1 if the store lives in a temporary file. */
static inline int srs_store_is_file(const srs_store *s) { return s->fd >= 0; }

#endif
