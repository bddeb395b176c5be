/*
 * test_pwrite.c -- one container written in parts by P simulated processes
 * (src/container/container_pwrite.c): the plan's ranges tile every level, heads travel
 * to the rank that owns their block, and the file assembled from the parts
 * at their offsets is byte-identical to srs_writer's, for every kind, scalar,
 * compression, blocking, optional section and partition (P > faces too).
 */
#include "container/container_pwrite.h"
#include "container/container_fmt.h"
#include "faults.h"
#include "testutil.h"
#include "util.h"

#include <fcntl.h>
#include <stdint.h>
#include <unistd.h>

/* ---- helpers ------------------------------------------------------------ */

/* a positioned in-memory file */
typedef struct {
    uint8_t *p;
    size_t n, cap;
    int fail_after; /* > 0: that many writes succeed, then SRS_E_IO */
} pfile;

static int pfile_write_at(void *opaque, const void *buf, size_t len, uint64_t off)
{
    pfile *f = opaque;
    if (f->fail_after && --f->fail_after == 0) return SRS_E_IO;
    if (off + len > f->cap) {
        size_t cap = f->cap ? f->cap : 4096;
        while (cap < off + len) cap *= 2;
        uint8_t *q = realloc(f->p, cap);
        if (!q) return SRS_E_NOMEM;
        memset(q + f->cap, 0xEE, cap - f->cap); /* bytes nobody wrote show up */
        f->p = q;
        f->cap = cap;
    }
    memcpy(f->p + off, buf, len);
    if (off + len > f->n) f->n = (size_t)(off + len);
    return SRS_OK;
}

static srs_psink pfile_sink(pfile *f)
{
    srs_psink s = {pfile_write_at, f};
    return s;
}

enum { M_TETRA, M_SQUARE, M_OCTA, M_ICOSA, M_DISK, M__COUNT };

static int make_mesh(srs_ctx *ctx, int which, srs_basemesh *m)
{
    static const char *names[] = {"octahedron", "icosahedron", "disk"};
    if (which == M_TETRA) return tu_small_mesh(ctx, TU_TETRA, m);
    if (which == M_SQUARE) return tu_small_mesh(ctx, TU_SQUARE, m);
    return tu_builtin_mesh(ctx, names[which - M_OCTA], m);
}

typedef struct {
    int params, orig, meta, smooth;
    uint64_t block_bytes; /* 0 = default */
} extras;

static int write_extras(srs_writer *w, const srs_basemesh *m, const srs_container_desc *d,
                        const extras *x)
{
    int rc = SRS_OK;
    for (unsigned l = 0; !rc && x->params && l <= d->levels; l++) {
        double p[4] = {l + 0.5, -1.0 * l, 1e-3 * l, 7};
        rc = srs_writer_level_params(w, l, p, 1 + l % 4);
    }
    if (!rc && x->orig) {
        uint64_t v = srs_level_vertex_count(m, d->levels);
        for (uint64_t i = 0; !rc && i < v; i++) {
            uint64_t o = v - 1 - i;
            rc = srs_writer_orig_index(w, &o, 1);
        }
    }
    if (!rc && x->meta) rc = srs_writer_meta(w, "producer", "test_pwrite");
    return rc;
}

/* The reference: srs_writer, records from tu_record_val(). */
static int write_seq(srs_ctx *ctx, const srs_basemesh *m, const srs_container_desc *d,
                     const extras *x, tu_membuf *out)
{
    srs_writer *w;
    int rc = srs_writer_open(ctx, tu_membuf_sink(out), d, m, &w);
    if (rc) return rc;
    for (unsigned l = 1; !rc && l <= d->levels; l++) {
        uint64_t n = srs_level_new_count(m, l);
        double *buf = malloc(n * 24);
        tu_record_fill(buf, l, 0, n, x->smooth);
        if (x->block_bytes) rc = srs_writer_block_bytes(w, x->block_bytes);
        if (!rc) rc = srs_writer_level_begin(w, l);
        if (!rc) rc = srs_writer_put(w, buf, n);
        if (!rc) rc = srs_writer_level_end(w);
        free(buf);
    }
    if (!rc) rc = write_extras(w, m, d, x);
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    return rc;
}

/* Encodes level l on every simulated rank: each owns the records of its
 * faces, ships its head to the rank named by the plan (a memcpy), then puts
 * its own records after the head and the heads it received, in odd chunks. */
