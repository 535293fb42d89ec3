#!/usr/bin/env python3
"""make bench-accuracy: seed 002's Table 1 on synthetic ScanNet-style scans.

Scans: `semfuse synth` with its defaults (ScanNet's sizes and length) unless
--frames / --size say otherwise, seeds 301.. (the shipped rdfnet_lite trained
on 101-104), plus one held-out scan (--fit-seed) that is never scored: each
2D source's W^D is fitted there (`semfuse fit-depth-weight --json`), so the
adaptive runs weigh with a curve that has not seen the scored scans' truth.

For every scored scan, source (--sources) and weighting (naive: 1; adaptive:
the held-out W^D times W^B), `semfuse reconstruct --export-probs --color
rgb`, then `semfuse crf` with its defaults, and for both the fused and the
refined mesh:
  2D        the source's raw 2D mIoU on the rendered frames (render-labels)
  projected the labelled mesh rendered into every --every-th camera (render-labels)
  ScanNet   `semfuse eval`'s ScanNet protocol (labels moved to the GT vertices)
  voxel     `semfuse eval`'s seed 002 voxel protocol (5 cm)
  coverage  share of ground-truth vertices with a reconstructed vertex within 5 cm
Prints Table 1 (adaptive weights, with and without the CRF, beside seed
002's figures) and adaptive against naive per scan, and writes every figure
to OUT/results.json. Finished steps are reused when their outputs exist
(the folders are published whole, so an existing report.json is complete).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

SEED_002 = "seed 002 on ScanNet (Table 1 and 3): 3D mIoU 44.0; projected 50.7 against 45.6 single-view"


def run(cmd):
    print("  $ " + " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def load(path):
    with open(path) as f:
        return json.load(f)


def synth(args, name, seed):
    scan = os.path.join(args.out, "scans", name)
    if not os.path.exists(os.path.join(scan, name + ".sens")):
        cmd = [args.semfuse, "synth", "--out", os.path.join(args.out, "scans"), "--name", name, "--seed", str(seed),
               "--force", "--quiet"]
        if args.frames:
            cmd += ["--frames", str(args.frames)]
        if args.size:
            cmd += ["--size", args.size]
        run(cmd)
    return scan


def source_tag(source):
    return source.replace("onnx:", "").replace("/", "_").replace(".onnx", "").replace(":", "-")


def fit_depth_weight(args, scan, source):
    path = os.path.join(args.out, f"depth-weight-{source_tag(source)}.json")
    if not os.path.exists(path):
        run([args.semfuse, "fit-depth-weight", scan, "--semantics", source, "--json", path, "--quiet"])
    return path


def score(args, out, scan):
    """eval and render-labels on one labelled output folder."""
    if not os.path.exists(os.path.join(out, "eval.json")):
        run([args.semfuse, "eval", out, "--gt", scan, "--quiet"])
    rendered = out + "-rendered"
    if not os.path.exists(os.path.join(rendered, "render_labels.json")):
        run([args.semfuse, "render-labels", out, scan, "-o", rendered, "--every", str(args.every), "--quiet"])
    e = load(os.path.join(out, "eval.json"))
    r = load(os.path.join(rendered, "render_labels.json"))
    transfer = e["scannet"]["transfer"]
    return {
        # A CRF folder does not say which 2D source made it: the fused one's raw 2D stands for both.
        "miou_2d": r["raw_2d"]["mean_iou"] if "raw_2d" in r else None,
        "projected": r["projected"]["mean_iou"],
        "scannet": e["scannet"]["miou"],
        "voxel": e["voxel"]["miou"],
        "coverage": transfer["matched"] / max(1, transfer["matched"] + transfer["unmatched"]),
    }


def fuse(args, scan, out, source, weights, depth_weight):
    if not os.path.exists(os.path.join(out, "report.json")):
        cmd = [args.semfuse, "reconstruct", scan, "-o", out, "--semantics", source, "--weights", weights,
               "--export-probs", "--color", "rgb", "--quiet"]
        if weights == "adaptive":
            cmd += ["--depth-weight", depth_weight]
        run(cmd)
    refined = out + "-crf"
    if not os.path.exists(os.path.join(refined, "report.json")):
        run([args.semfuse, "crf", out, "-o", refined, "--quiet"])
    report = load(os.path.join(out, "report.json"))
    fused, crf = score(args, out, scan), score(args, refined, scan)
    crf["miou_2d"] = fused["miou_2d"]
    return {
        "fused": fused,
        "crf": crf,
        "vertices": report["mesh"]["vertices"],
        "fusion_s": report["timings_ms"]["end_to_end"]["total"] / 1000.0,
        "crf_s": load(os.path.join(refined, "report.json"))["crf"]["time_ms"]["total"] / 1000.0,
    }


def pct(x):
    return f"{100 * x:.1f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--semfuse", default="build/semfuse")
    ap.add_argument("--out", default="out/bench-accuracy")
    ap.add_argument("--scans", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=301, help="synth seed of the first scored scan (default 301)")
    ap.add_argument("--fit-seed", type=int, default=400,
                    help="synth seed of the held-out scan the W^D curves are fitted on (default 400)")
    ap.add_argument("--frames", type=int, default=0, help="frames per scan (default: synth's, ScanNet's 1,500)")
    ap.add_argument("--size", default="", help="synth --size WxH for both images (default: synth's ScanNet sizes)")
    ap.add_argument("--sources", default="simulated,simulated-independent,onnx:tools/models/rdfnet_lite.onnx",
                    help="comma-separated --semantics SPECs")
    ap.add_argument("--every", type=int, default=10, help="render-labels --every (default 10)")
    args = ap.parse_args()
    scored_seeds = [args.first_seed + k for k in range(args.scans)]
    if args.fit_seed in scored_seeds:
        ap.error(f"--fit-seed {args.fit_seed} is a scored scan's seed")
    sources = [s for s in args.sources.split(",") if s]
    os.makedirs(args.out, exist_ok=True)
    started = time.time()

    print(f"== held-out scan (seed {args.fit_seed}): W^D per source", flush=True)
    fit_scan = synth(args, "heldout_00", args.fit_seed)
    curves = {s: fit_depth_weight(args, fit_scan, s) for s in sources}

    rows = []
    for k, seed in enumerate(scored_seeds):
        name = f"scene{seed:04d}_00"
        print(f"== {name} (synth seed {seed})", flush=True)
        scan = synth(args, name, seed)
        for source in sources:
            for weights in ("naive", "adaptive"):
                out = os.path.join(args.out, f"{name}-{source_tag(source)}-{weights}")
                row = {"scan": name, "source": source, "weights": weights}
                row.update(fuse(args, scan, out, source, weights, curves[source]))
                rows.append(row)

    def mean(source, weights, stage, key):
        return statistics.mean(r[stage][key] for r in rows if r["source"] == source and r["weights"] == weights)

    print()
    print(f"Table 1 (adaptive weights, means over {args.scans} scans); {SEED_002}")
    print("| source | CRF | 2D input | projected | 3D ScanNet | 3D voxel | coverage |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for source in sources:
        for stage, crf in (("fused", "no"), ("crf", "yes")):
            m = lambda key: pct(mean(source, "adaptive", stage, key))
            print(f"| {source} | {crf} | {m('miou_2d')} | {m('projected')} | {m('scannet')} | {m('voxel')} |"
                  f" {m('coverage')} |")
    print()
    print("Adaptive against naive (no CRF): ScanNet protocol and projected mIoU")
    print("| scan | source | naive ScanNet | adaptive ScanNet | naive projected | adaptive projected |")
    print("|---|---|---:|---:|---:|---:|")
    for source in sources:
        for seed in scored_seeds:
            name = f"scene{seed:04d}_00"
            pick = {r["weights"]: r["fused"] for r in rows if r["scan"] == name and r["source"] == source}
            print(f"| {name} | {source} | {pct(pick['naive']['scannet'])} | {pct(pick['adaptive']['scannet'])} |"
                  f" {pct(pick['naive']['projected'])} | {pct(pick['adaptive']['projected'])} |")
        print(f"| mean | {source} | {pct(mean(source, 'naive', 'fused', 'scannet'))} |"
              f" {pct(mean(source, 'adaptive', 'fused', 'scannet'))} | {pct(mean(source, 'naive', 'fused', 'projected'))} |"
              f" {pct(mean(source, 'adaptive', 'fused', 'projected'))} |")
    results = os.path.join(args.out, "results.json")
    with open(results, "w") as f:
        json.dump({"command": " ".join(sys.argv), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                   "seconds": round(time.time() - started), "depth_weights": curves, "rows": rows}, f, indent=2)
    print(f"\nwrote {results} ({time.time() - started:.0f} s)")


if __name__ == "__main__":
    main()
