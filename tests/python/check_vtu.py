#!/usr/bin/python3
"""Independent reader check of greenmps VTU output, using VTK's own XML reader.

  check_vtu.py FILE.vtu EXPECTED.csv [--time T]   points and "pressure" against x,y,z,pressure
  check_vtu.py --pvd FILE.pvd                       every listed file exists and reads

Exit 0 when everything matches, 1 with a message on the first kind of mismatch, 2 on bad usage.
Run it with Debian's /usr/bin/python3 (python3-vtk9, python3-numpy).
"""
import argparse
import csv
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

RTOL = 1e-12
ATOL = 1e-12


def fail(message):
    print(f"check_vtu: FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def read_vtu(path):
    """Reads a .vtu with vtkXMLUnstructuredGridReader; any VTK error is a failure."""
    if not os.path.isfile(path):
        fail(f"{path}: no such file")
    errors = []
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.AddObserver("ErrorEvent", lambda obj, ev: errors.append(ev))
    reader.SetFileName(path)
    if not reader.CanReadFile(path):
        fail(f"{path}: not a VTK XML UnstructuredGrid file")
    reader.Update()
    if errors or reader.GetErrorCode() != 0:
        fail(f"{path}: VTK reader reported an error")
    grid = reader.GetOutput()
    if grid is None:
        fail(f"{path}: VTK reader produced no output")
    return grid


def points_of(grid):
    n = grid.GetNumberOfPoints()
    if n == 0:
        return np.zeros((0, 3))
    return vtk_to_numpy(grid.GetPoints().GetData()).reshape(n, 3)


def time_value(grid, path):
    arr = grid.GetFieldData().GetArray("TimeValue")
    if arr is None or arr.GetNumberOfTuples() != 1:
        fail(f"{path}: no FieldData TimeValue with one tuple")
    return arr.GetValue(0)


def read_expected(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not rows or [c.strip() for c in rows[0]] != ["x", "y", "z", "pressure"]:
        fail(f"{path}: header must be x,y,z,pressure, got {rows[0] if rows else 'nothing'}")
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    except ValueError as e:
        fail(f"{path}: {e}")
    if data.size and data.shape[1] != 4:
        fail(f"{path}: every row needs 4 values")
    return data.reshape(-1, 4)


def first_mismatch(name, got, want):
    bad = ~np.isclose(got, want, rtol=RTOL, atol=ATOL)
    if bad.any():
        i = np.argwhere(bad)[0]
        where = ",".join(str(int(k)) for k in i)
        fail(f"{name}: {int(bad.sum())} values differ; first at [{where}]: "
             f"file {got[tuple(i)]!r}, expected {want[tuple(i)]!r}")


def check_vtu(vtu_path, csv_path, expected_time):
    grid = read_vtu(vtu_path)
    expected = read_expected(csv_path)
    n = grid.GetNumberOfPoints()
    if n != expected.shape[0]:
        fail(f"{vtu_path}: {n} points, {csv_path} lists {expected.shape[0]}")
    if grid.GetNumberOfCells() != n:
        fail(f"{vtu_path}: {grid.GetNumberOfCells()} cells for {n} points")
    for c in range(grid.GetNumberOfCells()):
        if grid.GetCellType(c) != vtk.VTK_VERTEX:
            fail(f"{vtu_path}: cell {c} is not a vertex")
    pressure = grid.GetPointData().GetArray("pressure")
    if pressure is None:
        fail(f"{vtu_path}: no point array 'pressure'")
    p = vtk_to_numpy(pressure) if n else np.zeros(0)
    first_mismatch("points", points_of(grid), expected[:, 0:3])
    first_mismatch("pressure", p, expected[:, 3])
    for name in ("velocity", "pnd", "kind", "surface", "body", "id"):
        if grid.GetPointData().GetArray(name) is None:
            fail(f"{vtu_path}: no point array '{name}'")
    t = time_value(grid, vtu_path)
    if expected_time is not None and not math.isclose(t, expected_time, rel_tol=1e-12,
                                                      abs_tol=1e-15):
        fail(f"{vtu_path}: TimeValue {t!r}, expected {expected_time!r}")
    print(f"check_vtu: OK: {vtu_path}: {n} points and pressures match {csv_path}")


def check_pvd(pvd_path):
    if not os.path.isfile(pvd_path):
        fail(f"{pvd_path}: no such file")
    base = os.path.dirname(os.path.abspath(pvd_path))
    try:
        root = ET.parse(pvd_path).getroot()
    except ET.ParseError as e:
        fail(f"{pvd_path}: not well-formed XML: {e}")
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        fail(f"{pvd_path}: not a VTKFile of type Collection")
    datasets = root.findall("./Collection/DataSet")
    if not datasets:
        fail(f"{pvd_path}: lists no DataSet")
    # vtkPVDReader ships with ParaView, not with VTK: use it only where it exists.
    if hasattr(vtk, "vtkPVDReader"):
        reader = vtk.vtkPVDReader()
        reader.SetFileName(pvd_path)
        reader.Update()
        if reader.GetErrorCode() != 0:
            fail(f"{pvd_path}: vtkPVDReader reported an error")
    previous = -math.inf
    for ds in datasets:
        step, name = ds.get("timestep"), ds.get("file")
        if step is None or name is None:
            fail(f"{pvd_path}: DataSet without timestep or file")
        t = float(step)
        if t < previous:
            fail(f"{pvd_path}: timesteps not increasing at {name}")
        previous = t
        grid = read_vtu(os.path.join(base, name))
        tv = time_value(grid, name)
        # The .pvd prints times with 10 significant digits.
        if not math.isclose(tv, t, rel_tol=1e-9, abs_tol=1e-12):
            fail(f"{name}: TimeValue {tv!r} but the .pvd says {t!r}")
    print(f"check_vtu: OK: {pvd_path}: {len(datasets)} data sets read")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("vtu", nargs="?")
    ap.add_argument("csv", nargs="?")
    ap.add_argument("--time", type=float, help="expected FieldData TimeValue")
    ap.add_argument("--pvd", help="check a .pvd collection instead")
    args = ap.parse_args()
    if args.pvd:
        if args.vtu or args.csv:
            ap.error("--pvd takes no other files")
        check_pvd(args.pvd)
    elif args.vtu and args.csv:
        check_vtu(args.vtu, args.csv, args.time)
    else:
        ap.error("need FILE.vtu EXPECTED.csv, or --pvd FILE.pvd")


if __name__ == "__main__":
    main()
