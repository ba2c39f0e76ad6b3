/* tests/compile/static_b.c - a second private (ARPR_STATIC) copy of the library;
   linked with static_a.c. */
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include <math.h>

int hit_b(void);
int hit_b(void) {
  static const float pos[] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  static const uint32_t idx[] = { 0, 1, 2 };
  static arpr_packet p;
  arpr_scene *s = NULL;
  int ok;
  if (arpr_scene_create(&s, pos, 3, idx, 1, NULL) != ARPR_OK) return 0;
  p.count = 1;
  p.ox[0] = .2f; p.oy[0] = .2f; p.oz[0] = 1; p.dx[0] = 0; p.dy[0] = 0; p.dz[0] = -2;
  p.tmin[0] = 0; p.tmax[0] = INFINITY;
  ok = arpr_intersect(s, &p, ARPR_MODE_EXACT, NULL) == ARPR_OK && p.tri[0] == 0 && p.tmax[0] == 0.5f;
  arpr_scene_destroy(s);
  return ok;
}
