#include "util.h"
int digest_write(const char *path) { (void)path; return 0; }
