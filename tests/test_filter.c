/* tests/test_filter.c - issue 12 part B: the front flag, back-face culling
   and the any-hit filter.
   - test_filter_front_sign: front = 1 exactly when dot(dir, n) < 0 (n =
     (v1-v0)x(v2-v0), computed in double) for every non-grazing hit, with
     both triangle tests, both orientations of every triangle, directions
     in all eight octants; every mode, the one-ray API and the streams
     report the reference's front bit for bit;
   - test_filter_cull_back: with cull_back every mode equals the reference
     and a scene without the back-facing triangles (ray directions shared
     per scene, so "back-facing" is one set), also where a back face lies
     in front of a front face;
   - test_filter_any_hit: filters rejecting by a hash of the triangle
     (against the scene without those triangles) and by (u, v) like an
     alpha mask (against a brute-force oracle built from one-triangle
     scenes), intersect and occlusion, every mode, branching 2 and the
     default, streams and one-ray; the filter sees inst = ARPR_NO_HIT;
   - test_filter_ties: equal-t triangles whose lower ids are rejected give
     the next one, in every mode. */
#include "util.h"
#include <stdio.h>

static const int f_branchings[2] = { 0, 2 };

static arpr_scene *f_scene(const tmesh *m, int branching, int test, int cull, arpr_filter_fn fn, void *user) {
  arpr_scene_options o;
  memset(&o, 0, sizeof o);
  o.branching = branching;
  o.triangle_test = (arpr_triangle_test)test;
  o.cull_back = cull;
  o.filter = fn;
  o.filter_user = user;
  return tm_scene(m, &o);
}

/* n = (v1-v0)x(v2-v0) of triangle t of m, in double */
static void f_normal(const tmesh *m, uint32_t t, double n[3]) {
  const float *a = m->p + 3 * m->ix[3 * t], *b = m->p + 3 * m->ix[3 * t + 1], *c = m->p + 3 * m->ix[3 * t + 2];
  double e1[3], e2[3];
  int k;
  for (k = 0; k < 3; k++) { e1[k] = (double)b[k] - a[k]; e2[k] = (double)c[k] - a[k]; }
  n[0] = e1[1] * e2[2] - e1[2] * e2[1];
  n[1] = e1[2] * e2[0] - e1[0] * e2[2];
  n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

/* cosine between d and the normal of triangle t (0 for a degenerate one) */
static double f_cos(const tmesh *m, uint32_t t, const float d[3]) {
  double n[3], dn, ln, ld;
  f_normal(m, t, n);
  dn = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
  ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  ld = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] + (double)d[2] * d[2]);
  return ln > 0 ? dn / (ln * ld) : 0;
}

/* rays at random interior points of random triangles, from octant `oct` */
static void f_octant_rays(arpr_packet *p, rng *r, const tmesh *m, int oct) {
  int i, k;
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    uint32_t t = (uint32_t)rng_int(r, (int)m->nt);
    float a = rng_range(r, 0.05f, 0.9f), b = rng_range(r, 0.05f, 0.9f - a), d[3], o[3];
    for (k = 0; k < 3; k++) {
      float x = (1 - a - b) * m->p[3 * m->ix[3 * t] + k] + a * m->p[3 * m->ix[3 * t + 1] + k] +
                b * m->p[3 * m->ix[3 * t + 2] + k];
      d[k] = rng_range(r, 0.2f, 1.0f) * ((oct >> k) & 1 ? -1.0f : 1.0f);
      o[k] = x - 6.0f * d[k];
    }
    pk_ray(p, i, o, d, 0, INFINITY);
  }
}

