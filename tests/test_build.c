/* tests/test_build.c - BVH builder invariants (arpr_scene_validate,
   arpr_scene_get_info) over option ranges and hard inputs. */
#include "util.h"

/* degenerate: expected degenerate_count or -1; bounds_exact: every vertex is used */
static void check_info(const arpr_scene *s, const tmesh *m, int bins, int leaf, int degenerate,
                       int bounds_exact, const char *what) {
  arpr_scene_info in;
  uint32_t want_leaf = (uint32_t)(leaf ? leaf : ARPR_LEAF_MAX), lg = 0;
  int k;
  memset(&in, 0xCD, sizeof in);
  CHECKF(arpr_scene_validate(s) == ARPR_OK, "%s: validate", what);
  CHECKF(arpr_scene_get_info(s, &in) == ARPR_OK, "%s: get_info", what);
  CHECKF(in.triangle_count == m->nt, "%s: triangle_count %u want %u", what, in.triangle_count, m->nt);
  if (degenerate >= 0)
    CHECKF(in.degenerate_count == (uint32_t)degenerate, "%s: degenerate_count %u want %d", what,
           in.degenerate_count, degenerate);
  if (in.degenerate_count == m->nt && in.triangle_count == m->nt) {
    /* nothing can be hit, but every triangle has its leaf (issue 12: a
       refit may make them real), with empty boxes: bounds 0 */
    CHECKF(in.leaf_count >= 1 && (uint64_t)in.leaf_count * in.max_leaf_size >= m->nt,
           "%s: only degenerate triangles: %u leaves of at most %u", what, in.leaf_count, in.max_leaf_size);
    for (k = 0; k < 3; k++)
      CHECKF(in.bounds_min[k] == 0 && in.bounds_max[k] == 0, "%s: only degenerate triangles: bounds axis %d [%g,%g]",
             what, k, in.bounds_min[k], in.bounds_max[k]);
    CHECKF(arpr_scene_validate(s) == ARPR_OK, "%s: validate", what);
    return;
  }
  CHECKF(in.leaf_count >= 1 && in.node_count == 2 * in.leaf_count - 1,
         "%s: binary BVH with %u nodes and %u leaves", what, in.node_count, in.leaf_count);
  CHECKF(in.leaf_count <= m->nt, "%s: %u leaves for %u triangles", what, in.leaf_count, m->nt);
  CHECKF(in.max_leaf_size >= 1 && in.max_leaf_size <= m->nt, "%s: max_leaf_size %u", what, in.max_leaf_size);
  CHECKF((uint64_t)in.leaf_count * in.max_leaf_size >= m->nt,
         "%s: %u leaves of at most %u cannot hold the %u triangles (degenerate ones too)", what, in.leaf_count,
         in.max_leaf_size, m->nt);
  CHECKF(in.max_depth <= ARPR_STACK_MAX, "%s: max_depth %u > ARPR_STACK_MAX", what, in.max_depth);
  CHECKF(in.max_leaf_size <= want_leaf || in.max_depth >= ARPR_STACK_MAX - 1,
         "%s: leaf of %u > leaf_max %u though max_depth is only %u", what, in.max_leaf_size, want_leaf,
         in.max_depth);
  while ((1u << lg) < in.leaf_count) lg++;
  CHECKF(in.max_depth >= lg, "%s: %u leaves cannot fit in depth %u", what, in.leaf_count, in.max_depth);
  CHECKF(in.bins == (bins ? bins : ARPR_BVH_BINS), "%s: bins %d requested %d", what, in.bins, bins);
  CHECKF(in.leaf_max == (int)want_leaf, "%s: leaf_max %d requested %d", what, in.leaf_max, leaf);
  CHECKF(isfinite(in.sah_cost) && in.sah_cost > 0, "%s: sah_cost %g", what, in.sah_cost);
  CHECKF(in.bytes > 0 && fabs(in.bytes_per_triangle - (double)in.bytes / m->nt) <= 1e-6 * in.bytes_per_triangle,
         "%s: bytes %lu per triangle %g", what, (unsigned long)in.bytes, in.bytes_per_triangle);
  CHECKF(in.build_seconds >= 0 && in.build_seconds < 1e4, "%s: build_seconds %g", what, in.build_seconds);
  if (bounds_exact) {
    float lo[3], hi[3];
    tm_bounds(m, lo, hi);
    for (k = 0; k < 3; k++)
      CHECKF(in.bounds_min[k] == lo[k] && in.bounds_max[k] == hi[k], "%s: bounds axis %d [%g,%g] want [%g,%g]",
             what, k, in.bounds_min[k], in.bounds_max[k], lo[k], hi[k]);
  }
}

