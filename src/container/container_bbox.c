/* container_bbox.c -- the bounding box of a container's stored positions,
 * read level by level in chunks (bounded memory). */
#include "container/container.h"

#include <math.h>

int srs_file_bbox(srs_ctx *ctx, srs_file *f, double lo[3], double hi[3])
{
    enum { CH = 8192 };
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned top = srs_file_desc(f)->kind == SRS_KIND_GEOMETRY ? srs_file_desc(f)->levels : 0;
    double *buf = srs_malloc(ctx, CH * 3 * sizeof *buf);
    if (!buf) return srs_fail(ctx, SRS_E_NOMEM, "out of memory");
    for (int k = 0; k < 3; k++) {
        lo[k] = INFINITY;
        hi[k] = -INFINITY;
    }
    int rc = SRS_OK;
    for (unsigned l = 0; l <= top && !rc; l++) {
        uint64_t count = srs_level_new_count(m, l);
        for (uint64_t at = 0; at < count && !rc; at += CH) {
            uint64_t n = count - at < CH ? count - at : CH;
            if ((rc = srs_file_read(f, l, at, n, buf))) break;
            for (uint64_t r = 0; r < 3 * n; r++) {
                int k = (int)(r % 3);
                lo[k] = fmin(lo[k], buf[r]);
                hi[k] = fmax(hi[k], buf[r]);
            }
        }
    }
    srs_free(ctx, buf);
    return rc;
}
