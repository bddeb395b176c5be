/*
 * choose.h -- encoder choices judged by the coded result (docs/spec/
 * BASECODE.md §4.1): for an encode with a budget, candidate streams are
 * encoded, decoded and measured against the original with
 * srs_mesh_distance, and the one of least surface distance is kept. What
 * is chosen: the grid of the base positions (when the caller leaves it to
 * the encoder) and the transform scheme among those given. Internal; not
 * installed.
 */
#ifndef SRS_CHOOSE_H
#define SRS_CHOOSE_H

#include "coder/codec.h"
#include "measure/surfdist.h"

/* M^level of the first `bytes` bytes of a .srz stream as a flat mesh in
 * canonical order (the order srs_file_flatmesh gives the original, so the
 * two have the same faces), through a temporary geometry file. */
int srs_decode_flatmesh(srs_ctx *ctx, const uint8_t *stream, uint64_t bytes, unsigned level,
                        srs_flatmesh *out, srs_decode_report *rep);

/* A stream built in memory: srs_mem_write appends to p (srs_free it),
 * growing it as needed; for srs_sink {srs_mem_write, &m}. */
typedef struct {
    srs_ctx *ctx;
    uint8_t *p;
    size_t len, cap;
} srs_mem_sink;
int srs_mem_write(void *opaque, const void *data, size_t len);

/* The most vertices (of M^N) for which the encoder judges by the coded
 * result. Every candidate is held in memory, decoded and measured, so the
 * search costs a few dozen encodes, decodes and distances; beyond this the
 * caller codes once (classical scheme, grid from q), which keeps encode
 * within its memory budget and at one encode's time. */
#define SRS_CHOOSE_VERTICES_MAX 262144u

typedef struct {
    int scheme;          /* of the stream kept */
    unsigned base_bits;  /* its base grid */
    double rms;          /* its symmetric RMS surface distance to the original
                            (NaN without a budget: not measured) */
    unsigned candidates; /* streams encoded and measured */
    uint32_t fitted;     /* levels with fitted weights (bit j: level j; 0 for
                            the classical scheme, bits 1..N for the optimized
                            one, others: per-level kinds) */
} srs_choice;

/*
 * Encodes geometry file srm (SRS_E_KIND otherwise) to sink. Without a
 * budget (o->max_bytes 0), the shortest full stream of schemes[0..nschemes)
 * (1 or 2 of SRS_SCHEME_*; ties: the first), its rms NaN. Within a budget:
 * for each scheme, and, when o->base_bits is SRS_CODEC_BASE_AUTO, for the
 * grids B searched below the one chosen from q, a stream is encoded,
 * decoded and measured (dist, default sampling when NULL); the stream of
 * least RMS is written (ties: the first, scheme order then higher B). The
 * grid search steps B down by 2 from the q grid while the distance falls
 * (or the base does not fit), stops two steps past the best, then tries
 * the best's neighbours. If no candidate fits the budget, SRS_E_ARG with
 * rep (when not NULL) as srs_codec_encode's floor report of the smallest
 * base tried. With two schemes, a budget and N >= 2 levels, kinds per
 * level follow (auto, docs/notes/RD.md §5d): from level 1 (coarsest) to N,
 * the best stream's kind at level j is flipped (classical <-> fitted), the
 * result coded at the best's grid and kept if nearer; at most N more
 * candidates, none that is a whole scheme again. rep: the stream written; choice may be NULL. Progress:
 * stage "choose candidates", plus each candidate's own stages.
 */
int srs_choose_encode(srs_ctx *ctx, srs_file *srm, const int *schemes, unsigned nschemes,
                      const srs_encode_opts *o, const srs_surfdist_opts *dist, srs_sink sink,
                      srs_encode_report *rep, srs_choice *choice);

#endif
