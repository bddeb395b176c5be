/* api_reader.c -- opened containers (srs_reader: summary, walk), format
 * sniffing and text meshes in memory (srstream.h, "Front-end building
 * blocks"). */
#include "api/api_io.h"
#include "container/container_fmt.h"
#include "convert/export.h"
#include "convert/import.h"
#include "mesh/canonical.h"
#include "convert/gen.h"
#include "mesh/patchorder.h"
#include "pass/transform.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

_Static_assert(sizeof(((srs_file_summary *)0)->level) / sizeof(((srs_file_summary *)0)->level[0]) ==
                   SRS_CONTAINER_MAX_LEVELS + 1,
               "one summary entry per possible level");

/* ---- summary ---------------------------------------------------------------- */

static void copy_meta(const srs_file *f, const char *key, char *dst, size_t cap)
{
    const char *v = srs_file_meta(f, key);
    snprintf(dst, cap, "%s", v ? v : "");
}

void srs_api_summarize(const srs_file *f, int verified, srs_file_summary *s)
{
    const srs_basemesh *m = srs_file_mesh(f);
    const srs_container_desc *d = srs_file_desc(f);
    srs_file_stats st;
    srs_file_stats_get(f, &st);
    memset(s, 0, sizeof *s);
    s->kind = d->kind;
    s->scalar = d->scalar;
    s->levels = d->levels;
    s->version_major = st.version_major;
    s->version_minor = st.version_minor;
    s->base_vertices = m->nv;
    s->base_edges = m->ne;
    s->base_faces = m->nf;
    s->genus = m->genus;
    s->boundary_loops = m->boundary_loops;
    s->components = m->components;
    s->max_valence = m->max_valence;
    s->vertices = st.vertices;
    s->faces = (uint64_t)m->nf << (2 * d->levels);
    s->file_bytes = st.file_bytes;
    s->raw_bytes = st.raw_bytes;
    s->stored_bytes = st.stored_bytes;
    s->zstd_level = d->zstd_level;
    s->has_orig_index = srs_file_has_orig_index(f);
    s->spooled = st.spooled;
    s->verified = verified;
    copy_meta(f, "producer", s->producer, sizeof s->producer);
    copy_meta(f, "hierarchy", s->hierarchy, sizeof s->hierarchy);
    for (uint32_t v = 0; v < m->nv; v++) s->valence_histogram[m->valence[v] < 16 ? m->valence[v] : 16]++;
    s->orig_index_bytes = st.orig_width;
    s->level[0].records = m->nv;
    for (unsigned l = 1; l <= d->levels && l <= SRS_CONTAINER_MAX_LEVELS; l++) {
        const srs_level_stats *ls = &st.level[l];
        s->level[l].records = ls->records;
        s->level[l].blocks = ls->blocks;
        s->level[l].faces_per_block = ls->faces_per_block;
        s->level[l].raw_bytes = ls->raw_bytes;
        s->level[l].stored_bytes = ls->stored_bytes;
    }
}

/* ---- readers ---------------------------------------------------------------- */

int srs_reader_open(srs_ctx *ctx, const srs_input *in, srs_reader **out)
{
    if (!ctx) return SRS_E_ARG;
    if (!out) return srs_api_null(ctx, "reader pointer");
    *out = NULL;
    int rc = srs_api_begin_in(ctx, in);
    if (rc) return rc;
    srs_reader *r = srs_malloc(ctx, sizeof *r);
    if (!r) return SRS_E_NOMEM;
    memset(r, 0, sizeof *r);
    r->ctx = ctx;
    r->in = *in;
    if ((rc = srs_in_open_file(ctx, in, NULL, &r->f))) {
        srs_free(ctx, r);
        return rc;
    }
    struct stat st;
    int nomap = (in->flags & SRS_INPUT_NO_MAP) != 0;
    r->reopen = !nomap && (in->type == SRS_INPUT_PATH ||
                           (in->type == SRS_INPUT_FD && fstat(in->fd, &st) == 0 && S_ISREG(st.st_mode)));
    /* what is not reopened is read from a copy (a pipe's spool included) */
    r->copied = srs_in_copied(in) || !r->reopen;
    *out = r;
    return SRS_OK;
}

void srs_reader_free(srs_reader *r)
{
    if (!r) return;
    srs_file_close(r->f);
    srs_free(r->ctx, r);
}

