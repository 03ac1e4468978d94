#!/usr/bin/env python3
"""Real night-sky images (tests/data/real, MIT-licensed) through the CLI only.

Per dataset: `starcal centroid` on the images, `starcal identify` (no gyro: every frame
lost in space on its own) on those centroids, and the attitudes compared with the
astrometry.net reference solutions like for like: the reference WCS's directions of the
same spots fitted with the pinhole camera of sensor.json, the model the identification
reports with (reference.csv's q_SI is printed alongside). Then `starcal calibrate --method ba` over all frames of the
camera and its plate scale compared with the reference solutions' WCS scale, like for
like (see benchmarks/real/RESULTS.md): the BA camera is projected onto the WCS model
(TAN + order-2 SIP about the frame's CRPIX, linear least squares over a detector grid) and
that model's linear scale compared with the WCS scale. The paraxial scale 206264.8 pu/f
is reported as well. Finally one frame as a 16-bit TIFF (real_png_to_tiff16, OpenCV:
the same values in a 16-bit container) through centroid + identify must give the PNG's
result.

Usage: test_real_images.py STARCAL_BIN TIFF_TOOL REAL_DATA_DIR SCRATCH_DIR MODE [DATASET...]
MODE identify: only the identification goals count (rate and attitude error per frame);
MODE calibrate: the BA plate scale, the plots and the TIFF path count (identification
numbers are printed but not checked); MODE calibrate-no-tiff: the same without the TIFF path.
Prints one line of numbers per check (collected into benchmarks/real/RESULTS.md).
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np

ATT_FLOOR_ARCMIN = 1.0      # attitude error allowed regardless of the geometry (issue #6)
ATT_SIGMA = 5.0             # ... or 5 sigma of the frame's geometry
SCALE_TOL_REL = 0.005       # BA plate scale vs the reference solutions (issue #9)
REF_SIGMA_UNKNOWN_PX = 1.0  # reference fit noise where reference.csv gives none (granasat)
TIFF_TOL_PX = 1e-4          # 16-bit TIFF centroids vs the PNG's (same pixel values: float rounding only)
RAD2ARCSEC = 206264.80624709636
TIFF_TOL_ARCSEC = 0.01      # ... and their attitudes
TIFF_DATASET = "openstartracker_may8_0.1sec_gain40"  # its frame 0 goes through the TIFF path
DATASETS = ["granasat", "openstartracker_feb16", "openstartracker_may8_0.1sec_gain40"]
# Identification options per dataset (identify and calibrate alike). feb16's images are
# the source's processed copies (median of the set subtracted, clipped at 0, saturated
# cores; tests/data/real/README.md): their fluxes do not follow 10^(-0.4 m) (the matched
# stars scatter 0.7-1.7 mag about the relation), so the photometric check of the matches
# is configured off, as a user would for such data. Deciding that from the candidate's own
# matches was tried and admitted a wrong solution in lis10k (benchmarks/real/RESULTS.md).
ID_OPTIONS = {"openstartracker_feb16": ["--photometric-tol-mag", "0"]}
# Reference frames whose WCS does not fit the stars (benchmarks/real/RESULTS.md). Not an
# exclusion: for each, the test checks that the WCS misses the catalogue positions of our
# matched stars by a median above WCS_UNUSABLE_MIN_PX while the dataset's other reference
# frames' WCS hit theirs within WCS_USABLE_MAX_PX, and that the camera fitted to those other
# frames explains every match of this frame with its attitude alone (3 parameters) within
# CAMERA_EXPLAINS_MAX_PX; the attitude goal is then checked against the attitude the
# correct identification gives with the same camera (Wahba fit of the sensor.json pinhole
# directions of the spots to the Hipparcos-2 directions of their stars). granasat frame 13
# (vega): its WCS rests on 22 matched stars (the source's count) and has CRPIX at (1034, 530),
# near the right edge; it misses by up to 32 px in the left half (extrapolated SIP terms).
REF_WCS_UNUSABLE = {("granasat", 13)}
WCS_UNUSABLE_MIN_PX = 5.0     # median WCS-minus-catalogue offset that makes a reference unusable
WCS_USABLE_MAX_PX = 1.0       # ... and that the same dataset's usable references stay below
CAMERA_EXPLAINS_MAX_PX = 1.0  # largest residual of a frame's matches, attitude-only fit
CAMERA_FIT_ITERS = 30         # Gauss-Newton iterations (converges in < 10)
HIP2_ENV = "STARCAL_HIP2_DAT" # Hipparcos-2 (ESA I/311) for the catalogue directions

failures = []


COUNT_IDENTIFY = True


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)


def check_id(cond, what):
    """An identification goal: counts in MODE identify, printed only in MODE calibrate."""
    if COUNT_IDENTIFY:
        check(cond, what)
    else:
        print(("info ok:   " if cond else "info FAIL: ") + what)


def run(args, timeout=900):
    p = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def rot(q):
    """R(q) = (w^2 - |r|^2) E + 2 r r^T + 2 w [r x] of CONVENTIONS §2; R(q_SI) = C_SI,
    v_S = C_SI v_I. (An earlier version returned the transpose, C_IS: the error vector
    below was then expressed in I, and its test against the S-frame covariance mixed the
    weakly determined roll about +Z_S into the well determined axes.)"""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def err_vec(q_est, q_ref):
    """Error rotation vector dtheta [rad] (small) in S: C_est = exp([dtheta x]) C_ref, i.e.
    [dtheta x] ~ C_est C_ref^T - E (the attitude covariance's convention, docs/identify.md)."""
    e = rot(q_est) @ rot(q_ref).T
    return 0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])


