/* residency.c -- drops file-backed pages when the RSS is high: checks paced by
 * the passes' own reports, and a sampling thread as a safety net. */
#include "core/residency.h"

#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

enum { SAMPLE_NS = 1000000 }; /* 1 ms between samples */

/* A registered region, with one bit per folio window (SRS_RSS_PROBE bytes
 * of the file, aligned on file offsets as the page cache's folios are): set
 * once a probe reported that window, cleared before any drop of it, so a
 * window that is already mapped costs its next probes nothing. */
struct srs_rss_region {
    srs_rss_guard *g;
    uintptr_t lo;
    size_t len;
    size_t nwin;
    uint64_t *bits; /* atomic words */
};
typedef struct srs_rss_region region;

struct srs_rss_guard {
    srs_ctx *ctx;
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int running, stop, statm;
    uint64_t limit, trims;
    uint64_t quantum;
    uint64_t reported; /* bytes reported by srs_rss_tick, atomic */
    uint64_t mapped;   /* total length of the registered regions, atomic */
    uint64_t floor;    /* resident memory the guard cannot drop, bounded elsewhere */
    uint64_t checks;   /* atomic */
    uint64_t seen;     /* highest resident set a check of srs_rss_tick read, atomic */
    uint64_t after;    /* resident set right after the last drop, if above the limit; atomic */
    uint64_t slack;    /* growth above `after` that makes another drop worth it */
    region **regs;
    size_t nregs, cap;
};

static uint64_t read_resident(int fd)
{
    char buf[128];
    ssize_t k = pread(fd, buf, sizeof buf - 1, 0);
    if (k <= 0) return 0;
    buf[k] = '\0';
    unsigned long long size, resident;
    if (sscanf(buf, "%llu %llu", &size, &resident) != 2) return 0;
    return (uint64_t)resident * (uint64_t)sysconf(_SC_PAGESIZE);
}

uint64_t srs_resident_bytes(void)
{
    int fd = open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
    if (fd < 0) return 0;
    uint64_t r = read_resident(fd);
    close(fd);
    return r;
}

/* Forgets the probes of the windows meeting [off, off + len) of r. Called
 * before the drop itself: a probe racing with it then reports a window that
 * is about to go (too much), never skips one that went (too little). */
static void unmark(region *r, size_t off, size_t len)
{
    if (!len || off >= r->len) return;
    size_t w0 = off / SRS_RSS_PROBE, w1 = (off + len - 1) / SRS_RSS_PROBE;
    if (w1 >= r->nwin) w1 = r->nwin - 1;
    for (size_t w = w0; w <= w1; w++)
        if (__atomic_load_n(&r->bits[w / 64], __ATOMIC_RELAXED) & ((uint64_t)1 << (w % 64)))
            __atomic_fetch_and(&r->bits[w / 64], ~((uint64_t)1 << (w % 64)), __ATOMIC_RELAXED);
}

static void drop_all(srs_rss_guard *g)
{
    size_t page = (size_t)sysconf(_SC_PAGESIZE);
    for (size_t i = 0; i < g->nregs; i++) {
        region *r = g->regs[i];
        unmark(r, 0, r->len);
        uintptr_t lo = r->lo & ~(uintptr_t)(page - 1);
        madvise((void *)lo, r->lo + r->len - lo, MADV_DONTNEED);
    }
    __atomic_fetch_add(&g->trims, 1, __ATOMIC_RELAXED);
}

/* 1 if every registered page resident at once, on top of the floor, would
 * still be within the limit: then no sample can find anything to drop (on
 * small meshes the passes' reports would otherwise cost a system call
 * every quantum). */
static int cannot_exceed(const srs_rss_guard *g)
{
    return __atomic_load_n(&g->mapped, __ATOMIC_RELAXED) + g->floor <= g->limit;
}

