"""The terminal keyboard as a teleop input (issue 12 item 3): keys to commands, a held key released
when its repeats stop, and ``serpentine teleop --simulate --input keyboard`` driven through a
pseudo-terminal (and under tmux when it is installed), the terminal restored after it."""

from __future__ import annotations

import json
import os
import pty
import shutil
import signal
import subprocess
import sys
import termios
import threading
import time

import pytest

from serpentine import teleop


def _source(hold_s=0.5):
    r, w = os.pipe()
    return teleop.KeyboardSource(r, hold_s=hold_s), w


def test_keys_become_commands_and_a_key_not_repeated_releases_itself():
    src, w = _source()
    c = src.poll(0.0)
    assert not c.enable and c.feed == 0 and c.yaw == 0 and c.pitch == 0
    os.write(w, b" w")
    c = src.poll(0.1)
    assert c.enable and c.feed == 1.0 and c.t == 0.1
    os.write(w, b"w\x1b[A")  # the repeat of w and Up
    c = src.poll(0.5)
    assert (c.feed, c.pitch, c.yaw) == (1.0, 1.0, 0.0)
    c = src.poll(0.95)  # w and Up last came at 0.5: still held within 0.5 s
    assert (c.feed, c.pitch) == (1.0, 1.0)
    c = src.poll(1.05)  # not repeated: released
    assert (c.feed, c.pitch) == (0.0, 0.0) and c.enable
    os.write(w, b"\x1b[")  # Left split between two reads
    assert src.poll(1.1).yaw == 0.0
    os.write(w, b"D\x1bOC")
    assert src.poll(1.2).yaw == 0.0  # Left and Right (application mode) cancel
    os.write(w, b"\x1b[6~a\x1b[1;5Hx")  # PageDown, aim; an unused sequence and key are skipped
    c = src.poll(1.3)
    assert c.feed == -1.0 and c.aim and not c.quick_stop
    os.write(w, b" ")  # the dead-man let go: nothing stays held
    c = src.poll(1.35)
    assert not c.enable and c.feed == 0 and not c.aim
    os.write(w, b"q")
    assert src.poll(1.4).quick_stop
    os.close(w)
    with pytest.raises(teleop.InputLost):
        src.poll(1.5)
    os.close(src.fd)


def test_a_bad_hold_time_is_refused():
    with pytest.raises(ValueError, match="hold_s"):
        teleop.KeyboardSource(0, hold_s=0)


def test_cbreak_restores_the_terminal_after_an_error():
    master, slave = pty.openpty()
    before = termios.tcgetattr(slave)
    with pytest.raises(RuntimeError), teleop.cbreak(slave):
        now = termios.tcgetattr(slave)
        assert not now[3] & (termios.ICANON | termios.ECHO)
        raise RuntimeError("boom")
    assert termios.tcgetattr(slave) == before
    os.close(master), os.close(slave)
    r, w = os.pipe()
    with pytest.raises(OSError, match="not a terminal"), teleop.cbreak(r):
        pass
    os.close(r), os.close(w)


def _teleop_command(tmp_path):
    return [
        sys.executable,
        "-m",
        "serpentine",
        "teleop",
        "--simulate",
        "--input",
        "keyboard",
        "--record",
        str(tmp_path / "rec.jsonl"),
        "--history",
        str(tmp_path / "h.db"),
    ]


def _check_recording(tmp_path):
    samples = [json.loads(line) for line in (tmp_path / "rec.jsonl").read_text().splitlines()]
    fed = [s for s in samples if s.get("enable") and s.get("feed") == 1.0]
    assert len(fed) >= 5, samples[:20]
    assert samples[-1].get("quick_stop") is True


def test_serpentine_teleop_from_the_keyboard_through_a_pty(tmp_path):
    master, slave = pty.openpty()
    before = termios.tcgetattr(slave)
    proc = subprocess.Popen(_teleop_command(tmp_path), stdin=slave, stdout=subprocess.PIPE, stderr=slave)
    screen = bytearray()

    def drain():
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:
                return
            if not data:
                return
            screen.extend(data)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while b"tip (" not in screen:  # wait for the status line: the session is live
        assert proc.poll() is None and time.monotonic() < deadline, bytes(screen)
        time.sleep(0.02)
    os.write(master, b" ")
    for _ in range(15):  # w held: the terminal's auto-repeat
        os.write(master, b"w")
        time.sleep(0.05)
    os.write(master, b"q")
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 143, (out, bytes(screen))  # q: quick stop, as serpentine-can teleop
    assert b"quick stop: the operator's quick-stop button" in screen
    assert termios.tcgetattr(slave) == before  # the terminal is as it was
    assert b"space = enable" in screen  # the help is on the screen
    assert b"moves" in out and b" 0 moves" not in out
    _check_recording(tmp_path)
    os.close(slave)
    reader.join(5)
    os.close(master)


def test_sigterm_mid_session_leaves_the_terminal_restored(tmp_path):
    master, slave = pty.openpty()
    before = termios.tcgetattr(slave)
    proc = subprocess.Popen(_teleop_command(tmp_path), stdin=slave, stdout=subprocess.PIPE, stderr=slave)
    deadline = time.monotonic() + 60
    while not termios.tcgetattr(slave)[3] & termios.ICANON == 0:  # until it is in cbreak
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGTERM
    assert termios.tcgetattr(slave) == before
    os.close(slave), os.close(master)


@pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is not installed")
def test_serpentine_teleop_from_the_keyboard_under_tmux(tmp_path):
    socket = f"serpentine-test-{os.getpid()}"
    tmux = ["tmux", "-L", socket, "-f", "/dev/null"]
    stty = tmp_path / "stty.txt"
    shell = " ".join(_teleop_command(tmp_path)) + f" > {tmp_path / 'out.txt'}; stty -a > {stty}; sleep 30"
    subprocess.run([*tmux, "new-session", "-d", "-x", "160", "-y", "20", "-s", "t", shell], check=True)
    try:
        deadline = time.monotonic() + 60
        while (
            b"space = enable"
            not in subprocess.run([*tmux, "capture-pane", "-p", "-t", "t"], capture_output=True).stdout
        ):
            assert time.monotonic() < deadline
            time.sleep(0.1)
        subprocess.run([*tmux, "send-keys", "-t", "t", "Space"], check=True)
        for _ in range(15):
            subprocess.run([*tmux, "send-keys", "-t", "t", "w"], check=True)
            time.sleep(0.05)
        subprocess.run([*tmux, "send-keys", "-t", "t", "Up", "q"], check=True)
        while not stty.exists() or not stty.read_text():
            assert time.monotonic() < deadline + 60
            time.sleep(0.1)
    finally:
        subprocess.run([*tmux, "kill-server"], capture_output=True)
    modes = stty.read_text().split()
    assert "icanon" in modes and "echo" in modes  # restored: not -icanon, -echo
    assert "moves" in (tmp_path / "out.txt").read_text()
    _check_recording(tmp_path)