def q_from_rot(c):
    """Unit quaternion q (qw >= 0) with rot(q) = c (c a proper rotation, trace > -1)."""
    w = 0.5 * math.sqrt(max(0.0, 1.0 + np.trace(c)))
    return np.array([w, (c[2, 1] - c[1, 2]) / (4 * w), (c[0, 2] - c[2, 0]) / (4 * w),
                     (c[1, 0] - c[0, 1]) / (4 * w)])


def wahba_svd(b_s, r_i):
    """C_SI minimising sum |b - C r|^2 over unit vectors (Markley's SVD solution of Wahba's
    problem, equal weights): B = sum b r^T = U S V^T, C = U diag(1, 1, det U det V) V^T."""
    u, _, vt = np.linalg.svd(np.einsum("ni,nj->ij", b_s, r_i))
    return u @ np.diag([1.0, 1.0, np.linalg.det(u) * np.linalg.det(vt)]) @ vt


def wcs_pix_to_dir(cards, u, v):
    """Sky unit vectors (I) of 0-based pixels (u, v) through a TAN-SIP WCS (FITS paper II and
    the SIP convention, Shupe et al. 2005): p = pixel + 1 - CRPIX; p' = p + A/B(p);
    (xi, eta) = CD p' [deg] are the gnomonic coordinates towards east and north about CRVAL
    (LONPOLE 180); direction = normalise(c + xi e_east + eta e_north)."""
    if not cards["CTYPE1"].startswith("RA---TAN") or float(cards.get("LONPOLE", 180)) != 180.0:
        raise ValueError("only TAN(-SIP) with LONPOLE 180 is handled")
    p1 = np.asarray(u, float) + 1.0 - float(cards["CRPIX1"])
    p2 = np.asarray(v, float) + 1.0 - float(cards["CRPIX2"])
    f1, f2 = p1.copy(), p2.copy()
    for key, val in cards.items():
        for prefix, out in (("A_", f1), ("B_", f2)):
            if key.startswith(prefix) and key.count("_") == 2 and "ORDER" not in key:
                i, j = (int(t) for t in key[2:].split("_"))
                out += float(val) * p1 ** i * p2 ** j
    d2r = math.pi / 180.0
    xi = d2r * (float(cards["CD1_1"]) * f1 + float(cards["CD1_2"]) * f2)
    eta = d2r * (float(cards["CD2_1"]) * f1 + float(cards["CD2_2"]) * f2)
    a, d = d2r * float(cards["CRVAL1"]), d2r * float(cards["CRVAL2"])
    c = np.array([math.cos(d) * math.cos(a), math.cos(d) * math.sin(a), math.sin(d)])
    east = np.array([-math.sin(a), math.cos(a), 0.0])
    north = np.array([-math.sin(d) * math.cos(a), -math.sin(d) * math.sin(a), math.cos(d)])
    s = c[None, :] + np.outer(xi, east) + np.outer(eta, north)
    return s / np.linalg.norm(s, axis=1, keepdims=True)


