#!/usr/bin/python3
"""The study report (SPEC §4–5, §7 `greenmps report`): derived quantities, tables and plots.

  report.py DIR... [--out OUT]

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
                              the derived quantities against it (site_sensitivity)
  timestep.csv, fig_timestep.png
                              runs that differ in time.step alone: the derived quantities and
                              the wall reduction against Δt (step_sensitivity)
  report.md                   all of it, with the figures

Definitions (t_p, t_0, t_f) are in tools/report_metrics.py and docs/guide.md. Runs that are not
complete are listed and left out of the numbers. Exit 1 with a message when nothing readable
was given. Run with Debian's /usr/bin/python3 (python3-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import report_metrics as rm  # noqa: E402

PROG = "report"
CONVERGED_RESOLUTION = 128  # paper Table 3: I_p converges for h1/l0 >= 128

# SPEC §5 / paper Table 3 (C4, no protection, 2.0 s simulated).
PAPER_TABLE3 = {
    16: {"l0_mm": 7.5, "particles": 3449, "dt_ms": 0.20, "hours20": 0.02, "Ip": 804},
    32: {"l0_mm": 3.75, "particles": 12259, "dt_ms": 0.20, "hours20": 0.05, "Ip": 916},
    64: {"l0_mm": 1.875, "particles": 45873, "dt_ms": 0.10, "hours20": 0.50, "Ip": 930},
    128: {"l0_mm": 0.938, "particles": 177461, "dt_ms": 0.05, "hours20": 6.25, "Ip": 1010},
    256: {"l0_mm": 0.469, "particles": 697489, "dt_ms": 0.02, "hours20": 42.0, "Ip": 1000},
}

# SPEC §4: the paper's reductions of the impulse on the protected wall a0 [%].
PAPER_WALL_REDUCTION = [
    ("C1", "solid", "vertical", 0.040, 98), ("C1", "solid", "vertical", 0.075, 100),
    ("C1", "grating", "vertical", 0.040, 50), ("C1", "grating", "horizontal", 0.040, 44),
    ("C1", "solid", "horizontal", 0.040, 30), ("C1", "grating", "horizontal", 0.075, 77),
    ("C1", "solid", "horizontal", 0.075, 62),
    ("C4", "solid", "vertical", 0.040, 40), ("C4", "solid", "vertical", 0.075, 75),
    ("C4", "grating", "horizontal", 0.075, 11), ("C4", "grating", "vertical", 0.075, 16),
    ("C4", "solid", "horizontal", 0.040, 30), ("C4", "solid", "horizontal", 0.075, 9),
]
# SPEC §4: the paper's reductions of the mean embarked volume, C1, lb = 0.075 m [%].
PAPER_VOLUME_REDUCTION = [
    ("C1", "solid", "vertical", 0.075, 100), ("C1", "solid", "horizontal", 0.075, 56),
    ("C1", "grating", "horizontal", 0.075, 42), ("C1", "grating", "vertical", 0.075, 32),
]
REPRODUCED_PP = 15.0  # a reduction within ±15 percentage points of the paper's: "reproduced"
RATIO_RANGE = (5.0, 20.0)  # "C4 forces ≈ 10× C1's": reproduced within a factor 2

PROTECTIONS = [("solid", "vertical"), ("solid", "horizontal"), ("grating", "vertical"),
               ("grating", "horizontal")]
STYLE = {("none", ""): ("k", "-"), ("solid", "vertical"): ("#d62728", "-"),
         ("solid", "horizontal"): ("#ff7f0e", "-"), ("grating", "vertical"): ("#1f77b4", "--"),
         ("grating", "horizontal"): ("#2ca02c", "--"),
         ("none", "other resolution"): ("0.5", ":")}


REPORT_DIR = None  # the report folder, once known: named when a write into it fails


def fail(message):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(1)


def read_series(path):
    """{column name: list of floats} of a series CSV; {} when absent or empty."""
    if not os.path.exists(path):
        return {}
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        return {}
    header = rows[0]
    cols = {h: [] for h in header}
    for r in rows[1:]:
        if len(r) != len(header):
            break  # a row cut by a crash: keep what came before it
        for h, v in zip(header, r):
            cols[h].append(float(v))
    return cols


class Run:
    """One run folder: its case, provenance and series, and the derived quantities."""

    def __init__(self, folder, name=None, fallback_green_water=None):
        self.folder = folder
        self.name = name or os.path.basename(os.path.normpath(folder))
        self.status = "not run"
        self.case = {}
        self.prov = {}
        self.series = {}
        prov_path = os.path.join(folder, "provenance.json")
        if os.path.exists(prov_path):
            with open(prov_path) as f:
                self.prov = json.load(f)
            self.status = self.prov.get("status", "unknown")
        case_path = os.path.join(folder, "case.toml")
        if os.path.exists(case_path):
            with open(case_path, "rb") as f:
                self.case = tomllib.load(f)
        # The [green_water] parameters: provenance.json records them; a study member written
        # by an older greenmps falls back on the study's base case with the member's overrides.
        gw = self.prov.get("green_water") or fallback_green_water or {}
        prot = gw.get("protection", {})
        self.is_green_water = "h0" in gw
        self.h0 = gw.get("h0")
        self.event = rm.event_of(self.h0) if self.h0 is not None else "?"
        self.protection = prot.get("type", "none")
        self.orientation = prot.get("orientation", "") if self.protection != "none" else ""
        self.length = prot.get("length") if self.protection != "none" else None
        # The site (deck, tank, probes) where it is not SPEC §3's: such a run is a variant
        # of its configuration, compared only with an unprotected run of the same site.
        self.site = site_variant(gw)
        self.site_values = {k: gw.get(k, v) for k, v in SITE_DEFAULTS.items()}
        self.as_built = gw.get("as_built", {})
        self.geometry = geometry_variant(prot) if self.protection != "none" else ""
        self.variant = "; ".join(p for p in (self.site, self.geometry) if p)
        self.resolution = gw.get("resolution")
        if self.resolution is not None:
            self.resolution = int(round(self.resolution))
        self.l0 = self.case.get("particles", {}).get("spacing")
        self.jitter = self.case.get("particles", {}).get("jitter", 0.0)
        self.dt = self.case.get("time", {}).get("step")
        self.end = self.case.get("time", {}).get("end")
        if self.status == "completed":
            for probe in ("wall_a0", "protection", "deck_b0", "pressure_c0", "wave_wp0",
                          "volume_r0"):
                self.series[probe] = read_series(os.path.join(folder, "series", probe + ".csv"))
        self.derive()

    @property
    def complete(self):
        return self.status == "completed" and self.is_green_water

    @property
    def config(self):
        return (self.event, self.protection, self.orientation, self.length)

    @property
    def config_label(self):
        """The configuration in words, without the variant ("solid vertical 0.040 m")."""
        if self.protection == "none":
            return "no protection"
        return f"{self.protection} {self.orientation} {self.length:.3f} m"

    @property
    def label(self):
        return f"{self.config_label}, {self.variant}" if self.variant else self.config_label

    @property
    def under_resolved(self):
        return self.resolution is not None and self.resolution < CONVERGED_RESOLUTION

    @property
    def ended_early(self):
        """A complete run whose time.end is before its event's t_f (a short test run): its
        impulses and V_m cover only [0, end], which the derived table and report.md say."""
        return (self.complete and self.end is not None and self.t_f is not None
                and self.end < self.t_f - 1e-9)

    def column(self, probe, name):
        s = self.series.get(probe, {})
        return s.get("time [s]", []), s.get(name, [])

    def derive(self):
        self.Ip = self.tp = self.IF_wall = self.IF_prot = self.Vm = self.t0 = None
        self.deck_peak = self.deck_peak_smooth = self.t_f = None
        if not self.complete:
            return
        self.t_f = rm.T_F.get(self.event, self.end)
        t, p = self.column("pressure_c0", "p [Pa]")
        if t:
            self.Ip, self.tp = rm.pressure_impulse(t, p)
        t, fx = self.column("wall_a0", "Fx [N/m]")
        if t:
            self.IF_wall = rm.force_impulse(t, fx, self.t_f)
        t, px = self.column("protection", "Fx [N/m]")
        _, py = self.column("protection", "Fy [N/m]")
        if t and self.protection != "none":
            self.IF_prot = rm.magnitude(rm.force_impulse(t, px, self.t_f),
                                        rm.force_impulse(t, py, self.t_f))
        t, v = self.column("volume_r0", "V [m^2]")
        if t:
            self.Vm, self.t0 = rm.mean_embarked_volume(t, v, self.t_f)
        t, fy = self.column("deck_b0", "Fy [N/m]")
        if fy:
            self.deck_peak, _, self.deck_peak_smooth = rm.deck_peaks(t, fy)


def apply_overrides(doc, overrides):
    """A copy of the TOML document `doc` with "dotted.key=VALUE" overrides applied (as --set):
    an array element by its index or its name. An override of an element the document does
    not hold (one [green_water] generates) is left out: the report reads only green_water."""
    import copy
    out = copy.deepcopy(doc)
    for o in overrides:
        key, _, text = o.partition("=")
        key, text = key.strip(), text.strip()
        try:
            value = tomllib.loads("v = " + text)["v"]
        except tomllib.TOMLDecodeError:
            value = text
        node = out
        parts = key.split(".")
        for i, part in enumerate(parts):
            last = i + 1 == len(parts)
            if isinstance(node, list):
                named = [j for j, e in enumerate(node)
                         if isinstance(e, dict) and e.get("name") == part]
                index = int(part) if part.isdigit() else (named[0] if named else None)
                if index is None or index >= len(node):
                    break
                if last:
                    node[index] = value
                else:
                    node = node[index]
            elif isinstance(node, dict):
                if last:
                    node[part] = value
                elif part in node:
                    node = node[part]
                elif part in ("fluid", "body", "probe") and not parts[i + 1].isdigit():
                    break  # an element [green_water] generates
                else:
                    node = node.setdefault(part, {})
            else:
                break
    return out


def collect(dirs):
    """(runs, study manifests): every member of each study folder, and each run folder; a
    folder reached twice (given twice, or as a run and as a study member) counts once."""
    runs, studies = [], []
    for d in dirs:
        manifest = os.path.join(d, "study.json")
        if os.path.exists(manifest):
            with open(manifest) as f:
                study = json.load(f)
            studies.append(study)
            base = {}
            if os.path.exists(study.get("base", "")):
                with open(study["base"], "rb") as f:
                    base = tomllib.load(f)
            for m in study.get("members", []):
                case = apply_overrides(base, m.get("overrides", []))
                runs.append(Run(os.path.join(d, m["folder"]), m["name"],
                                case.get("green_water")))
        elif os.path.exists(os.path.join(d, "provenance.json")):
            runs.append(Run(d))
        else:
            fail(f"{d}: neither a run folder (provenance.json) nor a study folder (study.json)")
    seen, unique = set(), []
    for r in runs:
        key = os.path.realpath(r.folder)
        if key not in seen:
            seen.add(key)
            unique.append(r)
    return unique, studies


# The default slat_angle per orientation (src/case_config.hpp, kSlatAngleHorizontal and
# kSlatAngleVertical): the sense of the paper's 45-degree slats taken as its geometry.
SLAT_ANGLE = {"horizontal": 135.0, "vertical": 45.0}


# The site of the paper's case (SPEC §3; src/case_config.hpp, GreenWaterConfig), h0 and
# the protection apart: a run whose [green_water] differs in any of these is a site variant.
SITE_DEFAULTS = {"h1": 0.120, "tank_length": 1.0, "tank_height": 0.45, "reservoir_length": 0.30,
                 "structure_x": 0.80, "deck_height": 0.150, "b0": 0.18, "a0_height": 0.15,
                 "a0_thickness": 0.02, "wp0_x": 0.70, "c0_height": 0.01}


def deck_as_built(deck_height, l0):
    """Where the deck's surface is in the particles (src/geometry.cpp: particles on the nodes
    (j + 1/2) l0, the structure holding those below deck_height): deck_height rounded to a
    multiple of l0. At h1/l0 = 16 the decks 0.125 and 0.130 m are both built at 0.1275 m
    (GreenWater.TheDeckIsBuiltOnTheNearestLatticeLine checks the builder against it)."""
    return l0 * math.ceil(deck_height / l0 - 0.5 - 1e-9)


def deck_built(run):
    """A run's deck as built: recorded in provenance.json (green_water.as_built, written
    since 2026-12-18 from the particles themselves), otherwise deck_as_built of its
    deck_height and l0; None for a record without its case.toml."""
    recorded = run.as_built.get("deck_height")
    if recorded is not None:
        return recorded
    return deck_as_built(run.site_values["deck_height"], run.l0) if run.l0 else None


def site_variant(green_water):
    """How a run's site differs from SPEC §3's, in words ("deck_height 0.12 m"; "" when it
    does not). A key missing from an older provenance file had its default."""
    return ", ".join(f"{k} {green_water[k]:g} m" for k in sorted(SITE_DEFAULTS)
                     if k in green_water and abs(green_water[k] - SITE_DEFAULTS[k]) > 1e-12)


def geometry_variant(protection):
    """How a protection differs from the study's member of its configuration, in words (""
    when it does not): a horizontal one above the deck level instead of below it (its bottom
    face at deck level, `level = "above"`); for a grating, a slat angle other than the default
    of its orientation (the sense of the slats, SLAT_ANGLE), or a slat pitch or thickness
    other than the defaults tb and tb/3."""
    parts = []
    # Provenance files written before the key was recorded: every plate was then below.
    if protection.get("level", "below") == "above":
        parts.append("above the deck level")
    if protection.get("type") != "grating":
        return "; ".join(parts)
    # Provenance files written before the key was recorded: 45 was then every grating's.
    angle = protection.get("slat_angle", 45.0)
    if abs(angle - SLAT_ANGLE.get(protection.get("orientation"), 45.0)) > 1e-9:
        parts.append(f"slats {angle:g}°")
    tb = protection.get("thickness", 0.006)
    pitch = protection.get("slat_pitch", tb)
    slat = protection.get("slat_thickness", tb / 3.0)
    if abs(pitch - tb) > 1e-12 or abs(slat - tb / 3.0) > 1e-12:
        parts.append(f"slat pitch {pitch * 1e3:g} mm, thickness {slat * 1e3:g} mm")
    return "; ".join(parts)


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


def fmt(x, digits=3):
    if x is None:
        return "–"
    if isinstance(x, str):
        return x
    if x == 0:
        return "0"
    if 100 <= abs(x) < 1e7:
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(fmt(c) if not isinstance(c, str) else c for c in r) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow(["" if c is None else c for c in r])


def wall_time(prov):
    """(seconds, threads, note) of a run over all its segments (a fresh start and each
    --resume): provenance.json's wall_seconds_total and each segment's threads. A record from
    before segments were kept holds the last segment only; a resumed one is marked so."""
    segments = prov.get("segments")
    if isinstance(segments, list) and segments:
        threads = "/".join(str(t) for t in sorted({s.get("threads") for s in segments}))
        note = f"{len(segments)} segments" if len(segments) > 1 else ""
        return prov.get("wall_seconds_total"), threads, note
    resumed = "--resume" in (prov.get("command_line") or "")
    return prov.get("wall_seconds"), str(prov.get("threads", "?")), (
        "last segment only" if resumed else "")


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


def derived_rows(runs, refs):
    header = ["run", "event", "protection", "lb [m]", "h1/l0", "Δt [ms]", "status",
              "I_p [N s/m2]", "t_p [s]", "t_f [s]", "I_F wall [N s/m]",
              "|I_F| protection [N s/m]", "V_m [m2]", "t_0 [s]", "peak deck Fy [N/m]",
              f"peak deck Fy, {rm.SMOOTH_WINDOW * 1e3:g} ms mean [N/m]", "wall reduction [%]",
              "volume reduction [%]", "note"]
    rows = []
    for r in runs:
        ref = refs.of(r) if r.complete else None
        red_wall = red_vol = None
        note = []
        if r.complete and r.protection != "none" and ref is not None:
            red_wall = rm.reduction(ref.IF_wall, r.IF_wall)
            red_vol = rm.reduction(ref.Vm, r.Vm)
            if refs.mismatch(r, ref):
                note.append(refs.mismatch(r, ref))
        if r.under_resolved:
            note.append(f"under-resolved (h1/l0 < {CONVERGED_RESOLUTION})")
        if r.ended_early:
            note.append(f"ended at {r.end:g} s, before t_f = {r.t_f:g} s: I_F and V_m cover "
                        f"0–{r.end:g} s")
        t = r.case.get("time", {})
        if t.get("courant_action") == "adapt":
            note.append(f"Δt adapted to C ≤ {t.get('courant_max')}")
        if not r.complete:
            note.append(f"not in the numbers: {r.status}")
        rows.append([r.name, r.event, r.label if r.is_green_water else "?",
                     r.length, r.resolution, r.dt * 1e3 if r.dt else None, r.status, r.Ip,
                     r.tp, r.t_f, r.IF_wall, r.IF_prot, r.Vm, r.t0, r.deck_peak,
                     r.deck_peak_smooth, red_wall, red_vol,
                     "; ".join(note)])
    return header, rows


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
    statuses = {}
    for r in runs:  # why a configuration has no complete run: "failed", "not run", ...
        if r.variant:
            continue
        if r.case or r.status != "not run":
            statuses.setdefault(r.config, r.status)
        else:
            statuses.setdefault(r.config, "not run")
    # topics[i]: (what row i is about, of which member, whether it lacks members this study
    # did not run), for the summary
    rows, topics = [], []
    for what, table, attr in (("wall impulse", PAPER_WALL_REDUCTION, "IF_wall"),
                              ("mean embarked volume", PAPER_VOLUME_REDUCTION, "Vm")):
        for event, kind, orient, lb, paper in table:
            run = best.get((event, kind, orient, lb))
            ref = refs.of(run) if run is not None else None
            ours = None
            if run is not None and ref is not None:
                ours = rm.reduction(getattr(ref, attr), getattr(run, attr))
            verdict, _ = verdict_reduction(ours, paper, run,
                                           statuses.get((event, kind, orient, lb), "not run"))
            if refs.mismatch(run, ref):
                verdict += f" ({refs.mismatch(run, ref)})"
            rows.append([f"{event}: {kind} {orient} lb = {lb:.3f} m reduces the {what}",
                         f"{paper} %", "–" if ours is None else f"{ours:.0f} %", verdict])
            unrun = run is None and statuses.get((event, kind, orient, lb), "not run") == "not run"
            topics.append((f"the {what}", f"{event} {kind} {orient} {lb * 1e3:.0f} mm", unrun))
    # Gratings carry smaller impulses than solid plates (same event, orientation and length).
    for event in ("C1", "C4"):
        pairs = []
        for orient in ("vertical", "horizontal"):
            for lb in (0.040, 0.075):
                g, s = best.get((event, "grating", orient, lb)), best.get((event, "solid", orient, lb))
                if g and s and g.IF_prot is not None and s.IF_prot is not None:
                    pairs.append((g.IF_prot < s.IF_prot, f"{orient} {lb:.3f}: {g.IF_prot:.3g} vs {s.IF_prot:.3g}"))
        if not pairs:
            verdict = "not comparable (grating or solid members not run)"
            ours = "–"
        else:
            held = sum(1 for ok, _ in pairs if ok)
            verdict = "reproduced" if held == len(pairs) else f"not reproduced ({held}/{len(pairs)} pairs)"
            ours = "; ".join(text for _, text in pairs)
        rows.append([f"{event}: gratings carry smaller impulses than solid plates (|I_F| on the "
                     "protection, N s/m)", "grating < solid", ours, verdict])
        topics.append(("gratings against plates", event, not pairs))
    c1, c4 = refs.of_event("C1"), refs.of_event("C4")
    rows.append(deck_ratio_finding(c1, c4))
    topics.append(("the C4/C1 deck-force ratio", "", c1 is None or c4 is None))
    return ["paper finding (SPEC §4)", "paper", "ours", "verdict"], rows, topics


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


def flat(doc, prefix=""):
    """{dotted.key: value} of a nested TOML document; arrays of tables ([[fluid]], [[probe]])
    by index, other arrays as values."""
    out = {}
    for k, v in doc.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flat(v, key + "."))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, x in enumerate(v):
                out.update(flat(x, f"{key}.{i}."))
        else:
            out[key] = v
    return out


# Keys of the case as run that change no number the report reads: output.width only adds
# columns over a width beside the per-unit-width ones (and runs from before it lack the key).
NUMBER_NEUTRAL_KEYS = ("output.width",)


def case_keys(run):
    """The run's case as run, flattened, without the case's own name and description and
    the keys that change no number the report reads (NUMBER_NEUTRAL_KEYS)."""
    return {k: v for k, v in flat(run.case).items()
            if not k.startswith("case.") and k not in NUMBER_NEUTRAL_KEYS}


def ensemble_key(run):
    """What the members of one ensemble share: the whole case as run but the seed of the
    initial displacements (and the case's name and description)."""
    keys = case_keys(run)
    keys.pop("particles.jitter_seed", None)
    return json.dumps(keys, sort_keys=True, default=str)


def case_differences(a, b):
    """The dotted keys whose values differ between two cases as run, with b's values, as
    "key = value" text (the case's own name and description left out)."""
    fa, fb = case_keys(a), case_keys(b)
    keys = sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))
    return ", ".join(f"{k} = {fb.get(k, '(absent)')}" for k in keys)


