/*
 * topo_meshes.h -- small connectivity-only test meshes shared by
 * the unit tests (header-only; static inline functions).
 * Each generator fills fv (capacity TM_MAX_F faces) and returns nf; *nv gets
 * the vertex count. Faces are counter-clockwise seen from outside.
 */
#ifndef SRS_TOPO_MESHES_H
#define SRS_TOPO_MESHES_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define TM_MAX_F 4096

static inline uint32_t tm_tetra(uint32_t *fv, uint32_t *nv)
{
    static const uint32_t t[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3};
    memcpy(fv, t, sizeof t);
    *nv = 4;
    return 4;
}

static inline uint32_t tm_octa(uint32_t *fv, uint32_t *nv)
{
    /* 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z */
    static const uint32_t t[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    memcpy(fv, t, sizeof t);
    *nv = 6;
    return 8;
}

static inline uint32_t tm_icosa(uint32_t *fv, uint32_t *nv)
{
    static const uint32_t t[] = {0, 11, 5, 0, 5,  1,  0,  1, 7, 0, 7,  10, 0, 10, 11,
                                 1, 5,  9, 5, 11, 4,  11, 10, 2, 10, 7, 6,  7, 1,  8,
                                 3, 9,  4, 3, 4,  2,  3,  2, 6, 3, 6,  8,  3, 8,  9,
                                 4, 9,  5, 2, 4,  11, 6,  2, 10, 8, 6, 7,  9, 8,  1};
    memcpy(fv, t, sizeof t);
    *nv = 12;
    return 20;
}

/* unit cube, two triangles per side */
static inline uint32_t tm_cube(uint32_t *fv, uint32_t *nv)
{
    /* vertex i = (i&1, i>>1&1, i>>2&1); each quad listed ccw from outside */
    static const uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    uint32_t nf = 0;
    for (int i = 0; i < 6; i++) {
        uint32_t a = q[i][0], b = q[i][1], c = q[i][2], d = q[i][3];
        uint32_t t[6] = {a, b, c, a, c, d};
        memcpy(fv + 3 * nf, t, sizeof t);
        nf += 2;
    }
    *nv = 8;
    return nf;
}

/* N x M quad grid with wrap-around in both directions (all valence 6);
 * vertex offset `off` lets two tori share one index space. */
static inline uint32_t tm_torus_off(uint32_t *fv, uint32_t *nv, uint32_t N, uint32_t M, uint32_t off)
{
    uint32_t nf = 0;
    for (uint32_t i = 0; i < N; i++)
        for (uint32_t j = 0; j < M; j++) {
            uint32_t a = off + i * M + j, b = off + ((i + 1) % N) * M + j;
            uint32_t c = off + ((i + 1) % N) * M + (j + 1) % M, d = off + i * M + (j + 1) % M;
            uint32_t t[6] = {a, b, c, a, c, d};
            memcpy(fv + 3 * nf, t, sizeof t);
            nf += 2;
        }
    *nv = off + N * M;
    return nf;
}

static inline uint32_t tm_torus(uint32_t *fv, uint32_t *nv, uint32_t N, uint32_t M)
{
    return tm_torus_off(fv, nv, N, M, 0);
}

/* two 4x4 tori, each minus one triangle, glued along the holes: genus 2 */
static inline uint32_t tm_genus2(uint32_t *fv, uint32_t *nv)
{
    uint32_t nva, nvb;
    uint32_t na = tm_torus_off(fv, &nva, 4, 4, 0);
    uint32_t nb = tm_torus_off(fv + 3 * na, &nvb, 4, 4, 16);
    /* face 0 of A is (0, 4, 5); face 0 of B is (16, 20, 21). Drop both, and map
     * B's hole (p', q', r') = (16, 20, 21) onto A's (q, p, r) = (4, 0, 5) so the
     * glued edges get opposite directions. Vertices 17.. shift down to fill. */
    uint32_t nf = 0;
    for (uint32_t f = 0; f < na + nb; f++) {
        if (f == 0 || f == na) continue;
        for (int k = 0; k < 3; k++) {
            uint32_t v = fv[3 * f + k];
            if (v == 16) v = 4;
            else if (v == 20) v = 0;
            else if (v == 21) v = 5;
            else if (v >= 16) v = v - 17 + 16 - (v > 20) - (v > 21);
            fv[3 * nf + k] = v;
        }
        nf++;
    }
    *nv = nvb - 3;
    return nf;
}

/* open disk: a fan of K triangles around centre 0 (boundary 1..K) */
static inline uint32_t tm_fan(uint32_t *fv, uint32_t *nv, uint32_t K)
{
    for (uint32_t i = 0; i < K; i++) {
        fv[3 * i] = 0;
        fv[3 * i + 1] = 1 + i;
        fv[3 * i + 2] = 1 + (i + 1) % K;
    }
    *nv = K + 1;
    return K;
}

/* open disk: a K-fan (centre 0, ring 1..K) plus an outer ring K+1..3K, so
 * boundary vertices have valences 3 and 4, the ring vertices 6 (interior)
 * and the centre K */
static inline uint32_t tm_disk2(uint32_t *fv, uint32_t *nv, uint32_t K)
{
    uint32_t nf = tm_fan(fv, nv, K);
    for (uint32_t i = 0; i < K; i++) {
        uint32_t a = 1 + i, b = 1 + (i + 1) % K;
        uint32_t o0 = K + 1 + 2 * i, o1 = o0 + 1, o2 = K + 1 + (2 * i + 2) % (2 * K);
        uint32_t t[9] = {a, o0, o1, a, o1, b, b, o1, o2};
        memcpy(fv + 3 * nf, t, sizeof t);
        nf += 3;
    }
    *nv = 3 * K + 1;
    return nf;
}

/* open strip of 2*L triangles between rows 0..L and L+1..2L+1 */
static inline uint32_t tm_strip(uint32_t *fv, uint32_t *nv, uint32_t L)
{
    uint32_t nf = 0;
    for (uint32_t i = 0; i < L; i++) {
        uint32_t a = i, b = i + 1, c = L + 1 + i + 1, d = L + 1 + i;
        uint32_t t[6] = {a, b, c, a, c, d};
        memcpy(fv + 3 * nf, t, sizeof t);
        nf += 2;
    }
    *nv = 2 * (L + 1);
    return nf;
}

/* an open cylinder (annulus): N x M grid, wrapping in j only; 2 boundary loops */
static inline uint32_t tm_cylinder(uint32_t *fv, uint32_t *nv, uint32_t N, uint32_t M)
{
    uint32_t nf = 0;
    for (uint32_t i = 0; i < N; i++)
        for (uint32_t j = 0; j < M; j++) {
            uint32_t a = i * M + j, b = (i + 1) * M + j;
            uint32_t c = (i + 1) * M + (j + 1) % M, d = i * M + (j + 1) % M;
            uint32_t t[6] = {a, b, c, a, c, d};
            memcpy(fv + 3 * nf, t, sizeof t);
            nf += 2;
        }
    *nv = (N + 1) * M;
    return nf;
}

/* a tetrahedron and an octahedron in one index space */
static inline uint32_t tm_two(uint32_t *fv, uint32_t *nv)
{
    uint32_t nva, nvb;
    uint32_t na = tm_tetra(fv, &nva);
    uint32_t nb = tm_octa(fv + 3 * na, &nvb);
    for (uint32_t i = 0; i < 3 * nb; i++) fv[3 * na + i] += nva;
    *nv = nva + nvb;
    return na + nb;
}

/* closed bipyramid: equator 0..K-1 (valence 4), apexes K (top) and K+1
 * (bottom) of valence K */
static inline uint32_t tm_bipyramid(uint32_t *fv, uint32_t *nv, uint32_t K)
{
    for (uint32_t i = 0; i < K; i++) {
        uint32_t a = i, b = (i + 1) % K;
        uint32_t t[6] = {a, b, K, b, a, K + 1};
        memcpy(fv + 6 * i, t, sizeof t);
    }
    *nv = K + 2;
    return 2 * K;
}

/* The meshes the lift and iterator tests sweep, by name: "tetra", "octa",
 * "icosa", "torus" (4x4), "genus2", "disk2" (K = 5), "fan7", "strip" (L = 3),
 * "cylinder" (2x5), "bipyrK"; 0 faces for any other name. */
static inline uint32_t tm_named(const char *name, uint32_t *fv, uint32_t *nv)
{
    *nv = 0;
    if (!strcmp(name, "tetra")) return tm_tetra(fv, nv);
    if (!strcmp(name, "octa")) return tm_octa(fv, nv);
    if (!strcmp(name, "icosa")) return tm_icosa(fv, nv);
    if (!strcmp(name, "torus")) return tm_torus(fv, nv, 4, 4);
    if (!strcmp(name, "genus2")) return tm_genus2(fv, nv);
    if (!strcmp(name, "disk2")) return tm_disk2(fv, nv, 5);
    if (!strcmp(name, "fan7")) return tm_fan(fv, nv, 7);
    if (!strcmp(name, "strip")) return tm_strip(fv, nv, 3);
    if (!strcmp(name, "cylinder")) return tm_cylinder(fv, nv, 2, 5);
    if (!strncmp(name, "bipyr", 5)) return tm_bipyramid(fv, nv, (uint32_t)atoi(name + 5));
    return 0;
}

#endif
