/* tests/test_quality.c - the quality of the trees and of the traversals:
   bounds, not answers (every other test checks answers).

   - test_quality_sah: the SAH cost (arpr_scene_info.sah_cost, C_trav =
     C_tri = 1) of the shipped scenes and of a fixed generated soup must stay
     within QUALITY_TOL of the cost the builder reached when these bounds
     were set. A builder change that makes the trees worse fails; one that
     makes them better also fails, so that the bound is moved on purpose:
     edit the table with the new value and the reason in a comment.
   - test_quality_counts (ARPR_STATS, config e): per ray box tests and
     triangle tests of every mode on a fixed workload of each scene (16x16
     tiles of primary rays from the scene's camera and one bounce of
     hash-chosen directions from their hits) against bounds set the same
     way. A traversal or builder change that makes a mode do more work
     fails.
   Every scene is built by counter_scene() (tests/util.c): the costs and
   counts are those of the binary tree. */
#include "util.h"
#include "obj.h"
#include <stdio.h>

#define QUALITY_TOL 0.005 /* relative; the builder is deterministic */

typedef struct qscene {
  const char *name;
  /* SAH cost of the binary tree (set in issue 9, commit of this file) */
  double sah;
  /* per ray box and triangle tests of SINGLE, SIMD, PACKET, ADAPTIVE,
     EXACT on the workload (same commit, config e: SSE, 4 lanes) */
  double box[5], tri[5];
  /* PACKET, ADAPTIVE, EXACT on the same workload: successful all-hit and
     all-miss tests (the work the interval tests save), compactions and
     reorder moves (the work reordering costs); same commit and config */
  double allhit_ok[3], allmiss_ok[3], compactions[3], moves[3];
} qscene;

static qscene table[3] = {
  /* issue 9: the bounds as the builder and traversals stood (arpr.h of
     commit 2affcc1); cornell 7940 rays, atrium 8167, soup 4491.
     Moved on purpose in issue 8 (the |t| > dt rule of the watertight test
     and arpr_offset_origin's step of 16 ulps of the point's largest
     coordinate): the bounce rays of cornell and atrium no longer re-hit
     their own surface at t ~ 0, so they travel on and do more work (e.g.
     atrium SINGLE 55.21 -> 55.83 box and 4.27 -> 4.90 triangle tests per
     ray). The SAH costs did not change (the builder rewrite of that issue
     gives the same trees); the soup's rays never left a surface. */
  { "scenes/cornell.obj", 12.8143,
    { 15.9489, 4.6756, 2.9239, 3.4514, 2.9417 }, { 3.1937, 1.3679, 1.3298, 0.9111, 0.8004 },
    { 0, 33, 94 }, { 97, 81, 95 }, { 0, 240, 583 }, { 0, 10426, 14656 } },
  { "scenes/atrium.obj", 42.6674,
    { 55.8292, 23.9680, 94.0637, 16.8214, 13.2562 }, { 4.8967, 3.1173, 3.1577, 2.4136, 2.0540 },
    { 0, 261, 574 }, { 524, 254, 440 }, { 0, 954, 23139 }, { 0, 31616, 56858 } },
  { "soup", 144.7165,
    { 23.6898, 9.5181, 14.9334, 8.1890, 5.3360 }, { 4.3549, 2.1060, 2.2153, 1.6740, 1.2841 },
    { 0, 64, 422 }, { 327, 54, 229 }, { 0, 460, 2867 }, { 0, 9078, 16952 } },
};

static int load(int which, tmesh *m, obj_mesh *om) {
  char err[512];
  memset(m, 0, sizeof *m);
  memset(om, 0, sizeof *om);
  if (which == 2) {
    rng r = { 99 };
    gen_soup(m, &r, 3000, -10, 10, 1.5f);
    return 1;
  }
  if (obj_load(table[which].name, om, err, sizeof err) != 0) { CHECKF(0, "%s", err); return 0; }
  m->p = om->positions; m->nv = om->vertex_count;
  m->ix = om->indices; m->nt = om->triangle_count;
  return 1;
}
static void unload(int which, tmesh *m, obj_mesh *om) {
  if (which == 2) tm_free(m);
  else obj_free(om);
}

static int near(double got, double want) {
  return fabs(got - want) <= QUALITY_TOL * fabs(want);
}