def unproject_pinhole(u, v, sensor):
    c = sensor["camera"]
    pu, pv = sensor["pitch_mm"]
    s = np.array([(u - c["cx"]) * pu, (v - c["cy"]) * pv, c["f_mm"]])
    return s / np.linalg.norm(s)


def geometry_cov(dirs, sigma_px, f_px):
    """Attitude error covariance in S of a q-method fit to unit vectors with isotropic
    angular noise sigma_px / f_px (Shuster's QUEST covariance: (sum (I - s s^T)/s^2)^-1)."""
    sig = sigma_px / f_px
    info = np.zeros((3, 3))
    for s in dirs:
        info += (np.eye(3) - np.outer(s, s)) / sig ** 2
    return np.linalg.inv(info)


def hip2_directions(hips, epoch_jyear):
    """Unit vectors (ICRS) of Hipparcos-2 stars at epoch_jyear: hip2.dat columns RArad,
    DErad (J1991.25), pmRA (mu_alpha*, mas/yr), pmDE, propagated linearly (parallax and
    radial velocity neglected: < 0.1" over 30 years for these stars, 77"/px)."""
    path = os.environ.get(HIP2_ENV, "")
    if not path or not os.path.exists(path):
        return None
    out = {}
    mas = math.pi / (180.0 * 3600e3)
    dt = epoch_jyear - 1991.25
    with open(path) as f:
        for line in f:
            h = int(line[0:6])
            if h in hips:
                ra, de = float(line[15:28]), float(line[29:42])
                de2 = de + float(line[60:68]) * mas * dt
                ra2 = ra + float(line[51:59]) * mas * dt / math.cos(de)
                out[h] = np.array([math.cos(de2) * math.cos(ra2), math.cos(de2) * math.sin(ra2),
                                   math.sin(de2)])
    return out


def rotvec(w):
    """Rodrigues: rotation matrix exp([w x])."""
    th = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-15:
        return np.eye(3) + k
    return np.eye(3) + math.sin(th) / th * k + (1.0 - math.cos(th)) / th ** 2 * k @ k


def project_radial(c_si, r_i, cam):
    """Pixels of catalogue directions r_i through C_SI and a radial camera (f, cx, cy, k1,
    k2) [px]: x = f xb (1 + k1 rho^2 + k2 rho^4) + cx with xb, yb the gnomonic coordinates
    (CONVENTIONS §4 with q1 = k1/f^2, q2 = k2/f^4, no tangential terms)."""
    f, cx, cy, k1, k2 = cam
    s = r_i @ c_si.T
    x, y = s[:, 0] / s[:, 2], s[:, 1] / s[:, 2]
    rho2 = x * x + y * y
    g = 1.0 + k1 * rho2 + k2 * rho2 * rho2
    return np.stack([f * x * g + cx, f * y * g + cy], axis=1)


def fit_radial_camera(frames, sensor, cam0, fit_camera):
    """Gauss-Newton (forward-difference Jacobian) of per-frame attitudes (rotation vectors
    about the pinhole Wahba start) and, with fit_camera, one shared radial camera, to the
    matched pixels. frames: list of (uv [n, 2], r_i [n, 3]). Returns (camera, RMS px of
    |residual|, largest |residual| px)."""
    starts = [wahba_svd(np.array([unproject_pinhole(u, v, sensor) for u, v in uv]), r)
              for uv, r in frames]
    nf = len(frames)

    def resid(p):
        cam = p[3 * nf:] if fit_camera else cam0
        return np.concatenate([(project_radial(rotvec(p[3 * i:3 * i + 3]) @ starts[i], r, cam)
                                - uv).ravel() for i, (uv, r) in enumerate(frames)])

    p = np.concatenate([np.zeros(3 * nf), np.array(cam0, float) if fit_camera else []])
    for _ in range(CAMERA_FIT_ITERS):
        e = resid(p)
        jac = np.zeros((e.size, p.size))
        for j in range(p.size):
            h = 1e-7 * max(1.0, abs(p[j]))
            q = p.copy()
            q[j] += h
            jac[:, j] = (resid(q) - e) / h
        dp = np.linalg.lstsq(jac, -e, rcond=None)[0]
        p = p + dp
        if np.max(np.abs(dp)) < 1e-10:
            break
    e = resid(p).reshape(-1, 2)
    n = np.hypot(e[:, 0], e[:, 1])
    return (p[3 * nf:] if fit_camera else np.array(cam0, float)), math.sqrt(float(np.mean(n * n))), float(n.max())


