/* io_common.c -- what the mesh formats share: format dispatch and sniffing,
 * number scanning and printing, allocation of the parsed mesh, and the
 * buffered streaming writer. */
#include "io/meshio.h"

#include "core/residency.h"

#include <float.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- formats ------------------------------------------------------------ */

static const srs_mesh_codec *codec_of(srs_mesh_format fmt)
{
    switch (fmt) {
    case SRS_FMT_OBJ: return &srs_codec_obj;
    case SRS_FMT_PLY: return &srs_codec_ply;
    case SRS_FMT_OFF: return &srs_codec_off;
    default: return NULL;
    }
}

static int ascii_lower(int c) { return c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c; }

static int name_is(const char *s, const char *ext)
{
    for (; *s && *ext; s++, ext++)
        if (ascii_lower((unsigned char)*s) != *ext) return 0;
    return *s == '\0' && *ext == '\0';
}

srs_mesh_format srs_mesh_format_from_name(const char *path_or_ext)
{
    if (!path_or_ext) return SRS_FMT_AUTO;
    const char *dot = strrchr(path_or_ext, '.');
    const char *slash = strrchr(path_or_ext, '/');
    const char *ext = dot && (!slash || dot > slash) ? dot + 1 : path_or_ext;
    if (name_is(ext, "obj")) return SRS_FMT_OBJ;
    if (name_is(ext, "ply")) return SRS_FMT_PLY;
    if (name_is(ext, "off")) return SRS_FMT_OFF;
    return SRS_FMT_AUTO;
}

/* The first line that is neither blank nor a '#' comment, as [*s, *e). */
static int first_content_line(const char *p, const char *end, const char **s, const char **e)
{
    while (p < end) {
        const char *q = srs_skip_blank(p, end);
        const char *eol = srs_line_end(q, end);
        if (q < eol && *q != '#') {
            *s = q;
            *e = eol;
            return 1;
        }
        p = eol + (eol < end);
    }
    return 0;
}

static int is_obj_keyword(const char *k, size_t n)
{
    static const char *const kw[] = {"v", "vt", "vn", "vp", "f", "o", "g", "s", "l", "p",
                                     "usemtl", "mtllib", NULL};
    for (int i = 0; kw[i]; i++)
        if (strlen(kw[i]) == n && memcmp(kw[i], k, n) == 0) return 1;
    return 0;
}

static int looks_like_off_counts(const char *s, const char *e)
{
    int n = 0;
    while ((s = srs_skip_blank(s, e)) < e) {
        int64_t v;
        if (*s == '#') break;
        if (srs_scan_int(&s, e, &v) != SRS_NUM_OK || v < 0) return 0;
        if (s < e && !srs_is_blank(*s) && *s != '#') return 0;
        n++;
    }
    return n == 2 || n == 3;
}

srs_mesh_format srs_mesh_format_sniff(const void *data, size_t len)
{
    const char *p = data, *end = p + len;
    if (!data) return SRS_FMT_AUTO;
    p = srs_skip_bom(p, end);
    if (end - p >= 4 && memcmp(p, "ply", 3) == 0 && (p[3] == '\n' || p[3] == '\r'))
        return SRS_FMT_PLY;
    const char *s, *e;
    if (!first_content_line(p, end, &s, &e)) return SRS_FMT_AUTO;
    const char *k = s;
    while (k < e && !srs_is_blank(*k) && *k != '#') k++;
    size_t n = (size_t)(k - s);
    if (n >= 3 && memcmp(k - 3, "OFF", 3) == 0) return SRS_FMT_OFF;
    if (is_obj_keyword(s, n)) return SRS_FMT_OBJ;
    if (looks_like_off_counts(s, e)) return SRS_FMT_OFF;
    return SRS_FMT_AUTO;
}

static int parse_into(srs_ctx *ctx, const void *data, size_t len, srs_mesh_format fmt,
                      const srs_parse_dest *d)
{
    if (!data && len) return srs_fail(ctx, SRS_E_ARG, "mesh parse: NULL data");
    if (fmt == SRS_FMT_AUTO) fmt = srs_mesh_format_sniff(data, len);
    const srs_mesh_codec *c = codec_of(fmt);
    if (!c) {
        if (len == 0) return srs_fail(ctx, SRS_E_PARSE, "mesh input is empty");
        return srs_fail(ctx, SRS_E_PARSE,
                        "mesh format not recognised (expected OBJ, PLY or OFF)");
    }
    srs_meter pm;
    srs_meter_begin(&pm, ctx, "parse bytes", len);
    struct srs_progress_span outer = srs_progress_span(ctx, &pm, 0, len);
    int rc = c->parse(ctx, len ? data : "", len, d);
    srs_progress_span_end(ctx, outer);
    if (rc == SRS_OK) srs_meter_end(&pm);
    return rc;
}

