/* tests/util.h - shared helpers of the arpr tests: a deterministic RNG, a
   growable triangle mesh with scene generators, ray packet generators and
   the all-modes-versus-reference comparison. */
#ifndef TEST_UTIL_H
#define TEST_UTIL_H
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "arpr.h"
#include "harness.h"

/* ---- rng (splitmix64) ---- */
typedef struct rng { uint64_t s; } rng;
uint32_t rng_u32(rng *r);
float rng_f01(rng *r);                  /* [0,1), 24-bit, exact */
float rng_range(rng *r, float a, float b);
int rng_int(rng *r, int n);             /* 0..n-1 */
void rng_dir(rng *r, float d[3]);       /* random direction, not unit */

/* sizes scaled by --scale, at least lo */
int scaled(int n, int lo);

/* ---- meshes ---- */
typedef struct tmesh {
  float *p; uint32_t nv, capv;
  uint32_t *ix; uint32_t nt, capt;
} tmesh;
uint32_t tm_vert(tmesh *m, float x, float y, float z);
uint32_t tm_vert_shared(tmesh *m, float x, float y, float z); /* dedups */
void tm_tri(tmesh *m, uint32_t a, uint32_t b, uint32_t c);
void tm_free(tmesh *m);
void tm_bounds(const tmesh *m, float lo[3], float hi[3]);
void gen_soup(tmesh *m, rng *r, int n, float lo, float hi, float size);
void gen_sphere(tmesh *m, float cx, float cy, float cz, float rad, int slices, int stacks);
void gen_box(tmesh *m, const float lo[3], const float hi[3], int n);
void gen_grid(tmesh *m, int nx, int ny, float z, rng *r);
void gen_dups(tmesh *m, rng *r, int groups, int copies);
/* 8 small triangles at each power of two 2^-36..2^38 along x: a tree as deep
   as the stack bound allows (binary height 34) */
void gen_deep(tmesh *m, rng *r);
arpr_scene *tm_scene(const tmesh *m, const arpr_scene_options *opt);
/* the scenes of the counter and quality tests: binary tree, 16 bins, leaves
   of at most 4 (see util.c); o may be NULL; its zero fields are filled */
arpr_scene *counter_scene(const tmesh *m, arpr_scene_options *o);
/* lanes of the back end arpr.h picks (its documented rule, section 2) */
#if defined(ARPR_NO_SIMD)
#define TEST_W 1
#elif defined(ARPR_SIMD_WIDTH)
#define TEST_W 0 /* not derived here: the tests that need it skip */
#elif defined(__AVX512F__)
#define TEST_W 16
#elif defined(__AVX2__)
#define TEST_W 8
#elif defined(__SSE2__) || defined(_M_X64)
#define TEST_W 4
#else
#define TEST_W 1
#endif

/* ---- rays ---- */
enum ray_kind {
  RK_INCOHERENT, RK_PINHOLE, RK_OCTANTS, RK_ZEROS, RK_AXIS, RK_TOWARD, RK_MIXED,
  RK_COUNT
};
arpr_packet *pk_new(void);
void pk_ray(arpr_packet *p, int i, const float o[3], const float d[3], float tmin, float tmax);
/* fills n rays of a kind around mesh m's bounds; tflags: 1 random finite
   tmax, 2 random tmin > 0 */
void pk_fill(arpr_packet *p, rng *r, int n, int kind, const tmesh *m, int tflags);
extern const arpr_mode all_modes[5];

/* Traces packet `in` with the reference and every mode, AUTO too (intersect and
   occluded, arpr_*_ex when opt != NULL) and CHECKs bit-identity. Returns
   the number of mismatching rays. */
int check_modes(const arpr_scene *s, const arpr_packet *in, const char *what,
                const arpr_trace_options *opt);
/* Same but only the reference results (out may be NULL) */
void trace_ref(const arpr_scene *s, const arpr_packet *in, arpr_packet *isect, arpr_packet *occ);
/* Every mode (AUTO too), arpr_intersect1/arpr_occluded1 and the streams
   (every mode, sorted and not) on s against expected answers: ei of
   intersect (tri, t, u, v and front bit for bit), eo of occluded; CHECKs
   each and returns the mismatches. */
int check_expected(const arpr_scene *s, const arpr_packet *in, const arpr_packet *ei, const arpr_packet *eo,
                   const char *what);
void print_ray(const arpr_packet *p, int i);
int same_f(float a, float b); /* bitwise equal */
#endif
