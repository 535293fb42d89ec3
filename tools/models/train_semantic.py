#!/usr/bin/python3
"""Trains RDFNetLite (rdfnet_lite.py) on semfuse synthetic scans and exports
it as ONNX with its model contract (docs/sidecar.md).

    nice -n 19 /usr/bin/python3 tools/models/train_semantic.py \
        --train out/train/train --out tools/models/rdfnet_lite --minutes 25

Offline: Debian's python3-torch; weights start random (seeded), nothing is
downloaded. Classes: index 0 "other" (anything annotated outside the 20
benchmark classes, e.g. ceiling), 1..20 the ScanNet-20 classes;
unannotated pixels are ignored. The network sees the frame at --size
(area-averaged, as the host's cv::INTER_AREA does) and outputs logits at a
quarter of that; the host softmaxes and resizes them to the colour image.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rdfnet_lite import RDFNetLite  # noqa: E402
from scan_data import IGNORE, SCANNET20_IDS, SCANNET20_NAMES, load_scene, lookup_table, scenes_in  # noqa: E402

CLASS_IDS = [0] + SCANNET20_IDS  # channel -> nyu40 id (0: other)
CLASS_NAMES = ["other"] + SCANNET20_NAMES


def area_down(images, factor):
    """(N,H,W,C) float -> mean over factor x factor cells."""
    n, h, w, c = images.shape
    return images.reshape(n, h // factor, factor, w // factor, factor, c).mean(axis=(2, 4))


def prepare(scene_dirs, size, every):
    rgb, depth, labels = [], [], []
    for d in scene_dirs:
        s = load_scene(d, every)
        h, w = s["rgb"].shape[1:3]
        factor = w // size[0]
        if factor * size[0] != w or factor * size[1] != h:
            raise SystemExit(f"{d}: frames of {w}x{h} are not a multiple of --size {size[0]}x{size[1]}")
        # ScanNet id -> channel: 0 other, 1..20 the benchmark classes, IGNORE unannotated
        lab = lookup_table(s["label_map"], CLASS_IDS, background=0)[s["labels"]]
        rgb.append(area_down(s["rgb"].astype(np.float32), factor).astype(np.uint8))
        # depth: nearest (the host resizes depth with INTER_NEAREST)
        depth.append(s["depth"][:, factor // 2::factor, factor // 2::factor])
        labels.append(lab[:, factor // 2::factor, factor // 2::factor])
        print(f"  {d}: {len(s['rgb'])} frames", flush=True)
    return np.concatenate(rgb), np.concatenate(depth), np.concatenate(labels)


def class_weights(labels, classes):
    counts = np.bincount(labels[labels != IGNORE].ravel(), minlength=classes).astype(np.float64)
    freq = counts / counts.sum()
    w = 1.0 / np.sqrt(np.maximum(freq, 1e-4))
    return torch.tensor(w / w[counts > 0].mean(), dtype=torch.float32)


def to_tensors(rgb, depth, norm):
    x = torch.from_numpy(rgb).permute(0, 3, 1, 2).float() / 255.0
    x = (x - torch.tensor(norm["mean"]).view(1, 3, 1, 1)) / torch.tensor(norm["std"]).view(1, 3, 1, 1)
    d = (torch.from_numpy(depth).unsqueeze(1) - norm["depth_mean"]) / norm["depth_std"]
    return x, d


def train(args):
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    torch.set_num_threads(args.threads)
    print("loading training scans", flush=True)
    rgb, depth, labels = prepare(scenes_in(args.train), args.size, args.every)
    norm = {"mean": (rgb.reshape(-1, 3).mean(0) / 255.0).tolist(), "std": (rgb.reshape(-1, 3).std(0) / 255.0).tolist(),
            "depth_mean": float(depth[depth > 0].mean()), "depth_std": float(depth[depth > 0].std())}
    weights = class_weights(labels, len(CLASS_IDS))
    model = RDFNetLite(len(CLASS_IDS), (16, 24, 48, 64), (8, 12, 24, 32), 32)
    params = sum(p.numel() for p in model.parameters())
    print(f"{len(rgb)} frames at {args.size[0]}x{args.size[1]}, {params} parameters", flush=True)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    start = time.time()
    budget = args.minutes * 60
    step, seen = 0, 0
    model.train()
    while True:
        elapsed = time.time() - start
        if elapsed > budget or step >= args.max_steps:
            break
        # learning rate follows a cosine over the time budget
        for g in opt.param_groups:
            g["lr"] = args.lr * 0.5 * (1 + np.cos(np.pi * min(elapsed / budget, 1.0)))
        idx = np.random.randint(0, len(rgb), args.batch)
        r, d, y = rgb[idx].copy(), depth[idx].copy(), labels[idx].copy()
        flip = np.random.rand(args.batch) < 0.5
        r[flip], d[flip], y[flip] = r[flip, :, ::-1], d[flip, :, ::-1], y[flip, :, ::-1]
        x, dt = to_tensors(r, d, norm)
        x = x * (1 + 0.2 * (torch.rand(args.batch, 1, 1, 1) - 0.5)) + 0.2 * (torch.rand(args.batch, 3, 1, 1) - 0.5)
        logits = model(x, dt)
        logits = F.interpolate(logits, size=y.shape[1:], mode="bilinear", align_corners=False)
        loss = F.cross_entropy(logits, torch.from_numpy(y).long(), weight=weights, ignore_index=IGNORE)
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        seen += args.batch
        if step % 20 == 0:
            print(f"step {step} ({seen} frames, {elapsed / 60:.1f} min): loss {loss.item():.3f}", flush=True)
    print(f"trained {step} steps, {seen} frames, {(time.time() - start) / 60:.1f} min", flush=True)
    return model.eval(), norm, {"steps": step, "frames_seen": seen, "parameters": params,
                                "training_frames": int(len(rgb)), "minutes": (time.time() - start) / 60}


def export(model, norm, args, info):
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    w, h = args.size
    rgb = torch.zeros(1, 3, h, w)
    depth = torch.zeros(1, 1, h, w)
    onnx_path = args.out + ".onnx"
    torch.onnx.export(model, (rgb, depth), onnx_path, input_names=["rgb", "depth"], output_names=["logits"],
                      opset_version=13, do_constant_folding=True)
    contract = {
        "semfuse_model_contract": 1,
        "task": "semantic",
        "description": "RDFNetLite: two-branch RGB-D encoder, multi-modal fusion at 1/4, 1/8, 1/16, "
                       "RefineNet-style decoder; trained by tools/models/train_semantic.py on synthetic scans",
        "size": [w, h],
        "inputs": [
            {"name": "rgb", "kind": "rgb", "layout": "NCHW", "channel_order": "RGB", "scale": 255,
             "mean": [round(v, 5) for v in norm["mean"]], "std": [round(v, 5) for v in norm["std"]]},
            {"name": "depth", "kind": "depth", "layout": "NCHW", "mean": [round(norm["depth_mean"], 5)],
             "std": [round(norm["depth_std"], 5)]},
        ],
        "outputs": {"scores": {"name": "logits", "kind": "logits", "layout": "NCHW"}},
        "classes": [{"id": i, "name": n} for i, n in zip(CLASS_IDS, CLASS_NAMES)],
        "training": dict(info, command=" ".join(sys.argv), seed=args.seed),
    }
    with open(args.out + ".json", "w") as f:
        json.dump(contract, f, indent=2)
        f.write("\n")
    print(f"wrote {onnx_path} ({os.path.getsize(onnx_path)} bytes) and {args.out}.json")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--train", required=True, help="folder of training scene folders (semfuse synth --out)")
    p.add_argument("--out", required=True, help="output path without extension (.onnx and .json are written)")
    p.add_argument("--size", default="160x120", help="network input WxH (default 160x120)")
    p.add_argument("--every", type=int, default=1, help="use every Nth frame")
    p.add_argument("--minutes", type=float, default=25, help="training time budget")
    p.add_argument("--max-steps", type=int, default=1 << 30)
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--lr", type=float, default=4e-3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    args.size = tuple(int(v) for v in args.size.split("x"))
    model, norm, info = train(args)
    export(model, norm, args, info)


if __name__ == "__main__":
    main()
