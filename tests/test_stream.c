/* tests/test_stream.c - the ray-stream API, ARPR_MODE_AUTO and the hybrid
   continuation of ADAPTIVE (issue 11).
   - arpr_intersect_stream / arpr_occluded_stream equal arpr_intersect1 /
     arpr_occluded1 and the reference bit for bit, in every mode (AUTO
     included), sorted and unsorted, for counts 0, 1, 255, 256, 257 and
     10000, random scenes and rays with bad rays among them, branching 0,
     2, 4 and 8; the answers land in the caller's order;
   - bad input is a status (NULL, bad mode, bad options), count 0 writes
     nothing;
   - the stream allocates through the scene's allocator and frees it all;
   - AUTO equals the reference on packets of every size and coherence, and
     picks both kernels (counted with the statistics build);
   - hybrid on and off and switch points from 1 to ARPR_PACKET_MAX give the
     reference's bits (the one-ray continuation starts in the wide tree). */
#define _POSIX_C_SOURCE 200809L
#include "util.h"
#include <pthread.h>
#include <stdio.h>

static const int s_branchings[4] = { 0, 2, 4, 8 };

static arpr_scene *s_scene(const tmesh *m, int branching) {
  arpr_scene_options o;
  memset(&o, 0, sizeof o);
  o.branching = branching;
  return tm_scene(m, &o);
}

static void s_mesh(tmesh *m, rng *r, int which) {
  switch (which % 4) {
  case 0: gen_soup(m, r, 1 + rng_int(r, 60), -2, 2, 1.5f); break;
  case 1: gen_soup(m, r, 1500, -10, 10, 0.6f); break;
  case 2: gen_sphere(m, 0.1f, -0.2f, 0.3f, 1.0f, 24, 12); gen_grid(m, 8, 8, 0.25f, r); break;
  default: gen_dups(m, r, 10, 4); gen_soup(m, r, 300, -3, 3, 0.5f); break;
  }
}

/* n rays: random kinds in runs (coherent stretches), a few bad ones. */
static void s_rays(arpr_ray *rays, size_t n, rng *r, const tmesh *m, arpr_packet *tmp) {
  size_t i = 0;
  while (i < n) {
    int run = 1 + rng_int(r, ARPR_PACKET_MAX), k;
    pk_fill(tmp, r, run, rng_int(r, RK_COUNT), m, rng_int(r, 4));
    for (k = 0; k < run && i < n; k++, i++) {
      arpr_ray *q = &rays[i];
      q->org[0] = tmp->ox[k]; q->org[1] = tmp->oy[k]; q->org[2] = tmp->oz[k];
      q->dir[0] = tmp->dx[k]; q->dir[1] = tmp->dy[k]; q->dir[2] = tmp->dz[k];
      q->tmin = tmp->tmin[k]; q->tmax = tmp->tmax[k];
      switch (rng_int(r, 40)) {
      case 0: q->org[rng_int(r, 3)] = NAN; break;
      case 1: q->dir[0] = q->dir[1] = q->dir[2] = 0; break;
      case 2: q->tmin = 2; q->tmax = 1; break;
      case 3: q->dir[rng_int(r, 3)] = INFINITY; break;
      case 4: q->tmax = NAN; break;
      default: break;
      }
    }
  }
}

/* The reference answers of rays[0..n), through packets. */
static void s_reference(const arpr_scene *s, const arpr_ray *rays, size_t n, arpr_hit *hit, uint8_t *occ,
                        arpr_packet *p) {
  size_t a;
  int i;
  for (a = 0; a < n; a += (size_t)i) {
    for (i = 0; i < ARPR_PACKET_MAX && a + (size_t)i < n; i++)
      pk_ray(p, i, rays[a + i].org, rays[a + i].dir, rays[a + i].tmin, rays[a + i].tmax);
    p->count = i;
    CHECK(arpr_intersect_reference(s, p) == ARPR_OK);
    for (i = 0; i < p->count; i++) {
      hit[a + i].t = p->tmax[i]; hit[a + i].u = p->u[i]; hit[a + i].v = p->v[i]; hit[a + i].tri = p->tri[i];
    }
    CHECK(arpr_occluded_reference(s, p) == ARPR_OK);
    for (i = 0; i < p->count; i++) occ[a + i] = p->occluded[i];
  }
}

