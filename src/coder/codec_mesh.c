/* codec_mesh.c -- the codec between meshes and .srz streams: a geometry
 * file goes through the forward transform before coding, a decoded stream
 * through the inverse (transform.h). Temporary containers live in unlinked
 * files in $TMPDIR. See codec.h and docs/spec/CODER.md.
 *
 * Memory: the transforms are bounded by themselves; the coefficient set
 * between them and the coder (encode: read from the .srw; decode: decoded,
 * then written as a .srw) lives in a spill context (core/spillctx.h) on
 * the operation's budget (core/budget.h), so that its big arrays are
 * spilled stores beyond the budget. */
#include "coder/basecode.h"
#include "coder/codec.h"
#include "coder/region.h"
#include "convert/export.h"
#include "core/budget.h"
#include "core/spillctx.h"
#include "fit/optimize.h"
#include "pass/transform.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- containers in and out --------------------------------------------------- */

/* A temporary container written by fn, then opened. */
typedef int (*container_fn)(srs_ctx *ctx, void *arg, srs_sink sink);

static int temp_container(srs_ctx *ctx, container_fn fn, void *arg, int *fd, srs_file **f)
{
    *f = NULL;
    int rc = ((*fd = srs_temp_fd(ctx)) < 0 ? SRS_E_IO : SRS_OK);
    if (rc) return rc;
    srs_fd_sink fs = {ctx, *fd, 0};
    if (!(rc = fn(ctx, arg, srs_sink_fd(&fs)))) rc = srs_file_open_fd(ctx, *fd, f);
    if (rc) {
        close(*fd);
        *fd = -1;
    }
    return rc;
}

int srs_geometry_diag(srs_ctx *ctx, srs_file *srm, double *diag)
{
    double lo[3], hi[3];
    int rc = srs_file_require_kind(srm, SRS_KIND_GEOMETRY);
    if (!rc) rc = srs_file_bbox(ctx, srm, lo, hi);
    if (!rc) *diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                          (hi[2] - lo[2]) * (hi[2] - lo[2]));
    return rc;
}

typedef struct {
    unsigned levels;
    double lo[3], hi[3];
} walk_box;

static int box_visit(void *opaque, const srs_basemesh *m, unsigned j, const double *coef,
                     const double *detail, const double *fine)
{
    walk_box *b = opaque;
    (void)coef;
    (void)detail;
    if (j != b->levels) return 0;
    uint64_t n = srs_level_vertex_count(m, j);
    for (uint64_t r = 0; r < 3 * n; r++) {
        int k = (int)(r % 3);
        b->lo[k] = fmin(b->lo[k], fine[r]);
        b->hi[k] = fmax(b->hi[k], fine[r]);
    }
    return 0;
}

/* Diagonal of M^N of a wavelet file, by the inverse transform. */
static int wavelet_diag(srs_ctx *ctx, srs_file *srw, double *diag)
{
    walk_box b;
    b.levels = srs_file_desc(srw)->levels;
    for (int k = 0; k < 3; k++) { b.lo[k] = INFINITY; b.hi[k] = -INFINITY; }
    if (b.levels == 0) { /* M^0 is the base mesh itself */
        const srs_basemesh *m = srs_file_mesh(srw);
        box_visit(&b, m, 0, NULL, NULL, m->pos);
    } else {
        srs_transform_opts to = srs_transform_defaults();
        int rc = srs_transform_walk(ctx, srw, &to, box_visit, &b, NULL);
        if (rc) return rc;
    }
    double s = 0;
    for (int k = 0; k < 3; k++) s += (b.hi[k] - b.lo[k]) * (b.hi[k] - b.lo[k]);
    *diag = sqrt(s);
    return SRS_OK;
}

typedef struct {
    srs_file *in;
    int scheme;
    uint32_t fitted; /* nonzero: per-level kinds (srs_codec_prepare_levels) */
} forward_arg;

/* Level j fitted when bit j of the mask is set, classical otherwise. */
static int mixed_level(void *opaque, srs_ctx *ctx, srs_store_pool *pool, const srs_basemesh *m, unsigned j,
                       const srs_lift_bufs *b, srs_lift_params *p, srs_lift_stats *st)
{
    const forward_arg *a = opaque;
    if (j < 32 && (a->fitted >> j & 1)) return srs_optimize_forward_level(NULL, ctx, pool, m, j, b, p, st);
    *p = srs_lift_classical();
    return srs_lift_forward(ctx, m, j, p, b, st);
}

