#!/usr/bin/python3
"""Stoker's (1957) dam break on a wet bed: the classical shallow-water Riemann solution.

Upstream depth h0 at rest, downstream depth h1 at rest, gate removed at t = 0. The solution is
a rarefaction travelling upstream, a plateau (h_m, u_m) and a bore travelling downstream at
speed U. With c = sqrt(g h):

  bore (mass and momentum across a moving hydraulic jump into still water of depth h1):
      h_m / h1 = (sqrt(1 + 8 F^2) - 1) / 2,   F = U / sqrt(g h1)
      u_m      = U (1 - h1 / h_m)
  rarefaction (Riemann invariant u + 2c constant from the still reservoir):
      u_m + 2 sqrt(g h_m) = 2 sqrt(g h0)

One equation in U, solved by bisection. Usage: python3 tools/stoker.py [h0 h1 [x_gate x...]]
prints U, h_m, u_m, F, and the bore's arrival time at each gauge x.
"""
import math
import sys

G = 9.81


def stoker(h0, h1, g=G):
    def residual(U):
        F = U / math.sqrt(g * h1)
        hm = h1 * (math.sqrt(1 + 8 * F * F) - 1) / 2
        um = U * (1 - h1 / hm)
        return um + 2 * math.sqrt(g * hm) - 2 * math.sqrt(g * h0), hm, um

    lo, hi = math.sqrt(g * h1) * (1 + 1e-12), 10 * math.sqrt(g * h0)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if residual(mid)[0] > 0:  # u_m + 2 c_m too large: the bore is too fast
            hi = mid
        else:
            lo = mid
    U = 0.5 * (lo + hi)
    _, hm, um = residual(U)
    return U, hm, um, U / math.sqrt(g * h1)


if __name__ == "__main__":
    a = [float(v) for v in sys.argv[1:]]
    h0, h1 = (a[0], a[1]) if len(a) >= 2 else (0.171, 0.12)
    xg = a[2] if len(a) >= 3 else 2.0
    xs = a[3:] if len(a) > 3 else [2.5, 3.0, 3.5]
    U, hm, um, F = stoker(h0, h1)
    print(f"h0 = {h0} m, h1 = {h1} m: U = {U:.4f} m/s, h_m = {hm:.4f} m, u_m = {um:.4f} m/s, "
          f"Froude U/sqrt(g h1) = {F:.3f}, bore height h_m - h1 = {hm - h1:.4f} m")
    for x in xs:
        print(f"  bore at x = {x} m: t = {(x - xg) / U:.3f} s")
