#!/bin/sh
# Identification rate per disturbance (benchmarks/identify/RESULTS.md): for each scenario
# in scenarios/, simulate FRAMES frames, identify lost-in-space, score against the truth.
#   benchmarks/identify/run_disturbances.sh BUILD_DIR [FRAMES] [SEED]
set -eu
build=${1:?build directory}
frames=${2:-500}
seed=${3:-21}
here=$(cd "$(dirname "$0")" && pwd)
out=$build/bench_identify_out
mkdir -p "$out"
for s in "$here"/scenarios/*.json; do
  n=$(basename "$s" .json)
  "$build/bin/starcal" simulate --scenario "$s" --frames "$frames" --seed "$seed" --out "$out/$n" >/dev/null
  "$build/bin/starcal" identify "$out/$n" --out "$out/${n}_id" \
    --catalog "$build/catalog/starcal_default_catalog.bin" >/dev/null
  "$build/tests/test_identify_e2e" score "$out/$n" "$out/${n}_id" | head -1
done
