/* bench/bench_refit.c - moving objects (issue 12): arpr_scene_refit against
   a rebuild, and the trace speed of a refitted tree against a rebuilt one.

     build/bench_refit [--scenes-dir DIR] [--scenes sponza,conference] [--res WxH] [--repeats N]

   For each scene (read in place from the scenes directory, never copied;
   the shipped atrium when the directory has neither) and each motion:
     jitter   every vertex moved by up to 0.01% of the scene's extent (a frame
              of a deforming animation),
     object   one object, a contiguous 5% of the vertex array (an OBJ group),
              moved by 30% of the extent,
     warp     every vertex moved by up to 20% of the extent along a smooth
              field (sines of the coordinates): the whole scene deformed,
   it times arpr_scene_create of the moved positions (rebuild) and
   arpr_scene_refit of a scene built on the original ones (median of
   --repeats), checks that both trees give the same answers bit for bit on
   the rays below, then times both (arpr_intersect_stream, AUTO and SINGLE)
   on the same rays: WxH primary rays from the scene's camera plus one
   cosine-distributed diffuse bounce from each primary hit. Markdown on
   stdout (bench/REFIT.md holds a run). */
#define _POSIX_C_SOURCE 200809L
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "timing.h"
#include "obj.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>



typedef struct rscene { const char *name, *file; float camera[7]; } rscene;
static const rscene defs[] = {
  { "sponza", "sponza/sponza.obj", { -13.0f, 2.0f, 0.0f, 17.0f, 4.5f, 0.0f, 65.0f } },
  { "conference", "conference/conference.obj", { 1550.0f, 400.0f, 550.0f, 200.0f, 100.0f, -500.0f, 60.0f } },
  { "atrium", "scenes/atrium.obj", { 0, 0, 0, 0, 0, 0, 0 } },
};

static uint32_t hash(uint32_t x) {
  x ^= x >> 16; x *= 0x7FEB352Du; x ^= x >> 15; x *= 0x846CA68Bu; x ^= x >> 16;
  return x;
}
static float h01(uint32_t a, uint32_t b) { return (float)(hash(a * 0x9E3779B9u ^ hash(b)) >> 8) * (1.0f / 16777216.0f); }

