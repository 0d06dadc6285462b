"""Benchmark: the N = 6 Model III harmonic balance sweep over omega_bar in [0.5, 1.5].

Prints, from one run on this machine (best of --repeat):
  * the default sweep (pseudo-arclength, analytic Jacobian, Hill stability evaluated where
    it can change), against the target of 0.2 s (issue 21; 0.4 s before, issue 10), against
    the 0.39 s measured when issue 21 was filed, and as a ratio to the same sweep with Hill's
    exponents at every point (the stability of an earlier release);
  * the sweep without stability;
  * a baseline that solves the same residual at the same omega_bar points with
    scipy.optimize.fsolve (finite-difference Jacobian), each started from the previous
    point's solution, and the speed-up over it;
  * the paper's quoted 20 min for an HBM sweep.
Run: .venv/bin/python benchmarks/bench_hbm.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

from scipy.optimize import fsolve

import driveline as dl
from driveline import hbm

#: the target of the default sweep [s] (issue 21), and the time measured when the issue was filed [s]
TARGET, FILED = 0.2, 0.39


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
    sys_ = dl.Driveline(dl.DrivelineParams.paper())
    hbm.sweep(sys_, (0.5, 0.55), harmonics=6)  # load the compiled kernels
    t_default, sw = best_of(lambda: hbm.sweep(sys_, (0.5, 1.5), harmonics=6), args.repeat)
    t_every, every = best_of(lambda: hbm.sweep(sys_, (0.5, 1.5), harmonics=6, stability="every"), args.repeat)
    t_plain, plain = best_of(lambda: hbm.sweep(sys_, (0.5, 1.5), harmonics=6, stability=False), args.repeat)
    assert sw.success and every.success and plain.success, (sw.message, every.message)
    assert [q.stable for q in sw.points] == [q.stable for q in every.points]
    ws = [q.omega_bar for q in plain.points]
    hb = plain.points[0].hb

    def baseline():
        z = plain.points[0].coefficients.ravel() / hb.scale
        fails = 0
        for w in ws:
            f = hb.scaled(omega_bar=w)
            z, info, ier, _ = fsolve(lambda u, f=f: f(u, 1.0, False)[0], z, xtol=1e-12, full_output=True)
            fails += ier != 1
        return fails

    t_base, fails = best_of(baseline, 1)
    n = len(ws)
    print(f"points on the sweep: {n}; Hill evaluations: {sw.settings['hill_evaluations']} of {n}")
    print(f"default sweep (stability where it can change): {t_default:8.3f} s   target <= {TARGET:g} s: "
          f"{'met' if t_default <= TARGET else 'missed'} (ratio {t_default / TARGET:.2f}); "
          f"{t_default / FILED:.2f} x the {FILED:g} s of issue 21")
    print(f"the same with Hill at every point:             {t_every:8.3f} s   default / this = "
          f"{t_default / t_every:.2f}")
    print(f"without stability:                             {t_plain:8.3f} s   ({1e3 * t_plain / n:.2f} ms/point)")
    print(f"baseline fsolve + finite-difference Jacobian:  {t_base:8.3f} s   ({fails} of {n} points not converged)")
    print(f"speed-up over the baseline (no stability):     {t_base / t_plain:8.1f} x")
    print(f"paper's HBM sweep, 20 min:                     {1200 / t_default:8.0f} x our time")


if __name__ == "__main__":
    main()
