/* cmd_dump.c -- `srstream dump IN.srw [-o OUT.csv]`: the coefficients as CSV. */
#include "cmd_transform.h"

#include "mesh/patchorder.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static const char dump_help[] =
    "usage: srstream dump IN.srw|- [-o OUT.csv|-] [options]\n"
    "Writes the wavelet coefficients of a .srw as CSV (default: stdout):\n"
    "  level,vertex,dx,dy,dz,c1,c2,c3\n"
    "one row per odd vertex of every level 1..N (coarse to fine, file order):\n"
    "vertex = the original input index when the file has one, else the flat id\n"
    "in M^N; (dx,dy,dz) = the world detail vector d; (c1,c2,c3) = its local\n"
    "coefficients in the frame (t1,t2,n). Then the base mesh M^0: rows\n"
    "0,vertex,x,y,z,,, and rows f,face,v0,v1,v2,,, (vertex identifiers as above).\n"
    XF_COMMON_HELP;

#define OUTBUF (1 << 20)

typedef struct {
    srs_ctx *ctx;
    srs_file *f;
    srs_fd_sink fs;
    char *buf;
    size_t len;
    int rc;
    uint64_t *orig; /* CHUNK original indices */
} dumper;

static void flush(dumper *d)
{
    if (!d->rc && d->len) d->rc = srs_fd_sink_write(&d->fs, d->buf, d->len);
    d->len = 0;
}

static void out(dumper *d, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void out(dumper *d, const char *fmt, ...)
{
    if (OUTBUF - d->len < 512) flush(d);
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(d->buf + d->len, OUTBUF - d->len, fmt, ap);
    va_end(ap);
    if (n > 0) d->len += (size_t)n;
}

#define CHUNK 4096

/* vertex identifiers of file positions [first, first + n) */
static int ids_at(dumper *d, const srs_basemesh *m, unsigned j, uint64_t first, const srs_gp *gp,
                  size_t n, uint64_t *ids)
{
    if (srs_file_has_orig_index(d->f)) return srs_file_orig_index(d->f, first, n, ids);
    unsigned N = srs_file_desc(d->f)->levels, sh = N - j;
    for (size_t i = 0; i < n; i++) {
        if (j == 0) { ids[i] = first + i; continue; } /* base vertices: same id at every level */
        srs_gp p = {gp[i].f, gp[i].u << sh, gp[i].v << sh, gp[i].w << sh};
        ids[i] = srs_gp_id(m, N, p);
    }
    return SRS_OK;
}

static int visit(void *opaque, const srs_basemesh *m, unsigned j, const double *coef,
                 const double *detail, const double *fine)
{
    (void)fine;
    dumper *d = opaque;
    srs_gp gp[CHUNK];
    uint64_t pos = srs_level_vertex_count(m, j - 1), k = 0; /* file position, record */
    for (uint32_t f = 0; f < m->nf && !d->rc; f++) {
        srs_porder it;
        size_t got;
        srs_porder_init(&it, m, j, f);
        while (!d->rc && (got = srs_porder_next(&it, gp, CHUNK)) > 0) {
            if ((d->rc = ids_at(d, m, j, pos, gp, got, d->orig))) break;
            for (size_t i = 0; i < got; i++, k++) {
                const double *x = detail + 3 * k, *c = coef + 3 * k;
                out(d, "%u,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", j,
                    (unsigned long long)d->orig[i], x[0], x[1], x[2], c[0], c[1], c[2]);
            }
            pos += got;
        }
    }
    return d->rc;
}

static int dump_base(dumper *d)
{
    const srs_basemesh *m = srs_file_mesh(d->f);
    uint64_t *vid = malloc(((size_t)m->nv + 1) * sizeof *vid);
    if (!vid) return srs_fail(d->ctx, SRS_E_NOMEM, "out of memory");
    int rc = ids_at(d, m, 0, 0, NULL, m->nv, vid);
    for (uint32_t v = 0; v < m->nv && !rc; v++) {
        double x[3];
        if ((rc = srs_file_read(d->f, 0, v, 1, x))) break;
        out(d, "0,%llu,%.17g,%.17g,%.17g,,,\n", (unsigned long long)vid[v], x[0], x[1], x[2]);
    }
    for (uint32_t f = 0; f < m->nf && !rc; f++)
        out(d, "f,%u,%llu,%llu,%llu,,,\n", f, (unsigned long long)vid[m->fv[3 * f]],
            (unsigned long long)vid[m->fv[3 * f + 1]], (unsigned long long)vid[m->fv[3 * f + 2]]);
    free(vid);
    return rc;
}

int cmd_dump(int argc, char **argv)
{
    const char *in = NULL, *outp = "-", *val;
    xf_common com = {0, 0};
    for (int i = 1; i < argc; i++) {
        int m;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(dump_help, stdout); return CLI_OK; }
        if ((m = xf_common_opt("dump", argc, argv, &i, &com))) { if (m < 0) return -m; continue; }
        if ((m = cli_opt(argc, argv, &i, "-o", &val))) {
            if (m < 0) return cli_usage("dump", "-o needs a value");
            outp = val;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("dump", "unknown option '%s'", argv[i]);
        else if (!in) in = argv[i];
        else return cli_usage("dump", "more than one input");
    }
    if (!in) return cli_usage("dump", "no input file");
    srs_ctx *ctx = xf_ctx(&com);
    if (!ctx) return cli_errorf("dump", "out of memory");
    dumper d;
    memset(&d, 0, sizeof d);
    d.ctx = ctx;
    d.buf = malloc(OUTBUF);
    d.orig = malloc(CHUNK * sizeof *d.orig);
    cli_out o = CLI_OUT_CLOSED;
    int rc = CLI_OK;
    if (!d.buf || !d.orig) { rc = cli_errorf("dump", "out of memory"); goto done; }
    if ((rc = cli_file_open("dump", ctx, in, &d.f))) goto done;
    if (srs_file_require_kind(d.f, SRS_KIND_WAVELET)) { rc = cli_error("dump", ctx); goto done; }
    if ((rc = cli_out_open("dump", outp, 0, &o))) goto done;
    d.fs = (srs_fd_sink){ctx, o.fd, 0};
    out(&d, "level,vertex,dx,dy,dz,c1,c2,c3\n");
    srs_transform_opts opts = srs_transform_defaults();
    int e = srs_transform_walk(ctx, d.f, &opts, visit, &d, NULL);
    if (!e) e = d.rc;
    if (!e) e = dump_base(&d);
    flush(&d);
    if (!e) e = d.rc;
    if (e) { rc = cli_error("dump", ctx); goto done; }
    rc = cli_out_commit("dump", &o);
    if (!rc) cli_note(1, "dump", "%llu bytes of CSV", (unsigned long long)d.fs.written);
done:
    cli_out_abort(&o);
    srs_file_close(d.f);
    free(d.buf);
    free(d.orig);
    srs_ctx_free(ctx);
    return rc;
}
