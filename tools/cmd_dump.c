/* cmd_dump.c -- `srstream dump IN.srw [-o OUT.csv]`: the coefficients as CSV. */
#include "cmd_transform.h"

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
    int fd;
    char *buf;
    size_t len;
    uint64_t written;
    int failed;     /* a write failed (printed) */
    uint64_t *vid;  /* base vertex identifiers, for the faces */
    uint32_t nv;
} dumper;

static void flush(dumper *d)
{
    const char *p = d->buf;
    size_t len = d->len;
    d->len = 0;
    while (!d->failed && len > 0) {
        ssize_t k = write(d->fd, p, len);
        if (k < 0) {
            if (errno == EINTR) continue;
            d->failed = cli_errorf("dump", "write failed: %s", strerror(errno));
            break;
        }
        p += k;
        len -= (size_t)k;
        d->written += (uint64_t)k;
    }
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

static int rows(void *opaque, const srs_rows *r)
{
    dumper *d = opaque;
    for (uint64_t i = 0; i < r->count && !d->failed; i++) {
        const double *x = r->xyz + 3 * i;
        if (r->level) {
            const double *c = r->coef + 3 * i;
            out(d, "%u,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", r->level,
                (unsigned long long)r->id[i], x[0], x[1], x[2], c[0], c[1], c[2]);
        } else {
            out(d, "0,%llu,%.17g,%.17g,%.17g,,,\n", (unsigned long long)r->id[i], x[0], x[1], x[2]);
            if (d->nv < UINT32_MAX) d->vid[d->nv++] = r->id[i];
        }
    }
    return d->failed;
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
    if (cli_guard_input("dump", in, CLI_WANT(SRS_SNIFF_SRW))) return CLI_FAIL;
    srs_ctx *ctx = xf_ctx(&com);
    if (!ctx) return cli_errorf("dump", "out of memory");
    dumper d;
    memset(&d, 0, sizeof d);
    d.buf = malloc(OUTBUF);
    srs_reader *r = NULL;
    cli_out o = CLI_OUT_CLOSED;
    srs_file_summary sum;
    int rc = CLI_OK;
    if (!d.buf) { rc = cli_errorf("dump", "out of memory"); goto done; }
    if ((rc = cli_reader_open("dump", ctx, in, &r))) goto done;
    if (srs_reader_expect(r, SRS_FILE_WAVELET) || srs_reader_summary(r, NULL, &sum)) {
        rc = cli_error("dump", ctx);
        goto done;
    }
    if (!(d.vid = malloc(((size_t)sum.base_vertices + 1) * sizeof *d.vid))) {
        rc = cli_errorf("dump", "out of memory");
        goto done;
    }
    if ((rc = cli_out_open("dump", outp, 0, &o))) goto done;
    d.fd = o.fd;
    out(&d, "level,vertex,dx,dy,dz,c1,c2,c3\n");
    int e = srs_reader_walk(r, rows, &d);
    uint32_t nf = 0;
    const uint32_t *fv = srs_reader_base_faces(r, &nf);
    for (uint32_t f = 0; !e && f < nf && !d.failed; f++)
        out(&d, "f,%u,%llu,%llu,%llu,,,\n", f, (unsigned long long)d.vid[fv[3 * f]],
            (unsigned long long)d.vid[fv[3 * f + 1]], (unsigned long long)d.vid[fv[3 * f + 2]]);
    flush(&d);
    if (d.failed) { rc = d.failed; goto done; }
    if (e) { rc = cli_error("dump", ctx); goto done; }
    rc = cli_out_commit("dump", &o);
    if (!rc) cli_note(1, "dump", "%llu bytes of CSV", (unsigned long long)d.written);
done:
    cli_out_abort(&o);
    srs_reader_free(r);
    free(d.buf);
    free(d.vid);
    srs_ctx_free(ctx);
    return rc;
}
