"""One seam for the embarrassingly parallel work: serial, local processes, Dask.

The branch and bound's boxes (:mod:`slidecert.analysis.lmi.certificate`) and the
Monte-Carlo batches (:mod:`slidecert.sim.monte_carlo`) go through it.  Choosing:
``--scheduler ADDRESS`` / ``SLIDECERT_SCHEDULER`` (:mod:`.address`); running: an
:class:`Executor`'s sessions (:mod:`.base`; :mod:`.serial`, :mod:`.processes`,
:mod:`.dask_cluster`); ordering: :class:`WorkQueue` (:mod:`.queue`), which keeps every
result independent of the executor.  Below the analysis layers: it imports only
:mod:`slidecert.errors` and :mod:`slidecert.limits`, and ``distributed`` only when a
Dask executor is opened.
"""

from __future__ import annotations

from .address import DEFAULTS, MAX_LOCAL_WORKERS, SCHEDULER_ENV, Address, parse_address, parse_scheduler
from .base import Executor, Session, Ticket, WorkerLost
from .choose import current, executor_for, open_executor, using
from .deadline import PortableDeadline
from .queue import NOT_BACK, WorkQueue

__all__ = ["DEFAULTS", "MAX_LOCAL_WORKERS", "NOT_BACK", "SCHEDULER_ENV", "Address", "Executor",
           "PortableDeadline", "Session", "Ticket", "WorkQueue", "WorkerLost", "current",
           "executor_for", "open_executor", "parse_address", "parse_scheduler", "using"]