static int encode_level(const srs_pwplan *plan, srs_pwpart **part, unsigned P, unsigned l, int smooth,
                        uint64_t *seed)
{
    srs_pw_range *rg = calloc(P, sizeof *rg);
    double **own = calloc(P, sizeof *own), **recv = calloc(P, sizeof *recv);
    uint64_t *nrecv = calloc(P, sizeof *nrecv);
    int rc = SRS_OK, bad = 0;
    for (unsigned r = 0; !rc && r < P; r++) {
        rc = srs_pwplan_range(plan, l, r, &rg[r]);
        own[r] = malloc((rg[r].count + 1) * 24);
        tu_record_fill(own[r], l, rg[r].first, rg[r].count, smooth);
        recv[r] = malloc((rg[r].enc_count + 1) * 24);
    }
    for (unsigned q = 0; !rc && q < P; q++) { /* the one exchange */
        if (!rg[q].head) continue;
        unsigned d = rg[q].head_to;
        if (d >= q || q < rg[d].tail_from || q >= rg[d].tail_from + rg[d].tail_ranks) bad = 1;
        if (bad) break;
        memcpy(recv[d] + 3 * nrecv[d], own[q], rg[q].head * 24);
        nrecv[d] += rg[q].head;
    }
    for (unsigned r = 0; !rc && !bad && r < P; r++) {
        uint64_t mine = rg[r].count - rg[r].head;
        if (rg[r].enc_count != (rg[r].block_count ? mine : 0) + nrecv[r]) bad = 1;
        rc = srs_pwpart_level_begin(part[r], l);
        const double *src[2] = {own[r] + 3 * rg[r].head, recv[r]};
        uint64_t cnt[2] = {rg[r].block_count ? mine : 0, nrecv[r]};
        for (int s = 0; s < 2 && !rc; s++)
            for (uint64_t i = 0; !rc && i < cnt[s];) {
                uint64_t k = 1 + tu_rand(seed) % 97;
                if (k > cnt[s] - i) k = cnt[s] - i;
                rc = srs_pwpart_put(part[r], src[s] + 3 * i, k);
                i += k;
            }
        if (!rc) rc = srs_pwpart_level_end(part[r]);
    }
    for (unsigned r = 0; r < P; r++) {
        free(own[r]);
        free(recv[r]);
    }
    free(own);
    free(recv);
    free(nrecv);
    free(rg);
    return rc ? rc : bad ? SRS_E_GENERIC : SRS_OK;
}

/* Level l's hash chain in rank order and its index gathered (malloc'd);
 * with `release`, each rank drops its bytes once they are hashed. */
static int chain(const srs_pwplan *plan, srs_pwpart **part, unsigned P, unsigned l, int release,
                 uint8_t st[SRS_HASHER_STATE_BYTES], uint8_t **index, uint64_t *nb)
{
    uint64_t B = srs_pwplan_blocks(plan, l);
    *index = malloc(B * SRSF_INDEX_ENTRY + 1);
    *nb = 0;
    int rc = srs_pwplan_hash_start(plan, l, st);
    for (unsigned r = 0; !rc && r < P; r++) {
        const uint8_t *e;
        uint64_t n;
        rc = srs_pwpart_hash(part[r], l, st);
        if (!rc) rc = srs_pwpart_index(part[r], l, &e, &n);
        if (!rc && *nb + n <= B) memcpy(*index + *nb * SRSF_INDEX_ENTRY, e, n * SRSF_INDEX_ENTRY);
        *nb += n;
        if (release) srs_pwpart_release(part[r], l);
    }
    return rc;
}

/* Offsets (an exclusive prefix sum per level), the parts' writes (in rank
 * order or reversed), then rank 0's writer with the chains and indices. */
