#!/usr/bin/python3
"""The report (tools/report/) against hand-computed series and hand-made run folders.

Each expected value below is worked out by hand from the series' definition, with the
tolerance beside it: trapezoidal integrals of piecewise-linear series are exact (1e-12), and
integrals of a step sampled every 1 ms carry at most half a sample of the step (stated).

Usage: test_report.py [GREENMPS]. With the binary, the facts it prints (`greenmps facts`) are
checked to be the ones the report reads; without it that test is skipped.
"""
import json
import os
import stat
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from report import ReportError  # noqa: E402
from report import ensembles, findings, references, runs, sensitivity, tables  # noqa: E402
from report import metrics as rm  # noqa: E402
from report import facts  # noqa: E402
from report.facts import Facts  # noqa: E402

# The binary, when given: `greenmps facts` is then checked against what the report reads.
GREENMPS = sys.argv.pop(1) if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else None

# Facts as `greenmps facts` prints them (the solver's SPEC §3 site and slat angles), as test
# data: the report takes them from the binary, and these tests from here.
FACTS = {"green_water_defaults": {"h1": 0.12, "tank_length": 1.0, "tank_height": 0.45,
                                  "reservoir_length": 0.3, "structure_x": 0.8,
                                  "deck_height": 0.15, "b0": 0.18, "a0_height": 0.15,
                                  "a0_thickness": 0.02, "wp0_x": 0.7, "c0_height": 0.01},
         "slat_angle": {"horizontal": 135.0, "vertical": 45.0}, "runs": {}}
KNOWN = Facts(FACTS)
SITE = KNOWN.site_defaults

DT = 1e-3


def times(end):
    return [k * DT for k in range(int(round(end / DT)) + 1)]


class Trapezoid(unittest.TestCase):
    def test_linear_ramp_whole_and_window(self):
        t = times(1.0)
        y = [2.0 * x for x in t]
        # ∫_0^1 2t dt = 1; ∫_0.25^0.75 2t dt = 0.75² − 0.25² = 0.5; trapezoids are exact on lines.
        self.assertAlmostEqual(rm.trapezoid(t, y), 1.0, delta=1e-12)
        self.assertAlmostEqual(rm.trapezoid(t, y, 0.25, 0.75), 0.5, delta=1e-12)
        # A window between samples interpolates: ∫_0.1005^0.2 2t dt = 0.04 − 0.1005².
        self.assertAlmostEqual(rm.trapezoid(t, y, 0.1005, 0.2), 0.04 - 0.1005 ** 2, delta=1e-12)
        # Windows outside the series are clipped.
        self.assertAlmostEqual(rm.trapezoid(t, y, -1.0, 5.0), 1.0, delta=1e-12)
        self.assertEqual(rm.trapezoid(t, y, 0.7, 0.3), 0.0)

    def test_length_mismatch_is_an_error(self):
        with self.assertRaises(ValueError):
            rm.trapezoid([0.0, 1.0], [1.0])


class PressureImpulse(unittest.TestCase):
    def test_spike_gap_and_plateau_form_one_peak(self):
        # A 20 ms spike of 10 kPa at 0.50 s, 10 ms dry, then 1 kPa from 0.53 s to 1.50 s, dry
        # after: the first wet period (the paper's first peak) ends at 1.50 s. By hand:
        # spike 10000 × 0.020 = 200, plateau 1000 × 0.97 = 970: I_p = 1170 N s/m²; each of the
        # four edges of the steps adds at most half a sample (0.5 ms × 10 kPa = 5): ± 12.
        t = times(2.0)
        p = [10000.0 if 0.5 <= x < 0.52 else 1000.0 if 0.53 <= x < 1.5 else 0.0 for x in t]
        ip, tp = rm.pressure_impulse(t, p)
        self.assertAlmostEqual(ip, 1170.0, delta=12.0)
        # t_p: the smoothed (50 ms) pressure falls below 2 % of its maximum within half a window.
        self.assertGreaterEqual(tp, 1.5 - rm.SMOOTH_WINDOW / 2)
        self.assertLessEqual(tp, 1.5 + rm.SMOOTH_WINDOW / 2)

    def test_smoothed_peak_is_the_size_not_the_spike(self):
        # 100 N/m from 0.5 s to 0.7 s with one sample of 1000 N/m at 0.6 s. The raw peak is the
        # spike; the 50 ms mean at 0.6 s averages the 51 samples of [0.575, 0.625]: 50 of 100
        # and the spike, 6000 / 51 (exact sums of small integers: 1e-9).
        t = times(1.0)
        y = [1000.0 if abs(x - 0.6) < 1e-9 else 100.0 if 0.5 - 1e-9 <= x <= 0.7 + 1e-9
             else 0.0 for x in t]
        self.assertAlmostEqual(rm.smoothed_peak(t, y), 6000.0 / 51.0, delta=1e-9)
        self.assertIsNone(rm.smoothed_peak([], []))

    def test_deck_peak_is_the_downward_load(self):
        # Fy on the deck: -100 N/m (pushed down) from 0.5 to 0.7 s with one -1000 sample at
        # 0.6 s, and a +2000 N/m upward sample at 0.9 s, larger but not a deck load. Raw peak:
        # the 1000 N/m at 0.6 s; the 50 ms mean: 6000 / 51 as above, the upward sample's mean
        # 2000 / 51 being smaller and of the other sign (exact small-integer sums: 1e-9).
        t = times(1.0)
        fy = [-1000.0 if abs(x - 0.6) < 1e-9 else -100.0 if 0.5 - 1e-9 <= x <= 0.7 + 1e-9
              else 2000.0 if abs(x - 0.9) < 1e-9 else 0.0 for x in t]
        raw, when, smooth = rm.deck_peaks(t, fy)
        self.assertAlmostEqual(raw, 1000.0, delta=1e-9)
        self.assertAlmostEqual(when, 0.6, delta=1e-9)
        self.assertAlmostEqual(smooth, 6000.0 / 51.0, delta=1e-9)
        self.assertEqual(rm.deck_peaks([], []), (None, None, None))

    def test_second_wet_period_is_not_integrated(self):
        # Two 1 kPa plateaus 0.2–0.4 s and 1.0–1.2 s separated by 0.6 s of dry wall: I_p is the
        # first one only, 1000 × 0.2 = 200 N s/m² (± one sample of the edges, 1).
        t = times(2.0)
        p = [1000.0 if (0.2 <= x < 0.4 or 1.0 <= x < 1.2) else 0.0 for x in t]
        ip, tp = rm.pressure_impulse(t, p)
        self.assertAlmostEqual(ip, 200.0, delta=1.0)
        self.assertLess(tp, 1.0)

    def test_dry_point_gives_zero(self):
        t = times(1.0)
        self.assertEqual(rm.pressure_impulse(t, [0.0] * len(t)), (0.0, None))


class Volume(unittest.TestCase):
    def test_ramp_then_constant(self):
        # V = 0 until s = 0.5003 s, rises as 0.02 (t − s) to 0.01 m² at tc = s + 0.5, constant
        # after. Onset: V first above 1 % of its maximum (1e-4 m², reached at 0.5053 s), i.e.
        # the sample 0.506 s. By hand: ∫_{t0}^{tc} V dt = 0.01 [(tc − s)² − (t0 − s)²], plus
        # 0.01 (1.3 − tc); the trapezoid misses only the kink at tc, off the samples:
        # ≤ 0.02 × dt² / 8 = 2.5e-9 m² s, hence the 1e-8 tolerance on the mean.
        s, tc = 0.5003, 1.0003
        t = times(2.0)
        v = [0.0 if x <= s else min(0.01, 0.02 * (x - s)) for x in t]
        vm, t0 = rm.mean_embarked_volume(t, v, 1.3)
        self.assertAlmostEqual(t0, 0.506, delta=1e-9)
        expected = (0.01 * ((tc - s) ** 2 - (t0 - s) ** 2) + 0.01 * (1.3 - tc)) / (1.3 - t0)
        self.assertAlmostEqual(vm, expected, delta=1e-8)

    def test_nothing_ships(self):
        t = times(1.0)
        self.assertEqual(rm.mean_embarked_volume(t, [0.0] * len(t), 0.8), (0.0, None))


