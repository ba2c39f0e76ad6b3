/* workloads.h - the paper's ray workloads as a reusable renderer over
   arpr_render(), shared by examples/pathtrace.c and bench/bench.c. Shows
   the shading callback tracing every secondary bounce of a tile as one
   packet (no ray queues), with soft shadows from an area light.

   Include after arpr.h and obj.h (it needs their declarations; it does
   not define ARPR_IMPLEMENTATION). All functions are static, prefix wl_.

   SCENE (wl_scene_load)
     The OBJ (obj_load) becomes an arpr_scene; materials stay per triangle.
     Camera: --camera / wl_config.camera, else the file's "# arpr-camera"
     line, else a default derived from the bounds alone (so a scaled or
     moved scene renders the same picture). A building (total triangle
     area at least 0.9 of its bounding box's surface area, which no convex
     object reaches) gets an interior view down the long
     horizontal axis from the first of 15 candidate eye points (near one
     end, at 25-45% of the height) that the scene encloses (26 probe rays,
     60% hit), that is not boxed in (no hit within 1% of the diagonal),
     stands above a floor (a hit straight down within the lowest 8% of
     the height) and sees at least a quarter of the length ahead (an eye
     inside a closed object fails these); else an exterior
     view of the bounding sphere. +Y is up.
     Light: the file's emissive (Ke > 0) triangles, chosen by area and
     treated as two-sided; else one default quad light facing down, not in
     the BVH (only shadow rays aim at it): for an interior scene half the
     horizontal extent wide, 90% of the way up from a quarter of the
     height above the centre to the ceiling there (the first surface
     above in the upper half of the bounds; else at 90% of the
     height), for an exterior one
     1.5x the extent at one height above the top; its radiance is scaled
     with its distance so the floor below receives an irradiance of about
     1.5 pi whatever the scene's scale.

   WORKLOADS (the rays follow the paper; the colours come from the MTL)
     Every path: one primary ray; at every hit ONE shadow ray to a random
     point of the light (sent even when the point is behind the surface,
     so the shadow ray count equals the hit count); then, for bounces
     1..N, one reflected ray. No Russian roulette: a path only ends when
     it leaves the scene (or, glossy, when the lobe sample falls below the
     surface). A path of N bounces traces 2N+2 rays (6 for diffuse 2).
       WL_DIFFUSE   every surface Lambertian with albedo A = Kd + Ks of the
                    MTL (capped at 0.95; 0.7 grey without a material), so a
                    mirror keeps its brightness; cosine-sampled bounces
       WL_GLOSSY    every surface a glossy Phong reflector: 0.3 A diffuse
                    (direct light only) + 0.6 white Phong lobe of exponent
                    glossy_exponent (64); every bounce samples the lobe
       WL_SPECULAR  every surface a perfect mirror of reflectance 0.5 over
                    a 0.5 A Lambertian base lit by the shadow ray; every
                    bounce is the mirror direction
       WL_MATERIAL  what the MTL says: Kd diffuse, Ks/Ns Phong lobe, illum
                    3 or 5 a perfect mirror of colour Ks, Ke emission; the
                    bounce picks diffuse or specular in proportion to the
                    largest Kd and Ks component
     Emission (Ke) is added on camera rays and after mirror bounces; the
     shadow rays account for it elsewhere. Misses are black.

   DETERMINISM
     Random numbers come only from batch->seed[i] (arpr_pixel_seed) and
     the bounce number, hashed; every mode and thread count gives the same
     image bit for bit (the traversal modes return identical hits).

   RAY CAPTURE
     wl_config.hook sees every packet: the primary packet of each tile
     (after the driver traced it; tmax restored to the camera's +INFINITY
     and the outputs cleared), then each shadow and bounce packet just
     before it is traced. With threads > 1 it is called from several
     threads at once; use threads = 1 for a deterministic order.
*/
#ifndef WORKLOADS_H
#define WORKLOADS_H

#if defined(__GNUC__) || defined(__clang__)
#define WL__FN static __attribute__((unused))
#else
#define WL__FN static
#endif

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>

#include "arpr.h"
#include "obj.h"

#define WL_KIND_PRIMARY 0
#define WL_KIND_SHADOW 1
#define WL_KIND_BOUNCE(n) (1 + (n)) /* bounce n = 1..WL_MAX_BOUNCES */
#define WL_MAX_BOUNCES 16
#define WL_KIND_COUNT (2 + WL_MAX_BOUNCES)

#define WL_PI 3.14159265358979f

typedef enum wl_workload {
  WL_MATERIAL = 0, /* MTL materials (pathtrace's default) */
  WL_DIFFUSE = 1,
  WL_GLOSSY = 2,
  WL_SPECULAR = 3,
  WL_WORKLOAD_COUNT = 4
} wl_workload;

typedef struct wl_scene {
  obj_mesh mesh;           /* positions, indices, per-triangle materials */
  arpr_scene *scene;
  arpr_scene_info info;    /* counts, bounds, build_seconds */
  double load_seconds;     /* obj_load */
  float bmin[3], bmax[3];  /* bounds of the triangles */
  int interior;            /* default camera/light: inside (1) or outside */
  float camera[7];         /* eye, look-at, vertical fov (degrees) */
  int camera_from_file;    /* camera[] came from "# arpr-camera" */
  /* light: emissive triangles (light_count > 0), else the default quad */
  uint32_t *light_tris; float *light_cdf; uint32_t light_count;
  float light_area;
  float quad_corner[3], quad_u[3], quad_v[3], quad_le[3];
} wl_scene;

