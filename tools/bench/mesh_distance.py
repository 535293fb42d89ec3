#!/usr/bin/python3
"""Symmetric vertex-to-surface distance between two triangle meshes.

For every vertex of mesh A, the distance to the nearest point of mesh B's
surface (o3d.t.geometry.RaycastingScene.compute_distance), and the same for
B's vertices against A's surface.

Reported, per direction and together:
  mean        mean over all vertices
  median      median over all vertices
  mean_within mean over the vertices closer than --within voxels (default 5),
              with the fraction of vertices that passed
  symmetric   (mean A->B + mean B->A) / 2, likewise for the others

Before measuring, coincident vertices of each mesh are merged and zero-area
triangles dropped (the surface is unchanged; the vertex counts reported are
those after merging).

Vertices of one mesh in regions that the other mesh does not cover (its
reconstruction saw less, or cut those parts off) have large distances and
inflate the plain mean. The median and mean_within are robust to that; the
plain symmetric mean is the headline number (bench_fusion.py shows it next to
the symmetric mean_within). All distances are in metres and, divided by
--voxel-size, in voxels.

Needs Debian's /usr/bin/python3 with python3-open3d and python3-numpy.
"""

import argparse
import json
import os
import sys


class UserError(Exception):
    """An error caused by the user's input; printed without a traceback."""


def _load(path, o3d, np):
    if not os.path.isfile(path):
        raise UserError(f"mesh file not found: {path}")
    mesh = o3d.io.read_triangle_mesh(path)
    if len(mesh.vertices) == 0:
        raise UserError(f"{path}: no vertices (not a mesh Open3D can read?)")
    if len(mesh.triangles) == 0:
        raise UserError(f"{path}: has vertices but no triangles")
    # Merging coincident vertices and dropping zero-area triangles leaves the
    # surface unchanged; Debian's Open3D 0.16 (built with assert() on) aborts in
    # RaycastingScene.compute_distance (Eigen AlignedVector3 `w()==0`
    # assertion) on some marching-cubes meshes with degenerate triangles.
    mesh.remove_duplicated_vertices()
    mesh.remove_degenerate_triangles()
    mesh.remove_unreferenced_vertices()
    if len(mesh.triangles) == 0:
        raise UserError(f"{path}: only degenerate triangles")
    verts = np.asarray(mesh.vertices, dtype=np.float32)
    tris = np.asarray(mesh.triangles, dtype=np.uint32)
    if not np.all(np.isfinite(verts)):
        raise UserError(f"{path}: has non-finite vertex coordinates")
    return verts, tris


def _distances(query, verts, tris, o3d, o3c, np):
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3c.Tensor(verts), o3c.Tensor(tris))
    return scene.compute_distance(o3c.Tensor(query)).numpy().astype(np.float64)


def _summary(d, voxel, within, np):
    ok = d < within * voxel
    s = {
        "vertices": int(d.size),
        "mean": float(d.mean()),
        "median": float(np.median(d)),
        "p95": float(np.percentile(d, 95)),
        "max": float(d.max()),
        "mean_within": float(d[ok].mean()) if ok.any() else None,
        "fraction_within": float(ok.mean()),
    }
    for k in ("mean", "median", "p95", "max", "mean_within"):
        s[k + "_voxels"] = None if s[k] is None else s[k] / voxel
    return s


def mesh_distance(path_a, path_b, voxel_size, within_voxels=5.0):
    """Return the distance summary dict (see module docstring)."""
    try:
        import numpy as np
        import open3d as o3d
        import open3d.core as o3c
    except ImportError as e:
        raise UserError(f"cannot import Open3D/numpy ({e}); run with Debian's /usr/bin/python3 "
                        "(packages python3-open3d, python3-numpy)")
    if voxel_size <= 0:
        raise UserError("--voxel-size must be positive")
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    va, ta = _load(path_a, o3d, np)
    vb, tb = _load(path_b, o3d, np)
    a_to_b = _summary(_distances(va, vb, tb, o3d, o3c, np), voxel_size, within_voxels, np)
    b_to_a = _summary(_distances(vb, va, ta, o3d, o3c, np), voxel_size, within_voxels, np)
    sym = {}
    for k in ("mean", "median", "mean_within"):
        x, y = a_to_b[k], b_to_a[k]
        sym[k] = None if x is None or y is None else (x + y) / 2
        sym[k + "_voxels"] = None if sym[k] is None else sym[k] / voxel_size
    return {"a": os.path.abspath(path_a), "b": os.path.abspath(path_b),
            "voxel_size": voxel_size, "within_voxels": within_voxels,
            "a_to_b": a_to_b, "b_to_a": b_to_a, "symmetric": sym,
            "definition": "vertex-to-surface distances; symmetric = (A->B + B->A) / 2; "
                          "mean_within = mean over vertices closer than within_voxels"}


def _fmt(x, unit):
    return "n/a" if x is None else f"{x:.5f} {unit}" if unit == "m" else f"{x:.3f} {unit}"


def main(argv=None):
    p = argparse.ArgumentParser(
        description="Mean symmetric vertex-to-surface distance between two meshes (PLY/OBJ/...).",
        epilog="Example: /usr/bin/python3 tools/bench/mesh_distance.py out/a/mesh.ply out/b/mesh.ply "
               "--voxel-size 0.02")
    p.add_argument("mesh_a")
    p.add_argument("mesh_b")
    p.add_argument("--voxel-size", type=float, default=0.02,
                   help="metres per voxel, for distances in voxels (default 0.02)")
    p.add_argument("--within", type=float, default=5.0,
                   help="radius in voxels for the robust mean (default 5)")
    p.add_argument("--json", metavar="FILE", help="also write the result as JSON ('-' = stdout only JSON)")
    a = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        r = mesh_distance(a.mesh_a, a.mesh_b, a.voxel_size, a.within)
    except UserError as e:
        print(f"mesh_distance: error: {e}", file=sys.stderr)
        return 2
    if a.json == "-":
        json.dump(r, sys.stdout, indent=2)
        print()
        return 0
    if a.json:
        with open(a.json, "w") as f:
            json.dump(r, f, indent=2)
            f.write("\n")
    print(f"A = {a.mesh_a} ({r['a_to_b']['vertices']} vertices)")
    print(f"B = {a.mesh_b} ({r['b_to_a']['vertices']} vertices)")
    print(f"voxel size {a.voxel_size} m; robust mean over vertices within {a.within:g} voxels")
    print(f"{'':10} {'mean':>22} {'median':>22} {'mean within':>22} {'within':>7}")
    for name, key in (("A->B", "a_to_b"), ("B->A", "b_to_a"), ("symmetric", "symmetric")):
        s = r[key]
        frac = f"{s['fraction_within'] * 100:6.1f}%" if "fraction_within" in s else ""
        cells = [f"{_fmt(s[k], 'm')} {_fmt(s[k + '_voxels'], 'vox'):>10}".rjust(22)
                 for k in ("mean", "median", "mean_within")]
        print(f"{name:10} {cells[0]} {cells[1]} {cells[2]} {frac:>7}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
