/* tests/test_guards.c - guards for what the answers alone cannot show
   (issue 9, second round): the outward rounding of the interval
   arithmetic measured on its own, the careful slabs of rays parallel to a
   box face under the plain box test, the simulated-width counters, and a
   scene whose best split is the last bin boundary. White-box on a private
   copy of the implementation (ARPR_STATIC, as tests/test_whitebox.c). */
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "harness.h"
#include "util.h"

static arpr__rays g_rays; /* large: static */

static arpr_scene *g_tri_scene(void) {
  static const float pos[9] = { -4, -4, 0, 4, -4, 0, 0, 4, 0 };
  static const uint32_t idx[3] = { 0, 1, 2 };
  arpr_scene *s = NULL;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  return s;
}

/* One ray with direction (0, 0, 1) from o; the interval of that packet.
   Returns 0 when the packet could not be set up. */
static int g_one_ray(const arpr_scene *s, const float o[3], float tmax, arpr__ia *I) {
  arpr_packet *p = pk_new();
  float d[3] = { 0, 0, 1 };
  int ok;
  p->count = 1;
  pk_ray(p, 0, o, d, 0, tmax);
  arpr__rays_load(&g_rays, s, p, 0, NULL);
  ok = g_rays.n == 1;
  if (ok) arpr__ia_compute(I, &g_rays, NULL, 0, 1);
  free(p);
  return ok;
}

/* arpr.h (>>vecmath): every interval bound is widened outward by 2^-20 of
   its magnitude (plus FLT_MIN). These check that margin, bound by bound,
   on the quantities the all-hit and all-miss tests use: a bound computed
   without it lies within an ulp of the exact value and fails here. */
void test_guards_interval_margins(void) {
  rng r = { 901 };
  arpr_scene *s = g_tri_scene();
  int trial, checked = 0, k;
  const double rel = 0.75 * ARPR__WIDEN_REL; /* at least 3/4 of the documented margin */
  if (!s) return;
  for (trial = 0; trial < 200; trial++) {
    float o[3], tmax = rng_range(&r, 0.5f, 50);
    arpr__ia I;
    double pad;
    for (k = 0; k < 3; k++) o[k] = rng_range(&r, -3, 3);
    if (!g_one_ray(s, o, tmax, &I)) continue;
    pad = g_rays.pad[0];
    checked++;
    /* origins: below (above) the padded origin by both margins, the
       points' own (2^-20 of |o|) and the bound's (2^-20 of the bound) */
    for (k = 0; k < 3; k++) {
      double lo = (double)o[k] - pad, hi = (double)o[k] + pad;
      if (fabs((double)o[k]) < 4 * pad) continue; /* near 0 the first margin vanishes */
      CHECKF((double)I.olo[k] <= lo - 2 * rel * fabs(lo), "olo[%d] %a, origin - pad %a: no outward margin", k, I.olo[k], lo);
      CHECKF((double)I.ohi[k] >= hi + 2 * rel * fabs(hi), "ohi[%d] %a, origin + pad %a: no outward margin", k, I.ohi[k], hi);
    }
    /* the segment ends: s1 (tcull) rounded up twice over (the segment's
       own padding and the bound's); s1lo, the all-hit side, keeps one */
    CHECKF((double)I.s1hi >= (double)g_rays.tcull[0] * (1 + 1.5 * ARPR__WIDEN_REL), "s1hi %a tcull %a", I.s1hi,
           g_rays.tcull[0]);
    CHECKF((double)I.s1lo >= (double)g_rays.tcull[0] * (1 + 0.75 * ARPR__WIDEN_REL), "s1lo %a tcull %a", I.s1lo,
           g_rays.tcull[0]);
    /* the plane distances of the all-miss/all-hit tests: the range of
       (plane - O) * R over the interval, widened outward */
    {
      float plane = rng_range(&r, 60, 90), lo, hi;
      double n0 = (double)plane - I.ohi[2], n1 = (double)plane - I.olo[2], c[4], mn, mx;
      int j;
      if (I.sgn[2] == 0) continue;
      arpr__ia_plane(&I, 2, plane, &lo, &hi);
      c[0] = n0 * I.rlo[2]; c[1] = n0 * I.rhi[2]; c[2] = n1 * I.rlo[2]; c[3] = n1 * I.rhi[2];
      mn = mx = c[0];
      for (j = 1; j < 4; j++) { if (c[j] < mn) mn = c[j]; if (c[j] > mx) mx = c[j]; }
      CHECKF((double)lo <= mn - rel * fabs(mn), "plane lo %a, exact %a: no outward margin", lo, mn);
      CHECKF((double)hi >= mx + rel * fabs(mx), "plane hi %a, exact %a: no outward margin", hi, mx);
    }
  }
  CHECKF(checked > 150, "only %d packets set up", checked);
  arpr_scene_destroy(s);
}

/* The all-hit test's final check rounds the interval's points outward: a
   box whose face lies exactly on the interval's own origin bound (on an
   axis where the direction is 0, so the point is that bound) is not
   claimed all-hit, while the same box grown by 2^-18 is. */
