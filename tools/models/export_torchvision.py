#!/usr/bin/python3
"""Exports torchvision segmentation and detection graphs with random
(seeded) weights as ONNX, each with a model contract, for the sidecar tests:
FCN, DeepLabV3 and LRASPP (torchvision.models.segmentation's classes on a
MobileNetV3-Large backbone at a quarter width, DeepLabV3's head at 64
channels, so the files stay small) and Mask R-CNN (maskrcnn_lite.py, torchvision's MaskRCNN).

    /usr/bin/python3 tools/models/export_torchvision.py --out tests/data/models

The graphs are what torchvision exports (same operators, same output
conventions: FCN/DeepLabV3/LRASPP upsample their logits to the input size;
Mask R-CNN takes one CHW image in 0..1 and returns boxes, labels, scores and
masks pasted at the input size); only the backbone width differs from the
published models. Random weights: the tests check that they load and run
and that their outputs become valid confidences, not that they are right.
"""
import argparse
import json
import os
import sys

import torch
import torchvision
from torchvision.models import mobilenet_v3_large
from torchvision.models._utils import IntermediateLayerGetter
from torchvision.models.segmentation.deeplabv3 import ASPP, DeepLabV3
from torchvision.models.segmentation.fcn import FCN, FCNHead
from torchvision.models.segmentation.lraspp import _lraspp_mobilenetv3

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from maskrcnn_lite import maskrcnn_contract, maskrcnn_lite  # noqa: E402
from scan_data import INSTANCE18_IDS, INSTANCE18_NAMES, SCANNET20_IDS, SCANNET20_NAMES  # noqa: E402

IMAGENET_MEAN = [0.485, 0.456, 0.406]
IMAGENET_STD = [0.229, 0.224, 0.225]
WIDTH, HEIGHT = 64, 48


class OutOnly(torch.nn.Module):
    """torchvision's segmentation models return {"out": ...}; ONNX takes the tensor."""

    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, x):
        return self.model(x)["out"]


def backbone(dilated):
    return mobilenet_v3_large(weights=None, width_mult=0.25, dilated=dilated)


def fcn(classes):
    features = backbone(dilated=True).features
    last = str(len(features) - 1)
    channels = features[-1].out_channels
    return FCN(IntermediateLayerGetter(features, {last: "out"}), FCNHead(channels, classes))


def deeplabv3(classes):
    # torchvision's DeepLabV3 and ASPP (rates 12, 24, 36) on the dilated
    # backbone; DeepLabHead's layers with 64 channels instead of 256, which
    # would make the file 12 MB.
    features = backbone(dilated=True).features
    last = str(len(features) - 1)
    channels = features[-1].out_channels
    head = torch.nn.Sequential(ASPP(channels, [12, 24, 36], 64), torch.nn.Conv2d(64, 64, 3, padding=1, bias=False),
                               torch.nn.BatchNorm2d(64), torch.nn.ReLU(), torch.nn.Conv2d(64, classes, 1))
    return DeepLabV3(IntermediateLayerGetter(features, {last: "out"}), head)


def segmentation_contract(name, classes_ids, names, output="out"):
    return {
        "semfuse_model_contract": 1,
        "task": "semantic",
        "description": f"torchvision {name}, random weights (tools/models/export_torchvision.py)",
        "size": [WIDTH, HEIGHT],
        "inputs": [{"name": "image", "kind": "rgb", "layout": "NCHW", "channel_order": "RGB", "scale": 255,
                    "mean": IMAGENET_MEAN, "std": IMAGENET_STD}],
        "outputs": {"scores": {"name": output, "kind": "logits", "layout": "NCHW"}},
        "classes": [{"id": i, "name": n} for i, n in zip(classes_ids, names)],
    }


def write(out, name, model, args, contract, **export):
    path = os.path.join(out, name + ".onnx")
    torch.onnx.export(model, args, path, do_constant_folding=True, **export)
    with open(os.path.join(out, name + ".json"), "w") as f:
        json.dump(contract, f, indent=2)
        f.write("\n")
    print(f"{path}: {os.path.getsize(path)} bytes")


def bench_graphs(out):
    """Graphs for semfuse-sidecar-bench: a 1x1 convolution from RGB to 20
    logits, so inference is nearly free and what is measured is the
    sidecar's overhead (pipes, framing, conversions). At full 640x480 and at
    a quarter of it (160x120, the shipped model's input)."""
    for name, (w, h) in {"bench_640x480": (640, 480), "bench_160x120": (160, 120)}.items():
        conv = torch.nn.Conv2d(3, 20, 1)
        contract = segmentation_contract("1x1 convolution (overhead benchmark)", SCANNET20_IDS, SCANNET20_NAMES,
                                         output="logits")
        contract["size"] = [w, h]
        contract["inputs"][0]["name"] = "rgb"
        write(out, name, conv.eval(), (torch.rand(1, 3, h, w),), contract, input_names=["rgb"],
              output_names=["logits"], opset_version=13)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True)
    p.add_argument("--seed", type=int, default=6)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    torch.manual_seed(a.seed)
    print(f"torch {torch.__version__}, torchvision {torchvision.__version__}")
    # 21 outputs: "other" (id 0) and the ScanNet-20 classes, as a user's
    # network with a background class has.
    ids, names = [0] + SCANNET20_IDS, ["other"] + SCANNET20_NAMES
    image = torch.rand(1, 3, HEIGHT, WIDTH)
    seg = dict(input_names=["image"], output_names=["out"], opset_version=13)
    write(a.out, "fcn", OutOnly(fcn(len(ids))).eval(), (image,), segmentation_contract("FCN", ids, names), **seg)
    write(a.out, "deeplabv3", OutOnly(deeplabv3(len(ids))).eval(), (image,),
          segmentation_contract("DeepLabV3", ids, names), **seg)
    write(a.out, "lraspp", OutOnly(_lraspp_mobilenetv3(backbone(False), len(ids))).eval(), (image,),
          segmentation_contract("LRASPP", ids, names), **seg)

    # Mask R-CNN: label 0 is the background, 1..18 the instance classes.
    model = maskrcnn_lite(len(INSTANCE18_IDS) + 1, min_size=HEIGHT, max_size=WIDTH).eval()
    # Random weights score everything about 1/19: accept all, so masks flow.
    model.roi_heads.score_thresh = 0.0
    contract = maskrcnn_contract(
        WIDTH, HEIGHT, "torchvision MaskRCNN on a light backbone, random weights (tools/models/export_torchvision.py)",
        0.0, INSTANCE18_IDS, INSTANCE18_NAMES)
    bench_graphs(a.out)
    write(a.out, "maskrcnn", model, ([image[0]],), contract, input_names=["image"],
          output_names=["boxes", "labels", "scores", "masks"], opset_version=11)


if __name__ == "__main__":
    main()
