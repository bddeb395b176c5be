/* svg.c -- the SVG line-plot writer of svg.h. The document is built in
 * memory (a plot is a few kilobytes) and handed to the sink in one write. */
#include "measure/svg.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* ---- a growable text buffer; the first failure sticks ------------------- */

typedef struct {
    srs_ctx *ctx;
    char *p;
    size_t len, cap;
    int err;
} sbuf;

static void sb_printf(sbuf *b, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void sb_printf(sbuf *b, const char *fmt, ...)
{
    if (b->err) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        size_t room = b->cap - b->len;
        int n = vsnprintf(b->p ? b->p + b->len : NULL, room, fmt, ap);
        va_end(ap);
        if (n < 0) { b->err = srs_fail(b->ctx, SRS_E_ARG, "svg: cannot format text"); return; }
        if ((size_t)n < room) { b->len += (size_t)n; return; }
        size_t cap = b->cap ? b->cap : 4096;
        while (cap - b->len <= (size_t)n) cap *= 2;
        char *q = srs_realloc(b->ctx, b->p, b->cap, cap);
        if (!q) { b->err = srs_fail(b->ctx, SRS_E_NOMEM, "svg: out of memory"); return; }
        b->p = q;
        b->cap = cap;
    }
}

/* Text content or attribute value: XML-escaped; control characters, which
 * XML 1.0 does not allow, are dropped. */
static void sb_text(sbuf *b, const char *s)
{
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '&') sb_printf(b, "&amp;");
        else if (c == '<') sb_printf(b, "&lt;");
        else if (c == '>') sb_printf(b, "&gt;");
        else if (c == '"') sb_printf(b, "&quot;");
        else if (c == '\'') sb_printf(b, "&apos;");
        else if (c >= 0x20 || c == '\t') sb_printf(b, "%c", c);
    }
}

/* ---- ticks -------------------------------------------------------------- */

int srs_svg_ticks(double lo, double hi, unsigned target, double *first, double *step,
                  unsigned *count)
{
    if (!isfinite(lo) || !isfinite(hi) || !(lo < hi) || target < 2) return -1;
    double raw = (hi - lo) / (double)(target - 1);
    if (!(raw > 0) || !isfinite(raw)) return -1;
    double mag = pow(10, floor(log10(raw))), norm = raw / mag;
    static const double nice[] = {1, 2, 2.5, 5, 10};
    double st = 10 * mag;
    for (size_t i = 0; i < sizeof nice / sizeof nice[0]; i++)
        if (norm <= nice[i] * (1 + 1e-12)) { st = nice[i] * mag; break; }
    /* the tolerance keeps a bound that is a multiple of the step up to
     * rounding from gaining a tick */
    double a = floor(lo / st + 1e-9), z = ceil(hi / st - 1e-9);
    if (z <= a) z = a + 1;
    double n = z - a + 1;
    if (!(n <= 1000)) return -1;
    *first = a * st;
    *step = st;
    *count = (unsigned)n;
    return 0;
}

/* Decimals that show every tick of this step exactly (2.5 x 10^k needs one
 * more than 1, 2 or 5 x 10^k). */
static int tick_decimals(double step)
{
    int d = (int)-floor(log10(step) + 1e-9);
    double m = step / pow(10, floor(log10(step) + 1e-9));
    if (fabs(m - 2.5) < 1e-6) d++;
    return d < 0 ? 0 : d > 12 ? 12 : d;
}

/* ---- layout ------------------------------------------------------------- */

typedef struct {
    double lo, hi;        /* axis range (whole ticks) */
    double first, step;
    unsigned count;
    double p0, p1;        /* pixel positions of lo and hi */
} axis;

static void data_range(const srs_svg_series *s, size_t ns, int use_y, int from_zero, double *lo,
                       double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t k = 0; k < ns; k++)
        for (size_t i = 0; i < s[k].n; i++) {
            double x = s[k].x[i], y = s[k].y[i], v = use_y ? y : x;
            if (!isfinite(x) || !isfinite(y)) continue;
            *lo = fmin(*lo, v);
            *hi = fmax(*hi, v);
        }
    if (!(*lo <= *hi)) { *lo = 0; *hi = 1; }
    if (from_zero) { *lo = fmin(*lo, 0); *hi = fmax(*hi, 0); }
    if (*lo == *hi) {
        double d = *lo == 0 ? 1 : 0.1 * fabs(*lo);
        *lo -= d;
        *hi += d;
    }
}

