#!/usr/bin/env python3
"""Integration test of `starcal calibrate` / `evaluate` through the CLI only.

Runs the installed-style binary on the independent simulator's paper_sample (read
unchanged) and checks: the exit codes of every outcome, report.json's CONVENTIONS §6
fields and types, sensor_calibrated.json, the plots, that DATASET is never written, and
the calibrated values against the simulation's truth.json in units of the reported σ.
Usage: test_calibrate_cli.py STARCAL_BIN SAMPLES_DIR SCRATCH_DIR
"""
import json
import math
import os
import shutil
import subprocess
import sys

TOL_SIGMA = 4.0           # calibrated value within 4 reported σ of truth (p > 0.9999 per value)
TOL_RESID_PX = 0.13       # residual RMS per axis at 0.1 px centroid noise
REPORT_KEYS = {"method": str, "status": str, "camera": dict, "sigma": dict,
               "mounting_q_sg": list, "mounting_sigma_rad": list, "mounting_mode": str,
               "residual_rms_px": list, "stars_used": int, "frames_used": int,
               "iterations": int, "accepted": bool, "flags": list, "reasons": list,
               "correlation": dict, "condition_number": (int, float)}
CAMERA_KEYS = ["cx", "cy", "x0_px", "y0_px", "f_mm", "q1", "q2", "p1", "p2"]
SIGMA_KEYS = ["cx", "cy", "f_mm", "q1", "q2", "p1", "p2"]

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(args):
    p = subprocess.run(args, capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout, p.stderr


def snapshot(d):
    out = {}
    for root, _, files in os.walk(d):
        for f in files:
            path = os.path.join(root, f)
            st = os.stat(path)
            out[path] = (st.st_size, st.st_mtime_ns)
    return out


def main():
    exe, samples, scratch = sys.argv[1:4]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    paper = os.path.join(samples, "paper_sample")
    before = snapshot(paper)

    rc, out, err = run([exe, "calibrate", "--help"])
    check(rc == 0 and "example" in out, "calibrate --help exits 0 with an example")

    # 1. Mounting estimated (default): accepted, values consistent with truth.
    o1 = os.path.join(scratch, "a", "b")  # parents created
    rc, out, err = run([exe, "calibrate", paper, "--out", o1])
    check(rc == 0, f"calibrate paper_sample exits 0 (got {rc}: {err.strip()[:200]})")
    rep = json.load(open(os.path.join(o1, "report.json")))
    for k, t in REPORT_KEYS.items():
        check(k in rep and isinstance(rep[k], t), f"report.json has {k} of type {t}")
    for k in CAMERA_KEYS:
        check(k in rep["camera"], f"report camera.{k}")
    for k in SIGMA_KEYS:
        check(k in rep["sigma"] and rep["sigma"][k] > 0, f"report sigma.{k} > 0")
    check(rep["method"] == "acfcm" and rep["mounting_mode"] == "estimate", "method/mounting_mode")
    check(rep["status"] == "converged" and rep["accepted"] is True, "converged and accepted")
    check(len(rep["mounting_q_sg"]) == 4 and rep["mounting_q_sg"][0] >= 0, "mounting q, qw >= 0")
    check(abs(math.sqrt(sum(x * x for x in rep["mounting_q_sg"])) - 1) < 1e-12, "unit mounting q")
    check(abs(rep["camera"]["x0_px"] - (rep["camera"]["cx"] - 511.5)) < 1e-9, "x0 = cx - (W-1)/2")
    check(rep["frames_used"] == 450 and rep["stars_used"] > 5000, "all frames used")
    check(all(r < TOL_RESID_PX for r in rep["residual_rms_px"]), "residual RMS near 0.1 px")
    names = rep["correlation"]["names"]
    m = rep["correlation"]["matrix"]
    check(len(m) == len(names) and all(abs(m[i][i] - 1) < 1e-9 for i in range(len(m))),
          "correlation matrix square with unit diagonal")
    truth = json.load(open(os.path.join(paper, "truth.json")))["camera"]
    for k in SIGMA_KEYS:
        z = (rep["camera"][k] - truth[k]) / rep["sigma"][k]
        check(abs(z) < TOL_SIGMA, f"{k} within {TOL_SIGMA} sigma of truth (z = {z:.2f})")
    cal = json.load(open(os.path.join(o1, "sensor_calibrated.json")))
    check(cal["camera"]["f_mm"] == rep["camera"]["f_mm"] and cal["width"] == 1024,
          "sensor_calibrated.json carries the calibrated camera")
    for png in ["residuals_map.png", "coverage.png", "residual_histograms.png", "correlation.png"]:
        p = os.path.join(o1, png)
        check(os.path.exists(p) and os.path.getsize(p) > 1000, f"plot {png}")
    rc, out, err = run([exe, "evaluate", paper, os.path.join(o1, "report.json")])
    check(rc == 0 and "cx" in out, "evaluate exits 0")
    # sensor_calibrated.json is a valid next input: calibrating again from it converges to
    # the same camera, and `accept` refuses it only because it is no improvement.
    o1b = os.path.join(scratch, "again")
    again = os.path.join(scratch, "again_data")
    shutil.copytree(paper, again)
    shutil.copy(os.path.join(o1, "sensor_calibrated.json"), os.path.join(again, "sensor.json"))
    rc, out, err = run([exe, "calibrate", again, "--out", o1b, "--no-plots", "--quiet"])
    repb = json.load(open(os.path.join(o1b, "report.json")))
    check(rc == 1 and repb["status"] == "converged" and repb["flags"] == ["no_improvement"],
          f"re-calibration from sensor_calibrated.json: only no_improvement ({repb['flags']})")
    for k in SIGMA_KEYS:
        check(abs(repb["camera"][k] - rep["camera"][k]) < 1e-2 * rep["sigma"][k],
              f"re-calibration reproduces {k} to 0.01 sigma")
    check(not os.path.exists(os.path.join(o1b, "coverage.png")), "--no-plots writes no plots")

    # 2. The wrong mounting held fixed: runs, refused with reasons (exit 1).
    o2 = os.path.join(scratch, "fixed")
    rc, out, err = run([exe, "calibrate", paper, "--out", o2, "--mounting", "fixed", "--no-plots"])
    rep2 = json.load(open(os.path.join(o2, "report.json")))
    check(rc == 1 and rep2["accepted"] is False and rep2["reasons"], "wrong fixed mounting refused")
    check(rep2["mounting_mode"] == "fixed" and rep2["mounting_sigma_rad"] == [0, 0, 0],
          "fixed mounting: sigma 0")
    check("NOT ACCEPTED" in out, "summary says not accepted")

    # 3. --json prints the report.
    o3 = os.path.join(scratch, "json")
    rc, out, err = run([exe, "calibrate", paper, "--out", o3, "--json", "--no-plots",
                        "--mounting", "prior=10"])
    check(json.loads(out)["mounting_mode"] == "prior", "--json prints report.json; prior mode")

    # 4. Bad input: exit 2 with a message naming the file.
    bad = os.path.join(scratch, "bad")
    shutil.copytree(paper, bad)
    with open(os.path.join(bad, "centroids.csv"), "r+") as f:
        f.truncate(1000)  # truncated mid-line
    rc, out, err = run([exe, "calibrate", bad, "--out", os.path.join(scratch, "x")])
    check(rc == 2 and "centroids.csv" in err, f"truncated centroids.csv -> exit 2 ({rc}, {err[:120]})")
    with open(os.path.join(bad, "centroids.csv"), "wb") as f:
        f.write(bytes(range(256)) * 4)
    rc, out, err = run([exe, "calibrate", bad, "--out", os.path.join(scratch, "x")])
    check(rc == 2 and "centroids.csv" in err, "binary centroids.csv -> exit 2")
    with open(os.path.join(bad, "centroids.csv"), "w") as f:
        f.write("frame,u_px,v_px,flux\n")
    rc, out, err = run([exe, "calibrate", bad, "--out", os.path.join(scratch, "x")])
    check(rc == 2, "centroids.csv without rows -> exit 2")
    rc, out, err = run([exe, "calibrate", os.path.join(scratch, "missing"), "--out", scratch])
    check(rc == 2 and "sensor.json" in err, "missing dataset -> exit 2")
    rc, out, err = run([exe, "calibrate", paper])
    check(rc == 2 and "--out" in err, "missing --out -> exit 2")
    rc, out, err = run([exe, "calibrate", paper, "--out", scratch, "--method", "nope"])
    check(rc == 2, "unknown method -> exit 2")

    check(snapshot(paper) == before, "DATASET is never written")
    print(f"{0 if failures else 1} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
