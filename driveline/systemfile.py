"""Systems from TOML files: a driveline described by its components, with units in the key names.

The format (the book's chapter "Your own driveline" shows whole files;
``data/paper/driveline.toml`` is the paper's)::

    [system]
    name = "my driveline"
    reference_frequency_Hz = 47.6       # omega = omega_bar * 2 pi f_ref
    firing_per_rev = 2                  # optional: excitation periods per engine revolution
    coordinates = ["clutch", "mesh"]    # optional: every reduced coordinate, in order

    [[inertia]]                         # one per coordinate
    name = "flywheel"
    inertia_kg_m2 = 0.138               # or mass_kg = ... (a translational coordinate)

    [[shaft]]                           # stiffness and damping on x_a - x_b
    name = "clutch"
    between = ["flywheel", "input"]     # ["input", "ground"]: to ground
    stiffness_N_m_per_rad = 920.0       # stiffness_N_per_m between masses
    damping_N_m_s_per_rad = 0.31        # optional, default 0

    [[mesh]]                            # a gear pair, rho = R_a x_a + R_b x_b [m]
    name = "mesh"
    gears = ["input", "idler"]
    base_radii_m = [0.0459, 0.0356]
    stiffness_N_per_m = 2.7e8
    damping_N_s_per_m = 1026.0          # optional
    backlash_m = 1e-4
    model = "III"                       # "exact", "I", "II" or "III"
    eps2_m = 1e-8                       # Model III (with n); sigma_per_m for Models I, II
    n = 20
    force_name = "F_gu"                 # optional

    [[contact]]                         # a spring past a gap, one side only
    name = "stop"
    between = ["idler", "ground"]
    gap_rad = 0.02                      # gap_m on a translational coordinate
    side = 1                            # +1: acts when x_a - x_b > gap; -1: when < -gap
    stiffness_N_m_per_rad = 5e4

    [[clearance]]                       # a symmetric clearance (a backlash law)
    name = "spline"
    between = ["input", "hub"]
    backlash_rad = 0.004
    stiffness_N_m_per_rad = 1e5
    damping_N_m_s_per_rad = 2.0         # optional, default 0: acts always, in contact or not
    model = "exact"

    [[drag]]                            # a constant torque resisting the positive sense
    at = "input"
    torque_N_m = 1.2                    # force_N on a mass

    [[load]]                            # the excitation on one coordinate
    at = "flywheel"
    mean_N_m = 168.9
    [[load.order]]
    order = 1                           # a multiple of the excitation frequency
    amplitude_N_m = 251.5
    phase_rad = -1.93

Every mistake (a missing or unknown key, a value out of range, a name that
refers to nothing, a backlash smaller than its smoothing, a mesh between an
inertia and itself) raises :class:`SystemFileError` naming the file, the
table, the key, the value and what is valid. So do the physical checks made
at load: a shaft of zero stiffness, an inertia no component connects, a
motion no stiffness holds, a mean load that pushes a motion held only by a
contact it opens. A file that describes two separate chains (which do not
act on each other) loads with a :class:`SystemFileWarning`: a user may mean
it, but more often a shaft is missing. A free rigid-body motion (a chain
held to no ground) is normal for a driveline and is removed on purpose.

So, too, do the values that the assembled system cannot take (the checks of
:class:`~driveline.assembly.AssembledSystem`, which the error
reports at the key the value was read from, with the range valid beside the
file's other values): inertias (masses) more than a factor 1e12 apart (the
condition number of the mass matrix), a stiffness whose frequency on the
inertias it moves is more than a factor 1e6 from the other components', a
reference frequency more than a factor 1e6 from the natural frequencies, a
damping rate more than 1e6 times the highest of them, base radii beyond
1e-6 to 1e6 (or a gear ratio beyond 1e4), and any value that puts an entry
of the matrices, a load or a gap beyond 1e-100 to 1e100 (where products
overflow). These are about conditioning and overflow, not units: the same
system in g, mm and ms loads as in kg, m and s (only the radii's range is
in the file's unit of length). ``coordinates``, when given, names one
component per degree of freedom. A byte-order mark at the start of the
file is ignored.
"""

