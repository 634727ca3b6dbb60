"""The report's stages as progress tasks: certificates, simulations, search, LaTeX.

:func:`slidecert.reports.inputs.gather` and :func:`slidecert.reports.build.build_report`
step a :class:`Stage` after each item (a component's result, a set of figures, a TeX run),
so a terminal shows which stage the report is in and how far it got; the LMI branch and
bound and the search inside the stages report their own tasks through the same callback.
"""

from __future__ import annotations

from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent

__all__ = ["CERTIFICATES_TASK", "LATEX_TASK", "SEARCH_TASK", "SIMULATIONS_TASK", "Stage"]

CERTIFICATES_TASK = "report: certificates"
"""The paper's chain, the audit, the LMI certificate of each law."""
SIMULATIONS_TASK = "report: simulations"
"""The runs of every true plant under both laws, then Figures 5-8."""
SEARCH_TASK = "report: search"
"""The design search (on the simulations' runs of (28)), then its figures."""
LATEX_TASK = "report: LaTeX"
"""Rendering report.tex, then the TeX run."""


class Stage:
    """One stage of the report as a progress task of ``total`` items (:meth:`step` after each).

    Parameters
    ----------
    progress
        The callback, or None (then nothing is reported).
    task
        The task's name.
    total
        The items of the stage; a stage of no items reports nothing.
    """

    def __init__(self, progress: ProgressCallback | None, task: str, total: int) -> None:
        self._progress = progress if total > 0 else None
        self._task, self._total, self.done = task, total, 0
        self._tell()

    def _tell(self) -> None:
        if self._progress is not None:
            self._progress(ProgressEvent(task=self._task, done=min(self.done, self._total),
                                         total=self._total, finished=self.done >= self._total))

    def step(self) -> None:
        """One more item of the stage is done."""
        self.done += 1
        self._tell()
