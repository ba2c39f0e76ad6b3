/* tests/test_whitebox.c - white-box soundness tests of the box tests and of
   the interval tests, on a private copy of the implementation (ARPR_STATIC:
   every arpr_ and arpr__ function of this file is its own static copy, so
   it links beside tests/impl.c; only this copy's functions are used here).
   Zero tolerance throughout: a claim is checked against the exact ray (in
   double precision, and only where the double answer is decisive: a
   margin far above double rounding).
   - test_whitebox_box_pad: the robust box test grows every box by the pad
     (2^-18 of the largest coordinate magnitude, arpr.h section 7): a ray
     passing half a pad outside a face, edge or corner hits it in the scalar
     (SINGLE), register (SIMD) and packet-sweep box tests.
   - test_whitebox_box_grazing: with the pad at 0, the robust exit scale
     alone must keep rays that graze a box corner (the box's faces within an
     ulp of a point of the ray in every axis) hitting it (Ize 2013).
   - test_whitebox_interval_ulps: boxes whose faces sit within a few ulps
     of the packet's extreme rays: the all-miss test never claims a miss
     that a ray hits, the all-hit test never claims a hit that a ray misses,
     with loose and tight intervals, with the pad (robust) and without
     (plain box test).
   - test_whitebox_refit_maxabs: a refit's largest |coordinate| (taken in
     its pass over the triangles) equals a fresh build's, degenerate
     triangles ignored, on the binary and the wide layout.
   - test_whitebox_wide_fill: the wide tree of a scene with degenerate
     triangles is the same whatever fresh memory holds (allocators that
     fill it four ways).
   - test_whitebox_rays_load: a packet's working copy (W rays at a time
     where all W are valid) holds, record by record, the bits that
     arpr__ray1_init gives each valid ray, in packet order, and the
     packet-wide flags of those records (an infinite reciprocal, the
     largest pad). */
#define ARPR_STATIC
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "harness.h"
#include "util.h"
#include "obj.h"
#include <math.h>

static arpr_scene *wb_scene(float m, int plain) {
  float pos[9] = { -1, -1, 0, 1, -1, 0, 0, 1, 0 };
  uint32_t idx[3] = { 0, 1, 2 };
  arpr_scene_options o;
  arpr_scene *s = NULL;
  int k;
  for (k = 0; k < 9; k++) pos[k] *= m;
  memset(&o, 0, sizeof o);
  o.box_test = plain ? ARPR_BOX_PLAIN : ARPR_BOX_ROBUST;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, &o) == ARPR_OK);
  return s;
}

/* the scalar box test of record i (the one-ray state of that record) */
static int wb_box1(const arpr__node *n, const arpr__rays *r, int i, float *tn) {
  arpr__ray1 q;
  arpr__ray1_get(r, i, &q);
  return arpr__box1(n, &q, tn);
}

/* the three box tests of arpr.h on ray i of r (i < W: group 0) */
static void box3(const arpr__rays *r, int i, const arpr__node *n, int got[3]) {
  float tn;
  arpr__vray v;
  arpr__vbox vb;
  arpr__vf t;
  got[0] = wb_box1(n, r, i, &tn);
  arpr__vray_load(&v, r, 0);
  got[1] = (arpr__vbits(arpr__boxvr(n, &v, arpr__vld(r->tcull), &t)) >> i) & 1;
  arpr__vbox_load(&vb, n, r);
  got[2] = (arpr__vbits(arpr__boxg(&vb, r, 0, &t)) >> i) & 1;
}

static arpr__rays wb_rays; /* large: static */

void test_whitebox_box_pad(void) {
  rng rg = { 31 };
  int trial, miss[3] = { 0, 0, 0 }, tested = 0;
  const float M = 4;
  arpr_scene *s = wb_scene(M, 0);
  arpr_packet *p = pk_new();
  if (!s) { free(p); return; }
  for (trial = 0; trial < 4000; trial++) {
    arpr__node n;
    float q[3], d[3], o[3], t0 = rng_range(&rg, 0.5f, 2), pad;
    int k, axes = 0, got[3], which;
    memset(&n, 0, sizeof n);
    for (k = 0; k < 3; k++) {
      float a = rng_range(&rg, -1, 1), b = rng_range(&rg, -1, 1);
      n.lo[k] = a < b ? a : b; n.hi[k] = a < b ? b : a;
      if (n.hi[k] - n.lo[k] < 0.01f) n.hi[k] = n.lo[k] + 0.01f;
      rng_dir(&rg, d);
    }
    rng_dir(&rg, d);
    for (k = 0; k < 3; k++) if (rng_int(&rg, 6) == 0) d[k] = 0; /* parallel to a slab */
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[2] = 1;
    /* pad of the ray: the scene's magnitude M (origins stay within it) */
    pad = M * 3.814697265625e-06f;
    /* q: half a pad outside the box in 1..3 axes (a face, edge or corner),
       inside it in the others */
    which = 1 + rng_int(&rg, 7);
    for (k = 0; k < 3; k++) {
      if (which >> k & 1) { q[k] = rng_int(&rg, 2) ? n.hi[k] + 0.5f * pad : n.lo[k] - 0.5f * pad; axes++; }
      else q[k] = rng_range(&rg, n.lo[k], n.hi[k]);
    }
    for (k = 0; k < 3; k++) o[k] = q[k] - t0 * d[k];
    /* the ray's own rounding of o + t0 d is ~2^-24 * 4, far below the pad
       margin 0.5 * 2^-18 * 4; it passes within the box grown by pad */
    p->count = 1;
    pk_ray(p, 0, o, d, 0, INFINITY);
    arpr__rays_load(&wb_rays, s, p, 0, NULL);
    if (wb_rays.n != 1 || wb_rays.pad[0] != pad) { CHECKF(0, "pad %g, expected %g", wb_rays.pad[0], pad); break; }
    box3(&wb_rays, 0, &n, got);
    tested++;
    for (k = 0; k < 3; k++) miss[k] += !got[k];
    (void)axes;
  }
  CHECKF(miss[0] == 0 && miss[1] == 0 && miss[2] == 0,
         "of %d rays half a pad outside a box, missed: box1 %d, boxvr %d, boxg %d", tested, miss[0], miss[1], miss[2]);
  arpr_scene_destroy(s);
  free(p);
}

/* largest float <= x, smallest float >= x */
static float fdown(double x) { float f = (float)x; while ((double)f > x) f = nextafterf(f, -INFINITY); return f; }
static float fup(double x) { float f = (float)x; while ((double)f < x) f = nextafterf(f, INFINITY); return f; }

