#!/bin/sh
# tests/mutate/mutate.sh - mutation testing of arpr.h ("make mutate"; not part
# of "make test" or CI).
#
#   sh tests/mutate/mutate.sh [--all-tests] [--jobs N] [--only ID] [--check] [LIST]
#   (--check: only validate the list)
#
# Applies each one-line mutant of LIST (default tests/mutate/mutants.txt) to a
# copy of arpr.h (build/mutate/m/NNN/arpr.h, found first through -I; the real
# arpr.h is never written), builds the test runner of the mutant's
# configuration (a-f, the flags of tests/run.sh), runs it (only the tests named
# by the mutant's "tests:" line unless --all-tests) with --stop, and counts the
# mutant killed when the runner fails, crashes or times out. Prints one line
# per mutant, the kill rate and the survivors with the reason each is
# equivalent. Exit status 1 when the list is malformed, a pattern does not
# occur exactly once, the unmutated runner fails, a survivor has no "equiv:"
# reason, or a mutant marked equivalent is killed (its reason is wrong).
#
# LIST format: records separated by blank lines or "#" comments, keys:
#   id: NAME            starts a record
#   config: a|b|c|d|e|f the runner configuration (e = ARPR_STATS, f = AVX-512)
#   tests: N1 N2 ...    optional: runner name filters (default: every test)
#   find: TEXT          exact text of arpr.h; find+: TEXT adds a line to it
#                       (context to make the pattern unique)
#   repl: TEXT          its replacement; repl+: TEXT adds a line
#   equiv: REASON       only for mutants known to change no answer, counter
#                       or tree: why
# find and repl must have the same number of lines and differ in exactly one
# (one-line mutants), and the text must lie in the implementation section
# (the runner's other objects are built once per configuration from the real
# arpr.h: only the header part of it reaches them).
#
# Environment: MUTATE_TIMEOUT (seconds per mutant run, default 300),
# MUTATE_OUT (work directory, default build/mutate).

cd "$(dirname "$0")/../.." || exit 1
ALL_TESTS=0
CHECK_ONLY=0
JOBS=2
ONLY=""
LIST=tests/mutate/mutants.txt
while [ $# -gt 0 ]; do
  case $1 in
  --all-tests) ALL_TESTS=1 ;;
  --jobs) JOBS=$2; shift ;;
  --only) ONLY=$2; shift ;;
  --check) CHECK_ONLY=1 ;;
  -*) echo "mutate: unknown option $1" >&2; exit 2 ;;
  *) LIST=$1 ;;
  esac
  shift
done
[ -f "$LIST" ] || { echo "mutate: no list $LIST" >&2; exit 2; }
OUT=${MUTATE_OUT:-build/mutate}
TIMEOUT=${MUTATE_TIMEOUT:-300}
LIBS="-lm -lpthread"
START=$(date +%s)
rm -rf "$OUT"
mkdir -p "$OUT/m"

. tests/configs.sh # cfg_cc, cfg_flags: the configurations of tests/run.sh
cfg_args() { case $1 in c) echo "--scale 0.3" ;; *) echo "" ;; esac; }

# ---- parse the list into build/mutate/m/NNN/{id,config,tests,find,repl,equiv}
if ! awk -v out="$OUT/m" '
  function flush() {
    if (id == "") return
    n++
    d = sprintf("%s/%03d", out, n)
    system("mkdir -p " d)
    printf "%s", id > (d "/id"); close(d "/id")
    printf "%s", cfg > (d "/config"); close(d "/config")
    printf "%s", tests > (d "/tests"); close(d "/tests")
    printf "%s", find > (d "/find"); close(d "/find")
    printf "%s", repl > (d "/repl"); close(d "/repl")
    printf "%s", equiv > (d "/equiv"); close(d "/equiv")
    if (cfg == "" || find == "" || !hasrepl) { printf "mutate: %s: needs config, find and repl\n", id > "/dev/stderr"; bad = 1 }
    id = ""
  }
  function val(s) { sub(/^[a-z+]*: ?/, "", s); return s }
  /^id: / { flush(); id = val($0); cfg = tests = find = repl = equiv = ""; hasrepl = 0; next }
  /^config: / { cfg = val($0); next }
  /^tests: / { tests = val($0); next }
  /^find: / { find = val($0); next }
  /^find\+: / { find = find "\n" val($0); next }
  /^repl: / { repl = val($0); hasrepl = 1; next }
  /^repl\+: / { repl = repl "\n" val($0); next }
  /^equiv: / { equiv = val($0); next }
  /^#/ || /^[ \t]*$/ { next }
  { printf "mutate: %s:%d: cannot parse: %s\n", FILENAME, FNR, $0 > "/dev/stderr"; bad = 1 }
  END { flush(); exit bad }' "$LIST"; then
  echo "mutate: malformed list $LIST" >&2
  exit 1
