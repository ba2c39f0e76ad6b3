/* tests/test_modes.c - every traversal mode against the brute-force
   reference, bit for bit, on random and adversarial scenes and rays. */
#include "util.h"

/* many packets of every ray kind and t-range flavour against one mesh */
static int sweep(const tmesh *m, const arpr_scene_options *opt, rng *r, int packets, const char *what) {
  arpr_scene *s = tm_scene(m, opt);
  arpr_packet *p = pk_new();
  int i, bad = 0;
  char buf[160];
  if (!s) { free(p); return 1; }
  for (i = 0; i < packets; i++) {
    int kind = i % RK_COUNT, tf = (i / RK_COUNT) % 4;
    int n = i % 3 == 0 ? 1 + rng_int(r, ARPR_PACKET_MAX) : ARPR_PACKET_MAX;
    pk_fill(p, r, n, kind, m, tf);
    snprintf(buf, sizeof buf, "%s packet %d kind %d tflags %d n %d", what, i, kind, tf, n);
    bad += check_modes(s, p, buf, NULL);
  }
  arpr_scene_destroy(s);
  free(p);
  return bad;
}

void test_modes_soup(void) {
  static const int sizes[] = { 1, 2, 3, 7, 64, 500, 3000 };
  rng r = { 101 };
  unsigned k;
  for (k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
    tmesh m = { 0 };
    gen_soup(&m, &r, sizes[k], -10, 10, sizes[k] > 100 ? 0.6f : 3.0f);
    CHECK(sweep(&m, NULL, &r, scaled(sizes[k] > 1000 ? 28 : 42, 14), "soup") == 0);
    tm_free(&m);
  }
}

void test_modes_mixed_scene(void) {
  rng r = { 202 };
  tmesh m = { 0 };
  float lo[3] = { -3, -3, -3 }, hi[3] = { 3, 2, 4 };
  gen_sphere(&m, 5, 0, 0, 2, 24, 12);
  gen_box(&m, lo, hi, 3);
  gen_grid(&m, 10, 10, -3.5f, &r);
  gen_soup(&m, &r, 400, -8, 8, 0.5f);
  gen_dups(&m, &r, 20, 5);
  CHECK(sweep(&m, NULL, &r, scaled(70, 14), "mixed") == 0);
  tm_free(&m);
}

/* closed meshes: every ray starting inside must hit (watertight) */
static void closed_inside(const tmesh *m, const float c[3], float spread, rng *r, const char *what) {
  arpr_scene *s = tm_scene(m, NULL);
  arpr_packet *p = pk_new(), *g = pk_new();
  int it, i, k, mi, misses = 0;
  if (!s) { free(p); free(g); return; }
  for (it = 0; it < scaled(24, 6); it++) {
    p->count = ARPR_PACKET_MAX;
    for (i = 0; i < p->count; i++) {
      float o[3], d[3];
      uint32_t v = (uint32_t)rng_int(r, (int)m->nv), t = (uint32_t)rng_int(r, (int)m->nt);
      for (k = 0; k < 3; k++) o[k] = it % 2 ? c[k] : c[k] + rng_range(r, -spread, spread);
      switch (i % 4) {
      case 0: for (k = 0; k < 3; k++) d[k] = m->p[3 * v + k] - o[k]; break; /* through a vertex */
      case 1: for (k = 0; k < 3; k++) /* through an edge */
          d[k] = (m->p[3 * m->ix[3 * t] + k] + m->p[3 * m->ix[3 * t + 1] + k]) * 0.5f - o[k];
        break;
      case 2: for (k = 0; k < 3; k++) d[k] = rng_int(r, 2) ? 0.0f : -0.0f;
        d[rng_int(r, 3)] = rng_int(r, 2) ? 1.0f : -1.0f; break;
      default: rng_dir(r, d);
      }
      pk_ray(p, i, o, d, 0, INFINITY);
    }
    check_modes(s, p, what, NULL);
    for (mi = 0; mi < 6; mi++) {
      *g = *p;
      if (mi == 5) arpr_intersect_reference(s, g);
      else arpr_intersect(s, g, all_modes[mi], NULL);
      for (i = 0; i < p->count; i++)
        if (g->tri[i] == ARPR_NO_HIT) {
          if (misses++ < 3) { printf("  %s: leak (%s):\n", what, mi == 5 ? "reference" : arpr_mode_name(all_modes[mi])); print_ray(p, i); }
        }
    }
  }
  CHECKF(misses == 0, "%s: %d rays from inside a closed mesh missed it", what, misses);
  arpr_scene_destroy(s);
  free(p); free(g);
}

