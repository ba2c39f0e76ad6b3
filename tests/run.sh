#!/bin/sh
# tests/run.sh - the whole arpr test suite ("make test").
#
# Builds the test runner (tests/*.c) in several configurations and runs it:
#   a  gcc -O2, SSE back end (default)           + the 1M-triangle test (--big)
#   b  gcc -O2 -DARPR_NO_SIMD (scalar back end)
#   c  gcc -O1 -g ASan+UBSan, -fno-sanitize-recover=all (smaller random sizes)
#   d  clang -O3 -mavx2 -mfma -ffp-contract=fast (when clang exists)
#   e  gcc -O2 -DARPR_STATS (counters compiled in)
#   f  gcc -O2 -mavx512f -mfma (AVX-512 back end, 16 lanes; skipped without it)
#   (d selects the AVX2 back end, 8 lanes)
# plus the counter tests in a 16-lane ARPR_STATS runner (stats16_counters;
# config e has 4 lanes), compile checks of arpr.h (C99 with gcc and clang, C++11 with g++ and
# clang++, all -Wall -Wextra -Wpedantic -Werror; two ARPR_STATIC TUs linked
# together; arpr.h included twice; ARPR_MALLOC/ARPR_FREE), the mutant list's
# patterns (tests/mutate/mutate.sh --check: each still matches once), a cross-config
# digest (every configuration computes the same bits), and end-to-end checks
# of build/pathtrace (malformed OBJ error; byte-identical PNGs across modes
# and thread counts). Every runner test and every check counts once in the
# final line "N passed, N failed"; the exit status is 1 when any failed.
#
# Environment: TEST_CONFIGS="a b c d e" to choose configurations,
# TEST_SCALE_ASAN (default 0.3) for the sanitizer run's random sizes.

cd "$(dirname "$0")/.." || exit 1
# a private work directory (two "make test" at once must not share logs);
# it becomes build/test when the run ends
T=build/test.$$
R=$T/results
rm -rf "$T"
mkdir -p "$T" "$R"
CONFIGS=${TEST_CONFIGS:-"a b c d e f"}
WARN="-Wall -Wextra -Wpedantic -Werror"
LIBS="-lm -lpthread"
have() { command -v "$1" >/dev/null 2>&1; }
START=$(date +%s)

# result NAME STATUS [LOGFILE]: records one check (0 = pass)
result() {
  if [ "$2" -eq 0 ]; then
    echo pass > "$R/$1"
    echo "ok   $1"
  else
    echo fail > "$R/$1"
    echo "FAIL $1"
    if [ -n "$3" ] && [ -f "$3" ]; then sed -n '1,40p' "$3" | sed 's/^/    | /'; fi
  fi
}

# check NAME CMD...: runs CMD (output to a log) and records it
check() {
  name=$1
  shift
  log="$T/check_$name.log"
  "$@" > "$log" 2>&1
  result "$name" $? "$log"
}

# ---- compile checks ---------------------------------------------------------
compile_run() { # compiler flags... -- sources... ; builds and runs $T/cc_bin_$$
  out="$T/cc_$(echo "$*" | cksum | cut -d' ' -f1)"
  cc=$1
  shift
  flags=""
  while [ "$1" != "--" ]; do flags="$flags $1"; shift; done
  shift
  # shellcheck disable=SC2086
  $cc $flags -I. -o "$out" "$@" $LIBS && "$out"
}

