/* bench/instances.c - the cost of two-level scenes (make bench-instances).

   A mesh is instanced N times (a grid of rotated, scaled copies) and the
   same copies are transformed (in double) and merged into one plain scene.
   The same rays - camera tiles (primary), diffuse bounces off the primary
   hits (incoherent, 256-ray packets in pixel order) and shadow rays to a
   point light (arpr_occluded) - are traced through both, in every mode and
   with the one-ray API; Mrays/s (best of --repeats) and the ratio instanced
   / merged. Before any timing the instance scene's answers of every mode
   are checked against its SINGLE answers (bit for bit), and the hits of the
   two scenes are compared (they agree but for rays at the copies' edges).
   Also timed: arpr_scene_create_instances and arpr_scene_update_instances
   for N and for 1024 instances of the shipped cornell box.

   Usage: instances [--scenes-dir DIR] [--res N] [--repeats N] */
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


static uint64_t rng_s = 0x1234567;
static float frand(void) {
  rng_s = rng_s * 6364136223846793005ull + 1442695040888963407ull;
  return (float)(rng_s >> 40) / 16777216.0f;
}

/* Instance i of an n-grid: rotation about y, scale, translation by cells. */
static void grid_xform(float m[12], int i, int side, float cell) {
  double a = 0.7 * i + 0.3, s = 0.8 + 0.1 * (i % 4), c = cos(a) * s, sn = sin(a) * s;
  memset(m, 0, 12 * sizeof(float));
  m[0] = (float)c; m[2] = (float)sn; m[5] = (float)s; m[8] = (float)-sn; m[10] = (float)c;
  m[3] = cell * (float)(i % side); m[7] = 0; m[11] = cell * (float)(i / side);
}

typedef struct world {
  obj_mesh mesh;
  arpr_scene *base, *inst, *merged;
  arpr_instance in[1024];
  int n;
  float lo[3], hi[3];
} world;

static int world_make(world *w, const char *path, int n) {
  char err[256];
  float *pos;
  uint32_t *ix, i, v;
  int j, k, side = (int)ceil(sqrt((double)n));
  float ext = 0, cell;
  arpr_scene_info info;
  memset(w, 0, sizeof *w);
  if (obj_load(path, &w->mesh, err, sizeof err) != 0) { fprintf(stderr, "instances: %s\n", err); return 0; }
  if (arpr_scene_create(&w->base, w->mesh.positions, w->mesh.vertex_count, w->mesh.indices,
                        w->mesh.triangle_count, NULL) != ARPR_OK) return 0;
  arpr_scene_get_info(w->base, &info);
  for (k = 0; k < 3; k++) ext = fmaxf(ext, info.bounds_max[k] - info.bounds_min[k]);
  cell = 1.2f * ext;
  w->n = n;
  pos = (float *)malloc(sizeof(float) * 3 * w->mesh.vertex_count * (size_t)n);
  ix = (uint32_t *)malloc(sizeof(uint32_t) * 3 * w->mesh.triangle_count * (size_t)n);
  for (j = 0; j < n; j++) {
    float *m = w->in[j].transform;
    grid_xform(m, j, side, cell);
    w->in[j].scene = w->base; w->in[j].mask = 1; w->in[j].id = (uint32_t)j;
    for (v = 0; v < w->mesh.vertex_count; v++) {
      const float *p = w->mesh.positions + 3 * v;
      for (k = 0; k < 3; k++)
        pos[3 * ((size_t)j * w->mesh.vertex_count + v) + k] =
            (float)((double)m[4 * k] * p[0] + (double)m[4 * k + 1] * p[1] + (double)m[4 * k + 2] * p[2] + m[4 * k + 3]);
    }
    for (i = 0; i < 3 * w->mesh.triangle_count; i++)
      ix[(size_t)j * 3 * w->mesh.triangle_count + i] = w->mesh.indices[i] + (uint32_t)j * w->mesh.vertex_count;
  }
  if (arpr_scene_create_instances(&w->inst, w->in, (uint32_t)n, NULL) != ARPR_OK ||
      arpr_scene_create(&w->merged, pos, w->mesh.vertex_count * (uint32_t)n, ix, w->mesh.triangle_count * (uint32_t)n,
                        NULL) != ARPR_OK)
    return 0;
  free(pos); free(ix);
  arpr_scene_get_info(w->inst, &info);
  for (k = 0; k < 3; k++) { w->lo[k] = info.bounds_min[k]; w->hi[k] = info.bounds_max[k]; }
  return 1;
}

