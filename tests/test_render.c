/* tests/test_render.c - the rendering driver (arpr_render) and
   arpr_offset_origin. */
#include "util.h"

typedef struct rctx {
  int w, h, samples, threads, mode_colour, secondary;
  uint32_t seed;
  int record;          /* record every camera call (one writer per entry) */
  int *cam_calls;
  uint32_t *cam_seed;
  float *cam_od;       /* 6 floats per pixel sample */
  int bad[64], batches[64];
  int progress_calls, progress_last, progress_total, progress_back;
} rctx;

static void camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  rctx *c = (rctx *)user;
  o[0] = 0.5f; o[1] = 0.25f; o[2] = 20;
  d[0] = (float)x + (float)(seed & 255) * (1.0f / 256) - 0.5f * (float)c->w;
  d[1] = 0.5f * (float)c->h - (float)y - (float)((seed >> 8) & 255) * (1.0f / 256);
  d[2] = -1.5f * (float)c->w;
  if (c->record && x >= 0 && y >= 0 && x < c->w && y < c->h && sample >= 0 && sample < c->samples) {
    size_t e = ((size_t)y * (size_t)c->w + (size_t)x) * (size_t)c->samples + (size_t)sample;
    c->cam_calls[e]++;
    c->cam_seed[e] = seed;
    memcpy(c->cam_od + 6 * e, o, 3 * sizeof(float));
    memcpy(c->cam_od + 6 * e + 3, d, 3 * sizeof(float));
  }
}

static void shade(void *user, const arpr_shade_batch *b) {
  rctx *c = (rctx *)user;
  int i, t = b->thread >= 0 && b->thread < 64 ? b->thread : 0;
  arpr_packet *sp = pk_new(), *ref = pk_new();
  c->batches[t]++;
  if (b->thread < 0 || b->thread >= (c->threads > 1 ? c->threads : 1)) c->bad[t]++;
  if (b->count < 1 || b->count > ARPR_PACKET_MAX || !b->hits || b->hits->count != b->count ||
      b->sample < 0 || b->sample >= c->samples || !b->scene || b->mode != (arpr_mode)c->mode_colour / 8) {
    c->bad[t]++;
    free(sp); free(ref);
    return;
  }
  *ref = *b->hits;
  for (i = 0; i < b->count; i++) ref->tmax[i] = INFINITY;
  arpr_intersect_reference(b->scene, ref);
  sp->count = b->count;
  for (i = 0; i < b->count; i++) {
    const arpr_packet *h = b->hits;
    int x = b->x[i], y = b->y[i];
    float lo[3] = { 3, 9, 15 }, q[3], d[3];
    if (x < 0 || y < 0 || x >= c->w || y >= c->h || b->seed[i] != arpr_pixel_seed(c->seed, x, y, b->sample)) {
      c->bad[t]++;
      continue;
    }
    if (h->tri[i] != ref->tri[i] || (h->tri[i] != ARPR_NO_HIT && !same_f(h->tmax[i], ref->tmax[i]))) c->bad[t]++;
    if (c->record) {
      size_t e = ((size_t)y * (size_t)c->w + (size_t)x) * (size_t)c->samples + (size_t)b->sample;
      const float *od = c->cam_od + 6 * e;
      if (!same_f(h->ox[i], od[0]) || !same_f(h->oy[i], od[1]) || !same_f(h->oz[i], od[2]) ||
          !same_f(h->dx[i], od[3]) || !same_f(h->dy[i], od[4]) || !same_f(h->dz[i], od[5]))
        c->bad[t]++;
    }
    if (h->tri[i] == ARPR_NO_HIT) { q[0] = q[1] = q[2] = 0; d[0] = 0; d[1] = 0; d[2] = 1; }
    else {
      q[0] = h->ox[i] + h->tmax[i] * h->dx[i];
      q[1] = h->oy[i] + h->tmax[i] * h->dy[i];
      q[2] = h->oz[i] + h->tmax[i] * h->dz[i];
      d[0] = lo[0] - q[0]; d[1] = lo[1] - q[1]; d[2] = lo[2] - q[2];
    }
    pk_ray(sp, i, q, d, 1e-3f, 1);
    if (c->mode_colour % 8 == 1) {
      b->rgb[3 * i] = (float)x; b->rgb[3 * i + 1] = (float)y; b->rgb[3 * i + 2] = (float)b->sample;
    } else if (h->tri[i] == ARPR_NO_HIT) {
      b->rgb[3 * i] = 0.125f; b->rgb[3 * i + 1] = 0.25f; b->rgb[3 * i + 2] = (float)(b->seed[i] & 15) * 0.0625f;
    } else {
      b->rgb[3 * i] = h->u[i]; b->rgb[3 * i + 1] = h->v[i]; b->rgb[3 * i + 2] = (float)(h->tri[i] % 7) * 0.125f;
    }
  }
  if (c->secondary && sp->count > 0) {
    arpr_status st = b->options ? arpr_occluded_ex(b->scene, sp, b->mode, b->options, b->stats)
                                : arpr_occluded(b->scene, sp, b->mode, b->stats);
    if (st != ARPR_OK) c->bad[t]++;
    if (c->mode_colour % 8 != 1)
      for (i = 0; i < b->count; i++)
        if (sp->occluded[i]) b->rgb[3 * i] *= 0.5f, b->rgb[3 * i + 1] *= 0.5f, b->rgb[3 * i + 2] *= 0.5f;
  }
  free(sp); free(ref);
}