/* 1 if a drop at this resident set would do any good. When what the guard
 * cannot drop (anonymous memory) alone passes the limit, the last drop left
 * the process above it: dropping again at every check would only make the
 * pass fault its working set back, over and over, so the next drop waits
 * until the mapped pages have grown by `slack` again. The resident set then
 * stays within max(limit, after + slack) + what the threads touch between
 * two checks. */
static int worth_dropping(const srs_rss_guard *g, uint64_t resident)
{
    return resident > g->limit && resident > __atomic_load_n(&g->after, __ATOMIC_RELAXED) + g->slack;
}

/* Under g->mu: drops the regions if the resident set calls for it. */
static void trim(srs_rss_guard *g)
{
    uint64_t r = read_resident(g->statm);
    if (r <= g->limit) {
        __atomic_store_n(&g->after, 0, __ATOMIC_RELAXED);
    } else if (g->nregs && worth_dropping(g, r)) {
        drop_all(g);
        r = read_resident(g->statm);
        __atomic_store_n(&g->after, r > g->limit ? r : 0, __ATOMIC_RELAXED);
    }
}

static void *guard_main(void *arg)
{
    srs_rss_guard *g = arg;
    pthread_mutex_lock(&g->mu);
    while (!g->stop) {
        if (g->nregs && !cannot_exceed(g)) trim(g);
        struct timespec t;
        clock_gettime(CLOCK_REALTIME, &t);
        t.tv_nsec += SAMPLE_NS;
        if (t.tv_nsec >= 1000000000L) {
            t.tv_sec++;
            t.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&g->cv, &g->mu, &t);
    }
    pthread_mutex_unlock(&g->mu);
    return NULL;
}

int srs_rss_guard_start_q(srs_ctx *ctx, uint64_t limit, uint64_t quantum, srs_rss_guard **out)
{
    *out = NULL;
    srs_rss_guard *g = srs_calloc(ctx, 1, sizeof *g);
    if (!g) return SRS_E_NOMEM;
    g->ctx = ctx;
    g->limit = limit;
    if (!quantum) quantum = limit / 32;
    g->quantum = quantum < ((uint64_t)1 << 20) ? (uint64_t)1 << 20 : quantum;
    g->slack = limit / 8 > g->quantum ? limit / 8 : g->quantum;
    pthread_mutex_init(&g->mu, NULL);
    pthread_cond_init(&g->cv, NULL);
    g->statm = open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
    /* without /proc the guard is inert: the run still works, unguarded */
    if (g->statm >= 0 && pthread_create(&g->thread, NULL, guard_main, g) == 0) g->running = 1;
    *out = g;
    return SRS_OK;
}

int srs_rss_guard_start(srs_ctx *ctx, uint64_t limit, srs_rss_guard **out)
{
    return srs_rss_guard_start_q(ctx, limit, 0, out);
}

void srs_rss_guard_no_net(srs_rss_guard *g)
{
    if (!g || !g->running) return;
    pthread_mutex_lock(&g->mu);
    g->stop = 1;
    pthread_cond_signal(&g->cv);
    pthread_mutex_unlock(&g->mu);
    pthread_join(g->thread, NULL);
    g->running = 0;
}

static void free_region(srs_rss_guard *g, region *r)
{
    srs_free(g->ctx, r->bits);
    srs_free(g->ctx, r);
}

void srs_rss_guard_stop(srs_rss_guard *g)
{
    if (!g) return;
    srs_rss_guard_no_net(g);
    if (g->statm >= 0) close(g->statm);
    pthread_cond_destroy(&g->cv);
    pthread_mutex_destroy(&g->mu);
    for (size_t i = 0; i < g->nregs; i++) free_region(g, g->regs[i]);
    srs_free(g->ctx, g->regs);
    srs_free(g->ctx, g);
}

