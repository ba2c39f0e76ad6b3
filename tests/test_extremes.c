/* tests/test_extremes.c - numerical stability at the extremes (issue 5).
   Every case runs under every traversal mode (SINGLE, SIMD, PACKET,
   ADAPTIVE, EXACT) and must be bit-identical to arpr_intersect_reference /
   arpr_occluded_reference (check_modes of util.c), plus a property of its
   own (a closed mesh is hit from inside, bad rays are not hit and do not
   disturb their neighbours, degenerate triangles are never hit, ...).
     - the same scene scaled from 1e-6 to 1e6 and translated up to 1e7
     - ray direction components +0, -0, denormal, huge; tmax = INFINITY;
       tmin == tmax; tmin > tmax; NaN/Inf anywhere in a ray
     - zero-area, sliver and needle triangles; all triangles identical; one
       triangle; an empty scene (ARPR_ERR_EMPTY, section 4 of arpr.h)
     - packets mixing the eight octants, direction intervals containing
       zero, shared origins (camera, shadow) and spread origins */
#include <float.h>
#include "util.h"

/* ---- helpers ---- */

/* the mesh transformed: p * scale + shift (computed in double, rounded once) */
static void xf_mesh(tmesh *dst, const tmesh *src, double scale, double shift) {
  uint32_t i;
  memset(dst, 0, sizeof *dst);
  for (i = 0; i < src->nv; i++)
    tm_vert(dst, (float)(src->p[3 * i] * scale + shift), (float)(src->p[3 * i + 1] * scale + shift),
            (float)(src->p[3 * i + 2] * scale - shift));
  for (i = 0; i < src->nt; i++) tm_tri(dst, src->ix[3 * i], src->ix[3 * i + 1], src->ix[3 * i + 2]);
}

static void copy_ray(arpr_packet *dst, int j, const arpr_packet *src, int i) {
  dst->ox[j] = src->ox[i]; dst->oy[j] = src->oy[i]; dst->oz[j] = src->oz[i];
  dst->dx[j] = src->dx[i]; dst->dy[j] = src->dy[i]; dst->dz[j] = src->dz[i];
  dst->tmin[j] = src->tmin[i]; dst->tmax[j] = src->tmax[i];
  dst->tri[j] = 0xDEADBEEFu; dst->u[j] = dst->v[j] = NAN; dst->occluded[j] = 0x5A;
}

/* Packet p where bad[i] marks rays that must not hit anything. Checks:
   all modes == reference on the whole packet; bad rays: no hit, tmax kept,
   occluded 0; good rays: the same answers as the packet without the bad
   rays (traced by the reference and by every mode). Returns failures. */
static int check_with_bad(const arpr_scene *s, const arpr_packet *p, const uint8_t *bad, const char *what) {
  arpr_packet *good = pk_new(), *gi = pk_new(), *go = pk_new(), *g = pk_new();
  int map[ARPR_PACKET_MAX], n = 0, i, mi, fails = 0;
  fails += check_modes(s, p, what, NULL);
  for (i = 0; i < p->count; i++)
    if (!bad[i]) { map[n] = i; copy_ray(good, n++, p, i); }
  good->count = n;
  if (n) { trace_ref(s, good, gi, go); fails += check_modes(s, good, what, NULL); }
  for (mi = 0; mi < 6; mi++) {
    const char *mn = mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]);
    int j;
    for (j = 0; j < 2; j++) {
      arpr_status st;
      *g = *p;
      if (j == 0) st = mi == 5 ? arpr_intersect_reference(s, g) : arpr_intersect(s, g, all_modes[mi], NULL);
      else st = mi == 5 ? arpr_occluded_reference(s, g) : arpr_occluded(s, g, all_modes[mi], NULL);
      CHECKF(st == ARPR_OK, "%s: %s: %s", what, mn, arpr_status_string(st));
      for (i = 0; i < p->count; i++) {
        if (!bad[i]) continue;
        if (j == 0) {
          int ok = g->tri[i] == ARPR_NO_HIT && same_f(g->tmax[i], p->tmax[i]);
          CHECKF(ok, "%s: %s: bad ray %d hit tri %u t %a", what, mn, i, g->tri[i], g->tmax[i]);
          if (!ok) { fails++; print_ray(p, i); }
        } else {
          CHECKF(g->occluded[i] == 0, "%s: %s: bad ray %d occluded %d", what, mn, i, g->occluded[i]);
          fails += g->occluded[i] != 0;
        }
      }
      for (i = 0; i < n; i++) {
        int k = map[i], ok;
        if (j == 0)
          ok = g->tri[k] == gi->tri[i] && same_f(g->tmax[k], gi->tmax[i]) &&
               (gi->tri[i] == ARPR_NO_HIT || (same_f(g->u[k], gi->u[i]) && same_f(g->v[k], gi->v[i])));
        else
          ok = g->occluded[k] == go->occluded[i];
        CHECKF(ok, "%s: %s %s: good ray %d differs beside bad rays (tri %u t %a, alone %u %a)", what, mn,
               j ? "occluded" : "intersect", k, g->tri[k], g->tmax[k], gi->tri[i], gi->tmax[i]);
        fails += !ok;
      }
    }
  }
  free(good); free(gi); free(go); free(g);
  return fails;
}