static arpr_scene *build(const tmesh *m, int bins, int leaf) {
  arpr_scene_options o;
  memset(&o, 0, sizeof o);
  o.bins = bins;
  o.leaf_max = leaf;
  return tm_scene(m, &o);
}

static void build_and_trace(const tmesh *m, int bins, int leaf, int degenerate, int exact, rng *r,
                            int npk, const char *what) {
  arpr_scene *s = build(m, bins, leaf);
  arpr_packet *p = pk_new();
  char buf[128];
  int i;
  snprintf(buf, sizeof buf, "%s bins %d leaf_max %d", what, bins, leaf);
  if (s) {
    check_info(s, m, bins, leaf, degenerate, exact, buf);
    for (i = 0; i < npk; i++) {
      pk_fill(p, r, i ? 64 : ARPR_PACKET_MAX, i % 2 ? RK_MIXED : RK_PINHOLE, m, 0);
      check_modes(s, p, buf, NULL);
    }
  }
  arpr_scene_destroy(s);
  free(p);
}

void test_build_options(void) {
  rng r = { 2001 };
  tmesh m = { 0 };
  int b, l;
  static const int bs[] = { 4, 5, 9, 16, 33, 64 }, ls[] = { 1, 2, 3, 8, 17, 64 };
  gen_soup(&m, &r, 500, -10, 10, 0.8f);
  gen_sphere(&m, 3, 3, 3, 3, 12, 6);
  gen_dups(&m, &r, 8, 6);
  for (b = 4; b <= 64; b++) build_and_trace(&m, b, 0, 0, 1, &r, 1, "soup");
  for (l = 1; l <= 64; l++) build_and_trace(&m, 0, l, 0, 1, &r, 1, "soup");
  for (b = 0; b < 6; b++)
    for (l = 0; l < 6; l++) build_and_trace(&m, bs[b], ls[l], 0, 1, &r, 2, "soup");
  tm_free(&m);
}

void test_build_one_triangle(void) {
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new();
  rng r = { 2002 };
  int mi, l;
  tm_vert(&m, 0, 0, 0); tm_vert(&m, 1, 0, 0); tm_vert(&m, 0, 1, 0);
  tm_tri(&m, 0, 1, 2);
  for (l = 1; l <= 64; l *= 4) {
    arpr_scene_info in;
    s = build(&m, 0, l);
    if (!s) break;
    check_info(s, &m, 0, l, 0, 1, "one triangle");
    arpr_scene_get_info(s, &in);
    CHECK(in.node_count == 1 && in.leaf_count == 1 && in.max_leaf_size == 1);
    for (mi = 0; mi < 5; mi++) {
      float o[3] = { 0.25f, 0.125f, -1 }, d[3] = { 0, 0, 1 }, o2[3] = { 0.75f, 0.75f, -1 };
      pk_ray(p, 0, o, d, 0, INFINITY);
      pk_ray(p, 1, o2, d, 0, INFINITY);
      p->count = 2;
      CHECK(arpr_intersect(s, p, all_modes[mi], NULL) == ARPR_OK);
      CHECKF(p->tri[0] == 0 && p->tmax[0] == 1 && fabsf(p->u[0] - 0.25f) < 1e-6f && fabsf(p->v[0] - 0.125f) < 1e-6f,
             "%s: tri %u t %g u %g v %g", arpr_mode_name(all_modes[mi]), p->tri[0], p->tmax[0], p->u[0], p->v[0]);
      CHECKF(p->tri[1] == ARPR_NO_HIT && p->tmax[1] == INFINITY, "%s: outside ray hit %u",
             arpr_mode_name(all_modes[mi]), p->tri[1]);
    }
    pk_fill(p, &r, 256, RK_MIXED, &m, 3);
    check_modes(s, p, "one triangle", NULL);
    arpr_scene_destroy(s);
  }
  free(p);
  tm_free(&m);
}

