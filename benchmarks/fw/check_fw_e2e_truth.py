#!/usr/bin/env python3
"""Run the end-to-end program and check its calibration against the simulator's truth.

  check_fw_e2e_truth.py --truth DATASET/truth.json -- <program command...>

The program (fw_e2e_host, or the firmware under QEMU) must exit 0 (accepted) and print
its FWE2E block; every estimated camera parameter must lie within TRUTH_K_SIGMA of its
own sigma from truth.json's camera, and the mounting's rotation from truth within
TRUTH_K_SIGMA times the largest mounting sigma. truth.json comes from an independent
simulator, so this is the pipeline's accuracy, not agreement with itself.
"""
import argparse
import json
import math
import struct
import subprocess
import sys

TRUTH_K_SIGMA = 4.0
PARAMS = [("cx", "result.cx_px"), ("cy", "result.cy_px"), ("f_mm", "result.f_mm"),
          ("q1", "result.q1_mm-2"), ("q2", "result.q2_mm-4"), ("p1", "result.p1_mm-1"),
          ("p2", "result.p2_mm-1")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--truth", required=True)
    ap.add_argument("command", nargs="+")
    a = ap.parse_args()
    p = subprocess.run(a.command, capture_output=True, text=True, timeout=600, check=False)
    if p.returncode != 0:
        sys.stdout.write(p.stdout[-3000:])
        sys.exit(f"fw_e2e truth: {a.command[0]} exited with {p.returncode}")
    lines = p.stdout.splitlines()
    vals = {}
    for line in lines[lines.index("FWE2E BEGIN") + 1:]:
        if line.startswith("FWE2E END"):
            break
        key, kind, v = line.split()[:3]
        vals[key] = int(v) if kind == "i" else \
            struct.unpack("<d", struct.pack("<Q", int(v, 16)))[0]
    with open(a.truth, encoding="ascii") as f:
        truth = json.load(f)
    bad = 0
    for i, (tk, rk) in enumerate(PARAMS):
        est, sig, tru = vals[rk], vals[f"result.sigma.{i}"], truth["camera"][tk]
        z = (est - tru) / sig if sig > 0 else float("inf")
        ok = abs(z) <= TRUTH_K_SIGMA
        bad += 0 if ok else 1
        print(f"{tk}: {est:.9g} +- {sig:.3g}, truth {tru:.9g}: {z:+.2f} sigma "
              f"({'ok' if ok else 'FAIL'})")
    q = [vals[f"result.q_sg.{i}"] for i in range(4)]
    qt = truth["mounting_q_sg"]
    dot = abs(sum(x * y for x, y in zip(q, qt))) / math.sqrt(sum(x * x for x in qt))
    ang = 2.0 * math.acos(min(1.0, dot))
    smax = max(vals[f"result.mounting_sigma_rad.{i}"] for i in range(3))
    ok = ang <= TRUTH_K_SIGMA * smax
    bad += 0 if ok else 1
    print(f"mounting: {ang / math.pi * 648000:.2f} arcsec from truth, largest sigma "
          f"{smax / math.pi * 648000:.2f} arcsec ({'ok' if ok else 'FAIL'})")
    if vals["result.accepted"] != 1:
        print("not accepted")
        bad += 1
    print("fw_e2e truth: " + ("FAILED" if bad else f"PASS within {TRUTH_K_SIGMA:g} sigma"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
