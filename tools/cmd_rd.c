/* cmd_rd.c -- `srstream rd IN.srm`: the rate-distortion sweep (srs_rd) as a
 * table, JSON, and an SVG plot (srs_plot_svg) that can carry extra curves
 * from CSV files (e.g. another coder's). */
#include "cli.h"
#include "cli_input.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define CMD "rd"
#define MAX_SCHEMES 3
#define MAX_EXTRA (SRS_PLOT_MAX_SERIES - MAX_SCHEMES)

static const char rd_help[] =
    "usage: srstream rd IN.srm|- [options]\n"
    "Rate-distortion sweep: for each scheme, ONE embedded stream is encoded\n"
    "(as srstream encode does), its prefixes are decoded at a series of rates\n"
    "and every decoded mesh is measured against IN with srstream dist's method.\n"
    "Rate: bits per vertex of M^N for the whole prefix (header, base mesh, side\n"
    "information, coefficients): r bpv decodes floor(r V / 8) bytes, or the whole\n"
    "stream when it is shorter (marked '*'). PSNR = 20 log10(diag / RMS), diag =\n"
    "bounding-box diagonal of IN; RMS and Hausdorff are symmetric. See docs/notes/RD.md.\n"
    "  --rates A,B,...      bits per vertex [0.25,0.5,1,1.5,2,3,4,6,8]\n"
    "  --scheme S,...       classical, optimized, auto (encode's default: at\n"
    "                       each rate its own encode --rate, both schemes tried,\n"
    "                       the nearer kept, then kinds per level), both\n"
    "                       (classical,optimized) or all [both]\n"
    "  --bits B             stream step q = diag / 2^B, 1..52 [16]; alias --quant-bits\n"
    "  --base-bits B        base positions on a grid of extent / 2^B [from q]; 0 exact\n"
    "  --step Q             stream step q (absolute); alias --q\n"
    "  --samples N          distance samples per surface [10 x vertices, >= 10000]\n"
    "  -T N, --threads N    worker threads, 1..1024 [all online CPUs]; results do\n"
    "                       not depend on it\n"
    "  --json               one JSON object on stdout instead of the table\n"
    "  --csv FILE           also CSV rows to FILE ('-': stdout, instead of the\n"
    "                       table): scheme,target_bpv,bpv,bytes,psnr,rms_rel,\n"
    "                       hausdorff_rel,full (psnr empty when the prefix does\n"
    "                       not decode; extra curves: label,,bpv,,psnr,,,)\n"
    "  --svg FILE           PSNR vs bpv plot, one curve per scheme (and extra)\n"
    "  --extra FILE.csv     more curves for the plot and the table: rows\n"
    "                       'label,bpv,psnr' (one curve per label; '#' comments\n"
    "                       and a header line are skipped); repeatable\n"
    "  --title TEXT         plot title [Rate-distortion: IN]\n";

typedef struct {
    char label[64];
    size_t n, cap;
    double *x, *y;
} extra_curve;

typedef struct {
    const char *in, *svg, *title, *csv;
    const char *extra_files[MAX_EXTRA];
    unsigned nextra_files;
    int json;
    double rates[SRS_RD_RATES_MAX];
    srs_rd_options ro;
    int threads;
    extra_curve extra[MAX_EXTRA];
    unsigned nextra;
} rd_args;

/* ---- options ------------------------------------------------------------ */

static int parse_rates(const char *s, rd_args *a)
{
    size_t n = 0;
    while (*s) {
        char *end;
        double r = strtod(s, &end);
        if (end == s || !(r > 0) || !isfinite(r) || (*end && *end != ','))
            return cli_usage(CMD, "--rates takes positive bits-per-vertex values separated by commas");
        if (n == SRS_RD_RATES_MAX) return cli_usage(CMD, "--rates: at most %d rates", SRS_RD_RATES_MAX);
        a->rates[n++] = r;
        s = *end ? end + 1 : end;
    }
    if (!n) return cli_usage(CMD, "--rates needs at least one rate");
    a->ro.rates = a->rates;
    a->ro.nrates = n;
    return CLI_OK;
}

