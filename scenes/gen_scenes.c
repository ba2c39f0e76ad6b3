/* gen_scenes.c - writes the shipped test scenes as OBJ + MTL:
     DIR/cornell.obj, DIR/cornell.mtl  a Cornell-style box: red and green
                                       walls, two blocks, emissive ceiling
     DIR/atrium.obj, DIR/atrium.mtl    a two-storey arcaded atrium (~40k
                                       triangles): tessellated columns,
                                       arches, a mirror sphere, a skylight
     DIR/plant.obj, DIR/plant.mtl      a potted plant whose leaves are a
                                       cut-out material (d 0.45), to be
                                       placed as instances
     DIR/ball.obj, DIR/ball.mtl        a unit ball (a mesh to move and
                                       deform with arpr_scene_refit)
   Usage: build/gen_scenes DIR   (make scenes). Shows how a scene file for
   the examples looks: v/f/usemtl/mtllib and the "# arpr-camera" preset.
   Deterministic: same files every run. Units: metres, +Y up. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979

typedef struct gen {
  FILE *f;
  long nv, ntri;       /* vertices and triangles written */
  const char *mat;     /* current material */
} gen;

static long vtx(gen *g, double x, double y, double z) {
  fprintf(g->f, "v %.6g %.6g %.6g\n", x, y, z);
  return ++g->nv;
}

static void use(gen *g, const char *mat) {
  if (g->mat && strcmp(g->mat, mat) == 0) return;
  fprintf(g->f, "usemtl %s\n", mat);
  g->mat = mat;
}

static void tri(gen *g, long a, long b, long c) {
  fprintf(g->f, "f %ld %ld %ld\n", a, b, c);
  g->ntri++;
}

static void quad(gen *g, long a, long b, long c, long d) {
  fprintf(g->f, "f %ld %ld %ld %ld\n", a, b, c, d);
  g->ntri += 2;
}

/* quad from four corners given as 12 numbers */
static void quad_at(gen *g, const double p[12]) {
  long a = vtx(g, p[0], p[1], p[2]), b = vtx(g, p[3], p[4], p[5]);
  long c = vtx(g, p[6], p[7], p[8]), d = vtx(g, p[9], p[10], p[11]);
  quad(g, a, b, c, d);
}

/* box with centre (cx, cy, cz), half sizes, turned by angle about +Y */
static void box(gen *g, double cx, double cy, double cz, double hx, double hy, double hz,
                double angle) {
  static const int faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                                  {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  double cs = cos(angle), sn = sin(angle);
  long v[8];
  int i;
  for (i = 0; i < 8; i++) {
    double x = (i & 4) ? hx : -hx, y = (i & 2) ? hy : -hy, z = (i & 1) ? hz : -hz;
    v[i] = vtx(g, cx + cs * x + sn * z, cy + y, cz - sn * x + cs * z);
  }
  for (i = 0; i < 6; i++) quad(g, v[faces[i][0]], v[faces[i][1]], v[faces[i][2]], v[faces[i][3]]);
}

/* axis-aligned box from its two corners */
static void slab(gen *g, double x0, double y0, double z0, double x1, double y1, double z1) {
  box(g, 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1), 0.5 * (x1 - x0), 0.5 * (y1 - y0),
      0.5 * (z1 - z0), 0.0);
}

/* open cylinder side about +Y with a slight entasis (swelling) */
static void column_shaft(gen *g, double cx, double cz, double y0, double y1, double r,
                         int seg, int rings) {
  long first = g->nv + 1;
  int i, j;
  for (j = 0; j <= rings; j++) {
    double t = (double)j / rings, rr = r * (1.0 - 0.12 * t + 0.06 * sin(PI * t));
    for (i = 0; i < seg; i++) {
      double a = 2.0 * PI * i / seg;
      vtx(g, cx + rr * cos(a), y0 + (y1 - y0) * t, cz + rr * sin(a));
    }
  }
  for (j = 0; j < rings; j++)
    for (i = 0; i < seg; i++) {
      long a = first + j * seg + i, b = first + j * seg + (i + 1) % seg;
      quad(g, a, b, b + seg, a + seg);
    }
}