static int assemble(srs_ctx *ctx, const srs_pwplan *plan, srs_pwpart **part, unsigned P,
                    const extras *x, int reverse, int release, srs_psink out)
{
    const srs_container_desc *d = srs_pwplan_desc(plan);
    uint64_t total[SRS_CONTAINER_MAX_LEVELS + 2] = {0};
    int rc = SRS_OK;
    for (unsigned l = 1; l <= d->levels; l++) {
        uint64_t sec, prefix = 0;
        for (unsigned r = 0; r < P; r++) total[l] += srs_pwpart_bytes(part[r], l);
        rc = srs_pwplan_level_offset(plan, l, total, &sec);
        for (unsigned r = 0; !rc && r < P; r++) {
            rc = srs_pwpart_place(part[r], l, sec + SRSF_SECTION_HDR + prefix);
            prefix += srs_pwpart_bytes(part[r], l);
        }
        for (unsigned i = 0; !rc && i < P; i++)
            rc = srs_pwpart_write(part[reverse ? P - 1 - i : i], l, out);
        if (rc) return rc;
    }
    srs_writer *w;
    rc = srs_writer_open_parts(ctx, out, plan, &w);
    for (unsigned l = 1; !rc && l <= d->levels; l++) {
        uint8_t st[SRS_HASHER_STATE_BYTES], *index;
        uint64_t nb;
        rc = chain(plan, part, P, l, release, st, &index, &nb);
        if (!rc) rc = srs_writer_level_parts(w, l, index, nb, st);
        free(index);
    }
    if (!rc) rc = write_extras(w, srs_pwplan_mesh(plan), d, x);
    if (!rc) rc = srs_writer_finish(w);
    srs_writer_free(w);
    return rc;
}

/* The whole parallel write of the file for a face partition. */
static int write_parts(srs_ctx *ctx, const srs_basemesh *m, const srs_container_desc *d,
                       const extras *x, const uint32_t *bounds, unsigned P, uint64_t seed,
                       pfile *out)
{
    srs_pwplan *plan;
    int rc = srs_pwplan_create(ctx, d, m, x->block_bytes, bounds, P, &plan);
    if (rc) return rc;
    srs_pwpart **part = calloc(P, sizeof *part);
    for (unsigned r = 0; !rc && r < P; r++) rc = srs_pwpart_create(ctx, plan, r, &part[r]);
    /* levels in reverse: each rank may encode them in any order */
    for (unsigned l = d->levels; !rc && l >= 1; l--) rc = encode_level(plan, part, P, l, x->smooth, &seed);
    if (!rc) rc = assemble(ctx, plan, part, P, x, (int)(seed & 1), 0, pfile_sink(out));
    for (unsigned r = 0; r < P; r++) srs_pwpart_free(part[r]);
    free(part);
    srs_pwplan_free(plan);
    return rc;
}

/* even (kind 0) or random (kind 1) face bounds */
static void partition(uint32_t nf, unsigned P, int kind, uint64_t *seed, uint32_t *b)
{
    b[0] = 0;
    b[P] = nf;
    for (unsigned r = 1; r < P; r++)
        b[r] = kind ? (uint32_t)(tu_rand(seed) % (nf + 1)) : (uint32_t)((uint64_t)nf * r / P);
    for (unsigned i = 1; i < P; i++) /* sort */
        for (unsigned j = i; j > 1 && b[j - 1] > b[j]; j--) {
            uint32_t t = b[j];
            b[j] = b[j - 1];
            b[j - 1] = t;
        }
}

static int read_back(srs_ctx *ctx, const uint8_t *p, size_t n, const srs_basemesh *m,
                     unsigned N, int smooth)
{
    char *path = tu_write_temp(p, n, ".srm");
    srs_file *f;
    int rc = path ? srs_file_open_path(ctx, path, &f) : SRS_E_IO;
    if (path) unlink(path);
    free(path);
    if (rc) return rc;
    rc = srs_file_verify(f);
    uint64_t nrec;
    double *all = rc ? NULL : tu_read_all_records(f, &nrec);
    if (!rc && !all) rc = SRS_E_GENERIC;
    double *want = all ? malloc(nrec * 24) : NULL;
    if (want) {
        uint64_t at = m->nv;
        memcpy(want, m->pos, (size_t)m->nv * 24);
        for (unsigned l = 1; l <= N; l++) {
            tu_record_fill(want + 3 * at, l, 0, srs_level_new_count(m, l), smooth);
            at += srs_level_new_count(m, l);
        }
        int sc = srs_file_desc(f)->scalar;
        for (uint64_t i = 3 * m->nv; !rc && i < 3 * nrec; i++)
            if (all[i] != (sc == 4 ? (double)(float)want[i] : want[i])) rc = SRS_E_GENERIC;
    }
    free(want);
    free(all);
    srs_file_close(f);
    return rc;
}

/* ---- tests --------------------------------------------------------------- */

