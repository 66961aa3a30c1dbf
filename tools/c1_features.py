#!/usr/bin/python3
"""C1 features issue 43 compares with the VOF: deck b0 peaks (10 ms mean of Fy, the two largest
downward peaks at least 0.15 s apart), the first load on a0 (|Fx| > 0.5 N/m), the largest eta at
WP0 and its time, the start of shipping (V_R0 > 0). Usage: c1_features.py RUN_DIR [...]
VOF (issue 43): deck -22.6 N/m at 0.76 s and -23.6 at 1.03 s; a0 first load 0.76 s; WP0 0.164 m
at 0.52 s; shipping from 0.52 s; the integral of p_c0 over 0-1.3 s 62.9 N s/m2."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "validation"))
from series import read_series  # noqa: E402


def mean10(ts, ys):
    out = []
    for k in range(len(ts)):
        w = [ys[j] for j in range(max(0, k - 5), min(len(ts), k + 5))]
        out.append(sum(w) / len(w))
    return out


def main():
    print("| run | deck peaks (10 ms) [N/m] (t) | first load on a0 [s] | largest η WP0 [m] (t) "
          "| shipping from [s] | ∫ p_c0 dt 0–1.3 s [N s/m²] |")
    print("|---|---|---|---|---|---|")
    for run in sys.argv[1:]:
        s = os.path.join(run, "series")
        h, c = read_series(os.path.join(s, "deck_b0.csv"))
        fy = mean10(c[0], c[h.index(next(x for x in h if x.startswith("Fy")))])
        ts = c[0]
        peaks = []
        order = sorted(range(len(ts)), key=lambda k: fy[k])
        for k in order:
            if ts[k] > 1.3:
                continue
            if all(abs(ts[k] - ts[j]) > 0.15 for j in peaks):
                peaks.append(k)
            if len(peaks) == 2:
                break
        peaks.sort()
        h, c = read_series(os.path.join(s, "wall_a0.csv"))
        fx = c[h.index(next(x for x in h if x.startswith("Fx")))]
        first = next((t for t, v in zip(c[0], fx) if abs(v) > 0.5), None)
        h, c = read_series(os.path.join(s, "wave_wp0.csv"))
        k = max((k for k in range(len(c[0])) if c[0][k] <= 1.3), key=lambda k: c[1][k])
        h2, c2 = read_series(os.path.join(s, "volume_r0.csv"))
        ship = next((t for t, v in zip(c2[0], c2[1]) if v > 0), None)
        h3, c3 = read_series(os.path.join(s, "pressure_c0.csv"))
        ip = sum(0.5 * (c3[1][k] + c3[1][k - 1]) * (c3[0][k] - c3[0][k - 1])
                 for k in range(1, len(c3[0])) if c3[0][k] <= 1.3 + 1e-9)
        pk = ", ".join(f"{fy[j]:.1f} ({ts[j]:.2f})" for j in peaks)
        print(f"| {os.path.basename(run.rstrip('/'))} | {pk} | {first if first is None else f'{first:.3f}'} "
              f"| {c[1][k]:.3f} ({c[0][k]:.2f}) | {ship if ship is None else f'{ship:.3f}'} | {ip:.1f} |")


if __name__ == "__main__":
    main()
