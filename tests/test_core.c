/* tests/test_core.c - the fast core (issue 10): the wide BVH and the one-ray
   API.
   - arpr_intersect1 / arpr_occluded1 give the bits of the reference (and so
     of every mode on a packet) for every ray of many random scenes, with
     every branching;
   - every mode equals the reference with branching 0, 2, 4 and 8;
   - arpr_scene_validate accepts the wide trees of every branching, also of
     a scene built to make a deep tree, and the branching option is checked;
   - the leaf-block kernel (W triangles per step) gives the scalar test's
     bits also on edges and vertices, where the double recompute decides;
   - bad rays and NULL pointers are misses of the one-ray API;
   - arpr_intersect1 runs in under 2 KB of stack (measured in a thread);
   - the fast robust exit of the one-ray path enters every box holding a
     hit: rays from, along and at axis-aligned squares at 2^-20..2^30, also
     with a direction component of 2^-120. */
#define _POSIX_C_SOURCE 200809L
#include "util.h"
#include <pthread.h>
#include <stdio.h>

static const int branchings[4] = { 0, 2, 4, 8 };

static arpr_scene *c_scene_test(const tmesh *m, int branching, arpr_triangle_test test) {
  arpr_scene_options o;
  memset(&o, 0, sizeof o);
  o.branching = branching;
  o.triangle_test = test;
  return tm_scene(m, &o);
}
static arpr_scene *c_scene(const tmesh *m, int branching) {
  return c_scene_test(m, branching, ARPR_TRIANGLE_WATERTIGHT);
}

/* The scenes of these tests: soups, a closed sphere, a grid (shared edges,
   ties), duplicates, and clusters at 2^-36..2^38 (a deep, chain-like tree
   whose wide version meets the stack bound of the collapse). */
static void c_mesh(tmesh *m, rng *r, int which) {
  switch (which % 6) {
  case 0: gen_soup(m, r, 1 + rng_int(r, 40), -2, 2, 1.5f); break;
  case 1: gen_soup(m, r, 2000, -10, 10, 0.6f); break;
  case 2: gen_sphere(m, 0.1f, -0.2f, 0.3f, 1.0f, 32, 16); break;
  case 3: gen_grid(m, 12, 12, 0.25f, r); break;
  case 4: gen_dups(m, r, 20, 5); gen_soup(m, r, 200, -3, 3, 0.5f); break;
  default: gen_deep(m, r);
  }
}

/* Traces p with the reference into ri (intersect) and ro (occluded), then
   checks the one-ray answers of every ray against them; adds the rays and
   the one-ray hits to *rays and *hits; returns mismatches. */
static int c_one_ray(const arpr_scene *s, const arpr_packet *p, arpr_packet *ri, arpr_packet *ro,
                     const char *what, long *rays, long *hits) {
  int i, bad = 0;
  trace_ref(s, p, ri, ro);
  *rays += p->count;
  for (i = 0; i < p->count; i++) {
    arpr_ray ray;
    arpr_hit h;
    int got, occ, ok;
    ray.org[0] = p->ox[i]; ray.org[1] = p->oy[i]; ray.org[2] = p->oz[i];
    ray.dir[0] = p->dx[i]; ray.dir[1] = p->dy[i]; ray.dir[2] = p->dz[i];
    ray.tmin = p->tmin[i]; ray.tmax = p->tmax[i];
    got = arpr_intersect1(s, &ray, &h);
    occ = arpr_occluded1(s, &ray);
    ok = got == (ri->tri[i] != ARPR_NO_HIT) && h.tri == ri->tri[i] && same_f(h.t, ri->tmax[i]) &&
         same_f(h.u, ri->u[i]) && same_f(h.v, ri->v[i]) && occ == ro->occluded[i];
    CHECKF(ok, "%s ray %d: ref tri %u t %a u %a v %a occ %d, one-ray %d tri %u t %a u %a v %a occ %d", what, i,
           ri->tri[i], ri->tmax[i], ri->u[i], ri->v[i], ro->occluded[i], got, h.tri, h.t, h.u, h.v, occ);
    if (!ok && bad++ < 2) print_ray(p, i);
    *hits += got;
  }
  return bad;
}

