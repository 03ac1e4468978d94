#!/usr/bin/env bash
# The README's test command: installs what is missing, builds everything and runs every
# test: host ctest under ASan+UBSan and in release, the Cortex-M cross builds with their
# QEMU tests, the no-heap proof, static analysis and the size/stack report.
# Long suites (label "long") are not run here: see scripts/test-long.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
export CTEST_PARALLEL_LEVEL=$JOBS
t0=$(date +%s)
step() { printf '\n==== %s (%ds)\n' "$*" "$(( $(date +%s) - t0 ))"; }

step "setup"
./scripts/setup.sh

for preset in host-debug host-release; do
  step "configure/build $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$JOBS"
  step "ctest $preset"
  ctest --preset "$preset" -j "$JOBS"
done

for preset in m7 m4f; do
  if [ -f "cmake/arm-cortex-${preset#m}.cmake" ] || [ -f "cmake/arm-cortex-$preset.cmake" ]; then
    step "configure/build $preset"
    cmake --preset "$preset" >/dev/null
    cmake --build --preset "$preset" -j "$JOBS"
    step "ctest $preset (QEMU)"
    ctest --preset "$preset" -j "$JOBS"
  fi
done

for check in scripts/check_no_heap.sh scripts/static_analysis.sh scripts/size_stack_report.sh; do
  if [ -x "$check" ]; then
    step "$check"
    "$check"
  fi
done

step "all tests passed"
