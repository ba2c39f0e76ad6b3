/* obj.h - header-only Wavefront OBJ + MTL loader for the arpr examples,
   tests and bench. Shows how to turn a text mesh into the flat arrays that
   arpr_scene_create() takes, with file:line errors and no crash on any input.

   Every function is static and prefixed obj_; include it in any number of
   translation units. No dependencies beyond libc (popen for .obj.gz).

   Supported statements
     v x y z [w | r g b [a]]   vertex (only x y z are kept)
     vn x y z                  normal
     vt u [v [w]]              texture coordinate (validated, not kept)
     f a b c ...               face: v, v/vt, v//vn, v/vt/vn, negative
                               (relative) indices; polygons are fan
                               triangulated (a b c, a c d, ...)
     usemtl NAME               material of the following faces; an unknown
                               name is not an error (material -1)
     mtllib FILE ...           loaded relative to the .obj's directory by
                               obj_load (ignored by obj_parse); a missing
                               file is a warning on stderr
     o g s l p ... and other standard statements: ignored
     # arpr-camera ex ey ez ax ay az fov   camera preset (eye, look-at,
                               vertical field of view in degrees)
   MTL: newmtl, Kd, Ks, Ke, Ns, illum, d (opacity 0..1), Tr (1 - d) and
   map_d (the name of an opacity texture is kept, the image is not
   loaded); every other key is ignored.

   Errors ("FILE:LINE: what is wrong" in err): a malformed, NaN, Inf or out
   of float range number, index 0 or out of range at the face line, a face
   with fewer than 3 vertices, control characters or NUL bytes, unknown
   statements, counts over 2^31-1, out of memory, and a file without
   triangles ("no triangles").
*/
#ifndef OBJ_H
#define OBJ_H

#if defined(__GNUC__) || defined(__clang__)
#define OBJ__FN static __attribute__((unused))
#else
#define OBJ__FN static
#endif

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* POSIX, declared here so that the includer's feature macros do not matter */
extern FILE *popen(const char *command, const char *mode);
extern int pclose(FILE *stream);

typedef struct obj_material {
  char name[64];
  float kd[3];
  float ks[3];
  float ke[3];
  float ns;
  int illum;
  float d;          /* opacity, 1 = opaque (d, or 1 - Tr) */
  char map_d[64];   /* opacity texture file named by map_d, or "" */
} obj_material;

typedef struct obj_mesh {
  float *positions; uint32_t vertex_count;    /* 3 floats per vertex */
  uint32_t *indices; uint32_t triangle_count; /* 3 per triangle, fan-triangulated polygons */
  int *tri_material;                          /* per triangle, index into materials or -1 */
  obj_material *materials; int material_count;
  float *normals; uint32_t normal_count;      /* vn, 3 floats each (may be 0) */
  uint32_t *tri_normals;                      /* 3 per triangle, index into normals or UINT32_MAX */
  int has_camera; float camera[7];            /* from a line "# arpr-camera ex ey ez ax ay az fov" */
} obj_mesh;

#define OBJ__MAX_COUNT 0x7FFFFFFFu

/* ---- growable arrays -------------------------------------------------- */

typedef struct obj__buf {
  void *data;
  size_t count, cap, elem; /* elements in use, allocated, element size */
} obj__buf;

/* Makes room for n more elements; 0 or -1 on overflow/out of memory. */
OBJ__FN int obj__reserve(obj__buf *b, size_t n) {
  size_t cap;
  void *p;
  if (b->count + n <= b->cap) return 0;
  if (n > ((size_t)-1 / b->elem) - b->count) return -1;
  cap = b->cap ? b->cap : 256;
  while (cap < b->count + n) {
    if (cap > ((size_t)-1 / b->elem) / 2) { cap = b->count + n; break; }
    cap *= 2;
  }
  p = realloc(b->data, cap * b->elem);
  if (!p) return -1;
  b->data = p;
  b->cap = cap;
  return 0;
}

/* ---- parser state ------------------------------------------------------ */

