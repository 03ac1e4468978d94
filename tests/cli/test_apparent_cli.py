#!/usr/bin/env python3
"""`starcal calibrate` applies the apparent-direction corrections of CONVENTIONS §5.

Two noise-free simulated datasets (no centroid noise, no gyro noise or bias), each a
fast version of the paper's three-axis turn (150 frames):
  ground: a site and utc_t0 in sensor.json -> refraction at each frame's time;
  orbit:  a multi-row velocity.csv (circular low orbit) -> aberration with the velocity
          interpolated at each frame's time.
With the corrections the ACFCM (plain, mounting estimated) recovers the true camera to
the noise-free bounds of issue #8; with them removed from the dataset (site stripped;
velocity.csv deleted, leaving sensor.json's mid-time velocity) the result is measurably
wrong, so the test fails if the CLI ignores them.
Usage: test_apparent_cli.py STARCAL_BIN SCENARIO_DIR SCRATCH_DIR
"""
import json
import os
import shutil
import subprocess
import sys

TOL_PP_PX = 1e-3          # principal point, noise-free (issue #8)
TOL_F_MM = 1e-5           # focal length, noise-free (issue #8)
MIN_PP_ERR_NO_REFRACTION_PX = 1.0   # ground data without refraction: pp pulled > 1 px
MIN_RESID_RATIO_NO_VELOCITY = 10.0  # orbit data with the mid-time velocity only
TRUTH = {"x0_px": 5.0, "y0_px": -5.0, "f_mm": 25.6}

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(args):
    p = subprocess.run(args, capture_output=True, text=True, timeout=600)
    if p.returncode not in (0, 1):
        print(p.stdout, p.stderr)
    return p.returncode


def fast_turn(sc):
    sc["sensor"]["frames"] = 150
    sc["gyro"].update({"bias_deg_h": 0, "arw_deg_rth": 0})
    sc["centroids"] = {"noise_px": 0}
    sc["attitude"]["blend_s"] = 1
    sc["attitude"]["segments"] = [
        {"duration_s": 10, "rate_deg_s": [3, 0, 0]},
        {"duration_s": 10, "rate_deg_s": [0, 3, 0]},
        {"duration_s": 10, "rate_deg_s": [0, 0, 3]}]
    return sc


def calibrate(starcal, data, out):
    rc = run([starcal, "calibrate", data, "--method", "acfcm-plain", "--mounting", "estimate",
              "--out", out, "--no-plots", "--quiet"])
    with open(os.path.join(out, "report.json")) as f:
        return rc, json.load(f)


def main():
    starcal, scen_dir, scratch = sys.argv[1:4]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    with open(os.path.join(scen_dir, "paper.json")) as f:
        ground = fast_turn(json.load(f))
    ground["utc_t0"] = "2026-12-12T16:13:16Z"
    ground["site"] = {"lat_deg": 28.4222, "lon_deg": 114.1157, "height_m": 1389,
                      "pressure_hpa": 860, "temperature_c": 5}
    with open(os.path.join(scen_dir, "orbit.json")) as f:
        orbit = fast_turn(json.load(f))
    results = {}
    for name, sc in (("ground", ground), ("orbit", orbit)):
        path = os.path.join(scratch, name + ".json")
        with open(path, "w") as f:
            json.dump(sc, f)
        data = os.path.join(scratch, name)
        check(run([starcal, "simulate", "--scenario", path, "--out", data]) == 0,
              f"{name}: simulate")
        # The same data without the correction's inputs.
        stripped = data + "-stripped"
        shutil.copytree(data, stripped)
        if name == "ground":
            with open(os.path.join(stripped, "sensor.json")) as f:
                sj = json.load(f)
            check("site" in sj and "utc_t0" in sj, "ground: sensor.json has site and utc_t0")
            sj.pop("site", None)
            sj.pop("utc_t0", None)
            with open(os.path.join(stripped, "sensor.json"), "w") as f:
                json.dump(sj, f)
        else:
            vel = os.path.join(stripped, "velocity.csv")
            check(os.path.exists(vel), "orbit: velocity.csv written")
            with open(vel) as f:
                check(sum(1 for _ in f) > 3, "orbit: velocity.csv has several rows")
            os.remove(vel)
        results[name] = calibrate(starcal, data, data + "-out")
        results[name + "-stripped"] = calibrate(starcal, stripped, stripped + "-out")

    for name in ("ground", "orbit"):
        rc, rep = results[name]
        cam = rep["camera"]
        print(f"{name}: rc {rc} x0 {cam['x0_px']:.6f} y0 {cam['y0_px']:.6f} "
              f"f {cam['f_mm']:.8f} rms {rep['residual_rms_px']}")
        check(rc == 0 and rep["accepted"], f"{name}: accepted")
        for k, tol in (("x0_px", TOL_PP_PX), ("y0_px", TOL_PP_PX), ("f_mm", TOL_F_MM)):
            check(abs(cam[k] - TRUTH[k]) <= tol, f"{name}: {k} {cam[k]} within {tol} of truth")
    rc, rep = results["ground-stripped"]
    err = max(abs(rep["camera"]["x0_px"] - 5.0), abs(rep["camera"]["y0_px"] + 5.0))
    print(f"ground without refraction: pp error {err:.3f} px, rc {rc}")
    check(err > MIN_PP_ERR_NO_REFRACTION_PX, "ground: refraction matters (control)")
    r_with = max(results["orbit"][1]["residual_rms_px"])
    r_without = max(results["orbit-stripped"][1]["residual_rms_px"])
    print(f"orbit residual rms with velocity.csv {r_with:.2e}, mid-time velocity only "
          f"{r_without:.2e} px")
    check(r_without > MIN_RESID_RATIO_NO_VELOCITY * r_with, "orbit: velocity.csv matters (control)")
    if failures:
        print(f"{len(failures)} failure(s)")
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
