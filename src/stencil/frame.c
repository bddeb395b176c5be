/* frame.c -- local frames of odd vertices from M^{j-1} (frame.h, DESIGN §3.3). */
#include "stencil/frame.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
int srs_frame_compute_reference(const double a0[3], const double a1[3], const double b0[3],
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
        return srs_frame_compute_reference(a0, a1, b0, b1, fr);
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

/* ---- batches: two frames per pass ----------------------------------------- */

#if defined(__SSE2__)
typedef __m128d v2;

static inline v2 v2_cross_x(v2 ay, v2 az, v2 by, v2 bz)
{
    return _mm_sub_pd(_mm_mul_pd(ay, bz), _mm_mul_pd(az, by));
}

static inline v2 v2_dot(v2 ax, v2 ay, v2 az, v2 bx, v2 by, v2 bz)
{
    return _mm_add_pd(_mm_add_pd(_mm_mul_pd(ax, bx), _mm_mul_pd(ay, by)), _mm_mul_pd(az, bz));
}

static inline v2 v2_load(const double *x, const double *y, int c)
{
    return _mm_set_pd(y[c], x[c]); /* lane 0: x, lane 1: y */
}

/* 2^-xp for a lane's big, or 0 where srs_frame_compute's fast path does
 * not apply (then the pair goes through it one by one). */
static double fast_scale(double big)
{
    uint64_t bits;
    memcpy(&bits, &big, sizeof bits);
    int xp = (int)(bits >> 52) - 1022;
    if (!(big >= DBL_MIN) || xp <= -1000 || xp >= 1000) return 0;
    uint64_t sbits = (uint64_t)(1023 - xp) << 52;
    double s;
    memcpy(&s, &sbits, sizeof s);
    return s;
}

/*
 * The fast path of srs_frame_compute for two interior-edge frames at once,
 * lane by lane the same IEEE operations in the same order (so bitwise the
 * same frames); two independent dependency chains of square roots and
 * divisions overlap. Returns 0 when either frame needs anything but the
 * fast path.
 */
static int frame_pair(const double *const a0[2], const double *const a1[2],
                      const double *const b0[2], const double *const b1[2], srs_frame fr[2])
{
    const v2 sign = _mm_set1_pd(-0.0);
    v2 e[3], p[3], q[3];
    for (int c = 0; c < 3; c++) {
        e[c] = _mm_sub_pd(v2_load(a1[0], a1[1], c), v2_load(a0[0], a0[1], c));
        p[c] = _mm_sub_pd(v2_load(b0[0], b0[1], c), v2_load(a0[0], a0[1], c));
        q[c] = _mm_sub_pd(v2_load(b1[0], b1[1], c), v2_load(a1[0], a1[1], c));
    }
    v2 fin = _mm_setzero_pd(), big = _mm_setzero_pd();
    for (int c = 0; c < 3; c++) {
        v2 ae = _mm_andnot_pd(sign, e[c]), ap = _mm_andnot_pd(sign, p[c]),
           aq = _mm_andnot_pd(sign, q[c]);
        fin = _mm_add_pd(fin, _mm_add_pd(_mm_add_pd(ae, ap), aq));
        big = _mm_max_pd(big, _mm_max_pd(ae, _mm_max_pd(ap, aq)));
    }
    double fb[2], bb[2];
    _mm_storeu_pd(fb, _mm_sub_pd(fin, fin));
    _mm_storeu_pd(bb, big);
    if (fb[0] != 0 || fb[1] != 0) return 0;
    double s0 = fast_scale(bb[0]), s1 = fast_scale(bb[1]);
    if (s0 == 0 || s1 == 0) return 0;
    v2 s = _mm_set_pd(s1, s0);
    for (int c = 0; c < 3; c++) {
        e[c] = _mm_mul_pd(e[c], s);
        p[c] = _mm_mul_pd(p[c], s);
        q[c] = _mm_mul_pd(q[c], s);
    }
    v2 f[3] = {_mm_xor_pd(e[0], sign), _mm_xor_pd(e[1], sign), _mm_xor_pd(e[2], sign)};
    v2 n[3];
    n[0] = _mm_add_pd(v2_cross_x(e[1], e[2], p[1], p[2]), v2_cross_x(f[1], f[2], q[1], q[2]));
    n[1] = _mm_add_pd(v2_cross_x(e[2], e[0], p[2], p[0]), v2_cross_x(f[2], f[0], q[2], q[0]));
    n[2] = _mm_add_pd(v2_cross_x(e[0], e[1], p[0], p[1]), v2_cross_x(f[0], f[1], q[0], q[1]));
    v2 e2 = v2_dot(e[0], e[1], e[2], e[0], e[1], e[2]);
    v2 q01 = _mm_add_pd(v2_dot(p[0], p[1], p[2], p[0], p[1], p[2]),
                        v2_dot(q[0], q[1], q[2], q[0], q[1], q[2]));
    v2 ln2 = v2_dot(n[0], n[1], n[2], n[0], n[1], n[2]);
    const v2 vmin = _mm_set1_pd(FAST_MIN);
    v2 ok = _mm_and_pd(_mm_and_pd(_mm_cmpge_pd(e2, vmin), _mm_cmpge_pd(q01, vmin)),
                       _mm_cmpgt_pd(ln2, _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(FAST_NORMAL), e2), q01)));
    if (_mm_movemask_pd(ok) != 3) return 0;
    v2 ln = _mm_sqrt_pd(ln2);
    for (int c = 0; c < 3; c++) n[c] = _mm_div_pd(n[c], ln);
    v2 t[3] = {e[0], e[1], e[2]};
    for (int pass = 0; pass < 2; pass++) {
        v2 d = v2_dot(t[0], t[1], t[2], n[0], n[1], n[2]);
        for (int c = 0; c < 3; c++) t[c] = _mm_sub_pd(t[c], _mm_mul_pd(d, n[c]));
    }
    v2 lt2 = v2_dot(t[0], t[1], t[2], t[0], t[1], t[2]);
    ok = _mm_and_pd(_mm_cmpge_pd(e2, vmin),
                    _mm_cmpgt_pd(lt2, _mm_mul_pd(_mm_set1_pd(FAST_TANGENT), e2)));
    if (_mm_movemask_pd(ok) != 3) return 0;
    v2 lt = _mm_sqrt_pd(lt2);
    for (int c = 0; c < 3; c++) t[c] = _mm_div_pd(t[c], lt);
    v2 u[3];
    u[0] = v2_cross_x(n[1], n[2], t[1], t[2]);
    u[1] = v2_cross_x(n[2], n[0], t[2], t[0]);
    u[2] = v2_cross_x(n[0], n[1], t[0], t[1]);
    v2 lu = _mm_sqrt_pd(v2_dot(u[0], u[1], u[2], u[0], u[1], u[2]));
    for (int c = 0; c < 3; c++) {
        double x[2];
        _mm_storeu_pd(x, n[c]);
        fr[0].n[c] = x[0], fr[1].n[c] = x[1];
        _mm_storeu_pd(x, t[c]);
        fr[0].t1[c] = x[0], fr[1].t1[c] = x[1];
        _mm_storeu_pd(x, _mm_div_pd(u[c], lu));
        fr[0].t2[c] = x[0], fr[1].t2[c] = x[1];
    }
    return 1;
}
#endif

