/* tests/fuzz/fuzz_targets.h - the two fuzz targets as plain functions, shared
   by the libFuzzer harnesses (tests/fuzz/fuzz_obj.c, fuzz_scene.c) and by the
   regression test that replays tests/fuzz/regressions/ (test_accuracy.c).

   Include after arpr.h and obj.h. Each target returns 0 when every property
   held, else 1 with a message in msg; the harnesses abort() on 1 so that
   libFuzzer records the input, ASan/UBSan catch memory and UB errors.

   fz_obj(data, size)    obj_parse on arbitrary bytes: an error has a
                         "NAME:LINE: " message and a zeroed mesh; a success
                         has consistent arrays (indices, materials, normals
                         in range, finite positions), builds a scene that
                         validates, and traces identically in every mode.
   fz_scene(data, size)  arpr_scene_create from arbitrary floats (raw bit
                         patterns: NaN, Inf, denormals; or small integers:
                         shared edges, ties, degenerates) and indices (some
                         out of range), options from the first bytes: the
                         status must be exactly the documented one; then
                         arbitrary rays: every mode == the reference bit for
                         bit, invalid rays never hit. */
#ifndef FUZZ_TARGETS_H
#define FUZZ_TARGETS_H
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "arpr.h"
#include "obj.h"

#if defined(__GNUC__) || defined(__clang__)
#define FZ__FN static __attribute__((unused))
#else
#define FZ__FN static
#endif

typedef struct fz_reader { const uint8_t *p; size_t n, at; } fz_reader;

FZ__FN uint8_t fz_u8(fz_reader *r) { return r->at < r->n ? r->p[r->at++] : 0; }
FZ__FN float fz_raw(fz_reader *r) {
  uint8_t b[4];
  float f;
  int k;
  for (k = 0; k < 4; k++) b[k] = fz_u8(r);
  memcpy(&f, b, 4);
  return f;
}
/* small-integer grid values (ties, shared edges) or raw bits */
FZ__FN float fz_coord(fz_reader *r, int raw) {
  if (raw) return fz_raw(r);
  return (float)(int8_t)fz_u8(r) * 0.25f;
}
FZ__FN float fz_tval(fz_reader *r) {
  static const float tab[16] = { 0, 0, 0, 1e-3f, 1, 2, 10, 1e30f, -1, -1e-3f, 0.5f, 3, 0, 0, 0, 0 };
  uint8_t b = fz_u8(r);
  if (b >= 0xF8) { /* specials */
    switch (b & 7) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return -0.0f;
    case 4: return 1e-40f;
    case 5: return 3.4e38f;
    default: return fz_raw(r);
    }
  }
  return b < 0xE0 ? (b & 1 ? INFINITY : tab[b % 16]) : (float)(b - 0xE0) * 0.125f;
}

FZ__FN int fz_fail(char *msg, size_t msz, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  if (msg && msz) vsnprintf(msg, msz, fmt, ap);
  va_end(ap);
  return 1;
}

FZ__FN int fz_valid_ray(const arpr_packet *p, int i) {
  if (!isfinite(p->ox[i]) || !isfinite(p->oy[i]) || !isfinite(p->oz[i])) return 0;
  if (!isfinite(p->dx[i]) || !isfinite(p->dy[i]) || !isfinite(p->dz[i])) return 0;
  if (p->dx[i] == 0 && p->dy[i] == 0 && p->dz[i] == 0) return 0;
  if (p->tmin[i] != p->tmin[i] || p->tmax[i] != p->tmax[i] || !(p->tmin[i] <= p->tmax[i])) return 0;
  return 1;
}

FZ__FN int fz_same(float a, float b) { return memcmp(&a, &b, sizeof a) == 0; }

/* Rays to leave out of the comparison for a known, unfixed arpr.h bug (none
   now: the four found by fuzzing, a zero or denormal direction component
   with the origin on a box plane, a direction whose components differ by
   over 1e30 in magnitude, a denormal origin on a triangle, and the plain
   box test, are fixed or documented; their inputs are in regressions/).
   Kept so that a new bug can be skipped while the fuzzers look for others. */
