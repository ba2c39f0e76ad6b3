/* tests/test_instances.c - two-level scenes and ray masks (issue 12 A).
   - an instance scene answers as the same meshes transformed (in double)
     and merged into one plain scene: the same instance and triangle where
     the answer is unambiguous, t within the transform's rounding;
   - every mode, AUTO, the one-ray API, sorted and unsorted streams and the
     reference give the same bits on instance scenes (inner branching 2 and
     default; instances of one scene, scaled, rotated, mirrored, exactly
     coincident copies: the tie goes to the lower position);
   - masks: a ray sees exactly the instances its mask selects (the answers
     of a scene built from those instances only, bit for bit);
   - update_instances equals a fresh build of the new instances bit for bit;
   - bad input is a status and creates nothing; failing allocations leak
     nothing; calls that need a plain scene say ARPR_ERR_KIND;
   - arpr_instance_hit_origin: bounces off instanced floors never hit the
     triangle they leave;
   - the stack of an instance scene's packet trace is measured. */
#define _POSIX_C_SOURCE 200809L
#include "util.h"
#include <pthread.h>
#include <stdio.h>

/* ---- transforms and the merged reference mesh ---- */

/* A random transform: kind 0 translation, 1 rotation and uniform scale,
   2 rotation and non-uniform scale, 3 a mirrored (negative determinant)
   one; scale s0 and translation within +-off. */
static void i_xform(float m[12], rng *r, int kind, float off) {
  double a = rng_f01(r) * 6.283, b = rng_f01(r) * 6.283, c = rng_f01(r) * 6.283, R[9], S[3] = { 1, 1, 1 };
  double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b), cc = cos(c), sc = sin(c);
  int i, j;
  R[0] = cb * cc; R[1] = -cb * sc; R[2] = sb;
  R[3] = sa * sb * cc + ca * sc; R[4] = -sa * sb * sc + ca * cc; R[5] = -sa * cb;
  R[6] = -ca * sb * cc + sa * sc; R[7] = ca * sb * sc + sa * cc; R[8] = ca * cb;
  if (kind == 0) for (i = 0; i < 9; i++) R[i] = i % 4 == 0;
  if (kind == 1) S[0] = S[1] = S[2] = rng_range(r, 0.3f, 3.0f);
  if (kind >= 2) for (j = 0; j < 3; j++) S[j] = rng_range(r, 0.4f, 2.5f);
  if (kind == 3) S[rng_int(r, 3)] *= -1;
  for (i = 0; i < 3; i++) {
    for (j = 0; j < 3; j++) m[4 * i + j] = (float)(R[3 * i + j] * S[j]);
    m[4 * i + 3] = rng_range(r, -off, off);
  }
}

/* Appends mesh src transformed by m (in double, rounded once) to dst. */
static void i_append(tmesh *dst, const tmesh *src, const float m[12]) {
  uint32_t base = dst->nv, i;
  for (i = 0; i < src->nv; i++) {
    const float *p = src->p + 3 * i;
    float w[3];
    int k;
    for (k = 0; k < 3; k++)
      w[k] = (float)((double)m[4 * k] * p[0] + (double)m[4 * k + 1] * p[1] + (double)m[4 * k + 2] * p[2] +
                     (double)m[4 * k + 3]);
    tm_vert(dst, w[0], w[1], w[2]);
  }
  for (i = 0; i < src->nt; i++) tm_tri(dst, base + src->ix[3 * i], base + src->ix[3 * i + 1], base + src->ix[3 * i + 2]);
}

/* The base meshes: a soup, a closed sphere, a grid with shared edges. */
static void i_base(tmesh *m, rng *r, int which) {
  switch (which % 3) {
  case 0: gen_soup(m, r, 150, -1, 1, 0.5f); break;
  case 1: gen_sphere(m, 0.1f, -0.2f, 0.3f, 1.0f, 16, 8); break;
  default: gen_grid(m, 8, 8, 0.1f, r); break;
  }
}

/* A world: nb base meshes (scenes bs[], inner branching br), ni instances
   of them with random transforms (kinds up to maxkind); merged: the
   transformed copies in instance order, first[i] the first triangle of
   instance i in it. */
typedef struct iworld {
  tmesh base[3], merged;
  arpr_scene *bs[3];
  arpr_instance in[16];
  uint32_t first[17];
  int nb, ni;
} iworld;

static void iw_make_o(iworld *w, rng *r, int nb, int ni, int br, int maxkind, float off,
                      const arpr_scene_options *base) {
  arpr_scene_options o;
  int b, i;
  memset(w, 0, sizeof *w);
  if (base) o = *base;
  else memset(&o, 0, sizeof o);
  o.branching = br;
  w->nb = nb; w->ni = ni;
  for (b = 0; b < nb; b++) {
    i_base(&w->base[b], r, b);
    w->bs[b] = tm_scene(&w->base[b], &o);
  }
  for (i = 0; i < ni; i++) {
    int b2 = rng_int(r, nb);
    w->in[i].scene = w->bs[b2];
    i_xform(w->in[i].transform, r, rng_int(r, maxkind + 1), off);
    w->in[i].mask = 1u << (i % 8);
    w->in[i].id = 100 + (uint32_t)i;
    w->first[i] = w->merged.nt;
    i_append(&w->merged, &w->base[b2], w->in[i].transform);
  }
  w->first[ni] = w->merged.nt;
}

static void iw_make(iworld *w, rng *r, int nb, int ni, int br, int maxkind, float off) {
  iw_make_o(w, r, nb, ni, br, maxkind, off, NULL);
}

static void iw_free(iworld *w) {
  int b;
  for (b = 0; b < w->nb; b++) { arpr_scene_destroy(w->bs[b]); tm_free(&w->base[b]); }
  tm_free(&w->merged);
}

static arpr_scene *iw_scene(const iworld *w) {
  arpr_scene *s = NULL;
  arpr_status st = arpr_scene_create_instances(&s, w->in, (uint32_t)w->ni, NULL);
  CHECKF(st == ARPR_OK && s, "create_instances: %s", arpr_status_string(st));
  return s;
}

/* Random masks on the rays of p: 0 (all), all ones, or random subsets. */
static void i_masks(arpr_packet *p, rng *r) {
  int i;
  for (i = 0; i < p->count; i++) {
    int k = rng_int(r, 4);
    p->mask[i] = k == 0 ? 0u : k == 1 ? 0xFFFFFFFFu : rng_u32(r) & 0xFFu;
  }
}

/* ---- bit identity of every path ---- */

