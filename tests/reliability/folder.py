#!/usr/bin/env python3
"""The run folder keeps what it holds: a run is never written over unless asked.

Runs CASE (a short dam break) into WORKDIR and checks, with the file contents compared byte
for byte before and after:
  again      a second `run` into a folder that holds a run exits 2, names --resume or
             --overwrite, and leaves every file as it was; so does `check` there (whose
             case.toml would replace the run's);
  overwrite  `run --overwrite` of a case refused once its particles are built (a probe that
             would read nothing) leaves every file as it was; one that runs replaces it: the
             series are the new run's, no snapshot or checkpoint of the earlier run is left;
  in use     while a run is going, a second `run --overwrite` into its folder exits 2 and names
             the process that holds it; the first run goes on unharmed (stopped by SIGINT);
  resume     a `--resume` refused because a series is shorter than the checkpoint needs exits 2
             naming the file, and leaves every file as it was (no .resume copy, the log, case
             and provenance untouched);
  fallback   with the series ending at the checkpoint before the newest (as a power cut can
             leave them), the resume falls back to previous.bin, says so, and ends byte for
             byte as an uninterrupted run.

Usage: folder.py GREENMPS CASE.toml WORKDIR
"""
import hashlib
import json
import os
import signal
import subprocess
import sys
import time

from checks import Checks, fresh

TIMEOUT = 120
LOCK = ".greenmps.lock"


def run(cmd):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=TIMEOUT)


