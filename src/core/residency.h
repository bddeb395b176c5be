/*
 * residency.h -- keeps the process's resident set near a limit while passes
 * stream through file-backed mappings (spilled working arrays, the mapped
 * input container).
 *
 * Pages of a shared file mapping, or of a read-only private one, can be
 * dropped from the resident set at any time without losing data: the next
 * access faults them back from the page cache or the file. A guard holds the
 * registered regions and the limit. The bound comes from the passes
 * themselves: every loop that streams through memory that may be mapped
 * reports what it touched (srs_rss_touch, one relaxed atomic add), and each
 * time the reports of all threads together cross another quantum, the
 * reporting thread samples the resident set (/proc/self/statm) and, above
 * the limit, drops every registered region (madvise MADV_DONTNEED). So the
 * resident set stays within limit + (threads + 1) * quantum, whatever the
 * scheduler does: no pass runs ahead of its own checks. A thread sampling
 * every millisecond remains as a safety net for loops that do not report (it
 * may run late on a busy machine; the in-pass checks do not). Anonymous
 * memory (RAM stores, heap) is never touched: callers keep it within the
 * budget (store.h: one pool for working arrays and the LAD's scratch).
 * docs/notes/PERF.md, "Memory model".
 *
 * Registration and the drops are serialised by a mutex, so a region is never
 * dropped after srs_rss_guard_remove returns (the caller may then unmap it).
 */
#ifndef SRS_RESIDENCY_H
#define SRS_RESIDENCY_H

#include "core/core.h"

typedef struct srs_rss_guard srs_rss_guard;

/* Starts a guard for `limit` resident bytes, checked every `quantum` reported
 * bytes (0: limit / 32, at least 1 MiB). Where /proc/self/statm cannot be
 * read the guard is inert (no thread, no checks) but valid. NULL-safe to
 * free. */
int srs_rss_guard_start(srs_ctx *ctx, uint64_t limit, srs_rss_guard **out);
int srs_rss_guard_start_q(srs_ctx *ctx, uint64_t limit, uint64_t quantum, srs_rss_guard **out);
/* Tests: stops the sampling thread now, so that only the passes' own checks
 * (srs_rss_tick) keep the bound; a loop that touches mapped memory without
 * reporting it then shows in the resident set. NULL-safe. */
void srs_rss_guard_no_net(srs_rss_guard *g);
/* Stops the thread and frees the guard; registered regions are forgotten. */
void srs_rss_guard_stop(srs_rss_guard *g);

/* Registers [addr, addr + len): a MAP_SHARED file mapping or a PROT_READ
 * private file mapping, nothing else. NULL guard: no-op. */
int srs_rss_guard_add(srs_rss_guard *g, const void *addr, size_t len);
/* Forgets the region starting at addr; returns before any further drop of it. */
void srs_rss_guard_remove(srs_rss_guard *g, const void *addr);

/* Declares `bytes` of resident memory outside the registered regions that
 * something else bounds (a store pool's RAM share). While the floor plus
 * every registered byte fits within the limit, neither the thread nor
 * srs_rss_tick samples the resident set: nothing could be dropped. */
void srs_rss_guard_floor(srs_rss_guard *g, uint64_t bytes);

/* Number of times the guard dropped its regions (for reports and tests). */
uint64_t srs_rss_guard_trims(const srs_rss_guard *g);
/* Number of resident-set samples taken by srs_rss_tick (not by the thread). */
uint64_t srs_rss_guard_checks(const srs_rss_guard *g);
/* The highest resident set (bytes) one of those samples read, before any
 * drop: what the passes let accumulate between two of their checks. */
uint64_t srs_rss_guard_seen(const srs_rss_guard *g);

/*
 * Reports that the calling thread touched about `bytes` of memory that may
 * be mapped (spilled stores, the input file). Thread-safe; NULL guard or an
 * inert one: no-op. Cheap enough to call once per row of a pass, not once
 * per record.
 */
void srs_rss_tick(srs_rss_guard *g, uint64_t bytes);

/* Same through the guard of the operation running on ctx (ctx->rss), so
 * passes need no extra argument; worker threads' context copies share it. */
static inline void srs_rss_touch(const srs_ctx *ctx, uint64_t bytes)
{
    if (ctx && ctx->rss) srs_rss_tick(ctx->rss, bytes);
}

/* The calling pass is done with [addr, addr + len) for a while: if the range
 * lies in a region registered with ctx's guard, its whole pages leave the
 * resident set now (contents kept). Anything else (heap, RAM stores, no
 * guard) is left alone, so callers need not know where an array lives. */
void srs_rss_done(const srs_ctx *ctx, const void *addr, size_t len);

/* Records between two reports in per-record loops (srs_rss_touch). */
#define SRS_RSS_STRIDE 4096
/* What one scattered access to mapped memory may bring into the resident
 * set: the kernel maps the whole page-cache folio around a fault, and on
 * file systems with large folios (ext4, xfs) that is up to 2 MiB. Sparse
 * readers (stencils across base edges, rows listed by index) report this
 * much per access. */
#define SRS_RSS_PROBE ((uint64_t)2 << 20)

/* How near a window's edge a probe also reports the next window: a stencil
 * or ring around the probed point reaches a few rows of its patch either
 * side (a row of level 13 is 192 KiB). */
#define SRS_RSS_PROBE_NEAR ((uint64_t)256 << 10)

/*
 * Scattered accesses, reported by where they land rather than by count: the
 * region of ctx's guard that holds addr (NULL for memory the guard does not
 * know, RAM stores and heap, and without a guard), looked up once per task,
 * then one srs_rss_probe per scattered access. A probe reports
 * SRS_RSS_PROBE only the first time it meets a folio window (and a window
 * within SRS_RSS_PROBE_NEAR of it) since the guard last dropped that
 * window: a window already mapped cannot map again. So a pass across base
 * edges costs one check per new window, not one per stencil. The region
 * stays valid until it is removed from the guard (its store freed).
 */
typedef struct srs_rss_region srs_rss_region;
const srs_rss_region *srs_rss_region_of(const srs_ctx *ctx, const void *addr);
void srs_rss_probe(const srs_rss_region *r, const void *addr);
/* Someone dropped [addr, addr + len) of a registered region directly
 * (srs_store_drop): its windows are probed afresh. NULL guard: no-op. */
void srs_rss_guard_dropped(srs_rss_guard *g, const void *addr, size_t len);

/* memset in steps of 1 MiB, each reported: a big fill of a spilled array
 * faults pages in faster than anything else. */
void srs_rss_memset(const srs_ctx *ctx, void *p, int c, size_t bytes);

/* Makes g the guard of operations on ctx; returns the previous one, which the
 * caller restores when its operation ends (so nested runs keep the outer
 * guard's meaning). */
srs_rss_guard *srs_rss_attach(srs_ctx *ctx, srs_rss_guard *g);

/* The process's resident set in bytes, or 0 if unknown. */
uint64_t srs_resident_bytes(void);

#endif