def wcs_catalog_offset_px(wcs, uv, r_i, scale_arcsec_px):
    """Angles between the WCS directions of pixels uv and the catalogue directions r_i, in
    px of the WCS scale."""
    d = wcs_pix_to_dir(wcs, uv[:, 0], uv[:, 1])
    return np.degrees(np.arccos(np.clip(np.sum(d * r_i, axis=1), -1.0, 1.0))) * 3600.0 / scale_arcsec_px


def unusable_reference(name, ds, sensor, refs, fr, matches):
    """The checks of REF_WCS_UNUSABLE (above) for frame fr. Returns the reference attitude
    q_SI to check the goal against (the correct identification with the sensor.json
    camera), or None when a check fails."""
    def frame_data(k):
        rows = [m for m in matches if int(m["frame"]) == k]
        return (np.array([(float(m["u_px"]), float(m["v_px"])) for m in rows]),
                [int(m["hip"]) for m in rows])
    others = [int(r["frame"]) for r in refs
              if int(r["frame"]) != fr and (name, int(r["frame"])) not in REF_WCS_UNUSABLE]
    data = {k: frame_data(k) for k in [fr] + others}
    hips = {h for _, hs in data.values() for h in hs}
    dirs = hip2_directions(hips, float(sensor["catalog_epoch_jyear"]))
    if dirs is None or any(h not in dirs for h in hips):
        check_id(False, f"{name}: frame {fr}: Hipparcos-2 directions of its matched stars "
                 f"(env {HIP2_ENV} = hip2.dat)")
        return None
    by_frame = {int(r["frame"]): r for r in refs}
    ok = True
    fits = []
    for k in [fr] + others:
        uv, hs = data[k]
        r_i = np.array([dirs[h] for h in hs])
        ref = by_frame[k]
        off = wcs_catalog_offset_px(read_wcs(os.path.join(ds, ref["wcs_file"])), uv, r_i,
                                    float(ref["scale_arcsec_px"]))
        med = float(np.median(off)) if len(off) else float("nan")
        good = med >= WCS_UNUSABLE_MIN_PX if k == fr else med <= WCS_USABLE_MAX_PX
        check_id(good, f"{name}: frame {k} reference WCS minus catalogue at our {len(off)} "
                 f"matched stars: median {med:.2f} px, max {float(np.max(off)):.2f} px "
                 + (f"(unusable: >= {WCS_UNUSABLE_MIN_PX} px)" if k == fr
                    else f"(usable: <= {WCS_USABLE_MAX_PX} px)"))
        ok = ok and good
        if k != fr:
            fits.append((uv, r_i))
    if not fits:
        check_id(False, f"{name}: frame {fr}: no usable reference frame to fit the camera on")
        return None
    f_px = sensor["camera"]["f_mm"] / (0.5 * sum(sensor["pitch_mm"]))
    cam0 = [f_px, sensor["camera"]["cx"], sensor["camera"]["cy"], 0.0, 0.0]
    cam, rms, mx = fit_radial_camera(fits, sensor, cam0, True)
    uv, hs = data[fr]
    r_i = np.array([dirs[h] for h in hs])
    _, rms13, mx13 = fit_radial_camera([(uv, r_i)], sensor, list(cam), False)
    _, rms_own, mx_own = fit_radial_camera([(uv, r_i)], sensor, cam0, True)
    print(f"info: {name}: camera of frames {others} (our matches, Hipparcos-2): f {cam[0]:.1f} px, "
          f"c ({cam[1]:.1f}, {cam[2]:.1f}), k1 {cam[3]:.4f}, k2 {cam[4]:.3f}, RMS {rms:.3f} px, "
          f"max {mx:.3f} px; frame {fr} with its own camera: RMS {rms_own:.3f} px, max {mx_own:.3f} px")
    good = mx13 <= CAMERA_EXPLAINS_MAX_PX
    check_id(good, f"{name}: frame {fr}: the camera of frames {others} explains all {len(hs)} "
             f"matches with the attitude alone: RMS {rms13:.3f} px, max {mx13:.3f} px "
             f"(<= {CAMERA_EXPLAINS_MAX_PX} px)")
    if not (ok and good):
        return None
    b_s = np.array([unproject_pinhole(u, v, sensor) for u, v in uv])
    return q_from_rot(wahba_svd(b_s, r_i))