/* A comma list of classical, optimized, auto, both, all; the curves come
 * in that order whatever the list's. */
static int parse_scheme(const char *v, srs_rd_options *o)
{
    static const struct { const char *name; unsigned bits; } names[] = {
        {"classical", SRS_RD_CLASSICAL},
        {"optimized", SRS_RD_OPTIMIZED},
        {"auto", SRS_RD_AUTO},
        {"both", SRS_RD_CLASSICAL | SRS_RD_OPTIMIZED},
        {"all", SRS_RD_CLASSICAL | SRS_RD_OPTIMIZED | SRS_RD_AUTO},
    };
    o->schemes = 0;
    for (const char *p = v;;) {
        size_t n = strcspn(p, ",");
        unsigned k = 0;
        while (k < sizeof names / sizeof names[0] && (strlen(names[k].name) != n || memcmp(names[k].name, p, n))) k++;
        if (k == sizeof names / sizeof names[0])
            return cli_usage(CMD, "--scheme takes classical, optimized, auto, both or all (or a comma list)");
        o->schemes |= names[k].bits;
        if (!p[n]) break;
        p += n + 1;
    }
    return CLI_OK;
}

/* What the auto curve kept at one rate, e.g. "optimized" or "per-level 2,3". */
static const char *kept(const srs_rd_sample *p, char *buf, size_t size)
{
    if (!p->fitted_levels) return p->optimized ? "optimized" : "classical";
    size_t n = (size_t)snprintf(buf, size, "per-level");
    for (unsigned j = 1; j < 32 && n < size; j++)
        if (p->fitted_levels >> j & 1) n += (size_t)snprintf(buf + n, size - n, "%c%u", buf[n - 1] == 'l' ? ' ' : ',', j);
    return buf;
}

static int parse_number_opt(int argc, char **argv, int *i, rd_args *a, int *matched)
{
    const char *val;
    int m;
    uint64_t u;
    *matched = 1;
    if ((m = cli_step_opt(CMD, argc, argv, i, &a->ro.q, &a->ro.quant_bits))) {
        if (m < 0) return -m;
    } else if ((m = cli_opt(argc, argv, i, "--base-bits", &val))) {
        if (m < 0 || cli_parse_u64(val, 0, &u) || u > SRS_BASE_BITS_MAX)
            return cli_usage(CMD, "--base-bits takes 0..%d", SRS_BASE_BITS_MAX);
        a->ro.use_base_bits = 1;
        a->ro.base_bits = (unsigned)u;
    } else if ((m = cli_opt(argc, argv, i, "--samples", &val))) {
        if (m < 0 || cli_parse_u64(val, 0, &u) || u == 0 || u > SRS_DISTANCE_SAMPLES_MAX)
            return cli_usage(CMD, "--samples needs a number 1..%llu", (unsigned long long)SRS_DISTANCE_SAMPLES_MAX);
        a->ro.samples = u;
    } else if ((m = cli_threads_opt(CMD, argc, argv, i, &a->threads))) {
        if (m < 0) return -m;
    } else *matched = 0;
    return CLI_OK;
}

