#!/usr/bin/env python3
"""Checks `semfuse eval` against ScanNet's own scoring, transcribed to numpy.

    check_eval_scannet.py SEMFUSE SCENE_DIR WORK_DIR

Reads SCENE_DIR's <scene>_vh_clean_2.labels.ply, writes a prediction made
from it (positions moved 4 mm along x, so labels go through the nearest-
vertex transfer; 12% of the labels replaced, some by 0, 22 (ceiling, no
benchmark class) and 40 (otherprop, no benchmark class)), runs
`SEMFUSE eval WORK_DIR/out --gt SCENE_DIR --pred ...`, then scores the
benchmark file it wrote (eval/<scene>.txt) the way
BenchmarkScripts/3d_evaluation/evaluate_semantic_label.py does
(evaluate_scan and get_iou, line for line) and compares with eval.json: every
class's IoU, TP and TP + FP + FN, and the mean (numpy's nanmean of the
per-class IoUs). The script's confusion matrix is max(VALID_CLASS_IDS) + 1 =
40 wide and would raise IndexError on a prediction of 40; here it is 41
wide, which changes no count.

Exit status: 0 ok, 1 a check failed, 77 numpy is missing (ctest: skipped).
"""
import json
import os
import subprocess
import sys

SKIP = 77

try:
    import numpy as np
except ImportError as e:
    print(f"check_eval_scannet: skipped, {e} (install python3-numpy)")
    sys.exit(SKIP)

VALID_CLASS_IDS = np.array([1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39])
TYPES = {"float": "<f4", "uchar": "u1", "ushort": "<u2", "int": "<i4", "uint": "<u4"}


def read_labels_ply(path):
    """The vertex block of a binary little-endian labels.ply."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    fields, count, in_vertex = [], 0, False
    for line in data[:end].decode("ascii").splitlines():
        words = line.split()
        if words[:1] == ["element"]:
            in_vertex = words[1] == "vertex"
            if in_vertex:
                count = int(words[2])
        elif words[:1] == ["property"] and in_vertex:
            fields.append((words[2], TYPES[words[1]]))
    vertices = np.frombuffer(data, dtype=np.dtype(fields), count=count, offset=end)
    positions = np.stack([vertices["x"], vertices["y"], vertices["z"]], axis=1).astype(np.float32)
    return positions, vertices["label"].astype(np.int64)


def write_prediction(path, positions, labels):
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(labels)}\n"
              "property float x\nproperty float y\nproperty float z\nproperty ushort label\nend_header\n")
    record = np.zeros(len(labels), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("label", "<u2")])
    record["x"], record["y"], record["z"] = positions[:, 0], positions[:, 1], positions[:, 2]
    record["label"] = labels
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(record.tobytes())


def script_scores(gt_ids, pred_ids):
    """evaluate_scan + get_iou of evaluate_semantic_label.py."""
    confusion = np.zeros((41, 41), dtype=np.ulonglong)
    for gt_val, pred_val in zip(gt_ids.flatten(), pred_ids.flatten()):
        if gt_val not in VALID_CLASS_IDS:
            continue
        confusion[gt_val][pred_val] += 1
    scores = {}
    for label_id in VALID_CLASS_IDS:
        tp = np.longlong(confusion[label_id, label_id])
        fn = np.longlong(confusion[label_id, :].sum()) - tp
        not_ignored = [l for l in VALID_CLASS_IDS if not l == label_id]
        fp = np.longlong(confusion[not_ignored, label_id].sum())
        denom = tp + fp + fn
        scores[int(label_id)] = (float("nan") if denom == 0 else float(tp) / denom, int(tp), int(denom))
    return scores


def main():
    semfuse, scene_dir, work = sys.argv[1:4]
    scene = os.path.basename(os.path.normpath(scene_dir))
    positions, gt = read_labels_ply(os.path.join(scene_dir, f"{scene}_vh_clean_2.labels.ply"))

    rng = np.random.default_rng(4)
    labels = gt.copy()
    changed = rng.random(len(labels)) < 0.12
    labels[changed] = rng.choice([0, 1, 2, 3, 5, 7, 22, 40], size=int(changed.sum()))
    moved = positions.copy()
    moved[:, 0] += np.float32(0.004)
    os.makedirs(work, exist_ok=True)
    prediction = os.path.join(work, "prediction.ply")
    write_prediction(prediction, moved, labels)
    out = os.path.join(work, "out")
    subprocess.run([semfuse, "eval", out, "--gt", scene_dir, "--pred", prediction, "--quiet"], check=True)

    failures = []
    pred_ids = np.loadtxt(os.path.join(out, "eval", f"{scene}.txt"), dtype=np.int64)
    if pred_ids.shape != gt.shape:
        failures.append(f"{len(pred_ids)} lines in {scene}.txt for {len(gt)} vertices")
        pred_ids = np.zeros_like(gt)
    # Moved 4 mm, each vertex's nearest prediction is its own, except that
    # coincident vertices (a wall's and the floor's at their seam) tie and go
    # to the lowest index, and the odd vertex has another's prediction closer.
    _, first, group = np.unique(positions, axis=0, return_index=True, return_inverse=True)
    expected = labels[first[group.reshape(-1)]]
    agree = float(np.mean(pred_ids == expected))
    if agree < 0.99:
        failures.append(f"only {agree:.4f} of the transferred labels are the nearest vertex's prediction")

    with open(os.path.join(out, "eval.json")) as f:
        report = json.load(f)
    scores = script_scores(gt, pred_ids)
    by_id = {c["id"]: c for c in report["scannet"]["classes"]}
    for label_id, (iou, tp, denom) in scores.items():
        c = by_id[label_id]
        ours = float("nan") if c["iou"] is None else c["iou"]
        if not (np.isnan(iou) and np.isnan(ours)) and abs(iou - ours) > 1e-12:
            failures.append(f"class {label_id}: IoU {ours} vs the script's {iou}")
        if (c["tp"], c["tp"] + c["fp"] + c["fn"]) != (tp, denom):
            failures.append(f"class {label_id}: {c['tp']}/{c['tp'] + c['fp'] + c['fn']} vs the script's {tp}/{denom}")
    mean = float(np.nanmean([s[0] for s in scores.values()]))
    if abs(mean - report["scannet"]["miou"]) > 1e-12:
        failures.append(f"mIoU {report['scannet']['miou']} vs nanmean {mean}")
    if not 0.5 < mean < 0.99:
        failures.append(f"mIoU {mean}: the perturbation should cost something, not everything")

    for f in failures:
        print("check_eval_scannet:", f)
    if failures:
        return 1
    print(f"check_eval_scannet: {len(scores)} classes match the benchmark script, mIoU {mean:.4f}, "
          f"{agree:.4f} of labels from the vertex's own prediction (lowest index among coincident ones)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
