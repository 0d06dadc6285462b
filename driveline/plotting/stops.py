"""The drawings of the stop-mechanism tests (:mod:`driveline.studies.stops`): none yet.

The study's tables are read as tables; a chapter that draws them adds its
drawings here (the plotting package mirrors the studies package).
"""

from __future__ import annotations

__all__: list[str] = []
