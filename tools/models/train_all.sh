#!/usr/bin/env bash
# Makes the shipped models from scratch (make models): synthetic training
# and held-out scans with `semfuse synth`, the two trainings (time-budgeted,
# at nice 19 on a shared machine), then their 2D scores on the held-out
# scans through the sidecar (semfuse-segmenter-score). Writes
# tools/models/{rdfnet_lite,maskrcnn_lite}.{onnx,json} and
# out/models/scores-*.txt. Needs python3-torch and python3-torchvision
# (scripts/install-deps.sh models) and the sidecar (node, tools/sidecar).
#
#   tools/models/train_all.sh [BUILD_DIR] [MINUTES_EACH]
set -euo pipefail
build=${1:-build}
minutes=${2:-22}
data=out/train
mkdir -p "$data" out/models
synth() {  # folder seed frames
  [[ -d "$data/$1/scene0$2_00" ]] ||
    nice -n 19 "$build/semfuse" synth --out "$data/$1" --name "scene0$2_00" --frames "$3" --size 320x240 \
      --seed "$2" --quiet
}
synth train 101 150
synth train 102 100
synth train 103 100
synth train 104 100
synth heldout 201 60
synth heldout 202 60

nice -n 19 /usr/bin/python3 tools/models/train_semantic.py --train "$data/train" --out tools/models/rdfnet_lite \
  --minutes "$minutes"
nice -n 19 /usr/bin/python3 tools/models/train_maskrcnn.py --train "$data/train" --out tools/models/maskrcnn_lite \
  --minutes "$minutes"

for model in rdfnet_lite maskrcnn_lite; do
  for scene in "$data"/heldout/scene*; do
    "$build/semfuse-segmenter-score" "$scene" --semantics "onnx:tools/models/$model.onnx" |
      tee "out/models/scores-$model-$(basename "$scene").txt"
  done
done
