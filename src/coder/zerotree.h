/*
 * zerotree.h -- the coefficient trees of DESIGN §5 and the SPIHT bit-plane
 * coder that runs on them (encoder and decoder share one implementation).
 * See docs/spec/CODER.md.
 *
 * Trees. A node is an odd vertex of a level j in 1..N (one coefficient
 * 3-vector). The odd vertex on parent edge e of M^{j-1} has as children the
 * level-(j+1) odd vertices on the two halves of e and on the edge parallel
 * to e in each face of e: 4 children, 3 on a boundary edge. The roots are
 * the level-1 odd vertices, one per base edge. Every level-(j+1) odd vertex
 * has exactly one parent.
 *
 * Tree order. Nodes are numbered level by level: level 1 in file order
 * (layout.h), then each level j+1 in the order of the parents' numbers, the
 * children of one parent in srs_zt_children order. So a node's children are
 * the contiguous range [first_child[i], first_child[i+1]).
 *
 * Coding. Each of the three components is a scalar in its own SPIHT
 * instance on the same tree (LIP / LIS / LSP per component); bit planes run
 * from planes-1 down to 0 on the integer magnitudes round(|c|/q). The
 * tangential components (0, 1) lag the normal one (2) by lag planes
 * (a stream parameter, by default SRS_ZT_TANGENT_LAG): step s codes plane s of the normal component
 * and plane s + lag of the tangential ones (the surface distance, the
 * measure of quality, hardly sees a tangential error), each step doing the
 * sorting passes, then the refinement passes of its components. Decisions
 * are coded with the adaptive binary coder of rangecoder.h under contexts
 * by kind, component, level and the significance of the parent and of the
 * node's other components.
 *
 * Reconstruction (units of q, the sign applied after): a coefficient found
 * significant at plane s whose bits are shown down to plane d is the middle
 * (lo + hi) / 2 of the integers it can still be, lo = (m >> d) << d,
 * hi = lo + 2^d - 1; insignificant ones are 0. Refinement bits become
 * visible in groups of SRS_ZT_APPLY_GROUP: after each group the encoder's
 * "apply" decision says whether showing the pending bits does not increase
 * the squared error of the coefficients (the encoder knows them).
 * Newly significant coefficients always lower the error. Hence the L2 error
 * of the decoded coefficients never increases with the number of decisions
 * decoded, except possibly at the forced showing of every bit after a
 * component's plane 0 (documented), and the full stream gives every
 * coefficient within q/2 of its value.
 */
#ifndef SRS_ZEROTREE_H
#define SRS_ZEROTREE_H

#include "mesh/layout.h"
#include "coder/rangecoder.h"

#define SRS_ZT_MAX_NODES 0x7FFFFFFFu /* list entries keep a flag in the top bit */
#define SRS_ZT_MAX_PLANES 62
/* Both are part of the stream format (CODER.md §4, §6). */
#define SRS_ZT_APPLY_GROUP 16 /* refinement bits per apply decision */
#define SRS_ZT_TANGENT_LAG 2  /* default planes the tangential components lag the normal one */
#define SRS_ZT_MAX_LAG 2
#define SRS_ZT_TRACE_EVERY 32 /* decisions between recorded truncation points */

/*
 * The children of odd grid point p of level j >= 1, given in the face whose
 * patch holds its record (as srs_patch_level_points enumerates it): writes
 * level-(j+1) grid points (in p's face, or in the opposite face for the apex
 * across a base edge) in the order: the two halves of the parent edge, then
 * the apex side(s). Returns 4, or 3 on a boundary edge.
 */
unsigned srs_zt_children(const srs_basemesh *m, unsigned j, srs_gp p, srs_gp out[4]);

typedef struct {
    unsigned levels;      /* N */
    uint32_t count;       /* nodes: odd vertices of levels 1..N */
    uint32_t roots;       /* nodes 0..roots-1 are the roots (one level) */
    uint32_t level_start[SRS_MAX_LEVELS + 2]; /* [j]: first node of level j, j = 1..N+1 */
    uint32_t *first_child; /* count + 1 entries */
    uint32_t *parent;      /* UINT32_MAX for roots */
    uint32_t *record;      /* index of the node's record in its level section (file order) */
    uint8_t *level;
} srs_zt_tree;

/* Builds the trees of a base mesh refined `levels` times (1..SRS_MAX_LEVELS). More than
 * SRS_ZT_MAX_NODES nodes is SRS_E_LIMIT. Memory: 13 bytes per node, plus 17
 * bytes per node of the largest level below N while building. On failure
 * *t is empty. */
int srs_zt_tree_build(srs_ctx *ctx, const srs_basemesh *m, unsigned levels, srs_zt_tree *t);
void srs_zt_tree_free(srs_ctx *ctx, srs_zt_tree *t);
/* The forest of the levels j0..jl under the level-j0 nodes [a, b) of t (a
 * block, CODER.md), numbered in t's order restricted to it; its roots have
 * no parent and its level-jl nodes no children. level_start is valid for
 * j0..jl+1. */