void test_build_equal_centroids(void) {
  rng r = { 2003 };
  tmesh m = { 0 };
  int i, k, v;
  for (i = 0; i < 2000; i++) { /* c + a, c + b, c - a - b with integers: centroid exactly c */
    int a[3], b[3];
    uint32_t q[3];
    for (k = 0; k < 3; k++) { a[k] = rng_int(&r, 41) - 20; b[k] = rng_int(&r, 41) - 20; }
    q[0] = tm_vert(&m, 7.0f + a[0], -3.0f + a[1], 2.0f + a[2]);
    q[1] = tm_vert(&m, 7.0f + b[0], -3.0f + b[1], 2.0f + b[2]);
    q[2] = tm_vert(&m, 7.0f - a[0] - b[0], -3.0f - a[1] - b[1], 2.0f - a[2] - b[2]);
    tm_tri(&m, q[0], q[1], q[2]);
  }
  for (v = 0; v < 4; v++) {
    static const int bins[] = { 4, 16, 64, 7 }, leaf[] = { 1, 4, 64, 2 };
    build_and_trace(&m, bins[v], leaf[v], -1, 1, &r, scaled(4, 2), "equal centroids");
  }
  tm_free(&m);
}

void test_build_identical_triangles(void) {
  rng r = { 2004 };
  int shared, v;
  for (shared = 0; shared < 2; shared++) {
    tmesh m = { 0 };
    arpr_packet *p = pk_new();
    int i, mi;
    if (shared) tm_vert(&m, -1, -1, 3), tm_vert(&m, 2, -1, 3.5f), tm_vert(&m, -1, 2, 2.5f);
    for (i = 0; i < 10000; i++) {
      if (shared) tm_tri(&m, 0, 1, 2);
      else tm_tri(&m, tm_vert(&m, -1, -1, 3), tm_vert(&m, 2, -1, 3.5f), tm_vert(&m, -1, 2, 2.5f));
    }
    for (v = 0; v < 3; v++) {
      static const int bins[] = { 16, 4, 64 }, leaf[] = { 4, 1, 64 };
      arpr_scene *s = build(&m, bins[v], leaf[v]);
      int hits = 0, it;
      if (!s) continue;
      check_info(s, &m, bins[v], leaf[v], 0, 1, shared ? "10000 copies, shared vertices" : "10000 copies");
      for (it = 0; it < 2; it++) {
        pk_fill(p, &r, ARPR_PACKET_MAX, it ? RK_TOWARD : RK_PINHOLE, &m, 0);
        for (mi = 0; mi < 6; mi++) {
          arpr_packet *g = pk_new();
          *g = *p;
          if (mi == 5) arpr_intersect_reference(s, g);
          else arpr_intersect(s, g, all_modes[mi], NULL);
          for (i = 0; i < g->count; i++) {
            if (g->tri[i] != ARPR_NO_HIT) hits++;
            CHECKF(g->tri[i] == 0 || g->tri[i] == ARPR_NO_HIT, "%s: hit copy %u, not 0",
                   mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), g->tri[i]);
          }
          free(g);
        }
        check_modes(s, p, "10000 copies", NULL);
      }
      CHECKF(hits > 100, "only %d hits", hits);
      arpr_scene_destroy(s);
    }
    free(p);
    tm_free(&m);
  }
}

