#!/usr/bin/env bash
# A short shot on a fresh Debian 12 machine: set up, build, then animate the
# atrium with 4,096 drifting point lights, 16 sweeping spots and a camera
# move (hbig scene animate), and render its first second (24 frames) to
# out/shot/atrium.####.exr in one process (a few minutes on 2 cores).
# Usage: tools/shot.sh [FRAMES] [hbig render options...]   (FRAMES default 0-23)
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-0-23}
[ $# -gt 0 ] && shift
tools/setup.sh
cmake --preset release
cmake --build --preset release
mkdir -p out/shot
build/release/tools/hbig scene scatter scenes/atrium/atrium.glb -o out/shot/lights.glb --lights 4096 --seed 1
build/release/tools/hbig scene animate out/shot/lights.glb -o out/shot/atrium_shot.glb --seconds 8
build/release/tools/hbig render out/shot/atrium_shot.glb -o out/shot/atrium.####.exr --frames "$frames" \
  --res 480x270 --spp 8 --max-depth 2 --stats out/shot/stats.json "$@"
