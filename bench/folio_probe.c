/*
 * folio_probe.c -- how much of a shared file mapping one touch brings into
 * the resident set on this kernel (docs/notes/PERF.md, "Memory model"): the
 * figure behind SRS_RSS_PROBE. Not part of the library or the tests.
 *
 *   cc -O2 -o /tmp/folio_probe bench/folio_probe.c && TMPDIR=. /tmp/folio_probe
 *
 * On an unlinked, fallocated 256 MiB file in $TMPDIR, mapped shared:
 *  1. a first pass writing one byte per MiB, without and with
 *     MADV_NOHUGEPAGE: the bytes it mapped;
 *  2. after a sequential write of every page and a drop (MADV_DONTNEED),
 *     one byte read at each of 64 scattered places: the bytes mapped in all
 *     and the most one read mapped.
 * RssFile of /proc/self/status is the measure.
 */
#define _GNU_SOURCE
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#define SIZE ((size_t)256 << 20)

static long rss_file_kib(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long v = -1;
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "RssFile:", 8)) v = atol(line + 8);
    if (f) fclose(f);
    return v;
}

static char *map_temp(void)
{
    const char *dir = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    char path[4096];
    snprintf(path, sizeof path, "%s/folio_probe-XXXXXX", dir);
    int fd = mkstemp(path);
    if (fd < 0) return NULL;
    unlink(path);
    char *p = posix_fallocate(fd, 0, (off_t)SIZE) ? MAP_FAILED
              : mmap(NULL, SIZE, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    return p == MAP_FAILED ? NULL : p;
}

static int first_pass(int nohuge)
{
    char *p = map_temp();
    if (!p) return 1;
    if (nohuge) madvise(p, SIZE, MADV_NOHUGEPAGE);
    long r0 = rss_file_kib();
    for (size_t o = 0; o < SIZE; o += (size_t)1 << 20) p[o] = 1;
    printf("first pass, 1 byte per MiB%s: %ld KiB mapped of %zu\n",
           nohuge ? ", MADV_NOHUGEPAGE" : "", rss_file_kib() - r0, SIZE >> 10);
    munmap(p, SIZE);
    return 0;
}

static int scattered_reads(void)
{
    char *p = map_temp();
    if (!p) return 1;
    for (size_t o = 0; o < SIZE; o += 4096) p[o] = 2;
    madvise(p, SIZE, MADV_DONTNEED);
    long r0 = rss_file_kib(), prev = r0, most = 0;
    volatile char sink = 0;
    for (size_t i = 0; i < 64; i++) {
        sink += p[(i * 4099 * 4096 * 7) % SIZE];
        long r = rss_file_kib();
        if (r - prev > most) most = r - prev;
        prev = r;
    }
    (void)sink;
    printf("after a sequential pass and a drop, 64 scattered 1-byte reads: %ld KiB mapped, "
           "at most %ld KiB by one read\n", prev - r0, most);
    munmap(p, SIZE);
    return 0;
}

int main(void)
{
    if (first_pass(0) || first_pass(1) || scattered_reads()) {
        perror("folio_probe: temporary file");
        return 1;
    }
    return 0;
}