/* 4 kinds of zero-area triangles among normal ones; rays aimed at them */
void test_build_degenerate(void) {
  rng r = { 2005 };
  tmesh m = { 0 };
  uint32_t first_deg, first_vert, i;
  int it, j, k, mi, hits = 0;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *g = pk_new();
  gen_soup(&m, &r, 200, -5, 5, 0.5f);
  first_deg = m.nt;
  first_vert = m.nv;
  for (i = 0; i < 200; i++) {
    float a[3], b[3];
    for (k = 0; k < 3; k++) { a[k] = (float)rng_int(&r, 11) - 5; b[k] = (float)rng_int(&r, 11) - 5; }
    if (b[0] == a[0]) b[0] += 1;
    switch (i % 4) {
    case 0: tm_tri(&m, tm_vert(&m, a[0], a[1], a[2]), tm_vert(&m, a[0], a[1], a[2]), tm_vert(&m, a[0], a[1], a[2])); break;
    case 1: tm_tri(&m, tm_vert(&m, a[0], a[1], a[2]), tm_vert(&m, a[0], a[1], a[2]), tm_vert(&m, b[0], b[1], b[2])); break;
    case 2: { uint32_t q = tm_vert(&m, a[0], a[1], a[2]); tm_tri(&m, q, tm_vert(&m, b[0], b[1], b[2]), q); break; }
    default: /* collinear: a, midpoint, b (exact: integers and halves) */
      tm_tri(&m, tm_vert(&m, a[0], a[1], a[2]), tm_vert(&m, (a[0] + b[0]) * 0.5f, (a[1] + b[1]) * 0.5f, (a[2] + b[2]) * 0.5f),
             tm_vert(&m, b[0], b[1], b[2]));
    }
  }
  s = tm_scene(&m, NULL);
  if (!s) { free(p); free(g); tm_free(&m); return; }
  check_info(s, &m, 0, 0, 200, 1, "degenerate");
  for (i = first_deg; i < m.nt; i += 37) {
    float n[3] = { 1, 1, 1 };
    CHECK(arpr_scene_get_normal(s, i, n) == ARPR_OK);
    CHECKF(n[0] == 0 && n[1] == 0 && n[2] == 0, "normal of degenerate %u is (%g,%g,%g)", i, n[0], n[1], n[2]);
  }
  for (it = 0; it < scaled(24, 8); it++) {
    p->count = ARPR_PACKET_MAX;
    for (j = 0; j < p->count; j++) {
      uint32_t t = first_deg + (uint32_t)rng_int(&r, 200);
      const float *a = m.p + 3 * m.ix[3 * t], *b = m.p + 3 * m.ix[3 * t + 2];
      float o[3], d[3], q[3], w = (float)rng_int(&r, 3) * 0.5f;
      for (k = 0; k < 3; k++) q[k] = a[k] + (b[k] - a[k]) * w;
      if (j % 5 == 4) { /* along the degenerate's own line */
        for (k = 0; k < 3; k++) { d[k] = b[k] - a[k]; o[k] = a[k] - d[k]; }
        if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[0] = 1;
      } else {
        for (k = 0; k < 3; k++) o[k] = q[k] + rng_range(&r, -6, 6);
        for (k = 0; k < 3; k++) d[k] = q[k] - o[k];
      }
      pk_ray(p, j, o, d, 0, INFINITY);
    }
    check_modes(s, p, "degenerate", NULL);
    for (mi = 0; mi < 6; mi++) {
      *g = *p;
      if (mi == 5) arpr_intersect_reference(s, g);
      else arpr_intersect(s, g, all_modes[mi], NULL);
      for (j = 0; j < g->count; j++) {
        if (g->tri[j] != ARPR_NO_HIT) hits++;
        CHECKF(g->tri[j] == ARPR_NO_HIT || g->tri[j] < first_deg, "%s hit degenerate triangle %u",
               mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), g->tri[j]);
      }
    }
  }
  CHECKF(hits > 0, "no hits at all");
  arpr_scene_destroy(s);
  /* a scene of degenerate triangles only: created, never hit */
  {
    tmesh d = { 0 };
    d.p = m.p + 3 * first_vert;
    d.nv = m.nv - first_vert;
    d.ix = (uint32_t *)malloc(sizeof(uint32_t) * 3 * 200);
    d.nt = 200;
    for (i = 0; i < 600; i++) d.ix[i] = m.ix[3 * first_deg + i] - first_vert;
    s = tm_scene(&d, NULL);
    if (s) {
      check_info(s, &d, 0, 0, 200, 0, "only degenerate");
      pk_fill(p, &r, ARPR_PACKET_MAX, RK_TOWARD, &d, 0);
      for (mi = 0; mi < 5; mi++) {
        *g = *p;
        CHECK(arpr_intersect(s, g, all_modes[mi], NULL) == ARPR_OK);
        for (j = 0; j < g->count; j++) CHECKF(g->tri[j] == ARPR_NO_HIT, "hit degenerate %u", g->tri[j]);
        *g = *p;
        CHECK(arpr_occluded(s, g, all_modes[mi], NULL) == ARPR_OK);
        for (j = 0; j < g->count; j++) CHECKF(g->occluded[j] == 0, "degenerate occludes ray %d", j);
      }
      arpr_scene_destroy(s);
    }
    free(d.ix);
  }
  free(p); free(g);
  tm_free(&m);
}

