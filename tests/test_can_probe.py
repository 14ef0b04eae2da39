"""``serpentine-can probe`` end to end: the executable scans the simulated drives of
serpentine-can-sim over a socketpair(AF_UNIX, SOCK_SEQPACKET) fd, as it would a SocketCAN bus.

The executables are test_serpentine_can's (``$SERPENTINE_CAN_BIN_DIR`` or the PATH); without
them the module is skipped.
"""

from __future__ import annotations

import socket
import subprocess

import pytest

from test_serpentine_can import CAN, SIM  # the executables, found the same way

pytestmark = pytest.mark.skipif(
    not (CAN and SIM), reason="serpentine-can not found (pip install ., or set SERPENTINE_CAN_BIN_DIR)"
)


@pytest.fixture(scope="module")
def helix(tmp_path_factory):
    from serpentine import plan, scenarios

    s = scenarios.get("helix")
    _, arrangements = s.run()
    path = tmp_path_factory.mktemp("plan") / "helix.plan"
    written = plan.write_plan(path, s.manipulator, arrangements[:3], motion="stop_and_go")
    return path, written


def probe(plan_path, *args):
    """serpentine-can probe on the drives of `plan_path` (serpentine-can-sim on the far end)."""
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    sim = subprocess.Popen(
        [SIM, "--plan", str(plan_path), "--fd", str(b.fileno()), "--linger-ms", "0"], pass_fds=[b.fileno()]
    )
    b.close()
    try:
        host = subprocess.run(
            # A loaded test machine stalls processes for ~100 ms: a timeout it cannot trip.
            [CAN, "probe", "--bus", f"fd:{a.fileno()}", "--sdo-timeout-ms", "500", *args],
            pass_fds=[a.fileno()],
            capture_output=True,
            text=True,
            timeout=60,
        )
    finally:
        a.close()
    assert sim.wait(timeout=30) == 0
    return host.returncode, host.stdout, host.stderr


def test_every_drive_of_the_plan_is_found_ready(helix):
    path, plan = helix
    code, out, err = probe(path, "--plan", str(path))
    assert code == 0, out + err
    nodes = [int(n) for n in plan.node_ids]
    for axis, node in enumerate(nodes):
        assert f"node {node} (axis {axis}): ready for serpentine" in out
    assert (
        "  vendor-ID        0x00000000\n  product code     0x53494D01\n  revision         0x00010000\n" in out
    )
    assert f"  serial number    0x{nodes[0]:08X}\n" in out
    assert "0x00000081 (PP, CSP; profile position yes, cyclic synchronous position yes)" in out
    # The simulator's factory map, as shipped: RPDO1 = controlword only, TPDO3 off.
    assert f"RPDO1  0x{0x200 + nodes[0]:08X} yes     255   0x6040:00/16\n" in out
    assert f"TPDO3  0x{0x80000380 + nodes[0]:08X} no      1     0x6041:00/16 0x6064:00/32\n" in out
    assert f"scan: {len(nodes)} nodes in" in out
    assert f"{len(nodes)} ready, 0 unfit, 0 absent" in out


def test_a_missing_node_of_the_list_exits_4(helix):
    path, plan = helix
    nodes = [int(n) for n in plan.node_ids]
    missing = max(nodes) + 20
    code, out, err = probe(path, "--nodes", f"{nodes[0]}-{nodes[1]},{missing}")
    assert code == 4, out + err
    assert f"node {missing}: absent (no answer to 0x1000 within 500 ms)" in out
    assert "2 ready, 0 unfit, 1 absent" in out
    assert "probe: 1 of the 3 nodes asked are absent or unfit for serpentine" in err


def test_a_whole_bus_scan_lists_who_answered(helix):
    path, plan = helix
    code, out, err = probe(path)
    assert code == 0, out + err
    assert "scan: 127 nodes in" in out
    assert f"{len(plan.node_ids)} ready, 0 unfit, {127 - len(plan.node_ids)} absent" in out
    assert "absent (no answer" not in out  # the silent ones are counted, not listed


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--nodes", "0-3"],
            "probe: --nodes '0-3' in '0-3': expected a node id 1..127 or a range FIRST-LAST",
        ),
        (["--nodes", "3,3"], "probe: --nodes node 3 appears twice in '3,3'"),
        (["--nodes", "1", "--plan", "x.plan"], "probe: --plan excludes --nodes"),
        (["--sdo-timeout-ms", "0"], "probe: --sdo-timeout-ms: expected a whole number 1 .. 60000, got '0'"),
        (["--frobnicate"], "probe: The following argument was not expected: --frobnicate"),
    ],
)
def test_usage_errors_exit_2_with_words(args, message):
    host = subprocess.run(
        [CAN, "probe", "--bus", "fd:999", *args], capture_output=True, text=True, timeout=30
    )
    assert host.returncode == 2, host.stderr
    assert message in host.stderr


def test_an_unavailable_bus_exits_3():
    host = subprocess.run([CAN, "probe", "--bus", "socketcan:nosuchcan0"], capture_output=True, text=True)
    assert host.returncode == 3, host.stderr
