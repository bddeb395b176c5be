/* choose.c -- the encoder's choices by the coded result (choose.h): every
 * candidate stream is built in memory, decoded and measured; only the best
 * is kept. */
#include "measure/choose.h"
#include "convert/export.h"
#include "pass/lift.h"

#include <math.h>
#include <string.h>
#include <unistd.h>

int srs_decode_flatmesh(srs_ctx *ctx, const uint8_t *stream, uint64_t bytes, unsigned level,
                        srs_flatmesh *out, srs_decode_report *rep)
{
    int fd = srs_temp_fd(ctx);
    if (fd < 0) return srs_ctx_error(ctx);
    srs_fd_sink fs = {ctx, fd, 0};
    srs_decode_opts dopt = {0};
    srs_file *f = NULL;
    int rc = srs_codec_decode_geometry(ctx, stream, (size_t)bytes, &dopt, level, 8, srs_sink_fd(&fs), rep);
    if (!rc) rc = srs_file_open_fd(ctx, fd, &f);
    if (!rc) rc = srs_file_flatmesh(ctx, f, level, out);
    srs_file_close(f);
    close(fd);
    return rc;
}

int srs_mem_write(void *opaque, const void *data, size_t len)
{
    srs_mem_sink *m = opaque;
    if (len > SIZE_MAX / 2 - m->len) return srs_fail(m->ctx, SRS_E_NOMEM, "a stream too large for memory");
    if (m->len + len > m->cap) {
        size_t cap = m->cap ? m->cap : 4096;
        while (cap < m->len + len) cap *= 2;
        uint8_t *q = srs_realloc(m->ctx, m->p, m->cap, cap);
        if (!q) return srs_fail(m->ctx, SRS_E_NOMEM, "out of memory for a stream of %zu bytes", m->len + len);
        m->p = q;
        m->cap = cap;
    }
    memcpy(m->p + m->len, data, len);
    m->len += len;
    return SRS_OK;
}

typedef struct {
    srs_ctx *ctx;
    const srs_flatmesh *orig;
    const srs_surfdist_opts *dist;
    unsigned levels;
    srs_meter *pm;
    uint32_t fitted; /* the levels fitted in the candidate being measured */
    /* the best so far */
    srs_mem_sink best;
    srs_encode_report best_rep;
    srs_choice choice;
    int have;
    /* the floor of the smallest base that did not fit */
    srs_encode_report floor;
    int have_floor;
} search;

enum { NO_FIT = 1 };
/* The grid search's most candidates: the q grid, every second grid below
 * it, two neighbours. */
enum { CANDIDATES_MAX = 1 + SRS_CODEC_BASE_BITS_MAX / 2 + 2 }; /* eval: the candidate's base does not fit the budget */

/* The levels 1..N as a mask (bit j: level j). */
static uint32_t all_levels(unsigned n) { return n ? (uint32_t)((1ull << (n + 1)) - 2) : 0; }

/* The candidate in *st becomes the best (st is emptied). */
static void keep(search *s, srs_mem_sink *st, const srs_encode_report *rep, int scheme, double rms)
{
    srs_free(s->ctx, s->best.p);
    s->best = *st;
    st->p = NULL;
    s->best_rep = *rep;
    s->choice.scheme = scheme;
    s->choice.fitted = s->fitted;
    s->choice.base_bits = rep->base_bits;
    s->choice.rms = rms;
    s->have = 1;
}

