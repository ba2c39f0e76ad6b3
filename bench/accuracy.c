/* bench/accuracy.c - speed against accuracy: one markdown table per knob
   (time and error) and an SVG plot of time against error.
     build/bench_accuracy [--scenes-dir DIR] [--quick] [--reps N] [--svg FILE]
   `make bench-accuracy` runs it on the shipped scenes and, when present,
   ../shared/scenes (read in place, never copied). One thread; the
   configurations of a knob are timed side by side (interleaved within each
   repetition), the median of the repetitions is reported.

   Rays: every packet of a 2-bounce diffuse render (examples/workloads.h,
   primary, shadow and bounce rays) captured through wl_config.hook, then
   replayed in ADAPTIVE mode (shadow packets with arpr_occluded).
   Errors, against an independent double-precision brute force (Moller-
   Trumbore in double, no epsilon) on a sample of the closest-hit rays:
     wrong   the returned triangle is neither the double answer nor, in
             double, a hit within 1e-5 relative of the double distance (an
             edge or a tie); a miss where double has a clear hit (every
             barycentric >= 1e-6) is wrong, so is a hit where double misses
             by more than 1e-6
     RMSE    of the relative distance error (t - t_double) / t_double over
             the rays that agree on the triangle
     leaks   rays from inside closed meshes (a 128x64 sphere, a 6x32x32x2
             cube) aimed exactly at vertices and along shared edges that
             miss everything, per million rays
   Knobs: 1 triangle test, 2 box test, 3 SAH bins x leaf_max, 4 samples per
   pixel against a high-sample reference image, 5 reorder threshold and
   packet size. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime (bench/timing.h) */
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "timing.h"
#include "obj.h"
#include "workloads.h"
#include <stdio.h>

/* ---- options, timing ---- */
static int g_quick, g_reps = 5;

/* ---- captured rays ---- */
typedef struct capture { arpr_packet *p; int *occ; int n, cap; long rays; } capture;
static void cap_hook(void *user, int kind, const arpr_packet *p, int occlusion) {
  capture *c = (capture *)user;
  (void)kind;
  if (c->n == c->cap) {
    c->cap = c->cap ? 2 * c->cap : 256;
    c->p = (arpr_packet *)realloc(c->p, sizeof(arpr_packet) * (size_t)c->cap);
    c->occ = (int *)realloc(c->occ, sizeof(int) * (size_t)c->cap);
    if (!c->p || !c->occ) { fprintf(stderr, "out of memory\n"); exit(1); }
  }
  c->p[c->n] = *p;
  c->occ[c->n++] = occlusion;
  c->rays += p->count;
}
static void capture_rays(const wl_scene *s, capture *c, int res) {
  wl_config cfg;
  float *img = (float *)malloc(sizeof(float) * 3 * (size_t)res * (size_t)res);
  wl_config_default(&cfg);
  cfg.width = cfg.height = res; cfg.spp = 1; cfg.workload = WL_DIFFUSE; cfg.bounces = 2; cfg.threads = 1;
  cfg.hook = cap_hook; cfg.hook_user = c;
  memset(c, 0, sizeof *c);
  wl_render(s, &cfg, img, NULL);
  free(img);
}
/* the captured rays regrouped into packets of `size` rays (same order) */
static void repack(const capture *in, capture *out, int size) {
  int i, j;
  memset(out, 0, sizeof *out);
  for (i = 0; i < in->n; i++)
    for (j = 0; j < in->p[i].count; j++) {
      arpr_packet *q;
      if (out->n == 0 || out->p[out->n - 1].count == size || out->occ[out->n - 1] != in->occ[i]) {
        arpr_packet e;
        e.count = 0;
        cap_hook(out, 0, &e, in->occ[i]);
      }
      q = &out->p[out->n - 1];
      q->ox[q->count] = in->p[i].ox[j]; q->oy[q->count] = in->p[i].oy[j]; q->oz[q->count] = in->p[i].oz[j];
      q->dx[q->count] = in->p[i].dx[j]; q->dy[q->count] = in->p[i].dy[j]; q->dz[q->count] = in->p[i].dz[j];
      q->tmin[q->count] = in->p[i].tmin[j]; q->tmax[q->count] = in->p[i].tmax[j];
      q->count++;
      out->rays++;
    }
}
static void cap_free(capture *c) { free(c->p); free(c->occ); memset(c, 0, sizeof *c); }

static arpr_mode g_mode = ARPR_MODE_ADAPTIVE; /* the mode trace_all traces in */
static double trace_all(const arpr_scene *s, const capture *c, const arpr_trace_options *opt, uint64_t *digest);
/* seconds per pass over the captured rays, passes repeated for >= 40 ms */
static double time_pass(const arpr_scene *s, const capture *c, const arpr_trace_options *opt) {
  double total = 0;
  int passes = 0;
  while (total < 0.04 || passes < 1) { total += trace_all(s, c, opt, NULL); passes++; }
  return total / passes;
}

