"""Benchmark: harmonic balance without smoothing, and the exact branch continued.

Prints, from one run on this machine (ratios measured in the same run):
  * one point (omega_bar = 1, N = 12, started from the exact orbit's truncated series): the analytical
    HBM (the exact projection of the unsmoothed law) against the sampled AFT of the same law at the
    fewest samples (a power of two) whose solution agrees with the analytical one to 1e-6 of the
    coefficients' size: the time of equal accuracy;
  * one default sweep over [0.5, 1.5] at N = 8: the analytical HBM of the unsmoothed law against the
    sampled AFT of the paper's Model III (eps2 = 1e-5 mm), the sweep the paper's procedure needs;
  * the exact branch continued over [0.5, 1.5] (every fold and grazing located) against the point-by-point
    exact sweep up the 101 frequencies of Fig. 8 (which cannot pass a fold).

Run: .venv/bin/python benchmarks/bench_unsmoothed.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import driveline as dl
from driveline import exact, hbm


def best_of(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    p = dl.DrivelineParams.paper()
    s = dl.Driveline(p, dl.ExactBacklash)
    # one point
    ex = exact.steady_state(s, 1.0)
    _, X, _ = ex.samples(8192)
    N = 12
    g = hbm.coefficients_of_samples(X, N)
    t_an, an = best_of(lambda: hbm.solve(s, 1.0, N, guess=g, homotopy=False, stability=False), args.repeat)
    assert an.success and an.aft == "exact", an.message
    size = np.abs(an.coefficients).max()
    for m in (2 ** k for k in range(9, 18)):
        t_sa, sa = best_of(lambda m=m: hbm.solve(s, 1.0, N, n_time=m, guess=an, homotopy=False, stability=False,
                                                  aft="sampled", max_iter=60), args.repeat)
        if sa.success and np.abs(sa.coefficients - an.coefficients).max() <= 1e-6 * size:
            break
    print(f"one point, N = {N}: analytical {t_an * 1e3:.1f} ms; sampled AFT at {m} samples (equal accuracy, 1e-6) "
          f"{t_sa * 1e3:.1f} ms; ratio sampled/analytical {t_sa / t_an:.1f}")
    # one sweep
    t_su, su = best_of(lambda: hbm.sweep(s, (0.5, 1.5), harmonics=8, stability=False), args.repeat)
    t_m3, m3 = best_of(lambda: hbm.sweep(dl.Driveline(p), (0.5, 1.5), harmonics=8, stability=False), args.repeat)
    print(f"default sweep, N = 8: analytical (unsmoothed) {t_su:.2f} s ({len(su.points)} points, status "
          f"{int(su.status)}); sampled Model III {t_m3:.2f} s ({len(m3.points)} points); ratio "
          f"analytical/sampled {t_su / t_m3:.2f}")
    # the exact branch
    t_br, br = best_of(lambda: exact.branch(s), 1)
    t_pt, pt = best_of(lambda: exact.sweep(s, np.round(np.linspace(0.5, 1.5, 101), 12)), 1)
    print(f"exact branch continued: {t_br:.1f} s ({len(br.points)} points, {len(br.folds)} folds, "
          f"{len(br.grazing)} grazings located); point-by-point exact sweep, 101 points: {t_pt:.1f} s; ratio "
          f"{t_br / t_pt:.1f}")


if __name__ == "__main__":
    main()
