/* tests/util.c - see util.h */
#include "util.h"

const arpr_mode all_modes[5] = { ARPR_MODE_SINGLE, ARPR_MODE_SIMD, ARPR_MODE_PACKET,
                                 ARPR_MODE_ADAPTIVE, ARPR_MODE_EXACT };

uint32_t rng_u32(rng *r) {
  uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return (uint32_t)((z ^ (z >> 31)) >> 32);
}
float rng_f01(rng *r) { return (float)(rng_u32(r) >> 8) * (1.0f / 16777216.0f); }
float rng_range(rng *r, float a, float b) { return a + (b - a) * rng_f01(r); }
int rng_int(rng *r, int n) { return (int)(rng_u32(r) % (uint32_t)n); }
void rng_dir(rng *r, float d[3]) {
  float l;
  do {
    d[0] = rng_range(r, -1, 1); d[1] = rng_range(r, -1, 1); d[2] = rng_range(r, -1, 1);
    l = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  } while (l > 1 || l < 1e-4f);
}
int scaled(int n, int lo) {
  double v = n * t_scale;
  return v < lo ? lo : (int)v;
}

/* ---- meshes ---- */
uint32_t tm_vert(tmesh *m, float x, float y, float z) {
  if (m->nv == m->capv) {
    m->capv = m->capv ? 2 * m->capv : 64;
    m->p = (float *)realloc(m->p, sizeof(float) * 3 * m->capv);
  }
  m->p[3 * m->nv] = x; m->p[3 * m->nv + 1] = y; m->p[3 * m->nv + 2] = z;
  return m->nv++;
}
uint32_t tm_vert_shared(tmesh *m, float x, float y, float z) {
  uint32_t i;
  for (i = 0; i < m->nv; i++)
    if (m->p[3 * i] == x && m->p[3 * i + 1] == y && m->p[3 * i + 2] == z) return i;
  return tm_vert(m, x, y, z);
}
void tm_tri(tmesh *m, uint32_t a, uint32_t b, uint32_t c) {
  if (m->nt == m->capt) {
    m->capt = m->capt ? 2 * m->capt : 64;
    m->ix = (uint32_t *)realloc(m->ix, sizeof(uint32_t) * 3 * m->capt);
  }
  m->ix[3 * m->nt] = a; m->ix[3 * m->nt + 1] = b; m->ix[3 * m->nt + 2] = c;
  m->nt++;
}
void tm_free(tmesh *m) { free(m->p); free(m->ix); memset(m, 0, sizeof *m); }
void tm_bounds(const tmesh *m, float lo[3], float hi[3]) {
  uint32_t i; int k;
  for (k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
  for (i = 0; i < m->nv; i++)
    for (k = 0; k < 3; k++) {
      if (m->p[3 * i + k] < lo[k]) lo[k] = m->p[3 * i + k];
      if (m->p[3 * i + k] > hi[k]) hi[k] = m->p[3 * i + k];
    }
}
void gen_soup(tmesh *m, rng *r, int n, float lo, float hi, float size) {
  int i, k;
  for (i = 0; i < n; i++) {
    float c[3], s = size * (rng_int(r, 8) == 0 ? 8.0f : rng_range(r, 0.05f, 1.0f));
    uint32_t v[3];
    for (k = 0; k < 3; k++) c[k] = rng_range(r, lo, hi);
    for (k = 0; k < 3; k++) { /* one rng call per statement: argument order is unspecified */
      float x = c[0] + s * rng_range(r, -1, 1), y, z;
      y = c[1] + s * rng_range(r, -1, 1);
      z = c[2] + s * rng_range(r, -1, 1);
      v[k] = tm_vert(m, x, y, z);
    }
    tm_tri(m, v[0], v[1], v[2]);
  }
}
/* closed UV sphere: vertices shared, poles single */
void gen_sphere(tmesh *m, float cx, float cy, float cz, float rad, int slices, int stacks) {
  uint32_t base = m->nv, top, bot;
  int i, j;
  top = tm_vert(m, cx, cy + rad, cz);
  for (i = 1; i < stacks; i++)
    for (j = 0; j < slices; j++) {
      double th = 3.14159265358979 * i / stacks, ph = 2 * 3.14159265358979 * j / slices;
      tm_vert(m, cx + (float)(rad * sin(th) * cos(ph)), cy + (float)(rad * cos(th)),
              cz + (float)(rad * sin(th) * sin(ph)));
    }
  bot = tm_vert(m, cx, cy - rad, cz);
#define SV(i, j) (base + 1 + (uint32_t)(((i) - 1) * slices + ((j) % slices)))
  for (j = 0; j < slices; j++) {
    tm_tri(m, top, SV(1, j + 1), SV(1, j));
    tm_tri(m, bot, SV(stacks - 1, j), SV(stacks - 1, j + 1));
  }
  for (i = 1; i + 1 < stacks; i++)
    for (j = 0; j < slices; j++) {
      tm_tri(m, SV(i, j), SV(i, j + 1), SV(i + 1, j + 1));
      tm_tri(m, SV(i, j), SV(i + 1, j + 1), SV(i + 1, j));
    }
#undef SV
}
/* closed box, each face an n x n grid, vertices shared between faces */
void gen_box(tmesh *m, const float lo[3], const float hi[3], int n) {
  int ax, side, i, j;
  for (ax = 0; ax < 3; ax++)
    for (side = 0; side < 2; side++) {
      int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
      uint32_t *id = (uint32_t *)malloc(sizeof(uint32_t) * (size_t)((n + 1) * (n + 1)));
      for (i = 0; i <= n; i++)
        for (j = 0; j <= n; j++) {
          float q[3];
          q[ax] = side ? hi[ax] : lo[ax];
          q[a1] = i == n ? hi[a1] : lo[a1] + (hi[a1] - lo[a1]) * (float)i / (float)n;
          q[a2] = j == n ? hi[a2] : lo[a2] + (hi[a2] - lo[a2]) * (float)j / (float)n;
          id[i * (n + 1) + j] = tm_vert_shared(m, q[0], q[1], q[2]);
        }
      for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
          uint32_t a = id[i * (n + 1) + j], b = id[(i + 1) * (n + 1) + j];
          uint32_t c = id[(i + 1) * (n + 1) + j + 1], d = id[i * (n + 1) + j + 1];
          if (side) { tm_tri(m, a, b, c); tm_tri(m, a, c, d); }
          else { tm_tri(m, a, c, b); tm_tri(m, a, d, c); }
        }
      free(id);
    }
}
/* integer grid nx x ny in the plane z, quads split along a random diagonal */
void gen_grid(tmesh *m, int nx, int ny, float z, rng *r) {
  uint32_t base = m->nv;
  int i, j;
  for (j = 0; j <= ny; j++)
    for (i = 0; i <= nx; i++) tm_vert(m, (float)i, (float)j, z);
  for (j = 0; j < ny; j++)
    for (i = 0; i < nx; i++) {
      uint32_t a = base + (uint32_t)(j * (nx + 1) + i), b = a + 1;
      uint32_t d = a + (uint32_t)(nx + 1), c = d + 1;
      if (rng_int(r, 2)) { tm_tri(m, a, b, c); tm_tri(m, a, c, d); }
      else { tm_tri(m, a, b, d); tm_tri(m, b, c, d); }
    }
}
/* groups of exact duplicates and coplanar overlapping triangles */
void gen_deep(tmesh *m, rng *r) {
  int i, k;
  for (i = -36; i <= 38; i++) {
    float x = ldexpf(1.0f, i), s = 0.05f * x;
    for (k = 0; k < 8; k++) {
      float cx = x + rng_range(r, -2 * s, 2 * s), cy = rng_range(r, -2 * s, 2 * s), cz = rng_range(r, -2 * s, 2 * s);
      uint32_t a = tm_vert(m, cx, cy, cz), b = tm_vert(m, cx + s, cy, cz + 0.3f * s), c = tm_vert(m, cx, cy + s, cz - 0.2f * s);
      tm_tri(m, a, b, c);
    }
  }
}

