#!/usr/bin/env bash
# Installs the Debian 12 packages semfuse builds and tests with, and the
# Khronos glTF-Validator (npm) when npm is there. Idempotent: it asks apt-get
# only for what is missing and runs npm only when the validator is missing or
# out of date, so a second run does nothing.
#
#   scripts/install-deps.sh          build + test packages
#   scripts/install-deps.sh bench    the same (Open3D is a test package now)
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  glslang-tools spirv-tools
  libeigen3-dev libopencv-dev libtinygltf-dev nlohmann-json3-dev
  libgtest-dev zlib1g-dev libminizip-dev
  # ply.open3d checks that Open3D reads our PLY; make bench compares with it.
  python3-open3d python3-numpy
)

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

# The Khronos glTF-Validator (npm gltf-validator, pinned in
# tools/gltf-validator/package-lock.json) for the gltf.validator test. Only
# where npm already exists (the test is skipped without it), and only when
# node_modules is missing or older than the lockfile: npm ci records what it
# installed in node_modules/.package-lock.json.
validator_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tools/gltf-validator"
installed_lock="$validator_dir/node_modules/.package-lock.json"
if command -v npm >/dev/null; then
  if [[ ! -f "$installed_lock" || "$validator_dir/package-lock.json" -nt "$installed_lock" ]]; then
    echo "install-deps: npm ci in $validator_dir" >&2
    # Offline, npm ci fails: say so and go on, the test is then skipped.
    (cd "$validator_dir" && npm ci --no-audit --no-fund --loglevel=error) ||
      echo "install-deps: npm ci failed; the glTF-Validator test will be skipped" >&2
  fi
else
  echo "install-deps: npm not found; the glTF-Validator test will be skipped" >&2
fi
