"""Which executor: ``--scheduler ADDRESS`` / ``SLIDECERT_SCHEDULER``, and the defaults.

=======================  ===============================================================
ADDRESS                  executor
=======================  ===============================================================
``serial``               every item in this process
``processes[:N]``        N local worker processes (default: the CPUs, at most 4)
``local[:N]``            a Dask ``LocalCluster`` of N processes, started and stopped here
``tcp://host:port``      the Dask scheduler of a running cluster (its workers need the
                         same slidecert and numerical packages)
``auto``                 what is fastest on one machine for the work (:data:`DEFAULTS`)
=======================  ===============================================================
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from slidecert.errors import SpecError

__all__ = ["DEFAULTS", "MAX_LOCAL_WORKERS", "SCHEDULER_ENV", "Address", "parse_address",
           "parse_scheduler"]

SCHEDULER_ENV = "SLIDECERT_SCHEDULER"
"""Environment variable read when no ``--scheduler`` (or ``executor=``) is given."""
MAX_LOCAL_WORKERS = 128
"""Most worker processes ``processes:N`` and ``local:N`` start on this machine (each holds
the numerical stack, about 200 MB)."""
DEFAULTS = {"boxes": "processes", "monte-carlo": "serial"}
"""``auto`` per kind of work, measured on a 2-core machine (notes/executor.md): the
branch and bound in local processes (a LocalCluster costs ~10 s to start and stop, a
fork pool ~0.1 s, for the same per-box time); the Monte-Carlo batches in this process
(the batched kernel already runs on every core through numba's threads)."""

_FORMS = "serial, processes[:N], local[:N], tcp://host:port or auto"


@dataclass(frozen=True, slots=True, kw_only=True)
class Address:
    """A parsed scheduler address."""

    kind: str  # "serial", "processes", "local", "remote", "auto"
    workers: int | None = None  # processes / local: N (None: the default)
    url: str | None = None  # remote: tcp://host:port

    def __str__(self) -> str:
        if self.kind == "remote":
            return str(self.url)
        return self.kind + (f":{self.workers}" if self.workers is not None else "")


def default_workers() -> int:
    """The CPUs this process may use, at most 4 (the default N of processes and local)."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(4, cpus))


def parse_address(text: object, field: str = "--scheduler") -> Address:
    """The :class:`Address` of ``text``; else a SpecError naming ``field``."""
    if not isinstance(text, str) or not text.strip():
        raise SpecError(field, f"{field}={text!r}: expected {_FORMS}")
    value = text.strip()
    if value in ("serial", "auto"):
        return Address(kind=value)
    m = re.fullmatch(r"(processes|local)(?::(\d+))?", value)
    if m:
        n = None if m.group(2) is None else int(m.group(2))
        if n is not None and not 1 <= n <= MAX_LOCAL_WORKERS:
            raise SpecError(field, f"{field}={value!r}: N={n} workers must lie in "
                            f"[1, {MAX_LOCAL_WORKERS}] (slidecert.executor.MAX_LOCAL_WORKERS)")
        return Address(kind=m.group(1), workers=n)
    m = re.fullmatch(r"tcp://(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9._-]+):(\d+)", value)
    if m:
        port = int(m.group(2))
        if not 1 <= port <= 65535:
            raise SpecError(field, f"{field}={value!r}: port {port} must lie in [1, 65535]")
        return Address(kind="remote", url=value)
    raise SpecError(field, f"{field}={value!r}: expected {_FORMS}")


def parse_scheduler(text: str) -> Address:
    """argparse ``type`` of ``--scheduler``: a bad address is a usage error (exit 2)."""
    import argparse

    try:
        return parse_address(text)
    except SpecError as exc:
        raise argparse.ArgumentTypeError(exc.message) from None
