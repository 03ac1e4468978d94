#!/usr/bin/env python3
"""Flash and RAM of a linked firmware image per object file, from its GNU ld map file.

  size_by_object.py IMAGE.map

Reads the input sections the linker kept (after "Linker script and memory map"; the
discarded ones are listed before it) and sums their sizes per object file and kind:
code (.text*), const (.rodata*), data (.data*: flash for the initial values and RAM),
bss (.bss*, COMMON: RAM). Library members are named `lib/<file>`; newlib, libgcc and the
port runtime are grouped. Prints a Markdown table, flash = code + const + data,
RAM = data + bss (the stack is separate: mps2.ld's __stack_size).
"""
import re
import sys

KEEP_OUT = (".isr_vector", ".text", ".data", ".bss", ".ARM.exidx", ".ARM.extab", ".rodata")


def kind_of(sec):
    if sec.startswith(".text") or sec.startswith(".isr_vector") or sec.startswith(".ARM.ex") \
            or sec in (".glue_7", ".glue_7t", ".vfp11_veneer", ".v4_bx", ".iplt", ".init",
                       ".fini", ".init_array", ".fini_array", ".preinit_array"):
        return "code"
    if sec.startswith(".rodata"):
        return "const"
    if sec.startswith(".data"):
        return "data"
    if sec.startswith(".bss") or sec == "COMMON":
        return "bss"
    return None


def group_of(obj):
    m = re.search(r"libstarcal\.a\((.+)\.obj\)", obj)
    if m:
        return "lib/" + m.group(1)
    if "libstarcal_port.a" in obj:
        return "port (starcal_port_cm.c)"
    if "starcal_cm_runtime" in obj:
        return "port runtime (startup, sc_stack, sc_icount)"
    if "catalog_blob" in obj:
        return "default catalogue blob"
    if "dataset" in obj:
        return "recorded dataset (paper_sample arrays)"
    if re.search(r"libm\.a", obj):
        return "newlib libm"
    if re.search(r"libc_nano\.a|librdimon|libnosys|crt", obj):
        return "newlib-nano libc + semihosting"
    if "libgcc" in obj:
        return "libgcc"
    m = re.search(r"([^/]+)\.c\.obj$", obj)
    return (m.group(1) + ".c") if m else obj


def main():
    text = open(sys.argv[1], encoding="utf-8", errors="replace").read()
    body = text.split("Linker script and memory map", 1)[1]
    lines = body.splitlines()
    sums = {}
    out_sec = None
    i = 0
    pending = None
    for line in lines:
        mo = re.match(r"^(\.[A-Za-z0-9_.]+)\s", line + " ")
        if mo and not line.startswith(" "):
            out_sec = mo.group(1)
            continue
        if out_sec is None or not out_sec.startswith(KEEP_OUT):
            pending = None
            continue
        m = re.match(r"^ (\S+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", line)
        if m:
            sec, size, obj = m.group(1), int(m.group(3), 16), m.group(4)
        elif pending is not None:
            m2 = re.match(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", line)
            if not m2:
                pending = None
                continue
            sec, size, obj = pending, int(m2.group(2), 16), m2.group(3)
        else:
            m3 = re.match(r"^ (\S+)$", line)
            pending = m3.group(1) if m3 else None
            continue
        pending = None
        k = kind_of(sec)
        if k is None or size == 0:
            continue
        g = group_of(obj.strip())
        sums.setdefault(g, {"code": 0, "const": 0, "data": 0, "bss": 0})[k] += size
    tot = {"code": 0, "const": 0, "data": 0, "bss": 0}
    print("| object | code | const | data | bss | flash | RAM |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for g in sorted(sums, key=lambda g: (not g.startswith("lib/"), g)):
        s = sums[g]
        for k in tot:
            tot[k] += s[k]
        print(f"| {g} | {s['code']} | {s['const']} | {s['data']} | {s['bss']} | "
              f"{s['code'] + s['const'] + s['data']} | {s['data'] + s['bss']} |")
    print(f"| **total** | {tot['code']} | {tot['const']} | {tot['data']} | {tot['bss']} | "
          f"{tot['code'] + tot['const'] + tot['data']} | {tot['data'] + tot['bss']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
