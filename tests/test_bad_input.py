"""Bad input, table by table: every TOML value and plan line that once ended in a traceback
(OverflowError, MemoryError, KeyError) or ran for minutes is now the package's typed error, one
line naming the key or the line and field; the two faces give the same verdicts; a count no
drive can hold is refused; a history is held by one program at a time and refused when damaged.
"""

import sqlite3

import numpy as np
import pytest

import serpentine as sp
from serpentine import _core
from serpentine import can as scan
from serpentine import plan as P
from serpentine.cli import main

HUGE = "9" * 400  # an integer beyond any double

# (TOML text, the key the message must name)
TOML_CASES = [
    ("[arm]\nsections = 100000\n", "[arm] sections"),
    (f"[arm]\nsections = {HUGE}\n", "[arm] sections"),
    ("[arm]\nsections = 1e300\n", "[arm] sections"),
    (f"[arm]\nlength_mm = {HUGE}\n", "[arm] length_mm"),
    ("[arm]\nlength_mm = 1e400\n", "[arm] length_mm"),
    (f"[arm]\nlength_mm = [185, 185, {HUGE}, 185, 185, 185]\n", "[arm] length_mm[2]"),
    (f"[joints]\nyaw_limit_deg = {HUGE}\n", "[joints] yaw_limit_deg"),
    (f"[joints]\npitch_limit_deg = [30, 30, 30, 30, 30, -{HUGE}]\n", "[joints] pitch_limit_deg[5]"),
    ("[joints]\ntotal_bend_limit_deg = 1e308\n", "[joints] total_bend_limit_deg"),
    (f"[cables]\nradius_mm = {HUGE}\n", "[cables] radius_mm"),
    (f"[cables]\nphase_deg = [{HUGE}, 1, 2, 3, 4, 5]\n", "[cables] phase_deg[0]"),
    (f"[rail]\nstroke_mm = {HUGE}\n", "[rail] stroke_mm"),
    (f"[rail]\nbase_height_mm = -{HUGE}\n", "[rail] base_height_mm"),
    (f"[drives]\ncounts_per_rev = {HUGE}\n", "[drives] counts_per_rev"),
    ("[drives]\ncounts_per_rev = 1e300\n", "[drives] counts_per_rev"),
    ("[drives]\ncounts_per_rev = 4294967296\n", "[drives] counts_per_rev"),
    (f"[drives]\ncable_lead_mm = {HUGE}\n", "[drives] cable_lead_mm"),
    ("[drives]\nfeed_node_id = 2147483648\n", "[drives] feed_node_id"),
    (f"[drives]\nfeed_node_id = {HUGE}\n", "[drives] feed_node_id"),
    ("[drives]\nfeed_node_id = 300\n", "[drives] feed_node_id"),
    ("[drives]\ncable_node_ids = [" + ", ".join(["2147483648"] * 18) + "]\n", "[drives] cable_node_ids[0]"),
    (f"[drives]\ncable_max_velocity_mm_s = {HUGE}\n", "[drives] cable_max_velocity_mm_s"),
    (f"[drives]\nfeed_max_acceleration_mm_s2 = {HUGE}\n", "[drives] feed_max_acceleration_mm_s2"),
    (f"[drives]\ncable_direction = {HUGE}\n", "[drives] cable_direction"),
    (f"[encoders]\nzero_offset_counts = {HUGE}\n", "[encoders] zero_offset_counts"),
    (f"[encoders]\nperiod_s = {HUGE}\n", "[encoders] period_s"),
    (f"[encoders]\nspi_hz = {HUGE}\n", "[encoders] spi_hz"),
    ('[encoders]\norder = ["2 .pitch"]\n', "[encoders] order"),
    (
        "[arm]\nsections = 3\n[encoders]\norder = [" + ", ".join(['"' + "x" * 500 + '"'] * 6) + "]\n",
        "[encoders] order[0]",
    ),
]


@pytest.mark.parametrize("toml, key", TOML_CASES, ids=[k + f" #{i}" for i, (_, k) in enumerate(TOML_CASES)])
def test_every_bad_toml_value_is_a_one_line_manipulator_error(tmp_path, capsys, toml, key):
    path = tmp_path / "arm.toml"
    path.write_text(toml)
    with pytest.raises(sp.ManipulatorError) as err:
        sp.Manipulator.from_toml(path)
    message = str(err.value)
    assert isinstance(err.value, ValueError)
    assert message.startswith(f"{path}: {key}"), message
    assert "\n" not in message and len(message) < 400, message
    assert main(["info", str(path)]) == 1  # an invalid input file
    printed = capsys.readouterr().err
    assert printed.count("\n") == 1 and key in printed, printed