static int i_same(const arpr_packet *a, const arpr_packet *b, int i) {
  return a->tri[i] == b->tri[i] && a->inst[i] == b->inst[i] && a->front[i] == b->front[i] &&
         same_f(a->tmax[i], b->tmax[i]) &&
         same_f(a->u[i], b->u[i]) && same_f(a->v[i], b->v[i]);
}

/* Every mode (AUTO too), through a tracer as well, the one-ray API and
   both streams against the reference on instance scene s; returns mismatches; *hits counts the
   reference's hits. */
static int i_all_paths(const arpr_scene *s, const arpr_packet *in, const char *what, long *hits) {
  arpr_packet *ri = pk_new(), *ro = pk_new(), *g = pk_new();
  arpr_ray rays[ARPR_PACKET_MAX];
  arpr_hit hs[ARPR_PACKET_MAX];
  uint8_t occ[ARPR_PACKET_MAX];
  arpr_trace_options opt = arpr_trace_options_default();
  arpr_tracer *t = NULL;
  int mi, i, bad = 0, sort;
  CHECK(arpr_tracer_create(&t, NULL) == ARPR_OK && t != NULL);
  trace_ref(s, in, ri, ro);
  for (i = 0; i < in->count; i++) {
    *hits += ri->tri[i] != ARPR_NO_HIT;
    CHECKF(ro->occluded[i] == (ri->tri[i] != ARPR_NO_HIT), "%s: reference occluded %d, tri %u", what,
           ro->occluded[i], ri->tri[i]);
    CHECKF((ri->tri[i] == ARPR_NO_HIT) == (ri->inst[i] == ARPR_NO_HIT), "%s: tri %u inst %u", what, ri->tri[i],
           ri->inst[i]);
  }
  for (mi = 0; mi < 6; mi++) {
    arpr_mode m = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
    *g = *in;
    CHECK(arpr_intersect(s, g, m, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++)
      if (!i_same(g, ri, i)) {
        if (bad++ < 3) {
          printf("  %s %s ray %d: ref tri %u inst %u t %a, got tri %u inst %u t %a\n", what, arpr_mode_name(m), i,
                 ri->tri[i], ri->inst[i], ri->tmax[i], g->tri[i], g->inst[i], g->tmax[i]);
          print_ray(in, i);
        }
      }
    *g = *in;
    CHECK(arpr_occluded(s, g, m, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) bad += g->occluded[i] != ro->occluded[i];
    *g = *in; /* the tracer's working set, not the stack's */
    CHECK(arpr_tracer_intersect(t, s, g, m, NULL, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) bad += !i_same(g, ri, i);
    *g = *in;
    CHECK(arpr_tracer_occluded(t, s, g, m, NULL, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) bad += g->occluded[i] != ro->occluded[i];
  }
  for (i = 0; i < in->count; i++) {
    arpr_ray *q = &rays[i];
    arpr_hit h;
    int got;
    q->org[0] = in->ox[i]; q->org[1] = in->oy[i]; q->org[2] = in->oz[i];
    q->dir[0] = in->dx[i]; q->dir[1] = in->dy[i]; q->dir[2] = in->dz[i];
    q->tmin = in->tmin[i]; q->tmax = in->tmax[i]; q->mask = in->mask[i];
    got = arpr_intersect1(s, q, &h);
    bad += got != (ri->tri[i] != ARPR_NO_HIT) || h.tri != ri->tri[i] || h.inst != ri->inst[i] ||
           h.front != ri->front[i] ||
           !same_f(h.t, ri->tmax[i]) || !same_f(h.u, ri->u[i]) || !same_f(h.v, ri->v[i]);
    bad += arpr_occluded1(s, q) != ro->occluded[i];
  }
  for (sort = 0; sort < 2; sort++) {
    opt.stream_sort = sort;
    static const arpr_mode sm[4] = { ARPR_MODE_SINGLE, ARPR_MODE_PACKET, ARPR_MODE_ADAPTIVE, ARPR_MODE_AUTO };
    for (mi = 0; mi < 4; mi++) {
      arpr_mode m = sm[mi];
      CHECK(arpr_intersect_stream(s, rays, hs, (size_t)in->count, m, &opt, NULL) == ARPR_OK);
      CHECK(arpr_occluded_stream(s, rays, occ, (size_t)in->count, m, &opt, NULL) == ARPR_OK);
      for (i = 0; i < in->count; i++)
        bad += hs[i].tri != ri->tri[i] || hs[i].inst != ri->inst[i] || hs[i].front != ri->front[i] ||
               !same_f(hs[i].t, ri->tmax[i]) ||
               !same_f(hs[i].u, ri->u[i]) || !same_f(hs[i].v, ri->v[i]) || occ[i] != ro->occluded[i];
    }
  }
  CHECKF(bad == 0, "%s: %d mismatches", what, bad);
  arpr_tracer_destroy(t);
  free(ri); free(ro); free(g);
  return bad;
}

void test_instances_modes_identical(void) {
  arpr_packet *p = pk_new();
  rng r = { 12001 };
  long hits = 0, rays = 0;
  int w, k, worlds = scaled(8, 4);
  char what[96];
  for (w = 0; w < worlds; w++) {
    iworld W;
    arpr_scene *s;
    int br = w % 2 ? 2 : 0;
    iw_make(&W, &r, 1 + w % 3, 2 + rng_int(&r, 10), br, 3, 4.0f);
    if (w % 4 == 3) { /* exact copies: ties across instances */
      W.in[1] = W.in[0];
      W.in[1].id = 7;
    }
    s = iw_scene(&W);
    CHECK(s == NULL || arpr_scene_validate(s) == ARPR_OK);
    for (k = 0; s && k < RK_COUNT; k++) {
      pk_fill(p, &r, ARPR_PACKET_MAX, k, &W.merged, k % 2 ? 3 : 0);
      if (k % 3 == 1) i_masks(p, &r);
      snprintf(what, sizeof what, "world %d (branching %d, %d instances) rays %d", w, br, W.ni, k);
      i_all_paths(s, p, what, &hits);
      rays += p->count;
    }
    arpr_scene_destroy(s);
    iw_free(&W);
  }
  printf("  %ld rays, %ld hits\n", rays, hits);
  CHECK(hits > rays / 10);
  free(p);
}

/* The tie rule across instances: of two coincident copies the lower
   position wins, whatever the ids. */
void test_instances_tie_lower_position(void) {
  iworld W;
  arpr_packet *p = pk_new(), *g = pk_new();
  rng r = { 12002 };
  arpr_scene *s;
  long hits = 0;
  int i, mi;
  iw_make(&W, &r, 1, 3, 0, 3, 1.0f);
  W.in[2] = W.in[0];
  W.in[0].id = 900; W.in[2].id = 5; /* position 0 has the larger id */
  s = iw_scene(&W);
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_TOWARD, &W.merged, 0);
  for (mi = 0; s && mi < 5; mi++) {
    *g = *p;
    CHECK(arpr_intersect(s, g, all_modes[mi], NULL) == ARPR_OK);
    for (i = 0; i < p->count; i++) {
      hits += g->inst[i] == 900;
      CHECKF(g->inst[i] != 5, "%s ray %d: the copy at position 2 won the tie", arpr_mode_name(all_modes[mi]), i);
    }
  }
  CHECK(hits > 0);
  arpr_scene_destroy(s);
  iw_free(&W);
  free(p); free(g);
}

/* ---- against the merged plain scene ---- */

/* t of the ray (o, d) through triangle tri of mesh m, in double (plane
   intersection), and the cosine of the angle to the normal. */
static double i_plane_t(const tmesh *m, uint32_t tri, const double o[3], const double d[3], double *cosang) {
  const uint32_t *ix = m->ix + 3 * tri;
  double a[3], e1[3], e2[3], n[3], dn, ln, ld;
  int k;
  for (k = 0; k < 3; k++) {
    a[k] = m->p[3 * ix[0] + k];
    e1[k] = m->p[3 * ix[1] + k] - a[k];
    e2[k] = m->p[3 * ix[2] + k] - a[k];
  }
  n[0] = e1[1] * e2[2] - e1[2] * e2[1]; n[1] = e1[2] * e2[0] - e1[0] * e2[2]; n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  dn = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
  ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  ld = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  *cosang = fabs(dn) / (ln * ld);
  return (n[0] * (a[0] - o[0]) + n[1] * (a[1] - o[1]) + n[2] * (a[2] - o[2])) / dn;
}

/* Ambiguous: a second hit of the merged scene within the window after t
   (traced from just before t with the found triangle's hit excluded by
   comparing triangles), or a hit near an edge (barycentrics). */
static int i_ambiguous(const arpr_scene *ms, const arpr_packet *in, int i, float t, uint32_t tri, float u,
                       float v) {
  arpr_packet *q = pk_new();
  float o[3], d[3], w = 1e-4f * (fabsf(t) + 1e-3f);
  int amb = fminf(fminf(u, v), 1 - u - v) < 1e-4f;
  o[0] = in->ox[i]; o[1] = in->oy[i]; o[2] = in->oz[i];
  d[0] = in->dx[i]; d[1] = in->dy[i]; d[2] = in->dz[i];
  q->count = 1;
  pk_ray(q, 0, o, d, t - w, t + w);
  arpr_intersect_reference(ms, q);
  amb |= q->tri[0] != ARPR_NO_HIT && q->tri[0] != tri;
  if (!amb && q->tri[0] == tri) { /* is there another one beside it? */
    arpr_packet *q2 = pk_new();
    *q2 = *q;
    pk_ray(q2, 0, o, d, nextafterf(q->tmax[0], INFINITY), t + w);
    arpr_intersect_reference(ms, q2);
    amb |= q2->tri[0] != ARPR_NO_HIT;
    free(q2);
  }
  free(q);
  return amb;
}

/* A disagreement of the instance scene (ri) and the merged one (rm) on
   ray i is allowed only where either answer is ambiguous. */
static int i_disagree_ok(const arpr_scene *ms, const arpr_packet *p, const arpr_packet *ri, const arpr_packet *rm,
                         int i) {
  return (rm->tri[i] != ARPR_NO_HIT && i_ambiguous(ms, p, i, rm->tmax[i], rm->tri[i], rm->u[i], rm->v[i])) ||
         (ri->tri[i] != ARPR_NO_HIT && fminf(fminf(ri->u[i], ri->v[i]), 1 - ri->u[i] - ri->v[i]) < 1e-4f) ||
         (rm->tri[i] != ARPR_NO_HIT && ri->tri[i] != ARPR_NO_HIT &&
          fabsf(rm->tmax[i] - ri->tmax[i]) <= 1e-4f * (fabsf(rm->tmax[i]) + 1e-3f));
}

/* The bound on t: the instance path transforms the ray (rounding 2^-24
   relative per coordinate, times the condition number, here < 20), the
   merged mesh its vertices (the same); the plane t of the exact
   transformed triangle differs from either by at most 2^-16 of (t + the
   origin's and the mesh's magnitude over |d|) divided by the cosine of
   the incidence (rays within 3 degrees of grazing are not checked). */
void test_instances_vs_merged(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *rm = pk_new();
  rng r = { 12003 };
  long agree = 0, amb = 0, rays = 0, tchecked = 0;
  int w, k, i, worlds = scaled(8, 4);
  for (w = 0; w < worlds; w++) {
    iworld W;
    arpr_scene *s, *ms;
    float lo[3], hi[3];
    double mag;
    iw_make(&W, &r, 1 + w % 3, 2 + rng_int(&r, 8), w % 2 ? 2 : 0, 3, 3.0f);
    s = iw_scene(&W);
    ms = tm_scene(&W.merged, NULL);
    tm_bounds(&W.merged, lo, hi);
    mag = fmax(fmax(fabs(lo[0]), fabs(hi[0])), fmax(fmax(fabs(lo[1]), fabs(hi[1])), fmax(fabs(lo[2]), fabs(hi[2]))));
    for (k = 0; s && ms && k < RK_COUNT; k++) {
      pk_fill(p, &r, ARPR_PACKET_MAX, k, &W.merged, 0);
      trace_ref(s, p, ri, NULL);
      trace_ref(ms, p, rm, NULL);
      for (i = 0; i < p->count; i++) {
        uint32_t mi = ARPR_NO_HIT, mt = ARPR_NO_HIT, j;
        rays++;
        if (rm->tri[i] != ARPR_NO_HIT)
          for (j = 0; j < (uint32_t)W.ni; j++)
            if (rm->tri[i] >= W.first[j] && rm->tri[i] < W.first[j + 1]) { mi = W.in[j].id; mt = rm->tri[i] - W.first[j]; }
        if (mi == ri->inst[i] && mt == ri->tri[i]) {
          agree += mt != ARPR_NO_HIT;
          if (mt != ARPR_NO_HIT) {
            double o[3], d[3], c, te, dm;
            o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
            d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
            te = i_plane_t(&W.merged, rm->tri[i], o, d, &c);
            dm = fmax(fabs(d[0]), fmax(fabs(d[1]), fabs(d[2])));
            if (c > 0.05) {
              double bound = ldexp(1.0, -16) * (fabs(te) + (mag + fmax(fabs(o[0]), fmax(fabs(o[1]), fabs(o[2])))) / dm) / c;
              tchecked++;
              CHECKF(fabs(ri->tmax[i] - te) <= bound, "world %d ray %d: t %a, exact %a, bound %g", w, i, ri->tmax[i], te, bound);
            }
          }
          continue;
        }
        /* disagreement: allowed only where either answer is ambiguous */
        if (i_disagree_ok(ms, p, ri, rm, i)) {
          amb++;
          continue;
        }
        CHECKF(0, "world %d ray %d: merged inst %u tri %u t %a, instances inst %u tri %u t %a", w, i, mi, mt,
               rm->tmax[i], ri->inst[i], ri->tri[i], ri->tmax[i]);
        print_ray(p, i);
      }
    }
    arpr_scene_destroy(s);
    arpr_scene_destroy(ms);
    iw_free(&W);
  }
  printf("  %ld rays: %ld hits agree (%ld t checked), %ld ambiguous\n", rays, agree, tchecked, amb);
  CHECK(agree > rays / 10 && tchecked > agree / 2);
  CHECKF(amb * 100 <= rays, "%ld ambiguous of %ld", amb, rays);
  free(p); free(ri); free(rm);
}

/* A translated instance (3x3 part the identity: its inverse is exact, so
   the object ray is (float)(o - b) computed in double, which this test
   repeats) answers as its scene traced with that ray, bit for bit: rays
   from far away (up to 2^14 times the mesh) aimed at the vertices and
   edges, where the world ray and the rounded object ray can fall on
   either side of the world box. */
void test_instances_translation_exact(void) {
  arpr_packet *p = pk_new(), *g = pk_new();
  rng r = { 12010 };
  long hits = 0, rays = 0;
  int w, i, k, mi;
  for (w = 0; w < scaled(12, 6); w++) {
    tmesh m = { 0 };
    arpr_scene *base, *s = NULL;
    arpr_instance in;
    float far = ldexpf(1.0f, 4 + w % 11);
    i_base(&m, &r, w);
    base = tm_scene(&m, NULL);
    memset(&in, 0, sizeof in);
    in.scene = base;
    in.transform[0] = in.transform[5] = in.transform[10] = 1;
    for (k = 0; k < 3; k++) in.transform[4 * k + 3] = rng_range(&r, -3, 3) + 0.1f;
    in.mask = 1;
    CHECK(arpr_scene_create_instances(&s, &in, 1, NULL) == ARPR_OK);
    p->count = ARPR_PACKET_MAX;
    for (i = 0; i < p->count; i++) {
      uint32_t t = (uint32_t)rng_int(&r, (int)m.nt), *ix = m.ix + 3 * t;
      float o[3], d[3], a = rng_int(&r, 2) ? 0.5f : 0.0f;
      for (k = 0; k < 3; k++) {
        float q = (float)((double)(m.p[3 * ix[0] + k] * (1 - a) + m.p[3 * ix[1] + k] * a) + in.transform[4 * k + 3]);
        o[k] = q + far * rng_range(&r, -1, 1);
        d[k] = q - o[k];
      }
      pk_ray(p, i, o, d, 0, INFINITY);
    }
    for (mi = 0; s && mi < 6; mi++) {
      *g = *p;
      if (mi == 5) CHECK(arpr_intersect_reference(s, g) == ARPR_OK);
      else CHECK(arpr_intersect(s, g, all_modes[mi], NULL) == ARPR_OK);
      for (i = 0; i < p->count; i++) {
        arpr_ray q;
        arpr_hit h;
        memset(&q, 0, sizeof q);
        q.org[0] = p->ox[i]; q.org[1] = p->oy[i]; q.org[2] = p->oz[i];
        q.dir[0] = p->dx[i]; q.dir[1] = p->dy[i]; q.dir[2] = p->dz[i];
        q.tmax = INFINITY;
        for (k = 0; k < 3; k++) q.org[k] = (float)((double)q.org[k] - (double)in.transform[4 * k + 3]);
        arpr_intersect1(base, &q, &h);
        hits += h.tri != ARPR_NO_HIT;
        rays++;
        CHECKF(g->tri[i] == h.tri && same_f(g->tmax[i], h.t) && same_f(g->u[i], h.u) && same_f(g->v[i], h.v) &&
                   g->inst[i] == (h.tri == ARPR_NO_HIT ? ARPR_NO_HIT : 0u),
               "world %d %s ray %d: instance tri %u t %a, object ray tri %u t %a", w,
               mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), i, g->tri[i], g->tmax[i], h.tri, h.t);
      }
    }
    arpr_scene_destroy(s);
    arpr_scene_destroy(base);
    tm_free(&m);
  }
  printf("  %ld rays, %ld hits\n", rays, hits);
  CHECK(hits > rays / 4);
  free(p); free(g);
}

/* ---- masks ---- */

/* A ray with mask m sees the instances whose mask it selects: the answers
   of a scene of only those (in the same order), bit for bit. */
void test_instances_masks(void) {
  arpr_packet *p = pk_new(), *a = pk_new(), *b = pk_new();
  rng r = { 12004 };
  long hits = 0, masked_out = 0;
  int w, k, i;
  for (w = 0; w < scaled(6, 3); w++) {
    iworld W;
    arpr_scene *s = NULL;
    iw_make(&W, &r, 2, 8, w % 2 ? 2 : 0, 3, 2.0f);
    s = iw_scene(&W);
    for (k = 0; s && k < 6; k++) {
      uint32_t mask = k == 0 ? 0x5u : rng_u32(&r) & 0xFFu;
      arpr_instance sub[16];
      arpr_scene *ss = NULL;
      int n = 0, mi;
      for (i = 0; i < W.ni; i++)
        if (W.in[i].mask & mask) sub[n++] = W.in[i];
      pk_fill(p, &r, ARPR_PACKET_MAX, RK_TOWARD, &W.merged, 0);
      for (i = 0; i < p->count; i++) p->mask[i] = mask;
      for (mi = 0; mi < 6; mi++) {
        *a = *p;
        if (mi == 5) CHECK(arpr_intersect_reference(s, a) == ARPR_OK);
        else CHECK(arpr_intersect(s, a, all_modes[mi], NULL) == ARPR_OK);
        if (n == 0) {
          for (i = 0; i < p->count; i++) CHECK(a->tri[i] == ARPR_NO_HIT);
          continue;
        }
        if (!ss) CHECK(arpr_scene_create_instances(&ss, sub, (uint32_t)n, NULL) == ARPR_OK);
        *b = *p;
        for (i = 0; i < p->count; i++) b->mask[i] = 0;
        CHECK(ss && arpr_intersect_reference(ss, b) == ARPR_OK);
        for (i = 0; i < p->count; i++) {
          hits += a->tri[i] != ARPR_NO_HIT;
          CHECKF(i_same(a, b, i), "mask %x %s ray %d: tri %u inst %u, subset scene tri %u inst %u", mask,
                 mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), i, a->tri[i], a->inst[i], b->tri[i],
                 b->inst[i]);
        }
      }
      /* the unmasked rays hit what the masked ones may not */
      *a = *p;
      for (i = 0; i < p->count; i++) a->mask[i] = 0;
      arpr_intersect(s, a, ARPR_MODE_ADAPTIVE, NULL);
      *b = *p;
      arpr_intersect(s, b, ARPR_MODE_ADAPTIVE, NULL);
      for (i = 0; i < p->count; i++) masked_out += a->tri[i] != ARPR_NO_HIT && b->tri[i] == ARPR_NO_HIT;
      arpr_scene_destroy(ss);
    }
    arpr_scene_destroy(s);
    iw_free(&W);
  }
  printf("  %ld masked hits, %ld hits masked out\n", hits, masked_out);
  CHECK(hits > 0 && masked_out > 0);
  free(p); free(a); free(b);
}

/* ---- update ---- */

void test_instances_update(void) {
  arpr_packet *p = pk_new(), *a = pk_new(), *b = pk_new();
  rng r = { 12005 };
  long hits = 0;
  int w, k, i, mi;
  for (w = 0; w < scaled(4, 2); w++) {
    iworld W, W2;
    arpr_scene *s, *fresh = NULL, *plain;
    arpr_instance moved[16];
    iw_make(&W, &r, 2, 6, w % 2 ? 2 : 0, 3, 2.0f);
    iw_make(&W2, &r, 2, 6, 0, 3, 3.0f); /* new transforms, and other scenes */
    s = iw_scene(&W);
    for (i = 0; i < W.ni; i++) {
      moved[i] = W2.in[i];
      if (i % 2) moved[i].scene = W.in[i].scene; /* some keep their scene */
      moved[i].mask = 0xFFu;
      moved[i].id = 50 + (uint32_t)i;
    }
    CHECK(arpr_scene_update_instances(s, moved, (uint32_t)W.ni - 1) == ARPR_ERR_BAD_OPTION);
    plain = W.bs[0];
    CHECK(arpr_scene_update_instances(plain, moved, (uint32_t)W.ni) == ARPR_ERR_KIND);
    CHECK(arpr_scene_update_instances(NULL, moved, (uint32_t)W.ni) == ARPR_ERR_NULL);
    CHECK(arpr_scene_update_instances(s, NULL, (uint32_t)W.ni) == ARPR_ERR_NULL);
    CHECK(arpr_scene_update_instances(s, moved, (uint32_t)W.ni) == ARPR_OK);
    CHECK(arpr_scene_validate(s) == ARPR_OK);
    CHECK(arpr_scene_create_instances(&fresh, moved, (uint32_t)W.ni, NULL) == ARPR_OK);
    for (k = 0; fresh && k < RK_COUNT; k++) {
      pk_fill(p, &r, ARPR_PACKET_MAX, k, &W2.merged, 0);
      for (mi = 0; mi < 5; mi++) {
        *a = *p; *b = *p;
        CHECK(arpr_intersect(s, a, all_modes[mi], NULL) == ARPR_OK);
        CHECK(arpr_intersect(fresh, b, all_modes[mi], NULL) == ARPR_OK);
        for (i = 0; i < p->count; i++) {
          hits += a->tri[i] != ARPR_NO_HIT;
          CHECKF(i_same(a, b, i), "update %d ray %d: tri %u inst %u, fresh tri %u inst %u", w, i, a->tri[i],
                 a->inst[i], b->tri[i], b->inst[i]);
        }
      }
    }
    /* a failed update leaves the scene as it was */
    moved[3].transform[5] = NAN;
    CHECK(arpr_scene_update_instances(s, moved, (uint32_t)W.ni) == ARPR_ERR_TRANSFORM);
    pk_fill(p, &r, ARPR_PACKET_MAX, RK_TOWARD, &W2.merged, 0);
    *a = *p; *b = *p;
    arpr_intersect(s, a, ARPR_MODE_ADAPTIVE, NULL);
    arpr_intersect(fresh, b, ARPR_MODE_ADAPTIVE, NULL);
    for (i = 0; i < p->count; i++) CHECK(i_same(a, b, i));
    arpr_scene_destroy(fresh);
    arpr_scene_destroy(s);
    iw_free(&W);
    iw_free(&W2);
  }
  printf("  %ld hits\n", hits);
  CHECK(hits > 0);
  free(p); free(a); free(b);
}

/* ---- bad input, allocation failures, calls for plain scenes ---- */

typedef struct i_alloc { long calls, fail_at, live; } i_alloc;
static void *i_malloc(size_t n, void *user) {
  i_alloc *c = (i_alloc *)user;
  if (++c->calls == c->fail_at) return NULL;
  c->live++;
  return malloc(n);
}
static void i_freefn(void *ptr, void *user) {
  ((i_alloc *)user)->live--;
  free(ptr);
}

void test_instances_bad_input(void) {
  iworld W;
  rng r = { 12006 };
  arpr_instance bad[16];
  arpr_scene *s = (arpr_scene *)&r, *ok = NULL;
  arpr_scene_options o;
  arpr_scene_info info;
  i_alloc c;
  float v0[3], n[3], out[3] = { 1, 2, 3 }, dir[3] = { 0, 0, 1 };
  long k, calls;
  int i;
  iw_make(&W, &r, 2, 4, 0, 3, 2.0f);
#define I_BAD(expr, want) do { s = (arpr_scene *)&r; CHECK((expr) == (want)); CHECK(s == NULL); } while (0)
  I_BAD(arpr_scene_create_instances(&s, W.in, 0, NULL), ARPR_ERR_EMPTY);
  I_BAD(arpr_scene_create_instances(&s, NULL, 3, NULL), ARPR_ERR_NULL);
  CHECK(arpr_scene_create_instances(NULL, W.in, 3, NULL) == ARPR_ERR_NULL);
  memcpy(bad, W.in, sizeof bad);
  bad[2].scene = NULL;
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_NULL);
  memcpy(bad, W.in, sizeof bad);
  for (i = 0; i < 12; i++) bad[1].transform[i] = 0;
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_TRANSFORM);
  memcpy(bad, W.in, sizeof bad);
  bad[1].transform[4] = bad[1].transform[0]; bad[1].transform[5] = bad[1].transform[1];
  bad[1].transform[6] = bad[1].transform[2]; /* two equal rows: singular */
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_TRANSFORM);
  memcpy(bad, W.in, sizeof bad);
  bad[3].transform[3] = NAN;
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_TRANSFORM);
  memcpy(bad, W.in, sizeof bad);
  bad[0].transform[10] = INFINITY;
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_TRANSFORM);
  memcpy(bad, W.in, sizeof bad);
  bad[0].transform[0] *= 1e7f; /* condition number above 2^20 */
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_TRANSFORM);
  memset(&o, 0, sizeof o);
  o.bins = 3;
  I_BAD(arpr_scene_create_instances(&s, W.in, 4, &o), ARPR_ERR_BAD_OPTION);
  CHECK(arpr_scene_create_instances(&ok, W.in, 4, NULL) == ARPR_OK);
  memcpy(bad, W.in, sizeof bad);
  bad[1].scene = ok;
  I_BAD(arpr_scene_create_instances(&s, bad, 4, NULL), ARPR_ERR_NESTED);
  CHECK(arpr_instance_hit_origin(&bad[1], 0, 0.2f, 0.2f, dir, out) == ARPR_ERR_KIND);
  /* calls for plain scenes */
  CHECK(arpr_scene_get_triangle(ok, 0, v0, v0, v0) == ARPR_ERR_KIND);
  CHECK(arpr_scene_get_normal(ok, 0, n) == ARPR_ERR_KIND);
  CHECK(arpr_hit_origin(ok, 0, 0.2f, 0.2f, dir, out) == ARPR_ERR_KIND);
  CHECK(out[0] == 1 && out[1] == 2 && out[2] == 3);
  CHECK(arpr_scene_get_info(ok, &info) == ARPR_OK);
  CHECK(info.triangle_count == W.merged.nt && info.branching == 2 && info.leaf_count == 4);
  CHECK(info.bounds_min[0] < info.bounds_max[0] && info.bytes > 0);
  CHECK(arpr_scene_validate(ok) == ARPR_OK);
  arpr_scene_destroy(ok);
  /* every allocation failing in turn: a status, nothing left */
  memset(&c, 0, sizeof c);
  memset(&o, 0, sizeof o);
  o.allocator.alloc = i_malloc; o.allocator.free = i_freefn; o.allocator.user = &c;
  CHECK(arpr_scene_create_instances(&ok, W.in, 4, &o) == ARPR_OK);
  arpr_scene_destroy(ok);
  calls = c.calls;
  CHECK(calls >= 2 && c.live == 0);
  for (k = 1; k <= calls; k++) {
    memset(&c, 0, sizeof c);
    c.fail_at = k;
    I_BAD(arpr_scene_create_instances(&s, W.in, 4, &o), ARPR_ERR_OUT_OF_MEMORY);
    CHECKF(c.live == 0, "allocation %ld failed: %ld blocks left", k, c.live);
  }
  memset(&c, 0, sizeof c);
  CHECK(arpr_scene_create_instances(&ok, W.in, 4, &o) == ARPR_OK);
  c.fail_at = c.calls + 1;
  CHECK(arpr_scene_update_instances(ok, W.in, 4) == ARPR_ERR_OUT_OF_MEMORY);
  CHECK(arpr_scene_validate(ok) == ARPR_OK);
  arpr_scene_destroy(ok);
  CHECK(c.live == 0);
