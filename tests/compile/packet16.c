/* tests/compile/packet16.c - arpr.h built with the smallest packet it
   allows (-DARPR_PACKET_MAX=16, by tests/run.sh): the library's own default
   trace options must be valid there (their switch_to_simd of 32 once was
   not: every _ex and stream call with them returned ARPR_ERR_BAD_OPTION),
   and every mode, the stream calls and the one-ray calls must give the
   reference's answers. Exit status 0 when they do. */
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include <stdio.h>
#include <string.h>

/* a 4 x 4 grid of unit squares (two triangles each) in the plane z = 0 */
static float s_pos[25 * 3];
static uint32_t s_idx[32 * 3];

static void s_grid(void) {
  int i, j, t = 0;
  for (i = 0; i < 5; i++)
    for (j = 0; j < 5; j++) {
      s_pos[3 * (5 * i + j)] = (float)j;
      s_pos[3 * (5 * i + j) + 1] = (float)i;
      s_pos[3 * (5 * i + j) + 2] = 0;
    }
  for (i = 0; i < 4; i++)
    for (j = 0; j < 4; j++) {
      uint32_t a = (uint32_t)(5 * i + j), b = a + 1, c = a + 5, d = a + 6;
      s_idx[t++] = a; s_idx[t++] = b; s_idx[t++] = d;
      s_idx[t++] = a; s_idx[t++] = d; s_idx[t++] = c;
    }
}

/* ray k of 16: from above, some onto the grid, some beside it */
static void s_ray(int k, arpr_ray *r) {
  memset(r, 0, sizeof(*r));
  r->org[0] = -0.5f + 0.37f * (float)k;
  r->org[1] = 0.3f + 0.21f * (float)k;
  r->org[2] = 2;
  r->dir[0] = 0.01f * (float)(k % 3);
  r->dir[1] = -0.02f;
  r->dir[2] = -1;
  r->tmin = 0;
  r->tmax = 100;
}

int main(void) {
  arpr_trace_options o = arpr_trace_options_default();
  arpr_scene *scene = NULL;
  static arpr_packet ref, p;
  arpr_ray rays[ARPR_PACKET_MAX];
  arpr_hit hits[ARPR_PACKET_MAX];
  int k, m, hit = 0, bad = 0;
  s_grid();
  if (arpr_scene_create(&scene, s_pos, 25, s_idx, 32, NULL) != ARPR_OK) return 1;
  if (o.switch_to_simd > ARPR_PACKET_MAX) bad++;
  ref.count = ARPR_PACKET_MAX;
  for (k = 0; k < ARPR_PACKET_MAX; k++) {
    s_ray(k, &rays[k]);
    arpr_packet_set_ray(&ref, k, rays[k].org, rays[k].dir, rays[k].tmin, rays[k].tmax);
  }
  p = ref;
  if (arpr_intersect_reference(scene, &ref) != ARPR_OK) bad++;
  for (k = 0; k < ARPR_PACKET_MAX; k++) hit += ref.tri[k] != ARPR_NO_HIT;
  if (hit < 4 || hit == ARPR_PACKET_MAX) bad++; /* the case happened: hits and misses both */
  for (m = 0; m < ARPR_MODE_COUNT; m++) {
    arpr_packet q = p;
    if (arpr_intersect_ex(scene, &q, (arpr_mode)m, &o, NULL) != ARPR_OK) { bad++; continue; }
    for (k = 0; k < ARPR_PACKET_MAX; k++)
      if (q.tri[k] != ref.tri[k] || memcmp(&q.tmax[k], &ref.tmax[k], sizeof(float))) bad++;
    if (arpr_intersect_stream(scene, rays, hits, ARPR_PACKET_MAX, (arpr_mode)m, &o, NULL) != ARPR_OK) {
      bad++;
      continue;
    }
    for (k = 0; k < ARPR_PACKET_MAX; k++)
      if (hits[k].tri != ref.tri[k] || (ref.tri[k] != ARPR_NO_HIT && memcmp(&hits[k].t, &ref.tmax[k], sizeof(float))))
        bad++;
  }
  for (k = 0; k < ARPR_PACKET_MAX; k++) {
    arpr_hit h;
    if (arpr_intersect1(scene, &rays[k], &h) != (ref.tri[k] != ARPR_NO_HIT) || h.tri != ref.tri[k]) bad++;
  }
  arpr_scene_destroy(scene);
  printf("ARPR_PACKET_MAX %d: %d of %d rays hit, %d mismatches\n", ARPR_PACKET_MAX, hit, ARPR_PACKET_MAX, bad);
  return bad ? 1 : 0;
}
