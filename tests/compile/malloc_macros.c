/* tests/compile/malloc_macros.c - ARPR_MALLOC/ARPR_FREE replace the default
   allocator; every block allocated through them is freed. */
#include <stdlib.h>
static long live_blocks, total_blocks;
static void *my_malloc(size_t n, void *user) { (void)user; live_blocks++; total_blocks++; return malloc(n); }
static void my_free(void *p, void *user) { (void)user; if (p) live_blocks--; free(p); }
#define ARPR_MALLOC(sz, user) my_malloc(sz, user)
#define ARPR_FREE(p, user) my_free(p, user)
#define ARPR_IMPLEMENTATION
#include "arpr.h"

int main(void) {
  static const float pos[] = { 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  static const uint32_t idx[] = { 0, 1, 2, 0, 1, 3, 0, 2, 3 };
  arpr_scene *s = NULL;
  if (arpr_scene_create(&s, pos, 4, idx, 3, NULL) != ARPR_OK) return 1;
  if (total_blocks == 0) return 2;
  arpr_scene_destroy(s);
  return live_blocks == 0 ? 0 : 3;
}
