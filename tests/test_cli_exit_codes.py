"""Every ``serpentine`` subcommand ends the same way on bad input: one line on stderr naming the
path or key at fault, exit 2 for a usage error (a bad argument, an output path that cannot be
written) and 1 for an invalid input file (manipulator TOML, plan, CSV of points)."""

import re

import pytest

from serpentine.cli import EXIT_INVALID_INPUT, EXIT_USAGE, build_parser, main


def _one_line_error(err: str, *words: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("serpentine ") and ": error: " in lines[0], err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, err)


@pytest.fixture
def bad_toml(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text("[joints]\nyaw_limit_deg = 120\n")
    return path


@pytest.mark.parametrize(
    "command",
    [
        ["info", "{toml}"],
        ["urdf", "{toml}", "-o", "-"],
        ["encoders", "--manipulator", "{toml}", "-n", "1"],
        ["follow", "helix", "--manipulator", "{toml}"],
    ],
    ids=lambda c: c[0],
)
def test_an_invalid_manipulator_file_exits_1(command, bad_toml, capsys):
    argv = [str(bad_toml) if w == "{toml}" else w for w in command]
    assert main(argv) == EXIT_INVALID_INPUT == 1
    _one_line_error(capsys.readouterr().err, str(bad_toml), "[joints] yaw_limit_deg = 120")


def test_an_invalid_plan_file_exits_1(tmp_path, capsys):
    pytest.importorskip("can")
    plan = tmp_path / "bad.plan"
    plan.write_text("serpentine-plan 99\n")
    assert main(["run", str(plan), "--simulate", "--no-progress"]) == 1
    _one_line_error(capsys.readouterr().err, str(plan))


def test_an_invalid_csv_of_points_exits_1(tmp_path, capsys):
    points = tmp_path / "points.csv"
    points.write_text("x,y,z\n0,950,zero\n")
    assert main(["follow", str(points)]) == 1
    _one_line_error(capsys.readouterr().err, f"{points}:2")


def test_a_missing_input_file_exits_1(tmp_path, capsys):
    missing = tmp_path / "nowhere.toml"
    assert main(["info", str(missing)]) == 1
    _one_line_error(capsys.readouterr().err, str(missing))


def test_bad_arguments_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["table", "--limits", "ten"])
    assert exc.value.code == EXIT_USAGE == 2
    with pytest.raises(SystemExit) as exc:
        main(["demo", "--no-such-option"])
    assert exc.value.code == 2
    capsys.readouterr()
    assert main(["run", "plan.plan"]) == 2  # neither --simulate nor --bus
    _one_line_error(capsys.readouterr().err, "--simulate")


def test_demo_into_an_existing_file_is_a_usage_error(tmp_path, capsys):
    out = tmp_path / "report.txt"
    out.write_text("not a folder\n")
    assert main(["demo", "--out", str(out), "--quick", "--no-progress"]) == 2
    _one_line_error(capsys.readouterr().err, f"--out {out}", "is a file")
    assert out.read_text() == "not a folder\n"


@pytest.mark.parametrize("where", ["under-a-file", "proc"])
def test_demo_into_an_unwritable_place_is_a_usage_error(tmp_path, where, capsys):
    if where == "proc":
        out = "/proc/serpentine-report"  # not even root can make a folder there
    else:
        (tmp_path / "file").write_text("")
        out = str(tmp_path / "file" / "report")
    assert main(["demo", "--out", out, "--quick", "--no-progress"]) == 2
    _one_line_error(capsys.readouterr().err, f"--out {out}", "cannot make the folder")


def test_an_output_file_that_cannot_be_written_is_a_usage_error(tmp_path, capsys):
    out = tmp_path / "missing-folder" / "arm.urdf"
    assert main(["urdf", "-o", str(out)]) == 2
    _one_line_error(capsys.readouterr().err, str(out))


def test_help_names_only_commands_that_exist():
    """``serpentine run --help`` once sent the reader to a ``serpentine plan`` that never was."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    commands = set(sub.choices)
    for name, p in sub.choices.items():
        text = p.format_help()
        for mentioned in re.findall(r"\bserpentine ([a-z][a-z-]*)", text):
            assert mentioned in commands, f"`serpentine {name} --help` names `serpentine {mentioned}`"