/* traces every packet; returns seconds; hash of the answers in *digest */
static double trace_all(const arpr_scene *s, const capture *c, const arpr_trace_options *opt, uint64_t *digest) {
  static arpr_packet g;
  uint64_t h = 1469598103934665603ull;
  double t0 = bench_now(), t;
  int i, j;
  for (i = 0; i < c->n; i++) {
    g = c->p[i];
    if (c->occ[i]) arpr_occluded_ex(s, &g, g_mode, opt, NULL);
    else arpr_intersect_ex(s, &g, g_mode, opt, NULL);
    if (digest)
      for (j = 0; j < g.count; j++) {
        uint32_t v = c->occ[i] ? g.occluded[j] : g.tri[j];
        h = (h ^ v) * 1099511628211ull;
      }
  }
  t = bench_now() - t0;
  if (digest) *digest = h;
  return t;
}

/* ---- double-precision brute force ---- */
typedef struct dhit { double t, u, v; int ok; } dhit;
static dhit mt_double(const float *pos, const uint32_t *ix, uint32_t t, const double o[3], const double d[3], double eps) {
  const float *a = pos + 3 * ix[3 * t], *b = pos + 3 * ix[3 * t + 1], *c = pos + 3 * ix[3 * t + 2];
  double e1[3], e2[3], pv[3], tv[3], qv[3], det, inv;
  dhit h = { 0, 0, 0, 0 };
  int k;
  for (k = 0; k < 3; k++) { e1[k] = (double)b[k] - a[k]; e2[k] = (double)c[k] - a[k]; tv[k] = o[k] - a[k]; }
  pv[0] = d[1] * e2[2] - d[2] * e2[1]; pv[1] = d[2] * e2[0] - d[0] * e2[2]; pv[2] = d[0] * e2[1] - d[1] * e2[0];
  det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
  if (det == 0) return h;
  inv = 1.0 / det;
  h.u = (tv[0] * pv[0] + tv[1] * pv[1] + tv[2] * pv[2]) * inv;
  qv[0] = tv[1] * e1[2] - tv[2] * e1[1]; qv[1] = tv[2] * e1[0] - tv[0] * e1[2]; qv[2] = tv[0] * e1[1] - tv[1] * e1[0];
  h.v = (d[0] * qv[0] + d[1] * qv[1] + d[2] * qv[2]) * inv;
  h.t = (e2[0] * qv[0] + e2[1] * qv[1] + e2[2] * qv[2]) * inv;
  h.ok = h.u >= -eps && h.v >= -eps && h.u + h.v <= 1 + eps;
  return h;
}

/* the sample of closest-hit rays and their double answers */
typedef struct sample {
  arpr_packet *p; int np;       /* packets of the sample */
  uint32_t *tri; double *t, *margin;  /* per ray: double closest triangle, t, barycentric margin */
  int n;
} sample;

static void make_sample(const capture *c, const obj_mesh *m, int want, sample *s) {
  int i, j, step, k;
  long total = 0;
  memset(s, 0, sizeof *s);
  for (i = 0; i < c->n; i++) if (!c->occ[i]) total += c->p[i].count;
  step = (int)(total / want > 1 ? total / want : 1);
  s->p = (arpr_packet *)calloc((size_t)(want / ARPR_PACKET_MAX + 2), sizeof(arpr_packet));
  s->tri = (uint32_t *)malloc(sizeof(uint32_t) * (size_t)want);
  s->t = (double *)malloc(sizeof(double) * (size_t)want);
  s->margin = (double *)malloc(sizeof(double) * (size_t)want);
  for (i = 0, k = 0; i < c->n && s->n < want; i++) {
    if (c->occ[i]) continue;
    for (j = 0; j < c->p[i].count && s->n < want; j++, k++) {
      arpr_packet *q;
      if (k % step) continue;
      if (s->n % ARPR_PACKET_MAX == 0) s->p[s->np++].count = 0;
      q = &s->p[s->np - 1];
      q->ox[q->count] = c->p[i].ox[j]; q->oy[q->count] = c->p[i].oy[j]; q->oz[q->count] = c->p[i].oz[j];
      q->dx[q->count] = c->p[i].dx[j]; q->dy[q->count] = c->p[i].dy[j]; q->dz[q->count] = c->p[i].dz[j];
      q->tmin[q->count] = c->p[i].tmin[j]; q->tmax[q->count] = c->p[i].tmax[j];
      q->count++;
      s->n++;
    }
  }
  /* double brute force */
  for (i = 0; i < s->n; i++) {
    const arpr_packet *q = &s->p[i / ARPR_PACKET_MAX];
    int r = i % ARPR_PACKET_MAX;
    double o[3] = { q->ox[r], q->oy[r], q->oz[r] }, d[3] = { q->dx[r], q->dy[r], q->dz[r] }, best = INFINITY, mg = 0;
    uint32_t t, bt = ARPR_NO_HIT;
    for (t = 0; t < m->triangle_count; t++) {
      dhit h = mt_double(m->positions, m->indices, t, o, d, 0);
      if (h.ok && h.t >= q->tmin[r] && h.t <= q->tmax[r] && h.t < best) {
        best = h.t; bt = t;
        mg = fmin(h.u, fmin(h.v, 1 - h.u - h.v));
      }
    }
    s->tri[i] = bt; s->t[i] = best; s->margin[i] = mg;
  }
}
static void sample_free(sample *s) { free(s->p); free(s->tri); free(s->t); free(s->margin); memset(s, 0, sizeof *s); }

