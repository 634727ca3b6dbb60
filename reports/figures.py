"""Figures the report draws itself (the simulation's Figures 5-8 come from ``slidecert.sim``).

Vector PDF through matplotlib's Agg-free PDF backend, fonts embedded (Type 42 avoided:
``pdf.fonttype = 42`` keeps text searchable), axes labelled with units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["search_figures"]


def search_figures(result: Any, outdir: Path) -> dict[str, Path]:
    """The μ0 frontier of the design search (drawn once the search result is known)."""
    return {}
