#!/usr/bin/env bash
# Bad input under AddressSanitizer + UBSan: configures the asan preset, builds
# only what the badinput-labelled suites need (the hbig program and the CLI,
# tracer and decal bad-input suites; build preset asan-badinput) and runs them
# (test preset asan-badinput). Any sanitizer finding, in a suite or in a child
# hbig it runs, exits 99 and fails the test (tools/sanitize/defaults.cpp).
# Extra arguments go to ctest (e.g. -R Truncated).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --preset asan
cmake --build --preset asan-badinput
ctest --preset asan-badinput -j "$(nproc)" "$@"
