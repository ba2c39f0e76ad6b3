/* bench.h - the interface between the bench's translation units.

   bench.c (timing build, no counters), bench_stats.c (-DARPR_STATS, the
   counters) and bench_big.c (-DARPR_PACKET_MAX=4096) each expand their own
   private copy of arpr.h (ARPR_STATIC in the last two), so nothing of arpr's
   internals crosses a unit: only the captured rays as plain arrays, the
   mesh as plain arrays, and the public value types arpr_stats,
   arpr_trace_options and arpr_mode, whose layout no macro changes. */
#ifndef BENCH_H
#define BENCH_H

#include <stddef.h>
#include <stdint.h>

#include "arpr.h"

#define BENCH_KINDS 18 /* WL_KIND_COUNT: primary, shadow, bounce 1..16 */

/* Every ray of one render, in capture order, grouped in the packets the
   renderer traced. The ref_* answers are SINGLE's. */
typedef struct bench_rays {
  size_t n, cap;
  float *ox, *oy, *oz, *dx, *dy, *dz, *tmin, *tmax;
  size_t npk, pkcap;
  uint32_t *pk_first;
  uint16_t *pk_count;
  uint8_t *pk_kind;  /* WL_KIND_* */
  uint8_t *pk_occl;  /* 1: shadow ray packet (arpr_occluded) */
  uint8_t *pk_class; /* regrouping class: kind, or 32 + depth for shadows */
  uint32_t *ref_tri; /* SINGLE's triangle id (intersect) */
  uint32_t *ref_t;   /* SINGLE's hit distance bits (intersect) */
  uint8_t *ref_occ;  /* SINGLE's occlusion flag (occluded) */
  uint64_t kind_rays[BENCH_KINDS];
} bench_rays;

typedef struct bench_mesh {
  const float *positions;
  uint32_t vertex_count;
  const uint32_t *indices;
  uint32_t triangle_count;
  int branching; /* of the scene built from it (0: the default) */
} bench_mesh;

/* ---- bench_stats.c: the same rays through a counting build ---- */
/* Opens a counting scene; NULL on failure (message in err). */
void *bs_open(const bench_mesh *m, char *err, size_t errsize);
void bs_close(void *h);
int bs_stats_enabled(void);
/* Traces every packet of r with mode/options into *stats (reset first).
   Returns the number of rays whose answer differs from r's reference
   (0 expected), or -1 on an arpr error. */
long bs_trace(void *h, const bench_rays *r, arpr_mode mode, const arpr_trace_options *opt,
              arpr_stats *stats);

/* ---- bench_big.c: a build with ARPR_PACKET_MAX = 4096 ---- */
#define BB_PACKET_MAX 4096
void *bb_open(const bench_mesh *m, char *err, size_t errsize);
void bb_close(void *h);
/* Regroups r into packets of `size` rays (1..BB_PACKET_MAX): the rays of
   each class in capture (tile, then pixel) order, chopped. 0 or -1. */
int bb_regroup(void *h, const bench_rays *r, int size);
/* Checks the regrouped rays against the reference: mismatching rays. */
long bb_check(void *h, arpr_mode mode);
/* Seconds to trace the regrouped rays once with mode; < 0 on error. */
double bb_time(void *h, arpr_mode mode);
size_t bb_packets(void *h);


#endif