/* closed test scene in unit scale: sphere of radius 1 at c0 (closed), a box
   [-2.5,2.5]^3 around everything (closed), a soup between them */
static const float c0[3] = { 0.125f, -0.25f, 0.0625f };
static void base_scene(tmesh *m, rng *r) {
  float lo[3] = { -2.5f, -2.5f, -2.5f }, hi[3] = { 2.5f, 2.5f, 2.5f };
  tmesh soup = { 0 };
  uint32_t i, b;
  gen_sphere(m, c0[0], c0[1], c0[2], 1.0f, 24, 12);
  gen_box(m, lo, hi, 3);
  gen_soup(&soup, r, 160, -2.2f, 2.2f, 0.15f);
  for (i = 0; i < soup.nt; i++) {
    const float *a = soup.p + 9 * i;
    float dx = a[0] - c0[0], dy = a[1] - c0[1], dz = a[2] - c0[2];
    if (dx * dx + dy * dy + dz * dz < 1.7f * 1.7f) continue; /* keep the soup off the sphere */
    b = tm_vert(m, a[0], a[1], a[2]);
    tm_vert(m, a[3], a[4], a[5]);
    tm_vert(m, a[6], a[7], a[8]);
    tm_tri(m, b, b + 1, b + 2);
  }
  tm_free(&soup);
}

/* ---- scale and translation ---- */

void test_extremes_scale_translate(void) {
  static const double scales[] = { 1e-6, 1e-4, 1e-2, 1, 1e2, 1e4, 1e6 };
  rng r = { 5001 };
  tmesh base = { 0 };
  arpr_packet *p = pk_new(), *g = pk_new();
  int si, ti, it, i, k, cases = 0, inside_rays = 0, mismatched;
  base_scene(&base, &r);
  for (si = 0; si < 7; si++)
    for (ti = 0; ti < 4; ti++) {
      double s = scales[si], shift = ti == 0 ? 0 : ti == 1 ? 3 * s : ti == 2 ? 1e3 * s : 1e7;
      double ulp_shift = shift * 1.2e-7;
      /* the sphere still has its shape when an ulp at the shift is well
         below its radius; else vertices collapse and only identity holds */
      int shaped = ulp_shift < 1e-3 * s;
      float cen[3];
      tmesh m;
      arpr_scene *sc;
      char what[96];
      if (ti == 2 && shift > 1e7) continue;
      xf_mesh(&m, &base, s, shift);
      cen[0] = (float)(c0[0] * s + shift); cen[1] = (float)(c0[1] * s + shift); cen[2] = (float)(c0[2] * s - shift);
      sc = tm_scene(&m, NULL);
      if (!sc) { tm_free(&m); continue; }
      snprintf(what, sizeof what, "scale %g shift %g", s, shift);
      cases++;
      mismatched = 0;
      for (it = 0; it < scaled(3, 2); it++) {
        int misses = 0, far_hits = 0;
        /* from inside the sphere: random, through vertices, along axes */
        p->count = ARPR_PACKET_MAX;
        for (i = 0; i < p->count; i++) {
          float o[3], d[3];
          uint32_t v = (uint32_t)rng_int(&r, 24 * 11 + 2); /* the sphere's vertices come first */
          for (k = 0; k < 3; k++) o[k] = it == 0 ? cen[k] : (float)(cen[k] + s * rng_range(&r, -0.3f, 0.3f));
          if (i % 3 == 0) for (k = 0; k < 3; k++) d[k] = m.p[3 * v + k] - o[k];
          else if (i % 3 == 1) rng_dir(&r, d);
          else { d[0] = d[1] = d[2] = rng_int(&r, 2) ? 0.0f : -0.0f; d[rng_int(&r, 3)] = rng_int(&r, 2) ? 1.0f : -1.0f; }
          if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[2] = 1;
          pk_ray(p, i, o, d, 0, INFINITY);
        }
        mismatched += check_modes(sc, p, what, NULL);
        *g = *p;
        CHECK(arpr_intersect_reference(sc, g) == ARPR_OK);
        for (i = 0; i < p->count; i++) {
          double dl = sqrt((double)p->dx[i] * p->dx[i] + (double)p->dy[i] * p->dy[i] + (double)p->dz[i] * p->dz[i]);
          inside_rays++;
          if (g->tri[i] == ARPR_NO_HIT) { if (misses++ < 2 && shaped) print_ray(p, i); continue; }
          /* the origin is inside the sphere: the first hit is at most a radius away */
          if (g->tmax[i] * dl > 1.55 * s + 4 * ulp_shift) far_hits++;
        }
        if (shaped) {
          CHECKF(misses == 0, "%s: %d of %d rays from inside the closed sphere missed", what, misses, p->count);
          CHECKF(far_hits == 0, "%s: %d rays from inside the sphere hit beyond it", what, far_hits);
        }
        /* from around the scene: every kind of ray */
        pk_fill(p, &r, ARPR_PACKET_MAX, RK_MIXED, &m, it % 4);
        mismatched += check_modes(sc, p, what, NULL);
      }
      if (mismatched) printf("  %s: %d mode/reference mismatches\n", what, mismatched);
      arpr_scene_destroy(sc);
      tm_free(&m);
    }
  CHECK(cases == 7 * 4 - 1); /* shift 1e3*s only up to 1e7 */
  CHECK(inside_rays > 0);
  free(p); free(g);
  tm_free(&base);
}

