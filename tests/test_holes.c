/* tests/test_holes.c - the accuracy and robustness holes found from outside
   (issue 8): secondary rays re-hitting big floors near the origin, t = -0,
   pictures that depend on the scene's units, the render driver shading
   untraced rays, the coordinate range, t underflow, the stack. Each test
   counts that its case happened (hits) before it checks the answer. */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <limits.h>
#include "util.h"

static void h_cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* unit geometric normal of triangle t of m, in double */
static void h_normal(const tmesh *m, uint32_t t, double n[3]) {
  const float *a = m->p + 3 * m->ix[3 * t], *b = m->p + 3 * m->ix[3 * t + 1], *c = m->p + 3 * m->ix[3 * t + 2];
  double e1[3], e2[3], l;
  int k;
  for (k = 0; k < 3; k++) { e1[k] = (double)b[k] - a[k]; e2[k] = (double)c[k] - a[k]; }
  h_cross(e1, e2, n);
  l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (k = 0; k < 3; k++) n[k] /= l;
}

/* the hit point as renderers compute it: from the barycentrics, in float */
static void h_point(const tmesh *m, uint32_t t, float u, float v, float p[3]) {
  const float *a = m->p + 3 * m->ix[3 * t], *b = m->p + 3 * m->ix[3 * t + 1], *c = m->p + 3 * m->ix[3 * t + 2];
  int k;
  for (k = 0; k < 3; k++) p[k] = (1.0f - u - v) * a[k] + u * b[k] + v * c[k];
}

/* A room like Conference's: a floor at y = -1.57 of two triangles 3300
   across (x, z in -1650..1650), four walls, a ceiling at 300 (a light
   under it) and a big ramp tilted over the back half that passes close to
   the origin (y about 2.4 there), all times sc, moved by sh. Triangles
   0-1 floor, 2-11 walls and ceiling, 12 ramp. */
static void h_room(tmesh *m, float sc, float sh) {
  static const float q[][3] = {
    { -1650, -1.57f, -1650 }, { 1650, -1.57f, -1650 }, { 1650, -1.57f, 1650 }, { -1650, -1.57f, 1650 },
    { -1650, 300, -1650 }, { 1650, 300, -1650 }, { 1650, 300, 1650 }, { -1650, 300, 1650 },
    { -1600, -0.5f, -1600 }, { 1600, 0.5f, -1600 }, { 0, 2.5f, 100 } };
  static const uint32_t f[][3] = { { 0, 2, 1 }, { 0, 3, 2 }, { 4, 5, 6 }, { 4, 6, 7 }, { 0, 1, 5 }, { 0, 5, 4 },
                                   { 1, 2, 6 }, { 1, 6, 5 }, { 2, 3, 7 }, { 2, 7, 6 }, { 3, 0, 4 }, { 3, 4, 7 },
                                   { 8, 10, 9 } };
  uint32_t i;
  for (i = 0; i < 11; i++) tm_vert(m, q[i][0] * sc + sh, q[i][1] * sc + sh, q[i][2] * sc + sh);
  for (i = 0; i < 13; i++) tm_tri(m, f[i][0], f[i][1], f[i][2]);
}

/* 1 when a ray leaving triangle `from` on the side of the normal hits
   triangle t of its own plane (the floor's two triangles share one) */
static int h_same_surface(uint32_t from, uint32_t t) {
  if (t == from) return 1;
  return from <= 1 && t <= 1;
}

enum { H_OFFSET_ORIGIN, H_HIT_ORIGIN };

/* Secondary rays from primary hits on the floor and the ramp: `method`
   makes their origins; diffuse, grazing and shadow rays. Counts re-hits of
   the surface left, hits at t <= 0, and the hits that were tested. */
