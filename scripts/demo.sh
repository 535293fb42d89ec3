#!/usr/bin/env bash
# make demo: reconstructs two scans and says where the meshes are.
#   1. the real RGB-D frames in ../shared/data/tsdf-fusion-sample, when present
#   2. a synthetic ScanNet-style scan (always): `semfuse synth` writes it with
#      its ground truth, `semfuse reconstruct` fuses it and renders a preview,
#      and the mesh is scored against the ground-truth mesh
#   3. semantic fusion of that scan, scored with `semfuse eval`: the 2D source
#      is the shipped ONNX model (tools/models/rdfnet_lite.onnx, run by the
#      sidecar) when Node.js and onnxruntime-node are installed, else the
#      simulated segmenter; the demo says which it used
set -euo pipefail
build=${1:-build}
shared=${2:-../shared}
out=out/demo
mkdir -p "$out"

semfuse="$build/semfuse"

sample="$shared/data/tsdf-fusion-sample"
if [[ -d "$sample" ]]; then
  echo "== real frames: $sample"
  "$semfuse" reconstruct "$sample" -o "$out/tsdf-fusion-sample" --preview
else
  echo "== $sample not found: skipping the real-frame demo"
fi

# Every 7th frame of a 1,400-frame walk: the whole room in 200 frames, as
# ScanNet's 25k-frame set keeps every 100th.
echo "== synthetic ScanNet-style scan: 200 frames (every 7th of a walk), depth 640x480 and colour 1296x968 as ScanNet's, sensor noise"
"$semfuse" synth --out "$out" --name scene0000_00 --frames 200 --frame-step 7 --depth-size 640x480 --color-size 1296x968 \
  --seed 7 --force
"$semfuse" info "$out/scene0000_00"
"$semfuse" reconstruct "$out/scene0000_00" -o "$out/scene0000_00-mesh" --preview
"$build/semfuse-mesh-error" "$out/scene0000_00" "$out/scene0000_00-mesh/mesh.ply"
echo "== the same scan labelled: simulated 2D segmenter, semantic fusion, the GPU CRF (--crf), scored"
"$semfuse" reconstruct "$out/scene0000_00" -o "$out/scene0000_00-labelled" --semantics simulated --crf --quiet
"$semfuse" eval "$out/scene0000_00-labelled" --gt "$out/scene0000_00" | grep -E "mIoU"

model=tools/models/rdfnet_lite.onnx
missing=()
command -v node >/dev/null || missing+=("node")
[[ -f tools/sidecar/node_modules/onnxruntime-node/package.json ]] || missing+=("tools/sidecar/node_modules")
[[ -f "$model" ]] || missing+=("$model")
if [[ ${#missing[@]} -eq 0 ]]; then
  source="onnx:$model"
  why="the shipped RGB-D model, run by the ONNX sidecar (node $(node --version))"
else
  source="simulated"
  why="the simulated 2D network, since ${missing[*]} is missing (scripts/install-deps.sh installs node and the sidecar's packages)"
fi
echo "== semantic fusion of the synthetic scan; 2D source: $source, $why"
"$semfuse" reconstruct "$out/scene0000_00" -o "$out/scene0000_00-semantic" --semantics "$source"
"$semfuse" eval "$out/scene0000_00-semantic" --gt "$out/scene0000_00"

echo
for d in "$out"/tsdf-fusion-sample "$out"/scene0000_00-mesh "$out"/scene0000_00-semantic; do
  [[ -f "$d/report.json" ]] || continue
  python3 - "$d" <<'PY'
import json, sys
d = sys.argv[1]
r = json.load(open(f"{d}/report.json"))
t = r["timings_ms"]
import os
also = ", ".join(f for f in ("mesh.ply", "preview.png") if os.path.exists(f"{d}/{f}"))
print(f"{d}/mesh.glb (and {also}): {r['mesh']['vertices']} vertices, {r['mesh']['triangles']} triangles; "
      f"{r['frames']['integrated']} frames on {r['device']}: integrate {t['integrate']['median']:.1f} ms/frame "
      f"(median), mesh {t['mesh']['total']:.0f} ms, end to end {t['end_to_end']['total'] / 1000:.1f} s")
if "semantics" in r:
    extra = "".join(f", {k} {t[k]['median']:.1f}" for k in ("inference", "ipc", "convert") if k in t)
    print(f"  semantics from {r['semantics']['source']}: segment {t['segment']['median']:.1f} ms/frame{extra}, "
          f"fusion waited {t['gpu_idle']['median']:.1f} ms/frame (median)")
PY
done
