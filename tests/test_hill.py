"""Hill's method against the monodromy (driveline.hbm.discretisation.HarmonicBalance.hill_exponents,
driveline.studies.mechanism.hbm_orbit_monodromy): the exponents selected by their eigenvectors (one per
family lambda + i k Omega, no multiplier twice) on a linear system, a Duffing oscillator and the paper's
driveline at N = 8."""

import numpy as np
import pytest

import driveline as dl
from driveline import hbm
from driveline.studies import mechanism as me


def _no_repeats(mu, rel=1e-9):
    """No multiplier repeats another, except the conjugate of a complex one."""
    mu = np.asarray(mu)
    for i in range(mu.size):
        for j in range(i + 1, mu.size):
            if abs(mu[i] - mu[j]) <= rel * max(abs(mu[i]), abs(mu[j]), 1e-300):
                return False
    return True


def _family_distance(s, ref, Omega):
    """For each exponent of ``ref``, the distance of the nearest of ``s`` up to shifts i k Omega (in s T)."""
    T = 2 * np.pi / Omega
    d = (np.asarray(s)[:, None] - np.asarray(ref)[None, :]) * T / (2j * np.pi)
    return np.min(2 * np.pi * np.abs(d - np.round(d.real)), axis=0)


def test_hill_gives_the_eigenvalues_of_a_linear_system_once_each():
    M, C, K = np.diag([1.0, 2.0]), np.array([[0.3, -0.1], [-0.1, 0.2]]), np.array([[3.0, -1.0], [-1.0, 2.0]])
    lin = dl.LinearSystem(M, C, K, dl.Excitation(np.zeros(2), {1: np.array([1.0, 0.0])}))
    # the exact exponents: the eigenvalues of the first-order system
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    exact = np.linalg.eigvals(A)
    for w, N in ((0.7, 3), (1.3, 6), (0.35, 8)):
        hb = hbm.HarmonicBalance(lin, N)
        z = hb.linear_guess(w)   # the exact response of a linear system
        s = hb.hill_exponents(z, w)
        assert s.size == 4
        # the centred members themselves (the eigenvectors are single harmonics: the k = 0 ones)
        np.testing.assert_allclose(np.sort_complex(s), np.sort_complex(exact), rtol=1e-10, atol=1e-12)
        assert _no_repeats(np.exp(s * 2 * np.pi / hb.Omega(w)))


@pytest.fixture(scope="module")
def duffing_sheets():
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=9, step=0.02, stability=False)
    assert sw.success
    (w,) = me.between_folds(sw, hbm.locate_folds(sw))
    sols = sw.at(w)
    assert len(sols) == 3
    return duff, sols


def test_hill_matches_the_monodromy_of_the_duffing_on_its_three_sheets(duffing_sheets):
    duff, sols = duffing_sheets
    unstable = []
    for q in sols:
        hbm.stability(q)
        mono = me.hbm_orbit_monodromy(duff, q)
        abs_diff, diff = me.spectrum_distance(q.multipliers, mono)
        # N = 9 resolves the perturbation: the two agree to the integration's tolerance
        assert diff < 1e-6, (q.multipliers, mono)
        assert np.max(_family_distance(q.exponents, np.log(mono.astype(complex)) / q.period, q.hb.Omega(q.omega_bar))) < 1e-6
        assert _no_repeats(q.multipliers)
        unstable.append(int(q.unstable_multipliers))
    assert unstable == [0, 1, 0]


@pytest.mark.parametrize("omega_bar, before", [
    (0.95, [0.98018, 0.98018, 0.71866, 0.71866, 5.4e-5, 9.5e-22]),
    (1.0, [0.98116, 0.98116, 0.98116, 0.98116, 0.73030, 0.73030])])
