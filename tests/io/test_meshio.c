/* test_meshio.c -- OBJ/PLY/OFF parsing and writing. */
#include "io/meshio.h"
#include "testutil.h"
#include "util.h"

#include <float.h>
#include <locale.h>
#include <stdint.h>
#include <time.h>
#include <unistd.h>

#include "container/container.h"
#include "convert/export.h"
#include "measure/surfdist.h"

/* ---- helpers ------------------------------------------------------------ */

typedef struct {
    tu_membuf b;
    size_t max_write;
    int fail_after; /* fail the n-th write (0: never) */
    int writes;
} mem_sink;

static int mem_write(void *opaque, const void *data, size_t n)
{
    mem_sink *m = opaque;
    if (m->fail_after && ++m->writes >= m->fail_after) return SRS_E_IO;
    srs_sink k = tu_membuf_sink(&m->b);
    int rc = k.write(k.opaque, data, n);
    if (!rc && n > m->max_write) m->max_write = n;
    return rc;
}

static srs_sink sink_of(mem_sink *m)
{
    srs_sink s = {mem_write, m};
    return s;
}

/* An allocator that remembers its largest request. */
typedef struct {
    size_t largest;
} alloc_stats;
static void *stat_alloc(void *opaque, size_t size)
{
    alloc_stats *a = opaque;
    if (size > a->largest) a->largest = size;
    return malloc(size);
}
static void stat_free(void *opaque, void *p)
{
    (void)opaque;
    free(p);
}

static int parse_str(srs_ctx *ctx, const char *text, srs_mesh_format fmt, srs_flatmesh *m)
{
    return srs_mesh_parse(ctx, text, strlen(text), fmt, m);
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static uint64_t rnd(void) { return tu_rand(&rng_state); }

static double random_double(void)
{
    for (;;) {
        uint64_t u = rnd();
        double d;
        memcpy(&d, &u, sizeof d);
        if (isfinite(d)) return d;
    }
}

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* ---- format names and sniffing ------------------------------------------ */

static void test_format_names(void)
{
    CHECK(srs_mesh_format_from_name("a/b/x.obj") == SRS_FMT_OBJ);
    CHECK(srs_mesh_format_from_name("X.PLY") == SRS_FMT_PLY);
    CHECK(srs_mesh_format_from_name("off") == SRS_FMT_OFF);
    CHECK(srs_mesh_format_from_name(".off") == SRS_FMT_OFF);
    CHECK(srs_mesh_format_from_name("mesh.srm") == SRS_FMT_AUTO);
    CHECK(srs_mesh_format_from_name("dir.obj/file") == SRS_FMT_AUTO);
    CHECK(srs_mesh_format_from_name(NULL) == SRS_FMT_AUTO);
    const char *ply = "ply\nformat ascii 1.0\n";
    CHECK(srs_mesh_format_sniff(ply, strlen(ply)) == SRS_FMT_PLY);
    CHECK(srs_mesh_format_sniff("OFF\n3 1 0\n", 10) == SRS_FMT_OFF);
    CHECK(srs_mesh_format_sniff("# c\nCOFF\n", 9) == SRS_FMT_OFF);
    CHECK(srs_mesh_format_sniff("# c\n3 1 0\n", 10) == SRS_FMT_OFF);
    CHECK(srs_mesh_format_sniff("# made by x\nv 1 2 3\n", 20) == SRS_FMT_OBJ);
    CHECK(srs_mesh_format_sniff("mtllib a.mtl\n", 13) == SRS_FMT_OBJ);
    CHECK(srs_mesh_format_sniff("hello world\n", 12) == SRS_FMT_AUTO);
    CHECK(srs_mesh_format_sniff("", 0) == SRS_FMT_AUTO);
    CHECK(srs_mesh_format_sniff("ply", 3) == SRS_FMT_AUTO); /* no line end: not read past len */
}

/* ---- number scanning ---------------------------------------------------- */

static int scan_matches_strtod(srs_numscan *ns, const char *txt)
{
    const char *p = txt;
    double v;
    int st = srs_scan_double(ns, &p, txt + strlen(txt), &v);
    double ref = strtod(txt, NULL);
    if (st != SRS_NUM_OK || *p != '\0' || !same_bits(v, ref)) {
        printf("  scan '%s': status %d, %.17g vs strtod %.17g\n", txt, st, v, ref);
        return 0;
    }
    return 1;
}

static void test_scan_double_exact(void)
{
    srs_numscan ns = {NULL};
    static const char *fixed[] = {"0", "-0", "+1", "1.", ".5", "-.5e1", "0.1", "0.3",
                                  "123456789012345678", "9007199254740993", "9007199254740995", "18014398509481987", "1e22", "1e23",
                                  "8.5e37", "1.7976931348623157e308", "4.9406564584124654e-324",
                                  "2.2250738585072014e-308", "2.2250738585072011e-308",
                                  "0.000000000000000000000000000001", "1e-400",
                                  "12345678901234567890123", "1.00000000000000000000001",
                                  "00000000000000000000000000012.5", "3.14159265358979323846",
                                  "7.0e-10", "123.456E+2", NULL};
    int bad = 0;
    for (int i = 0; fixed[i]; i++) bad += !scan_matches_strtod(&ns, fixed[i]);
    char txt[64];
    for (int i = 0; i < 200000; i++) {
        /* Random decimal strings: 1-22 digits, a point somewhere, an exponent. */
        int nd = 1 + (int)(rnd() % 22), pt = (int)(rnd() % (unsigned)(nd + 1)), n = 0;
        if (rnd() & 1) txt[n++] = '-';
        for (int k = 0; k < nd; k++) {
            if (k == pt) txt[n++] = '.';
            txt[n++] = (char)('0' + rnd() % 10);
        }
        if (rnd() % 3) n += snprintf(txt + n, sizeof txt - (size_t)n, "e%d", (int)(rnd() % 80) - 40);
        txt[n] = '\0';
        bad += !scan_matches_strtod(&ns, txt);
        if (bad > 5) break;
    }
    /* What a 17-digit printer writes, and midpoints between neighbours. */
    for (int i = 0; i < 200000 && bad <= 5; i++) {
        double d = ldexp((double)(rnd() >> 11), (int)(rnd() % 160) - 100);
        snprintf(txt, sizeof txt, "%.*g", 15 + (int)(rnd() % 5), d);
        bad += !scan_matches_strtod(&ns, txt);
        uint64_t k = (UINT64_C(1) << 53) + (rnd() % 100000) * 2 + 1;
        snprintf(txt, sizeof txt, "%llue%d", (unsigned long long)k, (int)(rnd() % 45) - 22);
        bad += !scan_matches_strtod(&ns, txt);
    }
    CHECK(bad == 0);
    const char *p;
    double v;
    p = "nan";
    CHECK(srs_scan_double(&ns, &p, p + 3, &v) == SRS_NUM_NONFINITE);
    p = "-Infinity";
    CHECK(srs_scan_double(&ns, &p, p + 9, &v) == SRS_NUM_NONFINITE);
    p = "1e999";
    CHECK(srs_scan_double(&ns, &p, p + 5, &v) == SRS_NUM_NONFINITE);
    p = "abc";
    CHECK(srs_scan_double(&ns, &p, p + 3, &v) == SRS_NUM_BAD);
    p = "1e+";
    CHECK(srs_scan_double(&ns, &p, p + 3, &v) == SRS_NUM_BAD);
    /* The scanner stops at end even when digits follow in memory. */
    p = "12345";
    CHECK(srs_scan_double(&ns, &p, p + 2, &v) == SRS_NUM_OK && v == 12.0);
    int64_t iv;
    p = "-9223372036854775808";
    CHECK(srs_scan_int(&p, p + strlen(p), &iv) == SRS_NUM_OK && iv == INT64_MIN);
    p = "9223372036854775808";
    CHECK(srs_scan_int(&p, p + strlen(p), &iv) == SRS_NUM_RANGE);
    srs_numscan_done(&ns);
}

/* ---- small meshes in each format ---------------------------------------- */

static void check_square(const srs_flatmesh *m)
{
    CHECK(m->nv == 4 && m->nf == 2);
    if (m->nv != 4 || m->nf != 2) return;
    static const double pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0.5};
    static const uint32_t tri[6] = {0, 1, 2, 0, 2, 3};
    for (int i = 0; i < 12; i++) CHECK_MSG(m->pos[i] == pos[i], "pos[%d] = %g", i, m->pos[i]);
    for (int i = 0; i < 6; i++) CHECK_MSG(m->tri[i] == tri[i], "tri[%d] = %u", i, m->tri[i]);
}

