#!/usr/bin/python3
"""The two senses of a grating's slats, for both orientations: docs/geometry/slat-sense.png.

  plot_slat_sense.py GREENMPS [--out FILE.png] [--work DIR]

Runs `GREENMPS check` on cases/green-water/c1-grating-{horizontal,vertical}-040.toml with
green_water.protection.slat_angle = 45 and 135 (the defaults: 135 horizontal, 45 vertical;
studies/slats.toml ran the other sense), and draws
the initial particles near the bow edge, one panel per case: what `slat_angle` changes.
Run it with Debian's /usr/bin/python3 (python3-vtk9, python3-numpy, python3-matplotlib).
"""
import argparse
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from vtk.numpy_interface import dataset_adapter as dsa  # noqa: E402
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BOW_X, DECK_Y = 0.80, 0.15          # SPEC §3: bow edge and deck height of the shipped cases
PANELS = [  # (orientation, angle, what it does to the water passing between the slats)
    ("horizontal", 45, "run-up turned towards the deck"),
    ("horizontal", 135, "run-up turned back to sea"),
    ("vertical", 45, "flow through turned down onto the deck"),
    ("vertical", 135, "flow through turned up, over the deck"),
]
DEFAULT = {"horizontal": 135, "vertical": 45}  # src/case_config.hpp, kSlatAngle*
STYLE = [(2, "dummy", "#b0b0b0"), (1, "wall", "#202020"), (0, "fluid", "#1f6fd1")]


def particles(greenmps, orientation, angle, work):
    out = os.path.join(work, f"{orientation}-{angle}")
    case = os.path.join(ROOT, "cases", "green-water", f"c1-grating-{orientation}-040.toml")
    subprocess.run([greenmps, "check", case, "--out", out, "--set",
                    f"green_water.protection.slat_angle={angle}"],
                   check=True, stdout=subprocess.DEVNULL)
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(os.path.join(out, "initial.vtu"))
    reader.Update()
    grid = dsa.WrapDataObject(reader.GetOutput())
    return np.asarray(grid.Points)[:, :2], np.asarray(grid.PointData["kind"])


def main():
    ap = argparse.ArgumentParser(prog="plot_slat_sense", description=__doc__.split("\n")[1])
    ap.add_argument("greenmps", help="the greenmps binary")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "geometry", "slat-sense.png"))
    ap.add_argument("--work", help="folder for the check runs (default: a temporary one)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.work or tmp
        fig, axes = plt.subplots(2, 2, figsize=(12, 8.2))
        for ax, (orientation, angle, what) in zip(axes.flat, PANELS):
            xy, kind = particles(args.greenmps, orientation, angle, work)
            if orientation == "horizontal":
                box = (BOW_X - 0.047, BOW_X + 0.03, DECK_Y - 0.036, DECK_Y + 0.002)
            else:
                box = (BOW_X - 0.02, BOW_X + 0.03, DECK_Y - 0.008, DECK_Y + 0.045)
            near = ((xy[:, 0] > box[0]) & (xy[:, 0] < box[1]) &
                    (xy[:, 1] > box[2]) & (xy[:, 1] < box[3]))
            for code, name, colour in STYLE:
                sel = near & (kind == code)
                ax.scatter(xy[sel, 0], xy[sel, 1], s=6, c=colour, label=name, linewidths=0)
            default = " (default)" if angle == DEFAULT[orientation] else ""
            ax.set_title(f"{orientation}, slat_angle = {angle}{default}: {what}", fontsize=10)
            ax.set_xlim(box[0], box[1])
            ax.set_ylim(box[2], box[3])
            ax.set_aspect("equal")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
        axes[0, 0].legend(loc="lower left", fontsize=8, markerscale=2)
        fig.suptitle("C1 grating, lb = 0.040 m, h1/l0 = 85: the bow edge at x = 0.80 m, deck at "
                     "y = 0.15 m, the sea to the left")
        fig.tight_layout()
        fig.savefig(args.out, dpi=110)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
