#!/usr/bin/env python3
"""Checkpoint and --resume give the uninterrupted run's results, byte for byte.

Runs CASE three times into WORKDIR with the same --set overrides:
  reference/  uninterrupted;
  sigterm/    SIGTERM once a checkpoint exists (exit 130, status "interrupted"), then --resume;
  kill9/      kill -9 once a checkpoint exists and rows past it were written, then --resume;
and requires every series/*.csv, vtk/*.vtu and vtk/particles.pvd of the resumed runs to be
byte-identical to the reference (the last VTU is the final state), and provenance.json to list
both segments of each. Then checks that --resume
with a different case is refused with exit 2 and a one-line reason.

Usage: resume.py GREENMPS CASE.toml WORKDIR [--set KEY=VALUE ...]
"""
import filecmp
import json
import os
import shutil
import signal
import subprocess
import sys
import time

TIMEOUT = 300


def run(cmd, **kw):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=TIMEOUT, **kw)


def status_of(out):
    with open(os.path.join(out, "provenance.json")) as f:
        return json.load(f)["status"]


def rows(path):
    with open(path) as f:
        return sum(1 for _ in f) - 1


def stop_after_checkpoint(cmd, out, sig, extra_wait, checkpoints=1):
    """Starts cmd, waits until out/checkpoint/state.bin has been written `checkpoints` times
    (a new file or a new modification time each), waits extra_wait s, sends sig. Counting
    them, not timing them: a run that checkpoints its settled state at t = 0 writes the
    first one at once, and on a loaded machine the next comes seconds later."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    state = os.path.join(out, "checkpoint", "state.bin")
    deadline = time.time() + TIMEOUT
    seen, last = 0, None
    while seen < checkpoints:
        try:
            st = os.stat(state)
            now = (st.st_ino, st.st_mtime_ns)
        except FileNotFoundError:
            now = None
        if now is not None and now != last:
            seen, last = seen + 1, now
            continue
        if proc.poll() is not None:
            raise SystemExit(f"FAIL: the run ended (exit {proc.returncode}) before checkpoint "
                             f"{seen + 1}")
        if time.time() > deadline:
            proc.kill()
            raise SystemExit(f"FAIL: checkpoint {seen + 1} did not appear")
        time.sleep(0.01)
    time.sleep(extra_wait)
    if proc.poll() is not None:
        raise SystemExit("FAIL: the run finished before it could be stopped: make the case longer")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=TIMEOUT)
    return proc.returncode, err


def check_segments(out, first_status, label):
    """provenance.json of a once-resumed run lists two segments: the first ended with
    first_status, the second resumed from the checkpoint's step and ran to the last step; the
    total wall time is their sum."""
    with open(os.path.join(out, "provenance.json")) as f:
        prov = json.load(f)
    seg = prov.get("segments", [])
    problems = []
    if len(seg) != 2:
        problems.append(f"{len(seg)} segments, expected 2")
    else:
        first, second = seg
        if first["status"] != first_status or first["step_from"] != 0:
            problems.append(f"first segment {first}")
        if second["status"] != "completed" or second["step_to"] != prov["steps"]:
            problems.append(f"second segment {second}")
        # provenance.json is rewritten with each checkpoint, so the first segment ends at the
        # step the second resumes from, killed or not.
        if not 0 < second["step_from"] == first["step_to"]:
            problems.append(f"resumed from step {second['step_from']}, "
                            f"first segment recorded to {first['step_to']}")
        if not first["wall_seconds"] > 0:
            problems.append("the first segment has no wall time")
        if second["wall_seconds"] != prov["wall_seconds"]:
            problems.append("the second segment's wall time is not the run's own")
        if abs(prov["wall_seconds_total"] - first["wall_seconds"] - second["wall_seconds"]) > 1e-9:
            problems.append(f"wall_seconds_total {prov['wall_seconds_total']} is not the sum")
    print(f"{label}: segments " + ("; ".join(problems) if problems else
          ", ".join(f"{s['status']} {s['step_from']}..{s['step_to']} {s['wall_seconds']:.2f} s"
                    for s in seg)))
    return not problems


def compare(ref, other, label):
    bad = []
    files = [os.path.join("series", n) for n in sorted(os.listdir(os.path.join(ref, "series")))]
    files += [os.path.join("vtk", n) for n in sorted(os.listdir(os.path.join(ref, "vtk")))]
    theirs = sorted(os.listdir(os.path.join(other, "vtk")))
    if theirs != sorted(os.listdir(os.path.join(ref, "vtk"))):
        bad.append(f"vtk/ holds {theirs}")
    for name in files:
        a, b = os.path.join(ref, name), os.path.join(other, name)
        if not (os.path.exists(b) and filecmp.cmp(a, b, shallow=False)):
            bad.append(name)
    vtus = [f for f in files if f.endswith(".vtu")]
    print(f"{label}: {len(files)} files compared ({len(vtus)} VTU, final {vtus[-1] if vtus else '-'})"
          f": {'identical' if not bad else 'DIFFERENT: ' + ', '.join(bad)}")
    return not bad


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    exe, case, work = sys.argv[1], sys.argv[2], sys.argv[3]
    extra = sys.argv[4:]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)

    def cmd(out, *more):
        return [exe, "run", case, "--out", out, "--threads", "1"] + extra + list(more)

    ref = os.path.join(work, "reference")
    r = run(cmd(ref))
    if r.returncode != 0:
        print(r.stderr)
        print("FAIL: the reference run failed")
        return 1
    ok = True

    # SIGTERM: the run writes a checkpoint at the signal and stops with 130.
    out = os.path.join(work, "sigterm")
    # A settled run's first checkpoint is its t = 0, written before its first step: the signal
    # comes after the next one, so that the resume starts past step 0.
    settles = any(a.startswith("settle.time=") and float(a.split("=")[1]) > 0 for a in extra)
    first = 2 if settles else 1
    rc, err = stop_after_checkpoint(cmd(out), out, signal.SIGTERM, 0.3, checkpoints=first)
    print(f"sigterm: exit {rc}, status {status_of(out)}")
    if rc != 130 or status_of(out) != "interrupted":
        print(err)
        print("FAIL: SIGTERM should end the run with exit 130 and status interrupted")
        ok = False
    r = run(cmd(out, "--resume"))
    if r.returncode != 0 or status_of(out) != "completed":
        print(r.stderr)
        print("FAIL: --resume after SIGTERM failed")
        return 1
    ok = compare(ref, out, "sigterm + resume") and ok
    ok = check_segments(out, "interrupted", "sigterm + resume") and ok

    # kill -9: nothing is written at the kill; series rows past the checkpoint are dropped.
    out = os.path.join(work, "kill9")
    # After a checkpoint past the first (and past t = 0 when settled), so that rows past it are
    # written and dropped at the resume.
    rc, _ = stop_after_checkpoint(cmd(out), out, signal.SIGKILL, 0.3, checkpoints=first + 1)
    series = sorted(os.listdir(os.path.join(out, "series")))
    before = rows(os.path.join(out, "series", series[0]))
    print(f"kill -9: exit {rc}, status {status_of(out)}, {series[0]} has {before} rows")
    if rc != -signal.SIGKILL or status_of(out) != "running":
        print("FAIL: kill -9 should leave status running")
        ok = False
    r = run(cmd(out, "--resume"))
    if r.returncode != 0 or status_of(out) != "completed":
        print(r.stderr)
        print("FAIL: --resume after kill -9 failed")
        return 1
    with open(os.path.join(out, "log.txt")) as f:
        resumed = [line for line in f if line.startswith("# resumed")]
    print(resumed[0].strip() if resumed else "FAIL: log.txt does not say it resumed")
    ok = bool(resumed) and compare(ref, out, "kill -9 + resume") and ok
    # The killed segment wrote nothing at its end: "killed", to its last checkpoint.
    ok = check_segments(out, "killed", "kill -9 + resume") and ok

    # Another case: refused before anything is touched.
    snapshot = {n: os.path.getmtime(os.path.join(out, "series", n)) for n in series}
    r = run(cmd(out, "--resume", "--set", "physics.density=999"))
    lines = r.stderr.strip().splitlines()
    print(f"different case: exit {r.returncode}: {lines[-1] if lines else ''}")
    if r.returncode != 2 or "differs" not in r.stderr:
        print("FAIL: --resume with another case must be refused with exit 2")
        ok = False
    if any(os.path.getmtime(os.path.join(out, "series", n)) != t for n, t in snapshot.items()):
        print("FAIL: a refused --resume touched the series")
        ok = False

    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