static int parse(int argc, char **argv, rd_args *a)
{
    const char *val;
    for (int i = 1; i < argc; i++) {
        int m, rc;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { fputs(rd_help, stdout); return -1; }
        if ((rc = parse_number_opt(argc, argv, &i, a, &m))) return rc;
        if (m) continue;
        if (!strcmp(argv[i], "--json")) a->json = 1;
        else if ((m = cli_opt(argc, argv, &i, "--rates", &val))) {
            if (m < 0) return cli_usage(CMD, "--rates needs a value");
            if ((rc = parse_rates(val, a))) return rc;
        } else if ((m = cli_opt(argc, argv, &i, "--scheme", &val))) {
            if (m < 0) return cli_usage(CMD, "--scheme needs a value");
            if ((rc = parse_scheme(val, &a->ro))) return rc;
        } else if ((m = cli_opt(argc, argv, &i, "--csv", &val))) {
            if (m < 0) return cli_usage(CMD, "--csv needs a file name");
            a->csv = val;
        } else if ((m = cli_opt(argc, argv, &i, "--svg", &val))) {
            if (m < 0) return cli_usage(CMD, "--svg needs a file name");
            a->svg = val;
        } else if ((m = cli_opt(argc, argv, &i, "--extra", &val))) {
            if (m < 0) return cli_usage(CMD, "--extra needs a CSV file");
            if (a->nextra_files == MAX_EXTRA) return cli_usage(CMD, "at most %d --extra files", MAX_EXTRA);
            a->extra_files[a->nextra_files++] = val;
        } else if ((m = cli_opt(argc, argv, &i, "--title", &val))) {
            if (m < 0) return cli_usage(CMD, "--title needs a value");
            a->title = val;
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage(CMD, "unknown option '%s'", argv[i]);
        else if (!a->in) a->in = argv[i];
        else return cli_usage(CMD, "more than one input");
    }
    if (!a->in) return cli_usage(CMD, "no input file");
    if (cli_guard_input(CMD, a->in, CLI_WANT(SRS_SNIFF_SRM))) return CLI_FAIL;
    int n_stdout = (a->svg && !strcmp(a->svg, "-")) + (a->csv && !strcmp(a->csv, "-")) + a->json;
    if (n_stdout > 1) return cli_usage(CMD, "only one of --json, --csv -, --svg - can use stdout");
    return CLI_OK;
}

/* ---- extra curves from CSV ------------------------------------------------ */

static extra_curve *curve_for(rd_args *a, const char *label, size_t len)
{
    for (unsigned k = 0; k < a->nextra; k++)
        if (strlen(a->extra[k].label) == len && !memcmp(a->extra[k].label, label, len)) return &a->extra[k];
    if (a->nextra == MAX_EXTRA) return NULL;
    extra_curve *c = &a->extra[a->nextra++];
    memcpy(c->label, label, len);
    c->label[len] = 0;
    return c;
}

static int curve_push(extra_curve *c, double x, double y)
{
    if (c->n == c->cap) {
        size_t cap = c->cap ? 2 * c->cap : 16;
        double *nx = realloc(c->x, cap * sizeof *nx);
        if (nx) c->x = nx;
        double *ny = nx ? realloc(c->y, cap * sizeof *ny) : NULL;
        if (!ny) return -1;
        c->y = ny;
        c->cap = cap;
    }
    c->x[c->n] = x;
    c->y[c->n++] = y;
    return 0;
}

/* One line "label,bpv,psnr" (end exclusive). 1 = a data row, 0 = skipped,
 * negative = malformed. */
static int csv_line(rd_args *a, const char *s, const char *e, int first, const char *path, unsigned line)
{
    while (s < e && (*s == ' ' || *s == '\t')) s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) e--;
    if (s == e || *s == '#') return 0;
    const char *c1 = memchr(s, ',', (size_t)(e - s));
    const char *c2 = c1 ? memchr(c1 + 1, ',', (size_t)(e - c1 - 1)) : NULL;
    char num[2][64];
    const char *f[2] = {c1 ? c1 + 1 : NULL, c2 ? c2 + 1 : NULL}, *fe[2] = {c2, e};
    double v[2];
    int bad = !c1 || !c2 || c1 == s || (size_t)(c1 - s) >= sizeof a->extra[0].label;
    for (int k = 0; k < 2 && !bad; k++) {
        size_t n = (size_t)(fe[k] - f[k]);
        const char *comma = memchr(f[k], ',', n); /* more columns: ignore the rest */
        if (comma) n = (size_t)(comma - f[k]);
        if (n == 0 || n >= sizeof num[k]) { bad = 1; break; }
        memcpy(num[k], f[k], n);
        num[k][n] = 0;
        char *end;
        v[k] = strtod(num[k], &end);
        while (*end == ' ') end++;
        bad = *end != 0 || !isfinite(v[k]);
    }
    if (bad && first) return 0; /* a header line */
    if (bad) {
        cli_errorf(CMD, "%s:%u: expected 'label,bpv,psnr' with finite numbers", path, line);
        return -1;
    }
    extra_curve *c = curve_for(a, s, (size_t)(c1 - s));
    if (!c) { cli_errorf(CMD, "%s:%u: more than %d extra curves", path, line, MAX_EXTRA); return -1; }
    if (c->n >= SRS_PLOT_MAX_POINTS || curve_push(c, v[0], v[1])) {
        cli_errorf(CMD, "%s:%u: too many points", path, line);
        return -1;
    }
    return 1;
}

