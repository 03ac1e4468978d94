#!/usr/bin/env python3
"""Run the end-to-end program on the host and under QEMU and compare their results.

  compare_fw_e2e.py [--timeout S] --host HOST_EXE --firmware <qemu command line...>

Both must print a result block between "FWE2E BEGIN" and "FWE2E END <n>" (lines
`key d <16 hex digits of the double> <decimal>` or `key i <integer>`) and exit 0 (the
calibration accepted). The keys must be the same and every value bit-identical: lib uses
its own elementary functions (lib/src/elem.c, + - * / sqrt floor only) instead of libm's
sin/cos/atan2/..., so nothing rounds differently between glibc and newlib any more and
the whole calibration (identification, LM iterations, covariance) repeats bit for bit.
(Before, with libm, the estimates agreed to 1.4e-11 relative, the uncertainties to
7.1e-9, and the LM took 29 iterations on the host and 27 on the M7; the tolerances that
allowed this are gone.) Prints every differing value with both values and its relative
difference, and the bit-identical count; the firmware's measurement lines are passed
through.

One exception, for the Cortex-M4F only (--board m4f): its software double (libgcc's
__aeabi_dsub under QEMU) subtracts 1 ulp wrongly in one case (tests/golden/
golden_softdouble.c), so there a double may differ by at most M4F_REL_TOL relative, the
issue's bar for firmware against host (measured: 1 of 56 doubles, refit_rms_px, 8.9e-15);
integers and the key list must still be equal, and the M7 stays bit for bit.
"""
import argparse
import struct
import subprocess
import sys
import tempfile

M4F_REL_TOL = 1e-9  # issue #9: the firmware result equals the host's to 1e-9 relative

def run(cmd, timeout, what):
    # Temporary files, not pipes: QEMU's semihosting console drops output that a lagging
    # pipe reader cannot take at once (tests/golden/compare_golden.py has the measurement).
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        try:
            p = subprocess.run(cmd, stdout=out, stderr=err, timeout=timeout, check=False)
        except FileNotFoundError:
            sys.exit(f"fw_e2e: {what} {cmd[0]} not found: build the host-release preset "
                     "first (fw_e2e_host) or configure with -DSTARCAL_FW_E2E_HOST_EXE=<path>")
        except subprocess.TimeoutExpired:
            sys.exit(f"fw_e2e: {what} did not finish in {timeout} s")
        out.seek(0)
        err.seek(0)
        stdout = out.read().decode("utf-8", errors="replace")
        stderr = err.read().decode("utf-8", errors="replace")
    if p.returncode != 0:
        sys.stdout.write(stdout[-3000:] + stderr[-2000:])
        sys.exit(f"fw_e2e: {what} exited with {p.returncode}")
    return stdout


def block(text, what):
    lines = text.splitlines()
    try:
        b = lines.index("FWE2E BEGIN")
    except ValueError:
        sys.exit(f"fw_e2e: no FWE2E BEGIN in the {what} output")
    out = []
    for line in lines[b + 1:]:
        if line.startswith("FWE2E END "):
            if int(line.split()[2]) != len(out) or not out:
                sys.exit(f"fw_e2e: {what} block has {len(out)} lines, says {line}")
            return out
        parts = line.split()
        if len(parts) < 3 or parts[1] not in ("d", "i"):
            sys.exit(f"fw_e2e: malformed {what} line {line!r}")
        out.append((parts[0], parts[1], parts[2]))
    sys.exit(f"fw_e2e: no FWE2E END in the {what} output")


def dbl(h):
    return struct.unpack("<d", struct.pack("<Q", int(h, 16)))[0]


