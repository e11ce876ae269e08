#!/usr/bin/env python3
"""Playback against a glyphcast-server it starts, all in one run (issue 15's must-show):

  tests/benchmarks/playback.py [--build build] [--atoms 1000000] [--timesteps 20] [--size 512x512]
                               [--duration 20] [--runs 3] [--work DIR] [--format lammps|mmpld]
                               [--timestep-grid keep|sort|keep,sort] [--renderer auto|gl|cpu|gl,cpu]

A synthetic 1M-atom, 20-timestep trajectory (glyphcast-bench trajectory; LAMMPS text, or MMPLD with
--format mmpld) is served twice:
with --cache-mb set so that 5 of its timesteps fit ("tight": prefetching, not the cache, is
measured) and with all of them in memory ("roomy", after one pass to load them: the rendering
bound). glyphcast-loadtest at --rate 0 measures, for each server:
  viewer   one client orbiting alone;
  player   one client playing as fast as frames come (camera still);
  both     a viewer orbiting while a player plays.
Ratios: the player's timesteps/s tight over roomy (>= 0.8: bound by rendering, not loading), and
the viewer's p95 frame interval beside a player, tight over roomy (<= 1.25: it never waits for a
load), and over the viewer alone. Medians over --runs, alternating the servers. With
--timestep-grid keep,sort both ways of gridding a timestep (glyphcast-server --timestep-grid) are
measured in the same run, alternating too, and a table is printed for each; --renderer gl,cpu
does the same for the two engines (glyphcast-server --renderer), and compares their players.
"""

