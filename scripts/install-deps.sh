#!/usr/bin/env bash
# Installs the Debian 12 packages semfuse builds and tests with. Idempotent:
# it asks apt-get only for what is missing, so a second run does nothing.
#
#   scripts/install-deps.sh          build + test packages
#   scripts/install-deps.sh bench    also Open3D, for `make bench`
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  glslang-tools spirv-tools
  libeigen3-dev libopencv-dev libtinygltf-dev nlohmann-json3-dev
  libgtest-dev zlib1g-dev libminizip-dev
)
if [[ "${1:-}" == "bench" ]]; then
  packages+=(python3-open3d python3-numpy)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
