#!/usr/bin/env bash
# Assembles benchmarks/RESULTS.md from each area's benchmarks/<area>/RESULTS.md, in
# pipeline order, so every figure stays next to the exact command that produced it.
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/RESULTS.md
{
  echo "# starcal benchmark results"
  echo
  echo "Assembled by \`scripts/collect_results.sh\` from \`benchmarks/<area>/RESULTS.md\`;"
  echo "each section gives the exact command that produced its figures. Machine: the"
  echo "project's 2-core Debian 12 x86_64 host unless a section says otherwise; Cortex-M"
  echo "figures are QEMU instruction counts (\`-icount\`), not cycles."
  for area in port catalog io sim gyro centroid identify calib acfn fw real robustness; do
    f=benchmarks/$area/RESULTS.md
    [ -f "$f" ] || continue
    echo
    # Demote the area's headings by one level under its own section.
    sed -e 's/^# /## /; t' -e 's/^## /### /; t' -e 's/^### /#### /' "$f"
  done
} > "$out"
echo "wrote $out"
