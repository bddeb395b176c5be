/* util_gen.c -- generated containers and byte buffers opened as containers,
 * for the tests (util.h). */
#include "util.h"
#include "container/container.h"
#include "convert/gen.h"

#include <stdlib.h>
#include <unistd.h>

void tu_gen_params(srs_gen_params *p, const char *base, unsigned levels)
{
    srs_gen_defaults(p);
    if (base) p->base = base;
    p->levels = levels;
}

void tu_gen_displaced(srs_gen_params *p, const char *base, unsigned levels, int refine, uint64_t seed)
{
    tu_gen_params(p, base, levels);
    p->refine = refine;
    p->amplitude = 0.05;
    p->seed = seed;
}

int tu_open_temp(srs_ctx *ctx, const void *data, size_t len, char **path, srs_file **f)
{
    *f = NULL;
    if (path) *path = NULL;
    char *name = tu_write_temp(data, len, ".srm");
    if (!name) return SRS_E_IO;
    int rc = srs_file_open_path(ctx, name, f);
    if (rc) *f = NULL;
    if (path) {
        *path = name;
        return rc;
    }
    /* the open file keeps the data (mapped or spooled) */
    unlink(name);
    free(name);
    return rc;
}

void tu_close_temp(srs_file *f, char *path)
{
    srs_file_close(f);
    if (path) unlink(path);
    free(path);
}

srs_file *tu_gen_file(srs_ctx *ctx, const srs_gen_params *p, char **path)
{
    tu_membuf b = {0};
    srs_file *f = NULL;
    if (path) *path = NULL;
    if (srs_gen_write(ctx, p, tu_membuf_sink(&b)) == SRS_OK) tu_open_temp(ctx, b.data, b.len, path, &f);
    tu_membuf_free(&b);
    return f;
}

srs_file *tu_open_membuf(srs_ctx *ctx, const tu_membuf *b)
{
    srs_file *f;
    tu_open_temp(ctx, b->data, b->len, NULL, &f);
    return f;
}
