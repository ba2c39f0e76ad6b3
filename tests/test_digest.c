/* tests/test_digest.c - "runner --digest FILE" writes hashes of results on
   scenes and rays built from small integers only (so the inputs are the same
   bits whatever the compiler and flags); tests/run.sh checks that every
   configuration (SSE, scalar, sanitizers, clang AVX2+FMA+fp-contract=fast,
   stats) writes the same file. */
#include "util.h"

typedef struct fnv { uint64_t h; } fnv;
uint64_t whitebox_xform_digest(void); /* tests/test_whitebox.c */
static void fnv_add(fnv *f, const void *p, size_t n) {
  const unsigned char *b = (const unsigned char *)p;
  size_t i;
  for (i = 0; i < n; i++) f->h = (f->h ^ b[i]) * 0x100000001B3ull;
}

static void int_scene(tmesh *m, rng *r, int n) {
  int i, k;
  float lo[3] = { -8, -8, -8 }, hi[3] = { 8, 8, 8 };
  for (i = 0; i < n; i++) {
    uint32_t v[3];
    int c[3];
    for (k = 0; k < 3; k++) c[k] = rng_int(r, 129) - 64;
    for (k = 0; k < 3; k++) { /* one rng call per statement: argument order is unspecified */
      int x = c[0] + rng_int(r, 9) - 4, y, z;
      y = c[1] + rng_int(r, 9) - 4;
      z = c[2] + rng_int(r, 9) - 4;
      v[k] = tm_vert(m, (float)x, (float)y, (float)z);
    }
    tm_tri(m, v[0], v[1], v[2]);
  }
  gen_box(m, lo, hi, 4);
  gen_grid(m, 6, 6, 20, r);
}

static void int_rays(arpr_packet *p, rng *r, int kind) {
  int i, k;
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    float o[3], d[3], tmin = 0, tmax = INFINITY;
    for (k = 0; k < 3; k++) {
      o[k] = kind == 0 ? (float)(k == 2 ? 90 : 3) : (float)(rng_int(r, 161) - 80);
      d[k] = kind == 0 ? (float)(k == 2 ? -16 : (k ? i / 16 : i % 16) - 8) : (float)(rng_int(r, 33) - 16);
      if (kind == 2 && rng_int(r, 3) == 0) d[k] = rng_int(r, 2) ? 0.0f : -0.0f;
    }
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[2] = 1;
    if (kind == 1 && rng_int(r, 2)) tmax = (float)rng_int(r, 64) * 0.25f;
    if (kind == 1 && rng_int(r, 3) == 0) tmin = (float)rng_int(r, 16) * 0.125f;
    pk_ray(p, i, o, d, tmin, tmax);
  }
}

typedef struct dctx { int w, h; } dctx;
static void d_camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  dctx *c = (dctx *)user;
  (void)sample;
  o[0] = 1; o[1] = 2; o[2] = 90;
  d[0] = (float)(x - c->w / 2) + (float)(seed & 63) * (1.0f / 64);
  d[1] = (float)(c->h / 2 - y) + (float)((seed >> 6) & 63) * (1.0f / 64);
  d[2] = -64;
}
static void d_shade(void *user, const arpr_shade_batch *b) {
  int i;
  (void)user;
  for (i = 0; i < b->count; i++) {
    const arpr_packet *h = b->hits;
    b->rgb[3 * i] = h->tri[i] == ARPR_NO_HIT ? 0.25f : h->u[i];
    b->rgb[3 * i + 1] = h->tri[i] == ARPR_NO_HIT ? 0.5f : h->v[i];
    b->rgb[3 * i + 2] = h->tri[i] == ARPR_NO_HIT ? 0.75f : (float)(h->tri[i] % 7) * 0.125f;
  }
}

/* Instances of an integer scene under fixed rotations, scales, a mirror and
   large translations (the object-space ray and hit origins must not depend
   on -ffp-contract/-mfma): every mode and the reference, hits with front
   and inst, and arpr_instance_hit_origin of each hit. */
