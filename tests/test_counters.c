/* tests/test_counters.c - exact counters (Table 4) on hand-countable scenes,
   and the mode decisions (compaction at the threshold, full ranges).

   Every scene is built by counter_scene() (tests/util.c): the counts below
   are those of the BINARY tree. Each expected value is derived in the
   comment above it from the rules of DESIGN.md ("Counters": a SIMD box or
   triangle test of up to W rays counts one test, a node visited by a packet
   or ray one traversal step, a leaf one primitive visit) and the traversal
   rules documented in arpr.h (sections 5 and 6 and the comments of each
   traversal). They only exist with ARPR_STATS (config e of tests/run.sh);
   elsewhere the tests skip. The packet derivations assume the SSE back end
   (W = 4 lanes, what config e builds) and skip on others.

   The scenes (C_trav = C_tri = 1, areas are half surface areas):
   - two: T0 = (0,0,0) (1,0,0) (0,1,1) [plane z = y], T1 = T0 + (10,0,0).
     Root box 11x1x1, area 11+1+11 = 23; each triangle's box 1x1x1, area 3.
     Splitting costs 1 + (3*1 + 3*1)/23 = 1.26 < 2 (a leaf of both), so the
     root is an inner node whose children are the leaves {T0} (first: the
     partition puts the lower centroids left) and {T1}: 3 nodes, 2 leaves.
   - three: T0, T0' = T0 + (0,0,0.5), T1. Root split {T0,T0'} | {T1}:
     1 + (4*2 + 3*1)/29 = 1.38 < 3; the pair (box 1x1x1.5, area 4) splits
     only in z into two boxes of area 3: 1 + (3+3)/4 = 2.5 > 2, so it stays
     one leaf of 2 triangles: 3 nodes, 2 leaves.
   Rays start at z = -1 with direction (0,0,1) (plus a small dx in some
   cases), at y = 0.25: the ray at x = 0.25 hits T0 at z = 0.25, t = 1.25;
   the ray at x = 10.25 hits T1 likewise. */
#include "util.h"

static void mesh_two(tmesh *m, int third) {
  float dx;
  for (dx = 0; dx <= 10; dx += 10) {
    uint32_t a = tm_vert(m, dx + 0, 0, 0), b = tm_vert(m, dx + 1, 0, 0), c = tm_vert(m, dx + 0, 1, 1);
    tm_tri(m, a, b, c);
    if (third && dx == 0) {
      a = tm_vert(m, 0, 0, 0.5f); b = tm_vert(m, 1, 0, 0.5f); c = tm_vert(m, 0, 1, 1.5f);
      tm_tri(m, a, b, c);
    }
  }
}

static arpr_scene *scene_two(tmesh *m, int third) {
  arpr_scene *s;
  arpr_scene_info in;
  memset(m, 0, sizeof *m);
  mesh_two(m, third);
  s = counter_scene(m, NULL);
  if (!s) return NULL;
  arpr_scene_get_info(s, &in);
  /* the tree derived in the file comment */
  CHECKF(in.node_count == 3 && in.leaf_count == 2 && in.max_leaf_size == (uint32_t)(third ? 2 : 1),
         "tree: %u nodes, %u leaves, max leaf %u", in.node_count, in.leaf_count, in.max_leaf_size);
  return s;
}

/* n rays; ray i at x = 0.25 (T0) when hit_t1(i) is 0, else 10.25 (T1) */
static void rays(arpr_packet *p, int n, int (*hit_t1)(int), float dx) {
  int i;
  p->count = n;
  for (i = 0; i < n; i++) {
    float o[3], d[3];
    o[0] = hit_t1 && hit_t1(i) ? 10.25f : 0.25f; o[1] = 0.25f; o[2] = -1;
    d[0] = dx; d[1] = 0; d[2] = 1;
    pk_ray(p, i, o, d, 0, INFINITY);
  }
}
static int odd(int i) { return i & 1; }
static int only64(int i) { return i == 64; }

typedef struct want {
  long box, tri, steps, leaves, interval, compactions, moves;
  long allhit_tests, allhit_success, allmiss_tests, allmiss_success;
} want;
#define ANY (-1L)

static void expect(const char *what, const arpr_stats *s, want w) {
#define EXP(field, name)                                                                      \
  CHECKF(w.field == ANY || (long)s->name == w.field, "%s: " #name " %ld, derived %ld", what,   \
         (long)s->name, w.field)
  EXP(box, box_tests); EXP(tri, triangle_tests); EXP(steps, traversal_steps);
  EXP(leaves, primitive_visits); EXP(interval, interval_tests); EXP(compactions, compactions);
  EXP(moves, reorder_moves); EXP(allhit_tests, allhit_tests); EXP(allhit_success, allhit_success);
  EXP(allmiss_tests, allmiss_tests); EXP(allmiss_success, allmiss_success);
#undef EXP
  /* the per-test counters add up to the interval tests; all-hit claims are
     checked against the box test: never wrong here (robust box test) */
  CHECKF(s->interval_tests == s->allhit_tests + s->allmiss_tests, "%s: interval tests", what);
  CHECKF(s->allhit_wrong == 0, "%s: %lu wrong all-hit claims", what, (unsigned long)s->allhit_wrong);
}

static arpr_stats trace(const arpr_scene *s, const arpr_packet *in, arpr_mode mode,
                        const arpr_trace_options *o, int occ, arpr_packet *out) {
  arpr_stats st;
  arpr_status r;
  arpr_stats_reset(&st);
  memcpy(out, in, sizeof *out);
  r = occ ? arpr_occluded_ex(s, out, mode, o, &st) : arpr_intersect_ex(s, out, mode, o, &st);
  CHECK(r == ARPR_OK);
  CHECKF((long)st.rays == in->count, "rays counted %lu of %d", (unsigned long)st.rays, in->count);
  return st;
}