def check_identify(name, ds, work, exe):
    sensor = json.load(open(os.path.join(ds, "sensor.json")))
    pitch = 0.5 * (sensor["pitch_mm"][0] + sensor["pitch_mm"][1])
    f_px = sensor["camera"]["f_mm"] / pitch
    copy = os.path.join(work, "dataset")
    shutil.copytree(ds, copy)
    for extra in ("matches.csv",):  # source files the tools must not see
        if os.path.exists(os.path.join(copy, extra)):
            os.remove(os.path.join(copy, extra))
    rc, out, err = run([exe, "centroid", copy, "--out", os.path.join(work, "centroid")])
    check(rc == 0, f"{name}: centroid exits 0 ({err.strip()[:200]})")
    shutil.copy(os.path.join(work, "centroid", "centroids.csv"), copy)
    rc, out, err = run([exe, "identify", copy, "--out", os.path.join(work, "identify")] +
                       ID_OPTIONS.get(name, []))
    print(out.strip())
    check(rc == 0, f"{name}: identify exits 0 ({err.strip()[:200]})")
    atts = {int(r["frame"]): r for r in read_csv(os.path.join(work, "identify", "attitudes.csv"))}
    matches = read_csv(os.path.join(work, "identify", "matches.csv"))
    refs = read_csv(os.path.join(ds, "reference.csv"))
    n_ok = 0
    n_ok_csv = 0
    for ref in refs:
        fr = int(ref["frame"])
        a = atts.get(fr)
        if a is None or a["status"] != "ok":
            check_id(False, f"{name}: frame {fr} identified")
            continue
        q_est = np.array([float(a[k]) for k in ("qw", "qx", "qy", "qz")])
        q_csv = np.array([float(ref[k]) for k in ("qw", "qx", "qy", "qz")])
        uv = np.array([(float(m["u_px"]), float(m["v_px"])) for m in matches
                       if int(m["frame"]) == fr])
        dirs = [unproject_pinhole(u, v, sensor) for u, v in uv]
        # The reference attitude like for like: the reference WCS's sky directions of the
        # same spots, fitted with the same pinhole camera (sensor.json) that identify reports
        # with (issue #6: "the attitude that the correct identification gives with the same,
        # uncalibrated camera model"). reference.csv's q_SI instead takes +X_S along the
        # WCS's u axis at the centre pixel; where CD is skewed or the SIP terms shear there
        # (may8 frame 4: CD columns 16' off perpendicular) that axis is up to 9' in roll from
        # any orthogonal fit of the same stars (benchmarks/real/RESULTS.md). Both are printed;
        # the goal is checked on the like-for-like one.
        wcs = read_wcs(os.path.join(ds, ref["wcs_file"]))
        q_ref = q_from_rot(wahba_svd(np.array(dirs), wcs_pix_to_dir(wcs, uv[:, 0], uv[:, 1])))
        ref_what = "the reference WCS (same spots, same camera)"
        if (name, fr) in REF_WCS_UNUSABLE:
            if not COUNT_IDENTIFY:
                print(f"info: {name}: frame {fr}: reference WCS unusable (checked in MODE identify)")
                continue
            q_ref = unusable_reference(name, ds, sensor, refs, fr, matches)
            if q_ref is None:
                continue
            ref_what = ("the correct identification with the same camera (Hipparcos-2; the "
                        "reference WCS is unusable here)")
        # The frame's geometry: its matched stars with the reference fit's residual as the
        # per-axis noise (the reference is itself a fit at that level).
        # granasat's reference has no residual (no matched list): REF_SIGMA_UNKNOWN_PX.
        rr = float(ref["resid_rms_px"])
        sigma_px = max(rr, 0.3) if math.isfinite(rr) else REF_SIGMA_UNKNOWN_PX
        cov = geometry_cov(dirs, sigma_px, f_px)
        res = {}
        for tag, q in (("wcs", q_ref), ("csv", q_csv)):
            d = err_vec(q_est, q)
            mahal = math.sqrt(float(d @ np.linalg.solve(cov, d)))
            ang_arcmin = np.linalg.norm(d) * RAD2ARCSEC / 60.0
            res[tag] = (ang_arcmin <= ATT_FLOOR_ARCMIN or mahal <= ATT_SIGMA,
                        f"{ang_arcmin:.3f}' (cross-boresight {math.hypot(d[0], d[1]) * RAD2ARCSEC:.1f}\", "
                        f"roll {abs(d[2]) * RAD2ARCSEC:.1f}\") = {mahal:.2f} sigma of its geometry")
        n_ok += res["wcs"][0]
        n_ok_csv += res["csv"][0]
        check_id(res["wcs"][0], f"{name}: frame {fr} n_matched {a['n_matched']} attitude error "
                 f"vs {ref_what} {res['wcs'][1]}")
        print(f"info {'ok' if res['csv'][0] else 'FAIL'}: {name}: frame {fr} vs reference.csv "
              f"q_SI {res['csv'][1]}")
    print(f"RESULT identify {name}: {n_ok}/{len(refs)} reference frames identified within "
          f"max(1', 5 sigma) of the reference WCS, or where it is checked unusable of the correct "
          f"identification ({n_ok_csv}/{len(refs)} of reference.csv's "
          f"q_SI); {sum(1 for r in atts.values() if r['status'] == 'ok')}/"
          f"{len(atts)} frames solved in all")
    return copy