/* Encodes, decodes and measures one candidate; *rms its distance. */
static int eval(search *s, const srs_coefset *cs, int scheme, const srs_encode_opts *o, unsigned bits,
                double *rms, unsigned *used_bits)
{
    srs_ctx *ctx = s->ctx;
    srs_encode_opts eo = *o;
    eo.base_bits = bits;
    srs_mem_sink st = {ctx, NULL, 0, 0};
    srs_encode_report rep;
    memset(&rep, 0, sizeof rep);
    int rc = srs_codec_encode(ctx, cs, &eo, (srs_sink){srs_mem_write, &st}, &rep);
    srs_meter_add(s->pm, 1);
    *used_bits = rep.base_bits;
    if (rc == SRS_E_ARG && rep.min_bytes && eo.max_bytes < rep.min_bytes) {
        srs_free(ctx, st.p);
        if (!s->have_floor || rep.min_bytes < s->floor.min_bytes) s->floor = rep;
        s->have_floor = 1;
        srs_clear_error(ctx);
        return NO_FIT;
    }
    srs_flatmesh dec = {0, 0, NULL, NULL, 0};
    srs_decode_report drep;
    srs_surfdist_result d;
    if (!rc) rc = srs_decode_flatmesh(ctx, st.p, st.len, s->levels, &dec, &drep);
    if (!rc) rc = srs_mesh_distance(ctx, s->orig, &dec, s->dist, &d);
    srs_flatmesh_free(ctx, &dec);
    s->choice.candidates++;
    if (!rc) {
        *rms = d.rms;
        if (!s->have || d.rms < s->choice.rms) keep(s, &st, &rep, scheme, d.rms);
    }
    srs_free(ctx, st.p);
    return rc;
}

/* Without a budget: the full stream of the set, kept if shorter than the
 * best so far (its distortion is that of q whatever the scheme). */
static int shortest(search *s, const srs_coefset *cs, int scheme, const srs_encode_opts *o)
{
    srs_ctx *ctx = s->ctx;
    srs_mem_sink st = {ctx, NULL, 0, 0};
    srs_encode_report rep;
    int rc = srs_codec_encode(ctx, cs, o, (srs_sink){srs_mem_write, &st}, &rep);
    srs_meter_add(s->pm, 1);
    s->choice.candidates++;
    if (!rc && (!s->have || st.len < s->best.len)) keep(s, &st, &rep, scheme, NAN);
    srs_free(ctx, st.p);
    return rc;
}

/* The grid search of one scheme's coefficient set (choose.h). */
static int search_bits(search *s, const srs_coefset *cs, int scheme, const srs_encode_opts *o)
{
    if (o->base_bits != SRS_CODEC_BASE_AUTO) {
        double r;
        unsigned u;
        int rc = eval(s, cs, scheme, o, o->base_bits, &r, &u);
        return rc == NO_FIT ? SRS_OK : rc;
    }
    double val[SRS_CODEC_BASE_BITS_MAX + 1];
    for (unsigned b = 0; b <= SRS_CODEC_BASE_BITS_MAX; b++) val[b] = NAN; /* NaN: not tried or no fit */
    unsigned top;
    double r = NAN;
    int rc = eval(s, cs, scheme, o, SRS_CODEC_BASE_AUTO, &r, &top);
    if (rc > NO_FIT || rc < 0) return rc;
    if (top == 0 || top > SRS_CODEC_BASE_BITS_MAX) return SRS_OK; /* exact positions: nothing to search */
    if (!rc) val[top] = r;
    unsigned bestb = rc ? 0 : top, worse = 0;
    for (unsigned b = top; b > 2 && worse < 2;) {
        b -= 2;
        rc = eval(s, cs, scheme, o, b, &r, &(unsigned){0});
        if (rc == NO_FIT) continue;
        if (rc) return rc;
        val[b] = r;
        if (!bestb || r < val[bestb]) {
            bestb = b;
            worse = 0;
        } else {
            worse++;
        }
    }
    if (!bestb) { /* nothing fitted at the even steps: the smallest grid */
        rc = eval(s, cs, scheme, o, 1, &r, &(unsigned){0});
        return rc == NO_FIT ? SRS_OK : rc;
    }
    for (int d = -1; d <= 1; d += 2) {
        unsigned b = (unsigned)((int)bestb + d);
        if (b < 1 || b > top || !isnan(val[b])) continue;
        rc = eval(s, cs, scheme, o, b, &r, &(unsigned){0});
        if (rc == NO_FIT) continue;
        if (rc) return rc;
    }
    return SRS_OK;
}

/* auto's per-level kinds (choose.h): from the coarsest level up, each
 * level's kind flipped in the best stream so far, coded at its grid, kept
 * if nearer. At most N candidates, one forward transform and one encode,
 * decode and distance each; a flip back to a whole scheme is skipped (that
 * one was searched already). */