QUANTITIES = (("I_p [N s/m2]", "Ip"), ("I_F wall [N s/m]", "IF_wall"), ("V_m [m2]", "Vm"),
              ("peak deck Fy [N/m]", "deck_peak"),
              (f"peak deck Fy, {rm.SMOOTH_WINDOW * 1e3:g} ms mean [N/m]", "deck_peak_smooth"))


def ensemble_groups(runs):
    """{ensemble key: [runs]}: the complete runs with particles.jitter > 0, grouped by all of
    their case but the seed; a seed met twice (the same folder given twice) counts once."""
    groups = {}
    for r in runs:
        if r.complete and r.jitter > 0:
            members = groups.setdefault(ensemble_key(r), [])
            seed = r.case.get("particles", {}).get("jitter_seed")
            if all(m.case.get("particles", {}).get("jitter_seed") != seed for m in members):
                members.append(r)
    return groups


def ensembles(runs):
    """(header, rows) or None: per group of complete runs that differ only in
    particles.jitter_seed (particles.jitter > 0), the mean, sample standard deviation and
    range of I_p, I_F on a0, V_m and the deck force's peaks (raw and of the 50 ms mean): the
    run-to-run spread that one run's number carries.
    Each group is followed by the other complete runs of the same event, protection and
    resolution (e.g. another PPE tolerance), with what differs in their case and how many
    standard deviations each lies from the group's mean. A seed met twice (the same folder
    given twice) counts once. Cases written by two greenmps versions that differ in the keys
    they write form separate groups (the case-as-run text is compared as it is)."""
    groups = ensemble_groups(runs)
    if not groups:
        return None
    grouped = {id(m) for members in groups.values() for m in members}
    header = ["ensemble or run", "members", "h1/l0", "jitter [l0]", "quantity", "mean or value",
              "std", "std / |mean| [%]", "min", "max", "from the mean [std]"]
    rows = []
    for members in groups.values():
        first = members[0]
        others = [r for r in runs if r.complete and id(r) not in grouped and
                  (r.config, r.resolution) == (first.config, first.resolution)]
        for label, attr in QUANTITIES:
            with_value = [m for m in members if getattr(m, attr) is not None]
            if not with_value:
                continue
            values = [getattr(m, attr) for m in with_value]
            mean, sd, lo, hi = rm.spread(values)
            rel = 100.0 * sd / abs(mean) if sd is not None and mean != 0.0 else None
            names = ", ".join(m.name for m in with_value)
            rows.append([f"{first.event} {first.label}: {names}", len(values), first.resolution,
                         first.jitter, label, fmt(mean, 4), fmt(sd, 3), fmt(rel, 2), fmt(lo, 4),
                         fmt(hi, 4), ""])
            for r in others:
                v = getattr(r, attr)
                if v is None:
                    continue
                z = (v - mean) / sd if sd else None
                rows.append([f"{r.name} ({case_differences(first, r) or 'same case'})", "",
                             r.resolution, r.jitter, label, fmt(v, 4), "", "", "", "",
                             fmt(z, 2)])
    return header, rows