void gen_dups(tmesh *m, rng *r, int groups, int copies) {
  int g, c, k;
  for (g = 0; g < groups; g++) {
    float v[9];
    uint32_t a, b, d;
    for (k = 0; k < 9; k++) v[k] = (float)rng_int(r, 17) - 8.0f;
    a = tm_vert(m, v[0], v[1], v[2]);
    b = tm_vert(m, v[3], v[4], v[5]);
    d = tm_vert(m, v[6], v[7], v[8]);
    for (c = 0; c < copies; c++) {
      switch (rng_int(r, 4)) {
      case 0: tm_tri(m, a, b, d); break;                 /* same indices */
      case 1: tm_tri(m, tm_vert(m, v[0], v[1], v[2]), tm_vert(m, v[3], v[4], v[5]),
                     tm_vert(m, v[6], v[7], v[8])); break; /* same coordinates */
      case 2: tm_tri(m, b, d, a); break;                 /* rotated */
      default: {                                         /* coplanar, smaller */
        uint32_t e = tm_vert(m, (v[0] + v[3]) * 0.5f, (v[1] + v[4]) * 0.5f, (v[2] + v[5]) * 0.5f);
        tm_tri(m, a, e, d);
      }
      }
    }
  }
}
static arpr_scene_options last_options; /* of the last tm_scene, for minimize */
arpr_scene *tm_scene(const tmesh *m, const arpr_scene_options *opt) {
  arpr_scene *s = NULL;
  if (opt) last_options = *opt; else memset(&last_options, 0, sizeof last_options);
  arpr_status st = arpr_scene_create(&s, m->p, m->nv, m->ix, m->nt, opt);
  CHECKF(st == ARPR_OK && s != NULL, "arpr_scene_create: %s", arpr_status_string(st));
  return st == ARPR_OK ? s : NULL;
}