static const float *fz_known_pos;
static uint32_t fz_known_nv;
FZ__FN int fz_known_bug(const arpr_packet *p, int i) {
  (void)p; (void)i; (void)fz_known_pos; (void)fz_known_nv;
  return 0;
}

static int fz_plain; /* plain box test or Moller-Trumbore: run, not compared */

/* every mode, intersect and occluded, == the reference; bad rays not hit */
FZ__FN int fz_check_modes(const arpr_scene *s, const arpr_packet *in, char *msg, size_t msz) {
  static arpr_packet ri, ro, g; /* large: static (the fuzzers are single-threaded) */
  static const arpr_mode modes[5] = { ARPR_MODE_SINGLE, ARPR_MODE_SIMD, ARPR_MODE_PACKET, ARPR_MODE_ADAPTIVE,
                                      ARPR_MODE_EXACT };
  arpr_trace_options opt = arpr_trace_options_default();
  int mi, i, pass;
  ri = *in; ro = *in;
  if (arpr_intersect_reference(s, &ri) != ARPR_OK || arpr_occluded_reference(s, &ro) != ARPR_OK)
    return fz_fail(msg, msz, "reference failed");
  for (i = 0; i < in->count; i++) {
    if (!fz_valid_ray(in, i) && (ri.tri[i] != ARPR_NO_HIT || ro.occluded[i]))
      return fz_fail(msg, msz, "invalid ray %d hit triangle %u", i, ri.tri[i]);
    if ((ri.tri[i] != ARPR_NO_HIT) != (ro.occluded[i] != 0) && in->tmin[i] <= in->tmax[i])
      return fz_fail(msg, msz, "ray %d: intersect_reference tri %u but occluded_reference %d", i, ri.tri[i],
                     ro.occluded[i]);
    if (ri.tri[i] == ARPR_NO_HIT && !fz_same(ri.tmax[i], in->tmax[i]))
      return fz_fail(msg, msz, "ray %d: a miss changed tmax", i);
  }
  for (pass = 0; pass < 2; pass++)
    for (mi = 0; mi < 5; mi++) {
      if (pass) { opt.reorder_threshold = mi == 4 ? 1.0f : 0.25f * (float)mi; opt.usefulness_k = (float)(mi % 3); opt.recompute = (arpr_recompute)(mi % 3); }
      g = *in;
      if ((pass ? arpr_intersect_ex(s, &g, modes[mi], &opt, NULL) : arpr_intersect(s, &g, modes[mi], NULL)) != ARPR_OK)
        return fz_fail(msg, msz, "intersect %s failed", arpr_mode_name(modes[mi]));
      for (i = 0; i < in->count; i++)
        if (!fz_plain && !fz_known_bug(in, i) && (g.tri[i] != ri.tri[i] || !fz_same(g.tmax[i], ri.tmax[i]) ||
            (ri.tri[i] != ARPR_NO_HIT && (!fz_same(g.u[i], ri.u[i]) || !fz_same(g.v[i], ri.v[i])))))
          return fz_fail(msg, msz,
                         "%s ray %d o=(%a,%a,%a) d=(%a,%a,%a) t=[%a,%a]: tri %u t %a, reference tri %u t %a",
                         arpr_mode_name(modes[mi]), i, in->ox[i], in->oy[i], in->oz[i], in->dx[i], in->dy[i],
                         in->dz[i], in->tmin[i], in->tmax[i], g.tri[i], g.tmax[i], ri.tri[i], ri.tmax[i]);
      g = *in;
      if ((pass ? arpr_occluded_ex(s, &g, modes[mi], &opt, NULL) : arpr_occluded(s, &g, modes[mi], NULL)) != ARPR_OK)
        return fz_fail(msg, msz, "occluded %s failed", arpr_mode_name(modes[mi]));
      for (i = 0; i < in->count; i++)
        if (!fz_plain && !fz_known_bug(in, i) && g.occluded[i] != ro.occluded[i])
          return fz_fail(msg, msz, "%s occluded ray %d o=(%a,%a,%a) d=(%a,%a,%a) t=[%a,%a]: %d, reference %d",
                         arpr_mode_name(modes[mi]), i, in->ox[i], in->oy[i], in->oz[i], in->dx[i], in->dy[i],
                         in->dz[i], in->tmin[i], in->tmax[i], g.occluded[i], ro.occluded[i]);
    }
  return 0;
}

