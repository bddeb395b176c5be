/*
 * optimize.h -- the optimized lifting scheme of DESIGN §3.4 for one level
 * j -> j-1: the per-level fits of the normal prediction filter alpha_n, the
 * mean-preserving update weight gamma (with its fallback rules) and the
 * tangential filter alpha_t, around the three lifting steps of lift.h.
 * See docs/spec/ANALYZE.md ("The optimized scheme").
 *
 * Per level (forward, fine to coarse):
 *  1. alpha_n: one row per optimizable odd vertex i, in file order, with the
 *     frame of the PRE-UPDATE evens E (frame.h on a0, a1, b0, b1 of E; the
 *     true frames need M^{j-1}, unknown before gamma):
 *        y = n.(O - (a0+a1)/2), x1 = n.X1, x2 = n.X2,
 *        X1 = b0+b1-(a0+a1), X2 = (c0+c1+c2+c3) - 2(a0+a1),
 *     exact LAD (lad.h) for (b_n, c_n), a_n = (1 - 2b_n - 4c_n)/2;
 *  2. d = O - P_an(E) (srs_lift_predict);
 *  3. gamma = N.D / D.D with the fallbacks (i)-(iv) of §3.4
 *     (srs_optimize_gamma), then update and gain (srs_lift_update);
 *  4. alpha_t: two rows per optimizable vertex (t1 and t2 of the frame of
 *     M^{j-1}, exactly lift.h's frames), y = t.d, x = (t.X1', t.X2') with X'
 *     on E' = M^{j-1}/2, unknowns (b_t - b_n, c_t - c_n); then the
 *     coefficients (srs_lift_frames).
 * A flat optimum (no detail) keeps the classical weights exactly.
 *
 * Determinism: rows are written to the slot of their vertex's file-order
 * index and compacted in order (in a distributed run rank 0 gathers them in
 * rank order, fits, and broadcasts the result); every global sum combines
 * per-face partials in face order. Results are bitwise identical for any
 * ctx->threads and any process count.
 */
#ifndef SRS_OPTIMIZE_H
#define SRS_OPTIMIZE_H

#include "fit/lad.h"
#include "pass/transform.h"

/* The fitted filter weights b, c (alpha_n and alpha_t) are multiples of
 * 2^-SRS_OPTIMIZE_GRID, so that the .srz stream transmits them as small
 * integers (docs/spec/CODER.md); the fits' objectives are evaluated there, and a
 * rounded fit that is not below the classical objective falls back to the
 * classical weights. A fitted gamma stays exact (it preserves the mean to
 * rounding; the stream carries it as a float64). 2^-12: on the two meshes
 * of ../shared/data the coded coefficients are the same size as at 2^-24
 * within 0.01 %, and the params cost 24 bytes instead of 58 (docs/spec/CODER.md). */
#define SRS_OPTIMIZE_GRID 12

/* Why gamma is what it is (DESIGN §3.4, "Mean-preserving gamma"). */
enum {
    SRS_GAMMA_FITTED = 0,   /* the raw ratio N.D / D.D was accepted */
    SRS_GAMMA_ZERO = 1,     /* (i) D.D = 0 or the ratio is not finite */
    SRS_GAMMA_ROUNDING = 2, /* (ii) |D| <= 1e-11 V^{j-1} h: D at rounding level */
    SRS_GAMMA_NOISE = 3,    /* (iii) |D| <= 3 sqrt(sum |u_k|^2): D is noise */
    SRS_GAMMA_RANGE = 4,    /* (iv) the ratio is outside [0, 1.5] */
    SRS_GAMMA_FIXED = 5     /* forced by the caller (srs_optimize_opts) */
};

/* Short name of a reason ("fitted", "zero", "rounding", "noise", "range",
 * "fixed"); "?" otherwise. */
const char *srs_gamma_reason_name(int reason);

