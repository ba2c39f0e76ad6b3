/* tests/test_obj.c - the examples' OBJ loader (obj_parse from memory) and
   the shipped scenes loaded with it. */
#define _POSIX_C_SOURCE 200809L /* mkdir, rmdir, getpid */
#include "util.h"
#include "obj.h"
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

static int parse(const char *text, size_t len, obj_mesh *m, char *err) {
  memset(m, 0x5A, sizeof *m);
  err[0] = 0;
  return obj_parse("mem.obj", text, len, m, err, 256);
}
#define PARSE_OK(text, m)                                                                  \
  do { char err_[256]; int rc_ = parse(text, strlen(text), m, err_);                     \
       CHECKF(rc_ == 0, "valid OBJ rejected: %s", err_); if (rc_) memset(m, 0, sizeof *m); } while (0)

static void expect_tris(const obj_mesh *m, const uint32_t *want, uint32_t n, const char *what) {
  uint32_t i;
  CHECKF(m->triangle_count == n, "%s: %u triangles, want %u", what, m->triangle_count, n);
  if (m->triangle_count != n || !m->indices) return;
  for (i = 0; i < 3 * n; i++)
    CHECKF(m->indices[i] == want[i], "%s: index %u is %u, want %u", what, i, m->indices[i], want[i]);
}

