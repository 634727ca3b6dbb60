"""Output directories of the commands (``--trace-dir``, ``--figures``, ``report -o``).

An output directory is checked before any computation (an existing file, a place that
cannot be created or written is a :class:`~slidecert.errors.SpecError` naming the
option), files are written into a hidden staging directory inside it and moved into
place only when every one of them was written, and on failure nothing new is left
behind: the staging directory and any directory this module created are removed.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from slidecert.errors import SpecError

__all__ = ["cleanup_on_sigterm", "output_dir", "writing"]


class Terminated(SystemExit):
    """SIGTERM arrived: raised in the main thread so that every ``with`` block unwinds
    (staging directories, temporary figure directories, worker pools) before the exit."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated(128 + signum)


def cleanup_on_sigterm() -> None:
    """Make SIGTERM unwind like an exception (exit status 143) instead of killing the
    process with its ``.slidecert-*`` staging and ``/tmp/slidecert-fig-*`` directories
    left behind.  A no-op outside the main thread."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)


def _missing_ancestors(p: Path) -> list[Path]:
    """``p`` and its ancestors that do not exist yet, deepest first."""
    out: list[Path] = []
    q = p
    while not q.exists() and q != q.parent:
        if q.is_symlink():  # a dangling symlink: mkdir would fail, nothing to remove
            break
        out.append(q)
        q = q.parent
    return out


def _remove_created(created: list[Path]) -> None:
    for q in created:  # deepest first; only directories left empty
        with suppress(OSError):
            q.rmdir()


def _why(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


@contextmanager
def output_dir(path: str | os.PathLike[str], option: str) -> Iterator[Path]:
    """Check and create the output directory ``path``; yield a staging directory in it.

    Files written into the yielded directory are moved into ``path`` (replacing files of
    the same name) when the ``with`` block ends without an exception; otherwise they are
    discarded, and so is ``path`` itself if this call created it.

    Raises
    ------
    SpecError
        ``path`` exists and is not a directory, cannot be created, is not writable, or a
        staged file cannot be moved into place (e.g. a directory of the same name).
    """
    if not str(path).strip():
        raise SpecError(option, "the directory name is empty")
    p = Path(path)
    where = str(p)
    try:
        if p.exists() and not p.is_dir():
            raise SpecError(option, f"{where!r} exists and is not a directory "
                            "(give a directory to write into)")
        created = _missing_ancestors(p)
    except OSError as exc:  # a name too long for the file system, a loop of links
        raise SpecError(option, f"cannot write into directory {where[:80]!r}"
                        f"{'...' if len(where) > 80 else ''}: {_why(exc)}") from None
    try:
        p.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".slidecert-", dir=p))
    except OSError as exc:
        _remove_created(created)
        raise SpecError(option, f"cannot write into directory {where!r}: {_why(exc)}") from None
    done = False
    try:
        yield stage
        entries = sorted(stage.iterdir())
        for e in entries:
            target = p / e.name
            if target.is_dir() and not target.is_symlink():
                raise SpecError(option, f"cannot write {str(target)!r}: a directory of that "
                                "name exists")
        try:
            for e in entries:
                os.replace(e, p / e.name)
        except OSError as exc:
            raise SpecError(option, f"cannot write into directory {where!r}: "
                            f"{_why(exc)}") from None
        done = True
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if not done:
            _remove_created(created)


@contextmanager
def writing(option: str, where: str | os.PathLike[str]) -> Iterator[None]:
    """Turn an :class:`OSError` of the writes inside the block into a SpecError naming
    ``option`` (a full disk, a quota, a file system that refuses the name)."""
    try:
        yield
    except OSError as exc:
        raise SpecError(option, f"cannot write into directory {str(where)!r}: "
                        f"{_why(exc)}") from None
