"""Numbers the paper prints in Section 4: data transcribed from the paper, not formulas.

They are set beside what slidecert computes (``certify``'s table, the report) when the
spec's nominal plant is the paper's, K1/(s(1+T1 s)) with (K1, T1) = (160, 0.002) at
Ts = 0.4 ms, (59)-(61); the audit (``proofs/sec4.py``) decides each of them.

References
----------
S. H. Cho, Section 4, the text after (62).
"""

from __future__ import annotations

from fractions import Fraction

from slidecert.analysis.model.plant import Plant

__all__ = [
    "D1_CORRECTED",
    "D1_PRINTED",
    "K_1",
    "LAMBDA",
    "PAPER_PLANT",
    "PHI",
    "PRINTED",
    "T_1",
    "ZERO_PRINTED",
    "K",
    "N",
    "Ts_PRINTED",
    "is_paper_plant",
    "n_s",
    "printed_beside",
]

K_1, T_1 = Fraction(160), Fraction(2, 1000)  # Section 4: (K1, T1) = (160, 0.002)
n_s, N = Fraction(600), Fraction(250)  # nominal spindle speed (rpm), points per revolution
PAPER_PLANT: dict[str, str] = {
    "a_1": "-1.81873", "a_2": "0.81873", "b_0": "0.00599", "b_1": "0.00554",
    "closed loop zero": "0.9325 + 0j",
}
"""Section 4: (a1, a2, b0, b1) and the closed loop zero (62), as printed."""
PRINTED = {name.replace("_", ""): Fraction(PAPER_PLANT[name])
           for name in ("a_1", "a_2", "b_0", "b_1")}
ZERO_PRINTED = Fraction("0.9325")
Ts_PRINTED = Fraction(4, 10000)  # "0.4 msec"
D1_PRINTED = (Fraction(0), Fraction(0), Fraction(1, 25))  # (0 - 0.2 z^-1)^2
D1_CORRECTED = (Fraction(1), Fraction(-2, 5), Fraction(1, 25))  # (1 - 0.2 z^-1)^2
PHI, K, LAMBDA = Fraction(5), Fraction(1, 2), Fraction(9, 10)

_NUM = (K_1,)
_DEN = (T_1, Fraction(1), Fraction(0))


def is_paper_plant(plant: Plant) -> bool:
    """True if ``plant`` is the ZOH of K1/(s(1+T1 s)), (K1, T1) = (160, 0.002), Ts = 0.4 ms."""
    num, den = plant.continuous_num, plant.continuous_den
    if num is None or den is None or plant.Ts != Ts_PRINTED:
        return False
    scale = den[0] / _DEN[0] if den and den[0] else Fraction(0)
    return (scale != 0 and tuple(den) == tuple(c * scale for c in _DEN)
            and tuple(num) == tuple(c * scale for c in _NUM))


def printed_beside(plant: Plant) -> list[tuple[str, str, float]]:
    """(name, printed text, recomputed value) of (61) and the zero of (62); [] if not the paper's."""
    if not is_paper_plant(plant):
        return []
    values = {"a_1": plant.A[1], "a_2": plant.A[2], "b_0": plant.B[0], "b_1": plant.B[1]}
    rows = [(name, PAPER_PLANT[name], float(values[name])) for name in ("a_1", "a_2", "b_0", "b_1")]
    rows.append(("closed loop zero", PAPER_PLANT["closed loop zero"],
                 float(-plant.B[1] / plant.B[0])))
    return rows
