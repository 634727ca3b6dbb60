"""Library entry points behind the subcommands (the CLI's JSON is these results' JSON)."""

from __future__ import annotations

import dataclasses
import importlib.util
from fractions import Fraction
from typing import TYPE_CHECKING, Literal, overload

if TYPE_CHECKING:
    from slidecert.analysis.certificate import Certificate
    from slidecert.analysis.lmi_certificate import LmiCertificate
    from slidecert.spec import Spec

__all__ = ["certify"]


@overload
def certify(spec: Spec, *, method: Literal["paper"] = "paper", nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: str = "robust") -> Certificate: ...


@overload
def certify(spec: Spec, *, method: Literal["lmi"], nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: str = "robust") -> LmiCertificate: ...


@overload
def certify(spec: Spec, *, method: str, nu_2_form: str = "derived",
            sigma_p: Fraction | None = None,
            controller: str = "robust") -> Certificate | LmiCertificate: ...


def certify(spec: Spec, *, method: str = "paper", nu_2_form: str = "derived",
            sigma_p: Fraction | None = None, controller: str = "robust",
            ) -> Certificate | LmiCertificate:
    """The certificate of ``spec``; with the audit installed, the verdicts of what it rests on.

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    method
        ``"paper"``: the chain (41)-(58) of the paper.
    nu_2_form
        ``"derived"`` (the first line of (A.15)) or ``"printed"`` ((22)).
    sigma_p
        The exponent of Proposition 3; by default the spec's, else a documented choice.
    controller
        For ``method="lmi"`` (the sound certificate for sets of true plants): the law,
        ``"ptc"`` (24) or ``"robust"`` (28).
    """
    if method == "lmi":
        from slidecert.analysis.lmi_certificate import certify_lmi

        return certify_lmi(spec, controller=controller)
    from slidecert.analysis.certificate import certify as _certify

    cert = _certify(spec, method=method, nu_2_form=nu_2_form, sigma_p=sigma_p)
    if importlib.util.find_spec("slidecert.proofs.audit") is not None:
        from slidecert.proofs import verdicts_for  # type: ignore[attr-defined]

        verdicts = verdicts_for(cert.rests_on)
        pairs = tuple((ref, getattr(v, "value", str(v))) for ref, v in verdicts.items())
        cert = dataclasses.replace(cert, rests_on_verdicts=pairs)
    return cert
