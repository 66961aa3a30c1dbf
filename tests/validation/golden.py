#!/usr/bin/env python3
"""The golden record: SHA-256 of every series and snapshot of three short runs, compared with
tests/validation/golden.json so that a change meant to change no result is shown to change none.

Usage: golden.py GREENMPS WORKDIR [--regenerate]

The runs: the dam break to 0.3 s, the hydrostatic case (hexagonal rows, a 1 s settling) to
0.6 s and C4 without protection at h1/l0 = 16 to 0.6 s, each with --threads 2. A hash is of
the file's bytes: any change of any value in any digit shows. The bytes depend on the compiler
and on the CPU the build is optimised for (-march=native, FMA contraction), so golden.json
records both; on another compiler or CPU the comparison cannot say anything and the test is
skipped (exit 77), naming what differs: regenerate it there with --regenerate.

--regenerate rewrites golden.json: only for a change that means to change the results, with
the reason in its commit (STYLE.md, "Golden time series").
"""
import hashlib
import json
import os
import platform
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
RECORD = os.path.join(HERE, "golden.json")
SKIP = 77

RUNS = {
    "dam-break": ("cases/dam-break.toml", ["time.end=0.3"]),
    "hydrostatic": ("cases/hydrostatic.toml",
                    ["time.end=0.6", "settle.time=1.0", "time.snapshot_interval=0.2"]),
    "c4-none-16": ("cases/green-water/c4-none.toml",
                   ["green_water.resolution=16", "time.end=0.6", "time.snapshot_interval=0.1"]),
}


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def cpu_flags():
    """The SHA-256 (first 12 hex digits) of the CPU's feature flags: -march=native builds for
    them."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = " ".join(sorted(line.split(":", 1)[1].split()))
                    return hashlib.sha256(flags.encode()).hexdigest()[:12]
    except OSError:
        pass
    return "unknown"


def run_case(exe, work, name, case, sets):
    out = os.path.join(work, name)
    cmd = [exe, "run", os.path.join(ROOT, case), "--out", out, "--threads", "2", "--overwrite"]
    for s in sets:
        cmd += ["--set", s]
    # Passive waiting: beside other work, spinning OpenMP threads that share a core crawl
    # (the results do not depend on it: every loop is deterministic).
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    if r.returncode != 0:
        print(r.stdout[-4000:])
        raise SystemExit(f"FAIL: {' '.join(cmd)} exited {r.returncode}")
    return out


def hashes(folder):
    """{relative path: sha256} of series/*.csv and vtk/*.vtu, vtk/*.pvd."""
    found = {}
    for sub, ends in (("series", (".csv",)), ("vtk", (".vtu", ".pvd"))):
        d = os.path.join(folder, sub)
        for name in sorted(os.listdir(d)):
            if name.endswith(ends):
                with open(os.path.join(d, name), "rb") as f:
                    found[f"{sub}/{name}"] = hashlib.sha256(f.read()).hexdigest()
    return found


def main():
    args = [a for a in sys.argv[1:] if a != "--regenerate"]
    regenerate = "--regenerate" in sys.argv[1:]
    if len(args) != 2:
        print(__doc__)
        return 2
    exe, work = args
    results, compiler = {}, None
    for name, (case, sets) in RUNS.items():
        out = run_case(exe, work, name, case, sets)
        results[name] = hashes(out)
        with open(os.path.join(out, "provenance.json")) as f:
            compiler = json.load(f).get("compiler")
    fingerprint = {"compiler": compiler, "cpu": cpu_model(), "cpu_flags": cpu_flags()}
    if regenerate:
        with open(RECORD, "w") as f:
            json.dump({"fingerprint": fingerprint, "runs": RUNS, "hashes": results}, f, indent=1,
                      sort_keys=True)
            f.write("\n")
        count = sum(len(h) for h in results.values())
        print(f"wrote {RECORD}: {count} files of {len(results)} runs")
        return 0
    with open(RECORD) as f:
        golden = json.load(f)
    if golden["fingerprint"] != fingerprint:
        print(f"SKIP: golden.json was recorded with {golden['fingerprint']}, this build is "
              f"{fingerprint}: the bytes are not comparable; run golden.py --regenerate here")
        return SKIP
    if golden["runs"] != json.loads(json.dumps(RUNS)):
        print("FAIL: golden.json records other runs than golden.py makes: --regenerate")
        return 1
    bad = []
    for name, files in golden["hashes"].items():
        now = results.get(name, {})
        for path in sorted(set(files) | set(now)):
            if files.get(path) != now.get(path):
                bad.append(f"{name}/{path}")
        print(f"{name}: {len(files)} files, {sum(files.get(p) == now.get(p) for p in files)} "
              "identical")
    if bad:
        print(f"FAIL: {len(bad)} files differ from the golden record: {bad[:12]}")
        return 1
    print(f"golden: all {sum(len(h) for h in golden['hashes'].values())} files identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
