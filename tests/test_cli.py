import os
import shutil
import subprocess
import sys

from serpentine.cli import main


def test_info_prints_the_prototype(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "sections               6" in out
    assert "185 mm (all 6)" in out and "1110 mm" in out
    assert "section 6 cable 2" in out and "feed" in out


def test_info_reads_a_file(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    path.write_text("[arm]\nsections = 10\nlength_mm = 90\n")
    assert main(["info", str(path)]) == 0
    assert "90 mm (all 10)" in capsys.readouterr().out


def test_info_bad_file_exits_1(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    path.write_text("[joints]\nyaw_limit_deg = 120\n")
    assert main(["info", str(path)]) == 1  # an invalid input file
    err = capsys.readouterr().err
    assert "[joints] yaw_limit_deg = 120" in err and "0 < value < 90 deg" in err


def test_module_entry_point():
    out = subprocess.run(
        [sys.executable, "-m", "serpentine", "info"], capture_output=True, text=True, check=True
    )
    assert "arm length" in out.stdout


def test_console_script_is_installed():
    script = shutil.which(
        "serpentine", path=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]
    )
    assert script, "pip install . must put the serpentine command on PATH"
    out = subprocess.run([script, "info"], capture_output=True, text=True, check=True)
    assert "arm length" in out.stdout


def test_follow_prints_a_summary_and_saves_a_figure(tmp_path, capsys):
    out = tmp_path / "run.png"
    assert main(["follow", "sbend-90", "--step", "2", "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    for words in ("steps", "max deviation", "max angle used", "base travel", "figure:"):
        assert words in text
    assert "12.0" in text  # the closed form 12.06 mm, within a 2 mm step's sampling
    assert out.stat().st_size > 20_000 and out.read_bytes()[:4] == b"\x89PNG"


def test_follow_a_csv_on_another_arm(tmp_path, capsys):
    f = tmp_path / "pts.csv"
    f.write_text("x,y,z\n0,950,0\n20,1100,10\n40,1250,0\n")
    assert main(["follow", str(f), "--sections", "10", "--length", "90", "--step", "5"]) == 0
    text = capsys.readouterr().out
    assert "10 sections x 90 mm" in text and "3 target points" in text


def test_follow_refusal_exits_2(tmp_path, capsys):
    f = tmp_path / "pts.csv"
    f.write_text("0,1200,0\n300,1210,0\n")
    assert main(["follow", str(f)]) == 2
    assert "refused: joint 6 yaw" in capsys.readouterr().err


def test_follow_unknown_scenario(capsys):
    assert main(["follow", "spiral"]) == 2
    assert "neither a scenario" in capsys.readouterr().err


def test_table(capsys):
    assert main(["table", "--lengths", "185", "--limits", "30"]) == 0
    out = capsys.readouterr().out
    assert "    185         30      24.79      357.4" in out
