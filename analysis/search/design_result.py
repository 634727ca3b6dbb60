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
from decimal import Decimal, localcontext
from fractions import Fraction
from types import MappingProxyType

from slidecert.analysis.lmi.certificate import EXACT_RECHECK, LmiCertificate
from slidecert.analysis.model.design import Design
from slidecert.vocabulary.laws import Law

__all__ = ["CertifiedDesign", "D1Stabilizability", "DesignResult", "DesignStatus",
           "FrontierPoint"]


class DesignStatus(enum.Enum):
    """Outcome of ``slidecert design``."""

    CERTIFIED = "certified"  # best is certified on every set of the spec
    NONE_FOUND = "no certified design found"
    TIME_LIMIT = "time limit"  # the budget ran out first: ``best`` is the best certified so far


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

    def toml(self) -> str:
        """The ``[design]`` table of this design, to paste into the spec: its numbers are
        decimals whose exact values are the design's (the spec reader reads them back as
        the same rationals, so ``certify --method lmi`` gives the same bounds)."""
        coeffs = ", ".join(_decimal(c) for c in self.design.D1)
        lam = float(self.design.lambda_)
        return ("[design]\n"
                f"D1 = [{coeffs}]\n"
                f"Phi = {_decimal(self.design.Phi)}\n"
                f"K = {_decimal(self.design.K)}\n"
                f"# lambda = 1 - K/Phi = {lam:.6g} (51)\n")

    def __json__(self) -> dict[str, object]:
        """``best`` / ``paper_design`` of ``slidecert design --json``."""
        cert = self.certificate
        return {
            "verdict": cert.verdict, "D1": self.design.D1, "D1_roots": self.D1_roots,
            "Phi": self.design.Phi, "K": self.design.K, "lambda": self.design.lambda_,
            "worst": self.worst,
            "bounds": {s.name: {"kind": s.kind, "verdict": s.verdict,
                                "tracking_error": s.tracking_error, "s_bound": s.s_ultimate,
                                "u_bound": s.u_bound} for s in cert.sets},
            "exact_recheck": {"passed": cert.exact_rechecked, "failed": cert.exact_failed,
                              "method": EXACT_RECHECK},
            "toml": self.toml(),
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class FrontierPoint:
    """One point of the robustness frontier: a design whose every family, scaled by ``r``
    about its centre (:meth:`Family.scaled`), is certified with worst bound ``error_bound``."""

    design: CertifiedDesign
    error_bound: Fraction
    r: Fraction

    def __json__(self) -> dict[str, object]:
        return {"design": self.design, "error_bound": self.error_bound, "r": self.r}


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
    stabilizability: tuple[D1Stabilizability, ...] = ()  # (24): does some D1 stabilise each plant
    notes: tuple[str, ...] = ()
    stopped: int = 0  # candidate certificates stopped by their own time cap (load-dependent)

    def __json__(self) -> dict[str, object]:
        """The document of ``slidecert design --json``."""
        return {"status": self.status, "controller": self.controller, "unit": self.unit,
                "best": self.best, "frontier": self.frontier, "paper_design": self.paper_design,
                "screened": self.screened, "certified": self.certified, "seconds": self.seconds,
                "stabilizability": self.stabilizability, "stopped": self.stopped,
                "notes": self.notes}


def _decimal(x: Fraction) -> str:
    """The exact decimal of ``x`` (a denominator 2^a 5^b), else a 17-digit float."""
    den = x.denominator
    for p in (2, 5):
        while den % p == 0:
            den //= p
    if den != 1:
        return repr(float(x))
    with localcontext() as ctx:
        ctx.prec = 2 * (len(str(x.numerator)) + len(str(x.denominator))) + 10  # exact
        text = format(Decimal(x.numerator) / Decimal(x.denominator), "f")
    return text if "." in text else text + ".0"