void test_whitebox_box_grazing(void) {
  rng rg = { 77 };
  int trial, miss[3] = { 0, 0, 0 }, tested = 0;
  arpr_scene *s = wb_scene(1000, 0);
  arpr_packet *p = pk_new();
  if (!s) { free(p); return; }
  for (trial = 0; trial < 20000; trial++) {
    arpr__node n;
    float o[3], d[3], t1 = rng_range(&rg, 0.1f, 100);
    double q[3];
    int k, got[3], ok = 1;
    memset(&n, 0, sizeof n);
    rng_dir(&rg, d);
    for (k = 0; k < 3; k++) { o[k] = rng_range(&rg, -100, 100); if (d[k] == 0) d[k] = 0.5f; }
    /* q = o + t1 d exactly (in double, products of floats are exact to
       2^-48): the box has q on a corner: each face within an ulp of q */
    for (k = 0; k < 3; k++) {
      float ext = rng_range(&rg, 0.001f, 10);
      q[k] = (double)o[k] + (double)t1 * (double)d[k];
      if (rng_int(&rg, 2)) { n.lo[k] = fdown(q[k]); n.hi[k] = n.lo[k] + ext; }
      else { n.hi[k] = fup(q[k]); n.lo[k] = n.hi[k] - ext; }
      /* decisive: q inside the closed box by more than double rounding */
      if (!(q[k] - n.lo[k] >= 1e-12 * fabs(q[k]) || n.lo[k] == q[k]) ||
          !(n.hi[k] - q[k] >= 1e-12 * fabs(q[k]) || n.hi[k] == q[k]))
        ok = 0;
    }
    if (!ok) continue;
    p->count = 1;
    pk_ray(p, 0, o, d, 0, INFINITY);
    arpr__rays_load(&wb_rays, s, p, 0, NULL);
    /* white box: the pad at 0, leaving the robust exit scale alone */
    wb_rays.pad[0] = 0;
    wb_rays.pad_max = 0;
    box3(&wb_rays, 0, &n, got);
    tested++;
    for (k = 0; k < 3; k++) miss[k] += !got[k];
  }
  CHECKF(tested > 10000, "only %d decisive cases", tested);
  CHECKF(miss[0] == 0 && miss[1] == 0 && miss[2] == 0,
         "of %d rays through a box corner (pad 0), missed: box1 %d, boxvr %d, boxg %d", tested, miss[0], miss[1],
         miss[2]);
  arpr_scene_destroy(s);
  free(p);
}

/* exact (double) ray-box overlap within [t0, t1]: 1 hit, 0 miss, -1 too
   close to call */
static int exact_hit(const arpr__node *n, const arpr__rays *r, int i, double t0, double t1) {
  double o[3], d[3], eps = 1e-9;
  int k;
  o[0] = r->ox[i]; o[1] = r->oy[i]; o[2] = r->oz[i];
  d[0] = r->dx[i]; d[1] = r->dy[i]; d[2] = r->dz[i];
  for (k = 0; k < 3; k++) {
    double a, b, w = fabs(n->lo[k]) + fabs(n->hi[k]) + fabs(o[k]) + 1e-30;
    if (d[k] == 0) {
      if (o[k] < n->lo[k] - eps * w || o[k] > n->hi[k] + eps * w) return 0;
      if (o[k] < n->lo[k] + eps * w || o[k] > n->hi[k] - eps * w) return -1;
      continue;
    }
    a = ((double)n->lo[k] - o[k]) / d[k];
    b = ((double)n->hi[k] - o[k]) / d[k];
    if (a > b) { double t = a; a = b; b = t; }
    if (a > t0) t0 = a;
    if (b < t1) t1 = b;
  }
  if (t0 > t1 + eps * (fabs(t0) + fabs(t1))) return 0;
  if (t0 < t1 - eps * (fabs(t0) + fabs(t1))) return 1;
  return -1;
}

void test_whitebox_interval_ulps(void) {
  rng rg = { 5 };
  int trial, tested = 0, claims_miss = 0, claims_hit = 0, bad_miss = 0, bad_hit = 0;
  arpr_packet *p = pk_new();
  arpr_scene *sc[2];
  float *tn = (float *)calloc(ARPR__N, sizeof(float));
  sc[0] = wb_scene(10, 0);
  sc[1] = wb_scene(10, 1);
  for (trial = 0; trial < 6000 && sc[0] && sc[1]; trial++) {
    int plain = trial & 1, tight = (trial >> 1) & 1, n = 8 + rng_int(&rg, 56), i, k, a;
    float base[3], c[3], spread = (float)pow(10.0, rng_range(&rg, -4, 0)), ts = rng_range(&rg, 0.2f, 8);
    int end_at_ts = rng_int(&rg, 2);
    arpr__ia I;
    arpr__node box, parent;
    double ext_lo[3], ext_hi[3];
    rng_dir(&rg, base);
    for (k = 0; k < 3; k++) c[k] = rng_range(&rg, -3, 3) * (rng_int(&rg, 4) ? 1.0f : 1e-3f);
    p->count = n;
    for (i = 0; i < n; i++) {
      float o[3], d[3];
      for (k = 0; k < 3; k++) {
        o[k] = c[k] + spread * rng_range(&rg, -1, 1);
        d[k] = base[k] + spread * rng_range(&rg, -1, 1);
        if (rng_int(&rg, 8) == 0) d[k] = base[k];
      }
      /* half the packets end at ts: a face a few ulps past the extreme
         point at ts is then just out of reach (all-miss near its edge) */
      pk_ray(p, i, o, d, 0, end_at_ts ? ts : INFINITY);
    }
    arpr__rays_load(&wb_rays, sc[plain], p, 0, NULL);
    if (wb_rays.n != n) continue;
    /* the extreme points of the rays at a parameter ts: faces go there */
    for (k = 0; k < 3; k++) { ext_lo[k] = INFINITY; ext_hi[k] = -INFINITY; }
    for (i = 0; i < n; i++) {
      /* a ray that ends at ts reaches up to tcull (ts plus the culling
         slack): its extreme point is there */
      double q[3], tt = end_at_ts ? (double)wb_rays.tcull[i] : (double)ts;
      q[0] = (double)wb_rays.ox[i] + tt * (double)wb_rays.dx[i];
      q[1] = (double)wb_rays.oy[i] + tt * (double)wb_rays.dy[i];
      q[2] = (double)wb_rays.oz[i] + tt * (double)wb_rays.dz[i];
      for (k = 0; k < 3; k++) { if (q[k] < ext_lo[k]) ext_lo[k] = q[k]; if (q[k] > ext_hi[k]) ext_hi[k] = q[k]; }
    }
    memset(&box, 0, sizeof box);
    for (a = 0; a < 3; a++) {
      /* each face: a few ulps inside or outside the extreme ray, or far */
      int ulps_lo = rng_int(&rg, 9) - 4, ulps_hi = rng_int(&rg, 9) - 4, u;
      float lo = fdown(ext_lo[a]), hi = fup(ext_hi[a]);
      int mode = rng_int(&rg, 4);
      if (mode == 0) { lo = fup(ext_hi[a]); hi = lo + spread; }        /* beyond the max: all-miss side */
      else if (mode == 1) { hi = fdown(ext_lo[a]); lo = hi - spread; } /* below the min */
      else if (mode == 2) { lo -= spread; hi += spread; }              /* around every ray */
      for (u = 0; u < (ulps_lo < 0 ? -ulps_lo : ulps_lo); u++) lo = nextafterf(lo, ulps_lo < 0 ? -INFINITY : INFINITY);
      for (u = 0; u < (ulps_hi < 0 ? -ulps_hi : ulps_hi); u++) hi = nextafterf(hi, ulps_hi < 0 ? -INFINITY : INFINITY);
      if (hi < lo) { float t = lo; lo = hi; hi = t; }
      box.lo[a] = lo; box.hi[a] = hi;
    }
    if (tight) {
      /* the parent: a box around every ray's path from 0 to 2 ts; tn from
         the scalar box test, as the packet modes take it from their sweep */
      memset(&parent, 0, sizeof parent);
      for (k = 0; k < 3; k++) { parent.lo[k] = box.lo[k] - 100; parent.hi[k] = box.hi[k] + 100; }
      for (i = 0; i < n; i++) {
        float t;
        if (!wb_box1(&parent, &wb_rays, i, &t)) t = 0;
        tn[i] = t;
      }
      arpr__ia_compute(&I, &wb_rays, tn, 0, n);
    } else {
      arpr__ia_compute(&I, &wb_rays, NULL, 0, n);
    }
    {
      int miss = arpr__ia_all_miss(&I, &box), hit = arpr__ia_all_hit(&I, &box), any = 0, all = 1, unsure = 0;
      for (i = 0; i < n; i++) {
        int e = exact_hit(&box, &wb_rays, i, wb_rays.tlo[i], wb_rays.tcull[i]);
        if (e < 0) unsure = 1;
        if (e == 1) any = 1;
        if (e == 0) all = 0;
      }
      tested++;
      claims_miss += miss;
      claims_hit += hit;
      if (miss && any) {
        bad_miss++;
        if (bad_miss <= 3) printf("  all-miss claimed, a ray hits (trial %d, %s, %s)\n", trial, plain ? "plain" : "robust",
                                  tight ? "tight" : "loose");
      }
      if (hit && !all) {
        bad_hit++;
        if (bad_hit <= 3) printf("  all-hit claimed, a ray misses (trial %d, %s, %s)\n", trial, plain ? "plain" : "robust",
                                 tight ? "tight" : "loose");
      }
      (void)unsure;
    }
  }
  printf("  %d packets: %d all-miss and %d all-hit claims\n", tested, claims_miss, claims_hit);
  CHECKF(bad_miss == 0, "%d wrong all-miss claims", bad_miss);
  CHECKF(bad_hit == 0, "%d wrong all-hit claims", bad_hit);
  /* the test must exercise the all-hit claim near the boundary (all-miss
     claims are rare on these boxes: the interval ray is the hull of the
     packet; test_interval_conservative covers all-miss on random boxes) */
  CHECKF(claims_hit > 50, "too few all-hit claims: %d", claims_hit);
  arpr_scene_destroy(sc[0]);
  arpr_scene_destroy(sc[1]);
  free(tn);
  free(p);
}