class ForceAndReduction(unittest.TestCase):
    def test_force_impulse_to_t_f(self):
        # F = 100 N/m from 0.6 s on: ∫_0^{1.3} = 100 × 0.7 = 70 N s/m (± half a sample, 0.05).
        t = times(2.0)
        f = [100.0 if x >= 0.6 else 0.0 for x in t]
        self.assertAlmostEqual(rm.force_impulse(t, f, 1.3), 70.0, delta=0.05)

    def test_reduction_keeps_the_sign(self):
        self.assertAlmostEqual(rm.reduction(10.0, 2.0), 80.0)
        self.assertAlmostEqual(rm.reduction(10.0, 0.0), 100.0)
        self.assertAlmostEqual(rm.reduction(10.0, 12.0), -20.0)  # the protection made it worse
        self.assertAlmostEqual(rm.reduction(-10.0, -5.0), 50.0)  # magnitudes: a smaller load
        self.assertIsNone(rm.reduction(0.0, 1.0))

    def test_events_and_t_f(self):
        self.assertEqual(rm.event_of(0.171), "C1")
        self.assertEqual(rm.event_of(0.3), "C4")
        self.assertEqual(rm.event_of(0.25), "h0=0.25")
        self.assertEqual(rm.T_F, {"C1": 1.3, "C4": 1.7})  # paper §6.3


class Verdicts(unittest.TestCase):
    class FakeRun:
        resolution = 256
        under_resolved = False

    def test_reproduced_direction_and_not(self):
        r = self.FakeRun()
        self.assertEqual(findings.verdict_reduction(90.0, 98.0, r)[0], "reproduced")
        self.assertTrue(findings.verdict_reduction(50.0, 98.0, r)[0].startswith("direction"))
        self.assertTrue(findings.verdict_reduction(-20.0, 30.0, r)[0].startswith("not reproduced"))
        self.assertTrue(findings.verdict_reduction(None, 30.0, None)[0].startswith("not comparable"))
        # Within 15 points of the paper's 9 % but a rise, not a reduction: not the finding.
        verdict = findings.verdict_reduction(-0.6, 9.0, r)[0]
        self.assertTrue(verdict.startswith("not reproduced"), verdict)
        self.assertIn("the other way", verdict)
        self.assertEqual(findings.verdict_reduction(2.0, 9.0, r)[0], "reproduced")

    def test_deck_ratio_is_judged_on_the_smoothed_peaks(self):
        # Raw peaks 750 and 15 (ratio 50, outside 5–20); 50 ms peaks 232 and 13.75 (16.9,
        # inside): the verdict follows the smoothed ratio and prints the raw one beside it.
        def run(raw, smooth, resolution=32):
            r = self.FakeRun()
            r.deck_peak, r.deck_peak_smooth, r.resolution = raw, smooth, resolution
            r.under_resolved = resolution < 128
            return r
        row = findings.deck_ratio_finding(run(15.0, 13.75), run(750.0, 232.0))
        self.assertEqual(row[2], "16.9 (50 ms means; raw peaks 50.0)")
        self.assertEqual(row[3], "reproduced (under-resolved)")
        row = findings.deck_ratio_finding(run(15.0, 13.75, 256), run(750.0, 300.0, 256))
        self.assertTrue(row[3].startswith("not reproduced (outside 5–20)"), row[3])  # 21.8
        self.assertIn("not run", findings.deck_ratio_finding(None, run(750.0, 232.0))[3])
        self.assertIn("no load", findings.deck_ratio_finding(run(0.0, 0.0), run(750.0, 232.0))[3])

    def test_the_summary_counts_every_verdict_and_folds_the_members_not_run(self):
        header = ["paper finding (SPEC §4)", "paper", "ours", "verdict"]
        rows = [["C4: solid vertical 75", "75 %", "66 %", "reproduced (h1/l0 = 32, under-resolved)"],
                ["C1: solid horizontal 40", "30 %", "50 %", "direction reproduced, magnitude not"],
                ["C4: solid horizontal 75", "9 %", "-2 %", "not reproduced, though within 15"],
                ["C4: solid vertical 40", "40 %", "–", "not comparable (member failed)"],
                ["C1: solid vertical 40", "98 %", "–", "not comparable (member not run)"],
                ["C1 gratings", "grating < solid", "–",
                 "not comparable (grating or solid members not run)"],
                ["deck ratio", "≈ 10", "–", "not comparable (c1-none or c4-none not run)"]]
        topics = [("the wall impulse", "C4 solid vertical 75 mm", False),
                  ("the wall impulse", "C1 solid horizontal 40 mm", False),
                  ("the wall impulse", "C4 solid horizontal 75 mm", False),
                  ("the wall impulse", "C4 solid vertical 40 mm", False),
                  ("the wall impulse", "C1 solid vertical 40 mm", True),
                  ("gratings against plates", "C1", True),
                  ("the C4/C1 deck-force ratio", "", True)]
        text = findings.findings_summary(header, rows, topics)
        # By hand: one of each verdict and four not comparable, of which one failed.
        self.assertIn("**1 reproduced, 1 direction only, 1 not reproduced, 4 not comparable** "
                      "(of 7 findings)", text)
        table = [line for line in text.splitlines() if line.startswith("| ")]
        self.assertEqual(len(table), 1 + 4)  # the header and the four rows worth reading
        self.assertTrue(any("member failed" in line for line in table))  # a failure stays shown
        self.assertFalse(any("not run" in line for line in table))
        self.assertIn("(3 findings, every row in findings.md): the wall impulse (C1 solid "
                      "vertical 40 mm); gratings against plates (C1); the C4/C1 deck-force "
                      "ratio.", text)
        # A study that ran every member prints its table whole and no sentence.
        done = findings.findings_summary(header, rows[:4], topics[:4])
        self.assertNotIn("for want of members", done)
        self.assertEqual(len([line for line in done.splitlines() if line.startswith("| ")]), 5)


