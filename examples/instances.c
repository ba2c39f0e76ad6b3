/* instances.c - several OBJ meshes placed as instances of one arpr scene:
   an environment, copies of a plant whose leaves are cut out by an any-hit
   filter (the MTL's d), and a ball that moves and deforms every frame
   (arpr_scene_refit for its vertices, arpr_scene_update_instances for its
   place). Each frame is rendered with arpr_render: sun light with traced
   shadows, sky fill; written as PNG files.

   build/instances [--env FILE.obj] [--prop FILE.obj] [--mover FILE.obj]
       [--frames N] [--res WxH] [--threads N] [--mode NAME] [--out PREFIX]

   Defaults: the shipped scenes/atrium.obj, scenes/plant.obj, scenes/ball.obj,
   4 frames of 480x320, 2 threads, mode auto (the pictures are the same
   in every mode, byte for byte), PREFIX build/instances (files
   PREFIX_00.png ...). Prints what each step of a frame cost.

   What to copy from here:
   - one arpr_scene per mesh, created once; the instance scene only holds
     transforms (row-major 3x4, object to world) and refers to them;
   - a filter that is a pure function of its arguments (here a hash of the
     barycentric cell compared with the material's opacity), so every
     traversal mode gives the same picture;
   - a moving mesh: change its vertices, arpr_scene_refit, then
     arpr_scene_update_instances so the top level sees its new bounds;
   - secondary rays start at arpr_instance_hit_origin (no self-shadowing at
     any scale), and the normal of an instance is its object normal through
     the inverse transpose of the transform.
   Config macros: defines ARPR_IMPLEMENTATION. Errors: one line on stderr,
   exit 1 (bad arguments: 2). */
#define _POSIX_C_SOURCE 200809L
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "obj.h"
#include "png.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_PLACED 16
#define MASK_ENV 1u   /* instance masks: a ray with mask ~MASK_PROP would */
#define MASK_PROP 2u  /* see through the plants (a mask of 0 sees all)    */
#define MASK_MOVER 4u

typedef struct mesh {
  obj_mesh obj;
  arpr_scene *scene;
  float *rest; /* the mover's vertices at rest (obj.positions is moved) */
} mesh;

typedef struct app {
  mesh env, prop, mover;
  arpr_instance placed[MAX_PLACED];
  const mesh *of[MAX_PLACED]; /* mesh of each instance (instance id = index) */
  uint32_t count;
  arpr_scene *world;
  float eye[3], fwd[3], right[3], up[3], tan_half;
  int width, height;
  float sun[3];
  arpr_packet *shadow; /* one shadow packet per thread */
} app;

/* ---- the cut-out filter ----------------------------------------------------- */

static int is_glass(const obj_material *q) {
  return q->kd[0] + q->kd[1] + q->kd[2] == 0 && q->ke[0] + q->ke[1] + q->ke[2] > 0;
}

static uint32_t hash32(uint32_t x) {
  x ^= x >> 16; x *= 0x7feb352du;
  x ^= x >> 15; x *= 0x846ca68bu;
  return x ^ (x >> 16);
}

/* Rejects a hit on a material with opacity d < 1 in a fraction 1 - d of
   the cells of an 8x8 grid over the triangle's barycentrics: a pure
   function of (tri, u, v), like a texture lookup, so answers do not depend
   on the mode or the order of traversal. An emitter without diffuse
   colour (the atrium's skylight) is glass: every ray passes it. */
static int cutout(void *user, uint32_t inst, uint32_t tri, float t, float u, float v) {
  const mesh *m = (const mesh *)user;
  int mat = m->obj.tri_material ? m->obj.tri_material[tri] : -1;
  const obj_material *q = mat >= 0 ? &m->obj.materials[mat] : NULL;
  float d = !q ? 1.0f : is_glass(q) ? 0.0f : q->d;
  uint32_t cell = (uint32_t)(u * 7.999f) | (uint32_t)(v * 7.999f) << 3;
  (void)inst; (void)t;
  if (d >= 1.0f) return 1;
  if (d <= 0.0f) return 0;
  return (hash32(tri * 64u + cell) >> 8) < (uint32_t)(d * 16777216.0f);
}

static int has_cutout(const obj_mesh *m) {
  int i;
  for (i = 0; i < m->material_count; i++)
    if (m->materials[i].d < 1.0f || is_glass(&m->materials[i])) return 1;
  return 0;
}

/* ---- meshes and placement --------------------------------------------------- */

