#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: set up, build, then render the
# atrium with 4,096 scattered point lights to out/atrium_4096.exr (about a
# minute on 2 cores). Extra arguments go to `hbig render` (e.g. --spp 64).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --preset release
cmake --build --preset release
mkdir -p out
build/release/tools/hbig scene scatter scenes/atrium/atrium.glb -o out/atrium_4096.glb --lights 4096 --seed 1
build/release/tools/hbig render out/atrium_4096.glb -o out/atrium_4096.exr --res 640x360 --spp 32 --max-depth 3 "$@"
