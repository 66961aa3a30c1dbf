#!/usr/bin/env python3
"""C1 and C4 without protection (issue 3): both run, water ships onto the deck, the C4 deck
load is several times C1's, and the embarked volume starts at zero and is never negative.

Usage: green_water.py RUN_C1 RUN_C4 [--table OUT.md] [--plot OUT.png] [--min-ratio 3]

Reports the peak vertical deck force and its time (paper: C1 peaks near 0.80 s and 1.05 s;
C4 about 10x C1), the peak horizontal force on the protected wall a0 and its time (paper C4:
0.55 s MPS, 0.65 s experiment), and the largest embarked volume in R0.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from series import read_series  # noqa: E402
from report import metrics as rm  # noqa: E402


def summary(run):
    s = os.path.join(run, "series")
    _, deck = read_series(os.path.join(s, "deck_b0.csv"))
    _, wall = read_series(os.path.join(s, "wall_a0.csv"))
    _, vol = read_series(os.path.join(s, "volume_r0.csv"))
    with open(os.path.join(run, "provenance.json")) as f:
        prov = json.load(f)
    t = deck[0]
    down = [-v for v in deck[2]]  # Fy: the deck is pushed down
    peak, peak_t, peak_smooth = rm.deck_peaks(t, deck[2])
    kw = max(range(len(wall[1])), key=lambda i: wall[1][i])
    onset = next((tt for tt, v in zip(vol[0], vol[1]) if v > 0), None)
    return {
        "status": prov.get("status"), "reason": prov.get("reason", ""),
        "wall_seconds": prov.get("wall_seconds"), "particles": prov.get("particles"),
        "deck_peak": peak, "deck_peak_t": peak_t, "deck_peak_smooth": peak_smooth,
        "wall_peak": wall[1][kw], "wall_peak_t": wall[0][kw],
        "volume_max": max(vol[1]), "volume_min": min(vol[1]), "volume_first": vol[1][0],
        "onset": onset, "series": (t, down, wall[0], wall[1], vol[0], vol[1]),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("c1")
    ap.add_argument("c4")
    ap.add_argument("--table")
    ap.add_argument("--plot")
    ap.add_argument("--min-ratio", type=float, default=3.0)
    a = ap.parse_args()
    c1, c4 = summary(a.c1), summary(a.c4)
    ratio = c4["deck_peak"] / c1["deck_peak"] if c1["deck_peak"] > 0 else float("inf")
    lines = ["| quantity | C1 | C4 | paper |", "|---|---|---|---|"]
    lines.append(f"| run status | {c1['status']} | {c4['status']} | |")
    lines.append(f"| wall time [s] | {c1['wall_seconds']:.0f} | {c4['wall_seconds']:.0f} | |")
    lines.append(f"| peak deck force -Fy on b0 [N/m] (time [s]) | {c1['deck_peak']:.1f} "
                 f"({c1['deck_peak_t']:.3f}) | {c4['deck_peak']:.1f} ({c4['deck_peak_t']:.3f}) | "
                 "C1 peaks ≈ 0.80 and 1.05 s |")
    lines.append(f"| C4 / C1 peak deck force | | {ratio:.1f} | ≈ 10 (VOF of SPEC: ≈ 9) |")
    window = f"{rm.SMOOTH_WINDOW * 1e3:g} ms"
    lines.append(f"| peak of the {window} mean deck force [N/m] | {c1['deck_peak_smooth']:.1f} | "
                 f"{c4['deck_peak_smooth']:.1f} | |")
    lines.append(f"| C4 / C1, {window} means | | "
                 f"{c4['deck_peak_smooth'] / c1['deck_peak_smooth']:.1f} | ≈ 10 (VOF of SPEC: ≈ 9) |")
    lines.append(f"| peak wall force Fx on a0 [N/m] (time [s]) | {c1['wall_peak']:.1f} "
                 f"({c1['wall_peak_t']:.3f}) | {c4['wall_peak']:.1f} ({c4['wall_peak_t']:.3f}) | "
                 "C4 impact 0.55 s (MPS), 0.65 s (exp.) |")
    lines.append(f"| onset of shipping (V_R0 > 0) [s] | {c1['onset']} | {c4['onset']} | |")
    lines.append(f"| largest embarked volume V_R0 [m²] | {c1['volume_max']:.5f} | "
                 f"{c4['volume_max']:.5f} | |")
    print("\n".join(lines))
    if a.table:
        with open(a.table, "w") as f:
            f.write("\n".join(lines) + "\n")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        for name, c in (("C1", c1), ("C4", c4)):
            t, down, tw, fw, tv, v = c["series"]
            axes[0].plot(t, down, lw=0.8, label=name)
            axes[1].plot(tw, fw, lw=0.8, label=name)
            axes[2].plot(tv, v, lw=0.8, label=name)
        axes[0].set_ylabel("deck b0, -Fy [N/m]")
        axes[1].set_ylabel("wall a0, Fx [N/m]")
        axes[2].set_ylabel("volume R0 [m²]")
        axes[2].set_xlabel("time [s]")
        for ax in axes:
            ax.grid(True, alpha=0.3)
            ax.legend()
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
    failed = []
    for name, c in (("C1", c1), ("C4", c4)):
        if c["status"] != "completed":
            failed.append(f"{name} run {c['status']}: {c['reason']}")
        if c["volume_max"] <= 0:
            failed.append(f"{name}: no water shipped onto the deck")
        if c["volume_first"] != 0:
            failed.append(f"{name}: volume_r0 is {c['volume_first']} at t = 0")
        if c["volume_min"] < 0:
            failed.append(f"{name}: negative volume")
    if ratio < a.min_ratio:
        failed.append(f"C4/C1 peak deck force {ratio:.2f} < {a.min_ratio}")
    for f in failed:
        print("FAIL: " + f)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