def test_hill_matches_the_monodromy_along_the_driveline_hbm_orbit_at_n8(p, omega_bar, before):
    """The paper's driveline, Model III, N = 8. Hill's multipliers and those of the variational equation
    along the same truncated orbit differ by Hill's truncation of the perturbation to 8 harmonics and the
    sampling of the Jacobian (512 samples; the mesh stiffness switches within eps2): measured 0.0125 in
    modulus at omega_bar 0.95 (0.0035 at N = 12, so it is truncation) and 1.5e-4 at 1.0, so within 0.02.
    The selection nearest the real axis (``before``) gave one family twice (|mu| 0.981 four times at 1.0)."""
    q = hbm.solve(dl.Driveline(p), omega_bar, harmonics=8)
    mono = me.hbm_orbit_monodromy(q.system, q)
    abs_diff, diff = me.spectrum_distance(q.multipliers, mono)
    assert abs_diff < 0.02 and diff < 0.02, (np.abs(q.multipliers), np.abs(mono))
    assert q.unstable_multipliers == dl._stability.unstable_count(mono) == 0
    # no multiplier twice (the defect: the 0.98 family selected twice at omega_bar 1.0)
    assert _no_repeats(q.multipliers)
    mods = np.sort(np.abs(q.multipliers))[::-1]
    np.testing.assert_allclose(mods[:4], np.sort(np.abs(mono))[::-1][:4], atol=0.02)
    assert mods[1] - mods[2] > 0.2   # the two slow pairs, each once
    if omega_bar == 1.0:
        assert np.sum(np.isclose(np.abs(before), 0.98116, atol=1e-5)) == 4


def test_hills_spectrum_holds_the_selected_exponents_and_its_eigenvalues_alone_are_the_same(p):
    q = hbm.solve(dl.Driveline(p), 1.0, harmonics=8)
    z = q.coefficients.ravel()
    s, V = q.hb.hill_spectrum(z, q.omega_bar)
    assert s.size == V.shape[1] == 2 * q.hb.size
    np.testing.assert_allclose(q.hb.select_exponents(s, V, q.omega_bar), q.hb.hill_exponents(z, q.omega_bar))
    sel = q.hb.hill_exponents(z, q.omega_bar)
    assert all(np.min(np.abs(s - x)) < 1e-9 * max(1.0, abs(x)) for x in sel)
    alone = q.hb.hill_spectrum(z, q.omega_bar, vectors=False)
    assert all(np.min(np.abs(alone - x)) < 1e-6 * max(1.0, abs(x)) for x in s)


def test_the_contact_harmonic_is_the_mesh_modes_frequency(p):
    """In double-sided contact the perturbation's fastest motion is the linear system's with the full mesh
    stiffness: its largest natural frequency over Omega."""
    sysm = dl.Driveline(p)
    q = hbm.solve(sysm, 1.0, harmonics=8)
    assert q.stats()["delta2_max"] > 0.5 * p.b        # in contact during the period
    M, C, K = (np.asarray(a, float) for a in (sysm.M, sysm.C, sysm.K))
    x = np.zeros((M.shape[0], 1))
    x[1] = 0.5 * p.b + 10 * p.eps2                     # deep in contact: the full mesh stiffness
    Kc = K + sysm.nonlinear_jacobian(x[:, 0])
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, Kc), -np.linalg.solve(M, C)]])
    expected = np.max(np.abs(np.linalg.eigvals(A).imag)) / q.hb.Omega(q.omega_bar)
    assert me.contact_harmonic(sysm, q) == pytest.approx(expected, rel=1e-6)
    assert 50 < expected < 150          # far above the orbit's N


@pytest.mark.slow
def test_raising_the_perturbations_harmonics_brings_hill_to_the_monodromy(p):
    """Model III at N = 8, omega_bar 1.11763 (the outer sheet where Hill and the monodromy along the orbit
    differ by 0.65 in a sorted modulus): the monodromy's real multiplier 0.649 is in none of Hill's
    eigenvalues at the orbit's own N, with its samples or 16 times as many, and is held within 0.05 once the
    perturbation reaches 2.5 times the contact harmonic; the orbit is the same throughout."""
    sysm = dl.Driveline(p)
    sw = hbm.sweep(sysm, (0.5, 1.5), harmonics=8, n_time=hbm.default_n_time(8))
    q = sw.at(1.11763)[0]
    mono = me.hbm_orbit_monodromy(sysm, q)
    hbm.stability(q)
    assert me.spectrum_distance(q.multipliers, mono)[0] > me.HILL_MATCH   # the disagreement
    nc = me.contact_harmonic(sysm, q)
    r = me.hill_refinement(sysm, q, (8, 8, int(np.ceil(2.5 * nc))), mono, (q.hb.n_time, 16 * q.hb.n_time, None))
    assert list(r["contains"]) == [False, False, True], r      # held by the spectrum once resolved
    assert r["spectrum_distance"].iloc[2] < 0.2 * r["spectrum_distance"].iloc[0]
