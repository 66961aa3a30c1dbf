#!/usr/bin/env python3
"""The growth check of tests/validation/hydrostatic.py (speed_trend) on synthetic series.

The largest fluid speed per 0.05 s window of still water, in the runs of docs/validation.md,
scatters by about 0.25 in ln (its residual about a fitted line) with a lag-one correlation of
0.25-0.7 between windows (a correlation time of 0.04-0.14 s). Synthetic ln-maxima of that
kind, a stationary AR(1) series with lag-one correlation phi and standard deviation 0.25 over
the 30 windows of 0.5-2 s, must be called growing rarely, and a rise the check is there for
must be found:
  - stationary, phi = 0.5 (the runs' median): growing in at most 10 % of 2 000 draws (the
    95 % test's nominal 2.5 % one-sided, with room for the AR(1) correction's own error in
    30 points; measured 5.5 %), and at phi = 0.7 at most 15 % (measured 9.2 %);
  - a rise by a factor 3 over the 1.5 s (the motion after a damped release climbs back by
    about 2-3): found in at least 90 % of 500 draws (measured 97.4 %);
  - an instability, a factor 50 in 1.5 s (the surface flags frozen: 0.013 to 0.67 m/s in
    2.4 s, docs/history/hydrostatics.md): found in every draw;
  - fewer than MIN_WINDOWS windows: hydrostatic.py does not call it tested.
The draws are seeded: the rates are the same at every run.
"""
import math
import os
import random
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "validation"))
from hydrostatic import MIN_WINDOWS, speed_trend  # noqa: E402

WIDTH, AFTER, N = 0.05, 0.5, 30


def draw(rng, phi, factor, sd=0.25):
    """One series: per window one speed, at the window's centre, exp(AR(1) + rise)."""
    x = rng.gauss(0.0, sd)
    ts, speeds = [], []
    for k in range(N):
        x = phi * x + math.sqrt(1 - phi * phi) * rng.gauss(0.0, sd)
        t = AFTER + (k + 0.5) * WIDTH
        ts.append(t)
        speeds.append(0.005 * math.exp(x + math.log(factor) * (k + 0.5) / N))
    return ts, speeds


def growing_rate(seed, count, phi, factor):
    rng = random.Random(seed)
    hits = 0
    for _ in range(count):
        ts, speeds = draw(rng, phi, factor)
        b, se, n = speed_trend(ts, speeds, AFTER, end=AFTER + N * WIDTH)
        assert n == N, n
        hits += b - 2 * se > 0
    return hits / count


def main():
    failures = []
    cases = [("stationary, phi = 0.5", 1, 2000, 0.5, 1.0, lambda r: r <= 0.10),
             ("stationary, phi = 0.7", 2, 2000, 0.7, 1.0, lambda r: r <= 0.15),
             ("a rise by 3", 3, 500, 0.5, 3.0, lambda r: r >= 0.90),
             ("an instability, 50", 4, 200, 0.5, 50.0, lambda r: r == 1.0)]
    for name, seed, count, phi, factor, ok in cases:
        rate = growing_rate(seed, count, phi, factor)
        print(f"{name}: called growing in {100 * rate:.1f} % of {count} draws")
        if not ok(rate):
            failures.append(name)
    ts, speeds = draw(random.Random(5), 0.5, 1.0)
    _, _, n = speed_trend(ts[:MIN_WINDOWS - 1], speeds[:MIN_WINDOWS - 1], AFTER,
                          end=AFTER + (MIN_WINDOWS - 1) * WIDTH)
    print(f"{MIN_WINDOWS - 1} windows: {n} counted, under MIN_WINDOWS = {MIN_WINDOWS}")
    if n >= MIN_WINDOWS:
        failures.append("a short run counted as tested")
    for f in failures:
        print("FAIL", f)
    print("PASS" if not failures else "FAIL")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
