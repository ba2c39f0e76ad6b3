/* tests/test_accuracy.c - watertightness and self-intersection (issue 5),
   every case under every traversal mode against the reference.
     - leaks: rays from inside closed meshes (a finely tessellated sphere, a
       12-triangle box, a grid-tessellated closed cube) aimed exactly at
       vertices, at edge midpoints and at points along shared edges: the
       watertight test (default) leaks none; the Moller-Trumbore count is
       printed, not asserted
     - self-intersection of secondary rays leaving surfaces, with and
       without arpr_offset_origin, at scales 1e-4..1e5 (also far from the
       origin): with the offset none re-hits its own triangle
     - the fuzz regressions (tests/fuzz/regressions/) replayed */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>
#include "util.h"
#include "fuzz/fuzz_targets.h"

/* ---- leaks ---- */

typedef struct leak_count { long rays, leaks[6]; } leak_count;

/* a packet of rays from points inside (centre c, spread) to exact vertices,
   edge midpoints and points along edges of the mesh */
static void aim_inside(arpr_packet *p, rng *r, const tmesh *m, const float c[3], float spread) {
  int i, k;
  p->count = ARPR_PACKET_MAX;
  for (i = 0; i < p->count; i++) {
    float o[3], d[3], q[3], s = rng_f01(r);
    uint32_t t = (uint32_t)rng_int(r, (int)m->nt), e = (uint32_t)rng_int(r, 3);
    const float *a = m->p + 3 * m->ix[3 * t + e], *b = m->p + 3 * m->ix[3 * t + (e + 1) % 3];
    for (k = 0; k < 3; k++) o[k] = i % 8 == 0 ? c[k] : c[k] + rng_range(r, -spread, spread);
    for (k = 0; k < 3; k++) {
      switch (i % 3) {
      case 0: q[k] = a[k]; break;                         /* a vertex */
      case 1: q[k] = (a[k] + b[k]) * 0.5f; break;         /* an edge midpoint */
      default: q[k] = a[k] + s * (b[k] - a[k]); break;    /* along an edge */
      }
      d[k] = q[k] - o[k];
    }
    pk_ray(p, i, o, d, 0, INFINITY);
  }
}

static void count_leaks(const tmesh *m, const arpr_scene_options *opt, const float c[3], float spread, int packets,
                        rng *r, leak_count *lc, int check_identity, const char *what) {
  arpr_scene *s = tm_scene(m, opt);
  arpr_packet *p = pk_new(), *g = pk_new();
  int it, i, mi;
  if (!s) { free(p); free(g); return; }
  for (it = 0; it < packets; it++) {
    aim_inside(p, r, m, c, spread);
    if (check_identity) check_modes(s, p, what, NULL);
    for (mi = 0; mi < 6; mi++) {
      *g = *p;
      if (mi == 5) arpr_occluded_reference(s, g); else arpr_occluded(s, g, all_modes[mi], NULL);
      for (i = 0; i < p->count; i++) lc->leaks[mi] += !g->occluded[i];
    }
    lc->rays += p->count;
  }
  arpr_scene_destroy(s);
  free(p); free(g);
}