static int same_hit(const arpr_hit *a, const arpr_hit *b) {
  return a->tri == b->tri && same_f(a->t, b->t) && same_f(a->u, b->u) && same_f(a->v, b->v);
}

/* Stream answers of every mode, sorted and not, against ref; mismatches. */
static int s_compare(const arpr_scene *s, const arpr_ray *rays, size_t n, const arpr_hit *ref,
                     const uint8_t *rocc, const char *what) {
  arpr_hit *h = (arpr_hit *)malloc((n + 1) * sizeof *h);
  uint8_t *o = (uint8_t *)malloc(n + 1);
  int mode, sort, bad = 0;
  size_t i;
  for (mode = 0; mode < ARPR_MODE_COUNT; mode++)
    for (sort = 0; sort < 2; sort++) {
      arpr_trace_options opt = arpr_trace_options_default();
      opt.stream_sort = sort;
      memset(h, 0xAB, (n + 1) * sizeof *h);
      memset(o, 0xAB, n + 1);
      CHECK(arpr_intersect_stream(s, rays, h, n, (arpr_mode)mode, &opt, NULL) == ARPR_OK);
      CHECK(arpr_occluded_stream(s, rays, o, n, (arpr_mode)mode, &opt, NULL) == ARPR_OK);
      for (i = 0; i < n; i++) {
        int ok = same_hit(&h[i], &ref[i]) && o[i] == rocc[i];
        CHECKF(ok, "%s %s sort %d ray %zu of %zu: ref tri %u t %a occ %d, got tri %u t %a occ %d", what,
               arpr_mode_name((arpr_mode)mode), sort, i, n, ref[i].tri, ref[i].t, rocc[i], h[i].tri, h[i].t, o[i]);
        bad += !ok;
      }
      CHECKF(o[n] == 0xAB, "%s: occluded_stream wrote past the end", what);
    }
  free(h);
  free(o);
  return bad;
}