static int forward_fn(srs_ctx *ctx, void *arg, srs_sink sink)
{
    forward_arg *a = arg;
    srs_transform_opts to = srs_transform_defaults();
    int rc = srs_scheme_select(ctx, a->scheme, &to);
    if (!rc && a->fitted) {
        to.level_fn = mixed_level;
        to.level_opaque = a;
    }
    return rc ? rc : srs_transform_forward(ctx, a->in, sink, &to, NULL);
}

static int relabel_fn(srs_ctx *ctx, void *arg, srs_sink sink) { return srs_geometry_relabel(ctx, arg, sink); }

/* The wavelet file `in` is coded from: *srw, `in` itself or a temporary
 * one (*tmp, its descriptor *fd, to close after *tmp) made by the forward
 * transform; with eo->q == 0, eo->diag measured. */
static int prepare_srw(srs_ctx *ctx, srs_file *in, int scheme, uint32_t fitted, srs_encode_opts *eo, srs_file **srw_out,
                       srs_file **tmp_out, int *fd_out)
{
    int kind = srs_file_desc(in)->kind, rc = SRS_OK, fd = -1;
    srs_file *srw = in, *tmp = NULL;
    *srw_out = *tmp_out = NULL;
    *fd_out = -1;
    if (kind == SRS_KIND_GEOMETRY) {
        if (scheme != SRS_SCHEME_CLASSICAL && scheme != SRS_SCHEME_OPTIMIZED)
            return srs_fail(ctx, SRS_E_ARG, "unknown transform scheme %d", scheme);
        if (eo->q == 0 && (rc = srs_geometry_diag(ctx, in, &eo->diag))) return rc;
        /* the base in its traversal order, so that the base section need not
         * code the input's order (docs/spec/BASECODE.md §3): the stream
         * decodes to the input up to a permutation of its vertices */
        int rfd = -1;
        srs_file *rel = NULL;
        if ((rc = temp_container(ctx, relabel_fn, in, &rfd, &rel))) return rc;
        forward_arg fa = {rel, scheme, fitted};
        rc = temp_container(ctx, forward_fn, &fa, &fd, &tmp);
        srs_file_close(rel);
        close(rfd);
        if (rc) return rc;
        srw = tmp;
    } else if (kind == SRS_KIND_WAVELET) {
        if (eo->q == 0 && (rc = wavelet_diag(ctx, in, &eo->diag))) return rc;
    } else {
        return srs_file_require_kind(in, SRS_KIND_GEOMETRY);
    }
    *srw_out = srw;
    *tmp_out = tmp;
    *fd_out = fd;
    return rc;
}

static void close_tmp(srs_file *tmp, int fd)
{
    srs_file_close(tmp);
    if (fd >= 0) close(fd);
}

static int prepare(srs_ctx *ctx, srs_file *in, int scheme, uint32_t fitted, srs_encode_opts *eo, srs_coefset *cs)
{
    memset(cs, 0, sizeof *cs);
    srs_file *srw, *tmp;
    int fd, rc = prepare_srw(ctx, in, scheme, fitted, eo, &srw, &tmp, &fd);
    if (rc) return rc;
    rc = srs_coefset_read(ctx, srw, cs);
    close_tmp(tmp, fd);
    return rc;
}

int srs_codec_prepare(srs_ctx *ctx, srs_file *in, int scheme, srs_encode_opts *eo, srs_coefset *cs)
{
    return prepare(ctx, in, scheme, 0, eo, cs);
}

int srs_codec_prepare_levels(srs_ctx *ctx, srs_file *in, uint32_t fitted, srs_encode_opts *eo, srs_coefset *cs)
{
    memset(cs, 0, sizeof *cs);
    if (!fitted || (fitted & 1)) return srs_fail(ctx, SRS_E_ARG, "per-level kinds: mask 0x%x (levels 1..31)", fitted);
    return prepare(ctx, in, SRS_SCHEME_OPTIMIZED, fitted, eo, cs);
}

/* A bounded part of an operation: its budget, and a spill context on it
 * (ops.sp.ctx) for code written for memory. */
typedef struct {
    srs_budget bud;
    srs_spill_ctx sp;
} bounded;

