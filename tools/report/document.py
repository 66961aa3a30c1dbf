"""report.md: the runs, the derived quantities, the findings and every table and figure the
report made, each section with the words that say how to read it."""
from . import metrics as rm
from .findings import findings_summary
from .formatting import md_table
from .paper import CONVERGED_RESOLUTION, REPRODUCED_PP
from .runs import wall_time

DERIVED_INTRO = (
    "I_p = ∫_0^{t_p} p dt at c0, t_p the end of the first pressure peak (smoothed over "
    f"{rm.SMOOTH_WINDOW * 1e3:g} ms, from above {rm.PEAK_START_FRACTION:.0%} of its "
    f"maximum until back below {rm.PEAK_END_FRACTION:.0%}); I_F = ∫_0^{{t_f}} F dt "
    "with t_f = 1.3 s (C1), 1.7 s (C4), the protection's as |(∫Fx, ∫Fy)|; V_m = mean "
    f"of V in R0 from t_0 (V first above {rm.ONSET_FRACTION:.0%} of its maximum) to "
    "t_f. Reductions: (ref − value)/|ref| against the unprotected run of the same "
    "event (negative: the protection increases it). Per unit width.")

FINDINGS_INTRO = (
    f"Reduction verdicts: *reproduced* when the load goes the paper's way and within "
    f"±{REPRODUCED_PP:g} percentage points of it; *direction reproduced* when it goes "
    "the same way by more or less; *not reproduced* when it goes the other way; runs below "
    f"h1/l0 = {CONVERGED_RESOLUTION} (where the paper's I_p converges) are marked "
    "under-resolved.")

# The sections report.md holds when the runs give them: (title, the words before the body,
# the key of the body in report_md's `parts`).
OPTIONAL_SECTIONS = (
    ("Ensembles: the run-to-run spread",
     "Runs that differ only in `particles.jitter_seed` (their fluid particles "
     "displaced at the start by a random vector of at most `particles.jitter` l0 "
     "per coordinate): how far one run's number can move under a perturbation far "
     "below the resolution. Below each ensemble, the other runs of the same "
     "configuration and resolution, with what differs in their case and their "
     "distance from the ensemble's mean in standard deviations. A difference "
     "between two single runs smaller than this spread is not a difference.",
     "ensembles"),
    ("Reductions from ensembles",
     "Per protected ensemble with an unprotected one of the same event, site, "
     "resolution and method: the reduction of the two ensembles' means, "
     "R = (|m_ref| − |m|)/|m_ref|; its standard error (from each mean's s/√n, "
     "first-order propagation); one run's spread (from each ensemble's s: how far "
     "a reduction from one protected and one reference run may lie from R); the "
     "paper's reduction and its distance from R in standard errors; and the "
     "findings' verdict applied to R, unless |R| is below two standard errors (no "
     "change distinguishable).",
     "ensemble_reductions"),
    ("Sensitivity to the end of the force integration",
     "The reduction of the impulse on a0 with I_F = ∫_0^{t_f} Fx dt taken up to "
     "other ends t_f, each run against the reference of the derived table; the "
     "last column of ours is the event's own t_f, the one the findings use. Water "
     "that a protection turns away at the impact may reach a0 later, so a "
     "reduction that falls as t_f grows is a delay more than a removal.",
     "tf_sensitivity"),
    ("The wall impulse by window",
     "I_F on a0 and the mean volume in R0 over windows of [0, t_f]: the first "
     "impact on a0, the main shipping, and the water left on the deck; each "
     "protected run's reduction per window against the reference of the derived "
     "table; and the impulse the last window's water would give standing still at "
     "its mean depth V/b0, ∫ ρ g (V/b0)²/2 dt. A protection that lowers the first "
     "window and raises the last has delayed the water rather than kept it out.",
     "impulse_windows"),
    ("Sensitivity to the time step",
     "Runs that differ from each other in `time.step` alone (the same "
     "configuration, h1/l0, site and Courant setting; no jittered run). A step "
     "count above end/Δt is the number of steps added where the Courant limit "
     "shortened the step. A protection's reduction is against the unprotected run "
     "of its own step where there is one (the reference column).",
     "timestep"),
    ("Convergence (paper Table 3)", None, "convergence"),
    ("Site sensitivity",
     "Runs that differ from each other in one site key alone (SPEC §3's geometry "
     "and probes: the deck height, the tank, c0 ...; the same configuration, "
     "resolution and time step): how each derived quantity moves with it. The "
     "paper's I_p (Table 3, SPEC §3's site) is beside C4 without protection. A "
     "reduction on a site other than SPEC §3's is in the derived table, against "
     "the unprotected run of the same site.",
     "site"),
)

RUNS_HEADER = ["run", "status", "h1/l0", "Δt [s]", "particles", "wall time [s]", "threads",
               "segments", "particle-steps/s (last segment)", "reason"]


def report_md(studies, runs, parts):
    """The text of report.md. `parts`: "derived" (the derived table as Markdown), "findings"
    (findings.findings' header, rows, topics), "figures" ([(file name, caption)]) and, per
    OPTIONAL_SECTIONS key, the section's body as a list of Markdown blocks ([] leaves the
    section out)."""
    complete = sum(1 for r in runs if r.complete)
    lines = ["# greenmps study report", ""]
    for s in studies:
        lines.append(f"Study **{s.get('study')}**: {s.get('description', '')} "
                     f"(`{s.get('study_file')}`, greenmps {s.get('greenmps')}).")
    lines += ["", f"{complete} of {len(runs)} runs complete and in the numbers below; the others "
              "are listed with their status.", ""]
    lines += ended_early(runs)
    lines += ["## Runs", "", md_table(RUNS_HEADER, [
        [r.name, r.status, r.resolution, r.dt, r.prov.get("particles"), *wall_time(r.prov),
         r.prov.get("particle_steps_per_second"), r.prov.get("reason") or ""] for r in runs])]
    lines += ["## Derived quantities", "", DERIVED_INTRO, "", parts["derived"]]
    lines += ["## The paper's findings beside ours", "", FINDINGS_INTRO, "",
              findings_summary(*parts["findings"])]
    for title, intro, key in OPTIONAL_SECTIONS:
        if parts[key]:
            lines += [f"## {title}", "", *([intro, ""] if intro else []), *parts[key]]
    lines += ["## Figures", ""]
    for fname, caption in parts["figures"]:
        lines += [f"![{caption}]({fname})", "", f"*{caption}*", ""]
    return "\n".join(lines)


def ended_early(runs):
    """The paragraph that names the runs which ended before their event's t_f; []."""
    early = [r.name for r in runs if r.ended_early]
    if not early:
        return []
    return [f"**{len(early)} run(s) ended before their event's t_f** ({', '.join(early)}): "
            "their I_F, V_m and reductions cover only their own run, not the paper's "
            "integration; run them to time.end ≥ t_f (1.3 s for C1, 1.7 s for C4) to "
            "compare them with the paper.", ""]
