"""Training data from semfuse's synthetic ScanNet-style scans (`semfuse synth`).

Reads a scene folder (NAME.sens with JPEG colour and zlib depth, label-filt/
and instance-filt/ PNGs, scannetv2-labels.combined.tsv) into numpy arrays,
with the 2D labels turned into the ScanNet-20 benchmark classes. Plain
Python + numpy + PIL (Debian packages); no network, nothing downloaded.
"""
import csv
import io
import os
import struct
import zlib

import numpy as np
from PIL import Image

# The 20 ScanNet benchmark classes (nyu40 ids), in semfuse's scannet20 order.
SCANNET20_IDS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39]
SCANNET20_NAMES = ["wall", "floor", "cabinet", "bed", "chair", "sofa", "table", "door", "window", "bookshelf",
                   "picture", "counter", "desk", "curtain", "refrigerator", "shower curtain", "toilet", "sink",
                   "bathtub", "otherfurniture"]
# The instance benchmark's 18 classes: the 20 without wall and floor.
INSTANCE18_IDS = SCANNET20_IDS[2:]
INSTANCE18_NAMES = SCANNET20_NAMES[2:]
IGNORE = 255


def read_sens(path, every=1):
    """Yields (index, rgb uint8 HxWx3, depth uint16 HxW, depth_shift) per frame."""
    with open(path, "rb") as f:
        data = f.read()
    at = 0

    def take(fmt):
        nonlocal at
        values = struct.unpack_from("<" + fmt, data, at)
        at += struct.calcsize("<" + fmt)
        return values

    (version,) = take("I")
    if version != 4:
        raise ValueError(f"{path}: .sens version {version}, expected 4")
    (name_len,) = take("Q")
    at += name_len
    at += 4 * 16 * 4  # four 4x4 float matrices
    color_comp, depth_comp = take("ii")
    cw, ch, dw, dh = take("IIII")
    (depth_shift,) = take("f")
    (frames,) = take("Q")
    if color_comp != 2 or depth_comp != 1:
        raise ValueError(f"{path}: expected JPEG colour and zlib depth, got {color_comp}/{depth_comp}")
    for i in range(frames):
        at += 16 * 4 + 16  # pose, timestamps
        color_bytes, depth_bytes = take("QQ")
        color = data[at:at + color_bytes]
        at += color_bytes
        depth = data[at:at + depth_bytes]
        at += depth_bytes
        if i % every:
            continue
        rgb = np.asarray(Image.open(io.BytesIO(color)).convert("RGB"))
        d = np.frombuffer(zlib.decompress(depth), dtype="<u2").reshape(dh, dw)
        yield i, rgb, d, depth_shift


def read_label_map(scene_dir):
    """ScanNet label id -> nyu40 id, from scannetv2-labels.combined.tsv beside or above the scene."""
    for d in (scene_dir, os.path.dirname(scene_dir), os.path.dirname(os.path.dirname(scene_dir))):
        p = os.path.join(d, "scannetv2-labels.combined.tsv")
        if os.path.exists(p):
            with open(p, newline="") as f:
                return {int(r["id"]): int(r["nyu40id"]) for r in csv.DictReader(f, delimiter="\t")}
    raise FileNotFoundError(f"{scene_dir}: no scannetv2-labels.combined.tsv")


def lookup_table(label_map, class_ids, background):
    """uint8 table: ScanNet label id -> class index; unannotated (0) -> IGNORE,
    ids outside `class_ids` -> `background`."""
    table = np.full(65536, background, dtype=np.uint8)
    table[0] = IGNORE
    index = {nyu: k for k, nyu in enumerate(class_ids)}
    for scannet_id, nyu in label_map.items():
        table[scannet_id] = index.get(nyu, background)
    return table


def read_png16(path):
    return np.asarray(Image.open(path)).astype(np.uint16)


def load_scene(scene_dir, every=1):
    """All frames of one scene: dict of rgb (N,H,W,3) uint8, depth (N,H,W) float32
    metres, labels (N,H,W) uint16 ScanNet ids, instances (N,H,W) uint16, label_map."""
    name = os.path.basename(os.path.normpath(scene_dir))
    rgbs, depths, labels, instances = [], [], [], []
    for i, rgb, d, shift in read_sens(os.path.join(scene_dir, name + ".sens"), every):
        rgbs.append(rgb)
        depths.append(d.astype(np.float32) / shift)
        labels.append(read_png16(os.path.join(scene_dir, "label-filt", f"{i}.png")))
        instances.append(read_png16(os.path.join(scene_dir, "instance-filt", f"{i}.png")))
    return {"rgb": np.stack(rgbs), "depth": np.stack(depths), "labels": np.stack(labels),
            "instances": np.stack(instances), "label_map": read_label_map(scene_dir)}


def scenes_in(folder):
    return sorted(os.path.join(folder, d) for d in os.listdir(folder)
                  if os.path.isdir(os.path.join(folder, d)) and not d.endswith(".partial"))