static void h_secondary(const tmesh *m, const arpr_scene *s, float sc, float sh, int method, rng *r,
                        int *tested, int *rehits, int *nonpositive, int *primary_hits) {
  arpr_packet *p = pk_new(), *q = pk_new(), *ref = pk_new(), *occ = pk_new();
  float eye[3];
  int i, k, n = 0;
  uint32_t from[ARPR_PACKET_MAX];
  eye[0] = sh; eye[1] = 120 * sc + sh; eye[2] = 900 * sc + sh;
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    float tgt[3], d[3];
    /* half at the floor in front (z 200..1600), half at the ramp near the origin */
    if (i % 2) { tgt[0] = rng_range(r, -1500, 1500); tgt[1] = -1.57f; tgt[2] = rng_range(r, 200, 1600); }
    else { tgt[0] = rng_range(r, -40, 40); tgt[1] = 2.4f; tgt[2] = rng_range(r, -40, 40); }
    for (k = 0; k < 3; k++) d[k] = (tgt[k] * sc + sh) - eye[k];
    pk_ray(p, i, eye, d, 0, INFINITY);
  }
  CHECK(arpr_intersect(s, p, ARPR_MODE_ADAPTIVE, NULL) == ARPR_OK);
  q->count = 0;
  for (i = 0; i < p->count; i++) {
    double nd[3];
    float hp[3], o[3], d[3], nf[3], dot;
    uint32_t t = p->tri[i];
    if (t != 0 && t != 1 && t != 12) continue;
    (*primary_hits)++;
    h_normal(m, t, nd);
    dot = (float)(nd[0] * p->dx[i] + nd[1] * p->dy[i] + nd[2] * p->dz[i]);
    for (k = 0; k < 3; k++) nf[k] = (float)(dot > 0 ? -nd[k] : nd[k]);
    /* a direction on the normal's side: diffuse, grazing, or to the light */
    h_point(m, t, p->u[i], p->v[i], hp);
    if (i % 3 == 2) {
      float light[3];
      light[0] = rng_range(r, -1000, 1000) * sc + sh; light[1] = 299 * sc + sh; light[2] = rng_range(r, -1000, 1000) * sc + sh;
      for (k = 0; k < 3; k++) d[k] = light[k] - hp[k];
    } else {
      float g = i % 3 ? 1.0f : 1e-3f; /* grazing: 1e-3 of the normal */
      rng_dir(r, d);
      for (k = 0; k < 3; k++) d[k] -= (d[0] * nf[0] + d[1] * nf[1] + d[2] * nf[2]) * nf[k];
      for (k = 0; k < 3; k++) d[k] += g * nf[k];
    }
    if (method == H_OFFSET_ORIGIN) arpr_offset_origin(hp, nf, o);
    else CHECK(arpr_hit_origin(s, t, p->u[i], p->v[i], d, o) == ARPR_OK);
    if (i % 3 == 2)
      for (k = 0; k < 3; k++) d[k] = (d[k] + hp[k]) - o[k];
    pk_ray(q, q->count, o, d, 0, i % 3 == 2 ? 1.0f : INFINITY);
    from[q->count++] = t;
  }
  if (q->count) {
    check_modes(s, q, "secondary rays", NULL);
    trace_ref(s, q, ref, occ);
    for (i = 0; i < q->count; i++) {
      n++;
      if (ref->tri[i] != ARPR_NO_HIT && h_same_surface(from[i], ref->tri[i])) {
        if ((*rehits)++ < 3)
          printf("  scale %g shift %g: ray %d from tri %u re-hits tri %u at t %a\n", sc, sh, i, from[i],
                 ref->tri[i], ref->tmax[i]);
      }
      if (ref->tri[i] != ARPR_NO_HIT && !(ref->tmax[i] > 0)) (*nonpositive)++;
    }
  }
  *tested += n;
  free(p); free(q); free(ref); free(occ);
}

/* Issue 8.1: on main, rays from arpr_offset_origin re-hit a Conference-like
   floor at t = -0 or tiny t (the triangle test's error grows with the
   vertices' distance from the ray origin, not with the hit point's). */
