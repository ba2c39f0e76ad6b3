/* bench/tbound_prev.c - the previous release of arpr.h (before the |t| > dt
   rule, extracted by make into build/arpr_prev.h), private to this file,
   behind two plain functions for bench/tbound.c. */
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#include "arpr_prev.h"

void *prev_scene(const float *pos, uint32_t nv, const uint32_t *ix, uint32_t nt) {
  arpr_scene *s = NULL;
  return arpr_scene_create(&s, pos, nv, ix, nt, NULL) == ARPR_OK ? (void *)s : NULL;
}
void prev_destroy(void *s) { arpr_scene_destroy((arpr_scene *)s); }
/* p: an arpr_packet of the new header (the layout did not change) */
int prev_trace(const void *s, void *p, int mode, int occlusion) {
  return occlusion ? (int)arpr_occluded((const arpr_scene *)s, (arpr_packet *)p, (arpr_mode)mode, NULL)
                   : (int)arpr_intersect((const arpr_scene *)s, (arpr_packet *)p, (arpr_mode)mode, NULL);
}