static void sphere(gen *g, double cx, double cy, double cz, double r, int seg, int rings) {
  long first = g->nv + 1;
  int i, j;
  for (j = 0; j <= rings; j++) {
    double th = PI * j / rings;
    for (i = 0; i < seg; i++) {
      double ph = 2.0 * PI * i / seg;
      vtx(g, cx + r * sin(th) * cos(ph), cy + r * cos(th), cz + r * sin(th) * sin(ph));
    }
  }
  for (j = 0; j < rings; j++)
    for (i = 0; i < seg; i++) {
      long a = first + j * seg + i, b = first + j * seg + (i + 1) % seg;
      if (j == 0) tri(g, a, b + seg, a + seg);
      else if (j == rings - 1) tri(g, a, b, a + seg);
      else quad(g, a, b, b + seg, a + seg);
    }
}

/* ---- Cornell box ------------------------------------------------------------ */

static void cornell(gen *g) {
  static const double floor_[12] = {0, 0, 0, 5.528, 0, 0, 5.496, 0, 5.592, 0, 0, 5.592};
  static const double ceil_[12] = {0, 5.488, 0, 0, 5.488, 5.592, 5.56, 5.488, 5.592, 5.56, 5.488, 0};
  static const double back[12] = {0, 0, 5.592, 5.496, 0, 5.592, 5.56, 5.488, 5.592, 0, 5.488, 5.592};
  static const double left[12] = {5.528, 0, 0, 5.496, 0, 5.592, 5.56, 5.488, 5.592, 5.56, 5.488, 0};
  static const double right[12] = {0, 0, 0, 0, 5.488, 0, 0, 5.488, 5.592, 0, 0, 5.592};
  static const double light[12] = {2.13, 5.485, 2.27, 3.43, 5.485, 2.27, 3.43, 5.485, 3.32, 2.13, 5.485, 3.32};
  fprintf(g->f, "# Cornell-style box, generated by scenes/gen_scenes.c\n");
  fprintf(g->f, "# arpr-camera 2.78 2.73 -8.0 2.78 2.73 0 39.3\nmtllib cornell.mtl\n");
  use(g, "white");
  quad_at(g, floor_); quad_at(g, ceil_); quad_at(g, back);
  use(g, "red"); quad_at(g, left);
  use(g, "green"); quad_at(g, right);
  use(g, "white");
  box(g, 1.855, 0.825, 1.69, 0.825, 0.825, 0.825, -0.29);
  box(g, 3.685, 1.65, 3.51, 0.825, 1.65, 0.825, 0.27);
  use(g, "light"); quad_at(g, light);
}

static void cornell_mtl(FILE *f) {
  fprintf(f, "# Cornell-style box materials (gen_scenes.c)\n"
             "newmtl white\nKd 0.73 0.73 0.73\nKs 0 0 0\nillum 1\n\n"
             "newmtl red\nKd 0.63 0.065 0.05\nillum 1\n\n"
             "newmtl green\nKd 0.14 0.45 0.091\nillum 1\n\n"
             "newmtl light\nKd 0.78 0.78 0.78\nKe 17 12 4\nillum 1\n");
}

/* ---- atrium ------------------------------------------------------------------ */

#define AT_X 12.0      /* courtyard half length (x) */
#define AT_Z 6.0       /* arcade front face at z = +-AT_Z */
#define AT_WALL 0.5    /* arcade wall thickness */
#define AT_OUT 9.5     /* outer walls at z = +-AT_OUT */
#define AT_COLS 8      /* columns per arcade */
#define AT_STEP 3.0    /* column spacing */
#define AT_ARCH_R 1.1  /* arch radius */
#define AT_SEG 16      /* arch segments */