# The keys two ensembles must share for one to be the other's unprotected reference: all but
# the geometry (bodies and probes, where the protection is) and the seed.
REFERENCE_KEY_PREFIXES = ("particles.", "time.", "physics.", "method.", "domain.", "fluid.")


def reference_key(run):
    """What a protected ensemble and its unprotected reference share: the event, the site,
    the resolution and every case key outside the geometry (the protection's bodies and
    probes)."""
    keys = {k: v for k, v in case_keys(run).items()
            if k.startswith(REFERENCE_KEY_PREFIXES) and k != "particles.jitter_seed"}
    return json.dumps([run.event, run.site, run.resolution, keys], sort_keys=True, default=str)


def paper_reduction(table, run):
    """The paper's reduction [%] for the configuration of `run` in `table`, or None."""
    for event, ptype, orient, lb, value in table:
        if (event, ptype, orient) == (run.event, run.protection, run.orientation) and \
                run.length is not None and abs(lb - run.length) < 1e-9:
            return value
    return None


# Other ends of the force integration for the t_f sensitivity table, the event's own t_f
# (report_metrics.T_F) last: the paper gives t_f without saying why, and a protection that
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


def ensemble_reductions(runs):
    """(header, rows) or None: per protected ensemble (complete runs that differ only in
    particles.jitter_seed) with an unprotected ensemble of the same event, site (reference_key),
    resolution and method, the reduction of the ensembles' means of I_F on a0 and of V_m,
    R = 100 (|m_ref| − |m|)/|m_ref| (report_metrics.reduction), with two uncertainties
    propagated to first order from the two ensembles' sample standard deviations s and sizes n:
      the standard error of R, from s/√n of each mean: how well the means pin R down;
      one run's spread, from s itself: how far a reduction from one protected run and one
      reference run may lie from R.
    Beside them the paper's reduction, its distance from ours in standard errors, and the
    verdict of the findings table applied to R (a reduction of means, not of single runs),
    or "no change distinguishable" when |R| is below two standard errors."""
    groups = ensemble_groups(runs)
    refs = {}
    for members in groups.values():
        if members[0].protection == "none" and len(members) > 1:
            refs.setdefault(reference_key(members[0]), members)
    header = ["ensemble", "members (protected / reference)", "h1/l0", "quantity",
              "reduction of the means [%]", "standard error [points]",
              "one run's spread [points]", "paper [%]", "(paper − ours) / standard error",
              "verdict on the means"]
    rows = []
    for members in groups.values():
        first = members[0]
        ref = refs.get(reference_key(first))
        if first.protection == "none" or ref is None or len(members) < 2:
            continue
        for label, attr, table in (("I_F wall [N s/m]", "IF_wall", PAPER_WALL_REDUCTION),
                                   ("V_m [m2]", "Vm", PAPER_VOLUME_REDUCTION)):
            ours = [getattr(m, attr) for m in members if getattr(m, attr) is not None]
            theirs = [getattr(m, attr) for m in ref if getattr(m, attr) is not None]
            if len(ours) < 2 or len(theirs) < 2:
                continue
            m, s, _, _ = rm.spread(ours)
            m_ref, s_ref, _, _ = rm.spread(theirs)
            reduction = rm.reduction(m_ref, m)  # the findings' definition, of the means
            if reduction is None:
                continue

            def propagated(sd, sd_ref):
                # R = 100 (1 − |m|/|m_ref|): |∂R/∂m| = 100/|m_ref|,
                # |∂R/∂m_ref| = 100 |m|/m_ref²; independent ensembles.
                return 100.0 * math.hypot(sd / abs(m_ref), abs(m) * sd_ref / m_ref ** 2)

            se = propagated(s / math.sqrt(len(ours)), s_ref / math.sqrt(len(theirs)))
            spread = propagated(s, s_ref)
            paper = paper_reduction(table, first)
            z = (paper - reduction) / se if paper is not None and se > 0.0 else None
            if se > 0.0 and abs(reduction) < 2.0 * se:
                # Within two standard errors of zero the means do not say which way the load
                # goes, so no direction is reproduced (or contradicted).
                verdict = "no change distinguishable (|R| < 2 standard errors)"
            elif paper is not None:
                verdict = verdict_reduction(reduction, paper, first)[0]
            else:
                verdict = "–"
            rows.append([f"{first.event} {first.label}: {', '.join(x.name for x in members)}",
                         f"{len(ours)} / {len(theirs)}", first.resolution, label,
                         fmt(reduction, 3), fmt(se, 2), fmt(spread, 2), paper, fmt(z, 2),
                         verdict])
    return (header, rows) if rows else None


