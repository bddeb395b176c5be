/* frame.c -- local frames of odd vertices from M^{j-1} (frame.h, DESIGN §3.3). */
#include "frame.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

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

/* The computation of frame.h verbatim: any input, including non-finite
 * coordinates and magnitudes near the ends of the exponent range. */
static int frame_general(const double a0[3], const double a1[3], const double b0[3],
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

/* Squared-length thresholds of the fast path below: 2.1e-24 bounds
 * (1e-12 (s0 + s1))^2 <= 2e-24 |e|^2 (|x0|^2 + |x1|^2) and 1.05e-24 bounds
 * (1e-12 |e|)^2, both with a margin far above the few roundings between the
 * squared and the exact tests; FAST_MIN keeps every square normal (no
 * underflow), where those rounding bounds hold. */
#define FAST_NORMAL 2.1e-24
#define FAST_TANGENT 1.05e-24
#define FAST_MIN 1e-100

/*
 * The same computation as frame_general, operation for operation wherever a
 * result is produced, so the frames are bitwise identical; it only skips
 * work whose outcome is already decided: frexp/ldexp become exponent
 * arithmetic on finite input of ordinary magnitude, and the three square
 * roots that only feed the fallback tests (|e|, |x0|, |x1|) are replaced by
 * conservative tests on squares, falling back to the exact tests when those
 * cannot decide.
 */
int srs_frame_compute(const double a0[3], const double a1[3], const double b0[3],
                      const double *b1, srs_frame *fr)
{
    /* scalars rather than arrays: every value stays in a register */
    double ex = a1[0] - a0[0], ey = a1[1] - a0[1], ez = a1[2] - a0[2];
    double px = b0[0] - a0[0], py = b0[1] - a0[1], pz = b0[2] - a0[2];
    double qx = 0, qy = 0, qz = 0;
    if (b1) qx = b1[0] - a1[0], qy = b1[1] - a1[1], qz = b1[2] - a1[2];
    double fin = ((fabs(ex) + fabs(px)) + fabs(qx)) + ((fabs(ey) + fabs(py)) + fabs(qy)) +
                 ((fabs(ez) + fabs(pz)) + fabs(qz));
    double big = fabs(ex);
    big = fabs(px) > big ? fabs(px) : big;
    big = fabs(qx) > big ? fabs(qx) : big;
    big = fabs(ey) > big ? fabs(ey) : big;
    big = fabs(py) > big ? fabs(py) : big;
    big = fabs(qy) > big ? fabs(qy) : big;
    big = fabs(ez) > big ? fabs(ez) : big;
    big = fabs(pz) > big ? fabs(pz) : big;
    big = fabs(qz) > big ? fabs(qz) : big;
    /* fin - fin is 0 exactly when every component is finite (and their sum
     * did not overflow); anything else takes the general path */
    uint64_t bits;
    memcpy(&bits, &big, sizeof bits);
    int xp = (int)(bits >> 52) - 1022; /* frexp's exponent for normal big */
    if (fin - fin != 0 || !(big >= DBL_MIN) || xp <= -1000 || xp >= 1000)
        return frame_general(a0, a1, b0, b1, fr);
    uint64_t sbits = (uint64_t)(1023 - xp) << 52;
    double s;
    memcpy(&s, &sbits, sizeof s); /* 2^-xp */
    ex *= s, ey *= s, ez *= s;
    px *= s, py *= s, pz *= s;
    qx *= s, qy *= s, qz *= s;
    /* n0 = e x x0, n1 = (-e) x x1 (0 without b1), n = n0 + n1 */
    double n0x = ey * pz - ez * py, n0y = ez * px - ex * pz, n0z = ex * py - ey * px;
    double n1x = 0, n1y = 0, n1z = 0;
    if (b1) {
        double fx = -ex, fy = -ey, fz = -ez;
        n1x = fy * qz - fz * qy, n1y = fz * qx - fx * qz, n1z = fx * qy - fy * qx;
    }
    double n[3] = {n0x + n1x, n0y + n1y, n0z + n1z};
    int code = SRS_FRAME_REGULAR;
    double e2 = ex * ex + ey * ey + ez * ez;
    double q01 = (px * px + py * py + pz * pz) + (qx * qx + qy * qy + qz * qz);
    double ln2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    double ln = sqrt(ln2);
    double elen = -1; /* |e|, computed only where an exact test needs it */
    if (e2 >= FAST_MIN && q01 >= FAST_MIN && ln2 > FAST_NORMAL * e2 * q01) {
        n[0] /= ln, n[1] /= ln, n[2] /= ln;
    } else {
        const double e[3] = {ex, ey, ez}, x0[3] = {px, py, pz}, x1[3] = {qx, qy, qz};
        const double n0[3] = {n0x, n0y, n0z}, n1[3] = {n1x, n1y, n1z};
        elen = sqrt(e2);
        double s0 = elen * norm(x0), s1 = b1 ? elen * norm(x1) : 0;
        if (ln > FRAME_TOL * (s0 + s1) && ln > 0) {
            divide(n, ln);
        } else {
            normal_fallback(e, elen, n0, s0, n1, s1, n);
            code |= SRS_FRAME_NORMAL_FALLBACK;
        }
    }
    /* t = e minus its component along n, twice (orthogonalise) */
    double nx = n[0], ny = n[1], nz = n[2];
    double tx = ex, ty = ey, tz = ez;
    for (int pass = 0; pass < 2; pass++) {
        double d = tx * nx + ty * ny + tz * nz;
        tx -= d * nx, ty -= d * ny, tz -= d * nz;
    }
    double lt2 = tx * tx + ty * ty + tz * tz, lt = sqrt(lt2);
    if (!(e2 >= FAST_MIN && lt2 > FAST_TANGENT * e2)) {
        if (elen < 0) elen = sqrt(e2);
        if (!(lt > FRAME_TOL * elen) || elen == 0) {
            double ax[3], t[3];
            least_axis(n, ax);
            cross(n, ax, t);
            orthogonalise(t, n);
            lt = norm(t);
            tx = t[0], ty = t[1], tz = t[2];
            code |= SRS_FRAME_TANGENT_FALLBACK;
        }
    }
    tx /= lt, ty /= lt, tz /= lt;
    double ux = ny * tz - nz * ty, uy = nz * tx - nx * tz, uz = nx * ty - ny * tx;
    double lu = sqrt(ux * ux + uy * uy + uz * uz);
    fr->n[0] = nx, fr->n[1] = ny, fr->n[2] = nz;
    fr->t1[0] = tx, fr->t1[1] = ty, fr->t1[2] = tz;
    fr->t2[0] = ux / lu, fr->t2[1] = uy / lu, fr->t2[2] = uz / lu;
    return code;
}
