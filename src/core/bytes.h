/*
 * bytes.h -- little-endian fields of the file formats (.srm/.srw, .srz):
 * every writer and reader of them uses these, so the byte order lives in one
 * place. Internal; not installed.
 */
#ifndef SRS_BYTES_H
#define SRS_BYTES_H

#include <stdint.h>
#include <string.h>

static inline void srs_put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void srs_put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static inline void srs_put64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static inline uint16_t srs_get16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static inline uint32_t srs_get32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static inline uint64_t srs_get64(const uint8_t *p)
{
    return (uint64_t)srs_get32(p) | (uint64_t)srs_get32(p + 4) << 32;
}
static inline void srs_putf64(uint8_t *p, double d)
{
    uint64_t u;
    memcpy(&u, &d, 8);
    srs_put64(p, u);
}
static inline double srs_getf64(const uint8_t *p)
{
    uint64_t u = srs_get64(p);
    double d;
    memcpy(&d, &u, 8);
    return d;
}

#endif