static void progress(void *user, int done, int total) {
  rctx *c = (rctx *)user;
  c->progress_calls++;
  if (done < c->progress_last) c->progress_back++;
  c->progress_last = done;
  c->progress_total = total;
}

static tmesh render_mesh(void) {
  tmesh m = { 0 };
  rng r = { 4001 };
  float lo[3] = { -6, -6, -8 }, hi[3] = { 6, 6, -2 };
  gen_box(&m, lo, hi, 2);
  gen_sphere(&m, 0, 0, -4, 2, 16, 8);
  gen_soup(&m, &r, 200, -5, 5, 0.4f);
  return m;
}

static arpr_status render(const arpr_scene *s, rctx *c, int w, int h, int samples, int mode, int threads,
                          uint32_t seed, float *img, arpr_stats *st) {
  arpr_render_desc d;
  int i;
  memset(&d, 0, sizeof d);
  c->w = w; c->h = h; c->samples = samples; c->threads = threads; c->seed = seed;
  c->mode_colour = mode * 8 + c->mode_colour % 8;
  for (i = 0; i < 64; i++) c->bad[i] = c->batches[i] = 0;
  c->progress_calls = c->progress_last = c->progress_total = c->progress_back = 0;
  d.scene = s; d.width = w; d.height = h; d.samples = samples; d.mode = (arpr_mode)mode;
  d.threads = threads; d.seed = seed; d.camera = camera; d.shade = shade; d.user = c;
  d.image = img; d.stats = st; d.progress = progress;
  return arpr_render(&d);
}

static int bad_total(const rctx *c) {
  int i, n = 0;
  for (i = 0; i < 64; i++) n += c->bad[i];
  return n;
}