/* ---- rays ---- */
arpr_packet *pk_new(void) {
  arpr_packet *p = (arpr_packet *)calloc(1, sizeof(arpr_packet));
  return p;
}
void pk_ray(arpr_packet *p, int i, const float o[3], const float d[3], float tmin, float tmax) {
  p->ox[i] = o[0]; p->oy[i] = o[1]; p->oz[i] = o[2];
  p->dx[i] = d[0]; p->dy[i] = d[1]; p->dz[i] = d[2];
  p->tmin[i] = tmin; p->tmax[i] = tmax;
  p->tri[i] = 0xDEADBEEFu; p->u[i] = NAN; p->v[i] = NAN; p->occluded[i] = 0x5A;
}
static void random_point(rng *r, const tmesh *m, float o[3], float grow) {
  float lo[3], hi[3];
  int k;
  tm_bounds(m, lo, hi);
  for (k = 0; k < 3; k++) {
    float e = (hi[k] - lo[k]) * grow + 1e-3f;
    o[k] = rng_range(r, lo[k] - e, hi[k] + e);
  }
}
static void mesh_point(rng *r, const tmesh *m, float q[3]) {
  uint32_t t = (uint32_t)rng_int(r, (int)m->nt), *ix = m->ix + 3 * t;
  int k, which = rng_int(r, 4);
  for (k = 0; k < 3; k++) {
    float a = m->p[3 * ix[0] + k], b = m->p[3 * ix[1] + k], c = m->p[3 * ix[2] + k];
    if (which == 0) q[k] = a;                       /* a vertex */
    else if (which == 1) q[k] = (a + b) * 0.5f;     /* an edge midpoint */
    else q[k] = (a + b + c) * (1.0f / 3.0f);        /* the centroid */
  }
}
static void one_ray(arpr_packet *p, rng *r, int i, int kind, const tmesh *m, int tflags,
                    const float eye[3], const float fwd[3]) {
  float o[3], d[3], lo[3], hi[3], ext, tmin = 0, tmax = INFINITY;
  int k;
  tm_bounds(m, lo, hi);
  ext = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2])) + 1e-3f;
  if (kind == RK_MIXED) kind = rng_int(r, RK_MIXED);
  switch (kind) {
  case RK_PINHOLE: {
    int px = i % 16, py = i / 16 % 16;
    for (k = 0; k < 3; k++) o[k] = eye[k];
    d[0] = fwd[0] + (px - 7.5f) * 0.03f * fwd[2];
    d[1] = fwd[1] + (py - 7.5f) * 0.03f;
    d[2] = fwd[2] - (px - 7.5f) * 0.03f * fwd[0];
    break;
  }
  case RK_OCTANTS:
    random_point(r, m, o, 0.1f);
    rng_dir(r, d);
    d[0] = (i & 1) ? -fabsf(d[0]) : fabsf(d[0]);
    d[1] = (i & 2) ? -fabsf(d[1]) : fabsf(d[1]);
    d[2] = (i & 4) ? -fabsf(d[2]) : fabsf(d[2]);
    break;
  case RK_ZEROS:
    random_point(r, m, o, 0.1f);
    rng_dir(r, d);
    for (k = 0; k < 3; k++) {
      int z = rng_int(r, 3);
      if (z == 1) d[k] = 0.0f;
      if (z == 2) d[k] = -0.0f;
    }
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[rng_int(r, 3)] = rng_int(r, 2) ? 1.0f : -1.0f;
    break;
  case RK_AXIS:
    random_point(r, m, o, 0.2f);
    for (k = 0; k < 3; k++) d[k] = rng_int(r, 2) ? 0.0f : -0.0f;
    d[rng_int(r, 3)] = (rng_int(r, 2) ? 1.0f : -1.0f) * (rng_int(r, 2) ? 1.0f : rng_range(r, 0.01f, 100.0f));
    break;
  case RK_TOWARD: {
    float q[3];
    random_point(r, m, o, 0.5f);
    mesh_point(r, m, q);
    for (k = 0; k < 3; k++) d[k] = q[k] - o[k];
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[2] = 1;
    break;
  }
  default:
    random_point(r, m, o, 0.2f);
    rng_dir(r, d);
    break;
  }
  if ((tflags & 1) && rng_int(r, 2)) tmax = rng_range(r, 0.0f, 2.0f * ext);
  if ((tflags & 2) && rng_int(r, 2)) tmin = rng_range(r, 0.0f, 0.5f * ext);
  if ((tflags & 2) && rng_int(r, 8) == 0) tmin = tmax = rng_range(r, 0.0f, ext); /* tmin == tmax */
  pk_ray(p, i, o, d, tmin, tmax);
}
void pk_fill(arpr_packet *p, rng *r, int n, int kind, const tmesh *m, int tflags) {
  float eye[3], fwd[3], target[3], lo[3], hi[3], l;
  int i, k;
  tm_bounds(m, lo, hi);
  random_point(r, m, eye, 0.3f);
  for (k = 0; k < 3; k++) target[k] = rng_range(r, lo[k], hi[k]);
  for (k = 0; k < 3; k++) fwd[k] = target[k] - eye[k];
  l = sqrtf(fwd[0] * fwd[0] + fwd[1] * fwd[1] + fwd[2] * fwd[2]) + 1e-20f;
  for (k = 0; k < 3; k++) fwd[k] /= l;
  p->count = n;
  for (i = 0; i < n; i++) one_ray(p, r, i, kind, m, tflags, eye, fwd);
}

