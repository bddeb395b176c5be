/*
 * residency.h -- keeps the process's resident set near a limit while passes
 * stream through file-backed mappings (spilled working arrays, the mapped
 * input container).
 *
 * Pages of a shared file mapping, or of a read-only private one, can be
 * dropped from the resident set at any time without losing data: the next
 * access faults them back from the page cache or the file. A guard owns a
 * thread that samples the resident set (/proc/self/statm) every couple of
 * milliseconds and, when it exceeds the limit, drops every registered region
 * (madvise MADV_DONTNEED). Passes therefore need no knowledge of memory: the
 * resident set stays within the limit plus what a pass touches between two
 * samples. Anonymous memory (RAM stores, heap) is never touched: callers keep
 * it within the budget themselves.
 *
 * Registration and the drops are serialised by a mutex, so a region is never
 * dropped after srs_rss_guard_remove returns (the caller may then unmap it).
 */
#ifndef SRS_RESIDENCY_H
#define SRS_RESIDENCY_H

#include "core.h"

typedef struct srs_rss_guard srs_rss_guard;

/* Starts a guard for `limit` resident bytes. Where /proc/self/statm cannot be
 * read the guard is inert (no thread) but valid. NULL-safe to free. */
int srs_rss_guard_start(srs_ctx *ctx, uint64_t limit, srs_rss_guard **out);
/* Stops the thread and frees the guard; registered regions are forgotten. */
void srs_rss_guard_stop(srs_rss_guard *g);

/* Registers [addr, addr + len): a MAP_SHARED file mapping or a PROT_READ
 * private file mapping, nothing else. NULL guard: no-op. */
int srs_rss_guard_add(srs_rss_guard *g, const void *addr, size_t len);
/* Forgets the region starting at addr; returns before any further drop of it. */
void srs_rss_guard_remove(srs_rss_guard *g, const void *addr);

/* Number of times the guard dropped its regions (for reports and tests). */
uint64_t srs_rss_guard_trims(const srs_rss_guard *g);

/* The process's resident set in bytes, or 0 if unknown. */
uint64_t srs_resident_bytes(void);

#endif