typedef struct errs { double wrong, rmse; long n; } errs;
static errs measure_errors(const arpr_scene *sc, const obj_mesh *m, const sample *s) {
  static arpr_packet g;
  errs e = { 0, 0, 0 };
  double se = 0;
  long agree = 0, wrong = 0;
  int pi, r;
  for (pi = 0; pi < s->np; pi++) {
    g = s->p[pi];
    arpr_intersect(sc, &g, ARPR_MODE_ADAPTIVE, NULL);
    for (r = 0; r < g.count; r++) {
      int i = pi * ARPR_PACKET_MAX + r;
      uint32_t dt = s->tri[i], at = g.tri[r];
      if (at == dt) {
        if (at != ARPR_NO_HIT && s->t[i] > 0) { double q = (g.tmax[r] - s->t[i]) / s->t[i]; se += q * q; agree++; }
        continue;
      }
      if (at == ARPR_NO_HIT) { if (s->margin[i] >= 1e-6) wrong++; continue; }
      {
        const arpr_packet *q = &s->p[pi];
        double o[3] = { q->ox[r], q->oy[r], q->oz[r] }, d[3] = { q->dx[r], q->dy[r], q->dz[r] };
        dhit h = mt_double(m->positions, m->indices, at, o, d, 1e-6);
        if (!h.ok || (dt != ARPR_NO_HIT && fabs(h.t - s->t[i]) > 1e-5 * fabs(s->t[i]) + 1e-12)) wrong++;
      }
    }
  }
  e.n = s->n;
  e.wrong = s->n ? (double)wrong / (double)s->n : 0;
  e.rmse = agree ? sqrt(se / (double)agree) : 0;
  return e;
}

