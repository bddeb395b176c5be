/* io_off.c -- Object File Format (OFF and its ST/C/N variants, ASCII),
 * line-based: header, counts, one vertex per line, one face per line. */
#include "io/meshio.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    srs_ctx *ctx;
    srs_numscan ns;
    const char *p, *end; /* the unread rest of the file */
    uint64_t line, next_line;
    const char *ls, *le; /* the current content line, comment cut */
    unsigned dropped;    /* SRS_DROPPED_* */
} off_state;

static int off_fail(off_state *s, int code, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static int off_fail(off_state *s, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = srs_mesh_fail_linev(s->ctx, code, "OFF", s->line, fmt, ap);
    va_end(ap);
    return rc;
}

static int num_fail(off_state *s, int st, const char *t)
{
    char tok[32];
    return off_fail(s, srs_num_code(st), "%s '%s'", srs_num_problem(st),
                    srs_token_excerpt(tok, t, s->le));
}

/* Moves to the next line with content outside '#' comments. */
static int next_content(off_state *s)
{
    while (s->p < s->end) {
        const char *eol = srs_line_end(s->p, s->end);
        const char *q = srs_skip_blank(s->p, eol);
        const char *hash = q < eol ? memchr(q, '#', (size_t)(eol - q)) : NULL;
        s->line = s->next_line++;
        s->p = eol + (eol < s->end);
        if (q < (hash ? hash : eol)) {
            s->ls = q;
            s->le = hash ? hash : eol;
            return 1;
        }
    }
    return 0;
}

/* "[ST][C][N][4][n]OFF": every variant whose vertices start with x y z is
 * read, its extra per-vertex values ignored. */
static int check_keyword(off_state *s, const char *k, size_t n)
{
    size_t i = 0;
    if (n < 3 || memcmp(k + n - 3, "OFF", 3) != 0) {
        char tok[32];
        return off_fail(s, SRS_E_PARSE, "expected the OFF keyword or the counts, found '%s'",
                        srs_token_excerpt(tok, k, s->le));
    }
    n -= 3;
    if (i + 2 <= n && memcmp(k + i, "ST", 2) == 0) i += 2, s->dropped |= SRS_DROPPED_TEXCOORDS;
    if (i < n && k[i] == 'C') i++, s->dropped |= SRS_DROPPED_COLOURS;
    if (i < n && k[i] == 'N') i++, s->dropped |= SRS_DROPPED_NORMALS;
    if (i < n && (k[i] == '4' || k[i] == 'n'))
        return off_fail(s, SRS_E_UNSUPPORTED, "%.*sOFF (not 3-dimensional) is not supported",
                        (int)n, k);
    if (i != n) return off_fail(s, SRS_E_PARSE, "unknown header keyword '%.*sOFF'", (int)n, k);
    return SRS_OK;
}

/* "nv nf [ne]" starting at p on the current line. */
static int parse_counts(off_state *s, const char *p, uint64_t *nv, uint64_t *nf)
{
    int64_t c[3];
    int n = 0;
    while ((p = srs_skip_blank(p, s->le)) < s->le) {
        const char *t = p;
        int st = srs_scan_int(&p, s->le, n < 3 ? &c[n] : &c[0]);
        if (st == SRS_NUM_OK && !srs_is_token_end(p, s->le)) st = SRS_NUM_BAD;
        if (st != SRS_NUM_OK) return num_fail(s, st, t);
        if (n < 3 && c[n] < 0) return off_fail(s, SRS_E_PARSE, "negative count %lld", (long long)c[n]);
        n++;
    }
    if (n < 2 || n > 3)
        return off_fail(s, SRS_E_PARSE, "expected counts 'vertices faces [edges]', found %d numbers", n);
    *nv = (uint64_t)c[0];
    *nf = (uint64_t)c[1];
    return SRS_OK;
}

static int parse_header(off_state *s, uint64_t *nv, uint64_t *nf)
{
    if (!next_content(s)) return srs_fail(s->ctx, SRS_E_PARSE, "OFF: input is empty");
    const char *p = s->ls, *k = p;
    while (k < s->le && !srs_is_blank(*k)) k++;
    if (!((*p >= '0' && *p <= '9') || *p == '+') || (k - p >= 3 && memcmp(k - 3, "OFF", 3) == 0)) {
        int rc = check_keyword(s, p, (size_t)(k - p));
        if (rc) return rc;
        p = srs_skip_blank(k, s->le);
        if (s->le - p >= 6 && memcmp(p, "BINARY", 6) == 0)
            return off_fail(s, SRS_E_UNSUPPORTED, "binary OFF is not supported");
        if (p == s->le) {
            if (!next_content(s))
                return srs_fail(s->ctx, SRS_E_PARSE, "OFF: file ends before the counts line");
            p = s->ls;
        }
    }
    return parse_counts(s, p, nv, nf);
}

/* A vertex line is at least "0 0 0\n", a face line "3 0 1 2\n": counts that
 * cannot fit in what is left are lies, refused before allocating. */
static int check_room(off_state *s, uint64_t nv, uint64_t nf)
{
    uint64_t left = (uint64_t)(s->end - s->p), need, fneed;
    if (nv > left || nf > left || srs_mul_u64(nv, 6, &need) || srs_mul_u64(nf, 8, &fneed) ||
        srs_add_u64(need, fneed, &need) || (need > 0 && need - 1 > left))
        return off_fail(s, SRS_E_PARSE,
                        "header announces %llu vertices and %llu faces but only %llu bytes follow",
                        (unsigned long long)nv, (unsigned long long)nf,
                        (unsigned long long)left);
    return SRS_OK;
}

static int parse_vertex(off_state *s, double *xyz, uint64_t i, uint64_t nv)
{
    if (!next_content(s))
        return srs_fail(s->ctx, SRS_E_PARSE, "OFF: file ends after %llu of %llu vertices",
                        (unsigned long long)i, (unsigned long long)nv);
    const char *bad;
    int got, st = srs_scan_xyz(&s->ns, s->ls, s->le, xyz, &got, &bad);
    if (st != SRS_NUM_OK && !bad)
        return off_fail(s, SRS_E_PARSE, "vertex %llu has %d coordinates (x y z needed)",
                        (unsigned long long)i, got);
    if (st != SRS_NUM_OK) return num_fail(s, st, bad);
    /* values the keyword does not announce (a plain OFF with colours) */
    unsigned extra = s->dropped ? 0 : srs_count_tokens(s->ls, s->le) - 3;
    if (extra) s->dropped |= extra == 3 || extra == 4 ? SRS_DROPPED_COLOURS : SRS_DROPPED_OTHER;
    return SRS_OK;
}

static int parse_face(off_state *s, uint32_t *t, uint64_t j, uint64_t nf, uint64_t nv)
{
    if (!next_content(s))
        return srs_fail(s->ctx, SRS_E_PARSE, "OFF: file ends after %llu of %llu faces",
                        (unsigned long long)j, (unsigned long long)nf);
    const char *p = s->ls, *bad;
    for (int k = -1; k < 3; k++) {
        int64_t v;
        p = srs_skip_blank(p, s->le);
        if (p == s->le)
            return off_fail(s, SRS_E_PARSE, "face %llu has %d vertex indices (3 needed)",
                            (unsigned long long)j, k < 0 ? 0 : k);
        const char *tok = p;
        int st = srs_scan_int(&p, s->le, &v);
        if (st == SRS_NUM_OK && !srs_is_token_end(p, s->le)) st = SRS_NUM_BAD;
        if (st != SRS_NUM_OK) return num_fail(s, st, tok);
        if (k < 0 && v > 3)
            return off_fail(s, SRS_E_PARSE,
                            "polygon with %lld vertices; only triangle meshes are supported",
                            (long long)v);
        if (k < 0 && v != 3)
            return off_fail(s, SRS_E_PARSE, "face %llu with %lld vertices (3 needed)",
                            (unsigned long long)j, (long long)v);
        if (k >= 0 && (v < 0 || (uint64_t)v >= nv))
            return off_fail(s, SRS_E_PARSE, "face index %lld out of range (%llu vertices)",
                            (long long)v, (unsigned long long)nv);
        if (k >= 0) t[k] = (uint32_t)v;
    }
    /* Face colours may follow. */
    if (srs_skip_blank(p, s->le) < s->le) s->dropped |= SRS_DROPPED_COLOURS;
    int st = srs_scan_trailing_numbers(&s->ns, p, s->le, &bad);
    return st != SRS_NUM_OK ? num_fail(s, st, bad) : SRS_OK;
}

static int parse_body(off_state *s, srs_flatmesh *m)
{
    int rc = SRS_OK;
    for (uint64_t i = 0; i < m->nv && !rc; i++) {
        rc = parse_vertex(s, m->pos + 3 * i, i, m->nv);
        if (!(i & 4095)) srs_parse_at(s->ctx, s->p, s->end);
    }
    for (uint64_t j = 0; j < m->nf && !rc; j++) {
        rc = parse_face(s, m->tri + 3 * j, j, m->nf, m->nv);
        if (!(j & 4095)) srs_parse_at(s->ctx, s->p, s->end);
    }
    if (rc) return rc;
    if (next_content(s))
        return off_fail(s, SRS_E_PARSE, "data after the last face (%llu vertices, %llu faces announced)",
                        (unsigned long long)m->nv, (unsigned long long)m->nf);
    return SRS_OK;
}

static int off_parse(srs_ctx *ctx, const char *data, size_t len, const srs_parse_dest *d)
{
    srs_flatmesh *out = d->m;
    const char *end = data + len;
    off_state s = {ctx, {NULL}, srs_skip_bom(data, end), end, 0, 1, NULL, NULL, 0};
    uint64_t nv = 0, nf = 0;
    int rc = parse_header(&s, &nv, &nf);
    if (!rc) rc = check_room(&s, nv, nf);
    if (!rc) rc = srs_flatmesh_alloc(ctx, "OFF", nv, nf, d);
    if (!rc) rc = parse_body(&s, out);
    if (!rc) rc = srs_flatmesh_check_nonempty(ctx, "OFF", out);
    if (!rc) out->dropped = s.dropped;
    srs_numscan_done(&s.ns);
    return rc;
}

static size_t off_header(char *buf, size_t cap, const srs_io_wfmt *f, uint64_t nv, uint64_t nf)
{
    (void)f;
    int n = snprintf(buf, cap, "OFF\n%llu %llu 0\n", (unsigned long long)nv, (unsigned long long)nf);
    return n > 0 && (size_t)n < cap ? (size_t)n : 0;
}

static char *off_vertex(char *p, const srs_io_wfmt *f, const double *xyz)
{
    p = srs_put_xyz(f, p, xyz);
    *p++ = '\n';
    return p;
}

static char *off_face(char *p, int binary, const uint32_t *t)
{
    (void)binary;
    return srs_put_counted_tri(p, t);
}

const srs_mesh_codec srs_codec_off = {"OFF", off_parse, off_header, off_vertex, off_face};
