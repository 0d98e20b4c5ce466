#!/usr/bin/env bash
# Reruns every `hbig bench` study at its default size with 2 threads and
# writes the tables, JSON and plots that docs/benchmarks.md shows into
# docs/benchmarks/ (about 25 minutes on 2 cores, 7 of them `sampling`'s
# converged references; run it on a quiet machine,
# the ratios are measured side by side but noise still shows).
#
#   tools/bench_docs.sh [HBIG] [OUT]
#     HBIG  the hbig program (default build/release/tools/hbig)
#     OUT   folder for the results (default docs/benchmarks)
# Environment: THREADS (default 2), WORK (scattered scenes, default build/bench-work),
# STUDIES (default: every study of `hbig bench --list`), ARGS (extra options
# for every study, e.g. --quick).
# Per study STUDY: STUDY.txt (what it printed) and bench_STUDY.csv, .json, _*.png.
set -euo pipefail
HBIG=$(realpath "${1:-build/release/tools/hbig}")
OUT=${2:-docs/benchmarks}
THREADS=${THREADS:-2}
WORK=$(realpath -m "${WORK:-build/bench-work}")
STUDIES=${STUDIES:-$("$HBIG" bench --list | awk '{ print $1 }')}
export LP_NUM_THREADS=${LP_NUM_THREADS:-$THREADS}
mkdir -p "$OUT" "$WORK"
cd "$OUT"
for study in $STUDIES; do
    args=(--threads "$THREADS" --out "bench_$study")
    # The studies that scatter scenes take --work.
    if "$HBIG" bench "$study" --help | grep -q -- '--work'; then args+=(--work "$WORK"); fi
    echo "== hbig bench $study" | tee "$study.txt"
    # shellcheck disable=SC2086  # ARGS is split on purpose
    "$HBIG" bench "$study" "${args[@]}" ${ARGS:-} 2>&1 | tee -a "$study.txt"
done
