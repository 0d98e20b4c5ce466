#!/usr/bin/env bash
# Reruns every `hbig bench` study at its default size with 2 threads and
# writes the tables, JSON and plots that docs/benchmarks.md shows into
# docs/benchmarks/ (about 15 minutes on 2 cores; run it on a quiet machine,
# the ratios are measured side by side but noise still shows).
#
#   tools/bench_docs.sh [HBIG] [OUT]
#     HBIG  the hbig program (default build/release/tools/hbig)
#     OUT   folder for the results (default docs/benchmarks)
# Environment: THREADS (default 2), WORK (scattered scenes, default build/bench-work),
# STUDIES (default "lookup build gpu stress lights decals ablation error").
set -euo pipefail
HBIG=$(realpath "${1:-build/release/tools/hbig}")
OUT=${2:-docs/benchmarks}
THREADS=${THREADS:-2}
WORK=$(realpath -m "${WORK:-build/bench-work}")
STUDIES=${STUDIES:-"lookup build gpu stress lights decals ablation error"}
export LP_NUM_THREADS=${LP_NUM_THREADS:-$THREADS}
mkdir -p "$OUT" "$WORK"
cd "$OUT"
for study in $STUDIES; do
    echo "== hbig bench $study" | tee "$study.txt"
    case $study in
        lookup|build)
            "$HBIG" bench "$study" --threads "$THREADS" --csv "bench_$study.csv" --json "bench_$study.json" --png "bench_$study.png" ;;
        gpu)
            "$HBIG" bench gpu --threads "$THREADS" --csv bench_gpu.csv --json bench_gpu.json ;;
        stress)
            "$HBIG" bench stress --work "$WORK" --csv bench_stress.csv --json bench_stress.json --png bench_stress.png \
                --render-csv bench_stress_render.csv ;;
        *)
            "$HBIG" bench "$study" --threads "$THREADS" --work "$WORK" --out "bench_$study" ;;
    esac 2>&1 | tee -a "$study.txt"
done