int same_f(float a, float b) { return memcmp(&a, &b, sizeof a) == 0; }

void print_ray(const arpr_packet *p, int i) {
  printf("    ray %d: o=(%a,%a,%a) d=(%a,%a,%a) tmin=%a tmax=%a\n", i, p->ox[i], p->oy[i],
         p->oz[i], p->dx[i], p->dy[i], p->dz[i], p->tmin[i], p->tmax[i]);
}

void trace_ref(const arpr_scene *s, const arpr_packet *in, arpr_packet *isect, arpr_packet *occ) {
  if (isect) { *isect = *in; CHECK(arpr_intersect_reference(s, isect) == ARPR_OK); }
  if (occ) { *occ = *in; CHECK(arpr_occluded_reference(s, occ) == ARPR_OK); }
}

/* On a mismatch: does it persist with only the triangle(s) involved? Prints
   a self-contained reproduction (vertices, ray, per-mode answers). */
static void minimize(const arpr_scene *s, const arpr_packet *in, int i, uint32_t ta, uint32_t tb) {
  static int shown;
  float v[6][3];
  uint32_t ix[6] = { 0, 1, 2, 3, 4, 5 }, n = 0, k;
  arpr_scene *ms = NULL;
  arpr_packet *p = pk_new();
  int mi;
  if (shown++ >= 4) { free(p); return; }
  if (ta != ARPR_NO_HIT && arpr_scene_get_triangle(s, ta, v[0], v[1], v[2]) == ARPR_OK) n++;
  if (tb != ARPR_NO_HIT && tb != ta && arpr_scene_get_triangle(s, tb, v[3 * n], v[3 * n + 1], v[3 * n + 2]) == ARPR_OK) n++;
  if (n == 0 || arpr_scene_create(&ms, &v[0][0], 3 * n, ix, n, &last_options) != ARPR_OK) { free(p); return; }
  printf("    minimal: %u triangle(s) (ids %u, %u), triangle_test %d box_test %d:\n", n, ta, tb,
         last_options.triangle_test, last_options.box_test);
  for (k = 0; k < 3 * n; k++) printf("      v%u = (%a, %a, %a)\n", k, v[k][0], v[k][1], v[k][2]);
  p->count = 1;
  {
    float o[3], d[3];
    o[0] = in->ox[i]; o[1] = in->oy[i]; o[2] = in->oz[i];
    d[0] = in->dx[i]; d[1] = in->dy[i]; d[2] = in->dz[i];
    pk_ray(p, 0, o, d, in->tmin[i], in->tmax[i]);
  }
  print_ray(p, 0);
  for (mi = 0; mi < 6; mi++) {
    arpr_packet *g = pk_new();
    *g = *p;
    if (mi == 5) arpr_intersect_reference(ms, g); else arpr_intersect(ms, g, all_modes[mi], NULL);
    printf("      %-9s tri %u t %a u %a v %a\n", mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), g->tri[0],
           g->tmax[0], g->u[0], g->v[0]);
    free(g);
  }
  arpr_scene_destroy(ms);
  free(p);
}

