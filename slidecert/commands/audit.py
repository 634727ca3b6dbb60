"""``slidecert audit [--json] [--only REF]``: every numbered claim of the paper, decided.

Exit status 0 when the audit ran (it is a report: refuted claims are findings, not a
failure of the command); 2 for an unknown ``--only`` reference or ``--norm``.
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--only", metavar="REF", default=None,
                        help='decide one claim, e.g. "(22)", "(A.15).2", "Proposition 2", '
                             '"Section 4: b1"')
    parser.add_argument("--norm", default="2", choices=["1", "2", "inf"],
                        help="the norm of A3/A4 (default 2); it decides (5)")


def _cell(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "…"


def run(args: argparse.Namespace) -> int:
    from slidecert.jsonout import dumps
    from slidecert.proofs import audit

    norm: int | str = "inf" if args.norm == "inf" else int(args.norm)
    result = audit(only=args.only, norm=norm)
    if args.json:
        print(dumps(result))
        return 0
    w_ref = max(len(c.ref) for c in result.claims)
    print(f"{'ref':<{w_ref}}  {'verdict':<9}  reason")
    for c in result.claims:
        extra = f" [rests on {', '.join(c.rests_on)}]" if c.rests_on else ""
        print(f"{c.ref:<{w_ref}}  {c.verdict.value:<9}  {_cell(c.reason + extra, 300)}")
    counts: dict[str, int] = {}
    for c in result.claims:
        counts[c.verdict.value] = counts.get(c.verdict.value, 0) + 1
    summary = ", ".join(f"{v} {k}" for k, v in counts.items())
    print(f"\n{len(result.claims)} claims: {summary} ({result.seconds:.1f} s, norm {args.norm})")
    return 0
