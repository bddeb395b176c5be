/*
 * butterfly.h -- the Butterfly prediction stencils of DESIGN §3.1: the odd
 * vertices of level j >= 1 predicted from M^{j-1}. Nothing else (no update,
 * no frames). See docs/spec/TRANSFORM.md, section "Prediction".
 *
 * Canonical parent edge (frames and the update rely on it):
 *  - The odd vertex on parent edge {x, y} of M^{j-1} gets (a0, a1) with the
 *    faces (a0, a1, b0) and (a1, a0, b1) counter-clockwise, and wings
 *    c0..c3 = apexes of the triangles across (a1, b0), (b0, a0), (a0, b1),
 *    (b1, a1).
 *  - Interior edge: a0 is the endpoint with the SMALLER level-(j-1) flat id.
 *  - Boundary edge: (a0, a1) runs counter-clockwise in the only face of the
 *    edge, so that face is (a0, a1, b0); b1 = UINT64_MAX.
 *  Both rules depend only on M^{j-1} (a decoder can derive them).
 *
 * Rules (exactly as OpenMesh 9's ModifiedButterflyT; "valence" = the raw
 * neighbour count K, boundary vertices included):
 *  - boundary edge: 9/16 (a0 + a1) - 1/16 (p0 + p1), p0 / p1 the boundary
 *    neighbours of a0 / a1 other than a1 / a0;
 *  - interior edge, (K0 == 6 and K1 == 6) or (a0 boundary and K1 == 6) or
 *    (a1 boundary and K0 == 6) or (both boundary): the 8-point stencil, a
 *    missing wing across (x, y) of face (x, y, z) replaced by x + y - z;
 *  - otherwise the K-rule 3/4 v + sum_i s_i v_i of each interior endpoint of
 *    valence != 6 (v_0 = the other endpoint), averaged over the (one or two)
 *    contributing endpoints.
 */
#ifndef SRS_BUTTERFLY_H
#define SRS_BUTTERFLY_H

#include "core/residency.h"
#include "mesh/patch.h"
#include "mesh/patchorder.h"

/* Symmetric 8-point weights a (a0, a1), b (b0, b1), c (wings); the classical
 * ones are SRS_BFLY_CLASSICAL. Affine invariance needs 2a + 2b + 4c = 1. */
typedef struct {
    double a, b, c;
} srs_bfly_weights;

#define SRS_BFLY_CLASSICAL ((srs_bfly_weights){0.5, 0.125, -0.0625})

typedef struct {
    /* interior parent edge, both endpoints interior of valence 6 (then all
     * eight points exist): the only stencils that take non-classical weights */
    int optimizable;
    /* the 8-point rule applies and all eight points exist (optimizable, or a
     * boundary endpoint without a missing wing): pt[] is filled */
    int regular;
    /* if regular: level-(j-1) flat ids a0, a1, b0, b1, c0, c1, c2, c3 */
    uint64_t pt[8];
    /* if not optimizable: the classical stencil as n (id, weight) pairs
     * (ids may repeat); id and w point into the workspace and are valid until
     * its next use. Empty (n = 0) when optimizable. */
    unsigned n;
    uint64_t *id;
    double *w;
    /* parent edge and apexes (level-(j-1) flat ids), canonical as above;
     * b1 = UINT64_MAX on a boundary edge */
    uint64_t a0, a1, b0, b1;
} srs_stencil;

/* Per-thread scratch space for srs_butterfly_stencil: sized once for the
 * base mesh's maximum valence so that no stencil allocates. */
typedef struct srs_bfly_ws srs_bfly_ws;

/* NULL (with an error on ctx) if out of memory. */
srs_bfly_ws *srs_bfly_ws_create(srs_ctx *ctx, const srs_basemesh *m);
void srs_bfly_ws_free(srs_ctx *ctx, srs_bfly_ws *ws);
/* Stencils evaluated with ws on an array in `coarse` (a region of the
 * resident-set guard, srs_rss_region_of; NULL: none) probe their points
 * there (core/residency.h): srs_butterfly_predict2 and the border points of
 * srs_butterfly_subdivide / merge, which set it themselves. */
void srs_bfly_ws_watch(srs_bfly_ws *ws, const srs_rss_region *coarse);

/* The K-rule weights s_0..s_{K-1} of an extraordinary vertex of valence K
 * (centre weight 3/4): K = 3, K = 4 tables, K >= 5 the cosine formula (also
 * at K = 6, which the stencils never use). Returns 0, or -1 if K < 3. */