static void bounds(const float *p, uint32_t nv, float lo[3], float hi[3]) {
  uint32_t i;
  int k;
  for (k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
  for (i = 0; i < nv; i++)
    for (k = 0; k < 3; k++) {
      if (p[3 * i + k] < lo[k]) lo[k] = p[3 * i + k];
      if (p[3 * i + k] > hi[k]) hi[k] = p[3 * i + k];
    }
}

/* the motions of the header comment */
static void move(const float *orig, float *out, uint32_t nv, int motion) {
  float lo[3], hi[3], ext[3];
  uint32_t i, first = nv / 3, last = first + nv / 20;
  int k;
  bounds(orig, nv, lo, hi);
  for (k = 0; k < 3; k++) ext[k] = hi[k] - lo[k];
  for (i = 0; i < nv; i++)
    for (k = 0; k < 3; k++) {
      const float *v = orig + 3 * i;
      float d = 0;
      if (motion == 0) d = 0.0001f * ext[k] * (2 * h01(i, (uint32_t)k) - 1);
      else if (motion == 1) d = i >= first && i < last ? 0.3f * ext[k] * (k == 1 ? 0.3f : 1.0f) : 0;
      else d = 0.2f * ext[k] * sinf(6.2831853f * (v[(k + 1) % 3] - lo[(k + 1) % 3]) / (ext[(k + 1) % 3] + 1e-30f));
      out[3 * i + k] = v[k] + d;
    }
}

static void camera_rays(const float *cam, const float lo[3], const float hi[3], int w, int h, arpr_ray *r) {
  float eye[3], at[3], f[3], u[3], rt[3], up[3] = { 0, 1, 0 }, l, t;
  int x, y, k;
  if (cam[6] > 0) for (k = 0; k < 3; k++) { eye[k] = cam[k]; at[k] = cam[3 + k]; }
  else for (k = 0; k < 3; k++) { at[k] = 0.5f * (lo[k] + hi[k]); eye[k] = at[k] + (k == 2 ? 1.2f : 0.2f) * (hi[k] - lo[k]); }
  for (k = 0; k < 3; k++) f[k] = at[k] - eye[k];
  l = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (k = 0; k < 3; k++) f[k] /= l;
  rt[0] = f[1] * up[2] - f[2] * up[1]; rt[1] = f[2] * up[0] - f[0] * up[2]; rt[2] = f[0] * up[1] - f[1] * up[0];
  l = sqrtf(rt[0] * rt[0] + rt[1] * rt[1] + rt[2] * rt[2]);
  for (k = 0; k < 3; k++) rt[k] /= l;
  u[0] = rt[1] * f[2] - rt[2] * f[1]; u[1] = rt[2] * f[0] - rt[0] * f[2]; u[2] = rt[0] * f[1] - rt[1] * f[0];
  t = tanf(0.5f * (cam[6] > 0 ? cam[6] : 60.0f) * 3.14159265f / 180.0f);
  for (y = 0; y < h; y++)
    for (x = 0; x < w; x++) {
      arpr_ray *q = &r[(size_t)y * w + x];
      float sx = (2 * (x + 0.5f) / w - 1) * t, sy = (1 - 2 * (y + 0.5f) / h) * t;
      for (k = 0; k < 3; k++) { q->org[k] = eye[k]; q->dir[k] = f[k] + sx * rt[k] + sy * u[k]; }
      q->tmin = 0; q->tmax = INFINITY; q->mask = 0;
    }
}

/* a cosine-distributed bounce from each primary hit (misses: a copy of the primary ray) */
static void bounce_rays(const arpr_scene *s, const arpr_ray *prim, const arpr_hit *h, size_t n, arpr_ray *out) {
  size_t i;
  for (i = 0; i < n; i++) {
    float nrm[3], a, b, d[3], t1[3], t2[3], l;
    int k;
    out[i] = prim[i];
    if (h[i].tri == ARPR_NO_HIT || arpr_scene_get_normal(s, h[i].tri, nrm) != ARPR_OK) continue;
    if (nrm[0] * prim[i].dir[0] + nrm[1] * prim[i].dir[1] + nrm[2] * prim[i].dir[2] > 0)
      for (k = 0; k < 3; k++) nrm[k] = -nrm[k];
    if (fabsf(nrm[0]) > 0.5f) { t1[0] = nrm[1]; t1[1] = -nrm[0]; t1[2] = 0; }
    else { t1[0] = 0; t1[1] = nrm[2]; t1[2] = -nrm[1]; }
    l = sqrtf(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
    for (k = 0; k < 3; k++) t1[k] /= l;
    t2[0] = nrm[1] * t1[2] - nrm[2] * t1[1]; t2[1] = nrm[2] * t1[0] - nrm[0] * t1[2]; t2[2] = nrm[0] * t1[1] - nrm[1] * t1[0];
    a = 6.2831853f * h01((uint32_t)i, 1); b = h01((uint32_t)i, 2);
    for (k = 0; k < 3; k++) d[k] = sqrtf(b) * (cosf(a) * t1[k] + sinf(a) * t2[k]) + sqrtf(1 - b) * nrm[k];
    if (arpr_hit_origin(s, h[i].tri, h[i].u, h[i].v, d, out[i].org) != ARPR_OK) continue;
    for (k = 0; k < 3; k++) out[i].dir[k] = d[k];
  }
}

/* Mrays/s of the stream call in mode m (median of reps) */
static double trace_speed(const arpr_scene *s, const arpr_ray *r, arpr_hit *h, size_t n, arpr_mode m, int reps) {
  double t[16];
  int i;
  for (i = 0; i < reps; i++) {
    double t0 = bench_now();
    arpr_intersect_stream(s, r, h, n, m, NULL, NULL);
    t[i] = bench_now() - t0;
  }
  return (double)n / bench_median(t, reps) * 1e-6;
}

static int same_hits(const arpr_hit *a, const arpr_hit *b, size_t n) {
  size_t i;
  for (i = 0; i < n; i++)
    if (a[i].tri != b[i].tri || memcmp(&a[i].t, &b[i].t, sizeof(float)) || memcmp(&a[i].u, &b[i].u, sizeof(float)) ||
        memcmp(&a[i].v, &b[i].v, sizeof(float)) || a[i].front != b[i].front)
      return 0;
  return 1;
}

static const char *const motion_names[3] = { "jitter", "object", "warp" };

static int run_scene(const rscene *d, const char *path, int w, int hgt, int reps) {
  obj_mesh om;
  char err[512];
  float *moved, lo[3], hi[3];
  size_t n = (size_t)w * hgt, i;
  arpr_ray *prim, *rays;
  arpr_hit *h, *h2;
  arpr_scene_info info;
  int motion, k;
  memset(&om, 0, sizeof om);
  if (obj_load(path, &om, err, sizeof err) != 0) { fprintf(stderr, "bench_refit: %s\n", err); return 0; }
  moved = (float *)malloc(sizeof(float) * 3 * om.vertex_count);
  prim = (arpr_ray *)malloc(sizeof(arpr_ray) * n);
  rays = (arpr_ray *)malloc(sizeof(arpr_ray) * 2 * n);
  h = (arpr_hit *)malloc(sizeof(arpr_hit) * 2 * n);
  h2 = (arpr_hit *)malloc(sizeof(arpr_hit) * 2 * n);
  bounds(om.positions, om.vertex_count, lo, hi);
  camera_rays(d->camera, lo, hi, w, hgt, prim);
  printf("\n### %s (%u triangles, %u vertices; %s)\n\n", d->name, om.triangle_count, om.vertex_count, path);
  printf("| motion | rebuild s | refit s | rebuild/refit | AUTO Mrays/s rebuilt | refitted | SINGLE Mrays/s rebuilt | "
         "refitted | SAH rebuilt | refitted |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (motion = 0; motion < 3; motion++) {
    double tb[16], tr[16], sah_b, sah_r, ab, ar, sb, sr;
    arpr_scene *fresh = NULL, *fit = NULL;
    move(om.positions, moved, om.vertex_count, motion);
    for (k = 0; k < reps; k++) {
      double t0 = bench_now();
      arpr_scene_destroy(fresh);
      arpr_scene_create(&fresh, moved, om.vertex_count, om.indices, om.triangle_count, NULL);
      tb[k] = bench_now() - t0;
      arpr_scene_destroy(fit);
      arpr_scene_create(&fit, om.positions, om.vertex_count, om.indices, om.triangle_count, NULL);
      t0 = bench_now();
      arpr_scene_refit(fit, moved);
      tr[k] = bench_now() - t0;
    }
    if (!fresh || !fit) { fprintf(stderr, "bench_refit: build failed\n"); return 0; }
    arpr_intersect_stream(fresh, prim, h, n, ARPR_MODE_AUTO, NULL, NULL);
    memcpy(rays, prim, sizeof(arpr_ray) * n);
    bounce_rays(fresh, prim, h, n, rays + n);
    arpr_intersect_stream(fresh, rays, h, 2 * n, ARPR_MODE_AUTO, NULL, NULL);
    arpr_intersect_stream(fit, rays, h2, 2 * n, ARPR_MODE_AUTO, NULL, NULL);
    if (!same_hits(h, h2, 2 * n)) { printf("**%s: the refitted tree's answers differ**\n", motion_names[motion]); return 0; }
    arpr_intersect_stream(fit, rays, h2, 2 * n, ARPR_MODE_SINGLE, NULL, NULL);
    if (!same_hits(h, h2, 2 * n)) { printf("**%s: SINGLE differs**\n", motion_names[motion]); return 0; }
    for (i = 0, k = 0; i < 2 * n; i++) k += h[i].tri != ARPR_NO_HIT;
    ab = trace_speed(fresh, rays, h, 2 * n, ARPR_MODE_AUTO, reps);
    ar = trace_speed(fit, rays, h2, 2 * n, ARPR_MODE_AUTO, reps);
    sb = trace_speed(fresh, rays, h, 2 * n, ARPR_MODE_SINGLE, reps);
    sr = trace_speed(fit, rays, h2, 2 * n, ARPR_MODE_SINGLE, reps);
    arpr_scene_get_info(fresh, &info); sah_b = info.sah_cost;
    arpr_scene_get_info(fit, &info); sah_r = info.sah_cost;
    {
      double mb = bench_median(tb, reps), mr = bench_median(tr, reps);
      printf("| %s | %.3f | %.4f | %.0fx | %.2f | %.2f (%+.0f%%) | %.2f | %.2f (%+.0f%%) | %.1f | %.1f |\n",
             motion_names[motion], mb, mr, mb / mr, ab, ar, 100 * (ar / ab - 1), sb, sr, 100 * (sr / sb - 1), sah_b,
             sah_r);
    }
    fprintf(stderr, "bench_refit: %s %s done (%d of %lu rays hit; answers equal)\n", d->name, motion_names[motion], k,
            (unsigned long)(2 * n));
    arpr_scene_destroy(fresh);
    arpr_scene_destroy(fit);
  }
  free(moved); free(prim); free(rays); free(h); free(h2);
  obj_free(&om);
  return 1;
}

int main(int argc, char **argv) {
  const char *dir = "../shared/scenes", *list = "sponza,conference";
  int w = 512, h = 512, reps = 3, i, done = 0;
  for (i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--scenes-dir") && i + 1 < argc) dir = argv[++i];
    else if (!strcmp(argv[i], "--scenes") && i + 1 < argc) list = argv[++i];
    else if (!strcmp(argv[i], "--res") && i + 1 < argc) { if (sscanf(argv[++i], "%dx%d", &w, &h) != 2) return 2; }
    else if (!strcmp(argv[i], "--repeats") && i + 1 < argc) reps = atoi(argv[++i]);
    else { fprintf(stderr, "usage: %s [--scenes-dir DIR] [--scenes a,b] [--res WxH] [--repeats N]\n", argv[0]); return 2; }
  }
  if (reps < 1) reps = 1;
  if (reps > 16) reps = 16;
  printf("## Refit against rebuild (bench/bench_refit.c)\n\n%d lanes, %dx%d primary rays + one diffuse bounce each, "
         "median of %d; arpr_intersect_stream with default options.\n", arpr_simd_width(), w, h, reps);
  for (i = 0; i < (int)(sizeof defs / sizeof defs[0]) - 1; i++) {
    char path[1024];
    FILE *f;
    if (!strstr(list, defs[i].name)) continue;
    snprintf(path, sizeof path, "%s/%s", dir, defs[i].file);
    if (!(f = fopen(path, "rb"))) { fprintf(stderr, "bench_refit: no %s\n", path); continue; }
    fclose(f);
    done += run_scene(&defs[i], path, w, h, reps);
  }
  if (!done) done = run_scene(&defs[2], defs[2].file, w, h, reps);
  return done ? 0 : 1;
}
