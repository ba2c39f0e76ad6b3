/* tests/test_api.c - bad input, status strings, invalid rays, allocators,
   statistics. */
#include <limits.h>
#include "util.h"

static float pos4[12] = { 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5 }; /* vertex 3 unused */
static uint32_t idx1[3] = { 0, 1, 2 };
static int sentinel;

static arpr_status create(const float *p, uint32_t nv, const uint32_t *ix, uint32_t nt,
                          const arpr_scene_options *o, int *out_null) {
  arpr_scene *s = (arpr_scene *)&sentinel;
  arpr_status st = arpr_scene_create(&s, p, nv, ix, nt, o);
  *out_null = s == NULL;
  if (st == ARPR_OK && s) arpr_scene_destroy(s);
  return st;
}
#define EXPECT_CREATE(want, p, nv, ix, nt, o)                                  \
  do { int isnull_; arpr_status st_ = create(p, nv, ix, nt, o, &isnull_);      \
    CHECKF(st_ == (want), "got %s (%d), want %s", arpr_status_string(st_), st_, #want); \
    if ((want) != ARPR_OK) CHECKF(isnull_, "*out_scene not NULL after %s", #want); \
    else CHECKF(!isnull_, "no scene"); } while (0)

void test_api_bad_scene_input(void) {
  float p[12];
  uint32_t ix[3];
  int i, k;
  static const float bad[3] = { NAN, INFINITY, -INFINITY };
  CHECK(arpr_scene_create(NULL, pos4, 4, idx1, 1, NULL) == ARPR_ERR_NULL);
  EXPECT_CREATE(ARPR_OK, pos4, 4, idx1, 1, NULL);
  EXPECT_CREATE(ARPR_ERR_NULL, NULL, 4, idx1, 1, NULL);
  EXPECT_CREATE(ARPR_ERR_NULL, pos4, 4, NULL, 1, NULL);
  EXPECT_CREATE(ARPR_ERR_EMPTY, pos4, 0, idx1, 1, NULL);
  EXPECT_CREATE(ARPR_ERR_EMPTY, pos4, 4, idx1, 0, NULL);
  EXPECT_CREATE(ARPR_ERR_TOO_LARGE, pos4, 0x80000000u, idx1, 1, NULL);
  EXPECT_CREATE(ARPR_ERR_TOO_LARGE, pos4, 0xFFFFFFFFu, idx1, 1, NULL);
  EXPECT_CREATE(ARPR_ERR_TOO_LARGE, pos4, 4, idx1, 0x80000000u, NULL);
  EXPECT_CREATE(ARPR_OK, pos4, 3, idx1, 1, NULL);
  for (i = 0; i < 3; i++) {
    memcpy(ix, idx1, sizeof ix);
    ix[i] = 3; /* == vertex_count */
    EXPECT_CREATE(ARPR_ERR_INDEX_RANGE, pos4, 3, ix, 1, NULL);
    ix[i] = 0xFFFFFFFFu;
    EXPECT_CREATE(ARPR_ERR_INDEX_RANGE, pos4, 4, ix, 1, NULL);
    ix[i] = 0x80000000u;
    EXPECT_CREATE(ARPR_ERR_INDEX_RANGE, pos4, 4, ix, 1, NULL);
  }
  { /* the bad index in the last of many triangles */
    tmesh m = { 0 };
    rng r = { 3001 };
    gen_soup(&m, &r, 1000, -1, 1, 0.2f);
    m.ix[3 * m.nt - 1] = m.nv;
    EXPECT_CREATE(ARPR_ERR_INDEX_RANGE, m.p, m.nv, m.ix, m.nt, NULL);
    m.ix[3 * m.nt - 1] = 0;
    m.p[3 * m.nv - 1] = NAN;
    EXPECT_CREATE(ARPR_ERR_NONFINITE, m.p, m.nv, m.ix, m.nt, NULL);
    tm_free(&m);
  }
  for (i = 0; i < 12; i++) /* a NaN or Inf in any coordinate, used vertex or not */
    for (k = 0; k < 3; k++) {
      memcpy(p, pos4, sizeof p);
      p[i] = bad[k];
      EXPECT_CREATE(ARPR_ERR_NONFINITE, p, 4, idx1, 1, NULL);
    }
}

void test_api_bad_options(void) {
  arpr_scene_options o;
  static const int bad_bins[] = { 3, 65, -1, 1, 2, INT_MIN, INT_MAX }, bad_leaf[] = { 65, -1, 1000, INT_MIN };
  static const int good_bins[] = { 4, 64, 0, 5 }, good_leaf[] = { 1, 64, 0, 63 };
  unsigned i;
  for (i = 0; i < sizeof bad_bins / sizeof bad_bins[0]; i++) {
    memset(&o, 0, sizeof o); o.bins = bad_bins[i];
    EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  }
  for (i = 0; i < sizeof bad_leaf / sizeof bad_leaf[0]; i++) {
    memset(&o, 0, sizeof o); o.leaf_max = bad_leaf[i];
    EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  }
  for (i = 0; i < 4; i++) {
    memset(&o, 0, sizeof o); o.bins = good_bins[i]; o.leaf_max = good_leaf[i];
    EXPECT_CREATE(ARPR_OK, pos4, 4, idx1, 1, &o);
  }
  memset(&o, 0, sizeof o); o.triangle_test = (arpr_triangle_test)2;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.box_test = (arpr_box_test)-1;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.triangle_test = ARPR_TRIANGLE_MOLLER; o.box_test = ARPR_BOX_PLAIN;
  EXPECT_CREATE(ARPR_OK, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.share_positions = 2;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.share_indices = -1;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.share_indices = 2;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.share_positions = 1; o.share_indices = 1;
  EXPECT_CREATE(ARPR_OK, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.wide_only = 2;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.wide_only = -1;
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.wide_only = 1; o.branching = 2; /* no wide tree to keep */
  EXPECT_CREATE(ARPR_ERR_BAD_OPTION, pos4, 4, idx1, 1, &o);
  memset(&o, 0, sizeof o); o.wide_only = 1; o.branching = 4;
  EXPECT_CREATE(ARPR_OK, pos4, 4, idx1, 1, &o);
}

static arpr_status trace(int which, const arpr_scene *s, arpr_packet *p, int mode) {
  arpr_trace_options o = arpr_trace_options_default();
  switch (which) {
  case 0: return arpr_intersect(s, p, (arpr_mode)mode, NULL);
  case 1: return arpr_occluded(s, p, (arpr_mode)mode, NULL);
  case 2: return arpr_intersect_ex(s, p, (arpr_mode)mode, &o, NULL);
  case 3: return arpr_occluded_ex(s, p, (arpr_mode)mode, &o, NULL);
  case 4: return arpr_intersect_reference(s, p);
  default: return arpr_occluded_reference(s, p);
  }
}

void test_api_bad_trace_input(void) {
  arpr_scene *s = NULL;
  arpr_packet *p = pk_new();
  static const int bad_counts[] = { 0, -1, ARPR_PACKET_MAX + 1, INT_MIN, INT_MAX };
  static const int bad_modes[] = { ARPR_MODE_COUNT, -1, 99, INT_MAX };
  int w, i, mi;
  float o[3] = { 0.2f, 0.2f, -1 }, d[3] = { 0, 0, 1 };
  CHECK(arpr_scene_create(&s, pos4, 4, idx1, 1, NULL) == ARPR_OK);
  if (!s) { free(p); return; }
  for (i = 0; i < ARPR_PACKET_MAX; i++) pk_ray(p, i, o, d, 0, INFINITY);
  for (w = 0; w < 6; w++) {
    for (i = 0; i < 5; i++) {
      arpr_status st;
      p->count = bad_counts[i];
      st = trace(w, s, p, ARPR_MODE_ADAPTIVE);
      CHECKF(st == ARPR_ERR_PACKET_SIZE, "call %d count %d: %s", w, bad_counts[i], arpr_status_string(st));
    }
    p->count = 1;
    CHECKF(trace(w, NULL, p, ARPR_MODE_ADAPTIVE) == ARPR_ERR_NULL, "call %d NULL scene", w);
    CHECKF(trace(w, s, NULL, ARPR_MODE_ADAPTIVE) == ARPR_ERR_NULL, "call %d NULL packet", w);
    if (w < 4) {
      for (i = 0; i < 4; i++)
        CHECKF(trace(w, s, p, bad_modes[i]) == ARPR_ERR_BAD_MODE, "call %d mode %d", w, bad_modes[i]);
      for (mi = 0; mi < 5; mi++) {
        p->count = ARPR_PACKET_MAX;
        CHECKF(trace(w, s, p, all_modes[mi]) == ARPR_OK, "call %d mode %d", w, mi);
      }
    }
  }
  arpr_scene_destroy(s);
  free(p);
}

void test_api_status_and_mode_names(void) {
  int a, b;
  static const char *names[6] = { "adaptive", "single", "simd", "packet", "exact", "auto" };
  for (a = ARPR__STATUS_END + 1; a <= 0; a++) {
    const char *sa = arpr_status_string((arpr_status)a);
    CHECKF(sa != NULL && sa[0] != 0, "status %d has no name", a);
    if (!sa) continue;
    for (b = ARPR__STATUS_END + 1; b < a; b++) {
      const char *sb = arpr_status_string((arpr_status)b);
      CHECKF(sb == NULL || strcmp(sa, sb) != 0, "statuses %d and %d share the name \"%s\"", a, b, sa);
    }
  }
  CHECK(arpr_status_string(ARPR__STATUS_END) != NULL);
  CHECK(arpr_status_string((arpr_status)1) != NULL);
  CHECK(arpr_status_string((arpr_status)-1000) != NULL);
  CHECK(arpr_status_string((arpr_status)INT_MIN) != NULL);
  CHECK(ARPR_MODE_COUNT == 6 && ARPR_MODE_AUTO == 5);
  for (a = 0; a < ARPR_MODE_COUNT; a++) {
    arpr_mode m = (arpr_mode)77;
    const char *n = arpr_mode_name((arpr_mode)a);
    CHECKF(n && !strcmp(n, names[a]), "mode %d is \"%s\"", a, n ? n : "(null)");
    CHECK(arpr_mode_parse(names[a], &m) == ARPR_OK && m == (arpr_mode)a);
  }
  {
    arpr_mode m = ARPR_MODE_EXACT;
    CHECK(arpr_mode_parse("bogus", &m) == ARPR_ERR_BAD_MODE);
    CHECK(arpr_mode_parse("", &m) == ARPR_ERR_BAD_MODE);
    CHECK(arpr_mode_parse("singles", &m) == ARPR_ERR_BAD_MODE);
    CHECK(arpr_mode_parse("simd ", &m) == ARPR_ERR_BAD_MODE);
  }
  CHECK(ARPR_PACKET_MAX % 16 == 0);
}

void test_api_packet_set_ray(void) {
  arpr_packet *p = pk_new();
  float o[3] = { 1.5f, -2.25f, 3 }, d[3] = { -0.0f, 4, 1e-20f };
  int i;
  for (i = 0; i < ARPR_PACKET_MAX; i += 51) {
    arpr_packet_set_ray(p, i, o, d, 0.125f, INFINITY);
    CHECK(same_f(p->ox[i], o[0]) && same_f(p->oy[i], o[1]) && same_f(p->oz[i], o[2]));
    CHECK(same_f(p->dx[i], d[0]) && same_f(p->dy[i], d[1]) && same_f(p->dz[i], d[2]));
    CHECK(p->tmin[i] == 0.125f && p->tmax[i] == INFINITY);
  }
  { /* a bad index or pointer is a status and writes nothing (issue 8.7) */
    arpr_packet *q = pk_new();
    memcpy(q, p, sizeof *q);
    CHECK(arpr_packet_set_ray(p, 0, o, d, 0, 1) == ARPR_OK);
    CHECK(arpr_packet_set_ray(p, -1, o, d, 0, 1) == ARPR_ERR_PACKET_SIZE);
    CHECK(arpr_packet_set_ray(p, ARPR_PACKET_MAX, o, d, 0, 1) == ARPR_ERR_PACKET_SIZE);
    CHECK(arpr_packet_set_ray(p, 1 << 30, o, d, 0, 1) == ARPR_ERR_PACKET_SIZE);
    CHECK(arpr_packet_set_ray(NULL, 0, o, d, 0, 1) == ARPR_ERR_NULL);
    CHECK(arpr_packet_set_ray(p, 1, NULL, d, 0, 1) == ARPR_ERR_NULL);
    CHECK(arpr_packet_set_ray(p, 1, o, NULL, 0, 1) == ARPR_ERR_NULL);
    CHECK(memcmp(p->ox + 1, q->ox + 1, sizeof(float) * (ARPR_PACKET_MAX - 1)) == 0);
    CHECK(memcmp(p->tmax + 1, q->tmax + 1, sizeof(float) * (ARPR_PACKET_MAX - 1)) == 0);
    free(q);
  }
  free(p);
}

/* invalid rays are not hit, tmax unchanged, and their neighbours get the
   same answers as in a packet of valid rays only */
void test_api_invalid_rays(void) {
  rng r = { 3002 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *valid = pk_new(), *g = pk_new(), *ro = pk_new(), *ri = pk_new();
  int it, i, mi, nv, map[ARPR_PACKET_MAX];
  float lo[3] = { -4, -4, -4 }, hi[3] = { 4, 4, 4 };
  gen_soup(&m, &r, 400, -5, 5, 0.8f);
  gen_box(&m, lo, hi, 2);
  s = tm_scene(&m, NULL);
  if (!s) goto done;
  for (it = 0; it < scaled(20, 6); it++) {
    int n = it % 2 ? ARPR_PACKET_MAX : 1 + rng_int(&r, ARPR_PACKET_MAX);
    pk_fill(p, &r, n, RK_MIXED, &m, it % 4);
    nv = 0;
    for (i = 0; i < n; i++) {
      int kind = it == 0 ? i % 14 : rng_int(&r, 20);
      float bad = rng_int(&r, 3) == 0 ? NAN : rng_int(&r, 2) ? INFINITY : -INFINITY;
      switch (kind) {
      case 0: p->ox[i] = bad; break;
      case 1: p->oy[i] = bad; break;
      case 2: p->oz[i] = bad; break;
      case 3: p->dx[i] = bad; break;
      case 4: p->dy[i] = bad; break;
      case 5: p->dz[i] = bad; break;
      case 6: p->dx[i] = p->dy[i] = p->dz[i] = 0; break;
      case 7: p->dx[i] = -0.0f; p->dy[i] = 0.0f; p->dz[i] = -0.0f; break;
      case 8: p->tmin[i] = 5; p->tmax[i] = 1; break;
      case 9: p->tmin[i] = NAN; break;
      case 10: p->tmax[i] = NAN; break;
      case 11: p->tmin[i] = p->tmax[i] = NAN; break;
      case 12: p->tmin[i] = 1e-3f; p->tmax[i] = 0; break;
      case 13: p->tmin[i] = INFINITY; p->tmax[i] = 1; break;
      default: map[nv] = i; valid->ox[nv] = p->ox[i]; valid->oy[nv] = p->oy[i]; valid->oz[nv] = p->oz[i];
        valid->dx[nv] = p->dx[i]; valid->dy[nv] = p->dy[i]; valid->dz[nv] = p->dz[i];
        valid->tmin[nv] = p->tmin[i]; valid->tmax[nv] = p->tmax[i]; nv++;
        continue;
      }
    }
    for (i = 0; i < n; i++) p->tri[i] = 0x12345u, p->occluded[i] = 7;
    if (nv) { valid->count = nv; trace_ref(s, valid, ri, ro); }
    for (mi = 0; mi < 6; mi++) {
      int j, v = 0;
      const char *mn = mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]);
      *g = *p;
      CHECK((mi == 5 ? arpr_intersect_reference(s, g) : arpr_intersect(s, g, all_modes[mi], NULL)) == ARPR_OK);
      for (j = 0; j < n; j++) {
        if (v < nv && map[v] == j) {
          CHECKF(g->tri[j] == ri->tri[v] && same_f(g->tmax[j], ri->tmax[v]) &&
                 (ri->tri[v] == ARPR_NO_HIT || (same_f(g->u[j], ri->u[v]) && same_f(g->v[j], ri->v[v]))),
                 "%s: valid ray %d beside invalid ones: tri %u t %a, alone tri %u t %a", mn, j, g->tri[j],
                 g->tmax[j], ri->tri[v], ri->tmax[v]);
          v++;
        } else {
          CHECKF(g->tri[j] == ARPR_NO_HIT && same_f(g->tmax[j], p->tmax[j]),
                 "%s: invalid ray %d: tri %u tmax %a (was %a)", mn, j, g->tri[j], g->tmax[j], p->tmax[j]);
          if (g->tri[j] != ARPR_NO_HIT) print_ray(p, j);
        }
      }
      *g = *p;
      CHECK((mi == 5 ? arpr_occluded_reference(s, g) : arpr_occluded(s, g, all_modes[mi], NULL)) == ARPR_OK);
      for (j = 0, v = 0; j < n; j++) {
        if (v < nv && map[v] == j) {
          CHECKF(g->occluded[j] == ro->occluded[v], "%s: occluded of valid ray %d: %d alone %d", mn, j,
                 g->occluded[j], ro->occluded[v]);
          v++;
        } else
          CHECKF(g->occluded[j] == 0, "%s: invalid ray %d occluded = %d", mn, j, g->occluded[j]);
      }
    }
  }
  arpr_scene_destroy(s);
done:
  free(p); free(valid); free(g); free(ro); free(ri);
  tm_free(&m);
}

/* ---- allocators ---- */
typedef struct counting {
  long calls, allocs, frees, fail_at, bad_frees;
  int always_fail, misalign;
  void *live[256];
  int nlive;
} counting;
static void *c_alloc(size_t size, void *user) {
  counting *c = (counting *)user;
  char *p;
  c->calls++;
  if (c->always_fail || c->calls == c->fail_at || c->nlive == 256) return NULL;
  p = (char *)malloc(size + 8);
  if (!p) return NULL;
  p += c->misalign ? 8 : 0;
  c->allocs++;
  c->live[c->nlive++] = p;
  return p;
}
static void c_free(void *ptr, void *user) {
  counting *c = (counting *)user;
  int i;
  if (!ptr) return;
  for (i = 0; i < c->nlive; i++)
    if (c->live[i] == ptr) break;
  if (i == c->nlive) { c->bad_frees++; return; }
  c->live[i] = c->live[--c->nlive];
  c->frees++;
  free((char *)ptr - (c->misalign ? 8 : 0));
}
static arpr_scene_options counted(counting *c) {
  arpr_scene_options o;
  memset(&o, 0, sizeof o);
  memset(c, 0, sizeof *c);
  o.allocator.alloc = c_alloc;
  o.allocator.free = c_free;
  o.allocator.user = c;
  return o;
}

void test_api_counting_allocator(void) {
  rng r = { 3003 };
  int mis;
  for (mis = 0; mis < 2; mis++) {
    tmesh m = { 0 };
    counting c;
    arpr_scene_options o = counted(&c);
    arpr_scene *s;
    arpr_packet *p = pk_new();
    c.misalign = mis;
    gen_soup(&m, &r, 5000, -10, 10, 0.5f);
    s = tm_scene(&m, &o);
    CHECKF(c.allocs >= 1, "the scene did not use the allocator (%ld allocations)", c.allocs);
    CHECKF(c.nlive >= 1, "no live block while the scene exists");
    if (s) {
      pk_fill(p, &r, ARPR_PACKET_MAX, RK_MIXED, &m, 0);
      check_modes(s, p, mis ? "8-byte aligned allocator" : "counting allocator", NULL);
    }
    arpr_scene_destroy(s);
    CHECKF(c.allocs == c.frees && c.nlive == 0 && c.bad_frees == 0,
           "allocs %ld frees %ld live %d foreign frees %ld", c.allocs, c.frees, c.nlive, c.bad_frees);
    free(p);
    tm_free(&m);
  }
}

void test_api_failing_allocator(void) {
  rng r = { 3004 };
  int v;
  for (v = 0; v < 3; v++) {
    tmesh m = { 0 };
    counting c;
    arpr_scene_options o = counted(&c);
    arpr_scene *s = NULL;
    long k, n;
    gen_soup(&m, &r, v == 0 ? 1 : v == 1 ? 100 : 20000, -10, 10, 0.5f);
    CHECK(arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o) == ARPR_OK);
    arpr_scene_destroy(s);
    n = c.calls;
    CHECKF(n >= 1 && c.nlive == 0, "calls %ld live %d", n, c.nlive);
    for (k = 1; k <= n + 1; k++) {
      arpr_status st;
      o = counted(&c);
      c.fail_at = k;
      s = (arpr_scene *)&sentinel;
      st = arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o);
      if (k <= n) {
        CHECKF(st == ARPR_ERR_OUT_OF_MEMORY && s == NULL, "allocation %ld of %ld failed: %s", k, n,
               arpr_status_string(st));
      } else {
        CHECKF(st == ARPR_OK && s != NULL, "all allocations succeeded: %s", arpr_status_string(st));
      }
      if (st == ARPR_OK) arpr_scene_destroy(s);
      CHECKF(c.nlive == 0 && c.bad_frees == 0, "failing allocation %ld: %d blocks leaked", k, c.nlive);
    }
    o = counted(&c);
    c.always_fail = 1;
    CHECK(arpr_scene_create(&s, m.p, m.nv, m.ix, m.nt, &o) == ARPR_ERR_OUT_OF_MEMORY && s == NULL);
    tm_free(&m);
  }
}

/* ---- statistics ---- */
#define NCOUNTERS (sizeof(arpr_stats) / sizeof(uint64_t))
static int stats_zero(const arpr_stats *s) {
  arpr_stats z;
  memset(&z, 0, sizeof z);
  return memcmp(&z, s, sizeof z) == 0;
}

void test_api_stats_basics(void) {
  arpr_stats a, b;
  uint64_t *pa = (uint64_t *)(void *)&a, *pb = (uint64_t *)(void *)&b;
  unsigned i;
  CHECK(sizeof(arpr_stats) % sizeof(uint64_t) == 0);
#ifdef ARPR_STATS
  CHECK(arpr_stats_enabled() == 1);
#else
  CHECK(arpr_stats_enabled() == 0);
#endif
  memset(&a, 0xAB, sizeof a);
  arpr_stats_reset(&a);
  CHECK(stats_zero(&a));
  for (i = 0; i < NCOUNTERS; i++) { pa[i] = i + 1; pb[i] = 1000u * i + ((uint64_t)1 << 40); }
  arpr_stats_add(&a, &b);
  for (i = 0; i < NCOUNTERS; i++)
    CHECKF(pa[i] == i + 1 + 1000u * i + ((uint64_t)1 << 40) && pb[i] == 1000u * i + ((uint64_t)1 << 40),
           "counter %u after add: %llu", i, (unsigned long long)pa[i]);
}

static void trace_stats(const arpr_scene *s, const arpr_packet *in, arpr_packet *out, int mode,
                        const arpr_trace_options *o, int occ, arpr_stats *st) {
  *out = *in;
  if (occ) CHECK(arpr_occluded_ex(s, out, (arpr_mode)mode, o, st) == ARPR_OK);
  else CHECK(arpr_intersect_ex(s, out, (arpr_mode)mode, o, st) == ARPR_OK);
}

void test_api_stats_counters(void) {
  rng r = { 3005 };
  tmesh m = { 0 };
  arpr_scene *s;
  arpr_packet *p = pk_new(), *g = pk_new(), *h = pk_new();
  int mi, occ, v, w, i, wide;
  arpr_scene_info in;
  gen_soup(&m, &r, 3000, -10, 10, 0.6f);
  s = tm_scene(&m, NULL);
  if (!s) goto done;
  arpr_scene_get_info(s, &in);
  wide = in.branching > 2;
  for (v = 0; v < 2; v++) {
    int valid;
    pk_fill(p, &r, ARPR_PACKET_MAX, v ? RK_INCOHERENT : RK_PINHOLE, &m, 0);
    p->dx[3] = NAN; p->tmin[200] = 7; p->tmax[200] = 1; /* two invalid rays */
    valid = ARPR_PACKET_MAX - 2;
    for (occ = 0; occ < 2; occ++)
      for (mi = 0; mi < 5; mi++)
        for (w = 0; w < 5; w++) {
          arpr_trace_options o = arpr_trace_options_default();
          arpr_stats st, st2;
          int mode = all_modes[mi];
          const char *mn = arpr_mode_name(all_modes[mi]);
          if (w) o.hybrid = 0; /* the packet mechanisms below (the hybrid traces incoherent packets ray by ray) */
          if (w == 1) o.reorder_threshold = 0;
          if (w == 2) o.reorder_threshold = 1;
          if (w == 3) o.all_hit = 0;
          if (w == 4) o.all_miss = 0;
          memset(&st, 0x11, sizeof st);
          st2 = st;
          trace_stats(s, p, h, mode, &o, occ, NULL);
          trace_stats(s, p, g, mode, &o, occ, &st);
          for (i = 0; i < p->count; i++)
            CHECKF(occ ? g->occluded[i] == h->occluded[i] : (g->tri[i] == h->tri[i] && same_f(g->tmax[i], h->tmax[i])),
                   "%s: results change with stats", mn);
          if (!arpr_stats_enabled()) {
            CHECKF(memcmp(&st, &st2, sizeof st) == 0, "%s: stats written without ARPR_STATS", mn);
            continue;
          }
          arpr_stats_reset(&st);
          trace_stats(s, p, g, mode, &o, occ, &st);
          st2 = st;
          trace_stats(s, p, g, mode, &o, occ, &st2); /* accumulates, deterministically */
          {
            const uint64_t *a = (const uint64_t *)(const void *)&st, *b = (const uint64_t *)(const void *)&st2;
            unsigned c;
            for (c = 0; c < NCOUNTERS; c++)
              CHECKF(b[c] == 2 * a[c], "%s: counter %u: %llu then %llu", mn, c, (unsigned long long)a[c],
                     (unsigned long long)b[c]);
          }
          CHECKF(st.rays == (uint64_t)valid, "%s: rays %llu want %d", mn, (unsigned long long)st.rays, valid);
          CHECKF(st.box_tests > 0 && st.triangle_tests > 0 && st.traversal_steps > 0 && st.primitive_visits > 0,
                 "%s occ %d: box %llu tri %llu steps %llu leaves %llu", mn, occ, (unsigned long long)st.box_tests,
                 (unsigned long long)st.triangle_tests, (unsigned long long)st.traversal_steps,
                 (unsigned long long)st.primitive_visits);
          CHECKF(st.interval_tests == st.allhit_tests + st.allmiss_tests, "%s: interval %llu != %llu + %llu", mn,
                 (unsigned long long)st.interval_tests, (unsigned long long)st.allhit_tests,
                 (unsigned long long)st.allmiss_tests);
          CHECK(st.allhit_success <= st.allhit_tests && st.allhit_wrong <= st.allhit_success);
          CHECK(st.allmiss_success <= st.allmiss_tests);
          if (mode == ARPR_MODE_SINGLE || mode == ARPR_MODE_SIMD)
            CHECKF(st.interval_tests == 0, "%s: %llu interval tests", mn, (unsigned long long)st.interval_tests);
          if (mode == ARPR_MODE_SINGLE || mode == ARPR_MODE_SIMD || mode == ARPR_MODE_PACKET ||
              (mode == ARPR_MODE_ADAPTIVE && w == 1))
            CHECKF(st.reorder_moves == 0 && st.compactions == 0, "%s w %d: %llu moves %llu compactions", mn, w,
                   (unsigned long long)st.reorder_moves, (unsigned long long)st.compactions);
          if (v == 1 && (mode == ARPR_MODE_EXACT || (mode == ARPR_MODE_ADAPTIVE && w == 2)))
            CHECKF(st.compactions > 0 && st.reorder_moves > 0, "%s w %d: incoherent rays never compacted", mn, w);
          if (mode == ARPR_MODE_ADAPTIVE && w == 0 && wide)
            CHECKF(v ? st.interval_tests == 0 && st.compactions == 0 : st.interval_tests > 0,
                   "adaptive, hybrid on, %s rays: %llu interval tests, %llu compactions", v ? "incoherent" : "camera",
                   (unsigned long long)st.interval_tests, (unsigned long long)st.compactions);
          if (mode == ARPR_MODE_ADAPTIVE && w == 3) CHECKF(st.allhit_tests == 0, "all-hit off but counted");
          if ((mode == ARPR_MODE_ADAPTIVE || mode == ARPR_MODE_PACKET) && w == 4)
            CHECKF(st.allmiss_tests == 0, "%s: all-miss off but counted", mn);
          if (mode == ARPR_MODE_ADAPTIVE)
            CHECKF(st.sim_box_scalar > 0 && st.sim_leaf_scalar > 0, "adaptive: no simulated-width counts");
          for (i = 0; i < ARPR_STATS_WIDTHS; i++) {
            uint64_t wd = 4u << i;
            CHECKF(st.sim_box_tests[i] <= (i ? st.sim_box_tests[i - 1] : st.sim_box_scalar) &&
                   st.sim_box_tests[i] * wd >= st.sim_box_scalar && (st.sim_box_scalar == 0 || st.sim_box_tests[i] > 0),
                   "%s: sim_box_tests[%d] %llu (scalar %llu)", mn, i, (unsigned long long)st.sim_box_tests[i],
                   (unsigned long long)st.sim_box_scalar);
            CHECKF(st.sim_leaf_tests[i] <= (i ? st.sim_leaf_tests[i - 1] : st.sim_leaf_scalar) &&
                   st.sim_leaf_tests[i] * wd >= st.sim_leaf_scalar && (st.sim_leaf_scalar == 0 || st.sim_leaf_tests[i] > 0),
                   "%s: sim_leaf_tests[%d] %llu (scalar %llu)", mn, i, (unsigned long long)st.sim_leaf_tests[i],
                   (unsigned long long)st.sim_leaf_scalar);
          }
        }
  }
  arpr_scene_destroy(s);
done:
  free(p); free(g); free(h);
  tm_free(&m);
}

/* trace options out of their ranges: ARPR_ERR_BAD_OPTION, packet untouched
   (tri stays as the caller left it); the edges of the ranges are accepted */
void test_api_bad_trace_options(void) {
  arpr_scene *s = NULL;
  arpr_packet *p = pk_new();
  float o3[3] = { 0.2f, 0.2f, -1 }, d[3] = { 0, 0, 1 };
  int v;
  CHECK(arpr_scene_create(&s, pos4, 4, idx1, 1, NULL) == ARPR_OK);
  if (!s) { free(p); return; }
  p->count = 1;
  pk_ray(p, 0, o3, d, 0, INFINITY);
  for (v = 0; v < 16; v++) {
    arpr_trace_options o = arpr_trace_options_default();
    int bad = v < 9;
    arpr_status st;
    switch (v) {
    case 0: o.reorder_threshold = NAN; break;
    case 1: o.reorder_threshold = -0.01f; break;
    case 2: o.reorder_threshold = 1.01f; break;
    case 3: o.usefulness_k = -1; break;
    case 4: o.usefulness_k = NAN; break;
    case 5: o.recompute = (arpr_recompute)3; break;
    case 6: o.recompute = (arpr_recompute)-1; break;
    case 7: o.switch_to_simd = -1; break;
    case 8: o.switch_to_simd = ARPR_PACKET_MAX + 1; break;
    case 9: o.reorder_threshold = 0; break;
    case 10: o.reorder_threshold = 1; break;
    case 11: o.usefulness_k = 0; break;
    case 12: o.switch_to_simd = 0; break;
    case 13: o.switch_to_simd = ARPR_PACKET_MAX; break;
    case 14: o.recompute = ARPR_RECOMPUTE_NONE; break;
    default: break;
    }
    p->tri[0] = 12345;
    st = arpr_intersect_ex(s, p, ARPR_MODE_ADAPTIVE, &o, NULL);
    CHECKF(bad ? st == ARPR_ERR_BAD_OPTION : st == ARPR_OK, "variant %d: %s", v, arpr_status_string(st));
    if (bad) CHECKF(p->tri[0] == 12345, "variant %d: a refused call wrote the packet", v);
    else CHECKF(p->tri[0] == 0, "variant %d: tri %u", v, p->tri[0]);
    CHECK((arpr_occluded_ex(s, p, ARPR_MODE_PACKET, &o, NULL) == ARPR_ERR_BAD_OPTION) == bad);
  }
  arpr_scene_destroy(s);
  free(p);
}

/* ---- tracers ---- */
/* arpr_tracer_create / _destroy through the allocator given (counted: one
   block, freed), its statuses, and traces through one tracer against
   arpr_intersect_ex / arpr_occluded_ex: every output field of the packet
   and every counter the same, bit for bit, in every mode with the default
   and the paper's options (hybrid 0), on a plain scene and on an instance
   scene of it, the one tracer reused for all. */
static void tracer_same(arpr_tracer *t, const arpr_scene *s, const arpr_packet *in, const char *what, long *hits) {
  arpr_packet *a = pk_new(), *b = pk_new();
  int mi, occ, hy;
  for (hy = 0; hy < 2; hy++)
    for (occ = 0; occ < 2; occ++)
      for (mi = 0; mi < 6; mi++) {
        arpr_mode m = mi < 5 ? all_modes[mi] : ARPR_MODE_AUTO;
        arpr_trace_options o = arpr_trace_options_default();
        arpr_stats sa, sb;
        int i;
        o.hybrid = hy;
        arpr_stats_reset(&sa); arpr_stats_reset(&sb);
        *a = *in; *b = *in;
        if (occ) {
          CHECK(arpr_occluded_ex(s, a, m, &o, &sa) == ARPR_OK);
          CHECK(arpr_tracer_occluded(t, s, b, m, &o, &sb) == ARPR_OK);
        } else {
          CHECK(arpr_intersect_ex(s, a, m, &o, &sa) == ARPR_OK);
          CHECK(arpr_tracer_intersect(t, s, b, m, &o, &sb) == ARPR_OK);
        }
        CHECKF(memcmp(a, b, sizeof *a) == 0, "%s: tracer %s%s hybrid %d: the packet differs", what,
               arpr_mode_name(m), occ ? " occluded" : "", hy);
        CHECKF(memcmp(&sa, &sb, sizeof sa) == 0, "%s: tracer %s%s hybrid %d: the counters differ", what,
               arpr_mode_name(m), occ ? " occluded" : "", hy);
        for (i = 0; i < in->count; i++) *hits += occ ? b->occluded[i] : b->tri[i] != ARPR_NO_HIT;
      }
  free(a); free(b);
}

void test_api_tracer(void) {
  rng r = { 3311 };
  tmesh m = { 0 };
  counting c;
  arpr_scene_options so = counted(&c);
  arpr_allocator al = so.allocator;
  arpr_scene *s = NULL, *is = NULL;
  arpr_tracer *t = NULL;
  arpr_packet *p = pk_new();
  arpr_instance inst[2];
  long hits = 0, ihits = 0;
  int k;
  /* statuses: a NULL out, a failing allocator (*out cleared), NULL tracer, scene, packet; a bad mode */
  CHECK(arpr_tracer_create(NULL, NULL) == ARPR_ERR_NULL);
  { /* an allocator with only one of its functions, as a scene's: refused (found from outside: the
       tracer took it and freed with the other allocator's free) */
    arpr_allocator half = al;
    half.free = NULL;
    t = (arpr_tracer *)&c;
    CHECK(arpr_tracer_create(&t, &half) == ARPR_ERR_BAD_OPTION && t == NULL);
    half = al;
    half.alloc = NULL;
    CHECK(arpr_tracer_create(&t, &half) == ARPR_ERR_BAD_OPTION && t == NULL);
    CHECKF(c.calls == 0, "a refused allocator was called %ld times", c.calls);
  }
  t = (arpr_tracer *)&c;
  c.always_fail = 1;
  CHECK(arpr_tracer_create(&t, &al) == ARPR_ERR_OUT_OF_MEMORY && t == NULL);
  CHECKF(c.calls == 1 && c.nlive == 0, "failing create: %ld calls, %d live", c.calls, c.nlive);
  c.always_fail = 0;
  CHECK(arpr_tracer_create(&t, &al) == ARPR_OK && t != NULL);
  CHECKF(c.allocs == 1 && c.nlive == 1, "create: %ld allocations, %d live", c.allocs, c.nlive);
  gen_soup(&m, &r, 2000, -1, 1, 0.2f);
  s = tm_scene(&m, NULL);
  CHECK(s != NULL);
  pk_fill(p, &r, 100, RK_INCOHERENT, &m, 0);
  CHECK(arpr_tracer_intersect(NULL, s, p, ARPR_MODE_SINGLE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_tracer_occluded(NULL, s, p, ARPR_MODE_SINGLE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_tracer_intersect(t, NULL, p, ARPR_MODE_SINGLE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_tracer_occluded(t, s, NULL, ARPR_MODE_SINGLE, NULL, NULL) == ARPR_ERR_NULL);
  CHECK(arpr_tracer_intersect(t, s, p, (arpr_mode)ARPR_MODE_COUNT, NULL, NULL) == ARPR_ERR_BAD_MODE);
  if (s) {
    for (k = 0; k < 2; k++) {
      memset(&inst[k], 0, sizeof inst[k]);
      inst[k].scene = s;
      inst[k].transform[0] = inst[k].transform[5] = inst[k].transform[10] = 1;
      inst[k].transform[3] = k ? 0.5f : 0; /* the second moved along x */
      inst[k].id = (uint32_t)k;
      inst[k].mask = 0xFFFFFFFFu;
    }
    CHECK(arpr_scene_create_instances(&is, inst, 2, NULL) == ARPR_OK);
    for (k = 0; k < 2; k++) {
      pk_fill(p, &r, ARPR_PACKET_MAX, k ? RK_INCOHERENT : RK_PINHOLE, &m, 0);
      tracer_same(t, s, p, k ? "plain, incoherent" : "plain, pinhole", &hits);
      if (is) tracer_same(t, is, p, k ? "instances, incoherent" : "instances, pinhole", &ihits);
    }
    CHECKF(hits > 0 && ihits > 0, "hits: plain %ld, instances %ld: the cases did not happen", hits, ihits);
  }
  arpr_tracer_destroy(t);
  arpr_tracer_destroy(NULL);
  CHECKF(c.frees == 1 && c.nlive == 0 && c.bad_frees == 0, "destroy: %ld frees, %d live, %ld foreign", c.frees,
         c.nlive, c.bad_frees);
  arpr_scene_destroy(is);
  arpr_scene_destroy(s);
  tm_free(&m);
  free(p);
}

/* arpr_hit_origin with finite barycentrics far outside the triangle: the
   point overflows float (u = 1e30 on vertices of 1e12; found from outside,
   it returned ARPR_OK with an infinite origin): ARPR_ERR_NONFINITE and out
   untouched, as arpr_instance_hit_origin (on a degenerate triangle as
   well); the same call with barycentrics in range still gives a finite
   origin off the plane. */
void test_api_hit_origin_overflow(void) {
  static const float pos[] = { 0, 0, 0, 1e12f, 0, 0, 0, 1e12f, 0, 5e11f, 0, 0 };
  static const uint32_t idx[] = { 0, 1, 2, 0, 1, 3 }; /* triangle 1: degenerate (a line) */
  float dir[3] = { 0, 0, 1 }, out[3] = { 7, 8, 9 };
  arpr_scene *s = NULL;
  int k;
  CHECK(arpr_scene_create(&s, pos, 4, idx, 2, NULL) == ARPR_OK);
  if (!s) return;
  for (k = 0; k < 2; k++) { /* a triangle, and one with no plane to leave */
    CHECK(arpr_hit_origin(s, (uint32_t)k, 1e30f, 0, dir, out) == ARPR_ERR_NONFINITE);
    CHECKF(out[0] == 7 && out[1] == 8 && out[2] == 9, "tri %d: out written: %g %g %g", k, out[0], out[1], out[2]);
  }
  CHECK(arpr_hit_origin(s, 0, 0.25f, 0.25f, dir, out) == ARPR_OK);
  CHECKF(out[0] > 0 && out[0] < 1e12f && out[2] > 0 && out[2] < INFINITY, "origin %g %g %g", out[0], out[1], out[2]);
  arpr_scene_destroy(s);
}
