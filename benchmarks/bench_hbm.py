"""Benchmark: the N = 6 Model III harmonic balance sweep over omega_bar in [0.5, 1.5].

Prints, from one run on this machine:
  * our pseudo-arclength sweep (analytic Jacobian), without and with Hill stability;
  * a baseline that solves the same residual at the same omega_bar points with
    scipy.optimize.fsolve (finite-difference Jacobian), each started from the
    previous point's solution;
  * the ratios, and the paper's quoted 20 min for an HBM sweep.

Targets (issue 3): the sweep in <= 0.5 s on one core, >= 10x faster than the baseline.
Run: .venv/bin/python benchmarks/bench_hbm.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import fsolve

import driveline as dl
from driveline import hbm


def best_of(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timing repetitions (best is kept)")
    args = ap.parse_args()
    p = dl.DrivelineParams.paper()
    sys_ = dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    t_sweep, sw = best_of(lambda: hbm.sweep(sys_, (0.5, 1.5), harmonics=6, stability=False), args.repeat)
    t_stab, _ = best_of(lambda: hbm.sweep(sys_, (0.5, 1.5), harmonics=6, stability=True), args.repeat)
    assert sw.success, sw.message
    ws = [q.omega_bar for q in sw.points]
    hb = sw.points[0].hb

    def baseline():
        z = sw.points[0].coefficients.ravel() / hb.scale
        fails = 0
        for w in ws:
            f = hb.scaled(omega_bar=w)
            z, info, ier, _ = fsolve(lambda u: f(u, 1.0)[0], z, xtol=1e-12, full_output=True)
            fails += ier != 1
        return fails

    t_base, fails = best_of(baseline, 1)
    n = len(ws)
    print(f"points on the sweep: {n}")
    print(f"our sweep (arclength, analytic Jacobian):      {t_sweep:8.3f} s   ({1e3 * t_sweep / n:.2f} ms/point)")
    print(f"our sweep with Hill stability at every point:  {t_stab:8.3f} s")
    print(f"baseline fsolve + finite-difference Jacobian:  {t_base:8.3f} s   ({fails} of {n} points not converged)")
    print(f"speed-up over the baseline:                    {t_base / t_sweep:8.1f} x   (target >= 10 x)")
    print(f"paper's HBM sweep, 20 min:                     {1200 / t_sweep:8.0f} x our time")
    print(f"target <= 0.5 s for the sweep:                 {'met' if t_sweep <= 0.5 else 'missed'} "
          f"(ratio {t_sweep / 0.5:.2f})")


if __name__ == "__main__":
    main()