/* ---- batches: four frames per pass (AVX2, chosen at run time) ------------- */

#if defined(__x86_64__) && defined(__GNUC__)
#define SRS_FRAME_HAVE_AVX2 1
#include <immintrin.h>

#define V4 __attribute__((target("avx2"))) static inline
typedef __m256d v4;

V4 v4 v4_cross_x(v4 ay, v4 az, v4 by, v4 bz)
{
    return _mm256_sub_pd(_mm256_mul_pd(ay, bz), _mm256_mul_pd(az, by));
}

V4 v4 v4_dot(v4 ax, v4 ay, v4 az, v4 bx, v4 by, v4 bz)
{
    return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(ax, bx), _mm256_mul_pd(ay, by)),
                         _mm256_mul_pd(az, bz));
}

V4 v4 v4_load(const double *const x[4], int c)
{
    return _mm256_set_pd(x[3][c], x[2][c], x[1][c], x[0][c]); /* lane k: x[k] */
}

/*
 * frame_pair on four frames: lane by lane the same IEEE operations in the
 * same order as srs_frame_compute's fast path (no fused multiply-add: the
 * target adds AVX2 only, and the build contracts nothing), so bitwise the
 * same frames. Returns 0 when any frame needs anything but the fast path.
 */
__attribute__((target("avx2"))) static int frame_quad(const double *const a0[4],
                                                      const double *const a1[4],
                                                      const double *const b0[4],
                                                      const double *const b1[4], srs_frame fr[4])
{
    const v4 sign = _mm256_set1_pd(-0.0);
    v4 e[3], p[3], q[3];
    for (int c = 0; c < 3; c++) {
        v4 x0 = v4_load(a0, c), x1 = v4_load(a1, c);
        e[c] = _mm256_sub_pd(x1, x0);
        p[c] = _mm256_sub_pd(v4_load(b0, c), x0);
        q[c] = _mm256_sub_pd(v4_load(b1, c), x1);
    }
    v4 fin = _mm256_setzero_pd(), big = _mm256_setzero_pd();
    for (int c = 0; c < 3; c++) {
        v4 ae = _mm256_andnot_pd(sign, e[c]), ap = _mm256_andnot_pd(sign, p[c]),
           aq = _mm256_andnot_pd(sign, q[c]);
        fin = _mm256_add_pd(fin, _mm256_add_pd(_mm256_add_pd(ae, ap), aq));
        big = _mm256_max_pd(big, _mm256_max_pd(ae, _mm256_max_pd(ap, aq)));
    }
    double fb[4], bb[4], sc[4];
    _mm256_storeu_pd(fb, _mm256_sub_pd(fin, fin));
    _mm256_storeu_pd(bb, big);
    for (int k = 0; k < 4; k++) {
        if (fb[k] != 0) return 0;
        if ((sc[k] = fast_scale(bb[k])) == 0) return 0;
    }
    v4 s = _mm256_loadu_pd(sc);
    for (int c = 0; c < 3; c++) {
        e[c] = _mm256_mul_pd(e[c], s);
        p[c] = _mm256_mul_pd(p[c], s);
        q[c] = _mm256_mul_pd(q[c], s);
    }
    v4 f[3] = {_mm256_xor_pd(e[0], sign), _mm256_xor_pd(e[1], sign), _mm256_xor_pd(e[2], sign)};
    v4 n[3];
    n[0] = _mm256_add_pd(v4_cross_x(e[1], e[2], p[1], p[2]), v4_cross_x(f[1], f[2], q[1], q[2]));
    n[1] = _mm256_add_pd(v4_cross_x(e[2], e[0], p[2], p[0]), v4_cross_x(f[2], f[0], q[2], q[0]));
    n[2] = _mm256_add_pd(v4_cross_x(e[0], e[1], p[0], p[1]), v4_cross_x(f[0], f[1], q[0], q[1]));
    v4 e2 = v4_dot(e[0], e[1], e[2], e[0], e[1], e[2]);
    v4 q01 = _mm256_add_pd(v4_dot(p[0], p[1], p[2], p[0], p[1], p[2]),
                           v4_dot(q[0], q[1], q[2], q[0], q[1], q[2]));
    v4 ln2 = v4_dot(n[0], n[1], n[2], n[0], n[1], n[2]);
    const v4 vmin = _mm256_set1_pd(FAST_MIN);
    v4 ok = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(e2, vmin, _CMP_GE_OQ), _mm256_cmp_pd(q01, vmin, _CMP_GE_OQ)),
        _mm256_cmp_pd(ln2, _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(FAST_NORMAL), e2), q01),
                      _CMP_GT_OQ));
    if (_mm256_movemask_pd(ok) != 15) return 0;
    v4 ln = _mm256_sqrt_pd(ln2);
    for (int c = 0; c < 3; c++) n[c] = _mm256_div_pd(n[c], ln);
    v4 t[3] = {e[0], e[1], e[2]};
    for (int pass = 0; pass < 2; pass++) {
        v4 d = v4_dot(t[0], t[1], t[2], n[0], n[1], n[2]);
        for (int c = 0; c < 3; c++) t[c] = _mm256_sub_pd(t[c], _mm256_mul_pd(d, n[c]));
    }
    v4 lt2 = v4_dot(t[0], t[1], t[2], t[0], t[1], t[2]);
    ok = _mm256_and_pd(_mm256_cmp_pd(e2, vmin, _CMP_GE_OQ),
                       _mm256_cmp_pd(lt2, _mm256_mul_pd(_mm256_set1_pd(FAST_TANGENT), e2), _CMP_GT_OQ));
    if (_mm256_movemask_pd(ok) != 15) return 0;
    v4 lt = _mm256_sqrt_pd(lt2);
    for (int c = 0; c < 3; c++) t[c] = _mm256_div_pd(t[c], lt);
    v4 u[3];
    u[0] = v4_cross_x(n[1], n[2], t[1], t[2]);
    u[1] = v4_cross_x(n[2], n[0], t[2], t[0]);
    u[2] = v4_cross_x(n[0], n[1], t[0], t[1]);
    v4 lu = _mm256_sqrt_pd(v4_dot(u[0], u[1], u[2], u[0], u[1], u[2]));
    for (int c = 0; c < 3; c++) {
        double x[4], y[4], z[4];
        _mm256_storeu_pd(x, n[c]);
        _mm256_storeu_pd(y, t[c]);
        _mm256_storeu_pd(z, _mm256_div_pd(u[c], lu));
        for (int k = 0; k < 4; k++) fr[k].n[c] = x[k], fr[k].t1[c] = y[k], fr[k].t2[c] = z[k];
    }
    return 1;
}
#endif

