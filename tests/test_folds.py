"""Folds continued in a second parameter (driveline.folds) against the one-harmonic Duffing oscillator's
analytic fold set, and the cusps of Model III's branch (driveline.studies.cusps)."""

import math

import numpy as np
import pytest

import driveline as dl
from driveline import continuation as co
from driveline import folds, hbm

# the Duffing oscillator m x'' + c x' + k x + gamma x^3 = amp F cos(w t): mu = amp, lam = omega_bar (= w)
M, C, K, GAMMA, F = 1.0, 0.05, 1.0, 1.0, 0.05
BETA = 0.75 * GAMMA


def duffing_fun(harmonics=1):
    """``fun(u, omega_bar, amp) -> (R, R_u, R_omega_bar, R_amp)`` of the Duffing oscillator's harmonic balance."""
    hb = hbm.HarmonicBalance(dl.DuffingOscillator(M, C, K, GAMMA, F), harmonics)
    s, fs = hb.scale, hb.f_scale

    def fun(u, lam, mu, jacobian=True):
        R, J, dw, da = hb.residual(u * s, lam, mu, jacobian)
        if not jacobian:
            return R / fs, None, None, None
        return R / fs, J * s[None, :] / fs, dw / fs, da / fs

    return hb, fun


def analytic_cusp():
    """The cusp of the one-harmonic relation A^2 [(k - m w^2 + beta A^2)^2 + (c w)^2] = F^2: the cubic in
    Z = A^2 has a triple root where sigma = k - m w^2 = -sqrt(3) c w, Z = 2 c w / (sqrt(3) beta), and
    F^2 = 8 (c w)^3 / (3 sqrt(3) beta). Returns (amp, w, Z) there."""
    w = (math.sqrt(3) * C + math.sqrt(3 * C * C + 4 * M * K)) / (2 * M)
    F2 = 8 * (C * w) ** 3 / (3 * math.sqrt(3) * BETA)
    return math.sqrt(F2) / F, w, 2 * C * w / (math.sqrt(3) * BETA)


def cubic_and_slope(Z, w, amp):
    """g(Z) / F^2 and g'(Z) relative to its terms: g(Z) = Z [(sigma + beta Z)^2 + (c w)^2] - (amp F)^2 is zero
    on the relation, and g' = d g / d Z is zero where d omega / d A = 0 (a fold in omega)."""
    sig = K - M * w**2
    g = Z * ((sig + BETA * Z) ** 2 + (C * w) ** 2) / (amp * F) ** 2 - 1.0
    terms = np.array([3 * BETA**2 * Z**2, 4 * sig * BETA * Z, sig**2 + (C * w) ** 2])
    return g, terms.sum() / np.abs(terms).sum()


@pytest.fixture(scope="module")
def duffing_folds():
    """The folds of the one-harmonic branch at amp = 1, each continued downward in amp."""
    hb, fun = duffing_fun()
    sw = hbm.sweep(hb.system, (0.5, 2.0), harmonics=1, stability=False)
    fd = hbm.locate_folds(sw)
    assert len(fd) == 2
    T = hbm.tangents(sw)
    curves = []
    for i in fd["index"]:
        pt, _, complete = co.locate_fold(hb.scaled(), hbm.path_point(sw.points[i]), T[i],
                                         hbm.path_point(sw.points[i + 1]))
        assert complete
        curves.append(folds.fold_curve(fun, pt[:-1], pt[-1], 1.0, (1.0, 0.1)))
    return fun, fd, curves


def test_the_cusp_is_the_analytic_one(duffing_folds):
    """Both folds' curves turn back in amp at the cusp where the cubic in A^2 has a triple root."""
    _, _, curves = duffing_folds
    amp_c, w_c, Z_c = analytic_cusp()
    for cur in curves:
        assert cur.success and cur.status == co.TURNED_BACK
        assert len(cur.cusps) == 1
        c = cur.cusps[0]
        assert c.kind == "min" and c.complete
        assert c.mu == pytest.approx(amp_c, rel=1e-6)
        assert c.lam == pytest.approx(w_c, rel=1e-6)
        assert c.u[1] ** 2 + c.u[2] ** 2 == pytest.approx(Z_c, rel=1e-5)


def test_each_fold_curve_comes_back_on_the_partner_fold(duffing_folds):
    """Past the cusp the curve is the other fold: it leaves the range through amp = 1 where that fold is."""
    _, fd, curves = duffing_folds
    for k, cur in enumerate(curves):
        m1, m2, l1, l2 = cur.mu[-2], cur.mu[-1], cur.lam[-2], cur.lam[-1]
        w = l1 + (1.0 - m1) * (l2 - l1) / (m2 - m1)
        assert w == pytest.approx(fd["omega_bar"].iloc[1 - k], abs=5e-3)