static srs_ctx *bounded_begin(srs_ctx *ctx, const void *map, size_t len, bounded *b)
{
    srs_budget_begin(ctx, &b->bud);
    /* the pool's RAM share less what lives on the heap beside it: each
     * thread's block (SRS_CODEC_BLOCK_SCRATCH) and the block streams kept
     * in RAM (a sixteenth of the budget, codec.c) */
    uint64_t heap = (uint64_t)(ctx->threads > 1 ? ctx->threads : 1) * SRS_CODEC_BLOCK_SCRATCH *
                        SRS_CODEC_BLOCK_COEFS + ctx->limits.mem_budget / 16;
    b->bud.pool.budget = b->bud.pool.budget > heap ? b->bud.pool.budget - heap : 0;
    srs_budget_add_map(&b->bud, map, len);
    srs_spill_ctx_begin(ctx, &b->bud.pool, SRS_SPILL_THRESHOLD, &b->sp);
    return &b->sp.ctx;
}

static int bounded_end(srs_ctx *ctx, bounded *b, int rc)
{
    /* a mapped input opened on ctx reports its errors there: keep them */
    if (rc && !b->sp.ctx.msg[0] && ctx->msg[0]) {
        b->sp.ctx.err = ctx->err;
        memcpy(b->sp.ctx.msg, ctx->msg, sizeof ctx->msg);
    }
    rc = srs_spill_ctx_end(&b->sp, rc);
    srs_budget_end(ctx, &b->bud);
    return rc;
}

int srs_codec_encode_file(srs_ctx *ctx, srs_file *in, int scheme, const srs_encode_opts *o,
                          srs_sink sink, srs_encode_report *rep)
{
    srs_encode_opts eo;
    if (o) eo = *o;
    else srs_encode_defaults(&eo);
    srs_file *srw, *tmp;
    int fd, rc = prepare_srw(ctx, in, scheme, 0, &eo, &srw, &tmp, &fd);
    if (rc) return rc;
    const void *map;
    size_t len;
    srs_file_mapping(srw, &map, &len);
    bounded b;
    srs_ctx *bc = bounded_begin(ctx, map, len, &b);
    srs_coefset cs;
    eo.scratch = &ctx->alloc;
    if (!(rc = srs_coefset_read(bc, srw, &cs))) rc = srs_codec_encode(bc, &cs, &eo, sink, rep);
    srs_coefset_free(bc, &cs);
    rc = bounded_end(ctx, &b, rc);
    close_tmp(tmp, fd);
    return rc;
}

/* Each forward level doubles the coarse positions (M^{j-1} = 2 E'), so the
 * inverse stopped at level J rebuilds M^J times 2^(N-J). The inverse is
 * linear and its frames depend on directions only, so scaling M^0 and the
 * coefficients of levels 1..J by 2^-(N-J) (exact in binary floating point)
 * scales M^J down to the size of M^N. */
static void undo_gain(srs_ctx *ctx, srs_coefset *cs, unsigned level)
{
    int e = -(int)(cs->levels - level);
    if (e == 0) return;
    for (uint64_t r = 0; r < 3 * (uint64_t)cs->base.nv; r++) cs->base.pos[r] = ldexp(cs->base.pos[r], e);
    for (unsigned l = 1; l <= level; l++) {
        uint64_t n = 3 * srs_level_new_count(&cs->base, l);
        for (uint64_t r = 0; r < n; r++) {
            cs->coef[l][r] = ldexp(cs->coef[l][r], e);
            if (r % (3 * SRS_RSS_STRIDE) == 0) srs_rss_touch(ctx, 3 * SRS_RSS_STRIDE * sizeof(double));
        }
    }
}

/* Levels 0..level of a decoded set, scaled to the size of M^N, as a .srw
 * in a new temporary file *fd; frees cs. */
static int srw_of(srs_ctx *ctx, srs_coefset *cs, unsigned level, int *fd)
{
    *fd = -1;
    int rc = SRS_OK;
    if (level == SRS_CODEC_FINEST) level = cs->levels;
    else if (level > cs->levels)
        rc = srs_fail(ctx, SRS_E_ARG, "level %u requested but the stream has %u levels", level, cs->levels);
    if (!rc && (*fd = srs_temp_fd(ctx)) < 0) rc = SRS_E_IO;
    if (!rc) {
        undo_gain(ctx, cs, level);
        srs_fd_sink fs = {ctx, *fd, 0};
        rc = srs_coefset_write(ctx, cs, level, srs_sink_fd(&fs));
    }
    srs_coefset_free(ctx, cs);
    if (rc && *fd >= 0) {
        close(*fd);
        *fd = -1;
    }
    return rc;
}