void test_accuracy_leaks(void) {
  rng r = { 6001 };
  int mesh, v, mi;
  for (mesh = 0; mesh < 3; mesh++) {
    tmesh m = { 0 };
    float c[3] = { 0.1f, -0.2f, 0.3f }, lo[3] = { -1.5f, -1, -0.75f }, hi[3] = { 1.25f, 1.5f, 1 }, spread;
    const char *name = mesh == 0 ? "sphere 64x32" : mesh == 1 ? "box 12 triangles" : "cube 6x16x16x2";
    if (mesh == 0) { gen_sphere(&m, 0.1f, -0.2f, 0.3f, 1.0f, 64, 32); spread = 0.4f; }
    else { gen_box(&m, lo, hi, mesh == 1 ? 1 : 16); spread = 0.6f; }
    for (v = 0; v < 2; v++) {
      arpr_scene_options o;
      leak_count lc;
      memset(&o, 0, sizeof o);
      memset(&lc, 0, sizeof lc);
      o.triangle_test = v ? ARPR_TRIANGLE_MOLLER : ARPR_TRIANGLE_WATERTIGHT;
      count_leaks(&m, &o, c, spread, scaled(mesh == 0 ? 6 : 12, 3), &r, &lc, 1, name);
      printf("  %-18s %-10s %ld rays at vertices/edges: leaks reference %ld", name, v ? "moller" : "watertight",
             lc.rays, lc.leaks[5]);
      for (mi = 0; mi < 5; mi++) printf(" %s %ld", arpr_mode_name(all_modes[mi]), lc.leaks[mi]);
      printf(" (%.0f per million)\n", 1e6 * (double)lc.leaks[5] / (double)(lc.rays ? lc.rays : 1));
      CHECK(lc.rays > 0);
      if (v == 0)
        for (mi = 0; mi < 6; mi++)
          CHECKF(lc.leaks[mi] == 0, "%s: watertight %s leaked %ld of %ld rays", name,
                 mi == 5 ? "reference" : arpr_mode_name(all_modes[mi]), lc.leaks[mi], lc.rays);
      /* Moller-Trumbore: modes still agree with the reference, leaks allowed */
      for (mi = 0; mi < 5; mi++)
        CHECKF(lc.leaks[mi] == lc.leaks[5], "%s: %s: %s leaks %ld, reference %ld", name, v ? "moller" : "watertight",
               arpr_mode_name(all_modes[mi]), lc.leaks[mi], lc.leaks[5]);
    }
    tm_free(&m);
  }
}

/* ---- self-intersection ---- */

typedef struct self_count { long rays, own_raw, own_off, near_raw, near_off; } self_count;

/* hits of primary rays on mesh m, then secondary rays leaving each hit
   point into the hemisphere of its (oriented) normal: from the hit point
   itself and from arpr_offset_origin of it; counts re-hits of the own
   triangle and hits closer than 1e-4 of the scale */
