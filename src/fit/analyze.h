/*
 * analyze.h -- `srstream analyze` (DESIGN §4): the classical and the
 * optimized forward transform of one mesh side by side, with per level and
 * per component (t1, t2, n) the zeroth-order entropy of the quantized
 * coefficients, their L1 norms, the fits of the optimized scheme and the
 * estimated totals. See docs/spec/ANALYZE.md.
 *
 * Both transforms run through transform.h's level hook (no .srw is kept), so
 * memory is the transform's (within the context's budget, spilling beyond)
 * plus the optimizer's rows. Results do not depend on ctx->threads.
 */
#ifndef SRS_ANALYZE_H
#define SRS_ANALYZE_H

#include "fit/optimize.h"

enum { SRS_AN_CLASSICAL = 0, SRS_AN_OPTIMIZED = 1 };

typedef struct {
    double step;          /* > 0: absolute quantization step q */
    unsigned bits;        /* step == 0: q = bbox diagonal of M^N / 2^bits (0: 12) */
} srs_analyze_opts;

/* q absent (bits 12), default transform options. */
void srs_analyze_defaults(srs_analyze_opts *o);

typedef struct {
    double entropy[3];    /* bits per coefficient, components t1, t2, n */
    double l1[3];         /* sum of |c| of the coded coefficients */
    uint64_t symbols[3];  /* distinct quantized values */
} srs_analyze_coefs;

typedef struct {
    uint64_t count;       /* odd vertices (coefficients per component) */
    uint64_t optimizable; /* rows of the normal fit */
    srs_analyze_coefs s[2];          /* [SRS_AN_CLASSICAL], [SRS_AN_OPTIMIZED] */
    srs_optimize_level_report opt;   /* fits, weights, gamma of the optimized run */
} srs_analyze_level;

typedef struct {
    unsigned levels;      /* N; level j is "res j" (1 = coarsest) */
    uint64_t vertices;    /* of M^N */
    uint32_t base_vertices, base_faces;
    double diag;          /* bounding-box diagonal of M^N */
    double step;          /* q used */
    unsigned bits;        /* B when q came from --bits, else 0 */
    srs_analyze_level level[SRS_MAX_LEVELS + 1]; /* [1..N] */
    double total_bits[2]; /* sum over levels and components of count x entropy */
    double bpv[2];        /* total_bits / vertices */
    double reduction;     /* (classical - optimized) / classical; 0 if classical is 0 */
    double base_bits;     /* base positions at 64 bits each (reported apart) */
    double side_bits;     /* optimized side information: 5 doubles per level */
    srs_transform_report xf[2];
} srs_analyze_report;

/*
 * Runs both transforms on geometry file `in`. SRS_E_KIND for a non-geometry
 * file, SRS_E_ARG for a bad step; transform and LAD errors pass through.
 */
int srs_analyze(srs_ctx *ctx, srs_file *in, const srs_analyze_opts *o, srs_analyze_report *rep);

#endif