/* For the cross-configuration digest (tests/test_digest.c): a hash of the
   object-space rays arpr__inst_xform makes for 200000 world rays near a
   rotated instance 3e6 from the origin (integer origins and directions, so
   the inputs are the same bits in every configuration). Its double
   products go through arpr__muld: -ffp-contract/-mfma must not change a
   bit of them (the cancellation against the translation makes a fused
   multiply-add visible in the float result). */
uint64_t whitebox_xform_digest(void) {
  static const float M[12] = { 0.8253356f, 0, 0.5646425f, 3.0e6f, 0, 1, 0, -2.0e6f, -0.5646425f, 0, 0.8253356f, 1.0e6f };
  float pos[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  uint32_t idx[3] = { 0, 1, 2 };
  uint64_t h = 1469598103934665603ull;
  arpr_scene *s = NULL;
  arpr_instance in;
  arpr__inst I;
  rng r = { 4242 };
  int i, k;
  if (arpr_scene_create(&s, pos, 3, idx, 1, NULL) != ARPR_OK) return 0;
  in.scene = s;
  memcpy(in.transform, M, sizeof M);
  in.mask = 1; in.id = 0;
  if (arpr__inst_prepare(&in, &I) != ARPR_OK) { arpr_scene_destroy(s); return 1; }
  for (i = 0; i < 200000; i++) {
    float o[3], d[3], oo[3], dd[3];
    const unsigned char *b = (const unsigned char *)oo;
    for (k = 0; k < 3; k++) {
      o[k] = M[4 * k + 3] + (float)(rng_int(&r, 2001) - 1000) * 0.125f;
      d[k] = (float)(rng_int(&r, 65) - 32);
    }
    if (!arpr__inst_xform(&I, o, d, oo, dd)) continue;
    for (k = 0; k < 12; k++) { h ^= b[k]; h *= 1099511628211ull; }
    b = (const unsigned char *)dd;
    for (k = 0; k < 12; k++) { h ^= b[k]; h *= 1099511628211ull; }
  }
  arpr_scene_destroy(s);
  return h;
}

/* The default allocator (arpr__sys_alloc): blocks of every size are usable
   to their last byte and at least 16-byte aligned; on Linux (x86, arm64, no
   AddressSanitizer, ARPR__HUGEPAGES) the blocks of 4 MB and more are mapped
   2 MB aligned, so that they can sit on huge pages, and the smaller ones
   come from malloc. */
void test_whitebox_sys_alloc(void) {
#ifdef ARPR__SYS_ALLOC
  static const size_t sizes[] = { 1, 100, 4096, 2 * ARPR__HUGE - 1, 2 * ARPR__HUGE, 9 * ARPR__HUGE + 3 };
  int i, mapped = 0;
  for (i = 0; i < (int)(sizeof sizes / sizeof sizes[0]); i++) {
    size_t n = sizes[i];
    unsigned char *p = (unsigned char *)arpr__sys_alloc(n);
    size_t len;
    CHECKF(p != NULL, "size %zu", n);
    if (!p) continue;
    CHECKF((uintptr_t)p % 16 == 0, "size %zu at %p", n, (void *)p);
    memset(p, 7, n); /* every byte */
    p[0] = 1; p[n - 1] = 3;
    CHECK(p[n - 1] == 3 && (n == 1 || (p[0] == 1 && p[n / 2] == 7)));
    len = *(size_t *)(void *)(p - ARPR__HEAD);
#ifdef ARPR__HUGEPAGES
    if (n >= 2 * ARPR__HUGE) {
      CHECKF(len >= n + ARPR__HEAD && len % ARPR__HUGE == 0, "size %zu: mapping of %zu bytes", n, len);
      CHECKF((uintptr_t)(p - ARPR__HEAD) % ARPR__HUGE == 0, "size %zu: mapping at %p", n, (void *)(p - ARPR__HEAD));
      mapped++;
    } else {
      CHECKF(len == 0, "size %zu: small block marked mapped (%zu)", n, len);
    }
#else
    CHECKF(len == 0, "size %zu: mapped without ARPR__HUGEPAGES (%zu)", n, len);
#endif
    arpr__sys_free(p);
  }
#ifdef ARPR__HUGEPAGES
  CHECK(mapped == 2);
#elif defined(__linux__) && defined(__x86_64__) && !defined(ARPR__NO_HUGE) && !defined(ARPR_NO_HUGEPAGES)
  CHECKF(0, "%s", "Linux x86-64 without AddressSanitizer: large blocks should be mapped (no ARPR__HUGEPAGES)");
#endif
  (void)mapped;
  CHECK(arpr__sys_alloc((size_t)-1) == NULL); /* no overflow of the size */
  { /* a build's temporaries: huge pages from 1 MB on (default allocator only) */
    static const size_t tsizes[] = { ARPR__HUGE / 2 - 1, ARPR__HUGE / 2, 3 * ARPR__HUGE };
    arpr_allocator none;
    memset(&none, 0, sizeof none);
    for (i = 0; i < 3; i++) {
      size_t n = tsizes[i], len;
      unsigned char *p = (unsigned char *)arpr__alloc_temp(&none, n);
      CHECKF(p != NULL, "temporary of %zu bytes", n);
      if (!p) continue;
      memset(p, 5, n);
      CHECK(p[0] == 5 && p[n - 1] == 5);
      len = *(size_t *)(void *)(p - ARPR__HEAD);
#ifdef ARPR__HUGEPAGES
      CHECKF(i == 0 ? len == 0 : (len >= n + ARPR__HEAD && len % ARPR__HUGE == 0 &&
                                  (uintptr_t)(p - ARPR__HEAD) % ARPR__HUGE == 0),
             "temporary of %zu bytes: mapping of %zu", n, len);
#else
      CHECKF(len == 0, "temporary of %zu bytes mapped without ARPR__HUGEPAGES (%zu)", n, len);
#endif
      arpr__free(&none, p);
    }
  }
#endif
}

/* The wide trees' quality and slot order (>>bvh_wide), on this copy's
   internals: per scene and branching, the wide node count and the
   expected inner nodes a ray visits (1 + the areas of the inner slots over
   the root's: the wide tree's share of the SAH cost) must stay within
   0.5% of the values the collapse reached when the table was set (a
   change either way fails, as in test_quality_sah: move the table on
   purpose, with the reason). Every node must hold its inner slots before
   its leaves, the inner ones by area, the largest first (an occlusion
   ray visits the slots backwards), and no used slot after an empty one.
   The deep scene (binary height at the stack bound's reach) is the one
   where the collapse's stack reserve decides the fill. */
typedef struct wb_wide_row {
  const char *name;
  int branching;
  unsigned nodes;
  double inner;
} wb_wide_row;

static double wb_slot_area(const float *nd, int j, int S) {
  double d[3];
  int k;
  for (k = 0; k < 3; k++) {
    d[k] = (double)nd[(2 * k + 1) * S + j] - (double)nd[2 * k * S + j];
    if (!(d[k] >= 0)) return 0; /* empty box */
  }
  return 2 * (d[0] * d[1] + d[1] * d[2] + d[0] * d[2]);
}

/* A binary node of the scene as the test sees it: the triangles' twice
   area in its subtree, the subtree's SAH cost (half areas summed), the
   occlusion score (arpr.h >>occlusion_order, computed here in double from
   the scene's positions), and the subtree's leaves (block units min, max,
   count), which name it among the wide slots. */
typedef struct wb_bnode { double sum, sah, score; uint32_t umin, umax, leaves, next; } wb_bnode;

static double wb_half(const float *lo, const float *hi) {
  double x = (double)hi[0] - lo[0], y = (double)hi[1] - lo[1], z = (double)hi[2] - lo[2];
  return x < 0 || y < 0 || z < 0 ? 0 : x * y + y * z + z * x;
}

static double wb_twice_area(const arpr_scene *s, uint32_t id) {
  const float *a = s->positions + 3 * (size_t)s->indices[3 * (size_t)id];
  const float *b = s->positions + 3 * (size_t)s->indices[3 * (size_t)id + 1];
  const float *c = s->positions + 3 * (size_t)s->indices[3 * (size_t)id + 2];
  double e[3], f[3], x, y, z;
  int k;
  for (k = 0; k < 3; k++) { e[k] = (double)b[k] - a[k]; f[k] = (double)c[k] - a[k]; }
  x = e[1] * f[2] - e[2] * f[1]; y = e[2] * f[0] - e[0] * f[2]; z = e[0] * f[1] - e[1] * f[0];
  return sqrt(x * x + y * y + z * z);
}

static wb_bnode *wb_binary(const arpr_scene *s, uint32_t count) {
  wb_bnode *bn = (wb_bnode *)calloc(count, sizeof(wb_bnode));
  uint32_t i = count, q;
  while (i-- > 0) {
    const arpr__node *n = &s->nodes[i];
    double half = wb_half(n->lo, n->hi), p;
    if (i == 1) continue;
    if (arpr__node_count(n)) {
      const float *blk = arpr__block(s, n->first);
      for (q = 0; q < arpr__node_count(n); q++) bn[i].sum += wb_twice_area(s, arpr__block_id(blk, arpr__node_count(n), q));
      bn[i].sah = half;
      bn[i].umin = bn[i].umax = n->first;
      bn[i].leaves = 1;
    } else {
      const wb_bnode *a = &bn[n->first], *b = &bn[n->first + 1];
      bn[i].sum = a->sum + b->sum;
      bn[i].sah = half + a->sah + b->sah;
      bn[i].umin = a->umin < b->umin ? a->umin : b->umin;
      bn[i].umax = a->umax > b->umax ? a->umax : b->umax;
      bn[i].leaves = a->leaves + b->leaves;
    }
    p = half > 0 ? bn[i].sum / half : 2;
    p = p < 2 ? p : 2;
    bn[i].score = p * p / (bn[i].sah > 1e-30 ? bn[i].sah : 1e-30);
  }
  return bn;
}

/* The leaves (unit min, max, count) under wide node w, into wl[]. */
static void wb_wide_leaves(const arpr_scene *s, uint32_t w, uint32_t (*wl)[3]) {
  const int S = (int)s->wide_slots;
  const float *nd = arpr__wnode(s, w);
  int j;
  wl[w][0] = 0xFFFFFFFFu; wl[w][1] = 0; wl[w][2] = 0;
  for (j = 0; j < S; j++) {
    uint32_t ref = arpr__wchild(nd, j, S), lo = ref, hi = ref, n = 1;
    if (ref == ARPR__EMPTY) continue;
    if (!arpr__wcount(nd, j, S)) { wb_wide_leaves(s, ref, wl); lo = wl[ref][0]; hi = wl[ref][1]; n = wl[ref][2]; }
    if (lo < wl[w][0]) wl[w][0] = lo;
    if (hi > wl[w][1]) wl[w][1] = hi;
    wl[w][2] += n;
  }
}

/* The binary node of slot j of wide node nd: a leaf by its unit, an inner
   node by its subtree's leaves; -1 when none is found. */
static long wb_slot_node(const arpr_scene *s, const float *nd, int j, const wb_bnode *bn, const uint32_t *by_umin,
                         uint32_t (*wl)[3]) {
  const int S = (int)s->wide_slots;
  uint32_t ref = arpr__wchild(nd, j, S), key = ref, leaves = 1, umax = ref, i;
  if (!arpr__wcount(nd, j, S)) { key = wl[ref][0]; umax = wl[ref][1]; leaves = wl[ref][2]; }
  for (i = by_umin[key]; i != 0xFFFFFFFFu; i = bn[i].next)
    if (bn[i].leaves == leaves && bn[i].umax == umax && (leaves > 1) == !arpr__wcount(nd, j, S)) return (long)i;
  return -1;
}

/* 1 + sum of the inner slots' areas over the root's. Order faults into
   *bad: a used slot after an empty one, a slot whose binary node is not
   found, or slots out of the occlusion order (rising scores, computed here
   independently of the build; ties within 1e-5 relative are either way). */
static double wb_wide_inner(const arpr_scene *s, int *bad) {
  const int S = (int)s->wide_slots;
  uint32_t count = s->info.node_count + 1, i, units = 0, (*wl)[3];
  wb_bnode *bn = wb_binary(s, count);
  uint32_t *by_umin;
  double root, sum = 0;
  arpr__box rb;
  int k;
  for (i = 0; i < count; i++)
    if (i != 1 && arpr__node_count(&s->nodes[i]) && s->nodes[i].first + 1 > units) units = s->nodes[i].first + 1;
  by_umin = (uint32_t *)malloc(sizeof(uint32_t) * (units + 1));
  for (i = 0; i <= units; i++) by_umin[i] = 0xFFFFFFFFu;
  for (i = count; i-- > 0;)
    if (i != 1) { bn[i].next = by_umin[bn[i].umin]; by_umin[bn[i].umin] = i; }
  wl = (uint32_t(*)[3])calloc(s->wide_count, sizeof *wl);
  wb_wide_leaves(s, 0, wl);
  for (k = 0; k < 3; k++) { rb.lo[k] = s->nodes[0].lo[k]; rb.hi[k] = s->nodes[0].hi[k]; }
  root = arpr__box_area(&rb);
  for (i = 0; i < s->wide_count; i++) {
    const float *nd = arpr__wnode(s, i);
    double last = -1;
    int j, empty_seen = 0;
    for (j = 0; j < S; j++) {
      uint32_t ref = arpr__wchild(nd, j, S);
      long b;
      if (ref == ARPR__EMPTY) { empty_seen = 1; continue; }
      if (empty_seen) (*bad)++;
      b = wb_slot_node(s, nd, j, bn, by_umin, wl);
      if (b < 0) { (*bad)++; continue; }
      if (bn[b].score < last * (1 - 1e-5)) (*bad)++;
      last = bn[b].score;
      if (!arpr__wcount(nd, j, S)) sum += wb_slot_area(nd, j, S);
    }
  }
  free(bn); free(by_umin); free(wl);
  return 1 + sum / root;
}

void test_whitebox_wide_quality(void) {
  /* Set with the collapse of the gain order and the 8-level stack reserve
     (2026-12-20). The largest-area collapse before it gave: atrium 6690
     nodes 17.8307 (8 slots), 10679 29.4402 (4); soup 760 55.9854, 1228
     88.4841; deep 190 1.4553, 293 2.1002. */
  static const wb_wide_row table[] = {
#if ARPR__QL == 4
    /* The builder's leaf cost in blocks of 4 triangles for wide trees
       (ARPR__WIDE_CTRAV, 2026-12-21): larger leaves, fewer wide nodes and
       fewer expected inner nodes per ray (was 5706 17.1475, 10694
       29.3583; 723 51.4413, 1224 88.1154; 135 1.4544, 287 2.0852, the
       scalar back end's rows below, which tests a triangle at a time). */
    { "atrium", 8, 3276, 16.6117 }, { "atrium", 4, 5828, 28.1458 },
    { "soup", 8, 436, 44.1286 },    { "soup", 4, 728, 76.4272 },
    { "deep", 8, 119, 1.3420 },     { "deep", 4, 234, 2.0483 },
#else
    { "atrium", 8, 5706, 17.1475 }, { "atrium", 4, 10694, 29.3583 },
    { "soup", 8, 723, 51.4413 },    { "soup", 4, 1224, 88.1154 },
    { "deep", 8, 135, 1.4544 },     { "deep", 4, 287, 2.0852 },
#endif
  };
  int t, checked = 0;
  for (t = 0; t < (int)(sizeof table / sizeof table[0]); t++) {
    tmesh m;
    obj_mesh om;
    arpr_scene_options o;
    arpr_scene *s = NULL;
    int bad = 0;
    double inner;
    char err[256];
    memset(&m, 0, sizeof m);
    memset(&om, 0, sizeof om);
    if (!strcmp(table[t].name, "atrium")) {
      if (obj_load("scenes/atrium.obj", &om, err, sizeof err) != 0) { CHECKF(0, "%s", err); continue; }
      m.p = om.positions; m.nv = om.vertex_count; m.ix = om.indices; m.nt = om.triangle_count;
    } else if (!strcmp(table[t].name, "soup")) {
      rng r = { 99 };
      gen_soup(&m, &r, 3000, -10, 10, 1.5f);
    } else {
      rng r = { 1003 };
      gen_deep(&m, &r);
    }
    memset(&o, 0, sizeof o);
    o.branching = table[t].branching;
    CHECK(arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o) == ARPR_OK);
    if (s) {
      inner = wb_wide_inner(s, &bad);
      printf("  %s, %d slots: %u wide nodes (binary height %u), expected inner nodes %.4f\n", table[t].name,
             table[t].branching, s->wide_count, s->info.max_depth, inner);
      CHECKF(bad == 0, "%s, %d slots: %d slots out of order", table[t].name, table[t].branching, bad);
      CHECKF(fabs((double)s->wide_count - table[t].nodes) <= 0.005 * table[t].nodes,
             "%s, %d slots: %u wide nodes, table %u", table[t].name, table[t].branching, s->wide_count,
             table[t].nodes);
      CHECKF(fabs(inner - table[t].inner) <= 0.005 * table[t].inner, "%s, %d slots: expected inner nodes %.4f, table %.4f",
             table[t].name, table[t].branching, inner, table[t].inner);
      checked++;
    }
    arpr_scene_destroy(s);
    if (om.positions) obj_free(&om);
    else tm_free(&m);
  }
  CHECK(checked == 6);
}