/* ---- ray values ---- */

/* component k of ray i: 0..2 origin, 3..5 direction */
static float *comp(arpr_packet *p, int k, int i) {
  switch (k) {
  case 0: return &p->ox[i];
  case 1: return &p->oy[i];
  case 2: return &p->oz[i];
  case 3: return &p->dx[i];
  case 4: return &p->dy[i];
  default: return &p->dz[i];
  }
}

void test_extremes_ray_values(void) {
  rng r = { 5002 };
  tmesh m = { 0 };
  float lo[3] = { -1, -1, -1 }, hi[3] = { 1, 1, 1 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *g = pk_new(), *first = pk_new();
  uint8_t bad[ARPR_PACKET_MAX];
  int it, i, k;
  gen_box(&m, lo, hi, 2);
  gen_soup(&m, &r, 200, -0.9f, 0.9f, 0.1f);
  s = tm_scene(&m, NULL);
  if (!s) goto done;
  for (it = 0; it < scaled(12, 4); it++) {
    int n = it % 3 == 0 ? ARPR_PACKET_MAX : 1 + rng_int(&r, ARPR_PACKET_MAX), valid_hits = 0, want_hits = 0;
    p->count = n;
    for (i = 0; i < n; i++) {
      float o[3], d[3];
      for (k = 0; k < 3; k++) o[k] = rng_range(&r, -0.5f, 0.5f);
      rng_dir(&r, d);
      pk_ray(p, i, o, d, 0, INFINITY);
    }
    /* the closest hit of every ray as it is, for the tmin == tmax cases */
    *first = *p;
    CHECK(arpr_intersect_reference(s, first) == ARPR_OK);
    memset(bad, 0, sizeof bad);
    for (i = 0; i < n; i++) {
      int kind = it == 0 ? i % 34 : rng_int(&r, 44);
      float inf = rng_int(&r, 2) ? INFINITY : -INFINITY, nan = NAN, big = rng_int(&r, 2) ? 1e30f : -1e30f;
      float den = rng_int(&r, 2) ? 1e-40f : -1e-40f;
      int a = rng_int(&r, 3);
      switch (kind) {
      /* valid rays with extreme direction components: traced normally */
      case 0: p->dx[i] = 0.0f; break;
      case 1: p->dy[i] = -0.0f; break;
      case 2: p->dx[i] = 0.0f; p->dy[i] = -0.0f; break;                    /* along z */
      case 3: *comp(p, 3 + a, i) = den; break;           /* one denormal component */
      case 4: p->dx[i] = den; p->dy[i] = -den; break;                      /* two */
      case 5: p->dx[i] = 1e-40f; p->dy[i] = -2e-40f; p->dz[i] = 3e-40f; break; /* all denormal */
      case 6: *comp(p, 3 + a, i) *= 1e30f; break;        /* one huge component */
      case 7: p->dx[i] = big; p->dy[i] = 2e30f; p->dz[i] = -1e30f; break;  /* all huge */
      case 8: p->dx[i] = big; p->dy[i] = den; p->dz[i] = 0.0f; break;      /* huge + denormal + zero */
      case 9: p->dx[i] *= 3e38f; p->dy[i] = p->dz[i] = 0; if (p->dx[i] == 0) p->dx[i] = 3e38f; break;
      case 10: p->tmax[i] = INFINITY; break;
      case 11: p->tmin[i] = p->tmax[i] = first->tmax[i]; break;           /* exactly the hit: inclusive */
      case 12: p->tmin[i] = p->tmax[i] = first->tmax[i] * 0.5f; break;     /* a zero-length ray before it */
      case 13: p->tmin[i] = -1.0f; break;                                  /* negative tmin: allowed */
      case 14: p->tmax[i] = FLT_MAX; break;
      case 15: p->tmin[i] = FLT_MIN; p->tmax[i] = 2 * FLT_MIN; break;      /* tiny interval */
      /* invalid rays: never hit, never disturb the others */
      case 16: p->tmin[i] = 2; p->tmax[i] = 1; bad[i] = 1; break;          /* tmin > tmax */
      case 17: p->tmin[i] = nextafterf(first->tmax[i], INFINITY); p->tmax[i] = first->tmax[i]; bad[i] = 1; break;
      case 18: *comp(p, a, i) = nan; bad[i] = 1; break;
      case 19: *comp(p, a, i) = inf; bad[i] = 1; break;
      case 20: *comp(p, 3 + a, i) = nan; bad[i] = 1; break;
      case 21: *comp(p, 3 + a, i) = inf; bad[i] = 1; break;
      case 22: p->tmin[i] = nan; bad[i] = 1; break;
      case 23: p->tmax[i] = nan; bad[i] = 1; break;
      case 24: p->tmin[i] = INFINITY; p->tmax[i] = 1; bad[i] = 1; break;
      case 25: p->tmax[i] = -INFINITY; bad[i] = 1; break;
      case 26: p->dx[i] = p->dy[i] = p->dz[i] = 0; bad[i] = 1; break;      /* zero direction */
      case 27: p->dx[i] = -0.0f; p->dy[i] = 0.0f; p->dz[i] = -0.0f; bad[i] = 1; break;
      case 28: p->ox[i] = p->oy[i] = p->oz[i] = nan; p->dx[i] = p->dy[i] = p->dz[i] = nan; bad[i] = 1; break;
      case 29: p->dx[i] = inf; p->dy[i] = -inf; p->dz[i] = 0; bad[i] = 1; break;
      case 30: p->tmin[i] = -INFINITY; p->tmax[i] = -INFINITY; bad[i] = 1; break; /* tmin == tmax == -inf < 0 hits */
      case 31: p->tmin[i] = nan; p->tmax[i] = INFINITY; p->ox[i] = inf; bad[i] = 1; break;
      case 32: /* [inf, inf] with a distance that overflows to inf */
        p->tmin[i] = p->tmax[i] = INFINITY; p->dx[i] = 1e-40f; p->dy[i] = -2e-40f; p->dz[i] = 3e-40f; bad[i] = 1; break;
      case 33: p->tmin[i] = p->tmax[i] = INFINITY; bad[i] = 1; break;
      default: break; /* an ordinary ray */
      }
    }
    check_with_bad(s, p, bad, "ray values");
    /* rays from inside the closed box whose distances are representable hit */
    *g = *p;
    CHECK(arpr_intersect(s, g, ARPR_MODE_ADAPTIVE, NULL) == ARPR_OK);
    for (i = 0; i < n; i++) {
      int finite_len = p->tmin[i] <= 0 && p->tmax[i] == INFINITY && !bad[i] &&
                       fabsf(p->dx[i]) + fabsf(p->dy[i]) + fabsf(p->dz[i]) > 1e-30f;
      if (!finite_len) continue;
      want_hits++;
      if (g->tri[i] != ARPR_NO_HIT) valid_hits++;
      else if (want_hits - valid_hits <= 3) { printf("  valid ray from inside the box missed:\n"); print_ray(p, i); }
    }
    CHECKF(valid_hits == want_hits, "%d of %d valid rays from inside the closed box missed", want_hits - valid_hits,
           want_hits);
    /* tmin == tmax == the closest hit distance: the interval is closed */
    for (i = 0; i < n; i++)
      if (same_f(p->tmin[i], first->tmax[i]) && same_f(p->tmax[i], first->tmax[i]) && first->tri[i] != ARPR_NO_HIT)
        CHECKF(g->tri[i] != ARPR_NO_HIT && same_f(g->tmax[i], first->tmax[i]),
               "ray %d with tmin == tmax == its hit distance %a: tri %u t %a", i, first->tmax[i], g->tri[i],
               g->tmax[i]);
  }
  arpr_scene_destroy(s);
done:
  free(p); free(g); free(first);
  tm_free(&m);
}

/* ---- triangles ---- */

/* n traced packets of rays towards triangle t's vertices, edges and inside */
static void toward_tris(arpr_packet *p, rng *r, const tmesh *m, uint32_t t0, uint32_t nt) {
  int i, k;
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    uint32_t t = t0 + (uint32_t)rng_int(r, (int)nt);
    const float *a = m->p + 3 * m->ix[3 * t], *b = m->p + 3 * m->ix[3 * t + 1], *c = m->p + 3 * m->ix[3 * t + 2];
    float q[3], o[3], d[3], u = rng_f01(r), v = rng_f01(r) * (1 - u), lo[3], hi[3], ext;
    tm_bounds(m, lo, hi);
    ext = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2]));
    for (k = 0; k < 3; k++) {
      switch (i % 4) {
      case 0: q[k] = a[k]; break;
      case 1: q[k] = a[k] + u * (b[k] - a[k]); break;
      default: q[k] = a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]); break;
      }
    }
    for (k = 0; k < 3; k++) o[k] = q[k] + ext * rng_range(r, -1, 1);
    for (k = 0; k < 3; k++) d[k] = q[k] - o[k];
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[2] = 1;
    pk_ray(p, i, o, d, 0, INFINITY);
  }
}

