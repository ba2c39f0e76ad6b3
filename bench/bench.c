/* bench.c - the paper's tables and figures (Boulos, Wald, Benthin 2008) for
   arpr, on the same rays for every traversal mode. See bench/README.md.

   build/bench [--scenes-dir DIR] [--scenes a,b,c] [--quick] [--res WxH]
       [--repeats N] [--render-repeats N] [--out-md FILE] [--svg-dir DIR]
       [--json] [--embree-md FILE] [--help]

   Method, per scene and workload: render once with workloads.h's ray hook
   capturing every packet; trace the captured packets with SINGLE for the
   reference answers; check that every other mode returns the same triangle
   ids, t bits and occlusion flags (abort on a mismatch); then time tracing
   the captured packets with every mode, the modes interleaved across
   repeats; report medians and spread. Full renders (wl_render, one thread)
   are timed the same way for the seconds-per-frame tables.

   Links with bench_stats.c (counters, -DARPR_STATS) for Table 4 and the
   figures and with bench_big.c (ARPR_PACKET_MAX = 4096) for packet sizes.
   Errors: a message on stderr and exit 1 (bad arguments 2, a mismatch 3). */
#define _POSIX_C_SOURCE 200809L
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "obj.h"
#include "workloads.h"

#include "bench.h"
#include "capture.h"
#include "svg.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#ifndef BENCH_FLAGS
#define BENCH_FLAGS "(not recorded: build with the Makefile)"
#endif
#ifndef BENCH_GIT
#define BENCH_GIT "unknown"
#endif
#ifndef __VERSION__
#define __VERSION__ "unknown"
#endif

#define NMODES 5
#define MAXREP 16
#define MAXSCENES 6
#define NWL 9
#define NTHR 11
#define NSIZES 9

/* the order of the paper's columns */
static const arpr_mode modes[NMODES] = {ARPR_MODE_SINGLE, ARPR_MODE_SIMD, ARPR_MODE_PACKET,
                                        ARPR_MODE_ADAPTIVE, ARPR_MODE_EXACT};
static const char *const mode_label[NMODES] = {"SINGLE", "SIMD", "PACKET", "ADAPTIVE", "EXACT"};

typedef struct workload {
  wl_workload w;
  int bounces;
} workload;
static const workload wls[NWL] = {{WL_SPECULAR, 2}, {WL_SPECULAR, 5}, {WL_SPECULAR, 10},
                                  {WL_GLOSSY, 0},   {WL_GLOSSY, 1},   {WL_GLOSSY, 2},
                                  {WL_DIFFUSE, 0},  {WL_DIFFUSE, 1},  {WL_DIFFUSE, 2}};
#define WL_DIFF2 8
#define WL_SPEC10 2

/* ---- scenes and their cameras (why: bench/README.md, "Cameras") ---- */
typedef struct scene_def {
  const char *name, *file, *paper; /* paper: the scene of the paper it stands for */
  int has_camera;
  float camera[7];
} scene_def;

static const scene_def scene_defs[] = {
    {"sponza", "sponza/sponza.obj", "Sponza", 1, {-13.0f, 2.0f, 0.0f, 17.0f, 4.5f, 0.0f, 65.0f}},
    {"fairy", "fairy/fairy.obj", "Fairy Forest", 0, {0, 0, 0, 0, 0, 0, 0}},
    {"sibenik", "sibenik/sibenik.obj", "Fairy Forest (stand-in)", 1,
     {-17.0f, -11.5f, 0.0f, 20.0f, -7.0f, 0.0f, 65.0f}},
    {"conference", "conference/conference.obj", "Conference", 1,
     {1550.0f, 400.0f, 550.0f, 200.0f, 100.0f, -500.0f, 60.0f}},
    {"atrium", "atrium.obj", "(shipped test scene)", 0, {0, 0, 0, 0, 0, 0, 0}},
};
#define NDEFS ((int)(sizeof scene_defs / sizeof scene_defs[0]))

/* ---- options ---- */
typedef struct opts {
  const char *scenes_dir, *out_md, *svg_dir, *embree_md;
  char scene_list[256];
  int bar_width, bar_height;
  int quick, width, height, repeats, render_repeats, single_repeats, study_repeats, json;
  int branching; /* the scenes' (0: the library's default) */
} opts;

/* ---- output: stdout and the markdown file ---- */
static char *md_buf;
static size_t md_len, md_cap;
static opts O;

/* The options of every scene the bench builds (--branching). */
static const arpr_scene_options *scene_options(void) {
  static arpr_scene_options so;
  memset(&so, 0, sizeof so);
  so.branching = O.branching;
  return &so;
}

static void out(const char *fmt, ...) {
  char tmp[8192];
  va_list ap;
  int n;
  va_start(ap, fmt);
  n = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if ((size_t)n >= sizeof tmp) n = (int)sizeof tmp - 1;
  fputs(tmp, stdout);
  if (md_len + (size_t)n + 1 > md_cap) {
    size_t cap = md_cap ? md_cap * 2 : 65536;
    while (cap < md_len + (size_t)n + 1) cap *= 2;
    md_buf = (char *)realloc(md_buf, cap);
    if (!md_buf) { fprintf(stderr, "bench: out of memory\n"); exit(1); }
    md_cap = cap;
  }
  memcpy(md_buf + md_len, tmp, (size_t)n + 1);
  md_len += (size_t)n;
}