#undef I_BAD
  iw_free(&W);
}

/* An instance of a scene with only degenerate triangles is never hit; the
   others are. */
void test_instances_empty_scene(void) {
  float pos[9] = { 0, 0, 0, 1, 1, 1, 2, 2, 2 };
  uint32_t ix[3] = { 0, 1, 2 };
  iworld W;
  rng r = { 12007 };
  arpr_scene *flat = NULL, *s = NULL;
  arpr_instance in[2];
  arpr_packet *p = pk_new();
  long hits = 0;
  int i;
  iw_make(&W, &r, 1, 1, 0, 0, 0.0f);
  CHECK(arpr_scene_create(&flat, pos, 3, ix, 1, NULL) == ARPR_OK);
  in[0] = W.in[0];
  in[1] = W.in[0];
  in[0].scene = flat;
  CHECK(arpr_scene_create_instances(&s, in, 2, NULL) == ARPR_OK);
  CHECK(arpr_scene_validate(s) == ARPR_OK);
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_TOWARD, &W.merged, 0);
  i_all_paths(s, p, "with an empty instance", &hits);
  arpr_intersect(s, p, ARPR_MODE_ADAPTIVE, NULL);
  for (i = 0; i < p->count; i++) CHECK(p->inst[i] == ARPR_NO_HIT || p->inst[i] == in[1].id);
  CHECK(hits > 0);
  in[1].scene = flat;
  CHECK(arpr_scene_update_instances(s, in, 2) == ARPR_OK);
  CHECK(arpr_scene_validate(s) == ARPR_OK);
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_TOWARD, &W.merged, 0);
  CHECK(arpr_intersect(s, p, ARPR_MODE_PACKET, NULL) == ARPR_OK);
  for (i = 0; i < p->count; i++) CHECK(p->tri[i] == ARPR_NO_HIT);
  { /* scaled and turned (the empty box must not become a huge world box) */
    static const float turn[12] = { 0, 0, 2, 5, 0, 2, 0, -1, -2, 0, 0, 3 };
    arpr_scene_info info;
    memcpy(in[0].transform, turn, sizeof turn);
    memcpy(in[1].transform, turn, sizeof turn);
    CHECK(arpr_scene_update_instances(s, in, 2) == ARPR_OK);
    CHECK(arpr_scene_get_info(s, &info) == ARPR_OK && arpr_scene_validate(s) == ARPR_OK);
    CHECKF(!(info.bounds_max[0] > 1e30f) && !(info.bounds_min[0] < -1e30f), "bounds %g..%g", info.bounds_min[0],
           info.bounds_max[0]);
    arpr_scene_destroy(s);
    s = NULL;
    CHECK(arpr_scene_create_instances(&s, in, 2, NULL) == ARPR_OK && s);
  }
  arpr_scene_destroy(s);
  arpr_scene_destroy(flat);
  iw_free(&W);
  free(p);
}

