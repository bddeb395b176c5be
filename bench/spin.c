/*
 * spin.c -- the CPU-bound control of bench_speed.sh: T threads each run the
 * same dependent integer chain (no memory traffic); prints the wall time.
 * On two real cores, 2 threads take as long as 1; on two vCPUs that share a
 * core (or a loaded host) they take longer, and that ratio bounds what any
 * -T 2 speed-up can reach on this machine in this run.
 * Build: cc -O2 -pthread -o spin bench/spin.c; run: spin THREADS [ITERS]
 */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static uint64_t iters = 400000000u;
static volatile uint64_t sink;

static void *spin(void *arg)
{
    uint64_t x = (uint64_t)(uintptr_t)arg + 1;
    for (uint64_t i = 0; i < iters; i++) x = x * 6364136223846793005u + 1442695040888963407u;
    sink = x;
    return NULL;
}

int main(int argc, char **argv)
{
    int t = argc > 1 ? atoi(argv[1]) : 1;
    if (argc > 2) iters = strtoull(argv[2], NULL, 10);
    if (t < 1 || t > 64) return 2;
    pthread_t th[64];
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (int i = 0; i < t; i++)
        if (pthread_create(&th[i], NULL, spin, (void *)(uintptr_t)i)) return 1;
    for (int i = 0; i < t; i++) pthread_join(th[i], NULL);
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.3f\n", (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec));
    return 0;
}
