/* arpr.h - v0.1 - adaptive ray packet reordering ray tracer, single header, public domain / MIT (end of file)

   Traces rays against triangle meshes, coherent and incoherent alike, with a
   binned-SAH binary BVH and five traversal modes, the fastest of which
   adaptively reorders large ray packets (Boulos, Wald, Benthin, IEEE RT 2008).

   Do this:
      #define ARPR_IMPLEMENTATION
   before you include this file in *one* C or C++ file to create the
   implementation. Include it without the define everywhere else.

   TABLE OF CONTENTS
      1. Quick start
      2. Build and configuration macros
      3. Memory
      4. Errors
      5. Ray packets and traversal modes
      6. Reordering and traversal options
      7. Accuracy
      8. Shading callback and rendering driver
      9. Statistics
     10. Limits

   1. QUICK START
   --------------
      float pos[] = { 0,0,0,  1,0,0,  0,1,0 };
      uint32_t idx[] = { 0,1,2 };
      arpr_scene *scene;
      if (arpr_scene_create(&scene, pos, 3, idx, 1, NULL) != ARPR_OK) ...;
      arpr_packet p;                        (large: keep it static or heap)
      p.count = 1;
      p.ox[0]=.2f; p.oy[0]=.2f; p.oz[0]=-1; p.dx[0]=0; p.dy[0]=0; p.dz[0]=1;
      p.tmin[0]=0; p.tmax[0]=INFINITY;
      arpr_intersect(scene, &p, ARPR_MODE_ADAPTIVE, NULL);
      if (p.tri[0] != ARPR_NO_HIT) ... p.tmax[0] is the distance, p.u[0], p.v[0]
      arpr_scene_destroy(scene);

   2. BUILD AND CONFIGURATION MACROS (define before including the implementation)
   ------------------------------------------------------------------------------
      ARPR_IMPLEMENTATION  expand the implementation in this translation unit
      ARPR_STATIC          make every function static (private copy per TU)
      ARPR_API             decoration of public functions (default: extern)
      ARPR_ASSERT(x)       caller-bug checks (default: assert from assert.h)
      ARPR_MALLOC(sz,user) / ARPR_FREE(p,user)  default allocator (both or none)
      ARPR_NO_SIMD         use the portable scalar back end (1 lane) even on SSE
      ARPR_NO_THREADS      rendering driver runs on the calling thread only
      ARPR_STATS           compile the traversal counters in (zero cost without)
      ARPR_PACKET_MAX      rays per arpr_packet (default 256, multiple of 16)
      ARPR_STACK_MAX       maximum BVH depth and traversal stack (default 64)
      ARPR_BVH_BINS        default SAH bins (16; 4..64 at run time)
      ARPR_LEAF_MAX        default maximum triangles per leaf (4; 1..64)

      The SSE back end (4 lanes) is chosen when the compiler targets SSE2
      (every x86-64 compiler does); elsewhere the scalar back end is used.
      Results do not depend on the back end or on -ffp-contract/-mfma: the
      implementation turns floating-point contraction off for itself.

   3. MEMORY
   ---------
      A scene owns one block for nodes and triangles, allocated through the
      allocator in arpr_scene_options (or ARPR_MALLOC/ARPR_FREE, or malloc).
      Traversal allocates nothing: its working set lives on the caller's
      stack (about 130 bytes per ray of ARPR_PACKET_MAX plus the stack).
      The rendering driver allocates one tile buffer per thread.
      There is no global mutable state.

   4. ERRORS
   ---------
      Fallible calls return arpr_status: ARPR_OK (0) or a negative code;
      arpr_status_string() names it. Nothing aborts or exits. Bad scene input
      (NULL, zero counts, index out of range, NaN or Inf coordinate) returns a
      status and creates nothing. A degenerate (zero area) triangle is kept and
      never hit. A ray with NaN/Inf in its origin or direction, a zero
      direction, or tmin > tmax or NaN t bounds is simply not hit; the other
      rays of the packet are unaffected.

   5. RAY PACKETS AND TRAVERSAL MODES
   ----------------------------------
      arpr_packet is a structure of arrays of up to ARPR_PACKET_MAX rays.
      Inputs per ray: origin, direction (need not be normalised), tmin, tmax.
      arpr_intersect writes the closest hit: tmax becomes the hit distance,
      tri the triangle index (ARPR_NO_HIT when none), u and v the barycentric
      coordinates (hit point = (1-u-v)*v0 + u*v1 + v*v2). arpr_occluded writes
      occluded[i] = 1 when any triangle lies within [tmin, tmax], else 0.

      Every mode returns bit-identical results for every ray; a hit at equal t
      goes to the lower triangle index. The mode changes speed, never answers:
        ARPR_MODE_SINGLE    one ray at a time, scalar code
        ARPR_MODE_SIMD      4 rays at a time (one SSE register of rays)
        ARPR_MODE_PACKET    Wald/Boulos/Shirley 2007 large packets: speculative
                            first-ray test, interval all-miss, first-hit sweep
        ARPR_MODE_ADAPTIVE  Boulos/Wald/Benthin 2008: interval all-hit and
                            all-miss, SIMD sweep, trimming, compaction when
                            SIMD utilisation falls under a threshold (default)
        ARPR_MODE_EXACT     breadth first: compact after every box test

   6. REORDERING AND TRAVERSAL OPTIONS
   -----------------------------------
      arpr_intersect_ex/arpr_occluded_ex take an arpr_trace_options; fill it
      with arpr_trace_options_default() and change what you measure: the
      reorder threshold (0 never reorders, 1 always), the usefulness factor k
      (interval tests and interval recomputation only run for packets of at
      least k*lanes active rays), all-hit and all-miss on/off, interval
      recomputation (tight, loose, none), and the switch to SIMD traversal
      when a packet is down to one SIMD group.

   7. ACCURACY
   -----------
      The default triangle test is watertight (Woop, Benthin, Wald 2013): a
      ray through a shared edge or vertex of a closed mesh hits it. The box
      test is robust (far distance scaled by 1 + 2*gamma(3), Ize 2013). Both
      can be traded for the faster Moller-Trumbore test and a plain box test
      in arpr_scene_options. arpr_offset_origin() moves a hit point off its
      surface by an integer number of ulps along the normal (Waechter and
      Binder 2019) so that secondary rays do not re-hit it at any scale.

   8. SHADING CALLBACK AND RENDERING DRIVER
   ----------------------------------------
      arpr_render() splits the image into 16x16 tiles, asks the camera
      callback for one primary ray per pixel and sample, traces each tile as
      one packet, and hands the hits to the shade callback, which writes one
      RGB colour per ray and may trace any further packets itself (no ray
      queues). The image is the average over samples; it is the same for any
      thread count. Each ray carries a seed derived from (pixel, sample, seed).

   9. STATISTICS
   -------------
      With ARPR_STATS defined, every trace call given a non-NULL arpr_stats
      adds the paper's counters to it: box tests, interval tests, reorder
      moves, triangle tests, traversal steps, primitive (leaf) visits, per
      BVH depth activity and interval-skip counts, and box/leaf test counts
      for simulated SIMD widths 4..64. Without ARPR_STATS the argument is
      ignored and the counters cost nothing.

  10. LIMITS
   ----------
      At most 2^31-1 triangles and vertices. Scenes are static: rebuild to
      change them. The scene is read-only after creation, so any number of
      threads may trace it at once, each with its own packets and stats.
*/
#ifndef ARPR_H
#define ARPR_H

