/* tests/fuzz/fuzz_obj.c - libFuzzer harness: examples/obj.h obj_parse on
   arbitrary bytes, then scene creation and tracing (see fuzz_targets.h).
     clang -fsanitize=fuzzer,address,undefined -I. -Iexamples tests/fuzz/fuzz_obj.c
   `make fuzz` builds and runs it. */
#define ARPR_IMPLEMENTATION
#include "fuzz_targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char msg[512];
  if (fz_obj_bytes(data, size, msg, sizeof msg)) {
    fprintf(stderr, "fuzz_obj: %s\n", msg);
    abort();
  }
  return 0;
}