/* test_whitebox_split_pair: the builder's shortcut for a node of two
   triangles (arpr__split_pair) against the binned path it replaces
   (arpr__bin_all, arpr__split_axis on each axis, arpr__bins_box): the
   same axis, bin and cost, and the same bits in the two sides' boxes,
   signed zeros included, with float and with double areas, for pairs
   drawn from a small set of coordinates (zeros of both signs, equal
   centroids on some or all axes, ties between axes) and at 2^-60 and
   2^30 scales. */
static float wb_pair_coord(rng *g, float scale) {
  static const float set[8] = { 0.0f, -0.0f, 1.0f, -1.0f, 0.5f, 2.0f, -3.0f, 0.25f };
  float x = set[rng_int(g, 8)];
  if (rng_int(g, 4) == 0) x = rng_range(g, -4, 4);
  return x * scale;
}

static int wb_box_same(const arpr__box *a, const arpr__box *b) {
  return memcmp(a->lo, b->lo, 3 * sizeof(float)) == 0 && memcmp(a->hi, b->hi, 3 * sizeof(float)) == 0;
}

void test_whitebox_split_pair(void) {
  static arpr__bins bins; /* 20 KB: static */
  static const float scales[3] = { 1.0f, 8.673617379884035e-19f, 1073741824.0f }; /* 1, 2^-60, 2^30 */
  rng g = { 77 };
  int trial, splits = 0, ties = 0, zeros = 0, none = 0, in_float, sc;
  for (in_float = 0; in_float < 2; in_float++)
    for (sc = 0; sc < 3; sc++)
      for (trial = 0; trial < 4000; trial++) {
        arpr__box refs[2], copy[2], cb, box, fast[2], slow[2];
        arpr__builder b;
        arpr__split f, s;
        int k, j, nb = 4 + 2 * rng_int(&g, 2), axes = 0; /* 4 or 6 bins (bins option 4..64: 2 * count or fewer) */
        for (j = 0; j < 2; j++) {
          float lo[3], hi[3];
          for (k = 0; k < 3; k++) {
            float x = wb_pair_coord(&g, scales[sc]), y = rng_int(&g, 3) ? wb_pair_coord(&g, scales[sc]) : x;
            lo[k] = x < y ? x : y;
            hi[k] = x < y ? y : x;
            zeros += (lo[k] == 0 || hi[k] == 0);
          }
          if (j == 1 && trial % 6 == 0) /* the same centroid: no split */
            for (k = 0; k < 3; k++) {
              float c = refs[0].lo[k] * 0.5f + refs[0].hi[k] * 0.5f, w = (float)(1 + trial % 3) * scales[sc];
              lo[k] = c - w;
              hi[k] = c + w;
            }
          arpr__ref_set(&refs[j], lo, hi, (uint32_t)j);
        }
        memcpy(copy, refs, sizeof refs);
        memset(&b, 0, sizeof b);
        b.refs = refs; b.bs = &bins; b.bins = nb; b.in_float = in_float;
        arpr__range_bounds(&b, 0, 2, &box, &cb);
        f.axis = s.axis = -1; f.bin = s.bin = 0; f.cost = s.cost = DBL_MAX;
        arpr__split_pair(&b, 0, &cb, nb, &bins, &f, fast);
        CHECK(memcmp(copy, refs, sizeof refs) == 0); /* reads only */
        arpr__bin_all(&b, 0, 2, &cb, nb, &bins);
        for (k = 0; k < 3; k++)
          if (bins.scale[k] > 0) {
            arpr__split s1;
            s1.axis = -1; s1.bin = 0; s1.cost = DBL_MAX;
            arpr__split_axis(&bins, k, nb, in_float, 0, &s1);
            axes += s1.axis >= 0;
            arpr__split_axis(&bins, k, nb, in_float, 0, &s);
          }
        CHECKF(f.axis == s.axis && f.bin == s.bin && memcmp(&f.cost, &s.cost, sizeof f.cost) == 0,
               "trial %d: pair axis %d bin %d cost %.17g, bins axis %d bin %d cost %.17g\n", trial, f.axis, f.bin,
               f.cost, s.axis, s.bin, s.cost);
        if (s.axis < 0) { none++; continue; }
        splits++;
        ties += axes > 1;
        arpr__bins_box(&bins, s.axis, 0, s.bin + 1, &slow[0]);
        arpr__bins_box(&bins, s.axis, s.bin + 1, nb, &slow[1]);
        CHECKF(wb_box_same(&fast[0], &slow[0]) && wb_box_same(&fast[1], &slow[1]), "trial %d: side boxes differ\n",
               trial);
      }
  printf("  %d pairs split (%d with ties between axes), %d not, %d zero coordinates\n", splits, ties, none, zeros);
  CHECK(splits > 10000 && ties > 2000 && none > 500 && zeros > 10000); /* the cases happened */
}

