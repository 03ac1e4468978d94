#!/usr/bin/env bash
# The README's test command: installs what is missing, builds everything and runs every
# test: host ctest under ASan+UBSan and in release, the Cortex-M7 and Cortex-M4F cross
# builds with their QEMU tests (unit tests as firmware, host/firmware bit identity, the
# instruction-count self-test), the no-heap proof, static analysis and the size/stack
# report (benchmarks/port/size_stack.md). Prints the elapsed time of every step.
# Long suites (label "long") are not run here: see the README (ctest --preset long).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
JOBS=${JOBS:-$(nproc)}
export CTEST_PARALLEL_LEVEL=$JOBS

# Artefacts of the host build that the cross builds consume (so the cross configure runs
# after the host build):
#  GOLDEN_HOST_OUTPUT   the host golden output the QEMU runs must reproduce bit for bit.
#  CATALOG_BLOB         the host-built onboard catalogue blob for the firmware tests
#                       (-DSTARCAL_CATALOG_BLOB; tests/<module>/firmware.cmake embeds it).
#                       Empty until the catalogue generator exists; set it to its output.
GOLDEN_HOST_OUTPUT=$ROOT/build/host-release/golden/golden_host.txt
CATALOG_BLOB=${CATALOG_BLOB:-}

t_start=$(date +%s)
t_step=$t_start
step_name=""
finish_step() {
  if [ -n "$step_name" ]; then
    local now
    now=$(date +%s)
    printf '==== done: %s in %ds (total %ds)\n' "$step_name" "$((now - t_step))" "$((now - t_start))"
    t_step=$now
  fi
}
step() {
  finish_step
  step_name="$*"
  printf '\n==== %s\n' "$step_name"
}
configure() {
  # Quiet configure, but show the whole log if it fails.
  local log
  log=$(mktemp)
  if ! cmake "$@" >"$log" 2>&1; then
    cat "$log"
    rm -f "$log"
    return 1
  fi
  rm -f "$log"
}

step "setup"
./scripts/setup.sh

for preset in host-debug host-release; do
  step "configure + build $preset"
  configure --preset "$preset"
  cmake --build --preset "$preset" -j "$JOBS"
  step "ctest $preset"
  ctest --preset "$preset" -j "$JOBS"
done

cross_args=(-DSTARCAL_GOLDEN_HOST_OUTPUT="$GOLDEN_HOST_OUTPUT")
if [ -n "$CATALOG_BLOB" ]; then
  cross_args+=(-DSTARCAL_CATALOG_BLOB="$CATALOG_BLOB")
fi
for preset in m7 m4f; do
  step "configure + build $preset (cross)"
  configure --preset "$preset" "${cross_args[@]}"
  cmake --build --preset "$preset" -j "$JOBS"
  step "ctest $preset (QEMU)"
  ctest --preset "$preset" -j "$JOBS"
done

step "scripts/check_no_heap.sh"
./scripts/check_no_heap.sh build/m7
step "scripts/static_analysis.sh"
./scripts/static_analysis.sh
step "scripts/size_stack_report.sh"
./scripts/size_stack_report.sh build/m7 build/m4f
finish_step

printf '\n==== all tests passed in %ds\n' "$(($(date +%s) - t_start))"