void test_render_deterministic(void) {
  tmesh m = render_mesh();
  arpr_scene *s = tm_scene(&m, NULL);
  int w = 45, h = 37, mi, th, n = w * h * 3;
  float *base = (float *)calloc((size_t)n, sizeof(float)), *img = (float *)calloc((size_t)n, sizeof(float));
  rctx c;
  memset(&c, 0, sizeof c);
  c.secondary = 1;
  if (!s) goto done;
  CHECK(render(s, &c, w, h, 2, ARPR_MODE_SINGLE, 1, 77, base, NULL) == ARPR_OK);
  CHECKF(bad_total(&c) == 0, "%d bad batch entries", bad_total(&c));
  {
    int lit = 0, i;
    for (i = 0; i < n; i++) lit += base[i] != base[0];
    CHECKF(lit > n / 4, "the test image is nearly constant");
  }
  for (mi = 0; mi < 6; mi++) /* the five of all_modes, then AUTO */
    for (th = 0; th <= 3; th++) {
      arpr_mode mode = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
      memset(img, 0xFF, sizeof(float) * (size_t)n);
      CHECK(render(s, &c, w, h, 2, mode, th, 77, img, NULL) == ARPR_OK);
      CHECKF(memcmp(img, base, sizeof(float) * (size_t)n) == 0, "image differs: mode %s threads %d",
             arpr_mode_name(mode), th);
      CHECKF(bad_total(&c) == 0, "mode %s threads %d: %d bad batch entries", arpr_mode_name(mode), th,
             bad_total(&c));
      if (th == 3) { /* the other threads got tiles: on a loaded machine thread 0 may take all
                        nine before they start, so up to 20 tries */
        int tries = 0;
        while (c.batches[1] + c.batches[2] == 0 && tries++ < 20)
          CHECK(render(s, &c, w, h, 2, mode, th, 77, img, NULL) == ARPR_OK);
        CHECKF(c.batches[1] + c.batches[2] > 0, "threads 3: every tile on thread 0, 21 times");
      }
    }
  CHECK(render(s, &c, w, h, 2, ARPR_MODE_ADAPTIVE, 2, 78, img, NULL) == ARPR_OK);
  CHECKF(memcmp(img, base, sizeof(float) * (size_t)n) != 0, "the render seed changes nothing");
  arpr_scene_destroy(s);
done:
  free(base); free(img);
  tm_free(&m);
}

void test_render_seeds_coverage(void) {
  tmesh m = render_mesh();
  arpr_scene *s = tm_scene(&m, NULL);
  int w = 37, h = 21, S = 3, n = w * h * S, e, dup = 0, same = 0, i;
  float *img = (float *)calloc((size_t)w * (size_t)h * 3, sizeof(float));
  rctx c;
  memset(&c, 0, sizeof c);
  c.record = 1;
  c.cam_calls = (int *)calloc((size_t)n, sizeof(int));
  c.cam_seed = (uint32_t *)calloc((size_t)n, sizeof(uint32_t));
  c.cam_od = (float *)calloc((size_t)n * 6, sizeof(float));
  if (!s) goto done;
  CHECK(render(s, &c, w, h, S, ARPR_MODE_ADAPTIVE, 1, 12345, img, NULL) == ARPR_OK);
  CHECKF(bad_total(&c) == 0, "%d bad batch entries", bad_total(&c));
  for (e = 0; e < n; e++) {
    int x = e / S % w, y = e / S / w, smp = e % S;
    CHECKF(c.cam_calls[e] == 1, "camera called %d times for pixel (%d,%d) sample %d", c.cam_calls[e], x, y, smp);
    CHECKF(c.cam_seed[e] == arpr_pixel_seed(12345, x, y, smp), "seed of (%d,%d,%d)", x, y, smp);
  }
  CHECKF(c.progress_total == ((w + 15) / 16) * ((h + 15) / 16) && c.progress_last == c.progress_total &&
             c.progress_back == 0 && c.progress_calls >= 1,
         "progress: %d calls, last %d of %d, %d backwards", c.progress_calls, c.progress_last, c.progress_total,
         c.progress_back);
  for (i = 0; i < 64; i++) CHECKF(i == 0 || c.batches[i] == 0, "threads 1 used thread %d", i);
  CHECKF(c.batches[0] >= ((w + 15) / 16) * ((h + 15) / 16) * S, "%d batches", c.batches[0]);
  /* seeds: deterministic, well spread, depend on every input */
  for (e = 0; e < n; e++) {
    uint32_t a = c.cam_seed[e];
    int j;
    for (j = 0; j < e; j++) dup += c.cam_seed[j] == a;
    same += arpr_pixel_seed(54321, e / S % w, e / S / w, e % S) == a;
    CHECK(arpr_pixel_seed(12345, e / S % w, e / S / w, e % S) == a);
  }
  CHECKF(dup <= 2, "%d equal seeds among %d pixel samples", dup, n);
  CHECKF(same <= 2, "%d seeds do not depend on the render seed", same);
  CHECK(arpr_pixel_seed(1, 0, 0, 0) != arpr_pixel_seed(1, 1, 0, 0));
  CHECK(arpr_pixel_seed(1, 0, 0, 0) != arpr_pixel_seed(1, 0, 1, 0));
  CHECK(arpr_pixel_seed(1, 0, 0, 0) != arpr_pixel_seed(1, 0, 0, 1));
  CHECK(arpr_pixel_seed(1, 1, 0, 0) != arpr_pixel_seed(1, 0, 1, 0));
  arpr_scene_destroy(s);
done:
  free(img); free(c.cam_calls); free(c.cam_seed); free(c.cam_od);
  tm_free(&m);
}

