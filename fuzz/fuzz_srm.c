/*
 * fuzz_srm.c -- the container reader, for both kinds (.srm geometry and .srw
 * wavelet files are read by the same code): open through the mapped path (a
 * memory file) and the spooled path (a pipe), read every level record by
 * record range and patch by patch, level params, meta, original indices,
 * statistics, full verification; then what each kind feeds: export of the
 * finest level (geometry) or the inverse transform (wavelet).
 *
 * Every section and block carries an XXH3 checksum, which a mutation almost
 * always breaks; so each input runs twice: as given (the checksum checks) and
 * with every checksum recomputed over the mutated bytes (repair()), which
 * lets mutations reach the structural checks behind the checksums.
 */
#include "fuzz.h"
#include "core/checksum.h"
#include "container/container_fmt.h"
#include "convert/export.h"
#include "pass/transform.h"

#include <fcntl.h>
#include <string.h>

enum { CHUNK = 1024, PATCHES = 64 };

/* [off, off + len) lies within n bytes (overflow-safe). */
static int inside(uint64_t n, uint64_t off, uint64_t len) { return off <= n && len <= n - off; }

/* Recomputes the block checksums (index entry and block header) and the
 * index checksum of the level section whose table entry is e. */
static void repair_blocks(uint8_t *b, size_t n, uint8_t *e)
{
    uint64_t off = srsf_get64(e + 8), idx = srsf_get64(e + 32);
    if (!inside(n, off, SRSF_SECTION_HDR)) return;
    uint64_t nb = srsf_get64(b + off + 32);
    if (nb > n / SRSF_INDEX_ENTRY || !inside(n, idx, nb * SRSF_INDEX_ENTRY)) return;
    for (uint64_t i = 0; i < nb; i++) {
        uint8_t *ie = b + idx + i * SRSF_INDEX_ENTRY;
        uint64_t boff = srsf_get64(ie), stored = srsf_get64(ie + 16);
        if (!inside(n, boff, SRSF_BLOCK_HDR) || !inside(n, boff + SRSF_BLOCK_HDR, stored)) continue;
        uint64_t sum = srs_checksum(b + boff + SRSF_BLOCK_HDR, (size_t)stored);
        srsf_put64(ie + 24, sum);
        srsf_put64(b + boff + 32, sum);
    }
    srsf_put64(e + 40, srs_checksum(b + idx, (size_t)(nb * SRSF_INDEX_ENTRY)));
}

/* Best effort: makes every checksum the reader checks match the bytes, inner
 * ones first (blocks, indices, sections, trailer, footer, header). */
static void repair(uint8_t *b, size_t n)
{
    if (n < SRSF_HEADER_BYTES + SRSF_FOOTER_BYTES) return;
    srsf_put64(b + SRSF_H_CHECKSUM, srs_checksum(b, SRSF_H_CHECKSUM));
    uint8_t *ft = b + n - SRSF_FOOTER_BYTES;
    uint64_t toff = srsf_get64(ft), tlen = srsf_get64(ft + 8);
    if (toff >= SRSF_HEADER_BYTES && inside(n - SRSF_FOOTER_BYTES, toff, tlen) &&
        tlen >= SRSF_TRAILER_HDR) {
        uint64_t ns = srsf_get32(b + toff + 4), cap = (tlen - SRSF_TRAILER_HDR) / SRSF_TABLE_ENTRY;
        for (uint64_t i = 0; i < (ns < cap ? ns : cap); i++) {
            uint8_t *e = b + toff + SRSF_TRAILER_HDR + i * SRSF_TABLE_ENTRY;
            uint64_t off = srsf_get64(e + 8), len = srsf_get64(e + 16);
            if (!inside(toff, off, len)) continue;
            if (srsf_get32(e) == SRSF_TAG_LEVL) repair_blocks(b, n, e);
            srsf_put64(e + 24, srs_checksum(b + off, (size_t)len));
        }
        srsf_put64(ft + 16, srs_checksum(b + toff, (size_t)tlen));
    }
    srsf_put64(ft + 24, srs_checksum(ft, 24));
}

/* Reads every record of every level; returns the first error (or SRS_OK). */
static int read_levels(srs_file *f, double *buf, double *pbuf, uint64_t pcap)
{
    const srs_basemesh *m = srs_file_mesh(f);
    unsigned levels = srs_file_desc(f)->levels;
    int first = SRS_OK;
    for (unsigned l = 0; l <= levels; l++) {
        uint64_t count = srs_level_new_count(m, l);
        for (uint64_t at = 0; at < count; at += CHUNK) {
            int rc = srs_file_read(f, l, at, count - at < CHUNK ? count - at : CHUNK, buf);
            if (rc && !first) first = rc;
            if (rc) break;
        }
        for (uint32_t face = 0; l >= 1 && face < m->nf && face < PATCHES; face++) {
            if (srs_patch_level_count(m, l, face) > pcap) continue;
            int rc = srs_file_read_patch(f, l, face, pbuf);
            if (rc && !first) first = rc;
        }
        double p[SRS_LEVEL_PARAMS_MAX];
        unsigned np = 99;
        FZ_ASSERT(srs_file_level_params(f, l, p, &np) == SRS_OK && np <= SRS_LEVEL_PARAMS_MAX);
    }
    FZ_ASSERT(srs_file_read(f, levels + 1, 0, 1, buf) == SRS_E_ARG);
    return first;
}

