import math

import numpy as np
import pytest

import serpentine as sp
from serpentine import _core


def test_prototype_is_the_papers_arm(prototype):
    m = prototype
    assert m.sections == 6 and m.axes == 19
    assert np.all(m.length == 185.0)
    assert np.allclose(m.yaw_limit, math.radians(30)) and np.allclose(m.pitch_limit, math.radians(30))
    assert m.cable_radius == 25.0 and m.disc_offset == 10.0
    assert m.rail_stroke == 1500.0
    assert list(m.node_ids) == list(range(1, 20))
    # section k, cable i -> node 3(k-1)+i+1
    assert m.cable_node_ids[3 * (5 - 1) + 2] == 3 * (5 - 1) + 2 + 1
    assert math.isclose(m.cable_angle(2, 0) - m.cable_angle(1, 0), math.radians(120 / 6))
    assert math.isclose(m.cable_angle(3, 2) - m.cable_angle(3, 1), math.radians(120))
    assert len(m.encoder_order) == 12 and m.encoder_order[3] == (2, "pitch")


def test_keywords_with_defaults():
    m = sp.Manipulator(sections=10, length=185.0)
    assert m.sections == 10 and m.axes == 31 and m.arm_length == 1850.0
    m = sp.Manipulator(sections=3, length=[100.0, 90.0, 80.0], yaw_limit=[0.2, 0.3, 0.4])
    assert list(m.length) == [100.0, 90.0, 80.0]
    assert m.angle_limits.shape == (3, 2)


def test_is_immutable(prototype):
    with pytest.raises(AttributeError):
        prototype.sections = 3
    with pytest.raises(ValueError):
        prototype.length[0] = 1.0


def test_toml_round_trip(tmp_path):
    m = sp.Manipulator(
        sections=4,
        length=[180.0, 170.5, 160.0, 150.0],
        yaw_limit=0.4,
        pitch_limit=[0.3, 0.4, 0.5, 0.2],
        total_bend_limit=0.6,
        base_height=55.0,
        cable_direction=[1, -1] * 6,
        feed_direction=-1,
        encoder_zero=list(range(100, 108)),
        encoder_order=[
            (4, "pitch"),
            (4, "yaw"),
            (3, "pitch"),
            (3, "yaw"),
            (2, "pitch"),
            (2, "yaw"),
            (1, "pitch"),
            (1, "yaw"),
        ],
    )
    path = tmp_path / "arm.toml"
    text = m.to_toml(path)
    assert "[joints]" in text and "yaw_limit_deg" in text
    back = sp.Manipulator.from_toml(path)
    assert back.to_dict() == m.to_dict()  # the file holds degrees to 12 digits
    assert np.allclose(back.pitch_limit, m.pitch_limit, rtol=1e-12)
    assert back.to_toml() == text
    assert back.encoder_order == m.encoder_order


def test_prototype_round_trip(tmp_path):
    path = tmp_path / "p.toml"
    sp.Manipulator.prototype().to_toml(path)
    assert sp.Manipulator.from_toml(path).to_dict() == sp.Manipulator.prototype().to_dict()


def test_equality_pickle_and_hash_are_exact():
    import pickle

    m = sp.Manipulator(yaw_limit=0.4)
    back = pickle.loads(pickle.dumps(m))
    assert back == m and hash(back) == hash(m) and np.array_equal(back.yaw_limit, m.yaw_limit)
    assert sp.Manipulator(yaw_limit=0.4 + 1e-13) != m


def test_limits_must_stay_clear_of_the_disc_contact():
    # discs touch at a bend of 2 atan(h/r): 43.6 deg for the prototype, 18.9 deg with r = 60 mm
    with pytest.raises(
        sp.ManipulatorError, match=r"disc contact 2 atan\(disc_offset / cable_radius\) = 18.92"
    ):
        sp.Manipulator(sections=1, cable_radius=60.0)
    sp.Manipulator(sections=1, cable_radius=60.0, yaw_limit=0.15, pitch_limit=0.15)
    sp.Manipulator(sections=1, cable_radius=60.0, total_bend_limit=0.3)  # the bend limit decides


def test_partial_file_takes_defaults(tmp_path):
    path = tmp_path / "a.toml"
    path.write_text("[arm]\nsections = 10\nlength_mm = 90\n")
    m = sp.Manipulator.from_toml(path)
    assert m.sections == 10 and np.all(m.length == 90.0) and m.rail_stroke == 1500.0