#include <stddef.h>
#include <stdint.h>

#define ARPR_VERSION_MAJOR 0
#define ARPR_VERSION_MINOR 1
#define ARPR_VERSION_PATCH 0

#ifndef ARPR_API
#ifdef ARPR_STATIC
#define ARPR_API static
#else
#define ARPR_API extern
#endif
#endif

#ifndef ARPR_PACKET_MAX
#define ARPR_PACKET_MAX 256
#endif
#ifndef ARPR_STACK_MAX
#define ARPR_STACK_MAX 64
#endif
#ifndef ARPR_BVH_BINS
#define ARPR_BVH_BINS 16
#endif
#ifndef ARPR_LEAF_MAX
#define ARPR_LEAF_MAX 4
#endif

/* Depth buckets of the per-depth counters; deeper nodes share the last. */
#define ARPR_STATS_DEPTHS 48
/* Simulated SIMD widths of the counters: 4, 8, 16, 32, 64 lanes. */
#define ARPR_STATS_WIDTHS 5

#define ARPR_NO_HIT 0xFFFFFFFFu

#ifdef __cplusplus
extern "C" {
#endif

/* ---- errors ------------------------------------------------------------ */

#define ARPR__STATUS_LIST(X)                                                   \
  X(ARPR_OK, 0, "ok")                                                          \
  X(ARPR_ERR_NULL, -1, "a required pointer is NULL")                           \
  X(ARPR_ERR_EMPTY, -2, "vertex or triangle count is zero")                    \
  X(ARPR_ERR_TOO_LARGE, -3, "count exceeds 2^31-1")                            \
  X(ARPR_ERR_INDEX_RANGE, -4, "a triangle index is out of range")              \
  X(ARPR_ERR_NONFINITE, -5, "a vertex coordinate is NaN or infinite")          \
  X(ARPR_ERR_OUT_OF_MEMORY, -6, "out of memory")                               \
  X(ARPR_ERR_BAD_OPTION, -7, "an option is out of its range")                  \
  X(ARPR_ERR_BAD_MODE, -8, "unknown traversal mode")                           \
  X(ARPR_ERR_PACKET_SIZE, -9, "packet count is not in 1..ARPR_PACKET_MAX")     \
  X(ARPR_ERR_THREAD, -10, "a thread could not be started")

typedef enum arpr_status {
#define ARPR__STATUS_ENUM(name, value, text) name = value,
  ARPR__STATUS_LIST(ARPR__STATUS_ENUM)
#undef ARPR__STATUS_ENUM
  ARPR__STATUS_END = -11
} arpr_status;

/* Name of a status, for messages; never NULL. */
ARPR_API const char *arpr_status_string(arpr_status status);

/* ---- scene ------------------------------------------------------------- */

typedef struct arpr_scene arpr_scene;

typedef struct arpr_allocator {
  void *(*alloc)(size_t size, void *user); /* NULL: ARPR_MALLOC or malloc */
  void (*free)(void *ptr, void *user);
  void *user;
} arpr_allocator;

typedef enum arpr_triangle_test {
  ARPR_TRIANGLE_WATERTIGHT = 0, /* Woop, Benthin, Wald 2013 (default) */
  ARPR_TRIANGLE_MOLLER = 1      /* Moller-Trumbore: faster, can leak */
} arpr_triangle_test;

typedef enum arpr_box_test {
  ARPR_BOX_ROBUST = 0, /* far distance scaled by 1+2*gamma(3) (default) */
  ARPR_BOX_PLAIN = 1
} arpr_box_test;

/* Zero-initialised options are the defaults. */
typedef struct arpr_scene_options {
  int bins;          /* SAH bins per axis, 4..64; 0 = ARPR_BVH_BINS */
  int leaf_max;      /* max triangles per leaf, 1..64; 0 = ARPR_LEAF_MAX */
  arpr_triangle_test triangle_test;
  arpr_box_test box_test;
  arpr_allocator allocator;
} arpr_scene_options;

/* Builds a scene from positions[3*vertex_count] (x,y,z) and
   indices[3*triangle_count]. The arrays are copied: the caller keeps them.
   Returns ARPR_OK and *out_scene, or an error and *out_scene = NULL. */
ARPR_API arpr_status arpr_scene_create(arpr_scene **out_scene,
                                       const float *positions,
                                       uint32_t vertex_count,
                                       const uint32_t *indices,
                                       uint32_t triangle_count,
                                       const arpr_scene_options *options);
ARPR_API void arpr_scene_destroy(arpr_scene *scene); /* NULL is fine */

typedef struct arpr_scene_info {
  uint32_t triangle_count;
  uint32_t degenerate_count; /* zero-area triangles (kept, never hit) */
  uint32_t node_count;
  uint32_t leaf_count;
  uint32_t max_depth;
  uint32_t max_leaf_size;
  double build_seconds;
  double sah_cost; /* C_trav=1 per node, C_tri=1 per triangle, by area */
  size_t bytes;    /* memory of the scene */
  double bytes_per_triangle;
  float bounds_min[3], bounds_max[3];
  int bins, leaf_max;
} arpr_scene_info;

ARPR_API arpr_status arpr_scene_get_info(const arpr_scene *scene,
                                         arpr_scene_info *info);

/* The three vertices of triangle `id` (as given), for normals and shading. */
ARPR_API arpr_status arpr_scene_get_triangle(const arpr_scene *scene,
                                             uint32_t id, float v0[3],
                                             float v1[3], float v2[3]);

/* Checks the BVH's invariants (every triangle in exactly one leaf, child
   bounds inside the parent's, leaf sizes, depth); ARPR_OK when they hold. */
ARPR_API arpr_status arpr_scene_validate(const arpr_scene *scene);

/* ---- ray packets and traversal ----------------------------------------- */

typedef enum arpr_mode {
  ARPR_MODE_ADAPTIVE = 0, /* the default */
  ARPR_MODE_SINGLE = 1,
  ARPR_MODE_SIMD = 2,
  ARPR_MODE_PACKET = 3,
  ARPR_MODE_EXACT = 4,
  ARPR_MODE_COUNT = 5
} arpr_mode;

/* Name of a mode ("single", "simd", "packet", "adaptive", "exact"). */
ARPR_API const char *arpr_mode_name(arpr_mode mode);
/* Parses a mode name; returns ARPR_ERR_BAD_MODE when unknown. */
ARPR_API arpr_status arpr_mode_parse(const char *name, arpr_mode *mode);

typedef struct arpr_packet {
  int count; /* rays in use, 1..ARPR_PACKET_MAX */
  float ox[ARPR_PACKET_MAX], oy[ARPR_PACKET_MAX], oz[ARPR_PACKET_MAX];
  float dx[ARPR_PACKET_MAX], dy[ARPR_PACKET_MAX], dz[ARPR_PACKET_MAX];
  float tmin[ARPR_PACKET_MAX];
  float tmax[ARPR_PACKET_MAX]; /* in: ray end; out: hit distance */
  uint32_t tri[ARPR_PACKET_MAX]; /* out: triangle id or ARPR_NO_HIT */
  float u[ARPR_PACKET_MAX], v[ARPR_PACKET_MAX]; /* out: barycentrics */
  uint8_t occluded[ARPR_PACKET_MAX];            /* out of arpr_occluded */
} arpr_packet;

/* Sets ray i of a packet (no checks beyond the index). */
ARPR_API void arpr_packet_set_ray(arpr_packet *packet, int i,
                                  const float origin[3], const float dir[3],
                                  float tmin, float tmax);

typedef enum arpr_recompute {
  ARPR_RECOMPUTE_TIGHT = 0, /* origins moved to their node entry points */
  ARPR_RECOMPUTE_LOOSE = 1, /* bounds of the rays as they are */
  ARPR_RECOMPUTE_NONE = 2   /* keep the packet's first intervals */
} arpr_recompute;

typedef struct arpr_trace_options {
  float reorder_threshold; /* compact when utilisation < this; 0 never */
  float usefulness_k;      /* interval work only for >= k*lanes rays */
  int all_hit;             /* interval all-hit test on/off (ADAPTIVE) */
  int all_miss;            /* interval all-miss test on/off */
  arpr_recompute recompute;
  int switch_to_simd; /* one SIMD group left: continue as SIMD */
} arpr_trace_options;

ARPR_API arpr_trace_options arpr_trace_options_default(void);

typedef struct arpr_stats {
  uint64_t rays;             /* rays traced (valid ones) */
  uint64_t box_tests;        /* a SIMD box test of up to W rays counts 1 */
  uint64_t interval_tests;   /* interval all-hit and all-miss tests */
  uint64_t reorder_moves;    /* rays moved by compaction */
  uint64_t triangle_tests;   /* a SIMD triangle test counts 1 */
  uint64_t traversal_steps;  /* nodes visited by a packet (or ray) */
  uint64_t primitive_visits; /* leaves visited by a packet (or ray) */
  uint64_t allhit_tests, allhit_success, allhit_wrong; /* wrong: a ray missed */
  uint64_t allmiss_tests, allmiss_success;
  uint64_t compactions;
  uint64_t depth_active_rays[ARPR_STATS_DEPTHS]; /* rays that hit, per depth */
  uint64_t depth_lanes[ARPR_STATS_DEPTHS];  /* lanes of the SIMD groups used */
  uint64_t depth_ia_skipped[ARPR_STATS_DEPTHS]; /* ray tests saved by IA */
  uint64_t depth_scalar_tests[ARPR_STATS_DEPTHS]; /* rays that reached it */
  /* box and leaf tests at simulated SIMD widths 4,8,16,32,64: each test of
     a ray range counts the aligned groups of that width holding an active
     ray; the scalar counts are the active rays. */
  uint64_t sim_box_tests[ARPR_STATS_WIDTHS], sim_leaf_tests[ARPR_STATS_WIDTHS];
  uint64_t sim_box_scalar, sim_leaf_scalar;
} arpr_stats;

ARPR_API void arpr_stats_reset(arpr_stats *stats);
/* total += part, counter by counter */
ARPR_API void arpr_stats_add(arpr_stats *total, const arpr_stats *part);
/* 1 when the library was compiled with ARPR_STATS, else 0 */
ARPR_API int arpr_stats_enabled(void);

/* Closest hit for every ray of the packet (see section 5). */
ARPR_API arpr_status arpr_intersect(const arpr_scene *scene,
                                    arpr_packet *packet, arpr_mode mode,
                                    arpr_stats *stats);
/* Any hit within [tmin, tmax]: occluded[i] = 1 or 0. */
ARPR_API arpr_status arpr_occluded(const arpr_scene *scene,
                                   arpr_packet *packet, arpr_mode mode,
                                   arpr_stats *stats);
ARPR_API arpr_status arpr_intersect_ex(const arpr_scene *scene,
                                       arpr_packet *packet, arpr_mode mode,
                                       const arpr_trace_options *options,
                                       arpr_stats *stats);
ARPR_API arpr_status arpr_occluded_ex(const arpr_scene *scene,
                                      arpr_packet *packet, arpr_mode mode,
                                      const arpr_trace_options *options,
                                      arpr_stats *stats);

/* Brute-force reference: every ray against every triangle with the same
   triangle test as the traversal modes, no BVH. O(rays * triangles); for
   tests and for checking a build. Results equal every mode's bit for bit. */
ARPR_API arpr_status arpr_intersect_reference(const arpr_scene *scene,
                                              arpr_packet *packet);
ARPR_API arpr_status arpr_occluded_reference(const arpr_scene *scene,
                                             arpr_packet *packet);

/* Geometric unit normal of triangle id (v1-v0 x v2-v0), zero if degenerate. */
ARPR_API arpr_status arpr_scene_get_normal(const arpr_scene *scene,
                                           uint32_t id, float n[3]);

/* Moves point p off a surface with normal n (need not be unit, pointing to
   the side the new ray leaves from) by an integer number of ulps, so that a
   ray starting at out[] does not hit the surface again (Waechter, Binder
   2019). Works at any scale; out may alias p. */
ARPR_API void arpr_offset_origin(const float p[3], const float n[3],
                                 float out[3]);

/* ---- rendering driver -------------------------------------------------- */

#define ARPR_TILE_SIZE 16

/* Primary ray for pixel (x, y), sample s, with a per-sample seed; x grows to
   the right, y downwards. Returns origin and direction. */
typedef void (*arpr_camera_fn)(void *user, int x, int y, int sample,
                               uint32_t seed, float origin[3], float dir[3]);

typedef struct arpr_shade_batch {
  const arpr_scene *scene;
  arpr_packet *hits;       /* primary rays after arpr_intersect */
  int count;               /* rays in the batch (== hits->count) */
  const int *x, *y;        /* pixel of each ray */
  int sample;              /* sample index of this batch */
  const uint32_t *seed;    /* per-ray seed: hash of pixel, sample, seed */
  float *rgb;              /* out: 3 floats per ray */
  arpr_mode mode;          /* trace secondary rays with these */
  const arpr_trace_options *options;
  arpr_stats *stats;       /* this thread's counters (may be NULL) */
  int thread;              /* 0..threads-1 */
} arpr_shade_batch;

typedef void (*arpr_shade_fn)(void *user, const arpr_shade_batch *batch);

typedef struct arpr_render_desc {
  const arpr_scene *scene;
  int width, height;     /* pixels */
  int samples;           /* per pixel, >= 1 */
  arpr_mode mode;
  const arpr_trace_options *options; /* NULL: defaults */
  int threads;           /* 0 or 1: calling thread only */
  uint32_t seed;
  arpr_camera_fn camera;
  arpr_shade_fn shade;
  void *user;            /* passed to camera and shade */
  float *image;          /* out: width*height*3 floats, row-major RGB */
  arpr_stats *stats;     /* out (may be NULL): sum over all threads */
  void (*progress)(void *user, int tiles_done, int tiles_total); /* or NULL */
} arpr_render_desc;

/* Renders the image (section 8). Returns ARPR_OK or an error. */
ARPR_API arpr_status arpr_render(const arpr_render_desc *desc);

/* The seed of pixel (x, y), sample s, under render seed `seed` (what the
   driver hands to the camera and in batch->seed). */
ARPR_API uint32_t arpr_pixel_seed(uint32_t seed, int x, int y, int sample);

#ifdef __cplusplus
}
#endif
#endif /* ARPR_H */
