/* tests/test_refit.c - issue 12 part B: arpr_scene_refit and shared
   positions.
   - test_refit_matches_build: after random, large (one object moved far,
     the whole scene turned and moved) and scaling motions, a refitted
     scene answers every mode, the one-ray API, the streams and the
     reference bit for bit (front included) as a fresh arpr_scene_create
     of the new positions; branching 0, 2 and 8; plain scenes and scenes
     with culling and a filter; the trees stay valid and the info's bounds
     and degenerate count are the fresh build's;
   - test_refit_degenerate: refit to a state with degenerate triangles (points
     and segments, then all of them) and back; a scene created with
     degenerate triangles that a refit makes real hits them as a fresh build;
   - test_refit_errors: NULL, NaN/Inf and out-of-range positions are refused
     and leave the scene as it was (answers and info);
   - test_refit_shared: share_positions keeps the caller's array (the
     scene's bytes shrink by the copy), a refit with the same pointer after
     changing it in place, and with a new pointer, equals a fresh build;
     share_indices (alone and with share_positions) drops the index copy
     (12 bytes per triangle) and changes no answer. */
#include "util.h"
#include "obj.h"
#include <stdio.h>

static const int r_branchings[3] = { 0, 2, 8 };

static int r_keep_third(void *user, uint32_t inst, uint32_t tri, float t, float u, float v) {
  (void)user; (void)inst; (void)t; (void)u; (void)v;
  return tri % 3 != 1;
}

static void r_options(arpr_scene_options *o, int branching, int extras) {
  memset(o, 0, sizeof *o);
  o->branching = branching;
  if (extras) { o->cull_back = 1; o->filter = r_keep_third; }
}

/* scene sa (refitted to m's positions) against a fresh build of m with the
   same options: info, validity, every path's answers; returns hits seen */
static long r_compare(const arpr_scene *sa, const tmesh *m, const arpr_scene_options *o, rng *r, const char *what) {
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new(), *ai = pk_new(), *ao = pk_new();
  arpr_scene *sb = tm_scene(m, o);
  arpr_scene_info ia, ib;
  long hits = 0;
  int k, i;
  CHECKF(sb != NULL, "%s: fresh build", what);
  CHECKF(arpr_scene_validate(sa) == ARPR_OK, "%s: the refitted tree is not valid", what);
  if (sb && arpr_scene_get_info(sa, &ia) == ARPR_OK && arpr_scene_get_info(sb, &ib) == ARPR_OK) {
    CHECKF(ia.degenerate_count == ib.degenerate_count, "%s: degenerate_count %u, fresh %u", what, ia.degenerate_count,
           ib.degenerate_count);
    for (k = 0; k < 3; k++)
      CHECKF(ia.bounds_min[k] == ib.bounds_min[k] && ia.bounds_max[k] == ib.bounds_max[k],
             "%s: bounds axis %d [%g,%g], fresh [%g,%g]", what, k, ia.bounds_min[k], ia.bounds_max[k],
             ib.bounds_min[k], ib.bounds_max[k]);
  }
  for (k = 0; sb && k < 4; k++) {
    static const int kinds[4] = { RK_INCOHERENT, RK_PINHOLE, RK_TOWARD, RK_MIXED };
    pk_fill(p, r, ARPR_PACKET_MAX, kinds[k], m, k == 3);
    trace_ref(sb, p, ri, ro);
    trace_ref(sa, p, ai, ao);
    for (i = 0; i < p->count; i++) {
      int ok = ai->tri[i] == ri->tri[i] && same_f(ai->tmax[i], ri->tmax[i]) && same_f(ai->u[i], ri->u[i]) &&
               same_f(ai->v[i], ri->v[i]) && ai->front[i] == ri->front[i] && ao->occluded[i] == ro->occluded[i];
      CHECKF(ok, "%s: reference ray %d: refit tri %u t %a, fresh tri %u t %a", what, i, ai->tri[i], ai->tmax[i],
             ri->tri[i], ri->tmax[i]);
      hits += ri->tri[i] != ARPR_NO_HIT;
    }
    check_expected(sa, p, ri, ro, what);
  }
  arpr_scene_destroy(sb);
  free(p); free(ri); free(ro); free(ai); free(ao);
  return hits;
}

/* the motions: 0 jitter, 1 one object (the first half of the vertices)
   moved far, 2 the whole scene turned and moved, 3 scaled up, 4 scaled down */
