#!/usr/bin/env bash
# What a change costs an opaque scene: two hbig builds (BEFORE and AFTER, e.g.
# a worktree of the previous commit's build/release/tools/hbig and this one's)
# render the main job's atrium with 4,096 lights (out/atrium_4096.glb, made
# by tools/main.sh) at 640x360, 8 spp, depth 3, CPU build, 2 threads, in
# alternation, RUNS times each; prints each wall time, the ratio of the
# medians, and whether the two images are the same bit for bit.
#
# Usage: tools/opaque_timing.sh BEFORE AFTER [RUNS]   (default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
before=$1 after=$2 runs=${3:-3}
scene=out/atrium_4096.glb
[ -f "$scene" ] || build/release/tools/hbig scene scatter scenes/atrium/atrium.glb -o "$scene" --lights 4096 --seed 1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$runs"); do
  for which in before after; do
    bin=${!which}
    start=$(date +%s.%N)
    "$bin" render "$scene" -o "$tmp/$which.exr" --res 640x360 --spp 8 --max-depth 3 --build cpu --threads 2 --quiet
    echo "$which $(echo "$(date +%s.%N) - $start" | bc)"
  done
done | tee "$tmp/times"
python3 - "$tmp/times" <<'PY'
import statistics, sys
t = {"before": [], "after": []}
for line in open(sys.argv[1]):
    which, seconds = line.split()
    t[which].append(float(seconds))
a, b = statistics.median(t["before"]), statistics.median(t["after"])
print("median before %.2f s, after %.2f s, after / before %.4f" % (a, b, b / a))
PY
if oiiotool "$tmp/before.exr" "$tmp/after.exr" --fail 0 --warn 0 --diff >/dev/null 2>&1; then
  echo "images: the same bit for bit"
else
  echo "images: differ"
fi
