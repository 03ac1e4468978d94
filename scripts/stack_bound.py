#!/usr/bin/env python3
"""Worst-case stack of every public entry point of lib/ from GCC's call graph.

Reads the *.ci files that -fcallgraph-info=su writes next to each object (one VCG graph
per translation unit: a node per function with its own frame size and qualifier
static/dynamic/bounded, an edge per call), builds the whole-library call graph and
computes, for every public function (starcal_*), the deepest path of frame sizes.
Indirect calls are resolved with the library's only function-pointer uses (listed in
INDIRECT below and checked against the graph): calib's LM evaluation callback and the
sensor's star-direction callback. Library calls outside lib/ (memset, memcpy, sqrt...)
get EXTERNAL_FRAME_B each (newlib's are leaf functions well below that). Recursion
would make the bound infinite: it is reported as an error (lib/ has none).

usage: stack_bound.py BUILD_DIR [--limit BYTES] [--markdown OUT.md]
Exit 1 when a public entry point exceeds the limit, a frame is dynamic (alloca/VLA),
a cycle exists, or an indirect call cannot be resolved.
"""
import argparse
import glob
import os
import re
import sys

LIMIT_B = 8192            # goal of issue #10: every public entry point <= 8 KiB
EXTERNAL_FRAME_B = 64     # allowance for a C-library leaf (memset, memcpy, sqrt, ...)
# unit -> targets of the indirect calls made in it (the only function pointers in lib/:
# lm.c calls the LM evaluation callback, which lib passes as calib.c's calib_eval;
# calib.c calls the star-direction callback, which lib passes as sensor.c's
# sensor_star_fn). Host tools may pass their own callbacks: not part of this bound.
INDIRECT = {
    "lm.c": ["calib_eval"],
    "calib.c": ["sensor_star_fn"],
    # identify.c calls its sky callbacks, which lib sets to identify.c's catalogue
    # adapters (starcal_identify_sky_from_catalog)
    "identify.c": ["cat_star", "cat_mag", "cat_pairs", "cat_cone"],
    # acfn.c calls its frame and evaluation callbacks, which lib passes as calib.c's
    # MAP-stage adapters (starcal_acfn_step from calib_step_map)
    "acfn.c": ["map_frame", "map_eval"],
}

NODE = re.compile(r'node:\s*\{\s*title:\s*"([^"]+)"\s*label:\s*"([^"]*)"')
EDGE = re.compile(r'edge:\s*\{\s*sourcename:\s*"([^"]+)"\s*targetname:\s*"([^"]+)"')
SIZE = re.compile(r'(\d+) bytes \((static|dynamic|dynamic,bounded|bounded)\)')


def load(build):
    frames, quals, files, edges = {}, {}, {}, {}
    cis = sorted(glob.glob(os.path.join(build, "lib", "**", "*.ci"), recursive=True))
    if not cis:
        sys.exit(f"no .ci files under {build}/lib (configure with -DCMAKE_C_FLAGS=-fcallgraph-info=su)")
    for ci in cis:
        text = open(ci).read()
        for title, label in NODE.findall(text):
            m = SIZE.search(label.replace("\\n", "\n"))
            if m:  # a definition in this unit
                frames[title] = int(m.group(1))
                quals[title] = m.group(2)
                files[title] = os.path.basename(ci)
        for src, dst in EDGE.findall(text):
            edges.setdefault(src, set()).add(dst)
    return frames, quals, files, edges


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--limit", type=int, default=LIMIT_B)
    ap.add_argument("--markdown")
    a = ap.parse_args()
    frames, quals, files, edges = load(a.build)
    errors = []
    # Static functions are titled "<path>:<name>": resolve a bare name to its title.
    def title_of(name):
        if name in frames:
            return name
        hits = [t for t in frames if t.endswith(":" + name)]
        return hits[0] if len(hits) == 1 else None

    resolved = {}
    for unit, targets in INDIRECT.items():
        resolved[unit] = []
        for t in targets:
            tt = title_of(t)
            if tt is None:
                errors.append(f"indirect target {t} (calls from {unit}) not in the graph")
            else:
                resolved[unit].append(tt)
    memo, path_of = {}, {}

    def worst(fn, stack):
        if fn in memo:
            return memo[fn]
        if fn in stack:
            errors.append("recursion: " + " -> ".join(stack + [fn]))
            return 0
        own = frames.get(fn, EXTERNAL_FRAME_B)
        best, best_path = 0, []
        for callee in sorted(edges.get(fn, ())):
            if callee == "__indirect_call":
                cands = resolved.get(files.get(fn, "").replace(".c.ci", ".c"))
                if not cands:
                    errors.append(f"unresolved indirect call in {fn}")
                    continue
            else:
                cands = [callee]
            for c in cands:
                d = worst(c, stack + [fn])
                if d > best:
                    best, best_path = d, path_of.get(c, [c])
        memo[fn] = own + best
        path_of[fn] = [fn] + best_path
        return memo[fn]

    for fn, q in quals.items():
        if q.startswith("dynamic") and q != "dynamic,bounded":
            errors.append(f"dynamic stack frame in {fn} ({q})")
    public = sorted(f for f in frames if f.startswith("starcal_") and "." not in f)
    rows = []
    for fn in public:
        rows.append((fn, files[fn], worst(fn, []), frames[fn], path_of[fn]))
    over = [r for r in rows if r[2] > a.limit]
    out = [f"| entry point | unit | worst-case stack [B] | own frame [B] | deepest path |",
           "|---|---|---:|---:|---|"]
    for fn, unit, w, own, path in sorted(rows, key=lambda r: -r[2]):
        p = " → ".join(x.rsplit(":", 1)[-1] for x in path[:6]) + (" → …" if len(path) > 6 else "")
        out.append(f"| `{fn}` | {unit.replace('.c.ci', '.c')} | {w} | {own} | {p} |")
    text = "\n".join(out)
    print(text)
    print(f"\n{len(rows)} public entry points; worst {max(r[2] for r in rows)} B; "
          f"limit {a.limit} B; {len(over)} over; external leaf allowance {EXTERNAL_FRAME_B} B")
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(text + "\n")
    for e in sorted(set(errors)):
        print("ERROR:", e)
    for r in over:
        print(f"ERROR: {r[0]} needs {r[2]} B > {a.limit} B")
    return 1 if (errors or over) else 0


if __name__ == "__main__":
    sys.exit(main())