compile_checks() {
  check compile_gcc_c99 compile_run gcc -std=c99 $WARN -O2 -- tests/compile/impl.c
  check compile_gcc_c99_no_simd compile_run gcc -std=c99 $WARN -O2 -DARPR_NO_SIMD -- tests/compile/impl.c
  check compile_gcc_c99_stats compile_run gcc -std=c99 $WARN -O2 -DARPR_STATS -- tests/compile/impl.c
  check compile_gcc_c99_no_threads compile_run gcc -std=c99 $WARN -O2 -DARPR_NO_THREADS -- tests/compile/impl.c
  check packet_max_16 compile_run gcc -std=c99 $WARN -O2 -DARPR_PACKET_MAX=16 -- tests/compile/packet16.c
  check compile_gpp_cxx11 compile_run g++ -x c++ -std=c++11 $WARN -O2 -- tests/compile/impl.c
  check compile_examples_gpp_cxx11 compile_run g++ -x c++ -std=c++11 $WARN -O1 -Iexamples -- tests/compile/examples_cpp.c
  check compile_instances_gpp_cxx11 g++ -x c++ -std=c++11 $WARN -fsyntax-only -I. -Iexamples examples/instances.c
  check compile_static_two_tus compile_run gcc -std=c99 $WARN -O2 -- tests/compile/static_a.c tests/compile/static_b.c tests/compile/static_main.c
  check compile_static_two_tus_link compile_run gcc -std=c99 -w -O2 -- tests/compile/static_a.c tests/compile/static_b.c tests/compile/static_main.c
  check compile_included_twice compile_run gcc -std=c99 $WARN -O2 -- tests/compile/twice.c
  check compile_malloc_macros compile_run gcc -std=c99 $WARN -O2 -- tests/compile/malloc_macros.c
  # every mutant of "make mutate" still finds its line exactly once (a refactor that moves one breaks it)
  check mutants_list env MUTATE_OUT="$T/mutate" sh tests/mutate/mutate.sh --check
  if have clang; then
    check compile_clang_c99 compile_run clang -std=c99 $WARN -O2 -- tests/compile/impl.c
    check compile_clang_c99_avx2 compile_run clang -std=c99 $WARN -O2 -mavx2 -mfma -ffp-contract=fast -- tests/compile/impl.c
  else
    result compile_clang_c99 1
    echo "    | clang not found"
  fi
  if have clang++; then
    check compile_clangpp_cxx11 compile_run clang++ -x c++ -std=c++11 $WARN -O2 -- tests/compile/impl.c
  else
    result compile_clangpp_cxx11 1
    echo "    | clang++ not found"
  fi
}

# the counter tests with 16 lanes (config e has 4): AUTO's tiles and the
# counters of every mode, in a runner built with -DARPR_STATS -mavx512f
# (passes with a note on a CPU without AVX-512)
stats16_run() {
  if ! grep -q avx512f /proc/cpuinfo 2>/dev/null; then echo "no AVX-512 on this CPU: not run"; return 0; fi
  gcc -std=c99 -O2 -g -DARPR_STATS -mavx512f -mfma -Wall -Wextra -I. -Iexamples -o "$T/runner_stats16" tests/*.c $LIBS ||
    return 1
  # shellcheck disable=SC2046
  "$T/runner_stats16" test_stream_auto_rule $(sed -n 's/^void \(test_counters[a-z0-9_]*\)(void).*/\1/p' tests/test_counters.c) |
    tee "$T/stats16.out" | tail -n 3
  grep -q '^runner: [1-9][0-9]* passed, 0 failed' "$T/stats16.out"
}

# ---- runner configurations --------------------------------------------------
. tests/configs.sh # cfg_cc, cfg_flags
cfg_args() {
  case $1 in
  a) echo "--big" ;;
  c) echo "--scale ${TEST_SCALE_ASAN:-0.3}" ;;
  *) echo "" ;;
  esac
}