int srs_mesh_parse(srs_ctx *ctx, const void *data, size_t len, srs_mesh_format fmt,
                   srs_flatmesh *out)
{
    memset(out, 0, sizeof *out);
    srs_parse_dest d = {.m = out, .pool = NULL, .pos = NULL, .tri = NULL};
    int rc = parse_into(ctx, data, len, fmt, &d);
    if (rc != SRS_OK) srs_flatmesh_free(ctx, out);
    return rc;
}

int srs_mesh_parse_pool(srs_ctx *ctx, const void *data, size_t len, srs_mesh_format fmt,
                        srs_store_pool *pool, srs_store *pos, srs_store *tri, srs_flatmesh *out)
{
    memset(out, 0, sizeof *out);
    srs_store_alloc(ctx, pool, 0, pos);
    srs_store_alloc(ctx, pool, 0, tri);
    srs_parse_dest d = {.m = out, .pool = pool, .pos = pos, .tri = tri};
    int rc = parse_into(ctx, data, len, fmt, &d);
    if (rc != SRS_OK) {
        srs_store_free(ctx, pos);
        srs_store_free(ctx, tri);
        memset(out, 0, sizeof *out);
    }
    return rc;
}

void srs_parse_at(srs_ctx *ctx, const char *p, const char *end)
{
    /* the span of srs_mesh_parse counts bytes up to its end */
    uint64_t left = (uint64_t)(end - p);
    srs_meter *m = ctx->span.m;
    if (m && left <= ctx->span.to) {
        uint64_t at = ctx->span.to - left, before = m->done;
        /* the input read and the arrays written since the last call, which
         * may all be mapped (a file input, spilled stores): at most three
         * bytes for every byte of input (binary PLY: 12 -> 24) */
        if (at > before) srs_rss_touch(ctx, 3 * (at - before));
        srs_meter_at(m, at);
    }
}

void srs_flatmesh_free(srs_ctx *ctx, srs_flatmesh *m)
{
    if (!m) return;
    srs_free(ctx, m->pos);
    srs_free(ctx, m->tri);
    memset(m, 0, sizeof *m);
}

int srs_flatmesh_alloc(srs_ctx *ctx, const char *fmt, uint64_t nv, uint64_t nf,
                       const srs_parse_dest *d)
{
    srs_flatmesh *out = d->m;
    uint64_t maxv = ctx->limits.max_vertices;
    if (nv > maxv)
        return srs_fail(ctx, SRS_E_LIMIT,
                        "%s: %llu vertices exceed the limit of %llu (max_vertices)", fmt,
                        (unsigned long long)nv, (unsigned long long)maxv);
    /* UINT32_MAX is SRS_NONE, so the largest index is UINT32_MAX - 1. */
    if (nv > UINT32_MAX)
        return srs_fail(ctx, SRS_E_LIMIT,
                        "%s: %llu vertices cannot be addressed by 32-bit indices", fmt,
                        (unsigned long long)nv);
    if (nv > SIZE_MAX / (3 * sizeof(double)) || nf > SIZE_MAX / (3 * sizeof(uint32_t)))
        return srs_fail(ctx, SRS_E_LIMIT, "%s: %llu vertices and %llu faces do not fit in memory",
                        fmt, (unsigned long long)nv, (unsigned long long)nf);
    if (d->pool) {
        int rc = srs_store_alloc_xyz(ctx, d->pool, nv, d->pos);
        if (!rc) rc = srs_store_alloc(ctx, d->pool, (size_t)nf * 3 * sizeof(uint32_t), d->tri);
        if (rc) {
            srs_store_free(ctx, d->pos);
            return rc;
        }
        out->pos = d->pos->data;
        out->tri = d->tri->data;
        out->nv = nv;
        out->nf = nf;
        return SRS_OK;
    }
    /* Every parser fills every entry: no need to zero. */
    out->pos = srs_malloc(ctx, (size_t)nv * 3 * sizeof(double));
    out->tri = srs_malloc(ctx, (size_t)nf * 3 * sizeof(uint32_t));
    if (!out->pos || !out->tri) {
        srs_flatmesh_free(ctx, out);
        return SRS_E_NOMEM;
    }
    out->nv = nv;
    out->nf = nf;
    return SRS_OK;
}

int srs_flatmesh_check_nonempty(srs_ctx *ctx, const char *fmt, const srs_flatmesh *m)
{
    if (m->nf == 0)
        return srs_fail(ctx, SRS_E_PARSE, "%s: no faces (%llu vertices); a mesh needs triangles",
                        fmt, (unsigned long long)m->nv);
    return SRS_OK;
}

/* ---- text scanning ------------------------------------------------------ */