int srs_butterfly_krule(unsigned K, double *s);

/*
 * The stencil of odd vertex `odd` (a grid point of level j >= 1 with two odd
 * coordinates, any face representation). Returns SRS_OK, or SRS_E_ARG if j is
 * 0 or too large, or odd is not an odd point of level j, or the workspace was
 * made for another base mesh (a valence exceeds its capacity).
 */
int srs_butterfly_stencil(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                          srs_stencil *st);

/*
 * The stencil geometry of odd point `odd` of level j strictly inside its
 * patch (u, v, w > 0), by lattice arithmetic in face odd.f; pt holds npt
 * (4 or 8) ids, canonical as above (those of srs_butterfly_stencil):
 *  - SRS_BFLY_PATCH_FULL (only with npt == 8): both endpoints of the parent
 *    edge strictly inside the patch and the four wings in the closed patch;
 *    the stencil is optimizable and pt[0..7] = a0, a1, b0, b1, c0..c3;
 *  - SRS_BFLY_PATCH_EDGE: pt[0..3] = a0, a1, b0, b1 only (npt == 4, or some
 *    wing across a base edge);
 *  - SRS_BFLY_PATCH_NONE: odd lies on a base edge; pt is untouched.
 * The one general derivation of a patch's stencils: the row iterators of
 * srs_butterfly_subdivide and srs_odd_iter are its fast forms.
 */
enum { SRS_BFLY_PATCH_NONE = 0, SRS_BFLY_PATCH_EDGE = 1, SRS_BFLY_PATCH_FULL = 2 };
int srs_butterfly_patch_points(const srs_basemesh *m, unsigned j, srs_gp odd, unsigned npt,
                               uint64_t *pt);

/* The canonical parent edge (a0, a1) and apexes (b0, b1) of odd point `odd`
 * of level j (level-(j-1) flat ids, b1 = UINT64_MAX on a boundary edge):
 * srs_butterfly_patch_points inside a patch, else the lattice unfolded
 * across one base edge (srs_butterfly_subdivide's), else
 * srs_butterfly_stencil; the same points on every path.
 * The frame of the vertex is srs_frame_compute on these points of M^{j-1}.
 * SRS_OK or SRS_E_ARG. */
int srs_butterfly_parent_edge(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                              uint64_t out[4]);

/* The stencil of odd point `odd` of level j as the fits use it: 1 and pt[]
 * (a0, a1, b0, b1, c0..c3, as srs_stencil's pt) if optimizable, else 0;
 * srs_butterfly_patch_points where it decides, else the unfolded lattice as
 * srs_butterfly_parent_edge, else srs_butterfly_stencil.
 * Negative: an srs_error code. */
int srs_butterfly_optimizable(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                              uint64_t pt[8]);

/* Prediction of one stencil: optimizable stencils with *wt, the others
 * classically. coarse = flat M^{j-1} positions (xyz per vertex). All regular
 * stencils are summed in one fixed order, a (a0 + a1) + b (b0 + b1) +
 * c ((c0 + c1) + (c2 + c3)), so srs_butterfly_subdivide is bitwise equal. */
void srs_butterfly_eval(const srs_stencil *st, const srs_bfly_weights *wt, const double *coarse,
                        double out[3]);

/* The regular 8-point sum of srs_butterfly_eval on the points pt[] (a0, a1,
 * b0, b1, c0..c3) of P with weights *wt; the one formula every regular
 * prediction uses, so that all paths round identically. */
static inline void srs_bfly_eval8(const double *P, const uint64_t *pt, const srs_bfly_weights *wt,
                                  double *out)
{
    for (int k = 0; k < 3; k++) {
        double sa = P[3 * pt[0] + k] + P[3 * pt[1] + k];
        double sb = P[3 * pt[2] + k] + P[3 * pt[3] + k];
        double sc = (P[3 * pt[4] + k] + P[3 * pt[5] + k]) + (P[3 * pt[6] + k] + P[3 * pt[7] + k]);
        out[k] = wt->a * sa + wt->b * sb + wt->c * sc;
    }
}

/* The prediction of one odd vertex exactly as srs_butterfly_subdivide makes
 * it (bitwise), with two weight sets at once: o1 with *w1, o2 with *w2
 * (optimizable stencils; the others are classical in both). odd: any
 * representation srs_butterfly_stencil accepts. SRS_OK or SRS_E_ARG. */
