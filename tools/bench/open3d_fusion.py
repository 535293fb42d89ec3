#!/usr/bin/python3
"""Reconstruct one RGB-D scan with Open3D's TSDF fusion, timed like semfuse.

One Open3D method per process, so the peak host memory (getrusage ru_maxrss)
belongs to that method alone.

  legacy  o3d.pipelines.integration.ScalableTSDFVolume (color RGB8)
  tensor  o3d.t.geometry.VoxelBlockGrid on CPU:0 (tsdf/weight/color float32)

Writes OUT/mesh.ply (Open3D's binary PLY writer) and OUT/report.json in the
schema of `semfuse reconstruct`'s report.json, plus Open3D-specific fields.

Timed sections (milliseconds, time.perf_counter):
  decode      per frame: PNG reads, pose read + inversion, numpy conversion,
              zeroing depth below --depth-min, building Open3D image objects
              (legacy: RGBDImage.create_from_color_and_depth, which also
              converts depth to metres and cuts it at --depth-max)
  integrate   per frame: only the Open3D integration calls
              (legacy: volume.integrate; tensor: compute_unique_block_coordinates
              + integrate)
  mesh        extract_triangle_mesh (legacy: + compute_vertex_normals, because
              legacy extraction gives no normals and the PLY must carry them;
              both parts are also reported separately)
  write       o3d.io / o3d.t.io write_triangle_mesh, binary
  end_to_end  from the first frame read to the mesh written (volume creation
              before it is reported as "setup")

Needs Debian's /usr/bin/python3 with python3-open3d and python3-numpy.
"""

import argparse
import glob
import json
import os
import re
import resource
import statistics
import sys
import time

from machine import cpu_model


class UserError(Exception):
    """An error caused by the user's input; printed without a traceback."""


FRAME_RE = re.compile(r"^frame-(\d+)\.depth\.png$")


def find_frames(scan_dir):
    """Return [(index, depth_path, color_path, pose_path)] sorted by index."""
    if not os.path.isdir(scan_dir):
        raise UserError(f"scan folder not found: {scan_dir}")
    k_path = os.path.join(scan_dir, "intrinsics.K.txt")
    if not os.path.isfile(k_path):
        raise UserError(f"missing camera intrinsics file: {k_path}")
    frames = []
    for depth_path in glob.glob(os.path.join(scan_dir, "frame-*.depth.png")):
        m = FRAME_RE.match(os.path.basename(depth_path))
        if not m:
            continue
        stem = depth_path[: -len(".depth.png")]
        color_path = stem + ".color.png"
        pose_path = stem + ".pose.txt"
        for p in (color_path, pose_path):
            if not os.path.isfile(p):
                raise UserError(f"frame {m.group(1)} has a depth image but no {os.path.basename(p)} "
                                f"in {scan_dir}")
        frames.append((int(m.group(1)), depth_path, color_path, pose_path))
    if not frames:
        raise UserError(f"no frame-NNNNNN.depth.png files in {scan_dir}")
    frames.sort()
    return k_path, frames


def load_matrix(path, shape, np):
    try:
        m = np.loadtxt(path, dtype=np.float64)
    except (OSError, ValueError) as e:
        raise UserError(f"cannot read matrix from {path}: {e}")
    if m.shape != shape:
        raise UserError(f"{path}: expected a {shape[0]}x{shape[1]} matrix, got shape {m.shape}")
    return m


def observed_threads():
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Threads:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


# SLOT0_WORKAROUND. Open3D 0.16's VoxelBlockGrid.extract_triangle_mesh (CPU)
# asserts `linear_idx_e > 0` ("Internal error: GetVoxelAt returns nullptr").
# Index 0 is valid (voxel (0,0,0) of the block in hash-map buffer slot 0), and
# Debian's build keeps assert() on, so the process aborts whenever the surface
# crosses an edge ending at that voxel (upstream isl-org/Open3D#7535 describes
# the same off-by-one). Which block lands in slot 0 depends on the parallel
# insert order, so the abort is intermittent. We insert one empty block far from
# any scene before the first frame, so it takes slot 0 and no surface voxel has
# linear index 0. That only holds while the hash map never grows (growing
# re-inserts every block in parallel), hence --block-count auto.
DUMMY_BLOCK = (-(2 ** 20), -(2 ** 20), -(2 ** 20))


