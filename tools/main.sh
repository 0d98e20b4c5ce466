#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: set up, build, run.
# Until the renderer lands this runs `hbig query` on the shipped example and
# prints every point's light candidates and the build and query timing.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --preset release
cmake --build --preset release
build/release/tools/hbig query --boxes examples/query/lights.txt --points examples/query/points.txt --exact --stats
