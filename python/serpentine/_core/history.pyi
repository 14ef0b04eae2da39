"""
The run history of serpentine-can (SQLite), as the executable writes and reads it.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['History', 'HistoryFailure', 'SCHEMA', 'SCHEMA_VERSION']
class HistoryFailure(RuntimeError):
    pass
class History:
    def __init__(self, path: str, create: bool = True) -> None:
        """
        Opens (with `create`, creating) the history under an exclusive flock, checks it (quick_check, schema), sets WAL and synchronous=FULL.
        """
    def begin_run(self, plan_path: str, plan_text: str, plan_steps: typing.SupportsInt | typing.SupportsIndex, sections: typing.SupportsInt | typing.SupportsIndex, node_ids: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], keep_start: bool = False, dry_run: bool = False, session: str = '', reach: str = '') -> None:
        """
        Writes the meta rows of a run (plan_sha256 of plan_text's UTF-8 bytes) and deletes the step rows (with keep_start, all but step 0). session 'teleop' and reach (meta teleop_reach, counts per axis) mark a manual session's history, whose rows are the planner's history entries.
        """
    def delete_step(self, step: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def dry_run(self) -> bool:
        ...
    def events(self) -> list:
        """
        (time_unix_s, kind, step or None, detail) of every event, in order.
        """
    def insert_step(self, step: typing.SupportsInt | typing.SupportsIndex, time_unix_s: typing.SupportsFloat | typing.SupportsIndex, elapsed_s: typing.SupportsFloat | typing.SupportsIndex, duration_s: typing.SupportsFloat | typing.SupportsIndex, base_mm: typing.SupportsFloat | typing.SupportsIndex, node_ids: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], target: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> None:
        """
        Writes one step's rows in one transaction (replacing a row of that step), durable on return.
        """
    def log_event(self, kind: str, step: typing.SupportsInt | typing.SupportsIndex, detail: str) -> None:
        """
        An informational event (step -1: none).
        """
    def meta(self, key: str) -> str:
        """
        The meta value, '' when absent.
        """
    def pragma(self, arg0: str) -> str:
        ...
    def rows(self) -> list:
        """
        (step, base_mm, targets) of every recorded step, ascending.
        """
    def steps(self) -> list[int]:
        ...
    @property
    def path(self) -> str:
        ...
SCHEMA: str = 'serpentine-history'
SCHEMA_VERSION: int = 1
