#!/usr/bin/python3
"""Benchmark semfuse against Open3D 0.16's CPU TSDF fusion on this machine.

For each dataset (the real tsdf-fusion-sample from --shared; with
--make-synthetic also a 640x480 analytic sequence generated into --out; any
--scan folders) it runs, one after another and each in its own process:

  semfuse            SEMFUSE reconstruct SCAN -o DIR ... --quiet
  open3d-legacy      open3d_fusion.py --method legacy  (ScalableTSDFVolume)
  open3d-tensor-r8   open3d_fusion.py --method tensor --block-resolution 8
  open3d-tensor-r16  open3d_fusion.py --method tensor --block-resolution 16

with the same parameters, then measures the vertex-to-surface distance between
semfuse's mesh and each Open3D mesh (mesh_distance.py). With --repeat N every
engine runs N times (rounds in the order above) and the table shows the median
of each number over the successful runs.

Numbers in the table come from each engine's own report.json, except "peak
RSS", which this script measures the same way for every engine (the child's
ru_maxrss from wait4), and "wall", the whole process including start-up.
Ratios are Open3D / semfuse: above 1 means semfuse is faster. They are taken
against Open3D's fastest CPU path measured in this run, per metric.

Writes OUT/results.md and OUT/results.json; every run's folder (mesh.ply,
report.json, stdout/stderr) stays under OUT/<dataset>/.

Exit status: 0 all runs succeeded; 1 results written but some run failed
(e.g. semfuse missing); 2 usage error.
"""

import argparse
import datetime
import json
import os
import platform
import shlex
import shutil
import signal
import statistics
import subprocess
import sys
import threading
import time

from machine import cpu_model

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
ENGINES = ("semfuse", "open3d-legacy", "open3d-tensor-r8", "open3d-tensor-r16")
SHORT = {"semfuse": "semfuse", "legacy": "open3d-legacy", "tensor8": "open3d-tensor-r8",
         "tensor16": "open3d-tensor-r16"}


class UserError(Exception):
    """An error caused by the user's input; printed without a traceback."""


# ---------------------------------------------------------------- helpers --

def mem_total_bytes():
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def git_state():
    try:
        rev = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", REPO, "status", "--porcelain"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return f"{rev}{' (uncommitted changes)' if dirty else ''}" if rev else None
    except (OSError, subprocess.SubprocessError):
        return None


def count_frames(scan_dir):
    try:
        return sum(1 for n in os.listdir(scan_dir)
                   if n.startswith("frame-") and n.endswith(".depth.png"))
    except OSError:
        return 0


def check_scan(scan_dir):
    """Return None if scan_dir looks like a scan, else the reason it does not."""
    if not os.path.isdir(scan_dir):
        return f"folder not found: {scan_dir}"
    if not os.path.isfile(os.path.join(scan_dir, "intrinsics.K.txt")):
        return f"no intrinsics.K.txt in {scan_dir}"
    if count_frames(scan_dir) == 0:
        return f"no frame-NNNNNN.depth.png in {scan_dir}"
    return None


def warm_page_cache(scan_dir):
    """Read every file once so no engine pays for a cold disk."""
    for n in sorted(os.listdir(scan_dir)):
        p = os.path.join(scan_dir, n)
        if os.path.isfile(p):
            with open(p, "rb") as f:
                while f.read(1 << 20):
                    pass


def tail(path, n=15):
    try:
        with open(path, errors="replace") as f:
            lines = f.read().splitlines()
        return "\n".join(lines[-n:])
    except OSError:
        return ""


CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def cpu_ticks():
    """(busy seconds, steal seconds) of the whole machine so far, from /proc/stat."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice, counted in user]
    busy = v[0] + v[1] + v[2] + v[5] + v[6] + (v[7] if len(v) > 7 else 0)
    return busy / CLK_TCK, (v[7] if len(v) > 7 else 0) / CLK_TCK


def background_cores(seconds):
    """CPU cores kept busy by other processes over the next `seconds`."""
    a = cpu_ticks()
    t0 = time.perf_counter()
    time.sleep(seconds)
    b = cpu_ticks()
    if a is None or b is None:
        return None
    return max(0.0, (b[0] - a[0]) / (time.perf_counter() - t0))


def wait_for_idle(limit_cores, max_wait_s):
    """Wait (up to max_wait_s) until other processes use less than limit_cores."""
    t_end = time.perf_counter() + max_wait_s
    load = background_cores(0.5)
    waited = False
    while load is not None and load > limit_cores and time.perf_counter() < t_end:
        if not waited:
            print(f"  (machine busy: {load:.2f} cores used by other processes; waiting up to "
                  f"{max_wait_s:g} s)", flush=True)
            waited = True
        load = background_cores(2.0)
    return load


def run_measured(cmd, log_prefix, timeout_s):
    """Run cmd; return (returncode or None on timeout, wall s, child peak RSS bytes, load dict)."""
    with open(log_prefix + ".stdout", "w") as out, open(log_prefix + ".stderr", "w") as err:
        ticks0 = cpu_ticks()
        t0 = time.perf_counter()
        try:
            p = subprocess.Popen(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                 start_new_session=True)
        except OSError as e:
            err.write(f"cannot start {cmd[0]}: {e}\n")
            return -1, 0.0, None, {}
        timed_out = []

        def kill():
            timed_out.append(True)
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except OSError:
                pass

        timer = threading.Timer(timeout_s, kill)
        timer.start()
        try:
            _, status, ru = os.wait4(p.pid, 0)
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        ticks1 = cpu_ticks()
        p.returncode = os.waitstatus_to_exitcode(status)
    load = {"child_cpu_s": ru.ru_utime + ru.ru_stime}
    if ticks0 and ticks1 and wall > 0:
        other = (ticks1[0] - ticks0[0]) - load["child_cpu_s"]
        load.update(background_cores=max(0.0, other / wall), steal_cores=(ticks1[1] - ticks0[1]) / wall,
                    child_cores=load["child_cpu_s"] / wall)
    return (None if timed_out else p.returncode), wall, ru.ru_maxrss * 1024, load


def load_report(out_dir):
    """Return (report dict, None) or (None, reason)."""
    path = os.path.join(out_dir, "report.json")
    if not os.path.isfile(path):
        return None, "wrote no report.json"
    try:
        with open(path) as f:
            r = json.load(f)
    except (OSError, ValueError) as e:
        return None, f"report.json unreadable: {e}"
    try:
        t = r["timings_ms"]
        for v in (t["integrate"]["median"], t["integrate"]["total"], t["mesh"]["total"],
                  t["end_to_end"]["total"], r["frames"]["total"]):
            float(v)
    except (KeyError, TypeError, ValueError) as e:
        return None, f"report.json lacks a required field ({e!r})"
    if not os.path.isfile(os.path.join(out_dir, "mesh.ply")):
        return None, "wrote no mesh.ply"
    return r, None


def median_or_none(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


# ------------------------------------------------------------- the runs --

def engine_command(engine, a, scan, out_dir):
    p = [f"--voxel-size={a.voxel_size:g}", f"--trunc-voxels={a.trunc_voxels:g}",
         f"--depth-min={a.depth_min:g}", f"--depth-max={a.depth_max:g}"]
    if engine == "semfuse":
        return [a.semfuse, "reconstruct", scan, "-o", out_dir,
                "--voxel-size", f"{a.voxel_size:g}", "--trunc-voxels", f"{a.trunc_voxels:g}",
                "--depth-min", f"{a.depth_min:g}", "--depth-max", f"{a.depth_max:g}",
                "--max-weight", f"{a.max_weight:g}", "--quiet",
                # Decode in turn with fusion, as the Open3D scripts do, so the
                # per-stage times of both sides are taken alike.
                "--decode-threads", "0"]
    script = os.path.join(HERE, "open3d_fusion.py")
    if engine == "open3d-legacy":
        m = ["--method", "legacy"]
    else:
        m = ["--method", "tensor", "--block-resolution", engine.rsplit("-r", 1)[1]]
    return [a.python, script] + m + ["--scan", scan, "--out", out_dir] + p


def run_engine(engine, a, scan, out_dir, semfuse_problem):
    rec = {"engine": engine, "out_dir": out_dir}
    if engine == "semfuse" and semfuse_problem:
        rec.update(ok=False, error=semfuse_problem)
        return rec
    if os.path.isdir(out_dir):
        shutil.rmtree(out_dir)
    os.makedirs(out_dir)
    cmd = engine_command(engine, a, scan, out_dir)
    rec["command"] = shlex.join(cmd)
    if a.idle_wait > 0:
        rec["background_cores_before"] = wait_for_idle(a.idle_limit, a.idle_wait)
    rc, wall, rss, load = run_measured(cmd, os.path.join(out_dir, "run"), a.timeout)
    rec.update(returncode=rc, wall_s=wall, peak_rss_bytes_wait4=rss, load=load)
    if rc is None:
        rec.update(ok=False, error=f"timed out after {a.timeout:g} s")
        return rec
    if rc != 0:
        msg = tail(os.path.join(out_dir, "run.stderr"), 6) or tail(os.path.join(out_dir, "run.stdout"), 6)
        how = f"killed by signal {-rc}" if rc < 0 else f"exited with status {rc}"
        rec.update(ok=False, error=f"{how}" + (f": {msg}" if msg else ""))
        return rec
    report, why = load_report(out_dir)
    if report is None:
        rec.update(ok=False, error=f"exited 0 but {why}")
        return rec
    rec.update(ok=True, report=report)
    return rec


def summarize(records, idle_limit):
    """Median over the successful repeats of one engine on one dataset.

    Runs during which other processes kept more than idle_limit cores busy are
    left out when at least one quiet run exists.
    """
    ok_all = [r for r in records if r["ok"]]
    if not ok_all:
        return {"ok": False, "errors": sorted({r["error"] for r in records})}
    quiet = [r for r in ok_all if (r.get("load", {}).get("background_cores") or 0.0) <= idle_limit]
    ok = quiet or ok_all

    per_run = {}

    def med(f, key=None):
        """Median of f(run) over the runs used; key: also keep the per-run values."""
        vals = []
        for r in ok:
            try:
                v = f(r)
            except (KeyError, TypeError, ZeroDivisionError):
                v = None
            vals.append(None if v is None else float(v))
        if key:
            per_run[key] = vals
        return median_or_none(vals)

    def rep(r, *path):
        v = r["report"]
        for k in path:
            v = v[k]
        return v

    def opt(r, *path):
        try:
            return rep(r, *path)
        except (KeyError, TypeError):
            return None

    def per_mib(path):
        return lambda r: rep(r, *path) / 2 ** 20

    first = ok[0]
    s = {
        "ok": True, "runs": len(ok), "quiet_runs": len(quiet), "successful_runs": len(ok_all),
        "failed_runs": len(records) - len(ok_all),
        "frames_total": int(rep(first, "frames", "total")),
        "frames_integrated": opt(first, "frames", "integrated"),
        "integrate_median_ms": med(lambda r: rep(r, "timings_ms", "integrate", "median"), "integrate_median_ms"),
        "integrate_total_ms": med(lambda r: rep(r, "timings_ms", "integrate", "total"), "integrate_total_ms"),
        "decode_median_ms": med(lambda r: rep(r, "timings_ms", "decode", "median")),
        "mesh_ms": med(lambda r: rep(r, "timings_ms", "mesh", "total"), "mesh_ms"),
        "write_ms": med(lambda r: rep(r, "timings_ms", "write", "total")),
        "end_to_end_ms": med(lambda r: rep(r, "timings_ms", "end_to_end", "total"), "end_to_end_ms"),
        "fps": med(lambda r: rep(r, "frames", "total") / (rep(r, "timings_ms", "end_to_end", "total") / 1e3)),
        "peak_rss_mib": med(lambda r: r["peak_rss_bytes_wait4"] / 2 ** 20, "peak_rss_mib"),
        "reported_peak_host_mib": med(per_mib(("memory", "peak_host_bytes"))),
        "reported_peak_device_mib": med(per_mib(("memory", "peak_device_bytes"))),
        "rss_after_import_mib": med(per_mib(("memory", "host_bytes_after_import"))),
        "wall_s": med(lambda r: r["wall_s"]),
        "background_cores_max": max((r["load"].get("background_cores") or 0.0) for r in ok),
        "vertices": opt(first, "mesh", "vertices"),
        "triangles": opt(first, "mesh", "triangles"),
        "device": opt(first, "device"),
        "threads": opt(first, "open3d", "threads", "observed_max"),
        "mesh_path": os.path.join(first["out_dir"], "mesh.ply"),
        "per_run": per_run,
    }
    return s


def distance(a, mesh_a, mesh_b):
    cmd = [a.python, os.path.join(HERE, "mesh_distance.py"), mesh_a, mesh_b,
           "--voxel-size", f"{a.voxel_size:g}", "--json", "-"]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
    except subprocess.TimeoutExpired:
        return {"ok": False, "error": "mesh_distance timed out"}
    if p.returncode != 0:
        return {"ok": False, "error": (p.stderr.strip().splitlines() or ["failed"])[-1]}
    try:
        d = json.loads(p.stdout)
    except ValueError:
        return {"ok": False, "error": "mesh_distance printed no JSON"}
    d["ok"] = True
    return d


# --------------------------------------------------------------- output --

def fnum(x, fmt="{:.2f}"):
    return "n/a" if x is None else fmt.format(x)


def ratio(o3d_value, semfuse_value):
    if o3d_value is None or not semfuse_value:
        return None
    return o3d_value / semfuse_value


def round_ratios(ds):
    """Per round, Open3D's fastest path / semfuse, each from that round's runs.

    Each round runs every engine once, back to back, so a round's ratio is
    measured under one machine speed; on a shared VM the speed drifts between
    rounds (the same binary's medians move by up to 45%), which the ratio of
    medians over all rounds does not cancel. Rounds where semfuse or every
    Open3D engine failed are left out.
    """
    runs = ds.get("runs", {})
    out = {"integrate": [], "mesh": []}
    for i, s in enumerate(runs.get("semfuse", [])):
        if not s.get("ok"):
            continue
        st = s["report"]["timings_ms"]
        o3d = [runs[e][i]["report"]["timings_ms"] for e in ENGINES[1:]
               if e in runs and i < len(runs[e]) and runs[e][i].get("ok")]
        if not o3d:
            continue
        out["integrate"].append(min(float(t["integrate"]["median"]) for t in o3d) / float(st["integrate"]["median"]))
        out["mesh"].append(min(float(t["mesh"]["total"]) for t in o3d) / float(st["mesh"]["total"]))
    return out


def dataset_markdown(ds, a):
    L = [f"### {ds['name']}", ""]
    L.append(f"`{ds['path']}`: {ds['frames']} frames"
             + (f", {ds['size']}" if ds.get("size") else "") + ".")
    for n in ds.get("notes", []):
        L.append(f"- {n}")
    if not ds.get("summary"):
        return L + [""]
    S = ds["summary"]
    sf = S.get("semfuse", {"ok": False})
    o3d_ok = {e: s for e, s in S.items() if e != "semfuse" and s["ok"]}
    L.append("")
    hdr = ["engine", "runs used", "frames", "integrate ms/frame (median)", "integrate total ms", "mesh ms",
           "end-to-end fps", "peak RSS MiB", "decode ms/frame", "wall s", "other load (cores)",
           "Open3D/semfuse integrate", "Open3D/semfuse mesh",
           "distance to semfuse, voxels (mean / mean within 5)", "vertices"]
    L.append("| " + " | ".join(hdr) + " |")
    L.append("|" + "|".join(["---"] + ["---:"] * (len(hdr) - 2) + ["---:"]) + "|")
    for e in ENGINES:
        if e not in S:
            continue
        s = S[e]
        if not s["ok"]:
            L.append(f"| {e} | FAILED: {'; '.join(s['errors'])[:300].replace('|', '/').replace(chr(10), ' ')} "
                     + "| " * (len(hdr) - 2) + "|")
            continue
        if e == "semfuse":
            ri = rm = "1 (reference)"
            dist = "—"
        else:
            ri = fnum(ratio(s["integrate_median_ms"], sf.get("integrate_median_ms")) if sf["ok"] else None)
            rm = fnum(ratio(s["mesh_ms"], sf.get("mesh_ms")) if sf["ok"] else None)
            d = ds.get("distances", {}).get(e, {}).get("vs_semfuse")
            if d and d.get("ok"):
                dist = (f"{d['symmetric']['mean_voxels']:.3f} / "
                        f"{fnum(d['symmetric']['mean_within_voxels'], '{:.3f}')}")
            else:
                dist = "n/a" + (f" ({d['error']})" if d and d.get("error") else "")
            if not sf["ok"]:
                ri = rm = "n/a (semfuse failed)"
        frames = f"{s['frames_integrated']}/{s['frames_total']}" if s.get("frames_integrated") is not None \
            else str(s["frames_total"])
        used = f"{s['runs']}/{s['successful_runs']}" + ("" if s["quiet_runs"] else " (none quiet)")
        L.append("| " + " | ".join([
            e, used, frames, fnum(s["integrate_median_ms"]), fnum(s["integrate_total_ms"], "{:.1f}"),
            fnum(s["mesh_ms"], "{:.1f}"), fnum(s["fps"], "{:.1f}"), fnum(s["peak_rss_mib"], "{:.1f}"),
            fnum(s["decode_median_ms"]), fnum(s["wall_s"]), fnum(s["background_cores_max"]),
            ri, rm, dist, str(s["vertices"])]) + " |")
    L.append("")
    for e in ENGINES:
        if e in S and S[e]["ok"] and S[e]["frames_total"] != ds["frames"]:
            L.append(f"**Note: {e} reports {S[e]['frames_total']} frames, the scan has {ds['frames']}.**")
            L.append("")
    busy = [s["background_cores_max"] for s in S.values() if s["ok"]]
    if busy and max(busy) > a.idle_limit:
        L.append(f"**Warning: other processes kept up to {max(busy):.2f} of {os.cpu_count()} cores busy "
                 "during these runs; the timings are not reliable (Open3D's OpenMP loops slow down by "
                 "large factors when a core is taken). Rerun on a quiet machine.**")
        L.append("")
    if o3d_ok:
        fi = min(o3d_ok, key=lambda e: o3d_ok[e]["integrate_median_ms"])
        fm = min(o3d_ok, key=lambda e: o3d_ok[e]["mesh_ms"])
        if sf["ok"]:
            L.append(f"**Open3D / semfuse against Open3D's fastest CPU path:** integration "
                     f"{fnum(ratio(o3d_ok[fi]['integrate_median_ms'], sf['integrate_median_ms']))}x "
                     f"({fi}, {o3d_ok[fi]['integrate_median_ms']:.2f} vs {sf['integrate_median_ms']:.2f} ms/frame "
                     f"median; totals {o3d_ok[fi]['integrate_total_ms']:.1f} vs {sf['integrate_total_ms']:.1f} ms), "
                     f"meshing {fnum(ratio(o3d_ok[fm]['mesh_ms'], sf['mesh_ms']))}x "
                     f"({fm}, {o3d_ok[fm]['mesh_ms']:.1f} vs {sf['mesh_ms']:.1f} ms). "
                     "Above 1 = semfuse faster.")
            rr = round_ratios(ds)
            if rr["integrate"]:
                per = lambda xs: ", ".join(f"{x:.2f}x" for x in xs)
                L.append(f"Per round (every engine once, back to back; Open3D's fastest in that round / "
                         f"semfuse): integration {per(rr['integrate'])} (median "
                         f"{median_or_none(rr['integrate']):.2f}x), meshing {per(rr['mesh'])} (median "
                         f"{median_or_none(rr['mesh']):.2f}x).")
            dev = sf.get("reported_peak_device_mib")
            L.append(f"semfuse reports peak host {fnum(sf.get('reported_peak_host_mib'), '{:.1f}')} MiB, "
                     f"peak device {fnum(dev, '{:.1f}')} MiB; device: {sf.get('device')}.")
        else:
            L.append(f"**semfuse failed, no ratios.** Fastest Open3D CPU path: integration {fi} "
                     f"({o3d_ok[fi]['integrate_median_ms']:.2f} ms/frame median), meshing {fm} "
                     f"({o3d_ok[fm]['mesh_ms']:.1f} ms).")
        base = [f"{e} {o3d_ok[e]['rss_after_import_mib']:.0f}" for e in ENGINES
                if e in o3d_ok and o3d_ok[e].get("rss_after_import_mib")]
        if base:
            L.append("Open3D's peak RSS includes the Python + Open3D import; RSS right after the import (MiB): "
                     + ", ".join(base) + ".")
        vs_legacy = []
        for e in ENGINES[2:]:
            d = ds.get("distances", {}).get(e, {}).get("vs_legacy")
            if d and d.get("ok"):
                vs_legacy.append(f"{e} {d['symmetric']['mean_voxels']:.3f}")
        if vs_legacy:
            L.append("Distance of the tensor meshes to open3d-legacy's (voxels, symmetric mean): "
                     + ", ".join(vs_legacy) + ".")
    L.append("")
    return L


def write_results(results, a):
    L = ["# semfuse vs Open3D TSDF fusion", ""]
    L.append(f"Command: `{results['command']}` (in `{results['cwd']}`)")
    m = results["machine"]
    L.append(f"Machine: nproc {m['nproc']} (os.cpu_count {m['cpu_count']}), CPU {m['cpu_model']}, "
             f"{fnum(m['mem_total_gib'], '{:.1f}')} GiB RAM, Linux {m['kernel']}, "
             f"load average before {m['loadavg_before']}; "
             f"semfuse device: {m.get('semfuse_device') or 'n/a (semfuse produced no report)'}; "
             f"Open3D {m.get('open3d_version') or 'n/a'}, threads observed {m.get('open3d_threads') or 'n/a'}.")
    L.append(f"Date {results['date']}, project {results.get('git') or 'n/a'}.")
    p = results["parameters"]
    L.append(f"Parameters (all engines): voxel {p['voxel_size']:g} m, truncation {p['trunc_voxels']:g} voxels, "
             f"depth {p['depth_min']:g}..{p['depth_max']:g} m, semfuse --max-weight {p['max_weight']:g} "
             f"(Open3D does not clamp weights); {a.repeat} run(s) per engine; the median over the runs "
             f"during which other processes used at most {a.idle_limit:g} cores (all runs if none was "
             "that quiet) is shown.")
    if results.get("semfuse_status"):
        L.append(f"**semfuse: {results['semfuse_status']}**")
    L.append("")
    for ds in results["datasets"]:
        L += dataset_markdown(ds, a)
    L += ["Notes:",
          "- integrate = per-frame fusion only (Open3D: the integration calls; semfuse: upload + allocate + "
          "integrate); mesh = marching cubes (open3d-legacy includes compute_vertex_normals, which its "
          "extraction lacks); fps = frames / end_to_end, which runs from the first frame read to the mesh "
          "written and includes image decoding.",
          "- peak RSS: the child's ru_maxrss, measured by this script the same way for every engine; "
          "wall: whole process including start-up (Python + Open3D import, Vulkan init, and the "
          "tensor runs' untimed hash-map sizing pass); other load: CPU cores used by other processes "
          "during the run (/proc/stat busy time minus the run's own CPU time, worst run).",
          "- distance: vertex-to-surface both ways, symmetric = (A->B + B->A)/2; the first number is the "
          "plain mean (inflated by parts one mesh has and the other lacks), the second the mean over "
          "vertices within 5 voxels (see tools/bench/mesh_distance.py).",
          "- Open3D tensor: extract_triangle_mesh weight_threshold 0 (every observed voxel, like legacy; "
          "Open3D's default is 3); hash map sized exactly in an untimed pre-pass (works around an "
          "Open3D 0.16 abort, see SLOT0_WORKAROUND in open3d_fusion.py).", ""]
    md = "\n".join(L)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "results.md"), "w") as f:
        f.write(md)
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(results, f, indent=2, default=str)
        f.write("\n")
    return md


# ----------------------------------------------------------------- main --

def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Benchmark `semfuse reconstruct` against Open3D 0.16 TSDF fusion (legacy "
                    "ScalableTSDFVolume, tensor VoxelBlockGrid with block resolution 8 and 16) on the "
                    "same machine, one process per run, and write OUT/results.md and OUT/results.json.",
        epilog="Example: /usr/bin/python3 tools/bench/bench_fusion.py --semfuse build/semfuse "
               "--shared ../shared --make-synthetic --repeat 3")
    p.add_argument("--semfuse", default="build/semfuse", help="semfuse binary (default build/semfuse)")
    p.add_argument("--shared", default=os.path.join(os.path.dirname(REPO), "shared"),
                   help="shared folder holding data/tsdf-fusion-sample (default ../shared of the repo)")
    p.add_argument("--make-synthetic", action="store_true",
                   help="generate a 640x480 analytic sequence into OUT with "
                        "semfuse-make-analytic-scan and benchmark it too")
    p.add_argument("--make-analytic-scan", metavar="PATH",
                   help="the generator (default: semfuse-make-analytic-scan beside --semfuse)")
    p.add_argument("--frames", type=int, default=300, help="frames of the synthetic sequence (default 300)")
    p.add_argument("--scan", action="append", default=[], metavar="DIR",
                   help="benchmark this scan folder as well (repeatable)")
    p.add_argument("--no-real", action="store_true", help="skip the real tsdf-fusion-sample")
    p.add_argument("--repeat", type=int, default=1, help="runs per engine and dataset (default 1)")
    p.add_argument("--engines", default="semfuse,legacy,tensor8,tensor16",
                   help="comma-separated subset of semfuse,legacy,tensor8,tensor16 (default all)")
    p.add_argument("--out", default="out/bench", help="output folder (default out/bench)")
    p.add_argument("--python", default="/usr/bin/python3",
                   help="interpreter with Open3D for the Open3D runs (default /usr/bin/python3)")
    p.add_argument("--timeout", type=float, default=1800, help="seconds allowed per run (default 1800)")
    p.add_argument("--idle-limit", type=float, default=0.15,
                   help="before each run, wait until other processes use fewer CPU cores than this "
                        "(default 0.15); Open3D's OpenMP timings collapse when a core is taken")
    p.add_argument("--idle-wait", type=float, default=120,
                   help="seconds to wait for that before running anyway (default 120; 0 = no check)")
    p.add_argument("--voxel-size", type=float, default=0.02)
    p.add_argument("--trunc-voxels", type=float, default=4.0)
    p.add_argument("--depth-min", type=float, default=0.1)
    p.add_argument("--depth-max", type=float, default=4.0)
    p.add_argument("--max-weight", type=float, default=65535.0,
                   help="semfuse only (default 65535, its largest: far above any weight these runs reach, like Open3D's unclamped weights)")
    a = p.parse_args(argv)
    if a.repeat < 1:
        p.error("--repeat must be >= 1")
    if a.frames < 1:
        p.error("--frames must be >= 1")
    if a.timeout <= 0:
        p.error("--timeout must be positive")
    engines = []
    for e in a.engines.split(","):
        e = e.strip()
        if e not in SHORT:
            p.error(f"--engines: unknown engine {e!r} (choose from {', '.join(SHORT)})")
        engines.append(SHORT[e])
    a.engines = [e for e in ENGINES if e in engines]
    return a


def prepare_datasets(a, notes):
    datasets = []
    if not a.no_real:
        real = os.path.join(a.shared, "data", "tsdf-fusion-sample")
        why = check_scan(real)
        if why:
            notes.append(f"real dataset skipped: {why}")
            print(f"bench_fusion: warning: real dataset skipped: {why}", file=sys.stderr)
        else:
            datasets.append({"name": "tsdf-fusion-sample (real, 640x480)", "path": os.path.abspath(real)})
    if a.make_synthetic:
        tool = a.make_analytic_scan or os.path.join(os.path.dirname(a.semfuse) or ".",
                                                    "semfuse-make-analytic-scan")
        syn = os.path.join(a.out, f"synthetic-640x480-{a.frames}f")
        name = f"analytic synthetic ({a.frames} frames, 640x480, noise 1, seed 1)"
        if not (os.path.isfile(tool) and os.access(tool, os.X_OK)):
            notes.append(f"synthetic dataset skipped: generator {tool} not found or not executable")
            print(f"bench_fusion: warning: synthetic dataset skipped: {tool} not found", file=sys.stderr)
        else:
            if os.path.isdir(syn):
                shutil.rmtree(syn)
            os.makedirs(os.path.dirname(syn) or ".", exist_ok=True)
            cmd = [tool, "--out", syn, "--frames", str(a.frames), "--size", "640x480",
                   "--noise", "1", "--seed", "1"]
            print(f"generating: {shlex.join(cmd)}", flush=True)
            try:
                p = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
                rc, err = p.returncode, (p.stderr or p.stdout).strip()
            except subprocess.TimeoutExpired:
                rc, err = None, "timed out"
            except OSError as e:
                rc, err = None, str(e)
            why = check_scan(syn) if rc == 0 else f"generator failed ({rc}): {err[-400:]}"
            if why:
                notes.append(f"synthetic dataset skipped: {why}")
                print(f"bench_fusion: warning: synthetic dataset skipped: {why}", file=sys.stderr)
            else:
                ds = {"name": name, "path": os.path.abspath(syn), "generator": shlex.join(cmd)}
                n = count_frames(syn)
                if n < a.frames:
                    ds["notes"] = [f"generator wrote {n} frames, fewer than the {a.frames} asked for"]
                datasets.append(ds)
    for s in a.scan:
        why = check_scan(s)
        if why:
            raise UserError(f"--scan {s}: {why}")
        datasets.append({"name": os.path.basename(os.path.normpath(s)), "path": os.path.abspath(s)})
    return datasets


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return run(a)
    except UserError as e:
        print(f"bench_fusion: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bench_fusion: interrupted", file=sys.stderr)
        return 130


def run(a):
    if not (os.path.isfile(a.python) and os.access(a.python, os.X_OK)):
        raise UserError(f"--python {a.python} not found (Open3D runs need Debian's /usr/bin/python3)")
    probe = subprocess.run([a.python, "-c", "import open3d, numpy; print(open3d.__version__)"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        raise UserError(f"{a.python} cannot import open3d/numpy; install python3-open3d python3-numpy")
    try:
        os.makedirs(a.out, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot create --out {a.out}: {e}")

    semfuse_problem = None
    if "semfuse" in a.engines and not (os.path.isfile(a.semfuse) and os.access(a.semfuse, os.X_OK)):
        semfuse_problem = f"binary {a.semfuse} not found or not executable"

    notes = []
    datasets = prepare_datasets(a, notes)
    if not datasets:
        raise UserError("no dataset to benchmark: " + "; ".join(notes))

    argv_cmd = shlex.join([sys.executable] + sys.argv)
    results = {
        "command": argv_cmd, "cwd": os.getcwd(),
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "git": git_state(),
        "machine": {"nproc": len(os.sched_getaffinity(0)), "cpu_count": os.cpu_count(),
                    "cpu_model": cpu_model(), "kernel": platform.release(),
                    "mem_total_gib": (mem_total_bytes() or 0) / 2 ** 30 or None,
                    "loadavg_before": " ".join(f"{x:.2f}" for x in os.getloadavg()),
                    "open3d_version": probe.stdout.strip()},
        "parameters": {"voxel_size": a.voxel_size, "trunc_voxels": a.trunc_voxels,
                       "depth_min": a.depth_min, "depth_max": a.depth_max, "max_weight": a.max_weight,
                       "repeat": a.repeat, "engines": a.engines},
        "notes": notes, "datasets": [],
    }
    any_failed = False
    for ds in datasets:
        ds["frames"] = count_frames(ds["path"])
        ds.setdefault("notes", [])
        ds_dir = os.path.join(a.out, "".join(c if c.isalnum() or c in "-_." else "_"
                                             for c in os.path.basename(ds["path"])))
        print(f"\n== {ds['name']}: {ds['path']} ({ds['frames']} frames)", flush=True)
        warm_page_cache(ds["path"])
        runs = {e: [] for e in a.engines}
        for r in range(a.repeat):
            for e in a.engines:
                out_dir = os.path.join(ds_dir, f"{e}-run{r + 1}")
                rec = run_engine(e, a, ds["path"], out_dir, semfuse_problem)
                runs[e].append(rec)
                if rec["ok"]:
                    t = rec["report"]["timings_ms"]
                    print(f"  {e:18} run {r + 1}: integrate median {float(t['integrate']['median']):8.2f} ms, "
                          f"mesh {float(t['mesh']['total']):8.1f} ms, end-to-end "
                          f"{float(t['end_to_end']['total']):9.1f} ms, wall {rec['wall_s']:6.2f} s, other load "
                          f"{rec['load'].get('background_cores', float('nan')):.2f} cores", flush=True)
                else:
                    any_failed = True
                    print(f"  {e:18} run {r + 1}: FAILED: {rec['error']}", flush=True)
        ds["runs"] = runs
        ds["summary"] = {e: summarize(runs[e], a.idle_limit) for e in a.engines}
        S = ds["summary"]
        if S.get("open3d-legacy", {}).get("ok") and not results["machine"].get("open3d_threads"):
            results["machine"]["open3d_threads"] = S["open3d-legacy"].get("threads")
        for e in a.engines:
            if S[e].get("ok") and S[e].get("threads") and not results["machine"].get("open3d_threads"):
                results["machine"]["open3d_threads"] = S[e]["threads"]
        if S.get("semfuse", {}).get("ok") and not results["machine"].get("semfuse_device"):
            results["machine"]["semfuse_device"] = S["semfuse"].get("device")
        dists = {}
        for e in a.engines:
            if e == "semfuse" or not S[e]["ok"]:
                continue
            dists[e] = {}
            if S.get("semfuse", {}).get("ok"):
                dists[e]["vs_semfuse"] = distance(a, S["semfuse"]["mesh_path"], S[e]["mesh_path"])
            if e != "open3d-legacy" and S.get("open3d-legacy", {}).get("ok"):
                dists[e]["vs_legacy"] = distance(a, S["open3d-legacy"]["mesh_path"], S[e]["mesh_path"])
        ds["distances"] = dists
        results["datasets"].append(ds)

    if "semfuse" in a.engines:
        fails = [ds["summary"]["semfuse"] for ds in results["datasets"] if not ds["summary"]["semfuse"]["ok"]]
        if fails:
            errs = sorted({e for f in fails for e in f["errors"]})
            results["semfuse_status"] = f"FAILED on {len(fails)} of {len(results['datasets'])} dataset(s): " \
                                        + "; ".join(errs)
    results["machine"]["loadavg_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    md = write_results(results, a)
    print()
    print(md)
    print(f"wrote {os.path.join(a.out, 'results.md')} and {os.path.join(a.out, 'results.json')}")
    return 1 if any_failed else 0


if __name__ == "__main__":
    sys.exit(main())