/* the answers the scene's geometry gives (derived above, not recorded) */
static void check_hits(const arpr_packet *in, const arpr_packet *out, int occ, const char *what) {
  int i, bad = 0;
  for (i = 0; i < in->count; i++) {
    uint32_t want_tri = in->ox[i] > 5 ? 1u : 0u;
    if (occ) bad += out->occluded[i] != 1;
    else bad += out->tri[i] != want_tri || (out->tmax[i] != 1.25f && in->dy[i] == 0);
  }
  CHECKF(bad == 0, "%s: %d rays with wrong answers", what, bad);
}

static arpr_trace_options opts(float threshold, int to_simd) {
  arpr_trace_options o = arpr_trace_options_default();
  o.reorder_threshold = threshold;
  o.switch_to_simd = to_simd;
  return o;
}

/* One ray into the two-leaf tree, every mode (any W).
   SINGLE: root box test (hit), step; the two children tested at the root
   (2 box tests), only {T0} hit: step, leaf visit, 1 triangle test.
     box 3, steps 2, leaves 1, tri 1.
   SIMD: the same with one W-lane group: box 3, steps 2, leaves 1, tri 1.
   ADAPTIVE (defaults): a range of 1 ray <= switch_to_simd continues as
     SIMD traversal before any step of its own: the SIMD counts.
   PACKET: root: step, speculative test of the first group (1 box test,
     hit); children pushed far to near by the sign of dx (0: {T0} first).
     {T0}: step, speculative box test, leaf: the box test of the ray's group
     (1) and 1 triangle test. {T1}: step, speculative box test misses; the
     all-miss test needs >= k*W = 2W rays (1 is fewer); the sweep after the
     first group has no rays. box 4, steps 3, leaves 1, tri 1, interval 0.
   EXACT: root: step, the interval tests need >= ceil(k*W) active rays (no),
     sweep of 1 group (box 1), 1 ray in W lanes: utilisation 1/W < 1
     compacts when W > 1 (0 moves: the range is full). {T0}: step, box 1,
     compaction again, leaf: 1 triangle test. {T1}: step, box 1, no hit.
     box 3, steps 3, leaves 1, tri 1, compactions 2 (W > 1; else 0). */
void test_counters_one_ray(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *out = pk_new();
  int occ;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W == 0) { free(p); free(out); SKIP("back end width not derived"); }
  s = scene_two(&m, 0);
  rays(p, 1, NULL, 0);
  for (occ = 0; occ < 2; occ++) {
    want single = { 3, 1, 2, 1, 0, 0, 0, 0, 0, 0, 0 };
    want packet = { 4, 1, 3, 1, 0, 0, 0, 0, 0, 0, 0 };
    want exact = { 3, 1, 3, 1, 0, TEST_W > 1 ? 2 : 0, 0, 0, 0, 0, 0 };
    arpr_stats st;
    /* occlusion: the ray is occluded in {T0}, its last leaf anyway (the
       packet modes stop when no ray is live: PACKET never reaches {T1},
       EXACT neither) */
    if (occ) { packet.box = 3; packet.steps = 2; exact.box = 2; exact.steps = 2; }
    st = trace(s, p, ARPR_MODE_SINGLE, NULL, occ, out); expect(occ ? "single occ" : "single", &st, single);
    check_hits(p, out, occ, "single");
    /* per depth (SINGLE, SIMD): the root at depth 0, the leaf at 1 */
    CHECK(st.depth_active_rays[0] == 1 && st.depth_active_rays[1] == 1 && st.depth_active_rays[2] == 0);
    st = trace(s, p, ARPR_MODE_SIMD, NULL, occ, out); expect("simd", &st, single);
    CHECK(st.depth_active_rays[0] == 1 && st.depth_active_rays[1] == 1 && st.depth_active_rays[2] == 0);
    check_hits(p, out, occ, "simd");
    st = trace(s, p, ARPR_MODE_ADAPTIVE, NULL, occ, out); expect("adaptive", &st, single);
    check_hits(p, out, occ, "adaptive");
    st = trace(s, p, ARPR_MODE_PACKET, NULL, occ, out); expect("packet", &st, packet);
    check_hits(p, out, occ, "packet");
    st = trace(s, p, ARPR_MODE_EXACT, NULL, occ, out); expect("exact", &st, exact);
    check_hits(p, out, occ, "exact");
  }
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* 16 rays alternating T0 (even) and T1 (odd), W = 4, dx = 0.
   SINGLE: 16 x (box 3, steps 2, leaf 1, tri 1). Per depth 16 and 16.
   SIMD: 4 groups, each: root box 1, step; children box 2, lanes 0101 hit
     {T0}, 1010 hit {T1} (none enters both: the nearer is c0): step, leaf,
     1 triangle test; {T1} popped: step, leaf, 1 triangle test.
     box 12, steps 12, leaves 8, tri 8; per depth 4 groups x 4 lanes = 16
     at depth 0 and 4 x (2 + 2) = 16 at depth 1.
   ADAPTIVE defaults: 16 rays <= switch_to_simd (32): the SIMD counts.
   PACKET: root: step, speculative box 1 (ray 0 hits). {T0}: step,
     speculative box 1 (ray 0), leaf: 4 box tests (the groups from ray 0),
     4 groups with hits: 4 triangle tests. {T1}: step, speculative box 1
     (ray 1 of group 0 hits: first = 1), leaf: 4 box tests, 4 groups with
     hits (group 0 masked from ray 1 on still holds ray 3): 4 triangle tests.
     box 11, steps 3, leaves 2, tri 8, interval 0.
   ADAPTIVE, switch_to_simd 0, threshold 0.5: root: step; 16 >= k*W = 8
     active rays, exact intervals: all-hit test: x and y do not constrain
     (every dx, dy is 0), z enters at ~1 and leaves at ~2, s = 1.5 puts every
     ray at z = 0.5, x in [0.25, 10.25], y = 0.25, inside [0,11]x[0,1]x[0,1]:
     success, no sweep. {T0}: step; all-hit fails (x up to 10.25 > 1), the
     all-miss test fails (only z constrains it, and z overlaps); sweep of 4
     groups: 8 hits, first 0, last 14: range of 15 rays in 16 lanes:
     utilisation 8/16 = 0.5 is not under the threshold 0.5 (compaction is
     "when utilisation < threshold"): no compaction; leaf: 4 groups with
     hits, 4 triangle tests. {T1}: step, all-hit and all-miss fail, sweep 4,
     hits 1..15, range 15 in 16 lanes, 8/16 again: no compaction; leaf 4.
     box 8, steps 3, leaves 2, tri 8, interval 5 (all-hit 3 of which 1
     succeeds, all-miss 2), compactions 0, moves 0.
   The same with threshold just above 0.5 (the next float): {T0} compacts:
     the hits 0,2,..,14 of the range [0,15) are moved to its front by
     swapping the misses 1,3,5,7 with the hits 14,12,10,8: 4 swaps, 8 moves;
     8 >= k*W rays: the intervals are recomputed; leaf on [0,8): 2 groups,
     2 triangle tests. {T1} (range [0,16), now with the T1 rays at 8..15):
     sweep 4, hits 8..15: a full range of 8 in 8 lanes, utilisation 1:
     no compaction; leaf: 2 groups, 2 tests.
     box 8, steps 3, leaves 2, tri 4, interval 5, compactions 1, moves 8.
   EXACT (threshold 1): the same as threshold 0.75 (8/16 < 1 compacts; the
     full 8 of 8 lanes at {T1} does not). */
