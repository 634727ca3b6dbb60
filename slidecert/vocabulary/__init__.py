"""The shared vocabulary of slidecert: the laws, the verdicts, the statuses of results.

The bottom layer: plain Python, importing nothing of slidecert but :mod:`slidecert.errors`,
so every package above (``analysis``, ``sim``, ``proofs``, ``reports``, the CLI) names a
law or a verdict with the same type.  The paper's sympy symbols live in
:mod:`slidecert.vocabulary.symbols`, which this module does not import (sympy is heavy).

- :mod:`~slidecert.vocabulary.laws`: :class:`Law`, the control law, (24) or (28).
- :mod:`~slidecert.vocabulary.verdicts`: :class:`Verdict` of a design or plant set,
  :class:`ClaimVerdict` of a claim of the paper.
- :mod:`~slidecert.vocabulary.statuses`: the statuses inside frozen results.
"""

from __future__ import annotations

from .laws import Law
from .statuses import BoundMethod, LmiStatus, MuSource, Origin, ReachingMode, SetKind, SetMethod
from .verdicts import ClaimVerdict, Verdict

__all__ = ["BoundMethod", "ClaimVerdict", "Law", "LmiStatus", "MuSource", "Origin", "ReachingMode",
           "SetKind", "SetMethod", "Verdict"]
