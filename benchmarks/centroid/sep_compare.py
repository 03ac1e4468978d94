#!/usr/bin/env python3
"""SEP (the SExtractor library, PyPI `sep`) on the frames written by centroid_accuracy,
as the issue's second reference: sep.Background, sep.extract (SExtractor defaults: 3x3
Gaussian filter, thresh 1.5 x global RMS, minarea 5), then sep.winpos with
sig = 2/2.35 x flux_radius(0.5), the SExtractor XWIN/YWIN recipe. Benchmark only: never
used by lib/ or the tests.

    python3 sep_compare.py OUTDIR      # OUTDIR of `centroid_accuracy OUTDIR`

Writes OUTDIR/sep_stats.csv (same columns as stats.csv) and prints a side-by-side table
of completeness, RMS/CRB and false detections for SNR >= 50 (all cells go to the CSV),
and SEP's found/false counts on the 1 Mpx frame with 50 hot pixels (frames/hot_1mpx).
"""
import csv
import glob
import math
import os
import sys

import numpy as np
import sep

MATCH_PX = 1.5


def match(truth, det):
    """Greedy nearest matching (as tests/centroid/centroid_sim.hpp)."""
    used = [False] * len(det)
    idx = []
    for (u, v) in truth:
        best, bi = MATCH_PX * MATCH_PX, -1
        for j, (x, y) in enumerate(det):
            if used[j]:
                continue
            d2 = (x - u) ** 2 + (y - v) ** 2
            if d2 <= best:
                best, bi = d2, j
        if bi >= 0:
            used[bi] = True
        idx.append(bi)
    return idx, used.count(False)


def run_sep(data):
    bkg = sep.Background(data)
    sub = data - bkg
    objs = sep.extract(sub, 1.5, err=bkg.globalrms)
    if len(objs) == 0:
        return []
    r50, _ = sep.flux_radius(sub, objs['x'], objs['y'], 6.0 * objs['a'], 0.5,
                             normflux=objs['flux'], subpix=5)
    sig = 2.0 / 2.35 * np.maximum(r50, 0.3)
    xw, yw, _ = sep.winpos(sub, objs['x'], objs['y'], sig)
    return list(zip(xw.tolist(), yw.tolist()))


def main():
    out = sys.argv[1]
    cells = {}
    for tpath in sorted(glob.glob(os.path.join(out, 'frames', 's*_snr*_*.csv'))):
        name = os.path.basename(tpath)[:-4]
        sg = float(name.split('_')[0][1:])
        snr = float(name.split('_')[1][3:])
        rows = list(csv.DictReader(open(tpath)))
        w, h = int(rows[0]['width']), int(rows[0]['height'])
        data = np.fromfile(tpath[:-4] + '.u16', dtype='<u2').reshape(h, w).astype(np.float64)
        truth = [(float(r['u_px']), float(r['v_px'])) for r in rows]
        crb = [0.5 * (float(r['crb_u_px']) ** 2 + float(r['crb_v_px']) ** 2) for r in rows]
        det = run_sep(data)
        idx, n_false = match(truth, det)
        c = cells.setdefault((sg, snr), dict(n=0, found=0, se=0.0, s=0.0, crb2=0.0, false=0))
        c['false'] += n_false
        for (u, v), j, cb in zip(truth, idx, crb):
            c['n'] += 1
            c['crb2'] += cb
            if j < 0:
                continue
            c['found'] += 1
            eu, ev = det[j][0] - u, det[j][1] - v
            c['se'] += 0.5 * (eu * eu + ev * ev)
            c['s'] += 0.5 * (eu + ev)
    with open(os.path.join(out, 'sep_stats.csv'), 'w') as f:
        f.write('sigma_px,snr,method,found,rms_px,crb_px,bias_px,false_spots\n')
        for (sg, snr), c in sorted(cells.items()):
            rms = math.sqrt(c['se'] / c['found']) if c['found'] else 0.0
            bias = c['s'] / c['found'] if c['found'] else 0.0
            f.write('%.1f,%.0f,sep_winpos,%.4f,%.6f,%.6f,%.6f,%d\n' % (
                sg, snr, c['found'] / c['n'], rms, math.sqrt(c['crb2'] / c['n']), bias, c['false']))
    ours = {}
    for r in csv.DictReader(open(os.path.join(out, 'stats.csv'))):
        ours[(float(r['sigma_px']), float(r['snr']), r['method'])] = r
    print('SNR >= 50 cells: completeness / RMS per axis over the Cramer-Rao bound / false')
    print('%5s %5s | %-22s | %-22s | %-22s' % ('sigma', 'SNR', 'starcal fit', 'OpenCV moments',
                                              'SEP winpos'))
    for (sg, snr), c in sorted(cells.items()):
        if snr < 50:
            continue
        crb = math.sqrt(c['crb2'] / c['n'])
        rms = math.sqrt(c['se'] / c['found']) if c['found'] else float('nan')
        cols = []
        for m in ('starcal_fit', 'opencv_moments'):
            r = ours[(sg, snr, m)]
            cols.append('%.3f %5.2fx %4s' % (float(r['found']), float(r['rms_px']) / float(r['crb_px']),
                                             r['false_spots']))
        cols.append('%.3f %5.2fx %4d' % (c['found'] / c['n'], rms / crb, c['false']))
        print('%5.1f %5.0f | %-22s | %-22s | %-22s' % (sg, snr, *cols))
    hot = os.path.join(out, 'frames', 'hot_1mpx.u16')
    if os.path.exists(hot):
        rows = list(csv.DictReader(open(hot[:-4] + '.csv')))
        w, h = int(rows[0]['width']), int(rows[0]['height'])
        data = np.fromfile(hot, dtype='<u2').reshape(h, w).astype(np.float64)
        truth = [(float(r['u_px']), float(r['v_px'])) for r in rows]
        idx, n_false = match(truth, run_sep(data))
        print('1 Mpx, 50 stars + 50 hot pixels: SEP found %d/50, false %d' %
              (sum(1 for i in idx if i >= 0), n_false))


if __name__ == '__main__':
    main()
