"""The bring-up against an independent CANopen stack with real drives' object dictionaries
(tests/data/eds, sources in its README): the `canopen` package's LocalNode on python-can's
virtual bus serves each drive's EDS with its factory PDO maps, a minimal CiA 402 machine and PDO
engine on top (tests/canopen_drive.py). `serpentine run PLAN --bus virtual:...` must configure
the PDOs the controller uses, skip what a drive lacks (and say so), and run the helix to the end;
the Python EDS reader (canopen.import_od) and the C++ one must find the same objects."""

import itertools
from pathlib import Path

import pytest

pytest.importorskip("canopen")

from canopen_drive import DriveBus  # noqa: E402
from serpentine import can as scan  # noqa: E402
from serpentine import plan as splan  # noqa: E402
from serpentine import scenarios  # noqa: E402
from serpentine._core import canopen as co  # noqa: E402
from serpentine.cli import main  # noqa: E402

EDS = Path(__file__).parent / "data" / "eds"
TECHNOSOFT = EDS / "technosoft_isd860.eds"
SCHUNK = EDS / "schunk_prl.eds"
SCHUNK_RPDO1_OFF = EDS / "schunk_prl_rpdo1_disabled.dcf"
_channels = itertools.count()


@pytest.fixture(scope="module")
def helix(tmp_path_factory):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix.plan"
    # Stop-and-go: these drives (canopen LocalNode, profile position) run at a slack 50 ms SYNC.
    splan.write_plan(path, s.manipulator, arrs, motion="stop_and_go")
    return path, splan.read_plan(path)


def run_on(helix, kinds, capsys, *, eds=True, extra=()):
    """`serpentine run` on drives of `kinds` (one EDS per node, cycling) at the plan's start."""
    path, plan = helix
    nodes = [int(n) for n in plan.node_ids]
    drives = {n: kinds[i % len(kinds)] for i, n in enumerate(nodes)}
    positions = {n: int(plan.target[0][i]) for i, n in enumerate(nodes)}
    channel = f"real-drives-{next(_channels)}"
    # The drive side is Python in this process, on a machine shared with builds: timeouts that
    # a starved thread cannot trip (the protocol is the same; its timing is tested elsewhere).
    slack = ["--sdo-timeout-ms", "3000", "--pdo-timeout-ms", "3000", "--step-margin-ms", "10000"]
    slack += ["--heartbeat-ms", "1000", "--sync-ms", "50", "--cycle-us", "2000"]
    args = [
        "run",
        str(path),
        "--bus",
        f"virtual:{channel}",
        "--no-progress",
        *slack,
    ]
    args += list(extra)
    if eds:
        for n, f in drives.items():
            args += ["--eds", f"{n}={f}"]
    with DriveBus(channel, drives, positions) as bus:
        code = main(args)
        out = capsys.readouterr()
        return code, out, bus, plan


@pytest.mark.parametrize(
    "kinds", [[TECHNOSOFT], [SCHUNK], [SCHUNK_RPDO1_OFF]], ids=["technosoft", "schunk", "rpdo1-off"]
)
def test_the_whole_helix_runs_on_factory_configured_drives(helix, kinds, capsys):
    code, out, bus, plan = run_on(helix, kinds, capsys)
    assert code == 0, out.out + out.err
    assert f"steps              {plan.steps} of {plan.steps} completed" in out.out
    for i, (node, drive) in enumerate(sorted(bus.drives.items())):
        assert drive.position() == plan.target[-1][i], node
        assert drive.rpdo_frames > 0 and drive.length_errors == 0
    if kinds == [TECHNOSOFT]:
        # RPDO1 / TPDO1 hold one object on this drive: the bring-up took PDOs whose maps hold two.
        assert bus.drives[1].raw(0x1600, 0) == 1
        assert bus.drives[1].raw(0x1601, 0) == 2 and bus.drives[1].raw(0x1A01, 0) == 2
        for missing in ("0x607F:00 (max profile velocity)", "0x605A:00 (quick stop option code)"):
            assert f"node 1 (axis 0) has no {missing} (not in its EDS): skipped" in out.out
    else:
        d = bus.drives[1]
        assert d.raw(0x1400, 1) == 0x201 and d.raw(0x1600, 0) == 2
        assert d.raw(0x1600, 1) == 0x60400010 and d.raw(0x1600, 2) == 0x607A0020
        assert d.raw(0x1A00, 0) == 2 and d.raw(0x1800, 2) == 1
        assert d.raw(0x1016, 1) == 0  # our consumer entry, switched off at the end


def test_without_an_eds_the_drives_are_probed(helix, capsys):
    code, out, bus, plan = run_on(helix, [SCHUNK], capsys, eds=False, extra=["--steps", "3"])
    assert code == 0, out.out + out.err
    assert (
        "has no 0x607F:00 (max profile velocity) (object does not exist in the object dictionary): skipped"
        in out.out
    )


def test_a_drive_whose_pdo_cannot_hold_the_map_is_refused_without_an_eds(helix, capsys):
    # Without its EDS the controller uses RPDO1, whose map on this drive has one entry only.
    code, out, bus, plan = run_on(helix, [TECHNOSOFT], capsys, eds=False, extra=["--steps", "2"])
    assert code == 9 + int(co.FaultClass.bring_up), out.out + out.err
    assert "did not take the PDO configuration (0x1600:02 RPDO1 mapping: sub-index does not exist" in out.err


def test_an_eds_without_a_required_object_refuses_before_anything_is_sent(helix, tmp_path, capsys):
    text = TECHNOSOFT.read_text(errors="replace").replace("[607A]", "[2FFA]").replace("[607Asub", "[2FFAsub")
    broken = tmp_path / "no_target.eds"
    broken.write_text(text)
    path, plan = helix
    code = main(["run", str(path), "--bus", "virtual:nobody", "--no-progress", "--eds", f"3={broken}"])
    err = capsys.readouterr().err
    assert code == 1
    assert f"node 3 (axis 2): {broken} has no 0x607A:00 (target position)" in err


@pytest.mark.parametrize("eds", [TECHNOSOFT, SCHUNK, SCHUNK_RPDO1_OFF], ids=lambda p: p.name)
def test_the_python_and_the_cpp_eds_readers_find_the_same_objects(eds):
    python = scan.drive_objects(eds)
    cpp = co.parse_eds(eds.read_text(errors="replace"), str(eds))
    # canopen also lists the data types of [DummyUsage] (0x0002..0x0007): not drive objects.
    objects = {(i, s): a for i, s, a in python.entries() if i >= 0x1000}
    theirs = {(i, s): a for i, s, a in cpp.entries()}
    # A compact array (CompactSubObj=N): canopen makes its sub-indices on access, C++ lists 0..N.
    compact = {i for i, s in theirs if (i, s) not in objects}
    assert {i for i, _ in objects} == {i for i, _ in theirs}
    assert set(objects) <= set(theirs)
    assert {k: a for k, a in objects.items() if k[0] not in compact} == {
        k: a for k, a in theirs.items() if k[0] not in compact
    }
    assert len(objects) > 100


def test_eds_options_are_checked():
    with pytest.raises(ValueError, match="expected NODE=FILE"):
        scan.parse_eds_option("drive.eds")
    with pytest.raises(ValueError, match="NODE: expected a node id 1..127, got 200"):
        scan.parse_eds_option(f"200={TECHNOSOFT}")
    with pytest.raises(ValueError, match="no such file"):
        scan.parse_eds_option("5=/nonexistent.eds")
    assert scan.parse_eds_option(f"0x05={TECHNOSOFT}") == (5, str(TECHNOSOFT))
