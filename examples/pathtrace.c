/* pathtrace.c - path tracer of OBJ scenes over arpr_render(): the paper's
   workloads (examples/workloads.h) in any traversal mode, written as a PNG,
   with one JSON line of timings (and traversal counters) on stdout.

   build/pathtrace SCENE.obj [--out FILE.png] [--res WxH] [--spp N]
       [--mode single|simd|packet|adaptive|exact|auto] [--threads N]
       [--workload material|diffuse|glossy|specular] [--bounces N] [--seed N]
       [--camera EX,EY,EZ,AX,AY,AZ,FOV] [--stats] [--threshold F] [--help]

   Config macros: defines ARPR_IMPLEMENTATION. build/pathtrace is compiled
   without ARPR_STATS (the counters cost time); build/pathtrace_stats is the
   same program with -DARPR_STATS, and --stats is only accepted there (the
   plain binary says so and exits 2). Errors: one line on stderr, exit 1
   (bad arguments: 2).
*/
#define _POSIX_C_SOURCE 200809L
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "obj.h"
#include "png.h"
#include "workloads.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h> /* isatty: progress as one rewritten line only on a terminal */

typedef struct options {
  const char *scene, *out;
  wl_config cfg;
  arpr_trace_options trace;
  int stats;
} options;

static void usage(FILE *f) {
  fprintf(f,
          "usage: pathtrace SCENE.obj [--out FILE.png] [--res WxH] [--spp N]\n"
          "  [--mode single|simd|packet|adaptive|exact|auto] [--threads N]\n"
          "  [--workload material|diffuse|glossy|specular] [--bounces N] [--seed N]\n"
          "  [--camera EX,EY,EZ,AX,AY,AZ,FOV] [--stats] [--threshold F] [--help]\n"
          "defaults: --out pathtrace.png --res 512x512 --spp 1 --mode auto --threads 1\n"
          "  --workload material --bounces 2 --seed 0; camera from the file or the bounds\n");
}

static int fail_arg(const char *opt, const char *val) {
  fprintf(stderr, "pathtrace: bad value '%s' for %s (see --help)\n", val ? val : "", opt);
  return 2;
}

/* strict integer in [lo, hi] */
static int parse_int(const char *s, long lo, long hi, long *out) {
  char *e;
  long v;
  if (!s || !*s) return -1;
  v = strtol(s, &e, 10);
  if (*e || v < lo || v > hi) return -1;
  *out = v;
  return 0;
}

static int parse_floats(const char *s, float *v, int n) {
  int i;
  char *e;
  for (i = 0; i < n; i++) {
    double d = strtod(s, &e);
    if (e == s || !(d == d) || d > 1e30 || d < -1e30) return -1;
    v[i] = (float)d;
    if (i + 1 < n && *e != ',') return -1;
    s = e + (i + 1 < n);
  }
  return *e ? -1 : 0;
}

static int parse_res(const char *s, wl_config *c) {
  long w, h;
  char buf[64], *x;
  if (strlen(s) >= sizeof buf) return -1;
  strcpy(buf, s);
  x = strchr(buf, 'x');
  if (!x) return -1;
  *x = 0;
  if (parse_int(buf, 1, 16384, &w) || parse_int(x + 1, 1, 16384, &h)) return -1;
  c->width = (int)w;
  c->height = (int)h;
  return 0;
}

static int known_option(const char *opt) {
  static const char *const names[] = { "--out", "--res", "--spp", "--threads", "--bounces", "--seed",
                                       "--mode", "--workload", "--camera", "--threshold" };
  size_t i;
  for (i = 0; i < sizeof names / sizeof names[0]; i++)
    if (!strcmp(opt, names[i])) return 1;
  return 0;
}

