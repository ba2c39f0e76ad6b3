/* minimal.c - the smallest arpr program: a scene of a few triangles, one
   packet of rays, arpr_intersect, and the hits printed.

   Config macros: defines ARPR_IMPLEMENTATION (this file holds the library).
   Returns non-zero with a message on error. */
#define ARPR_IMPLEMENTATION
#include "arpr.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int main(int argc, char **argv) {
  /* a floor quad (two triangles) at y = 0 and a wall triangle at z = 2 */
  static const float pos[] = {-1, 0, -1,  1, 0, -1,  1, 0, 1,  -1, 0, 1,
                              -1, 0, 2,   1, 0, 2,   0, 2, 2};
  static const uint32_t idx[] = {0, 1, 2,  0, 2, 3,  4, 5, 6};
  static arpr_packet p; /* large: keep it out of the stack */
  arpr_scene *scene;
  arpr_status st;
  int i;

  if (argc > 1) { /* --help or anything else: say what this is */
    printf("usage: %s\n  traces 8 rays against 3 triangles and prints the hits\n", argv[0]);
    return strcmp(argv[1], "--help") == 0 ? 0 : 2;
  }
  st = arpr_scene_create(&scene, pos, 7, idx, 3, NULL);
  if (st != ARPR_OK) {
    fprintf(stderr, "minimal: arpr_scene_create: %s\n", arpr_status_string(st));
    return 1;
  }
  /* eight rays from (0, 1, -2), fanning from looking down to looking up */
  p.count = 8;
  for (i = 0; i < p.count; i++) {
    float o[3] = {0.0f, 1.0f, -2.0f};
    float d[3] = {0.0f, -0.6f + 0.2f * (float)i, 1.0f};
    arpr_packet_set_ray(&p, i, o, d, 0.0f, INFINITY);
  }
  st = arpr_intersect(scene, &p, ARPR_MODE_ADAPTIVE, NULL);
  if (st != ARPR_OK) {
    fprintf(stderr, "minimal: arpr_intersect: %s\n", arpr_status_string(st));
    arpr_scene_destroy(scene);
    return 1;
  }
  for (i = 0; i < p.count; i++) {
    if (p.tri[i] == ARPR_NO_HIT) {
      printf("ray %d: miss\n", i);
      continue;
    }
    printf("ray %d: triangle %u at t = %.4f (u %.3f, v %.3f)\n", i, (unsigned)p.tri[i],
           p.tmax[i], p.u[i], p.v[i]);
  }
  arpr_scene_destroy(scene);
  return 0;
}