void test_modes_closed_meshes(void) {
  rng r = { 303 };
  tmesh m = { 0 };
  float lo[3] = { -1, -2, -0.5f }, hi[3] = { 3, 1, 0.75f }, c[3] = { 1, -0.5f, 0.125f };
  float z[3] = { 0, 0, 0 }, far[3] = { 1000, -2000, 500 };
  gen_sphere(&m, 0, 0, 0, 1, 40, 20);
  closed_inside(&m, z, 0.3f, &r, "sphere");
  tm_free(&m);
  gen_sphere(&m, 1000, -2000, 500, 0.01f, 16, 9);
  closed_inside(&m, far, 0.002f, &r, "small far sphere");
  tm_free(&m);
  gen_box(&m, lo, hi, 4);
  closed_inside(&m, c, 0.4f, &r, "box");
  tm_free(&m);
  gen_box(&m, lo, hi, 1);
  closed_inside(&m, c, 0.4f, &r, "box 12 triangles");
  tm_free(&m);
}

/* 2D closed-triangle containment, exact for the small dyadic inputs used */
static int contains2(const float *p, const uint32_t *ix, double x, double y) {
  double a[2] = { p[3 * ix[0]], p[3 * ix[0] + 1] }, b[2] = { p[3 * ix[1]], p[3 * ix[1] + 1] };
  double c[2] = { p[3 * ix[2]], p[3 * ix[2] + 1] };
  double e0 = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
  double e1 = (c[0] - b[0]) * (y - b[1]) - (c[1] - b[1]) * (x - b[0]);
  double e2 = (a[0] - c[0]) * (y - c[1]) - (a[1] - c[1]) * (x - c[0]);
  return (e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0);
}

/* grid with shared edges: vertical rays exactly through vertices and edges
   hit the lowest-id triangle that contains the point, at t exactly 5 */