from __future__ import annotations

import difflib
import math
import tomllib
import warnings
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from .assembly import AssembledSystem, Assembly, Clearance, Contact, Drag, Inertia, Load, Mesh, Shaft, _PartError
from .smoothing import BACKLASH_MODELS, ExactBacklash, ModelIII, OneSidedContact, SmoothingModel

__all__ = ["SystemFileError", "SystemFileWarning", "load_assembly", "load_system", "MODELS", "matrix_differences",
           "stats_table", "EXAMPLE_MISTAKES", "try_mistakes"]

#: the backlash models a file may name
MODELS = BACKLASH_MODELS


class SystemFileError(ValueError):
    """A system file that cannot describe a system; the message names file, table, key and value."""


class SystemFileWarning(UserWarning):
    """A system file that loads but may not say what its author meant (e.g. two separate chains)."""


class _Table:
    """One table of the file, read key by key; unknown keys are an error."""

    def __init__(self, file: str, where: str, data: Any) -> None:
        self.file, self.where = file, where
        if not isinstance(data, dict):
            self.fail(None, "a table of keys", data)
        self.data, self.used = data, set()

    def fail(self, key: str | None, what: str, value: Any, hint: str = "") -> NoReturn:
        at = f"{self.where}, key {key!r}" if key else self.where
        raise SystemFileError(f"{self.file}: {at} must be {what}, got {value!r}" + (f"; {hint}" if hint else ""))

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, required: bool = True, default: Any = None) -> Any:
        if key not in self.data:
            if required:
                stem = key.split("_")[0] + "_"
                like = [k for k in self.data if k.startswith(stem) and k != key]
                close = difflib.get_close_matches(key, [k for k in self.data if k not in self.used], n=1)
                hint = (f"found {like[0]!r}: the unit in a key's name must be the coordinate's "
                        "(rad and N m for an inertia, m and N for a mass; a mesh is in m and N)") if like else (
                        f"found {close[0]!r}: a misspelling?" if close else "")
                self.fail(key, "given", "nothing (the key is missing)", hint)
            return default
        self.used.add(key)
        return self.data[key]

    def number(self, key: str, required: bool = True, default: float | None = None,
               positive: bool = False, nonnegative: bool = False) -> float:
        v = self.raw(key, required, default)
        if v is None:
            return v
        if not _finite(v):
            self.fail(key, "a finite number", v)
        if positive and not v > 0:
            self.fail(key, "> 0", v)
        if nonnegative and not v >= 0:
            self.fail(key, ">= 0", v)
        return float(v)

    def text(self, key: str, required: bool = True, default: str | None = None) -> str:
        v = self.raw(key, required, default)
        if v is not None and not isinstance(v, str):
            self.fail(key, "a string", v)
        return v

    def names(self, key: str, count: int) -> list[str]:
        v = self.raw(key)
        if not isinstance(v, list) or len(v) != count or not all(isinstance(x, str) for x in v):
            self.fail(key, f"a list of {count} names", v)
        return v

    def one_of(self, keys: dict[str, Any]) -> tuple[str, Any]:
        """Exactly one of ``keys`` (key -> what it means) is present; returns (key, value)."""
        present = [k for k in keys if k in self.data]
        if len(present) != 1:
            self.fail(" or ".join(keys), "given (exactly one of them)",
                      "none" if not present else f"{len(present)} of them ({', '.join(present)})")
        return present[0], self.number(present[0])

    def done(self, allowed_extra: tuple[str, ...] = ()) -> None:
        extra = set(self.data) - self.used - set(allowed_extra)
        if extra:
            k = sorted(extra)[0]
            valid = sorted(self.used | set(allowed_extra))
            self.fail(k, "a known key (" + ", ".join(valid) + ")", self.data[k],
                      "check the spelling and the unit in the key's name")