void test_counters_packet_alternating(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *out = pk_new();
  arpr_trace_options at = opts(0.5f, 0), above = opts(nextafterf(0.5f, 1.0f), 0), three = opts(0.75f, 0);
  want single = { 48, 16, 32, 16, 0, 0, 0, 0, 0, 0, 0 };
  want simd = { 12, 8, 12, 8, 0, 0, 0, 0, 0, 0, 0 };
  want packet = { 11, 8, 3, 2, 0, 0, 0, 0, 0, 0, 0 };
  want adapt_at = { 8, 8, 3, 2, 5, 0, 0, 3, 1, 2, 0 };
  want adapt_above = { 8, 4, 3, 2, 5, 1, 8, 3, 1, 2, 0 };
  arpr_stats st;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W != 4) { free(p); free(out); SKIP("derived for the SSE back end (W = 4, config e)"); }
  s = scene_two(&m, 0);
  rays(p, 16, odd, 0);
  st = trace(s, p, ARPR_MODE_SINGLE, NULL, 0, out); expect("single", &st, single);
  CHECK(st.depth_active_rays[0] == 16 && st.depth_active_rays[1] == 16);
  check_hits(p, out, 0, "single");
  st = trace(s, p, ARPR_MODE_SIMD, NULL, 0, out); expect("simd", &st, simd);
  CHECKF(st.depth_active_rays[0] == 16 && st.depth_active_rays[1] == 16, "simd depth %lu %lu",
         (unsigned long)st.depth_active_rays[0], (unsigned long)st.depth_active_rays[1]);
  check_hits(p, out, 0, "simd");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, NULL, 0, out); expect("adaptive defaults", &st, simd);
  check_hits(p, out, 0, "adaptive");
  st = trace(s, p, ARPR_MODE_PACKET, NULL, 0, out); expect("packet", &st, packet);
  check_hits(p, out, 0, "packet");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &at, 0, out); expect("adaptive at threshold", &st, adapt_at);
  check_hits(p, out, 0, "adaptive at");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &above, 0, out); expect("adaptive above threshold", &st, adapt_above);
  check_hits(p, out, 0, "adaptive above");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &three, 0, out); expect("adaptive 0.75", &st, adapt_above);
  st = trace(s, p, ARPR_MODE_EXACT, NULL, 0, out); expect("exact", &st, adapt_above);
  check_hits(p, out, 0, "exact");
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* SIMD mode on the wide tree (the scene "two" with the default branching S:
   wide node 0 holds the leaves {T0} and {T1} in two of its slots, the
   others unused).
   At a wide node the group's lanes are tested against each used slot (one
   box test per slot: unused ones are masked, not tested), a node or leaf
   visited is a traversal step (arpr.h section 9; the binary tree's SIMD
   traversal would count 3 box tests per group here: root and both
   children).
   One ray at T0: with W = 1, root node: step, box 2, only {T0} hit: step,
     leaf, 1 triangle test: box 2, tri 1, steps 2, leaves 1 (also
     occlusion); with W >= 2 the lone lane goes on alone at the root (at
     most ARPR__SIMD_ALONE lanes): the group's step, then the one-ray
     kernel's node (step, S / NL box tests of NL = min(W, 8) slots) and
     leaf (step, 1 triangle test): box S / NL, tri 1, steps 3, leaves 1;
     depth 0 only.
   16 rays alternating T0 and T1, G = 16 / W groups: with W >= 2 every
     group enters both leaves: step, box 2, then two leaves: box 2G, tri
     2G, steps 3G, leaves 2G; with W = 1 each ray one leaf: box 32, tri 16,
     steps 32, leaves 16. Per depth: 16 lanes at depth 0 and 16 at 1.
   With dx = dy = 0 (infinite reciprocals: the traversal's general
   variant) and dx = dy = 2^-10 (its common-case variant; the hits move
   off t = 1.25), the same counts. */
