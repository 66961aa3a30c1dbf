"""The paper's numbers the report sets ours beside (SPEC §4, §5; paper Table 3), and the rules
of its verdicts."""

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


def paper_reduction(table, run):
    """The paper's reduction [%] for the configuration of `run` in `table`, or None."""
    for event, ptype, orient, lb, value in table:
        if (event, ptype, orient) == (run.event, run.protection, run.orientation) and \
                run.length is not None and abs(lb - run.length) < 1e-9:
            return value
    return None
