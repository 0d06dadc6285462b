"""Exact Fourier analysis of a piecewise-linear law along a trigonometric polynomial (no sampling).

The harmonic balance represents a deflection over one period as

    w(tau) = c[0] + sum_{k=1..N} c[2k-1] cos(k tau) + c[2k] sin(k tau),   tau in [0, 2 pi),

(layout ``[a_0, a_1, b_1, ..., a_N, b_N]``, ``nc = 2N + 1``). A continuous piecewise-linear law
``g`` is given by ``(breaks, slopes, offsets)``: on the i-th interval between the sorted breakpoints
(interval 0 below ``breaks[0]``, interval m above ``breaks[m-1]``) ``g(w) = slopes[i] w + offsets[i]``.

Along w(tau) the stiffness ``s(tau) = g'(w(tau))`` and the offset ``o(tau)`` of the piece w(tau)
is in are piecewise constant in tau; they jump only at the *crossings*, the instants where w
equals a breakpoint. Hence ``f = g(w) = s w + o`` and its coefficients are

    F = B(s) c + analysis(o),

where ``B(s)``, the projection of ``s`` against the products of the basis functions (the continuous
analogue of ``P diag(g'(w_j)) E``), depends only on the cosine and sine sums

    C_m = (1/2pi) int s cos(m tau),   S_m = (1/2pi) int s sin(m tau),

which are closed-form sums over the jumps of ``s`` (:func:`jump_sums`), through the table of
:func:`product_block`. Because g is continuous the motion of the crossings contributes nothing to
the derivative, so ``B(s)`` is also the exact Jacobian ``dF/dc`` wherever every crossing is
transversal.

The crossings (:func:`crossings`) are found without sampling the force. w, w' and w'' are sampled on
a uniform grid of ``M >= max(64, 16 N)`` points by one inverse real FFT. Every extremum of w (a root
of w') is bracketed by a sign change of w' over a cell; in a cell where w' keeps its sign at both
ends but a Taylor bound (``|w'''| <= sum k^3 |z_k|``) cannot certify it free of roots, w' is also
evaluated at the inflection (the root of w'') inside the cell, which brackets a close pair of
extrema. The extrema split the cells into pieces on which w is monotone, and each breakpoint whose
side differs at the two ends of a piece is crossed exactly once in it. Every root is refined by a
safeguarded Newton iteration (rtsafe: bisection whenever Newton leaves the bracket or stalls) to
about 1e-15 in tau; the scan and the refinement are compiled with numba.

Grazing (a tangential or near-tangential contact) is reported, never smoothed over: the smallest
crossing rate ``|dw/dtau|`` relative to the RMS rate of w, and the distance of every extremum of w
to the nearest breakpoint on either side relative to the RMS amplitude of w (see
:class:`PiecewiseProjection`).

Limitations: a cell of the grid (width ``2 pi / M <= pi / (8 N)``) is assumed to hold at most two
extrema of w and, when it holds two, w'' to change sign once between them (a contact of w' with 0 of
order three or more inside one cell is not resolved). An exact tangency (a double root of
``w - beta``) gives no crossing, or two at the same instant that cancel, depending on the rounding of
the extremum's value; either way ``grazing`` is set and the force is right.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from . import _validate as _v

__all__ = ["PiecewiseProjection", "crossings", "jump_sums", "product_block", "project", "grid_size",
           "CONTINUITY_RTOL"]

TWO_PI = 2.0 * math.pi

#: relative tolerance of the continuity check of a law at its breakpoints
CONTINUITY_RTOL = 1e-12

#: absolute tolerance on tau of the root refinement (about 1e-15 relative to the period)
_XTOL = 1e-15 * TWO_PI

#: iteration cap of the safeguarded Newton refinement (bisection alone needs about 50)
_MAX_ITER = 100

#: every this many harmonics the cos/sin recurrence restarts from cos(k x), sin(k x) (bounds its rounding)
_RESYNC = 16


def grid_size(harmonics: int) -> int:
    """The default (and smallest allowed) grid of the crossing search: ``max(64, 16 N)`` points."""
    return max(64, 16 * harmonics)


# -- validation --------------------------------------------------------------------------------------
def _coefficients(coef: ArrayLike) -> tuple[NDArray[np.float64], int]:
    c = _v.finite_array("coef", coef)
    if c.ndim != 1 or c.size % 2 == 0:
        _v.fail("coef", "a 1-D array of odd length 2N+1 ([a_0, a_1, b_1, ..., a_N, b_N])",
                f"an array of shape {c.shape}")
    return c, (c.size - 1) // 2


def _breakpoints(breaks: ArrayLike) -> NDArray[np.float64]:
    b = _v.finite_array("breaks", breaks)
    if b.ndim != 1 or b.size < 1:
        _v.fail("breaks", "a 1-D array of at least one breakpoint", f"an array of shape {b.shape}")
    if np.any(b[1:] <= b[:-1]):
        _v.fail("breaks", "strictly increasing", b)
    return b


def _law(breaks: ArrayLike, slopes: ArrayLike, offsets: ArrayLike
         ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    b = _breakpoints(breaks)
    s, o = (_v.finite_array(name, value) for name, value in (("slopes", slopes), ("offsets", offsets)))
    for name, a in (("slopes", s), ("offsets", o)):
        if a.shape != (b.size + 1,):
            _v.fail(name, f"a 1-D array of len(breaks) + 1 = {b.size + 1} values (one per interval)",
                    f"an array of shape {a.shape}")
    sl, sr = s[:-1] * b, s[1:] * b
    left, right = sl + o[:-1], sr + o[1:]
    size = np.maximum(np.maximum(np.abs(sl), np.abs(sr)), np.maximum(np.abs(o[:-1]), np.abs(o[1:])))
    bad = np.nonzero(np.abs(left - right) > CONTINUITY_RTOL * size)[0]
    if bad.size:
        i = int(bad[0])
        _v.fail("offsets", f"those of a continuous law (slopes[i] breaks[i] + offsets[i] = slopes[i+1] "
                f"breaks[i] + offsets[i+1] to {CONTINUITY_RTOL:g} relative)",
                f"a jump of {right[i] - left[i]:.6g} at breaks[{i}] = {b[i]:.6g}")
    return b, s, o


def _grid(grid: Any, N: int) -> int:
    if grid is None:
        return grid_size(N)
    return _v.integer("grid", grid, grid_size(N), hint="the crossing search needs at least max(64, 16 N) points")


# -- compiled kernels: evaluation, root refinement, the scan of the grid -----------------------------------
@njit(cache=True)
def _trig(const, a, b, x):  # pragma: no cover - compiled
    """p(x) and p'(x) of ``p = const + sum a_k cos(k x) + b_k sin(k x)`` (rotation recurrence)."""
    c1, s1 = math.cos(x), math.sin(x)
    ck, sk = 1.0, 0.0
    v, d = const, 0.0
    for j in range(a.size):
        k = j + 1
        if j % _RESYNC == 0:
            ck, sk = math.cos(k * x), math.sin(k * x)
        else:
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        v += a[j] * ck + b[j] * sk
        d += k * (b[j] * ck - a[j] * sk)
    return v, d


