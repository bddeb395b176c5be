/*
 * container_fmt.h -- the on-disk constants of the .srm/.srw container and the
 * helpers shared by its writer (container_write.c) and reader (container.c)
 * (the little-endian fields are core/bytes.h's). docs/spec/FORMAT.md is the
 * normative description; every number here must match it.
 */
#ifndef SRS_CONTAINER_FMT_H
#define SRS_CONTAINER_FMT_H

#include "container/container.h"
#include "core/bytes.h"

#include <string.h>

#define SRSF_MAGIC "\x89SRS\r\n\x1a\n"
#define SRSF_END_MAGIC "SRSEND\r\n"
#define SRSF_VERSION_MAJOR 2
#define SRSF_VERSION_MINOR 0

enum {
    SRSF_HEADER_BYTES = 128,
    SRSF_SECTION_HDR = 40,
    SRSF_BLOCK_HDR = 40,
    SRSF_INDEX_ENTRY = 32,
    SRSF_TABLE_ENTRY = 48,
    SRSF_TRAILER_HDR = 8,
    SRSF_FOOTER_BYTES = 40,
    SRSF_PARAM_ENTRY = 8 + 8 * SRS_LEVEL_PARAMS_MAX,
    SRSF_MAX_SECTIONS = 4096
};

/* header field offsets */
enum {
    SRSF_H_VMAJOR = 8, SRSF_H_VMINOR = 10, SRSF_H_SIZE = 12, SRSF_H_KIND = 16,
    SRSF_H_SCALAR = 20, SRSF_H_LEVELS = 24, SRSF_H_NV = 28, SRSF_H_NF = 32,
    SRSF_H_NE = 36, SRSF_H_COMP = 40, SRSF_H_CLEVEL = 44, SRSF_H_FPB = 48,
    SRSF_H_REQUIRED = 52, SRSF_H_VERTICES = 56, SRSF_H_OPTIONAL = 64,
    SRSF_H_CHECKSUM = 120
};

enum { SRSF_COMP_NONE = 0, SRSF_COMP_ZSTD = 1 };

#define SRSF_TAG(a, b, c, d) \
    ((uint32_t)(a) | (uint32_t)(b) << 8 | (uint32_t)(c) << 16 | (uint32_t)(d) << 24)
#define SRSF_TAG_BASE SRSF_TAG('B', 'A', 'S', 'E')
#define SRSF_TAG_LEVL SRSF_TAG('L', 'E', 'V', 'L')
#define SRSF_TAG_PARM SRSF_TAG('P', 'A', 'R', 'M')
#define SRSF_TAG_ORIG SRSF_TAG('O', 'R', 'I', 'G')
#define SRSF_TAG_META SRSF_TAG('M', 'E', 'T', 'A')
#define SRSF_TAG_TRLR SRSF_TAG('T', 'R', 'L', 'R')
#define SRSF_TAG_BLCK SRSF_TAG('B', 'L', 'C', 'K')

/* The container's names for core/bytes.h's fields. */
#define srsf_put16 srs_put16
#define srsf_put32 srs_put32
#define srsf_put64 srs_put64
#define srsf_get16 srs_get16
#define srsf_get32 srs_get32
#define srsf_get64 srs_get64
#define srsf_putf64 srs_putf64
#define srsf_getf64 srs_getf64

static inline uint64_t srsf_pad8(uint64_t x) { return (x + 7) & ~(uint64_t)7; }

/* Length of the base section: its header, then nv float64 positions and nf
 * uint32 triangles, padded to 8 bytes. */
static inline uint64_t srsf_base_section_bytes(uint64_t nv, uint64_t nf)
{
    return SRSF_SECTION_HDR + srsf_pad8(nv * 24 + nf * 12);
}

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define SRSF_HOST_LE 1
#else
#define SRSF_HOST_LE 0
#endif

/* n doubles -> little-endian float64 or float32 (scalar 8 or 4) bytes */
static inline void srsf_encode(uint8_t *dst, const double *src, size_t n, int scalar)
{
    if (scalar == 8) {
        if (SRSF_HOST_LE) { memcpy(dst, src, n * 8); return; }
        for (size_t i = 0; i < n; i++) srsf_putf64(dst + 8 * i, src[i]);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        float f = (float)src[i];
        uint32_t u;
        memcpy(&u, &f, 4);
        srsf_put32(dst + 4 * i, u);
    }
}

/* inverse of srsf_encode */
static inline void srsf_decode(double *dst, const uint8_t *src, size_t n, int scalar)
{
    if (scalar == 8) {
        if (SRSF_HOST_LE) { memcpy(dst, src, n * 8); return; }
        for (size_t i = 0; i < n; i++) dst[i] = srsf_getf64(src + 8 * i);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        uint32_t u = srsf_get32(src + 4 * i);
        float f;
        memcpy(&f, &u, 4);
        dst[i] = f;
    }
}

/* checked a*b+c; returns 0 on success */
static inline int srsf_muladd(uint64_t a, uint64_t b, uint64_t c, uint64_t *out)
{
    uint64_t p;
    if (__builtin_mul_overflow(a, b, &p) || __builtin_add_overflow(p, c, out)) return -1;
    return 0;
}

