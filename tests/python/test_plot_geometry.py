#!/usr/bin/python3
"""End-to-end check of tools/plot_geometry.py on the hydrostatic case.

  test_plot_geometry.py GREENMPS_BINARY WORKDIR

Runs `greenmps check cases/hydrostatic.toml --out WORKDIR`, copies the case file to
WORKDIR/case.toml when check did not write one, runs plot_geometry.py WORKDIR and checks
WORKDIR/geometry.png: PNG signature, pixel size, blue fluid and dark wall pixels present.
Then checks that a missing run folder fails with exit 1 and a message on stderr.
Exit 0 when all pass, 1 on the first failure, 2 on bad usage.
Run it with Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy, python3-vtk9).
"""
import os
import shutil
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PLOT = os.path.join(REPO, "tools", "plot_geometry.py")
CASE = os.path.join(REPO, "cases", "hydrostatic.toml")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FLUID_RGB = (0x1F / 255, 0x6F / 255, 0xD1 / 255)   # plot_geometry.py KIND_STYLE fluid
DPI = 150


def fail(message):
    print(f"test_plot_geometry: FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        sys.exit(2)
    binary, workdir = sys.argv[1], os.path.abspath(sys.argv[2])
    os.makedirs(workdir, exist_ok=True)
    png = os.path.join(workdir, "geometry.png")
    for stale in ("initial.vtu", "case.toml", "geometry.png"):
        path = os.path.join(workdir, stale)
        if os.path.exists(path):
            os.remove(path)

    rc, out, err = run([binary, "check", CASE, "--out", workdir])
    if rc != 0:
        fail(f"greenmps check exited {rc}\nstdout:\n{out}\nstderr:\n{err}")
    if not os.path.isfile(os.path.join(workdir, "initial.vtu")):
        fail(f"greenmps check wrote no {workdir}/initial.vtu")
    if not os.path.isfile(os.path.join(workdir, "case.toml")):
        shutil.copyfile(CASE, os.path.join(workdir, "case.toml"))
    # check may write its own geometry.png; make sure the one tested is the script's.
    if os.path.exists(png):
        os.remove(png)

    rc, out, err = run([sys.executable, "-B", PLOT, workdir])
    if rc != 0:
        fail(f"plot_geometry.py exited {rc}\nstdout:\n{out}\nstderr:\n{err}")
    if not os.path.isfile(png):
        fail(f"plot_geometry.py wrote no {png}")
    with open(png, "rb") as f:
        head = f.read(8)
    assert head == PNG_SIGNATURE, f"{png}: not a PNG (first bytes {head!r})"

    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    img = mpimg.imread(png)
    assert img.ndim == 3 and img.shape[2] in (3, 4), f"{png}: unexpected shape {img.shape}"
    height, width = img.shape[:2]
    # The tank is 0.52 m x 0.22 m, wider than tall: the figure takes the full 12 in width.
    assert abs(width - 12 * DPI) <= 2, f"{png}: width {width} px, expected {12 * DPI}"
    assert 0.4 * width <= height <= 0.8 * width, \
        f"{png}: height {height} px for width {width} px, expected a wide picture"

    rgb = img[:, :, :3].astype(float)
    if rgb.max() > 1.0:   # 8-bit integer images from some readers
        rgb /= 255.0
    nonwhite = np.any(rgb < 0.95, axis=2).mean()
    assert nonwhite > 0.05, f"{png}: almost blank ({100 * nonwhite:.2f} % non-white pixels)"
    fluid = (np.abs(rgb - np.array(FLUID_RGB)).max(axis=2) < 0.12).mean()
    # The fluid (0.5 m x 0.12 m) is about a quarter of the picture; squares with gaps.
    assert fluid > 0.05, f"{png}: only {100 * fluid:.2f} % fluid-blue pixels, expected > 5 %"
    dark = (rgb.max(axis=2) < 0.3).mean()
    assert dark > 0.001, f"{png}: only {100 * dark:.3f} % dark (wall/text) pixels"

    # A missing run folder: exit 1 and a message naming it.
    missing = os.path.join(workdir, "no-such-run")
    rc, out, err = run([sys.executable, "-B", PLOT, missing])
    assert rc == 1, f"plot_geometry.py on a missing folder exited {rc}, expected 1"
    assert "no-such-run" in err, f"plot_geometry.py stderr does not name the folder: {err!r}"

    print(f"test_plot_geometry: OK: {png} {width}x{height} px, "
          f"{100 * fluid:.1f} % fluid-blue, {100 * nonwhite:.1f} % non-white")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except AssertionError as exc:
        fail(str(exc))
