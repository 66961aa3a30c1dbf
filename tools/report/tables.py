"""The derived table (a row per run: SPEC §4's quantities and reductions) and the convergence
table (paper Table 3 beside ours)."""
from . import metrics as rm
from .paper import CONVERGED_RESOLUTION, PAPER_TABLE3
from .references import step_label, step_rank
from .runs import wall_time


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