static void test_obj_small(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m;
    const char *obj = "\xEF\xBB\xBF# comment\r\n"
                      "mtllib x.mtl\no square\ng a b\ns off\nusemtl red\n"
                      "v 0 0 0\r\n"
                      "v 1.0 0 0 1.0\n"           /* w */
                      "vt 0.5 0.5\nvn 0 0 1\nvp 0.1\n"
                      "  v\t1 1e0 0  0.1 0.2 0.3\n" /* colour values, tabs */
                      "v 0 1 .5 # trailing comment\n"
                      "\n   \n"
                      "f 1/1 2/1/1 3//1\n"
                      "f -4 -2 -1\r\n"
                      "l 1 2\n";
    CHECK(parse_str(ctx, obj, SRS_FMT_AUTO, &m) == SRS_OK);
    check_square(&m);
    srs_flatmesh_free(ctx, &m);
    /* Forward references with positive indices are valid. */
    CHECK(parse_str(ctx, "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", SRS_FMT_OBJ, &m) == SRS_OK);
    CHECK(m.nf == 1 && m.tri[2] == 2);
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_off_small(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m;
    const char *offs[] = {
        "OFF\n# comment\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0.5\n3 0 1 2\n3 0 2 3\n",
        "# headerless\n4 2 5\n\n0 0 0\n1 0 0 # c\n1 1 0\n0 1 0.5\r\n3 0 1 2 255 0 0\n3 0 2 3\n",
        "COFF 4 2 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n1 1 0 1 1 1 1\n0 1 0.5 1 1 1 1\n3 0 1 2\n3 0 2 3",
        "NOFF\n4 2\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0.5 0 0 1\n3 0 1 2\n3 0 2 3\n",
        NULL};
    for (int i = 0; offs[i]; i++) {
        int rc = parse_str(ctx, offs[i], SRS_FMT_AUTO, &m);
        CHECK_MSG(rc == SRS_OK, "case %d: %s", i, srs_ctx_message(ctx));
        check_square(&m);
        srs_flatmesh_free(ctx, &m);
    }
    CHECK(parse_str(ctx, "4OFF\n1 1 0\n", SRS_FMT_OFF, &m) == SRS_E_UNSUPPORTED);
    CHECK(parse_str(ctx, "OFF BINARY\n", SRS_FMT_OFF, &m) == SRS_E_UNSUPPORTED);
    srs_ctx_free(ctx);
}

static void test_ply_ascii_small(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m;
    const char *ply = "ply\r\nformat ascii 1.0\r\ncomment hi\r\nobj_info x\r\n"
                      "element vertex 4\r\nproperty float nx\r\nproperty double z\r\n"
                      "property uchar red\r\nproperty float x\r\nproperty int y\r\n"
                      "element edge 2\r\nproperty list uchar float w\r\nproperty int a\r\n"
                      "element face 2\r\nproperty uchar flags\r\n"
                      "property list uchar int vertex_index\r\nproperty float q\r\n"
                      "end_header\r\n"
                      "nan 0 1 0 0\n0 0 1 1 0\n0 0 1 1 1\n0 0.5 1 0 1\n"
                      "2 1.5 2.5 7\n0 9\n"
                      "1 3 0 1 2 0.5\n1 3 0 2 3 0.5\n";
    int rc = parse_str(ctx, ply, SRS_FMT_AUTO, &m);
    CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
    check_square(&m);
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* ---- binary PLY built byte by byte -------------------------------------- */

typedef struct {
    unsigned char b[4096];
    size_t n;
    int be;
} bytes;

static void put_bytes(bytes *o, const void *v, size_t k)
{
    const unsigned char *s = v;
    for (size_t i = 0; i < k; i++) o->b[o->n + i] = s[o->be ? k - 1 - i : i];
    o->n += k;
}
static void put_text(bytes *o, const char *t)
{
    memcpy(o->b + o->n, t, strlen(t));
    o->n += strlen(t);
}
/* Host is little-endian on every platform we test; the swap makes BE. */
static void put_f32(bytes *o, float v) { put_bytes(o, &v, 4); }
static void put_f64(bytes *o, double v) { put_bytes(o, &v, 8); }
static void put_i16(bytes *o, int16_t v) { put_bytes(o, &v, 2); }
static void put_u8(bytes *o, uint8_t v) { put_bytes(o, &v, 1); }
static void put_i32(bytes *o, int32_t v) { put_bytes(o, &v, 4); }
static void put_u16(bytes *o, uint16_t v) { put_bytes(o, &v, 2); }

/* The unit square with mixed types and an extra element with a list, placed
 * before the faces. With faces_list_u16 the index type is ushort. */
static size_t build_binary_ply(bytes *o, int be, int nfaces_claim, int truncate)
{
    static const double pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0.5};
    memset(o, 0, sizeof *o);
    o->be = be;
    char hdr[1024];
    snprintf(hdr, sizeof hdr,
             "ply\nformat %s 1.0\ncomment mixed types\n"
             "element vertex 4\nproperty int8 tag\nproperty float32 x\nproperty int16 junk\n"
             "property float64 y\nproperty double z\nproperty uchar alpha\n"
             "element material 2\nproperty list uint8 int32 ids\nproperty ushort k\n"
             "element face %d\nproperty list uchar uint16 vertex_indices\nproperty float s\n"
             "end_header\n",
             be ? "binary_big_endian" : "binary_little_endian", nfaces_claim);
    put_text(o, hdr);
    for (int i = 0; i < 4; i++) {
        put_u8(o, (uint8_t)(100 + i));
        put_f32(o, (float)pos[3 * i]);
        put_i16(o, -7);
        put_f64(o, pos[3 * i + 1]);
        put_f64(o, pos[3 * i + 2]);
        put_u8(o, 255);
    }
    put_u8(o, 3);
    put_i32(o, 1), put_i32(o, 2), put_i32(o, 3);
    put_u16(o, 77);
    put_u8(o, 0);
    put_u16(o, 78);
    static const uint16_t tri[6] = {0, 1, 2, 0, 2, 3};
    for (int f = 0; f < 2; f++) {
        put_u8(o, 3);
        for (int k = 0; k < 3; k++) put_u16(o, tri[3 * f + k]);
        put_f32(o, 0.25f);
    }
    o->n -= (size_t)truncate;
    return o->n;
}

static void test_ply_binary_both_endians(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    bytes o;
    srs_flatmesh m;
    for (int be = 0; be < 2; be++) {
        build_binary_ply(&o, be, 2, 0);
        int rc = srs_mesh_parse(ctx, o.b, o.n, SRS_FMT_AUTO, &m);
        CHECK_MSG(rc == SRS_OK, "be=%d: %s", be, srs_ctx_message(ctx));
        check_square(&m);
        srs_flatmesh_free(ctx, &m);
        /* A body cut short anywhere fails with a message naming the element. */
        for (int cut = 1; cut < 40; cut++) {
            build_binary_ply(&o, be, 2, cut);
            rc = srs_mesh_parse(ctx, o.b, o.n, SRS_FMT_PLY, &m);
            const char *msg = srs_ctx_message(ctx);
            CHECK_MSG(rc == SRS_E_PARSE &&
                          ((strstr(msg, "truncated") && (strstr(msg, "face") || strstr(msg, "material"))) ||
                           strstr(msg, "4 vertices and 2 faces, which cannot fit")),
                      "cut %d: rc %d %s", cut, rc, srs_ctx_message(ctx));
            CHECK(m.pos == NULL && m.tri == NULL && m.nv == 0);
        }
        /* The header claims more faces than there are. */
        build_binary_ply(&o, be, 3, 0);
        rc = srs_mesh_parse(ctx, o.b, o.n, SRS_FMT_PLY, &m);
        CHECK_MSG(rc == SRS_E_PARSE, "rc %d", rc);
        /* ... or fewer: the rest is reported as extra bytes. */
        build_binary_ply(&o, be, 1, 0);
        rc = srs_mesh_parse(ctx, o.b, o.n, SRS_FMT_PLY, &m);
        CHECK_MSG(rc == SRS_E_PARSE && strstr(srs_ctx_message(ctx), "after the last element"),
                  "%s", srs_ctx_message(ctx));
    }
    srs_ctx_free(ctx);
}

/* ---- round trips -------------------------------------------------------- */

static void make_random_mesh(srs_flatmesh *m, uint64_t nv, uint64_t nf)
{
    static const double special[] = {0.0, -0.0, DBL_MIN, -DBL_MIN, DBL_MAX, -DBL_MAX,
                                     DBL_TRUE_MIN, -DBL_TRUE_MIN, 4.9406564584124654e-320,
                                     1e-300, 1e300, 0.1, 1.0 / 3.0, 123456789.125, 1e22,
                                     1e23, 9007199254740993.0, 2.2250738585072011e-308};
    size_t ns = sizeof special / sizeof special[0];
    m->nv = nv;
    m->nf = nf;
    m->pos = malloc(nv * 3 * sizeof(double));
    m->tri = malloc(nf * 3 * sizeof(uint32_t));
    for (uint64_t i = 0; i < nv * 3; i++) {
        uint64_t kind = rnd() % 4;
        if (i < ns) m->pos[i] = special[i];
        else if (kind == 0) m->pos[i] = random_double();
        else if (kind == 1) m->pos[i] = ldexp((double)(rnd() >> 11), -53) * 2 - 1;
        else if (kind == 2) m->pos[i] = (double)(int64_t)(rnd() % 2000000) / 1000.0 - 1000.0;
        else m->pos[i] = ldexp((double)(rnd() >> 11), (int)(rnd() % 2050) - 1100);
    }
    for (uint64_t j = 0; j < nf * 3; j++) m->tri[j] = (uint32_t)(rnd() % nv);
}

static int meshes_identical(const srs_flatmesh *a, const srs_flatmesh *b)
{
    if (a->nv != b->nv || a->nf != b->nf) return 0;
    for (uint64_t i = 0; i < a->nv * 3; i++)
        if (!same_bits(a->pos[i], b->pos[i])) {
            printf("  pos[%llu]: %.17g vs %.17g\n", (unsigned long long)i, a->pos[i], b->pos[i]);
            return 0;
        }
    return memcmp(a->tri, b->tri, a->nf * 3 * sizeof(uint32_t)) == 0;
}

/* The formats that keep every bit of a double (PLY with float64 properties). */
static const struct {
    srs_mesh_write_opts o;
    const char *name;
} all_formats[] = {{{SRS_FMT_OBJ, 0, 0}, "obj"}, {{SRS_FMT_OFF, 0, 0}, "off"},
                   {{SRS_FMT_PLY, 0, 1}, "ply ascii"}, {{SRS_FMT_PLY, 1, 1}, "ply binary"}};

static void test_roundtrip_bitexact(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh src, back;
    make_random_mesh(&src, 20000, 30000);
    for (size_t f = 0; f < 4; f++) {
        mem_sink ms = {0};
        srs_mesh_writer *w;
        CHECK(srs_mesh_writer_open_opts(ctx, sink_of(&ms), &all_formats[f].o, src.nv, src.nf, &w) ==
              SRS_OK);
        /* Uneven chunks, including empty ones. */
        for (uint64_t i = 0, k = 0; i < src.nv; i += k) {
            k = rnd() % 3000;
            if (k > src.nv - i) k = src.nv - i;
            CHECK(srs_mesh_writer_vertices(w, src.pos + 3 * i, k) == SRS_OK);
        }
        for (uint64_t j = 0, k = 0; j < src.nf; j += k) {
            k = rnd() % 5000;
            if (k > src.nf - j) k = src.nf - j;
            CHECK(srs_mesh_writer_faces(w, src.tri + 3 * j, k) == SRS_OK);
        }
        CHECK(srs_mesh_writer_finish(w) == SRS_OK);
        srs_mesh_writer_free(w);
        CHECK_MSG(ms.max_write <= (256u << 10), "%s: a write of %zu bytes", all_formats[f].name,
                  ms.max_write);
        int rc = srs_mesh_parse(ctx, ms.b.data, ms.b.len, SRS_FMT_AUTO, &back);
        CHECK_MSG(rc == SRS_OK, "%s: %s", all_formats[f].name, srs_ctx_message(ctx));
        CHECK_MSG(meshes_identical(&src, &back), "%s", all_formats[f].name);
        srs_flatmesh_free(ctx, &back);
        free(ms.b.data);
    }
    free(src.pos);
    free(src.tri);
    srs_ctx_free(ctx);
}

/* The host application's locale must not change what we write or read. */
static void test_locale_independent(void)
{
    static const char *names[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "ru_RU.UTF-8", NULL};
    const char *got = NULL;
    for (int i = 0; names[i] && !got; i++) got = setlocale(LC_NUMERIC, names[i]);
    if (!got) SKIP("no locale with a decimal comma installed");
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh src, back;
    make_random_mesh(&src, 300, 300);
    mem_sink ms = {0};
    CHECK(srs_mesh_write(ctx, sink_of(&ms), SRS_FMT_OBJ, 0, &src) == SRS_OK);
    CHECK(srs_mesh_parse(ctx, ms.b.data, ms.b.len, SRS_FMT_OBJ, &back) == SRS_OK);
    CHECK(meshes_identical(&src, &back));
    setlocale(LC_NUMERIC, "C");
    srs_flatmesh_free(ctx, &back);
    free(ms.b.data);
    free(src.pos);
    free(src.tri);
    srs_ctx_free(ctx);
}

/* ---- malformed input ---------------------------------------------------- */

static const char *TRI3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

static void expect_fail(srs_ctx *ctx, srs_mesh_format fmt, const char *text, int code,
                        const char *needle, const char *needle2)
{
    srs_flatmesh m;
    srs_clear_error(ctx);
    int rc = parse_str(ctx, text, fmt, &m);
    const char *msg = srs_ctx_message(ctx);
    CHECK_MSG(rc == code && strstr(msg, needle) && (!needle2 || strstr(msg, needle2)),
              "input [%.60s]: rc %d, message '%s' (want %d, '%s')", text, rc, msg, code, needle);
    CHECK(m.pos == NULL && m.tri == NULL && m.nv == 0 && m.nf == 0);
}

static void test_malformed_obj(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    char buf[512];
    expect_fail(ctx, SRS_FMT_OBJ, "v 1 2\nf 1 1 1\n", SRS_E_PARSE, "OBJ line 1:", "2 coordinates");
    expect_fail(ctx, SRS_FMT_OBJ, "v 0 0 0\nv 1 2 x\n", SRS_E_PARSE, "OBJ line 2:", "'x'");
    expect_fail(ctx, SRS_FMT_OBJ, "v 0 0 0\nv 1 2 3.5.6\n", SRS_E_PARSE, "OBJ line 2:", "3.5.6");
    expect_fail(ctx, SRS_FMT_OBJ, "v 0 0 0\nv nan 0 0\n", SRS_E_PARSE, "OBJ line 2:", "non-finite");
    expect_fail(ctx, SRS_FMT_OBJ, "v 0 0 1e400\n", SRS_E_PARSE, "OBJ line 1:", "non-finite");
    snprintf(buf, sizeof buf, "%sf 0 1 2\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", "index 0");
    snprintf(buf, sizeof buf, "%s# c\nf 1 2 9\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE,
                "OBJ line 5: face index 9 out of range (3 vertices)", NULL);
    snprintf(buf, sizeof buf, "%sf -1 -2 -4\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", "-4 out of range");
    snprintf(buf, sizeof buf, "%sv 1 1 0\nf 1 2 3 4\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE,
                "OBJ line 5: polygon with 4 vertices; only triangle meshes are supported", NULL);
    snprintf(buf, sizeof buf, "%sf 1 2\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", "2 vertices");
    snprintf(buf, sizeof buf, "%sf 1 2 3x\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", "3x");
    snprintf(buf, sizeof buf, "%sf 1/2/3/4 2 3\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", NULL);
    snprintf(buf, sizeof buf, "%sf 1 2 99999999999999999999\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", "out of range");
    expect_fail(ctx, SRS_FMT_OBJ, TRI3, SRS_E_PARSE, "no faces", NULL);
    expect_fail(ctx, SRS_FMT_OBJ, "", SRS_E_PARSE, "no faces", NULL);
    expect_fail(ctx, SRS_FMT_AUTO, "", SRS_E_PARSE, "empty", NULL);
    snprintf(buf, sizeof buf, "%shello world\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_PARSE, "OBJ line 4:", "unknown statement 'hello'");
    expect_fail(ctx, SRS_FMT_OBJ, "v\n", SRS_E_PARSE, "OBJ line 1:", "0 coordinates");
    expect_fail(ctx, SRS_FMT_AUTO, "\x01\x02\x03 binary junk", SRS_E_PARSE, "not recognised", NULL);
    /* Limits: more vertices than allowed. */
    srs_limits lim = srs_ctx_limits(ctx);
    lim.max_vertices = 2;
    srs_ctx_set_limits(ctx, &lim);
    snprintf(buf, sizeof buf, "%sf 1 2 3\n", TRI3);
    expect_fail(ctx, SRS_FMT_OBJ, buf, SRS_E_LIMIT, "max_vertices", NULL);
    srs_ctx_free(ctx);
}

static void test_malformed_off(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n1000000000000 1 0\n0 0 0\n", SRS_E_PARSE, "OFF line 2:",
                "announces 1000000000000 vertices");
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n", SRS_E_PARSE,
                "ends after 2 of 3 vertices", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0 0 0\n1.0 0.0\n0 1 0\n3 0 1 2\n", SRS_E_PARSE,
                "OFF line 4:", "2 coordinates");
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 inf\n3 0 1 2\n", SRS_E_PARSE,
                "OFF line 5:", "non-finite");
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2 3\n", SRS_E_PARSE,
                "OFF line 7: polygon with 4 vertices", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", SRS_E_PARSE,
                "OFF line 6: face index 3 out of range (3 vertices)", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", SRS_E_PARSE,
                "OFF line 6:", "-1 out of range");
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n",
                SRS_E_PARSE, "OFF line 7: data after the last face", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", SRS_E_PARSE, "no faces", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 x 0\n", SRS_E_PARSE, "OFF line 2:", "'x'");
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n", SRS_E_PARSE, "before the counts", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "", SRS_E_PARSE, "empty", NULL);
    expect_fail(ctx, SRS_FMT_OFF, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 zz\n", SRS_E_PARSE,
                "OFF line 6:", "'zz'");
    srs_ctx_free(ctx);
}

