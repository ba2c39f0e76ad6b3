/* bench/tbound.c - the price of the watertight test's |t| > dt rule (issue 8):
   the same captured rays traced by this arpr.h and by the previous release
   (bench/tbound_prev.c), interleaved, one thread; and the real hits the rule
   loses, on rays that start a distance h in front of a big triangle.
     build/bench_tbound [SCENE.obj ...] [--reps N] [--res N]
   Rays: a 2-bounce diffuse render of each scene (examples/workloads.h),
   every packet captured; replayed with ADAPTIVE and SINGLE, shadow packets
   with arpr_occluded. Prints markdown. */
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "obj.h"
#include "workloads.h"
#include <stdio.h>

void *prev_scene(const float *pos, uint32_t nv, const uint32_t *ix, uint32_t nt);
void prev_destroy(void *s);
int prev_trace(const void *s, void *p, int mode, int occlusion);

typedef struct cap { arpr_packet *p; int *occ; int n, cap; long rays; } cap;
static void hook(void *user, int kind, const arpr_packet *p, int occlusion) {
  cap *c = (cap *)user;
  (void)kind;
  if (c->n == c->cap) {
    c->cap = c->cap ? 2 * c->cap : 256;
    c->p = (arpr_packet *)realloc(c->p, sizeof(arpr_packet) * (size_t)c->cap);
    c->occ = (int *)realloc(c->occ, sizeof(int) * (size_t)c->cap);
    if (!c->p || !c->occ) { fprintf(stderr, "out of memory\n"); exit(1); }
  }
  c->p[c->n] = *p;
  c->occ[c->n++] = occlusion;
  c->rays += p->count;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* Double-precision distance of the ray to triangle t's plane crossing, and
   whether the crossing is inside it (Moller-Trumbore in double). */
static double dbl_t(const obj_mesh *m, uint32_t t, const arpr_packet *p, int i, int *inside) {
  const float *a = m->positions + 3 * m->indices[3 * t], *b = m->positions + 3 * m->indices[3 * t + 1];
  const float *c = m->positions + 3 * m->indices[3 * t + 2];
  double e1[3], e2[3], o[3], d[3], pv[3], tv[3], qv[3], det, u, v;
  int k;
  o[0] = p->ox[i]; o[1] = p->oy[i]; o[2] = p->oz[i];
  d[0] = p->dx[i]; d[1] = p->dy[i]; d[2] = p->dz[i];
  for (k = 0; k < 3; k++) { e1[k] = (double)b[k] - a[k]; e2[k] = (double)c[k] - a[k]; tv[k] = o[k] - a[k]; }
  pv[0] = d[1] * e2[2] - d[2] * e2[1]; pv[1] = d[2] * e2[0] - d[0] * e2[2]; pv[2] = d[0] * e2[1] - d[1] * e2[0];
  qv[0] = tv[1] * e1[2] - tv[2] * e1[1]; qv[1] = tv[2] * e1[0] - tv[0] * e1[2]; qv[2] = tv[0] * e1[1] - tv[1] * e1[0];
  det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
  u = (tv[0] * pv[0] + tv[1] * pv[1] + tv[2] * pv[2]) / det;
  v = (d[0] * qv[0] + d[1] * qv[1] + d[2] * qv[2]) / det;
  *inside = u >= -1e-6 && v >= -1e-6 && u + v <= 1 + 1e-6;
  return (e2[0] * qv[0] + e2[1] * qv[1] + e2[2] * qv[2]) / det;
}

/* The closest-hit rays where the previous release found a hit and this one
   does not (or a farther one): self-hits (the previous hit is at a double
   distance <= 1e-4 of the scene's size, or behind the origin) or real
   hits lost (farther than that, inside the triangle). */
static void classify(const cap *c, const arpr_scene *s, const void *ps, const obj_mesh *m, double size) {
  static arpr_packet a, b;
  long self = 0, lost = 0, other = 0, differ = 0, rounding = 0;
  int i, j;
  for (i = 0; i < c->n; i++) {
    if (c->occ[i]) continue;
    a = c->p[i]; b = c->p[i];
    arpr_intersect(s, &a, ARPR_MODE_SINGLE, NULL);
    prev_trace(ps, &b, ARPR_MODE_SINGLE, 0);
    for (j = 0; j < a.count; j++) {
      int in;
      double td;
      if (b.tri[j] == ARPR_NO_HIT || (a.tri[j] == b.tri[j] && a.tmax[j] == b.tmax[j])) continue;
      if (a.tri[j] == b.tri[j]) { rounding++; continue; } /* t computed in another order */
      differ++;
      td = dbl_t(m, b.tri[j], &c->p[i], j, &in);
      if (td * sqrt((double)b.dx[j] * b.dx[j] + (double)b.dy[j] * b.dy[j] + (double)b.dz[j] * b.dz[j]) <= 1e-4 * size) self++;
      else if (in) lost++;
      else other++;
    }
  }
  printf("\nclosest-hit rays: same triangle, t rounded differently: %ld; another triangle or none: %ld, of which "
         "the previous hit was within 1e-4 scene sizes of the origin or behind it (a self-hit): %ld, "
         "a real hit lost: %ld, outside its triangle in double: %ld\n\n", rounding, differ, self, lost, other);
}

/* seconds to trace every captured packet; which = 0 this header, 1 previous */
static double pass(const cap *c, const arpr_scene *s, const void *ps, int which, int mode, long *hits) {
  static arpr_packet q;
  double t0 = wl_now();
  int i, j;
  *hits = 0;
  for (i = 0; i < c->n; i++) {
    q = c->p[i];
    if (which) prev_trace(ps, &q, mode, c->occ[i]);
    else if (c->occ[i]) arpr_occluded(s, &q, (arpr_mode)mode, NULL);
    else arpr_intersect(s, &q, (arpr_mode)mode, NULL);
    for (j = 0; j < q.count; j++) *hits += c->occ[i] ? q.occluded[j] : q.tri[j] != ARPR_NO_HIT;
  }
  return wl_now() - t0;
}

static void scene_price(const char *path, int reps, int res) {
  wl_scene ws;
  char err[512];
  cap c;
  void *ps;
  wl_config cfg;
  float *img;
  int m, r, w;
  if (wl_scene_load(&ws, path, NULL, err, sizeof err)) { fprintf(stderr, "%s\n", err); return; }
  ps = prev_scene(ws.mesh.positions, ws.mesh.vertex_count, ws.mesh.indices, ws.mesh.triangle_count);
  memset(&c, 0, sizeof c);
  wl_config_default(&cfg);
  cfg.width = cfg.height = res; cfg.spp = 1; cfg.workload = WL_DIFFUSE; cfg.bounces = 2; cfg.threads = 1;
  cfg.hook = hook; cfg.hook_user = &c;
  img = (float *)malloc(sizeof(float) * 3 * (size_t)res * (size_t)res);
  wl_render(&ws, &cfg, img, NULL);
  free(img);
  for (m = 0; m < 2; m++) {
    int mode = m ? ARPR_MODE_SINGLE : ARPR_MODE_ADAPTIVE;
    double t[2][16];
    long hits[2] = { 0, 0 };
    int n = reps > 16 ? 16 : reps;
    for (r = 0; r < n; r++)
      for (w = 0; w < 2; w++) {
        int which = (r + w) % 2;
        t[which][r] = pass(&c, ws.scene, ps, which, mode, &hits[which]);
      }
    qsort(t[0], (size_t)n, sizeof(double), cmp_d);
    qsort(t[1], (size_t)n, sizeof(double), cmp_d);
    printf("| %s | %s | %ld | %.3f | %.3f | %.3f | %ld | %ld |\n", path, arpr_mode_name((arpr_mode)mode), c.rays,
           t[1][n / 2], t[0][n / 2], t[0][n / 2] / t[1][n / 2], hits[1], hits[0]);
  }
  {
    double size = 0;
    int k;
    for (k = 0; k < 3; k++)
      if (ws.bmax[k] - ws.bmin[k] > size) size = ws.bmax[k] - ws.bmin[k];
    classify(&c, ws.scene, ps, &ws.mesh, size);
  }
  prev_destroy(ps);
  free(c.p); free(c.occ);
  wl_scene_free(&ws);
}

/* Rays that start h in front of a big tilted triangle (3300 across, plane
   y = 0.3x + 0.5z through the origin), at points within 500 of the origin,
   aimed at it obliquely: the fraction that hits, with this header and the
   previous one (the |t| > dt rule's smallest distance). */
static void lost_hits(void) {
  static const float pos[9] = { -1650, -1320, -1650, 1650, -330, -1650, 0, 825, 1650 };
  static const uint32_t ix[3] = { 0, 1, 2 };
  static arpr_packet p, q;
  arpr_scene *s;
  void *ps = prev_scene(pos, 3, ix, 1);
  double h;
  uint64_t seed = 7;
  int i;
  if (arpr_scene_create(&s, pos, 3, ix, 1, NULL) != ARPR_OK || !ps) return;
  printf("\n| h (distance to a tilted triangle 3300 across) | hits, previous | hits, |t| > dt |\n|--:|--:|--:|\n");
  for (h = 1e-1; h > 1e-9; h /= 10) {
    int a = 0, b = 0;
    p.count = ARPR_PACKET_MAX;
    for (i = 0; i < p.count; i++) {
      float o[3], d[3];
      seed = seed * 6364136223846793005ull + 1442695040888963407ull;
      {
        double x = (double)(seed >> 40) / 16777216.0 * 1000 - 500, z, n[3] = { -0.3, 1, -0.5 }, l;
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        z = (double)(seed >> 40) / 16777216.0 * 1000 - 500;
        l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        o[0] = (float)(x + h * n[0] / l); o[1] = (float)(0.3 * x + 0.5 * z + h * n[1] / l); o[2] = (float)(z + h * n[2] / l);
        d[0] = (float)(-n[0] / l + 0.2); d[1] = (float)(-n[1] / l); d[2] = (float)(-n[2] / l + 0.1);
      }
      arpr_packet_set_ray(&p, i, o, d, 0, INFINITY);
    }
    q = p;
    arpr_intersect(s, &p, ARPR_MODE_SINGLE, NULL);
    prev_trace(ps, &q, ARPR_MODE_SINGLE, 0);
    for (i = 0; i < p.count; i++) { a += p.tri[i] == 0; b += q.tri[i] == 0; }
    printf("| %g | %d / %d | %d / %d |\n", h, b, p.count, a, p.count);
  }
  arpr_scene_destroy(s);
  prev_destroy(ps);
}

int main(int argc, char **argv) {
  int i, reps = 5, res = 256, any = 0;
  for (i = 1; i < argc; i++)
    if (!strcmp(argv[i], "--reps") && i + 1 < argc) reps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--res") && i + 1 < argc) res = atoi(argv[++i]);
  printf("| scene | mode | rays | previous s | |t| > dt s | ratio | hits, previous | hits, |t| > dt |\n");
  printf("|---|---|--:|--:|--:|--:|--:|--:|\n");
  for (i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--reps") || !strcmp(argv[i], "--res")) { i++; continue; }
    scene_price(argv[i], reps, res);
    any = 1;
  }
  if (!any) scene_price("scenes/atrium.obj", reps, res);
  lost_hits();
  return 0;
}
