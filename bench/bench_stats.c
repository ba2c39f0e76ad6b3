/* bench_stats.c - the bench's counting build: a private copy of arpr.h
   with ARPR_STATS, used for Table 4 and the figures only (the counters
   cost time, so nothing is timed through this unit). */
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#ifndef ARPR_STATS
#error "bench_stats.c must be compiled with -DARPR_STATS"
#endif
#if defined(__GNUC__) || defined(__clang__)
/* ARPR_STATIC leaves the functions this unit does not call unused */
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

typedef struct bs_ctx {
  arpr_scene *scene;
  arpr_packet pk;
} bs_ctx;

void *bs_open(const bench_mesh *m, char *err, size_t errsize) {
  bs_ctx *c = (bs_ctx *)malloc(sizeof *c);
  arpr_status st;
  arpr_scene_options so;
  if (!c) { snprintf(err, errsize, "out of memory"); return NULL; }
  memset(&so, 0, sizeof so);
  so.branching = m->branching;
  st = arpr_scene_create(&c->scene, m->positions, m->vertex_count, m->indices, m->triangle_count, &so);
  if (st != ARPR_OK) {
    snprintf(err, errsize, "counting build: %s", arpr_status_string(st));
    free(c);
    return NULL;
  }
  return c;
}

void bs_close(void *h) {
  bs_ctx *c = (bs_ctx *)h;
  if (!c) return;
  arpr_scene_destroy(c->scene);
  free(c);
}

int bs_stats_enabled(void) { return arpr_stats_enabled(); }

long bs_trace(void *h, const bench_rays *r, arpr_mode mode, const arpr_trace_options *opt,
              arpr_stats *stats) {
  bs_ctx *c = (bs_ctx *)h;
  arpr_packet *p = &c->pk;
  size_t k;
  long bad = 0;
  arpr_stats_reset(stats);
  for (k = 0; k < r->npk; k++) {
    size_t f = r->pk_first[k], n = r->pk_count[k], i;
    arpr_status st;
    p->count = (int)n;
    memcpy(p->ox, r->ox + f, n * sizeof(float)); memcpy(p->oy, r->oy + f, n * sizeof(float));
    memcpy(p->oz, r->oz + f, n * sizeof(float)); memcpy(p->dx, r->dx + f, n * sizeof(float));
    memcpy(p->dy, r->dy + f, n * sizeof(float)); memcpy(p->dz, r->dz + f, n * sizeof(float));
    memcpy(p->tmin, r->tmin + f, n * sizeof(float)); memcpy(p->tmax, r->tmax + f, n * sizeof(float));
    if (r->pk_occl[k]) {
      st = arpr_occluded_ex(c->scene, p, mode, opt, stats);
      if (st != ARPR_OK) return -1;
      for (i = 0; i < n; i++) bad += (p->occluded[i] != 0) != (r->ref_occ[f + i] != 0);
    } else {
      st = arpr_intersect_ex(c->scene, p, mode, opt, stats);
      if (st != ARPR_OK) return -1;
      for (i = 0; i < n; i++) {
        uint32_t tb;
        memcpy(&tb, &p->tmax[i], 4);
        bad += p->tri[i] != r->ref_tri[f + i] || tb != r->ref_t[f + i];
      }
    }
  }
  return bad;
}