/* ---- leak meshes ---- */
typedef struct mesh { float *p; uint32_t nv, capv; uint32_t *ix; uint32_t nt, capt; } mesh;
static uint32_t m_vert(mesh *m, float x, float y, float z) {
  if (m->nv == m->capv) { m->capv = m->capv ? 2 * m->capv : 256; m->p = (float *)realloc(m->p, sizeof(float) * 3 * m->capv); }
  m->p[3 * m->nv] = x; m->p[3 * m->nv + 1] = y; m->p[3 * m->nv + 2] = z;
  return m->nv++;
}
static void m_tri(mesh *m, uint32_t a, uint32_t b, uint32_t c) {
  if (m->nt == m->capt) { m->capt = m->capt ? 2 * m->capt : 256; m->ix = (uint32_t *)realloc(m->ix, sizeof(uint32_t) * 3 * m->capt); }
  m->ix[3 * m->nt] = a; m->ix[3 * m->nt + 1] = b; m->ix[3 * m->nt + 2] = c;
  m->nt++;
}
static void m_sphere(mesh *m, int sl, int st) {
  uint32_t top = m_vert(m, 0, 1, 0), bot;
  int i, j;
  for (i = 1; i < st; i++)
    for (j = 0; j < sl; j++) {
      double th = 3.14159265358979 * i / st, ph = 2 * 3.14159265358979 * j / sl;
      m_vert(m, (float)(sin(th) * cos(ph)), (float)cos(th), (float)(sin(th) * sin(ph)));
    }
  bot = m_vert(m, 0, -1, 0);
#define SV(i, j) (1 + (uint32_t)(((i) - 1) * sl + ((j) % sl)))
  for (j = 0; j < sl; j++) { m_tri(m, top, SV(1, j + 1), SV(1, j)); m_tri(m, bot, SV(st - 1, j), SV(st - 1, j + 1)); }
  for (i = 1; i + 1 < st; i++)
    for (j = 0; j < sl; j++) { m_tri(m, SV(i, j), SV(i, j + 1), SV(i + 1, j + 1)); m_tri(m, SV(i, j), SV(i + 1, j + 1), SV(i + 1, j)); }
#undef SV
}
/* closed cube [-1,1]^3, n x n quads per face, vertices shared (by a grid index) */
static void m_cube(mesh *m, int n) {
  int ax, side, i, j, g = n + 1;
  uint32_t *id = (uint32_t *)malloc(sizeof(uint32_t) * (size_t)(g * g * g));
  for (i = 0; i < g * g * g; i++) id[i] = UINT32_MAX;
  for (ax = 0; ax < 3; ax++)
    for (side = 0; side < 2; side++)
      for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
          uint32_t q[4];
          int c;
          for (c = 0; c < 4; c++) {
            int a1 = i + (c == 1 || c == 2), a2 = j + (c >= 2), cc[3], k;
            float x[3];
            cc[ax] = side ? n : 0; cc[(ax + 1) % 3] = a1; cc[(ax + 2) % 3] = a2;
            k = (cc[0] * g + cc[1]) * g + cc[2];
            if (id[k] == UINT32_MAX) {
              int t;
              for (t = 0; t < 3; t++) x[t] = cc[t] == n ? 1.0f : -1.0f + 2.0f * (float)cc[t] / (float)n;
              id[k] = m_vert(m, x[0], x[1], x[2]);
            }
            q[c] = id[k];
          }
          if (side) { m_tri(m, q[0], q[1], q[2]); m_tri(m, q[0], q[2], q[3]); }
          else { m_tri(m, q[0], q[2], q[1]); m_tri(m, q[0], q[3], q[2]); }
        }
  free(id);
}
static uint64_t lcg(uint64_t *s) { *s = *s * 6364136223846793005ull + 1442695040888963407ull; return *s >> 33; }
static float frand(uint64_t *s) { return (float)(lcg(s) & 0xFFFFFF) / 16777216.0f; }
/* packets of rays from inside aimed at vertices, edge midpoints, along edges */
static void leak_rays(const mesh *m, capture *c, int packets, uint64_t seed) {
  int pk, i, k;
  memset(c, 0, sizeof *c);
  for (pk = 0; pk < packets; pk++) {
    arpr_packet e;
    arpr_packet *q;
    e.count = 0;
    cap_hook(c, 0, &e, 1);
    q = &c->p[c->n - 1];
    for (i = 0; i < ARPR_PACKET_MAX; i++) {
      uint32_t t = (uint32_t)(lcg(&seed) % m->nt), ed = (uint32_t)(lcg(&seed) % 3);
      const float *a = m->p + 3 * m->ix[3 * t + ed], *b = m->p + 3 * m->ix[3 * t + (ed + 1) % 3];
      float o[3], s = frand(&seed);
      for (k = 0; k < 3; k++) {
        float tg = i % 3 == 0 ? a[k] : i % 3 == 1 ? (a[k] + b[k]) * 0.5f : a[k] + s * (b[k] - a[k]);
        o[k] = (frand(&seed) - 0.5f) * 0.6f;
        if (k == 0) { q->ox[i] = o[0]; q->dx[i] = tg - o[0]; }
        if (k == 1) { q->oy[i] = o[1]; q->dy[i] = tg - o[1]; }
        if (k == 2) { q->oz[i] = o[2]; q->dz[i] = tg - o[2]; }
      }
      q->tmin[i] = 0; q->tmax[i] = INFINITY;
    }
    q->count = ARPR_PACKET_MAX;
    c->rays += ARPR_PACKET_MAX;
  }
}
static double leaks_per_million(const arpr_scene *s, const capture *c) {
  static arpr_packet g;
  long miss = 0;
  int i, j;
  for (i = 0; i < c->n; i++) {
    g = c->p[i];
    arpr_occluded(s, &g, ARPR_MODE_ADAPTIVE, NULL);
    for (j = 0; j < g.count; j++) miss += !g.occluded[j];
  }
  return 1e6 * (double)miss / (double)c->rays;
}

