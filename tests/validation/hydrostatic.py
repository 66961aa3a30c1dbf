#!/usr/bin/env python3
"""Hydrostatic validation of a still-water run (SPEC §4, §6; issue: hydrostatic case).

Usage: hydrostatic.py RUN_DIR [--depth 0.12] [--width 0.5] [--probe-y 0.01] [--after 0.5]
                      [--end T] [--table OUT.md] [--plot OUT.png]

Checks, over t >= after (time means of the 1 ms series):
  pressure_bottom within 3 % of rho g (H - y_probe);
  wall_right Fx within 5 % of rho g H^2 / 2;
  floor Fy within 3 % of -rho g H * width;
  max fluid speed (log.txt) below 1 % of sqrt(g H), and not growing: the least-squares
  trend of ln(largest speed per 0.05 s window) over t >= after has no significant rise
  (its slope minus two standard errors, widened for the windows' correlation, is not above
  0; speed_trend below says why; a run with under 10 windows is not tested and fails);
and reports the pressure smoothness: the standard deviation of pressure among fluid
particles at equal depth (rows of the final snapshot), relative to rho g H.
"""
import argparse
import math
import os
import sys
import tomllib
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from series import read_series  # noqa: E402


def mean_after(path, column, after, until=float("inf")):
    _, cols = read_series(path)
    vals = [v for t, v in zip(cols[0], cols[column]) if after <= t <= until]
    return sum(vals) / len(vals), min(vals), max(vals)


def log_speeds(path):
    """Per step: time, largest fluid speed and where that particle is ((x, y) from log.txt's
    fastest_x, fastest_y columns; None in a log written before they existed)."""
    ts, speeds, where = [], [], []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                continue
            parts = line.split()
            ts.append(float(parts[1]))
            speeds.append(float(parts[7]))
            where.append((float(parts[9]), float(parts[10])) if len(parts) >= 11 else None)
    return ts, speeds, where


MIN_WINDOWS = 10  # fewer (a run under 1 s after `after`) and the trend is not tested


def speed_trend(ts, speeds, after, width=0.05, end=None):
    """Growth of the largest fluid speed: the least-squares line through ln(max per window).

    Returns (slope b [1/s], its standard error se, number of windows). Growing means
    b - 2 se > 0. The largest speed of still water is the extreme of a noisy field: two
    maxima (the last quarter's against the first's, the check used before 2026-12-24)
    differ either way by chance, and a motion that does not change 'grows' by that test
    about half the time; a line through every window's maximum tells a rise from that
    scatter. The windows' maxima are correlated (lag-one correlation 0.25-0.7 at 0.05 s in
    the runs of docs/validation.md, a correlation time of 0.04-0.14 s), which the plain
    least-squares se ignores: it called a stationary AR(1) series of that kind growing in
    10-15 % of draws. se is therefore widened by sqrt((1 + r) / (1 - r)), r the lag-one
    correlation of the residuals (0 <= r <= 0.9), the AR(1) correction of a trend's
    variance: tests/python/test_speed_trend.py measures its false 'growing' rate on such
    series and that it finds a real rise. Only whole windows up to `end` (default: the
    last time) count; a window with no positive speed is left out."""
    end = ts[-1] if end is None else end
    n_full = int((end - after) / width + 1e-9)
    peaks = [0.0] * max(n_full, 0)
    for t, v in zip(ts, speeds):
        k = int((t - after) / width) if t >= after else -1
        if 0 <= k < n_full:
            peaks[k] = max(peaks[k], v)
    pts = [(after + (k + 0.5) * width, math.log(v)) for k, v in enumerate(peaks) if v > 0]
    n = len(pts)
    if n < 3:
        return 0.0, float("inf"), n
    mx = sum(x for x, _ in pts) / n
    my = sum(y for _, y in pts) / n
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    b = sum((x - mx) * (y - my) for x, y in pts) / sxx
    e = [y - my - b * (x - mx) for x, y in pts]
    res = sum(v * v for v in e)
    r = sum(e[k] * e[k + 1] for k in range(n - 1)) / res if res > 0 else 0.0
    r = min(max(r, 0.0), 0.9)
    return b, math.sqrt(res / (n - 2) / sxx * (1 + r) / (1 - r)), n