def tensor_block_capacity(frames, K, a, np, o3d, o3c):
    """Untimed pass: the hash-map capacity that one run over the frames needs.

    VoxelBlockGrid.integrate activates the frame's block list; Open3D grows the
    map when size + len(list) > capacity, counting blocks already present, so
    the capacity must be max over frames of (blocks so far + this frame's list).
    Returns (capacity, blocks in the final map, seconds spent).
    """
    t0 = time.perf_counter()
    probe = o3d.t.geometry.VoxelBlockGrid(
        attr_names=("tsdf", "weight"), attr_dtypes=(o3c.float32, o3c.float32),
        attr_channels=((1), (1)), voxel_size=a.voxel_size,
        block_resolution=a.block_resolution, block_count=1, device=o3c.Device("CPU:0"))
    intrinsic_t = o3c.Tensor(K, dtype=o3c.float64)
    seen = set()
    need = 0
    for _idx, depth_path, _color_path, pose_path in frames:
        pose = load_matrix(pose_path, (4, 4), np)
        if not np.all(np.isfinite(pose)):
            continue
        depth = np.asarray(o3d.io.read_image(depth_path))
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise UserError(f"{depth_path}: expected a 16-bit single-channel PNG, "
                            f"got {depth.dtype} with shape {depth.shape}")
        depth = depth.copy()
        depth[depth < a.depth_min * a.depth_scale] = 0
        if not np.any((depth > 0) & (depth <= a.depth_max * a.depth_scale)):
            continue  # skipped in the timed run too: no depth in range
        coords = probe.compute_unique_block_coordinates(
            o3d.t.geometry.Image(o3c.Tensor(depth)), intrinsic_t,
            o3c.Tensor(np.linalg.inv(pose), dtype=o3c.float64),
            a.depth_scale, a.depth_max, a.trunc_voxels).numpy().reshape(-1, 3).astype(np.int64)
        need = max(need, 1 + len(seen) + len(coords))  # 1 = DUMMY_BLOCK
        off = 1 << 20
        keys = ((coords[:, 0] + off) << 42) | ((coords[:, 1] + off) << 21) | (coords[:, 2] + off)
        seen.update(keys.tolist())
    return max(need, 2), 1 + len(seen), time.perf_counter() - t0


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Open3D TSDF fusion of a frame-NNNNNN.{color.png,depth.png,pose.txt} scan, "
                    "timed and reported like `semfuse reconstruct`.",
        epilog="Example: /usr/bin/python3 tools/bench/open3d_fusion.py --method tensor "
               "--block-resolution 8 --scan ../shared/data/tsdf-fusion-sample --out out/o3d-t8")
    p.add_argument("--method", required=True, choices=("legacy", "tensor"))
    p.add_argument("--scan", required=True, help="scan folder (frame-NNNNNN.* files + intrinsics.K.txt)")
    p.add_argument("--out", required=True, help="output folder for mesh.ply and report.json")
    p.add_argument("--voxel-size", type=float, default=0.02, help="metres (default 0.02)")
    p.add_argument("--trunc-voxels", type=float, default=4.0,
                   help="truncation distance in voxels (default 4)")
    p.add_argument("--depth-min", type=float, default=0.1,
                   help="metres; nearer depth is zeroed before integration (default 0.1)")
    p.add_argument("--depth-max", type=float, default=4.0,
                   help="metres; Open3D's depth_trunc / depth_max (default 4.0)")
    p.add_argument("--depth-scale", type=float, default=1000.0, help="depth units per metre (default 1000)")
    p.add_argument("--block-resolution", type=int, default=16, choices=(8, 16),
                   help="voxels per block side: tensor VoxelBlockGrid block_resolution, "
                        "legacy volume_unit_resolution (default 16)")
    p.add_argument("--block-count", default="auto",
                   help="tensor only: hash map capacity in blocks. 'auto' (default) counts, in an "
                        "untimed pass over the depth images before the timed run, exactly the "
                        "capacity the scan needs, so the map never grows (see SLOT0_WORKAROUND) "
                        "and preallocates no more memory than needed")
    p.add_argument("--weight-threshold", type=float, default=0.0,
                   help="tensor only: extract_triangle_mesh weight_threshold. Open3D's default is 3.0; "
                        "0 keeps every observed voxel, like legacy extraction (default 0)")
    p.add_argument("--max-frames", type=int, default=0, help="use only the first N frames (0 = all)")
    a = p.parse_args(argv)
    if a.voxel_size <= 0 or a.trunc_voxels <= 0 or a.depth_scale <= 0:
        p.error("--voxel-size, --trunc-voxels and --depth-scale must be positive")
    if not 0 <= a.depth_min < a.depth_max:
        p.error("need 0 <= --depth-min < --depth-max")
    if a.block_count != "auto":
        try:
            a.block_count = int(a.block_count)
        except ValueError:
            p.error("--block-count must be 'auto' or a positive integer")
        if a.block_count < 1:
            p.error("--block-count must be 'auto' or a positive integer")
    return a


