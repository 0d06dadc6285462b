"""The drawings of :mod:`driveline.studies.cusps`: none (its tables join the Table 4 chapter as tables)."""

from __future__ import annotations

__all__: list[str] = []
