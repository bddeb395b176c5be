/*
 * testing.h -- switches for the library's own tests only: they force paths a
 * normal run takes only under rare conditions, so that tests can compare
 * them with the usual ones. Every switch is off in a new context; no user
 * of the library sets them, and no option struct carries them. Internal;
 * not installed.
 */
#ifndef SRS_TESTING_H
#define SRS_TESTING_H

#include "core/core.h"

/* Every working array of a transform (transform.h) in a temporary file, as
 * when the memory budget is exceeded. */
static inline void srs_testing_set_force_spill(srs_ctx *ctx, int on)
{
    ctx->testing.force_spill = on != 0;
}

/* No sampling thread in the resident-set guard (residency.h): the passes'
 * own checks alone must hold the bound. */
static inline void srs_testing_set_rss_checks_only(srs_ctx *ctx, int on)
{
    ctx->testing.rss_checks_only = on != 0;
}

#endif