static void axis_make(axis *a, double lo, double hi, unsigned target, double p0, double p1)
{
    if (srs_svg_ticks(lo, hi, target, &a->first, &a->step, &a->count)) {
        a->first = lo;
        a->step = hi - lo;
        a->count = 2;
    }
    a->lo = a->first;
    a->hi = a->first + a->step * (a->count - 1);
    a->p0 = p0;
    a->p1 = p1;
}

static double axis_map(const axis *a, double v)
{
    return a->p0 + (v - a->lo) / (a->hi - a->lo) * (a->p1 - a->p0);
}

/* Colour-blind-safe (Okabe-Ito), then dark grey. */
static const char *const colours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                      "#E69F00", "#56B4E9", "#000000", "#999999"};
#define N_MARKERS 7

/* Marker k (circle, square, triangle up, diamond, triangle down, plus,
 * cross) centred on (x, y), radius r. */
static void marker(sbuf *b, int k, double x, double y, double r, const char *col)
{
    switch (k % N_MARKERS) {
    case 0: sb_printf(b, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\" fill=\"%s\"/>", x, y, r, col); break;
    case 1:
        sb_printf(b, "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\"/>", x - r * 0.9,
                  y - r * 0.9, 1.8 * r, 1.8 * r, col);
        break;
    case 2:
        sb_printf(b, "<path d=\"M%.2f %.2fL%.2f %.2fL%.2f %.2fZ\" fill=\"%s\"/>", x, y - 1.2 * r, x + 1.1 * r,
                  y + 0.8 * r, x - 1.1 * r, y + 0.8 * r, col);
        break;
    case 3:
        sb_printf(b, "<path d=\"M%.2f %.2fL%.2f %.2fL%.2f %.2fL%.2f %.2fZ\" fill=\"%s\"/>", x, y - 1.3 * r,
                  x + 1.3 * r, y, x, y + 1.3 * r, x - 1.3 * r, y, col);
        break;
    case 4:
        sb_printf(b, "<path d=\"M%.2f %.2fL%.2f %.2fL%.2f %.2fZ\" fill=\"%s\"/>", x, y + 1.2 * r, x + 1.1 * r,
                  y - 0.8 * r, x - 1.1 * r, y - 0.8 * r, col);
        break;
    case 5:
        sb_printf(b, "<path d=\"M%.2f %.2fH%.2fM%.2f %.2fV%.2f\" stroke=\"%s\" stroke-width=\"2.5\"/>",
                  x - 1.3 * r, y, x + 1.3 * r, x, y - 1.3 * r, y + 1.3 * r, col);
        break;
    default:
        sb_printf(b, "<path d=\"M%.2f %.2fL%.2f %.2fM%.2f %.2fL%.2f %.2f\" stroke=\"%s\" stroke-width=\"2.5\"/>",
                  x - r, y - r, x + r, y + r, x - r, y + r, x + r, y - r, col);
        break;
    }
}

