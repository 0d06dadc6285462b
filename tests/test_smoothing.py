"""Unit tests of the backlash models (layer 1 of DESIGN.md)."""

import math

import numpy as np
import pytest

import driveline as dl
from driveline.smoothing import step_arctan, step_arctan_prime, step_tanh, step_tanh_prime

B = 1e-4  # backlash [m]
H = B / 2


def models():
    return [
        dl.ExactBacklash(b=B),
        dl.ModelI(b=B, sigma=1e6),
        dl.ModelII(b=B, sigma=1e6),
        dl.ModelIII(b=B, eps2=1e-6, n=6),
        dl.ModelIII(b=B, eps2=1e-8, n=20),
        dl.ModelIII(b=B, eps2=1e-6, n=6, sigma=1e9),
    ]


@pytest.mark.parametrize("m", models(), ids=lambda m: repr(m))
def test_odd_symmetry_and_far_field(m):
    rho = np.linspace(-3 * B, 3 * B, 2001)
    np.testing.assert_allclose(m.delta(-rho), -m.delta(rho), rtol=0, atol=1e-18)
    far = np.array([-3 * B, -2 * B, 2 * B, 3 * B])
    # Model II's arctan tails decay only algebraically (about 1/(pi sigma^2 d))
    np.testing.assert_allclose(m.delta(far), far - np.sign(far) * H, rtol=0, atol=1e-6 * B)
    np.testing.assert_allclose(m.delta_prime(far), 1.0, rtol=0, atol=1e-6)


@pytest.mark.parametrize("m", models()[1:], ids=lambda m: repr(m))
def test_derivative_against_central_differences(m):
    # step small against the model's finest feature
    feature = 1.0 / m.sigma if getattr(m, "sigma", None) else m.eps2
    h = 1e-4 * feature
    rho = np.concatenate([
        np.linspace(-2 * B, 2 * B, 101),
        H + np.linspace(-30, 30, 61) * feature,
        -H + np.linspace(-30, 30, 61) * feature,
    ])
    if isinstance(m, dl.ModelIII):
        # keep clear of the points where the piecewise form has a jump in
        # its n-th (B1) or second (B2) derivative
        kinks = np.array([m.B1, m.B2, -m.B1, -m.B2])
        rho = rho[np.min(np.abs(rho[:, None] - kinks[None]), axis=1) > 10 * h]
    fd = (m.delta(rho + h) - m.delta(rho - h)) / (2 * h)
    np.testing.assert_allclose(m.delta_prime(rho), fd, rtol=1e-5, atol=1e-6)


def test_unit_steps_and_their_derivatives():
    x = np.linspace(-5e-3, 5e-3, 101)
    for s in (1e3, 1e6):
        for U, dU in ((step_tanh, step_tanh_prime), (step_arctan, step_arctan_prime)):
            h = 1e-5 / s
            np.testing.assert_allclose(dU(x, s), (U(x + h, s) - U(x - h, s)) / (2 * h), rtol=1e-6,
                                       atol=1e-9 * s)
            assert U(0.0, s) == pytest.approx(0.5)
    # Fig. 3: at the same sigma the tanh step is steeper, by pi/2 at the origin
    assert step_tanh_prime(0.0, 1e3) / step_arctan_prime(0.0, 1e3) == pytest.approx(math.pi / 2)
    # no overflow warnings at the paper's sigma
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        step_tanh_prime(np.array([-1.0, 0.0, 1.0]), 1e10)


def test_exact_backlash_pieces():
    m = dl.ExactBacklash(b=B)
    assert m.delta(0.0) == 0.0
    assert m.delta(H) == 0.0
    assert m.delta(2 * H) == pytest.approx(H)
    assert m.delta(-2 * H) == pytest.approx(-H)
    np.testing.assert_array_equal(m.delta_prime([0.0, 0.9 * H, H, 2 * H]), [0, 0, 1, 1])