/* ---- SVG ---- */
typedef struct pt { double x, y; char label[40]; } pt;
typedef struct panel { char title[96], xl[48], yl[48]; pt pts[64]; int n; } panel;
static panel g_panels[8];
static int g_npanels;
static panel *new_panel(const char *title, const char *xl, const char *yl) {
  panel *p = &g_panels[g_npanels++];
  memset(p, 0, sizeof *p);
  snprintf(p->title, sizeof p->title, "%s", title);
  snprintf(p->xl, sizeof p->xl, "%s", xl);
  snprintf(p->yl, sizeof p->yl, "%s", yl);
  return p;
}
static void add_pt(panel *p, double x, double y, const char *label) {
  if (p->n >= 64) return;
  p->pts[p->n].x = x; p->pts[p->n].y = y;
  snprintf(p->pts[p->n].label, sizeof p->pts[p->n].label, "%s", label);
  p->n++;
}
static void write_svg(const char *path) {
  FILE *f = fopen(path, "w");
  int pi, i, W = 520, H = 340, cols = 2;
  if (!f) { fprintf(stderr, "cannot write %s\n", path); return; }
  fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" font-size=\"11\">\n",
          W * cols, H * ((g_npanels + cols - 1) / cols));
  fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
  for (pi = 0; pi < g_npanels; pi++) {
    panel *p = &g_panels[pi];
    double x0 = (double)(pi % cols) * W + 60, y0 = (double)(pi / cols) * H + 30, pw = W - 90, ph = H - 80;
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    for (i = 0; i < p->n; i++) {
      xmin = fmin(xmin, p->pts[i].x); xmax = fmax(xmax, p->pts[i].x);
      ymin = fmin(ymin, p->pts[i].y); ymax = fmax(ymax, p->pts[i].y);
    }
    if (!(xmax > xmin)) { xmin -= 1; xmax += 1; }
    if (!(ymax > ymin)) { ymin -= 1; ymax += 1; }
    xmin -= 0.05 * (xmax - xmin); xmax += 0.05 * (xmax - xmin);
    ymin -= 0.05 * (ymax - ymin); ymax += 0.05 * (ymax - ymin);
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" font-size=\"13\" font-weight=\"bold\">%s</text>\n", x0, y0 - 10, p->title);
    fprintf(f, "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"none\" stroke=\"black\"/>\n", x0, y0, pw, ph);
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">%s</text>\n", x0 + pw / 2, y0 + ph + 32, p->xl);
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\" transform=\"rotate(-90 %.0f %.0f)\">%s</text>\n",
            x0 - 45, y0 + ph / 2, x0 - 45, y0 + ph / 2, p->yl);
    for (i = 0; i <= 4; i++) {
      double fx = xmin + (xmax - xmin) * i / 4, fy = ymin + (ymax - ymin) * i / 4;
      fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\" fill=\"#555\">%.3g</text>\n", x0 + pw * i / 4, y0 + ph + 14, fx);
      fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"end\" fill=\"#555\">%.3g</text>\n", x0 - 4, y0 + ph - ph * i / 4 + 4, fy);
    }
    for (i = 0; i < p->n; i++) {
      double px = x0 + pw * (p->pts[i].x - xmin) / (xmax - xmin), py = y0 + ph - ph * (p->pts[i].y - ymin) / (ymax - ymin);
      fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"#c33\"/>\n", px, py);
      fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" fill=\"#333\" font-size=\"9\">%s</text>\n", px + 5, py - 4, p->pts[i].label);
    }
  }
  fprintf(f, "</svg>\n");
  fclose(f);
}

