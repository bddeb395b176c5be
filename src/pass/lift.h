/*
 * lift.h -- one level j -> j-1 of the lifted Butterfly wavelet transform
 * (DESIGN §3.2-§3.5), forward and inverse, in the three-step form of §3.4:
 *
 *   forward:  d   = O - P_an(E)                     (predict, vector)
 *             M   = 2 (E + gamma U d)               (update + gain)
 *             c   = (t1.(d - D), t2.(d - D), n.d)   (frames of M, D = P_at(E') - P_an(E'))
 *   inverse:  E'  = M / 2;  d = c1 t1 + c2 t2 + c3 n + (t1.D) t1 + (t2.D) t2
 *             E   = E' - gamma U d;  O = d + P_an(E)
 *
 * with (U d)_k = (1/K_k) sum of d over the K_k odd neighbours of even vertex k
 * (the midpoints of the edges of M^{j-1} at k). With alpha_t == alpha_n the
 * correction D is identically zero and this is a plain lifted Butterfly; with
 * classical weights and gamma = 3/4 it is the classical scheme.
 *
 * Arrays: "flat level l" arrays hold 3 doubles per vertex of M^l indexed by the
 * flat ids of layout.h; coefficient arrays hold 3 doubles per odd vertex of
 * level j in FILE ORDER (layout.h, patchorder.h). Frames are those of frame.h
 * on the canonical parent edge (a0, a1, b0, b1) of butterfly.h, computed from
 * M^{j-1}, so a decoder holding M^{j-1} derives the same frames.
 *
 * Threads: every step splits the base faces into ctx->threads contiguous
 * ranges (parallel.h). Each vertex is computed by its owner face (butterfly.h's
 * ownership rule) from a fixed formula with a fixed summation order, so the
 * results are bitwise identical for any thread count. With more than one
 * thread the context's allocator must be thread-safe (malloc is).
 */
#ifndef SRS_LIFT_H
#define SRS_LIFT_H

#include "container/container.h"
#include "stencil/butterfly.h"
#include "pass/parallel.h"

enum { SRS_SCHEME_CLASSICAL = 1, SRS_SCHEME_OPTIMIZED = 2 };

/* The parameters of one level (the side information of a .srw level). */
typedef struct {
    int scheme;               /* SRS_SCHEME_*: how the weights were chosen */
    srs_bfly_weights alpha_n; /* prediction of d: optimizable stencils only */
    srs_bfly_weights alpha_t; /* tangential prediction (correction D) */
    double gamma;             /* update weight */
} srs_lift_params;

/* The classical scheme: alpha_n = alpha_t = (1/2, 1/8, -1/16), gamma = 3/4. */
srs_lift_params srs_lift_classical(void);

/* Level params array (container "level params"), version 1 of its layout:
 *   [0] scheme id, [1..3] alpha_n (a, b, c), [4..6] alpha_t (a, b, c), [7] gamma.
 * Readers ignore values past [7] (room for later side information). */
#define SRS_LIFT_NPARAMS 8
void srs_lift_params_pack(const srs_lift_params *p, double out[SRS_LIFT_NPARAMS]);
/* Decodes and validates (known scheme, finite values, classical scheme with
 * classical weights); SRS_E_FORMAT naming level `level` otherwise. */
int srs_lift_params_unpack(srs_ctx *ctx, unsigned level, const double *in, unsigned n,
                           srs_lift_params *p);

/* 1 if the tangential correction D is identically zero (alpha_t == alpha_n). */
int srs_lift_plain(const srs_lift_params *p);

/* Per-level counts. */
typedef struct {
    uint64_t odd;              /* odd vertices of level j (coefficients) */
    uint64_t frame_fallback[4];/* frames by srs_frame_compute code: [0] regular,
                                  [1] normal, [2] tangent, [3] both fallbacks */
} srs_lift_stats;

/*
 * The arrays of one level (see top). Sizes in vertices:
 *   fine   srs_level_vertex_count(m, j)      flat level j
 *   coarse srs_level_vertex_count(m, j - 1)  flat level j-1
 *   coef   srs_level_new_count(m, j)         file order of level j
 *   pt, pn                                   not used by this module (the
 *                                            correction D is evaluated per
 *                                            vertex); pt is optimize.h's
 *                                            scratch (level j-1), pn unused
 * The odd positions and the details pass through coef (file order) so that
 * one level needs no array besides these: working memory is what limits
 * the meshes a budget can hold.
 */