const char *srs_line_end(const char *p, const char *end)
{
    const char *q = p < end ? memchr(p, '\n', (size_t)(end - p)) : NULL;
    return q ? q : end;
}

const char *srs_next_line(const char *p, const char *end)
{
    const char *q = srs_line_end(p, end);
    return q < end ? q + 1 : end;
}

const char *srs_skip_bom(const char *p, const char *end)
{
    if (end - p >= 3 && memcmp(p, "\xEF\xBB\xBF", 3) == 0) return p + 3;
    return p;
}

const char *srs_token_excerpt(char buf[32], const char *p, const char *end)
{
    int n = 0;
    while (p < end && n < 24 && *p != '\n' && !srs_is_blank(*p)) {
        unsigned char c = (unsigned char)*p++;
        buf[n++] = c >= 0x20 && c < 0x7f ? (char)c : '?';
    }
    if (n == 24 && p < end && *p != '\n' && !srs_is_blank(*p)) {
        buf[n++] = '.';
        buf[n++] = '.';
        buf[n++] = '.';
    }
    buf[n] = '\0';
    return buf;
}

const char *srs_num_problem(int status)
{
    switch (status) {
    case SRS_NUM_OK: return "no error";
    case SRS_NUM_NONFINITE: return "non-finite number";
    case SRS_NUM_RANGE: return "integer out of range";
    case SRS_NUM_LONG: return "number too long";
    case SRS_NUM_NOMEM: return "out of memory (C locale)";
    default: return "invalid number";
    }
}

int srs_scan_int(const char **pp, const char *end, int64_t *out)
{
    const char *p = *pp;
    int neg = 0;
    if (p < end && (*p == '+' || *p == '-')) neg = *p++ == '-';
    if (p >= end || (unsigned)(*p - '0') > 9) return SRS_NUM_BAD;
    uint64_t v = 0, lim = neg ? (uint64_t)INT64_MAX + 1 : (uint64_t)INT64_MAX;
    const char *q = p;
    /* 18 digits cannot overflow; only longer numbers need checking. */
    for (; p < end && p - q < 18 && (unsigned)(*p - '0') <= 9; p++) v = v * 10 + (unsigned)(*p - '0');
    int over = 0;
    for (; p < end && (unsigned)(*p - '0') <= 9; p++) {
        unsigned d = (unsigned)(*p - '0');
        if (v > (lim - d) / 10) over = 1;
        else v = v * 10 + d;
    }
    if (over) return SRS_NUM_RANGE;
    *out = neg ? (int64_t)(0 - v) : (int64_t)v;
    *pp = p;
    return SRS_NUM_OK;
}

/* Exactly representable powers of ten (10^22 < 2^53 * 2^22 is the last one
 * whose double is exact). */