class Ensembles(unittest.TestCase):
    """The run-to-run spread of members that differ only in particles.jitter_seed."""

    def test_spread_by_hand(self):
        # 1, 2, 3, 6: mean 3, squared deviations 4 + 1 + 0 + 9 = 14, sample variance 14 / 3.
        mean, sd, lo, hi = rm.spread([1.0, 2.0, 3.0, 6.0])
        self.assertEqual(mean, 3.0)
        self.assertAlmostEqual(sd, (14.0 / 3.0) ** 0.5, places=14)
        self.assertEqual((lo, hi), (1.0, 6.0))
        self.assertIsNone(rm.spread([5.0])[1])   # one run: no spread
        with self.assertRaises(ValueError):
            rm.spread([])

    class FakeRun:
        def __init__(self, name, seed, jitter=1e-6, tolerance=1e-8, ip=700.0, complete=True):
            self.name, self.complete, self.jitter = name, complete, jitter
            self.case = {"case": {"name": name}, "particles": {"jitter": jitter,
                                                               "jitter_seed": seed},
                         "method": {"ppe_tolerance": tolerance}}
            self.event, self.label, self.resolution = "C4", "no protection", 32
            self.config = ("C4", "none", "", None)
            self.Ip, self.IF_wall, self.Vm = ip, 36.0, None
            self.deck_peak, self.deck_peak_smooth = 2.0 * ip, ip / 3.0

    def test_groups_only_the_seed(self):
        runs = [self.FakeRun("s1", 1, ip=690.0), self.FakeRun("s2", 2, ip=700.0),
                self.FakeRun("s3", 3, ip=710.0),
                self.FakeRun("again", 3, ip=710.0),                     # seed 3 met twice
                self.FakeRun("tight", 1, jitter=0.0, tolerance=1e-10, ip=720.0),
                self.FakeRun("plain", 1, jitter=0.0, ip=100.0),
                self.FakeRun("failed", 4, ip=0.0, complete=False)]
        header, rows = ensembles.ensembles(runs)
        by = {(r[0], r[4]): r for r in rows}
        ip = by[("C4 no protection: s1, s2, s3", "I_p [N s/m2]")]
        self.assertEqual(ip[1], 3)
        self.assertEqual(ip[5], "700")        # mean of 690, 700, 710
        self.assertEqual(ip[6], "10")         # sample standard deviation
        self.assertEqual(ip[7], "1.4")        # 10 / 700, in %
        # The other runs of the same configuration, with what differs and their distance
        # from the mean in standard deviations: (720 − 700) / 10 = 2, (100 − 700) / 10 = −60.
        tight = by[("tight (method.ppe_tolerance = 1e-10, particles.jitter = 0.0)",
                    "I_p [N s/m2]")]
        self.assertEqual(tight[5], "720")
        self.assertEqual(tight[10], "2")
        plain = [r for r in rows if r[0].startswith("plain") and r[4] == "I_p [N s/m2]"]
        self.assertEqual(plain[0][10], "-60")
        self.assertNotIn(("C4 no protection: s1, s2, s3", "V_m [m2]"), by)  # no values
        # The deck peaks have rows of their own: raw 2 I_p (mean 1400, std 20), the 50 ms
        # peak I_p / 3 (mean 233.3, printed without decimals from 100 up; std 3.333).
        raw = by[("C4 no protection: s1, s2, s3", "peak deck Fy [N/m]")]
        self.assertEqual((raw[5], raw[6]), ("1400", "20"))
        smooth = by[("C4 no protection: s1, s2, s3", "peak deck Fy, 50 ms mean [N/m]")]
        self.assertEqual((smooth[5], smooth[6]), ("233", "3.33"))
        self.assertFalse(any("failed" in r[0] for r in rows))
        self.assertIsNone(ensembles.ensembles([self.FakeRun("plain", 1, jitter=0.0)]))

    def test_a_width_is_no_difference(self):
        # output.width adds columns over a width and changes no number the report reads; a
        # run that has the key (every run since it exists: "width = 0" by default) is one
        # ensemble with runs from before it, which lack the key, whatever its value.
        old = [self.FakeRun("s1", 1, ip=690.0), self.FakeRun("s2", 2, ip=700.0)]
        new = self.FakeRun("s3", 3, ip=710.0)
        new.case["output"] = {"width": 0.3}
        self.assertEqual(ensembles.ensemble_key(new), ensembles.ensemble_key(old[0]))
        self.assertEqual(ensembles.case_differences(old[0], new), "particles.jitter_seed = 3")
        _, rows = ensembles.ensembles(old + [new])
        self.assertIn("C4 no protection: s1, s2, s3", {r[0] for r in rows})
        new.case["method"]["ppe_tolerance"] = 1e-9   # a key that does change the numbers
        self.assertNotEqual(ensembles.ensemble_key(new), ensembles.ensemble_key(old[0]))

    class FakeGreenRun:
        def __init__(self, name, seed, length=None, wall=10.0, vm=None, tolerance=1e-8,
                     site=""):
            self.name, self.complete, self.jitter, self.site = name, True, 1e-6, site
            self.protection = "solid" if length else "none"
            self.orientation = "horizontal" if length else ""
            self.length = length
            self.event, self.resolution, self.under_resolved = "C1", 32, True
            self.label = f"solid horizontal {length:.3f} m" if length else "no protection"
            self.config = (self.event, self.protection, self.orientation, self.length)
            # The geometry differs between protected and unprotected runs (body, probe);
            # the method, time and particles keys are shared.
            self.case = {"case": {"name": name},
                         "particles": {"jitter": 1e-6, "jitter_seed": seed},
                         "method": {"ppe_tolerance": tolerance},
                         "body": [{"name": "tank"}] + ([{"name": "protection"}] if length else [])}
            self.IF_wall, self.Vm = wall, vm

    def test_reductions_of_the_means_by_hand(self):
        ref = [self.FakeGreenRun(f"r{k}", k, wall=w, vm=2.0) for k, w in ((1, 10.0), (2, 12.0),
                                                                           (3, 14.0))]
        prot = [self.FakeGreenRun(f"p{k}", k, length=0.04, wall=w, vm=1.0)
                for k, w in ((1, 5.0), (2, 6.0), (3, 7.0))]
        # Another method: its ensemble is no reference of the protected one.
        other = [self.FakeGreenRun(f"t{k}", k, wall=100.0 + k, tolerance=1e-11) for k in (1, 2)]
        # A protected ensemble whose reference is missing gives no row.
        lone = [self.FakeGreenRun(f"l{k}", k, length=0.04, wall=3.0 + k, tolerance=1e-10)
                for k in (1, 2)]
        # So does one on another deck: the default deck's runs are not its reference.
        low = [self.FakeGreenRun(f"d{k}", k, length=0.075, wall=1.0 + k,
                                 site="deck_height 0.12 m") for k in (1, 2)]
        header, rows = ensembles.ensemble_reductions(ref + prot + other + lone + low)
        self.assertEqual(len(rows), 2)       # I_F and V_m of the 40 mm ensemble only
        wall = [r for r in rows if r[3].startswith("I_F")][0]
        # Means 12 (s = 2) and 6 (s = 1): R = 100 (12 − 6)/12 = 50 %. Standard error:
        # 100 hypot((1/√3)/12, 6 (2/√3)/12²) = 100 √2 / (12 √3) = 6.804; one run's spread:
        # 100 hypot(1/12, 6 · 2/144) = 100 √2 / 12 = 11.79.
        self.assertEqual(wall[1], "3 / 3")
        self.assertEqual(wall[4], "50")
        self.assertEqual(wall[5], "6.8")
        self.assertEqual(wall[6], "12")
        self.assertEqual(wall[7], 30)         # the paper's C1 solid horizontal 40 mm
        self.assertEqual(wall[8], "-2.9")     # (30 − 50) / 6.804
        self.assertTrue(wall[9].startswith("direction reproduced, magnitude not"))
        vm = [r for r in rows if r[3].startswith("V_m")][0]
        # No spread in either ensemble: R = 50 % exactly, standard error 0; the paper gives
        # no volume reduction for 40 mm.
        self.assertEqual((vm[4], vm[5], vm[7], vm[8], vm[9]), ("50", "0", None, "–", "–"))
        self.assertIsNone(ensembles.ensemble_reductions(ref + other))
        # A reduction within two standard errors of zero says no direction: means 12 and
        # 11.5 (R = 4.2 %), standard error 100 hypot((1/√3)/12, 11.5 (2/√3)/144)
        # = 100 hypot(0.0481, 0.0922) = 10.4, printed to two digits.
        near = [self.FakeGreenRun(f"n{k}", k, length=0.075, wall=w)
                for k, w in ((1, 10.5), (2, 11.5), (3, 12.5))]
        _, rows = ensembles.ensemble_reductions(ref + near)
        self.assertEqual((rows[0][4], rows[0][5], rows[0][7]), ("4.17", "10", 62))
        self.assertTrue(rows[0][9].startswith("no change distinguishable"))

    def test_flat_keys(self):
        doc = {"a": {"b": 1, "c": [1, 2]}, "probe": [{"name": "p"}, {"name": "q"}]}
        self.assertEqual(ensembles.flat(doc), {"a.b": 1, "a.c": [1, 2], "probe.0.name": "p",
                                            "probe.1.name": "q"})


