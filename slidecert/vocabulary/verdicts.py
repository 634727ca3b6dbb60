"""Verdicts: of a design or plant set (certificates, searches) and of a claim of the paper."""

from __future__ import annotations

import enum

__all__ = ["ClaimVerdict", "Verdict"]


class Verdict(enum.Enum):
    """The answer of a certificate (``certify``, ``search``, a plant set of the LMI method)."""

    CERTIFIED = "certified"  # every required condition holds, proved
    REFUTED = "refuted"  # a required condition fails, or a counterexample
    INCONCLUSIVE = "inconclusive"  # neither (a solver status, a budget, an undecided step)


class ClaimVerdict(enum.Enum):
    """Verdict of the audit on a claim of the paper (DESIGN.md); ``slidecert.proofs.Verdict``."""

    HOLDS = "holds"
    TYPO = "typo"
    INVALID = "invalid"
    UNDECIDED = "undecided"