/* test_whitebox_partition_small: the branch-free partition of small nodes
   (arpr__partition_small) against the two-sided one it stands in for
   (arpr__partition): the same split point and the same order of
   references, byte for byte, and the same centroid bounds (equal as
   floats: the order of their unions may give a zero either sign), on
   random nodes of 2..64 triangles with random split bins, both sides
   non-empty in most of them, one side only in a tenth. */
void test_whitebox_partition_small(void) {
  static arpr__box refs[64], copy[64];
  rng g = { 91 };
  int trial, k, mixed = 0, same_side = 0;
  for (trial = 0; trial < 20000; trial++) {
    arpr__builder b;
    arpr__split sp;
    arpr__box cb, box, l1, r1, l2, r2;
    uint32_t n = 2 + (uint32_t)rng_int(&g, 63), i, m1, m2;
    int nb = 4 + rng_int(&g, 13), ok;
    float cmin, scale;
    for (i = 0; i < n; i++) {
      float lo[3], hi[3];
      for (k = 0; k < 3; k++) {
        float x = rng_range(&g, -2, 2), w = rng_int(&g, 4) ? rng_range(&g, 0, 0.5f) : 0;
        lo[k] = x;
        hi[k] = x + w;
      }
      arpr__ref_set(&refs[i], lo, hi, i);
    }
    memset(&b, 0, sizeof b);
    b.refs = refs;
    arpr__range_bounds(&b, 0, n, &box, &cb);
    sp.axis = rng_int(&g, 3);
    sp.bin = rng_int(&g, nb - 1);
    sp.cost = 0;
    cmin = cb.lo[sp.axis];
    { double ext = (double)cb.hi[sp.axis] - cmin; scale = ext > 0 ? (float)(nb / ext) : 0; }
    if (trial % 10 == 0) scale = 0; /* one side only (an axis whose centroids are equal) */
    memcpy(copy, refs, sizeof(arpr__box) * n);
    m1 = arpr__partition(&b, 0, n, &sp, cmin, scale, &l1, &r1);
    b.refs = copy;
    m2 = arpr__partition_small(&b, 0, n, &sp, cmin, scale, &l2, &r2);
    ok = m1 == m2 && memcmp(refs, copy, sizeof(arpr__box) * n) == 0;
    for (k = 0; k < 3; k++)
      ok = ok && l1.lo[k] == l2.lo[k] && l1.hi[k] == l2.hi[k] && r1.lo[k] == r2.lo[k] && r1.hi[k] == r2.hi[k];
    CHECKF(ok, "trial %d: %u triangles, split after %u (two-sided) or %u (small)\n", trial, n, m1, m2);
    if (!ok) break;
    if (m1 > 0 && m1 < n) mixed++;
    else same_side++;
  }
  printf("  %d small partitions with both sides, %d with one\n", mixed, same_side);
  CHECK(mixed > 15000 && same_side > 100); /* the cases happened */
}