void test_counters_simd_wide(void) {
  tmesh m;
  arpr_scene_options so;
  arpr_scene *s;
  arpr_scene_info in;
  arpr_packet *p = pk_new(), *out = pk_new();
  long g = TEST_W ? 16 / TEST_W : 0;
  int occ, k;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W == 0) { free(p); free(out); SKIP("back end width not derived"); }
  memset(&m, 0, sizeof m);
  mesh_two(&m, 0);
  memset(&so, 0, sizeof so);
  so.branching = 8; /* the default (ARPR__BRANCH_DEFAULT): the common-case variant */
  s = counter_scene(&m, &so);
  CHECK(s != NULL);
  if (!s) { tm_free(&m); free(p); free(out); return; }
  arpr_scene_get_info(s, &in);
  CHECKF(in.node_count == 3 && in.leaf_count == 2 && in.wide_node_count == 1, "tree: %u nodes, %u leaves, %u wide",
         in.node_count, in.leaf_count, in.wide_node_count);
  for (k = 0; k < 4; k++) {
    float dx = k < 2 ? 0.0f : 1.0f / 1024.0f;
    int i;
    want one = { 2, 1, 2, 1, 0, 0, 0, 0, 0, 0, 0 };
    want alt = { 2 * g, 2 * g, 3 * g, 2 * g, 0, 0, 0, 0, 0, 0, 0 };
    arpr_stats st;
    occ = k & 1;
    if (TEST_W == 1) { alt.box = 32; alt.tri = 16; alt.steps = 32; alt.leaves = 16; }
    if (TEST_W > 1) { /* a lone lane goes on with the one-ray kernel from the root: its node test, its leaf */
      long nl = TEST_W < 8 ? TEST_W : 8; /* lanes of the one-ray child test */
      one.box = (2 + nl - 1) / nl; /* the groups of nl slots up to the root's 2 used ones (the rest empty) */
      one.steps = 3;
    }
    rays(p, 1, NULL, dx);
    p->dy[0] = dx;
    st = trace(s, p, ARPR_MODE_SIMD, NULL, occ, out); expect(occ ? "simd wide occ" : "simd wide", &st, one);
    CHECK(st.depth_active_rays[0] == 1 && st.depth_active_rays[1] == (TEST_W > 1 ? 0u : 1u) &&
          st.depth_active_rays[2] == 0);
    check_hits(p, out, occ, "simd wide");
    rays(p, 16, odd, dx);
    for (i = 0; i < 16; i++) p->dy[i] = dx;
    st = trace(s, p, ARPR_MODE_SIMD, NULL, occ, out);
    expect(occ ? "simd wide alternating occ" : "simd wide alternating", &st, alt);
    CHECKF(st.depth_active_rays[0] == 16 && st.depth_active_rays[1] == 16, "simd wide depth %lu %lu",
           (unsigned long)st.depth_active_rays[0], (unsigned long)st.depth_active_rays[1]);
    check_hits(p, out, occ, "simd wide alternating");
  }
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* n rays at x = x0 + i/64 (exact steps), y = 0.25, z = z0, along (0, 0, dz) */
static void column(arpr_packet *p, int n, float x0, float z0, float dz) {
  int i;
  p->count = n;
  for (i = 0; i < n; i++) {
    float o[3], d[3];
    o[0] = x0 + 0.015625f * (float)i; o[1] = 0.25f; o[2] = z0;
    d[0] = 0; d[1] = 0; d[2] = dz;
    pk_ray(p, i, o, d, 0, INFINITY);
  }
}

/* The pop's cull, in each traversal: T0 and T2 = T0 + (0,0,3) (plane
   z = y + 3), one behind the other along +z. Root box 1x1x4, area 1 + 4 +
   4 = 9, each leaf's 3: 1 + (3 + 3)/9 = 1.67 < 2, so 3 nodes, 2 leaves; a
   wide tree's node 0 holds both in two slots. Rays at x = 0.25 + i/64,
   y = 0.25 from z = -1 along +z hit T0 at t = 1.25 and would hit T2 at
   t = 4.25. Every traversal enters both children at the root and goes to
   the nearer (T0, entry ~1) with T2 (entry ~4) pushed; after T0's hit the
   ray's culling distance is about 1.25, so the popped T2 is dropped:
   - wide tree, SIMD, W rays (a full group: more than ARPR__SIMD_ALONE, so
     it stays a group): root step, box 2 (its used slots); {T0}: step,
     leaf, 1 triangle test: box 2, steps 2, leaves 1, tri 1;
   - wide tree, SINGLE (the one-ray kernel), 1 ray: root step, its child
     test of NL = min(W, 8) slots up to the 2 used ones ((2 + NL - 1) / NL
     box tests), {T0}: box (2 + NL - 1) / NL, steps 2, leaves 1, tri 1;
   - binary tree (branching 2), SIMD (W rays) and SINGLE (1 ray): root box
     test, step, both children tested (2): box 3, steps 2, leaves 1, tri 1.
   Occlusion: the first leaf visited ends every ray (T2 may be the one
   visited first): the same counts. Without the pop's cull T2 would add a
   step, a leaf and a triangle test. The same rays reversed (from z = 10
   along -z: T2 at t = 6.75, T0's box entered at t = 9) give the same
   counts with T2 the nearer child, in the second slot (T0 has the lower
   centroid): a traversal that did not take the nearer child first would
   visit both leaves. */
void test_counters_pop_cull(void) {
  tmesh m;
  arpr_packet *p = pk_new(), *out = pk_new();
  int occ, i, b, up, single;
  long nl = TEST_W < 8 ? TEST_W : 8;
  float dz;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W == 0) { free(p); free(out); SKIP("back end width not derived"); }
  memset(&m, 0, sizeof m);
  for (dz = 0; dz <= 3; dz += 3) {
    uint32_t a = tm_vert(&m, 0, 0, dz), c = tm_vert(&m, 1, 0, dz), d = tm_vert(&m, 0, 1, 1 + dz);
    tm_tri(&m, a, c, d);
  }
  for (b = 0; b < 2; b++) {
    arpr_scene_options so;
    arpr_scene *s;
    arpr_scene_info in;
    memset(&so, 0, sizeof so);
    so.branching = b ? 2 : 8;
    s = counter_scene(&m, &so);
    CHECK(s != NULL);
    if (!s) continue;
    arpr_scene_get_info(s, &in);
    CHECKF(in.node_count == 3 && in.leaf_count == 2 && in.wide_node_count == (b ? 0u : 1u),
           "branching %d tree: %u nodes, %u leaves, %u wide", so.branching, in.node_count, in.leaf_count,
           in.wide_node_count);
    for (up = 1; up >= 0; up--) { /* along +z, then -z */
      for (single = 0; single < 2; single++) {
        int n = single ? 1 : TEST_W;
        column(p, n, 0.25f, up ? -1.0f : 10.0f, up ? 1.0f : -1.0f); /* x + y <= 0.73 */
        for (occ = 0; occ < 2; occ++) {
          want w = { 3, 1, 2, 1, 0, 0, 0, 0, 0, 0, 0 };
          arpr_stats st;
          int bad = 0;
          char what[64];
          if (!b) w.box = single ? (2 + nl - 1) / nl : 2;
          st = trace(s, p, single ? ARPR_MODE_SINGLE : ARPR_MODE_SIMD, NULL, occ, out);
          snprintf(what, sizeof what, "%s %s %s%s", b ? "binary" : "wide", single ? "single" : "simd",
                   up ? "+z" : "-z", occ ? " occ" : "");
          expect(what, &st, w);
          for (i = 0; i < n; i++)
            bad += occ ? out->occluded[i] != 1
                       : (out->tri[i] != (up ? 0u : 1u) || out->tmax[i] != (up ? 1.25f : 6.75f));
          CHECKF(bad == 0, "pop cull (%s): %d of %d rays with wrong answers", what, bad, n);
        }
      }
    }
    arpr_scene_destroy(s);
  }
  tm_free(&m);
  free(p); free(out);
}

