/* fuzz_off.c -- the OFF parser (srs_mesh_parse with the format forced). */
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    srs_ctx *ctx = fz_ctx(1000000);
    srs_flatmesh m;
    fz_parse_checked(ctx, data, size, SRS_FMT_OFF, &m);
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
    return 0;
}