static int search_levels(search *s, srs_file *srm, const srs_encode_opts *o)
{
    uint32_t all = all_levels(s->levels), mask = s->choice.scheme == SRS_SCHEME_OPTIMIZED ? all : 0;
    for (unsigned j = 1; j <= s->levels && j < 32; j++) {
        uint32_t cand = mask ^ (uint32_t)1 << j;
        if (cand == 0 || cand == all) continue;
        srs_encode_opts eo = *o;
        srs_coefset cs;
        int rc = srs_codec_prepare_levels(s->ctx, srm, cand, &eo, &cs);
        if (rc) return rc;
        double before = s->choice.rms, r;
        s->fitted = cand;
        rc = eval(s, &cs, SRS_SCHEME_OPTIMIZED, &eo, s->choice.base_bits, &r, &(unsigned){0});
        srs_coefset_free(s->ctx, &cs);
        if (rc == NO_FIT) continue;
        if (rc) return rc;
        if (s->choice.rms < before) mask = cand;
    }
    return SRS_OK;
}

int srs_choose_encode(srs_ctx *ctx, srs_file *srm, const int *schemes, unsigned nschemes,
                      const srs_encode_opts *o, const srs_surfdist_opts *dist, srs_sink sink,
                      srs_encode_report *rep, srs_choice *choice)
{
    if (rep) memset(rep, 0, sizeof *rep);
    if (choice) memset(choice, 0, sizeof *choice);
    int rc = srs_file_require_kind(srm, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    if (nschemes < 1 || nschemes > 2) return srs_fail(ctx, SRS_E_ARG, "choose: %u schemes (1 or 2)", nschemes);
    srs_surfdist_opts dd;
    memset(&dd, 0, sizeof dd);
    search s;
    memset(&s, 0, sizeof s);
    s.ctx = ctx;
    s.dist = dist ? dist : &dd;
    s.levels = srs_file_desc(srm)->levels;
    srs_flatmesh orig = {0, 0, NULL, NULL, 0};
    if (o->max_bytes && (rc = srs_file_flatmesh(ctx, srm, s.levels, &orig))) return rc;
    s.orig = &orig;
    /* per-level kinds: with both schemes, a budget, and levels to mix */
    int levels = nschemes == 2 && o->max_bytes && s.levels >= 2;
    srs_meter pm; /* candidates: at most CANDIDATES_MAX a scheme (usually about 8), N per-level */
    srs_meter_begin(&pm, ctx, "choose candidates",
                    (uint64_t)nschemes * (o->max_bytes && o->base_bits == SRS_CODEC_BASE_AUTO ? CANDIDATES_MAX : 1) +
                        (levels ? s.levels : 0));
    s.pm = &pm;
    for (unsigned k = 0; k < nschemes && !rc; k++) {
        srs_encode_opts eo = *o;
        srs_coefset cs;
        if ((rc = srs_codec_prepare(ctx, srm, schemes[k], &eo, &cs))) break;
        s.fitted = schemes[k] == SRS_SCHEME_OPTIMIZED ? all_levels(s.levels) : 0;
        rc = o->max_bytes ? search_bits(&s, &cs, schemes[k], &eo) : shortest(&s, &cs, schemes[k], &eo);
        srs_coefset_free(ctx, &cs);
    }
    if (!rc && levels && s.have) rc = search_levels(&s, srm, o);
    srs_flatmesh_free(ctx, &orig);
    if (!rc && !s.have) {
        if (rep && s.have_floor) *rep = s.floor;
        rc = srs_fail(ctx, SRS_E_ARG, "a budget of %llu bytes is below the header and base mesh (%llu bytes)",
                      (unsigned long long)o->max_bytes, (unsigned long long)s.floor.min_bytes);
    } else if (!rc) {
        rc = sink.write(sink.opaque, s.best.p, s.best.len);
        if (!rc && rep) *rep = s.best_rep;
        if (!rc && choice) *choice = s.choice;
    }
    if (!rc) srs_meter_end(&pm);
    srs_free(ctx, s.best.p);
    return rc;
}
