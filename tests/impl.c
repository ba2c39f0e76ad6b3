/* tests/impl.c - the one translation unit of the runner that expands the
   arpr implementation (with whatever -D flags the configuration sets). */
#define ARPR_IMPLEMENTATION
#include "arpr.h"