typedef struct obj__parser {
  const char *name;   /* file name for messages */
  const char *p, *end; /* current position and end of the text */
  long line;
  char *err; size_t errsize;
  obj__buf pos, nrm, idx, tnrm, tmat; /* float, float, u32, u32, int */
  obj__buf used;      /* char[64] names of usemtl, in order of appearance */
  obj__buf mats;      /* obj_material */
  size_t tex_count;   /* vt lines */
  int cur_used;       /* index into used, or -1 */
  int has_camera; float camera[7];
  int failed;         /* 1 once obj__fail ran (whatever the error buffer holds) */
} obj__parser;

#if defined(__GNUC__) || defined(__clang__)
#define OBJ__PRINTF __attribute__((format(printf, 2, 3)))
#else
#define OBJ__PRINTF
#endif

/* Writes "NAME:LINE: message" to the error buffer; returns -1. */
OBJ__FN int obj__fail(obj__parser *ps, const char *fmt, ...) OBJ__PRINTF;
OBJ__FN int obj__fail(obj__parser *ps, const char *fmt, ...) {
  char msg[256];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  ps->failed = 1;
  if (ps->err && ps->errsize)
    snprintf(ps->err, ps->errsize, "%s:%ld: %s", ps->name, ps->line, msg);
  return -1;
}

OBJ__FN int obj__oom(obj__parser *ps) { return obj__fail(ps, "out of memory"); }

/* shown length of a token in messages */
OBJ__FN int obj__show(size_t tl) { return tl > 40 ? 40 : (int)tl; }

OBJ__FN int obj__space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/* skips blanks within the current line */
OBJ__FN void obj__skip(obj__parser *ps) {
  while (ps->p < ps->end && obj__space(*ps->p)) ps->p++;
}

OBJ__FN int obj__at_eol(obj__parser *ps) {
  obj__skip(ps);
  return ps->p >= ps->end || *ps->p == '\n' || *ps->p == '#';
}

/* Length of the token at p (up to a blank or end of line). */
OBJ__FN size_t obj__toklen(const obj__parser *ps) {
  const char *q = ps->p;
  while (q < ps->end && *q != '\n' && !obj__space(*q)) q++;
  return (size_t)(q - ps->p);
}

/* ---- numbers ----------------------------------------------------------- */