static void r_move(tmesh *m, const float *orig, int motion, rng *r) {
  uint32_t i;
  float c = cosf(0.7f), s = sinf(0.7f);
  for (i = 0; i < m->nv; i++) {
    float *v = m->p + 3 * i;
    const float *o = orig + 3 * i;
    int k;
    switch (motion) {
    case 0: for (k = 0; k < 3; k++) v[k] = o[k] + rng_range(r, -0.05f, 0.05f); break;
    case 1: for (k = 0; k < 3; k++) v[k] = o[k] + (i < m->nv / 2 ? (k == 0 ? 40.0f : 7.0f) : 0.0f); break;
    case 2: v[0] = c * o[0] - s * o[1] + 100; v[1] = s * o[0] + c * o[1] - 50; v[2] = o[2] + 3; break;
    case 3: for (k = 0; k < 3; k++) v[k] = o[k] * 1024.0f + 5; break;
    default: for (k = 0; k < 3; k++) v[k] = o[k] * 0.001f; break;
    }
  }
}

static void r_mesh(tmesh *m, rng *r, int which) {
  if (which == 0) gen_soup(m, r, scaled(600, 100), -3, 3, 0.8f);
  else if (which == 1) gen_sphere(m, 0.2f, 0.1f, -0.3f, 1.5f, 24, 12);
  else gen_grid(m, 10, 10, 0.1f, r);
}

void test_refit_matches_build(void) {
  long hits = 0;
  int which, b, extras, motion, refits = 0;
  char what[96];
  for (which = 0; which < 3; which++) {
    rng r = { 4242 + (uint64_t)which };
    tmesh m = { 0 };
    float *orig;
    r_mesh(&m, &r, which);
    orig = (float *)malloc(sizeof(float) * 3 * m.nv);
    memcpy(orig, m.p, sizeof(float) * 3 * m.nv);
    for (b = 0; b < 3; b++)
      for (extras = 0; extras < 2; extras++) {
        arpr_scene_options o;
        arpr_scene *s;
        r_options(&o, r_branchings[b], extras);
        memcpy(m.p, orig, sizeof(float) * 3 * m.nv);
        s = tm_scene(&m, &o);
        CHECK(s != NULL);
        for (motion = 0; s && motion < 5; motion++) {
          r_move(&m, orig, motion, &r);
          CHECK(arpr_scene_refit(s, m.p) == ARPR_OK);
          refits++;
          snprintf(what, sizeof what, "refit scene %d branching %d extras %d motion %d", which, r_branchings[b],
                   extras, motion);
          hits += r_compare(s, &m, &o, &r, what);
        }
        arpr_scene_destroy(s);
      }
    memcpy(m.p, orig, sizeof(float) * 3 * m.nv);
    free(orig);
    tm_free(&m);
  }
  CHECKF(hits > 10000, "%ld hits", hits);
  printf("  %d refits (jitter, one object moved, turned, scaled up and down): %ld hits, every path equals a fresh "
         "build bit for bit\n", refits, hits);
}