typedef struct {
    double *fine, *coarse, *coef, *pt, *pn;
    /* Inverse only, with coef NULL: c is read from level j of this file as
     * the frames need it (a chunk per task, checked finite) and d stays in
     * the odd ids of fine alone, so the level needs no coefficient array;
     * coef is then never written. */
    const srs_file *coef_in;
} srs_lift_bufs;

/* Forward level j >= 1. On entry coarse = E (the even vertices of M^j on
 * level j-1 ids) and coef = the odd vertices of M^j (positions, file order);
 * fine is scratch. On return coarse = M^{j-1}, coef = the coefficients c, and
 * fine holds d at the odd ids. st may be NULL. Errors: SRS_E_ARG (level,
 * missing buffer), SRS_E_NOMEM. */
int srs_lift_forward(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p,
                     const srs_lift_bufs *b, srs_lift_stats *st);

/* Inverse level j >= 1. On entry coarse = M^{j-1}, coef = c (or coef NULL
 * and c in coef_in). On return fine = M^j, coarse = E, coef = d (the
 * forward's d up to rounding; with coef_in nothing). */
int srs_lift_inverse(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p,
                     const srs_lift_bufs *b, srs_lift_stats *st);

/* Splits flat M^j (fine): coarse = its even vertices (level-j point
 * (f,2u,2v,2w) -> (f,u,v,w)), coef = its odd vertices in file order; either
 * output may be NULL. */
int srs_lift_split(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *fine,
                   double *coarse, double *coef);

/* ---- the steps, for drivers that fit parameters between them (§3.4) ----- */

/* fine = d: the odd ids get coef (odd positions, file order) - P_an(coarse),
 * the even ids coarse. */
int srs_lift_predict(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *an,
                     const double *coarse, const double *coef, double *fine);
/* Forward: coarse = 2 (coarse + gamma U d). Inverse (inverse != 0):
 * coarse = coarse / 2 - gamma U d. d = the odd ids of fine. */
int srs_lift_update(srs_ctx *ctx, const srs_basemesh *m, unsigned j, double gamma, int inverse,
                    const double *fine, double *coarse);
/* Frames and the correction D from coarse = M^{j-1}. Forward: coef = c from
 * d = the odd ids of fine. Inverse (inverse != 0): d from coef = c, written
 * to the odd ids of fine and to coef (coef NULL: c from b->coef_in, d to fine
 * only). */
int srs_lift_frames(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_lift_params *p,
                    int inverse, const srs_lift_bufs *b, srs_lift_stats *st);
/* fine = M^j: the evens copied from coarse = E, the odd ids P_an(E) + d with
 * d = coef (file order), or with coef NULL d = the odd ids of fine. */
int srs_lift_merge(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const srs_bfly_weights *an,
                   const double *coarse, const double *coef, double *fine);

/* The flat level-l ids owned by face f (butterfly.h's rule), as up to 7
 * ranges [lo[i], hi[i]) in a fixed order: its base vertices (k = 0..2), the
 * points of its canonical edges, its interior. Returns the range count.
 * Sums over the vertices of a level go face by face over these ranges, so
 * that per-face partials combine in face order for any thread or process
 * count. */
unsigned srs_face_owned(const srs_basemesh *m, unsigned l, uint32_t f, uint64_t lo[7],
                        uint64_t hi[7]);

/* What the fast interior records of a batch (srs_odd_iter_next) bring into
 * the resident set when their stencils are read (residency.h): rows in
 * step. The others read stencils across base edges, far apart: their
 * callers probe those points (srs_probe_ids, srs_bfly_ws_watch). */
uint64_t srs_odd_batch_bytes(const srs_odd_rec *r, size_t got);
/* srs_rss_probe of the level points ids[0..n) of array X in region rg
 * (NULL: nothing). */
void srs_probe_ids(const srs_rss_region *rg, const double *X, const uint64_t *ids, unsigned n);

#endif