static int load_mesh(mesh *m, const char *path, int moving) {
  char err[512];
  arpr_scene_options o;
  arpr_status st;
  memset(m, 0, sizeof *m);
  if (obj_load(path, &m->obj, err, sizeof err)) { fprintf(stderr, "instances: %s\n", err); return 1; }
  memset(&o, 0, sizeof o);
  if (has_cutout(&m->obj)) { o.filter = cutout; o.filter_user = m; }
  o.share_positions = moving; /* refit reads the array we move in place */
  st = arpr_scene_create(&m->scene, m->obj.positions, m->obj.vertex_count, m->obj.indices, m->obj.triangle_count, &o);
  if (st != ARPR_OK) { fprintf(stderr, "instances: %s: %s\n", path, arpr_status_string(st)); return 1; }
  if (moving) {
    size_t n = (size_t)m->obj.vertex_count * 3;
    if (!(m->rest = (float *)malloc(n * sizeof(float)))) { fprintf(stderr, "instances: out of memory\n"); return 1; }
    memcpy(m->rest, m->obj.positions, n * sizeof(float));
  }
  return 0;
}

static void free_mesh(mesh *m) {
  arpr_scene_destroy(m->scene);
  obj_free(&m->obj);
  free(m->rest);
}

/* transform = translate(x, y, z) * rotate_y(angle) * scale(s) */
static void place(app *a, const mesh *m, uint32_t mask, float x, float y, float z, float angle, float s) {
  arpr_instance *in = &a->placed[a->count];
  float c = cosf(angle) * s, n = sinf(angle) * s;
  float M[12] = { c, 0, n, x,  0, s, 0, y,  -n, 0, c, z };
  memcpy(in->transform, M, sizeof M);
  in->scene = m->scene;
  in->mask = mask;
  in->id = a->count;
  a->of[a->count++] = m;
}

/* Frame f: the mover bounces across the courtyard and squashes near the
   floor (new vertices: refit; new place: update the instances). */
static void animate(app *a, int f, int frames, uint32_t mover) {
  float ph = (float)f / (float)(frames > 1 ? frames - 1 : 1);
  float h = fabsf(sinf(3.14159265f * 1.5f * ph)), squash = 0.7f + 0.3f * h;
  float r = 0.6f, *p = a->mover.obj.positions, *q = a->mover.rest;
  uint32_t i;
  for (i = 0; i < a->mover.obj.vertex_count; i++) {
    p[3 * i + 0] = q[3 * i + 0] / sqrtf(squash);
    p[3 * i + 1] = q[3 * i + 1] * squash;
    p[3 * i + 2] = q[3 * i + 2] / sqrtf(squash);
  }
  a->placed[mover].transform[0] = a->placed[mover].transform[5] = a->placed[mover].transform[10] = r;
  a->placed[mover].transform[3] = -7.0f + 9.0f * ph;
  a->placed[mover].transform[7] = r * squash + 2.0f * h;
  a->placed[mover].transform[11] = -2.0f;
}

/* ---- camera and shading -------------------------------------------------------- */

static void normalize(float v[3]) {
  float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (l > 0) { v[0] /= l; v[1] /= l; v[2] /= l; }
}

static void cross(const float a[3], const float b[3], float o[3]) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

static void setup_camera(app *a, const float cam[7]) {
  static const float world_up[3] = { 0, 1, 0 };
  int k;
  for (k = 0; k < 3; k++) { a->eye[k] = cam[k]; a->fwd[k] = cam[3 + k] - cam[k]; }
  normalize(a->fwd);
  cross(a->fwd, world_up, a->right);
  normalize(a->right);
  cross(a->right, a->fwd, a->up);
  a->tan_half = tanf(cam[6] * 3.14159265f / 360.0f);
}

static void camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  const app *a = (const app *)user;
  float aspect = (float)a->width / (float)a->height;
  float sx = (2.0f * ((float)x + 0.5f) / (float)a->width - 1.0f) * a->tan_half * aspect;
  float sy = (1.0f - 2.0f * ((float)y + 0.5f) / (float)a->height) * a->tan_half;
  int k;
  (void)sample; (void)seed;
  for (k = 0; k < 3; k++) {
    o[k] = a->eye[k];
    d[k] = a->fwd[k] + sx * a->right[k] + sy * a->up[k];
  }
}

/* World normal of a hit: the object normal through the cofactor matrix of
   the transform's 3x3 part (the inverse transpose up to a positive or
   negative scale), turned towards the ray. */
