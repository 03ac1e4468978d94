#!/usr/bin/env bash
# The README's test command: installs what is missing, builds everything and runs every
# test: host ctest under ASan+UBSan and in release, the Cortex-M7 and Cortex-M4F cross
# builds with their QEMU tests (unit tests as firmware, host/firmware bit identity, the
# firmware machinery's self-tests, instruction-count benchmarks), the no-heap proof,
# static analysis and the size/stack report (benchmarks/port/size_stack.md).
# Every step runs even when an earlier one failed (a failed build skips only the steps
# that need it); the summary names each failed step and the exit code is then 1.
# Prints the elapsed time of every step. Long suites (label "long") are not run here:
# see the README (ctest --preset long, ctest --test-dir build/m4f -L long).
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
JOBS=${JOBS:-$(nproc)}
export CTEST_PARALLEL_LEVEL=$JOBS

# Artefacts of the host build that the cross builds consume (so the cross configure runs
# after the host build):
#  GOLDEN_HOST_OUTPUT   the host golden output the QEMU runs must reproduce bit for bit.
#  CATALOG_BLOB         the host-built default catalogue blob (catalog_gen) for the firmware
#                       tests (-DSTARCAL_CATALOG_BLOB; tests/<module>/firmware.cmake embeds
#                       it with starcal_fw_embed_file). Passed only if the file exists.
GOLDEN_HOST_OUTPUT=$ROOT/build/host-release/golden/golden_host.txt
CATALOG_BLOB=${CATALOG_BLOB:-$ROOT/build/host-release/catalog/starcal_default_catalog.bin}

t_start=$(date +%s)
failed=()
declare -A built=()

# run_step <name> <command...>: run, time and record one step.
run_step() {
  local name=$1
  shift
  local t0 rc
  t0=$(date +%s)
  printf '\n==== %s\n' "$name"
  "$@"
  rc=$?
  local now
  now=$(date +%s)
  if [ "$rc" -eq 0 ]; then
    printf '==== ok: %s in %ds (total %ds)\n' "$name" "$((now - t0))" "$((now - t_start))"
  else
    printf '==== FAILED (exit %d): %s in %ds (total %ds)\n' "$rc" "$name" "$((now - t0))" \
      "$((now - t_start))"
    failed+=("$name")
  fi
  return "$rc"
}
skip_step() {
  printf '\n==== SKIPPED: %s (%s)\n' "$1" "$2"
  failed+=("$1 (skipped: $2)")
}
configure_build() {
  # Quiet configure (the whole log if it fails), then build.
  local preset=$1
  shift
  local log
  log=$(mktemp)
  if ! cmake --preset "$preset" "$@" >"$log" 2>&1; then
    cat "$log"
    rm -f "$log"
    return 1
  fi
  rm -f "$log"
  cmake --build --preset "$preset" -j "$JOBS"
}

run_step "setup" ./scripts/setup.sh || {
  echo "setup failed: nothing else can run" >&2
  exit 1
}

for preset in host-debug host-release; do
  if run_step "configure + build $preset" configure_build "$preset"; then
    built[$preset]=1
    run_step "ctest $preset" ctest --preset "$preset" -j "$JOBS"
  else
    skip_step "ctest $preset" "build failed"
  fi
done

cross_args=(-DSTARCAL_GOLDEN_HOST_OUTPUT="$GOLDEN_HOST_OUTPUT")
if [ -f "$CATALOG_BLOB" ]; then
  cross_args+=(-DSTARCAL_CATALOG_BLOB="$CATALOG_BLOB")
fi
for preset in m7 m4f; do
  if run_step "configure + build $preset (cross)" configure_build "$preset" "${cross_args[@]}"; then
    built[$preset]=1
    run_step "ctest $preset (QEMU)" ctest --preset "$preset" -j "$JOBS"
  else
    skip_step "ctest $preset (QEMU)" "build failed"
  fi
done

if [ -n "${built[m7]:-}" ]; then
  run_step "scripts/check_no_heap.sh" ./scripts/check_no_heap.sh build/m7
  run_step "scripts/size_stack_report.sh" ./scripts/size_stack_report.sh build/m7 build/m4f
else
  skip_step "scripts/check_no_heap.sh" "no m7 build"
  skip_step "scripts/size_stack_report.sh" "no m7 build"
fi
run_step "scripts/static_analysis.sh" ./scripts/static_analysis.sh

# ---- Robustness (issue #10, docs/robustness.md): libFuzzer smoke, 12 s per target
# (6 targets, ~75 s plus the first Clang build of build/fuzz), then the worst-case stack
# of every public entry point from the M7 build's call graph (limit 8 KiB).
robustness_step() {
  ./scripts/fuzz.sh 12 || return 1
  if [ -n "${built[m7]:-}" ]; then
    python3 scripts/stack_bound.py build/m7 --markdown build/m7/stack_bound.md
  fi
}
run_step "robustness: fuzz smoke + M7 stack bound" robustness_step

total=$(($(date +%s) - t_start))
if [ ${#failed[@]} -ne 0 ]; then
  printf '\n==== %d step(s) FAILED after %ds:\n' "${#failed[@]}" "$total"
  printf '  - %s\n' "${failed[@]}"
  exit 1
fi
printf '\n==== all tests passed in %ds\n' "$total"
