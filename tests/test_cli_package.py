"""The ``serpentine`` CLI is a package whose subcommands each register from their own module."""

import subprocess
import sys
import types

from serpentine import cli
from serpentine.cli import main


def _subcommands(parser):
    (action,) = [a for a in parser._subparsers._group_actions]
    return list(action.choices)


def test_help_lists_the_subcommands_in_the_order_of_commands():
    names = _subcommands(cli.build_parser())
    assert names == [
        "info",
        "follow",
        "table",
        "init",
        "encoders",
        "run",
        "teleop",
        "drives",
        "urdf",
        "demo",
        "view",
    ]
    assert len(names) == len(cli.COMMANDS)


def test_a_new_subcommand_is_one_module_and_one_line(monkeypatch, capsys):
    hello = types.ModuleType("serpentine_test_hello")

    def add_parser(sub):
        p = sub.add_parser("hello", help="say hello")
        p.add_argument("--name", default="arm")
        p.set_defaults(run=lambda args: print(f"hello {args.name}") or 0)
        return p

    hello.add_parser = add_parser
    monkeypatch.setitem(sys.modules, hello.__name__, hello)
    monkeypatch.setattr(cli, "COMMANDS", (*cli.COMMANDS, hello.__name__))
    assert main(["hello", "--name", "snake"]) == 0
    assert capsys.readouterr().out == "hello snake\n"
    assert _subcommands(cli.build_parser())[-1] == "hello"


def test_python_dash_m_serpentine_runs_the_same_main():
    out = subprocess.run(
        [sys.executable, "-m", "serpentine", "table", "--lengths", "185", "--limits", "15"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.splitlines()[-1].split() == ["185", "15", "12.18", "708.7"]