void test_quality_sah(void) {
  int w;
  for (w = 0; w < 3; w++) {
    tmesh m;
    obj_mesh om;
    arpr_scene *s;
    arpr_scene_info in;
    if (!load(w, &m, &om)) continue;
    s = counter_scene(&m, NULL);
    if (s && arpr_scene_get_info(s, &in) == ARPR_OK) {
      printf("  %s: sah %.4f\n", table[w].name, in.sah_cost);
      CHECKF(near(in.sah_cost, table[w].sah), "%s: SAH cost %.4f, bound %.4f +- %.1f%%%s", table[w].name,
             in.sah_cost, table[w].sah, 100 * QUALITY_TOL,
             in.sah_cost < table[w].sah ? " (better trees: move the bound, with the reason)" : " (worse trees)");
      CHECK(arpr_scene_validate(s) == ARPR_OK);
    }
    arpr_scene_destroy(s);
    unload(w, &m, &om);
  }
}

/* hash of (i, salt) to [0,1) */
static float hash01(uint32_t i, uint32_t salt) {
  uint32_t h = i * 0x9E3779B9u ^ salt * 0x85EBCA6Bu;
  h ^= h >> 16; h *= 0x7FEB352Du; h ^= h >> 15; h *= 0x846CA68Bu; h ^= h >> 16;
  return (float)(h >> 8) * (1.0f / 16777216.0f);
}

/* primary rays of a 64x64 image in 16x16 tiles (packet t) from the camera
   of the OBJ file, or from outside the bounds looking at the centre */
static void primary(const tmesh *m, const obj_mesh *om, int tile, arpr_packet *p) {
  float lo[3], hi[3], eye[3], at[3], f[3], u[3], v[3], up[3] = { 0, 1, 0 }, len, fov = 60;
  int i, k;
  tm_bounds(m, lo, hi);
  if (om && om->has_camera) {
    for (k = 0; k < 3; k++) { eye[k] = om->camera[k]; at[k] = om->camera[3 + k]; }
    fov = om->camera[6];
  } else {
    for (k = 0; k < 3; k++) { at[k] = 0.5f * (lo[k] + hi[k]); eye[k] = at[k]; }
    eye[2] = hi[2] + 2 * (hi[2] - lo[2]);
  }
  for (k = 0; k < 3; k++) f[k] = at[k] - eye[k];
  len = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (k = 0; k < 3; k++) f[k] /= len;
  u[0] = f[1] * up[2] - f[2] * up[1]; u[1] = f[2] * up[0] - f[0] * up[2]; u[2] = f[0] * up[1] - f[1] * up[0];
  len = sqrtf(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (k = 0; k < 3; k++) u[k] /= len;
  v[0] = u[1] * f[2] - u[2] * f[1]; v[1] = u[2] * f[0] - u[0] * f[2]; v[2] = u[0] * f[1] - u[1] * f[0];
  p->count = 256;
  for (i = 0; i < 256; i++) {
    int x = (tile % 4) * 16 + i % 16, y = (tile / 4) * 16 + i / 16;
    float sx = ((float)x + 0.5f) / 32 - 1, sy = 1 - ((float)y + 0.5f) / 32, t = tanf(fov * 3.14159265f / 360), d[3];
    for (k = 0; k < 3; k++) d[k] = f[k] + sx * t * u[k] + sy * t * v[k];
    pk_ray(p, i, eye, d, 0, INFINITY);
  }
}

/* one bounce from the hits of p: hash-chosen directions on the side of the
   normal facing the ray's origin */
static void bounce(const arpr_scene *s, const arpr_packet *hit, int salt, arpr_packet *p) {
  int i, n = 0, k;
  for (i = 0; i < hit->count; i++) {
    float nrm[3], o[3], q[3], d[3], dn;
    if (hit->tri[i] == ARPR_NO_HIT) continue;
    arpr_scene_get_normal(s, hit->tri[i], nrm);
    q[0] = hit->ox[i] + hit->tmax[i] * hit->dx[i];
    q[1] = hit->oy[i] + hit->tmax[i] * hit->dy[i];
    q[2] = hit->oz[i] + hit->tmax[i] * hit->dz[i];
    if (nrm[0] * hit->dx[i] + nrm[1] * hit->dy[i] + nrm[2] * hit->dz[i] > 0)
      for (k = 0; k < 3; k++) nrm[k] = -nrm[k];
    for (k = 0; k < 3; k++) d[k] = 2 * hash01((uint32_t)i, (uint32_t)(salt * 3 + k)) - 1;
    dn = d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2];
    if (dn < 0) for (k = 0; k < 3; k++) d[k] -= 2 * dn * nrm[k];
    for (k = 0; k < 3; k++) d[k] += 0.01f * nrm[k];
    arpr_offset_origin(q, nrm, o);
    pk_ray(p, n++, o, d, 0, INFINITY);
  }
  p->count = n;
}

