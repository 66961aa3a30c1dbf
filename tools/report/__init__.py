"""The study report (SPEC §4–5, §7 `greenmps report`): derived quantities, tables and plots.

  python3 tools/report DIR... [--out OUT] [--greenmps PATH]

Each DIR is a run folder (provenance.json, case.toml, series/) or a study folder (study.json,
written by `greenmps study`, listing its members). Writes into OUT (default DIR/report for one
study folder, else ./report):

  derived.csv, derived.md     per run: I_p and t_p at c0, I_F on a0 and on the protection up to
                              t_f, V_m and t_0 in R0, peak deck force, reductions
  findings.md                 the paper's findings (SPEC §4) beside ours, with a verdict each
  convergence.csv/.md         I_p per resolution beside the paper's Table 3 (when the runs hold
                              one configuration at several resolutions)
  fig3_wave_deck.png ... fig7_volume.png, table3_convergence.png
  site_KEY.csv, fig_site_KEY.png
                              per site key that differs between runs (the deck height, say):
                              the derived quantities against it (sensitivity.site_sensitivity)
  timestep.csv, fig_timestep.png
                              runs that differ in time.step alone: the derived quantities and
                              the wall reduction against Δt (sensitivity.step_sensitivity)
  report.md                   all of it, with the figures

What the solver defines and the report needs (SPEC §3's site, the default slat angles, a
deck as built where provenance.json does not record it) comes from the binary, `greenmps
facts` (facts.py), never from a copy here. Definitions (t_p, t_0, t_f) are in metrics.py and
docs/guide.md. Runs that are not complete are listed and left out of the numbers. Exit 1 with
a message when nothing readable was given. Run with Debian's /usr/bin/python3
(python3-matplotlib).

The modules, in the order the report uses them: facts (the binary's facts), runs (run and
study folders read into Run), references (which run a member is compared with), metrics (the
arithmetic of series), tables, findings, ensembles, sensitivity (the tables), figures,
document (report.md), formatting (Markdown and CSV), paper (the paper's numbers).
"""


class ReportError(Exception):
    """A report that cannot be made, with the message for the user ("report: error: ...")."""
