/*
 * svg.h -- a small SVG line-plot writer: axes with "nice" ticks and numeric
 * labels, a light grid, a title, axis labels, a legend, and several series
 * drawn as lines with distinct colours and marker shapes. Used by
 * `srstream rd --svg`. Internal; not installed. Layout: docs/notes/RD.md.
 */
#ifndef SRS_SVG_H
#define SRS_SVG_H

#include "core/core.h"

/* At most this many series per plot, and this many points per series. */
#define SRS_SVG_MAX_SERIES 16
#define SRS_SVG_MAX_POINTS 100000

typedef struct {
    const char *label;   /* legend text (escaped on output); NULL = "" */
    size_t n;
    const double *x, *y; /* n points; a non-finite coordinate is not drawn and breaks the line */
    int dashed;          /* draw the line dashed (e.g. for a reference curve) */
} srs_svg_series;

typedef struct {
    const char *title, *xlabel, *ylabel; /* NULL = none */
    unsigned width, height;              /* pixels; 0 = 800 x 500 */
    int x_from_zero, y_from_zero;        /* include 0 in the axis range */
} srs_svg_plot;

/*
 * Writes the plot as one standalone SVG 1.1 document to sink (one write).
 * Axis ranges cover every finite point (a single value or no point gets a
 * unit range around it), expanded to whole tick steps. Errors: SRS_E_ARG
 * (more than SRS_SVG_MAX_SERIES series, more than SRS_SVG_MAX_POINTS points
 * in one, a series with points but no x or y array, a size outside
 * 200..10000 pixels), SRS_E_NOMEM, or the sink's error.
 */
int srs_svg_write(srs_ctx *ctx, const srs_svg_plot *p, const srs_svg_series *s, size_t ns,
                  srs_sink sink);

/*
 * Tick positions for the range [lo, hi] (lo < hi, both finite) with about
 * `target` ticks (>= 2): the step is 1, 2, 2.5 or 5 times a power of ten,
 * *first = the largest multiple of the step <= lo, *count ticks up to the
 * first multiple >= hi (so [first, first + (count-1) step] covers [lo, hi]).
 * Returns 0, or -1 for a bad range.
 */
int srs_svg_ticks(double lo, double hi, unsigned target, double *first, double *step,
                  unsigned *count);

#endif
