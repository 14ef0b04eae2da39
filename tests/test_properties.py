"""Property-based tests (hypothesis) of the Python-facing invariants: planner steps on random
smooth paths, round trips of the manipulator file and the plan file, every bound of the Python
plan reader from both sides, and the encoder codec. Examples are few and unhurried
(``deadline=None``) so that pytest stays quick; hypothesis shrinks any failure to a small case.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import serpentine as sp
from serpentine import _core
from serpentine import encoders as enc
from serpentine import plan as P

FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
ENCODER_COUNTS = 16384


# -- the planner on random smooth paths ----------------------------------------------------------


def smooth_path(tip, direction, turns, spacing):
    """Targets from `tip` on: each `spacing` mm further, the direction turned by (yaw, pitch) rad
    about the base frame's z and x axes, so the path bends gently and smoothly."""
    points, p, d = [], np.array(tip, dtype=float), np.array(direction, dtype=float)
    for yaw, pitch in turns:
        cz, sz, cx, sx = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
        d = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ d
        d = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]) @ d
        d /= np.linalg.norm(d)
        p = p + spacing * d
        points.append(p)
    return np.array(points)


def distance_to_polyline(path, point):
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", point - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1
    )
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - point, axis=1)))


def within_limits(m, angles, slack=1e-9):
    yaw, pitch = np.abs(angles[:, 0]), np.abs(angles[:, 1])
    ok = np.all(yaw <= m.yaw_limit + slack) and np.all(pitch <= m.pitch_limit + slack)
    if m.total_bend_limit is not None:
        bend = np.arccos(np.clip(np.cos(angles[:, 0]) * np.cos(angles[:, 1]), -1, 1))
        ok = ok and np.all(bend <= m.total_bend_limit + 1e-7)
    return ok


def state_of(p):
    now = p.current
    return (len(p.history), now.base, now.angles.copy(), now.joints.copy(), p.path.shape)


def same_state(a, b):
    return (
        a[0] == b[0]
        and a[1] == b[1]
        and np.array_equal(a[2], b[2])
        and np.array_equal(a[3], b[3])
        and a[4] == b[4]
    )


arms = st.builds(
    lambda n, length, limit, bend: sp.Manipulator(
        sections=n, length=length, yaw_limit=limit, pitch_limit=limit, total_bend_limit=bend
    ),
    st.integers(1, 8),
    st.floats(60.0, 250.0),
    st.floats(0.2, 0.5),
    st.one_of(st.none(), st.floats(0.25, 0.6)),
)


@FAST
@given(
    m=arms,
    lead_in=st.floats(1.0, 50.0),
    curve=st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)),
    wiggle=st.lists(st.tuples(st.floats(-0.01, 0.01), st.floats(-0.01, 0.01)), min_size=10, max_size=60),
    spacing=st.floats(2.0, 20.0),
    step=st.floats(0.5, 8.0),
)
def test_planner_steps_on_random_smooth_paths(m, lead_in, curve, wiggle, spacing, step):
    # A steady turn with a wiggle: gentle enough to follow for a while, steady enough that many
    # paths end in a refusal at some limit, which must leave the planner as it was.
    p = sp.Planner(m)
    p.advance(lead_in)
    turns = [(curve[0] + dy, curve[1] + dp) for dy, dp in wiggle]
    targets = smooth_path(p.current.tip, p.tip_direction, turns, spacing)
    before = state_of(p)
    try:
        new = p.follow(targets, step)
    except sp.PlanningError as e:
        assert e.reason in {"angle_limit", "rail_exit", "stroke", "unreachable", "out_of_reach"}, e
        assert same_state(before, state_of(p)), "a refused follow changed the planner"
        return
    assert new, "the tip moved: at least one step"
    np.testing.assert_array_equal(p.current.tip, targets[-1])  # exactly on the last target
    path = p.path
    lengths = np.asarray(m.length)
    for a in new:
        assert within_limits(m, a.angles), a.angles
        np.testing.assert_allclose(np.linalg.norm(np.diff(a.joints, axis=0), axis=1), lengths, atol=1e-9)
        assert abs(a.joints[0, 0]) < 1e-9 and abs(a.joints[0, 2] - m.base_height) < 1e-9  # on the rail
        assert -1e-9 <= a.base <= m.rail_stroke + 1e-9
    for joint in p.current.joints:
        assert distance_to_polyline(path, joint) < 1e-9


