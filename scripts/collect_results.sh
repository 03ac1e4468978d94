#!/usr/bin/env bash
# Assembles benchmarks/RESULTS.md from each area's benchmarks/<area>/RESULTS.md, in
# pipeline order, so every figure stays next to the exact command that produced it.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 - <<'PY'
import os
areas = ["port", "catalog", "io", "sim", "gyro", "centroid", "identify", "calib", "acfn",
         "fw", "real", "robustness"]
out = ["# starcal benchmark results", "",
       "Assembled by `scripts/collect_results.sh` from `benchmarks/<area>/RESULTS.md`; each",
       "section gives the exact command that produced its figures. Machine: the project's",
       "2-core Debian 12 x86_64 host (often heavily loaded while these were measured: host",
       "times are medians of CPU time and ratios against a peer measured in the same run);",
       "Cortex-M figures are QEMU instruction counts (`-icount`), not cycles.", ""]
for a in areas:
    p = f"benchmarks/{a}/RESULTS.md"
    if not os.path.exists(p):
        continue
    fence = False
    for line in open(p, encoding="utf-8").read().splitlines():
        if line.lstrip().startswith("```"):
            fence = not fence
        if not fence and line.startswith("#"):
            line = "#" + line  # one level down, under its own area section
        out.append(line)
    out.append("")
open("benchmarks/RESULTS.md", "w", encoding="utf-8").write("\n".join(out))
print("wrote benchmarks/RESULTS.md")
PY