static void digest_instances(fnv *f, rng *r, arpr_packet *p, arpr_packet *g) {
  static const float M[4][12] = {
    { 0.8253356f, 0, 0.5646425f, 3.0e6f, 0, 1, 0, -2.0e6f, -0.5646425f, 0, 0.8253356f, 1.0e6f },
    { 1.5f, 0.25f, 0, 7.125f, -0.25f, 1.5f, 0, 0.5f, 0, 0, 1.75f, -3 },
    { -1, 0, 0, 40, 0, 1, 0, 0, 0, 0, 1, 0 },
    { 0.6f, -0.8f, 0, -17, 0.8f, 0.6f, 0, 9, 0, 0, 1, 123456.5f } };
  tmesh m = { 0 };
  arpr_scene *s = NULL, *w = NULL;
  arpr_instance in[4];
  int j, it, mi, i;
  int_scene(&m, r, 2000);
  if (arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, NULL) != ARPR_OK) { printf("digest: no scene\n"); return; }
  for (j = 0; j < 4; j++) {
    in[j].scene = s;
    memcpy(in[j].transform, M[j], sizeof M[j]);
    in[j].mask = 1u << j;
    in[j].id = 10 + (uint32_t)j;
  }
  for (j = 0; j < 4; j++) {
    if (arpr_scene_create_instances(&w, in + j, 1, NULL) != ARPR_OK) { printf("digest: no instance scene\n"); break; }
    for (it = 0; it < 6; it++) {
      int_rays(p, r, it % 3);
      for (i = 0; i < p->count; i++) { /* moved to the instance: exact sums of integers */
        p->ox[i] += M[j][3];
        p->oy[i] += M[j][7];
        p->oz[i] += M[j][11];
      }
      for (mi = 0; mi < 6; mi++) {
        *g = *p;
        if (mi == 5) arpr_intersect_reference(w, g); else arpr_intersect(w, g, all_modes[mi], NULL);
        for (i = 0; i < g->count; i++) {
          fnv_add(f, &g->tri[i], 4);
          fnv_add(f, &g->tmax[i], 4);
          if (g->tri[i] == ARPR_NO_HIT) continue;
          fnv_add(f, &g->u[i], 4); fnv_add(f, &g->v[i], 4); fnv_add(f, &g->inst[i], 4); fnv_add(f, &g->front[i], 1);
          if (mi == 0) {
            float d[3] = { -g->dx[i], -g->dy[i], -g->dz[i] }, o[3];
            if (arpr_instance_hit_origin(&in[j], g->tri[i], g->u[i], g->v[i], d, o) == ARPR_OK) fnv_add(f, o, sizeof o);
          }
        }
      }
    }
    arpr_scene_destroy(w);
    w = NULL;
  }
  arpr_scene_destroy(s);
  tm_free(&m);
}

int digest_write(const char *path) {
  fnv fi = { 1469598103934665603ull }, fo = fi, ff = fi, fr = fi, fn = fi;
  rng r = { 7001 };
  int v, it, mi, i, k;
  arpr_packet *p = pk_new(), *g = pk_new();
  FILE *f;
  for (v = 0; v < 2; v++) {
    tmesh m = { 0 };
    arpr_scene_options o;
    arpr_scene *s = NULL;
    memset(&o, 0, sizeof o);
    o.triangle_test = v ? ARPR_TRIANGLE_MOLLER : ARPR_TRIANGLE_WATERTIGHT;
    int_scene(&m, &r, 3000);
    if (arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o) != ARPR_OK) { printf("digest: no scene\n"); return 1; }
    for (it = 0; it < 24; it++) {
      int_rays(p, &r, it % 3);
      for (mi = 0; mi < 6; mi++) {
        *g = *p;
        if (mi == 5) arpr_intersect_reference(s, g); else arpr_intersect(s, g, all_modes[mi], NULL);
        for (i = 0; i < g->count; i++) {
          fnv_add(&fi, &g->tri[i], 4);
          fnv_add(&fi, &g->tmax[i], 4);
          if (g->tri[i] != ARPR_NO_HIT) { fnv_add(&fi, &g->u[i], 4); fnv_add(&fi, &g->v[i], 4); }
        }
        *g = *p;
        if (mi == 5) arpr_occluded_reference(s, g); else arpr_occluded(s, g, all_modes[mi], NULL);
        for (i = 0; i < g->count; i++) fnv_add(&fo, &g->occluded[i], 1);
      }
    }
    if (v == 0) {
      static float img[48 * 40 * 3];
      dctx c = { 48, 40 };
      arpr_render_desc d;
      memset(&d, 0, sizeof d);
      d.scene = s; d.width = 48; d.height = 40; d.samples = 3; d.mode = ARPR_MODE_ADAPTIVE; d.threads = 2;
      d.seed = 99; d.camera = d_camera; d.shade = d_shade; d.user = &c; d.image = img;
      if (arpr_render(&d) != ARPR_OK) printf("digest: render failed\n");
      fnv_add(&fr, img, sizeof img);
    }
    arpr_scene_destroy(s);
    tm_free(&m);
  }
  for (i = 0; i < 4000; i++) {
    float q[3], n[3], out[3];
    for (k = 0; k < 3; k++) {
      int mant = rng_int(&r, 2001) - 1000, ex = rng_int(&r, 24);
      q[k] = (float)mant * (1.0f / 1024) * (float)(1 << ex);
      n[k] = (float)(rng_int(&r, 21) - 10);
    }
    arpr_offset_origin(q, n, out);
    fnv_add(&ff, out, sizeof out);
  }
  digest_instances(&fn, &r, p, g);
  { uint64_t x = whitebox_xform_digest(); fnv_add(&fn, &x, sizeof x); }
  free(p); free(g);
  f = fopen(path, "w");
  if (!f) return 1;
  fprintf(f, "intersect %016llx occluded %016llx offset %016llx render %016llx instances %016llx\n",
          (unsigned long long)fi.h, (unsigned long long)fo.h, (unsigned long long)ff.h, (unsigned long long)fr.h,
          (unsigned long long)fn.h);
  fclose(f);
  return 0;
}