static int inputs_kept(const arpr_packet *a, const arpr_packet *b, int i) {
  return same_f(a->ox[i], b->ox[i]) && same_f(a->oy[i], b->oy[i]) && same_f(a->oz[i], b->oz[i]) &&
         same_f(a->dx[i], b->dx[i]) && same_f(a->dy[i], b->dy[i]) && same_f(a->dz[i], b->dz[i]) &&
         same_f(a->tmin[i], b->tmin[i]);
}

int check_modes(const arpr_scene *s, const arpr_packet *in, const char *what,
                const arpr_trace_options *opt) {
  arpr_packet *ri = pk_new(), *ro = pk_new(), *g = pk_new();
  int mi, i, bad = 0, shown = 0;
  trace_ref(s, in, ri, ro);
  for (i = 0; i < in->count; i++) {
    int hit = ri->tri[i] != ARPR_NO_HIT;
    CHECKF(ro->occluded[i] == (uint8_t)hit, "%s: occluded_reference %d, intersect_reference tri %u (ray %d)",
           what, ro->occluded[i], ri->tri[i], i);
    if (!hit) CHECKF(same_f(ri->tmax[i], in->tmax[i]), "%s: reference miss changed tmax", what);
    if (ro->occluded[i] != (uint8_t)hit && shown++ < 3) print_ray(in, i);
  }
  for (mi = 0; mi < 6; mi++) { /* the five of all_modes, then AUTO */
    arpr_mode m = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
    arpr_status st;
    *g = *in;
    st = opt ? arpr_intersect_ex(s, g, m, opt, NULL) : arpr_intersect(s, g, m, NULL);
    CHECKF(st == ARPR_OK, "%s: intersect %s: %s", what, arpr_mode_name(m), arpr_status_string(st));
    for (i = 0; i < in->count; i++) {
      int ok = g->tri[i] == ri->tri[i] && same_f(g->tmax[i], ri->tmax[i]) &&
               (ri->tri[i] == ARPR_NO_HIT || (same_f(g->u[i], ri->u[i]) && same_f(g->v[i], ri->v[i])));
      CHECKF(ok, "%s: %s ray %d of %d: ref tri %u t %a u %a v %a, got tri %u t %a u %a v %a", what,
             arpr_mode_name(m), i, in->count, ri->tri[i], ri->tmax[i], ri->u[i], ri->v[i],
             g->tri[i], g->tmax[i], g->u[i], g->v[i]);
      CHECKF(inputs_kept(g, in, i), "%s: %s intersect changed the inputs of ray %d", what,
             arpr_mode_name(m), i);
      if (!ok) { bad++; if (shown++ < 3) { print_ray(in, i); minimize(s, in, i, ri->tri[i], g->tri[i]); } }
    }
    *g = *in;
    st = opt ? arpr_occluded_ex(s, g, m, opt, NULL) : arpr_occluded(s, g, m, NULL);
    CHECKF(st == ARPR_OK, "%s: occluded %s: %s", what, arpr_mode_name(m), arpr_status_string(st));
    for (i = 0; i < in->count; i++) {
      int ok = g->occluded[i] == ro->occluded[i];
      CHECKF(ok, "%s: %s occluded ray %d of %d: ref %d got %d", what, arpr_mode_name(m), i,
             in->count, ro->occluded[i], g->occluded[i]);
      CHECKF(inputs_kept(g, in, i), "%s: %s occluded changed the inputs of ray %d", what,
             arpr_mode_name(m), i);
      if (!ok) { bad++; if (shown++ < 3) print_ray(in, i); }
    }
  }
  free(ri); free(ro); free(g);
  return bad;
}

