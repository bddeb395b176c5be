/* util.h -- helpers shared by the unit tests (tests/util_*.c). */
#ifndef SRS_TEST_UTIL_H
#define SRS_TEST_UTIL_H

#include "core.h"
#include <stdint.h>
#include <stddef.h>

/* A growable in-memory byte sink. */
typedef struct {
    unsigned char *data;
    size_t len, cap;
} tu_membuf;
srs_sink tu_membuf_sink(tu_membuf *b);
void tu_membuf_free(tu_membuf *b);

/* Writes bytes to a fresh file in $TMPDIR; returns its malloc'd path. */
char *tu_write_temp(const void *data, size_t len, const char *suffix);
/* Reads a whole file; NULL if it cannot. */
unsigned char *tu_read_file(const char *path, size_t *len);

/* Every record of levels 0..N of a container in file order, 3 doubles each
 * (malloc'd; *nrec gets the count), or NULL if a read fails. */
struct srs_file;
double *tu_read_all_records(struct srs_file *f, uint64_t *nrec);

/* Deterministic PRNG (splitmix64). */
uint64_t tu_rand(uint64_t *state);

#endif
