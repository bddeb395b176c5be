/* pcrd.c -- convex hulls of truncation tables (see pcrd.h). */
#include "coder/pcrd.h"

#include <math.h>

static double seg_slope(const srs_zt_point *a, const srs_zt_point *b)
{
    return (a->dist - b->dist) / (double)(b->bytes - a->bytes);
}

size_t srs_pcrd_hull(srs_zt_point *p, size_t n, double *slope)
{
    /* a decoder given some bytes gets the last point of that byte count:
     * only those are candidates */
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        if (m > 0 && p[i].bytes <= p[m - 1].bytes) m--;
        p[m++] = p[i];
    }
    size_t h = 0;
    for (size_t i = 0; i < m; i++) {
        srs_zt_point q = p[i];
        while (h >= 2 && seg_slope(&p[h - 2], &p[h - 1]) <= seg_slope(&p[h - 1], &q)) h--;
        p[h++] = q;
    }
    for (size_t i = 0; i < h; i++) slope[i] = i ? seg_slope(&p[i - 1], &p[i]) : INFINITY;
    return h;
}
