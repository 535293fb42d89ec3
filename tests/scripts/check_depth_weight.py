#!/usr/bin/env python3
"""reconstruct --depth-weight fit and --depth-weight FILE.json, through the CLI.

  check_depth_weight.py SEMFUSE SCAN SCAN_WITHOUT_LABELS WORK

On SCAN (a synth scan with label-filt): `fit-depth-weight --json` and
`reconstruct --depth-weight fit` measure the same frames (every 5th), so the
run's W^D is the file's; a run given the file fuses the same mesh to the
byte; both differ from the default curve's mesh (the weight is used). Then
one clear error each: a fit on a scan without 2D ground truth, a file that
is not JSON, a file without coefficients; and a warning for a file fitted
for another source. Prints "depth weight ok" or the first failure.
"""
import filecmp
import json
import os
import shutil
import subprocess
import sys

semfuse, scan, bare_scan, work = sys.argv[1:5]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
spec = "simulated:2"
common = ["--semantics", spec, "--voxel-size", "0.04", "--quiet"]


def run(*args):
    p = subprocess.run([semfuse, *args], capture_output=True, text=True)
    return p.returncode, p.stderr


def fail(why):
    print("FAIL:", why)
    sys.exit(1)


def report(out):
    with open(os.path.join(out, "report.json")) as f:
        return json.load(f)


fitted = os.path.join(work, "w.json")
rc, err = run("fit-depth-weight", scan, "--semantics", spec, "--every", "5", "--json", fitted, "--quiet")
if rc != 0:
    fail(f"fit-depth-weight: exit {rc}: {err}")
with open(fitted) as f:
    fit = json.load(f)

out_fit, out_file, out_default = (os.path.join(work, n) for n in ("fit", "file", "default"))
rc, err = run("reconstruct", scan, "-o", out_fit, "--depth-weight", "fit", *common)
if rc != 0:
    fail(f"--depth-weight fit: exit {rc}: {err}")
r = report(out_fit)["semantics"]
if r["depth_weight"] != fit["depth_weight"]:
    fail(f"the run's fit {r['depth_weight']} is not fit-depth-weight's {fit['depth_weight']}")
origin = r["depth_weight_origin"]
if origin.get("from") != "fit" or origin.get("frames") != fit["frames"] or origin.get("bins") != fit["bins"]:
    fail(f"depth_weight_origin {origin} does not describe the fit {fit['frames']} frames")
if "fit_depth_weight" not in report(out_fit)["timings_ms"]:
    fail("no fit_depth_weight timing")

rc, err = run("reconstruct", scan, "-o", out_file, "--depth-weight", fitted, *common)
if rc != 0 or err:
    fail(f"--depth-weight FILE: exit {rc}: {err}")
if report(out_file)["semantics"]["depth_weight_origin"].get("from") != "file":
    fail("the file run's origin is not the file")
if not filecmp.cmp(os.path.join(out_fit, "mesh.ply"), os.path.join(out_file, "mesh.ply"), shallow=False):
    fail("the fitted and the file's curve fused different meshes")
rc, err = run("reconstruct", scan, "-o", out_default, *common)
if rc != 0:
    fail(f"default weights: exit {rc}: {err}")
if filecmp.cmp(os.path.join(out_fit, "mesh.ply"), os.path.join(out_default, "mesh.ply"), shallow=False):
    fail("the fitted curve fused the default curve's mesh: W^D is not used")

rc, err = run("reconstruct", bare_scan, "-o", os.path.join(work, "bare"), "--depth-weight", "fit", *common)
if rc != 1 or "--depth-weight fit needs the scan's 2D label images" not in err or err.count("\n") != 1:
    fail(f"a fit without 2D ground truth: exit {rc}: {err}")
bad = os.path.join(work, "bad.json")
for content, message in (("{", "not JSON"), ('{"semantics": "x"}', 'no "coefficients"'),
                         ('{"semantics": "x", "coefficients": [1, 0, 0, 0, "a"], "depth_range": [0, 4]}',
                          '"coefficients" must be 5 finite numbers')):
    with open(bad, "w") as f:
        f.write(content)
    rc, err = run("reconstruct", scan, "-o", os.path.join(work, "badrun"), "--depth-weight", bad, *common)
    if rc != 1 or not err.startswith(f"semfuse: {bad}: {message}") or err.count("\n") != 1:
        fail(f"W^D file {content!r}: exit {rc}: {err}")
    if os.path.exists(os.path.join(work, "badrun")):
        fail("a refused run left its output folder")
rc, err = run("reconstruct", scan, "-o", os.path.join(work, "other"), "--depth-weight", fitted,
              "--semantics", "labels", "--voxel-size", "0.04", "--quiet")
if rc != 0 or f"{fitted} was fitted for --semantics {spec}; this run uses labels" not in err:
    fail(f"a file fitted for another source: exit {rc}: {err}")
print("depth weight ok")
