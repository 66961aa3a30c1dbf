#!/usr/bin/env python3
"""Guarded runs: each fault stops (or warns) with a diagnosis, and nothing is lost.

Short dam-break runs into WORKDIR, one per fault:
  ppe        method.ppe_max_iterations = 1: stopped after method.ppe_max_failures failures;
  overflow   a checkpoint given speeds of 1e300 m/s, resumed (no case within the loader's
             ranges overflows): non-finite state, diagnostic names a particle id and position;
  outside    a [domain] the surge leaves: particles removed, logged, run stopped;
  courant    Δt ten times too large with courant_action "warn": warned in log.txt, naming
             the fastest particle;
  blowup     the unstable "difference" gradient without collisions (docs/algorithm.md): the
             one-step speed jump that starts it is logged with the particle, its pressure,
             compression and nearest neighbour, and the run is stopped by the domain guard;
  sigint     SIGINT: exit 130, status "interrupted", a checkpoint to resume from;
  settling   the same faults before t = 0 ([settle]): PPE failures stop the run as failed
             (the settling shares the step's guards), a SIGINT as interrupted with no checkpoint and no series rows (nothing
             on the run's time axis yet), and --resume is then refused; fluid leaving the
             domain while settling is removed and logged at its (negative) time, and stops
             the run past domain.max_outside_fraction, else the run goes on from the rest.
A failed run must exit 3, record status "failed" and the reason in provenance.json, say
what happened in log.txt, keep its series rows, and write a snapshot of the failed state
listed in vtk/particles.pvd.

Usage: guards.py GREENMPS CASE.toml WORKDIR
"""
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time


def series_rows(out):
    """Rows of a run's series/front.csv below its header line."""
    with open(os.path.join(out, "series", "front.csv")) as f:
        return sum(1 for _ in f) - 1