static void world_free(world *w) {
  arpr_scene_destroy(w->inst); arpr_scene_destroy(w->merged); arpr_scene_destroy(w->base);
  obj_free(&w->mesh);
}

/* The ray sets: packets of rays (SoA packets as traced). */
typedef struct rayset { arpr_packet *pk; int npk; int occl; long rays; } rayset;

static void set_ray(arpr_packet *p, int i, const float o[3], const float d[3], float tmax) {
  arpr_packet_set_ray(p, i, o, d, 0.0f, tmax);
}

/* Camera tiles of res x res looking down at the grid from above a corner. */
static void make_primary(rayset *s, const world *w, int res) {
  float eye[3], at[3], f[3], rt[3], up[3], l;
  int tiles = (res / 16) * (res / 16), t, i, k;
  for (k = 0; k < 3; k++) at[k] = 0.5f * (w->lo[k] + w->hi[k]);
  eye[0] = w->lo[0] - 0.2f * (w->hi[0] - w->lo[0]); eye[2] = w->lo[2] - 0.2f * (w->hi[2] - w->lo[2]);
  eye[1] = w->hi[1] + 0.6f * (w->hi[0] - w->lo[0]);
  for (k = 0; k < 3; k++) f[k] = at[k] - eye[k];
  l = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (k = 0; k < 3; k++) f[k] /= l;
  rt[0] = -f[2]; rt[1] = 0; rt[2] = f[0];
  l = sqrtf(rt[0] * rt[0] + rt[2] * rt[2]); rt[0] /= l; rt[2] /= l;
  up[0] = rt[1] * f[2] - rt[2] * f[1]; up[1] = rt[2] * f[0] - rt[0] * f[2]; up[2] = rt[0] * f[1] - rt[1] * f[0];
  s->pk = (arpr_packet *)calloc((size_t)tiles, sizeof(arpr_packet));
  s->npk = tiles; s->occl = 0; s->rays = (long)tiles * 256;
  for (t = 0; t < tiles; t++) {
    int tx = t % (res / 16), ty = t / (res / 16);
    for (i = 0; i < 256; i++) {
      float x = ((float)(tx * 16 + i % 16) + 0.5f) / (float)res * 2 - 1;
      float y = ((float)(ty * 16 + i / 16) + 0.5f) / (float)res * 2 - 1, d[3];
      for (k = 0; k < 3; k++) d[k] = f[k] + 0.6f * (x * rt[k] - y * up[k]);
      set_ray(&s->pk[t], i, eye, d, INFINITY);
    }
    s->pk[t].count = 256;
  }
}

/* From the primary hits (traced on scene s): bounces (random directions)
   or shadow rays to a light above the grid; packets of 256 in order. */
