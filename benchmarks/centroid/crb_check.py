#!/usr/bin/env python3
"""Independent check of the centroid Cramér–Rao bound (CRB) used by test_centroid_stats.

Written from the model, not from tests/centroid/centroid_sim.hpp: numpy only, the
Fisher matrix by brute force (central differences of the expected image, no analytic
derivatives), inverted with numpy.linalg. Model of one star (CONVENTIONS §3 pixels):

    mu_ij = B + F * E(i; x, s) * E(j; y, s),
    E(i; c, s) = 1/2 [erf((i + 1/2 - c)/(sqrt2 s)) - erf((i - 1/2 - c)/(sqrt2 s))]

with pixel variance mu_ij + R^2 (Poisson shot noise of sky and star + Gaussian read
noise), I_ab = sum_ij (d mu/d a)(d mu/d b) / (mu + R^2), CRB_x = sqrt((I^-1)_xx).
SNR is the issue's: SNR = F / sqrt(F + 4 pi s^2 (B + R^2)).

Prints (numbers quoted in docs/centroid.md and benchmarks/centroid/RESULTS.md):
  1. the bound at SNR 50 for every choice of nuisance parameters (x alone; x, y;
     x, y, F; x, y, F, B; x, y, F, s, B), sigma 0.8 and 1.2, several sky/read levels;
  2. the exact Fisher information of one Poisson (x) Gaussian pixel against the
     1/(mu + R^2) used above;
  3. the SNR at which the bound equals the issue's quoted 0.015 / 0.0225 px.
Usage: python3 benchmarks/centroid/crb_check.py
"""
import math

import numpy as np

ERF = np.vectorize(math.erf)
PARAMS = ("x", "y", "F", "s", "B")


def pixel_frac(i, c, s):
    k = 1.0 / (math.sqrt(2.0) * s)
    return 0.5 * (ERF((i + 0.5 - c) * k) - ERF((i - 0.5 - c) * k))


def expected(p, gx, gy):
    x, y, flux, s, sky = p
    return sky + flux * pixel_frac(gx, x, s) * pixel_frac(gy, y, s)


def crb_x(p, read, free, half=12):
    """Bound on x with the parameters `free` (indices into PARAMS) unknown."""
    cx, cy = int(round(p[0])), int(round(p[1]))
    gx, gy = np.meshgrid(np.arange(cx - half, cx + half + 1), np.arange(cy - half, cy + half + 1))
    var = expected(p, gx, gy) + read * read
    d = []
    for a in free:
        h = 1e-5 if a in (0, 1) else 1e-5 * max(1.0, abs(p[a]))
        pp, pm = list(p), list(p)
        pp[a] += h
        pm[a] -= h
        d.append((expected(pp, gx, gy) - expected(pm, gx, gy)) / (2.0 * h))
    fim = np.array([[np.sum(da * db / var) for db in d] for da in d])
    return math.sqrt(np.linalg.inv(fim)[0, 0])


def flux_for_snr(snr, s, sky, read):
    a = snr * snr
    c = 4.0 * math.pi * s * s * (sky + read * read)
    return 0.5 * (a + math.sqrt(a * a + 4.0 * a * c))


PHASES = np.random.default_rng(5).uniform(-0.5, 0.5, (16, 2))


def crb_rms(s, flux, sky, read, free):
    """RMS over random pixel phases of the per-star bound (what the gate averages)."""
    return math.sqrt(np.mean([crb_x([50 + a, 50 + b, flux, s, sky], read, free) ** 2
                              for a, b in PHASES]))


def poisson_gauss_info(mu, read):
    """Exact Fisher information about mu of z = Poisson(mu) + N(0, read^2)."""
    kmax = int(mu + 12 * math.sqrt(mu) + 20)
    k = np.arange(kmax + 1)
    pk = np.exp(-mu + k * math.log(mu) - np.array([math.lgamma(v + 1.0) for v in k]))
    dpk = pk * (k / mu - 1.0)
    z = np.linspace(-8 * read, kmax + 8 * read, 40000)
    g = np.exp(-0.5 * ((z[:, None] - k[None, :]) / read) ** 2) / (math.sqrt(2 * math.pi) * read)
    p, dp = g @ pk, g @ dpk
    ok = p > 1e-300
    return float(np.sum(dp[ok] ** 2 / p[ok]) * (z[1] - z[0]))


def main():
    sets = [(0,), (0, 1), (0, 1, 2), (0, 1, 2, 4), (0, 1, 2, 3, 4)]
    print("1. CRB per axis [px] at SNR 50 (issue definition), RMS over 16 pixel phases")
    print("   unknowns:", " | ".join(",".join(PARAMS[i] for i in f) for f in sets))
    for sky, read in ((1e-6, 0.0), (5.0, 2.0), (20.0, 5.0), (100.0, 10.0)):
        for s in (0.8, 1.2):
            flux = flux_for_snr(50.0, s, sky, read)
            vals = [crb_rms(s, flux, sky, read, f) for f in sets]
            print(f"   B={sky:6.1f} R={read:4.1f} sigma={s}: F={flux:7.0f} e-  " +
                  "  ".join(f"{v:.4f}" for v in vals) +
                  f"   (sigma/SNR {s / 50:.4f}, sqrt(2) sigma/SNR {math.sqrt(2) * s / 50:.4f})")
    print("2. exact Poisson(x)Gaussian information x (mu + R^2), one pixel")
    for read in (2.0, 5.0):
        print(f"   R={read}: " + "  ".join(
            f"mu={mu}: {poisson_gauss_info(mu, read) * (mu + read * read):.4f}"
            for mu in (20, 50, 100, 300)))
    print("3. SNR (issue definition, B=20 e-/px, R=5 e-) at which the 5-parameter bound")
    print("   equals the issue's quoted values")
    for s, target in ((0.8, 0.015), (1.2, 0.0225)):
        lo, hi = 50.0, 100.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if crb_rms(s, flux_for_snr(mid, s, 20.0, 5.0), 20.0, 5.0, sets[-1]) > target:
                lo = mid
            else:
                hi = mid
        print(f"   sigma {s}: {target} px at SNR {0.5 * (lo + hi):.1f}; "
              f"sigma/SNR = {target} at SNR {s / target:.1f}")


if __name__ == "__main__":
    main()