@FAST
@given(
    n=st.integers(2, 8),
    lead_in=st.floats(5.0, 300.0),
    turn=st.floats(math.radians(45), math.radians(80)),
    azimuth=st.floats(0.0, 2 * math.pi),
    straight=st.integers(1, 30),
)
def test_a_follow_refused_after_many_steps_leaves_the_planner_as_it_was(n, lead_in, turn, azimuth, straight):
    m = sp.Manipulator(sections=n, length=1000.0 / n)
    p = sp.Planner(m)
    p.advance(lead_in)
    tip, d = p.current.tip, p.tip_direction
    ahead = [tip + 5.0 * k * d for k in range(1, straight + 1)]
    side = np.array([math.cos(azimuth), 0.0, math.sin(azimuth)])
    leg = 2.0 * m.arm_length / n  # long enough for the distal joint to take the whole corner
    corner = ahead[-1] + leg * (math.cos(turn) * d + math.sin(turn) * side)  # too sharp for any joint
    before = state_of(p)
    with pytest.raises(sp.PlanningError) as refused:
        p.follow(np.array([*ahead, corner]), 5.0)
    assert refused.value.reason == "angle_limit"
    assert refused.value.target == straight  # the straight part was taken, then undone
    assert same_state(before, state_of(p))


# -- the manipulator file ----------------------------------------------------------------------------


@st.composite
def manipulators(draw):
    n = draw(st.integers(1, 8))
    floats = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731
    per = lambda strategy, count: st.one_of(strategy, st.lists(strategy, min_size=count, max_size=count))  # noqa: E731
    ids = draw(st.permutations(range(1, 3 * n + 2)))
    order = draw(st.permutations([f"{j}.{axis}" for j in range(1, n + 1) for axis in ("yaw", "pitch")]))
    return sp.Manipulator(
        sections=n,
        length=draw(per(floats(1.0, 1000.0), n)),
        yaw_limit=draw(per(floats(0.01, 0.5), n)),
        pitch_limit=draw(per(floats(0.01, 0.5), n)),
        total_bend_limit=draw(st.one_of(st.none(), floats(0.05, 0.7))),
        cable_phase=draw(st.lists(floats(-7.0, 7.0), min_size=n, max_size=n)),
        rail_stroke=draw(floats(1.0, 5000.0)),
        base_height=draw(floats(-500.0, 500.0)),
        cable_lead=draw(floats(0.5, 20.0)),
        feed_lead=draw(floats(0.5, 40.0)),
        counts_per_rev=draw(st.integers(100, 1 << 20)),
        cable_direction=draw(per(st.sampled_from([1, -1]), 3 * n)),
        feed_direction=draw(st.sampled_from([1, -1])),
        cable_node_ids=list(ids[: 3 * n]),
        feed_node_id=ids[3 * n],
        cable_max_velocity=draw(floats(0.5, 100.0)),
        feed_max_velocity=draw(floats(0.5, 200.0)),
        encoder_order=list(order),
        encoder_zero=draw(per(st.integers(0, ENCODER_COUNTS - 1), 2 * n)),
    )


def assert_same_arm(a, b):
    ka, kb = a.keywords(), b.keywords()
    assert ka.keys() == kb.keys()
    for key in ka:
        x, y = ka[key], kb[key]
        if key == "encoder_order" or x is None or y is None:
            assert x == y, key
        else:
            np.testing.assert_allclose(
                np.asarray(y, dtype=float), np.asarray(x, dtype=float), rtol=1e-11, err_msg=key
            )