void test_refit_degenerate(void) {
  long hits = 0;
  int b, step;
  char what[96];
  for (b = 0; b < 3; b++) {
    rng r = { 77 };
    tmesh m = { 0 };
    float *orig;
    arpr_scene_options o;
    arpr_scene *s;
    arpr_scene_info in;
    uint32_t t;
    gen_soup(&m, &r, scaled(400, 100), -2, 2, 0.8f); /* no shared vertices */
    orig = (float *)malloc(sizeof(float) * 3 * m.nv);
    memcpy(orig, m.p, sizeof(float) * 3 * m.nv);
    r_options(&o, r_branchings[b], 0);
    /* created with every third triangle degenerate (a point or a segment) */
    for (t = 0; t < m.nt; t += 3) {
      float *v0 = m.p + 3 * m.ix[3 * t], *v1 = m.p + 3 * m.ix[3 * t + 1], *v2 = m.p + 3 * m.ix[3 * t + 2];
      memcpy(v2, t % 2 ? v0 : v1, sizeof(float) * 3);
      if (t % 2) memcpy(v1, v0, sizeof(float) * 3);
    }
    s = tm_scene(&m, &o);
    CHECK(s && arpr_scene_get_info(s, &in) == ARPR_OK && in.degenerate_count == (m.nt + 2) / 3);
    for (step = 0; s && step < 4; step++) {
      if (step == 0 || step == 2) memcpy(m.p, orig, sizeof(float) * 3 * m.nv); /* all real again */
      else if (step == 1) /* all degenerate: every vertex at one point */
        for (t = 0; t < 3 * m.nv; t++) m.p[t] = 0.5f;
      else /* half of them segments along x */
        for (t = 0; t < m.nt; t += 2) m.p[3 * m.ix[3 * t + 2] + 1] = m.p[3 * m.ix[3 * t] + 1] = m.p[3 * m.ix[3 * t + 1] + 1],
                                      m.p[3 * m.ix[3 * t + 2] + 2] = m.p[3 * m.ix[3 * t] + 2] = m.p[3 * m.ix[3 * t + 1] + 2];
      CHECK(arpr_scene_refit(s, m.p) == ARPR_OK);
      CHECK(arpr_scene_get_info(s, &in) == ARPR_OK);
      CHECKF(step != 1 || in.degenerate_count == m.nt, "step 1: degenerate_count %u of %u", in.degenerate_count, m.nt);
      CHECKF(step != 0 || in.degenerate_count == 0, "step 0: degenerate_count %u", in.degenerate_count);
      CHECKF(step != 3 || in.degenerate_count >= m.nt / 2, "step 3: degenerate_count %u", in.degenerate_count);
      snprintf(what, sizeof what, "degenerate refit branching %d step %d", r_branchings[b], step);
      hits += r_compare(s, &m, &o, &r, what);
    }
    arpr_scene_destroy(s);
    free(orig);
    tm_free(&m);
  }
  CHECKF(hits > 2000, "%ld hits", hits);
  printf("  created with degenerate triangles, refitted to real ones, to all degenerate, back and to half segments: "
         "%ld hits equal fresh builds\n", hits);
}

void test_refit_errors(void) {
  rng r = { 5 };
  tmesh m = { 0 };
  arpr_packet *p = pk_new(), *ri = pk_new(), *ro = pk_new();
  arpr_scene *s;
  arpr_scene_info before, after;
  float *bad;
  int k, i;
  long hits = 0;
  gen_soup(&m, &r, 300, -2, 2, 0.8f);
  s = tm_scene(&m, NULL);
  CHECK(s != NULL);
  if (!s) { tm_free(&m); free(p); free(ri); free(ro); return; }
  pk_fill(p, &r, ARPR_PACKET_MAX, RK_INCOHERENT, &m, 0);
  trace_ref(s, p, ri, ro);
  for (i = 0; i < p->count; i++) hits += ri->tri[i] != ARPR_NO_HIT;
  CHECK(hits > 20);
  CHECK(arpr_scene_get_info(s, &before) == ARPR_OK);
  bad = (float *)malloc(sizeof(float) * 3 * m.nv);
  CHECK(arpr_scene_refit(NULL, m.p) == ARPR_ERR_NULL);
  CHECK(arpr_scene_refit(s, NULL) == ARPR_ERR_NULL);
  for (k = 0; k < 5; k++) {
    arpr_status want = k < 2 ? ARPR_ERR_NONFINITE : ARPR_ERR_RANGE, got;
    for (i = 0; i < (int)(3 * m.nv); i++) bad[i] = m.p[i] * (k == 3 ? 1e-14f : 1.0f);
    if (k == 0) bad[3 * m.nv - 1] = NAN;
    if (k == 1) bad[7] = -INFINITY;
    if (k == 2) bad[3 * m.nv / 2] = 2.2e12f; /* beyond 2^40 */
    /* k == 3: the whole scene under 2^-40 across; k == 4 too, away from 0 */
    if (k == 4) for (i = 0; i < (int)(3 * m.nv); i++) bad[i] = 3e-12f + m.p[i] * 1e-14f;
    got = arpr_scene_refit(s, bad);
    CHECKF(got == want, "case %d: %s, want %s", k, arpr_status_string(got), arpr_status_string(want));
    CHECK(arpr_scene_get_info(s, &after) == ARPR_OK && memcmp(&before, &after, sizeof before) == 0);
    CHECK(arpr_scene_validate(s) == ARPR_OK);
    check_expected(s, p, ri, ro, "after a refused refit");
  }
  free(bad);
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(ri); free(ro);
}

/* bytes of the scene of m with and without shared positions, and with
   both arrays shared */
