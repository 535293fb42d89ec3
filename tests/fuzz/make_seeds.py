#!/usr/bin/env python3
"""Seed corpora for the fuzz harnesses (tests/fuzz/fuzz_*.cpp), made from
synthetic scans: `semfuse synth` (a ScanNet scene: .sens, ground truth,
label map, 2-D labels), `semfuse-make-analytic-scan` (a frame folder) and
`semfuse reconstruct` on the synth scene (mesh.ply, mesh.glb, mesh.probs.npy),
cut down where a file is large (a seed of megabytes makes every run slow)
and re-encoded where one file can show a reader more of its format (raw and
PNG .sens frames, float16 .npy, zip members). The sidecar messages are
written here, after docs/sidecar.md; the model contracts are the shipped
ones (tests/data). Same inputs, same seeds.

  make_seeds.py --semfuse build/semfuse --analytic-scan build/semfuse-make-analytic-scan \
                --source . --out build/fuzz-seeds

Writes OUT/<harness>/ for each harness (fuzz_<harness>), into a fresh folder
that replaces OUT at the end. `semfuse reconstruct` needs a Vulkan device
(lavapipe: VK_DRIVER_FILES, as ctest sets it).
"""
import argparse
import ast
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zipfile
import zlib
from pathlib import Path

SCENE = "scene0000_00"


def run(*argv):
    subprocess.run([str(a) for a in argv], check=True, stdout=subprocess.DEVNULL)


def stored_gray_png(bits, width=7, height=5):
    """A small grey PNG whose image data is a stored (uncompressed) deflate
    stream, rows cycling through the five filters: mutated filter bytes and
    samples still inflate (gray_png skips checksums under the fuzzer)."""
    row = width * bits // 8
    raw = b"".join(bytes([y % 5]) + bytes((x * 37 + y * 11) % 256 for x in range(row)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, bits, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 0)) + chunk(b"IEND", b""))


def put(out, harness, name, data):
    folder = out / harness
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data)


# ---------------------------------------------------------------- .sens

def parse_sens(data):
    """The header fields and frames of a version-4 .sens file."""
    pos = 0

    def take(fmt):
        nonlocal pos
        values = struct.unpack_from("<" + fmt, data, pos)
        pos += struct.calcsize("<" + fmt)
        return values

    (version,) = take("I")
    (name_bytes,) = take("Q")
    name = data[pos:pos + name_bytes]
    pos += name_bytes
    matrices = data[pos:pos + 256]
    pos += 256
    color_comp, depth_comp = take("ii")
    cw, ch, dw, dh = take("IIII")
    (shift,) = take("f")
    (count,) = take("Q")
    frames = []
    for _ in range(count):
        fixed = data[pos:pos + 96]
        pos += 96
        color_bytes, depth_bytes = struct.unpack_from("<QQ", fixed, 80)
        color = data[pos:pos + color_bytes]
        pos += color_bytes
        depth = data[pos:pos + depth_bytes]
        pos += depth_bytes
        frames.append((fixed[:80], color, depth))
    return dict(version=version, name=name, matrices=matrices, size=(cw, ch, dw, dh), shift=shift, frames=frames)


def write_sens(h, color_comp, depth_comp, frames):
    out = bytearray(struct.pack("<IQ", h["version"], len(h["name"])) + h["name"] + h["matrices"])
    out += struct.pack("<iiIIIIfQ", color_comp, depth_comp, *h["size"], h["shift"], len(frames))
    for fixed, color, depth in frames:
        out += fixed + struct.pack("<QQ", len(color), len(depth)) + color + depth
    return bytes(out + struct.pack("<Q", 0))


