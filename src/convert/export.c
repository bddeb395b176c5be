/* export.c -- M^j of a .srm as an OBJ/PLY/OFF stream, canonical or input order. */
#include "convert/export.h"

#include "convert/reorder.h"
#include "core/budget.h"
#include "mesh/canonical.h"

#include <string.h>

enum { CHUNK = 4096 };

static int write_vertices_canonical(srs_ctx *ctx, srs_file *f, unsigned j, srs_mesh_writer *mw, double *buf,
                                    srs_meter *pm)
{
    for (unsigned l = 0; l <= j; l++) {
        uint64_t count = srs_level_new_count(srs_file_mesh(f), l);
        for (uint64_t at = 0; at < count; at += CHUNK) {
            uint64_t n = count - at < CHUNK ? count - at : CHUNK;
            int rc = srs_file_read(f, l, at, n, buf);
            if (!rc) rc = srs_mesh_writer_vertices(mw, buf, n);
            srs_rss_touch(ctx, n * 3 * sizeof *buf); /* the input may be mapped */
            if (rc) return rc;
            srs_meter_add(pm, n);
        }
    }
    return SRS_OK;
}

/* The faces of M^j, patch by patch; remap (may be NULL) renumbers vertices. */
static int write_faces(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const uint32_t *remap,
                       srs_mesh_writer *mw, uint32_t *tri, srs_meter *pm)
{
    srs_face_iter it = {0, 0, 0, 0};
    uint64_t k;
    while ((k = srs_level_faces_next(m, j, &it, tri, CHUNK)) > 0) {
        if (remap) {
            for (uint64_t q = 0; q < 3 * k; q++) tri[q] = remap[tri[q]];
            srs_rss_touch(ctx, 3 * k * sizeof *remap); /* remap may be spilled */
        }
        int rc = srs_mesh_writer_faces(mw, tri, k);
        if (rc) return rc;
        srs_meter_add(pm, k);
    }
    return SRS_OK;
}

/* ---- within the memory budget ---------------------------------------------- */

/* What one reordering may gather in RAM at a time: an eighth of the budget. */
static uint64_t gather_bytes(const srs_ctx *ctx) { return ctx->limits.mem_budget / 8; }

/*
 * Ranks of the original order. The input index of every vertex of M^j
 * comes from the untrusted original-index section: each is checked to be
 * below the vertex count of M^N and not repeated while it is marked in a
 * bitmap (nvN bits); a vertex's rank is the number of marked indices below
 * its own (a prefix count per 64-bit word), so M^j for j < N is numbered
 * 0..nvj-1 in the input's order too.
 */
typedef struct {
    srs_store bits;  /* words of 64 marks */
    srs_store below; /* uint32 per word: marks in the words before it */
} orig_ranks;

static int orig_ranks_build(srs_ctx *ctx, srs_file *f, srs_store_pool *pool, uint64_t nvj, uint64_t nvN,
                            uint64_t *idx, orig_ranks *o)
{
    uint64_t words = (nvN + 63) / 64;
    int rc = srs_store_alloc(ctx, pool, (size_t)words * sizeof(uint64_t), &o->bits);
    if (!rc) rc = srs_store_alloc(ctx, pool, (size_t)words * sizeof(uint32_t), &o->below);
    if (rc) return rc;
    uint64_t *bits = o->bits.data;
    uint32_t *below = o->below.data;
    srs_rss_memset(ctx, bits, 0, (size_t)words * sizeof *bits);
    for (uint64_t at = 0; at < nvj; at += CHUNK) {
        uint64_t n = nvj - at < CHUNK ? nvj - at : CHUNK;
        if ((rc = srs_file_orig_index(f, at, n, idx))) return rc;
        for (uint64_t i = 0; i < n; i++) {
            uint64_t v = idx[i], bit = (uint64_t)1 << (v & 63);
            if (v >= nvN || bits[v >> 6] & bit) /* untrusted: must be a permutation */
                return srs_fail(ctx, SRS_E_FORMAT, "original-index section: entry %llu (%llu) is out of "
                                "range or repeated", (unsigned long long)(at + i), (unsigned long long)v);
            bits[v >> 6] |= bit;
        }
        srs_rss_touch(ctx, n * 16);
    }
    uint32_t run = 0;
    for (uint64_t w = 0; w < words; w++) {
        below[w] = run;
        run += (uint32_t)__builtin_popcountll(bits[w]);
    }
    srs_rss_touch(ctx, words * 12);
    return SRS_OK;
}

