"""The drawings of :mod:`driveline.studies.cusps`: none yet (its table joins the Table 4 chapter)."""

from __future__ import annotations

__all__: list[str] = []
