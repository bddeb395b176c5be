/*
 * fresh_pages.c -- what first touches of fresh anonymous memory cost on this
 * machine: maps SIZE MiB, touches one byte per 4 KiB page (4 KiB pages, or
 * 2 MiB pages with MADV_HUGEPAGE as the stores ask), then writes it all
 * again; three rounds, unmapping in between, so rounds 2 and 3 get memory
 * the process just gave back. Build and run:
 *   cc -O2 -o fresh_pages bench/fresh_pages.c && ./fresh_pages 200
 */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    size_t n = (size_t)(argc > 1 ? atoi(argv[1]) : 200) << 20;
    for (int huge = 0; huge < 2; huge++)
        for (int round = 1; round <= 3; round++) {
            char *p = mmap(NULL, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
            if (p == MAP_FAILED) return 1;
            madvise(p, n, huge ? MADV_HUGEPAGE : MADV_NOHUGEPAGE);
            double t0 = now();
            for (size_t i = 0; i < n; i += 4096) p[i] = 1;
            double t1 = now();
            memset(p, 2, n);
            double t2 = now();
            printf("%s pages, round %d: first touch %.3f s (%.2f GB/s), then a full write %.3f s\n",
                   huge ? "2 MiB" : "4 KiB", round, t1 - t0, (double)n / (t1 - t0) / 1e9, t2 - t1);
            munmap(p, n);
        }
    return 0;
}
