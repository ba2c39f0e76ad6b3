/* tests/main.c - the test runner: runs every test of tests/list.h (or those
   whose name contains an argument), each in its own process where fork()
   exists so that a crash fails one test, not the run.
     runner [--scale X] [--big] [--nofork] [--stop] [--digest FILE] [--list] [names]
   --stop ends the run at the first failed test (tests/mutate/mutate.sh).
   Prints one line per test and "runner: N passed, N failed, N skipped";
   exit status 1 when any test failed. */
#define _POSIX_C_SOURCE 200809L
#include "harness.h"
#include <stdlib.h>
#include <string.h>
#include <time.h>
#if defined(__unix__) || defined(__APPLE__)
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#define RUNNER_FORK 1
#else
#define RUNNER_FORK 0
#endif

int t_failures;
double t_scale = 1.0;
int t_big;
int t_skipped;

int digest_write(const char *path); /* test_digest.c */

static const test_case all_tests[] = { TESTS(TEST_ENTRY) { NULL, NULL } };

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* 0 passed, 1 failed, 2 skipped */
static int run_inline(const test_case *tc) {
  t_failures = 0;
  t_skipped = 0;
  tc->fn();
  if (t_failures > 25) printf("  (%d failed checks in all)\n", t_failures);
  fflush(stdout);
  return t_failures ? 1 : t_skipped ? 2 : 0;
}

/* 0 passed, 1 failed, 2 skipped */
static int run_one(const test_case *tc, int fork_it) {
#if RUNNER_FORK
  if (fork_it) {
    int st = 0;
    pid_t pid;
    fflush(stdout);
    pid = fork();
    if (pid == 0) exit(run_inline(tc));
    if (pid < 0 || waitpid(pid, &st, 0) != pid) return run_inline(tc);
    if (WIFSIGNALED(st)) printf("  %s: crashed with signal %d\n", tc->name, WTERMSIG(st));
    if (WIFEXITED(st) && (WEXITSTATUS(st) == 0 || WEXITSTATUS(st) == 2)) return WEXITSTATUS(st);
    return 1;
  }
#endif
  (void)fork_it;
  return run_inline(tc);
}

static int selected(const char *name, int argc, char **argv, int first) {
  int i, any = 0;
  for (i = first; i < argc; i++) {
    if (argv[i][0] == '-') continue;
    any = 1;
    if (strstr(name, argv[i])) return 1;
  }
  return !any;
}

int main(int argc, char **argv) {
  int i, passed = 0, failed = 0, skipped = 0, fork_it = RUNNER_FORK, stop = 0;
  setvbuf(stdout, NULL, _IOLBF, 0);
  for (i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--scale") && i + 1 < argc) { t_scale = atof(argv[i + 1]); argv[++i] = (char *)"-"; }
    else if (!strcmp(argv[i], "--big")) t_big = 1;
    else if (!strcmp(argv[i], "--nofork")) fork_it = 0;
    else if (!strcmp(argv[i], "--stop")) stop = 1;
    else if (!strcmp(argv[i], "--digest") && i + 1 < argc) return digest_write(argv[i + 1]) ? 1 : 0;
    else if (!strcmp(argv[i], "--list")) {
      for (i = 0; all_tests[i].name; i++) printf("%s\n", all_tests[i].name);
      return 0;
    }
  }
  for (i = 0; all_tests[i].name; i++) {
    double t0;
    int bad;
    if (!selected(all_tests[i].name, argc, argv, 1)) continue;
    t0 = now();
    bad = run_one(&all_tests[i], fork_it);
    printf("%s %s (%.2fs)\n", bad == 1 ? "FAIL" : bad ? "skip" : "ok  ", all_tests[i].name, now() - t0);
    if (bad == 1) failed++; else if (bad) skipped++; else passed++;
    if (bad == 1 && stop) break;
  }
  printf("runner: %d passed, %d failed, %d skipped\n", passed, failed, skipped);
  return failed ? 1 : 0;
}
