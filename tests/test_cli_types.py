"""What the ``serpentine`` subcommands share (serpentine.cli.types): the exit codes, the whole
number argument type and the controller's timing options, which must be serpentine-can's."""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess

import pytest

from serpentine import cli
from serpentine.cli import types


def test_the_exit_codes_are_one_set():
    assert (types.EXIT_INVALID_INPUT, types.EXIT_USAGE, types.EXIT_BUS_UNAVAILABLE) == (1, 2, 3)
    assert cli.EXIT_INVALID_INPUT is types.EXIT_INVALID_INPUT and cli.EXIT_USAGE is types.EXIT_USAGE
    assert cli.exit_code(types.UsageError("x")) == types.EXIT_USAGE


def test_whole_number_says_what_it_expected():
    parse = types.whole_number(1, 1000)
    assert parse("7") == 7 and parse("1000") == 1000
    for text, words in (("0", "expected 1 .. 1000, got 0"), ("1.5", "expected a whole number, got '1.5'")):
        with pytest.raises(argparse.ArgumentTypeError, match=re.escape(words)):
            parse(text)


def test_add_timing_options_adds_the_named_ones_with_their_defaults():
    every = argparse.ArgumentParser()
    types.add_timing_options(every)
    args = every.parse_args(["--cycle-us", "500"])
    assert (args.cycle_us, args.sync_ms, args.heartbeat_ms, args.pdo_timeout_ms) == (500, 10, 100, None)
    some = argparse.ArgumentParser()
    types.add_timing_options(some, "--cycle-us")
    assert vars(some.parse_args([])) == {"cycle_us": 1000}
    with pytest.raises(SystemExit):
        some.parse_args(["--sync-ms", "5"])


def test_run_and_teleop_refuse_a_number_out_of_range(capsys):
    for argv, words in (
        (
            ["run", "x.plan", "--simulate", "--heartbeat-ms", "5"],
            "--heartbeat-ms: expected 10 .. 10000, got 5",
        ),
        (["teleop", "--simulate", "--input", "x.jsonl", "--period-ms", "0"], "expected 1 .. 1000, got 0"),
    ):
        with pytest.raises(SystemExit) as exit:
            cli.main(argv)
        assert exit.value.code == 2 and words in capsys.readouterr().err


def _serpentine_can() -> str | None:
    directory = os.environ.get("SERPENTINE_CAN_BIN_DIR")
    if directory:
        path = os.path.join(directory, "serpentine-can")
        return path if os.access(path, os.X_OK) else None
    return shutil.which("serpentine-can")


@pytest.mark.skipif(_serpentine_can() is None, reason="serpentine-can not built")
def test_the_timing_ranges_are_serpentine_cans():
    usage = subprocess.run([_serpentine_can(), "run", "--help"], capture_output=True, text=True).stdout
    for name, (lo, hi, *_) in types.TIMING_OPTIONS.items():
        assert re.search(rf"{name} [A-Z]+:{lo} \.\. {hi}\b", usage), (name, lo, hi)