void test_modes_grid_ties(void) {
  rng r = { 404 };
  int rep;
  for (rep = 0; rep < 3; rep++) {
    tmesh m = { 0 };
    arpr_scene *s;
    arpr_packet *p = pk_new(), *g = pk_new();
    int it, i, mi, wrong = 0;
    gen_grid(&m, 8, 8, 0, &r);
    s = tm_scene(&m, NULL);
    if (!s) { free(p); free(g); tm_free(&m); return; }
    for (it = 0; it < scaled(12, 4); it++) {
      p->count = ARPR_PACKET_MAX;
      for (i = 0; i < p->count; i++) {
        float o[3], d[3] = { 0, 0, -1 };
        o[0] = (float)rng_int(&r, 19) * 0.5f - 0.5f; /* -0.5 .. 8.5 in halves */
        o[1] = (float)rng_int(&r, 19) * 0.5f - 0.5f;
        o[2] = 5;
        if (i % 3 == 1) { d[0] = -0.0f; d[1] = 0.0f; }
        if (i % 3 == 2) { d[0] = 0.0f; d[1] = -0.0f; }
        pk_ray(p, i, o, d, 0, INFINITY);
      }
      check_modes(s, p, "grid vertical", NULL);
      for (mi = 0; mi < 6; mi++) {
        *g = *p;
        if (mi == 5) arpr_intersect_reference(s, g);
        else arpr_intersect(s, g, all_modes[mi], NULL);
        for (i = 0; i < p->count; i++) {
          uint32_t t, want = ARPR_NO_HIT;
          for (t = 0; t < m.nt && want == ARPR_NO_HIT; t++)
            if (contains2(m.p, m.ix + 3 * t, p->ox[i], p->oy[i])) want = t;
          if (g->tri[i] != want || (want != ARPR_NO_HIT && fabsf(g->tmax[i] - 5) > 5e-6f)) {
            if (wrong++ < 5) {
              printf("  grid (%s): point (%g,%g) want tri %u got %u t %a\n",
                     mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), p->ox[i], p->oy[i],
                     want, g->tri[i], g->tmax[i]);
              print_ray(p, i);
            }
          }
        }
      }
    }
    CHECKF(wrong == 0, "%d vertical rays through grid vertices/edges got the wrong triangle", wrong);
    /* tilted rays through interior vertices and edges: must hit, modes agree */
    for (it = 0; it < scaled(12, 4); it++) {
      p->count = ARPR_PACKET_MAX;
      for (i = 0; i < p->count; i++) {
        float o[3], d[3], q[3];
        q[0] = (float)(2 + rng_int(&r, 13)) * 0.5f; /* 1 .. 7 */
        q[1] = (float)(2 + rng_int(&r, 13)) * 0.5f;
        q[2] = 0;
        o[0] = rng_range(&r, -4, 12); o[1] = rng_range(&r, -4, 12); o[2] = rng_range(&r, -6, 6);
        if (o[2] == 0) o[2] = 1;
        d[0] = q[0] - o[0]; d[1] = q[1] - o[1]; d[2] = q[2] - o[2];
        pk_ray(p, i, o, d, 0, INFINITY);
      }
      check_modes(s, p, "grid tilted", NULL);
      for (mi = 0; mi < 6; mi++) {
        int misses = 0;
        *g = *p;
        if (mi == 5) arpr_intersect_reference(s, g);
        else arpr_intersect(s, g, all_modes[mi], NULL);
        for (i = 0; i < p->count; i++)
          if (g->tri[i] == ARPR_NO_HIT && misses++ < 2) print_ray(p, i);
        CHECKF(misses == 0, "grid tilted: %d rays through interior vertices/edges missed (%s)",
               misses, mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]));
      }
    }
    arpr_scene_destroy(s);
    free(p); free(g);
    tm_free(&m);
  }
}

static int same_coords(const tmesh *m, uint32_t a, uint32_t b) {
  int k;
  for (k = 0; k < 9; k++)
    if (!same_f(m->p[3 * m->ix[3 * a + k / 3] + k % 3], m->p[3 * m->ix[3 * b + k / 3] + k % 3])) return 0;
  return 1;
}

