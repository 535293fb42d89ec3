#!/usr/bin/env python3
"""make bench-accuracy: seed 002's Table 1 on synthetic ScanNet-style scans.

For each scan (written by `semfuse synth` unless present), runs semfuse
reconstruct geometry-only, then with --semantics simulated and naive and
adaptive weights, scores each labelled mesh with `semfuse eval`, and prints
the 2D input's mIoU, the fused 3D mIoU (ScanNet protocol and seed 002's
voxel protocol) per setting, and the per-frame cost of semantic fusion
against geometry-only integration, measured in the same run. The CRF
columns: each labelled output (written with --export-probs --color rgb, so
`semfuse crf` can read it back) refined by `semfuse crf` with its defaults
(seed 002's kernels, 5 iterations, the floor prior, identity confusion) and
scored the same way; the CRF's own time is reported beside it.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def run(cmd):
    print("  $ " + " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def median(report, key):
    t = report["timings_ms"].get(key)
    return t["median"] if t else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--semfuse", default="build/semfuse")
    ap.add_argument("--out", default="out/bench-accuracy")
    ap.add_argument("--scans", type=int, default=3)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--segmenter-seed", type=int, default=1)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for k in range(args.scans):
        name = f"scene{k:04d}_00"
        scan = os.path.join(args.out, name)
        print(f"== {name}: {args.frames} frames, {args.size}, synth seed {k + 1}", flush=True)
        if not os.path.exists(os.path.join(scan, name + ".sens")):
            run([args.semfuse, "synth", "--out", args.out, "--name", name, "--frames", str(args.frames),
                 "--size", args.size, "--seed", str(k + 1), "--force", "--quiet"])
        row = {"scan": name}
        geometry = os.path.join(args.out, name + "-geometry")
        run([args.semfuse, "reconstruct", scan, "-o", geometry, "--quiet", "--decode-threads", "2"])
        g = json.load(open(os.path.join(geometry, "report.json")))
        row["geometry_ms"] = median(g, "integrate")
        for weights in ("naive", "adaptive"):
            out = os.path.join(args.out, f"{name}-{weights}")
            run([args.semfuse, "reconstruct", scan, "-o", out, "--quiet", "--semantics",
                 f"simulated:{args.segmenter_seed}", "--weights", weights, "--export-probs", "--color", "rgb"])
            run([args.semfuse, "eval", out, "--gt", scan, "--quiet"])
            r = json.load(open(os.path.join(out, "report.json")))
            e = json.load(open(os.path.join(out, "eval.json")))
            row[weights] = {
                "scannet_miou": e["scannet"]["miou"],
                "voxel_miou": e["voxel"]["miou"],
                "voxel_accuracy": e["voxel"].get("global_accuracy"),
                "integrate_ms": median(r, "integrate") + median(r, "semantics"),
                "vertices": r["mesh"]["vertices"],
            }
            refined = out + "-crf"
            run([args.semfuse, "crf", out, "-o", refined, "--quiet"])
            run([args.semfuse, "eval", refined, "--gt", scan, "--quiet"])
            c = json.load(open(os.path.join(refined, "report.json")))
            ec = json.load(open(os.path.join(refined, "eval.json")))
            row[weights + "_crf"] = {
                "scannet_miou": ec["scannet"]["miou"],
                "voxel_miou": ec["voxel"]["miou"],
                "voxel_accuracy": ec["voxel"].get("global_accuracy"),
                "crf_ms": c["crf"]["time_ms"]["total"],
                "lattice_points": c["crf"]["lattice_points"]["total"],
            }
            row["miou_2d"] = r["semantics"]["source_2d"]["mean_iou"]
            row["bytes_per_voxel"] = r["semantics"]["bytes_per_voxel"]
        rows.append(row)

    print()
    print("| scan | 2D input mIoU | naive: ScanNet mIoU | naive: voxel mIoU | adaptive: ScanNet mIoU | adaptive: voxel mIoU |"
          " geometry ms/frame | semantic ms/frame | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        ratio = r["adaptive"]["integrate_ms"] / r["geometry_ms"] if r["geometry_ms"] else float("nan")
        print(f"| {r['scan']} | {100 * r['miou_2d']:.1f} | {100 * r['naive']['scannet_miou']:.1f} |"
              f" {100 * r['naive']['voxel_miou']:.1f} | {100 * r['adaptive']['scannet_miou']:.1f} |"
              f" {100 * r['adaptive']['voxel_miou']:.1f} | {r['geometry_ms']:.1f} | {r['adaptive']['integrate_ms']:.1f} |"
              f" {ratio:.2f} |")
    mean = lambda f: statistics.mean(f(r) for r in rows)
    print(f"| mean | {100 * mean(lambda r: r['miou_2d']):.1f} | {100 * mean(lambda r: r['naive']['scannet_miou']):.1f} |"
          f" {100 * mean(lambda r: r['naive']['voxel_miou']):.1f} | {100 * mean(lambda r: r['adaptive']['scannet_miou']):.1f} |"
          f" {100 * mean(lambda r: r['adaptive']['voxel_miou']):.1f} | | | |")
    print()
    print("| scan | vertices | naive: ScanNet mIoU | naive + CRF | naive: voxel mIoU | naive + CRF |"
          " adaptive: ScanNet mIoU | adaptive + CRF | adaptive: voxel mIoU | adaptive + CRF | CRF s | lattice points |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        n, nc, a, ac = r["naive"], r["naive_crf"], r["adaptive"], r["adaptive_crf"]
        print(f"| {r['scan']} | {a['vertices']} | {100 * n['scannet_miou']:.1f} | {100 * nc['scannet_miou']:.1f} |"
              f" {100 * n['voxel_miou']:.1f} | {100 * nc['voxel_miou']:.1f} | {100 * a['scannet_miou']:.1f} |"
              f" {100 * ac['scannet_miou']:.1f} | {100 * a['voxel_miou']:.1f} | {100 * ac['voxel_miou']:.1f} |"
              f" {ac['crf_ms'] / 1000:.1f} | {ac['lattice_points']} |")
    print(f"| mean | | {100 * mean(lambda r: r['naive']['scannet_miou']):.1f} | {100 * mean(lambda r: r['naive_crf']['scannet_miou']):.1f} |"
          f" {100 * mean(lambda r: r['naive']['voxel_miou']):.1f} | {100 * mean(lambda r: r['naive_crf']['voxel_miou']):.1f} |"
          f" {100 * mean(lambda r: r['adaptive']['scannet_miou']):.1f} | {100 * mean(lambda r: r['adaptive_crf']['scannet_miou']):.1f} |"
          f" {100 * mean(lambda r: r['adaptive']['voxel_miou']):.1f} | {100 * mean(lambda r: r['adaptive_crf']['voxel_miou']):.1f} | | |")
    json.dump({"command": " ".join(sys.argv), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "rows": rows},
              open(os.path.join(args.out, "results.json"), "w"), indent=2)
    print(f"\nwrote {os.path.join(args.out, 'results.json')}")


if __name__ == "__main__":
    main()