@pytest.mark.parametrize("cls", [dl.ModelI, dl.ModelII])
def test_models_I_II_tend_to_exact_as_sigma_grows(cls):
    rho = np.linspace(-2 * B, 2 * B, 40001)
    exact = dl.ExactBacklash(b=B).delta(rho)
    errs = []
    for s in (1e5, 1e6, 1e7, 1e8):
        err = np.max(np.abs(cls(b=B, sigma=s).delta(rho) - exact))
        assert err <= 1.0 / s  # both switches are 1/sigma wide
        errs.append(err)
    assert np.all(np.diff(errs) < 0)


def test_model_III_tends_to_exact_as_eps2_shrinks():
    rho = np.linspace(-2 * B, 2 * B, 40001)
    exact = dl.ExactBacklash(b=B).delta(rho)
    errs = []
    for e in (1e-6, 1e-7, 1e-8, 1e-9):
        m = dl.ModelIII(b=B, eps2=e, n=20)
        err = np.max(np.abs(m.delta(rho) - exact))
        assert err <= e  # the polynomial never strays more than eps2 from the line
        errs.append(err)
    assert np.all(np.diff(errs) < 0)


@pytest.mark.parametrize("n,eps2", [(2, 1e-6), (6, 1e-6), (20, 1e-8), (20, 2e-6)])
def test_model_III_continuity_and_tangency(n, eps2):
    m = dl.ModelIII(b=B, eps2=eps2, n=n)
    # the paper's definitions as properties of the curve, not as its formulas: B2 lies eps2 beyond
    # b/2 on the contact line, eps1 is the distance from b/2 back to where the deflection starts,
    # and alpha is the coefficient of the polynomial that is drawn between B1 and B2
    assert m.delta(np.array([m.B2]))[0] == pytest.approx(m.B2 - H, rel=1e-12)
    assert m.B2 - H == pytest.approx(eps2, rel=1e-12)
    assert m.delta(np.array([m.B1 - 1e-3 * eps2]))[0] == 0.0 < m.delta(np.array([m.B1 + 1e-3 * eps2]))[0]
    assert H - m.B1 == pytest.approx(m.eps1, rel=1e-12)
    x = 0.5 * (m.B1 + m.B2)
    if np.isfinite(m.alpha):
        assert m.delta(np.array([x]))[0] == pytest.approx(m.alpha * (x - m.B1) ** n, rel=1e-10)
    d = 1e-6 * eps2
    for x, val, slope in ((m.B2, eps2, 1.0), (m.B1, 0.0, 0.0)):
        left, right = m.delta(x - d), m.delta(x + d)
        assert left == pytest.approx(val, abs=1e-5 * eps2)
        assert right == pytest.approx(val, abs=1e-5 * eps2)
        assert m.delta_prime(x - d) == pytest.approx(slope, abs=1e-4)
        assert m.delta_prime(x + d) == pytest.approx(slope, abs=1e-4)
    # polynomial against alpha (rho - B1)^n where alpha is representable
    rho = np.linspace(m.B1, m.B2, 11)
    if np.isfinite(m.alpha):
        np.testing.assert_allclose(m.delta(rho), m.alpha * (rho - m.B1) ** n, rtol=1e-9,
                                   atol=1e-30)
    # never negative on the positive side (n even), exactly zero in |rho| < B1
    assert np.all(m.delta(np.linspace(0, 3 * H, 3001)) >= 0)
    assert np.all(m.delta(np.linspace(-m.B1, m.B1, 1001)[1:-1]) == 0)