static void make_secondary(rayset *out, const rayset *prim, const world *w, int shadow) {
  arpr_packet p;
  int t, i, k, n = 0;
  float light[3];
  light[0] = 0.5f * (w->lo[0] + w->hi[0]); light[2] = 0.5f * (w->lo[2] + w->hi[2]);
  light[1] = w->hi[1] + (w->hi[0] - w->lo[0]);
  out->pk = (arpr_packet *)calloc((size_t)prim->npk, sizeof(arpr_packet));
  out->npk = 0; out->occl = shadow; out->rays = 0;
  for (t = 0; t < prim->npk; t++) {
    p = prim->pk[t];
    arpr_intersect(w->inst, &p, ARPR_MODE_ADAPTIVE, NULL);
    for (i = 0; i < p.count; i++) {
      float o[3], d[3], dir[3];
      if (p.tri[i] == ARPR_NO_HIT) continue;
      dir[0] = p.dx[i]; dir[1] = p.dy[i]; dir[2] = p.dz[i];
      if (shadow) for (k = 0; k < 3; k++) d[k] = 0; /* set below */
      else do { for (k = 0; k < 3; k++) d[k] = frand() * 2 - 1; } while (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 1);
      for (k = 0; k < 3; k++) o[k] = (k == 0 ? p.ox[i] : k == 1 ? p.oy[i] : p.oz[i]) + p.tmax[i] * dir[k];
      if (shadow) for (k = 0; k < 3; k++) d[k] = light[k] - o[k];
      arpr_instance_hit_origin(&w->in[p.inst[i]], p.tri[i], p.u[i], p.v[i], d, o);
      set_ray(&out->pk[out->npk], n, o, d, shadow ? 1.0f : INFINITY);
      if (++n == 256) { out->pk[out->npk++].count = n; out->rays += n; n = 0; }
    }
  }
  if (n) { out->pk[out->npk++].count = n; out->rays += n; }
}

static const arpr_mode modes[6] = { ARPR_MODE_SINGLE, ARPR_MODE_SIMD, ARPR_MODE_PACKET, ARPR_MODE_ADAPTIVE,
                                    ARPR_MODE_EXACT, ARPR_MODE_AUTO };

/* Seconds of the best of `rep` passes over the set; mode -1: arpr_intersect1. */
static double time_set(const arpr_scene *s, const rayset *rs, int mode, int rep, long *hits) {
  static arpr_packet p;
  double best = 1e30;
  int r, t, i;
  for (r = 0; r < rep; r++) {
    double t0 = bench_now();
    long h = 0;
    for (t = 0; t < rs->npk; t++) {
      const arpr_packet *in = &rs->pk[t];
      if (mode < 0) {
        for (i = 0; i < in->count; i++) {
          arpr_ray q;
          arpr_hit hh;
          q.org[0] = in->ox[i]; q.org[1] = in->oy[i]; q.org[2] = in->oz[i];
          q.dir[0] = in->dx[i]; q.dir[1] = in->dy[i]; q.dir[2] = in->dz[i];
          q.tmin = in->tmin[i]; q.tmax = in->tmax[i]; q.mask = 0;
          h += rs->occl ? arpr_occluded1(s, &q) : arpr_intersect1(s, &q, &hh);
        }
        continue;
      }
      memcpy(&p, in, sizeof p);
      if (rs->occl) arpr_occluded(s, &p, modes[mode], NULL); else arpr_intersect(s, &p, modes[mode], NULL);
      for (i = 0; i < p.count; i++) h += rs->occl ? p.occluded[i] : p.tri[i] != ARPR_NO_HIT;
    }
    best = fmin(best, bench_now() - t0);
    *hits = h;
  }
  return best;
}

/* Every mode's answers on the instance scene equal its SINGLE answers. */
static long check_modes(const world *w, const rayset *rs) {
  static arpr_packet a, b;
  long bad = 0;
  int t, i, m;
  for (t = 0; t < rs->npk; t++)
    for (m = 1; m < 6; m++) {
      a = rs->pk[t]; b = rs->pk[t];
      if (rs->occl) { arpr_occluded(w->inst, &a, ARPR_MODE_SINGLE, NULL); arpr_occluded(w->inst, &b, modes[m], NULL); }
      else { arpr_intersect(w->inst, &a, ARPR_MODE_SINGLE, NULL); arpr_intersect(w->inst, &b, modes[m], NULL); }
      for (i = 0; i < a.count; i++)
        bad += rs->occl ? a.occluded[i] != b.occluded[i]
                        : a.tri[i] != b.tri[i] || a.inst[i] != b.inst[i] || memcmp(&a.tmax[i], &b.tmax[i], 4) != 0;
    }
  return bad;
}

