#!/usr/bin/env python3
"""Runs a case with --threads 1 and --threads 2 and requires byte-identical series files.

Usage: determinism.py GREENMPS CASE.toml WORKDIR [--set KEY=VALUE ...]
"""
import filecmp
import os
import subprocess
import sys


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    exe, case, work = sys.argv[1], sys.argv[2], sys.argv[3]
    extra = sys.argv[4:]
    dirs = []
    for threads in (1, 2):
        out = os.path.join(work, f"threads{threads}")
        cmd = [exe, "run", case, "--out", out, "--threads", str(threads), "--overwrite"] + extra
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if r.returncode != 0:
            print(r.stdout)
            print(f"FAIL: {' '.join(cmd)} exited {r.returncode}")
            return 1
        dirs.append(out)
    names = sorted(os.listdir(os.path.join(dirs[0], "series")))
    if not names:
        print("FAIL: no series files")
        return 1
    bad = []
    for name in names:
        a = os.path.join(dirs[0], "series", name)
        b = os.path.join(dirs[1], "series", name)
        same = os.path.exists(b) and filecmp.cmp(a, b, shallow=False)
        rows = sum(1 for _ in open(a)) - 1
        print(f"{name}: {rows} rows, {'identical' if same else 'DIFFERENT'}")
        if not same:
            bad.append(name)
    if bad:
        print(f"FAIL: series differ between 1 and 2 threads: {bad}")
        return 1
    print("1 and 2 threads give byte-identical series")
    return 0


if __name__ == "__main__":
    sys.exit(main())
