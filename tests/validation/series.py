"""Reading greenmps series CSV files (first column "time [s]", then "name [unit]")."""
import csv


def read_series(path):
    """Returns (header list, list of column lists of floats)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = [[float(r[k]) for r in rows[1:]] for k in range(len(header))]
    return header, cols


def interpolate(ts, ys, t):
    """Linear interpolation of the series (ts, ys) at time t (ts increasing)."""
    if t <= ts[0]:
        return ys[0]
    for k in range(1, len(ts)):
        if ts[k] >= t:
            w = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
            return ys[k - 1] + w * (ys[k] - ys[k - 1])
    return ys[-1]
