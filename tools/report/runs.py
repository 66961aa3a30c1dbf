"""Run and study folders read into Run: a run's case, provenance and series, what it is (event,
protection, site, variant) and its derived quantities (SPEC §4)."""
import csv
import json
import os
import tomllib

from . import ReportError
from . import metrics as rm
from .paper import CONVERGED_RESOLUTION

PROBES = ("wall_a0", "protection", "deck_b0", "pressure_c0", "wave_wp0", "volume_r0")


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


def read_record(folder):
    """(provenance.json, case.toml) of a run folder as documents, each None when absent."""
    prov = case = None
    prov_path = os.path.join(folder, "provenance.json")
    if os.path.exists(prov_path):
        with open(prov_path) as f:
            prov = json.load(f)
    case_path = os.path.join(folder, "case.toml")
    if os.path.exists(case_path):
        with open(case_path, "rb") as f:
            case = tomllib.load(f)
    return prov, case


class Run:
    """One run folder: its case, provenance and series, and the derived quantities. `facts`
    (facts.Facts) gives SPEC §3's site, the default slat angles and, where provenance.json
    does not record it, the deck as built; `record` the folder's (provenance, case) when read
    already (read_record)."""

    def __init__(self, folder, facts, name=None, record=None):
        self.folder = folder
        self.name = name or os.path.basename(os.path.normpath(folder))
        prov, case = record if record is not None else read_record(folder)
        self.status = "not run" if prov is None else prov.get("status", "unknown")
        self.prov = prov or {}
        self.case = case or {}
        self.series = {}
        # The [green_water] parameters, as provenance.json records them.
        self.classify(self.prov.get("green_water") or {}, facts)
        self.l0 = self.case.get("particles", {}).get("spacing")
        self.jitter = self.case.get("particles", {}).get("jitter", 0.0)
        self.dt = self.case.get("time", {}).get("step")
        self.end = self.case.get("time", {}).get("end")
        if self.status == "completed":
            for probe in PROBES:
                self.series[probe] = read_series(os.path.join(folder, "series", probe + ".csv"))
        self.derive()

    def classify(self, gw, facts):
        """What the run is, from its provenance's green_water: event, protection, site."""
        prot = gw.get("protection", {})
        self.is_green_water = "h0" in gw
        self.h0 = gw.get("h0")
        self.event = rm.event_of(self.h0) if self.h0 is not None else "?"
        self.protection = prot.get("type", "none")
        self.orientation = prot.get("orientation", "") if self.protection != "none" else ""
        self.length = prot.get("length") if self.protection != "none" else None
        # The site (deck, tank, probes) where it is not SPEC §3's: such a run is a variant
        # of its configuration, compared only with an unprotected run of the same site.
        self.site = site_variant(gw, facts.site_defaults)
        self.site_values = {k: gw.get(k, v) for k, v in facts.site_defaults.items()}
        recorded = gw.get("as_built") or {}
        self.as_built = (recorded if recorded.get("deck_height") is not None
                         else facts.as_built(self.folder))
        self.geometry = (geometry_variant(prot, facts.slat_angle)
                         if self.protection != "none" else "")
        self.variant = "; ".join(p for p in (self.site, self.geometry) if p)
        self.resolution = gw.get("resolution")
        if self.resolution is not None:
            self.resolution = int(round(self.resolution))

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


def site_variant(green_water, defaults):
    """How a run's site differs from SPEC §3's (`defaults`, Facts.site_defaults), in words
    ("deck_height 0.12 m"; "" when it does not). A key missing from an older provenance file
    had its default."""
    return ", ".join(f"{k} {green_water[k]:g} m" for k in sorted(defaults)
                     if k in green_water and abs(green_water[k] - defaults[k]) > 1e-12)


