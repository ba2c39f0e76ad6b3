/* tests/test_soundness.c - the culling slack on its own: the plain box test
   (no pad, no robust exit), one triangle per leaf, and pairs of coplanar
   overlapping triangles in different leaves, so that each ray meets two
   triangles at (nearly) the same t: the higher id lies left (lower
   centroid) and is found first, and the lower id's leaf, whose flat box's
   entry is computed apart from the triangle test's t, must not be culled
   against that t (arpr.h section 7: "boxes are culled against the best hit
   plus a slack that bounds the triangle test's error, so no traversal
   order can lose a hit that another finds"). The rays hit the triangles'
   interiors, away from every box edge, where the plain box test is exact
   enough; every mode must equal the reference bit for bit. */
#include "util.h"

void test_soundness_cull_slack(void) {
  rng r = { 4242 };
  tmesh m;
  arpr_scene *s;
  arpr_scene_options o;
  arpr_packet *p = pk_new();
  int pair, i, bad = 0, round;
  for (round = 0; round < 4; round++) {
    float z = rng_range(&r, -50, 50);
    memset(&m, 0, sizeof m);
    /* pair k: B (id 2k) the big triangle, A (id 2k+1) a smaller one inside
       it, its centroid further left; both in the plane z */
    for (pair = 0; pair < 8; pair++) {
      float x0 = (float)(pair * 10);
      uint32_t a = tm_vert(&m, x0, 0, z), b = tm_vert(&m, x0 + 8, 0, z), c = tm_vert(&m, x0, 8, z);
      tm_tri(&m, a, b, c);
      a = tm_vert(&m, x0 - 1, 1, z); b = tm_vert(&m, x0 + 4, 1, z); c = tm_vert(&m, x0 - 1, 6, z);
      tm_tri(&m, a, b, c);
    }
    memset(&o, 0, sizeof o);
    o.box_test = ARPR_BOX_PLAIN;
    o.leaf_max = 1;
    s = counter_scene(&m, &o);
    if (!s) break;
    p->count = ARPR_PACKET_MAX;
    for (i = 0; i < p->count; i++) {
      float orig[3], d[3], q[3];
      int k = rng_int(&r, 8);
      /* a point inside both triangles of pair k: x in x0+[0.5,2.5], y in [1.5,3] */
      q[0] = (float)(k * 10) + rng_range(&r, 0.5f, 2.5f);
      q[1] = rng_range(&r, 1.5f, 3);
      q[2] = z;
      orig[0] = q[0] + rng_range(&r, -3, 3); orig[1] = q[1] + rng_range(&r, -3, 3);
      orig[2] = z + (rng_int(&r, 2) ? 1 : -1) * rng_range(&r, 5, 40);
      for (k = 0; k < 3; k++) d[k] = q[k] - orig[k];
      pk_ray(p, i, orig, d, 0, INFINITY);
    }
    bad += check_modes(s, p, "coplanar pairs, plain box test", NULL);
    arpr_scene_destroy(s);
    tm_free(&m);
  }
  CHECKF(bad == 0, "%d rays differ from the reference", bad);
  free(p);
}
