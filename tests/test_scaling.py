"""The coordinates' scales follow the system's units: the default sweep is the same in SI and in mm."""

import numpy as np
import pytest

import driveline as dl


def _chain(x: float = 1.0, f: float = 1.0, gap: float = 0.3) -> dl.AssembledSystem:
    """Two masses to ground, a one-sided stop on the second, no mean load: lengths in units of 1/x m,
    forces in units of 1/f N (x = 1000, f = 1e6: mm and uN)."""
    m = k = f / x
    return dl.Assembly(
        "chain", (dl.Inertia("m1", m, translational=True), dl.Inertia("m2", m, translational=True)), 1.0,
        shafts=(dl.Shaft("s1", ("m1", None), 40.0 * k, 0.4 * k), dl.Shaft("s2", ("m1", "m2"), 40.0 * k, 0.4 * k)),
        contacts=(dl.Contact("stop", ("m2", None), 400.0 * k, dl.OneSidedContact(gap * x, 1)),),
        loads=(dl.Load("m1", 0.0, {1: 20.0 * f}),)).build()


def test_scales_follow_the_units_where_nothing_loads_the_coordinates():
    si, mm = _chain(), _chain(1e3, 1e6)
    np.testing.assert_allclose(mm.x_scale, 1e3 * si.x_scale, rtol=1e-12)
    # no static twist: the scale is the amplitude of the linear response, not a constant
    np.testing.assert_allclose(si.x_scale, si.linear_amplitude(), rtol=1e-12)
    assert si.x_scale.min() > 0.1


def test_the_default_sweep_is_the_same_branch_in_si_and_in_scaled_units():
    si, mm = _chain(), _chain(1e3, 1e6)
    a = dl.hbm.sweep(si, (0.5, 1.5), harmonics=8, stability=False)
    b = dl.hbm.sweep(mm, (0.5, 1.5), harmonics=8, stability=False)
    assert a.success and b.success and a.status == b.status == 0
    assert len(a.points) == len(b.points) > 50
    wa = np.array([q.omega_bar for q in a.points])
    wb = np.array([q.omega_bar for q in b.points])
    np.testing.assert_allclose(wa, wb, rtol=1e-6, atol=1e-9)
    za = np.concatenate([q.coefficients.ravel() for q in a.points])
    zb = np.concatenate([q.coefficients.ravel() for q in b.points]) / 1e3
    np.testing.assert_allclose(za, zb, rtol=1e-6, atol=1e-9 * np.abs(za).max())


def test_a_coordinate_nothing_moves_takes_the_scale_of_its_unit():
    a = dl.Assembly("idle", (dl.Inertia("a", 1.0), dl.Inertia("b", 1.0), dl.Inertia("c", 1.0)), 1.0,
                    shafts=(dl.Shaft("ab", ("a", None), 100.0), dl.Shaft("bc", ("b", None), 100.0),
                            dl.Shaft("cc", ("c", None), 100.0)),
                    loads=(dl.Load("a", 0.0, {1: 5.0}),)).build()
    s = a.x_scale
    assert s[0] == pytest.approx(a.linear_amplitude()[0]) and s[1] == s[0] and s[2] == s[0]