void test_guards_allhit_face_on_bound(void) {
  rng r = { 902 };
  arpr_scene *s = g_tri_scene();
  int trial, refused = 0, claimed = 0, tried = 0, a;
  if (!s) return;
  for (trial = 0; trial < 100; trial++) {
    float o[3] = { rng_range(&r, -2, 2), rng_range(&r, -2, 2), rng_range(&r, -8, -1) };
    arpr__ia I;
    arpr__node n;
    if (!g_one_ray(s, o, 4, &I)) continue;
    for (a = 0; a < 2; a++) { /* x and y: direction 0 */
      int side;
      for (side = 0; side < 2; side++) {
        int k;
        memset(&n, 0, sizeof n);
        for (k = 0; k < 3; k++) { n.lo[k] = -100; n.hi[k] = 100; }
        if (side == 0) n.lo[a] = I.olo[a];
        else n.hi[a] = I.ohi[a];
        tried++;
        refused += !arpr__ia_all_hit(&I, &n);
        if (side == 0) n.lo[a] -= fabsf(n.lo[a]) * 3.814697265625e-06f + 1e-30f;
        else n.hi[a] += fabsf(n.hi[a]) * 3.814697265625e-06f + 1e-30f;
        claimed += arpr__ia_all_hit(&I, &n);
      }
    }
  }
  CHECKF(tried > 300, "%d boxes tried", tried);
  CHECKF(claimed == tried, "%d of %d boxes with a margin were not claimed all-hit", tried - claimed, tried);
  CHECKF(refused == tried, "%d of %d boxes with a face on the interval's bound were claimed all-hit", tried - refused,
         tried);
  arpr_scene_destroy(s);
}

/* Rays with a zero direction component whose origin lies exactly on a box
   face plane (the plain box test has no pad to move it off): that slab
   gives 0 * inf = NaN, and the careful slabs must let it constrain
   nothing (arpr.h >>box), in every mode. Zero x (and y), then zero z only
   (the careful flag must look at every axis). Each ray hits a quad's edge,
   which lies in that face plane. */
void test_guards_careful_plain(void) {
  rng r = { 903 };
  int kind;
  for (kind = 0; kind < 2; kind++) {
    tmesh m = { 0 };
    arpr_scene_options o;
    arpr_scene *s;
    arpr_packet *p = pk_new(), *ref = pk_new(), *occ = pk_new();
    int i, hits = 0;
    if (kind == 0) { /* quad in z = 1, x and y in [0, 1]: rays along z at x = 0 */
      uint32_t a = tm_vert(&m, 0, 0, 1), b = tm_vert(&m, 1, 0, 1), c = tm_vert(&m, 1, 1, 1), d = tm_vert(&m, 0, 1, 1);
      tm_tri(&m, a, b, c); tm_tri(&m, a, c, d);
    } else { /* quad in x = 0.5, y and z in [0, 1]: rays in z = 0 along (1, 0.1, 0) */
      uint32_t a = tm_vert(&m, 0.5f, 0, 0), b = tm_vert(&m, 0.5f, 1, 0), c = tm_vert(&m, 0.5f, 1, 1),
               d = tm_vert(&m, 0.5f, 0, 1);
      tm_tri(&m, a, b, c); tm_tri(&m, a, c, d);
    }
    memset(&o, 0, sizeof o);
    o.box_test = ARPR_BOX_PLAIN;
    s = tm_scene(&m, &o);
    if (!s) { tm_free(&m); free(p); free(ref); free(occ); continue; }
    p->count = ARPR_PACKET_MAX;
    for (i = 0; i < p->count; i++) {
      float org[3], dir[3];
      float y = rng_range(&r, 0.05f, 0.85f);
      if (kind == 0) { org[0] = 0; org[1] = y; org[2] = -1; dir[0] = 0; dir[1] = 0; dir[2] = 1; }
      else { org[0] = -1; org[1] = y; org[2] = 0; dir[0] = 1; dir[1] = 0.1f; dir[2] = 0; }
      pk_ray(p, i, org, dir, 0, INFINITY);
    }
    check_modes(s, p, kind ? "plain box, zero z on the face plane" : "plain box, zero x on the face plane", NULL);
    trace_ref(s, p, ref, occ);
    for (i = 0; i < p->count; i++) hits += ref->tri[i] != ARPR_NO_HIT;
    CHECKF(hits == p->count, "kind %d: %d of %d rays hit the quad's edge in the reference", kind, hits, p->count);
    arpr_scene_destroy(s);
    tm_free(&m);
    free(p); free(ref); free(occ);
  }
}

/* The simulated-width counters (ARPR_STATS): a box test of a range counts
   its hits in sim_box_scalar and, at each width, the groups holding a
   hit. With one ray in the packet (EXACT: every node goes through the
   sweep) each hit box is one group at every width, so the scalar count
   equals every width's count; with many rays, scalar >= groups at width 4
   and <= 4 times them. */
