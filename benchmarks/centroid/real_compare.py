#!/usr/bin/env python3
"""Compare `starcal centroid` output on a real dataset with the astrometry.net positions
of its matched stars (matches.csv of /work/shared/real/*): how many matched stars have a
spot within 3 px, and the distribution of the offsets. Those positions are themselves
estimates (README there: ~0.2 px for may8; whole-pixel values for many feb16 stars).

    python3 real_compare.py DATASET CENTROID_DIR
"""
import collections
import csv
import math
import os
import sys

ds, cdir = sys.argv[1], sys.argv[2]
m = list(csv.DictReader(open(os.path.join(ds, 'matches.csv'))))
spots = collections.defaultdict(list)
for r in csv.DictReader(open(os.path.join(cdir, 'centroids.csv'))):
    spots[r['frame']].append((float(r['u_px']), float(r['v_px'])))
d = []
for r in m:
    u, v = float(r['u_px']), float(r['v_px'])
    best = min((math.hypot(a - u, b - v) for a, b in spots[r['frame']]), default=1e9)
    if best < 3.0:
        d.append(best)
d.sort()
n = len(d)
print('%s: %d matched stars, %d with a spot within 3 px; offset median %.3f px, 90%% %.3f px'
      % (os.path.basename(os.path.normpath(ds)), len(m), n, d[n // 2] if n else float('nan'),
         d[int(0.9 * n)] if n else float('nan')))
