"""How the numbers move: with the end of the force integration (t_f), over windows of the wall
impulse, with a site key (the deck height, say) and with the time step."""
import math

from . import metrics as rm
from .paper import PAPER_TABLE3, PAPER_WALL_REDUCTION, paper_reduction
from .references import step_key, step_label, step_rank
from .runs import deck_built, site_variant


# Other ends of the force integration for the t_f sensitivity table, the event's own t_f
# (metrics.T_F) last: the paper gives t_f without saying why, and a protection that
# turns water away at the impact only delays part of it, so its reduction shrinks with t_f.
# C1's water reaches a0 at about 0.9 s, so its ends start at 1.1 s.
T_F_SENSITIVITY = {"C1": (1.1, 1.2, 1.3), "C4": (1.0, 1.3, 1.5, 1.7)}


def tf_sensitivity(runs, refs):
    """Per event, the wall reduction of each complete protected run with I_F on a0 taken up
    to each end in T_F_SENSITIVITY, against its reference (References.of), and the paper's
    reduction beside the runs a finding is judged on (not beside a variant): [(event, header,
    rows)], events without such a run left out. A reduction is None where the reference has
    no impulse yet."""
    tables = []
    for event, ends in sorted(T_F_SENSITIVITY.items()):
        rows = []
        for r in runs:
            if not r.complete or r.event != event or r.protection == "none":
                continue
            ref = refs.of(r)
            if ref is None:
                continue
            t, f = r.column("wall_a0", "Fx [N/m]")
            if not t:
                continue
            tr, fr = ref.column("wall_a0", "Fx [N/m]")
            reductions = [rm.reduction(rm.force_impulse(tr, fr, e), rm.force_impulse(t, f, e))
                          for e in ends]
            paper = None if r.variant else paper_reduction(PAPER_WALL_REDUCTION, r)
            rows.append([r.name, r.label, r.resolution, ref.name, *reductions, paper])
        if rows:
            header = ["run", "protection", "h1/l0", "reference",
                      *[f"t_f = {e:g} s [%]" for e in ends], "paper (t_f = "
                      f"{rm.T_F[event]:g} s) [%]"]
            tables.append((event, header, rows))
    return tables


# Windows of C4's wall impulse, split at these times inside [0, t_f]: the first impact on a0
# (water reaches it at t = 0.42-0.47 s), the main shipping while R0 holds its most water
# (0.6-1.0 s), and the water left standing on the deck (docs/study/history.md, "Where C4's
# wall impulse accrues"). C1's load on a0 is one event (0.9-1.2 s), so it has no windows.
IMPULSE_WINDOWS = {"C4": (0.6, 1.0)}


def quasi_static_impulse(t, v, b0, rho, g, t_from, t_to):
    """∫ ρ g (V/b0)²/2 dt: the impulse on a0 of R0's water standing still at its mean depth
    V/b0 (the hydrostatic force on a vertical wall, per unit width)."""
    return rm.trapezoid(t, [0.5 * rho * g * (x / b0) ** 2 for x in v], t_from, t_to)


def impulse_windows(runs, refs):
    """Per event in IMPULSE_WINDOWS, each complete run's I_F on a0 and mean V in R0 over the
    windows the edges cut [0, t_f] into, each protected run's reduction per window against its
    reference (References.of), and the quasi-static impulse of the last window
    (quasi_static_impulse, with the run's b0, density and gravity): [(event, header, rows)],
    events without a run left out."""
    tables = []
    for event, edges in sorted(IMPULSE_WINDOWS.items()):
        cuts = (0.0, *edges, rm.T_F[event])
        windows = list(zip(cuts[:-1], cuts[1:]))
        walls = {}  # id(run) -> its wall impulse per window, each run (a reference too) once

        def wall_impulses(run):
            if id(run) not in walls:
                t, f = run.column("wall_a0", "Fx [N/m]")
                walls[id(run)] = [rm.trapezoid(t, f, a, b) for a, b in windows]
            return walls[id(run)]

        rows = []
        for r in runs:
            if not r.complete or r.event != event:
                continue
            tv, v = r.column("volume_r0", "V [m^2]")
            if not r.column("wall_a0", "Fx [N/m]")[0] or not tv:
                continue
            impulses = wall_impulses(r)
            volumes = [rm.trapezoid(tv, v, a, b) / (b - a) for a, b in windows]
            ref = refs.of(r) if r.protection != "none" else None
            reductions = ([rm.reduction(x_ref, x) for x_ref, x in zip(wall_impulses(ref), impulses)]
                          if ref is not None else [None] * len(windows))
            physics = r.case.get("physics", {})
            gravity = math.hypot(*physics.get("gravity", (0.0, -9.81)))
            quasi = quasi_static_impulse(tv, v, r.site_values["b0"],
                                         physics.get("density", 1000.0), gravity, *windows[-1])
            rows.append([r.name, r.label, r.resolution, ref.name if ref else "–", *impulses,
                         *reductions, *volumes, quasi])
        if rows:
            spans = [f"{a:g}–{b:g} s" for a, b in windows]
            header = ["run", "protection", "h1/l0", "reference",
                      *[f"I_F on a0, {w} [N s/m]" for w in spans],
                      *[f"wall reduction, {w} [%]" for w in spans],
                      *[f"V in R0, {w} [m2]" for w in spans],
                      f"quasi-static I_F, {spans[-1]} [N s/m]"]
            tables.append((event, header, rows))
    return tables


