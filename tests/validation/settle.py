#!/usr/bin/env python3
"""[settle] against its closed form: a blob of fluid translating without gravity.

A square of fluid moves at u0 in an empty domain with gravity off: no pressure gradient and no
viscous force act on a uniform translation, so settling for N steps of dt, each step moving the
particles with their velocity and then multiplying it by f = exp(-dt/tau), leaves every
blob's mean velocity at u0 f^N and its mean displacement at dt u0 (1 - f^N) / (1 - f). The
particles' own velocities differ from the mean by up to about 8 % here (the free surface's pnd
deficit gives the edge particles a pressure, which moves them against each other), but those
forces are pairwise equal and opposite (the "sum" gradient, the viscous Laplacian and the
collisions alike), so the mean is the closed form to rounding. After t = 0 nothing is damped:
the mean velocity stays u0 f^N. A second run leaves the last M of the N steps undamped
(settle.free_time): the mean velocity is then u0 f^(N-M) and the displacement
dt u0 [(1 - f^(N-M)) / (1 - f) + M f^(N-M)]. A third, the second with
time.courant_action = "adapt" and a Courant limit the settling exceeds, must settle at the
fixed step all the same (the same closed form) and adapt its dt only after t = 0. Checks, for each run, on check's initial.vtu,
the run's t = 0 and last snapshots and log.txt:
  - the mean velocity at t = 0 within 1e-9 relative of u0 f^N (rounding),
  - the mean displacement at t = 0 within 1e-6 relative of the closed form (positions are
    written in float64; the sum of 50 steps of rounding),
  - the mean velocity at the end equal to that at t = 0 within 1e-9 (no damping after t = 0),
  - log.txt's settling line, and the series starting at t = 0.

Usage: settle.py GREENMPS WORKDIR
"""
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

U0, DT, TAU, T_SETTLE = 0.1, 1e-3, 0.02, 0.05
FREE_STEPS = 20  # of the 50: the second run's settle.free_time = 0.02 s
# The third run adapts dt: the settling's Courant number (up to u0 DT / l0 = 0.01) is far
# above this limit, so a settling that adapted would break the closed form; the run after
# t = 0 (u about 0.022 m/s, C = 0.0022) must adapt.
COURANT_MAX = 0.001
CASE = f"""
[case]
name = "settle-translation"
[particles]
spacing = 0.01
[time]
step = {DT}
end = 0.01
output_interval = 0.005
snapshot_interval = 0.01
[physics]
gravity = [0.0, 0.0]
[settle]
time = {T_SETTLE}
damping_time = {TAU}
[domain]
min = [-1.0, -1.0]
max = [1.0, 1.0]
[[fluid]]
name = "blob"
box = {{ min = [0.0, 0.0], max = [0.1, 0.1] }}
velocity = [{U0}, 0.0]
[[probe]]
name = "water"
type = "volume"
region = {{ min = [-1.0, -1.0], max = [1.0, 1.0] }}
"""


def read_vtu(path):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    g = r.GetOutput()
    pd = g.GetPointData()
    kind = vtk_to_numpy(pd.GetArray("kind"))
    ids = vtk_to_numpy(pd.GetArray("id"))
    x = vtk_to_numpy(g.GetPoints().GetData())[:, :2]
    u = vtk_to_numpy(pd.GetArray("velocity"))[:, :2]
    order = np.argsort(ids[kind == 0])
    return x[kind == 0][order], u[kind == 0][order]


