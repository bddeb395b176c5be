/*
 * genbase.h -- the built-in base meshes of the generator (gen.h) and the
 * smooth surface each one is mapped onto. Internal to gen.
 */
#ifndef SRS_GENBASE_H
#define SRS_GENBASE_H

#include "core/core.h"

enum {
    SRS_SURF_FLAT = 0,   /* piecewise flat: the interpolated point itself */
    SRS_SURF_SPHERE = 1, /* the unit sphere: interpolated point normalised */
    SRS_SURF_TORUS = 2,  /* torus R = 1, r = 0.4 over interpolated angles */
    SRS_SURF_HEIGHT = 3  /* z = h(x, y) over the interpolated (x, y) */
};

#define SRS_TORUS_R 1.0
#define SRS_TORUS_r 0.4

typedef struct {
    int surface;
    uint32_t nv, nf;
    double *pos;   /* nv*3 table positions (before mapping) */
    uint32_t *tri; /* nf*3 counter-clockwise faces */
    double *param; /* torus only: nf*6 (theta, phi) of each face corner, in
                      radians, unwrapped within the face; NULL otherwise */
} srs_genbase;

/* Fills *out with the built-in base `name` (see srs_gen_params.base).
 * SRS_E_ARG names an unknown base or a bad bipyramid parameter. */
int srs_genbase_builtin(srs_ctx *ctx, const char *name, srs_genbase *out);
void srs_genbase_free(srs_ctx *ctx, srs_genbase *b);

/* The accepted names, space separated. */
#define SRS_GENBASE_NAMES "tetrahedron octahedron icosahedron torus disk bipyramid:K"

#endif
