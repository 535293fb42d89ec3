#!/usr/bin/env python3
"""The memory budget through the CLI (docs/design.md, "Memory budget").

    check_memory_budget.py label-image SEMFUSE SCAN OUT
    check_memory_budget.py crf SEMFUSE IN OUT

label-image: SCAN is a `semfuse synth --frames 12 --size 80x60` scene; its
label-filt/5.png becomes an 8000x8000 16-bit PNG of about 150 KB (mostly
one label, as in issue 21's 568 KB case, which took 5.7 GB and 19 s).
`reconstruct SCAN --semantics labels` must refuse it with one line naming
the file, its size and the pixel budget, exit 1, within 1 GiB of peak
memory and 30 s.

crf: IN is an --export-probs --color rgb folder. `crf --max-memory 1M`
must refuse the mesh and the CRF's host arrays ("the CRF on N vertices
needs X MiB"); with X + 1 MiB they fit and a device buffer is refused
("device memory: buffer '...'"); each exit 1 with one line.

Prints what it checked; exit status 0 ok, 1 a check failed.
"""
import os
import resource
import struct
import subprocess
import sys
import time
import zlib


def fail(message):
    print(f"check_memory_budget: {message}")
    sys.exit(1)


def run(command):
    """Runs `command`; returns (exit status, stderr, seconds, peak MiB of the child)."""
    start = time.monotonic()
    done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seconds = time.monotonic() - start
    # ru_maxrss of the children waited for so far, in KiB on Linux: each
    # check runs at most one command before reading it.
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return done.returncode, done.stderr, seconds, peak


def write_label_png(path, width, height):
    """A 16-bit greyscale PNG: label 1 everywhere, label 2 on half of a band of rows."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    plain = b"\x00" + struct.pack(">H", 1) * width
    banded = b"\x00" + struct.pack(">H", 1) * (width // 2) + struct.pack(">H", 2) * (width - width // 2)
    deflate = zlib.compressobj(6)
    parts = [deflate.compress(banded if height // 3 <= y < height // 2 else plain) for y in range(height)]
    parts.append(deflate.flush())
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)))
        f.write(chunk(b"IDAT", b"".join(parts)))
        f.write(chunk(b"IEND", b""))


def one_line(stderr):
    lines = [l for l in stderr.splitlines() if l.strip()]
    if len(lines) != 1:
        fail(f"expected one line on stderr, got {len(lines)}: {stderr!r}")
    return lines[0]


def check_label_image(semfuse, scan, out):
    png = os.path.join(scan, "label-filt", "5.png")
    write_label_png(png, 8000, 8000)
    status, stderr, seconds, peak = run([semfuse, "reconstruct", scan, "-o", out, "--semantics", "labels", "--quiet"])
    line = one_line(stderr)
    expected = (f"{png}: 8000x8000 pixels, over the annotation pixel budget of 19200 "
                "(4 x the scan's 80x60 depth image)")
    if expected not in line:
        fail(f"expected '{expected}' in: {line}")
    if status != 1:
        fail(f"exit status {status}, expected 1")
    if peak > 1024 or seconds > 30:
        fail(f"took {peak:.0f} MiB and {seconds:.1f} s (at most 1024 MiB and 30 s)")
    print(f"refused ({os.path.getsize(png)} byte PNG) in {seconds:.1f} s at {peak:.0f} MiB: {line}")


def check_crf(semfuse, folder, out):
    status, stderr, _, _ = run([semfuse, "crf", folder, "-o", out, "--max-memory", "1M", "--quiet"])
    line = one_line(stderr)
    marker = "needs "
    if status != 1 or " vertices needs " not in line or "over the memory budget of 1.0 MiB (--max-memory)" not in line:
        fail(f"exit {status}: {line}")
    needed = float(line[line.index(marker) + len(marker):].split(" ")[0])
    print(f"host part refused: {line}")
    budget = f"{int(needed) + 2}M"
    status, stderr, _, _ = run([semfuse, "crf", folder, "-o", out, "--max-memory", budget, "--quiet"])
    line = one_line(stderr)
    if status != 1 or not line.startswith("semfuse: device memory: buffer '") or \
            "leaves the CRF's device buffers beside the mesh and its host arrays); raise --max-memory" not in line:
        fail(f"--max-memory {budget}: exit {status}: {line}")
    print(f"device part refused at --max-memory {budget}: {line}")


def main():
    if len(sys.argv) != 5 or sys.argv[1] not in ("label-image", "crf"):
        fail("usage: check_memory_budget.py label-image|crf SEMFUSE IN OUT")
    mode, semfuse, source, out = sys.argv[1:]
    (check_label_image if mode == "label-image" else check_crf)(semfuse, source, out)
    print("memory budget ok")


if __name__ == "__main__":
    main()
