/*
 * lad.h -- exact least-absolute-deviations regression with two features:
 *
 *     minimise F(beta) = sum_k | y_k - x1_k*beta_1 - x2_k*beta_2 |,  beta in R^2.
 *
 * Used by the optimized lifting scheme (DESIGN.md §3.4): with the constraint
 * 2a + 2b + 4c = 1 substituted, each prediction filter is such a fit; the
 * caller builds the rows, this module solves. The result is the true L1
 * optimum (a vertex of the arrangement, certified by the subgradient
 * condition), not a fixed number of iterations. Algorithm, tolerances,
 * certificate and memory: docs/spec/LAD.md.
 *
 * Rows live in the caller's three arrays (they may be mmapped spill files);
 * they are only read, sequentially except for a few thousand random probes
 * per line search. Scratch memory stays within about half the context's
 * mem_budget whatever n is (docs/spec/LAD.md, "Memory and passes"); given a store
 * pool, it is drawn from the pool (RAM within the pool's budget, else
 * temporary files), and passes over mapped rows drop the pages behind them.
 */
#ifndef SRS_LAD_H
#define SRS_LAD_H

#include "core/core.h"

typedef struct {
    /* What the caller uses: the optimum, or beta_default when the flat rule
     * fired (flat == 1). objective = F(beta). */
    double beta[2];
    double objective;
    double objective_at_default; /* F(beta_default) */
    /* The certified optimum vertex itself (equal to beta unless flat). */
    double beta_opt[2];
    double objective_opt;
    int iterations;      /* line searches over all n rows (start included) */
    int sub_iterations;  /* line searches on subsamples / reduced problems */
    int passes;          /* O(n) passes over all n rows */
    int certified;       /* 1: subgradient certificate holds to tolerance */
    int flat;            /* 1: F(default) <= F(opt) + tol, default returned */
    int unique;          /* 1: strict optimum (every edge derivative > 0) */
    int rank;            /* rank of X to tolerance: 0, 1 or 2 */
    size_t basis[2];     /* zero-residual rows of the vertex; SIZE_MAX if none */
    double w[2];         /* multipliers on the basis rows (NaN if degenerate) */
    size_t n_zero;       /* rows with zero residual (to tolerance) at beta_opt */
    double margin;       /* min edge derivative / sum_k |x_k|_1; > 0: unique */
} srs_lad2_result;

/*
 * Fits beta. x1, x2, y: n values each (n may be 0). beta_default: the
 * caller's default (classical weights), NULL for (0, 0); it is also the
 * starting point. Returns SRS_OK with *res filled, or
 *  SRS_E_ARG    a NULL array with n > 0, a non-finite value or one of
 *               magnitude > 1e150 (the message names the row);
 *  SRS_E_NOMEM  scratch allocation failed;
 *  SRS_E_LIMIT  the iteration cap was hit (never seen; *res holds the best
 *               vertex found, certified = 0).
 * Flat rule: if F(beta_default) <= F(opt) + max(1e-12 F(opt),
 * 32 eps sum_k (|y_k| + |x1_k b1| + |x2_k b2|)) with b = beta_default,
 * beta = beta_default. Rank 0 (every x_k = 0): beta = beta_default.
 * Rank 1: the optimum closest to beta_default along the one direction X sees.
 */
int srs_lad2_fit(srs_ctx *ctx, const double *x1, const double *x2, const double *y,
                 size_t n, const double beta_default[2], srs_lad2_result *res);

/* Same, with the flat rule's absolute tolerance given by the caller (for rows
 * whose own rounding noise is larger than 32 eps of their magnitude, e.g.
 * differences of large coordinates): F(default) <= F(opt) + max(1e-12 F(opt),
 * flat_abs_tol). flat_abs_tol < 0 selects the default rule above. */
int srs_lad2_fit_tol(srs_ctx *ctx, const double *x1, const double *x2, const double *y,
                     size_t n, const double beta_default[2], double flat_abs_tol,
                     srs_lad2_result *res);

/* Same, with the O(n) scratch drawn from `pool` (store.h), so that it shares
 * one budget with the caller's other working arrays; NULL: the heap. The
 * sizes, hence the results, do not depend on where the scratch lives. */
struct srs_store_pool;
int srs_lad2_fit_pool(srs_ctx *ctx, struct srs_store_pool *pool, const double *x1,
                      const double *x2, const double *y, size_t n, const double beta_default[2],
                      double flat_abs_tol, srs_lad2_result *res);

/* F(beta), summed in fixed-size blocks (deterministic, accurate). With a
 * ctx (may be NULL) the pass reports its reads to ctx's resident-set guard
 * and drops the spilled rows behind it (residency.h). */
double srs_lad2_objective(const srs_ctx *ctx, const double *x1, const double *x2, const double *y,
                          size_t n, const double beta[2]);

#endif
