#!/usr/bin/env bash
# Proof of no heap (issue 2 item 5): fails if the cross-built libstarcal.a references an
# allocator or stdio (newlib's stdio allocates), if any lib/ source uses alloca, or if any
# lib/ source has a variable-length array (compiled again here with -Werror=vla, so the
# check does not depend on the build's flags).
# Usage: scripts/check_no_heap.sh [cross build dir, default build/m7]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build/m7}
LIB="$BUILD/lib/libstarcal.a"
NM=arm-none-eabi-nm
CC=arm-none-eabi-gcc
CPU_FLAGS=(-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard)
# Allocator entry points (and newlib's reentrant forms), alloca, and stdio/printf, which
# pull in newlib's buffer allocation.
FORBIDDEN='^(malloc|calloc|realloc|free|reallocf|memalign|aligned_alloc|posix_memalign|valloc|pvalloc|alloca|__builtin_alloca|_malloc_r|_calloc_r|_realloc_r|_free_r|_sbrk|_sbrk_r|sbrk|printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsprintf|vsnprintf|puts|fputs|putchar|fopen|fwrite|_printf_r|_vfprintf_r|_svfprintf_r|iprintf|siprintf|sniprintf)$'

fail=0
undefined_forbidden() {
  # Undefined symbols of an archive or object that match FORBIDDEN, as "object: symbol".
  "$NM" -A -u "$1" 2>/dev/null | awk '{print $1, $NF}' | sed 's/:$//' |
    while read -r where sym; do
      if [[ "$sym" =~ $FORBIDDEN ]]; then echo "$where $sym"; fi
    done
}

# Self-test: the symbol check must catch a malloc call, or it proves nothing.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '#include <stdlib.h>\nvoid *sc_probe(void);\nvoid *sc_probe(void) { return malloc(8); }\n' >"$tmp/probe.c"
"$CC" "${CPU_FLAGS[@]}" -c "$tmp/probe.c" -o "$tmp/probe.o"
if [ -z "$(undefined_forbidden "$tmp/probe.o")" ]; then
  echo "check_no_heap: self-test failed: a malloc call was not detected" >&2
  exit 1
fi

if [ ! -f "$LIB" ]; then
  echo "check_no_heap: $LIB not found: build the cross preset first (cmake --preset m7 && cmake --build --preset m7)" >&2
  exit 1
fi
hits=$(undefined_forbidden "$LIB")
if [ -n "$hits" ]; then
  echo "check_no_heap: $LIB references allocation or stdio:" >&2
  echo "$hits" | sed 's/^/  /' >&2
  fail=1
fi
n_obj=$("$NM" -A "$LIB" 2>/dev/null | awk -F: '{print $2}' | sort -u | grep -c . || true)

# alloca in source (the builtin leaves no symbol behind).
if grep -rnE '\b(__builtin_)?alloca\b' lib/src lib/include; then
  echo "check_no_heap: alloca used in lib/ (above)" >&2
  fail=1
fi

# VLAs: compile every lib source again with -Werror=vla.
n_src=0
for src in lib/src/*.c; do
  n_src=$((n_src + 1))
  if ! "$CC" "${CPU_FLAGS[@]}" -std=c11 -fsyntax-only -Werror=vla -Ilib/include -Ilib/src \
      -Iport/include "$src"; then
    echo "check_no_heap: $src: variable-length array (above)" >&2
    fail=1
  fi
done

if [ "$fail" -ne 0 ]; then
  exit 1
fi
echo "check_no_heap: ok: $LIB ($n_obj objects) references no allocator or stdio; $n_src lib sources have no VLA or alloca"