static int read_extras(srs_file *f)
{
    const char *k, *v;
    for (unsigned i = 0; srs_file_meta_at(f, i, &k, &v); i++) FZ_ASSERT(k[0] && srs_file_meta(f, k));
    if (!srs_file_has_orig_index(f)) return SRS_OK;
    uint64_t total = srs_level_vertex_count(srs_file_mesh(f), srs_file_desc(f)->levels);
    uint64_t idx[CHUNK];
    for (uint64_t at = 0; at < total; at += CHUNK) {
        int rc = srs_file_orig_index(f, at, total - at < CHUNK ? total - at : CHUNK, idx);
        if (rc) return rc;
    }
    return SRS_OK;
}

/* What the commands do next with an opened file of each kind. */
static void consume(srs_ctx *ctx, srs_file *f)
{
    uint64_t bytes = 0;
    if (srs_file_desc(f)->kind == SRS_KIND_GEOMETRY) {
        srs_export_opts eo = {.level = srs_file_desc(f)->levels, .format = SRS_FMT_PLY, .binary = 1,
                              .original_order = srs_file_has_orig_index(f)};
        if (srs_export_mesh(ctx, f, &eo, fz_null_sink(&bytes)) == SRS_OK) {
            FZ_ASSERT(bytes > 0);
            /* the same order through many small buckets: the same length */
            srs_limits keep = srs_ctx_limits(ctx), tiny = keep;
            tiny.mem_budget = 4096;
            srs_ctx_set_limits(ctx, &tiny);
            uint64_t again = 0;
            if (srs_export_mesh(ctx, f, &eo, fz_null_sink(&again)) == SRS_OK) FZ_ASSERT(again == bytes);
            srs_ctx_set_limits(ctx, &keep);
        }
        FZ_ASSERT(srs_file_require_kind(f, SRS_KIND_WAVELET) == SRS_E_KIND);
    } else {
        srs_transform_opts to = srs_transform_defaults();
        srs_transform_inverse(ctx, f, fz_null_sink(&bytes), &to, NULL);
        FZ_ASSERT(srs_file_require_kind(f, SRS_KIND_GEOMETRY) == SRS_E_KIND);
    }
}

static void exercise(srs_ctx *ctx, srs_file *f)
{
    const srs_basemesh *m = srs_file_mesh(f);
    const srs_container_desc *d = srs_file_desc(f);
    srs_file_stats st;
    srs_file_stats_get(f, &st);
    FZ_ASSERT(d->levels <= srs_ctx_limits(ctx).max_levels);
    FZ_ASSERT(st.vertices == srs_level_vertex_count(m, d->levels));
    FZ_ASSERT(st.vertices <= srs_ctx_limits(ctx).max_vertices);
    uint64_t pcap = 1 << 12;
    double *buf = malloc(CHUNK * 3 * sizeof *buf), *pbuf = malloc(pcap * 3 * sizeof *pbuf);
    if (!buf || !pbuf) abort();
    int rc_read = read_levels(f, buf, pbuf, pcap);
    int rc_extra = read_extras(f);
    int rc_verify = srs_file_verify(f);
    /* verify checks everything the reads check: if it passes, they did */
    if (rc_verify == SRS_OK) FZ_ASSERT(rc_read == SRS_OK && rc_extra == SRS_OK);
    free(buf);
    free(pbuf);
    consume(ctx, f);
}

/* Opens the bytes through a pipe (the spool path); -1 if they do not fit. */
static int open_spooled(srs_ctx *ctx, const uint8_t *data, size_t size, srs_file **out)
{
    int p[2];
    if (pipe(p) != 0) abort();
    if (size > 65536 && fcntl(p[1], F_SETPIPE_SZ, (int)size) < (int)size) {
        close(p[0]);
        close(p[1]);
        return -1;
    }
    for (size_t at = 0; at < size;) {
        ssize_t k = write(p[1], data + at, size - at);
        if (k <= 0) abort();
        at += (size_t)k;
    }
    close(p[1]);
    int rc = srs_file_open_fd(ctx, p[0], out);
    close(p[0]);
    return rc;
}

static int run(const uint8_t *data, size_t size, int spool_too)
{
    srs_ctx *ctx = fz_ctx(1u << 18);
    int fd = fz_memfd(data, size);
    srs_file *f = (srs_file *)(uintptr_t)1; /* open must reset it */
    int rc = srs_file_open_fd(ctx, fd, &f);
    close(fd);
    if (rc == SRS_OK) {
        exercise(ctx, f);
        srs_file_close(f);
    } else {
        FZ_ASSERT(f == NULL && srs_ctx_error(ctx) == rc && srs_ctx_message(ctx)[0]);
    }
    if (spool_too) {
        srs_ctx *c2 = fz_ctx(1u << 18);
        srs_file *g = NULL;
        int rc2 = open_spooled(c2, data, size, &g);
        if (rc2 != -1) FZ_ASSERT(rc2 == rc); /* same bytes, same verdict */
        if (g) {
            srs_file_stats st;
            srs_file_stats_get(g, &st);
            FZ_ASSERT(st.spooled && st.file_bytes == size);
            srs_file_close(g);
        }
        srs_ctx_free(c2);
    }
    srs_ctx_free(ctx);
    return rc;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    run(data, size, 0);
    uint8_t *copy = malloc(size ? size : 1);
    if (!copy) abort();
    memcpy(copy, data, size);
    repair(copy, size);
    run(copy, size, 1);
    free(copy);
    return 0;
}