class ReferenceChoice(unittest.TestCase):
    """Which unprotected run a member is compared with (references.References)."""

    class FakeRun:
        def __init__(self, event, protection, resolution, adapt=False, complete=True, site="",
                     dt=None):
            self.event, self.protection, self.resolution = event, protection, resolution
            self.site = site
            self.orientation = "vertical" if protection != "none" else ""
            self.length = 0.04 if protection != "none" else None
            self.complete = complete
            self.dt = dt
            self.case = {"time": {"courant_action": "adapt"}} if adapt else {}
            if dt is not None:
                self.case.setdefault("time", {})["step"] = dt

    def test_same_resolution_first_then_the_shown_one(self):
        none32, none85 = self.FakeRun("C1", "none", 32), self.FakeRun("C1", "none", 85)
        solids = [self.FakeRun("C1", "solid", 32) for _ in range(4)]
        grating85, grating64 = self.FakeRun("C1", "grating", 85), self.FakeRun("C1", "grating", 64)
        runs = [none85, none32, grating85, grating64] + solids
        best = {k: r for k, r in enumerate(runs)}
        refs = references.References(runs, best)
        # Four solids at 32 against one grating at 85: the figures show the 32 reference.
        self.assertIs(refs.of_event("C1"), none32)
        self.assertIs(refs.of(grating85), none85)   # its own resolution
        self.assertIs(refs.of(solids[0]), none32)
        self.assertIs(refs.of(grating64), none32)   # none at 64: the shown one
        self.assertIsNone(refs.of_event("C4"))

    def test_ties_go_to_the_finer_and_fixed_step_is_preferred(self):
        a32, a85 = self.FakeRun("C4", "none", 32), self.FakeRun("C4", "none", 85)
        adapt85 = self.FakeRun("C4", "none", 85, adapt=True)
        incomplete = self.FakeRun("C4", "none", 128, complete=False)
        p32, p85 = self.FakeRun("C4", "solid", 32), self.FakeRun("C4", "grating", 85)
        runs = [adapt85, a32, a85, incomplete, p32, p85]
        refs = references.References(runs, {k: r for k, r in enumerate(runs)})
        self.assertIs(refs.of_event("C4"), a85)    # one member each: the finer
        self.assertIs(refs.of(p85), a85)           # not the adapted one
        self.assertIs(refs.of(p32), a32)

    def test_the_step_nearest_the_papers_comes_first(self):
        # Fixed step, then the adapted run with the larger Courant limit (C <= 0.2 shortens
        # the paper's step only at an impact, C <= 0.1 nearly everywhere it is fast).
        fixed = self.FakeRun("C4", "none", 64)
        c01, c02 = self.FakeRun("C4", "none", 64, adapt=True), self.FakeRun("C4", "none", 64)
        c01.case = {"time": {"courant_action": "adapt", "courant_max": 0.1}}
        c02.case = {"time": {"courant_action": "adapt", "courant_max": 0.2}}
        self.assertEqual(sorted([c01, fixed, c02], key=references.step_rank), [fixed, c02, c01])
        refs = references.References([c01, c02], {})
        self.assertIs(refs.by_resolution[("C4", "", 64)], c02)

    def test_a_member_is_compared_with_the_reference_of_its_own_step(self):
        # h1/l0 = 64, where the paper's step is 0.1 ms (Table 3): the unprotected runs at
        # 0.1 and 0.05 ms, both adapted to C <= 0.2, and a fixed 0.05 ms one.
        ref100 = self.FakeRun("C4", "none", 64, adapt=True, dt=1e-4)
        ref050 = self.FakeRun("C4", "none", 64, adapt=True, dt=5e-5)
        fixed050 = self.FakeRun("C4", "none", 64, dt=5e-5)
        # The paper's step first, whatever the order given and though the other is fixed;
        # at one step a fixed run before an adapted one.
        self.assertEqual(sorted([fixed050, ref050, ref100], key=references.step_rank),
                         [ref100, fixed050, ref050])
        # Halving and doubling the paper's step are as far from it.
        half = self.FakeRun("C4", "none", 64, dt=5e-5)
        double = self.FakeRun("C4", "none", 64, dt=2e-4)
        self.assertEqual(references.step_rank(half), references.step_rank(double))
        plate100 = self.FakeRun("C4", "solid", 64, adapt=True, dt=1e-4)
        plate050 = self.FakeRun("C4", "solid", 64, adapt=True, dt=5e-5)
        plate025 = self.FakeRun("C4", "solid", 64, adapt=True, dt=2.5e-5)
        runs = [ref050, fixed050, ref100, plate100, plate050, plate025]
        refs = references.References(runs, {})
        self.assertIs(refs.of_event("C4"), ref100)   # the figures: the paper's step
        self.assertIs(refs.of(plate100), ref100)
        self.assertIs(refs.of(plate050), ref050)     # adapted as it was, not the fixed one
        self.assertEqual(refs.mismatch(plate050, refs.of(plate050)), "")
        # No reference at 0.025 ms: the one nearest the paper's step, and the table says so.
        self.assertIs(refs.of(plate025), ref100)
        self.assertEqual(refs.mismatch(plate025, ref100),
                         "reference at Δt [ms] = 0.1, adapted to C ≤ 0.2")
        # The member a finding is judged on: the finest, then the paper's step.
        plate100.config = plate050.config = ("C4", "solid", "vertical", 0.04)
        plate100.variant = plate050.variant = ""
        self.assertIs(references.primary_runs([plate050, plate100])[plate100.config], plate100)

    def test_a_site_variant_is_compared_with_its_own_site(self):
        # A deck 30 mm lower changes the unprotected loads by tens of percent
        # (docs/study/history.md, "The deck height"): a plate on it is compared with the
        # unprotected run on the same deck, or with none.
        deck = "deck_height 0.12 m"
        none, none_low = self.FakeRun("C4", "none", 32), self.FakeRun("C4", "none", 32, site=deck)
        solid = self.FakeRun("C4", "solid", 32)
        solid_low = self.FakeRun("C4", "solid", 32, site=deck)
        solid_other = self.FakeRun("C4", "solid", 32, site="deck_height 0.13 m")
        runs = [none_low, none, solid, solid_low, solid_other]
        refs = references.References(runs, {0: solid})
        self.assertIs(refs.of(solid), none)
        self.assertIs(refs.of(solid_low), none_low)
        self.assertIsNone(refs.of(solid_other))       # no unprotected run on its deck
        self.assertIs(refs.of_event("C4"), none)      # figures and the deck ratio: SPEC's site
        self.assertIsNone(references.References([none_low], {}).of_event("C4"))
        # On the low deck, a plate at 64 without an unprotected run at 64 is compared with
        # the low deck's run at the resolution most of its plates ran at (32), not the finer.
        none_low16 = self.FakeRun("C4", "none", 16, site=deck)
        none_low85 = self.FakeRun("C4", "none", 85, site=deck)
        low = [self.FakeRun("C4", "solid", 32, site=deck) for _ in range(2)]
        solid_low64 = self.FakeRun("C4", "solid", 64, site=deck)
        refs = references.References([none_low16, none_low, none_low85, solid_low64] + low, {})
        self.assertIs(refs.of(solid_low64), none_low)
        self.assertIs(refs.of(low[0]), none_low)


