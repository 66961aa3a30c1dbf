#!/usr/bin/env python3
"""The first sloshing mode (cases/mechanism/standing-wave.toml) against linear wave theory.

Usage: standing_wave.py RUN_DIR [--period-tol PCT] [--min-kept RATIO]

The fit of tools/standing_wave.py (eta = m + e^(-g t) (c cos w t + s sin w t) at the gauge
beside the left wall, 0 .. 3 s) against omega^2 = g k tanh(k h), k = pi / L: T = 0.579 s, and
no decay (the viscous one is 3e-4 1/s). Required: the fitted period within --period-tol
(default 3 %: the wave's steepness k a = 0.2 shifts a standing wave's period by O((k a)^2),
about 1-2 %, from the linear one), and the amplitude kept per period at least --min-kept
(default 0.9: the fit's decay grid is 0.05 1/s, a ratio step of 3 % per period; the
pressure_gradient = "corrected" run keeps 0.97, "sum" 0.41: docs/history/c1-mechanism.md).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import standing_wave as sw  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--period-tol", type=float, default=3.0)
    ap.add_argument("--min-kept", type=float, default=0.9)
    a = ap.parse_args()
    period, decay, kept, rms, amplitude = sw.fit(a.run)
    error = 100.0 * (period / sw.T_LIN - 1.0)
    print(f"linear theory T = {sw.T_LIN:.4f} s; fitted T = {period:.4f} s ({error:+.1f} %), "
          f"decay {decay:.2f} 1/s, amplitude kept per period {kept:.3f}, "
          f"amplitude {1000 * amplitude:.1f} mm, rms misfit {1000 * rms:.1f} mm")
    failures = []
    if abs(error) > a.period_tol:
        failures.append(f"period {error:+.1f} % from linear theory (tolerance {a.period_tol} %)")
    if kept < a.min_kept:
        failures.append(f"amplitude kept per period {kept:.3f} < {a.min_kept}")
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
