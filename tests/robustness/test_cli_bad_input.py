#!/usr/bin/env python3
"""The CLI's dataset reader on hostile files (issue #10): for every input file of
paper_sample (sensor.json, frames.csv, centroids.csv, gyro.csv) a set of corruptions
(truncated mid-line, emptied, wrong header, binary garbage, NUL bytes, a non-finite or
overflowing number, a missing column). Each must give exit code 2 with a message naming
the file, never a crash (a signal) and never a traceback-like abort, and DATASET is
never written. Prints one table row per case.
Usage: test_cli_bad_input.py STARCAL_BIN SAMPLES_DIR SCRATCH_DIR
"""
import os
import random
import shutil
import subprocess
import sys

TIMEOUT_S = 120  # a refused file must be refused quickly (the reader fails first)


def mutations(name, text):
    """(label, new bytes) corruptions of one file's content."""
    b = text.encode()
    lines = text.split("\n")
    half = text.find("\n", len(text) // 2) + 1
    rng = random.Random(len(name))
    out = [
        ("truncated mid-line", b[: half + 5]),
        ("empty file", b""),
        ("binary garbage (4 KiB random)", bytes(rng.randrange(256) for _ in range(4096))),
        ("NUL bytes in the middle", b[:half] + b"\0" * 64 + b[half:]),
    ]
    if name.endswith(".csv"):
        hdr = lines[0].split(",")
        out.append(("wrong header (columns renamed)",
                    (",".join(h + "_x" for h in hdr) + "\n" + "\n".join(lines[1:])).encode()))
        out.append(("header only, no rows", (lines[0] + "\n").encode()))
        row = lines[2].split(",")
        out.append(("missing column in a row", "\n".join(lines[:2] + [",".join(row[:-1])] + lines[3:]).encode()))
        for label, val in [("NaN value", "nan"), ("overflowing value 1e999", "1e999"),
                           ("text in a number column", "abc")]:
            r = list(row)
            r[-1] = val
            out.append((label, "\n".join(lines[:2] + [",".join(r)] + lines[3:]).encode()))
    else:
        out.append(("wrong key (width misspelt)", text.replace('"width"', '"widht"', 1).encode()))
        out.append(("width negative", text.replace('"width": 1024', '"width": -1024', 1).encode()))
        out.append(("f_mm NaN literal", text.replace('"f_mm": 25.5', '"f_mm": NaN', 1).encode()))
        out.append(("f_mm 1e999", text.replace('"f_mm": 25.5', '"f_mm": 1e999', 1).encode()))
        out.append(("JSON array instead of object", b"[1, 2, 3]"))
    return out


def tree_state(d):
    return {f: (os.path.getsize(os.path.join(d, f)), os.path.getmtime(os.path.join(d, f)))
            for f in sorted(os.listdir(d))}


def main():
    exe, samples, scratch = sys.argv[1:4]
    paper = os.path.join(samples, "paper_sample")
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    before = tree_state(paper)
    failures = []
    n = 0
    print("| file | corruption | exit | message |\n|---|---|---|---|")
    for name in ["sensor.json", "frames.csv", "centroids.csv", "gyro.csv"]:
        text = open(os.path.join(paper, name), encoding="utf-8").read()
        for label, content in mutations(name, text):
            n += 1
            d = os.path.join(scratch, "ds")
            shutil.rmtree(d, ignore_errors=True)
            shutil.copytree(paper, d)
            with open(os.path.join(d, name), "wb") as f:
                f.write(content)
            p = subprocess.run([exe, "calibrate", d, "--out", os.path.join(scratch, "out"),
                                "--no-plots", "--quiet"], capture_output=True, timeout=TIMEOUT_S)
            err = p.stderr.decode(errors="replace").strip().splitlines()
            msg = err[-1] if err else ""
            print(f"| {name} | {label} | {p.returncode} | {msg[:110]} |")
            if p.returncode != 2:
                failures.append(f"{name}/{label}: exit {p.returncode} (want 2)")
            elif name not in msg:
                failures.append(f"{name}/{label}: message does not name the file: {msg}")
    if tree_state(paper) != before:
        failures.append("DATASET was written")
    for f in failures:
        print("FAIL:", f)
    print(f"{n - len(failures)} of {n} cases exit 2 with a message naming the file")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
