"""The report's figures (matplotlib, passed in as `plt`): the paper's Figures 3–7 and Table 3,
and the sensitivity plots to a site key and to the time step."""
import math
import os

from . import metrics as rm
from .paper import PAPER_TABLE3, PAPER_VOLUME_REDUCTION, PAPER_WALL_REDUCTION
from .runs import deck_built, wall_time
from .sensitivity import SITE_QUANTITIES, STEP_QUANTITIES, own_step_reduction

PROTECTIONS = [("solid", "vertical"), ("solid", "horizontal"), ("grating", "vertical"),
               ("grating", "horizontal")]
STYLE = {("none", ""): ("k", "-"), ("solid", "vertical"): ("#d62728", "-"),
         ("solid", "horizontal"): ("#ff7f0e", "-"), ("grating", "vertical"): ("#1f77b4", "--"),
         ("grating", "horizontal"): ("#2ca02c", "--"),
         ("none", "other resolution"): ("0.5", ":")}


def plots(out, best, refs, conv, plt):
    """The paper's figures, saved into `out` (Table 3's when `conv`, tables.convergence, has
    one): [(file name, caption)] in the order report.md shows them."""
    figs = [fig3_wave_deck(refs, plt), *fig4_fig5_forces(best, refs, plt),
            fig6_impulses(best, refs, plt), fig6c_reductions(best, refs, plt),
            fig7_volume(best, refs, plt)]
    if conv is not None:
        figs.append(table3_convergence(conv, plt))
    for fname, _, fig in figs:
        fig.savefig(os.path.join(out, fname), dpi=130)
        plt.close(fig)
    return [(f, c) for f, c, _ in figs]


def panel_series(ax, runs_styles, probe, column, ylabel, title, marks=(), scale=1.0):
    """One panel of time series: a line per (run, STYLE key), the runs' h1/l0 in the legend
    where they differ; `marks` (time, text) dotted; "not run" when no line."""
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


def fig3_wave_deck(refs, plt):
    """Fig. 3: wave elevation at WP0 and deck force, unprotected."""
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
    return ("fig3_wave_deck.png", "Fig. 3 — wave elevation at WP0 and force on the deck b0 "
            "(no protection; dotted: the paper's peak times)", fig)


def fig4_fig5_forces(best, refs, plt):
    """Figs. 4 and 5: the force on a0 (with the members' references) and on the protection,
    a panel per event and length."""
    figs = []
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
    return figs


def versus_lb(ax, best, refs, event, attr, ylabel, title, show_none):
    """One panel of a quantity against the protection length, a line per protection, the
    event's unprotected value dotted where `show_none`."""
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


def fig6_impulses(best, refs, plt):
    """Fig. 6: the impulses on a0 and on the protection against the protection length."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    for col, event in enumerate(("C1", "C4")):
        versus_lb(axes[0][col], best, refs, event, "IF_wall", "I_F on a0 [N s/m]",
                  f"(a) {event}: impulse on the protected wall (t_f = {rm.T_F[event]} s)", True)
        versus_lb(axes[1][col], best, refs, event, "IF_prot", "|I_F| on the protection [N s/m]",
                  f"(b) {event}: impulse on the protection", False)
    fig.tight_layout()
    return ("fig6_impulses.png", "Fig. 6 — force impulses versus protection length", fig)


def reduction_bars(ax, best, refs, table, attr, title):
    """One panel of the paper's reductions (SPEC §4) beside ours, a bar pair per finding."""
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


def fig6c_reductions(best, refs, plt):
    """The paper's reductions of the wall impulse and of V_m beside ours."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [13, 4]})
    for ax, (table, attr, title) in zip(axes, (
            (PAPER_WALL_REDUCTION, "IF_wall", "reduction of the impulse on a0"),
            (PAPER_VOLUME_REDUCTION, "Vm", "reduction of V_m (C1, lb = 0.075 m)"))):
        reduction_bars(ax, best, refs, table, attr, title)
    axes[0].set_xlabel("event, S/G = solid/grating, V/H = vertical/horizontal, lb [mm]",
                       fontsize=7)
    fig.tight_layout()
    return ("fig6c_reductions.png", "Reductions against the unprotected run: the paper's "
            "(SPEC §4) beside ours", fig)


def fig7_volume(best, refs, plt):
    """Fig. 7: the mean embarked volume against the protection length."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for col, event in enumerate(("C1", "C4")):
        versus_lb(axes[col], best, refs, event, "Vm", "V_m in R0 [m²]",
                  f"({'ab'[col]}) {event}: mean embarked volume", True)
    fig.tight_layout()
    return ("fig7_volume.png", "Fig. 7 — mean embarked volume in R0 versus protection "
            "length", fig)


def table3_convergence(conv, plt):
    """Table 3 as a figure: I_p against the resolution and against the wall time, ours
    beside the paper's."""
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
    return ("table3_convergence.png", "Table 3 — convergence of I_p with resolution "
            "and run time", fig)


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


def plot_site(out, key, lines, plt, spec_value):
    """fig_site_KEY.png: each derived quantity against the key, a line per configuration;
    the SPEC §3 value (`spec_value`, Facts.site_defaults[key]) dotted, the paper's I_p of C4
    without protection dashed."""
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
        ax.axvline(spec_value, color="0.6", lw=0.7, ls=":")
        ax.annotate("SPEC §3", (spec_value, 1.0), xycoords=("data", "axes fraction"),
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
