/* refine_ply.c -- the scale benchmark's input: an OBJ triangle mesh (v and f
 * lines only), each triangle split into K x K by dividing its edges in K
 * equal parts (K = 2 is the 1-to-4 midpoint refinement), every vertex then
 * moved by uniform noise of +-NOISE x the bounding-box diagonal on each
 * axis, written as binary little-endian PLY (float32 positions, uint8 +
 * int32 faces). The noise keeps the refined mesh from being piecewise
 * planar, so that the simplifier has real detail to weigh, and is small
 * enough (1e-5 by default) not to fold it. A fixed seed: the same input
 * every run.
 *
 *   cc -O2 -o refine_ply bench/refine_ply.c -lm
 *   refine_ply IN.obj K OUT.ply [NOISE]
 *
 * Not part of the library: a benchmark tool, with its own plain parser. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void die(const char *m)
{
    fprintf(stderr, "refine_ply: %s\n", m);
    exit(1);
}

static void *xalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) die("out of memory");
    return p;
}

/* open addressing from the edge (lo, hi) to the index of its first inner
 * vertex (from lo towards hi) */
typedef struct { uint64_t key; uint32_t first; } slot;
static slot *tab;
static size_t tab_mask;

static uint32_t *edge_slot(uint32_t a, uint32_t b, int *fresh)
{
    uint64_t key = a < b ? ((uint64_t)a << 32 | b) : ((uint64_t)b << 32 | a);
    size_t h = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 17) & tab_mask;
    while (tab[h].key && tab[h].key != key + 1) h = (h + 1) & tab_mask;
    *fresh = !tab[h].key;
    tab[h].key = key + 1;
    return &tab[h].first;
}

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static double unit(void) /* in [-1, 1) */
{
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}

int main(int argc, char **argv)
{
    if (argc < 4) die("usage: refine_ply IN.obj K OUT.ply [NOISE]");
    long k = strtol(argv[2], NULL, 10);
    double noise = argc > 4 ? strtod(argv[4], NULL) : 1e-5;
    if (k < 1 || k > 1000) die("K must be 1..1000");
    FILE *f = fopen(argv[1], "r");
    if (!f) die("cannot open the input");
    size_t nv = 0, nf = 0, cv = 1024, cf = 1024;
    double *v = xalloc(cv * 3 * sizeof *v);
    uint32_t *t = xalloc(cf * 3 * sizeof *t);
    char line[512];
    while (fgets(line, sizeof line, f)) {
        if (line[0] == 'v' && line[1] == ' ') {
            if (nv == cv) v = realloc(v, (cv *= 2) * 3 * sizeof *v);
            if (!v || sscanf(line + 2, "%lf %lf %lf", v + 3 * nv, v + 3 * nv + 1, v + 3 * nv + 2) != 3)
                die("bad vertex line");
            nv++;
        } else if (line[0] == 'f' && line[1] == ' ') {
            long a, b, c;
            if (sscanf(line + 2, "%ld%*[^ ] %ld%*[^ ] %ld", &a, &b, &c) != 3 &&
                sscanf(line + 2, "%ld %ld %ld", &a, &b, &c) != 3)
                die("bad face line (triangles only)");
            if (nf == cf) t = realloc(t, (cf *= 2) * 3 * sizeof *t);
            if (!t || a < 1 || b < 1 || c < 1 || (size_t)a > nv || (size_t)b > nv || (size_t)c > nv)
                die("bad face index");
            t[3 * nf] = (uint32_t)a - 1, t[3 * nf + 1] = (uint32_t)b - 1, t[3 * nf + 2] = (uint32_t)c - 1;
            nf++;
        }
    }
    fclose(f);
    if (!nv || !nf) die("no triangles");
    double lo[3], hi[3];
    for (int j = 0; j < 3; j++) lo[j] = hi[j] = v[j];
    for (size_t i = 0; i < nv; i++)
        for (int j = 0; j < 3; j++) {
            if (v[3 * i + j] < lo[j]) lo[j] = v[3 * i + j];
            if (v[3 * i + j] > hi[j]) hi[j] = v[3 * i + j];
        }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));

    /* edges: at most 3 nf; inner vertices: (k-1) per edge, (k-1)(k-2)/2 per face */
    size_t ne = 3 * nf, onv = nv + ne * (size_t)(k - 1) + nf * (size_t)((k - 1) * (k - 2) / 2);
    size_t onf = nf * (size_t)(k * k);
    if (onv > UINT32_MAX || onf > (size_t)INT32_MAX) die("output too large");
    for (tab_mask = 1; tab_mask < 2 * ne; tab_mask <<= 1) {}
    tab = calloc(tab_mask, sizeof *tab);
    tab_mask--;
    float *ov = xalloc(onv * 3 * sizeof *ov);
    uint32_t *grid = xalloc((size_t)(k + 1) * (k + 2) / 2 * sizeof *grid);
    FILE *o = fopen(argv[3], "wb");
    if (!tab || !o) die("cannot create the output");
    size_t m = 0;
