#!/usr/bin/python3
"""Integrals of a green-water run's series over 0..T (for runs stopped before t_f): the wall
impulse int Fx(a0) dt, int p_c0 dt, the mean embarked volume (1/(T - t0)) int V dt from the
onset t0 (V > 0), the largest 50 ms mean of the downward deck force, and the largest |Fx| on a0.
Usage: window_integrals.py T RUN_DIR [...]"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "validation"))
from series import read_series  # noqa: E402


def integ(ts, ys, t_end, t0=0.0):
    return sum(0.5 * (ys[k] + ys[k - 1]) * (ts[k] - ts[k - 1])
               for k in range(1, len(ts)) if t0 < ts[k] <= t_end + 1e-9)


def main():
    T = float(sys.argv[1])
    print(f"| run | ∫ Fx a0 dt 0–{T} s [N s/m] | ∫ p_c0 dt 0–{T} s [N s/m²] | V_m t0–{T} s [m²] (t0) "
          "| deck peak, 50 ms [N/m] | largest Fx a0 [N/m] |")
    print("|---|---|---|---|---|---|")
    for run in sys.argv[2:]:
        s = os.path.join(run, "series")
        _, w = read_series(os.path.join(s, "wall_a0.csv"))
        _, p = read_series(os.path.join(s, "pressure_c0.csv"))
        _, v = read_series(os.path.join(s, "volume_r0.csv"))
        _, d = read_series(os.path.join(s, "deck_b0.csv"))
        t0 = next((t for t, x in zip(v[0], v[1]) if x > 0), None)
        vm = integ(v[0], v[1], T, t0) / (T - t0) if t0 is not None else 0.0
        fy = d[2]
        best = 0.0
        for k in range(len(d[0])):
            if d[0][k] > T:
                break
            win = [fy[j] for j in range(max(0, k - 25), min(len(fy), k + 25))]
            best = min(best, sum(win) / len(win))
        fmax = max(abs(x) for t, x in zip(w[0], w[1]) if t <= T)
        print(f"| {os.path.basename(run.rstrip('/'))} | {integ(w[0], w[1], T):.3f} "
              f"| {integ(p[0], p[1], T):.1f} | {vm:.3e} ({t0:.3f}) | {best:.1f} | {fmax:.1f} |")


if __name__ == "__main__":
    main()
