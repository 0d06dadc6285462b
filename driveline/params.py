"""Parameters of the driveline: Tables 1-2, the excitation, the mesh and damping.

All values are stored in SI units (kg m^2, N m/rad, m, N m, N/m, rad, Hz for
``f_N``). :meth:`DrivelineParams.paper` reads ``data/paper/parameters.toml``,
where every value keeps the paper's own unit and its source.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from . import _validate as _v
from .paths import paper_data_path
from .smoothing import ModelIII

__all__ = ["DrivelineParams", "UNIT_TO_SI", "load_paper_table"]

#: Factors that convert the units used in ``parameters.toml`` to SI.
UNIT_TO_SI: dict[str, float] = {
    "kg m^2": 1.0,
    "N m/rad": 1.0,
    "N m": 1.0,
    "N/m": 1.0,
    "mm": 1e-3,
    "m": 1.0,
    "rad": 1.0,
    "Hz": 1.0,
    "1/m": 1.0,
    "-": 1.0,
}

_SI_UNIT: dict[str, str] = {"mm": "m"}

# field name -> (lower bound, strict?) ; None means any finite value
_POSITIVE = (
    "I_f", "I_ie", "I_ou", "I_ve", "k_f", "k_ve", "R_iu", "R_ou", "k_g", "b",
    "f_N", "sigma_g", "eps2",
)
_NON_NEGATIVE = ("T_p1", "zeta", "zeta_g", "c_f", "c_ve", "c_g")


def load_paper_table(path: str | Path | None = None) -> pd.DataFrame:
    """Return ``parameters.toml`` as a table: paper value and unit, SI value, source.

    Parameters
    ----------
    path : str or Path, optional
        The TOML file; default ``data/paper/parameters.toml`` of this repository.

    Returns
    -------
    pandas.DataFrame
        Index: parameter name. Columns: ``value`` and ``unit`` (as in the
        paper), ``si_value`` and ``si_unit``, ``source``, ``description``,
        ``reading`` (our interpretation where the paper is not explicit, else
        empty).
    """
    path = Path(path) if path is not None else paper_data_path("parameters.toml")
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    rows = []
    for name, entry in raw.items():
        unit = entry["unit"]
        if unit not in UNIT_TO_SI:
            raise ValueError(
                f"{path}: parameter {name!r} has unit {unit!r}; "
                f"known units are {sorted(UNIT_TO_SI)}"
            )
        rows.append(
            {
                "name": name,
                "value": entry["value"],
                "unit": unit,
                "si_value": entry["value"] * UNIT_TO_SI[unit],
                "si_unit": _SI_UNIT.get(unit, unit),
                "source": entry.get("source", ""),
                "description": entry.get("description", ""),
                "reading": entry.get("reading", ""),
            }
        )
    return pd.DataFrame(rows).set_index("name")


@dataclass(frozen=True)
class DrivelineParams:
    """Physical parameters of the 4-DOF driveline, in SI units.

    Construct the paper's set with :meth:`paper`; derive variants with
    :meth:`replace`. Every value is validated on construction: a non-finite
    value, a non-positive inertia, stiffness, radius, backlash, frequency or
    smoothing parameter, or a negative amplitude or damping raises
    ``ValueError`` naming the field, the value and the valid range.

    Attributes
    ----------
    I_f, I_ie, I_ou, I_ve : float
        Inertias of flywheel, input shaft, unloaded gear, vehicle [kg m^2].
    k_f, k_ve : float
        Clutch-damper and drive-shaft stiffness [N m/rad].
    R_iu, R_ou : float
        Radii of the unloaded gear pair, input and output side [m].
    T_Di, T_Du, T_Dve : float
        Drag torques on input shaft, unloaded gear, vehicle [N m].
    T_m, T_p1, phi_p1 : float
        Mean engine torque [N m], first-harmonic amplitude [N m], phase [rad].
    k_g : float
        Gear mesh stiffness [N/m].
    b : float
        Total backlash [m].
    f_N : float
        Normalising natural frequency [Hz]; ``omega = omega_bar * 2 pi f_N``.
    sigma_g : float
        Steepness of the tanh/arctan switches [1/m].
    eps2 : float
        Model III smoothing distance beyond b/2 [m].
    n : int
        Model III polynomial order (even, >= 2).
    zeta : float
        Damping ratio behind the stiffness-proportional ``c_f`` and ``c_ve`` [-].
    zeta_g : float
        Mesh damping ratio behind ``c_g`` [-].
    c_f, c_ve, c_g : float or None
        Explicit damping coefficients [N m s/rad, N m s/rad, N s/m]; ``None``
        (default) derives them from ``zeta`` and ``zeta_g`` (see the
        properties :attr:`cf`, :attr:`cve`, :attr:`cg`).
    """

    I_f: float
    I_ie: float
    I_ou: float
    I_ve: float
    k_f: float
    k_ve: float
    R_iu: float
    R_ou: float
    T_Di: float
    T_Du: float
    T_Dve: float
    T_m: float
    T_p1: float
    phi_p1: float
    k_g: float
    b: float
    f_N: float = 47.6
    sigma_g: float = 1e10
    eps2: float = 1e-8
    n: int = 20
    zeta: float = 0.05
    zeta_g: float = 0.05
    c_f: float | None = None
    c_ve: float | None = None
    c_g: float | None = None
    # kept out of the comparison: where the set was read from
    source: str = field(default="", compare=False, repr=False)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name == "source":
                continue
            v = getattr(self, f.name)
            if v is None:
                continue
            if f.name == "n":
                _v.integer("n", v, 2, even=True, hint="Model III's order (Eq. 8)")
            else:
                _v.real(f.name, v, positive=f.name in _POSITIVE, nonnegative=f.name in _NON_NEGATIVE)
        limit = ModelIII.eps2_limit(self.b, self.n)
        if not self.eps2 < limit:
            _v.fail("eps2", f"< b/(2(n-1)) = {limit:.3g} m for n = {self.n} (so that Model III's "
                    "B1 = b/2 - (n-1) eps2 > 0)", self.eps2, "pass a smaller eps2 or a smaller n")

    # -- construction -----------------------------------------------------
    @classmethod
    def paper(cls, path: str | Path | None = None, **overrides: float) -> "DrivelineParams":
        """The paper's parameter set (Tables 1-2 and our adopted readings).

        Parameters
        ----------
        path : str or Path, optional
            Parameter file; default ``data/paper/parameters.toml``.
        **overrides
            Fields to change, in SI units (for example ``eps2=5e-8``).
        """
        table = load_paper_table(path)
        names = {f.name for f in dataclasses.fields(cls)}
        kw = {k: float(v) for k, v in table["si_value"].items() if k in names}
        kw["n"] = int(kw["n"])
        unknown = set(overrides) - names
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {sorted(unknown)}; valid names are {sorted(names - {'source'})}"
            )
        kw.update(overrides)
        return cls(**kw, source=str(path or "data/paper/parameters.toml"))

    def replace(self, **changes: float) -> "DrivelineParams":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- the one place a smoothing model is built from the parameters ------------
    #: which parameter each model field comes from
    MODEL_FIELDS: ClassVar[dict[str, str]] = {"b": "b", "sigma": "sigma_g", "eps2": "eps2", "n": "n"}

    def smoothing_model(self, cls: type) -> Any:
        """The backlash model ``cls`` (ExactBacklash, ModelI, ModelII, ModelIII) with these parameters.

        Every required field of the model is taken from its parameter
        (``b``; ``sigma`` from ``sigma_g``; ``eps2``; ``n``); Model III's
        optional switch steepness is left at its default (the piecewise Eq. 8).

        Examples
        --------
        >>> p = DrivelineParams.paper()
        >>> p.smoothing_model(ModelI)            # doctest: +SKIP
        ModelI(b=0.0001, sigma=10000000000.0)
        """
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            _v.fail("cls", "a backlash model class such as dl.ModelIII", cls)
        kw = {}
        for f in dataclasses.fields(cls):
            if f.default is not dataclasses.MISSING:
                continue
            if f.name not in self.MODEL_FIELDS:
                _v.fail("cls", "a model whose fields are among " + ", ".join(self.MODEL_FIELDS), cls)
            kw[f.name] = getattr(self, self.MODEL_FIELDS[f.name])
        return cls(**kw)

    def model_conflicts(self, model: Any) -> list[str]:
        """The fields of ``model`` that contradict these parameters, as readable lines."""
        out = []
        for name, value in model.parameters().items():
            if value is None or name not in self.MODEL_FIELDS:
                continue
            pname = self.MODEL_FIELDS[name]
            ref = getattr(self, pname)
            if not np.isclose(float(value), float(ref), rtol=1e-12, atol=0.0):
                out.append(f"{type(model).__name__}.{name} = {value!r} differs from params.{pname} = {ref!r}")
        return out

    # -- derived quantities -------------------------------------------------
    @property
    def omega_N(self) -> float:
        """Normalising circular frequency ``2 pi f_N`` [rad/s]."""
        return 2.0 * math.pi * self.f_N

    def omega(self, omega_bar: float) -> float:
        """Excitation circular frequency ``omega_bar * omega_N`` [rad/s]."""
        return omega_bar * self.omega_N

    @property
    def m_eq(self) -> float:
        """Equivalent mass of the mesh coordinate rho_u [kg]."""
        return 1.0 / (self.R_iu**2 / self.I_ie + self.R_ou**2 / self.I_ou)

    @property
    def cf(self) -> float:
        """Clutch-damper damping [N m s/rad]: ``c_f`` or ``2 zeta k_f / omega_N``."""
        return self.c_f if self.c_f is not None else 2 * self.zeta * self.k_f / self.omega_N

    @property
    def cve(self) -> float:
        """Drive-shaft damping [N m s/rad]: ``c_ve`` or ``2 zeta k_ve / omega_N``."""
        return self.c_ve if self.c_ve is not None else 2 * self.zeta * self.k_ve / self.omega_N

    @property
    def cg(self) -> float:
        """Mesh damping [N s/m]: ``c_g`` or ``2 zeta_g sqrt(k_g m_eq)``."""
        return self.c_g if self.c_g is not None else 2 * self.zeta_g * math.sqrt(self.k_g * self.m_eq)

    def eq3_residual(self) -> float:
        """``T_m - (T_Di + T_Dve + T_Du R_iu/R_ou)`` [N m], the imbalance of Eq. (3)."""
        return self.T_m - (self.T_Di + self.T_Dve + self.T_Du * self.R_iu / self.R_ou)

    def to_frame(self) -> pd.DataFrame:
        """The parameter set as a table (name, SI value, SI unit)."""
        units = {
            "I_f": "kg m^2", "I_ie": "kg m^2", "I_ou": "kg m^2", "I_ve": "kg m^2",
            "k_f": "N m/rad", "k_ve": "N m/rad", "R_iu": "m", "R_ou": "m",
            "T_Di": "N m", "T_Du": "N m", "T_Dve": "N m", "T_m": "N m", "T_p1": "N m",
            "phi_p1": "rad", "k_g": "N/m", "b": "m", "f_N": "Hz", "sigma_g": "1/m",
            "eps2": "m", "n": "-", "zeta": "-", "zeta_g": "-",
        }
        rows = [{"name": k, "value": getattr(self, k), "unit": u} for k, u in units.items()]
        rows += [
            {"name": "c_f (used)", "value": self.cf, "unit": "N m s/rad"},
            {"name": "c_ve (used)", "value": self.cve, "unit": "N m s/rad"},
            {"name": "c_g (used)", "value": self.cg, "unit": "N s/m"},
            {"name": "Eq. (3) residual", "value": self.eq3_residual(), "unit": "N m"},
        ]
        return pd.DataFrame(rows).set_index("name")