/* ---- knobs 1 and 2: triangle and box tests (each alone, then both) ---- */
#define NCFG 4
static void knob_tests(const char *const *paths, const char *const *names, int nscenes) {
  static const struct { int tri, box; const char *name, *label; } cfg[NCFG] = { /* label: the figure's */
    { ARPR_TRIANGLE_WATERTIGHT, ARPR_BOX_ROBUST, "watertight + robust box (default)", "watertight+robust" },
    { ARPR_TRIANGLE_MOLLER, ARPR_BOX_ROBUST, "Moller-Trumbore + robust box", "moller" },
    { ARPR_TRIANGLE_WATERTIGHT, ARPR_BOX_PLAIN, "watertight + plain box", "plain box" },
    { ARPR_TRIANGLE_MOLLER, ARPR_BOX_PLAIN, "Moller-Trumbore + plain box (both fast choices)", "moller+plain" } };
  mesh lm[2];
  capture lr[2];
  panel *p1 = new_panel("1-2. triangle and box test", "trace time (ms, all scenes)", "wrong hits + leaks per million");
  double tot_t[NCFG] = { 0, 0, 0, 0 }, tot_e[NCFG] = { 0, 0, 0, 0 };
  int si, c, rep, k;
  memset(lm, 0, sizeof lm);
  m_sphere(&lm[0], 128, 64);
  m_cube(&lm[1], 32);
  leak_rays(&lm[0], &lr[0], g_quick ? 64 : 256, 11);
  leak_rays(&lm[1], &lr[1], g_quick ? 64 : 256, 12);
  printf("\n## 1-2. Triangle test and box test\n\n");
  printf("ADAPTIVE, one thread, 2-bounce diffuse rays (primary+shadow+bounce), median of %d; beside it the same\n"
         "rays through the one-ray kernel (SINGLE: what arpr_intersect1/arpr_occluded1 run); errors against a\n"
         "double-precision brute force on a sample of closest-hit rays; leaks: rays from inside a closed 128x64\n"
         "sphere and a 6x32x32x2 cube aimed exactly at vertices and along shared edges (%ld rays).\n\n",
         g_reps, lr[0].rays + lr[1].rays);
  printf("| scene | rays | configuration | time (ms) | vs default | Mrays/s | SINGLE (ms) | vs default | wrong-hit rate "
         "| t RMSE (rel) | leaks / M rays |\n");
  printf("|---|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  for (si = 0; si < nscenes; si++) {
    wl_scene ws[NCFG];
    capture cr;
    sample smp;
    char err[512];
    double times[NCFG][16], times1[NCFG][16], med[NCFG], med1[NCFG], leak[NCFG];
    errs e[NCFG];
    int ok = 1;
    for (c = 0; c < NCFG; c++) {
      arpr_scene_options o;
      memset(&o, 0, sizeof o);
      o.triangle_test = (arpr_triangle_test)cfg[c].tri; o.box_test = (arpr_box_test)cfg[c].box;
      if (wl_scene_load(&ws[c], paths[si], &o, err, sizeof err)) { fprintf(stderr, "%s\n", err); ok = 0; break; }
    }
    if (!ok) continue;
    capture_rays(&ws[0], &cr, g_quick ? 48 : 128);
    make_sample(&cr, &ws[0].mesh, ws[0].mesh.triangle_count > 100000 ? (g_quick ? 256 : 1024) : (g_quick ? 1024 : 4096), &smp);
    for (rep = 0; rep < g_reps; rep++)
      for (c = 0; c < NCFG; c++) {
        g_mode = ARPR_MODE_ADAPTIVE;
        times[c][rep] = time_pass(ws[c].scene, &cr, NULL);
        g_mode = ARPR_MODE_SINGLE;
        times1[c][rep] = time_pass(ws[c].scene, &cr, NULL);
      }
    g_mode = ARPR_MODE_ADAPTIVE;
    for (c = 0; c < NCFG; c++) {
      arpr_scene *ls[2];
      arpr_scene_options o;
      memset(&o, 0, sizeof o);
      o.triangle_test = (arpr_triangle_test)cfg[c].tri; o.box_test = (arpr_box_test)cfg[c].box;
      med[c] = bench_median(times[c], g_reps);
      med1[c] = bench_median(times1[c], g_reps);
      e[c] = measure_errors(ws[c].scene, &ws[c].mesh, &smp);
      leak[c] = 0;
      for (k = 0; k < 2; k++) {
        arpr_scene_create(&ls[k], lm[k].p, lm[k].nv, lm[k].ix, lm[k].nt, &o);
        leak[c] += leaks_per_million(ls[k], &lr[k]) * (double)lr[k].rays;
        arpr_scene_destroy(ls[k]);
      }
      leak[c] /= (double)(lr[0].rays + lr[1].rays);
      printf("| %s | %ld | %s | %.1f | %+.1f%% | %.2f | %.1f | %+.1f%% | %.2e | %.2e | %.0f |\n", names[si], cr.rays,
             cfg[c].name, 1e3 * med[c], 100 * (med[c] / med[0] - 1), (double)cr.rays / med[c] / 1e6, 1e3 * med1[c],
             100 * (med1[c] / med1[0] - 1), e[c].wrong, e[c].rmse, leak[c]);
      tot_t[c] += 1e3 * med[c];
      tot_e[c] += e[c].wrong * 1e6 + leak[c];
    }
    sample_free(&smp);
    cap_free(&cr);
    for (c = 0; c < NCFG; c++) wl_scene_free(&ws[c]);
  }
  for (c = 0; c < NCFG; c++) add_pt(p1, tot_t[c], tot_e[c], cfg[c].label);
  for (k = 0; k < 2; k++) { cap_free(&lr[k]); free(lm[k].p); free(lm[k].ix); }
}

