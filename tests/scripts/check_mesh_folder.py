#!/usr/bin/env python3
"""Whether an output folder of `semfuse reconstruct` or `semfuse crf` is one
run's: report.json is there, mesh.ply is whole (its size is what its header
says), and mesh.ply, mesh.glb, report.json and, where present, the .npy
files agree on the vertex count. Prints "consistent: N vertices" or what
disagrees, and exits 0 or 1. Only the standard library.

Usage: check_mesh_folder.py FOLDER
"""
import json
import os
import struct
import sys

PLY_TYPES = {"char": 1, "uchar": 1, "short": 2, "ushort": 2, "int": 4, "uint": 4, "float": 4, "double": 8,
             "int8": 1, "uint8": 1, "int16": 2, "uint16": 2, "int32": 4, "uint32": 4, "float32": 4, "float64": 8}


def ply_counts(path):
    """(vertices, faces, expected file size) of a binary semfuse PLY with triangles."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    counts, stride, element = {}, {}, None
    for line in data[:end].decode("ascii").splitlines():
        words = line.split()
        if words[:1] == ["element"]:
            element = words[1]
            counts[element] = int(words[2])
            stride[element] = 0
        elif words[:1] == ["property"] and words[1] == "list":
            stride[element] = PLY_TYPES[words[2]] + 3 * PLY_TYPES[words[3]]
        elif words[:1] == ["property"]:
            stride[element] += PLY_TYPES[words[1]]
    size = end + sum(counts[e] * stride[e] for e in counts)
    return counts["vertex"], counts["face"], size, len(data)


def glb_vertices(path):
    with open(path, "rb") as f:
        data = f.read()
    length, kind = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20:20 + length])
    position = gltf["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
    if len(data) != struct.unpack_from("<I", data, 8)[0]:
        raise ValueError("its length field is not its size")
    return gltf["accessors"][position]["count"]


def npy_rows(path):
    with open(path, "rb") as f:
        head = f.read(10)
        header = f.read(struct.unpack_from("<H", head, 8)[0]).decode("latin1")
    shape = header[header.index("(") + 1:header.index(")")]
    return int(shape.split(",")[0])


def main():
    folder = sys.argv[1]
    problems = []
    report_path = os.path.join(folder, "report.json")
    if not os.path.exists(report_path):
        print("inconsistent: no report.json")
        return 1
    with open(report_path) as f:
        report = json.load(f)
    vertices = report["mesh"]["vertices"]
    nv, nf, expected, actual = ply_counts(os.path.join(folder, "mesh.ply"))
    if expected != actual:
        problems.append(f"mesh.ply is {actual} bytes, its header says {expected}")
    if nv != vertices or nf != report["mesh"]["triangles"]:
        problems.append(f"mesh.ply has {nv} vertices, {nf} faces; report.json says {vertices}, "
                        f"{report['mesh']['triangles']}")
    glb = glb_vertices(os.path.join(folder, "mesh.glb"))
    if glb != vertices:
        problems.append(f"mesh.glb has {glb} vertices, report.json says {vertices}")
    for name in ("mesh.probs.npy", "mesh.reliability.npy"):
        path = os.path.join(folder, name)
        if os.path.exists(path) and npy_rows(path) != vertices:
            problems.append(f"{name} has {npy_rows(path)} rows, report.json says {vertices} vertices")
    for entry in os.listdir(folder):
        if entry.endswith(".partial"):
            problems.append(f"{entry} is left")
    if problems:
        print("inconsistent: " + "; ".join(problems))
        return 1
    print(f"consistent: {vertices} vertices")
    return 0


if __name__ == "__main__":
    sys.exit(main())
