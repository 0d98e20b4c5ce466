#!/usr/bin/env bash
# Light figure run (issue 4): 65,536 point lights scattered through the
# atrium; every light strategy the lights study runs (`hbig bench
# --strategies lights`: each spec and builder, the reference brute first)
# renders the same frame (480x270, 1 spp, max depth 1, --light-sampling all,
# the same seed), one after another in one run. Per strategy: lookup build
# time, render time, candidates and lights in range per shading point, and
# whether the beauty equals the reference's bit for bit. Writes
# OUT/lights.csv and prints it as a table.
#
#   tools/bench_lights.sh [HBIG] [OUT] [LIGHTS]
#     HBIG    the hbig program (default build/release/tools/hbig)
#     OUT     folder for the scene, images and tables (default build/bench-lights)
#     LIGHTS  light count (default 65536)
# Environment: THREADS (default 0 = all cores), RES (default 480x270).
set -euo pipefail
HBIG=${1:-build/release/tools/hbig}
OUT=${2:-build/bench-lights}
LIGHTS=${3:-65536}
THREADS=${THREADS:-0}
RES=${RES:-480x270}
mkdir -p "$OUT"
SCENE="$OUT/atrium_$LIGHTS.glb"
[ -f "$SCENE" ] || "$HBIG" scene scatter scenes/atrium/atrium.glb -o "$SCENE" --lights "$LIGHTS" --seed 1

# The strategies and builders the lights study runs, the reference (brute) first.
echo "strategy,build,lights_build_ms,render_ms,build_plus_render_ms,candidates_per_point,in_range_per_point,same_image_as_reference" >"$OUT/lights.csv"
reference=
while read -r strategy build <&3; do
    name="${strategy//:/_}_$build"
    "$HBIG" render "$SCENE" -o "$OUT/$name.exr" --res "$RES" --spp 1 --max-depth 1 --light-sampling all --seed 0 \
        --threads "$THREADS" --lights "$strategy" --build "$build" --aov none --stats "$OUT/$name.json" --quiet
    same=reference
    if [ -n "$reference" ]; then
        same=yes
        oiiotool "$OUT/$name.exr" --ch R,G,B,A "$OUT/$reference.exr" --ch R,G,B,A --fail 0 --diff >/dev/null 2>&1 || same=no
    else
        reference=$name
    fi
    jq -r --arg s "$strategy" --arg same "$same" \
        '[$s, .build, .time_ms.lights_build, .time_ms.render, (.time_ms.lights_build + .time_ms.render),
          .candidates_per_shading_point, .in_range_per_shading_point, $same] | @csv' \
        "$OUT/$name.json" | tr -d '"' >>"$OUT/lights.csv"
done 3< <("$HBIG" bench --strategies lights)
sed "s/,/\t/g" "$OUT/lights.csv"
