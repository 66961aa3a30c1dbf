"""`greenmps report`: python3 tools/report DIR... [--out OUT] [--greenmps PATH] (the package's
docstring, __init__.py, lists what it writes)."""
import argparse
import os
import sys

if not __package__:  # run as a folder (python3 tools/report): import it as the package
    sys.path[0] = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

import report  # noqa: E402
from report import ReportError, document, facts  # noqa: E402
from report.ensembles import ensemble_reductions, ensembles  # noqa: E402
from report.figures import plot_site, plot_steps, plots  # noqa: E402
from report.findings import findings  # noqa: E402
from report.formatting import md_table, write_csv  # noqa: E402
from report.references import References, primary_runs  # noqa: E402
from report.runs import collect  # noqa: E402
from report.sensitivity import (impulse_windows, site_rows, site_sensitivity,  # noqa: E402
                                step_rows, step_sensitivity, tf_sensitivity)
from report.tables import convergence, derived_rows  # noqa: E402

PROG = "report"
REPORT_DIR = None  # the report folder, once known: named when a write into it fails


def fail(message):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(1)


def write_text(out, name, text):
    with open(os.path.join(out, name), "w") as f:
        f.write(text)


def table_files(out, name, table):
    """Writes (header, rows) to OUT/NAME (CSV) when there is a table: [its Markdown] or []."""
    if table is None:
        return []
    write_csv(os.path.join(out, name), table[0], table[1])
    return [md_table(table[0], table[1])]


def event_tables(out, stem, tables):
    """Per (event, header, rows): OUT/STEM_EVENT.csv, and the Markdown blocks of them all."""
    blocks = []
    for event, header, rows in tables:
        write_csv(os.path.join(out, f"{stem}_{event}.csv"), header, rows)
        blocks += [f"### {event}", "", md_table(header, rows)]
    return blocks


def site_files(out, runs, defaults, plt):
    """site_KEY.csv and fig_site_KEY.png per site key that differs: the Markdown blocks."""
    blocks = []
    for key, lines in site_sensitivity(runs, defaults):
        header, rows = site_rows(key, lines)
        write_csv(os.path.join(out, f"site_{key}.csv"), header, rows)
        fname = plot_site(out, key, lines, plt, defaults[key])
        blocks += [f"### {key}", "", md_table(header, rows),
                   f"![Sensitivity to {key}]({fname})", "",
                   f"*Sensitivity to {key}: the derived quantities against it, a line per "
                   "configuration and resolution; dotted, SPEC §3's value.*", ""]
    return blocks


def step_files(out, runs, refs, plt):
    """timestep.csv and fig_timestep.png when runs differ in time.step alone: the blocks."""
    lines = step_sensitivity(runs)
    if not lines:
        return []
    header, rows = step_rows(lines, refs)
    write_csv(os.path.join(out, "timestep.csv"), header, rows)
    fname = plot_steps(out, lines, refs, plt)
    return [md_table(header, rows), f"![Sensitivity to the time step]({fname})", "",
            "*Sensitivity to the time step: the derived quantities and a protection's "
            "wall reduction against Δt, a line per configuration.*", ""]


def write_report(out, runs, studies, site_defaults, plt):
    """Every file of the report into `out`, report.md last."""
    best = primary_runs(runs)
    refs = References(runs, best)
    header, rows = derived_rows(runs, refs)
    write_csv(os.path.join(out, "derived.csv"), header, rows)
    parts = {"derived": md_table(header, rows), "findings": findings(best, refs, runs)}
    write_text(out, "derived.md", parts["derived"])
    write_text(out, "findings.md", md_table(*parts["findings"][:2]))
    parts["ensembles"] = table_files(out, "ensembles.csv", ensembles(runs))
    parts["ensemble_reductions"] = table_files(out, "ensemble_reductions.csv",
                                               ensemble_reductions(runs))
    conv = convergence(runs)
    parts["convergence"] = table_files(out, "convergence.csv", conv[:2] if conv else None)
    if parts["convergence"]:
        write_text(out, "convergence.md", parts["convergence"][0])
    parts["figures"] = plots(out, best, refs, conv, plt)
    parts["site"] = site_files(out, runs, site_defaults, plt)
    parts["timestep"] = step_files(out, runs, refs, plt)
    parts["tf_sensitivity"] = event_tables(out, "tf_sensitivity", tf_sensitivity(runs, refs))
    parts["impulse_windows"] = event_tables(out, "impulse_windows", impulse_windows(runs, refs))
    write_text(out, "report.md", document.report_md(studies, runs, parts))


def pyplot():
    """matplotlib's pyplot on the Agg backend, or the error that says where to get it."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ReportError(f"matplotlib is missing ({exc}); run with Debian's /usr/bin/python3 "
                          "(python3-matplotlib, scripts/install-deps.sh)") from None
    return plt


def main():
    ap = argparse.ArgumentParser(prog=PROG, description=report.__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", help="run folders or study folders")
    ap.add_argument("--out", help="report folder")
    ap.add_argument("--greenmps", default="greenmps",
                    help="the greenmps binary, for `greenmps facts` (default: greenmps on PATH)")
    args = ap.parse_args()
    for d in args.dirs:
        if not os.path.isdir(d):
            raise ReportError(f"{d}: no such folder")
    runs, studies, known = collect(args.dirs, facts.from_binary(args.greenmps))
    if not runs:
        raise ReportError("no runs in " + ", ".join(args.dirs))
    out = args.out or (os.path.join(args.dirs[0], "report") if len(args.dirs) == 1 and studies
                       else "report")
    global REPORT_DIR
    REPORT_DIR = out
    os.makedirs(out, exist_ok=True)
    write_report(out, runs, studies, known.site_defaults, pyplot())
    complete = sum(1 for r in runs if r.complete)
    print(f"report: {complete} run(s) -> {os.path.join(out, 'report.md')}")


if __name__ == "__main__":
    try:
        main()
    except ReportError as exc:
        fail(str(exc))
    except OSError as exc:  # a full disk, a folder not writable: what and where, no traceback
        where = f"{exc.filename or REPORT_DIR}: " if exc.filename or REPORT_DIR else ""
        fail(f"{where}{exc.strerror or exc} (the report is incomplete; run it again once "
             "fixed)")
