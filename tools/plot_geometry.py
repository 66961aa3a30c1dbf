#!/usr/bin/python3
"""Picture of a greenmps initial state: particles by kind, probes and the domain.

  plot_geometry.py RUN_DIR [--out FILE.png]

Reads RUN_DIR/initial.vtu (particles; point array "kind": 0 fluid, 1 wall, 2 dummy; "body")
and RUN_DIR/case.toml (the case as run, docs/case-format.md), writes RUN_DIR/geometry.png
(or FILE.png). Particles are drawn as squares one spacing l0 wide, so the picture stays
readable at ~100k particles. Probes: pressure = red x, elevation = dashed vertical line,
volume = dashed rectangle, force = thin outline of the body's particles it integrates over
(inside its region, or the whole body), front = not drawn.

Exit 0 on success, 1 with a message on stderr when an input is missing or unreadable or a
required module (vtk, numpy, matplotlib) is not installed, 2 on bad usage.
Run it with Debian's /usr/bin/python3 (python3-vtk9, python3-numpy, python3-matplotlib).
"""
import argparse
import os
import sys

PROG = "plot_geometry"
DPI = 150
MAX_WIDTH_IN = 12.0      # figure width limit
MAX_AXES_W_IN = 10.8     # data area limits (the rest: labels, title, legend)
MAX_AXES_H_IN = 7.5
MIN_WIDTH_IN = 6.0

KIND_STYLE = [            # (kind code, legend name, colour, draw order)
    (0, "fluid", "#1f6fd1", 3),
    (1, "wall", "#262626", 2),
    (2, "dummy", "#b8b8b8", 1),
]
FORCE_COLOURS = ["#e07b00", "#c2185b", "#2e7d32", "#6a1b9a", "#00838f", "#8d6e63"]
VOLUME_COLOUR = "#7b3fbf"
ELEVATION_COLOUR = "#008a5e"
PRESSURE_COLOUR = "#e00000"
DOMAIN_COLOUR = "#707070"


def fail(message):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(1)


def import_modules():
    """Imports the hard requirements; a missing one is a clear error, not a traceback."""
    missing = []
    mods = {}
    for name in ("numpy", "vtk", "matplotlib"):
        try:
            mods[name] = __import__(name)
        except ImportError as exc:
            missing.append(f"{name} ({exc})")
    if missing:
        fail("required Python module(s) missing: " + ", ".join(missing)
             + f"; run with Debian's /usr/bin/python3 (python3-vtk9, python3-numpy, "
               f"python3-matplotlib), this is {sys.executable}")
    mods["matplotlib"].use("Agg")
    return mods


def read_case(path):
    try:
        import tomllib
    except ImportError:
        fail(f"Python {sys.version.split()[0]} has no tomllib (needs 3.11+)")
    if not os.path.isfile(path):
        fail(f"{path}: no such file (the case as run)")
    try:
        with open(path, "rb") as f:
            case = tomllib.load(f)
    except OSError as exc:
        fail(f"{path}: cannot read: {exc.strerror}")
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        fail(f"{path}: not valid TOML: {exc}")
    try:
        spacing = float(case["particles"]["spacing"])
    except (KeyError, TypeError, ValueError):
        fail(f"{path}: no numeric particles.spacing")
    if not spacing > 0:
        fail(f"{path}: particles.spacing = {spacing} must be > 0")
    return case, spacing


def read_particles(path, np, vtk):
    """Returns (xy [n,2], kind [n], body [n]) from a VTK XML UnstructuredGrid file."""
    from vtk.util.numpy_support import vtk_to_numpy
    if not os.path.isfile(path):
        fail(f"{path}: no such file (the initial particles)")
    if not os.access(path, os.R_OK):
        fail(f"{path}: not readable")
    errors = []
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.AddObserver("ErrorEvent", lambda obj, ev: errors.append(ev))
    # Keep VTK's own error window/text quiet; we report the failure ourselves.
    vtk.vtkObject.GlobalWarningDisplayOff()
    if not reader.CanReadFile(path):
        fail(f"{path}: not a VTK XML UnstructuredGrid file")
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    if errors or reader.GetErrorCode() != 0 or grid is None:
        fail(f"{path}: VTK reader reported an error (truncated or corrupt file?)")
    n = grid.GetNumberOfPoints()
    if n == 0:
        fail(f"{path}: no particles (empty, truncated or corrupt file?)")
    xy = vtk_to_numpy(grid.GetPoints().GetData()).reshape(n, 3)[:, :2].astype(float)
    pd = grid.GetPointData()
    arrays = {}
    for name in ("kind", "body"):
        arr = pd.GetArray(name)
        if arr is None:
            fail(f"{path}: no point array \"{name}\"")
        a = vtk_to_numpy(arr).reshape(-1)
        if a.shape[0] != n:
            fail(f"{path}: point array \"{name}\" has {a.shape[0]} values for {n} points")
        arrays[name] = a.astype(np.int64)
    if not np.all(np.isfinite(xy)):
        fail(f"{path}: non-finite particle coordinates")
    bad = ~np.isin(arrays["kind"], [0, 1, 2])
    if bad.any():
        fail(f"{path}: {int(bad.sum())} particle(s) with kind not in 0, 1, 2")
    return xy, arrays["kind"], arrays["body"]


