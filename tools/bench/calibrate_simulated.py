#!/usr/bin/env python3
"""The simulated network's calibration against a trained one (issue 22, item 4).

For each held-out synth scan (seeds the shipped models never trained on:
they trained on 101-104), fuses it with each 2D source (`semfuse reconstruct
--semantics SPEC`), renders the labelled mesh back into the scan's cameras
(`semfuse render-labels`) and prints, per source and scan, the raw 2D mIoU,
the mIoU of the labels projected from 3D, and the gain between them; then
the mean over the scans. `simulated` is calibrated when its raw mIoU and its
gain are each within 5 points of rdfnet_lite's.

    /usr/bin/python3 tools/bench/calibrate_simulated.py --semfuse build/semfuse --out out/calibration
    # ScanNet sizes (slow on a small machine):
    /usr/bin/python3 tools/bench/calibrate_simulated.py --frames 1500 --size 640x480 --out out/calibration-full

Scans already in --out (NAME/NAME.sens) are reused, so a rerun with other
sources costs only their fusion.
"""
import argparse
import json
import os
import statistics
import subprocess


def run(cmd, quiet):
    if not quiet:
        print("  $ " + " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def safe(spec):
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--semfuse", default="build/semfuse")
    ap.add_argument("--out", default="out/calibration")
    ap.add_argument("--seeds", default="301,302,303", help="synth seeds of the held-out scans (default 301,302,303)")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--every", type=int, default=5, help="render-labels --every (default 5)")
    ap.add_argument("--sources", default="onnx:tools/models/rdfnet_lite.onnx,simulated,simulated-independent",
                    help="comma-separated --semantics specs; the first is the reference")
    ap.add_argument("--json", help="also write the table here")
    ap.add_argument("--quiet", action="store_true", help="print only the table")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    sources = args.sources.split(",")
    rows = []
    for seed in args.seeds.split(","):
        name = f"calib{seed}"
        scan = os.path.join(args.out, name)
        if not os.path.exists(os.path.join(scan, name + ".sens")):
            run([args.semfuse, "synth", "--out", args.out, "--name", name, "--frames", str(args.frames),
                 "--size", args.size, "--seed", seed, "--force", "--quiet"], args.quiet)
        for spec in sources:
            fused = os.path.join(args.out, f"{name}-{safe(spec)}")
            rendered = fused + "-render"
            run([args.semfuse, "reconstruct", scan, "-o", fused, "--quiet", "--semantics", spec], args.quiet)
            run([args.semfuse, "render-labels", fused, scan, "-o", rendered, "--every", str(args.every), "--quiet"],
                args.quiet)
            with open(os.path.join(rendered, "render_labels.json")) as f:
                result = json.load(f)
            raw, projected = result["raw_2d"]["mean_iou"], result["projected"]["mean_iou"]
            rows.append({"source": spec, "scan": f"seed {seed}", "raw_2d_miou": raw, "projected_miou": projected,
                         "gain": projected - raw})
    print(f"{args.frames} frames {args.size}, render-labels --every {args.every}")
    print(f"{'source':<40} {'scan':<10} {'raw 2D':>7} {'projected':>9} {'gain':>6}")
    for spec in sources:
        mine = [r for r in rows if r["source"] == spec]
        for r in mine:
            print(f"{spec:<40} {r['scan']:<10} {r['raw_2d_miou']:7.3f} {r['projected_miou']:9.3f} {r['gain']:+6.3f}")
        mean = {k: statistics.mean(r[k] for r in mine) for k in ("raw_2d_miou", "projected_miou", "gain")}
        print(f"{spec:<40} {'mean':<10} {mean['raw_2d_miou']:7.3f} {mean['projected_miou']:9.3f} {mean['gain']:+6.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
