#!/usr/bin/python3
"""Still water in the green-water geometry (issue 3; cases/green-water-still.toml).

Usage: still_water.py RUN_DIR [--after 0.5] [--table OUT.md]

With h0 = h1 the water stands still at h1 below the deck. Checks:
  structure   Fx, the force on the structure's front face wetted to h1, time mean over
              t >= after within 5 % of rho g h1^2 / 2 per unit width (hydrostatics, SPEC §4);
  wall_a0, deck_b0, protection
              dry bodies above the water: the largest |F| over the whole run below 1 % of
              rho g h1^2 / 2 ("near zero": a single splashed particle against a0 would put
              ~rho g l0 * l0 ≈ 0.1-1 N/m on it, so 0.7 N/m says no water reached them).
rho and g come from the run's case.toml, h1 from provenance.json (green_water.h1).
Exit 0 when every check passes, 1 otherwise.
"""
import argparse
import json
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from series import read_series  # noqa: E402

HYDROSTATIC_TOL = 0.05  # issue 3: "matches hydrostatics within 5 %"
DRY_FRACTION = 0.01


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--after", type=float, default=0.5)
    ap.add_argument("--table")
    a = ap.parse_args()
    with open(os.path.join(a.run_dir, "case.toml"), "rb") as f:
        case = tomllib.load(f)
    with open(os.path.join(a.run_dir, "provenance.json")) as f:
        prov = json.load(f)
    rho = case["physics"]["density"]
    g = -case["physics"]["gravity"][1]
    h1 = prov["green_water"]["h1"]
    expected = rho * g * h1 * h1 / 2.0
    series = os.path.join(a.run_dir, "series")
    rows, failed = [], False

    header, cols = read_series(os.path.join(series, "structure.csv"))
    fx = [v for t, v in zip(cols[0], cols[header.index("Fx [N/m]")]) if t >= a.after]
    mean = sum(fx) / len(fx)
    err = (mean - expected) / expected
    ok = abs(err) <= HYDROSTATIC_TOL
    failed |= not ok
    rows.append(("structure Fx (front face, wetted to h1)", f"{mean:.2f} N/m",
                 f"{expected:.2f} N/m (rho g h1²/2)", f"{err * 100:+.2f} %",
                 f"±{HYDROSTATIC_TOL * 100:g} %", ok))
    limit = DRY_FRACTION * expected
    for probe in ("wall_a0", "deck_b0", "protection"):
        header, cols = read_series(os.path.join(series, probe + ".csv"))
        peak = max(abs(v) for k in range(1, len(header)) for v in cols[k])
        ok = peak <= limit
        failed |= not ok
        rows.append((f"{probe} max |F| (dry body)", f"{peak:.3g} N/m", "0", "–",
                     f"≤ {limit:.2f} N/m", ok))
    lines = ["| quantity | greenmps | reference | error | tolerance | pass |",
             "|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(str(c) if not isinstance(c, bool) else ("yes" if c else "**no**")
                                for c in r) + " |" for r in rows]
    text = "\n".join(lines) + "\n"
    print(text)
    if a.table:
        with open(a.table, "w") as f:
            f.write(text)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
