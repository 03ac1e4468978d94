#!/usr/bin/env python3
"""Determinism (issue #10): `starcal calibrate` twice on the same dataset gives
bit-identical report.json and sensor_calibrated.json (no time stamps, no uninitialised
bytes, no order dependence on addresses).
Usage: test_determinism.py STARCAL_BIN DATASET SCRATCH_DIR
"""
import filecmp
import os
import shutil
import subprocess
import sys

OUTPUTS = ["report.json", "sensor_calibrated.json"]


def main():
    exe, ds, scratch = sys.argv[1:4]
    shutil.rmtree(scratch, ignore_errors=True)
    outs = []
    for run in ("a", "b"):
        o = os.path.join(scratch, run)
        p = subprocess.run([exe, "calibrate", ds, "--out", o, "--no-plots", "--quiet"],
                           capture_output=True, text=True, timeout=600)
        if p.returncode not in (0, 1):
            print(f"FAIL: calibrate exit {p.returncode}: {p.stderr[-300:]}")
            return 1
        outs.append(o)
    bad = [f for f in OUTPUTS
           if not filecmp.cmp(os.path.join(outs[0], f), os.path.join(outs[1], f), shallow=False)]
    for f in bad:
        print(f"FAIL: {f} differs between two runs")
    for f in OUTPUTS:
        print(f"{f}: {os.path.getsize(os.path.join(outs[0], f))} bytes, "
              f"{'identical' if f not in bad else 'DIFFERENT'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
