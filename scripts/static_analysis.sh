#!/usr/bin/env bash
# Static analysis of lib/ (issue 2 item 6): cppcheck and clang-tidy, zero findings.
#  - cppcheck: --enable=warning,style,performance,portability, strict C11, every
#    preprocessor configuration except a user config header (STARCAL_USER_CONFIG names a
#    file that does not exist here); checked once plain and once with STARCAL_ENABLE_TRACE.
#    Suppressions, if ever needed, are inline (`// cppcheck-suppress <id>` plus the
#    reason on that line); there are none today.
#  - clang-tidy: the checks and every exclusion, each with its reason, are in .clang-tidy;
#    all warnings are errors.
#  - STARCAL_MISRA=1 also runs cppcheck's MISRA C 2012 addon and prints its findings
#    (informational: the project follows STYLE.md, not MISRA; it does not fail the run).
# Both tools first prove on a probe file that the configuration catches a planted defect.
set -euo pipefail
cd "$(dirname "$0")/.."
INC=(-Ilib/include -Iport/include -Ilib/src)
JOBS=${JOBS:-$(nproc)}
SRCS=(lib/src/*.c)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

run_cppcheck() {
  cppcheck --enable=warning,style,performance,portability --std=c11 --language=c \
    --inline-suppr --error-exitcode=1 --quiet -USTARCAL_USER_CONFIG \
    --template='{file}:{line}: cppcheck [{id}] {message}' "$@"
}
run_tidy() {
  clang-tidy --quiet --config-file=.clang-tidy "$@" -- -std=c11 "${INC[@]}" 2>&1 |
    grep -vE '^[0-9]+ warnings? generated\.$|^Suppressed [0-9]+ warnings|^Use -header-filter' || true
}

# Probes: an out-of-bounds write for cppcheck, recursion (banned by STYLE.md) for tidy.
cat >"$tmp/probe.c" <<'PROBE'
int sc_probe(int n);
int sc_probe(int n)
{
    int a[2] = {0, 0};
    a[2] = n;
    return (n > 0) ? sc_probe(n - 1) + a[0] : a[1];
}
PROBE
if run_cppcheck "$tmp/probe.c" >/dev/null 2>&1; then
  echo "static_analysis: self-test failed: cppcheck missed an out-of-bounds write" >&2
  exit 1
fi
if ! run_tidy "$tmp/probe.c" | grep -q 'misc-no-recursion'; then
  echo "static_analysis: self-test failed: clang-tidy config not applied (no misc-no-recursion)" >&2
  exit 1
fi

fail=0
echo "static_analysis: $(cppcheck --version) on ${#SRCS[@]} lib sources"
if ! run_cppcheck "${INC[@]}" "${SRCS[@]}"; then fail=1; fi
if ! run_cppcheck "${INC[@]}" -DSTARCAL_ENABLE_TRACE "${SRCS[@]}"; then fail=1; fi

echo "static_analysis: $(clang-tidy --version | grep -i version | head -1 | sed 's/^ *//')"
# One clang-tidy per source, JOBS at a time (the analyzer dominates the run time).
export -f run_tidy
export INC_STR="${INC[*]}"
tidy_out=$(printf '%s\n' "${SRCS[@]}" | xargs -P "$JOBS" -I{} bash -c 'INC=($INC_STR); run_tidy "$1"' _ {})
if [ -n "$tidy_out" ]; then
  echo "$tidy_out"
  fail=1
fi

if [ "${STARCAL_MISRA:-0}" = "1" ]; then
  echo "static_analysis: MISRA C 2012 addon (informational)"
  cppcheck --addon=misra --std=c11 --language=c --quiet -USTARCAL_USER_CONFIG "${INC[@]}" \
    --template='{file}:{line}: [{id}] {message}' "${SRCS[@]}" 2>&1 | tee "$tmp/misra.txt" | tail -20
  echo "static_analysis: MISRA findings: $(grep -c 'misra-c2012' "$tmp/misra.txt" || true)"
fi

if [ "$fail" -ne 0 ]; then
  echo "static_analysis: FAILED (findings above)" >&2
  exit 1
fi
echo "static_analysis: ok: cppcheck and clang-tidy report zero findings on lib/"
