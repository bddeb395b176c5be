/*
 * basecode_relabel.c -- a geometry container renumbered to the order in
 * which the base connectivity traversal meets its base (docs/spec/
 * BASECODE.md §3): coded in that order, the base section spends three
 * decisions on the order instead of about log2(nv!) + log2(nf!) + 1.58 nf
 * bits. Geometry, not coefficients, is relabelled: positions do not depend
 * on the numbering, while coefficient frames follow the edges' canonical
 * directions, which the face order decides.
 */
#include "coder/basecode.h"

/*
 * Level l of the new base nm in its file order (layout.h): for each new
 * face, its canonical edges' odd points, then its interior odd points row
 * by row; each taken from the old file at the same grid point written in
 * the old face fmap[f], whose corner (frot[f] + k) mod 3 is new corner k.
 */
static void take(const srs_basemesh *om, const uint32_t *fmap, const uint8_t *frot, unsigned l, uint32_t f,
                 const uint32_t c[3], const double *src, double *out)
{
    uint32_t oc[3];
    for (int k = 0; k < 3; k++) oc[(frot[f] + k) % 3] = c[k];
    srs_gp p = {fmap[f], oc[0], oc[1], oc[2]};
    memcpy(out, src + 3 * srs_gp_file_index(om, l, p), 3 * sizeof *out);
}

static void move_level(const srs_basemesh *om, const srs_basemesh *nm, const uint32_t *fmap, const uint8_t *frot,
                       unsigned l, const double *src, double *dst)
{
    uint32_t n = 1u << l, c[3];
    uint64_t j = 0;
    for (uint32_t f = 0; f < nm->nf; f++) {
        for (uint32_t k = 0; k < 3; k++) /* edge k runs from corner k to k + 1 */
            if (srs_he_is_canonical(nm, 3 * f + k))
                for (uint32_t t = 1; t < n; t += 2) {
                    c[k] = n - t, c[(k + 1) % 3] = t, c[(k + 2) % 3] = 0;
                    take(om, fmap, frot, l, f, c, src, dst + 3 * j++);
                }
        for (uint32_t v = 1; v < n; v++)
            for (uint32_t w = 1; v + w < n; w++) {
                c[0] = n - v - w, c[1] = v, c[2] = w;
                if ((c[0] | v | w) & 1) take(om, fmap, frot, l, f, c, src, dst + 3 * j++);
            }
    }
}

int srs_geometry_relabel(srs_ctx *ctx, srs_file *in, srs_sink sink)
{
    int rc = srs_file_require_kind(in, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    const srs_basemesh *om = srs_file_mesh(in);
    unsigned levels = srs_file_desc(in)->levels;
    uint32_t nv = om->nv, nf = om->nf;
    uint32_t *fvn = srs_malloc(ctx, 3 * (size_t)nf * sizeof *fvn), *vmap = srs_malloc(ctx, (size_t)nv * sizeof *vmap);
    uint32_t *fmap = srs_malloc(ctx, (size_t)nf * sizeof *fmap);
    uint8_t *frot = srs_malloc(ctx, nf);
    double *pos = srs_malloc(ctx, 3 * (size_t)nv * sizeof *pos);
    uint64_t most = 0;
    for (unsigned l = 1; l <= levels; l++)
        if (srs_level_new_count(om, l) > most) most = srs_level_new_count(om, l);
    double *src = srs_malloc(ctx, 3 * (size_t)most * sizeof *src + 1), *dst = srs_malloc(ctx, 3 * (size_t)most * sizeof *dst + 1);
    if (!fvn || !vmap || !fmap || !frot || !pos || !src || !dst)
        rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory relabelling the base mesh");
    if (!rc) { /* the traversal's order, from a coding run whose bits are dropped */
        srs_rc_enc e;
        srs_rc_enc_init(&e, ctx, SIZE_MAX);
        srs_bio b = {1, &e, NULL, 0};
        rc = srs_basecode_conn(ctx, &b, om, nv, nf, fvn, vmap, fmap, frot);
        srs_rc_enc_free(&e);
    }
    srs_basemesh nm;
    memset(&nm, 0, sizeof nm);
    if (!rc) {
        for (uint32_t i = 0; i < nv; i++) memcpy(pos + 3 * (size_t)i, om->pos + 3 * (size_t)vmap[i], 3 * sizeof *pos);
        rc = srs_basemesh_build(ctx, nv, nf, fvn, pos, &nm);
    }
    srs_writer *w = NULL;
    srs_container_desc desc = {.kind = SRS_KIND_GEOMETRY, .scalar = 8, .levels = levels};
    if (!rc) rc = srs_writer_open(ctx, sink, &desc, &nm, &w);
    for (unsigned l = 1; !rc && l <= levels; l++) {
        uint64_t count = srs_level_new_count(om, l);
        rc = srs_file_read(in, l, 0, count, src);
        if (!rc) {
            move_level(om, &nm, fmap, frot, l, src, dst);
            rc = srs_writer_level_begin(w, l);
        }
        if (!rc) rc = srs_writer_put(w, dst, count);
        if (!rc) rc = srs_writer_level_end(w);
    }
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    srs_basemesh_free(ctx, &nm);
    void *arr[] = {fvn, vmap, fmap, frot, pos, src, dst};
    for (size_t i = 0; i < sizeof arr / sizeof arr[0]; i++) srs_free(ctx, arr[i]);
    return rc;
}
