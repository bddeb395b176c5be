/* io_ply.c -- Stanford PLY 1.0 (ascii, binary little and big endian): the
 * x y z of element "vertex" and the vertex_indices list of element "face";
 * every other property and element is read past. */
#include "io/meshio.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

enum { T_NONE, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 };
enum { R_SKIP, R_X, R_Y, R_Z, R_INDICES };
enum { K_OTHER, K_VERTEX, K_FACE };
enum { F_ASCII, F_LE, F_BE };

static const unsigned type_size[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};

typedef struct {
    uint8_t type;  /* scalar type, or item type of a list */
    uint8_t ctype; /* count type of a list; T_NONE for a scalar */
    uint8_t role;
} ply_prop;

typedef struct {
    uint64_t count;
    uint32_t first, nprops; /* its properties in the prop array */
    uint8_t kind;
    char name[24];
} ply_elem;

typedef struct {
    srs_ctx *ctx;
    srs_numscan ns;
    int format;
    ply_prop *props;
    ply_elem *elems;
    uint32_t nprops, nelems, cap_props, cap_elems;
    uint64_t line;                /* header line; body line for ascii */
    const char *body, *p, *end;   /* body start, read position, input end */
    const ply_elem *cur;          /* element and row being read, for messages */
    uint64_t row;
    uint64_t nv;
    unsigned dropped; /* SRS_DROPPED_* */
} ply_state;

static int vfail(ply_state *s, int code, const char *where, const char *fmt, va_list ap)
{
    char msg[400];
    vsnprintf(msg, sizeof msg, fmt, ap);
    return srs_fail(s->ctx, code, "PLY %s: %s", where, msg);
}