def convergence(runs):
    """Runs of C4 without protection at several resolutions: Table 3 beside ours."""
    c4 = [r for r in runs
          if r.complete and r.event == "C4" and r.protection == "none" and not r.variant]
    by_res = {}
    # Per resolution, the run nearest the paper's step; of equals, one whose wall time is whole
    # (not an older record's last segment only), since the table prints it.
    for r in sorted(c4, key=lambda r: (step_rank(r), wall_time(r.prov)[2] == "last segment only")):
        by_res.setdefault(r.resolution, r)
    if len(by_res) < 2:
        return None
    header = ["h1/l0", "l0 [mm]", "particles (ours / paper)", "Δt [ms]", "I_p ours [N s/m2]",
              "I_p paper [N s/m2]", "difference [%]", "our wall time (threads)",
              "paper (20 cores)", "our particle-steps/s"]
    rows = []
    # Resolutions of the paper's table not run here: the cost at the finest run's throughput.
    finest = by_res[max(by_res)]
    rate = finest.prov.get("particle_steps_per_second") or 0.0
    for res in sorted(set(PAPER_TABLE3) - set(by_res)):
        paper = PAPER_TABLE3[res]
        steps = 2.0 / (paper["dt_ms"] * 1e-3)
        estimate = (f"not run: ≈ {paper['particles'] * steps / rate / 3600:.1f} h "
                    f"({finest.prov.get('threads', '?')}) est." if rate else "not run")
        rows.append([res, paper["l0_mm"], f"– / {paper['particles']}", paper["dt_ms"], None,
                     paper["Ip"], None, estimate, f"{paper['hours20']} h", None])
    for res in sorted(by_res):
        r = by_res[res]
        paper = PAPER_TABLE3.get(res, {})
        diff = None
        if paper and r.Ip is not None:
            diff = (r.Ip - paper["Ip"]) / paper["Ip"] * 100.0
        wall, threads, note = wall_time(r.prov)
        rows.append([res, r.l0 * 1e3 if r.l0 else None,
                     f"{r.prov.get('particles', '?')} / {paper.get('particles', '–')}",
                     step_label(r), r.Ip, paper.get("Ip"), diff,
                     f"{wall / 60:.1f} min ({threads})" + (f", {note}" if note else "")
                     if wall else "–",
                     f"{paper['hours20']} h" if paper else "–",
                     r.prov.get("particle_steps_per_second")])
    rows.sort(key=lambda row: row[0])
    return header, rows, by_res


