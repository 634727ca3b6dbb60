"""Verdicts: of a design or plant set (certificates, searches) and of a claim of the paper."""

from __future__ import annotations

import enum

__all__ = ["ClaimVerdict", "Verdict"]


class Verdict(enum.Enum):
    """The answer of a certificate (``certify``, ``search``, a plant set of the LMI method)."""

    CERTIFIED = "certified"  # every required condition holds, proved
    REFUTED = "refuted"  # a required condition fails, or a counterexample
    INCONCLUSIVE = "inconclusive"  # neither (a solver status, a budget, an undecided step)
    # the paper's chain only (certify --method paper): its conditions hold, but it is not
    # shown to be a proof
    CHAIN_UNSOUND = "conditions hold, chain unsound"  # a claim it rests on is not `holds`
    NOT_AUDITED = "conditions hold, chain not audited"  # the claims were not decided


class ClaimVerdict(enum.Enum):
    """Verdict of the audit on a claim of the paper (DESIGN.md); ``slidecert.proofs.Verdict``."""

    HOLDS = "holds"
    TYPO = "typo"
    INVALID = "invalid"
    UNDECIDED = "undecided"