def check_run(work, out, n, free):
    """The checks of the docstring on one run: n settling steps, the last `free` undamped."""
    failures = []
    label = f"{free} of {n} steps free"
    d = n - free
    f = math.exp(-DT / TAU)
    u_ref = U0 * f ** d
    shift_ref = DT * U0 * ((1 - f ** d) / (1 - f) + free * f ** d)
    # The generated state (check's initial.vtu), the state at t = 0 after settling (the run's
    # first snapshot) and the last one, each fluid particle by its id.
    x_gen, _ = read_vtu(os.path.join(work, "check", "initial.vtu"))
    x0, u0 = read_vtu(os.path.join(out, "vtk", "particles_000000.vtu"))
    _, u_end = read_vtu(os.path.join(out, "vtk", "particles_000001.vtu"))
    mean0 = float(np.mean(u0[:, 0]))
    mean_end = float(np.mean(u_end[:, 0]))
    shift = float(np.mean(x0[:, 0] - x_gen[:, 0]))
    speeds = np.linalg.norm(u0, axis=1)
    err = abs(mean0 - u_ref) / u_ref
    print(f"{label}: mean velocity at t = 0: {mean0:.12g} m/s, closed form {u_ref:.12g} "
          f"(relative error {err:.2e}, tolerance 1e-9; particles {speeds.min():.4g}.."
          f"{speeds.max():.4g} m/s)")
    if err > 1e-9:
        failures.append(f"{label}: mean velocity at t = 0")
    shift_err = abs(shift - shift_ref) / shift_ref
    print(f"{label}: mean displacement at t = 0: {shift:.12g} m, closed form {shift_ref:.12g} "
          f"(relative error {shift_err:.2e}, tolerance 1e-6)")
    if shift_err > 1e-6:
        failures.append(f"{label}: displacement at t = 0")
    drift = abs(mean_end - mean0) / u_ref
    print(f"{label}: mean velocity at the end: {mean_end:.12g} m/s (change {drift:.2e}, "
          f"tolerance 1e-9: no damping after t = 0)")
    if drift > 1e-9:
        failures.append(f"{label}: damping after t = 0")
    with open(os.path.join(out, "log.txt")) as fh:
        log = fh.read()
    if f"# settled for {T_SETTLE:e} s before t = 0 ({n} steps" not in log:
        failures.append(f"{label}: log.txt has no settling line")
    if free > 0 and f"of the first {d} steps, the rest free" not in log:
        failures.append(f"{label}: log.txt does not say which steps were free")
    with open(os.path.join(out, "series", "water.csv")) as fh:
        first = fh.readlines()[1].split(",")[0]
    if float(first) != 0.0:
        failures.append(f"{label}: the series start at t = {first}, not 0")
    return failures


def check_adapted(out):
    """With courant_action = "adapt" the settling keeps time.step (check_run's closed form holds
    for it), and the run after t = 0 adapts: its fluid leaves the settling faster than
    COURANT_MAX l0 / DT, so every step's dt in log.txt is below DT."""
    with open(os.path.join(out, "log.txt")) as fh:
        dts = [float(line.split()[2]) for line in fh if not line.startswith("#")]
    print(f"adapt: {len(dts)} steps after t = 0, dt {min(dts):.4g}..{max(dts):.4g} s "
          f"(time.step {DT} s)")
    return [] if dts and max(dts) < DT else ["adapt: the run after t = 0 did not adapt its dt"]


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    exe, work = sys.argv[1:]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    case = os.path.join(work, "blob.toml")
    with open(case, "w") as f:
        f.write(CASE)
    r = subprocess.run([exe, "check", case, "--out", os.path.join(work, "check")],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
    if r.returncode != 0:
        print(r.stdout, r.stderr)
        return 1
    failures = []
    n = round(T_SETTLE / DT)
    adapt = ["--set", "time.courant_action=adapt", "--set", f"time.courant_max={COURANT_MAX}"]
    for name, free, more in (("free0", 0, []), (f"free{FREE_STEPS}", FREE_STEPS, []),
                             ("adapt", FREE_STEPS, adapt)):
        out = os.path.join(work, f"run-{name}")
        r = subprocess.run([exe, "run", case, "--out", out, "--threads", "1", "--set",
                            f"settle.free_time={free * DT}"] + more,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           timeout=120)
        if r.returncode != 0:
            print(r.stdout, r.stderr)
            return 1
        failures += check_run(work, out, n, free)
        if more:
            failures += check_adapted(out)
    for msg in failures:
        print("FAIL", msg)
    print("PASS" if not failures else "FAIL")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
