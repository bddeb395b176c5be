/*
 * pcrd.h -- post-compression rate-distortion optimisation over the
 * truncation points of independently coded blocks (EBCOT's PCRD-opt):
 * each block's points reduced to their lower convex hull in (bytes,
 * distortion), then one slope threshold picks a point in every block.
 * Pure functions on the tables, no coefficients. See docs/spec/CODER.md.
 */
#ifndef SRS_PCRD_H
#define SRS_PCRD_H

#include "coder/zerotree.h"

/*
 * Reduces points p[0..n) (bytes nondecreasing, p[0] at 0 bytes) in place to
 * the lower convex hull of distortion over bytes, keeping the last point;
 * where several points have the same bytes the last one stands (a decoder
 * given those bytes gets it). slope[i] = distortion removed per byte by the
 * segment into hull point i, strictly decreasing in i, slope[0] = +inf.
 * Returns the number of hull points (at least 1 when n >= 1).
 */
size_t srs_pcrd_hull(srs_zt_point *p, size_t n, double *slope);

/* The last hull point whose slope is at least lambda (0 when none beyond
 * the start): the truncation of a block at threshold lambda. */
static inline size_t srs_pcrd_pick(const double *slope, size_t n, double lambda)
{
    size_t lo = 0, hi = n; /* slope[lo] >= lambda; the answer is in [lo, hi) */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (slope[mid] >= lambda) lo = mid;
        else hi = mid;
    }
    return lo;
}

#endif