srs_input srs_input_reader(const srs_reader *r)
{
    return (srs_input){.type = (srs_input_type)SRS_INPUT_READER, .fd = -1, .opaque = (void *)r};
}

int srs_reader_kind(const srs_reader *r) { return r ? srs_file_desc(r->f)->kind : 0; }

unsigned srs_reader_levels(const srs_reader *r) { return r ? srs_file_desc(r->f)->levels : 0; }

int srs_reader_expect(srs_reader *r, int kind)
{
    if (!r) return SRS_E_ARG;
    srs_clear_error(r->ctx);
    return srs_file_require_kind(r->f, kind);
}


int srs_reader_summary(srs_reader *r, const srs_summary_options *opts, srs_file_summary *summary)
{
    if (!r) return SRS_E_ARG;
    srs_clear_error(r->ctx);
    if (!summary) return srs_api_null(r->ctx, "summary");
    srs_summary_options o = {0, 0};
    if (opts) o = *opts;
    int rc = o.verify ? srs_file_verify(r->f) : SRS_OK;
    double lo[3], hi[3];
    if (!rc && o.bbox) rc = srs_file_bbox(r->ctx, r->f, lo, hi);
    if (rc) return rc;
    srs_api_summarize(r->f, o.verify, summary);
    summary->spooled |= r->copied;
    if (o.bbox) {
        summary->has_bbox = 1;
        memcpy(summary->bbox_min, lo, sizeof lo);
        memcpy(summary->bbox_max, hi, sizeof hi);
    }
    return SRS_OK;
}

const uint32_t *srs_reader_base_faces(const srs_reader *r, uint32_t *faces)
{
    if (!r) {
        if (faces) *faces = 0;
        return NULL;
    }
    const srs_basemesh *m = srs_file_mesh(r->f);
    if (faces) *faces = m->nf;
    return m->fv;
}

/* ---- walking every vertex --------------------------------------------------- */

enum { WALK_CHUNK = 4096 };

typedef struct {
    srs_reader *r;
    srs_rows_fn fn;
    void *opaque;
    uint64_t *ids;
    double *xyz; /* .srm: positions read from the file */
} walker;

/* vertex identifiers of file positions [first, first + n) of level j */
static int ids_at(walker *w, const srs_basemesh *m, unsigned j, uint64_t first, const srs_gp *gp,
                  size_t n)
{
    if (srs_file_has_orig_index(w->r->f)) return srs_file_orig_index(w->r->f, first, n, w->ids);
    unsigned N = srs_file_desc(w->r->f)->levels, sh = N - j;
    for (size_t i = 0; i < n; i++) {
        if (j == 0) { w->ids[i] = first + i; continue; } /* a base vertex keeps its id */
        srs_gp p = {gp[i].f, gp[i].u << sh, gp[i].v << sh, gp[i].w << sh};
        w->ids[i] = srs_gp_id(m, N, p);
    }
    return SRS_OK;
}

/* Level j >= 1 in file order; coef/detail (wavelet) are the whole level,
 * else the positions are read from the file chunk by chunk. */
static int walk_level(walker *w, const srs_basemesh *m, unsigned j, const double *coef,
                      const double *detail)
{
    srs_gp gp[WALK_CHUNK];
    uint64_t pos = srs_level_vertex_count(m, j - 1), k = 0; /* file position, record */
    int rc = SRS_OK;
    for (uint32_t f = 0; f < m->nf && !rc; f++) {
        srs_porder it;
        size_t got;
        srs_porder_init(&it, m, j, f);
        while (!rc && (got = srs_porder_next(&it, gp, WALK_CHUNK)) > 0) {
            if ((rc = ids_at(w, m, j, pos, gp, got))) break;
            srs_rows rows = {j, got, w->ids, NULL, NULL};
            if (coef) {
                rows.xyz = detail + 3 * k;
                rows.coef = coef + 3 * k;
            } else {
                if ((rc = srs_file_read(w->r->f, j, k, got, w->xyz))) break;
                rows.xyz = w->xyz;
            }
            rc = w->fn(w->opaque, &rows);
            pos += got;
            k += got;
        }
    }
    return rc;
}

