"""The paper's findings (SPEC §4) beside ours, with a verdict each, and their summary."""
from . import metrics as rm
from .formatting import md_table
from .paper import (PAPER_VOLUME_REDUCTION, PAPER_WALL_REDUCTION, RATIO_RANGE,
                    REPRODUCED_PP)


def verdict_reduction(ours, paper, run, status="not run"):
    if run is None:
        return f"not comparable (member {status})", None
    if ours is None:
        return "not comparable (reference missing or zero)", None
    tag = f" (h1/l0 = {run.resolution}, under-resolved)" if run.under_resolved else ""
    same_direction = (ours > 0) == (paper > 0)
    if same_direction and abs(ours - paper) <= REPRODUCED_PP:
        return "reproduced" + tag, ours
    if same_direction:
        return "direction reproduced, magnitude not" + tag, ours
    # A small paper reduction (9 %) and a small rise here (-1 %) are within the points, but the
    # load goes the other way: that is not the paper's finding.
    near = (f", though within {REPRODUCED_PP:g} points: the load goes the other way"
            if abs(ours - paper) <= REPRODUCED_PP else "")
    return "not reproduced" + near + tag, ours


def deck_ratio_finding(c1, c4):
    """The row of "C4 deck forces are about 10 times C1's" from the unprotected runs c1, c4
    (either None when not run). The verdict is on the peaks of the deck force's 50 ms means
    (rm.smoothed_peak says why); the raw peaks' ratio is printed beside it."""
    window = f"{rm.SMOOTH_WINDOW * 1e3:g} ms"
    finding = f"C4 deck forces are about 10 times C1's (peak deck_b0 Fy of the {window} mean, " \
              "no protection)"
    if c1 is None or c4 is None:
        return [finding, "≈ 10", "–", "not comparable (c1-none or c4-none not run)"]
    if not c1.deck_peak_smooth or c4.deck_peak_smooth is None:
        return [finding, "≈ 10", "–", "not comparable (no load on C1's deck)"]
    ratio = c4.deck_peak_smooth / c1.deck_peak_smooth
    raw = c4.deck_peak / c1.deck_peak if c1.deck_peak else None
    ok = RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]
    tag = " (under-resolved)" if c1.under_resolved or c4.under_resolved else ""
    if c1.resolution != c4.resolution:
        tag += f" (C1 at h1/l0 = {c1.resolution}, C4 at {c4.resolution})"
    ours = f"{ratio:.1f} ({window} means; raw peaks {raw:.1f})" if raw else f"{ratio:.1f}"
    verdict = "reproduced" if ok else \
        f"not reproduced (outside {RATIO_RANGE[0]:g}–{RATIO_RANGE[1]:g})"
    return [finding, "≈ 10", ours, verdict + tag]


def findings(best, refs, runs=()):
    """(header, rows, topics): a row per paper finding (SPEC §4) with ours and a verdict, the
    reductions judged on `best` (references.primary_runs) against refs.of; topics[i] is (what
    row i is about, of which member, whether it lacks members this study did not run), for
    findings_summary."""
    statuses = {}
    for r in runs:  # why a configuration has no complete run: "failed", "not run", ...
        if r.variant:
            continue
        if r.case or r.status != "not run":
            statuses.setdefault(r.config, r.status)
        else:
            statuses.setdefault(r.config, "not run")
    rows, topics = [], []
    for what, table, attr in (("wall impulse", PAPER_WALL_REDUCTION, "IF_wall"),
                              ("mean embarked volume", PAPER_VOLUME_REDUCTION, "Vm")):
        for event, kind, orient, lb, paper in table:
            status = statuses.get((event, kind, orient, lb), "not run")
            rows.append(reduction_finding(best.get((event, kind, orient, lb)), refs, attr,
                                          paper, status,
                                          f"{event}: {kind} {orient} lb = {lb:.3f} m reduces the "
                                          f"{what}"))
            unrun = best.get((event, kind, orient, lb)) is None and status == "not run"
            topics.append((f"the {what}", f"{event} {kind} {orient} {lb * 1e3:.0f} mm", unrun))
    for event in ("C1", "C4"):
        row, lacks_members = gratings_finding(best, event)
        rows.append(row)
        topics.append(("gratings against plates", event, lacks_members))
    c1, c4 = refs.of_event("C1"), refs.of_event("C4")
    rows.append(deck_ratio_finding(c1, c4))
    topics.append(("the C4/C1 deck-force ratio", "", c1 is None or c4 is None))
    return ["paper finding (SPEC §4)", "paper", "ours", "verdict"], rows, topics


