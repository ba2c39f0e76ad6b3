/* tests/harness.h - minimal libc test harness for arpr.
   CHECK(c) / CHECKF(c, fmt, ...) count a failure with file:line; a test is a
   void function listed in tests/list.h; tests/main.c runs them. */
#ifndef TEST_HARNESS_H
#define TEST_HARNESS_H
#include <stdio.h>
extern int t_failures;     /* failed checks in the running test */
extern double t_scale;     /* multiplies random test sizes (--scale) */
extern int t_big;          /* run the largest inputs (--big) */
extern int t_skipped;      /* set by SKIP: the test is not counted */
#define SKIP(why) do { t_skipped = 1; printf("  skipped: %s\n", why); return; } while (0)
#define CHECKF(cond, ...)                                                      \
  do { if (!(cond)) { if (++t_failures <= 25) {                                \
    printf("%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);           \
    printf(__VA_ARGS__); printf("\n"); } } } while (0)
#define CHECK(cond) CHECKF(cond, "%s", "")
typedef struct test_case { const char *name; void (*fn)(void); } test_case;
#define TEST_DECLARE(name) void name(void);
#define TEST_ENTRY(name) { #name, name },
#include "list.h"
TESTS(TEST_DECLARE)
#endif