/* ---- knob 3: builder ---- */
static void knob_builder(const char *path, const char *name) {
  static const int bins[5] = { 4, 8, 16, 32, 64 }, leaves[5] = { 1, 2, 4, 8, 16 };
  wl_scene ws;
  capture cr;
  char err[512], lab[40];
  arpr_scene *sc[25];
  double bt[25], tt[25][16], sah[25];
  uint64_t dg[25];
  int i, rep, nodes[25];
  panel *p = new_panel("3. builder (bins x leaf_max)", "trace time (ms)", "SAH cost");
  if (wl_scene_load(&ws, path, NULL, err, sizeof err)) { fprintf(stderr, "%s\n", err); return; }
  capture_rays(&ws, &cr, g_quick ? 48 : 128);
  for (i = 0; i < 25; i++) {
    arpr_scene_options o;
    arpr_scene_info in;
    double t0 = bench_now();
    memset(&o, 0, sizeof o);
    memset(&in, 0, sizeof in);
    o.bins = bins[i / 5]; o.leaf_max = leaves[i % 5];
    arpr_scene_create(&sc[i], ws.mesh.positions, ws.mesh.vertex_count, ws.mesh.indices, ws.mesh.triangle_count, &o);
    bt[i] = bench_now() - t0;
    arpr_scene_get_info(sc[i], &in);
    sah[i] = in.sah_cost; nodes[i] = (int)in.node_count;
    trace_all(sc[i], &cr, NULL, &dg[i]);
  }
  for (rep = 0; rep < g_reps; rep++)
    for (i = 0; i < 25; i++) tt[i][rep] = time_pass(sc[i], &cr, NULL);
  printf("\n## 3. Builder: SAH bins and leaf size (%s, %u triangles, %ld rays)\n\n", name, ws.mesh.triangle_count, cr.rays);
  printf("Answers are the same for every build (ties go to the lower triangle id): the knob trades build time\n"
         "against trace time only. Trace: ADAPTIVE, one thread, median of %d.\n\n", g_reps);
  printf("| bins | leaf_max | build (ms) | nodes | SAH cost | trace (ms) | vs 16/4 | same answers |\n|--:|--:|--:|--:|--:|--:|--:|---|\n");
  for (i = 0; i < 25; i++) {
    double m = bench_median(tt[i], g_reps), ref = bench_median(tt[2 * 5 + 2], g_reps);
    printf("| %d | %d | %.1f | %d | %.2f | %.1f | %+.1f%% | %s |\n", bins[i / 5], leaves[i % 5], 1e3 * bt[i], nodes[i], sah[i],
           1e3 * m, 100 * (m / ref - 1), dg[i] == dg[12] ? "yes" : "NO");
    snprintf(lab, sizeof lab, "%d/%d", bins[i / 5], leaves[i % 5]);
    add_pt(p, 1e3 * m, sah[i], lab);
  }
  for (i = 0; i < 25; i++) arpr_scene_destroy(sc[i]);
  cap_free(&cr);
  wl_scene_free(&ws);
}

/* ---- knob 4: samples per pixel ---- */
static void knob_spp(const char *path, const char *name) {
  wl_scene ws;
  wl_config cfg;
  wl_result res;
  char err[512], lab[40];
  int res_px = g_quick ? 32 : 64, ref_spp = g_quick ? 128 : 512, spp, i, n;
  float *ref, *img;
  panel *p = new_panel("4. samples per pixel", "render time (s)", "RMSE to the reference image");
  if (wl_scene_load(&ws, path, NULL, err, sizeof err)) { fprintf(stderr, "%s\n", err); return; }
  n = res_px * res_px * 3;
  ref = (float *)malloc(sizeof(float) * (size_t)n);
  img = (float *)malloc(sizeof(float) * (size_t)n);
  wl_config_default(&cfg);
  cfg.width = cfg.height = res_px; cfg.workload = WL_DIFFUSE; cfg.bounces = 2; cfg.threads = 1; cfg.seed = 12345;
  cfg.spp = ref_spp;
  wl_render(&ws, &cfg, ref, &res);
  printf("\n## 4. Samples per pixel (%s, %dx%d, 2-bounce diffuse, one thread)\n\n", name, res_px, res_px);
  printf("RMSE over all pixels and channels against a %d-spp reference rendered with a different seed.\n\n", ref_spp);
  printf("| spp | time (s) | rays | RMSE | RMSE x sqrt(spp) |\n|--:|--:|--:|--:|--:|\n");
  for (spp = 1; spp <= (g_quick ? 16 : 64); spp *= 2) {
    double se = 0, ts[16], rm;
    int rep, reps = spp <= 8 ? g_reps : 1;
    cfg.spp = spp; cfg.seed = 777;
    for (rep = 0; rep < reps; rep++) { wl_render(&ws, &cfg, img, &res); ts[rep] = res.seconds; }
    for (i = 0; i < n; i++) se += ((double)img[i] - ref[i]) * ((double)img[i] - ref[i]);
    rm = sqrt(se / n);
    printf("| %d | %.3f | %lu | %.4f | %.3f |\n", spp, bench_median(ts, reps), (unsigned long)res.rays, rm, rm * sqrt((double)spp));
    snprintf(lab, sizeof lab, "%d spp", spp);
    add_pt(p, bench_median(ts, reps), rm, lab);
  }
  free(ref); free(img);
  wl_scene_free(&ws);
}

