#!/usr/bin/env python3
"""Every malformed or hostile case is refused by `greenmps check` with one line on stderr.

For each tests/bad-cases/NAME.toml, NAME.expect holds a regex that must match the text after
"FILE:" of that line (so it names the line number). Besides the files on disk, the runner
makes a few that are better generated than committed: a missing file, a folder, a file over
the 16 MiB limit, a file just under it. Each must give exactly one stderr line
"FILE:LINE: message", exit code 2 (not a signal, not 1), and finish within 10 s. Last, an
override with a 5 000-part key must be refused within a memory bound (deep_override).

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


def deep_override(exe, work):
    """An override whose 60 kB key has 5 000 parts ("abcdefghijk.abcdefghijk...=1") is refused
    at its first part, and its memory stays that of a small case: each table on the key's path
    used to keep its own copy of the text, 383 MB in a release build, 562 MB under the
    sanitizers (found by fuzzing). The bound, 100 MB, is above the sanitizer build's own
    footprint and far below the old growth. Problems, as a list."""
    case = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "cases",
                        "hydrostatic.toml")
    key = ".".join(["abcdefghijk"] * 5000)
    p = subprocess.Popen([exe, "check", case, "--out", os.path.join(work, "out-deep"),
                          "--set", key + "=1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err = p.stderr.read().decode("utf-8", "replace")
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    problems = []
    if p.returncode != 2:
        problems.append(f"exit {p.returncode}, expected 2")
    if not err.rstrip().endswith("=1:0: unknown table [abcdefghijk]"):
        problems.append(f"message {err[-120:]!r}")
    peak_mb = usage.ru_maxrss / 1024.0  # KiB on Linux
    if peak_mb > 100.0:
        problems.append(f"peak memory {peak_mb:.0f} MB, expected < 100 MB")
    print(f"{'FAIL' if problems else 'ok  '} deep override (5 000 parts, 60 kB): "
          f"peak {peak_mb:.0f} MB{': ' + '; '.join(problems) if problems else ''}")
    return problems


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
    if deep_override(exe, work):
        failures += 1
    print(f"{len(cases)} bad inputs ({on_disk} files in {corpus}, {len(cases) - on_disk} "
          f"generated), {failures} failed; slowest {slowest[1]} {slowest[0]:.2f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
