/* bench_embree.c - Embree on the bench's captured rays, beside arpr's modes.

   build/bench_embree [--scenes-dir DIR] [--scenes a,b] [--res WxH]
       [--repeats N] [--out-md FILE] [--json]

   Per scene and workload (the bench's nine): capture the rays of one render
   (bench/capture.h, the same cameras as build/bench), then time, modes
   interleaved across repeats, one thread:
     Embree per ray   rtcIntersect1 / rtcOccluded1
     Embree 16-wide   rtcIntersect16 / rtcOccluded16 (each 256-ray packet as
                      16 groups of 16 in the renderer's order)
     Embree stream    rtcIntersect1M / rtcOccluded1M (Embree 3 only; Embree 4
                      removed the stream calls), COHERENT context flag for
                      primary packets, INCOHERENT for the rest
     arpr             SINGLE, SIMD, PACKET, ADAPTIVE, EXACT, AUTO (the default
                      options), ADAPTIVE with hybrid = 0 (every packet the
                      paper's way), and the stream
                      calls (arpr_intersect_stream/arpr_occluded_stream, each
                      class of packets - primary, shadow rays of one bounce,
                      bounce k - as one stream): sorted with AUTO, unsorted
                      with AUTO, sorted with ADAPTIVE; every stream answer
                      is checked bit for bit first
   --switch N sets switch_to_simd of arpr's options, --only i,j,... times
   only those methods (0-12, in the order of the table's columns).
   Each time includes loading the rays from the capture into the API's
   structures. Hit agreement: the share of rays where Embree's primID (or a
   miss) equals arpr SINGLE's triangle id, and occlusion flags agree.
   Embree: default scene flags and build quality (not ROBUST), device
   "threads=1" (plus ",isa=..." with --isa, e.g. --isa sse4.2). Built only
   when Embree is installed (make bench-embree).

   --one-ray: instead, one ray per call only, side by side per workload:
   rtcIntersect1/rtcOccluded1 against arpr_intersect1/arpr_occluded1 (the
   wide tree: the default scene), arpr_intersect1/arpr_occluded1 on a
   branching-2 scene (the binary traversal, as SINGLE was before the wide
   tree), SINGLE on the captured packets, and rtcIntersect1/rtcOccluded1 on
   a second Embree scene with RTC_SCENE_FLAG_ROBUST (watertight triangles,
   conservative boxes: the class of answers arpr gives); Mrays/s of
   intersection and of occlusion rays separately, ratios and their
   geometric means over the workloads; build seconds and bytes per
   triangle (Embree's through its device memory monitor, its vertex and
   index buffers included, as arpr's include its copies). Every arpr answer
   is checked against the capture's reference (SINGLE) first, bit for bit. */
#define _POSIX_C_SOURCE 200809L
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "obj.h"
#include "workloads.h"

#include "bench.h"
#include "capture.h"

#ifndef BENCH_EMBREE_VERSION
#define BENCH_EMBREE_VERSION 3
#endif
#if BENCH_EMBREE_VERSION >= 4
#include <embree4/rtcore.h>
#else
#include <embree3/rtcore.h>
#endif

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef struct RTCRay RTCRay;
typedef struct RTCRayHit RTCRayHit;
typedef struct RTCRay16 RTCRay16;
typedef struct RTCRayHit16 RTCRayHit16;

#if RTC_VERSION_MAJOR >= 4
#define HAVE_STREAM 0
#else
#define HAVE_STREAM 1
#endif

#define NMETH 13 /* E1, E16, EM, SINGLE, SIMD, PACKET, ADAPTIVE, EXACT, AUTO, ADAPTIVE hybrid off,
                    stream sorted (AUTO), stream unsorted (AUTO), stream sorted ADAPTIVE */
#define MAXREP 16
static const char *const meth_label[NMETH] = {"Embree 1", "Embree 16", "Embree stream", "SINGLE",
                                              "SIMD",     "PACKET",    "ADAPTIVE",      "EXACT",
                                              "AUTO",     "ADAPTIVE hybrid off", "stream sorted AUTO",
                                              "stream unsorted AUTO", "stream sorted ADAPTIVE"};
static const arpr_mode amode[5] = {ARPR_MODE_SINGLE, ARPR_MODE_SIMD, ARPR_MODE_PACKET, ARPR_MODE_ADAPTIVE,
                                   ARPR_MODE_EXACT};

typedef struct workload { wl_workload w; int bounces; } workload;
static const workload wls[9] = {{WL_SPECULAR, 2}, {WL_SPECULAR, 5}, {WL_SPECULAR, 10},
                                {WL_GLOSSY, 0},   {WL_GLOSSY, 1},   {WL_GLOSSY, 2},
                                {WL_DIFFUSE, 0},  {WL_DIFFUSE, 1},  {WL_DIFFUSE, 2}};

/* the bench's cameras (bench.c's scene_defs) */
typedef struct scene_def { const char *name, *file; int has_camera; float camera[7]; } scene_def;
static const scene_def defs[] = {
    {"sponza", "sponza/sponza.obj", 1, {-13.0f, 2.0f, 0.0f, 17.0f, 4.5f, 0.0f, 65.0f}},
    {"sibenik", "sibenik/sibenik.obj", 1, {-17.0f, -11.5f, 0.0f, 20.0f, -7.0f, 0.0f, 65.0f}},
    {"conference", "conference/conference.obj", 1, {1550.0f, 400.0f, 550.0f, 200.0f, 100.0f, -500.0f, 60.0f}},
    {"atrium", "atrium.obj", 0, {0, 0, 0, 0, 0, 0, 0}},
};

static struct {
  const char *dir, *out_md, *isa;
  char scenes[256];
  int width, height, repeats, json, one_ray, switch_n, builds; /* builds: --builds N, build times only */ /* switch_n: switch_to_simd of arpr's options (0: default) */
  unsigned only; /* --only i,j,...: the methods timed (bit mask; 0: all) */
} O;