/* Occlusion order on the wide tree (>>occlusion_order): K = 1 or 2
   slivers B1 = (0,0,1) (1,1,1) (1,1,1.1) and B2 = B1 + (0,0,1), in the
   plane x = y (area 0.07, boxes [0,1]^2 x [1,1.1] and x [2,2.1], half area
   1.2), and A = (0,0,4) (2,0,4) (0,2,4) (area 2, box [0,2]^2 at z = 4,
   half area 4). Wide costs: B1 | B2 0.15 + 2.4/3.2 = 0.9 < 1 block; B | A
   with K = 1: 0.15 + 5.2/12 = 0.58 < 1 (binary costs 1 + 5.2/12 < 2 as
   well): every triangle its own leaf, K + 1 leaves in K + 1 slots of wide
   node 0. Scores: each B 2 * 0.07 / 2.4 = 0.06, A 2 * 2 / 8 = 0.5: A
   takes the last slot. Rays at x = 0.625 + i/64, y = 0.25 from z = 0
   along +z enter every B's box but miss B (x != y) and hit A at t = 4.
   - Occlusion takes the last slot first (K = 1: the swap of two children;
     K = 2: the pushed entries left in slot order, the last on top): A,
     and the ray is done. One-ray kernel (SINGLE, 1 ray): box
     (K + 1 + NL - 1) / NL, steps 2, leaves 1, tri 1; SIMD (W rays): box
     K + 1, steps 2, leaves 1, tri 1.
   - Intersection takes the nearest first: every B (no hit), then A:
     steps 2 + K, leaves 1 + K, tri 1 + K.
   Occlusion rays visiting the nearer children first would visit them all. */
void test_counters_occlusion_order(void) {
  arpr_packet *p = pk_new(), *out = pk_new();
  int occ, i, single, k;
  long nl = TEST_W < 8 ? TEST_W : 8;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W == 0) { free(p); free(out); SKIP("back end width not derived"); }
  for (k = 1; k <= 2; k++) {
    tmesh m;
    arpr_scene_options so;
    arpr_scene *s;
    arpr_scene_info in;
    float z;
    memset(&m, 0, sizeof m);
    for (z = 1; z <= (float)k; z += 1)
      tm_tri(&m, tm_vert(&m, 0, 0, z), tm_vert(&m, 1, 1, z), tm_vert(&m, 1, 1, z + 0.1f));
    tm_tri(&m, tm_vert(&m, 0, 0, 4), tm_vert(&m, 2, 0, 4), tm_vert(&m, 0, 2, 4));
    memset(&so, 0, sizeof so);
    so.branching = 8;
    s = counter_scene(&m, &so);
    CHECK(s != NULL);
    if (!s) { tm_free(&m); continue; }
    arpr_scene_get_info(s, &in);
    CHECKF(in.node_count == 2u * (uint32_t)k + 1 && in.leaf_count == (uint32_t)k + 1 && in.wide_node_count == 1,
           "K = %d tree: %u nodes, %u leaves, %u wide", k, in.node_count, in.leaf_count, in.wide_node_count);
    for (single = 0; single < 2; single++) {
      int n = single ? 1 : TEST_W;
      column(p, n, 0.625f, 0, 1); /* exact: t = 4 exactly */
      for (occ = 0; occ < 2; occ++) {
        want w = { 0, 1, 2, 1, 0, 0, 0, 0, 0, 0, 0 };
        arpr_stats st;
        int bad = 0;
        char what[48];
        w.box = single ? (k + 1 + nl - 1) / nl : k + 1;
        if (!occ) { w.tri = 1 + k; w.steps = 2 + k; w.leaves = 1 + k; }
        st = trace(s, p, single ? ARPR_MODE_SINGLE : ARPR_MODE_SIMD, NULL, occ, out);
        snprintf(what, sizeof what, "occlusion order K = %d: %s%s", k, single ? "single" : "simd", occ ? " occ" : "");
        expect(what, &st, w);
        for (i = 0; i < n; i++)
          bad += occ ? out->occluded[i] != 1 : (out->tri[i] != (uint32_t)k || out->tmax[i] != 4.0f);
        CHECKF(bad == 0, "%s: %d of %d rays with wrong answers", what, bad, n);
      }
    }
    arpr_scene_destroy(s);
    tm_free(&m);
  }
  free(p); free(out);
}

