/* util_geom.c -- geometric measures of vertex arrays for the tests (util.h). */
#include "util.h"

#include <math.h>

double tu_bbox_diag(const double *x, uint64_t n)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, s = 0;
    for (uint64_t i = 0; i < 3 * n; i++) {
        lo[i % 3] = fmin(lo[i % 3], x[i]);
        hi[i % 3] = fmax(hi[i % 3], x[i]);
    }
    for (int k = 0; k < 3; k++) s += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    return sqrt(s);
}