/* ---- secondary rays off instances ---- */

/* Large tilted quads (two triangles) instanced with scale, rotation,
   mirroring and translations up to 1e5: a ray from each primary hit,
   started at arpr_instance_hit_origin, never hits the triangle it leaves
   (with tmin = 0), into either hemisphere. */
void test_instances_hit_origin(void) {
  static const float offs[4] = { 0.0f, 37.0f, 3000.0f, 100000.0f };
  float pos[12] = { -500, -3, -500, 500, 3, -500, 500, 40, 500, -500, -2, 500 };
  uint32_t ix[6] = { 0, 1, 2, 0, 2, 3 };
  rng r = { 12008 };
  arpr_scene *floor = NULL, *s = NULL;
  arpr_instance in[4];
  long prim = 0, sec = 0, self = 0, naive_self = 0, disagree = 0;
  int o, j, i;
  CHECK(arpr_scene_create(&floor, pos, 4, ix, 2, NULL) == ARPR_OK);
  for (o = 0; floor && o < 4; o++) {
    for (j = 0; j < 4; j++) {
      in[j].scene = floor;
      i_xform(in[j].transform, &r, j, 1.0f);
      in[j].transform[3] += offs[o]; in[j].transform[7] += offs[o] * 0.5f; in[j].transform[11] -= offs[o];
      in[j].transform[7] += 2000.0f * (float)j; /* apart */
      in[j].mask = 0xFFFFFFFFu;
      in[j].id = (uint32_t)j;
    }
    CHECK(arpr_scene_create_instances(&s, in, 4, NULL) == ARPR_OK);
    for (i = 0; s && i < scaled(2000, 400); i++) {
      const arpr_instance *I;
      arpr_ray ray, b;
      arpr_hit h, h2;
      float target[3], d[3];
      int k, jj = rng_int(&r, 4), tri = rng_int(&r, 2);
      float u = rng_f01(&r), v = rng_f01(&r) * (1 - u);
      const float *A = pos + 3 * ix[3 * tri], *B = pos + 3 * ix[3 * tri + 1], *C = pos + 3 * ix[3 * tri + 2];
      for (k = 0; k < 3; k++) { /* a point on the triangle, in world space */
        double q0 = (1.0 - u - v) * A[0] + u * B[0] + v * C[0], q1 = (1.0 - u - v) * A[1] + u * B[1] + v * C[1];
        double q2 = (1.0 - u - v) * A[2] + u * B[2] + v * C[2];
        const float *M = in[jj].transform + 4 * k;
        target[k] = (float)(M[0] * q0 + M[1] * q1 + M[2] * q2 + M[3]);
      }
      rng_dir(&r, d);
      memset(&ray, 0, sizeof ray);
      for (k = 0; k < 3; k++) { ray.org[k] = target[k] - 300.0f * d[k]; ray.dir[k] = d[k]; }
      ray.tmax = INFINITY;
      if (!arpr_intersect1(s, &ray, &h)) continue;
      prim++;
      I = &in[h.inst];
      rng_dir(&r, b.dir);
      b.tmin = 0; b.tmax = INFINITY; b.mask = 0;
      CHECK(arpr_instance_hit_origin(I, h.tri, h.u, h.v, b.dir, b.org) == ARPR_OK);
      if (arpr_intersect1(s, &b, &h2)) {
        sec++;
        if (h2.inst == h.inst && h2.tri == h.tri) {
          if (self++ < 3) printf("  self-hit: offset %g inst %u tri %u t %a\n", offs[o], h.inst, h.tri, h2.t);
        }
      }
      disagree += arpr_occluded1(s, &b) != arpr_intersect1(s, &b, &h2);
      /* the plain hit point (no offset) does re-hit now and then */
      for (k = 0; k < 3; k++) b.org[k] = ray.org[k] + h.t * ray.dir[k];
      naive_self += arpr_intersect1(s, &b, &h2) && h2.inst == h.inst && h2.tri == h.tri;
    }
    arpr_scene_destroy(s);
    s = NULL;
  }
  printf("  %ld primary hits, %ld secondary hits, %ld self-hits (%ld without the offset)\n", prim, sec, self,
         naive_self);
  CHECK(prim > 100 && sec > 0);
  CHECK(self == 0 && disagree == 0);
  CHECK(naive_self > 0); /* the test can tell */
  arpr_scene_destroy(floor);
}