static char *md;
static size_t md_len, md_cap;
static void out(const char *fmt, ...) {
  char tmp[4096];
  va_list ap;
  int n;
  va_start(ap, fmt);
  n = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if ((size_t)n >= sizeof tmp) n = (int)sizeof tmp - 1;
  fputs(tmp, stdout);
  if (md_len + (size_t)n + 1 > md_cap) {
    md_cap = (md_cap ? md_cap * 2 : 65536) + (size_t)n;
    md = (char *)realloc(md, md_cap);
    if (!md) exit(1);
  }
  memcpy(md + md_len, tmp, (size_t)n + 1);
  md_len += (size_t)n;
}

typedef struct meas { double v[MAXREP]; int n; } meas;
static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}
static double med(const meas *m) {
  double t[MAXREP];
  if (!m->n) return NAN;
  memcpy(t, m->v, (size_t)m->n * sizeof(double));
  qsort(t, (size_t)m->n, sizeof(double), cmp_d);
  return m->n % 2 ? t[m->n / 2] : 0.5 * (t[m->n / 2 - 1] + t[m->n / 2]);
}
static double spread(const meas *m) {
  double lo = INFINITY, hi = -INFINITY, d = med(m);
  int i;
  if (m->n < 2 || !(d > 0)) return 0.0;
  for (i = 0; i < m->n; i++) { if (m->v[i] < lo) lo = m->v[i]; if (m->v[i] > hi) hi = m->v[i]; }
  return 100.0 * (hi - lo) / d;
}

/* ---- Embree calls ---- */
static RTCRayHit SRH[ARPR_PACKET_MAX];
static RTCRay SRY[ARPR_PACKET_MAX];
static struct { RTCRayHit16 rh; RTCRay16 r; int valid[16]; } E16;
static uint32_t e_tri[ARPR_PACKET_MAX];
static uint8_t e_occ[ARPR_PACKET_MAX];

static void fill_ray(RTCRay *y, const bench_rays *r, size_t j) {
  y->org_x = r->ox[j]; y->org_y = r->oy[j]; y->org_z = r->oz[j]; y->tnear = r->tmin[j];
  y->dir_x = r->dx[j]; y->dir_y = r->dy[j]; y->dir_z = r->dz[j]; y->time = 0.0f;
  y->tfar = r->tmax[j]; y->mask = 0xFFFFFFFFu; y->id = 0; y->flags = 0;
}

#if RTC_VERSION_MAJOR >= 4
#define E_INTERSECT1(sc, rh) rtcIntersect1(sc, rh, NULL)
#define E_OCCLUDED1(sc, y) rtcOccluded1(sc, y, NULL)
#define E_INTERSECT16(v, sc, rh) rtcIntersect16(v, sc, rh, NULL)
#define E_OCCLUDED16(v, sc, y) rtcOccluded16(v, sc, y, NULL)
#else
static struct RTCIntersectContext CTX;
#define E_INTERSECT1(sc, rh) rtcIntersect1(sc, &CTX, rh)
#define E_OCCLUDED1(sc, y) rtcOccluded1(sc, &CTX, y)
#define E_INTERSECT16(v, sc, rh) rtcIntersect16(v, sc, &CTX, rh)
#define E_OCCLUDED16(v, sc, y) rtcOccluded16(v, sc, &CTX, y)
#endif