def run(a):
    t_import = time.perf_counter()
    try:
        import numpy as np
        import open3d as o3d
        import open3d.core as o3c
    except ImportError as e:
        raise UserError(f"cannot import Open3D/numpy ({e}); run with Debian's /usr/bin/python3 "
                        "(packages python3-open3d, python3-numpy)")
    import_ms = (time.perf_counter() - t_import) * 1e3
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    rss_after_import = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    k_path, frames = find_frames(a.scan)
    if a.max_frames > 0:
        frames = frames[: a.max_frames]
    K = load_matrix(k_path, (3, 3), np)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    try:
        os.makedirs(a.out, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot create output folder {a.out}: {e}")
    mesh_path = os.path.join(a.out, "mesh.ply")
    depth_min_units = a.depth_min * a.depth_scale
    depth_max_units = a.depth_max * a.depth_scale
    sdf_trunc = a.trunc_voxels * a.voxel_size

    sizing = None
    if a.method == "tensor":
        if a.block_count == "auto":
            cap, blocks, secs = tensor_block_capacity(frames, K, a, np, o3d, o3c)
            block_count = cap
            sizing = {"mode": "auto", "capacity": cap, "expected_blocks": blocks,
                      "untimed_sizing_pass_ms": secs * 1e3}
        else:
            block_count = a.block_count
            sizing = {"mode": "manual", "capacity": block_count}

    # ---- setup (before the first frame read; not part of end_to_end) ----
    t0 = time.perf_counter()
    if a.method == "legacy":
        volume = o3d.pipelines.integration.ScalableTSDFVolume(
            voxel_length=a.voxel_size, sdf_trunc=sdf_trunc,
            color_type=o3d.pipelines.integration.TSDFVolumeColorType.RGB8,
            volume_unit_resolution=a.block_resolution)
        intrinsic = None  # built once the image size is known
    else:
        device = o3c.Device("CPU:0")
        vbg = o3d.t.geometry.VoxelBlockGrid(
            attr_names=("tsdf", "weight", "color"),
            attr_dtypes=(o3c.float32, o3c.float32, o3c.float32),
            attr_channels=((1), (1), (3)),
            voxel_size=a.voxel_size, block_resolution=a.block_resolution,
            block_count=block_count, device=device)
        intrinsic_t = o3c.Tensor(K, dtype=o3c.float64)
        dummy_key = o3c.Tensor(np.array([DUMMY_BLOCK], dtype=np.int32))
        buf, _ = vbg.hashmap().activate(dummy_key)
        dummy_slot = int(buf.numpy()[0])
        for name in ("tsdf", "weight", "color"):
            vbg.attribute(name)[dummy_slot] = 0.0
    setup_ms = (time.perf_counter() - t0) * 1e3

    decode_ms, integrate_ms, skipped = [], [], []
    size = None
    max_threads = observed_threads() or 0
    t_start = time.perf_counter()
    for idx, depth_path, color_path, pose_path in frames:
        # ---- decode ----
        t0 = time.perf_counter()
        depth_img = o3d.io.read_image(depth_path)
        color_img = o3d.io.read_image(color_path)
        depth = np.asarray(depth_img)
        color = np.asarray(color_img)
        if depth.size == 0:
            raise UserError(f"cannot read depth image {depth_path}")
        if color.size == 0:
            raise UserError(f"cannot read color image {color_path}")
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise UserError(f"{depth_path}: expected a 16-bit single-channel PNG, "
                            f"got {depth.dtype} with shape {depth.shape}")
        if color.dtype != np.uint8:
            raise UserError(f"{color_path}: expected an 8-bit PNG, got {color.dtype}")
        if color.ndim == 2:
            color = np.repeat(color[:, :, None], 3, axis=2)
        elif color.shape[2] == 4:
            color = np.ascontiguousarray(color[:, :, :3])
        elif color.shape[2] != 3:
            raise UserError(f"{color_path}: unsupported channel count {color.shape[2]}")
        if color.shape[:2] != depth.shape:
            raise UserError(f"frame {idx}: color {color.shape[1]}x{color.shape[0]} and depth "
                            f"{depth.shape[1]}x{depth.shape[0]} differ in size")
        if size is None:
            size = depth.shape
        elif depth.shape != size:
            raise UserError(f"frame {idx}: size {depth.shape[1]}x{depth.shape[0]} differs from "
                            f"the first frame's {size[1]}x{size[0]}")
        pose = load_matrix(pose_path, (4, 4), np)
        if not np.all(np.isfinite(pose)):
            skipped.append(idx)  # ScanNet marks lost tracking with inf poses
            decode_ms.append((time.perf_counter() - t0) * 1e3)
            continue
        extrinsic = np.linalg.inv(pose)
        depth = depth.copy()
        depth[depth < depth_min_units] = 0
        if not np.any((depth > 0) & (depth <= depth_max_units)):
            # Open3D's tensor path raises "No block is touched" on such a frame
            skipped.append(idx)
            decode_ms.append((time.perf_counter() - t0) * 1e3)
            continue
        if a.method == "legacy":
            if intrinsic is None:
                intrinsic = o3d.camera.PinholeCameraIntrinsic(size[1], size[0], fx, fy, cx, cy)
            rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
                o3d.geometry.Image(color), o3d.geometry.Image(depth),
                depth_scale=a.depth_scale, depth_trunc=a.depth_max,
                convert_rgb_to_intensity=False)
        else:
            depth_t = o3d.t.geometry.Image(o3c.Tensor(depth))
            color_t = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(color)))
            extrinsic_t = o3c.Tensor(extrinsic, dtype=o3c.float64)
        decode_ms.append((time.perf_counter() - t0) * 1e3)

        # ---- integrate ----
        t0 = time.perf_counter()
        if a.method == "legacy":
            volume.integrate(rgbd, intrinsic, extrinsic)
        else:
            coords = vbg.compute_unique_block_coordinates(
                depth_t, intrinsic_t, extrinsic_t, a.depth_scale, a.depth_max, a.trunc_voxels)
            vbg.integrate(coords, depth_t, color_t, intrinsic_t, extrinsic_t,
                          a.depth_scale, a.depth_max, a.trunc_voxels)
        integrate_ms.append((time.perf_counter() - t0) * 1e3)
        max_threads = max(max_threads, observed_threads() or 0)

    if not integrate_ms:
        raise UserError(f"no frame of {a.scan} has a finite pose and depth within "
                        f"{a.depth_min:g}..{a.depth_max:g} m; nothing to integrate")

    if a.method == "tensor":
        buf, found = vbg.hashmap().find(dummy_key)
        dummy_slot_now = int(buf.numpy()[0]) if bool(found.numpy()[0]) else -1
        sizing.update({"final_capacity": int(vbg.hashmap().capacity()),
                       "grew": int(vbg.hashmap().capacity()) != block_count,
                       "dummy_block_slot": dummy_slot_now})
        if dummy_slot_now != 0:
            print("open3d_fusion: warning: the hash map grew and the empty guard block left slot 0; "
                  "Open3D 0.16 may abort in extract_triangle_mesh (see SLOT0_WORKAROUND). "
                  "Use --block-count auto.", file=sys.stderr)

    # ---- mesh ----
    t0 = time.perf_counter()
    mesh_parts = {}
    if a.method == "legacy":
        mesh = volume.extract_triangle_mesh()
        t1 = time.perf_counter()
        mesh.compute_vertex_normals()
        t2 = time.perf_counter()
        mesh_parts = {"extract": (t1 - t0) * 1e3, "normals": (t2 - t1) * 1e3}
        n_vertices, n_triangles = len(mesh.vertices), len(mesh.triangles)
    else:
        mesh = vbg.extract_triangle_mesh(weight_threshold=a.weight_threshold)
        t2 = time.perf_counter()
        n_vertices = int(mesh.vertex.positions.shape[0])
        n_triangles = int(mesh.triangle.indices.shape[0]) if "indices" in mesh.triangle else 0
    mesh_ms = (t2 - t0) * 1e3
    max_threads = max(max_threads, observed_threads() or 0)

    if n_triangles == 0:
        raise UserError("the extracted mesh is empty (no surface within the depth range?); "
                        "Open3D cannot write an empty PLY")

    # ---- write ----
    t0 = time.perf_counter()
    if a.method == "legacy":
        ok = o3d.io.write_triangle_mesh(mesh_path, mesh, write_ascii=False, compressed=False)
    else:
        ok = o3d.t.io.write_triangle_mesh(mesh_path, mesh, write_ascii=False, compressed=False)
    t_end = time.perf_counter()
    if not ok:
        raise UserError(f"Open3D could not write {mesh_path}")
    write_ms = (t_end - t0) * 1e3
    end_to_end_ms = (t_end - t_start) * 1e3

    ru = resource.getrusage(resource.RUSAGE_SELF)
    if a.method == "legacy":
        volume_info = {}
    else:
        hm = vbg.hashmap()
        volume_info = {"blocks_including_guard": int(hm.size()), "hashmap_capacity": int(hm.capacity()),
                       "sizing": sizing}

    def stats(xs):
        return {"median": statistics.median(xs), "total": sum(xs), "mean": statistics.fmean(xs),
                "min": min(xs), "max": max(xs), "per_frame": [round(x, 4) for x in xs]}

    method_name = "open3d-legacy" if a.method == "legacy" else f"open3d-tensor-r{a.block_resolution}"
    report = {
        "device": f"CPU:0 ({cpu_model()}, {os.cpu_count()} logical CPUs)",
        "engine": method_name,
        "open3d": {
            "version": o3d.__version__,
            "api": ("o3d.pipelines.integration.ScalableTSDFVolume" if a.method == "legacy"
                    else "o3d.t.geometry.VoxelBlockGrid"),
            "threads": {
                "observed_max": max_threads,
                "omp_num_threads_env": os.environ.get("OMP_NUM_THREADS"),
                "cpu_count": os.cpu_count(),
                "affinity": len(os.sched_getaffinity(0)),
                "note": "Open3D uses OpenMP with all cores unless OMP_NUM_THREADS is set; "
                        "observed_max is the process's thread count sampled after each frame",
            },
            "volume": volume_info,
        },
        "parameters": {
            "method": a.method, "scan": os.path.abspath(a.scan),
            "voxel_size": a.voxel_size, "trunc_voxels": a.trunc_voxels, "sdf_trunc": sdf_trunc,
            "depth_min": a.depth_min, "depth_max": a.depth_max, "depth_scale": a.depth_scale,
            "block_resolution": a.block_resolution,
            "block_count": block_count if a.method == "tensor" else None,
            "weight_threshold": a.weight_threshold if a.method == "tensor" else 0.0,
            "max_weight": None,  # Open3D does not clamp the weight
            "color_type": "RGB8" if a.method == "legacy" else "float32",
        },
        "frames": {"total": len(frames), "integrated": len(integrate_ms), "skipped": len(skipped),
                   "skipped_indices": skipped},
        "timings_ms": {
            "integrate": stats(integrate_ms),
            "decode": stats(decode_ms),
            "mesh": dict({"total": mesh_ms}, **mesh_parts),
            "write": {"total": write_ms},
            "end_to_end": {"total": end_to_end_ms},
            "setup": {"total": setup_ms},
            "import": {"total": import_ms},
        },
        "mesh": {"vertices": n_vertices, "triangles": n_triangles,
                 "file_bytes": os.path.getsize(mesh_path)},
        "memory": {"peak_host_bytes": ru.ru_maxrss * 1024, "peak_device_bytes": None,
                   "host_bytes_after_import": rss_after_import},
        "cpu_seconds": {"user": ru.ru_utime, "system": ru.ru_stime},
    }
    report_path = os.path.join(a.out, "report.json")
    with open(report_path, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    return report


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        r = run(a)
    except UserError as e:
        print(f"open3d_fusion: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # Open3D reports its errors as RuntimeError
        msg = re.sub(r"\x1b\[[0-9;]*m", "", str(e)).strip()
        print(f"open3d_fusion: Open3D failed: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("open3d_fusion: interrupted", file=sys.stderr)
        return 130
    t = r["timings_ms"]
    print(f"{r['engine']}: {r['frames']['integrated']}/{r['frames']['total']} frames, "
          f"integrate median {t['integrate']['median']:.2f} ms (total {t['integrate']['total']:.1f}), "
          f"decode median {t['decode']['median']:.2f} ms, mesh {t['mesh']['total']:.1f} ms, "
          f"write {t['write']['total']:.1f} ms, end-to-end {t['end_to_end']['total']:.1f} ms, "
          f"{r['mesh']['vertices']} vertices / {r['mesh']['triangles']} triangles, "
          f"peak RSS {r['memory']['peak_host_bytes'] / 2**20:.1f} MiB, "
          f"threads {r['open3d']['threads']['observed_max']} -> {os.path.join(a.out, 'mesh.ply')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