/* The whole of a CSV file ("-": stdin) in a malloc'ed buffer. */
static int read_text(const char *path, char **data, size_t *len)
{
    FILE *f = strcmp(path, "-") ? fopen(path, "rb") : stdin;
    if (!f) return cli_errorf(CMD, "cannot open '%s': %s", path, strerror(errno));
    size_t n = 0, cap = 1 << 16;
    char *buf = malloc(cap);
    int rc = buf ? CLI_OK : cli_errorf(CMD, "out of memory reading %s", path);
    while (!rc) {
        if (n == cap) {
            char *nb = cap <= SIZE_MAX / 2 ? realloc(buf, cap * 2) : NULL;
            if (!nb) { rc = cli_errorf(CMD, "out of memory reading %s", path); break; }
            buf = nb;
            cap *= 2;
        }
        size_t k = fread(buf + n, 1, cap - n, f);
        n += k;
        if (k == 0) {
            if (ferror(f)) rc = cli_errorf(CMD, "%s: read failed: %s", path, strerror(errno));
            break;
        }
    }
    if (f != stdin) fclose(f);
    if (rc) { free(buf); return rc; }
    *data = buf;
    *len = n;
    return CLI_OK;
}

static int load_extra(rd_args *a, const char *path)
{
    char *text = NULL;
    size_t len = 0;
    int rc = read_text(path, &text, &len);
    if (rc) return rc;
    const char *p = text, *end = p + len;
    unsigned line = 0;
    int first = 1;
    while (p < end && !rc) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *e = nl ? nl : end;
        int r = csv_line(a, p, e, first, path, ++line);
        if (r < 0) rc = CLI_FAIL;
        if (r != 0 || (e > p && *p != '#')) first = 0;
        p = nl ? nl + 1 : end;
    }
    free(text);
    return rc;
}

static void free_extra(rd_args *a)
{
    for (unsigned k = 0; k < a->nextra; k++) {
        free(a->extra[k].x);
        free(a->extra[k].y);
    }
}

/* ---- output ------------------------------------------------------------- */