void test_render_average(void) {
  tmesh m = render_mesh();
  arpr_scene *s = tm_scene(&m, NULL);
  int S, w = 33, h = 18, x, y, th;
  float *img = (float *)calloc((size_t)w * (size_t)h * 3, sizeof(float));
  rctx c;
  memset(&c, 0, sizeof c);
  c.mode_colour = 1;
  if (!s) goto done;
  for (S = 1; S <= 5; S++)
    for (th = 1; th <= 2; th++) {
      float want_s = (float)(S - 1) * 0.5f;
      CHECK(render(s, &c, w, h, S, ARPR_MODE_PACKET, th, 9, img, NULL) == ARPR_OK);
      CHECK(bad_total(&c) == 0);
      for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
          const float *p = img + 3 * (y * w + x);
          CHECKF(fabsf(p[0] - (float)x) <= 1e-5f * (float)x && fabsf(p[1] - (float)y) <= 1e-5f * (float)y &&
                     fabsf(p[2] - want_s) <= 1e-5f,
                 "samples %d pixel (%d,%d): (%g,%g,%g) want (%d,%d,%g)", S, x, y, p[0], p[1], p[2], x, y, want_s);
        }
    }
  arpr_scene_destroy(s);
done:
  free(img);
  tm_free(&m);
}

static int cam_called;
static void count_camera(void *user, int x, int y, int sample, uint32_t seed, float o[3], float d[3]) {
  (void)user; (void)x; (void)y; (void)sample; (void)seed;
  cam_called++;
  o[0] = o[1] = o[2] = 0; d[0] = d[1] = 0; d[2] = 1;
}
static void null_shade(void *user, const arpr_shade_batch *b) { (void)user; (void)b; }

void test_render_invalid_desc(void) {
  tmesh m = render_mesh();
  arpr_scene *s = tm_scene(&m, NULL);
  float img[16 * 16 * 3];
  int v;
  CHECK(arpr_render(NULL) == ARPR_ERR_NULL);
  for (v = 0; v < 12; v++) {
    arpr_render_desc d;
    arpr_status st;
    memset(&d, 0, sizeof d);
    d.scene = s; d.width = 16; d.height = 16; d.samples = 1; d.camera = count_camera; d.shade = null_shade;
    d.image = img; d.threads = 1;
    switch (v) {
    case 0: d.scene = NULL; break;
    case 1: d.camera = NULL; break;
    case 2: d.shade = NULL; break;
    case 3: d.image = NULL; break;
    case 4: d.width = 0; break;
    case 5: d.height = 0; break;
    case 6: d.width = -16; break;
    case 7: d.height = -1; break;
    case 8: d.samples = 0; break;
    case 9: d.samples = -3; break;
    case 10: d.mode = (arpr_mode)99; break;
    case 11: d.mode = (arpr_mode)-1; break;
    }
    cam_called = 0;
    st = arpr_render(&d);
    CHECKF(st != ARPR_OK, "invalid desc %d accepted", v);
    CHECKF(v > 3 || st == ARPR_ERR_NULL, "desc %d with a NULL pointer: %s", v, arpr_status_string(st));
    CHECKF(v < 10 || st == ARPR_ERR_BAD_MODE, "desc %d with a bad mode: %s", v, arpr_status_string(st));
    CHECKF(cam_called == 0, "desc %d: camera called %d times", v, cam_called);
  }
  {
    arpr_render_desc d;
    memset(&d, 0, sizeof d);
    d.scene = s; d.width = 16; d.height = 16; d.samples = 1; d.camera = count_camera; d.shade = null_shade;
    d.image = img;
    cam_called = 0;
    CHECK(s == NULL || arpr_render(&d) == ARPR_OK);
    CHECK(s == NULL || cam_called == 256);
  }
  arpr_scene_destroy(s);
  tm_free(&m);
}

