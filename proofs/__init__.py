"""The paper's claims as formal statements, decided by computation (``slidecert audit``).

>>> from slidecert.proofs import audit, verdicts_for
>>> result = audit(only="(22)")                      # doctest: +SKIP
>>> result.claims[0].verdict                          # doctest: +SKIP
<Verdict.INVALID: 'invalid'>
"""

from __future__ import annotations

from .audit import audit, registry, verdicts_for  # the function shadows the module name on purpose
from .claims import AuditResult, Claim, ClaimResult, Kind, LaterUse, Outcome, Verdict, verdict_of

__all__ = ["AuditResult", "Claim", "ClaimResult", "Kind", "LaterUse", "Outcome", "Verdict",
           "audit", "registry", "verdict_of", "verdicts_for"]
