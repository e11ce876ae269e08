#!/usr/bin/env python3
"""Culling with the camera moving: each hole-fill choice on an orbit against the same camera held.

  tests/benchmarks/moving_camera.py [--build build] [--data SPEC] [--view iso | --camera JSON]
                                    [--degrees 1,5] [--frames 20] [--runs 3] [--size 1024x1024]

For each step (degrees a frame), `glyphcast-render --path` renders an orbit of --frames frames
about the view's up axis through its target (the first two not counted) with every hole fill
(runners-up, owner-blocks, off), with one culling round only, and as the paper culls (no fill,
no pixel test); `--frames 4` renders the orbit's
first camera held still. All of one run are interleaved, --runs times, and medians are taken
(these machines drift by several times between runs). Prints a Markdown table of median frame
time, glyphs drawn, cells visible and the fill stage's GPU time (docs/RENDERING.md).
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

VARIANTS = [
    ("runners-up (default)", []),
    ("runners-up, one round", ["--one-round"]),
    ("owner blocks", ["--hole-fill", "owner-blocks"]),
    ("no hole fill", ["--hole-fill", "off"]),
    ("no hole fill, no pixel test (the paper's culling)", ["--hole-fill", "off", "--no-pixel-test"]),
]


def render(exe, args):
    out = subprocess.run([exe] + args, check=True, capture_output=True, text=True).stdout
    return out


def camera_of(exe, data, view, size, work):
    out = render(exe, ["--data", data, "--view", view, "--size", size, "--out", os.path.join(work, "probe.png")])
    return json.loads(re.search(r"^camera\s+(\{.*\})$", out, re.M).group(1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--data", default="synthetic:crack?n=1000000")
    ap.add_argument("--view", default="iso")
    ap.add_argument("--camera", help="camera JSON instead of --view")
    ap.add_argument("--degrees", default="1,5")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", default="1024x1024")
    ap.add_argument("--variants", default="all", help="all, or default: runners-up only")
    args = ap.parse_args()
    exe = os.path.join(args.build, "server/glyphcast-render")
    work = tempfile.mkdtemp(prefix="glyphcast-moving-")
    cam = json.loads(args.camera) if args.camera else camera_of(exe, args.data, args.view, args.size, work)
    variants = VARIANTS if args.variants == "all" else VARIANTS[:1]
    with open(os.path.join(work, "still.json"), "w") as f:
        json.dump(cam, f)
    results = {}  # (degrees, variant) -> lists of medians over runs
    still = {"ms": [], "glyphs": [], "cells": []}
    steps = [float(d) for d in args.degrees.split(",")]
    for run in range(args.runs):
        out = render(exe, ["--data", args.data, "--camera", "@" + os.path.join(work, "still.json"), "--size", args.size, "--frames", "4",
                           "--out", os.path.join(work, "still.png")])
        still["ms"].append(float(re.search(r"median of frames 2-4: ([0-9.]+) ms", out).group(1)))
        still["glyphs"].append(int(re.search(r"^drew\s+(\d+) glyphs", out, re.M).group(1)))
        still["cells"].append(float(re.search(r"non-empty cells visible \(([0-9.]+)%\)", out).group(1)))
        for deg in steps:
            path = os.path.join(work, f"orbit{deg}.json")
            with open(path, "w") as f:
                json.dump({"orbit": {"eye": cam["eye"], "target": cam["target"], "axis": cam.get("up", [0, 1, 0]),
                                     "degrees": deg * (args.frames - 1), "duration": args.frames - 1, "fov": cam.get("fov", 30)}}, f)
            for name, extra in variants:
                stats = os.path.join(work, "stats.json")
                render(exe, ["--data", args.data, "--path", path, "--path-frames", str(args.frames), "--size", args.size, "--stats-json", stats,
                             "--out", os.path.join(work, "f%03d.png")] + extra)
                frames = json.load(open(stats))[2:]
                r = results.setdefault((deg, name), {"ms": [], "glyphs": [], "cells": [], "fill": []})
                r["ms"].append(statistics.median(f["frame_ms"] for f in frames))
                r["glyphs"].append(statistics.median(f["glyphs_drawn"] for f in frames))
                r["cells"].append(statistics.median(f["cells_visible_percent"] for f in frames))
                r["fill"].append(statistics.median(f["gpu_ms"]["fill"] for f in frames))
        print(f"run {run + 1} of {args.runs} done", file=sys.stderr)
    med = statistics.median
    s_ms, s_gl, s_cells = med(still["ms"]), med(still["glyphs"]), med(still["cells"])
    print(f"\n{args.data}, {args.size}, camera {json.dumps(cam)}; medians of {args.runs} runs, frames 3-{args.frames} of each orbit\n")
    print("| camera | hole fill | frame ms | / still | glyphs drawn | / still | cells visible % | fill stage ms |")
    print("|---|---|---|---|---|---|---|---|")
    print(f"| held still | runners-up (default) | {s_ms:.1f} | 1.00 | {s_gl:.0f} | 1.00 | {s_cells:.1f} | |")
    for deg in steps:
        for name, _ in variants:
            r = results[(deg, name)]
            ms, gl = med(r["ms"]), med(r["glyphs"])
            print(f"| {deg:g} degrees a frame | {name} | {ms:.1f} | {ms / s_ms:.2f} | {gl:.0f} | {gl / s_gl:.2f} | {med(r['cells']):.1f} | {med(r['fill']):.1f} |")


if __name__ == "__main__":
    main()
