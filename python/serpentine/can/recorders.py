"""Where the plan runner records completed steps: nowhere (:class:`ImmediateRecorder`) or in the
SQLite history, from a thread of its own (:class:`HistoryRecorder`, on :class:`ThreadedRecorder`
as the teleop history is), as the executable does."""

from __future__ import annotations

import queue
import threading
import time

from .history import History, HistoryError

__all__ = ["ImmediateRecorder", "ThreadedRecorder", "HistoryRecorder"]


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


class ThreadedRecorder:
    """A recorder whose rows are written by a thread of its own, as the executable's writers: the
    loop queues work (``_put``) and learns of durable rows through ``recorded``; ``wait_for`` holds
    it until a row is durable or the writing failed (``failed``, ``error``). Subclasses write in
    ``_handle(item)``, setting attributes before calling ``__init__`` (which starts the thread)."""

    thread_name = "serpentine-history"

    def __init__(self):
        self.recorded = -1
        self.failed = False
        self.error = ""
        self._queue: queue.Queue = queue.Queue()
        self._done = threading.Condition()
        self._thread = threading.Thread(target=self._main, name=self.thread_name, daemon=True)
        self._thread.start()

    def _put(self, item) -> None:
        self._queue.put(item)

    def _main(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                self._closing()
                return
            try:
                self._handle(item)
            except Exception as exc:  # noqa: BLE001 - the loop may be waiting: fail aloud, never die silent
                with self._done:
                    self.error = str(exc) if isinstance(exc, HistoryError) else f"{type(exc).__name__}: {exc}"
                    self.failed = True
                    self._done.notify_all()

    def _handle(self, item) -> None:
        raise NotImplementedError

    def _closing(self) -> None:
        """Called in the thread once everything queued is done."""

    def _mark(self, step: int) -> None:
        """Rows up to ``step`` are durable."""
        with self._done:
            self.recorded = step
            self._done.notify_all()

    def wait_for(self, step: int) -> None:
        with self._done:
            self._done.wait_for(lambda: self.recorded >= step or self.failed)

    def finish(self) -> None:
        self._queue.put(None)
        self._thread.join()


class HistoryRecorder(ThreadedRecorder):
    """Commits a plan's step rows, as the executable's HistoryWriter does; the loop holds the
    next step until its row is durable."""

    def __init__(self, history: History, plan, t0_ns: int):
        self.history, self.plan, self.t0_ns = history, plan, t0_ns
        super().__init__()

    def submit(self, step: int, now_ns: int) -> None:
        self._put((step, now_ns, time.time()))

    def _handle(self, item) -> None:
        step, now_ns, unix = item
        if self.failed:
            return
        self.history.insert_step(self.plan, step, unix, (now_ns - self.t0_ns) * 1e-9)
        self._mark(step)