/* One option with its value; returns 0, or the exit code on error. */
static int parse_option(options *o, const char *opt, const char *val) {
  long n;
  wl_config *c = &o->cfg;
  if (!known_option(opt)) {
    fprintf(stderr, "pathtrace: unknown option %s (see --help)\n", opt);
    return 2;
  }
  if (!val) {
    fprintf(stderr, "pathtrace: %s needs a value (see --help)\n", opt);
    return 2;
  }
  if (!strcmp(opt, "--out")) o->out = val;
  else if (!strcmp(opt, "--res")) { if (parse_res(val, c)) return fail_arg(opt, val); }
  else if (!strcmp(opt, "--spp")) { if (parse_int(val, 1, 1 << 20, &n)) return fail_arg(opt, val); c->spp = (int)n; }
  else if (!strcmp(opt, "--threads")) { if (parse_int(val, 1, 1024, &n)) return fail_arg(opt, val); c->threads = (int)n; }
  else if (!strcmp(opt, "--bounces")) { if (parse_int(val, 0, WL_MAX_BOUNCES, &n)) return fail_arg(opt, val); c->bounces = (int)n; }
  else if (!strcmp(opt, "--seed")) { if (parse_int(val, 0, 0x7FFFFFFFL, &n)) return fail_arg(opt, val); c->seed = (uint32_t)n; }
  else if (!strcmp(opt, "--mode")) { if (arpr_mode_parse(val, &c->mode) != ARPR_OK) return fail_arg(opt, val); }
  else if (!strcmp(opt, "--workload")) { if (wl_workload_parse(val, &c->workload)) return fail_arg(opt, val); }
  else if (!strcmp(opt, "--camera")) {
    const char *bad;
    if (parse_floats(val, c->camera, 7)) return fail_arg(opt, val);
    if ((bad = wl_camera_problem(c->camera)) != NULL) {
      fprintf(stderr, "pathtrace: --camera %s: %s\n", val, bad);
      return 2;
    }
    c->has_camera = 1;
  }
  else if (!strcmp(opt, "--threshold")) {
    float t;
    if (parse_floats(val, &t, 1) || t < 0.0f || t > 1.0f) return fail_arg(opt, val);
    o->trace.reorder_threshold = t;
  } else {
    fprintf(stderr, "pathtrace: unknown option %s (see --help)\n", opt);
    return 2;
  }
  return 0;
}

/* Returns -1 to continue, or an exit code (0 after --help). */
static int parse_args(options *o, int argc, char **argv) {
  int i, rc;
  memset(o, 0, sizeof *o);
  o->out = "pathtrace.png";
  wl_config_default(&o->cfg);
  o->trace = arpr_trace_options_default();
  o->cfg.options = &o->trace;
  for (i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { usage(stdout); return 0; }
    if (!strcmp(argv[i], "--stats")) { o->stats = 1; continue; }
    if (argv[i][0] != '-') {
      if (o->scene) { fprintf(stderr, "pathtrace: more than one scene given\n"); return 2; }
      o->scene = argv[i];
      continue;
    }
    if ((rc = parse_option(o, argv[i], i + 1 < argc ? argv[i + 1] : NULL)) != 0) return rc;
    i++;
  }
  if (!o->scene) { usage(stderr); return 2; }
  if (o->stats && !arpr_stats_enabled()) {
    fprintf(stderr, "pathtrace: --stats needs the counters compiled in: run build/pathtrace_stats\n");
    return 2;
  }
  return -1;
}

/* ---- progress on stderr, for renders over a second ----------------------- */

typedef struct progress {
  pthread_mutex_t lock;
  double start;
  int shown, last; /* printed anything; last percentage printed */
  int tty;          /* stderr is a terminal: rewrite one line; else a line per 10% */
} progress;

static void on_progress(void *user, int done, int total) {
  progress *p = (progress *)user;
  int pct = total > 0 ? (int)(100.0 * done / total) : 0;
  pthread_mutex_lock(&p->lock);
  if (pct != p->last && wl_now() - p->start > 1.0 && (p->tty || pct / 10 != p->last / 10)) {
    if (p->tty) fprintf(stderr, "\rpathtrace: %3d%% (%d/%d tiles)", pct, done, total);
    else fprintf(stderr, "pathtrace: %3d%% (%d/%d tiles)\n", pct, done, total);
    fflush(stderr);
    p->shown = p->tty;
    p->last = pct;
  }
  pthread_mutex_unlock(&p->lock);
}

/* ---- output ---------------------------------------------------------------- */

static int write_png(const char *path, const float *img, int w, int h) {
  unsigned char *rgb = (unsigned char *)malloc((size_t)w * (size_t)h * 3);
  int rc;
  if (!rgb) { fprintf(stderr, "pathtrace: out of memory\n"); return 1; }
  png_from_float(img, w, h, rgb);
  rc = png_write(path, w, h, rgb);
  if (rc) fprintf(stderr, "pathtrace: cannot write %s: %s\n", path, strerror(errno));
  free(rgb);
  return rc ? 1 : 0;
}

/* a string as a JSON value (escapes quotes, backslashes, controls) */
static void json_string(const char *s) {
  putchar('"');
  for (; *s; s++) {
    unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\') printf("\\%c", ch);
    else if (ch < 0x20) printf("\\u%04x", ch);
    else putchar(ch);
  }
  putchar('"');
}