static void test_malformed_ply(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    const char *h = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                    "end_header\n";
    char buf[1024];
    snprintf(buf, sizeof buf, "%s0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", h);
    srs_flatmesh m;
    CHECK(parse_str(ctx, buf, SRS_FMT_PLY, &m) == SRS_OK && m.nf == 1);
    srs_flatmesh_free(ctx, &m);
    snprintf(buf, sizeof buf, "%s0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", h);
    expect_fail(ctx, SRS_FMT_PLY, buf, SRS_E_PARSE, "line 13 (face 0)", "index 7 out of range");
    snprintf(buf, sizeof buf, "%s0 0 0\n1 0 0\n0 1 0\n4 0 1 2 2\n", h);
    expect_fail(ctx, SRS_FMT_PLY, buf, SRS_E_PARSE, "(face 0)", "polygon with 4 vertices");
    snprintf(buf, sizeof buf, "%s0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", h);
    expect_fail(ctx, SRS_FMT_PLY, buf, SRS_E_PARSE, "line 11 (vertex 1)", "'x'");
    snprintf(buf, sizeof buf, "%s0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n0.0000 1.0000 0.0000\n", h);
    expect_fail(ctx, SRS_FMT_PLY, buf, SRS_E_PARSE, "(face 0)", "ends");
    snprintf(buf, sizeof buf, "%s0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n9\n", h);
    expect_fail(ctx, SRS_FMT_PLY, buf, SRS_E_PARSE, "line 14", "after the last element");
    expect_fail(ctx, SRS_FMT_PLY,
                "ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\n"
                "property float y\nproperty float z\nelement face 1\n"
                "property list uchar int vertex_indices\nend_header\n0 0 0\n",
                SRS_E_PARSE, "1000000000000 vertices", "cannot fit");
    expect_fail(ctx, SRS_FMT_PLY,
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                "element face 1\nproperty list uchar int vertex_indices\nend_header\n",
                SRS_E_PARSE, "x, y or z", NULL);
    expect_fail(ctx, SRS_FMT_PLY,
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
                "end_header\n0 0 0\n1 0 0\n0 1 0\n",
                SRS_E_PARSE, "no faces", NULL);
    expect_fail(ctx, SRS_FMT_PLY, "ply\nformat ascii 2.0\n", SRS_E_PARSE, "header line 2", "version");
    expect_fail(ctx, SRS_FMT_PLY, "ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\n",
                SRS_E_PARSE, "header line 4", "'quad'");
    expect_fail(ctx, SRS_FMT_PLY, "ply\nformat ascii 1.0\nelement vertex 3\n", SRS_E_PARSE,
                "end_header", NULL);
    expect_fail(ctx, SRS_FMT_PLY, "ply\nformat ascii 1.0\nelement vertex -3\n", SRS_E_PARSE,
                "header line 3", "count");
    expect_fail(ctx, SRS_FMT_PLY, "plyx\n", SRS_E_PARSE, "magic", NULL);
    expect_fail(ctx, SRS_FMT_PLY,
                "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                "property float y\nproperty float z\nelement face 1\n"
                "property list float int vertex_indices\nend_header\n",
                SRS_E_PARSE, "header line 8", "integer type");
    srs_ctx_free(ctx);
}