static void test_hasher_state(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_hasher *a = srs_hasher_create(ctx), *b = srs_hasher_create(ctx);
    uint8_t data[5000], st[SRS_HASHER_STATE_BYTES];
    uint64_t seed = 7;
    for (size_t i = 0; i < sizeof data; i++) data[i] = (uint8_t)tu_rand(&seed);
    static const size_t cuts[] = {0, 1, 63, 64, 239, 240, 241, 255, 256, 257, 1023, 1024, 1025, 4999};
    for (size_t c = 0; c < sizeof cuts / sizeof *cuts; c++)
        for (size_t len = cuts[c]; len <= sizeof data; len += 1237) {
            srs_hasher_reset(a);
            srs_hasher_update(a, data, cuts[c]);
            srs_hasher_save(a, st);
            srs_hasher_reset(b);
            srs_hasher_update(b, "junk", 4); /* load replaces whatever b held */
            CHECK(srs_hasher_load(b, st) == 0);
            CHECK(srs_hasher_length(b) == cuts[c]);
            srs_hasher_update(b, data + cuts[c], len - cuts[c]);
            CHECK(srs_hasher_digest(b) == srs_checksum(data, len));
        }
    srs_hasher_save(a, st);
    st[0] ^= 1;
    CHECK(srs_hasher_load(b, st) == -1);
    st[0] ^= 1;
    st[4] ^= 1; /* another xxhash version */
    CHECK(srs_hasher_load(b, st) == -1);
    st[4] ^= 1;
    st[72] = 0xff; /* bufferedSize beyond the buffer */
    st[73] = 0xff;
    CHECK(srs_hasher_load(b, st) == -1);
    srs_hasher_free(ctx, a);
    srs_hasher_free(ctx, b);
    srs_ctx_free(ctx);
}

/* Every record of a level is owned by exactly one rank, every block is
 * encoded by exactly one, and the records a rank encodes are its blocks'. */
static void test_ranges_tile(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint64_t seed = 11;
    int far = 0, whole = 0, empty = 0; /* cases that must be among them */
    for (int mi = 0; mi < M__COUNT; mi++) {
        srs_basemesh m;
        CHECK(make_mesh(ctx, mi, &m) == SRS_OK);
        static const uint64_t caps[] = {0, 1, 100, 700};
        for (int ci = 0; ci < 4; ci++)
            for (uint32_t fpb = 0; fpb <= 3; fpb += 3)
                for (unsigned P = 1; P <= 7; P++)
                    for (int pk = 0; pk < 2; pk++) {
                        srs_container_desc d = {SRS_KIND_GEOMETRY, 4, 4, 0, fpb};
                        uint32_t b[8];
                        partition(m.nf, P, pk, &seed, b);
                        srs_pwplan *plan;
                        CHECK(srs_pwplan_create(ctx, &d, &m, caps[ci], b, P, &plan) == SRS_OK);
                        for (unsigned l = 1; l <= d.levels; l++) {
                            uint64_t R = srs_level_new_count(&m, l), rec = 0, blk = 0, enc = 0;
                            for (unsigned r = 0; r < P; r++) {
                                srs_pw_range g;
                                CHECK(srs_pwplan_range(plan, l, r, &g) == SRS_OK);
                                CHECK(g.first == rec);
                                CHECK(g.head <= g.count);
                                if (g.head && g.head_to + 1 < r) far++;
                                if (g.head == g.count && g.count) whole++;
                                if (!g.count) empty++;
                                rec += g.count;
                                if (g.block_count) {
                                    CHECK(g.block_first == blk);
                                    CHECK(g.enc_first == enc);
                                }
                                blk += g.block_count;
                                enc += g.enc_count;
                            }
                            CHECK(rec == R);
                            CHECK(blk == srs_pwplan_blocks(plan, l));
                            CHECK(enc == R);
                        }
                        srs_pwplan_free(plan);
                    }
        srs_basemesh_free(ctx, &m);
    }
    CHECK(far > 0);   /* heads sent past the neighbour: blocks spanning 3+ ranks */
    CHECK(whole > 0); /* ranks whose every record is a head */
    CHECK(empty > 0); /* more ranks than faces */
    printf("  heads beyond the neighbour %d, all-head ranks %d, empty ranges %d\n", far, whole, empty);
    srs_ctx_free(ctx);
}

/* The core property, over kinds, scalars, compression, blockings, optional
 * sections, meshes and partitions. */
