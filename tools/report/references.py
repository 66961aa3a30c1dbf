"""Which run a member is compared with: the unprotected reference of its event, site,
resolution and time step (References), and the member a paper finding is judged on."""
import math

from .formatting import fmt
from .paper import PAPER_TABLE3


def step_rank(run):
    """Sort key that puts the run closest to the paper's step first.

    First by how far the step is from the paper's Table 3 step at the run's h1/l0,
    |ln(Δt / Δt_paper)| (0 at a resolution the table does not have); then a fixed-step run
    before a Courant-adapted one, and adapted ones by their limit, the largest first
    (C <= 0.2 keeps the step everywhere but at an impact; C <= 0.1 shortens more).
    """
    paper = PAPER_TABLE3.get(run.resolution, {}).get("dt_ms")
    distance = round(abs(math.log(run.dt * 1e3 / paper)), 9) if paper and run.dt else 0.0
    _, adapt, limit = step_key(run)
    return (distance, 1, -limit) if adapt else (distance, 0, 0.0)


def step_key(run):
    """The time step as set: (Δt, adapted?, Courant limit where adapted). Two runs with the
    same key took the same steps wherever their flows were alike."""
    t = run.case.get("time", {})
    adapt = t.get("courant_action") == "adapt"
    return (run.dt, adapt, float(t.get("courant_max", 0.2)) if adapt else None)


def step_label(run):
    """Δt [ms] as run: the step, with the Courant limit where it was adapted."""
    if not run.dt:
        return None
    t = run.case.get("time", {})
    if t.get("courant_action") == "adapt":
        return f"{fmt(run.dt * 1e3)}, adapted to C ≤ {t.get('courant_max', 0.2)}"
    return run.dt * 1e3


def primary_runs(runs):
    """Per configuration (event, protection, orientation, length): the finest complete run of
    the paper's geometry. A variant (a grating with its slats mirrored, say) is in the derived
    table under its own label, never the member a paper finding or figure is judged on."""
    def rank(r):  # the finest; at one resolution, the step nearest the paper's
        return (-(r.resolution or 0), step_rank(r))

    best = {}
    for r in runs:
        if not r.complete or r.variant:
            continue
        if r.config not in best or rank(r) < rank(best[r.config]):
            best[r.config] = r
    return best


class References:
    """The unprotected run each protected member is compared with.

    A reduction compares two runs of one event at one resolution where it can: a member is
    compared with the complete unprotected run of its own h1/l0 (a grating at 85 with
    c1-none-085), else with the event's shown reference, and the derived table notes the
    mismatch. The shown reference of an event (Fig. 3, the "no protection" lines, the C4/C1
    deck ratio) is the unprotected run at the resolution most of the event's protected
    members ran at (ties: the finer), so the figures compare like with like where most runs are;
    on a site other than SPEC §3's, most of that site's protected runs.
    At one resolution a member is compared with the unprotected run of its own time step
    where there is one, else with the one nearest the paper's step (step_rank), noted.
    """

    def __init__(self, runs, best):
        self.by_resolution = {}
        self.by_step = {}
        ordered = sorted((r for r in runs if r.complete and r.protection == "none"),
                         key=step_rank)
        for r in ordered:
            self.by_resolution.setdefault((r.event, r.site, r.resolution), r)
            self.by_step.setdefault((r.event, r.site, r.resolution, step_key(r)), r)
        self.shown = {}
        for event, site in sorted({(e, s) for e, s, _ in self.by_resolution}):
            # SPEC's site counts the members findings are judged on (best); another site,
            # which has none there, its own complete protected runs.
            members = best.values() if site == "" else [r for r in runs if r.complete
                                                         and r.site == site]
            count = {}
            for r in members:
                if r.event == event and r.protection != "none":
                    count[r.resolution] = count.get(r.resolution, 0) + 1
            pick = max((res for e, s, res in self.by_resolution if (e, s) == (event, site)),
                       key=lambda res: (count.get(res, 0), res or 0))
            self.shown[(event, site)] = self.by_resolution[(event, site, pick)]

    def of(self, run):
        """The reference of a member: same event and site, same resolution and time step
        where complete, else the same resolution at the step nearest the paper's; None when
        no unprotected run of its site is complete (another site's would compare two decks,
        not a protection)."""
        return (self.by_step.get((run.event, run.site, run.resolution, step_key(run)))
                or self.by_resolution.get((run.event, run.site, run.resolution))
                or self.shown.get((run.event, run.site)))

    def of_event(self, event):
        """The event's shown reference, of SPEC §3's site."""
        return self.shown.get((event, ""))

    @staticmethod
    def mismatch(run, ref):
        """'reference at h1/l0 = N' when the reference ran at another resolution, 'reference
        at Δt [ms] = …' when at another time step, else ''."""
        if run is None or ref is None:
            return ""
        if ref.resolution != run.resolution:
            return f"reference at h1/l0 = {ref.resolution}"
        if step_key(ref) != step_key(run):
            return f"reference at Δt [ms] = {fmt(step_label(ref))}"
        return ""