/* A refit takes the scene's largest |coordinate| (the robust pad and the
   culling slack follow it) in its pass over the triangles: it must equal
   a fresh build's of the moved positions, with degenerate triangles
   (which add nothing) among them, on the binary and the wide layout. */
void test_whitebox_refit_maxabs(void) {
  rng g = { 93 };
  int b, trial, seen = 0;
  for (trial = 0; trial < 6; trial++)
    for (b = 0; b < 2; b++) {
      tmesh m = { 0 };
      arpr_scene_options o;
      arpr_scene *s = NULL, *f = NULL;
      float *moved;
      uint32_t i, far;
      gen_soup(&m, &g, 50 + 300 * trial, -4, 4, 0.5f);
      far = tm_vert(&m, 3e4f, 0, 0); /* a degenerate triangle far out: never the largest */
      tm_tri(&m, far, far, far);
      memset(&o, 0, sizeof o);
      o.branching = b ? 0 : 2;
      CHECK(arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o) == ARPR_OK);
      moved = (float *)malloc(sizeof(float) * 3 * m.nv);
      for (i = 0; i < 3 * m.nv; i++) moved[i] = m.p[i] * (1.5f + (float)trial) - (float)(i % 3);
      moved[3 * far] = -6e4f;
      CHECK(arpr_scene_refit(s, moved) == ARPR_OK);
      CHECK(arpr_scene_create(&f, moved, m.nv, m.ix, m.nt, &o) == ARPR_OK);
      if (s && f) {
        CHECKF(s->maxabs == f->maxabs && s->maxabs > 4.0f && s->maxabs < 1e4f,
               "refit maxabs %a, fresh build %a (branching %d, trial %d)", s->maxabs, f->maxabs, o.branching, trial);
        seen++;
      }
      arpr_scene_destroy(s);
      arpr_scene_destroy(f);
      free(moved);
      tm_free(&m);
    }
  CHECK(seen == 12);
}

