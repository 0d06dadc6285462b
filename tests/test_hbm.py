"""Tests of the harmonic balance (layers 1-2 of DESIGN.md)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import driveline as dl
from driveline import hbm


def smooth_driveline(p):
    """The driveline with a mesh smooth on the scale of the AFT samples (for FD checks)."""
    return dl.Driveline(p.replace(eps2=2e-6, n=6))


def test_fft_forms_of_the_transforms_equal_the_products():
    """Synthesis, analysis and the Jacobian block P diag(j) E: FFT forms against the matrices,
    also when 2N exceeds n_time / 2 (the block's sums then alias, exactly as the products do)."""
    duff = dl.DuffingOscillator()
    rng = np.random.default_rng(3)
    for N, nt in ((1, 4), (3, 8), (6, 16), (6, 512), (12, 32), (12, 4096)):
        hb = hbm.HarmonicBalance(duff, N, n_time=nt)
        j = rng.standard_normal(nt)
        ref = hb.P @ (j[:, None] * hb.E)
        np.testing.assert_allclose(hb._product_block(j), ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        hb._FFT_TRANSFORM = 0  # force the FFT forms
        c = rng.standard_normal((2, hb.nc))
        np.testing.assert_allclose(hb._synthesis(c), c @ hb.E.T, rtol=0, atol=1e-12)
        x = rng.standard_normal((2, nt))
        np.testing.assert_allclose(hb._analysis(x), x @ hb.P.T, rtol=0, atol=1e-13)


def _residual_by_numpy(hb, z, w, amp):
    """The harmonic balance residual and Jacobian written out with NumPy's transforms (the reference of
    the compiled pass): samples of every element's deflection, its law, the DFT back."""
    from driveline import _kernels, _pwfourier

    W = hb.Omega(w)
    L = hb._LK + W * hb._LC + W * W * hb._LM
    R, J = L @ z - hb.F_mean - amp * hb.F_harm, L.copy()
    Zw = hb._Del @ z.reshape(hb.ndof, hb.nc)
    for e, (kind, kp) in enumerate(hb._kernels):
        g, dg = _kernels.evaluate(kind, kp, Zw[e] @ hb.E.T)
        force = hb.P @ (hb._kel[e] * g)
        B = hb.P @ ((hb._kel[e] * dg)[:, None] * hb.E)
        np.testing.assert_allclose(_pwfourier.block((hb._CS @ (hb._kel[e] * dg)).reshape(2, hb.nc), hb.N, hb.N), B,
                                   rtol=0, atol=1e-12 * np.abs(B).max())
        for i in range(hb.ndof):
            R[i * hb.nc:(i + 1) * hb.nc] += hb._Del[e, i] * force
            for j in range(hb.ndof):
                J[i * hb.nc:(i + 1) * hb.nc, j * hb.nc:(j + 1) * hb.nc] += hb._Del[e, i] * hb._Del[e, j] * B
    dw = (hb._LC @ z + 2 * W * (hb._LM @ z)) * hb.system.omega_ref / hb.nu
    return R, J, dw


def _two_stops():
    """Two discs on shafts, a smoothed clearance on the second and a one-sided contact between them (two
    elements, one of them on a relative motion)."""
    a = dl.Assembly("two stops", (dl.Inertia("a", 1.0), dl.Inertia("b", 0.5)), 1.0,
                    shafts=(dl.Shaft("s1", ("a", None), 1.0, 0.05), dl.Shaft("s2", ("a", "b"), 2.0, 0.02)),
                    clearances=(dl.Clearance("stop", ("b", None), 40.0, dl.ModelI(0.1, 200.0)),),
                    contacts=(dl.Contact("gap", ("a", "b"), 10.0, dl.OneSidedContact(0.1, 1)),),
                    loads=(dl.Load("a", 0.0, {1: 0.3}),))
    s = a.build()
    assert len(s.elements) == 2
    return s


@pytest.mark.parametrize("make, N, n_time", [
    (lambda p: dl.Driveline(p), 6, None), (lambda p: dl.Driveline(p, dl.ModelI), 8, 256),
    (lambda p: dl.Driveline(p, dl.ModelII), 12, None), (lambda p: _two_stops(), 4, 64),
    (lambda p: dl.DuffingOscillator(gamma=2.0), 5, 32)])
def test_the_compiled_residual_is_the_numpy_one_to_rounding(p, make, N, n_time):
    """The compiled AFT pass and assembly (driveline.hbm._compiled: aft_sampled, hb_residual) give the residual,
    its Jacobian and its frequency derivative that the NumPy transforms give, to rounding."""
    sys_ = make(p)
    hb = hbm.HarmonicBalance(sys_, N, n_time=n_time, aft="sampled")
    z = np.random.default_rng(N).standard_normal(hb.size) * hb.scale
    for w, amp in ((0.9, 1.0), (1.2, 0.4)):
        R, J, dw, da = hb.residual(z, w, amp)
        Rr, Jr, dwr = _residual_by_numpy(hb, z, w, amp)
        for a, b in ((R, Rr), (J, Jr), (dw, dwr)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
        np.testing.assert_array_equal(da, -hb.F_harm)
        np.testing.assert_array_equal(hb.residual(z, w, amp, False)[0], R)


def test_the_residual_takes_integer_coefficients_and_numbers(p):
    """The compiled assembly is given floats: integer coefficients, frequency and amplitude give the
    residual of their float values."""
    hb = hbm.HarmonicBalance(dl.Driveline(p), 2)
    z = np.arange(hb.size) % 3 - 1
    R, J, dw, _ = hb.residual(z, 1, 1)
    R2, J2, dw2, _ = hb.residual(z.astype(float), 1.0, 1.0)
    for a, b in ((R, R2), (J, J2), (dw, dw2)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("law, N", [(dl.ExactBacklash, 6), (None, 6)])
def test_the_last_projection_is_reused_for_the_same_coefficients_only(p, law, N, monkeypatch):
    """The residual and the grazing at the coefficients just evaluated reuse their projection
    (HarmonicBalance._projection); other coefficients are projected anew; every answer is the one
    of a discretisation that remembers nothing, to the bit."""
    sys_ = dl.Driveline(p) if law is None else dl.Driveline(p, law)
    hb, fresh = hbm.HarmonicBalance(sys_, N), hbm.HarmonicBalance(sys_, N)
    z = hbm.solve(sys_, 0.9, N, stability=False).coefficients.ravel()
    calls = []
    real = hbm.HarmonicBalance.element_projection
    monkeypatch.setattr(hbm.HarmonicBalance, "element_projection",
                        lambda self, zz, jacobian=True: calls.append(jacobian) or real(self, zz, jacobian))
    for zz in (z, z * (1 + 1e-9)):
        calls.clear()
        R0 = hb.residual(zz, 0.9, jacobian=False)[0]     # forces only
        R, J, dw, _ = hb.residual(zz.copy(), 1.1)       # the Jacobian too: from the sums (exact) or a new pass
        R1 = hb.residual(zz, 0.9, jacobian=False)[0]
        g = hb.grazing(zz)
        assert calls == ([False] if hb.aft == "exact" else [False, True])
        fresh._last = None
        np.testing.assert_array_equal(R0, fresh.residual(zz, 0.9, jacobian=False)[0])
        np.testing.assert_array_equal(R1, R0)
        fresh._last = None
        for a, b in zip((R, J, dw), fresh.residual(zz, 1.1)[:3]):
            np.testing.assert_array_equal(a, b)
        fresh._last = None
        assert g == fresh.grazing(zz)


def test_sweeps_that_reuse_projections_are_those_that_do_not(p, monkeypatch):
    """A sweep of the exact projection with its step control and of the sampled AFT, by arclength and by
    natural steps, is the same to the bit when every residual is projected anew."""
    runs = [(dl.Driveline(p, dl.ExactBacklash), dict(harmonics=6, omega_bar=(0.8, 1.0), stability=False)),
            (dl.Driveline(p), dict(harmonics=6, omega_bar=(0.8, 1.1))),
            (dl.Driveline(p), dict(harmonics=6, omega_bar=(0.5, 0.8), method="natural", step=0.01,
                                   stability=False))]
    memo = [hbm.sweep(s, **kw) for s, kw in runs]
    monkeypatch.setattr(hbm.HarmonicBalance, "_remembered", lambda self, key, jacobian: None)
    anew = [hbm.sweep(s, **kw) for s, kw in runs]
    for a, b in zip(memo, anew):
        assert len(a.points) == len(b.points) > 10
        for qa, qb in zip(a.points, b.points):
            np.testing.assert_array_equal(qa.coefficients, qb.coefficients)
            assert (qa.omega_bar, qa.residual, qa.grazing, qa.iterations, qa.stable) == \
                   (qb.omega_bar, qb.residual, qb.grazing, qb.iterations, qb.stable)


@pytest.mark.parametrize("make, N, n_time", [
    (lambda p: dl.Driveline(p), 6, None), (lambda p: dl.Driveline(p, dl.ModelI), 8, 256),
    (lambda p: dl.Driveline(p.replace(sigma_g=2e-3), dl.ModelII), 12, None), (lambda p: _two_stops(), 4, 64),
    (lambda p: dl.DuffingOscillator(gamma=2.0), 5, 32)])
def test_the_fused_scaled_residual_is_the_stepwise_one_to_the_bit(p, make, N, n_time):
    """The scaled residual of the sampled AFT in one compiled call (HarmonicBalance._scaled_sampled) gives
    the residual, Jacobian and parameter derivative that the residual's steps give (projection, assembly,
    scaling), to the bit, in frequency and in amplitude, with and without the Jacobian, at new
    coefficients and at remembered ones."""
    sys_ = make(p)
    fused = hbm.HarmonicBalance(sys_, N, n_time=n_time, aft="sampled")
    steps = hbm.HarmonicBalance(sys_, N, n_time=n_time, aft="sampled")
    assert fused._fused is not None
    steps.__dict__["_fused"] = None           # the residual's own path
    rng = np.random.default_rng(N)
    u0 = rng.standard_normal(fused.size)
    for omega_bar in (None, 0.9):
        f, g = fused.scaled(omega_bar), steps.scaled(omega_bar)
        for k in range(6):
            u, lam = u0 * (1 + 0.5 * k * rng.standard_normal(u0.size)), 0.7 + 0.1 * k
            for jac in (False, True, True, False):        # a new z, then remembered without and with J
                a, b = f(u, lam, jac), g(u, lam, jac)
                for x, y in zip(a, b):
                    assert (x is None) == (y is None)
                    if x is not None:
                        np.testing.assert_array_equal(x, y)


def test_the_fused_residual_serves_the_sampled_products_only(p, linear2):
    """The compiled scaled residual is used for the sampled AFT by products; the exact projection, the
    FFT forms (nc n_time above 65536) and a system without elements keep the residual's path."""
    assert hbm.HarmonicBalance(dl.Driveline(p), 8)._fused is not None
    assert hbm.HarmonicBalance(dl.Driveline(p, dl.ExactBacklash), 8)._fused is None
    assert hbm.HarmonicBalance(dl.Driveline(p), 12, n_time=4096)._fused is None
    assert hbm.HarmonicBalance(dl.Driveline(p), 12, n_time=2048)._fused is not None
    assert hbm.HarmonicBalance(linear2, 3)._fused is None


def test_a_linear_system_has_the_linear_residual(linear2):
    hb = hbm.HarmonicBalance(linear2, 3)
    z = np.random.default_rng(0).standard_normal(hb.size)
    W = hb.Omega(1.1)
    R, J, dw, _ = hb.residual(z, 1.1, 0.5)
    L = hb._LK + W * hb._LC + W * W * hb._LM
    np.testing.assert_allclose(R, L @ z - hb.F_mean - 0.5 * hb.F_harm, rtol=0, atol=1e-13 * np.abs(R).max())
    np.testing.assert_allclose(J, L, rtol=0, atol=1e-14 * np.abs(L).max())


def test_the_compiled_block_is_numpys_gather_to_the_bit():
    from driveline import _pwfourier

    rng = np.random.default_rng(7)
    for nr, nq, L in ((0, 0, 1), (3, 2, 6), (6, 6, 13), (12, 6, 40)):
        T = rng.standard_normal((2, L))
        i1, f1, i2, f2 = _pwfourier._block_tables(nr, nq, L)
        np.testing.assert_array_equal(_pwfourier.block(T, nr, nq), f1 * T.ravel().take(i1) + f2 * T.ravel().take(i2))


@pytest.mark.slow
def test_adaptive_stability_gives_the_verdicts_of_every_point(p):
    """The adaptive Hill evaluation locates every change of stability that evaluating every point finds."""
    cases = [(dl.DuffingOscillator(gamma=1.0, F=0.3), dict(omega_bar=(0.5, 2.5), harmonics=3, step=0.02)),
             (dl.Driveline(p), dict(omega_bar=(0.5, 1.5), harmonics=6)),
             (dl.Driveline(p.replace(eps2=1e-7)), dict(omega_bar=(0.7, 1.3), harmonics=8))]
    for sys_, kw in cases:
        every = hbm.sweep(sys_, stability="every", **kw)
        adapt = hbm.sweep(sys_, stability="adaptive", **kw)
        assert [q.stable for q in every.points] == [q.stable for q in adapt.points]
        assert adapt.settings["hill_evaluations"] < every.settings["hill_evaluations"] == len(every.points)
        # every point where the verdict changes was evaluated, on both sides
        st = [q.stable for q in adapt.points]
        for i in range(1, len(st)):
            if st[i] != st[i - 1]:
                assert adapt.points[i].exponents is not None
                assert adapt.points[i - 1].exponents is not None
    # the Duffing's middle branch is unstable: there is something to locate
    assert not all(q.stable for q in hbm.sweep(*cases[0][:1], **cases[0][1]).points)
    # kinked laws (switches far narrower than the samples) are evaluated at every point
    m1 = hbm.sweep(dl.Driveline(p, dl.ModelI), (0.8, 0.85), harmonics=6)
    assert m1.settings["hill_evaluations"] == len(m1.points)


def test_aft_round_trip():
    sys_ = dl.DuffingOscillator()
    for N, nt in ((1, 8), (6, 32), (12, 1024)):
        hb = hbm.HarmonicBalance(sys_, N, n_time=nt)
        z = np.random.default_rng(N).standard_normal(hb.size)
        np.testing.assert_allclose(hb.P @ hb.time_samples(z)[0], z, rtol=0, atol=1e-13)
        # the samples are the trigonometric polynomial at those instants
        t = np.arange(nt) * 2 * np.pi / (nt * hb.Omega(1.0))
        np.testing.assert_allclose(hb.evaluate(z, t, 1.0)[0], hb.time_samples(z)[0], atol=1e-12)


@pytest.mark.parametrize("make", [smooth_driveline, lambda p: dl.DuffingOscillator(gamma=2.0)])
@pytest.mark.parametrize("nu", [1, 2])
def test_jacobians_against_finite_differences(p, make, nu):
    sys_ = make(p)
    hb = hbm.HarmonicBalance(sys_, 5 * nu if nu > 1 else 5, nu=nu)
    rng = np.random.default_rng(1)
    if isinstance(sys_, dl.Driveline):
        z = hbm.solve(sys_, 1.0, hb.N, nu=nu, stability=False).coefficients.ravel()
        z = z + 0.02 * hb.scale * rng.standard_normal(hb.size)
    else:
        z = 0.5 * rng.standard_normal(hb.size)
    w = 0.93
    R, J, dw, da = hb.residual(z, w, amp=0.7)
    for j in range(hb.size):
        h = 1e-6 * hb.scale[j]
        e = np.zeros(hb.size)
        e[j] = h
        fd = (hb.residual(z + e, w, 0.7, False)[0] - hb.residual(z - e, w, 0.7, False)[0]) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-5, atol=1e-7 * np.abs(J).max())
    hw = 1e-6
    fdw = (hb.residual(z, w + hw, 0.7, False)[0] - hb.residual(z, w - hw, 0.7, False)[0]) / (2 * hw)
    np.testing.assert_allclose(dw, fdw, rtol=1e-6, atol=1e-8 * np.abs(dw).max())
    fda = (hb.residual(z, w, 0.7 + 1e-6, False)[0] - hb.residual(z, w, 0.7 - 1e-6, False)[0]) / 2e-6
    np.testing.assert_allclose(da, fda, rtol=1e-6, atol=1e-12)


def test_linear_system_matches_exact_response(linear2):
    lin = linear2
    for w in (0.4, 1.1, 2.5):
        sol = hbm.solve(lin, w, harmonics=4, stability=False)
        assert sol.success
        exact = lin.harmonic_response(w)
        Z = sol.coefficients
        np.testing.assert_allclose(Z[:, 0], exact[0].real, rtol=1e-10)
        for k in (1, 3):
            got = Z[:, 2 * k - 1] - 1j * Z[:, 2 * k]  # a_k - i b_k
            np.testing.assert_allclose(got, exact[k], rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(Z[:, [3, 4, 7, 8]], 0.0, atol=1e-14)  # harmonics 2 and 4 absent


def test_duffing_one_harmonic_backbone_and_fold_passage():
    duff = dl.DuffingOscillator(m=1.0, c=0.05, k=1.0, gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=1, step=0.02)
    assert sw.success, sw.message
    w = np.array([q.omega_bar for q in sw.points])
    A = np.array([np.hypot(*q.coefficients[0, 1:3]) for q in sw.points])
    # every point on the analytic amplitude-frequency curve
    np.testing.assert_allclose(duff.one_harmonic_residual(A, w * duff.omega_ref), 0.0, atol=1e-8)
    # the hardening curve folds twice: the path turned back and then forward again
    assert len(sw.folds) == 2
    assert np.any(np.diff(w) < 0)
    # the middle branch, where omega_bar runs backwards between the folds, is
    # unstable; the points well before and after are stable
    backwards = np.concatenate([[False], np.diff(w) < 0])
    stable = np.array([q.stable for q in sw.points])
    assert backwards.sum() > 5
    inner = np.nonzero(backwards)[0][1:-1]
    assert not stable[inner].any()
    assert stable[:5].all() and stable[-5:].all()


def test_hill_exponents_against_floquet_multipliers():
    duff = dl.DuffingOscillator(m=1.0, c=0.05, k=1.0, gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=9, step=0.02, stability="every")
    w = np.array([q.omega_bar for q in sw.points])
    i_top = int(np.argmax([np.hypot(*q.coefficients[0, 1:3]) for q in sw.points]))
    checked = {True: 0, False: 0}
    for q in (sw.points[i_top - 5], sw.points[i_top + 8]):
        T = q.period

        def var(t, y, q=q):
            x = q(np.array([t]))[0, 0]
            kt = duff.k + 3 * duff.gamma * x**2
            Y = y.reshape(2, 2)
            A = np.array([[0.0, 1.0], [-kt / duff.m, -duff.c / duff.m]])
            return (A @ Y).ravel()

        mono = solve_ivp(var, (0, T), np.eye(2).ravel(), rtol=1e-12, atol=1e-12).y[:, -1].reshape(2, 2)
        mu = np.sort_complex(np.linalg.eigvals(mono))
        s = q.exponents
        mu_hill = np.exp(s * T)
        # Hill's exponents are defined up to i k Omega; compare the multipliers
        for m_ in mu:
            assert np.min(np.abs(mu_hill - m_)) < 1e-6 * max(1.0, abs(m_))
        # Hill's verdict and the monodromy's, under the one criterion
        assert q.stable == dl._stability.stable_multipliers(mu)
        checked[q.stable] += 1
    assert checked == {True: 1, False: 1}, "one stable and one unstable point should be checked"
    assert w.size > 10


def test_driveline_sweep_converges_everywhere_with_small_residual(p):
    sys_ = dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    sw = hbm.sweep(sys_, (0.5, 1.5), harmonics=6, stability=False)
    assert sw.success, sw.message
    df = sw.to_frame()
    assert list(df.columns) == dl.response.columns(sys_) + ["segment"]
    assert list(df.columns)[:15] == [
        "omega_bar", "delta1_max", "delta1_mean", "delta1_min", "delta2_max", "delta2_mean", "delta2_min",
        "delta2_rms", "force_max", "force_min", "regime", "converged", "stable", "iterations", "residual"]
    assert df.attrs["units"]["delta2_max"] == "m" and df.attrs["units"]["force_max"] == "N"
    assert (df["residual"] <= sw.settings["tol"]).all()
    assert df["converged"].all()
    assert df["omega_bar"].iloc[0] == 0.5 and df["omega_bar"].iloc[-1] == 1.5
    assert set(df["regime"]) == {"no-impact", "single-sided", "double-sided"}


def test_solve_finds_double_sided_solution_on_its_own(p):
    sys_ = dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    sol = hbm.solve(sys_, 1.0, harmonics=6)
    assert sol.success and sol.residual <= 1e-10
    assert sol.stats()["regime"] == "double-sided"
    # the same solution as the continuation reaches
    sw = hbm.sweep(sys_, (0.9, 1.0), harmonics=6, stability=False)
    np.testing.assert_allclose(sol.coefficients, sw.points[-1].coefficients, rtol=0,
                               atol=1e-8 * np.abs(sol.coefficients).max())
    th = sol.time_history()
    assert list(th.columns) == ["t", "delta1", "delta2", "delta3", "F_gu"]
    assert th["t"].iloc[-1] < sol.period
    # refined extremes are at least as extreme as the samples, and close to them
    st = sol.stats()
    assert st["force_max"] >= th["F_gu"].max() - 1e-9
    assert st["force_max"] == pytest.approx(th["F_gu"].max(), rel=1e-4)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(harmonics=0), "harmonics must be an integer >= 1, got 0"),
        (dict(harmonics=2.5), "harmonics must be an integer >= 1, got 2.5"),
        (dict(nu=0), "nu must be an integer >= 1"),
        (dict(harmonics=6, n_time=8), "n_time must be an integer >= 13, got 8; pass at least 2N\\+1"),
        (dict(harmonics=6, n_time=100), "n_time must be a power of two, got 100"),
        (dict(tol=0.0), "tol must be a positive number"),
        (dict(max_iter=0), "max_iter must be an integer >= 1"),
        (dict(max_halvings=0), "max_halvings must be an integer >= 1, got 0; pass the line search's trial steps"),
        (dict(max_halvings=2.5), "max_halvings must be an integer >= 1, got 2.5"),
    ],
)
def test_bad_discretisation_raises(p, kwargs, match):
    sys_ = dl.Driveline(p, dl.ExactBacklash(b=p.b))
    with pytest.raises(ValueError, match=match):
        hbm.solve(sys_, 1.0, **kwargs)


@pytest.mark.parametrize("w", [0.0, -1.0, float("nan"), "fast"])
def test_bad_frequency_raises(p, w):
    sys_ = dl.Driveline(p, dl.ExactBacklash(b=p.b))
    with pytest.raises(ValueError, match="omega_bar must be"):
        hbm.solve(sys_, w)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(omega_bar=(1.5, 0.5)), "low < high"),
        (dict(omega_bar=(1.0, 1.0)), "low < high"),
        (dict(omega_bar=(0.0, 1.0)), "omega_bar must be a positive number, got 0.0"),
        (dict(omega_bar=1.0), "pair"),
        (dict(method="secant"), "method must be one of 'arclength', 'natural', got 'secant'"),
        (dict(direction="sideways"), "direction must be one of 'up', 'down'"),
        (dict(step=-0.1), "step must be a positive number, got -0.1"),
        (dict(max_halvings=True), "max_halvings must be an integer >= 1, got True"),
        (dict(max_halvings=-3), "max_halvings must be an integer >= 1, got -3"),
    ],
)
def test_bad_sweep_arguments_raise(p, kwargs, match):
    sys_ = dl.Driveline(p, dl.ExactBacklash(b=p.b))
    args = dict(omega_bar=(0.5, 1.5)) | kwargs
    with pytest.raises(ValueError, match=match):
        hbm.sweep(sys_, **args)


