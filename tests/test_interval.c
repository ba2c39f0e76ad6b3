/* tests/test_interval.c - the interval-arithmetic ray and the mechanisms of
   the packet modes.

   This file expands a private copy of the implementation (ARPR_STATIC), so
   it can call the internal interval tests directly:
   - conservativeness: over many random packets and boxes, at magnitudes
     from 1e-6 to 1e6, with mixed octants and zero direction components,
     the all-miss test never rejects a box that a ray of the packet hits
     (checked in double precision), with loose and with tight intervals;
     the all-hit test's wrong claims are counted and must be rare;
   - mechanisms (ARPR_STATS builds): the all-hit test fires on coherent
     primary packets; threshold 0 never reorders; threshold 1 without the
     switch to SIMD counts exactly what EXACT counts; on incoherent rays
     EXACT makes the fewest box tests of the packet modes and ADAPTIVE far
     fewer reorder moves than EXACT. */
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "harness.h"
#include "util.h"
#include "obj.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Does the segment [t0, t1] of the ray meet the closed box? In double. */
static int box_hit_double(const float lo[3], const float hi[3], const float o[3], const float d[3],
                          double t0, double t1) {
  int k;
  for (k = 0; k < 3; k++) {
    double a, b;
    if (d[k] == 0) {
      if (o[k] < lo[k] || o[k] > hi[k]) return 0;
      continue;
    }
    a = ((double)lo[k] - o[k]) / d[k];
    b = ((double)hi[k] - o[k]) / d[k];
    if (a > b) { double t = a; a = b; b = t; }
    if (a > t0) t0 = a;
    if (b < t1) t1 = b;
  }
  return t0 <= t1;
}

typedef struct ia_counts {
  long boxes, misses, miss_wrong, hits, hit_wrong;
} ia_counts;

static float pow10f_(float e) { return (float)pow(10.0, (double)e); }

/* the shape of the last packet made, for boxes along its path */
typedef struct bundle { float o[3], dir[3], spread, s; } bundle;

/* A packet of n rays at scale s around c: coherent or all eight octants,
   some direction components exactly +0 or -0. */
static void fill_packet(arpr_packet *p, rng *r, int n, float s, const float c[3], bundle *bu) {
  float spread = s * pow10f_(rng_range(r, -3, 0)), base[3];
  int coherent = rng_int(r, 2), i, k;
  rng_dir(r, base);
  for (k = 0; k < 3; k++) { bu->o[k] = c[k] - 3 * s * base[k]; bu->dir[k] = base[k]; }
  bu->spread = spread;
  bu->s = s;
  p->count = n;
  for (i = 0; i < n; i++) {
    float o[3], d[3];
    for (k = 0; k < 3; k++) o[k] = c[k] + spread * rng_range(r, -1, 1) - 3 * s * base[k];
    if (coherent) {
      for (k = 0; k < 3; k++) d[k] = base[k] + 0.05f * rng_range(r, -1, 1);
    } else {
      rng_dir(r, d);
    }
    if (rng_int(r, 8) == 0) d[rng_int(r, 3)] = rng_int(r, 2) ? 0.0f : -0.0f;
    pk_ray(p, i, o, d, 0.0f, rng_int(r, 3) ? INFINITY : s * rng_range(r, 0.5f, 8));
  }
}

/* Random boxes: anywhere in the region, or on the bundle's path with
   extents around the bundle's width (where all-hit, all-miss and the
   borderline cases between them happen). */
static void random_box(rng *r, float s, const float c[3], const bundle *bu, float lo[3], float hi[3]) {
  int k, along = bu && rng_int(r, 3) != 0;
  float t = rng_range(r, 0.5f, 6) * (bu ? bu->s : s);
  for (k = 0; k < 3; k++) {
    float m, e;
    if (along) {
      m = bu->o[k] + t * bu->dir[k] + bu->spread * rng_range(r, -3, 3);
      e = bu->spread * pow10f_(rng_range(r, -1, 1.5f));
    } else {
      m = c[k] + s * rng_range(r, -2, 2);
      e = s * pow10f_(rng_range(r, -3, 0.3f));
    }
    lo[k] = m - e;
    hi[k] = m + e;
  }
}

/* Every claim of the interval ray I over rays [0, n) of r checked in double
   against box (lo, hi) with each ray's own [tmin, tmax]. */