static void draw_axes(sbuf *b, const axis *ax, const axis *ay, const srs_svg_plot *p, double W, double H)
{
    double x0 = ax->p0, x1 = ax->p1, y0 = ay->p0, y1 = ay->p1; /* y0 bottom, y1 top */
    sb_printf(b, "<g stroke=\"#dddddd\" stroke-width=\"1\">\n");
    for (unsigned i = 0; i < ax->count; i++) {
        double x = axis_map(ax, ax->first + i * ax->step);
        sb_printf(b, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"/>\n", x, y1, x, y0);
    }
    for (unsigned i = 0; i < ay->count; i++) {
        double y = axis_map(ay, ay->first + i * ay->step);
        sb_printf(b, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"/>\n", x0, y, x1, y);
    }
    sb_printf(b, "</g>\n<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"none\" "
                 "stroke=\"#333333\" stroke-width=\"1.2\"/>\n",
              x0, y1, x1 - x0, y0 - y1);
    int dx = tick_decimals(ax->step), dy = tick_decimals(ay->step);
    sb_printf(b, "<g font-size=\"13\" fill=\"#222222\" text-anchor=\"middle\">\n");
    for (unsigned i = 0; i < ax->count; i++) {
        double v = ax->first + i * ax->step, x = axis_map(ax, v);
        if (fabs(v) < 1e-9 * ax->step) v = 0; /* no "-0" */
        sb_printf(b, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"#333333\"/>", x, y0, x, y0 + 5);
        sb_printf(b, "<text x=\"%.2f\" y=\"%.2f\">%.*f</text>\n", x, y0 + 20, dx, v);
    }
    sb_printf(b, "</g>\n<g font-size=\"13\" fill=\"#222222\" text-anchor=\"end\">\n");
    for (unsigned i = 0; i < ay->count; i++) {
        double v = ay->first + i * ay->step, y = axis_map(ay, v);
        if (fabs(v) < 1e-9 * ay->step) v = 0;
        sb_printf(b, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"#333333\"/>", x0 - 5, y, x0, y);
        sb_printf(b, "<text x=\"%.2f\" y=\"%.2f\">%.*f</text>\n", x0 - 8, y + 4.5, dy, v);
    }
    sb_printf(b, "</g>\n");
    if (p->title) {
        sb_printf(b, "<text x=\"%.2f\" y=\"28\" font-size=\"17\" font-weight=\"bold\" text-anchor=\"middle\" "
                     "fill=\"#111111\">", (x0 + x1) / 2);
        sb_text(b, p->title);
        sb_printf(b, "</text>\n");
    }
    if (p->xlabel) {
        sb_printf(b, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"14\" text-anchor=\"middle\" fill=\"#111111\">",
                  (x0 + x1) / 2, H - 14);
        sb_text(b, p->xlabel);
        sb_printf(b, "</text>\n");
    }
    if (p->ylabel) {
        double cy = (y0 + y1) / 2;
        sb_printf(b, "<text x=\"20\" y=\"%.2f\" font-size=\"14\" text-anchor=\"middle\" fill=\"#111111\" "
                     "transform=\"rotate(-90 20 %.2f)\">", cy, cy);
        sb_text(b, p->ylabel);
        sb_printf(b, "</text>\n");
    }
    (void)W;
}

static void draw_series(sbuf *b, const srs_svg_series *s, int k, const axis *ax, const axis *ay)
{
    const char *col = colours[k % (int)(sizeof colours / sizeof colours[0])];
    sb_printf(b, "<g class=\"series\" data-label=\"");
    sb_text(b, s->label);
    sb_printf(b, "\">\n<path fill=\"none\" stroke=\"%s\" stroke-width=\"2\" stroke-linejoin=\"round\"%s d=\"",
              col, s->dashed ? " stroke-dasharray=\"7 4\"" : "");
    int pen = 0;
    for (size_t i = 0; i < s->n; i++) {
        if (!isfinite(s->x[i]) || !isfinite(s->y[i])) { pen = 0; continue; }
        sb_printf(b, "%s%.2f %.2f", pen ? "L" : "M", axis_map(ax, s->x[i]), axis_map(ay, s->y[i]));
        pen = 1;
    }
    sb_printf(b, "\"/>\n");
    for (size_t i = 0; i < s->n; i++) {
        if (!isfinite(s->x[i]) || !isfinite(s->y[i])) continue;
        marker(b, k, axis_map(ax, s->x[i]), axis_map(ay, s->y[i]), 4, col);
        sb_printf(b, "\n");
    }
    sb_printf(b, "</g>\n");
}

/* Legend entries are about 7.5 px per character at 13 px. */
static double legend_width(const srs_svg_series *s, size_t ns)
{
    size_t chars = 0;
    for (size_t k = 0; k < ns; k++) {
        size_t n = s[k].label ? strlen(s[k].label) : 0;
        if (n > chars) chars = n;
    }
    return ns ? 52 + 7.5 * (double)chars : 0;
}