/* ---- stack ---- */
#if defined(__SANITIZE_ADDRESS__)
#define I_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define I_ASAN 1
#endif
#endif
#ifndef I_ASAN
#define I_ASAN 0
#endif

typedef struct i_job { const arpr_scene *s; const arpr_packet *in; int bad; } i_job;
static void *i_stack_run(void *arg) {
  i_job *j = (i_job *)arg;
  static arpr_packet g;
  int mi;
  for (mi = 0; mi < 6; mi++) {
    arpr_mode m = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
    g = *j->in;
    j->bad += arpr_intersect(j->s, &g, m, NULL) != ARPR_OK;
    g = *j->in;
    j->bad += arpr_occluded(j->s, &g, m, NULL) != ARPR_OK;
  }
  return NULL;
}

#define I_STACK (96 * 1024)
void test_instances_stack(void) {
  iworld W;
  rng r = { 12009 };
  arpr_packet *p = pk_new();
  arpr_scene *s;
  pthread_attr_t at;
  pthread_t th;
  i_job j;
  unsigned char *stack;
  size_t i;
  if (I_ASAN) { free(p); SKIP("the sanitizer's frames are larger"); }
  iw_make(&W, &r, 3, 12, 0, 3, 3.0f);
  s = iw_scene(&W);
  stack = (unsigned char *)malloc(I_STACK);
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_INCOHERENT, &W.merged, 0);
  memset(stack, 0xA5, I_STACK);
  j.s = s; j.in = p; j.bad = 0;
  CHECK(pthread_attr_init(&at) == 0);
  CHECK(pthread_attr_setstack(&at, stack, I_STACK) == 0);
  CHECK(pthread_create(&th, &at, i_stack_run, &j) == 0);
  CHECK(pthread_join(th, NULL) == 0);
  CHECK(j.bad == 0);
  for (i = 0; i < I_STACK && stack[i] == 0xA5; i++) {}
  printf("  stack used by all modes on an instance scene, %d lanes: %zu bytes\n", arpr_simd_width(), I_STACK - i);
  CHECKF(I_STACK - i < 80 * 1024, "%zu bytes of stack", I_STACK - i);
  pthread_attr_destroy(&at);
  arpr_scene_destroy(s);
  iw_free(&W);
  free(stack);
  free(p);
}

