"""Unit tests of driveline.params: the transcription of Tables 1-2 and validation."""

import dataclasses
import math

import numpy as np
import pytest

import driveline as dl
from driveline.params import load_paper_table


def test_paper_values_are_converted_to_si(p):
    # radii and backlash are given in mm in the paper
    assert p.R_iu == pytest.approx(45.9e-3, rel=1e-12)
    assert p.R_ou == pytest.approx(35.6e-3, rel=1e-12)
    assert p.b == pytest.approx(0.1e-3, rel=1e-12)
    # eps2 = 1e-5 read in mm
    assert p.eps2 == pytest.approx(1e-8, rel=1e-12)
    assert p.n == 20 and isinstance(p.n, int)
    assert p.I_ou == pytest.approx(5.23e-4)
    assert p.k_g == pytest.approx(2.7e8)


def test_every_parameter_has_unit_and_source():
    table = load_paper_table()
    assert (table["source"].str.len() > 0).all()
    assert table["unit"].notna().all()
    assert np.isfinite(table["si_value"].astype(float)).all()


def test_eq3_residual_matches_an_independent_sum(p):
    expected = 168.9 - (122.0 + 44.2 + 2.0 * 45.9 / 35.6)
    assert p.eq3_residual() == pytest.approx(expected, rel=1e-12)
    # the imbalance the issue quotes: Table 2 balances T_m only to 0.12 N m
    assert abs(p.eq3_residual() - 0.12) < 0.005


def test_damping_readings(p):
    wN = 2 * math.pi * 47.6
    assert p.omega_N == pytest.approx(wN)
    assert p.cf == pytest.approx(2 * 0.05 * 920.0 / wN)
    assert p.cve == pytest.approx(2 * 0.05 * 395.0 / wN)
    m_eq = 1.0 / (0.0459**2 / 1.49e-2 + 0.0356**2 / 5.23e-4)
    assert p.cg == pytest.approx(2 * 0.05 * math.sqrt(2.7e8 * m_eq))
    # explicit values override the readings
    q = p.replace(c_f=1.0, c_ve=2.0, c_g=3.0)
    assert (q.cf, q.cve, q.cg) == (1.0, 2.0, 3.0)


def test_frozen(p):
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.I_f = 1.0


POSITIVE = ["I_f", "I_ie", "I_ou", "I_ve", "k_f", "k_ve", "R_iu", "R_ou", "k_g", "b",
            "f_N", "sigma_g", "eps2"]


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_values_raise(p, name, bad):
    with pytest.raises(ValueError, match=rf"^{name} must be a positive number, got {bad!r}"):
        p.replace(**{name: bad})


@pytest.mark.parametrize("name", POSITIVE + ["T_Di", "T_m", "phi_p1", "zeta"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_values_raise(p, name, bad):
    what = "a positive number" if name in POSITIVE else ("a number >= 0" if name == "zeta" else "a finite number")
    with pytest.raises(ValueError, match=rf"^{name} must be {what}, got {bad!r}"):
        p.replace(**{name: bad})


@pytest.mark.parametrize("name", ["T_p1", "zeta", "zeta_g", "c_f", "c_ve", "c_g"])
def test_negative_amplitude_or_damping_raises(p, name):
    with pytest.raises(ValueError, match=rf"^{name} must be a number >= 0, got -0.1"):
        p.replace(**{name: -0.1})


@pytest.mark.parametrize("n", [3, 0, 2.5])
def test_bad_order_raises(p, n):
    with pytest.raises(ValueError, match=rf"^n must be an even integer >= 2, got {n!r}"):
        p.replace(n=n)


def test_eps2_too_large_for_n_raises(p):
    # eps2 = 1e-5 read in metres: B1 < 0
    with pytest.raises(ValueError, match=r"eps2 must be < b/\(2\(n-1\)\) = 2.63e-06 m .*B1.*got 1e-05"):
        p.replace(eps2=1e-5)


def test_unknown_override_and_non_number_raise():
    with pytest.raises(ValueError, match="unknown parameter"):
        dl.DrivelineParams.paper(I_flywheel=1.0)
    with pytest.raises(ValueError, match="I_f must be a positive number, got 'big'"):
        dl.DrivelineParams.paper(I_f="big")


def test_to_frame_lists_units(p):
    df = p.to_frame()
    assert df.loc["b", "unit"] == "m"
    assert df.loc["Eq. (3) residual", "value"] == pytest.approx(p.eq3_residual())
