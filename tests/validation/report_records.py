#!/usr/bin/python3
"""`greenmps report` on the committed records gives the committed reports' tables, byte for byte.

Usage: report_records.py GREENMPS WORKDIR [--only NAME]

Runs the report (python3 tools/report ... --greenmps GREENMPS) over the records each report
under docs/study/ is made of (docs/study/README.md, "The reports") into WORKDIR/NAME and
compares every table it writes (report.md, derived.md, findings.md, convergence.md and each
CSV) with the committed one, and the set of files it writes (the figures by name: their bytes
depend on matplotlib's version). A report whose committed tables are meant to change is
written again with the command its README line gives, with the reason in the commit.
"""
import argparse
import filecmp
import glob
import os
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
STUDY = os.path.join("docs", "study")


def records(pattern):
    """The record folders that match `pattern` under docs/study, as paths from the root."""
    return sorted(glob.glob(os.path.join(STUDY, pattern), root_dir=ROOT))


R = "records/"
# Each committed report: the record folders it is made of, in the order given.
REPORTS = {
    "paper-records": records(R + "*"),
    "convergence": records(R + "res*") + records(R + "c4-none-085"),
    "timestep": records(R + "res064-limit") + records("timestep-records/*"),
    "deck-height": records("deck-height-records/*") + [
        os.path.join(STUDY, R + n) for n in ("res016", "res032", "res064-limit", "c1-none",
                                             "c4-solid-horizontal-040",
                                             "c4-solid-horizontal-075")],
    "ensemble-plates": records("ensemble-records/*"),
    "paper-c1-085": records(R + "c1-none-085") + records(R + "c1-grating-*"),
    "paper-c4-085": records(R + "c4-none-085") + records(R + "c4-grating-*") + [
        os.path.join(STUDY, R + n) for n in ("c4-solid-horizontal-040-085",
                                             "c4-solid-horizontal-075-085")],
    "plate-level": [os.path.join(STUDY, R + n) for n in (
        "c4-none", "res064-limit", "c4-none-085", "c4-solid-horizontal-040",
        "c4-solid-horizontal-040-085", "c4-solid-horizontal-075",
        "c4-solid-horizontal-075-085")] + [
        os.path.join(STUDY, "timestep-records", n) for n in ("h040-064-dt100",
                                                             "h075-064-dt100")]
        + records("plate-level-records/*"),
}


def is_table(name):
    return name.endswith((".md", ".csv"))


def check(name, inputs, greenmps, workdir):
    """[failure text] of one report: its tables against the committed ones."""
    out = os.path.join(workdir, name)
    proc = subprocess.run([sys.executable, "-B", os.path.join("tools", "report"), *inputs,
                           "--out", out, "--greenmps", greenmps],
                          cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        return [f"{name}: the report failed (exit {proc.returncode}): {proc.stderr.strip()}"]
    committed = os.path.join(ROOT, STUDY, name)
    want, got = set(os.listdir(committed)), set(os.listdir(out))
    failures = [f"{name}: {what}: {', '.join(sorted(files))}"
                for what, files in (("not written", want - got), ("not committed", got - want))
                if files]
    for table in sorted(f for f in want & got if is_table(f)):
        if not filecmp.cmp(os.path.join(committed, table), os.path.join(out, table),
                           shallow=False):
            failures.append(f"{name}: {table} differs (diff {os.path.join(committed, table)} "
                            f"{os.path.join(out, table)})")
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("greenmps", help="the greenmps binary (for `greenmps facts`)")
    ap.add_argument("workdir", help="where the reports are written")
    ap.add_argument("--only", choices=sorted(REPORTS), help="one report")
    args = ap.parse_args()
    greenmps = os.path.abspath(args.greenmps)
    failures = []
    for name, inputs in REPORTS.items():
        if args.only and name != args.only:
            continue
        found = check(name, inputs, greenmps, os.path.abspath(args.workdir))
        print(f"{'FAIL' if found else 'ok  '} {name} ({len(inputs)} records)")
        failures += found
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
