/* bench/big_scene.c - optional tool (not part of make test): builds a scene
   of N triangles (default 10,000,000: a jittered height-field grid plus a
   random soup) and reports build time, the scene's memory (arpr_scene_info
   bytes) and the process's peak RSS, then traces a few packets against it.
     build/big_scene [triangles]      (`make bench-big`) */
#define _POSIX_C_SOURCE 200809L
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "timing.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

static double peak_mb(void) {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return (double)ru.ru_maxrss / 1024.0; /* Linux: kilobytes */
}
static uint64_t g_s = 88172645463325252ull;
static float frand(void) {
  g_s ^= g_s << 13; g_s ^= g_s >> 7; g_s ^= g_s << 17;
  return (float)(g_s >> 40) / 16777216.0f;
}

int main(int argc, char **argv) {
  long want = argc > 1 ? atol(argv[1]) : 10000000L;
  long side = (long)sqrt((double)want / 4.0), nt, nv, i, j, k;
  float *pos;
  uint32_t *ix;
  arpr_scene *s;
  arpr_scene_info in;
  arpr_status st;
  static arpr_packet p;
  double t0, tb, tt;
  long hits = 0, rays = 0;
  if (want < 8 || side < 2) { fprintf(stderr, "usage: %s [triangles >= 8]\n", argv[0]); return 2; }
  /* half the triangles in a (side+1)^2 grid, the rest a soup */
  nt = want;
  nv = (side + 1) * (side + 1) + 3 * (nt - 2 * side * side);
  pos = (float *)malloc(sizeof(float) * 3 * (size_t)nv);
  ix = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (size_t)nt);
  if (!pos || !ix) { fprintf(stderr, "out of memory\n"); return 1; }
  for (j = 0, k = 0; j <= side; j++)
    for (i = 0; i <= side; i++, k++) {
      pos[3 * k] = (float)i; pos[3 * k + 2] = (float)j;
      pos[3 * k + 1] = 2.0f * sinf(0.01f * (float)i) * cosf(0.013f * (float)j) + 0.2f * frand();
    }
  for (j = 0, k = 0; j < side; j++)
    for (i = 0; i < side; i++) {
      uint32_t a = (uint32_t)(j * (side + 1) + i), b = a + 1, d = a + (uint32_t)(side + 1), c = d + 1;
      ix[3 * k] = a; ix[3 * k + 1] = b; ix[3 * k + 2] = c; k++;
      ix[3 * k] = a; ix[3 * k + 1] = c; ix[3 * k + 2] = d; k++;
    }
  for (i = (side + 1) * (side + 1); k < nt; k++) {
    float cx = frand() * (float)side, cy = 5 + 20 * frand(), cz = frand() * (float)side;
    for (j = 0; j < 3; j++, i++) {
      pos[3 * i] = cx + frand() - 0.5f; pos[3 * i + 1] = cy + frand() - 0.5f; pos[3 * i + 2] = cz + frand() - 0.5f;
      ix[3 * k + j] = (uint32_t)i;
    }
  }
  printf("big_scene: %ld triangles, %ld vertices (input arrays %.0f MB), peak RSS before build %.0f MB\n", nt, nv,
         (12.0 * (double)nv + 12.0 * (double)nt) / 1048576.0, peak_mb());
  t0 = bench_now();
  st = arpr_scene_create(&s, pos, (uint32_t)nv, ix, (uint32_t)nt, NULL);
  tb = bench_now() - t0;
  if (st != ARPR_OK) { fprintf(stderr, "arpr_scene_create: %s\n", arpr_status_string(st)); return 1; }
  memset(&in, 0, sizeof in);
  arpr_scene_get_info(s, &in);
  printf("build: %.2f s (%.2f M triangles/s); scene %.0f MB (%.1f bytes/triangle), %u nodes, depth %u, SAH %.1f;"
         " validate %s; peak RSS %.0f MB\n", tb, (double)nt / tb / 1e6, (double)in.bytes / 1048576.0,
         in.bytes_per_triangle, in.node_count, in.max_depth, in.sah_cost,
         arpr_scene_validate(s) == ARPR_OK ? "ok" : "FAILED", peak_mb());
  free(pos); free(ix);
  t0 = bench_now();
  for (k = 0; k < 64; k++) {
    p.count = ARPR_PACKET_MAX;
    for (i = 0; i < p.count; i++) {
      p.ox[i] = (float)side * frand(); p.oy[i] = 40; p.oz[i] = (float)side * frand();
      p.dx[i] = frand() - 0.5f; p.dy[i] = -1; p.dz[i] = frand() - 0.5f;
      p.tmin[i] = 0; p.tmax[i] = INFINITY;
    }
    arpr_intersect(s, &p, ARPR_MODE_ADAPTIVE, NULL);
    for (i = 0; i < p.count; i++) hits += p.tri[i] != ARPR_NO_HIT;
    rays += p.count;
  }
  tt = bench_now() - t0;
  printf("trace: %ld rays, %ld hits, %.2f Mrays/s\n", rays, hits, (double)rays / tt / 1e6);
  arpr_scene_destroy(s);
  return hits > 0 ? 0 : 1;
}
