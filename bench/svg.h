/* svg.h - a minimal SVG line-plot writer for the bench's figures.
   svg_plot(path, title, xlabel, ylabel, logx, series, n): one plot with
   axes, ticks, a grid, one polyline with markers per series and a legend.
   logx: base-2 logarithmic x axis (SIMD widths, packet sizes). Static,
   prefix svg_. */
#ifndef BENCH_SVG_H
#define BENCH_SVG_H

#include <math.h>
#include <stdio.h>

typedef struct svg_series {
  const char *name;
  int n;
  const double *x, *y;
} svg_series;

static void svg__text(FILE *f, const char *s) {
  for (; *s; s++) {
    if (*s == '<') fputs("&lt;", f);
    else if (*s == '>') fputs("&gt;", f);
    else if (*s == '&') fputs("&amp;", f);
    else fputc(*s, f);
  }
}

/* a "nice" tick step for a range */
static double svg__step(double range, int want) {
  double raw = range / (double)want, mag = pow(10.0, floor(log10(raw))), r = raw / mag;
  return (r < 1.5 ? 1.0 : r < 3.5 ? 2.0 : r < 7.5 ? 5.0 : 10.0) * mag;
}

#if defined(__GNUC__) || defined(__clang__)
__attribute__((unused))
#endif
static int svg_plot(const char *path, const char *title, const char *xlabel, const char *ylabel,
                    int logx, const svg_series *s, int ns) {
  static const char *const col[] = {"#d62728", "#2ca02c", "#1f77b4", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  const double W = 640, H = 420, L = 70, R = 160, T = 40, B = 55;
  double x0 = INFINITY, x1 = -INFINITY, y0 = 0.0, y1 = -INFINITY, st, v;
  int i, j;
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  for (i = 0; i < ns; i++)
    for (j = 0; j < s[i].n; j++) {
      double x = logx ? log2(s[i].x[j]) : s[i].x[j];
      if (!isfinite(x) || !isfinite(s[i].y[j])) continue;
      if (x < x0) x0 = x;
      if (x > x1) x1 = x;
      if (s[i].y[j] > y1) y1 = s[i].y[j];
      if (s[i].y[j] < y0) y0 = s[i].y[j];
    }
  if (!(x1 > x0)) { x0 = 0; x1 = 1; }
  if (!(y1 > y0)) y1 = y0 + 1;
  st = svg__step(y1 - y0, 6);
  y1 = ceil(y1 / st) * st;
  y0 = floor(y0 / st) * st;
#define SVG_X(x) (L + ((logx ? log2(x) : (x)) - x0) / (x1 - x0) * (W - L - R))
#define SVG_Y(y) (H - B - ((y) - y0) / (y1 - y0) * (H - T - B))
  fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
             "viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" font-size=\"12\">\n", W, H, W, H);
  fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
  fprintf(f, "<text x=\"%.1f\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">", (W - R + L) / 2);
  svg__text(f, title);
  fprintf(f, "</text>\n");
  /* y grid and ticks */
  for (v = y0; v <= y1 + 0.5 * st; v += st) {
    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", L,
            SVG_Y(v), W - R, SVG_Y(v));
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n", L - 6, SVG_Y(v) + 4,
            fabs(v) < 1e-12 ? 0.0 : v);
  }
  /* x ticks: powers of two on a log axis, else nice steps */
  if (logx) {
    for (v = floor(x0); v <= x1 + 1e-9; v += 1.0) {
      double xv = pow(2.0, v);
      fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n",
              SVG_X(xv), T, SVG_X(xv), H - B);
      fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n", SVG_X(xv),
              H - B + 16, xv);
    }
  } else {
    double sx = svg__step(x1 - x0, 8);
    for (v = ceil(x0 / sx) * sx; v <= x1 + 1e-9; v += sx) {
      fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n",
              SVG_X(v), T, SVG_X(v), H - B);
      fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n", SVG_X(v),
              H - B + 16, v);
    }
  }
  fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
             "stroke=\"black\"/>\n", L, T, W - L - R, H - T - B);
  fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">", (W - R + L) / 2, H - 15);
  svg__text(f, xlabel);
  fprintf(f, "</text>\n<text transform=\"translate(18 %.1f) rotate(-90)\" text-anchor=\"middle\">",
          (H - B + T) / 2);
  svg__text(f, ylabel);
  fprintf(f, "</text>\n");
  for (i = 0; i < ns; i++) {
    const char *c = col[i % 8];
    int first = 1;
    fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\" points=\"", c);
    for (j = 0; j < s[i].n; j++) {
      if (!isfinite(s[i].y[j])) continue;
      fprintf(f, "%s%.1f,%.1f", first ? "" : " ", SVG_X(s[i].x[j]), SVG_Y(s[i].y[j]));
      first = 0;
    }
    fprintf(f, "\"/>\n");
    for (j = 0; j < s[i].n; j++)
      if (isfinite(s[i].y[j]))
        fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n", SVG_X(s[i].x[j]),
                SVG_Y(s[i].y[j]), c);
    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
               "stroke-width=\"2\"/>\n", W - R + 12, T + 12 + 18.0 * i, W - R + 32, T + 12 + 18.0 * i, c);
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\">", W - R + 38, T + 16 + 18.0 * i);
    svg__text(f, s[i].name);
    fprintf(f, "</text>\n");
  }
#undef SVG_X
#undef SVG_Y
  fprintf(f, "</svg>\n");
  return fclose(f) ? -1 : 0;
}

#endif