static void world_normal(const app *a, uint32_t inst, uint32_t tri, const float dir[3], float n[3]) {
  const float *M = a->placed[inst].transform;
  float m[3], c0[3] = { M[0], M[4], M[8] }, c1[3] = { M[1], M[5], M[9] }, c2[3] = { M[2], M[6], M[10] }, r[3][3];
  int k;
  arpr_scene_get_normal(a->of[inst]->scene, tri, m);
  cross(c1, c2, r[0]); cross(c2, c0, r[1]); cross(c0, c1, r[2]);
  for (k = 0; k < 3; k++) n[k] = r[0][k] * m[0] + r[1][k] * m[1] + r[2][k] * m[2];
  normalize(n);
  if (n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2] > 0) { n[0] = -n[0]; n[1] = -n[1]; n[2] = -n[2]; }
}

/* diffuse colour (a mirror, which this shader does not reflect, shows its
   specular colour dimmed) */
static void albedo(const mesh *m, uint32_t tri, float c[3]) {
  int mat = m->obj.tri_material ? m->obj.tri_material[tri] : -1;
  const obj_material *q = mat >= 0 ? &m->obj.materials[mat] : NULL;
  int k, mirror = q && q->kd[0] + q->kd[1] + q->kd[2] == 0;
  for (k = 0; k < 3; k++) c[k] = !q ? 0.7f : mirror ? 0.5f * q->ks[k] : q->kd[k];
}

/* One shadow ray per hit towards the sun, traced as one packet; colour =
   albedo * (sky fill + sun * visibility * cos). Misses see the sky. */
static void shade(void *user, const arpr_shade_batch *b) {
  const app *a = (const app *)user;
  const arpr_packet *h = b->hits;
  arpr_packet *s = &a->shadow[b->thread];
  float lit[ARPR_PACKET_MAX];
  int i, k;
  s->count = b->count;
  for (i = 0; i < b->count; i++) {
    float d[3] = { h->dx[i], h->dy[i], h->dz[i] }, n[3], o[3] = { 0, 0, 0 };
    lit[i] = 0;
    arpr_packet_set_ray(s, i, o, a->sun, 0, -1); /* tmin > tmax: skipped */
    if (h->tri[i] == ARPR_NO_HIT) continue;
    world_normal(a, h->inst[i], h->tri[i], d, n);
    lit[i] = n[0] * a->sun[0] + n[1] * a->sun[1] + n[2] * a->sun[2];
    if (lit[i] <= 0) { lit[i] = 0; continue; }
    if (arpr_instance_hit_origin(&a->placed[h->inst[i]], h->tri[i], h->u[i], h->v[i], a->sun, o) == ARPR_OK)
      arpr_packet_set_ray(s, i, o, a->sun, 0, INFINITY);
  }
  if (arpr_tracer_occluded(b->tracer, b->scene, s, b->mode, b->options, b->stats) != ARPR_OK) memset(s->occluded, 0, sizeof s->occluded);
  for (i = 0; i < b->count; i++) {
    float c[3];
    if (h->tri[i] == ARPR_NO_HIT) {
      for (k = 0; k < 3; k++) b->rgb[3 * i + k] = k == 2 ? 0.9f : 0.7f;
      continue;
    }
    albedo(a->of[h->inst[i]], h->tri[i], c);
    for (k = 0; k < 3; k++)
      b->rgb[3 * i + k] = c[k] * (0.25f + 1.1f * (s->occluded[i] ? 0.0f : lit[i]));
  }
}

/* ---- main ------------------------------------------------------------------------ */

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int usage(FILE *f, int rc) {
  fprintf(f, "usage: instances [--env FILE.obj] [--prop FILE.obj] [--mover FILE.obj]\n"
             "  [--frames N] [--res WxH] [--threads N] [--mode NAME] [--out PREFIX]\n"
             "defaults: scenes/atrium.obj scenes/plant.obj scenes/ball.obj, 4 frames, 480x320,\n"
             "  2 threads, mode auto, PREFIX build/instances (writes PREFIX_00.png ...)\n");
  return rc;
}

typedef struct args { const char *env, *prop, *mover, *out; int frames, threads; arpr_mode mode; } args;

static int parse_args(int argc, char **argv, args *g, app *a) {
  int i;
  for (i = 1; i < argc; i++) {
    const char *k = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(k, "--help")) return usage(stdout, 0) - 1;
    if (!v) { fprintf(stderr, "instances: %s needs a value (see --help)\n", k); return 2; }
    i++;
    if (!strcmp(k, "--env")) g->env = v;
    else if (!strcmp(k, "--prop")) g->prop = v;
    else if (!strcmp(k, "--mover")) g->mover = v;
    else if (!strcmp(k, "--out")) g->out = v;
    else if (!strcmp(k, "--mode") && arpr_mode_parse(v, &g->mode) == ARPR_OK) continue;
    else if (!strcmp(k, "--frames") && sscanf(v, "%d", &g->frames) == 1 && g->frames >= 1 && g->frames <= 100) continue;
    else if (!strcmp(k, "--threads") && sscanf(v, "%d", &g->threads) == 1 && g->threads >= 1 && g->threads <= 64) continue;
    else if (!strcmp(k, "--res") && sscanf(v, "%dx%d", &a->width, &a->height) == 2 && a->width >= 1 &&
             a->height >= 1 && a->width <= 8192 && a->height <= 8192) continue;
    else { fprintf(stderr, "instances: bad option or value '%s %s' (see --help)\n", k, v); return 2; }
  }
  return 0;
}