/* Called with every packet (see RAY CAPTURE); occlusion = 1 for shadow. */
typedef void (*wl_hook_fn)(void *user, int kind, const arpr_packet *p, int occlusion);

typedef struct wl_config {
  int width, height, spp;  /* pixels, paths per pixel (>= 1) */
  int threads;             /* 0 or 1: the calling thread */
  arpr_mode mode;
  const arpr_trace_options *options; /* NULL: defaults */
  wl_workload workload;
  int bounces;             /* 0..WL_MAX_BOUNCES */
  uint32_t seed;
  int has_camera; float camera[7]; /* overrides the scene's camera */
  float glossy_exponent;   /* WL_GLOSSY lobe; 0: 64 */
  wl_hook_fn hook; void *hook_user;
  void (*progress)(void *user, int tiles_done, int tiles_total);
  void *progress_user;
} wl_config;

typedef struct wl_result {
  double seconds;                   /* arpr_render wall time */
  uint64_t rays;                    /* all rays traced */
  uint64_t kind_rays[WL_KIND_COUNT]; /* per WL_KIND_* */
  arpr_stats stats;                 /* summed over threads (ARPR_STATS) */
} wl_result;

/* ---- small helpers ------------------------------------------------------ */

WL__FN double wl_now(void) {
  struct timeval tv;
  gettimeofday(&tv, NULL);
  return (double)tv.tv_sec + 1e-6 * (double)tv.tv_usec;
}

WL__FN const char *wl_workload_name(wl_workload w) {
  static const char *const names[] = {"material", "diffuse", "glossy", "specular"};
  return (unsigned)w < WL_WORKLOAD_COUNT ? names[w] : "unknown";
}

/* 0 and *w on success, -1 for an unknown name */
WL__FN int wl_workload_parse(const char *name, wl_workload *w) {
  int i;
  for (i = 0; i < WL_WORKLOAD_COUNT; i++)
    if (strcmp(name, wl_workload_name((wl_workload)i)) == 0) { *w = (wl_workload)i; return 0; }
  return -1;
}