SITE_QUANTITIES = [("Ip", "I_p at c0 [N s/m2]"), ("IF_wall", "I_F on a0 [N s/m]"),
                   ("deck_peak_smooth", f"peak deck Fy, {rm.SMOOTH_WINDOW * 1e3:g} ms mean [N/m]"),
                   ("Vm", "V_m [m2]")]


def site_sensitivity(runs, defaults):
    """How the derived quantities move with each site key that differs between the complete
    runs (the deck height, say): [(key, lines)], a line per configuration, resolution, time
    step and rest of the site with runs at two or more values of the key, as
    (label, {value: run}). A grating variant and a jittered run (an ensemble member) make no
    line: one changes the geometry, the other is one draw of a spread. At a value met twice
    the run nearest the paper's step counts (step_rank). `defaults`: SPEC §3's site
    (Facts.site_defaults), whose keys are the ones looked at. [] when no site key differs."""
    pool = sorted((r for r in runs if r.complete and not r.geometry and not r.jitter),
                  key=step_rank)
    result = []
    for key in sorted(defaults):
        if len({r.site_values[key] for r in pool}) < 2:
            continue
        groups = {}
        for r in pool:
            step = step_label(r)
            rest = tuple(sorted((k, v) for k, v in r.site_values.items() if k != key))
            label = f"{r.event} {r.config_label}, h1/l0 = {r.resolution}"
            if isinstance(step, str):  # Courant-adapted
                label += f" (Δt [ms]: {step})"
            other = site_variant(dict(rest), defaults)
            label += f", {other}" if other else ""
            group = groups.setdefault((r.config, r.resolution, step, rest), (label, {}))
            group[1].setdefault(r.site_values[key], r)
        lines = [(label, dict(sorted(by.items()))) for label, by in groups.values()
                 if len(by) >= 2]
        if lines:
            result.append((key, sorted(lines, key=lambda line: line[0])))
    return result


def step_sensitivity(runs):
    """How the derived quantities move with the time step: [(label, {Δt: run})], a line per
    configuration, resolution, site and Courant setting (step_key but Δt) with complete runs
    at two or more values of `time.step`, the largest step first. A grating variant and a
    jittered run make no line (as in site_sensitivity); of two runs at one step the first
    given counts."""
    groups = {}
    for r in runs:
        if not r.complete or r.geometry or r.jitter or not r.dt:
            continue
        _, adapt, limit = step_key(r)
        label = f"{r.event} {r.config_label}, h1/l0 = {r.resolution}"
        if adapt:
            label += f", shortened where C > {limit:g}"
        label += f", {r.site}" if r.site else ""
        key = (r.config, r.resolution, tuple(sorted(r.site_values.items())), adapt, limit)
        groups.setdefault(key, (label, {}))[1].setdefault(r.dt, r)
    return sorted((label, dict(sorted(by.items(), reverse=True)))
                  for label, by in groups.values() if len(by) >= 2)


STEP_QUANTITIES = [("Ip", "I_p at c0 [N s/m2]"), ("IF_wall", "I_F on a0 [N s/m]"),
                   ("Vm", "V_m [m2]")]


def own_step_reduction(run, refs):
    """A protection's wall reduction against its reference (References.of: the unprotected
    run of its own step where there is one), with that reference; (None, None) for an
    unprotected run or without a reference."""
    ref = refs.of(run) if run.protection != "none" else None
    if ref is None:
        return None, None
    return rm.reduction(ref.IF_wall, run.IF_wall), ref


def step_rows(lines, refs):
    """The time-step table: a row per run of each line, with the steps it took beside the
    nominal end/Δt (more where the step was shortened) and, for a protection, its wall
    reduction against its reference (References.of: the unprotected run of its own step where
    there is one)."""
    header = ["line", "Δt [ms]", "steps (end/Δt)", *[name for _, name in STEP_QUANTITIES],
              "wall reduction [%]", "reference", "run"]
    rows = []
    for label, by in lines:
        for dt, r in by.items():
            nominal = round(r.end / dt) if r.end else None
            steps = f"{r.prov.get('steps', '?')} ({nominal})"
            reduction, ref = own_step_reduction(r, refs)
            rows.append([label, dt * 1e3, steps, *[getattr(r, a) for a, _ in STEP_QUANTITIES],
                         reduction, ref.name if ref is not None else "–", r.name])
    return header, rows


def site_rows(key, lines):
    """The table of one site key: a row per run of each line, with the paper's I_p (Table 3,
    C4 without protection, of the SPEC §3 site) beside C4's unprotected lines."""
    built = key == "deck_height"
    header = ["line", f"{key} [m]", *(["as built [m]"] if built else []),
              *[name for _, name in SITE_QUANTITIES], "paper I_p [N s/m2]", "run"]
    rows = []
    for label, by in lines:
        for value, r in by.items():
            paper = (PAPER_TABLE3.get(r.resolution, {}).get("Ip")
                     if r.event == "C4" and r.protection == "none" else None)
            deck = deck_built(r) if built else None
            as_built = f"{deck:.6g}" if deck is not None else "–"
            rows.append([label, value, *([as_built] if built else []),
                         *[getattr(r, attr) for attr, _ in SITE_QUANTITIES], paper, r.name])
    return header, rows
