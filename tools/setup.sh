#!/usr/bin/env bash
# Installs every Debian package hbig needs (idempotent, non-interactive).
# Usage: tools/setup.sh            (run as root, or with sudo available)
#        tools/setup.sh --cycles   (also Blender, for tools/compare_cycles.sh)
#        tools/setup.sh --slurm    (also Slurm and munge, for tools/slurm_local.sh)
#        tools/setup.sh --testmodels (also assimp-testmodels, 75 MB, whose Draco
#                                  engine tracer_gltf_compression_test renders; skipped without)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libembree-dev libtbb-dev
  libopenimageio-dev openimageio-tools libopenexr-dev
  libtinygltf-dev libstb-dev nlohmann-json3-dev libsimdjson-dev libwebp-dev
  libdraco-dev libmeshoptimizer-dev
  libglm-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools glslang-tools
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  gnuplot-nox jq
  clang libclang-rt-14-dev python3
)
# The independent renderer the units are checked against (Cycles, headless;
# its glTF exporter needs numpy).
if [ "${1:-}" = "--cycles" ]; then packages+=(blender python3-numpy); fi
# A one-node Slurm cluster for the farm's tests (tools/slurm_local.sh).
if [ "${1:-}" = "--slurm" ]; then packages+=(slurmctld slurmd slurm-client munge); fi
# Third-party glTF files (docs/gltf.md, "Compressed geometry").
if [ "${1:-}" = "--testmodels" ]; then packages+=(assimp-testmodels); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
