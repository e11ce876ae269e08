#!/usr/bin/env python3
"""The README's server on each engine, one run (docs/BENCHMARKS.md, "The CPU renderer serving"):

  tests/benchmarks/engines.py [--build build] [--data synthetic:crack?n=1000000] [--runs 3]
                              [--duration 10] [--size 1024x768] [--viewers 16] [--viewer-size 512x512]

glyphcast-server is started with --renderer gl and with --renderer cpu in turn (each run
alternates them), and glyphcast-loadtest measures on each:
  drag     one viewer orbiting as fast as frames come (--rate 0, 2 degrees a frame: a drag),
           at --size: frames a second and the p50 frame interval;
  crowd    --viewers page-like viewers (60 Hz cameras) at --viewer-size: frames a second per
           viewer, latency p50 / p95, and errors.
Medians over --runs, and the ratios cpu over gl, printed as a markdown table.
"""

import argparse
import json
import os
import statistics
import subprocess
import tempfile

from playback import Server  # a glyphcast-server on a free port of 127.0.0.1, no token, no jobs


def loadtest(exe, port, args):
    out = tempfile.mktemp(suffix=".json")
    subprocess.run([exe, "--url", f"ws://127.0.0.1:{port}", "--json", out] + args, check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        r = json.load(f)["result"]
    os.unlink(out)
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--data", default="synthetic:crack?n=1000000")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--duration", type=float, default=10)
    ap.add_argument("--size", default="1024x768")
    ap.add_argument("--viewers", type=int, default=16)
    ap.add_argument("--viewer-size", default="512x512")
    a = ap.parse_args()
    server_exe = os.path.join(a.build, "server/glyphcast-server")
    load = os.path.join(a.build, "server/glyphcast-loadtest")
    rows = {e: {"drag_fps": [], "drag_interval_p50": [], "drag_render_p50": [], "crowd_fps": [], "crowd_latency_p50": [], "crowd_latency_p95": [],
                "crowd_errors": []} for e in ("gl", "cpu")}
    names = {}
    for run in range(a.runs):
        for engine in ("gl", "cpu"):
            s = Server(server_exe, a.data, ["--renderer", engine])
            names[engine] = s.stats().get("renderer", engine)
            loadtest(load, s.port, ["--clients", "1", "--duration", "3", "--size", a.size, "--rate", "0", "--step", "2"])  # warm: shaders, caches
            drag = loadtest(load, s.port, ["--clients", "1", "--duration", str(a.duration), "--size", a.size, "--rate", "0", "--step", "2"])
            crowd = loadtest(load, s.port, ["--clients", str(a.viewers), "--duration", str(a.duration), "--size", a.viewer_size])
            s.stop()
            r = rows[engine]
            r["drag_fps"].append(drag["fps_per_client_median"])
            r["drag_interval_p50"].append(drag["viewers"]["frame_interval_ms"]["p50"] if "viewers" in drag else 1000.0 / max(drag["fps_per_client_median"], 1e-9))
            r["drag_render_p50"].append(drag["stream"]["render_ms_p50"])
            r["crowd_fps"].append(crowd["fps_per_client_median"])
            r["crowd_latency_p50"].append(crowd["latency_ms"]["p50"])
            r["crowd_latency_p95"].append(crowd["latency_ms"]["p95"])
            r["crowd_errors"].append(crowd["errors"])
            print(f"run {run + 1} {engine}: drag {drag['fps_per_client_median']:.2f} fps (render p50 {drag['stream']['render_ms_p50']:.1f} ms); "
                  f"{a.viewers} viewers {crowd['fps_per_client_median']:.2f} fps each, latency p50 {crowd['latency_ms']['p50']:.0f} ms, "
                  f"errors {crowd['errors']}", flush=True)
    med = {e: {k: statistics.median(v) for k, v in r.items()} for e, r in rows.items()}
    print(f"\n{a.data}, medians of {a.runs} runs, one machine; gl: {names.get('gl')}; cpu: {names.get('cpu')}\n")
    print(f"| | gl | cpu | cpu / gl |")
    print("|---|---|---|---|")
    g, c = med["gl"], med["cpu"]
    print(f"| one viewer dragging at {a.size}: frames/s | {g['drag_fps']:.2f} | {c['drag_fps']:.2f} | {c['drag_fps'] / g['drag_fps']:.2f} |")
    print(f"| its frame interval p50, ms | {g['drag_interval_p50']:.1f} | {c['drag_interval_p50']:.1f} | {c['drag_interval_p50'] / g['drag_interval_p50']:.2f} |")
    print(f"| its render p50 (server), ms | {g['drag_render_p50']:.1f} | {c['drag_render_p50']:.1f} | {c['drag_render_p50'] / g['drag_render_p50']:.2f} |")
    print(f"| {a.viewers} viewers at {a.viewer_size}: frames/s each | {g['crowd_fps']:.2f} | {c['crowd_fps']:.2f} | {c['crowd_fps'] / g['crowd_fps']:.2f} |")
    print(f"| their latency p50 / p95, ms | {g['crowd_latency_p50']:.0f} / {g['crowd_latency_p95']:.0f} | {c['crowd_latency_p50']:.0f} / {c['crowd_latency_p95']:.0f} | |")
    print(f"| their errors (most of a run) | {max(rows['gl']['crowd_errors'])} | {max(rows['cpu']['crowd_errors'])} | |")


if __name__ == "__main__":
    main()