class TfSensitivity(unittest.TestCase):
    """sensitivity.tf_sensitivity: the wall reduction with I_F taken up to other ends t_f."""

    class FakeRun:
        def __init__(self, name, protection, force, variant=""):
            self.name, self.event, self.protection, self.resolution = name, "C4", protection, 32
            self.orientation = "horizontal" if protection != "none" else ""
            self.length = 0.04 if protection != "none" else None
            self.complete, self.site, self.variant, self.case = True, "", variant, {}
            self.dt = None
            self.label = f"{protection} {self.orientation}".strip()
            self.t = times(2.0)
            self.fx = [force(x) for x in self.t]

        def column(self, probe, name):
            assert (probe, name) == ("wall_a0", "Fx [N/m]")
            return self.t, self.fx

    def test_a_delayed_load_loses_its_reduction_as_t_f_grows(self):
        # Reference: 10 N/m from 0.5 s on. The plate holds the wall dry until 1.2 s, then
        # 10 N/m. By hand (steps sampled every 1 ms: half a sample, 0.005 N s/m, per edge):
        # t_f = 1.0: 5 vs 0 -> 100 %; 1.3: 8 vs 1 -> 87.5 %; 1.5: 10 vs 3 -> 70 %;
        # 1.7: 12 vs 5 -> 58.3 %. Two edges on 7 N s/m or less: within 0.2 points.
        ref = self.FakeRun("ref", "none", lambda x: 10.0 if x >= 0.5 else 0.0)
        plate = self.FakeRun("plate", "solid", lambda x: 10.0 if x >= 1.2 else 0.0)
        # A variant of the geometry (as a grating with other slats): the same reference, but
        # no finding is judged on it.
        variant = self.FakeRun("plate-other", "solid", lambda x: 10.0 if x >= 1.2 else 0.0,
                               variant="slats 45°")
        refs = references.References([ref, plate, variant], {0: plate})
        tables = sensitivity.tf_sensitivity([ref, plate, variant], refs)
        self.assertEqual([event for event, _, _ in tables], ["C4"])
        _, header, rows = tables[0]
        self.assertEqual(header[4:], ["t_f = 1 s [%]", "t_f = 1.3 s [%]", "t_f = 1.5 s [%]",
                                      "t_f = 1.7 s [%]", "paper (t_f = 1.7 s) [%]"])
        self.assertEqual(rows[0][:4], ["plate", "solid horizontal", 32, "ref"])
        for got, want in zip(rows[0][4:8], (100.0, 87.5, 70.0, 58.333)):
            self.assertAlmostEqual(got, want, delta=0.2)
        self.assertEqual(rows[0][8], 30)      # the paper's C4 solid horizontal 40 mm
        self.assertIsNone(rows[1][8])         # a variant: no paper value beside it

    def test_no_impulse_yet_in_the_reference_gives_no_reduction(self):
        ref = self.FakeRun("ref", "none", lambda x: 10.0 if x >= 1.4 else 0.0)
        plate = self.FakeRun("plate", "solid", lambda x: 0.0)
        _, _, rows = sensitivity.tf_sensitivity([ref, plate],
                                           references.References([ref, plate], {0: plate}))[0]
        self.assertEqual(rows[0][4:8], [None, None, 100.0, 100.0])


class ImpulseWindows(unittest.TestCase):
    """sensitivity.impulse_windows: C4's wall impulse and R0's volume over windows of [0, t_f]."""

    class FakeRun(TfSensitivity.FakeRun):
        def __init__(self, name, protection, force):
            super().__init__(name, protection, force)
            self.case = {"physics": {"density": 1000.0, "gravity": [0.0, -10.0]}}
            self.site_values = dict(SITE)   # b0 = 0.18 m
            self.v = [0.0018 for _ in self.t]                # a 10 mm layer over b0

        def column(self, probe, name):
            if (probe, name) == ("volume_r0", "V [m^2]"):
                return self.t, self.v
            return super().column(probe, name)

    def test_windows_reductions_and_the_quasi_static_impulse(self):
        # Reference: 10 N/m from 0.5 s on; the plate delays the load to 0.8 s. By hand, over
        # 0-0.6 / 0.6-1.0 / 1.0-1.7 s: 1, 4, 7 N s/m against 0, 2, 7 -> 100, 50, 0 %; the
        # step edges (0.005 N s/m each, sampled every 1 ms) move the first reduction by
        # half a point at most. Quasi-static: 0.5 * 1000 * 10 * 0.01^2 = 0.5 N/m for 0.7 s.
        ref = self.FakeRun("ref", "none", lambda x: 10.0 if x >= 0.5 else 0.0)
        plate = self.FakeRun("plate", "solid", lambda x: 10.0 if x >= 0.8 else 0.0)
        refs = references.References([ref, plate], {0: plate})
        tables = sensitivity.impulse_windows([ref, plate], refs)
        self.assertEqual([event for event, _, _ in tables], ["C4"])
        _, header, rows = tables[0]
        self.assertEqual(header[4:7], ["I_F on a0, 0–0.6 s [N s/m]",
                                       "I_F on a0, 0.6–1 s [N s/m]",
                                       "I_F on a0, 1–1.7 s [N s/m]"])
        self.assertEqual([r[3] for r in rows], ["–", "ref"])
        for got, want in zip(rows[0][4:7] + rows[1][4:7], (1.0, 4.0, 7.0, 0.0, 2.0, 7.0)):
            self.assertAlmostEqual(got, want, delta=0.006)           # one step edge
        self.assertEqual(rows[0][7:10], [None, None, None])          # no reduction of a ref
        for got, want in zip(rows[1][7:10], (100.0, 50.0, 0.0)):
            self.assertAlmostEqual(got, want, delta=0.5)
        for row in rows:
            for got in row[10:13]:
                self.assertAlmostEqual(got, 0.0018, places=12)       # a constant's mean
            self.assertAlmostEqual(row[13], 0.35, places=9)


class ConvergenceTable(unittest.TestCase):
    """tables.convergence: one row per resolution, from the run nearest the paper's step."""

    class FakeRun:
        def __init__(self, resolution, ip, courant_max=None, complete=True, variant=""):
            self.event, self.protection, self.resolution = "C4", "none", resolution
            self.variant = variant
            self.complete, self.Ip, self.l0, self.dt = complete, ip, 0.3 / resolution, 1e-4
            self.case = ({"time": {"courant_action": "adapt", "courant_max": courant_max}}
                         if courant_max else {})
            self.prov = {"particles": 1000, "wall_seconds": 60.0, "threads": 2,
                         "particle_steps_per_second": 1e6}

    def test_failed_fixed_step_falls_back_to_the_larger_limit(self):
        failed = self.FakeRun(64, 930.0, complete=False)
        c01, c02 = self.FakeRun(64, 714.0, 0.1), self.FakeRun(64, 720.0, 0.2)
        r32 = self.FakeRun(32, 692.0)
        header, rows, by_res = tables.convergence([failed, c01, r32, c02])
        self.assertIs(by_res[64], c02)
        row64 = next(row for row in rows if row[0] == 64)
        self.assertEqual(row64[header.index("I_p ours [N s/m2]")], 720.0)
        self.assertEqual(row64[header.index("Δt [ms]")], "0.1, adapted to C ≤ 0.2")
        row32 = next(row for row in rows if row[0] == 32)
        self.assertAlmostEqual(row32[header.index("Δt [ms]")], 0.1, places=12)  # fixed: a number
        # Of two equal runs, the one whose wall time is whole is shown.
        resumed, fresh = self.FakeRun(16, 611.0), self.FakeRun(16, 611.0)
        resumed.prov = dict(resumed.prov, command_line="greenmps run c.toml --resume")
        self.assertIs(tables.convergence([resumed, fresh, r32])[2][16], fresh)
        # The failed fixed-step run (not complete) gives no row.
        self.assertNotIn(930.0, [row[header.index("I_p ours [N s/m2]")] for row in rows])
        # A run on another deck is no row of the paper's table, even as the only one there.
        low = self.FakeRun(16, 879.0, variant="deck_height 0.12 m")
        self.assertNotIn(16, tables.convergence([low, r32, c02])[2])


