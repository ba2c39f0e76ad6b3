/* tests/compile/impl.c - arpr.h with its implementation, compiled as C99
   and as C++ by tests/run.sh with every warning an error; then run. */
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include <math.h>
#include <stdlib.h>

int main(void) {
  static const float pos[] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  static const uint32_t idx[] = { 0, 1, 2 };
  arpr_scene *scene = NULL;
  arpr_packet *p = (arpr_packet *)calloc(1, sizeof(arpr_packet));
  int ok;
  if (!p || arpr_scene_create(&scene, pos, 3, idx, 1, NULL) != ARPR_OK) return 1;
  p->count = 1;
  p->ox[0] = .25f; p->oy[0] = .125f; p->oz[0] = -1; p->dx[0] = 0; p->dy[0] = 0; p->dz[0] = 1;
  p->tmin[0] = 0; p->tmax[0] = INFINITY;
  ok = arpr_intersect(scene, p, ARPR_MODE_ADAPTIVE, NULL) == ARPR_OK && p->tri[0] == 0 && p->tmax[0] == 1;
  arpr_scene_destroy(scene);
  free(p);
  return ok ? 0 : 1;
}
