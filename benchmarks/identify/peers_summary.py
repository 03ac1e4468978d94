#!/usr/bin/env python3
"""Table of the side-by-side run (peers_compare.sh): rates from each solver's score.txt
(test_identify_e2e score), times from its times.csv. Percentiles as bench_identify: the
value at rank ceil(p n) of the sorted times.

  peers_summary.py RUNDIR
"""
import csv
import math
import os
import re
import sys

SOLVERS = ("starcal", "tetra3rs", "cedar")


def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, max(0, math.ceil(p * len(v)) - 1))] if v else float("nan")


def score(path):
    with open(path) as f:
        line = f.readline()
    m = re.search(r"(\d+) frames, (\d+) identifiable, (\d+) solved, (\d+) correct, (\d+) wrong "
                  r"\((\d+) with a wrong pair, (\d+) attitude out of bound\)", line)
    if not m:
        sys.exit("%s: no score line" % path)
    k = ("frames", "identifiable", "solved", "correct", "wrong", "wrong_pairs", "wrong_att")
    return dict(zip(k, (int(x) for x in m.groups())))


def times(path, solver):
    cpu, wall = [], []
    with open(path) as f:
        for r in csv.DictReader(f):
            if solver == "starcal":
                cpu.append(float(r["time_us"]) * 1e-3)
            else:
                cpu.append(float(r["cpu_ms"]))
                wall.append(float(r["wall_ms"]))
    return cpu, wall


def main():
    run = sys.argv[1]
    rows = {}
    for s in SOLVERS:
        sc = score(os.path.join(run, s, "score.txt"))
        cpu, wall = times(os.path.join(run, s, "times.csv"), s)
        rows[s] = (sc, cpu, wall)
    print("| solver | identifiable | solved | correct | wrong (pair / attitude) | correct rate "
          "| wrong rate | CPU median | p99 | worst | wall median | wall worst |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for s in SOLVERS:
        sc, cpu, wall = rows[s]
        ident = sc["identifiable"]
        w = ("%.2f ms" % pct(wall, 0.5), "%.0f ms" % pct(wall, 1.0)) if wall else ("-", "-")
        print("| %s | %d | %d | %d | %d (%d / %d) | %.2f %% | %.2f %% | %.3f ms | %.2f ms | "
              "%.1f ms | %s | %s |"
              % (s, ident, sc["solved"], sc["correct"], sc["wrong"], sc["wrong_pairs"],
                 sc["wrong_att"], 100.0 * sc["correct"] / ident, 100.0 * sc["wrong"] / ident,
                 pct(cpu, 0.5), pct(cpu, 0.99), pct(cpu, 1.0), w[0], w[1]))
    print()
    c = rows["starcal"][1]
    for s in SOLVERS[1:]:
        p = rows[s][1]
        print("%s / starcal CPU time: median %.2fx, p99 %.2fx, worst %.2fx"
              % (s, pct(p, 0.5) / pct(c, 0.5), pct(p, 0.99) / pct(c, 0.99),
                 pct(p, 1.0) / pct(c, 1.0)))


if __name__ == "__main__":
    main()
