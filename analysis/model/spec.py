"""The spec's data types: the nominal plant, design, uncertainty, reference, true plants.

A :class:`Spec` is what ``slidecert.load`` returns; it lives here, below every analysis,
so the chain, the LMI certificate, the search and the simulator take a typed ``Spec``.
The TOML reader and its validation are :mod:`slidecert.spec` (above ``analysis``), which
re-exports these types (``slidecert.spec.Spec`` is this class).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from slidecert.analysis.model.design import Design, Uncertainty
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import Reference

__all__ = ["Family", "SimulationSettings", "Spec", "TruePlant", "register_builders"]

_BUILDERS: dict[str, Callable[..., Any]] = {}
"""The reader's validated constructors, registered by :mod:`slidecert.spec` when it is
imported (it lies a layer above this module, and ``import slidecert`` imports it), so that
``Spec.build`` and ``Spec.from_dict`` share the TOML reader's validation."""


def register_builders(*, build: Callable[..., Any], from_dict: Callable[..., Any]) -> None:
    """Install the validated constructors behind :meth:`Spec.build` and :meth:`Spec.from_dict`."""
    _BUILDERS.update(build=build, from_dict=from_dict)


@dataclass(frozen=True, slots=True, kw_only=True)
class TruePlant:
    """A true plant for simulation and cross-checks (the nominal one if no model given)."""

    name: str
    plant: Plant
    is_nominal: bool = False
    expect_diverge: bool = False  # a divergence is expected: simulate does not exit 1 for it


@dataclass(frozen=True, slots=True, kw_only=True)
class Family:
    """Continuous plants whose coefficients lie in intervals (lo, hi) (lo == hi: fixed)."""

    name: str
    samples: int
    num: tuple[tuple[Fraction, Fraction], ...]
    den: tuple[tuple[Fraction, Fraction], ...]
    expect_diverge: bool = False  # diverged Monte-Carlo members do not make simulate exit 1


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationSettings:
    divergence_bound: Fraction = Fraction(10**9)
    steady_revs: int = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class Spec:
    """A parsed, validated spec file (or mapping, :meth:`build`, :meth:`from_dict`)."""

    # the validated constructors come first: the fields follow them
    @classmethod
    def build(cls, *, plant: Any, design: Any, uncertainty: Any, reference: Any,
              plants: Any = None, families: Any = None, simulation: Any = None,
              title: str | None = None, notes: str | None = None) -> Spec:
        """A spec validated as the TOML reader validates a file (:func:`slidecert.spec_builder.build`).

        Each section is a mapping in the spec file's format (``plant`` may also be a
        python-control system); a bad value raises the reader's SpecError, with the same
        field and message as the same value in a TOML file.
        """
        spec: Spec = _BUILDERS["build"](plant=plant, design=design, uncertainty=uncertainty,
                                        reference=reference, plants=plants, families=families,
                                        simulation=simulation, title=title, notes=notes)
        return spec

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Spec:
        """A spec from a mapping in the spec file's format (:func:`slidecert.spec_builder.from_dict`)."""
        spec: Spec = _BUILDERS["from_dict"](data)
        return spec

    title: str
    plant: Plant
    design: Design
    uncertainty: Uncertainty
    reference: Reference
    plants: tuple[TruePlant, ...]
    families: tuple[Family, ...] = ()
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    eta0: Fraction | None = None
    notes: str = ""
    sha256: str = ""
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)