WL__FN void wl__sub(float r[3], const float a[3], const float b[3]) {
  r[0] = a[0] - b[0]; r[1] = a[1] - b[1]; r[2] = a[2] - b[2];
}
WL__FN float wl__dot(const float a[3], const float b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
WL__FN void wl__cross(float r[3], const float a[3], const float b[3]) {
  r[0] = a[1] * b[2] - a[2] * b[1];
  r[1] = a[2] * b[0] - a[0] * b[2];
  r[2] = a[0] * b[1] - a[1] * b[0];
}
WL__FN void wl__normalize(float v[3]) {
  float l = sqrtf(wl__dot(v, v));
  if (l > 0.0f) { v[0] /= l; v[1] /= l; v[2] /= l; }
}
WL__FN float wl__max3(const float v[3]) {
  float m = v[0] > v[1] ? v[0] : v[1];
  return m > v[2] ? m : v[2];
}

/* integer hash (lowbias32) */
WL__FN uint32_t wl__hash(uint32_t x) {
  x ^= x >> 16; x *= 0x7feb352du;
  x ^= x >> 15; x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

/* uniform [0,1) from a ray's seed, its bounce and a dimension */
WL__FN float wl__rand(uint32_t seed, int bounce, int dim) {
  uint32_t h = wl__hash(seed ^ wl__hash(0x9E3779B9u + (uint32_t)(bounce * 16 + dim)));
  return (float)(h >> 8) * (1.0f / 16777216.0f);
}

/* random dimensions of one bounce */
enum { WL__R_LIGHT_U, WL__R_LIGHT_V, WL__R_LIGHT_PICK, WL__R_DIR_U, WL__R_DIR_V, WL__R_LOBE };
#define WL__CAMERA_BOUNCE 255

/* ---- scene ----------------------------------------------------------------- */

/* Emissive triangles and their area CDF; 0 or -1 out of memory. */
WL__FN int wl__find_lights(wl_scene *s) {
  const obj_mesh *m = &s->mesh;
  uint32_t t, n = 0;
  double sum = 0.0;
  s->light_tris = (uint32_t *)malloc(sizeof(uint32_t) * (m->triangle_count + 1u));
  s->light_cdf = (float *)malloc(sizeof(float) * (m->triangle_count + 1u));
  if (!s->light_tris || !s->light_cdf) return -1;
  for (t = 0; t < m->triangle_count; t++) {
    int mi = m->tri_material[t];
    float e[3], f[3], c[3];
    if (mi < 0 || wl__max3(m->materials[mi].ke) <= 0.0f) continue;
    wl__sub(e, m->positions + 3 * m->indices[3 * t + 1], m->positions + 3 * m->indices[3 * t]);
    wl__sub(f, m->positions + 3 * m->indices[3 * t + 2], m->positions + 3 * m->indices[3 * t]);
    wl__cross(c, e, f);
    if (wl__dot(c, c) <= 0.0f) continue;
    sum += 0.5 * sqrt((double)wl__dot(c, c));
    s->light_tris[n] = t;
    s->light_cdf[n++] = (float)sum;
  }
  for (t = 0; t < n; t++) s->light_cdf[t] /= (float)sum;
  if (n) s->light_cdf[n - 1] = 1.0f;
  s->light_count = n;
  s->light_area = (float)sum;
  return 0;
}

/* Probes the scene from p with 26 rays (the cube's directions) and one
   towards look: fraction of the 26 that hit, nearest hit over the
   diagonal, the free distance towards look over the diagonal, and the
   height of the floor below p over the bounds' height (1 if none). */
static void wl__probe(const wl_scene *s, const float p[3], const float look[3], float diag,
                      float *hit_frac, float *nearest, float *ahead, float *floor_h) {
  arpr_packet *pk = (arpr_packet *)malloc(sizeof *pk);
  int dx, dy, dz, hits = 0, i;
  float d[3], tmin = INFINITY;
  *hit_frac = 0.0f; *nearest = 0.0f; *ahead = 0.0f; *floor_h = 1.0f;
  if (!pk) return;
  pk->count = 0;
  for (dx = -1; dx <= 1; dx++)
    for (dy = -1; dy <= 1; dy++)
      for (dz = -1; dz <= 1; dz++) {
        if (!dx && !dy && !dz) continue;
        d[0] = (float)dx; d[1] = (float)dy; d[2] = (float)dz;
        wl__normalize(d);
        arpr_packet_set_ray(pk, pk->count++, p, d, 0.0f, INFINITY);
      }
  wl__sub(d, look, p);
  wl__normalize(d);
  arpr_packet_set_ray(pk, pk->count++, p, d, 0.0f, INFINITY);
  if (arpr_intersect(s->scene, pk, ARPR_MODE_SINGLE, NULL) == ARPR_OK) {
    for (i = 0; i < 26; i++)
      if (pk->tri[i] != ARPR_NO_HIT) { hits++; if (pk->tmax[i] < tmin) tmin = pk->tmax[i]; }
    *hit_frac = (float)hits / 26.0f;
    *nearest = tmin / diag;
    *ahead = pk->tmax[26] / diag;
    if (pk->tri[10] != ARPR_NO_HIT) /* dx = 0, dy = -1, dz = 0 */
      *floor_h = (p[1] - pk->tmax[10] - s->bmin[1]) / (s->bmax[1] - s->bmin[1]);
  }
  free(pk);
}

/* Default eye: the first of a few points near one end of the long axis
   that is enclosed by the scene, not boxed in, and sees far ahead.
   Returns 1 (interior view) or 0 (none qualifies). */
static int wl__interior_eye(const wl_scene *s, const float c[3], const float e[3], int lx, int lz,
                            float eye[3], float look[3]) {
  static const float along[5] = {0.42f, 0.36f, 0.30f, 0.22f, 0.12f};
  static const float up[3] = {0.25f, 0.35f, 0.45f};
  float diag = sqrtf(wl__dot(e, e)), frac, nearest, ahead, floor_h;
  int a, h;
  for (a = 0; a < 5; a++)
    for (h = 0; h < 3; h++) {
      eye[lx] = c[lx] - along[a] * e[lx]; eye[lz] = c[lz]; eye[1] = s->bmin[1] + up[h] * e[1];
      look[lx] = s->bmax[lx]; look[lz] = c[lz]; look[1] = s->bmin[1] + (up[h] + 0.15f) * e[1];
      wl__probe(s, eye, look, diag, &frac, &nearest, &ahead, &floor_h);
      if (frac >= 0.6f && nearest >= 0.01f && ahead >= 0.25f * e[lx] / diag && floor_h < 0.08f)
        return 1;
    }
  return 0;
}

/* Total triangle area over the bounding box's surface area: a convex
   object never exceeds 1 (a closed object stays below it: the bunny is
   0.47), while rooms with walls, floors and furniture do (Cornell 1.08,
   Conference 1.57, Sponza 2.7). */
static double wl__area_ratio(const wl_scene *s) {
  const obj_mesh *m = &s->mesh;
  double a = 0.0, x = s->bmax[0] - s->bmin[0], y = s->bmax[1] - s->bmin[1];
  double z = s->bmax[2] - s->bmin[2], box = 2.0 * (x * y + y * z + z * x);
  uint32_t t;
  for (t = 0; t < m->triangle_count; t++) {
    float e[3], f[3], c[3];
    wl__sub(e, m->positions + 3 * m->indices[3 * t + 1], m->positions + 3 * m->indices[3 * t]);
    wl__sub(f, m->positions + 3 * m->indices[3 * t + 2], m->positions + 3 * m->indices[3 * t]);
    wl__cross(c, e, f);
    a += 0.5 * sqrt((double)wl__dot(c, c));
  }
  return box > 0.0 ? a / box : 0.0;
}

/* Height of the default interior light: 90% of the way from a point at a
   quarter of the height above the centre to the first surface above it
   in the upper half (the ceiling), or 90% of the bounds' height. */
static float wl__light_height(const wl_scene *s, const float c[3], const float e[3]) {
  arpr_packet *pk = (arpr_packet *)malloc(sizeof *pk);
  float p[3], d[3] = {0.0f, 1.0f, 0.0f}, h = s->bmin[1] + 0.9f * e[1];
  float y0 = s->bmin[1] + 0.25f * e[1];
  int i;
  if (!pk) return h;
  p[0] = c[0]; p[1] = y0; p[2] = c[2];
  pk->count = 1;
  for (i = 0; i < 16; i++) { /* furniture in the lower half is not the ceiling */
    arpr_packet_set_ray(pk, 0, p, d, 0.0f, INFINITY);
    if (arpr_intersect(s->scene, pk, ARPR_MODE_SINGLE, NULL) != ARPR_OK || pk->tri[0] == ARPR_NO_HIT) break;
    if (p[1] + pk->tmax[0] > s->bmin[1] + 0.5f * e[1]) {
      h = y0 + 0.9f * (p[1] + pk->tmax[0] - y0);
      break;
    }
    p[1] += pk->tmax[0];
    arpr_offset_origin(p, d, p);
  }
  free(pk);
  return h;
}

/* Default camera and light from the bounds (see the header comment). */
WL__FN void wl__defaults(wl_scene *s) {
  float c[3], e[3], eye[3], look[3], r, dist;
  int i, lx = 0, lz = 2;
  for (i = 0; i < 3; i++) { c[i] = 0.5f * (s->bmin[i] + s->bmax[i]); e[i] = s->bmax[i] - s->bmin[i]; }
  if (e[2] > e[0]) { lx = 2; lz = 0; } /* lx: the long horizontal axis */
  r = 0.5f * sqrtf(wl__dot(e, e));
  dist = 1.15f * r / tanf(0.5f * 45.0f * WL_PI / 180.0f);
  s->interior = wl__area_ratio(s) >= 0.9 && wl__interior_eye(s, c, e, lx, lz, eye, look);
  if (!s->interior) {
    for (i = 0; i < 3; i++) look[i] = c[i];
    eye[0] = c[0]; eye[1] = c[1] + 0.3f * dist; eye[2] = c[2] + 0.954f * dist;
  }
  for (i = 0; i < 3; i++) { s->camera[i] = eye[i]; s->camera[3 + i] = look[i]; }
  s->camera[6] = s->interior ? 60.0f : 45.0f;
  {
    float half = s->interior ? 0.25f : 0.75f, h, d, area, le;
    float size = e[0] > e[2] ? e[0] : e[2];
    float hx = s->interior ? half * e[0] : half * size, hz = s->interior ? half * e[2] : half * size;
    h = s->interior ? wl__light_height(s, c, e) : s->bmax[1] + e[1];
    s->quad_corner[0] = c[0] - hx; s->quad_corner[1] = h; s->quad_corner[2] = c[2] - hz;
    s->quad_u[0] = 0.0f; s->quad_u[1] = 0.0f; s->quad_u[2] = 2.0f * hz; /* u x v points down */
    s->quad_v[0] = 2.0f * hx; s->quad_v[1] = 0.0f; s->quad_v[2] = 0.0f;
    area = 4.0f * hx * hz;
    d = h - s->bmin[1];
    le = (area > 0.0f && d > 0.0f) ? 1.5f * WL_PI * d * d / area : 1.0f;
    s->quad_le[0] = s->quad_le[1] = s->quad_le[2] = le;
    s->light_area = s->light_count ? s->light_area : area;
  }
}

WL__FN void wl_scene_free(wl_scene *s) {
  arpr_scene_destroy(s->scene);
  obj_free(&s->mesh);
  free(s->light_tris);
  free(s->light_cdf);
  memset(s, 0, sizeof *s);
}

/* NULL for a usable camera (eye, look-at, vertical fov in degrees), else
   what is wrong with it (found from outside: eye == look-at or a fov of 0
   rendered a black image reported as a success). */
WL__FN const char *wl_camera_problem(const float cam[7]) {
  int i;
  for (i = 0; i < 7; i++)
    if (!(fabsf(cam[i]) < INFINITY)) return "a coordinate or the field of view is not finite";
  if (cam[0] == cam[3] && cam[1] == cam[4] && cam[2] == cam[5]) return "the eye is the look-at point";
  if (!(cam[6] > 0.0f && cam[6] < 180.0f)) return "the field of view is not in (0, 180) degrees";
  return NULL;
}

/* Loads an OBJ and builds its scene (options may be NULL). Returns 0, or
   -1 with a one-line message in err (the loader's "FILE:LINE: ..."). */
WL__FN int wl_scene_load(wl_scene *s, const char *path, const arpr_scene_options *options,
                         char *err, size_t errsize) {
  double t0 = wl_now();
  arpr_status st;
  int i;
  memset(s, 0, sizeof *s);
  if (obj_load(path, &s->mesh, err, errsize)) return -1;
  s->load_seconds = wl_now() - t0;
  st = arpr_scene_create(&s->scene, s->mesh.positions, s->mesh.vertex_count, s->mesh.indices,
                         s->mesh.triangle_count, options);
  if (st != ARPR_OK) {
    snprintf(err, errsize, "%s: cannot build the scene: %s", path, arpr_status_string(st));
    wl_scene_free(s);
    return -1;
  }
  arpr_scene_get_info(s->scene, &s->info);
  for (i = 0; i < 3; i++) { s->bmin[i] = s->info.bounds_min[i]; s->bmax[i] = s->info.bounds_max[i]; }
  if (wl__find_lights(s)) {
    snprintf(err, errsize, "%s: out of memory", path);
    wl_scene_free(s);
    return -1;
  }
  wl__defaults(s);
  if (s->mesh.has_camera) {
    const char *bad = wl_camera_problem(s->mesh.camera);
    if (bad) {
      snprintf(err, errsize, "%s: # arpr-camera: %s", path, bad);
      wl_scene_free(s);
      return -1;
    }
    memcpy(s->camera, s->mesh.camera, sizeof s->camera);
    s->camera_from_file = 1;
  }
  return 0;
}

/* ---- render context --------------------------------------------------------- */

typedef struct wl__ctx {
  const wl_scene *s;
  const wl_config *cfg;
  float eye[3], fwd[3], right[3], up[3]; /* right/up scaled to the image plane */
  float glossy_n;
  uint64_t (*counts)[WL_KIND_COUNT];     /* per thread */
  struct wl__batch *work;                /* per thread */
} wl__ctx;

WL__FN void wl__setup_camera(wl__ctx *c, const float cam[7]) {
  float wup[3] = {0.0f, 1.0f, 0.0f}, th, aspect;
  int i;
  for (i = 0; i < 3; i++) { c->eye[i] = cam[i]; c->fwd[i] = cam[3 + i] - cam[i]; }
  wl__normalize(c->fwd);
  if (fabsf(c->fwd[1]) > 0.999f) { wup[1] = 0.0f; wup[2] = 1.0f; }
  wl__cross(c->right, c->fwd, wup);
  wl__normalize(c->right);
  wl__cross(c->up, c->right, c->fwd);
  th = tanf(0.5f * cam[6] * WL_PI / 180.0f);
  aspect = (float)c->cfg->width / (float)c->cfg->height;
  for (i = 0; i < 3; i++) { c->right[i] *= th * aspect; c->up[i] *= th; }
}

/* arpr_camera_fn: pinhole; pixel centre for 1 spp, else jittered */
WL__FN void wl__camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  const wl__ctx *c = (const wl__ctx *)user;
  float jx = 0.5f, jy = 0.5f, sx, sy;
  int i;
  (void)sample;
  if (c->cfg->spp > 1) {
    jx = wl__rand(seed, WL__CAMERA_BOUNCE, 0);
    jy = wl__rand(seed, WL__CAMERA_BOUNCE, 1);
  }
  sx = 2.0f * ((float)x + jx) / (float)c->cfg->width - 1.0f;
  sy = 1.0f - 2.0f * ((float)y + jy) / (float)c->cfg->height;
  for (i = 0; i < 3; i++) {
    o[i] = c->eye[i];
    d[i] = c->fwd[i] + sx * c->right[i] + sy * c->up[i];
  }
}

/* ---- surfaces ------------------------------------------------------------------ */

enum { WL__LOBE_NONE, WL__LOBE_PHONG, WL__LOBE_MIRROR };

typedef struct wl__surf {
  float kd[3], ks[3], ke[3], ns;
  int lobe;  /* specular lobe */
  float ps;  /* probability that a bounce takes the specular lobe */
} wl__surf;

WL__FN void wl__scale3(float r[3], const float a[3], float k) {
  r[0] = a[0] * k; r[1] = a[1] * k; r[2] = a[2] * k;
}

WL__FN void wl__surface(const wl__ctx *c, uint32_t tri, wl__surf *sf) {
  const obj_mesh *m = &c->s->mesh;
  int mi = m->tri_material ? m->tri_material[tri] : -1;
  const obj_material *mt = mi >= 0 ? &m->materials[mi] : NULL;
  float albedo[3] = {0.7f, 0.7f, 0.7f}, white[3] = {1.0f, 1.0f, 1.0f};
  float md, ms;
  int k;
  memset(sf, 0, sizeof *sf);
  if (mt) {
    memcpy(sf->ke, mt->ke, sizeof sf->ke);
    for (k = 0; k < 3; k++) /* the material's whole reflectance as a tint */
      albedo[k] = mt->kd[k] + mt->ks[k] < 0.95f ? mt->kd[k] + mt->ks[k] : 0.95f;
  }
  switch (c->cfg->workload) {
  case WL_DIFFUSE: memcpy(sf->kd, albedo, sizeof sf->kd); return;
  case WL_GLOSSY:
    wl__scale3(sf->kd, albedo, 0.3f); wl__scale3(sf->ks, white, 0.6f);
    sf->ns = c->glossy_n; sf->lobe = WL__LOBE_PHONG; sf->ps = 1.0f;
    return;
  case WL_SPECULAR:
    wl__scale3(sf->kd, albedo, 0.5f); wl__scale3(sf->ks, white, 0.5f);
    sf->lobe = WL__LOBE_MIRROR; sf->ps = 1.0f;
    return;
  default: break;
  }
  if (!mt) { memcpy(sf->kd, albedo, sizeof sf->kd); return; }
  memcpy(sf->kd, mt->kd, sizeof sf->kd);
  memcpy(sf->ks, mt->ks, sizeof sf->ks);
  sf->ns = mt->ns < 1.0f ? 1.0f : mt->ns;
  if (mt->illum == 3 || mt->illum == 5) sf->lobe = WL__LOBE_MIRROR;
  else if (wl__max3(mt->ks) > 0.0f) sf->lobe = WL__LOBE_PHONG;
  md = wl__max3(sf->kd); ms = sf->lobe ? wl__max3(sf->ks) : 0.0f;
  sf->ps = md + ms > 0.0f ? ms / (md + ms) : 0.0f;
}

/* mirror direction of the unit vector wo (towards the viewer) about n */
WL__FN void wl__reflect(float r[3], const float n[3], const float wo[3]) {
  float k = 2.0f * wl__dot(n, wo);
  r[0] = k * n[0] - wo[0]; r[1] = k * n[1] - wo[1]; r[2] = k * n[2] - wo[2];
}

/* BRDF value for light arriving from wi (mirror lobes add nothing) */
WL__FN void wl__brdf(const wl__surf *sf, const float n[3], const float wo[3],
                     const float wi[3], float f[3]) {
  float spec = 0.0f;
  int i;
  if (sf->lobe == WL__LOBE_PHONG) {
    float r[3], ca;
    wl__reflect(r, n, wo);
    ca = wl__dot(r, wi);
    if (ca > 0.0f) spec = (sf->ns + 2.0f) / (2.0f * WL_PI) * powf(ca, sf->ns);
  }
  for (i = 0; i < 3; i++) f[i] = sf->kd[i] / WL_PI + sf->ks[i] * spec;
}

/* unit vector around axis a with cos(angle) = ct and azimuth phi */
WL__FN void wl__around(float out[3], const float a[3], float ct, float phi) {
  float t[3], b[3], st = sqrtf(fmaxf(0.0f, 1.0f - ct * ct));
  float sgn = a[2] >= 0.0f ? 1.0f : -1.0f, p = -1.0f / (sgn + a[2]), q = a[0] * a[1] * p;
  float cx = cosf(phi) * st, cy = sinf(phi) * st;
  int i;
  t[0] = 1.0f + sgn * a[0] * a[0] * p; t[1] = sgn * q; t[2] = -sgn * a[0];
  b[0] = q; b[1] = sgn + a[1] * a[1] * p; b[2] = -a[1];
  for (i = 0; i < 3; i++) out[i] = cx * t[i] + cy * b[i] + ct * a[i];
}

/* ---- paths ---------------------------------------------------------------------- */

typedef struct wl__path {
  float thr[3], rad[3]; /* throughput and gathered radiance */
  float p[3], n[3];     /* hit point, geometric normal on the viewer's side */
  float wo[3];          /* unit direction back to the previous vertex */
  uint32_t tri;
  float u, v;           /* barycentrics of the hit (for arpr_hit_origin) */
  int delta;            /* arrived by a mirror bounce (or from the camera) */
} wl__path;

typedef struct wl__batch {
  wl__ctx *c;
  const arpr_shade_batch *b;
  wl__path path[ARPR_PACKET_MAX];
  int live[ARPR_PACKET_MAX], nlive; /* paths with a hit at this depth */
  int map[ARPR_PACKET_MAX];         /* packet ray -> path */
  arpr_packet pk;                   /* shadow and bounce rays */
  float cand[ARPR_PACKET_MAX][3];   /* unshadowed light of each shadow ray */
} wl__batch;

WL__FN void wl__count(wl__batch *w, int kind, const arpr_packet *p, int occlusion) {
  w->c->counts[w->b->thread][kind] += (uint64_t)p->count;
  if (w->c->cfg->hook) w->c->cfg->hook(w->c->cfg->hook_user, kind, p, occlusion);
}

/* Records the hits of packet pk (ray j belongs to path map[j]). */
WL__FN void wl__gather(wl__batch *w, const arpr_packet *pk) {
  const obj_mesh *m = &w->c->s->mesh;
  int j, k;
  w->nlive = 0;
  for (j = 0; j < pk->count; j++) {
    wl__path *pa = &w->path[w->map[j]];
    uint32_t t = pk->tri[j];
    const float *v0, *v1, *v2;
    float u = pk->u[j], v = pk->v[j], d[3];
    wl__surf sf;
    if (t == ARPR_NO_HIT) continue;
    v0 = m->positions + 3 * m->indices[3 * t];
    v1 = m->positions + 3 * m->indices[3 * t + 1];
    v2 = m->positions + 3 * m->indices[3 * t + 2];
    for (k = 0; k < 3; k++) pa->p[k] = (1.0f - u - v) * v0[k] + u * v1[k] + v * v2[k];
    arpr_scene_get_normal(w->c->s->scene, t, pa->n);
    d[0] = pk->dx[j]; d[1] = pk->dy[j]; d[2] = pk->dz[j];
    if (wl__dot(pa->n, d) > 0.0f) wl__scale3(pa->n, pa->n, -1.0f);
    wl__scale3(pa->wo, d, -1.0f);
    wl__normalize(pa->wo);
    pa->tri = t;
    pa->u = u;
    pa->v = v;
    if (pa->delta) {
      wl__surface(w->c, t, &sf);
      for (k = 0; k < 3; k++) pa->rad[k] += pa->thr[k] * sf.ke[k];
    }
    w->live[w->nlive++] = w->map[j];
  }
}

/* A point q on the light, its normal nl (facing p) and radiance le. */
WL__FN void wl__sample_light(const wl_scene *s, uint32_t seed, int depth, const float p[3],
                             float q[3], float nl[3], float le[3]) {
  float r1 = wl__rand(seed, depth, WL__R_LIGHT_U), r2 = wl__rand(seed, depth, WL__R_LIGHT_V);
  float d[3];
  int k;
  if (s->light_count == 0) {
    for (k = 0; k < 3; k++) q[k] = s->quad_corner[k] + r1 * s->quad_u[k] + r2 * s->quad_v[k];
    nl[0] = 0.0f; nl[1] = -1.0f; nl[2] = 0.0f;
    memcpy(le, s->quad_le, 3 * sizeof(float));
    return;
  }
  {
    float pick = wl__rand(seed, depth, WL__R_LIGHT_PICK), su = sqrtf(r1);
    uint32_t lo = 0, hi = s->light_count - 1, t;
    const float *v0, *v1, *v2;
    const obj_mesh *m = &s->mesh;
    while (lo < hi) { uint32_t mid = (lo + hi) / 2; if (s->light_cdf[mid] <= pick) lo = mid + 1; else hi = mid; }
    t = s->light_tris[lo];
    v0 = m->positions + 3 * m->indices[3 * t];
    v1 = m->positions + 3 * m->indices[3 * t + 1];
    v2 = m->positions + 3 * m->indices[3 * t + 2];
    for (k = 0; k < 3; k++) q[k] = (1.0f - su) * v0[k] + su * (1.0f - r2) * v1[k] + su * r2 * v2[k];
    arpr_scene_get_normal(s->scene, t, nl);
    memcpy(le, m->materials[m->tri_material[t]].ke, 3 * sizeof(float));
  }
  wl__sub(d, p, q);
  if (wl__dot(d, nl) < 0.0f) wl__scale3(nl, nl, -1.0f); /* two-sided */
}

/* Builds shadow ray j for path pa and its unshadowed contribution. */
WL__FN void wl__shadow_ray(wl__batch *w, int j, wl__path *pa, uint32_t seed, int depth) {
  const wl_scene *s = w->c->s;
  float q[3], nl[3], le[3], o[3], d[3], wi[3], f[3], d2, cs, cl, g;
  wl__surf sf;
  int k;
  wl__sample_light(s, seed, depth, pa->p, q, nl, le);
  arpr_offset_origin(q, nl, q); /* the light end, towards p */
  wl__sub(d, q, pa->p);
  arpr_hit_origin(s->scene, pa->tri, pa->u, pa->v, d, o); /* off p's surface, on d's side */
  wl__sub(d, q, o);
  arpr_packet_set_ray(&w->pk, j, o, d, 0.0f, 1.0f);
  d2 = wl__dot(d, d);
  memcpy(wi, d, sizeof wi);
  wl__normalize(wi);
  cs = wl__dot(pa->n, wi);
  cl = -wl__dot(nl, wi);
  g = (cs > 0.0f && cl > 0.0f && d2 > 0.0f) ? cs * cl / d2 * s->light_area : 0.0f;
  wl__surface(w->c, pa->tri, &sf);
  wl__brdf(&sf, pa->n, pa->wo, wi, f);
  for (k = 0; k < 3; k++) w->cand[j][k] = pa->thr[k] * f[k] * le[k] * g;
}

/* One shadow ray per live path, traced as one packet. */
WL__FN void wl__direct(wl__batch *w, int depth) {
  const arpr_shade_batch *b = w->b;
  int j, k;
  if (w->nlive == 0) return;
  w->pk.count = w->nlive;
  for (j = 0; j < w->nlive; j++) {
    int i = w->live[j];
    wl__shadow_ray(w, j, &w->path[i], b->seed[i], depth);
  }
  wl__count(w, WL_KIND_SHADOW, &w->pk, 1);
  arpr_tracer_occluded(b->tracer, b->scene, &w->pk, b->mode, b->options, b->stats); /* the thread's working set */
  for (j = 0; j < w->nlive; j++)
    if (!w->pk.occluded[j])
      for (k = 0; k < 3; k++) w->path[w->live[j]].rad[k] += w->cand[j][k];
}

/* Samples the next direction of path pa; 0 when the path ends. */
WL__FN int wl__scatter(const wl__ctx *c, wl__path *pa, uint32_t seed, int depth, float wi[3]) {
  wl__surf sf;
  float u1 = wl__rand(seed, depth, WL__R_DIR_U), u2 = wl__rand(seed, depth, WL__R_DIR_V);
  float r[3], w8[3], cs;
  int k;
  wl__surface(c, pa->tri, &sf);
  wl__reflect(r, pa->n, pa->wo);
  if (sf.ps > 0.0f && wl__rand(seed, depth, WL__R_LOBE) < sf.ps) {
    pa->delta = sf.lobe == WL__LOBE_MIRROR;
    if (pa->delta) { memcpy(wi, r, 3 * sizeof(float)); cs = 1.0f; }
    else {
      wl__around(wi, r, powf(u1, 1.0f / (sf.ns + 1.0f)), 2.0f * WL_PI * u2);
      cs = wl__dot(pa->n, wi) * (sf.ns + 2.0f) / (sf.ns + 1.0f);
      if (cs <= 0.0f) return 0;
    }
    for (k = 0; k < 3; k++) w8[k] = sf.ks[k] / sf.ps * cs;
  } else {
    pa->delta = 0;
    wl__around(wi, pa->n, sqrtf(u1), 2.0f * WL_PI * u2); /* cosine-weighted */
    for (k = 0; k < 3; k++) w8[k] = sf.kd[k] / (1.0f - sf.ps);
  }
  for (k = 0; k < 3; k++) pa->thr[k] *= w8[k];
  return 1;
}

/* The next bounce of every live path as one packet; then its hits. */
WL__FN void wl__bounce(wl__batch *w, int depth) {
  const arpr_shade_batch *b = w->b;
  int j, n = 0;
  for (j = 0; j < w->nlive; j++) {
    int i = w->live[j];
    float wi[3], o[3];
    if (!wl__scatter(w->c, &w->path[i], b->seed[i], depth, wi)) continue;
    arpr_hit_origin(b->scene, w->path[i].tri, w->path[i].u, w->path[i].v, wi, o);
    arpr_packet_set_ray(&w->pk, n, o, wi, 0.0f, INFINITY);
    w->map[n++] = i;
  }
  w->nlive = 0;
  if (n == 0) return;
  w->pk.count = n;
  wl__count(w, WL_KIND_BOUNCE(depth + 1), &w->pk, 0);
  arpr_tracer_intersect(b->tracer, b->scene, &w->pk, b->mode, b->options, b->stats);
  wl__gather(w, &w->pk);
}

/* Hands the driver's primary packet to the hook as the camera made it. */
WL__FN void wl__primary(wl__batch *w) {
  const arpr_packet *h = w->b->hits;
  int j;
  w->c->counts[w->b->thread][WL_KIND_PRIMARY] += (uint64_t)h->count;
  if (!w->c->cfg->hook) return;
  w->pk = *h;
  for (j = 0; j < h->count; j++) {
    w->pk.tmax[j] = INFINITY;
    w->pk.tri[j] = ARPR_NO_HIT;
    w->pk.u[j] = w->pk.v[j] = 0.0f;
  }
  w->c->cfg->hook(w->c->cfg->hook_user, WL_KIND_PRIMARY, &w->pk, 0);
}

/* arpr_shade_fn: traces the paths of one tile, bounce by bounce */
WL__FN void wl__shade(void *user, const arpr_shade_batch *b) {
  wl__batch *w = &((wl__ctx *)user)->work[b->thread];
  int i, k, depth;
  w->c = (wl__ctx *)user;
  w->b = b;
  wl__primary(w);
  for (i = 0; i < b->count; i++) {
    wl__path *pa = &w->path[i];
    memset(pa, 0, sizeof *pa);
    pa->thr[0] = pa->thr[1] = pa->thr[2] = 1.0f;
    pa->delta = 1;
    w->map[i] = i;
  }
  wl__gather(w, b->hits);
  for (depth = 0;; depth++) {
    wl__direct(w, depth);
    if (depth == w->c->cfg->bounces || w->nlive == 0) break;
    wl__bounce(w, depth);
  }
  for (i = 0; i < b->count; i++)
    for (k = 0; k < 3; k++) b->rgb[3 * i + k] = w->path[i].rad[k];
}

/* ---- render ------------------------------------------------------------------------ */

WL__FN void wl_config_default(wl_config *c) {
  memset(c, 0, sizeof *c);
  c->width = 512; c->height = 512; c->spp = 1; c->threads = 1;
  c->mode = ARPR_MODE_AUTO; /* the mode to use when one does not know (README) */
  c->workload = WL_MATERIAL;
  c->bounces = 2;
}

WL__FN void wl__on_progress(void *user, int done, int total) {
  const wl__ctx *c = (const wl__ctx *)user;
  if (c->cfg->progress) c->cfg->progress(c->cfg->progress_user, done, total);
}

/* Renders cfg's workload of scene s into image (width*height*3 floats,
   averaged over spp). Returns ARPR_OK, ARPR_ERR_BAD_OPTION for a bad
   config, or arpr_render's error; res (may be NULL) gets times and counts. */
WL__FN int wl_render(const wl_scene *s, const wl_config *cfg, float *image, wl_result *res) {
  wl__ctx c;
  arpr_render_desc d;
  wl_result r;
  int threads = cfg->threads > 1 ? cfg->threads : 1, t, k;
  double t0;
  arpr_status st;
  if (!s || !s->scene || !image || cfg->width <= 0 || cfg->height <= 0 || cfg->spp < 1 ||
      cfg->bounces < 0 || cfg->bounces > WL_MAX_BOUNCES || (unsigned)cfg->workload >= WL_WORKLOAD_COUNT ||
      wl_camera_problem(cfg->has_camera ? cfg->camera : s->camera))
    return ARPR_ERR_BAD_OPTION;
  memset(&c, 0, sizeof c);
  memset(&r, 0, sizeof r);
  c.s = s; c.cfg = cfg;
  c.glossy_n = cfg->glossy_exponent > 0.0f ? cfg->glossy_exponent : 64.0f;
  wl__setup_camera(&c, cfg->has_camera ? cfg->camera : s->camera);
  c.counts = (uint64_t (*)[WL_KIND_COUNT])calloc((size_t)threads, sizeof *c.counts);
  c.work = (wl__batch *)malloc((size_t)threads * sizeof *c.work);
  if (!c.counts || !c.work) { free(c.counts); free(c.work); return ARPR_ERR_OUT_OF_MEMORY; }
  memset(&d, 0, sizeof d);
  d.scene = s->scene; d.width = cfg->width; d.height = cfg->height; d.samples = cfg->spp;
  d.mode = cfg->mode; d.options = cfg->options; d.threads = cfg->threads; d.seed = cfg->seed;
  d.camera = wl__camera; d.shade = wl__shade; d.user = &c; d.image = image;
  d.stats = &r.stats;
  d.progress = cfg->progress ? wl__on_progress : NULL;
  arpr_stats_reset(&r.stats);
  t0 = wl_now();
  st = arpr_render(&d);
  r.seconds = wl_now() - t0;
  for (t = 0; t < threads; t++)
    for (k = 0; k < WL_KIND_COUNT; k++) r.kind_rays[k] += c.counts[t][k];
  for (k = 0; k < WL_KIND_COUNT; k++) r.rays += r.kind_rays[k];
  free(c.counts);
  free(c.work);
  if (res) *res = r;
  return st;
}

#endif /* WORKLOADS_H */