/* Lanes that go on alone and end there leave the group (SIMD on the wide
   tree, occlusion). W rays at x = x0 + i/64 (x0 = 0.3125), y = 0.25, from
   z = 0 along +z; a = ARPR__SIMD_ALONE (4 lanes on the 16-lane back end,
   2 on the others: arpr.h, >>trav_simd) "A" lanes i < a, the rest "B";
   xa = x0 + (a - 1/2)/64 lies between them. Branching 4, five triangles:
   - Z = (0,0,1) (1,1,1) (1,1,1.1) and W1 = Z + (0,0,4): slivers in the
     plane x = y (missed: x != 0.25), boxes [0,1]^2 entered by every lane;
   - X = (xa,-1,3) (3,-1,3) (xa,3,3): at y = 0.25 it covers x in
     [xa, 2.2], the B lanes; its box x >= xa is entered by them only;
   - Y3 = (x0-1/2,-1/2,8) (xa,-1/2,8) (xa,1,8): at y = 0.25 it covers
     x in [(x0+xa)/2 - 1/4, xa], the A lanes; Y1 = (0.6,0.1,8.2)
     (0.7,0.2,8.2) (0.7,0.2,8.3), a sliver no ray's box test enters.
   Every triangle is its own leaf; the collapse expands the larger inner
   nodes first, so with 4 slots the smallest, {Y3, Y1}, stays inner: wide
   node 0 holds W1, Z, Y = {Y3, Y1} and X, in rising occlusion score
   (the slivers' triangles cover 0.06 of their boxes' area, X's 0.5; the
   test checks the shape by its node counts). Occlusion (every ray is
   occluded: B by X, A by Y3):
   - root: step, box 4 (its used slots); all four hit, X (the last slot)
     taken, W1, Z, Y pushed in slot order (Y on top);
   - X: step, leaf, 1 triangle test (one group): the B lanes are done;
   - Y popped with the a A lanes: step; at most a lanes: each goes on
     alone from Y with the one-ray kernel: Y's child test (1 box test: its
     2 slots in one group of NL >= 2), only Y3 hit: step, leaf, 1
     triangle test; the ray is occluded and leaves the group;
   - no lane left: done, Z and W1 never visited.
   steps 3 + 2a, box 4 + a, leaves 1 + a, tri 1 + a. A group that kept
   the lanes that ended alone would pop Z and W1 with them (2 steps, 2
   leaves, 2 triangle tests more). */
void test_counters_alone_done(void) {
  tmesh m;
  arpr_scene_options so;
  arpr_scene *s;
  arpr_scene_info in;
  arpr_packet *p = pk_new(), *out = pk_new();
  long a = TEST_W >= 16 ? 4 : 2;
  float x0 = 0.3125f, xa = x0 + ((float)a - 0.5f) / 64;
  int i, bad = 0;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W < 4) { free(p); free(out); SKIP("no group to go alone from (scalar back end or width not derived)"); }
  memset(&m, 0, sizeof m);
  tm_tri(&m, tm_vert(&m, 0, 0, 1), tm_vert(&m, 1, 1, 1), tm_vert(&m, 1, 1, 1.1f));
  tm_tri(&m, tm_vert(&m, xa, -1, 3), tm_vert(&m, 3, -1, 3), tm_vert(&m, xa, 3, 3));
  tm_tri(&m, tm_vert(&m, 0, 0, 5), tm_vert(&m, 1, 1, 5), tm_vert(&m, 1, 1, 5.1f));
  tm_tri(&m, tm_vert(&m, 0.6f, 0.1f, 8.2f), tm_vert(&m, 0.7f, 0.2f, 8.2f), tm_vert(&m, 0.7f, 0.2f, 8.3f));
  tm_tri(&m, tm_vert(&m, x0 - 0.5f, -0.5f, 8), tm_vert(&m, xa, -0.5f, 8), tm_vert(&m, xa, 1, 8));
  memset(&so, 0, sizeof so);
  so.branching = 4;
  s = counter_scene(&m, &so);
  CHECK(s != NULL);
  if (s) {
    want w = { 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0 };
    arpr_stats st;
    w.box = 4 + a; w.tri = 1 + a; w.steps = 3 + 2 * a; w.leaves = 1 + a;
    arpr_scene_get_info(s, &in);
    CHECKF(in.node_count == 9 && in.leaf_count == 5 && in.wide_node_count == 2, "tree: %u nodes, %u leaves, %u wide",
           in.node_count, in.leaf_count, in.wide_node_count);
    column(p, TEST_W, x0, 0, 1);
    st = trace(s, p, ARPR_MODE_SIMD, NULL, 1, out);
    expect("alone and done", &st, w);
    for (i = 0; i < TEST_W; i++) bad += out->occluded[i] != 1;
    CHECKF(bad == 0, "alone and done: %d of %d rays not occluded", bad, TEST_W);
    arpr_scene_destroy(s);
  }
  tm_free(&m);
  free(p); free(out);
}

/* 16 rays at T0 with dx = 2^-10 (x grows by 2^-10 per unit t: at most
   0.25 + 2 * 2^-10 inside z in [0,1]), W = 4; every ray hits T0 at t = 1.25.
   PACKET: root: step, speculative box 1. {T0}: step, speculative box 1,
     leaf: 4 box tests, 4 triangle tests. {T1}: step, speculative box 1
     misses; 16 >= 2W rays: the all-miss test: x enters [10,11] at
     t ~ 9.75 * 2^10, after z leaves [0,1] at t ~ 2: success (16 rays
     skipped at depth 1). box 7, steps 3, leaves 1, tri 4, interval 1,
     all-miss 1 of 1.
   ADAPTIVE (switch_to_simd 0) and EXACT: root: all-hit succeeds (s = 1.5
     puts every ray inside); {T0}: all-hit again (x exits [0,1] at
     t ~ 768, z at ~2, s = 1.5, every point inside): no sweep, leaf on the
     full range: 4 triangle tests; {T1} (the root's exact intervals):
     all-hit fails (entry ~9984 > exit ~2), all-miss succeeds.
     box 0, steps 3, leaves 1, tri 4, interval 4 (all-hit 3, 2 succeed;
     all-miss 1, succeeds), compactions 0.
   Occlusion, PACKET, in scene "three" ({T0,T0'} one leaf): root: step,
     box 1; {T0,T0'}: step, box 1, leaf: 4 box tests; the first triangle
     occludes every ray of the 4 groups (4 tests) and the second is tested
     on no group; no ray is live: {T1} is never visited.
     box 6, steps 2, leaves 1, tri 4. ADAPTIVE and EXACT (switch 0): root
     all-hit, leaf all-hit, 4 triangle tests, then no ray is live:
     box 0, steps 2, leaves 1, tri 4, interval 2 (both all-hit, both succeed). */