void test_filter_front_sign(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  long checked = 0, fronts = 0, backs = 0;
  int test, flip, b, oct, i, bad = 0;
  char what[96];
  for (test = 0; test < 2; test++)
    for (flip = 0; flip < 2; flip++) {
      rng r = { 77 + (uint64_t)test };
      tmesh m = { 0 };
      uint32_t t;
      gen_soup(&m, &r, scaled(300, 60), -4, 4, 1.5f);
      if (flip)
        for (t = 0; t < m.nt; t++) { uint32_t x = m.ix[3 * t + 1]; m.ix[3 * t + 1] = m.ix[3 * t + 2]; m.ix[3 * t + 2] = x; }
      for (b = 0; b < 2; b++) {
        arpr_scene *s = f_scene(&m, f_branchings[b], test, 0, NULL, NULL);
        long oct_front[8] = { 0 }, oct_back[8] = { 0 };
        for (oct = 0; s && oct < 8; oct++) {
          f_octant_rays(p, &r, &m, oct);
          trace_ref(s, p, ri, ro);
          for (i = 0; i < p->count; i++) {
            float d[3];
            double c;
            if (ri->tri[i] == ARPR_NO_HIT) continue;
            d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
            c = f_cos(&m, ri->tri[i], d);
            if (fabs(c) < 1e-3) continue; /* grazing: the sign is not asserted */
            checked++;
            CHECKF(ri->front[i] == (c < 0), "test %d flip %d octant %d ray %d: tri %u cos %g front %d", test, flip,
                   oct, i, ri->tri[i], c, ri->front[i]);
            if (ri->front[i]) { fronts++; oct_front[oct]++; } else { backs++; oct_back[oct]++; }
          }
          snprintf(what, sizeof what, "front: test %d flip %d branching %d octant %d", test, flip, f_branchings[b], oct);
          bad += check_expected(s, p, ri, ro, what);
        }
        for (oct = 0; s && oct < 8; oct++)
          CHECKF(oct_front[oct] > 0 && oct_back[oct] > 0, "test %d flip %d octant %d: %ld front %ld back hits", test,
                 flip, oct, oct_front[oct], oct_back[oct]);
        CHECK(s != NULL);
        arpr_scene_destroy(s);
      }
      tm_free(&m);
    }
  CHECKF(checked > 1000 && fronts > 0 && backs > 0, "%ld hits checked (%ld front, %ld back)", checked, fronts, backs);
  printf("  %ld non-grazing hits: front == (dot(d, n) < 0) with both tests and orientations, all octants; %d "
         "mismatches between modes\n", checked, bad);
  free(p); free(ri); free(ro);
}

/* The rays of a cull scene: one direction d (all rays share its bits),
   origins spread over the plane across d behind the scene. */
static void f_parallel_rays(arpr_packet *p, rng *r, const float d[3]) {
  int i, k;
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    float o[3];
    for (k = 0; k < 3; k++) o[k] = rng_range(r, -4, 4) - 8.0f * d[k];
    pk_ray(p, i, o, d, 0, i % 3 ? INFINITY : rng_range(r, 2, 12));
  }
}

/* m without the triangles t for which keep(t) is 0; map[new id] = old id */
static void f_subset(const tmesh *m, const uint8_t *keep, tmesh *out, uint32_t *map) {
  uint32_t t;
  memset(out, 0, sizeof *out);
  for (t = 0; t < m->nt; t++) {
    uint32_t a, b, c;
    if (!keep[t]) continue;
    a = tm_vert(out, m->p[3 * m->ix[3 * t]], m->p[3 * m->ix[3 * t] + 1], m->p[3 * m->ix[3 * t] + 2]);
    b = tm_vert(out, m->p[3 * m->ix[3 * t + 1]], m->p[3 * m->ix[3 * t + 1] + 1], m->p[3 * m->ix[3 * t + 1] + 2]);
    c = tm_vert(out, m->p[3 * m->ix[3 * t + 2]], m->p[3 * m->ix[3 * t + 2] + 1], m->p[3 * m->ix[3 * t + 2] + 2]);
    map[out->nt] = t;
    tm_tri(out, a, b, c);
  }
}

/* The reference answers of the subset scene sub, in the ids of the full scene. */
static void f_mapped_ref(const arpr_scene *sub, const arpr_packet *p, const uint32_t *map, arpr_packet *ri,
                         arpr_packet *ro) {
  int i;
  trace_ref(sub, p, ri, ro);
  for (i = 0; i < p->count; i++)
    if (ri->tri[i] != ARPR_NO_HIT) ri->tri[i] = map[ri->tri[i]];
}