/* The allocator of test_whitebox_wide_fill: fresh memory filled with a
   pattern, so a build that reads what it never wrote shows it. */
static int s_fill_byte;
static void *wb_fill_alloc(size_t n, void *user) {
  void *p = malloc(n);
  (void)user;
  if (p) memset(p, s_fill_byte, n);
  return p;
}
static void wb_fill_free(void *p, void *user) {
  (void)user;
  free(p);
}

/* A wide tree does not depend on what fresh memory holds: scenes that mix
   degenerate triangles with real ones (the builder hangs the degenerate
   ones beside a real leaf, which it moves; its leaf area once stayed
   behind, and the slot order then read uninitialised memory), built with
   fresh memory filled four ways, give the same wide nodes and blocks, bit
   for bit. */
void test_whitebox_wide_fill(void) {
  static const int fills[4] = { 0x00, 0x7f, 0xff, 0xa5 };
  int sc, br, f, compared = 0;
  for (sc = 0; sc < 3; sc++)
    for (br = 4; br <= 8; br += 4) {
      tmesh m = { 0 };
      rng g = { 777u + (uint32_t)sc };
      float *wide0 = NULL, *blocks0 = NULL;
      size_t wbytes = 0, bbytes = 0;
      uint32_t k;
      gen_soup(&m, &g, sc == 0 ? 4 : 200 * sc, -5, 5, 0.8f);
      for (k = 0; k < (uint32_t)(1 + 3 * sc); k++) { /* degenerate ones: a repeated vertex */
        uint32_t v = tm_vert(&m, (float)k, 0.5f, 0.25f);
        tm_tri(&m, v, v, tm_vert(&m, (float)k + 1, 1, 1));
      }
      for (f = 0; f < 4; f++) {
        arpr_scene_options o;
        arpr_scene *s = NULL;
        memset(&o, 0, sizeof o);
        o.branching = br;
        o.leaf_max = sc == 0 ? 1 : 0;
        o.allocator.alloc = wb_fill_alloc;
        o.allocator.free = wb_fill_free;
        s_fill_byte = fills[f];
        CHECK(arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o) == ARPR_OK);
        if (!s) continue;
        CHECK(s->info.degenerate_count > 0 && s->info.degenerate_count < s->info.triangle_count);
        if (f == 0) {
          wbytes = sizeof(float) * 8 * s->wide_slots * s->wide_count;
          bbytes = sizeof(float) * ARPR__UNIT * s->block_units;
          wide0 = (float *)malloc(wbytes);
          blocks0 = (float *)malloc(bbytes);
          memcpy(wide0, s->wide, wbytes);
          memcpy(blocks0, s->blocks, bbytes);
        } else {
          CHECKF(sizeof(float) * 8 * s->wide_slots * s->wide_count == wbytes && !memcmp(wide0, s->wide, wbytes) &&
                     !memcmp(blocks0, s->blocks, bbytes),
                 "scene %d, branching %d: fill 0x%02x gives another wide tree than fill 0x00", sc, br, fills[f]);
          compared++;
        }
        arpr_scene_destroy(s);
      }
      free(wide0);
      free(blocks0);
      tm_free(&m);
    }
  printf("  %d wide trees compared across allocator fills\n", compared);
  CHECK(compared == 18);
}

/* One float of a record against the one-ray state's, bit for bit. */
static int wb_same(float a, float b) { return memcmp(&a, &b, sizeof a) == 0; }

/* A ray of test_whitebox_rays_load: directions with zero, tied, denormal
   and negative components (specials); origins inside and far outside the scene; 4 in
   90 invalid (NaN, infinite, zero direction, tmin > tmax). */
static void wb_load_ray(rng *g, arpr_packet *p, int i, int specials) {
  static const float comp[8] = { 0.0f, -0.0f, 1.0f, -1.0f, 1e-40f, -3e-39f, 0.5f, -2.0f };
  float o[3], d[3], scale = rng_int(g, 4) == 0 ? 1e6f : 3.0f;
  int k, kind = rng_int(g, 90);
  rng_dir(g, d);
  for (k = 0; k < 3; k++) {
    o[k] = rng_range(g, -scale, scale);
    if (specials && rng_int(g, 4) == 0) d[k] = comp[rng_int(g, 8)]; /* exact ties and zeros */
  }
  if (d[0] == 0 && d[1] == 0 && d[2] == 0 && kind != 1) d[2] = 1;
  p->ox[i] = o[0]; p->oy[i] = o[1]; p->oz[i] = o[2];
  p->dx[i] = d[0]; p->dy[i] = d[1]; p->dz[i] = d[2];
  p->tmin[i] = rng_int(g, 3) ? 0.0f : rng_range(g, -2, 1);
  p->tmax[i] = rng_int(g, 5) ? rng_range(g, 1, 100) : INFINITY;
  if (kind == 0) p->ox[i] = NAN;
  if (kind == 1) p->dx[i] = p->dy[i] = p->dz[i] = 0;
  if (kind == 2) p->tmin[i] = p->tmax[i] + 1;
  if (kind == 3) p->dz[i] = INFINITY;
}