def _finite(v: Any) -> bool:
    """A finite real number of the file (a bool is not a number; an integer too large for a float is not finite)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _tables(file: str, doc: dict, key: str) -> list[_Table]:
    items = doc.get(key, [])
    if not isinstance(items, list):
        raise SystemFileError(f"{file}: {key!r} must be an array of tables ([[{key}]]), got {items!r}")
    out = []
    for i, it in enumerate(items):
        name = it.get("name") if isinstance(it, dict) else None
        out.append(_Table(file, f"[[{key}]] {i + 1}" + (f" ({name!r})" if name else ""), it))
    return out


def _law(t: _Table, suffix: str) -> SmoothingModel:
    """A backlash model from ``backlash_<u>``, ``model`` and its parameters (``<u>`` the unit)."""
    b = t.number(f"backlash_{suffix}", positive=True)
    model = t.text("model")
    if model not in tuple(MODELS):
        t.fail("model", "one of " + ", ".join(f'"{m}"' for m in MODELS), model)
    params = {"I": (f"sigma_per_{suffix}",), "II": (f"sigma_per_{suffix}",),
              "III": (f"eps2_{suffix}", "n"), "exact": ()}[model]
    every = {f"sigma_per_{suffix}", f"eps2_{suffix}", "n", f"sigma_switch_per_{suffix}"}
    for k in every - set(params) - ({f"sigma_switch_per_{suffix}"} if model == "III" else set()):
        if t.has(k):
            t.fail(k, f"left out for model {model!r} (its parameters: {', '.join(params) or 'none'})",
                   t.data[k])
    if model == "exact":
        return _checked(t, ExactBacklash, b)
    if model in ("I", "II"):
        sigma = t.number(f"sigma_per_{suffix}", positive=True)
        if 2.0 / sigma >= 0.5 * b:
            t.fail(f"backlash_{suffix}", f"larger than its smoothing: > 4 / sigma = {4 / sigma:g} (the tanh or "
                   "arctan switch must be narrow beside the clearance)", b)
        return _checked(t, MODELS[model], b, sigma)
    eps2 = t.number(f"eps2_{suffix}", positive=True)
    n = t.raw("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 2 or n % 2:
        t.fail("n", "an even integer >= 2 (Model III's order)", n)
    if not eps2 < ModelIII.eps2_limit(b, n):
        t.fail(f"backlash_{suffix}", f"larger than its smoothing: > 2 (n - 1) eps2 = {2 * (n - 1) * eps2:g} "
               "(so that Model III's polynomial starts inside the clearance, B1 > 0)", b)
    sw = t.number(f"sigma_switch_per_{suffix}", required=False, positive=True)
    return _checked(t, ModelIII, b, eps2, n, sw)


def _between(t: _Table, inertias: dict[str, Inertia]) -> tuple[str, str | None]:
    a, b = t.names("between", 2)
    for x in (a, b):
        if x != "ground" and x not in inertias:
            t.fail("between", "names of inertias (" + ", ".join(inertias) + ') or "ground"', x)
    if a == "ground":
        t.fail("between", 'an inertia first ("ground" may only be second)', [a, b])
    if a == b:
        t.fail("between", "two different inertias (a component between an inertia and itself "
               "deflects nothing)", [a, b])
    return a, (None if b == "ground" else b)


def _units(inertia: Inertia) -> dict[str, str]:
    if inertia.translational:
        return {"x": "m", "stiffness": "stiffness_N_per_m", "damping": "damping_N_s_per_m", "force": "force_N",
                "mean": "mean_N", "amplitude": "amplitude_N"}
    return {"x": "rad", "stiffness": "stiffness_N_m_per_rad", "damping": "damping_N_m_s_per_rad",
            "force": "torque_N_m", "mean": "mean_N_m", "amplitude": "amplitude_N_m"}


def _checked(t: _Table, fn, *args):
    """Build a component; a ValueError of its own checks is reported at the table."""
    try:
        return fn(*args)
    except ValueError as exc:
        raise SystemFileError(f"{t.file}: {t.where}: {exc}") from None


def load_assembly(path: str | Path) -> Assembly:
    """Read a system file (TOML, format in the module docstring) into an :class:`~driveline.assembly.Assembly`.

    Parameters
    ----------
    path : str or Path
        The file (default the repository's).

    Returns
    -------
    Assembly
        The assembly the file describes.

    Raises
    ------
    SystemFileError
        Naming the file, the table, the key, the value and what is valid.
    FileNotFoundError
        When the file does not exist.
    """
    path = Path(path)
    file = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{file}: no such system file" + (" (it is a folder)" if path.is_dir() else ""))
    try:
        text = path.read_bytes().decode("utf-8")
        text = text.removeprefix("\ufeff")      # a byte-order mark (editors on Windows write one): not TOML
    except OSError as exc:
        raise SystemFileError(f"{file}: cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SystemFileError(f"{file}: must be UTF-8 text (a TOML file), got a byte {exc.object[exc.start]:#04x} "
                              f"at offset {exc.start}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SystemFileError(f"{file}: not valid TOML: {exc}") from None
    top = _Table(file, "the file", doc)
    for k in doc:
        if k not in ("system", "inertia", "shaft", "mesh", "contact", "clearance", "drag", "load"):
            top.fail(k, "one of the tables system, inertia, shaft, mesh, contact, clearance, drag, load",
                     "a table or key of that name")
    sysT = _Table(file, "[system]", doc.get("system", {}))
    name = sysT.text("name", required=False, default=path.stem)
    f_ref = sysT.number("reference_frequency_Hz", positive=True)
    firing = sysT.number("firing_per_rev", required=False, positive=True)
    coords = sysT.raw("coordinates", required=False)
    if coords is not None and (not isinstance(coords, list) or not all(isinstance(c, str) for c in coords)):
        sysT.fail("coordinates", "a list of component names", coords)
    if coords is not None and len(set(coords)) != len(coords):
        sysT.fail("coordinates", "distinct names (each component's deflection once)", coords)
    sysT.done()

    inertias: dict[str, Inertia] = {}
    inertia_tables: dict[str, _Table] = {}
    # where each value of the assembly was read: (kind, name or index) -> field -> (table, key)
    keys: _Keys = {("assembly", None): {"reference_frequency": (sysT, "reference_frequency_Hz"),
                                        "coordinates": (sysT, "coordinates")}}
    components: dict[str, str] = {}            # name -> the table that gave it

    def component_name(t: _Table) -> str:
        nm = t.text("name")
        if nm in inertias or nm == "ground":
            t.fail("name", "different from every inertia's and from \"ground\" (a component and an inertia "
                   "named alike would make 'between' and 'coordinates' ambiguous)", nm)
        if nm in components:
            t.fail("name", f"unique among shafts, meshes, contacts and clearances (also the name of {components[nm]})",
                   nm)
        components[nm] = t.where
        return nm

    for t in _tables(file, doc, "inertia"):
        nm = t.text("name")
        if nm in inertias or nm == "ground":
            t.fail("name", 'unique and not "ground"', nm)
        key, value = t.one_of({"inertia_kg_m2": "a rotating inertia", "mass_kg": "a mass"})
        if not value > 0:
            t.fail(key, "> 0", value)
        inertias[nm] = _checked(t, Inertia, nm, value, key == "mass_kg")
        inertia_tables[nm] = t
        keys["inertia", nm] = {"value": (t, key)}
        t.done()
    if not inertias:
        raise SystemFileError(f"{file}: [[inertia]] must be given at least once, got none")

    shafts = []
    for t in _tables(file, doc, "shaft"):
        nm = component_name(t)
        a, b = _between(t, inertias)
        u = _units(inertias[a])
        if b is not None and inertias[a].translational != inertias[b].translational:
            t.fail("between", "two coordinates of one kind (two inertias or two masses)", [a, b])
        k = t.raw(u["stiffness"], required=False)
        if k is not None and not isinstance(k, bool) and isinstance(k, (int, float)) and k == 0:
            t.fail(u["stiffness"], "> 0", k, "a shaft without stiffness holds nothing: leave the shaft out, "
                   "or give its stiffness")
        k = t.number(u["stiffness"], positive=True)
        c = t.number(u["damping"], required=False, default=0.0, nonnegative=True)
        shafts.append(_checked(t, Shaft, nm, (a, b), k, c))
        keys["shaft", nm] = {"stiffness": (t, u["stiffness"]), "damping": (t, u["damping"])}
        t.done()

    meshes = []
    for t in _tables(file, doc, "mesh"):
        nm = component_name(t)
        g = t.names("gears", 2)
        for x in g:
            if x not in inertias:
                t.fail("gears", "names of inertias (" + ", ".join(inertias) + ")", x)
            if inertias[x].translational:
                t.fail("gears", "rotating inertias (inertia_kg_m2)", x)
        if g[0] == g[1]:
            t.fail("gears", "two different inertias (a gear cannot mesh with itself)", g)
        radii = t.raw("base_radii_m")
        if (not isinstance(radii, list) or len(radii) != 2
                or not all(isinstance(r, (int, float)) and not isinstance(r, bool) for r in radii)):
            t.fail("base_radii_m", "a list of two numbers", radii)
        if not all(_finite(r) and r > 0 for r in radii):
            t.fail("base_radii_m", "two base radii > 0", radii)
        k = t.number("stiffness_N_per_m", positive=True)
        c = t.number("damping_N_s_per_m", required=False, default=0.0, nonnegative=True)
        law = _law(t, "m")
        fn = t.text("force_name", required=False)
        meshes.append(_checked(t, Mesh, nm, tuple(g), tuple(float(r) for r in radii), k, law, c, fn))
        keys["mesh", nm] = {"stiffness": (t, "stiffness_N_per_m"), "damping": (t, "damping_N_s_per_m"),
                            "backlash": (t, "backlash_m"), "base radii": (t, "base_radii_m")}
        t.done()

    contacts = []
    for t in _tables(file, doc, "contact"):
        nm = component_name(t)
        a, b = _between(t, inertias)
        u = _units(inertias[a])
        gap = t.number(f"gap_{u['x']}", nonnegative=True)
        side = t.raw("side", required=False, default=1)
        if isinstance(side, bool) or not isinstance(side, (int, float)) or side not in (1, -1):
            t.fail("side", "+1 or -1 (the sense in which the deflection closes the gap)", side)
        k = t.number(u["stiffness"], positive=True)
        fn = t.text("force_name", required=False)
        contacts.append(_checked(t, Contact, nm, (a, b), k, OneSidedContact(gap, int(side)), fn))
        keys["contact", nm] = {"stiffness": (t, u["stiffness"]), "gap": (t, f"gap_{u['x']}")}
        t.done()

    clearances = []
    for t in _tables(file, doc, "clearance"):
        nm = component_name(t)
        a, b = _between(t, inertias)
        u = _units(inertias[a])
        k = t.number(u["stiffness"], positive=True)
        law = _law(t, u["x"])
        fn = t.text("force_name", required=False)
        c = t.number(u["damping"], required=False, default=0.0, nonnegative=True)
        clearances.append(_checked(t, Clearance, nm, (a, b), k, law, fn, c))
        keys["clearance", nm] = {"stiffness": (t, u["stiffness"]), "backlash": (t, f"backlash_{u['x']}"),
                                 "damping": (t, u["damping"])}
        t.done()

    drags = []
    for t in _tables(file, doc, "drag"):
        at = t.text("at")
        if at not in inertias:
            t.fail("at", "the name of an inertia (" + ", ".join(inertias) + ")", at)
        drags.append(_checked(t, Drag, at, t.number(_units(inertias[at])["force"])))
        keys["drag", len(drags) - 1] = {"torque": (t, _units(inertias[at])["force"])}
        t.done()

    loads = []
    for t in _tables(file, doc, "load"):
        at = t.text("at")
        if at not in inertias:
            t.fail("at", "the name of an inertia (" + ", ".join(inertias) + ")", at)
        u = _units(inertias[at])
        mean = t.number(u["mean"], required=False, default=0.0)
        orders: dict[int, complex] = {}
        keys["load", len(loads)] = {"mean": (t, u["mean"])}
        raw = t.raw("order", required=False, default=[])
        if not isinstance(raw, list):
            t.fail("order", "an array of tables ([[load.order]])", raw)
        for j, o in enumerate(raw):
            ot = _Table(file, f"{t.where}, [[load.order]] {j + 1}", o)
            k = ot.raw("order")
            if isinstance(k, bool) or not isinstance(k, int) or k < 1:
                ot.fail("order", "an integer >= 1 (a multiple of the excitation frequency)", k)
            if k in orders:
                ot.fail("order", "given once per load", k)
            amp = ot.number(u["amplitude"], nonnegative=True)
            ph = ot.number("phase_rad", required=False, default=0.0)
            orders[k] = amp * np.exp(1j * ph)
            keys["load", len(loads)][f"order {k} amplitude"] = (ot, u["amplitude"])
            ot.done()
        loads.append(_checked(t, Load, at, mean, orders))
        t.done()

    names = {c.name for c in (*shafts, *meshes, *contacts, *clearances)}
    if coords is not None:
        for c in coords:
            if c not in names:
                sysT.fail("coordinates", "names of shafts, meshes, contacts or clearances ("
                          + ", ".join(sorted(names)) + ")", c)
    if not names:
        raise SystemFileError(f"{file}: [[shaft]], [[mesh]], [[contact]] or [[clearance]] must be given at least "
                              "once (the components that deflect), got none")
    try:
        a = Assembly(name=name, inertias=tuple(inertias.values()), reference_frequency=f_ref,
                     shafts=tuple(shafts), meshes=tuple(meshes), contacts=tuple(contacts),
                     clearances=tuple(clearances), drags=tuple(drags), loads=tuple(loads),
                     coordinates=tuple(coords) if coords is not None else None,
                     firing_per_rev=firing, source=file)
    except ValueError as exc:
        raise SystemFileError(f"{file}: {exc}") from None
    # physical checks: the reduction of the whole (errors), then how the parts hang together
    for nm in a.unconnected():
        inertia_tables[nm].fail("name", "the name of an inertia that a shaft, mesh, contact or clearance "
                                "connects (a load or a drag does not connect it)", nm,
                                "connect it, or leave it out")
    _built(a, file, keys)
    chains = a.chains()
    if len(chains) > 1:
        warnings.warn(SystemFileWarning(
            f"{file}: the system is {len(chains)} separate chains (" + "; ".join(", ".join(c) for c in chains)
            + "), which do not act on each other: is a shaft or a mesh missing?"), stacklevel=2)
    return a


#: where the values of an assembly were read: (kind, name or index) -> field -> (table, key)
_Keys = dict[tuple[str, str | int | None], dict[str, tuple[_Table, str]]]


def _built(a: Assembly, file: str, keys: _Keys | None = None) -> AssembledSystem:
    """``a.build()``, its errors (the physical checks of the reduction, the values' ranges) naming the file,
    and for a value out of range the table and the key it was read from (``keys``).

    Parameters
    ----------
    a : Assembly
        The assembly read from the file.
    file : str
        The file, for the messages.
    keys : dict, optional
        Where each value was read (see :data:`_Keys`); without it an error names the part and its field.

    Returns
    -------
    AssembledSystem
        The assembly, built.

    Raises
    ------
    SystemFileError
        Naming the file (and the table and the key of a value out of range).
    """
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            return a.build()
    except _PartError as exc:
        part = exc
    except (ValueError, ArithmeticError) as exc:
        raise SystemFileError(f"{file}: {exc}") from None
    at = (keys or {}).get((part.kind, part.index if part.index is not None else part.name), {}).get(part.field)
    if at is None:
        raise SystemFileError(f"{file}: {part}")
    table, key = at
    table.fail(key, part.requirement, part.value, part.hint)


def load_system(path: str | Path) -> AssembledSystem:
    """The system of a file (:func:`load_assembly`, then :meth:`Assembly.build() <driveline.assembly.Assembly.build>`).

    Parameters
    ----------
    path : str or Path
        The file (default the repository's).

    Returns
    -------
    AssembledSystem
        The file's system, built (rigid-body modes removed).
    """
    return _built(load_assembly(path), str(path))


def matrix_differences(system: Any, reference: Any) -> Any:
    """The largest relative difference of M, C and K between two systems (the system file's check).

    Parameters
    ----------
    system, reference : MechanicalSystem
        Two systems with the same coordinates.

    Returns
    -------
    DataFrame
        ``matrix``, ``largest relative difference`` (the largest difference of the two over the largest
        entry of the reference).
    """
    import pandas as pd

    return pd.DataFrame([{"matrix": k, "largest relative difference":
                          float(np.abs(getattr(system, k) - getattr(reference, k)).max()
                                / np.abs(getattr(reference, k)).max())} for k in ("M", "C", "K")])


def stats_table(solution: Any, system: Any) -> Any:
    """A solution's statistics (``solution.stats()``) with the unit of each output of the system.

    Parameters
    ----------
    solution : result of a solver
        Any result with ``stats()``.
    system : MechanicalSystem
        Its system (for the outputs' units).

    Returns
    -------
    DataFrame
        ``quantity``, ``unit``, ``value`` (the regime, a word, left out).
    """
    import pandas as pd

    units = {o.stem or o.name: o.unit for o in system.outputs}
    st = {k: v for k, v in solution.stats().items() if k != "regime"}
    return pd.DataFrame([{"quantity": k, "unit": units.get(k.rsplit("_", 1)[0], ""), "value": v}
                         for k, v in st.items()])


#: mistakes the system-file chapter makes in the paper's file: (what, text replaced, by, count)
EXAMPLE_MISTAKES: tuple[tuple[str, str, str, int], ...] = (
    ("backlash narrower than Model III's smoothing", "eps2_m = 1e-08", "eps2_m = 1e-05", -1),
    ("a gear meshing with itself", 'gears = ["input", "unloaded"]', 'gears = ["input", "input"]', -1),
    ("a shaft between a mass and an inertia", "inertia_kg_m2 = 0.138", "mass_kg = 0.138", 1),
    ("a negative inertia", "inertia_kg_m2 = 0.0808", "inertia_kg_m2 = -0.0808", -1),
    ("a misspelt key", "stiffness_N_per_m", "stifness_N_per_m", -1),
)


def try_mistakes(path: str | Path, mistakes: tuple[tuple[str, str, str, int], ...] = EXAMPLE_MISTAKES
                 ) -> list[tuple[str, str]]:
    """Load a system file with each mistake made in it (in a temporary copy): what the loader says.

    Parameters
    ----------
    path : path
        A system file.
    mistakes : tuple of (what, old, new, count)
        Each a text replacement (``str.replace(old, new, count)``).

    Returns
    -------
    list of (str, str)
        ``(what, message)``: the message of the :class:`SystemFileError` (the temporary folder left out
        of it), or ``"accepted"``.
    """
    import tempfile

    text = Path(path).read_text()
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / Path(path).name
        for what, old, new, count in mistakes:
            if old not in text:
                raise ValueError(f"mistakes: {what!r} replaces {old!r}, which {path} does not contain")
            f.write_text(text.replace(old, new, count))
            try:
                load_system(f)
                out.append((what, "accepted"))
            except SystemFileError as exc:
                out.append((what, str(exc).replace(tmp + "/", "")))
    return out