def read_wcs(path):
    cards = {}
    with open(path, "rb") as f:
        data = f.read().decode("ascii", "replace")
    for i in range(0, len(data), 80):
        c = data[i:i + 80]
        if "=" in c[:10]:
            k = c[:8].strip()
            v = c[10:].split("/")[0].strip().strip("'").strip()
            cards[k] = v
    return cards


def ba_unproject(u, v, cam, pu, pv):
    """CONVENTIONS §4 inverse: pixel -> unit direction in S (fixed-point on the distortion)."""
    xd = (u - cam["cx"]) * pu
    yd = (v - cam["cy"]) * pv
    xb, yb = xd.copy(), yd.copy()
    for _ in range(50):
        r2 = xb * xb + yb * yb
        dx = xb * (cam["q1"] * r2 + cam["q2"] * r2 * r2) + cam["p1"] * (r2 + 2 * xb * xb) + \
            2 * cam["p2"] * xb * yb
        dy = yb * (cam["q1"] * r2 + cam["q2"] * r2 * r2) + cam["p2"] * (r2 + 2 * yb * yb) + \
            2 * cam["p1"] * xb * yb
        xb, yb = xd - dx, yd - dy
    s = np.stack([xb, yb, np.full_like(xb, cam["f_mm"])], axis=-1)
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def wcs_equivalent_scale(cam, sensor, crpix_u, crpix_v):
    """Linear scale ["/px] that a TAN + order-2 SIP fit about (crpix_u, crpix_v) gives when
    the sky is imaged by the camera `cam`: tangent-plane coordinates xi of a 41 x 31 grid of
    detector pixels (about the direction of the CRPIX pixel), regressed on the pixel offsets
    p and their quadratic terms (SIP: xi = CD (p + A2(p)), no constant); scale =
    sqrt|det CD|."""
    pu, pv = sensor["pitch_mm"]
    W, H = sensor["width"], sensor["height"]
    uu, vv = np.meshgrid(np.linspace(0, W - 1, 41), np.linspace(0, H - 1, 31))
    uu, vv = uu.ravel(), vv.ravel()
    s = ba_unproject(uu, vv, cam, pu, pv)
    d0 = ba_unproject(np.array([crpix_u]), np.array([crpix_v]), cam, pu, pv)[0]
    e1 = np.cross([0.0, 1.0, 0.0], d0)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d0, e1)
    z = s @ d0
    xi = np.stack([s @ e1 / z, s @ e2 / z], axis=-1)
    px, py = uu - crpix_u, vv - crpix_v
    A = np.stack([px, py, px * px, px * py, py * py], axis=-1)
    coef, *_ = np.linalg.lstsq(A, xi, rcond=None)
    cd = coef[:2, :].T
    return math.sqrt(abs(np.linalg.det(cd))) * RAD2ARCSEC


