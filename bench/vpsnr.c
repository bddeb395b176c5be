/*
 * vpsnr.c -- vertex PSNR of bench_rd_equal.sh: the vertices of two OBJ
 * files ('v x y z' lines; faces ignored) compared by nearest vertex, since
 * neither Draco nor srstream keeps the input's vertex order. RMS over A's
 * vertices of the distance to the nearest of B's, the same from B to A, the
 * larger of the two; PSNR = 20 log10(diag / RMS), diag the bounding-box
 * diagonal of A. Prints the PSNR ("inf" at RMS 0).
 * Build: cc -O2 -o vpsnr bench/vpsnr.c -lm; run: vpsnr A.obj B.obj
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    double *p;
    size_t n, cap;
} cloud;

static int load(const char *path, cloud *c)
{
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        double x, y, z;
        if (line[0] != 'v' || line[1] != ' ' || sscanf(line + 2, "%lf %lf %lf", &x, &y, &z) != 3) continue;
        if (c->n == c->cap) {
            c->cap = c->cap ? 2 * c->cap : 1024;
            double *q = realloc(c->p, 3 * c->cap * sizeof *q);
            if (!q) { fclose(f); return -1; }
            c->p = q;
        }
        c->p[3 * c->n] = x, c->p[3 * c->n + 1] = y, c->p[3 * c->n + 2] = z;
        c->n++;
    }
    fclose(f);
    return c->n ? 0 : -1;
}

/* A uniform grid over B: cell lists by counting sort. */
typedef struct {
    const cloud *c;
    double lo[3], h;
    int dim[3];
    size_t *start, *idx;
} grid;

static int cell_of(const grid *g, const double *p, int k)
{
    int i = (int)floor((p[k] - g->lo[k]) / g->h);
    return i < 0 ? 0 : i >= g->dim[k] ? g->dim[k] - 1 : i;
}

static size_t cell_id(const grid *g, int x, int y, int z) { return ((size_t)z * g->dim[1] + y) * g->dim[0] + x; }

static void build(grid *g, const cloud *c)
{
    double hi[3];
    g->c = c;
    for (int k = 0; k < 3; k++) g->lo[k] = hi[k] = c->p[k];
    for (size_t i = 0; i < c->n; i++)
        for (int k = 0; k < 3; k++) {
            g->lo[k] = fmin(g->lo[k], c->p[3 * i + k]);
            hi[k] = fmax(hi[k], c->p[3 * i + k]);
        }
    double ext = fmax(fmax(hi[0] - g->lo[0], hi[1] - g->lo[1]), hi[2] - g->lo[2]);
    g->h = ext > 0 ? ext / fmax(1, cbrt((double)c->n)) : 1;
    size_t cells = 1;
    for (int k = 0; k < 3; k++) {
        g->dim[k] = (int)((hi[k] - g->lo[k]) / g->h) + 1;
        cells *= (size_t)g->dim[k];
    }
    g->start = calloc(cells + 1, sizeof *g->start);
    g->idx = malloc(c->n * sizeof *g->idx);
    if (!g->start || !g->idx) { fprintf(stderr, "vpsnr: out of memory\n"); exit(1); }
    for (size_t i = 0; i < c->n; i++)
        g->start[cell_id(g, cell_of(g, c->p + 3 * i, 0), cell_of(g, c->p + 3 * i, 1), cell_of(g, c->p + 3 * i, 2)) + 1]++;
    for (size_t k = 0; k < cells; k++) g->start[k + 1] += g->start[k];
    size_t *fill = malloc(cells * sizeof *fill);
    if (!fill) { fprintf(stderr, "vpsnr: out of memory\n"); exit(1); }
    memcpy(fill, g->start, cells * sizeof *fill);
    for (size_t i = 0; i < c->n; i++)
        g->idx[fill[cell_id(g, cell_of(g, c->p + 3 * i, 0), cell_of(g, c->p + 3 * i, 1), cell_of(g, c->p + 3 * i, 2))]++] = i;
    free(fill);
}

/* Squared distance from q to its nearest point of the grid's cloud: rings
 * of cells outwards until the ring's inner bound exceeds the best. */
static double nearest2(const grid *g, const double *q)
{
    int c[3] = {cell_of(g, q, 0), cell_of(g, q, 1), cell_of(g, q, 2)};
    double best = INFINITY;
    int maxr = g->dim[0] + g->dim[1] + g->dim[2];
    for (int r = 0; r <= maxr; r++) {
        if (r > 1 && (double)(r - 1) * g->h * (double)(r - 1) * g->h > best) break;
        for (int z = c[2] - r; z <= c[2] + r; z++)
            for (int y = c[1] - r; y <= c[1] + r; y++)
                for (int x = c[0] - r; x <= c[0] + r; x++) {
                    if (x < 0 || y < 0 || z < 0 || x >= g->dim[0] || y >= g->dim[1] || z >= g->dim[2]) continue;
                    if (abs(x - c[0]) != r && abs(y - c[1]) != r && abs(z - c[2]) != r) continue;
                    size_t id = cell_id(g, x, y, z);
                    for (size_t k = g->start[id]; k < g->start[id + 1]; k++) {
                        const double *p = g->c->p + 3 * g->idx[k];
                        double d = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                   (p[2] - q[2]) * (p[2] - q[2]);
                        if (d < best) best = d;
                    }
                }
    }
    return best;
}

static double rms(const cloud *a, const cloud *b)
{
    grid g;
    build(&g, b);
    double s = 0;
    for (size_t i = 0; i < a->n; i++) s += nearest2(&g, a->p + 3 * i);
    free(g.start);
    free(g.idx);
    return sqrt(s / (double)a->n);
}

int main(int argc, char **argv)
{
    cloud a = {NULL, 0, 0}, b = {NULL, 0, 0};
    if (argc != 3 || load(argv[1], &a) || load(argv[2], &b)) {
        fprintf(stderr, "usage: vpsnr A.obj B.obj (both with vertices)\n");
        return 2;
    }
    double lo[3], hi[3], d2 = 0;
    for (int k = 0; k < 3; k++) lo[k] = hi[k] = a.p[k];
    for (size_t i = 0; i < a.n; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], a.p[3 * i + k]);
            hi[k] = fmax(hi[k], a.p[3 * i + k]);
        }
    for (int k = 0; k < 3; k++) d2 += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    double r = fmax(rms(&a, &b), rms(&b, &a));
    if (r == 0) printf("inf\n");
    else printf("%.4f\n", 20 * log10(sqrt(d2) / r));
    free(a.p);
    free(b.p);
    return 0;
}