class WallTime(unittest.TestCase):
    """runs.wall_time: a resumed run's wall time is the sum of its segments."""

    def test_segments_sum_and_name_their_threads(self):
        prov = {"wall_seconds": 7.0, "threads": 1, "wall_seconds_total": 1807.0,
                "segments": [{"threads": 2, "wall_seconds": 1800.0},
                             {"threads": 1, "wall_seconds": 7.0}]}
        self.assertEqual(runs.wall_time(prov), (1807.0, "1/2", "2 segments"))
        one = {"wall_seconds": 60.0, "threads": 2, "wall_seconds_total": 60.0,
               "segments": [{"threads": 2, "wall_seconds": 60.0}]}
        self.assertEqual(runs.wall_time(one), (60.0, "2", ""))

    def test_older_records_say_when_they_hold_the_last_segment_only(self):
        prov = {"wall_seconds": 6.9, "threads": 1, "command_line": "greenmps run c.toml --resume"}
        self.assertEqual(runs.wall_time(prov), (6.9, "1", "last segment only"))
        fresh = {"wall_seconds": 210.0, "threads": 1, "command_line": "greenmps run c.toml"}
        self.assertEqual(runs.wall_time(fresh), (210.0, "1", ""))


class Variants(unittest.TestCase):
    """A grating whose geometry is not the paper's (mirrored slats) is listed, not judged."""

    @staticmethod
    def member(root, name, **protection):
        folder = os.path.join(root, name)
        os.makedirs(folder)
        prot = {"type": "grating", "orientation": "horizontal", "length": 0.04,
                "thickness": 0.006, "slat_angle": 135.0, "slat_pitch": 0.006,
                "slat_thickness": 0.006 / 3.0}
        prot.update(protection)
        with open(os.path.join(folder, "provenance.json"), "w") as f:
            json.dump({"status": "completed",
                       "green_water": {"h0": 0.171, "resolution": 85.0, "protection": prot}}, f)
        return runs.Run(folder, KNOWN)

    def test_mirrored_slats_are_a_variant(self):
        with tempfile.TemporaryDirectory() as root:
            paper = self.member(root, "c1-grating-horizontal-040")
            mirrored = self.member(root, "mirrored", slat_angle=45.0)
            finer = self.member(root, "pitch", slat_pitch=0.008)
            self.assertEqual(paper.variant, "")
            self.assertEqual(paper.label, "grating horizontal 0.040 m")
            self.assertEqual(mirrored.label, "grating horizontal 0.040 m, slats 45°")
            self.assertIn("slat pitch 8 mm", finer.variant)
            # The same configuration (event, type, orientation, length) ...
            self.assertEqual(paper.config, mirrored.config)
            # ... but only the paper's geometry is the member a finding is judged on,
            best = references.primary_runs([mirrored, paper, finer])
            self.assertIs(best[paper.config], paper)
            # and a variant alone leaves the configuration without one.
            self.assertEqual(references.primary_runs([mirrored]), {})

    def test_the_paper_sense_of_the_slats_depends_on_the_orientation(self):
        # The binary's defaults (FACTS): 135 horizontal, 45 vertical. A provenance file
        # without the key is of a build whose every grating had 45.
        with tempfile.TemporaryDirectory() as root:
            vertical = self.member(root, "v45", orientation="vertical", slat_angle=45.0)
            vertical_mirrored = self.member(root, "v135", orientation="vertical", slat_angle=135.0)
            self.assertEqual(vertical.variant, "")
            self.assertEqual(vertical_mirrored.variant, "slats 135°")
            old = self.member(root, "old", slat_angle=45.0)
            self.assertEqual(old.variant, "slats 45°")
        angles = KNOWN.slat_angle
        horizontal = {"type": "grating", "orientation": "horizontal"}
        self.assertEqual(runs.geometry_variant(horizontal, angles), "slats 45°")
        self.assertEqual(runs.geometry_variant({"type": "grating", "orientation": "vertical"},
                                               angles), "")
        # The default is the binary's, not the report's: other facts, another variant.
        self.assertEqual(runs.geometry_variant(horizontal, dict(angles, horizontal=45.0)), "")

    def test_a_horizontal_protection_above_the_deck_level_is_a_variant(self):
        # level = "above" (bottom face at deck level) against the default "below"; a
        # provenance file without the key is of a build whose every plate was below.
        with tempfile.TemporaryDirectory() as root:
            below = self.member(root, "below", type="solid", level="below")
            above = self.member(root, "above", type="solid", level="above")
            old = self.member(root, "old", type="solid")
            grating = self.member(root, "grating-above", level="above")
            self.assertEqual((below.variant, old.variant), ("", ""))
            self.assertEqual(above.label, "solid horizontal 0.040 m, above the deck level")
            self.assertEqual(grating.variant, "above the deck level")
            self.assertEqual(above.config, below.config)
            self.assertIs(references.primary_runs([below, above])[below.config], below)

    def test_a_site_other_than_specs_is_a_variant(self):
        with tempfile.TemporaryDirectory() as root:
            def run(name, **green_water):
                folder = os.path.join(root, name)
                os.makedirs(folder)
                gw = {"h0": 0.3, "resolution": 32.0,
                      "protection": {"type": "solid", "orientation": "vertical", "length": 0.04}}
                gw.update(green_water)
                with open(os.path.join(folder, "provenance.json"), "w") as f:
                    json.dump({"status": "completed", "green_water": gw}, f)
                return runs.Run(folder, KNOWN)
            spec = run("spec", deck_height=0.15, c0_height=0.01)   # the defaults, spelled out
            low = run("low", deck_height=0.12)
            both = run("both", deck_height=0.12, c0_height=0.005)
            self.assertEqual((spec.site, spec.variant), ("", ""))
            self.assertEqual(low.site, "deck_height 0.12 m")
            self.assertEqual(low.label, "solid vertical 0.040 m, deck_height 0.12 m")
            self.assertEqual(both.site, "c0_height 0.005 m, deck_height 0.12 m")
            best = references.primary_runs([low, spec, both])
            self.assertEqual(list(best.values()), [spec])   # a finding is judged on SPEC's site