def test_the_curve_satisfies_the_analytic_fold_condition(duffing_folds):
    """Every point: on the amplitude-frequency relation (g = 0) and a fold of it (d omega / dA = 0)."""
    _, _, curves = duffing_folds
    for cur in curves:
        assert len(cur.mu) > 10 and np.ptp(cur.mu) > 0.6
        np.testing.assert_allclose(cur.u[:, 0], 0.0, atol=1e-12)           # no mean for the odd law
        for u, w, amp in zip(cur.u, cur.lam, cur.mu):
            g, slope = cubic_and_slope(u[1] ** 2 + u[2] ** 2, w, amp)
            assert abs(g) < 1e-9 and abs(slope) < 1e-8


def test_the_curve_points_are_the_folds_of_a_sweep_at_their_amplitude(duffing_folds):
    """At points of the curve on either side of the cusp, away from it (where the sweep resolves the fold
    pair), the located fold of an ordinary frequency sweep (forcing amp F) is the curve's omega_bar."""
    _, _, curves = duffing_folds
    cur = curves[0]
    far = np.nonzero(cur.mu > 0.5)[0]
    for j in (far[1], far[len(far) // 2 - 1], far[len(far) // 2 + 1], far[-2]):
        amp, w = cur.mu[j], cur.lam[j]
        sw = hbm.sweep(dl.DuffingOscillator(M, C, K, GAMMA, amp * F), (0.5, 2.0), harmonics=1, step=0.002,
                       stability=False)
        got = hbm.locate_folds(sw)["omega_bar"].to_numpy()
        assert np.min(np.abs(got - w)) < 1e-8, (amp, w, got)


def extended_jacobian_error(system, U, mu, h=1e-6):
    """Largest difference of the extended system's Jacobian (in U and mu) from central differences of its
    residual, relative to the Jacobian's largest entry."""
    G, A, Gm = system(U, mu)
    full = np.column_stack([A, Gm])
    fd = np.empty_like(full)
    x = np.append(U, mu)
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h * max(1.0, abs(x[j]))
        gp = system((x + e)[:-1], (x + e)[-1], False)[0]
        gm = system((x - e)[:-1], (x - e)[-1], False)[0]
        fd[:, j] = (gp - gm) / (2 * e[j])
    return float(np.max(np.abs(full - fd)) / np.max(np.abs(full)))


def test_the_extended_jacobian_is_the_derivative_of_its_residual():
    """Three harmonics (harmonics coupled by the cubic), at a point off the fold set, phi arbitrary."""
    hb, fun = duffing_fun(harmonics=3)
    z = hbm.solve(hb.system, 1.1, harmonics=3, stability=False).coefficients.ravel() / hb.scale
    rng = np.random.default_rng(1)
    phi = rng.normal(size=z.size)
    system = folds.FoldSystem(fun, phi / np.linalg.norm(phi))
    U = system.pack(z, phi, 1.1)
    assert extended_jacobian_error(system, U, 0.8) < 1e-8


def test_max_cusps_stops_past_the_cusp():
    hb, fun = duffing_fun()
    sw = hbm.sweep(hb.system, (0.5, 2.0), harmonics=1, stability=False)
    i = int(hbm.locate_folds(sw)["index"].iloc[0])
    T = hbm.tangents(sw)
    pt, _, _ = co.locate_fold(hb.scaled(), hbm.path_point(sw.points[i]), T[i], hbm.path_point(sw.points[i + 1]))
    cur = folds.fold_curve(fun, pt[:-1], pt[-1], 1.0, (1.0, 0.1), max_cusps=1)
    assert cur.status == co.STOPPED and cur.success and len(cur.cusps) == 1
    assert cur.cusps[0].index == len(cur.mu) - 2
    with pytest.raises(ValueError, match="normal must be"):
        folds.fold_start(fun, pt[:-1], pt[-1], 1.0, normal=np.zeros(3))
    with pytest.raises(ValueError, match="renew must be"):
        folds.fold_curve(fun, pt[:-1], pt[-1], 1.0, (1.0, 0.1), renew=1.5)


@pytest.mark.slow
def test_model_iii_cusp_of_eight_harmonics():
    """The study for N = 8: the fold pair of the branch at 0.7 of the base bisection threshold meets at one
    cusp below the (committed) threshold; each curve comes back on the other fold; the Jacobian
    (with the eps2 derivative by central differences in log10 eps2) checked at the start fold."""
    import pandas as pd

    from driveline.paths import DATA_DIR
    from driveline.studies import cusps

    t4 = pd.read_csv(DATA_DIR / "results" / "table4_min_eps2.csv")
    thr = float(t4[(t4["family"] == "base") & (t4["harmonics"] == 8)]["eps2_min_m"].iloc[0])
    df = cusps.fold_curves.uncached(thresholds={8: thr}, workers=1)
    f = df[df["fold"] >= 0]
    assert len(f) == 2 and (f["status"] == co.TURNED_BACK).all() and f["cusp_located"].all()
    assert sorted(f["partner"]) == [0, 1] and (f["partner"].to_numpy() != f["fold"].to_numpy()).all()
    e = f["eps2_cusp_m"].to_numpy()
    assert e[0] == pytest.approx(e[1], rel=1e-8)
    assert f["eps2_start_m"].iloc[0] < e[0] < f["eps2_threshold_m"].iloc[0]
    assert f["folds_at_threshold"].iloc[0] == 0
    row = cusps.cusp_table(df).iloc[0]
    assert row["eps2_cusp_m"] == pytest.approx(e[0]) and row["eps2_cusp_mm"] == pytest.approx(1e3 * e[0])
    assert not row["censored"] and row["fold_pairs"] == 1 and row["eps2_paper_m"] == pytest.approx(1e-6)
    # the extended Jacobian at a fold of the start sweep (its null vector from the SVD)
    p = dl.DrivelineParams.paper()
    e0 = float(f["eps2_start_m"].iloc[0])
    prob = cusps.ModelIIIFolds(p, 8)
    sw = hbm.sweep(dl.Driveline(p.replace(eps2=e0)), (0.5, 1.5), harmonics=8, n_time=prob.n_time, stability=False)
    i = int(hbm.locate_folds(sw)["index"].iloc[0])
    pt = hbm.path_point(sw.points[i])
    start = folds.fold_start(prob, pt[:-1], pt[-1], math.log10(e0))
    assert start.success and start.lam == pytest.approx(f["omega_bar_start"].min(), abs=1e-3)
    U = start.system.pack(start.u, start.phi, start.lam)
    assert extended_jacobian_error(start.system, U, start.mu) < 1e-7


def test_the_cusp_table_when_no_number_of_harmonics_has_a_fold_at_its_start():
    """fold_curves' table when every N's start sweep has no fold (its rows lack every cusp column): one row
    per N, no cusp, and the note that says why (before, a KeyError on eps2_cusp_m)."""
    import pandas as pd

    from driveline.studies import cusps

    common = {"eps2_max_m": 2.6e-6, "n_time": 512, "sweep_status": 0, "folds_at_start": 0, "folds_at_threshold": 0,
              "sweep_seconds": 1.0, "fold": -1, "status": -1, "message": "no fold at the start", "seconds": 0.0}
    df = pd.DataFrame([{"harmonics": N, "eps2_start_m": 0.7 * e, "eps2_threshold_m": e, **common}
                       for N, e in ((6, 1e-9), (8, 2e-8))])
    tab = cusps.cusp_table(df)
    assert list(tab["harmonics"]) == [6, 8]
    assert tab["eps2_cusp_m"].isna().all() and tab["omega_bar_cusp"].isna().all() and not tab["censored"].any()
    assert (tab["fold_pairs"] == 0).all() and (tab["eps2_bisection_m"] == [1e-9, 2e-8]).all()
    assert set(tab["note"]) == {"no fold at the start: any cusp lies below eps2_start_m"}


def test_an_n_without_a_fold_has_every_column_of_the_fold_curves_table():
    """fold_curves' row for an N whose start sweep has no fold (N = 6 at the committed Table 4 threshold)
    has every column of a fold's row, NaN where only a fold curve has a value: the table's columns do not
    depend on whether some N folds (before, a table of such rows only had no nfev, which the Table 4 study
    drops), in the order of the committed table."""
    import pandas as pd

    from driveline.paths import DATA_DIR
    from driveline.studies import cusps

    committed = pd.read_csv(DATA_DIR / "results" / "table4_fold_curves.csv")
    first = committed.iloc[0]
    assert first["harmonics"] == 6 and first["fold"] == -1     # the committed table's N = 6 has no fold
    df = cusps.fold_curves.uncached(thresholds={6: float(first["eps2_threshold_m"])}, workers=1)
    assert len(df) == 1 and df["fold"].iloc[0] == -1 and df["folds_at_start"].iloc[0] == 0
    written = df.drop(columns=["seconds", "sweep_seconds", "nfev"])    # as the Table 4 study writes it
    assert list(written.columns) == list(committed.columns)
    assert written[list(cusps._FOLD_ONLY[:-1])].isna().all(axis=None)
    assert cusps.cusp_table(df)["eps2_cusp_m"].isna().all()
