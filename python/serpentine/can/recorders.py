"""Where the plan runner records completed steps: nowhere (:class:`ImmediateRecorder`) or in the
SQLite history, from a thread of its own (:class:`HistoryRecorder`), as the executable does."""

from __future__ import annotations

import queue
import threading
import time

from .history import History, HistoryError

__all__ = ["ImmediateRecorder", "HistoryRecorder"]


class ImmediateRecorder:
    """No history: a step counts as recorded once it completes."""

    def __init__(self):
        self.recorded = -1
        self.failed = False
        self.error = ""

    def submit(self, step: int, now_ns: int) -> None:
        self.recorded = step

    def wait_for(self, step: int) -> None:
        pass

    def finish(self) -> None:
        pass


class HistoryRecorder:
    """Commits step rows in its own thread, as the executable's HistoryWriter does; the loop
    learns of durable rows through ``recorded`` and holds the next step until then."""

    def __init__(self, history: History, plan, t0_ns: int):
        self.history, self.plan, self.t0_ns = history, plan, t0_ns
        self.recorded = -1
        self.failed = False
        self.error = ""
        self._queue: queue.Queue = queue.Queue()
        self._done = threading.Condition()
        self._thread = threading.Thread(target=self._main, name="serpentine-history", daemon=True)
        self._thread.start()

    def submit(self, step: int, now_ns: int) -> None:
        self._queue.put((step, now_ns, time.time()))

    def _main(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            step, now_ns, unix = item
            if self.failed:
                continue
            try:
                self.history.insert_step(self.plan, step, unix, (now_ns - self.t0_ns) * 1e-9)
            except HistoryError as exc:
                with self._done:
                    self.error = str(exc)
                    self.failed = True
                    self._done.notify_all()
                continue
            with self._done:
                self.recorded = step
                self._done.notify_all()

    def wait_for(self, step: int) -> None:
        with self._done:
            self._done.wait_for(lambda: self.recorded >= step or self.failed)

    def finish(self) -> None:
        self._queue.put(None)
        self._thread.join()
