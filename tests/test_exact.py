"""The event-driven exact solver: against an event-located tight solve_ivp, its monodromy,
its statuses, grazing and chattering."""

import numpy as np
import pytest

import driveline as dl
from driveline import exact, ns


def reference(system, y0, omega_bar):
    """One period by DOP853 (rtol 1e-13) with the contact events located by solve_ivp (the
    exact reference chapter's cross-check, independent of the event-driven closed form)."""
    ref = ns.reference_period(system, y0, omega_bar)
    assert ref["success"]
    return ref["y"], ref["events"], ref["T"]


@pytest.mark.parametrize("w", [0.825, 1.0])
def test_events_and_periodic_state_against_an_event_located_reference(drv_exact, w):
    r = exact.steady_state(drv_exact, w)
    assert r.success, r.message
    yT, t_ref, T = reference(drv_exact, r.y0, w)
    assert len(r.events) == len(t_ref) > 0
    # event times to 1e-9 of the period, the periodic state to 1e-9 relative
    np.testing.assert_allclose(np.sort(r.events["t"]), t_ref, rtol=0, atol=1e-9 * T)
    scale = np.concatenate([drv_exact.x_scale, drv_exact.x_scale * w * drv_exact.omega_ref])
    assert np.max(np.abs(yT - r.y0) / scale) < 1e-9
    assert r.stable and not r.grazing


def test_monodromy_is_the_derivative_of_the_period_map(drv_exact):
    r = exact.steady_state(drv_exact, 1.0)
    out = exact.period_map(drv_exact, r.y0, 1.0)
    Phi = out["monodromy"]
    scale = np.concatenate([drv_exact.x_scale, drv_exact.x_scale * drv_exact.omega_ref])
    fd = np.empty_like(Phi)
    for j in range(Phi.shape[1]):
        h = 1e-6 * scale[j]
        e = np.zeros(Phi.shape[1])
        e[j] = h
        fd[:, j] = (exact.period_map(drv_exact, r.y0 + e, 1.0, monodromy=False)["y"]
                    - exact.period_map(drv_exact, r.y0 - e, 1.0, monodromy=False)["y"]) / (2 * h)
    rel = np.abs(fd - Phi) * scale[None, :] / scale[:, None]
    assert rel.max() < 1e-5 * (np.abs(Phi) * scale[None, :] / scale[:, None]).max()
    np.testing.assert_allclose(np.sort(np.abs(r.multipliers)), np.sort(np.abs(np.linalg.eigvals(Phi))))


def test_linear_limit_and_the_sweep_table(drv_exact):
    """No contact change (omega_bar = 0.6): the orbit is the engaged linear response, exactly."""
    r = exact.steady_state(drv_exact, 0.6)
    assert r.success and len(r.events) == 0
    lin = dl.linear.initial_state(drv_exact, 0.6)
    np.testing.assert_allclose(r.y0, lin, rtol=1e-10, atol=1e-14)
    sw = exact.sweep(drv_exact, [0.6, 1.0, 1.3])
    df = sw.to_frame()
    assert list(df.columns[:15]) == dl.response.columns(drv_exact) and list(df["regime"]) == [
        "no-impact", "double-sided", "no-impact"]
    assert df.attrs["units"]["force_max"] == "N"
    # the exact extremes enclose the sampled ones
    th = sw.points[1].time_history()
    assert df["force_max"].iloc[1] >= th["F_gu"].max() - 1e-9


class Grazer(dl.System):
    """x'' + c x' + x + k delta(x) = F cos(w t): a linear spring always, a stiff contact past +-b/2."""

    dof_names, dof_units = ("x",), ("m",)

    def __init__(self, F):
        self.M, self.C, self.K = np.eye(1), 0.1 * np.eye(1), np.eye(1)
        self.excitation = dl.Excitation(mean=np.zeros(1), harmonics={1: np.array([F + 0j])})
        self.omega_ref = 1.0
        self.elements = (dl.NonlinearElement("contact", np.ones(1), 50.0, dl.ExactBacklash(b=0.2)),)
        self._finish()


