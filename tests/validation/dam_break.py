#!/usr/bin/env python3
"""Dam-break surge front against Martin & Moyce (1952), n^2 = 2 (SPEC §6).

Usage: dam_break.py RUN_DIR [--a 0.146] [--tmax 2.5] [--tol 0.3] [--table OUT.md] [--plot OUT.png]
Exits 1 if any experimental point with T <= tmax differs from the simulated Z by more than tol.
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from series import interpolate, read_series  # noqa: E402

# Martin & Moyce (1952), n^2 = 2: T = t sqrt(2 g / a), Z = z / a (SPEC §6).
EXP_T = [0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33]
EXP_Z = [1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--a", type=float, default=0.146)
    ap.add_argument("--g", type=float, default=9.81)
    ap.add_argument("--tmax", type=float, default=2.5)
    ap.add_argument("--tol", type=float, default=0.3)
    ap.add_argument("--table")
    ap.add_argument("--plot")
    ap.add_argument("--open", action="store_true",
                    help="the front tolerance is a known open gap: report it, assert only the "
                         "invariants (run completed, no fluid lost, front never receding)")
    args = ap.parse_args()

    _, cols = read_series(os.path.join(args.run_dir, "series", "front.csv"))
    ts, xs = cols[0], cols[1]
    scale = math.sqrt(2.0 * args.g / args.a)
    lines = ["| T | Z experiment | Z greenmps | difference |", "|---|---|---|---|"]
    worst = 0.0
    failed = []
    for T, Z in zip(EXP_T, EXP_Z):
        t = T / scale
        if t > ts[-1]:
            break
        z_sim = interpolate(ts, xs, t) / args.a
        d = z_sim - Z
        mark = ""
        if T <= args.tmax:
            worst = max(worst, abs(d))
            if abs(d) > args.tol:
                failed.append(T)
                mark = " (over tolerance)"
        lines.append(f"| {T:.2f} | {Z:.2f} | {z_sim:.3f} | {d:+.3f}{mark} |")
    print("\n".join(lines))
    print(f"largest |dZ| for T <= {args.tmax}: {worst:.3f} (tolerance {args.tol})")
    if args.table:
        with open(args.table, "w") as f:
            f.write("\n".join(lines) + "\n")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot([t * scale for t in ts], [x / args.a for x in xs], label="greenmps")
        ax.plot(EXP_T, EXP_Z, "o", label="Martin & Moyce (1952)")
        ax.set_xlabel("T = t sqrt(2g/a) [-]")
        ax.set_ylabel("Z = x/a [-]")
        ax.set_xlim(0, 3.5)
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
    problems = invariants(args.run_dir, ts, xs)
    for p in problems:
        print("FAIL: " + p)
    if failed:
        if args.open:
            print(f"OPEN: |dZ| > {args.tol} at T = {failed} (known gap, reported only)")
        else:
            print(f"FAIL: |dZ| > {args.tol} at T = {failed}")
            return 1
    return 1 if problems else 0


def invariants(run_dir, ts, xs):
    """Checks that need no reference: completed, no fluid lost, front never receding
    (by more than half a particle spacing) before it reaches the far wall."""
    import json
    problems = []
    with open(os.path.join(run_dir, "provenance.json")) as f:
        prov = json.load(f)
    if prov.get("status") != "completed":
        problems.append(f"run status {prov.get('status')}: {prov.get('reason')}")
    with open(os.path.join(run_dir, "log.txt")) as f:
        for line in f:
            if line.startswith("# fluid particles removed outside the domain:"):
                lost = int(line.split(":")[1])
                if lost:
                    problems.append(f"{lost} fluid particles left the domain")
    with open(os.path.join(run_dir, "case.toml")) as f:
        spacing = next(float(l.split("=")[1].split("#")[0]) for l in f
                       if l.strip().startswith("spacing"))
    top = xs[0]
    for t, x in zip(ts, xs):
        if x < top - 0.5 * spacing:
            problems.append(f"front receded from {top:.4f} to {x:.4f} m at t = {t:.3f} s")
            break
        top = max(top, x)
    return problems


if __name__ == "__main__":
    sys.exit(main())