@pytest.mark.parametrize(
    "text, key, words",
    [
        ("[arm]\nsections = 0\n", "[arm] sections", "1 <= value"),
        ("[arm]\nsections = 2.5\n", "[arm] sections", "whole number"),
        ("[arm]\nlength_mm = -3\n", "[arm] length_mm", "> 0"),
        ("[arm]\nsections = 2\nlength_mm = [1.0, 2.0, 3.0]\n", "[arm] length_mm", "2 values"),
        ("[joints]\nyaw_limit_deg = 95\n", "[joints] yaw_limit_deg", "0 < value < 90 deg"),
        ('[joints]\npitch_limit_deg = "x"\n', "[joints] pitch_limit_deg", "a number"),
        ("[cables]\nradius_mm = 0\n", "[cables] radius_mm", "> 0"),
        ("[drives]\ncable_direction = 2\n", "[drives] cable_direction", "+1 or -1"),
        ("[drives]\nfeed_node_id = 5\n", "feed_node_id", "every node id used once"),
        ('[encoders]\norder = ["1.yaw"]\n', "[encoders] order", "12 entries"),
        ("[encoders]\nzero_offset_counts = 20000\n", "[encoders] zero_offset_counts", "16383"),
        ("[arm]\nsection = 3\n", "[arm] section", "one of the keys"),
        ("[wheels]\nn = 3\n", "[wheels]", "one of the tables"),
        ("[arm\n", "<file>", "valid TOML"),
    ],
)
def test_bad_file_names_key_value_and_allowed(tmp_path, text, key, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(sp.ManipulatorError) as err:
        sp.Manipulator.from_toml(path)
    message = str(err.value)
    assert str(path) in message and key in message and words in message, message
    assert isinstance(err.value, ValueError)


def test_missing_file(tmp_path):
    with pytest.raises(sp.ManipulatorError, match="readable file"):
        sp.Manipulator.from_toml(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"sections": -1}, "sections"),
        ({"length": float("nan")}, "length"),
        ({"sections": 2, "length": [1.0, 0.0]}, "length[1]"),
        ({"yaw_limit": 2.0}, "yaw_limit"),
        ({"total_bend_limit": -0.1}, "total_bend_limit"),
        ({"counts_per_rev": 0}, "counts_per_rev"),
        ({"feed_direction": 0}, "feed_direction"),
        ({"cable_node_ids": [0] * 18}, "cable_node_ids[0]"),
        ({"encoder_order": [(7, "yaw")] * 12}, "encoder_order[0]"),
        ({"encoder_order": [(1, "yaw")] * 12}, "encoder_order"),
        ({"spi_frequency": True}, "spi_frequency"),
    ],
)
def test_bad_keyword_names_the_field(kwargs, field):
    with pytest.raises(sp.ManipulatorError) as err:
        sp.Manipulator(**kwargs)
    assert err.value.field == field
    assert str(err.value).startswith(field)


def test_thousand_sections_work():
    m = sp.Manipulator(sections=1000, length=10.0)
    q = np.zeros((1000, 2))
    assert sp.forward_kinematics(m, q)[-1, 1] == pytest.approx(10000.0)


def test_the_description_is_the_cpp_model_drives_and_encoders_included(tmp_path):
    # one set of rules: the C++ model holds every key, and the C++ loader reads the file itself
    m = sp.Manipulator(
        sections=2,
        cable_max_velocity=30.0,
        feed_max_acceleration=250.5,
        encoder_order=[(2, "pitch"), (2, "yaw"), (1, "pitch"), (1, "yaw")],
        encoder_zero=[1, 2, 3, 4],
        encoder_period=0.01,
        spi_frequency=2e6,
    )
    assert m.model.speeds == (30.0, 100.0, 50.0, 250.5)
    assert list(m.model.encoder_joint) == [2, 2, 1, 1] and list(m.model.encoder_axis) == [1, 0, 1, 0]
    assert list(m.model.encoder_zero) == [1, 2, 3, 4] and m.model.encoder_period == 0.01
    path = tmp_path / "arm.toml"
    m.to_toml(path)
    model, error = _core.read_model_file(str(path))
    assert error is None and model.speeds == m.model.speeds and model.spi_frequency == 2e6
    assert _core.model_toml(model) == path.read_text()


def test_a_plan_carries_the_whole_description(tmp_path):
    from serpentine import plan as P

    m = sp.Manipulator(encoder_zero=list(range(12)), encoder_period=0.02, feed_max_velocity=40.0)
    path = tmp_path / "p.plan"
    P.write_plan(path, m, (np.zeros((1, 6, 2)), np.zeros(1)))
    back = P.read_plan(path).manipulator
    assert back == m and list(back.model.encoder_zero) == list(range(12))
    assert back.model.speeds[2] == 40.0
