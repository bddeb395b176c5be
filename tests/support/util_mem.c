/* util_mem.c -- memory sinks, temp files and a PRNG for the tests. */
#include "util.h"
#include "container/container.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int membuf_write(void *opaque, const void *buf, size_t len)
{
    tu_membuf *b = opaque;
    if (b->len + len > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->len + len) cap *= 2;
        unsigned char *p = realloc(b->data, cap);
        if (!p) return SRS_E_NOMEM;
        b->data = p;
        b->cap = cap;
    }
    memcpy(b->data + b->len, buf, len);
    b->len += len;
    return SRS_OK;
}

srs_sink tu_membuf_sink(tu_membuf *b)
{
    srs_sink s = {membuf_write, b};
    return s;
}

void tu_membuf_free(tu_membuf *b)
{
    free(b->data);
    memset(b, 0, sizeof *b);
}

char *tu_write_temp(const void *data, size_t len, const char *suffix)
{
    const char *dir = getenv("TMPDIR");
    char *path = malloc(4096);
    if (!path) return NULL;
    snprintf(path, 4096, "%s/srs-test-XXXXXX%s", dir && *dir ? dir : "/tmp", suffix ? suffix : "");
    int fd = mkstemps(path, suffix ? (int)strlen(suffix) : 0);
    if (fd < 0) { free(path); return NULL; }
    const unsigned char *p = data;
    while (len) {
        ssize_t k = write(fd, p, len);
        if (k <= 0) { close(fd); unlink(path); free(path); return NULL; }
        p += k;
        len -= (size_t)k;
    }
    close(fd);
    return path;
}

unsigned char *tu_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, n = 0;
    unsigned char *buf = malloc(cap);
    for (size_t k; buf && (k = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += k;
        if (n == cap) {
            unsigned char *nb = realloc(buf, cap *= 2);
            if (!nb) { free(buf); buf = NULL; }
            else buf = nb;
        }
    }
    fclose(f);
    if (buf) *len = n;
    return buf;
}

uint64_t tu_rand(uint64_t *state) { return srs_splitmix64(state); }

double *tu_read_all_records(srs_file *f, uint64_t *nrec)
{
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned N = srs_file_desc(f)->levels;
    uint64_t total = srs_level_vertex_count(m, N), k = 0;
    double *x = malloc(total * 24);
    if (!x) return NULL;
    for (unsigned l = 0; l <= N; l++) {
        uint64_t c = srs_level_new_count(m, l);
        if (srs_file_read(f, l, 0, c, x + 3 * k)) { free(x); return NULL; }
        k += c;
    }
    *nrec = total;
    return x;
}
