#!/bin/sh
# bench/embree-flags.sh found|cflags|libs|version [CC]: how to build against Embree.
# pkg-config embree3 (preferred: it still has the stream calls) or embree4;
# else the plain header and library (Debian's libembree-dev ships no .pc file).
# Prints nothing for "found" when Embree is not installed.
what=$1; cc=${2:-cc}
for v in 3 4; do
  if pkg-config --exists embree$v 2>/dev/null; then
    case $what in
      found) echo "embree$v (pkg-config)";; version) echo $v;; cflags) pkg-config --cflags embree$v;; libs) pkg-config --libs embree$v;;
    esac
    exit 0
  fi
done
for v in 3 4; do
  if printf '#include <embree%s/rtcore.h>\nint main(void){return 0;}\n' $v | $cc -x c - -o /dev/null -lembree$v >/dev/null 2>&1; then
    case $what in
      found) echo "embree$v (header <embree$v/rtcore.h>, -lembree$v)";; version) echo $v;; cflags) echo "";; libs) echo "-lembree$v";;
    esac
    exit 0
  fi
done
exit 0
