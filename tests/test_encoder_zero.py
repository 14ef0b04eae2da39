"""Zero offsets of a straight arm: measured through the real sampler, written into the file."""

import numpy as np
import pytest

import serpentine as sp
from serpentine.cli import main
from serpentine.encoder_zero import (
    OUTLIER_COUNTS,
    ZeroingError,
    measure_zero_offsets,
    write_zero_offsets,
)
from serpentine.encoders import EncoderChain, SimulatedTransport

# Known mountings, some near the wrap of the 14-bit circle (a noisy reading of 0 is 16383 too).
OFFSETS = [0, 16383, 8192, 1, 123, 4567, 16000, 250, 9000, 12000, 3, 16380]


class _Clock:
    """Simulated time that the sampler's sleep advances, so no test waits for the period."""

    def __init__(self):
        self.ns = 0

    def __call__(self):
        return self.ns

    def sleep(self, seconds):
        self.ns += round(seconds * 1e9)


def _straight_arm(offsets, noise=1.0):
    chips = sp.Manipulator(encoder_zero=offsets)
    transport = SimulatedTransport(EncoderChain(chips), noise_counts=noise)
    transport.set_joint_angles(np.zeros((chips.sections, 2)))
    return transport


def _measure(transport, samples=40, m=None):
    clock = _Clock()
    return measure_zero_offsets(
        m or sp.Manipulator.prototype(), transport, samples, clock=clock, sleep=clock.sleep
    )


def test_the_simulated_chain_gives_its_offsets_back():
    result = _measure(_straight_arm(OFFSETS))
    assert result.offsets.tolist() == OFFSETS
    assert result.accepted == result.samples == 40 and result.rejected == {}
    assert np.all(result.spread < 2.0)


class _Faulty:
    """A transport whose chain answers with MISO stuck low for some exchanges, and whose arm is
    knocked out of straight (by more than the outlier bound) for some others."""

    def __init__(self, transport, low, knocked):
        self.inner, self.low, self.knocked, self.exchanges = transport, low, knocked, 0

    def exchange(self, mosi):
        k = self.exchanges
        self.exchanges += 1
        n = self.inner.chain.joints
        bend = np.zeros((n, 2))
        if k in self.knocked:
            bend[2, 1] = 4 * OUTLIER_COUNTS * sp.encoders.COUNT
        self.inner.set_joint_angles(bend)
        answer = self.inner.exchange(mosi)
        return bytes(len(answer)) if k in self.low else answer

    def close(self):
        pass


def test_bad_samples_are_rejected_and_do_not_move_the_offsets():
    # two exchanges per sample (three on a diagnostics sample): 40 samples take 83 exchanges
    transport = _Faulty(_straight_arm(OFFSETS), low=set(range(20, 30)), knocked=set(range(50, 58)))
    result = _measure(transport, samples=40)
    assert result.offsets.tolist() == OFFSETS
    assert result.rejected == {"miso_stuck_low": 5, "not_at_rest": 4}
    assert result.accepted == 40 - 9


def test_too_few_usable_samples_are_refused_in_words():
    transport = _Faulty(_straight_arm(OFFSETS), low=set(range(0, 10_000)), knocked=set())
    with pytest.raises(ZeroingError, match=r"only 0 of 20 samples were usable \(miso_stuck_low 20\)"):
        _measure(transport, samples=20)


COMMENTED = """\
# our arm, measured 2026-12-01
[arm]
sections = 6   # six of them

[encoders]
order = ["1.yaw", "1.pitch", "2.yaw", "2.pitch", "3.yaw", "3.pitch",
         "4.yaw", "4.pitch", "5.yaw", "5.pitch", "6.yaw", "6.pitch"]  # nearest MOSI first
zero_offset_counts = 0       # raw reading at zero angle
period_s = 0.05
"""


def test_writing_keeps_every_other_line_and_comment(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(COMMENTED)
    old = write_zero_offsets(path, OFFSETS)
    assert old == "0"  # the value, without its comment
    text = path.read_text()
    assert sp.Manipulator.from_toml(path).encoder_zero.tolist() == OFFSETS
    changed = [(a, b) for a, b in zip(COMMENTED.splitlines(), text.splitlines(), strict=True) if a != b]
    assert len(changed) == 1 and changed[0][0].startswith("zero_offset_counts = 0")
    assert changed[0][1].startswith(f"zero_offset_counts = [{OFFSETS[0]}, ")
    assert "# raw reading at zero angle" in changed[0][1]


def test_writing_into_a_file_without_the_table(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text("# lengths only\n[arm]\nlength_mm = 150.0\n")
    assert write_zero_offsets(path, OFFSETS) == "none (the prototype's 0)"
    m = sp.Manipulator.from_toml(path)
    assert m.encoder_zero.tolist() == OFFSETS and m.length[0] == 150.0
    assert path.read_text().startswith("# lengths only\n[arm]\nlength_mm = 150.0\n")


def test_cli_zero_records_the_offsets_in_the_file(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    assert main(["init", str(path)]) == 0
    before = path.read_text()
    argv = ["encoders", "--zero", "--manipulator", str(path), "--period", "0.001", "-n", "20"]
    assert main([*argv, "--sim-zero", *map(str, OFFSETS)]) == 0
    out = capsys.readouterr().out
    assert sp.Manipulator.from_toml(path).encoder_zero.tolist() == OFFSETS
    assert f"wrote {path}: [encoders] zero_offset_counts = [{', '.join(map(str, OFFSETS))}] (was 0)" in out
    assert "20 samples, 20 averaged, 0 rejected" in out
    # the template's comments and every other line are still there
    after = path.read_text().splitlines()
    kept = [line for line in before.splitlines() if not line.startswith("zero_offset_counts")]
    assert [line for line in after if not line.startswith("zero_offset_counts")] == kept


def test_cli_zero_needs_a_file_to_write(tmp_path, capsys):
    assert main(["encoders", "--zero"]) == 2
    assert "--manipulator FILE" in capsys.readouterr().err
    assert main(["encoders", "--sim-zero", "5"]) == 2
    assert "--sim-zero belongs to --zero" in capsys.readouterr().err