/* The one place that builds the scenes of the counter and quality tests
   (tests/test_counters.c, tests/test_quality.c): the options the counts
   were derived for. What those tests assert are the counts of the BINARY
   tree (two children per inner node, 16 bins, at most 4 triangles per
   leaf): the core's default is now the wide BVH, so the binary tree is
   set here (branching = 2) and the counts stay what they were derived
   for. Fields the caller set (non-zero) are kept. */
arpr_scene *counter_scene(const tmesh *m, arpr_scene_options *o) {
  arpr_scene_options local;
  if (!o) { memset(&local, 0, sizeof local); o = &local; }
  if (!o->bins) o->bins = 16;
  if (!o->leaf_max) o->leaf_max = 4;
  if (!o->branching) o->branching = 2;
  return tm_scene(m, o);
}

/* Ray i of packet p as an arpr_ray. */
static void ray_of(const arpr_packet *p, int i, arpr_ray *q) {
  q->org[0] = p->ox[i]; q->org[1] = p->oy[i]; q->org[2] = p->oz[i];
  q->dir[0] = p->dx[i]; q->dir[1] = p->dy[i]; q->dir[2] = p->dz[i];
  q->tmin = p->tmin[i]; q->tmax = p->tmax[i]; q->mask = 0;
}

/* One answer (tri, t, u, v, front) against the expected one of ray i. */
static int same_hit(uint32_t tri, float t, float u, float v, int front, const arpr_packet *e, int i) {
  if (tri != e->tri[i] || !same_f(t, e->tmax[i])) return 0;
  return tri == ARPR_NO_HIT || (same_f(u, e->u[i]) && same_f(v, e->v[i]) && front == e->front[i]);
}

/* Every mode (AUTO too), through a tracer as well, the one-ray API and the
   streams (sorted and not, every mode) on scene s against the expected answers ei (intersect,
   front included) and eo (occluded) of packet in. */