/* A back face in front of a front face: culled, it hides nothing. */
static void f_cull_pair(void) {
  float pos[] = { -1, -1, 1, 1, -1, 1, -1, 1, 1, /* z = 1, normal +z: back for +z rays */
                  -1, -1, 2, -1, 1, 2, 1, -1, 2 /* z = 2, normal -z: front */ };
  uint32_t idx[] = { 0, 1, 2, 3, 4, 5 };
  arpr_ray ray = { { -0.5f, -0.5f, 0 }, 0, { 0, 0, 1 }, INFINITY, 0 };
  arpr_scene_options o;
  arpr_scene *s = NULL;
  arpr_hit h;
  int cull;
  for (cull = 0; cull < 2; cull++) {
    memset(&o, 0, sizeof o);
    o.cull_back = cull;
    CHECK(arpr_scene_create(&s, pos, 6, idx, 2, &o) == ARPR_OK);
    CHECK(arpr_intersect1(s, &ray, &h) == 1);
    CHECKF(h.tri == (uint32_t)cull && h.front == cull && h.t == (cull ? 2.0f : 1.0f),
           "cull %d: tri %u front %d t %g", cull, h.tri, h.front, h.t);
    ray.tmax = 1.5f;
    CHECKF(arpr_occluded1(s, &ray) == !cull, "cull %d: a back face occludes", cull);
    ray.tmax = INFINITY;
    arpr_scene_destroy(s);
  }
  memset(&o, 0, sizeof o);
  o.cull_back = 2;
  CHECK(arpr_scene_create(&s, pos, 6, idx, 2, &o) == ARPR_ERR_BAD_OPTION && s == NULL);
}

void test_filter_cull_back(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  long hits = 0, back_in_front = 0;
  int oct, test, b, bad = 0, i;
  char what[96];
  f_cull_pair();
  for (oct = 0; oct < 8; oct++) {
    rng r = { 500 + (uint64_t)oct };
    tmesh m = { 0 }, keepm = { 0 }, sub = { 0 };
    float d[3];
    uint32_t t, *map;
    uint8_t *front;
    int k;
    for (k = 0; k < 3; k++) d[k] = rng_range(&r, 0.3f, 1.0f) * ((oct >> k) & 1 ? -1.0f : 1.0f);
    gen_soup(&m, &r, scaled(400, 80), -3, 3, 1.2f);
    { /* drop the triangles nearly parallel to d: every ray is then far from grazing */
      uint8_t *ok = (uint8_t *)malloc(m.nt);
      uint32_t *dummy = (uint32_t *)malloc(sizeof(uint32_t) * m.nt);
      for (t = 0; t < m.nt; t++) ok[t] = fabs(f_cos(&m, t, d)) > 0.05;
      f_subset(&m, ok, &keepm, dummy);
      free(ok); free(dummy);
    }
    front = (uint8_t *)malloc(keepm.nt);
    map = (uint32_t *)malloc(sizeof(uint32_t) * keepm.nt);
    for (t = 0; t < keepm.nt; t++) front[t] = f_cos(&keepm, t, d) < 0;
    f_subset(&keepm, front, &sub, map);
    for (test = 0; test < 2; test++)
      for (b = 0; b < 2; b++) {
        arpr_scene *s = f_scene(&keepm, f_branchings[b], test, 1, NULL, NULL);
        arpr_scene *plain = f_scene(&keepm, f_branchings[b], test, 0, NULL, NULL);
        arpr_scene *ss = f_scene(&sub, f_branchings[b], test, 0, NULL, NULL);
        arpr_packet *pi = pk_new();
        CHECK(s && ss && plain);
        f_parallel_rays(p, &r, d);
        f_mapped_ref(ss, p, map, ri, ro);
        trace_ref(plain, p, pi, NULL);
        for (i = 0; i < p->count; i++) {
          hits += ri->tri[i] != ARPR_NO_HIT;
          back_in_front += pi->tri[i] != ARPR_NO_HIT && !pi->front[i] && ri->tri[i] != ARPR_NO_HIT;
          CHECKF(ri->tri[i] == ARPR_NO_HIT || ri->front[i], "octant %d: the subset scene hit a back face", oct);
        }
        snprintf(what, sizeof what, "cull: octant %d test %d branching %d", oct, test, f_branchings[b]);
        bad += check_expected(s, p, ri, ro, what);
        bad += check_modes(s, p, what, NULL);
        free(pi);
        arpr_scene_destroy(s); arpr_scene_destroy(plain); arpr_scene_destroy(ss);
      }
    free(front); free(map);
    tm_free(&m); tm_free(&keepm); tm_free(&sub);
  }
  CHECKF(hits > 1000 && back_in_front > 50, "%ld hits, %ld with a culled back face in front", hits, back_in_front);
  printf("  %ld hits with cull_back (%ld behind a culled back face): every mode equals the scene without back faces "
         "(%d mismatches)\n", hits, back_in_front, bad);
  free(p); free(ri); free(ro);
}