def check_calibrate(name, ds, copy, work, exe):
    sensor = json.load(open(os.path.join(ds, "sensor.json")))
    pitch = 0.5 * (sensor["pitch_mm"][0] + sensor["pitch_mm"][1])
    refs = read_csv(os.path.join(ds, "reference.csv"))
    out = os.path.join(work, "ba")
    rc, so, se = run([exe, "calibrate", copy, "--method", "ba", "--out", out] +
                     ID_OPTIONS.get(name, []))
    print(so.strip())
    if not os.path.exists(os.path.join(out, "report.json")):
        check(False, f"{name}: calibrate --method ba wrote report.json (rc {rc}: {se.strip()[:300]})")
        return
    rep = json.load(open(os.path.join(out, "report.json")))
    cam = rep["camera"]
    check(rep["status"] == "converged", f"{name}: BA status {rep['status']} (rc {rc}), "
          f"frames_used {rep['frames_used']}, stars_used {rep['stars_used']}, "
          f"residual RMS {rep['residual_rms_px']} px, flags {rep['flags']}")
    ref_scales = [float(r["scale_arcsec_px"]) for r in refs]
    ref_mean = sum(ref_scales) / len(ref_scales)
    paraxial = RAD2ARCSEC * pitch / cam["f_mm"]
    eq = []
    for r in refs:
        w = read_wcs(os.path.join(ds, r["wcs_file"]))
        eq.append(wcs_equivalent_scale(cam, sensor, float(w["CRPIX1"]) - 1.0,
                                       float(w["CRPIX2"]) - 1.0) / float(r["scale_arcsec_px"]))
    eq_rel = sum(eq) / len(eq) - 1.0
    k1 = cam["q1"] * cam["f_mm"] ** 2
    print(f"RESULT ba {name}: f/pitch {cam['f_mm'] / pitch:.1f} px +- "
          f"{rep['sigma']['f_mm'] / pitch:.1f}, paraxial scale {paraxial:.4f}\"/px, reference "
          f"mean {ref_mean:.4f}\"/px (paraxial {100 * (paraxial / ref_mean - 1):+.3f} %), "
          f"WCS-equivalent scale of the BA camera {100 * eq_rel:+.3f} % from the reference WCS "
          f"(mean over {len(eq)} frames), k1 = q1 f^2 = {k1:.4g}, cx {cam['cx']:.1f} "
          f"cy {cam['cy']:.1f}, residual RMS {rep['residual_rms_px']} px")
    check(abs(eq_rel) <= SCALE_TOL_REL,
          f"{name}: BA WCS-equivalent plate scale within {100 * SCALE_TOL_REL:.1f} % of the "
          f"reference ({100 * eq_rel:+.3f} %)")
    for p in ("residuals_map.png", "residual_histograms.png"):
        check(os.path.getsize(os.path.join(out, p)) > 1000, f"{name}: plot {p} written")


