#!/usr/bin/env python3
"""The fault soak (issue 14), against a glyphcast-server it starts:

  tests/benchmarks/soak.py [--build build] [--duration 600] [--clients 64] [--sample 30]

The server: --max-sessions 80, two data sets (a 200k-atom synthetic crack, and a LAMMPS dump of
a 30k-atom trajectory with 8 timesteps, written here) and a token file. glyphcast-soak runs the
clients (viewers, switchers of data set and timestep, bad messages, slow and never readers,
silent clients, resets) with --pid, then the server is stopped with SIGTERM and must exit 0.
Prints the soak's own report and a Markdown table for docs/BENCHMARKS.md.
"""

import argparse
import json
import math
import os
import random
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def write_trajectory(path, atoms=30000, steps=8):
    """A LAMMPS dump: a cube of atoms that breathes and drifts, one frame per timestep."""
    rng = random.Random(7)
    side = round(atoms ** (1 / 3)) + 1
    sites = [(i % side, (i // side) % side, i // (side * side)) for i in range(atoms)]
    types = [rng.randint(1, 3) for _ in range(atoms)]
    with open(path, "w") as f:
        for step in range(steps):
            scale = 1.5 * (1 + 0.1 * math.sin(step))
            L = side * 1.5 * 1.2
            f.write(f"ITEM: TIMESTEP\n{step * 100}\nITEM: NUMBER OF ATOMS\n{atoms}\nITEM: BOX BOUNDS pp pp pp\n")
            f.write(f"0 {L:.3f}\n0 {L:.3f}\n0 {L:.3f}\nITEM: ATOMS id type x y z\n")
            for i, (x, y, z) in enumerate(sites):
                f.write(f"{i + 1} {types[i]} {x * scale + 0.3 * step:.3f} {y * scale:.3f} {z * scale:.3f}\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--duration", type=float, default=600)
    ap.add_argument("--clients", type=int, default=64)
    ap.add_argument("--sample", type=float, default=30)
    args = ap.parse_args()
    server_exe = os.path.join(args.build, "server/glyphcast-server")
    soak = os.path.join(args.build, "server/glyphcast-soak")
    work = tempfile.mkdtemp(prefix="glyphcast-soak-")
    traj = os.path.join(work, "traj.lammpstrj")
    write_trajectory(traj)
    token = secrets.token_hex(16)
    with open(os.path.join(work, "token"), "w") as f:
        f.write(token + "\n")
    port = free_port()
    log = open(os.path.join(work, "server.log"), "w")
    server = subprocess.Popen([server_exe, "--data", "crack=synthetic:crack?n=200000", "--data", "traj=" + traj, "--port", str(port),
                               "--token", "@" + os.path.join(work, "token"), "--max-sessions", "80", "--jobs-dir", os.path.join(work, "jobs")],
                              stdout=log, stderr=subprocess.STDOUT)
    for _ in range(600):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1)
            break
        except OSError:
            time.sleep(0.1)
    time.sleep(2)  # the first frame's shader compile and the data sets' grids happen at the first viewer; settle first
    out = os.path.join(work, "soak.json")
    started = time.strftime("%Y-%m-%d %H:%M")
    soak_rc = subprocess.run([soak, "--url", f"ws://127.0.0.1:{port}", "--token", token, "--pid", str(server.pid), "--clients", str(args.clients),
                              "--duration", str(args.duration), "--sample", str(args.sample), "--json", out]).returncode
    server.send_signal(signal.SIGTERM)
    try:
        server_rc = server.wait(timeout=30)
    except subprocess.TimeoutExpired:
        server.kill()
        server_rc = "did not stop in 30 s"
    with open(out) as f:
        r = json.load(f)
    print(f"\nsoak exit {soak_rc}; server exit after SIGTERM: {server_rc} (log: {work}/server.log)\n")
    print(f"# soak, {args.clients} clients, {args.duration:g} s, started {started}\n")
    print("| t s | clients connected | lives so far | frames so far | server RSS MB | open fds | threads | unexpected |")
    print("|---|---|---|---|---|---|---|---|")
    for s in r["samples"]:
        print(f"| {s['t']:.0f} | {s['connected']} | {s['lives']} | {s['frames']} | {s['rss_mb']:.0f} | {s['fds']} | {s['threads']} | {s['unexpected']} |")
    rss, fds = r["rss_mb"], r["fds"]
    print(f"\ncrashes: {1 if r['crashed'] or server_rc not in (0,) else 0}; RSS {rss['before']:.0f} MB before, {rss['mid']:.0f} at half-time, "
          f"{rss['end']:.0f} at the end ({r['rss_growth_second_half_percent']:+.1f}% over the second half), {rss['after']:.0f} after the clients left; "
          f"fds {fds['before']} before, peak {fds['peak']}, {fds['after']} after")
    print("lives: " + ", ".join(f"{k} {v}" for k, v in r["lives"].items()))
    print("expected: " + ", ".join(f"{k} {v}" for k, v in r["expected"].items()))
    print("unexpected: " + (", ".join(f"{k} {v}" for k, v in r["unexpected"].items()) or "none"))
    return 0 if soak_rc == 0 and server_rc == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