/* ---- filters ---- */
typedef struct f_ctx { long calls, bad_inst; int kind; } f_ctx;

static uint32_t f_hash(uint32_t x) {
  x ^= x >> 16; x *= 0x7FEB352Du; x ^= x >> 15; x *= 0x846CA68Bu; x ^= x >> 16;
  return x;
}
/* kind 0: rejects a third of the triangles by a hash of the index;
   kind 1: an alpha mask, a checkerboard in (u, v) */
static int f_accepts(int kind, uint32_t tri, float u, float v) {
  if (kind == 0) return f_hash(tri) % 3 != 0;
  return (((int)(u * 4.0f) + (int)(v * 4.0f)) & 1) == 0;
}
static int f_filter(void *user, uint32_t inst, uint32_t tri, float t, float u, float v) {
  f_ctx *c = (f_ctx *)user;
  (void)t;
  c->calls++;
  c->bad_inst += inst != ARPR_NO_HIT;
  return f_accepts(c->kind, tri, u, v);
}

/* The oracle of a filter: for each ray the least (t, id) over the
   triangles whose own hit (a one-triangle scene, no filter) the filter
   accepts; occluded when any accepted hit exists. */
static void f_oracle(const tmesh *m, int kind, const arpr_packet *p, arpr_packet *ri, arpr_packet *ro) {
  arpr_packet *g = pk_new();
  uint32_t t;
  int i;
  *ri = *p; *ro = *p;
  for (i = 0; i < p->count; i++) {
    ri->tri[i] = ARPR_NO_HIT; ri->u[i] = ri->v[i] = 0; ri->front[i] = 0;
    ro->occluded[i] = 0;
  }
  for (t = 0; t < m->nt; t++) {
    uint8_t keep = 1;
    uint8_t *all = (uint8_t *)calloc(m->nt, 1);
    tmesh one = { 0 };
    uint32_t map[1];
    arpr_scene *s;
    all[t] = keep;
    f_subset(m, all, &one, map);
    s = f_scene(&one, 2, 0, 0, NULL, NULL);
    trace_ref(s, p, g, NULL);
    for (i = 0; s && i < p->count; i++) {
      if (g->tri[i] == ARPR_NO_HIT || !f_accepts(kind, t, g->u[i], g->v[i])) continue;
      ro->occluded[i] = 1;
      if (ri->tri[i] != ARPR_NO_HIT && !(g->tmax[i] < ri->tmax[i] || (g->tmax[i] == ri->tmax[i] && t < ri->tri[i])))
        continue;
      ri->tri[i] = t; ri->tmax[i] = g->tmax[i]; ri->u[i] = g->u[i]; ri->v[i] = g->v[i]; ri->front[i] = g->front[i];
    }
    arpr_scene_destroy(s);
    tm_free(&one);
    free(all);
  }
  free(g);
}

