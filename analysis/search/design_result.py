"""The result types of certified design synthesis (``slidecert design``, issue 16).

The search that fills them is :mod:`slidecert.analysis.search.design`; the report's
"Certified design" section and the command's JSON and table read only these types.
Every design in :attr:`DesignResult.best` and :attr:`DesignResult.frontier` carries the
LMI certificate it was certified by (each set's boxes re-checked exactly).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType

from slidecert.analysis.lmi.certificate import LmiCertificate
from slidecert.analysis.model.design import Design
from slidecert.vocabulary.laws import Law

__all__ = ["CertifiedDesign", "D1Stabilizability", "DesignResult", "DesignStatus",
           "FrontierPoint"]


class DesignStatus(enum.Enum):
    """Outcome of ``slidecert design``."""

    CERTIFIED = "certified"  # best is certified on every set of the spec
    NONE_FOUND = "no certified design found"
    TIME_LIMIT = "time limit"  # the budget ran out before any design was certified


@dataclass(frozen=True, slots=True, kw_only=True)
class CertifiedDesign:
    """A design and its LMI certificate over all the spec's plant sets (one law).

    ``tracking_error``/``s_bound``/``u_bound`` map a set's name to its certified bound
    (in the reference unit; ``u_bound`` in the plant input's unit, absent when not
    certified); ``worst`` is the largest ``tracking_error`` (None unless every set is
    certified, ``certificate.verdict`` then ``certified``).
    """

    design: Design
    D1_roots: tuple[complex, ...]
    certificate: LmiCertificate
    tracking_error: Mapping[str, Fraction | None]
    s_bound: Mapping[str, Fraction | None]
    u_bound: Mapping[str, Fraction | None] = field(default_factory=dict)
    worst: Fraction | None = None

    def __post_init__(self) -> None:
        for name in ("tracking_error", "s_bound", "u_bound"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))


@dataclass(frozen=True, slots=True, kw_only=True)
class FrontierPoint:
    """One point of the robustness frontier: a design whose every family, scaled by ``r``
    about its centre (:meth:`Family.scaled`), is certified with worst bound ``error_bound``."""

    design: CertifiedDesign
    error_bound: Fraction
    r: Fraction


@dataclass(frozen=True, slots=True, kw_only=True)
class D1Stabilizability:
    """Whether some D1 (degree <= n + d - 1, roots strictly inside the unit circle) makes the
    loop of law (24) on ``plant`` stable: a witness D1 (Jury-checked exactly), or a proof
    that none does (``proof`` says how, ``min_spectral_radius`` the smallest found)."""

    plant: str
    stabilizable: bool | None  # None: undecided
    D1: tuple[Fraction, ...] | None
    min_spectral_radius: float
    proof: str


@dataclass(frozen=True, slots=True, kw_only=True)
class DesignResult:
    """Result of ``slidecert design`` for one spec and one law."""

    status: DesignStatus
    controller: Law
    unit: str
    best: CertifiedDesign | None
    frontier: tuple[FrontierPoint, ...]
    paper_design: CertifiedDesign  # the spec's own design, certified the same way
    screened: int  # candidates screened by simulation
    certified: int  # candidates given to the LMI certificate
    seconds: float
    stabilizability: tuple[D1Stabilizability, ...] = ()  # (24): the sets no D1 tried stabilised
    notes: tuple[str, ...] = ()