def test_a_thousand_sections_still_work_and_the_bound_is_named(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text("[arm]\nsections = 1000\nlength_mm = 10\n")
    m = sp.Manipulator.from_toml(path)
    assert m.sections == 1000 and m.node_ids[-1] == 3001  # too long for one bus: numbered 1..3N+1
    m.to_toml(tmp_path / "back.toml")
    back = sp.Manipulator.from_toml(tmp_path / "back.toml")  # its own file reads back
    assert back.sections == 1000 and list(back.node_ids) == list(range(1, 3002))
    with pytest.raises(
        sp.ManipulatorError, match=r"sections = 10001: expected a whole number, 1 <= value <= 10000"
    ):
        sp.Manipulator(sections=_core.MAX_SECTIONS + 1)


def test_node_ids_are_canopen_ids_and_each_is_used_once():
    with pytest.raises(
        sp.ManipulatorError, match=r"feed_node_id = 300: expected a whole number, 1 <= value <= 127"
    ):
        sp.Manipulator(feed_node_id=300)
    with pytest.raises(sp.ManipulatorError, match="every node id used once"):
        sp.Manipulator(feed_node_id=5)
    assert sp.Manipulator(feed_node_id=127).feed_node_id == 127


# -- the plan reader: the C++ checks, the C++ line and field ----------------------------------------


@pytest.fixture(scope="module")
def plan_text(tmp_path_factory):
    m = sp.Manipulator.prototype()
    angles = np.zeros((4, m.sections, 2))
    angles[1:, :, 0] = 1 / 64
    base = np.array([0.0, 10.0, 20.0, 30.0])
    path = tmp_path_factory.mktemp("plan") / "p.plan"
    P.write_plan(path, m, (angles, base))
    return path.read_text()


def _replace(text, prefix, line):
    lines = text.split("\n")
    number = next(i for i, x in enumerate(lines) if x.startswith(prefix))
    lines[number] = line
    return "\n".join(lines), number + 1


PLAN_CASES = [  # (line prefix, new line, field, part of the message)
    (
        "manipulator.joints.yaw_limit_deg",
        "manipulator.joints.yaw_limit_deg = 40.0",
        "manipulator",
        "disc contact",
    ),
    ("manipulator.drives.feed_node_id", "manipulator.drives.feed_node_id = 2147483648", None, "<= 127"),
    ("manipulator.drives.feed_node_id", f"manipulator.drives.feed_node_id = {HUGE}", None, "whole number"),
    ("manipulator.drives.feed_node_id", "manipulator.drives.feed_node_id = 300", None, "<= 127"),
    (
        "manipulator.drives.feed_max_acceleration_mm_s2",
        "manipulator.drives.feed_max_acceleration_mm_s2 = 1e308",
        None,
        "counts/s^2",
    ),
    (
        "manipulator.drives.cable_max_velocity_mm_s",
        "manipulator.drives.cable_max_velocity_mm_s = 1e308",
        None,
        "counts/s",
    ),
    ("manipulator.arm.sections", "manipulator.arm.sections = 30000", None, "<= 10000"),
    (
        "manipulator.drives.counts_per_rev",
        f"manipulator.drives.counts_per_rev = {HUGE}",
        None,
        "whole number",
    ),
    ("manipulator.arm.length_mm", "manipulator.arm.length_mm = 1e999", None, "finite"),
    ("steps = ", "steps = 100000000", "steps", "1 .. 1000000"),
    ("steps = ", f"steps = {HUGE}", "steps", "1 .. 1000000"),
    ("serpentine-plan", "serpentine-plan \x00\xff\x1b[2J" + "z" * 300, "version", "\\x00"),
    ("0 ", f"0 0.000000 0.000000 {HUGE}" + " 0" * 69, "target[0]", "whole number"),
]


@pytest.mark.parametrize("prefix, new, field, words", PLAN_CASES, ids=[c[1][:40] for c in PLAN_CASES])
def test_every_bad_plan_line_is_a_plan_file_error_naming_line_and_field(plan_text, prefix, new, field, words):
    edited, line = _replace(plan_text, prefix, new)
    field = field or new.split(" = ")[0]
    with pytest.raises(P.PlanFileError) as err:
        P.parse_plan(edited, source="x.plan")
    e = err.value
    assert isinstance(e, ValueError)
    assert e.field == field, str(e)
    if field != "manipulator":  # the model's own check names the line after the manipulator block
        assert e.line == line, str(e)
    assert words in e.reason, str(e)
    message = str(e)
    assert "\n" not in message and len(message) < 400 and message.isprintable(), message
    # the C++ face says the same
    error, _ = _core.read_plan_text(edited.encode("utf-8", errors="surrogateescape"))
    assert (error[0], error[1]) == (e.line, e.field)


def test_a_binary_file_is_refused_with_its_bytes_escaped(tmp_path):
    path = tmp_path / "junk.plan"
    path.write_bytes(b"\x7fELF\x02\x01\x01\x00" + bytes(range(256)) * 20)
    with pytest.raises(P.PlanFileError) as err:
        P.read_plan(path)
    assert err.value.field == "format" and "\\x7fELF\\x02" in str(err.value)
    assert len(str(err.value)) < 300 and str(err.value).isprintable()


# -- encoder order: the description file and the plan file give the same verdicts ----------------


ENTRIES = [
    "1.yaw",
    "01.yaw",
    "2 .pitch",
    "+1.yaw",
    "-1.yaw",
    " 1.yaw",
    "1.yaw ",
    "1. yaw",
    "1.Yaw",
    "1.0.yaw",
    "0.yaw",
    "7.yaw",
    "1yaw",
    ".yaw",
    "1..yaw",
    "١.yaw",
    "99999999999999999999999.yaw",
]


@pytest.mark.parametrize("entry", ENTRIES)
def test_encoder_order_entries_get_the_same_verdict_in_both_readers(plan_text, entry):
    order = ["1.yaw", "1.pitch"] + [f"{j}.{a}" for j in range(2, 7) for a in ("yaw", "pitch")]
    order[0] = entry
    try:
        sp.Manipulator(encoder_order=order)
        python = True
    except sp.ManipulatorError:
        python = False
    written = "[" + ", ".join('"' + e + '"' for e in order) + "]"
    edited, _ = _replace(plan_text, "manipulator.encoders.order", f"manipulator.encoders.order = {written}")
    error, _ = _core.read_plan_text(edited)
    cpp = error is None
    assert python == cpp == (entry in ("1.yaw", "01.yaw")), (entry, python, error)


# -- counts no drive can hold --------------------------------------------------------------------


def test_a_count_outside_the_drives_32_bit_range_is_refused_with_its_axis(prototype):
    zeros = np.zeros((6, 3))
    with pytest.raises(ValueError, match=r"axis 18 \(the feed\): base 1e\+30 mm is 1e\+33 counts: expected"):
        sp.axis_counts(prototype, zeros, base=1e30)
    d = zeros.copy()
    d[4, 2] = -1e9
    with pytest.raises(ValueError, match=r"axis 14 \(section 5 cable 2\)"):
        sp.axis_counts(prototype, d)
    edge = sp.axis_counts(prototype, zeros, base=(2**31 - 1) / 1000)
    assert edge[-1] == 2**31 - 1
    with pytest.raises(ValueError, match="axis 18"):
        sp.axis_counts(prototype, zeros, base=2**31 / 1000)


# -- histories -----------------------------------------------------------------------------------


def test_one_history_at_a_time_even_in_one_process(tmp_path):
    db = tmp_path / "h.sqlite"
    first = scan.History(db)
    with pytest.raises(scan.HistoryError, match="is in use by another process"):
        scan.History(db)
    first.close()
    scan.History(db).close()


def test_a_missing_history_is_not_created_unless_asked(tmp_path):
    db = tmp_path / "none.sqlite"
    with pytest.raises(scan.HistoryError, match="does not exist"):
        scan.History(db, create=False)
    assert not db.exists()


def test_a_damaged_history_is_refused_when_opened(tmp_path):
    db = tmp_path / "damaged.sqlite"
    with scan.History(db) as h:
        for i in range(400):
            h.log_event("run", i, "x" * 200)
    size = db.stat().st_size
    assert size >= 8 * 4096
    with db.open("r+b") as f:
        f.seek(4096 * (size // 4096 // 2))
        f.write(b"\x5a" * 4096)
    with pytest.raises(scan.HistoryError, match=r"is damaged \(SQLite quick_check: "):
        scan.History(db)
    scan.History(tmp_path / "fresh.sqlite").close()  # the lock of the refused one was released
    with pytest.raises(scan.HistoryError, match="is damaged"):
        scan.History(db)


def test_text_from_a_foreign_history_is_shown_escaped_and_cut(tmp_path):
    db = tmp_path / "foreign.sqlite"
    with sqlite3.connect(db) as raw:
        raw.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        raw.execute("INSERT INTO meta VALUES ('schema', ?)", ("\x00\x1b[2J" + "y" * 1000,))
    with pytest.raises(scan.HistoryError) as err:
        scan.History(db)
    message = str(err.value)
    assert "\\x00\\x1b[2J" in message and len(message) < 300 and message.isprintable(), message