static void bench_world(const char *label, const char *path, int n, int res, int rep) {
  static const char *setname[3] = { "primary", "diffuse bounce", "shadow" };
  world *w = (world *)calloc(1, sizeof(world));
  rayset rs[3];
  arpr_scene_info ii, mi;
  int k, m;
  double t0, tc, tu;
  memset(&ii, 0, sizeof ii);
  memset(&mi, 0, sizeof mi);
  if (!world_make(w, path, n)) { printf("%s: could not load %s\n", label, path); free(w); return; }
  arpr_scene_get_info(w->inst, &ii);
  arpr_scene_get_info(w->merged, &mi);
  t0 = bench_now();
  for (k = 0; k < 20; k++) { arpr_scene *s; arpr_scene_create_instances(&s, w->in, (uint32_t)n, NULL); arpr_scene_destroy(s); }
  tc = (bench_now() - t0) / 20;
  t0 = bench_now();
  for (k = 0; k < 20; k++) arpr_scene_update_instances(w->inst, w->in, (uint32_t)n);
  tu = (bench_now() - t0) / 20;
  printf("\n### %s: %d instances of %u triangles (%u triangles merged)\n\n", label, n, w->mesh.triangle_count,
         mi.triangle_count);
  printf("memory: instance scene %.1f KB + the instanced scene %.1f MB; merged scene %.1f MB. "
         "create_instances %.1f us, update_instances %.1f us; merged build %.0f ms\n\n",
         ii.bytes / 1024.0, (double)w->base->info.bytes / 1048576.0, mi.bytes / 1048576.0, tc * 1e6, tu * 1e6,
         mi.build_seconds * 1e3);
  make_primary(&rs[0], w, res);
  make_secondary(&rs[1], &rs[0], w, 0);
  make_secondary(&rs[2], &rs[0], w, 1);
  for (k = 0; k < 3; k++) {
    long bad = check_modes(w, &rs[k]), hi, hm;
    time_set(w->inst, &rs[k], 3, 1, &hi);
    time_set(w->merged, &rs[k], 3, 1, &hm);
    printf("%s rays: %ld, mode mismatches on the instance scene: %ld; hits instanced %ld, merged %ld\n\n",
           setname[k], rs[k].rays, bad, hi, hm);
    printf("| mode | instanced Mrays/s | merged Mrays/s | instanced / merged |\n|---|---:|---:|---:|\n");
    for (m = -1; m < 6; m++) {
      long h;
      double a = time_set(w->inst, &rs[k], m, rep, &h), b = time_set(w->merged, &rs[k], m, rep, &h);
      printf("| %s | %.2f | %.2f | %.2f |\n", m < 0 ? (rs[k].occl ? "arpr_occluded1" : "arpr_intersect1")
                                                 : arpr_mode_name(modes[m]),
             rs[k].rays / a / 1e6, rs[k].rays / b / 1e6, b / a);
      fflush(stdout);
    }
    printf("\n");
    free(rs[k].pk);
  }
  world_free(w);
  free(w);
}

int main(int argc, char **argv) {
  const char *dir = "../shared/scenes";
  char path[512];
  int res = 256, rep = 3, i;
  for (i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--scenes-dir") && i + 1 < argc) dir = argv[++i];
    else if (!strcmp(argv[i], "--res") && i + 1 < argc) res = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--repeats") && i + 1 < argc) rep = atoi(argv[++i]);
  }
  res = res < 16 ? 16 : res / 16 * 16;
  printf("## Instance overhead (%dx%d rays, best of %d, %d-lane back end)\n", res, res, rep, arpr_simd_width());
  snprintf(path, sizeof path, "%s/bunny/bunny.obj", dir);
  bench_world("bunny x 16", path, 16, res, rep);
  bench_world("cornell x 64 (shipped)", "scenes/cornell.obj", 64, res, rep);
  {
    world *w = (world *)calloc(1, sizeof(world));
    double t0;
    int k;
    if (world_make(w, "scenes/cornell.obj", 1024)) {
      t0 = bench_now();
      for (k = 0; k < 20; k++) arpr_scene_update_instances(w->inst, w->in, 1024);
      printf("update_instances of 1024 instances: %.1f us\n", (bench_now() - t0) / 20 * 1e6);
    }
    world_free(w);
    free(w);
  }
  return 0;
}
