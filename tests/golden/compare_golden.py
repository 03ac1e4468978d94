#!/usr/bin/env python3
"""Run the golden program and compare (or write) its bit-exact output.

  compare_golden.py --write OUT -- <command...>      run, check the format, write OUT
  compare_golden.py --expected FILE [--board m4f] -- <command...>
                                                     run, fail on any line that differs

The command is the host golden_host or the QEMU command line of fw_golden. Output lines
between "GOLDEN BEGIN" and "GOLDEN END <n>" are `<battery>/<key> <value>`, value being the
16 hex digits of a double's IEEE-754 bits or i<decimal> for integers. Every value must
be bit-identical: lib uses its own elementary functions (lib/src/elem.c), so nothing
depends on the C library's sin/cos/atan2 any more. The former class of `~<hex>` values
(libm results compared to 4e-15) is gone; a `~` value is refused as malformed, so the
class cannot come back unnoticed. A difference fails with the key, both values decoded
and their distance in units in the last place.

One exception, for the Cortex-M4F only (--board m4f): its software double subtracts
wrongly in one case, 1 - x for x in [2^-33, 2^-32) (measured under QEMU 7.2 with libgcc's
__aeabi_dsub of arm-none-eabi-gcc 12.2.1: 1 ulp off, not correctly rounded; see
golden_softdouble.c). The KNOWN_M4F_1ULP keys (that probe, and the gyro quaternions whose
q_exp series 1 - a^2/2 hits it) may differ by at most 1 ulp there; every other value must
be bit-identical, and the list is empty for every other board.
"""
import argparse
import struct
import subprocess
import sys
import tempfile

RUN_TIMEOUT_S = 100
MAX_REPORTED = 25
# Measured on the M4F (mps2-an386, QEMU 7.2, libgcc soft double): the probe of the
# faulty subtraction and the 10 gyro quaternion components it reaches, each 1 ulp.
# Bit-identical on the host and the M7 (hardware double).
KNOWN_M4F_1ULP = frozenset(
    ["softdouble/one_minus_2m33.0", "softdouble/one_minus_2m33.2"]
    + [f"gyro/rate2.201.{i}" for i in (0, 1, 3)]
    + [f"gyro/window.q_row.2.{i}" for i in (0, 1, 3)]
    + [f"gyro/window.q_row.4.{i}" for i in (0, 1, 2, 3)])


def extract(text, origin):
    lines = text.splitlines()
    try:
        begin = lines.index("GOLDEN BEGIN")
    except ValueError:
        sys.exit(f"golden: no 'GOLDEN BEGIN' line in {origin}")
    body = []
    for line in lines[begin + 1:]:
        if line.startswith("GOLDEN END "):
            count = int(line.split()[2])
            if count != len(body):
                sys.exit(f"golden: {origin} says {count} lines but has {len(body)}")
            if count == 0:
                sys.exit(f"golden: {origin} has no lines")
            return body
        parts = line.split(" ")
        if len(parts) != 2 or not valid_value(parts[1]):
            sys.exit(f"golden: malformed line in {origin}: {line!r}")
        body.append((parts[0], parts[1]))
    sys.exit(f"golden: no 'GOLDEN END' line in {origin} (the program stopped early?)")


def valid_value(value):
    """i<decimal> or exactly 16 lower-case hex digits (no `~` tolerance class)."""
    if value.startswith("i"):
        return value[1:].lstrip("-").isdigit()
    return len(value) == 16 and all(c in "0123456789abcdef" for c in value)


def decode(value):
    if value.startswith("i"):
        return value
    bits = int(value, 16)
    return repr(struct.unpack("<d", struct.pack("<Q", bits))[0])


def ulps(a, b):
    if a.startswith("i") or b.startswith("i"):
        return "-"

    def ordered(h):
        u = int(h, 16)
        return (1 << 63) - u if u >> 63 else u + (1 << 63)

    return str(abs(ordered(a) - ordered(b)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", metavar="OUT")
    mode.add_argument("--expected", metavar="FILE")
    ap.add_argument("--board", default="", help="m4f: allow KNOWN_M4F_1ULP (1 ulp each)")
    ap.add_argument("command", nargs="+")
    args = ap.parse_args()

    # The output goes to temporary files, not pipes: QEMU's semihosting console drops what
    # it cannot write at once, so a pipe whose reader lags (a loaded host) loses lines
    # (measured: 1501 of 8385 lines through a pipe read 3 s late, all of them into a file).
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        try:
            proc = subprocess.run(args.command, stdout=out, stderr=err,
                                  timeout=RUN_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            sys.exit(f"golden: {args.command[-1]} did not finish in {RUN_TIMEOUT_S} s")
        out.seek(0)
        err.seek(0)
        stdout = out.read().decode("ascii", errors="replace")
        stderr = err.read().decode("ascii", errors="replace")
    if proc.returncode != 0:
        sys.stderr.write(stdout[-2000:] + stderr[-2000:])
        sys.exit(f"golden: {' '.join(args.command)} exited with {proc.returncode}")
    got = extract(stdout, "the program output")

    if args.write:
        with open(args.write, "w", encoding="ascii") as f:
            f.write("GOLDEN BEGIN\n")
            for key, value in got:
                f.write(f"{key} {value}\n")
            f.write(f"GOLDEN END {len(got)}\n")
        print(f"golden: wrote {len(got)} lines to {args.write}")
        return 0

    try:
        with open(args.expected, encoding="ascii") as f:
            want = extract(f.read(), args.expected)
    except FileNotFoundError:
        sys.exit(f"golden: expected output {args.expected} is missing: build the host "
                 "preset first (scripts/test.sh does) or configure with "
                 "-DSTARCAL_GOLDEN_HOST_OUTPUT=<host build>/golden/golden_host.txt")

    want_keys = [k for k, _ in want]
    got_keys = [k for k, _ in got]
    if want_keys != got_keys:
        missing = sorted(set(want_keys) - set(got_keys))[:MAX_REPORTED]
        extra = sorted(set(got_keys) - set(want_keys))[:MAX_REPORTED]
        print(f"golden: key lists differ ({len(want_keys)} expected, {len(got_keys)} got); "
              f"missing {missing}, extra {extra}; rebuild the host golden output from the "
              "same sources")
        return 1
    allowed = KNOWN_M4F_1ULP if args.board == "m4f" else frozenset()
    bad = []
    n_known = 0
    for (key, w), (_, g) in zip(want, got):
        if w == g:
            continue
        if key in allowed and not w.startswith("i") and int(ulps(w, g)) <= 1:
            n_known += 1
            continue
        bad.append((key, w, g))
    for key, w, g in bad[:MAX_REPORTED]:
        print(f"DIFF {key}: expected {w} ({decode(w)}) got {g} ({decode(g)}), "
              f"{ulps(w, g)} ulp")
    if bad:
        print(f"golden: {len(bad)} of {len(want)} values differ")
        return 1
    if n_known:
        print(f"golden: {len(want) - n_known} of {len(want)} values bit-identical to "
              f"{args.expected}; {n_known} known M4F values (KNOWN_M4F_1ULP) 1 ulp away")
    else:
        print(f"golden: all {len(want)} values bit-identical to {args.expected}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
