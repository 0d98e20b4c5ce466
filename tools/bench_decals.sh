#!/usr/bin/env bash
# Decal figure run (issue 5): 65,536 decals scattered on the atrium, each
# decal strategy the decals study runs (`hbig bench --strategies decals`:
# each spec and builder, the reference brute first) renders the same frame
# (480x270, 1 spp, max depth 1, the same seed); per strategy: the decal
# build time (preparation shared by all strategies - blend-order ranking,
# cutting to the geometry - plus the lookup structure) and the structure's
# build alone, render time, and against the reference (the oracle) the share
# of differing pixels and the RMSE of the beauty. Writes OUT/decals.csv and
# OUT/decals.md (a Markdown table); then the build ratios of hbig (cpu) to
# every other strategy.
#
#   tools/bench_decals.sh [HBIG] [OUT] [DECALS]
#     HBIG    the hbig program (default build/release/tools/hbig)
#     OUT     folder for the scene, images and tables (default build/bench-decals)
#     DECALS  decal count (default 65536)
# Environment: THREADS (default 0 = all cores), RES (default 480x270).
set -euo pipefail
HBIG=${1:-build/release/tools/hbig}
OUT=${2:-build/bench-decals}
DECALS=${3:-65536}
THREADS=${THREADS:-0}
RES=${RES:-480x270}
mkdir -p "$OUT"
SCENE="$OUT/atrium_decals.glb"
[ -f "$SCENE" ] || "$HBIG" scene scatter scenes/atrium/atrium.glb -o "$SCENE" --lights 1024 --decals "$DECALS" --seed 1

render() {  # name strategy build
    "$HBIG" render "$SCENE" -o "$OUT/$1.exr" --res "$RES" --spp 1 --max-depth 1 --light-sampling all --seed 0 --threads "$THREADS" \
        --lights hbig --build "$3" --decals "$2" --stats "$OUT/$1.json" --quiet
}

# Beauty difference of $1 to the reference $2: "share,rmse" (oiiotool's --diff report, threshold 0).
difference() {
    local report
    report=$(oiiotool "$OUT/$1.exr" --ch R,G,B "$OUT/$2.exr" --ch R,G,B --fail 0 --diff 2>&1 || true)
    local rms share
    rms=$(sed -n 's/.*RMS error = \([0-9.eE+-]*\).*/\1/p' <<<"$report" | head -1)
    share=$(sed -n 's/.*pixels (\([0-9.eE+-]*\)%) over.*/\1/p' <<<"$report" | head -1)
    echo "${share:-0},${rms:-0}"
}

# The strategies and builders the decals study runs, the reference (brute) first.
echo "strategy,build,decal_build_ms,decal_structure_ms,render_ms,decal_candidates_per_point,decals_applied_per_point,decals_dropped,differing_pixels_percent,rmse" >"$OUT/decals.csv"
reference=
while read -r strategy build <&3; do
    name="${strategy//:/_}_$build"
    render "$name" "$strategy" "$build"
    [ -n "$reference" ] || reference=$name
    diff=$(difference "$name" "$reference")
    jq -r --arg s "$strategy" --arg d "$diff" \
        '[$s, .decal_build, .time_ms.decals_build, .time_ms.decals_lookup_build, .time_ms.render, .decal_candidates_per_shading_point,
          .decals_applied_per_shading_point, .decals_dropped, ($d | split(",")[0]), ($d | split(",")[1])] | @csv' \
        "$OUT/$name.json" | tr -d '"' >>"$OUT/decals.csv"
done 3< <("$HBIG" bench --strategies decals)

{
    echo "| strategy | build | decal build ms | structure build ms | render ms | candidates / point | applied / point | dropped | differing pixels % | RMSE vs reference |"
    echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    tail -n +2 "$OUT/decals.csv" |
        awk -F, '{ printf "| %s | %s | %.2f | %.2f | %.0f | %.2f | %.3f | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $8, $9, $10 }'
} >"$OUT/decals.md"
cat "$OUT/decals.md"
echo "machine: $(nproc) cores, $(uname -m); threads $THREADS; $RES, 1 spp, max depth 1, seed 0; $DECALS decals, 1024 lights" | tee -a "$OUT/decals.md"
# Build ratios, hbig (cpu) over every other strategy's: the whole decal build and the structure alone.
awk -F, '$2 == "cpu" && !($1 in build) { build[$1] = $3; structure[$1] = $4 }
    END { for (s in build) if (s != "hbig" && structure[s] > 0)
              printf "hbig/%s: decal build %.3f (%.1fx faster), structure build %.3f (%.1fx faster)\n", s,
                     build["hbig"] / build[s], build[s] / build["hbig"], structure["hbig"] / structure[s], structure[s] / structure["hbig"] }' \
    "$OUT/decals.csv" | sort | tee -a "$OUT/decals.md"
