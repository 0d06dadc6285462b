"""Benchmark: numerical simulation to periodic steady state.

Prints, from one run on this machine:
  * the NS sweep up and down, 101 points each over omega_bar in [0.5, 1.5]:
    one after the other, and the two at once on a 2-process pool (best and median of
    --repeat runs: this machine is shared and its times scatter by a third), against the
    target of 2 s (issue 21) and the 4.2 s measured when the issue was filed;
  * one excitation period integrated by our compiled RK4 and by
    scipy.integrate.solve_ivp (LSODA, analytic Jacobian), both checked
    against a tight DOP853 reference for the F_gu peak, so the comparison is
    at (at least) the same accuracy;
  * the per-point ratio: our steady state (shooting) against LSODA doing what
    a plain time integration must do, the number of periods our plain
    integration needs at that point times LSODA's measured cost per period.

Targets: up + down sweep <= 2 s on 2 processes (issue 21; 60 s in issue 4); per point >= 20x
faster than LSODA (issue 4).
Run: .venv/bin/python benchmarks/bench_ns.py
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

import driveline as dl
from driveline import ns

#: the target of the up-and-down sweep on 2 processes [s] (issue 21), and its time when the issue was filed [s]
TARGET, FILED = 2.0, 4.2


def make():
    p = dl.DrivelineParams.paper()
    return dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n))


def run_sweep(direction: str) -> float:
    sys_ = make()
    s = ns.sweep(sys_, np.linspace(0.5, 1.5, 101), direction=direction)
    assert s.success, s.message
    return s.elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="repetitions of the up-and-down sweep")
    args = ap.parse_args()
    sys_ = make()
    ns.steady_state(sys_, 1.0)  # load the compiled kernels
    t_up = run_sweep("up")
    t_down = run_sweep("down")
    pars = []
    # the library's pool, as the studies use it (each worker's BLAS limited to its share of the cores)
    with dl.parallel.local_executor(2) as ex:
        list(ex.map(run_sweep, ["up", "down"]))        # start the workers, load their kernels
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            list(ex.map(run_sweep, ["up", "down"]))
            pars.append(time.perf_counter() - t0)
    t_par, t_med = min(pars), float(np.median(pars))
    print(f"NS sweep up, 101 points:             {t_up:7.2f} s")
    print(f"NS sweep down, 101 points:           {t_down:7.2f} s")
    print(f"up and down at once, 2 processes:    {t_par:7.2f} s best, {t_med:.2f} s median of {len(pars)}   "
          f"(target <= {TARGET:g} s: {'met' if t_par <= TARGET else 'missed'}, ratio {t_par / TARGET:.2f}; "
          f"{t_par / FILED:.2f} x the {FILED:g} s of issue 21); paper: 2 h per sweep")

    Minv = np.linalg.inv(sys_.M)

    def f(t, y, w):
        x, v = y[:3], y[3:]
        a = Minv @ (sys_.excitation(t, w) - sys_.C @ v - sys_.K @ x - sys_.nonlinear_force(x[:, None])[:, 0])
        return np.concatenate([v, a])

    def jac(t, y, w):
        J = np.zeros((6, 6))
        J[:3, 3:] = np.eye(3)
        J[3:, :3] = -Minv @ (sys_.K + sys_.nonlinear_jacobian(y[:3, None])[:, :, 0])
        J[3:, 3:] = -Minv @ sys_.C
        return J

    for wb in (0.825, 1.0):
        w = wb * sys_.omega_ref
        T = 2 * np.pi / w
        steady = ns.steady_state(sys_, wb, rtol=1e-10)
        y0 = steady.y[:, 0]
        ref = solve_ivp(f, (0, T), y0, method="DOP853", args=(w,), rtol=1e-11, atol=1e-15, dense_output=True)
        Fref = sys_.mesh_force(ref.sol(np.linspace(0, T, 200001))[1]).max()
        # ours: one plain period
        prep = ns._Prepared(sys_)
        N = steady.steps_per_period
        prep.run(y0, 0.0, T / N, N, w, record=True)  # warm
        t0 = time.perf_counter()
        reps = 20
        for _ in range(reps):
            prep.run(y0, 0.0, T / N, N, w, record=True)
        t_ours = (time.perf_counter() - t0) / reps
        err_ours = steady.stats()["force_max"] / Fref - 1
        # LSODA, analytic Jacobian: tighten rtol until it is as accurate as ours
        for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
            t0 = time.perf_counter()
            sol = solve_ivp(f, (0, T), y0, method="LSODA", jac=jac, args=(w,), rtol=rtol,
                            atol=rtol * 1e-4 * np.concatenate([sys_.x_scale, sys_.x_scale * w]),
                            dense_output=True)
            t_ls = time.perf_counter() - t0
            tt = np.linspace(0, T, 200001)
            err_ls = sys_.mesh_force(sol.sol(tt)[1]).max() / Fref - 1
            if abs(err_ls) <= max(abs(err_ours), 1e-5):
                break
        plain = ns.steady_state(sys_, wb, method="periods")
        t_point = ns.steady_state(sys_, wb).elapsed
        est_lsoda_point = t_ls * plain.periods
        print(f"omega_bar = {wb}: one period, ours {1e3 * t_ours:.2f} ms (F_max error {err_ours:+.1e}), "
              f"LSODA rtol {rtol:g} {1e3 * t_ls:.0f} ms (error {err_ls:+.1e}): {t_ls / t_ours:.0f} x")
        print(f"   per point: ours (shooting) {1e3 * t_point:.0f} ms; plain integration needs "
              f"{plain.periods} periods, i.e. LSODA about {est_lsoda_point:.1f} s: "
              f"{est_lsoda_point / t_point:.0f} x (target >= 20 x)")


if __name__ == "__main__":
    main()