/* A header claiming 10^12 vertices in a small file fails before allocating. */
static void test_huge_counts_do_not_allocate(void)
{
    alloc_stats st = {0};
    srs_allocator a = {stat_alloc, stat_free, &st};
    srs_ctx *ctx = srs_ctx_create(&a);
    srs_flatmesh m;
    static const char *inputs[] = {
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1000000000000\n"
        "property list uchar int vertex_indices\nend_header\n0123456789abcdef",
        "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement junk 18446744073709551615\n"
        "property double q\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n0123456789abcdef",
        "OFF\n1000000000 2000000000 0\n0 0 0\n",
        "OFF\n18446744073709551615 1 0\n0 0 0\n",
        NULL};
    for (int i = 0; inputs[i]; i++) {
        st.largest = 0;
        int rc = srs_mesh_parse(ctx, inputs[i], strlen(inputs[i]), SRS_FMT_AUTO, &m);
        CHECK_MSG(rc == SRS_E_PARSE, "case %d: rc %d %s", i, rc, srs_ctx_message(ctx));
        CHECK_MSG(st.largest < 4096, "case %d allocated %zu bytes", i, st.largest);
    }
    srs_ctx_free(ctx);
}

/* Random corruptions of valid files: any outcome but a crash or a read past
 * the end (the sanitizer build checks that), and errors carry a message. */