def compare(h, f, rel_tol=0.0):
    """Print the differences of two result blocks; return how many values differ (a double
    within rel_tol relative counts as agreeing, and is printed)."""
    if [k for k, _, _ in h] != [k for k, _, _ in f]:
        print(f"fw_e2e: key lists differ: host {[k for k, _, _ in h]} firmware {[k for k, _, _ in f]}")
        return 1 + len(h)
    bad = 0
    identical = 0
    for (key, kind, hv), (_, fkind, fv) in zip(h, f):
        if kind != fkind:
            print(f"fw_e2e: {key}: kind {kind} vs {fkind}")
            bad += 1
            continue
        if hv == fv:
            identical += 1
            continue
        if kind == "i":
            bad += 1
            print(f"fw_e2e: {key}: host {hv} firmware {fv} (FAIL)")
            continue
        x, y = dbl(hv), dbl(fv)
        scale = max(abs(x), abs(y))
        rel = abs(x - y) / scale if scale > 0 else 0.0
        if rel <= rel_tol:
            print(f"fw_e2e: {key}: host {x!r} firmware {y!r} rel {rel:.3g} (within {rel_tol:g})")
            continue
        bad += 1
        why = f"beyond {rel_tol:g}" if rel_tol > 0 else "not bit-identical"
        print(f"fw_e2e: {key}: host {x!r} firmware {y!r} rel {rel:.3g} (FAIL: {why})")
    n_d = sum(1 for _, k, _ in h if k == "d")
    n_i = len(h) - n_d
    same_d = sum(1 for (_, k, a), (_, _, b) in zip(h, f) if k == "d" and a == b)
    print(f"fw_e2e: {len(h)} values, {identical} identical: {same_d} of {n_d} doubles "
          f"bit-identical, {identical - same_d} of {n_i} integers equal")
    return bad


def selftest():
    """The comparison must fail on a changed integer, a double 1 ulp off and a different
    key list, and pass on identical blocks."""
    base = [("result.f_mm", "d", "403999e0e3e793e4"), ("result.sigma.0", "d", "3fe5f39a422ee89e"),
            ("result.flags", "i", "0"), ("result.iterations", "i", "29")]

    def with_value(key, value):
        return [(k, t, value if k == key else v) for k, t, v in base]

    def scaled(h, factor):
        x = dbl(h) * factor
        return "%016x" % struct.unpack("<Q", struct.pack("<d", x))[0]

    cases = [
        ("identical", base, 0, 0.0),
        ("f 1 ulp off", with_value("result.f_mm", "403999e0e3e793e5"), 1, 0.0),
        ("f off by 1e-10", with_value("result.f_mm", scaled(base[0][2], 1 + 1e-10)), 1, 0.0),
        ("sigma 1 ulp off", with_value("result.sigma.0", "3fe5f39a422ee89f"), 1, 0.0),
        ("flags changed", with_value("result.flags", "1"), 1, 0.0),
        ("iterations +1", with_value("result.iterations", "30"), 1, 0.0),
        ("key missing", base[:-1], 1, 0.0),
        ("m4f: f 1 ulp off", with_value("result.f_mm", "403999e0e3e793e5"), 0, M4F_REL_TOL),
        ("m4f: f off by 1e-10", with_value("result.f_mm", scaled(base[0][2], 1 + 1e-10)), 0,
         M4F_REL_TOL),
        ("m4f: f off by 1e-8", with_value("result.f_mm", scaled(base[0][2], 1 + 1e-8)), 1,
         M4F_REL_TOL),
        ("m4f: flags changed", with_value("result.flags", "1"), 1, M4F_REL_TOL),
    ]
    failed = 0
    for name, other, want_bad, tol in cases:
        got_bad = compare(base, other, tol)
        if (got_bad > 0) != (want_bad > 0):
            print(f"selftest: {name}: compare gave {got_bad} differences, wanted {want_bad}")
            failed += 1
    print("selftest: " + ("FAILED" if failed else "PASS compare_fw_e2e"))
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=240)
    ap.add_argument("--selftest", action="store_true", help="check the comparison itself")
    ap.add_argument("--host")
    ap.add_argument("--board", default="", help=f"m4f: doubles within {M4F_REL_TOL:g} relative")
    ap.add_argument("--firmware", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    if a.selftest:
        return selftest()
    if not a.host or not a.firmware:
        ap.error("--host and --firmware are required")
    host_out = run([a.host], a.timeout, "host program")
    fw_out = run(a.firmware, a.timeout, "firmware under QEMU")
    print("---- firmware output (measurements) ----")
    for line in fw_out.splitlines():
        if line.startswith(("icount", "stack", "ram", "solver", "dataset", "frames:", "  ")):
            print(line)
    h = block(host_out, "host")
    f = block(fw_out, "firmware")
    bad = compare(h, f, M4F_REL_TOL if a.board == "m4f" else 0.0)
    if bad:
        print(f"fw_e2e: {bad} values differ beyond tolerance")
        return 1
    print("fw_e2e: host and firmware agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