def test_grazing_is_reported():
    """An orbit whose amplitude is b/2 (to 1e-12) touches both contact points with zero velocity."""
    w, h = 0.5, 0.1
    H = 1.0 / (1.0 - w**2 + 0.1j * w)
    g = Grazer(F=h * (1 - 1e-12) / abs(H))
    Z = g.excitation.harmonics[1][0] * H
    r = exact.steady_state(g, w, y0=np.array([Z.real, -w * Z.imag]))
    assert r.success and r.grazing and len(r.events) == 0, r.message
    st = r.stats()
    assert st["x_max"] == pytest.approx(h, rel=1e-11) and st["x_min"] == pytest.approx(-h, rel=1e-11)
    # a little more forcing: real contacts, no grazing
    r2 = exact.steady_state(Grazer(F=1.2 * h / abs(H)), w)
    assert r2.success and not r2.grazing and len(r2.events) == 4


def test_statuses_and_chattering(drv_exact):
    S = dl.response.Status
    r1 = exact.steady_state(drv_exact, 1.0, max_iter=1)
    assert r1.status == S.MAX_ITER and not r1.success and r1.message.startswith(exact.RESULT_STATUS[S.MAX_ITER])
    r2 = exact.steady_state(drv_exact, 1.0, max_events=5)
    assert r2.status == S.CHATTERING and r2.message.startswith(exact.RESULT_STATUS[S.CHATTERING])
    bad = Grazer(F=1.0)
    bad.C = -300.0 * np.eye(1)   # negative damping: the orbit explodes within a period
    r3 = exact.steady_state(bad, 1.0, y0=np.array([0.5, 0.0]))
    assert r3.status == S.NON_FINITE and r3.message.startswith(exact.RESULT_STATUS[S.NON_FINITE])
    assert exact.sweep(drv_exact, [1.0]).status == 0
    failed = exact.sweep(drv_exact, [1.0], max_iter=1)
    assert failed.status == 1 and failed.failures[0].status == S.MAX_ITER and failed.to_frame().empty
    with pytest.raises(ValueError, match="piecewise linear"):
        exact.steady_state(dl.Driveline(dl.DrivelineParams.paper()), 1.0)


@pytest.mark.parametrize("kwargs, name", [
    ({"y0": np.zeros(5)}, "y0 must be 6 entries"), ({"y0": np.full(6, np.nan)}, "y0 must be finite"),
    ({"omega_bar": 0.0}, "omega_bar must be a positive number"), ({"periods": 0}, "periods must be an integer >= 1"),
    ({"max_events": 2.5}, "max_events must be an integer"), ({"t0": "0"}, "t0 must be a finite number")])