static void check_box(const arpr__ia *I, const arpr__rays *r, const arpr_packet *p, const float lo[3],
                      const float hi[3], ia_counts *c) {
  arpr__node node;
  int i, k, miss, hit;
  memset(&node, 0, sizeof node);
  for (k = 0; k < 3; k++) { node.lo[k] = lo[k]; node.hi[k] = hi[k]; }
  miss = arpr__ia_all_miss(I, &node);
  hit = arpr__ia_all_hit(I, &node);
  c->boxes++;
  c->misses += miss;
  c->hits += hit;
  CHECKF(!(miss && hit), "all-miss and all-hit both claimed");
  for (i = 0; i < r->n && (miss || hit); i++) {
    int slot = r->idx[i];
    float o[3], d[3];
    int h;
    o[0] = p->ox[slot]; o[1] = p->oy[slot]; o[2] = p->oz[slot];
    d[0] = p->dx[slot]; d[1] = p->dy[slot]; d[2] = p->dz[slot];
    h = box_hit_double(lo, hi, o, d, p->tmin[slot], p->tmax[slot]);
    if (miss && h) {
      if (c->miss_wrong++ < 3)
        printf("  all-miss rejected a box ray %d hits: o=(%a,%a,%a) d=(%a,%a,%a) box (%a,%a,%a)-(%a,%a,%a)\n", slot,
               o[0], o[1], o[2], d[0], d[1], d[2], lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
      break;
    }
    if (hit && !h) { c->hit_wrong++; break; }
  }
}

/* A scene of one triangle spanning the region sets the magnitudes the
   rays' slack and pad are derived from. */
static arpr_scene *region_scene(float s, const float c[3]) {
  float pos[9];
  uint32_t idx[3] = { 0, 1, 2 };
  arpr_scene *sc = NULL;
  int k;
  for (k = 0; k < 3; k++) { pos[k] = c[k] - 4 * s; pos[3 + k] = c[k] + 4 * s; pos[6 + k] = c[k]; }
  pos[6] += 4 * s;
  CHECK(arpr_scene_create(&sc, pos, 3, idx, 1, NULL) == ARPR_OK);
  return sc;
}

/* Tight intervals: the rays that hit a parent box, their origins moved to
   its entry; child boxes inside the parent. */
static void check_tight(rng *r, arpr__rays *rays, const arpr_packet *p, float s, const float c[3],
                        ia_counts *cnt) {
  static float tnear[ARPR__N + ARPR__W];
  arpr__node parent;
  arpr__ia I;
  int i, j = 0, k, b;
  memset(&parent, 0, sizeof parent);
  random_box(r, 2 * s, c, NULL, parent.lo, parent.hi);
  for (i = 0; i < rays->n; i++) {
    float tn;
    arpr__ray1 q;
    arpr__ray1_get(rays, i, &q);
    if (arpr__box1(&parent, &q, &tn)) {
      if (i != j) arpr__ray_swap(rays, i, j);
      tnear[j++] = tn;
    }
  }
  if (j == 0) return;
  arpr__ia_compute(&I, rays, tnear, 0, j);
  {
    int n = rays->n;
    rays->n = j;
    for (b = 0; b < 20; b++) {
      float lo[3], hi[3];
      for (k = 0; k < 3; k++) {
        float a = rng_range(r, parent.lo[k], parent.hi[k]), e = rng_range(r, parent.lo[k], parent.hi[k]);
        lo[k] = a < e ? a : e;
        hi[k] = a < e ? e : a;
      }
      check_box(&I, rays, p, lo, hi, cnt);
    }
    rays->n = n;
  }
}

void test_interval_conservative(void) {
  static arpr__rays rays;
  arpr_packet *p = pk_new();
  rng r = { 4242 };
  ia_counts loose = { 0, 0, 0, 0, 0 }, tight = { 0, 0, 0, 0, 0 };
  int it, b, packets = scaled(25000, 2000);
  for (it = 0; it < packets; it++) {
    float s = pow10f_(rng_range(&r, -6, 6)), c[3];
    bundle bu;
    arpr_scene *sc;
    arpr__ia I;
    int k;
    for (k = 0; k < 3; k++) c[k] = s * rng_range(&r, -3, 3);
    sc = region_scene(s, c);
    if (!sc) break;
    fill_packet(p, &r, 8 + rng_int(&r, ARPR_PACKET_MAX - 7), s, c, &bu);
    arpr__rays_load(&rays, sc, p, 0, NULL);
    if (rays.n > 0) {
      arpr__ia_compute(&I, &rays, NULL, 0, rays.n);
      for (b = 0; b < 40; b++) {
        float lo[3], hi[3];
        random_box(&r, s, c, &bu, lo, hi);
        check_box(&I, &rays, p, lo, hi, &loose);
      }
      check_tight(&r, &rays, p, s, c, &tight);
    }
    arpr_scene_destroy(sc);
  }
  printf("  loose: %ld boxes, all-miss %ld (wrong %ld), all-hit %ld (wrong %ld)\n", loose.boxes, loose.misses,
         loose.miss_wrong, loose.hits, loose.hit_wrong);
  printf("  tight: %ld boxes, all-miss %ld (wrong %ld), all-hit %ld (wrong %ld)\n", tight.boxes, tight.misses,
         tight.miss_wrong, tight.hits, tight.hit_wrong);
  CHECKF(loose.miss_wrong == 0 && tight.miss_wrong == 0, "all-miss rejected hit boxes: %ld loose, %ld tight",
         loose.miss_wrong, tight.miss_wrong);
  /* the tests must fire, or this checks nothing */
  CHECKF(loose.misses > loose.boxes / 500 && loose.hits > loose.boxes / 500 && tight.misses > 0 && tight.hits > 0,
         "interval tests rarely fire: loose %ld/%ld, tight %ld/%ld", loose.misses, loose.hits, tight.misses,
         tight.hits);
  CHECKF(loose.hit_wrong * 100 <= loose.hits && tight.hit_wrong * 100 <= tight.hits,
         "all-hit wrong too often: %ld of %ld loose, %ld of %ld tight", loose.hit_wrong, loose.hits, tight.hit_wrong,
         tight.hits);
  free(p);
}

/* ---- mechanisms, from the counters ---- */

typedef struct workload {
  obj_mesh mesh;
  arpr_scene *scene;
  arpr_packet *primary, *bounce; /* arrays of packets */
  int nprimary, nbounce;
} workload;

/* primary packets: 16x16 pixel tiles of the scene's camera; bounce
   packets: 256 rays from random points of random triangles, random
   directions on the side of the normal they leave from */
static int workload_load(workload *w, rng *r) {
  char err[256];
  float eye[3], at[3], fw[3], up[3] = { 0, 1, 0 }, rt[3], u[3], len;
  int t, i, k;
  memset(w, 0, sizeof *w);
  if (obj_load("scenes/atrium.obj", &w->mesh, err, sizeof err) != 0) {
    CHECKF(0, "%s", err);
    return 0;
  }
  CHECK(arpr_scene_create(&w->scene, w->mesh.positions, w->mesh.vertex_count, w->mesh.indices,
                          w->mesh.triangle_count, NULL) == ARPR_OK);
  if (!w->scene || !w->mesh.has_camera) return 0;
  for (k = 0; k < 3; k++) { eye[k] = w->mesh.camera[k]; at[k] = w->mesh.camera[3 + k]; fw[k] = at[k] - eye[k]; }
  len = sqrtf(fw[0] * fw[0] + fw[1] * fw[1] + fw[2] * fw[2]);
  for (k = 0; k < 3; k++) fw[k] /= len;
  rt[0] = fw[1] * up[2] - fw[2] * up[1]; rt[1] = fw[2] * up[0] - fw[0] * up[2]; rt[2] = fw[0] * up[1] - fw[1] * up[0];
  u[0] = rt[1] * fw[2] - rt[2] * fw[1]; u[1] = rt[2] * fw[0] - rt[0] * fw[2]; u[2] = rt[0] * fw[1] - rt[1] * fw[0];
  w->nprimary = scaled(24, 8);
  w->nbounce = scaled(24, 8);
  w->primary = (arpr_packet *)malloc(sizeof(arpr_packet) * (size_t)w->nprimary);
  w->bounce = (arpr_packet *)malloc(sizeof(arpr_packet) * (size_t)w->nbounce);
  if (!w->primary || !w->bounce) return 0;
  for (t = 0; t < w->nprimary; t++) { /* tiles of a 128x96 image */
    arpr_packet *p = &w->primary[t];
    int tx = t % 8, ty = t / 8;
    p->count = 256;
    for (i = 0; i < 256; i++) {
      float x = ((float)(tx * 16 + i % 16) + 0.5f) / 128 * 2 - 1, y = 1 - ((float)(ty * 16 + i / 16) + 0.5f) / 96 * 2;
      float d[3];
      for (k = 0; k < 3; k++) d[k] = fw[k] + 0.6f * (x * 1.333f * rt[k] + y * u[k]);
      pk_ray(p, i, eye, d, 0.0f, INFINITY);
    }
  }
  for (t = 0; t < w->nbounce; t++) {
    arpr_packet *p = &w->bounce[t];
    p->count = 256;
    for (i = 0; i < 256; i++) {
      uint32_t tri = (uint32_t)rng_int(r, (int)w->mesh.triangle_count);
      float v0[3], v1[3], v2[3], n[3], o[3], q[3], d[3], a = rng_f01(r), b = rng_f01(r);
      if (a + b > 1) { a = 1 - a; b = 1 - b; }
      arpr_scene_get_triangle(w->scene, tri, v0, v1, v2);
      arpr_scene_get_normal(w->scene, tri, n);
      for (k = 0; k < 3; k++) q[k] = v0[k] + a * (v1[k] - v0[k]) + b * (v2[k] - v0[k]);
      rng_dir(r, d);
      if (d[0] * n[0] + d[1] * n[1] + d[2] * n[2] < 0)
        for (k = 0; k < 3; k++) n[k] = -n[k];
      arpr_offset_origin(q, n, o);
      pk_ray(p, i, o, d, 0.0f, INFINITY);
    }
  }
  return 1;
}

static void workload_free(workload *w) {
  arpr_scene_destroy(w->scene);
  obj_free(&w->mesh);
  free(w->primary);
  free(w->bounce);
}

/* counters of tracing every packet of the set with mode and options */
static arpr_stats run(const workload *w, int bounce, arpr_mode mode, const arpr_trace_options *o) {
  static arpr_packet q;
  arpr_stats st;
  int t, n = bounce ? w->nbounce : w->nprimary;
  arpr_stats_reset(&st);
  for (t = 0; t < n; t++) {
    q = bounce ? w->bounce[t] : w->primary[t];
    CHECK(arpr_intersect_ex(w->scene, &q, mode, o, &st) == ARPR_OK);
  }
  return st;
}

void test_interval_mechanisms(void) {
  workload w;
  rng r = { 77 };
  arpr_trace_options def = arpr_trace_options_default(), o;
  arpr_stats a, b, ex, pk;
  if (!arpr_stats_enabled()) SKIP("needs ARPR_STATS");
  def.hybrid = 0; /* the packet mechanisms (the hybrid traces bounce packets ray by ray) */
  if (!workload_load(&w, &r)) { workload_free(&w); return; }
  /* the all-hit test fires on coherent primary packets */
  a = run(&w, 0, ARPR_MODE_ADAPTIVE, &def);
  printf("  primary adaptive: all-hit %llu of %llu, all-miss %llu of %llu\n", (unsigned long long)a.allhit_success,
         (unsigned long long)a.allhit_tests, (unsigned long long)a.allmiss_success, (unsigned long long)a.allmiss_tests);
  CHECKF(a.allhit_success > 0 && a.allhit_success * 20 > a.allhit_tests, "all-hit fires on %llu of %llu tests",
         (unsigned long long)a.allhit_success, (unsigned long long)a.allhit_tests);
  /* threshold 0 never reorders */
  o = def;
  o.reorder_threshold = 0;
  b = run(&w, 1, ARPR_MODE_ADAPTIVE, &o);
  CHECKF(b.reorder_moves == 0 && b.compactions == 0, "threshold 0: %llu moves", (unsigned long long)b.reorder_moves);
  /* threshold 1 without the switch to SIMD is EXACT */
  o = def;
  o.reorder_threshold = 1;
  o.switch_to_simd = 0;
  a = run(&w, 1, ARPR_MODE_ADAPTIVE, &o);
  ex = run(&w, 1, ARPR_MODE_EXACT, &def);
  CHECKF(a.box_tests == ex.box_tests && a.reorder_moves == ex.reorder_moves && a.compactions == ex.compactions,
         "threshold 1: box %llu moves %llu, exact box %llu moves %llu", (unsigned long long)a.box_tests,
         (unsigned long long)a.reorder_moves, (unsigned long long)ex.box_tests, (unsigned long long)ex.reorder_moves);
  /* incoherent rays: EXACT tests the fewest boxes; ADAPTIVE moves far fewer rays (both on the binary
     tree: the hybrid continuation's wide tree tests fewer boxes than any binary traversal) */
  o = def;
  o.hybrid = 0;
  a = run(&w, 1, ARPR_MODE_ADAPTIVE, &o);
  pk = run(&w, 1, ARPR_MODE_PACKET, &def);
  printf("  bounce box tests/ray: packet %.2f adaptive %.2f exact %.2f; moves/ray adaptive %.2f exact %.2f\n",
         (double)pk.box_tests / (double)pk.rays, (double)a.box_tests / (double)a.rays,
         (double)ex.box_tests / (double)ex.rays, (double)a.reorder_moves / (double)a.rays,
         (double)ex.reorder_moves / (double)ex.rays);
  CHECKF(ex.box_tests <= a.box_tests && ex.box_tests <= pk.box_tests, "exact %llu box tests, adaptive %llu, packet %llu",
         (unsigned long long)ex.box_tests, (unsigned long long)a.box_tests, (unsigned long long)pk.box_tests);
  CHECKF(a.reorder_moves * 10 < ex.reorder_moves * 8, "adaptive moves %llu, exact %llu",
         (unsigned long long)a.reorder_moves, (unsigned long long)ex.reorder_moves);
  workload_free(&w);
}
