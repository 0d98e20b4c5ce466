#!/usr/bin/env bash
# Issue 31's check against an independent renderer: builds the units scene in
# Blender (tools/cycles/units_scene.py: a floor, an emissive panel and a 100 W
# point light, a 100 W spot or a 3 W/m^2 sun), exports it with Blender's own
# glTF exporter, renders it with Cycles and with hbig (160x120, 64 spp,
# direct light only), and prints hbig / Cycles for the floor under the light
# and for the panel; exits 1 when one is off by more than 3%. Issue 29's
# glass sphere (tools/cycles/glass_scene.py) likewise, with 8 bounces: the
# floor in the sun, the sphere's shadow and the floor seen through it. Then Blender's
# glTF importer reads a shot made by `hbig scene animate` and plays it
# (tools/cycles/import_shot.py).
#
# Usage: tools/compare_cycles.sh [OUTDIR]   (default out/cycles_units)
# Needs Debian's blender and python3-numpy (tools/setup.sh --cycles installs
# them) and a built hbig (HBIG=path/to/hbig, default build/release/tools/hbig).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/cycles_units}
hbig=${HBIG:-build/release/tools/hbig}
command -v blender >/dev/null || { echo "compare_cycles: needs blender (tools/setup.sh --cycles)" >&2; exit 2; }
[ -x "$hbig" ] || { echo "compare_cycles: no hbig at $hbig (build it, or set HBIG)" >&2; exit 2; }
for variant in point spot sun; do
  dir="$out/$variant"
  mkdir -p "$dir"
  blender -b --factory-startup --python-exit-code 1 --python tools/cycles/units_scene.py -- "$dir" 64 "$variant" \
    >"$dir/blender.log" 2>&1 || { tail -20 "$dir/blender.log" >&2; exit 1; }
  # --aov none: Blender's Python reads a file of layered channels as a
  # multilayer image without pixels.
  "$hbig" render "$dir/units.gltf" -o "$dir/hbig.exr" --res 160x120 --spp 64 --max-depth 0 --aov none --quiet
  echo "$variant light:"
  blender -b --factory-startup --python-exit-code 1 --python tools/cycles/compare.py -- "$dir" 0.03 2>"$dir/compare.log" |
    grep -E '^\||^closed|^compare'
done
# Glass (issue 29): a smooth glass sphere on a checkered floor under a sun and
# a constant world, 8 bounces of every kind in both (tools/cycles/glass_scene.py).
dir="$out/glass"
mkdir -p "$dir"
blender -b --factory-startup --python-exit-code 1 --python tools/cycles/glass_scene.py -- "$dir" 128 8 \
  >"$dir/blender.log" 2>&1 || { tail -20 "$dir/blender.log" >&2; exit 1; }
"$hbig" render "$dir/glass.gltf" -o "$dir/hbig.exr" --res 160x120 --spp 128 --max-depth 8 --env-color 0.3,0.4,0.5 --aov none --quiet
echo "glass sphere:"
blender -b --factory-startup --python-exit-code 1 --python tools/cycles/compare.py -- "$dir" 0.03 2>"$dir/compare.log" |
  grep -E '^\||^compare'
shot="$out/shot"
mkdir -p "$shot"
"$hbig" scene cornell -o "$shot/cornell.glb" 2>/dev/null
"$hbig" scene scatter "$shot/cornell.glb" -o "$shot/lights.glb" --lights 64 --seed 2 2>/dev/null
"$hbig" scene animate "$shot/lights.glb" -o "$shot/shot.glb" --spots 3 --seconds 4 --dolly 0.3 2>/dev/null
blender -b --factory-startup --python-exit-code 1 --python tools/cycles/import_shot.py -- "$shot/shot.glb" 4 2>"$shot/import.log" |
  grep -E '^import_shot'
