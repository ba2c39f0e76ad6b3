/* tests/test_tail.c - the tail masks: packets of every size 1..W+1 for each
   back-end width W in 1, 4, 8, 16 (sizes 1..17), in every mode and every
   configuration of tests/run.sh (so each back end runs them), against the
   reference; and ranges that end inside a SIMD group (switch_to_simd 0,
   thresholds 0 and 1, so that the packet modes' ranges keep partial
   groups). A lane past the end of a packet or of a range is either an
   inert padding record or a ray of another range: testing it as one of
   the range's own gives wrong answers or, in ARPR_STATS builds, counters
   that differ from the ones a range without the extra lane would give:
   with ARPR_STATS, SIMD's box tests of an n-ray packet against a one-leaf
   scene must be exactly ceil(n/W) (one register test per group: DESIGN.md
   "Counters"). */
#include "util.h"

void test_tail_sizes(void) {
  rng r = { 1234 };
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new();
  arpr_trace_options o[3];
  int n, kind, bad = 0;
  memset(&m, 0, sizeof m);
  gen_soup(&m, &r, 300, -2, 2, 0.8f);
  s = counter_scene(&m, NULL);
  o[0] = arpr_trace_options_default();
  o[1] = o[0]; o[1].switch_to_simd = 0; o[1].reorder_threshold = 1;
  o[2] = o[0]; o[2].switch_to_simd = 0; o[2].reorder_threshold = 0; o[2].usefulness_k = 0;
  for (n = 1; n <= 17 && s; n++)
    for (kind = 0; kind < RK_COUNT; kind++) {
      char what[64];
      int j;
      pk_fill(p, &r, n, kind, &m, kind & 1);
      for (j = 0; j < 3; j++) {
        snprintf(what, sizeof what, "n %d kind %d options %d", n, kind, j);
        bad += check_modes(s, p, what, &o[j]) != 0;
      }
    }
  CHECKF(bad == 0, "%d packets differ from the reference", bad);
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p);
}

/* One triangle: the root is a leaf. SIMD: per group one root box test and,
   when a lane hits, one leaf visit with one triangle test. n rays all
   aimed at the triangle: ceil(n/W) box tests, leaf visits and triangle
   tests; SINGLE: n of each. */
void test_tail_counts(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new();
  int n, i;
  uint32_t a, b, c;
  if (!arpr_stats_enabled()) { free(p); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W == 0) { free(p); SKIP("back end width not derived"); }
  memset(&m, 0, sizeof m);
  a = tm_vert(&m, -1, -1, 0); b = tm_vert(&m, 1, -1, 0); c = tm_vert(&m, 0, 1, 0);
  tm_tri(&m, a, b, c);
  s = counter_scene(&m, NULL);
  for (n = 1; n <= 33 && s; n++) {
    arpr_stats st;
    long groups = (n + TEST_W - 1) / TEST_W;
    p->count = n;
    for (i = 0; i < n; i++) {
      float o[3] = { 0, 0, -1 }, d[3];
      d[0] = 0.01f * (float)(i % 7) - 0.03f; d[1] = 0.01f * (float)(i % 5) - 0.02f; d[2] = 1;
      pk_ray(p, i, o, d, 0, INFINITY);
    }
    arpr_stats_reset(&st);
    CHECK(arpr_intersect(s, p, ARPR_MODE_SIMD, &st) == ARPR_OK);
    CHECKF((long)st.box_tests == groups && (long)st.primitive_visits == groups && (long)st.triangle_tests == groups,
           "simd n %d: box %lu leaves %lu tri %lu, derived %ld each", n, (unsigned long)st.box_tests,
           (unsigned long)st.primitive_visits, (unsigned long)st.triangle_tests, groups);
    CHECKF((long)st.depth_active_rays[0] == n, "simd n %d: %lu active rays at depth 0", n,
           (unsigned long)st.depth_active_rays[0]);
    for (i = 0; i < n; i++) CHECKF(p->tri[i] == 0, "simd n %d ray %d: no hit", n, i);
    arpr_stats_reset(&st);
    CHECK(arpr_intersect(s, p, ARPR_MODE_SINGLE, &st) == ARPR_OK);
    CHECK((long)st.box_tests == n && (long)st.triangle_tests == n && (long)st.rays == n);
  }
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p);
}