void test_extremes_degenerate_triangles(void) {
  rng r = { 5003 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_scene_info in;
  arpr_packet *p = pk_new(), *g = pk_new();
  int i, it, mi, hits = 0;
  uint32_t a, b, c;
  /* only zero-area triangles: points (one index thrice, three equal
     vertices), collinear (a line, a needle of length 1e4), two equal
     vertices */
  for (i = 0; i < 40; i++) {
    float x = rng_range(&r, -5, 5), y = rng_range(&r, -5, 5), z = rng_range(&r, -5, 5);
    float dx = rng_range(&r, -1, 1), dy = rng_range(&r, -1, 1), dz = rng_range(&r, -1, 1);
    switch (i % 5) {
    case 0: a = tm_vert(&m, x, y, z); tm_tri(&m, a, a, a); break;
    case 1: a = tm_vert(&m, x, y, z); b = tm_vert(&m, x, y, z); c = tm_vert(&m, x, y, z); tm_tri(&m, a, b, c); break;
    case 2: a = tm_vert(&m, x, 0, 0); b = tm_vert(&m, x + 1, 0, 0); c = tm_vert(&m, x + 0.5f, 0, 0); tm_tri(&m, a, b, c); break;
    case 3: a = tm_vert(&m, 0, y, 0); b = tm_vert(&m, 0, y + 1e4f, 0); c = tm_vert(&m, 0, y + 2e4f, 0); tm_tri(&m, a, b, c); break;
    default: a = tm_vert(&m, x, y, z); b = tm_vert(&m, x + dx, y + dy, z + dz); tm_tri(&m, a, b, a); break;
    }
  }
  s = tm_scene(&m, NULL);
  if (s) {
    CHECK(arpr_scene_get_info(s, &in) == ARPR_OK && in.degenerate_count == m.nt && in.triangle_count == m.nt);
    CHECK(arpr_scene_validate(s) == ARPR_OK);
    for (it = 0; it < scaled(4, 2); it++) {
      toward_tris(p, &r, &m, 0, m.nt);
      check_modes(s, p, "zero-area only", NULL);
      for (mi = 0; mi < 6; mi++) {
        *g = *p;
        if (mi == 5) arpr_intersect_reference(s, g); else arpr_intersect(s, g, all_modes[mi], NULL);
        for (i = 0; i < p->count; i++) hits += g->tri[i] != ARPR_NO_HIT;
        *g = *p;
        if (mi == 5) arpr_occluded_reference(s, g); else arpr_occluded(s, g, all_modes[mi], NULL);
        for (i = 0; i < p->count; i++) hits += g->occluded[i] != 0;
      }
    }
    CHECKF(hits == 0, "%d hits on zero-area triangles", hits);
    arpr_scene_destroy(s);
  }
  tm_free(&m);

  /* slivers and needles: a fan of 64 slivers from one apex (each 1/64 of a
     1e-3 wide angle, 1000 long: watertight across the shared edges), needles
     1e4 long and 1e-4 wide, and degenerates mixed in */
  {
    uint32_t apex = tm_vert(&m, 0, 0, 0), prev = tm_vert(&m, 1000, -0.5f, 0), t;
    int fan = 64, leaks = 0, fan_rays = 0;
    for (i = 1; i <= fan; i++) {
      uint32_t cur = tm_vert(&m, 1000, -0.5f + (float)i / (float)fan, 0);
      tm_tri(&m, apex, prev, cur);
      prev = cur;
    }
    for (i = 0; i < 32; i++) {
      float x = rng_range(&r, -5e3f, 5e3f), y = rng_range(&r, -5, 5), z = rng_range(&r, -5, 5);
      a = tm_vert(&m, x, y, z); b = tm_vert(&m, x + 1e4f, y + 1e-4f, z); c = tm_vert(&m, x + 5e3f, y, z + 1e-4f);
      tm_tri(&m, a, b, c);
      a = tm_vert(&m, x, y, z); tm_tri(&m, a, a, a); /* a point inside the needle */
    }
    s = tm_scene(&m, NULL);
    if (s) {
      CHECK(arpr_scene_get_info(s, &in) == ARPR_OK && in.degenerate_count == 32);
      for (it = 0; it < scaled(6, 2); it++) {
        toward_tris(p, &r, &m, it % 2 ? 0 : (uint32_t)fan, it % 2 ? (uint32_t)fan : m.nt - (uint32_t)fan);
        check_modes(s, p, "slivers and needles", NULL);
        /* rays straight down through the fan, at its shared edges: must hit */
        p->count = ARPR_PACKET_MAX;
        for (i = 0; i < p->count; i++) {
          float x = rng_range(&r, 1, 999), o[3], d[3] = { 0, 0, -1 };
          int e = 1 + rng_int(&r, fan - 1);
          /* the point of edge e at x: y = x * (-0.5 + e/fan) / 1000 */
          o[0] = x; o[1] = i % 2 ? (float)(x * (-0.5 + (double)e / fan) / 1000.0) : rng_range(&r, -0.49f, 0.49f) * x / 1000;
          o[2] = 1;
          pk_ray(p, i, o, d, 0, INFINITY);
        }
        check_modes(s, p, "fan of slivers", NULL);
        *g = *p;
        arpr_intersect_reference(s, g);
        for (i = 0; i < p->count; i++) {
          fan_rays++;
          t = g->tri[i];
          if (t == ARPR_NO_HIT || t >= (uint32_t)fan) { if (leaks++ < 3) print_ray(p, i); }
        }
      }
      CHECKF(leaks == 0, "%d of %d rays through a watertight fan of slivers leaked", leaks, fan_rays);
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  free(p); free(g);
}

void test_extremes_identical_one_empty(void) {
  rng r = { 5004 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_scene_info in;
  arpr_packet *p = pk_new(), *g = pk_new();
  float pos[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  uint32_t ix[3] = { 0, 1, 2 };
  int i, mi, n, hits;
  arpr_status st;
  /* empty scene: ARPR_ERR_EMPTY, nothing created (arpr.h section 4) */
  s = (arpr_scene *)&r;
  st = arpr_scene_create(&s, pos, 3, ix, 0, NULL);
  CHECKF(st == ARPR_ERR_EMPTY && s == NULL, "0 triangles: %s", arpr_status_string(st));
  s = (arpr_scene *)&r;
  st = arpr_scene_create(&s, pos, 0, ix, 1, NULL);
  CHECKF(st == ARPR_ERR_EMPTY && s == NULL, "0 vertices: %s", arpr_status_string(st));
  s = (arpr_scene *)&r;
  st = arpr_scene_create(&s, NULL, 0, NULL, 0, NULL);
  CHECKF(st != ARPR_OK && s == NULL, "NULL arrays and 0 counts: %s", arpr_status_string(st));
  /* one triangle, and one degenerate triangle */
  for (n = 0; n < 2; n++) {
    if (n) pos[6] = 2, pos[7] = 0; /* collinear */
    st = arpr_scene_create(&s, pos, 3, ix, 1, NULL);
    CHECKF(st == ARPR_OK && s, "one triangle: %s", arpr_status_string(st));
    if (st != ARPR_OK) continue;
    CHECK(arpr_scene_get_info(s, &in) == ARPR_OK && in.triangle_count == 1 && in.degenerate_count == (uint32_t)n);
    memset(&m, 0, sizeof m);
    tm_vert(&m, pos[0], pos[1], pos[2]); tm_vert(&m, pos[3], pos[4], pos[5]); tm_vert(&m, pos[6], pos[7], pos[8]);
    tm_tri(&m, 0, 1, 2);
    for (i = 0; i < scaled(4, 2); i++) {
      toward_tris(p, &r, &m, 0, 1);
      check_modes(s, p, n ? "one degenerate triangle" : "one triangle", NULL);
      *g = *p;
      arpr_intersect_reference(s, g);
      for (mi = hits = 0; mi < p->count; mi++) hits += g->tri[mi] == 0;
      if (n) CHECKF(hits == 0, "one degenerate triangle hit %d times", hits);
      else CHECKF(hits > p->count / 4, "one triangle: only %d of %d aimed rays hit", hits, p->count);
    }
    tm_free(&m);
    arpr_scene_destroy(s);
  }
  /* all triangles identical (the same indices, or copies of the vertices):
     a hit always goes to triangle 0, the lowest index */
  for (n = 0; n < 2; n++) {
    int copies = 300;
    tm_vert(&m, -1, -1, 0.5f); tm_vert(&m, 2, -1, 0.5f); tm_vert(&m, -1, 2, 0.5f);
    for (i = 0; i < copies; i++) {
      if (n == 0) tm_tri(&m, 0, 1, 2);
      else {
        uint32_t b = tm_vert(&m, -1, -1, 0.5f);
        tm_vert(&m, 2, -1, 0.5f); tm_vert(&m, -1, 2, 0.5f);
        tm_tri(&m, b, b + 1, b + 2);
      }
    }
    s = tm_scene(&m, NULL);
    if (s) {
      CHECK(arpr_scene_validate(s) == ARPR_OK);
      for (i = 0; i < scaled(4, 2); i++) {
        pk_fill(p, &r, ARPR_PACKET_MAX, i % 2 ? RK_TOWARD : RK_MIXED, &m, i % 4);
        check_modes(s, p, n ? "identical copies" : "identical indices", NULL);
        for (mi = 0; mi < 5; mi++) {
          int j, wrong = 0;
          *g = *p;
          arpr_intersect(s, g, all_modes[mi], NULL);
          for (j = 0; j < p->count; j++) wrong += g->tri[j] != ARPR_NO_HIT && g->tri[j] != 0;
          CHECKF(wrong == 0, "%s: %d hits on identical triangles not given to triangle 0",
                 arpr_mode_name(all_modes[mi]), wrong);
        }
      }
      arpr_scene_destroy(s);
    }
    tm_free(&m);
  }
  free(p); free(g);
}

/* ---- packets ---- */

void test_extremes_packet_shapes(void) {
  static const int sizes[] = { 1, 2, 3, 4, 5, 7, 8, 15, 16, 17, 31, 64, 100, 255, ARPR_PACKET_MAX };
  rng r = { 5005 };
  tmesh m = { 0 };
  float lo[3] = { -6, -6, -6 }, hi[3] = { 6, 6, 6 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *g = pk_new();
  arpr_trace_options opt[4];
  int si, shape, i, k, rep;
  gen_soup(&m, &r, 600, -5, 5, 0.6f);
  gen_box(&m, lo, hi, 2);
  gen_sphere(&m, 1, 1, 1, 1.5f, 16, 8);
  s = tm_scene(&m, NULL);
  if (!s) goto done;
  for (k = 0; k < 4; k++) opt[k] = arpr_trace_options_default();
  opt[1].reorder_threshold = 1; opt[1].usefulness_k = 0;
  opt[2].reorder_threshold = 0; opt[2].recompute = ARPR_RECOMPUTE_LOOSE; opt[2].all_hit = 0;
  opt[3].recompute = ARPR_RECOMPUTE_NONE; opt[3].switch_to_simd = 0; opt[3].usefulness_k = 0;
  for (si = 0; si < (int)(sizeof sizes / sizeof sizes[0]); si++)
    for (shape = 0; shape < 6; shape++)
      for (rep = 0; rep < (si % 3 == 0 ? 2 : 1); rep++) {
        int n = sizes[si];
        float eye[3], light[3], sp[3];
        const char *names[6] = { "eight octants", "octants shuffled", "zero in direction intervals",
                                 "shared origin (camera)", "shared origin (shadow)", "spread origins" };
        for (k = 0; k < 3; k++) {
          eye[k] = rng_range(&r, -5.5f, 5.5f);
          light[k] = rng_range(&r, -5.5f, 5.5f);
          sp[k] = rng_range(&r, -5.5f, 5.5f);
        }
        p->count = n;
        for (i = 0; i < n; i++) {
          float o[3], d[3], tmax = INFINITY, tgt[3];
          int oct = shape == 1 ? rng_int(&r, 8) : i % 8;
          for (k = 0; k < 3; k++) o[k] = rng_range(&r, -5.5f, 5.5f);
          rng_dir(&r, d);
          switch (shape) {
          case 0: case 1: /* every SIMD group and packet mixes all eight octants */
            d[0] = oct & 1 ? -fabsf(d[0]) : fabsf(d[0]);
            d[1] = oct & 2 ? -fabsf(d[1]) : fabsf(d[1]);
            d[2] = oct & 4 ? -fabsf(d[2]) : fabsf(d[2]);
            break;
          case 2: /* direction intervals straddling zero: +-tiny, +-0 */
            for (k = 0; k < 3; k++) {
              int z = rng_int(&r, 5);
              if (z == 0) d[k] = 0.0f;
              else if (z == 1) d[k] = -0.0f;
              else if (z == 2) d[k] = (rng_int(&r, 2) ? 1 : -1) * 1e-20f;
            }
            if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[0] = -1e-20f;
            break;
          case 3: /* camera: one eye, rays fanning out */
            memcpy(o, eye, sizeof o);
            break;
          case 4: /* shadow: one surface point to random points of a light */
            memcpy(o, sp, sizeof o);
            for (k = 0; k < 3; k++) tgt[k] = light[k] + rng_range(&r, -1, 1);
            for (k = 0; k < 3; k++) d[k] = tgt[k] - o[k];
            tmax = 1;
            break;
          default: break; /* spread origins, random directions */
          }
          pk_ray(p, i, o, d, rep ? 1e-3f : 0, tmax);
        }
        check_modes(s, p, names[shape], NULL);
        check_modes(s, p, names[shape], &opt[(si + shape) % 4]);
        /* shadow packets from one origin: the same answers one ray at a time */
        if (shape >= 3 && n > 1) {
          int j, bad = 0;
          arpr_packet *one = pk_new();
          *g = *p;
          arpr_occluded(s, g, ARPR_MODE_ADAPTIVE, NULL);
          for (j = 0; j < n; j += 1 + n / 16) {
            copy_ray(one, 0, p, j);
            one->count = 1;
            arpr_occluded(s, one, ARPR_MODE_ADAPTIVE, NULL);
            bad += one->occluded[0] != g->occluded[j];
          }
          CHECKF(bad == 0, "%s: %d rays occluded differently alone than in the packet", names[shape], bad);
          free(one);
        }
      }
  arpr_scene_destroy(s);
done:
  free(p); free(g);
  tm_free(&m);
}

/* ---- distances at the ends of float ---- */
/* Found from outside (a fresh-eyes probe of the API): on the triangle
   T = (0,0,0) (1,0,0) (0,1,0),
   - a ray from (0.25, 0.25, -20) along (0, 0, -2e-38) with tmin = -inf
     meets T's plane at t = -1e39, which overflows to -inf: no hit (it was
     reported at t = -inf by every path, the reference too); the same ray
     along (0, 0, -4) hits at t = -5 (tmin = -inf lets it: the control);
   - a ray from (0.25, 0.1, -1e-3) along (0, FLT_MIN, 1e-40) hits T at
     t = 1e-3 / 1e-40 = 1e37 (finite): the box tests' reciprocal 1/1e-40
     overflows, and the boxes hid the hit from every mode but the
     reference (now such an axis bounds nothing: arpr__box_rcp);
   - 1024 rays like it: origins in [0,1)^2 x +-1e-2, components of
     +-1.2e-38 * 2^[0,8) (many denormal), tmin 0 or -inf.
   Every path (check_expected: each mode, a tracer, the one-ray calls, the
   streams) against the reference, whose answers on the three made rays
   are checked first. */
void test_extremes_float_ends(void) {
  static const float pos[] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  static const uint32_t idx[] = { 0, 1, 2 };
  arpr_scene *s = NULL;
  arpr_packet *p = pk_new(), *ei = pk_new(), *eo = pk_new();
  rng r = { 7707 };
  float o1[3] = { 0.25f, 0.25f, -20 }, d1[3] = { 0, 0, -2e-38f }, d2[3] = { 0, 0, -4 };
  float o3[3] = { 0.25f, 0.1f, -1e-3f }, d3[3] = { 0, FLT_MIN, 1e-40f };
  long hits = 0;
  int it, i, k;
  CHECK(arpr_scene_create(&s, pos, 3, idx, 1, NULL) == ARPR_OK);
  if (!s) goto done;
  p->count = 3;
  pk_ray(p, 0, o1, d1, -INFINITY, INFINITY);
  pk_ray(p, 1, o1, d2, -INFINITY, INFINITY);
  pk_ray(p, 2, o3, d3, 0, INFINITY);
  trace_ref(s, p, ei, eo);
  CHECKF(ei->tri[0] == ARPR_NO_HIT && eo->occluded[0] == 0, "t = -inf: reference tri %u t %a", ei->tri[0], ei->tmax[0]);
  CHECKF(ei->tri[1] == 0 && fabsf(ei->tmax[1] + 5) < 1e-5f, "t = -5: reference tri %u t %a", ei->tri[1], ei->tmax[1]);
  CHECKF(ei->tri[2] == 0 && fabsf(ei->tmax[2] / 1e37f - 1) < 1e-3f, "t = 1e37: reference tri %u t %a", ei->tri[2],
         ei->tmax[2]);
  check_expected(s, p, ei, eo, "float ends: made rays");
  for (it = 0; it < 4; it++) {
    p->count = ARPR_PACKET_MAX;
    for (i = 0; i < p->count; i++) {
      float o[3], d[3], mag = 1.2e-38f * powf(2.0f, 8 * rng_f01(&r));
      o[0] = rng_f01(&r); o[1] = rng_f01(&r); o[2] = rng_range(&r, -1e-2f, 1e-2f);
      for (k = 0; k < 3; k++) d[k] = rng_range(&r, -1, 1) * mag;
      if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[2] = mag;
      pk_ray(p, i, o, d, (i & 1) ? -INFINITY : 0, INFINITY);
    }
    trace_ref(s, p, ei, eo);
    for (i = 0; i < p->count; i++) hits += ei->tri[i] != ARPR_NO_HIT;
    check_expected(s, p, ei, eo, "float ends: tiny directions");
  }
  CHECKF(hits > 100, "tiny directions: %ld reference hits: the case did not happen", hits);
  arpr_scene_destroy(s);
done:
  free(p); free(ei); free(eo);
}
