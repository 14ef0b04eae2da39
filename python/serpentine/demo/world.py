"""The demo's simulated world: the imperfections of the simulated arm and the encoder faults
injected into its chain (:mod:`serpentine.demo`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..manipulator import Manipulator

__all__ = ["EncoderFault", "Imperfections"]


@dataclass(frozen=True)
class EncoderFault:
    """An encoder fault injected at a sample.

    kind ``"bit_flip"`` corrupts one bit of ``device``'s answer in the sample's angle window (a
    parity error the sampler recovers from by reading again); ``"miso_low"`` holds MISO low for
    ``samples`` samples (a connector dropout: the samples are rejected as ``miso_stuck_low``).
    """

    sample: int
    kind: str
    device: int = 0
    samples: int = 1

    def __post_init__(self):
        if self.kind not in ("bit_flip", "miso_low"):
            raise InputError(f"EncoderFault kind: expected 'bit_flip' or 'miso_low', got {self.kind!r}")
        if self.sample < 1 or self.samples < 1:
            raise InputError(
                f"EncoderFault: expected sample >= 1 and samples >= 1, got {self.sample}, {self.samples}"
            )


@dataclass(frozen=True)
class Imperfections:
    """The simulated arm's imperfections (defaults: a plausible, well-built prototype).

    Attributes
    ----------
    cable_ea : float
        Axial stiffness EA of every cable, N: 2 mm 7x19 steel wire rope (1.9 mm^2 metallic area at
        an effective modulus of about 115 GPa). A cable's stiffness is EA over its free length.
    cable_lead_in : float
        Free cable length from a drive to the base joint, mm; a cable of section s is this plus
        sections 1..s long, so distal cables are softer (155 N/mm for section 6 of the
        prototype, 450 N/mm for section 1).
    section_mass : float
        Mass of every section, kg (carbon tube, discs, joint).
    payload : float
        Mass at the tip, kg.
    backlash : float
        Dead band of every cable drive, mm.
    assembly_offset_deg : float
        Standard deviation of every joint's fixed assembly offset (yaw and pitch), degrees; the
        offsets are drawn once from ``seed``.
    angle_noise_deg : float
        Standard deviation of the jitter (vibration) on every actual joint angle, degrees.
    encoder_noise_counts : float
        Standard deviation of the encoder chips' noise, counts (1 count = 0.022 deg).
    encoder_faults : tuple of EncoderFault
        Faults injected into the encoder chain (see :class:`EncoderFault`).
    seed : int
    """

    cable_ea: float = 2.2e5
    cable_lead_in: float = 300.0
    section_mass: float = 0.25
    payload: float = 0.0
    backlash: float = 0.02
    assembly_offset_deg: float = 0.2
    angle_noise_deg: float = 0.01
    encoder_noise_counts: float = 0.5
    encoder_faults: tuple[EncoderFault, ...] = (
        # Within the continuous helix (about 400 samples) and the first two within --quick (74).
        EncoderFault(sample=20, kind="bit_flip", device=3),
        EncoderFault(sample=45, kind="miso_low", samples=3),
        EncoderFault(sample=150, kind="bit_flip", device=10),
        EncoderFault(sample=300, kind="miso_low", samples=2),
    )
    seed: int = 2019

    def cable_stiffness(self, m: Manipulator) -> np.ndarray:
        """(N, 3) N/mm: EA over each cable's free length (lead-in plus the sections it spans)."""
        if math.isinf(self.cable_ea):
            return np.full((m.sections, 3), math.inf)
        free = self.cable_lead_in + np.cumsum(m.length)
        return np.repeat((self.cable_ea / free)[:, None], 3, axis=1)

    def assembly_offsets(self, m: Manipulator) -> np.ndarray:
        """(N, 2) rad, drawn from ``seed``."""
        rng = np.random.default_rng(self.seed)
        return rng.normal(0.0, math.radians(self.assembly_offset_deg), (m.sections, 2))

    def arm(self, m: Manipulator, transport=None):
        """The :class:`~serpentine.simulated_arm.SimulatedArm` with these imperfections."""
        from ..simulated_arm import SimulatedArm

        return SimulatedArm(
            m,
            cable_stiffness=self.cable_stiffness(m),
            section_mass=self.section_mass,
            payload=self.payload,
            backlash=self.backlash,
            assembly_offsets=self.assembly_offsets(m),
            angle_noise=math.radians(self.angle_noise_deg),
            seed=self.seed + 1,
            transport=transport,
        )

    def lines(self, m: Manipulator, samples: int | None = None) -> list[str]:
        """The imperfections in words, for the report (faults within ``samples`` samples)."""
        k = self.cable_stiffness(m)[:, 0]
        off = np.degrees(np.abs(self.assembly_offsets(m)))
        stiff = (
            "rigid"
            if np.isinf(k).all()
            else f"{k[0]:.0f} N/mm (section 1) .. {k[-1]:.0f} N/mm (section {m.sections})"
        )
        faults = ", ".join(
            f"{f.kind} at sample {f.sample}" + (f" for {f.samples} samples" if f.kind == "miso_low" else "")
            for f in self.encoder_faults
            if samples is None or f.sample < samples
        )
        return [
            f"cable elasticity: EA {self.cable_ea:g} N over each cable's free length "
            f"({self.cable_lead_in:g} mm lead-in + the sections it spans): {stiff}; "
            f"sections {self.section_mass:g} kg each, payload {self.payload:g} kg, gravity along -Z",
            f"backlash: {self.backlash:g} mm on every cable drive",
            f"assembly offsets: {self.assembly_offset_deg:g} deg rms per joint axis "
            f"(drawn with seed {self.seed}; largest {off.max():.3f} deg)",
            f"vibration noise: {self.angle_noise_deg:g} deg rms on every joint angle",
            f"encoder noise: {self.encoder_noise_counts:g} counts rms (1 count = {360 / 16384:.4f} deg)",
            f"encoder faults injected: {faults or 'none'}",
        ]