int srs_zt_subtree(srs_ctx *ctx, const srs_zt_tree *t, unsigned j0, uint32_t a, uint32_t b, unsigned jl,
                   srs_zt_tree *out);

/* Quantised magnitude round(|x|) (halves away from zero) of a coefficient
 * x given in units of q; |x| must be below 2^SRS_ZT_MAX_PLANES. */
static inline uint64_t srs_zt_symbol(double x)
{
    double a = x < 0 ? -x : x;
    return (uint64_t)(a + 0.5);
}

/* Number of bit planes for the largest magnitude (0 when all are zero). */
static inline unsigned srs_zt_planes_for(uint64_t max_symbol)
{
    return max_symbol ? 64u - (unsigned)__builtin_clzll(max_symbol) : 0u;
}

typedef struct {
    uint64_t decisions;   /* coded / decoded */
    unsigned planes_done; /* bit planes complete in all three components */
    int complete;         /* every decision of every plane was coded / decoded */
    uint64_t significant; /* significant components at the end */
} srs_zt_stats;

/* A truncation point of an encoded stream: after `decisions` decisions,
 * any prefix of at least `bytes` bytes of the final stream determines them
 * all, and the decoder's reconstruction then has the weighted squared error
 * `dist` (units of q^2; tangential components weighted 4^-lag). */
typedef struct {
    uint64_t decisions, bytes;
    double dist;
    unsigned planes_done;
} srs_zt_point;

typedef struct {
    srs_zt_point *a; /* srs_free on the coder's ctx */
    size_t len, cap;
} srs_zt_trace;

/*
 * Context priors (CODER.md §8.3). The coder's adaptive models, numbered 0..
 * SRS_ZT_MODELS-1 in the order of CODER.md §4, start at p = 1/2 with no
 * history, or, where has[i], at p = (256 v[i] + 128) / 2^16 as if
 * SRS_ZT_PRIOR_WEIGHT decisions had been seen: a block of a few thousand
 * coefficients then does not pay for learning every context afresh.
 */
#define SRS_ZT_MODELS 937
#define SRS_ZT_PRIOR_WEIGHT 32
typedef struct {
    uint8_t has[SRS_ZT_MODELS];
    uint8_t v[SRS_ZT_MODELS];
} srs_zt_prior;

/* The first SRS_ZT_RECORD decisions of every model (bit k of bits[i]: the
 * k-th decision of model i, at[i][k] the number of decisions coded before
 * it; n[i] of them), from which an encoder learns priors. */
#define SRS_ZT_RECORD 64
typedef struct {
    uint64_t bits[SRS_ZT_MODELS];
    uint8_t n[SRS_ZT_MODELS];
    uint32_t at[SRS_ZT_MODELS][SRS_ZT_RECORD]; /* at most UINT32_MAX */
} srs_zt_record;

/* As srs_zt_encode, the models started from prior (NULL: none); rec (or
 * NULL) gets the first decisions of every model. */
int srs_zt_encode_with(srs_ctx *ctx, const srs_zt_tree *t, const double *cq, unsigned planes, unsigned lag,
                       const srs_zt_prior *prior, srs_zt_record *rec, srs_rc_enc *rc, srs_zt_trace *trace,
                       srs_zt_stats *st);
/* As srs_zt_decode, the models started from prior (NULL: none). */
int srs_zt_decode_with(srs_ctx *ctx, const srs_zt_tree *t, unsigned planes, unsigned lag,
                       const srs_zt_prior *prior, srs_rc_dec *rc, double *out, srs_zt_stats *st);

/*
 * Encodes coefficients cq (3 per node, tree order, in units of q: c / q;
 * every |cq| < 2^planes - 0.5, i.e. srs_zt_symbol < 2^planes) with `planes`
 * bit planes. Stops early, leaving st->complete = 0, once the encoder has
 * stop_at final bytes (srs_rc_enc_init). lag: planes the tangential
 * components lag the normal one (0..SRS_ZT_MAX_LAG). trace (or NULL) gets a
 * point every SRS_ZT_TRACE_EVERY decisions, the first at 0 bytes, the last
 * after every decision: its bytes are a bound until the caller sets them to
 * the length srs_rc_enc_finish leaves. Errors: SRS_E_NOMEM (lists, trace),
 * SRS_E_ARG (planes > SRS_ZT_MAX_PLANES, lag > SRS_ZT_MAX_LAG).
 */
int srs_zt_encode(srs_ctx *ctx, const srs_zt_tree *t, const double *cq, unsigned planes, unsigned lag,
                  srs_rc_enc *rc, srs_zt_trace *trace, srs_zt_stats *st);

/*
 * Decodes what rc determines and writes the reconstruction (units of q,
 * signed) of every node into out (3 per node, tree order); nodes never found
 * significant get 0. A stream that ends early is not an error.
 */
int srs_zt_decode(srs_ctx *ctx, const srs_zt_tree *t, unsigned planes, unsigned lag, srs_rc_dec *rc,
                  double *out, srs_zt_stats *st);

#endif