void test_core_one_ray_api(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  rng r = { 1001 };
  long rays = 0, hits = 0, mt_hits = 0;
  int sc, b, k, bad = 0, scenes = scaled(18, 6);
  char what[96];
  for (sc = 0; sc < scenes; sc++) {
    tmesh m = { 0 };
    int mt = (sc + sc / 6) % 2; /* every kind of scene with both triangle tests (the leaf blocks' two kernels) */
    c_mesh(&m, &r, sc);
    for (b = 0; b < 4; b++) {
      arpr_scene *s = c_scene_test(&m, branchings[b], mt ? ARPR_TRIANGLE_MOLLER : ARPR_TRIANGLE_WATERTIGHT);
      long h0 = hits;
      CHECK(s != NULL);
      if (!s) continue;
      for (k = 0; k < RK_COUNT; k++) {
        pk_fill(p, &r, ARPR_PACKET_MAX / 2, k, &m, k % 4);
        snprintf(what, sizeof what, "scene %d branching %d kind %d%s", sc, branchings[b], k, mt ? " moller" : "");
        bad += c_one_ray(s, p, ri, ro, what, &rays, &hits);
      }
      if (mt) mt_hits += hits - h0;
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  printf("  %ld rays, %ld hits (%ld with Moller-Trumbore): arpr_intersect1/arpr_occluded1 equal the reference bit "
         "for bit\n", rays, hits, mt_hits);
  CHECK(bad == 0);
  CHECKF(hits > rays / 10 && hits < rays && mt_hits > hits / 4, "%ld hits (%ld Moller) of %ld rays: the case did not "
         "happen", hits, mt_hits, rays);
  free(p); free(ri); free(ro);
}

/* Axis-aligned squares (boxes of zero thickness on one axis) stacked at
   2^-20..2^30 from the origin, and rays that start on them (tmin 0),
   graze them or aim at their edges and corners: where the one-ray path's
   fast robust exit (the far planes' reciprocals scaled once per ray) is
   tightest. arpr_intersect1/arpr_occluded1 equal the reference. */
static void c_squares(tmesh *m, rng *r, float scale) {
  int i, a;
  for (i = 0; i < 24; i++)
    for (a = 0; a < 3; a++) {
      float c[3], h = scale * rng_range(r, 0.05f, 0.5f), p[4][3];
      int k, j, u = (a + 1) % 3, v = (a + 2) % 3;
      uint32_t q[4];
      for (k = 0; k < 3; k++) c[k] = scale * rng_range(r, -1, 1);
      for (j = 0; j < 4; j++) {
        p[j][a] = c[a];
        p[j][u] = c[u] + ((j == 1 || j == 2) ? h : -h);
        p[j][v] = c[v] + (j >= 2 ? h : -h);
        q[j] = tm_vert_shared(m, p[j][0], p[j][1], p[j][2]);
      }
      tm_tri(m, q[0], q[1], q[2]);
      tm_tri(m, q[0], q[2], q[3]);
    }
}

void test_core_fast_exit(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  rng r = { 1009 };
  long rays = 0, hits = 0, tiny_hits = 0;
  int e, b, i, k, bad = 0, on = 0;
  char what[96];
  for (e = -20; e <= 30; e += 5) {
    tmesh m = { 0 };
    float scale = ldexpf(1.0f, e);
    c_squares(&m, &r, scale);
    for (b = 1; b < 4; b++) {
      arpr_scene *s = c_scene(&m, branchings[b]);
      CHECK(s != NULL);
      if (!s) continue;
      for (k = 0; k < 5; k++) {
        p->count = ARPR_PACKET_MAX;
        for (i = 0; i < p->count; i++) {
          /* a vertex, an edge midpoint or an inner point of a random triangle */
          uint32_t t = (uint32_t)rng_int(&r, (int)m.nt);
          const float *A = &m.p[3 * m.ix[3 * t]], *B = &m.p[3 * m.ix[3 * t + 1]], *C = &m.p[3 * m.ix[3 * t + 2]];
          float w1 = (i % 3 == 0) ? 0 : (i % 3 == 1) ? 0.5f : rng_f01(&r), w2 = (i % 3 == 2) ? rng_f01(&r) * (1 - w1) : 0;
          float pt[3], o[3], d[3];
          int j;
          for (j = 0; j < 3; j++) pt[j] = A[j] + w1 * (B[j] - A[j]) + w2 * (C[j] - A[j]);
          rng_dir(&r, d);
          if (k == 0) { /* from the surface point, tmin 0 */
            for (j = 0; j < 3; j++) o[j] = pt[j];
            on++;
          } else if (k == 1) { /* grazing: aimed at the point along the square's plane */
            int ax = (A[0] == B[0] && A[0] == C[0]) ? 0 : (A[1] == B[1] && A[1] == C[1]) ? 1 : 2;
            d[ax] = ldexpf(d[ax], -rng_int(&r, 20));
            for (j = 0; j < 3; j++) o[j] = pt[j] - 3 * scale * d[j];
          } else if (k < 4) { /* from afar, at the point */
            for (j = 0; j < 3; j++) o[j] = pt[j] - (k == 2 ? 2 : 40) * scale * d[j];
          } else { /* from afar with one direction component 2^-120 (normal, its reciprocal 2^120): origin
                      times reciprocal overflows float from scale 2^8 on (a node test that took o * rcp once
                      per ray, the fused form, lost these hits: measured, not kept) */
            d[i % 3] = copysignf(ldexpf(1.0f, -120), d[i % 3]);
            for (j = 0; j < 3; j++) o[j] = pt[j] - 2 * scale * d[j];
          }
          pk_ray(p, i, o, d, 0.0f, INFINITY);
        }
        snprintf(what, sizeof what, "squares 2^%d branching %d kind %d", e, branchings[b], k);
        {
          long h0 = hits;
          bad += c_one_ray(s, p, ri, ro, what, &rays, &hits);
          if (k == 4 && e >= 10) tiny_hits += hits - h0;
        }
      }
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  printf("  %ld rays (%d from a surface), %ld hits at 2^-20..2^30 (%ld with a 2^-120 direction component at 2^10 and "
         "up): the one-ray calls equal the reference\n", rays, on, hits, tiny_hits);
  CHECK(bad == 0);
  CHECKF(tiny_hits > 0, "no hit of the rays whose origin times reciprocal overflows: the case did not happen");
  CHECKF(hits > rays / 3 && hits < rays, "%ld hits of %ld rays: the case did not happen", hits, rays);
  free(p); free(ri); free(ro);
}

void test_core_modes_branching(void) {
  arpr_packet *p = pk_new();
  rng r = { 1002 };
  int sc, b, i, bad = 0, scenes = scaled(12, 6);
  char what[96];
  for (sc = 0; sc < scenes; sc++) {
    tmesh m = { 0 };
    c_mesh(&m, &r, sc);
    for (b = 0; b < 4; b++) {
      arpr_scene *s = c_scene(&m, branchings[b]);
      CHECK(s != NULL);
      if (!s) continue;
      for (i = 0; i < 3; i++) {
        int kind = (sc + i) % RK_COUNT, n = i == 0 ? 1 + rng_int(&r, ARPR_PACKET_MAX) : ARPR_PACKET_MAX;
        pk_fill(p, &r, n, kind, &m, i);
        snprintf(what, sizeof what, "scene %d branching %d kind %d", sc, branchings[b], kind);
        bad += check_modes(s, p, what, NULL);
      }
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  CHECK(bad == 0);
  free(p);
}

void test_core_wide_validate(void) {
  static const int bad_branching[] = { 1, 3, 5, 16, -1, 64 };
  rng r = { 1003 };
  int sc, b, expect_default = 8; /* ARPR__BRANCH_DEFAULT, every back end */
  unsigned i;
  for (sc = 0; sc < 6; sc++) {
    tmesh m = { 0 };
    c_mesh(&m, &r, sc);
    for (b = 0; b < 4; b++) {
      arpr_scene *s = c_scene(&m, branchings[b]);
      arpr_scene_info in;
      int want = branchings[b] ? branchings[b] : expect_default;
      CHECK(s != NULL);
      if (!s) continue;
      CHECK(arpr_scene_get_info(s, &in) == ARPR_OK);
      CHECKF(arpr_scene_validate(s) == ARPR_OK, "scene %d branching %d", sc, branchings[b]);
      CHECKF(in.branching == want, "scene %d: branching %d reported %d", sc, want, in.branching);
      CHECKF((in.wide_node_count > 0) == (want != 2) && (in.wide_bytes > 0) == (want != 2),
             "scene %d branching %d: %u wide nodes, %zu bytes", sc, want, in.wide_node_count, in.wide_bytes);
      /* every wide node holds at least two binary levels' worth: fewer nodes */
      if (want != 2 && in.leaf_count > 1)
        CHECKF(in.wide_node_count < in.node_count / 2, "scene %d branching %d: %u wide nodes of %u binary",
               sc, want, in.wide_node_count, in.node_count);
      if (sc == 5 && b == 3)
        printf("  deep scene: binary depth %u, %u binary nodes, %u 8-wide nodes\n", in.max_depth, in.node_count,
               in.wide_node_count);
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  for (i = 0; i < sizeof bad_branching / sizeof bad_branching[0]; i++) {
    static const float pos[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
    static const uint32_t idx[3] = { 0, 1, 2 };
    arpr_scene_options o;
    arpr_scene *s = (arpr_scene *)&o;
    memset(&o, 0, sizeof o);
    o.branching = bad_branching[i];
    CHECKF(arpr_scene_create(&s, pos, 3, idx, 1, &o) == ARPR_ERR_BAD_OPTION && s == NULL, "branching %d",
           bad_branching[i]);
  }
}

/* The leaf-block kernel on its hardest inputs: rays straight down onto
   the vertices and edges of a grid of unit squares (two triangles each),
   where U, V or W come out exactly 0 and the double-precision recompute
   decides; answers must equal the scalar reference's bits and every ray
   inside the grid must hit (watertight). */
void test_core_block_edges(void) {
  tmesh m = { 0 };
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  int x, y, b, i, n = 0, bad = 0, edge_hits = 0;
  long rays = 0, hits = 0;
  for (y = 0; y < 6; y++)
    for (x = 0; x < 6; x++) {
      uint32_t a = tm_vert(&m, (float)x, (float)y, 0), c = tm_vert(&m, (float)x + 1, (float)y, 0);
      uint32_t d = tm_vert(&m, (float)x + 1, (float)y + 1, 0), e = tm_vert(&m, (float)x, (float)y + 1, 0);
      tm_tri(&m, a, c, d);
      tm_tri(&m, a, d, e);
    }
  for (y = 1; y < 23 && n < ARPR_PACKET_MAX; y++)
    for (x = 1; x < 23 && n < ARPR_PACKET_MAX; x++) {
      float o[3], d[3] = { 0, 0, -1 };
      o[0] = 0.25f * (float)x; o[1] = 0.25f * (float)y; o[2] = (x + y) % 3 ? 1.0f : 1e-3f;
      if ((x * 7 + y) % 5 == 0) { d[0] = 0.125f; d[1] = -0.25f; o[0] -= 0.125f; o[1] += 0.25f; } /* slanted */
      pk_ray(p, n++, o, d, 0, 1e30f);
    }
  p->count = n;
  for (b = 0; b < 4; b++) {
    arpr_scene *s = c_scene(&m, branchings[b]);
    CHECK(s != NULL);
    if (!s) continue;
    bad += c_one_ray(s, p, ri, ro, "grid edges", &rays, &hits);
    for (i = 0; i < n; i++) {
      float u = ri->u[i], v = ri->v[i];
      CHECKF(ri->tri[i] != ARPR_NO_HIT, "ray %d through the grid missed", i);
      edge_hits += ri->tri[i] != ARPR_NO_HIT && (u == 0 || v == 0 || u + v == 1);
    }
    arpr_scene_destroy(s);
  }
  printf("  %d rays x 4 branchings: %d hits on an edge or vertex (a barycentric exactly 0)\n", n, edge_hits);
  CHECK(bad == 0);
  CHECKF(edge_hits > n, "%d edge hits: the case did not happen", edge_hits);
  tm_free(&m);
  free(p); free(ri); free(ro);
}

/* A one-triangle scene and rays that must all miss arpr_intersect1 and
   arpr_occluded1 (and miss the packet path too: checked alongside). */
void test_core_bad_rays(void) {
  static const float pos[9] = { -1, -1, 0, 1, -1, 0, 0, 1, 0 };
  static const uint32_t idx[3] = { 0, 1, 2 };
  static const float good_o[3] = { 0, 0, -1 }, good_d[3] = { 0, 0, 1 };
  float nan = (float)NAN, inf = (float)INFINITY;
  arpr_scene *s;
  arpr_ray ray;
  arpr_hit h;
  arpr_packet *p = pk_new();
  int i, k, n = 0;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  if (!s) { free(p); return; }
  memcpy(ray.org, good_o, sizeof good_o); memcpy(ray.dir, good_d, sizeof good_d);
  ray.tmin = 0; ray.tmax = inf;
  CHECKF(arpr_intersect1(s, &ray, &h) == 1 && h.tri == 0 && h.t == 1.0f, "the good ray: tri %u t %g", h.tri, h.t);
  CHECK(arpr_occluded1(s, &ray) == 1);
  for (i = 0; i < 20; i++) {
    float bad = i % 3 == 0 ? nan : (i % 3 == 1 ? inf : -inf);
    memcpy(ray.org, good_o, sizeof good_o); memcpy(ray.dir, good_d, sizeof good_d);
    ray.tmin = 0; ray.tmax = inf;
    k = i / 3;
    if (k < 3) ray.org[k] = bad;
    else if (k < 6) ray.dir[k - 3] = bad;
    else if (i == 18) { ray.dir[0] = ray.dir[1] = ray.dir[2] = 0; }
    else { ray.tmin = 2; ray.tmax = 1; }
    h.tri = 7; h.t = -5;
    CHECKF(arpr_intersect1(s, &ray, &h) == 0 && h.tri == ARPR_NO_HIT && h.u == 0 && h.v == 0 &&
           same_f(h.t, ray.tmax), "bad ray %d: tri %u t %g", i, h.tri, h.t);
    CHECKF(arpr_occluded1(s, &ray) == 0, "bad ray %d occluded", i);
    pk_ray(p, n++, ray.org, ray.dir, ray.tmin, ray.tmax);
  }
  ray.tmin = nan; ray.tmax = inf;
  CHECK(arpr_intersect1(s, &ray, &h) == 0 && arpr_occluded1(s, &ray) == 0);
  ray.tmin = 0; ray.tmax = nan;
  CHECK(arpr_intersect1(s, &ray, &h) == 0 && arpr_occluded1(s, &ray) == 0);
  /* NULL pointers: misses, and hit is still cleared */
  memcpy(ray.org, good_o, sizeof good_o); memcpy(ray.dir, good_d, sizeof good_d);
  ray.tmin = 0; ray.tmax = inf;
  h.tri = 7;
  CHECK(arpr_intersect1(NULL, &ray, &h) == 0 && h.tri == ARPR_NO_HIT);
  h.tri = 7;
  CHECK(arpr_intersect1(s, NULL, &h) == 0 && h.tri == ARPR_NO_HIT);
  CHECK(arpr_intersect1(s, &ray, NULL) == 0);
  CHECK(arpr_occluded1(NULL, &ray) == 0 && arpr_occluded1(s, NULL) == 0);
  /* the packet path agrees: none of the bad rays hits */
  p->count = n;
  CHECK(arpr_intersect(s, p, ARPR_MODE_SINGLE, NULL) == ARPR_OK);
  for (i = 0; i < n; i++) CHECKF(p->tri[i] == ARPR_NO_HIT, "packet ray %d hit", i);
  arpr_scene_destroy(s);
  free(p);
}

/* ---- the stack of arpr_intersect1 ---- */
/* Two threads on painted stacks of 64 KB: one makes a trivial call, the
   other traces rays with arpr_intersect1 and arpr_occluded1. The difference
   of their high-water marks is the stack the one-ray calls use (the
   thread's own start-up frames and TLS cancel out); it must stay under
   2048 bytes. */
#if defined(__SANITIZE_ADDRESS__)
#define C_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define C_ASAN 1
#endif
#endif
#ifndef C_ASAN
#define C_ASAN 0
#endif
#define C_STACK (64 * 1024)
typedef struct c_job { const arpr_scene *s; const arpr_packet *p; int trace; long hits; } c_job;
static void *c_run(void *arg) {
  c_job *j = (c_job *)arg;
  static arpr_ray ray;
  static arpr_hit h;
  int i;
  if (!j->trace) return NULL;
  for (i = 0; i < j->p->count; i++) {
    ray.org[0] = j->p->ox[i]; ray.org[1] = j->p->oy[i]; ray.org[2] = j->p->oz[i];
    ray.dir[0] = j->p->dx[i]; ray.dir[1] = j->p->dy[i]; ray.dir[2] = j->p->dz[i];
    ray.tmin = j->p->tmin[i]; ray.tmax = j->p->tmax[i];
    j->hits += arpr_intersect1(j->s, &ray, &h);
    j->hits += arpr_occluded1(j->s, &ray);
  }
  return NULL;
}
static size_t c_stack_used(c_job *j) {
  unsigned char *stack = (unsigned char *)malloc(C_STACK);
  pthread_attr_t at;
  pthread_t th;
  size_t i;
  if (!stack) return 0;
  memset(stack, 0xA5, C_STACK);
  CHECK(pthread_attr_init(&at) == 0);
  CHECK(pthread_attr_setstack(&at, stack, C_STACK) == 0);
  CHECK(pthread_create(&th, &at, c_run, j) == 0);
  CHECK(pthread_join(th, NULL) == 0);
  pthread_attr_destroy(&at);
  for (i = 0; i < C_STACK && stack[i] == 0xA5; i++) {}
  free(stack);
  return C_STACK - i;
}

void test_core_stack(void) {
  tmesh m = { 0 };
  rng r = { 1004 };
  arpr_packet *p = pk_new();
  c_job j;
  size_t base, used;
  int b;
  if (C_ASAN) { free(p); SKIP("the sanitizer's frames are larger"); }
  gen_soup(&m, &r, 3000, -1, 1, 0.2f);
  gen_sphere(&m, 0, 0, 0, 0.5f, 40, 20);
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_INCOHERENT, &m, 0);
  for (b = 0; b < 4; b++) {
    arpr_scene *s = c_scene(&m, branchings[b]);
    CHECK(s != NULL);
    if (!s) continue;
    memset(&j, 0, sizeof j);
    j.s = s; j.p = p;
    base = c_stack_used(&j);
    j.trace = 1;
    used = c_stack_used(&j);
    printf("  branching %d, %d lanes: arpr_intersect1/arpr_occluded1 use %zu bytes of stack (%zu - %zu of"
           " the thread itself), %ld hits\n", branchings[b], arpr_simd_width(), used - base, used, base, j.hits);
    CHECKF(j.hits > 0, "no ray hit: the case did not happen");
    CHECKF(used > base && used - base < 2048, "branching %d: %zu bytes", branchings[b], used - base);
    arpr_scene_destroy(s);
  }
  tm_free(&m);
  free(p);
}

/* wide_only: a wide scene without the binary tree beside it (the tree
   PACKET and AUTO's camera tiles traverse; those packets then run
   ADAPTIVE's wide traversal). Against the same scene with the binary tree:
   the same build (wide tree, SAH cost, bounds), the binary nodes' bytes
   gone but the root pair's, every mode, the one-ray calls and the streams
   on the full scene's bits (random packets and a camera tile), PACKET and
   AUTO's tiles traced as ADAPTIVE (their counters equal ADAPTIVE's, and
   differ from the full scene's PACKET), the reference on it (plain and as
   an instance), and after a refit the same bounds and answers again. */
static void c_tile_at(arpr_packet *p, const tmesh *m) {
  float lo[3], hi[3], o[3], d[3];
  int i, k;
  tm_bounds(m, lo, hi);
  for (k = 0; k < 3; k++) o[k] = 0.5f * (lo[k] + hi[k]);
  o[2] = lo[2] - 2.0f * (hi[2] - lo[2]) - 1.0f; /* in front of the scene, looking along +z at its centre */
  for (i = 0; i < ARPR_PACKET_MAX; i++) {
    d[0] = 0.003f * (float)(i % 16 - 8); d[1] = 0.003f * (float)(i / 16 - 8); d[2] = 1; /* a camera tile to AUTO */
    pk_ray(p, i, o, d, 0, INFINITY);
  }
  p->count = ARPR_PACKET_MAX;
}

static arpr_stats c_stats_of(const arpr_scene *s, const arpr_packet *p, arpr_mode mode, int hybrid) {
  static arpr_packet g;
  arpr_trace_options o = arpr_trace_options_default();
  arpr_stats st;
  o.hybrid = hybrid;
  arpr_stats_reset(&st);
  g = *p;
  CHECK(arpr_intersect_ex(s, &g, mode, &o, &st) == ARPR_OK);
  return st;
}

/* the counters that say which traversal ran */
static int c_same_walk(const arpr_stats *a, const arpr_stats *b) {
  return a->rays == b->rays && a->traversal_steps == b->traversal_steps && a->box_tests == b->box_tests &&
         a->interval_tests == b->interval_tests && a->triangle_tests == b->triangle_tests;
}

/* The reference on the wide_only scene, plain and as the one instance
   (identity) of an instance scene, against the full scene's (ri, ro);
   returns the mismatches. */
static int c_lean_reference(const arpr_scene *lean, const arpr_packet *p, const arpr_packet *ri, const arpr_packet *ro,
                            const char *what) {
  arpr_packet *li = pk_new(), *lo = pk_new();
  arpr_instance in;
  arpr_scene *is = NULL;
  int pass, i, bad = 0;
  memset(&in, 0, sizeof in);
  in.scene = lean;
  in.transform[0] = in.transform[5] = in.transform[10] = 1;
  in.mask = ~0u; /* every ray */
  CHECK(arpr_scene_create_instances(&is, &in, 1, NULL) == ARPR_OK);
  for (pass = 0; pass < 2 && is; pass++) {
    trace_ref(pass ? is : lean, p, li, lo);
    for (i = 0; i < p->count; i++) {
      int ok = li->tri[i] == ri->tri[i] && same_f(li->tmax[i], ri->tmax[i]) && same_f(li->u[i], ri->u[i]) &&
               same_f(li->v[i], ri->v[i]) && lo->occluded[i] == ro->occluded[i];
      CHECKF(ok, "%s: the reference on the wide_only scene%s, ray %d: tri %u t %a occ %d, full scene tri %u t %a occ %d",
             what, pass ? " as an instance" : "", i, li->tri[i], li->tmax[i], lo->occluded[i], ri->tri[i], ri->tmax[i],
             ro->occluded[i]);
      bad += !ok;
    }
  }
  arpr_scene_destroy(is);
  free(li); free(lo);
  return bad;
}

/* The scene's positions moved (scaled by 1.5 and translated) and both
   scenes refitted to them; checks the bounds agree. */
static void c_refit_both(arpr_scene *full, arpr_scene *lean, const tmesh *m, const char *what) {
  float *q = (float *)malloc(sizeof(float) * 3 * m->nv);
  arpr_scene_info fi, li;
  uint32_t i;
  int k;
  if (!q) { CHECK(q != NULL); return; }
  for (i = 0; i < 3 * m->nv; i++) q[i] = 1.5f * m->p[i] + (float)(i % 3) - 1.0f;
  CHECK(arpr_scene_refit(full, q) == ARPR_OK && arpr_scene_refit(lean, q) == ARPR_OK);
  CHECK(arpr_scene_get_info(full, &fi) == ARPR_OK && arpr_scene_get_info(lean, &li) == ARPR_OK);
  for (k = 0; k < 3; k++)
    CHECKF(same_f(fi.bounds_min[k], li.bounds_min[k]) && same_f(fi.bounds_max[k], li.bounds_max[k]),
           "%s: refitted bounds axis %d: full %a..%a, wide_only %a..%a", what, k, fi.bounds_min[k], fi.bounds_max[k],
           li.bounds_min[k], li.bounds_max[k]);
  CHECKF(arpr_scene_validate(lean) == ARPR_OK, "%s: refitted wide_only scene does not validate", what);
  free(q);
}

void test_core_wide_only(void) {
  static const int wide[3] = { 0, 4, 8 };
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  rng r = { 1008 };
  int sc, b, k, bad = 0, scenes = scaled(12, 6), walks = 0;
  long hits = 0, tile_hits = 0;
  char what[96];
  for (sc = 0; sc < scenes; sc++) {
    tmesh m = { 0 };
    c_mesh(&m, &r, sc);
    for (b = 0; b < 3; b++) {
      arpr_scene_options o;
      arpr_scene *full, *lean;
      arpr_scene_info fi, li;
      memset(&o, 0, sizeof o);
      o.branching = wide[b];
      full = tm_scene(&m, &o);
      o.wide_only = 1;
      lean = tm_scene(&m, &o);
      CHECK(full != NULL && lean != NULL);
      if (!full || !lean) { arpr_scene_destroy(full); arpr_scene_destroy(lean); continue; }
      snprintf(what, sizeof what, "wide_only scene %d branching %d", sc, wide[b]);
      CHECK(arpr_scene_get_info(full, &fi) == ARPR_OK && arpr_scene_get_info(lean, &li) == ARPR_OK);
      CHECKF(arpr_scene_validate(lean) == ARPR_OK, "%s: does not validate", what);
      CHECKF(li.branching == fi.branching && li.wide_node_count == fi.wide_node_count &&
             li.wide_bytes == fi.wide_bytes && li.node_count == fi.node_count && li.sah_cost == fi.sah_cost &&
             same_f(li.bounds_min[0], fi.bounds_min[0]) && same_f(li.bounds_max[2], fi.bounds_max[2]),
             "%s: not the full scene's build (wide nodes %u/%u, binary %u/%u, SAH %g/%g)", what,
             li.wide_node_count, fi.wide_node_count, li.node_count, fi.node_count, li.sah_cost, fi.sah_cost);
      { /* 32-byte binary nodes (node_count + the empty slot 1), in 64-byte units; the root pair kept */
        size_t binary = ((size_t)32 * (fi.node_count + 1) + 63) / 64 * 64;
        CHECKF(fi.bytes - li.bytes == binary - 64, "%s: %zu bytes, full %zu: %zu less, %zu expected", what, li.bytes,
               fi.bytes, fi.bytes - li.bytes, binary - 64);
      }
      for (k = 0; k < 4; k++) {
        int kind = (sc + k) % RK_COUNT, n = k == 0 ? 1 + rng_int(&r, ARPR_PACKET_MAX) : ARPR_PACKET_MAX, i;
        if (k == 3) c_tile_at(p, &m);
        else pk_fill(p, &r, n, kind, &m, k);
        trace_ref(full, p, ri, ro);
        for (i = 0; i < p->count; i++) hits += ri->tri[i] != ARPR_NO_HIT;
        for (i = 0; k == 3 && i < p->count; i++) tile_hits += ri->tri[i] != ARPR_NO_HIT;
        bad += check_expected(lean, p, ri, ro, what);
        bad += c_lean_reference(lean, p, ri, ro, what);
        if (arpr_stats_enabled()) { /* PACKET (and AUTO on the tile) ran ADAPTIVE's wide traversal */
          arpr_stats pl = c_stats_of(lean, p, ARPR_MODE_PACKET, 1), al = c_stats_of(lean, p, ARPR_MODE_ADAPTIVE, 0);
          arpr_stats pf = c_stats_of(full, p, ARPR_MODE_PACKET, 1);
          CHECKF(c_same_walk(&pl, &al), "%s packet %d: PACKET %llu steps, ADAPTIVE %llu", what, k,
                 (unsigned long long)pl.traversal_steps, (unsigned long long)al.traversal_steps);
          walks += !c_same_walk(&pl, &pf); /* the binary tree's walk differs (not on every tiny scene) */
          if (k == 3) {
            arpr_stats au = c_stats_of(lean, p, ARPR_MODE_AUTO, 1);
            CHECKF(c_same_walk(&au, &al), "%s: AUTO's tile %llu steps, ADAPTIVE %llu", what,
                   (unsigned long long)au.traversal_steps, (unsigned long long)al.traversal_steps);
          }
        }
      }
      c_refit_both(full, lean, &m, what);
      {
        arpr_scene_info after;
        CHECK(arpr_scene_get_info(lean, &after) == ARPR_OK);
        CHECKF(after.sah_cost == li.sah_cost, "%s: refit changed the build's SAH cost", what);
      }
      pk_fill(p, &r, ARPR_PACKET_MAX, sc % RK_COUNT, &m, 0);
      trace_ref(full, p, ri, ro);
      bad += check_expected(lean, p, ri, ro, what);
      arpr_scene_destroy(full);
      arpr_scene_destroy(lean);
    }
    tm_free(&m);
  }
  printf("  wide_only: %ld reference hits (%ld of camera tiles); PACKET walks unlike the full scene's: %d\n", hits,
         tile_hits, walks);
  CHECKF(hits > 1000 && tile_hits > 1000, "only %ld hits, %ld of tiles", hits, tile_hits);
  CHECK(!arpr_stats_enabled() || walks > scenes);
  CHECK(bad == 0);
  free(p); free(ri); free(ro);
}