fi

# ---- apply: writes DIR/arpr.h, or says why the mutant is malformed
apply() { # dir
  FIND=$(cat "$1/find") REPL=$(cat "$1/repl") awk -v dst="$1/arpr.h" '
    { src = src $0 "\n" }
    END {
      f = ENVIRON["FIND"]; r = ENVIRON["REPL"]
      impl = index(src, "#ifdef ARPR_IMPLEMENTATION")
      count = 0; pos = 0; rest = src; off = 0
      while ((k = index(rest, f)) > 0) { count++; if (!pos) pos = off + k; off += k; rest = substr(rest, k + 1) }
      if (count != 1) { printf "pattern occurs %d times (must be exactly once)\n", count; exit 1 }
      if (pos < impl) { print "pattern lies before the implementation section"; exit 1 }
      nf = split(f, fl, "\n"); nr = split(r, rl, "\n"); diff = 0
      if (nf != nr) { print "find and repl have different line counts"; exit 1 }
      for (i = 1; i <= nf; i++) if (fl[i] != rl[i]) diff++
      if (diff != 1) { printf "find and repl differ in %d lines (must be 1)\n", diff; exit 1 }
      printf "%s", substr(src, 1, pos - 1) r substr(src, pos + length(f)) > dst
    }' arpr.h
}

N=0
BAD=0
for d in "$OUT"/m/*; do
  [ -d "$d" ] || continue
  id=$(cat "$d/id")
  if [ -n "$ONLY" ] && [ "$id" != "$ONLY" ]; then rm -rf "$d"; continue; fi
  N=$((N + 1))
  if ! cfg_flags "$(cat "$d/config")" > /dev/null; then echo "mutate: $id: unknown config $(cat "$d/config")"; BAD=1; continue; fi
  if ! msg=$(apply "$d"); then echo "mutate: $id: $msg"; BAD=1; fi
  if [ "$ALL_TESTS" = 1 ]; then : > "$d/tests"; fi
done
[ "$BAD" = 0 ] || { echo "mutate: FAILED: malformed mutants in $LIST"; exit 1; }
[ "$N" -gt 0 ] || { echo "mutate: no mutants"; exit 1; }
if [ "$CHECK_ONLY" = 1 ]; then echo "mutate: $LIST: $N mutants, every pattern matches exactly once"; exit 0; fi

IMPL=$(grep -l '^#define ARPR_IMPLEMENTATION' tests/*.c)
OTHER=""
for f in tests/*.c; do
  case " $(echo $IMPL) " in *" $f "*) ;; *) OTHER="$OTHER $f" ;; esac
done

# ---- per configuration: the objects that do not expand the implementation
CONFIGS=$(cat "$OUT"/m/*/config | fold -w1 | sort -u)
for c in $CONFIGS; do
  if [ "$c" = f ] && ! grep -q avx512f /proc/cpuinfo 2>/dev/null; then
    echo "mutate: config f needs AVX-512, which this CPU lacks"; exit 1
  fi
  mkdir -p "$OUT/obj_$c"
  for f in $OTHER; do
    # shellcheck disable=SC2046
    $(cfg_cc "$c") $(cfg_flags "$c") -w -I. -Iexamples -c -o "$OUT/obj_$c/$(basename "$f" .c).o" "$f" ||
      { echo "mutate: cannot build $f for config $c"; exit 1; }
  done
done