def png_rgb(width, height, rgb):
    """A plain 8-bit RGB PNG."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    rows = b"".join(b"\0" + rgb[y * width * 3:(y + 1) * width * 3] for y in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def sens_seeds(out, sens_path):
    data = sens_path.read_bytes()
    put(out, "sens", "synth-jpeg-zlib.sens", data)
    h = parse_sens(data)
    cw, ch, dw, dh = h["size"]
    rgb = bytes((x * 7 + y * 3) % 256 for y in range(ch) for x in range(cw) for _ in range(3))
    raw_frames, png_frames = [], []
    for fixed, _, depth in h["frames"][:2]:
        raw_depth = zlib.decompress(depth)
        raw_frames.append((fixed, rgb, raw_depth))
        png_frames.append((fixed, png_rgb(cw, ch, rgb), depth))
    put(out, "sens", "raw-raw.sens", write_sens(h, 0, 0, raw_frames))
    put(out, "sens", "png-zlib.sens", write_sens(h, 1, 1, png_frames))
    put(out, "sens", "no-frames.sens", write_sens(h, 2, 1, []))


# ---------------------------------------------------------------- PLY

PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h", "ushort": "H",
             "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I", "float": "f", "float32": "f",
             "double": "d", "float64": "d"}


def shrink_ply(data, faces_kept):
    """A binary little-endian PLY of vertex and face elements (fixed-size
    vertices, faces of list uchar int) cut to its first faces and the
    vertices they use, renumbered."""
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    vertex_fmt, face_count, vertex_count = "<", 0, 0
    element = None
    for line in header:
        words = line.split()
        if words[:1] == ["element"]:
            element = words[1]
            if element == "vertex":
                vertex_count = int(words[2])
            elif element == "face":
                face_count = int(words[2])
        elif words[:1] == ["property"] and element == "vertex":
            vertex_fmt += PLY_TYPES[words[1]]
    stride = struct.calcsize(vertex_fmt)
    pos = end + stride * vertex_count
    used, faces = {}, []
    for _ in range(min(face_count, faces_kept)):
        n = data[pos]
        indices = struct.unpack_from("<%di" % n, data, pos + 1)
        pos += 1 + 4 * n
        faces.append([used.setdefault(i, len(used)) for i in indices])
    body = bytearray()
    for old in sorted(used, key=used.get):
        body += data[end + old * stride:end + (old + 1) * stride]
    for f in faces:
        body += struct.pack("<B%di" % len(f), len(f), *f)
    text = "\n".join(header) + "\n"
    text = text.replace("element vertex %d\n" % vertex_count, "element vertex %d\n" % len(used))
    text = text.replace("element face %d\n" % face_count, "element face %d\n" % len(faces))
    return text.encode("ascii") + bytes(body)


# ---------------------------------------------------------------- .npy

def npy_header(descr, shape):
    text = "{'descr': '%s', 'fortran_order': False, 'shape': %r, }" % (descr, tuple(shape))
    text += " " * ((64 - (10 + len(text) + 1) % 64) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode("latin1")


def npy_rows(data, rows, half=False):
    """A float32 .npy (version 1.0) cut to its first rows, as float16 with `half`."""
    header_len = struct.unpack_from("<H", data, 8)[0]
    header = ast.literal_eval(data[10:10 + header_len].decode("latin1"))
    assert header["descr"] == "<f4" and not header["fortran_order"]
    shape = [min(rows, header["shape"][0])] + list(header["shape"][1:])
    count = 1
    for d in shape:
        count *= d
    values = struct.unpack_from("<%df" % count, data, 10 + header_len)
    if half:
        return npy_header("<f2", shape) + struct.pack("<%de" % count, *values)
    return npy_header("<f4", shape) + struct.pack("<%df" % count, *values)


# ---------------------------------------------------------------- sidecar

def sidecar_message(kind, sequence, body, tensors=()):
    """Header, JSON and 8-byte aligned data, as docs/sidecar.md lays them out."""
    data = bytearray()
    descriptions = []
    for name, type_name, dims, payload in tensors:
        descriptions.append({"name": name, "type": type_name, "dims": dims, "offset": len(data), "bytes": len(payload)})
        data += payload + b"\0" * (-len(payload) % 8)
    if tensors:
        body = dict(body, outputs=descriptions)
    text = json.dumps(body, separators=(",", ":")).encode()
    return struct.pack("<IHHIIQ", 0x43534653, 1, kind, sequence, len(text), len(data)) + text + bytes(data)


def sidecar_seeds(out):
    logits = struct.pack("<12f", *[float(i % 5) for i in range(12)])
    seeds = {
        "hello": sidecar_message(1, 0, {"sidecar": "semfuse-onnx-sidecar", "protocol": 1, "onnxruntime": "1.20.1",
                                        "node": "v18.19.0"}),
        "loaded": sidecar_message(3, 1, {"inputs": ["rgb"], "outputs": ["logits"], "load_ms": 12.5}),
        "result": sidecar_message(5, 2, {"inference_ms": 3.25}, [("logits", "float32", [1, 3, 2, 2], logits)]),
        "result-detections": sidecar_message(5, 3, {"inference_ms": 9.0}, [
            ("boxes", "float32", [2, 4], struct.pack("<8f", 1, 2, 30, 40, 5, 6, 7, 8)),
            ("labels", "int64", [2], struct.pack("<2q", 3, 7)),
            ("scores", "float16", [2], struct.pack("<2e", 0.9, 0.4)),
            ("masks", "uint8", [2, 1, 2, 2], bytes([0, 1, 1, 0, 1, 1, 0, 0])),
            ("valid", "bool", [2], bytes([1, 0])),
            ("depth", "float64", [1], struct.pack("<d", 2.5)),
            ("count", "int32", [1], struct.pack("<i", 2)),
            ("offsets", "int8", [2], bytes([255, 1]))]),
        "error": sidecar_message(8, 4, {"message": "Load model failed", "fatal": False}),
        "bye": sidecar_message(7, 5, {}),
    }
    for name, data in seeds.items():
        put(out, "sidecar_protocol", name + ".msg", data)


# ---------------------------------------------------------------- all

def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--semfuse", required=True, type=Path)
    parser.add_argument("--analytic-scan", required=True, type=Path)
    parser.add_argument("--source", required=True, type=Path, help="the semfuse source tree")
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()

    args.out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="fuzz-seeds.", dir=args.out.parent))
    try:
        out = work / "seeds"
        synth = work / "synth"
        run(args.semfuse, "synth", "--out", synth, "--frames", 2, "--size", "24x16", "--seed", 7, "--quiet")
        scene = synth / SCENE
        analytic = work / "analytic"
        run(args.analytic_scan, "--out", analytic, "--frames", 1, "--size", "32x24", "--noise", 1,
            "--scene", "single_sphere", "--quiet")
        labelled, plain = work / "labelled", work / "plain"
        run(args.semfuse, "reconstruct", scene, "-o", labelled, "--voxel-size", "0.1", "--semantics", "labels",
            "--export-probs", "--frames", "0:1", "--quiet")
        run(args.semfuse, "reconstruct", scene, "-o", plain, "--voxel-size", "0.1", "--frames", "1:2", "--quiet")

        sens_seeds(out, scene / (SCENE + ".sens"))

        for selector, name in enumerate(["frame-000000.depth.png", "frame-000000.color.png", "frame-000000.pose.txt",
                                         "intrinsics.K.txt"]):
            put(out, "frame_folder", name, bytes([selector]) + (analytic / name).read_bytes())

        plys = {
            "labelled-mesh.ply": (labelled / "mesh.ply").read_bytes(),
            "mesh.ply": (plain / "mesh.ply").read_bytes(),
            "vh_clean_2.ply": shrink_ply((scene / (SCENE + "_vh_clean_2.ply")).read_bytes(), 24),
            "vh_clean_2.labels.ply": shrink_ply((scene / (SCENE + "_vh_clean_2.labels.ply")).read_bytes(), 24),
        }
        for harness in ("ply", "ply_mesh"):
            for name, data in plys.items():
                put(out, harness, name, data)

        put(out, "glb", "labelled-mesh.glb", (labelled / "mesh.glb").read_bytes())
        put(out, "glb", "mesh.glb", (plain / "mesh.glb").read_bytes())

        probs = (labelled / "mesh.probs.npy").read_bytes()
        put(out, "npy", "mesh.probs.npy", npy_rows(probs, 32))
        put(out, "npy", "mesh.probs.f16.npy", npy_rows(probs, 32, half=True))
        put(out, "npy", "mesh.reliability.npy", npy_rows((labelled / "mesh.reliability.npy").read_bytes(), 64))

        segs = json.loads((scene / (SCENE + "_vh_clean_2.0.010000.segs.json")).read_text())
        segs["segIndices"] = segs["segIndices"][:64]
        put(out, "scannet_segs", "segs.json", json.dumps(segs).encode())
        put(out, "scannet_aggregation", "aggregation.json", (scene / (SCENE + ".aggregation.json")).read_bytes())
        put(out, "label_map", "scannetv2-labels.combined.tsv",
            (scene / "scannetv2-labels.combined.tsv").read_bytes())

        members = sorted((scene / kind / png).relative_to(scene)
                         for kind in ("label-filt", "instance-filt") for png in os.listdir(scene / kind))
        for name, method in (("deflated.zip", zipfile.ZIP_DEFLATED), ("stored.zip", zipfile.ZIP_STORED)):
            path = work / name
            with zipfile.ZipFile(path, "w", method) as z:
                for m in members:
                    info = zipfile.ZipInfo(str(m), date_time=(2020, 1, 1, 0, 0, 0))
                    z.writestr(info, (scene / m).read_bytes(), compress_type=method)
            put(out, "zip", name, path.read_bytes())

        for kind in ("label-filt", "instance-filt"):
            put(out, "gray_png", kind + ".png", (scene / kind / "0.png").read_bytes())
        for bits in (8, 16):
            put(out, "gray_png", "stored-%d.png" % bits, stored_gray_png(bits))

        sidecar_seeds(out)

        # A W^D file as fit-depth-weight --json writes it (a real fit needs
        # more labelled pixels than these tiny frames hold).
        weight = {"scan": "/scans/" + SCENE, "semantics": "simulated:1", "source": "simulated (seed 1)",
                  "frames": 60, "bins": [{"depth": 0.375 + 0.25 * k, "accuracy": 0.5 + 0.05 * k, "pixels": 1000}
                                         for k in range(6)],
                  "coefficients": [0.64, 0.31, -0.1, 0.012, -0.0005], "depth_range": [0.375, 1.625],
                  "depth_weight": "0.64,0.31,-0.1,0.012,-0.0005@0.375:1.625"}
        put(out, "depth_weight", "weight.json", json.dumps(weight, indent=2).encode())

        for contract in sorted((args.source / "tests/data/models").glob("*.json")) + [
                args.source / "tests/data/fake-model/model.json"]:
            put(out, "model_contract", contract.parent.name + "-" + contract.name, contract.read_bytes())

        if args.out.exists():
            shutil.rmtree(args.out)
        out.rename(args.out)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print("fuzz seeds in %s: %s" % (args.out, ", ".join(
        "%s %d" % (d.name, len(os.listdir(d))) for d in sorted(args.out.iterdir()))))


if __name__ == "__main__":
    sys.exit(main())
