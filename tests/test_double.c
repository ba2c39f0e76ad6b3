/* tests/test_double.c - an independent double-precision brute force
   (Moller-Trumbore in double, no epsilon) as a sanity check of what the
   library computes: same triangle and t within a relative 1e-4 for all but
   a tiny fraction of rays; disagreement is excused only when the library's
   triangle is, in double, within that tolerance of the double answer (an
   edge or a tie). */
#include "util.h"

typedef struct dhit { double t, u, v; int ok; } dhit;

/* eps widens the edges (0: exact) */
static dhit mt_double(const tmesh *m, uint32_t t, const double o[3], const double d[3], double eps) {
  const float *a = m->p + 3 * m->ix[3 * t], *b = m->p + 3 * m->ix[3 * t + 1], *c = m->p + 3 * m->ix[3 * t + 2];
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

/* Barycentric width of float rounding on triangle t: a few ulps of the
   coordinates' magnitude over the triangle's smallest height. A ray aimed at
   a vertex of a sliver thinner than that is a hit or a miss by rounding. */
static double float_bary_tol(const tmesh *m, uint32_t t, const double o[3]) {
  const float *v[3];
  double mag = fabs(o[0]) + fabs(o[1]) + fabs(o[2]), e1[3], e2[3], c[3], area2, lmax = 0;
  int k, j;
  for (j = 0; j < 3; j++) v[j] = m->p + 3 * m->ix[3 * t + j];
  for (j = 0; j < 3; j++) {
    double l = 0;
    for (k = 0; k < 3; k++) {
      double e = (double)v[(j + 1) % 3][k] - v[j][k];
      l += e * e;
      if (fabs(v[j][k]) > mag) mag = fabs(v[j][k]);
    }
    if (sqrt(l) > lmax) lmax = sqrt(l);
  }
  for (k = 0; k < 3; k++) { e1[k] = (double)v[1][k] - v[0][k]; e2[k] = (double)v[2][k] - v[0][k]; }
  c[0] = e1[1] * e2[2] - e1[2] * e2[1]; c[1] = e1[2] * e2[0] - e1[0] * e2[2]; c[2] = e1[0] * e2[1] - e1[1] * e2[0];
  area2 = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  if (!(area2 > 0)) return 1;
  return 16 * 1.1920929e-07 * mag / (area2 / lmax);
}

static void check_against_double(const tmesh *m, rng *r, int packets, const char *what) {
  arpr_scene *s = tm_scene(m, NULL);
  arpr_packet *p = pk_new(), *g = pk_new();
  long rays = 0, bad = 0, ties = 0, hits = 0;
  int it, i, mi;
  if (!s) { free(p); free(g); return; }
  for (it = 0; it < packets; it++) {
    pk_fill(p, r, ARPR_PACKET_MAX, it % 2 ? RK_INCOHERENT : RK_MIXED, m, it % 4);
    for (mi = 0; mi < 6; mi++) {
      *g = *p;
      if (mi == 5) CHECK(arpr_intersect_reference(s, g) == ARPR_OK);
      else CHECK(arpr_intersect(s, g, all_modes[mi], NULL) == ARPR_OK);
      for (i = 0; i < p->count; i++) {
        double o[3] = { p->ox[i], p->oy[i], p->oz[i] }, d[3] = { p->dx[i], p->dy[i], p->dz[i] };
        double best = INFINITY, tol;
        uint32_t t, bt = ARPR_NO_HIT;
        for (t = 0; t < m->nt; t++) {
          dhit h = mt_double(m, t, o, d, 0);
          if (h.ok && h.t >= p->tmin[i] && h.t <= p->tmax[i] && h.t < best) { best = h.t; bt = t; }
        }
        rays++;
        if (bt != ARPR_NO_HIT) hits++;
        tol = 1e-4 * (best == INFINITY ? 1 : fabs(best) + 1e-30);
        if (g->tri[i] == bt && (bt == ARPR_NO_HIT || fabs(g->tmax[i] - best) <= tol)) continue;
        {
          /* excused: the library's triangle is hit in double with edges
             widened by 1e-4 at its t, and a closer double answer (if any)
             lies within 1e-4 of an edge (shrunk edges miss it) */
          int lib_ok = 1, dbl_ok = 1;
          double tl = g->tmax[i];
          if (g->tri[i] != ARPR_NO_HIT) {
            dhit h = mt_double(m, g->tri[i], o, d, 1e-4 + float_bary_tol(m, g->tri[i], o));
            lib_ok = h.ok && fabs(h.t - tl) <= 1e-4 * (fabs(tl) + 1e-30);
          }
          if (bt != ARPR_NO_HIT && (g->tri[i] == ARPR_NO_HIT || best < tl - tol)) {
            dhit h = mt_double(m, bt, o, d, -1e-4);
            dbl_ok = !h.ok;
          }
          if (lib_ok && dbl_ok) { ties++; continue; }
        }
        if (bad++ < 5) {
          printf("  %s (%s): double says tri %u t %.9g, library tri %u t %.9g\n", what,
                 mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), bt, best, g->tri[i], g->tmax[i]);
          print_ray(p, i);
        }
      }
    }
  }
  CHECKF(hits > rays / 10, "%s: too few hits (%ld of %ld) for a meaningful check", what, hits, rays);
  CHECKF(ties * 20 < rays, "%s: %ld of %ld rays excused as edge/tie cases", what, ties, rays);
  CHECKF(bad * 1000 < rays, "%s: %ld of %ld rays disagree with double precision (%ld ties excused)",
         what, bad, rays, ties);
  arpr_scene_destroy(s);
  free(p); free(g);
}

void test_double_soup(void) {
  rng r = { 1001 };
  tmesh m = { 0 };
  gen_soup(&m, &r, 1200, -10, 10, 1.0f);
  check_against_double(&m, &r, scaled(16, 4), "soup");
  tm_free(&m);
}

void test_double_closed(void) {
  rng r = { 1002 };
  tmesh m = { 0 };
  float lo[3] = { -5, -1, -2 }, hi[3] = { -2, 3, 2 };
  gen_sphere(&m, 2, 0, 0, 2.5f, 32, 16);
  gen_box(&m, lo, hi, 3);
  check_against_double(&m, &r, scaled(16, 4), "sphere+box");
  tm_free(&m);
}

void test_double_far(void) { /* far from the origin, large and small */
  rng r = { 1003 };
  tmesh m = { 0 };
  gen_soup(&m, &r, 600, 9990, 10010, 0.5f);
  check_against_double(&m, &r, scaled(10, 3), "far soup");
  tm_free(&m);
  gen_soup(&m, &r, 600, -0.01f, 0.01f, 0.0005f);
  check_against_double(&m, &r, scaled(10, 3), "tiny soup");
  tm_free(&m);
}
