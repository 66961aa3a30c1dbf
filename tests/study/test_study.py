#!/usr/bin/python3
"""`greenmps study` and `greenmps report` end to end on a tiny two-member study.

  test_study.py GREENMPS WORKDIR [SHIM]

Checks, in WORKDIR (emptied first):
  list       --list names both members "to run" and runs nothing;
  run        --jobs 2 runs both members to "completed" and writes the report (report.md,
             derived.csv with both runs, the figures) and study.json;
  snapshot   tools/plot_snapshot.py draws a member's snapshot;
  skip       a second study call skips both (their series files are not rewritten);
  changed    a study whose members' case changed is refused (exit 2) before anything runs,
             the old run folders untouched;
  resume     a study killed with SIGKILL (study and member) in the middle of a member resumes
             it from its checkpoint, and the resumed series are byte-identical to an
             uninterrupted study's;
  sigint     SIGINT to a one-job study of two members while the first runs: the study stops
             within seconds (exit 130), the first member interrupted and resumable, the second
             not started (a study that kept looping over its unstarted members was a bug);
  slurm      --emit-slurm writes an array with one task per member; each task script run as
             Slurm would (SLURM_ARRAY_TASK_ID set) completes its member, the report script
             writes the report, and submit.sh chains the report after the array (a stand-in
             sbatch records the calls; tests/study/slurm_cluster.py runs them on real Slurm);
  disk full  (with SHIM, tests/tools/disk_full.c) a member whose disk fills mid-run cannot
             record its end: the study says it stopped (not FAILED), exit 130, and the next
             call, with the space back, resumes it to completion;
  bad        every tests/study/bad/*.toml is refused with exit 2 and FILE:LINE: message
             containing the text of its first-line "# expect: ..." comment.
"""
import filecmp
import glob
import json
import os
import shutil
import re
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TINY = os.path.join(HERE, "tiny.toml")
TIMEOUT = 300
failures = []


def check(ok, what, detail=""):
    print(("ok    " if ok else "FAIL  ") + what + ("" if ok or not detail else f"\n      {detail}"))
    if not ok:
        failures.append(what)


def run(cmd, cwd, env=None):
    return subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, timeout=TIMEOUT, env=env)


def status(folder):
    try:
        with open(os.path.join(folder, "provenance.json")) as f:
            return json.load(f)["status"]
    except (OSError, ValueError, KeyError):
        return None


def study_copy(path, name, output, sets, members_h0=("0.171", "0.3")):
    """A study file like tiny.toml with its own name, output folder and common overrides."""
    base = os.path.join(os.path.dirname(TINY), "..", "..", "cases", "green-water", "c4-none.toml")
    set_list = ", ".join(f'"{s}"' for s in sets)
    with open(path, "w") as f:
        f.write(f"""[study]
name = "{name}"
base = "{os.path.abspath(base)}"
output = "{output}"
set = [{set_list}]

[[matrix]]
[[matrix.axis]]
key = "green_water.h0"
values = [{", ".join(members_h0)}]
labels = [{", ".join('"c%d-none"' % (1 if h == "0.171" else 4) for h in members_h0)}]
""")
    return path