void test_holes_big_floor_self_hits(void) {
  static const float scales[] = { 1e-4f, 1e-2f, 1, 1e2f, 1e5f };
  int si, shi, method;
  rng r = { 8001 };
  for (method = 0; method < 2; method++) {
    int tested = 0, rehits = 0, nonpos = 0, prim = 0, it;
    for (si = 0; si < 5; si++)
      for (shi = 0; shi < 2; shi++) {
        float sc = scales[si], sh = shi ? 100 * 3300 * sc : 0;
        tmesh m = { 0 };
        arpr_scene *s;
        h_room(&m, sc, sh);
        s = tm_scene(&m, NULL);
        if (!s) { tm_free(&m); continue; }
        for (it = 0; it < scaled(4, 2); it++)
          h_secondary(&m, s, sc, sh, method, &r, &tested, &rehits, &nonpos, &prim);
        arpr_scene_destroy(s);
        tm_free(&m);
      }
    printf("  %s: %d primary hits on floor and ramp, %d secondary rays, %d re-hits, %d hits at t <= 0\n",
           method == H_OFFSET_ORIGIN ? "arpr_offset_origin" : "arpr_hit_origin", prim, tested, rehits, nonpos);
    CHECKF(prim > 10 * 256 * scaled(4, 2) * 8 / 10, "only %d primary hits: the case did not happen", prim);
    CHECKF(tested == prim, "%d of %d secondary rays traced", tested, prim);
    CHECKF(rehits == 0, "%d secondary rays re-hit the surface they left", rehits);
    CHECKF(nonpos == 0, "%d hits at t <= 0", nonpos);
  }
}

/* Issue 8.1 and 8.5: a hit at t = -0, or behind the origin, is no hit, and
   every mode agrees when t underflows. Two big squares 1e-16 in front of
   and behind the origin, rays along z with directions of length 1 (the
   front one is found) and 1e30 (t underflows: no hit, in every mode). */
void test_holes_t_underflow(void) {
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *ref = pk_new(), *occ = pk_new();
  rng r = { 8002 };
  int i, front = 0, found = 0;
  float z;
  for (z = 1e-16f; z > -1; z = z > 0 ? -1e-16f : -2) { /* front (tris 0-1), then behind (2-3) */
    uint32_t a = tm_vert(&m, -1, -1, z), b = tm_vert(&m, 1, -1, z), c = tm_vert(&m, 1, 1, z), d = tm_vert(&m, -1, 1, z);
    tm_tri(&m, a, b, c); tm_tri(&m, a, c, d);
  }
  s = tm_scene(&m, NULL);
  if (!s) { tm_free(&m); free(p); free(ref); free(occ); return; }
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    float o[3], d[3];
    o[0] = rng_range(&r, -0.5f, 0.5f); o[1] = rng_range(&r, -0.5f, 0.5f); o[2] = 0;
    d[0] = d[1] = 0;
    d[2] = (i % 4 == 0 ? 1.0f : i % 4 == 1 ? -1.0f : i % 4 == 2 ? 1e30f : -1e30f);
    pk_ray(p, i, o, d, 0, INFINITY);
  }
  check_modes(s, p, "t underflow", NULL);
  trace_ref(s, p, ref, occ);
  for (i = 0; i < p->count; i++) {
    if (ref->tri[i] != ARPR_NO_HIT) {
      CHECKF(ref->tmax[i] > 0 && !signbit(ref->tmax[i]), "ray %d hit at t %a", i, ref->tmax[i]);
      found++;
    }
    if (i % 4 == 0) front += ref->tri[i] <= 1;           /* d = +z: the front square at 1e-16 */
    if (i % 4 == 1) CHECKF(ref->tri[i] == ARPR_NO_HIT || ref->tri[i] >= 2, "ray %d: -z hit the front square", i);
  }
  CHECKF(front == ARPR_PACKET_MAX / 4, "%d of %d unit rays found the square 1e-16 in front", front, ARPR_PACKET_MAX / 4);
  CHECK(found >= front);
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(ref); free(occ);
}

/* ---- issue 8.4: the coordinate range ---- */

/* Rays from near the centre of a closed sphere, unit directions scaled by
   dlen: every one must hit, at a t within the tessellation of the radius,
   in every mode. Returns the hits. */
