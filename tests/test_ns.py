"""Tests of the time integration to periodic steady state."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import driveline as dl
from driveline import hbm, ns


def test_linear_system_against_its_analytic_steady_state(linear2):
    lin = linear2
    w = 1.1
    r = ns.steady_state(lin, w, steps_per_period=2048, rtol=1e-11)
    assert r.success, r.message
    X = lin.harmonic_response(w)
    x = np.real(X[0])[:, None] + sum(np.real(np.outer(X[k], np.exp(1j * k * w * r.t))) for k in (1, 3))
    np.testing.assert_allclose(r.y[:2], x, rtol=0, atol=1e-9 * np.abs(x).max())


def test_rk4_converges_at_fourth_order():
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    y0 = np.array([0.2, 0.0])
    ref = solve_ivp(lambda t, y: [y[1], -duff.c * y[1] - duff.k * y[0] - duff.gamma * y[0] ** 3
                                  + duff.F * np.cos(1.2 * t)], (0, 10.0), y0, method="DOP853",
                    rtol=1e-13, atol=1e-14).y[:, -1]
    errs = []
    for steps in (100, 200, 400):
        _, Y = ns.integrate(duff, y0, (0.0, 10.0), 1.2, steps)
        errs.append(np.abs(Y[:, -1] - ref).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


def test_ns_matches_hbm_where_there_is_no_impact(drv, p):
    # at omega_bar = 0.6 the teeth stay in contact (beyond B2), the system is
    # linear there and N = 6 harmonics are exact
    w = 0.6
    r = ns.steady_state(drv, w, rtol=1e-11)
    h = hbm.solve(drv, w, harmonics=6, stability=False)
    assert r.success and h.success
    assert r.stats()["regime"] == "no-impact" and r.stats()["delta2_min"] > drv.backlash.B2
    x_h = h(r.t)
    for i in range(3):
        amp = np.ptp(x_h[i])
        np.testing.assert_allclose(r.y[i], x_h[i], rtol=0, atol=1e-6 * amp)


def _reference_period(drv, y0, w):
    Minv = np.linalg.inv(drv.M)

    def f(t, y):
        x, v = y[:3], y[3:]
        a = Minv @ (drv.excitation(t, w) - drv.C @ v - drv.K @ x
                    - drv.nonlinear_force(x[:, None])[:, 0])
        return np.concatenate([v, a])

    T = 2 * np.pi / w
    sol = solve_ivp(f, (0, T), y0, method="DOP853", rtol=1e-11, atol=1e-15, dense_output=True)
    tt = np.linspace(0, T, 200001)
    return sol.sol(tt)


def test_ns_against_a_tight_solve_ivp_reference_at_an_impacting_point(drv):
    w_bar = 1.0
    r = ns.steady_state(drv, w_bar)
    assert r.success and r.stats()["regime"] == "double-sided"
    Y = _reference_period(drv, r.y[:, 0], w_bar * drv.omega_ref)
    F = drv.mesh_force(Y[1])
    st = r.stats()
    assert st["force_max"] == pytest.approx(F.max(), rel=5e-3)
    assert st["force_min"] == pytest.approx(F.min(), rel=5e-3)
    assert st["delta2_max"] == pytest.approx(Y[1].max(), rel=5e-3)
    assert st["delta2_min"] == pytest.approx(Y[1].min(), rel=5e-3)
    # and the period is periodic for the reference too (same steady state)
    assert np.all(np.abs(Y[:3, -1] - r.y[:3, 0]) < 1e-4 * drv.x_scale)


def test_shooting_and_plain_periods_reach_the_same_state(drv):
    a = ns.steady_state(drv, 0.825, method="shooting")
    b = ns.steady_state(drv, 0.825, method="periods")
    assert a.success and b.success and a.method == "shooting" and b.method == "periods"
    assert a.periods < b.periods
    assert a.stats()["force_max"] == pytest.approx(b.stats()["force_max"], rel=1e-5)
    assert a.stable


@pytest.mark.parametrize("model", ["III", "I", "exact"])
def test_the_tangents_run_records_the_states_of_a_plain_run_to_the_bit(p, model):
    # what lets the shooting return its converged period instead of integrating it once more
    system = {"III": dl.Driveline(p), "I": dl.Driveline(p, dl.ModelI), "exact": dl.Driveline(p, dl.ExactBacklash)}[model]
    prep = ns._Prepared(system)
    w = 0.95
    steps = ns.default_steps(system, w)
    h = 2 * np.pi / (w * system.omega_ref) / steps
    y0 = dl.linear.initial_state(system, w) * 1.3   # off the orbit: contacts come and go in the period
    yt, Yt, Phi = prep.run(y0, 0.0, h, steps, w * system.omega_ref, record=True, tangent=True)
    yp, Yp, none = prep.run(y0, 0.0, h, steps, w * system.omega_ref, record=True)
    assert none is None and Phi is not None
    assert np.array_equal(yt, yp) and np.array_equal(Yt, Yp)
    # and the steady state's period is the plain period from its first state, to the bit
    r = ns.steady_state(system, w)
    assert r.success and r.method == "shooting", r.message
    _, Y, _ = prep.run(r.y[:, 0], 0.0, h, steps, w * system.omega_ref, record=True)
    assert np.array_equal(Y[:, :steps], r.y)
    assert r.nfev == r.njev == r.periods   # every period integrated with the tangent, none plain
    # periodic_orbit (stable or not) returns its converged period the same way
    y1 = r.y[:, 0] + 1e-3 * r.y[:, 0]
    o = ns.periodic_orbit(system, w, y1, steps_per_period=steps)
    assert o.success and o.iterations >= 1 and o.nfev == o.njev == o.iterations + 1, o.message
    _, Y, _ = prep.run(o.y[:, 0], 0.0, h, steps, w * system.omega_ref, record=True)
    assert np.array_equal(Y[:, :steps], o.y)


def _rk4_reference(system, y0, h, steps, omega):
    """RK4 written out with NumPy from the protocol's matrices, excitation and laws: the kernel's reference."""
    M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
    ex = system.excitation
    n = M.shape[0]
    Del = np.asarray(system.element_directions, dtype=float).reshape(len(system.elements), n)

    def f(t, y):
        x, v = y[:n], y[n:]
        force = np.asarray(ex.mean, dtype=float) + sum(
            (np.asarray(c) * np.exp(1j * k * omega * t)).real for k, c in ex.harmonics.items())
        f_nl = Del.T @ system.element_forces(x) if system.elements else 0.0
        return np.concatenate([v, np.linalg.solve(M, force - C @ v - K @ x - f_nl)])

    y = np.asarray(y0, dtype=float).copy()
    for i in range(steps):
        t = i * h
        k1 = f(t, y)
        k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


@pytest.mark.parametrize("model", ["linear", "III", "exact"])
def test_the_kernel_steps_as_rk4_written_from_the_equations(linear2, p, model):
    # the kernel evaluates each harmonic's cosine and sine once per instant, shares the two middle stages'
    # excitation, and runs the tangent's columns innermost: the same steps as RK4 written out plainly
    system = {"linear": linear2, "III": dl.Driveline(p), "exact": dl.Driveline(p, dl.ExactBacklash)}[model]
    prep = ns._Prepared(system)
    w = 0.95
    omega = w * system.omega_ref
    steps = 200
    h = 2 * np.pi / omega / ns.default_steps(system, w)
    y0 = dl.linear.initial_state(system, w) * 1.3
    y, _, _ = prep.run(y0, 0.0, h, steps, omega)
    ref = _rk4_reference(system, y0, h, steps, omega)
    np.testing.assert_allclose(y, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_the_kernels_tangent_is_the_derivative_of_its_steps(p):
    # Model I at a soft setting (a smooth law, so that central differences are accurate), over a
    # stretch of a period with contacts made and lost
    system = dl.Driveline(p.replace(sigma_g=1e5), dl.ModelI)
    prep = ns._Prepared(system)
    w = 0.95
    omega = w * system.omega_ref
    h = 2 * np.pi / omega / ns.default_steps(system, w)
    steps = 600
    y0 = dl.linear.initial_state(system, w) * 1.3
    _, _, Phi = prep.run(y0, 0.0, h, steps, omega, tangent=True)
    for j in range(y0.size):
        # each column by central differences; the coordinates' scales differ by 1e5, so the step that
        # balances truncation against rounding differs by column: the best of five must agree
        errs = []
        for rel in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
            e = np.zeros_like(y0)
            e[j] = rel * abs(y0[j])
            fd = (prep.run(y0 + e, 0.0, h, steps, omega)[0] - prep.run(y0 - e, 0.0, h, steps, omega)[0]) / (2 * e[j])
            errs.append(np.abs(Phi[:, j] - fd).max() / np.abs(Phi[:, j]).max())
        assert min(errs) < 1e-6, (j, errs)


def test_sweep_up_down_and_independent_share_the_table(drv):
    w = np.linspace(0.95, 1.05, 3)
    up = ns.sweep(drv, w, direction="up")
    down = ns.sweep(drv, w, direction="down")
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as ex:
        ind = ns.sweep(drv, w, direction="independent", executor=ex)
    for s in (up, down, ind):
        assert s.success, s.message
        df = s.to_frame()
        assert list(df.columns) == dl.response.columns(drv)
        assert not df.drop(columns=["stable"]).isna().any().any()
    assert list(down.to_frame()["omega_bar"]) == list(w[::-1])
    np.testing.assert_allclose(up.to_frame()["force_max"], ind.to_frame()["force_max"], rtol=1e-5)


def test_divergence_stops_with_a_message_not_nans():
    S = dl.response.Status
    # negative damping: the "steady state" grows without bound
    lin = dl.LinearSystem(np.eye(1), -5.0 * np.eye(1), np.eye(1),
                          dl.Excitation(mean=np.zeros(1), harmonics={1: np.array([1.0 + 0j])}))
    r = ns.steady_state(lin, 1.0, steps_per_period=256, max_periods=400, method="periods")
    assert not r.success and r.status in (S.MAX_PERIODS, S.NON_FINITE) and r.message
    sw = ns.sweep(lin, [1.0], steps_per_period=256, max_periods=400, method="periods")
    assert not sw.success and sw.failures and sw.to_frame().empty


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(rtol=0.0), "rtol must be a positive number, got 0.0"),
        (dict(rtol=-1e-6), "rtol must be a positive number"),
        (dict(max_periods=0), "max_periods must be an integer >= 1, got 0"),
        (dict(steps_per_period=0), "steps_per_period must be an integer >= 1"),
        (dict(steps_per_period=10.5), "steps_per_period must be an integer >= 1, got 10.5"),
        (dict(nu=0), "nu must be an integer >= 1"),
        (dict(max_shooting=0), "max_shooting must be an integer >= 1"),
        (dict(method="euler"), "method must be one of 'shooting', 'periods', got 'euler'"),
        (dict(y0=np.zeros(3)), "y0 must be 6 entries"),
    ],
)
def test_bad_arguments_raise(drv, kwargs, match):
    with pytest.raises(ValueError, match=match):
        ns.steady_state(drv, 1.0, **kwargs)


def test_bad_sweep_arguments_raise(drv):
    with pytest.raises(ValueError, match="positive frequencies"):
        ns.sweep(drv, [])
    with pytest.raises(ValueError, match="positive frequencies"):
        ns.sweep(drv, [0.5, -1.0])
    with pytest.raises(ValueError, match="direction must be one of 'up', 'down', 'independent'"):
        ns.sweep(drv, [1.0], direction="sideways")
    with pytest.raises(ValueError, match="y0 must be left out"):
        ns.sweep(drv, [1.0], y0=np.zeros(6))
    with pytest.raises(ValueError, match="omega_bar must be a positive number"):
        ns.steady_state(drv, 0.0)


def test_spectra_use_the_hbm_phase_convention():
    # x = 0.3 + 2 cos(t + 0.4) + 0.5 cos(3t - 1.0)
    n = 256
    t = 2 * np.pi * np.arange(n) / n
    x = 0.3 + 2 * np.cos(t + 0.4) + 0.5 * np.cos(3 * t - 1.0)
    amp, ph = dl.response.harmonics_of_samples(x, 4)
    np.testing.assert_allclose(amp, [0.3, 2.0, 0.0, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(ph[[1, 3]], [0.4, -1.0], atol=1e-12)
    with pytest.raises(ValueError, match="samples"):
        dl.response.harmonics_of_samples(x[:5], 4)


def test_spectra_of_an_hbm_solution_are_its_coefficients():
    """The phase of harmonic k of a sampled HBM solution is atan2(-b_k, a_k) of its coefficients."""
    duff = dl.DuffingOscillator(gamma=0.5, F=0.2)
    sol = hbm.solve(duff, 1.3, harmonics=5, stability=False)
    assert sol.success
    th = sol.time_history(256)
    amp, ph = dl.response.harmonics_of_samples(th["x"].to_numpy(), 5)
    a, b = sol.coefficients[0, 1::2], sol.coefficients[0, 2::2]
    np.testing.assert_allclose(amp[1:], np.hypot(a, b), atol=1e-12)
    big = np.hypot(a, b) > 1e-8
    np.testing.assert_allclose(np.exp(1j * ph[1:][big]), np.exp(1j * np.arctan2(-b, a)[big]), atol=1e-9)


def test_the_hermite_extrema_are_the_stationary_values_np_roots_finds():
    # the vectorised quadratic formula against np.roots interval by interval, degenerate cases
    # included (a linear derivative, a constant one, a double root at 0, a root at an end)
    from driveline.ns import _hermite_extrema

    rng = np.random.default_rng(3)
    x0, x1, v0, v1 = rng.normal(size=(4, 400))
    x0[:3], x1[:3], v0[:3], v1[:3] = [1.0, 0.0, 0.0], [2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [1.0, 0.0, 0.0]
    x0[3], x1[3], v0[3], v1[3] = 0.0, 1.0, 0.0, 0.0            # p'(0) = 0 and p'(1) = 0
    # (the second: p' = 2 - 2 s, linear, its root at the end s = 1)
    got = _hermite_extrema(x0, x1, v0, v1)
    want = []
    for a0, a1, b0, b1 in zip(x0, x1, v0, v1):
        a = 6 * a0 + 3 * b0 - 6 * a1 + 3 * b1
        b = -6 * a0 - 4 * b0 + 6 * a1 - 2 * b1
        for r in np.roots([a, b, b0]):
            if np.isreal(r) and 0 <= r.real <= 1:
                r = r.real
                want.append((2 * r**3 - 3 * r**2 + 1) * a0 + (r**3 - 2 * r**2 + r) * b0
                            + (-2 * r**3 + 3 * r**2) * a1 + (r**3 - r**2) * b1)
    assert len(got) == len(want) > 100
    np.testing.assert_allclose(np.sort(got), np.sort(want), rtol=1e-12, atol=1e-12)