import argparse
import json
import os
import socket
import statistics
import subprocess
import tempfile
import time
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, exe, data, extra):
        self.port = free_port()
        self.proc = subprocess.Popen([exe, "--data", f"run={data}", "--port", str(self.port), "--token", "none", "--jobs-dir", "none"] + extra,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(600):
            try:
                self.stats()
                return
            except OSError:
                time.sleep(0.1)
        raise RuntimeError("the server did not start")

    def stats(self):
        with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/api/stats", timeout=5) as r:
            return json.load(r)

    def stop(self):
        self.proc.terminate()
        self.proc.wait(30)


def loadtest(exe, server, size, duration, clients, play):
    out = tempfile.mktemp(suffix=".json")
    cmd = [exe, "--url", f"ws://127.0.0.1:{server.port}", "--size", size, "--rate", "0", "--duration", str(duration), "--clients", str(clients),
           "--json", out]
    if play:
        cmd += ["--play", str(play)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        r = json.load(f)["result"]
    os.unlink(out)
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--atoms", type=int, default=1000000)
    ap.add_argument("--timesteps", type=int, default=20)
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--duration", type=float, default=20)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--work", default=tempfile.gettempdir())
    ap.add_argument("--format", default="lammps", choices=["lammps", "mmpld"])
    ap.add_argument("--timestep-grid", default="keep", help="keep, sort, or both: keep,sort")
    ap.add_argument("--renderer", default="auto", help="auto, gl, cpu, or both: gl,cpu")
    a = ap.parse_args()
    renderers = a.renderer.split(",")
    if not renderers or any(r not in ("auto", "gl", "cpu") for r in renderers):
        ap.error("--renderer takes auto, gl, cpu or gl,cpu")
    grids = a.timestep_grid.split(",")
    if not grids or any(g not in ("keep", "sort") for g in grids):
        ap.error("--timestep-grid takes keep, sort or keep,sort")
    bench = os.path.join(a.build, "server/glyphcast-bench")
    server_exe = os.path.join(a.build, "server/glyphcast-server")
    load = os.path.join(a.build, "server/glyphcast-loadtest")
    suffix = "lammpstrj" if a.format == "lammps" else "mmpld"
    data = os.path.join(a.work, f"glyphcast-playback-{a.atoms}x{a.timesteps}.{suffix}")
    if not os.path.exists(data):
        subprocess.run([bench, "trajectory", "--out", data, "--particles", str(a.atoms), "--timesteps", str(a.timesteps), "--format", a.format],
                       check=True)

    # One timestep's bytes in the cache (host and GPU), from a server holding only the first.
    probe = Server(server_exe, data, ["--renderer", renderers[0]])
    step_bytes = probe.stats()["cache"]["bytes"]
    probe.stop()
    tight_mb = max(1, (5 * step_bytes) // (1 << 20))
    print(f"a timestep: {step_bytes / 1e6:.1f} MB in the cache; tight --cache-mb {tight_mb} (5 timesteps)")

    results = {(e, g, k): [] for e in renderers for g in grids for k in ("tight", "roomy")}
    for run in range(a.runs):
        for engine, grid, kind in results:
            s = Server(server_exe, data, ["--renderer", engine, "--timestep-grid", grid] + (["--cache-mb", str(tight_mb)] if kind == "tight" else []))
            if kind == "roomy":  # every timestep in memory first
                loadtest(load, s, a.size, max(10.0, 2.0 * a.timesteps / 3), 1, 1)
            r = {
                "viewer": loadtest(load, s, a.size, a.duration, 1, 0),
                "player": loadtest(load, s, a.size, a.duration, 1, 1),
                "both": loadtest(load, s, a.size, a.duration, 2, 1),
                "cache": s.stats()["cache"],
            }
            s.stop()
            results[(engine, grid, kind)].append(r)
            print(f"run {run + 1} {engine} {grid} {kind}: viewer p95 {r['viewer']['viewers']['frame_interval_ms']['p95']:.1f} ms; player "
                  f"{r['player']['players']['timesteps_per_s']:.2f} timesteps/s; beside a player the viewer's p95 "
                  f"{r['both']['viewers']['frame_interval_ms']['p95']:.1f} ms, the player {r['both']['players']['timesteps_per_s']:.2f}/s; "
                  f"cache loads {r['cache']['loads']} ({r['cache'].get('kept_layouts', 0)} on a kept layout), evictions {r['cache']['evictions']}", flush=True)

    for engine in renderers:
        for grid in grids:
            table(a, engine, grid, {k: results[(engine, grid, k)] for k in ("tight", "roomy")})
    if "gl" in renderers and "cpu" in renderers:
        for grid in grids:
            for kind in ("tight", "roomy"):
                tps = {e: statistics.median(r["player"]["players"]["timesteps_per_s"] for r in results[(e, grid, kind)]) for e in ("gl", "cpu")}
                print(f"player alone, {grid}, {kind}: cpu {tps['cpu']:.2f} timesteps/s against gl {tps['gl']:.2f}: {tps['cpu'] / tps['gl']:.2f}x")


def table(a, engine, grid, results):
    def med(kind, f):
        return statistics.median(f(r) for r in results[kind])

    play = {k: med(k, lambda r: r["player"]["players"]["timesteps_per_s"]) for k in results}
    step = {k: med(k, lambda r: r["player"]["players"]["asked_to_shown_ms"]["p50"]) for k in results}
    alone = {k: med(k, lambda r: r["viewer"]["viewers"]["frame_interval_ms"]["p95"]) for k in results}
    alone50 = {k: med(k, lambda r: r["viewer"]["viewers"]["frame_interval_ms"]["p50"]) for k in results}
    beside = {k: med(k, lambda r: r["both"]["viewers"]["frame_interval_ms"]["p95"]) for k in results}
    beside50 = {k: med(k, lambda r: r["both"]["viewers"]["frame_interval_ms"]["p50"]) for k in results}
    both_play = {k: med(k, lambda r: r["both"]["players"]["timesteps_per_s"]) for k in results}
    print()
    print(f"| {a.atoms} atoms, {a.timesteps} timesteps ({a.format}, --renderer {engine}, --timestep-grid {grid}), {a.size} | cache of 5 timesteps | all in memory | ratio |")
    print("|---|---|---|---|")
    print(f"| player alone: timesteps/s (medians of {a.runs}) | {play['tight']:.2f} | {play['roomy']:.2f} | {play['tight'] / play['roomy']:.2f} |")
    print(f"| player alone: asked to shown p50, ms | {step['tight']:.1f} | {step['roomy']:.1f} | {step['tight'] / step['roomy']:.2f} |")
    print(f"| viewer alone: frame interval p50 / p95, ms | {alone50['tight']:.1f} / {alone['tight']:.1f} | {alone50['roomy']:.1f} / {alone['roomy']:.1f} | |")
    print(f"| viewer beside a player: frame interval p50 / p95, ms | {beside50['tight']:.1f} / {beside['tight']:.1f} | {beside50['roomy']:.1f} / {beside['roomy']:.1f} | "
          f"p95 {beside['tight'] / beside['roomy']:.2f} |")
    print(f"| player beside a viewer: timesteps/s | {both_play['tight']:.2f} | {both_play['roomy']:.2f} | {both_play['tight'] / both_play['roomy']:.2f} |")
    print(f"| viewer beside a player over viewer alone, p95 | {beside['tight'] / alone['tight']:.2f} | {beside['roomy'] / alone['roomy']:.2f} | |")


if __name__ == "__main__":
    main()
