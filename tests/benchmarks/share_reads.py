#!/usr/bin/env python3
"""Reading a timestep in shares against every rank reading it whole (issue 18), in one run:

  tests/benchmarks/share_reads.py [--build build] [--atoms 2000000] [--ranks 2] [--runs 3]

Writes one timestep of the synthetic crack (glyphcast-bench trajectory) as a LAMMPS text dump
and as MMPLD, then loads it with glyphcast-render under mpirun (one llvmpipe thread a rank, a
64 x 48 frame so the load dominates): each rank reading only its share of the rows (the
default), and each reading the whole timestep and keeping its share (--whole-timesteps), with
one process for reference. Reads each run's load line ("each read ... in X ms, split and
exchanged in Y ms") and each rank's peak resident memory (/usr/bin/time's %M); medians over
--runs (the configurations alternate within each run).
"""

import argparse
import os
import re
import statistics
import subprocess
import tempfile

LOAD = re.compile(r"each read (?:its share of the rows|the whole timestep) in ([\d.]+) ms, split and exchanged in ([\d.]+) ms")
PEAK = re.compile(r"^peak (\d+) KB$", re.M)


def mpirun(ranks):
    return ["mpirun", "--allow-run-as-root", "--oversubscribe", "--mca", "btl", "self,vader", "--mca", "btl_vader_single_copy_mechanism", "none",
            "-x", "LP_NUM_THREADS=1", "-np", str(ranks)]


def run(build, data, ranks, whole, work):
    exe = os.path.join(build, "server", "glyphcast-render")
    time = ["/usr/bin/time", "-f", "peak %M KB"]
    args = [exe, "--data", data, "--size", "64x48", "--out", os.path.join(work, "x.png")]
    if ranks == 1:
        done = subprocess.run(time + args, check=True, capture_output=True, text=True)
        out = done.stdout + done.stderr
        loaded = re.search(r"time      load ([\d.]+) ms", out)
        return {"read": float(loaded.group(1)) if loaded else float("nan"), "exchange": 0.0,
                "peak": max(int(p) for p in PEAK.findall(out)) / 1024.0}
    cmd = mpirun(ranks) + time + args + (["--whole-timesteps"] if whole else [])
    done = subprocess.run(cmd, check=True, capture_output=True, text=True)
    out = done.stdout + done.stderr
    m = LOAD.search(out)
    if not m:
        raise SystemExit("no load line from: " + " ".join(cmd) + "\n" + out)
    return {"read": float(m.group(1)), "exchange": float(m.group(2)), "peak": max(int(p) for p in PEAK.findall(out)) / 1024.0}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--atoms", type=int, default=2000000)
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    bench = os.path.join(a.build, "server", "glyphcast-bench")
    with tempfile.TemporaryDirectory() as work:
        files = {}
        for fmt, name in (("lammps", "crack.lammpstrj"), ("mmpld", "crack.mmpld")):
            path = os.path.join(work, name)
            subprocess.run([bench, "trajectory", "--format", fmt, "--particles", str(a.atoms), "--timesteps", "1", "--out", path], check=True,
                           capture_output=True)
            files[fmt] = path
        configs = [(fmt, 1, False) for fmt in files] + [(fmt, a.ranks, whole) for fmt in files for whole in (False, True)]
        results = {c: [] for c in configs}
        for _ in range(a.runs):
            for c in configs:
                results[c].append(run(a.build, files[c[0]], c[1], c[2], work))
        print(f"{a.atoms} atoms, one timestep; medians of {a.runs} runs")
        print("| file | bytes | ranks | each rank reads | load ms (rank 0's read and merge) | split and exchange ms | peak memory, largest rank, MB |")
        print("|---|---|---|---|---|---|---|")
        for c in configs:
            fmt, ranks, whole = c
            rows = results[c]
            med = lambda k: statistics.median(r[k] for r in rows)
            what = "the whole file (one process)" if ranks == 1 else "the whole timestep" if whole else "its share"
            print(f"| {fmt} | {os.path.getsize(files[fmt]):,} | {ranks} | {what} | {med('read'):.0f} | {med('exchange'):.0f} | {med('peak'):.0f} |")


if __name__ == "__main__":
    main()
