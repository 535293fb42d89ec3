#!/usr/bin/env python3
"""Checks that numpy loads semfuse's --export-probs output as what it says.

    check_probs_numpy.py DIR_FLOAT32 DIR_FLOAT16

Each DIR holds what write_labelled_outputs writes with export_probs:
mesh.ply (labelled), mesh.probs.npy and mesh.probs.json. numpy.load must
read the array with the dtype and shape the JSON gives, in C order; every
row's argmax (first of equal maxima; 0 when no value is above zero) must be
the label the PLY stores for that vertex, and its value the PLY's
confidence; the float16 array must equal numpy's own rounding of the
float32 one, bit for bit. The PLY is parsed with numpy alone. Exit status:
0 ok, 1 a check failed, 77 numpy is missing (ctest: skipped, not passed).
"""
import json
import os
import sys

SKIP = 77

try:
    import numpy as np
except ImportError as e:
    print(f"check_probs_numpy: skipped, {e} (install python3-numpy)")
    sys.exit(SKIP)

TYPES = {"float": "<f4", "uchar": "u1", "ushort": "<u2", "uint": "<u4"}


def fail(message):
    print(f"check_probs_numpy: {message}")
    sys.exit(1)


def ply_vertices(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    props, count, in_vertex = [], 0, False
    for line in data[:end].decode("ascii").splitlines():
        w = line.split()
        if w[0] == "element":
            in_vertex = w[1] == "vertex"
            if in_vertex:
                count = int(w[2])
        elif w[0] == "property" and in_vertex:
            props.append((w[2], TYPES[w[1]]))
    return np.frombuffer(data, dtype=np.dtype(props), count=count, offset=end)


def load(folder, dtype):
    with open(os.path.join(folder, "mesh.probs.json")) as f:
        table = json.load(f)
    probs = np.load(os.path.join(folder, table["array"]))
    if str(probs.dtype) != table["dtype"] or table["dtype"] != dtype:
        fail(f"{folder}: dtype {probs.dtype}, the table says {table['dtype']}, expected {dtype}")
    if list(probs.shape) != table["shape"]:
        fail(f"{folder}: shape {probs.shape}, the table says {table['shape']}")
    if not probs.flags["C_CONTIGUOUS"]:
        fail(f"{folder}: not in C order")
    if [c["column"] for c in table["classes"]] != list(range(probs.shape[1])):
        fail(f"{folder}: the table's columns are not 0..{probs.shape[1] - 1}")
    return probs, table


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    f32_dir, f16_dir = sys.argv[1:]
    probs, table = load(f32_dir, "float32")
    ids = np.array([c["id"] for c in table["classes"]], dtype=np.uint16)
    vertices = ply_vertices(os.path.join(f32_dir, "mesh.ply"))
    if len(vertices) != probs.shape[0]:
        fail(f"mesh.ply has {len(vertices)} vertices, mesh.probs.npy {probs.shape[0]} rows")
    best = probs.max(axis=1)
    labels = np.where(best > 0, ids[probs.argmax(axis=1)], 0)  # argmax takes the first maximum
    if not np.array_equal(labels, vertices["label"]):
        bad = int(np.flatnonzero(labels != vertices["label"])[0])
        fail(f"vertex {bad}: argmax label {labels[bad]}, mesh.ply says {vertices['label'][bad]}")
    if not np.array_equal(np.where(best > 0, best, 0).astype(np.float32), vertices["confidence"]):
        fail("the PLY's confidences are not the rows' maxima")
    if not (labels == 0).any() or len(set(labels.tolist())) < 3:
        fail("the sample should hold unobserved vertices and several classes")

    half, _ = load(f16_dir, "float16")
    expected = probs.astype(np.float16)
    if half.shape != expected.shape or not np.array_equal(half.view(np.uint16), expected.view(np.uint16)):
        bad = np.argwhere(half.view(np.uint16) != expected.view(np.uint16))[0]
        fail(f"float16 value at {tuple(bad)}: {half[tuple(bad)]!r}, numpy rounds to {expected[tuple(bad)]!r}")
    rounded = int((expected.astype(np.float32) != probs).sum())
    print(f"check_probs_numpy: ok, {probs.shape[0]} x {probs.shape[1]} float32 and float16 "
          f"({rounded} values rounded the same as numpy), labels match mesh.ply")
    return 0


if __name__ == "__main__":
    sys.exit(main())