build_runner() { # config include-dir out
  for f in $IMPL; do
    # shellcheck disable=SC2046
    $(cfg_cc "$1") $(cfg_flags "$1") -w -I"$2" -I. -Iexamples -c -o "$3.$(basename "$f" .c).o" "$f" || return 1
  done
  # shellcheck disable=SC2046
  $(cfg_cc "$1") $(cfg_flags "$1") -o "$3" "$OUT/obj_$1"/*.o "$3".*.o $LIBS
}
run_runner() { # bin config tests log
  # shellcheck disable=SC2046,SC2086
  ASAN_OPTIONS=detect_leaks=1 timeout "$TIMEOUT" "$1" --stop $(cfg_args "$2") $3 > "$4" 2>&1 < /dev/null
}

# ---- the unmutated runners must pass what each mutant runs
mkdir -p "$OUT/base"
for d in "$OUT"/m/*; do
  c=$(cat "$d/config"); t=$(cat "$d/tests")
  key=$(echo "$c $t" | cksum | cut -d' ' -f1)
  [ -f "$OUT/base/$key.ok" ] && continue
  [ -x "$OUT/base/runner_$c" ] || build_runner "$c" . "$OUT/base/runner_$c" > "$OUT/base/build_$c.log" 2>&1 ||
    { cat "$OUT/base/build_$c.log"; echo "mutate: the unmutated runner of config $c does not build"; exit 1; }
  if ! run_runner "$OUT/base/runner_$c" "$c" "$t" "$OUT/base/$key.log"; then
    grep -v '^ok\|^skip' "$OUT/base/$key.log" | head -40
    echo "mutate: FAILED: the unmutated runner of config $c fails on: ${t:-every test}"; exit 1
  fi
  echo "$c $t" > "$OUT/base/$key.ok"
done

# ---- the mutants, JOBS at a time
worker() { # index
  i=0
  for d in "$OUT"/m/*; do
    i=$((i + 1))
    [ $((i % JOBS)) -eq "$1" ] || continue
    c=$(cat "$d/config")
    t0=$(date +%s)
    if ! build_runner "$c" "$d" "$d/runner" > "$d/build.log" 2>&1; then
      echo "nobuild" > "$d/result"
    elif run_runner "$d/runner" "$c" "$(cat "$d/tests")" "$d/run.log"; then
      echo "survived" > "$d/result"
    else
      rc=$?
      if [ "$rc" -eq 124 ]; then echo "killed timeout" > "$d/result"
      else echo "killed $(grep -m1 '^FAIL' "$d/run.log" | awk '{print $2}')$(grep -m1 'crashed' "$d/run.log" | sed 's/^ */ /')" > "$d/result"
      fi
    fi
    echo "$(($(date +%s) - t0))" > "$d/seconds"
    rm -f "$d/runner" "$d"/runner.*.o
    printf '%-9s %-38s config %s %4ss  %s\n' "$(cut -d' ' -f1 < "$d/result")" "$(cat "$d/id")" "$c" \
      "$(cat "$d/seconds")" "$(cut -s -d' ' -f2- < "$d/result")"
  done
}
j=0
PIDS=""
while [ $j -lt "$JOBS" ]; do worker $j & PIDS="$PIDS $!"; j=$((j + 1)); done
for p in $PIDS; do wait "$p"; done

# ---- summary
KILLED=0; SURV=0; NOBUILD=0; STATUS=0
echo "== survivors"
for d in "$OUT"/m/*; do
  r=$(cut -d' ' -f1 < "$d/result"); id=$(cat "$d/id"); eq=$(cat "$d/equiv")
  case $r in
  killed) KILLED=$((KILLED + 1))
    if [ -n "$eq" ]; then echo "   $id is marked equivalent but was killed: fix its reason"; STATUS=1; fi ;;
  survived) SURV=$((SURV + 1))
    if [ -n "$eq" ]; then echo "   $id: equivalent: $eq"
    else echo "   $id: NOT KILLED and no reason given (config $(cat "$d/config"), tests: $(cat "$d/tests"))"; STATUS=1; fi ;;
  *) NOBUILD=$((NOBUILD + 1)); echo "   $id: does not compile (a malformed mutant; see $d/build.log)"; STATUS=1 ;;
  esac
done
[ "$SURV" -gt 0 ] || echo "   (none)"
TOTAL=$((KILLED + SURV + NOBUILD))
echo "mutate: $LIST: $KILLED of $TOTAL killed ($((100 * KILLED / TOTAL))%), $SURV survived, $NOBUILD did not compile; $(($(date +%s) - START))s"
exit $STATUS