/* duplicates and coplanar overlaps: equal t goes to the lower id */
void test_modes_duplicates(void) {
  rng r = { 505 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *g = pk_new();
  int it, i, mi, wrong = 0, hits = 0;
  gen_dups(&m, &r, 40, 12);
  s = tm_scene(&m, NULL);
  if (!s) { free(p); free(g); tm_free(&m); return; }
  for (it = 0; it < scaled(40, 8); it++) {
    pk_fill(p, &r, ARPR_PACKET_MAX, it % 2 ? RK_TOWARD : RK_MIXED, &m, it % 4);
    check_modes(s, p, "duplicates", NULL);
    for (mi = 0; mi < 5; mi++) {
      *g = *p;
      arpr_intersect(s, g, all_modes[mi], NULL);
      for (i = 0; i < p->count; i++) {
        uint32_t h = g->tri[i], j;
        if (h == ARPR_NO_HIT) continue;
        hits++;
        for (j = 0; j < h; j++)
          if (same_coords(&m, j, h)) {
            if (wrong++ < 5) printf("  hit %u although identical triangle %u is lower\n", h, j);
            break;
          }
      }
    }
  }
  CHECKF(hits > 1000, "only %d hits", hits);
  CHECKF(wrong == 0, "%d hits did not go to the lowest of identical triangles", wrong);
  arpr_scene_destroy(s);
  free(p); free(g);
  tm_free(&m);
}

/* every packet size 1..ARPR_PACKET_MAX in every mode */
void test_modes_packet_sizes(void) {
  rng r = { 606 };
  tmesh m = { 0 };
  float lo[3] = { -2, -2, -2 }, hi[3] = { 2, 2, 2 };
  arpr_scene *s;
  arpr_packet *p = pk_new();
  int n, bad = 0;
  char buf[64];
  gen_soup(&m, &r, 300, -4, 4, 0.8f);
  gen_box(&m, lo, hi, 2);
  s = tm_scene(&m, NULL);
  if (!s) { free(p); tm_free(&m); return; }
  for (n = 1; n <= ARPR_PACKET_MAX; n++) {
    pk_fill(p, &r, n, n % 5 == 0 ? RK_PINHOLE : RK_MIXED, &m, n % 4);
    snprintf(buf, sizeof buf, "packet size %d", n);
    bad += check_modes(s, p, buf, NULL);
  }
  CHECKF(bad == 0, "%d mismatches over packet sizes", bad);
  arpr_scene_destroy(s);
  free(p);
  tm_free(&m);
}

/* the trace options change speed, never answers */
void test_modes_trace_options(void) {
  rng r = { 707 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new();
  int v, it;
  char buf[96];
  gen_soup(&m, &r, 1500, -10, 10, 0.7f);
  gen_sphere(&m, 0, 0, 0, 4, 30, 15);
  s = tm_scene(&m, NULL);
  if (!s) { free(p); tm_free(&m); return; }
  for (v = 0; v < 16; v++) {
    arpr_trace_options o = arpr_trace_options_default();
    switch (v) {
    case 1: o.reorder_threshold = 0; break;
    case 2: o.reorder_threshold = 1; break;
    case 3: o.reorder_threshold = 0.25f; break;
    case 4: o.usefulness_k = 0; break;
    case 5: o.usefulness_k = 1000; break;
    case 6: o.all_hit = 0; break;
    case 7: o.all_miss = 0; break;
    case 8: o.all_hit = o.all_miss = 0; break;
    case 9: o.recompute = ARPR_RECOMPUTE_LOOSE; break;
    case 10: o.recompute = ARPR_RECOMPUTE_NONE; break;
    case 11: o.switch_to_simd = 0; break;
    case 12: o.switch_to_simd = 0; o.reorder_threshold = 1; o.usefulness_k = 0; break;
    case 13: o.reorder_threshold = 0.9f; o.recompute = ARPR_RECOMPUTE_NONE; o.usefulness_k = 0.5f; break;
    case 14: o.switch_to_simd = 1; break; /* the paper's one SIMD group */
    case 15: o.switch_to_simd = ARPR_PACKET_MAX; break; /* SIMD from the root */
    }
    for (it = 0; it < scaled(10, 5); it++) {
      pk_fill(p, &r, it % 3 ? ARPR_PACKET_MAX : 1 + rng_int(&r, 256), it % 2 ? RK_PINHOLE : RK_MIXED, &m, it % 4);
      snprintf(buf, sizeof buf, "trace options variant %d", v);
      check_modes(s, p, buf, &o);
    }
  }
  arpr_scene_destroy(s);
  free(p);
  tm_free(&m);
}

/* Moller-Trumbore and the plain box test: still every mode == reference */
/* Moller-Trumbore with the robust box test keeps the promise: every mode
   equals the reference bit for bit. */
void test_modes_moller_plain(void) {
  rng r = { 808 };
  int v;
  static const char *names[2] = { "watertight+robust", "moller+robust" };
  for (v = 0; v < 2; v++) {
    tmesh m = { 0 };
    arpr_scene_options o;
    memset(&o, 0, sizeof o);
    o.triangle_test = v ? ARPR_TRIANGLE_MOLLER : ARPR_TRIANGLE_WATERTIGHT;
    o.box_test = ARPR_BOX_ROBUST;
    gen_soup(&m, &r, 800, -5, 5, 0.7f);
    gen_grid(&m, 6, 6, 0.25f, &r);
    gen_dups(&m, &r, 10, 4);
    CHECKF(sweep(&m, &o, &r, scaled(28, 14), names[v]) == 0, "%s", names[v]);
    tm_free(&m);
  }
}

/* The plain box test is documented as not conservative: it may lose hits on
   box faces, edges and vertices, so modes may differ from the reference.
   What it must do: never crash, and lose only a small share of hits. */
void test_modes_plain_box(void) {
  rng r = { 809 };
  int v, i, m_, k;
  long rays = 0, lost = 0;
  for (v = 0; v < 2; v++) {
    tmesh m = { 0 };
    arpr_scene_options o;
    arpr_scene *s;
    arpr_packet *p = pk_new(), *ref = pk_new(), *q = pk_new();
    memset(&o, 0, sizeof o);
    o.triangle_test = v ? ARPR_TRIANGLE_MOLLER : ARPR_TRIANGLE_WATERTIGHT;
    o.box_test = ARPR_BOX_PLAIN;
    gen_soup(&m, &r, 800, -5, 5, 0.7f);
    gen_grid(&m, 6, 6, 0.25f, &r);
    s = tm_scene(&m, &o);
    if (!s) { free(p); free(ref); free(q); tm_free(&m); return; }
    for (i = 0; i < scaled(24, 8); i++) {
      pk_fill(p, &r, ARPR_PACKET_MAX, i % RK_COUNT, &m, 0);
      *ref = *p;
      CHECK(arpr_intersect_reference(s, ref) == ARPR_OK);
      for (m_ = 0; m_ < ARPR_MODE_COUNT; m_++) {
        *q = *p;
        CHECK(arpr_intersect(s, q, (arpr_mode)m_, NULL) == ARPR_OK);
        for (k = 0; k < q->count; k++) {
          rays++;
          lost += q->tri[k] != ref->tri[k];
        }
      }
    }
    arpr_scene_destroy(s);
    free(p); free(ref); free(q);
    tm_free(&m);
  }
  CHECKF(rays > 0 && (double)lost / (double)rays < 1e-3, "plain box test: %ld of %ld rays differ", lost, rays);
}

/* rays lying in the planes of axis-aligned faces and BVH bounds, with
   +0/-0 direction components (the slab test's 0*inf case) */
void test_modes_axis_planes(void) {
  rng r = { 909 };
  tmesh m = { 0 };
  float lo[3] = { 0, 0, 0 }, hi[3] = { 4, 4, 4 }, lo2[3] = { 5, 1, 1 }, hi2[3] = { 6, 3, 2 };
  arpr_scene *s;
  arpr_packet *p = pk_new();
  int it, i, k;
  gen_box(&m, lo, hi, 4);
  gen_box(&m, lo2, hi2, 1);
  s = tm_scene(&m, NULL);
  if (!s) { free(p); tm_free(&m); return; }
  for (it = 0; it < scaled(30, 8); it++) {
    p->count = ARPR_PACKET_MAX;
    for (i = 0; i < p->count; i++) {
      float o[3], d[3];
      int ax = rng_int(&r, 3);
      for (k = 0; k < 3; k++) {
        o[k] = (float)rng_int(&r, 15) * 0.5f - 0.5f; /* on grid planes, or between */
        d[k] = rng_int(&r, 2) ? 0.0f : -0.0f;
      }
      o[ax] = rng_int(&r, 2) ? -3.0f : 9.0f;
      d[ax] = o[ax] < 0 ? 1.0f : -1.0f;
      if (i % 4 == 3) d[(ax + 1) % 3] = rng_range(&r, -0.3f, 0.3f);
      pk_ray(p, i, o, d, 0, i % 2 ? INFINITY : rng_range(&r, 1, 12));
    }
    check_modes(s, p, "axis planes", NULL);
  }
  arpr_scene_destroy(s);
  free(p);
  tm_free(&m);
}