@FAST
@given(m=manipulators())
def test_the_manipulator_file_round_trips(m, tmp_path_factory):
    path = tmp_path_factory.mktemp("arm") / "arm.toml"
    text = m.to_toml(path)
    back = sp.Manipulator.from_toml(path)
    assert_same_arm(m, back)
    assert back.to_toml() == text  # and the file is a fixed point after one trip


# -- the plan file -----------------------------------------------------------------------------------


def random_walk(m, seed, steps, angle_step, feed_step):
    rng = np.random.default_rng(seed)
    limits = np.column_stack([m.yaw_limit, m.pitch_limit])
    q, base, angles, bases = np.zeros((m.sections, 2)), 0.0, [], []
    for _ in range(steps):
        angles.append(q.copy())
        bases.append(base)
        q = np.clip(q + angle_step * rng.uniform(-1, 1, q.shape), -0.9 * limits, 0.9 * limits)
        base = min(base + feed_step * rng.uniform(0, 1), m.rail_stroke)
    return np.array(angles), np.array(bases)


plans = st.builds(
    lambda n, seed, steps, angle_step, feed_step, tolerance: (
        sp.Manipulator(sections=n, length=120.0, feed_direction=-1 if seed % 2 else 1),
        *random_walk(sp.Manipulator(sections=n, length=120.0), seed, steps, angle_step, feed_step),
        tolerance,
    ),
    st.integers(1, 6),
    st.integers(0, 2**31),
    st.integers(1, 12),
    st.floats(0.0, 0.05),
    st.floats(0.0, 20.0),
    st.sampled_from([1e-4, 1e-3, 2e-3, 0.1]),
)


@FAST
@given(plan=plans)
def test_the_plan_file_round_trips(plan, tmp_path_factory):
    m, angles, base, tolerance = plan
    path = tmp_path_factory.mktemp("plan") / "walk.plan"
    written = P.write_plan(path, m, (angles, base), end_tolerance=tolerance)
    text = path.read_text()
    back = P.read_plan(path, expected=m)
    for name in ("duration", "target", "velocity", "acceleration", "base", "angles"):
        np.testing.assert_array_equal(getattr(back, name), getattr(written, name), err_msg=name)
    np.testing.assert_array_equal(
        back.angles.reshape(angles.shape[0], -1), angles.reshape(angles.shape[0], -1)
    )
    assert back.limits.end_tolerance == tolerance
    assert P.format_plan(back) == text
    error, _ = _core.read_plan_text(text)  # and the C++ reader agrees
    assert error is None, error


class StepLines:
    """A plan's text with one word of one step line replaced."""

    def __init__(self, text):
        self.lines = text.split("\n")
        self.first = next(i for i, line in enumerate(self.lines) if line.startswith("columns = ")) + 1
        self.columns = self.lines[self.first - 1].split()[2:]

    def word(self, step, column):
        return self.lines[self.first + step].split()[self.columns.index(column)]

    def edit(self, step, column, value):
        words = self.lines[self.first + step].split()
        words[self.columns.index(column)] = value
        lines = list(self.lines)
        lines[self.first + step] = " ".join(words)
        return "\n".join(lines)


def refused_field(text):
    try:
        P.parse_plan(text, verify_arrangements=False)
    except P.PlanFileError as e:
        return e.field, e.reason
    return None, ""


@pytest.fixture(scope="module")
def walk_plan():
    m = sp.Manipulator(sections=3, length=150.0)
    angles, base = random_walk(m, 7, 10, 0.03, 10.0)
    plan = P.plan_motion(m, (angles, base))
    return plan, StepLines(P.format_plan(plan))