def test_the_period_map_names_a_bad_argument(drv_exact, kwargs, name):
    """A caller's state of the wrong size, or a bad number, is named with what is valid (not a bare
    matmul error deep inside the march)."""
    args = {"y0": np.zeros(6), "omega_bar": 1.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        exact.period_map(drv_exact, **args)


def test_saltation_is_the_identity_for_a_continuous_force(drv_exact):
    """The vector field is continuous across a contact boundary: the monodromy is the plain
    product of the segments' transition matrices."""
    r = exact.steady_state(drv_exact, 0.825)
    out = exact.period_map(drv_exact, r.y0, 0.825)
    ex = r._ex
    Phi = np.eye(6)
    for (a, b, pieces, _) in out["segments"]:
        m = ex.mode(pieces)
        Phi = m.transition(b - a) @ Phi
    np.testing.assert_allclose(Phi, out["monodromy"], rtol=1e-12, atol=1e-12 * np.abs(Phi).max())


@pytest.mark.parametrize("m", [8, 9, 57, 1001])
def test_grid_point_is_linspace_to_the_bit(m):
    rng = np.random.default_rng(m)
    for tau_max in [*rng.uniform(1e-6, 1e-1, 20), 5e-324, 0.0, 1.0]:
        grid = np.linspace(0.0, tau_max, m)
        assert [exact._grid_point(k, m, tau_max) for k in range(m)] == grid.tolist()


def test_rate_zeros_are_the_extremes_of_each_segment(drv_exact):
    """Every segment's candidates: its two ends and each zero of the rate inside it, against the
    segment densely sampled (the largest and smallest candidate bracket the samples, and the samples
    reach them to second order in the sample spacing)."""
    r = exact.steady_state(drv_exact, 0.825)
    assert r.success
    n = drv_exact.ndof
    comb = np.asarray(drv_exact.elements[0].direction, dtype=float)
    for t0, t1, pieces, c in r._segments:
        mode = r._ex.mode(pieces)
        mode.at_frequency(r.omega)
        a = np.ascontiguousarray(comb @ mode.V[:n])
        cand = exact._rate_zeros(t1 - t0, exact._grid_size(mode, t1 - t0), t0, mode.lam, c, mode.P, mode.nu,
                                 mode.secular, a, mode.jp)
        tau = np.linspace(0.0, t1 - t0, 20001)
        w = mode.deflection(c, t0, tau, 0)[0]
        span = np.ptp(w) or 1.0
        assert cand.min() <= w.min() + 1e-12 * span and cand.max() >= w.max() - 1e-12 * span
        assert cand.min() >= w.min() - 1e-4 * span and cand.max() <= w.max() + 1e-4 * span
        assert cand[0] == pytest.approx(w[0], rel=1e-12, abs=1e-15) and cand[1] == pytest.approx(w[-1], rel=1e-9)


def test_a_maximum_and_minimum_between_two_samples_are_candidates(drv_exact):
    """At omega_bar = 0.9119 one segment's deflection, after a crossing left at a rate near zero, turns
    twice between two of its samples (the rate has the same sign at both): that maximum and minimum are
    candidates too, so the margin to the contact they are about to make is seen before it is made (a
    search on the rate's sign changes alone gave a margin of 2.6e-4 here until the contact was born)."""
    r = exact.steady_state(drv_exact, 0.9119)
    assert r.success, r.message
    n = drv_exact.ndof
    comb = np.asarray(drv_exact.elements[0].direction, dtype=float)
    inside = 0
    for t0, t1, pieces, c in r._segments:
        mode = r._ex.mode(pieces)
        mode.at_frequency(r.omega)
        a = np.ascontiguousarray(comb @ mode.V[:n])
        m = exact._grid_size(mode, t1 - t0)
        args = (t0, mode.lam, c, mode.P, mode.nu, mode.secular, a, mode.jp)
        cand = exact._rate_zeros(t1 - t0, m, *args)
        _, wd = exact._deflection_grid(t1 - t0, m, *args)
        inside += len(cand) - 2 - int(np.sum(np.sign(wd[:-1]) != np.sign(wd[1:])))
        tau = np.linspace(0.0, t1 - t0, 20001)
        w = mode.deflection(c, t0, tau, 0)[0]
        # a sampled extreme is within h^2 |w''| / 8 of the true one (the second difference is h^2 w'')
        reach = 2 * np.max(np.abs(np.diff(w, 2))) / 8 + 1e-15 * np.max(np.abs(w))
        k = np.nonzero(np.sign(np.diff(w[:-1])) != np.sign(np.diff(w[1:])))[0] + 1   # dense local extremes
        for v in w[k]:
            assert np.min(np.abs(cand - v)) < reach, (t0, v)
    assert inside == 2                       # one pair, found between two samples
    assert exact.contact_margin(r._ex, r._segments, r.omega) < 1e-4


def _first_event_arrays(ex, mode, c, t0, tau_max, fresh, touches):
    """The event search written with NumPy arrays (the solver's before it was one compiled call): the
    reference the compiled search must equal to the bit."""
    n_grid = exact._grid_size(mode, tau_max)

    def tau(k):
        return exact._grid_point(k, n_grid, tau_max)

    best = None
    for e, b in enumerate(ex.breaks):
        i = mode.pieces[e]
        args = (t0, mode.lam, c, mode.P, mode.nu, mode.secular, mode.ax[e], mode.jp)
        w_all, wd_all = exact._deflection_grid(tau_max, n_grid, *args)
        for side, idx in ((-1, i - 1), (+1, i)):
            if idx < 0 or idx >= b.size:
                continue
            level = float(b[idx])
            g, gd = side * (level - w_all), -side * wd_all
            is_fresh = fresh is not None and fresh == (e, level)
            if is_fresh:
                g = g.copy()
                g[0] = 0.0
            hit = None
            out = np.nonzero(g[1:] <= 0.0)[0]
            k_out = int(out[0]) if out.size else n_grid
            for k in np.nonzero((gd[:-1] < 0) & (gd[1:] > 0))[0]:
                if k >= k_out:
                    break
                sm = exact._bracketed_root(tau(k), tau(k + 1), *args, level, side, True)
                gm = exact._g_at(sm, *args, level, side, False)[0]
                if gm <= 0.0:
                    hit = exact._bracketed_root(tau(k), sm, *args, level, side, False) if g[k] > 0 else sm
                    break
                if gm < 1e-9 * max(abs(level), 1e-300):
                    touches.append((t0 + sm, e, level, gm))
            if hit is None and k_out < n_grid:
                k = k_out
                lo = tau(k)
                if is_fresh and k == 0:
                    if gd[0] > 0 and gd[1] < 0:
                        lo = exact._bracketed_root(tau(0), tau(1), *args, level, side, True)
                    if exact._g_at(lo, *args, level, side, False)[0] <= 0.0:
                        continue
                glo = exact._g_at(lo, *args, level, side, False)[0]
                hit = exact._bracketed_root(lo, tau(k + 1), *args, level, side, False) if glo > 0 else lo
            if hit is not None and (best is None or hit < best[0]):
                best = (hit, e, side)
    return best


@pytest.mark.parametrize("case", ["0.825", "1.0", "1.3", "grazing", "off the orbit"])
def test_the_compiled_event_search_finds_the_array_searchs_events_to_the_bit(drv_exact, case):
    """Every segment of a period (impacts on both flanks, a grazing orbit, a transient start): the same
    event, element, side and touches as the search written with arrays."""
    if case == "grazing":
        w, h = 0.5, 0.1
        H = 1.0 / (1.0 - w**2 + 0.1j * w)
        system = Grazer(F=h * (1 - 1e-12) / abs(H))
        Z = system.excitation.harmonics[1][0] * H
        y = np.array([Z.real, -w * Z.imag])
    else:
        system, w = drv_exact, 0.95 if case == "off the orbit" else float(case)
        r = exact.steady_state(system, w)
        assert r.success, r.message
        y = r.y0 * (1.3 if case == "off the orbit" else 1.0)
    ex = exact._Exact(system)
    omega = w * system.omega_ref
    t, t_end = 0.0, 2 * np.pi / omega
    pieces, fresh, seen, touched = ex.pieces_of(y), None, 0, 0
    while t < t_end:
        mode = ex.mode(pieces)
        mode.at_frequency(omega)
        c = mode.start(t, y)
        ta, tb = [], []
        a = exact._first_event(ex, mode, c, t, t_end - t, fresh, ta)
        b = _first_event_arrays(ex, mode, c, t, t_end - t, fresh, tb)
        assert a == b and ta == tb
        touched += len(ta)
        if a is None:
            break
        seen += 1
        y = mode.state(c, t, np.array([a[0]]))[0][:, 0]
        t += a[0]
        i = pieces[a[1]]
        level = float(ex.breaks[a[1]][i - 1 if a[2] < 0 else i])
        pieces = tuple(p + a[2] if k == a[1] else p for k, p in enumerate(pieces))
        fresh = (a[1], level)
    assert (seen, touched) != (0, 0) or case == "1.3"
    if case == "grazing":
        assert touched >= 2


def _sp(mode, s):
    """The particular solution of the omega-sensitivity in modal coordinates at time s."""
    e = np.exp(1j * mode.nu * s)
    return mode._Sik @ (s * e) - mode._Sik_d @ e


def _march_arrays(ex, y, omega, T):
    """One period from t = 0 written with the modes' NumPy closed forms, segment by segment (the
    march before it was compiled): the end state, the monodromy and the omega-sensitivity, the events."""
    n2 = 2 * ex.n
    t, pieces, fresh = 0.0, ex.pieces_of(y), None
    Phi, S, events = np.eye(n2), np.zeros(n2), []
    while t < T:
        mode = ex.mode(pieces)
        mode.at_frequency(omega)
        c = mode.start(t, y)
        hit = exact._first_event(ex, mode, c, t, T - t, fresh, [])
        tau = T - t if hit is None else hit[0]
        Phi = mode.transition(tau) @ Phi

        S = (mode.V @ (np.exp(mode.lam * tau) * (mode.Vinv @ S - _sp(mode, t)) + _sp(mode, t + tau))).real
        y, yd = (a[:, 0] for a in mode.state(c, t, np.array([tau])))
        t += tau
        if hit is None:
            break
        _, e, side = hit
        i = pieces[e]
        events.append((t, e, side))
        pieces = tuple(p + side if k == e else p for k, p in enumerate(pieces))
        fresh = (e, float(ex.breaks[e][i - 1 if side < 0 else i]))
    return y, Phi, S, yd, events


@pytest.mark.parametrize("w", [0.825, 1.0, 1.1])
def test_the_compiled_march_is_the_segment_by_segment_closed_form(drv_exact, w):
    """The compiled period map (``_march``) against the same march written with the modes' NumPy closed
    forms: the same events, and the end state, monodromy and omega-derivative to 1e-10 (the sums are
    taken in another order). From a fresh preparation, so that the march also stops to prepare each
    mode the orbit enters for the first time, and resumes."""
    r = exact.steady_state(drv_exact, w)
    assert r.success, r.message
    omega = w * drv_exact.omega_ref
    T = 2 * np.pi / omega
    y_ref, Phi_ref, S_ref, yd_ref, ev_ref = _march_arrays(exact._Exact(drv_exact), r.y0, omega, T)
    ex = exact._Exact(drv_exact)
    out = exact.period_map(drv_exact, r.y0, w, _ex=ex)
    assert len(ex.pieces_by_id) > 1                       # modes were prepared on the way
    assert [(e.element, e.direction) for e in out["events"]] == [(e, s) for _, e, s in ev_ref]
    np.testing.assert_allclose([e.t for e in out["events"]], [t for t, _, _ in ev_ref], rtol=0, atol=1e-12 * T)
    scale = np.concatenate([drv_exact.x_scale, drv_exact.x_scale * omega])
    assert np.max(np.abs(out["y"] - y_ref) / scale) < 1e-10
    np.testing.assert_allclose(out["monodromy"], Phi_ref, rtol=0, atol=1e-10 * np.abs(Phi_ref).max())
    d_ref = (S_ref + yd_ref * (-T / omega)) * drv_exact.omega_ref
    np.testing.assert_allclose(out["domega_bar"], d_ref, rtol=0, atol=1e-10 * np.abs(d_ref).max())


def test_a_return_to_the_boundary_within_the_first_sample_after_a_slow_crossing_is_an_event(p):
    """The state at which the exact branch stopped at omega_bar 0.912441 (its orbit failed its verification):
    the gear leaves contact at -b/2 at 3.7e-5 m/s and comes back 13 us later, well inside the first sample
    of the free-flight regime (150 us), where the rate is positive at both samples and the deflection
    already 1.5e-8 m past the boundary at the second (g(0) is -3e-20, round-off, so the search took the
    crossing for a grazing start and missed the re-contact: a free flight of 3 ms through the flank). The
    re-contact is found."""
    system = dl.Driveline(p, dl.ExactBacklash)
    y0 = np.array([0.1289780080060064, -5.007800797987914e-05, 0.1742985311252148, 11.486916268271806,
                   -0.0005460034923160088, -17.864493603044156])
    omega = 272.8925118516014
    out = exact.period_map(system, y0, omega / system.omega_ref, monodromy=False)
    near = [ev for ev in out["events"] if 0.00093 < ev.t < 0.00095]
    assert [ev.direction for ev in near] == [1, -1]
    assert near[1].t - near[0].t == pytest.approx(1.34e-5, rel=0.01)
    # no deflection leaves its piece inside a segment (the state is a corrector's, not a periodic orbit, so
    # the return to it is not checked here)
    ex = exact._Exact(system)
    why = exact._verify(ex, y0, omega, exact.period_map(system, y0, omega / system.omega_ref, monodromy=False,
                                                        _ex=ex))
    assert "event missed" not in why and why.startswith("the orbit does not return"), why