static void test_fuzz_smoke(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh src, m;
    make_random_mesh(&src, 12, 20);
    for (size_t f = 0; f < 4; f++) {
        mem_sink ms = {0};
        CHECK(srs_mesh_write_with(ctx, sink_of(&ms), &all_formats[f].o, &src) == SRS_OK);
        for (int it = 0; it < 4000; it++) {
            size_t n = ms.b.len;
            char *b = malloc(n); /* exact size so ASan sees any overread */
            memcpy(b, ms.b.data, n);
            int edits = 1 + (int)(rnd() % 4);
            for (int e = 0; e < edits; e++) {
                size_t at = (size_t)(rnd() % n);
                static const char pool[] = "0123456789-+.eE \n\r#/ \x00\xff" "abcfvOFFply";
                b[at] = (rnd() & 1) ? (char)rnd() : pool[rnd() % (sizeof pool - 1)];
            }
            size_t len = (rnd() % 4 == 0) ? (size_t)(rnd() % n) : n;
            srs_clear_error(ctx);
            int rc = srs_mesh_parse(ctx, b, len, SRS_FMT_AUTO, &m);
            if (rc == SRS_OK) {
                for (uint64_t j = 0; j < m.nf * 3; j++) CHECK(m.tri[j] < m.nv);
                srs_flatmesh_free(ctx, &m);
            } else {
                CHECK(srs_ctx_message(ctx)[0] != '\0');
                CHECK(m.pos == NULL && m.tri == NULL);
            }
            free(b);
        }
        free(ms.b.data);
    }
    free(src.pos);
    free(src.tri);
    srs_ctx_free(ctx);
}

/* ---- writer misuse ------------------------------------------------------ */