static int visit(void *opaque, const srs_basemesh *m, unsigned j, const double *coef,
                 const double *detail, const double *fine)
{
    (void)fine;
    return walk_level(opaque, m, j, coef, detail);
}

static int walk_base(walker *w, const srs_basemesh *m)
{
    int rc = SRS_OK;
    for (uint64_t at = 0; at < m->nv && !rc; at += WALK_CHUNK) {
        size_t n = m->nv - at < WALK_CHUNK ? (size_t)(m->nv - at) : WALK_CHUNK;
        if ((rc = ids_at(w, m, 0, at, NULL, n))) break;
        if ((rc = srs_file_read(w->r->f, 0, at, n, w->xyz))) break;
        srs_rows rows = {0, n, w->ids, w->xyz, NULL};
        rc = w->fn(w->opaque, &rows);
    }
    return rc;
}

int srs_reader_walk(srs_reader *r, srs_rows_fn fn, void *opaque)
{
    if (!r) return SRS_E_ARG;
    srs_ctx *ctx = r->ctx;
    srs_clear_error(ctx);
    if (!fn) return srs_api_null(ctx, "rows callback");
    walker w = {r, fn, opaque, srs_malloc(ctx, WALK_CHUNK * sizeof *w.ids),
                srs_malloc(ctx, WALK_CHUNK * 3 * sizeof *w.xyz)};
    int rc = w.ids && w.xyz ? SRS_OK : SRS_E_NOMEM;
    const srs_basemesh *m = srs_file_mesh(r->f);
    if (!rc && srs_file_desc(r->f)->kind == SRS_KIND_WAVELET) {
        srs_transform_opts opts = srs_transform_defaults();
        rc = srs_transform_walk(ctx, r->f, &opts, visit, &w, NULL);
    } else {
        for (unsigned j = 1; !rc && j <= srs_file_desc(r->f)->levels; j++) rc = walk_level(&w, m, j, NULL, NULL);
    }
    if (!rc) rc = walk_base(&w, m);
    srs_free(ctx, w.ids);
    srs_free(ctx, w.xyz);
    return rc;
}

/* ---- one level's vertex and face arrays ------------------------------------- */

struct srs_level_cursor_s {
    srs_reader *r;
    unsigned level;
    unsigned vl;        /* the level section being read (0..level) */
    uint64_t vat;       /* next record in it */
    srs_face_iter faces;
};