/* rays from the reader: count, then per ray o, d, tmin, tmax; raw or small */
FZ__FN void fz_rays(fz_reader *r, arpr_packet *p, const float *pos, uint32_t nv) {
  int i, n = 1 + fz_u8(r) % ARPR_PACKET_MAX, k;
  p->count = n;
  for (i = 0; i < n; i++) {
    uint8_t how = fz_u8(r);
    float o[3], d[3];
    for (k = 0; k < 3; k++) o[k] = fz_coord(r, how & 1);
    for (k = 0; k < 3; k++) d[k] = fz_coord(r, how & 2);
    if ((how & 12) == 4 && nv) { /* aim exactly at a vertex */
      uint32_t v = fz_u8(r) % nv;
      for (k = 0; k < 3; k++) d[k] = pos[3 * v + k] - o[k];
    }
    if ((how & 12) == 8 && nv) { /* aim at an edge midpoint */
      uint32_t a = fz_u8(r) % nv, b = fz_u8(r) % nv;
      for (k = 0; k < 3; k++) d[k] = (pos[3 * a + k] + pos[3 * b + k]) * 0.5f - o[k];
    }
    p->ox[i] = o[0]; p->oy[i] = o[1]; p->oz[i] = o[2];
    p->dx[i] = d[0]; p->dy[i] = d[1]; p->dz[i] = d[2];
    p->tmin[i] = (how & 16) ? fz_tval(r) : 0.0f;
    p->tmax[i] = (how & 32) ? fz_tval(r) : INFINITY;
    p->tri[i] = 0xDEADBEEFu; p->u[i] = p->v[i] = NAN; p->occluded[i] = 0x5A;
  }
}

/* The largest extent of the non-degenerate triangles' bounds (0 if none). */
static double fz_extent(const float *pos, const uint32_t *ix, uint32_t nt) {
  double lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY }, e = 0;
  uint32_t t;
  int k, j;
  for (t = 0; t < nt; t++) {
    const float *a = pos + 3 * ix[3 * t], *b = pos + 3 * ix[3 * t + 1], *c = pos + 3 * ix[3 * t + 2];
    double e1[3], e2[3];
    for (k = 0; k < 3; k++) { e1[k] = (double)b[k] - a[k]; e2[k] = (double)c[k] - a[k]; }
    if (e1[1] * e2[2] - e1[2] * e2[1] == 0 && e1[2] * e2[0] - e1[0] * e2[2] == 0 && e1[0] * e2[1] - e1[1] * e2[0] == 0)
      continue;
    for (j = 0; j < 3; j++)
      for (k = 0; k < 3; k++) {
        double x = pos[3 * ix[3 * t + j] + k];
        if (x < lo[k]) lo[k] = x;
        if (x > hi[k]) hi[k] = x;
      }
  }
  for (k = 0; k < 3; k++) if (hi[k] - lo[k] > e) e = hi[k] - lo[k];
  return e;
}

