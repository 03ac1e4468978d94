#!/usr/bin/env bash
# The README's main command: installs what is missing, builds the host tools, simulates
# the paper's §4.1 scenario (450 frames, 1°/s about each gyro axis, 0.1 px noise) and
# calibrates it with the library's on-board path through the CLI.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-out/demo}
echo "== setup and build (first run only takes long)"
./scripts/setup.sh >/dev/null
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$(nproc)" --target starcal_cli starcal_catalog_default_gen >/dev/null
BIN=build/host-release/bin/starcal
echo "== simulate: starcal simulate --preset paper --seed 1 --out $OUT/data"
"$BIN" simulate --preset paper --seed 1 --out "$OUT/data"
echo "== calibrate: starcal calibrate $OUT/data --out $OUT/result"
set +e
"$BIN" calibrate "$OUT/data" --out "$OUT/result"
rc=$?
set -e
echo "== evaluate against the simulation truth"
"$BIN" evaluate "$OUT/data" "$OUT/result/report.json"
echo
echo "plots: $OUT/result/residuals_map.png coverage.png residual_histograms.png correlation.png"
exit $rc