static void test_writer_misuse(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    mem_sink ms = {0};
    srs_mesh_writer *w;
    double v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t t[3] = {0, 1, 2}, bad[3] = {0, 1, 3};
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_OBJ, 1, 3, 1, &w) == SRS_E_ARG && !w);
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_AUTO, 0, 3, 1, &w) == SRS_E_ARG);
    /* faces before the vertices */
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_OFF, 0, 3, 1, &w) == SRS_OK);
    CHECK(srs_mesh_writer_vertices(w, v, 2) == SRS_OK);
    CHECK(srs_mesh_writer_faces(w, t, 1) == SRS_E_ARG);
    CHECK(srs_mesh_writer_vertices(w, v, 1) == SRS_E_ARG); /* sticky */
    srs_mesh_writer_free(w);
    /* index out of range, too many vertices, too few faces, non-finite */
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_PLY, 1, 3, 1, &w) == SRS_OK);
    CHECK(srs_mesh_writer_vertices(w, v, 3) == SRS_OK);
    CHECK(srs_mesh_writer_faces(w, bad, 1) == SRS_E_ARG);
    srs_mesh_writer_free(w);
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_PLY, 0, 2, 1, &w) == SRS_OK);
    CHECK(srs_mesh_writer_vertices(w, v, 3) == SRS_E_ARG);
    srs_mesh_writer_free(w);
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_OBJ, 0, 3, 2, &w) == SRS_OK);
    CHECK(srs_mesh_writer_vertices(w, v, 3) == SRS_OK);
    CHECK(srs_mesh_writer_faces(w, t, 1) == SRS_OK);
    CHECK(srs_mesh_writer_finish(w) == SRS_E_ARG);
    srs_mesh_writer_free(w);
    v[4] = NAN;
    CHECK(srs_mesh_writer_open(ctx, sink_of(&ms), SRS_FMT_OBJ, 0, 3, 1, &w) == SRS_OK);
    CHECK(srs_mesh_writer_vertices(w, v, 3) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "vertex 1") != NULL);
    srs_mesh_writer_free(w);
    /* a failing sink is reported */
    mem_sink failing = {0};
    failing.fail_after = 1;
    v[4] = 0;
    CHECK(srs_mesh_writer_open(ctx, sink_of(&failing), SRS_FMT_OBJ, 0, 3, 1, &w) == SRS_OK);
    CHECK(srs_mesh_writer_vertices(w, v, 3) == SRS_OK);
    CHECK(srs_mesh_writer_faces(w, t, 1) == SRS_OK);
    CHECK(srs_mesh_writer_finish(w) == SRS_E_IO);
    srs_mesh_writer_free(w);
    srs_mesh_writer_free(NULL);
    free(ms.b.data);
    free(failing.b.data);
    srs_ctx_free(ctx);
}

/* ---- real files --------------------------------------------------------- */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void check_real(const char *file, uint64_t nv, uint64_t nf)
{
    char path[512];
    if (!test_data_path(path, sizeof path, file)) SKIP("../shared/data not found (set SRS_DATA)");
    size_t len;
    unsigned char *data = tu_read_file(path, &len);
    if (!data) SKIP("%s not readable", path);
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m, back;
    double t0 = now_s();
    int rc = srs_mesh_parse(ctx, data, len, srs_mesh_format_from_name(file), &m);
    double t1 = now_s();
    CHECK_MSG(rc == SRS_OK, "%s: %s", file, srs_ctx_message(ctx));
    CHECK_MSG(m.nv == nv && m.nf == nf, "%s: %llu/%llu", file, (unsigned long long)m.nv,
              (unsigned long long)m.nf);
    printf("  %s: %llu vertices, %llu faces parsed in %.1f ms (%.1f M vertices/s)\n", file,
           (unsigned long long)m.nv, (unsigned long long)m.nf, 1e3 * (t1 - t0),
           (double)m.nv / (t1 - t0) / 1e6);
    for (uint64_t j = 0; j < m.nf * 3 && rc == SRS_OK; j++) CHECK(m.tri[j] < m.nv);
    /* Every format gives back the same mesh. */
    for (size_t f = 0; f < 4 && rc == SRS_OK; f++) {
        mem_sink ms = {0};
        CHECK(srs_mesh_write_with(ctx, sink_of(&ms), &all_formats[f].o, &m) == SRS_OK);
        CHECK(srs_mesh_parse(ctx, ms.b.data, ms.b.len, SRS_FMT_AUTO, &back) == SRS_OK);
        CHECK_MSG(meshes_identical(&m, &back), "%s via %s", file, all_formats[f].name);
        srs_flatmesh_free(ctx, &back);
        free(ms.b.data);
    }
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
    free(data);
}

static void test_real_bunny_off(void) { check_real("bunny-octa6.off", 16386, 32768); }
static void test_real_bunny_obj(void) { check_real("bunny-disk3.obj", 16065, 32000); }

/* ---- shortest text, float32 PLY, other readers ---------------------------- */

/* Significant digits of a number we printed ("-0.00125" -> 3, "1e20" -> 1). */
static int sig_digits(const char *t, size_t n)
{
    char d[64];
    int k = 0;
    for (size_t i = 0; i < n && t[i] != 'e'; i++)
        if (t[i] >= '0' && t[i] <= '9' && k < 63) d[k++] = t[i];
    int a = 0;
    while (a < k && d[a] == '0') a++;
    while (k > a && d[k - 1] == '0') k--;
    return k > a ? k - a : 1;
}

/* The fewest %.Ng digits that strtod (strtof) reads back to v. */
static int fewest_digits(double v, int is_float)
{
    char b[64];
    for (int k = 1; k < 17; k++) {
        snprintf(b, sizeof b, "%.*g", k, v);
        if (is_float ? strtof(b, NULL) == (float)v : same_bits(strtod(b, NULL), v)) return k;
    }
    return 17;
}

static size_t put_one(char *b, double v, int is_float)
{
    srs_numscan ns = {0};
    char *e = is_float ? srs_put_float(&ns, b, (float)v) : srs_put_double(&ns, b, v);
    srs_numscan_done(&ns);
    *e = '\0';
    return (size_t)(e - b);
}

