"""Benchmark: the cost of stability in a default harmonic balance sweep, on kinked and on smooth laws.

Prints, from one run on this machine (best of --repeat), for each system the default sweep over
omega_bar in [0.5, 1.5] with Hill's stability and without it, and their ratio against the target of
3 (issue 20: stability at most 3 times the sweep without it):
  * a two-mass chain with a one-sided stop (piecewise linear: the analytical projection and its Hill
    matrix from the Fourier coefficients of the piecewise stiffness);
  * the paper's driveline with the unsmoothed backlash (piecewise linear, the same);
  * the paper's driveline with Model III (the sampled AFT).
Run: .venv/bin/python benchmarks/bench_stability.py [--repeat 3] [--harmonics 6]
"""

from __future__ import annotations

import argparse

from bench_hbm import best_of  # benchmarks/ is on the path of a script run from it

import driveline as dl

TARGET = 3.0


def chain() -> dl.AssembledSystem:
    """Two unit masses to ground (40 N/m each, 1 % damping), a 400 N/m stop 0.3 m beyond the second."""
    return dl.Assembly(
        "chain", (dl.Inertia("m1", 1.0, translational=True), dl.Inertia("m2", 1.0, translational=True)), 1.0,
        shafts=(dl.Shaft("s1", ("m1", None), 40.0, 0.4), dl.Shaft("s2", ("m1", "m2"), 40.0, 0.4)),
        contacts=(dl.Contact("stop", ("m2", None), 400.0, dl.OneSidedContact(0.3, 1)),),
        loads=(dl.Load("m1", 0.0, {1: 20.0}),)).build()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timing repetitions (best is kept)")
    ap.add_argument("--harmonics", type=int, default=6, help="N of the sweeps")
    args = ap.parse_args()
    p = dl.DrivelineParams.paper()
    systems = (("one-sided chain (exact projection)", chain()),
               ("driveline, unsmoothed (exact projection)", dl.Driveline(p, dl.ExactBacklash)),
               ("driveline, Model III (sampled AFT)", dl.Driveline(p)))
    print(f"{'system':44s} {'points':>6s} {'with [s]':>9s} {'without [s]':>11s} {'ratio':>6s}  target {TARGET:g}")
    worst = 0.0
    for name, s in systems:
        dl.hbm.sweep(s, (0.5, 0.55), harmonics=args.harmonics)   # compile and warm up
        t_with, a = best_of(lambda s=s: dl.hbm.sweep(s, (0.5, 1.5), harmonics=args.harmonics), args.repeat)
        t_wo, b = best_of(lambda s=s: dl.hbm.sweep(s, (0.5, 1.5), harmonics=args.harmonics, stability=False),
                          args.repeat)
        if not (a.success and b.success):
            raise SystemExit(f"{name}: a sweep failed: {a.message} / {b.message}")
        ratio = t_with / t_wo
        worst = max(worst, ratio)
        print(f"{name:44s} {len(a.points):6d} {t_with:9.2f} {t_wo:11.2f} {ratio:6.2f}  "
              f"{'met' if ratio <= TARGET else 'missed'}")
    print(f"largest ratio {worst:.2f} against the target {TARGET:g}: {'met' if worst <= TARGET else 'missed'}")


if __name__ == "__main__":
    main()
