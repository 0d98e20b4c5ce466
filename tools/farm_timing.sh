#!/usr/bin/env bash
# The farm's scheduling overhead, measured side by side: the same shot
# rendered in one process with every core, and through Slurm (hbig farm
# submit --wait) on the cluster SLURM_CONF names (tools/slurm_local.sh's
# one-node cluster: the same cores). Prints both wall times, their ratio,
# and from the task logs each task's start after submission, its scene load
# and its render. Frames identical to the single process's are checked.
# Usage: tools/farm_timing.sh [OUT_DIR] [farm options...]
#   default shot: the atrium with 4,096 drifting lights, 16 frames, 480x270,
#   8 spp, depth 2; farm options default to --frames-per-task 4 --cpus-per-task 1.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(realpath -m "${1:-out/farm_timing}")
[ $# -gt 0 ] && shift
farm_opts=("$@")
[ ${#farm_opts[@]} -gt 0 ] || farm_opts=(--frames-per-task 4 --cpus-per-task 1)
H=$PWD/build/release/tools/hbig
render=(--frames 0-15 --res 480x270 --spp 8 --max-depth 2 --aov none)
mkdir -p "$out/one"
rm -rf "$out/farm"
if [ ! -f "$out/shot.glb" ]; then
  "$H" scene scatter scenes/atrium/atrium.glb -o "$out/lights.glb" --lights 4096 --seed 1 >/dev/null
  "$H" scene animate "$out/lights.glb" -o "$out/shot.glb" --seconds 8 >/dev/null
fi
t0=$(date +%s.%N)
"$H" render "$out/shot.glb" -o "$out/one/shot.####.exr" "${render[@]}" --threads "$(nproc)" --quiet
t1=$(date +%s.%N)
"$H" farm submit "$out/shot.glb" -o "$out/farm/shot.####.exr" "${render[@]}" "${farm_opts[@]}" --wait >/dev/null
t2=$(date +%s.%N)
for f in "$out"/one/shot.*.exr; do
  idiff -q "$f" "$out/farm/$(basename "$f")" >/dev/null || { echo "farm_timing: $(basename "$f") differs from the single process's" >&2; exit 1; }
done
awk -v t0="$t0" -v t1="$t1" -v t2="$t2" -v opts="${farm_opts[*]}" -v cores="$(nproc)" 'BEGIN {
  one = t1 - t0; farm = t2 - t1
  printf "one process (%s cores): %.1f s\nthrough Slurm (%s): %.1f s\nSlurm / one process: %.3fx\n", cores, one, opts, farm, farm / one
}'
echo "per task (from its log): start after submission, scene load, render of its frames, wall"
for log in "$out"/farm/shot.farm/logs/render_*.log; do
  awk -v t1="$t1" '
    /hbig farm: task .* started/ { for (i = 1; i <= NF; ++i) if ($i == "started") start = $(i + 1); task = $4 }
    /hbig farm: task .* ended/ { for (i = 1; i <= NF; ++i) if ($i == "ended") end = $(i + 1) }
    /sequence of/ { for (i = 1; i <= NF; ++i) { if ($i == "load") load = $(i + 1); if ($i == "render") render = $(i + 1) } }
    END { gsub(/s/, "", load); gsub(/[s,]/, "", render); printf "  task %s: +%.2f s, load %s s, render %s s, wall %.2f s\n", task, start - t1, load, render, end - start }' "$log"
done