static void print_stats(const wl_result *r) {
  const arpr_stats *s = &r->stats;
  double n = s->rays ? (double)s->rays : (double)(r->rays ? r->rays : 1);
  printf(",\"box\":%.4f,\"ia\":%.4f,\"reorder\":%.4f,\"tri\":%.4f,\"trav\":%.4f,\"prim\":%.4f",
         (double)s->box_tests / n, (double)s->interval_tests / n, (double)s->reorder_moves / n,
         (double)s->triangle_tests / n, (double)s->traversal_steps / n,
         (double)s->primitive_visits / n);
  printf(",\"stats_rays\":%llu", (unsigned long long)s->rays);
}

/* mean of the linear RGB image (before tone mapping), for comparing renders */
static double image_mean(const float *img, int w, int h) {
  double sum = 0;
  size_t i, n = (size_t)w * (size_t)h * 3;
  for (i = 0; i < n; i++) sum += img[i];
  return n ? sum / (double)n : 0.0;
}

static void print_json(const options *o, const wl_scene *s, const wl_result *r, double mean) {
  const wl_config *c = &o->cfg;
  int k;
  printf("{\"scene\":");
  json_string(o->scene);
  printf(",\"triangles\":%u,\"mode\":\"%s\",\"workload\":\"%s\",\"bounces\":%d",
         s->info.triangle_count, arpr_mode_name(c->mode), wl_workload_name(c->workload), c->bounces);
  printf(",\"res\":\"%dx%d\",\"spp\":%d,\"threads\":%d,\"seed\":%u", c->width, c->height, c->spp,
         c->threads, c->seed);
  printf(",\"rays\":%llu,\"seconds\":%.4f,\"build_seconds\":%.4f,\"load_seconds\":%.4f",
         (unsigned long long)r->rays, r->seconds, s->info.build_seconds, s->load_seconds);
  printf(",\"mrays_per_second\":%.3f", r->seconds > 0 ? (double)r->rays / r->seconds * 1e-6 : 0.0);
  printf(",\"primary\":%llu,\"shadow\":%llu", (unsigned long long)r->kind_rays[WL_KIND_PRIMARY],
         (unsigned long long)r->kind_rays[WL_KIND_SHADOW]);
  for (k = 1; k <= c->bounces; k++)
    printf(",\"bounce%d\":%llu", k, (unsigned long long)r->kind_rays[WL_KIND_BOUNCE(k)]);
  if (o->stats) print_stats(r);
  printf(",\"mean\":%.6g,\"out\":", mean);
  json_string(o->out);
  printf("}\n");
}

/* ---- main -------------------------------------------------------------------- */

static int render(options *o, const wl_scene *s) {
  float *img = (float *)malloc((size_t)o->cfg.width * (size_t)o->cfg.height * 3 * sizeof(float));
  progress pr;
  wl_result res;
  double mean;
  int rc;
  memset(&res, 0, sizeof res);
  if (!img) { fprintf(stderr, "pathtrace: out of memory for the image\n"); return 1; }
  pthread_mutex_init(&pr.lock, NULL);
  pr.start = wl_now();
  pr.shown = 0;
  pr.last = -1;
  pr.tty = isatty(2);
  o->cfg.progress = on_progress;
  o->cfg.progress_user = &pr;
  rc = wl_render(s, &o->cfg, img, &res);
  if (pr.shown) fprintf(stderr, "\n");
  pthread_mutex_destroy(&pr.lock);
  if (rc != ARPR_OK) {
    fprintf(stderr, "pathtrace: render failed: %s\n", arpr_status_string((arpr_status)rc));
    free(img);
    return 1;
  }
  mean = image_mean(img, o->cfg.width, o->cfg.height);
  if (!(fabs(mean) < INFINITY)) { /* found from outside: an MTL Ke of 3e38 overflowed the image */
    fprintf(stderr, "pathtrace: the image holds values beyond float (emission too large?): not written\n");
    free(img);
    return 1;
  }
  rc = write_png(o->out, img, o->cfg.width, o->cfg.height);
  if (rc == 0) print_json(o, s, &res, mean);
  free(img);
  return rc;
}

int main(int argc, char **argv) {
  options o;
  wl_scene scene;
  char err[1024];
  int rc = parse_args(&o, argc, argv);
  if (rc >= 0) return rc;
  if (wl_scene_load(&scene, o.scene, NULL, err, sizeof err)) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  rc = render(&o, &scene);
  wl_scene_free(&scene);
  return rc;
}