def as_point(value):
    try:
        x, y = value
        return float(x), float(y)
    except (TypeError, ValueError):
        return None


def as_rect(value):
    """{min=[x,y], max=[x,y]} -> (x0, y0, x1, y1) or None."""
    if not isinstance(value, dict):
        return None
    lo, hi = as_point(value.get("min")), as_point(value.get("max"))
    if lo is None or hi is None:
        return None
    return lo[0], lo[1], hi[0], hi[1]


class Extent:
    def __init__(self):
        self.x0 = self.y0 = float("inf")
        self.x1 = self.y1 = float("-inf")

    def add(self, x0, y0, x1=None, y1=None):
        x1 = x0 if x1 is None else x1
        y1 = y0 if y1 is None else y1
        self.x0, self.y0 = min(self.x0, x0), min(self.y0, y0)
        self.x1, self.y1 = max(self.x1, x1), max(self.y1, y1)

    def add_x(self, x):
        self.x0, self.x1 = min(self.x0, x), max(self.x1, x)


def figure_size(xr, yr, legend_entries, legend_entry_w):
    """Figure (w, h) in inches whose data area has the aspect of the domain."""
    scale = min(MAX_AXES_W_IN / xr, MAX_AXES_H_IN / yr)
    axes_w, axes_h = xr * scale, yr * scale
    width = min(MAX_WIDTH_IN, max(MIN_WIDTH_IN, axes_w + 1.2))
    ncol = max(1, min(legend_entries, int((width - 0.3) // legend_entry_w)))
    rows = -(-legend_entries // ncol)
    # title (two lines) 0.6, tick labels + x label 0.55, legend rows, margins
    height = axes_h + 0.6 + 0.55 + 0.19 * rows + 0.2
    return width, height


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog=PROG, description="Plot the initial particles and probes of a greenmps run folder.")
    ap.add_argument("run_dir", metavar="RUN_DIR",
                    help="folder holding initial.vtu and case.toml (as written by greenmps check)")
    ap.add_argument("--out", metavar="FILE.png",
                    help="output picture (default RUN_DIR/geometry.png)")
    args = ap.parse_args(argv)

    if not os.path.isdir(args.run_dir):
        fail(f"{args.run_dir}: no such directory")
    mods = import_modules()
    np, vtk = mods["numpy"], mods["vtk"]
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle
    from matplotlib.transforms import ScaledTranslation

    case, spacing = read_case(os.path.join(args.run_dir, "case.toml"))
    xy, kind, body = read_particles(os.path.join(args.run_dir, "initial.vtu"), np, vtk)
    out = args.out or os.path.join(args.run_dir, "geometry.png")

    name = str(case.get("case", {}).get("name", os.path.basename(os.path.abspath(args.run_dir))))
    counts = {k: int(np.count_nonzero(kind == k)) for k in (0, 1, 2)}
    bodies = [b.get("name") for b in case.get("body", []) if isinstance(b, dict)]
    probes = [p for p in case.get("probe", []) if isinstance(p, dict)]
    half = 0.5 * spacing

    # Extent of the picture: particles (their squares), domain bounds and probe marks.
    ext = Extent()
    ext.add(xy[:, 0].min() - half, xy[:, 1].min() - half,
            xy[:, 0].max() + half, xy[:, 1].max() + half)
    domain = as_rect(case.get("domain", {})) if isinstance(case.get("domain"), dict) else None
    if domain:
        ext.add(*domain)

    # Probe geometry, resolved before plotting so that the limits can include it.
    marks = []   # (type, name, data)
    for p in probes:
        ptype, pname = p.get("type"), str(p.get("name", "?"))
        if ptype == "pressure":
            pt = as_point(p.get("point"))
            if pt:
                marks.append(("pressure", pname, pt))
                ext.add(*pt)
        elif ptype == "elevation":
            try:
                x = float(p.get("x"))
            except (TypeError, ValueError):
                continue
            marks.append(("elevation", pname, x))
            ext.add_x(x)
        elif ptype == "volume":
            r = as_rect(p.get("region"))
            if r:
                marks.append(("volume", pname, r))
                # Regions may be deliberately oversized ("everything right of x"): only the
                # part near the particles widens the view.
                cx0, cy0 = max(r[0], ext.x0 - 20 * spacing), max(r[1], ext.y0 - 20 * spacing)
                cx1, cy1 = min(r[2], ext.x1 + 20 * spacing), min(r[3], ext.y1 + 20 * spacing)
                if cx0 <= cx1 and cy0 <= cy1:
                    ext.add(cx0, cy0, cx1, cy1)
        elif ptype == "force":
            bname = p.get("body")
            if bname not in bodies:
                continue
            sel = body == bodies.index(bname)
            r = as_rect(p.get("region"))
            if r:
                sel &= ((xy[:, 0] >= r[0]) & (xy[:, 0] <= r[2])
                        & (xy[:, 1] >= r[1]) & (xy[:, 1] <= r[3]))
            if sel.any():
                pts = xy[sel]
                box = (pts[:, 0].min() - half, pts[:, 1].min() - half,
                       pts[:, 0].max() + half, pts[:, 1].max() + half)
                marks.append(("force", pname, (box, int(sel.sum()))))
            elif r:
                marks.append(("force", pname, (r, 0)))

    xr, yr = ext.x1 - ext.x0, ext.y1 - ext.y0
    size = max(xr, yr, 10 * spacing)
    pad = 0.03 * size + spacing
    xlim = (ext.x0 - pad, ext.x1 + pad)
    ylim = (ext.y0 - pad, ext.y1 + pad)
    xr, yr = xlim[1] - xlim[0], ylim[1] - ylim[0]
    # Very flat or very tall pictures: keep at least 1:8 so the axes stay usable.
    if yr < xr / 8:
        cy = 0.5 * (ylim[0] + ylim[1]); ylim = (cy - xr / 16, cy + xr / 16); yr = xr / 8
    if xr < yr / 8:
        cx = 0.5 * (xlim[0] + xlim[1]); xlim = (cx - yr / 16, cx + yr / 16); xr = yr / 8

    # Legend labels, known before the figure so that its size can leave room for them.
    labels = [f"{label} ({counts[code]})" for code, label, _, _ in KIND_STYLE if counts[code]]
    labels += ["domain"] if domain else []
    for ptype, pname, data in marks:
        if ptype == "force":
            nsel = data[1]
            labels.append(f"force {pname} ({nsel} particles{'' if nsel else ', none in region'})")
        else:
            labels.append(f"{ptype} {pname}")
    entry_w = max(len(t) for t in labels) * 0.075 + 0.65

    fig = plt.figure(figsize=figure_size(xr, yr, len(labels), entry_w), dpi=DPI,
                     layout="constrained")
    ax = fig.add_subplot()
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, color="#e4e4e4", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)

    handles = []
    scatters = []
    for code, label, colour, order in KIND_STYLE:
        m = kind == code
        if not m.any():
            continue
        sc = ax.scatter(xy[m, 0], xy[m, 1], s=1.0, marker="s", c=colour, linewidths=0,
                        rasterized=True, zorder=order)
        scatters.append(sc)
        handles.append(Line2D([], [], linestyle="none", marker="s", markersize=7,
                              markerfacecolor=colour, markeredgecolor="none",
                              label=labels[len(handles)]))

    text_box = dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.8)
    if domain:
        ax.add_patch(Rectangle((domain[0], domain[1]), domain[2] - domain[0],
                               domain[3] - domain[1], fill=False, edgecolor=DOMAIN_COLOUR,
                               linestyle=":", linewidth=1.0, zorder=4))
        handles.append(Line2D([], [], color=DOMAIN_COLOUR, linestyle=":",
                              label=labels[len(handles)]))
    fi = 0
    for ptype, pname, data in marks:
        if ptype == "pressure":
            x, y = data
            ax.plot([x], [y], linestyle="none", marker="x", color=PRESSURE_COLOUR,
                    markersize=9, markeredgewidth=2.0, zorder=8)
            ax.annotate(pname, (x, y), xytext=(6, 6), textcoords="offset points",
                        color=PRESSURE_COLOUR, fontsize=8, bbox=text_box, zorder=9)
            handles.append(Line2D([], [], linestyle="none", marker="x", color=PRESSURE_COLOUR,
                                  markersize=7, markeredgewidth=2.0, label=labels[len(handles)]))
        elif ptype == "elevation":
            ax.axvline(data, color=ELEVATION_COLOUR, linestyle="--", linewidth=1.2, zorder=7)
            ax.annotate(pname, (data, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(3, -4), textcoords="offset points", va="top", rotation=90,
                        color=ELEVATION_COLOUR, fontsize=8, bbox=text_box, zorder=9)
            handles.append(Line2D([], [], color=ELEVATION_COLOUR, linestyle="--",
                                  label=labels[len(handles)]))
        elif ptype == "volume":
            x0, y0, x1, y1 = data
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False,
                                   edgecolor=VOLUME_COLOUR, linestyle="--", linewidth=1.2,
                                   zorder=7, clip_on=True))
            lx = min(max(x0, xlim[0]), xlim[1])
            ly = min(max(y1, ylim[0]), ylim[1])
            ax.annotate(pname, (lx, ly), xytext=(3, -3), textcoords="offset points",
                        va="top", color=VOLUME_COLOUR, fontsize=8, bbox=text_box, zorder=9)
            handles.append(Line2D([], [], color=VOLUME_COLOUR, linestyle="--",
                                  label=labels[len(handles)]))
        elif ptype == "force":
            (x0, y0, x1, y1), nsel = data
            colour = FORCE_COLOURS[fi % len(FORCE_COLOURS)]
            fi += 1
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor=colour,
                                   linestyle="-", linewidth=1.0, zorder=6))
            # Label beside the box: to the right of a tall box, above a wide one.
            if (y1 - y0) > (x1 - x0):
                ax.annotate(pname, (x1, 0.5 * (y0 + y1)), xytext=(4, 0),
                            textcoords="offset points", va="center", ha="left", rotation=90,
                            color=colour, fontsize=8, bbox=text_box, zorder=9)
            else:
                ax.annotate(pname, (0.5 * (x0 + x1), y0), xytext=(0, -4),
                            textcoords="offset points", va="top", ha="center",
                            color=colour, fontsize=8, bbox=text_box, zorder=9)
            handles.append(Line2D([], [], color=colour, linewidth=1.0,
                                  label=labels[len(handles)]))

    total = int(kind.shape[0])
    ax.set_title(f"{name}   (l0 = {spacing:g} m)\n"
                 f"total={total} fluid={counts[0]} wall={counts[1]} dummy={counts[2]}",
                 fontsize=10)
    # Legend below the x axis label, a fixed distance under the axes whatever their size.
    ncol = max(1, min(len(handles), int((fig.get_figwidth() - 0.3) // entry_w)))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0),
              bbox_transform=ax.transAxes + ScaledTranslation(0.0, -0.5, fig.dpi_scale_trans),
              ncol=ncol, fontsize=8, frameon=False, handlelength=2.2, columnspacing=1.5)

    # Marker size from the final data-to-pixel scale: a square of side l0 (a little less
    # when particles are big enough on screen for the lattice to show).
    fig.canvas.draw()
    (px0, _), (px1, _) = ax.transData.transform([(0.0, 0.0), (spacing, 0.0)])
    px = abs(px1 - px0)
    side_px = px * (0.86 if px >= 5 else 1.0)
    side_px = max(side_px, 1.0)
    side_pt = side_px * 72.0 / DPI
    for sc in scatters:
        sc.set_sizes([side_pt ** 2])

    try:
        fig.savefig(out, dpi=DPI)
    except (OSError, ValueError) as exc:
        fail(f"{out}: cannot write: {exc}")
    plt.close(fig)
    print(f"{PROG}: wrote {out} ({total} particles, {px:.2f} px per l0)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