static void test_shortest_text(void)
{
    static const struct {
        double v;
        const char *text;
    } known[] = {{0.125791, "0.125791"}, {0.1, "0.1"}, {-0.0, "-0"}, {0.0, "0"}, {1.0, "1"},
                 {100, "100"}, {1e16, "1e16"}, {123456, "123456"}, {1.0 / 3.0, "0.3333333333333333"},
                 {DBL_MAX, "1.7976931348623157e308"}, {DBL_TRUE_MIN, "5e-324"},
                 {DBL_MIN, "2.2250738585072014e-308"}, {-1.5e-7, "-1.5e-7"}, {0.001, "1e-3"}, {0.01, "0.01"}, {0.125, "0.125"},
                 {9007199254740993.0, "9007199254740992"}, {5e-5, "5e-5"}, {2.5e-4, "2.5e-4"}, {-1234.5, "-1234.5"}};
    char b[64];
    for (size_t i = 0; i < sizeof known / sizeof known[0]; i++) {
        put_one(b, known[i].v, 0);
        CHECK_MSG(!strcmp(b, known[i].text), "%.17g: '%s', want '%s'", known[i].v, b, known[i].text);
    }
    CHECK(put_one(b, 0.1, 1) && !strcmp(b, "0.1"));
    CHECK(put_one(b, 16777217.0, 1) && !strcmp(b, "16777216"));
    CHECK(put_one(b, 1e-45, 1) && !strcmp(b, "1e-45")); /* the smallest subnormal float */
    CHECK(put_one(b, FLT_MAX, 1) && !strcmp(b, "3.4028235e38"));
    /* random values of every kind: reads back exactly, with the fewest digits */
    int longer = 0, n = 0;
    for (int i = 0; i < 120000; i++) {
        int kind = i % 6, is_float = kind >= 4;
        double v = kind == 0 ? random_double()
                 : kind == 1 ? ldexp((double)(rnd() >> 11), (int)(rnd() % 2150) - 1120)
                 : kind == 2 ? (double)(int64_t)(rnd() % 2000001) / 1e6 - 1.0
                 : kind == 3 ? ldexp((double)(rnd() >> 11), -53) * 2 - 1
                 : kind == 4 ? (double)(float)ldexp((double)(rnd() >> 40), (int)(rnd() % 280) - 160)
                             : (double)(float)random_double();
        if (!isfinite(v) || (is_float && !isfinite((float)v))) continue;
        if (rnd() & 1) v = -v;
        size_t len = put_one(b, v, is_float);
        double r = strtod(b, NULL);
        int exact = is_float ? strtof(b, NULL) == (float)v && signbit(r) == signbit(v) : same_bits(r, v);
        CHECK_MSG(exact, "%s %.17g printed '%s'", is_float ? "float" : "double", v, b);
        if (!exact) break;
        int got = sig_digits(b, len), want = fewest_digits(v, is_float);
        CHECK_MSG(got <= want, "%.17g: '%s' has %d digits, %d suffice", v, b, got, want);
        longer += got > want;
        n++;
    }
    CHECK_MSG(n > 100000 && longer == 0, "%d values, %d longer than needed", n, longer);
}

/* Times the text writer on 1 M vertices: shortest text against %.17g (the
 * former writer), printed, not asserted. */
static void test_shortest_speed(void)
{
    enum { NV = 1000000 };
    double *x = malloc(3 * NV * sizeof *x);
    char *buf = malloc(64 * 3);
    for (int i = 0; i < 3 * NV; i++) x[i] = i % 2 ? random_double() : (double)(rnd() % 2000001) / 1e6;
    srs_numscan ns = {0};
    size_t size[2] = {0, 0};
    double t[2];
    for (int pass = 0; pass < 2; pass++) {
        clock_t c0 = clock();
        for (int i = 0; i < 3 * NV; i++) {
            char *e = pass ? srs_put_double(&ns, buf, x[i]) : buf + snprintf(buf, 64, "%.17g", x[i]);
            size[pass] += (size_t)(e - buf) + 1;
        }
        t[pass] = (double)(clock() - c0) / CLOCKS_PER_SEC;
    }
    srs_numscan_done(&ns);
    printf("  1 M vertices (half full-precision, half 6-decimal values): %%.17g %.3f s CPU, %.1f MB; "
           "shortest %.3f s CPU, %.1f MB\n", t[0], size[0] / 1e6, t[1], size[1] / 1e6);
    CHECK(size[1] < size[0]);
    free(x);
    free(buf);
}

static int contains(const tu_membuf *b, const char *text)
{
    return b->len && memmem(b->data, b->len, text, strlen(text)) != NULL;
}

static void test_ply_float32(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh src = {0}, back;
    make_random_mesh(&src, 3000, 5000);
    for (uint64_t i = 0; i < 3 * src.nv; i++) src.pos[i] = ldexp((double)(rnd() >> 11) - 0x1p52, -(int)(rnd() % 60));
    src.pos[0] = 0.1;
    src.pos[1] = -0.0;
    for (int binary = 0; binary < 2; binary++) {
        mem_sink ms = {0};
        CHECK(srs_mesh_write(ctx, sink_of(&ms), SRS_FMT_PLY, binary, &src) == SRS_OK);
        CHECK(contains(&ms.b, "property float x\nproperty float y\nproperty float z\n"));
        CHECK(srs_mesh_parse(ctx, ms.b.data, ms.b.len, SRS_FMT_PLY, &back) == SRS_OK);
        int same = back.nv == src.nv && back.nf == src.nf &&
                   !memcmp(back.tri, src.tri, src.nf * 3 * sizeof(uint32_t));
        for (uint64_t i = 0; same && i < 3 * src.nv; i++)
            same = back.pos[i] == (double)(float)src.pos[i] && signbit(back.pos[i]) == signbit(src.pos[i]);
        CHECK_MSG(same, "%s float32 PLY does not read back as the floats", binary ? "binary" : "ascii");
        if (!binary) CHECK(contains(&ms.b, "end_header\n0.1 -0 "));
        if (binary) CHECK(ms.b.len < 3000 * 12 + 5000 * 13 + 300);
        srs_flatmesh_free(ctx, &back);
        /* float64 on request: every bit */
        srs_mesh_write_opts o;
        srs_mesh_write_defaults(&o, SRS_FMT_PLY, binary);
        o.ply_float64 = 1;
        ms.b.len = 0;
        CHECK(srs_mesh_write_with(ctx, sink_of(&ms), &o, &src) == SRS_OK);
        CHECK(contains(&ms.b, "property double x\n"));
        CHECK(srs_mesh_parse(ctx, ms.b.data, ms.b.len, SRS_FMT_PLY, &back) == SRS_OK);
        CHECK(meshes_identical(&src, &back));
        srs_flatmesh_free(ctx, &back);
        free(ms.b.data);
    }
    /* beyond the float32 range: refused, and says what to do */
    src.pos[7] = 1e39;
    mem_sink ms = {0};
    CHECK(srs_mesh_write(ctx, sink_of(&ms), SRS_FMT_PLY, 1, &src) == SRS_E_ARG);
    CHECK_MSG(strstr(srs_ctx_message(ctx), "vertex 2 has a coordinate beyond the float32 range; write float64 PLY"),
              "%s", srs_ctx_message(ctx));
    free(ms.b.data);
    free(src.pos);
    free(src.tri);
    srs_ctx_free(ctx);
}

static const char *g_argv0;

/* A generated semi-regular mesh (gen's default base, 3 levels) as a flat mesh. */
static int gen_flat(srs_ctx *ctx, srs_flatmesh *m)
{
    srs_gen_params p;
    tu_gen_params(&p, "octahedron", 3);
    tu_membuf srm = {0};
    int rc = srs_gen_write(ctx, &p, tu_membuf_sink(&srm));
    srs_file *f = rc ? NULL : tu_open_membuf(ctx, &srm);
    rc = f ? srs_file_flatmesh(ctx, f, 3, m) : -1;
    srs_file_close(f);
    tu_membuf_free(&srm);
    return rc;
}