int srs_level_cursor_open(srs_reader *r, unsigned level, srs_level_cursor **out)
{
    if (!r) return SRS_E_ARG;
    srs_ctx *ctx = r->ctx;
    srs_clear_error(ctx);
    if (!out) return srs_api_null(ctx, "cursor pointer");
    *out = NULL;
    int rc = srs_file_require_kind(r->f, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    unsigned N = srs_file_desc(r->f)->levels;
    if (level > N) return srs_fail(ctx, SRS_E_ARG, "level %u: the file has levels 0..%u", level, N);
    if (srs_level_vertex_count(srs_file_mesh(r->f), level) > UINT32_MAX)
        return srs_fail(ctx, SRS_E_LIMIT, "level %u has more than 2^32 vertices (32-bit face indices)", level);
    srs_level_cursor *c = srs_malloc(ctx, sizeof *c);
    if (!c) return SRS_E_NOMEM;
    memset(c, 0, sizeof *c);
    c->r = r;
    c->level = level;
    *out = c;
    return SRS_OK;
}

void srs_level_cursor_free(srs_level_cursor *c)
{
    if (c) srs_free(c->r->ctx, c);
}

void srs_level_cursor_counts(const srs_level_cursor *c, uint64_t *vertices, uint64_t *faces)
{
    const srs_basemesh *m = c ? srs_file_mesh(c->r->f) : NULL;
    if (vertices) *vertices = m ? srs_level_vertex_count(m, c->level) : 0;
    if (faces) *faces = m ? (uint64_t)m->nf << (2 * c->level) : 0;
}

int srs_level_cursor_vertices(srs_level_cursor *c, double *xyz, size_t cap, size_t *got)
{
    if (!c) return SRS_E_ARG;
    srs_ctx *ctx = c->r->ctx;
    srs_clear_error(ctx);
    if (!got || (!xyz && cap)) return srs_api_null(ctx, !got ? "got" : "xyz");
    *got = 0;
    const srs_basemesh *m = srs_file_mesh(c->r->f);
    while (*got < cap && c->vl <= c->level) {
        uint64_t count = srs_level_new_count(m, c->vl);
        if (c->vat >= count) {
            c->vl++;
            c->vat = 0;
            continue;
        }
        uint64_t n = count - c->vat < cap - *got ? count - c->vat : cap - *got;
        int rc = srs_file_read(c->r->f, c->vl, c->vat, n, xyz + 3 * *got);
        if (rc) return rc;
        c->vat += n;
        *got += (size_t)n;
    }
    return SRS_OK;
}

int srs_level_cursor_faces(srs_level_cursor *c, uint32_t *tri, size_t cap, size_t *got)
{
    if (!c) return SRS_E_ARG;
    srs_ctx *ctx = c->r->ctx;
    srs_clear_error(ctx);
    if (!got || (!tri && cap)) return srs_api_null(ctx, !got ? "got" : "tri");
    *got = (size_t)srs_level_faces_next(srs_file_mesh(c->r->f), c->level, &c->faces, tri, cap);
    return SRS_OK;
}

/* ---- formats ---------------------------------------------------------------- */

srs_sniffed srs_sniff(const void *data, size_t len)
{
    const unsigned char *d = data;
    if (!d || !len) return SRS_SNIFF_UNKNOWN;
    if (len >= 8 && !memcmp(d, "\x89SRZ\r\n\x1a\n", 8)) return SRS_SNIFF_SRZ;
    if (len >= 8 && !memcmp(d, SRSF_MAGIC, 8)) {
        if (len < 20) return SRS_SNIFF_UNKNOWN;
        uint32_t kind = (uint32_t)d[16] | (uint32_t)d[17] << 8 | (uint32_t)d[18] << 16 | (uint32_t)d[19] << 24;
        return kind == SRS_KIND_GEOMETRY ? SRS_SNIFF_SRM : kind == SRS_KIND_WAVELET ? SRS_SNIFF_SRW
                                                                                    : SRS_SNIFF_UNKNOWN;
    }
    if (d[0] == 0x89) return SRS_SNIFF_UNKNOWN; /* a damaged binary magic is no text mesh */
    switch (srs_mesh_format_sniff(data, len)) {
    case SRS_FMT_OBJ: return SRS_SNIFF_OBJ;
    case SRS_FMT_PLY: return SRS_SNIFF_PLY;
    case SRS_FMT_OFF: return SRS_SNIFF_OFF;
    default: return SRS_SNIFF_UNKNOWN;
    }
}

srs_format srs_format_from_name(const char *name)
{
    return name ? (srs_format)srs_mesh_format_from_name(name) : SRS_FORMAT_AUTO;
}

const char *srs_generate_base_names(void) { return srs_gen_base_names(); }

/* ---- text meshes in memory -------------------------------------------------- */

int srs_mesh_load(srs_ctx *ctx, const srs_input *in, srs_format format, srs_flat_mesh *mesh)
{
    if (!ctx) return SRS_E_ARG;
    if (!mesh) return srs_api_null(ctx, "mesh");
    memset(mesh, 0, sizeof *mesh);
    int rc = srs_api_begin_in(ctx, in);
    srs_mesh_format fmt = SRS_FMT_AUTO;
    if (!rc) rc = srs_api_mesh_format(ctx, format, srs_api_input_path(in), &fmt);
    if (rc) return rc;
    srs_in_bytes b;
    if ((rc = srs_in_bytes_load(ctx, in, &b))) return rc;
    srs_flatmesh fm;
    memset(&fm, 0, sizeof fm);
    rc = srs_api_parse_mesh(ctx, in, &b, fmt, &fm);
    srs_in_bytes_release(ctx, &b);
    if (rc) return rc;
    mesh->vertices = fm.nv;
    mesh->faces = fm.nf;
    mesh->positions = fm.pos;
    mesh->triangles = fm.tri;
    return SRS_OK;
}

void srs_mesh_free(srs_ctx *ctx, srs_flat_mesh *mesh)
{
    if (!ctx || !mesh) return;
    srs_flatmesh fm = {mesh->vertices, mesh->faces, mesh->positions, mesh->triangles, 0};
    srs_flatmesh_free(ctx, &fm);
    memset(mesh, 0, sizeof *mesh);
}