class SiteSensitivity(unittest.TestCase):
    """sensitivity.site_sensitivity: runs that differ in one site key alone, as lines."""

    class FakeRun:
        def __init__(self, name, deck=0.15, event="C4", resolution=32, dt=2e-4, jitter=0.0,
                     geometry="", c0=0.01, ip=700.0, complete=True, built=None):
            self.name, self.event, self.resolution, self.dt = name, event, resolution, dt
            self.complete, self.jitter, self.geometry = complete, jitter, geometry
            self.l0 = 0.12 / resolution
            self.protection, self.orientation, self.length = "none", "", None
            self.config = (event, "none", "", None)
            self.config_label = "no protection"
            self.case = {"time": {"step": dt}}
            self.site_values = dict(SITE, deck_height=deck, c0_height=c0)
            # As provenance.json (or, for a record from before it, `greenmps facts`) gives it.
            self.as_built = {"deck_height": deck if built is None else built}
            self.Ip, self.IF_wall, self.deck_peak_smooth, self.Vm = ip, 40.0, 200.0, 0.01

    def test_lines_of_one_key(self):
        # At h1/l0 = 32 the deck of 0.13 m is built at 0.13125 m (the nearest lattice line).
        a, b, c = (self.FakeRun("a", 0.15, ip=700.0), self.FakeRun("b", 0.12, ip=960.0),
                   self.FakeRun("c", 0.13, ip=850.0, built=0.13125))
        lonely = self.FakeRun("lonely", 0.12, resolution=16)      # one deck at 16: no line
        other_step = self.FakeRun("step", 0.14, dt=1e-4)          # another step: no line
        seeded = self.FakeRun("seeded", 0.14, jitter=1e-6)        # an ensemble member
        slats = self.FakeRun("slats", 0.14, geometry="slats 45°")  # a grating variant
        failed = self.FakeRun("failed", 0.14, complete=False)
        result = sensitivity.site_sensitivity([a, b, c, lonely, other_step, seeded, slats,
                                               failed], SITE)
        self.assertEqual(len(result), 1)
        key, lines = result[0]
        self.assertEqual(key, "deck_height")
        self.assertEqual(len(lines), 1)
        label, by = lines[0]
        self.assertEqual(label, "C4 no protection, h1/l0 = 32")
        self.assertEqual(list(by.items()), [(0.12, b), (0.13, c), (0.15, a)])
        header, rows = sensitivity.site_rows(key, lines)
        self.assertEqual(header[:3], ["line", "deck_height [m]", "as built [m]"])
        self.assertEqual([r[2] for r in rows], ["0.12", "0.13125", "0.15"])
        self.assertEqual([r[3] for r in rows], [960.0, 850.0, 700.0])
        self.assertEqual(rows[0][-2:], [916, "b"])      # the paper's Table 3 at h1/l0 = 32
        b.as_built = {}                   # a record without its case.toml: none to give
        self.assertEqual(sensitivity.site_rows(key, lines)[1][0][2], "–")

    def test_a_second_key_splits_the_lines(self):
        # c0 moved on one of the low decks: that run is on a line of its own for the deck
        # (another c0) and pairs with the run at the same deck for c0.
        runs = [self.FakeRun("a", 0.15), self.FakeRun("b", 0.12),
                self.FakeRun("b-c0", 0.12, c0=0.005)]
        result = dict(sensitivity.site_sensitivity(runs, SITE))
        self.assertEqual(sorted(result), ["c0_height", "deck_height"])
        self.assertEqual([list(by) for _, by in result["deck_height"]], [[0.12, 0.15]])
        self.assertEqual([list(by) for _, by in result["c0_height"]], [[0.005, 0.01]])
        self.assertEqual(sensitivity.site_sensitivity([self.FakeRun("a"), self.FakeRun("b")],
                                                      SITE), [])

    def test_lines_of_one_configuration_at_two_steps_are_told_apart(self):
        runs = [self.FakeRun("fixed-150"), self.FakeRun("fixed-120", 0.12),
                self.FakeRun("adapt-150", dt=1e-4), self.FakeRun("adapt-120", 0.12, dt=1e-4)]
        for r in runs[2:]:
            r.case = {"time": {"step": 1e-4, "courant_action": "adapt", "courant_max": 0.2}}
        (key, lines), = sensitivity.site_sensitivity(runs, SITE)
        self.assertEqual([label for label, _ in lines],
                         ["C4 no protection, h1/l0 = 32",
                          "C4 no protection, h1/l0 = 32 (Δt [ms]: 0.1, adapted to C ≤ 0.2)"])
        self.assertEqual([sorted(r.name for r in by.values()) for _, by in lines],
                         [["fixed-120", "fixed-150"], ["adapt-120", "adapt-150"]])


class StepSensitivity(unittest.TestCase):
    """sensitivity.step_sensitivity and step_rows: runs that differ in time.step alone."""

    class FakeRun:
        def __init__(self, name, dt, protection="none", adapt=True, jitter=0.0, wall=40.0,
                     steps=None):
            self.name, self.event, self.resolution, self.dt, self.end = name, "C4", 64, dt, 2.0
            self.complete, self.jitter, self.geometry, self.site = True, jitter, "", ""
            self.protection = protection
            self.orientation = "horizontal" if protection != "none" else ""
            self.length = 0.04 if protection != "none" else None
            self.config = ("C4", protection, self.orientation, self.length)
            self.config_label = ("no protection" if protection == "none"
                                 else "solid horizontal 0.040 m")
            self.case = {"time": {"step": dt, "courant_action": "adapt" if adapt else "warn",
                                  "courant_max": 0.2}}
            self.site_values = dict(SITE)
            self.Ip, self.IF_wall, self.Vm = 700.0, wall, 0.01
            self.prov = {"steps": steps if steps is not None else round(2.0 / dt)}

    def test_lines_rows_and_reductions_at_each_step(self):
        ref100 = self.FakeRun("ref100", 1e-4, wall=40.0, steps=20147)
        ref050 = self.FakeRun("ref050", 5e-5, wall=36.0)
        plate100 = self.FakeRun("plate100", 1e-4, "solid", wall=38.0)
        plate050 = self.FakeRun("plate050", 5e-5, "solid", wall=35.28)
        fixed = self.FakeRun("fixed", 5e-5, adapt=False)       # another Courant setting: alone
        seeded = self.FakeRun("seeded", 2.5e-5, jitter=1e-6)   # an ensemble member: no point
        runs = [ref100, ref050, plate100, plate050, fixed, seeded]
        lines = sensitivity.step_sensitivity(runs)
        self.assertEqual([label for label, _ in lines],
                         ["C4 no protection, h1/l0 = 64, shortened where C > 0.2",
                          "C4 solid horizontal 0.040 m, h1/l0 = 64, shortened where C > 0.2"])
        self.assertEqual([list(by) for _, by in lines], [[1e-4, 5e-5], [1e-4, 5e-5]])
        header, rows = sensitivity.step_rows(lines, references.References(runs, {}))
        self.assertEqual(header[1:3], ["Δt [ms]", "steps (end/Δt)"])
        self.assertEqual(rows[0][2], "20147 (20000)")           # 147 steps added by the limit
        # By hand: (40 - 38)/40 = 5 %; (36 - 35.28)/36 = 2 %, each against its own step.
        self.assertEqual([r[-2:] for r in rows[2:]],
                         [["ref100", "plate100"], ["ref050", "plate050"]])
        for row, want in zip(rows[2:], (5.0, 2.0)):
            self.assertAlmostEqual(row[-3], want, places=9)   # float rounding only
        self.assertIsNone(rows[0][-3])                           # no reduction of a reference
        self.assertEqual(sensitivity.step_sensitivity([ref100, plate100, fixed]), [])