def contents(folder):
    """{relative path: sha256} of every file under folder but the lock (its pid changes)."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, folder)
            if rel == LOCK:
                continue
            with open(path, "rb") as f:
                out[rel] = hashlib.sha256(f.read()).hexdigest()
    return out


def rows(path):
    with open(path) as f:
        return len(f.read().splitlines()) - 1


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    exe, case, work = sys.argv[1:]
    fresh(work)
    checks = Checks()
    expect = checks.expect

    base = [exe, "run", case, "--threads", "1"]
    out = os.path.join(work, "run")
    # 0.02 s at the case's 1 ms output interval: 21 rows; snapshots every 0.01 s: 3 of them.
    first = run(base + ["--out", out, "--set", "time.end=0.02", "--set",
                        "time.snapshot_interval=0.01", "--set", "time.checkpoint_interval=0.01"])
    expect(first.returncode == 0, f"a first run completes (exit {first.returncode})")
    series = os.path.join(out, "series", "front.csv")
    before = contents(out)

    again = run(base + ["--out", out, "--set", "time.end=0.01"])
    expect(again.returncode == 2, f"again: a second run is refused (exit {again.returncode})")
    expect("holds a run already (status completed, with a checkpoint)" in again.stderr and
           "--resume continues it" in again.stderr and "--overwrite replaces it" in again.stderr,
           "again: the message names the run, --resume and --overwrite: " + again.stderr.strip())
    expect(contents(out) == before, "again: every file is as it was")
    check = run([exe, "check", case, "--out", out])
    expect(check.returncode == 2 and "holds a run, whose case.toml check would replace" in
           check.stderr and contents(out) == before,
           f"check: refused in a run folder, every file as it was (exit {check.returncode})")

    # Refused only once its particles are built (a probe that would read nothing: a pressure
    # point far outside the tank), a case leaves the earlier run whole, even with --overwrite.
    nothing = run(base + ["--out", out, "--overwrite", "--set",
                          'probe.0 = { name = "p", type = "pressure", point = [9, 9] }'])
    expect(nothing.returncode == 2 and 'probe "p" would read 0 all run: the point (9, 9) lies '
           "outside the domain" in nothing.stderr and contents(out) == before,
           f"overwrite refused: a probe that reads nothing, every file as it was (exit "
           f"{nothing.returncode}): {nothing.stderr.strip()}")

    over = run(base + ["--out", out, "--overwrite", "--set", "time.end=0.005", "--set",
                       "time.snapshot_interval=0.01"])
    expect(over.returncode == 0, f"overwrite: the run completes (exit {over.returncode})")
    expect(rows(series) == 6, f"overwrite: the series is the new run's (6 rows, {rows(series)})")
    vtus = sorted(n for n in os.listdir(os.path.join(out, "vtk")) if n.endswith(".vtu"))
    with open(os.path.join(out, "vtk", "particles.pvd")) as f:
        pvd = f.read()
    listed = sorted(n for n in vtus if f'file="{n}"' in pvd)
    # The earlier run wrote particles_000000..000002 (t = 0, 0.01, 0.02); the new one ends at
    # 0.005 s: every snapshot left is one its index lists, and _000002 is gone.
    expect(vtus and vtus == listed and "particles_000002.vtu" not in vtus,
           f"overwrite: only the new run's snapshots ({vtus}, listed {listed})")
    expect(not os.listdir(os.path.join(out, "checkpoint")),
           "overwrite: no checkpoint of the earlier run is left")
    with open(os.path.join(out, "provenance.json")) as f:
        prov = json.load(f)
    expect(prov["status"] == "completed" and len(prov.get("segments", [])) <= 1,
           "overwrite: provenance is the new run's alone")

    busy = os.path.join(work, "busy")
    proc = subprocess.Popen(base + ["--out", busy, "--set", "time.checkpoint_interval=0.01"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    state = os.path.join(busy, "checkpoint", "state.bin")
    deadline = time.time() + 60
    while not os.path.exists(state) and time.time() < deadline:
        time.sleep(0.02)
    second = run(base + ["--out", busy, "--overwrite", "--set", "time.end=0.01"])
    expect(second.returncode == 2 and
           f"is in use by another greenmps run (process {proc.pid})" in second.stderr,
           f"in use: a second run is refused naming process {proc.pid} (exit "
           f"{second.returncode}): " + second.stderr.strip())
    # Past the second scheduled checkpoint (0.02 s) and short of the third, so that the signal's
    # checkpoint (state.bin) needs more rows than the one before it (previous.bin, 0.02 s).
    log = os.path.join(busy, "log.txt")
    while time.time() < deadline and proc.poll() is None:
        with open(log) as f:
            steps = [line.split() for line in f if line[:1].isdigit()]
        if steps and float(steps[-1][1]) > 0.025:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=TIMEOUT)
    with open(os.path.join(busy, "provenance.json")) as f:
        status = json.load(f)["status"]
    expect(proc.returncode == 130 and status == "interrupted",
           f"in use: the first run stops at the signal as usual (exit {proc.returncode}, "
           f"{status})")

    # A series cut to its header and one row: the checkpoint needs more.
    front = os.path.join(busy, "series", "front.csv")
    with open(front) as f:
        lines = f.read().splitlines(keepends=True)
    with open(front, "w") as f:
        f.writelines(lines[:2])
    before = contents(busy)
    refused = run(base + ["--out", busy, "--resume"])
    expect(refused.returncode == 2 and front in refused.stderr and
           "the checkpoint needs" in refused.stderr,
           f"resume: refused naming {front} (exit {refused.returncode}): " +
           refused.stderr.strip())
    expect(contents(busy) == before, "resume: every file is as it was")

    # As after a power cut: the series hold the rows up to the checkpoint before the newest
    # (only checkpoints are fsync'ed). The resume falls back to previous.bin and ends byte for
    # byte as the uninterrupted run.
    with open(os.path.join(busy, "log.txt")) as f:
        marks = [float(line.split("at t=")[1].split()[0]) for line in f
                 if line.startswith("# checkpoint (")]
    kept = [lines[0]] + [l for l in lines[1:] if float(l.split(",")[0]) <= marks[-2] + 1e-12]
    with open(front, "w") as f:
        f.writelines(kept)
    fallback = run(base + ["--out", busy, "--resume"])
    with open(os.path.join(busy, "log.txt")) as f:
        log = f.read()
    expect(len(marks) >= 2 and 0.02 - 1e-9 <= marks[-2] < marks[-1] < 0.03,
           f"fallback: the two checkpoints lie at 0.02 s and after ({marks})")
    expect(fallback.returncode == 0 and "resumed from" in fallback.stderr and
           "previous.bin" in fallback.stderr and "# warning: the series end before" in log,
           f"fallback: resumed from previous.bin (exit {fallback.returncode}): " +
           fallback.stderr.strip()[-300:])
    reference = os.path.join(work, "reference")
    whole = run(base + ["--out", reference, "--set", "time.checkpoint_interval=0.01"])
    names = sorted(os.listdir(os.path.join(reference, "series")))
    same = [n for n in names if open(os.path.join(reference, "series", n), "rb").read() ==
            open(os.path.join(busy, "series", n), "rb").read()]
    expect(whole.returncode == 0 and names and same == names,
           f"fallback: series byte-identical to the uninterrupted run ({len(same)}/{len(names)})")

    return checks.exit_code()


if __name__ == "__main__":
    sys.exit(main())
