#!/usr/bin/env python3
"""glyphcast's two engines and an Embree CPU ray caster on the same spheres and orbit, one after
the other in one run (docs/BENCHMARKS.md, "The CPU renderer side by side"):

  tests/benchmarks/side_by_side.py [--build build] [--atoms 4500000] [--frames 10] [--size 1024]
                                   [--runs 3] [--positions float|16bit] [--work DIR] [--no-embree]
                                   [--data SPEC] [--json out.json]

The data: a jittered fcc crystal of --atoms spheres, lattice constant 1, touching spheres
(radius 1 / (2 sqrt 2)), the same generator as the ParaView comparison's, written as float32
positions (for the peer) and MMPLD (for glyphcast); or --data SPEC, any glyphcast data spec
(synthetic:crack?n=100000000), for glyphcast alone. The camera: the box's centre from direction
(1, 0.75, 0.55), framed at fov 30, orbiting about +z one degree a frame.

Each run measures, for each renderer: the orbit's median frame (frames 1.. of --frames; the
first warms up), a held camera's median frame (4 frames), the time from start to the first
frame written (load, grid, upload or tree, first frame), and the peak resident memory of the
held-camera process. The peer (tests/benchmarks/peers/embree_spheres.cpp, built here against
Debian's libembree-dev) casts one ray at a time and in packets of 16. Medians over --runs, and
the ratios the issue asks for, printed as a markdown table.
"""

import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
RADIUS = 0.353553


def fcc(n, path_f32, path_mmpld):
    import numpy as np
    m = int(math.ceil((n / 4.0) ** (1 / 3)))
    while 4 * m ** 3 < n:
        m += 1
    base = np.array([[0, 0, 0], [.5, .5, 0], [.5, 0, .5], [0, .5, .5]], dtype=np.float32)
    g = np.arange(m, dtype=np.float32)
    cells = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pts = (cells[:, None, :] + base[None, :, :]).reshape(-1, 3)[:n]
    del cells
    pts += np.random.default_rng(1).normal(0.0, 0.05, pts.shape).astype(np.float32)
    pts = np.ascontiguousarray(pts, dtype=np.float32)
    pts.tofile(path_f32)
    lo, hi = pts.min(0), pts.max(0)
    # MMPLD 1.0, one frame of one list: float x, y, z, a global radius and colour.
    with open(path_mmpld, "wb") as f:
        header = b"MMPLD\0" + (100).to_bytes(2, "little") + (1).to_bytes(4, "little")
        box = np.concatenate([lo, hi]).astype("<f4").tobytes()
        header += box + box
        body_start = len(header) + 16
        body = (1).to_bytes(4, "little") + bytes([1, 0]) + np.float32(RADIUS).tobytes() + bytes([200, 120, 60, 255]) + int(n).to_bytes(8, "little")
        f.write(header + body_start.to_bytes(8, "little") + (body_start + len(body) + pts.nbytes).to_bytes(8, "little"))
        f.write(body)
        f.write(pts.tobytes())
    return lo.astype(float), hi.astype(float)


def camera(lo, hi):
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    r = 0.5 * math.sqrt(sum((b - a) ** 2 for a, b in zip(lo, hi)))
    d = [1.0, 0.75, 0.55]
    norm = math.sqrt(sum(x * x for x in d))
    eye = [ci + r / math.sin(math.radians(15)) * di / norm for ci, di in zip(c, d)]
    return eye, c


def run(cmd, env=None):
    """Runs cmd; returns (stdout, wall seconds). Peak memory is each program's own (VmHWM): a
    child's ru_maxrss would keep this process's, which holds the data, from before the exec."""
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout}")
    return p.stdout, time.monotonic() - t0