void test_stream_counts_modes(void) {
  static const size_t counts[] = { 0, 1, 255, 256, 257, 10000 };
  arpr_packet *p = pk_new();
  rng r = { 1101 };
  long rays = 0, hits = 0, bad_rays = 0, one_bad = 0;
  int sc, b, bad = 0, scenes = scaled(8, 4);
  unsigned c;
  char what[96];
  for (sc = 0; sc < scenes; sc++) {
    tmesh m = { 0 };
    s_mesh(&m, &r, sc);
    for (b = 0; b < 4; b++) {
      arpr_scene *s = s_scene(&m, s_branchings[(b + sc) % 4]);
      CHECK(s != NULL);
      if (!s) continue;
      for (c = 0; c < sizeof counts / sizeof counts[0]; c++) {
        size_t n = counts[c], i;
        arpr_ray *q;
        arpr_hit *ref;
        uint8_t *rocc;
        if (n == 10000 && (b % 2 || sc >= 4)) continue; /* time: a few of the big ones */
        q = (arpr_ray *)malloc((n + 1) * sizeof *q);
        ref = (arpr_hit *)malloc((n + 1) * sizeof *ref);
        rocc = (uint8_t *)malloc(n + 1);
        s_rays(q, n, &r, &m, p);
        s_reference(s, q, n, ref, rocc, p);
        for (i = 0; i < n; i++) { /* the one-ray API agrees with the reference */
          arpr_hit h1;
          int got = arpr_intersect1(s, &q[i], &h1), ok = same_hit(&h1, &ref[i]) && got == (ref[i].tri != ARPR_NO_HIT) &&
                                                         arpr_occluded1(s, &q[i]) == rocc[i];
          one_bad += !ok;
          hits += got;
          bad_rays += !(q[i].tmin <= q[i].tmax) || q[i].org[0] != q[i].org[0] || q[i].org[1] != q[i].org[1] ||
                      q[i].org[2] != q[i].org[2] || (q[i].dir[0] == 0 && q[i].dir[1] == 0 && q[i].dir[2] == 0);
        }
        snprintf(what, sizeof what, "scene %d branching %d count %zu", sc, s_branchings[(b + sc) % 4], n);
        bad += s_compare(s, q, n, ref, rocc, what);
        rays += (long)n;
        free(q); free(ref); free(rocc);
      }
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  printf("  %ld rays (%ld bad, %ld hits): streams of every mode, sorted and not, equal the one-ray API and the "
         "reference\n", rays, bad_rays, hits);
  CHECK(bad == 0 && one_bad == 0);
  CHECKF(hits > rays / 10 && hits < rays && bad_rays > rays / 100, "%ld hits, %ld bad of %ld rays: the cases did not happen",
         hits, bad_rays, rays);
  free(p);
}

/* The sorted stream reorders: a stream of interleaved octants still lands
   every answer in its slot (distinct per ray: tri ids of a row of quads). */
void test_stream_caller_order(void) {
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_ray *q;
  arpr_hit *h;
  int i, n = 3000, bad = 0, k;
  for (i = 0; i < n; i++) { /* triangle i at x = i, facing +-z */
    uint32_t a = tm_vert(&m, (float)i, 0, 0), b = tm_vert(&m, (float)i + 0.9f, 0, 0), c = tm_vert(&m, (float)i, 1, 0);
    tm_tri(&m, a, b, c);
  }
  s = tm_scene(&m, NULL);
  q = (arpr_ray *)calloc((size_t)n, sizeof *q);
  h = (arpr_hit *)calloc((size_t)n, sizeof *h);
  CHECK(s && q && h);
  if (!s || !q || !h) { free(q); free(h); arpr_scene_destroy(s); tm_free(&m); return; }
  for (i = 0; i < n; i++) { /* ray i hits triangle (i * 7) % n from a side that alternates */
    int t = (i * 7) % n;
    float z = (i & 1) ? 5.0f : -5.0f;
    q[i].org[0] = (float)t + 0.2f; q[i].org[1] = 0.2f; q[i].org[2] = z;
    q[i].dir[0] = (i & 2) ? 1e-3f : -1e-3f; q[i].dir[1] = (i & 4) ? 1e-3f : -1e-3f; q[i].dir[2] = -z;
    q[i].tmin = 0; q[i].tmax = INFINITY;
  }
  for (k = 0; k < 2; k++) {
    arpr_trace_options o = arpr_trace_options_default();
    o.stream_sort = k;
    CHECK(arpr_intersect_stream(s, q, h, (size_t)n, ARPR_MODE_ADAPTIVE, &o, NULL) == ARPR_OK);
    for (i = 0; i < n; i++) bad += h[i].tri != (uint32_t)((i * 7) % n) || !(h[i].t > 0.9f && h[i].t < 1.1f);
  }
  CHECKF(bad == 0, "%d answers out of place", bad);
  free(q); free(h);
  arpr_scene_destroy(s);
  tm_free(&m);
}

typedef struct s_counting { long live, calls; size_t bytes; } s_counting;
static void *s_alloc(size_t size, void *user) {
  s_counting *c = (s_counting *)user;
  c->live++; c->calls++;
  if (size > c->bytes) c->bytes = size;
  return malloc(size);
}
static void s_free(void *ptr, void *user) {
  ((s_counting *)user)->live--;
  free(ptr);
}

void test_stream_bad_input_and_memory(void) {
  static const float pos[] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  static const uint32_t idx[] = { 0, 1, 2 };
  s_counting cnt = { 0, 0, 0 };
  arpr_scene_options so;
  arpr_scene *s = NULL;
  arpr_ray q[3];
  arpr_hit h[3];
  uint8_t o[3];
  arpr_trace_options bad = arpr_trace_options_default();
  long calls;
  int i;
  memset(&so, 0, sizeof so);
  so.allocator.alloc = s_alloc; so.allocator.free = s_free; so.allocator.user = &cnt;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, &so) == ARPR_OK);
  if (!s) return;
  for (i = 0; i < 3; i++) {
    q[i].org[0] = 0.25f; q[i].org[1] = 0.125f; q[i].org[2] = -1;
    q[i].dir[0] = 0; q[i].dir[1] = 0; q[i].dir[2] = 1; q[i].tmin = 0; q[i].tmax = INFINITY;
  }
  q[1].dir[2] = 0; /* a bad ray */
  CHECK(arpr_intersect_stream(NULL, q, h, 3, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_intersect_stream(s, NULL, h, 3, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_intersect_stream(s, q, NULL, 3, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_occluded_stream(s, q, NULL, 3, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_occluded_stream(NULL, q, o, 3, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_intersect_stream(s, q, h, 3, ARPR_MODE_COUNT, NULL, NULL) == ARPR_ERR_BAD_MODE);
  CHECK(arpr_occluded_stream(s, q, o, 3, (arpr_mode)-1, NULL, NULL) == ARPR_ERR_BAD_MODE);
  bad.stream_sort = 2;
  CHECK(arpr_intersect_stream(s, q, h, 3, ARPR_MODE_AUTO, &bad, NULL) == ARPR_ERR_BAD_OPTION);
  bad = arpr_trace_options_default(); bad.hybrid = -1;
  CHECK(arpr_occluded_stream(s, q, o, 3, ARPR_MODE_AUTO, &bad, NULL) == ARPR_ERR_BAD_OPTION);
  bad = arpr_trace_options_default(); bad.reorder_threshold = 2;
  CHECK(arpr_intersect_stream(s, q, h, 3, ARPR_MODE_AUTO, &bad, NULL) == ARPR_ERR_BAD_OPTION);
  /* count 0: nothing to do, NULL arrays fine, nothing written or allocated */
  calls = cnt.calls;
  CHECK(arpr_intersect_stream(s, NULL, NULL, 0, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_OK);
  CHECK(arpr_occluded_stream(s, NULL, NULL, 0, ARPR_MODE_AUTO, NULL, NULL) == ARPR_OK);
  CHECK(cnt.calls == calls);
  /* the working set comes from the scene's allocator and goes back */
  memset(h, 0, sizeof h);
  CHECK(arpr_intersect_stream(s, q, h, 3, ARPR_MODE_ADAPTIVE, NULL, NULL) == ARPR_OK);
  CHECK(cnt.calls == calls + 1 && cnt.live == 1); /* the scene's block only */
  CHECK(h[0].tri == 0 && h[0].t == 1 && h[2].tri == 0 && h[1].tri == ARPR_NO_HIT && h[1].t == INFINITY);
  CHECK(arpr_occluded_stream(s, q, o, 3, ARPR_MODE_SINGLE, NULL, NULL) == ARPR_OK);
  CHECK(o[0] == 1 && o[1] == 0 && o[2] == 1 && cnt.live == 1);
  printf("  stream working set: %zu bytes at most per call\n", cnt.bytes);
  arpr_scene_destroy(s);
  CHECK(cnt.live == 0);
}

/* AUTO and the hybrid continuation on packets against the reference;
   with the counters compiled in, both of AUTO's choices are seen. */
void test_stream_auto_hybrid(void) {
  static const int switches[] = { 1, 4, 16, 32, 64, ARPR_PACKET_MAX };
  arpr_packet *p = pk_new();
  rng r = { 1102 };
  int sc, b, it, k, bad = 0, scenes = scaled(6, 4), cases = 0;
  char what[96];
  for (sc = 0; sc < scenes; sc++) {
    tmesh m = { 0 };
    s_mesh(&m, &r, sc);
    for (b = 0; b < 4; b++) {
      arpr_scene *s = s_scene(&m, s_branchings[b]);
      CHECK(s != NULL);
      if (!s) continue;
      for (it = 0; it < 4; it++) {
        int n = it == 0 ? 1 + rng_int(&r, 80) : ARPR_PACKET_MAX, kind = (sc + it) % RK_COUNT;
        pk_fill(p, &r, n, kind, &m, it);
        for (k = 0; k < 2 * (int)(sizeof switches / sizeof switches[0]); k++) {
          arpr_trace_options o = arpr_trace_options_default();
          o.switch_to_simd = switches[k / 2];
          o.hybrid = k % 2;
          snprintf(what, sizeof what, "scene %d branching %d kind %d switch %d hybrid %d", sc, s_branchings[b],
                   kind, o.switch_to_simd, o.hybrid);
          bad += check_modes(s, p, what, &o);
          cases++;
        }
      }
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  CHECK(bad == 0 && cases > 0);
  free(p);
}

/* AUTO's rule: a camera tile (one origin, coherent directions, 16 rays or
   more) goes to PACKET's traversal, every other packet to the one-ray
   kernel (SINGLE), or with 16 lanes, when it has 16 rays or more, to SIMD;
   seen in the counters, which equal those of the mode chosen. A tile's
   traversal leaves a node that at most half of its SIMD groups hit to
   those groups (arpr__packet_tile): it makes PACKET's interval tests
   (SINGLE and SIMD make none), and on a fine mesh seen from afar
   (triangles finer than the rays' spacing) far fewer box tests than
   PACKET, with the same answers. */
static void s_stats_of(const arpr_scene *s, const arpr_packet *p, arpr_mode mode, arpr_stats *st) {
  static arpr_packet g;
  arpr_stats_reset(st);
  g = *p;
  CHECK(arpr_intersect(s, &g, mode, st) == ARPR_OK);
}

static int s_auto_is(const arpr_scene *s, const arpr_packet *p, arpr_mode want) {
  arpr_stats a, b;
  s_stats_of(s, p, ARPR_MODE_AUTO, &a);
  s_stats_of(s, p, want, &b);
  return a.rays > 0 && memcmp(&a, &b, sizeof a) == 0;
}

/* A pinhole tile of ARPR_PACKET_MAX rays from (0, 0, -30) toward +z,
   directions spread over `w` in x and y. */
static void s_tile(arpr_packet *p, float w) {
  int i;
  for (i = 0; i < ARPR_PACKET_MAX; i++) {
    float o[3] = { 0, 0, -30 }, d[3];
    d[0] = w * (float)(i % 16) / 16.0f; d[1] = w * (float)(i / 16) / 16.0f; d[2] = 1;
    pk_ray(p, i, o, d, 0, INFINITY);
  }
  p->count = ARPR_PACKET_MAX;
}

/* AUTO's box tests on a camera tile of a fine sphere (2 x 240 x 120
   triangles of radius 1 at distance 30: about 0.03 across, the rays 0.05
   apart) against PACKET's, with the same answers in every mode. */
static void s_auto_fine(arpr_packet *p) {
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_stats a, b;
  static arpr_packet g;
  int i, hits = 0;
  gen_sphere(&m, 0.4f, 0.4f, 0, 1.0f, 240, 120);
  s = tm_scene(&m, NULL);
  CHECK(s != NULL);
  if (!s) { tm_free(&m); return; }
  s_tile(p, 0.025f);
  CHECK(check_modes(s, p, "auto rule: camera tile, fine sphere", NULL) == 0);
  g = *p;
  CHECK(arpr_intersect(s, &g, ARPR_MODE_SINGLE, NULL) == ARPR_OK);
  for (i = 0; i < g.count; i++) hits += g.tri[i] != ARPR_NO_HIT;
  CHECKF(hits > g.count / 2, "fine sphere: %d of %d rays hit", hits, g.count);
  if (arpr_stats_enabled()) {
    s_stats_of(s, p, ARPR_MODE_AUTO, &a);
    s_stats_of(s, p, ARPR_MODE_PACKET, &b);
    CHECKF(a.rays == b.rays && a.box_tests < b.box_tests, "fine sphere: AUTO %llu box tests, PACKET %llu",
           (unsigned long long)a.box_tests, (unsigned long long)b.box_tests);
    printf("  fine sphere tile: %d hits; box tests AUTO %llu, PACKET %llu\n", hits,
           (unsigned long long)a.box_tests, (unsigned long long)b.box_tests);
  }
  arpr_scene_destroy(s);
  tm_free(&m);
}

/* 1 when AUTO traced packet p as a camera tile: PACKET's interval tests
   (SINGLE and SIMD make none). (Its box tests may exceed PACKET's: a node
   where the tile goes on is tested with every later group, where PACKET
   stops at the first hit; with 16 lanes they did on this soup.) */
static int s_auto_tile_seen(const arpr_scene *s, const arpr_packet *p) {
  arpr_stats a, b;
  s_stats_of(s, p, ARPR_MODE_AUTO, &a);
  s_stats_of(s, p, ARPR_MODE_PACKET, &b);
  printf("  tile: AUTO %llu interval and %llu box tests, PACKET %llu and %llu\n",
         (unsigned long long)a.interval_tests, (unsigned long long)a.box_tests,
         (unsigned long long)b.interval_tests, (unsigned long long)b.box_tests);
  return a.rays == b.rays && a.rays > 0 && a.interval_tests > 0 && b.interval_tests > 0;
}

void test_stream_auto_rule(void) {
  /* packets of 16 rays or more that are no camera tile: SIMD with 16 lanes, else SINGLE */
  const arpr_mode big = arpr_simd_width() >= 16 ? ARPR_MODE_SIMD : ARPR_MODE_SINGLE;
  tmesh m = { 0 };
  rng r = { 1103 };
  arpr_packet *p = pk_new();
  arpr_scene *s;
  int i;
  s_auto_fine(p);
  gen_soup(&m, &r, 2000, -10, 10, 0.6f);
  s = tm_scene(&m, NULL);
  CHECK(s != NULL);
  if (!s) { free(p); tm_free(&m); return; }
  s_tile(p, 0.05f);
  CHECK(check_modes(s, p, "auto rule: camera tile", NULL) == 0);
  if (!arpr_stats_enabled()) { printf("  (the choices need ARPR_STATS to be seen)\n"); goto done; }
  CHECKF(s_auto_tile_seen(s, p), "camera tile: AUTO did not trace it as a tile");
  for (i = 0; i < ARPR_PACKET_MAX; i++) p->dx[i] -= 0.025f; /* the same tile across the plane x = 0 */
  CHECK(check_modes(s, p, "auto rule: camera tile across x = 0", NULL) == 0);
  CHECKF(s_auto_tile_seen(s, p), "camera tile across x = 0: AUTO did not trace it as a tile");
  { /* one ray apart (the last: every window of the test sees it) makes no tile */
    float keep = p->dx[ARPR_PACKET_MAX - 1];
    p->dx[ARPR_PACKET_MAX - 1] = -1;
    CHECKF(s_auto_is(s, p, big), "tile with its last direction apart: AUTO did not trace as %s", arpr_mode_name(big));
    p->dx[ARPR_PACKET_MAX - 1] = keep;
    p->ox[ARPR_PACKET_MAX - 1] = 5;
    CHECKF(s_auto_is(s, p, big), "tile with its last origin apart: AUTO did not trace as %s", arpr_mode_name(big));
    p->ox[ARPR_PACKET_MAX - 1] = 0;
    p->count = 250; /* a count W does not divide: the last window overlaps */
    keep = p->dx[249];
    p->dx[249] = -1;
    CHECKF(s_auto_is(s, p, big), "250 rays, the last apart: AUTO did not trace as %s", arpr_mode_name(big));
    p->dx[249] = keep;
    p->count = ARPR_PACKET_MAX;
  }
  p->count = 10;
  CHECKF(s_auto_is(s, p, ARPR_MODE_SINGLE), "10 rays: AUTO did not trace as SINGLE");
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < ARPR_PACKET_MAX; i++) p->ox[i] = (float)(i % 7) - 3.0f; /* origins apart: shadow-like */
  CHECKF(s_auto_is(s, p, big), "coherent directions, origins apart: AUTO did not trace as %s", arpr_mode_name(big));
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_INCOHERENT, &m, 0);
  CHECKF(s_auto_is(s, p, big), "incoherent packet: AUTO did not trace as %s", arpr_mode_name(big));
  for (i = 0; i < ARPR_PACKET_MAX; i++) { p->ox[i] = p->oy[i] = 0; p->oz[i] = -30; } /* one origin, directions apart */
  CHECKF(s_auto_is(s, p, big), "one origin, incoherent directions: AUTO did not trace as %s", arpr_mode_name(big));
done:
  { /* a stream of camera tiles: sorting leaves them in the caller's order; the answers are the same */
    size_t n = 16 * ARPR_PACKET_MAX, k;
    arpr_ray *q = (arpr_ray *)malloc(n * sizeof *q);
    arpr_hit *h = (arpr_hit *)malloc(n * sizeof *h), h1;
    long bad = 0, hits = 0;
    int mode, sort;
    for (k = 0; k < n; k++) {
      size_t t = k / ARPR_PACKET_MAX, px = (t % 4) * 16 + k % 16, py = (t / 4) * 16 + (k % ARPR_PACKET_MAX) / 16;
      q[k].org[0] = 0; q[k].org[1] = 0; q[k].org[2] = -30;
      q[k].dir[0] = -0.3f + 0.6f * (float)px / 64.0f; q[k].dir[1] = -0.3f + 0.6f * (float)py / 64.0f; q[k].dir[2] = 1;
      q[k].tmin = 0; q[k].tmax = INFINITY;
    }
    for (mode = 0; mode < 2; mode++)
      for (sort = 0; sort < 2; sort++) {
        arpr_trace_options o = arpr_trace_options_default();
        o.stream_sort = sort;
        CHECK(arpr_intersect_stream(s, q, h, n, mode ? ARPR_MODE_AUTO : ARPR_MODE_ADAPTIVE, &o, NULL) == ARPR_OK);
        for (k = 0; k < n; k++) {
          hits += arpr_intersect1(s, &q[k], &h1);
          bad += !same_hit(&h1, &h[k]);
        }
      }
    CHECKF(bad == 0 && hits > 0, "camera-tile stream: %ld answers differ, %ld hits", bad, hits);
    free(q); free(h);
  }
  arpr_scene_destroy(s);
  free(p);
  tm_free(&m);
}

/* ---- the stack of the stream calls and of tracers ---- */
/* As tests/test_core.c measures arpr_intersect1: two threads on painted
   stacks, one trivial, one tracing streams in every mode; the difference of
   their high-water marks is the calls' stack. Their packet and its working
   copy live in the heap: the stack holds only the traversal's own state
   (the packet calls need about 40 KB, section 3 of arpr.h). */
#if defined(__SANITIZE_ADDRESS__)
#define S_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define S_ASAN 1
#endif
#endif
#ifndef S_ASAN
#define S_ASAN 0
#endif
#define S_STACK (128 * 1024)
#define S_STACK_LIMIT (16 * 1024)
typedef struct s_job {
  const arpr_scene *s; const arpr_ray *rays; arpr_hit *h; uint8_t *o; size_t n;
  int trace;              /* 0: nothing, 1: the streams, 2: packets through tracer t */
  arpr_tracer *t; arpr_packet *pk; /* (heap) */
  long hits;
} s_job;
/* The rays in packets of up to ARPR_PACKET_MAX through the tracer, every mode. */
static void s_run_tracer(s_job *j) {
  int mode, occ, k;
  size_t a, i;
  for (mode = 0; mode < ARPR_MODE_COUNT; mode++)
    for (occ = 0; occ < 2; occ++)
      for (a = 0; a < j->n; a += ARPR_PACKET_MAX) {
        arpr_packet *p = j->pk;
        p->count = (int)(j->n - a < ARPR_PACKET_MAX ? j->n - a : ARPR_PACKET_MAX);
        for (k = 0; k < p->count; k++) {
          const arpr_ray *q = &j->rays[a + (size_t)k];
          arpr_packet_set_ray(p, k, q->org, q->dir, q->tmin, q->tmax);
        }
        if (occ) CHECK(arpr_tracer_occluded(j->t, j->s, p, (arpr_mode)mode, NULL, NULL) == ARPR_OK);
        else CHECK(arpr_tracer_intersect(j->t, j->s, p, (arpr_mode)mode, NULL, NULL) == ARPR_OK);
        for (i = 0; i < (size_t)p->count; i++) j->hits += occ ? p->occluded[i] : p->tri[i] != ARPR_NO_HIT;
      }
}
static void *s_run(void *arg) {
  s_job *j = (s_job *)arg;
  int mode;
  size_t i;
  if (!j->trace) return NULL;
  if (j->trace == 2) { s_run_tracer(j); return NULL; }
  for (mode = 0; mode < ARPR_MODE_COUNT; mode++) {
    CHECK(arpr_intersect_stream(j->s, j->rays, j->h, j->n, (arpr_mode)mode, NULL, NULL) == ARPR_OK);
    CHECK(arpr_occluded_stream(j->s, j->rays, j->o, j->n, (arpr_mode)mode, NULL, NULL) == ARPR_OK);
    for (i = 0; i < j->n; i++) j->hits += (j->h[i].tri != ARPR_NO_HIT) + j->o[i];
  }
  return NULL;
}
static size_t s_stack_used(s_job *j) {
  unsigned char *stack = (unsigned char *)malloc(S_STACK);
  pthread_attr_t at;
  pthread_t th;
  size_t i;
  if (!stack) return 0;
  memset(stack, 0xA5, S_STACK);
  CHECK(pthread_attr_init(&at) == 0);
  CHECK(pthread_attr_setstack(&at, stack, S_STACK) == 0);
  CHECK(pthread_create(&th, &at, s_run, j) == 0);
  CHECK(pthread_join(th, NULL) == 0);
  pthread_attr_destroy(&at);
  for (i = 0; i < S_STACK && stack[i] == 0xA5; i++) {}
  free(stack);
  return S_STACK - i;
}

void test_stream_stack(void) {
  tmesh m = { 0 };
  rng r = { 1104 };
  arpr_packet *p = pk_new();
  s_job j;
  size_t base, used, n = 1000;
  arpr_ray *q = (arpr_ray *)malloc(n * sizeof *q);
  arpr_hit *h = (arpr_hit *)malloc(n * sizeof *h);
  uint8_t *o = (uint8_t *)malloc(n);
  arpr_scene *s;
  if (S_ASAN) { free(p); free(q); free(h); free(o); SKIP("the sanitizer's frames are larger"); }
  gen_soup(&m, &r, 3000, -1, 1, 0.2f);
  gen_sphere(&m, 0, 0, 0, 0.5f, 40, 20);
  s_rays(q, n, &r, &m, p);
  s = tm_scene(&m, NULL);
  CHECK(s != NULL);
  if (s) {
    memset(&j, 0, sizeof j);
    j.s = s; j.rays = q; j.h = h; j.o = o; j.n = n;
    base = s_stack_used(&j);
    j.trace = 1;
    used = s_stack_used(&j);
    printf("  %d lanes: the stream calls (every mode) use %zu bytes of stack (%zu - %zu), %ld hits\n",
           arpr_simd_width(), used - base, used, base, j.hits);
    CHECKF(j.hits > 0, "no ray hit: the case did not happen");
    CHECKF(used > base && used - base < S_STACK_LIMIT, "%zu bytes", used - base);
    /* packets through a tracer: their working set in the tracer, so the
       same bound (arpr_intersect_ex's frames are about 40-50 KB) */
    j.hits = 0;
    j.trace = 2;
    j.pk = p;
    CHECK(arpr_tracer_create(&j.t, NULL) == ARPR_OK);
    if (j.t) {
      used = s_stack_used(&j);
      printf("  %d lanes: packets through a tracer (every mode) use %zu bytes of stack (%zu - %zu), %ld hits\n",
             arpr_simd_width(), used - base, used, base, j.hits);
      CHECKF(j.hits > 0, "tracer: no ray hit: the case did not happen");
      CHECKF(used > base && used - base < S_STACK_LIMIT, "tracer: %zu bytes", used - base);
      arpr_tracer_destroy(j.t);
    }
    arpr_scene_destroy(s);
  }
  tm_free(&m);
  free(p); free(q); free(h); free(o);
}