/* ---- knob 5: reorder threshold and packet size ---- */
static void knob_reorder(const char *path, const char *name) {
  static const float th[5] = { 0, 0.25f, 0.5f, 0.75f, 1 };
  static const int sizes[4] = { 16, 64, 128, 256 };
  wl_scene ws;
  capture cr, rp[4];
  char err[512], lab[40];
  double tt[5][4][16];
  uint64_t dg[5][4];
  int a, b, rep;
  panel *p = new_panel("5. reorder threshold x packet size", "threshold", "trace time (ms)");
  if (wl_scene_load(&ws, path, NULL, err, sizeof err)) { fprintf(stderr, "%s\n", err); return; }
  capture_rays(&ws, &cr, g_quick ? 48 : 128);
  for (b = 0; b < 4; b++) repack(&cr, &rp[b], sizes[b]);
  for (rep = 0; rep < g_reps; rep++)
    for (a = 0; a < 5; a++)
      for (b = 0; b < 4; b++) {
        arpr_trace_options o = arpr_trace_options_default();
        o.reorder_threshold = th[a];
        o.hybrid = 0; /* the paper's traversal for every packet (with the hybrid the bounce and shadow
                         packets go ray by ray, and the threshold never acts on them) */
        if (rep == 0) trace_all(ws.scene, &rp[b], &o, &dg[a][b]);
        tt[a][b][rep] = time_pass(ws.scene, &rp[b], &o);
      }
  printf("\n## 5. Reorder threshold and packet size (%s, %ld rays, ADAPTIVE with hybrid = 0, one thread)\n\n", name,
         cr.rays);
  printf("Trace time in ms, median of %d. The rays are the same in every cell (regrouped in capture order);\n"
         "the answers are identical in every cell.\n\n| threshold |", g_reps);
  for (b = 0; b < 4; b++) printf(" %d rays |", sizes[b]);
  printf("\n|--:|");
  for (b = 0; b < 4; b++) printf("--:|");
  printf("\n");
  for (a = 0; a < 5; a++) {
    printf("| %.2f |", th[a]);
    for (b = 0; b < 4; b++) {
      double m = bench_median(tt[a][b], g_reps);
      printf(" %.1f%s |", 1e3 * m, dg[a][b] == dg[0][3] ? "" : " (DIFFERENT ANSWERS)");
      if (b == 3 || b == 0) { snprintf(lab, sizeof lab, "%d rays", sizes[b]); add_pt(p, th[a], 1e3 * m, a == 4 ? lab : ""); }
    }
    printf("\n");
  }
  for (b = 0; b < 4; b++) cap_free(&rp[b]);
  cap_free(&cr);
  wl_scene_free(&ws);
}

static int exists(const char *p) {
  FILE *f = fopen(p, "rb");
  if (f) fclose(f);
  return f != NULL;
}

int main(int argc, char **argv) {
  const char *dir = NULL, *svg = "bench/figures/accuracy.svg";
  const char *paths[4], *names[4];
  char conf[1024], sponza[1024];
  int i, n = 0;
  double t0 = bench_now();
  for (i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--scenes-dir") && i + 1 < argc) dir = argv[++i];
    else if (!strcmp(argv[i], "--quick")) g_quick = 1;
    else if (!strcmp(argv[i], "--reps") && i + 1 < argc) g_reps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--svg") && i + 1 < argc) svg = argv[++i];
    else { fprintf(stderr, "usage: %s [--scenes-dir DIR] [--quick] [--reps N] [--svg FILE]\n", argv[0]); return 2; }
  }
  if (g_reps < 1) g_reps = 1;
  if (g_reps > 16) g_reps = 16;
  if (g_quick && g_reps > 3) g_reps = 3;
  paths[n] = "scenes/cornell.obj"; names[n++] = "cornell";
  paths[n] = "scenes/atrium.obj"; names[n++] = "atrium";
  if (dir) {
    snprintf(conf, sizeof conf, "%s/conference/conference.obj", dir);
    snprintf(sponza, sizeof sponza, "%s/sponza/sponza.obj", dir);
    if (exists(conf) && !g_quick) { paths[n] = conf; names[n++] = "conference"; }
    if (exists(sponza) && !g_quick) { paths[n] = sponza; names[n++] = "sponza"; }
  }
  printf("# arpr: speed against accuracy\n\narpr %d.%d.%d, %s back end, one thread%s.\n", ARPR_VERSION_MAJOR,
         ARPR_VERSION_MINOR, ARPR_VERSION_PATCH, ARPR__SSE ? "SSE" : "scalar", g_quick ? ", --quick" : "");
  knob_tests(paths, names, n);
  knob_builder(n > 2 ? paths[2] : paths[1], n > 2 ? names[2] : names[1]);
  knob_spp(paths[0], names[0]);
  knob_reorder(n > 2 ? paths[2] : paths[1], n > 2 ? names[2] : names[1]);
  write_svg(svg);
  printf("\n(wrote %s; %.0f s in all)\n", svg, bench_now() - t0);
  return 0;
}