/* The inverse of the .srw in fd to sink; closes fd. */
static int inverse_fd(srs_ctx *ctx, int fd, int scalar, srs_sink sink)
{
    srs_file *srw = NULL;
    int rc = srs_file_open_fd(ctx, fd, &srw);
    if (!rc) {
        srs_transform_opts to = srs_transform_defaults();
        to.scalar = scalar;
        rc = srs_transform_inverse(ctx, srw, sink, &to, NULL);
    }
    srs_file_close(srw);
    close(fd);
    return rc;
}

/* M^level of a decoded set through the inverse to sink; frees cs. */
static int inverse_of(srs_ctx *ctx, srs_coefset *cs, unsigned level, int scalar, srs_sink sink)
{
    int fd, rc = srw_of(ctx, cs, level, &fd);
    return rc ? rc : inverse_fd(ctx, fd, scalar, sink);
}

int srs_codec_decode_geometry(srs_ctx *ctx, const void *data, size_t len,
                              const srs_decode_opts *o, unsigned level, int scalar, srs_sink sink,
                              srs_decode_report *rep)
{
    if (scalar != 4 && scalar != 8) return srs_fail(ctx, SRS_E_ARG, "records of %d bytes (4 or 8)", scalar);
    /* the decoded set and its .srw within the budget, then the inverse
     * (bounded by itself) outside the spill context */
    srs_decode_opts dopts = {.box = NULL};
    if (o) dopts = *o;
    dopts.scratch = &ctx->alloc;
    bounded b;
    srs_ctx *bc = bounded_begin(ctx, dopts.mapped ? data : NULL, len, &b);
    srs_coefset cs;
    int fd = -1, rc = srs_codec_decode(bc, data, len, &dopts, &cs, rep);
    if (!rc) rc = srw_of(bc, &cs, level, &fd);
    rc = bounded_end(ctx, &b, rc);
    return rc ? rc : inverse_fd(ctx, fd, scalar, sink);
}

typedef struct {
    const void *data;
    size_t len;
    const srs_decode_opts *o;
    unsigned level;
    srs_decode_report *rep;
} geometry_arg;

static int geometry_fn(srs_ctx *ctx, void *arg, srs_sink sink)
{
    geometry_arg *a = arg;
    return srs_codec_decode_geometry(ctx, a->data, a->len, a->o, a->level, 8, sink, a->rep);
}

int srs_codec_decode_mesh(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                          unsigned level, const srs_export_opts *mesh, srs_sink sink,
                          srs_decode_report *rep)
{
    srs_mesh_format fmt = mesh->format;
    if (fmt != SRS_FMT_OBJ && fmt != SRS_FMT_PLY && fmt != SRS_FMT_OFF)
        return srs_fail(ctx, SRS_E_ARG, "flat mesh output must be OBJ, PLY or OFF");
    geometry_arg a = {data, len, o, level, rep};
    int fd = -1;
    srs_file *srm = NULL;
    int rc = temp_container(ctx, geometry_fn, &a, &fd, &srm);
    if (rc) return rc;
    srs_export_opts eo = *mesh;
    eo.level = srs_file_desc(srm)->levels;
    eo.original_order = 0;
    rc = srs_export_mesh(ctx, srm, &eo, sink);
    srs_file_close(srm);
    close(fd);
    return rc;
}

/* ---- a region ------------------------------------------------------------------ */

typedef struct {
    srs_coefset *cs;
    unsigned level;
} inverse_arg;

static int inverse_fn(srs_ctx *ctx, void *arg, srs_sink sink)
{
    inverse_arg *a = arg;
    return inverse_of(ctx, a->cs, a->level, 8, sink);
}

/* Keeps the triangles of the selected patches (canonical order: 4^level
 * per base face, faces in order) and their vertices, renumbered in order. */