/* Records of level l >= 1 (= srs_level_new_count) from raw counts, with
 * overflow detection, so that it is safe on untrusted header fields:
 * ne*2^(l-1) + nf*(I(2^l) - I(2^(l-1))). Returns 0 on success. */
static inline int srsf_level_records(uint64_t ne, uint64_t nf, unsigned l, uint64_t *out)
{
    if (l < 1 || l > SRS_CONTAINER_MAX_LEVELS) return -1;
    uint64_t half = (uint64_t)1 << (l - 1);
    uint64_t odd = srs_patch_interior_odd(l);
    uint64_t e;
    if (srsf_muladd(ne, half, 0, &e)) return -1;
    return srsf_muladd(nf, odd, e, out);
}

/* Vertices of M^N (nv + sum of level records), overflow-checked. */
static inline int srsf_vertex_count(uint64_t nv, uint64_t ne, uint64_t nf, unsigned levels,
                                    uint64_t *out)
{
    uint64_t total = nv;
    for (unsigned l = 1; l <= levels; l++) {
        uint64_t r;
        if (srsf_level_records(ne, nf, l, &r) || __builtin_add_overflow(total, r, &total))
            return -1;
    }
    *out = total;
    return 0;
}

/* The most records one face holds at level l >= 1: the odd points of its
 * three edges (when it owns all three) plus its interior odd points. */
static inline uint64_t srsf_face_max(unsigned l)
{
    return 3 * ((uint64_t)1 << (l - 1)) + srs_patch_interior_odd(l);
}

/* How a level section is cut into blocks (docs/spec/FORMAT.md section 6): the
 * faces form groups of F consecutive faces; each group is cut into P blocks
 * of C = ceil(F * face_max / P) records (the last ones shorter or empty). */
typedef struct {
    uint32_t F, P;
    uint64_t C;      /* records per block, at most */
    uint64_t groups; /* ceil(nf / F) */
    uint64_t blocks; /* groups * P, at most UINT32_MAX */
} srsf_blocking;

/* Fills *b from F and P as read from a LEVL header; 0 if they are valid. */
static inline int srsf_blocking_make(uint32_t nf, unsigned l, uint64_t F, uint64_t P, srsf_blocking *b)
{
    uint64_t cap;
    if (l < 1 || l > SRS_CONTAINER_MAX_LEVELS || F < 1 || F > nf || P < 1 || P > UINT32_MAX ||
        srsf_muladd(F, srsf_face_max(l), 0, &cap) || P > cap)
        return -1;
    b->F = (uint32_t)F;
    b->P = (uint32_t)P;
    b->C = cap / P + (cap % P != 0);
    b->groups = ((uint64_t)nf + F - 1) / F;
    if (srsf_muladd(b->groups, P, 0, &b->blocks) || b->blocks > UINT32_MAX) return -1;
    return 0;
}

/* min(k * C, n) without overflow */
static inline uint64_t srsf_piece_edge(uint64_t k, uint64_t C, uint64_t n)
{
    return k > n / C ? n : k * C; /* k <= n / C: k * C <= n */
}

/* Records [*first, *first + return) of level l held by block j. */
static inline uint64_t srsf_block_range(const srs_basemesh *m, unsigned l, const srsf_blocking *b,
                                        uint64_t j, uint64_t *first)
{
    uint64_t g = j / b->P, k = j % b->P;
    uint32_t f0 = (uint32_t)(g * b->F);
    uint32_t f1 = m->nf - f0 < b->F ? m->nf : f0 + b->F;
    uint64_t gs = srs_patch_level_start(m, l, f0), n = srs_patch_level_start(m, l, f1) - gs;
    uint64_t a = srsf_piece_edge(k, b->C, n);
    *first = gs + a;
    return srsf_piece_edge(k + 1, b->C, n) - a;
}

/* The writer's blocking of level l (docs/spec/FORMAT.md section 12): F is the
 * request (0 = automatic: as many faces, up to 64, as fit in cap_bytes),
 * then each group is cut so that no block exceeds cap_bytes of raw records
 * (at least one record per block). 0 on success, -1 if the level would need
 * more than UINT32_MAX blocks. */
static inline int srsf_blocking_choose(uint32_t nf, unsigned l, int scalar, uint32_t request,
                                       uint64_t cap_bytes, srsf_blocking *b)
{
    uint64_t per = cap_bytes / (3 * (uint64_t)scalar), m = srsf_face_max(l);
    if (per < 1) per = 1;
    uint64_t F = request ? request : per / m;
    if (!request && F > SRS_FACES_PER_BLOCK_DEFAULT) F = SRS_FACES_PER_BLOCK_DEFAULT;
    if (F < 1) F = 1;
    if (F > nf) F = nf;
    uint64_t cap = F * m; /* no overflow: at most 3 * the level's records */
    return srsf_blocking_make(nf, l, F, cap / per + (cap % per != 0), b);
}

#endif
