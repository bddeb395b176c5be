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

/* The patches of the old file last read (a new face needs its old face and
 * the owners of that face's edges: at most four). */
enum { SLOTS = 4 };
typedef struct {
    srs_file *in;
    const srs_basemesh *om;
    unsigned l;
    uint32_t face[SLOTS], next;
    double *buf[SLOTS];
} patch_cache;

static int take(patch_cache *pc, const uint32_t *fmap, const uint8_t *frot, uint32_t f, const uint32_t c[3], double *out)
{
    const srs_basemesh *om = pc->om;
    uint32_t oc[3];
    for (int k = 0; k < 3; k++) oc[(frot[f] + k) % 3] = c[k];
    srs_gp p = {fmap[f], oc[0], oc[1], oc[2]};
    uint64_t i = srs_gp_file_index(om, pc->l, p);
    uint32_t g = p.f; /* the face whose patch holds record i: p.f, or the owner of p's edge */
    int k = oc[2] == 0 ? 0 : oc[0] == 0 ? 1 : oc[1] == 0 ? 2 : -1;
    if (k >= 0) g = om->edge_he[om->he_edge[3 * p.f + (uint32_t)k]] / 3;
    int s = 0;
    while (s < SLOTS && pc->face[s] != g) s++;
    if (s == SLOTS) {
        s = (int)(pc->next++ % SLOTS);
        pc->face[s] = SRS_NONE;
        int rc = srs_file_read_patch(pc->in, pc->l, g, pc->buf[s]);
        if (rc) return rc;
        pc->face[s] = g;
    }
    memcpy(out, pc->buf[s] + 3 * (i - srs_patch_level_start(om, pc->l, g)), 3 * sizeof *out);
    return SRS_OK;
}

/*
 * Level l of the new base nm in its file order (layout.h): for each new
 * face, its canonical edges' odd points, then its interior odd points row
 * by row; each taken from the old file at the same grid point written in
 * the old face fmap[f], whose corner (frot[f] + k) mod 3 is new corner k.
 * Written a face at a time.
 */
static int move_level(patch_cache *pc, const srs_basemesh *nm, const uint32_t *fmap, const uint8_t *frot,
                      srs_writer *w, double *rec)
{
    uint32_t n = 1u << pc->l, c[3];
    int rc = SRS_OK;
    for (uint32_t f = 0; !rc && f < nm->nf; f++) {
        uint64_t j = 0;
        for (uint32_t k = 0; k < 3; k++) /* edge k runs from corner k to k + 1 */
            if (srs_he_is_canonical(nm, 3 * f + k))
                for (uint32_t t = 1; !rc && t < n; t += 2) {
                    c[k] = n - t, c[(k + 1) % 3] = t, c[(k + 2) % 3] = 0;
                    rc = take(pc, fmap, frot, f, c, rec + 3 * j++);
                }
        for (uint32_t v = 1; !rc && v < n; v++)
            for (uint32_t x = 1; !rc && v + x < n; x++) {
                c[0] = n - v - x, c[1] = v, c[2] = x;
                if ((c[0] | v | x) & 1) rc = take(pc, fmap, frot, f, c, rec + 3 * j++);
            }
        if (!rc) rc = srs_writer_put(w, rec, j);
    }
    return rc;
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
    uint64_t most = 1; /* records of the largest patch */
    for (unsigned l = 1; l <= levels; l++)
        for (uint32_t f = 0; f < nf; f++)
            if (srs_patch_level_count(om, l, f) > most) most = srs_patch_level_count(om, l, f);
    patch_cache pc = {.in = in, .om = om};
    int ok = fvn && vmap && fmap && frot && pos;
    double *rec = srs_malloc(ctx, 3 * (size_t)most * sizeof *rec);
    ok &= rec != NULL;
    for (int s = 0; s < SLOTS; s++) ok &= (pc.buf[s] = srs_malloc(ctx, 3 * (size_t)most * sizeof *rec)) != NULL;
    if (!ok) rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory relabelling the base mesh");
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
        pc.l = l;
        for (int s = 0; s < SLOTS; s++) pc.face[s] = SRS_NONE;
        rc = srs_writer_level_begin(w, l);
        if (!rc) rc = move_level(&pc, &nm, fmap, frot, w, rec);
        if (!rc) rc = srs_writer_level_end(w);
    }
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    srs_basemesh_free(ctx, &nm);
    void *arr[] = {fvn, vmap, fmap, frot, pos, rec, pc.buf[0], pc.buf[1], pc.buf[2], pc.buf[3]};
    for (size_t i = 0; i < sizeof arr / sizeof arr[0]; i++) srs_free(ctx, arr[i]);
    return rc;
}