def main():
    if len(sys.argv) not in (3, 4):
        print(__doc__)
        return 2
    exe, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    shim = os.path.abspath(sys.argv[3]) if len(sys.argv) == 4 else None
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    out = os.path.join(work, "runs", "tiny")

    # list
    r = run([exe, "study", TINY, "--list"], work)
    check(r.returncode == 0 and r.stdout.count("to run") == 2 and not os.path.exists(out),
          "list: both members to run, nothing run")

    # run (two jobs of one thread each)
    r = run([exe, "study", TINY, "--jobs", "2", "--threads", "2"], work)
    check(r.returncode == 0, "run: exit 0", f"exit {r.returncode}: {r.stderr[-400:]}")
    for m in ("c1-none", "c4-none"):
        check(status(os.path.join(out, m)) == "completed", f"run: {m} completed")
    with open(os.path.join(out, "study.json")) as f:
        manifest = json.load(f)
    check([m["state"] for m in manifest["members"]] == ["complete", "complete"],
          "run: study.json lists both members complete")
    report = os.path.join(out, "report")
    check(os.path.exists(os.path.join(report, "report.md")), "run: report.md written")
    with open(os.path.join(report, "derived.csv")) as f:
        lines = f.read().splitlines()
    check(len(lines) == 3 and lines[1].startswith("c1-none,C1") and lines[2].startswith("c4-none,C4"),
          "run: derived.csv holds both runs with their events")
    for fig in ("fig3_wave_deck.png", "fig4_wall_force.png", "fig5_protection_force.png",
                "fig6_impulses.png", "fig7_volume.png"):
        check(os.path.getsize(os.path.join(report, fig)) > 1000, f"run: {fig} drawn")

    # a snapshot picture of a member (tools/plot_snapshot.py)
    png = os.path.join(work, "snapshot.png")
    r = run([sys.executable, "-B", os.path.join(HERE, "..", "..", "tools", "plot_snapshot.py"),
             os.path.join(out, "c4-none"), "--time", "0.02", "--field", "speed", "--out", png], work)
    check(r.returncode == 0 and os.path.getsize(png) > 1000, "plot_snapshot: a member's snapshot drawn",
          r.stderr[-300:])

    # skip
    series = os.path.join(out, "c4-none", "series", "wall_a0.csv")
    before = os.stat(series).st_mtime_ns
    r = run([exe, "study", TINY, "--no-report"], work)
    check(r.returncode == 0 and r.stderr.count("is complete: skipped") == 2,
          "skip: both complete members skipped")
    check(os.stat(series).st_mtime_ns == before, "skip: series not rewritten")
    # A member written by an older greenmps: its case.toml lacks a key added since (here
    # time.checkpoint_wall_interval, at its default). It reads back to the same case, so it
    # is still complete.
    case_toml = os.path.join(out, "c1-none", "case.toml")
    with open(case_toml) as f:
        text = f.read()
    with open(case_toml, "w") as f:
        f.write("".join(l for l in text.splitlines(True)
                        if not l.startswith("checkpoint_wall_interval =")))
    r = run([exe, "study", TINY, "--no-report"], work)
    check(r.returncode == 0 and r.stderr.count("is complete: skipped") == 2,
          "skip: a member whose case.toml lacks a key added since is still complete",
          r.stderr[-300:])

    # changed
    changed = study_copy(os.path.join(work, "changed.toml"), "tiny", out,
                         ["green_water.resolution=16", "time.end=0.04",
                          "time.snapshot_interval=0.01"])
    r = run([exe, "study", changed], work)
    check(r.returncode == 2 and "hold a run of a different case" in r.stderr
          and os.stat(series).st_mtime_ns == before,
          "changed: refused with exit 2, run folders untouched")

    # resume: SIGKILL the study and its member mid-run, rerun, compare with an uninterrupted one
    sets = ["green_water.resolution=16", "time.end=0.6", "time.snapshot_interval=0.1",
            "time.checkpoint_interval=0.05"]
    killed = study_copy(os.path.join(work, "killed.toml"), "killed",
                        os.path.join(work, "killed"), sets, ("0.3",))
    whole = study_copy(os.path.join(work, "whole.toml"), "whole",
                       os.path.join(work, "whole"), sets, ("0.3",))
    proc = subprocess.Popen([exe, "study", killed, "--threads", "1", "--no-report"], cwd=work,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    member = os.path.join(work, "killed", "c4-none")
    deadline = time.time() + TIMEOUT
    log = os.path.join(member, "log.txt")
    while time.time() < deadline and proc.poll() is None:
        if os.path.exists(os.path.join(member, "checkpoint", "state.bin")):
            with open(log) as f:
                last = [l for l in f.read().splitlines() if l[:1].isdigit()]
            if last and float(last[-1].split()[1]) > 0.15:
                break
        time.sleep(0.05)
    alive = proc.poll() is None
    if alive:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    check(alive and status(member) == "running", "resume: killed mid-member (status running)")
    r = run([exe, "study", killed, "--threads", "1", "--no-report"], work)
    check(r.returncode == 0 and "resuming c4-none" in r.stderr and status(member) == "completed",
          f"resume: rerun resumes the member and completes (exit {r.returncode})")
    r = run([exe, "study", whole, "--threads", "1", "--no-report"], work)
    ref = os.path.join(work, "whole", "c4-none")
    names = sorted(os.listdir(os.path.join(ref, "series")))
    same = [n for n in names if filecmp.cmp(os.path.join(ref, "series", n),
                                            os.path.join(member, "series", n), shallow=False)]
    check(r.returncode == 0 and names and same == names,
          f"resume: series byte-identical to the uninterrupted study ({len(same)}/{len(names)})")

    # killed before its first checkpoint: the next call starts the member again over its
    # folder (run --overwrite), since a run folder is otherwise never written over
    early_sets = [x for x in sets if not x.startswith("time.checkpoint_interval")] + \
        ["time.checkpoint_interval=100"]
    early = study_copy(os.path.join(work, "early.toml"), "early", os.path.join(work, "early"),
                       early_sets, ("0.3",))
    proc = subprocess.Popen([exe, "study", early, "--threads", "1", "--no-report"], cwd=work,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    member = os.path.join(work, "early", "c4-none")
    deadline = time.time() + TIMEOUT
    while time.time() < deadline and proc.poll() is None:
        if os.path.exists(os.path.join(member, "series", "wall_a0.csv")) and \
                os.path.getsize(os.path.join(member, "series", "wall_a0.csv")) > 300:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    cp = os.path.join(member, "checkpoint")
    check(status(member) == "running" and not (os.path.isdir(cp) and os.listdir(cp)),
          "early: killed before its first checkpoint (status running, no checkpoint)")
    r = run([exe, "study", early, "--threads", "1", "--no-report"], work)
    check(r.returncode == 0 and "starting c4-none" in r.stderr and status(member) == "completed",
          f"early: the next call runs it again and completes (exit {r.returncode})",
          r.stderr[-300:])

    # member killed: SIGKILL the member alone (as the OOM killer would; its pid is in its
    # folder's lock file): the study calls it stopped by a signal, not failed, and the next
    # call resumes it
    alone = study_copy(os.path.join(work, "alone.toml"), "alone", os.path.join(work, "alone"),
                       sets, ("0.3",))
    proc = subprocess.Popen([exe, "study", alone, "--threads", "1", "--no-report"], cwd=work,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    member = os.path.join(work, "alone", "c4-none")
    deadline = time.time() + TIMEOUT
    while time.time() < deadline and proc.poll() is None and \
            not os.path.exists(os.path.join(member, "checkpoint", "state.bin")):
        time.sleep(0.05)
    # While it runs, a second study on its folder is refused before it launches anything.
    second = run([exe, "study", alone, "--threads", "1", "--no-report"], work)
    check(second.returncode == 2 and f"is in use by another greenmps study (process {proc.pid})"
          in second.stderr, f"study in use: a second study refused (exit {second.returncode})",
          second.stderr[-300:])
    listed = run([exe, "study", alone, "--list"], work)
    check(listed.returncode == 0 and re.search(r"c4-none\s+running", listed.stdout),
          "study in use: --list shows the member running now", listed.stdout[-300:])
    with open(os.path.join(member, ".greenmps.lock")) as f:
        os.kill(int(f.read().strip()), signal.SIGKILL)
    _, err = proc.communicate(timeout=TIMEOUT)
    with open(os.path.join(work, "alone", "study.json")) as f:
        state = json.load(f)["members"][0]["state"]
    check(proc.returncode == 130 and "c4-none stopped by signal 9 (resumed at the next call)"
          in err and "FAILED" not in err and state == "to resume",
          f"member killed: not a failure (exit {proc.returncode}, state {state})", err[-300:])
    r = run([exe, "study", alone, "--threads", "1", "--no-report"], work)
    check(r.returncode == 0 and "resuming c4-none" in r.stderr and status(member) == "completed",
          f"member killed: the next call resumes it and completes (exit {r.returncode})")

    # disk full: the member's disk fills after its first checkpoint (a byte budget of 60 % of
    # what the member writes, measured first with the shim counting)
    if shim:
        full_sets = ["green_water.resolution=16", "time.end=0.2", "time.snapshot_interval=0.1",
                     "time.checkpoint_interval=0.05"]
        full = study_copy(os.path.join(work, "full.toml"), "full", os.path.join(work, "full"),
                          full_sets, ("0.3",))
        count = os.path.join(work, "full-bytes.txt")
        r = run([exe, "study", full, "--threads", "1", "--no-report"], work,
                dict(os.environ, LD_PRELOAD=shim, GREENMPS_TEST_DISK_REPORT=count))
        with open(count) as f:
            member_bytes = max(int(x) for x in f.read().split())  # the study writes less
        check(r.returncode == 0 and member_bytes > 100_000,
              f"disk full: measured ({member_bytes} bytes written by the member)")
        shutil.rmtree(os.path.join(work, "full"))
        budget = str(int(0.6 * member_bytes))
        r = run([exe, "study", full, "--threads", "1", "--no-report"], work,
                dict(os.environ, LD_PRELOAD=shim, GREENMPS_TEST_DISK_BYTES=budget))
        with open(os.path.join(work, "full", "study.json")) as f:
            state = json.load(f)["members"][0]["state"]
        member = os.path.join(work, "full", "c4-none")
        check(r.returncode == 130 and "c4-none stopped without recording its end (exit 3" in
              r.stderr and "resumed at the next call" in r.stderr and "FAILED" not in r.stderr
              and state == "to resume" and status(member) == "running",
              f"disk full: the member stopped, not failed (exit {r.returncode}, state {state})",
              r.stderr[-400:])
        r = run([exe, "study", full, "--threads", "1", "--no-report"], work)
        check(r.returncode == 0 and "resuming c4-none" in r.stderr and
              status(member) == "completed",
              f"disk full: with the space back the next call resumes it (exit {r.returncode})",
              r.stderr[-300:])

    # sigint: the study stops once its running member has, with members left unstarted
    two = study_copy(os.path.join(work, "sigint.toml"), "sigint", os.path.join(work, "sigint"),
                     sets)
    proc = subprocess.Popen([exe, "study", two, "--jobs", "1", "--threads", "1", "--no-report"],
                            cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    first = os.path.join(work, "sigint", "c1-none")
    deadline = time.time() + TIMEOUT
    while time.time() < deadline and proc.poll() is None and \
            not os.path.exists(os.path.join(first, "series", "wall_a0.csv")):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=60)
        stopped = True
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        stopped = False
    check(stopped and proc.returncode == 130 and status(first) == "interrupted"
          and not os.path.exists(os.path.join(work, "sigint", "c4-none")),
          f"sigint: study stopped (exit {proc.returncode}), first member interrupted, "
          f"second not started", err[-300:])

    # slurm: emitted scripts, run as Slurm runs them
    sl = os.path.join(work, "slurm")
    s_out = os.path.join(work, "slurm-study")
    sstudy = study_copy(os.path.join(work, "slurm.toml"), "slurmtiny", s_out,
                        ["green_water.resolution=16", "time.end=0.03",
                         "time.snapshot_interval=0.01"])
    r = run([exe, "study", sstudy, "--emit-slurm", sl, "--threads", "1"], work)
    check(r.returncode == 0, "slurm: --emit-slurm exit 0")
    with open(os.path.join(sl, "study.sbatch")) as f:
        array = f.read()
    check("#SBATCH --array=0-1\n" in array and "#SBATCH --cpus-per-task=1\n" in array
          and "--member-index \"${SLURM_ARRAY_TASK_ID" in array and os.path.abspath(sstudy) in array
          and "#SBATCH --signal=B:TERM@" in array,
          "slurm: study.sbatch is a 2-task array running one member per task")
    check(not os.path.exists(s_out), "slurm: emitting runs nothing")
    # Both tasks at once, as Slurm starts an array: each writes study.json at its start and
    # its end, and the last one written must hold both members complete (it used to keep
    # the other member's state as the task had seen it at its start: "to run").
    tasks = []
    for k in (0, 1):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(k), SLURM_CPUS_PER_TASK="1")
        tasks.append(subprocess.Popen(["bash", os.path.join(sl, "study.sbatch")], cwd=work,
                                      env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                      text=True))
    for k, task in enumerate(tasks):
        _, err = task.communicate(timeout=TIMEOUT)
        check(task.returncode == 0, f"slurm: array task {k} exit 0", err[-300:])
    check(status(os.path.join(s_out, "c1-none")) == "completed"
          and status(os.path.join(s_out, "c4-none")) == "completed", "slurm: tasks completed both members")
    with open(os.path.join(s_out, "study.json")) as f:
        states = [m["state"] for m in json.load(f)["members"]]
    check(states == ["complete", "complete"],
          f"slurm: tasks side by side leave study.json with both members complete ({states})")
    r = run(["bash", os.path.join(sl, "report.sbatch")], work)
    check(r.returncode == 0 and os.path.exists(os.path.join(s_out, "report", "report.md")),
          "slurm: report.sbatch writes the report")
    env = dict(os.environ, SLURM_ARRAY_TASK_ID="5", SLURM_CPUS_PER_TASK="1")
    r = run(["bash", os.path.join(sl, "study.sbatch")], work, env)
    check(r.returncode == 2 and "out of range" in r.stderr, "slurm: a task index past the array is refused")
    fake = os.path.join(work, "fakebin")
    os.makedirs(fake)
    calls = os.path.join(work, "sbatch-calls.txt")
    with open(os.path.join(fake, "sbatch"), "w") as f:
        f.write(f"#!/bin/bash\necho \"$*\" >> {calls}\n"
                f"n=$(wc -l < {calls}); echo \"$((1000 + n));cluster\"\n")
    os.chmod(os.path.join(fake, "sbatch"), 0o755)
    env = dict(os.environ, PATH=fake + ":" + os.environ["PATH"])
    r = run(["bash", os.path.join(sl, "submit.sh")], work, env)
    with open(calls) as f:
        sub = f.read().splitlines()
    check(r.returncode == 0 and len(sub) == 2 and sub[0].endswith("study.sbatch")
          and "--dependency=afterany:1001 " in sub[1] and sub[1].endswith("report.sbatch"),
          f"slurm: submit.sh submits the array, then the report after it ({sub})")

    # bad study files
    bad = sorted(glob.glob(os.path.join(HERE, "bad", "*.toml")))
    check(len(bad) >= 8, f"bad: {len(bad)} bad study files")
    for path in bad:
        with open(path) as f:
            first = f.readline()
        expect = first.split("# expect:", 1)[1].strip() if "# expect:" in first else None
        r = run([exe, "study", path], work)
        msg = r.stderr.strip().splitlines()
        ok = (r.returncode == 2 and len(msg) == 1 and msg[0].startswith(path + ":")
              and expect is not None and expect in msg[0])
        check(ok, f"bad: {os.path.basename(path)} -> {msg[-1] if msg else '(nothing)'}")
    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