static double col_x(int i) { return -0.5 * AT_STEP * (AT_COLS - 1) + AT_STEP * i; }

/* one face (at depth z) of the wall above an arch between x0 and x1:
   the rectangle [x0,x1] x [ys,yt] minus the half disc over (xm, ys) */
static void spandrel_face(gen *g, double x0, double x1, double ys, double yt, double z) {
  double xm = 0.5 * (x0 + x1), r = AT_ARCH_R;
  long tl = vtx(g, x0, yt, z), tr = vtx(g, x1, yt, z), bl = vtx(g, x0, ys, z);
  long br = vtx(g, x1, ys, z), prev = 0;
  int i;
  for (i = 0; i <= AT_SEG; i++) {
    double a = PI * (1.0 - (double)i / AT_SEG);
    long p = vtx(g, xm + r * cos(a), ys + r * sin(a), z);
    if (i == 0) tri(g, bl, p, tl);
    if (i > 0) tri(g, prev, p, i <= AT_SEG / 2 ? tl : tr);
    if (i == AT_SEG / 2) tri(g, tl, p, tr);
    if (i == AT_SEG) tri(g, p, br, tr);
    prev = p;
  }
}

/* underside of an arch: band between the arcs at z0 and z1 */
static void intrados(gen *g, double xm, double ys, double z0, double z1) {
  long first = g->nv + 1;
  int i;
  for (i = 0; i <= AT_SEG; i++) {
    double a = PI * (double)i / AT_SEG;
    vtx(g, xm + AT_ARCH_R * cos(a), ys + AT_ARCH_R * sin(a), z0);
    vtx(g, xm + AT_ARCH_R * cos(a), ys + AT_ARCH_R * sin(a), z1);
  }
  for (i = 0; i < AT_SEG; i++)
    quad(g, first + 2 * i, first + 2 * i + 2, first + 2 * i + 3, first + 2 * i + 1);
}

/* one column: square base, shaft, square capital */
static void column(gen *g, double x, double z, double y0, double y1) {
  use(g, "stone");
  slab(g, x - 0.42, y0, z - 0.42, x + 0.42, y0 + 0.25, z + 0.42);
  column_shaft(g, x, z, y0 + 0.25, y1 - 0.3, 0.3, 32, 18);
  slab(g, x - 0.45, y1 - 0.3, z - 0.45, x + 0.45, y1, z + 0.45);
}

/* one storey of one arcade (side = +1 or -1) from floor y0 */
static void arcade(gen *g, int side, double y0, double spring, double top) {
  double zf = side * AT_Z, zb = side * (AT_Z + AT_WALL), zc = 0.5 * (zf + zb);
  int i;
  for (i = 0; i < AT_COLS; i++) column(g, col_x(i), zc, y0, spring);
  use(g, "arch");
  for (i = 0; i + 1 < AT_COLS; i++) {
    double x0 = col_x(i), x1 = col_x(i + 1);
    spandrel_face(g, x0, x1, spring, top, zf);
    spandrel_face(g, x0, x1, spring, top, zb);
    intrados(g, 0.5 * (x0 + x1), spring, zf, zb);
  }
  use(g, "plaster"); /* piers between the last columns and the end walls */
  slab(g, -AT_X, y0, side > 0 ? zf : zb, col_x(0) - 0.3, top, side > 0 ? zb : zf);
  slab(g, col_x(AT_COLS - 1) + 0.3, y0, side > 0 ? zf : zb, AT_X, top, side > 0 ? zb : zf);
}

/* checker floor of 1 m tiles over the whole plan */
static void floor_tiles(gen *g) {
  int i, j;
  for (i = 0; i < (int)(2 * AT_X); i++)
    for (j = 0; j < (int)(2 * AT_OUT); j++) {
      double x = -AT_X + i, z = -AT_OUT + j, z1 = z + 1.0 > AT_OUT ? AT_OUT : z + 1.0;
      double p[12];
      p[0] = x; p[1] = 0; p[2] = z; p[3] = x + 1; p[4] = 0; p[5] = z;
      p[6] = x + 1; p[7] = 0; p[8] = z1; p[9] = x; p[10] = 0; p[11] = z1;
      use(g, (i + j) & 1 ? "floor_dark" : "floor_light");
      quad_at(g, p);
    }
}

