/* canonical.c -- the canonical vertex and face order of M^j (canonical.h). */
#include "mesh/canonical.h"

uint64_t srs_canonical_index(const srs_basemesh *m, unsigned j, srs_gp p)
{
    unsigned l = srs_gp_level(&p, j);
    if (l == 0) return srs_gp_id(m, j, p);
    return srs_level_vertex_count(m, l - 1) + srs_gp_file_index(m, j, p);
}

uint64_t srs_level_faces_next(const srs_basemesh *m, unsigned j, srs_face_iter *it,
                              uint32_t *tri, uint64_t cap)
{
    uint32_t n = 1u << j;
    uint64_t k = 0;
    while (k < cap && it->f < m->nf) {
        uint32_t f = it->f, v = it->v, w = it->w, u = n - v - w;
        srs_gp c[3];
        if (!it->down) {
            c[0] = (srs_gp){f, u, v, w};
            c[1] = (srs_gp){f, u - 1, v + 1, w};
            c[2] = (srs_gp){f, u - 1, v, w + 1};
        } else {
            c[0] = (srs_gp){f, u - 1, v + 1, w};
            c[1] = (srs_gp){f, u - 2, v + 1, w + 1};
            c[2] = (srs_gp){f, u - 1, v, w + 1};
        }
        for (int q = 0; q < 3; q++) tri[3 * k + q] = (uint32_t)srs_canonical_index(m, j, c[q]);
        k++;
        /* next triangle: the down one of this cell if it exists, else the next cell */
        if (!it->down && v + w + 2 <= n) {
            it->down = 1;
            continue;
        }
        it->down = 0;
        if (++it->w + it->v >= n) {
            it->w = 0;
            if (++it->v >= n) {
                it->v = 0;
                it->f++;
            }
        }
    }
    return k;
}
