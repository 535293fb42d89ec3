#!/usr/bin/env bash
# Installs the Debian 12 packages semfuse builds and tests with, Node.js
# (Debian's nodejs and npm, unless a node is already on PATH), and the npm
# packages pinned in tools/*/package-lock.json: the Khronos glTF-Validator
# and onnxruntime-node for the ONNX sidecar. Idempotent: it asks apt-get
# only for what is missing and runs npm only when a folder's node_modules is
# missing or older than its lockfile, so a second run does nothing.
#
#   scripts/install-deps.sh          build + test packages
#   scripts/install-deps.sh bench    the same (Open3D is a test package now)
#   scripts/install-deps.sh models   also python3-torch and python3-torchvision
#                                    (tools/models: training and exporting ONNX models)
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  glslang-tools spirv-tools
  # test_pass_declarations reflects the shaders with spirv-cross's C++ library.
  libspirv-cross-c-shared-dev
  libeigen3-dev libopencv-dev libtinygltf-dev nlohmann-json3-dev
  libgtest-dev zlib1g-dev libminizip-dev libdeflate-dev libcli11-dev
  # ply.open3d checks that Open3D reads our PLY; make bench compares with it.
  python3-open3d python3-numpy
  # The fuzz harnesses (tests/fuzz; ctest fuzz.*, make fuzz): clang with
  # libFuzzer and the sanitizer runtimes, and llvm-symbolizer for their
  # stack traces.
  clang-14 libclang-rt-14-dev llvm-14
)
# Node.js for the ONNX sidecar and the glTF-Validator: Debian's, unless a
# node is already installed (another build, e.g. NodeSource's, which bundles
# npm and conflicts with Debian's npm package).
if ! command -v node >/dev/null && ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi
if [[ "${1:-}" == "models" ]]; then
  packages+=(python3-torch python3-torchvision)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "install-deps: installing ${missing[*]}" >&2
  sudo=""
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
    sudo="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm packages, each pinned by its folder's package-lock.json: the Khronos
# glTF-Validator (the gltf.validator test) and onnxruntime-node (the ONNX
# sidecar, tools/sidecar). Only when node_modules is missing or older than
# the lockfile: npm ci records what it installed in node_modules/.package-lock.json.
# onnxruntime-node's install script would download CUDA libraries; it is
# skipped (--ignore-scripts, ONNXRUNTIME_NODE_INSTALL=skip): the CPU library
# ships inside the package.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
for dir in "$root/tools/gltf-validator" "$root/tools/sidecar"; do
  installed_lock="$dir/node_modules/.package-lock.json"
  if ! command -v npm >/dev/null; then
    echo "install-deps: npm not found; the tests that need $(basename "$dir") will be skipped" >&2
    continue
  fi
  if [[ ! -f "$installed_lock" || "$dir/package-lock.json" -nt "$installed_lock" ]]; then
    echo "install-deps: npm ci in $dir" >&2
    # Offline, npm ci fails: say so and go on, the tests are then skipped.
    (cd "$dir" && ONNXRUNTIME_NODE_INSTALL=skip ONNXRUNTIME_NODE_INSTALL_CUDA=skip \
      npm ci --ignore-scripts --no-audit --no-fund --loglevel=error) ||
      echo "install-deps: npm ci failed in $dir; the tests that need it will be skipped" >&2
  fi
done