static const double pow10_exact[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

#define TWO53 ((uint64_t)1 << 53)

/* Clinger's fast path: m and 10^|e| are exact doubles, so one correctly
 * rounded IEEE operation gives the correctly rounded result. Needs doubles
 * evaluated in double precision (FLT_EVAL_METHOD 0: SSE2, ARM, ...). */
static int fast_path(uint64_t m, int e, double *out)
{
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
    if (m > TWO53) return 0;
    if (e >= 0 && e <= 22) {
        *out = (double)m * pow10_exact[e];
        return 1;
    }
    if (e < 0 && e >= -22) {
        *out = (double)m / pow10_exact[-e];
        return 1;
    }
    /* m * 10^(e-22) may still be an exact integer below 2^53. */
    if (e > 22 && e <= 22 + 15) {
        for (int k = e - 22; k > 0; k--) {
            if (m > TWO53 / 10) return 0;
            m *= 10;
        }
        *out = (double)m * 1e22;
        return 1;
    }
#else
    (void)m, (void)e, (void)out;
#endif
    return 0;
}

#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
/* a*b = *hi + *lo exactly (Dekker; no overflow at the magnitudes used here). */
static void two_prod(double a, double b, double *hi, double *lo)
{
    const double split = 134217729.0; /* 2^27 + 1 */
    double ta = split * a, ah = ta - (ta - a), al = a - ah;
    double tb = split * b, bh = tb - (tb - b), bl = b - bh;
    *hi = a * b;
    *lo = ((ah * bh - *hi) + ah * bl + al * bh) + al * bl;
}

/* r + t = a + b exactly (Knuth). */
static void two_sum(double a, double b, double *r, double *t)
{
    *r = a + b;
    double bv = *r - a;
    *t = (a - (*r - bv)) + (b - bv);
}

/* Mantissas of up to 19 digits (what a 17-digit printer writes) times
 * 10^e, |e| <= 22: the value is head + tail with tail known to a small error
 * bound; head + tail rounds to r unless the exact value lies near the
 * midpoint between two doubles (or r is a power of two, where spacing
 * changes): those rare cases go to strtod. */
static int extended_path(uint64_t m, int e, double *out)
{
    if (m <= TWO53 || e < -22 || e > 22) return 0;
    double mh = (double)m;
    uint64_t mhu = (uint64_t)mh; /* m < 10^19 < 2^64: no overflow */
    double ml = mhu <= m ? (double)(m - mhu) : -(double)(mhu - m);
    double P = pow10_exact[e < 0 ? -e : e], head, s, err;
    if (e >= 0) {
        double e1, p2 = ml * P;
        two_prod(mh, P, &head, &e1);
        s = e1 + p2;
        err = (fabs(p2) + fabs(s)) * 0x1p-50;
    } else {
        double ph, pl;
        head = mh / P;
        two_prod(head, P, &ph, &pl);
        double rem = (mh - ph) - pl; /* exact: the residual of a division is a double */
        s = (rem + ml) / P;
        err = fabs(s) * 0x1p-50;
    }
    double r, t, half_ulp;
    two_sum(head, s, &r, &t);
    uint64_t bits;
    memcpy(&bits, &r, sizeof bits);
    if ((bits & ((UINT64_C(1) << 52) - 1)) == 0) return 0;
    /* r >= 2^53 / 10^22 is normal, so its ulp is 2^(exponent - 52). */
    bits = ((bits >> 52) - 53) << 52;
    memcpy(&half_ulp, &bits, sizeof half_ulp);
    if (fabs(t) + err >= half_ulp) return 0;
    *out = r;
    return 1;
}
#else
static int extended_path(uint64_t m, int e, double *out)
{
    (void)m, (void)e, (void)out;
    return 0;
}
#endif

void srs_numscan_done(srs_numscan *ns)
{
    if (ns->c_locale) freelocale((locale_t)ns->c_locale);
    ns->c_locale = NULL;
}

/* strtod needs a NUL-terminated copy, and the C locale whatever the host
 * application set with setlocale. */
static int slow_path(srs_numscan *ns, const char *s, size_t n, double *out)
{
    char buf[SRS_NUM_MAXLEN + 1];
    if (n > SRS_NUM_MAXLEN) return SRS_NUM_LONG;
    if (!ns->c_locale) {
        ns->c_locale = (void *)newlocale(LC_ALL_MASK, "C", (locale_t)0);
        if (!ns->c_locale) return SRS_NUM_NOMEM;
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *e;
    double v = strtod_l(buf, &e, (locale_t)ns->c_locale);
    if ((size_t)(e - buf) != n) return SRS_NUM_BAD;
    if (!isfinite(v)) return SRS_NUM_NONFINITE;
    *out = v;
    return SRS_NUM_OK;
}

static int is_word_nonfinite(const char *p, const char *end)
{
    if (p < end && (*p == '+' || *p == '-')) p++;
    if (end - p < 3) return 0;
    char w[3] = {(char)ascii_lower((unsigned char)p[0]), (char)ascii_lower((unsigned char)p[1]),
                 (char)ascii_lower((unsigned char)p[2])};
    return memcmp(w, "inf", 3) == 0 || memcmp(w, "nan", 3) == 0;
}

int srs_scan_double(srs_numscan *ns, const char **pp, const char *end, double *out)
{
    const char *p = *pp, *start = p;
    int neg = 0;
    if (p < end && (*p == '+' || *p == '-')) neg = *p++ == '-';
    uint64_t m = 0;
    int nd = 0, e10 = 0, any = 0, inexact = 0;
    for (; p < end && (unsigned)(*p - '0') <= 9; p++) {
        unsigned d = (unsigned)(*p - '0');
        any = 1;
        if (nd < 19) {
            m = m * 10 + d;
            nd += m != 0; /* leading zeros are not significant */
        } else {
            e10++;
            inexact |= d != 0;
        }
    }
    if (p < end && *p == '.') {
        p++;
        for (; p < end && (unsigned)(*p - '0') <= 9; p++) {
            unsigned d = (unsigned)(*p - '0');
            any = 1;
            if (nd < 19) {
                m = m * 10 + d;
                nd += m != 0;
                e10--;
            } else {
                inexact |= d != 0;
            }
        }
    }
    if (!any) return is_word_nonfinite(start, end) ? SRS_NUM_NONFINITE : SRS_NUM_BAD;
    if (p < end && (*p == 'e' || *p == 'E')) {
        const char *q = p + 1;
        int eneg = 0;
        if (q < end && (*q == '+' || *q == '-')) eneg = *q++ == '-';
        if (q >= end || (unsigned)(*q - '0') > 9) return SRS_NUM_BAD;
        int x = 0;
        for (; q < end && (unsigned)(*q - '0') <= 9; q++)
            if (x < 100000) x = x * 10 + (*q - '0');
        e10 += eneg ? -x : x;
        p = q;
    }
    double v;
    if (m == 0) {
        v = 0.0;
    } else if (inexact || (!fast_path(m, e10, &v) && !extended_path(m, e10, &v))) {
        int rc = slow_path(ns, start, (size_t)(p - start), &v);
        if (rc != SRS_NUM_OK) return rc;
        *out = v;
        *pp = p;
        return SRS_NUM_OK;
    }
    *out = neg ? -v : v;
    *pp = p;
    return SRS_NUM_OK;
}

int srs_scan_trailing_numbers(srs_numscan *ns, const char *p, const char *eol, const char **bad)
{
    while ((p = srs_skip_blank(p, eol)) < eol && *p != '#') {
        const char *t = p;
        double v;
        int st = srs_scan_double(ns, &p, eol, &v);
        if (st == SRS_NUM_OK && !srs_is_token_end(p, eol)) st = SRS_NUM_BAD;
        if (st != SRS_NUM_OK) {
            *bad = t;
            return st;
        }
    }
    return SRS_NUM_OK;
}

unsigned srs_count_tokens(const char *p, const char *eol)
{
    unsigned n = 0;
    for (;;) {
        p = srs_skip_blank(p, eol);
        if (p == eol || *p == '#') return n;
        n++;
        while (p < eol && !srs_is_blank(*p)) p++;
    }
}

int srs_scan_xyz(srs_numscan *ns, const char *p, const char *eol, double xyz[3], int *got,
                 const char **bad)
{
    *got = 0;
    *bad = NULL;
    for (int k = 0; k < 3; k++) {
        p = srs_skip_blank(p, eol);
        if (p == eol || *p == '#') return SRS_NUM_BAD;
        const char *t = p;
        int st = srs_scan_double(ns, &p, eol, &xyz[k]);
        if (st == SRS_NUM_OK && !srs_is_token_end(p, eol)) st = SRS_NUM_BAD;
        if (st != SRS_NUM_OK) {
            *bad = t;
            return st;
        }
        *got = k + 1;
    }
    return srs_scan_trailing_numbers(ns, p, eol, bad);
}

/* ---- number printing ---------------------------------------------------- */

/* The shortest decimal that reads back to the same value. printf gives the
 * correctly rounded 17 (double) or 9 (float) significant digits, which
 * always identify the value; the shortest decimal is the nearest one with k
 * digits for the smallest k that reads back, and the nearest k-digit
 * decimal is the k-digit truncation of those digits or the next one up, so
 * both are tried for k = 15, 16 (double) or 6, 7, 8 (float), each checked
 * by parsing it (srs_scan_double: correctly rounded, locale-free). Reading
 * "%.17g" for 0.125791 gives 0.12579099999999999 (40 % more text); this
 * gives 0.125791, at the cost of one printf and a few fast parses. */

/* Writes sign, digits d[0..n) (d[0] != '0', no trailing zeros) and decimal
 * exponent e (value d[0].d[1..] x 10^e) in the shorter of fixed and
 * exponent notation (fixed on a tie); returns the end. At most 26 bytes. */
static char *put_digits(char *p, int neg, const char *d, int n, int e)
{
    char fx[48], ex[32];
    int nf = 0, nx = 0;
    if (e >= 0 && e < 24) {
        for (int i = 0; i < n || i <= e; i++) {
            if (i == e + 1) fx[nf++] = '.';
            fx[nf++] = i < n ? d[i] : '0';
        }
    } else if (e < 0 && e > -24) {
        fx[nf++] = '0';
        fx[nf++] = '.';
        for (int i = -1; i > e; i--) fx[nf++] = '0';
        for (int i = 0; i < n; i++) fx[nf++] = d[i];
    } else {
        nf = 99;
    }
    ex[nx++] = d[0];
    if (n > 1) {
        ex[nx++] = '.';
        for (int i = 1; i < n; i++) ex[nx++] = d[i];
    }
    ex[nx++] = 'e';
    unsigned ue = (unsigned)(e < 0 ? -e : e);
    if (e < 0) ex[nx++] = '-';
    char t[8];
    int nt = 0;
    do {
        t[nt++] = (char)('0' + ue % 10);
        ue /= 10;
    } while (ue);
    while (nt) ex[nx++] = t[--nt];
    if (neg) *p++ = '-';
    const char *src = nf <= nx ? fx : ex;
    int len = nf <= nx ? nf : nx;
    memcpy(p, src, (size_t)len);
    return p + len;
}

/* The significant digits (prec + 1 of them) and exponent of v from
 * "%.<prec>e", whatever decimal point the host's locale gives printf. */
static int sci_digits(double v, int prec, char *d, int *e)
{
    char buf[64];
    int n = snprintf(buf, sizeof buf, "%.*e", prec, v), k = 0, i = 0;
    if (n <= 0 || n >= (int)sizeof buf) return -1;
    if (buf[i] == '-') i++;
    for (; i < n && buf[i] != 'e' && k <= prec; i++)
        if (buf[i] >= '0' && buf[i] <= '9') d[k++] = buf[i];
    while (i < n && buf[i] != 'e') i++;
    if (k != prec + 1 || i >= n) return -1;
    *e = atoi(buf + i + 1);
    return 0;
}

/* The significant digits of a decimal number's text (no sign, point,
 * exponent, leading or trailing zeros) into out[cap]; their count. */
static int sig_digits(const char *p, const char *end, char *out, int cap)
{
    int n = 0;
    for (; p < end && *p != 'e' && *p != 'E'; p++)
        if (*p >= '0' && *p <= '9' && (n > 0 || *p != '0') && n < cap) out[n++] = *p;
    while (n > 0 && out[n - 1] == '0') n--;
    return n;
}

/* Is the decimal [p, end) exactly the double r? (r's exact expansion, which
 * glibc's printf gives, has the same digits; 80 are more than a float
 * midpoint can need against a 9-digit decimal.) */
static int decimal_is_exactly(const char *p, const char *end, double r)
{
    char buf[128], a[96], b[96];
    int n = snprintf(buf, sizeof buf, "%.80e", r);
    if (n <= 0 || n >= (int)sizeof buf) return 0;
    int na = sig_digits(p, end, a, 96), nb = sig_digits(buf, buf + n, b, 96);
    return na == nb && !memcmp(a, b, (size_t)na);
}

/* Does text [p, end) read back to v (as a double, or as the float v when
 * is_float)? A float is read as a double and then rounded, which agrees
 * with a direct float reader (strtof) unless the decimal is within a
 * double's rounding error of a float midpoint (about 2^-30 of the gap):
 * there only a decimal that is the midpoint exactly (which then rounds to
 * even both ways) is taken. */
static int reads_back(srs_numscan *ns, const char *p, const char *end, double v, int is_float)
{
    double r;
    const char *q = p;
    if (srs_scan_double(ns, &q, end, &r) != SRS_NUM_OK || q != end) return 0;
    if (!is_float) return r == v && signbit(r) == signbit(v);
    float f = (float)v;
    if ((float)r != f || signbit(r) != signbit(v)) return 0;
    double up = (double)nextafterf(f, INFINITY) - v, down = v - (double)nextafterf(f, -INFINITY);
    double gap = r >= v ? up : down;
    if (fabs(r - v) < 0.5 * gap * (1 - 0x1p-26)) return 1;
    return fabs(r - v) == 0.5 * gap && decimal_is_exactly(p, end, r);
}

/* The k-digit decimal below (up = 0) or above (up = 1) the first k of the
 * digits d, with trailing zeros dropped, written at p; the end. */
static char *put_candidate(char *p, int neg, const char *d, int k, int e, int up)
{
    char c[24];
    int n = k;
    memcpy(c, d, (size_t)k);
    if (up) {
        int i = k - 1;
        while (i >= 0 && c[i] == '9') c[i--] = '0';
        if (i >= 0) {
            c[i]++;
        } else {
            c[0] = '1';
            e++;
        }
    }
    while (n > 1 && c[n - 1] == '0') n--;
    return put_digits(p, neg, c, n, e);
}

static char *put_shortest(srs_numscan *ns, char *p, double v, int is_float)
{
    int neg = signbit(v) != 0;
    if (v == 0) {
        if (neg) *p++ = '-';
        *p++ = '0';
        return p;
    }
    int full = is_float ? 9 : 17, e, e2;
    char d[24];
    if (sci_digits(v, full - 1, d, &e)) { /* cannot happen for finite values */
        int n = snprintf(p, 32, "%.17g", v);
        return p + (n > 0 && n < 32 ? n : 0);
    }
    double m = 2 * frexp(fabs(v), &e2);
    if (is_float ? fabs(v) < FLT_MIN : fabs(v) < DBL_MIN) {
        /* subnormal: fewer significant bits, so shorter decimals may do */
        for (int k = 1; k < full; k++)
            for (int pass = 0; pass < 2; pass++) {
                char *end = put_candidate(p, neg, d, k, e, pass ^ (d[k] >= '5'));
                if (reads_back(ns, p, end, v, is_float)) return end;
            }
    } else {
        /* Half the gap to the next value, in units of the last of the `full`
         * digits: a candidate further than that from the digits cannot
         * read back, and is not parsed (most are not, which keeps this
         * within a small factor of printf alone). The gap below a power of
         * two is half the gap above, so there the far candidate may do when
         * the near one does not. */
        double lead = (d[0] - '0') + (d[1] - '0') / 10.0 + (d[2] - '0' + 1) / 100.0;
        double half = lead / m * (is_float ? 1e8 / 16777216.0 : 1e16 / 9007199254740992.0);
        for (int k = is_float ? 6 : 15; k < full; k++) {
            int tail = 0, span = 1;
            for (int i = k; i < full; i++, span *= 10) tail = 10 * tail + (d[i] - '0');
            if ((tail < span - tail ? tail : span - tail) > 1.01 * half + 0.5) continue;
            /* the digits are rounded themselves: a tail of exactly half the
             * span does not say which neighbour is nearer */
            int up = 2 * tail > span, both = 2 * tail == span || m == 1;
            for (int pass = 0; pass < 1 + both; pass++) {
                char *end = put_candidate(p, neg, d, k, e, up ^ pass);
                if (reads_back(ns, p, end, v, is_float)) return end;
            }
        }
    }
    int n = full;
    while (n > 1 && d[n - 1] == '0') n--;
    return put_digits(p, neg, d, n, e);
}

char *srs_put_double(srs_numscan *ns, char *p, double v)
{
    return put_shortest(ns, p, v, 0);
}

char *srs_put_float(srs_numscan *ns, char *p, float v)
{
    return put_shortest(ns, p, (double)v, 1);
}

char *srs_put_u64(char *p, uint64_t v)
{
    char tmp[20];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    while (n) *p++ = tmp[--n];
    return p;
}

char *srs_put_xyz(const srs_io_wfmt *f, char *p, const double *xyz)
{
    for (int k = 0; k < 3; k++) {
        if (k) *p++ = ' ';
        p = f->float32 ? srs_put_float(f->ns, p, (float)xyz[k]) : srs_put_double(f->ns, p, xyz[k]);
    }
    return p;
}

char *srs_put_counted_tri(char *p, const uint32_t *t)
{
    *p++ = '3';
    for (int k = 0; k < 3; k++) {
        *p++ = ' ';
        p = srs_put_u64(p, t[k]);
    }
    *p++ = '\n';
    return p;
}

/* ---- streaming writer --------------------------------------------------- */

#define WRITER_BUF (256u << 10)

struct srs_mesh_writer {
    srs_ctx *ctx;
    srs_sink sink;
    const srs_mesh_codec *codec;
    srs_io_wfmt fmt;
    srs_numscan ns;
    int err;
    uint64_t nv, nf, done_v, done_f;
    size_t used;
    char buf[WRITER_BUF];
};

static int writer_flush(srs_mesh_writer *w)
{
    if (w->used == 0) return SRS_OK;
    int rc = w->sink.write(w->sink.opaque, w->buf, w->used);
    w->used = 0;
    if (rc != SRS_OK) {
        w->err = rc;
        return srs_fail_keep(w->ctx, rc, "mesh writer: output failed");
    }
    return SRS_OK;
}

static int writer_fail(srs_mesh_writer *w, int code, const char *what, unsigned long long i)
{
    w->err = code;
    return srs_fail(w->ctx, code, "mesh writer (%s): %s %llu", w->codec->name, what, i);
}

void srs_mesh_write_defaults(srs_mesh_write_opts *o, srs_mesh_format fmt, int binary)
{
    o->format = fmt;
    o->binary = binary;
    o->ply_float64 = 0;
}

int srs_mesh_writer_open(srs_ctx *ctx, srs_sink sink, srs_mesh_format fmt, int binary,
                         uint64_t nv, uint64_t nf, srs_mesh_writer **out)
{
    srs_mesh_write_opts o;
    srs_mesh_write_defaults(&o, fmt, binary);
    return srs_mesh_writer_open_opts(ctx, sink, &o, nv, nf, out);
}

int srs_mesh_writer_open_opts(srs_ctx *ctx, srs_sink sink, const srs_mesh_write_opts *o,
                              uint64_t nv, uint64_t nf, srs_mesh_writer **out)
{
    srs_mesh_format fmt = o->format;
    int binary = o->binary;
    *out = NULL;
    const srs_mesh_codec *c = codec_of(fmt);
    if (!c) return srs_fail(ctx, SRS_E_ARG, "mesh writer: no output format given");
    if (binary && fmt != SRS_FMT_PLY)
        return srs_fail(ctx, SRS_E_ARG, "mesh writer: %s has no binary form here", c->name);
    if (!sink.write) return srs_fail(ctx, SRS_E_ARG, "mesh writer: no sink");
    if (nv > UINT32_MAX)
        return srs_fail(ctx, SRS_E_ARG, "mesh writer: %llu vertices exceed 32-bit indices",
                        (unsigned long long)nv);
    srs_mesh_writer *w = srs_malloc(ctx, sizeof *w);
    if (!w) return SRS_E_NOMEM;
    memset(w, 0, offsetof(srs_mesh_writer, buf));
    w->ctx = ctx;
    w->sink = sink;
    w->codec = c;
    w->fmt.binary = binary != 0;
    w->fmt.float32 = fmt == SRS_FMT_PLY && !o->ply_float64;
    w->fmt.ns = &w->ns;
    w->nv = nv;
    w->nf = nf;
    w->used = c->header(w->buf, WRITER_BUF, &w->fmt, nv, nf);
    *out = w;
    return SRS_OK;
}

int srs_mesh_writer_vertices(srs_mesh_writer *w, const double *xyz, uint64_t n)
{
    if (w->err) return w->err;
    if (n > w->nv - w->done_v)
        return writer_fail(w, SRS_E_ARG, "more vertices than announced:", w->nv);
    for (uint64_t i = 0; i < n; i++) {
        const double *v = xyz + 3 * i;
        if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]))
            return writer_fail(w, SRS_E_ARG, "non-finite coordinate in vertex", w->done_v);
        if (w->fmt.float32 && !(isfinite((float)v[0]) && isfinite((float)v[1]) && isfinite((float)v[2]))) {
            w->err = SRS_E_ARG;
            return srs_fail(w->ctx, SRS_E_ARG,
                            "mesh writer (PLY): vertex %llu has a coordinate beyond the float32 range; "
                            "write float64 PLY",
                            (unsigned long long)w->done_v);
        }
        if (WRITER_BUF - w->used < SRS_IO_MAX_RECORD && writer_flush(w)) return w->err;
        w->used = (size_t)(w->codec->vertex(w->buf + w->used, &w->fmt, v) - w->buf);
        w->done_v++;
    }
    return SRS_OK;
}