static int h_sphere_hits(float cx, float rad, float dlen, rng *r, const char *what) {
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *ref = pk_new(), *occ = pk_new();
  int i, k, hits = 0, bad_t = 0;
  gen_sphere(&m, cx, cx, cx, rad, 24, 12);
  s = tm_scene(&m, NULL);
  if (!s) { tm_free(&m); free(p); free(ref); free(occ); return 0; }
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    float o[3], d[3], l;
    rng_dir(r, d);
    l = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (k = 0; k < 3; k++) { d[k] = d[k] / l * dlen; o[k] = cx + rad * rng_range(r, -0.01f, 0.01f); }
    pk_ray(p, i, o, d, 0, INFINITY);
  }
  check_modes(s, p, what, NULL);
  trace_ref(s, p, ref, occ);
  for (i = 0; i < p->count; i++) {
    double t = (double)ref->tmax[i] * dlen / rad; /* in radii */
    if (ref->tri[i] == ARPR_NO_HIT) continue;
    hits++;
    if (!(t > 0.95 && t < 1.02)) bad_t++;
  }
  CHECKF(hits == p->count, "%s: %d of %d rays from inside the closed sphere hit", what, hits, p->count);
  CHECKF(bad_t == 0, "%s: %d hits not at the sphere's radius", what, bad_t);
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(ref); free(occ);
  return hits;
}

void test_holes_coordinate_range(void) {
  rng r = { 8003 };
  float pos[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  uint32_t idx[3] = { 0, 1, 2 };
  arpr_scene *s = NULL;
  int hits = 0, k;
  static const float dl[] = { 1, 1e-20f, 1e20f };
  /* the ends of the range: coordinates up to 2^40, scenes 2^-38 across */
  for (k = 0; k < 3; k++) {
    hits += h_sphere_hits(0, 0x1p39f, dl[k], &r, "radius 2^39 at 0");
    hits += h_sphere_hits(0x1p39f, 0x1p38f * 0.99f, dl[k], &r, "radius 2^38 at 2^39");
    hits += h_sphere_hits(0, 0x1p-39f, dl[k], &r, "radius 2^-39 at 0");
    hits += h_sphere_hits(1e-30f, 0x1p-39f, dl[k], &r, "radius 2^-39 at 1e-30");
  }
  CHECK(hits == 12 * ARPR_PACKET_MAX);
  /* outside it: a status, no scene */
  pos[3] = 0x1p40f;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  arpr_scene_destroy(s);
  pos[3] = nextafterf(0x1p40f, INFINITY);
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_ERR_RANGE && s == NULL);
  pos[3] = -3e37f;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_ERR_RANGE && s == NULL);
  for (k = 0; k < 9; k++) pos[k] = k == 3 || k == 7 ? 1e-30f : 0;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_ERR_RANGE && s == NULL);
  for (k = 0; k < 9; k++) pos[k] = k == 3 || k == 7 ? 0x1p-40f : 0;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  arpr_scene_destroy(s);
  /* the largest extent counts: a sliver 1 across in x, flat in y, 1e-30 in z is in range */
  for (k = 0; k < 9; k++) pos[k] = 0;
  pos[3] = 1; pos[8] = 1e-30f;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  arpr_scene_destroy(s);
  /* every coordinate whose normal component is not zero moves, towards n */
  {
    float p3[3] = { 1000, 1, -1 }, n3[3] = { 1e-9f, 1, -1e-9f }, q3[3];
    arpr_offset_origin(p3, n3, q3);
    CHECK(q3[0] > p3[0] && q3[1] > p3[1] && q3[2] < p3[2]);
  }
  /* all triangles degenerate: nothing to hit, accepted as before */
  for (k = 0; k < 9; k++) pos[k] = 1e-30f;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  arpr_scene_destroy(s);
  CHECK(strstr(arpr_status_string(ARPR_ERR_RANGE), "range") != NULL);
}

/* ---- issue 8.3: the render driver ---- */
typedef struct h_rctx { int shaded, cameras; size_t biggest; } h_rctx;
static void h_camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  h_rctx *c = (h_rctx *)user;
  (void)sample; (void)seed;
  c->cameras++;
  o[0] = 0.1f + 0.1f * (float)x; o[1] = 0.1f + 0.1f * (float)y; o[2] = -1;
  d[0] = 0; d[1] = 0; d[2] = 1;
}
static void h_shade(void *user, const arpr_shade_batch *b) {
  h_rctx *c = (h_rctx *)user;
  int i;
  c->shaded += b->count;
  for (i = 0; i < b->count; i++) {
    CHECKF(b->hits->tri[i] == 0 || b->hits->tri[i] == ARPR_NO_HIT, "shaded tri %u", b->hits->tri[i]);
    b->rgb[3 * i] = b->rgb[3 * i + 1] = b->rgb[3 * i + 2] = b->hits->tri[i] == 0 ? 1.0f : 0.0f;
  }
}
static size_t h_biggest;
static void *h_alloc(size_t n, void *u) { (void)u; if (n > h_biggest) h_biggest = n; return malloc(n); }
static void h_free(void *p, void *u) { (void)u; free(p); }