static void print_table(const rd_args *a, const srs_rd_summary *r)
{
    printf("input      %s: %llu vertices, %llu faces, %u %s\n", a->in, (unsigned long long)r->vertices,
           (unsigned long long)r->faces, r->levels, cli_plural(r->levels, "level", "levels"));
    printf("reference  PSNR = 20 log10(diag / RMS), diag = %.9g (bounding-box diagonal of the input)\n", r->diagonal);
    for (unsigned s = 0; s < r->ncurves; s++) {
        const srs_encode_summary *e = &r->curves[s].stream;
        if (r->curves[s].optimized < 0) {
            printf("stream     %-9s one per rate: encode --rate R, both schemes and kinds per level tried, the "
                   "nearest kept\n", r->curves[s].scheme);
            continue;
        }
        printf("stream     %-9s %llu bytes = %.4f bpv (header %llu, base mesh + side info %llu, coefficients "
               "%llu), q %.6g, %u bit %s\n",
               r->curves[s].scheme, (unsigned long long)e->total_bytes,
               8.0 * (double)e->total_bytes / (double)r->vertices, (unsigned long long)e->header_bytes,
               (unsigned long long)e->base_bytes, (unsigned long long)e->payload_bytes, e->q, e->planes,
               cli_plural(e->planes, "plane", "planes"));
    }
    printf("\n%-10s %8s %9s %10s %12s %10s %12s %10s\n", "scheme", "bpv", "bytes", "PSNR(dB)", "RMS", "RMS/diag",
           "Hausdorff", "Haus/diag");
    for (unsigned s = 0; s < r->ncurves; s++)
        for (size_t i = 0; i < r->nrates; i++) {
            const srs_rd_sample *p = &r->curves[s].samples[i];
            printf("%-10s %8.4f %9llu", r->curves[s].scheme, p->bpv, (unsigned long long)p->bytes);
            char buf[128];
            if (!p->decoded && r->curves[s].optimized < 0) {
                printf("  n/a: the budget is below the header and base mesh\n");
                continue;
            }
            if (!p->decoded) {
                printf("  n/a: the prefix ends inside the header and base mesh (%llu bytes)\n",
                       (unsigned long long)(r->curves[s].stream.header_bytes + r->curves[s].stream.base_bytes));
                continue;
            }
            const srs_distance_result *d = &p->dist;
            if (isinf(d->psnr)) printf(" %10s", "inf");
            else printf(" %10.2f", d->psnr);
            printf(" %12.5e %10.3e %12.5e %10.3e%s", d->rms, d->rms / d->diagonal, d->hausdorff,
                   d->hausdorff / d->diagonal, p->full ? " *" : "");
            if (r->curves[s].optimized < 0) printf("  %s", kept(p, buf, sizeof buf));
            printf("\n");
        }
    for (unsigned k = 0; k < a->nextra; k++)
        for (size_t i = 0; i < a->extra[k].n; i++)
            printf("%-10s %8.4f %9s %10.2f\n", a->extra[k].label, a->extra[k].x[i], "-", a->extra[k].y[i]);
    int any_full = 0;
    for (unsigned s = 0; s < r->ncurves; s++)
        for (size_t i = 0; i < r->nrates; i++) any_full |= r->curves[s].samples[i].full;
    if (any_full) printf("\n* the whole stream (shorter than the target rate)\n");
}

static void json_num(const char *key, double v)
{
    printf(", \"%s\": ", key);
    if (isnan(v)) printf("null");
    else if (isinf(v)) printf("null");
    else printf("%.17g", v);
}

static void json_point(const srs_rd_curve *c, const srs_rd_sample *p)
{
    printf("{\"target_bpv\": %.17g, \"bpv\": %.17g, \"bytes\": %llu, \"full\": %s, \"decoded\": %s", p->target_bpv,
           p->bpv, (unsigned long long)p->bytes, p->full ? "true" : "false", p->decoded ? "true" : "false");
    const srs_distance_result *d = &p->dist;
    json_num("psnr", d->psnr);
    json_num("rms", d->rms);
    json_num("rms_rel", p->decoded ? d->rms / d->diagonal : NAN);
    json_num("mean", d->mean);
    json_num("hausdorff", d->hausdorff);
    json_num("hausdorff_rel", p->decoded ? d->hausdorff / d->diagonal : NAN);
    printf(", \"planes_done\": %u", p->planes_done);
    char buf[128];
    if (c->optimized < 0 && p->decoded) printf(", \"kept\": \"%s\"", kept(p, buf, sizeof buf));
    printf("}");
}

