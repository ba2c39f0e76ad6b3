/* capture.h - records every packet of a workloads.h render (the exact rays,
   through wl_config.hook) and traces them again. Include after arpr.h,
   obj.h, workloads.h and bench.h; everything is static, prefix cap_. */
#ifndef BENCH_CAPTURE_H
#define BENCH_CAPTURE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "timing.h" /* bench_now */

#if defined(__GNUC__) || defined(__clang__)
#define CAP__FN static __attribute__((unused))
#else
#define CAP__FN static
#endif

CAP__FN void *cap__grow(void *p, size_t n, size_t size) {
  void *q = realloc(p, n * size);
  if (!q) { fprintf(stderr, "bench: out of memory (%zu x %zu bytes)\n", n, size); exit(1); }
  return q;
}

CAP__FN void cap_free(bench_rays *r) {
  free(r->ox); free(r->oy); free(r->oz); free(r->dx); free(r->dy); free(r->dz);
  free(r->tmin); free(r->tmax);
  free(r->pk_first); free(r->pk_count); free(r->pk_kind); free(r->pk_occl); free(r->pk_class);
  free(r->ref_tri); free(r->ref_t); free(r->ref_occ);
  memset(r, 0, sizeof *r);
}

typedef struct cap_state {
  bench_rays *r;
  int depth; /* bounce depth of the tile's current rays (threads = 1) */
} cap_state;

/* wl_hook_fn */
CAP__FN void cap_hook(void *user, int kind, const arpr_packet *p, int occlusion) {
  cap_state *s = (cap_state *)user;
  bench_rays *r = s->r;
  size_t n = (size_t)p->count, f = r->n;
  if (kind == WL_KIND_PRIMARY) s->depth = 0;
  else if (kind >= WL_KIND_BOUNCE(1)) s->depth = kind - WL_KIND_BOUNCE(1) + 1;
  if (r->n + n > r->cap) {
    size_t cap = r->cap ? r->cap * 2 : (size_t)1 << 20;
    while (cap < r->n + n) cap *= 2;
    r->ox = (float *)cap__grow(r->ox, cap, 4); r->oy = (float *)cap__grow(r->oy, cap, 4);
    r->oz = (float *)cap__grow(r->oz, cap, 4); r->dx = (float *)cap__grow(r->dx, cap, 4);
    r->dy = (float *)cap__grow(r->dy, cap, 4); r->dz = (float *)cap__grow(r->dz, cap, 4);
    r->tmin = (float *)cap__grow(r->tmin, cap, 4); r->tmax = (float *)cap__grow(r->tmax, cap, 4);
    r->cap = cap;
  }
  if (r->npk + 1 > r->pkcap) {
    size_t cap = r->pkcap ? r->pkcap * 2 : 4096;
    r->pk_first = (uint32_t *)cap__grow(r->pk_first, cap, 4);
    r->pk_count = (uint16_t *)cap__grow(r->pk_count, cap, 2);
    r->pk_kind = (uint8_t *)cap__grow(r->pk_kind, cap, 1);
    r->pk_occl = (uint8_t *)cap__grow(r->pk_occl, cap, 1);
    r->pk_class = (uint8_t *)cap__grow(r->pk_class, cap, 1);
    r->pkcap = cap;
  }
  memcpy(r->ox + f, p->ox, n * 4); memcpy(r->oy + f, p->oy, n * 4); memcpy(r->oz + f, p->oz, n * 4);
  memcpy(r->dx + f, p->dx, n * 4); memcpy(r->dy + f, p->dy, n * 4); memcpy(r->dz + f, p->dz, n * 4);
  memcpy(r->tmin + f, p->tmin, n * 4); memcpy(r->tmax + f, p->tmax, n * 4);
  r->pk_first[r->npk] = (uint32_t)f;
  r->pk_count[r->npk] = (uint16_t)n;
  r->pk_kind[r->npk] = (uint8_t)kind;
  r->pk_occl[r->npk] = (uint8_t)(occlusion != 0);
  r->pk_class[r->npk] = (uint8_t)(kind == WL_KIND_SHADOW ? 32 + s->depth : kind);
  r->npk++;
  r->n += n;
  if (kind >= 0 && kind < BENCH_KINDS) r->kind_rays[kind] += n;
}

/* Loads packet k of r into p. */
CAP__FN void cap_load(arpr_packet *p, const bench_rays *r, size_t k) {
  size_t f = r->pk_first[k], n = r->pk_count[k];
  p->count = (int)n;
  memcpy(p->ox, r->ox + f, n * 4); memcpy(p->oy, r->oy + f, n * 4); memcpy(p->oz, r->oz + f, n * 4);
  memcpy(p->dx, r->dx + f, n * 4); memcpy(p->dy, r->dy + f, n * 4); memcpy(p->dz, r->dz + f, n * 4);
  memcpy(p->tmin, r->tmin + f, n * 4); memcpy(p->tmax, r->tmax + f, n * 4);
}

