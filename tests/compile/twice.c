/* tests/compile/twice.c - arpr.h included twice in one translation unit:
   once for declarations only, then twice with the implementation (the
   implementation must expand exactly once, and not be swallowed by the
   include guard). */
#include "arpr.h"
#include "arpr.h"
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "arpr.h"

int main(void) { return arpr_status_string(ARPR_OK) != 0 && arpr_mode_name(ARPR_MODE_EXACT) != 0 ? 0 : 1; }
