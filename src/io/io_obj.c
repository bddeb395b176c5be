/* io_obj.c -- Wavefront OBJ: triangle faces and vertex positions; every other
 * statement is recognised and ignored. */
#include "io/meshio.h"

#include "core/residency.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    srs_ctx *ctx;
    srs_numscan ns;
    srs_flatmesh *m;
    uint64_t line;
    uint64_t iv, jf; /* vertices and faces stored so far */
} obj_state;

static int obj_fail(obj_state *s, int code, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static int obj_fail(obj_state *s, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int rc = srs_mesh_fail_linev(s->ctx, code, "OBJ", s->line, fmt, ap);
    va_end(ap);
    return rc;
}

static int num_fail(obj_state *s, int st, const char *p, const char *eol)
{
    char tok[32];
    return obj_fail(s, srs_num_code(st), "%s '%s'", srs_num_problem(st),
                    srs_token_excerpt(tok, p, eol));
}

/* Statements that carry nothing a triangle mesh needs. */
static int is_ignored(const char *k, size_t n)
{
    static const char *const kw[] = {
        "vt",    "vn",    "vp",     "o",      "g",       "s",        "l",          "p",
        "usemtl", "mtllib", "cstype", "deg",   "bmat",    "step",     "curv",       "curv2",
        "surf",  "parm",  "trim",   "hole",   "scrv",    "sp",       "end",        "con",
        "mg",    "lod",   "bevel",  "c_interp", "d_interp", "shadow_obj", "trace_obj", "ctech",
        "stech", "maplib", "usemap", "call",  "csh",     NULL};
    for (int i = 0; kw[i]; i++)
        if (strlen(kw[i]) == n && memcmp(kw[i], k, n) == 0) return 1;
    return 0;
}

/* What skipping statement k loses: names, groups and smoothing groups say
 * nothing about the surface, a material library only matters with usemtl. */
static unsigned dropped_by(const char *k, size_t n)
{
    if (n == 2 && k[0] == 'v' && k[1] == 'n') return SRS_DROPPED_NORMALS;
    if (n == 2 && k[0] == 'v' && k[1] == 't') return SRS_DROPPED_TEXCOORDS;
    if ((n == 1 && (*k == 'o' || *k == 'g' || *k == 's')) || (n == 6 && !memcmp(k, "mtllib", 6)))
        return 0;
    return SRS_DROPPED_OTHER;
}

static int parse_vertex(obj_state *s, const char *p, const char *eol)
{
    double xyz[3];
    const char *bad;
    int got, st = srs_scan_xyz(&s->ns, p, eol, xyz, &got, &bad);
    if (st != SRS_NUM_OK && !bad)
        return obj_fail(s, SRS_E_PARSE, "vertex has %d coordinates (x y z needed)", got);
    if (st != SRS_NUM_OK) return num_fail(s, st, bad, eol);
    if (s->iv >= s->m->nv) return obj_fail(s, SRS_E_GENERIC, "vertex count changed");
    unsigned extra = srs_count_tokens(p, eol) - 3;
    /* "v x y z r g b" is the common colour extension; one more value is w */
    if (extra) s->m->dropped |= extra == 3 || extra == 4 ? SRS_DROPPED_COLOURS : SRS_DROPPED_OTHER;
    memcpy(s->m->pos + 3 * s->iv, xyz, sizeof xyz);
    s->iv++;
    return SRS_OK;
}

/* One face corner "v", "v/t", "v/t/n" or "v//n": the vertex index. */
static int scan_corner(obj_state *s, const char **pp, const char *eol, int64_t *vi)
{
    const char *p = *pp, *t = p;
    int st = srs_scan_int(&p, eol, vi);
    if (st != SRS_NUM_OK) return num_fail(s, st, t, eol);
    for (int k = 0; k < 2 && p < eol && *p == '/'; k++) {
        int64_t ignored;
        p++;
        if (p < eol && *p != '/' && !srs_is_token_end(p, eol) &&
            (st = srs_scan_int(&p, eol, &ignored)) != SRS_NUM_OK)
            return num_fail(s, st, t, eol);
    }
    if (!srs_is_token_end(p, eol)) return num_fail(s, SRS_NUM_BAD, t, eol);
    *pp = p;
    return SRS_OK;
}

/* OBJ indices are 1-based; negative ones count back from the last vertex
 * read so far. Positive ones may refer forward (checked against the total). */
static int resolve_index(obj_state *s, int64_t vi, uint32_t *out)
{
    uint64_t nv = s->m->nv;
    if (vi == 0) return obj_fail(s, SRS_E_PARSE, "face index 0 is invalid (OBJ indices start at 1)");
    if (vi > 0) {
        if ((uint64_t)vi > nv)
            return obj_fail(s, SRS_E_PARSE, "face index %lld out of range (%llu vertices)",
                            (long long)vi, (unsigned long long)nv);
        *out = (uint32_t)(vi - 1);
        return SRS_OK;
    }
    uint64_t back = (uint64_t)(-(vi + 1)) + 1;
    if (back > s->iv)
        return obj_fail(s, SRS_E_PARSE,
                        "face index %lld out of range (%llu vertices before this line)",
                        (long long)vi, (unsigned long long)s->iv);
    *out = (uint32_t)(s->iv - back);
    return SRS_OK;
}

static int parse_face(obj_state *s, const char *p, const char *eol)
{
    int64_t vi[3];
    int k = 0, rc;
    while ((p = srs_skip_blank(p, eol)) < eol && *p != '#') {
        int64_t v;
        if ((rc = scan_corner(s, &p, eol, &v))) return rc;
        if (k < 3) vi[k] = v;
        k++;
    }
    if (k > 3)
        return obj_fail(s, SRS_E_PARSE,
                        "polygon with %d vertices; only triangle meshes are supported", k);
    if (k < 3) return obj_fail(s, SRS_E_PARSE, "face with %d vertices (3 needed)", k);
    if (s->jf >= s->m->nf) return obj_fail(s, SRS_E_GENERIC, "face count changed");
    uint32_t *t = s->m->tri + 3 * s->jf;
    for (int c = 0; c < 3; c++)
        if ((rc = resolve_index(s, vi[c], &t[c]))) return rc;
    s->jf++;
    return SRS_OK;
}

static int parse_line(obj_state *s, const char *p, const char *eol)
{
    p = srs_skip_blank(p, eol);
    if (p == eol || *p == '#') return SRS_OK;
    const char *k = p;
    while (k < eol && !srs_is_blank(*k)) k++;
    size_t n = (size_t)(k - p);
    if (n == 1 && *p == 'v') return parse_vertex(s, k, eol);
    if (n == 1 && *p == 'f') return parse_face(s, k, eol);
    if (is_ignored(p, n)) {
        s->m->dropped |= dropped_by(p, n);
        return SRS_OK;
    }
    char tok[32];
    return obj_fail(s, SRS_E_PARSE, "unknown statement '%s'", srs_token_excerpt(tok, p, eol));
}

/* Must agree with parse_line on what a vertex and a face statement are. */
static void count_statements(srs_ctx *ctx, const char *p, const char *end, uint64_t *nv,
                             uint64_t *nf)
{
    uint64_t v = 0, f = 0, lines = 0;
    const char *told = p;
    while (p < end) {
        if (!(++lines & 4095)) { /* a mapped input is read twice: reported both times */
            srs_rss_touch(ctx, (uint64_t)(p - told));
            told = p;
        }
        p = srs_skip_blank(p, end);
        if (end - p >= 2 && srs_is_blank(p[1])) {
            v += *p == 'v';
            f += *p == 'f';
        } /* a bare "v" or "f" is rejected by parse_line before it stores */
        p = srs_next_line(p, end);
    }
    *nv = v;
    *nf = f;
}

static int obj_parse(srs_ctx *ctx, const char *data, size_t len, const srs_parse_dest *d)
{
    srs_flatmesh *out = d->m;
    const char *end = data + len, *p = srs_skip_bom(data, end);
    uint64_t nv = 0, nf = 0;
    count_statements(ctx, p, end, &nv, &nf);
    int rc = srs_flatmesh_alloc(ctx, "OBJ", nv, nf, d);
    if (rc) return rc;
    obj_state s = {ctx, {NULL}, out, 1, 0, 0};
    for (; p < end && rc == SRS_OK; s.line++) {
        const char *eol = srs_line_end(p, end);
        rc = parse_line(&s, p, eol);
        p = eol + (eol < end);
        if (!(s.line & 4095)) srs_parse_at(ctx, p, end);
    }
    srs_numscan_done(&s.ns);
    if (rc) return rc;
    if (s.iv != nv || s.jf != nf) return srs_fail(ctx, SRS_E_GENERIC, "OBJ: statement count changed");
    return srs_flatmesh_check_nonempty(ctx, "OBJ", out);
}

static size_t obj_header(char *buf, size_t cap, const srs_io_wfmt *f, uint64_t nv, uint64_t nf)
{
    (void)f;
    int n = snprintf(buf, cap, "# srstream: %llu vertices, %llu triangles\n",
                     (unsigned long long)nv, (unsigned long long)nf);
    return n > 0 && (size_t)n < cap ? (size_t)n : 0;
}

static char *obj_vertex(char *p, const srs_io_wfmt *f, const double *xyz)
{
    *p++ = 'v';
    *p++ = ' ';
    p = srs_put_xyz(f, p, xyz);
    *p++ = '\n';
    return p;
}

static char *obj_face(char *p, int binary, const uint32_t *t)
{
    (void)binary;
    *p++ = 'f';
    for (int k = 0; k < 3; k++) {
        *p++ = ' ';
        p = srs_put_u64(p, (uint64_t)t[k] + 1);
    }
    *p++ = '\n';
    return p;
}

const srs_mesh_codec srs_codec_obj = {"OBJ", obj_parse, obj_header, obj_vertex, obj_face};