static void atrium(gen *g) {
  int s;
  fprintf(g->f, "# Generated atrium: two storeys of arcades around a courtyard under a\n"
                "# skylight, by scenes/gen_scenes.c. Units: metres, +Y up.\n");
  fprintf(g->f, "# arpr-camera -11.3 1.7 -3.2 6 2.6 1.2 64\nmtllib atrium.mtl\n");
  floor_tiles(g);
  for (s = -1; s <= 1; s += 2) {
    arcade(g, s, 0.0, 3.4, 5.0);
    arcade(g, s, 5.0, 7.9, 9.4);
    use(g, "plaster"); /* gallery floor, roof over the gallery, outer wall */
    slab(g, -AT_X, 4.7, s > 0 ? AT_Z + 0.05 : -AT_OUT, AT_X, 5.0, s > 0 ? AT_OUT : -AT_Z - 0.05);
    slab(g, -AT_X, 9.4, s > 0 ? AT_Z - 0.3 : -AT_OUT - 0.3, AT_X, 9.8, s > 0 ? AT_OUT + 0.3 : -AT_Z + 0.3);
    use(g, "wall");
    slab(g, -AT_X, 0.0, s > 0 ? AT_OUT : -AT_OUT - 0.3, AT_X, 9.4, s > 0 ? AT_OUT + 0.3 : -AT_OUT);
  }
  use(g, "end_wall");
  slab(g, -AT_X - 0.3, 0.0, -AT_OUT - 0.3, -AT_X, 10.6, AT_OUT + 0.3);
  slab(g, AT_X, 0.0, -AT_OUT - 0.3, AT_X + 0.3, 10.6, AT_OUT + 0.3);
  use(g, "gold");
  slab(g, -0.7, 0.0, -0.7, 0.7, 0.9, 0.7);
  use(g, "mirror");
  sphere(g, 0.0, 2.1, 0.0, 1.2, 64, 32);
  use(g, "sky");
  {
    static const double sky[12] = {-AT_X, 10.5, -AT_Z, AT_X, 10.5, -AT_Z,
                                   AT_X, 10.5, AT_Z, -AT_X, 10.5, AT_Z};
    quad_at(g, sky);
  }
}

static void atrium_mtl(FILE *f) {
  fprintf(f, "# Generated atrium materials (gen_scenes.c)\n"
             "newmtl floor_light\nKd 0.78 0.74 0.66\nKs 0.08 0.08 0.08\nNs 120\nillum 2\n\n"
             "newmtl floor_dark\nKd 0.30 0.26 0.24\nKs 0.08 0.08 0.08\nNs 120\nillum 2\n\n"
             "newmtl stone\nKd 0.72 0.69 0.62\nillum 1\n\n"
             "newmtl arch\nKd 0.76 0.70 0.60\nillum 1\n\n"
             "newmtl plaster\nKd 0.80 0.58 0.42\nillum 1\n\n"
             "newmtl wall\nKd 0.70 0.46 0.34\nillum 1\n\n"
             "newmtl end_wall\nKd 0.36 0.46 0.62\nillum 1\n\n"
             "newmtl gold\nKd 0.45 0.33 0.12\nKs 0.5 0.4 0.2\nNs 60\nillum 2\n\n"
             "newmtl mirror\nKd 0 0 0\nKs 0.9 0.9 0.9\nillum 3\n\n"
             "newmtl sky\nKd 0 0 0\nKe 1.7 1.65 1.5\nillum 1\n");
}

/* ---- props for instancing (examples/instances.c) ---------------------------------- */

