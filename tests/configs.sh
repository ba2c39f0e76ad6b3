# tests/configs.sh - the runner configurations a-f, sourced by tests/run.sh
# ("make test") and tests/mutate/mutate.sh ("make mutate"), so both build
# the same six; each script gives its own run arguments (cfg_args).
#   a  gcc -O2, SSE back end (default)
#   b  gcc -O2 -DARPR_NO_SIMD (scalar back end)
#   c  gcc -O1 -g ASan+UBSan, -fno-sanitize-recover=all
#   d  clang -O3 -mavx2 -mfma -ffp-contract=fast (AVX2 back end, 8 lanes)
#   e  gcc -O2 -DARPR_STATS (counters compiled in)
#   f  gcc -O2 -mavx512f -mfma (AVX-512 back end, 16 lanes)
cfg_cc() {
  case $1 in
  d) echo clang ;;
  *) echo gcc ;;
  esac
}
cfg_flags() { # prints nothing and fails for an unknown configuration
  case $1 in
  a) echo "-std=c99 -O2 -g -msse2" ;;
  b) echo "-std=c99 -O2 -g -DARPR_NO_SIMD" ;;
  c) echo "-std=c99 -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer" ;;
  d) echo "-std=c99 -O3 -mavx2 -mfma -ffp-contract=fast" ;;
  e) echo "-std=c99 -O2 -g -DARPR_STATS" ;;
  f) echo "-std=c99 -O2 -g -mavx512f -mfma" ;;
  *) return 1 ;;
  esac
}