@njit(cache=True)
def _root(const, a, b, lo, hi, flo, fhi, level):  # pragma: no cover - compiled
    """The root of ``p - level`` in ``[lo, hi]``, whose ends (values ``flo``, ``fhi`` of ``p - level``)
    are classified differently by ``> 0``: safeguarded Newton (rtsafe) from the regula falsi point,
    bisecting whenever the Newton step leaves the bracket or does not halve it; an end exactly on the
    level is the root."""
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    if flo < 0.0:
        xl, xh, fl, fh = lo, hi, flo, fhi
    else:
        xl, xh, fl, fh = hi, lo, fhi, flo
    x = xl - fl * ((xh - xl) / (fh - fl))
    dxold = abs(xh - xl)
    dx = dxold
    v, df = _trig(const, a, b, x)
    f = v - level
    for _ in range(_MAX_ITER):
        if f == 0.0:
            break
        if f < 0.0:
            xl = x
        else:
            xh = x
        if ((x - xh) * df - f) * ((x - xl) * df - f) >= 0.0 or abs(2.0 * f) > abs(dxold * df):
            dxold = dx
            dx = 0.5 * (xh - xl)
            x = xl + dx
        else:
            dxold = dx
            dx = f / df
            x = x - dx
        if abs(dx) <= _XTOL or abs(xh - xl) <= _XTOL:
            break
        v, df = _trig(const, a, b, x)
        f = v - level
    return x


