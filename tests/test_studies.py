"""The feasibility protocol (issue 5): its verdicts on known cases."""

import pytest

import driveline as dl
from driveline import studies


@pytest.fixture(scope="module")
def p():
    return dl.DrivelineParams.paper()


def test_protocol_accomplishes_the_six_harmonic_model_III_sweep(p):
    v = studies.feasibility(dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n)), 6, "arclength")
    assert v["accomplished"], v["reason"]
    assert v["omega_bar_reached"] == 1.5
    assert v["max_residual"] < studies.PROTOCOL["residual_max"]


def test_protocol_rejects_a_sweep_with_too_few_time_samples(p):
    # 12 harmonics sampled at 32 instants per period (the least power of two >= 2N+1
    # is 32): the sharp mesh force aliases badly and the sweep cannot finish
    v = studies.feasibility(dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n)), 12,
                            "arclength", n_time=32)
    assert not v["accomplished"]
    assert v["omega_bar_reached"] < 1.5 and v["reason"] != "accomplished"


def test_natural_protocol_stops_at_the_first_failure(p):
    v = studies.feasibility(dl.Driveline(p, dl.ModelI(b=p.b, sigma=p.sigma_g)), 8, "natural")
    assert not v["accomplished"]
    sw = v["sweep"]
    assert len(sw.failures) == 1
    assert v["omega_bar_reached"] == pytest.approx(sw.failures[0]["omega_bar"])