static int header_fail(ply_state *s, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static int header_fail(ply_state *s, const char *fmt, ...)
{
    char where[48];
    snprintf(where, sizeof where, "header line %llu", (unsigned long long)s->line);
    va_list ap;
    va_start(ap, fmt);
    int rc = vfail(s, SRS_E_PARSE, where, fmt, ap);
    va_end(ap);
    return rc;
}

/* Names the element row being read (and the line, or the byte offset). */
static int body_fail(ply_state *s, int code, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static int body_fail(ply_state *s, int code, const char *fmt, ...)
{
    char where[96];
    const char *name = s->cur ? s->cur->name : "data";
    if (s->format == F_ASCII)
        snprintf(where, sizeof where, "line %llu (%s %llu)", (unsigned long long)s->line, name,
                 (unsigned long long)s->row);
    else
        snprintf(where, sizeof where, "%s %llu (byte %llu)", name, (unsigned long long)s->row,
                 (unsigned long long)(s->p - s->body));
    va_list ap;
    va_start(ap, fmt);
    int rc = vfail(s, code, where, fmt, ap);
    va_end(ap);
    return rc;
}

/* ---- header ------------------------------------------------------------- */

static int next_word(const char **p, const char *eol, const char **w, size_t *n)
{
    const char *q = srs_skip_blank(*p, eol), *e = q;
    while (e < eol && !srs_is_blank(*e)) e++;
    *w = q;
    *n = (size_t)(e - q);
    *p = e;
    return e > q;
}

static int word_is(const char *w, size_t n, const char *s)
{
    return strlen(s) == n && memcmp(w, s, n) == 0;
}

static int parse_type(const char *w, size_t n)
{
    static const struct { const char *name; int type; } names[] = {
        {"char", T_I8},    {"int8", T_I8},     {"uchar", T_U8},  {"uint8", T_U8},
        {"short", T_I16},  {"int16", T_I16},   {"ushort", T_U16}, {"uint16", T_U16},
        {"int", T_I32},    {"int32", T_I32},   {"uint", T_U32},  {"uint32", T_U32},
        {"float", T_F32},  {"float32", T_F32}, {"double", T_F64}, {"float64", T_F64}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (word_is(w, n, names[i].name)) return names[i].type;
    return T_NONE;
}

static int is_int_type(int t) { return t != T_NONE && t != T_F32 && t != T_F64; }

static int grow(ply_state *s, void **arr, uint32_t *cap, uint32_t used, size_t size)
{
    if (used < *cap) return SRS_OK;
    uint32_t nc = *cap ? *cap * 2 : 8;
    void *a = srs_realloc(s->ctx, *arr, (size_t)*cap * size, (size_t)nc * size);
    if (!a) return SRS_E_NOMEM;
    *arr = a;
    *cap = nc;
    return SRS_OK;
}

static int add_element(ply_state *s, const char *p, const char *eol)
{
    const char *w, *t;
    size_t n;
    int64_t count;
    if (!next_word(&p, eol, &w, &n)) return header_fail(s, "element without a name");
    t = srs_skip_blank(p, eol);
    int st = srs_scan_int(&t, eol, &count);
    if (st == SRS_NUM_OK && srs_skip_blank(t, eol) != eol) st = SRS_NUM_BAD;
    if (st != SRS_NUM_OK || count < 0)
        return header_fail(s, "element '%.*s' has no valid count", (int)(n < 24 ? n : 24), w);
    for (uint32_t i = 0; i < s->nelems; i++)
        if (word_is(w, n, s->elems[i].name))
            return header_fail(s, "element '%.*s' declared twice", (int)n, w);
    if (grow(s, (void **)&s->elems, &s->cap_elems, s->nelems, sizeof *s->elems)) return SRS_E_NOMEM;
    ply_elem *e = &s->elems[s->nelems++];
    memset(e, 0, sizeof *e);
    e->count = (uint64_t)count;
    e->first = s->nprops;
    e->kind = word_is(w, n, "vertex") ? K_VERTEX : word_is(w, n, "face") ? K_FACE : K_OTHER;
    snprintf(e->name, sizeof e->name, "%.*s", (int)(n < 23 ? n : 23), w);
    for (char *c = e->name; *c; c++)
        if ((unsigned char)*c < 0x20 || (unsigned char)*c >= 0x7f) *c = '?';
    return SRS_OK;
}

static int prop_role(const ply_elem *e, int list, const char *w, size_t n)
{
    if (e->kind == K_VERTEX && !list) {
        if (word_is(w, n, "x")) return R_X;
        if (word_is(w, n, "y")) return R_Y;
        if (word_is(w, n, "z")) return R_Z;
    }
    if (e->kind == K_FACE && list && (word_is(w, n, "vertex_indices") || word_is(w, n, "vertex_index")))
        return R_INDICES;
    return R_SKIP;
}

/* The usual names of per-vertex and per-face attributes. */
static unsigned dropped_kind(const char *w, size_t n)
{
    static const char *const normals[] = {"nx", "ny", "nz", "normal_x", "normal_y", "normal_z", NULL};
    static const char *const uvs[] = {"u", "v", "s", "t", "texture_u", "texture_v", "texture_s",
                                      "texture_t", "texcoord", "texcoord_u", "texcoord_v", NULL};
    static const char *const colours[] = {"red", "green", "blue", "alpha", "r", "g", "b", "a",
                                          "diffuse_red", "diffuse_green", "diffuse_blue", NULL};
    for (int i = 0; normals[i]; i++) if (word_is(w, n, normals[i])) return SRS_DROPPED_NORMALS;
    for (int i = 0; uvs[i]; i++) if (word_is(w, n, uvs[i])) return SRS_DROPPED_TEXCOORDS;
    for (int i = 0; colours[i]; i++) if (word_is(w, n, colours[i])) return SRS_DROPPED_COLOURS;
    return SRS_DROPPED_OTHER;
}

static int add_property(ply_state *s, const char *p, const char *eol)
{
    const char *w;
    size_t n;
    if (s->nelems == 0) return header_fail(s, "property before any element");
    ply_elem *e = &s->elems[s->nelems - 1];
    ply_prop pr = {T_NONE, T_NONE, R_SKIP};
    if (!next_word(&p, eol, &w, &n)) return header_fail(s, "property without a type");
    int list = word_is(w, n, "list");
    if (list) {
        if (!next_word(&p, eol, &w, &n) || !is_int_type(pr.ctype = (uint8_t)parse_type(w, n)))
            return header_fail(s, "list count type must be an integer type, got '%.*s'",
                               (int)(n < 24 ? n : 24), w);
        if (!next_word(&p, eol, &w, &n)) return header_fail(s, "list without an item type");
    }
    if ((pr.type = (uint8_t)parse_type(w, n)) == T_NONE)
        return header_fail(s, "unknown property type '%.*s'", (int)(n < 24 ? n : 24), w);
    if (!next_word(&p, eol, &w, &n)) return header_fail(s, "property without a name");
    pr.role = (uint8_t)prop_role(e, list, w, n);
    if (pr.role == R_INDICES && !is_int_type(pr.type))
        return header_fail(s, "face vertex indices must have an integer type");
    for (uint32_t i = e->first; i < s->nprops; i++)
        if (pr.role != R_SKIP && s->props[i].role == pr.role)
            return header_fail(s, "property '%.*s' declared twice", (int)n, w);
    if (srs_skip_blank(p, eol) != eol) return header_fail(s, "unexpected text after the property name");
    if (pr.role == R_SKIP && e->count)
        s->dropped |= e->kind == K_OTHER ? SRS_DROPPED_OTHER : dropped_kind(w, n);
    if (grow(s, (void **)&s->props, &s->cap_props, s->nprops, sizeof *s->props)) return SRS_E_NOMEM;
    s->props[s->nprops++] = pr;
    e->nprops++;
    return SRS_OK;
}

static int parse_format(ply_state *s, const char *p, const char *eol)
{
    const char *w, *v, *x;
    size_t n, vn, xn;
    if (s->format >= 0) return header_fail(s, "format declared twice");
    if (s->nelems) return header_fail(s, "format after an element");
    if (!next_word(&p, eol, &w, &n) || !next_word(&p, eol, &v, &vn) || next_word(&p, eol, &x, &xn))
        return header_fail(s, "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
    if (!word_is(v, vn, "1.0")) return header_fail(s, "unsupported version '%.*s'", (int)(vn < 24 ? vn : 24), v);
    if (word_is(w, n, "ascii")) s->format = F_ASCII;
    else if (word_is(w, n, "binary_little_endian")) s->format = F_LE;
    else if (word_is(w, n, "binary_big_endian")) s->format = F_BE;
    else return header_fail(s, "unknown format '%.*s'", (int)(n < 24 ? n : 24), w);
    return SRS_OK;
}

static int header_line(ply_state *s, const char *p, const char *eol, int *done)
{
    const char *w;
    size_t n;
    if (!next_word(&p, eol, &w, &n)) return SRS_OK;
    if (word_is(w, n, "comment") || word_is(w, n, "obj_info")) return SRS_OK;
    if (word_is(w, n, "format")) return parse_format(s, p, eol);
    if (word_is(w, n, "element")) return add_element(s, p, eol);
    if (word_is(w, n, "property")) return add_property(s, p, eol);
    if (word_is(w, n, "end_header")) {
        *done = 1;
        return SRS_OK;
    }
    return header_fail(s, "unknown keyword '%.*s'", (int)(n < 24 ? n : 24), w);
}

static int parse_header(ply_state *s, const char *data, const char *end)
{
    const char *p = srs_next_line(data, end); /* the "ply" line was sniffed */
    int done = 0, rc = SRS_OK;
    s->format = -1;
    for (s->line = 2; p < end && !done && !rc; s->line++) {
        const char *eol = srs_line_end(p, end);
        rc = header_line(s, p, eol, &done);
        p = eol + (eol < end);
    }
    if (rc) return rc;
    if (!done) return srs_fail(s->ctx, SRS_E_PARSE, "PLY: header has no end_header line");
    if (s->format < 0) return srs_fail(s->ctx, SRS_E_PARSE, "PLY: header has no format line");
    s->body = s->p = p;
    s->end = end;
    return SRS_OK;
}

/* ---- layout checks ------------------------------------------------------ */

static const ply_elem *find_kind(const ply_state *s, int kind)
{
    for (uint32_t i = 0; i < s->nelems; i++)
        if (s->elems[i].kind == kind) return &s->elems[i];
    return NULL;
}

static int has_role(const ply_state *s, const ply_elem *e, int role)
{
    for (uint32_t i = 0; i < e->nprops; i++)
        if (s->props[e->first + i].role == role) return 1;
    return 0;
}

/* Least bytes (binary) or tokens (ascii) one row of e occupies; a face must
 * hold its three indices. */
static uint64_t row_min(const ply_state *s, const ply_elem *e)
{
    uint64_t m = 0;
    for (uint32_t i = 0; i < e->nprops; i++) {
        const ply_prop *pr = &s->props[e->first + i];
        int bin = s->format != F_ASCII;
        unsigned one = bin ? type_size[pr->ctype ? pr->ctype : pr->type] : 1;
        m += one + (pr->role == R_INDICES ? 3 * (bin ? type_size[pr->type] : 1) : 0);
    }
    return m;
}

/* Counts are refused when the body cannot hold them, before any allocation
 * (an ascii token takes at least two bytes with its separator). */
static int check_layout(ply_state *s)
{
    const ply_elem *v = find_kind(s, K_VERTEX), *f = find_kind(s, K_FACE);
    if (!v) return srs_fail(s->ctx, SRS_E_PARSE, "PLY: no element 'vertex'");
    if (!has_role(s, v, R_X) || !has_role(s, v, R_Y) || !has_role(s, v, R_Z))
        return srs_fail(s->ctx, SRS_E_PARSE, "PLY: element 'vertex' lacks a property x, y or z");
    if (!f) return srs_fail(s->ctx, SRS_E_PARSE, "PLY: no element 'face' (no faces)");
    if (!has_role(s, f, R_INDICES))
        return srs_fail(s->ctx, SRS_E_PARSE, "PLY: element 'face' has no list property vertex_indices");
    uint64_t need = 0, body = (uint64_t)(s->end - s->body);
    for (uint32_t i = 0; i < s->nelems; i++) {
        uint64_t r;
        const ply_elem *e = &s->elems[i];
        if (srs_mul_u64(e->count, row_min(s, e), &r) || srs_add_u64(need, r, &need)) need = UINT64_MAX;
    }
    uint64_t room = s->format == F_ASCII ? body / 2 + 1 : body;
    if (need > room)
        return srs_fail(s->ctx, SRS_E_PARSE,
                        "PLY: header announces %llu vertices and %llu faces, which cannot fit in "
                        "the %llu bytes of data",
                        (unsigned long long)v->count, (unsigned long long)f->count,
                        (unsigned long long)body);
    s->nv = v->count;
    return SRS_OK;
}

/* ---- binary body -------------------------------------------------------- */

static uint64_t load_uint(const uint8_t *q, unsigned n, int be)
{
    uint64_t v = 0;
    for (unsigned i = 0; i < n; i++) v |= (uint64_t)q[be ? n - 1 - i : i] << (8 * i);
    return v;
}

static double load_double(const uint8_t *q, int type, int be)
{
    uint64_t u = load_uint(q, type_size[type], be);
    switch (type) {
    case T_I8: return (double)(int8_t)(uint8_t)u;
    case T_I16: return (double)(int16_t)(uint16_t)u;
    case T_I32: return (double)(int32_t)(uint32_t)u;
    case T_F32: {
        uint32_t b = (uint32_t)u;
        float f;
        memcpy(&f, &b, sizeof f);
        return (double)f;
    }
    case T_F64: {
        double d;
        memcpy(&d, &u, sizeof d);
        return d;
    }
    default: return (double)u;
    }
}

static int64_t load_int(const uint8_t *q, int type, int be)
{
    uint64_t u = load_uint(q, type_size[type], be);
    switch (type) {
    case T_I8: return (int8_t)(uint8_t)u;
    case T_I16: return (int16_t)(uint16_t)u;
    case T_I32: return (int32_t)(uint32_t)u;
    default: return (int64_t)u;
    }
}

static int bin_need(ply_state *s, uint64_t n)
{
    if (n > (uint64_t)(s->end - s->p))
        return body_fail(s, SRS_E_PARSE, "data ends inside this row (truncated body)");
    return SRS_OK;
}

static int store_face(ply_state *s, srs_flatmesh *m, int64_t count, const int64_t *idx)
{
    if (count > 3)
        return body_fail(s, SRS_E_PARSE, "polygon with %lld vertices; only triangle meshes are supported",
                         (long long)count);
    if (count < 3) return body_fail(s, SRS_E_PARSE, "face with %lld vertices (3 needed)", (long long)count);
    for (int k = 0; k < 3; k++) {
        if (idx[k] < 0 || (uint64_t)idx[k] >= s->nv)
            return body_fail(s, SRS_E_PARSE, "vertex index %lld out of range (%llu vertices)",
                             (long long)idx[k], (unsigned long long)s->nv);
        m->tri[3 * s->row + k] = (uint32_t)idx[k];
    }
    return SRS_OK;
}

static int store_coord(ply_state *s, srs_flatmesh *m, int role, double v)
{
    if (!isfinite(v)) return body_fail(s, SRS_E_PARSE, "non-finite coordinate");
    m->pos[3 * s->row + (role - R_X)] = v;
    return SRS_OK;
}

static int bin_list(ply_state *s, srs_flatmesh *m, const ply_prop *pr, int be)
{
    int rc;
    unsigned cs = type_size[pr->ctype], is = type_size[pr->type];
    if ((rc = bin_need(s, cs))) return rc;
    int64_t count = load_int((const uint8_t *)s->p, pr->ctype, be);
    if (count < 0) return body_fail(s, SRS_E_PARSE, "negative list count %lld", (long long)count);
    if (pr->role == R_INDICES && count != 3) return store_face(s, m, count, NULL);
    s->p += cs;
    if ((uint64_t)count > (uint64_t)(s->end - s->p) / is) return bin_need(s, UINT64_MAX);
    if (pr->role == R_INDICES) {
        int64_t idx[3];
        for (int k = 0; k < 3; k++) idx[k] = load_int((const uint8_t *)s->p + k * is, pr->type, be);
        if ((rc = store_face(s, m, 3, idx))) return rc;
    }
    s->p += (uint64_t)count * is;
    return SRS_OK;
}

static int bin_row(ply_state *s, srs_flatmesh *m, const ply_elem *e, int be)
{
    int rc;
    for (uint32_t i = 0; i < e->nprops; i++) {
        const ply_prop *pr = &s->props[e->first + i];
        if (pr->ctype) {
            if ((rc = bin_list(s, m, pr, be))) return rc;
            continue;
        }
        if ((rc = bin_need(s, type_size[pr->type]))) return rc;
        if (pr->role != R_SKIP &&
            (rc = store_coord(s, m, pr->role, load_double((const uint8_t *)s->p, pr->type, be))))
            return rc;
        s->p += type_size[pr->type];
    }
    return SRS_OK;
}

/* Rows without lists have one size: skip them at once, or read the
 * coordinates at fixed offsets. */
static int bin_fixed(ply_state *s, srs_flatmesh *m, const ply_elem *e, int be)
{
    uint64_t rs = 0, off[3] = {0, 0, 0};
    int ty[3] = {T_NONE, T_NONE, T_NONE};
    for (uint32_t i = 0; i < e->nprops; i++) {
        const ply_prop *pr = &s->props[e->first + i];
        if (pr->ctype) return -1;
        if (pr->role >= R_X && pr->role <= R_Z) {
            off[pr->role - R_X] = rs;
            ty[pr->role - R_X] = pr->type;
        }
        rs += type_size[pr->type];
    }
    uint64_t total;
    if (srs_mul_u64(rs, e->count, &total) || total > (uint64_t)(s->end - s->p)) {
        s->row = rs ? (uint64_t)(s->end - s->p) / rs : 0;
        s->p += s->row * rs;
        return bin_need(s, rs);
    }
    if (e->kind == K_VERTEX) {
        const uint8_t *q = (const uint8_t *)s->p;
        for (s->row = 0; s->row < e->count; s->row++, q += rs) {
            double xyz[3] = {load_double(q + off[0], ty[0], be), load_double(q + off[1], ty[1], be),
                             load_double(q + off[2], ty[2], be)};
            if (!isfinite(xyz[0]) || !isfinite(xyz[1]) || !isfinite(xyz[2])) {
                s->p = (const char *)q;
                return body_fail(s, SRS_E_PARSE, "non-finite coordinate");
            }
            memcpy(m->pos + 3 * s->row, xyz, sizeof xyz);
        }
    }
    s->p += total;
    return SRS_OK;
}

static int bin_element(ply_state *s, srs_flatmesh *m, const ply_elem *e)
{
    int be = s->format == F_BE, rc = bin_fixed(s, m, e, be);
    if (rc >= 0) return rc;
    for (s->row = 0; s->row < e->count; s->row++)
        if ((rc = bin_row(s, m, e, be))) return rc;
    return SRS_OK;
}

/* ---- ascii body --------------------------------------------------------- */

/* The next whitespace-separated token, counting lines. */
static int next_token(ply_state *s, const char **t)
{
    const char *p = s->p;
    for (; p < s->end && (srs_is_blank(*p) || *p == '\n'); p++) s->line += *p == '\n';
    s->p = p;
    *t = p;
    if (p == s->end)
        return body_fail(s, SRS_E_PARSE, "data ends inside this row (%s)",
                         "fewer rows than the header announces");
    return SRS_OK;
}

static int token_fail(ply_state *s, int st, const char *t)
{
    char tok[32];
    return body_fail(s, srs_num_code(st), "%s '%s'", srs_num_problem(st),
                     srs_token_excerpt(tok, t, s->end));
}

static int ascii_int(ply_state *s, int64_t *v)
{
    const char *t;
    int rc = next_token(s, &t);
    if (rc) return rc;
    int st = srs_scan_int(&s->p, s->end, v);
    if (st == SRS_NUM_OK && !srs_is_token_end(s->p, s->end)) st = SRS_NUM_BAD;
    return st ? token_fail(s, st, t) : SRS_OK;
}

/* A scalar; values of skipped properties may be non-finite (normals). */
static int ascii_number(ply_state *s, double *v, int skipped)
{
    const char *t;
    int rc = next_token(s, &t);
    if (rc) return rc;
    int st = srs_scan_double(&s->ns, &s->p, s->end, v);
    if (st == SRS_NUM_OK && !srs_is_token_end(s->p, s->end)) st = SRS_NUM_BAD;
    if (st == SRS_NUM_NONFINITE && skipped) {
        while (s->p < s->end && !srs_is_token_end(s->p, s->end)) s->p++;
        return SRS_OK;
    }
    return st ? token_fail(s, st, t) : SRS_OK;
}

static int ascii_list(ply_state *s, srs_flatmesh *m, const ply_prop *pr)
{
    int64_t count, idx[3];
    double skip;
    int rc = ascii_int(s, &count);
    if (rc) return rc;
    if (count < 0) return body_fail(s, SRS_E_PARSE, "negative list count %lld", (long long)count);
    if (pr->role == R_INDICES) {
        if (count != 3) return store_face(s, m, count, NULL);
        for (int k = 0; k < 3; k++)
            if ((rc = ascii_int(s, &idx[k]))) return rc;
        return store_face(s, m, 3, idx);
    }
    for (int64_t k = 0; k < count; k++)
        if ((rc = ascii_number(s, &skip, 1))) return rc;
    return SRS_OK;
}

static int ascii_element(ply_state *s, srs_flatmesh *m, const ply_elem *e)
{
    int rc;
    for (s->row = 0; s->row < e->count; s->row++) {
        for (uint32_t i = 0; i < e->nprops; i++) {
            const ply_prop *pr = &s->props[e->first + i];
            double v;
            if (pr->ctype) rc = ascii_list(s, m, pr);
            else if ((rc = ascii_number(s, &v, pr->role == R_SKIP)) == SRS_OK && pr->role != R_SKIP) {
                /* a float property holds the float nearest the text, as
                 * in binary PLY (what our float32 writer's shortest text
                 * means); a value beyond the float range is kept */
                if (pr->type == T_F32 && fabs(v) <= FLT_MAX) v = (double)(float)v;
                rc = store_coord(s, m, pr->role, v);
            }
            if (rc) return rc;
        }
        if (!(s->row & 4095)) srs_parse_at(s->ctx, s->p, s->end);
    }
    return SRS_OK;
}

/* ---- whole file --------------------------------------------------------- */

static int parse_body(ply_state *s, srs_flatmesh *m)
{
    int rc;
    for (uint32_t i = 0; i < s->nelems; i++) {
        const ply_elem *e = s->cur = &s->elems[i];
        if (e->nprops == 0) continue; /* rows of nothing take no bytes */
        /* Only the vertex and face elements have roles that store into m. */
        rc = s->format == F_ASCII ? ascii_element(s, m, e) : bin_element(s, m, e);
        if (rc) return rc;
        srs_parse_at(s->ctx, s->p, s->end);
    }
    s->cur = NULL;
    if (s->format == F_ASCII) {
        for (; s->p < s->end && (srs_is_blank(*s->p) || *s->p == '\n'); s->p++) s->line += *s->p == '\n';
        if (s->p < s->end) return body_fail(s, SRS_E_PARSE, "data after the last element");
    } else if (s->p < s->end) {
        return body_fail(s, SRS_E_PARSE, "%llu bytes after the last element",
                         (unsigned long long)(s->end - s->p));
    }
    return SRS_OK;
}

static int ply_parse(srs_ctx *ctx, const char *data, size_t len, const srs_parse_dest *d)
{
    srs_flatmesh *out = d->m;
    const char *end = data + len;
    ply_state s;
    memset(&s, 0, sizeof s);
    s.ctx = ctx;
    int rc;
    if (len < 4 || memcmp(data, "ply", 3) != 0 || (data[3] != '\n' && data[3] != '\r'))
        rc = srs_fail(ctx, SRS_E_PARSE, "PLY: missing 'ply' magic line");
    else if (!(rc = parse_header(&s, data, end)) && !(rc = check_layout(&s)) &&
             !(rc = srs_flatmesh_alloc(ctx, "PLY", s.nv, find_kind(&s, K_FACE)->count, d))) {
        rc = parse_body(&s, out);
    }
    if (!rc) out->dropped = s.dropped;
    if (!rc) rc = srs_flatmesh_check_nonempty(ctx, "PLY", out);
    srs_numscan_done(&s.ns);
    srs_free(ctx, s.props);
    srs_free(ctx, s.elems);
    return rc;
}

/* ---- writer ------------------------------------------------------------- */

static size_t ply_header(char *buf, size_t cap, const srs_io_wfmt *f, uint64_t nv, uint64_t nf)
{
    const char *t = f->float32 ? "float" : "double";
    int n = snprintf(buf, cap,
                     "ply\nformat %s 1.0\ncomment srstream\nelement vertex %llu\n"
                     "property %s x\nproperty %s y\nproperty %s z\n"
                     "element face %llu\nproperty list uchar uint vertex_indices\nend_header\n",
                     f->binary ? "binary_little_endian" : "ascii", (unsigned long long)nv, t, t, t,
                     (unsigned long long)nf);
    return n > 0 && (size_t)n < cap ? (size_t)n : 0;
}

static char *put_le(char *p, uint64_t v, unsigned n)
{
    for (unsigned i = 0; i < n; i++) *p++ = (char)(uint8_t)(v >> (8 * i));
    return p;
}

static char *ply_vertex(char *p, const srs_io_wfmt *f, const double *xyz)
{
    if (!f->binary) {
        p = srs_put_xyz(f, p, xyz);
        *p++ = '\n';
        return p;
    }
    for (int k = 0; k < 3; k++) {
        if (f->float32) {
            float x = (float)xyz[k];
            uint32_t u;
            memcpy(&u, &x, sizeof u);
            p = put_le(p, u, 4);
        } else {
            uint64_t u;
            memcpy(&u, &xyz[k], sizeof u);
            p = put_le(p, u, 8);
        }
    }
    return p;
}

static char *ply_face(char *p, int binary, const uint32_t *t)
{
    if (!binary) return srs_put_counted_tri(p, t);
    *p++ = 3;
    for (int k = 0; k < 3; k++) p = put_le(p, t[k], 4);
    return p;
}

const srs_mesh_codec srs_codec_ply = {"PLY", ply_parse, ply_header, ply_vertex, ply_face};
