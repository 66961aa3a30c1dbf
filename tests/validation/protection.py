#!/usr/bin/python3
"""A protection changes the load on the protected wall the way the paper reports (issue 3).

Usage: protection.py REFERENCE_RUN PROTECTED_RUN --min-reduction PERCENT [--table OUT.md]

Computes the force impulse on a0, I_F = ∫_0^{t_f} Fx dt (t_f = 1.3 s for C1, 1.7 s for C4,
paper §6.3; tools/report/metrics.py), of both runs and requires the protected run's
reduction (|ref| − |value|) / |ref| to be at least PERCENT. The CTest use: C1 with the solid
vertical plate of lb = 0.075 m, which the paper reports removes the C1 impulse on the wall
(100 %); "nearly removes" is asserted as at least 90 %.
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
sys.path.insert(0, HERE)
from report import metrics as rm  # noqa: E402
from series import read_series  # noqa: E402


def wall_impulse(run_dir):
    with open(os.path.join(run_dir, "provenance.json")) as f:
        prov = json.load(f)
    if prov.get("status") != "completed":
        sys.exit(f"FAIL: {run_dir} did not complete ({prov.get('status')})")
    gw = prov["green_water"]
    event = rm.event_of(gw["h0"])
    header, cols = read_series(os.path.join(run_dir, "series", "wall_a0.csv"))
    t_f = rm.T_F[event]
    return event, gw["protection"], rm.force_impulse(cols[0], cols[header.index("Fx [N/m]")], t_f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("reference")
    ap.add_argument("protected")
    ap.add_argument("--min-reduction", type=float, required=True)
    ap.add_argument("--table")
    a = ap.parse_args()
    ev_ref, prot_ref, ref = wall_impulse(a.reference)
    ev, prot, value = wall_impulse(a.protected)
    if ev != ev_ref or prot_ref.get("type") != "none":
        sys.exit(f"FAIL: the reference must be the same event without protection "
                 f"({ev_ref}, {prot_ref}) vs ({ev}, {prot})")
    red = rm.reduction(ref, value)
    ok = red is not None and red >= a.min_reduction
    label = f"{prot['type']} {prot.get('orientation', '')} lb = {prot.get('length', 0):.3f} m"
    text = ("| run | I_F on a0 [N s/m] | reduction | required |\n|---|---|---|---|\n"
            f"| {ev} no protection | {ref:.4g} | | |\n"
            f"| {ev} {label} | {value:.4g} | {red:.1f} % | ≥ {a.min_reduction:g} % "
            f"{'(pass)' if ok else '(FAIL)'} |\n")
    print(text)
    if a.table:
        with open(a.table, "w") as f:
            f.write(text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
