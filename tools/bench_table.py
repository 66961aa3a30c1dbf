#!/usr/bin/python3
"""Runs `greenmps bench` for several resolutions and thread counts and prints the Markdown
table of docs/performance.md.

Usage: bench_table.py GREENMPS [--resolutions 16,32,64] [--threads 1,2] [--steps 100]
                      [--repeat N] [--set KEY=VALUE ...] [--json-dir DIR]
       bench_table.py --from-json DIR [DIR ...]   (tables from earlier runs' bench-*.json)

With --repeat N (or several DIRs) every cell is the median of its N runs, each quantity
separately: these machines are shared and one run can be 40 % off.
"""
import glob
import re
import statistics
import argparse
import json
import os
import subprocess
import sys

# The paper's code (SPEC §5): hours on 20 cores for 2.0 s of C4.
PAPER_HOURS = {16: 0.02, 32: 0.05, 64: 0.50, 128: 6.25, 256: 42.0}
PAPER_PARTICLES = {16: 3449, 32: 12259, 64: 45873, 128: 177461, 256: 697489}
PAPER_DT = {16: 2e-4, 32: 2e-4, 64: 1e-4, 128: 5e-5, 256: 2e-5}


def median_result(runs):
    """Median of each numeric field over the runs, the phase times included (integers by
    the lower median, so that a count stays a count); the other fields from the first run,
    after checking that the runs measured the same build and workload."""
    for key in ("git_commit", "resolution", "threads", "steps", "dt", "particles"):
        values = {str(r.get(key)) for r in runs}
        if len(values) > 1:
            sys.exit(f"bench_table: runs to combine differ in {key}: {sorted(values)}")
    out = dict(runs[0])
    for key, value in runs[0].items():
        if isinstance(value, bool):
            continue
        if isinstance(value, int):
            out[key] = statistics.median_low(r[key] for r in runs)
        elif isinstance(value, float):
            out[key] = statistics.median(r[key] for r in runs)
    if isinstance(runs[0].get("phases"), dict):
        out["phases"] = {k: statistics.median(r["phases"][k] for r in runs)
                         for k in runs[0]["phases"]}
    return out


def from_json(dirs):
    cells = {}
    for d in dirs:
        for path in sorted(glob.glob(os.path.join(d, "bench-*-*.json"))):
            m = re.match(r"bench-(\d+)-(\d+)(?:-\d+)?\.json$", os.path.basename(path))
            if not m:
                continue
            with open(path) as f:
                cells.setdefault((int(m[1]), int(m[2])), []).append(json.load(f))
    rows = {}
    for (res, th), runs in cells.items():
        rows.setdefault(res, {})[th] = median_result(runs)
    return sorted(rows.items())


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--from-json":
        print_table(from_json(sys.argv[2:]))
        return 0
    ap = argparse.ArgumentParser()
    ap.add_argument("greenmps")
    ap.add_argument("--resolutions", default="16,32,64")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json-dir", default=".")
    a = ap.parse_args()
    if a.repeat < 1:
        ap.error("--repeat must be at least 1")
    os.makedirs(a.json_dir, exist_ok=True)
    rows = []
    for res in [int(r) for r in a.resolutions.split(",")]:
        result = {}
        for th in [int(t) for t in a.threads.split(",")]:
            runs = []
            for k in range(a.repeat):
                path = os.path.join(a.json_dir, f"bench-{res}-{th}" +
                                    (f"-{k}" if a.repeat > 1 else "") + ".json")
                cmd = [a.greenmps, "bench", "--resolution", str(res), "--threads", str(th),
                       "--steps", str(a.steps), "--json", path]
                for s in a.set:
                    cmd += ["--set", s]
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                with open(path) as f:
                    runs.append(json.load(f))
            result[th] = median_result(runs)
        rows.append((res, result))
    print_table(rows)
    return 0


def print_table(rows):
    print("| h1/l0 | particles | Δt [ms] | s/step (1 thr) | particle-steps/s, 1 thread | "
          "2 threads | speed-up | CG its mean/max | roofline | bytes/particle | "
          "2.0 s of C4, 2 threads | paper, 20 cores |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for res, r in rows:
        if 1 not in r:
            sys.exit(f"bench_table: no 1-thread run for h1/l0 = {res} (the table's base)")
        one, two = r[1], r.get(2, r[1])
        steps_2s = 2.0 / PAPER_DT.get(res, one["dt"])
        hours = steps_2s * two["particles"] / two["throughput_particle_steps_per_second"] / 3600
        print(f"| {res} | {one['particles']} | {1e3 * one['dt']:.2f} | "
              f"{one['seconds_per_step']:.4f} | {one['throughput_particle_steps_per_second']:.3g} | "
              f"{two['throughput_particle_steps_per_second']:.3g} | "
              f"{two['throughput_particle_steps_per_second'] / one['throughput_particle_steps_per_second']:.2f} | "
              f"{two['cg_iterations_mean']:.1f} / {two['cg_iterations_max']} | "
              f"{two['roofline_ratio']:.2f} | {two['bytes_per_particle']:.0f} | "
              f"{hours:.3f} h | {PAPER_HOURS.get(res, float('nan'))} h |")


if __name__ == "__main__":
    sys.exit(main())
