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
scored the same way; the CRF's own time is reported beside it. The last
CRF column gives the semantic kernel a confusion matrix measured on a
held-out scan (`--confusion-seed`, never one of the scored scans): that
scan fused with adaptive weights and scored by `semfuse eval`, whose
eval.json `semfuse crf --crf-confusion` reads.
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


def size_args(args):
    """synth's cameras: ScanNet's two (--depth-size, --color-size) unless --size gives one."""
    if args.size:
        return ["--size", args.size]
    return ["--depth-size", args.depth_size, "--color-size", args.color_size]


def size_text(args):
    return args.size if args.size else f"depth {args.depth_size}, colour {args.color_size}"


def synth(args, name, seed):
    scan = os.path.join(args.out, name)
    if not os.path.exists(os.path.join(scan, name + ".sens")):
        run([args.semfuse, "synth", "--out", args.out, "--name", name, "--frames", str(args.frames),
             *size_args(args), "--seed", str(seed), "--force", "--quiet"])
    return scan


def held_out_confusion(args):
    """eval.json of the held-out scan fused with adaptive weights: what the
    2D source confuses, measured where no scored scan's ground truth is."""
    name = "heldout_00"
    print(f"== {name}: the confusion matrix's scan, synth seed {args.confusion_seed}", flush=True)
    scan = synth(args, name, args.confusion_seed)
    out = os.path.join(args.out, name + "-adaptive")
    run([args.semfuse, "reconstruct", scan, "-o", out, "--quiet", "--semantics", f"simulated:{args.segmenter_seed}"])
    run([args.semfuse, "eval", out, "--gt", scan, "--quiet"])
    return os.path.join(out, "eval.json")


def refine_and_score(args, out, refined, scan, extra=()):
    run([args.semfuse, "crf", out, "-o", refined, "--quiet", *extra])
    run([args.semfuse, "eval", refined, "--gt", scan, "--quiet"])
    c = json.load(open(os.path.join(refined, "report.json")))
    ec = json.load(open(os.path.join(refined, "eval.json")))
    return {
        "scannet_miou": ec["scannet"]["miou"],
        "voxel_miou": ec["voxel"]["miou"],
        "voxel_accuracy": ec["voxel"].get("global_accuracy"),
        "crf_ms": c["crf"]["time_ms"]["total"],
        "lattice_points": c["crf"]["lattice_points"]["total"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--semfuse", default="build/semfuse")
    ap.add_argument("--out", default="out/bench-accuracy")
    ap.add_argument("--scans", type=int, default=3)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--depth-size", default="640x480", help="synth's depth camera (default ScanNet's 640x480)")
    ap.add_argument("--color-size", default="1296x968", help="synth's colour camera (default ScanNet's 1296x968)")
    ap.add_argument("--size", help="one camera for depth and colour instead (synth --size)")
    ap.add_argument("--segmenter-seed", type=int, default=1)
    ap.add_argument("--confusion-seed", type=int, default=1000,
                    help="synth seed of the held-out scan whose eval.json is the CRF's confusion matrix (default 1000)")
    args = ap.parse_args()
    if 1 <= args.confusion_seed <= args.scans:
        ap.error(f"--confusion-seed {args.confusion_seed} is one of the scored scans' seeds (1..{args.scans})")
    os.makedirs(args.out, exist_ok=True)
    confusion = held_out_confusion(args)
    rows = []
    for k in range(args.scans):
        name = f"scene{k:04d}_00"
        print(f"== {name}: {args.frames} frames, {size_text(args)}, synth seed {k + 1}", flush=True)
        scan = synth(args, name, k + 1)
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
            row[weights + "_crf"] = refine_and_score(args, out, out + "-crf", scan)
            row[weights + "_crf_confusion"] = refine_and_score(args, out, out + "-crf-confusion", scan,
                                                               ("--crf-confusion", confusion))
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
    print("CRF (identity: the default confusion; held-out: the held-out scan's eval.json)")
    print("| scan | weights | vertices | ScanNet mIoU | + CRF, identity | + CRF, held-out |"
          " voxel mIoU | + CRF, identity | + CRF, held-out | CRF s | lattice points |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    settings = lambda r, w: (r[w], r[w + "_crf"], r[w + "_crf_confusion"])
    for r in rows:
        for w in ("naive", "adaptive"):
            fused, crf, held = settings(r, w)
            print(f"| {r['scan']} | {w} | {fused['vertices']} |"
                  f" {100 * fused['scannet_miou']:.1f} | {100 * crf['scannet_miou']:.1f} | {100 * held['scannet_miou']:.1f} |"
                  f" {100 * fused['voxel_miou']:.1f} | {100 * crf['voxel_miou']:.1f} | {100 * held['voxel_miou']:.1f} |"
                  f" {crf['crf_ms'] / 1000:.1f} | {crf['lattice_points']} |")
    for w in ("naive", "adaptive"):
        m = lambda i, key: 100 * mean(lambda r: settings(r, w)[i][key])
        print(f"| mean | {w} | | {m(0, 'scannet_miou'):.1f} | {m(1, 'scannet_miou'):.1f} | {m(2, 'scannet_miou'):.1f} |"
              f" {m(0, 'voxel_miou'):.1f} | {m(1, 'voxel_miou'):.1f} | {m(2, 'voxel_miou'):.1f} | | |")
    json.dump({"command": " ".join(sys.argv), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
               "confusion": confusion, "rows": rows},
              open(os.path.join(args.out, "results.json"), "w"), indent=2)
    print(f"\nwrote {os.path.join(args.out, 'results.json')}")


if __name__ == "__main__":
    main()
