/* frame.c -- local frames of odd vertices from M^{j-1} (frame.h, DESIGN §3.3). */
#include "frame.h"

#include <math.h>

/* Relative size under which a normal or a projected edge counts as zero. */
#define FRAME_TOL 1e-12

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static double norm(const double a[3]) { return sqrt(dot(a, a)); }

static void sub(const double a[3], const double b[3], double o[3])
{
    for (int i = 0; i < 3; i++) o[i] = a[i] - b[i];
}

static void divide(double v[3], double s)
{
    for (int i = 0; i < 3; i++) v[i] /= s;
}

/* Unit coordinate axis least aligned with v (smallest |v_i|, lowest i on ties). */
static void least_axis(const double v[3], double ax[3])
{
    int k = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(v[i]) < fabs(v[k])) k = i;
    ax[0] = ax[1] = ax[2] = 0;
    ax[k] = 1;
}

/* v minus its component along unit u, twice: the second pass removes what
 * rounding left of the first, so that |u.v| ends at the 1e-17 level. */
static void orthogonalise(double v[3], const double u[3])
{
    for (int pass = 0; pass < 2; pass++) {
        double d = dot(v, u);
        for (int i = 0; i < 3; i++) v[i] -= d * u[i];
    }
}

/* n when the area-weighted sum vanished: the larger face's normal if it is
 * not degenerate itself, else a direction orthogonal to the edge, else z. */
static void normal_fallback(const double e[3], double elen, const double n0[3], double s0,
                            const double n1[3], double s1, double n[3])
{
    double l0 = norm(n0), l1 = norm(n1);
    const double *big = l1 > l0 ? n1 : n0;
    double lb = l1 > l0 ? l1 : l0, sb = l1 > l0 ? s1 : s0;
    if (lb > FRAME_TOL * sb) {
        for (int i = 0; i < 3; i++) n[i] = big[i] / lb;
        return;
    }
    if (elen > 0) {
        double ax[3];
        least_axis(e, ax);
        cross(e, ax, n);
        divide(n, norm(n));
        return;
    }
    n[0] = n[1] = 0;
    n[2] = 1;
}

int srs_frame_compute(const double a0[3], const double a1[3], const double b0[3],
                      const double *b1, srs_frame *fr)
{
    int code = SRS_FRAME_REGULAR;
    double e[3], x0[3], x1[3] = {0, 0, 0}, n0[3], n1[3] = {0, 0, 0}, n[3];
    sub(a1, a0, e);
    sub(b0, a0, x0);
    if (b1) sub(b1, a1, x1);
    /* an exact power-of-two scaling to components in [-1, 1]: the frame is
     * scale-invariant, and squares can neither overflow nor underflow */
    double big = 0;
    for (int i = 0; i < 3; i++) big = fmax(big, fmax(fabs(e[i]), fmax(fabs(x0[i]), fabs(x1[i]))));
    if (!isfinite(big)) {  /* NaN or inf coordinates: a valid frame anyway */
        const srs_frame z = {{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}};
        *fr = z;
        return SRS_FRAME_NORMAL_FALLBACK | SRS_FRAME_TANGENT_FALLBACK;
    }
    if (big > 0) {
        int ex;
        frexp(big, &ex);
        /* multiplying by 2^-ex rounds exactly as ldexp does (both are
         * correctly rounded) and is much cheaper; ldexp only where 2^-ex
         * itself would not be representable */
        if (ex > -1000 && ex < 1000) {
            double s = ldexp(1.0, -ex);
            for (int i = 0; i < 3; i++) {
                e[i] *= s;
                x0[i] *= s;
                x1[i] *= s;
            }
        } else {
            for (int i = 0; i < 3; i++) {
                e[i] = ldexp(e[i], -ex);
                x0[i] = ldexp(x0[i], -ex);
                x1[i] = ldexp(x1[i], -ex);
            }
        }
    }
    cross(e, x0, n0);
    double elen = norm(e), s0 = elen * norm(x0), s1 = 0;
    if (b1) {
        double f[3] = {-e[0], -e[1], -e[2]};
        cross(f, x1, n1);
        s1 = elen * norm(x1);
    }
    for (int i = 0; i < 3; i++) n[i] = n0[i] + n1[i];
    /* |n0| <= s0 and |n1| <= s1: relative to the largest area they could have */
    double ln = norm(n);
    if (ln > FRAME_TOL * (s0 + s1) && ln > 0) {
        divide(n, ln);
    } else {
        normal_fallback(e, elen, n0, s0, n1, s1, n);
        code |= SRS_FRAME_NORMAL_FALLBACK;
    }
    double t[3] = {e[0], e[1], e[2]};
    orthogonalise(t, n);
    double lt = norm(t);
    if (!(lt > FRAME_TOL * elen) || elen == 0) {
        double ax[3];
        least_axis(n, ax);
        cross(n, ax, t);
        orthogonalise(t, n);
        lt = norm(t);
        code |= SRS_FRAME_TANGENT_FALLBACK;
    }
    divide(t, lt);
    for (int i = 0; i < 3; i++) {
        fr->n[i] = n[i];
        fr->t1[i] = t[i];
    }
    cross(fr->n, fr->t1, fr->t2);
    divide(fr->t2, norm(fr->t2));
    return code;
}