void test_render_stats(void) {
  tmesh m = render_mesh();
  arpr_scene *s = tm_scene(&m, NULL);
  float *img = (float *)calloc(40 * 40 * 3, sizeof(float));
  arpr_stats a, b;
  rctx c;
  memset(&c, 0, sizeof c);
  c.secondary = 1;
  if (!arpr_stats_enabled()) { free(img); arpr_scene_destroy(s); tm_free(&m); SKIP("needs ARPR_STATS"); }
  if (!s) goto done;
  memset(&a, 0, sizeof a);
  memset(&b, 0, sizeof b);
  CHECK(render(s, &c, 40, 40, 2, ARPR_MODE_ADAPTIVE, 1, 5, img, &a) == ARPR_OK);
  CHECK(render(s, &c, 40, 40, 2, ARPR_MODE_ADAPTIVE, 3, 5, img, &b) == ARPR_OK);
  CHECKF(a.rays == 40 * 40 * 2 * 2, "render traced %llu rays", (unsigned long long)a.rays);
  CHECKF(memcmp(&a, &b, sizeof a) == 0, "stats differ between 1 and 3 threads (rays %llu vs %llu)",
         (unsigned long long)a.rays, (unsigned long long)b.rays);
  arpr_scene_destroy(s);
done:
  free(img);
  tm_free(&m);
}

/* ---- arpr_offset_origin ---- */
static void cross(const float a[3], const float b[3], float c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1]; c[1] = a[2] * b[0] - a[0] * b[2]; c[2] = a[0] * b[1] - a[1] * b[0];
}