def test_the_line_search_limit_is_a_setting_of_the_sweep(p):
    """Table 3's base procedure for Model III at N = 6 (eps2 = 1e-5 mm): natural stepping is accomplished
    with the default limit (30 trial steps) and stops with 8, where an iteration needs more, at the same
    frequency as the design page's measurement; every point before the stop is the same to the bit (a
    limit that is not reached changes nothing)."""
    sys_ = dl.Driveline(p)
    kw = dict(harmonics=6, n_time=hbm.default_n_time(6), method="natural", step=0.005, max_iter=40,
              stop_on_failure=True, stability=False)
    full = hbm.sweep(sys_, (0.5, 1.5), **kw)
    strict = hbm.sweep(sys_, (0.5, 1.5), max_halvings=8, **kw)
    assert full.status == dl.response.SweepStatus.COMPLETE and full.settings["max_halvings"] == 30
    assert strict.status == dl.response.SweepStatus.STOPPED and strict.settings["max_halvings"] == 8
    assert strict.failures[0].omega_bar == pytest.approx(1.06) and "line search" in strict.failures[0].message
    assert 0 < len(strict.points) < len(full.points)
    for a, b in zip(strict.points, full.points):
        assert a.omega_bar == b.omega_bar and np.array_equal(a.coefficients, b.coefficients)
    # every point records the limit it was solved with, the first (a fresh solve) too
    assert {q.settings["max_halvings"] for q in strict.points} == {8}
    assert {q.settings["max_halvings"] for q in full.points} == {30}
    assert hbm.solve(sys_, 0.8, harmonics=6, max_halvings=5, stability=False).settings["max_halvings"] == 5