FZ__FN int fz_scene_bytes(const uint8_t *data, size_t size, char *msg, size_t msz) {
  static arpr_packet p;
  fz_reader r;
  uint8_t flags, b;
  uint32_t nv, nt, i, range;
  float *pos;
  uint32_t *ix;
  int raw, any_nonfinite = 0, any_range = 0, any_big = 0, rc = 0;
  arpr_scene_options o;
  arpr_scene *s = NULL;
  arpr_status st, want;
  r.p = data; r.n = size; r.at = 0;
  flags = fz_u8(&r);
  memset(&o, 0, sizeof o);
  o.triangle_test = (flags & 1) ? ARPR_TRIANGLE_MOLLER : ARPR_TRIANGLE_WATERTIGHT;
  o.box_test = (flags & 2) ? ARPR_BOX_PLAIN : ARPR_BOX_ROBUST;
  /* the plain box test is documented as not conservative (it can lose hits
     on box faces, edges and vertices), and Moller-Trumbore as exact only
     away from grazing rays (its determinant vanishes for a ray in a
     triangle's plane, and then so does its accuracy): their modes are run
     (for crashes and sanitizers), not compared */
  fz_plain = o.box_test == ARPR_BOX_PLAIN || o.triangle_test == ARPR_TRIANGLE_MOLLER;
  raw = (flags & 4) != 0;
  b = fz_u8(&r); o.bins = b < 128 ? 0 : 4 + b % 61;
  b = fz_u8(&r); o.leaf_max = b < 128 ? 0 : 1 + b % 64;
  nv = 1 + fz_u8(&r) % 96;
  nt = 1 + fz_u8(&r) % 128;
  range = nv + ((flags & 8) ? 2 : 0); /* some indices out of range */
  pos = (float *)malloc(sizeof(float) * 3 * nv);
  ix = (uint32_t *)malloc(sizeof(uint32_t) * 3 * nt);
  if (!pos || !ix) { free(pos); free(ix); return 0; }
  for (i = 0; i < 3 * nv; i++) {
    pos[i] = fz_coord(&r, raw && (flags & 16 ? 1 : fz_u8(&r) & 1));
    if (!isfinite(pos[i])) any_nonfinite = 1;
  }
  for (i = 0; i < 3 * nt; i++) {
    ix[i] = fz_u8(&r) % range;
    if (ix[i] >= nv) any_range = 1;
  }
  for (i = 0; !any_nonfinite && i < 3 * nv; i++)
    if (fabsf(pos[i]) > 0x1p40f) any_big = 1;
  want = any_nonfinite ? ARPR_ERR_NONFINITE : any_big ? ARPR_ERR_RANGE : any_range ? ARPR_ERR_INDEX_RANGE : ARPR_OK;
  st = arpr_scene_create(&s, pos, nv, ix, nt, &o);
  /* a scene less than 2^-40 across (its non-degenerate triangles) is out of range too */
  if (want == ARPR_OK && st == ARPR_ERR_RANGE && fz_extent(pos, ix, nt) < 0x1p-40) want = ARPR_ERR_RANGE;
  if (st != want && st != ARPR_ERR_OUT_OF_MEMORY) {
    rc = fz_fail(msg, msz, "arpr_scene_create: %s, expected %s", arpr_status_string(st), arpr_status_string(want));
  } else if (st != ARPR_OK) {
    if (s) rc = fz_fail(msg, msz, "failed create left a scene");
  } else {
    arpr_scene_info in;
    if (arpr_scene_validate(s) != ARPR_OK) rc = fz_fail(msg, msz, "arpr_scene_validate failed");
    else if (arpr_scene_get_info(s, &in) != ARPR_OK || in.triangle_count != nt || in.degenerate_count > nt)
      rc = fz_fail(msg, msz, "arpr_scene_get_info inconsistent");
    else {
      int rounds = 0;
      fz_known_pos = pos; fz_known_nv = nv;
      while (!rc && rounds++ < 4 && (rounds == 1 || r.at < r.n)) {
        fz_rays(&r, &p, pos, nv);
        rc = fz_check_modes(s, &p, msg, msz);
      }
    }
  }
  arpr_scene_destroy(s);
  free(pos); free(ix);
  return rc;
}