/* The inputs and the verdict of the gamma rule of one level. */
typedef struct {
    double N[3], D[3]; /* §3.4: N = (V^{j-1}/V^j) sum_l v_l - sum_k v_k, D = sum_k u_k */
    double sum_u2;     /* sum_k |u_k|^2, u_k = (1/K_k) sum of d over k's odd neighbours */
    double v_coarse;   /* V^{j-1} */
    double h;          /* bounding-box diagonal of M^j */
    double raw;        /* N.D / D.D (NaN when D.D = 0) */
    double significance; /* |D| / sqrt(sum_u2); 0 when sum_u2 = 0 */
    int reason;        /* SRS_GAMMA_* */
    double gamma;      /* the gamma used */
} srs_gamma_info;

/* Applies the rule to g->N, D, sum_u2, v_coarse and h: fills raw,
 * significance, reason (the first of (i)..(iv) that holds, else FITTED) and
 * gamma (raw if FITTED, else 3/4). */
void srs_optimize_gamma(srs_gamma_info *g);

/* Forced values, for tests and ablations; the fits still run and are
 * reported. A zeroed struct forces nothing. */
typedef struct {
    int fix_alpha_n, fix_alpha_t, fix_gamma;
    srs_bfly_weights alpha_n, alpha_t;
    double gamma;
} srs_optimize_opts;

/* What one level did. */
typedef struct {
    uint64_t odd;          /* odd vertices of level j */
    uint64_t optimizable;  /* rows of the normal fit (the tangential has twice as many) */
    srs_lad2_result fit_n; /* over (b_n, c_n); objective_at_default: classical */
    srs_lad2_result fit_t; /* over (b_t - b_n, c_t - c_n); default: classical alpha_t */
    double tol_n, tol_t;   /* flat-rule absolute tolerances used */
    srs_bfly_weights alpha_n, alpha_t; /* used */
    srs_gamma_info gamma;
    double bbox_lo[3], bbox_hi[3]; /* of M^j */
} srs_optimize_level_report;

/*
 * One optimized forward level j >= 1 on the buffers of lift.h (pt required:
 * srs_level_vertex_count(m, j - 1) records of scratch; pn unused). On entry b->coarse = E, b->coef =
 * the odd positions (file order); on return as srs_lift_forward, with *p the
 * level's parameters (scheme SRS_SCHEME_OPTIMIZED). pool: for the row store
 * (NULL: a private pool with the context's budget). o, rep, st may be NULL.
 * Errors: SRS_E_ARG, SRS_E_NOMEM, SRS_E_IO (spill), SRS_E_LIMIT (LAD).
 */
int srs_optimize_level(srs_ctx *ctx, srs_store_pool *pool, const srs_basemesh *m, unsigned j,
                       const srs_lift_bufs *b, const srs_optimize_opts *o, srs_lift_params *p,
                       srs_optimize_level_report *rep, srs_lift_stats *st);

/* State of a whole optimized forward run through transform.h's level hook. */
typedef struct {
    srs_optimize_opts opts;
    srs_optimize_level_report level[SRS_MAX_LEVELS + 1]; /* [1..N] */
} srs_optimize_run;

/* srs_level_forward for srs_transform_opts.level_fn: opaque is an
 * srs_optimize_run (filled per level) or NULL (defaults, no report). */
/* Sets o's level hook for a scheme: SRS_SCHEME_CLASSICAL (none) or
 * SRS_SCHEME_OPTIMIZED (srs_optimize_forward_level, no run report); any
 * other value is SRS_E_ARG. The transform knows no scheme: this is the one
 * place that maps a scheme to its lifting. */
int srs_scheme_select(srs_ctx *ctx, int scheme, srs_transform_opts *o);

int srs_optimize_forward_level(void *opaque, srs_ctx *ctx, srs_store_pool *pool,
                               const srs_basemesh *m, unsigned j, const srs_lift_bufs *b,
                               srs_lift_params *p, srs_lift_stats *st);

/* Bounding box of M^j given as evens (flat level j-1) and odds (file order),
 * over the vertices of every process (a collective in a distributed run).
 * SRS_E_NOMEM. */
int srs_optimize_bbox(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const double *coarse,
                      const double *coef, double lo[3], double hi[3]);

#endif