/* the points of frame i of a batch; b1 NULL without one */
static void batch_points(const double *P, const uint64_t (*q)[4], size_t i, const double **a0,
                         const double **a1, const double **b0, const double **b1)
{
    *a0 = P + 3 * q[i][0];
    *a1 = P + 3 * q[i][1];
    *b0 = P + 3 * q[i][2];
    *b1 = q[i][3] == UINT64_MAX ? NULL : P + 3 * q[i][3];
}

int srs_frame_batch_paths(void)
{
    int paths = 1 << SRS_FRAME_PATH_SCALAR;
#if defined(__SSE2__)
    paths |= 1 << SRS_FRAME_PATH_SSE2;
#endif
#ifdef SRS_FRAME_HAVE_AVX2
    if (__builtin_cpu_supports("avx2")) paths |= 1 << SRS_FRAME_PATH_AVX2;
#endif
    return paths;
}

void srs_frame_batch_on(int path, const double *P, const uint64_t (*q)[4], size_t n,
                        srs_frame *fr, int *code)
{
    size_t i = 0;
    int paths = srs_frame_batch_paths();
    while (path > SRS_FRAME_PATH_SCALAR && !(paths & (1 << path))) path--;
#ifdef SRS_FRAME_HAVE_AVX2
    for (; path == SRS_FRAME_PATH_AVX2 && i + 3 < n; i += 4) {
        const double *a0[4], *a1[4], *b0[4], *b1[4];
        int all_b1 = 1;
        for (int k = 0; k < 4; k++) {
            batch_points(P, q, i + k, &a0[k], &a1[k], &b0[k], &b1[k]);
            all_b1 &= b1[k] != NULL;
        }
        if (all_b1 && frame_quad(a0, a1, b0, b1, fr + i)) {
            for (int k = 0; k < 4; k++) code[i + k] = SRS_FRAME_REGULAR;
            continue;
        }
        for (int k = 0; k < 4; k++)
            code[i + k] = srs_frame_compute(a0[k], a1[k], b0[k], b1[k], fr + i + k);
    }
#endif
#if defined(__SSE2__)
    for (; path != SRS_FRAME_PATH_SCALAR && i + 1 < n; i += 2) {
        const double *a0[2], *a1[2], *b0[2], *b1[2];
        for (int k = 0; k < 2; k++) batch_points(P, q, i + k, &a0[k], &a1[k], &b0[k], &b1[k]);
        if (b1[0] && b1[1] && frame_pair(a0, a1, b0, b1, fr + i)) {
            code[i] = code[i + 1] = SRS_FRAME_REGULAR;
            continue;
        }
        for (int k = 0; k < 2; k++) code[i + k] = srs_frame_compute(a0[k], a1[k], b0[k], b1[k], fr + i + k);
    }
#endif
    for (; i < n; i++) {
        const double *a0, *a1, *b0, *b1;
        batch_points(P, q, i, &a0, &a1, &b0, &b1);
        code[i] = srs_frame_compute(a0, a1, b0, b1, fr + i);
    }
}

void srs_frame_batch(const double *P, const uint64_t (*q)[4], size_t n, srs_frame *fr, int *code)
{
    srs_frame_batch_on(SRS_FRAME_PATH_AVX2, P, q, n, fr, code);
}