/* coordinates beyond the supported range: test_holes_coordinate_range */

void test_build_get_triangle_normal(void) {
  rng r = { 2007 };
  tmesh m = { 0 };
  arpr_scene *s;
  uint32_t i;
  int k;
  gen_soup(&m, &r, 500, -10, 10, 1);
  s = tm_scene(&m, NULL);
  if (!s) { tm_free(&m); return; }
  for (i = 0; i < m.nt; i++) {
    float v[3][3], n[3];
    double e1[3], e2[3], c[3], l;
    CHECK(arpr_scene_get_triangle(s, i, v[0], v[1], v[2]) == ARPR_OK);
    for (k = 0; k < 9; k++)
      CHECKF(same_f(v[k / 3][k % 3], m.p[3 * m.ix[3 * i + k / 3] + k % 3]), "triangle %u vertex %d", i, k / 3);
    CHECK(arpr_scene_get_normal(s, i, n) == ARPR_OK);
    for (k = 0; k < 3; k++) { e1[k] = (double)v[1][k] - v[0][k]; e2[k] = (double)v[2][k] - v[0][k]; }
    c[0] = e1[1] * e2[2] - e1[2] * e2[1]; c[1] = e1[2] * e2[0] - e1[0] * e2[2]; c[2] = e1[0] * e2[1] - e1[1] * e2[0];
    l = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    for (k = 0; k < 3; k++)
      CHECKF(fabs(n[k] - c[k] / l) < 1e-5, "normal of %u: (%g,%g,%g) want (%g,%g,%g)", i, n[0], n[1], n[2],
             c[0] / l, c[1] / l, c[2] / l);
  }
  {
    float a[3], b[3], c[3], n[3];
    CHECK(arpr_scene_get_triangle(s, m.nt, a, b, c) != ARPR_OK);
    CHECK(arpr_scene_get_triangle(s, 0xFFFFFFFFu, a, b, c) != ARPR_OK);
    CHECK(arpr_scene_get_normal(s, m.nt, n) != ARPR_OK);
    CHECK(arpr_scene_get_triangle(NULL, 0, a, b, c) == ARPR_ERR_NULL);
    CHECK(arpr_scene_get_normal(NULL, 0, n) == ARPR_ERR_NULL);
    CHECK(arpr_scene_get_info(NULL, NULL) == ARPR_ERR_NULL);
    CHECK(arpr_scene_get_info(s, NULL) == ARPR_ERR_NULL);
    CHECK(arpr_scene_validate(NULL) == ARPR_ERR_NULL);
  }
  arpr_scene_destroy(s);
  arpr_scene_destroy(NULL);
  tm_free(&m);
}

/* a million triangles (only with --big: the optimised configuration) */
void test_build_million(void) {
  rng r = { 2008 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p;
  int i;
  if (!t_big) SKIP("needs --big");
  gen_soup(&m, &r, 1000000, -100, 100, 0.4f);
  s = tm_scene(&m, NULL);
  if (!s) { tm_free(&m); return; }
  check_info(s, &m, 0, 0, -1, 1, "1M triangles");
  p = pk_new();
  for (i = 0; i < 4; i++) {
    pk_fill(p, &r, 48, i % 2 ? RK_MIXED : RK_PINHOLE, &m, i);
    check_modes(s, p, "1M triangles", NULL);
  }
  free(p);
  arpr_scene_destroy(s);
  tm_free(&m);
}