static int render_frames(app *a, const args *g) {
  float *img = (float *)malloc((size_t)a->width * a->height * 3 * sizeof(float));
  unsigned char *rgb = (unsigned char *)malloc((size_t)a->width * a->height * 3);
  uint32_t mover = a->count - 1;
  arpr_render_desc d;
  int f, rc = 0;
  if (!img || !rgb) { fprintf(stderr, "instances: out of memory\n"); rc = 1; }
  for (f = 0; f < g->frames && !rc; f++) {
    char path[4096];
    double t0, t1, t2, t3;
    arpr_status st;
    animate(a, f, g->frames, mover);
    t0 = now();
    st = arpr_scene_refit(a->mover.scene, a->mover.obj.positions);
    t1 = now();
    if (st == ARPR_OK) st = arpr_scene_update_instances(a->world, a->placed, a->count);
    t2 = now();
    memset(&d, 0, sizeof d);
    d.scene = a->world; d.width = a->width; d.height = a->height; d.samples = 1;
    d.mode = g->mode; d.threads = g->threads; d.camera = camera; d.shade = shade;
    d.user = a; d.image = img;
    if (st == ARPR_OK) st = arpr_render(&d);
    t3 = now();
    if (st != ARPR_OK) { fprintf(stderr, "instances: frame %d: %s\n", f, arpr_status_string(st)); rc = 1; break; }
    snprintf(path, sizeof path, "%s_%02d.png", g->out, f);
    png_from_float(img, a->width, a->height, rgb);
    if (png_write(path, a->width, a->height, rgb)) { fprintf(stderr, "instances: cannot write %s\n", path); rc = 1; break; }
    printf("frame %d: refit %.2f ms, update instances %.3f ms, render %.1f ms -> %s\n", f, 1e3 * (t1 - t0),
           1e3 * (t2 - t1), 1e3 * (t3 - t2), path);
  }
  free(img);
  free(rgb);
  return rc;
}

int main(int argc, char **argv) {
  static app a;
  args g = { "scenes/atrium.obj", "scenes/plant.obj", "scenes/ball.obj", "build/instances", 4, 2, ARPR_MODE_AUTO };
  arpr_status st;
  int rc, i;
  float cam[7] = { -11.3f, 1.7f, -3.2f, 6, 2.6f, 1.2f, 64 };
  a.width = 480; a.height = 320;
  if ((rc = parse_args(argc, argv, &g, &a)) != 0) return rc < 0 ? 0 : rc;
  if (load_mesh(&a.env, g.env, 0) || load_mesh(&a.prop, g.prop, 0) || load_mesh(&a.mover, g.mover, 1)) return 1;
  if (a.env.obj.has_camera) memcpy(cam, a.env.obj.camera, sizeof cam);
  setup_camera(&a, cam);
  a.sun[0] = 0.35f; a.sun[1] = 0.85f; a.sun[2] = 0.4f;
  normalize(a.sun);
  place(&a, &a.env, MASK_ENV, 0, 0, 0, 0, 1);
  for (i = 0; i < 6; i++) /* plants along the arcades, turned and scaled */
    place(&a, &a.prop, MASK_PROP, -7.5f + 3.0f * i, 0, i & 1 ? 4.6f : -4.6f, 0.7f * (float)i, 0.9f + 0.15f * (float)(i % 3));
  place(&a, &a.mover, MASK_MOVER, 0, 0, 0, 0, 1);
  a.shadow = (arpr_packet *)malloc(sizeof(arpr_packet) * (size_t)g.threads);
  st = a.shadow ? arpr_scene_create_instances(&a.world, a.placed, a.count, NULL) : ARPR_ERR_OUT_OF_MEMORY;
  if (st != ARPR_OK) { fprintf(stderr, "instances: arpr_scene_create_instances: %s\n", arpr_status_string(st)); rc = 1; }
  else rc = render_frames(&a, &g);
  arpr_scene_destroy(a.world);
  free(a.shadow);
  free_mesh(&a.env); free_mesh(&a.prop); free_mesh(&a.mover);
  return rc;
}
