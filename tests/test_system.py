"""Tests of driveline.system: the reduction, natural frequencies, the protocol."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import driveline as dl


def test_systems_implement_the_protocol(drv):
    lin = dl.LinearSystem(np.eye(2), 0.1 * np.eye(2), np.diag([1.0, 4.0]),
                          dl.Excitation(mean=np.zeros(2), harmonics={1: np.array([1.0, 0.0])}))
    osc = dl.ClearanceOscillator(m=1.0, c=0.1, k=1.0, backlash=dl.ExactBacklash(b=1.0))
    for s in (drv, lin, osc):
        assert isinstance(s, dl.MechanicalSystem)
        x = np.zeros((s.ndof, 7))
        assert s.nonlinear_force(x).shape == (s.ndof, 7)
        assert s.nonlinear_jacobian(x).shape == (s.ndof, s.ndof, 7)


def test_engaged_mode_is_omega_N(drv, p):
    f = drv.natural_frequencies(engaged=True)
    assert f.shape == (3,)
    # the paper's 47.6 Hz, from the engaged model, to 0.1 %
    assert f[1] == pytest.approx(p.f_N, rel=1e-3)
    # the contact mode of the unloaded gear: sqrt(k_g / m_eq)-like, about 4.2 kHz
    assert 4.0e3 < f[2] < 4.4e3
    free = drv.natural_frequencies(engaged=False)
    assert free[0] == 0.0   # the floating gear: exactly 0, not the eigenvalue solver's round-off
    assert np.isnan(drv.modal_damping_ratios(engaged=False)[0])
    assert 40 < free[2] < 60


def test_a_rigid_mode_is_zero_whatever_the_round_off(drv, monkeypatch):
    """The rigid mode's eigenvalue is round-off whose sign and size depend on the CPU (5.3e-7 Hz and a
    modal damping of 3.7e8 on a generic x86-64 build, 0 and NaN on AVX-512): within RIGID_MODE_TOL of the
    largest it is 0; a mode just above it is not."""
    import scipy.linalg as sla

    from driveline import assembly

    w2, V = sla.eigh(drv.linear_stiffness(False), drv.M)
    top = float(np.max(w2))
    for noise, rigid in ((1e-14, True), (-1e-14, True), (10 * assembly.RIGID_MODE_TOL, False)):
        fake = np.array([noise * top, *w2[1:]])
        monkeypatch.setattr(assembly.sla, "eigh", lambda *a, fake=fake, **k: (fake, V))
        f = drv.natural_frequencies(False)
        assert bool(f[0] == 0.0) is rigid and bool(np.isnan(drv.modal_damping_ratios(False)[0])) is rigid


def test_reduced_frequencies_equal_the_full_model(drv, p, full_model):
    import scipy.linalg as sla

    M4, C4, K4 = full_model(drv).matrices()
    r = np.array([0.0, p.R_iu, p.R_ou, 0.0])
    w2 = sla.eigh(K4 + p.k_g * np.outer(r, r), M4, eigvals_only=True)
    f4 = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    assert f4[0] == pytest.approx(0.0, abs=1e-3)  # rigid-body mode, removed by the reduction
    np.testing.assert_allclose(drv.natural_frequencies(True), f4[1:], rtol=1e-9)


def test_damping_readings(drv, p):
    z = drv.modal_damping_ratios(engaged=True)
    # stiffness-proportional c_f, c_ve: 5 % on the 47.6 Hz engaged mode
    assert z[1] == pytest.approx(0.05, rel=2e-3)
    # a literal 5 % on both low elastic modes needs a negative c_f; the closest
    # physical choice (c_f = 0, the same c_ve) misses 5 % on one of the two modes
    for engaged, modes in ((True, [0, 1]), (False, [1, 2])):
        lit = drv.modal_damping_for(0.05, engaged=engaged)
        assert lit["c_f"] < 0
        clipped = dl.Driveline(p.replace(c_f=0.0, c_ve=lit["c_ve"]))
        zc = clipped.modal_damping_ratios(engaged=engaged)[modes]
        assert np.max(np.abs(zc - 0.05)) > 0.005, zc


def test_literal_damping_solution_is_exact(drv, p):
    # plugging the (unphysical) solution back in gives 5 % on both modes
    lit = drv.modal_damping_for(0.05, engaged=False)
    C = drv.C.copy()
    C[0, 0], C[2, 2] = lit["c_f"], lit["c_ve"]
    import scipy.linalg as sla

    w2, V = sla.eigh(drv.linear_stiffness(False), drv.M)
    for i in (1, 2):
        v = V[:, i]
        assert v @ C @ v / (2 * np.sqrt(w2[i]) * (v @ drv.M @ v)) == pytest.approx(0.05, rel=1e-9)


def test_reduced_frequency_response_equals_full_model(drv, p, full_model):
    """Linear check: the engaged 4-DOF response, mapped to relative coordinates."""
    M4, C4, K4 = full_model(drv).matrices()
    r = np.array([0.0, p.R_iu, p.R_ou, 0.0])
    K4e = K4 + p.k_g * np.outer(r, r)
    Kr = drv.linear_stiffness(engaged=True)
    F4 = np.array([p.T_p1 * np.exp(1j * p.phi_p1), 0, 0, 0])
    F3 = drv.excitation.harmonics[1]
    for fbar in (0.3, 0.9, 1.0, 1.7, 50.0):
        w = fbar * p.omega_N
        th = np.linalg.solve(K4e - w**2 * M4 + 1j * w * C4, F4)
        x4 = full_model(drv).to_relative(th)
        x3 = np.linalg.solve(Kr - w**2 * drv.M + 1j * w * drv.C, F3)
        np.testing.assert_allclose(x3, x4, rtol=1e-9, atol=1e-14 * np.abs(x4).max())


def test_reduced_time_response_equals_full_model(p, full_model):
    """Nonlinear check: integrate Eq. (1) in absolute coordinates and the reduced model.

    A softer mesh keeps the integration short; the reduction is exact for any
    parameters, including the mean torque, the drag torques and the Eq. (3)
    imbalance (which accelerates the rigid body).
    """
    q = p.replace(k_g=1e6, eps2=1e-7)
    s = dl.Driveline(q, dl.ModelIII(b=q.b, eps2=q.eps2, n=q.n))
    eq1 = full_model(s)
    M4, C4, K4 = eq1.matrices()
    w = 0.9 * q.omega_N
    M4inv = np.linalg.inv(M4)
    Minv = np.linalg.inv(s.M)

    def full(t, y):
        th, om = y[:4], y[4:]
        rhs = eq1.excitation(t, w) - C4 @ om - K4 @ th - eq1.nonlinear_force(th)
        return np.concatenate([om, M4inv @ rhs])

    def reduced(t, y):
        x, v = y[:3], y[3:]
        rhs = s.excitation(t, w) - s.C @ v - s.K @ x - s.nonlinear_force(x)
        return np.concatenate([v, Minv @ rhs])

    t = np.linspace(0, 0.15, 301)
    kw = dict(method="DOP853", rtol=1e-11, atol=1e-14, t_eval=t)
    a = solve_ivp(full, (0, t[-1]), np.zeros(8), **kw)
    b = solve_ivp(reduced, (0, t[-1]), np.zeros(6), **kw)
    assert a.success and b.success
    rel_a = eq1.to_relative(a.y[:4])
    for i in range(3):
        scale = np.abs(rel_a[i]).max()
        assert scale > 0
        np.testing.assert_allclose(b.y[i], rel_a[i], rtol=0, atol=1e-6 * scale)
    # the gear really rattled through its backlash in this run
    assert rel_a[1].min() < q.b / 2 < rel_a[1].max()


def test_mesh_force_and_jacobian(drv, p):
    rho = np.linspace(-2 * p.b, 2 * p.b, 101)
    np.testing.assert_allclose(drv.mesh_force(rho), p.k_g * drv.backlash.delta(rho))
    x = np.zeros((3, rho.size))
    x[1] = rho
    x[0], x[2] = 0.01, -0.02
    J = drv.nonlinear_jacobian(x)
    h = 1e-4 * p.eps2
    for j in range(3):
        dx = np.zeros_like(x)
        dx[j] = h
        fd = (drv.nonlinear_force(x + dx) - drv.nonlinear_force(x - dx)) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-6, atol=1e-6 * p.k_g)


def test_mean_load_is_the_unloaded_gear_drag(drv, p):
    # the mean generalised force on rho_u is essentially T_Du / R_ou (N);
    # the small rest is the inertial load of the Eq. (3) imbalance
    assert drv.excitation.mean[1] == pytest.approx(p.T_Du / p.R_ou, rel=1e-3)


def test_driveline_rejects_bad_input(p):
    with pytest.raises(ValueError, match=r"ModelIII.b = 0.0002 differs from params.b = 0.0001"):
        dl.Driveline(p, dl.ModelIII(b=2 * p.b, eps2=p.eps2, n=p.n))
    with pytest.raises(ValueError, match=r"ModelIII.eps2 = 1e-07 differs from params.eps2 = 1e-08"):
        dl.Driveline(p, dl.ModelIII(b=p.b, eps2=1e-7, n=p.n))
    with pytest.raises(ValueError, match=r"ModelI.sigma = 1000000.0 differs from params.sigma_g"):
        dl.Driveline(p, dl.ModelI(b=p.b, sigma=1e6))
    with pytest.raises(ValueError, match="params must be a DrivelineParams, got 'dict'"):
        dl.Driveline({"b": 1e-4}, dl.ExactBacklash(b=1e-4))
    with pytest.raises(ValueError, match="backlash must be a backlash model"):
        dl.Driveline(p, object())
    with pytest.raises(ValueError, match="cls must be a backlash model class"):
        dl.Driveline(p, dict)
    s = dl.Driveline(p, dl.ExactBacklash(b=p.b))
    with pytest.raises(ValueError, match="shape"):
        s.nonlinear_force(np.zeros(4))


def test_driveline_builds_its_model_from_the_parameters(p):
    # the default is Model III of the parameters; a class is built from them too
    assert dl.Driveline(p).backlash == dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n)
    q = p.replace(sigma_g=1e7, eps2=5e-8, n=10)
    assert dl.Driveline(q, dl.ModelI).backlash == dl.ModelI(b=q.b, sigma=1e7)
    assert dl.Driveline(q, dl.ModelII).backlash == dl.ModelII(b=q.b, sigma=1e7)
    assert dl.Driveline(q).backlash == dl.ModelIII(b=q.b, eps2=5e-8, n=10)
    assert dl.Driveline(q, dl.ExactBacklash).backlash == dl.ExactBacklash(b=q.b)
    # an instance that agrees with the parameters is accepted as it is
    m = dl.ModelIII(b=q.b, eps2=5e-8, n=10, sigma=1e7)
    assert dl.Driveline(q, m).backlash is m


def test_elements_are_checked_when_the_system_is_built():
    with pytest.raises(ValueError, match="law must be a force law with a compiled kernel"):
        dl.NonlinearElement("spring", np.ones(1), 1.0, law=lambda w: w**3)
    with pytest.raises(ValueError, match="direction must be a nonzero 1-D array"):
        dl.NonlinearElement("spring", np.zeros(2), 1.0, dl.Cubic())
    with pytest.raises(ValueError, match="stiffness must be a finite number"):
        dl.NonlinearElement("spring", np.ones(1), float("nan"), dl.Cubic())
    with pytest.raises(ValueError, match="either a combination of the coordinates or an element"):
        dl.Output("x", "m")
    with pytest.raises(ValueError, match="statistic must be one of"):
        dl.Output("x", "m", combination=np.ones(1), statistics=("median",))


def test_nonlinear_force_sums_the_elements():
    """Two elements on combinations of three coordinates: force and Jacobian of the sum."""
    class Two(dl.System):
        dof_names = ("a", "b", "c")
        dof_units = ("m", "m", "m")

        def __init__(self):
            self.M, self.C, self.K = np.eye(3), 0.1 * np.eye(3), np.eye(3)
            self.excitation = dl.Excitation(mean=np.zeros(3), harmonics={1: np.array([1.0, 0, 0])})
            self.omega_ref = 1.0
            self.elements = (
                dl.NonlinearElement("gap", np.array([1.0, -1.0, 0.0]), 5.0, dl.ExactBacklash(b=0.2)),
                dl.NonlinearElement("cubic", np.array([0.0, 0.5, 2.0]), 3.0, dl.Cubic()),
            )
            self._finish()

    s = Two()
    x = np.random.default_rng(0).standard_normal((3, 7))
    w1, w2 = x[0] - x[1], 0.5 * x[1] + 2 * x[2]
    g1 = np.where(np.abs(w1) > 0.1, w1 - np.sign(w1) * 0.1, 0.0)
    expect = np.outer([1.0, -1.0, 0.0], 5.0 * g1) + np.outer([0.0, 0.5, 2.0], 3.0 * w2**3)
    np.testing.assert_allclose(s.nonlinear_force(x), expect, rtol=1e-13)
    J = s.nonlinear_jacobian(x)
    h = 1e-7
    for j in range(3):
        dx = np.zeros_like(x)
        dx[j] = h
        fd = (s.nonlinear_force(x + dx) - s.nonlinear_force(x - dx)) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-6, atol=1e-6)
    assert s.nonlinear_dofs == (0, 1, 2)
    np.testing.assert_allclose(s.element_forces(x), [5.0 * g1, 3.0 * w2**3], rtol=1e-13)


def test_linear_system_harmonic_response_solves_the_ode(linear2):
    lin = linear2
    M, C, K, ex = lin.M, lin.C, lin.K, lin.excitation
    w = 1.3
    X = lin.harmonic_response(w)
    t = np.linspace(0, 2 * np.pi / w, 17)
    x = np.real(X[0])[:, None] + sum(np.real(np.outer(X[k], np.exp(1j * k * w * t))) for k in (1, 3))
    v = sum(np.real(np.outer(1j * k * w * X[k], np.exp(1j * k * w * t))) for k in (1, 3))
    a = sum(np.real(np.outer(-(k * w) ** 2 * X[k], np.exp(1j * k * w * t))) for k in (1, 3))
    np.testing.assert_allclose(M @ a + C @ v + K @ x, ex(t, w), atol=1e-12)


def test_clearance_oscillator():
    osc = dl.ClearanceOscillator(m=2.0, c=0.1, k=8.0, backlash=dl.ExactBacklash(b=0.2), F0=0.1)
    assert osc.omega_ref == pytest.approx(2.0)
    x = np.array([[-0.5, 0.0, 0.5]])
    np.testing.assert_allclose(osc.nonlinear_force(x), [[-3.2, 0.0, 3.2]])
    np.testing.assert_allclose(osc.nonlinear_jacobian(x)[0, 0], [8.0, 0.0, 8.0])
    for kw, match in ((dict(m=0.0), "m must"), (dict(k=-1.0), "k must"), (dict(c=-1.0), "c must"),
                      (dict(F1=np.nan), "F1 must")):
        args = dict(m=1.0, c=0.0, k=1.0, backlash=dl.ExactBacklash(b=1.0)) | kw
        with pytest.raises(ValueError, match=match):
            dl.ClearanceOscillator(**args)


def test_excitation_and_linear_system_validation():
    with pytest.raises(ValueError, match="harmonic index must be an integer >= 1"):
        dl.Excitation(mean=np.zeros(2), harmonics={0: np.zeros(2)})
    with pytest.raises(ValueError, match="shape"):
        dl.Excitation(mean=np.zeros(2), harmonics={1: np.zeros(3)})
    with pytest.raises(ValueError, match="finite"):
        dl.Excitation(mean=np.array([np.nan]))
    ex = dl.Excitation(mean=np.zeros(2))
    with pytest.raises(ValueError, match="positive definite"):
        dl.LinearSystem(-np.eye(2), np.eye(2), np.eye(2), ex)
    with pytest.raises(ValueError, match="shape"):
        dl.LinearSystem(np.eye(2), np.eye(3), np.eye(2), ex)
    with pytest.raises(ValueError, match="omega_ref"):
        dl.LinearSystem(np.eye(2), np.eye(2), np.eye(2), ex, omega_ref=0.0)