void test_holes_render_checks(void) {
  static const float pos[9] = { 0, 0, 0, 10, 0, 0, 0, 10, 0 };
  static const uint32_t idx[3] = { 0, 1, 2 };
  arpr_scene_options so;
  arpr_scene *s;
  arpr_render_desc d;
  arpr_trace_options o = arpr_trace_options_default();
  h_rctx c;
  float *img = (float *)malloc(sizeof(float) * 3 * 64 * 64);
  arpr_stats st1, st2;
  int f;
  memset(&so, 0, sizeof so);
  so.allocator.alloc = h_alloc; so.allocator.free = h_free;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, &so) == ARPR_OK);
  memset(&d, 0, sizeof d);
  d.scene = s; d.width = 64; d.height = 64; d.samples = 1; d.camera = h_camera; d.shade = h_shade;
  d.user = &c; d.image = img; d.threads = 2;
  /* every bad option is a status, and nothing is traced or shaded */
  for (f = 0; f < 8; f++) {
    arpr_trace_options b = o;
    if (f == 0) b.reorder_threshold = 2;
    if (f == 1) b.reorder_threshold = NAN;
    if (f == 2) b.usefulness_k = -1;
    if (f == 3) b.recompute = (arpr_recompute)7;
    if (f == 4) b.switch_to_simd = -1;
    if (f == 5) b.switch_to_simd = ARPR_PACKET_MAX + 1;
    if (f == 6) b.all_hit = 2;
    if (f == 7) b.all_miss = -1;
    memset(&c, 0, sizeof c);
    d.options = &b;
    CHECKF(arpr_render(&d) == ARPR_ERR_BAD_OPTION, "bad option %d accepted", f);
    CHECKF(c.shaded == 0 && c.cameras == 0, "bad option %d: %d shaded, %d camera calls", f, c.shaded, c.cameras);
  }
  d.options = &o;
  /* huge images are an error, not an overflow */
  memset(&c, 0, sizeof c);
  d.width = INT_MAX; d.height = INT_MAX;
  CHECK(arpr_render(&d) == ARPR_ERR_TOO_LARGE && c.shaded == 0);
  d.width = 1 << 16; d.height = 1 << 16;
  CHECK(arpr_render(&d) == ARPR_ERR_TOO_LARGE && c.shaded == 0);
  /* a 4096 tile on a 64x64 image: the buffers fit the image */
  d.width = 64; d.height = 64; d.tile_size = 4096;
  h_biggest = 0;
  memset(&c, 0, sizeof c);
  CHECK(arpr_render(&d) == ARPR_OK);
  CHECKF(c.shaded == 64 * 64, "%d rays shaded", c.shaded);
  CHECKF(h_biggest > 0 && h_biggest < 1024 * 1024, "biggest allocation %zu bytes", h_biggest);
  CHECK(img[3 * (1 * 64 + 1)] == 1.0f);          /* pixel (1,1) at (0.2, 0.2): on the triangle */
  CHECK(img[3 * (63 * 64 + 63)] == 0.0f);        /* (6.4, 6.4): beyond x + y = 10 */
  /* stats: the render adds its counters (twice the render, twice the sum) */
  d.tile_size = 0;
  arpr_stats_reset(&st1);
  d.stats = &st1;
  CHECK(arpr_render(&d) == ARPR_OK);
  st2 = st1;
  CHECK(arpr_render(&d) == ARPR_OK);
  if (arpr_stats_enabled()) {
    CHECKF(st1.rays == 2 * 64 * 64 && st2.rays == 64 * 64, "rays %llu then %llu",
           (unsigned long long)st2.rays, (unsigned long long)st1.rays);
  } else {
    CHECK(st1.rays == 0);
  }
  arpr_scene_destroy(s);
  free(img);
}

