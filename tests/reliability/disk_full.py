#!/usr/bin/env python3
"""A disk that fills up during a run loses nothing already computed.

Runs CASE (a short dam break) with SHIM preloaded (tests/tools/disk_full.c: every write to a
regular file fails with ENOSPC once a byte budget is spent), for budgets spread over what the
whole run writes, so the disk fills during a snapshot, a checkpoint or a series row. Each
time the run must
  - stop as failed (exit 3), not crash or hang, and say on stderr which file could not be
    written and why ("No space left on device");
  - leave no half-written checkpoint (no state.bin.tmp) and every checkpoint it kept whole;
  - say what to do: "--resume continues" when a checkpoint was written, "--overwrite starts it
    again" when none was;
and, once the space is back (the shim left off), the advice followed must give series and
snapshots byte for byte those of an uninterrupted run. `greenmps report` on a full disk
must say so, without a Python traceback; a log.txt that meets a full disk for a while goes on,
marked, once it can be written again.

Usage: disk_full.py GREENMPS SHIM CASE.toml WORKDIR
"""
import hashlib
import os
import re
import subprocess
import sys

from checks import Checks, fresh

TIMEOUT = 120
# Fractions of the bytes the whole run writes: inside the first snapshot, the first checkpoint,
# the series and log between checkpoints, the later checkpoints and the last snapshot.
FRACTIONS = (0.05, 0.2, 0.42, 0.6, 0.8, 0.97)


def run(cmd, env=None):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=TIMEOUT, env=env)


def outputs(folder):
    """{relative path: sha256} of the series and snapshots (what a report or ParaView reads)."""
    out = {}
    for sub in ("series", "vtk"):
        root = os.path.join(folder, sub)
        for name in sorted(os.listdir(root)):
            with open(os.path.join(root, name), "rb") as f:
                out[f"{sub}/{name}"] = hashlib.sha256(f.read()).hexdigest()
    return out


def main():
    if len(sys.argv) != 5:
        print(__doc__)
        return 2
    exe, shim, case, work = sys.argv[1:]
    fresh(work)
    checks = Checks()
    expect = checks.expect

    # 0.02 s: 21 series rows, snapshots at 0, 0.01 and 0.02 s, checkpoints at 0.005, 0.01 and
    # 0.015 s (none at the end).
    settings = ["--threads", "1", "--set", "time.end=0.02", "--set", "time.snapshot_interval=0.01",
                "--set", "time.checkpoint_interval=0.005"]

    def greenmps(out, *flags, budget=None, report=None, shim_env=None):
        """`run` into out; with budget or report, on the shim's disk (shim_env: its other
        settings, GREENMPS_TEST_DISK_FILE and GREENMPS_TEST_DISK_FAILURES)."""
        env = dict(os.environ)
        if budget is not None or report is not None:
            env["LD_PRELOAD"] = shim
            if budget is not None:
                env["GREENMPS_TEST_DISK_BYTES"] = str(budget)
            if report is not None:
                env["GREENMPS_TEST_DISK_REPORT"] = report
            env.update(shim_env or {})
        return run([exe, "run", case, "--out", out, *settings, *flags], env)

    # The reference, with the shim counting and no budget: what the whole run writes.
    reference = os.path.join(work, "reference")
    count = os.path.join(work, "bytes.txt")
    first = greenmps(reference, report=count)
    expect(first.returncode == 0, f"the uninterrupted run completes (exit {first.returncode})")
    if first.returncode != 0:
        print(first.stderr)
        return 1
    with open(count) as f:
        total = int(f.read().split()[0])
    expect(total > 1_000_000, f"the shim counted the run's writes ({total} bytes)")
    want = outputs(reference)

    named = set()
    for fraction in FRACTIONS:
        budget = int(total * fraction)
        out = os.path.join(work, f"full-{fraction}")
        tag = f"disk full after {budget} bytes ({fraction:.0%})"
        full = greenmps(out, budget=budget)
        err = full.stderr
        expect(full.returncode == 3, f"{tag}: the run stops as failed (exit {full.returncode})")
        why = re.findall(r"(\S+): write failed: No space left on device", err)
        expect(any(path.startswith(out) for path in why),
               f"{tag}: stderr names the file that could not be written: {why}")
        named.update(re.sub(r"_\d+\.vtu", ".vtu", os.path.relpath(p, out)) for p in why)
        checkpoint = os.path.join(out, "checkpoint")
        expect(not os.path.exists(os.path.join(checkpoint, "state.bin.tmp")),
               f"{tag}: no half-written checkpoint is left")
        kept = os.path.exists(os.path.join(checkpoint, "state.bin"))
        advice = "--resume continues" if kept else "--overwrite starts it again"
        expect(advice in err, f"{tag}: stderr says {advice!r}")

        # The space is back: the advice followed ends as the uninterrupted run.
        if kept:
            again = greenmps(out, "--resume")
        else:
            refused = greenmps(out, "--resume")
            expect(refused.returncode == 2 and "--overwrite starts it again" in refused.stderr,
                   f"{tag}: without a checkpoint --resume is refused, naming --overwrite "
                   f"(exit {refused.returncode}: {refused.stderr.strip()[-200:]})")
            again = greenmps(out, "--overwrite")
        expect(again.returncode == 0,
               f"{tag}: {'--resume' if kept else '--overwrite'} completes "
               f"(exit {again.returncode}: {again.stderr.strip()[-300:]})")
        expect(outputs(out) == want,
               f"{tag}: the series and snapshots are byte for byte the uninterrupted run's")

    # log.txt alone meets a full disk for three writes, then has room again (a disk that
    # something else fills for a while): the run goes on, says so once, and marks the log;
    # the series are the uninterrupted run's (an ofstream left failed stayed silent).
    out = os.path.join(work, "log-full")
    logged = greenmps(out, budget=8000, shim_env={"GREENMPS_TEST_DISK_FILE": "log.txt",
                                                  "GREENMPS_TEST_DISK_FAILURES": "3"})
    with open(os.path.join(out, "log.txt")) as f:
        log = f.read()
    expect(logged.returncode == 0 and logged.stderr.count("log.txt: a write failed at t =") == 1
           and "No space left on device" in logged.stderr,
           f"log.txt full for a while: the run completes and says so once (exit "
           f"{logged.returncode}): {logged.stderr.strip()[-300:]}")
    expect("# log.txt written again at t=" in log and "# run completed" in log,
           "log.txt full for a while: the log goes on, marked, to the end of the run")
    expect({k: v for k, v in outputs(out).items() if k.startswith("series/")} ==
           {k: v for k, v in want.items() if k.startswith("series/")},
           "log.txt full for a while: the series are the uninterrupted run's")

    # The report on a full disk (a record of the paper's study as its input): its own error,
    # naming the folder, no Python traceback.
    record = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs",
                          "study", "records", "c4-none")
    report = run([exe, "report", record, "--out", os.path.join(work, "report")],
                 dict(os.environ, LD_PRELOAD=shim, GREENMPS_TEST_DISK_BYTES="20000"))
    expect(report.returncode == 1 and "No space left on device (the report is incomplete" in
           report.stderr and "Traceback" not in report.stderr,
           f"report on a full disk: its error, no traceback (exit {report.returncode}): "
           f"{report.stderr.strip()[-300:]}")

    # The budgets above must have filled the disk in each kind of file the loop writes.
    for kind in ("vtk/particles.vtu.tmp", "checkpoint/state.bin.tmp", "series/front.csv"):
        expect(kind in named, f"the disk filled during a write of {kind} (named: {sorted(named)})")

    return checks.exit_code()


if __name__ == "__main__":
    sys.exit(main())