int srs_butterfly_predict2(const srs_basemesh *m, unsigned j, srs_gp odd, srs_bfly_ws *ws,
                           const double *coarse, const srs_bfly_weights *w1,
                           const srs_bfly_weights *w2, double o1[3], double o2[3]);

/*
 * One level of Butterfly subdivision: writes into `fine` (flat M^j, xyz) every
 * vertex OWNED by the faces [face_begin, face_end):
 *  - the interior grid points of the face;
 *  - the points of the base edges whose canonical half-edge lies in the face;
 *  - the base vertices b whose v_he[b] lies in the face.
 * Even vertices are copied from `coarse` (flat M^{j-1}); odd ones predicted,
 * optimizable stencils with *wt, the others classically. Every vertex of M^j
 * has exactly one owner, so disjoint face ranges may run in parallel threads
 * (each call allocates its own workspace). Stencils strictly inside a patch
 * are computed by row arithmetic, those crossing one base edge away from base
 * vertices by unfolding the two faces, and only the rest (near base vertices
 * and the boundary) through srs_butterfly_stencil; all bitwise equal to
 * srs_butterfly_stencil + srs_butterfly_eval.
 * Fails with SRS_E_ARG (j == 0, j > max_levels, bad range) or SRS_E_NOMEM.
 */
int srs_butterfly_subdivide(srs_ctx *ctx, const srs_basemesh *m, unsigned j,
                            const srs_bfly_weights *wt, const double *coarse, double *fine,
                            uint32_t face_begin, uint32_t face_end);

/* srs_butterfly_subdivide, but on entry fine holds the details d at the odd
 * ids: they become d + P (the inverse's merge in place, bitwise the same as
 * subdividing and then adding d); the evens are copied from coarse. */
int srs_butterfly_merge(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *wt,
                        const double *coarse, double *fine, uint32_t face_begin, uint32_t face_end);

/* srs_butterfly_subdivide (merge 0) or srs_butterfly_merge (merge != 0) with
 * the regular stretches of the patch rows on code path `path` (frame.h's
 * SRS_FRAME_PATH_*: scalar, SSE2, AVX2; the widest available below it):
 * both functions take the widest; every path gives the same bits (tests). */
int srs_butterfly_subdivide_on(srs_ctx *ctx, int path, int merge, const srs_basemesh *m,
                               unsigned j, const srs_bfly_weights *wt, const double *coarse,
                               double *fine, uint32_t face_begin, uint32_t face_end);


/* ---- the odd vertices of one patch in file order -------------------------- */

/*
 * One odd vertex of level j: its grid point (face f's coordinates), its flat
 * level-j id and, when `fast` is set, its stencil by row arithmetic: all
 * eight points lie strictly inside the patch at level j-1, so the stencil is
 * optimizable and pt[] holds the canonical a0, a1, b0, b1, c0..c3 exactly as
 * srs_butterfly_stencil's st.pt (level-(j-1) flat ids). Otherwise (base
 * edges, and interior points next to the patch border) pt[] is unset and
 * callers take their generic path from gp.
 */
typedef struct {
    srs_gp gp;
    uint64_t id;
    int fast;
    uint64_t pt[8];
} srs_odd_rec;

/* Iterator over face f's odd vertices of level j >= 1 in file order
 * (patchorder.h: owned base edges, then the interior rows); O(1) state. */
typedef struct {
    srs_porder edges;      /* the base-edge part */
    uint64_t edges_left;
    const srs_basemesh *m;
    unsigned j;
    int stencils;          /* 0: ids only (fast = 0 everywhere) */
    uint32_t f;
    uint64_t n, hm, fin0, cin0;
    uint64_t v, w;         /* next interior candidate (fine row, column) */
    uint64_t row_v;        /* row whose tables below are set (0: none) */
    uint64_t frow;         /* fine id of (v, 0) */
    uint64_t rb[2][8];     /* coarse row bases of the row's two types */
    int64_t wlo[2], whi[2];/* fast range of coarse columns W per type */
    int type[2];           /* stencil type of even / odd fine w */
} srs_odd_iter;

/* Starts face f of level j; stencils != 0 fills pt[] and fast. */
void srs_odd_iter_init(srs_odd_iter *it, const srs_basemesh *m, unsigned j, uint32_t f,
                       int stencils);

/* Writes up to cap next records; returns how many (0 at the end). */
size_t srs_odd_iter_next(srs_odd_iter *it, srs_odd_rec *out, size_t cap);

#endif
