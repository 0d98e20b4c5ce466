#!/usr/bin/env bash
# Decal figure run (issue 5): 65,536 decals scattered on the atrium, each
# decal strategy renders the same frame (480x270, 1 spp, max depth 1, the
# same seed); per strategy: the decal build time (preparation shared by all
# strategies - blend-order ranking, cutting to the geometry - plus the
# lookup structure) and the structure's build alone, render time, and
# against brute (the oracle) the share of differing pixels and the RMSE of
# the beauty. Writes OUT/decals.csv and OUT/decals.md (a Markdown table);
# then the build ratios of hbig (cpu) to embree and embree-anyhit:4.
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
    "$HBIG" render "$SCENE" -o "$OUT/$1.exr" --res "$RES" --spp 1 --max-depth 1 --seed 0 --threads "$THREADS" \
        --lights hbig --build "$3" --decals "$2" --stats "$OUT/$1.json" --quiet
}

# Beauty difference to brute: "share,rmse" (oiiotool's --diff report, threshold 0).
difference() {
    local report
    report=$(oiiotool "$OUT/$1.exr" --ch R,G,B "$OUT/brute.exr" --ch R,G,B --fail 0 --diff 2>&1 || true)
    local rms share
    rms=$(sed -n 's/.*RMS error = \([0-9.eE+-]*\).*/\1/p' <<<"$report" | head -1)
    share=$(sed -n 's/.*pixels (\([0-9.eE+-]*\)%) over.*/\1/p' <<<"$report" | head -1)
    echo "${share:-0},${rms:-0}"
}

render brute brute cpu
echo "strategy,build,decal_build_ms,decal_structure_ms,render_ms,decal_candidates_per_point,decals_applied_per_point,decals_dropped,differing_pixels_percent,rmse" >"$OUT/decals.csv"
for spec in "hbig cpu" "hbig gpu" "grid:16 cpu" "grid:32 cpu" "embree cpu" "embree-anyhit:4 cpu" "brute cpu"; do
    set -- $spec
    name="${1//:/_}_$2"
    [ "$1" = brute ] && name=brute || render "$name" "$1" "$2"
    diff=$(difference "$name")
    jq -r --arg s "$1" --arg d "$diff" \
        '[$s, .decal_build, .time_ms.decals_build, .time_ms.decals_lookup_build, .time_ms.render, .decal_candidates_per_shading_point,
          .decals_applied_per_shading_point, .decals_dropped, ($d | split(",")[0]), ($d | split(",")[1])] | @csv' \
        "$OUT/$name.json" | tr -d '"' >>"$OUT/decals.csv"
done

{
    echo "| strategy | build | decal build ms | structure build ms | render ms | candidates / point | applied / point | dropped | differing pixels % | RMSE vs brute |"
    echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    tail -n +2 "$OUT/decals.csv" |
        awk -F, '{ printf "| %s | %s | %.2f | %.2f | %.0f | %.2f | %.3f | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $8, $9, $10 }'
} >"$OUT/decals.md"
cat "$OUT/decals.md"
echo "machine: $(nproc) cores, $(uname -m); threads $THREADS; $RES, 1 spp, max depth 1, seed 0; $DECALS decals, 1024 lights" | tee -a "$OUT/decals.md"
# Build ratios, hbig (cpu) over each Embree structure: the whole decal build and the structure alone.
awk -F, '$2 == "cpu" && !($1 in build) { build[$1] = $3; structure[$1] = $4 }
    END { for (s in build) if (s ~ /^embree/)
              printf "hbig/%s: decal build %.3f (%.1fx faster), structure build %.3f (%.1fx faster)\n", s,
                     build["hbig"] / build[s], build[s] / build["hbig"], structure["hbig"] / structure[s], structure[s] / structure["hbig"] }' \
    "$OUT/decals.csv" | sort | tee -a "$OUT/decals.md"
