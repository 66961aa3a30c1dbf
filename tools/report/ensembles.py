"""Ensembles, runs that differ only in particles.jitter_seed: the run-to-run spread of each
quantity, and the reductions of the ensembles' means with their standard errors."""
import json
import math

from . import metrics as rm
from .findings import verdict_reduction
from .formatting import fmt
from .paper import PAPER_VOLUME_REDUCTION, PAPER_WALL_REDUCTION, paper_reduction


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


def ensemble_reductions(runs):
    """(header, rows) or None: per protected ensemble (complete runs that differ only in
    particles.jitter_seed) with an unprotected ensemble of the same event, site (reference_key),
    resolution and method, the reduction of the ensembles' means of I_F on a0 and of V_m,
    R = 100 (|m_ref| − |m|)/|m_ref| (metrics.reduction), with two uncertainties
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
        ref = refs.get(reference_key(members[0]))
        if members[0].protection == "none" or ref is None or len(members) < 2:
            continue
        for label, attr, table in (("I_F wall [N s/m]", "IF_wall", PAPER_WALL_REDUCTION),
                                   ("V_m [m2]", "Vm", PAPER_VOLUME_REDUCTION)):
            row = reduction_of_means(members, ref, label, attr, table)
            if row is not None:
                rows.append(row)
    return (header, rows) if rows else None


def reduction_of_means(members, ref, label, attr, table):
    """The row of ensemble_reductions for the quantity `attr` of the protected ensemble
    `members` against the unprotected ensemble `ref`; None with fewer than two values in
    either, or a zero reference."""
    first = members[0]
    ours = [getattr(m, attr) for m in members if getattr(m, attr) is not None]
    theirs = [getattr(m, attr) for m in ref if getattr(m, attr) is not None]
    if len(ours) < 2 or len(theirs) < 2:
        return None
    m, s, _, _ = rm.spread(ours)
    m_ref, s_ref, _, _ = rm.spread(theirs)
    reduction = rm.reduction(m_ref, m)  # the findings' definition, of the means
    if reduction is None:
        return None

    def propagated(sd, sd_ref):
        # R = 100 (1 − |m|/|m_ref|): |∂R/∂m| = 100/|m_ref|,
        # |∂R/∂m_ref| = 100 |m|/m_ref²; independent ensembles.
        return 100.0 * math.hypot(sd / abs(m_ref), abs(m) * sd_ref / m_ref ** 2)

    se = propagated(s / math.sqrt(len(ours)), s_ref / math.sqrt(len(theirs)))
    spread = propagated(s, s_ref)
    paper = paper_reduction(table, first)
    z = (paper - reduction) / se if paper is not None and se > 0.0 else None
    if se > 0.0 and abs(reduction) < 2.0 * se:
        # Within two standard errors of zero the means do not say which way the load goes,
        # so no direction is reproduced (or contradicted).
        verdict = "no change distinguishable (|R| < 2 standard errors)"
    elif paper is not None:
        verdict = verdict_reduction(reduction, paper, first)[0]
    else:
        verdict = "–"
    return [f"{first.event} {first.label}: {', '.join(x.name for x in members)}",
            f"{len(ours)} / {len(theirs)}", first.resolution, label, fmt(reduction, 3),
            fmt(se, 2), fmt(spread, 2), paper, fmt(z, 2), verdict]