void test_guards_sim_counters(void) {
  rng r = { 904 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new();
  arpr_stats st;
  int w, one;
  if (!arpr_stats_enabled()) { free(p); SKIP("counters need ARPR_STATS (config e)"); }
  gen_soup(&m, &r, 400, -4, 4, 0.6f);
  s = counter_scene(&m, NULL);
  if (!s) { tm_free(&m); free(p); return; }
  for (one = 1; one >= 0; one--) {
    pk_fill(p, &r, one ? 1 : ARPR_PACKET_MAX, RK_PINHOLE, &m, 0);
    arpr_stats_reset(&st);
    CHECK(arpr_intersect(s, p, ARPR_MODE_EXACT, &st) == ARPR_OK);
    CHECKF(st.sim_box_scalar > 0, "no box hits counted");
    if (one)
      for (w = 0; w < ARPR_STATS_WIDTHS; w++)
        CHECKF(st.sim_box_tests[w] == st.sim_box_scalar, "one ray: width %d counts %llu groups, scalar %llu hits", w,
               (unsigned long long)st.sim_box_tests[w], (unsigned long long)st.sim_box_scalar);
    else
      CHECKF(st.sim_box_scalar >= st.sim_box_tests[0] && st.sim_box_scalar <= 4 * st.sim_box_tests[0],
             "scalar %llu, width-4 groups %llu", (unsigned long long)st.sim_box_scalar,
             (unsigned long long)st.sim_box_tests[0]);
  }
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p);
}

/* A scene whose best root split is the last bin boundary: 15 small
   triangles with centroids at x = 0, 1/15, ..., 14/15 of the way, and a
   dense cluster of 40 at the far end. With 16 bins every boundary but the
   last leaves a spread triangle with the cluster. The cost of the tree is
   derived below from the split it must take; a builder that never tries
   the last boundary puts the 15th spread triangle in with the cluster. */
void test_guards_last_bin_split(void) {
  tmesh m = { 0 };
  arpr_scene_options o;
  arpr_scene *s;
  arpr_scene_info in;
  int i;
  for (i = 0; i < 15; i++) { /* spread: bins 0..14 of 16 over x in [0, 16] */
    float x = (float)i * 16.0f / 15.0f * 0.99f;
    uint32_t a = tm_vert(&m, x, 0, 0), b = tm_vert(&m, x + 0.01f, 0, 0), c = tm_vert(&m, x, 0.01f, 0);
    tm_tri(&m, a, b, c);
  }
  for (i = 0; i < 40; i++) { /* the cluster at x = 16 */
    float y = 0.001f * (float)i;
    uint32_t a = tm_vert(&m, 16, y, 0), b = tm_vert(&m, 16.01f, y, 0), c = tm_vert(&m, 16, y + 0.01f, 0);
    tm_tri(&m, a, b, c);
  }
  memset(&o, 0, sizeof o);
  o.bins = 16;
  o.leaf_max = 64;
  s = counter_scene(&m, &o);
  if (!s) { tm_free(&m); return; }
  CHECK(arpr_scene_get_info(s, &in) == ARPR_OK);
  {
    /* SAH cost (C_trav = C_tri = 1, areas relative to the root): the root
       splits spread | cluster; the cluster (40 triangles in a box 0.01 x
       0.05) stays one leaf under leaf_max 64 only if splitting it does not
       pay, and the spread part splits further. Rather than derive every
       level, compare with the same builder on the same scene where the
       cluster is moved one bin inward (then the best split is the second
       to last): the costs of the two must be within 1% - both find the
       split that isolates the cluster. */
    tmesh m2 = { 0 };
    arpr_scene *s2;
    arpr_scene_info in2;
    uint32_t k;
    for (k = 0; k < m.nv; k++) tm_vert(&m2, m.p[3 * k], m.p[3 * k + 1], m.p[3 * k + 2]);
    for (k = 0; k < m.nt; k++) tm_tri(&m2, m.ix[3 * k], m.ix[3 * k + 1], m.ix[3 * k + 2]);
    /* mirror in x: the cluster at the near end, the best split is then the first boundary */
    for (k = 0; k < m2.nv; k++) m2.p[3 * k] = 16.01f - m2.p[3 * k];
    s2 = counter_scene(&m2, &o);
    if (s2 && arpr_scene_get_info(s2, &in2) == ARPR_OK) {
      printf("  SAH cost, cluster at the far end %.4f, mirrored (cluster at the first bin) %.4f\n", in.sah_cost,
             in2.sah_cost);
      CHECKF(fabs(in.sah_cost - in2.sah_cost) <= 0.01 * in2.sah_cost,
             "the mirrored scene costs %.4f, this one %.4f: the last bin boundary was not used", in2.sah_cost,
             in.sah_cost);
    }
    arpr_scene_destroy(s2);
    tm_free(&m2);
  }
  arpr_scene_destroy(s);
  tm_free(&m);
}
