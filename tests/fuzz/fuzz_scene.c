/* tests/fuzz/fuzz_scene.c - libFuzzer harness: arpr_scene_create from
   arbitrary floats and indices, then arbitrary rays traced in every mode
   against the reference (see fuzz_targets.h). `make fuzz` runs it. */
#define ARPR_IMPLEMENTATION
#include "fuzz_targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char msg[768];
  if (fz_scene_bytes(data, size, msg, sizeof msg)) {
    fprintf(stderr, "fuzz_scene: %s\n", msg);
    abort();
  }
  return 0;
}
