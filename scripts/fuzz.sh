#!/usr/bin/env bash
# libFuzzer runs of starcal's hostile-input surfaces (issue #10, docs/robustness.md):
#   fuzz_centroid      the centroider on arbitrary frames and sizes
#   fuzz_catalog_blob  the catalogue blob parser and its queries
#   fuzz_calib_blob    the stored-calibration blob parser
#   fuzz_sensor_feed   the gyro / spot-list / image feed path while collecting
#   fuzz_sensor_seq    the whole starcal_sensor API in random orders
#   fuzz_dataset       the host dataset reader (starcal_io::read_dataset)
# Builds them with Clang, -fsanitize=fuzzer,address,undefined, in build/fuzz (lib/ is
# coverage-instrumented), then runs each from its seed corpus tests/fuzz/corpus/<target>
# (read only: new inputs go to build/fuzz/corpus/<target>).
#
# usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
#   scripts/fuzz.sh 12          the smoke (about 75 s for all six; scripts/test.sh runs it)
#   scripts/fuzz.sh 3600        the longer documented run (one hour per target)
# A crash writes build/fuzz/artifacts/<target>/crash-* and the script exits 1; turn the
# input into a regression (a row in tests/robustness/test_robustness.cpp or a seed).
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SECS=${1:-12}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=(fuzz_centroid fuzz_catalog_blob fuzz_calib_blob
  fuzz_sensor_feed fuzz_sensor_seq fuzz_dataset)
BUILD=$ROOT/build/fuzz
JOBS=${JOBS:-2}

if [ ! -f "$BUILD/build.ninja" ]; then
  flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DSTARCAL_FUZZ=ON \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >"$BUILD.configure.log" 2>&1 || {
    cat "$BUILD.configure.log"
    exit 1
  }
fi
cmake --build "$BUILD" -j "$JOBS" --target "${TARGETS[@]}" || exit 1

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
rc=0
printf '%-20s %10s %8s %s\n' target executions crashes corpus
for t in "${TARGETS[@]}"; do
  seeds=$ROOT/tests/fuzz/corpus/$t
  work=$BUILD/corpus/$t
  art=$BUILD/artifacts/$t
  mkdir -p "$work" "$art"
  log=$BUILD/$t.log
  # -timeout: one input may not take over 10 s (a loop without a bound is a finding);
  # -rss_limit_mb: memory is bounded too.
  "$BUILD/tests/$t" -max_total_time="$SECS" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$art/" "$work" "$seeds" >"$log" 2>&1
  trc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(find "$art" -type f | wc -l)
  printf '%-20s %10s %8s %s\n' "$t" "${execs:-?}" "$crashes" "$(find "$work" -type f | wc -l)"
  if [ "$trc" -ne 0 ]; then
    rc=1
    tail -40 "$log"
  fi
done
exit $rc