void test_offset_origin(void) {
  rng r = { 4002 };
  int e, tr, it, k, rehits = 0, total = 0, wrong_side = 0, too_far = 0, alias_bad = 0;
  arpr_packet *p = pk_new(), *q = pk_new();
  for (e = -4; e <= 5; e++)
    for (tr = 0; tr < 3; tr++) {
      float scale = powf(10.0f, (float)e), off = tr == 0 ? 0 : tr == 1 ? 3 * scale : 1000 * scale;
      tmesh m = { 0 };
      arpr_scene *s;
      int t;
      for (t = 0; t < 2; t++) {
        uint32_t a = tm_vert(&m, off + scale * rng_range(&r, -1, 1), -off + scale * rng_range(&r, -1, 1), off + scale * rng_range(&r, -1, 1));
        uint32_t b = tm_vert(&m, off + scale * rng_range(&r, -1, 1), -off + scale * rng_range(&r, -1, 1), off + scale * rng_range(&r, -1, 1));
        uint32_t c = tm_vert(&m, off + scale * rng_range(&r, -1, 1), -off + scale * rng_range(&r, -1, 1), off + scale * rng_range(&r, -1, 1));
        tm_tri(&m, a, b, c);
      }
      s = tm_scene(&m, NULL);
      if (!s) { tm_free(&m); continue; }
      for (it = 0; it < scaled(4, 2); it++) {
        /* primary rays at triangle 0 from random points */
        const float *v0 = m.p, *v1 = m.p + 3, *v2 = m.p + 6;
        float e1[3], e2[3], n[3];
        int i, mi;
        for (k = 0; k < 3; k++) { e1[k] = v1[k] - v0[k]; e2[k] = v2[k] - v0[k]; }
        cross(e1, e2, n);
        p->count = ARPR_PACKET_MAX;
        for (i = 0; i < p->count; i++) {
          float o[3], d[3], bu = rng_f01(&r), bv = rng_f01(&r) * (1 - bu);
          for (k = 0; k < 3; k++) {
            float tgt = v0[k] + bu * e1[k] + bv * e2[k];
            o[k] = tgt + scale * rng_range(&r, -3, 3);
            d[k] = tgt - o[k];
          }
          pk_ray(p, i, o, d, 0, INFINITY);
        }
        CHECK(arpr_intersect(s, p, ARPR_MODE_ADAPTIVE, NULL) == ARPR_OK);
        q->count = 0;
        for (i = 0; i < p->count; i++) {
          float hp[3], nn[3], out[3], alias[3], d[3], len, side, dd;
          double moved = 0, nl;
          if (p->tri[i] != 0) continue;
          for (k = 0; k < 3; k++)
            hp[k] = (1 - p->u[i] - p->v[i]) * v0[k] + p->u[i] * v1[k] + p->v[i] * v2[k];
          side = n[0] * p->dx[i] + n[1] * p->dy[i] + n[2] * p->dz[i] > 0 ? -1.0f : 1.0f;
          for (k = 0; k < 3; k++) nn[k] = side * n[k];
          arpr_offset_origin(hp, nn, out);
          memcpy(alias, hp, sizeof alias);
          arpr_offset_origin(alias, nn, alias);
          if (memcmp(alias, out, sizeof out)) alias_bad++;
          nl = sqrt((double)nn[0] * nn[0] + (double)nn[1] * nn[1] + (double)nn[2] * nn[2]);
          for (k = 0; k < 3; k++) {
            moved += ((double)out[k] - hp[k]) * nn[k] / nl;
            if (fabs((double)out[k] - hp[k]) > 1e-3 * (fabs(hp[k]) + scale) + 1.0 / 32768) {
              if (too_far++ < 3)
                printf("  scale 1e%d: p[%d] = %a moved to %a (n %g %g %g)\n", e, k, hp[k], out[k], nn[0], nn[1], nn[2]);
            }
          }
          if (moved <= 0) wrong_side++;
          /* leave on the normal's side: reflection-like and random directions */
          do {
            rng_dir(&r, d);
            len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            dd = (d[0] * nn[0] + d[1] * nn[1] + d[2] * nn[2]) / (len * (float)nl);
          } while (dd < 0.02f);
          pk_ray(q, q->count++, out, d, 0, INFINITY);
        }
        if (!q->count) continue;
        for (mi = 0; mi < 6; mi++) {
          arpr_packet *g = pk_new();
          *g = *q;
          if (mi == 5) arpr_intersect_reference(s, g);
          else arpr_intersect(s, g, all_modes[mi], NULL);
          for (i = 0; i < q->count; i++) {
            total++;
            if (g->tri[i] == 0) {
              if (rehits++ < 5) {
                printf("  scale 1e%d offset %g: re-hit own triangle at t %g (%s)\n", e, off, g->tmax[i],
                       mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]));
                print_ray(q, i);
              }
            }
          }
          free(g);
        }
      }
      arpr_scene_destroy(s);
      tm_free(&m);
    }
  CHECKF(total > 1000, "only %d secondary rays", total);
  CHECKF(rehits == 0, "%d of %d offset rays re-hit their own triangle", rehits, total);
  CHECKF(wrong_side == 0, "%d points not moved along the normal", wrong_side);
  CHECKF(too_far == 0, "%d coordinates moved by more than 1e-3 relative", too_far);
  CHECKF(alias_bad == 0, "%d results differ when out aliases p", alias_bad);
  free(p); free(q);
}
