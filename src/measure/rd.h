/*
 * rd.h -- the rate-distortion sweep of `srstream rd` (DESIGN §5): for each
 * scheme, ONE embedded .srz stream of a geometry file is encoded
 * (codec.h), prefixes of it are decoded at a series of rates, and every
 * decoded M^N is measured against the original with srs_mesh_distance
 * (surfdist.h; the original is mesh A, so PSNR uses its bounding-box
 * diagonal). Internal; not installed. See docs/notes/RD.md.
 *
 * Rate: bits per vertex of M^N counting every byte of the prefix (header,
 * base mesh, side information, coefficients): a target of r bpv decodes
 * floor(r V / 8) bytes, or the whole stream when that is shorter.
 *
 * Memory: one stream in RAM, the original and one decoded flat mesh, plus
 * what the codec and the distance need (O(V)).
 */
#ifndef SRS_RD_H
#define SRS_RD_H

#include "coder/codec.h"
#include "measure/surfdist.h"

#define SRS_RD_MAX_RATES 256
#define SRS_RD_MAX_SCHEMES 3
/* A series of encode's auto choice (choose.h), one encode per rate rather
 * than prefixes of one stream: for each rate r, srs_choose_encode of both
 * schemes within floor(r V / 8) bytes (then kinds per level), as `encode
 * --rate r` does; above SRS_CHOOSE_VERTICES_MAX vertices one classical
 * encode within that budget, as encode's. */
#define SRS_RD_SCHEME_AUTO (-1)

typedef struct {
    const double *rates;  /* target bits per vertex, each positive and finite; NULL = the defaults */
    size_t nrates;
    int schemes[SRS_RD_MAX_SCHEMES]; /* SRS_SCHEME_* (lift.h) or SRS_RD_SCHEME_AUTO */
    unsigned nschemes;    /* 0 = classical and optimized */
    srs_encode_opts enc;  /* q / quant_bits of the stream; max_bytes is ignored */
    srs_surfdist_opts dist;
} srs_rd_opts;

/* Defaults: the rates below, both schemes, srs_encode_defaults, default
 * distance sampling. */
void srs_rd_defaults(srs_rd_opts *o);

/* The default rate series (bpv): 0.25 0.5 1 1.5 2 3 4 6 8; returns the count. */
size_t srs_rd_default_rates(const double **rates);

typedef struct {
    double target_bpv;
    uint64_t bytes;      /* prefix decoded */
    double bpv;          /* 8 * bytes / V: the rate actually spent */
    int full;            /* the prefix is the whole stream */
    int decoded;         /* 0: the prefix ends before the base mesh does (no mesh; dist is NaN) */
    unsigned planes_done;/* complete bit planes in the prefix */
    int scheme;          /* SRS_SCHEME_* of the stream (auto: the one kept) */
    uint32_t fitted;     /* auto: kinds per level as srs_choice.fitted; else 0 */
    srs_surfdist_result dist;
} srs_rd_point;

typedef struct {
    int scheme;              /* SRS_SCHEME_* or SRS_RD_SCHEME_AUTO */
    srs_encode_report enc;   /* the stream (untruncated); auto: that of the
                                highest rate's stream */
    srs_rd_point *points;    /* one per rate, in the order of opts->rates */
} srs_rd_series;

typedef struct {
    uint64_t vertices;       /* of M^N */
    uint64_t faces;
    unsigned levels;
    double diag;             /* bounding-box diagonal of the original */
    size_t nrates;
    unsigned nseries;
    srs_rd_series series[SRS_RD_MAX_SCHEMES];
} srs_rd_result;

/*
 * Runs the sweep on geometry file srm (SRS_E_KIND otherwise). o may be
 * NULL (defaults). Errors: SRS_E_ARG (no rate, more than SRS_RD_MAX_RATES,
 * a rate not positive and finite, an unknown or repeated scheme, more than
 * SRS_RD_MAX_SCHEMES), and whatever the codec or the distance report
 * (their message kept). On failure *res is empty.
 */
int srs_rd_sweep(srs_ctx *ctx, srs_file *srm, const srs_rd_opts *o, srs_rd_result *res);

/* Frees the points; NULL or empty: no-op. */
void srs_rd_result_free(srs_ctx *ctx, srs_rd_result *res);

/* "classical", "optimized", "auto", or "?" */
const char *srs_rd_scheme_name(int scheme);

#endif
