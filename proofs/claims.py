"""Claims of the paper as data: a :class:`Claim` is a formal statement with its checker.

A checker returns an :class:`Outcome` (does the printed form hold, a counterexample,
the correction and whether it holds); the verdict is *derived* from the outcome by
:func:`verdict_of` with the rule of DESIGN.md ("Exactness and verdicts"), never typed:

- ``holds``: the printed statement was proved (for the stated scope);
- ``typo``: the printed statement is refuted by a re-checked counterexample, a nearby
  correction is proved, and the paper later uses the corrected form;
- ``invalid``: the printed statement is refuted and the paper relies on the printed
  form (or no correction was proved);
- ``undecided``: the checker could not decide; the reason says what would.

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces".
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from slidecert.vocabulary.verdicts import ClaimVerdict

__all__ = ["AuditResult", "Claim", "ClaimResult", "Kind", "LaterUse", "Outcome", "Verdict",
           "frozen", "verdict_of"]


Verdict = ClaimVerdict
"""Verdict on a claim of the paper (DESIGN.md): the vocabulary's :class:`ClaimVerdict`."""


class Kind(enum.Enum):
    """What sort of statement a claim is."""

    DEFINITION = "definition"
    IDENTITY = "identity"
    INEQUALITY = "inequality"
    IMPLICATION = "implication"
    NUMERICAL_VALUE = "numerical value"


class LaterUse(enum.Enum):
    """Which form of a claim the paper's later text uses (a transcription fact)."""

    PRINTED = "printed"  # a later step uses the claim as printed
    CORRECTED = "corrected"  # later steps use the corrected form (or nothing uses it)


@dataclass(frozen=True, slots=True, kw_only=True)
class Outcome:
    """What a checker found about the printed statement and its correction."""

    holds: bool | None  # None: not decided
    method: str
    reason: str
    counterexample: Mapping[str, Any] | None = None
    correction: str | None = None
    correction_holds: bool | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "counterexample", frozen(self.counterexample))


@dataclass(frozen=True, slots=True, kw_only=True)
class Claim:
    """One numbered claim: its printed statement, its kind, what it uses, its checker."""

    ref: str
    statement: str
    kind: Kind
    check: Callable[[], Outcome] = field(repr=False, compare=False)
    uses: tuple[str, ...] = ()
    later_use: LaterUse = LaterUse.CORRECTED


@dataclass(frozen=True, slots=True, kw_only=True)
class ClaimResult:
    """The decided claim, as `slidecert audit` reports it."""

    ref: str
    statement: str
    kind: Kind
    verdict: Verdict
    method: str
    counterexample: Mapping[str, Any] | None
    correction: str | None
    correction_verdict: Verdict | None
    rests_on: tuple[str, ...]
    reason: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "counterexample", frozen(self.counterexample))


@dataclass(frozen=True, slots=True, kw_only=True)
class AuditResult:
    """All decided claims, in the paper's order."""

    claims: tuple[ClaimResult, ...]
    seconds: float

    def __json__(self) -> tuple[ClaimResult, ...]:
        """The document of ``audit --json``: one object per claim (its fields), no timing."""
        return self.claims

    def by_ref(self) -> dict[str, ClaimResult]:
        """The results keyed by reference."""
        return {c.ref: c for c in self.claims}


def frozen(value: Any) -> Any:
    """``value`` with every dict made a read-only mapping and every list a tuple, all the way
    down (a counterexample is built from dicts and lists; the result holding it is frozen)."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: frozen(v) for k, v in value.items()})
    if isinstance(value, list | tuple):
        return tuple(frozen(v) for v in value)
    return value


def verdict_of(outcome: Outcome, later_use: LaterUse) -> Verdict:
    """Derive the verdict from a checker's outcome (the rule of DESIGN.md)."""
    if outcome.holds is None:
        return Verdict.UNDECIDED
    if outcome.holds:
        return Verdict.HOLDS
    if outcome.counterexample is None:  # a refutation must carry its witness
        return Verdict.UNDECIDED
    if outcome.correction_holds and later_use is LaterUse.CORRECTED:
        return Verdict.TYPO
    return Verdict.INVALID
