"""Systems assembled from components: inertias, shafts, gear meshes, contacts, clearances, drags, loads.

A driveline (or any lumped torsional or translational chain) is described by
its parts; :class:`Assembly` holds them and :meth:`Assembly.build` makes the
:class:`AssembledSystem` every solver takes (the system protocol of
:mod:`driveline.system`):

==============  =============================================================
component       what it adds
==============  =============================================================
Inertia         one coordinate: an angle [rad] (inertia, kg m^2) or a
                displacement [m] (mass, kg)
Shaft           stiffness and viscous damping on the twist ``x_a - x_b``
                (``b`` None: to ground)
Mesh            a gear pair: the mesh deflection ``rho = R_a x_a + R_b x_b`` [m]
                (the two gears' angles counted in opposite senses, as the
                paper's Eq. 1), the mesh stiffness through a backlash law
                (exact or Models I-III) as a nonlinear element, and the mesh
                damping (viscous, always acting: the book's reading of the
                paper's c_g)
Contact         a spring acting only past a gap, on one side
                (:class:`~driveline.smoothing.OneSidedContact`), on
                ``x_a - x_b`` or ``x_a``
Clearance       a symmetric clearance (a backlash law) on ``x_a - x_b`` or ``x_a``
Drag            a constant torque (force) resisting the coordinate's positive sense
Load            a mean torque and harmonics (engine orders) of the excitation
                frequency on a coordinate
==============  =============================================================

**Rigid-body modes are removed exactly.** Every component's deflection is a
fixed combination ``w = d . x`` of the coordinates; a motion that deflects
none of them (the null space of the stacked ``d``) is a rigid-body mode:
stiffness, damping and the nonlinear forces do no work on it. The reduced
coordinates ``y`` are a set of component deflections that spans the rest
(chosen in the order of ``coordinates``, or shafts, meshes, contacts,
clearances); with ``x = A y + N q`` the rigid coordinates ``q`` are
eliminated by the Schur complement of the transformed mass matrix, which
does not depend on how ``q`` is chosen. Their equations only set the
rigid-body acceleration, which enters the reduced equations as a constant
inertial load. For the paper's driveline this is the reduction of Eq. (1) to
(delta1, delta2, delta3); :class:`driveline.paper.Driveline` is built this
way (the paper's driveline lives in :mod:`driveline.paper`: this module knows no paper).

Units are SI; a rotational coordinate's force is a torque [N m], a
translational one's a force [N]. A mesh's deflection and force are in m and N
whatever its gears.

**Values the assembled system cannot take are refused when it is built**,
each naming the part, the field and the range valid beside the other values
(a ``ValueError``; :mod:`driveline.systemfile` reports it at the file's key):
the inertias (masses) of a system within a factor 1e12 of each other (the
condition number of the mass matrix); each component's squared frequency on
the inertias it moves, ``k d'M^-1 d``, within a factor 1e12 of the others'
(the conditioning of the stiffness); the reference frequency within a factor
1e6 of the natural frequencies (every contact engaged), and each damping
rate ``c d'M^-1 d`` at most 1e6 times the highest of them; base radii within
1e-6 to 1e6 and a gear ratio within 1e4 (the reduction's rank decisions);
every entry a value adds to the matrices, and every load and gap, within
1e-100 to 1e100, so that products stay finite. Apart from the radii (a
mesh's deflection, in the unit of length, weighed against twists in rad),
these are ratios and products: a system in g, mm and ms builds as in SI.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from . import _validate as _v
from .smoothing import OneSidedContact, SmoothingModel
from .system import Excitation, NonlinearElement, Output, System

__all__ = ["Inertia", "Shaft", "Mesh", "Contact", "Clearance", "Drag", "Load", "Assembly", "AssembledSystem",
           "RIGID_MODE_TOL"]

#: an undamped mode whose squared frequency is at most this fraction of the largest is a rigid-body mode
#: (frequency 0): a frequency below 1e-6 of the highest, where the eigenvalue solver leaves round-off
RIGID_MODE_TOL = 1e-12


@dataclass(frozen=True)
class Inertia:
    """One coordinate: a rotating inertia [kg m^2] (angle in rad) or, with
    ``translational=True``, a mass [kg] (displacement in m).

    Parameters
    ----------
    name : str
        The coordinate's name.
    value : float
        The inertia [kg m^2], or the mass [kg] when translational.
    translational : bool, optional
        A mass on a displacement (m) instead of an inertia on an angle (rad); default ``False``.
    """

    name: str
    value: float
    translational: bool = False

    def __post_init__(self) -> None:
        _v.real(f"inertia {self.name!r} value", self.value, positive=True)

    @property
    def unit(self) -> str:
        return "m" if self.translational else "rad"

    @property
    def force_unit(self) -> str:
        return "N" if self.translational else "N m"


@dataclass(frozen=True)
class Shaft:
    """Stiffness [N m/rad or N/m] and damping [N m s/rad or N s/m] on ``x_a - x_b``
    (``between = (a, None)``: on ``x_a``, to ground).

    Parameters
    ----------
    name : str
        The shaft's name.
    between : tuple[str, str or None]
        The two coordinates ``(a, b)``; ``(a, None)``: between ``a`` and the ground.
    stiffness : float
        Stiffness [N m/rad or N/m].
    damping : float, optional
        Damping [N m s/rad or N s/m]; default ``0.0``.
    """

    name: str
    between: tuple[str, str | None]
    stiffness: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        # a shaft of zero stiffness holds nothing: the chain it closes has no static position (and
        # every steady state fails); a pure damper is not a component of this library
        _v.real(f"shaft {self.name!r} stiffness", self.stiffness, positive=True,
                hint="a shaft without stiffness holds nothing (leave the shaft out, or give its stiffness)")
        _v.real(f"shaft {self.name!r} damping", self.damping, nonnegative=True)


@dataclass(frozen=True)
class Mesh:
    """A gear pair: ``rho = radii[0] x_a + radii[1] x_b`` [m], force ``stiffness * backlash(rho)`` [N],
    damping [N s/m] on rho; ``force_name`` names the force output (default ``F_<name>``).

    Parameters
    ----------
    name : str
        The gear pair's name.
    gears : tuple[str, str]
        The two gears' coordinates.
    radii : tuple[float, float]
        Their base radii [m], signed: ``rho = radii[0] x_a + radii[1] x_b``.
    stiffness : float
        The mesh stiffness [N/m].
    backlash : SmoothingModel
        The backlash law of the gear pair.
    damping : float, optional
        The mesh damping [N s/m] on rho; default ``0.0``.
    force_name : str or None, optional
        Name of the force output (default ``F_<name>``).
    """

    name: str
    gears: tuple[str, str]
    radii: tuple[float, float]
    stiffness: float
    backlash: SmoothingModel
    damping: float = 0.0
    force_name: str | None = None

    def __post_init__(self) -> None:
        for r in self.radii:
            _v.real(f"mesh {self.name!r} base radius", r, positive=True)
        _v.real(f"mesh {self.name!r} stiffness", self.stiffness, positive=True)
        _v.real(f"mesh {self.name!r} damping", self.damping, nonnegative=True)
        if not isinstance(self.backlash, SmoothingModel):
            _v.fail(f"mesh {self.name!r} backlash", "a backlash model (dl.ExactBacklash, dl.ModelI, "
                    "dl.ModelII, dl.ModelIII)", self.backlash)


@dataclass(frozen=True)
class Contact:
    """A spring [N m/rad or N/m] that acts only past a gap on one side of ``x_a - x_b`` (or ``x_a``).

    Parameters
    ----------
    name : str
        The component's name.
    between : tuple[str, str or None]
        The two coordinates ``(a, b)``; ``(a, None)``: between ``a`` and the ground.
    stiffness : float
        Stiffness [N m/rad or N/m].
    law : OneSidedContact
        The one-sided contact law (:class:`~driveline.smoothing.OneSidedContact`).
    force_name : str or None, optional
        Name of the force output (default ``F_<name>``).
    """

    name: str
    between: tuple[str, str | None]
    stiffness: float
    law: OneSidedContact
    force_name: str | None = None

    def __post_init__(self) -> None:
        _v.real(f"contact {self.name!r} stiffness", self.stiffness, positive=True)
        if not isinstance(self.law, OneSidedContact):
            _v.fail(f"contact {self.name!r} law", "a dl.OneSidedContact(gap, side)", self.law)


@dataclass(frozen=True)
class Clearance:
    """A symmetric clearance (a backlash law) of stiffness [N m/rad or N/m] on ``x_a - x_b`` (or ``x_a``).

    Parameters
    ----------
    name : str
        The component's name (its deflection output is named after it).
    between : tuple[str, str or None]
        The two coordinates ``(a, b)``; ``(a, None)``: between ``a`` and the ground.
    stiffness : float
        Stiffness [N m/rad or N/m].
    law : SmoothingModel
        The backlash law (a smoothing model or the exact backlash).
    force_name : str or None, optional
        Name of the force output (default ``F_<name>``).
    damping : float, optional
        Viscous damping [N m s/rad or N s/m] on the same deflection, acting always, in contact
        or not (the book's reading of the mesh damping); default ``0.0``.
    """

    name: str
    between: tuple[str, str | None]
    stiffness: float
    law: SmoothingModel
    force_name: str | None = None
    damping: float = 0.0

    def __post_init__(self) -> None:
        _v.real(f"clearance {self.name!r} stiffness", self.stiffness, positive=True)
        _v.real(f"clearance {self.name!r} damping", self.damping, nonnegative=True)
        if not isinstance(self.law, SmoothingModel):
            _v.fail(f"clearance {self.name!r} law", "a backlash model (dl.ExactBacklash, dl.ModelI, "
                    "dl.ModelII, dl.ModelIII)", self.law)


@dataclass(frozen=True)
class Drag:
    """A constant torque [N m] (or force [N]) resisting the positive sense of a coordinate: the
    generalised force is ``-torque`` (a negative value pushes the coordinate forward).

    Parameters
    ----------
    at : str
        The coordinate it acts on.
    torque : float
        The constant torque [N m] (or force [N]) resisting the coordinate's positive sense.
    """

    at: str
    torque: float

    def __post_init__(self) -> None:
        _v.real(f"drag on {self.at!r} torque", self.torque)


@dataclass(frozen=True)
class Load:
    """The excitation on one coordinate: ``mean + sum_k Re(orders[k] exp(i k omega t))`` [N m or N].

    Parameters
    ----------
    at : str
        The coordinate it acts on.
    mean : float, optional
        The mean torque [N m] (or force [N]); default ``0.0``.
    orders : Mapping[int, complex], optional
        Complex amplitude of each engine order k of the fluctuation [N m or N]; default ``<factory>``.
    """

    at: str
    mean: float = 0.0
    orders: Mapping[int, complex] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _v.real(f"load on {self.at!r} mean", self.mean)
        clean = {}
        for k, a in self.orders.items():
            _v.integer(f"load on {self.at!r} order", k, 1, hint="an order multiplies the excitation frequency")
            a = complex(a)
            if not np.isfinite(a):
                _v.fail(f"load on {self.at!r} order {k} amplitude", "finite", a)
            clean[int(k)] = a
        object.__setattr__(self, "orders", clean)


def _named(kind: str, items: tuple) -> None:
    seen: set[str] = set()
    for it in items:
        if it.name in seen:
            _v.fail(f"{kind} name", "unique", it.name, "every component needs its own name")
        seen.add(it.name)


@dataclass(frozen=True)
class Assembly:
    """A lumped system described by its components (see the module docstring).

    Attributes
    ----------
    name : str
    inertias : tuple of Inertia
    shafts, meshes, contacts, clearances : tuples of the components
    drags, loads : tuples of Drag and Load
    reference_frequency : float
        f_ref [Hz]: the excitation frequency is ``omega = omega_bar 2 pi f_ref``.
    coordinates : tuple of str, optional
        The components whose deflections are the reduced coordinates, in
        order: one per degree of freedom, all of them (checked when built;
        default: every shaft, mesh, contact and clearance that adds an
        independent deflection, in that order).
    firing_per_rev : float, optional
        Excitation periods per revolution of the engine (for an engine-speed
        axis: ``omega = firing_per_rev * 2 pi rpm / 60``).
    source : str
        Where it was read from (a file), for messages.
    """

    name: str
    inertias: tuple[Inertia, ...]
    reference_frequency: float
    shafts: tuple[Shaft, ...] = ()
    meshes: tuple[Mesh, ...] = ()
    contacts: tuple[Contact, ...] = ()
    clearances: tuple[Clearance, ...] = ()
    drags: tuple[Drag, ...] = ()
    loads: tuple[Load, ...] = ()
    coordinates: tuple[str, ...] | None = None
    firing_per_rev: float | None = None
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for f in ("inertias", "shafts", "meshes", "contacts", "clearances", "drags", "loads"):
            object.__setattr__(self, f, tuple(getattr(self, f)))
        if not self.inertias:
            _v.fail("inertias", "at least one inertia or mass", "none")
        _v.real("reference_frequency", self.reference_frequency, positive=True)
        if self.firing_per_rev is not None:
            _v.real("firing_per_rev", self.firing_per_rev, positive=True)
        _named("inertia", self.inertias)
        _named("component", (*self.shafts, *self.meshes, *self.contacts, *self.clearances))
        names = {i.name for i in self.inertias}
        comp = {c.name for c in (*self.shafts, *self.meshes, *self.contacts, *self.clearances)}
        clash = names & comp
        if clash:
            _v.fail("component name", "different from every inertia's", sorted(clash)[0])

        def known(what: str, ref: str | None, allow_ground: bool = False) -> None:
            if ref is None and allow_ground:
                return
            if ref not in names:
                _v.fail(what, "the name of an inertia (" + ", ".join(sorted(names)) + ")", ref)

        for c in (*self.shafts, *self.contacts, *self.clearances):
            kind = type(c).__name__.lower()
            if len(c.between) != 2:
                _v.fail(f"{kind} {c.name!r} between", "two names (the second may be None: ground)", c.between)
            known(f"{kind} {c.name!r} between", c.between[0])
            known(f"{kind} {c.name!r} between", c.between[1], allow_ground=True)
            if c.between[0] == c.between[1]:
                _v.fail(f"{kind} {c.name!r} between", "two different inertias", c.between,
                        "a component between an inertia and itself deflects nothing")
        for m in self.meshes:
            if len(m.gears) != 2 or len(m.radii) != 2:
                _v.fail(f"mesh {m.name!r} gears and radii", "two of each", (m.gears, m.radii))
            for g in m.gears:
                known(f"mesh {m.name!r} gears", g)
            if m.gears[0] == m.gears[1]:
                _v.fail(f"mesh {m.name!r} gears", "two different inertias", m.gears,
                        "a gear cannot mesh with itself")
            for g in m.gears:
                if self.inertia(g).translational:
                    _v.fail(f"mesh {m.name!r} gears", "rotating inertias (a mesh turns angles into "
                            "a deflection in m through the base radii)", g)
        for d in (*self.drags, *self.loads):
            known(f"{type(d).__name__.lower()} at", d.at)
        if self.coordinates is not None:
            object.__setattr__(self, "coordinates", tuple(self.coordinates))
            for c in self.coordinates:
                if c not in comp:
                    _v.fail("coordinates", "names of shafts, meshes, contacts or clearances", c)
            if len(set(self.coordinates)) != len(self.coordinates):
                _v.fail("coordinates", "distinct names (each component's deflection once)", list(self.coordinates))

    # -- how the parts hang together -------------------------------------------------
    def _links(self) -> list[tuple[str, str | None]]:
        """The pairs of inertias (or inertia and ground, None) each component joins."""
        out = [tuple(c.between) for c in (*self.shafts, *self.contacts, *self.clearances)]
        return out + [tuple(m.gears) for m in self.meshes]

    def unconnected(self) -> list[str]:
        """The inertias no shaft, mesh, contact or clearance names (loads and drags do not connect)."""
        touched = {x for pair in self._links() for x in pair if x is not None}
        return [i.name for i in self.inertias if i.name not in touched]

    def chains(self) -> list[tuple[str, ...]]:
        """The groups of inertias joined by components (through ground too), in the order of the inertias.

        One chain is the normal case; a second one is a second system that
        does not act on the first (see :func:`driveline.systemfile.load_assembly`,
        which warns about it).
        """
        parent = {i.name: i.name for i in self.inertias}
        parent["ground"] = "ground"

        def root(x: str) -> str:
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        for a, b in self._links():
            ra, rb = root(a), root("ground" if b is None else b)
            if ra != rb:
                parent[ra] = rb
        groups: dict[str, list[str]] = {}
        for i in self.inertias:
            groups.setdefault(root(i.name), []).append(i.name)
        return [tuple(g) for g in groups.values()]

    # -- lookups ---------------------------------------------------------------
    def inertia(self, name: str) -> Inertia:
        for i in self.inertias:
            if i.name == name:
                return i
        _v.fail("inertia", "the name of an inertia", name)

    def index(self, name: str) -> int:
        return [i.name for i in self.inertias].index(name)

    # -- variants ----------------------------------------------------------------
    def with_load(self, mean: float | None = None, amplitude: float | None = None,
                  order: int | None = None, at: str | None = None) -> "Assembly":
        """A copy with the mean and/or the amplitude of one order of a load changed.

        Parameters
        ----------
        mean : float, optional
            The load's new mean [N m or N].
        amplitude : float, optional
            The new amplitude of ``order`` [N m or N] (its phase kept; 0 when new).
        order : int, optional
            Default: the lowest order of the load (1 if it has none).
        at : str, optional
            Which load (by coordinate); default the first.
        """
        if not self.loads:
            _v.fail("loads", "at least one load to vary", "none")
        idx = 0 if at is None else next((i for i, ld in enumerate(self.loads) if ld.at == at), None)
        if idx is None:
            _v.fail("at", "a coordinate with a load (" + ", ".join(ld.at for ld in self.loads) + ")", at)
        ld = self.loads[idx]
        orders = dict(ld.orders)
        if amplitude is not None:
            _v.real("amplitude", amplitude, nonnegative=True)
            k = order if order is not None else min(orders, default=1)
            phase = np.angle(orders[k]) if k in orders and orders[k] != 0 else 0.0
            orders[k] = amplitude * np.exp(1j * phase)
        new = Load(ld.at, ld.mean if mean is None else float(mean), orders)
        loads = self.loads[:idx] + (new,) + self.loads[idx + 1:]
        return dataclasses.replace(self, loads=loads)

    def build(self) -> "AssembledSystem":
        """The system every solver takes."""
        return AssembledSystem(self)


#: relative tolerance of the rank decisions of the reduction
_RANK_RTOL = 1e-10

# -- the ranges of the values: what keeps the assembled system finite and well conditioned -----------
#: how far from 1 a base radius may be (in m, against the twists in rad of the reduction's rank decisions,
#: whose tolerance is :data:`_RANK_RTOL`), and the largest ratio of a mesh's two radii
_RADIUS_RANGE = 1e6
_GEAR_RATIO = 1e4
#: the largest ratio of two inertias (or two masses) of one system: the condition number of their
#: diagonal mass matrix (beyond about 1e16 the reduced mass matrix is singular in floating point)
_MASS_RATIO = 1e12
#: the largest ratio of two components' squared frequencies on the inertias they move (k d'M^-1 d):
#: the condition number of the stiffness, a factor 1e6 between their frequencies
_STIFFNESS_RATIO = 1e12
#: how far the reference frequency may lie from the natural frequencies, and a damping rate (c d'M^-1 d)
#: above the highest of them
_FREQUENCY_RATIO = 1e6
#: the largest entry (a value times the coordinates it acts on) a part may add to the matrices, the loads
#: and the gaps, and the smallest an inertia or a stiffness may add: products of three stay finite floats
_LARGEST = 1e100


class _PartError(ValueError):
    """A value of one part of an assembly out of the range the assembled system can take.

    The message reads as every ``ValueError`` of the library (``"<part> <field> must be <what is
    valid>, got <value>; <hint>"``); the attributes say which part and field, so that
    :mod:`driveline.systemfile` names the file's table and key.

    Parameters
    ----------
    kind : str
        ``"inertia"``, ``"shaft"``, ``"mesh"``, ``"contact"``, ``"clearance"``, ``"drag"``, ``"load"``
        or ``"assembly"`` (a field of the assembly itself).
    name : str or None
        The part's name (a drag's or a load's coordinate); None for the assembly.
    field : str
        ``"value"``, ``"stiffness"``, ``"damping"``, ``"gap"``, ``"torque"``, ``"mean"``,
        ``"order <k> amplitude"``, ``"reference_frequency"`` or ``"coordinates"``.
    requirement : str
        What is valid.
    value : object
        The value given.
    hint : str, optional
        What to do about it.
    index : int, optional
        The part's position among the parts of its kind (a drag or a load, which have no name).
    """

    def __init__(self, kind: str, name: str | None, field: str, requirement: str, value: object,
                 hint: str = "", index: int | None = None) -> None:
        self.kind, self.name, self.field, self.index = kind, name, field, index
        self.requirement, self.value, self.hint = requirement, value, hint
        label = field if kind == "assembly" else (f"{kind} on {name!r} {field}" if kind in ("drag", "load")
                                                  else f"{kind} {name!r} {field}")
        super().__init__(f"{label} must be {requirement}, got {value!r}" + (f"; {hint}" if hint else ""))


def _g(log10_value: float) -> str:
    """A number given by its log10, as ``%.3g`` (beyond the floats: ``1e+400``)."""
    if log10_value > 300 or log10_value < -300:
        return f"1e{log10_value:+.0f}"
    return f"{10.0 ** log10_value:.3g}"


def _log10(x: float) -> float:
    """log10 of a positive finite number (of a float too large or small for its square: no warning)."""
    return math.log10(x)


def _out_of_range(logs: NDArray, span: float, lo: NDArray, hi: NDArray
                  ) -> tuple[int, float, float, list[int]] | None:
    """The value of a set that is farthest out of its range, with the range it may take beside the others.

    Parameters
    ----------
    logs : ndarray
        log10 of the values.
    span : float
        The decades the values may spread over (``inf``: no limit).
    lo, hi : ndarray
        log10 of each value's own bounds.

    Returns
    -------
    tuple of (int, float, float, list of int) or None
        ``(i, lo_i, hi_i, rest)``: the value out of range (of values that spread over more than
        ``span``, the first of those farthest from the median, removed one at a time until the rest
        spread over at most ``span``; else the first out of its own bounds), log10 of the range it may
        take (its own bounds, and within ``span`` of the rest) and the rest (the values that range is
        measured from); None when every value is in range.
    """
    keep = list(range(len(logs)))
    removed: list[int] = []
    while len(keep) > 1 and logs[keep].max() - logs[keep].min() > span:
        med = float(np.median(logs[keep]))
        j = max(keep, key=lambda i: (abs(logs[i] - med), abs(logs[i])))
        keep.remove(j)
        removed.append(j)

    def window(j: int, rest: list[int]) -> tuple[int, float, float, list[int]]:
        a, b = float(lo[j]), float(hi[j])
        if rest and np.isfinite(span):
            a, b = max(a, float(logs[rest].max()) - span), min(b, float(logs[rest].min()) + span)
        return j, a, b, rest

    for j in removed:
        hit = window(j, keep)
        if not hit[1] <= logs[j] <= hit[2]:
            return hit
    if removed:
        return window(removed[-1], keep)
    for j in range(len(logs)):
        if not lo[j] <= logs[j] <= hi[j]:
            return window(j, [i for i in range(len(logs)) if i != j])
    return None


def _between(lo: float, hi: float, unit: str = "") -> str:
    """``"between <lo> and <hi> <unit> here"`` of two log10 bounds (``"at most"``, ``"at least"`` when one
    is open)."""
    u = f" {unit}" if unit else ""
    if lo > hi:
        return "in a range the other values leave empty here (they are out of range too)"
    if not np.isfinite(lo):
        return f"at most {_g(hi)}{u} here"
    if not np.isfinite(hi):
        return f"at least {_g(lo)}{u} here"
    return f"between {_g(lo)} and {_g(hi)}{u} here"


class AssembledSystem(System):
    """The reduced equations of an :class:`Assembly` (see the module docstring).

    Parameters
    ----------
    assembly : Assembly
        The assembly to reduce (see the module docstring).

    Attributes
    ----------
    assembly : Assembly
    M, C, K : ndarray, shape (ndof, ndof)
        Reduced mass, damping and stiffness; the coordinates are the
        deflections of the components named in ``dof_names``.
    A : ndarray, shape (n_inertias, ndof)
        The absolute coordinates from the reduced ones, up to a rigid motion
        (``x = A y + N q``).
    rigid_modes : ndarray, shape (n_inertias, n_rigid)
        A basis of the removed rigid-body motions (orthonormal).
    """

    def __init__(self, assembly: Assembly) -> None:
        if not isinstance(assembly, Assembly):
            _v.fail("assembly", "a dl.Assembly (or use dl.load_system(file))", type(assembly).__name__)
        self.assembly = a = assembly
        n = len(a.inertias)
        eye = np.eye(n)

        def vec(between: tuple[str, str | None]) -> NDArray:
            d = eye[a.index(between[0])].copy()
            if between[1] is not None:
                d -= eye[a.index(between[1])]
            return d

        self._check_radii()
        # every component's deflection d . x, with its kind
        rows: dict[str, tuple[NDArray, str, object]] = {}
        for s in a.shafts:
            rows[s.name] = (vec(s.between), "shaft", s)
        for m in a.meshes:
            d = np.zeros(n)
            d[a.index(m.gears[0])] += m.radii[0]
            d[a.index(m.gears[1])] += m.radii[1]
            rows[m.name] = (d, "mesh", m)
        for c in (*a.contacts, *a.clearances):
            rows[c.name] = (vec(c.between), type(c).__name__.lower(), c)
        self._rows = rows
        W_all = np.array([r[0] for r in rows.values()]).reshape(len(rows), n)
        # rigid-body modes: the motions that deflect no component
        N = sla.null_space(W_all, rcond=_RANK_RTOL) if len(rows) else np.eye(n)
        r = n - N.shape[1]
        if r == 0:
            _v.fail("assembly", "at least one shaft, mesh, contact or clearance that deflects", "none",
                    "a system of free inertias has no vibration to solve")
        loose = a.unconnected()
        if loose:
            _v.fail(f"inertia {loose[0]!r}", "connected by a shaft, mesh, contact or clearance", "nothing",
                    "no component names it (a load or a drag does not connect it); connect it or leave it out")
        order = list(a.coordinates) if a.coordinates is not None else []
        order += [k for k in rows if k not in order]
        chosen: list[str] = []
        for k in order:
            trial = np.array([rows[c][0] for c in chosen + [k]])
            if np.linalg.matrix_rank(trial, tol=_RANK_RTOL * np.abs(trial).max() * max(trial.shape)) > len(chosen):
                chosen.append(k)
            if len(chosen) == r:
                break
        if a.coordinates is not None:
            self._check_coordinates(list(a.coordinates), chosen, rows, n)
        Wr = np.array([rows[c][0] for c in chosen])
        T = np.linalg.inv(np.vstack([Wr, N.T]))          # x = T (y, q)
        self.A, self.rigid_modes = T[:, :r], N
        # each component's deflection in the reduced coordinates: a unit vector for the chosen
        # ones (exactly), the combination of them for the others
        self._dirs = {}
        for k, (d, _, _) in rows.items():
            if k in chosen:
                self._dirs[k] = np.eye(r)[chosen.index(k)]
            else:
                self._dirs[k] = np.linalg.lstsq(Wr.T, d, rcond=None)[0]
        # the values' ranges (each error names the part and the field, before anything overflows):
        # the inertias, the reduced mass matrix, the stiffnesses, the damping, the loads and gaps
        self._check_inertias(T[:, :r])
        Mx = np.diag([i.value for i in a.inertias])
        Mt = T.T @ Mx @ T
        Mrr, Mrq, Mqq = Mt[:r, :r], Mt[:r, r:], Mt[r:, r:]
        self._MrqMqqinv = Mrq @ np.linalg.inv(Mqq) if Mqq.size else np.zeros((r, 0))
        self.M = Mrr - self._MrqMqqinv @ Mrq.T
        self.M = 0.5 * (self.M + self.M.T)
        try:
            Li = np.linalg.inv(np.linalg.cholesky(self.M))     # M^-1 = Li' Li
        except np.linalg.LinAlgError:
            _v.fail("the reduced mass matrix", "positive definite", "one that is singular in floating point",
                    "base radii so unequal, or inertias so unequal, that the reduction loses an inertia to "
                    "rounding")
        self._check_stiffness(Li)
        K, C = np.zeros((r, r)), np.zeros((r, r))
        for s in a.shafts:
            dy = self._dirs[s.name]
            K += s.stiffness * np.outer(dy, dy)
            C += s.damping * np.outer(dy, dy)
        for m in (*a.meshes, *a.clearances):
            dy = self._dirs[m.name]
            C += m.damping * np.outer(dy, dy)
        self.C, self.K = C, K
        self._T = T
        w2 = self._engaged_w2(Li)
        self._check_damping(Li, w2)
        self._check_reference_frequency(w2)
        self._check_loads_and_gaps(T[:, :r])
        # generalised forces
        mean = np.zeros(n)
        harm: dict[int, NDArray] = {}
        for ld in a.loads:
            i = a.index(ld.at)
            mean[i] += ld.mean
            for k, amp in ld.orders.items():
                if amp != 0:
                    harm.setdefault(k, np.zeros(n, dtype=complex))[i] += amp
        for dg in a.drags:
            mean[a.index(dg.at)] -= dg.torque
        self.excitation = Excitation(mean=self._reduce(mean),
                                     harmonics={k: self._reduce(F) for k, F in sorted(harm.items())})
        self.omega_ref = 2.0 * np.pi * a.reference_frequency
        self.dof_names = tuple(chosen)
        self.dof_units = tuple(self._unit(c) for c in chosen)
        # nonlinear elements: the meshes' stiffness, the contacts and clearances
        elements = []
        for m in a.meshes:
            elements.append(NonlinearElement(m.name, self._dirs[m.name], m.stiffness, m.backlash,
                                             "m", m.force_name or f"F_{m.name}", "N"))
        for c in (*a.contacts, *a.clearances):
            elements.append(NonlinearElement(c.name, self._dirs[c.name], c.stiffness, c.law,
                                             self._unit(c.name), c.force_name or f"F_{c.name}",
                                             self._force_unit(c.name)))
        self.elements = tuple(elements)
        for name in ("M", "C", "K"):
            if not np.all(np.isfinite(getattr(self, name))):
                _v.fail(f"the reduced {name}", "finite", "values that overflow",
                        "a mass, stiffness or radius so large or small that the reduction overflows")
        if not (np.all(np.isfinite(self.excitation.mean)) and all(np.all(np.isfinite(v)) for v in
                                                                  self.excitation.harmonics.values())):
            _v.fail("the reduced load", "finite", "values that overflow", "a load too large for the reduction")
        self._finish()
        self._check_held()

    # -- the values' ranges --------------------------------------------------------------
    def _check_coordinates(self, given: list[str], chosen: list[str], rows: dict, n: int) -> None:
        """The ``coordinates`` of the assembly name every reduced coordinate, each an independent deflection."""
        r = len(chosen)
        rigid = n - r
        what = (f"{r} name{'s' if r != 1 else ''}, one per degree of freedom ({n} inertia{'s' if n != 1 else ''} "
                f"less {rigid} free rigid-body motion{'s' if rigid != 1 else ''}), of shafts, meshes, contacts "
                f"or clearances ({', '.join(sorted(rows))}) whose deflections are independent")
        if len(given) != r:
            raise _PartError("assembly", None, "coordinates", what, given,
                             f"for example {chosen!r} (those given, completed in the order of the components), "
                             "or leave it out (that order)")
        if chosen != given:
            bad = next(c for c in given if c not in chosen)
            raise _PartError("assembly", None, "coordinates", what, given,
                             f"the deflection of {bad!r} is a combination of the ones named before it; for "
                             f"example {chosen!r}")

    def _check_radii(self) -> None:
        """Each mesh's base radii within :data:`_RADIUS_RANGE` of 1 (the reduction's rank decisions weigh a
        mesh's deflection, in m, against the twists, in rad) and within :data:`_GEAR_RATIO` of each other."""
        for m in self.assembly.meshes:
            logs = [_log10(r) for r in m.radii]
            top = _log10(_RADIUS_RANGE)
            ratio = _log10(_GEAR_RATIO)
            if max(abs(x) for x in logs) > top or abs(logs[0] - logs[1]) > ratio:
                raise _PartError("mesh", m.name, "base radii",
                                 f"two radii between {1 / _RADIUS_RANGE:.0e} and {_RADIUS_RANGE:.0e}, within a "
                                 f"factor {_GEAR_RATIO:.0e} of each other (the gear ratio)", list(m.radii),
                                 "beyond, the reduction cannot tell the mesh's deflection from the other "
                                 "components' in floating point, or an inertia reflected through the gear "
                                 "ratio dwarfs the others")

    def _parts(self) -> list[tuple[str, object, float]]:
        """Every component with a stiffness: (kind, component, stiffness), in the order of the assembly."""
        a = self.assembly
        return ([("shaft", s, s.stiffness) for s in a.shafts] + [("mesh", m, m.stiffness) for m in a.meshes]
                + [("contact", c, c.stiffness) for c in a.contacts]
                + [("clearance", c, c.stiffness) for c in a.clearances])

    def _check_inertias(self, A: NDArray) -> None:
        """Each kind's inertias (masses) within :data:`_MASS_RATIO` of each other, their entries of the mass
        matrix (a value times the square of how far its coordinate moves per reduced one) within
        :data:`_LARGEST` and its inverse."""
        a = self.assembly
        amax = np.abs(A).max(axis=1)
        big = _log10(_LARGEST)
        for translational, what, unit in ((False, "inertia", "kg m^2"), (True, "mass", "kg")):
            idx = [i for i, x in enumerate(a.inertias) if x.translational == translational and amax[i] > 0]
            if not idx:
                continue
            logs = np.array([_log10(a.inertias[i].value) for i in idx])
            lead = np.array([2 * _log10(amax[i]) for i in idx])
            hit = _out_of_range(logs, _log10(_MASS_RATIO), -big - lead, big - lead)
            if hit is None:
                continue
            j, lo, hi, _ = hit
            x = a.inertias[idx[j]]
            raise _PartError("inertia", x.name, "value",
                             f"a positive value {_between(lo, hi, unit)} (within a factor {_MASS_RATIO:.0e} of "
                             f"every other {what}: a condition number of the mass matrix at most "
                             f"{_MASS_RATIO:.0e}; and its entries of the mass matrix of size {1 / _LARGEST:.0e} to "
                             f"{_LARGEST:.0e})", x.value,
                             "beyond, the mass matrix is singular in floating point, or its products overflow")

    def _check_stiffness(self, Li: NDArray) -> None:
        """Each component's squared frequency on the inertias it moves (``k d'M^-1 d``, M the reduced mass
        matrix, ``M^-1 = Li' Li``) within :data:`_STIFFNESS_RATIO` of the others', its entries of the
        stiffness matrix within :data:`_LARGEST` and its inverse."""
        parts = self._parts()
        if not parts:
            return
        big = _log10(_LARGEST)
        logk = np.array([_log10(k) for _, _, k in parts])
        logq, lead = np.empty(len(parts)), np.empty(len(parts))
        for i, (_, c, _) in enumerate(parts):
            d = self._dirs[c.name]
            z = Li @ d
            logq[i] = 2 * _log10(float(np.linalg.norm(z)))
            lead[i] = 2 * _log10(float(np.abs(d).max()))
        logs = logk + logq                      # log10 of the squared frequencies [rad^2/s^2]
        hit = _out_of_range(logs, _log10(_STIFFNESS_RATIO), -big - lead + logq, big - lead + logq)
        if hit is None:
            return
        j, lo, hi, rest = hit
        kind, c, k = parts[j]
        to_hz = _log10(2 * np.pi)
        f_rest = sorted({_g(logs[rest].min() / 2 - to_hz), _g(logs[rest].max() / 2 - to_hz)}, key=float) if rest else []
        others = f" ({' to '.join(f_rest)} Hz)" if rest else ""
        raise _PartError(kind, c.name, "stiffness",
                         f"{_between(lo - logq[j], hi - logq[j])} (so that its frequency on the inertias it "
                         f"moves, sqrt(k d'M^-1 d) / 2 pi, {_g(logs[j] / 2 - to_hz)} Hz with this value, is "
                         f"within a factor {np.sqrt(_STIFFNESS_RATIO):.0e} of every other component's{others}: "
                         f"a condition number of the stiffness at most {_STIFFNESS_RATIO:.0e}; and its entries "
                         f"of the stiffness matrix of size {1 / _LARGEST:.0e} to {_LARGEST:.0e})", k,
                         "beyond, the stiffness matrix is singular in floating point (a motion seems held by "
                         "nothing), or it overflows; or bring the others' frequencies nearer (their stiffnesses, "
                         "or the inertias they move)")

    def _engaged_w2(self, Li: NDArray) -> NDArray:
        """The squared natural angular frequencies [rad^2/s^2] with every component engaged (``M^-1 = Li'
        Li``), ascending."""
        K_all = self.K.copy()
        for kind, c, k in self._parts():
            if kind != "shaft":
                K_all += k * np.outer(self._dirs[c.name], self._dirs[c.name])
        return np.linalg.eigvalsh(Li @ K_all @ Li.T)

    def _check_damping(self, Li: NDArray, w2: NDArray) -> None:
        """Each damping's rate on the inertias it moves (``c d'M^-1 d`` [1/s], ``M^-1 = Li' Li``)
        at most :data:`_FREQUENCY_RATIO` times the highest natural angular frequency (``w2``: the squared
        ones), its entries of the damping matrix within :data:`_LARGEST`."""
        a = self.assembly
        parts = [("shaft", s, s.damping) for s in a.shafts if s.damping > 0] + [
            ("mesh", m, m.damping) for m in a.meshes if m.damping > 0] + [
            ("clearance", c, c.damping) for c in a.clearances if c.damping > 0]
        if not parts:
            return
        w_hi = float(np.sqrt(max(float(w2.max()), np.finfo(float).tiny)))
        big = _log10(_LARGEST)
        logc = np.array([_log10(c) for _, _, c in parts])
        hi = np.empty(len(parts))
        for i, (_, p, _) in enumerate(parts):
            d = self._dirs[p.name]
            logq = 2 * _log10(float(np.linalg.norm(Li @ d)))
            hi[i] = min(_log10(_FREQUENCY_RATIO * w_hi) - logq, big - 2 * _log10(float(np.abs(d).max())))
        hit = _out_of_range(logc, np.inf, np.full(len(parts), -np.inf), hi)
        if hit is None:
            return
        j, _, top, _ = hit
        kind, p, c = parts[j]
        raise _PartError(kind, p.name, "damping",
                         f">= 0 and {_between(-np.inf, top)} (a damping rate on the inertias it moves, "
                         f"c d'M^-1 d, at most {_FREQUENCY_RATIO:.0e} times the highest natural angular "
                         f"frequency, {w_hi:.3g} rad/s with every contact engaged; its entries of the damping "
                         f"matrix below {_LARGEST:.0e})", c,
                         "beyond, the damping dwarfs the stiffness in floating point (the equations turn "
                         "singularly stiff), or it overflows")

    def _check_loads_and_gaps(self, A: NDArray) -> None:
        """Each load, drag and gap (and a contact's force at its gap) below :data:`_LARGEST` in size on the
        reduced coordinates, each positive gap above its inverse."""
        a = self.assembly
        big = _log10(_LARGEST)
        amax = np.abs(A).max(axis=1)
        span = f"(so that the loads, the forces and their products stay finite: below {_LARGEST:.0e})"
        for idx, ld in enumerate(a.loads):
            lead = _log10(max(float(amax[a.index(ld.at)]), np.finfo(float).tiny))
            for what, v in (("mean", ld.mean), *((f"order {k} amplitude", abs(z)) for k, z in ld.orders.items())):
                if v != 0 and _log10(abs(v)) > big - lead:
                    raise _PartError("load", ld.at, what, f"in size {_between(-np.inf, big - lead)} {span}", v,
                                     index=idx)
        for idx, dg in enumerate(a.drags):
            lead = _log10(max(float(amax[a.index(dg.at)]), np.finfo(float).tiny))
            if dg.torque != 0 and _log10(abs(dg.torque)) > big - lead:
                raise _PartError("drag", dg.at, "torque", f"in size {_between(-np.inf, big - lead)} {span}",
                                 dg.torque, index=idx)
        for kind, c, k in self._parts():
            law = c.backlash if kind == "mesh" else getattr(c, "law", None)
            if law is None:
                continue
            what, g = ("gap", law.gap) if isinstance(law, OneSidedContact) else ("backlash", getattr(law, "b", 0.0))
            if not g > 0:
                continue
            dmax = float(np.abs(self._dirs[c.name]).max())
            hi = min(big, big - _log10(k) - _log10(dmax))
            if not -big <= _log10(g) <= hi:
                raise _PartError(kind, c.name, what,
                                 f"{_between(-big, hi)} (so that the gap, and the force of the stiffness across "
                                 f"it, stay between {1 / _LARGEST:.0e} and {_LARGEST:.0e}: their products finite)",
                                 g)

    def _check_reference_frequency(self, w2: NDArray) -> None:
        """The reference frequency within :data:`_FREQUENCY_RATIO` of the natural frequencies (``w2``: the
        squared angular ones, every contact engaged), and ``omega_ref^2 M`` and ``omega_ref C`` below
        :data:`_LARGEST`. A stiffness that holds no motion (:meth:`_check_held`) sets no lower bound."""
        a = self.assembly
        top = max(float(w2.max()), np.finfo(float).tiny)
        held = float(w2.min()) > 1e-14 * top
        to_hz, ratio = _log10(2 * np.pi), _log10(_FREQUENCY_RATIO)
        f_lo = 0.5 * _log10(float(w2.min()) if held else 1e-14 * top) - to_hz
        f_hi = 0.5 * _log10(top) - to_hz
        lo, hi = (f_lo - ratio) if held else -np.inf, f_hi + ratio
        big = _log10(_LARGEST)
        hi = min(hi, 0.5 * (big - _log10(float(np.abs(self.M).max()))) - to_hz)
        if np.abs(self.C).max() > 0:
            hi = min(hi, big - _log10(float(np.abs(self.C).max())) - to_hz)
        f = a.reference_frequency
        if not lo <= _log10(f) <= hi:
            hint = ("a period of the excitation would span more than 1e6 periods of the system, and omega^2 M "
                    "vanishes beside K" if _log10(f) < lo else
                    "the dynamic stiffness K - omega^2 M loses K to rounding beside omega^2 M, or overflows")
            raise _PartError("assembly", None, "reference_frequency",
                             f"{_between(lo, hi, 'Hz')} (within a factor {_FREQUENCY_RATIO:.0e} of the natural "
                             f"frequencies with every contact engaged, {_g(f_lo) + ' to ' if held else 'up to '}"
                             f"{_g(f_hi)} Hz, and omega^2 M below {_LARGEST:.0e})", f, hint)

    def _check_held(self) -> None:
        """Physical checks of the reduced system: every motion is held by some stiffness, and the mean
        load has a static position to press the system into (a ``ValueError`` naming the motion)."""
        K_all = self.K.copy()
        for e in self.elements:
            K_all += e.stiffness * np.outer(e.direction, e.direction)
        # the stiffness against each motion, relative to the stiffest (mass-normalised: the modes)
        L = np.linalg.cholesky(self.M)
        Li = np.linalg.inv(L)
        w2, V = np.linalg.eigh(Li @ K_all @ Li.T)
        top = max(float(np.abs(w2).max()), np.finfo(float).tiny)
        if w2.min() <= 1e-14 * top:
            mode = Li.T @ V[:, 0]
            names = [self.dof_names[j] for j in np.argsort(-np.abs(mode)) if abs(mode[j]) > 1e-3 * np.abs(mode).max()]
            _v.fail("the stiffness", "one that holds every motion (positive definite with every component "
                    "engaged)", "a singular one", f"nothing holds the motion of {', '.join(names[:4])}: "
                    "a stiffness of zero, or one negligible beside the others (or an inertia reflected through "
                    "a large gear ratio that dwarfs the others)")
        # under the mean load: the contacts it opens may leave a motion pushed with nothing to hold it
        y = self.x_ref
        K = self.K.copy()
        for e in self.elements:
            w = float(e.direction @ y)
            if isinstance(e.law, OneSidedContact):
                on = e.law.side * w > e.law.gap * (1 - 1e-9)
            elif e.law.half_gap is not None:
                on = abs(w) > e.law.half_gap * (1 - 1e-9)
            else:
                on = True
            if on:
                K += e.stiffness * np.outer(e.direction, e.direction)
        w2, V = np.linalg.eigh(Li @ K @ Li.T)
        free = V[:, w2 <= 1e-14 * top]
        if free.size:
            f = Li @ self.excitation.mean
            push = free.T @ f
            scale = max(float(np.abs(f).max()), np.finfo(float).tiny)
            if np.abs(push).max() > 1e-9 * scale:
                mode = Li.T @ free[:, int(np.argmax(np.abs(push)))]
                names = [self.dof_names[j] for j in np.argsort(-np.abs(mode))
                         if abs(mode[j]) > 1e-3 * np.abs(mode).max()]
                _v.fail("the mean load", "one the system can hold (a static position to press it into)",
                        "a load that pushes a free motion",
                        f"the motion of {', '.join(names[:4])} is held only by a contact that the mean load "
                        "opens, so it drifts away and has no periodic steady state; reverse the contact's "
                        "side or the load, or add a shaft")

    # -- the reduction -----------------------------------------------------------
    def _reduce(self, Q: NDArray) -> NDArray:
        """Generalised forces on the reduced coordinates: Q_r - M_rq M_qq^-1 Q_q."""
        Qt = self._T.T @ Q
        r = self.A.shape[1]
        return Qt[:r] - self._MrqMqqinv @ Qt[r:]

    def _first_inertia(self, name: str) -> Inertia:
        d, kind, comp = self._rows[name]
        ref = comp.gears[0] if kind == "mesh" else comp.between[0]
        return self.assembly.inertia(ref)

    def _unit(self, name: str) -> str:
        return "m" if self._rows[name][1] == "mesh" else self._first_inertia(name).unit

    def _force_unit(self, name: str) -> str:
        return "N" if self._rows[name][1] == "mesh" else self._first_inertia(name).force_unit

    def deflection_direction(self, name: str) -> NDArray[np.float64]:
        """The combination of the reduced coordinates that is a component's deflection."""
        if name not in self._rows:
            _v.fail("name", "a shaft, mesh, contact or clearance (" + ", ".join(self._rows) + ")", name)
        return self._dirs[name].copy()

    # -- what the solvers and tables use -------------------------------------------
    @property
    def outputs(self) -> tuple[Output, ...]:
        """Every component's deflection (max, mean, min, RMS) and every element's force (max, min;
        the first backlash element's as ``force_*``, the columns the regime and the maps read)."""
        out = [Output(name, self._unit(name), combination=self.deflection_direction(name)) for name in self._rows]
        reg = self.regime_element
        for i, e in enumerate(self.elements):
            out.append(Output(e.force_name, e.force_unit, element=i, statistics=("max", "min"),
                              stem="force" if i == reg else f"force_{e.name}"))
        return tuple(out)

    @property
    def x_scale(self) -> NDArray[np.float64]:
        """A size per coordinate, in the coordinate's own unit: half the clearance of a backlash, the gap
        of a contact, the static twist of a shaft (its reduced mean load over its stiffness); where a
        coordinate has none of these (a contact without gap, a shaft without mean load, or one whose
        static twist is below 1e-3 of its vibration), the amplitude of its linear response
        (:meth:`linear_amplitude`). So the scale follows the system's units: the same system in mm and
        N·1e6 has the scales of its SI version times 1000."""
        amp = self.linear_amplitude()
        out = np.empty(self.ndof)
        for i, name in enumerate(self.dof_names):
            _, kind, comp = self._rows[name]
            if kind == "mesh":
                out[i] = comp.backlash.half_gap
            elif kind == "clearance":
                out[i] = comp.law.half_gap
            elif kind == "contact":
                out[i] = comp.law.gap if comp.law.gap > 0 else amp[i]
            else:
                k = comp.stiffness
                static = abs(self.excitation.mean[i]) / k if k > 0 else 0.0
                out[i] = static if static > 1e-3 * amp[i] else amp[i]
        # a coordinate that neither loads nor excitation move: the largest scale of its unit
        for i, name in enumerate(self.dof_names):
            if not (np.isfinite(out[i]) and out[i] > 0):
                same = [out[j] for j, n in enumerate(self.dof_names)
                        if self._unit(n) == self._unit(name) and np.isfinite(out[j]) and out[j] > 0]
                out[i] = max(same) if same else 1.0
        return out

    def linear_amplitude(self, omega_bar: NDArray | None = None) -> NDArray[np.float64]:
        """Per coordinate, the largest amplitude of the engaged linear steady response to the excitation's
        harmonics over ``omega_bar`` (default 11 frequencies in [0.5, 1.5]), in the coordinate's unit.

        Parameters
        ----------
        omega_bar : array_like, optional
            The frequencies.

        Returns
        -------
        ndarray, shape (ndof,)
            Zero where the excitation does not move the coordinate.
        """
        w_bar = np.linspace(0.5, 1.5, 11) if omega_bar is None else np.asarray(omega_bar, dtype=float)
        K = self.linear_stiffness(True)
        out = np.zeros(self.ndof)
        for wb in w_bar:
            for k, F in self.excitation.harmonics.items():
                w = k * wb * self.omega_ref
                A = K - w * w * self.M + 1j * w * self.C
                try:
                    X = np.linalg.solve(A, F)
                except np.linalg.LinAlgError:
                    X = np.linalg.lstsq(A, F, rcond=None)[0]
                out = np.maximum(out, np.abs(X))
        return out

    def engaged_stiffness(self, sides: Mapping[str, int] | None = None) -> tuple[NDArray, NDArray]:
        """K with the elements in contact, and the constant force that contact adds.

        ``sides`` maps an element name to +1 or -1 (in contact on that side) or
        0 (free); an element it leaves out (every element, by default) is
        *engaged*: a backlash or clearance on its +1 side (both sides give the
        same stiffness), a one-sided contact on the side where it acts (its
        ``side``, +1 or -1). Returns ``(K, f)`` with ``K y - f`` the linear
        spring force of the contacts.
        """
        K, f = self.K.copy(), np.zeros(self.ndof)
        for e in self.elements:
            own = e.law.side if isinstance(e.law, OneSidedContact) else 1
            s = own if sides is None else int(sides.get(e.name, own))
            h = e.law.half_gap if e.law.half_gap is not None else getattr(e.law, "gap", None)
            if h is None or s == 0:
                continue
            if isinstance(e.law, OneSidedContact) and s != e.law.side:
                continue
            K += e.stiffness * np.outer(e.direction, e.direction)
            f += e.stiffness * s * h * e.direction
        return K, f

    @property
    def x_ref(self) -> NDArray[np.float64]:
        """The static state under the mean load, every gap element on the side the load presses it
        to (an active-set solution; the linearised guess of the harmonic balance starts from it)."""
        gaps = [e for e in self.elements if e.law.half_gap is not None or isinstance(e.law, OneSidedContact)]
        sides = {e.name: (e.law.side if isinstance(e.law, OneSidedContact) else 1) for e in gaps}
        y = np.zeros(self.ndof)
        for _ in range(4 * len(gaps) + 2):
            K, f = self.engaged_stiffness(sides)
            try:
                y = np.linalg.solve(K, self.excitation.mean + f)
            except np.linalg.LinAlgError:
                y = np.linalg.lstsq(K, self.excitation.mean + f, rcond=None)[0]
            changed = False
            for e in gaps:
                w, s = float(e.direction @ y), sides[e.name]
                h = e.law.half_gap if e.law.half_gap is not None else e.law.gap
                want = s
                if s != 0 and s * w < h:          # pulled out of contact: the other flank, or free
                    want = 0 if isinstance(e.law, OneSidedContact) else (-s if abs(w) > h else 0)
                elif s == 0 and abs(w) > h:
                    want = 1 if w > 0 else -1
                    if isinstance(e.law, OneSidedContact) and want != e.law.side:
                        want = 0
                if want != s:
                    sides[e.name], changed = want, True
            if not changed:
                return y
        return y

    def linear_stiffness(self, engaged: bool = True) -> NDArray[np.float64]:
        """K with every gap element's stiffness acting (``engaged``: each backlash and clearance in
        contact, each one-sided contact on the side where it acts; :meth:`engaged_stiffness`) or none."""
        return self.engaged_stiffness()[0] if engaged else self.K.copy()

    def undamped_modes(self, engaged: bool = True) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The undamped modes of the reduced system: squared angular frequencies [1/s^2], ascending, and the
        mode shapes (columns) of ``K phi = w^2 M phi`` (see :meth:`linear_stiffness`). A rigid-body mode's
        eigenvalue, round-off of about 1e-16 of the largest whose sign and size depend on the CPU, is set
        to 0 exactly: every eigenvalue within :data:`RIGID_MODE_TOL` of the largest, or negative."""
        w2, V = sla.eigh(self.linear_stiffness(engaged), self.M)
        w2 = np.where(w2 <= RIGID_MODE_TOL * float(np.max(np.abs(w2))), 0.0, w2)
        return w2, V

    def natural_frequencies(self, engaged: bool = True) -> NDArray[np.float64]:
        """Undamped natural frequencies of the reduced system [Hz], ascending (see
        :meth:`linear_stiffness`); a rigid-body mode's is 0 (:meth:`undamped_modes`)."""
        return np.sqrt(self.undamped_modes(engaged)[0]) / (2.0 * np.pi)