def reduction_finding(run, refs, attr, paper, status, finding):
    """The row of one of the paper's reductions (of `attr`, I_F on a0 or V_m) for the member
    `run` (None when it has no complete run, for the reason `status`)."""
    ref = refs.of(run) if run is not None else None
    ours = None
    if run is not None and ref is not None:
        ours = rm.reduction(getattr(ref, attr), getattr(run, attr))
    verdict, _ = verdict_reduction(ours, paper, run, status)
    if refs.mismatch(run, ref):
        verdict += f" ({refs.mismatch(run, ref)})"
    return [finding, f"{paper} %", "–" if ours is None else f"{ours:.0f} %", verdict]


def gratings_finding(best, event):
    """(row, no pair run?) of "gratings carry smaller impulses than solid plates": |I_F| on
    the protection of each grating against the solid plate of its orientation and length."""
    pairs = []
    for orient in ("vertical", "horizontal"):
        for lb in (0.040, 0.075):
            g = best.get((event, "grating", orient, lb))
            s = best.get((event, "solid", orient, lb))
            if g and s and g.IF_prot is not None and s.IF_prot is not None:
                pairs.append((g.IF_prot < s.IF_prot,
                              f"{orient} {lb:.3f}: {g.IF_prot:.3g} vs {s.IF_prot:.3g}"))
    if not pairs:
        verdict = "not comparable (grating or solid members not run)"
        ours = "–"
    else:
        held = sum(1 for ok, _ in pairs if ok)
        verdict = ("reproduced" if held == len(pairs)
                   else f"not reproduced ({held}/{len(pairs)} pairs)")
        ours = "; ".join(text for _, text in pairs)
    return [f"{event}: gratings carry smaller impulses than solid plates (|I_F| on the "
            "protection, N s/m)", "grating < solid", ours, verdict], not pairs


# The verdicts of the findings table as the summary counts them, by how each begins.
VERDICT_KINDS = (("reproduced", "reproduced"), ("direction", "direction only"),
                 ("not reproduced", "not reproduced"), ("not comparable", "not comparable"))


def findings_summary(header, rows, topics):
    """The findings section of report.md: the count of each verdict, the table of the rows
    that have a verdict or a reason worth reading (a failed member, a missing reference), and
    one sentence for the rows whose members the study did not run, which in a study of a few
    members would otherwise fill the table (findings.md keeps every row)."""
    counts = {label: 0 for _, label in VERDICT_KINDS}
    for row in rows:
        counts[next(label for start, label in VERDICT_KINDS if row[3].startswith(start))] += 1
    tally = ", ".join(f"{n} {label}" for label, n in counts.items())
    lines = [f"**{tally}** (of {len(rows)} findings).", ""]
    unrun = [i for i, (_, _, lacks_members) in enumerate(topics) if lacks_members]
    shown = [row for i, row in enumerate(rows) if i not in unrun]
    if shown:
        lines.append(md_table(header, shown))
    if unrun:
        groups = {}
        for i in unrun:
            what, of, _ = topics[i]
            groups.setdefault(what, []).append(of)
        parts = [f"{what} ({', '.join(x for x in ofs if x)})" if any(ofs) else what
                 for what, ofs in groups.items()]
        lines += [f"Not comparable, for want of members this study did not run "
                  f"({len(unrun)} findings, every row in findings.md): " + "; ".join(parts) + ".",
                  ""]
    return "\n".join(lines)