static void self_hits(const tmesh *m, rng *r, float scale, int packets, int inward, self_count *sc, const char *what) {
  arpr_scene *s = tm_scene(m, NULL);
  arpr_packet *p = pk_new(), *q[2], *g = pk_new();
  uint32_t src[ARPR_PACKET_MAX];
  int it, i, k, v, mi;
  q[0] = pk_new(); q[1] = pk_new();
  if (!s) goto done;
  for (it = 0; it < packets; it++) {
    pk_fill(p, r, ARPR_PACKET_MAX, RK_TOWARD, m, 0);
    CHECK(arpr_intersect(s, p, ARPR_MODE_ADAPTIVE, NULL) == ARPR_OK);
    q[0]->count = q[1]->count = 0;
    for (i = 0; i < p->count; i++) {
      float v0[3], v1[3], v2[3], n[3], hp[3], off[3], d[3], dl, nd;
      uint32_t t = p->tri[i];
      if (t == ARPR_NO_HIT) continue;
      arpr_scene_get_triangle(s, t, v0, v1, v2);
      arpr_scene_get_normal(s, t, n);
      for (k = 0; k < 3; k++) hp[k] = (1 - p->u[i] - p->v[i]) * v0[k] + p->u[i] * v1[k] + p->v[i] * v2[k];
      /* the side the primary ray came from (reflection), or the other (refraction) */
      nd = n[0] * p->dx[i] + n[1] * p->dy[i] + n[2] * p->dz[i];
      if ((nd > 0) != (inward != 0)) for (k = 0; k < 3; k++) n[k] = -n[k];
      arpr_offset_origin(hp, n, off);
      do {
        rng_dir(r, d);
        dl = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      } while ((d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / dl < 0.05f);
      src[q[0]->count] = t;
      pk_ray(q[0], q[0]->count++, hp, d, 0, INFINITY);
      pk_ray(q[1], q[1]->count++, off, d, 0, INFINITY);
    }
    if (!q[0]->count) continue;
    for (v = 0; v < 2; v++) {
      check_modes(s, q[v], what, NULL);
      for (mi = 0; mi < 6; mi++) {
        *g = *q[v];
        if (mi == 5) arpr_intersect_reference(s, g); else arpr_intersect(s, g, all_modes[mi], NULL);
        for (i = 0; i < g->count; i++) {
          double dl = sqrt((double)g->dx[i] * g->dx[i] + (double)g->dy[i] * g->dy[i] + (double)g->dz[i] * g->dz[i]);
          int own = g->tri[i] == src[i], near = g->tri[i] != ARPR_NO_HIT && g->tmax[i] * dl < 1e-4 * scale;
          if (v) { sc->own_off += own; sc->near_off += near; }
          else { sc->own_raw += own; sc->near_raw += near; }
          if (v && own && sc->own_off <= 3) { printf("  %s: offset ray re-hit its triangle %u:\n", what, src[i]); print_ray(g, i); }
        }
      }
    }
    sc->rays += 6L * q[0]->count;
  }
  arpr_scene_destroy(s);
done:
  free(p); free(q[0]); free(q[1]); free(g);
}

void test_accuracy_self_intersection(void) {
  rng r = { 6002 };
  int e, tr, inward;
  self_count tot[2];
  memset(tot, 0, sizeof tot);
  for (e = -4; e <= 5; e++)
    for (tr = 0; tr < 2; tr++) {
      float scale = powf(10.0f, (float)e), shift = tr ? 100 * scale : 0;
      tmesh base = { 0 }, m = { 0 };
      uint32_t i;
      char what[64];
      gen_sphere(&base, 0, 0, 0, 1, 24, 12);
      gen_soup(&base, &r, 120, -3, 3, 0.5f);
      for (i = 0; i < base.nv; i++)
        tm_vert(&m, base.p[3 * i] * scale + shift, base.p[3 * i + 1] * scale - shift, base.p[3 * i + 2] * scale + shift);
      for (i = 0; i < base.nt; i++) tm_tri(&m, base.ix[3 * i], base.ix[3 * i + 1], base.ix[3 * i + 2]);
      for (inward = 0; inward < 2; inward++) {
        self_count sc;
        memset(&sc, 0, sizeof sc);
        snprintf(what, sizeof what, "scale 1e%d shift %g %s", e, shift, inward ? "inward" : "outward");
        self_hits(&m, &r, scale, scaled(2, 1), inward, &sc, what);
        printf("  %-34s %5ld rays: own-triangle re-hits %4ld raw, %ld offset; hits within 1e-4: %4ld raw, %ld offset\n",
               what, sc.rays, sc.own_raw, sc.own_off, sc.near_raw, sc.near_off);
        CHECKF(sc.own_off == 0, "%s: %ld of %ld offset rays re-hit their own triangle", what, sc.own_off, sc.rays);
        tot[inward].rays += sc.rays; tot[inward].own_raw += sc.own_raw; tot[inward].own_off += sc.own_off;
        tot[inward].near_raw += sc.near_raw; tot[inward].near_off += sc.near_off;
      }
      tm_free(&base); tm_free(&m);
    }
  for (inward = 0; inward < 2; inward++) {
    printf("  total %s: %ld rays, self-intersection without offset %.3f%%, with offset %.3f%%\n",
           inward ? "inward" : "outward", tot[inward].rays, 100.0 * tot[inward].own_raw / (double)tot[inward].rays,
           100.0 * tot[inward].own_off / (double)tot[inward].rays);
    /* the offset must be what removes them: without it some rays re-hit */
    CHECKF(tot[inward].own_raw > 0, "no self-intersection without the offset: the test does not test");
    CHECK(tot[inward].rays > 0);
  }
}

/* ---- fuzz regressions ---- */

void test_accuracy_fuzz_regressions(void) {
  const char *dir = "tests/fuzz/regressions";
  DIR *d = opendir(dir);
  struct dirent *de;
  int files = 0;
  CHECKF(d != NULL, "cannot open %s (run from the repository root)", dir);
  if (!d) return;
  while ((de = readdir(d)) != NULL) {
    char path[512], msg[768];
    FILE *f;
    uint8_t *buf;
    long len;
    int obj = !strncmp(de->d_name, "obj-", 4), scene = !strncmp(de->d_name, "scene-", 6), rc;
    if (!obj && !scene) continue;
    snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
    f = fopen(path, "rb");
    CHECKF(f != NULL, "cannot open %s", path);
    if (!f) continue;
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (uint8_t *)malloc((size_t)len + 1);
    if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len) { CHECKF(0, "cannot read %s", path); fclose(f); free(buf); continue; }
    fclose(f);
    msg[0] = 0;
    rc = obj ? fz_obj_bytes(buf, (size_t)len, msg, sizeof msg) : fz_scene_bytes(buf, (size_t)len, msg, sizeof msg);
    CHECKF(rc == 0, "%s: %s", de->d_name, msg);
    files++;
    free(buf);
  }
  closedir(d);
  CHECKF(files > 0, "no regression inputs in %s", dir);
}