@pytest.mark.parametrize("n,eps2", [(2, 1e-6), (6, 1e-6), (20, 1e-8), (20, 2e-6)])
def test_eq8_piecewise_equals_eq9c_switched(n, eps2):
    sigma = 1e10
    m = dl.ModelIII(b=B, eps2=eps2, n=n)
    ms = dl.ModelIII(b=B, eps2=eps2, n=n, sigma=sigma)
    rho = np.concatenate([np.linspace(-2 * B, 2 * B, 20001),
                          np.linspace(m.B1 - 10 / sigma, m.B2 + 10 / sigma, 20001)])
    rho = np.concatenate([rho, -rho])
    # values: within ~1/sigma of a joint the switch blends two pieces that
    # agree there in value and slope, so they differ by at most about
    # curvature * (1/sigma)^2, the curvature at B2 being (n-1)/(n eps2)
    atol = (n - 1) / (n * eps2) / sigma**2
    np.testing.assert_allclose(ms.delta(rho), m.delta(rho), rtol=0, atol=atol)
    np.testing.assert_allclose(m.delta_switched(rho, sigma), m.delta(rho), rtol=0, atol=atol)
    far = np.abs(np.abs(rho) - m.B2) > 50 / sigma
    far &= np.abs(np.abs(rho) - m.B1) > 50 / sigma
    np.testing.assert_allclose(ms.delta(rho[far]), m.delta(rho[far]), rtol=1e-12, atol=1e-24)
    # derivatives: the pieces' slopes agree at the joints, so near them the
    # blend differs by at most about curvature * (1/sigma); far away, not at all
    np.testing.assert_allclose(ms.delta_prime(rho), m.delta_prime(rho), rtol=0,
                               atol=(n - 1) / (n * eps2) / sigma)
    np.testing.assert_allclose(ms.delta_prime(rho[far]), m.delta_prime(rho[far]), rtol=1e-12,
                               atol=1e-15)


def test_model_I_overshoots_models_II_III_do_not():
    s = 1e7
    rho = np.linspace(0, H, 200001)
    assert dl.ModelI(b=B, sigma=s).delta(rho).min() < -0.1 / s
    assert dl.ModelII(b=B, sigma=s).delta(rho).min() >= 0
    assert dl.ModelIII(b=B, eps2=1e-8, n=20).delta(rho).min() >= 0
    # mirrored before -b/2
    assert dl.ModelI(b=B, sigma=s).delta(-rho).max() > 0.1 / s


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(b=B, eps2=1e-6, n=5), "even"),
        (dict(b=B, eps2=1e-6, n=0), "even"),
        (dict(b=B, eps2=1e-6, n=2.5), "even"),
        (dict(b=B, eps2=0.0, n=20), "eps2 must be a positive number, got 0.0"),
        (dict(b=B, eps2=-1e-8, n=20), "eps2 must be a positive number, got -1e-08"),
        (dict(b=B, eps2=1e-5, n=20), "B1"),
        (dict(b=B, eps2=B / 2, n=2), "B1"),
        (dict(b=0.0, eps2=1e-8, n=20), "b must be a positive number, got 0.0"),
        (dict(b=-B, eps2=1e-8, n=20), "b must be a positive number"),
        (dict(b=B, eps2=1e-8, n=20, sigma=0.0), "sigma must be a positive number, got 0.0"),
        (dict(b=B, eps2=math.nan, n=20), "eps2 must be a positive number, got nan"),
    ],
)
def test_model_III_invalid_sets_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        dl.ModelIII(**kwargs)


@pytest.mark.parametrize("cls", [dl.ModelI, dl.ModelII])
@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(b=B, sigma=0.0), "sigma must be a positive number, got 0.0"),
        (dict(b=B, sigma=-1.0), "sigma must be a positive number, got -1.0"),
        (dict(b=B, sigma=math.inf), "sigma must be a positive number, got inf"),
        (dict(b=0.0, sigma=1e10), "b must be a positive number, got 0.0"),
    ],
)
def test_models_I_II_invalid_sets_raise(cls, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cls(**kwargs)


@pytest.mark.parametrize("m", models(), ids=lambda m: repr(m))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_raises(m, bad):
    with pytest.raises(ValueError, match="finite"):
        m.delta(np.array([0.0, bad]))
    with pytest.raises(ValueError, match="finite"):
        m.delta_prime(bad)


def test_exact_backlash_invalid_b():
    with pytest.raises(ValueError, match="b must be a positive number, got -1.0"):
        dl.ExactBacklash(b=-1.0)


@pytest.mark.parametrize("m", models(), ids=lambda m: repr(m))
def test_delta_and_prime_is_delta_and_delta_prime(m):
    rho = np.concatenate([np.linspace(-2 * B, 2 * B, 4001),
                          np.linspace(H - 3e-7, H + 3e-7, 2001)])
    d, dp = m.delta_and_prime(rho)
    np.testing.assert_allclose(d, m.delta(rho), rtol=1e-14, atol=1e-24)
    np.testing.assert_allclose(dp, m.delta_prime(rho), rtol=1e-12, atol=1e-15)
