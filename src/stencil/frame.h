/*
 * frame.h -- the local frame (t1, t2, n) of an odd vertex (DESIGN.md §3.3),
 * computed from M^{j-1} only, so that a decoder holding M^{j-1} rebuilds it.
 *
 * Parent edge (a0, a1) of M^{j-1} with faces (a0, a1, b0) and (a1, a0, b1),
 * both counter-clockwise; b1 is absent on a boundary edge. The direction
 * a0 -> a1 is the caller's canonical one (the butterfly module's rule).
 *
 *   n  = normalised (a1-a0) x (b0-a0) + (a0-a1) x (b1-a1)   (area-weighted)
 *   t1 = normalised projection of a1 - a0 on the plane orthogonal to n
 *   t2 = n x t1
 *
 * Degenerate geometry still yields an orthonormal, right-handed frame
 * (t1 x t2 = n); the return value says which fallback fired, so that callers
 * can count them per level. The computation, exactly (a decoder must repeat
 * it bit for bit):
 *  - e = a1-a0, x0 = b0-a0, x1 = b1-a1 are scaled by 2^-p, the power of two
 *    that brings their largest |component| into [0.5, 1) (exact; the frame is
 *    scale-free, and squares neither overflow nor underflow);
 *    n0 = e x x0, n1 = (-e) x x1 (0 without b1); s0 = |e||x0|, s1 = |e||x1|
 *    bound |n0|, |n1|; tolerance tol = 1e-12.
 *  - normal: n = n0 + n1 normalised if |n| > tol (s0 + s1). Otherwise
 *    (NORMAL_FALLBACK: both faces of zero area, or folded onto each other):
 *    the larger of n0, n1 (n0 on a tie) if its length exceeds tol times its
 *    s; else e x u normalised, u the unit axis of the smallest |e_i| (lowest
 *    i on ties), if e != 0; else (0, 0, 1).
 *  - tangent: t = e minus its component along n, removed twice; t1 = t/|t|
 *    if |t| > tol |e| and e != 0. Otherwise (TANGENT_FALLBACK: zero-length
 *    edge): t = n x u, u the unit axis of the smallest |n_i|, orthogonalised
 *    likewise, normalised.
 *  - t2 = n x t1, normalised. Normalisations divide by the length.
 * Non-finite input gives n = z, t1 = y, t2 = -x and code 3 (the frame of
 * three coincident points). Since n0 and n1 are orthogonal to e, t1 is the edge direction a0 -> a1
 * whenever the normal comes from the faces; a zero-length edge gives code 3.
 */
#ifndef SRS_FRAME_H
#define SRS_FRAME_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    double t1[3], t2[3], n[3];
} srs_frame;

/* Return codes of srs_frame_compute: a bit mask. */
enum {
    SRS_FRAME_REGULAR = 0,
    SRS_FRAME_NORMAL_FALLBACK = 1,   /* the normal sum vanished (zero-area or folded faces) */
    SRS_FRAME_TANGENT_FALLBACK = 2,  /* the edge projected on the plane vanished (zero-length edge) */
    SRS_FRAME_CODES = 4              /* codes are 0 .. SRS_FRAME_CODES - 1 */
};

/* Frame of the odd vertex on edge (a0, a1); b1 NULL on a boundary edge.
 * Never fails; returns a combination of the fallback bits above (0..3). */
int srs_frame_compute(const double a0[3], const double a1[3], const double b0[3],
                      const double *b1, srs_frame *fr);

/* The same frame by the straightforward computation that srs_frame_compute's
 * fast path must match bit for bit (its path for unusual inputs; tests). */
int srs_frame_compute_reference(const double a0[3], const double a1[3], const double b0[3],
                                const double *b1, srs_frame *fr);

/* The frames of n odd vertices at once, frame i on the points P + 3 q[i][k]
 * (a0, a1, b0, b1; q[i][3] == UINT64_MAX: no b1), with fr[i] and code[i]
 * bitwise those of srs_frame_compute. Faster: four (AVX2) or two (SSE2)
 * frames share each pass, so their square roots and divisions overlap. */
void srs_frame_batch(const double *P, const uint64_t (*q)[4], size_t n, srs_frame *fr, int *code);

/* The code paths of srs_frame_batch, which takes the widest this CPU runs
 * (AVX2 is detected at run time, SSE2 is x86-64's baseline): four frames per
 * pass, two, or one. Each gives every frame bitwise as srs_frame_compute. */
enum { SRS_FRAME_PATH_SCALAR = 0, SRS_FRAME_PATH_SSE2 = 1, SRS_FRAME_PATH_AVX2 = 2 };
/* Bit p set: path p runs on this CPU (the scalar one always). */
int srs_frame_batch_paths(void);
/* srs_frame_batch on the given path or the widest available below it (tests
 * compare the paths on the same input). */
void srs_frame_batch_on(int path, const double *P, const uint64_t (*q)[4], size_t n,
                        srs_frame *fr, int *code);

/* Components of v in the frame: c = (t1.v, t2.v, n.v). */
static inline void srs_frame_to_local(const srs_frame *fr, const double v[3], double c[3])
{
    double x = v[0], y = v[1], z = v[2];
    c[0] = fr->t1[0] * x + fr->t1[1] * y + fr->t1[2] * z;
    c[1] = fr->t2[0] * x + fr->t2[1] * y + fr->t2[2] * z;
    c[2] = fr->n[0] * x + fr->n[1] * y + fr->n[2] * z;
}

/* The vector with components c in the frame: c0 t1 + c1 t2 + c2 n. */
static inline void srs_frame_from_local(const srs_frame *fr, const double c[3], double v[3])
{
    double a = c[0], b = c[1], d = c[2];
    for (int i = 0; i < 3; i++) v[i] = a * fr->t1[i] + b * fr->t2[i] + d * fr->n[i];
}

#endif
