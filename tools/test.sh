#!/usr/bin/env bash
# Sets up (Debian packages), builds the release preset and runs every test.
# Extra arguments go to ctest (e.g. -L unit, -R Query).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --preset release
cmake --build --preset release
ctest --preset release -j "$(nproc)" "$@"
