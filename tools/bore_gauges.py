#!/usr/bin/python3
"""Wet-channel bore at the gauges against Stoker and issue 43's VOF (cases/mechanism/).

Usage: bore_gauges.py RUN_DIR [RUN_DIR ...] [--label L ...]
Per gauge (series g25, g30, g35): the front arrival (first t with eta > h1 + (h_m - h1)/2,
h_m Stoker's plateau), the leading crest (largest eta of the 20 ms running mean within 0.35 s
after the front) and its time, and the plateau (mean eta from 0.2 s after the front to the end).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "validation"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from series import read_series  # noqa: E402
from stoker import stoker  # noqa: E402

H0, H1 = 0.171, 0.12
U, HM, UM, F = stoker(H0, H1)
THRESH = H1 + 0.5 * (HM - H1)
GAUGES = [("g25", 2.5), ("g30", 3.0), ("g35", 3.5)]


def running_mean(ts, ys, width):
    out = []
    k0 = 0
    acc = 0.0
    for k in range(len(ts)):
        acc += ys[k]
        while ts[k] - ts[k0] > width:
            acc -= ys[k0]
            k0 += 1
        out.append(acc / (k - k0 + 1))
    return out


def gauge(run, name):
    _, cols = read_series(os.path.join(run, "series", name + ".csv"))
    ts, ys = cols[0], cols[1]
    sm = running_mean(ts, ys, 0.02)
    tf = next((t for t, y in zip(ts, sm) if y > THRESH), None)
    if tf is None:
        return None, max(sm), None, None
    win = [(y, t) for t, y in zip(ts, sm) if tf <= t <= tf + 0.35]
    crest, tc = max(win)
    pl = [y for t, y in zip(ts, ys) if t >= tf + 0.2]
    plateau = sum(pl) / len(pl) if len(pl) > 10 else None
    return tf, crest, tc, plateau


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--label", action="append")
    a = ap.parse_args()
    labels = a.label or [os.path.basename(r.rstrip("/")) for r in a.runs]
    print(f"Stoker: U = {U:.3f} m/s, h_m = {HM:.4f} m; front threshold {THRESH:.4f} m; "
          f"Stoker fronts {', '.join(f'{(x - 2) / U:.2f}' for _, x in GAUGES)} s; "
          "VOF (issue 43): fronts 0.46/0.87/1.28 s, crest 0.160 m at 2.5 m (0.62 s), "
          "0.157 m at 3.0 m (1.10 s)")
    print("| variant | front 2.5 / 3.0 / 3.5 m [s] | speed 2.5→3.0 / 3.0→3.5 [m/s] "
          "| crest 2.5 m [m] (t) | crest 3.0 m [m] (t) | crest 3.5 m [m] | plateau 2.5 / 3.0 m [m] "
          "| gate 0.5–1.1 s [m] |")
    print("|---|---|---|---|---|---|---|---|")
    for run, lab in zip(a.runs, labels):
        r = [gauge(run, n) for n, _ in GAUGES]
        f = lambda v, d=2: "—" if v is None else f"{v:.{d}f}"  # noqa: E731
        fronts = " / ".join(f(x[0]) for x in r)
        sp = []
        for k in range(2):
            t0, t1 = r[k][0], r[k + 1][0]
            sp.append("—" if t0 is None or t1 is None else f"{0.5 / (t1 - t0):.2f}")
        c = [f"{x[1]:.4f}" + (f" ({x[2]:.2f})" if x[2] is not None else " (no front)") for x in r]
        gate = "—"
        path = os.path.join(run, "series", "g20.csv")
        if os.path.exists(path):
            _, cols = read_series(path)
            v = [y for t, y in zip(cols[0], cols[1]) if 0.5 <= t <= 1.1]
            gate = f"{sum(v) / len(v):.4f}"
        print(f"| {lab} | {fronts} | {' / '.join(sp)} | {c[0]} | {c[1]} | {r[2][1]:.4f} "
              f"| {f(r[0][3], 4)} / {f(r[1][3], 4)} | {gate} |")


if __name__ == "__main__":
    main()
