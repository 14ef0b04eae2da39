"""Measured against ideal: the analysis recovers errors injected into a simulated run."""

import math

import numpy as np
import pytest

import serpentine as sp
from serpentine import measured, scenarios
from serpentine.demo import EncoderFault, Imperfections, run_demo
from serpentine.encoders import COUNT, read_encoder_log

PERFECT = dict(
    cable_ea=math.inf,
    backlash=0.0,
    assembly_offset_deg=0.0,
    angle_noise_deg=0.0,
    encoder_noise_counts=0.0,
    encoder_faults=(),
)


@pytest.fixture(scope="module")
def helix():
    planner, _ = scenarios.get("helix").run()
    return scenarios.get("helix").manipulator, planner.history[:41]


def _samples(history, phases=(0.25, 0.5, 1.0)):
    """Sample positions through the steps: (step, feed, planned angles there)."""
    angles = np.array([a.angles for a in history])
    base = np.array([a.base for a in history])
    rows = [(0, base[0], angles[0])]
    for s in range(1, len(history)):
        for p in phases:
            rows.append((s, (1 - p) * base[s - 1] + p * base[s], (1 - p) * angles[s - 1] + p * angles[s]))
    step, feed, q = zip(*rows, strict=True)
    return np.array(step), np.array(feed), np.array(q)


def _direct_position_errors(m, actual, ideal, feed):
    return np.linalg.norm(
        sp.forward_kinematics(m, actual, feed)[:, 1:] - sp.forward_kinematics(m, ideal, feed)[:, 1:],
        axis=-1,
    )


def test_offsets_give_exactly_the_angle_and_position_errors_computed_directly(helix):
    m, history = helix
    step, feed, q = _samples(history)
    offsets = np.random.default_rng(3).normal(0.0, math.radians(0.4), (m.sections, 2))
    run = measured.compare(m, history, q + offsets, feed, step=step)
    np.testing.assert_allclose(run.ideal_angles, q, atol=1e-12)
    np.testing.assert_allclose(run.angle_error, np.broadcast_to(offsets, q.shape), atol=1e-12)
    direct = np.array(
        [
            np.linalg.norm(
                sp.forward_kinematics(m, a + offsets, f)[1:] - sp.forward_kinematics(m, a, f)[1:], axis=1
            )
            for a, f in zip(q, feed, strict=True)
        ]
    )
    np.testing.assert_allclose(run.position_error, direct, atol=1e-9)
    e = run.errors()
    np.testing.assert_allclose(e.max, direct.max(axis=0), atol=1e-9)
    np.testing.assert_allclose(e.mean_angle_error, offsets, atol=1e-12)
    # the feed alone finds the same steps, the base never moving back
    again = measured.compare(m, history, q + offsets, feed)
    np.testing.assert_allclose(again.position_error, run.position_error, atol=1e-9)
    np.testing.assert_allclose(again.step, run.step, atol=1e-12)


def test_plan_position_is_the_progress_through_the_step(helix):
    m, history = helix
    step, feed, q = _samples(history, phases=(0.5,))
    run = measured.compare(m, history, q, feed, step=step)
    np.testing.assert_allclose(run.step[1:], np.arange(len(history) - 1) + 0.5, atol=1e-9)
    np.testing.assert_allclose(run.position_error, 0.0, atol=1e-9)


def test_rejected_samples_are_left_out_and_counted(helix):
    m, history = helix
    step, feed, q = _samples(history)
    measured_q = q + 0.01
    status = ["ok"] * len(q)
    status[5] = "bad_parity"  # rejected, but with angles: must still not be used
    measured_q[5] += 1.0
    status[9] = "miso_stuck_low"
    measured_q[9] = np.nan
    measured_q[12, 2, 1] = np.nan  # marked ok but not whole: not trusted either
    run = measured.compare(m, history, measured_q, feed, status=status, step=step)
    assert run.rejections() == {"bad_parity": 1, "miso_stuck_low": 1, "missing": 1}
    assert not run.ok[[5, 9, 12]].any() and run.ok.sum() == len(q) - 3
    assert np.isnan(run.position_error[[5, 9, 12]]).all()
    e = run.errors()
    assert np.all(np.isfinite(e.max)) and np.all(e.max < 100)  # the 1 rad sample is not in it
    np.testing.assert_allclose(e.max_angle_error, 0.01, atol=1e-12)
    rows = measured.summary_rows(run)
    assert [r["section"] for r in rows] == list(range(1, m.sections + 1))
    numbers = measured.summary_dict(run)
    assert numbers["accepted"] == len(q) - 3 and numbers["rejected"]["bad_parity"] == 1


def test_no_accepted_sample_is_an_error(helix):
    m, history = helix
    step, feed, q = _samples(history)
    with pytest.raises(sp.InputError, match="none of the"):
        measured.compare(m, history, q, feed, status=["stale_device"] * len(q), step=step)


def test_bad_shapes_are_refused(helix):
    m, history = helix
    step, feed, q = _samples(history)
    with pytest.raises(sp.InputError, match=r"expected shape \(K, 6, 2\)"):
        measured.compare(m, history, q[:, :5], feed)
    with pytest.raises(sp.InputError, match="feed: expected shape"):
        measured.compare(m, history, q, feed[:-1])
    with pytest.raises(sp.InputError, match="step: expected values"):
        measured.compare(m, history, q, feed, step=step + 100)


def test_a_plan_moving_back_needs_the_steps(helix):
    m, history = helix
    base = np.array([0.0, 5.0, 2.0])
    with pytest.raises(sp.InputError, match="moves backwards"):
        measured.locate_steps(base, [1.0])


