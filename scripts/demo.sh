#!/usr/bin/env bash
# make demo: reconstructs two scans and says where the meshes are.
#   1. the real RGB-D frames in ../shared/data/tsdf-fusion-sample, when present
#   2. a synthetic room rendered from exact geometry (always), then scored
#      against its true surface
set -euo pipefail
build=${1:-build}
shared=${2:-../shared}
out=out/demo
mkdir -p "$out"

semfuse="$build/semfuse"
make_scan="$build/semfuse-make-analytic-scan"

sample="$shared/data/tsdf-fusion-sample"
if [[ -d "$sample" ]]; then
  echo "== real frames: $sample"
  "$semfuse" reconstruct "$sample" -o "$out/tsdf-fusion-sample"
else
  echo "== $sample not found: skipping the real-frame demo"
fi

echo "== synthetic room: 120 frames, 640x480, Kinect-like depth noise"
"$make_scan" --out "$out/analytic-room-scan" --frames 120 --size 640x480 --noise 1 --seed 7 --force --quiet
"$semfuse" reconstruct "$out/analytic-room-scan" -o "$out/analytic-room"
"$build/semfuse-mesh-error" "$out/analytic-room-scan" "$out/analytic-room/mesh.ply"

echo
for d in "$out"/tsdf-fusion-sample "$out"/analytic-room; do
  [[ -f "$d/report.json" ]] || continue
  python3 - "$d" <<'PY'
import json, sys
d = sys.argv[1]
r = json.load(open(f"{d}/report.json"))
t = r["timings_ms"]
print(f"{d}/mesh.ply: {r['mesh']['vertices']} vertices, {r['mesh']['triangles']} triangles; "
      f"{r['frames']['integrated']} frames on {r['device']}: integrate {t['integrate']['median']:.1f} ms/frame "
      f"(median), mesh {t['mesh']['total']:.0f} ms, end to end {t['end_to_end']['total'] / 1000:.1f} s")
PY
done