void test_quality_counts(void) {
  int w, mode;
  arpr_packet *p = pk_new(), *h = pk_new(), *b = pk_new();
  if (!arpr_stats_enabled()) { free(p); free(h); free(b); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W != 4) { free(p); free(h); free(b); SKIP("bounds set for the SSE back end (W = 4, config e)"); }
  for (w = 0; w < 3; w++) {
    tmesh m;
    obj_mesh om;
    arpr_scene *s;
    if (!load(w, &m, &om)) continue;
    s = counter_scene(&m, NULL);
    for (mode = 0; s && mode < 5; mode++) {
      arpr_stats st;
      int tile;
      double box, tri;
      arpr_stats_reset(&st);
      for (tile = 0; tile < 16; tile++) {
        primary(&m, w == 2 ? NULL : &om, tile, p);
        memcpy(h, p, sizeof *p);
        CHECK(arpr_intersect(s, h, all_modes[mode], &st) == ARPR_OK);
        bounce(s, h, tile, b);
        if (b->count) CHECK(arpr_intersect(s, b, all_modes[mode], &st) == ARPR_OK);
      }
      box = (double)st.box_tests / (double)st.rays;
      tri = (double)st.triangle_tests / (double)st.rays;
      printf("  %s %s: %lu rays, box %.4f tri %.4f per ray; interval %lu all-hit %lu/%lu all-miss %lu/%lu compactions %lu moves %lu\n",
             table[w].name, arpr_mode_name(all_modes[mode]), (unsigned long)st.rays, box, tri,
             (unsigned long)st.interval_tests, (unsigned long)st.allhit_success, (unsigned long)st.allhit_tests,
             (unsigned long)st.allmiss_success, (unsigned long)st.allmiss_tests, (unsigned long)st.compactions,
             (unsigned long)st.reorder_moves);
      CHECKF(near(box, table[w].box[mode]), "%s %s: %.4f box tests per ray, bound %.4f +- %.1f%%", table[w].name,
             arpr_mode_name(all_modes[mode]), box, table[w].box[mode], 100 * QUALITY_TOL);
      if (mode >= 2) {
        const char *mn = arpr_mode_name(all_modes[mode]);
        CHECKF(near((double)st.allhit_success, table[w].allhit_ok[mode - 2]), "%s %s: %lu all-hit successes, bound %.0f",
               table[w].name, mn, (unsigned long)st.allhit_success, table[w].allhit_ok[mode - 2]);
        CHECKF(near((double)st.allmiss_success, table[w].allmiss_ok[mode - 2]), "%s %s: %lu all-miss successes, bound %.0f",
               table[w].name, mn, (unsigned long)st.allmiss_success, table[w].allmiss_ok[mode - 2]);
        CHECKF(near((double)st.compactions, table[w].compactions[mode - 2]), "%s %s: %lu compactions, bound %.0f",
               table[w].name, mn, (unsigned long)st.compactions, table[w].compactions[mode - 2]);
        CHECKF(near((double)st.reorder_moves, table[w].moves[mode - 2]), "%s %s: %lu moves, bound %.0f",
               table[w].name, mn, (unsigned long)st.reorder_moves, table[w].moves[mode - 2]);
      }
      CHECKF(near(tri, table[w].tri[mode]), "%s %s: %.4f triangle tests per ray, bound %.4f +- %.1f%%", table[w].name,
             arpr_mode_name(all_modes[mode]), tri, table[w].tri[mode], 100 * QUALITY_TOL);
    }
    arpr_scene_destroy(s);
    unload(w, &m, &om);
  }
  free(p); free(h); free(b);
}
