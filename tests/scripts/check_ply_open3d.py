#!/usr/bin/env python3
"""Checks that Open3D reads a PLY written by semfuse as what it holds.

    check_ply_open3d.py MESH.ply REPORT.json

Open3D (Debian python3-open3d, for /usr/bin/python3) must see the vertex and
triangle counts report.json gives, and per vertex the same positions,
normals and colours, per face the same indices, as a plain numpy parse of
the file's binary payload. Normals must be unit length. Exit status: 0 ok,
1 a check failed, 77 Open3D or numpy is missing (ctest counts that as
skipped, not passed).
"""
import json
import sys

SKIP = 77

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:
    print(f"check_ply_open3d: skipped, {e} (install python3-open3d)")
    sys.exit(SKIP)

TYPES = {"float": "<f4", "float32": "<f4", "double": "<f8", "uchar": "u1", "uint8": "u1",
         "int": "<i4", "uint": "<u4", "int32": "<i4", "uint32": "<u4"}


def parse_ply(path):
    """The binary little-endian PLY semfuse writes, read with numpy alone."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[0] == "ply" and header[1] == "format binary_little_endian 1.0", header[:2]
    elements, current = [], None
    for line in header:
        w = line.split()
        if w[0] == "element":
            current = {"name": w[1], "count": int(w[2]), "props": []}
            elements.append(current)
        elif w[0] == "property":
            current["props"].append(w[1:])
    assert [e["name"] for e in elements] == ["vertex", "face"], elements
    vertex, face = elements
    vdtype = np.dtype([(p[1], TYPES[p[0]]) for p in vertex["props"]])
    vertices = np.frombuffer(data, dtype=vdtype, count=vertex["count"], offset=end)
    # Faces are uchar-counted lists; semfuse writes triangles only, so the
    # records have a fixed size.
    assert face["props"] == [["list", "uchar", "uint", "vertex_indices"]], face["props"]
    fdtype = np.dtype([("n", "u1"), ("v", "<u4", (3,))])
    faces = np.frombuffer(data, dtype=fdtype, count=face["count"], offset=end + vertices.nbytes)
    assert end + vertices.nbytes + faces.nbytes == len(data), "trailing or missing bytes"
    assert np.all(faces["n"] == 3), "non-triangle face"
    return vertices, faces["v"]


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    ply, report_path = sys.argv[1], sys.argv[2]
    with open(report_path) as f:
        report = json.load(f)
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    mesh = o3d.io.read_triangle_mesh(ply)
    v = np.asarray(mesh.vertices)
    t = np.asarray(mesh.triangles)
    n = np.asarray(mesh.vertex_normals)
    c = np.asarray(mesh.vertex_colors)
    nv, nt = report["mesh"]["vertices"], report["mesh"]["triangles"]
    check(len(v) == nv, f"Open3D read {len(v)} vertices, report.json says {nv}")
    check(len(t) == nt, f"Open3D read {len(t)} triangles, report.json says {nt}")
    check(nv > 0 and nt > 0, "empty mesh: nothing to compare")
    check(mesh.has_vertex_normals(), "Open3D found no vertex normals")
    check(mesh.has_vertex_colors(), "Open3D found no vertex colours")

    if not failures:
        vertices, faces = parse_ply(ply)
        xyz = np.stack([vertices["x"], vertices["y"], vertices["z"]], axis=1).astype(np.float64)
        nxyz = np.stack([vertices["nx"], vertices["ny"], vertices["nz"]], axis=1).astype(np.float64)
        rgb = np.stack([vertices["red"], vertices["green"], vertices["blue"]], axis=1)
        check(np.array_equal(v, xyz), "positions differ from the file's")
        check(np.array_equal(n, nxyz), "normals differ from the file's")
        # Open3D holds colours as doubles in [0, 1]: byte / 255.
        check(np.array_equal(np.rint(c * 255.0).astype(np.uint8), rgb), "colours differ from the file's")
        check(np.array_equal(t, faces.astype(np.int64)), "triangle indices differ from the file's")
        lengths = np.linalg.norm(n, axis=1)
        check(np.all(np.abs(lengths - 1.0) < 1e-5), f"normals off unit length by up to {np.max(np.abs(lengths - 1)):.2e}")
        check(len(np.unique(rgb, axis=0)) > 1, "every vertex has the same colour")

    for msg in failures:
        print(f"{ply}: {msg}")
    if failures:
        return 1
    print(f"{ply}: Open3D {o3d.__version__} reads {len(v)} vertices, {len(t)} triangles; positions, "
          f"normals, colours and indices match the file")
    return 0


if __name__ == "__main__":
    sys.exit(main())
