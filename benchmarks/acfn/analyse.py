#!/usr/bin/env python3
"""Summarise the acfn Monte Carlo CSVs (benchmarks/acfn/*.csv) for RESULTS.md."""
import csv, glob, math, os, statistics as st, sys

d = os.path.dirname(os.path.abspath(__file__))

def sd(v):
    return math.sqrt(sum(x * x for x in v) / len(v))  # about the truth (bias included)

def rel_err(n):
    return 1.0 / math.sqrt(2.0 * n)  # sampling error of a sigma estimate

def cli(f):
    rows = list(csv.DictReader(open(f)))
    out = {}
    for m in sorted({r['method'] for r in rows}):
        rr = [r for r in rows if r['method'] == m]
        dx = [float(r['cx']) - float(r['true_cx']) for r in rr]
        dy = [float(r['cy']) - float(r['true_cy']) for r in rr]
        out[m] = (len(rr), sd(dx), sd(dy), st.mean(float(r['sig_cx']) for r in rr),
                  st.mean(float(r['sig_cy']) for r in rr),
                  sum(int(r['accepted']) for r in rr),
                  st.median(float(r['seconds']) for r in rr),
                  st.median(float(r['inc_chi2']) for r in rr) if rr[0]['inc_chi2'] else float('nan'))
    return out

def lib(f):
    rows = list(csv.DictReader(open(f)))
    out = {}
    for m in ['map', 'plain', 'ba']:
        rr = [r for r in rows if r['method'] == m]
        if not rr:
            continue
        dx = [float(r['dcx']) for r in rr]
        dy = [float(r['dcy']) for r in rr]
        out[m] = (len(rr), sd(dx), sd(dy), st.mean(float(r['sig_cx']) for r in rr),
                  st.mean(float(r['sig_cy']) for r in rr), sum(int(r['accepted']) for r in rr),
                  st.median(float(r['inc_chi2']) for r in rr))
    return out

for f in sorted(glob.glob(os.path.join(d, 'mc_*.csv'))):
    print('##', os.path.basename(f), '(CLI)')
    for m, v in cli(f).items():
        n = v[0]
        print(f'  {m:12s} n={n:3d}  rms err cx,cy = {v[1]:.4f}, {v[2]:.4f} px (±{100*rel_err(n):.0f} %)'
              f'  mean claimed σ = {v[3]:.4f}, {v[4]:.4f}  accepted {v[5]}/{n}  median {v[6]:.1f} s'
              f'  median inc χ²/dof {v[7]:.3g}')
for f in sorted(glob.glob(os.path.join(d, 'lib_mc_*.csv'))):
    print('##', os.path.basename(f), '(lib)')
    for m, v in lib(f).items():
        n = v[0]
        print(f'  {m:6s} n={n:3d}  rms err cx,cy = {v[1]:.4f}, {v[2]:.4f} px (±{100*rel_err(n):.0f} %)'
              f'  mean claimed σ = {v[3]:.4f}, {v[4]:.4f}  accepted {v[5]}/{n}  median inc χ²/dof {v[6]:.3g}')

# Ratios on matched seeds (lib): misstated noise vs correct, MAP vs plain, MAP vs BA.
def by_seed(f, m):
    return {r['seed']: (float(r['dcx']), float(r['dcy']))
            for r in csv.DictReader(open(f)) if r['method'] == m}

def ratio(fa, ma, fb, mb):
    a, b = by_seed(fa, ma), by_seed(fb, mb)
    common = sorted(set(a) & set(b))
    if not common:
        return None
    ax = sd([a[s][0] for s in common]); ay = sd([a[s][1] for s in common])
    bx = sd([b[s][0] for s in common]); by = sd([b[s][1] for s in common])
    return len(common), ax / bx, ay / by

print('## ratios of rms principal-point error on matched seeds (lib)')
P = lambda n: os.path.join(d, n)
for label, fa, ma, fb, mb in [
        ('nav: MAP / plain', 'lib_mc_nav.csv', 'map', 'lib_mc_nav.csv', 'plain'),
        ('nav: ARW stated 3x / correct', 'lib_mc_nav_arw3.csv', 'map', 'lib_mc_nav.csv', 'map'),
        ('nav: bias prior 100x / correct', 'lib_mc_nav_bias100.csv', 'map', 'lib_mc_nav.csv', 'map'),
        ('mems 90 s: MAP / BA', 'lib_mc_mems90.csv', 'map', 'lib_mc_mems90.csv', 'ba'),
        ('mems 30 s: MAP / BA', 'lib_mc_mems30.csv', 'map', 'lib_mc_mems30.csv', 'ba')]:
    if os.path.exists(P(fa)) and os.path.exists(P(fb)):
        r = ratio(P(fa), ma, P(fb), mb)
        if r:
            print(f'  {label:34s} n={r[0]:3d}  cx {r[1]:.2f}  cy {r[2]:.2f}')