/* a pot, a stem and 10 leaves of 4x2 quads around it, 1.2 m tall; the
   leaves' material is partly transparent (d): a cut-out for a filter */
static void plant(gen *g) {
  int k, i, j;
  fprintf(g->f, "# potted plant, generated by scenes/gen_scenes.c\nmtllib plant.mtl\n");
  use(g, "pot");
  box(g, 0, 0.2, 0, 0.25, 0.2, 0.25, 0);
  use(g, "stem");
  box(g, 0, 0.75, 0, 0.03, 0.35, 0.03, 0.3);
  use(g, "leaf");
  for (k = 0; k < 10; k++) {
    double a = 2.0 * PI * k / 10, ca = cos(a), sa = sin(a), y0 = 0.55 + 0.06 * k;
    long v[5][3];
    for (i = 0; i < 5; i++)      /* along the leaf */
      for (j = 0; j < 3; j++) {  /* across it */
        double r = 0.04 + 0.12 * i, w = (j - 1) * 0.09 * sin(PI * (i + 0.5) / 5.5), y = y0 + 0.25 * sin(0.5 * i) - 0.02 * i * i;
        v[i][j] = vtx(g, r * ca - w * sa, y, r * sa + w * ca);
      }
    for (i = 0; i < 4; i++)
      for (j = 0; j < 2; j++) quad(g, v[i][j], v[i + 1][j], v[i + 1][j + 1], v[i][j + 1]);
  }
}

static void plant_mtl(FILE *f) {
  fprintf(f, "# plant materials (gen_scenes.c); d: opacity of the leaves\n"
             "newmtl pot\nKd 0.55 0.27 0.16\nillum 1\n\n"
             "newmtl stem\nKd 0.25 0.35 0.12\nillum 1\n\n"
             "newmtl leaf\nKd 0.18 0.55 0.12\nd 0.45\nillum 1\n");
}

static void ball(gen *g) {
  fprintf(g->f, "# unit ball, generated by scenes/gen_scenes.c\nmtllib ball.mtl\n");
  use(g, "ball");
  sphere(g, 0, 0, 0, 1.0, 32, 16);
}

static void ball_mtl(FILE *f) { fprintf(f, "# ball material (gen_scenes.c)\nnewmtl ball\nKd 0.75 0.2 0.15\nillum 1\n"); }

/* ---- files ---------------------------------------------------------------------- */

static int write_scene(const char *dir, const char *name, void (*obj)(gen *), void (*mtl)(FILE *)) {
  char path[4096];
  gen g;
  FILE *f;
  snprintf(path, sizeof path, "%s/%s.mtl", dir, name);
  if (!(f = fopen(path, "w"))) { perror(path); return 1; }
  mtl(f);
  if (fclose(f)) { perror(path); return 1; }
  snprintf(path, sizeof path, "%s/%s.obj", dir, name);
  memset(&g, 0, sizeof g);
  if (!(g.f = fopen(path, "w"))) { perror(path); return 1; }
  obj(&g);
  if (ferror(g.f) | fclose(g.f)) { perror(path); return 1; }
  printf("%s: %ld vertices, %ld triangles\n", path, g.nv, g.ntri);
  return 0;
}

int main(int argc, char **argv) {
  const char *dir = argc > 1 ? argv[1] : "scenes";
  if (argc > 2 || (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0))) {
    fprintf(argc > 2 ? stderr : stdout, "usage: gen_scenes [DIR]\n  writes cornell, atrium, plant and ball (.obj/.mtl) into DIR (default scenes)\n");
    return argc > 2 ? 2 : 0;
  }
  if (write_scene(dir, "cornell", cornell, cornell_mtl)) return 1;
  if (write_scene(dir, "atrium", atrium, atrium_mtl)) return 1;
  if (write_scene(dir, "plant", plant, plant_mtl)) return 1;
  if (write_scene(dir, "ball", ball, ball_mtl)) return 1;
  return 0;
}