@FAST
@given(data=st.data())
def test_every_bound_of_the_python_reader_from_both_sides(walk_plan, data):
    plan, lines = walk_plan
    m, lim = plan.manipulator, plan.limits
    step = data.draw(st.integers(1, plan.steps - 1), label="step")
    axis = data.draw(st.integers(0, m.axes - 1), label="axis")
    for column, top in (("velocity", lim.max_velocity[axis]), ("acceleration", lim.max_acceleration[axis])):
        field = f"{column}[{axis}]"
        at, reason = refused_field(lines.edit(step, field, str(int(top))))
        assert not (at == field and "(the drive limit)" in reason), reason
        assert refused_field(lines.edit(step, field, str(int(top) + 1)))[0] == field
        assert refused_field(lines.edit(step, field, "-1"))[0] == field
    for value in (0.0, m.rail_stroke):
        assert refused_field(lines.edit(step, "base_mm", repr(value)))[0] is None
    for value in (-1e-6, m.rail_stroke + 1e-6, 2 * m.rail_stroke):
        assert refused_field(lines.edit(step, "base_mm", repr(value)))[0] == "base_mm"
    # The end of the step: half a tolerance late is fine, two tolerances late is not.
    d = plan.target[step] - plan.target[step - 1]
    ends = _core.profile_durations(d, plan.velocity[step], plan.acceleration[step])
    last = float(np.max(ends))
    tolerance = lim.end_tolerance
    _, reason = refused_field(lines.edit(step, "duration_s", f"{last - 0.5 * tolerance:.6f}"))
    assert "after the step's" not in reason
    for late in (2.0, 20.0):
        field, reason = refused_field(lines.edit(step, "duration_s", f"{last - late * tolerance:.6f}"))
        assert field is not None and field.startswith("velocity[") and "after the step's" in reason


# -- the encoder codec ------------------------------------------------------------------------------


@st.composite
def chains(draw):
    n = draw(st.integers(1, 6))
    order = draw(st.permutations([f"{j}.{axis}" for j in range(1, n + 1) for axis in ("yaw", "pitch")]))
    zero = draw(st.lists(st.integers(0, ENCODER_COUNTS - 1), min_size=2 * n, max_size=2 * n))
    directions = draw(st.lists(st.sampled_from([1, -1]), min_size=2 * n, max_size=2 * n))
    m = sp.Manipulator(sections=n, encoder_order=list(order), encoder_zero=zero)
    return enc.EncoderChain(m, directions=directions, max_jump=math.inf)


@FAST
@given(chain=chains(), data=st.data())
def test_encoder_counts_decode_and_encode_back(chain, data):
    counts = data.draw(
        st.lists(st.integers(0, ENCODER_COUNTS - 1), min_size=chain.devices, max_size=chain.devices)
    )
    assume(any(counts))  # an all-zero window is a MISO stuck low, refused as such
    miso = _core.encoders.chain_commands([_core.encoders.response_word(c) for c in counts])
    angles = chain.decode(miso)
    assert np.all(angles > -math.pi) and np.all(angles <= math.pi)
    np.testing.assert_allclose(chain.counts(angles), counts, atol=1e-9)
    # Every word on the wire has even parity, and any one flipped bit is caught.
    words = chain.words(miso)
    assert all(_core.encoders.has_even_parity(w) for w in words)
    device = data.draw(st.integers(0, chain.devices - 1))
    bit = data.draw(st.integers(0, 15))
    flipped = list(words)
    flipped[device] ^= 1 << bit
    with pytest.raises(enc.EncoderFault) as fault:
        chain.decode(_core.encoders.chain_commands(flipped))
    assert fault.value.reason == "bad_parity"
    assert fault.value.device == device


@FAST
@given(word=st.integers(0, 0xFFFF))
def test_with_parity_makes_every_word_even_and_keeps_its_low_bits(word):
    w = _core.encoders.with_parity(word)
    assert _core.encoders.has_even_parity(w)
    assert w & 0x7FFF == word & 0x7FFF