/* ---- issue 8.6: traversal in a 64 KB stack ---- */
#if defined(__SANITIZE_ADDRESS__)
#define H_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define H_ASAN 1
#endif
#endif
#ifndef H_ASAN
#define H_ASAN 0
#endif

typedef struct h_stack_job { const arpr_scene *s; const arpr_packet *in; int bad, traced; } h_stack_job;
static void *h_stack_run(void *arg) {
  h_stack_job *j = (h_stack_job *)arg;
  static arpr_packet g; /* not on the small stack */
  int mi;
  for (mi = 0; mi < 5; mi++) {
    g = *j->in;
    if (arpr_intersect(j->s, &g, all_modes[mi], NULL) != ARPR_OK) j->bad++;
    g = *j->in;
    if (arpr_occluded(j->s, &g, all_modes[mi], NULL) != ARPR_OK) j->bad++;
    j->traced++;
  }
  return NULL;
}

/* Runs every mode in a thread whose 64 KB stack is painted first, and
   reports the deepest byte touched (the figures in README and section 3 of
   arpr.h come from this line, per back end and optimisation level). */
#define H_STACK (64 * 1024)
void test_holes_stack_64k(void) {
  tmesh m = { 0 };
  rng r = { 8006 };
  arpr_scene *s;
  arpr_packet *p = pk_new();
  pthread_attr_t at;
  pthread_t th;
  h_stack_job j;
  unsigned char *stack;
  size_t used = 0, i;
  if (H_ASAN) { free(p); SKIP("the sanitizer's frames are larger"); }
  gen_soup(&m, &r, 3000, -1, 1, 0.2f);
  gen_sphere(&m, 0, 0, 0, 0.5f, 40, 20);
  s = tm_scene(&m, NULL);
  stack = (unsigned char *)malloc(H_STACK);
  if (!s || !stack) { tm_free(&m); free(p); free(stack); arpr_scene_destroy(s); return; }
  memset(stack, 0xA5, H_STACK);
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_INCOHERENT, &m, 0);
  memset(&j, 0, sizeof j);
  j.s = s; j.in = p;
  CHECK(pthread_attr_init(&at) == 0);
  CHECK(pthread_attr_setstack(&at, stack, H_STACK) == 0);
  CHECK(pthread_create(&th, &at, h_stack_run, &j) == 0);
  CHECK(pthread_join(th, NULL) == 0);
  CHECK(j.traced == 5 && j.bad == 0);
  for (i = 0; i < H_STACK && stack[i] == 0xA5; i++) {}
  used = H_STACK - i;
  printf("  stack used by all modes (intersect and occluded), %d lanes: %zu bytes of %d\n",
         arpr_simd_width(), used, H_STACK);
  CHECKF(used < H_STACK - 4096, "%zu bytes of stack: too close to 64 KB", used);
  pthread_attr_destroy(&at);
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p);
  free(stack);
}

/* ---- issue 8.2: pictures do not depend on the scene's units ---- */
/* Ambient occlusion of the room (one AO ray per sample, reach 400 units)
   at scales 1e-4, 1, 1e4 and moved 100 room sizes away, against the
   difference between two seeds at scale 1: the mean must agree within
   four times that noise. */
