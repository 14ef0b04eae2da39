"""The following error of a plan run as the host sees it: every axis's demand, the plan's trapezoid
(``trapezoid_position`` of the C++ core) from the instant its set-point left, against the position
actual of each TPDO1, sampled at the SYNC it answers."""

from __future__ import annotations

import numpy as np

from .. import _core
from .._core import canopen as _co
from .frames import CanFrame

__all__ = ["FollowingErrorMeter"]

_RPDO1 = _co.CobFunction.rpdo1
_TPDO1 = _co.CobFunction.tpdo1
_SYNC = _co.CobFunction.sync
_NEW_SET_POINT = 0x10


class FollowingErrorMeter:
    """The demand of every axis from the plan's profile and the instant its set-point left, against
    the position actual of each TPDO1, sampled at the SYNC it answers. The TPDO1s are measured in
    batches (one call of the core per batch, not one per frame); ``max``, ``axis`` and ``step``
    are those of the first largest error, as if measured one by one."""

    #: TPDO1s kept before they are measured (a bounded memory on runs of any length).
    BATCH = 4096

    def __init__(self, plan):
        self.plan = plan
        self.node_axis = {int(n): a for a, n in enumerate(plan.node_ids)}
        self.moves: dict[int, tuple] = {}  # axis -> (start_ns, from, to, v, a, step)
        self.sync_ns: int | None = None
        self.active = True
        self._pending: list[tuple] = []  # (axis, step, t s into the move, from, to, v, a, actual)
        self._max, self._axis, self._step = 0.0, -1, -1

    @property
    def max(self) -> float:
        """The largest |position actual - demand| so far, counts."""
        self._measure()
        return self._max

    @property
    def axis(self) -> int:
        """Its axis (-1 while nothing moved)."""
        self._measure()
        return self._axis

    @property
    def step(self) -> int:
        """Its step (-1 while nothing moved)."""
        self._measure()
        return self._step

    def sent(self, frame: CanFrame, now_ns: int, step: int) -> None:
        cob = _co.classify(frame.id)
        if cob.function == _SYNC:
            self.sync_ns = now_ns
        elif cob.function == _RPDO1 and frame.data[0] & _NEW_SET_POINT and step >= 1 and self.active:
            a = self.node_axis.get(cob.node)
            if a is None:
                return
            v, acc = int(self.plan.velocity[step, a]), int(self.plan.acceleration[step, a])
            if v > 0 and acc > 0:
                self.moves[a] = (
                    now_ns,
                    int(self.plan.target[step - 1, a]),
                    int(self.plan.target[step, a]),
                    v,
                    acc,
                    step,
                )

    def received(self, frame: CanFrame) -> None:
        if not self.active or self.sync_ns is None:
            return
        cob = _co.classify(frame.id)
        if cob.function != _TPDO1:
            return
        a = self.node_axis.get(cob.node)
        move = self.moves.get(a) if a is not None else None
        if move is None:
            return
        feedback = _co.decode_tpdo1(frame)
        if feedback is None:
            return
        start, origin, target, v, acc, step = move
        t = (self.sync_ns - start) * 1e-9
        self._pending.append((a, step, t, origin, target, v, acc, feedback.position_actual))
        if len(self._pending) >= self.BATCH:
            self._measure()

    def _measure(self) -> None:
        if not self._pending:
            return
        axis, step, t, origin, target, v, acc, actual = map(np.array, zip(*self._pending, strict=True))
        self._pending.clear()
        demand = origin + _core.trapezoid_position(target - origin, v, acc, t)
        error = np.abs(actual - demand)
        k = int(np.argmax(error))  # the first of the largest, as one by one with ">"
        if error[k] > self._max or self._axis < 0:
            self._max, self._axis, self._step = float(error[k]), int(axis[k]), int(step[k])
