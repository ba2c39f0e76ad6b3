/* bench/timing.h - the clock of every bench tool (capture.h includes it
   for bench and bench_embree) and the median of the standalone ones
   (bench_refit, instances, big_scene, accuracy). Everything static. */
#ifndef BENCH_TIMING_H
#define BENCH_TIMING_H
#include <stdlib.h>
#include <time.h>

#if defined(__GNUC__) || defined(__clang__)
#define BENCH__FN static __attribute__((unused))
#else
#define BENCH__FN static
#endif

/* seconds of a monotonic clock */
BENCH__FN double bench_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

BENCH__FN int bench__cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* the median of v[0..n) (sorts v) */
BENCH__FN double bench_median(double *v, int n) {
  qsort(v, (size_t)n, sizeof *v, bench__cmp_d);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
#endif