static void draw_legend(sbuf *b, const srs_svg_series *s, size_t ns, double x, double y, double w)
{
    if (!ns) return;
    sb_printf(b, "<g class=\"legend\" font-size=\"13\" fill=\"#222222\">\n");
    sb_printf(b, "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"#ffffff\" stroke=\"#999999\"/>\n",
              x, y, w, 10 + 22.0 * (double)ns);
    for (size_t k = 0; k < ns; k++) {
        const char *col = colours[k % (sizeof colours / sizeof colours[0])];
        double cy = y + 16 + 22.0 * (double)k;
        sb_printf(b, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"%s\" stroke-width=\"2\"%s/>",
                  x + 8, cy, x + 36, cy, col, s[k].dashed ? " stroke-dasharray=\"7 4\"" : "");
        marker(b, (int)k, x + 22, cy, 4, col);
        sb_printf(b, "<text x=\"%.2f\" y=\"%.2f\">", x + 44, cy + 4.5);
        sb_text(b, s[k].label);
        sb_printf(b, "</text>\n");
    }
    sb_printf(b, "</g>\n");
}

static int check_args(srs_ctx *ctx, const srs_svg_plot *p, const srs_svg_series *s, size_t ns,
                      unsigned *W, unsigned *H)
{
    *W = p->width ? p->width : 800;
    *H = p->height ? p->height : 500;
    if (*W < 200 || *W > 10000 || *H < 200 || *H > 10000)
        return srs_fail(ctx, SRS_E_ARG, "svg: plot size %ux%u outside 200..10000 pixels", *W, *H);
    if (ns > SRS_SVG_MAX_SERIES)
        return srs_fail(ctx, SRS_E_ARG, "svg: %zu series (at most %d)", ns, SRS_SVG_MAX_SERIES);
    for (size_t k = 0; k < ns; k++) {
        if (s[k].n > SRS_SVG_MAX_POINTS)
            return srs_fail(ctx, SRS_E_ARG, "svg: series %zu has %zu points (at most %d)", k, s[k].n,
                            SRS_SVG_MAX_POINTS);
        if (s[k].n && (!s[k].x || !s[k].y))
            return srs_fail(ctx, SRS_E_ARG, "svg: series %zu has points but no coordinates", k);
    }
    return SRS_OK;
}

int srs_svg_write(srs_ctx *ctx, const srs_svg_plot *p, const srs_svg_series *s, size_t ns,
                  srs_sink sink)
{
    unsigned W, H;
    int rc = check_args(ctx, p, s, ns, &W, &H);
    if (rc) return rc;
    double lw = legend_width(s, ns);
    double left = 78, right = W - (lw ? lw + 30 : 24), top = p->title ? 48 : 20, bottom = H - 58.0;
    if (right - left < 80) right = left + 80; /* a tiny plot with a long legend: let the legend spill */
    double xlo, xhi, ylo, yhi;
    data_range(s, ns, 0, p->x_from_zero, &xlo, &xhi);
    data_range(s, ns, 1, p->y_from_zero, &ylo, &yhi);
    axis ax, ay;
    axis_make(&ax, xlo, xhi, (unsigned)fmax(3, (right - left) / 50), left, right);
    axis_make(&ay, ylo, yhi, (unsigned)fmax(3, (bottom - top) / 50), bottom, top);

    sbuf b = {ctx, NULL, 0, 0, 0};
    sb_printf(&b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%u\" height=\"%u\" "
                  "viewBox=\"0 0 %u %u\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n",
              W, H, W, H);
    if (p->title) { sb_printf(&b, "<title>"); sb_text(&b, p->title); sb_printf(&b, "</title>\n"); }
    sb_printf(&b, "<rect width=\"100%%\" height=\"100%%\" fill=\"#ffffff\"/>\n");
    draw_axes(&b, &ax, &ay, p, W, H);
    for (size_t k = 0; k < ns; k++) draw_series(&b, &s[k], (int)k, &ax, &ay);
    draw_legend(&b, s, ns, right + 16, top, lw);
    sb_printf(&b, "</svg>\n");
    rc = b.err ? b.err : sink.write(sink.opaque, b.p, b.len);
    srs_free(ctx, b.p);
    return rc;
}
