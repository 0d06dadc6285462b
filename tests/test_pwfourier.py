"""Tests of the exact Fourier projection of piecewise-linear laws (driveline._pwfourier).

Every reference is independent of the module: polynomials are evaluated by explicit cosine and sine
sums or by numpy's FFT, forces by dense sampling of the law, Jacobians by finite differences and
by ``P diag(s) E`` built from sample grids.
"""

import numpy as np
import pytest

from driveline import _pwfourier as pw

TWO_PI = 2.0 * np.pi


# -- independent references ----------------------------------------------------------------------------
def evaluate(coef, tau):
    """w(tau) by explicit sums."""
    coef = np.asarray(coef, dtype=float)
    k = np.arange(1, (coef.size - 1) // 2 + 1)
    ph = np.outer(np.atleast_1d(tau), k)
    return coef[0] + np.cos(ph) @ coef[1::2] + np.sin(ph) @ coef[2::2]


def derivative(coef):
    """Coefficients of dw/dtau."""
    coef = np.asarray(coef, dtype=float)
    k = np.arange(1, (coef.size - 1) // 2 + 1)
    d = np.zeros_like(coef)
    d[1::2], d[2::2] = k * coef[2::2], -k * coef[1::2]
    return d


def samples(coef, M):
    """w at tau_j = 2 pi j / M by inverse FFT."""
    N = (len(coef) - 1) // 2
    spec = np.zeros(M // 2 + 1, dtype=complex)
    spec[0] = coef[0] * M
    spec[1:N + 1] = (coef[1::2] - 1j * coef[2::2]) * (0.5 * M)
    return np.fft.irfft(spec, n=M)


def coefficients(x, n):
    """[a_0, a_1, b_1, ..., a_n, b_n] of samples x by FFT (the AFT analysis)."""
    G = np.fft.rfft(x) / x.size
    F = np.empty(2 * n + 1)
    F[0], F[1::2], F[2::2] = G[0].real, 2.0 * G[1:n + 1].real, -2.0 * G[1:n + 1].imag
    return F


def law(w, breaks, slopes, offsets):
    """g(w) and g'(w) of a piecewise-linear law, piece by piece."""
    i = np.searchsorted(breaks, w)
    return slopes[i] * w + offsets[i], slopes[i]


def basis(n, tau):
    """E: coefficients (harmonics 0..n) -> samples at tau."""
    k = np.arange(1, n + 1)
    E = np.empty((tau.size, 2 * n + 1))
    E[:, 0] = 1.0
    E[:, 1::2], E[:, 2::2] = np.cos(np.outer(tau, k)), np.sin(np.outer(tau, k))
    return E


def random_polynomial(rng, N, decay=1.0):
    c = rng.standard_normal(2 * N + 1) / (1.0 + np.arange(2 * N + 1) // 2) ** decay
    c[0] *= 0.2
    return c


def rms(coef):
    return np.sqrt(0.5 * np.sum(np.asarray(coef)[1:] ** 2))


def backlash(h):
    return np.array([-h, h]), np.array([1.0, 0.0, 1.0]), np.array([h, 0.0, -h])


def one_sided(gap):
    return np.array([gap]), np.array([0.0, 1.0]), np.array([0.0, -gap])


def sign_changes(coef, beta, M=10 ** 6):
    """Crossings of the level beta counted on a fine uniform grid (w > beta decides the side)."""
    above = samples(coef, M) > beta
    return int(np.count_nonzero(above != np.roll(above, 1)))


# -- the product block ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("n_rows,n_cols", [(0, 0), (1, 1), (4, 4), (6, 6), (3, 9), (9, 3), (0, 5), (5, 0)])
def test_product_block_is_P_diag_s_E_of_a_sample_grid(n_rows, n_cols):
    """The table from the sums of s equals the explicit product P diag(s) E (rows harmonics 0..n_rows,
    columns 0..n_cols) on a uniform grid, for a smooth s given by its samples."""
    rng = np.random.default_rng(10 * n_rows + n_cols)
    M = 512
    tau = TWO_PI * np.arange(M) / M
    s = np.exp(evaluate(random_polynomial(rng, 7), tau))  # any smooth positive stiffness
    P = basis(n_rows, tau).T * (2.0 / M)
    P[0] /= 2.0
    ref = P @ (s[:, None] * basis(n_cols, tau))
    m = np.arange(n_rows + n_cols + 1 + 2)  # more sums than needed is fine
    sums = np.stack([np.cos(np.outer(m, tau)) @ s, np.sin(np.outer(m, tau)) @ s]) / M
    J = pw.product_block(sums, n_rows, n_cols)
    assert J.shape == (2 * n_rows + 1, 2 * n_cols + 1)
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-13 * np.abs(ref).max())


def test_product_block_of_a_large_size_is_the_same_table():
    """N = 128 against the product, and the cached tables give a fresh, writable result each call."""
    rng = np.random.default_rng(0)
    N, M = 128, 1024
    tau = TWO_PI * np.arange(M) / M
    s = rng.standard_normal(M)
    P = basis(N, tau).T * (2.0 / M)
    P[0] /= 2.0
    ref = P @ (s[:, None] * basis(N, tau))
    m = np.arange(2 * N + 1)
    sums = np.stack([np.cos(np.outer(m, tau)) @ s, np.sin(np.outer(m, tau)) @ s]) / M
    J = pw.product_block(sums, N, N)
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    J[0, 0] = 1e300
    np.testing.assert_allclose(pw.product_block(sums, N, N), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


# -- the jump sums --------------------------------------------------------------------------------------------
def test_jump_sums_against_the_integrals_over_the_intervals():
    """C_m, S_m from the jumps equal the integrals of the function piece by piece, including a jump at 0
    (acting over the whole period) and one at 2 pi (acting over none)."""
    tau = np.array([0.0, 0.7, 2.0, 4.5, TWO_PI])
    values = np.array([1.5, -0.25, 3.0, 0.5])  # on [0, 0.7), [0.7, 2), [2, 4.5), [4.5, 2 pi)
    level = 0.5  # the value before the jump at 0 (and after the one at 2 pi)
    jumps = np.diff(np.concatenate([[level], values, [level]]))
    m_max = 9
    m = np.arange(1, m_max + 1)
    C, S = np.zeros(m_max + 1), np.zeros(m_max + 1)
    C[0] = np.sum(values * np.diff(tau)) / TWO_PI
    for u, a, b in zip(values, tau[:-1], tau[1:]):
        C[1:] += u * (np.sin(m * b) - np.sin(m * a)) / m / TWO_PI
        S[1:] += u * (np.cos(m * a) - np.cos(m * b)) / m / TWO_PI
    out = pw.jump_sums(tau, jumps, m_max, level=level)
    assert out.shape == (2, m_max + 1)
    np.testing.assert_allclose(out, np.stack([C, S]), rtol=0, atol=1e-15)
    # a constant, and a non-periodic staircase (jumps that do not sum to zero)
    np.testing.assert_allclose(pw.jump_sums([], [], 3, level=2.0), [[2.0, 0, 0, 0], [0, 0, 0, 0]], atol=0)
    out = pw.jump_sums([np.pi], [1.0], 2)  # 0 on (0, pi), 1 on (pi, 2pi)
    np.testing.assert_allclose(out, [[0.5, 0.0, 0.0], [0.0, -1.0 / np.pi, 0.0]], rtol=0, atol=1e-16)


# -- the crossings -------------------------------------------------------------------------------------------
def test_crossings_of_cos_minus_a_level():
    tau, bp, rate = pw.crossings([-0.3, 1.0, 0.0], [0.0])
    r = np.arccos(0.3)
    np.testing.assert_allclose(tau, [r, TWO_PI - r], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(bp, [0, 0])
    np.testing.assert_allclose(rate, [-np.sin(r), np.sin(r)], rtol=0, atol=1e-15)
    # several levels of cos tau; 0 is crossed exactly at grid points (pi/2, 3pi/2): once each
    tau, bp, rate = pw.crossings([0.0, 1.0, 0.0], [-0.5, 0.0, 0.5])
    levels = np.array([-0.5, 0.0, 0.5])
    ref = np.sort(np.concatenate([np.arccos(levels), TWO_PI - np.arccos(levels)]))
    np.testing.assert_allclose(tau, ref, rtol=0, atol=2e-15)
    np.testing.assert_array_equal(bp, [2, 1, 0, 0, 1, 2])
    np.testing.assert_allclose(rate, -np.sin(ref), rtol=0, atol=1e-15)


def test_crossings_of_a_random_polynomial_of_degree_12():
    """The roots are roots (w - beta ~ 1e-13), sorted, in [0, 2 pi), with the derivative as rate, and
    none is missed: as many per level as sign changes on a grid of 10^6 points."""
    rng = np.random.default_rng(12)
    c = random_polynomial(rng, 12, decay=0.5)
    breaks = np.array([-0.6, 0.05, 0.4]) * rms(c) + c[0]
    tau, bp, rate = pw.crossings(c, breaks)
    assert tau.size >= 12
    assert np.all(np.diff(tau) > 0) and tau[0] >= 0.0 and tau[-1] < TWO_PI
    np.testing.assert_allclose(evaluate(c, tau), breaks[bp], rtol=0, atol=1e-13 * np.abs(c).sum())
    np.testing.assert_allclose(rate, evaluate(derivative(c), tau), rtol=0, atol=1e-12 * rms(derivative(c)))
    for i, beta in enumerate(breaks):
        assert np.count_nonzero(bp == i) == sign_changes(c, beta)
    # a finer search grid finds the same instants
    tau2, bp2, _ = pw.crossings(c, breaks, grid=4096)
    np.testing.assert_array_equal(bp2, bp)
    np.testing.assert_allclose(tau2, tau, rtol=0, atol=1e-14)


def test_two_crossings_close_together_inside_one_cell():
    """cos(tau - t_c) at the level cos(delta): roots t_c +- delta, both inside the grid cell of t_c."""
    h = TWO_PI / pw.grid_size(1)
    tc, delta = 10.5 * h, 1e-4
    c = [0.0, np.cos(tc), np.sin(tc)]
    tau, bp, rate = pw.crossings(c, [np.cos(delta)])
    assert np.floor((tc - delta) / h) == np.floor((tc + delta) / h)
    # the roots are conditioned by the small rate sin(delta): ~1e-16 / 1e-4
    np.testing.assert_allclose(tau, [tc - delta, tc + delta], rtol=0, atol=1e-11)
    np.testing.assert_allclose(rate, [np.sin(delta), -np.sin(delta)], rtol=1e-6)


def test_three_crossings_and_a_close_pair_of_extrema_inside_one_cell():
    """w = sin^3 x - e sin x (x = tau - t0): near x = 0 (and x = pi) two extrema and three crossings of 0
    lie in one cell, where w' keeps its sign at both ends; the grid alone sees one sign change there."""
    M = pw.grid_size(3)
    h = TWO_PI / M
    t0, e = 20.5 * h, 1e-6
    A = {1: 0.75 - e, 3: -0.25}  # sin^3 x = (3 sin x - sin 3x) / 4
    c = np.zeros(7)
    for k, amp in A.items():
        c[2 * k - 1], c[2 * k] = -amp * np.sin(k * t0), amp * np.cos(k * t0)
    x = np.arcsin(np.sqrt(e))
    ref = np.sort(np.mod(t0 + np.array([-x, 0.0, x, np.pi - x, np.pi, np.pi + x]), TWO_PI))
    coarse = samples(c, M) > 0.0
    assert np.count_nonzero(coarse != np.roll(coarse, 1)) == 2  # the grid's sign changes
    tau, bp, rate = pw.crossings(c, [0.0])
    assert tau.size == 6 == sign_changes(c, 0.0)
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-9)  # rates ~ e: conditioned ~1e-16 / e
    np.testing.assert_allclose(evaluate(c, tau), 0.0, rtol=0, atol=1e-15)


def test_a_level_never_reached():
    c = [0.1, 0.5, 0.0, 0.0, 0.2]
    tau, bp, rate = pw.crossings(c, [-3.0, 3.0])
    assert tau.shape == bp.shape == rate.shape == (0,)
    p = pw.project(c, *backlash(3.0))
    np.testing.assert_array_equal(p.force, np.zeros(5))
    np.testing.assert_array_equal(p.jacobian(), np.zeros((5, 5)))
    assert p.min_rate == np.inf and not p.grazing
    p = pw.project(c, *one_sided(-3.0))  # always in contact: g(w) = w + 3
    np.testing.assert_allclose(p.force, np.array(c) + [3.0, 0, 0, 0, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(p.jacobian(), np.eye(5), rtol=0, atol=1e-15)


def test_grazing_is_detected_and_the_force_stays_right():
    """An extremum exactly at a breakpoint (at a grid point and off the grid, touching from either side)
    sets ``grazing``; a near miss and a shallow excursion are reported with their distances; the
    force agrees with dense sampling in every case."""
    M = 2 ** 20
    # a maximum of cos tau touching the gap's edge from below at tau = 0 (a grid point)
    c = np.array([0.0, 1.0, 0.0])
    p = pw.project(c, *one_sided(1.0))
    assert p.grazing and p.near_miss == 0.0 and p.tau.size == 0
    np.testing.assert_allclose(p.graze_tau, [0.0], atol=1e-15)
    np.testing.assert_array_equal(p.graze_breakpoint, [0])
    np.testing.assert_array_equal(p.force, np.zeros(3))
    # off the grid: w symmetric about tau = 1, its maximum 1.3 there; the law kinks at 1.3 (the top)
    # and at -1.3 + 0.6 (a minimum of w touching from above: w(1 + pi) = -1 + 0.3)
    x1 = 1.0
    c = np.array([0.0, np.cos(x1), np.sin(x1), 0.3 * np.cos(2 * x1), 0.3 * np.sin(2 * x1)])
    w_min = float(evaluate(c, x1 + np.pi)[0])
    for breaks, slopes, offsets in (one_sided(1.3), (np.array([w_min]), np.array([2.0, 0.5]),
                                                     np.array([0.0, 1.5 * w_min]))):
        p = pw.project(c, breaks, slopes, offsets)
        assert p.grazing
        assert min(p.near_miss, p.min_depth) < 1e-14
        ref = coefficients(law(samples(c, M), breaks, slopes, offsets)[0], 2)
        np.testing.assert_allclose(p.force, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    # a near miss by 1e-6 of the scale: reported, flagged only under a looser tolerance
    d = 1e-6 * rms(c)
    p = pw.project(c, *one_sided(1.3 + d))
    assert not p.grazing and p.tau.size == 0
    assert p.near_miss == pytest.approx(1e-6, rel=1e-6)
    q = pw.project(c, *one_sided(1.3 + d), graze_tol=1e-5)
    assert q.grazing
    np.testing.assert_allclose(q.graze_tau, [x1], atol=1e-12)
    np.testing.assert_allclose(q.graze_distance, [1e-6], rtol=1e-6)
    # a shallow excursion 1e-6 across: two crossings close together, slow ones
    p = pw.project(c, *one_sided(1.3 - d), graze_tol=1e-5)
    assert p.grazing and p.tau.size == 2 and p.min_depth == pytest.approx(1e-6, rel=1e-6)
    np.testing.assert_allclose(p.graze_distance, [-1e-6], rtol=1e-6)
    assert p.min_rate < 1e-2
    ref = coefficients(law(samples(c, M), *one_sided(1.3 - d))[0], 2)
    np.testing.assert_allclose(p.force, ref, rtol=0, atol=1e-9 * rms(c))


# -- the projection ------------------------------------------------------------------------------------------
def kinked_cases():
    """(name, coef, law) with several transversal crossings."""
    out = []
    for seed, N in ((1, 8), (2, 5)):
        rng = np.random.default_rng(seed)
        c = random_polynomial(rng, N)
        out.append((f"backlash-{seed}", c, backlash(0.5 * rms(c))))
        out.append((f"one-sided-{seed}", c, one_sided(c[0] + 0.3 * rms(c))))
    return out


@pytest.mark.parametrize("name,c,pieces", kinked_cases(), ids=[k[0] for k in kinked_cases()])
def test_force_against_dense_sampling(name, c, pieces):
    """The exact force equals the DFT of g(w(tau_j)) on 2^20 samples (whose error falls like 1/M^2);
    the sampled (AFT) error at M = 2^12, 2^14, 2^16 falls by about 16 per factor 4."""
    N = (c.size - 1) // 2
    p = pw.project(c, *pieces)
    assert p.tau.size >= 4 and not p.grazing
    assert p.tau.size == sum(sign_changes(c, beta) for beta in pieces[0])
    ref = coefficients(law(samples(c, 2 ** 20), *pieces)[0], N)
    scale = np.abs(ref).max()
    exact_err = np.abs(p.force - ref).max() / scale
    assert exact_err < 1e-9
    errs = np.array([np.abs(coefficients(law(samples(c, M), *pieces)[0], N) - p.force).max() / scale
                     for M in (2 ** 12, 2 ** 14, 2 ** 16)])
    slope = np.polyfit(np.log([2 ** 12, 2 ** 14, 2 ** 16]), np.log(errs), 1)[0]
    assert -2.5 < slope < -1.5, errs
    assert np.all(errs[1:] < errs[:-1] / 4)
    assert exact_err < errs[-1] / 10


@pytest.mark.parametrize("n_out", [None, 0, 3, 12, 20])
def test_force_and_jacobian_with_other_output_harmonics(n_out):
    """n_out != N: the force up to harmonic n_out (dense sampling), the Jacobian block of shape
    (2 n_out + 1, 2N + 1) against central finite differences of the force."""
    rng = np.random.default_rng(7)
    N = 6
    c = random_polynomial(rng, N)
    pieces = backlash(0.4 * rms(c))
    p = pw.project(c, *pieces, n_out=n_out)
    n = N if n_out is None else n_out
    assert p.force.shape == (2 * n + 1,) and p.n_out == n and p.harmonics == N
    assert p.sums.shape == (2, n + max(n, N) + 1)
    ref = coefficients(law(samples(c, 2 ** 20), *pieces)[0], n)
    np.testing.assert_allclose(p.force, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    J = p.jacobian()
    assert J.shape == (2 * n + 1, 2 * N + 1)
    step = 1e-6 * rms(c)
    fd = np.empty_like(J)
    for q in range(2 * N + 1):
        e = np.zeros(2 * N + 1)
        e[q] = step
        fd[:, q] = (pw.project(c + e, *pieces, n_out=n_out).force
                    - pw.project(c - e, *pieces, n_out=n_out).force) / (2 * step)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())


@pytest.mark.parametrize("name,c,pieces", kinked_cases(), ids=[k[0] for k in kinked_cases()])
def test_jacobian_against_finite_differences_and_the_sampled_stiffness(name, c, pieces):
    """dF/dc against central differences of the force (transversal crossings: ~1e-7), and the sums of
    s = g'(w) against their sampled values on 2^20 points (error ~1/M for a jumping s)."""
    N = (c.size - 1) // 2
    p = pw.project(c, *pieces)
    assert p.min_rate > 1e-3 and p.near_miss > 1e-3 and p.min_depth > 1e-3
    J = p.jacobian()
    step = 1e-6 * rms(c)
    fd = np.empty_like(J)
    for q in range(c.size):
        e = np.zeros(c.size)
        e[q] = step
        fd[:, q] = (pw.project(c + e, *pieces).force - pw.project(c - e, *pieces).force) / (2 * step)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())
    M = 2 ** 20
    s = law(samples(c, M), *pieces)[1]
    S = np.fft.rfft(s)[: 2 * N + 1] / M
    np.testing.assert_allclose(p.sums, np.stack([S.real, -S.imag]), rtol=0, atol=1e-5)


def test_a_law_linear_everywhere_gives_slope_times_c_plus_offset():
    """One breakpoint with the same line on both sides: crossings, but no jump, so F = k c + o exactly."""
    rng = np.random.default_rng(3)
    c = random_polynomial(rng, 9)
    k, o = 2.5, -0.7
    breaks = [c[0] + 0.1 * rms(c)]
    p = pw.project(c, breaks, [k, k], [o, o])
    assert p.tau.size >= 2
    ref = k * c
    ref[0] += o
    np.testing.assert_allclose(p.force, ref, rtol=1e-15, atol=1e-15 * np.abs(ref).max())
    np.testing.assert_allclose(p.jacobian(), k * np.eye(c.size), rtol=0, atol=1e-15)
    q = pw.project(c, breaks, [k, k], [o, o], n_out=12)
    np.testing.assert_allclose(q.force, np.concatenate([ref, np.zeros(6)]), rtol=1e-15,
                               atol=1e-15 * np.abs(ref).max())


def test_results_are_deterministic():
    rng = np.random.default_rng(5)
    c = random_polynomial(rng, 16)
    a, b = pw.project(c, *backlash(0.3 * rms(c))), pw.project(c.copy(), *backlash(0.3 * rms(c)))
    for f in ("force", "sums", "tau", "breakpoint", "rate"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


# -- input validation --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs,name", [
    (dict(coef=np.zeros((2, 3))), "coef"),
    (dict(coef=np.zeros(4)), "coef"),
    (dict(coef=[0.0, np.nan, 1.0]), "coef"),
    (dict(breaks=[0.5, -0.5]), "breaks"),
    (dict(breaks=[0.5, 0.5]), "breaks"),
    (dict(breaks=[]), "breaks"),
    (dict(breaks=[[-0.5, 0.5]]), "breaks"),
    (dict(slopes=[1.0, 0.0]), "slopes"),
    (dict(offsets=[0.5, 0.0, -0.5, 0.0]), "offsets"),
    (dict(offsets=[0.5, 0.0, -0.4]), "offsets"),  # a jump of 0.1 at the upper breakpoint
    (dict(n_out=-1), "n_out"),
    (dict(n_out=2.0), "n_out"),
    (dict(graze_tol=-1e-9), "graze_tol"),
])
def test_project_rejects_bad_input(kwargs, name):
    args = dict(coef=[0.0, 1.0, 0.0], breaks=[-0.5, 0.5], slopes=[1.0, 0.0, 1.0], offsets=[0.5, 0.0, -0.5])
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"^{name} must be"):
        pw.project(**args)


def test_the_other_functions_reject_bad_input():
    with pytest.raises(ValueError, match="^grid must be an integer >= 64"):
        pw.crossings([0.0, 1.0, 0.0], [0.0], grid=32)
    with pytest.raises(ValueError, match="^breaks must be strictly increasing"):
        pw.crossings([0.0, 1.0, 0.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="^tau must be"):
        pw.jump_sums([7.0], [1.0], 3)
    with pytest.raises(ValueError, match="^jumps must be"):
        pw.jump_sums([1.0, 2.0], [1.0], 3)
    with pytest.raises(ValueError, match="^m_max must be"):
        pw.jump_sums([1.0], [1.0], -1)
    with pytest.raises(ValueError, match="^sums must be"):
        pw.product_block(np.zeros((2, 5)), 3, 3)
    with pytest.raises(ValueError, match="^n_rows must be"):
        pw.product_block(np.zeros((2, 5)), -1, 3)