void test_counters_interval_tests(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *out = pk_new();
  arpr_trace_options o0 = opts(0.5f, 0);
  want packet = { 7, 4, 3, 1, 1, 0, 0, 0, 0, 1, 1 };
  want adapt = { 0, 4, 3, 1, 4, 0, 0, 3, 2, 1, 1 };
  want packet_occ = { 6, 4, 2, 1, 0, 0, 0, 0, 0, 0, 0 };
  want adapt_occ = { 0, 4, 2, 1, 2, 0, 0, 2, 2, 0, 0 };
  arpr_stats st;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W != 4) { free(p); free(out); SKIP("derived for the SSE back end (W = 4, config e)"); }
  s = scene_two(&m, 0);
  rays(p, 16, NULL, 1.0f / 1024);
  st = trace(s, p, ARPR_MODE_PACKET, NULL, 0, out); expect("packet", &st, packet);
  CHECKF(st.depth_ia_skipped[1] == 16, "packet: %lu rays skipped at depth 1", (unsigned long)st.depth_ia_skipped[1]);
  check_hits(p, out, 0, "packet");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &o0, 0, out); expect("adaptive", &st, adapt);
  check_hits(p, out, 0, "adaptive");
  st = trace(s, p, ARPR_MODE_EXACT, NULL, 0, out); expect("exact", &st, adapt);
  check_hits(p, out, 0, "exact");
  arpr_scene_destroy(s);
  tm_free(&m);
  s = scene_two(&m, 1);
  st = trace(s, p, ARPR_MODE_PACKET, NULL, 1, out); expect("packet occluded", &st, packet_occ);
  check_hits(p, out, 1, "packet occluded");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &o0, 1, out); expect("adaptive occluded", &st, adapt_occ);
  st = trace(s, p, ARPR_MODE_EXACT, NULL, 1, out); expect("exact occluded", &st, adapt_occ);
  check_hits(p, out, 1, "exact occluded");
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* Mode decisions (W = 4, switch_to_simd 0 so the packet modes keep their
   ranges; all-hit off so every node is swept).
   - every lane hits: 16 rays at T0, EXACT (threshold 1): at the root and at
     {T0} all 16 of 16 lanes hit, utilisation 1 is not under 1: never a
     compaction; {T1}: no hit. compactions 0, moves 0, box 12 (3 sweeps of
     4 groups), steps 3. ADAPTIVE at threshold 1 the same.
   - 128 rays, ray 64 at T1, the others at T0, EXACT: root: 128 of 128
     lanes: no compaction. {T0}: 127 hits in the range [0,128) of 128
     lanes: 127/128 < 1 compacts: the miss at 64 swaps with the hit at 127
     (2 moves). {T1}: 1 hit (now at 127): a range of 1 ray in 4 lanes
     compacts (full: 0 moves). compactions 2, moves 2, box 96, steps 3.
     At threshold 0.99 (ADAPTIVE), 127 < 0.99 * 128 = 126.72 is false: only
     {T1} compacts: compactions 1, moves 0. */
void test_decision_thresholds(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *out = pk_new();
  arpr_trace_options one = opts(1.0f, 0), o99 = opts(0.99f, 0), ex = opts(0.5f, 0);
  want full = { 12, 4, 3, 1, ANY, 0, 0, 0, 0, ANY, ANY };
  want big = { 96, ANY, 3, 2, ANY, 2, 2, 0, 0, ANY, ANY };
  want big99 = { 96, ANY, 3, 2, ANY, 1, 0, 0, 0, ANY, ANY };
  arpr_stats st;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W != 4) { free(p); free(out); SKIP("derived for the SSE back end (W = 4, config e)"); }
  one.all_hit = 0; o99.all_hit = 0; ex.all_hit = 0;
  s = scene_two(&m, 0);
  rays(p, 16, NULL, 0);
  st = trace(s, p, ARPR_MODE_EXACT, &ex, 0, out); expect("exact, every lane hits", &st, full);
  check_hits(p, out, 0, "exact full");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &one, 0, out); expect("adaptive 1, every lane hits", &st, full);
  rays(p, 128, only64, 0);
  st = trace(s, p, ARPR_MODE_EXACT, &ex, 0, out); expect("exact 128", &st, big);
  check_hits(p, out, 0, "exact 128");
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &one, 0, out); expect("adaptive 1, 128", &st, big);
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &o99, 0, out); expect("adaptive 0.99, 128", &st, big99);
  check_hits(p, out, 0, "adaptive 0.99");
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* Where the interval tests run (scene "two", W = 4, reorder threshold 0:
   never compact, switch_to_simd 0, usefulness k 0: every range is useful).
   16 rays with dx = 2^-10 (so the interval's x direction has a sign; x
   moves by 2^-9 at most while z crosses [0, 1]): the odd ones at
   x = 0.25 (hit T0), the even ones at x = -5 (outside the root box, x in
   [0, 11]).
   Root: its intervals are exact (every ray active): all-hit test, fails
   (the even rays miss); all-miss test, fails (the odd ones hit); sweep: 8
   of the 16 hit, the range trims to [1, 16): its intervals are no longer
   exact (8 active rays of 15), and without compaction nothing recomputes
   them. {T0} (x >= 0 first): no all-hit test (not exact); all-miss fails
   (the range still holds the odd rays); sweep, leaf. {T1}: all-miss
   succeeds (x enters [10, 11] at t > 9.75 * 2^10, after z has left
   [0, 1] at t = 2).
     all-hit tests 1 (0 succeed), all-miss tests 3 (1 succeeds).
   An all-hit test on inexact intervals would count 3. */
