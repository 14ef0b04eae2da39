"""A simulated arm: what the joints really do for commanded cable displacements and feed.

The commanded cable displacements (N, 3) mm are what the drives did; the actual joint angles
follow through the coupled cable model (docs/design.md §15) with configurable imperfections, each off
by default, so that a perfect arm reproduces the commanded angles exactly:

backlash (``backlash``, mm per cable)
    A dead band b between drive and cable. While a drive keeps its direction the cable follows
    it exactly (the slack was taken up by the first move, as at homing); after a reversal the
    cable stands still until the drive has travelled b back, then lags it by b. Play operator:
    gap g = x - y stays in [-b/2, b/2]; the cable's effective displacement is x - g + g_0.

assembly offsets (``assembly_offsets``, (N, 2) rad)
    Each joint is assembled rotated by a fixed angle relative to its cable discs, so the cables
    see the angles q - offset: a cable length change dl(q - offset), while the link and its
    encoders sit at q.

cable elasticity (``cable_stiffness``, N/mm per cable, with ``section_mass``, ``payload``, ``gravity``)
    Each cable is a linear spring (stiffness k = EA / cable length) between its drive and its
    anchor on section k, pre-tensioned so that it stays taut. Its tension changes by
    k (dl_i(q) - l_i) when the path it runs along, dl_i(q), differs from its commanded rest
    length l_i. The arm settles where that elastic energy plus the gravity potential of the
    sections (uniform links of mass ``section_mass`` with their centre mid-section, and
    ``payload`` at the tip; gravity along -Z) is least::

        E(q) = 1/2 sum_i k_i (dl_i(q - offset) - l_i)^2 + g sum_k m_k z(c_k) + g m_tip z(a_N)
        grad E = J^T K (dl - l) + dV/dq = 0      (J = the coupled cable Jacobian)

    The statics this expresses: the cables crossing joint j (those of sections j..N) hold the
    gravity moment of sections j..N about joint j, so the cables of section j carry the
    difference between the moments about joints j and j+1: the weight of everything beyond
    section j on a lever of L_j, plus section j's own. Each section's cables then stretch by
    about (that moment) / (k r) and its *orientation* droops by about (moment) / (k r^2) (the
    coupled cables set each section's orientation, not the relative joint angle). The proximal
    sections carry the most and droop the most, and since each joint point a_j lies at the end
    of all the sections before it, the position errors add up along the chain: they grow from
    section 1 to the tip, as on real hardware. Pre-tension's own (second-order) moment is
    neglected.

noise (``angle_noise``, rad)
    Gaussian jitter on every actual angle (vibration), seeded.

Solved with the cable model of the C++ core: the rigid arm's angles are ``cable_angles`` of the
effective displacements (per section, least squares when backlash leaves a section's three
cables inconsistent); an elastic arm starts there and takes Newton steps on grad E = 0 with the
cable Jacobian (to 1e-13 rad). The feed (the base displacement along the rail) is taken as
commanded.

Attach a :class:`~serpentine.encoders.SimulatedTransport` and every move sets its magnets to the
actual angles, so a :class:`~serpentine.encoders.Sampler` reads them through the real decoder.
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from ._arrays import as_array
from .cables import cable_angles, cable_displacements, cable_jacobian
from .errors import CableSolveError, InputError
from .kinematics import forward_frames, forward_kinematics
from .manipulator import Manipulator

__all__ = ["SimulatedArm"]

_EZ = np.array([0.0, 0.0, 1.0])


class SimulatedArm:
    """The arm as built: commanded cable displacements and feed in, actual joint angles out.

    Parameters
    ----------
    m : Manipulator
    cable_stiffness : float or array_like (N, 3)
        Stiffness of every cable, N/mm (section-major); ``math.inf`` (default) for rigid cables.
        Longer (distal) cables are softer: give per-cable values EA / length to model that.
    section_mass : float or array_like (N,)
        Mass of every section, kg (matters only with finite stiffness).
    payload : float
        Mass at the tip, kg.
    gravity : float
        m/s^2, along -Z.
    backlash : float or array_like (N, 3)
        Dead band of every cable drive, mm.
    assembly_offsets : array_like (N, 2), optional
        Fixed angle of every joint relative to its cable discs, rad.
    angle_noise : float
        Standard deviation of the jitter on every actual angle, rad.
    seed : int
        Seed of the jitter.
    transport : SimulatedTransport, optional
        Set to the actual angles after every move.
    """

    def __init__(
        self,
        m: Manipulator,
        *,
        cable_stiffness=math.inf,
        section_mass=0.5,
        payload: float = 0.0,
        gravity: float = 9.81,
        backlash=0.0,
        assembly_offsets=None,
        angle_noise: float = 0.0,
        seed: int = 0,
        transport=None,
    ):
        if not isinstance(m, Manipulator):
            raise InputError(f"m: expected a Manipulator, got {type(m).__name__}")
        n = m.sections
        self.m = m
        stiffness = _per_cable("cable_stiffness", cable_stiffness, n, allow_inf=True)
        if np.any(stiffness <= 0):
            raise InputError(f"cable_stiffness: expected values > 0 N/mm, got {stiffness.min():g}")
        if np.any(np.isinf(stiffness)) and not np.all(np.isinf(stiffness)):
            raise InputError(
                "cable_stiffness: expected every cable finite or every cable rigid (inf), got a mix"
            )
        self.cable_stiffness = stiffness
        self.rigid = bool(np.all(np.isinf(stiffness)))
        mass = as_array("section_mass", section_mass, (), batched=True)
        if mass.shape not in ((), (n,)) or np.any(mass < 0):
            raise InputError(f"section_mass: expected a value >= 0 kg or {n} of them, got {section_mass!r}")
        mass = np.broadcast_to(mass, (n,))
        self.section_mass = mass.copy()
        self.payload = _nonnegative("payload", payload)
        self.gravity = _nonnegative("gravity", gravity)
        self.backlash = _per_cable("backlash", backlash, n, allow_inf=False)
        if np.any(self.backlash < 0):
            raise InputError(f"backlash: expected values >= 0 mm, got {self.backlash.min():g}")
        if assembly_offsets is None:
            assembly_offsets = np.zeros((n, 2))
        self.assembly_offsets = as_array("assembly_offsets", assembly_offsets, (n, 2), batched=False).copy()
        self.angle_noise = _nonnegative("angle_noise", angle_noise)
        self._rng = np.random.default_rng(seed)
        self.transport = transport
        self.reset()

    # -- state ----------------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the drives' history (backlash engagement) and put the arm straight at base 0."""
        n = self.m.sections
        self._previous_command: np.ndarray | None = None
        self._gap = np.full((n, 3), np.nan)  # x - y of every drive; NaN until its first move
        self._gap_first = np.zeros((n, 3))  # the gap its first move left: calibrated out
        #: Commanded and effective (after backlash) cable displacements of the last move, mm.
        self.commanded = np.zeros((n, 3))
        self.effective = np.zeros((n, 3))
        #: Tension change of every cable against its pre-tension, N (0 for a rigid arm).
        self.tension_change = np.zeros((n, 3))
        #: Actual joint angles (N, 2) rad and base displacement (mm) after the last move.
        self.angles = self.assembly_offsets.copy()
        self.base = 0.0

    @property
    def joints(self) -> np.ndarray:
        """Actual joint points a_0..a_N (N+1, 3), mm."""
        return forward_kinematics(self.m, self.angles, self.base)

    # -- moving ---------------------------------------------------------------------------------

    def move(self, displacements, feed: float = 0.0) -> np.ndarray:
        """Drive the cables to ``displacements`` (N, 3) mm and the base to ``feed`` mm.

        Returns the actual joint angles (N, 2), rad (also in :attr:`angles`).
        """
        dl = as_array("displacements", displacements, (self.m.sections, 3), batched=False).copy()
        feed = float(as_array("feed", feed, (), batched=False))
        effective = self._through_backlash(dl)
        x = self._rigid_angles(effective)
        if not self.rigid:
            x = self._settle(x, effective)
            self.tension_change = self.cable_stiffness * (cable_displacements(self.m, x) - effective)
        q = x + self.assembly_offsets
        if self.angle_noise > 0:
            q = q + self._rng.normal(0.0, self.angle_noise, q.shape)
        self.commanded, self.effective, self.angles, self.base = dl, effective, q, feed
        if self.transport is not None:
            self.transport.set_joint_angles(q)
        return q.copy()

    def command(self, angles, base: float = 0.0) -> np.ndarray:
        """Command the arm to ``angles`` (N, 2): the drives move the cables to their coupled
        displacements and the base to ``base``. Returns the actual angles."""
        return self.move(cable_displacements(self.m, angles), base)

    # -- the physics ----------------------------------------------------------------------------

    def _through_backlash(self, dl: np.ndarray) -> np.ndarray:
        if self._previous_command is None:
            self._previous_command = dl
            return dl.copy()
        band = self.backlash / 2
        step = dl - self._previous_command
        first = np.isnan(self._gap) & (step != 0)
        self._gap[first] = np.sign(step[first]) * band[first]
        self._gap_first[first] = self._gap[first]
        moving = ~np.isnan(self._gap) & ~first
        self._gap[moving] = np.clip(self._gap[moving] + step[moving], -band[moving], band[moving])
        self._previous_command = dl
        gap = np.where(np.isnan(self._gap), 0.0, self._gap)
        return dl - gap + self._gap_first

    def _rigid_angles(self, effective: np.ndarray) -> np.ndarray:
        """Angles the cables set (before the assembly offsets): exact when the three cables of
        every section agree, else per section the least-squares angles."""
        try:
            return cable_angles(self.m, effective)
        except CableSolveError:
            angles, *_ = _core.cable_angles(self.m.model, effective, 1e-12, 100)
            return np.asarray(angles)

    def _gravity_gradient(self, q: np.ndarray) -> np.ndarray:
        """dV/dq (N, 2), N mm/rad: V the gravity potential of the sections and the payload."""
        joints = forward_kinematics(self.m, q)
        frames = forward_frames(self.m, q)
        centres = 0.5 * (joints[:-1] + joints[1:])
        # sum over the masses beyond joint j of m (p - a_{j-1}), for j = 1..N
        first_moment = np.cumsum((self.section_mass[:, None] * centres)[::-1], axis=0)[::-1]
        mass_beyond = np.cumsum(self.section_mass[::-1])[::-1]
        first_moment = first_moment + self.payload * joints[-1]
        mass_beyond = mass_beyond + self.payload
        lever = first_moment - mass_beyond[:, None] * joints[:-1]
        arm = np.cross(lever, _EZ)
        yaw_axis = frames[:-1, :, 2]  # joint j yaws about R_{j-1} z
        pitch_axis = frames[1:, :, 0]  # and pitches about R_j x (= R_{j-1} Rz(alpha_j) x)
        return self.gravity * np.column_stack(
            [np.einsum("ij,ij->i", yaw_axis, arm), np.einsum("ij,ij->i", pitch_axis, arm)]
        )

    def _energy(self, x: np.ndarray, effective: np.ndarray) -> float:
        stretch = cable_displacements(self.m, x) - effective
        q = x + self.assembly_offsets
        joints = forward_kinematics(self.m, q)
        centres = 0.5 * (joints[:-1] + joints[1:])
        potential = self.gravity * (self.section_mass @ centres[:, 2] + self.payload * joints[-1, 2])
        return 0.5 * float(np.sum(self.cable_stiffness * stretch**2)) + potential

    def _settle(self, x: np.ndarray, effective: np.ndarray) -> np.ndarray:
        """Newton on grad E = 0 from the rigid angles ``x``."""
        n = self.m.sections
        k = self.cable_stiffness.reshape(-1)
        h = 1e-6
        for _ in range(60):
            q = x + self.assembly_offsets
            stretch = (cable_displacements(self.m, x) - effective).reshape(-1)
            jac = cable_jacobian(self.m, x)
            grad = jac.T @ (k * stretch) + self._gravity_gradient(q).reshape(-1)
            hessian = jac.T @ (k[:, None] * jac)
            gravity_hessian = np.empty((2 * n, 2 * n))
            for i in range(2 * n):
                e = np.zeros(2 * n)
                e[i] = h
                gravity_hessian[:, i] = (
                    self._gravity_gradient(q + e.reshape(n, 2)) - self._gravity_gradient(q - e.reshape(n, 2))
                ).reshape(-1) / (2 * h)
            full = hessian + 0.5 * (gravity_hessian + gravity_hessian.T)
            try:
                np.linalg.cholesky(full)
            except np.linalg.LinAlgError:
                full = hessian  # gravity destabilising here: fall back to the cables' stiffness alone
            step = -np.linalg.solve(full, grad).reshape(n, 2)
            energy = self._energy(x, effective)
            scale = 1.0
            while scale > 1e-6 and self._energy(x + scale * step, effective) > energy + 1e-12 * abs(energy):
                scale *= 0.5
            x = x + scale * step
            if np.max(np.abs(scale * step)) < 1e-13:
                return x
        raise CableSolveError(
            "simulated arm: no equilibrium after 60 Newton steps "
            f"(last step {np.max(np.abs(step)):.3g} rad); is the cable stiffness too low to hold the arm up?"
        )

    def __repr__(self) -> str:
        parts = []
        if not self.rigid:
            parts.append(
                f"cable_stiffness={self.cable_stiffness.min():g}..{self.cable_stiffness.max():g} N/mm"
            )
        if np.any(self.backlash > 0):
            parts.append(f"backlash<={self.backlash.max():g} mm")
        if np.any(self.assembly_offsets != 0):
            parts.append("assembly offsets")
        if self.angle_noise > 0:
            parts.append(f"angle_noise={self.angle_noise:g} rad")
        return f"SimulatedArm({self.m!r}, {', '.join(parts) or 'perfect'})"


def _per_cable(name: str, value, n: int, *, allow_inf: bool) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = np.full((n, 3), float(array))
    if array.shape != (n, 3):
        raise InputError(f"{name}: expected a scalar or shape ({n}, 3), got {array.shape}")
    bad = np.isnan(array) | (np.isinf(array) if not allow_inf else np.isneginf(array))
    if np.any(bad):
        raise InputError(f"{name}: expected {'finite ' if not allow_inf else ''}numbers, got {array[bad][0]}")
    return array.copy()


def _nonnegative(name: str, value) -> float:
    v = float(as_array(name, value, (), batched=False))
    if v < 0:
        raise InputError(f"{name}: expected a value >= 0, got {v:g}")
    return v
