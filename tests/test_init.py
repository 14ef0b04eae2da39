"""``serpentine init FILE``: the commented manipulator file of a new arm."""

import math
import tomllib

import serpentine as sp
from serpentine.cli import main
from serpentine.manipulator_toml import KEY_NOTES


def test_init_writes_the_commented_prototype_that_reads_back(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    assert main(["init", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {path}: the prototype, 6 sections x 185 mm" in out and "serpentine info" in out
    assert sp.Manipulator.from_toml(path) == sp.Manipulator.prototype()
    text = path.read_text()
    data = tomllib.loads(text)
    # every key is written, and every key has its comment next to it or on the line above
    written = {(t, k) for t, table in data.items() for k in table}
    assert written == {k for k in KEY_NOTES if k != ("joints", "total_bend_limit_deg")}
    lines = text.splitlines()
    for table, key in KEY_NOTES:
        at = next(i for i, line in enumerate(lines) if line.lstrip("# ").startswith(f"{key} = "))
        note = KEY_NOTES[(table, key)].split()[0]
        assert note in lines[at] or any(note in line for line in lines[max(0, at - 3) : at]), key
    assert "# total_bend_limit_deg = " in text  # the optional key, shown commented out
    assert "[encoders]" in text and "zero_offset_counts = 0" in text


def test_to_toml_is_that_file(tmp_path):
    m = sp.Manipulator(
        sections=3, length=[90.0, 120.0, 150.0], total_bend_limit=math.radians(40), encoder_zero=[5] * 6
    )
    text = m.to_toml(tmp_path / "m.toml")
    assert sp.Manipulator.from_toml(tmp_path / "m.toml") == m
    assert "\ntotal_bend_limit_deg = " in text and text.startswith("# serpentine manipulator description")


def test_init_for_another_number_of_sections(tmp_path, capsys):
    path = tmp_path / "ten.toml"
    assert main(["init", str(path), "--sections", "10", "--length", "90"]) == 0
    m = sp.Manipulator.from_toml(path)
    assert m.sections == 10 and list(m.length) == [90.0] * 10
    assert list(m.cable_node_ids) == list(range(1, 31)) and m.feed_node_id == 31
    assert len(m.encoder_order) == 20
    assert "an arm, 10 sections x 90 mm" in capsys.readouterr().out


def test_init_keeps_an_existing_file_unless_forced(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    path.write_text("[arm]\nsections = 4\n")
    assert main(["init", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path} exists" in err and "--force" in err and len(err.strip().splitlines()) == 1
    assert path.read_text() == "[arm]\nsections = 4\n"
    assert main(["init", str(path), "--force"]) == 0
    assert sp.Manipulator.from_toml(path) == sp.Manipulator.prototype()


def test_init_into_a_missing_folder_is_a_usage_error(tmp_path, capsys):
    path = tmp_path / "no" / "arm.toml"
    assert main(["init", str(path)]) == 2
    assert f"FILE {path}: the folder {path.parent} does not exist" in capsys.readouterr().err