def test_a_sweeps_points_record_the_iterations_they_were_solved_with(p):
    """The first point of a sweep is a fresh solve (hbm.solve's 40 iterations), the others take the sweep's
    max_iter, and each point's settings say which (as the sweep's docstring does)."""
    sw = hbm.sweep(dl.Driveline(p), (0.5, 0.52), harmonics=6, method="natural", step=0.01, max_iter=8,
                   stability=False)
    assert sw.success and len(sw.points) == 3 and sw.settings["max_iter"] == 8
    assert [q.settings["max_iter"] for q in sw.points] == [40, 8, 8]


def test_not_a_system_raises():
    with pytest.raises(ValueError, match="system must be a system of the protocol"):
        hbm.HarmonicBalance(object(), 3)


def test_natural_and_down_sweeps(p):
    sys_ = dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    nat = hbm.sweep(sys_, (0.6, 0.7), harmonics=6, method="natural", step=0.01, stability=False)
    assert nat.success and len(nat.points) == 11
    down = hbm.sweep(sys_, (0.6, 0.7), harmonics=6, direction="down", stability=False)
    assert down.points[0].omega_bar == 0.7 and down.points[-1].omega_bar == 0.6
    # both find the same (non-impacting, unique) solution at 0.65
    a = [q for q in nat.points if abs(q.omega_bar - 0.65) < 1e-12][0]
    b = hbm.solve(sys_, 0.65, 6, guess=down.points[-1], stability=False)
    np.testing.assert_allclose(a.coefficients, b.coefficients, atol=1e-9 * np.abs(a.coefficients).max())