/* ---- front, back-face culling and filters through instances ---- */

/* A pure filter: rejects a quarter of the (instance, triangle) pairs. The
   merged scene's filter maps its triangle back to (instance id, triangle)
   and asks the same question. */
typedef struct i_flt { const iworld *w; long calls, rejected; } i_flt;
static int i_reject(uint32_t inst, uint32_t tri) { return ((inst * 2654435761u) ^ (tri * 40503u)) % 4u == 1u; }
static int i_filter_inst(void *user, uint32_t inst, uint32_t tri, float t, float u, float v) {
  i_flt *f = (i_flt *)user;
  (void)t; (void)u; (void)v;
  f->calls++;
  f->rejected += i_reject(inst, tri);
  return !i_reject(inst, tri);
}
static int i_filter_merged(void *user, uint32_t inst, uint32_t tri, float t, float u, float v) {
  i_flt *f = (i_flt *)user;
  int j;
  (void)t; (void)u; (void)v; (void)inst;
  for (j = 0; j < f->w->ni; j++)
    if (tri >= f->w->first[j] && tri < f->w->first[j + 1]) return !i_reject(f->w->in[j].id, tri - f->w->first[j]);
  return 1;
}

/* Instances of scenes made with cull_back and a filter, mirrored ones
   among them, against the same meshes transformed and merged into a plain
   scene with culling and the same filter (by the merged triangle's
   instance): the same instance, triangle and front flag where the answer
   is unambiguous; front is the world's winding, (v1-v0)x(v2-v0) of the
   transformed vertices (for a mirroring transform the opposite of the
   object's normal carried over); every path gives the same bits.
   An instance scene's own options refuse cull_back and filter. */
