#!/usr/bin/env python3
"""glyphcast-render on MPI ranks against one rank, all in one run (issue 18's must-show):

  tests/benchmarks/ranks.py [--build build] [--atoms 1000000] [--size 1024x768] [--ranks 1,2,4]
                            [--frames 8] [--runs 3] [--views orbit,front,along]

For each view (orbit: a 1-degree-a-frame orbit about y, the camera moving; front: the named front
view held; along: a camera looking along the first cut of the partition, across x of the crack
slab, where one rank's part hides the other's), each rank count, and plain sort-last against ranks
that share their occluders, glyphcast-render renders --frames frames of the synthetic crack (the
D2/D3-like set) under mpirun, one llvmpipe thread a rank (LP_NUM_THREADS=1). Per frame it reads the
slowest rank's render time, IceT's composite, rank 0's total, and the glyphs and candidates of all
ranks; medians over the frames after the first, then over --runs (the configurations alternate
within each run). More ranks than cores are oversubscribed: their times are not a scaling figure.
"""

import argparse
import os
import re
import statistics
import subprocess
import tempfile

FRAME = re.compile(r"^frame \d+\s+render ([\d.]+) ms \(slowest rank; fastest ([\d.]+)\), read ([\d.]+), composite ([\d.]+) \(IceT ([\d.]+), (\d+) B sent\), "
                   r"shade ([\d.]+), total ([\d.]+) ms; occluders shared in ([\d.]+) ms; glyphs ([\d.]+) to ([\d.]+) a rank, ([\d.]+) in all, of ([\d.]+) candidates")


def run(build, atoms, size, ranks, frames, view, shared, work):
    exe = os.path.join(build, "server", "glyphcast-render")
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "--mca", "btl", "self,vader", "--mca", "btl_vader_single_copy_mechanism", "none",
           "-x", "LP_NUM_THREADS=1", "-np", str(ranks), exe, "--data", f"synthetic:crack?n={atoms}", "--size", size]
    if view == "orbit":
        path = os.path.join(work, "orbit.json")
        with open(path, "w") as f:
            f.write('{"orbit":{"axis":[0,1,0],"degrees":%d,"duration":1}}' % frames)
        cmd += ["--path", path, "--path-frames", str(frames), "--out", os.path.join(work, "f-%03d.png")]
    else:
        cmd += ["--path", os.path.join(work, view + ".json"), "--path-frames", str(frames), "--out", os.path.join(work, "f-%03d.png")]
    if shared:
        cmd.append("--shared-occluders")
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    rows = [FRAME.match(line) for line in out.splitlines()]
    rows = [r for r in rows if r][1:]  # the first frame has no owners yet
    if not rows:
        raise SystemExit("no frame lines from: " + " ".join(cmd) + "\n" + out)
    col = lambda k: statistics.median(float(r.group(k)) for r in rows)
    return {"render": col(1), "composite": col(4), "icet": col(5), "bytes": col(6), "shade": col(7), "total": col(8), "share": col(9),
            "glyphs": col(12), "candidates": col(13)}


def held_path(work, name, eye, target):
    # A path that holds one camera: keyframes at the same place.
    cam = '"eye":[%r,%r,%r],"target":[%r,%r,%r],"up":[0,1,0],"fov":30' % (*eye, *target)
    with open(os.path.join(work, name + ".json"), "w") as f:
        f.write('{"keyframes":[{"time":0,%s},{"time":1,%s}]}' % (cam, cam))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--atoms", type=int, default=1000000)
    ap.add_argument("--size", default="1024x768")
    ap.add_argument("--ranks", default="1,2,4")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--views", default="orbit,front,along")
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="glyphcast-ranks-")
    # The crack's bounds, from one frame's camera line (front view: eye straight in front of the centre).
    probe = subprocess.run([os.path.join(args.build, "server", "glyphcast-render"), "--data", f"synthetic:crack?n={args.atoms}", "--size", "64x48",
                            "--out", os.path.join(work, "probe.png")], check=True, capture_output=True, text=True).stdout
    cam = re.search(r'"eye":\[([^\]]+)\],"target":\[([^\]]+)\]', probe)
    eye = [float(v) for v in cam.group(1).split(",")]
    centre = [float(v) for v in cam.group(2).split(",")]
    distance = eye[2] - centre[2]
    held_path(work, "front", eye, centre)
    held_path(work, "along", [centre[0] - distance, centre[1] + 0.1 * distance, centre[2] + 0.05 * distance], centre)
    ranks = [int(r) for r in args.ranks.split(",")]
    configs = [(v, n, s) for v in args.views.split(",") for n in ranks for s in ([False, True] if n > 1 else [False])]
    results = {c: [] for c in configs}
    for _ in range(args.runs):
        for c in configs:
            results[c].append(run(args.build, args.atoms, args.size, c[1], args.frames, c[0], c[2], work))
    print(f"crack n={args.atoms}, {args.size}, {args.frames} frames a run (medians of frames 2-{args.frames}, then of {args.runs} runs)\n")
    print("| view | ranks | occluders | render ms (slowest rank) | composite ms | IceT ms | shared in ms | total ms | glyphs drawn, all ranks | candidates, all ranks |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for c in configs:
        m = lambda k: statistics.median(r[k] for r in results[c])
        label = "-" if c[1] == 1 else ("shared" if c[2] else "plain")
        print(f"| {c[0]} | {c[1]}{' (oversubscribed)' if c[1] > os.cpu_count() else ''} | {label} | {m('render'):.1f} | {m('composite'):.1f} | {m('icet'):.1f} | "
              f"{m('share'):.1f} | {m('total'):.1f} | {m('glyphs'):,.0f} | {m('candidates'):,.0f} |")


if __name__ == "__main__":
    main()
