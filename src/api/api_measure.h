/*
 * api_measure.h -- what api_codec.c, api_distance.c and api_rd.c share:
 * internal reports copied into the public structs, the public encode
 * options turned into the codec's. Internal; used by src/api/ only.
 */
#ifndef SRS_API_MEASURE_H
#define SRS_API_MEASURE_H

#include "api/api_io.h"
#include "coder/codec.h"
#include "measure/surfdist.h"

void srs_api_encode_summary(const srs_encode_report *r, srs_encode_summary *s);
void srs_api_distance_result(const srs_surfdist_result *r, srs_distance_result *out);
/* The codec's options for opts (NULL = defaults): SRS_E_ARG for base_bits
 * beyond the bound or a negative or non-finite max_bpv. max_bpv itself is
 * left to the caller, which knows the vertex count. */
int srs_api_encode_opts(srs_ctx *ctx, const srs_encode_options *opts, srs_encode_opts *eo);
/* rc unchanged; a failure whose message does not name the input gets the
 * input's name in front. */
int srs_api_name_failure(srs_ctx *ctx, const srs_input *in, int rc);

#endif