int check_expected(const arpr_scene *s, const arpr_packet *in, const arpr_packet *ei, const arpr_packet *eo,
                   const char *what) {
  arpr_packet *g = pk_new();
  arpr_ray *q = (arpr_ray *)malloc(sizeof(arpr_ray) * (size_t)in->count);
  arpr_hit *h = (arpr_hit *)malloc(sizeof(arpr_hit) * (size_t)in->count);
  uint8_t *o = (uint8_t *)malloc((size_t)in->count);
  arpr_tracer *t = NULL;
  int mi, i, bad = 0, sort;
  CHECK(arpr_tracer_create(&t, NULL) == ARPR_OK && t != NULL);
  for (i = 0; i < in->count; i++) ray_of(in, i, &q[i]);
  for (mi = 0; mi < 6; mi++) {
    arpr_mode m = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
    *g = *in;
    CHECK(arpr_intersect(s, g, m, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) {
      int ok = same_hit(g->tri[i], g->tmax[i], g->u[i], g->v[i], g->front[i], ei, i);
      CHECKF(ok, "%s: %s ray %d: want tri %u t %a u %a v %a front %d, got tri %u t %a u %a v %a front %d", what,
             arpr_mode_name(m), i, ei->tri[i], ei->tmax[i], ei->u[i], ei->v[i], ei->front[i], g->tri[i], g->tmax[i],
             g->u[i], g->v[i], g->front[i]);
      bad += !ok;
    }
    *g = *in;
    CHECK(arpr_occluded(s, g, m, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) {
      CHECKF(g->occluded[i] == eo->occluded[i], "%s: %s occluded ray %d: want %d got %d", what, arpr_mode_name(m),
             i, eo->occluded[i], g->occluded[i]);
      bad += g->occluded[i] != eo->occluded[i];
    }
    *g = *in; /* through a tracer: the working set in its memory, not the stack */
    CHECK(arpr_tracer_intersect(t, s, g, m, NULL, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) {
      int ok = same_hit(g->tri[i], g->tmax[i], g->u[i], g->v[i], g->front[i], ei, i);
      CHECKF(ok, "%s: tracer %s ray %d: want tri %u t %a, got tri %u t %a", what, arpr_mode_name(m), i, ei->tri[i],
             ei->tmax[i], g->tri[i], g->tmax[i]);
      bad += !ok;
    }
    *g = *in;
    CHECK(arpr_tracer_occluded(t, s, g, m, NULL, NULL) == ARPR_OK);
    for (i = 0; i < in->count; i++) {
      CHECKF(g->occluded[i] == eo->occluded[i], "%s: tracer %s occluded ray %d: want %d got %d", what,
             arpr_mode_name(m), i, eo->occluded[i], g->occluded[i]);
      bad += g->occluded[i] != eo->occluded[i];
    }
    for (sort = 0; sort < 2; sort++) {
      arpr_trace_options opt = arpr_trace_options_default();
      opt.stream_sort = sort;
      CHECK(arpr_intersect_stream(s, q, h, (size_t)in->count, m, &opt, NULL) == ARPR_OK);
      CHECK(arpr_occluded_stream(s, q, o, (size_t)in->count, m, &opt, NULL) == ARPR_OK);
      for (i = 0; i < in->count; i++) {
        int ok = same_hit(h[i].tri, h[i].t, h[i].u, h[i].v, h[i].front, ei, i) && o[i] == eo->occluded[i];
        CHECKF(ok, "%s: stream %s sort %d ray %d: tri %u/%u occ %d/%d", what, arpr_mode_name(m), sort, i, h[i].tri,
               ei->tri[i], o[i], eo->occluded[i]);
        bad += !ok;
      }
    }
  }
  for (i = 0; i < in->count; i++) {
    arpr_hit one;
    int got = arpr_intersect1(s, &q[i], &one), occ = arpr_occluded1(s, &q[i]);
    int ok = got == (ei->tri[i] != ARPR_NO_HIT) && same_hit(one.tri, one.t, one.u, one.v, one.front, ei, i) &&
             occ == eo->occluded[i];
    CHECKF(ok, "%s: one-ray ray %d: want tri %u front %d occ %d, got tri %u front %d occ %d", what, i, ei->tri[i],
           ei->front[i], eo->occluded[i], one.tri, one.front, occ);
    bad += !ok;
  }
  arpr_tracer_destroy(t);
  free(g); free(q); free(h); free(o);
  return bad;
}
