#!/bin/sh
# The GPU check, run on a machine lent through the device tool: an NVIDIA
# GPU and none of the Debian packages. `make device-check` here builds and
# fetches what it needs, which the run carries:
#   build/semfuse-crf-bench-portable  the CRF benchmark and
#   build/semfuse-fusion-bench        fusion and meshing of the analytic room,
#                                     both needing only the C library and the
#                                     Vulkan loader
#   .gl/                              the Vulkan loader's Debian package
# It runs `make bench-crf`'s sizes, plus 4M vertices (CRF_SIZES), in one
# process: the GPU mean field against the single-threaded CPU one on that
# machine's CPU. Then `make bench`'s room (300 frames, 640x480), rendered in
# memory, fused and meshed three times (FUSION_FRAMES). Writes gpu.txt, crf.jsonl and
# fusion.json to $OUT (out/device-check/ without $OUT).
set -eu
out=${OUT:-out/device-check}
mkdir -p "$out"
for bench in build/semfuse-crf-bench-portable build/semfuse-fusion-bench; do
  if [ ! -x "$bench" ]; then
    echo "device-check: $bench is missing: run make device-check and carry it" >&2
    exit 1
  fi
done
if ! ldconfig -p | grep -q 'libvulkan\.so\.1'; then
  for f in .gl/*.deb; do
    [ -f "$f" ] || { echo "device-check: no Vulkan loader and no .gl/*.deb to unpack: carry .gl" >&2; exit 1; }
    dpkg -x "$f" /
  done
  ldconfig
fi
# The NVIDIA driver's Vulkan manifest, where these machines keep it.
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$icd" ]; then
  export VK_DRIVER_FILES="$icd"
fi
{
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null || echo "no nvidia-smi"
  nproc
  ldd --version | head -n 1
} | tee "$out/gpu.txt"
# semfuse picks a discrete GPU first and logs the device it chose.
build/semfuse-crf-bench-portable --vertices "${CRF_SIZES:-300000,1000000,4000000}" --iterations 5 |
  tee "$out/crf.jsonl"
build/semfuse-fusion-bench --frames "${FUSION_FRAMES:-300}" --rounds 3 | tee "$out/fusion.json"