def fnv1a(data):
    h = 14695981039346656037
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def overflow_checkpoint(path):
    """Sets every velocity in the checkpoint `path` to (1e300, 0) and its checksum to match
    (src/run/checkpoint.cpp: magic, version, dimension, payload size, payload, FNV-1a)."""
    with open(path, "rb") as f:
        data = bytearray(f.read())
    head = 8 + 4 + 4 + 8
    dim, size = struct.unpack_from("<IQ", data, 12)
    payload = data[head:head + size]
    tag = struct.pack("<Q", len(b"velocity")) + b"velocity"
    at = payload.find(tag) + len(tag)
    element, count = struct.unpack_from("<QQ", payload, at)
    assert element == 8 * dim, (element, dim)
    for k in range(count):
        struct.pack_into("<d", payload, at + 16 + k * element, 1e300)
    data[head:head + size] = payload
    struct.pack_into("<Q", data, head + size, fnv1a(payload))
    with open(path, "wb") as f:
        f.write(data)


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    exe, case, work = sys.argv[1:]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    failures = []

    def run(name, *sets, expect_rc):
        out = os.path.join(work, name)
        cmd = [exe, "run", case, "--out", out, "--threads", "1", "--set", "time.end=0.02"]
        for s in sets:
            cmd += ["--set", s]
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           timeout=120)
        with open(os.path.join(out, "provenance.json")) as f:
            prov = json.load(f)
        with open(os.path.join(out, "log.txt")) as f:
            log = f.read()
        print(f"{name}: exit {r.returncode}, status {prov['status']}: {prov['reason'][:160]}")
        if r.returncode != expect_rc:
            failures.append(f"{name}: exit {r.returncode}, expected {expect_rc}")
        return out, prov, log

    def check_failed(name, out, prov, log, reason_regex, log_regex, rows_kept=True):
        if prov["status"] != "failed":
            failures.append(f"{name}: status {prov['status']}")
        if not re.search(reason_regex, prov["reason"]):
            failures.append(f"{name}: reason does not match /{reason_regex}/")
        if not re.search(log_regex, log) or "# run failed: " not in log:
            failures.append(f"{name}: log.txt lacks /{log_regex}/ or '# run failed'")
        # Before t = 0 (settling) there is no row to keep, and none may be written.
        if (series_rows(out) >= 1) != rows_kept:
            failures.append(f"{name}: {series_rows(out)} series rows")
        m = re.search(r"# snapshot of the failed state: (vtk/\S+\.vtu)", log)
        with open(os.path.join(out, "vtk", "particles.pvd")) as f:
            pvd = f.read()
        if not m or not os.path.exists(os.path.join(out, m.group(1))) or \
                os.path.basename(m.group(1)) not in pvd:
            failures.append(f"{name}: no failure snapshot listed in the pvd")

    out, prov, log = run("ppe", "method.ppe_max_iterations=1", "method.ppe_max_failures=5",
                         expect_rc=3)
    check_failed("ppe", out, prov, log, r"did not converge for 5 consecutive steps.*step 5",
                 r"# warning: t=\S+ s step 1: PPE did not converge in 1 iterations "
                 r"\(relative residual \S+\)")

    # A state that overflows: no case within the loader's ranges makes one in a few steps, so
    # a checkpoint is given fluid speeds of 1e300 m/s (|u|^2 overflows in the first step) and
    # the run resumed from it, as a run would meet a state gone wrong.
    out, prov, log = run("overflow", "time.checkpoint_interval=0.01", expect_rc=0)
    overflow_checkpoint(os.path.join(out, "checkpoint", "state.bin"))
    r = subprocess.run([exe, "run", case, "--out", out, "--threads", "1", "--resume",
                        "--set", "time.end=0.02", "--set", "time.checkpoint_interval=0.01"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
    if r.returncode != 3:
        failures.append(f"overflow: resumed run exit {r.returncode}, expected 3: {r.stderr[-300:]}")
    with open(os.path.join(out, "provenance.json")) as f:
        prov = json.load(f)
    with open(os.path.join(out, "log.txt")) as f:
        log = f.read()
    print(f"overflow: exit {r.returncode}, status {prov['status']}: {prov['reason'][:160]}")
    check_failed("overflow", out, prov, log,
                 r"at t = \S+ s \(step \d+\): .*particle id \d+ at \(\S+, \S+\)", r"particle id")

    out, prov, log = run("outside", "domain.min=[-0.02, -0.02]", "domain.max=[0.147, 0.4]", "domain.max_outside_fraction=0",
                         expect_rc=3)
    check_failed("outside", out, prov, log, r"fluid particles left the domain by t = ",
                 r"# t=\S+ s: fluid particle id \d+ left the domain at \(\S+, \S+\) and was removed")
    if "Courant" in prov["reason"]:  # the surge is slow here: no Courant hint to give
        failures.append("outside: a Courant hint without a Courant warning")

    out, prov, log = run("courant", "time.step=1e-3", "time.courant_max=0.05", expect_rc=0)
    if not re.search(r"# warning: t=\S+ s: Courant number \S+ > 5\.0+e-02 \(max speed \S+ "
                     r"m/s\): particle id \d+ at \(\S+, \S+\) m", log):
        failures.append("courant: no Courant warning naming the fastest particle in log.txt")

    out, prov, log = run("blowup", "time.end=0.1", "method.pressure_gradient='difference'",
                         "method.collision='none'", expect_rc=3)
    check_failed("blowup", out, prov, log, r"fluid particles left the domain by t = ",
                 r"# warning: t=\S+ s step \d+: the largest speed jumped from \S+ to \S+ m/s "
                 r"in one step: particle id \d+ at \(\S+, \S+\) m, \|u\| = \S+ m/s, "
                 r"p = \S+ Pa, pnd/pnd0 = \S+, nearest: id \d+ \((fluid|wall|dummy)\) at \S+ l0")
    # The blow-up outruns the Courant limit on its way: the reason names it and the cure.
    if not re.search(r"the Courant number exceeded time\.courant_max = 0\.2 in \d+ step\(s\) "
                     r".*time\.courant_action=adapt", prov["reason"]) or \
            "# warning: t=" not in log or "Courant number" not in log:
        failures.append("blowup: the reason lacks the Courant hint: " + prov["reason"])

    out = os.path.join(work, "sigint")
    proc = subprocess.Popen([exe, "run", case, "--out", out, "--threads", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    series = os.path.join(out, "series", "front.csv")
    while (not os.path.exists(series) or os.path.getsize(series) < 200) and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    with open(os.path.join(out, "provenance.json")) as f:
        prov = json.load(f)
    print(f"sigint: exit {proc.returncode}, status {prov['status']}: {prov['reason']}")
    if proc.returncode != 130 or prov["status"] != "interrupted":
        failures.append("sigint: expected exit 130 and status interrupted")
    if not os.path.exists(os.path.join(out, "checkpoint", "state.bin")):
        failures.append("sigint: no checkpoint written at the signal")

    # Before t = 0: settling stops on the same faults, and says it was settling.
    # (The loader's ranges leave no case that overflows while settling, and a resumed run does
    # not settle again: the settling's guards are the step's, failNonFinite included, and the
    # PPE's stands for them here.)
    out, prov, log = run("settle_ppe", "method.ppe_max_iterations=1", "method.ppe_max_failures=5",
                         "settle.time=0.01", expect_rc=3)
    check_failed("settle_ppe", out, prov, log,
                 r"did not converge for 5 consecutive steps .*, last at t = -\S+ s while settling",
                 r"# run failed: the PPE did not converge .* while settling", rows_kept=False)
    with open(os.path.join(out, "vtk", "particles.pvd")) as f:
        times = [float(t) for t in re.findall(r'timestep="([^"]+)"', f.read())]
    if not times or times[-1] >= 0:  # the failed state is before t = 0, not the run's start
        failures.append(f"settle_ppe: failure snapshot at t = {times}")
    # The surge leaves the cut domain while settling (damping 1000 s: the column falls as
    # when free): the removal is logged before t = 0, and a fraction 0 stops the run.
    cut = ["domain.min=[-0.02, -0.02]", "domain.max=[0.147, 0.4]", "settle.time=0.03",
           "settle.damping_time=1000"]
    removal = r"# t=-\S+ s: fluid particle id \d+ left the domain at \(\S+, \S+\) and was removed"
    out, prov, log = run("settle_outside", *cut, "domain.max_outside_fraction=0", expect_rc=3)
    check_failed("settle_outside", out, prov, log, r"fluid particles left the domain by t = -",
                 removal, rows_kept=False)
    # Under the fraction the run goes on with the rest: it starts at t = 0, its series are
    # written from there, and the removals before and after t = 0 are counted in its closing
    # line.
    out, prov, log = run("settle_outside_kept", *cut, "domain.max_outside_fraction=0.5",
                         expect_rc=0)
    m = re.search(r"# fluid particles removed outside the domain: (\d+)", log)
    if prov["status"] != "completed" or not re.search(removal, log) or not m or \
            int(m.group(1)) != log.count("left the domain at") or series_rows(out) < 1 or \
            not re.search(r"# settled for \S+ s before t = 0", log):
        failures.append(f"settle_outside_kept: status {prov['status']}, removal logged "
                        f"{bool(re.search(removal, log))}, count {m and m.group(1)}, "
                        f"{series_rows(out)} series rows")

    out = os.path.join(work, "settle_sigint")
    proc = subprocess.Popen([exe, "run", case, "--out", out, "--threads", "1",
                             "--set", "settle.time=5"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log_path = os.path.join(out, "log.txt")
    deadline = time.time() + 60
    while not os.path.exists(log_path) and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(1.0)  # well inside the 5 s of settling (25 000 steps)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    with open(os.path.join(out, "provenance.json")) as f:
        prov = json.load(f)
    with open(log_path) as f:
        log = f.read()
    print(f"settle_sigint: exit {proc.returncode}, status {prov['status']}: {prov['reason']}")
    if proc.returncode != 130 or prov["status"] != "interrupted":
        failures.append("settle_sigint: expected exit 130 and status interrupted")
    if not re.search(r"^signal 2 while settling, at t = -\S+ s: the run had not started",
                     prov["reason"]) or "# run interrupted: signal 2 while settling" not in log \
            or "--resume" in log.split("# run interrupted")[-1].split("\n")[0]:
        failures.append("settle_sigint: reason or log line: " + prov["reason"])
    if os.path.exists(os.path.join(out, "checkpoint", "state.bin")):
        failures.append("settle_sigint: a checkpoint was written before t = 0")
    if series_rows(out) != 0:
        failures.append("settle_sigint: series rows written before t = 0")
    r = subprocess.run([exe, "run", case, "--out", out, "--threads", "1", "--set",
                        "settle.time=5", "--resume"], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True, timeout=60)
    print(f"settle_sigint --resume: exit {r.returncode}: {r.stderr.strip()[:200]}")
    if r.returncode != 2:
        failures.append(f"settle_sigint: --resume exited {r.returncode}, expected 2")

    for f in failures:
        print("FAIL", f)
    print("PASS" if not failures else "FAIL")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