/* Draco's encoder (Debian's draco_encoder) takes our PLY, binary and ASCII:
 * it wants float32 or int32 coordinates; OpenMesh's readers take every
 * format we write. */
static void test_other_readers(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m = {0};
    CHECK_MSG(gen_flat(ctx, &m) == 0, "%s", srs_ctx_message(ctx));
    int have_draco = system("command -v draco_encoder >/dev/null 2>&1") == 0;
    char oracle[1024] = "";
    const char *slash = g_argv0 ? strrchr(g_argv0, '/') : NULL;
    if (slash) snprintf(oracle, sizeof oracle, "%.*s/oracle_openmesh", (int)(slash - g_argv0), g_argv0);
    int have_om = slash && access(oracle, X_OK) == 0;
    static const struct {
        srs_mesh_format fmt;
        int binary;
        const char *suffix;
    } outs[] = {{SRS_FMT_PLY, 1, ".ply"}, {SRS_FMT_PLY, 0, ".ply"}, {SRS_FMT_OBJ, 0, ".obj"}, {SRS_FMT_OFF, 0, ".off"}};
    for (size_t i = 0; i < sizeof outs / sizeof outs[0] && m.nv; i++) {
        tu_membuf b = {0};
        CHECK(srs_mesh_write(ctx, tu_membuf_sink(&b), outs[i].fmt, outs[i].binary, &m) == SRS_OK);
        char *path = tu_write_temp(b.data, b.len, outs[i].suffix), cmd[3000];
        CHECK(path != NULL);
        if (path && have_draco && outs[i].fmt == SRS_FMT_PLY) {
            snprintf(cmd, sizeof cmd, "draco_encoder -i '%s' -o '%s.drc' >'%s.log' 2>&1", path, path, path);
            CHECK_MSG(system(cmd) == 0, "draco_encoder refuses our %s PLY (%s.log)", outs[i].binary ? "binary" : "ascii", path);
            snprintf(cmd, sizeof cmd, "%s.drc", path);
            remove(cmd);
            snprintf(cmd, sizeof cmd, "%s.log", path);
            remove(cmd);
        }
        if (path && have_om) {
            snprintf(cmd, sizeof cmd, "'%s' --count '%s'", oracle, path);
            FILE *p = popen(cmd, "r");
            unsigned long long nv = 0, nf = 0;
            int got = p ? fscanf(p, "%llu %llu", &nv, &nf) : 0;
            int st = p ? pclose(p) : -1;
            CHECK_MSG(got == 2 && st == 0 && nv == m.nv && nf == m.nf, "OpenMesh read %s (%s%s): %llu %llu",
                      path, outs[i].suffix, outs[i].binary ? " binary" : "", nv, nf);
        }
        if (path) remove(path);
        free(path);
        tu_membuf_free(&b);
    }
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
    if (!have_draco) SKIP("draco_encoder not found (Debian package draco; make test installs it)");
    if (!have_om) SKIP("%s not built (make oracles)", oracle[0] ? oracle : "oracle_openmesh");
}

/* ---- what the readers skip ---------------------------------------------- */

static unsigned dropped_of(const char *text, srs_mesh_format fmt)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_flatmesh m;
    int rc = parse_str(ctx, text, fmt, &m);
    CHECK_MSG(rc == SRS_OK, "%s", srs_ctx_message(ctx));
    unsigned d = rc ? 0xffu : m.dropped;
    srs_flatmesh_free(ctx, &m);
    srs_ctx_free(ctx);
    return d;
}

static void test_dropped(void)
{
    const char *tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    CHECK(dropped_of(tri, SRS_FMT_OBJ) == 0);
    CHECK(dropped_of("o a\ng b\ns 1\nmtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", SRS_FMT_OBJ) == 0);
    CHECK(dropped_of("vn 0 0 1\nvt 0 0\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1 2/1/1 3/1/1\n", SRS_FMT_OBJ) ==
          (SRS_DROPPED_NORMALS | SRS_DROPPED_TEXCOORDS));
    CHECK(dropped_of("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", SRS_FMT_OBJ) == SRS_DROPPED_COLOURS);
    CHECK(dropped_of("v 0 0 0 1\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n", SRS_FMT_OBJ) == SRS_DROPPED_OTHER);
    CHECK(dropped_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", SRS_FMT_OFF) == 0);
    CHECK(dropped_of("COFF\n3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n", SRS_FMT_OFF) ==
          SRS_DROPPED_COLOURS);
    CHECK(dropped_of("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", SRS_FMT_OFF) ==
          SRS_DROPPED_NORMALS);
    CHECK(dropped_of("STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n", SRS_FMT_OFF) ==
          SRS_DROPPED_TEXCOORDS);
    CHECK(dropped_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n", SRS_FMT_OFF) == SRS_DROPPED_COLOURS);
    const char *ply_head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\n";
    char buf[1024];
    snprintf(buf, sizeof buf, "%selement face 1\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ply_head);
    CHECK(dropped_of(buf, SRS_FMT_PLY) == 0);
    snprintf(buf, sizeof buf, "%sproperty float nx\nproperty float ny\nproperty float nz\nproperty float u\n"
             "property float v\nproperty uchar red\nproperty float quality\n"
             "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0 0 0 1 0 0 9 1\n1 0 0 0 0 1 1 0 9 1\n0 1 0 0 0 1 0 1 9 1\n3 0 1 2\n", ply_head);
    CHECK(dropped_of(buf, SRS_FMT_PLY) ==
          (SRS_DROPPED_NORMALS | SRS_DROPPED_TEXCOORDS | SRS_DROPPED_COLOURS | SRS_DROPPED_OTHER));
    /* an element with no rows holds nothing to lose */
    snprintf(buf, sizeof buf, "%selement face 1\nproperty list uchar int vertex_indices\nelement edge 0\n"
             "property int vertex1\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ply_head);
    CHECK(dropped_of(buf, SRS_FMT_PLY) == 0);
}

int main(int argc, char **argv)
{
    (void)argc;
    g_argv0 = argv[0];
    RUN(test_shortest_text);
    RUN(test_shortest_speed);
    RUN(test_ply_float32);
    RUN(test_other_readers);
    RUN(test_format_names);
    RUN(test_dropped);
    RUN(test_scan_double_exact);
    RUN(test_obj_small);
    RUN(test_off_small);
    RUN(test_ply_ascii_small);
    RUN(test_ply_binary_both_endians);
    RUN(test_roundtrip_bitexact);
    RUN(test_locale_independent);
    RUN(test_malformed_obj);
    RUN(test_malformed_off);
    RUN(test_malformed_ply);
    RUN(test_huge_counts_do_not_allocate);
    RUN(test_fuzz_smoke);
    RUN(test_writer_misuse);
    RUN(test_real_bunny_off);
    RUN(test_real_bunny_obj);
    return test_summary();
}
