"""``serpentine drives --bus ...`` against an independent CANopen stack: the `canopen` package's
LocalNode on python-can's virtual bus serving real drives' object dictionaries (tests/data/eds,
sources in its README; tests/canopen_drive.py adds CiA 402 on top). The prober is the C++ core's
(``serpentine-can probe`` runs the same); here it must read what those dictionaries hold, find
the Technosoft drive ready although it lacks 0x607F, 0x605A and 0x1016, call a drive without
profile position unfit, and a node that does not answer absent."""

import itertools
import re
from pathlib import Path

import pytest

pytest.importorskip("canopen")

from canopen_drive import DriveBus  # noqa: E402
from serpentine import can as scan  # noqa: E402
from serpentine.cli import main  # noqa: E402

EDS = Path(__file__).parent / "data" / "eds"
TECHNOSOFT = EDS / "technosoft_isd860.eds"
SCHUNK = EDS / "schunk_prl.eds"
_channels = itertools.count()
# The drive side is Python threads in this process, on a machine shared with builds: a timeout
# a starved thread cannot trip (the prober's timing is tested in simulated time, in C++).
TIMEOUT_MS = "1500"


@pytest.fixture
def csp_only(tmp_path):
    """The Technosoft dictionary with 0x6502 = 0x80: cyclic synchronous position only, no PP."""
    text = TECHNOSOFT.read_text(errors="replace")
    at = text.index("[6502]")
    value = text.index("DefaultValue=", at)
    end = text.index("\n", value)
    path = tmp_path / "csp_only.eds"
    path.write_text(text[:value] + "DefaultValue=0x00000080" + text[end:])
    return path


def drives(args, bus_drives, capsys):
    channel = f"probe-{next(_channels)}"
    with DriveBus(channel, bus_drives, {}):
        code = main(["drives", "--bus", f"virtual:{channel}", "--sdo-timeout-ms", TIMEOUT_MS, *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_real_drives_are_read_and_judged_and_a_missing_node_exits_4(capsys, csp_only):
    code, out, err = drives(["--nodes", "1-3,9"], {1: TECHNOSOFT, 2: SCHUNK, 3: csp_only}, capsys)
    assert code == 4, out + err
    blocks = dict(re.findall(r"^node (\d+): (.*)$", out, re.MULTILINE))
    assert blocks == {
        "1": "ready for serpentine",
        "2": "ready for serpentine",
        "3": "unfit for serpentine",
        "9": f"absent (no answer to 0x1000 within {TIMEOUT_MS} ms)",
    }, out
    technosoft = out[out.index("node 1:") : out.index("node 2:")]
    # Its EDS has 0x1018 sub 1 only: the other three are reported absent, not fatal.
    assert (
        "  vendor-ID        0x000001A3\n  product code     absent\n  revision         absent\n" in technosoft
    )
    assert "0x00000065 (PP, PV, HM, IP; profile position yes, cyclic synchronous position no)" in technosoft
    assert (
        "optional         lacks 0x607D (software position limit), 0x607F (max profile velocity), 0x6084 "
        "(profile deceleration), 0x605A (quick stop option code), 0x6007 (abort connection option code), "
        "0x1016 (consumer heartbeat time): skipped at bring-up\n"
    ) in technosoft
    assert "error code       absent" in technosoft
    # Its factory maps as shipped: RPDO1 the controlword only, TPDO1 the statusword only.
    assert "RPDO1  0x00000201 yes     255   0x6040:00/16\n" in technosoft
    assert "TPDO1  0x00000181 yes     255   0x6041:00/16\n" in technosoft
    assert "bring-up uses    RPDO2 / TPDO2 (RPDO1 / TPDO1 cannot hold two objects" in technosoft
    schunk = out[out.index("node 2:") : out.index("node 3:")]
    # The ParameterValue of its EDS (what the drive was set to), not the DefaultValue.
    assert "TPDO1  0x00000182 yes     1     0x6041:00/16 0x6064:00/32 0x6061:00/8\n" in schunk
    assert "RPDO3  absent\n" in schunk
    assert "bring-up uses    RPDO1 / TPDO1\n" in schunk
    assert "UNFIT            no profile position mode (0x6502 = 0x00000080: CSP)" in out
    assert "2 ready, 1 unfit, 1 absent" in out
    assert "serpentine drives: 2 of the 4 nodes asked are absent or unfit for serpentine" in err


def test_a_whole_bus_scan_lists_only_who_answered(capsys):
    code, out, err = drives([], {5: SCHUNK}, capsys)
    assert code == 0, out + err
    assert re.findall(r"^node (\d+): (.*)$", out, re.MULTILINE) == [("5", "ready for serpentine")]
    assert "scan: 127 nodes in" in out and "1 ready, 0 unfit, 126 absent" in out


def test_the_probe_reads_what_the_dictionary_holds():
    channel = f"probe-{next(_channels)}"
    with DriveBus(channel, {4: TECHNOSOFT}, {}) as bus, scan.open_bus(f"virtual:{channel}") as host:
        prober = scan.probe_drives(host, [4], sdo_timeout_ms=float(TIMEOUT_MS))
        drive = bus.drives[4]
        node = prober.node(4)
        assert node.verdict == scan.ProbeVerdict.ready, node.describe()
        assert node.reasons() == []
        for index, sub in [(0x1000, 0), (0x1018, 1), (0x6502, 0), (0x1017, 0), (0x1400, 1), (0x1A01, 2)]:
            assert node.value(index, sub) == drive.raw(index, sub), hex(index)
        assert node.pdo(False, 2)["mapping"] == [
            (e >> 16, (e >> 8) & 0xFF, e & 0xFF) for e in (drive.raw(0x1A01, 1), drive.raw(0x1A01, 2))
        ]
        assert node.layout() == (2, 2, True)
        assert ("0x607F", "absent") in [(f"0x{i:04X}", r) for i, _, r, *_ in node.reads()]
    assert prober.nodes[0].node == 4


def test_node_lists_are_checked_by_the_core(capsys):
    assert scan.parse_node_list("1-3,7") == [1, 2, 3, 7]
    with pytest.raises(ValueError, match="'0-3' in '0-3': expected a node id 1..127 or a range FIRST-LAST"):
        scan.parse_node_list("0-3")
    with pytest.raises(ValueError, match="node 2 appears twice"):
        scan.parse_node_list("1-3,2")
    assert main(["drives", "--bus", "virtual:x", "--nodes", "5-2"]) == 2
    assert "expected a node id 1..127 or a range FIRST-LAST" in capsys.readouterr().err
