"""System files: every kind of mistake gets an error naming the file, the table, the key, the value
and what is valid; a bad file writes nothing."""

import subprocess
import sys
import warnings

import pytest

import driveline as dl
from driveline.systemfile import SystemFileError, SystemFileWarning, load_assembly, load_system

GOOD = '''
[system]
name = "test driveline"
reference_frequency_Hz = 40.0

[[inertia]]
name = "engine"
inertia_kg_m2 = 0.1

[[inertia]]
name = "gear"
inertia_kg_m2 = 0.001

[[shaft]]
name = "clutch"
between = ["engine", "ground"]
stiffness_N_m_per_rad = 900.0
damping_N_m_s_per_rad = 0.3

[[mesh]]
name = "mesh"
gears = ["engine", "gear"]
base_radii_m = [0.04, 0.03]
stiffness_N_per_m = 2e8
damping_N_s_per_m = 500.0
backlash_m = 1e-4
model = "III"
eps2_m = 1e-8
n = 20

[[drag]]
at = "gear"
torque_N_m = -1.0

[[load]]
at = "engine"
mean_N_m = 10.0
[[load.order]]
order = 1
amplitude_N_m = 20.0
'''


def write(tmp_path, text, name="d.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def expect(tmp_path, text, *fragments):
    f = write(tmp_path, text)
    with pytest.raises(SystemFileError) as e:
        load_system(f)
    msg = str(e.value)
    assert msg.startswith(str(f)), msg
    for frag in fragments:
        assert frag in msg, msg
    return msg




def test_a_good_file_builds_and_solves(tmp_path):
    s = load_system(write(tmp_path, GOOD))
    assert s.dof_names == ("clutch", "mesh") and s.dof_units == ("rad", "m")
    assert dl.ns.steady_state(s, 1.0).success


def test_missing_key(tmp_path):
    expect(tmp_path, GOOD.replace("inertia_kg_m2 = 0.001\n", ""), "[[inertia]] 2 ('gear')",
           "inertia_kg_m2 or mass_kg", "exactly one")
    expect(tmp_path, GOOD.replace("stiffness_N_per_m = 2e8\n", ""), "[[mesh]] 1 ('mesh')",
           "'stiffness_N_per_m' must be given")


def test_unknown_key(tmp_path):
    expect(tmp_path, GOOD.replace("damping_N_m_s_per_rad", "dampng_N_m_s_per_rad"), "[[shaft]] 1 ('clutch')",
           "'dampng_N_m_s_per_rad' must be a known key", "check the spelling")
    expect(tmp_path, GOOD + "\n[[spring]]\nname = 'x'\n", "'spring' must be one of the tables")
    # a misspelt required key is reported as missing, with the key that looks like it
    expect(tmp_path, GOOD.replace("stiffness_N_per_m", "stifness_N_per_m"),
           "'stiffness_N_per_m' must be given", "found 'stifness_N_per_m': a misspelling?")


def test_a_key_with_the_wrong_unit(tmp_path):
    expect(tmp_path, GOOD.replace("stiffness_N_m_per_rad", "stiffness_N_per_m"),
           "'stiffness_N_m_per_rad' must be given", "the unit in a key's name must be the coordinate's")


def test_negative_inertia(tmp_path):
    expect(tmp_path, GOOD.replace("inertia_kg_m2 = 0.001", "inertia_kg_m2 = -0.001"),
           "[[inertia]] 2 ('gear'), key 'inertia_kg_m2' must be > 0, got -0.001")


def test_a_gear_radius_of_zero(tmp_path):
    expect(tmp_path, GOOD.replace("[0.04, 0.03]", "[0.04, 0.0]"),
           "key 'base_radii_m' must be two base radii > 0, got [0.04, 0.0]")


def test_a_backlash_smaller_than_its_smoothing(tmp_path):
    expect(tmp_path, GOOD.replace("eps2_m = 1e-8", "eps2_m = 5e-6"),
           "key 'backlash_m' must be larger than its smoothing", "2 (n - 1) eps2 = 0.00019", "got 0.0001")
    tanh = GOOD.replace('model = "III"\neps2_m = 1e-8\nn = 20', 'model = "I"\nsigma_per_m = 1e4')
    expect(tmp_path, tanh, "key 'backlash_m' must be larger than its smoothing", "4 / sigma")


def test_a_mesh_between_an_inertia_and_itself(tmp_path):
    expect(tmp_path, GOOD.replace('gears = ["engine", "gear"]', 'gears = ["gear", "gear"]'),
           "key 'gears' must be two different inertias", "cannot mesh with itself")


def test_a_name_that_refers_to_nothing(tmp_path):
    expect(tmp_path, GOOD.replace('at = "gear"', 'at = "wheel"'), "[[drag]] 1, key 'at' must be the name of an inertia",
           "'wheel'")
    expect(tmp_path, GOOD.replace('between = ["engine", "ground"]', 'between = ["engine", "hub"]'),
           "key 'between' must be names of inertias")


def test_a_parameter_of_another_model(tmp_path):
    expect(tmp_path, GOOD.replace("n = 20", "n = 20\nsigma_per_m = 1e10"),
           "key 'sigma_per_m' must be left out for model 'III'")
    expect(tmp_path, GOOD.replace('model = "III"', 'model = "IV"'), "key 'model' must be one of")


def test_a_value_of_the_wrong_type(tmp_path):
    expect(tmp_path, GOOD.replace("reference_frequency_Hz = 40.0", 'reference_frequency_Hz = "40"'),
           "[system], key 'reference_frequency_Hz' must be a finite number, got '40'")
    expect(tmp_path, GOOD.replace("n = 20", "n = 7"), "key 'n' must be an even integer >= 2")


def test_duplicate_names_and_not_toml(tmp_path):
    expect(tmp_path, GOOD.replace('name = "gear"', 'name = "engine"'), "key 'name' must be unique")
    expect(tmp_path, GOOD + "\n[[inertia\n", "not valid TOML")
    with pytest.raises(FileNotFoundError, match="no such system file"):
        load_assembly(tmp_path / "missing.toml")


def test_a_bad_file_writes_nothing(tmp_path, capsys):
    from driveline import cli

    f = write(tmp_path, GOOD.replace("inertia_kg_m2 = 0.001", "inertia_kg_m2 = -0.001"))
    out = tmp_path / "out"
    rc = cli.main(["map", str(f), "--omega-bar", "0.5:1.5:3", "--amplitude", "0:20:2", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "must be > 0, got -0.001" in err and str(f) in err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert not out.exists()


@pytest.mark.processes
def test_a_bad_file_writes_nothing_from_the_shell(tmp_path):
    f = write(tmp_path, GOOD.replace("inertia_kg_m2 = 0.001", "inertia_kg_m2 = -0.001"))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "driveline", "map", str(f), "--omega-bar", "0.5:1.5:3",
                        "--amplitude", "0:20:2", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 2 and "must be > 0, got -0.001" in r.stderr and str(f) in r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert not out.exists()


# -- physical checks at load ------------------------------------------------------------------------
def test_a_shaft_without_stiffness_is_an_error(tmp_path):
    msg = expect(tmp_path, GOOD.replace("stiffness_N_m_per_rad = 900.0", "stiffness_N_m_per_rad = 0.0"),
                 "[[shaft]] 1 ('clutch'), key 'stiffness_N_m_per_rad' must be > 0, got 0.0")
    assert "holds nothing" in msg
    expect(tmp_path, GOOD.replace("stiffness_N_m_per_rad = 900.0", "stiffness_N_m_per_rad = -900.0"),
           "key 'stiffness_N_m_per_rad' must be > 0, got -900.0")
    with pytest.raises(ValueError, match="shaft 's' stiffness must be a positive number, got 0.0"):
        dl.Shaft("s", ("a", None), 0.0)


def test_an_inertia_no_component_connects_is_an_error(tmp_path):
    extra = GOOD.replace("[[shaft]]", '[[inertia]]\nname = "spare"\ninertia_kg_m2 = 0.2\n\n[[shaft]]')
    expect(tmp_path, extra, "[[inertia]] 3 ('spare'), key 'name' must be the name of an inertia that a shaft, "
           "mesh, contact or clearance connects", "a load or a drag does not connect it")
    # through the components as well
    a = dl.Assembly("loose", (dl.Inertia("a", 1.0), dl.Inertia("b", 1.0)), 1.0,
                    shafts=(dl.Shaft("s", ("a", None), 1.0),), loads=(dl.Load("b", 1.0),))
    with pytest.raises(ValueError, match="inertia 'b' must be connected by a shaft, mesh, contact or clearance"):
        a.build()


def test_a_motion_nothing_holds_is_an_error(tmp_path):
    """A shaft so soft beside the mesh that the reduced stiffness is singular."""
    expect(tmp_path, GOOD.replace("stiffness_N_m_per_rad = 900.0", "stiffness_N_m_per_rad = 1e-20"),
           "the stiffness must be one that holds every motion", "nothing holds the motion of clutch")


def test_a_load_that_opens_the_only_contact_is_an_error(tmp_path):
    """A disc held only by a one-sided stop, its mean load pushing it away: it drifts off, no steady state."""
    disc = """
[system]
reference_frequency_Hz = 1.0
[[inertia]]
name = "disc"
inertia_kg_m2 = 1.0
[[contact]]
name = "stop"
between = ["disc", "ground"]
gap_rad = 0.1
side = 1
stiffness_N_m_per_rad = 400.0
[[load]]
at = "disc"
mean_N_m = MEAN
[[load.order]]
order = 1
amplitude_N_m = 1.0
"""
    expect(tmp_path, disc.replace("MEAN", "-2.0"), "the mean load must be one the system can hold",
           "the motion of stop is held only by a contact that the mean load opens")
    s = load_system(write(tmp_path, disc.replace("MEAN", "2.0")))          # pressed against the stop: held
    assert s.ndof == 1


def test_a_second_chain_is_a_warning_and_a_free_rigid_body_is_normal(tmp_path):
    two = GOOD + """
[[inertia]]
name = "fan"
inertia_kg_m2 = 0.01

[[inertia]]
name = "hub"
inertia_kg_m2 = 0.01

[[shaft]]
name = "belt"
between = ["fan", "hub"]
stiffness_N_m_per_rad = 50.0
"""
    f = write(tmp_path, two)
    with pytest.warns(SystemFileWarning, match=rf"^{f}: the system is 2 separate chains \(engine, gear; fan, hub\)"):
        s = load_system(f)
    assert s.rigid_modes.shape[1] == 1                 # the fan and hub turn freely together
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # the paper's driveline turns freely: no warning
        paper = load_system(dl.REPO_ROOT / "data" / "paper" / "driveline.toml")
    assert paper.rigid_modes.shape[1] == 1


def test_names_shared_by_a_component_and_an_inertia_or_two_components(tmp_path):
    expect(tmp_path, GOOD.replace('name = "clutch"', 'name = "gear"'),
           "[[shaft]] 1 ('gear'), key 'name' must be different from every inertia's")
    expect(tmp_path, GOOD.replace('name = "mesh"', 'name = "clutch"'),
           "[[mesh]] 1 ('clutch'), key 'name' must be unique among shafts, meshes, contacts and clearances "
           "(also the name of [[shaft]] 1 ('clutch'))")


def test_a_file_that_cannot_be_read(tmp_path):
    f = tmp_path / "latin1.toml"
    f.write_bytes(GOOD.replace("test driveline", "caf\xe9").encode("latin-1"))
    with pytest.raises(SystemFileError, match=rf"^{f}: must be UTF-8 text"):
        load_system(f)
    with pytest.raises(FileNotFoundError, match="it is a folder"):
        load_system(tmp_path)
    expect(tmp_path, GOOD.replace("[[shaft]]", "[system2]\nx = 1\n[[shaft]]"), "'system2' must be one of the tables")
