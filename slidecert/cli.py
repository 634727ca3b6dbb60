"""The command line: ``slidecert SUBCOMMAND ...``, a thin shell over library calls.

Exit status: 0 the result is positive; 1 computed but negative; 2 bad input or usage
(one line on stderr naming the field and the assumption, never a traceback).

Each subcommand lives in ``slidecert/commands/<name>.py`` and provides
``add_arguments(parser)`` and ``run(args) -> int``; heavy imports happen inside ``run``.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import warnings
from collections.abc import Sequence

from slidecert.errors import SlidecertError, SolverFailure, SpecError

__all__ = ["main"]

COMMANDS: dict[str, str] = {
    "certify": "the certificate of a design (paper chain, or --method lmi)",
    "search": "design search: best mu0 and admissible Phi, K, lambda",
    "audit": "every numbered claim of the paper with its verdict",
    "simulate": "closed-loop runs and the cross-check of certified bounds",
    "report": "LaTeX/PDF report of a spec",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"slidecert: usage error: {message}\n")
        raise SystemExit(2)


def _build_parser() -> tuple[argparse.ArgumentParser, dict[str, object]]:
    parser = _Parser(prog="slidecert", description="Robustness analysis of Cho's discrete-time "
                     "sliding-mode tracking controller.")
    from slidecert import __version__

    parser.add_argument("--version", action="version", version=f"slidecert {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    modules: dict[str, object] = {}
    for name, help_text in COMMANDS.items():
        modname = f"slidecert.commands.{name}"
        if importlib.util.find_spec(modname) is None:
            continue
        mod = importlib.import_module(modname)
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--json", action="store_true", help="print the result as one JSON document")
        mod.add_arguments(p)
        modules[name] = mod
    return parser, modules


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser, modules = _build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if not args.command:
        sys.stderr.write("slidecert: usage error: a SUBCOMMAND is required, one of "
                         f"{', '.join(modules)} (`slidecert --help` describes them)\n")
        return 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            status = int(modules[args.command].run(args))  # type: ignore[attr-defined]
        except SpecError as exc:
            sys.stderr.write(f"slidecert: error: {exc}\n")
            status = 2
        except SolverFailure as exc:
            sys.stderr.write(f"slidecert: solver failure: {exc}\n")
            status = 1
        except SlidecertError as exc:
            sys.stderr.write(f"slidecert: error: {exc}\n")
            status = 1
        except BrokenPipeError:  # pragma: no cover
            status = 0
        except KeyboardInterrupt:
            sys.stderr.write("slidecert: interrupted\n")
            status = 130
    for w in caught:
        if issubclass(w.category, UserWarning) and w.category.__module__.startswith("slidecert"):
            sys.stderr.write(f"slidecert: warning: {w.message}\n")
    return status


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