static void progress(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("bench: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

/* ---- samples ---- */
typedef struct meas {
  double v[MAXREP];
  int n;
} meas;

static void meas_add(meas *m, double v) {
  if (m->n < MAXREP) m->v[m->n++] = v;
}
static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}
static double med(const meas *m) {
  double t[MAXREP];
  if (m->n == 0) return NAN;
  memcpy(t, m->v, (size_t)m->n * sizeof(double));
  qsort(t, (size_t)m->n, sizeof(double), cmp_d);
  return m->n % 2 ? t[m->n / 2] : 0.5 * (t[m->n / 2 - 1] + t[m->n / 2]);
}
/* (max - min) / median, in percent */
static double spread(const meas *m) {
  double lo = INFINITY, hi = -INFINITY, md = med(m);
  int i;
  if (m->n < 2 || !(md > 0)) return 0.0;
  for (i = 0; i < m->n; i++) { if (m->v[i] < lo) lo = m->v[i]; if (m->v[i] > hi) hi = m->v[i]; }
  return 100.0 * (hi - lo) / md;
}

static void json_meas(const char *scene, const char *what, const char *workload, int bounces,
                      const char *mode, const char *extra, const meas *m, uint64_t rays) {
  int i;
  if (!O.json) return;
  printf("{\"scene\":\"%s\",\"what\":\"%s\",\"workload\":\"%s\",\"bounces\":%d,\"mode\":\"%s\"", scene,
         what, workload, bounces, mode);
  if (extra && *extra) printf(",%s", extra);
  printf(",\"rays\":%llu,\"median_s\":%.6f,\"spread_pct\":%.2f,\"samples\":[", (unsigned long long)rays, med(m), spread(m));
  for (i = 0; i < m->n; i++) printf("%s%.6f", i ? "," : "", m->v[i]);
  printf("]}\n");
}

/* ---- results ---- */
typedef struct scene_res {
  const scene_def *def;
  int width, height;
  char path[1024];
  int ok;
  arpr_scene_info info;
  double load_s;
  meas build;
  uint64_t rays[NWL], kind_rays[NWL][BENCH_KINDS], packets[NWL];
  meas trace[NWL][NMODES], kind_t[NWL][NMODES][BENCH_KINDS], render[NWL][NMODES];
  arpr_stats t4[NMODES];
  int have_t4;
} scene_res;

static scene_res SR[MAXSCENES];
static int nsr;
static int bar_scene = -1; /* index into SR of the scene of the extra studies */

/* extra studies on the bar scene (diffuse 2) */
static arpr_stats st_tight, st_loose, st_thr[NTHR];
static meas thr_t[NTHR];
static const int sizes[NSIZES] = {16, 32, 64, 128, 256, 512, 1024, 2048, 4096};
static meas size_t_[NSIZES][NMODES];
static size_t size_packets[NSIZES];
static int have_sizes, have_thr, have_fig;
static meas thr_1, thr_n;
static int nthreads_all;

/* ---- tracing the captured rays ---- */
static arpr_packet PK;

/* Every packet with mode m against SINGLE's answers; aborts on a mismatch. */
static void verify(const char *scene, const char *wl, const arpr_scene *sc, const bench_rays *r,
                   arpr_mode m, const arpr_trace_options *opt) {
  size_t k, i;
  long bad = 0;
  for (k = 0; k < r->npk; k++) {
    size_t f = r->pk_first[k], n = r->pk_count[k];
    if (cap_trace_packet(sc, r, k, m, opt, &PK)) {
      fprintf(stderr, "bench: %s %s: arpr error in mode %s\n", scene, wl, arpr_mode_name(m));
      exit(1);
    }
    for (i = 0; i < n; i++) {
      uint32_t tb;
      int wrong;
      memcpy(&tb, &PK.tmax[i], 4);
      if (r->pk_occl[k]) wrong = (PK.occluded[i] != 0) != (r->ref_occ[f + i] != 0);
      else wrong = PK.tri[i] != r->ref_tri[f + i] || tb != r->ref_t[f + i];
      if (wrong && bad++ < 5) {
        fprintf(stderr,
                "bench: MISMATCH %s %s mode %s packet %zu (kind %d, %s) ray %zu: "
                "o=(%.9g,%.9g,%.9g) d=(%.9g,%.9g,%.9g) t=[%.9g,%.9g]: ",
                scene, wl, arpr_mode_name(m), k, r->pk_kind[k], r->pk_occl[k] ? "occluded" : "intersect",
                i, r->ox[f + i], r->oy[f + i], r->oz[f + i], r->dx[f + i], r->dy[f + i], r->dz[f + i],
                r->tmin[f + i], r->tmax[f + i]);
        if (r->pk_occl[k]) fprintf(stderr, "occluded %d, SINGLE %d\n", PK.occluded[i], r->ref_occ[f + i]);
        else {
          float rt;
          memcpy(&rt, &r->ref_t[f + i], 4);
          fprintf(stderr, "tri %u t %.9g (0x%08x), SINGLE tri %u t %.9g (0x%08x)\n", PK.tri[i],
                  PK.tmax[i], tb, r->ref_tri[f + i], rt, r->ref_t[f + i]);
        }
      }
    }
  }
  if (bad) {
    fprintf(stderr, "bench: ABORT: mode %s gives %ld answers that differ from SINGLE on %s %s\n",
            arpr_mode_name(m), bad, scene, wl);
    exit(3);
  }
}

static void wl_name(int w, char *buf, size_t n) {
  snprintf(buf, n, "%s-%d", wl_workload_name(wls[w].w), wls[w].bounces);
}

static void base_config(wl_config *c, const scene_res *s, int w) {
  wl_config_default(c);
  c->width = s->width; c->height = s->height; c->spp = 1; c->threads = 1;
  c->workload = wls[w].w; c->bounces = wls[w].bounces;
  c->seed = 0;
  if (s->def->has_camera) {
    c->has_camera = 1;
    memcpy(c->camera, s->def->camera, sizeof c->camera);
  }
}

/* ---- the extra studies on the bar scene's diffuse-2 rays ---- */
/* The options of the studies of ADAPTIVE's mechanisms: hybrid off (on a
   wide tree the hybrid would trace these bounce packets ray by ray). */
static arpr_trace_options study_options(void) {
  arpr_trace_options o = arpr_trace_options_default();
  o.hybrid = 0;
  return o;
}

static void studies(scene_res *s, wl_scene *ws, const bench_rays *r, const cap_kind_index *ki) {
  bench_mesh bm;
  char err[256];
  void *h;
  arpr_trace_options opt;
  int i, rep, m;
  double ks[BENCH_KINDS];
  bm.positions = ws->mesh.positions; bm.vertex_count = ws->mesh.vertex_count;
  bm.indices = ws->mesh.indices; bm.triangle_count = ws->mesh.triangle_count; bm.branching = O.branching;
  /* reorder threshold continuum: time (timing build) and moves (counting build) */
  progress("%s: reorder threshold continuum", s->def->name);
  opt = study_options();
  for (i = 0; i < NTHR; i++) {
    opt.reorder_threshold = 0.1f * (float)i;
    verify(s->def->name, "diffuse-2 threshold", ws->scene, r, ARPR_MODE_ADAPTIVE, &opt);
  }
  for (rep = 0; rep < O.study_repeats; rep++)
    for (i = 0; i < NTHR; i++) {
      int j = (i + rep) % NTHR;
      opt.reorder_threshold = 0.1f * (float)j;
      meas_add(&thr_t[j], cap_time_pass(ws->scene, r, ki, ARPR_MODE_ADAPTIVE, &opt, ks, &PK));
    }
  for (i = 0; i < NTHR; i++) {
    char extra[64];
    snprintf(extra, sizeof extra, "\"threshold\":%.1f", 0.1 * i);
    json_meas(s->def->name, "threshold", "diffuse", 2, "adaptive", extra, &thr_t[i], r->n);
  }
  h = bs_open(&bm, err, sizeof err);
  if (h && bs_stats_enabled()) {
    for (i = 0; i < NTHR; i++) {
      opt = study_options();
      opt.reorder_threshold = 0.1f * (float)i;
      if (bs_trace(h, r, ARPR_MODE_ADAPTIVE, &opt, &st_thr[i]) != 0) {
        fprintf(stderr, "bench: ABORT: counting build differs from SINGLE (threshold %.1f)\n", 0.1 * i);
        exit(3);
      }
    }
    opt = study_options();
    opt.recompute = ARPR_RECOMPUTE_TIGHT;
    if (bs_trace(h, r, ARPR_MODE_ADAPTIVE, &opt, &st_tight) != 0) exit(3);
    opt.recompute = ARPR_RECOMPUTE_LOOSE;
    if (bs_trace(h, r, ARPR_MODE_ADAPTIVE, &opt, &st_loose) != 0) exit(3);
    have_fig = 1;
  } else if (!h) fprintf(stderr, "bench: %s\n", err);
  bs_close(h);
  have_thr = 1;
  /* packet sizes through the ARPR_PACKET_MAX = 4096 build */
  progress("%s: packet sizes 16..4096", s->def->name);
  h = bb_open(&bm, err, sizeof err);
  if (!h) { fprintf(stderr, "bench: %s\n", err); return; }
  for (i = 0; i < NSIZES; i++) {
    if (bb_regroup(h, r, sizes[i])) { fprintf(stderr, "bench: regroup failed\n"); exit(1); }
    size_packets[i] = bb_packets(h);
    for (m = 1; m < NMODES; m++) {
      long bad = bb_check(h, modes[m]);
      if (bad) {
        fprintf(stderr, "bench: ABORT: packet size %d mode %s: %ld answers differ from SINGLE\n",
                sizes[i], mode_label[m], bad);
        exit(3);
      }
    }
    for (rep = 0; rep < O.study_repeats; rep++)
      for (m = 0; m < NMODES - 1; m++) {
        int mm = 1 + (m + rep) % (NMODES - 1); /* SIMD..EXACT */
        meas_add(&size_t_[i][mm], bb_time(h, modes[mm]));
      }
    for (m = 1; m < NMODES; m++) {
      char extra[64];
      snprintf(extra, sizeof extra, "\"packet_size\":%d", sizes[i]);
      json_meas(s->def->name, "packet_size", "diffuse", 2, arpr_mode_name(modes[m]), extra,
                &size_t_[i][m], r->n);
    }
  }
  bb_close(h);
  have_sizes = 1;
}

/* ---- one scene ---- */
static void run_scene(scene_res *s) {
  wl_scene ws;
  char err[2048];
  int w, m, rep, i;
  float *img;
  progress("%s: loading %s", s->def->name, s->path);
  if (wl_scene_load(&ws, s->path, scene_options(), err, sizeof err)) {
    fprintf(stderr, "bench: %s\n", err);
    exit(1);
  }
  s->info = ws.info;
  s->load_s = ws.load_seconds;
  meas_add(&s->build, ws.info.build_seconds);
  for (i = 1; i < 3; i++) {
    arpr_scene *sc;
    arpr_scene_info inf;
    memset(&inf, 0, sizeof inf);
    if (arpr_scene_create(&sc, ws.mesh.positions, ws.mesh.vertex_count, ws.mesh.indices,
                          ws.mesh.triangle_count, scene_options()) != ARPR_OK) exit(1);
    arpr_scene_get_info(sc, &inf);
    meas_add(&s->build, inf.build_seconds);
    arpr_scene_destroy(sc);
  }
  img = (float *)malloc((size_t)s->width * (size_t)s->height * 3 * sizeof(float));
  if (!img) exit(1);
  for (w = 0; w < NWL; w++) {
    bench_rays r;
    cap_kind_index ki;
    wl_config cfg;
    char wn[64];
    double ks[BENCH_KINDS];
    int j;
    wl_name(w, wn, sizeof wn);
    base_config(&cfg, s, w);
    progress("%s %s: capture", s->def->name, wn);
    if (cap_capture(&ws, &cfg, &r, &PK)) exit(1);
    s->rays[w] = r.n;
    s->packets[w] = r.npk;
    memcpy(s->kind_rays[w], r.kind_rays, sizeof r.kind_rays);
    progress("%s %s: %zu rays in %zu packets; checking modes against SINGLE", s->def->name, wn, r.n,
             r.npk);
    for (m = 1; m < NMODES; m++) verify(s->def->name, wn, ws.scene, &r, modes[m], NULL);
    cap_kind_index_build(&ki, &r);
    progress("%s %s: timing %d repeats", s->def->name, wn, O.repeats);
    for (rep = 0; rep < O.repeats; rep++)
      for (m = 0; m < NMODES; m++) {
        int mm = (m + rep) % NMODES;
        if (mm == 0 && rep >= O.single_repeats) continue;
        meas_add(&s->trace[w][mm], cap_time_pass(ws.scene, &r, &ki, modes[mm], NULL, ks, &PK));
        for (j = 0; j < BENCH_KINDS; j++) meas_add(&s->kind_t[w][mm][j], ks[j]);
      }
    for (m = 0; m < NMODES; m++)
      json_meas(s->def->name, "trace", wl_workload_name(wls[w].w), wls[w].bounces,
                arpr_mode_name(modes[m]), "", &s->trace[w][m], r.n);
    if (w == WL_DIFF2) {
      bench_mesh bm;
      void *h;
      bm.positions = ws.mesh.positions; bm.vertex_count = ws.mesh.vertex_count;
      bm.indices = ws.mesh.indices; bm.triangle_count = ws.mesh.triangle_count; bm.branching = O.branching;
      progress("%s %s: counters (Table 4)", s->def->name, wn);
      h = bs_open(&bm, err, sizeof err);
      if (!h) fprintf(stderr, "bench: %s\n", err);
      else if (bs_stats_enabled()) {
        for (m = 0; m < NMODES; m++) {
          long bad = bs_trace(h, &r, modes[m], NULL, &s->t4[m]);
          if (bad) {
            fprintf(stderr, "bench: ABORT: counting build, mode %s: %ld answers differ from SINGLE\n",
                    mode_label[m], bad);
            exit(3);
          }
        }
        s->have_t4 = 1;
      }
      bs_close(h);
      if (s - SR == bar_scene) studies(s, &ws, &r, &ki);
    }
    free(ki.idx);
    cap_free(&r);
  }
  /* full renders, one thread, seconds per frame */
  for (w = 0; w < NWL; w++) {
    wl_config cfg;
    char wn[64];
    wl_name(w, wn, sizeof wn);
    progress("%s %s: full renders, %d repeats", s->def->name, wn, O.render_repeats);
    base_config(&cfg, s, w);
    for (rep = 0; rep < O.render_repeats; rep++)
      for (m = 0; m < NMODES; m++) {
        int mm = (m + rep) % NMODES;
        wl_result res;
        if (mm == 0 && rep >= O.single_repeats) continue;
        cfg.mode = modes[mm];
        if (wl_render(&ws, &cfg, img, &res) != ARPR_OK) { fprintf(stderr, "bench: render failed\n"); exit(1); }
        meas_add(&s->render[w][mm], res.seconds);
      }
    for (m = 0; m < NMODES; m++)
      json_meas(s->def->name, "render", wl_workload_name(wls[w].w), wls[w].bounces,
                arpr_mode_name(modes[m]), "", &s->render[w][m], s->rays[w]);
  }
  if (s - SR == bar_scene) { /* all threads against one, ADAPTIVE diffuse 2 */
    wl_config cfg;
    long nc = sysconf(_SC_NPROCESSORS_ONLN);
    nthreads_all = nc > 1 ? (int)nc : 1;
    progress("%s: threads 1 vs %d", s->def->name, nthreads_all);
    base_config(&cfg, s, WL_DIFF2);
    cfg.mode = ARPR_MODE_ADAPTIVE;
    for (rep = 0; rep < O.render_repeats; rep++)
      for (i = 0; i < 2; i++) {
        wl_result res;
        cfg.threads = ((i + rep) % 2) ? nthreads_all : 1;
        if (wl_render(&ws, &cfg, img, &res) != ARPR_OK) exit(1);
        meas_add(cfg.threads == 1 ? &thr_1 : &thr_n, res.seconds);
      }
    json_meas(s->def->name, "threads_1", "diffuse", 2, "adaptive", "", &thr_1, s->rays[WL_DIFF2]);
    json_meas(s->def->name, "threads_all", "diffuse", 2, "adaptive", "", &thr_n, s->rays[WL_DIFF2]);
  }
  free(img);
  wl_scene_free(&ws);
  s->ok = 1;
}

/* ---- report ---- */
static void cell_time(const meas *m, const meas *single) {
  double t = med(m), s0 = med(single);
  if (m->n < 2) out(" %.3f (%.2fx) n=1 |", t, s0 / t);
  else out(" %.3f (%.2fx) ±%.0f%% |", t, s0 / t, spread(m));
}

static void perf_tables(const char *what, int render) {
  static const char *const groups[3] = {"specular", "glossy", "diffuse"};
  int g, i, b, m;
  for (g = 0; g < 3; g++) {
    out("\n**%s, %s** (seconds; speed-up over SINGLE; ±spread = (max-min)/median)\n\n", groups[g], what);
    out("| scene | bounces | rays | SINGLE | SIMD | PACKET | ADAPTIVE | EXACT |\n");
    out("|---|--:|--:|--:|--:|--:|--:|--:|\n");
    for (b = 0; b < 3; b++) {
      int w = 3 * g + b;
      for (i = 0; i < nsr; i++) {
        scene_res *s = &SR[i];
        const meas *row = render ? s->render[w] : s->trace[w];
        if (!s->ok) continue;
        out("| %s | %d | %.2fM |", s->def->name, wls[w].bounces, 1e-6 * (double)s->rays[w]);
        for (m = 0; m < NMODES; m++) cell_time(&row[m], &row[0]);
        out("\n");
      }
    }
  }
}

static double per_ray(uint64_t v, const arpr_stats *st) {
  return st->rays ? (double)v / (double)st->rays : 0.0;
}

static void table4(void) {
  static const char *const rows[6] = {"Box", "IA", "Reorder", "Tri", "Trav", "Prim"};
  static const double paper[6][NMODES] = {{46.6, 23.1, 49.4, 16.3, 14.0}, {0.0, 0.0, 6.7, 0.2, 0.2},
                                          {0.0, 0.0, 0.0, 3.2, 8.9},      {6.0, 4.7, 7.5, 4.9, 4.2},
                                          {46.6, 23.1, 7.9, 4.5, 4.5},    {6.0, 4.7, 3.1, 2.2, 2.2}};
  int i, k, m;
  out("\n## Table 4: architecture-independent counters, 2-bounce diffuse\n\n");
  out("Per ray (counter / rays traced) over the whole render's captured rays, counting build "
      "(`-DARPR_STATS`, never timed). A SIMD box or triangle test of up to one register of rays (the back end's lanes) counts 1; a node "
      "visited by a packet is one traversal step; a leaf visited by a packet one primitive visit.\n");
  for (i = 0; i < nsr; i++) {
    scene_res *s = &SR[i];
    if (!s->ok || !s->have_t4) continue;
    out("\n**%s** (%llu rays)\n\n| per ray | SINGLE | SIMD | PACKET | ADAPTIVE | EXACT |\n"
        "|---|--:|--:|--:|--:|--:|\n", s->def->name, (unsigned long long)s->t4[0].rays);
    for (k = 0; k < 6; k++) {
      out("| %s |", rows[k]);
      for (m = 0; m < NMODES; m++) {
        const arpr_stats *st = &s->t4[m];
        uint64_t v = k == 0 ? st->box_tests : k == 1 ? st->interval_tests : k == 2 ? st->reorder_moves
                   : k == 3 ? st->triangle_tests : k == 4 ? st->traversal_steps : st->primitive_visits;
        out(" %.2f |", per_ray(v, st));
      }
      out("\n");
    }
    out("| all-hit tests / successes / wrong |");
    for (m = 0; m < NMODES; m++)
      out(" %.2f / %.2f / %.3f |", per_ray(s->t4[m].allhit_tests, &s->t4[m]),
          per_ray(s->t4[m].allhit_success, &s->t4[m]), per_ray(s->t4[m].allhit_wrong, &s->t4[m]));
    out("\n| all-miss tests / successes |");
    for (m = 0; m < NMODES; m++)
      out(" %.2f / %.2f |", per_ray(s->t4[m].allmiss_tests, &s->t4[m]),
          per_ray(s->t4[m].allmiss_success, &s->t4[m]));
    out("\n| compactions |");
    for (m = 0; m < NMODES; m++) out(" %.3f |", per_ray(s->t4[m].compactions, &s->t4[m]));
    out("\n");
  }
  out("\n**paper, Conference** (Manta, 4-wide SSE; Reorder counts copies into a new packet)\n\n"
      "| per ray | SINGLE | SIMD | PACKET | ADAPTIVE | EXACT |\n|---|--:|--:|--:|--:|--:|\n");
  for (k = 0; k < 6; k++) {
    out("| %s |", rows[k]);
    for (m = 0; m < NMODES; m++) out(" %.1f |", paper[k][m]);
    out("\n");
  }
}

/* Mrays/s of mode m over the rays of kinds [k0, k1] of workload w */
static double mrays(const scene_res *s, int w, int m, int k0, int k1, meas *samples) {
  uint64_t n = 0;
  int k, rep;
  meas tot;
  memset(&tot, 0, sizeof tot);
  for (k = k0; k <= k1; k++) n += s->kind_rays[w][k];
  for (rep = 0; rep < s->kind_t[w][m][0].n; rep++) {
    double t = 0.0;
    for (k = k0; k <= k1; k++) t += s->kind_t[w][m][k].v[rep];
    meas_add(&tot, t);
  }
  if (samples) *samples = tot;
  return med(&tot) > 0 ? 1e-6 * (double)n / med(&tot) : 0.0;
}

static void bar_table(void) {
  static const struct { const char *name; int w, k0, k1; double bar[4]; } rows[] = {
      {"primary (diffuse-2 capture)", WL_DIFF2, WL_KIND_PRIMARY, WL_KIND_PRIMARY, {9.8, 10.7, 35.4, 12.0}},
      {"shadow (occlusion, diffuse-2)", WL_DIFF2, WL_KIND_SHADOW, WL_KIND_SHADOW, {13.7, 21.8, 24.0, 21.2}},
      {"diffuse bounce 1", WL_DIFF2, WL_KIND_BOUNCE(1), WL_KIND_BOUNCE(1), {NAN, NAN, NAN, NAN}},
      {"diffuse bounce 2", WL_DIFF2, WL_KIND_BOUNCE(2), WL_KIND_BOUNCE(2), {5.6, 5.5, 5.4, 5.3}},
      {"specular chain of 10 (bounce rays 1-10)", WL_SPEC10, WL_KIND_BOUNCE(1), WL_KIND_BOUNCE(10),
       {6.1, 6.4, 5.9, 7.0}},
      {"specular-10, all rays", WL_SPEC10, 0, WL_KIND_BOUNCE(10), {NAN, NAN, NAN, NAN}},
  };
  const scene_res *s;
  int i, m, k;
  if (bar_scene < 0 || !SR[bar_scene].ok) return;
  s = &SR[bar_scene];
  out("\n## Rays per second per ray kind (the bar to beat)\n\n");
  out("Millions of rays per second, one thread, %s at %dx%d, 256-ray packets from 16x16 tiles, "
      "median of %d repeats of tracing the captured rays (loading each packet from the capture "
      "included). The four \"bar\" columns are DESIGN.md's numbers (measured elsewhere: Embree 3 "
      "and tinybvh on a 2-core AMD EPYC with AVX-512, Conference 512x512); they are copied, not "
      "re-measured here (see EMBREE.md for Embree on these very rays).%s\n\n",
      s->def->name, s->width, s->height, O.repeats,
      strcmp(s->def->name, "conference") ? " **This scene is not Conference: the bar does not apply.**" : "");
  out("| rays | count | bar: Embree3 1 | bar: Embree3 16 | bar: Embree3 stream | bar: tinybvh BVH8 |"
      " SINGLE | SIMD | PACKET | ADAPTIVE | EXACT | best arpr / best bar |\n");
  out("|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  for (i = 0; i < (int)(sizeof rows / sizeof rows[0]); i++) {
    double best = 0.0, bestbar = 0.0;
    uint64_t n = 0;
    for (k = rows[i].k0; k <= rows[i].k1; k++) n += s->kind_rays[rows[i].w][k];
    out("| %s | %.2fM |", rows[i].name, 1e-6 * (double)n);
    for (k = 0; k < 4; k++) {
      if (isnan(rows[i].bar[k])) out(" - |");
      else { out(" %.1f |", rows[i].bar[k]); if (rows[i].bar[k] > bestbar) bestbar = rows[i].bar[k]; }
    }
    for (m = 0; m < NMODES; m++) {
      meas sm;
      double v = mrays(s, rows[i].w, m, rows[i].k0, rows[i].k1, &sm);
      if (v > best) best = v;
      out(" %.2f ±%.0f%% |", v, spread(&sm));
    }
    if (bestbar > 0) out(" %.2f |\n", best / bestbar);
    else out(" - |\n");
  }
}

static void svg_path(char *buf, size_t n, const char *name) {
  snprintf(buf, n, "%s/%s", O.svg_dir, name);
}

/* figures link relative to the markdown file's folder when they sit below it */
static void fig_link(const char *title, const char *name) {
  const char *dir = O.svg_dir, *slash = O.out_md ? strrchr(O.out_md, '/') : NULL;
  size_t n = slash ? (size_t)(slash - O.out_md) : 0;
  if (slash && !strncmp(dir, O.out_md, n) && dir[n] == '/') dir += n + 1;
  out("- [%s](%s/%s)\n", title, dir, name);
}

static void figures(void) {
  const scene_res *s;
  double x[ARPR_STATS_DEPTHS], yt[ARPR_STATS_DEPTHS], yl[ARPR_STATS_DEPTHS];
  double wx[ARPR_STATS_WIDTHS], ys[3][ARPR_STATS_WIDTHS], yf[3][ARPR_STATS_WIDTHS];
  double u[3][ARPR_STATS_DEPTHS];
  svg_series se[4];
  char path[1024], title[256];
  int d, nd = 0, m, k;
  static const int fm[3] = {2, 3, 4}; /* PACKET, ADAPTIVE, EXACT */
  if (bar_scene < 0 || !O.svg_dir) return;
  s = &SR[bar_scene];
  if (!have_fig || !s->have_t4) return;
  mkdir(O.svg_dir, 0777);
  for (d = 0; d < ARPR_STATS_DEPTHS; d++)
    if (st_tight.depth_scalar_tests[d] || st_loose.depth_scalar_tests[d] || s->t4[2].depth_lanes[d])
      nd = d + 1;
  for (d = 0; d < nd; d++) {
    x[d] = d;
    yt[d] = per_ray(st_tight.depth_ia_skipped[d], &st_tight);
    yl[d] = per_ray(st_loose.depth_ia_skipped[d], &st_loose);
  }
  se[0].name = "tight"; se[0].n = nd; se[0].x = x; se[0].y = yt;
  se[1].name = "loose"; se[1].n = nd; se[1].x = x; se[1].y = yl;
  snprintf(title, sizeof title, "IA benefit: rays skipped by interval tests, %s diffuse-2, ADAPTIVE", s->def->name);
  svg_path(path, sizeof path, "ia_skipped.svg");
  svg_plot(path, title, "BVH depth", "ray tests skipped per ray", 0, se, 2);
  for (k = 0; k < ARPR_STATS_WIDTHS; k++) wx[k] = (double)(4 << k);
  for (m = 0; m < 3; m++) {
    const arpr_stats *st = &s->t4[fm[m]];
    for (k = 0; k < ARPR_STATS_WIDTHS; k++) {
      ys[m][k] = st->sim_box_tests[k] ? (double)st->sim_box_scalar / (double)st->sim_box_tests[k] : NAN;
      yf[m][k] = st->sim_leaf_tests[k] ? (double)st->sim_leaf_scalar / (double)st->sim_leaf_tests[k] : NAN;
    }
    for (d = 0; d < nd; d++)
      u[m][d] = st->depth_lanes[d] ? (double)st->depth_active_rays[d] / (double)st->depth_lanes[d] : NAN;
  }
  for (m = 0; m < 3; m++) { se[m].name = mode_label[fm[m]]; se[m].n = ARPR_STATS_WIDTHS; se[m].x = wx; se[m].y = ys[m]; }
  snprintf(title, sizeof title, "SIMD speed-up over scalar: boxes, %s diffuse-2", s->def->name);
  svg_path(path, sizeof path, "simd_box.svg");
  svg_plot(path, title, "simulated SIMD width", "scalar box tests / SIMD box tests", 1, se, 3);
  for (m = 0; m < 3; m++) se[m].y = yf[m];
  snprintf(title, sizeof title, "SIMD speed-up over scalar: leaves, %s diffuse-2", s->def->name);
  svg_path(path, sizeof path, "simd_leaf.svg");
  svg_plot(path, title, "simulated SIMD width", "scalar leaf tests / SIMD leaf tests", 1, se, 3);
  for (m = 0; m < 3; m++) { se[m].n = nd; se[m].x = x; se[m].y = u[m]; }
  snprintf(title, sizeof title, "SIMD utilisation per depth at 16 wide, %s diffuse-2", s->def->name);
  svg_path(path, sizeof path, "utilisation.svg");
  svg_plot(path, title, "BVH depth", "active rays / lanes (16-wide groups)", 0, se, 3);
  if (have_thr) {
    double tx[NTHR], ty[NTHR], tm[NTHR];
    for (k = 0; k < NTHR; k++) {
      tx[k] = 0.1 * k; ty[k] = med(&thr_t[k]) * 1e3;
      tm[k] = per_ray(st_thr[k].reorder_moves, &st_thr[k]);
    }
    se[0].name = "ms per pass"; se[0].n = NTHR; se[0].x = tx; se[0].y = ty;
    snprintf(title, sizeof title, "Reorder threshold vs time, ADAPTIVE, %s diffuse-2", s->def->name);
    svg_path(path, sizeof path, "threshold_time.svg");
    svg_plot(path, title, "reorder threshold (SIMD utilisation)", "milliseconds (median)", 0, se, 1);
    se[0].name = "moves per ray"; se[0].y = tm;
    snprintf(title, sizeof title, "Reorder threshold vs reorder moves, %s diffuse-2", s->def->name);
    svg_path(path, sizeof path, "threshold_moves.svg");
    svg_plot(path, title, "reorder threshold (SIMD utilisation)", "reorder moves per ray", 0, se, 1);
  }
  if (have_sizes) {
    double sx[NSIZES], sy[4][NSIZES];
    for (k = 0; k < NSIZES; k++) sx[k] = sizes[k];
    for (m = 0; m < 4; m++) {
      for (k = 0; k < NSIZES; k++) sy[m][k] = med(&size_t_[k][m + 1]) * 1e3;
      se[m].name = mode_label[m + 1]; se[m].n = NSIZES; se[m].x = sx; se[m].y = sy[m];
    }
    snprintf(title, sizeof title, "Packet size vs time (PACKET_MAX 4096 build), %s diffuse-2", s->def->name);
    svg_path(path, sizeof path, "packet_size.svg");
    svg_plot(path, title, "rays per packet", "milliseconds (median)", 1, se, 4);
  }
  out("\n## Figures (%s, 2-bounce diffuse, counting build)\n\n", s->def->name);
  fig_link("(a) IA benefit: rays skipped by interval tests per BVH depth, tight vs loose intervals", "ia_skipped.svg");
  fig_link("(b) SIMD speed-up over scalar against simulated SIMD width: boxes", "simd_box.svg");
  fig_link("(b) SIMD speed-up over scalar against simulated SIMD width: leaves", "simd_leaf.svg");
  fig_link("(c) SIMD utilisation per BVH depth at 16 wide", "utilisation.svg");
  if (have_thr) {
    fig_link("reorder threshold vs time", "threshold_time.svg");
    fig_link("reorder threshold vs reorder moves", "threshold_moves.svg");
  }
  if (have_sizes) fig_link("packet size vs time", "packet_size.svg");
  out("\nFigure data: (b)");
  for (m = 0; m < 3; m++) {
    out(" %s boxes", mode_label[fm[m]]);
    for (k = 0; k < ARPR_STATS_WIDTHS; k++) out(" %d:%.2f", 4 << k, ys[m][k]);
    out(", leaves");
    for (k = 0; k < ARPR_STATS_WIDTHS; k++) out(" %d:%.2f", 4 << k, yf[m][k]);
    out(";");
  }
  out("\n");
}

static void extra_tables(void) {
  int i, m, k;
  const scene_res *s = bar_scene >= 0 ? &SR[bar_scene] : NULL;
  out("\n## Scenes: build time, SAH cost, memory\n\n");
  out("Build: binned SAH, one thread, median of %d builds (DESIGN.md's bar: about 0.19 s for "
      "Conference).\n\n", SR[0].build.n);
  out("| scene | stands for | triangles | degenerate | nodes | leaves | max depth | build s | SAH cost |"
      " bytes/triangle | OBJ load s |\n|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  for (i = 0; i < nsr; i++) {
    const scene_res *r = &SR[i];
    if (!r->ok) continue;
    out("| %s | %s | %u | %u | %u | %u | %u | %.3f ±%.0f%% | %.2f | %.1f | %.2f |\n", r->def->name,
        r->def->paper, r->info.triangle_count, r->info.degenerate_count, r->info.node_count,
        r->info.leaf_count, r->info.max_depth, med(&r->build), spread(&r->build), r->info.sah_cost,
        r->info.bytes_per_triangle, r->load_s);
  }
  if (!s || !s->ok) return;
  if (have_thr) {
    out("\n## Reorder threshold continuum (ADAPTIVE, %s diffuse-2)\n\n", s->def->name);
    out("0 never reorders, 1 always; the default is 0.5. Time: captured rays, timing build, median of "
        "%d (thresholds interleaved); counters: counting build.\n\n", O.study_repeats);
    out("| threshold | seconds | spread | reorder moves / ray | compactions / ray | box tests / ray |"
        " traversal steps / ray |\n|--:|--:|--:|--:|--:|--:|--:|\n");
    for (k = 0; k < NTHR; k++)
      out("| %.1f | %.4f | ±%.0f%% | %.2f | %.3f | %.2f | %.2f |\n", 0.1 * k, med(&thr_t[k]),
          spread(&thr_t[k]), per_ray(st_thr[k].reorder_moves, &st_thr[k]),
          per_ray(st_thr[k].compactions, &st_thr[k]), per_ray(st_thr[k].box_tests, &st_thr[k]),
          per_ray(st_thr[k].traversal_steps, &st_thr[k]));
  }
  if (have_sizes) {
    out("\n## Packet size (%s diffuse-2)\n\n", s->def->name);
    out("workloads.h always renders 16x16 tiles (wl_config has no tile size), so the captured rays "
        "are re-grouped instead: the rays of each kind (primary; shadow of depth d; bounce d) in "
        "capture order (tile by tile, pixel order inside a tile) are chopped into packets of N. "
        "At 256 this differs from the rendered packets, which shrink as paths leave the scene. "
        "Traced with a second build of arpr.h with `ARPR_PACKET_MAX=4096` (every size, including "
        "256, through that build). Seconds, median of %d, ±spread.\n\n", O.study_repeats);
    out("| rays per packet | packets | SIMD | PACKET | ADAPTIVE | EXACT |\n|--:|--:|--:|--:|--:|--:|\n");
    for (k = 0; k < NSIZES; k++) {
      out("| %d | %zu |", sizes[k], size_packets[k]);
      for (m = 1; m < NMODES; m++) out(" %.4f ±%.0f%% |", med(&size_t_[k][m]), spread(&size_t_[k][m]));
      out("\n");
    }
  }
  if (thr_1.n) {
    out("\n## Threads (ADAPTIVE full render, %s diffuse-2)\n\n", s->def->name);
    out("| threads | seconds | spread | speed-up |\n|--:|--:|--:|--:|\n");
    out("| 1 | %.3f | ±%.0f%% | 1.00 |\n", med(&thr_1), spread(&thr_1));
    out("| %d | %.3f | ±%.0f%% | %.2f |\n", nthreads_all, med(&thr_n), spread(&thr_n), med(&thr_1) / med(&thr_n));
    out("\nThe machine is shared with other work: the all-threads time depends on what else runs.\n");
  }
}

static void ray_table(void) {
  int i, w, k;
  out("\n## Rays\n\nCaptured rays per workload (one path per pixel; every hit sends one shadow ray; "
      "a path ends when it leaves the scene). Packets: as traced by the renderer (16x16 tiles; "
      "shadow and bounce packets hold the live paths of a tile).\n\n");
  out("| scene | workload | rays | primary | shadow | bounce rays | packets | rays/packet |\n"
      "|---|---|--:|--:|--:|--:|--:|--:|\n");
  for (i = 0; i < nsr; i++) {
    const scene_res *s = &SR[i];
    if (!s->ok) continue;
    for (w = 0; w < NWL; w++) {
      uint64_t b = 0;
      char wn[64];
      for (k = WL_KIND_BOUNCE(1); k < BENCH_KINDS; k++) b += s->kind_rays[w][k];
      wl_name(w, wn, sizeof wn);
      out("| %s | %s | %llu | %llu | %llu | %llu | %llu | %.1f |\n", s->def->name, wn,
          (unsigned long long)s->rays[w], (unsigned long long)s->kind_rays[w][WL_KIND_PRIMARY],
          (unsigned long long)s->kind_rays[w][WL_KIND_SHADOW], (unsigned long long)b,
          (unsigned long long)s->packets[w], s->packets[w] ? (double)s->rays[w] / (double)s->packets[w] : 0.0);
    }
  }
}

/* automatic ordering checks: where the paper's ordering holds */
static void ordering(void) {
  int i;
  out("\n## Ordering checks (automatic, from the trace tables above)\n\n");
  out("The paper: ADAPTIVE close to PACKET on coherent rays (specular 2, glossy 0, diffuse 0), "
      "ahead of SIMD and PACKET on 2-bounce diffuse. Ratios of median trace times (>1: ADAPTIVE faster).\n\n");
  out("| scene | spec-2 PACKET/ADAPTIVE | diffuse-0 PACKET/ADAPTIVE | spec-10 PACKET/ADAPTIVE |"
      " diffuse-2 SIMD/ADAPTIVE | diffuse-2 PACKET/ADAPTIVE | diffuse-2 EXACT/ADAPTIVE | diffuse-2 fastest |\n"
      "|---|--:|--:|--:|--:|--:|--:|---|\n");
  for (i = 0; i < nsr; i++) {
    const scene_res *s = &SR[i];
    int m, best = 0;
    if (!s->ok) continue;
    for (m = 1; m < NMODES; m++) if (med(&s->trace[WL_DIFF2][m]) < med(&s->trace[WL_DIFF2][best])) best = m;
    out("| %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %s |\n", s->def->name,
        med(&s->trace[0][2]) / med(&s->trace[0][3]), med(&s->trace[6][2]) / med(&s->trace[6][3]),
        med(&s->trace[2][2]) / med(&s->trace[2][3]), med(&s->trace[WL_DIFF2][1]) / med(&s->trace[WL_DIFF2][3]),
        med(&s->trace[WL_DIFF2][2]) / med(&s->trace[WL_DIFF2][3]),
        med(&s->trace[WL_DIFF2][4]) / med(&s->trace[WL_DIFF2][3]), mode_label[best]);
  }
}

static void append_file(const char *path, const char *heading) {
  FILE *f = fopen(path, "r");
  char line[4096];
  if (!f) return;
  out("\n%s\n\n", heading);
  while (fgets(line, sizeof line, f)) out("%s", line);
  fclose(f);
}

static void header(time_t start) {
  char model[256] = "unknown", date[64], *p;
  FILE *f = fopen("/proc/cpuinfo", "r");
  int cores = 0, i;
  char line[1024];
  if (f) {
    while (fgets(line, sizeof line, f)) {
      if (!strncmp(line, "model name", 10) && (p = strchr(line, ':'))) {
        snprintf(model, sizeof model, "%s", p + 2);
        model[strcspn(model, "\n")] = 0;
      }
      if (!strncmp(line, "processor", 9)) cores++;
    }
    fclose(f);
  }
  strftime(date, sizeof date, "%Y-%m-%d %H:%M:%S UTC", gmtime(&start));
  out("# arpr bench results\n\n");
  out("Written by `build/bench` (bench/bench.c); re-run `make bench` to regenerate. See bench/README.md "
      "for the method and what each table means.\n\n");
  out("- date: %s\n- machine: %s, %d logical cores (/proc/cpuinfo); one thread unless said\n", date, model, cores);
  out("- compiler: %s\n- flags: `%s`\n", __VERSION__, BENCH_FLAGS);
  out("- arpr.h %d.%d.%d (git %s), SIMD back end: %s\n", ARPR_VERSION_MAJOR, ARPR_VERSION_MINOR, ARPR_VERSION_PATCH, BENCH_GIT,
#if defined(ARPR__SSE)
      ARPR__W == 16 ? "AVX-512 (16 lanes)" : ARPR__W == 8 ? "AVX2 (8 lanes)" : ARPR__W == 4 ? "SSE (4 lanes)" : "scalar (1 lane)"
#else
      "see the flags"
#endif
  );
  if (O.branching == 2) out("- tree: binary (`--branching 2`: the paper's; every mode on it, SINGLE scalar)\n");
  else out("- tree: wide, %d slots per node%s\n", O.branching ? O.branching : 8, O.branching ? "" : " (the default)");
  out("- resolution:");
  for (i = 0; i < nsr; i++) out(" %s %dx%d%s", SR[i].def->name, SR[i].width, SR[i].height, i + 1 < nsr ? "," : ";");
  out(" 1 path per pixel, 16x16 tiles = 256-ray packets; %d timing repeats "
      "(trace; SINGLE %d) and %d (full renders), %d for the threshold and packet-size studies; "
      "modes interleaved\n", O.repeats, O.single_repeats, O.render_repeats,
      O.study_repeats);
  out("- scenes dir `%s`:", O.scenes_dir);
  for (i = 0; i < nsr; i++) out(" %s (`%s`, %s)%s", SR[i].def->name, SR[i].def->file, SR[i].def->paper, i + 1 < nsr ? "," : "");
  out("\n");
}

static void usage(FILE *f) {
  fprintf(f, "usage: bench [--scenes-dir DIR] [--scenes a,b,c] [--quick] [--res WxH] [--repeats N]\n"
             "  [--bar-res WxH] [--render-repeats N] [--single-repeats N] [--study-repeats N] [--out-md FILE] [--svg-dir DIR] [--json] [--embree-md FILE]\n"
             "  [--branching 2|4|8] (the scenes' tree; default the library's, 8; make bench: 2, the paper's binary tree)\n"
             "scenes: sponza, fairy (sibenik when no fairy folder), sibenik, conference, atrium\n"
             "default: sponza,fairy,conference from ../shared/scenes (else scenes/), 512x512, 3 repeats\n"
             "--quick: the shipped scenes/atrium.obj at 128x128\n");
}

static int parse_args(int argc, char **argv) {
  int i, res = 0, rep = 0, rrep = 0;
  struct stat sb;
  memset(&O, 0, sizeof O);
  O.width = O.height = 512;
  O.repeats = 3;
  for (i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--help")) { usage(stdout); exit(0); }
    else if (!strcmp(a, "--quick")) O.quick = 1;
    else if (!strcmp(a, "--json")) O.json = 1;
    else if (!v) { fprintf(stderr, "bench: %s needs a value\n", a); return 2; }
    else {
      i++;
      if (!strcmp(a, "--scenes-dir")) O.scenes_dir = v;
      else if (!strcmp(a, "--scenes")) snprintf(O.scene_list, sizeof O.scene_list, "%s", v);
      else if (!strcmp(a, "--out-md")) O.out_md = v;
      else if (!strcmp(a, "--svg-dir")) O.svg_dir = v;
      else if (!strcmp(a, "--embree-md")) O.embree_md = v;
      else if (!strcmp(a, "--branching")) {
        O.branching = atoi(v);
        if (O.branching != 2 && O.branching != 4 && O.branching != 8) { fprintf(stderr, "bench: --branching 2, 4 or 8\n"); return 2; }
      }
      else if (!strcmp(a, "--res")) {
        if (sscanf(v, "%dx%d", &O.width, &O.height) != 2 || O.width < 16 || O.height < 16 ||
            O.width > 8192 || O.height > 8192) { fprintf(stderr, "bench: bad --res %s\n", v); return 2; }
        res = 1;
      } else if (!strcmp(a, "--bar-res")) {
        if (sscanf(v, "%dx%d", &O.bar_width, &O.bar_height) != 2 || O.bar_width < 16 || O.bar_height < 16 ||
            O.bar_width > 8192 || O.bar_height > 8192) { fprintf(stderr, "bench: bad --bar-res %s\n", v); return 2; }
      } else if (!strcmp(a, "--repeats")) {
        O.repeats = atoi(v); rep = 1;
        if (O.repeats < 1 || O.repeats > MAXREP) { fprintf(stderr, "bench: --repeats 1..%d\n", MAXREP); return 2; }
      } else if (!strcmp(a, "--single-repeats") || !strcmp(a, "--study-repeats")) {
        int n = atoi(v);
        if (n < 1 || n > MAXREP) { fprintf(stderr, "bench: %s 1..%d\n", a, MAXREP); return 2; }
        if (a[2] == 's' && a[3] == 'i') O.single_repeats = n; else O.study_repeats = n;
      } else if (!strcmp(a, "--render-repeats")) {
        O.render_repeats = atoi(v); rrep = 1;
        if (O.render_repeats < 1 || O.render_repeats > MAXREP) { fprintf(stderr, "bench: --render-repeats 1..%d\n", MAXREP); return 2; }
      } else { fprintf(stderr, "bench: unknown option %s\n", a); usage(stderr); return 2; }
    }
  }
  if (O.quick) {
    if (!res) O.width = O.height = 128;
    if (!O.scene_list[0]) snprintf(O.scene_list, sizeof O.scene_list, "atrium");
    if (!rep) O.repeats = 3;
  }
  if (!rrep) O.render_repeats = O.repeats;
  if (!O.single_repeats || O.single_repeats > O.repeats) O.single_repeats = O.repeats;
  if (!O.study_repeats) O.study_repeats = O.repeats;
  if (!O.scene_list[0]) snprintf(O.scene_list, sizeof O.scene_list, "sponza,fairy,conference");
  if (!O.scenes_dir)
    O.scenes_dir = (!O.quick && stat("../shared/scenes", &sb) == 0 && S_ISDIR(sb.st_mode)) ? "../shared/scenes" : "scenes";
  return -1;
}

/* the scene list: names to definitions and paths (fairy -> sibenik) */
static int resolve_scenes(void) {
  char list[256], *tok, *save = NULL;
  int j;
  struct stat sb;
  snprintf(list, sizeof list, "%s", O.scene_list);
  for (tok = strtok_r(list, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
    const scene_def *d = NULL;
    char dir[1024];
    for (j = 0; j < NDEFS; j++) if (!strcmp(tok, scene_defs[j].name)) d = &scene_defs[j];
    if (!d) { fprintf(stderr, "bench: unknown scene '%s' (see --help)\n", tok); return 2; }
    if (!strcmp(d->name, "fairy")) {
      snprintf(dir, sizeof dir, "%s/fairy", O.scenes_dir);
      if (stat(dir, &sb) != 0) {
        progress("no %s folder: sibenik stands in for Fairy Forest", dir);
        for (j = 0; j < NDEFS; j++) if (!strcmp(scene_defs[j].name, "sibenik")) d = &scene_defs[j];
      }
    }
    if (nsr >= MAXSCENES) { fprintf(stderr, "bench: at most %d scenes\n", MAXSCENES); return 2; }
    SR[nsr].def = d;
    if (!strcmp(d->name, "atrium") && stat("scenes/atrium.obj", &sb) == 0 && strcmp(O.scenes_dir, "scenes"))
      snprintf(SR[nsr].path, sizeof SR[nsr].path, "scenes/atrium.obj");
    else
      snprintf(SR[nsr].path, sizeof SR[nsr].path, "%s/%s", O.scenes_dir, d->file);
    if (stat(SR[nsr].path, &sb) != 0) { fprintf(stderr, "bench: %s: no such file\n", SR[nsr].path); return 1; }
    if (!strcmp(d->name, "conference")) bar_scene = nsr;
    nsr++;
  }
  if (nsr == 0) { fprintf(stderr, "bench: no scenes\n"); return 2; }
  if (bar_scene < 0) bar_scene = nsr - 1;
  for (j = 0; j < nsr; j++) {
    SR[j].width = O.width; SR[j].height = O.height;
    if (j == bar_scene && O.bar_width) { SR[j].width = O.bar_width; SR[j].height = O.bar_height; }
  }
  return -1;
}

int main(int argc, char **argv) {
  int rc, i;
  time_t start = time(NULL);
  double t0 = bench_now();
  if ((rc = parse_args(argc, argv)) >= 0) return rc;
  if ((rc = resolve_scenes()) >= 0) return rc;
  for (i = 0; i < nsr; i++) run_scene(&SR[i]);
  header(start);
  out("\n## Cameras\n\n| scene | camera (eye; look-at; vertical fov) |\n|---|---|\n");
  for (i = 0; i < nsr; i++) {
    const float *c = SR[i].def->camera;
    if (SR[i].def->has_camera)
      out("| %s | %g,%g,%g; %g,%g,%g; %g |\n", SR[i].def->name, c[0], c[1], c[2], c[3], c[4], c[5], c[6]);
    else out("| %s | the file's `# arpr-camera` line, else workloads.h's default |\n", SR[i].def->name);
  }
  out("\n## Tables 1-3: tracing the captured rays (traversal only)\n\n");
  out("Every mode traces exactly the same rays (captured from one render), checked to give SINGLE's "
      "triangle ids, t bits and occlusion flags before any time is taken. Seconds for all rays of one "
      "frame, median of %d repeats, modes interleaved.\n", O.repeats);
  perf_tables("tracing captured rays", 0);
  out("\n## Tables 1-3: full render, seconds per frame (wl_render, one thread, shading included)\n");
  out("\nMedian of %d renders, modes interleaved. The paper's Tables 1-3 measure this.\n", O.render_repeats);
  perf_tables("full render", 1);
  ordering();
  table4();
  bar_table();
  extra_tables();
  figures();
  ray_table();
  if (O.embree_md) append_file(O.embree_md, "## Embree on the same rays (from `make bench-embree`)");
  if (!O.quick) append_file("bench/READING.md", "## Reading (hand-written, see its date; re-read after a re-run)");
  out("\n---\nbench wall time %.0f s\n", bench_now() - t0);
  if (O.out_md) {
    FILE *f = fopen(O.out_md, "w");
    if (!f || fwrite(md_buf, 1, md_len, f) != md_len || fclose(f)) {
      fprintf(stderr, "bench: cannot write %s\n", O.out_md);
      return 1;
    }
    progress("wrote %s", O.out_md);
  }
  free(md_buf);
  return 0;
}
