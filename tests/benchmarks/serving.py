#!/usr/bin/env python3
"""Issue 5's serving benchmarks, against a glyphcast-server it starts on the D1 analogue.

  tests/benchmarks/serving.py [--build build] [--runs 3] [--duration 10] [--size 1024x1024]

1. glyphcast-loadtest with 1, 4, 16 and 64 clients (page-like: 60 Hz cameras, acks):
   frames per second per client and in all, latency camera -> frame (p50, p95).
2. Latency over render + encode on loopback: one client that sends its next camera when a
   frame arrives (--rate 0), so no camera waits for the one before it.
3. A camera path over HTTP (POST /api/jobs, 48-frame orbit, PNG) against glyphcast-render
   --path of the same path offline: frames per second of each.
4. One viewer alone and while a long job renders (interactive frames first).
Medians over --runs; prints Markdown tables for docs/BENCHMARKS.md.
"""

import argparse
import json
import os
import secrets
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

D1 = "synthetic:ablation?n=107391"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def api(port, token, method, path, body=None):
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", method=method,
                                 data=json.dumps(body).encode() if body is not None else None,
                                 headers={"Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(req, timeout=600) as r:
        return json.loads(r.read())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--duration", type=float, default=10)
    ap.add_argument("--size", default="1024x1024")
    ap.add_argument("--clients", default="1,4,16,64")
    ap.add_argument("--path-frames", type=int, default=48)
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    server_exe = os.path.join(args.build, "server/glyphcast-server")
    loadtest = os.path.join(args.build, "server/glyphcast-loadtest")
    render = os.path.join(args.build, "server/glyphcast-render")
    work = tempfile.mkdtemp(prefix="glyphcast-bench-")
    token = secrets.token_hex(16)
    with open(os.path.join(work, "token"), "w") as f:
        f.write(token + "\n")
    port = free_port()
    server = subprocess.Popen([server_exe, "--data", "D1=" + D1, "--port", str(port), "--token", "@" + os.path.join(work, "token"),
                               "--max-sessions", "128", "--jobs-dir", os.path.join(work, "jobs")],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(600):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1)
                break
            except OSError:
                time.sleep(0.1)
        url = f"ws://127.0.0.1:{port}"

        def run_loadtest(clients, extra=()):
            out = os.path.join(work, "lt.json")
            subprocess.run([loadtest, "--url", url, "--token", token, "--clients", str(clients), "--duration", str(args.duration),
                            "--size", args.size, "--json", out, *extra], check=False, stdout=subprocess.DEVNULL)
            with open(out) as f:
                return json.load(f)["result"]

        print(f"# serving benchmarks, D1 analogue ({D1}), {args.size}, {args.runs} runs of {args.duration:g} s, "
              f"{time.strftime('%Y-%m-%d %H:%M')}\n")
        print("| clients | fps per client (median client) | fps in all | latency p50 ms | latency p95 ms | MB/s | errors | clients without a frame |")
        print("|---|---|---|---|---|---|---|---|")
        for n in (int(c) for c in args.clients.split(",")):
            runs = [run_loadtest(n) for _ in range(args.runs)]
            med = lambda key: statistics.median(r[key] for r in runs)
            print(f"| {n} | {med('fps_per_client_median'):.2f} | {med('fps_total'):.1f} | "
                  f"{statistics.median(r['latency_ms']['p50'] for r in runs):.0f} | "
                  f"{statistics.median(r['latency_ms']['p95'] for r in runs):.0f} | {med('megabytes_per_s'):.2f} | "
                  f"{sum(r['errors'] for r in runs)} | {statistics.median(r['clients_without_frames'] for r in runs):.0f} |", flush=True)

        closed = [run_loadtest(1, ("--rate", "0")) for _ in range(args.runs)]
        paced = [run_loadtest(1) for _ in range(args.runs)]
        print("\n| one client | fps | latency p50 ms | latency over render + encode, p50 ms |")
        print("|---|---|---|---|")
        for name, runs in (("next camera when a frame arrives (--rate 0)", closed), ("60 Hz cameras, as the page", paced)):
            print(f"| {name} | {statistics.median(r['fps_total'] for r in runs):.1f} | "
                  f"{statistics.median(r['latency_ms']['p50'] for r in runs):.1f} | "
                  f"{statistics.median(r['overhead_ms_p50'] for r in runs):.2f} |", flush=True)

        path = {"orbit": {"duration": args.path_frames / 24.0}}
        path_file = os.path.join(work, "orbit.json")
        with open(path_file, "w") as f:
            json.dump(path, f)
        http_fps, offline_fps = [], []
        for _ in range(args.runs):
            job = api(port, token, "POST", "/api/jobs", {"path": path, "frames": args.path_frames, "width": w, "height": h, "format": "png"})
            while job["state"] in ("queued", "running"):
                time.sleep(0.2)
                job = api(port, token, "GET", "/api/jobs/" + job["id"])
            if job["state"] != "done":
                sys.exit(f"job failed: {job}")
            http_fps.append(job["frames_done"] / job["elapsed_s"])
            api(port, token, "DELETE", "/api/jobs/" + job["id"])
            frames = os.path.join(work, "frames")
            shutil.rmtree(frames, ignore_errors=True)
            out = subprocess.run([render, "--data", D1, "--path", path_file, "--path-frames", str(args.path_frames), "--size", args.size,
                                  "--out", os.path.join(frames, "%05d.png")], check=True, capture_output=True, text=True).stdout
            line = next(l for l in out.splitlines() if l.startswith("time"))
            offline_fps.append(float(line.split(",")[1].split()[0]))
        h_fps, o_fps = statistics.median(http_fps), statistics.median(offline_fps)
        print(f"\n| {args.path_frames}-frame orbit, PNG, {args.size} | frames per second |")
        print("|---|---|")
        print(f"| POST /api/jobs (job elapsed time) | {h_fps:.2f} |")
        print(f"| glyphcast-render --path (offline, data loaded) | {o_fps:.2f} |")
        print(f"| HTTP / offline | {h_fps / o_fps:.2f}x |")

        # 4. A viewer while a long job renders: interactive frames come first, so the viewer
        #    should lose at most one job frame's time per frame.
        alone = [run_loadtest(1) for _ in range(args.runs)]
        busy = []
        for _ in range(args.runs):
            job = api(port, token, "POST", "/api/jobs", {"path": path, "frames": 2000, "width": w, "height": h, "format": "png"})
            busy.append(run_loadtest(1))
            api(port, token, "DELETE", "/api/jobs/" + job["id"])
            while api(port, token, "GET", "/api/jobs/" + job["id"])["state"] in ("queued", "running"):
                time.sleep(0.2)
            api(port, token, "DELETE", "/api/jobs/" + job["id"])
        print("\n| one viewer (60 Hz cameras) | fps | latency p50 ms | latency p95 ms |")
        print("|---|---|---|---|")
        for name, runs in (("alone", alone), (f"while a {w}x{h} PNG job renders", busy)):
            print(f"| {name} | {statistics.median(r['fps_total'] for r in runs):.1f} | "
                  f"{statistics.median(r['latency_ms']['p50'] for r in runs):.0f} | "
                  f"{statistics.median(r['latency_ms']['p95'] for r in runs):.0f} |", flush=True)
    finally:
        server.terminate()
        server.wait(timeout=30)
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