static int keep_patches(srs_ctx *ctx, srs_flatmesh *m, const uint8_t *sel, uint32_t nf0, unsigned level,
                        uint64_t **vid)
{
    uint64_t per = (uint64_t)1 << (2 * level);
    if (m->nf != per * nf0)
        return srs_fail(ctx, SRS_E_GENERIC, "internal: %llu triangles for %u patches of level %u",
                        (unsigned long long)m->nf, nf0, level);
    uint32_t *map = srs_malloc(ctx, ((size_t)m->nv + 1) * sizeof *map);
    if (!map) return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %llu vertices", (unsigned long long)m->nv);
    for (uint64_t v = 0; v < m->nv; v++) map[v] = SRS_NONE;
    uint64_t nf = 0;
    for (uint64_t t = 0; t < m->nf; t++) {
        if (!sel[t / per]) continue;
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->tri[3 * t + k];
            map[v] = 0;
            m->tri[3 * nf + k] = v;
        }
        nf++;
    }
    uint64_t nv = 0;
    for (uint64_t v = 0; v < m->nv; v++)
        if (map[v] != SRS_NONE) {
            memmove(m->pos + 3 * nv, m->pos + 3 * v, 3 * sizeof *m->pos);
            map[v] = (uint32_t)nv++;
        }
    int rc = SRS_OK;
    if (vid) {
        if (!(*vid = srs_malloc(ctx, ((size_t)nv + 1) * sizeof **vid))) {
            rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for %llu vertices", (unsigned long long)nv);
        } else {
            for (uint64_t v = 0; v < m->nv; v++)
                if (map[v] != SRS_NONE) (*vid)[map[v]] = v;
        }
    }
    for (uint64_t i = 0; i < 3 * nf; i++) m->tri[i] = map[m->tri[i]];
    m->nv = nv;
    m->nf = nf;
    srs_free(ctx, map);
    return rc;
}

int srs_codec_decode_region(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                            unsigned level, srs_flatmesh *out, uint64_t **vid, srs_decode_report *rep)
{
    memset(out, 0, sizeof *out);
    if (vid) *vid = NULL;
    if (!o || !o->box) return srs_fail(ctx, SRS_E_ARG, "a region decode needs a box");
    for (int a = 0; a < 3; a++)
        if (!(o->box[a] <= o->box[a + 3]))
            return srs_fail(ctx, SRS_E_ARG, "box: the minimum %g is above the maximum %g (or not a number)",
                            o->box[a], o->box[a + 3]);
    srs_coefset cs;
    srs_decode_report r;
    int rc = srs_codec_decode(ctx, data, len, o, &cs, &r);
    if (rc) return rc;
    uint32_t nf0 = cs.base.nf;
    uint8_t *sel = srs_malloc(ctx, (size_t)nf0 + 1);
    if (!sel) {
        srs_coefset_free(ctx, &cs);
        return srs_fail(ctx, SRS_E_NOMEM, "out of memory for %u base faces", nf0);
    }
    /* the decoder's selection, before the base is scaled for a level */
    r.region_faces = srs_region_select(&cs.base, cs.levels, o->box, o->box + 3, sel);
    unsigned lv = level == SRS_CODEC_FINEST ? cs.levels : level;
    inverse_arg a = {&cs, level};
    int fd = -1;
    srs_file *srm = NULL;
    rc = temp_container(ctx, inverse_fn, &a, &fd, &srm);
    srs_coefset_free(ctx, &cs);
    if (!rc) rc = srs_file_flatmesh(ctx, srm, lv, out);
    if (!rc) rc = keep_patches(ctx, out, sel, nf0, lv, vid);
    srs_file_close(srm);
    if (fd >= 0) close(fd);
    srs_free(ctx, sel);
    if (rc) {
        srs_flatmesh_free(ctx, out);
        if (vid) { srs_free(ctx, *vid); *vid = NULL; }
        return rc;
    }
    if (rep) *rep = r;
    return SRS_OK;
}

int srs_codec_decode_region_mesh(srs_ctx *ctx, const void *data, size_t len, const srs_decode_opts *o,
                                 unsigned level, const srs_export_opts *mesh, srs_sink sink,
                                 srs_decode_report *rep)
{
    srs_mesh_format fmt = mesh->format;
    if (fmt != SRS_FMT_OBJ && fmt != SRS_FMT_PLY && fmt != SRS_FMT_OFF)
        return srs_fail(ctx, SRS_E_ARG, "a region decodes to a flat mesh: OBJ, PLY or OFF");
    srs_flatmesh m;
    int rc = srs_codec_decode_region(ctx, data, len, o, level, &m, NULL, rep);
    if (rc) return rc;
    srs_mesh_write_opts wo;
    srs_mesh_write_defaults(&wo, fmt, mesh->binary);
    wo.ply_float64 = mesh->ply_float64;
    rc = srs_mesh_write_with(ctx, sink, &wo, &m);
    srs_flatmesh_free(ctx, &m);
    return rc;
}
