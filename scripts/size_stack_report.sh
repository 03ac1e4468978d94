#!/usr/bin/env bash
# Size and stack report of the cross-built library (issue 2 item 5), written to
# benchmarks/port/size_stack.md: arm-none-eabi-size of libstarcal.a per object for the
# M7 (and M4F when built), flash = text + data, RAM = data + bss; per-function stack use
# from -fstack-usage (lib/CMakeLists.txt), worst first; and the measured stack high-water
# mark of every firmware unit test under QEMU (stack painting, port/cortex-m/sc_stack.h).
# Usage: scripts/size_stack_report.sh [m7 build dir, default build/m7] [m4f build dir]
set -euo pipefail
cd "$(dirname "$0")/.."
M7=${1:-build/m7}
M4F=${2:-build/m4f}
OUT=benchmarks/port/size_stack.md
for b in "$M7"; do
  if [ ! -f "$b/lib/libstarcal.a" ]; then
    echo "size_stack_report: $b/lib/libstarcal.a not found: build the m7 preset first" >&2
    exit 1
  fi
done
mkdir -p "$(dirname "$OUT")"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Measured high-water marks of each firmware unit test: read from the M7 ctest run's log
# when it has them (scripts/test.sh runs ctest first), else run the image once under QEMU.
: >"$tmp/hw.txt"
ctest_log="$M7/Testing/Temporary/LastTest.log"
for src in tests/*/test_*.c; do
  name="fw_$(basename "$src" .c)"
  elf="$M7/tests/firmware/$name.elf"
  [ -f "$elf" ] || continue
  line=""
  if [ -f "$ctest_log" ]; then
    line=$(awk -v t="$name" '/ Testing: /{cur=$NF} cur==t && /stack high-water/{print; exit}' \
      "$ctest_log")
  fi
  if [ -z "$line" ]; then
    line=$(timeout 120 qemu-system-arm -M mps2-an500 -nographic -monitor none \
      -semihosting-config enable=on,target=native -kernel "$elf" 2>/dev/null |
      grep 'stack high-water' || true)
  fi
  echo "$name ${line:-no reading (test did not finish)}" >>"$tmp/hw.txt"
done

python3 - "$M7" "$M4F" "$OUT" "$tmp/hw.txt" "$0 $*" <<'PY'
import glob
import os
import subprocess
import sys

m7, m4f, out, hw_file, command = sys.argv[1:6]


def members(lib):
    return subprocess.run(["arm-none-eabi-ar", "t", lib], capture_output=True, text=True,
                          check=True).stdout.split()


def size_rows(lib):
    res = subprocess.run(["arm-none-eabi-size", lib], capture_output=True, text=True,
                         check=True).stdout.splitlines()[1:]
    rows = []
    for line in res:
        f = line.split()
        text, data, bss = int(f[0]), int(f[1]), int(f[2])
        rows.append((f[5], text, data, bss))
    return rows


def size_table(name, build):
    lib = os.path.join(build, "lib", "libstarcal.a")
    rows = size_rows(lib)
    lines = [f"### {name}: `{lib}`", "",
             "| object | text | data | bss | flash (text+data) | RAM (data+bss) |",
             "|---|---:|---:|---:|---:|---:|"]
    tot = [0, 0, 0]
    for obj, t, d, b in sorted(rows, key=lambda r: -(r[1] + r[2])):
        lines.append(f"| {obj} | {t} | {d} | {b} | {t + d} | {d + b} |")
        tot = [tot[0] + t, tot[1] + d, tot[2] + b]
    t, d, b = tot
    lines.append(f"| **total** | {t} | {d} | {b} | **{t + d}** | **{d + b}** |")
    return lines, (t + d, d + b)


def stack_rows(build):
    lib = os.path.join(build, "lib", "libstarcal.a")
    objs = set(members(lib))
    rows = []
    for su in glob.glob(os.path.join(build, "lib", "CMakeFiles", "starcal.dir", "src", "*.su")):
        if os.path.basename(su)[:-3] + ".obj" not in objs and os.path.basename(su)[:-3] + ".o" not in objs:
            continue  # stale file of a removed source
        with open(su) as f:
            for line in f:
                loc, nbytes, kind = line.rstrip("\n").split("\t")
                parts = loc.split(":")
                func = parts[-1]
                src = os.path.basename(parts[0])
                rows.append((int(nbytes), func, f"{src}:{parts[1]}", kind))
    rows.sort(key=lambda r: (-r[0], r[1]))
    return rows


def compiler():
    v = subprocess.run(["arm-none-eabi-gcc", "--version"], capture_output=True, text=True,
                       check=True).stdout.splitlines()[0]
    return v


doc = ["# libstarcal size and stack report", "",
       f"Made by `{command.strip()}` (run by `scripts/test.sh` after the cross builds) with "
       f"{compiler()}, Release (`-O3`), `-ffp-contract=off -fno-math-errno "
       "-ffunction-sections -fdata-sections`. Flash = text + data, RAM = data + bss. "
       "`status_str.c` (host-only text) is not in the firmware library.", ""]
summary = []
lines, tot = size_table("Cortex-M7 (fpv5-d16, hard float)", m7)
doc += ["## Size", ""] + lines + [""]
summary.append(f"M7 flash {tot[0]} B, RAM {tot[1]} B")
if os.path.isfile(os.path.join(m4f, "lib", "libstarcal.a")):
    lines, tot = size_table("Cortex-M4F (fpv4-sp-d16: double in software)", m4f)
    doc += lines + [""]
    summary.append(f"M4F flash {tot[0]} B, RAM {tot[1]} B")

rows = stack_rows(m7)
doc += ["## Stack per function (Cortex-M7, -fstack-usage), worst first", "",
        "Bytes of the function's own frame; `static` = fixed, `dynamic,bounded` = "
        "bounded but size-dependent. A call chain's depth is the sum along the chain.", "",
        "| bytes | function | source | kind |", "|---:|---|---|---|"]
for nbytes, func, loc, kind in rows:
    doc.append(f"| {nbytes} | `{func}` | {loc} | {kind} |")
doc.append("")
if rows:
    summary.append(f"largest frame {rows[0][0]} B (`{rows[0][1]}`)")
    unbounded = [r for r in rows if "dynamic" in r[3] and "bounded" not in r[3]]
    summary.append(f"{len(unbounded)} unbounded frames")

with open(hw_file) as f:
    hw = [l.split(" ", 1) for l in f.read().splitlines() if l.strip()]
if hw:
    doc += ["## Measured stack high-water mark of the firmware unit tests (M7, QEMU)", "",
            "Whole program (test code, runner and newlib printf included), from stack "
            "painting at reset (`port/cortex-m/sc_stack.h`).", "",
            "| firmware test | high-water |", "|---|---|"]
    for name, reading in hw:
        doc.append(f"| {name} | {reading.replace('stack high-water: ', '')} |")
    doc.append("")

doc = doc[:2] + ["Summary: " + "; ".join(summary) + ".", ""] + doc[2:]
with open(out, "w") as f:
    f.write("\n".join(doc))
print(f"size_stack_report: wrote {out}: " + "; ".join(summary))
PY
