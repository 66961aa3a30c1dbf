#!/usr/bin/env python3
"""Every malformed or hostile case is refused by `greenmps check` with one line on stderr.

For each tests/bad-cases/NAME.toml, NAME.expect holds a regex that must match the text after
"FILE:" of that line (so it names the line number). Besides the files on disk, the runner
makes a few that are better generated than committed: a missing file, a folder, a file over
the 16 MiB limit, a file just under it. Each must give exactly one stderr line
"FILE:LINE: message", exit code 2 (not a signal, not 1), and finish within 10 s.

Usage: bad_cases.py GREENMPS BAD_CASES_DIR WORKDIR
"""
import os
import re
import shutil
import subprocess
import sys
import time

TIMEOUT = 10


def generated(work):
    """(path, expect regex) for the inputs made here."""
    cases = []
    missing = os.path.join(work, "no-such-case.toml")
    cases.append((missing, r"^0: cannot open case file \(No such file or directory\)"))
    folder = os.path.join(work, "a-folder.toml")
    os.makedirs(folder, exist_ok=True)
    cases.append((folder, r"^0: cannot open case file \(Is a directory\)"))
    huge = os.path.join(work, "huge.toml")
    with open(huge, "w") as f:
        line = "# " + "x" * 1022 + "\n"
        for _ in range(17 * 1024):
            f.write(line)
    cases.append((huge, r"^0: case file is too large \(\d+ bytes; the limit is 16 MiB\)"))
    # Just under the limit: 15 MiB of valid comments, then an unknown key; parsed in time.
    big = os.path.join(work, "big-but-allowed.toml")
    with open(big, "w") as f:
        f.write('[case]\nname = "big"\n')
        line = "# " + "y" * 1022 + "\n"
        for _ in range(15 * 1024):
            f.write(line)
        f.write("surprise = 1\n")
    cases.append((big, r'^15363: unknown key "surprise" in \[case\]'))
    return cases


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    exe, corpus, work = sys.argv[1:]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    cases = []
    for name in sorted(os.listdir(corpus)):
        if not name.endswith(".toml"):
            continue
        path = os.path.join(corpus, name)
        expect_file = path[: -len(".toml")] + ".expect"
        if not os.path.exists(expect_file):
            print(f"FAIL {name}: no {os.path.basename(expect_file)}")
            return 1
        with open(expect_file, encoding="utf-8") as f:
            cases.append((path, f.read().strip()))
    on_disk = len(cases)
    cases += generated(work)
    failures = 0
    slowest = (0.0, "")
    for path, expect in cases:
        label = os.path.basename(path)
        t0 = time.time()
        try:
            r = subprocess.run([exe, "check", path, "--out", os.path.join(work, "out")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            print(f"FAIL {label}: no answer within {TIMEOUT} s")
            failures += 1
            continue
        elapsed = time.time() - t0
        slowest = max(slowest, (elapsed, label))
        err = r.stderr.decode("utf-8", "replace")
        lines = err.splitlines()
        problems = []
        if r.returncode < 0:
            problems.append(f"killed by signal {-r.returncode}")
        elif r.returncode != 2:
            problems.append(f"exit {r.returncode}, expected 2")
        if len(lines) != 1:
            problems.append(f"{len(lines)} stderr lines, expected 1")
        if lines:
            first = lines[0]
            if not first.startswith(path + ":"):
                problems.append("the line does not start with FILE:")
            elif not re.match(r"^\d+: \S", first[len(path) + 1:]):
                problems.append("no LINE: after FILE:")
            elif not re.search(expect, first[len(path) + 1:]):
                problems.append(f"does not match /{expect}/")
        if problems:
            failures += 1
            print(f"FAIL {label}: {'; '.join(problems)}\n  stderr: {err[:500]!r}")
        else:
            print(f"ok   {label}: {lines[0][len(path) + 1:][:110]}")
    print(f"{len(cases)} bad inputs ({on_disk} files in {corpus}, {len(cases) - on_disk} "
          f"generated), {failures} failed; slowest {slowest[1]} {slowest[0]:.2f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