def test_summary_table_text_and_markdown(helix):
    m, history = helix
    step, feed, q = _samples(history)
    run = measured.compare(m, history, q + 0.001, feed, step=step)
    text = measured.format_summary_table(measured.summary_rows(run))
    assert len(text) == m.sections + 1 and "max mm" in text[0] and text[1].split()[0] == "1"
    md = measured.format_summary_table(measured.summary_rows(run), markdown=True)
    assert md[0].startswith("| section |") and md[1].startswith("|---:") and len(md) == m.sections + 2


def test_drive_log_round_trip_and_errors(tmp_path, prototype):
    t = np.array([0.0, 0.05, 0.1])
    positions = np.arange(3 * prototype.axes).reshape(3, prototype.axes) * 7 - 30
    path = measured.write_drive_log(tmp_path / "drives.csv", prototype, t, [0, 1, 1], positions)
    log = measured.read_drive_log(path)
    np.testing.assert_array_equal(log.positions, positions)
    np.testing.assert_allclose(log.t, t)
    assert log.step.tolist() == [0, 1, 1] and log.node_ids == tuple(range(1, 20))
    bad = tmp_path / "bad.csv"
    bad.write_text(path.read_text().replace("0.050000000,1,", "0.050000000,1,x,"))
    with pytest.raises(sp.InputError, match=r"bad.csv:5: expected 21 fields"):
        measured.read_drive_log(bad)
    bad.write_text("t_s,step\n")
    with pytest.raises(sp.InputError, match="bad.csv:1"):
        measured.read_drive_log(bad)


# -- through the whole pipeline: drives (counts), simulated arm, encoder chain, sampler, logs ----


def _pipeline(tmp_path, steps=20, **changes):
    imp = Imperfections(**{**PERFECT, **changes})
    result = run_demo(
        tmp_path, executor="ideal-drives", steps=steps, imperfections=imp, progress=False, figures=False
    )
    return result, imp


def test_pipeline_recovers_assembly_offsets_to_an_encoder_count(tmp_path):
    result, imp = _pipeline(tmp_path, assembly_offset_deg=0.5)
    run = result.run
    m = run.manipulator
    offsets = imp.assembly_offsets(m)
    assert run.ok.all()
    # quantisation: the chip rounds to the nearest count; mid-step the axes are not in
    # proportion to the feed (whole-number positions, and in continuous motion each axis' own
    # velocity-continuous curve between set-points: the demo's 0.035 mm joint deviation), so the
    # arm is up to ~3e-4 rad from the blend of the two arrangements the feed implies; the mean
    # over the run is within ~1e-4 rad of it
    half = COUNT / 2 + 1e-4
    assert np.abs(run.angle_error - offsets).max() <= half + 2e-4
    np.testing.assert_allclose(run.errors().mean_angle_error, offsets, atol=half)
    # position errors as computed directly from the true offset angles, within what a half
    # count on every joint axis can move each joint point
    direct = _direct_position_errors(m, run.ideal_angles + offsets, run.ideal_angles, run.feed)
    lever = np.array([sum(2 * m.length[i:j].sum() for i in range(j)) for j in range(1, m.sections + 1)])
    assert np.all(np.abs(run.position_error - direct) <= half * lever)
    assert direct.max() > 10 * (half * lever).max() / m.sections  # the test means something
    # the analysis read back from the files is the one the demo made
    again = measured.from_logs(result.files["plan"], result.files["encoder log"], result.files["drive log"])
    np.testing.assert_allclose(again.position_error, run.position_error)
    log = read_encoder_log(result.files["encoder log"])
    np.testing.assert_allclose(sp.encoders.estimate_angle_offsets(log), offsets, atol=half)


def test_pipeline_elasticity_errors_grow_from_section_1_to_the_tip(tmp_path):
    result, _ = _pipeline(tmp_path, cable_ea=2.2e5)
    e = result.run.errors()
    assert np.all(np.diff(e.max) > 0), e.max
    assert np.all(np.diff(e.final) > 0), e.final
    assert e.max[-1] > 1.0  # mm: the weight of the arm is felt
    tip_z = result.run.measured_joints[:, -1, 2] - result.run.ideal_joints[:, -1, 2]
    assert np.nanmax(tip_z) < 0  # and it sags


def test_pipeline_perfect_arm_measures_no_error(tmp_path):
    result, _ = _pipeline(tmp_path, steps=10)
    run = result.run
    assert np.nanmax(np.abs(run.angle_error)) <= COUNT / 2 + 1e-4
    assert run.errors().max[-1] < 1.0
    # A noiseless chain with zero offsets reads all-zero words while the arm is straight, which
    # the codec cannot tell from a MISO held low: those samples (the very start) are rejected.
    bad = ~run.ok
    assert set(run.rejections()) <= {"miso_stuck_low"}
    assert np.all(np.abs(run.ideal_angles[bad]) < COUNT / 2)


def test_pipeline_is_robust_to_rejected_samples(tmp_path):
    faults = (EncoderFault(sample=20, kind="miso_low", samples=3), EncoderFault(sample=31, kind="bit_flip"))
    result, _ = _pipeline(tmp_path, steps=15, assembly_offset_deg=0.3, encoder_faults=faults)
    run = result.run
    assert run.rejections() == {"miso_stuck_low": 3}  # the flipped bit is read again and recovered
    assert not run.ok[20:23].any() and run.ok[23:].all()
    assert np.isfinite(run.errors().max).all()
    assert result.summary["measured"]["rejected"] == {"miso_stuck_low": 3}