void test_filter_any_hit(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  long hits[2] = { 0, 0 }, calls = 0, rejected_first = 0;
  int sc, kind, b, k, bad = 0, i;
  char what[96];
  for (sc = 0; sc < 3; sc++) {
    rng r = { 900 + (uint64_t)sc };
    tmesh m = { 0 };
    if (sc == 0) gen_soup(&m, &r, scaled(120, 40), -2, 2, 1.2f);
    else if (sc == 1) gen_grid(&m, 8, 8, 0.25f, &r); /* shared edges: ties between triangles */
    else { gen_dups(&m, &r, 10, 4); gen_soup(&m, &r, 40, -2, 2, 0.8f); } /* identical triangles: exact ties */
    for (kind = 0; kind < 2; kind++)
      for (b = 0; b < 2; b++) {
        f_ctx ctx = { 0, 0, 0 };
        arpr_scene *s, *plain = f_scene(&m, f_branchings[b], 0, 0, NULL, NULL);
        arpr_packet *pi = pk_new();
        ctx.kind = kind;
        s = f_scene(&m, f_branchings[b], 0, 0, f_filter, &ctx);
        CHECK(s && plain);
        for (k = 0; s && k < 3; k++) {
          pk_fill(p, &r, ARPR_PACKET_MAX, k == 0 ? RK_INCOHERENT : k == 1 ? RK_PINHOLE : RK_TOWARD, &m, k == 2);
          if (kind == 0) { /* the scene without the rejected triangles */
            uint8_t *keep = (uint8_t *)malloc(m.nt);
            uint32_t *map = (uint32_t *)malloc(sizeof(uint32_t) * m.nt), t;
            tmesh sub;
            arpr_scene *ss;
            for (t = 0; t < m.nt; t++) keep[t] = (uint8_t)f_accepts(0, t, 0, 0);
            f_subset(&m, keep, &sub, map);
            ss = f_scene(&sub, f_branchings[b], 0, 0, NULL, NULL);
            f_mapped_ref(ss, p, map, ri, ro);
            arpr_scene_destroy(ss);
            tm_free(&sub);
            free(keep); free(map);
          } else f_oracle(&m, 1, p, ri, ro);
          trace_ref(plain, p, pi, NULL);
          for (i = 0; i < p->count; i++) {
            hits[kind] += ri->tri[i] != ARPR_NO_HIT;
            rejected_first += pi->tri[i] != ARPR_NO_HIT && ri->tri[i] != pi->tri[i];
          }
          snprintf(what, sizeof what, "filter %d scene %d branching %d rays %d", kind, sc, f_branchings[b], k);
          bad += check_expected(s, p, ri, ro, what);
        }
        CHECKF(ctx.bad_inst == 0, "%s: the filter saw %ld calls with inst != ARPR_NO_HIT", what, ctx.bad_inst);
        calls += ctx.calls;
        free(pi);
        arpr_scene_destroy(s); arpr_scene_destroy(plain);
      }
    tm_free(&m);
  }
  CHECKF(hits[0] > 300 && hits[1] > 300 && rejected_first > 300 && calls > 0,
         "hits %ld (hash) %ld (alpha), %ld rays whose unfiltered hit was rejected, %ld filter calls", hits[0], hits[1],
         rejected_first, calls);
  printf("  hash filter %ld hits, alpha filter %ld hits, %ld rays past a rejected hit, %ld filter calls: every mode "
         "equals the oracle (%d mismatches)\n", hits[0], hits[1], rejected_first, calls, bad);
  free(p); free(ri); free(ro);
}

/* Equal t: the lower ids rejected, the next one wins. */
static int f_below(void *user, uint32_t inst, uint32_t tri, float t, float u, float v) {
  (void)inst; (void)t; (void)u; (void)v;
  return tri >= *(const uint32_t *)user;
}

void test_filter_ties(void) {
  float pos[] = { 0, 0, 1, 1, 0, 1, 0, 1, 1 };
  uint32_t idx[] = { 0, 1, 2, 0, 1, 2, 0, 1, 2 }, below;
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  int b, i, mi, checked = 0;
  for (b = 0; b < 2; b++)
    for (below = 0; below <= 3; below++) {
      arpr_scene_options o;
      arpr_scene *s = NULL;
      memset(&o, 0, sizeof o);
      o.branching = f_branchings[b];
      o.filter = f_below;
      o.filter_user = &below;
      CHECK(arpr_scene_create(&s, pos, 3, idx, 3, &o) == ARPR_OK);
      p->count = 64;
      for (i = 0; i < p->count; i++) {
        float org[3], d[3] = { 0, 0, 1 };
        org[0] = 0.01f + 0.45f * (float)(i % 8) / 8; org[1] = 0.01f + 0.45f * (float)(i / 8) / 8; org[2] = 0;
        if (i & 1) d[0] = 0.1f;
        pk_ray(p, i, org, d, 0, INFINITY);
      }
      trace_ref(s, p, ri, ro);
      for (i = 0; i < p->count; i++) {
        CHECKF(ri->tri[i] == (below < 3 ? below : ARPR_NO_HIT) && ro->occluded[i] == (below < 3),
               "below %u: reference ray %d tri %u occluded %d", below, i, ri->tri[i], ro->occluded[i]);
        checked += ri->tri[i] != ARPR_NO_HIT;
      }
      check_expected(s, p, ri, ro, "ties");
      for (mi = 0; mi < 5; mi++) {
        arpr_packet *g = pk_new();
        *g = *p;
        CHECK(arpr_intersect(s, g, all_modes[mi], NULL) == ARPR_OK);
        for (i = 0; i < p->count; i++)
          CHECKF(g->tri[i] == (below < 3 ? below : ARPR_NO_HIT), "below %u %s ray %d: tri %u", below,
                 arpr_mode_name(all_modes[mi]), i, g->tri[i]);
        free(g);
      }
      arpr_scene_destroy(s);
    }
  CHECK(checked == 2 * 3 * 64);
  free(p); free(ri); free(ro);
}
