/* tests/compile/examples_cpp.c - the example headers (OBJ loader, PNG
   writer, workloads) with the implementation, compiled as C++ by run.sh
   (users copy them into C++ code). */
#define ARPR_IMPLEMENTATION
#include "arpr.h"
#include "obj.h"
#include "png.h"
#include "workloads.h"
int main(void) {
  obj_mesh m;
  char err[128];
  static const char text[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  int rc = obj_parse("inline.obj", text, sizeof text - 1, &m, err, sizeof err);
  if (rc == 0) obj_free(&m);
  return rc == 0 ? 0 : 1;
}
