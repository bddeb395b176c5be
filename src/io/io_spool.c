/* io_spool.c -- an unmappable input (pipe, terminal) copied into an unlinked
 * temporary file and mapped, so that a parser can stream through it within
 * a memory budget (meshio.h: srs_mesh_spool_fd). */
#include "io/meshio.h"

#include "core/residency.h"

#include <errno.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#define SPOOL_CHUNK ((size_t)1 << 20)

static int write_all(srs_ctx *ctx, int fd, const char *p, size_t n)
{
    int e = srs_io_write_full(fd, p, n, SRS_IO_SEQUENTIAL);
    return e ? srs_fail(ctx, SRS_E_IO, "cannot write a temporary file: %s", e > 0 ? strerror(e) : "no progress")
             : SRS_OK;
}

static int copy_in(srs_ctx *ctx, int in, const char *name, int out, uint64_t max_bytes, char *buf,
                   uint64_t *total)
{
    uint64_t n = 0;
    for (;;) {
        ssize_t k = read(in, buf, SPOOL_CHUNK);
        if (k < 0 && errno == EINTR) continue;
        if (k < 0)
            return srs_fail(ctx, SRS_E_IO, "%s: read failed at byte %llu: %s", name,
                            (unsigned long long)n, strerror(errno));
        if (k == 0) break;
        n += (uint64_t)k;
        if (max_bytes && n > max_bytes)
            return srs_fail(ctx, SRS_E_LIMIT, "%s: input exceeds the limit of %llu bytes (max_input_bytes)",
                            name, (unsigned long long)max_bytes);
        int rc = write_all(ctx, out, buf, (size_t)k);
        if (rc) return rc;
    }
    *total = n;
    return SRS_OK;
}

int srs_mesh_spool_fd(srs_ctx *ctx, int fd, const char *name, uint64_t max_bytes, const void **map,
                      size_t *len)
{
    *map = "";
    *len = 0;
    char *buf = srs_malloc(ctx, SPOOL_CHUNK);
    if (!buf) return SRS_E_NOMEM;
    int t = srs_temp_fd(ctx); /* unlinked at creation: nothing outlives the mapping */
    int rc = t < 0 ? SRS_E_IO : SRS_OK;
    uint64_t n = 0;
    if (!rc) rc = copy_in(ctx, fd, name, t, max_bytes, buf, &n);
    srs_free(ctx, buf);
    if (!rc && n > SIZE_MAX) rc = srs_fail(ctx, SRS_E_LIMIT, "input too large to map");
    if (!rc && n) {
        void *p = mmap(NULL, (size_t)n, PROT_READ, MAP_PRIVATE, t, 0);
        if (p == MAP_FAILED)
            rc = srs_fail(ctx, SRS_E_IO, "cannot map a temporary file of %llu bytes: %s",
                          (unsigned long long)n, strerror(errno));
        else {
            *map = p;
            *len = (size_t)n;
        }
    }
    if (t >= 0) close(t);
    return rc;
}
