#!/usr/bin/env bash
# The installed touchline, as the packages lay it out (prefix /usr, in a staging root):
#   1. the staged program runs the staged sim.toml;
#   2. an out-of-tree project (consumer/) finds the staged libraries with
#      find_package(touchline), builds, and plays the same match to the same trace hash.
#   package_test.sh BUILD_DIR SOURCE_DIR [ROOT]
# With ROOT (a tree dpkg -x unpacked the .debs into: scripts/check-packages) nothing is
# installed here; without it, `cmake --install` stages BUILD_DIR's install.
set -euo pipefail
build=$(realpath "$1")
src=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ $# -ge 3 ]; then
  root=$(realpath "$3")
else
  root=$work/root
  DESTDIR=$root cmake --install "$build" --prefix /usr --component runtime >/dev/null
  DESTDIR=$root cmake --install "$build" --prefix /usr --component development >/dev/null
fi
prefix=$root/usr

"$prefix/bin/touchline" --version
"$prefix/bin/touchline" run --board "$prefix/share/touchline/boards/sim.toml" --duration 2 --quiet \
  --summary "$work/run.json"
installed=$(sed -n 's/^  "trace_hash": "\(.*\)",\{0,1\}$/\1/p' "$work/run.json")
[ -n "$installed" ] || { echo "package_test: no trace_hash in the staged program's summary" >&2; exit 1; }

cmake -S "$src/tests/package/consumer" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_PACKAGE_PREFER_CONFIG=ON >"$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
grep -q "$prefix/lib/cmake/touchline" "$work/consumer/CMakeCache.txt" \
  || { echo "package_test: find_package(touchline) did not find the staged package" >&2; exit 1; }
cmake --build "$work/consumer" >"$work/build.log" || { cat "$work/build.log"; exit 1; }
out=$("$work/consumer/board-hash" "$prefix/share/touchline/boards/sim.toml" 2)
echo "consumer: $out"
echo "installed touchline: trace_hash $installed"
case "$out" in
  *"ticks 400 trace_hash $installed") echo "package_test: ok, the same trace hash" ;;
  *) echo "package_test: the out-of-tree build gave another run than the installed touchline" >&2; exit 1 ;;
esac