int srs_mesh_writer_faces(srs_mesh_writer *w, const uint32_t *tri, uint64_t n)
{
    if (w->err) return w->err;
    if (n && w->done_v != w->nv)
        return writer_fail(w, SRS_E_ARG, "faces before all vertices; vertices given:",
                           w->done_v);
    if (n > w->nf - w->done_f)
        return writer_fail(w, SRS_E_ARG, "more faces than announced:", w->nf);
    for (uint64_t i = 0; i < n; i++) {
        const uint32_t *t = tri + 3 * i;
        if (t[0] >= w->nv || t[1] >= w->nv || t[2] >= w->nv)
            return writer_fail(w, SRS_E_ARG, "vertex index out of range in face", w->done_f);
        if (WRITER_BUF - w->used < SRS_IO_MAX_RECORD && writer_flush(w)) return w->err;
        w->used = (size_t)(w->codec->face(w->buf + w->used, w->fmt.binary, t) - w->buf);
        w->done_f++;
    }
    return SRS_OK;
}

int srs_mesh_writer_finish(srs_mesh_writer *w)
{
    if (w->err) return w->err;
    if (w->done_v != w->nv)
        return writer_fail(w, SRS_E_ARG, "vertices given fewer than announced:", w->done_v);
    if (w->done_f != w->nf)
        return writer_fail(w, SRS_E_ARG, "faces given fewer than announced:", w->done_f);
    return writer_flush(w);
}