SITE_QUANTITIES = [("Ip", "I_p at c0 [N s/m2]"), ("IF_wall", "I_F on a0 [N s/m]"),
                   ("deck_peak_smooth", f"peak deck Fy, {rm.SMOOTH_WINDOW * 1e3:g} ms mean [N/m]"),
                   ("Vm", "V_m [m2]")]


def site_sensitivity(runs):
    """How the derived quantities move with each site key that differs between the complete
    runs (the deck height, say): [(key, lines)], a line per configuration, resolution, time
    step and rest of the site with runs at two or more values of the key, as
    (label, {value: run}). A grating variant and a jittered run (an ensemble member) make no
    line: one changes the geometry, the other is one draw of a spread. At a value met twice
    the run nearest the paper's step counts (step_rank). [] when no site key differs."""
    pool = sorted((r for r in runs if r.complete and not r.geometry and not r.jitter),
                  key=step_rank)
    result = []
    for key in sorted(SITE_DEFAULTS):
        if len({r.site_values[key] for r in pool}) < 2:
            continue
        groups = {}
        for r in pool:
            step = step_label(r)
            rest = tuple(sorted((k, v) for k, v in r.site_values.items() if k != key))
            label = f"{r.event} {r.config_label}, h1/l0 = {r.resolution}"
            if isinstance(step, str):  # Courant-adapted
                label += f" (Δt [ms]: {step})"
            other = site_variant(dict(rest))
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


def plot_steps(out, lines, refs, plt):
    """fig_timestep.png: I_p, I_F on a0, V_m and a protection's wall reduction against Δt,
    a line per configuration (C1 dashed)."""
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5))
    panels = [*STEP_QUANTITIES, ("reduction", "wall reduction [%]")]
    for k, (label, by) in enumerate(lines):
        colour = f"C{k % 10}"
        for ax, (attr, name) in zip(axes.flat, panels):
            pts = []
            for dt, r in by.items():
                y = own_step_reduction(r, refs)[0] if attr == "reduction" else getattr(r, attr)
                if y is not None:
                    pts.append((dt * 1e3, y))
            if pts:
                ax.plot([x for x, _ in pts], [y for _, y in pts], color=colour, marker="o",
                        ms=3, lw=0.9, ls="--" if r.event == "C1" else "-", label=label)
            ax.set_ylabel(name)
    steps = sorted({dt * 1e3 for _, by in lines for dt in by})
    papers = sorted({PAPER_TABLE3[r.resolution]["dt_ms"] for _, by in lines for r in by.values()
                     if r.resolution in PAPER_TABLE3})
    for ax in axes.flat:
        for dt in papers:  # the paper's step at the lines' resolutions (Table 3)
            ax.axvline(dt, color="0.6", lw=0.7, ls=":")
            ax.annotate("paper", (dt, 1.0), xycoords=("data", "axes fraction"), fontsize=6,
                        rotation=90, va="top", ha="right", color="0.4")
        ax.set_xlim(0.0, max(steps + papers) * 1.1)  # from Δt = 0, where refining heads
        ax.set_xticks(steps)
        ax.set_xlabel("Δt [ms]")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=6)
    fig.suptitle("Sensitivity to the time step (lines dashed: C1; dotted: the paper's step)",
                 fontsize=9)
    fig.tight_layout()
    fname = "fig_timestep.png"
    fig.savefig(os.path.join(out, fname), dpi=130)
    plt.close(fig)
    return fname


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