int srs_rss_guard_add(srs_rss_guard *g, const void *addr, size_t len)
{
    if (!g || !addr || !len) return SRS_OK;
    size_t nwin = (len - 1) / SRS_RSS_PROBE + 1;
    region *r = srs_calloc(g->ctx, 1, sizeof *r);
    uint64_t *bits = r ? srs_calloc(g->ctx, (nwin + 63) / 64, sizeof *bits) : NULL;
    if (!bits) {
        srs_free(g->ctx, r);
        return SRS_E_NOMEM;
    }
    *r = (region){.g = g, .lo = (uintptr_t)addr, .len = len, .nwin = nwin, .bits = bits};
    pthread_mutex_lock(&g->mu);
    int rc = SRS_OK;
    if (g->nregs == g->cap) {
        size_t cap = g->cap ? 2 * g->cap : 16;
        region **t = srs_realloc(g->ctx, g->regs, g->cap * sizeof *t, cap * sizeof *t);
        if (t) {
            g->regs = t;
            g->cap = cap;
        } else {
            rc = SRS_E_NOMEM;
        }
    }
    if (!rc) {
        g->regs[g->nregs++] = r;
        __atomic_fetch_add(&g->mapped, (uint64_t)len, __ATOMIC_RELAXED);
    }
    pthread_mutex_unlock(&g->mu);
    if (rc) free_region(g, r);
    return rc;
}

void srs_rss_guard_remove(srs_rss_guard *g, const void *addr)
{
    if (!g || !addr) return;
    pthread_mutex_lock(&g->mu);
    region *r = NULL;
    for (size_t i = 0; i < g->nregs; i++)
        if (g->regs[i]->lo == (uintptr_t)addr) {
            r = g->regs[i];
            __atomic_fetch_sub(&g->mapped, (uint64_t)r->len, __ATOMIC_RELAXED);
            g->regs[i] = g->regs[--g->nregs];
            break;
        }
    pthread_mutex_unlock(&g->mu);
    if (r) free_region(g, r);
}

void srs_rss_guard_floor(srs_rss_guard *g, uint64_t bytes)
{
    if (g) g->floor = bytes;
}

uint64_t srs_rss_guard_trims(const srs_rss_guard *g)
{
    return g ? __atomic_load_n(&g->trims, __ATOMIC_RELAXED) : 0;
}

uint64_t srs_rss_guard_checks(const srs_rss_guard *g)
{
    return g ? __atomic_load_n(&g->checks, __ATOMIC_RELAXED) : 0;
}

uint64_t srs_rss_guard_seen(const srs_rss_guard *g)
{
    return g ? __atomic_load_n(&g->seen, __ATOMIC_RELAXED) : 0;
}

static void note_seen(srs_rss_guard *g, uint64_t resident)
{
    uint64_t old = __atomic_load_n(&g->seen, __ATOMIC_RELAXED);
    while (resident > old &&
           !__atomic_compare_exchange_n(&g->seen, &old, resident, 1, __ATOMIC_RELAXED,
                                        __ATOMIC_RELAXED)) {
    }
}

void srs_rss_tick(srs_rss_guard *g, uint64_t bytes)
{
    if (!g || g->statm < 0 || cannot_exceed(g)) return;
    uint64_t before = __atomic_fetch_add(&g->reported, bytes, __ATOMIC_RELAXED);
    if ((before + bytes) / g->quantum == before / g->quantum) return;
    __atomic_fetch_add(&g->checks, 1, __ATOMIC_RELAXED);
    uint64_t resident = read_resident(g->statm);
    note_seen(g, resident);
    if (resident <= g->limit) {
        if (__atomic_load_n(&g->after, __ATOMIC_RELAXED)) __atomic_store_n(&g->after, 0, __ATOMIC_RELAXED);
        return;
    }
    if (!worth_dropping(g, resident)) return;
    /* sampled again under the lock: a concurrent drop may have done the job */
    pthread_mutex_lock(&g->mu);
    trim(g);
    pthread_mutex_unlock(&g->mu);
}

