"""Processes of a sweep that end when the process that started them is gone."""

from __future__ import annotations

import os
import threading
import time


def exit_with_parent(parent: int | None = None, period: float = 1.0) -> None:
    """End this process once ``parent`` (default: the current parent) has died.

    A pool worker or a run's child whose bench was killed would otherwise go on with
    its runs for nobody; the watcher thread notices the change of parent and exits.
    """
    parent = os.getppid() if parent is None else parent

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period)
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()