static uint64_t orig_rank_of(const orig_ranks *o, uint64_t v)
{
    const uint64_t *bits = o->bits.data;
    const uint32_t *below = o->below.data;
    uint64_t lower = bits[v >> 6] & (((uint64_t)1 << (v & 63)) - 1);
    return below[v >> 6] + (uint64_t)__builtin_popcountll(lower);
}

static void orig_ranks_free(srs_ctx *ctx, orig_ranks *o)
{
    srs_store_free(ctx, &o->bits);
    srs_store_free(ctx, &o->below);
}

/*
 * The shuffled order: a permutation of 0..n-1 fixed by a seed, computed
 * per item without a table. A four-round Feistel network permutes the
 * 2h-bit numbers (2^2h >= n); values beyond n walk the cycle until they
 * fall below it, which keeps the map a bijection of 0..n-1.
 */
typedef struct {
    uint64_t n, seed;
    unsigned half;
} shuffle;

static shuffle shuffle_make(uint64_t n, uint64_t seed)
{
    unsigned bits = 1;
    while (bits < 64 && ((uint64_t)1 << bits) < n) bits++;
    shuffle s = {.n = n, .seed = seed, .half = (bits + 1) / 2};
    return s;
}

static uint64_t mix64(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

static uint64_t shuffle_at(const shuffle *s, uint64_t x)
{
    uint64_t mask = ((uint64_t)1 << s->half) - 1;
    do {
        uint64_t l = x >> s->half, r = x & mask;
        for (uint64_t round = 0; round < 4; round++) {
            uint64_t t = l ^ (mix64(r ^ mix64(s->seed + round)) & mask);
            l = r;
            r = t;
        }
        x = l << s->half | r;
    } while (x >= s->n);
    return x;
}

/* How a vertex of M^j gets its output number. */
typedef struct {
    srs_file *f;
    const orig_ranks *orig; /* original order, else shuffled */
    shuffle vs;
    uint64_t *idx;          /* CHUNK input indices */
} vertex_ranker;

static int rank_vertices(const vertex_ranker *vr, uint64_t first, uint64_t n, uint64_t *rank)
{
    if (!vr->orig) {
        for (uint64_t i = 0; i < n; i++) rank[i] = shuffle_at(&vr->vs, first + i);
        return SRS_OK;
    }
    int rc = srs_file_orig_index(vr->f, first, n, vr->idx);
    for (uint64_t i = 0; !rc && i < n; i++) rank[i] = orig_rank_of(vr->orig, vr->idx[i]);
    return rc;
}

static int emit_vertices(void *mw, const void *xyz, uint64_t n) { return srs_mesh_writer_vertices(mw, xyz, n); }
static int emit_faces(void *mw, const void *tri, uint64_t n) { return srs_mesh_writer_faces(mw, tri, n); }

/* The vertices of M^j in rank order; remap[p] = the rank of canonical vertex p. */
static int write_vertices_ranked(srs_ctx *ctx, srs_file *f, unsigned j, const vertex_ranker *vr,
                                 srs_store_pool *pool, uint64_t nvj, uint32_t *remap, double *buf,
                                 uint64_t *rank, srs_mesh_writer *mw)
{
    srs_reorder ro;
    int rc = srs_reorder_begin(ctx, pool, nvj, 3 * sizeof(double), gather_bytes(ctx), "export vertices", &ro);
    uint64_t p = 0; /* canonical number of the level's first vertex */
    for (unsigned l = 0; l <= j && !rc; l++) {
        uint64_t count = srs_level_new_count(srs_file_mesh(f), l);
        for (uint64_t at = 0; at < count && !rc; at += CHUNK) {
            uint64_t n = count - at < CHUNK ? count - at : CHUNK;
            if ((rc = srs_file_read(f, l, at, n, buf)) || (rc = rank_vertices(vr, p + at, n, rank))) break;
            for (uint64_t i = 0; i < n; i++) remap[p + at + i] = (uint32_t)rank[i];
            rc = srs_reorder_put(&ro, rank, buf, n);
        }
        p += count;
    }
    if (!rc) rc = srs_reorder_finish(&ro, emit_vertices, mw);
    srs_reorder_free(&ro);
    return rc;
}

/* The faces of M^j renumbered by remap, in canonical order or shuffled by fs. */
static int write_faces_ranked(srs_ctx *ctx, const srs_basemesh *m, unsigned j, const uint32_t *remap,
                              const shuffle *fs, srs_store_pool *pool, uint64_t nfj, uint32_t *tri,
                              uint64_t *rank, srs_mesh_writer *mw)
{
    if (!fs) {
        srs_meter pm;
        srs_meter_begin(&pm, ctx, "export faces", nfj);
        int rc = write_faces(ctx, m, j, remap, mw, tri, &pm);
        if (!rc) srs_meter_end(&pm);
        return rc;
    }
    srs_reorder ro;
    int rc = srs_reorder_begin(ctx, pool, nfj, 3 * sizeof(uint32_t), gather_bytes(ctx), "export faces", &ro);
    srs_face_iter it = {0, 0, 0, 0};
    uint64_t k, at = 0;
    while (!rc && (k = srs_level_faces_next(m, j, &it, tri, CHUNK)) > 0) {
        for (uint64_t q = 0; q < 3 * k; q++) tri[q] = remap[tri[q]];
        for (uint64_t i = 0; i < k; i++) rank[i] = shuffle_at(fs, at + i);
        srs_rss_touch(ctx, 3 * k * sizeof *remap);
        rc = srs_reorder_put(&ro, rank, tri, k);
        at += k;
    }
    if (!rc) rc = srs_reorder_finish(&ro, emit_faces, mw);
    srs_reorder_free(&ro);
    return rc;
}

/* Original (orig non-NULL) or shuffled order: the vertices through a
 * reordering, the faces renumbered by a table of ranks (and shuffled
 * through another reordering). */
static int write_ordered(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, srs_budget *wk,
                         const orig_ranks *orig, uint64_t nvj, uint64_t nfj, srs_mesh_writer *mw,
                         double *buf, uint32_t *tri)
{
    const srs_basemesh *m = srs_file_mesh(f);
    srs_store remap;
    uint64_t *idx = srs_malloc(ctx, CHUNK * sizeof *idx), *rank = srs_malloc(ctx, CHUNK * sizeof *rank);
    int rc = idx && rank ? SRS_OK : SRS_E_NOMEM;
    vertex_ranker vr = {.f = f, .orig = orig, .vs = shuffle_make(nvj, opts->seed), .idx = idx};
    shuffle fs = shuffle_make(nfj, mix64(opts->seed ^ 0x66616365ull));
    srs_store_alloc(ctx, &wk->pool, 0, &remap);
    if (!rc) rc = srs_store_alloc(ctx, &wk->pool, (size_t)nvj * sizeof(uint32_t), &remap);
    if (!rc) rc = write_vertices_ranked(ctx, f, opts->level, &vr, &wk->pool, nvj, remap.data, buf, rank, mw);
    if (!rc) rc = write_faces_ranked(ctx, m, opts->level, remap.data, orig ? NULL : &fs, &wk->pool, nfj, tri,
                                     rank, mw);
    srs_store_free(ctx, &remap);
    srs_free(ctx, idx);
    srs_free(ctx, rank);
    return rc;
}

int srs_export_mesh(srs_ctx *ctx, srs_file *f, const srs_export_opts *opts, srs_sink sink)
{
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned j = opts->level;
    int rc = srs_file_require_kind(f, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    if (j > srs_file_desc(f)->levels)
        return srs_fail(ctx, SRS_E_ARG, "level %u requested but the file has %u levels", j,
                        srs_file_desc(f)->levels);
    if (opts->original_order && opts->shuffled)
        return srs_fail(ctx, SRS_E_ARG, "the original and the shuffled order exclude each other");
    if (opts->original_order && !srs_file_has_orig_index(f))
        return srs_fail(ctx, SRS_E_ARG,
                        "the file has no original vertex order (it was not made by import)");
    uint64_t nvj = srs_level_vertex_count(m, j);
    uint64_t nfj = (uint64_t)m->nf << (2 * j);
    if (nvj > UINT32_MAX)
        return srs_fail(ctx, SRS_E_LIMIT, "M^%u has %llu vertices; mesh formats take 32-bit indices",
                        j, (unsigned long long)nvj);
    srs_budget wk; /* the input's mapped pages are dropped as a transform's are */
    srs_budget_begin(ctx, &wk);
    const void *map;
    size_t maplen;
    srs_file_mapping(f, &map, &maplen);
    srs_budget_add_map(&wk, map, maplen);
    orig_ranks orig;
    srs_store_alloc(ctx, &wk.pool, 0, &orig.bits);
    srs_store_alloc(ctx, &wk.pool, 0, &orig.below);
    srs_mesh_writer *mw = NULL;
    uint32_t *tri = srs_malloc(ctx, 3 * CHUNK * sizeof *tri);
    double *buf = srs_malloc(ctx, 3 * CHUNK * sizeof *buf);
    uint64_t *idx = srs_malloc(ctx, CHUNK * sizeof *idx);
    if (!tri || !buf || !idx) rc = SRS_E_NOMEM;
    /* the untrusted section is checked whole before the first byte is written */
    if (!rc && opts->original_order)
        rc = orig_ranks_build(ctx, f, &wk.pool, nvj, srs_level_vertex_count(m, srs_file_desc(f)->levels),
                              idx, &orig);
    srs_mesh_write_opts wo = {opts->format, opts->binary, opts->ply_float64};
    int ordered = opts->original_order || opts->shuffled;
    srs_meter pm; /* vertices and faces written; the reorderings count their buckets */
    if (!ordered) srs_meter_begin(&pm, ctx, "export elements", nvj + nfj);
    if (!rc) rc = srs_mesh_writer_open_opts(ctx, sink, &wo, nvj, nfj, &mw);
    if (!rc && ordered)
        rc = write_ordered(ctx, f, opts, &wk, opts->original_order ? &orig : NULL, nvj, nfj, mw, buf, tri);
    if (!rc && !ordered) rc = write_vertices_canonical(ctx, f, j, mw, buf, &pm);
    if (!rc && !ordered) srs_meter_at(&pm, nvj);
    if (!rc && !ordered) rc = write_faces(ctx, m, j, NULL, mw, tri, &pm);
    if (!rc) rc = srs_mesh_writer_finish(mw);
    if (!rc && !ordered) srs_meter_end(&pm);
    srs_mesh_writer_free(mw);
    orig_ranks_free(ctx, &orig);
    srs_free(ctx, tri);
    srs_free(ctx, buf);
    srs_free(ctx, idx);
    srs_budget_end(ctx, &wk);
    return rc;
}

/* ---- in memory ------------------------------------------------------------ */

/* The counts of M^level, checked; SRS_OK or the error. */
static int flat_counts(srs_ctx *ctx, srs_file *f, unsigned level, uint64_t *nv, uint64_t *nf)
{
    const srs_basemesh *m = srs_file_mesh(f);
    int rc = srs_file_require_kind(f, SRS_KIND_GEOMETRY);
    if (rc) return rc;
    if (level > srs_file_desc(f)->levels)
        return srs_fail(ctx, SRS_E_ARG, "level %u requested but the file has %u levels", level,
                        srs_file_desc(f)->levels);
    *nv = srs_level_vertex_count(m, level);
    *nf = (uint64_t)m->nf << (2 * level);
    if (*nv > UINT32_MAX || *nf > UINT32_MAX)
        return srs_fail(ctx, SRS_E_LIMIT, "M^%u has %llu vertices and %llu faces; 32-bit indices needed",
                        level, (unsigned long long)*nv, (unsigned long long)*nf);
    return SRS_OK;
}

/* Positions (canonical order: base, then levels 1..j) and faces of M^level
 * into pos[3 nv] and tri[3 nf], in reported steps (either may be spilled). */
static int flat_fill(srs_ctx *ctx, srs_file *f, unsigned level, uint64_t nf, double *pos, uint32_t *tri)
{
    const srs_basemesh *m = srs_file_mesh(f);
    uint64_t at = 0;
    int rc = SRS_OK;
    for (unsigned l = 0; !rc && l <= level; l++) {
        uint64_t count = srs_level_new_count(m, l);
        for (uint64_t k = 0; !rc && k < count; k += CHUNK) {
            uint64_t n = count - k < CHUNK ? count - k : CHUNK;
            rc = srs_file_read(f, l, k, n, pos + 3 * (at + k));
            srs_rss_touch(ctx, 2 * n * 3 * sizeof *pos);
        }
        at += count;
    }
    srs_face_iter it;
    memset(&it, 0, sizeof it);
    for (uint64_t k = 0, got; !rc && k < nf; k += got) {
        if (!(got = srs_level_faces_next(m, level, &it, tri + 3 * k, nf - k < CHUNK ? nf - k : CHUNK)))
            rc = srs_fail(ctx, SRS_E_GENERIC, "M^%u: face iterator ended at %llu of %llu faces", level,
                          (unsigned long long)k, (unsigned long long)nf);
        srs_rss_touch(ctx, got * 3 * sizeof *tri);
    }
    return rc;
}

int srs_file_flatmesh(srs_ctx *ctx, srs_file *f, unsigned level, srs_flatmesh *out)
{
    memset(out, 0, sizeof *out);
    uint64_t nv, nf;
    int rc = flat_counts(ctx, f, level, &nv, &nf);
    if (rc) return rc;
    out->pos = srs_malloc(ctx, (size_t)nv * 3 * sizeof *out->pos);
    out->tri = srs_malloc(ctx, (size_t)nf * 3 * sizeof *out->tri);
    if (!out->pos || !out->tri) rc = srs_fail(ctx, SRS_E_NOMEM, "out of memory for M^%u (%llu faces)",
                                              level, (unsigned long long)nf);
    if (!rc) rc = flat_fill(ctx, f, level, nf, out->pos, out->tri);
    if (rc) {
        srs_flatmesh_free(ctx, out);
        return rc;
    }
    out->nv = nv;
    out->nf = nf;
    return SRS_OK;
}

int srs_file_flatmesh_pool(srs_ctx *ctx, srs_file *f, unsigned level, srs_store_pool *pool, srs_store *pos,
                           srs_store *tri, srs_flatmesh *out)
{
    memset(out, 0, sizeof *out);
    srs_store_alloc(ctx, pool, 0, pos);
    srs_store_alloc(ctx, pool, 0, tri);
    uint64_t nv, nf;
    int rc = flat_counts(ctx, f, level, &nv, &nf);
    if (!rc) rc = srs_store_alloc_xyz(ctx, pool, nv, pos);
    if (!rc) rc = srs_store_alloc(ctx, pool, (size_t)nf * 3 * sizeof(uint32_t), tri);
    if (!rc) rc = flat_fill(ctx, f, level, nf, pos->data, tri->data);
    if (rc) {
        srs_store_free(ctx, pos);
        srs_store_free(ctx, tri);
        return rc;
    }
    out->nv = nv;
    out->nf = nf;
    out->pos = pos->data;
    out->tri = tri->data;
    return SRS_OK;
}