def geometry_variant(protection, slat_angle):
    """How a protection differs from the study's member of its configuration, in words (""
    when it does not): a horizontal one above the deck level instead of below it (its bottom
    face at deck level, `level = "above"`); for a grating, a slat angle other than the default
    of its orientation (`slat_angle`, Facts.slat_angle: the sense of the slats), or a slat
    pitch or thickness other than the defaults tb and tb/3."""
    parts = []
    # Provenance files written before the key was recorded: every plate was then below.
    if protection.get("level", "below") == "above":
        parts.append("above the deck level")
    if protection.get("type") != "grating":
        return "; ".join(parts)
    # Provenance files written before the key was recorded: 45 was then every grating's.
    angle = protection.get("slat_angle", 45.0)
    if abs(angle - slat_angle.get(protection.get("orientation"), 45.0)) > 1e-9:
        parts.append(f"slats {angle:g}°")
    tb = protection.get("thickness", 0.006)
    pitch = protection.get("slat_pitch", tb)
    slat = protection.get("slat_thickness", tb / 3.0)
    if abs(pitch - tb) > 1e-12 or abs(slat - tb / 3.0) > 1e-12:
        parts.append(f"slat pitch {pitch * 1e3:g} mm, thickness {slat * 1e3:g} mm")
    return "; ".join(parts)


def deck_built(run):
    """A run's deck as built: provenance.json's green_water.as_built (written since
    2026-12-18 from the particles themselves), else the binary's (`greenmps facts`, from the
    run's case); None when neither has it (a record without its case.toml)."""
    return run.as_built.get("deck_height")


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


def study_is_green_water(study, member):
    """Whether a study member is a green-water case: its study's base case has [green_water]
    or the member sets a green_water key (names read, no override applied)."""
    if any(o.strip().startswith("green_water.") for o in member.get("overrides", [])):
        return True
    base = study.get("base", "")
    if not os.path.exists(base):
        return False
    with open(base, "rb") as f:
        return "green_water" in tomllib.load(f)


def members_of(dirs):
    """([(folder, name or None, a green-water study member?)], study manifests): every
    member of each study folder, and each run folder; a folder reached twice (given twice, or
    as a run and as a study member) counts once."""
    members, studies = [], []
    for d in dirs:
        manifest = os.path.join(d, "study.json")
        if os.path.exists(manifest):
            with open(manifest) as f:
                study = json.load(f)
            studies.append(study)
            for m in study.get("members", []):
                members.append((os.path.join(d, m["folder"]), m["name"],
                                study_is_green_water(study, m)))
        elif os.path.exists(os.path.join(d, "provenance.json")):
            members.append((d, None, False))
        else:
            raise ReportError(f"{d}: neither a run folder (provenance.json) nor a study folder "
                              "(study.json)")
    seen, unique = set(), []
    for member in members:
        key = os.path.realpath(member[0])
        if key not in seen:
            seen.add(key)
            unique.append(member)
    return unique, studies


def needs_as_built(prov, case):
    """Whether the report must ask the binary for a run's deck as built: a completed
    green-water run whose provenance.json does not record it, with its case.toml."""
    gw = (prov or {}).get("green_water") or {}
    return (prov is not None and prov.get("status") == "completed" and "h0" in gw
            and (gw.get("as_built") or {}).get("deck_height") is None and case is not None)


def collect(dirs, facts_of):
    """(runs, study manifests, facts.Facts) of the folders `dirs` (members_of). `facts_of`
    (folders -> Facts, e.g. facts.from_binary) is called once, with the runs that need their
    deck as built (needs_as_built). A run's configuration is read from its provenance.json, which
    every greenmps that runs studies writes with green_water from a run's start: a green-water
    study member whose provenance.json lacks it was not written by such a greenmps, and is an
    error rather than a guess (the report applies no override itself)."""
    members, studies = members_of(dirs)
    records = [(folder, name, read_record(folder)) for folder, name, _ in members]
    stale = [name for (_, name, green), (_, _, (prov, _)) in zip(members, records)
             if green and prov is not None and not prov.get("green_water")]
    if stale:
        raise ReportError(f"{len(stale)} study member(s) whose provenance.json lacks "
                          f"green_water ({', '.join(stale)}): written by an older greenmps "
                          "(or edited), so their configuration is unknown; run them again with "
                          "this greenmps, or leave their study folder out")
    if not records:
        return [], studies, None
    facts = facts_of([folder for folder, _, record in records if needs_as_built(*record)])
    return ([Run(folder, facts, name, record) for folder, name, record in records], studies,
            facts)