@pytest.mark.slow
def test_default_sweeps_complete_model_III_at_every_N_of_the_paper(p):
    """hbm.sweep with its defaults completes Model III at eps2 = 1e-5 mm for N = 6-12 at the default
    samples. (An earlier orientation rule of the continuation turned the N = 12 path back over itself
    at omega_bar = 1.093, which doubling the samples had papered over: tests/test_continuation.py.)"""
    sys_ = dl.Driveline(p)
    for N in (6, 8, 10, 12):
        sw = hbm.sweep(sys_, harmonics=N, stability=False)
        assert sw.success, (N, sw.message, sw.settings["n_time_tried"])
        assert sw.points[-1].omega_bar == 1.5
        assert all(q.n_time == sw.settings["n_time"] for q in sw.points)
        tried = sw.settings["n_time_tried"]
        assert tried[0]["n_time"] == hbm.default_n_time(N) and tried[-1]["status"] == 0
        assert [t["n_time"] for t in tried] == [hbm.default_n_time(N)]


def test_coefficients_of_samples_round_trip_against_explicit_sums():
    """The DFT of samples of a known trigonometric polynomial gives back its coefficients, truncated
    or not, with the fewest samples that determine them (2N + 1); and the discretisation's synthesis
    is its inverse."""
    rng = np.random.default_rng(3)
    N, m = 5, 11
    Z = rng.normal(size=(2, 2 * N + 1))
    tau = 2 * np.pi * np.arange(m) / m
    k = np.arange(1, N + 1)
    X = Z[:, :1] + Z[:, 1::2] @ np.cos(np.outer(k, tau)) + Z[:, 2::2] @ np.sin(np.outer(k, tau))
    np.testing.assert_allclose(hbm.coefficients_of_samples(X, N), Z, atol=1e-13)
    np.testing.assert_allclose(hbm.coefficients_of_samples(X, 2), Z[:, :5], atol=1e-13)
    with pytest.raises(ValueError, match="at least 2N"):
        hbm.coefficients_of_samples(X[:, :10], 5)
    lin = dl.LinearSystem(np.eye(2), 0.1 * np.eye(2), np.eye(2),
                          dl.Excitation(mean=np.zeros(2), harmonics={1: np.ones(2, dtype=complex)}))
    hb = hbm.HarmonicBalance(lin, 4, n_time=64)
    Z4 = rng.normal(size=(2, 9))
    np.testing.assert_allclose(hbm.coefficients_of_samples(hb.time_samples(Z4.ravel()), 4), Z4, atol=1e-13)