static void print_json(const rd_args *a, const srs_rd_summary *r)
{
    printf("{\"input\": ");
    cli_json_str(stdout, a->in);
    printf(", \"vertices\": %llu, \"faces\": %llu, \"levels\": %u", (unsigned long long)r->vertices,
           (unsigned long long)r->faces, r->levels);
    json_num("diagonal", r->diagonal);
    printf(", \"diagonal_of\": \"input\", \"series\": [");
    for (unsigned s = 0; s < r->ncurves; s++) {
        const srs_encode_summary *e = &r->curves[s].stream;
        printf("%s{\"scheme\": \"%s\", \"bytes\": %llu, \"header_bytes\": %llu, \"base_bytes\": %llu, "
               "\"payload_bytes\": %llu",
               s ? ", " : "", r->curves[s].scheme, (unsigned long long)e->total_bytes,
               (unsigned long long)e->header_bytes, (unsigned long long)e->base_bytes,
               (unsigned long long)e->payload_bytes);
        json_num("step", e->q);
        printf(", \"planes\": %u, \"points\": [", e->planes);
        for (size_t i = 0; i < r->nrates; i++) {
            if (i) printf(", ");
            json_point(&r->curves[s], &r->curves[s].samples[i]);
        }
        printf("]}");
    }
    printf("], \"extra\": [");
    for (unsigned k = 0; k < a->nextra; k++) {
        printf("%s{\"label\": ", k ? ", " : "");
        cli_json_str(stdout, a->extra[k].label);
        printf(", \"points\": [");
        for (size_t i = 0; i < a->extra[k].n; i++)
            printf("%s{\"bpv\": %.17g, \"psnr\": %.17g}", i ? ", " : "", a->extra[k].x[i], a->extra[k].y[i]);
        printf("]}");
    }
    printf("]}\n");
}

static void print_csv(FILE *out, const rd_args *a, const srs_rd_summary *r)
{
    fprintf(out, "scheme,target_bpv,bpv,bytes,psnr,rms_rel,hausdorff_rel,full\n");
    for (unsigned s = 0; s < r->ncurves; s++)
        for (size_t i = 0; i < r->nrates; i++) {
            const srs_rd_sample *p = &r->curves[s].samples[i];
            fprintf(out, "%s,%.17g,%.17g,%llu,", r->curves[s].scheme, p->target_bpv, p->bpv,
                   (unsigned long long)p->bytes);
            if (p->decoded && isinf(p->dist.psnr)) fprintf(out, "inf,0,0,%d\n", p->full);
            else if (p->decoded)
                fprintf(out, "%.17g,%.17g,%.17g,%d\n", p->dist.psnr, p->dist.rms / p->dist.diagonal,
                       p->dist.hausdorff / p->dist.diagonal, p->full);
            else fprintf(out, ",,,%d\n", p->full);
        }
    for (unsigned k = 0; k < a->nextra; k++)
        for (size_t i = 0; i < a->extra[k].n; i++)
            fprintf(out, "%s,,%.17g,,%.17g,,,\n", a->extra[k].label, a->extra[k].x[i], a->extra[k].y[i]);
}

/* Outputs are opened before the sweep, so that an existing file (without
 * -f) or an unwritable directory fails at once, not after minutes of work. */
static int write_csv(const rd_args *a, const srs_rd_summary *r, cli_out *o)
{
    if (o->is_stdout) {
        print_csv(stdout, a, r);
        return fflush(stdout) ? cli_errorf(CMD, "cannot write the output") : CLI_OK;
    }
    int rc = CLI_OK, fd = dup(o->fd);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f) {
        if (fd >= 0) close(fd);
        return cli_errorf(CMD, "%s: cannot write", a->csv);
    }
    print_csv(f, a, r);
    if (fclose(f) != 0) rc = cli_errorf(CMD, "%s: cannot write", a->csv);
    return rc ? rc : cli_out_commit(CMD, o);
}