static int even_misses(int i) { return i & 1; }
void test_decision_exact_intervals(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *out = pk_new();
  arpr_trace_options o = opts(0, 0);
  want w = { ANY, ANY, 3, 1, 4, 0, 0, 1, 0, 3, 1 };
  arpr_stats st;
  int i;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  if (TEST_W != 4) { free(p); free(out); SKIP("derived for the SSE back end (W = 4, config e)"); }
  o.usefulness_k = 0;
  s = scene_two(&m, 0);
  rays(p, 16, NULL, 1.0f / 1024);
  for (i = 0; i < 16; i++)
    if (!even_misses(i)) p->ox[i] = -5;
  st = trace(s, p, ARPR_MODE_ADAPTIVE, &o, 0, out);
  expect("adaptive, partial sweep", &st, w);
  for (i = 0; i < 16; i++) {
    uint32_t want_tri = even_misses(i) ? 0u : ARPR_NO_HIT;
    CHECKF(out->tri[i] == want_tri, "ray %d: tri %u, want %u", i, out->tri[i], want_tri);
  }
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* switch_to_simd n: "a range of at most max(n, lanes) rays continues on its
   own" (arpr.h section 6). With n = 1 a packet of W rays is such a range
   from the start: ADAPTIVE runs SIMD traversal from the root, so its
   counters are SIMD mode's (and no interval test runs); W + 1 rays are not
   (interval tests run). Any back end. */
void test_decision_switch_floor(void) {
  tmesh m;
  arpr_scene *s;
  arpr_packet *p = pk_new(), *out = pk_new();
  arpr_trace_options one = opts(0.5f, 1);
  arpr_stats simd, adapt;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  one.usefulness_k = 0;
  s = scene_two(&m, 0);
  rays(p, TEST_W, odd, 0);
  simd = trace(s, p, ARPR_MODE_SIMD, NULL, 0, out);
  check_hits(p, out, 0, "simd");
  adapt = trace(s, p, ARPR_MODE_ADAPTIVE, &one, 0, out);
  check_hits(p, out, 0, "adaptive, switch 1");
  CHECKF(simd.box_tests > 0 && simd.triangle_tests > 0, "simd counted %lu box, %lu triangle tests",
         (unsigned long)simd.box_tests, (unsigned long)simd.triangle_tests);
  CHECKF(adapt.box_tests == simd.box_tests && adapt.triangle_tests == simd.triangle_tests &&
             adapt.traversal_steps == simd.traversal_steps && adapt.primitive_visits == simd.primitive_visits,
         "W rays, switch 1: adaptive box %lu tri %lu steps %lu leaves %lu, simd %lu %lu %lu %lu",
         (unsigned long)adapt.box_tests, (unsigned long)adapt.triangle_tests, (unsigned long)adapt.traversal_steps,
         (unsigned long)adapt.primitive_visits, (unsigned long)simd.box_tests, (unsigned long)simd.triangle_tests,
         (unsigned long)simd.traversal_steps, (unsigned long)simd.primitive_visits);
  CHECKF(adapt.interval_tests == 0, "W rays, switch 1: %lu interval tests", (unsigned long)adapt.interval_tests);
  rays(p, TEST_W + 1, odd, 0);
  adapt = trace(s, p, ARPR_MODE_ADAPTIVE, &one, 0, out);
  check_hits(p, out, 0, "adaptive, switch 1, W + 1 rays");
  CHECKF(adapt.interval_tests > 0, "W + 1 rays, switch 1: no interval test (the range went to SIMD)");
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p); free(out);
}

/* Degenerate triangles (kept for refit) hang in their own tree of empty
   boxes beside the real leaf with the smallest box: no ray enters it. A
   floor (two big triangles), one small triangle and 20000 degenerate
   ones; 64 rays at the small triangle: every mode (both branchings) tests
   at most the real triangles' leaves, a few per ray, never the 20000. */
void test_counters_degenerate_tree(void) {
  tmesh m;
  arpr_packet *p = pk_new(), *out = pk_new();
  int i, b, mi;
  if (!arpr_stats_enabled()) { free(p); free(out); SKIP("counters need ARPR_STATS (config e)"); }
  memset(&m, 0, sizeof m);
  tm_tri(&m, tm_vert(&m, -100, 0, -100), tm_vert(&m, 100, 0, -100), tm_vert(&m, 100, 0, 100));
  tm_tri(&m, tm_vert(&m, -100, 0, -100), tm_vert(&m, 100, 0, 100), tm_vert(&m, -100, 0, 100));
  tm_tri(&m, tm_vert(&m, 0, 1, 0), tm_vert(&m, 0.1f, 1, 0), tm_vert(&m, 0, 1, 0.1f));
  for (i = 0; i < 20000; i++) { /* segments: zero area */
    uint32_t a = tm_vert(&m, (float)(i % 100) - 50, 2, (float)(i / 100) - 100);
    tm_tri(&m, a, tm_vert(&m, (float)(i % 100) - 49, 2, (float)(i / 100) - 100), a);
  }
  p->count = 64;
  for (i = 0; i < 64; i++) {
    float o[3] = { 0.01f + 0.001f * (float)(i % 8), 5, 0.01f + 0.001f * (float)(i / 8) }, d[3] = { 0, -1, 0 };
    pk_ray(p, i, o, d, 0, INFINITY);
  }
  for (b = 0; b < 2; b++) {
    arpr_scene_options o;
    arpr_scene *s;
    arpr_scene_info in;
    memset(&o, 0, sizeof o);
    o.branching = b ? 2 : 0;
    s = tm_scene(&m, &o);
    if (!s) break;
    arpr_scene_get_info(s, &in);
    CHECK(in.degenerate_count == 20000 && arpr_scene_validate(s) == ARPR_OK);
    for (mi = 0; mi < 6; mi++) {
      arpr_mode md = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
      arpr_stats st = trace(s, p, md, NULL, 0, out);
      for (i = 0; i < 64; i++) CHECKF(out->tri[i] == 2, "%s ray %d: tri %u, want the small triangle", arpr_mode_name(md), i, out->tri[i]);
      CHECKF(st.triangle_tests > 0 && st.triangle_tests <= 64 * 4, "branching %d, %s: %lu triangle tests for 64 rays",
             o.branching, arpr_mode_name(md), (unsigned long)st.triangle_tests);
    }
    arpr_scene_destroy(s);
  }
  tm_free(&m);
  free(p); free(out);
}