#define PUT(P) do { for (int j_ = 0; j_ < 3; j_++) ov[3 * m + j_] = (float)((P)[j_] + noise * diag * unit()); m++; } while (0)
    for (size_t i = 0; i < nv; i++) PUT(v + 3 * i);
    /* faces first pass: vertex ids, then all faces are written */
    uint32_t *of = xalloc(onf * 3 * sizeof *of);
    size_t q = 0;
    for (size_t i = 0; i < nf; i++) {
        const uint32_t c[3] = {t[3 * i], t[3 * i + 1], t[3 * i + 2]};
        const double *P[3] = {v + 3 * c[0], v + 3 * c[1], v + 3 * c[2]};
        /* grid point (r, s): r steps from corner 0 towards 1, s from 0 towards 2 */
#define G(r, s) grid[(size_t)(r) * (2 * k + 3 - (r)) / 2 + (s)]
        G(0, 0) = c[0], G(k, 0) = c[1], G(0, k) = c[2];
        const int ends[3][2] = {{0, 1}, {1, 2}, {0, 2}};
        for (int e = 0; e < 3; e++) {
            uint32_t a = c[ends[e][0]], b = c[ends[e][1]];
            int fresh;
            uint32_t *first = edge_slot(a, b, &fresh);
            if (fresh) {
                uint32_t lo_v = a < b ? a : b, hi_v = a < b ? b : a;
                *first = (uint32_t)m;
                for (long s = 1; s < k; s++) {
                    double p[3];
                    for (int j = 0; j < 3; j++) p[j] = v[3 * lo_v + j] + (v[3 * hi_v + j] - v[3 * lo_v + j]) * s / k;
                    PUT(p);
                }
            }
            for (long s = 1; s < k; s++) {
                /* the s-th point from a towards b */
                uint32_t id = *first + (uint32_t)(a < b ? s - 1 : k - 1 - s);
                if (e == 0) G(s, 0) = id;
                else if (e == 1) G(k - s, s) = id;
                else G(0, s) = id;
            }
        }
        for (long r = 1; r < k; r++)
            for (long s = 1; r + s < k; s++) {
                double p[3];
                for (int j = 0; j < 3; j++)
                    p[j] = P[0][j] + (P[1][j] - P[0][j]) * r / k + (P[2][j] - P[0][j]) * s / k;
                G(r, s) = (uint32_t)m;
                PUT(p);
            }
        for (long r = 0; r < k; r++)
            for (long s = 0; r + s < k; s++) {
                of[q++] = G(r, s), of[q++] = G(r + 1, s), of[q++] = G(r, s + 1);
                if (r + s + 1 < k) of[q++] = G(r + 1, s), of[q++] = G(r + 1, s + 1), of[q++] = G(r, s + 1);
            }
#undef G
    }
    fprintf(o, "ply\nformat binary_little_endian 1.0\ncomment refine_ply K=%ld noise=%g\n"
               "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n"
               "element face %zu\nproperty list uchar int vertex_indices\nend_header\n",
            k, noise, m, q / 3);
    if (fwrite(ov, sizeof *ov, 3 * m, o) != 3 * m) die("write failed");
    unsigned char rec[13];
    rec[0] = 3;
    for (size_t i = 0; i < q / 3; i++) {
        memcpy(rec + 1, of + 3 * i, 12); /* little-endian hosts (the bench machines) */
        if (fwrite(rec, 1, 13, o) != 13) die("write failed");
    }
    if (fclose(o)) die("write failed");
    fprintf(stderr, "refine_ply: %zu vertices, %zu faces\n", m, q / 3);
    return 0;
}
