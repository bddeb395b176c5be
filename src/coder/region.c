/* region.c -- the part of a stream a box needs (region.h, CODER.md §8.5). */
#include "coder/region.h"

#include <math.h>
#include <string.h>

unsigned srs_region_rings(unsigned j)
{
    if (j == 0) j = 1;
    if (j > 32) return 1;
    uint64_t d = (uint64_t)1 << j;
    return (unsigned)((SRS_REGION_REACH + d - 1) / d);
}

uint32_t srs_region_select(const srs_basemesh *m, unsigned levels, const double lo[3], const double hi[3],
                           uint8_t *sel)
{
    uint32_t n = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        int meets = 1;
        for (int a = 0; a < 3 && meets; a++) {
            double mn = 0, mx = 0;
            for (int k = 0; k < 3; k++) {
                double x = ldexp(m->pos[3 * (size_t)m->fv[3 * (size_t)f + k] + a], -(int)levels);
                if (k == 0 || x < mn) mn = x;
                if (k == 0 || x > mx) mx = x;
            }
            meets = mx >= lo[a] && mn <= hi[a];
        }
        sel[f] = (uint8_t)meets;
        n += (uint32_t)meets;
    }
    return n;
}

/* dist[f]: the vertex-ring distance of face f from the selection (faces
 * sharing a vertex are one ring apart), at most `cap` (cap: farther). */
static int face_rings(srs_ctx *ctx, const srs_basemesh *m, const uint8_t *sel, uint32_t cap, uint32_t *dist)
{
    uint32_t nv = m->nv, nf = m->nf;
    uint32_t *vd = srs_malloc(ctx, ((size_t)nv + 1) * sizeof *vd);
    if (!vd) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the rings of %u base vertices", nv);
    for (uint32_t f = 0; f < nf; f++) dist[f] = sel[f] ? 0 : cap;
    /* vd[v]: the least distance of a face at v; a face is one more than
     * the least of its corners' vd. Relax until nothing changes: at most
     * cap sweeps, each O(faces). */
    for (uint32_t r = 0; r < cap; r++) {
        for (uint32_t v = 0; v < nv; v++) vd[v] = cap;
        for (uint32_t f = 0; f < nf; f++)
            for (int k = 0; k < 3; k++) {
                uint32_t v = m->fv[3 * (size_t)f + k];
                if (dist[f] < vd[v]) vd[v] = dist[f];
            }
        int changed = 0;
        for (uint32_t f = 0; f < nf; f++)
            for (int k = 0; k < 3; k++) {
                uint32_t d = vd[m->fv[3 * (size_t)f + k]];
                if (d + 1 < dist[f]) { dist[f] = d + 1; changed = 1; }
            }
        if (!changed) break;
    }
    srs_free(ctx, vd);
    return SRS_OK;
}

int srs_region_nodes(srs_ctx *ctx, const srs_basemesh *m, const srs_zt_tree *t, const uint8_t *sel,
                     uint8_t *need)
{
    memset(need, 0, t->count);
    if (!t->count) return SRS_OK;
    const uint32_t cap = srs_region_rings(1) + 1;
    uint32_t *dist = srs_malloc(ctx, ((size_t)m->nf + 1) * sizeof *dist);
    if (!dist) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for the rings of %u base faces", m->nf);
    int rc = face_rings(ctx, m, sel, cap, dist);
    uint64_t most = 0;
    for (unsigned j = 1; j <= t->levels; j++) {
        uint64_t n = srs_level_new_count(m, j);
        if (n > most) most = n;
    }
    uint8_t *rec = rc ? NULL : srs_malloc(ctx, (size_t)most + 1);
    if (!rc && !rec) rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %llu records", (unsigned long long)most);
    for (unsigned j = 1; !rc && j <= t->levels; j++) {
        /* rec[r]: record r of level j is in the closed patch of a face
         * within the rings; a record on a base edge is in both faces' */
        const uint32_t rings = srs_region_rings(j);
        const uint64_t half = (uint64_t)1 << (j - 1);
        for (uint32_t f = 0; f < m->nf; f++) {
            uint64_t s = srs_patch_level_start(m, j, f), c = srs_patch_level_count(m, j, f), r = 0;
            for (uint32_t k = 0; k < 3; k++) {
                uint32_t h = 3 * f + k;
                if (!srs_he_is_canonical(m, h)) continue;
                uint32_t o = m->he_opp[h], d = dist[f];
                if (o != SRS_NONE && dist[o / 3] < d) d = dist[o / 3];
                memset(rec + s + r, d <= rings, (size_t)half);
                r += half;
            }
            memset(rec + s + r, dist[f] <= rings, (size_t)(c - r));
        }
        for (uint32_t i = t->level_start[j]; i < t->level_start[j + 1]; i++) need[i] = rec[t->record[i]];
    }
    srs_free(ctx, rec);
    srs_free(ctx, dist);
    return rc;
}