/* Renders cfg once with the hook, capturing every ray into *r; then traces
   them all with SINGLE for the reference answers. 0, or -1 with a message. */
CAP__FN int cap_capture(const wl_scene *s, const wl_config *cfg_in, bench_rays *r, arpr_packet *p) {
  wl_config cfg = *cfg_in;
  cap_state st;
  float *img = (float *)malloc((size_t)cfg.width * (size_t)cfg.height * 3 * sizeof(float));
  size_t k, i;
  int rc;
  memset(r, 0, sizeof *r);
  if (!img) return -1;
  st.r = r; st.depth = 0;
  cfg.threads = 1;
  cfg.hook = cap_hook; cfg.hook_user = &st;
  rc = wl_render(s, &cfg, img, NULL);
  free(img);
  if (rc != ARPR_OK) {
    fprintf(stderr, "bench: capture render failed: %s\n", arpr_status_string((arpr_status)rc));
    return -1;
  }
  r->ref_tri = (uint32_t *)cap__grow(NULL, r->n + 1, 4);
  r->ref_t = (uint32_t *)cap__grow(NULL, r->n + 1, 4);
  r->ref_occ = (uint8_t *)cap__grow(NULL, r->n + 1, 1);
  for (k = 0; k < r->npk; k++) {
    size_t f = r->pk_first[k], n = r->pk_count[k];
    arpr_status e;
    cap_load(p, r, k);
    e = r->pk_occl[k] ? arpr_occluded(s->scene, p, ARPR_MODE_SINGLE, NULL)
                      : arpr_intersect(s->scene, p, ARPR_MODE_SINGLE, NULL);
    if (e != ARPR_OK) {
      fprintf(stderr, "bench: SINGLE reference failed: %s\n", arpr_status_string(e));
      return -1;
    }
    for (i = 0; i < n; i++) {
      r->ref_tri[f + i] = r->pk_occl[k] ? ARPR_NO_HIT : p->tri[i];
      memcpy(&r->ref_t[f + i], &p->tmax[i], 4);
      r->ref_occ[f + i] = r->pk_occl[k] ? p->occluded[i] : 0;
    }
  }
  return 0;
}

/* Traces packet k of r with mode m into p; 0 or -1 on an arpr error. */
CAP__FN int cap_trace_packet(const arpr_scene *sc, const bench_rays *r, size_t k, arpr_mode m,
                             const arpr_trace_options *opt, arpr_packet *p) {
  cap_load(p, r, k);
  if (r->pk_occl[k]) return arpr_occluded_ex(sc, p, m, opt, NULL) != ARPR_OK ? -1 : 0;
  return arpr_intersect_ex(sc, p, m, opt, NULL) != ARPR_OK ? -1 : 0;
}

/* packet indices grouped by kind, so one pass times every kind separately */
typedef struct cap_kind_index {
  size_t *idx, start[BENCH_KINDS + 1];
} cap_kind_index;

CAP__FN void cap_kind_index_build(cap_kind_index *ki, const bench_rays *r) {
  size_t k, c[BENCH_KINDS + 1];
  int j;
  memset(c, 0, sizeof c);
  ki->idx = (size_t *)cap__grow(NULL, r->npk + 1, sizeof(size_t));
  for (k = 0; k < r->npk; k++) c[r->pk_kind[k] + 1]++;
  ki->start[0] = 0;
  for (j = 0; j < BENCH_KINDS; j++) ki->start[j + 1] = ki->start[j] + c[j + 1];
  memcpy(c, ki->start, sizeof c);
  for (k = 0; k < r->npk; k++) ki->idx[c[r->pk_kind[k]]++] = k;
}

/* One timed pass of mode m over every packet, kind by kind: seconds per
   kind in kind_s; returns the total. Exits on an arpr error. */
CAP__FN double cap_time_pass(const arpr_scene *sc, const bench_rays *r, const cap_kind_index *ki,
                             arpr_mode m, const arpr_trace_options *opt, double kind_s[BENCH_KINDS],
                             arpr_packet *p) {
  double total = 0.0;
  int j;
  for (j = 0; j < BENCH_KINDS; j++) {
    size_t a;
    double t0;
    kind_s[j] = 0.0;
    if (ki->start[j] == ki->start[j + 1]) continue;
    t0 = bench_now();
    for (a = ki->start[j]; a < ki->start[j + 1]; a++)
      if (cap_trace_packet(sc, r, ki->idx[a], m, opt, p)) { fprintf(stderr, "bench: arpr error\n"); exit(1); }
    kind_s[j] = bench_now() - t0;
    total += kind_s[j];
  }
  return total;
}

#endif
