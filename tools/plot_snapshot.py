#!/usr/bin/python3
"""Picture of greenmps snapshots without ParaView: fluid particles coloured by a field.

  plot_snapshot.py RUN_DIR --time T [--time T2 ...] [--field pressure] [--out FILE.png]
                   [--xlim X0 X1] [--ylim Y0 Y1] [--vmax V]

Reads RUN_DIR/vtk/particles.pvd, takes the snapshot nearest each requested time, and draws
the fluid particles coloured by the point array FIELD (pressure [Pa] or speed [m/s], the
magnitude of "velocity") over the walls in grey, one panel per time. Default output
RUN_DIR/snapshot.png. Run with Debian's /usr/bin/python3 (python3-vtk9, python3-matplotlib).
"""
import argparse
import os
import sys
import xml.etree.ElementTree as ET

PROG = "plot_snapshot"


def fail(message):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(1)


def snapshots(run_dir):
    pvd = os.path.join(run_dir, "vtk", "particles.pvd")
    if not os.path.exists(pvd):
        fail(f"{pvd}: no such file (was the run written with snapshots?)")
    out = []
    for ds in ET.parse(pvd).getroot().iter("DataSet"):
        out.append((float(ds.get("timestep")), os.path.join(run_dir, "vtk", ds.get("file"))))
    if not out:
        fail(f"{pvd}: lists no snapshot")
    return out


def read(path, field):
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    n = grid.GetNumberOfPoints()
    if n == 0:
        fail(f"{path}: no particles")
    xy = vtk_to_numpy(grid.GetPoints().GetData()).reshape(n, 3)[:, :2]
    pd = grid.GetPointData()
    kind = vtk_to_numpy(pd.GetArray("kind")).reshape(-1)
    if field == "speed":
        v = vtk_to_numpy(pd.GetArray("velocity")).reshape(n, -1)
        value = np.sqrt((v[:, :2] ** 2).sum(axis=1))
    else:
        arr = pd.GetArray(field)
        if arr is None:
            fail(f"{path}: no point array \"{field}\"")
        value = vtk_to_numpy(arr).reshape(-1).astype(float)
    return xy, kind, value


def main():
    ap = argparse.ArgumentParser(prog=PROG)
    ap.add_argument("run_dir")
    ap.add_argument("--time", type=float, action="append", required=True)
    ap.add_argument("--field", default="pressure", help="pressure (default) or speed")
    ap.add_argument("--out")
    ap.add_argument("--xlim", type=float, nargs=2)
    ap.add_argument("--ylim", type=float, nargs=2)
    ap.add_argument("--vmax", type=float)
    a = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np  # noqa: F401
        import vtk  # noqa: F401
    except ImportError as exc:
        fail(f"{exc}: run with Debian's /usr/bin/python3 (python3-vtk9, python3-matplotlib)")
    snaps = snapshots(a.run_dir)
    import tomllib
    with open(os.path.join(a.run_dir, "case.toml"), "rb") as f:
        l0 = tomllib.load(f)["particles"]["spacing"]
    unit = "Pa" if a.field == "pressure" else "m/s" if a.field == "speed" else ""
    fig, axes = plt.subplots(len(a.time), 1, figsize=(7.5, 2.5 * len(a.time)), squeeze=False)
    for ax, t in zip(axes[:, 0], a.time):
        ts, path = min(snaps, key=lambda s: abs(s[0] - t))
        xy, kind, value = read(path, a.field)
        solid = kind != 0
        fluid = kind == 0
        # The walls frame the picture (spray far above them would shrink it); squares one
        # spacing wide so the water reads as a continuum.
        xlim = a.xlim or (xy[solid, 0].min() - l0, xy[solid, 0].max() + l0)
        ylim = a.ylim or (xy[solid, 1].min() - l0, xy[solid, 1].max() + l0)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        fig.canvas.draw()
        points_per_m = ax.get_window_extent().width * 72.0 / fig.dpi / (xlim[1] - xlim[0])
        size = (l0 * points_per_m) ** 2
        ax.scatter(xy[solid, 0], xy[solid, 1], s=size, c="0.55", marker="s", linewidths=0)
        sc = ax.scatter(xy[fluid, 0], xy[fluid, 1], s=size, c=value[fluid], cmap="viridis",
                        marker="s", linewidths=0, vmin=0.0, vmax=a.vmax)
        ax.set_title(f"t = {ts:.3f} s", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        fig.colorbar(sc, ax=ax, label=f"{a.field} [{unit}]", shrink=0.8)
    fig.tight_layout()
    out = a.out or os.path.join(a.run_dir, "snapshot.png")
    fig.savefig(out, dpi=130)
    print(f"{PROG}: wrote {out}")


if __name__ == "__main__":
    main()
