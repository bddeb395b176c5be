/* util_alloc.c -- an allocator that counts what it holds, for the tests (util.h). */
#include "util.h"

#include <stdlib.h>

/* Each block is preceded by 16 bytes holding its size (16 keeps the
 * caller's alignment). */
static void *count_alloc(void *opaque, size_t size)
{
    tu_counter *c = opaque;
    size_t *blk = malloc(size + 16);
    if (!blk) return NULL;
    blk[0] = size;
    c->cur += size;
    if (c->cur > c->peak) c->peak = c->cur;
    return (char *)blk + 16;
}

static void count_free(void *opaque, void *ptr)
{
    tu_counter *c = opaque;
    if (!ptr) return;
    size_t *blk = (size_t *)(void *)((char *)ptr - 16);
    c->cur -= blk[0];
    free(blk);
}

srs_allocator tu_counting_allocator(tu_counter *c)
{
    srs_allocator al = {count_alloc, count_free, c};
    return al;
}