FZ__FN int fz_obj_bytes(const uint8_t *data, size_t size, char *msg, size_t msz) {
  static arpr_packet p;
  obj_mesh m;
  char err[256];
  uint32_t i;
  int rc = 0;
  err[0] = 0;
  if (obj_parse("fuzz.obj", (const char *)data, size, &m, err, sizeof err) != 0) {
    if (strncmp(err, "fuzz.obj:", 9) != 0) return fz_fail(msg, msz, "error without NAME:LINE: \"%s\"", err);
    if (m.positions || m.indices || m.triangle_count || m.vertex_count || m.materials || m.normals)
      return fz_fail(msg, msz, "error left a non-empty mesh");
    return 0;
  }
  if (m.triangle_count == 0 || !m.indices || !m.positions || !m.tri_material || !m.tri_normals) {
    obj_free(&m);
    return fz_fail(msg, msz, "success without triangles or arrays");
  }
  for (i = 0; i < 3 * m.vertex_count && !rc; i++)
    if (!isfinite(m.positions[i])) rc = fz_fail(msg, msz, "non-finite position %u", i);
  for (i = 0; i < 3 * m.triangle_count && !rc; i++) {
    if (m.indices[i] >= m.vertex_count) rc = fz_fail(msg, msz, "index %u out of range", i);
    if (m.tri_normals[i] != UINT32_MAX && m.tri_normals[i] >= m.normal_count)
      rc = fz_fail(msg, msz, "normal index %u out of range", i);
  }
  for (i = 0; i < m.triangle_count && !rc; i++)
    if (m.tri_material[i] < -1 || m.tri_material[i] >= m.material_count)
      rc = fz_fail(msg, msz, "material of triangle %u out of range", i);
  if (!rc) {
    arpr_scene *s = NULL;
    arpr_status st = arpr_scene_create(&s, m.positions, m.vertex_count, m.indices, m.triangle_count, NULL);
    int big = 0, out_of_range;
    for (i = 0; i < 3 * m.vertex_count; i++) big |= fabsf(m.positions[i]) > 0x1p40f;
    /* outside the supported coordinate range (beyond 2^40, or less than 2^-40 across) is a status */
    out_of_range = big || fz_extent(m.positions, m.indices, m.triangle_count) < 0x1p-40;
    if (st == ARPR_OK && big) rc = fz_fail(msg, msz, "a coordinate beyond 2^40 accepted");
    if (st == ARPR_ERR_RANGE && !out_of_range) rc = fz_fail(msg, msz, "ARPR_ERR_RANGE for a mesh in range");
    else if (st != ARPR_OK && st != ARPR_ERR_RANGE && st != ARPR_ERR_OUT_OF_MEMORY)
      rc = fz_fail(msg, msz, "valid mesh: %s", arpr_status_string(st));
    else if (st == ARPR_OK) {
      if (arpr_scene_validate(s) != ARPR_OK) rc = fz_fail(msg, msz, "arpr_scene_validate failed");
      else if (m.triangle_count <= 4096) {
        /* rays at the vertices from the corners of the bounds, and along axes */
        arpr_scene_info in;
        int j, k;
        arpr_scene_get_info(s, &in);
        p.count = 64;
        for (j = 0; j < 64; j++) {
          uint32_t v = m.indices[(uint32_t)j * 7u % (3 * m.triangle_count)];
          float o[3], d[3];
          for (k = 0; k < 3; k++) {
            o[k] = (j >> k) & 1 ? in.bounds_max[k] + 1 : in.bounds_min[k] - 1;
            d[k] = m.positions[3 * v + k] - o[k];
          }
          if (j >= 48) { o[0] = m.positions[3 * v]; d[0] = 0; d[1] = 0; d[2] = j & 1 ? 1.0f : -1.0f; }
          p.ox[j] = o[0]; p.oy[j] = o[1]; p.oz[j] = o[2];
          p.dx[j] = d[0]; p.dy[j] = d[1]; p.dz[j] = d[2];
          p.tmin[j] = 0; p.tmax[j] = INFINITY;
        }
        fz_known_pos = m.positions; fz_known_nv = m.vertex_count;
        rc = fz_check_modes(s, &p, msg, msz);
      }
      arpr_scene_destroy(s);
    }
  }
  obj_free(&m);
  return rc;
}

#endif /* FUZZ_TARGETS_H */
