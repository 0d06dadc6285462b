"""The pseudo-arclength continuation: folds passed in the direction of travel, however sharp."""

import numpy as np
import pytest

from driveline import continuation as co


def sharp_fold(delta):
    """r(u, lam) = lam + (u / delta)^2 - 1: a fold at (0, 1) whose curvature is 2 / delta^2."""

    def fun(u, lam, jacobian=True):
        r = np.array([lam + (u[0] / delta) ** 2 - 1.0])
        if not jacobian:
            return r, None, None
        return r, np.array([[2 * u[0] / delta**2]]), np.array([1.0])

    return fun


def test_a_smooth_fold_is_passed_and_located():
    """From u = -2 (lam = -3) the branch rises to the fold at lam = 1 and comes down on u > 0."""
    fun = sharp_fold(1.0)
    path = co.pseudo_arclength(fun, np.array([-2.0]), -3.0, (-3.0, 2.0), h0=0.05, h_max=0.2)
    u, lam = np.array([x[0] for x in path.u]), np.array(path.lam)
    assert path.status == co.TURNED_BACK and u[-1] > 0 and lam[-1] < -3.0
    assert len(path.folds) == 1 and 0.9 < path.folds[0] <= 1.0
    np.testing.assert_allclose(lam + u**2 - 1.0, 0.0, atol=1e-9)
    assert np.all(np.diff(u) > 0)
    # the fold located between the two points around it
    i = int(np.nonzero(u > 0)[0][0]) - 1
    a, b = np.array([u[i], lam[i]]), np.array([u[i + 1], lam[i + 1]])
    _, Ju, Jl = fun(a[:1], a[1])
    point, bracket, complete = co.locate_fold(fun, a, co.tangent(Ju, Jl, b - a), b)
    assert complete and point[1] == pytest.approx(1.0, abs=1e-12) and abs(point[0]) < 1e-6


def test_the_orientation_is_the_sign_of_the_bordered_determinant():
    """Travelling to larger u on both sides of the fold, the tangent turns by almost 180 degrees between
    u = -0.9 and u = +0.9 (its lam component changes sign), yet the bordered determinant keeps its
    sign: the direction of travel is what it measures, not the agreement of two tangents."""
    fun = sharp_fold(0.1)
    signs, tangents = [], []
    for u in (-0.09, -0.01, 0.0, 0.01, 0.09):
        _, Ju, Jl = fun(np.array([u]), 1 - (u / 0.1) ** 2)
        t = co.tangent(Ju, Jl, np.array([1.0, 0.0]))          # oriented to larger u
        assert t[0] > 0
        tangents.append(t)
        signs.append(co.orientation(Ju, Jl, t))
    assert len(set(signs)) == 1 and signs[0] != 0
    assert tangents[0] @ tangents[-1] < -0.9


def test_the_newton_step_is_lu_factor_and_lu_solve_to_the_bit():
    import scipy.linalg as sla

    from driveline import _newton

    rng = np.random.default_rng(3)
    for n in (1, 5, 40, 123):
        J, r = rng.normal(size=(n, n)), rng.normal(size=n)
        ref = -sla.lu_solve(sla.lu_factor(J, check_finite=False), r, check_finite=False)
        assert np.array_equal(_newton._newton_step(J, r), ref)
        assert np.array_equal(_newton._newton_step(np.asfortranarray(J), r), ref)
        assert _newton._norm(r) == np.linalg.norm(r)
    with pytest.raises(np.linalg.LinAlgError):
        _newton._newton_step(np.array([[1.0, 2.0], [2.0, 4.0]]), np.ones(2))
    # a singular Jacobian is a status of the solve, not an exception
    out = _newton.newton(lambda x, jac=True: (np.array([x[0] ** 2 + 1.0]), np.array([[0.0]])), np.zeros(1))
    assert not out.success and out.status == _newton.SINGULAR


def _unit(*x):
    v = np.array(x, dtype=float)
    return v / np.linalg.norm(v)


def test_travel_keeps_the_direction_through_a_fold_and_follows_a_branch_point():
    t = _unit(1.0, 0.1)
    # a fold: t_lam and det(dr/du) change sign together, the bordered determinant keeps its sign
    out, orient = co.travel(t, _unit(1.0, -0.1), 1.0, 1.0)
    np.testing.assert_array_equal(out, _unit(1.0, -0.1))
    assert orient == 1.0
    # a branch point crossed: the tangent continuous, t_lam of the same sign, det(dr/du) changed
    out, orient = co.travel(t, _unit(1.0, 0.1001), 1.0, -1.0)
    np.testing.assert_array_equal(out, _unit(1.0, 0.1001))
    assert orient == -1.0
    # a turn sharper than the step: the tangent reversed, the orientation kept
    out, orient = co.travel(t, _unit(-0.2, 1.0), 1.0, -1.0)
    np.testing.assert_array_equal(out, -_unit(-0.2, 1.0))
    assert orient == 1.0


def test_a_near_vertical_stretch_whose_u_direction_reverses_is_no_branch_point():
    """r(u, lam) = u - sin(lam / eps): dr/du = 1 is never singular, so the branch has no fold and no branch
    point, and lam increases along it. Between a rising and a falling stretch (lam = 0 and pi eps) the
    tangents oriented to agree differ by less than 1 - ORIENT_CONTINUOUS, their lam components of opposite
    sign: the step jumped a turn in u (as the exact solver's path did next to a grazing, on a generic
    CPU, at omega_bar 0.79), and the direction of travel is the reversed tangent."""
    eps = 1e-3

    def jac(lam):
        return np.array([[1.0]]), np.array([-np.cos(lam / eps) / eps])

    Ju, Jl = jac(0.0)
    t = co.tangent(Ju, Jl, np.array([1.0, 1.0]))
    Ju2, Jl2 = jac(np.pi * eps)
    t_new = co.tangent(Ju2, Jl2, t)
    assert t_new @ t >= co.ORIENT_CONTINUOUS and np.sign(t_new[1]) != np.sign(t[1])
    orient, o_new = co.orientation(Ju, Jl, t), co.orientation(Ju2, Jl2, t_new)
    assert o_new == -orient
    out, kept = co.travel(t, t_new, orient, o_new)
    assert out[1] > 0 and kept == orient            # lam keeps increasing
    assert co.orientation(Ju2, Jl2, out) == orient


def test_the_margin_step_follows_each_margin_and_the_smallest_when_their_number_changes():
    """Two margins along lam (u is empty): one small and still, one ten times larger closing fast. The
    limit is the fast one's predicted distance (a rule that followed only the smallest margin would see
    it still and allow any step); where a margin is added, only the smallest is followed."""
    margins = {0.0: [0.01, 0.1], 0.01: [0.01, 0.09]}
    limit = co.MarginStep(lambda u, lam: np.array(margins[round(lam, 6)]), fraction=0.9, floor=1e-7)
    u = np.zeros(0)
    assert limit(u, 0.0) == np.inf
    # the second margin shrank 0.01 over 0.01 of arclength: it reaches 0 after 0.09 more
    assert limit(u, 0.01) == pytest.approx(0.9 * 0.09)
    margins[0.02] = [0.008, 0.05, 0.2]          # a third candidate born: the smallest, 0.01 -> 0.008
    assert limit(u, 0.02) == pytest.approx(0.9 * 0.008 / (0.002 / 0.01))
    margins[0.03] = [1e-8, 0.05, 0.2]           # within the floor of a zero: step across it
    assert limit(u, 0.03) == pytest.approx(3e-7)
