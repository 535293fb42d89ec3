#!/usr/bin/python3
"""Trains the small Mask R-CNN of maskrcnn_lite.py (torchvision's MaskRCNN
on a light backbone) on semfuse synthetic scans and exports it as ONNX with
its model contract (docs/sidecar.md).

    nice -n 19 /usr/bin/python3 tools/models/train_maskrcnn.py \
        --train out/train/train --out tools/models/maskrcnn_lite --minutes 25

Offline: Debian's python3-torch and python3-torchvision, random (seeded)
initial weights, nothing downloaded. Instances come from instance-filt,
their class from the majority of label-filt under the mask, mapped to the
18 classes of ScanNet's instance benchmark (label 0 is the background).
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from maskrcnn_lite import maskrcnn_contract, maskrcnn_lite  # noqa: E402
from scan_data import INSTANCE18_IDS, INSTANCE18_NAMES, load_scene, lookup_table, scenes_in  # noqa: E402

MIN_PIXELS = 60


def frame_targets(labels, instances, table):
    """Per instance in one frame: (class 1..18, HxW bool mask, box)."""
    out = []
    for inst in np.unique(instances):
        if inst == 0:
            continue
        mask = instances == inst
        if mask.sum() < MIN_PIXELS:
            continue
        classes = table[labels[mask]]
        classes = classes[classes < len(INSTANCE18_IDS)]
        if len(classes) == 0:
            continue
        c = np.bincount(classes).argmax()
        ys, xs = np.nonzero(mask)
        out.append((int(c) + 1, mask, [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]))
    return out


def prepare(scene_dirs, every):
    images, targets = [], []
    for d in scene_dirs:
        s = load_scene(d, every)
        table = lookup_table(s["label_map"], INSTANCE18_IDS, background=255)
        for rgb, lab, ins in zip(s["rgb"], s["labels"], s["instances"]):
            t = frame_targets(lab, ins, table)
            if not t:
                continue
            images.append(rgb)
            targets.append(t)
        print(f"  {d}: {len(s['rgb'])} frames", flush=True)
    return images, targets


def to_target(t, flip, width):
    labels = torch.tensor([c for c, _, _ in t], dtype=torch.int64)
    masks = np.stack([m for _, m, _ in t])
    boxes = np.array([b for _, _, b in t], dtype=np.float32)
    if flip:
        masks = masks[:, :, ::-1]
        boxes = np.stack([width - boxes[:, 2], boxes[:, 1], width - boxes[:, 0], boxes[:, 3]], axis=1)
    return {"labels": labels, "masks": torch.from_numpy(masks.copy()).to(torch.uint8), "boxes": torch.from_numpy(boxes)}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--train", required=True)
    p.add_argument("--out", required=True, help="output path without extension")
    p.add_argument("--every", type=int, default=1)
    p.add_argument("--minutes", type=float, default=25)
    p.add_argument("--batch", type=int, default=2)
    p.add_argument("--lr", type=float, default=0.01)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.set_num_threads(a.threads)
    images, targets = prepare(scenes_in(a.train), a.every)
    h, w = images[0].shape[:2]
    model = maskrcnn_lite(len(INSTANCE18_IDS) + 1, min_size=h, max_size=w)
    params = sum(p.numel() for p in model.parameters())
    print(f"{len(images)} frames at {w}x{h}, {sum(len(t) for t in targets)} instances, {params} parameters", flush=True)
    opt = torch.optim.SGD(model.parameters(), lr=a.lr, momentum=0.9, weight_decay=1e-4)
    start, budget, step = time.time(), a.minutes * 60, 0
    model.train()
    while time.time() - start < budget:
        elapsed = time.time() - start
        warm = min(1.0, (step + 1) / 50)
        for g in opt.param_groups:
            g["lr"] = a.lr * warm * 0.5 * (1 + np.cos(np.pi * min(elapsed / budget, 1.0)))
        idx = np.random.randint(0, len(images), a.batch)
        flips = np.random.rand(a.batch) < 0.5
        batch = [torch.from_numpy(np.ascontiguousarray(images[i][:, ::-1] if f else images[i])).permute(2, 0, 1).float() / 255
                 for i, f in zip(idx, flips)]
        tgt = [to_target(targets[i], f, w) for i, f in zip(idx, flips)]
        losses = model(batch, tgt)
        loss = sum(losses.values())
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
        opt.step()
        step += 1
        if step % 20 == 0:
            parts = ", ".join(f"{k[5:]} {v.item():.3f}" for k, v in losses.items())
            print(f"step {step} ({elapsed / 60:.1f} min): loss {loss.item():.3f} ({parts})", flush=True)
    minutes = (time.time() - start) / 60
    print(f"trained {step} steps in {minutes:.1f} min", flush=True)

    model.eval()
    path = a.out + ".onnx"
    torch.onnx.export(model, ([torch.zeros(3, h, w)],), path, input_names=["image"],
                      output_names=["boxes", "labels", "scores", "masks"], opset_version=11, do_constant_folding=True)
    contract = maskrcnn_contract(
        w, h, "torchvision MaskRCNN on a light backbone (tools/models/maskrcnn_lite.py), trained by "
        "tools/models/train_maskrcnn.py on synthetic scans", 0.5, INSTANCE18_IDS, INSTANCE18_NAMES)
    contract.update({
        "training": {"command": " ".join(sys.argv), "seed": a.seed, "steps": step, "minutes": minutes,
                     "training_frames": len(images), "parameters": params},
    })
    with open(a.out + ".json", "w") as f:
        json.dump(contract, f, indent=2)
        f.write("\n")
    print(f"wrote {path} ({os.path.getsize(path)} bytes) and {a.out}.json")


if __name__ == "__main__":
    main()