static const double obj__pow10[23] = {
  1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
  1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* Slow exact path: strtod on a bounded copy of the token. */
OBJ__FN int obj__strtod(const char *s, size_t len, double *out) {
  char tmp[128];
  char *e;
  if (len >= sizeof tmp) return -1;
  memcpy(tmp, s, len);
  tmp[len] = 0;
  errno = 0;
  *out = strtod(tmp, &e);
  if (e != tmp + len) return -1;
  return 0;
}

/* Scans [+-]digits[.digits][(e|E)[+-]digits]; returns the token length or
   0 if it is not a decimal number. Fills mantissa digits and exponent when
   they fit the exact fast path (*fast = 1). */
OBJ__FN size_t obj__scan_number(const char *s, const char *end, uint64_t *mant,
                               int *exp10, int *neg, int *fast) {
  const char *q = s;
  int digits = 0, sig = 0, frac = 0;
  long e = 0;
  *mant = 0; *neg = 0; *fast = 1;
  if (q < end && (*q == '+' || *q == '-')) { *neg = *q == '-'; q++; }
  for (; q < end && *q >= '0' && *q <= '9'; q++, digits++) {
    if (sig || *q != '0') sig++;
    if (sig > 19) *fast = 0; else *mant = *mant * 10 + (uint64_t)(*q - '0');
  }
  if (q < end && *q == '.') {
    for (q++; q < end && *q >= '0' && *q <= '9'; q++, digits++) {
      if (sig || *q != '0') sig++;
      if (sig > 19) *fast = 0; else { *mant = *mant * 10 + (uint64_t)(*q - '0'); frac++; }
    }
  }
  if (digits == 0) return 0;
  if (q < end && (*q == 'e' || *q == 'E')) {
    int eneg = 0, edig = 0;
    q++;
    if (q < end && (*q == '+' || *q == '-')) { eneg = *q == '-'; q++; }
    for (; q < end && *q >= '0' && *q <= '9'; q++, edig++)
      if (e < 100000) e = e * 10 + (*q - '0');
    if (edig == 0) return 0;
    if (eneg) e = -e;
  }
  e -= frac;
  if (*mant > ((uint64_t)1 << 53) || e < -22 || e > 22) *fast = 0;
  *exp10 = (int)e;
  return (size_t)(q - s);
}

/* Reads one finite float token; nonzero with an error message otherwise. */
OBJ__FN int obj__float(obj__parser *ps, float *out, const char *what) {
  uint64_t mant;
  int exp10, neg, fast;
  size_t tl, n;
  double d;
  obj__skip(ps);
  tl = obj__toklen(ps);
  if (tl == 0) return obj__fail(ps, "missing number in %s", what);
  n = obj__scan_number(ps->p, ps->p + tl, &mant, &exp10, &neg, &fast);
  if (n != tl) return obj__fail(ps, "bad number '%.*s'", obj__show(tl), ps->p);
  if (fast) {
    d = (double)mant;
    d = exp10 < 0 ? d / obj__pow10[-exp10] : d * obj__pow10[exp10];
    if (neg) d = -d;
  } else if (obj__strtod(ps->p, tl, &d)) {
    return obj__fail(ps, "bad number '%.*s'", obj__show(tl), ps->p);
  }
  if (!(d <= FLT_MAX && d >= -FLT_MAX))
    return obj__fail(ps, "number out of range '%.*s'", obj__show(tl), ps->p);
  *out = (float)d;
  ps->p += tl;
  return 0;
}

/* Reads a signed integer from p (within the token), for face indices and
   illum. Returns characters used, 0 if none; *v is clamped to +-2^40. */
OBJ__FN size_t obj__int(const char *s, const char *end, long long *v) {
  const char *q = s;
  int neg = 0;
  long long x = 0;
  if (q < end && (*q == '+' || *q == '-')) { neg = *q == '-'; q++; }
  if (q >= end || *q < '0' || *q > '9') return 0;
  for (; q < end && *q >= '0' && *q <= '9'; q++)
    if (x < (1LL << 40)) x = x * 10 + (*q - '0');
  *v = neg ? -x : x;
  return (size_t)(q - s);
}

/* ---- statements ------------------------------------------------------- */

/* true when the line's keyword (already at p) equals kw */
OBJ__FN int obj__kw(obj__parser *ps, const char *kw, size_t tl) {
  return strlen(kw) == tl && memcmp(ps->p, kw, tl) == 0;
}

OBJ__FN int obj__vertex(obj__parser *ps) {
  float v[3], extra;
  int i, n;
  for (i = 0; i < 3; i++)
    if (obj__float(ps, &v[i], "vertex")) return -1;
  for (n = 0; !obj__at_eol(ps); n++) /* w, or r g b [a] vertex colours */
    if (n >= 4 || obj__float(ps, &extra, "vertex"))
      return n >= 4 ? obj__fail(ps, "too many vertex coordinates") : -1;
  if (ps->pos.count / 3 >= OBJ__MAX_COUNT)
    return obj__fail(ps, "more than 2^31-1 vertices");
  if (obj__reserve(&ps->pos, 3)) return obj__oom(ps);
  memcpy((float *)ps->pos.data + ps->pos.count, v, sizeof v);
  ps->pos.count += 3;
  return 0;
}

OBJ__FN int obj__normal(obj__parser *ps) {
  float v[3];
  int i;
  for (i = 0; i < 3; i++)
    if (obj__float(ps, &v[i], "normal")) return -1;
  if (!obj__at_eol(ps)) return obj__fail(ps, "too many normal coordinates");
  if (ps->nrm.count / 3 >= OBJ__MAX_COUNT)
    return obj__fail(ps, "more than 2^31-1 normals");
  if (obj__reserve(&ps->nrm, 3)) return obj__oom(ps);
  memcpy((float *)ps->nrm.data + ps->nrm.count, v, sizeof v);
  ps->nrm.count += 3;
  return 0;
}

OBJ__FN int obj__texcoord(obj__parser *ps) {
  float v;
  int n;
  for (n = 0; !obj__at_eol(ps); n++)
    if (n >= 3 || obj__float(ps, &v, "texture coordinate"))
      return n >= 3 ? obj__fail(ps, "too many texture coordinates") : -1;
  if (n == 0) return obj__fail(ps, "missing number in texture coordinate");
  ps->tex_count++;
  return 0;
}

/* Resolves a 1-based or negative index against count; -1 if invalid. */
OBJ__FN long long obj__resolve(long long i, size_t count) {
  if (i > 0 && (unsigned long long)i <= count) return i - 1;
  if (i < 0 && (unsigned long long)-i <= count) return (long long)count + i;
  return -1;
}

OBJ__FN int obj__bad_index(obj__parser *ps, const char *what, long long i, size_t count) {
  return obj__fail(ps, "bad %s index %lld (file has %lu %ss)", what, i, (unsigned long)count, what);
}

/* Parses one face corner "v[/[vt][/vn]]" into vertex and normal index. */
OBJ__FN int obj__corner(obj__parser *ps, uint32_t *vi, uint32_t *ni) {
  size_t tl = obj__toklen(ps), n;
  const char *s = ps->p, *e = ps->p + tl;
  long long v, t, r;
  size_t nv = ps->pos.count / 3, nn = ps->nrm.count / 3;
  *ni = UINT32_MAX;
  n = obj__int(s, e, &v);
  if (n == 0) return obj__fail(ps, "bad face vertex '%.*s'", obj__show(tl), s);
  if ((r = obj__resolve(v, nv)) < 0)
    return obj__fail(ps, "bad vertex index %lld (file has %lu vertices)", v, (unsigned long)nv);
  *vi = (uint32_t)r;
  s += n;
  if (s < e && *s == '/') {
    s++;
    if (s < e && *s != '/') {
      if ((n = obj__int(s, e, &t)) == 0) goto bad;
      if (obj__resolve(t, ps->tex_count) < 0)
        return obj__bad_index(ps, "texture coordinate", t, ps->tex_count);
      s += n;
    }
    if (s < e && *s == '/') {
      s++;
      if ((n = obj__int(s, e, &t)) == 0) goto bad;
      if ((r = obj__resolve(t, nn)) < 0) return obj__bad_index(ps, "normal", t, nn);
      *ni = (uint32_t)r;
      s += n;
    }
  }
  if (s != e) goto bad;
  ps->p = e;
  return 0;
bad:
  return obj__fail(ps, "bad face vertex '%.*s'", obj__show(tl), ps->p);
}

OBJ__FN int obj__emit_triangle(obj__parser *ps, const uint32_t v[3], const uint32_t n[3]) {
  if (ps->idx.count / 3 >= OBJ__MAX_COUNT)
    return obj__fail(ps, "more than 2^31-1 triangles");
  if (obj__reserve(&ps->idx, 3) || obj__reserve(&ps->tnrm, 3) || obj__reserve(&ps->tmat, 1))
    return obj__oom(ps);
  memcpy((uint32_t *)ps->idx.data + ps->idx.count, v, 3 * sizeof *v);
  memcpy((uint32_t *)ps->tnrm.data + ps->tnrm.count, n, 3 * sizeof *n);
  ((int *)ps->tmat.data)[ps->tmat.count] = ps->cur_used;
  ps->idx.count += 3;
  ps->tnrm.count += 3;
  ps->tmat.count += 1;
  return 0;
}

/* f a b c d ...: fan (a b c) (a c d) ..., streamed without a corner list */
OBJ__FN int obj__face(obj__parser *ps) {
  uint32_t v[3], n[3];
  int corners = 0;
  while (!obj__at_eol(ps)) {
    uint32_t vi = 0, ni = UINT32_MAX;
    if (obj__corner(ps, &vi, &ni)) return -1;
    if (corners < 3) { v[corners] = vi; n[corners] = ni; }
    else { v[1] = v[2]; n[1] = n[2]; v[2] = vi; n[2] = ni; }
    corners++;
    if (corners >= 3 && obj__emit_triangle(ps, v, n)) return -1;
  }
  if (corners < 3) return obj__fail(ps, "face with %d vertices (needs 3)", corners);
  return 0;
}

/* the rest of the line, trimmed, as a name (truncated to 63 chars) */
OBJ__FN void obj__name(obj__parser *ps, char name[64]) {
  const char *s, *e;
  size_t n;
  obj__skip(ps);
  s = ps->p;
  e = s;
  while (e < ps->end && *e != '\n') e++;
  while (e > s && obj__space(e[-1])) e--;
  n = (size_t)(e - s);
  if (n > 63) n = 63;
  memcpy(name, s, n);
  name[n] = 0;
  ps->p = e;
}

OBJ__FN int obj__usemtl(obj__parser *ps) {
  char name[64];
  size_t i;
  char (*used)[64];
  obj__name(ps, name);
  used = (char (*)[64])ps->used.data;
  if (ps->cur_used >= 0 && strcmp(used[ps->cur_used], name) == 0) return 0;
  for (i = 0; i < ps->used.count; i++)
    if (strcmp(used[i], name) == 0) { ps->cur_used = (int)i; return 0; }
  if (ps->used.count >= INT_MAX) return obj__fail(ps, "too many materials");
  if (obj__reserve(&ps->used, 1)) return obj__oom(ps);
  memcpy(((char (*)[64])ps->used.data)[ps->used.count], name, 64);
  ps->cur_used = (int)ps->used.count++;
  return 0;
}

/* "# arpr-camera ex ey ez ax ay az fov"; other comments are skipped */
OBJ__FN int obj__comment(obj__parser *ps) {
  static const char tag[] = "arpr-camera";
  size_t tl;
  int i;
  ps->p++;
  obj__skip(ps);
  tl = obj__toklen(ps);
  if (tl == sizeof tag - 1 && memcmp(ps->p, tag, tl) == 0) {
    ps->p += tl;
    for (i = 0; i < 7; i++)
      if (obj__float(ps, &ps->camera[i], "arpr-camera")) return -1;
    if (!obj__at_eol(ps)) return obj__fail(ps, "arpr-camera needs 7 numbers");
    ps->has_camera = 1;
  }
  return 0;
}

/* ---- MTL --------------------------------------------------------------- */

OBJ__FN int obj__mtl_color(obj__parser *ps, float c[3]) {
  int i;
  if (obj__float(ps, &c[0], "colour")) return -1;
  if (obj__at_eol(ps)) { c[1] = c[2] = c[0]; return 0; }
  for (i = 1; i < 3; i++)
    if (obj__float(ps, &c[i], "colour")) return -1;
  return 0;
}

OBJ__FN int obj__mtl_new(obj__parser *ps) {
  obj_material *m;
  if (ps->mats.count >= INT_MAX) return obj__fail(ps, "too many materials");
  if (obj__reserve(&ps->mats, 1)) return obj__oom(ps);
  m = (obj_material *)ps->mats.data + ps->mats.count++;
  memset(m, 0, sizeof *m);
  m->kd[0] = m->kd[1] = m->kd[2] = 0.7f;
  m->ns = 1.0f;
  m->illum = 1;
  m->d = 1.0f;
  obj__name(ps, m->name);
  return 0;
}

/* d x (opacity) or Tr x (transparency, 1 - x), x in 0..1; "d -halo x"
   is read as d x. */
OBJ__FN int obj__mtl_opacity(obj__parser *ps, obj_material *m, size_t tl) {
  int tr = ps->p[0] == 'T';
  float x;
  ps->p += tl;
  obj__skip(ps);
  if (!tr && obj__toklen(ps) == 5 && !strncmp(ps->p, "-halo", 5)) ps->p += 5;
  if (obj__float(ps, &x, tr ? "Tr" : "d")) return -1;
  if (!(x >= 0 && x <= 1)) return obj__fail(ps, "%s must lie in 0..1", tr ? "Tr" : "d");
  m->d = tr ? 1.0f - x : x;
  return 0;
}

/* One MTL statement (keyword of tl chars at p). */
OBJ__FN int obj__mtl_statement(obj__parser *ps, size_t tl) {
  obj_material *m = ps->mats.count ? (obj_material *)ps->mats.data + ps->mats.count - 1 : NULL;
  long long il;
  size_t n;
  if (obj__kw(ps, "newmtl", tl)) { ps->p += tl; return obj__mtl_new(ps); }
  if (!m) return 0; /* keys before the first newmtl are ignored */
  if (obj__kw(ps, "Kd", tl)) { ps->p += tl; return obj__mtl_color(ps, m->kd); }
  if (obj__kw(ps, "Ks", tl)) { ps->p += tl; return obj__mtl_color(ps, m->ks); }
  if (obj__kw(ps, "Ke", tl)) { ps->p += tl; return obj__mtl_color(ps, m->ke); }
  if (obj__kw(ps, "Ns", tl)) { ps->p += tl; return obj__float(ps, &m->ns, "Ns"); }
  if (obj__kw(ps, "d", tl) || obj__kw(ps, "Tr", tl)) return obj__mtl_opacity(ps, m, tl);
  if (obj__kw(ps, "map_d", tl)) { ps->p += tl; obj__name(ps, m->map_d); return 0; }
  if (obj__kw(ps, "illum", tl)) {
    ps->p += tl;
    obj__skip(ps);
    tl = obj__toklen(ps);
    n = obj__int(ps->p, ps->p + tl, &il);
    if (n == 0 || n != tl || il < 0 || il > 100) return obj__fail(ps, "bad illum");
    m->illum = (int)il;
    ps->p += tl;
  }
  return 0;
}

/* ---- OBJ statements ---------------------------------------------------- */

OBJ__FN int obj__ignored(obj__parser *ps, size_t tl) {
  static const char *const kws[] = {
    "o", "g", "s", "l", "p", "vp", "cstype", "deg", "bmat", "step", "curv",
    "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg",
    "bevel", "c_interp", "d_interp", "lod", "usemap", "maplib", "shadow_obj",
    "trace_obj", "ctech", "stech", NULL};
  int i;
  for (i = 0; kws[i]; i++)
    if (obj__kw(ps, kws[i], tl)) return 1;
  return 0;
}

OBJ__FN int obj__mtllib(obj__parser *ps, const char *basedir);

OBJ__FN int obj__statement(obj__parser *ps, size_t tl, const char *basedir) {
  if (obj__kw(ps, "v", tl)) { ps->p += tl; return obj__vertex(ps); }
  if (obj__kw(ps, "f", tl)) { ps->p += tl; return obj__face(ps); }
  if (obj__kw(ps, "vn", tl)) { ps->p += tl; return obj__normal(ps); }
  if (obj__kw(ps, "vt", tl)) { ps->p += tl; return obj__texcoord(ps); }
  if (obj__kw(ps, "usemtl", tl)) { ps->p += tl; return obj__usemtl(ps); }
  if (obj__kw(ps, "mtllib", tl)) { ps->p += tl; return obj__mtllib(ps, basedir); }
  if (obj__ignored(ps, tl)) return 0;
  return obj__fail(ps, "unknown statement '%.*s'", obj__show(tl), ps->p);
}

/* Control bytes other than blanks, and NUL, are errors everywhere. */
OBJ__FN int obj__check_line(obj__parser *ps, const char *s, const char *e) {
  for (; s < e; s++) {
    unsigned char c = (unsigned char)*s;
    if (c == 0) return obj__fail(ps, "NUL byte");
    if ((c < 0x20 && !obj__space((char)c)) || c == 0x7f)
      return obj__fail(ps, "binary garbage (byte 0x%02x)", c);
  }
  return 0;
}

/* Parses the whole text as OBJ (mtl = 0) or MTL (mtl = 1). */
OBJ__FN int obj__run(obj__parser *ps, int mtl, const char *basedir) {
  while (ps->p < ps->end) {
    const char *eol = (const char *)memchr(ps->p, '\n', (size_t)(ps->end - ps->p));
    const char *line_end = eol ? eol : ps->end;
    size_t tl;
    ps->line++;
    if (obj__check_line(ps, ps->p, line_end)) return -1;
    obj__skip(ps);
    if (ps->p < line_end && *ps->p == '#') {
      if (!mtl && obj__comment(ps)) return -1;
    } else if (ps->p < line_end) {
      tl = obj__toklen(ps);
      if (mtl ? obj__mtl_statement(ps, tl) : obj__statement(ps, tl, basedir)) return -1;
    }
    ps->p = eol ? eol + 1 : ps->end;
  }
  return 0;
}

/* ---- files --------------------------------------------------------------- */

OBJ__FN int obj__ends_with(const char *s, const char *suffix) {
  size_t n = strlen(s), m = strlen(suffix);
  return n >= m && strcmp(s + n - m, suffix) == 0;
}

/* Reads a whole stream; *out is malloc'ed (caller frees). */
OBJ__FN int obj__read_stream(FILE *f, char **out, size_t *len) {
  obj__buf b;
  size_t n;
  memset(&b, 0, sizeof b);
  b.elem = 1;
  for (;;) {
    if (obj__reserve(&b, 1 << 16)) { free(b.data); return -1; }
    n = fread((char *)b.data + b.count, 1, b.cap - b.count, f);
    b.count += n;
    if (n == 0) break;
  }
  if (ferror(f)) { free(b.data); return -1; }
  *out = (char *)b.data;
  *len = b.count;
  return 0;
}

/* Reads path (a .gz through gzip -dc); 0 or -1 with errno / a message. */
OBJ__FN int obj__read_file(const char *path, char **out, size_t *len, char *err, size_t errsize) {
  FILE *f;
  int rc, st = 0;
  if (obj__ends_with(path, ".gz")) {
    char cmd[4200], *c = cmd;
    const char *s;
    if (strlen(path) > 1000) { snprintf(err, errsize, "%.200s...: path too long", path); return -1; }
    c += sprintf(c, "gzip -dc '");
    for (s = path; *s; s++) {
      if (*s == '\'') { memcpy(c, "'\\''", 4); c += 4; } else *c++ = *s;
    }
    strcpy(c, "' 2>/dev/null");
    f = popen(cmd, "r");
  } else {
    f = fopen(path, "rb");
  }
  if (!f) { snprintf(err, errsize, "%.400s: %s", path, strerror(errno)); return -1; }
  rc = obj__read_stream(f, out, len);
  if (obj__ends_with(path, ".gz")) st = pclose(f); else fclose(f);
  if (rc == 0 && st != 0) { free(*out); rc = -1; errno = EIO; }
  if (rc) snprintf(err, errsize, "%.400s: cannot read (%s)", path,
                   obj__ends_with(path, ".gz") ? "gzip -dc failed" : strerror(errno));
  return rc;
}

/* Loads one .mtl file into ps->mats; a missing file only warns. */
OBJ__FN int obj__load_mtl(obj__parser *ps, const char *path) {
  obj__parser sub;
  char *text, suberr[512];
  size_t len;
  int rc;
  if (obj__read_file(path, &text, &len, suberr, sizeof suberr)) {
    fprintf(stderr, "warning: %s:%ld: material library %s\n", ps->name, ps->line, suberr);
    return 0;
  }
  sub = *ps;
  sub.name = path;
  sub.p = text;
  sub.end = text + len;
  sub.line = 0;
  rc = obj__run(&sub, 1, NULL);
  ps->mats = sub.mats; /* the array may have moved */
  ps->failed |= sub.failed;
  free(text);
  return rc;
}

/* mtllib a.mtl [b.mtl ...], relative to basedir; ignored without one */
OBJ__FN int obj__mtllib(obj__parser *ps, const char *basedir) {
  char path[4096], file[1024];
  size_t tl;
  while (!obj__at_eol(ps)) {
    tl = obj__toklen(ps);
    if (tl >= sizeof file) return obj__fail(ps, "mtllib name too long");
    memcpy(file, ps->p, tl);
    file[tl] = 0;
    ps->p += tl;
    if (!basedir) continue;
    if (file[0] == '/' || !basedir[0]) snprintf(path, sizeof path, "%s", file);
    else snprintf(path, sizeof path, "%s/%s", basedir, file);
    if (obj__load_mtl(ps, path)) return -1;
  }
  return 0;
}

/* ---- results ------------------------------------------------------------- */

OBJ__FN void obj__free_parser(obj__parser *ps) {
  free(ps->pos.data); free(ps->nrm.data); free(ps->idx.data);
  free(ps->tnrm.data); free(ps->tmat.data); free(ps->used.data); free(ps->mats.data);
}

/* Maps usemtl names to material indices (-1 when unknown). */
OBJ__FN int obj__resolve_materials(obj__parser *ps) {
  size_t i, j, nu = ps->used.count;
  int *map = (int *)malloc((nu ? nu : 1) * sizeof *map), *tm = (int *)ps->tmat.data;
  const obj_material *mats = (const obj_material *)ps->mats.data;
  if (!map) return obj__oom(ps);
  for (i = 0; i < nu; i++) {
    map[i] = -1;
    for (j = ps->mats.count; j-- > 0;) /* a later newmtl of a name wins */
      if (strcmp(mats[j].name, ((char (*)[64])ps->used.data)[i]) == 0) { map[i] = (int)j; break; }
  }
  for (i = 0; i < ps->tmat.count; i++) tm[i] = tm[i] < 0 ? -1 : map[tm[i]];
  free(map);
  return 0;
}

OBJ__FN void obj__finish(obj__parser *ps, obj_mesh *out) {
  out->positions = (float *)ps->pos.data;
  out->vertex_count = (uint32_t)(ps->pos.count / 3);
  out->indices = (uint32_t *)ps->idx.data;
  out->triangle_count = (uint32_t)(ps->idx.count / 3);
  out->tri_material = (int *)ps->tmat.data;
  out->materials = (obj_material *)ps->mats.data;
  out->material_count = (int)ps->mats.count;
  out->normals = (float *)ps->nrm.data;
  out->normal_count = (uint32_t)(ps->nrm.count / 3);
  out->tri_normals = (uint32_t *)ps->tnrm.data;
  out->has_camera = ps->has_camera;
  memcpy(out->camera, ps->camera, sizeof out->camera);
  free(ps->used.data);
}

OBJ__FN int obj__parse_dir(const char *name, const char *text, size_t len, obj_mesh *out,
                          char *err, size_t errsize, const char *basedir) {
  obj__parser ps;
  char dummy[1];
  int ok;
  if (!err || !errsize) { err = dummy; errsize = sizeof dummy; }
  err[0] = 0;
  memset(out, 0, sizeof *out);
  memset(&ps, 0, sizeof ps);
  ps.name = name ? name : "<memory>";
  ps.p = text ? text : "";
  ps.end = ps.p + (text ? len : 0);
  if (ps.end - ps.p >= 3 && !memcmp(ps.p, "\xEF\xBB\xBF", 3)) ps.p += 3; /* a UTF-8 byte order mark */
  ps.err = err; ps.errsize = errsize;
  ps.pos.elem = ps.nrm.elem = sizeof(float);
  ps.idx.elem = ps.tnrm.elem = sizeof(uint32_t);
  ps.tmat.elem = sizeof(int);
  ps.used.elem = 64;
  ps.mats.elem = sizeof(obj_material);
  ps.cur_used = -1;
  /* failure is the parser's flag, not the message: a NULL or 1-byte error
     buffer holds none (found from outside: such calls took a malformed
     file for a good one) */
  ok = obj__run(&ps, 0, basedir) == 0 && !ps.failed;
  if (ok && ps.idx.count == 0) {
    if (ps.line == 0) ps.line = 1;
    obj__fail(&ps, "no triangles");
  } else if (ok && obj__resolve_materials(&ps) == 0) {
    obj__finish(&ps, out);
    return 0;
  }
  obj__free_parser(&ps);
  return -1;
}

/* ---- public ---------------------------------------------------------------- */

/* Parses OBJ text from memory (len bytes, need not be NUL terminated);
   name is used in messages. mtllib is ignored. Returns 0 and fills *out
   (free with obj_free), or nonzero with "NAME:LINE: message" in err and
   *out zeroed. */
OBJ__FN int obj_parse(const char *name, const char *text, size_t len, obj_mesh *out,
                     char *err, size_t errsize) {
  return obj__parse_dir(name, text, len, out, err, errsize, NULL);
}

/* Loads an OBJ file (X.obj.gz through gzip -dc) and its mtllib files from
   the OBJ's directory. Same result and errors as obj_parse. */
OBJ__FN int obj_load(const char *path, obj_mesh *out, char *err, size_t errsize) {
  char dir[4096], dummy[1], *slash;
  char *text;
  size_t len;
  int rc;
  if (!err || !errsize) { err = dummy; errsize = sizeof dummy; }
  memset(out, 0, sizeof *out);
  if (obj__read_file(path, &text, &len, err, errsize)) return -1;
  snprintf(dir, sizeof dir, "%s", path);
  slash = strrchr(dir, '/');
  if (slash) *slash = 0; else strcpy(dir, ".");
  rc = obj__parse_dir(path, text, len, out, err, errsize, dir);
  free(text);
  return rc;
}

/* Frees what obj_parse / obj_load allocated; *m is zeroed. NULL is fine. */
OBJ__FN void obj_free(obj_mesh *m) {
  if (!m) return;
  free(m->positions); free(m->indices); free(m->tri_material);
  free(m->materials); free(m->normals); free(m->tri_normals);
  memset(m, 0, sizeof *m);
}

#endif /* OBJ_H */
