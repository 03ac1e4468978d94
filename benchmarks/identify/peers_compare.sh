#!/bin/sh
# Side by side on the same spot lists, in one run (benchmarks/identify/RESULTS.md): starcal,
# tetra3rs and cedar-solve, lost in space on every frame of a simulated `lis` preset set.
#   benchmarks/identify/peers_compare.sh BUILD_DIR [FRAMES] [SEED]
# BUILD_DIR: a host build with starcal, bench_identify and test_identify_e2e built (e.g.
# build/host-release). The peers come from a venv (default build/peers, or
# $STARCAL_PEERS_VENV) holding the PyPI wheels tetra3rs 0.14.0 and cedar-solve 0.5.1:
#   python3 -m venv build/peers && build/peers/bin/pip install tetra3rs==0.14.0 cedar-solve==0.5.1
# Their databases are built from the catalogue entries of starcal's default catalogue
# (catalog_gen --dump-csv, Hipparcos-2) once and cached in BUILD_DIR/peers_compare/db.
# One scorer judges all three (tests/identify/identify_score.h via test_identify_e2e score).
set -eu
build=${1:?build directory}
frames=${2:-2000}
seed=${3:-1}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv=${STARCAL_PEERS_VENV:-$root/build/peers}
out=$build/peers_compare
data=$out/lis${frames}_s$seed
run=$out/run_lis${frames}_s$seed
cat=$build/catalog/starcal_default_catalog
mkdir -p "$out" "$run"
"$build/bin/starcal" simulate --preset lis --frames "$frames" --seed "$seed" --out "$data" >/dev/null
# starcal: identities from the CLI (no gyro: every frame lost in space on its own), time per
# solve from bench_identify on the same frames (the library call alone, CPU time).
"$build/bin/starcal" identify "$data" --out "$run/starcal" --catalog "$cat.bin" >/dev/null || true
"$build/bin/bench_identify" "$data" "$cat.bin" --csv "$run/starcal/times.csv" > "$run/starcal/bench.txt"
"$venv/bin/python" "$here/peers_compare.py" "$data" "$cat.csv" "$run" "$out/db"
for s in starcal tetra3rs cedar; do
  "$build/tests/test_identify_e2e" score "$data" "$run/$s" > "$run/$s/score.txt"
done
"$venv/bin/python" "$here/peers_summary.py" "$run"