/* arpr__rays_load (W rays at a time where all W are valid, else one by
   one): every record holds exactly what arpr__ray1_init computes for its
   ray (the one-ray paths' state: the same bits in every mode), the valid
   rays in packet order, the invalid ones left out. */
void test_whitebox_rays_load(void) {
  static arpr_packet p;
  rng g = { 4242 };
  arpr_scene *s[2];
  int trial, vector_groups = 0, mixed_groups = 0, checked = 0, carefuls = 0, padded = 0;
  s[0] = wb_scene(2.0f, 0);
  s[1] = wb_scene(50.0f, 1);
  if (!s[0] || !s[1]) { arpr_scene_destroy(s[0]); arpr_scene_destroy(s[1]); return; }
  for (trial = 0; trial < 40; trial++) {
    const arpr_scene *sc = s[trial & 1];
    int i, j = 0, n = trial % 5 == 4 ? 1 + rng_int(&g, ARPR_PACKET_MAX) : ARPR_PACKET_MAX, occ = (trial >> 1) & 1;
    memset(&p, 0, sizeof p);
    p.count = n;
    for (i = 0; i < n; i++) wb_load_ray(&g, &p, i, trial % 3 != 0);
    for (i = 0; i + ARPR__W <= n; i += ARPR__W) {
      int l, all = 1;
      for (l = 0; l < ARPR__W; l++) {
        float o[3] = { p.ox[i + l], p.oy[i + l], p.oz[i + l] }, d[3] = { p.dx[i + l], p.dy[i + l], p.dz[i + l] };
        all &= arpr__ray_valid(o, d, p.tmin[i + l], p.tmax[i + l]);
      }
      vector_groups += all;
      mixed_groups += !all;
    }
    arpr__rays_load(&wb_rays, sc, &p, occ, NULL);
    for (i = 0; i < n; i++) {
      float o[3] = { p.ox[i], p.oy[i], p.oz[i] }, d[3] = { p.dx[i], p.dy[i], p.dz[i] };
      arpr__ray1 q;
      int ok;
      if (!arpr__ray_valid(o, d, p.tmin[i], p.tmax[i])) continue;
      if (j >= wb_rays.n || wb_rays.idx[j] != i) { CHECKF(0, "trial %d: record %d is not ray %d", trial, j, i); break; }
      arpr__ray1_init(&q, sc, o, d, p.tmin[i], p.tmax[i], occ);
      ok = wb_same(wb_rays.ox[j], q.o[0]) && wb_same(wb_rays.oy[j], q.o[1]) && wb_same(wb_rays.oz[j], q.o[2]) &&
           wb_same(wb_rays.dx[j], q.d[0]) && wb_same(wb_rays.dy[j], q.d[1]) && wb_same(wb_rays.dz[j], q.d[2]) &&
           wb_same(wb_rays.rx[j], q.rcp[0]) && wb_same(wb_rays.ry[j], q.rcp[1]) && wb_same(wb_rays.rz[j], q.rcp[2]) &&
           wb_same(wb_rays.sx[j], q.sx) && wb_same(wb_rays.sy[j], q.sy) && wb_same(wb_rays.sz[j], q.sz) &&
           wb_rays.k[j] == (q.kx | q.ky << 2 | q.kz << 4) && wb_same(wb_rays.slack[j], q.slack) &&
           wb_same(wb_rays.pad[j], q.pad) && wb_same(wb_rays.tmin[j], q.tmin) && wb_same(wb_rays.tlo[j], q.tlo) &&
           wb_same(wb_rays.t[j], q.t) && wb_same(wb_rays.tcull[j], q.tcull);
      if (!ok) {
        CHECKF(0, "trial %d, ray %d (d %a %a %a): its record differs from arpr__ray1_init's (k %d against %d, sx %a/%a, "
               "slack %a/%a, tcull %a/%a)", trial, i, d[0], d[1], d[2], wb_rays.k[j], q.kx | q.ky << 2 | q.kz << 4,
               wb_rays.sx[j], q.sx, wb_rays.slack[j], q.slack, wb_rays.tcull[j], q.tcull);
        break;
      }
      j++;
      checked++;
    }
    CHECKF(j == wb_rays.n, "trial %d: %d records, %d valid rays", trial, wb_rays.n, j);
    { /* the packet-wide flags over the records: an infinite reciprocal, the largest pad */
      int careful = 0;
      float pad_max = 0;
      for (i = 0; i < wb_rays.n; i++) {
        careful |= !isfinite(wb_rays.rx[i]) || !isfinite(wb_rays.ry[i]) || !isfinite(wb_rays.rz[i]);
        if (wb_rays.pad[i] > pad_max) pad_max = wb_rays.pad[i];
      }
      CHECKF(wb_rays.careful == careful && wb_same(wb_rays.pad_max, pad_max),
             "trial %d: careful %d (records: %d), pad_max %a (records: %a)", trial, wb_rays.careful, careful,
             wb_rays.pad_max, pad_max);
      carefuls += careful;
      padded += pad_max > 0;
    }
  }
  /* both paths ran: groups of W valid rays (vector) and groups holding an invalid one */
  CHECKF(vector_groups > 100 && mixed_groups > 100 && checked > 5000, "groups: %d all valid, %d mixed; %d records",
         vector_groups, mixed_groups, checked);
  CHECKF(carefuls > 5 && carefuls < 40 && padded == 20, "%d packets with an infinite reciprocal, %d padded (of 40)",
         carefuls, padded);
  arpr_scene_destroy(s[0]);
  arpr_scene_destroy(s[1]);
}

/* test_whitebox_blocks: the builder's count of leaf blocks (arpr__blocks)
   at the small counts every leaf decision takes and at the top of the
   range, where n + 2^shift - 1 would wrap: ceil(n / 2^shift) for every
   shift the builder uses (0: per triangle, 2: blocks of 4) and for 3. */
void test_whitebox_blocks(void) {
  static const uint32_t ns[] = { 0, 1, 2, 3, 4, 5, 7, 8, 9, 63, 64, 65, 0x7FFFFFFFu, 0xFFFFFFFCu, 0xFFFFFFFDu, 0xFFFFFFFFu };
  int i, sh, checked = 0;
  for (sh = 0; sh <= 3; sh++)
    for (i = 0; i < (int)(sizeof ns / sizeof ns[0]); i++) {
      uint64_t want = ((uint64_t)ns[i] + (1u << sh) - 1) >> sh;
      CHECKF(arpr__blocks(ns[i], sh) == want, "arpr__blocks(%u, %d) = %u, want %llu", ns[i], sh,
             arpr__blocks(ns[i], sh), (unsigned long long)want);
      checked++;
    }
  CHECK(checked == 64);
  /* the sweeps' cost counts each side in those blocks */
  CHECK(arpr__side_cost(2.0, 5, 3.0, 4, 2) == 2.0 * 2 + 3.0 * 1);
  CHECK(arpr__side_cost(2.0, 5, 3.0, 4, 0) == 2.0 * 5 + 3.0 * 4);
}
