/* arpr.h - v0.1 - adaptive ray packet reordering ray tracer, single header, public domain / MIT (end of file)

   Traces rays against triangle meshes, coherent and incoherent alike, with a
   binned-SAH BVH (a binary tree collapsed into 4- or 8-wide nodes over
   leaf blocks of triangles; the binary tree alone on request) and five
   traversal modes, the fastest of which adaptively reorders large ray
   packets (Boulos, Wald, Benthin, IEEE RT 2008).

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
      p.tmin[0]=0; p.tmax[0]=INFINITY; p.mask[0]=0; (0: all instances)
      arpr_intersect(scene, &p, ARPR_MODE_ADAPTIVE, NULL);
      if (p.tri[0] != ARPR_NO_HIT) ... p.tmax[0] is the distance, p.u[0], p.v[0]

      arpr_ray r = { { .2f, .2f, -1 }, 0, { 0, 0, 1 }, INFINITY };  (one ray:
      arpr_hit h;                                 no packet, small stack)
      if (arpr_intersect1(scene, &r, &h)) ... h.t, h.tri, h.u, h.v
      if (arpr_occluded1(scene, &r)) ...
      arpr_scene_destroy(scene);

   2. BUILD AND CONFIGURATION MACROS (define before including the implementation)
   ------------------------------------------------------------------------------
      ARPR_IMPLEMENTATION  expand the implementation in this translation unit
      ARPR_STATIC          make every function static (private copy per TU)
      ARPR_API             decoration of public functions (default: extern)
      ARPR_ASSERT(x)       caller-bug checks (default: assert from assert.h)
      ARPR_MALLOC(sz,user) / ARPR_FREE(p,user)  default allocator (both or none)
      ARPR_NO_HUGEPAGES    the default allocator maps no huge pages (Linux)
      ARPR_NO_SIMD         use the portable scalar back end (1 lane) even on SSE
      ARPR_NO_THREADS      rendering driver runs on the calling thread only
      ARPR_STATS           compile the traversal counters in (zero cost without)
      ARPR_PACKET_MAX      rays per arpr_packet (default 256, multiple of 16)
      ARPR_STACK_MAX       maximum BVH depth and traversal stack (default 64)
      ARPR_BVH_BINS        default SAH bins (16; 4..64 at run time)
      ARPR_LEAF_MAX        default maximum triangles per leaf (4; 1..64)

      ARPR_SIMD_WIDTH      cap the back end: 16, 8, 4 or 1 lanes

      The back end is the widest the compiler targets: AVX-512F (16 lanes,
      e.g. -march=native on this project's machines), AVX2 (8, -mavx2), SSE2
      (4, every x86-64 compiler), else the portable scalar one (1 lane).
      SIMD mode traces one register of rays; the packet modes sweep their
      rays that many at a time. The one-ray leaf test (SINGLE,
      arpr_intersect1) takes 4 triangles at a time on every x86 back end.
      Results do not depend on the back end or on -ffp-contract/-mfma: the
      triangle test's products go through a barrier that keeps the
      compiler from fusing them.

   3. MEMORY
   ---------
      A scene owns one block for nodes and triangles, allocated through the
      allocator in arpr_scene_options (or ARPR_MALLOC/ARPR_FREE, or the
      default: malloc, except that on Linux (x86, arm64) blocks of 4 MB and
      more, and a build's temporaries of 1 MB and more, are mapped 2 MB
      aligned and offered to transparent huge pages with madvise;
      ARPR_NO_HUGEPAGES turns that off). Huge pages spare the build most of
      its page faults (about 9.5 us per fresh 4 KB page on this project's
      VMs, against 0.12 ms for a 2 MB page when the kernel has one ready):
      Conference built in 0.11 s instead of 0.22 s (SSE, 8 slots, one
      process, median of 9 builds alternating with the plain malloc
      allocator; the first builds 0.23 and 0.27 s). The build's
      temporaries are 32 bytes per triangle of references (bounds and
      index, partitioned in place) and room for 2 binary nodes per
      triangle (with the wide tree, 2 floats more per triangle: the leaves'
      areas and the slots' occlusion order); bench/BUILD.md has the build
      times beside Embree's.
      Packet and one-ray traversal allocate nothing: their working set
      lives on the caller's stack. The stream calls allocate their packet,
      its working copy, ADAPTIVE's state, an instance scene's per-ray state
      and the sort keys (about 60 KB + 16 bytes per ray of
      a window of up to 2^18 rays) per call through the scene's allocator,
      and free them before they return. Measured (tests/test_holes.c, every mode, intersect and
      occluded, ARPR_PACKET_MAX 256, gcc 12): about 40 KB with the SSE and
      scalar back ends, 43 KB with AVX2, 48-50 KB with AVX-512, at -O0 to
      -O3 alike (clang: up to 52 KB): a 64 KB stack is enough. A tracer
      (arpr_tracer_create, about 60 KB once, through the allocator given)
      holds that working set instead: packets traced through it keep only
      the traversal stacks on the caller's (under 16 KB, tests/test_stream.c).
      arpr_intersect1/arpr_occluded1 use under 2 KB when optimised (-O1
      and up: 1.2-2.0 KB measured with gcc and clang, SSE to AVX-512,
      ARPR_STACK_MAX 64; tests/test_core.c); at -O0 up to 4.9 KB (gcc
      SSE) and 5.2 KB (gcc AVX-512), the compiler keeping every vector
      temporary. A scene holds the binary tree (32-byte nodes) and
      its triangles once: with branching 2 as 40-byte records in leaf
      order, else in the wide tree's leaf blocks (40 bytes per triangle, no
      padding), which the binary leaves then name too; the wide tree adds
      128 or 256 bytes per node. The copy of the indices is 12 bytes per
      triangle. Measured (arpr_scene_get_info, SSE to AVX-512 back ends,
      whose wide trees have leaves sized for blocks of 4: >>bvh_build):
      Conference 87.2 bytes per triangle binary only, 97.1 at 4 wide,
      100.7 at 8 (the default on every SIMD back end); Sponza 88.7, 95.4,
      97.9; Sibenik 89.8, 97.8, 100.0 (the scalar back end's wide trees:
      Conference 113.5 and 118.4). Degenerate triangles count
      like the others (they keep their place in the tree for
      arpr_scene_refit). The copy of the positions is 12 bytes per vertex
      (rounded up to 64): share_positions = 1 drops it (atrium, 44678
      triangles, 26172 vertices: 94.4 -> 87.4 bytes per triangle at 8
      wide; a triangle soup without shared vertices: 36 bytes per
      triangle), share_indices = 1 the index copy (atrium with both shared:
      75.4; tests/test_refit.c prints the figures). wide_only = 1 drops the
      binary tree (PACKET and AUTO's camera tiles then run ADAPTIVE's wide
      traversal, >>wide_only): Conference 80.8, and 61.8 with both shared
      (Sponza 79.0 and 59.8). Embree 3.13.5 holds
      82.5 (isa=sse4.2) to 85.9 (AVX-512) bytes per triangle of Conference
      with its vertex and index buffers, 19 of them the buffers
      (bench/EMBREE-one-ray.md, bench/BUILD.md). arpr_scene_refit
      allocates nothing.
      The rendering driver allocates one tile buffer, one tracer and one
      worker record per thread, through the scene's allocator.
      An instance scene owns one block (through the allocator of its
      options): the top-level tree (32 bytes per node plus 16 for its
      growth, 2 nodes per instance), the instance records (160 bytes each), and the
      leaf order; the instanced scenes stay the caller's. Its creation and
      update allocate temporary build arrays (about 100 bytes per instance
      and the 33 KB of bins) and free them before they return. Tracing it
      allocates nothing either: a packet trace holds the working copy of
      one instance's rays (as a plain trace) plus about 10 KB of per-ray
      state (best hit saved, reciprocals, a top-level stack with one bit
      per ray per entry); in all, every mode (tests/test_instances.c, gcc
      12 -O2): 49 KB scalar, 51 KB SSE, 54 KB AVX2, 58 KB AVX-512; the stream calls keep that state in their
      heap block. The one-ray calls add a stack of 64 top-level node
      indices (256 bytes) to the plain kernel's frame.
      There is no global mutable state.

   4. ERRORS
   ---------
      Fallible calls return arpr_status: ARPR_OK (0) or a negative code;
      arpr_status_string() names it. Nothing aborts or exits. Bad scene input
      (NULL, zero counts, index out of range, NaN or Inf coordinate) returns a
      status and creates nothing. A degenerate (zero area, in double) triangle
      is kept in the tree and never hit (until a refit gives it an area). A ray with NaN/Inf in its origin or direction, a zero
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
        ARPR_MODE_SINGLE    one ray at a time on the wide tree (all children
                            of a node in one SIMD step, nearest first; a
                            leaf's triangles W at a time), or with
                            branching 2 on the binary tree, scalar code (the
                            paper's SINGLE); the same as arpr_intersect1
        ARPR_MODE_SIMD      one SIMD register of rays at a time (4 on SSE,
                            8 AVX2, 16 AVX-512), on the wide tree (each
                            child box of a node tested with the register,
                            children entered nearest first; once at most 2
                            of its rays (4 of 16) are left, each goes on
                            alone with the one-ray kernel), or with
                            branching 2 on the binary tree
        ARPR_MODE_PACKET    Wald/Boulos/Shirley 2007 large packets: speculative
                            first-ray test, interval all-miss, first-hit sweep
        ARPR_MODE_ADAPTIVE  Boulos/Wald/Benthin 2008: interval all-hit and
                            all-miss, SIMD sweep, trimming, compaction when
                            SIMD utilisation falls under a threshold (default);
                            on wide trees only for packets of one origin,
                            the others as AUTO traces them (option hybrid)
        ARPR_MODE_EXACT     breadth first: compact after every box test
        ARPR_MODE_AUTO      per packet: a camera tile (one origin,
                            directions close, 16 rays or more) PACKET's
                            traversal, which leaves a node that at most
                            half of its SIMD groups hit to those groups
                            (SIMD traversal); anything else SINGLE
                            (with 16 lanes SIMD from 16 rays on; measured,
                            see >>auto in the implementation)

      Two-level scenes (arpr_scene_create_instances) are traced by the same
      calls, with the same bits from every mode: the top-level tree is
      traversed per packet, and at each instance the rays whose mask and
      box select it are transformed into its object space and traced as a
      packet (a sub-packet of them) in the requested mode (SINGLE: ray by
      ray, as arpr_intersect1). inst[] gets the instance's id; a ray's mask
      (0 = all ones) skips the instances whose mask it does not share.

      Any number of rays at once: arpr_intersect_stream/arpr_occluded_stream
      take an array of arpr_ray and form the packets themselves (sorted
      into coherent packets with the option stream_sort); the answers land
      in the caller's order and are those of arpr_intersect1/arpr_occluded1.

   6. REORDERING AND TRAVERSAL OPTIONS
   -----------------------------------
      arpr_intersect_ex/arpr_occluded_ex take an arpr_trace_options; fill it
      with arpr_trace_options_default() and change what you measure: the
      reorder threshold (0 never reorders, 1 always), the usefulness factor k
      (interval tests and interval recomputation only run for packets of at
      least k*lanes active rays), all-hit and all-miss on/off, interval
      recomputation (tight, loose, none), and the switch to SIMD traversal
      when a packet is down to a few SIMD groups (32 rays; 1 = the paper's
      one group), and the hybrid (on by default, wide trees): ADAPTIVE
      traces a packet whose rays do not share their origin (bounce and
      shadow rays) without the packet traversal, each ray alone by the
      one-ray kernel (with 16 lanes: as SIMD groups), the way AUTO does;
      hybrid = 0 gives the paper's traversal for every packet. stream_sort:
      the stream calls sort their rays into packets (octant, origin cell,
      direction cell).

   7. ACCURACY
   -----------
      The default triangle test is watertight (Woop, Benthin, Wald 2013): a
      ray through a shared edge or vertex of a closed mesh hits it. The box
      test is robust: boxes are grown by 2^-18 of the coordinates' magnitude
      and the exit distance by 1 + 2*gamma(3) (Ize 2013), and boxes are culled
      against the best hit plus a slack that bounds the triangle test's
      error, so no traversal order can lose a hit that another finds: every
      mode equals the brute-force reference bit for bit. Both can be traded
      in arpr_scene_options: Moller-Trumbore (leaks through shared edges, and
      for a ray grazing a triangle - nearly in its plane - its error is
      unbounded, so there modes may disagree; elsewhere identical), and the
      plain textbook box test
      (not conservative: it can lose hits on box faces, edges and vertices,
      and then modes may disagree; it exists to measure the price).
      A hit needs a finite t. A watertight hit also needs |t| > dt, a
      conservative bound on the rounding error of t (pbrt-v4's, in units
      that do not depend on the direction's length): a surface closer to
      the origin than its own error may lie on either side of it, and is
      no hit (a hit at t = -0 is never reported). Moller-Trumbore rejects
      t = +-0 only. Secondary rays: start them at arpr_hit_origin(scene,
      tri, u, v, dir) - the hit point moved off the triangle's exact plane
      by a bound on its own rounding error - and they never hit the surface
      they leave, at any scale or distance from the origin. arpr_offset_origin
      (p, n) does the same for points whose error is a few ulps of their
      largest coordinate (16 ulps of it, relative: pictures do not change
      with the scene's units).
      Answers depend only on the triangles and the rays, never on the
      tree: after arpr_scene_refit every mode gives the bits a fresh
      arpr_scene_create of the new positions gives (tests/test_refit.c).
      The front flag comes from the sign of the triangle test's
      determinant (det > 0: front, in both tests and every kernel), so it
      is the same in every mode; for a ray nearly in the triangle's plane
      it may disagree with dot(dir, n) computed exactly, as the hit itself
      may. Back-face culling (cull_back) drops a candidate by that flag
      before it can win, so a culled face never hides what lies behind it.
      Any-hit filter: the answer is the least (t, triangle index) over the
      candidates the filter accepts, which no traversal order changes, so
      every mode gives the same bits as long as the filter is a pure
      function of its arguments; a rejected hit never costs a hit behind
      it, ties included. The filter is called for every candidate that
      would otherwise become the hit (for occlusion: every candidate within
      [tmin, tmax]), possibly more than once for one triangle and ray, in
      any order, and from every thread that traces the scene at once.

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
      ignored and the counters cost nothing. On an instance scene `rays`
      counts a ray once per instance it is traced in, the other counters
      add the top level's nodes (traversal steps) and leaves (primitive
      visits) to those of the instances' scenes. SINGLE on the wide tree counts
      a traversal step per node or leaf visited and a box test per SIMD
      step over a node's children; SIMD on the wide tree a step per node
      or leaf a register of rays visits and a box test per used child
      slot it tests, its depths those of the wide tree (use branching 2
      for the paper's counts).

  10. LIMITS
   ----------
      At most 2^31-1 triangles and vertices (ARPR_ERR_TOO_LARGE also when
      the wide tree would need more than 2^32 slots or leaf-block units).
      Vertices move with arpr_scene_refit (same vertex count and indices;
      the tree's topology stays, its boxes are refitted: 4-6x faster than
      a rebuild, and trace speed drops when the motion scrambles the tree,
      bench/REFIT.md); anything else (triangles added or removed, new
      indices) needs a new scene. Between refits the scene is read-only, so
      any number of threads may trace it at once, each with its own packets
      and stats; nothing may trace it while arpr_scene_refit runs. With
      share_positions the caller's array must not change either, except
      right before the refit that announces it; with share_indices the
      caller's indices must not change at all.
      Instance scenes move, swap or re-mask their instances with
      arpr_scene_update_instances (a rebuild of the small top level).
      Instances are one level deep (ARPR_ERR_NESTED). A transform must be
      finite and its 3x3 part's condition number (infinity norm) at most
      2^20; the world box of each instance must be finite. The ray in
      object space must lie in the range below (else its hits there are
      lost, never invented). An instance's answers are those of its scene
      for the ray transformed into object space and rounded to float: t
      differs from that of the same mesh transformed into world space by
      the transform's rounding (a few ulps times the condition number,
      tests/test_instances.c states the bound it checks).
      Coordinates: every vertex coordinate within +-2^40 (1.1e12), and the
      non-degenerate triangles' bounds at least 2^-40 (9.1e-13) across;
      arpr_scene_create returns ARPR_ERR_RANGE otherwise. Within that range
      and for ray origins within it too (direction lengths 1e-20..1e20 tested),
      hits are found at both ends (tested: closed spheres of radius 2^39
      and 2^-39, every ray hits). Beyond it the triangle test's products of
      three coordinates overflow or underflow and hits are lost, never
      invented.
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
  X(ARPR_ERR_THREAD, -10, "a thread could not be started")                    \
  X(ARPR_ERR_CORRUPT, -11, "the BVH breaks an invariant")                    \
  X(ARPR_ERR_RANGE, -12, "coordinates outside the supported range (section 10)") \
  X(ARPR_ERR_TRANSFORM, -13, "an instance transform is singular or not finite") \
  X(ARPR_ERR_NESTED, -14, "an instance refers to an instance scene")           \
  X(ARPR_ERR_KIND, -15, "the call does not apply to this kind of scene")

typedef enum arpr_status {
#define ARPR__STATUS_ENUM(name, value, text) name = value,
  ARPR__STATUS_LIST(ARPR__STATUS_ENUM)
#undef ARPR__STATUS_ENUM
  ARPR__STATUS_END = -16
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
  ARPR_TRIANGLE_MOLLER = 1      /* Moller-Trumbore: can leak, and is not faster (README) */
} arpr_triangle_test;

typedef enum arpr_box_test {
  ARPR_BOX_ROBUST = 0, /* far distance scaled by 1+2*gamma(3) (default) */
  ARPR_BOX_PLAIN = 1
} arpr_box_test;

/* Any-hit filter: called for a candidate hit of triangle `tri` (the
   caller's index in its scene; inst = the id of the instance it was
   reached through, ARPR_NO_HIT in a plain scene) at distance t with
   barycentrics u, v; return 0 to reject it (the ray goes on as if the
   triangle were not there), else 1. Answers are the same in every mode as
   long as the filter is a pure function of its arguments. */
typedef int (*arpr_filter_fn)(void *user, uint32_t inst, uint32_t tri, float t, float u, float v);

/* Zero-initialised options are the defaults. */
typedef struct arpr_scene_options {
  int bins;          /* SAH bins per axis, 4..64; 0 = ARPR_BVH_BINS */
  int leaf_max;      /* max triangles per leaf, 1..64; 0 = ARPR_LEAF_MAX */
  arpr_triangle_test triangle_test;
  arpr_box_test box_test;
  arpr_allocator allocator;
  int branching;     /* children per node of the wide tree: 0 = 8 (the
                        fastest on every back end, measured), 4, 8, or 2 =
                        the paper's binary tree only (every mode then
                        traverses it; PACKET always does, but in a
                        wide_only scene) */
  int cull_back;     /* 1: a triangle seen from its back (front = 0 in the
                        hit) is never hit, in every mode */
  int share_positions; /* 1: keep a pointer to the caller's positions
                        instead of a copy (they must stay alive and
                        unchanged, except through arpr_scene_refit) */
  int share_indices;   /* 1: keep a pointer to the caller's indices instead
                        of a copy, 12 bytes per triangle less (they must
                        stay alive and unchanged until the scene is
                        destroyed) */
  int wide_only;       /* 1: keep the wide tree only (branching 0, 4 or 8;
                        2 is ARPR_ERR_BAD_OPTION): the binary tree that
                        PACKET and AUTO's camera tiles traverse beside it
                        is dropped (32 bytes per binary node: 19.9 bytes
                        per triangle on Conference), and those packets run
                        ADAPTIVE's wide traversal instead. The same
                        answers; camera tiles slower (>>wide_only) */
  arpr_filter_fn filter; /* or NULL: any-hit filter (alpha testing); may be
                            called more than once per triangle and ray, in
                            any order, from any thread tracing the scene
                            (section 7) */
  void *filter_user;     /* its first argument */
} arpr_scene_options;

/* Builds a scene from positions[3*vertex_count] (x,y,z) and
   indices[3*triangle_count]. The arrays are copied: the caller keeps them
   (with options->share_positions the positions are not copied: the scene
   reads the caller's array until it is destroyed or refitted to another;
   with options->share_indices the indices are not, and the scene reads
   the caller's array until it is destroyed).
   Returns ARPR_OK and *out_scene, or an error and *out_scene = NULL. */
ARPR_API arpr_status arpr_scene_create(arpr_scene **out_scene,
                                       const float *positions,
                                       uint32_t vertex_count,
                                       const uint32_t *indices,
                                       uint32_t triangle_count,
                                       const arpr_scene_options *options);
ARPR_API void arpr_scene_destroy(arpr_scene *scene); /* NULL is fine */

/* Moves the vertices of a plain scene: positions[3*vertex_count], the same
   count and indices as at creation; the boxes are refitted bottom-up (the
   tree's topology stays). Afterwards every mode gives the same answers, bit
   for bit, as a fresh build of these positions (triangles that became
   degenerate are never hit, degenerate ones that became real are). Nothing
   may trace the scene, or an instance scene over it, while this runs.
   positions may be the array the scene shares (share_positions: changed
   in place by the caller) or another one (shared: the scene keeps that
   one from now on; else it is copied). Returns ARPR_OK, ARPR_ERR_NULL,
   ARPR_ERR_NONFINITE (a NaN or Inf coordinate), ARPR_ERR_RANGE (section
   10's coordinate range) or ARPR_ERR_KIND (an instance scene: use
   arpr_scene_update_instances); it allocates nothing, and on an error
   leaves the tree as it was (with share_positions the shared array is the
   caller's: arpr_scene_get_triangle and the hit-origin calls read what it
   holds now). An instance scene over this one sees the
   new vertices only after arpr_scene_update_instances. */
ARPR_API arpr_status arpr_scene_refit(arpr_scene *scene, const float *positions);

/* Two-level scenes: instances of plain scenes, each with a row-major 3x4
   object-to-world affine transform, a mask and the caller's id. */
typedef struct arpr_instance {
  const arpr_scene *scene; /* a plain scene (not an instance scene) */
  float transform[12];     /* row-major 3x4: world = M * (x, y, z, 1) */
  uint32_t mask, id;       /* skipped by rays with (mask & ray mask) == 0 */
} arpr_instance;

/* Builds a top-level BVH over the instances (copied; their scenes must
   outlive the result and not change, except by arpr_scene_refit followed by
   arpr_scene_update_instances). The result is traced by every call, like a
   plain scene; hits report the instance's id in `inst` and the triangle
   index of its scene in `tri`; t is in world units (the ray is transformed
   into object space without normalising its direction, so t is the same
   parameter). Of options only the allocator, bins and leaf_max (instances
   per top-level leaf, default 1) are used; cull_back and filter belong to
   the instances' scenes (each scene's own apply to its triangles, the
   filter called with the instance's id, and a mirroring transform turns
   front and culling over so they follow the world's winding): set here
   they are ARPR_ERR_BAD_OPTION. Returns ARPR_OK, or and creates
   nothing: ARPR_ERR_NULL (out or instances NULL, or an instance's scene
   NULL), ARPR_ERR_EMPTY (count 0), ARPR_ERR_TOO_LARGE (count > 2^31-1),
   ARPR_ERR_NESTED (an instance's scene is an instance scene),
   ARPR_ERR_TRANSFORM (a transform not finite, singular, or with a
   condition number ||A||*||A^-1|| above 2^20 in the infinity norm of its
   3x3 part A), ARPR_ERR_RANGE (an instance's world box not finite),
   ARPR_ERR_BAD_OPTION, ARPR_ERR_OUT_OF_MEMORY. An instance whose scene has
   no non-degenerate triangle is kept and never hit. Section 10 and
   >>instances in the implementation say how exact it is. */
ARPR_API arpr_status arpr_scene_create_instances(arpr_scene **out, const arpr_instance *instances,
                                                 uint32_t count, const arpr_scene_options *options);
/* New transforms, masks, ids or scenes (after their refit) for the same
   number of instances: the top level is rebuilt in place (it is small: a
   fresh SAH build over the instance boxes, measured in bench/INSTANCES.md),
   so the scene then answers every ray bit for bit as
   arpr_scene_create_instances of these instances would. Returns ARPR_OK,
   ARPR_ERR_NULL, ARPR_ERR_KIND (a plain scene), ARPR_ERR_BAD_OPTION (count
   differs from the scene's), the statuses of arpr_scene_create_instances
   for the instances, or ARPR_ERR_OUT_OF_MEMORY; on an error the scene is
   unchanged. Nothing may trace the scene while this runs. */
ARPR_API arpr_status arpr_scene_update_instances(arpr_scene *scene, const arpr_instance *instances,
                                                 uint32_t count);

typedef struct arpr_scene_info {
  uint32_t triangle_count;
  uint32_t degenerate_count; /* zero-area triangles (in the tree, never hit) */
  uint32_t node_count;       /* of the binary tree as built (a wide_only
                                scene keeps its root only) */
  uint32_t leaf_count;
  uint32_t max_depth;
  uint32_t max_leaf_size;
  double build_seconds;
  double sah_cost; /* of the binary tree: C_trav=1 per node, C_tri=1 per
                      triangle, by area (a wide scene's tree is built with
                      leaves priced per block: >>bvh_build; a wide_only
                      scene's is the build's, which a refit keeps) */
  size_t bytes;    /* memory of the scene */
  double bytes_per_triangle;
  float bounds_min[3], bounds_max[3];
  int bins, leaf_max;
  int branching;               /* 2, 4 or 8: the tree SINGLE traverses */
  uint32_t wide_node_count;    /* nodes of the wide tree (0 when 2) */
  size_t wide_bytes;           /* its share of `bytes` */
} arpr_scene_info;

/* Of an instance scene: triangle_count and degenerate_count summed over
   the instances (each instanced scene counted once per instance, at most
   2^32-1), node/leaf counts, depth, SAH cost (C_tri = 1 per instance) and
   bounds of the top-level tree, max_leaf_size in instances, bytes the
   instance scene's own block (not the instanced scenes), branching 2 and
   no wide tree; arpr_scene_validate checks the top level (boxes, growths,
   each instance once) and then each instanced scene. */
ARPR_API arpr_status arpr_scene_get_info(const arpr_scene *scene,
                                         arpr_scene_info *info);

/* The three vertices of triangle `id` (as given), for normals and shading.
   ARPR_ERR_NULL, ARPR_ERR_INDEX_RANGE, or ARPR_ERR_KIND for an instance
   scene (ask the instance's scene). */
ARPR_API arpr_status arpr_scene_get_triangle(const arpr_scene *scene,
                                             uint32_t id, float v0[3],
                                             float v1[3], float v2[3]);

/* Checks the BVH's invariants (every triangle in exactly one leaf, child
   bounds inside the parent's, leaf sizes, depth), of the binary tree and of
   the wide one (also: its traversal stack bound, and that each binary
   node's place in it holds exactly its triangles); ARPR_OK when they hold. */
ARPR_API arpr_status arpr_scene_validate(const arpr_scene *scene);

/* ---- ray packets and traversal ----------------------------------------- */

typedef enum arpr_mode {
  ARPR_MODE_ADAPTIVE = 0, /* the default */
  ARPR_MODE_SINGLE = 1,
  ARPR_MODE_SIMD = 2,
  ARPR_MODE_PACKET = 3,
  ARPR_MODE_EXACT = 4,
  ARPR_MODE_AUTO = 5, /* per packet, from its size and coherence (section 5) */
  ARPR_MODE_COUNT = 6
} arpr_mode;

/* Name of a mode ("adaptive", "single", "simd", "packet", "exact", "auto"). */
ARPR_API const char *arpr_mode_name(arpr_mode mode);
/* Parses a mode name; returns ARPR_ERR_BAD_MODE when unknown. */
ARPR_API arpr_status arpr_mode_parse(const char *name, arpr_mode *mode);

typedef struct arpr_packet {
  int count; /* rays in use, 1..ARPR_PACKET_MAX */
  float ox[ARPR_PACKET_MAX], oy[ARPR_PACKET_MAX], oz[ARPR_PACKET_MAX];
  float dx[ARPR_PACKET_MAX], dy[ARPR_PACKET_MAX], dz[ARPR_PACKET_MAX];
  float tmin[ARPR_PACKET_MAX];
  float tmax[ARPR_PACKET_MAX]; /* in: ray end; out: hit distance */
  uint32_t mask[ARPR_PACKET_MAX]; /* in: instance mask (0 = all ones) */
  uint32_t tri[ARPR_PACKET_MAX]; /* out: triangle id or ARPR_NO_HIT */
  uint32_t inst[ARPR_PACKET_MAX]; /* out: instance id, ARPR_NO_HIT in a
                                      plain scene or on a miss */
  uint8_t front[ARPR_PACKET_MAX];  /* out: 1 when the front face was hit */
  float u[ARPR_PACKET_MAX], v[ARPR_PACKET_MAX]; /* out: barycentrics */
  uint8_t occluded[ARPR_PACKET_MAX];            /* out of arpr_occluded */
} arpr_packet;

/* Sets ray i of a packet. ARPR_ERR_NULL for a NULL pointer,
   ARPR_ERR_PACKET_SIZE when i is not in 0..ARPR_PACKET_MAX-1 (nothing is
   written then); its mask becomes all ones; the ray's values are checked
   when it is traced. */
ARPR_API arpr_status arpr_packet_set_ray(arpr_packet *packet, int i,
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
  int switch_to_simd; /* 0: never; n: a range of at most max(n, lanes) rays
                          continues on its own (1: the paper's "one SIMD
                          group"; default 32, or ARPR_PACKET_MAX when
                          that is smaller) ... */
  int hybrid;         /* ... as SIMD traversal of each group, on the wide
                          tree when the scene has one, else on the binary
                          tree. hybrid 1 (default; wide trees): ADAPTIVE
                          traces a packet whose rays do not share their
                          origin ray by ray with the one-ray kernel (16
                          lanes: as SIMD groups), as AUTO does; 0: every
                          packet the paper's way (measured: >>api_trace) */
  int stream_sort;    /* streams: 1 sorts the rays into packets (direction
                          octant, origin cell, direction); 0 caller order
                          (the default: faster with AUTO, measured) */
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
  uint64_t depth_lanes[ARPR_STATS_DEPTHS];  /* lanes of 16-wide groups tested */
  uint64_t depth_ia_skipped[ARPR_STATS_DEPTHS]; /* ray tests saved by IA */
  uint64_t depth_scalar_tests[ARPR_STATS_DEPTHS]; /* rays that reached it */
  /* box and leaf tests at simulated SIMD widths 4,8,16,32,64 (PACKET,
     ADAPTIVE, EXACT): each box test of a ray range counts the groups of that
     width that hold a ray hitting the box, each leaf the groups holding a
     ray tested against it, times its triangles; the scalar counts are those
     rays. scalar / sim[w] is the SIMD speed-up over scalar at width w. */
  uint64_t sim_box_tests[ARPR_STATS_WIDTHS], sim_leaf_tests[ARPR_STATS_WIDTHS];
  uint64_t sim_box_scalar, sim_leaf_scalar;
} arpr_stats;

ARPR_API void arpr_stats_reset(arpr_stats *stats);
/* total += part, counter by counter */
ARPR_API void arpr_stats_add(arpr_stats *total, const arpr_stats *part);
/* 1 when the library was compiled with ARPR_STATS, else 0 */
ARPR_API int arpr_stats_enabled(void);
/* Lanes of the SIMD back end it was compiled for: 16, 8, 4 or 1 */
ARPR_API int arpr_simd_width(void);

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

/* A tracer: the working memory of packet traces, allocated once. The
   calls above keep a packet's working copy (and ADAPTIVE's state, and an
   instance scene's per-ray state) on the caller's stack: 40-50 KB
   (README, "Limits"). Traced through a tracer, the packet's working set
   lives in the tracer (about 60 KB, from `allocator`; NULL: ARPR_MALLOC or
   malloc), and the stack holds only the traversal stacks (under 16 KB,
   tests/test_stream.c). The answers and counters are those of
   arpr_intersect_ex / arpr_occluded_ex, bit for bit. One tracer serves any
   scene, one call at a time: give each thread its own. create returns
   ARPR_ERR_NULL (out NULL), ARPR_ERR_BAD_OPTION (an allocator with only
   one of alloc and free, as arpr_scene_create) or ARPR_ERR_OUT_OF_MEMORY
   (*out = NULL then);
   the traces return what arpr_intersect_ex returns, and ARPR_ERR_NULL for
   a NULL tracer. */
typedef struct arpr_tracer arpr_tracer;
ARPR_API arpr_status arpr_tracer_create(arpr_tracer **out, const arpr_allocator *allocator);
ARPR_API void arpr_tracer_destroy(arpr_tracer *tracer); /* NULL is fine */
ARPR_API arpr_status arpr_tracer_intersect(arpr_tracer *tracer, const arpr_scene *scene, arpr_packet *packet,
                                           arpr_mode mode, const arpr_trace_options *options, arpr_stats *stats);
ARPR_API arpr_status arpr_tracer_occluded(arpr_tracer *tracer, const arpr_scene *scene, arpr_packet *packet,
                                          arpr_mode mode, const arpr_trace_options *options, arpr_stats *stats);

/* ---- one ray ---------------------------------------------------------- */

/* One ray: origin, tmin, direction (need not be normalised), tmax, and
   the instance mask (an instance is skipped when ray mask & instance mask
   is 0; a mask of 0 means all ones, so a zero-initialised ray sees all). */
typedef struct arpr_ray { float org[3], tmin, dir[3], tmax; uint32_t mask; } arpr_ray;
/* Its closest hit: distance t, barycentrics u, v (as in arpr_packet), the
   triangle index, ARPR_NO_HIT on a miss (then t = tmax, u = v = 0), the
   instance id (ARPR_NO_HIT in a plain scene or on a miss) and front: 1 when
   the ray hit the triangle's front, the side its normal (v1-v0)x(v2-v0)
   points to, 0 for its back or a miss. */
typedef struct arpr_hit { float t, u, v; uint32_t tri, inst; int front; } arpr_hit;

/* The closest hit of one ray, without a packet: the same bits as
   arpr_intersect of a packet holding the ray, in every mode. Traverses the
   wide tree (the binary one with branching 2), one node's children per SIMD
   step; uses under 2 KB of stack when optimised (ARPR_STACK_MAX 64; section 3) and allocates nothing.
   Returns 1 on a hit, else 0. A bad ray (NaN or Inf, zero direction, tmin >
   tmax) or a NULL scene or ray is a miss; with hit == NULL nothing is done. */
ARPR_API int arpr_intersect1(const arpr_scene *scene, const arpr_ray *ray, arpr_hit *hit);
/* 1 when any triangle lies within [tmin, tmax] of the ray (as
   arpr_occluded), else 0 (also for a bad ray or NULL pointers). */
ARPR_API int arpr_occluded1(const arpr_scene *scene, const arpr_ray *ray);

/* ---- ray streams -------------------------------------------------------- */

/* Any number of rays: the library forms the packets (ARPR_PACKET_MAX rays
   each; with options->stream_sort, after sorting the rays by direction
   octant, origin cell and direction, in windows of 2^18 rays) and traces
   each in `mode` (ARPR_MODE_AUTO: chosen per packet). hits[i] is ray i's
   answer, as arpr_intersect1 gives it, bit for bit, whatever the mode and
   the sorting; occluded[i] = 1 or 0 as arpr_occluded1. options NULL: the
   defaults. Returns ARPR_OK, ARPR_ERR_NULL (scene NULL, or rays or the
   output NULL with count > 0), ARPR_ERR_BAD_MODE, ARPR_ERR_BAD_OPTION or
   ARPR_ERR_OUT_OF_MEMORY (nothing written then); count 0 does nothing. A
   bad ray (NaN or Inf, zero direction, tmin > tmax) is a miss.
   Memory: each call allocates through the scene's allocator one block of
   about 60 KB (one packet, its working copy, ADAPTIVE's state and an
   instance scene's per-ray state) plus, when sorting, 16
   bytes per ray of a window (at most 4 MB), and frees it before it
   returns; the stack holds only the traversal stacks (measured, gcc -O2:
   under 4 KB with SSE, 11 KB with AVX-512; tests/test_stream.c). */
ARPR_API arpr_status arpr_intersect_stream(const arpr_scene *scene, const arpr_ray *rays, arpr_hit *hits,
                                           size_t count, arpr_mode mode, const arpr_trace_options *options,
                                           arpr_stats *stats);
ARPR_API arpr_status arpr_occluded_stream(const arpr_scene *scene, const arpr_ray *rays, uint8_t *occluded,
                                          size_t count, arpr_mode mode, const arpr_trace_options *options,
                                          arpr_stats *stats);

/* Brute-force reference: every ray against every triangle with the same
   triangle test as the traversal modes, no BVH. O(rays * triangles); for
   tests and for checking a build. Results equal every mode's bit for bit. */
ARPR_API arpr_status arpr_intersect_reference(const arpr_scene *scene,
                                              arpr_packet *packet);
ARPR_API arpr_status arpr_occluded_reference(const arpr_scene *scene,
                                             arpr_packet *packet);

/* Geometric unit normal of triangle id (v1-v0 x v2-v0), zero if degenerate;
   the statuses of arpr_scene_get_triangle. */
ARPR_API arpr_status arpr_scene_get_normal(const arpr_scene *scene,
                                           uint32_t id, float n[3]);

/* Origin for a ray that leaves triangle `tri` at its hit (u, v) in
   direction dir: the hit point computed from the triangle's vertices, moved
   off the triangle's plane to the side dir points to by a bound on the
   point's rounding error. Such a ray never hits that triangle again (nor a
   coplanar neighbour), at any scale and distance from the origin, because
   the triangle test rejects hits within its own error bound of the origin.
   The best origin for secondary rays. Returns ARPR_OK, ARPR_ERR_NULL,
   ARPR_ERR_INDEX_RANGE, ARPR_ERR_NONFINITE (NaN or Inf in u, v or dir, or
   a point beyond float: barycentrics far outside the triangle) or
   ARPR_ERR_KIND (an instance scene: use arpr_instance_hit_origin) (out
   untouched then). */
ARPR_API arpr_status arpr_hit_origin(const arpr_scene *scene, uint32_t tri,
                                     float u, float v, const float dir[3],
                                     float out[3]);

/* The same for a hit on an instance of a two-level scene (find the
   arpr_instance by the hit's inst id; tri, u, v as reported): the world
   point of the hit, moved off the triangle's plane (in world space, along
   its world normal, to the side dir points to) by the smallest power-of-two
   multiple of the point's ulps for which the origin, transformed back into
   the instance's object space exactly as the traversal transforms rays,
   lies strictly on that side of the triangle's exact plane. Such a ray
   never hits the surface it leaves, whatever the transform's scale,
   rotation, mirroring or distance from the origin. Returns ARPR_OK,
   ARPR_ERR_NULL, ARPR_ERR_KIND (its scene is an instance scene: nested),
   ARPR_ERR_TRANSFORM, ARPR_ERR_INDEX_RANGE or ARPR_ERR_NONFINITE (out
   untouched then). */
ARPR_API arpr_status arpr_instance_hit_origin(const arpr_instance *instance, uint32_t tri, float u, float v,
                                              const float dir[3], float out[3]);

/* Moves point p off a surface with normal n (need not be unit, pointing to
   the side the new ray leaves from) by 16 ulps of p's largest coordinate
   (Waechter, Binder 2019, with a step relative to the point instead of
   their fixed one near the origin, so pictures do not depend on units).
   Enough when p's own error is a few ulps of its coordinates: a point
   computed from the barycentrics of a triangle that is small compared with
   its distance from the origin, or of an axis-aligned one. For a hit on a
   large tilted triangle near the origin use arpr_hit_origin. out may alias
   p. */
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
  arpr_tracer *tracer;     /* this thread's tracer, for the shader's own
                              packets (arpr_tracer_intersect) */
} arpr_shade_batch;

typedef void (*arpr_shade_fn)(void *user, const arpr_shade_batch *batch);

typedef struct arpr_render_desc {
  const arpr_scene *scene;
  int width, height;     /* pixels */
  int samples;           /* per pixel, >= 1 */
  int tile_size;         /* tile edge in pixels; 0 = ARPR_TILE_SIZE (16) */
  arpr_mode mode;
  const arpr_trace_options *options; /* NULL: defaults */
  int threads;           /* 0 or 1: calling thread only */
  uint32_t seed;
  arpr_camera_fn camera;
  arpr_shade_fn shade;
  void *user;            /* passed to camera and shade */
  float *image;          /* out: width*height*3 floats, row-major RGB */
  arpr_stats *stats;     /* may be NULL: the render's counters, summed over
                            all threads, are added to it (as every trace
                            call adds; arpr_stats_reset it first) */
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

/* ======================================================================== */
/*                              IMPLEMENTATION                              */
/* ======================================================================== */
#ifdef ARPR_IMPLEMENTATION
#ifndef ARPR__IMPLEMENTED
#define ARPR__IMPLEMENTED

/* >>config: defaults, back end detection, portability macros ------------- */

#include <math.h>
#include <string.h>
#include <float.h>
#include <time.h>

#ifndef ARPR_ASSERT
#include <assert.h>
#define ARPR_ASSERT(x) assert(x)
#endif

#if defined(ARPR_MALLOC) && !defined(ARPR_FREE)
#error "arpr.h: define both ARPR_MALLOC and ARPR_FREE, or neither"
#endif
#if defined(ARPR_FREE) && !defined(ARPR_MALLOC)
#error "arpr.h: define both ARPR_MALLOC and ARPR_FREE, or neither"
#endif
#ifndef ARPR_MALLOC
#include <stdlib.h>
#define ARPR__SYS_ALLOC 1 /* no allocator macros: arpr__sys_alloc below */
#define ARPR_MALLOC(size, user) ((void)(user), arpr__sys_alloc(size))
#define ARPR_FREE(ptr, user) ((void)(user), arpr__sys_free(ptr))
#endif

/* Large blocks on huge pages (Linux, default allocator only): every fresh
   4 KB page costs the build a page fault, and this project's machines (VMs)
   take about 9 us per fault: without huge pages two thirds of Conference's
   build went to faults (bench/RESULTS.md). Off under AddressSanitizer (it
   does not check mapped memory) and with ARPR_NO_HUGEPAGES. The constants
   are Linux's own on x86 and arm64, given here for strict C99, where
   <sys/mman.h> hides them. */
#if defined(ARPR__SYS_ALLOC) && defined(__linux__) && !defined(ARPR_NO_HUGEPAGES) && \
    (defined(__x86_64__) || defined(__i386__) || defined(__aarch64__))
#if defined(__SANITIZE_ADDRESS__)
#define ARPR__NO_HUGE 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ARPR__NO_HUGE 1
#endif
#endif
#ifndef ARPR__NO_HUGE
#include <sys/mman.h>
#define ARPR__HUGEPAGES 1
#ifdef MAP_ANONYMOUS
#define ARPR__MAP_ANON MAP_ANONYMOUS
#else
#define ARPR__MAP_ANON 0x20
#endif
#ifdef MADV_HUGEPAGE
#define ARPR__MADV_HUGE MADV_HUGEPAGE
#else
#define ARPR__MADV_HUGE 14
extern int madvise(void *addr, size_t length, int advice);
#endif
#endif
#endif

#if !defined(ARPR_NO_THREADS) && !defined(_WIN32)
#include <pthread.h>
#define ARPR__THREADS 1
#else
#define ARPR__THREADS 0
#endif

/* Back end: the widest the compiler targets (AVX-512F: 16 lanes, AVX2: 8,
   SSE2: 4), unless ARPR_SIMD_WIDTH (16, 8, 4 or 1) or ARPR_NO_SIMD says
   otherwise. Answers are the same bits on every back end. */
#if defined(ARPR_NO_SIMD)
#define ARPR__WANT 1
#elif defined(ARPR_SIMD_WIDTH)
#define ARPR__WANT ARPR_SIMD_WIDTH
#else
#define ARPR__WANT 16
#endif
#if ARPR__WANT >= 16 && defined(__AVX512F__)
#define ARPR__BACKEND 16
#elif ARPR__WANT >= 8 && defined(__AVX2__)
#define ARPR__BACKEND 8
#elif ARPR__WANT >= 4 && (defined(__SSE2__) || defined(_M_X64) || (defined(_M_IX86_FP) && _M_IX86_FP >= 2))
#define ARPR__BACKEND 4
#else
#define ARPR__BACKEND 1
#endif
#define ARPR__W ARPR__BACKEND
#define ARPR__SSE (ARPR__BACKEND == 4)
#if ARPR__BACKEND == 4
#include <emmintrin.h>
#elif ARPR__BACKEND > 4
#include <immintrin.h>
#endif

/* Forced inlining only when optimising: at -O0 every forced copy of a
   vector helper keeps its own temporaries, and the traversal's frames grew
   past 100 KB (section 3 has the measured stack figures). */
#if (defined(__GNUC__) || defined(__clang__)) && defined(__OPTIMIZE__)
#define ARPR__INLINE static __inline__ __attribute__((always_inline))
#define ARPR__UNLIKELY(x) __builtin_expect(!!(x), 0)
#elif defined(__GNUC__) || defined(__clang__)
#define ARPR__INLINE static __inline__ __attribute__((unused))
#define ARPR__UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define ARPR__INLINE static inline
#define ARPR__UNLIKELY(x) (x)
#endif

#if defined(__GNUC__) || defined(__clang__)
#define ARPR__NOINLINE static __attribute__((noinline))
#else
#define ARPR__NOINLINE static
#endif

#ifdef ARPR_STATIC
#if defined(__GNUC__) || defined(__clang__)
#define ARPR__DEF static __attribute__((unused))
#else
#define ARPR__DEF static
#endif
#else
#define ARPR__DEF
#endif

#if ARPR_PACKET_MAX < 1 || ARPR_PACKET_MAX % 16 != 0
#error "arpr.h: ARPR_PACKET_MAX must be a positive multiple of 16"
#endif
#if ARPR_STACK_MAX < 16 || ARPR_STACK_MAX > 256
#error "arpr.h: ARPR_STACK_MAX must be in 16..256"
#endif

/* compile-time layout checks */
typedef char arpr__check_u32[(sizeof(uint32_t) == 4) ? 1 : -1];
typedef char arpr__check_float[(sizeof(float) == 4) ? 1 : -1];

/* Answers must not depend on compiler flags: a fused multiply-add rounds
   differently from a multiply and an add, so products in the triangle test
   go through a barrier when the target has FMA. Without FMA nothing can be
   fused and the barrier is empty. */
#if defined(__clang__) && !defined(__cplusplus)
#pragma STDC FP_CONTRACT OFF
#endif
#if (defined(__GNUC__) || defined(__clang__)) &&                               \
    (defined(__FMA__) || defined(__FMA4__) || defined(__AVX512F__)) &&         \
    (defined(__x86_64__) || defined(__i386__))
#define ARPR__NOFUSE(x) __asm__("" : "+x"(x))
#define ARPR__NOFUSE_V(x) __asm__("" : "+v"(x))
#elif (defined(__GNUC__) || defined(__clang__)) && defined(__aarch64__)
#define ARPR__NOFUSE(x) __asm__("" : "+w"(x))
#define ARPR__NOFUSE_V(x) __asm__("" : "+w"(x))
#else
#define ARPR__NOFUSE(x) ((void)0)
#define ARPR__NOFUSE_V(x) ((void)0)
#endif

#ifdef ARPR_STATS
#define ARPR__STAT(st, field, n)                                               \
  do {                                                                         \
    if (st) (st)->field += (uint64_t)(n);                                      \
  } while (0)
#define ARPR__STATS_ON 1
#else
#define ARPR__STAT(st, field, n) ((void)(st), (void)sizeof(n))
#define ARPR__STATS_ON 0
#endif

/* >>vecmath: scalar float helpers ------------------------------------------ */
/* min/max with the SSE rule: when either operand is NaN, the second wins, so
   a NaN slab distance (0 * inf) put first never constrains the interval. */
ARPR__INLINE float arpr__minf(float a, float b) { return a < b ? a : b; }
ARPR__INLINE float arpr__maxf(float a, float b) { return a > b ? a : b; }
ARPR__INLINE float arpr__mulx(float a, float b) {
  float r = a * b;
  ARPR__NOFUSE(r);
  return r;
}
ARPR__INLINE int arpr__finitef(float x) { return x - x == 0.0f; }
ARPR__INLINE float arpr__absf(float x) { return fabsf(x); } /* the sign bit cleared (-0 -> +0) */

/* Rounding outward without changing the rounding mode: every interval bound
   is computed in round-to-nearest and then widened by a relative 2^-20 (far
   more than the few half-ulps of error of each bound) plus the smallest
   normal, so the true bound is always enclosed. */
#define ARPR__WIDEN_REL 9.5367431640625e-07f /* 2^-20 */
ARPR__INLINE float arpr__down(float x) {
  return x - arpr__absf(x) * ARPR__WIDEN_REL - FLT_MIN;
}
ARPR__INLINE float arpr__up(float x) {
  return x + arpr__absf(x) * ARPR__WIDEN_REL + FLT_MIN;
}

/* The supported range (section 10): |coordinate| <= 2^40 and a scene at
   least 2^-40 across, so that the triangle test's products of three
   coordinates neither overflow nor underflow. */
#define ARPR__COORD_MAX 1099511627776.0f   /* 2^40 */
#define ARPR__EXTENT_MIN 9.094947017729282e-13f /* 2^-40 */

/* 1 + 2*gamma(3), gamma(n) = n*eps/(1-n*eps), eps = 2^-24 (Ize 2013) */
#define ARPR__ROBUST_SCALE 1.0000003576278687f

/* >>simd: lane wrappers; kernels are written once against these --------- */
/* Four SSE lanes (q) on every x86 SIMD back end: the SSE back end's own
   lanes, and beside the W ones on AVX2 and AVX-512 the one-ray leaf-block
   test's (ARPR__WT_KERNELS). On the scalar back end q is its one lane. */
#if ARPR__BACKEND >= 4
typedef __m128 arpr__qf;
ARPR__INLINE arpr__qf arpr__q1(float x) { return _mm_set1_ps(x); }
ARPR__INLINE arpr__qf arpr__qld(const float *p) { return _mm_loadu_ps(p); }
ARPR__INLINE void arpr__qst(float *p, arpr__qf v) { _mm_storeu_ps(p, v); }
ARPR__INLINE arpr__qf arpr__qadd(arpr__qf a, arpr__qf b) { return _mm_add_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qsub(arpr__qf a, arpr__qf b) { return _mm_sub_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qmulx(arpr__qf a, arpr__qf b) {
  arpr__qf r = _mm_mul_ps(a, b);
  ARPR__NOFUSE_V(r);
  return r;
}
ARPR__INLINE arpr__qf arpr__qdiv(arpr__qf a, arpr__qf b) { return _mm_div_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qmin(arpr__qf a, arpr__qf b) { return _mm_min_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qmax(arpr__qf a, arpr__qf b) { return _mm_max_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qle(arpr__qf a, arpr__qf b) { return _mm_cmple_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qlt(arpr__qf a, arpr__qf b) { return _mm_cmplt_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qeq(arpr__qf a, arpr__qf b) { return _mm_cmpeq_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qand(arpr__qf a, arpr__qf b) { return _mm_and_ps(a, b); }
ARPR__INLINE arpr__qf arpr__qor(arpr__qf a, arpr__qf b) { return _mm_or_ps(a, b); }
ARPR__INLINE int arpr__qbits(arpr__qf m) { return _mm_movemask_ps(m); }
ARPR__INLINE arpr__qf arpr__qabs(arpr__qf a) { return _mm_andnot_ps(_mm_set1_ps(-0.0f), a); }
/* 4 floats at p (a leaf block's plane: the lanes past its end are masked) */
ARPR__INLINE arpr__qf arpr__qldn(const float *p, int n) { (void)n; return _mm_loadu_ps(p); }
#endif

#if ARPR__BACKEND == 16
typedef __m512 arpr__vf;
typedef __mmask16 arpr__vm;
ARPR__INLINE arpr__vf arpr__v1(float x) { return _mm512_set1_ps(x); }
ARPR__INLINE arpr__vf arpr__vld(const float *p) { return _mm512_loadu_ps(p); }
ARPR__INLINE void arpr__vst(float *p, arpr__vf v) { _mm512_storeu_ps(p, v); }
ARPR__INLINE arpr__vf arpr__vadd(arpr__vf a, arpr__vf b) { return _mm512_add_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vsub(arpr__vf a, arpr__vf b) { return _mm512_sub_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vmul(arpr__vf a, arpr__vf b) { return _mm512_mul_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vmulx(arpr__vf a, arpr__vf b) {
  arpr__vf r = _mm512_mul_ps(a, b);
  ARPR__NOFUSE_V(r);
  return r;
}
ARPR__INLINE arpr__vf arpr__vdiv(arpr__vf a, arpr__vf b) { return _mm512_div_ps(a, b); }
/* maskz forms: gcc 12 warns that the plain ones read an undefined value */
ARPR__INLINE arpr__vf arpr__vmin(arpr__vf a, arpr__vf b) { return _mm512_maskz_min_ps((__mmask16)0xFFFF, a, b); }
ARPR__INLINE arpr__vf arpr__vmax(arpr__vf a, arpr__vf b) { return _mm512_maskz_max_ps((__mmask16)0xFFFF, a, b); }
ARPR__INLINE arpr__vm arpr__vle(arpr__vf a, arpr__vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_LE_OQ); }
ARPR__INLINE arpr__vm arpr__vlt(arpr__vf a, arpr__vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_LT_OQ); }
ARPR__INLINE arpr__vm arpr__veq(arpr__vf a, arpr__vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_EQ_OQ); }
ARPR__INLINE arpr__vm arpr__vunord(arpr__vf a, arpr__vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_UNORD_Q); }
ARPR__INLINE arpr__vm arpr__vand(arpr__vm a, arpr__vm b) { return (arpr__vm)(a & b); }
ARPR__INLINE arpr__vm arpr__vor(arpr__vm a, arpr__vm b) { return (arpr__vm)(a | b); }
ARPR__INLINE int arpr__vbits(arpr__vm m) { return (int)m; }
ARPR__INLINE arpr__vf arpr__vabs(arpr__vf a) { return _mm512_abs_ps(a); }
ARPR__INLINE arpr__vf arpr__vsel(arpr__vm m, arpr__vf a, arpr__vf b) { return _mm512_mask_blend_ps(m, b, a); }
ARPR__INLINE arpr__vm arpr__vkeq(const int32_t *p, int mask, int want) {
  __m512i v = _mm512_and_si512(_mm512_loadu_si512((const void *)p), _mm512_set1_epi32(mask));
  return _mm512_cmpeq_epi32_mask(v, _mm512_set1_epi32(want));
}
ARPR__INLINE arpr__vm arpr__vlanes(int bits) { return (arpr__vm)bits; }
/* the first n (1..16) floats at p, the other lanes 0 (nothing read there) */
ARPR__INLINE arpr__vf arpr__vldn(const float *p, int n) {
  return _mm512_maskz_loadu_ps((__mmask16)((1u << n) - 1), p);
}
/* the least of the lanes in bits (not NaN), +inf when bits is 0 (maskz
   shuffles: gcc 12's _mm512_mask_reduce_min_ps warns as the plain min) */
ARPR__INLINE float arpr__vminof(arpr__vf a, int bits) {
  __m512 x = _mm512_mask_blend_ps((__mmask16)bits, _mm512_set1_ps(INFINITY), a);
  x = arpr__vmin(x, _mm512_maskz_shuffle_f32x4((__mmask16)0xFFFF, x, x, _MM_SHUFFLE(1, 0, 3, 2)));
  x = arpr__vmin(x, _mm512_maskz_shuffle_f32x4((__mmask16)0xFFFF, x, x, _MM_SHUFFLE(2, 3, 0, 1)));
  x = arpr__vmin(x, _mm512_maskz_permute_ps((__mmask16)0xFFFF, x, _MM_SHUFFLE(1, 0, 3, 2)));
  x = arpr__vmin(x, _mm512_maskz_permute_ps((__mmask16)0xFFFF, x, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm512_cvtss_f32(x);
}
#elif ARPR__BACKEND == 8
typedef __m256 arpr__vf;
typedef __m256 arpr__vm;
ARPR__INLINE arpr__vf arpr__v1(float x) { return _mm256_set1_ps(x); }
ARPR__INLINE arpr__vf arpr__vld(const float *p) { return _mm256_loadu_ps(p); }
ARPR__INLINE void arpr__vst(float *p, arpr__vf v) { _mm256_storeu_ps(p, v); }
ARPR__INLINE arpr__vf arpr__vadd(arpr__vf a, arpr__vf b) { return _mm256_add_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vsub(arpr__vf a, arpr__vf b) { return _mm256_sub_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vmul(arpr__vf a, arpr__vf b) { return _mm256_mul_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vmulx(arpr__vf a, arpr__vf b) {
  arpr__vf r = _mm256_mul_ps(a, b);
  ARPR__NOFUSE_V(r);
  return r;
}
ARPR__INLINE arpr__vf arpr__vdiv(arpr__vf a, arpr__vf b) { return _mm256_div_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vmin(arpr__vf a, arpr__vf b) { return _mm256_min_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vmax(arpr__vf a, arpr__vf b) { return _mm256_max_ps(a, b); }
ARPR__INLINE arpr__vm arpr__vle(arpr__vf a, arpr__vf b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
ARPR__INLINE arpr__vm arpr__vlt(arpr__vf a, arpr__vf b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
ARPR__INLINE arpr__vm arpr__veq(arpr__vf a, arpr__vf b) { return _mm256_cmp_ps(a, b, _CMP_EQ_OQ); }
ARPR__INLINE arpr__vm arpr__vunord(arpr__vf a, arpr__vf b) { return _mm256_cmp_ps(a, b, _CMP_UNORD_Q); }
ARPR__INLINE arpr__vm arpr__vand(arpr__vm a, arpr__vm b) { return _mm256_and_ps(a, b); }
ARPR__INLINE arpr__vm arpr__vor(arpr__vm a, arpr__vm b) { return _mm256_or_ps(a, b); }
ARPR__INLINE int arpr__vbits(arpr__vm m) { return _mm256_movemask_ps(m); }
ARPR__INLINE arpr__vf arpr__vabs(arpr__vf a) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a); }
ARPR__INLINE arpr__vf arpr__vsel(arpr__vm m, arpr__vf a, arpr__vf b) { return _mm256_blendv_ps(b, a, m); }
ARPR__INLINE arpr__vm arpr__vkeq(const int32_t *p, int mask, int want) {
  __m256i v = _mm256_and_si256(_mm256_loadu_si256((const __m256i *)(const void *)p), _mm256_set1_epi32(mask));
  return _mm256_castsi256_ps(_mm256_cmpeq_epi32(v, _mm256_set1_epi32(want)));
}
ARPR__INLINE arpr__vm arpr__vlanes(int bits) {
  __m256i l = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  __m256i b = _mm256_and_si256(_mm256_set1_epi32(bits), l);
  return _mm256_castsi256_ps(_mm256_cmpeq_epi32(b, l));
}
ARPR__INLINE arpr__vf arpr__vldn(const float *p, int n) {
  __m256i m = _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  return _mm256_maskload_ps(p, m);
}
ARPR__INLINE float arpr__vminof(arpr__vf a, int bits) {
  __m256 x = _mm256_blendv_ps(_mm256_set1_ps(INFINITY), a, arpr__vlanes(bits));
  __m128 y = _mm_min_ps(_mm256_castps256_ps128(x), _mm256_extractf128_ps(x, 1));
  y = _mm_min_ps(y, _mm_shuffle_ps(y, y, _MM_SHUFFLE(2, 3, 0, 1)));
  y = _mm_min_ps(y, _mm_shuffle_ps(y, y, _MM_SHUFFLE(1, 0, 3, 2)));
  return _mm_cvtss_f32(y);
}
#elif ARPR__SSE
typedef arpr__qf arpr__vf; /* the four lanes above */
typedef arpr__qf arpr__vm;
#define arpr__v1 arpr__q1
#define arpr__vld arpr__qld
#define arpr__vst arpr__qst
#define arpr__vadd arpr__qadd
#define arpr__vsub arpr__qsub
#define arpr__vmulx arpr__qmulx
#define arpr__vdiv arpr__qdiv
#define arpr__vmin arpr__qmin
#define arpr__vmax arpr__qmax
#define arpr__vle arpr__qle
#define arpr__vlt arpr__qlt
#define arpr__veq arpr__qeq
#define arpr__vand arpr__qand
#define arpr__vor arpr__qor
#define arpr__vbits arpr__qbits
#define arpr__vabs arpr__qabs
ARPR__INLINE arpr__vf arpr__vmul(arpr__vf a, arpr__vf b) { return _mm_mul_ps(a, b); }
ARPR__INLINE arpr__vm arpr__vunord(arpr__vf a, arpr__vf b) { return _mm_cmpunord_ps(a, b); }
ARPR__INLINE arpr__vf arpr__vsel(arpr__vm m, arpr__vf a, arpr__vf b) {
  return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b));
}
/* lanes whose int32 value v satisfies (v & mask) == want */
ARPR__INLINE arpr__vm arpr__vkeq(const int32_t *p, int mask, int want) {
  __m128i v = _mm_loadu_si128((const __m128i *)(const void *)p);
  v = _mm_and_si128(v, _mm_set1_epi32(mask));
  return _mm_castsi128_ps(_mm_cmpeq_epi32(v, _mm_set1_epi32(want)));
}
ARPR__INLINE arpr__vm arpr__vlanes(int bits) {
  __m128i b = _mm_and_si128(_mm_set1_epi32(bits), _mm_setr_epi32(1, 2, 4, 8));
  return _mm_castsi128_ps(_mm_cmpeq_epi32(b, _mm_setr_epi32(1, 2, 4, 8)));
}
/* a load of a leaf block's plane may read past its end, into the next
   plane, block or the ARPR__W zero floats after the last block (inside
   the scene's allocation); those lanes are masked by the caller */
ARPR__INLINE arpr__vf arpr__vldn(const float *p, int n) { (void)n; return _mm_loadu_ps(p); }
/* the least of the lanes in bits (not NaN), +inf when bits is 0 */
ARPR__INLINE float arpr__vminof(arpr__vf a, int bits) {
  __m128 x = arpr__vsel(arpr__vlanes(bits), a, _mm_set1_ps(INFINITY));
  x = _mm_min_ps(x, _mm_shuffle_ps(x, x, _MM_SHUFFLE(2, 3, 0, 1)));
  x = _mm_min_ps(x, _mm_shuffle_ps(x, x, _MM_SHUFFLE(1, 0, 3, 2)));
  return _mm_cvtss_f32(x);
}
#else
typedef float arpr__vf;
typedef int arpr__vm;
ARPR__INLINE arpr__vf arpr__v1(float x) { return x; }
ARPR__INLINE arpr__vf arpr__vld(const float *p) { return *p; }
ARPR__INLINE void arpr__vst(float *p, arpr__vf v) { *p = v; }
ARPR__INLINE arpr__vf arpr__vadd(arpr__vf a, arpr__vf b) { return a + b; }
ARPR__INLINE arpr__vf arpr__vsub(arpr__vf a, arpr__vf b) { return a - b; }
ARPR__INLINE arpr__vf arpr__vmul(arpr__vf a, arpr__vf b) { return a * b; }
ARPR__INLINE arpr__vf arpr__vmulx(arpr__vf a, arpr__vf b) { return arpr__mulx(a, b); }
ARPR__INLINE arpr__vf arpr__vdiv(arpr__vf a, arpr__vf b) { return a / b; }
ARPR__INLINE arpr__vf arpr__vmin(arpr__vf a, arpr__vf b) { return arpr__minf(a, b); }
ARPR__INLINE arpr__vf arpr__vmax(arpr__vf a, arpr__vf b) { return arpr__maxf(a, b); }
ARPR__INLINE arpr__vm arpr__vle(arpr__vf a, arpr__vf b) { return a <= b; }
ARPR__INLINE arpr__vm arpr__vlt(arpr__vf a, arpr__vf b) { return a < b; }
ARPR__INLINE arpr__vm arpr__veq(arpr__vf a, arpr__vf b) { return a == b; }
ARPR__INLINE arpr__vm arpr__vunord(arpr__vf a, arpr__vf b) { return a != a || b != b; }
ARPR__INLINE arpr__vm arpr__vand(arpr__vm a, arpr__vm b) { return a & b; }
ARPR__INLINE arpr__vm arpr__vor(arpr__vm a, arpr__vm b) { return a | b; }
ARPR__INLINE int arpr__vbits(arpr__vm m) { return m; }
ARPR__INLINE arpr__vf arpr__vabs(arpr__vf a) { return arpr__absf(a); }
ARPR__INLINE arpr__vf arpr__vsel(arpr__vm m, arpr__vf a, arpr__vf b) { return m ? a : b; }
ARPR__INLINE arpr__vm arpr__vkeq(const int32_t *p, int mask, int want) {
  return (*p & mask) == want;
}
ARPR__INLINE arpr__vm arpr__vlanes(int bits) { return bits & 1; }
ARPR__INLINE arpr__vf arpr__vldn(const float *p, int n) { (void)n; return *p; }
ARPR__INLINE float arpr__vminof(arpr__vf a, int bits) { return (bits & 1) ? a : INFINITY; }
#endif
#define ARPR__WMASK ((1 << ARPR__W) - 1)

#if ARPR__BACKEND >= 4
#define ARPR__QL 4
#else /* the scalar back end: q is its one lane */
typedef arpr__vf arpr__qf;
#define ARPR__QL ARPR__W
#define arpr__q1 arpr__v1
#define arpr__qst arpr__vst
#define arpr__qsub arpr__vsub
#define arpr__qmulx arpr__vmulx
#define arpr__qldn arpr__vldn
#endif
#define ARPR__QMASK ((1 << ARPR__QL) - 1)

ARPR__INLINE int arpr__popcount(unsigned x) {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_popcount(x);
#else
  int n = 0;
  while (x) { x &= x - 1; n++; }
  return n;
#endif
}
ARPR__INLINE int arpr__ctz(unsigned x) {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctz(x);
#else
  int n = 0;
  while (!(x & 1u)) { x >>= 1; n++; }
  return n;
#endif
}

/* >>scene: layout of a built scene ----------------------------------------- */
/* A BVH node is 32 bytes. Inner nodes have count 0 and their two children at
   `first` and `first + 1`; axis is the split axis (front-to-back order).
   Leaves index `count` triangles from `first` in the leaf-ordered array. */
typedef struct arpr__node {
  float lo[3];
  uint32_t first;
  float hi[3];
  uint32_t meta; /* count << 2 | axis */
} arpr__node;
typedef char arpr__check_node[(sizeof(arpr__node) == 32) ? 1 : -1];

/* Triangles in leaf order, with the caller's index (40 bytes). */
typedef struct arpr__tri {
  float v0[3], v1[3], v2[3];
  uint32_t id;
} arpr__tri;

/* A wide node holds up to `branching` children in S slots (S = the
   branching, at least the lanes of the child test), as a structure of
   arrays: 6 planes of S floats (lo x, hi x, lo y, hi y, lo z, hi z), then S
   child references and S leaf sizes, S*32 bytes in all (128 or 256: whole
   cache lines). A slot is a leaf when its size is not 0 (its reference is
   then the first triangle), an inner node (its index) when the size is 0,
   and empty when the reference is ARPR__EMPTY (box +inf..-inf: never hit).
   Children come after their parent; node 0 is the root.
   A leaf of the wide tree is a block of its triangles' vertices as a
   structure of arrays (10 planes of `stride` = size floats: x, y, z of
   v0, of v1, of v2, then the triangle ids, no padding); its reference
   counts 10-float units (one triangle) from s->blocks. A vector load of a
   plane may read past its end (into the next plane, or the ARPR__W zero
   floats after the last block): those lanes are masked. */
#if ARPR__BACKEND >= 8
#define ARPR__NL 8 /* lanes of the child test */
#elif ARPR__BACKEND == 4
#define ARPR__NL 4
#else
#define ARPR__NL 1
#endif
/* The default branching: 8 slots on every back end (two 4-lane tests per
   node on SSE, eight 1-lane ones on the scalar back end). Measured on
   one-ray calls on captured Conference rays (diffuse 1 and 2, glossy 1,
   specular 5; 4 and 8 as the default in one process), since the collapse
   fills its nodes (>>bvh_wide): 8 slots trace 16-22% faster than 4 on SSE
   and 12-18% on the scalar back end, at 118.4 instead of 113.5 bytes per
   triangle. (With the largest-area collapse before it, 8-11% on SSE and
   no difference on the scalar back end, at 148.7 against 114.8.) */
#define ARPR__BRANCH_DEFAULT 8
#define ARPR__EMPTY 0xFFFFFFFFu
/* Entries of the wide traversal stack: the build keeps every path's sum of
   (children - 1) within this, so a one-ray trace never overflows. At least
   the binary tree's height (< ARPR_STACK_MAX), which the collapse needs;
   64 (12 bytes each) by default, so arpr_intersect1 stays under 2 KB. */
#define ARPR__WSTACK ARPR_STACK_MAX

struct arpr_scene {
  arpr_allocator alloc;
  void *block;             /* the one allocation holding all of this */
  arpr__node *nodes;
  float *wide;             /* wide nodes (NULL when branching is 2) */
  uint32_t wide_count, wide_slots; /* nodes, slots S per node */
  float *blocks;           /* the wide tree's leaf blocks */
  size_t block_units;      /* their size in 10-float units (triangles) */
  arpr__tri *tris;         /* every triangle in leaf order (a degenerate
                              one: NaN vertices, never hit; its box empty) */
  uint32_t tri_count;      /* entries of tris (all triangles) */
  const float *positions;  /* the vertices: own_positions, or the caller's */
  float *own_positions;    /* the copy (NULL with share_positions) */
  const uint32_t *indices; /* the caller's indices: a copy, or theirs (share_indices) */
  uint32_t vertex_count;
  float maxabs;            /* largest |coordinate| of a non-degenerate triangle */
  int triangle_test, box_test, cull_back;
  int wide_only;           /* nodes holds the binary root (and slot 1) only */
  arpr_filter_fn filter;   /* any-hit filter or NULL, and its argument */
  void *filter_user;
  arpr_scene_info info;
  /* a two-level scene (>>instances; NULL and 0 in a plain scene): nodes is
     the top-level tree over the instance boxes, its leaves index inst_ids */
  struct arpr__inst *inst;  /* the instances, in the caller's order */
  uint32_t inst_count;      /* entries of inst */
  uint32_t inst_live;       /* instances in the tree (scene not empty) */
  uint32_t *inst_ids;       /* positions in inst, in leaf order */
  double *inst_grow;        /* per top-level node: g1, g2 (>>instances) */
};

/* The accessors of a binary node: the traversal kernels read nodes only
   through these (box, child k, leaf range, split axis). */
ARPR__INLINE uint32_t arpr__node_count(const arpr__node *n) { return n->meta >> 2; } /* 0: inner */
ARPR__INLINE int arpr__node_axis(const arpr__node *n) { return (int)(n->meta & 3u); }
ARPR__INLINE const float *arpr__node_lo(const arpr__node *n) { return n->lo; }
ARPR__INLINE const float *arpr__node_hi(const arpr__node *n) { return n->hi; }
ARPR__INLINE uint32_t arpr__node_child(const arpr__node *n, int k) { return n->first + (uint32_t)k; }
ARPR__INLINE uint32_t arpr__node_first(const arpr__node *n) { return n->first; } /* leaf: first triangle */
/* An empty box (lo > hi: only degenerate triangles below) is never hit;
   the slab tests that take min and max of each axis's distances would see
   it as the whole ray, so they ask this first. */
ARPR__INLINE int arpr__node_empty(const arpr__node *n) { return !(n->lo[0] <= n->hi[0]); }

/* The accessors of a wide node of S slots: plane 0..5 of its child boxes
   (lo x, hi x, lo y, hi y, lo z, hi z: S floats each), child reference and
   leaf size (0: inner or empty) of slot j. */
ARPR__INLINE const float *arpr__wnode(const arpr_scene *s, uint32_t i) {
  return s->wide + (size_t)i * 8 * s->wide_slots;
}
ARPR__INLINE const float *arpr__wplane(const float *nd, int plane, int S) { return nd + plane * S; }
ARPR__INLINE uint32_t arpr__wchild(const float *nd, int j, int S) {
  uint32_t v;
  memcpy(&v, nd + 6 * S + j, sizeof v);
  return v;
}
ARPR__INLINE uint32_t arpr__wcount(const float *nd, int j, int S) {
  uint32_t v;
  memcpy(&v, nd + 7 * S + j, sizeof v);
  return v;
}
/* The accessors of a leaf block of `count` triangles (its planes are
   `count` floats apart): its first float, triangle j's id and record. */
#define ARPR__UNIT 10
ARPR__INLINE const float *arpr__block(const arpr_scene *s, uint32_t ref) { return s->blocks + (size_t)ref * ARPR__UNIT; }
ARPR__INLINE uint32_t arpr__block_id(const float *b, uint32_t count, uint32_t j) {
  uint32_t v;
  memcpy(&v, b + 9 * count + j, sizeof v);
  return v;
}
ARPR__INLINE void arpr__block_tri(const float *b, uint32_t count, uint32_t j, arpr__tri *T) {
  int k;
  for (k = 0; k < 3; k++) {
    T->v0[k] = b[k * count + j];
    T->v1[k] = b[(3 + k) * count + j];
    T->v2[k] = b[(6 + k) * count + j];
  }
  T->id = arpr__block_id(b, count, j);
}
/* Triangle k of the binary leaf (first, count). A scene without a wide
   tree keeps triangle records (s->tris) in leaf order, and a leaf names
   its first record; a scene with one keeps only the leaf blocks, which the
   binary leaves then name (first = the block's unit: every binary leaf is
   one leaf of the wide tree), and the record is gathered into *tmp. */
ARPR__INLINE const arpr__tri *arpr__leaf_tri(const arpr_scene *s, uint32_t first, uint32_t count, uint32_t k,
                                             arpr__tri *tmp) {
  if (s->tris) return &s->tris[first + k];
  arpr__block_tri(arpr__block(s, first), count, k, tmp);
  return tmp;
}

#ifdef ARPR__SYS_ALLOC
/* The default allocator: malloc, with a 64-byte header saying how the block
   was made; blocks of 4 MB and more are mapped on 2 MB pages when
   ARPR__HUGEPAGES (the header then holds the mapping's size). */
#define ARPR__HUGE 2097152u
#define ARPR__HEAD 64u
/* Blocks of at least `huge` bytes go on huge pages (4 MB for what a scene
   keeps, so that the rounding to 2 MB costs it at most half as much
   again; 1 MB for a build's temporaries, freed when it returns: 256 fresh
   4 KB pages cost 2.4 ms here, one 2 MB huge page about 0.12 ms). */
static void *arpr__sys_alloc_at(size_t size, size_t huge) {
  char *p;
  if (size > (size_t)-1 - 2 * ARPR__HUGE) return NULL;
#ifdef ARPR__HUGEPAGES
  if (size >= huge) {
    size_t len = (size + ARPR__HEAD + ARPR__HUGE - 1) / ARPR__HUGE * ARPR__HUGE;
    char *raw = (char *)mmap(NULL, len + ARPR__HUGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | ARPR__MAP_ANON, -1, 0);
    if (raw != (char *)MAP_FAILED) {
      size_t head = (ARPR__HUGE - (size_t)((uintptr_t)raw % ARPR__HUGE)) % ARPR__HUGE;
      p = raw + head; /* 2 MB aligned; the slack before and after is returned */
      if (head) munmap(raw, head);
      if (ARPR__HUGE - head) munmap(p + len, ARPR__HUGE - head);
      (void)madvise(p, len, ARPR__MADV_HUGE); /* a hint: THP may be off */
      *(size_t *)(void *)p = len;
      return p + ARPR__HEAD;
    }
  }
#else
  (void)huge;
#endif
  p = (char *)malloc(size + ARPR__HEAD);
  if (!p) return NULL;
  *(size_t *)(void *)p = 0;
  return p + ARPR__HEAD;
}
static void *arpr__sys_alloc(size_t size) { return arpr__sys_alloc_at(size, 2 * ARPR__HUGE); }
static void arpr__sys_free(void *ptr) {
  char *p = (char *)ptr - ARPR__HEAD;
  size_t len = *(size_t *)(void *)p;
#ifdef ARPR__HUGEPAGES
  if (len) { munmap(p, len); return; }
#endif
  (void)len;
  free(p);
}
#endif

static void *arpr__alloc(const arpr_allocator *a, size_t size) {
  if (size == 0) size = 1;
  if (a->alloc) return a->alloc(size, a->user);
  return ARPR_MALLOC(size, a->user);
}
static void arpr__free(const arpr_allocator *a, void *p) {
  if (!p) return;
  if (a->free) a->free(p, a->user);
  else ARPR_FREE(p, a->user);
}
/* A build's temporary (freed before it returns): huge pages from 1 MB on
   with the default allocator (arpr__sys_alloc_at), freed by arpr__free. */
static void *arpr__alloc_temp(const arpr_allocator *a, size_t size) {
#ifdef ARPR__HUGEPAGES
  if (!a->alloc && size >= ARPR__HUGE / 2) return arpr__sys_alloc_at(size, ARPR__HUGE / 2);
#endif
  return arpr__alloc(a, size);
}

static double arpr__now(void) {
#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L && defined(TIME_UTC)
  struct timespec ts;
  if (timespec_get(&ts, TIME_UTC) == TIME_UTC) return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#endif
  return (double)clock() / (double)CLOCKS_PER_SEC;
}

/* >>bvh_build: binned SAH builder ------------------------------------------ */
/* Binned SAH over all three axes (Wald 2007). A node becomes a leaf when it
   holds at most leaf_max triangles and splitting does not pay, or at depth
   ARPR_STACK_MAX - 1. When the centroids cannot be binned apart (all equal,
   or one bin takes all) the node is split at its middle index, so the
   build terminates on every input.
   Two cost models. The binary tree of a scene of branching 2 (the paper's
   tree, tested a triangle at a time): C_trav = C_tri = 1. A scene with a
   wide tree tests its leaves ARPR__QL triangles at a time (the leaf
   blocks), so there a leaf costs one test per block of ARPR__QL triangles
   (the split sweeps count each side in blocks, as Embree's builders count
   blocks of 4) and a split ARPR__WIDE_CTRAV of such a test more: a binary
   split in the wide tree's lower levels is mostly one more slot of a node
   tested anyway, not a node visit. (The scalar back end, one triangle at
   a time, keeps the paper's model.) Measured (8 slots, AVX-512 and SSE
   builds, one-ray calls on the captured rays of Conference and Sponza,
   diffuse 0 and 2, specular 5; old and new header in one process,
   medians of 9): 1.01-1.05 for C_trav 0.05 to 0.25 (0.3: Conference
   0.97-0.99; C_trav 1 with blocks: Conference 0.96-0.98, Sponza
   0.98-1.05), SIMD, AUTO and PACKET 1.00-1.04; Conference 145458 ->
   102828 leaves, 118.4 -> 100.7 bytes per triangle, the build about 20%
   faster (fewer nodes to bin). Its SAH cost in the paper's model
   (arpr_scene_info.sah_cost, a triangle at a time) rises: Conference
   40.80 -> 41.87, Sponza 69.26 -> 72.77, Sibenik 47.45 -> 50.53, as the
   leaves hold more triangles; the expected wide inner nodes per ray fall
   (tests/test_whitebox.c: atrium 17.15 -> 16.61). */
#define ARPR__WIDE_CTRAV 0.15
typedef struct arpr__box { float lo[4], hi[4]; } arpr__box; /* [3] unused (0) */

typedef struct arpr__bins arpr__bins;

typedef struct arpr__builder {
  arpr__box *refs;       /* per triangle its bounds, id in lo[3]'s bits
                            (arpr__ref_id), partitioned in place */
  arpr__node *nodes;
  uint32_t node_count;
  int bins, leaf_max;
  int block_shift;       /* leaf cost per block of 2^block_shift triangles (0: the paper's
                            model, per triangle; arpr__split_cost) */
  int in_float;          /* extents allow float areas (1e-15..1e15) */
  uint32_t max_depth, leaf_count, max_leaf;
  arpr__bins *bs;        /* the bins, one set for the whole build (33 KB) */
  float *leaf_area;      /* NULL, or per node: a leaf's triangles' twice area
                            summed (their references' hi[3], arpr__prepare) */
} arpr__builder;

ARPR__INLINE void arpr__box_empty(arpr__box *b) {
#if ARPR__BACKEND >= 4
  _mm_storeu_ps(b->lo, _mm_set1_ps(FLT_MAX));
  _mm_storeu_ps(b->hi, _mm_set1_ps(-FLT_MAX));
#else
  int k;
  for (k = 0; k < 4; k++) { b->lo[k] = FLT_MAX; b->hi[k] = -FLT_MAX; }
#endif
}
/* b grows to hold the box (lo, hi) */
ARPR__INLINE void arpr__box_grow4(arpr__box *b, const float *lo, const float *hi) {
#if ARPR__BACKEND >= 4
  _mm_storeu_ps(b->lo, _mm_min_ps(_mm_loadu_ps(b->lo), _mm_loadu_ps(lo)));
  _mm_storeu_ps(b->hi, _mm_max_ps(_mm_loadu_ps(b->hi), _mm_loadu_ps(hi)));
#else
  int k;
  for (k = 0; k < 4; k++) { b->lo[k] = arpr__minf(b->lo[k], lo[k]); b->hi[k] = arpr__maxf(b->hi[k], hi[k]); }
#endif
}
ARPR__INLINE void arpr__box_grow(arpr__box *b, const arpr__box *o) { arpr__box_grow4(b, o->lo, o->hi); }

/* The builder moves references (arpr__box records whose lo[3] holds the
   triangle's or instance's index), not indices into a table of bounds:
   every pass over a node reads them in memory order. The centroid is
   lo/2 + hi/2 (no overflow at any box), each half rounded on its own
   (never fused), in arpr__ref_cen and in the SSE binning alike, so the
   partition sends each triangle to the side its bin says. */
ARPR__INLINE uint32_t arpr__ref_id(const arpr__box *r) {
  uint32_t v;
  memcpy(&v, &r->lo[3], sizeof v);
  return v;
}
ARPR__INLINE void arpr__ref_set(arpr__box *r, const float *lo, const float *hi, uint32_t id) {
  int k;
  for (k = 0; k < 3; k++) { r->lo[k] = lo[k]; r->hi[k] = hi[k]; }
  memcpy(&r->lo[3], &id, sizeof id);
  r->hi[3] = 0;
}
ARPR__INLINE float arpr__half(float x) {
  float h = x * 0.5f;
  ARPR__NOFUSE(h);
  return h;
}
#if ARPR__BACKEND >= 4
/* lo with lane 3 (the index) cleared, and the centroid of (lo, hi) */
ARPR__INLINE __m128 arpr__ref_lo4(const arpr__box *r) {
  return _mm_and_ps(_mm_loadu_ps(r->lo), _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0)));
}
ARPR__INLINE __m128 arpr__cen4(__m128 lo, __m128 hi) {
  __m128 a = _mm_mul_ps(lo, _mm_set1_ps(0.5f)), b = _mm_mul_ps(hi, _mm_set1_ps(0.5f));
  ARPR__NOFUSE_V(a);
  ARPR__NOFUSE_V(b);
  return _mm_add_ps(a, b);
}
#endif
ARPR__INLINE void arpr__ref_cen(const arpr__box *r, float c[4]) {
#if ARPR__BACKEND >= 4
  _mm_storeu_ps(c, arpr__cen4(arpr__ref_lo4(r), _mm_loadu_ps(r->hi)));
#else
  int k;
  for (k = 0; k < 3; k++) c[k] = arpr__half(r->lo[k]) + arpr__half(r->hi[k]);
  c[3] = 0;
#endif
}
/* box grows to hold ref r's bounds (not its index lane) */
ARPR__INLINE void arpr__ref_grow(arpr__box *box, const arpr__box *r) {
#if ARPR__BACKEND >= 4
  _mm_storeu_ps(box->lo, _mm_min_ps(_mm_loadu_ps(box->lo), arpr__ref_lo4(r)));
  _mm_storeu_ps(box->hi, _mm_max_ps(_mm_loadu_ps(box->hi), _mm_loadu_ps(r->hi)));
#else
  int k;
  for (k = 0; k < 3; k++) { box->lo[k] = arpr__minf(box->lo[k], r->lo[k]); box->hi[k] = arpr__maxf(box->hi[k], r->hi[k]); }
#endif
}
/* Half the surface area, in double so that scenes at 1e-30 or 3e37 do not
   underflow or overflow it. */
static double arpr__box_area(const arpr__box *b) {
  double x = (double)b->hi[0] - b->lo[0], y = (double)b->hi[1] - b->lo[1], z = (double)b->hi[2] - b->lo[2];
  if (x < 0 || y < 0 || z < 0) return 0;
  return x * y + y * z + z * x;
}

typedef struct arpr__split { int axis, bin; double cost; } arpr__split;

/* Bin of centroid coordinate c; clamped before the conversion to int, so a
   NaN or huge product (tiny extents) cannot overflow it. arpr__bin3 gives
   the same bins for all three axes at once. */
ARPR__INLINE int arpr__bin(float c, float cmin, float scale, int nb) {
  float f = (c - cmin) * scale;
  if (!(f >= 0)) return 0;
  if (f >= (float)nb) return nb - 1;
  return (int)f;
}
ARPR__INLINE void arpr__bin3(const float *c, const float *cmin, const float *scale, float top, int out[4]) {
#if ARPR__BACKEND >= 4
  __m128 f = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(c), _mm_loadu_ps(cmin)), _mm_loadu_ps(scale));
  f = _mm_min_ps(_mm_max_ps(f, _mm_setzero_ps()), _mm_set1_ps(top)); /* NaN: 0 (max's second operand) */
  _mm_storeu_si128((__m128i *)(void *)out, _mm_cvttps_epi32(f));
#else
  int a;
  for (a = 0; a < 3; a++) out[a] = arpr__bin(c[a], cmin[a], scale[a], (int)top + 1);
  out[3] = 0;
#endif
}

/* A node waiting to be built: its bounds, those of its centroids, its
   slot, triangle range and depth. */
typedef struct arpr__task {
  arpr__box box, cb;
  uint32_t ni, begin, end, depth;
} arpr__task;

/* The bins of all three axes, filled in one pass over the triangles, and
   the builder's task stack. */
struct arpr__bins {
  arpr__box box[3][64];
  uint32_t cnt[3][64];
  float scale[4]; /* [3] = 0 */
  arpr__box box2[3][3][64]; /* the other sets of arpr__bin_all */
  uint32_t cnt2[3][3][64];
  arpr__task task[ARPR_STACK_MAX];
};

static void arpr__bins_clear(arpr__box (*bx)[64], uint32_t (*cn)[64], int nb) {
  int a, k;
  for (a = 0; a < 3; a++) {
    for (k = 0; k < nb; k++) {
      arpr__box_empty(&bx[a][k]);
      cn[a][k] = 0;
    }
  }
}

#if ARPR__BACKEND >= 4
/* The three axes' bins of the box (lo, hi) in registers (arpr__bin3's). */
ARPR__INLINE __m128i arpr__bins4(__m128 lo, __m128 hi, __m128 cmin, __m128 sc, __m128 top) {
  __m128 f = _mm_mul_ps(_mm_sub_ps(arpr__cen4(lo, hi), cmin), sc);
  return _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(f, _mm_setzero_ps()), top));
}
#endif

/* The bins of ref r on the three axes (arpr__bin_ref's, from memory). */
ARPR__INLINE void arpr__ref_bins(const arpr__box *r, const arpr__box *cb, const float *scale, int nb, int out[4]) {
#if ARPR__BACKEND >= 4
  _mm_storeu_si128((__m128i *)(void *)out, arpr__bins4(arpr__ref_lo4(r), _mm_loadu_ps(r->hi), _mm_loadu_ps(cb->lo),
                                                       _mm_loadu_ps(scale), _mm_set1_ps((float)(nb - 1))));
#else
  float c[4];
  arpr__ref_cen(r, c);
  arpr__bin3(c, cb->lo, scale, (float)(nb - 1), out);
#endif
}

#if ARPR__BACKEND >= 4
/* Ref r grows the bins (bx, cn) of its centroid's bin on each axis, from
   registers (arpr__bin3's bins). */
ARPR__INLINE void arpr__bin_ref(const arpr__box *r, __m128 cmin, __m128 sc, __m128 top, arpr__box (*bx)[64],
                                uint32_t (*cn)[64]) {
  __m128 lo = arpr__ref_lo4(r), hi = _mm_loadu_ps(r->hi);
  __m128i bi = arpr__bins4(lo, hi, cmin, sc, top);
  int b0 = _mm_cvtsi128_si32(bi), b1 = _mm_cvtsi128_si32(_mm_shuffle_epi32(bi, 0x55)),
      b2 = _mm_cvtsi128_si32(_mm_shuffle_epi32(bi, 0xAA));
  arpr__box *x = &bx[0][b0], *y = &bx[1][b1], *z = &bx[2][b2];
  cn[0][b0]++; cn[1][b1]++; cn[2][b2]++;
  _mm_storeu_ps(x->lo, _mm_min_ps(_mm_loadu_ps(x->lo), lo));
  _mm_storeu_ps(x->hi, _mm_max_ps(_mm_loadu_ps(x->hi), hi));
  _mm_storeu_ps(y->lo, _mm_min_ps(_mm_loadu_ps(y->lo), lo));
  _mm_storeu_ps(y->hi, _mm_max_ps(_mm_loadu_ps(y->hi), hi));
  _mm_storeu_ps(z->lo, _mm_min_ps(_mm_loadu_ps(z->lo), lo));
  _mm_storeu_ps(z->hi, _mm_max_ps(_mm_loadu_ps(z->hi), hi));
}
#endif

/* The bin scale of each axis for nb bins over the centroid bounds cb. */
static void arpr__bin_scale(const arpr__box *cb, int nb, arpr__bins *bs) {
  int a;
  for (a = 0; a < 3; a++) {
    double ext = (double)cb->hi[a] - (double)cb->lo[a], sc = ext > 0 ? (double)nb / ext : 0.0;
    bs->scale[a] = sc < (double)FLT_MAX ? (float)sc : FLT_MAX;
  }
  bs->scale[3] = 0;
}

static void arpr__bin_all(const arpr__builder *b, uint32_t begin, uint32_t end,
                          const arpr__box *cb, int nb, arpr__bins *bs) {
  uint32_t i;
  int a;
  arpr__bin_scale(cb, nb, bs);
  arpr__bins_clear(bs->box, bs->cnt, nb);
#if ARPR__BACKEND >= 4
  {
    /* in a large node every other triangle goes to a second set of bins
       (from 32 per bin, every fourth to each of four sets: build -1.5-2%
       on Conference), merged at the end, so that neighbours falling into
       the same bins (the common case) do not wait on each other's stores */
    const __m128 cmin = _mm_loadu_ps(cb->lo), sc = _mm_loadu_ps(bs->scale), top = _mm_set1_ps((float)(nb - 1));
    int k;
    i = begin;
    int x, sets = end - begin >= 32 * (uint32_t)nb ? 3 : end - begin >= 8 * (uint32_t)nb ? 1 : 0; /* extra */
    for (x = 0; x < sets; x++) arpr__bins_clear(bs->box2[x], bs->cnt2[x], nb);
    if (sets == 3) {
      for (; i + 3 < end; i += 4) {
        arpr__bin_ref(&b->refs[i], cmin, sc, top, bs->box, bs->cnt);
        arpr__bin_ref(&b->refs[i + 1], cmin, sc, top, bs->box2[0], bs->cnt2[0]);
        arpr__bin_ref(&b->refs[i + 2], cmin, sc, top, bs->box2[1], bs->cnt2[1]);
        arpr__bin_ref(&b->refs[i + 3], cmin, sc, top, bs->box2[2], bs->cnt2[2]);
      }
    } else if (sets == 1) {
      for (; i + 1 < end; i += 2) {
        arpr__bin_ref(&b->refs[i], cmin, sc, top, bs->box, bs->cnt);
        arpr__bin_ref(&b->refs[i + 1], cmin, sc, top, bs->box2[0], bs->cnt2[0]);
      }
    }
    for (x = 0; x < sets; x++)
      for (a = 0; a < 3; a++)
        for (k = 0; k < nb; k++) { arpr__box_grow(&bs->box[a][k], &bs->box2[x][a][k]); bs->cnt[a][k] += bs->cnt2[x][a][k]; }
    for (; i < end; i++) arpr__bin_ref(&b->refs[i], cmin, sc, top, bs->box, bs->cnt);
  }
#else
  for (i = begin; i < end; i++) {
    const arpr__box *r = &b->refs[i];
    int bin[4];
    float c[4];
    arpr__ref_cen(r, c);
    arpr__bin3(c, cb->lo, bs->scale, (float)(nb - 1), bin);
    for (a = 0; a < 3; a++) {
      bs->cnt[a][bin[a]]++;
      arpr__ref_grow(&bs->box[a][bin[a]], r);
    }
  }
#endif
}

/* Half the surface area in float, for scenes whose extents cannot
   overflow or underflow it (the builder checks; else arpr__box_area). */
ARPR__INLINE float arpr__areaf3(const float *lo, const float *hi) { /* of the box lo..hi (0 when empty) */
  float x = hi[0] - lo[0], y = hi[1] - lo[1], z = hi[2] - lo[2];
  if (x < 0 || y < 0 || z < 0) return 0;
  return x * y + y * z + z * x;
}
ARPR__INLINE float arpr__box_areaf(const arpr__box *b) { return arpr__areaf3(b->lo, b->hi); }
ARPR__INLINE double arpr__area(const arpr__box *b, int in_float) {
  return in_float ? (double)arpr__box_areaf(b) : arpr__box_area(b);
}

/* Triangles n in leaf blocks of 2^shift (shift 0: n itself; no overflow
   near 2^32). */
ARPR__INLINE uint32_t arpr__blocks(uint32_t n, int shift) {
  return (n >> shift) + ((n & ((1u << shift) - 1)) != 0);
}

/* The sum the split sweeps compare: area * count of each side, counted in
   blocks of 2^shift triangles. */
ARPR__INLINE double arpr__side_cost(double left_area, uint32_t nl, double right_area, uint32_t nr, int shift) {
  return left_area * arpr__blocks(nl, shift) + right_area * arpr__blocks(nr, shift);
}

/* A split's cost in leaf tests: C_trav of the builder's model. */
ARPR__INLINE double arpr__split_cost(const arpr__builder *b) { return b->block_shift ? ARPR__WIDE_CTRAV : 1.0; }

/* Best split of one axis's bins; updates *best, whose cost here is the
   sum of area * count (in blocks of 2^shift) over the two sides (the
   caller turns the best into C_trav + sum / parent area). Only the non-empty
   bins are swept: a split after an empty bin has the boxes and counts of
   the split before it, so it never costs strictly less. */
#if ARPR__BACKEND >= 4
/* arpr__box_areaf of a non-empty box in registers: the same products and
   sums, in the same order */
ARPR__INLINE float arpr__areaf4(__m128 lo, __m128 hi) {
  __m128 d = _mm_sub_ps(hi, lo);
  __m128 p = _mm_mul_ps(d, _mm_shuffle_ps(d, d, _MM_SHUFFLE(3, 0, 2, 1))); /* xy, yz, zx */
  __m128 t = _mm_add_ss(p, _mm_shuffle_ps(p, p, _MM_SHUFFLE(1, 1, 1, 1)));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_movehl_ps(p, p)));
}

/* arpr__split_axis's sweeps with float areas and the boxes in registers. */
static void arpr__split_axis4(const arpr__bins *bs, int axis, const int *idx, int n, int shift, arpr__split *best) {
  double rarea[64];
  uint32_t rcnt[64], nl = 0;
  __m128 lo = _mm_set1_ps(FLT_MAX), hi = _mm_set1_ps(-FLT_MAX);
  int j;
  for (j = n - 1; j > 0; j--) {
    const arpr__box *x = &bs->box[axis][idx[j]];
    lo = _mm_min_ps(lo, _mm_loadu_ps(x->lo));
    hi = _mm_max_ps(hi, _mm_loadu_ps(x->hi));
    nl += bs->cnt[axis][idx[j]];
    rcnt[j - 1] = nl; /* references in bins idx[j..n-1] */
    rarea[j - 1] = (double)arpr__areaf4(lo, hi);
  }
  nl = 0;
  lo = _mm_set1_ps(FLT_MAX);
  hi = _mm_set1_ps(-FLT_MAX);
  for (j = 0; j < n - 1; j++) { /* the left side: bins idx[0..j] */
    const arpr__box *x = &bs->box[axis][idx[j]];
    double cost;
    lo = _mm_min_ps(lo, _mm_loadu_ps(x->lo));
    hi = _mm_max_ps(hi, _mm_loadu_ps(x->hi));
    nl += bs->cnt[axis][idx[j]];
    cost = arpr__side_cost((double)arpr__areaf4(lo, hi), nl, rarea[j], rcnt[j], shift);
    if (cost < best->cost) { best->cost = cost; best->axis = axis; best->bin = idx[j]; }
  }
}
#endif

static void arpr__split_axis(const arpr__bins *bs, int axis, int nb, int in_float, int shift, arpr__split *best) {
  arpr__box right, left;
  double rarea[64];
  uint32_t rcnt[64], nl = 0;
  int k, j, n = 0, idx[64];
  for (k = 0; k < nb; k++) {
    idx[n] = k;
    n += bs->cnt[axis][k] != 0;
  }
  if (n < 2) return;
#if ARPR__BACKEND >= 4
  if (in_float) {
    arpr__split_axis4(bs, axis, idx, n, shift, best);
    return;
  }
#endif
  arpr__box_empty(&right);
  for (j = n - 1; j > 0; j--) {
    arpr__box_grow(&right, &bs->box[axis][idx[j]]);
    nl += bs->cnt[axis][idx[j]];
    rcnt[j - 1] = nl; /* triangles in bins idx[j..n-1] */
    rarea[j - 1] = arpr__area(&right, in_float);
  }
  nl = 0;
  arpr__box_empty(&left);
  for (j = 0; j < n - 1; j++) {
    double cost;
    arpr__box_grow(&left, &bs->box[axis][idx[j]]);
    nl += bs->cnt[axis][idx[j]];
    cost = arpr__side_cost(arpr__area(&left, in_float), nl, rarea[j], rcnt[j], shift);
    if (cost < best->cost) { best->cost = cost; best->axis = axis; best->bin = idx[j]; }
  }
}

/* The area arpr__split_axis gives a union of bins, box x. */
static double arpr__sweep_area(const arpr__box *x, int in_float) {
#if ARPR__BACKEND >= 4
  if (in_float) return (double)arpr__areaf4(_mm_loadu_ps(x->lo), _mm_loadu_ps(x->hi));
#endif
  return arpr__area(x, in_float);
}

/* The split that arpr__bin_all and arpr__split_axis find for the two
   refs at begin, without the bins (nodes of two are 30% of those a
   build bins: Conference 87553 of 290915): on each axis whose bins tell
   them apart, the one split puts one triangle on each side at the cost
   of the sum of their areas (the same on every such axis), so the first
   such axis wins, split after the lower of the two bins; each side's box
   is its triangle's. */
static void arpr__split_pair(const arpr__builder *b, uint32_t begin, const arpr__box *cb, int nb, arpr__bins *bs,
                             arpr__split *best, arpr__box side_box[2]) {
  const arpr__box *r = &b->refs[begin];
  int b0[4], b1[4], a;
  arpr__bin_scale(cb, nb, bs);
  arpr__ref_bins(&r[0], cb, bs->scale, nb, b0);
  arpr__ref_bins(&r[1], cb, bs->scale, nb, b1);
  for (a = 0; a < 3; a++) /* (an axis of scale 0 puts both in bin 0) */
    if (b0[a] != b1[a]) break;
  if (a == 3) return;
  best->axis = a;
  best->bin = b0[a] < b1[a] ? b0[a] : b1[a];
  arpr__box_empty(&side_box[0]);
  arpr__box_empty(&side_box[1]);
  arpr__ref_grow(&side_box[b0[a] > b1[a]], &r[0]);
  arpr__ref_grow(&side_box[b0[a] < b1[a]], &r[1]);
  best->cost = arpr__side_cost(arpr__sweep_area(&side_box[0], b->in_float), 1,
                               arpr__sweep_area(&side_box[1], b->in_float), 1, 0);
}

/* Partitions refs[begin,end) by the split; returns the first right index.
   Two-sided: a right-goer found from the front swaps with a left-goer
   found from the back, so a reference in place does not move. lc, rc:
   the centroid bounds of the two sides. A triangle goes left when
   its bin (arpr__bin) is at most s->bin, that is unless (c - cmin) * scale
   >= s->bin + 1 (s->bin < nb - 1: the clamp to nb - 1 goes right too, a
   negative or NaN product left as bin 0). */
static uint32_t arpr__partition(arpr__builder *b, uint32_t begin, uint32_t end, const arpr__split *s,
                                float cmin, float scale, arpr__box *lc, arpr__box *rc) {
  uint32_t i = begin, j = end;
  const float thr = (float)(s->bin + 1);
  const int axis = s->axis;
  float ci[4], cj[4];
  arpr__box_empty(lc);
  arpr__box_empty(rc);
  for (;;) { /* left-goers from the front, right-goers from the back; the others swap */
    for (; i < j; i++) {
      arpr__ref_cen(&b->refs[i], ci);
      if ((ci[axis] - cmin) * scale >= thr) break;
      arpr__box_grow4(lc, ci, ci);
    }
    for (; i < j; j--) {
      arpr__ref_cen(&b->refs[j - 1], cj);
      if (!((cj[axis] - cmin) * scale >= thr)) break;
      arpr__box_grow4(rc, cj, cj);
    }
    if (i >= j) return i;
    {
      arpr__box x = b->refs[i];
      b->refs[i] = b->refs[j - 1];
      b->refs[j - 1] = x;
    }
    arpr__box_grow4(lc, cj, cj);
    arpr__box_grow4(rc, ci, ci);
    i++;
    j--;
  }
}

/* arpr__partition's result for a node of at most ARPR__PART_SMALL
   triangles, without its branches (on small nodes the side of each
   triangle is a coin toss for the branch predictor): the sides first,
   then the same swaps (the k-th right-goer before the split point with
   the k-th left-goer from the end), then the centroid bounds of each
   side; the same order of references, so the same tree. */
#define ARPR__PART_SMALL 64
static uint32_t arpr__partition_small(arpr__builder *b, uint32_t begin, uint32_t end, const arpr__split *s,
                                      float cmin, float scale, arpr__box *lc, arpr__box *rc) {
  uint32_t n = end - begin, i, mid = 0, nf = 0, nb = 0, front[ARPR__PART_SMALL], back[ARPR__PART_SMALL];
  arpr__box *r = b->refs + begin;
  unsigned char right[ARPR__PART_SMALL];
  const float thr = (float)s->bin + 1.0f; /* (bins < 2^24: arpr__partition's threshold) */
  for (i = 0; i < n; i++) {
    float c[4];
    arpr__ref_cen(&r[i], c);
    right[i] = (c[s->axis] - cmin) * scale >= thr;
    mid += !right[i];
  }
  for (i = 0; i < mid; i++) { front[nf] = i; nf += right[i]; }
  for (i = n; i-- > mid;) { back[nb] = i; nb += !right[i]; }
  for (i = 0; i < nf; i++) {
    arpr__box x = r[front[i]];
    r[front[i]] = r[back[i]];
    r[back[i]] = x;
  }
  arpr__box_empty(lc);
  arpr__box_empty(rc);
  for (i = 0; i < n; i++) {
    float c[4];
    arpr__ref_cen(&r[i], c);
    arpr__box_grow4(i < mid ? lc : rc, c, c);
  }
  return begin + mid;
}

/* The bounds of the triangles in bins [k0, k1) of an axis. */
static void arpr__bins_box(const arpr__bins *bs, int axis, int k0, int k1, arpr__box *out) {
  int k;
  arpr__box_empty(out);
  for (k = k0; k < k1; k++) arpr__box_grow(out, &bs->box[axis][k]);
}

static void arpr__make_leaf(arpr__builder *b, arpr__node *n, uint32_t begin,
                            uint32_t end, uint32_t depth) {
  n->first = begin;
  n->meta = (end - begin) << 2;
  if (b->leaf_area) {
    float x = 0;
    uint32_t i;
    for (i = begin; i < end; i++) x += b->refs[i].hi[3];
    b->leaf_area[n - b->nodes] = x;
  }
  b->leaf_count++;
  if (end - begin > b->max_leaf) b->max_leaf = end - begin;
  if (depth > b->max_depth) b->max_depth = depth;
}

/* Bounds of the triangles of refs[begin,end) and of their centroids. */
static void arpr__range_bounds(const arpr__builder *b, uint32_t begin, uint32_t end, arpr__box *box,
                               arpr__box *cb) {
  uint32_t i;
  arpr__box_empty(box);
  arpr__box_empty(cb);
  for (i = begin; i < end; i++) {
    const arpr__box *r = &b->refs[i];
    float c[4];
    arpr__ref_cen(r, c);
    arpr__ref_grow(box, r);
    arpr__box_grow4(cb, c, c);
  }
}

/* Node ni over refs[begin,end), whose triangles' bounds are box and their
   centroids' cb: a leaf, or a split whose children's bounds come from the
   bins (triangle boxes) and the partition (centroids), so each level reads
   every triangle twice (binning, partition), not three times. The subtree
   is built depth first without recursion: the right child waits on the
   task stack (one entry per level) while the left one is built, so nodes
   are numbered as a recursive build would. */
static void arpr__build_node(arpr__builder *b, uint32_t ni, uint32_t begin, uint32_t end,
                             uint32_t depth, const arpr__box *box, const arpr__box *cb) {
  arpr__bins *bs = b->bs;
  arpr__task cur, *st = bs->task;
  uint32_t sp = 0;
  cur.box = *box; cur.cb = *cb; cur.ni = ni; cur.begin = begin; cur.end = end; cur.depth = depth;
  for (;;) {
    arpr__node *n = &b->nodes[cur.ni];
    arpr__box cbox[2], ccen[2];
    arpr__split best;
    uint32_t mid, count = cur.end - cur.begin, child;
    int k, nb, leaf;
    double area;
    for (k = 0; k < 3; k++) { n->lo[k] = cur.box.lo[k]; n->hi[k] = cur.box.hi[k]; }
    leaf = count <= 1 || cur.depth + 1 >= ARPR_STACK_MAX;
    if (!leaf) {
      best.axis = -1; best.bin = 0; best.cost = DBL_MAX;
      /* a small node gets fewer bins: at most twice its triangles */
      nb = count * 2 < (uint32_t)b->bins ? (int)count * 2 : b->bins;
      if (nb < 4) nb = 4;
      area = arpr__area(&cur.box, b->in_float);
      if (!(area > 0)) area = 1;
      if (count == 2) {
        arpr__split_pair(b, cur.begin, &cur.cb, nb, bs, &best, cbox);
      } else {
        arpr__bin_all(b, cur.begin, cur.end, &cur.cb, nb, bs);
        for (k = 0; k < 3; k++)
          if (bs->scale[k] > 0) arpr__split_axis(bs, k, nb, b->in_float, b->block_shift, &best);
      }
      if (best.axis >= 0) best.cost = arpr__split_cost(b) + best.cost / area;
      leaf = count <= (uint32_t)b->leaf_max &&
             (best.axis < 0 || (double)arpr__blocks(count, b->block_shift) <= best.cost);
    }
    if (leaf) {
      arpr__make_leaf(b, n, cur.begin, cur.end, cur.depth);
      if (sp == 0) return;
      cur = st[--sp];
      continue;
    }
    mid = 0;
    if (best.axis >= 0) {
      uint32_t m = count <= ARPR__PART_SMALL
                       ? arpr__partition_small(b, cur.begin, cur.end, &best, cur.cb.lo[best.axis],
                                               bs->scale[best.axis], &ccen[0], &ccen[1])
                       : arpr__partition(b, cur.begin, cur.end, &best, cur.cb.lo[best.axis], bs->scale[best.axis],
                                         &ccen[0], &ccen[1]);
      if (m > cur.begin && m < cur.end) {
        mid = m;
        if (count > 2) { /* (else arpr__split_pair gave them) */
          arpr__bins_box(bs, best.axis, 0, best.bin + 1, &cbox[0]);
          arpr__bins_box(bs, best.axis, best.bin + 1, nb, &cbox[1]);
        }
      }
    }
    if (!mid) { /* the bins could not separate them: the middle of the current order */
      mid = cur.begin + count / 2;
      arpr__range_bounds(b, cur.begin, mid, &cbox[0], &ccen[0]);
      arpr__range_bounds(b, mid, cur.end, &cbox[1], &ccen[1]);
    }
    child = b->node_count;
    b->node_count += 2;
    n->first = child;
    n->meta = (uint32_t)(best.axis < 0 ? 0 : best.axis);
    /* depth + 1 < ARPR_STACK_MAX here, so sp < ARPR_STACK_MAX */
    st[sp].box = cbox[1]; st[sp].cb = ccen[1]; st[sp].ni = child + 1;
    st[sp].begin = mid; st[sp].end = cur.end; st[sp].depth = cur.depth + 1;
    sp++;
    cur.box = cbox[0]; cur.cb = ccen[0]; cur.ni = child; cur.end = mid; cur.depth++;
  }
}

/* The degenerate triangles (empty boxes: never hit, nothing to bin) in
   index order under node ni: a balanced tree of leaves of leaf_max, built
   without binning, whose boxes stay empty until a refit makes some of
   them real triangles. */
static void arpr__build_index(arpr__builder *b, uint32_t ni, uint32_t begin, uint32_t end, uint32_t depth) {
  arpr__node *n = &b->nodes[ni];
  uint32_t child, mid = begin + (end - begin) / 2;
  int k;
  for (k = 0; k < 3; k++) { n->lo[k] = FLT_MAX; n->hi[k] = -FLT_MAX; }
  if (end - begin <= (uint32_t)b->leaf_max || depth + 1 >= ARPR_STACK_MAX) {
    arpr__make_leaf(b, n, begin, end, depth);
    return;
  }
  child = b->node_count;
  b->node_count += 2;
  n->first = child;
  n->meta = 0;
  arpr__build_index(b, child, begin, mid, depth + 1);
  arpr__build_index(b, child + 1, mid, end, depth + 1);
}

/* The leaf of the tree under construction with the smallest box (the one
   rays reach least), not deeper than `limit` (else the shallowest leaf);
   its depth in *depth. */
static uint32_t arpr__quiet_leaf(const arpr__builder *b, uint32_t limit, uint32_t *depth) {
  uint32_t stack[ARPR_STACK_MAX + 1][2], best = 0, sp = 1, top = 0, top_depth = UINT32_MAX;
  double ba = DBL_MAX;
  stack[0][0] = 0; stack[0][1] = 0;
  *depth = 0;
  while (sp) {
    uint32_t ni = stack[--sp][0], d = stack[sp][1];
    const arpr__node *n = &b->nodes[ni];
    if (arpr__node_count(n)) {
      arpr__box bx;
      double a;
      int k;
      for (k = 0; k < 3; k++) { bx.lo[k] = n->lo[k]; bx.hi[k] = n->hi[k]; }
      a = arpr__box_area(&bx);
      if (d <= limit && a < ba) { ba = a; best = ni; *depth = d; }
      if (d < top_depth) { top = ni; top_depth = d; }
      continue;
    }
    stack[sp][0] = n->first; stack[sp++][1] = d + 1;
    stack[sp][0] = n->first + 1; stack[sp++][1] = d + 1;
  }
  if (ba == DBL_MAX) { best = top; *depth = top_depth; } /* none that shallow: the shallowest */
  return best;
}

/* The tree of the m triangles: the SAH tree of the real ones (the first
   nl references, arpr__prepare); the
   degenerate ones (zero area, kept for refit) hang in their index-order
   tree beside the real leaf with the smallest box, so they cost the build
   no binning and the traversal nothing (empty boxes, which every box test
   rejects: arpr__node_empty; the wide test by its near/far planes) and
   take no slot of the busy top of the wide tree. */
static void arpr__build_tree(arpr__builder *b, uint32_t m, uint32_t nl) { /* nl: the real ones, first */
  uint32_t leaf, depth, p;
  arpr__box box, cb;
  if (nl == 0) nl = m; /* nothing real: one tree of them all */
  arpr__range_bounds(b, 0, nl, &box, &cb);
  arpr__build_node(b, 0, 0, nl, 0, &box, &cb);
  if (nl == m) return;
  leaf = arpr__quiet_leaf(b, ARPR_STACK_MAX / 2, &depth);
  p = b->node_count;
  b->node_count += 2;
  b->nodes[p] = b->nodes[leaf];
  if (b->leaf_area) b->leaf_area[p] = b->leaf_area[leaf]; /* the leaf's area moves with it */
  b->nodes[leaf].first = p;
  b->nodes[leaf].meta = 0;
  if (depth + 1 > b->max_depth) b->max_depth = depth + 1;
  arpr__build_index(b, p + 1, nl, m, depth + 1);
}

static double arpr__sah_cost(const arpr__node *nodes, uint32_t count) {
  arpr__box root;
  double total = 0, ra;
  uint32_t i;
  int k;
  for (k = 0; k < 3; k++) { root.lo[k] = nodes[0].lo[k]; root.hi[k] = nodes[0].hi[k]; }
  ra = arpr__box_area(&root);
  if (!(ra > 0)) return (double)arpr__node_count(&nodes[0]);
  for (i = 0; i < count; i++) {
    arpr__box nb;
    for (k = 0; k < 3; k++) { nb.lo[k] = nodes[i].lo[k]; nb.hi[k] = nodes[i].hi[k]; }
    total += arpr__box_area(&nb) / ra *
             (arpr__node_count(&nodes[i]) ? (double)arpr__node_count(&nodes[i]) : 1.0);
  }
  return total;
}

/* >>bvh_wide: the binary tree collapsed into wide nodes -------------------- */
/* Each wide node starts from a binary inner node's two children and
   repeatedly replaces the inner child of largest surface area by its two
   children, up to `branching` (Wald, Benthin, Boulos 2008's collapse). The
   expansion is refused when it could make some path's stack need (the sum
   of children - 1 over its nodes) exceed ARPR__WSTACK: with h the binary
   height of a child, acc + (children - 1) + h <= ARPR__WSTACK is kept, which
   the plain binary split always satisfies (heights stay under
   ARPR_STACK_MAX), so every tree collapses. Above the lowest levels it
   also keeps room for them to collapse whole (arpr__wreserve). A node's
   children go into its slots in the order an occlusion ray should visit
   them, the last slot first (the one-ray and SIMD kernels take them from
   the last slot): by rising score (arpr__node_facts), so the child most
   likely to stop such a ray soonest is tested first. The plan
   records, per wide slot, the binary node it holds and (inner ones) the
   wide node made of it. */

/* The stack entries kept free, above a subtree of binary height h, for its
   lowest ARPR__WRESERVE_LEVELS levels to collapse into full nodes: b - 1
   entries per log2(b) levels instead of 1 per level. Without it the top
   levels spend the bound and the deep parts of a tall tree collapse into
   nodes of 2 children. Measured (Conference, binary height 34, 8 slots):
   76492 -> 40368 wide nodes (146.3 -> 118.4 bytes per triangle) with the
   same expected inner nodes per ray (14.125 -> 14.126, the sum of their
   areas over the root's); 3 levels gave 52462 nodes, 6 gave 41841, 10
   and 12 about 40000 with the expected steps rising (14.139, 14.151).
   Sponza and Sibenik (heights under 30) barely meet the bound. */
#define ARPR__WRESERVE_LEVELS 8u
static uint32_t arpr__wreserve(uint32_t branching, uint32_t h) {
  uint32_t levels = branching >= 8 ? 3u : branching >= 4 ? 2u : 1u;
  uint32_t l = h < ARPR__WRESERVE_LEVELS ? h : ARPR__WRESERVE_LEVELS;
  return (l * (branching - 1u - levels) + levels - 1u) / levels;
}

typedef struct arpr__collapse {
  const arpr__node *nodes;
  uint8_t *height;      /* binary height of each binary node (leaf 0) */
  float *score;         /* occlusion order of each binary node (arpr__node_facts) */
  uint32_t *kid, *wid;  /* per wide slot: binary node, wide node */
  uint32_t count, slots, branching;
  uint32_t reserve[ARPR__WRESERVE_LEVELS + 1]; /* arpr__wreserve by min(height, the levels) */
  size_t units;         /* 10-float units of the leaf blocks */
  int own;              /* 1: height, kid, wid allocated (else scratch) */
} arpr__collapse;

static double arpr__node_area(const arpr__node *n) {
  arpr__box b;
  int k;
  for (k = 0; k < 3; k++) { b.lo[k] = n->lo[k]; b.hi[k] = n->hi[k]; }
  return arpr__box_area(&b);
}

/* >>occlusion_order: which child an occlusion ray tests first. A ray that
   enters a box of surface area SA passes through a triangle of area A in
   it with probability about 2A/SA (Cauchy: a random line meets a convex
   body in proportion to its surface area); the subtree's SAH cost (its
   boxes' areas summed, leaves as one test) is what searching it costs,
   relative to the others. A node's score is that probability (from its
   triangles' summed area, at most 1) over the square root of that cost.
   Shadow rays start on surfaces and most that are blocked are blocked
   near their origin by large triangles, which this finds before the dense
   subtrees around the origin. Measured (occluded rays of the captured
   diffuse-2 shadow rays, one-ray calls, SSE), nodes visited per ray
   against the previous order (leaves first, then the smallest boxes):
   Sponza 9.43 -> 8.52, Conference 7.44 -> 6.81 (triangle blocks 7.45 ->
   5.18); rays that are not blocked visit every node they enter either way.
   The probability alone over the cost (no square root) gave Sponza 8.23
   but Conference 8.84, the box area instead of the cost 8.96 / 7.13;
   nearest first (by entry distance, per ray) 10.87 / 9.87; the exponents
   of probability and cost moved by a quarter, and the cap at 1/2 or 2
   instead of 1, no better. Time, old and new in one process (captured
   rays, medians of 7): one-ray occlusion +3-5% Conference, +7-12% Sponza
   (SSE), +3-14% with AVX-512, SIMD and AUTO occlusion likewise;
   intersection unchanged (it sorts by distance; the answers never depend
   on the order). The build pays 3-5%: the leaves' areas (arpr__make_leaf)
   and this pass. */

/* Every binary node's binary height (leaf 0) and score, in one pass
   bottom up (children come after their parent). On entry score[] holds
   each leaf's triangles' summed twice area (arpr__make_leaf); sum[] and
   sah[] are scratch of the same size: twice the triangles' area in the
   subtree, and its SAH cost (the half surface areas of its nodes summed).
   The score kept is the square (the same order, no root). An empty box
   (lo > hi: degenerate triangles beside a real leaf) counts no area, so
   it adds nothing to its ancestors' costs; it scores the most, but no ray
   enters it. */
static void arpr__node_facts(const arpr__node *nodes, uint32_t count, uint8_t *h, float *score, float *sum,
                             float *sah) {
  uint32_t i = count;
  h[1] = 0; score[1] = sum[1] = sah[1] = 0; /* the empty slot */
  while (i-- > 0) {
    const arpr__node *n = &nodes[i];
    float half = arpr__areaf3(n->lo, n->hi), p;
    uint32_t c = n->first;
    if (i == 1) continue;
    if (arpr__node_count(n)) {
      h[i] = 0;
      sum[i] = score[i];
      sah[i] = half;
    } else {
      h[i] = (uint8_t)(1 + (h[c] > h[c + 1] ? h[c] : h[c + 1]));
      sum[i] = sum[c] + sum[c + 1];
      sah[i] = half + sah[c] + sah[c + 1];
    }
    p = sum[i] / half;  /* 4A / SA: twice the probability (x / 0: inf or NaN, so 2) */
    p = p < 2.0f ? p : 2.0f;
    score[i] = p * p / (sah[i] > FLT_MIN ? sah[i] : FLT_MIN);
  }
}

/* The kids of a wide node being planned: binary node, and for an inner
   one its area, the gain of expanding it and the larger binary height of
   its inner children (what expanding it leaves below); area -1 marks a
   leaf. The gain is the kid's area less branching/16 of its inner
   children's: expanding a kid saves its node but leaves its inner
   children to be nodes or to take slots (a kid over two leaves gains its
   whole area). Measured against the largest area first (8 slots; the sum
   of the wide nodes' areas over the root's, the expected inner nodes per
   ray): Conference 16.20 -> 14.13 (46673 -> 41841 nodes), Sponza 29.76
   -> 28.51, Sibenik 21.92 -> 21.24; a half at 4 slots raised Conference's
   (26.63 against 25.14 with a quarter). On captured Conference rays,
   one-ray calls: intersection +2-7%, occlusion +13-17%, SSE and AVX-512
   alike (old and new in one process). */
typedef struct arpr__kids {
  uint32_t node[8], below[8], height[8];
  double area[8], gain[8];
  float score[8];     /* arpr__node_facts: the slot order */
  double carea[8][2]; /* an inner kid's children's areas (-1: a leaf), for their own kid_set */
  int n;
  unsigned inner; /* bit j: kid j is an inner node */
} arpr__kids;

/* Kid j is binary node bn, of area `area` when an inner node (computed
   here when negative: the first two kids). */
static void arpr__kid_set(const arpr__collapse *c, arpr__kids *k, int j, uint32_t bn, double area) {
  const arpr__node *n = &c->nodes[bn];
  uint32_t h = 0, i;
  k->node[j] = bn;
  k->score[j] = c->score[bn];
  k->area[j] = k->gain[j] = -1;
  k->below[j] = 0;
  k->inner &= ~(1u << j);
  if (arpr__node_count(n)) return;
  k->inner |= 1u << j;
  k->height[j] = c->height[bn];
  k->area[j] = k->gain[j] = area >= 0 ? area : arpr__node_area(n);
  for (i = 0; i < 2; i++) {
    uint32_t ch = arpr__node_child(n, (int)i);
    k->carea[j][i] = -1;
    if (arpr__node_count(&c->nodes[ch])) continue;
    if (c->height[ch] > h) h = c->height[ch];
    k->carea[j][i] = arpr__node_area(&c->nodes[ch]);
    k->gain[j] -= (double)c->branching / 16 * k->carea[j][i];
  }
  k->below[j] = h;
}

/* The kid to expand next, or -1: the largest gain among those allowed. With
   kid j expanded, the node's tallest inner kid is below[j] or the tallest
   of the others (the first or second tallest of all). */
static int arpr__expand_pick(const arpr__collapse *c, const arpr__kids *k, uint32_t acc) {
  double best_gain = 0;
  uint32_t h1 = 0, h2 = 0;
  unsigned u;
  int best = -1, top = -1;
  for (u = k->inner; u; u &= u - 1) {
    int j = arpr__ctz(u);
    uint32_t h = k->height[j];
    if (top < 0 || h > h1) { h2 = h1; h1 = h; top = j; }
    else if (h > h2) h2 = h;
  }
  for (u = k->inner; u; u &= u - 1) {
    int j = arpr__ctz(u);
    uint32_t h = j == top ? h2 : h1;
    if (k->below[j] > h) h = k->below[j];
    if (acc + (uint32_t)k->n + h + c->reserve[h < ARPR__WRESERVE_LEVELS ? h : ARPR__WRESERVE_LEVELS] > ARPR__WSTACK)
      continue;
    if (best < 0 || k->gain[j] > best_gain) { best_gain = k->gain[j]; best = j; }
  }
  return best;
}

/* The kids ordered for occlusion rays, which visit them from the last
   slot: by rising score (ties in the order of expansion), so the kid of
   the highest score is tested first. */
static void arpr__kids_order(arpr__kids *k) { /* node, area and score (what is read after it) */
  int i, j;
  for (i = 1; i < k->n; i++) {
    double ai = k->area[i];
    float si = k->score[i];
    uint32_t ni = k->node[i];
    for (j = i; j > 0 && k->score[j - 1] > si; j--) {
      k->node[j] = k->node[j - 1];
      k->area[j] = k->area[j - 1];
      k->score[j] = k->score[j - 1];
    }
    k->node[j] = ni;
    k->area[j] = ai;
    k->score[j] = si;
  }
}

/* Plans wide node w from binary inner node bn, with acc stack entries
   possibly pending above it; returns w. */
static uint32_t arpr__collapse_node(arpr__collapse *c, uint32_t bn, uint32_t acc) {
  uint32_t w = c->count++, *slot = c->kid + (size_t)w * c->slots;
  arpr__kids k;
  int j;
  k.n = 2;
  k.inner = 0;
  arpr__kid_set(c, &k, 0, arpr__node_child(&c->nodes[bn], 0), -1);
  arpr__kid_set(c, &k, 1, arpr__node_child(&c->nodes[bn], 1), -1);
  while ((uint32_t)k.n < c->branching) {
    int e = arpr__expand_pick(c, &k, acc);
    uint32_t n;
    if (e < 0) break;
    n = k.node[e];
    {
      double a0 = k.carea[e][0], a1 = k.carea[e][1];
      arpr__kid_set(c, &k, e, arpr__node_child(&c->nodes[n], 0), a0);
      arpr__kid_set(c, &k, k.n, arpr__node_child(&c->nodes[n], 1), a1);
    }
    k.n++;
  }
  arpr__kids_order(&k);
  for (j = 0; j < (int)c->slots; j++) slot[j] = j < k.n ? k.node[j] : ARPR__EMPTY;
  for (j = 0; j < k.n; j++)
    if (k.area[j] >= 0)
      c->wid[(size_t)w * c->slots + j] = arpr__collapse_node(c, k.node[j], acc + (uint32_t)k.n - 1);
  return w;
}

/* Plans the whole wide tree: a binary root that is a leaf becomes the one
   child of wide node 0. */
static void arpr__collapse_tree(arpr__collapse *c) {
  uint32_t j;
  c->count = 0;
  if (!arpr__node_count(&c->nodes[0])) {
    arpr__collapse_node(c, 0, 0);
    return;
  }
  c->count = 1;
  for (j = 0; j < c->slots; j++) c->kid[j] = j ? ARPR__EMPTY : 0;
}

/* >>scene_create: input validation, build, packing ------------------------ */
static arpr_status arpr__check_options(const arpr_scene_options *o) {
  if (!o) return ARPR_OK;
  if (o->branching != 0 && o->branching != 2 && o->branching != 4 && o->branching != 8)
    return ARPR_ERR_BAD_OPTION;
  if (o->bins != 0 && (o->bins < 4 || o->bins > 64)) return ARPR_ERR_BAD_OPTION;
  if (o->leaf_max != 0 && (o->leaf_max < 1 || o->leaf_max > 64)) return ARPR_ERR_BAD_OPTION;
  if (o->triangle_test != ARPR_TRIANGLE_WATERTIGHT && o->triangle_test != ARPR_TRIANGLE_MOLLER)
    return ARPR_ERR_BAD_OPTION;
  if (o->box_test != ARPR_BOX_ROBUST && o->box_test != ARPR_BOX_PLAIN) return ARPR_ERR_BAD_OPTION;
  if ((o->allocator.alloc == NULL) != (o->allocator.free == NULL)) return ARPR_ERR_BAD_OPTION;
  if (o->cull_back < 0 || o->cull_back > 1 || o->share_positions < 0 || o->share_positions > 1 ||
      o->share_indices < 0 || o->share_indices > 1 || o->wide_only < 0 || o->wide_only > 1)
    return ARPR_ERR_BAD_OPTION;
  if (o->wide_only && o->branching == 2) return ARPR_ERR_BAD_OPTION; /* no wide tree to keep */
  return ARPR_OK;
}

/* n coordinates: finite (else ARPR_ERR_NONFINITE) and within section 10's
   range (else ARPR_ERR_RANGE); creation and refit. */
static arpr_status arpr__check_coords(const float *pos, size_t n) {
  size_t i;
  for (i = 0; i < n; i++)
    if (!arpr__finitef(pos[i])) return ARPR_ERR_NONFINITE;
  for (i = 0; i < n; i++)
    if (arpr__absf(pos[i]) > ARPR__COORD_MAX) return ARPR_ERR_RANGE;
  return ARPR_OK;
}

static arpr_status arpr__check_input(const float *pos, uint32_t nv, const uint32_t *idx,
                                     uint32_t nt) {
  size_t i, n;
  arpr_status st;
  if (!pos || !idx) return ARPR_ERR_NULL;
  if (nv == 0 || nt == 0) return ARPR_ERR_EMPTY;
  if (nv > 0x7fffffffu || nt > 0x7fffffffu) return ARPR_ERR_TOO_LARGE;
  if ((double)nt * 128.0 > (double)(size_t)-1) return ARPR_ERR_TOO_LARGE;
  if ((st = arpr__check_coords(pos, (size_t)nv * 3)) != ARPR_OK) return st;
  n = (size_t)nt * 3;
  for (i = 0; i < n; i++)
    if (idx[i] >= nv) return ARPR_ERR_INDEX_RANGE;
  return ARPR_OK;
}

/* Children per node of the tree SINGLE traverses (2: binary only). */
static int arpr__branching(const arpr_scene_options *o) {
  return o && o->branching ? o->branching : ARPR__BRANCH_DEFAULT;
}

/* The wide tree's plan (c->kid == NULL when there is nothing to plan:
   branching 2 or no triangles). Its arrays take the build's temporaries
   that are no longer read (scratch, of the given bytes, 16-byte aligned)
   when they fit, else are allocated here, so they cost no fresh pages. */
static arpr_status arpr__plan_wide(const arpr_allocator *al, const arpr__builder *b, uint32_t m,
                                   const arpr_scene_options *o, void *scratch, size_t bytes, float *score,
                                   arpr__collapse *c) {
  size_t bound = (size_t)(b->node_count - 1 - b->leaf_count) + 1, per;
  int br = arpr__branching(o);
  memset(c, 0, sizeof(*c));
  if (br == 2 || m == 0) return ARPR_OK;
  c->nodes = b->nodes;
  c->branching = (uint32_t)br;
  c->slots = (uint32_t)(br > ARPR__NL ? br : ARPR__NL);
  for (per = 0; per <= ARPR__WRESERVE_LEVELS; per++) c->reserve[per] = arpr__wreserve(c->branching, (uint32_t)per);
  per = sizeof(uint32_t) * c->slots * bound;
  if (2 * per + b->node_count <= bytes) {
    c->kid = (uint32_t *)scratch;
    c->wid = (uint32_t *)(void *)((char *)scratch + per);
    c->height = (uint8_t *)scratch + 2 * per;
  } else {
    c->own = 1;
    c->height = (uint8_t *)arpr__alloc_temp(al, b->node_count);
    c->kid = (uint32_t *)arpr__alloc_temp(al, per);
    c->wid = (uint32_t *)arpr__alloc_temp(al, per);
    if (!c->height || !c->kid || !c->wid) return ARPR_ERR_OUT_OF_MEMORY;
  }
  c->score = score;
  { /* the pass's scratch: the references' room when it fits (touched pages; the plan's kid and wid are
       written only after this), else allocated */
    int fits = 2 * sizeof(float) * b->node_count <= bytes;
    float *f = fits ? (float *)scratch : (float *)arpr__alloc_temp(al, 2 * sizeof(float) * b->node_count);
    if (!f) return ARPR_ERR_OUT_OF_MEMORY;
    arpr__node_facts(b->nodes, b->node_count, c->height, score, f, f + b->node_count);
    if (!fits) arpr__free(al, f);
  }
  arpr__collapse_tree(c);
  c->units = m; /* every binary leaf is one slot: the blocks hold every triangle once */
  /* ADAPTIVE's stack entries name slots (node * S + slot), and references
     name block units: 32 bits */
  if ((double)c->units > 4294967295.0 || (double)c->count * c->slots > 4294967295.0) return ARPR_ERR_TOO_LARGE;
  return ARPR_OK;
}

static void arpr__plan_free(const arpr_allocator *al, arpr__collapse *c) {
  if (!c->own) return;
  arpr__free(al, c->height); arpr__free(al, c->kid); arpr__free(al, c->wid);
}

/* What creation checks of the non-degenerate triangles' bounds, gathered
   as arpr__prepare makes their references: the bounds of all (section
   10's extent rule: at least 2^-40 across), the largest |coordinate| and
   the least extent above 0 (arpr__float_areas' rule). */
typedef struct arpr__extent {
  float lo[3], hi[3];
  float amax, emin;
} arpr__extent;

static void arpr__extent_init(arpr__extent *x) {
  int k;
  for (k = 0; k < 3; k++) { x->lo[k] = FLT_MAX; x->hi[k] = -FLT_MAX; }
  x->amax = 0;
  x->emin = FLT_MAX;
}

static void arpr__extent_add(arpr__extent *x, const float *lo, const float *hi) {
  int k;
  for (k = 0; k < 3; k++) {
    float a = arpr__maxf(arpr__absf(lo[k]), arpr__absf(hi[k])), e = hi[k] - lo[k];
    x->lo[k] = arpr__minf(x->lo[k], lo[k]);
    x->hi[k] = arpr__maxf(x->hi[k], hi[k]);
    x->amax = arpr__maxf(x->amax, a);
    if (e > 0) x->emin = arpr__minf(x->emin, e);
  }
}

/* 1 when the live (non-degenerate) triangles are at least 2^-40 across
   (none: 1). */
static int arpr__extent_ok(const arpr__extent *x, uint32_t live) {
  if (live == 0) return 1;
  return x->hi[0] - x->lo[0] >= ARPR__EXTENT_MIN || x->hi[1] - x->lo[1] >= ARPR__EXTENT_MIN ||
         x->hi[2] - x->lo[2] >= ARPR__EXTENT_MIN;
}

/* a*b in double, never fused into a multiply-add (-ffp-contract=fast
   would make e.g. a segment's cross product nonzero) */
ARPR__INLINE double arpr__muld(double a, double b) {
  double r = a * b;
  ARPR__NOFUSE(r);
  return r;
}

/* The edges' cross product (b - a) x (c - a), products exact in double. */
static void arpr__tri_cross(const float *a, const float *b, const float *c, double n[3]) {
  double e1[3], e2[3];
  int k;
  for (k = 0; k < 3; k++) {
    e1[k] = (double)b[k] - (double)a[k];
    e2[k] = (double)c[k] - (double)a[k];
  }
  n[0] = arpr__muld(e1[1], e2[2]) - arpr__muld(e1[2], e2[1]);
  n[1] = arpr__muld(e1[2], e2[0]) - arpr__muld(e1[0], e2[2]);
  n[2] = arpr__muld(e1[0], e2[1]) - arpr__muld(e1[1], e2[0]);
}
/* Zero area in double precision (the cross product n all zero): such a
   triangle is kept but never hit (the same verdict with every compiler
   flag). */
ARPR__INLINE int arpr__cross_zero(const double n[3]) { return n[0] == 0 && n[1] == 0 && n[2] == 0; }
static int arpr__degenerate(const float *a, const float *b, const float *c) {
  double n[3];
  arpr__tri_cross(a, b, c, n);
  return arpr__cross_zero(n);
}

typedef struct arpr__temp {
  arpr__box *refs;  /* the builder's references (arpr__ref_id) */
  uint32_t *ids;    /* after the build: the leaf order, over refs (arpr__leaf_order) */
  arpr__node *nodes;
  arpr__bins *bins;
  float *area;      /* wide trees: per node a leaf's triangles' twice area, then every
                       node's occlusion score (arpr__node_facts); after the nodes' room,
                       in their block (huge pages, few fresh ones) */
} arpr__temp;

static void arpr__temp_free(const arpr_allocator *a, arpr__temp *t) {
  arpr__free(a, t->refs); arpr__free(a, t->nodes); arpr__free(a, t->bins);
}

/* The indices of the built references in leaf order, written over the
   first 4 * m bytes of the references (ids[i] lands in reference i / 8,
   already read), so the leaf order costs no fresh pages. */
static void arpr__leaf_order(arpr__temp *t, uint32_t m) {
  uint32_t i;
  t->ids = (uint32_t *)(void *)t->refs;
  for (i = 0; i < m; i++) t->ids[i] = arpr__ref_id(&t->refs[i]);
}

/* The three vertices of triangle id of (pos, idx). */
ARPR__INLINE void arpr__tri_verts(const float *pos, const uint32_t *idx, uint32_t id, const float **a,
                                  const float **b, const float **c) {
  *a = pos + 3 * (size_t)idx[3 * (size_t)id];
  *b = pos + 3 * (size_t)idx[3 * (size_t)id + 1];
  *c = pos + 3 * (size_t)idx[3 * (size_t)id + 2];
}

/* A reference per triangle: the non-degenerate ones first, in index
   order, then the degenerate ones in index order. A degenerate one stays
   in the tree (a refit may make it real) with an empty box, so it adds
   nothing to any node's bounds. Returns the count of the non-degenerate
   ones. */
static uint32_t arpr__prepare(const float *pos, const uint32_t *idx, uint32_t nt,
                              arpr__temp *t, arpr__extent *ext) {
  static const float none_lo[3] = { FLT_MAX, FLT_MAX, FLT_MAX }, none_hi[3] = { -FLT_MAX, -FLT_MAX, -FLT_MAX };
  uint32_t i, live = 0, back = nt;
  arpr__extent_init(ext);
  for (i = 0; i < nt; i++) {
    const float *a, *b, *c;
    float lo[3], hi[3];
    int k;
    double n[3];
    arpr__tri_verts(pos, idx, i, &a, &b, &c);
    arpr__tri_cross(a, b, c, n);
    if (arpr__cross_zero(n)) { arpr__ref_set(&t->refs[--back], none_lo, none_hi, i); continue; }
    for (k = 0; k < 3; k++) {
      lo[k] = arpr__minf(a[k], arpr__minf(b[k], c[k]));
      hi[k] = arpr__maxf(a[k], arpr__maxf(b[k], c[k]));
    }
    arpr__extent_add(ext, lo, hi);
    arpr__ref_set(&t->refs[live], lo, hi, i);
    /* twice its area, for the wide slots' order (>>occlusion_order); the
       builder reads this lane nowhere else */
    t->refs[live++].hi[3] = (float)sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  for (i = live; i < live + (nt - live) / 2; i++) { /* the degenerate ones back in index order */
    arpr__box x = t->refs[i];
    t->refs[i] = t->refs[nt - 1 - (i - live)];
    t->refs[nt - 1 - (i - live)] = x;
  }
  return live;
}

/* Triangle id of (pos, idx) into T: its vertices, or NaN ones when it is
   degenerate (live 0): no triangle test ever hits NaN vertices (their
   determinant is NaN), in any kernel. */
static void arpr__tri_set(arpr__tri *T, const float *pos, const uint32_t *idx, uint32_t id, int live) {
  const float *a, *b, *c;
  int k;
  arpr__tri_verts(pos, idx, id, &a, &b, &c);
  for (k = 0; k < 3; k++) {
    T->v0[k] = live ? a[k] : NAN;
    T->v1[k] = live ? b[k] : NAN;
    T->v2[k] = live ? c[k] : NAN;
  }
  T->id = id;
}

/* 1 when every extent and coordinate lies within 1e-15..1e15 in magnitude
   (or is 0), so that float areas neither overflow nor lose all precision. */
static int arpr__extent_float(const arpr__extent *x) { return x->amax < 1e15f && x->emin > 1e-15f; }

/* arpr__extent_float over the m references tb (the empty boxes of the
   degenerate ones skipped); the largest |coordinate| in *maxabs (a
   triangle's box holds its vertices' least and largest coordinates, so
   this is the largest |coordinate| of its vertices). */
static int arpr__float_areas(const arpr__box *tb, uint32_t m, float *maxabs) {
  arpr__extent x;
  uint32_t i;
  arpr__extent_init(&x);
  for (i = 0; i < m; i++)
    if (tb[i].lo[0] <= tb[i].hi[0]) arpr__extent_add(&x, tb[i].lo, tb[i].hi);
  *maxabs = x.amax;
  return arpr__extent_float(&x);
}

static size_t arpr__round64(size_t x) { return (x + 63) & ~(size_t)63; }

/* Lane j of the block at dst (count lanes) from record T. */
static void arpr__block_lane(float *dst, uint32_t count, uint32_t j, const arpr__tri *T) {
  int k;
  for (k = 0; k < 3; k++) {
    dst[k * count + j] = T->v0[k];
    dst[(3 + k) * count + j] = T->v1[k];
    dst[(6 + k) * count + j] = T->v2[k];
  }
  memcpy(dst + 9 * count + j, &T->id, sizeof(uint32_t));
}

/* Writes wide node w of the plan into s (S = c->slots floats per plane),
   gives its leaves the blocks from unit *unit on and notes each binary
   leaf's first unit in unit_of (arpr__fill_blocks writes the blocks). */
static void arpr__wide_write(const arpr__collapse *c, uint32_t w, arpr_scene *s, uint32_t *unit, uint32_t *unit_of) {
  int S = (int)c->slots, j, k;
  float *dst = s->wide + (size_t)w * 8 * c->slots;
  for (j = 0; j < S; j++) {
    uint32_t b = c->kid[(size_t)w * c->slots + j], ref = ARPR__EMPTY, cnt = 0;
    if (b == ARPR__EMPTY) {
      for (k = 0; k < 3; k++) { dst[(2 * k) * S + j] = INFINITY; dst[(2 * k + 1) * S + j] = -INFINITY; }
    } else {
      const arpr__node *n = &c->nodes[b];
      for (k = 0; k < 3; k++) { dst[(2 * k) * S + j] = n->lo[k]; dst[(2 * k + 1) * S + j] = n->hi[k]; }
      cnt = arpr__node_count(n);
      ref = cnt ? *unit : c->wid[(size_t)w * c->slots + j];
      if (cnt) {
        unit_of[b] = *unit;
        *unit += cnt;
      }
    }
    memcpy(dst + 6 * S + j, &ref, sizeof ref);
    memcpy(dst + 7 * S + j, &cnt, sizeof cnt);
  }
}

#if defined(__GNUC__) || defined(__clang__)
#define ARPR__PREFETCH(p) __builtin_prefetch(p)
#else
#define ARPR__PREFETCH(p) ((void)(p))
#endif

/* The leaf blocks of the wide tree from the builder's leaf order (ids:
   the first `live` positions are the non-degenerate triangles). Binary
   leaves come in index order, whose positions increase, so the indices
   and vertices of the triangles ahead are prefetched: the leaf order
   jumps about the caller's arrays. tn: the builder's nodes (leaf order
   positions); unit_of: each leaf's first block unit (arpr__wide_write),
   which the scene's binary leaves take (unless it is wide_only). */
static void arpr__fill_blocks(arpr_scene *s, const arpr__node *tn, uint32_t count, const arpr__temp *t, uint32_t m,
                              uint32_t live, const float *pos, const uint32_t *idx, const uint32_t *unit_of) {
  uint32_t b, i;
  for (b = 0; b < count; b++) {
    uint32_t cnt = arpr__node_count(&tn[b]), first = tn[b].first;
    float *dst;
    if (!cnt) continue;
    dst = s->blocks + (size_t)unit_of[b] * ARPR__UNIT;
    if (!s->wide_only) s->nodes[b].first = unit_of[b];
    for (i = 0; i < cnt; i++) {
      uint32_t p = first + i;
      arpr__tri T;
      if (p + 16 < m) ARPR__PREFETCH(idx + 3 * (size_t)t->ids[p + 16]);
      if (p + 8 < m) {
        const uint32_t *q = idx + 3 * (size_t)t->ids[p + 8];
        ARPR__PREFETCH(pos + 3 * (size_t)q[0]);
        ARPR__PREFETCH(pos + 3 * (size_t)q[1]);
        ARPR__PREFETCH(pos + 3 * (size_t)q[2]);
      }
      arpr__tri_set(&T, pos, idx, t->ids[p], p < live);
      arpr__block_lane(dst, cnt, i, &T);
    }
  }
}

/* Copies the build into one 64-byte aligned block: scene, binary nodes
   (wide_only: the root and the empty slot 1), triangle records (binary
   scenes) or wide nodes and leaf blocks, positions (unless shared: share
   bit 0), indices (unless shared: bit 1). The first `live` triangles of
   the leaf order are the non-degenerate ones (arpr__build_tree). */
static arpr_scene *arpr__pack(const arpr_allocator *al, const arpr__builder *b, uint32_t m, uint32_t live,
                              const arpr__temp *t, const arpr__collapse *c, const float *pos,
                              uint32_t nv, const uint32_t *idx, uint32_t nt, int share, int wide_only) {
  int lean = wide_only && c; /* (a binary scene keeps its tree whatever the option) */
  uint32_t kept = lean ? 2 : b->node_count; /* binary nodes in the block */
  size_t o_nodes = arpr__round64(sizeof(arpr_scene));
  size_t wide_bytes = c ? sizeof(float) * 8 * (size_t)c->slots * c->count : 0;
  size_t block_bytes = c ? sizeof(float) * (ARPR__UNIT * c->units + ARPR__W) : 0; /* + the tail loads' floats */
  size_t o_wide = o_nodes + arpr__round64(sizeof(arpr__node) * kept);
  size_t o_blocks = o_wide + arpr__round64(wide_bytes);
  size_t o_tris = o_blocks + arpr__round64(block_bytes);
  size_t o_pos = o_tris + (c ? 0 : arpr__round64(sizeof(arpr__tri) * (size_t)m)); /* records: binary scenes only */
  size_t o_idx = o_pos + ((share & 1) ? 0 : arpr__round64(sizeof(float) * 3 * (size_t)nv));
  size_t total = o_idx + ((share & 2) ? 0 : sizeof(uint32_t) * 3 * (size_t)nt) + 64;
  char *raw = (char *)arpr__alloc(al, total), *base;
  arpr_scene *s;
  uint32_t i;
  if (!raw) return NULL;
  base = raw + ((64 - ((size_t)raw & 63)) & 63); /* child pairs share a cache line */
  s = (arpr_scene *)(void *)base;
  memset(s, 0, sizeof(*s));
  s->alloc = *al;
  s->info.bytes = total;
  s->nodes = (arpr__node *)(void *)(base + o_nodes);
  s->tris = c ? NULL : (arpr__tri *)(void *)(base + o_tris);
  s->own_positions = (share & 1) ? NULL : (float *)(void *)(base + o_pos);
  s->positions = (share & 1) ? pos : s->own_positions;
  s->indices = (share & 2) ? idx : (const uint32_t *)(void *)(base + o_idx);
  s->vertex_count = nv;
  s->tri_count = m;
  s->info.wide_bytes = wide_bytes + block_bytes;
  memcpy(s->nodes, t->nodes, sizeof(arpr__node) * kept);
  s->wide_only = lean;
  if (!(share & 1)) memcpy(s->own_positions, pos, sizeof(float) * 3 * (size_t)nv);
  if (!(share & 2)) memcpy(base + o_idx, idx, sizeof(uint32_t) * 3 * (size_t)nt);
  for (i = 0; !c && i < m; i++) arpr__tri_set(&s->tris[i], pos, idx, t->ids[i], i < live);
  if (c) {
    /* the leaves' first units where the slots' scores were (the plan has
       read them): a binary node each */
    uint32_t unit = 0, *unit_of = (uint32_t *)(void *)t->area;
    s->wide = (float *)(void *)(base + o_wide);
    s->blocks = (float *)(void *)(base + o_blocks);
    s->block_units = c->units;
    memset(s->blocks + ARPR__UNIT * c->units, 0, sizeof(float) * ARPR__W);
    s->wide_count = c->count;
    s->wide_slots = c->slots;
    for (i = 0; i < c->count; i++) arpr__wide_write(c, i, s, &unit, unit_of);
    arpr__fill_blocks(s, t->nodes, b->node_count, t, m, live, pos, idx, unit_of);
  }
  s->block = raw;
  return s;
}

/* The info fields that follow from the tree and the triangles (creation
   and refit): bounds (0 when nothing can be hit), SAH cost, and maxabs
   (the largest |coordinate| of a non-degenerate triangle, which both
   take in their pass over the triangles). */
static void arpr__fill_geometry(arpr_scene *s, uint32_t live, float maxabs) {
  arpr_scene_info *in = &s->info;
  int k;
  in->degenerate_count = in->triangle_count - live;
  if (!s->wide_only) in->sah_cost = arpr__sah_cost(s->nodes, in->node_count + 1); /* wide_only: the build's */
  for (k = 0; k < 3; k++) {
    in->bounds_min[k] = live ? s->nodes[0].lo[k] : 0;
    in->bounds_max[k] = live ? s->nodes[0].hi[k] : 0;
  }
  s->maxabs = maxabs;
}

static void arpr__fill_info(arpr_scene *s, const arpr__builder *b, uint32_t nt, uint32_t live,
                            const arpr_scene_options *o, double seconds, float maxabs) {
  arpr_scene_info *in = &s->info;
  in->triangle_count = nt;
  in->node_count = b->node_count - 1; /* without the empty slot 1 */
  in->leaf_count = b->leaf_count;
  in->max_depth = b->max_depth;
  in->max_leaf_size = b->max_leaf;
  in->build_seconds = seconds;
  in->bytes_per_triangle = (double)in->bytes / (double)nt;
  in->bins = b->bins;
  in->leaf_max = b->leaf_max;
  in->branching = s->wide ? arpr__branching(o) : 2;
  in->wide_node_count = s->wide_count;
  arpr__fill_geometry(s, live, maxabs);
  s->triangle_test = o ? (int)o->triangle_test : 0;
  s->box_test = o ? (int)o->box_test : 0;
  s->cull_back = o ? o->cull_back != 0 : 0;
  s->filter = o ? o->filter : NULL;
  s->filter_user = o ? o->filter_user : NULL;
}

ARPR__DEF arpr_status arpr_scene_create(arpr_scene **out, const float *pos, uint32_t nv,
                                        const uint32_t *idx, uint32_t nt,
                                        const arpr_scene_options *o) {
  arpr_allocator al;
  arpr__temp t;
  arpr__builder b;
  arpr__collapse plan;
  arpr__extent ext;
  arpr_status st;
  uint32_t m = nt, live;
  int wide = arpr__branching(o) != 2;
  float maxabs;
  double t0 = arpr__now();
  if (!out) return ARPR_ERR_NULL;
  *out = NULL;
  if ((st = arpr__check_options(o)) != ARPR_OK) return st;
  if ((st = arpr__check_input(pos, nv, idx, nt)) != ARPR_OK) return st;
  memset(&al, 0, sizeof(al));
  if (o) al = o->allocator;
  memset(&t, 0, sizeof(t));
  t.refs = (arpr__box *)arpr__alloc_temp(&al, sizeof(arpr__box) * (size_t)nt);
  t.nodes = (arpr__node *)arpr__alloc_temp(&al, (sizeof(arpr__node) + (wide ? sizeof(float) : 0)) * 2 * (size_t)nt);
  t.bins = (arpr__bins *)arpr__alloc(&al, sizeof(arpr__bins));
  if (!t.refs || !t.nodes || !t.bins) {
    arpr__temp_free(&al, &t);
    return ARPR_ERR_OUT_OF_MEMORY;
  }
  live = arpr__prepare(pos, idx, nt, &t, &ext);
  if (!arpr__extent_ok(&ext, live)) {
    arpr__temp_free(&al, &t);
    return ARPR_ERR_RANGE;
  }
  memset(&b, 0, sizeof(b));
  b.refs = t.refs; b.nodes = t.nodes; b.bs = t.bins;
  b.block_shift = (wide && ARPR__QL == 4) ? 2 : 0; /* (a scalar back end tests a triangle at a time) */
  if (wide) t.area = b.leaf_area = (float *)(void *)(t.nodes + 2 * (size_t)nt);
  b.bins = (o && o->bins) ? o->bins : ARPR_BVH_BINS;
  b.leaf_max = (o && o->leaf_max) ? o->leaf_max : ARPR_LEAF_MAX;
  b.in_float = arpr__extent_float(&ext);
  maxabs = ext.amax;
  b.node_count = 2; /* slot 1 stays empty: child pairs start at even slots */
  if (m) arpr__build_tree(&b, m, live);
  else memset(t.nodes, 0, sizeof(arpr__node));
  memset(&t.nodes[1], 0, sizeof(arpr__node));
  /* the references' bounds are not read from here on: the leaf order
     takes their first 4 * m bytes, the plan what follows */
  arpr__leaf_order(&t, m);
  {
    size_t off = arpr__round64(sizeof(uint32_t) * (size_t)nt), all = sizeof(arpr__box) * (size_t)nt;
    st = arpr__plan_wide(&al, &b, m, o, (char *)t.refs + off, all > off ? all - off : 0, t.area, &plan);
  }
  if (st == ARPR_OK)
    *out = arpr__pack(&al, &b, m, live, &t, plan.kid ? &plan : NULL, pos, nv, idx, nt,
                      (o && o->share_positions) | ((o && o->share_indices) << 1), o && o->wide_only);
  if (*out && (*out)->wide_only) (*out)->info.sah_cost = arpr__sah_cost(t.nodes, b.node_count); /* from the build's */
  arpr__plan_free(&al, &plan);
  arpr__temp_free(&al, &t);
  if (st != ARPR_OK) return st;
  if (!*out) return ARPR_ERR_OUT_OF_MEMORY;
  arpr__fill_info(*out, &b, nt, live, o, arpr__now() - t0, maxabs);
  (*out)->info.build_seconds = arpr__now() - t0;
  return ARPR_OK;
}

/* >>refit: new vertex positions, the same tree -------------------------------- */
/* The positions are checked first (nothing changes on an error); then the
   triangle records are rewritten from them (NaN vertices for the ones that
   are degenerate now, real ones for those no longer degenerate: every
   triangle has its place in the tree since creation), the binary boxes are
   recomputed bottom-up (children come after their parent), then the wide
   nodes' child boxes and leaf blocks the same way, and last the info fields
   and maxabs that follow from the triangles. Every box is the union of its
   triangles' boxes, as a fresh build's, so the answers are a fresh
   build's: they depend on the triangles and rays only (section 7). */

/* ARPR_OK when pos can replace the scene's positions (arpr__check_input's
   rules, the extent rule of section 10 over the non-degenerate triangles). */
static arpr_status arpr__refit_check(const arpr_scene *s, const float *pos) {
  float lo[3] = { FLT_MAX, FLT_MAX, FLT_MAX }, hi[3] = { -FLT_MAX, -FLT_MAX, -FLT_MAX };
  uint32_t t, live = 0;
  int k;
  arpr_status st = arpr__check_coords(pos, (size_t)s->vertex_count * 3);
  if (st != ARPR_OK) return st;
  for (t = 0; t < s->info.triangle_count; t++) {
    const float *a, *b, *c;
    arpr__tri_verts(pos, s->indices, t, &a, &b, &c);
    if (arpr__degenerate(a, b, c)) continue;
    live++;
    for (k = 0; k < 3; k++) {
      lo[k] = arpr__minf(lo[k], arpr__minf(a[k], arpr__minf(b[k], c[k])));
      hi[k] = arpr__maxf(hi[k], arpr__maxf(a[k], arpr__maxf(b[k], c[k])));
    }
  }
  if (live && !(hi[0] - lo[0] >= ARPR__EXTENT_MIN || hi[1] - lo[1] >= ARPR__EXTENT_MIN ||
                hi[2] - lo[2] >= ARPR__EXTENT_MIN))
    return ARPR_ERR_RANGE;
  return ARPR_OK;
}

/* lo..hi grows to hold the vertex (x, y, z); a NaN one (degenerate
   triangle) adds nothing: the NaN is arpr__minf's first operand. */
ARPR__INLINE void arpr__grow_vertex(float *lo, float *hi, float x, float y, float z) {
  lo[0] = arpr__minf(x, lo[0]); lo[1] = arpr__minf(y, lo[1]); lo[2] = arpr__minf(z, lo[2]);
  hi[0] = arpr__maxf(x, hi[0]); hi[1] = arpr__maxf(y, hi[1]); hi[2] = arpr__maxf(z, hi[2]);
}

/* lo..hi grows to hold the box clo..chi (an empty one adds nothing). */
ARPR__INLINE void arpr__grow_box(float *lo, float *hi, float clo0, float clo1, float clo2, float chi0, float chi1,
                                 float chi2) {
  lo[0] = arpr__minf(clo0, lo[0]); lo[1] = arpr__minf(clo1, lo[1]); lo[2] = arpr__minf(clo2, lo[2]);
  hi[0] = arpr__maxf(chi0, hi[0]); hi[1] = arpr__maxf(chi1, hi[1]); hi[2] = arpr__maxf(chi2, hi[2]);
}

/* Record T of triangle id from the scene's positions now (NaN vertices
   when it is degenerate, as at creation); 1 when it is not degenerate. */
static int arpr__tri_refit(const arpr_scene *s, uint32_t id, arpr__tri *T) {
  const float *a, *b, *c;
  int ok;
  arpr__tri_verts(s->positions, s->indices, id, &a, &b, &c);
  ok = !arpr__degenerate(a, b, c);
  arpr__tri_set(T, s->positions, s->indices, id, ok);
  return ok;
}

/* m grows to the largest |coordinate| of T (a NaN vertex of a degenerate
   triangle adds nothing: arpr__maxf's second operand wins). */
ARPR__INLINE void arpr__grow_maxabs(float *m, const arpr__tri *T) {
  int k;
  for (k = 0; k < 3; k++) {
    *m = arpr__maxf(arpr__absf(T->v0[k]), *m);
    *m = arpr__maxf(arpr__absf(T->v1[k]), *m);
    *m = arpr__maxf(arpr__absf(T->v2[k]), *m);
  }
}

/* The triangle records from the positions; returns the non-degenerate
   count, and their largest |coordinate| in *m. */
static uint32_t arpr__refit_tris(arpr_scene *s, float *m) {
  uint32_t i, live = 0;
  for (i = 0; i < s->tri_count; i++) {
    live += (uint32_t)arpr__tri_refit(s, s->tris[i].id, &s->tris[i]);
    arpr__grow_maxabs(m, &s->tris[i]);
  }
  return live;
}

/* The binary boxes, bottom-up (slot 1 stays the empty pair filler). */
static void arpr__refit_binary(arpr_scene *s) {
  uint32_t i = s->info.node_count + 1, j;
  while (i-- > 0) {
    arpr__node *n = &s->nodes[i];
    int k;
    if (i == 1) continue;
    for (k = 0; k < 3; k++) { n->lo[k] = FLT_MAX; n->hi[k] = -FLT_MAX; }
    if (arpr__node_count(n)) {
      for (j = 0; j < arpr__node_count(n); j++) {
        arpr__tri tmp;
        const arpr__tri *T = arpr__leaf_tri(s, n->first, arpr__node_count(n), j, &tmp);
        arpr__grow_vertex(n->lo, n->hi, T->v0[0], T->v0[1], T->v0[2]);
        arpr__grow_vertex(n->lo, n->hi, T->v1[0], T->v1[1], T->v1[2]);
        arpr__grow_vertex(n->lo, n->hi, T->v2[0], T->v2[1], T->v2[2]);
      }
      continue;
    }
    for (j = 0; j < 2; j++) {
      const arpr__node *c = &s->nodes[n->first + j];
      arpr__grow_box(n->lo, n->hi, c->lo[0], c->lo[1], c->lo[2], c->hi[0], c->hi[1], c->hi[2]);
    }
  }
}

/* Leaf block (ref, count) rewritten from the positions (its triangle ids
   stay; a triangle that became degenerate gets NaN vertices, as at
   creation); its box into lo..hi; returns its non-degenerate count. */
static uint32_t arpr__refit_block(arpr_scene *s, uint32_t ref, uint32_t count, float *lo, float *hi, float *m) {
  float *b = s->blocks + (size_t)ref * ARPR__UNIT;
  uint32_t j, live = 0;
  for (j = 0; j < count; j++) {
    arpr__tri T;
    live += (uint32_t)arpr__tri_refit(s, arpr__block_id(b, count, j), &T);
    arpr__block_lane(b, count, j, &T);
    arpr__grow_maxabs(m, &T);
    arpr__grow_vertex(lo, hi, T.v0[0], T.v0[1], T.v0[2]);
    arpr__grow_vertex(lo, hi, T.v1[0], T.v1[1], T.v1[2]);
    arpr__grow_vertex(lo, hi, T.v2[0], T.v2[1], T.v2[2]);
  }
  return live;
}

/* The box of all used slots of wide node w into lo..hi. */
static void arpr__wide_union(const arpr_scene *s, uint32_t w, float *lo, float *hi) {
  int S = (int)s->wide_slots, j;
  const float *nd = arpr__wnode(s, w);
  for (j = 0; j < S; j++) {
    if (arpr__wchild(nd, j, S) == ARPR__EMPTY) continue;
    arpr__grow_box(lo, hi, nd[j], nd[2 * S + j], nd[4 * S + j], nd[S + j], nd[3 * S + j], nd[5 * S + j]);
  }
}

/* The wide nodes' leaf blocks and child boxes, bottom-up; returns the
   non-degenerate count, and their largest |coordinate| in *m. */
static uint32_t arpr__refit_wide(arpr_scene *s, float *m) {
  int S = (int)s->wide_slots, j, k;
  uint32_t w = s->wide_count, live = 0;
  while (w-- > 0) {
    float *nd = s->wide + (size_t)w * 8 * (size_t)S;
    for (j = 0; j < S; j++) {
      uint32_t ref = arpr__wchild(nd, j, S), cnt = arpr__wcount(nd, j, S);
      float lo[3] = { FLT_MAX, FLT_MAX, FLT_MAX }, hi[3] = { -FLT_MAX, -FLT_MAX, -FLT_MAX };
      if (ref == ARPR__EMPTY) continue;
      if (cnt) live += arpr__refit_block(s, ref, cnt, lo, hi, m);
      else arpr__wide_union(s, ref, lo, hi);
      for (k = 0; k < 3; k++) { nd[(2 * k) * S + j] = lo[k]; nd[(2 * k + 1) * S + j] = hi[k]; }
    }
  }
  return live;
}

/* The triangles first (records, or the blocks with the wide boxes, and
   the largest |coordinate| with them), then the binary boxes from them;
   allocates nothing. The largest |coordinate| was a pass of its own
   over the leaves: 5.5 of the 30.5 ms a refit of Conference took (331k
   triangles, gcc -O2, SSE; 26.3 ms with it in the triangles' pass). The
   binary boxes take 8 ms of it; reading their leaves' blocks in place
   instead of through arpr__leaf_tri saved nothing. */
ARPR__DEF arpr_status arpr_scene_refit(arpr_scene *s, const float *positions) {
  uint32_t live;
  float m = 0;
  arpr_status st;
  if (!s || !positions) return ARPR_ERR_NULL;
  if (s->inst) return ARPR_ERR_KIND; /* instance scenes: arpr_scene_update_instances */
  if ((st = arpr__refit_check(s, positions)) != ARPR_OK) return st;
  if (s->own_positions) {
    if (positions != s->own_positions)
      memcpy(s->own_positions, positions, sizeof(float) * 3 * (size_t)s->vertex_count);
  } else s->positions = positions;
  live = s->wide ? arpr__refit_wide(s, &m) : arpr__refit_tris(s, &m);
  if (!s->wide_only) arpr__refit_binary(s);
  else { /* the binary root only: the union of the wide root's slots */
    arpr__node *root = &s->nodes[0];
    int k;
    for (k = 0; k < 3; k++) { root->lo[k] = FLT_MAX; root->hi[k] = -FLT_MAX; }
    arpr__wide_union(s, 0, root->lo, root->hi);
  }
  arpr__fill_geometry(s, live, m);
  return ARPR_OK;
}
/* >>instances: two-level scenes, their instances and top-level tree ------- */
/* An instance scene owns one block: the scene record, the top-level binary
   tree (the SAH builder's, over the instances' world boxes, leaves of
   leaf_max instances, default 1), the instances (arpr__inst: the inverse
   transform in double, the world box, its growth) and the leaf order.
   Exactness (the rule every path of >>inst_trace follows, so that they give
   the same bits by construction):
   - one function, arpr__inst_xform, turns a world ray into an instance's
     object space (in double, rounded to float once; never inlined, so no
     call site can contract it differently); the instance's scene is then
     traced by the plain kernels with tmax = the best t so far;
   - an instance is tried for a ray exactly when its mask passes and the
     ray's segment [tmin, tmax] (the caller's tmax, not the best so far)
     crosses its world box grown by g1 + g2 * |origin| (arpr__inst_box, in
     double): a predicate of the ray and the instance alone, monotone in the
     box, so the tree (node boxes hold their children's, node growths the
     largest below) reaches the same instances in any order. The growth
     covers the rounding of the transform (relative 2^-24 per rounding,
     times the condition number k = ||A||*||A^-1||) and the kernels' own
     error (a few ulps): g2 = 2^-17 k, g1 = 2^-17 k (|world box| + |b| +
     ||A|| |scene|), about 8 times what the analysis needs, so no instance
     that holds a hit is ever skipped;
   - the closest hit is the least (t, instance position, tri): inside an
     instance the kernels give the least (t, tri) with t <= tmax, and a hit
     of a later-tried instance at an equal t wins only from a higher
     position (arpr__inst_wins). Occlusion: any hit. */
typedef struct arpr__inst {
  const arpr_scene *scene;
  double inv[12];      /* object = inv * (world, 1), row-major 3x4 */
  double grow[2];      /* g1, g2: the world box grows by g1 + g2 * |origin| */
  float lo[3], hi[3];  /* world box of the scene's root box, rounded outwards */
  uint32_t mask, id;
  int flip;            /* determinant < 0 (mirrored) */
  int live;            /* the scene has a non-degenerate triangle */
} arpr__inst;

#define ARPR__INST_KAPPA 1048576.0 /* 2^20: largest condition number */
#define ARPR__INST_GROW 7.62939453125e-06 /* 2^-17 */

/* x rounded to a float no greater (up = 0) or no less (up = 1) than x. */
static float arpr__round_out(double x, int up) {
  float f = (float)x;
  if (up && (double)f < x) f = nextafterf(f, INFINITY);
  if (!up && (double)f > x) f = nextafterf(f, -INFINITY);
  return f;
}

/* (a0*b0 + a1*b1) + a2*b2 in double, unfused */
ARPR__INLINE double arpr__dot3d(double a0, double a1, double a2, double b0, double b1, double b2) {
  return (arpr__muld(a0, b0) + arpr__muld(a1, b1)) + arpr__muld(a2, b2);
}

/* a[i]*a[j] - a[k]*a[l], unfused (every double product of the instance
   code goes through arpr__muld: -ffp-contract/-mfma must not change the
   object-space ray, hence the answers). */
ARPR__INLINE double arpr__cof(const double *a, int i, int j, int k, int l) {
  return arpr__muld(a[i], a[j]) - arpr__muld(a[k], a[l]);
}

/* The inverse of the 3x3 part a (row-major) by its adjugate; 0 when it is
   singular or not finite. */
static int arpr__inv3(const double a[9], double inv[9]) {
  double c0 = arpr__cof(a, 4, 8, 5, 7), c1 = arpr__cof(a, 5, 6, 3, 8), c2 = arpr__cof(a, 3, 7, 4, 6);
  double det = (arpr__muld(a[0], c0) + arpr__muld(a[1], c1)) + arpr__muld(a[2], c2);
  int k;
  if (!(det != 0) || det - det != 0) return 0;
  inv[0] = c0 / det; inv[1] = arpr__cof(a, 2, 7, 1, 8) / det; inv[2] = arpr__cof(a, 1, 5, 2, 4) / det;
  inv[3] = c1 / det; inv[4] = arpr__cof(a, 0, 8, 2, 6) / det; inv[5] = arpr__cof(a, 2, 3, 0, 5) / det;
  inv[6] = c2 / det; inv[7] = arpr__cof(a, 1, 6, 0, 7) / det; inv[8] = arpr__cof(a, 0, 4, 1, 3) / det;
  for (k = 0; k < 9; k++)
    if (inv[k] - inv[k] != 0) return 0;
  return 1;
}

/* Largest row sum of |a| (3x3): the infinity norm. */
static double arpr__norm3(const double a[9]) {
  double m = 0;
  int r;
  for (r = 0; r < 3; r++) {
    double s = fabs(a[3 * r]) + fabs(a[3 * r + 1]) + fabs(a[3 * r + 2]);
    m = s > m ? s : m;
  }
  return m;
}

/* The world box of the scene's root box under M (exact interval product in
   double, rounded outwards) and its growth; ARPR_ERR_RANGE when not finite. */
static arpr_status arpr__inst_box_of(arpr__inst *I, const float *M, const double a[9], double kappa) {
  const float *lo = I->scene->nodes[0].lo, *hi = I->scene->nodes[0].hi;
  double w = 0, bmag = 0;
  int r, c;
  for (r = 0; r < 3; r++) {
    double l = M[4 * r + 3], h = M[4 * r + 3];
    for (c = 0; c < 3; c++) {
      double x = arpr__muld(a[3 * r + c], lo[c]), y = arpr__muld(a[3 * r + c], hi[c]);
      l += x < y ? x : y;
      h += x < y ? y : x;
    }
    I->lo[r] = arpr__round_out(l, 0);
    I->hi[r] = arpr__round_out(h, 1);
    if (!arpr__finitef(I->lo[r]) || !arpr__finitef(I->hi[r])) return ARPR_ERR_RANGE;
    w = arpr__maxf(w, arpr__maxf(arpr__absf(I->lo[r]), arpr__absf(I->hi[r])));
    bmag = fabs((double)M[4 * r + 3]) > bmag ? fabs((double)M[4 * r + 3]) : bmag;
  }
  I->grow[0] = arpr__muld(arpr__muld(ARPR__INST_GROW, kappa), (w + bmag) + arpr__muld(arpr__norm3(a), I->scene->maxabs));
  I->grow[1] = arpr__muld(ARPR__INST_GROW, kappa);
  return ARPR_OK;
}

/* Checks one caller instance and derives its record. */
static arpr_status arpr__inst_prepare(const arpr_instance *in, arpr__inst *I) {
  const float *M = in->transform;
  double a[9], inv[9], kappa;
  int r, c;
  memset(I, 0, sizeof(*I));
  if (!in->scene) return ARPR_ERR_NULL;
  if (in->scene->inst) return ARPR_ERR_NESTED;
  for (r = 0; r < 12; r++)
    if (!arpr__finitef(M[r])) return ARPR_ERR_TRANSFORM;
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++) a[3 * r + c] = M[4 * r + c];
  if (!arpr__inv3(a, inv)) return ARPR_ERR_TRANSFORM;
  kappa = arpr__muld(arpr__norm3(a), arpr__norm3(inv));
  if (!(kappa <= ARPR__INST_KAPPA)) return ARPR_ERR_TRANSFORM;
  for (r = 0; r < 3; r++) {
    for (c = 0; c < 3; c++) I->inv[4 * r + c] = inv[3 * r + c];
    I->inv[4 * r + 3] = -((arpr__muld(inv[3 * r], M[3]) + arpr__muld(inv[3 * r + 1], M[7])) + arpr__muld(inv[3 * r + 2], M[11]));
  }
  I->scene = in->scene;
  I->mask = in->mask;
  I->id = in->id;
  I->flip = (arpr__muld(a[0], arpr__cof(a, 4, 8, 5, 7)) + arpr__muld(a[1], arpr__cof(a, 5, 6, 3, 8))) +
            arpr__muld(a[2], arpr__cof(a, 3, 7, 4, 6)) < 0;
  /* live: some triangle can be hit (all-degenerate scenes have empty boxes) */
  I->live = in->scene->info.degenerate_count < in->scene->info.triangle_count;
  return I->live ? arpr__inst_box_of(I, M, a, kappa) : ARPR_OK;
}

/* Checks and derives all instances into recs[count]. */
static arpr_status arpr__inst_prepare_all(const arpr_instance *in, uint32_t count, arpr__inst *recs) {
  uint32_t i;
  arpr_status st;
  for (i = 0; i < count; i++)
    if ((st = arpr__inst_prepare(&in[i], &recs[i])) != ARPR_OK) return st;
  return ARPR_OK;
}

/* The top level, built into temporaries: nodes, their growths, leaf order. */
typedef struct arpr__itree {
  arpr__temp t;
  double *grow;
  uint32_t *order, *live; /* live: position of each built (live) instance */
  arpr__builder b;
} arpr__itree;

static void arpr__itree_free(const arpr_allocator *al, arpr__itree *x) {
  arpr__temp_free(al, &x->t);
  arpr__free(al, x->grow);
  arpr__free(al, x->order);
  arpr__free(al, x->live);
}

/* Growth of node i: the largest of its instances' or of its children's
   (children come after their parents: filled from the back). */
static void arpr__itree_grow(arpr__itree *x, const arpr__inst *recs) {
  uint32_t i = x->b.node_count, j;
  while (i-- > 0) {
    const arpr__node *n = &x->t.nodes[i];
    double *g = x->grow + 2 * (size_t)i;
    uint32_t c = arpr__node_count(n);
    g[0] = g[1] = 0;
    if (i == 1) continue;
    for (j = 0; j < c; j++) {
      const double *e = recs[x->order[n->first + j]].grow;
      g[0] = e[0] > g[0] ? e[0] : g[0]; g[1] = e[1] > g[1] ? e[1] : g[1];
    }
    for (j = 0; c == 0 && j < 2; j++) {
      const double *e = x->grow + 2 * (size_t)(n->first + j);
      g[0] = e[0] > g[0] ? e[0] : g[0]; g[1] = e[1] > g[1] ? e[1] : g[1];
    }
  }
}

/* SAH build over the live instances' world boxes. */
static arpr_status arpr__itree_build(const arpr_allocator *al, const arpr__inst *recs, uint32_t count,
                                     const arpr_scene_options *o, arpr__itree *x) {
  uint32_t i, m = 0, n = count ? count : 1;
  float maxabs; /* not needed here */
  memset(x, 0, sizeof(*x));
  x->t.refs = (arpr__box *)arpr__alloc(al, sizeof(arpr__box) * (size_t)n);
  x->live = (uint32_t *)arpr__alloc(al, sizeof(uint32_t) * (size_t)n);
  x->t.nodes = (arpr__node *)arpr__alloc(al, sizeof(arpr__node) * (2 * (size_t)n + 2));
  x->t.bins = (arpr__bins *)arpr__alloc(al, sizeof(arpr__bins));
  x->grow = (double *)arpr__alloc(al, sizeof(double) * 2 * (2 * (size_t)n + 2));
  x->order = (uint32_t *)arpr__alloc(al, sizeof(uint32_t) * (size_t)n);
  if (!x->t.refs || !x->live || !x->t.nodes || !x->t.bins || !x->grow || !x->order)
    return ARPR_ERR_OUT_OF_MEMORY;
  for (i = 0; i < count; i++) {
    if (!recs[i].live) continue;
    arpr__ref_set(&x->t.refs[m], recs[i].lo, recs[i].hi, m);
    x->live[m++] = i;
  }
  x->b.refs = x->t.refs; x->b.nodes = x->t.nodes; x->b.bs = x->t.bins;
  x->b.bins = (o && o->bins) ? o->bins : ARPR_BVH_BINS;
  x->b.leaf_max = (o && o->leaf_max) ? o->leaf_max : 1;
  x->b.in_float = arpr__float_areas(x->t.refs, m, &maxabs);
  x->b.node_count = 2;
  memset(x->t.nodes, 0, 2 * sizeof(arpr__node));
  if (m) {
    arpr__box box, cb;
    arpr__range_bounds(&x->b, 0, m, &box, &cb);
    arpr__build_node(&x->b, 0, 0, m, 0, &box, &cb);
  }
  for (i = 0; i < m; i++) x->order[i] = x->live[arpr__ref_id(&x->t.refs[i])];
  x->b.leaf_count += m == 0; /* an empty tree: one empty leaf */
  arpr__itree_grow(x, recs);
  return ARPR_OK;
}

/* Bytes of an instance scene's block for count instances (offsets out). */
static size_t arpr__inst_layout(uint32_t count, size_t off[4]) {
  size_t nn = 2 * (size_t)count + 2;
  off[0] = arpr__round64(sizeof(arpr_scene));                        /* nodes */
  off[1] = off[0] + arpr__round64(sizeof(arpr__node) * nn);          /* instances */
  off[2] = off[1] + arpr__round64(sizeof(arpr__inst) * (size_t)count); /* growths */
  off[3] = off[2] + arpr__round64(sizeof(double) * 2 * nn);          /* leaf order */
  return off[3] + sizeof(uint32_t) * (size_t)count + 64;
}

/* The built top level and the instances into scene s; its info. */
static void arpr__inst_commit(arpr_scene *s, const arpr__inst *recs, const arpr__itree *x, double seconds) {
  arpr_scene_info *in = &s->info;
  uint32_t i;
  int k;
  uint64_t tris = 0, degen = 0;
  memcpy(s->nodes, x->t.nodes, sizeof(arpr__node) * x->b.node_count);
  memcpy(s->inst, recs, sizeof(arpr__inst) * s->inst_count);
  memcpy(s->inst_grow, x->grow, sizeof(double) * 2 * x->b.node_count);
  memcpy(s->inst_ids, x->order, sizeof(uint32_t) * s->inst_count);
  s->inst_live = 0;
  for (i = 0; i < s->inst_count; i++) {
    s->inst_live += (uint32_t)recs[i].live;
    tris += recs[i].scene->info.triangle_count;
    degen += recs[i].scene->info.degenerate_count;
  }
  in->triangle_count = tris > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)tris;
  in->degenerate_count = degen > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)degen;
  in->node_count = x->b.node_count - 1;
  in->leaf_count = x->b.leaf_count;
  in->max_depth = x->b.max_depth;
  in->max_leaf_size = x->b.max_leaf;
  in->build_seconds = seconds;
  in->sah_cost = s->inst_live ? arpr__sah_cost(s->nodes, x->b.node_count) : 0;
  in->bytes_per_triangle = in->triangle_count ? (double)in->bytes / (double)in->triangle_count : 0;
  in->bins = x->b.bins;
  in->leaf_max = x->b.leaf_max;
  in->branching = 2;
  in->wide_node_count = 0;
  in->wide_bytes = 0;
  for (k = 0; k < 3; k++) {
    in->bounds_min[k] = s->inst_live ? s->nodes[0].lo[k] : 0;
    in->bounds_max[k] = s->inst_live ? s->nodes[0].hi[k] : 0;
  }
}

/* Checks the arguments, derives the records and builds the top level. */
static arpr_status arpr__inst_plan(const arpr_allocator *al, const arpr_instance *instances, uint32_t count,
                                   const arpr_scene_options *o, arpr__inst **recs, arpr__itree *x) {
  arpr_status st;
  memset(x, 0, sizeof(*x));
  *recs = NULL;
  if (count == 0) return ARPR_ERR_EMPTY;
  if (!instances) return ARPR_ERR_NULL;
  if (count > 0x7fffffffu) return ARPR_ERR_TOO_LARGE;
  if ((double)count * 1024.0 > (double)(size_t)-1) return ARPR_ERR_TOO_LARGE; /* 32-bit size_t */
  *recs = (arpr__inst *)arpr__alloc(al, sizeof(arpr__inst) * (size_t)count);
  if (!*recs) return ARPR_ERR_OUT_OF_MEMORY;
  if ((st = arpr__inst_prepare_all(instances, count, *recs)) != ARPR_OK) return st;
  return arpr__itree_build(al, *recs, count, o, x);
}

ARPR__DEF arpr_status arpr_scene_create_instances(arpr_scene **out, const arpr_instance *instances,
                                                  uint32_t count, const arpr_scene_options *o) {
  arpr_allocator al;
  arpr__inst *recs;
  arpr__itree x;
  arpr_status st;
  size_t off[4], total;
  double t0 = arpr__now();
  char *raw, *base;
  arpr_scene *s;
  if (!out) return ARPR_ERR_NULL;
  *out = NULL;
  if ((st = arpr__check_options(o)) != ARPR_OK) return st;
  /* culling and filters belong to the instances' scenes (their triangles) */
  if (o && (o->cull_back || o->filter)) return ARPR_ERR_BAD_OPTION;
  memset(&al, 0, sizeof(al));
  if (o) al = o->allocator;
  st = arpr__inst_plan(&al, instances, count, o, &recs, &x);
  total = arpr__inst_layout(count, off);
  raw = st == ARPR_OK ? (char *)arpr__alloc(&al, total) : NULL;
  if (st == ARPR_OK && !raw) st = ARPR_ERR_OUT_OF_MEMORY;
  if (st == ARPR_OK) {
    base = raw + ((64 - ((size_t)raw & 63)) & 63);
    s = (arpr_scene *)(void *)base;
    memset(s, 0, sizeof(*s));
    s->alloc = al;
    s->block = raw;
    s->nodes = (arpr__node *)(void *)(base + off[0]);
    s->inst = (arpr__inst *)(void *)(base + off[1]);
    s->inst_grow = (double *)(void *)(base + off[2]);
    s->inst_ids = (uint32_t *)(void *)(base + off[3]);
    s->inst_count = count;
    s->info.bytes = total;
    arpr__inst_commit(s, recs, &x, arpr__now() - t0);
    *out = s;
  }
  arpr__free(&al, recs);
  arpr__itree_free(&al, &x);
  return st;
}

ARPR__DEF arpr_status arpr_scene_update_instances(arpr_scene *s, const arpr_instance *instances, uint32_t count) {
  arpr__inst *recs;
  arpr__itree x;
  arpr_scene_options o;
  arpr_status st;
  double t0 = arpr__now();
  if (!s) return ARPR_ERR_NULL;
  if (!s->inst) return ARPR_ERR_KIND;
  if (count != s->inst_count) return ARPR_ERR_BAD_OPTION;
  memset(&o, 0, sizeof(o));
  o.bins = s->info.bins;
  o.leaf_max = s->info.leaf_max;
  st = arpr__inst_plan(&s->alloc, instances, count, &o, &recs, &x);
  if (st == ARPR_OK) arpr__inst_commit(s, recs, &x, arpr__now() - t0);
  arpr__free(&s->alloc, recs);
  arpr__itree_free(&s->alloc, &x);
  return st;
}

ARPR__DEF void arpr_scene_destroy(arpr_scene *s) {
  arpr_allocator al;
  if (!s) return;
  al = s->alloc;
  arpr__free(&al, s->block);
}

ARPR__DEF arpr_status arpr_scene_get_info(const arpr_scene *s, arpr_scene_info *info) {
  if (!s || !info) return ARPR_ERR_NULL;
  *info = s->info;
  return ARPR_OK;
}

ARPR__DEF arpr_status arpr_scene_get_triangle(const arpr_scene *s, uint32_t id, float v0[3],
                                              float v1[3], float v2[3]) {
  int k;
  if (!s || !v0 || !v1 || !v2) return ARPR_ERR_NULL;
  if (s->inst) return ARPR_ERR_KIND;
  if (id >= s->info.triangle_count) return ARPR_ERR_INDEX_RANGE;
  for (k = 0; k < 3; k++) {
    v0[k] = s->positions[3 * (size_t)s->indices[3 * (size_t)id] + k];
    v1[k] = s->positions[3 * (size_t)s->indices[3 * (size_t)id + 1] + k];
    v2[k] = s->positions[3 * (size_t)s->indices[3 * (size_t)id + 2] + k];
  }
  return ARPR_OK;
}

ARPR__DEF arpr_status arpr_scene_get_normal(const arpr_scene *s, uint32_t id, float n[3]) {
  float a[3], b[3], c[3], e1[3], e2[3], len;
  arpr_status st;
  int k;
  if (!n) return ARPR_ERR_NULL;
  if ((st = arpr_scene_get_triangle(s, id, a, b, c)) != ARPR_OK) return st;
  for (k = 0; k < 3; k++) { e1[k] = b[k] - a[k]; e2[k] = c[k] - a[k]; }
  n[0] = e1[1] * e2[2] - e1[2] * e2[1];
  n[1] = e1[2] * e2[0] - e1[0] * e2[2];
  n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  len = (float)sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
  for (k = 0; k < 3; k++) n[k] = len > 0 ? n[k] / len : 0.0f;
  return ARPR_OK;
}

/* Triangles first..first+count-1 of a leaf: inside its box (lo..hi), each
   seen for the first time. */
static int arpr__validate_leaf(const arpr_scene *s, uint32_t first, uint32_t count, const float *lo,
                               const float *hi, uint8_t *seen) {
  uint32_t i;
  int k;
  if ((size_t)first + count > s->tri_count) return 0; /* records, or block units: one per triangle */
  for (i = first; i < first + count; i++) {
    arpr__tri tmp;
    const arpr__tri *t = arpr__leaf_tri(s, first, count, i - first, &tmp);
    if (seen[i]) return 0;
    seen[i] = 1;
    for (k = 0; k < 3; k++) {
      float a = arpr__minf(t->v0[k], arpr__minf(t->v1[k], t->v2[k]));
      float b = arpr__maxf(t->v0[k], arpr__maxf(t->v1[k], t->v2[k]));
      if (a < lo[k] || b > hi[k]) return 0;
    }
  }
  return 1;
}

/* 1 when inner node n's child pair lies in the node array and child k's
   box inside n's (binary tree and instance top level). */
static int arpr__child_inside(const arpr_scene *s, const arpr__node *n, uint32_t k) {
  const arpr__node *ch;
  int a;
  if (n->first < 2 || n->first + 1 > s->info.node_count) return 0;
  ch = &s->nodes[n->first + k];
  for (a = 0; a < 3; a++)
    if (ch->lo[a] < n->lo[a] || ch->hi[a] > n->hi[a]) return 0;
  return 1;
}

/* Walks the tree: child boxes inside parents, triangles inside leaves, every
   triangle slot in exactly one leaf, leaf sizes and depth within limits. */
static int arpr__validate_node(const arpr_scene *s, uint32_t ni, uint32_t depth, uint8_t *seen) {
  const arpr__node *n = &s->nodes[ni];
  uint32_t c = arpr__node_count(n), i;
  if (depth >= ARPR_STACK_MAX) return 0;
  if (c == 0) {
    for (i = 0; i < 2; i++)
      if (!arpr__child_inside(s, n, i) || !arpr__validate_node(s, n->first + i, depth + 1, seen)) return 0;
    return 1;
  }
  if (c > (uint32_t)s->info.leaf_max && depth + 1 < ARPR_STACK_MAX) return 0;
  return arpr__validate_leaf(s, n->first, c, n->lo, n->hi, seen);
}

/* A leaf block of the wide tree (unit ref, count triangles): inside the
   block array, its triangles inside lo..hi, each id seen for the first
   time (seen: one flag per caller triangle). */
static int arpr__validate_block(const arpr_scene *s, uint32_t ref, uint32_t count, const float *lo,
                                const float *hi, uint8_t *seen) {
  uint32_t j;
  int k;
  if (count == 0 || (size_t)ref + count > s->block_units) return 0;
  for (j = 0; j < count; j++) {
    arpr__tri T;
    arpr__block_tri(arpr__block(s, ref), count, j, &T);
    if (T.id >= s->info.triangle_count || seen[T.id]) return 0;
    seen[T.id] = 1;
    for (k = 0; k < 3; k++) {
      float a = arpr__minf(T.v0[k], arpr__minf(T.v1[k], T.v2[k]));
      float c = arpr__maxf(T.v0[k], arpr__maxf(T.v1[k], T.v2[k]));
      if (a < lo[k] || c > hi[k]) return 0;
    }
  }
  return 1;
}

/* The wide tree: every slot's box inside its parent's (lo..hi), inner
   children after their parent, empty slots empty, leaves as above (and
   the binary tree's leaves: no larger than its largest), the stack need
   (acc: entries pending above this node) within ARPR__WSTACK. */
static int arpr__validate_wide(const arpr_scene *s, uint32_t w, const float lo[3], const float hi[3],
                               uint32_t acc, uint32_t depth, uint8_t *seen) {
  int S = (int)s->wide_slots, j, k, used = 0;
  const float *nd = arpr__wnode(s, w);
  if (depth >= ARPR_STACK_MAX) return 0;
  for (j = 0; j < S; j++) used += arpr__wchild(nd, j, S) != ARPR__EMPTY;
  if (used < 1 || used > s->info.branching || acc + (uint32_t)used - 1 > ARPR__WSTACK) return 0;
  for (j = 0; j < S; j++) {
    uint32_t ref = arpr__wchild(nd, j, S), cnt = arpr__wcount(nd, j, S);
    float clo[3], chi[3];
    if (ref == ARPR__EMPTY) {
      if (cnt || arpr__wplane(nd, 0, S)[j] != INFINITY) return 0;
      continue;
    }
    for (k = 0; k < 3; k++) {
      clo[k] = arpr__wplane(nd, 2 * k, S)[j];
      chi[k] = arpr__wplane(nd, 2 * k + 1, S)[j];
      if (!(clo[k] >= lo[k] && chi[k] <= hi[k])) return 0;
    }
    if (cnt) {
      if (cnt > s->info.max_leaf_size || !arpr__validate_block(s, ref, cnt, clo, chi, seen)) return 0;
    } else if (ref <= w || ref >= s->wide_count ||
               !arpr__validate_wide(s, ref, clo, chi, acc + (uint32_t)used - 1, depth + 1, seen))
      return 0;
  }
  return 1;
}


/* The top level of an instance scene: child boxes and growths inside and
   under their parents', every live instance once in a leaf whose box holds
   its world box, depth within limits. */
static int arpr__validate_top(const arpr_scene *s, uint32_t ni, uint32_t depth, uint8_t *seen) {
  const arpr__node *n = &s->nodes[ni];
  const double *g = s->inst_grow + 2 * (size_t)ni;
  uint32_t c = arpr__node_count(n), i;
  int k;
  if (depth >= ARPR_STACK_MAX) return 0;
  if (c == 0) {
    for (i = 0; i < 2; i++) {
      const double *cg;
      if (!arpr__child_inside(s, n, i)) return 0;
      cg = s->inst_grow + 2 * (size_t)(n->first + i);
      if (cg[0] > g[0] || cg[1] > g[1] || !arpr__validate_top(s, n->first + i, depth + 1, seen)) return 0;
    }
    return 1;
  }
  if ((size_t)n->first + c > s->inst_live) return 0;
  for (i = n->first; i < n->first + c; i++) {
    uint32_t pos = s->inst_ids[i];
    const arpr__inst *I = &s->inst[pos];
    if (pos >= s->inst_count || seen[pos] || !I->live || I->grow[0] > g[0] || I->grow[1] > g[1]) return 0;
    seen[pos] = 1;
    for (k = 0; k < 3; k++)
      if (I->lo[k] < n->lo[k] || I->hi[k] > n->hi[k]) return 0;
  }
  return 1;
}

/* An instance scene: its top level, then each instanced scene (once per
   run of equal scene pointers). */
static arpr_status arpr__validate_instances(const arpr_scene *s) {
  uint8_t *seen = (uint8_t *)arpr__alloc(&s->alloc, s->inst_count);
  uint32_t i, live = 0;
  int ok;
  arpr_status st;
  if (!seen) return ARPR_ERR_OUT_OF_MEMORY;
  memset(seen, 0, s->inst_count);
  ok = !s->inst_live || arpr__validate_top(s, 0, 0, seen);
  for (i = 0; ok && i < s->inst_count; i++) {
    live += seen[i];
    ok = seen[i] == (uint8_t)s->inst[i].live;
  }
  arpr__free(&s->alloc, seen);
  if (!ok || live != s->inst_live) return ARPR_ERR_CORRUPT;
  for (i = 0; i < s->inst_count; i++)
    if ((i == 0 || s->inst[i].scene != s->inst[i - 1].scene) &&
        (st = arpr_scene_validate(s->inst[i].scene)) != ARPR_OK)
      return st;
  return ARPR_OK;
}

ARPR__DEF arpr_status arpr_scene_validate(const arpr_scene *s) {
  uint8_t *seen;
  uint32_t i;
  int ok = 1;
  if (!s) return ARPR_ERR_NULL;
  if (s->inst) return arpr__validate_instances(s);
  if (s->tri_count == 0) return ARPR_OK;
  if (!s->wide_only) { /* a wide_only scene has no binary tree below the root */
    seen = (uint8_t *)arpr__alloc(&s->alloc, s->tri_count);
    if (!seen) return ARPR_ERR_OUT_OF_MEMORY;
    memset(seen, 0, s->tri_count);
    ok = arpr__validate_node(s, 0, 0, seen);
    for (i = 0; ok && i < s->tri_count; i++) ok = seen[i];
    arpr__free(&s->alloc, seen);
  }
  if (ok && s->wide) { /* flags per caller triangle: each live one seen once */
    uint32_t n = s->info.triangle_count, got = 0;
    seen = (uint8_t *)arpr__alloc(&s->alloc, n);
    if (!seen) return ARPR_ERR_OUT_OF_MEMORY;
    memset(seen, 0, n);
    ok = arpr__validate_wide(s, 0, s->nodes[0].lo, s->nodes[0].hi, 0, 0, seen);
    for (i = 0; i < n; i++) got += seen[i];
    for (i = 0; ok && i < n; i++) ok = seen[i];
    ok = ok && got == s->tri_count;
    arpr__free(&s->alloc, seen);
  }
  return ok ? ARPR_OK : ARPR_ERR_CORRUPT;
}

/* >>rays: the working copy of a packet ---------------------------------------- */
/* Traversal works on a structure of arrays of the valid rays, with their
   reciprocal directions, the watertight test's shear constants, the current
   hit distance t and the culling distance tcull (t plus a slack that bounds
   the triangle test's rounding error, so that the order in which a mode
   visits boxes can never change which triangle wins). Compaction moves whole
   records; idx says where each ray's answer goes in the caller's packet. */
#define ARPR__N (ARPR_PACKET_MAX + ARPR__W)

typedef struct arpr__rays {
  float ox[ARPR__N], oy[ARPR__N], oz[ARPR__N];
  float dx[ARPR__N], dy[ARPR__N], dz[ARPR__N];
  float rx[ARPR__N], ry[ARPR__N], rz[ARPR__N];
  float sx[ARPR__N], sy[ARPR__N], sz[ARPR__N];
  float tmin[ARPR__N], tlo[ARPR__N], t[ARPR__N], tcull[ARPR__N], slack[ARPR__N];
  float pad[ARPR__N];   /* spatial slack of the box test (robust only) */
  int32_t k[ARPR__N];   /* kx | ky << 2 | kz << 4 (watertight axes) */
  int32_t idx[ARPR__N]; /* slot in the caller's packet */
  int n, live, occlusion, moller, robust;
  uint32_t inst; /* the instance being traced (the filter's), ARPR_NO_HIT in a plain scene */
  int flip;      /* 1: that instance mirrors (front and culling turn over) */
  int careful; /* some ray has an infinite reciprocal (zero or denormal d) */
  float pad_max; /* the largest pad */
  arpr_packet *out;
  const arpr_scene *scene;
  arpr_stats *stats;
} arpr__rays;

#define ARPR__SWAPF(a, i, j) do { float t_ = (a)[i]; (a)[i] = (a)[j]; (a)[j] = t_; } while (0)
#define ARPR__SWAPI(a, i, j) do { int32_t t_ = (a)[i]; (a)[i] = (a)[j]; (a)[j] = t_; } while (0)

static void arpr__ray_swap(arpr__rays *r, int i, int j) {
  ARPR__SWAPF(r->ox, i, j); ARPR__SWAPF(r->oy, i, j); ARPR__SWAPF(r->oz, i, j);
  ARPR__SWAPF(r->dx, i, j); ARPR__SWAPF(r->dy, i, j); ARPR__SWAPF(r->dz, i, j);
  ARPR__SWAPF(r->rx, i, j); ARPR__SWAPF(r->ry, i, j); ARPR__SWAPF(r->rz, i, j);
  ARPR__SWAPF(r->sx, i, j); ARPR__SWAPF(r->sy, i, j); ARPR__SWAPF(r->sz, i, j);
  ARPR__SWAPF(r->tmin, i, j); ARPR__SWAPF(r->tlo, i, j); ARPR__SWAPF(r->t, i, j);
  ARPR__SWAPF(r->tcull, i, j); ARPR__SWAPF(r->slack, i, j); ARPR__SWAPF(r->pad, i, j);
  ARPR__SWAPI(r->k, i, j); ARPR__SWAPI(r->idx, i, j);
}

/* Spatial slack of the robust box test: 2^-18 of the magnitude of the
   coordinates. A triangle test that reports a hit has the exact ray pass
   within a few ulps of that magnitude of the triangle; boxes grown by the
   pad therefore never cull a hit that some traversal order would find. */
#define ARPR__PAD_REL 3.814697265625e-06f
/* Relative part of the culling slack: 2^-16 of the distance. */
#define ARPR__SLACK_REL 1.52587890625e-05f
ARPR__INLINE float arpr__cull(float t, float slack) {
  return t + slack + arpr__mulx(arpr__absf(t), ARPR__SLACK_REL); /* never fused: arpr__rays_add_v's bits */
}

static int arpr__ray_valid(const float o[3], const float d[3], float tmin, float tmax) {
  /* x - x is 0 for a finite x, NaN for an infinite or NaN one */
  float f = ((o[0] - o[0]) + (o[1] - o[1])) + ((o[2] - o[2]) + (d[0] - d[0])) + ((d[1] - d[1]) + (d[2] - d[2]));
  if (f != 0) return 0;
  if (d[0] == 0 && d[1] == 0 && d[2] == 0) return 0;
  return tmin <= tmax; /* false when either is NaN */
}

/* One ray's constants and state, for the one-ray paths (SINGLE, the
   reference, arpr_intersect1): the same fields as a record of arpr__rays,
   with the same bits (arpr__ray1_init; a packet's groups of W valid rays
   through arpr__rays_add_v, its operations lane by lane), about 100
   bytes. */
typedef struct arpr__ray1 {
  float o[3], d[3], rcp[3];
  float sx, sy, sz;  /* watertight shear constants */
  int kx, ky, kz;    /* watertight axes */
  float pad, slack, tmin, tlo, t, tcull;
  float u, v;        /* the hit so far: t, tri, u, v, front */
  uint32_t tri;
  uint32_t inst;     /* the instance being traced, ARPR_NO_HIT in a plain scene */
  int flip;          /* 1: that instance mirrors (front and culling turn over) */
  int occlusion, moller, robust, careful, hit, front;
  const arpr_scene *scene; /* its culling and filter (arpr__accept1) */
} arpr__ray1;

/* Watertight-test axes: kz the largest |d|, kx, ky the others in winding
   order (swapped when d[kz] < 0); shear constants sx, sy, sz. */
static void arpr__ray_shear(arpr__ray1 *q) {
  const float *d = q->d;
  float a0 = arpr__absf(d[0]), a1 = arpr__absf(d[1]), a2 = arpr__absf(d[2]);
  int k1 = a1 > a0, k2 = a2 > arpr__maxf(a1, a0), kz = k1 + k2 * (2 - k1); /* without branches */
  static const signed char next[3] = { 1, 2, 0 }, prev[3] = { 2, 0, 1 };
  int kx = next[kz], ky = prev[kz], neg = d[kz] < 0;
  int swap = (kx ^ ky) & -neg; /* kx and ky swapped when d[kz] < 0 */
  kx ^= swap;
  ky ^= swap;
  q->kx = kx; q->ky = ky; q->kz = kz;
  q->sx = d[kx] / d[kz];
  q->sy = d[ky] / d[kz];
  q->sz = q->rcp[kz]; /* 1.0f / d[kz], set before */
}

/* The reciprocal r = 1/d as the box tests take it: a nonzero component
   whose reciprocal overflowed (|d| < 2^-128) gets NaN (inf + (inf - inf)),
   which every box test's careful path reads as no constraint on that axis,
   as arpr__inst_box does: its slab distances overflow where the ray's own
   hit distances need not (found from outside: a ray along (0, FLT_MIN,
   1e-40) hit a triangle at t = 1e37 that the boxes hid from every mode but
   the reference). d = +-0 keeps +-inf and the exact slab rule; a finite r
   keeps its bits (r + 0). */
ARPR__INLINE float arpr__box_rcp(float d, float r) { return d != 0 ? r + (r - r) : r; }

/* The constants of a valid ray (arpr__ray_valid) against scene s. */
static void arpr__ray1_init(arpr__ray1 *q, const arpr_scene *s, const float o[3], const float d[3],
                            float tmin, float tmax, int occlusion) {
  float m = s->maxabs, ox = o[0], oy = o[1], oz = o[2], dx = d[0], dy = d[1], dz = d[2]; /* no aliasing of q */
  float rx = 1.0f / dx, ry = 1.0f / dy, rz = 1.0f / dz;
  m = arpr__maxf(m, arpr__maxf(arpr__absf(ox), arpr__maxf(arpr__absf(oy), arpr__absf(oz))));
  q->o[0] = ox; q->o[1] = oy; q->o[2] = oz;
  q->d[0] = dx; q->d[1] = dy; q->d[2] = dz;
  q->rcp[0] = rx; q->rcp[1] = ry; q->rcp[2] = rz;
  arpr__ray_shear(q);
  q->occlusion = occlusion;
  q->moller = s->triangle_test == ARPR_TRIANGLE_MOLLER;
  q->robust = s->box_test == ARPR_BOX_ROBUST;
  q->careful = ((rx - rx) + (ry - ry)) + (rz - rz) != 0; /* NaN unless all three are finite */
  if (q->careful) { /* after the shear (sz = 1/d[kz] as computed); a branch, so that the common rays'
                       reciprocals wait for no more than the division (one-ray calls 1-3% otherwise) */
    q->rcp[0] = arpr__box_rcp(dx, rx); q->rcp[1] = arpr__box_rcp(dy, ry); q->rcp[2] = arpr__box_rcp(dz, rz);
  }
  /* slack: 2^-16 of the scene's magnitude in units of this ray's t */
  q->slack = arpr__minf(m * ARPR__SLACK_REL * arpr__absf(q->sz), FLT_MAX); /* finite */
  q->pad = q->robust ? m * ARPR__PAD_REL : 0.0f;
  q->tmin = tmin;
  q->tlo = tmin - q->slack;
  q->t = tmax;
  q->tcull = arpr__cull(tmax, q->slack);
  q->u = q->v = 0;
  q->tri = q->inst = ARPR_NO_HIT;
  q->hit = q->front = q->flip = 0;
  q->scene = s;
}

/* Record i of the working copy as one ray (its hit so far included). */
static void arpr__ray1_get(const arpr__rays *r, int i, arpr__ray1 *q) {
  int slot = r->idx[i];
  q->o[0] = r->ox[i]; q->o[1] = r->oy[i]; q->o[2] = r->oz[i];
  q->d[0] = r->dx[i]; q->d[1] = r->dy[i]; q->d[2] = r->dz[i];
  q->rcp[0] = r->rx[i]; q->rcp[1] = r->ry[i]; q->rcp[2] = r->rz[i];
  q->sx = r->sx[i]; q->sy = r->sy[i]; q->sz = r->sz[i];
  q->kx = r->k[i] & 3; q->ky = (r->k[i] >> 2) & 3; q->kz = (r->k[i] >> 4) & 3;
  q->pad = r->pad[i]; q->slack = r->slack[i]; q->tmin = r->tmin[i]; q->tlo = r->tlo[i];
  q->t = r->t[i]; q->tcull = r->tcull[i];
  q->u = r->out->u[slot]; q->v = r->out->v[slot]; q->tri = r->out->tri[slot];
  q->hit = r->out->occluded[slot]; q->front = r->out->front[slot];
  q->inst = r->inst; q->flip = r->flip; q->scene = r->scene;
  q->occlusion = r->occlusion; q->moller = r->moller; q->robust = r->robust;
  q->careful = !arpr__finitef(q->rcp[0]) || !arpr__finitef(q->rcp[1]) || !arpr__finitef(q->rcp[2]);
}

/* The hit of a ray traced by a one-ray path back into record i. */
static void arpr__ray1_put(arpr__rays *r, int i, const arpr__ray1 *q) {
  int slot = r->idx[i];
  r->t[i] = q->t; r->tcull[i] = q->tcull; r->tlo[i] = q->tlo;
  if (r->occlusion) {
    r->live -= q->hit && !r->out->occluded[slot];
    r->out->occluded[slot] = (uint8_t)q->hit;
    return;
  }
  r->out->tri[slot] = q->tri; r->out->u[slot] = q->u; r->out->v[slot] = q->v;
  r->out->front[slot] = (uint8_t)q->front;
}

/* An inert record: never hits a box or a triangle (padding lanes). */
static void arpr__ray_inert(arpr__rays *r, int j) {
  r->ox[j] = r->oy[j] = r->oz[j] = 0; r->dx[j] = r->dy[j] = 0; r->dz[j] = 1;
  r->rx[j] = r->ry[j] = r->rz[j] = 1; r->sx[j] = r->sy[j] = 0; r->sz[j] = 1;
  r->tmin[j] = r->tlo[j] = FLT_MAX; r->t[j] = r->tcull[j] = -FLT_MAX;
  r->slack[j] = r->pad[j] = 0; r->k[j] = 0 | 1 << 2 | 2 << 4; r->idx[j] = 0;
}

static void arpr__ray_add(arpr__rays *r, int i, const float o[3], const float d[3],
                          float tmin, float tmax) {
  int j = r->n++;
  arpr__ray1 q;
  arpr__ray1_init(&q, r->scene, o, d, tmin, tmax, r->occlusion);
  r->ox[j] = q.o[0]; r->oy[j] = q.o[1]; r->oz[j] = q.o[2];
  r->dx[j] = q.d[0]; r->dy[j] = q.d[1]; r->dz[j] = q.d[2];
  r->rx[j] = q.rcp[0]; r->ry[j] = q.rcp[1]; r->rz[j] = q.rcp[2];
  r->k[j] = q.kx | q.ky << 2 | q.kz << 4;
  r->sx[j] = q.sx; r->sy[j] = q.sy; r->sz[j] = q.sz;
  r->slack[j] = q.slack;
  r->pad[j] = q.pad;
  r->tmin[j] = q.tmin;
  r->tlo[j] = q.tlo;
  r->t[j] = q.t;
  r->tcull[j] = q.tcull;
  r->idx[j] = i;
}

/* An empty working copy of packet p against scene s (rays: arpr__ray_add,
   then arpr__rays_finish). */
static void arpr__rays_begin(arpr__rays *r, const arpr_scene *s, arpr_packet *p, int occlusion,
                             arpr_stats *st) {
  r->n = 0;
  r->scene = s;
  r->out = p;
  r->occlusion = occlusion;
  r->moller = s->triangle_test == ARPR_TRIANGLE_MOLLER;
  r->robust = s->box_test == ARPR_BOX_ROBUST;
  r->inst = ARPR_NO_HIT;
  r->flip = 0;
  r->stats = st;
}

/* Pads the added rays with inert lanes; the packet-wide flags. */
static void arpr__rays_finish(arpr__rays *r) {
  int i;
  for (i = r->n; i < r->n + ARPR__W; i++) arpr__ray_inert(r, i);
  r->live = r->n;
#if ARPR__W >= 4
  { /* W records at a time, the last group's padding included (inert records: reciprocals 1, pad 0; pads are
       never negative or NaN) */
    arpr__vf z = arpr__v1(0), most = z;
    int fin = ARPR__WMASK;
    float pm;
    for (i = 0; i < r->n; i += ARPR__W) {
      arpr__vf x = arpr__vld(r->rx + i), y = arpr__vld(r->ry + i), w = arpr__vld(r->rz + i);
      fin &= arpr__vbits(arpr__veq(arpr__vsub(x, x), z)) & arpr__vbits(arpr__veq(arpr__vsub(y, y), z)) &
             arpr__vbits(arpr__veq(arpr__vsub(w, w), z));
      most = arpr__vmin(most, arpr__vsub(z, arpr__vld(r->pad + i)));
    }
    pm = -arpr__vminof(most, ARPR__WMASK);
    r->careful = fin != ARPR__WMASK;
    r->pad_max = pm > 0 ? pm : 0;
  }
#else
  r->careful = 0;
  r->pad_max = 0;
  for (i = 0; i < r->n; i++) {
    r->careful |= !arpr__finitef(r->rx[i]) || !arpr__finitef(r->ry[i]) || !arpr__finitef(r->rz[i]);
    r->pad_max = arpr__maxf(r->pad_max, r->pad[i]);
  }
#endif
  ARPR__STAT(r->stats, rays, r->n);
}

/* Clears ray i's outputs (before it is traced, or when it is not). */
static void arpr__out_clear(arpr_packet *p, int i) {
  p->tri[i] = p->inst[i] = ARPR_NO_HIT;
  p->u[i] = p->v[i] = 0;
  p->occluded[i] = p->front[i] = 0;
}

/* Packet ray i, when valid, through arpr__ray_add. */
static void arpr__ray_add_p(arpr__rays *r, const arpr_packet *p, int i) {
  float o[3], d[3];
  o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
  d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
  if (arpr__ray_valid(o, d, p->tmin[i], p->tmax[i])) arpr__ray_add(r, i, o, d, p->tmin[i], p->tmax[i]);
}

#if ARPR__W >= 4
/* The rays i..i+W-1 of packet p: the lanes of each of them that are valid
   (arpr__ray_valid, lane by lane). */
ARPR__INLINE int arpr__rays_valid_v(const arpr_packet *p, int i) {
  arpr__vf ox = arpr__vld(p->ox + i), oy = arpr__vld(p->oy + i), oz = arpr__vld(p->oz + i);
  arpr__vf dx = arpr__vld(p->dx + i), dy = arpr__vld(p->dy + i), dz = arpr__vld(p->dz + i), z = arpr__v1(0);
  arpr__vf f = arpr__vadd(arpr__vadd(arpr__vsub(ox, ox), arpr__vsub(oy, oy)), arpr__vadd(arpr__vsub(oz, oz), arpr__vsub(dx, dx)));
  f = arpr__vadd(f, arpr__vadd(arpr__vsub(dy, dy), arpr__vsub(dz, dz)));
  return arpr__vbits(arpr__veq(f, z)) & ~arpr__vbits(arpr__vand(arpr__vand(arpr__veq(dx, z), arpr__veq(dy, z)), arpr__veq(dz, z))) &
         arpr__vbits(arpr__vle(arpr__vld(p->tmin + i), arpr__vld(p->tmax + i)));
}

/* W valid rays i..i+W-1 of packet p into records n..n+W-1: arpr__ray1_init's
   operations lane by lane, so the same bits (its shear axes chosen by
   selects, its products never fused). */
static void arpr__rays_add_v(arpr__rays *r, const arpr_packet *p, int i) {
  static const int32_t axes[6] = {1 | 2 << 2, 2 | 1 << 2, 2 | 0 << 2 | 1 << 4, 0 | 2 << 2 | 1 << 4,
                                  0 | 1 << 2 | 2 << 4, 1 | 0 << 2 | 2 << 4}; /* by kz and d[kz] < 0 */
  int j = r->n, l, b1, b2, bn;
  arpr__vf ox = arpr__vld(p->ox + i), oy = arpr__vld(p->oy + i), oz = arpr__vld(p->oz + i);
  arpr__vf dx = arpr__vld(p->dx + i), dy = arpr__vld(p->dy + i), dz = arpr__vld(p->dz + i);
  arpr__vf tmin = arpr__vld(p->tmin + i), tmax = arpr__vld(p->tmax + i), one = arpr__v1(1.0f);
  arpr__vf rx = arpr__vdiv(one, dx), ry = arpr__vdiv(one, dy), rz = arpr__vdiv(one, dz);
  arpr__vf a0 = arpr__vabs(dx), a1 = arpr__vabs(dy), a2 = arpr__vabs(dz);
  arpr__vm k1 = arpr__vlt(a0, a1), k2 = arpr__vlt(arpr__vmax(a1, a0), a2), neg;
  arpr__vf m = arpr__vmax(arpr__v1(r->scene->maxabs),
                          arpr__vmax(arpr__vabs(ox), arpr__vmax(arpr__vabs(oy), arpr__vabs(oz))));
  arpr__vf dkz = arpr__vsel(k2, dz, arpr__vsel(k1, dy, dx)), sz = arpr__vsel(k2, rz, arpr__vsel(k1, ry, rx));
  arpr__vf dnext = arpr__vsel(k2, dx, arpr__vsel(k1, dz, dy)), dprev = arpr__vsel(k2, dy, arpr__vsel(k1, dx, dz));
  arpr__vf slack, tcull;
  neg = arpr__vlt(dkz, arpr__v1(0));
  arpr__vst(r->sx + j, arpr__vdiv(arpr__vsel(neg, dprev, dnext), dkz));
  arpr__vst(r->sy + j, arpr__vdiv(arpr__vsel(neg, dnext, dprev), dkz));
  arpr__vst(r->sz + j, sz);
  slack = arpr__vmin(arpr__vmulx(arpr__vmulx(m, arpr__v1(ARPR__SLACK_REL)), arpr__vabs(sz)), arpr__v1(FLT_MAX));
  tcull = arpr__vadd(arpr__vadd(tmax, slack), arpr__vmulx(arpr__vabs(tmax), arpr__v1(ARPR__SLACK_REL)));
  arpr__vst(r->ox + j, ox); arpr__vst(r->oy + j, oy); arpr__vst(r->oz + j, oz);
  arpr__vst(r->dx + j, dx); arpr__vst(r->dy + j, dy); arpr__vst(r->dz + j, dz);
  { /* arpr__box_rcp lane by lane */
    arpr__vf zero = arpr__v1(0);
    rx = arpr__vsel(arpr__veq(dx, zero), rx, arpr__vadd(rx, arpr__vsub(rx, rx)));
    ry = arpr__vsel(arpr__veq(dy, zero), ry, arpr__vadd(ry, arpr__vsub(ry, ry)));
    rz = arpr__vsel(arpr__veq(dz, zero), rz, arpr__vadd(rz, arpr__vsub(rz, rz)));
  }
  arpr__vst(r->rx + j, rx); arpr__vst(r->ry + j, ry); arpr__vst(r->rz + j, rz);
  arpr__vst(r->slack + j, slack);
  arpr__vst(r->pad + j, r->robust ? arpr__vmulx(m, arpr__v1(ARPR__PAD_REL)) : arpr__v1(0));
  arpr__vst(r->tmin + j, tmin);
  arpr__vst(r->tlo + j, arpr__vsub(tmin, slack));
  arpr__vst(r->t + j, tmax);
  arpr__vst(r->tcull + j, tcull);
  b1 = arpr__vbits(k1); b2 = arpr__vbits(k2); bn = arpr__vbits(neg);
  for (l = 0; l < ARPR__W; l++) {
    int kz = (b2 >> l) & 1 ? 2 : (b1 >> l) & 1;
    r->k[j + l] = axes[2 * kz + ((bn >> l) & 1)];
    r->idx[j + l] = i + l;
  }
  r->n = j + ARPR__W;
}
#endif

/* Copies the valid rays of the packet in (W at a time where all W are
   valid); clears the outputs. */
static void arpr__rays_load(arpr__rays *r, const arpr_scene *s, arpr_packet *p, int occlusion,
                            arpr_stats *st) {
  int i = 0, n = p->count;
  arpr__rays_begin(r, s, p, occlusion, st);
  /* arpr__out_clear of every ray (ARPR_NO_HIT is all ones, 0.0f all zeros) */
  memset(p->tri, 0xFF, (size_t)n * sizeof p->tri[0]);
  memset(p->inst, 0xFF, (size_t)n * sizeof p->inst[0]);
  memset(p->u, 0, (size_t)n * sizeof p->u[0]);
  memset(p->v, 0, (size_t)n * sizeof p->v[0]);
  memset(p->occluded, 0, (size_t)n);
  memset(p->front, 0, (size_t)n);
  if (s->tri_count) {
#if ARPR__W >= 4
    for (; i + ARPR__W <= n; i += ARPR__W) {
      if (arpr__rays_valid_v(p, i) == ARPR__WMASK) arpr__rays_add_v(r, p, i);
      else {
        int l;
        for (l = 0; l < ARPR__W; l++) arpr__ray_add_p(r, p, i + l);
      }
    }
#endif
    for (; i < n; i++) arpr__ray_add_p(r, p, i);
  }
  arpr__rays_finish(r);
}

static void arpr__rays_store(const arpr__rays *r) {
  int i;
  if (r->occlusion) return;
  for (i = 0; i < r->n; i++) r->out->tmax[r->idx[i]] = r->t[i];
}

/* >>triangle: watertight (Woop, Benthin, Wald 2013) and Moller-Trumbore ----- */
/* Candidate hit of one ray; the caller applies [tmin, t] and the tie rule.
   The vector kernels below perform exactly these operations, lane by lane.
   A watertight hit also needs |t| > dt, a bound on the rounding error of
   t (pbrt-v4's, section 6.8.7): a hit that close to the origin may lie on
   either side of it, as the surface a secondary ray leaves does. */
#define ARPR__GAMMA2 1.19209318e-07f /* gamma(n) = n*eps/(1-n*eps), rounded up */
#define ARPR__GAMMA3 1.78813977e-07f
#define ARPR__GAMMA5 2.98023338e-07f

/* The error bound of t: mx, my, mz are the largest |x|, |y|, |z| of the
   sheared vertices relative to the origin (z not scaled by 1/d[kz]: t is
   computed as ((U*Az + V*Bz + W*Cz) / det) * sz, so that no product
   depends on the direction's length), me the largest |U|, |V|, |W|,
   inv = |1/det|, asz = |sz|. pbrt-v4's bound (6.8.7) in those units, its x
   and y terms using the unscaled z (its scaled z is right only for unit
   directions). Products are ordered to stay near the coordinates'
   magnitude (no underflow in the range of section 10); arpr__wt_dtv
   computes the same bits on W lanes. */
ARPR__INLINE float arpr__wt_dt(float mx, float my, float mz, float me, float inv, float asz) {
  float e = arpr__mulx(me, inv), dz = arpr__mulx(ARPR__GAMMA3, mz);
  float dx = arpr__mulx(ARPR__GAMMA5, mx + mz), dy = arpr__mulx(ARPR__GAMMA5, my + mz);
  float xi = arpr__mulx(mx, inv), yi = arpr__mulx(my, inv);
  float dei = (arpr__mulx(arpr__mulx(ARPR__GAMMA2, xi), my) + arpr__mulx(dy, xi)) + arpr__mulx(dx, yi);
  float du = arpr__mulx(3.0f, arpr__mulx(arpr__mulx(2.0f, dz), e) + arpr__mulx(arpr__mulx(2.0f, dei), mz));
  return arpr__mulx(du, asz);
}
ARPR__INLINE float arpr__max3a(float a, float b, float c) {
  return arpr__maxf(arpr__maxf(arpr__absf(a), arpr__absf(b)), arpr__absf(c));
}

/* *front: 1 when the ray meets the triangle's front, the side its normal
   (v1-v0)x(v2-v0) points to (dot(d, n) < 0): det > 0 in both tests (the
   sheared determinant U+V+W is -dot(d, n)/|d[kz]|, Moller's e1.(d x e2)
   is -dot(d, n); tests/test_filter.c checks it against dot(d, n) in
   double). */
static int arpr__tri_wt1(const arpr__tri *T, const arpr__ray1 *q, float *t, float *u, float *v, int *front) {
  const float *o = q->o;
  int kx = q->kx, ky = q->ky, kz = q->kz;
  float Akz = T->v0[kz] - o[kz], Bkz = T->v1[kz] - o[kz], Ckz = T->v2[kz] - o[kz];
  float Ax = (T->v0[kx] - o[kx]) - arpr__mulx(q->sx, Akz);
  float Ay = (T->v0[ky] - o[ky]) - arpr__mulx(q->sy, Akz);
  float Bx = (T->v1[kx] - o[kx]) - arpr__mulx(q->sx, Bkz);
  float By = (T->v1[ky] - o[ky]) - arpr__mulx(q->sy, Bkz);
  float Cx = (T->v2[kx] - o[kx]) - arpr__mulx(q->sx, Ckz);
  float Cy = (T->v2[ky] - o[ky]) - arpr__mulx(q->sy, Ckz);
  float U = arpr__mulx(Cx, By) - arpr__mulx(Cy, Bx);
  float V = arpr__mulx(Ax, Cy) - arpr__mulx(Ay, Cx);
  float W = arpr__mulx(Bx, Ay) - arpr__mulx(By, Ax);
  float det, T_, rcp, dt;
  if (U == 0 || V == 0 || W == 0) {
    U = (float)((double)Cx * (double)By - (double)Cy * (double)Bx);
    V = (float)((double)Ax * (double)Cy - (double)Ay * (double)Cx);
    W = (float)((double)Bx * (double)Ay - (double)By * (double)Ax);
  }
  if ((U < 0 || V < 0 || W < 0) && (U > 0 || V > 0 || W > 0)) return 0;
  det = (U + V) + W;
  if (det == 0 || !arpr__finitef(det)) return 0; /* an overflowed det: no hit */
  T_ = (arpr__mulx(U, Akz) + arpr__mulx(V, Bkz)) + arpr__mulx(W, Ckz);
  rcp = 1.0f / det;
  *t = arpr__mulx(arpr__mulx(T_, rcp), q->sz);
  dt = arpr__wt_dt(arpr__max3a(Ax, Bx, Cx), arpr__max3a(Ay, By, Cy), arpr__max3a(Akz, Bkz, Ckz),
                   arpr__max3a(U, V, W), arpr__absf(rcp), arpr__absf(q->sz));
  if (!(arpr__absf(*t) > dt)) return 0;
  *u = arpr__mulx(V, rcp);
  *v = arpr__mulx(W, rcp);
  *front = det > 0;
  return 1;
}

static int arpr__tri_mt1(const arpr__tri *T, const arpr__ray1 *q, float *t, float *u, float *v, int *front) {
  float e1x = T->v1[0] - T->v0[0], e1y = T->v1[1] - T->v0[1], e1z = T->v1[2] - T->v0[2];
  float e2x = T->v2[0] - T->v0[0], e2y = T->v2[1] - T->v0[1], e2z = T->v2[2] - T->v0[2];
  float dx = q->d[0], dy = q->d[1], dz = q->d[2];
  float px = arpr__mulx(dy, e2z) - arpr__mulx(dz, e2y);
  float py = arpr__mulx(dz, e2x) - arpr__mulx(dx, e2z);
  float pz = arpr__mulx(dx, e2y) - arpr__mulx(dy, e2x);
  float det = (arpr__mulx(e1x, px) + arpr__mulx(e1y, py)) + arpr__mulx(e1z, pz);
  float inv, tx, ty, tz, qx, qy, qz, uu, vv;
  if (det == 0 || !arpr__finitef(det)) return 0; /* an overflowed det: no hit */
  inv = 1.0f / det;
  tx = q->o[0] - T->v0[0]; ty = q->o[1] - T->v0[1]; tz = q->o[2] - T->v0[2];
  uu = arpr__mulx((arpr__mulx(tx, px) + arpr__mulx(ty, py)) + arpr__mulx(tz, pz), inv);
  if (!(uu >= 0 && uu <= 1)) return 0;
  qx = arpr__mulx(ty, e1z) - arpr__mulx(tz, e1y);
  qy = arpr__mulx(tz, e1x) - arpr__mulx(tx, e1z);
  qz = arpr__mulx(tx, e1y) - arpr__mulx(ty, e1x);
  vv = arpr__mulx((arpr__mulx(dx, qx) + arpr__mulx(dy, qy)) + arpr__mulx(dz, qz), inv);
  if (!(vv >= 0 && uu + vv <= 1)) return 0;
  *t = arpr__mulx((arpr__mulx(e2x, qx) + arpr__mulx(e2y, qy)) + arpr__mulx(e2z, qz), inv);
  if (*t == 0) return 0; /* +-0: on the origin, either side */
  *u = uu;
  *v = vv;
  *front = det > 0;
  return 1;
}

/* A candidate (t, id) beats the hit so far (tcur, cur) when it is within
   [tmin, tcur] and wins the tie rule (equal t: lower triangle id). */
ARPR__INLINE int arpr__wins(float t, uint32_t id, float tmin, float tcur, uint32_t cur) {
  /* an overflowed t is no hit, -inf as well (tmin = -inf lets it through the range) */
  if (!(t >= tmin && t <= tcur && arpr__absf(t) < INFINITY)) return 0;
  return !(t == tcur && id >= cur);
}

/* A candidate that would win is accepted unless back-face culling drops
   it (checked first: a culled back face never hides what lies behind it)
   or the any-hit filter rejects it; the answer is then the least (t, id)
   over the accepted candidates, whatever the order they come in, as long
   as the filter is a pure function. */
ARPR__INLINE int arpr__filtered(const arpr_scene *s, uint32_t inst, uint32_t id, float t, float u, float v) {
  return s->filter && !s->filter(s->filter_user, inst, id, t, u, v);
}

/* Records a candidate of a one-ray path when it wins; returns 1 then. */
ARPR__INLINE int arpr__accept1(arpr__ray1 *q, uint32_t id, float t, float u, float v, int front) {
  front ^= q->flip; /* the world's front: a mirroring instance turns it over */
  if ((q->scene->cull_back && !front) || !arpr__wins(t, id, q->tmin, q->t, q->tri)) return 0;
  if (arpr__filtered(q->scene, q->inst, id, t, u, v)) return 0;
  q->hit = 1;
  if (q->occlusion) {
    q->tlo = FLT_MAX;
    q->t = q->tcull = -FLT_MAX;
    return 1;
  }
  q->t = t;
  q->tcull = arpr__cull(t, q->slack);
  q->tri = id;
  q->u = u;
  q->v = v;
  q->front = front;
  return 1;
}

/* The triangle test of the one-ray paths: 1 when T became the hit. */
ARPR__INLINE int arpr__tri1(arpr__ray1 *q, const arpr__tri *T) {
  float t, u, v;
  int front, hit = q->moller ? arpr__tri_mt1(T, q, &t, &u, &v, &front) : arpr__tri_wt1(T, q, &t, &u, &v, &front);
  return hit && arpr__accept1(q, T->id, t, u, v, front);
}

/* Records a candidate of lane i of the working copy when it wins (the
   rules of arpr__accept1). */
static int arpr__accept(arpr__rays *r, int i, uint32_t id, float t, float u, float v, int front) {
  arpr_packet *p = r->out;
  int slot = r->idx[i];
  front ^= r->flip; /* the world's front: a mirroring instance turns it over */
  if ((r->scene->cull_back && !front) || !arpr__wins(t, id, r->tmin[i], r->t[i], p->tri[slot])) return 0;
  if (arpr__filtered(r->scene, r->inst, id, t, u, v)) return 0;
  if (r->occlusion) {
    p->occluded[slot] = 1;
    r->tlo[i] = FLT_MAX;
    r->t[i] = r->tcull[i] = -FLT_MAX;
    r->live--;
    return 1;
  }
  r->t[i] = t;
  r->tcull[i] = arpr__cull(t, r->slack[i]);
  p->tri[slot] = id;
  p->u[slot] = u;
  p->v[slot] = v;
  p->front[slot] = (uint8_t)front;
  return 1;
}

/* The same tests on the W rays at p..p+W-1 whose bit is set in `mask`. */
typedef struct arpr__wt_in { arpr__vf akx, aky, akz, bkx, bky, bkz, ckx, cky, ckz; } arpr__wt_in;

/* Vertices relative to the origins, in each lane's own (kx, ky, kz) order.
   When the active lanes share their axes (coherent rays), no selects.
   Coordinate k of vertex i is vs[i][k * stride]: a triangle record
   (stride 1) or a triangle of a leaf block (its planes, stride count). */
ARPR__INLINE void arpr__wt_gather(const arpr__rays *r, const float *const *vs, size_t stride, int p, int mask,
                                  arpr__wt_in *w) {
  int k0 = r->k[p + arpr__ctz((unsigned)mask)];
  if ((arpr__vbits(arpr__vkeq(r->k + p, 0x3f, k0)) & mask) == mask) {
    size_t kx = (size_t)(k0 & 3) * stride, ky = (size_t)((k0 >> 2) & 3) * stride, kz = (size_t)((k0 >> 4) & 3) * stride;
    const float *oa[3];
    arpr__vf okx, oky, okz;
    oa[0] = r->ox + p; oa[1] = r->oy + p; oa[2] = r->oz + p;
    okx = arpr__vld(oa[k0 & 3]); oky = arpr__vld(oa[(k0 >> 2) & 3]); okz = arpr__vld(oa[(k0 >> 4) & 3]);
    w->akx = arpr__vsub(arpr__v1(vs[0][kx]), okx);
    w->aky = arpr__vsub(arpr__v1(vs[0][ky]), oky);
    w->akz = arpr__vsub(arpr__v1(vs[0][kz]), okz);
    w->bkx = arpr__vsub(arpr__v1(vs[1][kx]), okx);
    w->bky = arpr__vsub(arpr__v1(vs[1][ky]), oky);
    w->bkz = arpr__vsub(arpr__v1(vs[1][kz]), okz);
    w->ckx = arpr__vsub(arpr__v1(vs[2][kx]), okx);
    w->cky = arpr__vsub(arpr__v1(vs[2][ky]), oky);
    w->ckz = arpr__vsub(arpr__v1(vs[2][kz]), okz);
  } else {
    arpr__vf ox = arpr__vld(r->ox + p), oy = arpr__vld(r->oy + p), oz = arpr__vld(r->oz + p);
    arpr__vm x0 = arpr__vkeq(r->k + p, 0x03, 0x00), x1 = arpr__vkeq(r->k + p, 0x03, 0x01);
    arpr__vm y0 = arpr__vkeq(r->k + p, 0x0c, 0x00), y1 = arpr__vkeq(r->k + p, 0x0c, 0x04);
    arpr__vm z0 = arpr__vkeq(r->k + p, 0x30, 0x00), z1 = arpr__vkeq(r->k + p, 0x30, 0x10);
    arpr__vf *dst[9];
    int v;
    dst[0] = &w->akx; dst[1] = &w->aky; dst[2] = &w->akz;
    dst[3] = &w->bkx; dst[4] = &w->bky; dst[5] = &w->bkz;
    dst[6] = &w->ckx; dst[7] = &w->cky; dst[8] = &w->ckz;
    for (v = 0; v < 3; v++) {
      arpr__vf ax = arpr__vsub(arpr__v1(vs[v][0]), ox);
      arpr__vf ay = arpr__vsub(arpr__v1(vs[v][stride]), oy);
      arpr__vf az = arpr__vsub(arpr__v1(vs[v][2 * stride]), oz);
      *dst[3 * v] = arpr__vsel(x0, ax, arpr__vsel(x1, ay, az));
      *dst[3 * v + 1] = arpr__vsel(y0, ax, arpr__vsel(y1, ay, az));
      *dst[3 * v + 2] = arpr__vsel(z0, ax, arpr__vsel(z1, ay, az));
    }
  }
}

/* The watertight test's lane-parallel parts, written once for two lane
   sets P of N lanes: v, the back end's W lanes (the W-ray kernel: SIMD and
   packet leaves), and q, 4 lanes on AVX2 and AVX-512 (the one-ray leaf
   block test, arpr__block_wt: a block holds up to ARPR_LEAF_MAX = 4
   triangles by default, and 16 lanes cost a 512-bit operation, two
   256-bit ones on this project's machines, for at most 4 of them). Lane
   by lane both are the same operations in the same order, so their bits
   cannot diverge. */
#define ARPR__WT_KERNELS(P, N) \
/* Lanes whose U, V or W came out exactly 0 are recomputed in double (rare: \
   kept out of line, so its buffers are no part of the kernels' frames). */ \
ARPR__NOINLINE void arpr__wt_double_##P(int lanes, arpr__##P##f *U, arpr__##P##f *V, arpr__##P##f *W, arpr__##P##f Ax, \
                            arpr__##P##f Ay, arpr__##P##f Bx, arpr__##P##f By, arpr__##P##f Cx, arpr__##P##f Cy) { \
  float ax[N], ay[N], bx[N], by[N], cx[N], cy[N]; \
  float u[N], v[N], w[N]; \
  arpr__##P##st(ax, Ax); arpr__##P##st(ay, Ay); arpr__##P##st(bx, Bx); arpr__##P##st(by, By); \
  arpr__##P##st(cx, Cx); arpr__##P##st(cy, Cy); \
  arpr__##P##st(u, *U); arpr__##P##st(v, *V); arpr__##P##st(w, *W); \
  while (lanes) { \
    int l = arpr__ctz((unsigned)lanes); \
    lanes &= lanes - 1; \
    u[l] = (float)((double)cx[l] * (double)by[l] - (double)cy[l] * (double)bx[l]); \
    v[l] = (float)((double)ax[l] * (double)cy[l] - (double)ay[l] * (double)cx[l]); \
    w[l] = (float)((double)bx[l] * (double)ay[l] - (double)by[l] * (double)ax[l]); \
  } \
  *U = arpr__##P##ld(u); *V = arpr__##P##ld(v); *W = arpr__##P##ld(w); \
} \
\
/* arpr__wt_dt on the lanes of P: the same operations in the same order. */ \
ARPR__INLINE arpr__##P##f arpr__wt_dtv_##P(arpr__##P##f mx, arpr__##P##f my, arpr__##P##f mz, arpr__##P##f me, arpr__##P##f inv, \
                                   arpr__##P##f asz) { \
  arpr__##P##f e = arpr__##P##mulx(me, inv), dz = arpr__##P##mulx(arpr__##P##1(ARPR__GAMMA3), mz); \
  arpr__##P##f dx = arpr__##P##mulx(arpr__##P##1(ARPR__GAMMA5), arpr__##P##add(mx, mz)); \
  arpr__##P##f dy = arpr__##P##mulx(arpr__##P##1(ARPR__GAMMA5), arpr__##P##add(my, mz)); \
  arpr__##P##f xi = arpr__##P##mulx(mx, inv), yi = arpr__##P##mulx(my, inv); \
  arpr__##P##f dei = arpr__##P##add(arpr__##P##add(arpr__##P##mulx(arpr__##P##mulx(arpr__##P##1(ARPR__GAMMA2), xi), my), arpr__##P##mulx(dy, xi)), \
                            arpr__##P##mulx(dx, yi)); \
  arpr__##P##f du = arpr__##P##mulx(arpr__##P##1(3.0f), arpr__##P##add(arpr__##P##mulx(arpr__##P##mulx(arpr__##P##1(2.0f), dz), e), \
                                                       arpr__##P##mulx(arpr__##P##mulx(arpr__##P##1(2.0f), dei), mz))); \
  return arpr__##P##mulx(du, asz); \
} \
ARPR__INLINE arpr__##P##f arpr__##P##max3a(arpr__##P##f a, arpr__##P##f b, arpr__##P##f c) { \
  return arpr__##P##max(arpr__##P##max(arpr__##P##abs(a), arpr__##P##abs(b)), arpr__##P##abs(c)); \
} \
\
/* The rest of the watertight test on the lanes of P, from the sheared vertices: \
   the lanes of mask that hit, with t, u, v in *out (arpr__tri_wt1's \
   operations, lane by lane; shared by the W-ray kernel and the leaf \
   blocks, so their bits cannot diverge). Lanes whose t falls outside \
   [tmin, tcur] (tcur: the hit so far) are dropped before the error bound: \
   they could not win anyway. */ \
typedef struct arpr__bwt_##P { arpr__##P##f t, u, v; int front; } arpr__bwt_##P; /* front: lanes with det > 0 */ \
\
ARPR__INLINE int arpr__wt_solve_##P(arpr__##P##f Ax, arpr__##P##f Ay, arpr__##P##f Bx, arpr__##P##f By, arpr__##P##f Cx, arpr__##P##f Cy, \
                                arpr__##P##f Akz, arpr__##P##f Bkz, arpr__##P##f Ckz, arpr__##P##f sz, arpr__##P##f tmin, arpr__##P##f tcur, \
                                int mask, arpr__bwt_##P *out) { \
  arpr__##P##f U = arpr__##P##sub(arpr__##P##mulx(Cx, By), arpr__##P##mulx(Cy, Bx)); \
  arpr__##P##f V = arpr__##P##sub(arpr__##P##mulx(Ax, Cy), arpr__##P##mulx(Ay, Cx)); \
  arpr__##P##f W = arpr__##P##sub(arpr__##P##mulx(Bx, Ay), arpr__##P##mulx(By, Ax)); \
  arpr__##P##f det, T_, rcp, dt, zero = arpr__##P##1(0); \
  int ok = arpr__##P##bits(arpr__##P##or(arpr__##P##or(arpr__##P##eq(U, zero), arpr__##P##eq(V, zero)), arpr__##P##eq(W, zero))) & mask; \
  if (ARPR__UNLIKELY(ok)) arpr__wt_double_##P(ok, &U, &V, &W, Ax, Ay, Bx, By, Cx, Cy); \
  /* mixed signs: the least below 0 and the largest above (a NaN lane is \
     dropped by the det check below whatever this says) */ \
  ok = arpr__##P##bits(arpr__##P##and(arpr__##P##lt(arpr__##P##min(arpr__##P##min(U, V), W), zero), \
                              arpr__##P##lt(zero, arpr__##P##max(arpr__##P##max(U, V), W)))); \
  det = arpr__##P##add(arpr__##P##add(U, V), W); \
  ok = mask & ~ok & ~arpr__##P##bits(arpr__##P##eq(det, zero)) & arpr__##P##bits(arpr__##P##eq(arpr__##P##sub(det, det), zero)); \
  if (!ok) return 0; \
  T_ = arpr__##P##add(arpr__##P##add(arpr__##P##mulx(U, Akz), arpr__##P##mulx(V, Bkz)), arpr__##P##mulx(W, Ckz)); \
  rcp = arpr__##P##div(arpr__##P##1(1.0f), det); \
  out->t = arpr__##P##mulx(arpr__##P##mulx(T_, rcp), sz); \
  /* outside [tmin, the hit so far]: no winner (arpr__wins), so no bound */ \
  ok &= arpr__##P##bits(arpr__##P##and(arpr__##P##le(tmin, out->t), arpr__##P##le(out->t, tcur))); \
  if (!ok) return 0; \
  dt = arpr__wt_dtv_##P(arpr__##P##max3a(Ax, Bx, Cx), arpr__##P##max3a(Ay, By, Cy), arpr__##P##max3a(Akz, Bkz, Ckz), \
                    arpr__##P##max3a(U, V, W), arpr__##P##abs(rcp), arpr__##P##abs(sz)); \
  ok &= arpr__##P##bits(arpr__##P##lt(dt, arpr__##P##abs(out->t))); \
  out->u = arpr__##P##mulx(V, rcp); \
  out->v = arpr__##P##mulx(W, rcp); \
  out->front = arpr__##P##bits(arpr__##P##lt(zero, det)); \
  return ok; \
}
ARPR__WT_KERNELS(v, ARPR__W)
#if ARPR__BACKEND >= 8
ARPR__WT_KERNELS(q, 4)
#else /* the 4-lane set is the W-lane one */
typedef arpr__bwt_v arpr__bwt_q;
#define arpr__wt_solve_q arpr__wt_solve_v
#endif

/* Hands the lanes that passed to arpr__accept (front: the lanes that
   met the front face; t already within [tmin, the hit so far]); returns
   the recorded ones. */
static int arpr__accept_lanes(arpr__rays *r, uint32_t id, int p, int ok, arpr__vf t,
                              arpr__vf u, arpr__vf v, int front) {
  float tt[ARPR__W], uu[ARPR__W], vv[ARPR__W];
  int got = 0;
  arpr__vst(tt, t); arpr__vst(uu, u); arpr__vst(vv, v);
  while (ok) {
    int l = arpr__ctz((unsigned)ok);
    ok &= ok - 1;
    if (arpr__accept(r, p + l, id, tt[l], uu[l], vv[l], (front >> l) & 1)) got |= 1 << l;
  }
  return got;
}

/* The watertight test of the triangle with vertices vs (stride: as
   arpr__wt_gather) and id. */
ARPR__INLINE int arpr__tri_wtv_at(arpr__rays *r, const float *const *vs, size_t stride, uint32_t id, int p,
                                  int mask) {
  arpr__wt_in w;
  arpr__vf sx = arpr__vld(r->sx + p), sy = arpr__vld(r->sy + p), sz = arpr__vld(r->sz + p);
  arpr__bwt_v h;
  int ok;
  arpr__wt_gather(r, vs, stride, p, mask, &w);
  ok = arpr__wt_solve_v(arpr__vsub(w.akx, arpr__vmulx(sx, w.akz)), arpr__vsub(w.aky, arpr__vmulx(sy, w.akz)),
                      arpr__vsub(w.bkx, arpr__vmulx(sx, w.bkz)), arpr__vsub(w.bky, arpr__vmulx(sy, w.bkz)),
                      arpr__vsub(w.ckx, arpr__vmulx(sx, w.ckz)), arpr__vsub(w.cky, arpr__vmulx(sy, w.ckz)),
                      w.akz, w.bkz, w.ckz, sz, arpr__vld(r->tmin + p), arpr__vld(r->t + p), mask, &h);
  return ok ? arpr__accept_lanes(r, id, p, ok, h.t, h.u, h.v, h.front) : 0;
}

static int arpr__tri_wtv(arpr__rays *r, const arpr__tri *T, int p, int mask) {
  const float *vs[3];
  vs[0] = T->v0; vs[1] = T->v1; vs[2] = T->v2;
  return arpr__tri_wtv_at(r, vs, 1, T->id, p, mask);
}

/* The same on triangle j of the leaf block b of `count` triangles, read
   in place (the bits of arpr__tri_wtv on its record). */
static int arpr__block_wtv(arpr__rays *r, const float *b, uint32_t count, uint32_t j, int p, int mask) {
  const float *vs[3];
  vs[0] = b + j; vs[1] = b + 3 * (size_t)count + j; vs[2] = b + 6 * (size_t)count + j;
  return arpr__tri_wtv_at(r, vs, count, arpr__block_id(b, count, j), p, mask);
}

ARPR__INLINE arpr__vf arpr__vdot(arpr__vf ax, arpr__vf ay, arpr__vf az, arpr__vf bx, arpr__vf by,
                                 arpr__vf bz) {
  return arpr__vadd(arpr__vadd(arpr__vmulx(ax, bx), arpr__vmulx(ay, by)), arpr__vmulx(az, bz));
}

static int arpr__tri_mtv(arpr__rays *r, const arpr__tri *T, int p, int mask) {
  arpr__vf e1x = arpr__v1(T->v1[0] - T->v0[0]), e1y = arpr__v1(T->v1[1] - T->v0[1]), e1z = arpr__v1(T->v1[2] - T->v0[2]);
  arpr__vf e2x = arpr__v1(T->v2[0] - T->v0[0]), e2y = arpr__v1(T->v2[1] - T->v0[1]), e2z = arpr__v1(T->v2[2] - T->v0[2]);
  arpr__vf dx = arpr__vld(r->dx + p), dy = arpr__vld(r->dy + p), dz = arpr__vld(r->dz + p);
  arpr__vf px = arpr__vsub(arpr__vmulx(dy, e2z), arpr__vmulx(dz, e2y));
  arpr__vf py = arpr__vsub(arpr__vmulx(dz, e2x), arpr__vmulx(dx, e2z));
  arpr__vf pz = arpr__vsub(arpr__vmulx(dx, e2y), arpr__vmulx(dy, e2x));
  arpr__vf det = arpr__vdot(e1x, e1y, e1z, px, py, pz), inv, tx, ty, tz, qx, qy, qz, u, v, zero = arpr__v1(0), one = arpr__v1(1);
  int ok = mask & ~arpr__vbits(arpr__veq(det, zero)) & arpr__vbits(arpr__veq(arpr__vsub(det, det), zero));
  if (!ok) return 0;
  inv = arpr__vdiv(one, det);
  tx = arpr__vsub(arpr__vld(r->ox + p), arpr__v1(T->v0[0]));
  ty = arpr__vsub(arpr__vld(r->oy + p), arpr__v1(T->v0[1]));
  tz = arpr__vsub(arpr__vld(r->oz + p), arpr__v1(T->v0[2]));
  u = arpr__vmulx(arpr__vdot(tx, ty, tz, px, py, pz), inv);
  ok &= arpr__vbits(arpr__vand(arpr__vle(zero, u), arpr__vle(u, one)));
  if (!ok) return 0;
  qx = arpr__vsub(arpr__vmulx(ty, e1z), arpr__vmulx(tz, e1y));
  qy = arpr__vsub(arpr__vmulx(tz, e1x), arpr__vmulx(tx, e1z));
  qz = arpr__vsub(arpr__vmulx(tx, e1y), arpr__vmulx(ty, e1x));
  v = arpr__vmulx(arpr__vdot(dx, dy, dz, qx, qy, qz), inv);
  ok &= arpr__vbits(arpr__vand(arpr__vle(zero, v), arpr__vle(arpr__vadd(u, v), one)));
  if (!ok) return 0;
  tx = arpr__vmulx(arpr__vdot(e2x, e2y, e2z, qx, qy, qz), inv); /* t; +-0 is no hit */
  ok &= ~arpr__vbits(arpr__veq(tx, zero));
  ok &= arpr__vbits(arpr__vand(arpr__vle(arpr__vld(r->tmin + p), tx), arpr__vle(tx, arpr__vld(r->t + p))));
  return ok ? arpr__accept_lanes(r, T->id, p, ok, tx, u, v, arpr__vbits(arpr__vlt(zero, det))) : 0;
}

ARPR__INLINE int arpr__triv(arpr__rays *r, const arpr__tri *T, int p, int mask) {
  return r->moller ? arpr__tri_mtv(r, T, p, mask) : arpr__tri_wtv(r, T, p, mask);
}

/* Triangle k of the leaf (first, c) against the lanes mask of the W rays
   at p: a wide scene's leaf block read in place (watertight), else its
   record (arpr__leaf_tri). */
ARPR__INLINE int arpr__leaf_triv(arpr__rays *r, uint32_t first, uint32_t c, uint32_t k, int p, int mask) {
  arpr__tri tmp;
  if (!r->scene->tris && !r->moller) return arpr__block_wtv(r, arpr__block(r->scene, first), c, k, p, mask);
  return arpr__triv(r, arpr__leaf_tri(r->scene, first, c, k, &tmp), p, mask);
}

/* >>leaf_block: one ray against up to 4 triangles of a leaf block at once */
/* (ARPR__QL lanes: 4 on every x86 SIMD back end, 1 on the scalar one.)
   One ray's constants of the block test, broadcast once per ray. */
typedef struct arpr__bray { arpr__qf okx, oky, okz, sx, sy, sz; } arpr__bray;

ARPR__INLINE void arpr__bray_init(arpr__bray *w, const arpr__ray1 *q) {
  w->okx = arpr__q1(q->o[q->kx]); w->oky = arpr__q1(q->o[q->ky]); w->okz = arpr__q1(q->o[q->kz]);
  w->sx = arpr__q1(q->sx); w->sy = arpr__q1(q->sy); w->sz = arpr__q1(q->sz);
}

/* Lane by lane the operations of arpr__tri_wt1 in its order (the vertex
   planes per lane, the ray's constants broadcast), products through
   arpr__qmulx, exactly zero U, V or W recomputed in double, the error bound
   by arpr__wt_dtv_q: the same bits as arpr__tri_wt1 on each triangle. The
   lanes that pass go through arpr__accept1 in lane order (the winner does
   not depend on the order). Returns the lanes that hit; t, u, v in *out. */
static int arpr__block_wt(const float *b, uint32_t stride, uint32_t c, int n, const arpr__ray1 *q,
                          const arpr__bray *w, arpr__bwt_q *out) { /* stride: the block's triangle count */
  const float *p0 = b + c, *p1 = b + 3 * stride + c, *p2 = b + 6 * stride + c;
  size_t sx_ = q->kx * (size_t)stride, sy_ = q->ky * (size_t)stride, sz_ = q->kz * (size_t)stride;
  arpr__qf okx = w->okx, oky = w->oky, okz = w->okz, sx = w->sx, sy = w->sy, sz = w->sz;
  arpr__qf Akz = arpr__qsub(arpr__qldn(p0 + sz_, n), okz), Bkz = arpr__qsub(arpr__qldn(p1 + sz_, n), okz);
  arpr__qf Ckz = arpr__qsub(arpr__qldn(p2 + sz_, n), okz);
  arpr__qf Ax = arpr__qsub(arpr__qsub(arpr__qldn(p0 + sx_, n), okx), arpr__qmulx(sx, Akz));
  arpr__qf Ay = arpr__qsub(arpr__qsub(arpr__qldn(p0 + sy_, n), oky), arpr__qmulx(sy, Akz));
  arpr__qf Bx = arpr__qsub(arpr__qsub(arpr__qldn(p1 + sx_, n), okx), arpr__qmulx(sx, Bkz));
  arpr__qf By = arpr__qsub(arpr__qsub(arpr__qldn(p1 + sy_, n), oky), arpr__qmulx(sy, Bkz));
  arpr__qf Cx = arpr__qsub(arpr__qsub(arpr__qldn(p2 + sx_, n), okx), arpr__qmulx(sx, Ckz));
  arpr__qf Cy = arpr__qsub(arpr__qsub(arpr__qldn(p2 + sy_, n), oky), arpr__qmulx(sy, Ckz));
  return arpr__wt_solve_q(Ax, Ay, Bx, By, Cx, Cy, Akz, Bkz, Ckz, sz, arpr__q1(q->tmin), arpr__q1(q->t),
                          n >= ARPR__QL ? ARPR__QMASK : (1 << n) - 1, out);
}

#if ARPR__BACKEND >= 4
/* Lane by lane the operations of arpr__tri_mt1 in its order (the block's
   vertex planes per lane, the ray broadcast): the same bits per triangle.
   Lanes whose t lies outside [tmin, tcur] are dropped (they cannot win:
   arpr__wins). Returns the lanes that pass; t, u, v in *out. */
static int arpr__block_mt(const float *b, uint32_t stride, uint32_t c, int n, const arpr__ray1 *q,
                          arpr__bwt_q *out) { /* stride: the block's triangle count */
  const float *p = b + c;
  arpr__qf v0x = arpr__qldn(p, n), v0y = arpr__qldn(p + stride, n), v0z = arpr__qldn(p + 2 * stride, n);
  arpr__qf e1x = arpr__qsub(arpr__qldn(p + 3 * stride, n), v0x), e1y = arpr__qsub(arpr__qldn(p + 4 * stride, n), v0y);
  arpr__qf e1z = arpr__qsub(arpr__qldn(p + 5 * stride, n), v0z), e2x = arpr__qsub(arpr__qldn(p + 6 * stride, n), v0x);
  arpr__qf e2y = arpr__qsub(arpr__qldn(p + 7 * stride, n), v0y), e2z = arpr__qsub(arpr__qldn(p + 8 * stride, n), v0z);
  arpr__qf dx = arpr__q1(q->d[0]), dy = arpr__q1(q->d[1]), dz = arpr__q1(q->d[2]), zero = arpr__q1(0), one = arpr__q1(1);
  arpr__qf px = arpr__qsub(arpr__qmulx(dy, e2z), arpr__qmulx(dz, e2y));
  arpr__qf py = arpr__qsub(arpr__qmulx(dz, e2x), arpr__qmulx(dx, e2z));
  arpr__qf pz = arpr__qsub(arpr__qmulx(dx, e2y), arpr__qmulx(dy, e2x));
  arpr__qf det = arpr__qadd(arpr__qadd(arpr__qmulx(e1x, px), arpr__qmulx(e1y, py)), arpr__qmulx(e1z, pz));
  arpr__qf inv, tx, ty, tz, qx, qy, qz, u, v, t;
  int ok = (n >= ARPR__QL ? ARPR__QMASK : (1 << n) - 1) & ~arpr__qbits(arpr__qeq(det, zero)) &
           arpr__qbits(arpr__qeq(arpr__qsub(det, det), zero)); /* det 0, inf or NaN: no hit */
  if (!ok) return 0;
  inv = arpr__qdiv(one, det);
  tx = arpr__qsub(arpr__q1(q->o[0]), v0x);
  ty = arpr__qsub(arpr__q1(q->o[1]), v0y);
  tz = arpr__qsub(arpr__q1(q->o[2]), v0z);
  u = arpr__qmulx(arpr__qadd(arpr__qadd(arpr__qmulx(tx, px), arpr__qmulx(ty, py)), arpr__qmulx(tz, pz)), inv);
  ok &= arpr__qbits(arpr__qand(arpr__qle(zero, u), arpr__qle(u, one)));
  if (!ok) return 0;
  qx = arpr__qsub(arpr__qmulx(ty, e1z), arpr__qmulx(tz, e1y));
  qy = arpr__qsub(arpr__qmulx(tz, e1x), arpr__qmulx(tx, e1z));
  qz = arpr__qsub(arpr__qmulx(tx, e1y), arpr__qmulx(ty, e1x));
  v = arpr__qmulx(arpr__qadd(arpr__qadd(arpr__qmulx(dx, qx), arpr__qmulx(dy, qy)), arpr__qmulx(dz, qz)), inv);
  ok &= arpr__qbits(arpr__qand(arpr__qle(zero, v), arpr__qle(arpr__qadd(u, v), one)));
  if (!ok) return 0;
  t = arpr__qmulx(arpr__qadd(arpr__qadd(arpr__qmulx(e2x, qx), arpr__qmulx(e2y, qy)), arpr__qmulx(e2z, qz)), inv);
  ok &= ~arpr__qbits(arpr__qeq(t, zero)) & /* +-0: on the origin, either side */
        arpr__qbits(arpr__qand(arpr__qle(arpr__q1(q->tmin), t), arpr__qle(t, arpr__q1(q->t))));
  out->t = t;
  out->u = u;
  out->v = v;
  out->front = arpr__qbits(arpr__qlt(zero, det));
  return ok;
}
#endif

/* The whole block (ref, count) against ray q, with the watertight test or
   (moller) Moller-Trumbore, 4 triangles at a time (the scalar back end:
   one); 1 when an occlusion ray is done. */
ARPR__INLINE int arpr__block1_test(const arpr_scene *s, uint32_t ref, uint32_t count, arpr__ray1 *q,
                                   const arpr__bray *w, int moller) {
  const float *b = arpr__block(s, ref);
  uint32_t c;
#if ARPR__BACKEND < 4
  if (moller) { /* triangle by triangle as arpr__tri1 */
    for (c = 0; c < count; c++) {
      arpr__tri T;
      arpr__block_tri(b, count, c, &T);
      if (arpr__tri1(q, &T) && q->occlusion) return 1;
    }
    return 0;
  }
#endif
  for (c = 0; c < count; c += ARPR__QL) {
    arpr__bwt_q r;
    float tt[ARPR__QL], uu[ARPR__QL], vv[ARPR__QL];
    int n = count - c < ARPR__QL ? (int)(count - c) : ARPR__QL, ok;
#if ARPR__BACKEND >= 4
    ok = moller ? arpr__block_mt(b, count, c, n, q, &r) : arpr__block_wt(b, count, c, n, q, w, &r);
#else
    ok = arpr__block_wt(b, count, c, n, q, w, &r);
#endif
    if (!ok) continue;
    arpr__qst(tt, r.t); arpr__qst(uu, r.u); arpr__qst(vv, r.v);
    while (ok) {
      int l = arpr__ctz((unsigned)ok);
      ok &= ok - 1;
      if (arpr__accept1(q, arpr__block_id(b, count, c + (uint32_t)l), tt[l], uu[l], vv[l], (r.front >> l) & 1) &&
          q->occlusion)
        return 1;
    }
  }
  return 0;
}
static int arpr__block1(const arpr_scene *s, uint32_t ref, uint32_t count, arpr__ray1 *q, const arpr__bray *w) {
  return arpr__block1_test(s, ref, count, q, w, 0);
}
static int arpr__block1_mt(const arpr_scene *s, uint32_t ref, uint32_t count, arpr__ray1 *q, const arpr__bray *w) {
  return arpr__block1_test(s, ref, count, q, w, 1);
}

/* >>box: slab test of one ray and of W rays --------------------------------- */
/* Entry = max of the near slab distances and tlo; exit = min of the far ones
   (moved outward by a factor 1+2*gamma(3) when robust) and tcull. A ray
   parallel to a slab (d = +-0: infinite reciprocal) that starts exactly on
   one of its planes gets 0*inf = NaN: that axis then constrains nothing,
   as the ray stays on the (closed) slab; a denormal component's reciprocal
   is NaN already (arpr__box_rcp), so its axis constrains nothing either.
   The check only runs when the packet holds such a ray ("careful"). */
ARPR__INLINE void arpr__slab1(float t0, float t1, float *tn, float *tf) {
  if (t0 != t0 || t1 != t1) return;
  *tn = arpr__maxf(arpr__minf(t0, t1), *tn);
  *tf = arpr__minf(arpr__maxf(t0, t1), *tf);
}

ARPR__INLINE float arpr__robust_exit(float tf) {
  return arpr__maxf(tf * ARPR__ROBUST_SCALE, tf * (1.0f / ARPR__ROBUST_SCALE));
}

ARPR__INLINE int arpr__box1(const arpr__node *n, const arpr__ray1 *q, float *tnear) {
  const float *lo = arpr__node_lo(n), *hi = arpr__node_hi(n);
  float tn = q->tlo, tf = INFINITY, pad = q->pad;
  int k;
  if (arpr__node_empty(n)) { *tnear = INFINITY; return 0; }
  for (k = 0; k < 3; k++)
    arpr__slab1((lo[k] - (q->o[k] + pad)) * q->rcp[k], (hi[k] - (q->o[k] - pad)) * q->rcp[k], &tn, &tf);
  if (q->robust) tf = arpr__robust_exit(tf);
  *tnear = tn;
  return tn <= arpr__minf(tf, q->tcull);
}

#ifdef ARPR_STATS
/* arpr__box1 of record i of the working copy (the counters' checks). */
static int arpr__box1_at(const arpr__node *n, const arpr__rays *r, int i) {
  arpr__ray1 q;
  float tn;
  arpr__ray1_get(r, i, &q);
  return arpr__box1(n, &q, &tn);
}
#endif

/* The W rays at p as vectors, loaded once per SIMD traversal; flags:
   1 robust exit, 2 careful (see above). */
/* The near planes use origin + pad, the far planes origin - pad: the box
   grown by pad, whichever the direction's sign. */
typedef struct arpr__vray { arpr__vf ax, ay, az, bx, by, bz, rx, ry, rz, tlo; int flags; } arpr__vray;

ARPR__INLINE void arpr__vray_load(arpr__vray *v, const arpr__rays *r, int p) {
  arpr__vf pad = arpr__vld(r->pad + p), ox = arpr__vld(r->ox + p), oy = arpr__vld(r->oy + p), oz = arpr__vld(r->oz + p);
  v->ax = arpr__vadd(ox, pad); v->ay = arpr__vadd(oy, pad); v->az = arpr__vadd(oz, pad);
  v->bx = arpr__vsub(ox, pad); v->by = arpr__vsub(oy, pad); v->bz = arpr__vsub(oz, pad);
  v->rx = arpr__vld(r->rx + p); v->ry = arpr__vld(r->ry + p); v->rz = arpr__vld(r->rz + p);
  v->tlo = arpr__vld(r->tlo + p);
  v->flags = r->robust | r->careful << 1;
}

ARPR__INLINE void arpr__slabv(arpr__vf lo, arpr__vf hi, arpr__vf oa, arpr__vf ob, arpr__vf rcp,
                              int careful, arpr__vf *tn, arpr__vf *tf) {
  arpr__vf t0 = arpr__vmul(arpr__vsub(lo, oa), rcp), t1 = arpr__vmul(arpr__vsub(hi, ob), rcp);
  arpr__vf near = arpr__vmin(t0, t1), far = arpr__vmax(t0, t1);
  if (careful) {
    arpr__vm nan = arpr__vunord(t0, t1);
    near = arpr__vsel(nan, arpr__v1(-INFINITY), near);
    far = arpr__vsel(nan, arpr__v1(INFINITY), far);
  }
  *tn = arpr__vmax(near, *tn);
  *tf = arpr__vmin(far, *tf);
}

/* The end of every vector box test: the exit moved outward when robust,
   then entry <= min(exit, tcull). */
ARPR__INLINE arpr__vm arpr__vbox_hit(arpr__vf tn, arpr__vf tf, arpr__vf tcull, int robust,
                                     arpr__vf *tnear) {
  if (robust)
    tf = arpr__vmax(arpr__vmul(tf, arpr__v1(ARPR__ROBUST_SCALE)), arpr__vmul(tf, arpr__v1(1.0f / ARPR__ROBUST_SCALE)));
  *tnear = tn;
  return arpr__vle(tn, arpr__vmin(tf, tcull));
}

/* The W rays against the (not empty) box whose axis k spans lo[k * stride]
   .. hi[k * stride]: a binary node's box (stride 1) or a wide node's slot
   (its planes, stride 2S), by the same operations; flags: v->flags, or
   the same value as a constant. */
ARPR__INLINE arpr__vm arpr__boxvp(const float *lo, const float *hi, int stride, const arpr__vray *v, int flags,
                                  arpr__vf tcull, arpr__vf *tnear) {
  arpr__vf tn = v->tlo, tf = arpr__v1(INFINITY);
  int careful = flags & 2;
  arpr__slabv(arpr__v1(lo[0]), arpr__v1(hi[0]), v->ax, v->bx, v->rx, careful, &tn, &tf);
  arpr__slabv(arpr__v1(lo[stride]), arpr__v1(hi[stride]), v->ay, v->by, v->ry, careful, &tn, &tf);
  arpr__slabv(arpr__v1(lo[2 * stride]), arpr__v1(hi[2 * stride]), v->az, v->bz, v->rz, careful, &tn, &tf);
  return arpr__vbox_hit(tn, tf, tcull, flags & 1, tnear);
}

ARPR__INLINE arpr__vm arpr__boxvr(const arpr__node *n, const arpr__vray *v, arpr__vf tcull,
                                  arpr__vf *tnear) {
  arpr__vf inf = arpr__v1(INFINITY);
  if (arpr__node_empty(n)) { *tnear = inf; return arpr__vlt(inf, inf); }
  return arpr__boxvp(arpr__node_lo(n), arpr__node_hi(n), 1, v, v->flags, tcull, tnear);
}

/* A node's box for the packet sweeps: broadcast once per node and grown by
   the largest pad of the packet (more than each ray's own: conservative),
   so each group of rays is tested with its plain origins. */
typedef struct arpr__vbox { arpr__vf lo[3], hi[3]; int flags; } arpr__vbox;

ARPR__INLINE void arpr__vbox_load(arpr__vbox *b, const arpr__node *n, const arpr__rays *r) {
  int k;
  for (k = 0; k < 3; k++) {
    b->lo[k] = arpr__v1(arpr__node_lo(n)[k] - r->pad_max);
    b->hi[k] = arpr__v1(arpr__node_hi(n)[k] + r->pad_max);
  }
  b->flags = r->robust | r->careful << 1 | arpr__node_empty(n) << 2;
}

ARPR__INLINE arpr__vm arpr__boxg(const arpr__vbox *b, const arpr__rays *r, int p, arpr__vf *tnear) {
  arpr__vf tn = arpr__vld(r->tlo + p), tf = arpr__v1(INFINITY), ox = arpr__vld(r->ox + p);
  arpr__vf oy = arpr__vld(r->oy + p), oz = arpr__vld(r->oz + p);
  int careful = b->flags & 2;
  if (b->flags & 4) { *tnear = tf; return arpr__vlt(tf, tf); } /* empty */
  arpr__slabv(b->lo[0], b->hi[0], ox, ox, arpr__vld(r->rx + p), careful, &tn, &tf);
  arpr__slabv(b->lo[1], b->hi[1], oy, oy, arpr__vld(r->ry + p), careful, &tn, &tf);
  arpr__slabv(b->lo[2], b->hi[2], oz, oz, arpr__vld(r->rz + p), careful, &tn, &tf);
  return arpr__vbox_hit(tn, tf, arpr__vld(r->tcull + p), b->flags & 1, tnear);
}

ARPR__INLINE float arpr__dir(const arpr__rays *r, int axis, int i) {
  return axis == 0 ? r->dx[i] : (axis == 1 ? r->dy[i] : r->dz[i]);
}
ARPR__INLINE int arpr__tail(int n) { return n >= ARPR__W ? ARPR__WMASK : (1 << n) - 1; }
ARPR__INLINE int arpr__depth_bucket(int d) { return d < ARPR_STATS_DEPTHS ? d : ARPR_STATS_DEPTHS - 1; }

/* >>trav_single: one ray on the binary tree, scalar (SINGLE, branching 2) */
/* Both children are tested at their parent; the nearer is visited first and
   the farther pushed with its entry distance, so that a popped node that now
   lies beyond the (shortened) ray is dropped without a test. */
typedef struct arpr__sentry { uint32_t node; float tnear; int depth; } arpr__sentry;

/* The triangles first..first+count-1 against one ray; 1 when an occlusion
   ray is done. */
ARPR__INLINE int arpr__leaf1(const arpr_scene *s, arpr__ray1 *q, uint32_t first, uint32_t count) {
  uint32_t k;
  for (k = 0; k < count; k++) {
    arpr__tri tmp;
    if (arpr__tri1(q, arpr__leaf_tri(s, first, count, k, &tmp)) && q->occlusion) return 1;
  }
  return 0;
}

/* Every triangle of the scene against one ray, leaf by leaf in node order
   (the reference's brute force; a wide_only scene's leaves are its wide
   slots, the same leaves: the order does not change the answer). */
static void arpr__all1(const arpr_scene *s, arpr__ray1 *q) {
  uint32_t i;
  if (s->wide_only) {
    int S = (int)s->wide_slots, j;
    for (i = 0; i < s->wide_count; i++) {
      const float *nd = arpr__wnode(s, i);
      for (j = 0; j < S; j++) {
        uint32_t cnt = arpr__wcount(nd, j, S);
        if (cnt && arpr__leaf1(s, q, arpr__wchild(nd, j, S), cnt)) return;
      }
    }
    return;
  }
  for (i = 0; i <= s->info.node_count; i++) {
    const arpr__node *n = &s->nodes[i];
    if (arpr__node_count(n) && arpr__leaf1(s, q, arpr__node_first(n), arpr__node_count(n))) return;
  }
}

ARPR__NOINLINE void arpr__trace_single(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st) {
  const arpr__node *nodes = s->nodes, *n = nodes;
  arpr__sentry stack[ARPR_STACK_MAX + 1];
  int sp = 0, depth = 0;
  float tn, t0, t1;
  ARPR__STAT(st, box_tests, 1);
  if (!arpr__box1(n, q, &tn)) return;
  for (;;) {
    ARPR__STAT(st, traversal_steps, 1);
    ARPR__STAT(st, depth_active_rays[arpr__depth_bucket(depth)], 1);
    if (arpr__node_count(n)) {
      ARPR__STAT(st, primitive_visits, 1);
      ARPR__STAT(st, triangle_tests, arpr__node_count(n));
      if (arpr__leaf1(s, q, arpr__node_first(n), arpr__node_count(n))) return;
    } else {
      const arpr__node *c0 = &nodes[arpr__node_child(n, 0)], *c1 = &nodes[arpr__node_child(n, 1)];
      int h0 = arpr__box1(c0, q, &t0), h1 = arpr__box1(c1, q, &t1);
      ARPR__STAT(st, box_tests, 2);
      depth++;
      if (h0 && h1) {
        int swap = t1 < t0;
        stack[sp].node = arpr__node_child(n, !swap);
        stack[sp].tnear = swap ? t0 : t1;
        stack[sp++].depth = depth;
        n = swap ? c1 : c0;
        continue;
      }
      if (h0 || h1) { n = h0 ? c0 : c1; continue; }
    }
    do {
      if (!sp) return;
      sp--;
    } while (stack[sp].tnear > q->tcull);
    n = &nodes[stack[sp].node];
    depth = stack[sp].depth;
  }
}

/* >>trav_wide: one ray on the wide tree (ARPR_MODE_SINGLE, arpr_intersect1) */
/* All children of a node are tested in one SIMD step of ARPR__NL lanes (two
   for 8 slots on SSE): the same slab distances as arpr__box1, with the near
   and far plane of each axis chosen once per ray by the sign of the
   reciprocal direction (for lo <= hi, pad >= 0 and monotone rounding that
   is the min and the max arpr__box1 takes), the same NaN rule for rays with
   an infinite reciprocal, the same robust exit and culling distance; so
   every box is hit exactly when arpr__box1 hits it, except that watertight
   rays with tmin >= 0 take the fast robust exit (ARPR__WFASTEXIT below),
   which enters every box that holds one of their hits. The hit children are
   visited nearest first (insertion sort of the few hits; occlusion rays
   take them in slot order and stop at the first hit); a popped entry
   farther than the culling distance is dropped. */
#if ARPR__BACKEND == 16
typedef __m256 arpr__nf; /* 8 node lanes on the AVX-512 back end */
typedef __m256 arpr__nm;
ARPR__INLINE arpr__nf arpr__n1(float x) { return _mm256_set1_ps(x); }
ARPR__INLINE arpr__nf arpr__nld(const float *p) { return _mm256_loadu_ps(p); }
ARPR__INLINE void arpr__nst(float *p, arpr__nf v) { _mm256_storeu_ps(p, v); }
ARPR__INLINE arpr__nf arpr__nsub(arpr__nf a, arpr__nf b) { return _mm256_sub_ps(a, b); }
ARPR__INLINE arpr__nf arpr__nmul(arpr__nf a, arpr__nf b) { return _mm256_mul_ps(a, b); }
ARPR__INLINE arpr__nf arpr__nmin(arpr__nf a, arpr__nf b) { return _mm256_min_ps(a, b); }
ARPR__INLINE arpr__nf arpr__nmax(arpr__nf a, arpr__nf b) { return _mm256_max_ps(a, b); }
ARPR__INLINE arpr__nm arpr__nunord(arpr__nf a, arpr__nf b) { return _mm256_cmp_ps(a, b, _CMP_UNORD_Q); }
ARPR__INLINE arpr__nf arpr__nsel(arpr__nm m, arpr__nf a, arpr__nf b) { return _mm256_blendv_ps(b, a, m); }
ARPR__INLINE int arpr__nle_bits(arpr__nf a, arpr__nf b) { return _mm256_movemask_ps(_mm256_cmp_ps(a, b, _CMP_LE_OQ)); }
#else
typedef arpr__vf arpr__nf; /* the back end's own lanes (NL == W) */
typedef arpr__vm arpr__nm;
#define arpr__n1 arpr__v1
#define arpr__nld arpr__vld
#define arpr__nst arpr__vst
#define arpr__nsub arpr__vsub
#define arpr__nmul arpr__vmul
#define arpr__nmin arpr__vmin
#define arpr__nmax arpr__vmax
ARPR__INLINE arpr__nm arpr__nunord(arpr__nf a, arpr__nf b) { return arpr__vunord(a, b); }
ARPR__INLINE arpr__nf arpr__nsel(arpr__nm m, arpr__nf a, arpr__nf b) { return arpr__vsel(m, a, b); }
ARPR__INLINE int arpr__nle_bits(arpr__nf a, arpr__nf b) { return arpr__vbits(arpr__vle(a, b)); }
#endif

/* The fast robust exit (ARPR__WFASTEXIT): the far distances use the
   reciprocal times ARPR__ROBUST_FAR = (1 + 12 * 2^-24, at least
   ARPR__ROBUST_SCALE * (1 + 4 * 2^-24)), one multiply less per axis and
   none after the min, for watertight rays with tmin >= 0 and finite
   reciprocals. Such a far distance is never below the lower bound of the
   robust exit's (both round (plane - origin), the reciprocal and the
   product; the factor covers the one rounding more), so wherever the
   robust exit's proof holds for a positive exit this one does too. A
   negative exit may come out lower than the robust exit's, but then the
   box holds no hit of such a ray: the watertight test accepts t only when
   |t| > its error bound, so an accepted t >= tmin >= 0 has exact t > 0 and
   its box's exact exit is positive. The box decisions may differ from
   arpr__box1's in the last bits; the answers do not (the closest hit's
   boxes are entered either way). Both factors are a second guard: the
   robust test's pad (2^-18 of the larger of the scene's and the origin's
   magnitude) already moves every far plane by more than a few roundings
   of its distance (a build with the factor 0.999999 passes every test). */
#define ARPR__ROBUST_FAR 1.0000007152557373f

/* One ray's constants for the child tests, broadcast once per ray; tcull
   follows the ray's culling distance (set again after each leaf). */
typedef struct arpr__wray {
  arpr__nf on[3], of[3], rcp[3]; /* origins of the near and far planes */
  arpr__nf rcpf[3];              /* far planes' reciprocals (ARPR__WFASTEXIT) */
  arpr__nf tlo, tcull;
  size_t pn[3], pf[3];           /* byte offsets of each axis's near and far plane */
} arpr__wray;

ARPR__INLINE void arpr__wray_init(arpr__wray *w, const arpr__ray1 *q, int S) {
  int k;
  for (k = 0; k < 3; k++) {
    /* the reciprocal's sign is the direction's (d = -0 gives -inf), read
       from d, so that nothing here but the rcp broadcasts waits for the
       division */
    int neg = signbit(q->d[k]) != 0;
    /* lo planes use o + pad, hi planes o - pad: with p = pad signed as the
       reciprocal (never 0 or NaN on a valid ray), the near planes o + p and
       the far ones o - p, the same bits, without a branch on the sign */
    float p = copysignf(q->pad, q->d[k]);
    w->pn[k] = (size_t)(2 * k + neg) * (size_t)S * sizeof(float);
    w->pf[k] = (size_t)(2 * k + !neg) * (size_t)S * sizeof(float);
    w->on[k] = arpr__n1(q->o[k] + p);
    w->of[k] = arpr__n1(q->o[k] - p);
    w->rcp[k] = arpr__n1(q->rcp[k]);
    w->rcpf[k] = arpr__n1(q->rcp[k] * ARPR__ROBUST_FAR);
  }
  w->tlo = arpr__n1(q->tlo);
  w->tcull = arpr__n1(q->tcull);
}

/* Slots c..c+NL-1 of node nd: the hit mask, entry distances into tn[c..]. */
/* flags of the wide traversal: constants in its common variants */
#define ARPR__WROBUST 1
#define ARPR__WCAREFUL 2
#define ARPR__WOCCLUSION 4
#define ARPR__WFASTEXIT 8

/* Axis k's near and far slab distances of the slots at base. The three
   axes are written out as three calls with a constant k, not a loop:
   gcc -O2 keeps such a loop rolled (the offsets read from w each pass),
   which cost one-ray calls 13-28% against -O3 (bench/README.md). */
ARPR__INLINE void arpr__wide_axis(const char *base, const arpr__wray *w, int k, int flags, arpr__nf *t0,
                                  arpr__nf *t1) {
  *t0 = arpr__nmul(arpr__nsub(arpr__nld((const float *)(base + w->pn[k])), w->on[k]), w->rcp[k]);
  *t1 = arpr__nmul(arpr__nsub(arpr__nld((const float *)(base + w->pf[k])), w->of[k]),
                   (flags & ARPR__WFASTEXIT) ? w->rcpf[k] : w->rcp[k]);
  if (flags & ARPR__WCAREFUL) {
    arpr__nm nan = arpr__nunord(*t0, *t1);
    *t0 = arpr__nsel(nan, arpr__n1(-INFINITY), *t0);
    *t1 = arpr__nsel(nan, arpr__n1(INFINITY), *t1);
  }
}

ARPR__INLINE int arpr__wide_test(const float *nd, int c, const arpr__wray *w, int flags, float *tn) {
  const char *base = (const char *)(nd + c);
  arpr__nf tnear = w->tlo, tfar = w->tcull, x0, x1, y0, y1, z0, z1;
  arpr__wide_axis(base, w, 0, flags, &x0, &x1);
  arpr__wide_axis(base, w, 1, flags, &y0, &y1);
  arpr__wide_axis(base, w, 2, flags, &z0, &z1);
  tnear = arpr__nmax(arpr__nmax(x0, tnear), arpr__nmax(y0, z0));
  if ((flags & ARPR__WROBUST) && !(flags & ARPR__WFASTEXIT)) { /* min(exit, tcull) with the exit moved outward */
    arpr__nf f = arpr__nmin(x1, arpr__nmin(y1, z1));
    f = arpr__nmax(arpr__nmul(f, arpr__n1(ARPR__ROBUST_SCALE)), arpr__nmul(f, arpr__n1(1.0f / ARPR__ROBUST_SCALE)));
    tfar = arpr__nmin(f, tfar);
  } else {
    tfar = arpr__nmin(arpr__nmin(x1, tfar), arpr__nmin(y1, z1));
  }
  arpr__nst(tn + c, tnear);
  return arpr__nle_bits(tnear, tfar);
}

/* A stack entry holds a child's reference and size with its entry distance
   (12 bytes), so a pop goes straight to the child without reading its
   parent's slot again: one-ray calls on captured rays (Conference diffuse
   0/2, specular 5; Sponza diffuse 0/2; old and new in one process) +1-5%
   on intersection, -4 to +2% on occlusion, against entries that named the
   slot (8 bytes). */
typedef struct arpr__wentry { uint32_t ref, count; float tnear; } arpr__wentry;

/* Sorts e[0..n) so that the nearest entry is on top (last). */
ARPR__INLINE void arpr__wsort(arpr__wentry *e, int n) {
  int i, j;
  for (i = 1; i < n; i++) {
    arpr__wentry x = e[i];
    for (j = i; j > 0 && e[j - 1].tnear < x.tnear; j--) e[j] = e[j - 1];
    e[j] = x;
  }
}

/* Writes slot j of node nd with entry distance tnear into *e; 0 when the
   slot is empty (the entry is then not to be counted). */
ARPR__INLINE int arpr__wput(arpr__wentry *e, const float *nd, int j, int S, float tnear) {
  e->ref = arpr__wchild(nd, j, S);
  e->count = arpr__wcount(nd, j, S);
  e->tnear = tnear;
  return e->ref != ARPR__EMPTY;
}

/* Pushes the hit children of node nd (mask m, distances tn) but empty
   slots, in slot order (the last on top); returns the entries pushed. */
ARPR__INLINE int arpr__wpush(const float *nd, int S, int m, const float *tn, arpr__wentry *top) {
  int n = 0;
  while (m) {
    int j = arpr__ctz((unsigned)m);
    m &= m - 1;
    n += arpr__wput(&top[n], nd, j, S, tn[j]);
  }
  return n;
}

/* Wide node i when S is the scene's slot count (a constant or not). */
ARPR__INLINE const float *arpr__wnode_s(const arpr_scene *s, uint32_t i, int S) {
  return s->wide + (size_t)i * 8 * (size_t)S;
}

/* The loop visits inner nodes until it holds a leaf: one hit child is
   taken at once, two are ordered (the farther pushed), more are pushed and
   sorted (occlusion rays: the hit children from the last slot to the
   first, the likeliest to stop the ray soonest first, >>occlusion_order);
   an empty slot (reference ARPR__EMPTY: planes +-inf, hit only by a ray whose
   direction flushed to zero) is never pushed and ends the
   descent when it is the one taken. */
ARPR__INLINE void arpr__trace_wide(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, int S, int flags,
                                   uint32_t ref, uint32_t count) { /* from (ref, count); the root: (0, 0) */
  /* on arrival at a node at most its acc entries are pending, and the
     collapse keeps acc + used - 1 <= ARPR__WSTACK (arpr_scene_validate
     checks it); a push of n <= used hit children may write one entry more,
     for an empty slot among them, so the highest index written is
     pending + n <= acc + used <= ARPR__WSTACK + 1 */
  arpr__wentry stack[ARPR__WSTACK + 2];
  arpr__wray w;
  arpr__bray bw;
  float tn[8];
  int sp = 0, c, m, n;
  arpr__wray_init(&w, q, S);
  arpr__bray_init(&bw, q);
  for (;;) {
    while (!count && ref != ARPR__EMPTY) {
      const float *nd = arpr__wnode_s(s, ref, S);
      ARPR__STAT(st, traversal_steps, 1);
      /* the used slots come first: a test group that starts empty ends them (SSE +0.5-2%, scalar +1-5%) */
      m = arpr__wide_test(nd, 0, &w, flags, tn);
      for (c = ARPR__NL; c < S && c < 8 && arpr__wchild(nd, c, S) != ARPR__EMPTY; c += ARPR__NL) /* S <= 8 */
        m |= arpr__wide_test(nd, c, &w, flags, tn) << c;
      ARPR__STAT(st, box_tests, (c + ARPR__NL - 1) / ARPR__NL); /* the tests of up to NL slots made */
      if (!m) goto pop;
      c = arpr__ctz((unsigned)m);
      m &= m - 1;
      if (!m) { /* one child hit: straight there */
        ref = arpr__wchild(nd, c, S);
        count = arpr__wcount(nd, c, S);
        continue;
      }
      if (!(m & (m - 1))) { /* two: the farther pushed, on to the nearer */
        int b = arpr__ctz((unsigned)m), t;
        if ((flags & ARPR__WOCCLUSION) || tn[b] < tn[c]) { t = c; c = b; b = t; } /* occlusion: the last slot */
        sp += arpr__wput(&stack[sp], nd, b, S, tn[b]);
        ref = arpr__wchild(nd, c, S);
        count = arpr__wcount(nd, c, S);
        continue;
      }
      n = arpr__wpush(nd, S, m | (1 << c), tn, stack + sp);
      if (!n) goto pop;
      if (!(flags & ARPR__WOCCLUSION)) arpr__wsort(stack + sp, n);
      sp += n - 1;
      ref = stack[sp].ref; count = stack[sp].count;
    }
    if (count) {
      ARPR__STAT(st, traversal_steps, 1);
      ARPR__STAT(st, primitive_visits, 1);
      ARPR__STAT(st, triangle_tests, count);
      if (q->moller ? arpr__block1_mt(s, ref, count, q, &bw) : arpr__block1(s, ref, count, q, &bw)) return;
      w.tcull = arpr__n1(q->tcull);
    }
  pop:
    do {
      if (!sp) return;
      sp--;
    } while (stack[sp].tnear > q->tcull);
    ref = stack[sp].ref; count = stack[sp].count;
  }
}

ARPR__INLINE int arpr__wflags(const arpr__ray1 *q) {
  int fast = q->robust && !q->moller && !q->careful && q->tmin >= 0;
  return (q->robust ? ARPR__WROBUST : 0) | (q->careful ? ARPR__WCAREFUL : 0) | (q->occlusion ? ARPR__WOCCLUSION : 0) |
         (fast ? ARPR__WFASTEXIT : 0);
}

/* The wide traversal of the common cases (the default slot count, robust
   box test, no infinite reciprocal: constants, so the child loop unrolls
   and no flag is tested per node) and of any other; each in its own frame
   (not inlined into arpr__trace1, where a compiler may give all frames
   room at once). */
ARPR__NOINLINE void arpr__trace_wide_hit(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                         uint32_t count) {
  arpr__trace_wide(s, q, st, ARPR__BRANCH_DEFAULT, ARPR__WROBUST | ARPR__WFASTEXIT, ref, count);
}
ARPR__NOINLINE void arpr__trace_wide_occ(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                         uint32_t count) {
  arpr__trace_wide(s, q, st, ARPR__BRANCH_DEFAULT, ARPR__WROBUST | ARPR__WFASTEXIT | ARPR__WOCCLUSION, ref, count);
}
/* the robust box test without the fast exit (Moller-Trumbore scenes, rays
   with tmin < 0) and the plain one: slower than the fast exit, but with
   the flags and slot count constant as well (the variable-flag loop cost
   the plain box test 11-22% and Moller-Trumbore scenes about 10% against
   these, bench/ACCURACY.md) */
ARPR__NOINLINE void arpr__trace_wide_rhit(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                          uint32_t count) {
  arpr__trace_wide(s, q, st, ARPR__BRANCH_DEFAULT, ARPR__WROBUST, ref, count);
}
ARPR__NOINLINE void arpr__trace_wide_rocc(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                          uint32_t count) {
  arpr__trace_wide(s, q, st, ARPR__BRANCH_DEFAULT, ARPR__WROBUST | ARPR__WOCCLUSION, ref, count);
}
ARPR__NOINLINE void arpr__trace_wide_phit(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                          uint32_t count) {
  arpr__trace_wide(s, q, st, ARPR__BRANCH_DEFAULT, 0, ref, count);
}
ARPR__NOINLINE void arpr__trace_wide_pocc(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                          uint32_t count) {
  arpr__trace_wide(s, q, st, ARPR__BRANCH_DEFAULT, ARPR__WOCCLUSION, ref, count);
}
ARPR__NOINLINE void arpr__trace_wide_any(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref,
                                         uint32_t count) {
  arpr__trace_wide(s, q, st, (int)s->wide_slots, arpr__wflags(q), ref, count);
}

/* One ray through the wide tree from slot target (ref, count): the root
   (0, 0), or a subtree (SIMD's switch to the one-ray kernel). */
static void arpr__trace1_from(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st, uint32_t ref, uint32_t count) {
  int f = arpr__wflags(q), occ = f & ARPR__WOCCLUSION;
  if (s->wide_slots != ARPR__BRANCH_DEFAULT) {
    arpr__trace_wide_any(s, q, st, ref, count);
    return;
  }
  switch (f & ~ARPR__WOCCLUSION) {
  case ARPR__WROBUST | ARPR__WFASTEXIT:
    if (occ) arpr__trace_wide_occ(s, q, st, ref, count);
    else arpr__trace_wide_hit(s, q, st, ref, count);
    break;
  case ARPR__WROBUST:
    if (occ) arpr__trace_wide_rocc(s, q, st, ref, count);
    else arpr__trace_wide_rhit(s, q, st, ref, count);
    break;
  case 0:
    if (occ) arpr__trace_wide_pocc(s, q, st, ref, count);
    else arpr__trace_wide_phit(s, q, st, ref, count);
    break;
  default: /* an infinite reciprocal (ARPR__WCAREFUL) */
    arpr__trace_wide_any(s, q, st, ref, count);
  }
}

/* One ray, whole: the wide tree when the scene has one, else the binary. */
static void arpr__trace1(const arpr_scene *s, arpr__ray1 *q, arpr_stats *st) {
  if (!s->wide) arpr__trace_single(s, q, st);
  else arpr__trace1_from(s, q, st, 0, 0);
}

/* Record i of a working copy goes on alone from (ref, count) of the wide
   tree (SIMD's switch to the one-ray kernel); 1 when it is an occlusion
   ray that is now done. */
static int arpr__ray_alone(arpr__rays *r, int i, uint32_t ref, uint32_t count) {
  arpr__ray1 q;
  arpr__ray1_get(r, i, &q);
  arpr__trace1_from(r->scene, &q, r->stats, ref, count);
  arpr__ray1_put(r, i, &q);
  return r->occlusion && q.hit;
}

/* >>trav_simd: W rays at a time, descending where any of them hits ------- */
/* Two traversals of one register of rays. On the binary tree (scenes of
   branching 2, and the continuation of PACKET, ADAPTIVE and EXACT from a
   binary node): child pairs as above, with the lanes that hit each child
   and their entry distances on the stack; the nearer child is the one
   most lanes enter first. On the wide tree (ARPR_MODE_SIMD from the root
   of a scene that has one): arpr__trace_simd_wide below. */
typedef struct arpr__ventry { arpr__vf tnear; uint32_t node; int mask, depth; } arpr__ventry;

/* The lanes m of the W rays at p against the leaf (first, count) (a
   binary leaf, or a leaf slot of the wide tree: its block); returns the
   lanes an occlusion ray is done in. */
static int arpr__simd_tris(arpr__rays *r, uint32_t first, uint32_t c, int p, int m) {
  uint32_t k;
  int done = 0;
  ARPR__STAT(r->stats, primitive_visits, 1);
  ARPR__STAT(r->stats, triangle_tests, c);
  for (k = 0; k < c && m; k++) {
    int got = arpr__leaf_triv(r, first, c, k, p, m);
    if (r->occlusion) { done |= got; m &= ~got; }
  }
  return done;
}

static int arpr__simd_leaf(arpr__rays *r, const arpr__node *n, int p, int m) {
  return arpr__simd_tris(r, arpr__node_first(n), arpr__node_count(n), p, m);
}

#ifdef ARPR_STATS
/* A packet mode continuing as SIMD traversal, in the simulated-width counters:
   its groups stay W wide, so each test is one test at every width; a box
   counts when a lane hits it, a leaf for its tested lanes. */
static void arpr__sim_group(arpr_stats *st, int hits, uint32_t tris) {
  int w;
  if (!st || !hits) return;
  for (w = 0; w < ARPR_STATS_WIDTHS; w++) {
    if (tris) st->sim_leaf_tests[w] += tris;
    else st->sim_box_tests[w] += 1;
  }
  if (tris) st->sim_leaf_scalar += (uint64_t)hits * tris;
  else st->sim_box_scalar += (uint64_t)hits;
}
#define ARPR__SIM_GROUP(on, st, hits, tris) do { if (on) arpr__sim_group(st, hits, tris); } while (0)
/* A ray traced alone (ADAPTIVE's hybrid), in the same counters:
   every node it visited since (steps, tris) is a box it hit, tested once at
   every width, and every triangle test one leaf test. */
static void arpr__sim_ray(arpr_stats *st, uint64_t steps, uint64_t tris) {
  int w;
  if (!st) return;
  steps = st->traversal_steps - steps;
  tris = st->triangle_tests - tris;
  for (w = 0; w < ARPR_STATS_WIDTHS; w++) { st->sim_box_tests[w] += steps; st->sim_leaf_tests[w] += tris; }
  st->sim_box_scalar += steps;
  st->sim_leaf_scalar += tris;
}
#else
#define ARPR__SIM_GROUP(on, st, hits, tris) ((void)(on))
#endif

/* sim: count in the simulated-width counters (a packet mode's continuation) */
static void arpr__trace_simd(arpr__rays *r, int p, int lanes, uint32_t start, int depth, int sim) {
  const arpr__node *nodes = r->scene->nodes, *n = &nodes[start];
  arpr__ventry stack[ARPR_STACK_MAX + 1];
  int sp = 0, m;
  arpr__vf tn, t0, t1, tc = arpr__vld(r->tcull + p);
  arpr__vray v;
  arpr__vray_load(&v, r, p);
  ARPR__STAT(r->stats, box_tests, 1);
  m = arpr__vbits(arpr__boxvr(n, &v, tc, &tn)) & lanes;
  if (!m) return;
  for (;;) {
    ARPR__STAT(r->stats, traversal_steps, 1);
    ARPR__STAT(r->stats, depth_active_rays[arpr__depth_bucket(depth)], arpr__popcount((unsigned)m));
    if (arpr__node_count(n)) {
      ARPR__SIM_GROUP(sim, r->stats, arpr__popcount((unsigned)m), arpr__node_count(n));
      lanes &= ~arpr__simd_leaf(r, n, p, m);
      if (!lanes) return;
      tc = arpr__vld(r->tcull + p);
    } else {
      const arpr__node *c0 = &nodes[arpr__node_child(n, 0)], *c1 = &nodes[arpr__node_child(n, 1)];
      int m0 = arpr__vbits(arpr__boxvr(c0, &v, tc, &t0)) & lanes;
      int m1 = arpr__vbits(arpr__boxvr(c1, &v, tc, &t1)) & lanes;
      ARPR__STAT(r->stats, box_tests, 2);
      ARPR__SIM_GROUP(sim, r->stats, arpr__popcount((unsigned)m0), 0);
      ARPR__SIM_GROUP(sim, r->stats, arpr__popcount((unsigned)m1), 0);
      depth++;
      if (m0 && m1) {
        int both = m0 & m1, first1 = arpr__vbits(arpr__vlt(t1, t0)) & both;
        int swap = 2 * arpr__popcount((unsigned)first1) > arpr__popcount((unsigned)both);
        stack[sp].node = arpr__node_child(n, !swap);
        stack[sp].tnear = swap ? t0 : t1;
        stack[sp].mask = swap ? m0 : m1;
        stack[sp++].depth = depth;
        n = swap ? c1 : c0;
        m = swap ? m1 : m0;
        continue;
      }
      if (m0 || m1) { n = m0 ? c0 : c1; m = m0 | m1; continue; }
    }
    do {
      if (!sp) return;
      sp--;
      m = stack[sp].mask & lanes &
          arpr__vbits(arpr__vle(stack[sp].tnear, tc));
    } while (!m);
    n = &nodes[stack[sp].node];
    depth = stack[sp].depth;
  }
}

/* W rays on the wide tree (ARPR_MODE_SIMD on a scene that has one). At a
   node the lanes that entered it are tested against every slot by the
   binary traversal's box test (arpr__boxvp: the same operations, and the
   wide slots hold the binary boxes), so a lane enters a slot exactly when
   it would enter that binary node; the slots whose box is empty (unused:
   +inf..-inf, or lo > hi) are masked by one compare of the x planes (no
   branch per slot). The hit children are visited in the order of their
   nearest entry over the lanes that hit them (occlusion rays: from the
   last slot to the first, >>occlusion_order);
   the others are pushed with their lanes and entry distances, farthest first, and a popped entry keeps the lanes
   still live whose entry is within their culling distance. An occlusion
   ray's culling distance never falls while it is live (its first accepted
   hit ends it and leaves the lanes; a lane that starts dead, a padding or
   done record, has tlo = FLT_MAX and enters no box), so occlusion entries
   keep no distances and are not culled again at the pop (in one process
   on the captured Conference diffuse-2 shadow rays, 16 lanes: SIMD +3.4%,
   ADAPTIVE +3.5%, AUTO +4.2%; SSE SIMD +4.9%; the same change measured
   level in the one-ray kernel and is not made there, nor in the binary
   tree's arpr__trace_simd). A leaf slot's
   block is tested triangle by triangle, read in place (arpr__leaf_triv).
   Once at most ARPR__SIMD_ALONE lanes enter an inner node, each goes on
   alone from it with the one-ray kernel (Benthin et al. 2012's hybrid;
   in-process on captured Conference rays: +9-15% on SSE, +12-18% with 16
   lanes over the group going on), except in a packet mode's continuation
   (sim), which keeps its simulated-width counts. Pushes at a node are at
   most its used slots - 1, so the
   stack holds ARPR__WSTACK entries (the bound the build keeps along every
   path, >>bvh_wide); the entry distances are kept apart from the rest
   (W floats each, no padding to the vector's alignment).
   Measured against the binary tree's SIMD traversal (Conference, captured
   2-bounce diffuse and 5-bounce specular rays, packets of 64, both in one
   process, gcc 12 -O3, two runs): SSE intersection +6-14%, occlusion
   +25-33%; AVX-512 (-march=native) +5-12% and +20-25%. Against SINGLE
   (the one-ray kernel on the wide tree) of the same build it is slower on
   SSE (intersection 2-17%, occlusion 4-11%) and even on AVX-512
   (intersection -5% to +20%, occlusion -6% to +11%). */
typedef struct arpr__wsentry { uint32_t ref, count; int mask, depth; } arpr__wsentry;
#ifndef ARPR__SIMD_ALONE
#define ARPR__SIMD_ALONE (ARPR__W >= 16 ? 4 : 2)
#endif

/* The slots of wide node nd whose box is not empty (lo x <= hi x). */
ARPR__INLINE int arpr__wused(const float *nd, int S) {
  int c, m = 0;
  for (c = 0; c < S; c += ARPR__NL) m |= arpr__nle_bits(arpr__nld(nd + c), arpr__nld(nd + S + c)) << c;
  return m;
}

/* The order o[0..n) of the hit children by key[] (the nearest entry over
   their lanes), the farthest first (the vectors stay where they are). */
ARPR__INLINE void arpr__wsimd_sort(int *o, const float *key, int n) {
  int a, b;
  for (a = 0; a < n; a++) o[a] = a;
  for (a = 1; a < n; a++) {
    int oa = o[a];
    for (b = a; b > 0 && key[o[b - 1]] < key[oa]; b--) o[b] = o[b - 1];
    o[b] = oa;
  }
}

/* From (ref, count): the root (0, 0), or a slot's subtree for the packet
   modes' continuation (sim: count in the simulated-width counters). */
ARPR__INLINE void arpr__trace_simd_wide(arpr__rays *r, int p, int lanes, int S, int flags, uint32_t ref,
                                        uint32_t count, int depth, int sim) {
  const arpr_scene *s = r->scene;
  arpr__vf stn[ARPR__WSTACK], ctn[8];
  arpr__wsentry se[ARPR__WSTACK];
  int cj[8], cm[8], o[8];
  float key[8];
  arpr__vf tc = arpr__vld(r->tcull + p);
  arpr__vray v;
  int sp = 0, m = lanes;
  arpr__vray_load(&v, r, p);
  for (;;) {
    ARPR__STAT(r->stats, traversal_steps, 1);
    ARPR__STAT(r->stats, depth_active_rays[arpr__depth_bucket(depth)], arpr__popcount((unsigned)m));
    if (count) {
      ARPR__SIM_GROUP(sim, r->stats, arpr__popcount((unsigned)m), count);
      lanes &= ~arpr__simd_tris(r, ref, count, p, m);
      if (!lanes) return;
      tc = arpr__vld(r->tcull + p);
    } else if (arpr__popcount((unsigned)m) <= ARPR__SIMD_ALONE && ARPR__W > 1 && !sim) { /* few lanes: alone */
      int mm = m;
      while (mm) {
        int l = arpr__ctz((unsigned)mm);
        mm &= mm - 1;
        if (arpr__ray_alone(r, p + l, ref, count)) lanes &= ~(1 << l);
      }
      if (!lanes) return;
      tc = arpr__vld(r->tcull + p);
    } else {
      const float *nd = arpr__wnode_s(s, ref, S);
      int used = arpr__wused(nd, S), n = 0, j;
      ARPR__STAT(r->stats, box_tests, arpr__popcount((unsigned)used));
      for (j = 0; j < S; j++) { /* every slot (no branch per slot), the unused masked */
        int mj = arpr__vbits(arpr__boxvp(nd + j, nd + S + j, 2 * S, &v, flags, tc, &ctn[n])) & m & -((used >> j) & 1);
        ARPR__SIM_GROUP(sim && ((used >> j) & 1), r->stats, arpr__popcount((unsigned)mj), 0);
        cj[n] = j; cm[n] = mj;
        n += mj != 0;
      }
      depth++;
      if (n) {
        int i;
        if (n > 1 && !r->occlusion) {
          for (i = 0; i < n; i++) key[i] = arpr__vminof(ctn[i], cm[i]);
          arpr__wsimd_sort(o, key, n);
        } else {
          for (i = 0; i < n; i++) o[i] = i; /* the last slot taken first */
        }
        for (i = 0; i < n - 1; i++) {
          if (!r->occlusion) stn[sp] = ctn[o[i]]; /* occlusion: no distances (above) */
          se[sp].ref = arpr__wchild(nd, cj[o[i]], S);
          se[sp].count = arpr__wcount(nd, cj[o[i]], S);
          se[sp].mask = cm[o[i]];
          se[sp++].depth = depth;
        }
        i = o[n - 1];
        ref = arpr__wchild(nd, cj[i], S);
        count = arpr__wcount(nd, cj[i], S);
        m = cm[i];
        continue;
      }
    }
    do {
      if (!sp) return;
      sp--;
      m = se[sp].mask & lanes;
      if (!r->occlusion) m &= arpr__vbits(arpr__vle(stn[sp], tc));
    } while (!m);
    ref = se[sp].ref;
    count = se[sp].count;
    depth = se[sp].depth;
  }
}

/* The wide SIMD traversal of the common case (the default slot count,
   robust box test, no infinite reciprocal: constants) and of any other,
   each in its own frame. */
ARPR__NOINLINE void arpr__trace_simd_wide_def(arpr__rays *r, int p, int lanes, uint32_t ref, uint32_t count,
                                              int depth, int sim) {
  arpr__trace_simd_wide(r, p, lanes, ARPR__BRANCH_DEFAULT, 1, ref, count, depth, sim);
}
ARPR__NOINLINE void arpr__trace_simd_wide_any(arpr__rays *r, int p, int lanes, uint32_t ref, uint32_t count,
                                              int depth, int sim) {
  arpr__trace_simd_wide(r, p, lanes, (int)r->scene->wide_slots, r->robust | r->careful << 1, ref, count, depth, sim);
}

/* The W rays at p through the wide tree from (ref, count) (the root: 0, 0). */
static void arpr__trace_simd_from(arpr__rays *r, int p, int lanes, uint32_t ref, uint32_t count, int depth, int sim) {
  if (r->scene->wide_slots == ARPR__BRANCH_DEFAULT && r->robust && !r->careful)
    arpr__trace_simd_wide_def(r, p, lanes, ref, count, depth, sim);
  else arpr__trace_simd_wide_any(r, p, lanes, ref, count, depth, sim);
}

/* ARPR_MODE_SIMD: the W rays at p from the root, of the wide tree when the
   scene has one, else of the binary tree. */
static void arpr__trace_simd_root(arpr__rays *r, int p, int lanes) {
  if (!r->scene->wide) arpr__trace_simd(r, p, lanes, 0, 0, 0);
  else arpr__trace_simd_from(r, p, lanes, 0, 0, 0, 0);
}

/* >>interval: the interval-arithmetic ray of a packet ------------------------ */
/* Bounds of the rays of a range: origins, directions, reciprocal directions
   (only for axes where every direction has one sign and a finite
   reciprocal: sgn = +1 or -1; sgn = 0 means the axis constrains nothing),
   and the ray segments [s0, s1] in which hits still matter. With tight
   bounds the origins are first moved to their entry points into the node
   (s measured from there). Every bound is widened outward (arpr__down/up),
   so the all-miss test is conservative in floating point. */
typedef struct arpr__ia {
  float olo[3], ohi[3], dlo[3], dhi[3], rlo[3], rhi[3];
  int sgn[3];
  float s0lo, s1hi; /* all-miss: every segment lies inside [s0lo, s1hi] */
  float s0hi, s1lo; /* all-hit: every segment contains [s0hi, s1lo] */
} arpr__ia;

static void arpr__ia_axis(arpr__ia *I, int a, float lo, float hi, float dlo, float dhi) {
  I->olo[a] = arpr__down(lo); I->ohi[a] = arpr__up(hi);
  I->dlo[a] = dlo; I->dhi[a] = dhi;
  I->sgn[a] = dlo > 0 ? 1 : (dhi < 0 ? -1 : 0);
  I->rlo[a] = arpr__down(1.0f / dhi);
  I->rhi[a] = arpr__up(1.0f / dlo);
  if (!arpr__finitef(I->rlo[a]) || !arpr__finitef(I->rhi[a])) I->sgn[a] = 0;
}

/* Lane-wise min/max into an accumulator, invalid lanes left out. */
ARPR__INLINE arpr__vf arpr__vacc_min(arpr__vm valid, arpr__vf x, arpr__vf acc) {
  return arpr__vmin(arpr__vsel(valid, x, arpr__v1(INFINITY)), acc);
}
ARPR__INLINE arpr__vf arpr__vacc_max(arpr__vm valid, arpr__vf x, arpr__vf acc) {
  return arpr__vmax(arpr__vsel(valid, x, arpr__v1(-INFINITY)), acc);
}
static float arpr__hmin(arpr__vf v) {
  float a[ARPR__W], m;
  int l;
  arpr__vst(a, v);
  for (m = a[0], l = 1; l < ARPR__W; l++) m = arpr__minf(a[l], m);
  return m;
}
static float arpr__hmax(arpr__vf v) {
  float a[ARPR__W], m;
  int l;
  arpr__vst(a, v);
  for (m = a[0], l = 1; l < ARPR__W; l++) m = arpr__maxf(a[l], m);
  return m;
}

/* Shift of each ray's origin for tight bounds: a little before its entry
   point (the computed entry may be late), never before tlo. */
ARPR__INLINE arpr__vf arpr__ia_shift(const arpr__rays *r, const float *tn, int p) {
  arpr__vf t = arpr__vld(tn + p), tlo = arpr__vld(r->tlo + p);
  arpr__vf sh = arpr__vmax(arpr__vsub(t, arpr__vmul(arpr__vabs(t), arpr__v1(ARPR__WIDEN_REL * 4.0f))), tlo);
  return arpr__vsel(arpr__veq(arpr__vsub(sh, sh), arpr__v1(0)), sh, arpr__v1(0));
}

/* tn: entry distances into the current node, or NULL for loose bounds. The
   moved points and shifted segments are rounded, so each is padded by a
   bound on its error relative to the magnitudes of its terms. */
static void arpr__ia_compute(arpr__ia *I, const arpr__rays *r, const float *tn, int first,
                             int last) {
  const float *oa[3], *da[3];
  arpr__vf lo[3], hi[3], dlo[3], dhi[3], rel = arpr__v1(ARPR__WIDEN_REL);
  arpr__vf s0lo = arpr__v1(INFINITY), s0hi = arpr__v1(-INFINITY);
  arpr__vf s1lo = arpr__v1(INFINITY), s1hi = arpr__v1(-INFINITY);
  int p, a;
  oa[0] = r->ox; oa[1] = r->oy; oa[2] = r->oz;
  da[0] = r->dx; da[1] = r->dy; da[2] = r->dz;
  for (a = 0; a < 3; a++) {
    lo[a] = dlo[a] = arpr__v1(INFINITY);
    hi[a] = dhi[a] = arpr__v1(-INFINITY);
  }
  for (p = first; p < last; p += ARPR__W) {
    arpr__vm valid = arpr__vlanes(arpr__tail(last - p));
    arpr__vf tlo = arpr__vld(r->tlo + p), tc = arpr__vld(r->tcull + p);
    arpr__vf sh = tn ? arpr__ia_shift(r, tn, p) : arpr__v1(0), ash = arpr__vabs(sh);
    arpr__vf s0 = arpr__vsub(arpr__vsub(tlo, sh), arpr__vmul(arpr__vadd(arpr__vabs(tlo), ash), rel));
    arpr__vf s1 = arpr__vadd(arpr__vsub(tc, sh), arpr__vmul(arpr__vadd(arpr__vabs(tc), ash), rel));
    /* hits before the node's entry are outside it and all its children */
    if (tn) s0 = arpr__vmax(s0, arpr__v1(0));
    s0lo = arpr__vacc_min(valid, s0, s0lo); s0hi = arpr__vacc_max(valid, s0, s0hi);
    s1lo = arpr__vacc_min(valid, s1, s1lo); s1hi = arpr__vacc_max(valid, s1, s1hi);
    for (a = 0; a < 3; a++) {
      arpr__vf o = arpr__vld(oa[a] + p), d = arpr__vld(da[a] + p), sd = arpr__vmul(sh, d);
      arpr__vf m = arpr__vadd(o, sd);
      arpr__vf pad = arpr__vadd(arpr__vmul(arpr__vadd(arpr__vabs(o), arpr__vabs(sd)), rel), arpr__vld(r->pad + p));
      lo[a] = arpr__vacc_min(valid, arpr__vsub(m, pad), lo[a]);
      hi[a] = arpr__vacc_max(valid, arpr__vadd(m, pad), hi[a]);
      dlo[a] = arpr__vacc_min(valid, d, dlo[a]);
      dhi[a] = arpr__vacc_max(valid, d, dhi[a]);
    }
  }
  for (a = 0; a < 3; a++)
    arpr__ia_axis(I, a, arpr__hmin(lo[a]), arpr__hmax(hi[a]), arpr__hmin(dlo[a]), arpr__hmax(dhi[a]));
  I->s0lo = arpr__down(arpr__hmin(s0lo)); I->s1hi = arpr__up(arpr__hmax(s1hi));
  I->s0hi = arpr__hmax(s0hi); I->s1lo = arpr__hmin(s1lo);
}

ARPR__INLINE float arpr__min4(float a, float b, float c, float d) {
  return arpr__minf(arpr__minf(a, b), arpr__minf(c, d));
}
ARPR__INLINE float arpr__max4(float a, float b, float c, float d) {
  return arpr__maxf(arpr__maxf(a, b), arpr__maxf(c, d));
}

/* Range of (plane - O) * R over the interval ray on axis a. */
static void arpr__ia_plane(const arpr__ia *I, int a, float plane, float *lo, float *hi) {
  float n0 = plane - I->ohi[a], n1 = plane - I->olo[a];
  *lo = arpr__down(arpr__min4(n0 * I->rlo[a], n0 * I->rhi[a], n1 * I->rlo[a], n1 * I->rhi[a]));
  *hi = arpr__up(arpr__max4(n0 * I->rlo[a], n0 * I->rhi[a], n1 * I->rlo[a], n1 * I->rhi[a]));
}

/* 1 when no ray of the interval ray can hit the box within its segment. */
static int arpr__ia_all_miss(const arpr__ia *I, const arpr__node *n) {
  float tn = I->s0lo, tf = I->s1hi, lo, hi;
  int a;
  if (arpr__node_empty(n)) return 1;
  for (a = 0; a < 3; a++) {
    if (!I->sgn[a]) continue;
    arpr__ia_plane(I, a, I->sgn[a] > 0 ? arpr__node_lo(n)[a] : arpr__node_hi(n)[a], &lo, &hi);
    tn = arpr__maxf(tn, lo);
    arpr__ia_plane(I, a, I->sgn[a] > 0 ? arpr__node_hi(n)[a] : arpr__node_lo(n)[a], &lo, &hi);
    tf = arpr__minf(tf, hi);
  }
  return tn > tf;
}

/* 1 when one parameter s, inside every ray's segment, puts every ray of the
   interval ray inside the box: s is chosen between the latest entry and the
   earliest exit, and the claim is checked with outward-rounded points. */
static int arpr__ia_all_hit(const arpr__ia *I, const arpr__node *n) {
  float enter = I->s0hi, leave = I->s1lo, lo, hi, s;
  int a;
  if (arpr__node_empty(n)) return 0;
  for (a = 0; a < 3; a++) {
    if (!I->sgn[a]) continue;
    arpr__ia_plane(I, a, I->sgn[a] > 0 ? arpr__node_lo(n)[a] : arpr__node_hi(n)[a], &lo, &hi);
    enter = arpr__maxf(enter, hi);
    arpr__ia_plane(I, a, I->sgn[a] > 0 ? arpr__node_hi(n)[a] : arpr__node_lo(n)[a], &lo, &hi);
    leave = arpr__minf(leave, lo);
  }
  if (!(enter <= leave)) return 0;
  s = arpr__finitef(leave) ? 0.5f * enter + 0.5f * leave : enter;
  if (!(s >= I->s0hi && s <= I->s1lo) || !arpr__finitef(s)) return 0;
  for (a = 0; a < 3; a++) {
    float p0 = s * I->dlo[a], p1 = s * I->dhi[a];
    if (arpr__down(I->olo[a] + arpr__minf(p0, p1)) < arpr__node_lo(n)[a]) return 0;
    if (arpr__up(I->ohi[a] + arpr__maxf(p0, p1)) > arpr__node_hi(n)[a]) return 0;
  }
  return 1;
}

/* >>stats_sim: counts for simulated SIMD widths (only with ARPR_STATS) --- */
#ifdef ARPR_STATS
static const int arpr__sim_width[ARPR_STATS_WIDTHS] = { 4, 8, 16, 32, 64 };
/* groups of width w overlapping [first, last); aligned to 0 or to first */
ARPR__INLINE uint64_t arpr__groups(int first, int last, int w, int aligned) {
  if (last <= first) return 0;
  if (!aligned) return (uint64_t)((last - first + w - 1) / w);
  return (uint64_t)((last - 1) / w - first / w + 1);
}
/* width-w groups (aligned to 0, or starting at first) holding a flagged ray */
static uint64_t arpr__sim_groups(const uint8_t *act, int first, int last, int width, int aligned) {
  int g0 = aligned ? first - first % width : first, g, i;
  uint64_t groups = 0;
  for (g = g0; g < last; g += width)
    for (i = g < first ? first : g; i < g + width && i < last; i++)
      if (act[i]) { groups++; break; }
  return groups;
}
/* One box test of the range [first, last), `active` rays of which reached
   the node and those flagged in act[] hit it: the simulated widths count
   the groups that hold a hit (the tests a machine of that width needs to
   produce them), the scalar count the hits; per depth, the rays that
   reached the node, the hits, and the lanes of the 16-wide groups tested. */
static void arpr__sim_box(arpr_stats *st, const uint8_t *act, int first, int last, int aligned,
                          int active, int depth) {
  int w, i, d = arpr__depth_bucket(depth);
  uint64_t hits = 0;
  if (!st) return;
  for (i = first; i < last; i++) hits += act[i];
  for (w = 0; w < ARPR_STATS_WIDTHS; w++)
    st->sim_box_tests[w] += arpr__sim_groups(act, first, last, arpr__sim_width[w], aligned);
  st->sim_box_scalar += hits;
  st->depth_scalar_tests[d] += (uint64_t)active;
  st->depth_active_rays[d] += hits;
  st->depth_lanes[d] += 16 * arpr__groups(first, last, 16, aligned);
}
/* one leaf of `tris` triangles tested on the rays flagged in act[first..last) */
static void arpr__sim_leaf(arpr_stats *st, const uint8_t *act, int first, int last, int aligned,
                           uint32_t tris) {
  int w, i;
  if (!st) return;
  for (w = 0; w < ARPR_STATS_WIDTHS; w++)
    st->sim_leaf_tests[w] += arpr__sim_groups(act, first, last, arpr__sim_width[w], aligned) * tris;
  for (i = first; i < last; i++) st->sim_leaf_scalar += act[i] ? tris : 0;
}
#define ARPR__SIM_BOX(st, a, f, l, al, act, d) arpr__sim_box(st, a, f, l, al, act, d)
#define ARPR__SIM_LEAF(st, a, f, l, al, n) arpr__sim_leaf(st, a, f, l, al, n)
#else
#define ARPR__SIM_BOX(st, a, f, l, al, act, d) ((void)0)
#define ARPR__SIM_LEAF(st, a, f, l, al, n) ((void)0)
#endif

/* >>trav_packet: large packets (Wald, Boulos, Shirley 2007) ----------------- */
/* The packet descends together and rays never move. At a node: test the
   first active ray (speculatively descend with all when it hits), else the
   interval all-miss test, else sweep to the first ray that hits. Groups are
   aligned to the packet start, as in a real SIMD implementation. */
typedef struct arpr__pentry { uint32_t node; int first, depth; } arpr__pentry;

/* First ray at or after `first` that hits n, or -1; counts the groups tested. */
static int arpr__packet_sweep(arpr__rays *r, const arpr__node *n, int first, int group_end) {
  arpr__vbox vb;
  int p;
  arpr__vbox_load(&vb, n, r);
  for (p = first - first % ARPR__W; p < group_end; p += ARPR__W) {
    arpr__vf tn;
    int m = arpr__vbits(arpr__boxg(&vb, r, p, &tn)) & arpr__tail(r->n - p);
    if (p < first) m &= ~((1 << (first - p)) - 1);
    ARPR__STAT(r->stats, box_tests, 1);
    if (m) return p + arpr__ctz((unsigned)m);
  }
  return -1;
}

/* The triangles of leaf n against the groups of rays from p0 whose masks
   are gm[0..ng) (shared by the packet modes' leaves). */
static void arpr__leaf_groups(arpr__rays *r, const arpr__node *n, int p0, int *gm, int ng) {
  uint32_t c = arpr__node_count(n), k;
  int g, p;
  for (k = 0; k < c; k++) {
    for (g = 0, p = p0; g < ng; p += ARPR__W, g++) {
      int got;
      if (!gm[g]) continue;
      ARPR__STAT(r->stats, triangle_tests, 1);
      got = arpr__leaf_triv(r, arpr__node_first(n), c, k, p, gm[g]);
      if (r->occlusion) gm[g] &= ~got;
    }
  }
}

/* The hit masks gm[] of the groups of rays from `first` on against n (the
   group of first and every later one); returns their number. */
static int arpr__packet_masks(arpr__rays *r, const arpr__node *n, int first, int *gm, uint8_t *act) {
  int ng, p, p0 = first - first % ARPR__W;
  arpr__vbox vb;
  arpr__vbox_load(&vb, n, r);
  for (ng = 0, p = p0; p < r->n; p += ARPR__W, ng++) {
    arpr__vf tn;
    int m = arpr__vbits(arpr__boxg(&vb, r, p, &tn)) & arpr__tail(r->n - p);
    if (p < first) m &= ~((1 << (first - p)) - 1);
    ARPR__STAT(r->stats, box_tests, 1);
    gm[ng] = m;
#ifdef ARPR_STATS
    {
      int l;
      for (l = 0; l < ARPR__W && p + l < r->n; l++) act[p + l] = (uint8_t)((m >> l) & 1);
    }
#endif
  }
  (void)act;
  return ng;
}

/* A leaf: the box test of every ray from `first` on, then the triangles
   against the groups with hits (the 2007 traversal drags inactive rays to
   the leaves; this keeps them out of the triangle tests). */
static void arpr__packet_leaf(arpr__rays *r, const arpr__node *n, int first, uint8_t *act) {
  int gm[ARPR__N / ARPR__W + 2], ng;
  ARPR__STAT(r->stats, primitive_visits, 1);
  ng = arpr__packet_masks(r, n, first, gm, act);
  ARPR__SIM_LEAF(r->stats, act, first, r->n, 1, arpr__node_count(n));
  arpr__leaf_groups(r, n, first - first % ARPR__W, gm, ng);
}

/* AUTO's camera tiles (tile = 1): an inner node whose first active group
   misses is tested with every later group; when at most one group in
   ARPR__TILE_SPARSE hits it, the node is finer than the packet's rays
   (a dense mesh seen from afar), and each group that hits goes on alone
   as SIMD traversal from it (counted in the simulated widths, as
   ADAPTIVE's continuation; the node's box is tested once more by each);
   else the packet goes on from its first hit ray. Returns that ray, or
   -1 when the packet is done with the node.
   PACKET's first-hit sweep drags the whole packet through every node the
   tile's frustum overlaps: on a grid of 16 Stanford bunnies seen from
   above (1.1M triangles, 256x256 primary rays, most between the copies;
   in-process, SSE) PACKET traced 1.9 Mrays/s against 4.6 for SINGLE, and
   90 of its 256 tiles made 179 group box tests per ray (up to 426) at 4.5
   times SINGLE's time. With this switch AUTO traced 3.4 (2, 4, 8 and 16
   for ARPR__TILE_SPARSE: 3.4, 3.2, 2.9, 2.5); AVX-512 2.6 -> 3.5 (SINGLE
   4.5). Camera tiles of Conference and Sponza (captured, 512x512) are
   unchanged within the noise (+-3%). Sending those groups' rays whole
   through the wide tree instead (retired from the packet) gave the grid
   4.2, but Conference 0.73x and Sponza 0.62x; only for nodes at most one
   group in 8-32 hits, no gain on the grid. */
#define ARPR__TILE_SPARSE 2
static int arpr__packet_tile(arpr__rays *r, const arpr__node *n, uint32_t node, int first, int depth,
                             uint8_t *act) {
  int gm[ARPR__N / ARPR__W + 2], ng = arpr__packet_masks(r, n, first, gm, act), g, hit = 0;
  int p0 = first - first % ARPR__W;
  for (g = 0; g < ng; g++) hit += gm[g] != 0;
  if (!hit) return -1;
  if (hit * ARPR__TILE_SPARSE <= ng) {
    for (g = 0; g < ng; g++)
      if (gm[g]) arpr__trace_simd(r, p0 + g * ARPR__W, gm[g], node, depth, 1);
    return -1;
  }
  for (g = 0; !gm[g]; g++) {}
  return p0 + g * ARPR__W + arpr__ctz((unsigned)gm[g]);
}

static void arpr__trace_packet(arpr__rays *r, const arpr_trace_options *opt, int tile) {
  arpr__pentry stack[ARPR_STACK_MAX + 1];
  uint8_t act[ARPR__N];
  arpr__ia I;
  int sp = 0, useful_n = (int)(opt->usefulness_k * ARPR__W);
  arpr_stats *st = r->stats;
  arpr__ia_compute(&I, r, NULL, 0, r->n);
  stack[sp].node = 0; stack[sp].first = 0; stack[sp].depth = 0; sp++;
  while (sp && r->live) {
    arpr__pentry e = stack[--sp];
    const arpr__node *n = &r->scene->nodes[e.node];
    int first;
    ARPR__STAT(st, traversal_steps, 1);
#ifdef ARPR_STATS
    if (st) {
      int i;
      for (i = e.first; i < r->n; i++) act[i] = (uint8_t)(r->tlo[i] <= r->tcull[i] && arpr__box1_at(n, r, i));
      arpr__sim_box(st, act, e.first, r->n, 1, r->n - e.first, e.depth);
    }
#endif
    /* speculative: the group of the first active ray */
    first = arpr__packet_sweep(r, n, e.first, e.first - e.first % ARPR__W + 1);
    if (first < 0) {
      if (opt->all_miss && r->n - e.first >= useful_n) {
        ARPR__STAT(st, interval_tests, 1);
        ARPR__STAT(st, allmiss_tests, 1);
        if (arpr__ia_all_miss(&I, n)) {
          ARPR__STAT(st, allmiss_success, 1);
          ARPR__STAT(st, depth_ia_skipped[arpr__depth_bucket(e.depth)], r->n - e.first);
          continue;
        }
      }
      if (tile && !arpr__node_count(n))
        first = arpr__packet_tile(r, n, e.node, e.first - e.first % ARPR__W + ARPR__W, e.depth, act);
      else first = arpr__packet_sweep(r, n, e.first - e.first % ARPR__W + ARPR__W, r->n);
      if (first < 0) continue;
    }
    if (arpr__node_count(n)) {
      arpr__packet_leaf(r, n, first, act);
      continue;
    }
    {
      int neg = arpr__dir(r, arpr__node_axis(n), first) < 0;
      stack[sp].node = arpr__node_child(n, !neg); stack[sp].first = first; stack[sp].depth = e.depth + 1; sp++;
      stack[sp].node = arpr__node_child(n, neg); stack[sp].first = first; stack[sp].depth = e.depth + 1; sp++;
    }
  }
}

/* >>trav_adaptive: adaptive reordering (Boulos, Wald, Benthin 2008), EXACT -- */
/* The packet is a range [first, last) of the ray records; children inherit
   their parent's range and subtrees permute rays only inside it (in-place
   compaction, no second buffer). At a node: (1) the interval all-hit test
   when possible (the range's intervals are exact: every ray active) and
   useful (at least k*W active rays); (2) the all-miss test when useful;
   (3) otherwise a SIMD test of the range; (4) trim to the first and last
   active ray; (5) compact when SIMD utilisation is under the threshold,
   then recompute the intervals when still useful. A range of at most
   switch_to_simd rays (32; the paper: one SIMD group) continues on its
   own: group by group as SIMD traversal of the binary tree (scenes of
   branching 2; on the wide tree: arpr__adaptive_continue_wide). EXACT
   compacts after every box test. */
typedef struct arpr__aentry {
  uint32_t node;
  int first, last, active, exact, depth, slot;
} arpr__aentry;

typedef struct arpr__awork {
  arpr__aentry stack[ARPR_STACK_MAX + 2];
  arpr__ia pool[ARPR_STACK_MAX + 3];
  float tnear[ARPR__N + ARPR__W];      /* entry distances of the last sweep */
  int gm[ARPR__N / ARPR__W + 2];       /* hit masks of its groups ... */
  int base;                            /* ... which start at this ray */
#ifdef ARPR_STATS
  uint8_t act[ARPR__N + ARPR__W];
#endif
  float threshold;
  int useful, to_simd, recompute, all_hit, all_miss;
} arpr__awork;

ARPR__INLINE int arpr__hit_bit(const arpr__awork *w, int i) {
  unsigned o = (unsigned)(i - w->base);
  return (w->gm[o / ARPR__W] >> (o % ARPR__W)) & 1;
}

/* Moves the active rays of [first, last) to its front; returns rays moved. */
static int arpr__compact(arpr__rays *r, arpr__awork *w, int first, int last) {
  int i = first, j = last - 1, moves = 0;
  for (;;) {
    float t;
    while (i < j && arpr__hit_bit(w, i)) i++;
    while (i < j && !arpr__hit_bit(w, j)) j--;
    if (i >= j) break;
    arpr__ray_swap(r, i, j);
    t = w->tnear[i]; w->tnear[i] = w->tnear[j]; w->tnear[j] = t;
    moves += 2;
    i++; j--;
  }
  return moves;
}

/* SIMD test of the whole range; sets gm[] and tnear[]; returns the hits
   and the first and last active ray. */
static int arpr__sweep(arpr__rays *r, arpr__awork *w, const arpr__node *n, const arpr__aentry *e,
                       int *fa, int *la) {
  int p, g, l, count = 0;
  arpr__vbox vb;
  arpr__vbox_load(&vb, n, r);
  *fa = -1; *la = -1;
  w->base = e->first;
  for (g = 0, p = e->first; p < e->last; p += ARPR__W, g++) {
    arpr__vf tn;
    int m = arpr__vbits(arpr__boxg(&vb, r, p, &tn)) & arpr__tail(e->last - p);
    ARPR__STAT(r->stats, box_tests, 1);
    arpr__vst(w->tnear + p, tn);
    w->gm[g] = m;
    if (!m) continue;
    if (*fa < 0) *fa = p + arpr__ctz((unsigned)m);
    for (l = ARPR__W - 1; !((m >> l) & 1); l--) {}
    *la = p + l;
    count += arpr__popcount((unsigned)m);
  }
  return count;
}

#ifdef ARPR_STATS
static void arpr__allhit_check(arpr__rays *r, const arpr__node *n, int first, int last) {
  int i;
  for (i = first; i < last; i++)
    if (r->tlo[i] <= r->tcull[i] && !arpr__box1_at(n, r, i)) {
      ARPR__STAT(r->stats, allhit_wrong, 1);
      return;
    }
}
#endif

/* Interval tests of step (1) and (2): returns 1 all hit, -1 all miss, 0. */
static int arpr__ia_tests(arpr__rays *r, arpr__awork *w, const arpr__node *n, const arpr__aentry *e) {
  int size = e->last - e->first;
  if (e->active < w->useful) return 0;
  if (w->all_hit && e->exact) {
    ARPR__STAT(r->stats, interval_tests, 1);
    ARPR__STAT(r->stats, allhit_tests, 1);
    if (arpr__ia_all_hit(&w->pool[e->slot], n)) {
      ARPR__STAT(r->stats, allhit_success, 1);
      ARPR__STAT(r->stats, depth_ia_skipped[arpr__depth_bucket(e->depth)], size);
#ifdef ARPR_STATS
      if (r->stats) arpr__allhit_check(r, n, e->first, e->last);
#endif
      return 1;
    }
  }
  if (w->all_miss) {
    ARPR__STAT(r->stats, interval_tests, 1);
    ARPR__STAT(r->stats, allmiss_tests, 1);
    if (arpr__ia_all_miss(&w->pool[e->slot], n)) {
      ARPR__STAT(r->stats, allmiss_success, 1);
      ARPR__STAT(r->stats, depth_ia_skipped[arpr__depth_bucket(e->depth)], size);
      return -1;
    }
  }
  (void)size;
  return 0;
}

/* Steps (3)-(5): the range that goes on, in *out; 0 when no ray hit.
   out->exact says the range's rays all hit (their masks are full). */
static int arpr__node_rays(arpr__rays *r, arpr__awork *w, const arpr__node *n, const arpr__aentry *e,
                           arpr__aentry *out, int *full) {
  int fa, la, count = arpr__sweep(r, w, n, e, &fa, &la), lanes;
#ifdef ARPR_STATS
  if (r->stats) {
    int i;
    for (i = e->first; i < e->last; i++) w->act[i] = (uint8_t)arpr__hit_bit(w, i);
    arpr__sim_box(r->stats, w->act, e->first, e->last, 0, e->active, e->depth);
  }
#endif
  if (!count) return 0;
  *out = *e;
  out->first = fa;
  out->last = la + 1;
  out->active = count;
  *full = count == la + 1 - fa;
  out->exact = count == e->last - e->first ? e->exact : 0;
  lanes = (out->last - out->first + ARPR__W - 1) / ARPR__W * ARPR__W;
  if ((float)count < w->threshold * (float)lanes) {
    int moves = *full ? 0 : arpr__compact(r, w, out->first, out->last);
    ARPR__STAT(r->stats, reorder_moves, moves);
    ARPR__STAT(r->stats, compactions, 1);
    (void)moves;
    out->last = out->first + count;
    *full = 1;
    if (count >= w->useful && w->recompute != ARPR_RECOMPUTE_NONE) {
      out->slot = e->slot + 1;
      arpr__ia_compute(&w->pool[out->slot], r,
                       w->recompute == ARPR_RECOMPUTE_TIGHT ? w->tnear : NULL, out->first, out->last);
      out->exact = 1;
    }
  }
  return 1;
}

#ifdef ARPR_STATS
static void arpr__leaf_stats(arpr__rays *r, arpr__awork *w, int first, int last, int full, uint32_t c) {
  int i;
  if (!r->stats) return;
  for (i = first; i < last; i++) w->act[i] = (uint8_t)(full ? r->tlo[i] <= r->tcull[i] : arpr__hit_bit(w, i));
  arpr__sim_leaf(r->stats, w->act, first, last, 0, c);
}
#endif

/* The leaf's triangles against the active rays of [first, last): all of
   them when `full`, else those flagged by the sweep (groups from base). */
static void arpr__adaptive_leaf(arpr__rays *r, arpr__awork *w, const arpr__node *n, int first,
                                int last, int full) {
  int gm[ARPR__N / ARPR__W + 2], p, p0, ng;
  ARPR__STAT(r->stats, primitive_visits, 1);
#ifdef ARPR_STATS
  arpr__leaf_stats(r, w, first, last, full, arpr__node_count(n));
#endif
  p0 = full ? first : w->base + (first - w->base) / ARPR__W * ARPR__W;
  for (ng = 0, p = p0; p < last; p += ARPR__W, ng++) {
    int m = arpr__tail(last - p);
    if (p < first) m &= ~((1 << (first - p)) - 1);
    gm[ng] = full ? m : w->gm[(p - w->base) / ARPR__W] & m;
  }
  arpr__leaf_groups(r, n, p0, gm, ng);
}

static void arpr__awork_init(arpr__awork *w, const arpr_trace_options *o, int exact) {
  w->threshold = exact ? 1.0f : o->reorder_threshold;
  w->useful = (int)ceil((double)o->usefulness_k * ARPR__W);
  if (w->useful < 1) w->useful = 1;
  /* ranges of at most this many rays continue as SIMD traversal */
  w->to_simd = exact || o->switch_to_simd <= 0 ? 0 : (o->switch_to_simd > ARPR__W ? o->switch_to_simd : ARPR__W);
  w->recompute = (int)o->recompute;
  w->all_hit = o->all_hit;
  w->all_miss = o->all_miss;
}

/* The range of e continues without the packet as SIMD traversal of each
   group of the binary tree (scenes without a wide tree, so no hybrid). */
static void arpr__adaptive_continue(arpr__rays *r, const arpr__aentry *e) {
  int i;
  for (i = e->first; i < e->last; i += ARPR__W)
    arpr__trace_simd(r, i, arpr__tail(e->last - i), e->node, e->depth, 1);
}

/* w: the working state (the caller's: the stream calls keep it in the heap) */
/* The working state for a trace, the whole packet on the stack as one
   entry naming `root`; returns the stack's size (1). */
static int arpr__adaptive_start(arpr__rays *r, const arpr_trace_options *o, int exact, arpr__awork *w, uint32_t root) {
  arpr__aentry *e = &w->stack[0];
  arpr__awork_init(w, o, exact);
  arpr__ia_compute(&w->pool[0], r, NULL, 0, r->n);
  e->node = root; e->first = 0; e->last = r->n; e->active = r->n;
  e->exact = 1; e->depth = 0; e->slot = 0;
  return 1;
}

static void arpr__trace_adaptive_w(arpr__rays *r, const arpr_trace_options *o, int exact, arpr__awork *w) {
  arpr__aentry *stack = w->stack;
  int sp = arpr__adaptive_start(r, o, exact, w, 0);
  while (sp && r->live) {
    arpr__aentry e = stack[--sp], next;
    const arpr__node *n = &r->scene->nodes[e.node];
    int ia, full = 1;
    if (e.last - e.first <= w->to_simd) {
      arpr__adaptive_continue(r, &e);
      continue;
    }
    ARPR__STAT(r->stats, traversal_steps, 1);
    ia = arpr__ia_tests(r, w, n, &e);
    if (ia < 0) continue;
    if (ia > 0) next = e;
    else if (!arpr__node_rays(r, w, n, &e, &next, &full)) continue;
    if (arpr__node_count(n)) {
      arpr__adaptive_leaf(r, w, n, next.first, next.last, full);
      continue;
    }
    {
      int neg = arpr__dir(r, arpr__node_axis(n), next.first) < 0;
      next.depth = e.depth + 1;
      next.node = arpr__node_child(n, !neg);
      stack[sp++] = next;
      next.node = arpr__node_child(n, neg);
      stack[sp++] = next;
    }
  }
}

/* ADAPTIVE and EXACT on the wide tree (scenes that have one): the steps
   above at every node, whose box is a slot of its parent wide node (the
   binary box the slot holds, so every box decision is one the binary
   traversal makes too). An entry names its slot (parent * S + slot; the
   root ARPR__AROOT: the binary root's box, wide node 0). An inner slot
   pushes the used slots of its wide node, the farthest first for the
   range's first ray (its direction dotted with the boxes' centres); a
   range of at most switch_to_simd rays continues group by group as wide
   SIMD traversal from its slot. With the hybrid (the default) only
   packets whose rays share their origin come here; the others go the way
   AUTO sends them (arpr__hybrid_rule). A
   node pushes at most its used slots and pops one, so along any path the
   stack holds at most ARPR__WSTACK + 1 entries (the collapse's bound,
   >>bvh_wide). */
#define ARPR__AROOT 0xFFFFFFFFu

/* The box, reference and size of the slot `slot` names. */
static void arpr__aslot(const arpr_scene *s, uint32_t slot, arpr__node *box, uint32_t *ref, uint32_t *count) {
  uint32_t S = s->wide_slots, j, k;
  const float *nd;
  if (slot == ARPR__AROOT) {
    *box = s->nodes[0];
    *ref = 0;
    *count = 0;
    return;
  }
  nd = arpr__wnode_s(s, slot / S, (int)S);
  j = slot % S;
  for (k = 0; k < 3; k++) {
    box->lo[k] = nd[2 * k * S + j];
    box->hi[k] = nd[(2 * k + 1) * S + j];
  }
  *ref = arpr__wchild(nd, (int)j, (int)S);
  *count = arpr__wcount(nd, (int)j, (int)S);
  box->first = *ref;
  box->meta = *count << 2;
}

/* Pushes the used slots of wide node `node` with the range of e, the
   nearest (for e's first ray) last; returns the entries pushed. */
static int arpr__apush(const arpr__rays *r, uint32_t node, const arpr__aentry *e, arpr__aentry *top) {
  const arpr_scene *s = r->scene;
  int S = (int)s->wide_slots, j, n = 0, i;
  const float *nd = arpr__wnode_s(s, node, S);
  float dx = r->dx[e->first], dy = r->dy[e->first], dz = r->dz[e->first], key[8];
  for (j = 0; j < S; j++) {
    float k;
    if (arpr__wchild(nd, j, S) == ARPR__EMPTY) continue;
    k = dx * (nd[j] + nd[S + j]) + dy * (nd[2 * S + j] + nd[3 * S + j]) + dz * (nd[4 * S + j] + nd[5 * S + j]);
    for (i = n; i > 0 && key[i - 1] < k; i--) { key[i] = key[i - 1]; top[i] = top[i - 1]; }
    key[i] = k;
    top[i] = *e;
    top[i].node = node * (uint32_t)S + (uint32_t)j;
    n++;
  }
  return n;
}

/* The range of e continues without the packet from its slot (ref, count),
   group by group as wide SIMD traversal. */
static void arpr__adaptive_continue_wide(arpr__rays *r, const arpr__aentry *e, uint32_t ref, uint32_t count) {
  int i;
  for (i = e->first; i < e->last; i += ARPR__W)
    arpr__trace_simd_from(r, i, arpr__tail(e->last - i), ref, count, e->depth, 1);
}

static void arpr__trace_adaptive_wide(arpr__rays *r, const arpr_trace_options *o, int exact, arpr__awork *w) {
  arpr__aentry *stack = w->stack;
  int sp = arpr__adaptive_start(r, o, exact, w, ARPR__AROOT);
  while (sp && r->live) {
    arpr__aentry e = stack[--sp], next;
    arpr__node box;
    uint32_t ref, count;
    int ia, full = 1;
    arpr__aslot(r->scene, e.node, &box, &ref, &count);
    if (e.last - e.first <= w->to_simd) {
      arpr__adaptive_continue_wide(r, &e, ref, count);
      continue;
    }
    ARPR__STAT(r->stats, traversal_steps, 1);
    ia = arpr__ia_tests(r, w, &box, &e);
    if (ia < 0) continue;
    if (ia > 0) next = e;
    else if (!arpr__node_rays(r, w, &box, &e, &next, &full)) continue;
    if (count) {
      arpr__adaptive_leaf(r, w, &box, next.first, next.last, full);
      continue;
    }
    next.depth = e.depth + 1;
    sp += arpr__apush(r, ref, &next, stack + sp);
  }
}

/* ADAPTIVE or EXACT with the working state on the stack (the packet calls;
   never inlined, so that the stream calls, which bring their own, do not
   get this frame too) */
static void arpr__adaptive_run(arpr__rays *r, const arpr_trace_options *o, int exact, arpr__awork *w) {
  if (r->scene->wide) arpr__trace_adaptive_wide(r, o, exact, w);
  else arpr__trace_adaptive_w(r, o, exact, w);
}
ARPR__NOINLINE void arpr__trace_adaptive(arpr__rays *r, const arpr_trace_options *o, int exact) {
  arpr__awork w;
  arpr__adaptive_run(r, o, exact, &w);
}

/* >>auto: the traversal ARPR_MODE_AUTO picks for a packet ------------------- */
/* A packet whose rays share their origin (all within 2^-10 of the scene's
   extent) and whose directions are coherent (scaled to a largest
   component of 1, within ARPR__AUTO_SPREAD of each other on every axis:
   a camera tile, which may straddle an axis plane) of at least
   ARPR__AUTO_MIN rays goes to PACKET's traversal with the sparse nodes
   left to SIMD groups (arpr__packet_tile, measured there); every other
   packet to the one-ray kernel (SINGLE on the wide tree), or
   on the AVX-512 back end (16 lanes) to SIMD on the wide tree, whose
   groups go on ray by ray once at most 4 of their lanes are left.
   Measured on conference (bench_embree, 512x512, SSE against Embree
   isa=sse4.2, 2026-12-20 20:07, bench/EMBREE-sse.md): on primary tiles
   PACKET traced 10.5 Mrays/s, ADAPTIVE 9.4, SINGLE 5.6; on shadow rays
   SINGLE 6.1, SIMD 4.5, ADAPTIVE 3.2, PACKET 1.6; on second diffuse
   bounces SINGLE 2.5, SIMD 2.2, ADAPTIVE 1.4 (until the one-ray kernel
   moved to 8 slots on SSE, ADAPTIVE was picked there: it was 0-25%
   ahead). With 16 lanes (in-process, captured Conference rays in 256-ray
   packets of one kind, after the collapse of 2026-12-20 made SINGLE
   faster) SIMD traced 1.25x (intersection) and 1.10x (occlusion)
   SINGLE's speed on diffuse-1's rays, 1.91x and 1.30x on diffuse-0's
   (primary and shadow rays), 1.11x and 1.03x on diffuse-2's; before
   it, with 8 lanes 1.0x and 0.93x, with 4 0.99x and 0.86x on diffuse-1.
   The 16
   is not a measurement (the bench's packets are whole tiles): below it a
   packet fills few SIMD groups, and the one-ray kernel wastes no lanes. */
#define ARPR__AUTO_MIN 16
#if ARPR__AUTO_MIN < ARPR__W
#error "arpr.h: AUTO's tile test needs at least W rays (ARPR__AUTO_MIN < ARPR__W)"
#endif
/* AUTO's traversal of a camera tile: PACKET's, with sparse nodes left to
   SIMD groups (arpr__packet_tile); an internal mode past the public ones */
#define ARPR__MODE_TILE ((arpr_mode)ARPR_MODE_COUNT)
#define ARPR__AUTO_SPREAD 0.25f

/* The least (lo) and largest (hi) of each of six quantities over n >= W
   rays: the origins' coordinates (o) and the directions' (dx, dy, dz)
   scaled to a largest component of 1, W rays at a time (the last window
   overlaps the one before when W does not divide n). */
static void arpr__auto_ranges(const float *const *o, const float *dx, const float *dy, const float *dz, int n,
                              float lo[6], float hi[6]) {
  arpr__vf vlo[6], vhi[6], x[6], inv;
  float a[ARPR__W], b[ARPR__W];
  int p, k, l;
  for (p = 0;; p += ARPR__W) {
    int q = p + ARPR__W <= n ? p : n - ARPR__W;
    x[0] = arpr__vld(o[0] + q); x[1] = arpr__vld(o[1] + q); x[2] = arpr__vld(o[2] + q);
    x[3] = arpr__vld(dx + q); x[4] = arpr__vld(dy + q); x[5] = arpr__vld(dz + q);
    inv = arpr__vdiv(arpr__v1(1.0f), arpr__vmax(arpr__vabs(x[3]), arpr__vmax(arpr__vabs(x[4]), arpr__vabs(x[5]))));
    for (k = 3; k < 6; k++) x[k] = arpr__vmul(x[k], inv);
    for (k = 0; k < 6; k++) {
      vlo[k] = p ? arpr__vmin(vlo[k], x[k]) : x[k];
      vhi[k] = p ? arpr__vmax(vhi[k], x[k]) : x[k];
    }
    if (p + ARPR__W >= n) break;
  }
  for (k = 0; k < 6; k++) {
    arpr__vst(a, vlo[k]); arpr__vst(b, vhi[k]);
    lo[k] = a[0]; hi[k] = b[0];
    for (l = 1; l < ARPR__W; l++) { lo[k] = arpr__minf(lo[k], a[l]); hi[k] = arpr__maxf(hi[k], b[l]); }
  }
}

/* 1 when the ranges of arpr__auto_ranges (origins, scaled directions)
   make a camera tile of scene s. */
static int arpr__tile_ranges(const arpr_scene *s, const float lo[6], const float hi[6]) {
  int k;
  for (k = 0; k < 3; k++) {
    float ext = arpr__node_hi(&s->nodes[0])[k] - arpr__node_lo(&s->nodes[0])[k];
    if (!(hi[k] - lo[k] <= ext * (1.0f / 1024.0f)) || !(hi[3 + k] - lo[3 + k] <= ARPR__AUTO_SPREAD)) return 0;
  }
  return 1;
}

/* 1 when the n >= W rays are a camera tile: their origins within 2^-10
   of scene s's extent of each other, their directions, scaled to a
   largest component of 1, within ARPR__AUTO_SPREAD on every axis. A tile
   may straddle an axis plane: such tiles took 1.1-1.4x the time of the
   others in the tile traversal, half of what SINGLE took for them (16x16
   tiles from Conference's and Sponza's centres, in-process). W rays at a time
   (the scalar test of each ray cost 6% of a tile's time on small scenes,
   in-process). A NaN of an invalid ray may pass or fail it: only the speed
   depends on it. */
static int arpr__auto_tile(const arpr_scene *s, const float *const *o, const float *dx, const float *dy,
                           const float *dz, int n) {
  float lo[6], hi[6];
  arpr__auto_ranges(o, dx, dy, dz, n, lo, hi);
  return arpr__tile_ranges(s, lo, hi);
}

/* 1 when the n origins (o[0..2]) lie within 2^-10 of scene s's extent of
   each other: a camera's rays. A NaN coordinate of an invalid ray may
   pass or fail it (min and max drop a NaN followed by a number): only the
   speed depends on it. */
static int arpr__one_origin(const arpr_scene *s, const float *const *o, int n) {
  const arpr__node *root = &s->nodes[0];
  int i, k;
  for (k = 0; k < 3; k++) {
    float lo = o[k][0], hi = o[k][0];
    for (i = 1; i < n; i++) { lo = arpr__minf(lo, o[k][i]); hi = arpr__maxf(hi, o[k][i]); }
    if (!(hi - lo <= (arpr__node_hi(root)[k] - arpr__node_lo(root)[k]) * (1.0f / 1024.0f))) return 0;
  }
  return 1;
}

/* The mode AUTO gives a packet of n rays that is no camera tile: wide SIMD
   with 16 lanes from ARPR__AUTO_MIN rays on, else the one-ray kernel. */
static arpr_mode arpr__alone_mode(const arpr_scene *s, int n) {
  return ARPR__W >= 16 && n >= ARPR__AUTO_MIN && s->wide ? ARPR_MODE_SIMD : ARPR_MODE_SINGLE;
}

static arpr_mode arpr__auto_rule(const arpr_scene *s, const float *const *o, const float *dx, const float *dy,
                                 const float *dz, int n) {
  if (n >= ARPR__AUTO_MIN && arpr__auto_tile(s, o, dx, dy, dz, n))
    return ARPR__MODE_TILE;
  return arpr__alone_mode(s, n);
}

/* ADAPTIVE's hybrid (Benthin et al. 2012, decided per packet): on a wide
   tree a packet of n rays whose origins o do not share their origin goes
   as AUTO sends such a packet (arpr__alone_mode); any other mode, or a
   packet of one origin, stays as it is. */
static arpr_mode arpr__hybrid_rule(const arpr_scene *s, arpr_mode mode, const arpr_trace_options *o,
                                   const float *const *org, int n) {
  if (mode != ARPR_MODE_ADAPTIVE || !o->hybrid || !s->wide || arpr__one_origin(s, org, n)) return mode;
  return arpr__alone_mode(s, n);
}

/* The rule on the working copy's valid rays. */
static arpr_mode arpr__auto_mode(const arpr__rays *r) {
  const float *o[3];
  o[0] = r->ox; o[1] = r->oy; o[2] = r->oz;
  return arpr__auto_rule(r->scene, o, r->dx, r->dy, r->dz, r->n);
}

/* The rule on a caller's packet, before any working copy (an invalid ray
   there may change the choice, never an answer). */
static arpr_mode arpr__auto_packet(const arpr_scene *s, const arpr_packet *p) {
  const float *o[3];
  o[0] = p->ox; o[1] = p->oy; o[2] = p->oz;
  return arpr__auto_rule(s, o, p->dx, p->dy, p->dz, p->count);
}

/* The hybrid's rule on the working copy's valid rays (an instance's), and
   on a caller's packet, so that a packet it sends ray by ray needs no
   working copy. */
static arpr_mode arpr__hybrid_mode(const arpr__rays *r, arpr_mode mode, const arpr_trace_options *o) {
  const float *org[3];
  org[0] = r->ox; org[1] = r->oy; org[2] = r->oz;
  return arpr__hybrid_rule(r->scene, mode, o, org, r->n);
}
static arpr_mode arpr__hybrid_packet(const arpr_scene *s, const arpr_packet *p, arpr_mode mode,
                                     const arpr_trace_options *o) {
  const float *org[3];
  org[0] = p->ox; org[1] = p->oy; org[2] = p->oz;
  return arpr__hybrid_rule(s, mode, o, org, p->count);
}

/* >>api_trace: public entry points of traversal ------------------------------ */
/* The defaults, each with the measurement behind it (bench/RESULTS.md,
   conference and sponza, 2-bounce diffuse and specular workloads, SSE):
   - threshold 0.5: the paper's value; the threshold study found 0.5-0.8
     fastest and 0 (never reorder) slowest on every scene.
   - k = 2 (interval work from 8 active rays on SSE): k = 2, 4, 8 and 16 gave
     the same speed within the machine's noise (+-5%, repeated runs); k = 1
     was slower in the one run we made (interval tests on small ranges
     rarely succeed).
   - all-hit and all-miss on: on conference primary packets 37% of all-hit
     and 38% of all-miss tests succeed (each skips a sweep of the range);
     on bounce rays 13% and 2%, and k keeps them off small ranges.
   - tight recomputation: the paper's; it skips slightly more rays than
     loose (bench figure ia_skipped.svg).
   - switch to SIMD at 32 rays (not the paper's one group): ranges that
     small are traced faster group by group by the child-pair SIMD
     traversal; on conference 2-bounce diffuse rays, against one group,
     +7-9% on SSE (j = 2..16 groups measured, 8 best) and +15-18% on AVX-512
     (2 groups best).
   - hybrid on, decided per packet (bench/EMBREE-sse.md, EMBREE-native.md,
     conference 512x512, 2026-12-21 03:43): a packet whose rays do not share
     their origin skips the packet traversal and goes as AUTO sends it.
     ADAPTIVE against hybrid off, Mrays/s: SSE shadow rays 6.72 against
     3.52, second diffuse bounces 3.21 against 1.60 (SIMD 5.98 and 2.71);
     AVX-512 7.73 against 4.95 and 3.33 against 2.25 (SIMD 7.76, 3.30);
     primary packets (one origin) unchanged within noise. Geometric mean of
     best Embree / ADAPTIVE over the nine workloads 0.663 (SSE) and 0.645
     (AVX-512); hybrid off 0.442 and 0.506. Tried before it: continuing
     ranges of up to 32 rays ray by ray from their slot (each ray traced
     once per slot whose range held it: 13% slower than SIMD groups); then
     whole from the root and retired from the packet (+23-31% on bounce
     and shadow rays, -13% on primary ones, whose ranges SIMD groups trace
     faster); then going alone at the first box that fewer than a fraction
     H of a range's rays hit, for packets of several origins (H = 0.5,
     0.8, 0.9, 1.0: each higher H faster, the fastest never entering the
     packet traversal at all, which is the rule kept). In-process, captured
     Conference rays, one process against the parent.
   - stream_sort off: with AUTO sending every packet but camera tiles to
     the one-ray kernel (SSE) or to SIMD (AVX-512), sorting no longer pays
     for itself: on conference (bench/EMBREE-sse.md and EMBREE-native.md,
     2026-12-20, 512x512) the geometric mean over the nine workloads of
     best Embree / stream AUTO was 0.563 unsorted against 0.508 sorted on
     SSE (shadow rays 5.43 against 4.95 Mrays/s, second diffuse bounces
     2.88 against 2.76), 0.530 against 0.537 on AVX-512 (within noise).
     Before that change (AUTO picking ADAPTIVE) sorting was 21-36% faster
     on bounce and shadow rays (bench/EMBREE-stream.md of 947664e, in the
     history). With the hybrid,
     ADAPTIVE streams lose by it too (2026-12-21 03:43, SSE: sorted ADAPTIVE
     stream 0.548 against ADAPTIVE on the capture's packets 0.663; before
     the hybrid 0.430 against 0.411); a caller who streams EXACT packets, or
     ADAPTIVE with hybrid = 0, may still gain by it (not measured since). */
ARPR__DEF arpr_trace_options arpr_trace_options_default(void) {
  arpr_trace_options o;
  o.reorder_threshold = 0.5f;
  o.usefulness_k = 2.0f;
  o.all_hit = 1;
  o.all_miss = 1;
  o.recompute = ARPR_RECOMPUTE_TIGHT;
  o.switch_to_simd = 32 < ARPR_PACKET_MAX ? 32 : ARPR_PACKET_MAX; /* valid for every ARPR_PACKET_MAX */
  o.hybrid = 1;
  o.stream_sort = 0;
  return o;
}

static arpr_status arpr__check_trace_options(const arpr_trace_options *o) {
  if (!o) return ARPR_OK;
  if (!(o->reorder_threshold >= 0 && o->reorder_threshold <= 1)) return ARPR_ERR_BAD_OPTION;
  if (!(o->usefulness_k >= 0 && o->usefulness_k <= 1e6f)) return ARPR_ERR_BAD_OPTION;
  if ((int)o->recompute < 0 || (int)o->recompute > 2) return ARPR_ERR_BAD_OPTION;
  if (o->switch_to_simd < 0 || o->switch_to_simd > ARPR_PACKET_MAX) return ARPR_ERR_BAD_OPTION;
  if (o->all_hit < 0 || o->all_hit > 1 || o->all_miss < 0 || o->all_miss > 1) return ARPR_ERR_BAD_OPTION;
  if (o->hybrid < 0 || o->hybrid > 1 || o->stream_sort < 0 || o->stream_sort > 1) return ARPR_ERR_BAD_OPTION;
  return ARPR_OK;
}

static arpr_status arpr__check_trace(const arpr_scene *s, const arpr_packet *p, arpr_mode mode,
                                     const arpr_trace_options *o) {
  if (!s || !p) return ARPR_ERR_NULL;
  if ((int)mode < 0 || (int)mode >= ARPR_MODE_COUNT) return ARPR_ERR_BAD_MODE;
  if (p->count < 1 || p->count > ARPR_PACKET_MAX) return ARPR_ERR_PACKET_SIZE;
  return arpr__check_trace_options(o);
}

/* >>wide_only: a scene that keeps its wide tree only (the option) drops
   the binary tree, 32 bytes per node, that PACKET and AUTO's camera tiles
   traverse; their packets then run ADAPTIVE's wide traversal, with the
   same answers. Measured (arpr_scene_get_info): Conference 100.7 -> 80.8
   bytes per triangle, 61.8 with share_positions and share_indices (Sponza
   97.9 -> 79.0 and 59.8). The price, in one process on the bench's
   captured rays (Conference, Sponza; all rays of a workload; the same
   scene built with and without it, interleaved, medians of 5): AUTO 0.94
   and 0.88-0.90 on diffuse-0 (half of its rays camera tiles), 0.98-1.01 on
   diffuse-2 and specular-5, SSE and AVX-512 alike; PACKET itself 0.83-1.01
   on diffuse-0 and 1.05-1.74 on the bounces (ADAPTIVE's wide traversal is
   the faster one there). The one-ray calls, SIMD and ADAPTIVE run as
   before. */

/* The loaded rays of r (a packet's working copy) traced in `mode`; w:
   ADAPTIVE's working state, or NULL for one on the stack. */
static void arpr__run(arpr__rays *r, arpr_mode mode, const arpr_trace_options *o, arpr__awork *w) {
  int i;
  if (!r->n) return;
  if (mode == ARPR_MODE_AUTO) mode = arpr__auto_mode(r);
  if ((mode == ARPR_MODE_PACKET || mode == ARPR__MODE_TILE) && r->scene->wide_only)
    mode = ARPR_MODE_ADAPTIVE; /* no binary tree for PACKET's traversal: ADAPTIVE's wide one (>>wide_only) */
  switch (mode) {
  case ARPR_MODE_SINGLE:
    for (i = 0; i < r->n; i++) {
      arpr__ray1 q;
      arpr__ray1_get(r, i, &q);
      arpr__trace1(r->scene, &q, r->stats);
      arpr__ray1_put(r, i, &q);
    }
    break;
  case ARPR_MODE_SIMD:
    for (i = 0; i < r->n; i += ARPR__W) arpr__trace_simd_root(r, i, arpr__tail(r->n - i));
    break;
  case ARPR_MODE_PACKET: arpr__trace_packet(r, o, 0); break;
  case ARPR__MODE_TILE: arpr__trace_packet(r, o, 1); break;
  default:
    if (w) arpr__adaptive_run(r, o, mode == ARPR_MODE_EXACT, w);
    else arpr__trace_adaptive(r, o, mode == ARPR_MODE_EXACT);
    break;
  }
}

/* >>inst_trace: rays through a two-level scene (the rules: >>instances) --- */
/* The one function that turns a world ray into instance I's object space
   (in double, each coordinate rounded to float once); 0 when the result is
   no ray (not finite, or a zero direction): then the instance is missed.
   Never inlined: every path runs the same instructions. */
ARPR__NOINLINE int arpr__inst_xform(const arpr__inst *I, const float o[3], const float d[3], float oo[3],
                                    float dd[3]) {
  const double *m = I->inv;
  int r;
  for (r = 0; r < 3; r++, m += 4) {
    oo[r] = (float)(((arpr__muld(m[0], o[0]) + arpr__muld(m[1], o[1])) + arpr__muld(m[2], o[2])) + m[3]);
    dd[r] = (float)((arpr__muld(m[0], d[0]) + arpr__muld(m[1], d[1])) + arpr__muld(m[2], d[2]));
  }
  return arpr__ray_valid(oo, dd, 0.0f, 0.0f);
}

/* 1 when the segment [tmin, tmax] of the world ray (o, d, rcp = 1/d in
   float) crosses the box lo..hi grown by g[0] + g[1] * |o| (largest
   coordinate), in double. Monotone in the box and the growth; an axis whose
   reciprocal overflowed (a tiny direction component) does not bound the
   segment, one with d = 0 needs the origin inside the slab. */
ARPR__NOINLINE int arpr__inst_box(const float lo[3], const float hi[3], const double g[2], const float o[3],
                                  const float d[3], const float rcp[3], float tmin, float tmax) {
  double om = arpr__maxf(arpr__absf(o[0]), arpr__maxf(arpr__absf(o[1]), arpr__absf(o[2])));
  double grow = g[0] + arpr__muld(g[1], om), tn = tmin, tf = tmax;
  int k;
  for (k = 0; k < 3; k++) {
    double a = ((double)lo[k] - grow) - (double)o[k], b = ((double)hi[k] + grow) - (double)o[k], t0, t1;
    if (d[k] == 0) {
      if (a > 0 || b < 0) return 0;
      continue;
    }
    if (!arpr__finitef(rcp[k])) continue;
    t0 = a * (double)rcp[k];
    t1 = b * (double)rcp[k];
    if (t0 > t1) { double t = t0; t0 = t1; t1 = t; }
    tn = t0 > tn ? t0 : tn;
    tf = t1 < tf ? t1 : tf;
  }
  return tn <= tf;
}

/* The closest hit (t, instance position, tri) of a hit of instance `pos`
   at t beats the best so far (tbest from position best): the tie rule
   across instances. The kernels only return hits with t <= tbest. */
ARPR__INLINE int arpr__inst_wins(float t, uint32_t pos, float tbest, uint32_t best) {
  return t < tbest || (t == tbest && pos < best);
}

ARPR__INLINE uint32_t arpr__ray_mask(uint32_t m) { return m ? m : 0xFFFFFFFFu; }

/* One world ray of the one-ray paths and its best hit so far. */
typedef struct arpr__iray {
  float o[3], d[3], rcp[3], tmin, tmax; /* tmax: the caller's */
  uint32_t mask;
  int occlusion, reference;
  float t, u, v;                        /* the best hit: t, u, v, ... */
  uint32_t tri, pos;                    /* ... tri, instance position */
  int hit, front;
} arpr__iray;

static void arpr__iray_init(arpr__iray *w, const float o[3], const float d[3], float tmin, float tmax,
                            uint32_t mask, int occlusion, int reference) {
  int k;
  for (k = 0; k < 3; k++) { w->o[k] = o[k]; w->d[k] = d[k]; w->rcp[k] = 1.0f / d[k]; }
  w->tmin = tmin; w->tmax = w->t = tmax;
  w->mask = arpr__ray_mask(mask);
  w->occlusion = occlusion; w->reference = reference;
  w->u = w->v = 0;
  w->tri = w->pos = ARPR_NO_HIT;
  w->hit = w->front = 0;
}

/* Instance `pos` for one ray: mask, box (unless the caller's leaf test was
   the same), transform, its scene traced with tmax = the best t (the
   reference: every triangle), the result merged. */
static void arpr__inst_ray1(const arpr_scene *s, uint32_t pos, arpr__iray *w, int boxed, arpr_stats *st) {
  const arpr__inst *I = &s->inst[pos];
  float oo[3], dd[3];
  arpr__ray1 q;
  if (!I->live || !(I->mask & w->mask)) return;
  if (!boxed && !arpr__inst_box(I->lo, I->hi, I->grow, w->o, w->d, w->rcp, w->tmin, w->tmax)) return;
  if (!arpr__inst_xform(I, w->o, w->d, oo, dd)) return;
  arpr__ray1_init(&q, I->scene, oo, dd, w->tmin, w->t, w->occlusion);
  q.inst = I->id;
  q.flip = I->flip;
  ARPR__STAT(st, rays, 1);
  if (w->reference) arpr__all1(I->scene, &q);
  else arpr__trace1(I->scene, &q, st);
  if (w->occlusion) { w->hit |= q.hit; return; }
  if (q.tri == ARPR_NO_HIT || !arpr__inst_wins(q.t, pos, w->t, w->pos)) return;
  w->t = q.t; w->u = q.u; w->v = q.v; w->tri = q.tri; w->pos = pos; w->hit = 1; w->front = q.front;
}

/* One ray through the top level, near child first (by the direction's sign
   on the split axis); the reference tries every instance in order. */
static void arpr__inst_trace1(const arpr_scene *s, arpr__iray *w, arpr_stats *st) {
  uint32_t stack[ARPR_STACK_MAX + 1], i;
  int sp = 0;
  if (w->reference) {
    for (i = 0; i < s->inst_count && !(w->occlusion && w->hit); i++) arpr__inst_ray1(s, i, w, 0, st);
    return;
  }
  if (s->inst_live) stack[sp++] = 0;
  while (sp && !(w->occlusion && w->hit)) {
    uint32_t ni = stack[--sp], c;
    const arpr__node *n = &s->nodes[ni];
    if (!arpr__inst_box(n->lo, n->hi, s->inst_grow + 2 * (size_t)ni, w->o, w->d, w->rcp, w->tmin, w->tmax))
      continue;
    ARPR__STAT(st, traversal_steps, 1);
    c = arpr__node_count(n);
    if (c) {
      ARPR__STAT(st, primitive_visits, 1);
      for (i = 0; i < c && !(w->occlusion && w->hit); i++)
        arpr__inst_ray1(s, s->inst_ids[n->first + i], w, c == 1, st);
      continue;
    }
    i = w->d[arpr__node_axis(n)] < 0;
    stack[sp++] = arpr__node_child(n, 1 - (int)i);
    stack[sp++] = arpr__node_child(n, (int)i);
  }
}

/* Ray i of packet p traced whole by the one-ray path (SINGLE, reference). */
static void arpr__inst_packet1(const arpr_scene *s, arpr_packet *p, int i, int occlusion, int reference,
                               arpr_stats *st) {
  float o[3], d[3];
  arpr__iray w;
  o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
  d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
  arpr__out_clear(p, i);
  if (!arpr__ray_valid(o, d, p->tmin[i], p->tmax[i])) return;
  arpr__iray_init(&w, o, d, p->tmin[i], p->tmax[i], p->mask[i], occlusion, reference);
  arpr__inst_trace1(s, &w, st);
  if (occlusion) { p->occluded[i] = (uint8_t)w.hit; return; }
  if (!w.hit) return;
  p->tmax[i] = w.t; p->u[i] = w.u; p->v[i] = w.v; p->tri[i] = w.tri; p->inst[i] = s->inst[w.pos].id;
  p->front[i] = (uint8_t)w.front;
}

/* The packet paths: the top level per packet, a bit set of the rays per
   stack entry; at each instance the rays that reach it (mask, box, not yet
   occluded) are transformed into a working copy (arpr__rays, whose results
   land in the caller's packet slots) and traced in the requested mode. The
   best hit of each ray is saved before, and restored when the instance's
   hit loses the tie rule. About 10 KB (ARPR_PACKET_MAX 256). */
#define ARPR__IWORDS ((ARPR_PACKET_MAX + 31) / 32)
typedef struct arpr__ientry { uint32_t node, bits[ARPR__IWORDS]; } arpr__ientry;
typedef struct arpr__iwork {
  arpr__ientry stack[ARPR_STACK_MAX + 1];
  float rcp[3][ARPR_PACKET_MAX], tmax[ARPR_PACKET_MAX]; /* the caller's tmax */
  float t[ARPR_PACKET_MAX], u[ARPR_PACKET_MAX], v[ARPR_PACKET_MAX]; /* best hit, saved */
  uint32_t tri[ARPR_PACKET_MAX], pos[ARPR_PACKET_MAX];
  uint8_t front[ARPR_PACKET_MAX];
} arpr__iwork;

/* Everything a packet trace of an instance scene needs (the working copy
   and ADAPTIVE's state may come from a stream's heap block). */
typedef struct arpr__ictx {
  const arpr_scene *s;
  arpr_packet *p;
  int occlusion;
  arpr_mode mode;
  const arpr_trace_options *opt;
  arpr_stats *st;
  arpr__rays *r;
  arpr__awork *aw;
  arpr__iwork *w;
} arpr__ictx;

ARPR__INLINE int arpr__ibox(const arpr__ictx *c, const float *lo, const float *hi, const double *g, int i) {
  const arpr_packet *p = c->p;
  float o[3], d[3], rcp[3];
  o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
  d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
  rcp[0] = c->w->rcp[0][i]; rcp[1] = c->w->rcp[1][i]; rcp[2] = c->w->rcp[2][i];
  return arpr__inst_box(lo, hi, g, o, d, rcp, p->tmin[i], c->w->tmax[i]);
}

/* Ray i into the working copy of instance I (0 when it cannot reach it). */
static int arpr__inst_add(const arpr__ictx *c, const arpr__inst *I, int i, int boxed) {
  arpr_packet *p = c->p;
  float o[3], d[3], oo[3], dd[3];
  if (c->occlusion && p->occluded[i]) return 0;
  if (!(I->mask & arpr__ray_mask(p->mask[i]))) return 0;
  if (!boxed && !arpr__ibox(c, I->lo, I->hi, I->grow, i)) return 0;
  o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
  d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
  if (!arpr__inst_xform(I, o, d, oo, dd)) return 0;
  if (!c->occlusion) { /* the kernels' tie rule looks at this instance's hits only */
    c->w->t[i] = p->tmax[i]; c->w->u[i] = p->u[i]; c->w->v[i] = p->v[i]; c->w->tri[i] = p->tri[i];
    c->w->front[i] = p->front[i];
    p->tri[i] = ARPR_NO_HIT;
    p->u[i] = p->v[i] = 0;
    p->front[i] = 0;
  }
  arpr__ray_add(c->r, i, oo, dd, p->tmin[i], p->tmax[i]);
  return 1;
}

/* After the trace of instance pos: keep its hit if it wins, else the saved. */
static void arpr__inst_merge(const arpr__ictx *c, uint32_t pos) {
  arpr_packet *p = c->p;
  arpr__iwork *w = c->w;
  int k;
  for (k = 0; k < c->r->n; k++) {
    int i = c->r->idx[k];
    if (p->tri[i] != ARPR_NO_HIT && arpr__inst_wins(p->tmax[i], pos, w->t[i], w->pos[i])) {
      w->pos[i] = pos;
      p->inst[i] = c->s->inst[pos].id;
      continue;
    }
    p->tmax[i] = w->t[i]; p->u[i] = w->u[i]; p->v[i] = w->v[i]; p->tri[i] = w->tri[i];
    p->front[i] = w->front[i];
  }
}

/* Instance pos for the rays of bits (boxed: the leaf's box test was its). */
static void arpr__inst_packet_one(const arpr__ictx *c, uint32_t pos, const uint32_t *bits, int boxed) {
  const arpr__inst *I = &c->s->inst[pos];
  int j;
  if (!I->live) return;
  arpr__rays_begin(c->r, I->scene, c->p, c->occlusion, c->st);
  c->r->inst = I->id;
  c->r->flip = I->flip;
  for (j = 0; j < ARPR__IWORDS; j++) {
    uint32_t b = bits[j];
    while (b) {
      int i = 32 * j + arpr__ctz(b);
      b &= b - 1;
      arpr__inst_add(c, I, i, boxed);
    }
  }
  if (!c->r->n) return;
  arpr__rays_finish(c->r);
  arpr__run(c->r, arpr__hybrid_mode(c->r, c->mode, c->opt), c->opt, c->aw);
  arpr__rays_store(c->r);
  if (!c->occlusion) arpr__inst_merge(c, pos);
}

/* The rays of e that hit node e->node (box, not yet occluded); returns 1
   when any does. */
static int arpr__inst_node_rays(const arpr__ictx *c, arpr__ientry *e, int *first) {
  const arpr__node *n = &c->s->nodes[e->node];
  const double *g = c->s->inst_grow + 2 * (size_t)e->node;
  int j, any = 0;
  *first = -1;
  for (j = 0; j < ARPR__IWORDS; j++) {
    uint32_t b = e->bits[j], keep = 0;
    while (b) {
      int l = arpr__ctz(b), i = 32 * j + l;
      b &= b - 1;
      if (c->occlusion && c->p->occluded[i]) continue;
      if (arpr__ibox(c, n->lo, n->hi, g, i)) keep |= 1u << l;
    }
    e->bits[j] = keep;
    if (keep && *first < 0) *first = 32 * j + arpr__ctz(keep);
    any |= keep != 0;
  }
  return any;
}

/* The per-ray state (reciprocals, the caller's tmax, no hit yet) and the
   root entry: the valid rays. */
static void arpr__inst_packet_init(const arpr__ictx *c) {
  arpr_packet *p = c->p;
  arpr__iwork *w = c->w;
  arpr__ientry *e = &w->stack[0];
  int i;
  e->node = 0;
  memset(e->bits, 0, sizeof e->bits);
  for (i = 0; i < p->count; i++) {
    float o[3], d[3];
    o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
    d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
    arpr__out_clear(p, i);
    w->rcp[0][i] = 1.0f / d[0]; w->rcp[1][i] = 1.0f / d[1]; w->rcp[2][i] = 1.0f / d[2];
    w->tmax[i] = p->tmax[i];
    w->pos[i] = ARPR_NO_HIT;
    if (arpr__ray_valid(o, d, p->tmin[i], p->tmax[i])) e->bits[i / 32] |= 1u << (i % 32);
  }
}

static void arpr__inst_packet(const arpr__ictx *c) {
  const arpr_scene *s = c->s;
  arpr__ientry *stack = c->w->stack;
  int sp = 1;
  arpr__inst_packet_init(c);
  if (!s->inst_live) return;
  while (sp) {
    arpr__ientry *e = &stack[--sp];
    const arpr__node *n = &s->nodes[e->node];
    uint32_t k, cnt;
    int first;
    if (!arpr__inst_node_rays(c, e, &first)) continue;
    ARPR__STAT(c->st, traversal_steps, 1);
    cnt = arpr__node_count(n);
    if (cnt) {
      ARPR__STAT(c->st, primitive_visits, 1);
      for (k = 0; k < cnt; k++) arpr__inst_packet_one(c, s->inst_ids[n->first + k], e->bits, cnt == 1);
      continue;
    }
    k = c->w->rcp[arpr__node_axis(n)][first] < 0; /* the first ray's near child */
    stack[sp + 1] = *e; /* e is stack[sp]: copy its rays to the slot above first */
    stack[sp].node = arpr__node_child(n, 1 - (int)k);
    stack[sp + 1].node = arpr__node_child(n, (int)k);
    sp += 2;
  }
}

/* arpr_intersect / arpr_occluded (and the streams' packets) on an instance
   scene: SINGLE ray by ray through arpr__inst_trace1 (as arpr_intersect1),
   the other modes by arpr__inst_packet. */
static void arpr__inst_run(const arpr__ictx *c) {
  int i;
  if (c->mode == ARPR_MODE_SINGLE) {
    for (i = 0; i < c->p->count; i++) arpr__inst_packet1(c->s, c->p, i, c->occlusion, 0, c->st);
    return;
  }
  arpr__inst_packet(c);
}

/* The packet entry point's frame for an instance scene: the working copy
   (20 KB at ARPR_PACKET_MAX 256) and arpr__iwork (10 KB) on the stack. */
ARPR__NOINLINE void arpr__inst_trace(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                     const arpr_trace_options *o, arpr_stats *st, int occlusion) {
  arpr__rays r;
  arpr__iwork w;
  arpr__ictx c;
  c.s = s; c.p = p; c.occlusion = occlusion; c.mode = mode; c.opt = o; c.st = st;
  c.r = &r; c.aw = NULL; c.w = &w;
  arpr__inst_run(&c);
}

/* SINGLE on a plain scene straight from the caller's packet: each valid
   ray made ready (arpr__ray1_init, as the working copy's records are) and
   traced by the one-ray kernel, its answer written back; no working copy,
   the same bits as arpr__run's SINGLE. sim: count each ray in the
   simulated widths (ADAPTIVE's hybrid on a plain scene; an instance's rays
   and the hybrid's 16-lane SIMD groups are counted as SINGLE's and SIMD's,
   not in them). */
static void arpr__trace_plain1(const arpr_scene *s, arpr_packet *p, arpr_stats *st, int occlusion, int sim) {
  int i;
  for (i = 0; i < p->count; i++) {
    float o[3], d[3];
    arpr__ray1 q;
#ifdef ARPR_STATS
    uint64_t steps = st ? st->traversal_steps : 0, tris = st ? st->triangle_tests : 0;
#endif
    o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
    d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
    arpr__out_clear(p, i);
    if (!s->tri_count || !arpr__ray_valid(o, d, p->tmin[i], p->tmax[i])) continue;
    arpr__ray1_init(&q, s, o, d, p->tmin[i], p->tmax[i], occlusion);
    ARPR__STAT(st, rays, 1);
    arpr__trace1(s, &q, st);
#ifdef ARPR_STATS
    if (sim) arpr__sim_ray(st, steps, tris);
#endif
    (void)sim;
    if (occlusion) {
      p->occluded[i] = (uint8_t)q.hit;
      continue;
    }
    p->tmax[i] = q.t;
    p->tri[i] = q.tri;
    p->u[i] = q.u;
    p->v[i] = q.v;
    p->front[i] = (uint8_t)q.front;
  }
}

/* A packet of a plain scene in `mode`: SINGLE straight from the packet,
   the other modes on the working copy r (w: ADAPTIVE's state or NULL). */
static void arpr__plain_run(const arpr_scene *s, arpr_packet *p, arpr_mode mode, const arpr_trace_options *o,
                            arpr_stats *st, int occlusion, arpr__rays *r, arpr__awork *w) {
  /* the mode the packet runs in: AUTO's choice, or ADAPTIVE's hybrid's */
  arpr_mode run = mode == ARPR_MODE_AUTO ? arpr__auto_packet(s, p) : arpr__hybrid_packet(s, p, mode, o);
  if (run == ARPR_MODE_SINGLE) { /* ray by ray; counted in the simulated widths when the hybrid chose it */
    arpr__trace_plain1(s, p, st, occlusion, mode == ARPR_MODE_ADAPTIVE);
    return;
  }
  arpr__rays_load(r, s, p, occlusion, st);
  arpr__run(r, run, o, w);
  arpr__rays_store(r);
}

/* The packet entry point's frame for a plain scene. */
ARPR__NOINLINE void arpr__trace_plain(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                      const arpr_trace_options *o, arpr_stats *st, int occlusion) {
  arpr__rays r;
  arpr__plain_run(s, p, mode, o, st, occlusion, &r, NULL);
}

/* >>tracer: a packet's working set in memory of its own instead of the
   stack frames above (arpr__trace_plain, arpr__inst_trace), for tracers
   and the streams; the same traversal on the same buffers' contents, so
   the same bits. */
typedef struct arpr__work {
  arpr__rays r;      /* the working copy of a packet */
  arpr__awork work;  /* ADAPTIVE's and EXACT's state */
  arpr__iwork iwork; /* an instance scene's per-ray state */
} arpr__work;

struct arpr_tracer {
  arpr_allocator alloc; /* what made it, and frees it */
  arpr__work w;
};

/* The packet in `mode` with the working set w, or (w NULL) on the stack. */
static void arpr__trace_in(arpr__work *w, const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                           const arpr_trace_options *o, arpr_stats *st, int occlusion) {
  arpr__ictx c;
  if (!w) {
    if (s->inst) arpr__inst_trace(s, p, mode, o, st, occlusion);
    else arpr__trace_plain(s, p, mode, o, st, occlusion);
    return;
  }
  if (!s->inst) {
    arpr__plain_run(s, p, mode, o, st, occlusion, &w->r, &w->work);
    return;
  }
  c.s = s; c.p = p; c.occlusion = occlusion; c.mode = mode; c.opt = o; c.st = st;
  c.r = &w->r; c.aw = &w->work; c.w = &w->iwork;
  arpr__inst_run(&c);
}

static arpr_status arpr__trace_with(arpr_tracer *t, const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                    const arpr_trace_options *o, arpr_stats *st, int occlusion) {
  arpr_trace_options def;
  arpr_status status = arpr__check_trace(s, p, mode, o);
  if (status != ARPR_OK) return status;
  if (!o) { def = arpr_trace_options_default(); o = &def; }
#ifndef ARPR_STATS
  st = NULL;
#endif
#ifdef ARPR_USE_REFERENCE
  mode = ARPR_MODE_SINGLE;
#endif
  arpr__trace_in(t ? &t->w : NULL, s, p, mode, o, st, occlusion);
  return ARPR_OK;
}

static arpr_status arpr__trace(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                               const arpr_trace_options *o, arpr_stats *st, int occlusion) {
  return arpr__trace_with(NULL, s, p, mode, o, st, occlusion);
}

ARPR__DEF arpr_status arpr_tracer_create(arpr_tracer **out, const arpr_allocator *allocator) {
  arpr_allocator a;
  arpr_tracer *t;
  if (!out) return ARPR_ERR_NULL;
  *out = NULL;
  if (allocator) a = *allocator;
  else { a.alloc = NULL; a.free = NULL; a.user = NULL; }
  if ((a.alloc == NULL) != (a.free == NULL)) return ARPR_ERR_BAD_OPTION; /* as a scene's: both or neither */
  t = (arpr_tracer *)arpr__alloc(&a, sizeof(arpr_tracer));
  if (!t) return ARPR_ERR_OUT_OF_MEMORY;
  t->alloc = a;
  *out = t;
  return ARPR_OK;
}

ARPR__DEF void arpr_tracer_destroy(arpr_tracer *t) {
  arpr_allocator a;
  if (!t) return;
  a = t->alloc;
  arpr__free(&a, t);
}

ARPR__DEF arpr_status arpr_tracer_intersect(arpr_tracer *t, const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                            const arpr_trace_options *o, arpr_stats *st) {
  if (!t) return ARPR_ERR_NULL;
  return arpr__trace_with(t, s, p, mode, o, st, 0);
}
ARPR__DEF arpr_status arpr_tracer_occluded(arpr_tracer *t, const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                           const arpr_trace_options *o, arpr_stats *st) {
  if (!t) return ARPR_ERR_NULL;
  return arpr__trace_with(t, s, p, mode, o, st, 1);
}

ARPR__DEF arpr_status arpr_intersect(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                     arpr_stats *st) {
  return arpr__trace(s, p, mode, NULL, st, 0);
}
ARPR__DEF arpr_status arpr_occluded(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                    arpr_stats *st) {
  return arpr__trace(s, p, mode, NULL, st, 1);
}
ARPR__DEF arpr_status arpr_intersect_ex(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                        const arpr_trace_options *o, arpr_stats *st) {
  return arpr__trace(s, p, mode, o, st, 0);
}
ARPR__DEF arpr_status arpr_occluded_ex(const arpr_scene *s, arpr_packet *p, arpr_mode mode,
                                       const arpr_trace_options *o, arpr_stats *st) {
  return arpr__trace(s, p, mode, o, st, 1);
}

static arpr_status arpr__reference(const arpr_scene *s, arpr_packet *p, int occlusion) {
  arpr__rays r;
  arpr_status status = arpr__check_trace(s, p, ARPR_MODE_SINGLE, NULL);
  int i;
  if (status != ARPR_OK) return status;
  if (s->inst) {
    for (i = 0; i < p->count; i++) arpr__inst_packet1(s, p, i, occlusion, 1, NULL);
    return ARPR_OK;
  }
  arpr__rays_load(&r, s, p, occlusion, NULL);
  for (i = 0; i < r.n; i++) {
    arpr__ray1 q;
    arpr__ray1_get(&r, i, &q);
    arpr__all1(s, &q);
    arpr__ray1_put(&r, i, &q);
  }
  arpr__rays_store(&r);
  return ARPR_OK;
}
/* A ray of the one-ray API made ready; 0 when it cannot hit anything. */
static int arpr__ray1_load(arpr__ray1 *q, const arpr_scene *s, const arpr_ray *ray, int occlusion) {
  if (!s || !ray || !s->tri_count || !arpr__ray_valid(ray->org, ray->dir, ray->tmin, ray->tmax)) return 0;
  arpr__ray1_init(q, s, ray->org, ray->dir, ray->tmin, ray->tmax, occlusion);
  return 1;
}

/* arpr_intersect1 on an instance scene (hit already holds the miss). */
static int arpr__inst_intersect1(const arpr_scene *s, const arpr_ray *ray, arpr_hit *hit) {
  arpr__iray w;
  if (!arpr__ray_valid(ray->org, ray->dir, ray->tmin, ray->tmax)) return 0;
  arpr__iray_init(&w, ray->org, ray->dir, ray->tmin, ray->tmax, ray->mask, 0, 0);
  arpr__inst_trace1(s, &w, NULL);
  if (!w.hit) return 0;
  hit->t = w.t; hit->u = w.u; hit->v = w.v; hit->tri = w.tri; hit->inst = s->inst[w.pos].id; hit->front = w.front;
  return 1;
}

ARPR__DEF int arpr_intersect1(const arpr_scene *s, const arpr_ray *ray, arpr_hit *hit) {
  arpr__ray1 q;
  if (!hit) return 0;
  hit->t = ray ? ray->tmax : 0;
  hit->u = hit->v = 0;
  hit->tri = hit->inst = ARPR_NO_HIT;
  hit->front = 0;
  if (s && s->inst && ray) return arpr__inst_intersect1(s, ray, hit);
  if (!arpr__ray1_load(&q, s, ray, 0)) return 0;
  arpr__trace1(s, &q, NULL);
  if (q.tri == ARPR_NO_HIT) return 0;
  hit->t = q.t;
  hit->u = q.u;
  hit->v = q.v;
  hit->tri = q.tri;
  hit->front = q.front;
  return 1;
}

ARPR__DEF int arpr_occluded1(const arpr_scene *s, const arpr_ray *ray) {
  arpr__ray1 q;
  if (s && s->inst && ray) {
    arpr__iray w;
    if (!arpr__ray_valid(ray->org, ray->dir, ray->tmin, ray->tmax)) return 0;
    arpr__iray_init(&w, ray->org, ray->dir, ray->tmin, ray->tmax, ray->mask, 1, 0);
    arpr__inst_trace1(s, &w, NULL);
    return w.hit;
  }
  if (!arpr__ray1_load(&q, s, ray, 1)) return 0;
  arpr__trace1(s, &q, NULL);
  return q.hit;
}

ARPR__DEF arpr_status arpr_intersect_reference(const arpr_scene *s, arpr_packet *p) {
  return arpr__reference(s, p, 0);
}
ARPR__DEF arpr_status arpr_occluded_reference(const arpr_scene *s, arpr_packet *p) {
  return arpr__reference(s, p, 1);
}

ARPR__DEF arpr_status arpr_packet_set_ray(arpr_packet *p, int i, const float o[3], const float d[3],
                                          float tmin, float tmax) {
  if (!p || !o || !d) return ARPR_ERR_NULL;
  if (i < 0 || i >= ARPR_PACKET_MAX) return ARPR_ERR_PACKET_SIZE;
  p->ox[i] = o[0]; p->oy[i] = o[1]; p->oz[i] = o[2];
  p->dx[i] = d[0]; p->dy[i] = d[1]; p->dz[i] = d[2];
  p->tmin[i] = tmin;
  p->tmax[i] = tmax;
  p->mask[i] = 0xFFFFFFFFu;
  return ARPR_OK;
}

/* >>stream: any number of rays; the library forms the packets ------------- */
/* The rays are cut into packets of ARPR_PACKET_MAX, in the caller's order
   or (stream_sort) in the order of a 30-bit key per valid ray: direction
   octant (3 bits), the Morton code of the origin's cell in a 32^3 grid
   over the scene's bounds (15 bits), the Morton code of the direction's
   cell in a 16^3 grid of its components' magnitudes scaled to a largest
   of 1 (12 bits); stable LSD radix sort, 3 passes of 10 bits, in windows
   of ARPR__SWIN rays; a window whose packets mostly are camera tiles
   already (AUTO's test, sampled) stays in the caller's order. With
   sorting, bad rays get their miss at once; without, the packet load skips them as always. Each
   packet's answers go back to the caller's slots. The working set is one
   allocation per call (arpr__stream, then the window's keys), ADAPTIVE's
   state included, so the stack holds little more than the traversal
   stacks. */
#define ARPR__SWIN ((size_t)1 << 18)

typedef struct arpr__stream {
  arpr__work w;                 /* one packet's working set (>>tracer) */
  arpr_packet p;                /* the packet */
  size_t slot[ARPR_PACKET_MAX]; /* caller index of packet ray i */
  uint32_t hist[1024];          /* radix counts */
  uint64_t *keys, *tmp;         /* key << 32 | ray index, per valid ray */
  const arpr_ray *rays;
  arpr_hit *hits;               /* the outputs: hits, or ... */
  uint8_t *occ;                 /* ... occlusion flags */
  arpr_mode mode;
  const arpr_trace_options *opt;
  arpr_stats *stats;
} arpr__stream;

static arpr_status arpr__check_stream(const arpr_scene *s, const arpr_ray *rays, const void *out, size_t count,
                                      arpr_mode mode, const arpr_trace_options *o) {
  if (!s || (count && (!rays || !out))) return ARPR_ERR_NULL;
  if ((int)mode < 0 || (int)mode >= ARPR_MODE_COUNT) return ARPR_ERR_BAD_MODE;
  return arpr__check_trace_options(o);
}

/* The answer of a ray no packet traces (a bad ray): a miss. */
static void arpr__stream_miss(arpr__stream *S, size_t j) {
  if (S->occ) { S->occ[j] = 0; return; }
  S->hits[j].t = S->rays[j].tmax;
  S->hits[j].u = S->hits[j].v = 0;
  S->hits[j].tri = S->hits[j].inst = ARPR_NO_HIT;
  S->hits[j].front = 0;
}

/* Caller ray j into slot i of the packet. */
static void arpr__stream_get(arpr__stream *S, int i, size_t j) {
  const arpr_ray *q = &S->rays[j];
  arpr_packet *p = &S->p;
  p->ox[i] = q->org[0]; p->oy[i] = q->org[1]; p->oz[i] = q->org[2];
  p->dx[i] = q->dir[0]; p->dy[i] = q->dir[1]; p->dz[i] = q->dir[2];
  p->tmin[i] = q->tmin; p->tmax[i] = q->tmax; p->mask[i] = q->mask;
  S->slot[i] = j;
}

/* Traces the n rays of the packet; their answers into the caller's slots. */
static void arpr__stream_trace(arpr__stream *S, const arpr_scene *s, int n) {
  arpr_packet *p = &S->p;
  int i;
  p->count = n;
  arpr__trace_in(&S->w, s, p, S->mode, S->opt, S->stats, S->occ != NULL);
  for (i = 0; i < n; i++) {
    size_t j = S->slot[i];
    if (S->occ) { S->occ[j] = p->occluded[i]; continue; }
    S->hits[j].t = p->tmax[i]; S->hits[j].u = p->u[i]; S->hits[j].v = p->v[i];
    S->hits[j].tri = p->tri[i]; S->hits[j].inst = p->inst[i]; S->hits[j].front = p->front[i];
  }
}

/* Rays first..first+n-1 in the caller's order. */
static void arpr__stream_plain(arpr__stream *S, const arpr_scene *s, size_t first, size_t n) {
  size_t a;
  int i;
  for (a = 0; a < n; a += (size_t)i) {
    for (i = 0; i < ARPR_PACKET_MAX && a + (size_t)i < n; i++) arpr__stream_get(S, i, first + a + (size_t)i);
    arpr__stream_trace(S, s, i);
  }
}

/* The 5 bits of x at every third position. */
static uint32_t arpr__spread5(uint32_t x) {
  uint32_t r = 0;
  int b;
  for (b = 0; b < 5; b++) r |= ((x >> b) & 1u) << (3 * b);
  return r;
}

/* f clamped to 0..top and truncated (NaN: 0) */
ARPR__INLINE uint32_t arpr__cell(float f, float top) {
  if (!(f >= 0)) return 0;
  return f >= top ? (uint32_t)top : (uint32_t)f;
}

/* The sort key of a valid ray (above); lo, scale: the grid. */
static uint32_t arpr__stream_key(const arpr_ray *q, const float *lo, const float *scale) {
  const float *d = q->dir;
  float m = arpr__maxf(arpr__absf(d[0]), arpr__maxf(arpr__absf(d[1]), arpr__absf(d[2])));
  uint32_t oct = 0, org = 0, dir = 0;
  int k;
  for (k = 0; k < 3; k++) {
    oct |= (uint32_t)(d[k] < 0) << k;
    org |= arpr__spread5(arpr__cell((q->org[k] - lo[k]) * scale[k], 31.0f)) << (2 - k);
    dir |= arpr__spread5(arpr__cell(arpr__absf(d[k]) / m * 16.0f, 15.0f)) << (2 - k);
  }
  return oct << 27 | org << 12 | dir;
}

/* Stable radix sort of keys[0..n) by bits 32..61 (10 per pass, into tmp
   and back: the result ends in S->keys, whose pointer may swap). */
static void arpr__stream_sort(arpr__stream *S, size_t n) {
  int pass;
  for (pass = 0; pass < 3; pass++) {
    int shift = 32 + 10 * pass;
    uint32_t sum = 0, c;
    uint64_t *t;
    size_t i;
    memset(S->hist, 0, sizeof S->hist);
    for (i = 0; i < n; i++) S->hist[(S->keys[i] >> shift) & 1023u]++;
    for (i = 0; i < 1024; i++) { c = S->hist[i]; S->hist[i] = sum; sum += c; }
    for (i = 0; i < n; i++) S->tmp[S->hist[(S->keys[i] >> shift) & 1023u]++] = S->keys[i];
    t = S->keys; S->keys = S->tmp; S->tmp = t;
  }
}

/* 1 when rays[0..n) form a camera tile: one origin (within 2^-10 of the
   scene's extent) and directions close (AUTO's test). */
static int arpr__tile_like(const arpr_scene *s, const arpr_ray *q, size_t n) {
  float lo[6], hi[6];
  size_t i;
  int k;
  for (k = 0; k < 6; k++) { lo[k] = FLT_MAX; hi[k] = -FLT_MAX; }
  for (i = 0; i < n; i++) {
    const float *d = q[i].dir;
    float m = arpr__maxf(arpr__absf(d[0]), arpr__maxf(arpr__absf(d[1]), arpr__absf(d[2]))), inv;
    if (!(m > 0 && m < INFINITY)) return 0;
    inv = 1.0f / m;
    for (k = 0; k < 3; k++) {
      lo[k] = arpr__minf(lo[k], q[i].org[k]); hi[k] = arpr__maxf(hi[k], q[i].org[k]);
      lo[3 + k] = arpr__minf(lo[3 + k], d[k] * inv); hi[3 + k] = arpr__maxf(hi[3 + k], d[k] * inv);
    }
  }
  return arpr__tile_ranges(s, lo, hi);
}

/* 1 when most of the caller's packets of rays[0..n) are camera tiles
   (every 8th packet looked at): sorting would only scatter them. */
static int arpr__stream_tiled(const arpr_scene *s, const arpr_ray *q, size_t n) {
  size_t a, step = 8 * (size_t)ARPR_PACKET_MAX, seen = 0, tiles = 0;
  for (a = 0; a < n; a += step, seen++) {
    size_t len = n - a < (size_t)ARPR_PACKET_MAX ? n - a : (size_t)ARPR_PACKET_MAX;
    tiles += (size_t)arpr__tile_like(s, q + a, len);
  }
  return 2 * tiles > seen;
}

/* Rays first..first+n-1 (n <= ARPR__SWIN), sorted into packets. */
static void arpr__stream_sorted(arpr__stream *S, const arpr_scene *s, size_t first, size_t n) {
  const float *lo = s->nodes[0].lo, *hi = s->nodes[0].hi;
  float scale[3];
  size_t a, m = 0;
  int i, k;
  for (k = 0; k < 3; k++) scale[k] = hi[k] > lo[k] ? 32.0f / (hi[k] - lo[k]) : 0.0f;
  for (a = 0; a < n; a++) {
    const arpr_ray *q = &S->rays[first + a];
    if (!arpr__ray_valid(q->org, q->dir, q->tmin, q->tmax)) { arpr__stream_miss(S, first + a); continue; }
    S->keys[m++] = (uint64_t)arpr__stream_key(q, lo, scale) << 32 | (uint64_t)a;
  }
  arpr__stream_sort(S, m);
  for (a = 0; a < m; a += (size_t)i) {
    for (i = 0; i < ARPR_PACKET_MAX && a + (size_t)i < m; i++)
      arpr__stream_get(S, i, first + (size_t)(S->keys[a + (size_t)i] & 0xFFFFFFFFu));
    arpr__stream_trace(S, s, i);
  }
}

static arpr_status arpr__stream_run(const arpr_scene *s, const arpr_ray *rays, arpr_hit *hits, uint8_t *occ,
                                    size_t count, arpr_mode mode, const arpr_trace_options *o, arpr_stats *st) {
  arpr_trace_options def;
  arpr__stream *S;
  size_t first, win;
  arpr_status status = arpr__check_stream(s, rays, hits ? (const void *)hits : (const void *)occ, count, mode, o);
  if (status != ARPR_OK || count == 0) return status;
  if (!o) { def = arpr_trace_options_default(); o = &def; }
  win = o->stream_sort ? (count < ARPR__SWIN ? count : ARPR__SWIN) : 0;
  S = (arpr__stream *)arpr__alloc(&s->alloc, sizeof(arpr__stream) + 2 * sizeof(uint64_t) * win);
  if (!S) return ARPR_ERR_OUT_OF_MEMORY;
  S->keys = (uint64_t *)(void *)(S + 1);
  S->tmp = S->keys + win;
  S->rays = rays; S->hits = hits; S->occ = occ; S->opt = o;
#ifdef ARPR_STATS
  S->stats = st;
#else
  S->stats = NULL;
  (void)st;
#endif
#ifdef ARPR_USE_REFERENCE
  mode = ARPR_MODE_SINGLE;
#endif
  S->mode = mode;
  if (!win) arpr__stream_plain(S, s, 0, count);
  for (first = 0; win && first < count; first += ARPR__SWIN) {
    size_t n = count - first < ARPR__SWIN ? count - first : ARPR__SWIN;
    if (arpr__stream_tiled(s, rays + first, n)) arpr__stream_plain(S, s, first, n);
    else arpr__stream_sorted(S, s, first, n);
  }
  arpr__free(&s->alloc, S);
  return ARPR_OK;
}

ARPR__DEF arpr_status arpr_intersect_stream(const arpr_scene *s, const arpr_ray *rays, arpr_hit *hits,
                                            size_t count, arpr_mode mode, const arpr_trace_options *o,
                                            arpr_stats *st) {
  return arpr__stream_run(s, rays, hits, NULL, count, mode, o, st);
}
ARPR__DEF arpr_status arpr_occluded_stream(const arpr_scene *s, const arpr_ray *rays, uint8_t *occluded,
                                           size_t count, arpr_mode mode, const arpr_trace_options *o,
                                           arpr_stats *st) {
  return arpr__stream_run(s, rays, NULL, occluded, count, mode, o, st);
}

/* >>offset: secondary-ray origins off a surface ------------------------------ */
/* arpr_offset_origin: Waechter and Binder's integer-ulp offset (Ray Tracing
   Gems, 2019), with their fixed absolute step near the origin (1/65536 below
   1/32, which made pictures depend on the scene's units) replaced by 16
   ulps of the point's largest coordinate, so the step scales with the scene.
   arpr_hit_origin: the hit point from the triangle's vertices, moved off the
   exact plane by twice a bound on its rounding error (pbrt-v4's way); the
   triangle test's |t| > dt rule then rejects the surface the ray leaves. */
#define ARPR__OFFSET_ULPS 16.0f

/* 2^(exponent of x - 23): one ulp of |x| (x finite, > 0) */
static float arpr__ulp(float x) {
  int e;
  (void)frexpf(x, &e);
  return ldexpf(1.0f, e - 24 < -149 ? -149 : e - 24);
}

/* out = p + step*n, each moved coordinate at least one ulp off p towards n */
static void arpr__step_off(const float p[3], const double n[3], double step, float out[3]) {
  int k;
  for (k = 0; k < 3; k++) {
    float q = (float)((double)p[k] + arpr__muld(step, n[k]));
    if (n[k] > 0 && !(q > p[k])) q = nextafterf(p[k], INFINITY);
    if (n[k] < 0 && !(q < p[k])) q = nextafterf(p[k], -INFINITY);
    out[k] = q;
  }
}

ARPR__DEF void arpr_offset_origin(const float p[3], const float n[3], float out[3]) {
  double len = sqrt(arpr__dot3d(n[0], n[1], n[2], n[0], n[1], n[2])), nn[3];
  float m = arpr__maxf(arpr__absf(p[0]), arpr__maxf(arpr__absf(p[1]), arpr__absf(p[2])));
  int k;
  if (!(len > 0) || !(len < INFINITY) || !arpr__finitef(m)) {
    out[0] = p[0]; out[1] = p[1]; out[2] = p[2];
    return;
  }
  for (k = 0; k < 3; k++) nn[k] = (double)n[k] / len;
  arpr__step_off(p, nn, (double)ARPR__OFFSET_ULPS * (double)arpr__ulp(m > FLT_MIN ? m : FLT_MIN), out);
}

ARPR__DEF arpr_status arpr_hit_origin(const arpr_scene *s, uint32_t tri, float u, float v,
                                      const float dir[3], float out[3]) {
  float a[3], b[3], c[3], p[3], q[3];
  double e1[3], e2[3], n[3], len, dn, err = 0, w = 1.0 - (double)u - (double)v;
  arpr_status st;
  int k;
  if (!dir || !out) return ARPR_ERR_NULL;
  if ((st = arpr_scene_get_triangle(s, tri, a, b, c)) != ARPR_OK) return st;
  if (!arpr__finitef(u) || !arpr__finitef(v) || !arpr__finitef(dir[0]) || !arpr__finitef(dir[1]) ||
      !arpr__finitef(dir[2]))
    return ARPR_ERR_NONFINITE;
  for (k = 0; k < 3; k++) {
    p[k] = (float)((arpr__muld(w, a[k]) + arpr__muld(u, b[k])) + arpr__muld(v, c[k]));
    e1[k] = (double)b[k] - a[k];
    e2[k] = (double)c[k] - a[k];
  }
  n[0] = arpr__muld(e1[1], e2[2]) - arpr__muld(e1[2], e2[1]);
  n[1] = arpr__muld(e1[2], e2[0]) - arpr__muld(e1[0], e2[2]);
  n[2] = arpr__muld(e1[0], e2[1]) - arpr__muld(e1[1], e2[0]);
  len = sqrt(arpr__dot3d(n[0], n[1], n[2], n[0], n[1], n[2]));
  if (!(len > 0) || !(len < INFINITY)) { /* degenerate: no plane to leave */
    for (k = 0; k < 3; k++) q[k] = p[k];
  } else {
    dn = arpr__dot3d(n[0], n[1], n[2], dir[0], dir[1], dir[2]);
    for (k = 0; k < 3; k++) {
      double terms = (fabs(arpr__muld(w, a[k])) + fabs(arpr__muld(u, b[k]))) + fabs(arpr__muld(v, c[k]));
      n[k] = (dn < 0 ? -n[k] : n[k]) / len;
      /* one ulp of p (its rounding to float, twice over) plus the double
         evaluation's error (a few 2^-53 of the terms; 2^-49 is generous) */
      err += arpr__muld(fabs(n[k]), (double)arpr__ulp(arpr__absf(p[k]) > FLT_MIN ? arpr__absf(p[k]) : FLT_MIN) +
                                        arpr__muld(terms, 1.7763568394002505e-15));
    }
    arpr__step_off(p, n, 2.0 * err, q);
  }
  /* barycentrics far outside the triangle can put the point beyond float
     (found from outside): a status, out untouched, as arpr_instance_hit_origin */
  if (!arpr__finitef(q[0]) || !arpr__finitef(q[1]) || !arpr__finitef(q[2])) return ARPR_ERR_NONFINITE;
  for (k = 0; k < 3; k++) out[k] = q[k];
  return ARPR_OK;
}

/* arpr_instance_hit_origin: the world point of the hit is computed in
   double from the object-space vertices; the step along the world normal
   starts at one ulp of the point's coordinates (weighted by the normal)
   and doubles until the origin, put through arpr__inst_xform as every
   trace puts it, lies on the leaving side of the triangle's exact plane by
   more than the double evaluation's error (2^-40 of the terms, generous):
   the triangle test's |t| > dt rule then rejects the surface. */
static int arpr__plane_side_ok(const double n[3], const float a[3], const float oo[3], double side) {
  double dist = 0, terms = 0;
  int k;
  for (k = 0; k < 3; k++) {
    dist += arpr__muld(n[k], (double)oo[k] - (double)a[k]);
    terms += arpr__muld(fabs(n[k]), fabs((double)oo[k]) + fabs((double)a[k]));
  }
  return dist * side > terms * 9.094947017729282e-13;
}

/* out = pw + step * nw in float, each coordinate with a normal component
   moved at least one ulp off pw's rounding towards it. */
static void arpr__step_off_d(const double pw[3], const double nw[3], double step, float out[3]) {
  int k;
  for (k = 0; k < 3; k++) {
    float p = (float)pw[k], q = (float)(pw[k] + arpr__muld(step, nw[k]));
    if (nw[k] > 0 && !(q > p)) q = nextafterf(p, INFINITY);
    if (nw[k] < 0 && !(q < p)) q = nextafterf(p, -INFINITY);
    out[k] = q;
  }
}

ARPR__DEF arpr_status arpr_instance_hit_origin(const arpr_instance *in, uint32_t tri, float u, float v,
                                               const float dir[3], float out[3]) {
  arpr__inst I;
  float a[3], b[3], c[3], res[3], oo[3], dd[3];
  double w = 1.0 - (double)u - (double)v, po[3], no[3], pw[3], nw[3], len = 0, step = 0, side;
  arpr_status st;
  int k, r, tries;
  if (!in || !dir || !out) return ARPR_ERR_NULL;
  if (!in->scene) return ARPR_ERR_NULL;
  if (in->scene->inst) return ARPR_ERR_KIND;
  if ((st = arpr__inst_prepare(in, &I)) != ARPR_OK) return st == ARPR_ERR_RANGE ? ARPR_ERR_NONFINITE : st;
  if ((st = arpr_scene_get_triangle(in->scene, tri, a, b, c)) != ARPR_OK) return st;
  if (!arpr__finitef(u) || !arpr__finitef(v) || !arpr__ray_valid(dir, dir, 0, 0)) return ARPR_ERR_NONFINITE;
  for (k = 0; k < 3; k++) po[k] = (arpr__muld(w, a[k]) + arpr__muld(u, b[k])) + arpr__muld(v, c[k]);
  no[0] = arpr__muld((double)b[1] - a[1], (double)c[2] - a[2]) - arpr__muld((double)b[2] - a[2], (double)c[1] - a[1]);
  no[1] = arpr__muld((double)b[2] - a[2], (double)c[0] - a[0]) - arpr__muld((double)b[0] - a[0], (double)c[2] - a[2]);
  no[2] = arpr__muld((double)b[0] - a[0], (double)c[1] - a[1]) - arpr__muld((double)b[1] - a[1], (double)c[0] - a[0]);
  for (r = 0; r < 3; r++) { /* world point M*po and normal inv^T*no */
    const float *M = in->transform + 4 * r;
    pw[r] = arpr__dot3d(M[0], M[1], M[2], po[0], po[1], po[2]) + M[3];
    nw[r] = arpr__dot3d(I.inv[r], I.inv[4 + r], I.inv[8 + r], no[0], no[1], no[2]);
    len += arpr__muld(nw[r], nw[r]);
  }
  len = sqrt(len);
  for (k = 0; k < 3; k++) res[k] = (float)pw[k];
  if (!arpr__finitef(res[0]) || !arpr__finitef(res[1]) || !arpr__finitef(res[2])) return ARPR_ERR_NONFINITE;
  if (!(len > 0) || !(len < INFINITY)) { /* degenerate: no plane to leave */
    for (k = 0; k < 3; k++) out[k] = res[k];
    return ARPR_OK;
  }
  if (!arpr__inst_xform(&I, res, dir, oo, dd)) return ARPR_ERR_NONFINITE;
  /* the side the traced ray leaves to: its object direction as traced */
  side = arpr__dot3d(no[0], no[1], no[2], dd[0], dd[1], dd[2]) < 0 ? -1.0 : 1.0;
  for (k = 0; k < 3; k++) {
    nw[k] = side * nw[k] / len;
    step += arpr__muld(fabs(nw[k]), (double)arpr__ulp(arpr__absf(res[k]) > FLT_MIN ? arpr__absf(res[k]) : FLT_MIN));
  }
  for (tries = 0; tries < 200; tries++, step *= 2) {
    arpr__step_off_d(pw, nw, step, res);
    if (!arpr__finitef(res[0]) || !arpr__finitef(res[1]) || !arpr__finitef(res[2])) break;
    if (arpr__inst_xform(&I, res, dir, oo, dd) && arpr__plane_side_ok(no, a, oo, side)) {
      for (k = 0; k < 3; k++) out[k] = res[k];
      return ARPR_OK;
    }
  }
  return ARPR_ERR_NONFINITE;
}

/* >>stats: counters ------------------------------------------------------------ */
ARPR__DEF void arpr_stats_reset(arpr_stats *st) {
  if (st) memset(st, 0, sizeof(*st));
}
ARPR__DEF void arpr_stats_add(arpr_stats *total, const arpr_stats *part) {
  uint64_t *t = (uint64_t *)(void *)total;
  const uint64_t *q = (const uint64_t *)(const void *)part;
  size_t i;
  if (!total || !part) return;
  for (i = 0; i < sizeof(arpr_stats) / sizeof(uint64_t); i++) t[i] += q[i];
}
ARPR__DEF int arpr_stats_enabled(void) { return ARPR__STATS_ON; }
ARPR__DEF int arpr_simd_width(void) { return ARPR__W; }

/* >>names: statuses and modes ---------------------------------------------------- */
ARPR__DEF const char *arpr_status_string(arpr_status status) {
  switch (status) {
#define ARPR__STATUS_CASE(name, value, text) case name: return #name ": " text;
    ARPR__STATUS_LIST(ARPR__STATUS_CASE)
#undef ARPR__STATUS_CASE
  default: return "ARPR_ERR_UNKNOWN: unknown status";
  }
}

static const char *const arpr__mode_names[ARPR_MODE_COUNT] = { "adaptive", "single", "simd", "packet", "exact",
                                                               "auto" };
ARPR__DEF const char *arpr_mode_name(arpr_mode mode) {
  if ((int)mode < 0 || (int)mode >= ARPR_MODE_COUNT) return "unknown";
  return arpr__mode_names[mode];
}
ARPR__DEF arpr_status arpr_mode_parse(const char *name, arpr_mode *mode) {
  int i;
  if (!name || !mode) return ARPR_ERR_NULL;
  for (i = 0; i < ARPR_MODE_COUNT; i++)
    if (strcmp(name, arpr__mode_names[i]) == 0) { *mode = (arpr_mode)i; return ARPR_OK; }
  return ARPR_ERR_BAD_MODE;
}

/* >>render: the rendering driver and its shading callback -------------------- */
/* Tiles are handed out in order to the threads; every pixel's value depends
   only on its own samples, summed in sample order, so the image does not
   depend on the thread count. A tile larger than ARPR_PACKET_MAX rays is
   traced in several packets. */
ARPR__DEF uint32_t arpr_pixel_seed(uint32_t seed, int x, int y, int sample) {
  uint32_t h = seed * 0x9E3779B9u ^ (uint32_t)x * 0x85EBCA6Bu ^ (uint32_t)y * 0xC2B2AE35u ^
               (uint32_t)sample * 0x27D4EB2Fu;
  h ^= h >> 16; h *= 0x7FEB352Du;
  h ^= h >> 15; h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}

typedef struct arpr__render {
  const arpr_render_desc *d;
  int tile, tile_w, tile_h, tiles_x, tiles, next, done; /* tile_w/h: buffer */
  arpr_status status;
#if ARPR__THREADS
  pthread_mutex_t lock;
#endif
} arpr__render;

typedef struct arpr__worker {
  arpr__render *job;
  int thread;
  arpr_stats stats;
  arpr_packet packet;
  arpr_tracer *tracer; /* its packets' working set (and the shader's) */
  int x[ARPR_PACKET_MAX], y[ARPR_PACKET_MAX];
  uint32_t seed[ARPR_PACKET_MAX];
  float rgb[3 * ARPR_PACKET_MAX];
} arpr__worker;

static void arpr__lock(arpr__render *j) {
#if ARPR__THREADS
  pthread_mutex_lock(&j->lock);
#else
  (void)j;
#endif
}
static void arpr__unlock(arpr__render *j) {
#if ARPR__THREADS
  pthread_mutex_unlock(&j->lock);
#else
  (void)j;
#endif
}

/* One packet of primary rays (pixels first..first+count of the tile);
   shaded only when it was traced. */
static arpr_status arpr__render_batch(arpr__worker *w, int x0, int y0, int tw, int first, int count,
                               int sample) {
  const arpr_render_desc *d = w->job->d;
  arpr_shade_batch b;
  arpr_status st;
  int i;
  for (i = 0; i < count; i++) {
    float o[3], dir[3];
    w->x[i] = x0 + (first + i) % tw;
    w->y[i] = y0 + (first + i) / tw;
    w->seed[i] = arpr_pixel_seed(d->seed, w->x[i], w->y[i], sample);
    d->camera(d->user, w->x[i], w->y[i], sample, w->seed[i], o, dir);
    arpr_packet_set_ray(&w->packet, i, o, dir, 0.0f, INFINITY);
  }
  w->packet.count = count;
  st = arpr_tracer_intersect(w->tracer, d->scene, &w->packet, d->mode, d->options, &w->stats);
  if (st != ARPR_OK) return st;
  b.scene = d->scene; b.hits = &w->packet; b.count = count;
  b.x = w->x; b.y = w->y; b.sample = sample; b.seed = w->seed; b.rgb = w->rgb;
  b.mode = d->mode; b.options = d->options; b.stats = &w->stats; b.thread = w->thread; b.tracer = w->tracer;
  d->shade(d->user, &b);
  return ARPR_OK;
}

static arpr_status arpr__render_tile(arpr__worker *w, int tile, float *acc) {
  const arpr_render_desc *d = w->job->d;
  int ts = w->job->tile, x0 = tile % w->job->tiles_x * ts, y0 = tile / w->job->tiles_x * ts;
  int tw = d->width - x0 < ts ? d->width - x0 : ts, th = d->height - y0 < ts ? d->height - y0 : ts;
  int s, first, i, c, n = tw * th;
  for (i = 0; i < 3 * n; i++) acc[i] = 0;
  for (s = 0; s < d->samples; s++)
    for (first = 0; first < n; first += ARPR_PACKET_MAX) {
      int count = n - first < ARPR_PACKET_MAX ? n - first : ARPR_PACKET_MAX;
      arpr_status st = arpr__render_batch(w, x0, y0, tw, first, count, s);
      if (st != ARPR_OK) return st;
      for (i = 0; i < 3 * count; i++) acc[3 * first + i] += w->rgb[i];
    }
  for (i = 0; i < n; i++)
    for (c = 0; c < 3; c++)
      d->image[3 * ((size_t)(y0 + i / tw) * (size_t)d->width + (size_t)(x0 + i % tw)) + c] =
          acc[3 * i + c] / (float)d->samples;
  return ARPR_OK;
}

static void *arpr__render_thread(void *arg) {
  arpr__worker *w = (arpr__worker *)arg;
  arpr__render *j = w->job;
  arpr_status st;
  float *acc = (float *)arpr__alloc(&j->d->scene->alloc, sizeof(float) * 3 * (size_t)j->tile_w * (size_t)j->tile_h);
  if (!acc || arpr_tracer_create(&w->tracer, &j->d->scene->alloc) != ARPR_OK) {
    arpr__free(&j->d->scene->alloc, acc);
    arpr__lock(j); j->status = ARPR_ERR_OUT_OF_MEMORY; arpr__unlock(j);
    return NULL;
  }
  for (;;) {
    int tile;
    arpr__lock(j);
    tile = j->status == ARPR_OK && j->next < j->tiles ? j->next++ : -1;
    arpr__unlock(j);
    if (tile < 0) break;
    st = arpr__render_tile(w, tile, acc);
    arpr__lock(j);
    if (st != ARPR_OK && j->status == ARPR_OK) j->status = st;
    j->done++;
    if (j->d->progress) j->d->progress(j->d->user, j->done, j->tiles);
    arpr__unlock(j);
  }
  arpr_tracer_destroy(w->tracer);
  arpr__free(&j->d->scene->alloc, acc);
  return NULL;
}

/* Every field, before anything runs: a bad one is a status and nothing is
   shaded. Images of more than 2^31-1 pixels are refused (ARPR_ERR_TOO_LARGE). */
static arpr_status arpr__check_render(const arpr_render_desc *d) {
  if (!d || !d->scene || !d->camera || !d->shade || !d->image) return ARPR_ERR_NULL;
  if (d->width < 1 || d->height < 1 || d->samples < 1 || d->threads < 0 || d->threads > 1024 ||
      d->tile_size < 0 || d->tile_size > 4096)
    return ARPR_ERR_BAD_OPTION;
  if ((double)d->width * (double)d->height > 2147483647.0) return ARPR_ERR_TOO_LARGE;
  if ((int)d->mode < 0 || (int)d->mode >= ARPR_MODE_COUNT) return ARPR_ERR_BAD_MODE;
  return arpr__check_trace_options(d->options);
}

/* Runs workers on threads-1 new threads and the calling thread. */
static void arpr__render_run(arpr__worker *w, int threads) {
  int t;
#if ARPR__THREADS
  pthread_t tid[64];
  int started = 0;
  if (threads > 65) threads = 65;
  for (t = 1; t < threads; t++, started++)
    if (pthread_create(&tid[t - 1], NULL, arpr__render_thread, &w[t]) != 0) break;
  arpr__render_thread(&w[0]);
  for (t = 0; t < started; t++) pthread_join(tid[t], NULL);
#else
  (void)threads;
  arpr__render_thread(&w[0]);
  t = 0;
  (void)t;
#endif
}

ARPR__DEF arpr_status arpr_render(const arpr_render_desc *d) {
  arpr__render job;
  arpr__worker *w;
  arpr_status status = arpr__check_render(d);
  int threads, t;
  if (status != ARPR_OK) return status;
  threads = d->threads < 1 ? 1 : (d->threads > 65 ? 65 : d->threads);
  memset(&job, 0, sizeof(job));
  job.d = d;
  job.tile = d->tile_size ? d->tile_size : ARPR_TILE_SIZE;
  job.tile_w = job.tile < d->width ? job.tile : d->width;
  job.tile_h = job.tile < d->height ? job.tile : d->height;
  job.tiles_x = (int)(((int64_t)d->width + job.tile - 1) / job.tile);
  job.tiles = (int)((int64_t)job.tiles_x * (((int64_t)d->height + job.tile - 1) / job.tile));
  job.status = ARPR_OK;
  w = (arpr__worker *)arpr__alloc(&d->scene->alloc, sizeof(arpr__worker) * (size_t)threads);
  if (!w) return ARPR_ERR_OUT_OF_MEMORY;
#if ARPR__THREADS
  if (pthread_mutex_init(&job.lock, NULL) != 0) { arpr__free(&d->scene->alloc, w); return ARPR_ERR_THREAD; }
#endif
  for (t = 0; t < threads; t++) {
    w[t].job = &job;
    w[t].thread = t;
    arpr_stats_reset(&w[t].stats);
  }
  arpr__render_run(w, threads);
  for (t = 0; t < threads; t++) arpr_stats_add(d->stats, &w[t].stats);
#if ARPR__THREADS
  pthread_mutex_destroy(&job.lock);
#endif
  arpr__free(&d->scene->alloc, w);
  return job.status;
}

#endif /* ARPR__IMPLEMENTED */
#endif /* ARPR_IMPLEMENTATION */

/*
   REVISION HISTORY
      0.3  (unreleased, issue 12) two-level scenes: arpr_scene_create_instances,
           arpr_scene_update_instances, arpr_instance_hit_origin; ray masks.
           Wide trees built with leaves priced per block of 4 triangles
           (fewer, fuller leaves: 118.4 -> 100.7 bytes per triangle on
           Conference). Scene option wide_only: no binary tree beside the
           wide one (80.8 bytes per triangle; 61.8 with shared positions and
           indices). SIMD groups on the wide tree keep no entry distances
           for occlusion rays (16 lanes: shadow rays +3-4%). arpr_tracer:
           packets traced with their working set in memory allocated once
           (5-10 KB of stack instead of 40-50 KB); the rendering driver and
           its shaders use one per thread. Fixes found from outside: a hit
           at t = -inf (tmin = -inf) is no hit; a direction component whose
           reciprocal overflows (|d| < 2^-128, not 0) no longer hides hits
           from the box tests (that axis bounds nothing); arpr_hit_origin
           returns ARPR_ERR_NONFINITE when the point overflows float.
      0.2  (2026-12-15) wide BVH (4/8 children, SoA child boxes, collapsed
           from the binary tree) with triangle leaf blocks for SINGLE and
           the new arpr_intersect1/arpr_occluded1; scene option branching.
      0.1  (2026-12-13) first release: binned SAH BVH, SINGLE, SIMD, PACKET,
           ADAPTIVE and EXACT traversal, rendering driver, counters.

   ------------------------------------------------------------------------------
   This software is available under 2 licenses -- choose whichever you prefer.
   ------------------------------------------------------------------------------
   ALTERNATIVE A - MIT License
   Copyright (c) 2026 the arpr authors
   Permission is hereby granted, free of charge, to any person obtaining a copy
   of this software and associated documentation files (the "Software"), to
   deal in the Software without restriction, including without limitation the
   rights to use, copy, modify, merge, publish, distribute, sublicense, and/or
   sell copies of the Software, and to permit persons to whom the Software is
   furnished to do so, subject to the following conditions:
   The above copyright notice and this permission notice shall be included in
   all copies or substantial portions of the Software.
   THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
   IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
   FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
   AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER
   LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING
   FROM, OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS
   IN THE SOFTWARE.
   ------------------------------------------------------------------------------
   ALTERNATIVE B - Public Domain (www.unlicense.org)
   This is free and unencumbered software released into the public domain.
   Anyone is free to copy, modify, publish, use, compile, sell, or distribute
   this software, either in source code form or as a compiled binary, for any
   purpose, commercial or non-commercial, and by any means.
   ------------------------------------------------------------------------------
*/