static void test_identical_bytes(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    uint64_t seed = 3;
    int files = 0, readback = 0, multi = 0;
    for (int mi = 0; mi < M__COUNT; mi++) {
        srs_basemesh m;
        CHECK(make_mesh(ctx, mi, &m) == SRS_OK);
        unsigned N = mi == M_ICOSA || mi == M_DISK ? 3 : 4;
        static const struct { int kind, scalar; } ks[] = {
            {SRS_KIND_GEOMETRY, 4}, {SRS_KIND_GEOMETRY, 8}, {SRS_KIND_WAVELET, 8}};
        static const uint64_t caps[] = {0, 1, 240, 2000};
        for (int ki = 0; ki < 3; ki++)
            for (int z = 0; z < 2; z++)
                for (int ci = 0; ci < 4; ci++)
                    for (uint32_t fpb = 0; fpb <= 3; fpb += 3) {
                        srs_container_desc d = {ks[ki].kind, ks[ki].scalar, N, z ? 3 : 0, fpb};
                        extras x = {ks[ki].kind == SRS_KIND_WAVELET, (ci + ki) % 2, ci % 3 == 0,
                                    ci % 2, caps[ci]};
                        tu_membuf ref = {0};
                        CHECK(write_seq(ctx, &m, &d, &x, &ref) == SRS_OK);
                        for (unsigned P = 1; P <= 5; P++)
                            for (int pk = 0; pk < 2; pk++) {
                                uint32_t b[6];
                                partition(m.nf, P, pk, &seed, b);
                                pfile out = {0};
                                int rc = write_parts(ctx, &m, &d, &x, b, P, tu_rand(&seed), &out);
                                CHECK_MSG(rc == SRS_OK, "mesh %d kind %d z %d cap %d fpb %u P %u: %s",
                                          mi, ki, z, ci, fpb, P, srs_ctx_message(ctx));
                                CHECK_MSG(out.n == ref.len && !memcmp(out.p, ref.data, ref.len),
                                          "mesh %d kind %d z %d cap %d fpb %u P %u pk %d: %zu vs %zu bytes",
                                          mi, ki, z, ci, fpb, P, pk, out.n, ref.len);
                                files++;
                                if (P == 3 && pk == 1) {
                                    CHECK(read_back(ctx, out.p, out.n, &m, N, x.smooth) == SRS_OK);
                                    readback++;
                                }
                                free(out.p);
                            }
                        srs_pwplan *plan;
                        uint32_t b1[2] = {0, m.nf};
                        CHECK(srs_pwplan_create(ctx, &d, &m, x.block_bytes, b1, 1, &plan) == SRS_OK);
                        if (srs_pwplan_blocks(plan, N) > m.nf) multi++;
                        srs_pwplan_free(plan);
                        tu_membuf_free(&ref);
                    }
        srs_basemesh_free(ctx, &m);
    }
    CHECK(files == M__COUNT * 3 * 2 * 4 * 2 * 10);
    CHECK(readback > 0);
    CHECK(multi > 0); /* patches cut into several blocks were among them */
    srs_ctx_free(ctx);
}

/* Through a real file descriptor (pwrite), rank 0 last. */
static void test_fd_psink(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_OCTA, &m) == SRS_OK);
    srs_container_desc d = {SRS_KIND_WAVELET, 8, 4, 3, 0};
    extras x = {1, 1, 1, 1, 300};
    tu_membuf ref = {0};
    CHECK(write_seq(ctx, &m, &d, &x, &ref) == SRS_OK);
    /* garbage of the final size: every byte must be written by some rank */
    unsigned char *junk = malloc(ref.len);
    memset(junk, 0xAA, ref.len);
    char *path = tu_write_temp(junk, ref.len, ".srw");
    free(junk);
    int fd = open(path, O_RDWR);
    CHECK(fd >= 0);
    uint32_t b[4] = {0, 1, 5, 8};
    srs_pwplan *plan;
    CHECK(srs_pwplan_create(ctx, &d, &m, x.block_bytes, b, 3, &plan) == SRS_OK);
    srs_pwpart *part[3];
    uint64_t seed = 5;
    for (unsigned r = 0; r < 3; r++) CHECK(srs_pwpart_create(ctx, plan, r, &part[r]) == SRS_OK);
    for (unsigned l = 1; l <= d.levels; l++) CHECK(encode_level(plan, part, 3, l, 1, &seed) == SRS_OK);
    srs_fd_psink fs = {ctx, fd};
    CHECK(assemble(ctx, plan, part, 3, &x, 1, 1, srs_psink_fd(&fs)) == SRS_OK);
    close(fd);
    size_t n;
    unsigned char *got = tu_read_file(path, &n);
    CHECK(got && n == ref.len && !memcmp(got, ref.data, n));
    /* released levels refuse what needs their bytes */
    CHECK(srs_pwpart_write(part[1], 1, srs_psink_fd(&fs)) == SRS_E_ARG);
    uint8_t st[SRS_HASHER_STATE_BYTES];
    CHECK(srs_pwplan_hash_start(plan, 1, st) == SRS_OK);
    CHECK(srs_pwpart_hash(part[0], 1, st) == SRS_E_ARG);
    /* a failing descriptor */
    srs_fd_psink bad = {ctx, -1};
    CHECK(srs_fd_psink_write(&bad, "x", 1, 0) == SRS_E_IO);
    for (unsigned r = 0; r < 3; r++) srs_pwpart_free(part[r]);
    srs_pwplan_free(plan);
    free(got);
    unlink(path);
    free(path);
    tu_membuf_free(&ref);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

