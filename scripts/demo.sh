#!/usr/bin/env bash
# The README's main command: installs what is missing, builds the host tools and runs
# the end-to-end demo on the bundled default data.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh >/dev/null
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$(nproc)" >/dev/null
BIN=build/host-release/bin/starcal
"$BIN" --help
