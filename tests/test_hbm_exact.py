"""The harmonic balance of piecewise-linear laws by the exact projection (no sampling, no smoothing).

Checked against the sampled AFT as its samples grow, against finite differences, against the
event-driven exact solution of a one-degree-of-freedom clearance oscillator (its orbit and its Floquet
multipliers), for grazing, and over the paper's driveline by the default sweep.
"""

import numpy as np
import pytest
from test_exact import Grazer  # the same one-DOF system with contacts past +-b/2

import driveline as dl
from driveline import exact, hbm


def oscillator(F1=0.3):
    """m x'' + c x' + k delta(x) = F0 + F1 cos(w t), an exact backlash of b = 0.2: impacts on both flanks."""
    return dl.ClearanceOscillator(m=1.0, c=0.05, k=1.0, backlash=dl.ExactBacklash(b=0.2), F0=0.0, F1=F1)


def test_auto_chooses_the_exact_projection_for_piecewise_linear_laws(p):
    assert hbm.HarmonicBalance(dl.Driveline(p, dl.ExactBacklash), 6).aft == "exact"
    assert hbm.HarmonicBalance(dl.Driveline(p), 6).aft == "sampled"
    assert hbm.HarmonicBalance(dl.Driveline(p, dl.ExactBacklash), 6, aft="sampled").aft == "sampled"
    with pytest.raises(ValueError, match="aft must be 'sampled' or 'auto' for this system"):
        hbm.HarmonicBalance(dl.Driveline(p), 6, aft="exact")
    with pytest.raises(ValueError, match="aft must be one of"):
        hbm.HarmonicBalance(dl.Driveline(p), 6, aft="analytic")


def test_the_sampled_aft_converges_to_the_exact_projection(drv_exact):
    """Same law, same N: the sampled residual at the exact solution falls like the sampling error
    (a kinked force: about 1/n_time^2), the exact projection is the limit."""
    r = hbm.solve(drv_exact, 1.0, 8, stability=False)
    assert r.success and r.aft == "exact"
    z = r.coefficients.ravel()
    errs = []
    for m in (2**10, 2**12, 2**14):
        hb_s = hbm.HarmonicBalance(drv_exact, 8, n_time=m, aft="sampled")
        R, _, _, _ = hb_s.residual(z, 1.0, jacobian=False)
        errs.append(np.linalg.norm(R) / hb_s.f_scale)
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-6
    assert errs[0] / errs[2] > 50                      # 16^2 = 256 for a clean 1/m^2, less with rounding
    # and the sampled solution approaches the exact one
    s = hbm.solve(drv_exact, 1.0, 8, n_time=2**14, guess=r, aft="sampled", stability=False)
    assert s.success
    np.testing.assert_allclose(s.coefficients, r.coefficients, rtol=0, atol=1e-4 * np.abs(r.coefficients).max())


def test_the_exact_jacobian_is_the_derivative_of_the_residual(drv_exact):
    r = hbm.solve(drv_exact, 1.0, 6, stability=False)
    hb = r.hb
    z = r.coefficients.ravel()
    _, J, dw, _ = hb.residual(z, 1.0)
    rng = np.random.default_rng(0)
    for _ in range(3):
        v = rng.normal(size=z.size) * hb.scale * 1e-6
        Rp = hb.residual(z + v, 1.0, jacobian=False)[0]
        Rm = hb.residual(z - v, 1.0, jacobian=False)[0]
        fd = (Rp - Rm) / 2
        assert np.linalg.norm(fd - J @ v) <= 1e-6 * np.linalg.norm(J @ v)
    Rp, Rm = hb.residual(z, 1.0 + 1e-7, jacobian=False)[0], hb.residual(z, 1.0 - 1e-7, jacobian=False)[0]
    np.testing.assert_allclose((Rp - Rm) / 2e-7, dw, rtol=1e-6, atol=1e-9 * np.abs(dw).max())


def _pair(mu):
    """A complex-conjugate pair of multipliers as the one with positive imaginary part."""
    return complex(mu[np.argmax(np.imag(mu))])


@pytest.mark.parametrize("w", [0.6, 0.9])
def test_the_clearance_oscillator_against_its_exact_orbit(w):
    """The analytical HBM of a clearance oscillator tends to the event-driven exact orbit as N grows:
    its RMS error falls, its extremes approach the exact ones, and Hill's multipliers tend to the
    eigenvalues of the exact monodromy matrix (transition and saltation matrices)."""
    osc = oscillator()
    ex = exact.steady_state(osc, w)
    assert ex.success and len(ex.events) >= 4, ex.message
    t, X, _ = ex.samples(4096)
    errs, mult = [], []
    for N in (4, 16, 64):
        r = hbm.solve(osc, w, N, guess=hbm.coefficients_of_samples(X, N), homotopy=False)
        assert r.success and r.aft == "exact", r.message
        _, Xh, _ = r.samples(4096)
        errs.append(np.sqrt(np.mean((Xh[0] - X[0]) ** 2)) / 0.1)
        mult.append(abs(_pair(r.multipliers) - _pair(ex.multipliers)))
    assert errs[0] > 10 * errs[1] > 100 * errs[2] and errs[2] < 1e-5, errs
    assert mult[0] > mult[2] and mult[2] < 1e-6, mult
    st_h, st_e = r.stats(), ex.stats()
    assert st_h["x_max"] == pytest.approx(st_e["x_max"], rel=1e-5)
    assert st_h["x_min"] == pytest.approx(st_e["x_min"], rel=1e-5)
    assert r.stable == ex.stable


def test_grazing_is_reported_not_averaged():
    """A response whose amplitude is b/2 touches the contacts tangentially: the exact projection says so;
    a little more forcing gives transversal contacts and no grazing."""
    w, h = 0.5, 0.1
    H = 1.0 / (1.0 - w**2 + 0.1j * w)
    r = hbm.solve(Grazer(F=h * (1 - 1e-13) / abs(H)), w, 3, stability=False)
    assert r.success and r.aft == "exact" and r.grazing
    assert r.stats()["x_max"] == pytest.approx(h, rel=1e-9)
    far = hbm.solve(Grazer(F=1.2 * h / abs(H)), w, 3, stability=False)
    assert far.success and far.grazing is False
    assert hbm.solve(dl.Driveline(dl.DrivelineParams.paper()), 1.0, 6, stability=False).grazing is None


def test_the_default_sweep_of_the_unsmoothed_driveline_completes(drv_exact):
    """N = 8: the branch folds (8 times) at grazings of the truncated motion; the default sweep follows
    it to the end of the range, every point converged."""
    sw = hbm.sweep(drv_exact, (0.5, 1.5), harmonics=8, stability=False)
    assert sw.status == 0, sw.message
    assert sw.settings["aft"] == "exact" and all(q.success for q in sw.points)
    assert max(q.residual for q in sw.points) <= 1e-10
    assert len(sw.folds) >= 2