static void test_bad_arguments(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_OCTA, &m) == SRS_OK);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 8, 3, 0, 0};
    srs_pwplan *plan = NULL;
    uint32_t ok[3] = {0, 4, 8}, b0[3] = {1, 4, 8}, bn[3] = {0, 4, 7}, dec[4] = {0, 5, 4, 8};
    CHECK(srs_pwplan_create(ctx, &d, &m, 0, NULL, 2, &plan) == SRS_E_ARG && !plan);
    CHECK(srs_pwplan_create(ctx, &d, &m, 0, ok, 0, &plan) == SRS_E_ARG);
    CHECK(srs_pwplan_create(ctx, &d, &m, 0, b0, 2, &plan) == SRS_E_ARG);
    CHECK(srs_pwplan_create(ctx, &d, &m, 0, bn, 2, &plan) == SRS_E_ARG);
    CHECK(srs_pwplan_create(ctx, &d, &m, 0, dec, 3, &plan) == SRS_E_ARG);
    srs_container_desc bad = d;
    bad.scalar = 5;
    CHECK(srs_pwplan_create(ctx, &bad, &m, 0, ok, 2, &plan) == SRS_E_ARG);
    bad = d;
    bad.levels = 31;
    CHECK(srs_pwplan_create(ctx, &bad, &m, 0, ok, 2, &plan) == SRS_E_LIMIT && !plan);
    CHECK(srs_pwplan_create(ctx, &d, &m, 0, ok, 2, &plan) == SRS_OK);

    srs_pw_range g;
    CHECK(srs_pwplan_range(plan, 0, 0, &g) == SRS_E_ARG);
    CHECK(srs_pwplan_range(plan, 4, 0, &g) == SRS_E_ARG);
    CHECK(srs_pwplan_range(plan, 1, 2, &g) == SRS_E_ARG);
    uint64_t off, tot[5] = {0, 12, 0, 0, 0};
    CHECK(srs_pwplan_level_offset(plan, 0, tot, &off) == SRS_E_ARG);
    CHECK(srs_pwplan_level_offset(plan, 5, tot, &off) == SRS_E_ARG);
    CHECK(srs_pwplan_level_offset(plan, 2, tot, &off) == SRS_E_ARG); /* 12: not a part size */
    CHECK(srs_pwplan_level_offset(plan, 1, NULL, &off) == SRS_OK && off == 128 + 40 + 6 * 24 + 8 * 12);
    uint8_t st[SRS_HASHER_STATE_BYTES];
    CHECK(srs_pwplan_hash_start(plan, 0, st) == SRS_E_ARG);

    srs_pwpart *p = NULL;
    CHECK(srs_pwpart_create(ctx, plan, 2, &p) == SRS_E_ARG && !p);
    CHECK(srs_pwpart_create(ctx, plan, 0, &p) == SRS_OK);
    double rec[3 * 200] = {0};
    CHECK(srs_pwpart_put(p, rec, 1) == SRS_E_ARG);   /* outside a level */
    CHECK(srs_pwpart_level_end(p) == SRS_E_ARG);
    CHECK(srs_pwpart_level_begin(p, 4) == SRS_E_ARG);
    CHECK(srs_pwplan_range(plan, 1, 0, &g) == SRS_OK);
    CHECK(srs_pwpart_level_begin(p, 1) == SRS_OK);
    CHECK(srs_pwpart_level_begin(p, 2) == SRS_E_ARG); /* one at a time */
    CHECK(srs_pwpart_place(p, 1, 4096) == SRS_E_ARG); /* not encoded yet */
    CHECK(srs_pwpart_put(p, rec, g.enc_count + 1) == SRS_E_ARG);
    CHECK(srs_pwpart_put(p, rec, g.enc_count - 1) == SRS_OK);
    CHECK(srs_pwpart_level_end(p) == SRS_E_ARG);     /* one record short */
    CHECK(srs_pwpart_put(p, rec, 1) == SRS_OK);
    CHECK(srs_pwpart_level_end(p) == SRS_OK);
    CHECK(srs_pwpart_level_begin(p, 1) == SRS_E_ARG); /* twice */
    const uint8_t *e;
    uint64_t n;
    pfile out = {0};
    CHECK(srs_pwpart_index(p, 1, &e, &n) == SRS_E_ARG);            /* not placed */
    CHECK(srs_pwpart_write(p, 1, pfile_sink(&out)) == SRS_E_ARG);  /* not placed */
    CHECK(srs_pwpart_place(p, 1, 4100) == SRS_E_ARG);              /* not 8-aligned */
    CHECK(srs_pwpart_place(p, 1, 4096) == SRS_OK);
    CHECK(srs_pwpart_place(p, 1, 4096) == SRS_E_ARG);              /* twice */
    out.fail_after = 1;
    CHECK(srs_pwpart_write(p, 1, pfile_sink(&out)) == SRS_E_IO);
    memset(st, 0, sizeof st);
    CHECK(srs_pwpart_hash(p, 1, st) == SRS_E_ARG);                 /* not a state */
    CHECK(srs_pwpart_hash(p, 2, st) == SRS_E_ARG);                 /* not encoded */

    /* rank 0's writer */
    srs_writer *w;
    tu_membuf seq = {0};
    CHECK(srs_writer_open(ctx, tu_membuf_sink(&seq), &d, &m, &w) == SRS_OK);
    CHECK(srs_writer_level_parts(w, 1, e, 1, st) == SRS_E_ARG);    /* not in parts mode */
    srs_writer_free(w);
    srs_psink none = {NULL, NULL};
    CHECK(srs_writer_open_parts(ctx, none, plan, &w) == SRS_E_ARG && !w);
    CHECK(srs_writer_open_parts(ctx, pfile_sink(&out), NULL, &w) == SRS_E_ARG);
    CHECK(srs_writer_open_parts(ctx, pfile_sink(&out), plan, &w) == SRS_OK);
    CHECK(srs_writer_level_begin(w, 1) == SRS_E_ARG);
    CHECK(srs_writer_block_bytes(w, 100) == SRS_E_ARG);
    CHECK(srs_writer_finish(w) == SRS_E_ARG);                      /* levels missing */
    srs_writer_free(w);
    srs_pwpart_free(p);
    srs_pwplan_free(plan);
    free(out.p);
    tu_membuf_free(&seq);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* Rank 0's writer for plan, opened afresh, given level 1's parts: the
 * result of srs_writer_level_parts (the opening must succeed). */