static int write_svg(srs_ctx *ctx, const rd_args *a, const srs_rd_summary *r, cli_out *o)
{
    double x[MAX_SCHEMES][SRS_RD_RATES_MAX], y[MAX_SCHEMES][SRS_RD_RATES_MAX];
    char labels[MAX_SCHEMES][48], title[512];
    srs_plot_series s[SRS_PLOT_MAX_SERIES];
    size_t ns = 0;
    for (unsigned k = 0; k < r->ncurves && k < MAX_SCHEMES; k++, ns++) {
        for (size_t i = 0; i < r->nrates; i++) {
            x[k][i] = r->curves[k].samples[i].bpv;
            y[k][i] = r->curves[k].samples[i].decoded ? r->curves[k].samples[i].dist.psnr : NAN;
        }
        snprintf(labels[k], sizeof labels[k], "srstream %s", r->curves[k].scheme);
        s[ns] = (srs_plot_series){labels[k], r->nrates, x[k], y[k], 0};
    }
    for (unsigned k = 0; k < a->nextra; k++, ns++)
        s[ns] = (srs_plot_series){a->extra[k].label, a->extra[k].n, a->extra[k].x, a->extra[k].y, 1};
    const char *base = strrchr(a->in, '/');
    snprintf(title, sizeof title, "Rate-distortion: %s (%llu vertices)", base ? base + 1 : a->in,
             (unsigned long long)r->vertices);
    srs_plot_options p = {a->title ? a->title : title, "rate (bits per vertex of the full-resolution mesh)",
                          "PSNR (dB) = 20 log10(bbox diagonal / RMS)", 0, 0, 1, 0};
    srs_output out = srs_output_fd(o->fd);
    if (srs_plot_svg(ctx, &p, s, ns, &out)) return cli_error(CMD, ctx);
    return cli_out_commit(CMD, o);
}

static int sweep_and_print(srs_ctx *ctx, rd_args *a, cli_out *csv_o, cli_out *svg_o)
{
    srs_rd_summary r;
    srs_input in = cli_input(a->in);
    if (srs_rd(ctx, &in, &a->ro, &r)) return cli_input_error(CMD, ctx);
    int rc = CLI_OK;
    if (a->json) print_json(a, &r);
    else if (!csv_o->is_stdout && !svg_o->is_stdout) print_table(a, &r);
    if (fflush(stdout) != 0) rc = cli_errorf(CMD, "cannot write the output");
    if (!rc && a->csv) rc = write_csv(a, &r, csv_o);
    if (!rc && a->svg) rc = write_svg(ctx, a, &r, svg_o);
    srs_rd_summary_free(ctx, &r);
    return rc;
}

static int run(srs_ctx *ctx, rd_args *a)
{
    cli_out csv_o = CLI_OUT_CLOSED, svg_o = CLI_OUT_CLOSED;
    int rc = CLI_OK;
    for (unsigned k = 0; k < a->nextra_files && !rc; k++) rc = load_extra(a, a->extra_files[k]);
    if (!rc && a->csv) rc = cli_out_open(CMD, a->csv, 0, &csv_o);
    if (!rc && a->svg) rc = cli_out_open(CMD, a->svg, 0, &svg_o);
    if (!rc) rc = sweep_and_print(ctx, a, &csv_o, &svg_o);
    cli_out_abort(&csv_o);
    cli_out_abort(&svg_o);
    return rc;
}

int cmd_rd(int argc, char **argv)
{
    rd_args *a = calloc(1, sizeof *a);
    if (!a) return cli_errorf(CMD, "out of memory");
    int rc = parse(argc, argv, a);
    if (rc) { free(a); return rc < 0 ? CLI_OK : rc; }
    if (!a->threads) {
        a->threads = cli_threads(0);
    }
    srs_ctx *ctx = cli_ctx();
    if (!ctx) rc = cli_errorf(CMD, "out of memory");
    else {
        srs_ctx_set_threads(ctx, a->threads);
        rc = run(ctx, a);
    }
    srs_ctx_free(ctx);
    free_extra(a);
    free(a);
    return rc;
}