static void r_bytes(const tmesh *m, const char *name) {
  arpr_scene_options o;
  arpr_scene *a, *b, *c;
  arpr_scene_info ia, ib, ic;
  memset(&o, 0, sizeof o);
  a = tm_scene(m, &o);
  o.share_positions = 1;
  b = tm_scene(m, &o);
  o.share_indices = 1;
  c = tm_scene(m, &o);
  CHECK(a && b && c);
  if (a && b && c && arpr_scene_get_info(a, &ia) == ARPR_OK && arpr_scene_get_info(b, &ib) == ARPR_OK &&
      arpr_scene_get_info(c, &ic) == ARPR_OK) {
    size_t copy = ((size_t)12 * m->nv + 63) & ~(size_t)63;
    CHECKF(ia.bytes - ib.bytes == copy, "%s: %zu bytes copied, %zu shared (copy of %zu bytes)", name, ia.bytes, ib.bytes,
           copy);
    CHECKF(ib.bytes - ic.bytes == (size_t)12 * m->nt, "%s: %zu bytes with the index copy, %zu without", name, ib.bytes,
           ic.bytes);
    printf("  %s: %u triangles, %u vertices: %.1f bytes per triangle with the copies, %.1f positions shared (-%.1f), "
           "%.1f both shared\n", name, m->nt, m->nv, ia.bytes_per_triangle, ib.bytes_per_triangle,
           ia.bytes_per_triangle - ib.bytes_per_triangle, ic.bytes_per_triangle);
  }
  arpr_scene_destroy(a);
  arpr_scene_destroy(b);
  arpr_scene_destroy(c);
}

void test_refit_shared(void) {
  rng r = { 31 };
  tmesh m = { 0 };
  arpr_scene_options o;
  arpr_scene *s;
  float *orig, *other, v0[3], v1[3], v2[3];
  long hits = 0;
  int b, motion, si;
  char what[128];
  gen_sphere(&m, 0, 0, 0, 2.0f, 48, 24);
  r_bytes(&m, "sphere 48x24");
  orig = (float *)malloc(sizeof(float) * 3 * m.nv);
  memcpy(orig, m.p, sizeof(float) * 3 * m.nv);
  for (b = 0; b < 6; b++) {
    si = b & 1; /* the indices shared too on every other pass */
    r_options(&o, r_branchings[b / 2], 0);
    o.share_positions = 1;
    o.share_indices = si;
    memcpy(m.p, orig, sizeof(float) * 3 * m.nv);
    s = tm_scene(&m, &o);
    CHECK(s != NULL);
    for (motion = 0; s && motion < 3; motion++) { /* in place, the same pointer */
      r_move(&m, orig, motion, &r);
      CHECK(arpr_scene_refit(s, m.p) == ARPR_OK);
      CHECK(arpr_scene_get_triangle(s, 5, v0, v1, v2) == ARPR_OK &&
            memcmp(v0, m.p + 3 * m.ix[15], sizeof v0) == 0 && memcmp(v2, m.p + 3 * m.ix[17], sizeof v2) == 0);
      snprintf(what, sizeof what, "shared in place branching %d motion %d share_indices %d", r_branchings[b / 2],
               motion, si);
      hits += r_compare(s, &m, &o, &r, what);
    }
    /* a new array: the scene keeps that one (the old is freed at once) */
    other = (float *)malloc(sizeof(float) * 3 * m.nv);
    memcpy(other, orig, sizeof(float) * 3 * m.nv);
    CHECK(s && arpr_scene_refit(s, other) == ARPR_OK);
    free(m.p);
    m.p = other;
    CHECK(s && arpr_scene_get_triangle(s, 9, v0, v1, v2) == ARPR_OK && memcmp(v1, other + 3 * m.ix[28], sizeof v1) == 0);
    if (s) hits += r_compare(s, &m, &o, &r, "shared, a new array");
    arpr_scene_destroy(s);
  }
  CHECKF(hits > 3000, "%ld hits", hits);
  free(orig);
  tm_free(&m);
  {
    tmesh soup = { 0 };
    gen_soup(&soup, &r, 1000, -2, 2, 0.5f);
    r_bytes(&soup, "soup of 1000 (no shared vertices)");
    tm_free(&soup);
  }
  {
    static const char *const shipped[2] = { "scenes/cornell.obj", "scenes/atrium.obj" };
    int w;
    for (w = 0; w < 2; w++) {
      obj_mesh om;
      char err[256];
      tmesh sm;
      memset(&om, 0, sizeof om);
      if (obj_load(shipped[w], &om, err, sizeof err) != 0) { CHECKF(0, "%s", err); continue; }
      sm.p = om.positions; sm.nv = om.vertex_count; sm.ix = om.indices; sm.nt = om.triangle_count;
      r_bytes(&sm, shipped[w]);
      obj_free(&om);
    }
  }
}
