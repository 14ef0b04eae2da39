"""The following error of a plan run as the host sees it: every axis's demand, the plan's trapezoid
(``trapezoid_position`` of the C++ core) from the instant its set-point left, against the position
actual of each TPDO1, sampled at the SYNC it answers."""

from __future__ import annotations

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
    the position actual of each TPDO1, sampled at the SYNC it answers."""

    def __init__(self, plan):
        self.plan = plan
        self.node_axis = {int(n): a for a, n in enumerate(plan.node_ids)}
        self.moves: dict[int, tuple] = {}  # axis -> (start_ns, from, to, v, a, step)
        self.sync_ns: int | None = None
        self.max = 0.0
        self.axis = -1
        self.step = -1
        self.active = True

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
        demand = origin + _core.trapezoid_position(target - origin, v, acc, (self.sync_ns - start) * 1e-9)
        error = abs(feedback.position_actual - demand)
        if error > self.max or self.axis < 0:
            self.max, self.axis, self.step = error, a, step
