#!/usr/bin/env python3
"""Run the end-to-end program on the host and under QEMU and compare their results.

  compare_fw_e2e.py [--timeout S] --host HOST_EXE --firmware <qemu command line...>

Both must print a result block between "FWE2E BEGIN" and "FWE2E END <n>" (lines
`key d <16 hex digits of the double> <decimal>` or `key i <integer>`) and exit 0 (the
calibration accepted). The keys must be the same and integers equal. glibc and newlib
differ in the last bits of sin/cos/atan2, and the differences propagate through
identification and the least-squares solve, so doubles are compared to a relative
tolerance:
  REL_TOL (1e-9)              every estimate: camera parameters, mounting, attitudes,
                              residual RMS, rotation extents, installed model;
  REL_TOL_UNCERTAINTY (1e-7)  the uncertainties (keys UNCERTAINTY_KEYS: sigma, condition
                              number, corner distortion sigma). They come from inverting
                              normal matrices of condition number ~1.7e6 plus the
                              gyro-noise propagation, so last-bit differences of the
                              final point grow to a few 1e-9 (observed worst 7.1e-9 on
                              the mounting sigma); 1e-7 still catches any real change.
The LM iteration count may differ by ITER_SLACK: both runs converge to the same point
(within 1e-11 relative) but the last, cost-neutral iterations depend on rounding.
Prints every differing value with both values, the bit-identical count and the worst
relative difference per class; the firmware's measurement lines are passed through.
"""
import argparse
import struct
import subprocess
import sys

REL_TOL = 1e-9
REL_TOL_UNCERTAINTY = 1e-7
UNCERTAINTY_KEYS = ("result.sigma.", "result.sigma_plain.", "result.mounting_sigma_rad.",
                    "result.gyro_bias_sigma_rad_s.", "result.time_offset_sigma_s",
                    "result.condition_number", "result.dist_corner_sigma_px")
ITER_SLACK = {"result.iterations": 3}


def run(cmd, timeout, what):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except FileNotFoundError:
        sys.exit(f"fw_e2e: {what} {cmd[0]} not found: build the host-release preset first "
                 "(fw_e2e_host) or configure with -DSTARCAL_FW_E2E_HOST_EXE=<path>")
    except subprocess.TimeoutExpired:
        sys.exit(f"fw_e2e: {what} did not finish in {timeout} s")
    if p.returncode != 0:
        sys.stdout.write(p.stdout[-3000:] + p.stderr[-2000:])
        sys.exit(f"fw_e2e: {what} exited with {p.returncode}")
    return p.stdout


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


def compare(h, f):
    """Print the differences of two result blocks; return how many are beyond tolerance."""
    if [k for k, _, _ in h] != [k for k, _, _ in f]:
        print(f"fw_e2e: key lists differ: host {[k for k, _, _ in h]} firmware {[k for k, _, _ in f]}")
        return 1 + len(h)
    bad = 0
    identical = 0
    worst = {"estimate": (0.0, "-"), "uncertainty": (0.0, "-")}
    for (key, kind, hv), (_, fkind, fv) in zip(h, f):
        if kind != fkind:
            print(f"fw_e2e: {key}: kind {kind} vs {fkind}")
            bad += 1
            continue
        if kind == "i":
            slack = ITER_SLACK.get(key, 0)
            if hv != fv:
                ok = abs(int(hv) - int(fv)) <= slack
                print(f"fw_e2e: {key}: host {hv} firmware {fv} ({'ok' if ok else 'FAIL'}, "
                      f"allowed difference {slack})")
                bad += 0 if ok else 1
            continue
        if hv == fv:
            identical += 1
            continue
        cls = "uncertainty" if key.startswith(UNCERTAINTY_KEYS) else "estimate"
        tol = REL_TOL_UNCERTAINTY if cls == "uncertainty" else REL_TOL
        x, y = dbl(hv), dbl(fv)
        scale = max(abs(x), abs(y))
        rel = abs(x - y) / scale if scale > 0 else 0.0
        if rel > worst[cls][0]:
            worst[cls] = (rel, key)
        ok = rel <= tol
        print(f"fw_e2e: {key}: host {x!r} firmware {y!r} rel {rel:.3g} "
              f"({'ok' if ok else 'FAIL'}, {cls} tolerance {tol:g})")
        if not ok:
            bad += 1
    n_d = sum(1 for _, k, _ in h if k == "d")
    print(f"fw_e2e: {len(h)} values, {identical} of {n_d} doubles bit-identical; worst relative "
          f"difference: estimates {worst['estimate'][0]:.3g} ({worst['estimate'][1]}, tolerance "
          f"{REL_TOL:g}), uncertainties {worst['uncertainty'][0]:.3g} "
          f"({worst['uncertainty'][1]}, tolerance {REL_TOL_UNCERTAINTY:g})")
    return bad


def selftest():
    """The comparison must fail on a changed integer, a double beyond its tolerance and a
    different key list, and pass within tolerance."""
    base = [("result.f_mm", "d", "403999e0e3e793e4"), ("result.sigma.0", "d", "3fe5f39a422ee89e"),
            ("result.flags", "i", "0"), ("result.iterations", "i", "29")]

    def with_value(key, value):
        return [(k, t, value if k == key else v) for k, t, v in base]

    def scaled(h, factor):
        x = dbl(h) * factor
        return "%016x" % struct.unpack("<Q", struct.pack("<d", x))[0]

    cases = [
        ("identical", base, 0),
        ("f within 1e-10", with_value("result.f_mm", scaled(base[0][2], 1 + 1e-10)), 0),
        ("f off by 2e-9", with_value("result.f_mm", scaled(base[0][2], 1 + 2e-9)), 1),
        ("sigma off by 5e-8", with_value("result.sigma.0", scaled(base[1][2], 1 + 5e-8)), 0),
        ("sigma off by 2e-7", with_value("result.sigma.0", scaled(base[1][2], 1 + 2e-7)), 1),
        ("flags changed", with_value("result.flags", "1"), 1),
        ("iterations +3", with_value("result.iterations", "32"), 0),
        ("iterations +4", with_value("result.iterations", "33"), 1),
        ("key missing", base[:-1], 1),
    ]
    failed = 0
    for name, other, want_bad in cases:
        got_bad = compare(base, other)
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
    bad = compare(h, f)
    if bad:
        print(f"fw_e2e: {bad} values differ beyond tolerance")
        return 1
    print("fw_e2e: host and firmware agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
