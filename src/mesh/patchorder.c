/* patchorder.c -- file order of one patch's records in a level section. */
#include "mesh/patchorder.h"

void srs_porder_init(srs_porder *it, const srs_basemesh *m, unsigned l, uint32_t f)
{
    it->f = f;
    it->n = (uint32_t)1 << l;
    it->n_edges = 0;
    for (unsigned k = 0; k < 3; k++)
        if (srs_he_is_canonical(m, 3 * f + k)) it->edge_k[it->n_edges++] = (uint8_t)k;
    it->cur_edge = 0;
    it->s = 1;
    it->v = 1;
    it->w = 1;
}

/* Advances (v, w) to the next interior point that is odd at this level (an
 * all-even point belongs to a coarser section). Returns 0 past the last row. */
static int next_interior(srs_porder *it)
{
    uint32_t n = it->n;
    while (it->v + 2 <= n) {
        if (it->w + it->v < n) {
            if (it->v % 2 == 1 || it->w % 2 == 1) return 1;
            it->w++;
            continue;
        }
        it->v++;
        it->w = 1;
    }
    return 0;
}

size_t srs_porder_next(srs_porder *it, srs_gp *out, size_t cap)
{
    size_t k = 0;
    while (k < cap && it->cur_edge < it->n_edges) {
        out[k++] = srs_gp_on_edge(it->f, it->n, it->edge_k[it->cur_edge], it->s);
        it->s += 2;
        if (it->s >= it->n) {
            it->cur_edge++;
            it->s = 1;
        }
    }
    while (k < cap && next_interior(it)) {
        srs_gp p = {it->f, it->n - it->v - it->w, it->v, it->w};
        out[k++] = p;
        it->w++;
    }
    return k;
}

uint64_t srs_patch_level_points(const srs_basemesh *m, unsigned l, uint32_t f, srs_gp *out)
{
    srs_porder it;
    srs_porder_init(&it, m, l, f);
    uint64_t total = 0;
    size_t got;
    while ((got = srs_porder_next(&it, out + total, 4096)) > 0) total += got;
    return total;
}