run_config() {
  c=$1
  bin="$T/runner_$c"
  log="$T/runner_$c.log"
  cc=$(cfg_cc "$c")
  if ! have "$cc"; then
    echo "runner: 0 passed, 1 failed, 0 skipped ($cc not found)" > "$log"
    return
  fi
  if [ "$c" = d ] && ! grep -q avx2 /proc/cpuinfo 2>/dev/null; then
    echo "runner: 0 passed, 1 failed, 0 skipped (no AVX2 on this CPU)" > "$log"
    return
  fi
  if [ "$c" = f ] && ! grep -q avx512f /proc/cpuinfo 2>/dev/null; then
    echo "runner: 0 passed, 0 failed, 1 skipped (no AVX-512 on this CPU)" > "$log"
    return
  fi
  # shellcheck disable=SC2046
  if ! $cc $(cfg_flags "$c") -Wall -Wextra -I. -Iexamples -o "$bin" tests/*.c $LIBS > "$T/build_$c.log" 2>&1; then
    { cat "$T/build_$c.log"; echo "runner: 0 passed, 1 failed, 0 skipped (build failed)"; } > "$log"
    return
  fi
  t0=$(date +%s)
  # shellcheck disable=SC2046
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
    "$bin" $(cfg_args "$c") > "$log" 2>&1 < /dev/null
  echo "config $c: $(($(date +%s) - t0))s" >> "$log"
  ASAN_OPTIONS=detect_leaks=1 "$bin" --digest "$T/digest_$c" >> "$log" 2>&1 < /dev/null ||
    echo "digest failed" > "$T/digest_$c"
}

# ---- end to end: build/pathtrace --------------------------------------------
pathtrace_bad_obj() {
  printf 'v 0 0 0\nv 1 0 0\nf 1 2 7\n' > "$T/bad.obj"
  build/pathtrace "$T/bad.obj" --out "$T/bad.png" --res 8x8 --spp 1 > "$T/bad.out" 2>&1 < /dev/null
  rc=$?
  cat "$T/bad.out"
  [ "$rc" -ne 0 ] || { echo "exit status 0"; return 1; }
  [ "$(wc -l < "$T/bad.out")" -eq 1 ] || { echo "not exactly one line"; return 1; }
  grep -q "$T/bad.obj:3:" "$T/bad.out" || { echo "does not name $T/bad.obj:3:"; return 1; }
  printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1 1 nan\n' > "$T/bad2.obj"
  build/pathtrace "$T/bad2.obj" --out "$T/bad.png" --res 8x8 --spp 1 > "$T/bad.out" 2>&1 < /dev/null
  rc=$?
  cat "$T/bad.out"
  [ "$rc" -ne 0 ] && [ "$(wc -l < "$T/bad.out")" -eq 1 ] && grep -q "$T/bad2.obj:5:" "$T/bad.out"
}

pathtrace_cli() { # issue 8.7: an unknown last option is named; no carriage returns off a terminal
  build/pathtrace scenes/cornell.obj --res 8x8 --out "$T/cli.png" --bogus > "$T/cli.out" 2>&1 < /dev/null
  rc=$?
  cat "$T/cli.out"
  [ "$rc" -eq 2 ] && grep -q "unknown option --bogus" "$T/cli.out" || { echo "--bogus not named"; return 1; }
  build/pathtrace scenes/cornell.obj --res 8x8 --out "$T/cli.png" --spp > "$T/cli.out" 2>&1 < /dev/null
  rc=$?
  [ "$rc" -eq 2 ] && grep -q -- "--spp needs a value" "$T/cli.out" || { echo "--spp without value"; cat "$T/cli.out"; return 1; }
  # a camera that cannot see (found from outside: black images reported as a success): named, exit 2, no PNG
  for cam in 0,0,0,0,0,0,45 0,0,0,0,0,1,0 0,0,0,0,0,1,180; do
    rm -f "$T/cam.png"
    build/pathtrace scenes/cornell.obj --res 8x8 --out "$T/cam.png" --camera $cam > "$T/cli.out" 2>&1 < /dev/null
    rc=$?
    [ "$rc" -eq 2 ] && grep -q -- "--camera $cam: " "$T/cli.out" && [ ! -e "$T/cam.png" ] ||
      { echo "--camera $cam: rc $rc"; cat "$T/cli.out"; return 1; }
  done
  # an emission that overflows the image: an error, no PNG, no JSON with inf
  printf 'newmtl hot\nKe 3e38 3e38 3e38\nKd 0.5 0.5 0.5\n' > "$T/hot.mtl"
  printf 'mtllib hot.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nv -9 -9 -5\nv 9 -9 -5\nv 0 9 -5\nusemtl hot\nf 1 2 3\nf 4 5 6\n' > "$T/hot.obj"
  rm -f "$T/hot.png"
  build/pathtrace "$T/hot.obj" --res 8x8 --spp 2 --out "$T/hot.png" > "$T/cli.out" 2>&1 < /dev/null
  rc=$?
  [ "$rc" -ne 0 ] && ! grep -q '"mean":inf' "$T/cli.out" && [ ! -e "$T/hot.png" ] ||
    { echo "overflowing emission: rc $rc"; cat "$T/cli.out"; return 1; }
  # long enough (over a second) for progress lines, written to a file
  build/pathtrace scenes/atrium.obj --res 640x480 --spp 2 --threads 1 --out "$T/cli.png" > "$T/cli.out" 2> "$T/cli.err" < /dev/null || return 1
  grep -q "pathtrace: .*%" "$T/cli.err" || { echo "no progress lines (render too fast?)"; cat "$T/cli.err"; return 1; }
  if od -c "$T/cli.err" | grep -q '\\r'; then echo "carriage returns in a log"; return 1; fi
  return 0
}

pathtrace_missing_file() {
  build/pathtrace "$T/does-not-exist.obj" --out "$T/bad.png" > "$T/missing.out" 2>&1 < /dev/null
  rc=$?
  cat "$T/missing.out"
  [ "$rc" -ne 0 ] && [ "$(wc -l < "$T/missing.out")" -eq 1 ] && grep -q "does-not-exist.obj" "$T/missing.out"
}

instances_golden() { # build/instances: every mode, threads 1 and 2, the same PNGs; the frames differ
  first=""
  status=0
  for mode in single simd packet adaptive exact auto; do
    for th in 1 2; do
      out="$T/inst_${mode}_$th"
      rm -f "${out}_00.png" "${out}_01.png"
      if ! build/instances --frames 2 --res 64x48 --mode "$mode" --threads "$th" --out "$out" \
        > "$T/inst.out" 2> "$T/inst.err" < /dev/null; then
        echo "$mode threads $th: exit status $?"; cat "$T/inst.err"; status=1; continue
      fi
      if [ "$(grep -c '^frame [01]: refit' "$T/inst.out")" -ne 2 ]; then echo "$mode threads $th: output"; cat "$T/inst.out"; status=1; fi
      if [ -z "$first" ]; then
        first=$out
        if cmp -s "${out}_00.png" "${out}_01.png"; then echo "frames 0 and 1 are the same picture: nothing moved"; status=1; fi
      else
        for f in 00 01; do
          cmp "${first}_$f.png" "${out}_$f.png" || { echo "${out}_$f.png differs from ${first}_$f.png"; status=1; }
        done
      fi
    done
  done
  return $status
}

pathtrace_golden() { # scene res extra...: all six modes, threads 1 and 2, byte-identical PNGs
  scene=$1
  res=$2
  shift 2
  base=$(basename "$scene" .obj)
  first=""
  status=0
  for mode in single simd packet adaptive exact auto; do
    for th in 1 2; do
      png="$T/${base}_${mode}_$th.png"
      rm -f "$png"
      if ! build/pathtrace "$scene" --out "$png" --res "$res" --mode "$mode" --threads "$th" "$@" \
        > "$T/pt.out" 2> "$T/pt.err" < /dev/null; then
        echo "$mode threads $th: exit status $?"; cat "$T/pt.err"; status=1; continue
      fi
      if [ "$(wc -l < "$T/pt.out")" -ne 1 ] || ! grep -q '^{.*}$' "$T/pt.out"; then
        echo "$mode threads $th: stdout is not one JSON line:"; cat "$T/pt.out"; status=1
      fi
      if [ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" != 89504e470d0a1a0a ]; then
        echo "$png is not a PNG"; status=1; continue
      fi
      if [ -z "$first" ]; then first=$png
      elif ! cmp "$first" "$png"; then echo "$png differs from $first"; status=1
      fi
    done
  done
  return $status
}

digest_check() {
  ref=""
  status=0
  for c in $CONFIGS; do
    [ -f "$T/digest_$c" ] || continue
    echo "config $c: $(cat "$T/digest_$c")"
    if [ -z "$ref" ]; then ref=$c
    elif ! cmp -s "$T/digest_$ref" "$T/digest_$c"; then echo "config $c differs from config $ref"; status=1
    fi
  done
  [ -n "$ref" ] || { echo "no digests"; return 1; }
  return $status
}

# ---- schedule on two cores ----------------------------------------------------
echo "== compile checks, runner builds and runs (2 jobs)"
(
  compile_checks > "$T/group1.log" 2>&1
  check stats16_counters stats16_run >> "$T/group1.log" 2>&1
  for c in c; do case " $CONFIGS " in *" $c "*) run_config "$c" ;; esac; done
) &
PID1=$!
(
  for c in a b d e f; do case " $CONFIGS " in *" $c "*) run_config "$c" ;; esac; done
  make -s build/pathtrace > "$T/pathtrace_build.log" 2>&1
) &
PID2=$!
wait $PID1
wait $PID2
cat "$T/group1.log"

RPASS=0
RFAIL=0
for c in $CONFIGS; do
  log="$T/runner_$c.log"
  echo "== config $c: $(cfg_cc "$c") $(cfg_flags "$c") $(cfg_args "$c")"
  grep -v '^ok  \|^skip\|^  skipped' "$log" | grep -v '^runner: ' | sed -n '1,300p'
  line=$(grep '^runner: [0-9]* passed, [0-9]* failed' "$log" | tail -n 1)
  if [ -z "$line" ]; then
    echo "   runner crashed or was killed (no summary line); counted as 1 failure"
    RFAIL=$((RFAIL + 1))
    continue
  fi
  p=$(echo "$line" | sed 's/^runner: \([0-9]*\) passed, \([0-9]*\) failed.*/\1/')
  f=$(echo "$line" | sed 's/^runner: \([0-9]*\) passed, \([0-9]*\) failed.*/\2/')
  echo "   config $c: $line"
  RPASS=$((RPASS + p))
  RFAIL=$((RFAIL + f))
done

echo "== cross-configuration digest"
check digest_all_configs_equal digest_check
sed 's/^/    /' "$T/check_digest_all_configs_equal.log"

echo "== end to end: build/pathtrace"
if [ -x build/pathtrace ]; then
  check pathtrace_malformed_obj pathtrace_bad_obj
  check pathtrace_missing_file pathtrace_missing_file
  check pathtrace_cli pathtrace_cli
  check pathtrace_cornell_identical pathtrace_golden scenes/cornell.obj 64x64 --spp 2 --workload diffuse --bounces 2
  check pathtrace_atrium_identical pathtrace_golden scenes/atrium.obj 48x32 --spp 1 --workload material --bounces 2
  if make -s build/instances > "$T/instances_build.log" 2>&1; then
    check instances_identical instances_golden
  else
    result instances_build 1 "$T/instances_build.log"
  fi
else
  result pathtrace_build 1 "$T/pathtrace_build.log"
fi

CPASS=$(grep -l '^pass$' "$R"/* 2>/dev/null | wc -l)
CFAIL=$(grep -l '^fail$' "$R"/* 2>/dev/null | wc -l)
echo "== runner tests: $RPASS passed, $RFAIL failed; checks: $CPASS passed, $CFAIL failed; $(($(date +%s) - START))s"
PASS=$((RPASS + CPASS))
FAIL=$((RFAIL + CFAIL))
rm -rf build/test
mv "$T" build/test 2>/dev/null || true
echo "(logs in build/test)"
echo "$PASS passed, $FAIL failed"
[ "$FAIL" -eq 0 ]