def plot_site(out, key, lines, plt):
    """fig_site_KEY.png: each derived quantity against the key, a line per configuration;
    the SPEC §3 value dotted, the paper's I_p of C4 without protection dashed."""
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5))

    def at(value, run):  # a deck is plotted where it was built
        built = deck_built(run) if key == "deck_height" else None
        return value if built is None else built

    for k, (label, by) in enumerate(lines):
        colour = f"C{k % 10}"
        runs = list(by.values())
        event_c1 = runs[0].event == "C1"
        for ax, (attr, name) in zip(axes.flat, SITE_QUANTITIES):
            pts = [(at(v, r), getattr(r, attr)) for v, r in by.items()
                   if getattr(r, attr) is not None]
            if pts:
                ax.plot([v for v, _ in pts], [y for _, y in pts], color=colour,
                        ls="--" if event_c1 else "-", marker="o", ms=3, lw=0.9, label=label)
            ax.set_ylabel(name)
        paper = PAPER_TABLE3.get(runs[0].resolution, {}).get("Ip")
        if runs[0].event == "C4" and runs[0].protection == "none" and paper:
            axes.flat[0].axhline(paper, color=colour, ls=(0, (4, 3)), lw=0.7,
                                 label=f"paper, h1/l0 = {runs[0].resolution}")
    for ax in axes.flat:
        ax.axvline(SITE_DEFAULTS[key], color="0.6", lw=0.7, ls=":")
        ax.annotate("SPEC §3", (SITE_DEFAULTS[key], 1.0), xycoords=("data", "axes fraction"),
                    fontsize=6, rotation=90, va="top", ha="right", color="0.4")
        ax.set_xlabel(f"{key}, as built (the nearest multiple of l0) [m]" if key == "deck_height"
                      else f"{key} [m]")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=6)
    axes.flat[1].legend(fontsize=6)
    fig.suptitle(f"Sensitivity to {key} (lines dashed: C1)", fontsize=9)
    fig.tight_layout()
    fname = f"fig_site_{key}.png"
    fig.savefig(os.path.join(out, fname), dpi=130)
    plt.close(fig)
    return fname


def plots(out, best, refs, conv, plt):
    figs = []

    def panel_series(ax, runs_styles, probe, column, ylabel, title, marks=(), scale=1.0):
        drawn = False
        mixed = len({run.resolution for run, _ in runs_styles if run is not None}) > 1
        for run, key in runs_styles:
            if run is None:
                continue
            t, y = run.column(probe, column)
            if not t:
                continue
            colour, ls = STYLE[key]
            label = run.label + (f" (h1/l0 = {run.resolution})" if mixed else "")
            ax.plot(t, [scale * v for v in y], color=colour, ls=ls, lw=0.8, label=label)
            drawn = True
        for tm, text in marks:
            ax.axvline(tm, color="0.6", lw=0.6, ls=":")
            ax.annotate(text, (tm, 1.0), xycoords=("data", "axes fraction"), fontsize=6,
                        rotation=90, va="top", ha="right", color="0.4")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9)
        if drawn:
            ax.legend(fontsize=6)
        else:
            ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")

    # Fig. 3: wave elevation at WP0 and deck force, unprotected.
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    paper_marks = {"C1": [(0.80, "paper 0.80 s"), (1.05, "paper 1.05 s")],
                   "C4": [(0.55, "paper MPS 0.55 s"), (0.65, "experiment 0.65 s")]}
    for col, event in enumerate(("C1", "C4")):
        ref = refs.of_event(event)
        panel_series(axes[0][col], [(ref, ("none", ""))], "wave_wp0", "eta [m]", "η at WP0 [m]",
                     f"({'ab'[col]}) {event}: wave elevation at WP0")
        panel_series(axes[1][col], [(ref, ("none", ""))], "deck_b0", "Fy [N/m]",
                     "downward force on b0, −Fy [N/m]",
                     f"({'cd'[col]}) {event}: vertical force on the deck b0", paper_marks[event],
                     scale=-1.0)
    fig.tight_layout()
    figs.append(("fig3_wave_deck.png", "Fig. 3 — wave elevation at WP0 and force on the deck b0 "
                 "(no protection; dotted: the paper's peak times)", fig))

    for fname, probe, column, ylabel, caption in (
            ("fig4_wall_force.png", "wall_a0", "Fx [N/m]", "Fx on a0 [N/m]",
             "Fig. 4 — horizontal force on the protected wall a0"),
            ("fig5_protection_force.png", "protection", "F [N/m]", "|F| on the protection [N/m]",
             "Fig. 5 — resultant force on the protection")):
        fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
        for row, event in enumerate(("C1", "C4")):
            for col, lb in enumerate((0.040, 0.075)):
                protected = [(best.get((event, k, o, lb)), (k, o)) for k, o in PROTECTIONS]
                members = []
                if probe != "protection":  # the references of this panel's members
                    for ref in [refs.of_event(event)] + [refs.of(m) for m, _ in protected if m]:
                        if ref is not None and ref not in [m for m, _ in members]:
                            members.append((ref, ("none", "") if not members
                                            else ("none", "other resolution")))
                members += protected
                panel_series(axes[row][col], members, probe, column, ylabel,
                             f"({'abcd'[2 * row + col]}) {event}, lb = {lb:.3f} m")
        fig.tight_layout()
        figs.append((fname, caption, fig))

    # Fig. 6: impulses versus lb; Fig. 7: mean embarked volume versus lb.
    def versus_lb(ax, event, attr, ylabel, title, show_none):
        drawn = False
        for k, o in PROTECTIONS:
            pts = [(lb, getattr(best[(event, k, o, lb)], attr)) for lb in (0.040, 0.075)
                   if (event, k, o, lb) in best and getattr(best[(event, k, o, lb)], attr) is not None]
            if pts:
                colour, ls = STYLE[(k, o)]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=colour,
                        ls=ls, label=f"{k} {o}")
                drawn = True
        ref = refs.of_event(event)
        if show_none and ref is not None and getattr(ref, attr) is not None:
            ax.axhline(getattr(ref, attr), color="k", lw=0.8, ls=":", label="no protection")
            drawn = True
        ax.set_xlabel("protection length lb [m]")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9)
        ax.set_xticks([0.040, 0.075])
        if drawn:
            ax.legend(fontsize=6)
        else:
            ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    for col, event in enumerate(("C1", "C4")):
        versus_lb(axes[0][col], event, "IF_wall", "I_F on a0 [N s/m]",
                  f"(a) {event}: impulse on the protected wall (t_f = {rm.T_F[event]} s)", True)
        versus_lb(axes[1][col], event, "IF_prot", "|I_F| on the protection [N s/m]",
                  f"(b) {event}: impulse on the protection", False)
    fig.tight_layout()
    figs.append(("fig6_impulses.png", "Fig. 6 — force impulses versus protection length", fig))

    # The paper's reductions (SPEC §4) beside ours, one bar pair per finding.
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [13, 4]})
    for ax, (table, attr, title) in zip(axes, (
            (PAPER_WALL_REDUCTION, "IF_wall", "reduction of the impulse on a0"),
            (PAPER_VOLUME_REDUCTION, "Vm", "reduction of V_m (C1, lb = 0.075 m)"))):
        names, paper, ours = [], [], []
        for event, kind, orient, lb, value in table:
            run = best.get((event, kind, orient, lb))
            ref = refs.of(run) if run is not None else None
            names.append(f"{event} {kind[0].upper()}{orient[0].upper()} {lb * 1000:.0f}")
            paper.append(value)
            r = rm.reduction(getattr(ref, attr), getattr(run, attr)) if run and ref else None
            ours.append(float("nan") if r is None else r)
        xs = range(len(names))
        ax.bar([x - 0.2 for x in xs], paper, width=0.4, color="0.6", label="paper")
        ax.bar([x + 0.2 for x in xs], ours, width=0.4, color="#1f77b4", label="greenmps")
        for x, v in zip(xs, ours):
            if math.isnan(v):
                ax.annotate("not run", (x + 0.2, 2), rotation=90, fontsize=6, ha="center")
        ax.set_xticks(list(xs))
        ax.set_xticklabels(names, rotation=60, fontsize=7)
        ax.set_ylabel("reduction [%]")
        ax.set_title(title, fontsize=9)
        ax.axhline(0, color="k", lw=0.5)
        ax.legend(fontsize=7)
    axes[0].set_xlabel("event, S/G = solid/grating, V/H = vertical/horizontal, lb [mm]",
                       fontsize=7)
    fig.tight_layout()
    figs.append(("fig6c_reductions.png", "Reductions against the unprotected run: the paper's "
                 "(SPEC §4) beside ours", fig))

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for col, event in enumerate(("C1", "C4")):
        versus_lb(axes[col], event, "Vm", "V_m in R0 [m²]",
                  f"({'ab'[col]}) {event}: mean embarked volume", True)
    fig.tight_layout()
    figs.append(("fig7_volume.png", "Fig. 7 — mean embarked volume in R0 versus protection "
                 "length", fig))

    if conv is not None:
        _, _, by_res = conv
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        res = sorted(by_res)
        ours = [by_res[r].Ip for r in res]
        axes[0].plot(res, ours, "o-", label="greenmps")
        pr = sorted(PAPER_TABLE3)
        axes[0].plot(pr, [PAPER_TABLE3[r]["Ip"] for r in pr], "s--", color="0.4", label="paper")
        axes[0].set_xscale("log", base=2)
        axes[0].set_xlabel("resolution h1/l0")
        axes[0].set_ylabel("I_p at c0 [N s/m²]")
        axes[0].set_title("(a) pressure impulse versus resolution", fontsize=9)
        axes[0].legend(fontsize=7)
        walls = [(wall_time(by_res[r].prov)[0] or float("nan")) / 3600 for r in res]
        axes[1].plot(walls, ours, "o-", label="greenmps (this machine, threads in the table)")
        axes[1].plot([PAPER_TABLE3[r]["hours20"] for r in pr], [PAPER_TABLE3[r]["Ip"] for r in pr],
                     "s--", color="0.4", label="paper, 20 cores")
        for r, w, ip in zip(res, walls, ours):
            axes[1].annotate(str(r), (w, ip), fontsize=7, xytext=(3, 3), textcoords="offset points")
        axes[1].set_xscale("log")
        axes[1].set_xlabel("wall time [h]")
        axes[1].set_ylabel("I_p at c0 [N s/m²]")
        axes[1].set_title("(b) pressure impulse versus run time", fontsize=9)
        axes[1].legend(fontsize=7)
        fig.tight_layout()
        figs.append(("table3_convergence.png", "Table 3 — convergence of I_p with resolution "
                     "and run time", fig))

    for fname, _, fig in figs:
        fig.savefig(os.path.join(out, fname), dpi=130)
        plt.close(fig)
    return [(f, c) for f, c, _ in figs]