def test_stability_changes_are_located_at_the_crossing_and_classified():
    """A hardening Duffing oscillator: the middle sheet between the two folds is unstable by one multiplier
    that crosses +1 at each fold; the changes, bisected on the branch, sit on the located folds."""
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=3, step=0.02, stability="every")
    assert sw.success
    counts = hbm.unstable_counts(sw)
    assert set(counts) == {0, 1}
    ch = hbm.stability_changes(sw)
    folds = hbm.locate_folds(sw)
    assert len(ch) == len(folds) == 2 and (ch["kind"] == "fold").all()
    np.testing.assert_allclose(sorted(ch["omega_bar"]), sorted(folds["omega_bar"]), atol=1e-6)
    assert list(ch["unstable_after"]) == [1, 0] and (np.abs(ch["multiplier_abs"] - 1) < 1e-3).all()


def test_the_crossed_multiplier_is_the_one_that_changed_side_not_the_nearest_to_the_circle():
    from driveline._stability import TOL, crossed_multiplier, crossing_kind

    r = np.exp(2 * np.pi * TOL)
    # a lightly damped pair sits nearer the circle than the real multiplier that crosses it
    before = np.array([0.999 * np.exp(1.0j), 0.999 * np.exp(-1.0j), 0.97, 0.2])
    after = np.array([0.9991 * np.exp(1.0j), 0.9991 * np.exp(-1.0j), 1.03, 0.2])
    m = crossed_multiplier(before, after)
    assert m == 1.03 and crossing_kind(m) == "fold"
    # a pair crossing (Neimark-Sacker) beside a real multiplier that stays inside
    m = crossed_multiplier([0.9 * np.exp(1.4j), 0.9 * np.exp(-1.4j), 0.999], [1.2 * np.exp(1.4j), 1.2 * np.exp(-1.4j), 0.999])
    assert abs(m) == pytest.approx(1.2) and crossing_kind(m) == "Neimark-Sacker"
    # one side only, or no pair on opposite sides: the multiplier nearest the circle |mu| = exp(2 pi TOL)
    assert crossed_multiplier(None, [0.5, -0.9999]) == -0.9999
    assert crossed_multiplier([0.5, 1.5], None) == 1.5
    assert crossed_multiplier([0.5, r + 0.1], [0.5, r + 0.2]) == r + 0.2
    with pytest.raises(ValueError, match="needs the multipliers of at least one point"):
        crossed_multiplier(None, [])
    # of a crossing pair, the member above the real axis, in either order and whichever rounds nearer
    pair = [1.2 * np.exp(-1.4j) * (1 + 1e-15), 1.2 * np.exp(1.4j)]
    for after in (pair, pair[::-1]):
        m = crossed_multiplier([0.9 * np.exp(1.4j), 0.9 * np.exp(-1.4j)], after)
        assert m.imag > 0 and np.angle(m) == pytest.approx(1.4)


@pytest.mark.parametrize("aft, n_time", [("sampled", 4096), ("exact", 64)])
def test_a_pickled_discretisation_is_rebuilt_to_the_bit_and_stays_small(p, aft, n_time):
    # pickled as its arguments (not its megabytes of operators), rebuilt by __init__: the same arrays
    import pickle

    system = dl.Driveline(p) if aft == "sampled" else dl.Driveline(p, dl.ExactBacklash)
    hb = hbm.HarmonicBalance(system, 12, n_time=n_time, aft=aft)
    z = hb.linear_guess(0.8)
    R, J, dw, _ = hb.residual(z, 0.8)          # fills the cached AFT matrices
    blob = pickle.dumps(hb)
    assert len(blob) < 20_000, len(blob)
    back = pickle.loads(blob)
    assert type(back) is type(hb) and back.aft == aft and (back.N, back.nu, back.n_time) == (12, 1, n_time)
    for name, a in vars(hb).items():
        if isinstance(a, np.ndarray):
            assert np.array_equal(getattr(back, name), a), name
    R2, J2, dw2, _ = back.residual(z, 0.8)
    assert np.array_equal(R2, R) and np.array_equal(J2, J) and np.array_equal(dw2, dw)