def row_spread(run_dir, rho_g_h):
    """Largest std of fluid pressure in a row below the surface layer, relative to rho g H."""
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    pvd = ET.parse(os.path.join(run_dir, "vtk", "particles.pvd"))
    last = pvd.getroot().findall(".//DataSet")[-1].get("file")
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(os.path.join(run_dir, "vtk", last))
    reader.Update()
    out = reader.GetOutput()
    x = vtk_to_numpy(out.GetPoints().GetData())
    kind = vtk_to_numpy(out.GetPointData().GetArray("kind"))
    p = vtk_to_numpy(out.GetPointData().GetArray("pressure"))
    surface = vtk_to_numpy(out.GetPointData().GetArray("surface"))
    fluid = (kind == 0) & (surface == 0)
    y = x[fluid, 1]
    pf = p[fluid]
    if len(y) == 0:
        return float("nan"), 0
    # Particles stay near their rows in still water: bin by y in rows of the case's spacing,
    # or of the fitted hexagonal rows, h = H / round(H / (0.9306 l0)) (src/case/packing.hpp; the
    # median gap of the rearranged y values is finer than a row and splits rows).
    with open(os.path.join(run_dir, "case.toml"), "rb") as f:
        case = tomllib.load(f)
    row = case["particles"]["spacing"]
    if case["particles"].get("packing") == "hexagonal":
        box = case["fluid"][0]["box"]
        height = box["max"][1] - box["min"][1]
        row = height / round(height / (0.9306048591020996 * row))
    bins = np.round((y - y.min()) / row).astype(int)
    worst = 0.0
    rows = 0
    top = bins.max()
    for b in range(0, top - 1):  # skip the top two rows (surface layer)
        sel = bins == b
        if sel.sum() < 5:
            continue
        rows += 1
        worst = max(worst, float(np.std(pf[sel])) / rho_g_h)
    return worst, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--depth", type=float, default=0.12)
    ap.add_argument("--width", type=float, default=0.5)
    ap.add_argument("--probe-y", type=float, default=0.01)
    ap.add_argument("--after", type=float, default=0.5)
    ap.add_argument("--end", type=float, default=float("inf"),
                    help="check the run as if it had ended at END s (a window of a longer run)")
    ap.add_argument("--rho", type=float, default=1001.0)
    ap.add_argument("--g", type=float, default=9.81)
    ap.add_argument("--table")
    ap.add_argument("--plot")
    ap.add_argument("--open", action="append", default=[],
                    help="a criterion known not to be met yet (reported, not asserted): speed")
    a = ap.parse_args()
    H, rho, g = a.depth, a.rho, a.g
    s = os.path.join(a.run_dir, "series")
    checks = []

    def check(name, value, expected, tol):
        err = abs(value - expected) / abs(expected)
        checks.append((name, value, expected, err, tol, err <= tol))

    p_mean, p_lo, p_hi = mean_after(os.path.join(s, "pressure_bottom.csv"), 1, a.after, a.end)
    check("pressure_bottom p [Pa]", p_mean, rho * g * (H - a.probe_y), 0.03)
    fx, _, _ = mean_after(os.path.join(s, "wall_right.csv"), 1, a.after, a.end)
    check("wall_right Fx [N/m]", fx, rho * g * H * H / 2, 0.05)
    fy, _, _ = mean_after(os.path.join(s, "floor.csv"), 2, a.after, a.end)
    check("floor Fy [N/m]", fy, -rho * g * H * a.width, 0.03)

    ts, speeds, where = log_speeds(os.path.join(a.run_dir, "log.txt"))
    ts, speeds, where = zip(*[(t, v, w) for t, v, w in zip(ts, speeds, where) if t <= a.end])
    settled = [(t, v) for t, v in zip(ts, speeds) if t >= a.after]
    vmax = max(v for _, v in settled)
    fastest = max((k for k, t in enumerate(ts) if t >= a.after), key=lambda k: speeds[k])
    limit = 0.01 * math.sqrt(g * H)
    span = settled[-1][0] - settled[0][0]
    first = max(v for t, v in settled if t <= settled[0][0] + span / 4)
    last = max(v for t, v in settled if t >= settled[-1][0] - span / 4)
    spread, rows = row_spread(a.run_dir, rho * g * H)

    lines = ["| quantity | greenmps | reference | error | tolerance | result |",
             "|---|---|---|---|---|---|"]
    for name, v, ref, err, tol, ok in checks:
        lines.append(f"| {name} (mean, t >= {a.after} s) | {v:.4g} | {ref:.4g} | "
                     f"{100 * err:.2f} % | {100 * tol:.0f} % | {'pass' if ok else 'FAIL'} |")
    ok_speed = vmax < limit
    slope, se, windows = speed_trend(ts, speeds, a.after)
    tested = windows >= MIN_WINDOWS
    ok_growth = tested and slope - 2 * se <= 0
    lines.append(f"| max fluid speed [m/s], t >= {a.after} s | {vmax:.3g} | < {limit:.3g} "
                 f"(1 % of sqrt(gH)) | | | {'pass' if ok_speed else 'FAIL'} |")
    g_lo, g_hi = (math.exp((slope + k * se) * span) for k in (-2, 2))
    lines.append(f"| max speed trend over t >= {a.after} s ({windows} windows of 0.05 s): "
                 f"factor over the {span:.3g} s | {math.exp(slope * span):.3g} "
                 f"(95 %: {g_lo:.3g} .. {g_hi:.3g}) | not growing (low end <= 1) | | | "
                 f"{'pass' if ok_growth else 'FAIL' if tested else 'not tested: too short'} |")
    lines.append(f"| max speed, first vs last quarter [m/s] | {first:.3g} vs {last:.3g} | "
                 f"(reported) | | | |")
    lines.append(f"| pressure std at equal depth / (rho g H), worst of {rows} rows | "
                 f"{spread:.4f} | (reported) | | | |")
    print("\n".join(lines))
    print(f"pressure_bottom range after {a.after} s: {p_lo:.1f} .. {p_hi:.1f} Pa")
    if where[fastest]:
        x, y = where[fastest]
        print(f"largest speed after {a.after} s: {speeds[fastest]:.3g} m/s at "
              f"t = {ts[fastest]:.4g} s, the particle at ({x:.4f}, {y:.4f}) m, "
              f"{1000 * (H - y):.1f} mm below the still surface")
    if a.table:
        with open(a.table, "w") as f:
            f.write("\n".join(lines) + "\n")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        for ax, (fname, col, ref, label) in zip(axes, [
                ("pressure_bottom.csv", 1, rho * g * (H - a.probe_y), "p bottom [Pa]"),
                ("wall_right.csv", 1, rho * g * H * H / 2, "Fx right wall [N/m]"),
                ("floor.csv", 2, -rho * g * H * a.width, "Fy floor [N/m]")]):
            _, cols = read_series(os.path.join(s, fname))
            ax.plot(cols[0], cols[col], lw=0.8, label="greenmps")
            ax.axhline(ref, color="k", ls="--", lw=1, label="hydrostatic")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="lower right")
        axes[-1].set_xlabel("time [s]")
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
    failed = [c[0] for c in checks if not c[5]]
    if not ok_speed:
        if "speed" in a.open:
            print("OPEN: max fluid speed above 1 % of sqrt(gH) (known gap, reported only)")
        else:
            failed.append("max speed")
    if not ok_growth:
        failed.append("speed growth")
    if failed:
        print("FAIL: " + ", ".join(failed))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