def check_tiff(ds, work, exe, tiff_tool):
    frames = read_csv(os.path.join(ds, "frames.csv"))
    png = os.path.join(work, "png")
    tif = os.path.join(work, "tif")
    for d, ext in ((png, ".png"), (tif, ".tif")):
        os.makedirs(os.path.join(d, "images"))
        shutil.copy(os.path.join(ds, "sensor.json"), d)
        with open(os.path.join(d, "frames.csv"), "w") as f:
            f.write("frame,t_s,image\n")
            img = os.path.splitext(frames[0]["image"])[0] + ext
            f.write(f"{frames[0]['frame']},0,{img}\n")
        src = os.path.join(ds, frames[0]["image"])
        if ext == ".png":
            shutil.copy(src, os.path.join(d, img))
        else:
            rc, _, err = run([tiff_tool, src, os.path.join(d, img)])
            check(rc == 0, f"16-bit TIFF written ({err.strip()})")
    res = {}
    for d in (png, tif):
        # Saturation defaults to the full scale of the image depth; the sensor behind the
        # TIFF still saturates at 255 ADU, so say so.
        floor = ["--saturation", "255"] if d == tif else []
        rc, _, err = run([exe, "centroid", d, "--out", d + "_c"] + floor)
        check(rc == 0, f"centroid {os.path.basename(d)} exits 0 ({err.strip()[:200]})")
        shutil.copy(os.path.join(d + "_c", "centroids.csv"), d)
        rc, _, err = run([exe, "identify", d, "--out", d + "_i"])
        res[d] = (read_csv(os.path.join(d, "centroids.csv")),
                  read_csv(os.path.join(d + "_i", "attitudes.csv")))
    (cp, ap), (ct, at) = res[png], res[tif]
    check(len(cp) == len(ct) and len(cp) > 0, f"TIFF: {len(ct)} spots, PNG: {len(cp)} spots")
    if len(cp) == len(ct):
        dmax = max(max(abs(float(a["u_px"]) - float(b["u_px"])),
                       abs(float(a["v_px"]) - float(b["v_px"]))) for a, b in zip(cp, ct))
        check(dmax <= TIFF_TOL_PX, f"TIFF centroids equal the PNG's within {TIFF_TOL_PX} px "
              f"(largest difference {dmax:.2e} px)")
    check(ap[0]["status"] == "ok" and at[0]["status"] == "ok", "TIFF and PNG frame identified")
    if ap[0]["status"] == "ok" and at[0]["status"] == "ok":
        qa = np.array([float(ap[0][k]) for k in ("qw", "qx", "qy", "qz")])
        qt = np.array([float(at[0][k]) for k in ("qw", "qx", "qy", "qz")])
        ang = np.linalg.norm(err_vec(qt, qa)) * RAD2ARCSEC
        check(ang <= TIFF_TOL_ARCSEC, f"TIFF attitude equals the PNG's ({ang:.2e}\")")


def main():
    global COUNT_IDENTIFY
    exe, tiff_tool, data, scratch, mode = sys.argv[1:6]
    names = sys.argv[6:] or DATASETS
    COUNT_IDENTIFY = mode == "identify"
    with_tiff = mode == "calibrate"
    if mode == "calibrate-no-tiff":
        mode = "calibrate"
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    for name in names:
        ds = os.path.join(data, name)
        work = os.path.join(scratch, name)
        os.makedirs(work)
        copy = check_identify(name, ds, work, exe)
        if mode == "calibrate":
            check_calibrate(name, ds, copy, work, exe)
    if with_tiff:
        ds0 = os.path.join(scratch, names[0], "dataset")
        for cmd in (["identify", ds0, "--out", os.path.join(scratch, "bad_id")],
                    ["calibrate", ds0, "--method", "ba", "--out", os.path.join(scratch, "bad_ba")]):
            for v in ("-0.5", "11", "x"):
                rc, _, err = run([exe] + cmd + ["--photometric-tol-mag", v])
                check(rc == 2 and "photometric-tol-mag" in err,
                      f"{cmd[0]} --photometric-tol-mag {v}: exit 2 naming the option ({rc})")
        check_tiff(os.path.join(data, TIFF_DATASET), os.path.join(scratch, "tiff"),
                   exe, tiff_tool)
    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