/* traces packet k with method meth (0..2); answers into e_tri / e_occ */
static void e_packet(RTCScene sc, const bench_rays *r, size_t k, int meth) {
  size_t f = r->pk_first[k], n = r->pk_count[k], i, g, l;
  int occl = r->pk_occl[k];
  if (meth == 0) {
    for (i = 0; i < n; i++) {
      if (occl) {
        RTCRay y;
        fill_ray(&y, r, f + i);
        E_OCCLUDED1(sc, &y);
        e_occ[i] = y.tfar < 0.0f;
      } else {
        RTCRayHit rh;
        fill_ray(&rh.ray, r, f + i);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID; rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        E_INTERSECT1(sc, &rh);
        e_tri[i] = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? ARPR_NO_HIT : rh.hit.primID;
      }
    }
  } else if (meth == 1) {
    for (g = 0; g < n; g += 16) {
      size_t m = n - g < 16 ? n - g : 16;
      RTCRay16 *q = occl ? &E16.r : &E16.rh.ray;
      for (l = 0; l < 16; l++) {
        size_t j = f + g + (l < m ? l : 0);
        E16.valid[l] = l < m ? -1 : 0;
        q->org_x[l] = r->ox[j]; q->org_y[l] = r->oy[j]; q->org_z[l] = r->oz[j]; q->tnear[l] = r->tmin[j];
        q->dir_x[l] = r->dx[j]; q->dir_y[l] = r->dy[j]; q->dir_z[l] = r->dz[j]; q->time[l] = 0.0f;
        q->tfar[l] = r->tmax[j]; q->mask[l] = 0xFFFFFFFFu; q->id[l] = 0; q->flags[l] = 0;
        if (!occl) { E16.rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID; E16.rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID; }
      }
      if (occl) {
        E_OCCLUDED16(E16.valid, sc, &E16.r);
        for (l = 0; l < m; l++) e_occ[g + l] = E16.r.tfar[l] < 0.0f;
      } else {
        E_INTERSECT16(E16.valid, sc, &E16.rh);
        for (l = 0; l < m; l++)
          e_tri[g + l] = E16.rh.hit.geomID[l] == RTC_INVALID_GEOMETRY_ID ? ARPR_NO_HIT : E16.rh.hit.primID[l];
      }
    }
  } else {
#if HAVE_STREAM
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = r->pk_kind[k] == WL_KIND_PRIMARY ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                                                 : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    if (occl) {
      for (i = 0; i < n; i++) fill_ray(&SRY[i], r, f + i);
      rtcOccluded1M(sc, &ctx, SRY, (unsigned)n, sizeof(RTCRay));
      for (i = 0; i < n; i++) e_occ[i] = SRY[i].tfar < 0.0f;
    } else {
      for (i = 0; i < n; i++) {
        fill_ray(&SRH[i].ray, r, f + i);
        SRH[i].hit.geomID = RTC_INVALID_GEOMETRY_ID; SRH[i].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect1M(sc, &ctx, SRH, (unsigned)n, sizeof(RTCRayHit));
      for (i = 0; i < n; i++)
        e_tri[i] = SRH[i].hit.geomID == RTC_INVALID_GEOMETRY_ID ? ARPR_NO_HIT : SRH[i].hit.primID;
    }
#endif
  }
}

static double e_pass(RTCScene sc, const bench_rays *r, const cap_kind_index *ki, int meth, double ks[BENCH_KINDS]) {
  double tot = 0.0;
  int j;
  for (j = 0; j < BENCH_KINDS; j++) {
    size_t a;
    double t0;
    ks[j] = 0.0;
    if (ki->start[j] == ki->start[j + 1]) continue;
    t0 = bench_now();
    for (a = ki->start[j]; a < ki->start[j + 1]; a++) e_packet(sc, r, ki->idx[a], meth);
    ks[j] = bench_now() - t0;
    tot += ks[j];
  }
  return tot;
}

static arpr_packet PK;

/* ---- arpr's stream calls: each class of packets (a kind; shadow rays per
   bounce depth) of the capture as one stream, in capture order ---- */
typedef struct sbatch { size_t a0, a1, n; int kind, occl; } sbatch;
static size_t *S_pk;     /* packet indices, by class */
static sbatch S_b[128];
static int S_nb;
static arpr_ray *S_ray;
static arpr_hit *S_hit;
static uint8_t *S_occ;

static void s_build(const bench_rays *r) {
  size_t k, a = 0, maxn = 0;
  int c;
  free(S_pk);
  S_pk = (size_t *)malloc((r->npk + 1) * sizeof(size_t));
  S_nb = 0;
  for (c = 0; c < 128; c++) {
    sbatch b;
    b.a0 = a; b.n = 0; b.kind = 0; b.occl = 0;
    for (k = 0; k < r->npk; k++)
      if (r->pk_class[k] == c) { S_pk[a++] = k; b.n += r->pk_count[k]; b.kind = r->pk_kind[k]; b.occl = r->pk_occl[k]; }
    b.a1 = a;
    if (b.n) { S_b[S_nb++] = b; if (b.n > maxn) maxn = b.n; }
  }
  free(S_ray); free(S_hit); free(S_occ);
  S_ray = (arpr_ray *)malloc((maxn + 1) * sizeof(arpr_ray));
  S_hit = (arpr_hit *)malloc((maxn + 1) * sizeof(arpr_hit));
  S_occ = (uint8_t *)malloc(maxn + 1);
}

/* batch b's rays into S_ray (capture order) */
static void s_load(const bench_rays *r, const sbatch *b) {
  size_t a, i, n = 0;
  for (a = b->a0; a < b->a1; a++) {
    size_t k = S_pk[a], f = r->pk_first[k];
    for (i = 0; i < r->pk_count[k]; i++, n++) {
      arpr_ray *q = &S_ray[n];
      size_t j = f + i;
      q->org[0] = r->ox[j]; q->org[1] = r->oy[j]; q->org[2] = r->oz[j]; q->tmin = r->tmin[j];
      q->dir[0] = r->dx[j]; q->dir[1] = r->dy[j]; q->dir[2] = r->dz[j]; q->tmax = r->tmax[j];
    }
  }
}

/* arpr options of the run (--switch) */
static arpr_trace_options a_opt(int hybrid_off, int sort) {
  arpr_trace_options o = arpr_trace_options_default();
  if (O.switch_n) o.switch_to_simd = O.switch_n;
  if (hybrid_off) o.hybrid = 0;
  o.stream_sort = sort;
  return o;
}

/* stream method m (10 sorted AUTO, 11 unsorted AUTO, 12 sorted ADAPTIVE) on batch b */
static void s_trace(const arpr_scene *sc, const bench_rays *r, const sbatch *b, int m) {
  arpr_trace_options o = a_opt(0, m != 11);
  arpr_mode mode = m == 12 ? ARPR_MODE_ADAPTIVE : ARPR_MODE_AUTO;
  arpr_status e;
  s_load(r, b);
  e = b->occl ? arpr_occluded_stream(sc, S_ray, S_occ, b->n, mode, &o, NULL)
              : arpr_intersect_stream(sc, S_ray, S_hit, b->n, mode, &o, NULL);
  if (e != ARPR_OK) { fprintf(stderr, "bench_embree: stream: %s\n", arpr_status_string(e)); exit(1); }
}

/* answers of stream method m differing from the capture's reference */
static uint64_t s_check(const arpr_scene *sc, const bench_rays *r, int m) {
  uint64_t bad = 0;
  int bi;
  for (bi = 0; bi < S_nb; bi++) {
    size_t a, i, n = 0;
    s_trace(sc, r, &S_b[bi], m);
    for (a = S_b[bi].a0; a < S_b[bi].a1; a++) {
      size_t k = S_pk[a], f = r->pk_first[k];
      for (i = 0; i < r->pk_count[k]; i++, n++) {
        uint32_t tb;
        memcpy(&tb, &S_hit[n].t, 4);
        bad += S_b[bi].occl ? S_occ[n] != r->ref_occ[f + i] : (S_hit[n].tri != r->ref_tri[f + i] || tb != r->ref_t[f + i]);
      }
    }
  }
  return bad;
}

static double s_pass(const arpr_scene *sc, const bench_rays *r, int m, double ks[BENCH_KINDS]) {
  double tot = 0.0;
  int bi, j;
  for (j = 0; j < BENCH_KINDS; j++) ks[j] = 0.0;
  for (bi = 0; bi < S_nb; bi++) {
    double t0 = bench_now(), t;
    s_trace(sc, r, &S_b[bi], m);
    t = bench_now() - t0;
    if (S_b[bi].kind < BENCH_KINDS) ks[S_b[bi].kind] += t;
    tot += t;
  }
  return tot;
}

/* one timed pass of arpr method m (3..12) */
static double a_pass(const arpr_scene *sc, const bench_rays *r, const cap_kind_index *ki, int m, double ks[BENCH_KINDS]) {
  arpr_trace_options o = a_opt(m == 9, 1);
  if (m >= 10) return s_pass(sc, r, m, ks);
  if (m == 8) return cap_time_pass(sc, r, ki, ARPR_MODE_AUTO, &o, ks, &PK);
  if (m == 9) return cap_time_pass(sc, r, ki, ARPR_MODE_ADAPTIVE, &o, ks, &PK);
  return cap_time_pass(sc, r, ki, amode[m - 3], &o, ks, &PK);
}

static void run_scene(RTCDevice dev, const scene_def *d) {
  char path[1024], err[2048];
  wl_scene ws;
  RTCScene sc;
  RTCGeometry g;
  float *vb;
  unsigned *ib;
  double t0, build_s;
  int w, rep, m, j;
  static meas T[9][NMETH], K[9][NMETH][BENCH_KINDS];
  static double agree[9][3], agree_occ[9][3];
  static uint64_t nrays[9], kr[9][BENCH_KINDS];
  double gm[NMETH][2];
  struct stat sb;
  memset(T, 0, sizeof T); memset(K, 0, sizeof K);
  if (!strcmp(d->name, "atrium")) snprintf(path, sizeof path, "scenes/atrium.obj");
  else snprintf(path, sizeof path, "%s/%s", O.dir, d->file);
  if (stat(path, &sb) != 0) { fprintf(stderr, "bench_embree: %s: no such file\n", path); exit(1); }
  fprintf(stderr, "bench_embree: %s: loading\n", d->name);
  if (wl_scene_load(&ws, path, NULL, err, sizeof err)) { fprintf(stderr, "bench_embree: %s\n", err); exit(1); }
  t0 = bench_now();
  sc = rtcNewScene(dev);
  g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  vb = (float *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                        ws.mesh.vertex_count);
  ib = (unsigned *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                           ws.mesh.triangle_count);
  memcpy(vb, ws.mesh.positions, (size_t)ws.mesh.vertex_count * 3 * sizeof(float));
  memcpy(ib, ws.mesh.indices, (size_t)ws.mesh.triangle_count * 3 * sizeof(unsigned));
  rtcCommitGeometry(g);
  rtcAttachGeometry(sc, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(sc);
  build_s = bench_now() - t0;
  for (w = 0; w < 9; w++) {
    bench_rays r;
    cap_kind_index ki;
    wl_config cfg;
    double ks[BENCH_KINDS];
    size_t k, i;
    wl_config_default(&cfg);
    cfg.width = O.width; cfg.height = O.height; cfg.threads = 1;
    cfg.workload = wls[w].w; cfg.bounces = wls[w].bounces;
    if (d->has_camera) { cfg.has_camera = 1; memcpy(cfg.camera, d->camera, sizeof cfg.camera); }
    fprintf(stderr, "bench_embree: %s %s-%d\n", d->name, wl_workload_name(wls[w].w), wls[w].bounces);
    if (cap_capture(&ws, &cfg, &r, &PK)) exit(1);
    nrays[w] = r.n;
    memcpy(kr[w], r.kind_rays, sizeof r.kind_rays);
    cap_kind_index_build(&ki, &r);
    s_build(&r);
    for (m = 10; m < NMETH; m++) {
      uint64_t bad = s_check(ws.scene, &r, m);
      if (bad) { fprintf(stderr, "bench_embree: %s: %llu answers differ from the reference\n", meth_label[m],
                         (unsigned long long)bad); exit(1); }
    }
    for (m = 0; m < 3; m++) { /* hit agreement */
      uint64_t same = 0, n_int = 0, same_o = 0, n_occ = 0;
      if (m == 2 && !HAVE_STREAM) { agree[w][m] = agree_occ[w][m] = NAN; continue; }
      for (k = 0; k < r.npk; k++) {
        size_t f = r.pk_first[k];
        e_packet(sc, &r, k, m);
        for (i = 0; i < r.pk_count[k]; i++) {
          if (r.pk_occl[k]) { n_occ++; same_o += e_occ[i] == (r.ref_occ[f + i] != 0); }
          else { n_int++; same += e_tri[i] == r.ref_tri[f + i]; }
        }
      }
      agree[w][m] = n_int ? 100.0 * (double)same / (double)n_int : NAN;
      agree_occ[w][m] = n_occ ? 100.0 * (double)same_o / (double)n_occ : NAN;
    }
    for (rep = 0; rep < O.repeats; rep++)
      for (m = 0; m < NMETH; m++) {
        int mm = (m + rep) % NMETH;
        double t;
        if (mm == 2 && !HAVE_STREAM) continue;
        if (O.only && !((O.only >> mm) & 1u)) continue;
        if (mm == 3 && rep >= 2) continue; /* SINGLE: two repeats */
        t = mm < 3 ? e_pass(sc, &r, &ki, mm, ks) : a_pass(ws.scene, &r, &ki, mm, ks);
        if (T[w][mm].n < MAXREP) T[w][mm].v[T[w][mm].n++] = t;
        for (j = 0; j < BENCH_KINDS; j++)
          if (K[w][mm][j].n < MAXREP) K[w][mm][j].v[K[w][mm][j].n++] = ks[j];
      }
    if (O.json)
      for (m = 0; m < NMETH; m++)
        if (T[w][m].n)
          printf("{\"scene\":\"%s\",\"what\":\"embree_compare\",\"workload\":\"%s\",\"bounces\":%d,"
                 "\"method\":\"%s\",\"rays\":%llu,\"median_s\":%.6f,\"spread_pct\":%.2f}\n",
                 d->name, wl_workload_name(wls[w].w), wls[w].bounces, meth_label[m],
                 (unsigned long long)r.n, med(&T[w][m]), spread(&T[w][m]));
    free(ki.idx);
    cap_free(&r);
  }
  out("\n### %s (%u triangles; Embree build %.3f s with threads=1, arpr %.3f s)\n\n", d->name,
      ws.info.triangle_count, build_s, ws.info.build_seconds);
  out("Seconds to trace all captured rays of one frame (median of %d; SINGLE of up to 2), and the "
      "hit agreement with arpr SINGLE (same triangle id / same occlusion flag).\n\n", O.repeats);
  out("| workload | rays |");
  for (m = 0; m < NMETH; m++) out(" %s |", meth_label[m]);
  out(" best Embree / ADAPTIVE | best Embree / best arpr | agreement tri (1/16/stream) | agreement occl |\n|---|--:|");
  for (m = 0; m < NMETH + 4; m++) out("--:|");
  out("\n");
  memset(gm, 0, sizeof gm);
  for (w = 0; w < 9; w++) {
    double be = INFINITY, ba = INFINITY;
    out("| %s-%d | %.2fM |", wl_workload_name(wls[w].w), wls[w].bounces, 1e-6 * (double)nrays[w]);
    for (m = 0; m < NMETH; m++) {
      if (!T[w][m].n) { out(" n/a |"); continue; }
      out(" %.3f ±%.0f%% |", med(&T[w][m]), spread(&T[w][m]));
      if (m < 3 && med(&T[w][m]) < be) be = med(&T[w][m]);
      if (m >= 3 && med(&T[w][m]) < ba) ba = med(&T[w][m]);
    }
    out(" %.2f | %.2f | %.2f%% / %.2f%% / %.2f%% | %.2f%% / %.2f%% / %.2f%% |\n", be / med(&T[w][6]), be / ba,
        agree[w][0], agree[w][1], agree[w][2], agree_occ[w][0], agree_occ[w][1], agree_occ[w][2]);
    for (m = 0; m < NMETH; m++) if (T[w][m].n) { gm[m][0] += log(be / med(&T[w][m])); gm[m][1] += 1; }
  }
  out("| geometric mean of best Embree / method (above 1: faster than Embree's best) | |");
  for (m = 0; m < NMETH; m++) if (gm[m][1] > 0) out(" %.3f |", exp(gm[m][0] / gm[m][1])); else out(" n/a |");
  out(" | | | |\n");
  out("\nRatios below 1: Embree is faster. Mrays/s per ray kind (compare DESIGN.md's bar):\n\n");
  out("| rays |");
  for (m = 0; m < NMETH; m++) out(" %s |", meth_label[m]);
  out("\n|---|");
  for (m = 0; m < NMETH; m++) out("--:|");
  out("\n");
  {
    static const struct { const char *name; int w, k0, k1; } rows[] = {
        {"primary (diffuse-2)", 8, WL_KIND_PRIMARY, WL_KIND_PRIMARY},
        {"shadow (diffuse-2)", 8, WL_KIND_SHADOW, WL_KIND_SHADOW},
        {"diffuse bounce 2", 8, WL_KIND_BOUNCE(2), WL_KIND_BOUNCE(2)},
        {"specular chain of 10 (bounce rays)", 2, WL_KIND_BOUNCE(1), WL_KIND_BOUNCE(10)}};
    int q, k2;
    for (q = 0; q < 4; q++) {
      uint64_t n = 0;
      for (k2 = rows[q].k0; k2 <= rows[q].k1; k2++) n += kr[rows[q].w][k2];
      out("| %s |", rows[q].name);
      for (m = 0; m < NMETH; m++) {
        meas tot;
        tot.n = 0;
        for (rep = 0; rep < K[rows[q].w][m][0].n; rep++) {
          double t = 0.0;
          for (k2 = rows[q].k0; k2 <= rows[q].k1; k2++) t += K[rows[q].w][m][k2].v[rep];
          tot.v[tot.n++] = t;
        }
        if (!tot.n) out(" n/a |");
        else out(" %.2f |", 1e-6 * (double)n / med(&tot));
      }
      out("\n");
    }
  }
  rtcReleaseScene(sc);
  wl_scene_free(&ws);
}

/* ---- --one-ray: per-ray calls side by side ---- */
#define N1 5 /* Embree 1, arpr 1 (wide), arpr 1 (binary), SINGLE packets (wide), Embree 1 on a ROBUST scene */
static const char *const one_label[N1] = {"Embree rtc*1", "arpr *1 wide", "arpr *1 binary", "arpr SINGLE packets",
                                          "Embree ROBUST rtc*1"};
static uint32_t a_tri[ARPR_PACKET_MAX], a_tbits[ARPR_PACKET_MAX];
static uint8_t a_occ[ARPR_PACKET_MAX];

/* packet k of r through arpr_intersect1 / arpr_occluded1, answers in a_* */
static void a_packet1(const arpr_scene *sc, const bench_rays *r, size_t k) {
  size_t f = r->pk_first[k], n = r->pk_count[k], i;
  arpr_ray ray;
  arpr_hit h;
  for (i = 0; i < n; i++) {
    size_t j = f + i;
    ray.org[0] = r->ox[j]; ray.org[1] = r->oy[j]; ray.org[2] = r->oz[j]; ray.tmin = r->tmin[j];
    ray.dir[0] = r->dx[j]; ray.dir[1] = r->dy[j]; ray.dir[2] = r->dz[j]; ray.tmax = r->tmax[j];
    if (r->pk_occl[k]) a_occ[i] = (uint8_t)arpr_occluded1(sc, &ray);
    else {
      arpr_intersect1(sc, &ray, &h);
      a_tri[i] = h.tri;
      memcpy(&a_tbits[i], &h.t, 4);
    }
  }
}

/* arpr answers of method m (1..3) differing from the reference */
static uint64_t one_check(const arpr_scene *wide, const arpr_scene *bin, const bench_rays *r, int m) {
  uint64_t bad = 0;
  size_t k, i;
  for (k = 0; k < r->npk; k++) {
    size_t f = r->pk_first[k], n = r->pk_count[k];
    if (m == 3) {
      cap_trace_packet(wide, r, k, ARPR_MODE_SINGLE, NULL, &PK);
      for (i = 0; i < n; i++) {
        a_occ[i] = PK.occluded[i]; a_tri[i] = PK.tri[i];
        memcpy(&a_tbits[i], &PK.tmax[i], 4);
      }
    } else a_packet1(m == 1 ? wide : bin, r, k);
    for (i = 0; i < n; i++)
      bad += r->pk_occl[k] ? a_occ[i] != r->ref_occ[f + i]
                           : (a_tri[i] != r->ref_tri[f + i] || a_tbits[i] != r->ref_t[f + i]);
  }
  return bad;
}

/* one timed pass of method m over the packets of list[0..n): seconds */
static double one_pass(RTCScene const esc[2], const arpr_scene *wide, const arpr_scene *bin, const bench_rays *r,
                       const size_t *list, size_t n, int m) {
  double t0 = bench_now();
  size_t a;
  for (a = 0; a < n; a++) {
    if (m == 0 || m == 4) e_packet(esc[m == 4], r, list[a], 0);
    else if (m == 3) cap_trace_packet(wide, r, list[a], ARPR_MODE_SINGLE, NULL, &PK);
    else a_packet1(m == 1 ? wide : bin, r, list[a]);
  }
  return bench_now() - t0;
}

/* Embree's allocations through the device's memory monitor (bytes now held) */
static long long e_mem;
static bool e_monitor(void *user, ssize_t bytes, bool post) {
  (void)user; (void)post;
  e_mem += (long long)bytes;
  return true;
}

/* The row's ratios Embree method e (0 or 4) / arpr *1 wide (method 1), for
   intersection, occlusion and all rays; their logs and counts into g[k] */
static void one_ratios(const meas T[N1][2], int e, double g[3][2]) {
  double e_all = 0, a_all = 0;
  int c;
  for (c = 0; c < 2; c++) {
    if (!T[e][c].n) { out(" - |"); continue; }
    out(" %.2f |", med(&T[e][c]) / med(&T[1][c]));
    g[c][0] += log(med(&T[e][c]) / med(&T[1][c]));
    g[c][1] += 1;
    e_all += med(&T[e][c]);
    a_all += med(&T[1][c]);
  }
  out(" %.2f |", e_all / a_all);
  g[2][0] += log(e_all / a_all);
  g[2][1] += 1;
}

/* Embree's scene of the mesh with scene flags `flags`; build seconds, and
   the bytes it holds afterwards (its vertex and index buffers included, as
   arpr's bytes include its copies) */
static RTCScene e_build(RTCDevice dev, const wl_scene *ws, int flags, double *seconds, double *bytes) {
  long long mem0 = e_mem;
  double t0 = bench_now();
  RTCScene sc = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float *vb = (float *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                               ws->mesh.vertex_count);
  unsigned *ib = (unsigned *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                     3 * sizeof(unsigned), ws->mesh.triangle_count);
  memcpy(vb, ws->mesh.positions, (size_t)ws->mesh.vertex_count * 3 * sizeof(float));
  memcpy(ib, ws->mesh.indices, (size_t)ws->mesh.triangle_count * 3 * sizeof(unsigned));
  if (flags) rtcSetSceneFlags(sc, (enum RTCSceneFlags)flags);
  rtcCommitGeometry(g);
  rtcAttachGeometry(sc, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(sc);
  *seconds = bench_now() - t0;
  if (bytes) *bytes = (double)(e_mem - mem0);
  return sc;
}

static void run_scene_one(RTCDevice dev, const scene_def *d) {
  char path[1024], err[2048];
  wl_scene ws;
  arpr_scene *bin;
  arpr_scene_info bi;
  arpr_scene_options bo;
  RTCScene esc[2];
  double e_build_s, e_robust_s, e_bytes, e_robust_bytes, gsum[3][2], gbin[2], grob[3][2];
  int w, rep, m, c, gn = 0;
  memset(gsum, 0, sizeof gsum); memset(gbin, 0, sizeof gbin); memset(grob, 0, sizeof grob);
  if (!strcmp(d->name, "atrium")) snprintf(path, sizeof path, "scenes/atrium.obj");
  else snprintf(path, sizeof path, "%s/%s", O.dir, d->file);
  fprintf(stderr, "bench_embree: %s: loading\n", d->name);
  if (wl_scene_load(&ws, path, NULL, err, sizeof err)) { fprintf(stderr, "bench_embree: %s\n", err); exit(1); }
  memset(&bo, 0, sizeof bo);
  bo.branching = 2;
  if (arpr_scene_create(&bin, ws.mesh.positions, ws.mesh.vertex_count, ws.mesh.indices, ws.mesh.triangle_count,
                        &bo) != ARPR_OK) exit(1);
  memset(&bi, 0, sizeof bi);
  arpr_scene_get_info(bin, &bi);
  esc[0] = e_build(dev, &ws, 0, &e_build_s, &e_bytes);
  esc[1] = e_build(dev, &ws, RTC_SCENE_FLAG_ROBUST, &e_robust_s, &e_robust_bytes);
  out("\n### %s (%u triangles)\n\nBuild, one thread: Embree %.3f s (%.1f bytes per triangle with its vertex and "
      "index buffers; ROBUST scene %.3f s, %.1f bytes); arpr %.3f s with the %d-wide tree "
      "(%.1f bytes per triangle with its copies, %u wide nodes), %.3f s binary only (branching 2, %.1f bytes per "
      "triangle).\n\n", d->name, ws.info.triangle_count, e_build_s, e_bytes / ws.info.triangle_count, e_robust_s,
      e_robust_bytes / ws.info.triangle_count, ws.info.build_seconds, ws.info.branching,
      ws.info.bytes_per_triangle, ws.info.wide_node_count, bi.build_seconds, bi.bytes_per_triangle);
  out("Mrays/s (median of %d interleaved passes), intersection rays | occlusion rays; ratio = arpr *1 wide / "
      "Embree (above 1: arpr faster); robust = arpr *1 wide / Embree on a ROBUST scene (RTC_SCENE_FLAG_ROBUST: "
      "its watertight triangle test and conservative box test, arpr's class of answers), all rays.\n\n",
      O.repeats);
  out("| workload | rays int / occl |");
  for (m = 0; m < N1; m++) out(" %s int | occl |", one_label[m]);
  out(" ratio int | ratio occl | ratio all | robust int | robust occl | robust all |\n|---|--:|");
  for (m = 0; m < 2 * N1 + 6; m++) out("--:|");
  out("\n");
  for (w = 0; w < 9; w++) {
    bench_rays r;
    wl_config cfg;
    size_t *list[2], nl[2] = {0, 0}, k;
    uint64_t nr[2] = {0, 0};
    meas T[N1][2];
    memset(T, 0, sizeof T);
    wl_config_default(&cfg);
    cfg.width = O.width; cfg.height = O.height; cfg.threads = 1;
    cfg.workload = wls[w].w; cfg.bounces = wls[w].bounces;
    if (d->has_camera) { cfg.has_camera = 1; memcpy(cfg.camera, d->camera, sizeof cfg.camera); }
    fprintf(stderr, "bench_embree: %s %s-%d\n", d->name, wl_workload_name(wls[w].w), wls[w].bounces);
    if (cap_capture(&ws, &cfg, &r, &PK)) exit(1);
    for (c = 0; c < 2; c++) list[c] = (size_t *)malloc((r.npk + 1) * sizeof(size_t));
    for (k = 0; k < r.npk; k++) {
      c = r.pk_occl[k];
      list[c][nl[c]++] = k;
      nr[c] += r.pk_count[k];
    }
    for (m = 1; m < 4; m++) {
      uint64_t bad = one_check(ws.scene, bin, &r, m);
      if (bad) { fprintf(stderr, "bench_embree: %s: %llu answers differ from the reference\n", one_label[m],
                         (unsigned long long)bad); exit(1); }
    }
    for (rep = 0; rep < O.repeats; rep++)
      for (m = 0; m < N1; m++)
        for (c = 0; c < 2; c++) {
          int mm = (m + rep) % N1;
          meas *t = &T[mm][c];
          if (nl[c] && t->n < MAXREP) t->v[t->n++] = one_pass(esc, ws.scene, bin, &r, list[c], nl[c], mm);
        }
    out("| %s-%d | %.2fM / %.2fM |", wl_workload_name(wls[w].w), wls[w].bounces, 1e-6 * (double)nr[0],
        1e-6 * (double)nr[1]);
    for (m = 0; m < N1; m++)
      for (c = 0; c < 2; c++)
        if (T[m][c].n) out(" %.2f |", 1e-6 * (double)nr[c] / med(&T[m][c]));
        else out(" - |");
    for (c = 0; c < 2; c++)
      if (T[2][c].n) gbin[c] += log(med(&T[2][c]) / med(&T[1][c]));
    one_ratios((const meas (*)[2])T, 0, gsum);
    one_ratios((const meas (*)[2])T, 4, grob);
    out("\n");
    gn++;
    for (c = 0; c < 2; c++) free(list[c]);
    cap_free(&r);
  }
  out("\nGeometric means over the %d workloads of arpr *1 wide / Embree rtc*1: intersection %.2f, occlusion "
      "%.2f, all rays %.2f; wide over binary arpr *1: intersection %.2f, occlusion %.2f.\n", gn,
      exp(gsum[0][0] / gsum[0][1]), exp(gsum[1][0] / gsum[1][1]), exp(gsum[2][0] / gsum[2][1]),
      exp(gbin[0] / gsum[0][1]), exp(gbin[1] / gsum[1][1]));
  out("Against Embree on a ROBUST scene (arpr *1 wide / Embree ROBUST rtc*1): intersection %.2f, occlusion %.2f, all "
      "rays %.2f.\n", exp(grob[0][0] / grob[0][1]), exp(grob[1][0] / grob[1][1]), exp(grob[2][0] / grob[2][1]));
  rtcReleaseScene(esc[0]);
  rtcReleaseScene(esc[1]);
  arpr_scene_destroy(bin);
  wl_scene_free(&ws);
}

/* --builds N: N rounds of builds of the scene, interleaved (arpr with the
   default branching, arpr binary, arpr lean: the wide tree only with the
   caller's positions and indices, Embree), each freed before the next, so
   that every build allocates anew; the first round pays for memory the
   process has never touched. */
static void run_builds(RTCDevice dev, const scene_def *d) {
  char path[1024], err[2048];
  obj_mesh mesh;
  meas T[4];
  double first[4];
  arpr_scene_info info[3];
  double e_bytes = 0;
  int r, k;
  memset(T, 0, sizeof T);
  memset(info, 0, sizeof info);
  if (!strcmp(d->name, "atrium")) snprintf(path, sizeof path, "scenes/atrium.obj");
  else snprintf(path, sizeof path, "%s/%s", O.dir, d->file);
  if (obj_load(path, &mesh, err, sizeof err)) { fprintf(stderr, "bench_embree: %s\n", err); exit(1); }
  for (r = 0; r < O.builds; r++)
    for (k = 0; k < 4; k++) {
      int j = (k + r) % 4;
      double t;
      if (j < 3) {
        arpr_scene *s;
        arpr_scene_options o;
        memset(&o, 0, sizeof o);
        if (j == 1) o.branching = 2;
        if (j == 2) o.wide_only = o.share_positions = o.share_indices = 1;
        t = bench_now();
        if (arpr_scene_create(&s, mesh.positions, mesh.vertex_count, mesh.indices, mesh.triangle_count, &o) != ARPR_OK) exit(1);
        t = bench_now() - t;
        arpr_scene_get_info(s, &info[j]);
        arpr_scene_destroy(s);
      } else {
        wl_scene ws; /* e_build reads only the mesh */
        RTCScene e;
        memset(&ws, 0, sizeof ws);
        ws.mesh = mesh;
        e = e_build(dev, &ws, 0, &t, &e_bytes);
        rtcReleaseScene(e);
      }
      if (!r) first[j] = t;
      T[j].v[T[j].n++] = t;
    }
  out("\n### %s (%u triangles)\n\n| build, one thread | first (s) | median of %d (s) | bytes per triangle | SAH cost |\n"
      "|---|--:|--:|--:|--:|\n", d->name, mesh.triangle_count, O.builds);
  out("| arpr, %d-wide tree (default) | %.3f | %.3f | %.1f | %.2f |\n", info[0].branching, first[0], med(&T[0]),
      info[0].bytes_per_triangle, info[0].sah_cost);
  out("| arpr, binary (branching 2) | %.3f | %.3f | %.1f | %.2f |\n", first[1], med(&T[1]), info[1].bytes_per_triangle,
      info[1].sah_cost);
  out("| arpr, %d-wide, wide_only, shared positions and indices | %.3f | %.3f | %.1f | %.2f |\n", info[2].branching,
      first[2], med(&T[2]), info[2].bytes_per_triangle, info[2].sah_cost);
  out("| Embree %d.%d.%d | %.3f | %.3f | %.1f | - |\n\nRatio arpr default / Embree: first %.2f, median %.2f (below 1: arpr "
      "faster).\n", RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH, first[3], med(&T[3]), e_bytes / mesh.triangle_count,
      first[0] / first[3],
      med(&T[0]) / med(&T[3]));
  obj_free(&mesh);
}

int main(int argc, char **argv) {
  RTCDevice dev;
  int i;
  char list[256], *tok, *save = NULL;
  time_t now = time(NULL);
  char date[64];
  O.dir = "../shared/scenes"; O.width = O.height = 512; O.repeats = 3;
  snprintf(O.scenes, sizeof O.scenes, "conference");
  for (i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : "";
    if (!strcmp(a, "--json")) { O.json = 1; continue; }
    if (!strcmp(a, "--one-ray")) { O.one_ray = 1; continue; }
    if (!strcmp(a, "--builds")) { O.builds = atoi(v); i++; if (O.builds < 1 || O.builds > MAXREP) return 2; continue; }
    if (!strcmp(a, "--help")) {
      printf("usage: bench_embree [--scenes-dir DIR] [--scenes a,b] [--res WxH] [--repeats N] [--out-md FILE] [--json]\n"
             "                    [--isa sse4.2|avx2|avx512...] [--one-ray] [--switch N] [--only i,j,...]\n");
      return 0;
    }
    i++;
    if (!strcmp(a, "--scenes-dir")) O.dir = v;
    else if (!strcmp(a, "--scenes")) snprintf(O.scenes, sizeof O.scenes, "%s", v);
    else if (!strcmp(a, "--out-md")) O.out_md = v;
    else if (!strcmp(a, "--isa")) O.isa = v;
    else if (!strcmp(a, "--switch")) O.switch_n = atoi(v);
    else if (!strcmp(a, "--only")) {
      const char *c = v;
      while (*c) { int k = atoi(c); if (k >= 0 && k < NMETH) O.only |= 1u << k; while (*c && *c != ',') c++; if (*c) c++; }
    }
    else if (!strcmp(a, "--res")) { if (sscanf(v, "%dx%d", &O.width, &O.height) != 2) return 2; }
    else if (!strcmp(a, "--repeats")) { O.repeats = atoi(v); if (O.repeats < 1 || O.repeats > MAXREP) return 2; }
    else { fprintf(stderr, "bench_embree: unknown option %s\n", a); return 2; }
  }
  {
    char config[128];
    snprintf(config, sizeof config, "threads=1%s%s", O.isa ? ",isa=" : "", O.isa ? O.isa : "");
    dev = rtcNewDevice(config);
  }
  if (!dev) { fprintf(stderr, "bench_embree: rtcNewDevice failed\n"); return 1; }
  rtcSetDeviceMemoryMonitorFunction(dev, e_monitor, NULL);
#if RTC_VERSION_MAJOR < 4
  rtcInitIntersectContext(&CTX);
#endif
  strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", gmtime(&now));
  if (O.builds)
    out("Written by `bench_embree --builds %d` (bench/bench_embree.c, `make bench-build`) on %s: Embree %d.%d.%d (device "
        "config threads=1%s%s, default scene flags and build quality), arpr built with `%s` (default scene options), "
        "one thread. Build times include copying the mesh into the library (Embree's buffers, arpr's index and "
        "position copies) and, in the first round, the page faults of memory the process has never touched.\n",
        O.builds, date, RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH, O.isa ? ",isa=" : "", O.isa ? O.isa : "",
#ifdef BENCH_FLAGS
        BENCH_FLAGS
#else
        "?"
#endif
    );
  else
  out("Written by `build/bench_embree%s` (bench/bench_embree.c, `make bench-embree`) on %s: Embree %d.%d.%d "
      "(%s, device config threads=1%s%s), arpr built with `%s`, %d lanes, %dx%d, one thread. The same captured rays (the bench's cameras) go "
      "through Embree's per-ray (rtcIntersect1/rtcOccluded1)%s calls and through arpr's %s, interleaved.\n",
      O.one_ray ? " --one-ray" : "", date, RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH,
      rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) ? "native 16-wide rays" : "16-wide rays emulated",
      O.isa ? ",isa=" : "", O.isa ? O.isa : "",
#ifdef BENCH_FLAGS
      BENCH_FLAGS,
#else
      "?",
#endif
      arpr_simd_width(), O.width, O.height,
      O.one_ray ? "" : (HAVE_STREAM ? ", 16-wide packet (rtcIntersect16/rtcOccluded16) and stream (rtcIntersect1M/rtcOccluded1M, COHERENT flag on primary packets, INCOHERENT on the rest)"
                  : ", 16-wide packet (rtcIntersect16/rtcOccluded16) and no stream calls (Embree 4 removed rtcIntersect1M: column n/a)"),
      O.one_ray ? "one-ray calls (arpr_intersect1/arpr_occluded1, wide and binary tree) and SINGLE packets" : "five modes");
  snprintf(list, sizeof list, "%s", O.scenes);
  for (tok = strtok_r(list, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
    size_t j;
    const scene_def *d = NULL;
    for (j = 0; j < sizeof defs / sizeof defs[0]; j++) if (!strcmp(defs[j].name, tok)) d = &defs[j];
    if (!d) { fprintf(stderr, "bench_embree: unknown scene %s\n", tok); return 2; }
    if (O.builds) run_builds(dev, d);
    else if (O.one_ray) run_scene_one(dev, d);
    else run_scene(dev, d);
  }
  rtcReleaseDevice(dev);
  if (O.out_md) {
    FILE *f = fopen(O.out_md, "w");
    if (!f || fwrite(md, 1, md_len, f) != md_len || fclose(f)) { fprintf(stderr, "bench_embree: cannot write %s\n", O.out_md); return 1; }
    fprintf(stderr, "bench_embree: wrote %s\n", O.out_md);
  }
  free(md);
  return 0;
}
