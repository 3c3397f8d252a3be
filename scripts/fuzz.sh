#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ (or $FUZZ_BUILD) and runs each for SECONDS (default 60; a
# hardening run uses 600 or more) from seed corpora made of ../shared/data files and files twinlabel writes.
# Crashes are left as build-fuzz/findings/<target>/crash-*; the script exits 1 when any target found one.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
TARGETS=("$@")
[[ ${#TARGETS[@]} -gt 0 ]] || TARGETS=(fuzz_mesh fuzz_calibration fuzz_pose_track fuzz_twin_json fuzz_project_open)
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not installed (apt-get install clang)"; exit 2; }
# The folder is the one `make test-sanitize` uses (clang, ASan + UBSan, fuzzer instrumentation, tests on).
BUILD=${FUZZ_BUILD:-build-fuzz}
make -s sanitize-configure SAN_BUILD="$BUILD" >/dev/null
ASAN_OPTIONS=detect_leaks=0 cmake --build $BUILD -j "$(nproc)" --target "${TARGETS[@]}" twinlabel
DATA=../shared/data
SEEDS=$BUILD/seeds
rm -rf "$SEEDS"; mkdir -p "$SEEDS"
# Files twinlabel writes: a small synthetic project (twin, calibration, gt pose track, project file).
ASAN_OPTIONS=detect_leaks=0 $BUILD/app/twinlabel synth --out "$SEEDS/synth" --frames 6 --size 128x96 \
  --keyframe-every 3 >/dev/null
# seed TARGET PREFIX_BYTE FILE...: copies files (under 1 MB) into the target's corpus, after the selector byte.
seed() {
  local target=$1 prefix=$2; shift 2
  mkdir -p "$SEEDS/$target"
  for f in "$@"; do
    [[ -f $f && $(stat -c %s "$f") -lt 1000000 ]] || continue
    { [[ -n $prefix ]] && printf "\\x$prefix"; cat "$f"; } > "$SEEDS/$target/$(basename "$f" | tr -c 'A-Za-z0-9._-' _)"
  done
}
shopt -s nullglob globstar
seed fuzz_mesh 00 $DATA/**/*.vtk
seed fuzz_mesh 01 $DATA/**/*.ply "$SEEDS"/synth/twin/*.ply
seed fuzz_mesh 02 $DATA/**/*.stl
seed fuzz_mesh 03 $DATA/**/*.obj
seed fuzz_mesh 04 $DATA/**/*.gltf
seed fuzz_mesh 05 $DATA/**/*.glb
seed fuzz_calibration 00 $DATA/**/*.yml $DATA/**/*.yaml "$SEEDS/synth/calib.yaml"
seed fuzz_calibration 01 $DATA/**/*.xml
seed fuzz_calibration 02 $DATA/**/*intrinsic*.txt $DATA/**/*.distortion.txt
seed fuzz_pose_track "" "$SEEDS/synth/gt.json"
seed fuzz_twin_json "" "$SEEDS"/synth/twin/twin.json
seed fuzz_project_open "" "$SEEDS/synth/project.twinlabel"
status=0
for t in "${TARGETS[@]}"; do
  mkdir -p "$BUILD/corpus/$t" "$BUILD/findings/$t"
  touch "$BUILD/findings/$t/.start"  # findings of this run are the files newer than this
  echo "== $t: ${SECONDS_EACH}s, $(ls "$SEEDS/$t" 2>/dev/null | wc -l) seeds"
  if ! ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
      "$BUILD/tests/fuzz/$t" "$BUILD/corpus/$t" "$SEEDS/$t" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 \
      -timeout=30 -artifact_prefix="$BUILD/findings/$t/" -print_final_stats=1 2>"$BUILD/findings/$t/log.txt"; then
    echo "   FOUND a problem: $(find "$BUILD/findings/$t" -type f -newer "$BUILD/findings/$t/.start" ! -name log.txt | head -3)"
    grep -m 3 -E "ERROR|runtime error|SUMMARY" "$BUILD/findings/$t/log.txt" | sed 's/^/   /'; status=1
  fi
  grep -E "stat::number_of_executed_units|cov:" "$BUILD/findings/$t/log.txt" | tail -2 | sed 's/^/   /'
done
exit $status