typedef struct h_ao { const tmesh *m; float sc, sh; int method; } h_ao;
static void h_ao_camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  const h_ao *a = (const h_ao *)user;
  float jx = (float)(seed & 0xFFFF) / 65536.0f, jy = (float)(seed >> 16) / 65536.0f;
  (void)sample;
  o[0] = a->sh; o[1] = 100 * a->sc + a->sh; o[2] = 1500 * a->sc + a->sh;
  d[0] = ((float)x + jx) / 48.0f - 0.5f; d[1] = -0.45f - 0.5f * ((float)y + jy) / 48.0f; d[2] = -1;
}
static void h_ao_shade(void *user, const arpr_shade_batch *b) {
  const h_ao *a = (const h_ao *)user;
  arpr_packet *q = (arpr_packet *)malloc(sizeof *q);
  int i, k;
  q->count = b->count;
  for (i = 0; i < b->count; i++) {
    uint32_t t = b->hits->tri[i], h = b->seed[i] * 0x9E3779B9u;
    float hp[3], o[3], d[3], nf[3], c1 = (float)(h & 0xFFFF) / 65536.0f, c2 = (float)(h >> 16) / 65536.0f;
    double nd[3], t1[3], t2[3], up[3] = { 0.577, 0.577, 0.577 }, l, dot, sr = sqrt((double)c1);
    if (t == ARPR_NO_HIT) { pk_ray(q, i, b->hits->ox + i, b->hits->ox + i, 1, 0); continue; } /* tmin > tmax: inert */
    h_normal(a->m, t, nd);
    dot = nd[0] * b->hits->dx[i] + nd[1] * b->hits->dy[i] + nd[2] * b->hits->dz[i];
    for (k = 0; k < 3; k++) nd[k] = dot > 0 ? -nd[k] : nd[k];
    h_cross(nd, up, t1);
    l = sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
    for (k = 0; k < 3; k++) t1[k] /= l;
    h_cross(nd, t1, t2);
    for (k = 0; k < 3; k++) {
      d[k] = (float)(sr * cos(6.283185307 * c2) * t1[k] + sr * sin(6.283185307 * c2) * t2[k] + sqrt(1 - c1) * nd[k]);
      nf[k] = (float)nd[k];
    }
    h_point(a->m, t, b->hits->u[i], b->hits->v[i], hp);
    if (a->method == H_OFFSET_ORIGIN) arpr_offset_origin(hp, nf, o);
    else arpr_hit_origin(b->scene, t, b->hits->u[i], b->hits->v[i], d, o);
    pk_ray(q, i, o, d, 0, 400 * a->sc);
  }
  arpr_occluded(b->scene, q, b->mode, NULL);
  for (i = 0; i < b->count; i++) {
    float v = b->hits->tri[i] == ARPR_NO_HIT || q->occluded[i] ? 0.0f : 1.0f;
    b->rgb[3 * i] = b->rgb[3 * i + 1] = b->rgb[3 * i + 2] = v;
  }
  free(q);
}
static double h_ao_mean(float sc, float sh, int method, uint32_t seed) {
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_render_desc d;
  h_ao a;
  float *img = (float *)malloc(sizeof(float) * 3 * 48 * 48);
  double sum = 0;
  int i;
  h_room(&m, sc, sh);
  s = tm_scene(&m, NULL);
  if (!s) { tm_free(&m); free(img); return -1; }
  a.m = &m; a.sc = sc; a.sh = sh; a.method = method;
  memset(&d, 0, sizeof d);
  d.scene = s; d.width = 48; d.height = 48; d.samples = scaled(16, 4); d.camera = h_ao_camera;
  d.shade = h_ao_shade; d.user = &a; d.image = img; d.threads = 2; d.seed = seed;
  CHECK(arpr_render(&d) == ARPR_OK);
  for (i = 0; i < 48 * 48; i++) sum += img[3 * i];
  arpr_scene_destroy(s);
  tm_free(&m);
  free(img);
  return sum / (48 * 48);
}

void test_holes_scale_invariance(void) {
  static const float scales[] = { 1e-4f, 1, 1e4f };
  int method, si, shi;
  for (method = 0; method < 2; method++) {
    double base = h_ao_mean(1, 0, method, 1), noise = fabs(h_ao_mean(1, 0, method, 2) - base);
    double lim, sd = sqrt(base * (1 - base) / (48.0 * 48.0 * scaled(16, 4))); /* binomial */
    if (noise < sd) noise = sd;
    lim = 4 * noise;
    CHECKF(base > 0.2 && base < 0.99, "mean AO %g: the case did not happen", base);
    for (si = 0; si < 3; si++)
      for (shi = 0; shi < 2; shi++) {
        float sc = scales[si], sh = shi ? 100 * 3300 * sc : 0;
        double mean = h_ao_mean(sc, sh, method, 1);
        printf("  %s scale %g shift %g: mean %.5f (scale 1: %.5f, seed noise %.5f)\n",
               method ? "hit_origin" : "offset_origin", sc, sh, mean, base, noise);
        CHECKF(fabs(mean - base) <= lim, "%s scale %g shift %g: mean %.5f, scale 1 %.5f, noise %.5f",
               method ? "hit_origin" : "offset_origin", sc, sh, mean, base, noise);
      }
  }
}