def main():
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[1])
    ap.add_argument("dirs", nargs="+", help="run folders or study folders")
    ap.add_argument("--out", help="report folder")
    args = ap.parse_args()
    for d in args.dirs:
        if not os.path.isdir(d):
            fail(f"{d}: no such folder")
    runs, studies = collect(args.dirs)
    if not runs:
        fail("no runs in " + ", ".join(args.dirs))
    out = args.out or (os.path.join(args.dirs[0], "report") if len(args.dirs) == 1 and studies
                       else "report")
    global REPORT_DIR
    REPORT_DIR = out
    os.makedirs(out, exist_ok=True)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        fail(f"matplotlib is missing ({exc}); run with Debian's /usr/bin/python3 "
             "(python3-matplotlib, scripts/install-deps.sh)")

    best = primary_runs(runs)
    refs = References(runs, best)
    header, rows = derived_rows(runs, refs)
    write_csv(os.path.join(out, "derived.csv"), header, rows)
    derived_md = md_table(header, rows)
    with open(os.path.join(out, "derived.md"), "w") as f:
        f.write(derived_md)
    fh, frows, ftopics = findings(best, refs, runs)
    with open(os.path.join(out, "findings.md"), "w") as f:
        f.write(md_table(fh, frows))
    ens = ensembles(runs)
    ens_md = ""
    if ens is not None:
        write_csv(os.path.join(out, "ensembles.csv"), ens[0], ens[1])
        ens_md = md_table(ens[0], ens[1])
    ens_red = ensemble_reductions(runs)
    ens_red_md = ""
    if ens_red is not None:
        write_csv(os.path.join(out, "ensemble_reductions.csv"), ens_red[0], ens_red[1])
        ens_red_md = md_table(ens_red[0], ens_red[1])
    conv = convergence(runs)
    conv_md = ""
    if conv is not None:
        write_csv(os.path.join(out, "convergence.csv"), conv[0], conv[1])
        conv_md = md_table(conv[0], conv[1])
        with open(os.path.join(out, "convergence.md"), "w") as f:
            f.write(conv_md)
    figures = plots(out, best, refs, conv, plt)
    site_md = []
    for key, lines in site_sensitivity(runs):
        sh, srows = site_rows(key, lines)
        write_csv(os.path.join(out, f"site_{key}.csv"), sh, srows)
        fname = plot_site(out, key, lines, plt)
        site_md += [f"### {key}", "", md_table(sh, srows),
                    f"![Sensitivity to {key}]({fname})", "",
                    f"*Sensitivity to {key}: the derived quantities against it, a line per "
                    "configuration and resolution; dotted, SPEC §3's value.*", ""]

    step_md = []
    step_lines = step_sensitivity(runs)
    if step_lines:
        sh, srows = step_rows(step_lines, refs)
        write_csv(os.path.join(out, "timestep.csv"), sh, srows)
        fname = plot_steps(out, step_lines, refs, plt)
        step_md = [md_table(sh, srows), f"![Sensitivity to the time step]({fname})", "",
                   "*Sensitivity to the time step: the derived quantities and a protection's "
                   "wall reduction against Δt, a line per configuration.*", ""]

    tf_md = []
    for event, th, trows in tf_sensitivity(runs, refs):
        write_csv(os.path.join(out, f"tf_sensitivity_{event}.csv"), th, trows)
        tf_md += [f"### {event}", "", md_table(th, trows)]

    windows_md = []
    for event, wh, wrows in impulse_windows(runs, refs):
        write_csv(os.path.join(out, f"impulse_windows_{event}.csv"), wh, wrows)
        windows_md += [f"### {event}", "", md_table(wh, wrows)]

    complete = sum(1 for r in runs if r.complete)
    lines = ["# greenmps study report", ""]
    for s in studies:
        lines.append(f"Study **{s.get('study')}**: {s.get('description', '')} "
                     f"(`{s.get('study_file')}`, greenmps {s.get('greenmps')}).")
    lines += ["", f"{complete} of {len(runs)} runs complete and in the numbers below; the others "
              "are listed with their status.", ""]
    early = [r.name for r in runs if r.ended_early]
    if early:
        lines += [f"**{len(early)} run(s) ended before their event's t_f** ({', '.join(early)}): "
                  "their I_F, V_m and reductions cover only their own run, not the paper's "
                  "integration; run them to time.end ≥ t_f (1.3 s for C1, 1.7 s for C4) to "
                  "compare them with the paper.", ""]
    lines += ["## Runs", "", md_table(
        ["run", "status", "h1/l0", "Δt [s]", "particles", "wall time [s]", "threads",
         "segments", "particle-steps/s (last segment)", "reason"],
        [[r.name, r.status, r.resolution, r.dt, r.prov.get("particles"), *wall_time(r.prov),
          r.prov.get("particle_steps_per_second"), r.prov.get("reason") or ""] for r in runs])]
    lines += ["## Derived quantities", "",
              "I_p = ∫_0^{t_p} p dt at c0, t_p the end of the first pressure peak (smoothed over "
              f"{rm.SMOOTH_WINDOW * 1e3:g} ms, from above {rm.PEAK_START_FRACTION:.0%} of its "
              f"maximum until back below {rm.PEAK_END_FRACTION:.0%}); I_F = ∫_0^{{t_f}} F dt "
              "with t_f = 1.3 s (C1), 1.7 s (C4), the protection's as |(∫Fx, ∫Fy)|; V_m = mean "
              f"of V in R0 from t_0 (V first above {rm.ONSET_FRACTION:.0%} of its maximum) to "
              "t_f. Reductions: (ref − value)/|ref| against the unprotected run of the same "
              "event (negative: the protection increases it). Per unit width.", "",
              derived_md]
    lines += ["## The paper's findings beside ours", "",
              f"Reduction verdicts: *reproduced* when the load goes the paper's way and within "
              f"±{REPRODUCED_PP:g} percentage points of it; *direction reproduced* when it goes "
              "the same way by more or less; *not reproduced* when it goes the other way; runs below "
              f"h1/l0 = {CONVERGED_RESOLUTION} (where the paper's I_p converges) are marked "
              "under-resolved.", "", findings_summary(fh, frows, ftopics)]
    if ens_md:
        lines += ["## Ensembles: the run-to-run spread", "",
                  "Runs that differ only in `particles.jitter_seed` (their fluid particles "
                  "displaced at the start by a random vector of at most `particles.jitter` l0 "
                  "per coordinate): how far one run's number can move under a perturbation far "
                  "below the resolution. Below each ensemble, the other runs of the same "
                  "configuration and resolution, with what differs in their case and their "
                  "distance from the ensemble's mean in standard deviations. A difference "
                  "between two single runs smaller than this spread is not a difference.", "",
                  ens_md]
    if ens_red_md:
        lines += ["## Reductions from ensembles", "",
                  "Per protected ensemble with an unprotected one of the same event, site, "
                  "resolution and method: the reduction of the two ensembles' means, "
                  "R = (|m_ref| − |m|)/|m_ref|; its standard error (from each mean's s/√n, "
                  "first-order propagation); one run's spread (from each ensemble's s: how far "
                  "a reduction from one protected and one reference run may lie from R); the "
                  "paper's reduction and its distance from R in standard errors; and the "
                  "findings' verdict applied to R, unless |R| is below two standard errors (no "
                  "change distinguishable).", "",
                  ens_red_md]
    if tf_md:
        lines += ["## Sensitivity to the end of the force integration", "",
                  "The reduction of the impulse on a0 with I_F = ∫_0^{t_f} Fx dt taken up to "
                  "other ends t_f, each run against the reference of the derived table; the "
                  "last column of ours is the event's own t_f, the one the findings use. Water "
                  "that a protection turns away at the impact may reach a0 later, so a "
                  "reduction that falls as t_f grows is a delay more than a removal.", "",
                  *tf_md]
    if windows_md:
        lines += ["## The wall impulse by window", "",
                  "I_F on a0 and the mean volume in R0 over windows of [0, t_f]: the first "
                  "impact on a0, the main shipping, and the water left on the deck; each "
                  "protected run's reduction per window against the reference of the derived "
                  "table; and the impulse the last window's water would give standing still at "
                  "its mean depth V/b0, ∫ ρ g (V/b0)²/2 dt. A protection that lowers the first "
                  "window and raises the last has delayed the water rather than kept it out.",
                  "", *windows_md]
    if step_md:
        lines += ["## Sensitivity to the time step", "",
                  "Runs that differ from each other in `time.step` alone (the same "
                  "configuration, h1/l0, site and Courant setting; no jittered run). A step "
                  "count above end/Δt is the number of steps added where the Courant limit "
                  "shortened the step. A protection's reduction is against the unprotected run "
                  "of its own step where there is one (the reference column).", "",
                  *step_md]
    if conv_md:
        lines += ["## Convergence (paper Table 3)", "", conv_md]
    if site_md:
        lines += ["## Site sensitivity", "",
                  "Runs that differ from each other in one site key alone (SPEC §3's geometry "
                  "and probes: the deck height, the tank, c0 ...; the same configuration, "
                  "resolution and time step): how each derived quantity moves with it. The "
                  "paper's I_p (Table 3, SPEC §3's site) is beside C4 without protection. A "
                  "reduction on a site other than SPEC §3's is in the derived table, against "
                  "the unprotected run of the same site.", "", *site_md]
    lines += ["## Figures", ""]
    for fname, caption in figures:
        lines += [f"![{caption}]({fname})", "", f"*{caption}*", ""]
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(lines))
    print(f"report: {complete} run(s) -> {os.path.join(out, 'report.md')}")


if __name__ == "__main__":
    try:
        main()
    except OSError as exc:  # a full disk, a folder not writable: what and where, no traceback
        where = f"{exc.filename or REPORT_DIR}: " if exc.filename or REPORT_DIR else ""
        fail(f"{where}{exc.strerror or exc} (the report is incomplete; run it again once "
             "fixed)")
