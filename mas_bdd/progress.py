"""Progress of long work, reported through a callback and never in return values.

The library calls ``report(ProgressEvent(...))`` at every step of a run and every
fixpoint iteration; front ends show the events (``mas-bdd run`` draws them with tqdm on
standard error, ``--quiet`` silences them) or record them (the benchmark runner keeps
the last step of a run that ran out of time or memory).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class ProgressEvent:
    """One step of a run: ``step`` is one of the pipeline's STEPS, ``agent`` the agent a
    local step works on, ``phase`` what runs ("start", "reach", "safety", "attractor",
    "done"), ``iteration`` its count so far and ``nodes`` the size of the newest BDD."""

    step: str
    agent: str | None = None
    phase: str = "start"
    iteration: int = 0
    nodes: int = 0


Report = Callable[[ProgressEvent], None]


class Reporter:
    """A ``report`` callback bound to the current step and agent; silent without one."""

    def __init__(self, report: Report | None) -> None:
        self.report = report
        self.step = "setup"
        self.agent: str | None = None

    def enter(self, step: str, agent: str | None = None) -> None:
        self.step, self.agent = step, agent
        if self.report:
            self.report(ProgressEvent(step, agent))

    def iteration(self, phase: str, k: int, nodes: int) -> None:
        """A fixpoint's ``k``-th iterate has ``nodes`` nodes."""
        if self.report:
            self.report(ProgressEvent(self.step, self.agent, phase, k, nodes))


class ProgressBar:
    """A one-line tqdm display of the events on standard error (a context manager);
    off with ``quiet`` and when standard error is not a terminal (tqdm is then not even
    imported)."""

    def __init__(self, label: str, quiet: bool = False) -> None:
        self.label = label
        self.bar = None
        if quiet or not sys.stderr.isatty():
            return
        from tqdm import tqdm

        self.bar = tqdm(desc=label, bar_format="{desc} [{elapsed}]", leave=False,
                        mininterval=0.2)

    @property
    def report(self) -> Report | None:
        """This display as a callback, or None when it is off (so the library does not
        measure BDD sizes for nobody)."""
        return None if self.bar is None else self

    def __call__(self, e: ProgressEvent) -> None:
        if self.bar is None:
            return
        who = f" {e.agent}" if e.agent else ""
        size = f": {e.nodes:,} nodes" if e.nodes else ""
        what = f" {e.phase} {e.iteration}{size}" if e.iteration else ""
        self.bar.set_description_str(f"{self.label}: {e.step}{who}{what}", refresh=False)
        self.bar.update(0)

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.close()
