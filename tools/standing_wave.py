#!/usr/bin/python3
"""Standing wave (cases/mechanism/standing-wave.toml) against linear wave theory.

Usage: standing_wave.py RUN_DIR [RUN_DIR ...]
From the gauge next to the left wall (series "left", an antinode; 10 ms running mean): the
fit eta = m + e^(-g t) (c cos w t + s sin w t) over 0..3 s (period 2 pi / w, decay rate g), the half-amplitude
(max - min) / 2 in each window of one linear period, and the mean level over the last window. Reference: omega^2 =
g k tanh(k h), k = pi / L (L = 0.24 m, h = 0.12 m): T = 0.5790 s; no decay (viscous 3e-4 1/s).
"""
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "validation"))
from series import read_series  # noqa: E402

L, H, G = 0.24, 0.12, 9.81
K = math.pi / L
T_LIN = 2 * math.pi / math.sqrt(G * K * math.tanh(K * H))


def analyse(run, name="left"):
    _, cols = read_series(os.path.join(run, "series", name + ".csv"))
    ts, ys = cols[0], cols[1]
    # 10 ms running mean against the particle-size steps of the gauge
    sm = []
    for k in range(len(ts)):
        w = [ys[j] for j in range(max(0, k - 2), min(len(ts), k + 3))]
        sm.append(sum(w) / len(w))
    # half-amplitude (max - min) / 2 in each window of one linear period
    amps = []
    n = int(ts[-1] / T_LIN)
    for k in range(n):
        v = [y for t, y in zip(ts, sm) if k * T_LIN <= t < (k + 1) * T_LIN]
        amps.append(0.5 * (max(v) - min(v)))
    # the first trough (near T/2) and the crest after it (near T): the period from them
    v = [(y, t) for t, y in zip(ts, sm) if 0.25 * T_LIN <= t <= 0.75 * T_LIN]
    t_trough = min(v)[1]
    v = [(y, t) for t, y in zip(ts, sm) if t_trough + 0.25 * T_LIN <= t <= t_trough + 0.75 * T_LIN]
    t_crest = max(v)[1]
    mean_last = sum(y for t, y in zip(ts, sm) if t >= (n - 1) * T_LIN) / max(
        1, sum(1 for t in ts if t >= (n - 1) * T_LIN))
    return 2 * (t_crest - t_trough), t_trough, t_crest, amps, mean_last


def solve3(a, b):
    """Solves the 3x3 system a x = b (Cramer)."""
    def det(m):
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    d = det(a)
    out = []
    for k in range(3):
        m = [row[:] for row in a]
        for r in range(3):
            m[r][k] = b[r]
        out.append(det(m) / d)
    return out


def fit(run, name="left", t_end=3.0):
    """Least-squares fit eta = m + e^(-g t) (c cos w t + s sin w t) over 0 <= t <= t_end, by a
    grid over (w, g) with (m, c, s) linear: returns the period 2 pi / w, the decay rate g, the
    amplitude ratio per linear period e^(-g T) and the rms residual."""
    _, cols = read_series(os.path.join(run, "series", name + ".csv"))
    data = [(t, y) for t, y in zip(cols[0], cols[1]) if t <= t_end][::2]
    best = None
    for iw in range(151):
        w = 8.0 + 0.04 * iw
        for ig in range(41):
            g = 0.05 * ig
            basis = [(1.0, math.exp(-g * t) * math.cos(w * t), math.exp(-g * t) * math.sin(w * t))
                     for t, _ in data]
            a = [[sum(b[i] * b[j] for b in basis) for j in range(3)] for i in range(3)]
            rhs = [sum(b[i] * y for b, (_, y) in zip(basis, data)) for i in range(3)]
            x = solve3(a, rhs)
            res = sum((y - (x[0] + x[1] * b[1] + x[2] * b[2])) ** 2 for b, (_, y) in zip(basis, data))
            if best is None or res < best[0]:
                best = (res, w, g, x)
    res, w, g, x = best
    return 2 * math.pi / w, g, math.exp(-g * T_LIN), math.sqrt(res / len(data)), math.hypot(x[1], x[2])


def main():
    print(f"linear theory: T = {T_LIN:.4f} s (shallow water {2 * math.pi / (K * math.sqrt(G * H)):.4f}"
          " s); amplitude kept (viscous decay 3e-4 1/s); initial amplitude at the gauge 0.0148 m")
    print("| run | fitted period [s] | vs linear | fitted decay rate [1/s] | amplitude ratio per "
          "period | fitted amplitude [mm] | rms misfit [mm] | half-amplitude in periods 1, 2, 3, ... [mm] "
          "| mean level, last period [m] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for run in sys.argv[1:]:
        _, _, _, amps, mean = analyse(run)
        T, g, ratio, rms, amp = fit(run)
        print(f"| {os.path.basename(run.rstrip('/'))} | {T:.4f} | {100 * (T / T_LIN - 1):+.1f} % "
              f"| {g:.2f} | {ratio:.3f} | {1000 * amp:.1f} | {1000 * rms:.1f} "
              f"| {', '.join(f'{1000 * a:.1f}' for a in amps)} | {mean:.4f} |")


if __name__ == "__main__":
    main()
