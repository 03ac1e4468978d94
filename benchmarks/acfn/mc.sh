#!/bin/sh
# Monte Carlo of the gyro-noise-aware ACF vs plain ACFCM (and BA) on one preset.
# usage: benchmarks/acfn/mc.sh PRESET NOISE SEED0 NRUNS OUTCSV [FRAMES] [METHODS]
# Mounting fixed at truth (truth.json mounting_q_sg copied into sensor.json).
set -e
B=${STARCAL:-build/host-release/bin/starcal}
P=$1; N=$2; S0=$3; R=$4; CSV=$5; FR=${6:-}; M=${7:-"acfcm acfcm-plain"}
T=$(mktemp -d)
[ -f "$CSV" ] || echo "preset,noise,seed,method,cx,cy,f,sig_cx,sig_cy,sig_f,true_cx,true_cy,true_f,accepted,res_chi2,inc_chi2,seconds" > "$CSV"
s=$S0
while [ $s -lt $((S0 + R)) ]; do
  $B simulate --preset $P --seed $s --noise $N ${FR:+--frames $FR} --out $T/d >/dev/null 2>&1
  python3 - "$T/d" <<'PY'
import json,sys
d=sys.argv[1]; t=json.load(open(d+'/truth.json')); s=json.load(open(d+'/sensor.json'))
s['mounting_q_sg']=t['mounting_q_sg']; json.dump(s,open(d+'/sensor.json','w'),indent=1)
PY
  for m in $M; do
    t0=$(date +%s.%N)
    $B calibrate $T/d --method $m --mounting fixed --out $T/o --quiet >/dev/null 2>&1 || true
    t1=$(date +%s.%N)
    python3 - "$T/d" "$T/o" "$P" "$N" "$s" "$m" "$t0" "$t1" >> "$CSV" <<'PY'
import json,sys
d,o,p,n,s,m,t0,t1=sys.argv[1:]
t=json.load(open(d+'/truth.json'))['camera']; r=json.load(open(o+'/report.json'))
c=r['camera']; g=r.get('gyro_consistency') or {}
print(','.join(str(v) for v in [p,n,s,m,c['x0_px'],c['y0_px'],c['f_mm'],r['sigma']['cx'],r['sigma']['cy'],r['sigma']['f_mm'],
 t['cx']-511.5,t['cy']-511.5,t['f_mm'],int(r['accepted']),g.get('residual_chi2_dof',''),g.get('increment_chi2_dof',''),'%.3f'%(float(t1)-float(t0))]))
PY
    rm -rf $T/o
  done
  rm -rf $T/d
  s=$((s + 1))
done
rm -rf $T