static int level1_parts(srs_ctx *ctx, const srs_pwplan *plan, pfile *out, const uint8_t *index,
                        uint64_t nb, const uint8_t *st)
{
    srs_writer *w = NULL;
    CHECK(srs_writer_open_parts(ctx, pfile_sink(out), plan, &w) == SRS_OK);
    int rc = w ? srs_writer_level_parts(w, 1, index, nb, st) : SRS_E_GENERIC;
    srs_writer_free(w);
    return rc;
}

/* Rank 0 refuses an index or a hash state that does not describe the
 * parts: a part placed at the wrong offset, a missing block, a chain that
 * skipped a rank. */
static void test_level_parts_checked(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_ICOSA, &m) == SRS_OK);
    srs_container_desc d = {SRS_KIND_GEOMETRY, 4, 2, 0, 0};
    uint32_t b[3] = {0, 7, 20};
    srs_pwplan *plan;
    CHECK(srs_pwplan_create(ctx, &d, &m, 100, b, 2, &plan) == SRS_OK);
    srs_pwpart *part[2];
    uint64_t seed = 9;
    for (unsigned r = 0; r < 2; r++) CHECK(srs_pwpart_create(ctx, plan, r, &part[r]) == SRS_OK);
    for (unsigned l = 1; l <= 2; l++) CHECK(encode_level(plan, part, 2, l, 0, &seed) == SRS_OK);
    uint64_t sec, tot[3] = {0};
    CHECK(srs_pwplan_level_offset(plan, 1, tot, &sec) == SRS_OK);
    uint64_t p0 = srs_pwpart_bytes(part[0], 1);
    CHECK(p0 > 0 && srs_pwpart_bytes(part[1], 1) > 0);
    CHECK(srs_pwpart_place(part[0], 1, sec + 40) == SRS_OK);
    CHECK(srs_pwpart_place(part[1], 1, sec + 40 + p0 + 8) == SRS_OK); /* 8 bytes too far */
    uint64_t nb;
    uint8_t *index, st[SRS_HASHER_STATE_BYTES], st0[SRS_HASHER_STATE_BYTES];
    CHECK(chain(plan, part, 2, 1, 0, st, &index, &nb) == SRS_OK);
    CHECK(srs_pwplan_hash_start(plan, 1, st0) == SRS_OK);
    CHECK(srs_pwpart_hash(part[0], 1, st0) == SRS_OK); /* a chain without rank 1 */
    pfile out = {0};
    srs_writer *w;
    CHECK(level1_parts(ctx, plan, &out, index, nb - 1, st) == SRS_E_ARG);
    CHECK(level1_parts(ctx, plan, &out, index, nb, st) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "does not follow") != NULL);
    /* the index made right (rank 1's entries moved back 8 bytes) */
    for (uint64_t j = 0; j < nb; j++)
        if (srsf_get64(index + 32 * j) > sec + 40 + p0) srsf_put64(index + 32 * j, srsf_get64(index + 32 * j) - 8);
    CHECK(level1_parts(ctx, plan, &out, index, nb, st0) == SRS_E_ARG);
    CHECK(strstr(srs_ctx_message(ctx), "hash state") != NULL);
    CHECK(srs_writer_open_parts(ctx, pfile_sink(&out), plan, &w) == SRS_OK);
    CHECK(srs_writer_level_parts(w, 1, index, nb, st) == SRS_OK);
    CHECK(srs_writer_level_parts(w, 1, index, nb, st) == SRS_E_ARG); /* level 2 expected */
    srs_writer_free(w);
    free(index);
    free(out.p);
    for (unsigned r = 0; r < 2; r++) srs_pwpart_free(part[r]);
    srs_pwplan_free(plan);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
}

