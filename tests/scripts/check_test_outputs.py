#!/usr/bin/env python3
"""No two ctest entries that may run at once write one output folder.

  check_test_outputs.py CTEST BUILD_DIR

Reads the suite from `ctest --show-only=json-v1` and takes every absolute
path a command names after `-o`, `--out` or `--output` as the folder it
writes. Two entries may share one only when ctest orders them: one sets up
a fixture the other requires (directly or through other fixtures), one
depends on the other, or both hold one RESOURCE_LOCK. Anything else can run
together under `ctest -j` and meet the folder's lock (host/runtime/
folder_lock.h) or each other's files: the CI run of 0d40f23 failed so, once
in 395 entries. Relative paths are left out (the usage-error entries name
`-o y` and fail before any folder is opened). Prints "test outputs ok" or
each shared folder with its entries.
"""
import collections
import json
import re
import subprocess
import sys

ctest, build_dir = sys.argv[1:3]
listing = subprocess.run([ctest, "--show-only=json-v1"], cwd=build_dir, capture_output=True, text=True, check=True)
tests = json.loads(listing.stdout)["tests"]


def prop(test, name):
    for p in test.get("properties", []):
        if p["name"] == name:
            return p["value"] if isinstance(p["value"], list) else [p["value"]]
    return []


setups = collections.defaultdict(set)  # fixture -> entries that set it up
for t in tests:
    for f in prop(t, "FIXTURES_SETUP"):
        setups[f].add(t["name"])
by_name = {t["name"]: t for t in tests}


def before(name, seen=None):
    """Every entry ctest runs before `name`: its fixtures' setups and its DEPENDS, transitively."""
    seen = set() if seen is None else seen
    t = by_name.get(name)
    if t is None:
        return seen
    direct = set(prop(t, "DEPENDS"))
    for f in prop(t, "FIXTURES_REQUIRED"):
        direct |= setups.get(f, set())
    for d in direct - seen:
        seen.add(d)
        before(d, seen)
    return seen


writers = collections.defaultdict(set)
option = re.compile(r"(?:^|\s)(?:-o|--out|--output)\s+['\"]?(/[^\s'\"]+)")
for t in tests:
    for path in option.findall(" ".join(t.get("command") or [])):
        writers[path.rstrip("/")].add(t["name"])

clashes = []
for path, names in sorted(writers.items()):
    names = sorted(names)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            ordered = a in before(b) or b in before(a)
            locked = set(prop(by_name[a], "RESOURCE_LOCK")) & set(prop(by_name[b], "RESOURCE_LOCK"))
            if not ordered and not locked:
                clashes.append((path, a, b))
for path, a, b in clashes:
    print(f"{path}: written by {a} and {b}, which ctest may run at once")
if clashes:
    sys.exit(1)
print(f"test outputs ok ({len(writers)} folders, {len(tests)} entries)")