def number(pattern, text):
    m = re.search(pattern, text)
    if not m:
        sys.exit(f"no match for {pattern!r} in:\n{text}")
    return float(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--atoms", type=int, default=4500000)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--positions", default="float", choices=["float", "16bit"])
    ap.add_argument("--data", help="a glyphcast data spec instead of the fcc crystal (no peer then)")
    ap.add_argument("--renderers", default="gl,cpu")
    ap.add_argument("--no-embree", action="store_true")
    ap.add_argument("--work")
    ap.add_argument("--json")
    a = ap.parse_args()
    render = os.path.join(os.path.abspath(a.build), "server", "glyphcast-render")
    work = a.work or tempfile.mkdtemp(prefix="glyphcast-sbs-")
    os.makedirs(work, exist_ok=True)
    os.chdir(work)
    print(f"working in {work}", flush=True)

    if a.data:
        data, embree = a.data, False
        orbit = {"orbit": {"axis": [0, 1, 0], "degrees": a.frames, "duration": a.frames, "fov": 30}}
        still = ["--view", "iso"]
    else:
        t0 = time.monotonic()
        lo, hi = fcc(a.atoms, "fcc.f32", "fcc.mmpld")
        print(f"{a.atoms} fcc spheres written in {time.monotonic() - t0:.1f} s", flush=True)
        eye, target = camera(lo, hi)
        data = "fcc.mmpld"
        orbit = {"orbit": {"target": target, "eye": eye, "axis": [0, 0, 1], "degrees": a.frames, "duration": a.frames, "fov": 30}}
        json.dump({"eye": eye, "target": target, "up": [0, 0, 1], "fov": 30}, open("still.json", "w"))
        still = ["--camera", "@still.json"]
        embree = not a.no_embree and os.path.exists("/usr/include/embree3/rtcore.h") and shutil.which("g++")
        if embree:
            subprocess.run(["g++", "-O3", "-march=native", "-std=c++17", os.path.join(HERE, "peers", "embree_spheres.cpp"), "-lembree3", "-lpthread",
                            "-o", "embree_spheres"], check=True)
    json.dump(orbit, open("orbit.json", "w"))
    os.makedirs("frames", exist_ok=True)
    size = f"{a.size}x{a.size}"
    renderers = a.renderers.split(",")
    results = {}

    def add(name, key, value):
        results.setdefault(name, {}).setdefault(key, []).append(value)

    for r in range(a.runs):
        if embree:
            args = ["./embree_spheres", "fcc.f32", str(RADIUS), *map(str, eye), *map(str, target), "30", str(a.size), str(a.frames + 1), "1"]
            for packets in ("0", "1"):
                name = "embree, packets of 16" if packets == "1" else "embree, one ray at a time"
                out, wall = run(args, env=dict(os.environ, EMBREE_PACKETS=packets))
                add(name, "orbit_ms", number(r"median of frames [0-9.]+: ([0-9.]+) ms", out))
                add(name, "build_ms", number(r"BVH build ([0-9.]+) ms", out))
                add(name, "peak_rss_mb", number(r"peak resident ([0-9.]+) MB", out))
        for engine in renderers:
            name = f"glyphcast {engine}"
            common = [render, "--data", data, "--size", size, "--renderer", engine, "--positions", a.positions]
            out, wall = run(common + ["--path", "orbit.json", "--fps", "1", "--out", f"frames/{engine}%05d.png"])
            add(name, "orbit_ms", number(r"per frame \(median\) render and readback ([0-9.]+) ms", out))
            out, wall = run(common + still + ["--frames", "4", "--out", f"still-{engine}.png"])
            add(name, "still_ms", number(r"median of frames 2-4: ([0-9.]+) ms", out))
            add(name, "peak_rss_mb", number(r"peak resident ([0-9.]+) MB", out))
            out, wall = run(common + still + ["--frames", "1", "--out", f"first-{engine}.png"])
            load = number(r"time +load ([0-9.]+) ms", out)
            ready = number(r"grid and upload ([0-9.]+) ms", out)
            first = number(r"frame ([0-9.]+) ms, readback", out)
            add(name, "load_ms", load)
            add(name, "scene_ms", ready)
            add(name, "first_frame_ms", first)
            add(name, "to_first_frame_ms", load + ready + first)
            if engine == "cpu":
                add(name, "grid_ms", number(r"grid \S+ built in ([0-9.]+) ms", out))
                add(name, "tree_ms", number(r"tree [0-9.]+ B/particle built in ([0-9.]+) ms", out))
                add(name, "tree_bytes_per_particle", number(r"tree ([0-9.]+) B/particle", out))
            else:
                add(name, "grid_ms", number(r"built \(and uploaded\) in ([0-9.]+) ms", out))
        print(f"run {r + 1} of {a.runs} done", flush=True)

    med = {n: {k: statistics.median(v) for k, v in d.items()} for n, d in results.items()}
    print(f"\n{a.atoms if not a.data else a.data}, {size}, positions {a.positions}, medians of {a.runs} runs, one machine, one run of each in turn\n")
    print("| renderer | orbit ms | held ms | scene ready ms (grid, upload or tree) | start to first frame ms | peak RSS MB |")
    print("|---|---|---|---|---|---|")
    for n, m in med.items():
        print(f"| {n} | {m['orbit_ms']:.1f} | {m.get('still_ms', float('nan')):.1f} | {m.get('scene_ms', m.get('build_ms', float('nan'))):.0f} | "
              f"{m.get('to_first_frame_ms', float('nan')):.0f} | {m['peak_rss_mb']:.0f} |")
    if "glyphcast cpu" in med:
        c = med["glyphcast cpu"]
        print(f"\ncpu: tree {c['tree_bytes_per_particle']:.2f} B/particle built in {c['tree_ms']:.0f} ms, the grid in {c['grid_ms']:.0f} ms "
              f"({c['tree_ms'] / c['grid_ms']:.2f}x the grid's time)")
    if "glyphcast gl" in med and "glyphcast cpu" in med:
        g, c = med["glyphcast gl"], med["glyphcast cpu"]
        print(f"\ncpu against gl: orbit {g['orbit_ms'] / c['orbit_ms']:.2f}x faster, held {g['still_ms'] / c['still_ms']:.2f}x, "
              f"first frame {g['to_first_frame_ms'] / c['to_first_frame_ms']:.2f}x sooner, peak RSS {c['peak_rss_mb'] / g['peak_rss_mb']:.2f}x")
        if "embree, packets of 16" in med:
            e = med["embree, packets of 16"]
            print(f"cpu against the Embree peer's packets: orbit {e['orbit_ms'] / c['orbit_ms']:.2f}x (above 1: glyphcast faster)")
    if a.json:
        json.dump({"atoms": a.atoms, "data": a.data, "size": a.size, "runs": a.runs, "positions": a.positions, "raw": results, "median": med},
                  open(a.json, "w"), indent=1)


if __name__ == "__main__":
    main()
