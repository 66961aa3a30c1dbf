"""The derived quantities of a green-water run (SPEC §4), as plain functions of time series.

Every function takes lists of floats (time t [s] increasing, values y) and returns floats, so
the arithmetic is tested against hand-computed series (tests/python/test_report.py) without
running anything. Integrals are trapezoidal over the output samples (1 ms by default).
"""
import math

# Paper §6.3: the instant t_f "just after the impact on the protected wall" up to which force
# impulses and the mean embarked volume are taken.
T_F = {"C1": 1.3, "C4": 1.7}
# Events by reservoir depth h0 (SPEC §3).
EVENTS = {0.171: "C1", 0.3: "C4"}

SMOOTH_WINDOW = 0.050     # s: moving average for finding the first pressure peak's end
PEAK_START_FRACTION = 0.05  # the peak begins when the smoothed pressure first exceeds 5 % of its max
PEAK_END_FRACTION = 0.02    # ... and ends when it first falls back below 2 % of its max
ONSET_FRACTION = 0.01       # shipping begins when V first exceeds 1 % of its max


def event_of(h0):
    for value, name in EVENTS.items():
        if abs(h0 - value) < 1e-9:
            return name
    return f"h0={h0:g}"


def trapezoid(t, y, t_from=None, t_to=None):
    """∫ y dt over [t_from, t_to] (default: the whole series), linear between samples."""
    if len(t) != len(y):
        raise ValueError("t and y differ in length")
    if len(t) < 2:
        return 0.0
    a = t[0] if t_from is None else max(t_from, t[0])
    b = t[-1] if t_to is None else min(t_to, t[-1])
    if b <= a:
        return 0.0
    total = 0.0
    for k in range(1, len(t)):
        lo, hi = max(t[k - 1], a), min(t[k], b)
        if hi <= lo:
            continue
        dt = t[k] - t[k - 1]
        y_lo = y[k - 1] + (y[k] - y[k - 1]) * (lo - t[k - 1]) / dt
        y_hi = y[k - 1] + (y[k] - y[k - 1]) * (hi - t[k - 1]) / dt
        total += 0.5 * (y_lo + y_hi) * (hi - lo)
    return total


def moving_average(t, y, window):
    """Centred moving average over `window` seconds (samples within ±window/2)."""
    out = []
    lo = hi = 0
    acc = 0.0
    n = len(t)
    for k in range(n):
        while hi < n and t[hi] <= t[k] + 0.5 * window + 1e-12:
            acc += y[hi]
            hi += 1
        while t[lo] < t[k] - 0.5 * window - 1e-12:
            acc -= y[lo]
            lo += 1
        out.append(acc / (hi - lo))
    return out


def first_peak_end(t, p):
    """t_p: the end of the first pressure peak at c0 (paper §5: I_p integrates the first peak).

    The series is smoothed over SMOOTH_WINDOW (MPS pressures are noisy sample to sample); the
    peak starts when the smoothed pressure first exceeds PEAK_START_FRACTION of its maximum
    and t_p is the first later time it falls below PEAK_END_FRACTION of that maximum: the end
    of the first wet period at c0, the impact and the quasi-static pressure of the water that
    stays against a0 after it. The paper's I_p (804 ... 1010 N s/m², Table 3) is of that
    size: the impact spike alone integrates to under 10 % of it (≈ 70 N s/m² in our C4 at
    h1/l0 = 32), so the 50 ms window deliberately bridges the few-ms dry gap that follows the
    spike. None when the pressure never rises (c0 stays dry); the series' end when it never
    falls back.
    """
    if len(t) < 2:
        return None
    s = moving_average(t, p, SMOOTH_WINDOW)
    top = max(s)
    if top <= 0.0:
        return None
    start = next(k for k, v in enumerate(s) if v > PEAK_START_FRACTION * top)
    for k in range(start, len(s)):
        if s[k] < PEAK_END_FRACTION * top:
            return t[k]
    return t[-1]


def smoothed_peak(t, y, window=SMOOTH_WINDOW):
    """max of the moving average of y over `window`: the size of a force, not of its noisiest
    sample. A raw MPS force peak is one sample of an impact spike: over five C4 runs at
    h1/l0 = 32 that differ only in a 1e-6 l0 displacement of the start, the raw peak of the
    deck force spread by 19 % (sample standard deviation over the mean), the peak of its 50 ms
    mean by 1.5 % (studies/ensemble.toml, docs/study/ensemble/). None for an empty series."""
    if not t:
        return None
    return max(moving_average(t, y, window))


def deck_peaks(t, fy, window=SMOOTH_WINDOW):
    """(raw peak, time of it, peak of the `window` mean) of the load pushing the deck down,
    -Fy on deck_b0 [N/m]: what the paper's balance under the deck measures (Fig. 3c-d). An
    upward sample (suction, Fy > 0) is not a deck load, however large. The one definition of
    "peak deck force" that the report and tests/validation/green_water.py share.
    (None, None, None) for an empty series."""
    if not t:
        return None, None, None
    down = [-v for v in fy]
    k = max(range(len(down)), key=lambda i: down[i])
    return down[k], t[k], smoothed_peak(t, down, window)


def pressure_impulse(t, p):
    """(I_p [N s/m²], t_p [s]): ∫_0^{t_p} P dt at c0; (0, None) when c0 stays dry."""
    tp = first_peak_end(t, p)
    if tp is None:
        return 0.0, None
    return trapezoid(t, p, 0.0, tp), tp


def shipping_onset(t, v):
    """t_0: the first time the embarked volume exceeds ONSET_FRACTION of its maximum."""
    top = max(v) if v else 0.0
    if top <= 0.0:
        return None
    return next(tk for tk, vk in zip(t, v) if vk > ONSET_FRACTION * top)


def mean_embarked_volume(t, v, t_f):
    """(V_m [m²], t_0): (1 / (t_f − t_0)) ∫_{t_0}^{t_f} V dt; (0, None) when nothing ships."""
    t0 = shipping_onset(t, v)
    if t0 is None or t0 >= t_f:
        return 0.0, t0
    return trapezoid(t, v, t0, t_f) / (t_f - t0), t0


def force_impulse(t, f, t_f):
    """I_F = ∫_0^{t_f} F dt [N s/m] of one force component."""
    return trapezoid(t, f, 0.0, t_f)


def reduction(ref, value):
    """Signed reduction against the unprotected reference, in %: (|ref| − |value|) / |ref| × 100.

    SPEC §4 defines the reduction as |ref − value| / |ref| × 100 %, which is the same for a
    smaller load of the same sign; the sign is kept here so that a protection that increases
    the load reads negative instead of as a "reduction". None when the reference is zero.
    """
    if ref is None or value is None or ref == 0.0:
        return None
    return (abs(ref) - abs(value)) / abs(ref) * 100.0


def magnitude(x, y):
    return math.hypot(x, y)


def spread(values):
    """(mean, sample standard deviation, min, max) of an ensemble's values; the deviation is
    None for fewer than two members (one run says nothing about the run-to-run spread)."""
    if not values:
        raise ValueError("an empty ensemble")
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else None
    return mean, sd, min(values), max(values)
