#!/usr/bin/env python3
"""Write the libFuzzer seed corpora (tests/fuzz/corpus/<target>/): small valid inputs
that reach each target's deep paths. Deterministic; rerun after a format change.
Usage: make_seeds.py REPO_ROOT
"""
import math
import os
import struct
import sys
import zlib


def write(root, target, name, data):
    d = os.path.join(root, "tests", "fuzz", "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def calib_blob(f_mm=25.5, q=(1.0, 0.0, 0.0, 0.0)):
    b = struct.pack("<4sIII", b"SCAL", 1, 1024, 1024)  # magic "SCAL", version 1, W, H
    b += struct.pack("<dd", 0.00645, 0.00645)
    b += struct.pack("<7d", 511.5, 511.5, f_mm, 0.0, 0.0, 0.0, 0.0)
    b += struct.pack("<4d", *q)
    return b + struct.pack("<I", zlib.crc32(b) & 0xFFFFFFFF)


def frame(w, h, depth, spots, bg=20):
    """Header of fuzz_centroid (w-1, h-1, pad, depth-8, k) then 16-bit LE pixels."""
    hdr = bytes([w - 1, h - 1, 0, depth - 8, 0])
    px = bytearray()
    for v in range(h):
        for u in range(w):
            val = bg
            for (cu, cv, a) in spots:
                val += a * math.exp(-((u - cu) ** 2 + (v - cv) ** 2) / (2 * 1.2 ** 2))
            val = min(int(val), (1 << depth) - 1)
            px += struct.pack("<H", val)
    return hdr + bytes(px)


def main():
    root = sys.argv[1]
    write(root, "fuzz_calib_blob", "valid", calib_blob())
    write(root, "fuzz_calib_blob", "valid_rotated", calib_blob(25.4, (0.5, 0.5, 0.5, 0.5)))
    write(root, "fuzz_centroid", "two_spots_12bit",
          frame(40, 30, 12, [(10.3, 12.7, 900), (30.1, 8.4, 400)]))
    write(root, "fuzz_centroid", "one_spot_8bit", frame(16, 16, 8, [(8.0, 7.5, 200)]))
    write(root, "fuzz_centroid", "saturated", bytes([31, 31, 0, 4, 0]) + b"\xff" * 2048)
    blob = open(os.path.join(root, "tests", "catalog", "test_catalog_blob.inc")).read()
    body = blob[blob.index("= {") + 3: blob.rindex("}")]
    write(root, "fuzz_catalog_blob", "test_catalog",
          bytes(int(x, 16) for x in body.replace("\n", "").split(",") if x.strip()))
    # Sensor sequences: gyro samples, spot lists, start/close/step/accept/save/load ops.
    def gyro(dt_ms=10, w=(0, 0, 0)):
        b = bytes([0, dt_ms + 20])
        for x in w:
            b += bytes([0]) + struct.pack("<h", int(x * 32767 / 0.1))
        return b
    def spots(n):
        b = bytes([2, n])
        for i in range(n):
            for x in (100 + 37 * i, 200 + 53 * i, 1000 - 10 * i):
                b += bytes([0]) + struct.pack("<h", int(x * 32768 / (1024.0 if x < 1024 else 1e5)))
        return b + bytes([0])
    seq = bytes([1]) + bytes([5, 0]) + b"".join(gyro(w=(0.01, 0, 0)) for _ in range(20))
    seq += spots(8) + b"".join(gyro() for _ in range(10)) + spots(3)
    seq += bytes([6, 7, 0x10, 0x27, 8, 9, 10, 0, 11, 0xff, 0xff, 11, 5, 0, 12, 124]) + calib_blob()
    write(root, "fuzz_sensor_seq", "sequence", seq)
    write(root, "fuzz_sensor_feed", "feed", bytes([1]) + seq[3:])
    # Dataset reader: selector byte + file content.
    write(root, "fuzz_dataset", "frames", b"\x01frame,t_s\n0,1.0\n1,1.2\n2,1.4\n")
    write(root, "fuzz_dataset", "centroids", b"\x02frame,u_px,v_px,flux,hip\n0,1,2,3,4\n1,2.5,3e1,4,\n")
    write(root, "fuzz_dataset", "gyro", b"\x03t_s,wx_rad_s,wy_rad_s,wz_rad_s\n0.5,1e-3,-2e-3,+0\n")
    write(root, "fuzz_dataset", "sensor",
          b'\x00{"width": 64, "height": 48, "pitch_mm": [0.01, 0.01], "camera": {"cx": 31.5,'
          b' "cy": 23.5, "f_mm": 5.0, "q1": 0, "q2": 0, "p1": 0, "p2": 0},'
          b' "mounting_q_sg": [1, 0, 0, 0], "row_time_s": 0, "centroid_sigma_px": 0.1}')


if __name__ == "__main__":
    main()