/* Every allocation of the plan, the parts and rank 0's writer failing in
 * turn: SRS_E_NOMEM, nothing leaked, and the file right once none fails. */
static void test_allocation_failures(void)
{
    tf_alloc a;
    tf_alloc_init(&a);
    srs_ctx *ctx = tf_ctx(&a);
    srs_basemesh m;
    CHECK(make_mesh(ctx, M_OCTA, &m) == SRS_OK);
    srs_container_desc d = {SRS_KIND_WAVELET, 8, 3, 3, 0};
    extras x = {1, 1, 1, 1, 240};
    tu_membuf ref = {0};
    CHECK(write_seq(ctx, &m, &d, &x, &ref) == SRS_OK);
    uint32_t b[4] = {0, 3, 3, 8};
    uint64_t base_blocks = a.live_blocks, k, tolerated = 0;
    for (k = 1; k < 10000; k++) {
        pfile out = {0};
        tf_alloc_arm(&a, k, (int)(k & 1));
        int rc = write_parts(ctx, &m, &d, &x, b, 3, 17, &out);
        uint64_t failures = a.failures;
        tf_alloc_arm(&a, 0, 0);
        /* a part giving back unused room may fail harmlessly: then the file is right */
        CHECK_MSG(rc == SRS_OK || (rc == SRS_E_NOMEM && failures), "allocation %llu: rc %d, %llu failures",
                  (unsigned long long)k, rc, (unsigned long long)failures);
        CHECK_MSG(a.live_blocks == base_blocks, "allocation %llu: %llu blocks leaked",
                  (unsigned long long)k, (unsigned long long)(a.live_blocks - base_blocks));
        if (rc == SRS_OK) CHECK(out.n == ref.len && !memcmp(out.p, ref.data, ref.len));
        tolerated += rc == SRS_OK && failures;
        free(out.p);
        if (!failures || tu_cur_failed) break;
    }
    CHECK(k > 20); /* there were allocations to fail */
    printf("  %llu allocations failed in turn, %llu failures absorbed\n", (unsigned long long)k - 1,
           (unsigned long long)tolerated);
    tu_membuf_free(&ref);
    srs_basemesh_free(ctx, &m);
    srs_ctx_free(ctx);
    tf_alloc_done(&a);
}

int main(void)
{
    RUN(test_hasher_state);
    RUN(test_ranges_tile);
    RUN(test_identical_bytes);
    RUN(test_fd_psink);
    RUN(test_bad_arguments);
    RUN(test_level_parts_checked);
    RUN(test_allocation_failures);
    return test_summary();
}
