#!/usr/bin/env bash
# Fuzzing (README "Fuzzing"): builds the fuzz preset (clang, AddressSanitizer
# + UBSan, libFuzzer) and runs each target for SECONDS (default 60) from a
# seed corpus: the schema verdict set and the shipped Cornell box for the
# glTF loaders (the .gltf files also wrapped into .glb) with an animated file
# from fuzz/corpus/gltf, fuzz/corpus/ for the
# query text and the HBIG build, and every regression file under
# tests/tracer/fuzz_regressions/. Any finding (crash, sanitizer report,
# uncaught exception, timeout, memory past the limit) stops that target with
# a non-zero status and leaves the input in build/fuzz/run/TARGET-*; this
# script then fails. Usage: tools/fuzz.sh [SECONDS] [TARGET...]
# With PARALLEL=1 the targets run at the same time (each still one process,
# at nice 19), so a long run of all four takes SECONDS of wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(fuzz_gltf fuzz_glb fuzz_query_text fuzz_hbig_build)
tools/setup.sh
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
run=build/fuzz/run
rm -rf "$run"
mkdir -p "$run"/seeds_gltf "$run"/seeds_glb
cp tests/tracer/gltf_schema/*.gltf "$run"/seeds_gltf/
cp scenes/cornell/cornell.glb "$run"/seeds_glb/
cp tests/tracer/fuzz_regressions/*.gltf "$run"/seeds_gltf/
cp tests/tracer/fuzz_regressions/*.gltf "$run"/seeds_glb/
cp fuzz/corpus/gltf/*.gltf "$run"/seeds_gltf/  # an animated file (every interpolation, pointers); a WebP texture on an unlit material; a Draco and a meshopt grid
python3 - "$run"/seeds_gltf "$run"/seeds_glb <<'PY'
import pathlib, struct, sys
src, dst = map(pathlib.Path, sys.argv[1:])
for f in sorted(src.glob('*.gltf')):
    j = f.read_bytes()
    j += b' ' * (-len(j) % 4)
    glb = struct.pack('<III', 0x46546C67, 2, 12 + 8 + len(j)) + struct.pack('<II', len(j), 0x4E4F534A) + j
    (dst / (f.stem + '.glb')).write_bytes(glb)
PY
fuzz_one() {
  local t=$1 seeds
  case $t in
    fuzz_gltf) seeds="$run/seeds_gltf" ;;
    fuzz_glb) seeds="$run/seeds_glb" ;;
    fuzz_query_text) seeds=fuzz/corpus/query ;;
    fuzz_hbig_build) seeds=fuzz/corpus/hbig_build ;;
  esac
  mkdir -p "$run/corpus_$t"
  if ! nice -n "${NICE:-0}" build/fuzz/fuzz/"$t" -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=30 -max_len=65536 \
       -print_final_stats=1 -artifact_prefix="$run/$t-" "$run/corpus_$t" $seeds > "$run/$t.log" 2>&1; then
    echo "tools/fuzz.sh: $t found a problem:" >&2
    tail -40 "$run/$t.log" >&2
    return 1
  fi
  echo "=== $t: ${seconds} s, no finding ==="
  grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|cov:" "$run/$t.log" | tail -3
}
for t in "${targets[@]}"; do
  case $t in
    fuzz_gltf|fuzz_glb|fuzz_query_text|fuzz_hbig_build) ;;
    *) echo "tools/fuzz.sh: unknown target $t" >&2; exit 2 ;;
  esac
done
status=0
if [ "${PARALLEL:-0}" = 1 ]; then
  NICE=${NICE:-19}
  pids=()
  for t in "${targets[@]}"; do fuzz_one "$t" & pids+=($!); done
  for p in "${pids[@]}"; do wait "$p" || status=1; done
else
  for t in "${targets[@]}"; do fuzz_one "$t" || status=1; done
fi
exit $status
