"""The command line: ``slidecert SUBCOMMAND ...``, a thin shell over library calls.

Exit status, the same for every command (the README's table):

- 0: the question is answered yes (certified, every claimed bound held and no run
  diverged unexpectedly, a design found and every plant covered, the audit or the
  report produced);
- 1: answered no or not proved (refuted, inconclusive, ``conditions hold, chain
  unsound``, a claimed bound violated, a run diverged on a plant not marked
  ``expect_diverge``, a solver or TeX that failed);
- 2: bad input or usage (one line on stderr naming the field and the assumption);
- 3: an internal error, i.e. a bug: one line on stderr, the traceback only with the
  global ``--debug`` flag;
- 130: interrupted (Ctrl-C).

Each subcommand lives in ``slidecert/commands/<name>.py`` and provides
``add_arguments(parser)`` and ``run(args) -> int``; heavy imports happen inside ``run``.
The long ones show progress on stderr when it is a terminal (:mod:`slidecert.progress`),
never with ``--json`` or ``--quiet``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import os
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import Any, TextIO

from slidecert.errors import SlidecertError, SolverFailure, SpecError

__all__ = ["main"]

COMMANDS: dict[str, str] = {
    "certify": "the certificate of a design (paper chain, or --method lmi)",
    "search": "design search: best mu0 and admissible Phi, K, lambda",
    "design": "certified design synthesis: the D1, Phi, K with the smallest certified |y - y_m|",
    "audit": "every numbered claim of the paper with its verdict",
    "simulate": "closed-loop runs and the cross-check of certified bounds",
    "report": "LaTeX/PDF report of a spec",
    "cache": "the result cache: where it is, its size (info), emptying it (clear)",
}

CACHED = frozenset({"certify", "search", "simulate", "report", "design"})
"""Subcommands whose results are reused through :mod:`slidecert.cache` (``--no-cache``)."""


QUIET_HELP = ("no progress display on stderr (it is shown only when stderr is a terminal, "
              "and never with --json)")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"slidecert: usage error: {message}\n")
        raise SystemExit(2)


def _build_parser() -> tuple[argparse.ArgumentParser, dict[str, object]]:
    parser = _Parser(prog="slidecert", description="Robustness analysis of Cho's discrete-time "
                     "sliding-mode tracking controller.")
    from slidecert import __version__

    parser.add_argument("--version", action="version", version=f"slidecert {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="on an internal error (exit 3), print the traceback")
    parser.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    modules: dict[str, object] = {}
    for name, help_text in COMMANDS.items():
        modname = f"slidecert.commands.{name}"
        if importlib.util.find_spec(modname) is None:
            continue
        mod = importlib.import_module(modname)
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--json", action="store_true", help="print the result as one JSON document")
        # also after the subcommand; SUPPRESS keeps the global flag's value when absent here
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="on an internal error (exit 3), print the traceback")
        if name in CACHED:
            p.add_argument("--no-cache", action="store_true",
                           help="compute every result afresh: read nothing from the result "
                                "cache and write nothing to it")
        p.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                       help=QUIET_HELP)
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
    from slidecert.outputs import cleanup_on_sigterm

    cleanup_on_sigterm()
    if not args.command:
        sys.stderr.write("slidecert: usage error: a SUBCOMMAND is required, one of "
                         f"{', '.join(modules)} (`slidecert --help` describes them)\n")
        return 2
    real_stdout = sys.stdout
    sys.stdout = _Stdout(real_stdout)  # type: ignore[assignment]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with _caching(args):
                status = int(modules[args.command].run(args))  # type: ignore[attr-defined]
            sys.stdout.flush()  # a full disk shows here, not in the interpreter's exit
        except _OutputError as exc:
            status = _output_failed(exc.error, real_stdout)
        except SpecError as exc:
            sys.stderr.write(f"slidecert: error: {exc}\n")
            status = 2
        except SolverFailure as exc:
            sys.stderr.write(f"slidecert: solver failure: {exc}\n")
            status = 1
        except SlidecertError as exc:
            sys.stderr.write(f"slidecert: error: {exc}\n")
            status = 1
        except KeyboardInterrupt:
            sys.stderr.write("slidecert: interrupted\n")
            status = 130
        except Exception as exc:  # a bug: one line, the traceback only when asked for
            status = _internal_error(exc, debug=args.debug)
        finally:
            sys.stdout = real_stdout
    if status not in (2, 3):  # bad input, a bug: one line, not the warnings before it
        for w in caught:
            if (issubclass(w.category, UserWarning)
                    and w.category.__module__.startswith("slidecert")):
                sys.stderr.write(f"slidecert: warning: {w.message}\n")
    return status


def _caching(args: argparse.Namespace) -> contextlib.AbstractContextManager[None]:
    """``--no-cache``: the command runs with :func:`slidecert.cache.disabled`."""
    if getattr(args, "no_cache", False):
        from slidecert.cache import disabled

        return disabled()
    return contextlib.nullcontext()


INTERNAL_MESSAGE_CHARS = 300
"""Longest exception text on the one line of an internal error."""


def _internal_error(exc: BaseException, *, debug: bool) -> int:
    """Exit status 3: ``slidecert: internal error: TYPE: MESSAGE (...)`` on one line; with
    ``--debug`` the traceback first."""
    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    try:
        text = " ".join(str(exc).split())
    except Exception:  # a str() that fails is still an internal error
        text = ""
    if len(text) > INTERNAL_MESSAGE_CHARS:
        text = text[:INTERNAL_MESSAGE_CHARS - 1] + "…"
    what = type(exc).__name__ + (f": {text}" if text else "")
    hint = "" if debug else " (run with --debug for the traceback)"
    sys.stderr.write(f"slidecert: internal error: {what}{hint}\n")
    return 3


class _OutputError(Exception):
    """Writing the result to stdout failed (a closed pipe, a full disk)."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


class _Stdout:
    """sys.stdout during a command: its write errors become :class:`_OutputError`, so they
    are told apart from the OSErrors of the computation."""

    def __init__(self, inner: TextIO) -> None:
        self._inner = inner

    def write(self, text: str) -> int:
        try:
            try:
                return self._inner.write(text)
            except UnicodeEncodeError:  # an ASCII stdout (PYTHONIOENCODING=ascii): ν -> \u03bd
                enc = getattr(self._inner, "encoding", None) or "ascii"
                return self._inner.write(text.encode(enc, "backslashreplace").decode(enc))
        except OSError as exc:
            raise _OutputError(exc) from None

    def flush(self) -> None:
        try:
            self._inner.flush()
        except OSError as exc:
            raise _OutputError(exc) from None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


def _output_failed(error: OSError, stdout: TextIO) -> int:
    """A closed pipe (``slidecert audit | head``) is the reader's choice: exit 0, silently.
    Any other write error (``> /dev/full``) is one line and exit 2."""
    with contextlib.suppress(OSError, ValueError, AttributeError):  # nothing more reaches it
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, stdout.fileno())
    if isinstance(error, BrokenPipeError):
        return 0
    sys.stderr.write(f"slidecert: error: stdout: cannot write the result: "
                     f"{error.strerror or error}\n")
    return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