void test_obj_valid(void) {
  obj_mesh m;
  uint32_t i;
  { /* a UTF-8 byte order mark before the first statement (editors on Windows write one) */
    static const uint32_t w[] = { 0, 1, 2 };
    PARSE_OK("\xEF\xBB\xBFv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &m);
    expect_tris(&m, w, 1, "byte order mark");
    obj_free(&m);
  }
  { static const uint32_t w[] = { 0, 1, 2 };
    PARSE_OK("v 0 0 0\nv 1 0 0\nv 0 1.5 -2\nf 1 2 3\n", &m);
    expect_tris(&m, w, 1, "plain");
    CHECK(m.vertex_count == 3 && m.positions && m.positions[7] == 1.5f && m.positions[8] == -2);
    CHECK(m.normal_count == 0 && !m.has_camera);
    if (m.tri_material) CHECK(m.tri_material[0] == -1);
    if (m.tri_normals) CHECK(m.tri_normals[0] == UINT32_MAX && m.tri_normals[2] == UINT32_MAX);
    obj_free(&m);
    CHECK(m.positions == NULL && m.indices == NULL && m.triangle_count == 0); }
  { static const uint32_t w[] = { 0, 1, 2 };
    PARSE_OK("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1 0\nf 1/1 2/2 3/3\n", &m);
    expect_tris(&m, w, 1, "v/vt");
    obj_free(&m); }
  { static const uint32_t w[] = { 0, 1, 2 };
    PARSE_OK("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 1 0 0\nf 1//2 2//1 3//2\n", &m);
    expect_tris(&m, w, 1, "v//vn");
    CHECK(m.normal_count == 2 && m.normals && m.normals[2] == 1 && m.normals[3] == 1);
    CHECK(m.tri_normals && m.tri_normals[0] == 1 && m.tri_normals[1] == 0 && m.tri_normals[2] == 1);
    obj_free(&m); }
  { static const uint32_t w[] = { 1, 2, 3 };
    PARSE_OK("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\nf 2/1/1 3/1/1 4/1/1\n", &m);
    expect_tris(&m, w, 1, "v/vt/vn");
    CHECK(m.tri_normals && m.tri_normals[0] == 0 && m.tri_normals[2] == 0);
    obj_free(&m); }
  { static const uint32_t w[] = { 0, 1, 2, 3, 4, 5, 1, 4, 5 };
    PARSE_OK("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf -3//-1 -2//-1 -1//-1\n"
             "v 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\nf 2 -2 -1\n", &m);
    expect_tris(&m, w, 3, "negative indices");
    CHECK(m.tri_normals && m.tri_normals[0] == 0);
    obj_free(&m); }
  { static const uint32_t w[] = { 0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 4, 7, 8, 2, 4, 6, 2, 6, 8, 2, 8, 0, 2, 0, 1 };
    PARSE_OK("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"
             "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nv -1 0 1\nf 5 6 7 8 9\nvt 0 0\nvt 1 1\nf 3/1 5/2 7/1 9/2 1/1 2/2\n", &m);
    expect_tris(&m, w, 9, "quad, pentagon and hexagon fans");
    obj_free(&m); }
  { static const uint32_t w[] = { 0, 1, 2, 0, 2, 3 };
    const char *t = "# a comment\r\n\r\no thing\r\ng group\r\ns off\r\nmtllib none.mtl\r\nusemtl missing\r\n"
                    "  v\t0 0 0\r\nv 1e0 0 0 1\r\nv 1. +1 0 0.5 0.5 0.5\r\nv -.5 .5 -0 \r\n\r\nf 1 2 3 4";
    PARSE_OK(t, &m);
    expect_tris(&m, w, 2, "comments, CRLF, statements ignored, no final newline");
    CHECK(m.vertex_count == 4 && m.positions && m.positions[9] == -0.5f && m.positions[10] == 0.5f);
    if (m.tri_material) CHECK(m.tri_material[0] == -1 && m.tri_material[1] == -1);
    obj_free(&m); }
  { PARSE_OK("# arpr-camera 1 2 3 4 5 6 45\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &m);
    CHECK(m.has_camera == 1);
    for (i = 0; i < 7; i++) CHECKF(m.camera[i] == (i < 6 ? (float)(i + 1) : 45.0f), "camera[%u] = %g", i, m.camera[i]);
    obj_free(&m); }
  { /* only len bytes are read: the text need not be NUL terminated */
    char err[256];
    const char *t = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9 garbage";
    CHECK(parse(t, strlen("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), &m, err) == 0 && m.triangle_count == 1);
    obj_free(&m); }
  { /* many vertices and faces, growth of every array */
    size_t cap = 1 << 20, n = 0;
    char *t = (char *)malloc(cap);
    int k;
    for (k = 0; k < 3000; k++) n += (size_t)snprintf(t + n, cap - n, "v %d 0 %d\nvn 0 1 0\n", k, k % 7);
    for (k = 0; k + 2 < 3000; k += 3) n += (size_t)snprintf(t + n, cap - n, "f %d//%d %d//%d %d//%d\n", k + 1, k + 1, k + 2, k + 2, k + 3, k + 3);
    { char err[256];
      CHECKF(parse(t, n, &m, err) == 0, "%s", err); }
    CHECK(m.vertex_count == 3000 && m.triangle_count == 1000 && m.normal_count == 3000);
    if (m.indices) CHECK(m.indices[2997] == 2997 && m.indices[2999] == 2999);
    if (m.positions) CHECK(m.positions[3 * 2999] == 2999 && m.positions[3 * 2999 + 2] == 2999 % 7);
    obj_free(&m);
    free(t); }
}

/* each bad input must fail with "mem.obj:LINE:" (line -1: 0 or 1) */
typedef struct bad_obj { const char *text; size_t len; int line; } bad_obj;

void test_obj_errors(void) {
#define T3 "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
  static const char nul[] = T3 "\x01\x00\xff\xfe garbage\nf 1 2 3\n";
  static const char nul2[] = T3 "f 1 2 3\0\n";
  static const bad_obj cases[] = {
    { "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", 0, 2 },         /* truncated vertex */
    { T3 "f 1 2 3\nv 0 0", 0, 5 },                           /* truncated last line */
    { T3 "f 1 2\n", 0, 4 },                                  /* face with 2 vertices */
    { T3 "f 1\n", 0, 4 },
    { T3 "f\n", 0, 4 },
    { T3 "f 0 1 2\n", 0, 4 },                                /* index 0 */
    { T3 "f 1 2 4\n", 0, 4 },                                /* too large */
    { T3 "f -4 -2 -1\n", 0, 4 },                             /* too negative */
    { T3 "f 1 2 99999999999999999999999\n", 0, 4 },          /* overflowing index */
    { T3 "f 1 2 3\nf 1 2 -2147483649\n", 0, 5 },
    { "# c\n\nv 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 0, 3 }, /* huge number */
    { "v 0 -1e39 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 0, 1 },   /* out of float range */
    { "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 0, 2 },     /* NaN */
    { "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", 0, 3 },     /* Inf */
    { "v 0 0 0\nv 1 0 0\nv 0 1 0 junk\nf 1 2 3\n", 0, 3 },
    { "v 0 0 0\nv 1 0 0\nv 0 1x 0\nf 1 2 3\n", 0, 3 },
    { T3 "vn 0 0 1\nf 1//1 2//1 3//2\n", 0, 5 },              /* normal out of range */
    { T3 "vt 0 0\nf 1/1 2/1 3/2\n", 0, 5 },                   /* texcoord out of range */
    { T3 "f 1/1/1/1 2 3\n", 0, 4 },
    { T3 "f 1//x 2 3\n", 0, 4 },
    { T3 "f 1 2 3x\n", 0, 4 },
    { "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 5\r\n", 0, 4 }, /* CRLF line count */
    { T3 "hello world\nf 1 2 3\n", 0, 4 },                    /* unknown statement */
    { nul, sizeof nul - 1, 4 },                               /* binary with NUL */
    { nul2, sizeof nul2 - 1, 4 },
    { "", 0, -1 },                                            /* empty */
    { "\n\n# only comments\n", 0, -1 },
    { T3, 0, -1 },                                            /* no faces */
  };
  unsigned k;
  for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    obj_mesh m;
    char err[256], want[64];
    size_t len = cases[k].len ? cases[k].len : strlen(cases[k].text);
    int rc = parse(cases[k].text, len, &m, err), ok;
    if (cases[k].line >= 0) {
      snprintf(want, sizeof want, "mem.obj:%d:", cases[k].line);
      ok = strncmp(err, want, strlen(want)) == 0;
    } else { /* a file without triangles: line 0, 1 or its last line */
      int lines = 0;
      size_t j;
      for (j = 0; j < len; j++) lines += cases[k].text[j] == '\n';
      snprintf(want, sizeof want, "mem.obj:%d:", lines);
      ok = !strncmp(err, "mem.obj:0:", 10) || !strncmp(err, "mem.obj:1:", 10) || !strncmp(err, want, strlen(want));
    }
    CHECKF(rc != 0, "case %u accepted (%u triangles)", k, m.triangle_count);
    CHECKF(ok, "case %u: error \"%s\", want line %d", k, err, cases[k].line);
    CHECKF(strchr(err, '\n') == NULL && strlen(err) > 10 + (cases[k].line > 9), "case %u: error \"%s\" not one line with a message", k, err);
    CHECKF(rc == 0 || (m.positions == NULL && m.indices == NULL && m.triangle_count == 0 && m.vertex_count == 0),
           "case %u: *out not zeroed on error", k);
    if (rc == 0) obj_free(&m);
    { /* without room for the message (NULL, or 1 byte) the failure is still one (found from outside:
         such calls took a malformed file for a good one) */
      obj_mesh m2;
      char one[1];
      int rc2 = obj_parse("mem.obj", cases[k].text, len, &m2, NULL, 0);
      if (rc2 == 0) obj_free(&m2);
      CHECKF(rc2 != 0, "case %u accepted without an error buffer", k);
      rc2 = obj_parse("mem.obj", cases[k].text, len, &m2, one, 1);
      if (rc2 == 0) obj_free(&m2);
      CHECKF(rc2 != 0 && one[0] == 0, "case %u accepted with a 1-byte error buffer", k);
    }
  }
  { /* every prefix of a valid file either parses or names a line */
    const char *t = "v 0 0 0\nv 1 0 0\nvn 0 0 1\nvt 0.5 0.5\nv 0 1 0\nf 1/1/1 2/1/1 3/1/1\nf -1 -2 -3\n";
    size_t n, L = strlen(t);
    for (n = 0; n <= L; n++) {
      obj_mesh m;
      char err[256];
      int rc = parse(t, n, &m, err);
      if (rc == 0) obj_free(&m);
      else CHECKF(!strncmp(err, "mem.obj:", 8) && err[8] >= '0' && err[8] <= '9', "prefix %u: \"%s\"", (unsigned)n, err);
    }
  }
  { /* random bytes: never crash, always a located message */
    rng r = { 5001 };
    int it;
    for (it = 0; it < 300; it++) {
      char buf[200];
      obj_mesh m;
      char err[256];
      int n = rng_int(&r, 200), i, rc;
      static const char alpha[] = "vf 0123456789.-+/e#\n\r\tnai\0\x01\xff";
      for (i = 0; i < n; i++) buf[i] = alpha[rng_int(&r, (int)sizeof alpha)];
      rc = parse(buf, (size_t)n, &m, err);
      if (rc == 0) obj_free(&m);
      else CHECKF(!strncmp(err, "mem.obj:", 8), "random input %d: \"%s\"", it, err);
    }
  }
}

/* ---- shipped scenes ---- */
static int modes_agree(const arpr_scene *s, const arpr_packet *in, int occ, const char *what) {
  arpr_packet *a = pk_new(), *b = pk_new();
  int mi, i, bad = 0;
  *a = *in;
  if (occ) arpr_occluded(s, a, ARPR_MODE_SINGLE, NULL); else arpr_intersect(s, a, ARPR_MODE_SINGLE, NULL);
  for (mi = 1; mi < 5; mi++) {
    *b = *in;
    CHECK((occ ? arpr_occluded(s, b, all_modes[mi], NULL) : arpr_intersect(s, b, all_modes[mi], NULL)) == ARPR_OK);
    for (i = 0; i < in->count; i++) {
      int ok = occ ? a->occluded[i] == b->occluded[i]
                   : a->tri[i] == b->tri[i] && same_f(a->tmax[i], b->tmax[i]) &&
                         (a->tri[i] == ARPR_NO_HIT || (same_f(a->u[i], b->u[i]) && same_f(a->v[i], b->v[i])));
      CHECKF(ok, "%s: %s %s ray %d: single %u %a, got %u %a", what, arpr_mode_name(all_modes[mi]),
             occ ? "occluded" : "intersect", i, a->tri[i], a->tmax[i], b->tri[i], b->tmax[i]);
      if (!ok && bad++ < 2) print_ray(in, i);
    }
  }
  free(a); free(b);
  return bad;
}

static void shipped(const char *path) {
  obj_mesh om;
  char err[256];
  arpr_scene *s = NULL;
  arpr_packet *p, *h, *sh;
  tmesh m = { 0 };
  float eye[3], look[3], fwd[3], right[3], up[3], lo[3], hi[3], fov = 50;
  int tile, i, k, hits = 0, total = 0;
  rng r = { 6001 };
  if (obj_load(path, &om, err, sizeof err)) { CHECKF(0, "%s: %s", path, err); return; }
  CHECKF(om.triangle_count > 10, "%s: %u triangles", path, om.triangle_count);
  m.p = om.positions; m.nv = om.vertex_count; m.ix = om.indices; m.nt = om.triangle_count;
  s = tm_scene(&m, NULL);
  if (!s) { obj_free(&om); return; }
  CHECK(arpr_scene_validate(s) == ARPR_OK);
  tm_bounds(&m, lo, hi);
  if (om.has_camera) {
    for (k = 0; k < 3; k++) { eye[k] = om.camera[k]; look[k] = om.camera[3 + k]; }
    fov = om.camera[6];
  } else
    for (k = 0; k < 3; k++) { look[k] = 0.5f * (lo[k] + hi[k]); eye[k] = look[k] + (k == 2 ? 1.5f * (hi[2] - lo[2]) : 0); }
  { float l = 0;
    for (k = 0; k < 3; k++) { fwd[k] = look[k] - eye[k]; l += fwd[k] * fwd[k]; }
    l = sqrtf(l);
    for (k = 0; k < 3; k++) fwd[k] /= l;
    right[0] = -fwd[2]; right[1] = 0; right[2] = fwd[0];
    l = sqrtf(right[0] * right[0] + right[2] * right[2]);
    if (l < 1e-6f) { right[0] = 1; l = 1; }
    right[0] /= l; right[2] /= l;
    up[0] = right[1] * fwd[2] - right[2] * fwd[1]; up[1] = right[2] * fwd[0] - right[0] * fwd[2];
    up[2] = right[0] * fwd[1] - right[1] * fwd[0]; }
  p = pk_new(); h = pk_new(); sh = pk_new();
  for (tile = 0; tile < 16; tile++) { /* a 64x64 pinhole image in 16x16 tiles */
    float tn = tanf(fov * 0.5f * 3.14159265f / 180);
    p->count = 256;
    for (i = 0; i < 256; i++) {
      int x = (tile % 4) * 16 + i % 16, y = (tile / 4) * 16 + i / 16;
      float sx = ((x + 0.5f) / 32 - 1) * tn, sy = (1 - (y + 0.5f) / 32) * tn, d[3];
      for (k = 0; k < 3; k++) d[k] = fwd[k] + sx * right[k] + sy * up[k];
      pk_ray(p, i, eye, d, 0, INFINITY);
    }
    if (tile == 5 || tile == 10) check_modes(s, p, path, NULL);
    else { modes_agree(s, p, 0, path); modes_agree(s, p, 1, path); }
    *h = *p;
    arpr_intersect(s, h, ARPR_MODE_ADAPTIVE, NULL);
    sh->count = 0;
    for (i = 0; i < 256; i++) { /* shadow rays from the hits to a point near the top */
      float q[3], n[3], o[3], d[3], dn;
      total++;
      if (h->tri[i] == ARPR_NO_HIT) continue;
      hits++;
      q[0] = p->ox[i] + h->tmax[i] * p->dx[i]; q[1] = p->oy[i] + h->tmax[i] * p->dy[i]; q[2] = p->oz[i] + h->tmax[i] * p->dz[i];
      arpr_scene_get_normal(s, h->tri[i], n);
      dn = n[0] * p->dx[i] + n[1] * p->dy[i] + n[2] * p->dz[i];
      if (dn > 0) for (k = 0; k < 3; k++) n[k] = -n[k];
      arpr_offset_origin(q, n, o);
      for (k = 0; k < 3; k++) d[k] = (k == 1 ? lo[1] + 0.95f * (hi[1] - lo[1]) : 0.5f * (lo[k] + hi[k])) - o[k];
      pk_ray(sh, sh->count++, o, d, 0, 1);
    }
    if (sh->count) {
      if (tile == 6) check_modes(s, sh, "shadow rays", NULL);
      else { modes_agree(s, sh, 1, "shadow rays"); modes_agree(s, sh, 0, "shadow rays"); }
    }
  }
  CHECKF(hits * 2 > total, "%s: only %d of %d camera rays hit", path, hits, total);
  for (i = 0; i < scaled(8, 3); i++) { /* random rays inside the bounds */
    pk_fill(p, &r, ARPR_PACKET_MAX, i % 2 ? RK_INCOHERENT : RK_OCTANTS, &m, i % 4);
    if (i == 0) check_modes(s, p, path, NULL);
    else { modes_agree(s, p, 0, path); modes_agree(s, p, 1, path); }
  }
  free(p); free(h); free(sh);
  arpr_scene_destroy(s);
  obj_free(&om);
}

void test_scene_cornell(void) { shipped("scenes/cornell.obj"); }
void test_scene_atrium(void) { shipped("scenes/atrium.obj"); }

/* MTL opacity: d, Tr (1 - d), "d -halo", map_d's name kept, d out of 0..1
   an error naming the .mtl and its line; loaded through obj_load (mtllib). */
static int write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  fputs(text, f);
  return fclose(f);
}

void test_obj_mtl_opacity(void) {
  char dir[64], obj[96], mtl[96], err[256];
  obj_mesh m;
  int rc, i, seen = 0;
  snprintf(dir, sizeof dir, "/tmp/arpr_obj_%d", (int)getpid());
  snprintf(obj, sizeof obj, "%s/a.obj", dir);
  snprintf(mtl, sizeof mtl, "%s/a.mtl", dir);
  CHECK(mkdir(dir, 0700) == 0);
  CHECK(write_file(obj, "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl leaf\nf 1 2 3\nusemtl glass\nf 1 3 2\n"
                        "usemtl halo\nf 2 3 1\nusemtl solid\nf 3 1 2\n") == 0);
  CHECK(write_file(mtl, "newmtl leaf\nKd 0.2 0.6 0.1\nd 0.25\nmap_d textures/leaf alpha.png\n"
                        "newmtl glass\nTr 0.75\nnewmtl halo\nd -halo 0.5\nnewmtl solid\nKd 1 1 1\n") == 0);
  rc = obj_load(obj, &m, err, sizeof err);
  CHECKF(rc == 0, "obj_load: %s", err);
  if (rc == 0) {
    CHECK(m.triangle_count == 4 && m.material_count == 4);
    for (i = 0; i < m.material_count; i++) {
      const obj_material *q = &m.materials[i];
      if (!strcmp(q->name, "leaf")) { seen++; CHECK(q->d == 0.25f && !strcmp(q->map_d, "textures/leaf alpha.png")); }
      if (!strcmp(q->name, "glass")) { seen++; CHECK(q->d == 0.25f && q->map_d[0] == 0); }
      if (!strcmp(q->name, "halo")) { seen++; CHECK(q->d == 0.5f); }
      if (!strcmp(q->name, "solid")) { seen++; CHECK(q->d == 1.0f); }
    }
    CHECKF(seen == 4, "%d of 4 materials found", seen);
    for (i = 0; i < 4 && m.tri_material; i++) CHECK(m.tri_material[i] >= 0);
    obj_free(&m);
  }
  CHECK(write_file(mtl, "newmtl leaf\n\nd 1.5\n") == 0);
  rc = obj_load(obj, &m, err, sizeof err);
  CHECKF(rc != 0 && strstr(err, "a.mtl:3") && strstr(err, "0..1"), "d 1.5 must fail at a.mtl:3, got '%s'", err);
  if (rc == 0) obj_free(&m);
  remove(obj);
  remove(mtl);
  rmdir(dir);
}
