/* bench_big.c - the bench's packet-size build: a private copy of arpr.h
   with ARPR_PACKET_MAX = 4096, tracing the captured rays re-grouped into
   packets of 16..4096 rays. workloads.h renders 16x16 tiles only (its
   wl_config has no tile size), so the rays of one kind (primary, shadow of
   depth d, bounce d) are concatenated in capture order (tile by tile, and
   within a tile in pixel order) and chopped into packets of N. */
#define _POSIX_C_SOURCE 200809L
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#undef ARPR_PACKET_MAX
#define ARPR_PACKET_MAX 4096
#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include "arpr.h"
#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic pop
#endif
#include "bench.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct bb_ctx {
  arpr_scene *scene;
  arpr_packet pk;
  /* regrouped copy */
  size_t n, npk;
  float *a[8]; /* ox oy oz dx dy dz tmin tmax */
  uint32_t *ref_tri, *ref_t;
  uint8_t *ref_occ;
  uint32_t *pk_first, *pk_count;
  uint8_t *pk_occl;
} bb_ctx;

static double bb__now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void bb__free_groups(bb_ctx *c) {
  int i;
  for (i = 0; i < 8; i++) { free(c->a[i]); c->a[i] = NULL; }
  free(c->ref_tri); free(c->ref_t); free(c->ref_occ);
  free(c->pk_first); free(c->pk_count); free(c->pk_occl);
  c->ref_tri = c->ref_t = NULL; c->ref_occ = NULL;
  c->pk_first = c->pk_count = NULL; c->pk_occl = NULL;
  c->n = c->npk = 0;
}

void *bb_open(const bench_mesh *m, char *err, size_t errsize) {
  bb_ctx *c = (bb_ctx *)calloc(1, sizeof *c);
  arpr_status st;
  arpr_scene_options so;
  if (!c) { snprintf(err, errsize, "out of memory"); return NULL; }
  memset(&so, 0, sizeof so);
  so.branching = m->branching;
  st = arpr_scene_create(&c->scene, m->positions, m->vertex_count, m->indices, m->triangle_count, &so);
  if (st != ARPR_OK) {
    snprintf(err, errsize, "packet-size build: %s", arpr_status_string(st));
    free(c);
    return NULL;
  }
  return c;
}

void bb_close(void *h) {
  bb_ctx *c = (bb_ctx *)h;
  if (!c) return;
  bb__free_groups(c);
  arpr_scene_destroy(c->scene);
  free(c);
}

size_t bb_packets(void *h) { return ((bb_ctx *)h)->npk; }

int bb_regroup(void *h, const bench_rays *r, int size) {
  bb_ctx *c = (bb_ctx *)h;
  const float *src[8];
  size_t k, o = 0, maxpk;
  int cls, i;
  if (size < 1 || size > ARPR_PACKET_MAX) return -1;
  bb__free_groups(c);
  src[0] = r->ox; src[1] = r->oy; src[2] = r->oz; src[3] = r->dx;
  src[4] = r->dy; src[5] = r->dz; src[6] = r->tmin; src[7] = r->tmax;
  maxpk = r->n / (size_t)size + 2 * 256 + r->npk; /* generous: one tail per class */
  for (i = 0; i < 8; i++) c->a[i] = (float *)malloc(r->n * sizeof(float) + 1);
  c->ref_tri = (uint32_t *)malloc(r->n * 4 + 1);
  c->ref_t = (uint32_t *)malloc(r->n * 4 + 1);
  c->ref_occ = (uint8_t *)malloc(r->n + 1);
  c->pk_first = (uint32_t *)malloc(maxpk * 4);
  c->pk_count = (uint32_t *)malloc(maxpk * 4);
  c->pk_occl = (uint8_t *)malloc(maxpk);
  for (i = 0; i < 8; i++) if (!c->a[i]) return -1;
  if (!c->ref_tri || !c->ref_t || !c->ref_occ || !c->pk_first || !c->pk_count || !c->pk_occl)
    return -1;
  for (cls = 0; cls < 256; cls++) {
    size_t start = o;
    int occl = 0, any = 0;
    for (k = 0; k < r->npk; k++) {
      size_t f = r->pk_first[k], n = r->pk_count[k];
      if (r->pk_class[k] != cls) continue;
      any = 1;
      occl = r->pk_occl[k];
      for (i = 0; i < 8; i++) memcpy(c->a[i] + o, src[i] + f, n * sizeof(float));
      memcpy(c->ref_tri + o, r->ref_tri + f, n * 4);
      memcpy(c->ref_t + o, r->ref_t + f, n * 4);
      memcpy(c->ref_occ + o, r->ref_occ + f, n);
      o += n;
    }
    if (!any) continue;
    for (k = start; k < o; k += (size_t)size) {
      if (c->npk >= maxpk) return -1;
      c->pk_first[c->npk] = (uint32_t)k;
      c->pk_count[c->npk] = (uint32_t)(o - k < (size_t)size ? o - k : (size_t)size);
      c->pk_occl[c->npk] = (uint8_t)occl;
      c->npk++;
    }
  }
  c->n = o;
  return o == r->n ? 0 : -1;
}

static int bb__trace(bb_ctx *c, size_t k, arpr_mode mode) {
  arpr_packet *p = &c->pk;
  size_t f = c->pk_first[k], n = c->pk_count[k];
  p->count = (int)n;
  memcpy(p->ox, c->a[0] + f, n * sizeof(float)); memcpy(p->oy, c->a[1] + f, n * sizeof(float));
  memcpy(p->oz, c->a[2] + f, n * sizeof(float)); memcpy(p->dx, c->a[3] + f, n * sizeof(float));
  memcpy(p->dy, c->a[4] + f, n * sizeof(float)); memcpy(p->dz, c->a[5] + f, n * sizeof(float));
  memcpy(p->tmin, c->a[6] + f, n * sizeof(float)); memcpy(p->tmax, c->a[7] + f, n * sizeof(float));
  if (c->pk_occl[k]) return arpr_occluded(c->scene, p, mode, NULL) == ARPR_OK ? 0 : -1;
  return arpr_intersect(c->scene, p, mode, NULL) == ARPR_OK ? 0 : -1;
}

long bb_check(void *h, arpr_mode mode) {
  bb_ctx *c = (bb_ctx *)h;
  size_t k, i;
  long bad = 0;
  for (k = 0; k < c->npk; k++) {
    size_t f = c->pk_first[k], n = c->pk_count[k];
    if (bb__trace(c, k, mode)) return -1;
    for (i = 0; i < n; i++) {
      if (c->pk_occl[k]) bad += (c->pk.occluded[i] != 0) != (c->ref_occ[f + i] != 0);
      else {
        uint32_t tb;
        memcpy(&tb, &c->pk.tmax[i], 4);
        bad += c->pk.tri[i] != c->ref_tri[f + i] || tb != c->ref_t[f + i];
      }
    }
  }
  return bad;
}

double bb_time(void *h, arpr_mode mode) {
  bb_ctx *c = (bb_ctx *)h;
  size_t k;
  double t0 = bb__now();
  for (k = 0; k < c->npk; k++)
    if (bb__trace(c, k, mode)) return -1.0;
  return bb__now() - t0;
}