srs_rss_guard *srs_rss_attach(srs_ctx *ctx, srs_rss_guard *g)
{
    srs_rss_guard *prev = ctx->rss;
    ctx->rss = g;
    return prev;
}

void srs_rss_done(const srs_ctx *ctx, const void *addr, size_t len)
{
    srs_rss_guard *g = ctx->rss;
    if (!g || !addr || !len) return;
    uintptr_t a = (uintptr_t)addr, page = (uintptr_t)sysconf(_SC_PAGESIZE);
    pthread_mutex_lock(&g->mu);
    for (size_t i = 0; i < g->nregs; i++) {
        region *r = g->regs[i];
        uintptr_t lo = r->lo, hi = lo + r->len;
        if (a < lo || a >= hi) continue;
        /* whole pages only: the partial ones at both ends may still be in use */
        uintptr_t b = a + len < hi ? a + len : hi;
        uintptr_t plo = (a + page - 1) & ~(page - 1), phi = b & ~(page - 1);
        if (b == hi) phi = (hi + page - 1) & ~(page - 1);
        if (phi > plo) {
            unmark(r, plo > lo ? plo - lo : 0, phi - plo);
            madvise((void *)plo, phi - plo, MADV_DONTNEED);
        }
        break;
    }
    pthread_mutex_unlock(&g->mu);
}

void srs_rss_memset(const srs_ctx *ctx, void *p, int c, size_t bytes)
{
    const size_t step = (size_t)1 << 20;
    for (size_t off = 0; off < bytes; off += step) {
        size_t k = bytes - off < step ? bytes - off : step;
        memset((char *)p + off, c, k);
        srs_rss_touch(ctx, k);
    }
}

void srs_rss_guard_dropped(srs_rss_guard *g, const void *addr, size_t len)
{
    if (!g || !addr || !len) return;
    uintptr_t a = (uintptr_t)addr;
    pthread_mutex_lock(&g->mu);
    for (size_t i = 0; i < g->nregs; i++) {
        region *r = g->regs[i];
        if (a >= r->lo && a - r->lo < r->len) {
            unmark(r, a - r->lo, len);
            break;
        }
    }
    pthread_mutex_unlock(&g->mu);
}

const srs_rss_region *srs_rss_region_of(const srs_ctx *ctx, const void *addr)
{
    srs_rss_guard *g = ctx ? ctx->rss : NULL;
    if (!g || !addr || g->statm < 0) return NULL;
    uintptr_t a = (uintptr_t)addr;
    const region *found = NULL;
    pthread_mutex_lock(&g->mu);
    for (size_t i = 0; i < g->nregs && !found; i++)
        if (a >= g->regs[i]->lo && a - g->regs[i]->lo < g->regs[i]->len) found = g->regs[i];
    pthread_mutex_unlock(&g->mu);
    return found;
}

/* Reports window w of r unless a probe since its last drop did. */
static void probe_window(const region *r, size_t w)
{
    uint64_t bit = (uint64_t)1 << (w % 64), *word = &r->bits[w / 64];
    if (__atomic_load_n(word, __ATOMIC_RELAXED) & bit) return;
    if (__atomic_fetch_or(word, bit, __ATOMIC_RELAXED) & bit) return;
    srs_rss_tick(r->g, SRS_RSS_PROBE);
}

void srs_rss_probe(const srs_rss_region *r, const void *addr)
{
    if (!r) return;
    uintptr_t off = (uintptr_t)addr - r->lo;
    if (off >= r->len || cannot_exceed(r->g)) return;
    size_t w = off / SRS_RSS_PROBE, in = off % SRS_RSS_PROBE;
    probe_window(r, w);
    /* a stencil around this point may reach a few rows either side */
    if (in < SRS_RSS_PROBE_NEAR && w > 0) probe_window(r, w - 1);
    if (SRS_RSS_PROBE - in <= SRS_RSS_PROBE_NEAR && w + 1 < r->nwin) probe_window(r, w + 1);
}