void test_instances_front_cull_filter(void) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *rm = pk_new(), *rn = pk_new();
  rng r = { 12011 };
  long hits = 0, agree = 0, amb = 0, culled = 0, backs = 0, flipped = 0, frontchk = 0, allhits = 0, nrays = 0;
  int w, k, i, worlds = scaled(6, 3);
  static i_flt fi, fm;
  for (w = 0; w < worlds; w++) {
    iworld W;
    arpr_scene_options o, om;
    arpr_scene *s, *ms, *plain;
    memset(&o, 0, sizeof o);
    o.cull_back = 1;
    o.filter = i_filter_inst;
    o.filter_user = &fi;
    iw_make_o(&W, &r, 1 + w % 3, 3 + rng_int(&r, 6), w % 2 ? 2 : 0, 3, 3.0f, &o);
    for (i = 0; i < W.ni; i++) {
      const float *m = W.in[i].transform;
      double det = m[0] * ((double)m[5] * m[10] - (double)m[6] * m[9]) - m[1] * ((double)m[4] * m[10] - (double)m[6] * m[8]) +
                   m[2] * ((double)m[4] * m[9] - (double)m[5] * m[8]);
      flipped += det < 0;
    }
    fi.w = fm.w = &W;
    s = iw_scene(&W);
    memset(&om, 0, sizeof om);
    om.cull_back = 1;
    om.filter = i_filter_merged;
    om.filter_user = &fm;
    ms = tm_scene(&W.merged, &om);
    plain = tm_scene(&W.merged, NULL);
    for (k = 0; s && ms && plain && k < RK_COUNT; k++) {
      pk_fill(p, &r, ARPR_PACKET_MAX, k, &W.merged, 0);
      nrays += p->count;
      i_all_paths(s, p, "cull+filter", &allhits);
      trace_ref(s, p, ri, NULL);
      trace_ref(ms, p, rm, NULL);
      trace_ref(plain, p, rn, NULL);
      for (i = 0; i < p->count; i++) {
        uint32_t mi = ARPR_NO_HIT, mt = ARPR_NO_HIT, j;
        if (rn->tri[i] != ARPR_NO_HIT && !rn->front[i]) backs++;
        if (rn->tri[i] != ARPR_NO_HIT && !rn->front[i] && rm->tri[i] != rn->tri[i]) culled++;
        if (rm->tri[i] != ARPR_NO_HIT)
          for (j = 0; j < (uint32_t)W.ni; j++)
            if (rm->tri[i] >= W.first[j] && rm->tri[i] < W.first[j + 1]) { mi = W.in[j].id; mt = rm->tri[i] - W.first[j]; }
        hits += ri->tri[i] != ARPR_NO_HIT;
        CHECKF(ri->tri[i] == ARPR_NO_HIT || ri->front[i], "world %d ray %d: a back face hit with culling", w, i);
        if (mi == ri->inst[i] && mt == ri->tri[i]) {
          if (mt != ARPR_NO_HIT) {
            double o3[3], d3[3], c;
            agree++;
            o3[0] = p->ox[i]; o3[1] = p->oy[i]; o3[2] = p->oz[i];
            d3[0] = p->dx[i]; d3[1] = p->dy[i]; d3[2] = p->dz[i];
            i_plane_t(&W.merged, rm->tri[i], o3, d3, &c);
            CHECKF(ri->front[i] == rm->front[i], "world %d ray %d: front %d, merged %d", w, i, ri->front[i], rm->front[i]);
            frontchk += c > 0.05;
          }
          continue;
        }
        if (i_disagree_ok(ms, p, ri, rm, i)) {
          amb++;
          continue;
        }
        CHECKF(0, "world %d ray %d: merged inst %u tri %u, instances inst %u tri %u", w, i, mi, mt, ri->inst[i],
               ri->tri[i]);
      }
    }
    arpr_scene_destroy(s);
    arpr_scene_destroy(ms);
    arpr_scene_destroy(plain);
    iw_free(&W);
  }
  printf("  %ld hits (%ld agree with the merged scene, %ld ambiguous), %ld back faces culled of %ld behind them, "
         "%ld mirrored instances, filter %ld calls %ld rejections\n",
         hits, agree, amb, culled, backs, flipped, fi.calls, fi.rejected);
  CHECK(hits > 500 && agree > hits / 2 && frontchk > agree / 2);
  CHECKF(culled > 50, "only %ld rays lost a back-face hit to culling", culled);
  CHECKF(flipped > 0 && fi.rejected > 50, "%ld mirrored instances, %ld rejections", flipped, fi.rejected);
  CHECKF(amb * 100 <= nrays, "%ld ambiguous of %ld rays", amb, nrays);
  { /* the instance scene's own options refuse culling and filters */
    iworld W;
    arpr_scene_options o;
    arpr_scene *s = (arpr_scene *)&W;
    iw_make(&W, &r, 1, 2, 0, 3, 1.0f);
    memset(&o, 0, sizeof o);
    o.cull_back = 1;
    CHECK(arpr_scene_create_instances(&s, W.in, 2, &o) == ARPR_ERR_BAD_OPTION && s == NULL);
    o.cull_back = 0;
    o.filter = i_filter_inst;
    CHECK(arpr_scene_create_instances(&s, W.in, 2, &o) == ARPR_ERR_BAD_OPTION && s == NULL);
    iw_free(&W);
  }
  free(p); free(ri); free(rm); free(rn);
}
