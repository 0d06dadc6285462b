"""Benchmark: the event-driven exact solver of the unsmoothed backlash.

Prints, from one run on this machine:
  * the exact sweep up and down, 101 points each over omega_bar in [0.5, 1.5],
    against the NS sweep (Model III at the paper's eps2, the book's default
    step) over the same points, and the ratio (target: <= 1, no slower);
  * per point, one exact steady state (shooting from the linear guess, with
    its Floquet multipliers) against one period of solve_ivp (DOP853, the
    two contact levels as event functions) started from the exact periodic
    state, at the loosest tolerance of 1e-8 ... 1e-13 whose event times and
    final state agree with the exact ones to 1e-9 (of the period; scaled):
    the same accuracy. One period is the least a time integration must do
    (a plain one needs the transient's tens of periods too), so the ratio is
    a lower bound (target: >= 10).

Run: .venv/bin/python benchmarks/bench_exact.py
"""

from __future__ import annotations

import time

import numpy as np

import driveline as dl
from driveline import exact, ns

GRID = np.round(np.linspace(0.5, 1.5, 101), 12)
POINTS = (0.825, 1.0, 1.1)
RTOLS = (1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13)


def ivp_at_same_accuracy(s, r, w):
    """The loosest solve_ivp run that reaches 1e-9 (events, state), and its time."""
    scale = np.concatenate([s.x_scale, s.x_scale * w * s.omega_ref])
    t_ex = np.sort(r.events["t"].to_numpy())
    for rtol in RTOLS:
        ref = ns.reference_period(s, r.y0, w, rtol=rtol, max_step_per_period=None)
        if len(ref["events"]) != len(t_ex):
            continue
        e_t = np.max(np.abs(ref["events"] - t_ex)) / ref["T"] if len(t_ex) else 0.0
        e_y = np.max(np.abs(ref["y"] - r.y0) / scale)
        if e_t <= 1e-9 and e_y <= 1e-9:
            return rtol, ref["seconds"], e_t, e_y
    return None, np.nan, np.nan, np.nan


def main() -> None:
    p = dl.DrivelineParams.paper()
    s_ex = dl.Driveline(p, dl.ExactBacklash)
    s_ns = dl.Driveline(p)
    exact.steady_state(s_ex, 1.0)
    ns.steady_state(s_ns, 1.0)  # load the compiled kernels
    t_ex = sum(exact.sweep(s_ex, GRID, direction=d).elapsed for d in ("up", "down"))
    sw = [ns.sweep(s_ns, GRID, direction=d) for d in ("up", "down")]
    assert all(x.success for x in sw), [x.message for x in sw]
    t_ns = sum(x.elapsed for x in sw)
    print(f"exact sweep up + down, 2 x 101 points: {t_ex:7.2f} s")
    print(f"NS sweep up + down, 2 x 101 points:    {t_ns:7.2f} s")
    print(f"ratio exact / NS: {t_ex / t_ns:.3f}   (target <= 1: {'met' if t_ex <= t_ns else 'missed'})")
    print()
    print("per point      exact [s]   solve_ivp one period [s]   rtol needed   event err   state err   ratio")
    ratios = []
    for w in POINTS:
        t0 = time.perf_counter()
        r = exact.steady_state(s_ex, w)
        t_r = time.perf_counter() - t0
        assert r.success, r.message
        rtol, t_ivp, e_t, e_y = ivp_at_same_accuracy(s_ex, r, w)
        ratio = t_ivp / t_r
        ratios.append(ratio)
        print(f"omega_bar {w:5.3f}   {t_r:8.4f}   {t_ivp:12.4f}               {rtol!s:>8}   "
              f"{e_t:9.1e}   {e_y:9.1e}   {ratio:6.1f}")
    worst = float(np.nanmin(ratios))
    print(f"smallest per-point ratio solve_ivp / exact: {worst:.1f}   "
          f"(target >= 10: {'met' if worst >= 10 else 'missed'})")


if __name__ == "__main__":
    main()