void srs_mesh_writer_free(srs_mesh_writer *w)
{
    if (!w) return;
    srs_numscan_done(&w->ns);
    srs_free(w->ctx, w);
}

int srs_mesh_write(srs_ctx *ctx, srs_sink sink, srs_mesh_format fmt, int binary,
                   const srs_flatmesh *m)
{
    srs_mesh_write_opts o;
    srs_mesh_write_defaults(&o, fmt, binary);
    return srs_mesh_write_with(ctx, sink, &o, m);
}

int srs_mesh_write_with(srs_ctx *ctx, srs_sink sink, const srs_mesh_write_opts *o,
                         const srs_flatmesh *m)
{
    srs_mesh_writer *w;
    int rc = srs_mesh_writer_open_opts(ctx, sink, o, m->nv, m->nf, &w);
    if (rc) return rc;
    if (!(rc = srs_mesh_writer_vertices(w, m->pos, m->nv)) &&
        !(rc = srs_mesh_writer_faces(w, m->tri, m->nf)))
        rc = srs_mesh_writer_finish(w);
    srs_mesh_writer_free(w);
    return rc;
}

int srs_mesh_fail_linev(srs_ctx *ctx, int code, const char *fmt_name, uint64_t line,
                        const char *fmt, va_list ap)
{
    char msg[400];
    vsnprintf(msg, sizeof msg, fmt, ap);
    return srs_fail(ctx, code, "%s line %llu: %s", fmt_name, (unsigned long long)line, msg);
}