@njit(cache=True)
def _side(v, breaks):  # pragma: no cover - compiled
    """The piece of the value v: how many breakpoints lie strictly below it."""
    lo, hi = 0, breaks.size
    while lo < hi:
        mid = (lo + hi) // 2
        if breaks[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _scan(const, a, b, W0, W1, W2, slack, breaks):  # pragma: no cover - compiled
    """The extrema and the crossings of w, cell by cell of the grid (see :func:`_find`)."""
    M = W0.size
    h = TWO_PI / M
    k = np.arange(1, a.size + 1).astype(np.float64)
    a1, b1 = k * b, -k * a      # w'
    a2, b2 = k * b1, -k * a1    # w''
    pts = np.empty(3 * M + 1)
    vals = np.empty(3 * M + 1)
    et = np.empty(2 * M)
    ev = np.empty(2 * M)
    emax = np.empty(2 * M, dtype=np.bool_)
    n, ne = 0, 0
    for j in range(M):
        jn = j + 1 if j + 1 < M else 0
        t0 = j * h
        t1 = (j + 1) * h if j + 1 < M else TWO_PI
        pts[n], vals[n] = t0, W0[j]
        n += 1
        p0, p1 = W1[j] > 0.0, W1[jn] > 0.0
        if p0 != p1:  # one extremum in the cell
            e = _root(0.0, a1, b1, t0, t1, W1[j], W1[jn], 0.0)
            v, _ = _trig(const, a, b, e)
            pts[n], vals[n], et[ne], ev[ne], emax[ne] = e, v, e, v, p0
            n += 1
            ne += 1
            continue
        # w' keeps its sign at both ends: certified free of roots when the Taylor bound from either
        # end keeps it away from 0 over the half cell next to that end
        sig = 1.0 if p0 else -1.0
        low = min(sig * W1[j] - 0.5 * h * abs(W2[j]), sig * W1[jn] - 0.5 * h * abs(W2[jn])) - slack
        if low > 0.0 or (W2[j] > 0.0) == (W2[jn] > 0.0):
            continue
        # a close pair of extrema hides in the cell when w' changes sign at its inflection
        ti = _root(0.0, a2, b2, t0, t1, W2[j], W2[jn], 0.0)
        d1, _ = _trig(0.0, a1, b1, ti)
        if (d1 > 0.0) == p0:
            continue
        e = _root(0.0, a1, b1, t0, ti, W1[j], d1, 0.0)
        v, _ = _trig(const, a, b, e)
        pts[n], vals[n], et[ne], ev[ne], emax[ne] = e, v, e, v, p0
        n += 1
        ne += 1
        e = _root(0.0, a1, b1, ti, t1, d1, W1[jn], 0.0)
        v, _ = _trig(const, a, b, e)
        pts[n], vals[n], et[ne], ev[ne], emax[ne] = e, v, e, v, not p0
        n += 1
        ne += 1
    pts[n], vals[n] = TWO_PI, W0[0]
    n += 1
    # w is monotone on every piece between consecutive points: a breakpoint whose side differs at the
    # ends is crossed exactly once in it, in the order of the breakpoints along the piece
    side = np.empty(n, dtype=np.int64)
    for i in range(n):
        side[i] = _side(vals[i], breaks)
    count = 0
    for i in range(n - 1):
        count += abs(side[i + 1] - side[i])
    tau = np.empty(count)
    rate = np.empty(count)
    bp = np.empty(count, dtype=np.int64)
    up = np.empty(count, dtype=np.bool_)
    c = 0
    for i in range(n - 1):
        s0, s1 = side[i], side[i + 1]
        step = 1 if s1 > s0 else -1
        q = s0 if s1 > s0 else s0 - 1
        for _ in range(abs(s1 - s0)):
            beta = breaks[q]
            x = _root(const, a, b, pts[i], pts[i + 1], vals[i] - beta, vals[i + 1] - beta, beta)
            _, d = _trig(const, a, b, x)
            tau[c], rate[c], bp[c], up[c] = x, d, q, step > 0
            c += 1
            q += step
    return tau, bp, up, rate, et[:ne], ev[:ne], emax[:ne]


# -- the crossings ---------------------------------------------------------------------------------------
def _complex(coef: NDArray[np.float64]) -> NDArray[np.complex128]:
    """``z_k = a_k - i b_k``, k = 1..N: ``w = a_0 + Re sum_k z_k e^{i k tau}``."""
    return coef[1::2] - 1j * coef[2::2]


def _samples(coef: NDArray[np.float64], N: int, M: int) -> NDArray[np.float64]:
    """w, w' and w'' at ``tau_j = 2 pi j / M`` (rows), by one inverse real FFT."""
    z = _complex(coef) * (0.5 * M)
    k = np.arange(1, N + 1)
    spec = np.zeros((3, M // 2 + 1), dtype=complex)
    spec[0, 0] = coef[0] * M
    spec[0, 1:N + 1] = z
    spec[1, 1:N + 1] = (1j * k) * z
    spec[2, 1:N + 1] = -(k * k) * z
    return np.fft.irfft(spec, n=M, axis=1)


@dataclass(frozen=True)
class _Crossings:
    tau: NDArray         # sorted instants in [0, 2pi] (one found at the very end of the period is at 2pi)
    breakpoint: NDArray  # index into breaks
    up: NDArray          # True where w passes the breakpoint upwards
    rate: NDArray        # dw/dtau there
    extremum_tau: NDArray
    extremum_value: NDArray
    extremum_max: NDArray
    w0: float            # w(0) as the scan classified it: its piece is the one at tau = 0


def _find(coef: NDArray[np.float64], N: int, breaks: NDArray[np.float64], M: int) -> _Crossings:
    """Sample w, w', w'' on the grid, then bracket and refine every extremum and every crossing
    (:func:`_scan`)."""
    W = _samples(coef, N, M)
    a, b = np.ascontiguousarray(coef[1::2]), np.ascontiguousarray(coef[2::2])
    h = TWO_PI / M
    slack = float(np.arange(1, N + 1) ** 3 @ np.hypot(a, b)) * h * h / 8.0
    tau, bp, up, rate, et, ev, emax = _scan(float(coef[0]), a, b, W[0], W[1], W[2], slack, breaks)
    return _Crossings(tau, bp, up, rate, et, ev, emax, float(W[0, 0]))


def _wrapped(tau: NDArray[np.float64], *others: NDArray) -> tuple[NDArray, ...]:
    """Instants in [0, 2 pi) (a crossing found at 2 pi is at 0), sorted, with their companions."""
    if tau.size == 0 or tau[-1] < TWO_PI:
        return (tau, *others)
    tau = np.where(tau >= TWO_PI, tau - TWO_PI, tau)
    order = np.argsort(tau, kind="stable")
    return (tau[order], *(x[order] for x in others))


def crossings(coef: ArrayLike, breaks: ArrayLike, grid: int | None = None
              ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Every instant in [0, 2 pi) where a trigonometric polynomial equals one of the breakpoints.

    Parameters
    ----------
    coef : array_like, shape (2N+1,)
        Coefficients ``[a_0, a_1, b_1, ..., a_N, b_N]`` of w(tau).
    breaks : array_like, shape (m,)
        Strictly increasing levels beta_1 < ... < beta_m (m >= 1).
    grid : int, optional
        Points of the uniform search grid, >= ``max(64, 16 N)`` (the default).

    Returns
    -------
    tau : ndarray
        The crossing instants, sorted, in [0, 2 pi), to about 1e-15.
    breakpoint : ndarray of int
        Index into ``breaks`` of each crossing.
    rate : ndarray
        dw/dtau at each crossing (its sign is the direction, unless the crossing is tangential).

    Notes
    -----
    The side of a value is decided by ``w > beta``: a level touched by a maximum from below gives no
    crossing; a minimum exactly on the level (or a maximum a rounding error above it) gives two
    crossings at the same instant, of opposite directions. A transversal crossing exactly at a grid
    point is found once.
    """
    c, N = _coefficients(coef)
    b = _breakpoints(breaks)
    found = _find(c, N, b, _grid(grid, N))
    return _wrapped(found.tau, found.breakpoint, found.rate)  # type: ignore[return-value]


# -- the sums of a piecewise-constant function and the product block -------------------------------------
@njit(cache=True)
def _jump_terms(tau, jumps, out):  # pragma: no cover - compiled
    """Adds ``-sum_c jumps[c] sin(m tau_c)`` to ``out[0, m]`` and ``sum_c jumps[c] (cos(m tau_c) - 1)`` to
    ``out[1, m]``, m >= 1 (rotation recurrence, restarted every _RESYNC orders)."""
    m_max = out.shape[1] - 1
    for c in range(tau.size):
        c1, s1 = math.cos(tau[c]), math.sin(tau[c])
        cm, sm = 1.0, 0.0
        for m in range(1, m_max + 1):
            if (m - 1) % _RESYNC == 0:
                cm, sm = math.cos(m * tau[c]), math.sin(m * tau[c])
            else:
                cm, sm = cm * c1 - sm * s1, sm * c1 + cm * s1
            for q in range(jumps.shape[1]):
                out[0, m, q] -= jumps[c, q] * sm
                out[1, m, q] += jumps[c, q] * (cm - 1.0)


def _sums(tau: NDArray, jumps: NDArray, level: NDArray, m_max: int) -> NDArray[np.float64]:
    """``(2, m_max+1, p)``: C_m, S_m of p piecewise-constant functions (columns of ``jumps``)."""
    out = np.zeros((2, m_max + 1, jumps.shape[1]))
    out[0, 0] = level + (TWO_PI - tau) @ jumps / TWO_PI
    if tau.size and m_max:
        _jump_terms(np.ascontiguousarray(tau, dtype=float), np.ascontiguousarray(jumps, dtype=float), out)
        out[:, 1:] /= (TWO_PI * np.arange(1, m_max + 1))[None, :, None]
    return out


def jump_sums(tau: ArrayLike, jumps: ArrayLike, m_max: int, level: float = 0.0) -> NDArray[np.float64]:
    """Cosine and sine sums of a piecewise-constant function of tau given by its jumps.

    The function is ``u(tau) = level + sum_{c: tau_c < tau} jumps[c]`` for tau in (0, 2 pi): it starts
    at ``level`` and jumps by ``jumps[c]`` (value after minus value before) at ``tau[c]``; a jump at
    0 acts over the whole period, one at 2 pi over none. For a periodic function the jumps sum to zero.

    Parameters
    ----------
    tau : array_like, shape (n,)
        Jump instants in [0, 2 pi] (any order).
    jumps : array_like, shape (n,)
        The jumps.
    m_max : int
        Highest order (>= 0).
    level : float
        The value at tau = 0, before any jump.

    Returns
    -------
    ndarray, shape (2, m_max+1)
        Rows ``C_m = (1/2pi) int u cos(m tau)`` and ``S_m = (1/2pi) int u sin(m tau)``, m = 0..m_max:
        ``C_0 = level + (1/2pi) sum_c jumps[c] (2pi - tau_c)`` and, for m >= 1,
        ``C_m = -(1/(2pi m)) sum_c jumps[c] sin(m tau_c)``,
        ``S_m = (1/(2pi m)) sum_c jumps[c] (cos(m tau_c) - 1)`` (the -1 drops out when the jumps sum
        to zero).
    """
    t = _v.finite_array("tau", tau)
    if t.ndim != 1 or np.any(t < 0.0) or np.any(t > TWO_PI):
        _v.fail("tau", "a 1-D array of instants in [0, 2 pi]", t)
    j = _v.finite_array("jumps", jumps)
    if j.shape != t.shape:
        _v.fail("jumps", f"an array of the shape of tau {t.shape}", f"an array of shape {j.shape}")
    m = _v.integer("m_max", m_max, 0)
    lev = _v.real("level", level)
    return _sums(t, j[:, None], np.array([lev]), m)[:, :, 0]


@functools.lru_cache(maxsize=64)
def _block_tables(n_rows: int, n_cols: int, length: int) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Index and factor tables of :func:`product_block`: ``block = f1 * T[i1] + f2 * T[i2]`` with
    ``T = [C_0..C_{L-1}, S_0..S_{L-1}]``. The mean is cos 0, with half weight in its row:
    (cos k, cos l) = C_{k-l} + C_{k+l}, (cos k, sin l) = S_{k+l} - S_{k-l},
    (sin k, cos l) = S_{k+l} + S_{k-l}, (sin k, sin l) = C_{k-l} - C_{k+l}, C_{-m} = C_m, S_{-m} = -S_m."""
    r = np.arange(2 * n_rows + 1)[:, None]
    q = np.arange(2 * n_cols + 1)[None, :]
    k, kq = (r + 1) // 2, (q + 1) // 2
    rsin, csin = (r % 2 == 0) & (r > 0), (q % 2 == 0) & (q > 0)
    d, s = k - kq, k + kq
    same = rsin == csin
    i1 = np.where(same, np.abs(d), length + np.abs(d))
    f1 = np.where(same, 1.0, np.sign(d) * np.where(rsin, 1.0, -1.0))
    i2 = np.where(same, s, length + s)
    f2 = np.where(same, np.where(rsin, -1.0, 1.0), 1.0)
    half = np.where(r == 0, 0.5, 1.0)
    tables = tuple(np.ascontiguousarray(np.broadcast_to(x, (r.size, q.size)))
                   for x in (i1, f1 * half, i2, f2 * half))
    for x in tables:
        x.setflags(write=False)
    return tables  # type: ignore[return-value]


def product_block(sums: ArrayLike, n_rows: int, n_cols: int) -> NDArray[np.float64]:
    """The projection of ``s(tau) phi_q(tau)`` on the basis, from the cosine and sine sums of s.

    Parameters
    ----------
    sums : array_like, shape (2, L)
        Rows ``C_m``, ``S_m`` of s, m = 0..L-1, with ``L >= n_rows + n_cols + 1``.
    n_rows, n_cols : int
        Harmonics of the rows (0..n_rows) and of the columns (0..n_cols).

    Returns
    -------
    ndarray, shape (2 n_rows + 1, 2 n_cols + 1)
        ``J[r, q] = norm_r int s phi_r phi_q dtau`` in the layout ``[mean, cos 1, sin 1, ...]``
        (norm 1/2pi for the mean row, 1/pi otherwise); with the sampled sums
        ``C_m = mean_j(s_j cos m tau_j)``, ``S_m = mean_j(s_j sin m tau_j)`` it is ``P diag(s) E``.
    """
    T = _v.finite_array("sums", sums)
    nr = _v.integer("n_rows", n_rows, 0)
    nq = _v.integer("n_cols", n_cols, 0)
    if T.ndim != 2 or T.shape[0] != 2 or T.shape[1] < nr + nq + 1:
        _v.fail("sums", f"an array of shape (2, L) with L >= n_rows + n_cols + 1 = {nr + nq + 1}",
                f"an array of shape {T.shape}")
    return block(T, nr, nq)


@njit(cache=True)
def _gather_block(T, i1, f1, i2, f2, out):
    """``out = f1 * T[i1] + f2 * T[i2]`` elementwise (the product block's table form,
    :func:`driveline._pwfourier.block`): the same two products and one sum per entry as NumPy's."""
    n, m = out.shape
    for r in range(n):
        for q in range(m):
            out[r, q] = f1[r, q] * T[i1[r, q]] + f2[r, q] * T[i2[r, q]]


def block(T: NDArray[np.float64], n_rows: int, n_cols: int) -> NDArray[np.float64]:
    """:func:`product_block` of sums already checked (a float array of shape (2, L), L large enough):
    the inner loops' form, without the checks."""
    i1, f1, i2, f2 = _block_tables(n_rows, n_cols, T.shape[1])
    out = np.empty(i1.shape)
    _gather_block(np.ascontiguousarray(T, dtype=np.float64).reshape(-1), i1, f1, i2, f2, out)
    return out


# -- the projection -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PiecewiseProjection:
    """The exact Fourier coefficients of ``g(w(tau))`` for a piecewise-linear g, and what produced them.

    Attributes
    ----------
    force : ndarray, shape (2 n_out + 1,)
        Coefficients ``[F_0, F_1c, F_1s, ...]`` of ``g(w(tau))``, harmonics 0..n_out.
    sums : ndarray, shape (2, n_out + max(n_out, N) + 1)
        Rows ``C_m``, ``S_m`` of the stiffness ``s(tau) = g'(w(tau))``: m = 0..2N when n_out = N, and
        in general far enough for :meth:`jacobian` and for the square block of harmonics 0..n_out.
    tau : ndarray
        The crossings, sorted, in [0, 2 pi).
    breakpoint : ndarray of int
        Index into ``breaks`` of each crossing.
    rate : ndarray
        dw/dtau at each crossing.
    min_rate : float
        Smallest ``|rate| / rate_scale`` (inf when there is no crossing).
    near_miss : float
        Smallest ``|w_e - beta| / scale`` over the extrema w_e that stay on their side of the nearest
        breakpoint beta (a maximum at or below it, a minimum above it); inf if none.
    grazing : bool
        ``min(min_rate, near_miss, min_depth) <= graze_tol``: some contact is (nearly) tangential.
    min_depth : float
        Smallest ``|w_e - beta| / scale`` over the extrema that reach across the nearest breakpoint (a
        maximum above it, a minimum at or below it): a shallow excursion, two crossings close together.
    graze_tau, graze_breakpoint, graze_distance : ndarray
        Every extremum within ``graze_tol * scale`` of a breakpoint: its instant, the breakpoint, and
        the signed relative distance (>= 0 a near miss, < 0 the depth of an excursion across).
    harmonics : int
        N of the input polynomial.
    n_out : int
        Highest harmonic of ``force``.
    scale : float
        RMS amplitude of w about its mean, ``sqrt(sum_k (a_k^2 + b_k^2) / 2)``.
    rate_scale : float
        RMS of dw/dtau, ``sqrt(sum_k k^2 (a_k^2 + b_k^2) / 2)``.
    """

    force: NDArray[np.float64]
    sums: NDArray[np.float64]
    tau: NDArray[np.float64]
    breakpoint: NDArray[np.int64]
    rate: NDArray[np.float64]
    min_rate: float
    near_miss: float
    grazing: bool
    min_depth: float
    graze_tau: NDArray[np.float64]
    graze_breakpoint: NDArray[np.int64]
    graze_distance: NDArray[np.float64]
    harmonics: int
    n_out: int
    scale: float
    rate_scale: float

    def jacobian(self) -> NDArray[np.float64]:
        """``dF/dc``, shape (2 n_out + 1, 2N + 1): the block ``B(s)`` of :func:`product_block` (exact
        wherever every crossing is transversal)."""
        return product_block(self.sums, self.n_out, self.harmonics)


def _force(sums: NDArray, offs: NDArray, coef: NDArray, N: int, n_out: int) -> NDArray[np.float64]:
    """Coefficients of ``s w + o`` up to n_out (``B(s) c + analysis(o)``): the convolution of the
    complex spectra ``sigma_m = C_m - i S_m`` of s and ``zeta_l`` of w."""
    m_max = sums.shape[1] - 1
    sig = sums[0] - 1j * sums[1]
    z = 0.5 * _complex(coef)
    prod = np.convolve(np.concatenate([np.conj(sig[:0:-1]), sig]),
                       np.concatenate([np.conj(z[::-1]), coef[:1], z]))[m_max + N: m_max + N + n_out + 1]
    F = np.empty(2 * n_out + 1)
    F[0] = prod[0].real + offs[0, 0]
    F[1::2] = 2.0 * (prod[1:].real + offs[0, 1:n_out + 1])
    F[2::2] = 2.0 * (offs[1, 1:n_out + 1] - prod[1:].imag)
    return F


def project(coef: ArrayLike, breaks: ArrayLike, slopes: ArrayLike, offsets: ArrayLike,
            n_out: int | None = None, graze_tol: float = 1e-9) -> PiecewiseProjection:
    """The exact Fourier coefficients and Jacobian of ``g(w(tau))``, g piecewise linear and continuous.

    Parameters
    ----------
    coef : array_like, shape (2N+1,)
        ``[a_0, a_1, b_1, ..., a_N, b_N]`` of w(tau).
    breaks : array_like, shape (m,)
        Strictly increasing breakpoints of g (m >= 1).
    slopes, offsets : array_like, shape (m+1,)
        ``g(w) = slopes[i] w + offsets[i]`` on the i-th interval (0: below ``breaks[0]``, m: above
        ``breaks[-1]``); g must be continuous to :data:`CONTINUITY_RTOL`.
    n_out : int, optional
        Highest harmonic of the force (>= 0); default N.
    graze_tol : float
        Relative tolerance (>= 0) of the grazing flag: on the crossing rates relative to the RMS rate,
        and on the distances of the extrema to the breakpoints relative to the RMS amplitude.

    Returns
    -------
    PiecewiseProjection

    Notes
    -----
    No sampling enters ``force`` or ``sums``: they are exact up to the rounding of the crossing
    instants. At an exact grazing the force is still right (a touching extremum adds no crossing or
    two that cancel) and ``grazing`` is set; the Jacobian is then the limit from the side the
    rounding chose (the force is differentiable there, but not twice).
    """
    c, N = _coefficients(coef)
    b, s, o = _law(breaks, slopes, offsets)
    n_o = N if n_out is None else _v.integer("n_out", n_out, 0)
    tol = _v.real("graze_tol", graze_tol, nonnegative=True)
    return _project(c, N, b, s, o, n_o, tol)


def _project(c: NDArray[np.float64], N: int, b: NDArray[np.float64], s: NDArray[np.float64],
             o: NDArray[np.float64], n_o: int, tol: float) -> PiecewiseProjection:
    """:func:`project` of checked arguments (the harmonic balance checks its laws once)."""
    found = _find(c, N, b, grid_size(N))
    # the stiffness and the offset along w: those of the piece of w(0), then a jump at every crossing
    p0 = int(np.count_nonzero(found.w0 > b))
    bp = found.breakpoint
    sign = np.where(found.up, 1.0, -1.0)
    jumps = np.stack([sign * (s[bp + 1] - s[bp]), sign * (o[bp + 1] - o[bp])], axis=1)
    both = _sums(found.tau, jumps, np.array([s[p0], o[p0]]), n_o + max(n_o, N))
    sums = both[:, :, 0]
    force = _force(sums, both[:, : n_o + 1, 1], c, N, n_o)
    # grazing: the rates of the crossings and the distances of the extrema to the breakpoints
    amp2 = c[1::2] ** 2 + c[2::2] ** 2
    scale = math.sqrt(0.5 * float(np.sum(amp2)))
    rate_scale = math.sqrt(0.5 * float(np.arange(1, N + 1) ** 2 @ amp2))
    min_rate = float(np.min(np.abs(found.rate))) / rate_scale if found.rate.size else math.inf
    near_miss = min_depth = math.inf
    g_tau, g_bp, g_dist = np.empty(0), np.empty(0, dtype=np.int64), np.empty(0)
    if scale == 0.0:
        near_miss = 0.0 if np.any(b == c[0]) else math.inf
    elif found.extremum_tau.size:
        v, is_max = found.extremum_value, found.extremum_max
        j = np.searchsorted(b, v, side="left")  # b[:j] < v <= b[j:]
        padded = np.concatenate([[-np.inf], b, [np.inf]])
        above, below = (padded[j + 1] - v) / scale, (v - padded[j]) / scale
        miss, depth = np.where(is_max, above, below), np.where(is_max, below, above)
        near_miss, min_depth = float(np.min(miss)), float(np.min(depth))
        if min(near_miss, min_depth) <= tol:
            te = np.where(found.extremum_tau >= TWO_PI, found.extremum_tau - TWO_PI, found.extremum_tau)
            sel_m, sel_d = miss <= tol, depth <= tol
            g_tau = np.concatenate([te[sel_m], te[sel_d]])
            g_bp = np.concatenate([np.where(is_max, j, j - 1)[sel_m], np.where(is_max, j - 1, j)[sel_d]])
            g_dist = np.concatenate([miss[sel_m], -depth[sel_d]])
            order = np.argsort(g_tau, kind="stable")
            g_tau, g_bp, g_dist = g_tau[order], g_bp[order].astype(np.int64), g_dist[order]
    tau, bp, rate = _wrapped(found.tau, bp, found.rate)
    return PiecewiseProjection(force=force, sums=sums, tau=tau, breakpoint=bp, rate=rate, min_rate=min_rate,
                               near_miss=near_miss, grazing=bool(min(min_rate, near_miss, min_depth) <= tol),
                               min_depth=min_depth, graze_tau=g_tau, graze_breakpoint=g_bp, graze_distance=g_dist,
                               harmonics=N, n_out=n_o, scale=scale, rate_scale=rate_scale)