class EndedBeforeTf(unittest.TestCase):
    """A complete run whose time.end is before its event's t_f (a shortened test run): its
    I_F covers only its own run, and the derived table and report say so."""

    @staticmethod
    def member(root, name, end):
        folder = os.path.join(root, name)
        os.makedirs(os.path.join(folder, "series"))
        with open(os.path.join(folder, "case.toml"), "w") as f:
            f.write(f"[time]\nstep = 2e-4\nend = {end}\n")
        with open(os.path.join(folder, "provenance.json"), "w") as f:
            json.dump({"status": "completed", "green_water": {"h0": 0.3, "resolution": 32.0}}, f)
        with open(os.path.join(folder, "series", "wall_a0.csv"), "w") as f:
            f.write("time [s],Fx [N/m]\n")
            for t in times(end):
                f.write(f"{t},10.0\n")   # 10 N/m throughout: I_F = 10 × min(end, t_f)
        return runs.Run(folder, KNOWN)

    def test_a_short_run_is_named_and_its_impulse_is_its_own(self):
        with tempfile.TemporaryDirectory() as root:
            short = self.member(root, "short", 0.2)
            whole = self.member(root, "whole", 2.0)
            self.assertTrue(short.ended_early)
            self.assertFalse(whole.ended_early)
            # Trapezoids of a constant are exact: 10 × 0.2 and 10 × 1.7 (t_f of C4).
            self.assertAlmostEqual(short.IF_wall, 2.0, delta=1e-9)
            self.assertAlmostEqual(whole.IF_wall, 17.0, delta=1e-9)
            header, rows = tables.derived_rows([short, whole], references.References([], {}))
            note = {row[0]: row[header.index("note")] for row in rows}
            self.assertIn("ended at 0.2 s, before t_f = 1.7 s: I_F and V_m cover 0–0.2 s",
                          note["short"])
            self.assertNotIn("ended at", note["whole"])


class Folders(unittest.TestCase):
    """runs.collect: run and study folders, the binary asked once for what provenance.json
    does not hold, and the study members the report refuses."""

    @staticmethod
    def folder(root, name, green_water=None, status="completed",
               case="[particles]\nspacing = 0.0075\n"):
        folder = os.path.join(root, name)
        os.makedirs(folder)
        prov = {"status": status}
        if green_water is not None:
            prov["green_water"] = green_water
        with open(os.path.join(folder, "provenance.json"), "w") as f:
            json.dump(prov, f)
        if case is not None:
            with open(os.path.join(folder, "case.toml"), "w") as f:
                f.write(case)
        return folder

    def test_the_binary_is_asked_once_for_the_decks_provenance_lacks(self):
        with tempfile.TemporaryDirectory() as root:
            gw = {"h0": 0.3, "resolution": 16.0, "deck_height": 0.125}
            old = self.folder(root, "old", gw)                      # before as_built was kept
            new = self.folder(root, "new", dict(gw, as_built={"deck_height": 0.1305}))
            bare = self.folder(root, "bare", gw, case=None)         # a record without case.toml
            failed = self.folder(root, "failed", gw, status="failed")
            asked = []

            def provide(folders):
                asked.append(list(folders))
                return Facts(dict(FACTS, runs={old: {"as_built": {"deck_height": 0.1275}}}))

            got, studies, known = runs.collect([old, new, bare, failed, old], provide)
            self.assertEqual(asked, [[old]])
            self.assertEqual([r.name for r in got], ["old", "new", "bare", "failed"])
            # The binary's deck where provenance.json has none; a recorded one as recorded.
            self.assertEqual([runs.deck_built(r) for r in got], [0.1275, 0.1305, None, None])
            self.assertEqual(got[0].site, "deck_height 0.125 m")
            self.assertEqual((studies, known.site_defaults), ([], SITE))
            with self.assertRaises(ReportError) as err:
                runs.collect([os.path.join(root, "old", "series")], provide)
            self.assertIn("neither a run folder", str(err.exception))

    def study(self, root, members, base="/nonexistent/base.toml"):
        folder = os.path.join(root, "study")
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, "study.json"), "w") as f:
            json.dump({"study": "s", "base": base, "members": [
                {"name": name, "folder": name, "overrides": overrides}
                for name, overrides in members]}, f)
        return folder

    def test_a_study_member_without_green_water_is_refused(self):
        with tempfile.TemporaryDirectory() as root:
            study = self.study(root, [("c4-none", ["green_water.h0=0.3"]),
                                      ("c1-none", ["green_water.h0=0.171"]),
                                      ("c1-solid", ["green_water.h0=0.171"])])
            self.folder(study, "c4-none", {"h0": 0.3, "resolution": 32.0})
            self.folder(study, "c1-none")           # provenance.json without green_water
            with self.assertRaises(ReportError) as err:
                runs.collect([study], facts.fixed(FACTS))
            self.assertIn("(c1-none): written by an older greenmps", str(err.exception))
            # A member not run is listed as such; what it would be is not guessed from its
            # overrides (the binary alone applies them).
            os.remove(os.path.join(study, "c1-none", "provenance.json"))
            got, studies, _ = runs.collect([study], facts.fixed(FACTS))
            self.assertEqual([(r.name, r.status, r.event) for r in got],
                             [("c4-none", "completed", "C4"), ("c1-none", "not run", "?"),
                              ("c1-solid", "not run", "?")])
            self.assertEqual([s["study"] for s in studies], ["s"])

    def test_a_study_of_other_cases_is_read(self):
        with tempfile.TemporaryDirectory() as root:
            base = os.path.join(root, "dam-break.toml")
            with open(base, "w") as f:
                f.write("[case]\nname = \"dam-break\"\n")
            study = self.study(root, [("fine", ["particles.spacing=0.005"])], base)
            self.folder(study, "fine")              # no [green_water]: none in provenance
            got, _, _ = runs.collect([study], facts.fixed(FACTS))
            self.assertEqual([(r.name, r.complete, r.event) for r in got],
                             [("fine", False, "?")])


class BinaryFacts(unittest.TestCase):
    """facts.from_binary: one `greenmps facts FOLDER...`, its failures named."""

    @staticmethod
    def stand_in(root, body):
        path = os.path.join(root, "greenmps")
        with open(path, "w") as f:
            f.write("#!/bin/sh\n" + body)
        os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
        return path

    def test_the_facts_are_read_and_failures_name_the_binary(self):
        with tempfile.TemporaryDirectory() as root:
            def error(binary):
                with self.assertRaises(ReportError) as err:
                    facts.from_binary(binary)(["a"])
                return str(err.exception)

            missing = os.path.join(root, "none", "greenmps")
            self.assertIn(f"cannot run the greenmps binary {missing}", error(missing))
            self.assertIn("--greenmps", error(missing))
            failing = self.stand_in(root, "echo 'greenmps: unknown command' >&2; exit 2\n")
            self.assertIn(f"`{failing} facts` failed (exit 2): greenmps: unknown command",
                          error(failing))
            self.stand_in(root, "echo hello\n")
            self.assertIn("printed no JSON object", error(failing))
            self.stand_in(root, "echo '{\"runs\": {}}'\n")
            self.assertIn("green_water_defaults", error(failing))
            args = os.path.join(root, "args")
            self.stand_in(root, f"echo \"$@\" > {args}\ncat <<'EOF'\n{json.dumps(FACTS)}\nEOF\n")
            known = facts.from_binary(failing)(["run a", "run-b"])
            self.assertEqual((known.site_defaults, known.slat_angle),
                             (SITE, FACTS["slat_angle"]))
            with open(args) as f:
                self.assertEqual(f.read(), "facts run a run-b\n")

    @unittest.skipUnless(GREENMPS, "no greenmps binary given (test_report.py GREENMPS)")
    def test_the_binary_prints_the_facts_the_report_reads(self):
        # A deck-height record from before provenance.json kept the deck as built: at
        # h1/l0 = 16 the deck of 0.125 m is built on the lattice line at 0.1275 m
        # (GreenWater.TheDeckIsBuiltOnTheNearestLatticeLine checks the builder).
        record = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs",
                              "study", "deck-height-records", "res016-deck125")
        known = facts.from_binary(GREENMPS)([record])
        self.assertEqual(known.site_defaults, SITE)
        self.assertEqual(known.slat_angle, FACTS["slat_angle"])
        self.assertAlmostEqual(known.as_built(record)["deck_height"], 0.1275, delta=1e-12)


if __name__ == "__main__":
    unittest.main()
